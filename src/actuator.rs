//! Regenerative actuator: a DC linear machine on a load resistance, optionally
//! commanded with a linear skyhook term (paper Sections IV–V, DESIGN.md §2).
//!
//! `F = -n c_e (v1 - v2) - c_sky v1`, `c_e = k_a² / (r_c + R)`, current
//! `i = F / k_a`, electrical power delivered to the load/storage
//! `p = -F (v1 - v2) - i² r_c`. With `c_sky = 0` this is exactly the power in
//! `R`; with `c_sky > 0` its mean is the net harvested power and may be
//! negative (the bus supplies the actuator). `n` is the paper's damping
//! multiplier (its Section VI uses `c = n c_eq`).

/// Electrical and control parameters of one actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuator {
    /// Motor constant `k_a`, N/A (= V·s/m).
    pub motor_constant: f64,
    /// Coil resistance `r_c`, Ω.
    pub coil_resistance: f64,
    /// Load resistance `R`, Ω (or the resistance a converter emulates).
    pub load_resistance: f64,
    /// Skyhook gain `c_sky`, N·s/m (force `-c_sky v1` on the body).
    pub skyhook_gain: f64,
    /// Damping multiplier `n` on the electrical damping, dimensionless.
    pub damping_multiplier: f64,
}

impl Actuator {
    /// Electrical damping `n k_a² / (r_c + R)`, N·s/m.
    pub fn electrical_damping(&self) -> f64 {
        self.damping_multiplier * self.motor_constant.powi(2)
            / (self.coil_resistance + self.load_resistance)
    }

    /// Why these parameters are not a physical actuator, if they are not.
    pub fn invalidity(&self) -> Option<String> {
        let finite = [
            self.motor_constant,
            self.coil_resistance,
            self.load_resistance,
            self.skyhook_gain,
            self.damping_multiplier,
        ]
        .iter()
        .all(|v| v.is_finite());
        if !finite {
            return Some("non-finite actuator parameter".into());
        }
        if self.motor_constant <= 0.0 {
            return Some("actuator.motor_constant must be > 0".into());
        }
        if self.coil_resistance < 0.0 || self.load_resistance < 0.0 {
            return Some("actuator resistances must be >= 0".into());
        }
        if self.coil_resistance + self.load_resistance <= 0.0 {
            return Some("coil_resistance + load_resistance must be > 0".into());
        }
        if self.skyhook_gain < 0.0 || self.damping_multiplier < 0.0 {
            return Some("skyhook_gain and damping_multiplier must be >= 0".into());
        }
        None
    }

    /// Force as a linear form of `(v1, v2)`: `F = f_body v1 + f_wheel v2`.
    pub fn force_coefficients(&self) -> (f64, f64) {
        let ce = self.electrical_damping();
        (-(ce + self.skyhook_gain), ce)
    }

    /// Quadratic form `Q` (symmetric) of the instantaneous electrical power
    /// `p = xᵀ Q x`, given the force row `f` (F = f·x) and the relative
    /// velocity row `g` (v1 - v2 = g·x) over the same state vector, written
    /// row-major into `q` (n×n).
    pub fn power_form(&self, f: &[f64], g: &[f64], q: &mut [f64]) {
        let n = f.len();
        let loss = self.coil_resistance / self.motor_constant.powi(2);
        for i in 0..n {
            for j in 0..n {
                q[i * n + j] = -0.5 * (f[i] * g[j] + g[i] * f[j]) - loss * f[i] * f[j];
            }
        }
    }
}
