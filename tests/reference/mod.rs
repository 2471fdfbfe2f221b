#![allow(
    // Written as nested index loops to read like the textbook algorithms.
    clippy::needless_range_loop,
    // `!(err <= tol)` on purpose: a NaN fails the check.
    clippy::neg_cmp_op_on_partial_ord,
    clippy::too_many_arguments
)]
//! Independent references shared by `tests/half2dof.rs`, `tests/rig.rs` and
//! `tests/life_hours.rs`, plus the plumbing that drives the real CLI.
//!
//! Nothing here calls the regenopt library: every reference is written from
//! the physics (DESIGN.md §2, paper Sections II and IV, Eq. 7):
//! - a general complex linear solve (Gaussian elimination with partial
//!   pivoting) of the equations of motion in phasor form;
//! - period averages evaluated from their definitions by sampling one period
//!   (the rectangle rule is exact for a trigonometric polynomial of degree
//!   below the number of samples, so RMS and mean power are exact; the
//!   cubic mean |F0 + F(t)|³ has a C² kink and is sampled finely);
//! - Gaussian expectations by composite Simpson quadrature split at the kink;
//! - closed forms used only to check the machinery above (self-tests at the
//!   bottom, which run in every test binary that includes this module).
#![allow(dead_code)]

use num_complex::Complex64 as C;
use std::collections::HashMap;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};
use std::process::Command;

/// 1 lbf in N (exact by definition of the pound-force).
pub const LBF: f64 = 4.4482216152605;
/// 1 in in m (exact).
pub const INCH: f64 = 0.0254;
/// Default dynamic load rating C (Exlar GSX20: 1230 lbf), N.
pub const DEFAULT_C: f64 = 1230.0 * LBF;
/// Default screw lead S (0.4 in), m.
pub const DEFAULT_S: f64 = 0.4 * INCH;

// ---------------------------------------------------------------- actuator

/// The regenerative actuator of DESIGN §2 plus the life keys of Eq. 7.
#[derive(Clone, Copy, Debug)]
pub struct Act {
    pub k_a: f64,
    pub r_c: f64,
    pub r_load: f64,
    pub c_sky: f64,
    pub n: f64,
    /// Dynamic load rating C, N.
    pub c_rating: f64,
    /// Lead S, m.
    pub lead: f64,
    /// Preload F0, N.
    pub preload: f64,
}

impl Act {
    pub fn new(k_a: f64, r_c: f64, r_load: f64, c_sky: f64) -> Act {
        Act {
            k_a,
            r_c,
            r_load,
            c_sky,
            n: 1.0,
            c_rating: DEFAULT_C,
            lead: DEFAULT_S,
            preload: 0.0,
        }
    }
    /// c_e = k_a² / (r_c + R).
    pub fn c_e(&self) -> f64 {
        self.k_a * self.k_a / (self.r_c + self.r_load)
    }
    /// Viscous part of the force law, n c_e.
    pub fn c_damp(&self) -> f64 {
        self.n * self.c_e()
    }
    /// `[actuator]` section text. The life keys are written only when they
    /// differ from the defaults (so the defaults are exercised too) unless
    /// `explicit_life` is set.
    pub fn toml(&self, explicit_life: bool) -> String {
        let mut s = format!(
            "[actuator]\nmotor_constant = {:?}\ncoil_resistance = {:?}\nload_resistance = {:?}\nskyhook_gain = {:?}\n",
            self.k_a, self.r_c, self.r_load, self.c_sky
        );
        if self.n != 1.0 || explicit_life {
            s += &format!("damping_multiplier = {:?}\n", self.n);
        }
        if self.c_rating != DEFAULT_C || explicit_life {
            s += &format!("dynamic_load_rating = {:?}\n", self.c_rating);
        }
        if self.lead != DEFAULT_S || explicit_life {
            s += &format!("lead = {:?}\n", self.lead);
        }
        if self.preload != 0.0 || explicit_life {
            s += &format!("preload = {:?}\n", self.preload);
        }
        s
    }
}

