//! Fixed, platform-independent number formatting for the report: a
//! stated count of significant digits, decimal between 1e-4 and 1e7,
//! scientific (`5.241e8`) outside. Rounding noise below the last printed
//! digit cannot change the files.

/// `v` with `digits` significant digits.
pub fn sig(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return String::new();
    }
    if v == 0.0 {
        return "0".to_string();
    }
    let digits = digits.max(1);
    let e = v.abs().log10().floor() as i32;
    if (-4..7).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{:.*e}", digits - 1, v)
    }
}

/// `100 (a/b − 1)` as a signed percentage with one decimal, e.g. `+4.2 %`.
pub fn percent_diff(a: f64, b: f64) -> String {
    let d = 100.0 * (a / b - 1.0);
    let d = if d.abs() < 0.05 { 0.0 } else { d };
    format!("{d:+.1} %")
}

/// A share 0–1 as a whole percentage, e.g. `84 %`.
pub fn percent(share: f64) -> String {
    format!("{:.0} %", 100.0 * share)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_formats() {
        assert_eq!(sig(0.1290493, 4), "0.1290");
        assert_eq!(sig(36.632168, 4), "36.63");
        assert_eq!(sig(524112552.3, 4), "5.241e8");
        assert_eq!(sig(0.0023597, 3), "0.00236");
        assert_eq!(sig(-14.97, 3), "-15.0");
        assert_eq!(sig(6e6, 2), "6000000");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(percent_diff(1.05, 1.0), "+5.0 %");
        assert_eq!(percent(0.843), "84 %");
    }
}
