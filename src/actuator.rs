//! Regenerative actuator: a DC linear machine on a load resistance, optionally
//! commanded with a linear skyhook term (paper Sections IV–V, DESIGN.md §2).
//!
//! `F = -n c_e (v1 - v2) - c_sky v1`, `c_e = k_a² / (r_c + R)`, current
//! `i = F / k_a`, electrical power delivered to the load/storage
//! `p = -F (v1 - v2) - i² r_c`. With `c_sky = 0` this is exactly the power in
//! `R`; with `c_sky > 0` its mean is the net harvested power and may be
//! negative (the bus supplies the actuator). `n` is the paper's damping
//! multiplier (its Section VI uses `c = n c_eq`).

use crate::model::ActuatorSignals;

/// Electrical, control and life parameters of one actuator.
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
    /// Roller-screw dynamic load rating `C`, N (GSX20: 1230 lbf).
    pub dynamic_load_rating: f64,
    /// Roller-screw lead `S`, m (GSX20: 0.4 in).
    pub lead: f64,
    /// Static preload `F_0` the screw carries, N.
    pub preload: f64,
}

impl Default for Actuator {
    /// The paper's GSX20 on a 35 Ω load (k_a = 209.6 N/A), no coil
    /// resistance, no skyhook, n = 1, no preload.
    fn default() -> Self {
        Actuator {
            motor_constant: 209.6,
            coil_resistance: 0.0,
            load_resistance: 35.0,
            skyhook_gain: 0.0,
            damping_multiplier: 1.0,
            dynamic_load_rating: crate::life::GSX20_DYNAMIC_LOAD_RATING,
            lead: crate::life::GSX20_LEAD,
            preload: 0.0,
        }
    }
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
            self.dynamic_load_rating,
            self.lead,
            self.preload,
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
        if self.dynamic_load_rating <= 0.0 || self.lead <= 0.0 {
            return Some("actuator.dynamic_load_rating and actuator.lead must be > 0".into());
        }
        None
    }

    /// The actuator's entry of a system: its force and stroke-velocity
    /// signal indices with its travel-life rating.
    pub fn signals(&self, force: usize, stroke_velocity: usize) -> ActuatorSignals {
        ActuatorSignals {
            force,
            stroke_velocity,
            dynamic_load_rating: self.dynamic_load_rating,
            lead: self.lead,
            preload: self.preload,
            coil_loss: self.coil_resistance / self.motor_constant.powi(2),
        }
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
        if let (Ok(f), Ok(g)) = (<&[f64; 5]>::try_from(f), <&[f64; 5]>::try_from(g)) {
            // The quarter car's ξ (once per design point): unrolled.
            return self.power_form_fixed(f, g, q);
        }
        let loss = self.coil_resistance / self.motor_constant.powi(2);
        for i in 0..n {
            for j in 0..n {
                q[i * n + j] = -0.5 * (f[i] * g[j] + g[i] * f[j]) - loss * f[i] * f[j];
            }
        }
    }

    /// [`Actuator::power_form`] with the length known at compile time (the
    /// same arithmetic per entry).
    fn power_form_fixed<const N: usize>(&self, f: &[f64; N], g: &[f64; N], q: &mut [f64]) {
        let loss = self.coil_resistance / self.motor_constant.powi(2);
        for (i, row) in q[..N * N].chunks_exact_mut(N).enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = -0.5 * (f[i] * g[j] + g[i] * f[j]) - loss * f[i] * f[j];
            }
        }
    }
}