// ------------------------------------------------------- complex solving

/// Solves `A x = b` (complex, dense) by Gaussian elimination with partial
/// pivoting. Panics on a singular matrix.
pub fn csolve(mut a: Vec<Vec<C>>, mut b: Vec<C>) -> Vec<C> {
    let n = b.len();
    assert!(a.len() == n && a.iter().all(|r| r.len() == n));
    for col in 0..n {
        let piv = (col..n)
            .max_by(|&i, &j| a[i][col].norm().partial_cmp(&a[j][col].norm()).unwrap())
            .unwrap();
        assert!(
            a[piv][col].norm() > 0.0,
            "singular matrix in reference solve"
        );
        a.swap(col, piv);
        b.swap(col, piv);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                let t = a[col][k];
                a[row][k] -= f * t;
            }
            let t = b[col];
            b[row] -= f * t;
        }
    }
    let mut x = vec![C::new(0.0, 0.0); n];
    for row in (0..n).rev() {
        let mut s = b[row];
        for k in row + 1..n {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x
}

// ------------------------------------------------------ period averages

/// Value at phase φ of the harmonic signal with phasor `p`: Re(p e^{jφ}).
pub fn at(p: C, phi: f64) -> f64 {
    (p * C::from_polar(1.0, phi)).re
}

/// Mean over one period of g(φ), φ = ωt ∈ [0, 2π), by the N-point
/// rectangle rule (exact for trigonometric polynomials of degree < N).
pub fn period_mean(n: usize, g: impl Fn(f64) -> f64) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        s += g(2.0 * PI * i as f64 / n as f64);
    }
    s / n as f64
}

/// Samples for exact averages of products of up to four harmonics.
pub const EXACT_N: usize = 64;
/// Samples for the cubic mean (C² kink: rectangle-rule error ~ N⁻⁴).
pub const FINE_N: usize = 1 << 14;

/// RMS over one period of a harmonic signal, from the definition.
pub fn rms(p: C) -> f64 {
    period_mean(EXACT_N, |phi| at(p, phi).powi(2)).sqrt()
}

/// Instantaneous electrical power of one actuator, p = −F ż − (F/k_a)² r_c.
pub fn inst_power(act: &Act, f: f64, zdot: f64) -> f64 {
    -f * zdot - (f / act.k_a).powi(2) * act.r_c
}

/// (mean, RMS) over one period of Σ_i p_i(t), for actuators with force
/// and relative-velocity phasors `ends[i] = (F, Ż)`, by sampling.
pub fn power_stats(act: &Act, ends: &[(C, C)]) -> (f64, f64) {
    let p = |phi: f64| -> f64 {
        ends.iter()
            .map(|&(f, v)| inst_power(act, at(f, phi), at(v, phi)))
            .sum()
    };
    let mean = period_mean(EXACT_N, p);
    let ms = period_mean(EXACT_N, |phi| p(phi).powi(2));
    (mean, ms.sqrt())
}

/// Mean over one period of |F0 + F(t)|³ for F(t) = Re(F̂ e^{jφ}).
pub fn harmonic_abs_cube_mean(f0: f64, f_hat: f64) -> f64 {
    period_mean(FINE_N, |phi| (f0 + f_hat * phi.sin()).abs().powi(3))
}

/// E|F0 + σ g|³ for standard normal g, by composite Simpson on
/// [−L, L], L = 12 + |F0|/σ, split at the kink g = −F0/σ.
pub fn gauss_abs_cube_mean(f0: f64, sigma: f64) -> f64 {
    let m = f0 / sigma;
    let lim = 12.0 + m.abs();
    let dens = |g: f64| (-0.5 * g * g).exp() / (2.0 * PI).sqrt();
    let f = |g: f64| (m + g).abs().powi(3) * dens(g);
    let kink = -m;
    let mut edges = vec![-lim];
    if kink > -lim && kink < lim {
        edges.push(kink);
    }
    edges.push(lim);
    let mut total = 0.0;
    for w in edges.windows(2) {
        total += simpson(&f, w[0], w[1], 40_000);
    }
    total * sigma.powi(3)
}

