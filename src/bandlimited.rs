//! Band-limited random-road response: the outputs of a design when the road
//! carries only the power it has between `f_lo` and `f_hi` (brick-wall: the
//! exact road-velocity spectrum times the band's indicator, none of it
//! outside).
//!
//! The vehicle-state covariance is
//!
//! `P = ∫_{f_lo}^{f_hi} Re(X(f) X(f)ᴴ) G_u(f) df`,
//!
//! `X = (j2πf I − A)⁻¹ b` the state amplitudes per unit road velocity
//! ([`crate::response::state_amplitudes`]) and `G_u` the exact one-sided road-velocity PSD
//! ([`RandomRoad::velocity_psd`], not the fitted filter). The weighted
//! acceleration variance is the same integral of `|Wk|² |c_a X|²`. Every
//! output then follows from `P` exactly as for the full spectrum
//! ([`crate::response::outputs_from_covariance`], with no low-frequency deficit: the band
//! integral already uses the exact spectrum).
//!
//! Quadrature: composite Gauss–Legendre in `ln f` (16 nodes per panel,
//! equal panels of at most 0.1 in `ln f` at level 0). The integrand is
//! analytic on the band (a rational function of `f` times a power law), so
//! the rule converges geometrically; the panel count is doubled until every
//! entry of `P` (relative to `sqrt(P_ii P_jj)`) and the weighted variance
//! change by less than 1e-12 between successive levels, and the finer level
//! is returned. A lightly damped resonance inside the band (ζ ≈ 0.02) needs
//! about three doublings; well damped designs stop at level 1.

use crate::covariance::lyapunov::{spectral_abscissa, LyapunovError};
use crate::model::{Vehicle, VehicleSystem};
use crate::response::{evaluate_columns, Covariance, Evaluation};
use crate::road::RandomRoad;
use crate::statespace::Siso;
use crate::weighting::wk_filter;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Largest state-plus-road-velocity dimension the band-limited solve
/// takes (stack arrays): the full car's 15 states (`model::corners`) and
/// its 4 wheels' road velocities.
pub const MAX_BAND_STATES: usize = 19;
/// Gauss–Legendre nodes per panel.
pub const NODES_PER_PANEL: usize = 16;
/// Largest panel width in `ln f` at level 0.
pub const BASE_PANEL_WIDTH: f64 = 0.1;
/// Relative change between successive levels accepted as converged.
pub const TOLERANCE: f64 = 1e-12;
/// Variance, relative to the largest state variance, below which a state
/// counts as not excited by the road (left out of the convergence test).
pub const UNEXCITED: f64 = 1e-20;
/// Finest level tried (2^MAX_LEVEL times the level-0 panel count).
pub const MAX_LEVEL: usize = 12;
/// Levels whose nodes are precomputed (finer ones are built on demand).
const CACHED_LEVELS: usize = 4;

