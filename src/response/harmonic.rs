//! Harmonic steady state: RMS over one period, mean power over one period.

use super::outputs::{evaluate_columns, Distribution, Evaluation, Moments};
use crate::covariance::lyapunov::{spectral_abscissa, LyapunovError};
use crate::model::{OutputSet, Vehicle, VehicleSystem};
use crate::road::HarmonicRoad;
use crate::statespace::Siso;
use num_complex::Complex64;
use std::f64::consts::{PI, SQRT_2};

/// Fills `(jωI − A) X = B U` into `m` (rows of at least n entries) and
/// `rhs` (n entries), for the road-velocity phasors `u` (m entries).
pub(crate) fn fill_resolvent_system<R: AsMut<[Complex64]>>(
    vehicle: &VehicleSystem,
    omega: f64,
    u: &[Complex64],
    m: &mut [R],
    rhs: &mut [Complex64],
) {
    let n = vehicle.order();
    let s = Complex64::new(0.0, omega);
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.as_mut()[..n].iter_mut().enumerate() {
            *v = if i == j { s } else { Complex64::new(0.0, 0.0) } - vehicle.a(i, j);
        }
    }
    fill_input(vehicle, u, rhs);
}

/// `B U` into `rhs` (the right-hand side [`fill_resolvent_system`] writes).
pub(crate) fn fill_input(vehicle: &VehicleSystem, u: &[Complex64], rhs: &mut [Complex64]) {
    for (i, r) in rhs.iter_mut().enumerate() {
        *r = Complex64::new(0.0, 0.0);
        for (k, uk) in u.iter().enumerate() {
            *r += uk * vehicle.b(i, k);
        }
    }
}

/// Complex state amplitudes `X` of the steady state under the road
/// velocities `u_k = Re(U_k e^{jωt})`: `(jωI − A) X = B U`.
pub fn state_amplitudes(vehicle: &VehicleSystem, omega: f64, u: &[Complex64]) -> Vec<Complex64> {
    let n = vehicle.order();
    let mut m = vec![vec![Complex64::new(0.0, 0.0); n]; n];
    let mut x = vec![Complex64::new(0.0, 0.0); n];
    fill_resolvent_system(vehicle, omega, u, &mut m, &mut x);
    let mut flat = m.concat();
    crate::linalg::eliminate(&mut flat, n, &mut x, crate::linalg::Pivoting::COMPLEX);
    x
}

/// The road-velocity phasors of a harmonic road on `model`: amplitude
/// `ωY` at every wheel, phased by the road's mode.
pub fn harmonic_inputs(model: &Vehicle, road: &HarmonicRoad, out: &mut [Complex64]) {
    let omega = 2.0 * PI * road.frequency;
    model.harmonic_inputs(road.mode, out);
    // y = Y sin ωt = Re(-jY e^{jωt}); magnitudes and powers do not depend
    // on the phase reference, so take u = ẏ with amplitude ωY.
    for u in out.iter_mut() {
        *u *= omega * road.amplitude;
    }
}

/// Steady-state harmonic outputs: RMS over one period, mean power over one
/// period (general route: eigenvalues for stability, heap work arrays).
pub fn harmonic_response(
    model: &Vehicle,
    vehicle: &VehicleSystem,
    road: &HarmonicRoad,
    weighting: Option<&Siso>,
) -> Evaluation {
    match spectral_abscissa(vehicle.a_mat().as_ref()) {
        Ok(max_re) if max_re < 0.0 => {}
        Ok(_) | Err(LyapunovError::NotStable { .. }) => return Evaluation::Unstable,
        Err(e) => return Evaluation::Invalid(e.to_string()),
    }
    let omega = 2.0 * PI * road.frequency;
    let mut u = vec![Complex64::new(0.0, 0.0); vehicle.inputs];
    harmonic_inputs(model, road, &mut u);
    let mut xi = state_amplitudes(vehicle, omega, &u);
    xi.extend_from_slice(&u);
    let wk_gain = weighting.map(|w| w.frequency_response(omega).norm());
    harmonic_outputs(vehicle, model.columns(), &xi, wk_gain)
}

/// The steady state with amplitudes `ξ = [X; U]` as [`Moments`].
struct Phasors<'a> {
    xi: &'a [Complex64],
    wk_gain: Option<f64>,
    accel_rms: f64,
}

impl Phasors<'_> {
    fn amplitude(&self, row: &[f64]) -> Complex64 {
        row.iter().zip(self.xi).map(|(r, xi)| xi * *r).sum()
    }
}

impl Moments for Phasors<'_> {
    fn rms(&self, row: &[f64]) -> f64 {
        self.amplitude(row).norm() / SQRT_2
    }

    /// `p(t) = p0 + Re(p2 e^{2jωt})` with `p0 = ½ Re(ξᴴ Q ξ)`, `p2 = ½ ξᵀ Q ξ`.
    fn power(&self, q: &[f64]) -> (f64, f64) {
        let e = self.xi.len();
        let (mut xhqx, mut xtqx) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
        for i in 0..e {
            for j in 0..e {
                let x = self.xi;
                xhqx += x[i].conj() * x[j] * q[i * e + j];
                xtqx += x[i] * x[j] * q[i * e + j];
            }
        }
        let p0 = 0.5 * xhqx.re;
        let p2 = 0.5 * xtqx.norm();
        (p0, p0 * p0 + 0.5 * p2 * p2)
    }

    fn weighted_rms(&self) -> f64 {
        self.wk_gain.map_or(f64::NAN, |g| g * self.accel_rms)
    }

    fn distribution(&self) -> Distribution {
        Distribution::Sinusoid
    }
}

/// Outputs of the steady state with amplitudes `ξ = [X; U]` and Wk's gain
/// `|Wk(jω)|` (None: not computed).
pub(crate) fn harmonic_outputs(
    vehicle: &VehicleSystem,
    columns: OutputSet,
    xi: &[Complex64],
    wk_gain: Option<f64>,
) -> Evaluation {
    let mut m = Phasors {
        xi,
        wk_gain,
        accel_rms: 0.0,
    };
    m.accel_rms = m.rms(vehicle.signal(0));
    evaluate_columns(vehicle, columns, &m)
}