/// Composite Simpson rule with `n` (even) intervals.
pub fn simpson(f: &impl Fn(f64) -> f64, lo: f64, hi: f64, n: usize) -> f64 {
    let n = n + n % 2;
    let h = (hi - lo) / n as f64;
    let mut s = f(lo) + f(hi);
    for i in 1..n {
        let w = if i % 2 == 1 { 4.0 } else { 2.0 };
        s += w * f(lo + h * i as f64);
    }
    s * h / 3.0
}

/// Paper Eq. 7 in SI: L10 travel (m) for the cubic-mean load F_m (given as
/// F_m³ = E|F0 + F|³), then hours at mean speed E|ż| (m/s).
pub fn life_hours(act: &Act, fm_cubed: f64, mean_abs_speed: f64) -> f64 {
    let travel = act.c_rating.powi(3) / fm_cubed * act.lead * 1e6;
    travel / (mean_abs_speed * 3600.0)
}

/// Life of a harmonic actuator with force phasor `f` and relative
/// velocity phasor `v` (time averages over one period).
pub fn harmonic_life(act: &Act, f: C, v: C) -> f64 {
    let fm3 = harmonic_abs_cube_mean(act.preload, f.norm());
    // E|ż| = (2/π)|V| (checked against sampling |ż(t)| in a self-test).
    life_hours(act, fm3, 2.0 / PI * v.norm())
}

// ------------------------------------------------- single-DOF closed form

/// Steady state of a mass `m` on spring `k`, damping `d` (passive plus
/// n c_e) to a base moving with phasor `y`, and skyhook `c_sky` on the
/// mass velocity, written out by hand:
///   X/Y = (k + jωd) / (k − mω² + jω(d + c_sky)),
///   Z/Y = (X − Y)/Y = (mω² − jω c_sky) / (k − mω² + jω(d + c_sky)).
/// Returns (X, Z) phasors.
pub fn sdof(m: f64, k: f64, d: f64, c_sky: f64, omega: f64, y: C) -> (C, C) {
    let den = C::new(k - m * omega * omega, omega * (d + c_sky));
    let x = y * C::new(k, omega * d) / den;
    let z = y * C::new(m * omega * omega, -omega * c_sky) / den;
    (x, z)
}

/// The classic transmissibility magnitudes (c_sky = 0), written with real
/// arithmetic only: (|X|/Y, |Z|/Y).
pub fn sdof_magnitudes(m: f64, k: f64, d: f64, omega: f64) -> (f64, f64) {
    let den = ((k - m * omega * omega).powi(2) + (omega * d).powi(2)).sqrt();
    (
        (k * k + (omega * d).powi(2)).sqrt() / den,
        m * omega * omega / den,
    )
}

// --------------------------------------------------------------- ISO Wk

/// |Wk(j2πf)| of ISO 2631-1 as the product of DESIGN §2's four sections.
pub fn wk_abs(f: f64) -> f64 {
    let s = C::new(0.0, 2.0 * PI * f);
    let w = |hz: f64| 2.0 * PI * hz;
    let q12 = 1.0 / 2f64.sqrt();
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let (q4, q5, q6) = (0.63, 0.91, 0.91);
    let hp = s * s / (s * s + s * w1 / q12 + w1 * w1);
    let lp = C::new(w2 * w2, 0.0) / (s * s + s * w2 / q12 + w2 * w2);
    let tr = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let st = (s * s + s * w5 / q5 + w5 * w5) / (s * s + s * w6 / q6 + w6 * w6);
    (hp * lp * tr * st).norm()
}

// ------------------------------------------------------------- the CLI

/// The parsed `points.csv`: header and rows of raw fields.
pub struct Table {
    pub header: Vec<String>,
    pub rows: Vec<Vec<String>>,
    pub text: String,
}