/// Nodes and weights of the `m`-point Gauss–Legendre rule on [-1, 1]
/// (Newton iteration on the Legendre recurrence; accurate to rounding).
pub fn gauss_legendre(m: usize) -> (Vec<f64>, Vec<f64>) {
    let mut nodes = vec![0.0; m];
    let mut weights = vec![0.0; m];
    for i in 0..m.div_ceil(2) {
        let mut x = (PI * (i as f64 + 0.75) / (m as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=m {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = m as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        let w = 2.0 / ((1.0 - x * x) * dp * dp);
        nodes[i] = -x;
        nodes[m - 1 - i] = x;
        weights[i] = w;
        weights[m - 1 - i] = w;
    }
    (nodes, weights)
}

/// Amplitudes of `ξ = [X; U]` for the road-velocity phasors `U` (the last
/// m entries of `xi`, given): `(jωI − A) X = B U` into the first n, the
/// same solve as [`crate::response::state_amplitudes`], on stack rows,
/// without allocating.
pub fn amplitudes(vehicle: &VehicleSystem, omega: f64, xi: &mut [Complex64]) {
    let (n, e) = (vehicle.order(), vehicle.extended());
    assert!(e <= MAX_BAND_STATES && xi.len() == e);
    let zero = Complex64::new(0.0, 0.0);
    let mut m = [[zero; MAX_BAND_STATES]; MAX_BAND_STATES];
    let (x, u) = xi.split_at_mut(n);
    crate::response::fill_resolvent_system(vehicle, omega, u, &mut m[..n], x);
    crate::linalg::complex_solve_in_place(&mut m[..n], x);
}

/// [`amplitudes`] for several road-velocity phasor vectors at one `ω`
/// (one per independent road process): `jωI − A` is formed and eliminated
/// once, and each `ξ` gets the same bits as its own [`amplitudes`].
pub fn amplitudes_many(
    vehicle: &VehicleSystem,
    omega: f64,
    xis: &mut [[Complex64; MAX_BAND_STATES]],
) {
    let (n, e) = (vehicle.order(), vehicle.extended());
    assert!(e <= MAX_BAND_STATES && xis.len() <= MAX_PROCESSES);
    let Some((first, rest)) = xis.split_first_mut() else {
        return;
    };
    let zero = Complex64::new(0.0, 0.0);
    let mut m = [[zero; MAX_BAND_STATES]; MAX_BAND_STATES];
    let (x, u) = first[..e].split_at_mut(n);
    crate::response::fill_resolvent_system(vehicle, omega, u, &mut m[..n], x);
    let count = 1 + rest.len();
    let mut rhs: [&mut [Complex64]; MAX_PROCESSES] = Default::default();
    rhs[0] = x;
    for (slot, xi) in rhs[1..].iter_mut().zip(rest.iter_mut()) {
        let (x, u) = xi[..e].split_at_mut(n);
        crate::response::fill_input(vehicle, u, x);
        *slot = x;
    }
    crate::linalg::eliminate_many(
        m[..n].as_flattened_mut(),
        MAX_BAND_STATES,
        &mut rhs[..count],
        crate::linalg::Pivoting::COMPLEX,
    );
}

/// Independent road processes [`amplitudes_many`] takes at once (a
/// four-wheel model has at most four).
pub const MAX_PROCESSES: usize = 4;

/// One quadrature node: angular frequency, weight (including `f`, the
/// `ln f` Jacobian and `G_u(f)`), and `|Wk(jω)|²`.
#[derive(Debug, Clone, Copy)]
struct Node {
    omega: f64,
    weight: f64,
    wk2: f64,
}

/// The band-limited covariance of one design.
#[derive(Debug, Clone, PartialEq)]
pub struct BandCovariance {
    /// Covariance of `ξ = [x; u]` (states and road velocities), row-major
    /// (n+m)×(n+m).
    pub p: Vec<f64>,
    /// Variance of the Wk-weighted body acceleration (NaN if not computed).
    pub a_w_var: f64,
    /// Panels of the accepted (finer) level.
    pub panels: usize,
}

/// Quadrature of one band of one road, reusable for many designs: the
/// nodes, road PSD and Wk weights of the first levels are computed once.
#[derive(Debug, Clone)]
pub struct BandQuadrature {
    band: [f64; 2],
    road: RandomRoad,
    wk: Option<Siso>,
    base_panels: usize,
    gl: (Vec<f64>, Vec<f64>),
    levels: Vec<Vec<Node>>,
}

impl BandQuadrature {
    /// The rule for `band` (Hz, `0 < lo < hi`) of `road`; `weighted`
    /// decides whether `a_w_rms` is computed.
    pub fn new(road: &RandomRoad, band: [f64; 2], weighted: bool) -> BandQuadrature {
        assert!(
            band[0] > 0.0 && band[1] > band[0] && band[1].is_finite(),
            "band must satisfy 0 < lo < hi"
        );
        let width = (band[1] / band[0]).ln();
        let mut q = BandQuadrature {
            band,
            road: *road,
            wk: weighted.then(wk_filter),
            base_panels: (width / BASE_PANEL_WIDTH).ceil().max(1.0) as usize,
            gl: gauss_legendre(NODES_PER_PANEL),
            levels: Vec::new(),
        };
        q.levels = (0..CACHED_LEVELS).map(|l| q.build_level(l)).collect();
        q
    }

    /// The band, Hz.
    pub fn band(&self) -> [f64; 2] {
        self.band
    }

    /// The road.
    pub fn road(&self) -> &RandomRoad {
        &self.road
    }

    fn build_level(&self, level: usize) -> Vec<Node> {
        let panels = self.base_panels << level;
        let (a, b) = (self.band[0].ln(), self.band[1].ln());
        let h = (b - a) / panels as f64;
        let (x, w) = &self.gl;
        let mut nodes = Vec::with_capacity(panels * x.len());
        for k in 0..panels {
            let mid = a + (k as f64 + 0.5) * h;
            for (&xi, &wi) in x.iter().zip(w) {
                let f = (mid + 0.5 * h * xi).exp();
                let omega = 2.0 * PI * f;
                let wk2 = self
                    .wk
                    .as_ref()
                    .map_or(0.0, |wk| wk.frequency_response(omega).norm_sqr());
                nodes.push(Node {
                    omega,
                    weight: 0.5 * h * wi * f * self.road.velocity_psd(f),
                    wk2,
                });
            }
        }
        nodes
    }

    /// Sum of one level's rule for `vehicle` (model `model`).
    fn sum(&self, nodes: &[Node], model: &Vehicle, vehicle: &VehicleSystem) -> (Vec<f64>, f64) {
        let (n, e) = (vehicle.order(), vehicle.extended());
        let mut p = vec![0.0; e * e];
        let mut a_w = 0.0;
        let mut xs = [[Complex64::new(0.0, 0.0); MAX_BAND_STATES]; MAX_PROCESSES];
        let processes = model.random_processes();
        // Independent road processes (tracks, axles): their spectra add.
        // Each node's resolvent is eliminated once for up to four of them.
        for (node, first) in nodes.iter().flat_map(|node| {
            (0..processes)
                .step_by(MAX_PROCESSES)
                .map(move |k| (node, k))
        }) {
            let count = (processes - first).min(MAX_PROCESSES);
            for (k, x) in xs[..count].iter_mut().enumerate() {
                model.random_inputs(self.road.speed, node.omega, first + k, &mut x[n..e]);
            }
            amplitudes_many(vehicle, node.omega, &mut xs[..count]);
            for x in &xs[..count] {
                for i in 0..e {
                    for j in i..e {
                        p[i * e + j] += node.weight * (x[i] * x[j].conj()).re;
                    }
                }
                if self.wk.is_some() {
                    let acc: Complex64 = vehicle
                        .signal(0)
                        .iter()
                        .zip(x.iter())
                        .map(|(c, xi)| xi * *c)
                        .sum();
                    a_w += node.weight * node.wk2 * acc.norm_sqr();
                }
            }
        }
        for i in 0..e {
            for j in 0..i {
                p[i * e + j] = p[j * e + i];
            }
        }
        (p, a_w)
    }

    fn level_sum(&self, level: usize, model: &Vehicle, vehicle: &VehicleSystem) -> (Vec<f64>, f64) {
        match self.levels.get(level) {
            Some(nodes) => self.sum(nodes, model, vehicle),
            None => self.sum(&self.build_level(level), model, vehicle),
        }
    }

    /// Band-limited covariance of a (stable) vehicle, doubling the panel
    /// count until converged. `Err` if it does not converge by
    /// [`MAX_LEVEL`] or produces non-finite values.
    pub fn covariance(
        &self,
        model: &Vehicle,
        vehicle: &VehicleSystem,
    ) -> Result<BandCovariance, String> {
        let e = vehicle.extended();
        // Convergence is judged on what the outputs read: the states, and
        // the road velocities too where they feed through.
        let n = if vehicle.has_feedthrough() {
            e
        } else {
            vehicle.order()
        };
        let (mut p, mut a_w) = self.level_sum(0, model, vehicle);
        for level in 1..=MAX_LEVEL {
            let (p2, a_w2) = self.level_sum(level, model, vehicle);
            if p2.iter().any(|v| !v.is_finite()) || !a_w2.is_finite() {
                return Err("non-finite band-limited covariance".into());
            }
            // A state the road does not excite (the full car's warp on
            // identical tracks) holds rounding residue, 1e-30 of the others'
            // variances, that never converges: it is left out. No excited
            // state of a car in SI units is 1e-20 of another.
            let largest = (0..n).map(|i| p2[i * e + i]).fold(0.0, f64::max);
            let excited = |i: usize| p2[i * e + i] > UNEXCITED * largest;
            let converged = (0..n).filter(|&i| excited(i)).all(|i| {
                (0..n).filter(|&j| excited(j)).all(|j| {
                    let scale = (p2[i * e + i] * p2[j * e + j]).abs().sqrt();
                    (p2[i * e + j] - p[i * e + j]).abs() <= TOLERANCE * scale
                })
            }) && (a_w2 - a_w).abs() <= TOLERANCE * a_w2.abs();
            p = p2;
            a_w = a_w2;
            if converged {
                return Ok(BandCovariance {
                    p,
                    a_w_var: if self.wk.is_some() { a_w } else { f64::NAN },
                    panels: self.base_panels << level,
                });
            }
        }
        Err(format!(
            "band-limited quadrature over [{}, {}] Hz did not converge with {} panels",
            self.band[0],
            self.band[1],
            self.base_panels << MAX_LEVEL
        ))
    }

    /// All outputs of `vehicle` on the band-limited road. Unstable systems
    /// have no stationary response and give [`Evaluation::Unstable`].
    pub fn response(&self, model: &Vehicle, vehicle: &VehicleSystem) -> Evaluation {
        if vehicle.extended() > MAX_BAND_STATES {
            return Evaluation::Invalid("vehicle model too large".into());
        }
        let abscissa = match model.wheels() {
            Some(w) => crate::model::wheels::stability_abscissa(&w, vehicle),
            None => spectral_abscissa(vehicle.a_mat().as_ref()),
        };
        match abscissa {
            Ok(re) if re < 0.0 => {}
            Ok(_) | Err(LyapunovError::NotStable { .. }) => return Evaluation::Unstable,
            Err(e) => return Evaluation::Invalid(e.to_string()),
        }
        match self.covariance(model, vehicle) {
            Ok(c) => {
                let a_w_rms = if c.a_w_var.is_nan() {
                    f64::NAN
                } else {
                    c.a_w_var.max(0.0).sqrt()
                };
                let e = vehicle.extended();
                let moments = Covariance {
                    p: &c.p,
                    dim: e,
                    stride: e,
                    a_w_rms,
                };
                evaluate_columns(vehicle, model.columns(), &moments)
            }
            Err(reason) => Evaluation::Invalid(reason),
        }
    }
}

/// Band-limited outputs of a design (random roads only): a one-off
/// [`BandQuadrature`]. `weighted` decides whether `a_w_rms` is computed.
pub fn band_response(design: &crate::Design, band: [f64; 2], weighted: bool) -> Evaluation {
    let Some(road) = design.road().random_road() else {
        return Evaluation::Invalid("band-limited outputs need a random road".into());
    };
    let system = design.vehicle().state_space(design.actuator());
    BandQuadrature::new(&road, band, weighted).response(design.vehicle(), &system)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::actuator::Actuator;
    use crate::model::quarter::QuarterCar;
    use crate::response::state_amplitudes;

    #[test]
    fn amplitudes_match_the_library_solve() {
        let actuator = Actuator {
            motor_constant: 209.6,
            coil_resistance: 3.0,
            load_resistance: 35.0,
            skyhook_gain: 800.0,
            damping_multiplier: 1.0,
            ..Actuator::default()
        };
        let sys = QuarterCar::paper().state_space(&actuator);
        let mut x = [Complex64::new(0.0, 0.0); 5];
        let one = Complex64::new(1.0, 0.0);
        for omega in [0.3, 7.5, 71.7, 400.0] {
            x[4] = one;
            amplitudes(&sys, omega, &mut x);
            let reference = state_amplitudes(&sys, omega, &[one]);
            for (a, b) in x.iter().zip(&reference) {
                assert!((a - b).norm() <= 1e-14 * b.norm().max(1e-300), "{a} vs {b}");
            }
        }
    }

    #[test]
    fn gauss_legendre_is_exact_for_polynomials() {
        let (x, w) = gauss_legendre(16);
        assert!((w.iter().sum::<f64>() - 2.0).abs() < 1e-14);
        for k in 0..32 {
            let exact = if k % 2 == 1 {
                0.0
            } else {
                2.0 / (k + 1) as f64
            };
            let got: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(k)).sum();
            assert!((got - exact).abs() < 1e-14, "x^{k}: {got} vs {exact}");
        }
    }
}