impl Table {
    fn index(&self, col: &str) -> usize {
        self.header
            .iter()
            .position(|h| h == col)
            .unwrap_or_else(|| {
                panic!(
                    "points.csv has no column `{col}`; header: {}",
                    self.header.join(",")
                )
            })
    }
    pub fn has(&self, col: &str) -> bool {
        self.header.iter().any(|h| h == col)
    }
    pub fn raw(&self, row: usize, col: &str) -> &str {
        &self.rows[row][self.index(col)]
    }
    pub fn num(&self, row: usize, col: &str) -> f64 {
        let s = self.raw(row, col);
        s.parse::<f64>().unwrap_or_else(|_| {
            panic!(
                "row {row} column `{col}`: {s:?} is not a number (row: {})",
                self.rows[row].join(",")
            )
        })
    }
    /// Asserts `stable = true`, `status = ok` on every row.
    pub fn assert_all_ok(&self, ctx: &str) {
        for r in 0..self.rows.len() {
            assert_eq!(self.raw(r, "stable"), "true", "{ctx}: row {r} not stable");
            assert_eq!(self.raw(r, "status"), "ok", "{ctx}: row {r} status");
        }
    }
}

/// Result of one `regenopt run`.
pub struct Run {
    pub success: bool,
    pub code: Option<i32>,
    pub stderr: String,
    pub study: PathBuf,
    pub out: PathBuf,
    _dir: tempfile::TempDir,
}

impl Run {
    /// The parsed table; panics with stderr and the study if the run failed.
    pub fn table(&self) -> Table {
        assert!(
            self.success,
            "regenopt run failed (exit {:?}):\n{}\nstudy:\n{}",
            self.code,
            self.stderr,
            std::fs::read_to_string(&self.study).unwrap_or_default()
        );
        let text = std::fs::read_to_string(self.out.join("points.csv")).unwrap();
        let mut rdr = csv::Reader::from_reader(text.as_bytes());
        let header = rdr.headers().unwrap().iter().map(str::to_string).collect();
        let rows = rdr
            .records()
            .map(|r| r.unwrap().iter().map(str::to_string).collect())
            .collect();
        Table { header, rows, text }
    }
}

/// Writes `text` as a study in a fresh temp dir and runs `regenopt run`.
pub fn run_study(text: &str) -> Run {
    let dir = tempfile::tempdir().unwrap();
    let study = dir.path().join("study.toml");
    std::fs::write(&study, text).unwrap();
    let out = dir.path().join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .arg("run")
        .arg(&study)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .output()
        .expect("cannot start regenopt");
    Run {
        success: o.status.success(),
        code: o.status.code(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        study,
        out,
        _dir: dir,
    }
}

/// 1-based number of the unique line of `text` starting with `prefix`
/// (after leading blanks).
pub fn line_of(text: &str, prefix: &str) -> usize {
    let hits: Vec<usize> = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.trim_start().starts_with(prefix))
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(
        hits.len(),
        1,
        "test bug: lines {hits:?} start with {prefix:?}"
    );
    hits[0]
}

/// Checks the error contract of a refused study: non-zero exit, exactly
/// one non-blank line on stderr, which names one of `keys`, gives one of
/// `lines` as a location (`FILE:LINE:` as in DESIGN §6 / tests/study_errors,
/// or `line N`), and contains one of `reasons` (case-insensitive; empty =
/// no requirement). No points.csv may be written.
pub fn expect_refusal(case: &str, text: &str, keys: &[&str], lines: &[usize], reasons: &[&str]) {
    let r = run_study(text);
    let ctx = format!("case `{case}`");
    assert!(
        !r.success,
        "{ctx}: exit {:?}, expected the study to be refused; stderr: {}\nstudy:\n{text}",
        r.code, r.stderr
    );
    let msgs: Vec<&str> = r.stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(
        msgs.len(),
        1,
        "{ctx}: expected exactly one line on stderr, got:\n{}",
        r.stderr
    );
    let msg = msgs[0];
    println!("{case}: {msg}");
    assert!(
        keys.iter().any(|k| msg.contains(k)),
        "{ctx}: message names none of the keys {keys:?}:\n  {msg}"
    );
    let path = r.study.display().to_string();
    assert!(
        lines.iter().any(|l| msg.contains(&format!("{path}:{l}:"))
            || msg.contains(&format!("line {l}"))),
        "{ctx}: message gives none of the locations {:?} (as `{path}:LINE:` or `line LINE`):\n  {msg}",
        lines
    );
    let low = msg.to_lowercase();
    assert!(
        reasons.is_empty() || reasons.iter().any(|w| low.contains(&w.to_lowercase())),
        "{ctx}: message does not say why (looked for any of {reasons:?}):\n  {msg}"
    );
    assert!(
        !r.out.join("points.csv").exists(),
        "{ctx}: points.csv written although the study is refused"
    );
}

// ---------------------------------------------------------- comparisons

/// Collects mismatches and reports them all at once.
pub struct Checker {
    pub failures: Vec<String>,
    pub checked: usize,
}

impl Checker {
    pub fn new() -> Checker {
        Checker {
            failures: Vec::new(),
            checked: 0,
        }
    }
    /// Relative comparison |got − want| ≤ tol · |want|.
    pub fn rel(&mut self, ctx: &str, col: &str, got: f64, want: f64, tol: f64) {
        self.checked += 1;
        let err = (got - want).abs() / want.abs();
        if !(err <= tol) {
            self.failures.push(format!(
                "{ctx}: column `{col}`: got {got:e}, expected {want:e} (rel. err {err:.3e} > {tol:e})"
            ));
        }
    }
    /// Absolute comparison |got − want| ≤ tol.
    pub fn abs(&mut self, ctx: &str, col: &str, got: f64, want: f64, tol: f64) {
        self.checked += 1;
        if !((got - want).abs() <= tol) {
            self.failures.push(format!(
                "{ctx}: column `{col}`: got {got:e}, expected {want:e} (abs. err {:.3e} > {tol:e})",
                (got - want).abs()
            ));
        }
    }
    /// Compares a table column with a reference, relative to
    /// max(|want|, floor) (for quantities such as a net mean power that
    /// may pass through zero; `floor` is then a scale of the same kind).
    pub fn col_floor(
        &mut self,
        t: &Table,
        row: usize,
        ctx: &str,
        col: &str,
        want: f64,
        floor: f64,
        tol: f64,
    ) {
        if !t.has(col) {
            self.failures
                .push(format!("{ctx}: column `{col}` missing from points.csv"));
            return;
        }
        self.checked += 1;
        let raw = t.raw(row, col);
        let scale = want.abs().max(floor.abs());
        match raw.parse::<f64>() {
            Ok(got) if (got - want).abs() <= tol * scale => {}
            Ok(got) => self.failures.push(format!(
                "{ctx}: column `{col}`: got {got:e}, expected {want:e} (err {:.3e} > {tol:e} x {scale:e})",
                (got - want).abs()
            )),
            Err(_) => self.failures.push(format!(
                "{ctx}: column `{col}`: got {raw:?}, expected {want:e}"
            )),
        }
    }
    /// Compares a table column with a reference.
    pub fn col(&mut self, t: &Table, row: usize, ctx: &str, col: &str, want: f64, tol: f64) {
        if !t.has(col) {
            self.failures
                .push(format!("{ctx}: column `{col}` missing from points.csv"));
            return;
        }
        let raw = t.raw(row, col);
        match raw.parse::<f64>() {
            Ok(got) => self.rel(ctx, col, got, want, tol),
            Err(_) => self.failures.push(format!(
                "{ctx}: column `{col}`: got {raw:?}, expected {want:e}"
            )),
        }
    }
    pub fn finish(self, what: &str) {
        assert!(
            self.failures.is_empty(),
            "{what}: {} of {} comparisons failed:\n{}",
            self.failures.len(),
            self.checked,
            self.failures.join("\n")
        );
        assert!(self.checked > 0, "{what}: nothing was compared");
    }
}

/// `"k=v, k=v"` of the grid columns of a row, for messages.
pub fn grid_ctx(t: &Table, row: usize, keys: &[&str]) -> String {
    keys.iter()
        .map(|k| format!("{k}={}", t.raw(row, k)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Looks up named per-row parameters (grid columns) as f64.
pub fn grid_values(t: &Table, row: usize, keys: &[&str]) -> HashMap<String, f64> {
    keys.iter()
        .map(|k| (k.to_string(), t.num(row, k)))
        .collect()
}

/// TOML list of floats.
pub fn list(v: &[f64]) -> String {
    format!(
        "[{}]",
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

pub fn path_str(p: &Path) -> String {
    p.display().to_string()
}

// ------------------------------------------------------------ self-tests

/// The general solver reproduces a hand-solvable 1-DOF case (the
/// closed form `sdof`) and a 2×2 system solved by Cramer's rule.
#[test]
fn reference_csolve_matches_hand_solutions() {
    let (m, k, d, cs) = (50.0, 2.0e4, 300.0, 150.0);
    for &f in &[0.3, 3.18, 10.0, 40.0] {
        let w = 2.0 * PI * f;
        let s = C::new(0.0, w);
        let y = C::new(0.005, 0.0);
        // m s² X = −(k + s d)(X − Y) − s c_sky X
        let x = csolve(
            vec![vec![m * s * s + k + s * (d + cs)]],
            vec![(k + s * d) * y],
        )[0];
        let (xc, zc) = sdof(m, k, d, cs, w, y);
        assert!((x - xc).norm() <= 1e-13 * xc.norm(), "f={f}: {x} vs {xc}");
        assert!((x - y - zc).norm() <= 1e-12 * zc.norm(), "f={f}: z");
        let (mx, mz) = sdof_magnitudes(m, k, d, w);
        let (x0, z0) = sdof(m, k, d, 0.0, w, y);
        assert!((x0.norm() / 0.005 - mx).abs() <= 1e-12 * mx);
        assert!((z0.norm() / 0.005 - mz).abs() <= 1e-12 * mz);
    }
    let a = vec![
        vec![C::new(3.0, 1.0), C::new(-1.0, 2.0)],
        vec![C::new(0.5, -4.0), C::new(2.0, 0.0)],
    ];
    let b = vec![C::new(1.0, 1.0), C::new(-2.0, 0.5)];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let x0 = (b[0] * a[1][1] - a[0][1] * b[1]) / det;
    let x1 = (a[0][0] * b[1] - b[0] * a[1][0]) / det;
    let x = csolve(a, b);
    assert!((x[0] - x0).norm() < 1e-14 && (x[1] - x1).norm() < 1e-14);
}

/// Sampled period averages equal the phasor identities: RMS = |P|/√2,
/// mean of a·b = ½Re(A B̄), and for p = −Fż − F²r/k²: mean P0 and
/// RMS √(P0² + |P2|²/2) with P2 = −½FV − ½F²r/k².
#[test]
fn reference_period_averages_match_phasor_identities() {
    let act = Act::new(209.6, 3.0, 35.0, 0.0);
    let f1 = C::new(120.0, -40.0);
    let v1 = C::new(0.07, 0.11);
    let f2 = C::new(-30.0, 85.0);
    let v2 = C::new(-0.02, 0.05);
    assert!((rms(f1) - f1.norm() / 2f64.sqrt()).abs() < 1e-12 * f1.norm());
    let r = act.r_c / (act.k_a * act.k_a);
    let p0 = |f: C, v: C| -0.5 * (f * v.conj()).re - 0.5 * f.norm_sqr() * r;
    let p2 = |f: C, v: C| -0.5 * f * v - 0.5 * f * f * r;
    let m = p0(f1, v1) + p0(f2, v2);
    let q = p2(f1, v1) + p2(f2, v2);
    let (mean, rmsp) = power_stats(&act, &[(f1, v1), (f2, v2)]);
    assert!((mean - m).abs() < 1e-12 * m.abs(), "{mean} vs {m}");
    let want = (m * m + q.norm_sqr() / 2.0).sqrt();
    assert!((rmsp - want).abs() < 1e-12 * want, "{rmsp} vs {want}");
}

/// The cubic means reproduce known moments: mean |sin|³ = 4/(3π);
/// for F0 ≥ F̂, mean (F0 + F̂ sin)³ = F0³ + 3F0F̂²/2; E|g|³ = 2√(2/π);
/// E|m + g|³ = (m³+3m)(1 − 2Φ(−m)) + 2(m²+2)φ(m) at m = 1 (Φ(−1) =
/// 0.15865525393145707) and, for m = 10, m³ + 3m (Φ(−10) < 1e-23).
/// And E|ż| of a harmonic is (2/π)·amplitude.
#[test]
fn reference_cubic_means_match_closed_forms() {
    let h = harmonic_abs_cube_mean(0.0, 1.0);
    assert!((h - 4.0 / (3.0 * PI)).abs() < 1e-12, "{h}");
    let h = harmonic_abs_cube_mean(5000.0, 700.0);
    let want = 5000f64.powi(3) + 1.5 * 5000.0 * 700.0 * 700.0;
    assert!((h - want).abs() < 1e-12 * want);
    // Kinked case against a very fine independent sum (kink at F0 = F̂/2).
    let h = harmonic_abs_cube_mean(500.0, 1000.0);
    let fine = period_mean(1 << 21, |p| (500.0 + 1000.0 * p.sin()).abs().powi(3));
    assert!((h - fine).abs() < 1e-10 * fine, "{h} vs {fine}");

    let g = gauss_abs_cube_mean(0.0, 1.0);
    assert!((g - 2.0 * (2.0 / PI).sqrt()).abs() < 1e-10, "{g}");
    let g = gauss_abs_cube_mean(3.0, 3.0); // m = 1, σ = 3
    let phi1 = (-0.5f64).exp() / (2.0 * PI).sqrt();
    let want = (4.0 * (1.0 - 2.0 * 0.15865525393145707) + 6.0 * phi1) * 27.0;
    assert!((g - want).abs() < 1e-10 * want, "{g} vs {want}");
    let g = gauss_abs_cube_mean(50.0, 5.0); // m = 10
    let want = (1000.0 + 30.0) * 125.0;
    assert!((g - want).abs() < 1e-10 * want, "{g} vs {want}");

    let v = C::new(0.3, -0.4);
    let s = period_mean(1 << 17, |p| at(v, p).abs());
    assert!((s - 2.0 / PI * 0.5).abs() < 1e-10, "{s}");
}

/// Eq. 7 with the GSX20 defaults and F_m = 500 N: L = (C/500)³·0.4·10⁶ in
/// ≈ 5.24·10⁸ in (DESIGN §2's "about 5.2·10⁸ in"; the paper's 6·10⁶ in
/// does not follow from its own formula).
#[test]
fn reference_eq7_stated_figure() {
    let act = Act::new(1.0, 0.0, 1.0, 0.0);
    // hours · E|ż| · 3600 = L in metres
    let l_m = life_hours(&act, 500f64.powi(3), 1.0) * 3600.0;
    let l_in = l_m / INCH;
    let hand = (1230.0 * LBF / 500.0f64).powi(3) * 0.4 * 1e6;
    assert!((l_in - hand).abs() < 1e-9 * hand);
    assert!((l_in / 5.24e8 - 1.0).abs() < 5e-3, "L = {l_in:e} in");
}

/// |Wk| against the check values of ISO 2631-1 quoted in DESIGN §2
/// (three significant digits, so 0.5 % tolerance).
#[test]
fn reference_wk_check_values() {
    for (f, want) in [(1.0, 0.482), (5.0, 1.039), (6.3, 1.054), (16.0, 0.768)] {
        let got = wk_abs(f);
        assert!(
            (got / want - 1.0).abs() < 5e-3,
            "|Wk({f} Hz)| = {got}, table {want}"
        );
    }
}
