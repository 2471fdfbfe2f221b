//! Outputs of one design point (DESIGN.md §2), from the stationary covariance
//! of a random-road response or from the steady state of a harmonic one.

use crate::covariance::kinematic::KinematicQuarter;
use crate::covariance::lyapunov::{solve_lyapunov, spectral_abscissa, LyapunovError};
use crate::covariance::structured::{
    is_hurwitz, solve_blocks, BlockCovariance, Environment, Workspace,
};
use crate::linalg::solve_dense_in_place;
use crate::model::VehicleSystem;
use crate::road::{HarmonicRoad, RandomRoad};
use crate::statespace::Siso;
use crate::weighting::{wk_filter, wk_response};
use faer::Mat;
use num_complex::Complex64;
use std::f64::consts::{PI, SQRT_2};

/// Output column names, in CSV order (after `stable`).
pub const OUTPUT_NAMES: [&str; 9] = [
    "a_rms",
    "a_w_rms",
    "tire_defl_rms",
    "tire_load_ratio",
    "travel_rms",
    "rel_vel_rms",
    "force_rms",
    "power_mean",
    "power_rms",
];

/// Stationary outputs of a stable design point (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// RMS body acceleration, m/s².
    pub a_rms: f64,
    /// ISO 2631-1 Wk-weighted RMS body acceleration, m/s² (NaN if not computed).
    pub a_w_rms: f64,
    /// RMS dynamic tire deflection, m.
    pub tire_defl_rms: f64,
    /// RMS dynamic tire load over static tire load, –.
    pub tire_load_ratio: f64,
    /// RMS suspension deflection, m.
    pub travel_rms: f64,
    /// RMS relative velocity, m/s.
    pub rel_vel_rms: f64,
    /// RMS actuator force, N.
    pub force_rms: f64,
    /// Mean electrical power (net; negative = consumes), W.
    pub power_mean: f64,
    /// RMS of the instantaneous electrical power, W.
    pub power_rms: f64,
}

impl Outputs {
    /// Values in the order of [`OUTPUT_NAMES`].
    pub fn values(&self) -> [f64; 9] {
        [
            self.a_rms,
            self.a_w_rms,
            self.tire_defl_rms,
            self.tire_load_ratio,
            self.travel_rms,
            self.rel_vel_rms,
            self.force_rms,
            self.power_mean,
            self.power_rms,
        ]
    }

    /// The value of the output column `name`.
    pub fn get(&self, name: &str) -> Option<f64> {
        let i = OUTPUT_NAMES.iter().position(|n| *n == name)?;
        Some(self.values()[i])
    }
}

/// Result of evaluating one design point.
#[derive(Debug, Clone, PartialEq)]
pub enum Evaluation {
    /// Stable point with its outputs.
    Stable(Outputs),
    /// Some eigenvalue of A has non-negative real part.
    Unstable,
    /// Parameters are not physical (reason given).
    Invalid(String),
    /// Stable, but no route reached the stated accuracy
    /// ([`ACCURACY`]); the outputs are withheld (reason given).
    IllConditioned(String),
}

/// Relative accuracy every written output is held to: the fast kernel's
/// result is accepted when its accuracy check passes, otherwise the
/// accurate route's, otherwise the point is [`Evaluation::IllConditioned`].
pub const ACCURACY: f64 = 1e-6;

impl Evaluation {
    /// The CSV `status`: `ok`, `unstable`, `invalid` or `ill_conditioned`.
    pub fn status(&self) -> &'static str {
        match self {
            Evaluation::Stable(_) => "ok",
            Evaluation::Unstable => "unstable",
            Evaluation::Invalid(_) => "invalid",
            Evaluation::IllConditioned(_) => "ill_conditioned",
        }
    }

    /// The CSV `stable`: every eigenvalue of A has negative real part.
    pub fn is_stable(&self) -> bool {
        matches!(self, Evaluation::Stable(_) | Evaluation::IllConditioned(_))
    }

    /// The outputs, if the point is stable.
    pub fn outputs(&self) -> Option<&Outputs> {
        match self {
            Evaluation::Stable(o) => Some(o),
            _ => None,
        }
    }
}

/// Largest vehicle model the allocation-free output kernels accept.
pub const MAX_VEHICLE_STATES: usize = 16;

/// `r P rᵀ` for a row-major n×n `p`.
fn quad(row: &[f64], p: &[f64]) -> f64 {
    let n = row.len();
    if n == 4 {
        return quad_fixed::<4>(row, p);
    }
    let mut acc = 0.0;
    for i in 0..n {
        let pi = &p[i * n..(i + 1) * n];
        let s: f64 = row.iter().zip(pi).map(|(r, v)| r * v).sum();
        acc += row[i] * s;
    }
    acc
}

/// [`quad`] with the order known at compile time (unrolled, no bounds checks).
fn quad_fixed<const N: usize>(row: &[f64], p: &[f64]) -> f64 {
    let row: &[f64; N] = row.try_into().expect("row of length N");
    let mut acc = 0.0;
    for (i, pi) in p[..N * N].chunks_exact(N).enumerate() {
        let s: f64 = row.iter().zip(pi).map(|(r, v)| r * v).sum();
        acc += row[i] * s;
    }
    acc
}

/// Mean and mean square of `p = xᵀ Q x` for zero-mean Gaussian `x` with
/// covariance `P` (both row-major n×n): `E[p] = tr(QP)`,
/// `E[p²] = 2 tr((QP)²) + tr(QP)²`.
fn quadratic_moments(q: &[f64], p: &[f64], n: usize) -> (f64, f64) {
    if n == 4 {
        return quadratic_moments_fixed::<4>(q, p);
    }
    let mut storage = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
    let m = &mut storage[..n * n];
    for i in 0..n {
        for j in 0..n {
            m[i * n + j] = (0..n).map(|k| q[i * n + k] * p[k * n + j]).sum();
        }
    }
    let trace: f64 = (0..n).map(|i| m[i * n + i]).sum();
    let mut trace_sq = 0.0;
    for i in 0..n {
        for j in 0..n {
            trace_sq += m[i * n + j] * m[j * n + i];
        }
    }
    (trace, 2.0 * trace_sq + trace * trace)
}

/// [`quadratic_moments`] with the order known at compile time.
fn quadratic_moments_fixed<const N: usize>(q: &[f64], p: &[f64]) -> (f64, f64) {
    let (q, p) = (&q[..N * N], &p[..N * N]);
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..N).map(|k| q[i * N + k] * p[k * N + j]).sum();
        }
    }
    let trace: f64 = (0..N).map(|i| m[i][i]).sum();
    let trace_sq: f64 = (0..N * N).map(|k| m[k / N][k % N] * m[k % N][k / N]).sum();
    (trace, 2.0 * trace_sq + trace * trace)
}

/// The vehicle driven by a road shaping filter (unit white noise in), with
/// the weighting filter on the body acceleration: `x = [x_v, x_road, x_w]`.
/// Returns A and the noise input column.
pub fn augmented_system(
    vehicle: &VehicleSystem,
    road: &Siso,
    weighting: Option<&Siso>,
) -> (Mat<f64>, Vec<f64>) {
    let (nv, nf) = (vehicle.order(), road.order());
    let nw = weighting.map_or(0, Siso::order);
    let n = nv + nf + nw;
    let mut a = Mat::zeros(n, n);
    let mut noise = vec![0.0; n];
    for i in 0..nv {
        let bi = vehicle.b[i];
        for j in 0..nv {
            a[(i, j)] = vehicle.a(i, j);
        }
        for j in 0..nf {
            a[(i, nv + j)] = bi * road.c[j];
        }
        noise[i] = bi * road.d;
    }
    for i in 0..nf {
        for j in 0..nf {
            a[(nv + i, nv + j)] = road.a[(i, j)];
        }
        noise[nv + i] = road.b[i];
    }
    if let Some(w) = weighting {
        let o = nv + nf;
        for i in 0..nw {
            for j in 0..nv {
                a[(o + i, j)] = w.b[i] * vehicle.body_accel[j];
            }
            for j in 0..nw {
                a[(o + i, o + j)] = w.a[(i, j)];
            }
        }
    }
    (a, noise)
}

/// Stationary random-road outputs by the general route: one dense Lyapunov
/// solve `A P + P Aᵀ + b bᵀ = 0` of the whole augmented system (faer).
/// This is the reference the structured kernel is validated against.
pub fn random_response(
    vehicle: &VehicleSystem,
    road: &RandomRoad,
    weighting: Option<&Siso>,
) -> Evaluation {
    if vehicle.order() > MAX_VEHICLE_STATES {
        return Evaluation::Invalid("vehicle model too large".into());
    }
    let deficit = road.low_frequency_deficit();
    let filter = road.shaping_filter();
    let (a, noise) = augmented_system(vehicle, &filter, weighting);
    let n = a.nrows();
    let q = Mat::from_fn(n, n, |i, j| noise[i] * noise[j]);
    let p = match solve_lyapunov(a.as_ref(), q.as_ref()) {
        Ok(p) => p,
        Err(LyapunovError::NotStable { .. }) => return Evaluation::Unstable,
        Err(e) => return Evaluation::Invalid(e.to_string()),
    };
    let nv = vehicle.order();
    let p_vv: Vec<f64> = (0..nv * nv).map(|k| p[(k / nv, k % nv)]).collect();
    let a_w_var = match weighting {
        Some(w) => {
            let o = nv + filter.order();
            let nw = w.order();
            let p_ww: Vec<f64> = (0..nw * nw).map(|k| p[(o + k / nw, o + k % nw)]).collect();
            quad(&w.c, &p_ww)
        }
        None => f64::NAN,
    };
    outputs_from_covariance(vehicle, &p_vv, a_w_var, deficit)
}

/// Outputs from the vehicle-block covariance `p_vv` of the fitted road
/// (row-major), the weighted-acceleration variance (NaN when not computed)
/// and the road-velocity variance the fit misses at very low frequency
/// ([`RandomRoad::low_frequency_deficit`]), which enters as the quasi-static
/// response `x_dc x_dcᵀ`, `x_dc = −A⁻¹ b`. (Wk's DC gain is zero, so
/// `a_w_rms` needs no such term.)
pub fn outputs_from_covariance(
    vehicle: &VehicleSystem,
    p_vv: &[f64],
    a_w_var: f64,
    low_frequency_deficit: f64,
) -> Evaluation {
    let n = vehicle.order();
    let mut storage = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
    let p = if low_frequency_deficit == 0.0 {
        &p_vv[..n * n]
    } else {
        let p = &mut storage[..n * n];
        p.copy_from_slice(&p_vv[..n * n]);
        let mut x_dc = [0.0; MAX_VEHICLE_STATES];
        for (x, b) in x_dc.iter_mut().zip(&vehicle.b) {
            *x = -b;
        }
        match KinematicQuarter::from_row_major(&vehicle.a) {
            Some(q) => {
                let x = q.shifted_solve(0.0, [x_dc[0], x_dc[1], x_dc[2], x_dc[3]]);
                x_dc[..4].copy_from_slice(&x);
            }
            None => {
                let mut m = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
                m[..n * n].copy_from_slice(&vehicle.a);
                solve_dense_in_place(&mut m[..n * n], &mut x_dc[..n], n);
            }
        }
        for i in 0..n {
            for j in 0..n {
                p[i * n + j] += x_dc[i] * x_dc[j] * low_frequency_deficit;
            }
        }
        p
    };
    let rms = |row: &[f64]| quad(row, p).max(0.0).sqrt();
    let (mean, mean_sq) = quadratic_moments(&vehicle.power, p, n);
    let a_w_rms = if a_w_var.is_nan() {
        f64::NAN
    } else {
        a_w_var.max(0.0).sqrt()
    };
    finish(vehicle, rms, a_w_rms, mean, mean_sq)
}

/// Road environments an [`Evaluator`] keeps.
const ROAD_CACHE: usize = 16;

/// What to compute for each design point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EvalOptions {
    /// Compute `a_w_rms` (ISO 2631-1 Wk: 8 more states per point). Without
    /// it the column is left empty.
    pub weighted_acceleration: bool,
}

impl Default for EvalOptions {
    fn default() -> Self {
        EvalOptions {
            weighted_acceleration: true,
        }
    }
}

/// The structured fast path with its per-thread state: the fixed filters'
/// precomputation for the last road seen, and all work arrays.
#[derive(Debug, Default)]
pub struct Evaluator {
    options: EvalOptions,
    /// Environments of the roads seen most recently (a grid that sweeps
    /// the road, e.g. `road.speed` as its fastest axis, cycles through a
    /// few): road, weighting flag, environment, low-frequency deficit.
    envs: Vec<(RandomRoad, bool, Environment, f64)>,
    ws: Workspace,
    cov: BlockCovariance,
    system: VehicleSystem,
    /// Routh–Hurwitz work arrays of the harmonic path.
    routh: (Vec<f64>, Vec<f64>),
}

impl Evaluator {
    /// An evaluator computing every output.
    pub fn new() -> Self {
        Self::default()
    }

    /// An evaluator with the given options.
    pub fn with_options(options: EvalOptions) -> Self {
        Evaluator {
            options,
            ..Self::default()
        }
    }

    /// The options this evaluator applies.
    pub fn options(&self) -> EvalOptions {
        self.options
    }

    /// Random-road outputs of the vehicle in [`Evaluator::system`] (filled by
    /// the model's `state_space_into`) on `road`.
    pub fn random_response(&mut self, road: &RandomRoad) -> Evaluation {
        let weighted = self.options.weighted_acceleration;
        let cached = self
            .envs
            .iter()
            .position(|(r, w, _, _)| r == road && *w == weighted);
        let slot = match cached {
            Some(i) => i,
            None => {
                let wk = weighted.then(wk_filter);
                let env = match Environment::new(&road.shaping_filter(), wk.as_ref()) {
                    Ok(env) => env,
                    Err(e) => return Evaluation::Invalid(e.to_string()),
                };
                if self.envs.len() == ROAD_CACHE {
                    self.envs.remove(0);
                }
                self.envs
                    .push((*road, weighted, env, road.low_frequency_deficit()));
                self.envs.len() - 1
            }
        };
        let (_, _, env, deficit) = &self.envs[slot];
        let sys = &self.system;
        if sys.order() > MAX_VEHICLE_STATES {
            return Evaluation::Invalid("vehicle model too large".into());
        }
        if !solve_blocks(
            env,
            &sys.a,
            &sys.b,
            &sys.body_accel,
            &mut self.ws,
            &mut self.cov,
        ) {
            return Evaluation::Unstable;
        }
        outputs_from_covariance(sys, &self.cov.p_vv, self.cov.a_w_var, *deficit)
    }

    /// Harmonic steady-state outputs of the vehicle in [`Evaluator::system`]
    /// on `road` (as [`harmonic_response`], allocation-free): stability by
    /// the Routh–Hurwitz test of the random-road kernel, the state
    /// amplitudes by a complex solve on the stack, and Wk from its section
    /// formulas ([`wk_response`]).
    pub fn harmonic_response(&mut self, road: &HarmonicRoad) -> Evaluation {
        let sys = &self.system;
        let n = sys.order();
        if n > MAX_VEHICLE_STATES {
            return Evaluation::Invalid("vehicle model too large".into());
        }
        let (poly, tmp) = &mut self.routh;
        if !is_hurwitz(&sys.a, n, poly, tmp) {
            return Evaluation::Unstable;
        }
        let omega = 2.0 * PI * road.frequency;
        let zero = Complex64::new(0.0, 0.0);
        let mut m = [[zero; MAX_VEHICLE_STATES]; MAX_VEHICLE_STATES];
        let mut x = [zero; MAX_VEHICLE_STATES];
        let u = Complex64::new(omega * road.amplitude, 0.0);
        fill_resolvent_system(sys, omega, u, &mut m[..n], &mut x[..n]);
        crate::linalg::complex_solve_in_place(&mut m[..n], &mut x[..n]);
        let wk_gain = self
            .options
            .weighted_acceleration
            .then(|| wk_response(omega).norm());
        harmonic_outputs(sys, &x[..n], wk_gain)
    }

    /// The vehicle system buffer that the next evaluation uses.
    pub fn system_mut(&mut self) -> &mut VehicleSystem {
        &mut self.system
    }

    /// The vehicle system buffer.
    pub fn system(&self) -> &VehicleSystem {
        &self.system
    }
}

fn finish(
    vehicle: &VehicleSystem,
    rms: impl Fn(&[f64]) -> f64,
    a_w_rms: f64,
    power_mean: f64,
    power_mean_sq: f64,
) -> Evaluation {
    let tire_defl_rms = rms(&vehicle.tire_deflection);
    let out = Outputs {
        a_rms: rms(&vehicle.body_accel),
        a_w_rms,
        tire_defl_rms,
        tire_load_ratio: tire_defl_rms * vehicle.tire_load_per_deflection,
        travel_rms: rms(&vehicle.travel),
        rel_vel_rms: rms(&vehicle.relative_velocity),
        force_rms: rms(&vehicle.force),
        power_mean,
        power_rms: power_mean_sq.max(0.0).sqrt(),
    };
    let all_finite = out
        .values()
        .iter()
        .enumerate()
        .all(|(i, v)| v.is_finite() || (i == 1 && v.is_nan()));
    if all_finite {
        Evaluation::Stable(out)
    } else {
        Evaluation::Invalid("non-finite output".into())
    }
}

/// Fills `(jωI − A) X = b U` into `m` (rows of at least n entries) and
/// `rhs` (n entries).
pub(crate) fn fill_resolvent_system<R: AsMut<[Complex64]>>(
    vehicle: &VehicleSystem,
    omega: f64,
    u: Complex64,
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
    for (r, b) in rhs.iter_mut().zip(&vehicle.b) {
        *r = u * *b;
    }
}

/// Complex state amplitudes `X` of the steady state under `u = Re(U e^{jωt})`:
/// `(jωI - A) X = b U`.
pub fn state_amplitudes(vehicle: &VehicleSystem, omega: f64, u: Complex64) -> Vec<Complex64> {
    let n = vehicle.order();
    let mut m = vec![vec![Complex64::new(0.0, 0.0); n]; n];
    let mut x = vec![Complex64::new(0.0, 0.0); n];
    fill_resolvent_system(vehicle, omega, u, &mut m, &mut x);
    crate::linalg::complex_solve_in_place(&mut m, &mut x);
    x
}

/// Steady-state harmonic outputs: RMS over one period, mean power over one
/// period (general route: eigenvalues for stability, heap work arrays).
pub fn harmonic_response(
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
    // y = Y sin ωt = Re(-jY e^{jωt}); magnitudes and powers do not depend
    // on the phase reference, so take u = ẏ with amplitude ωY.
    let x = state_amplitudes(vehicle, omega, Complex64::new(omega * road.amplitude, 0.0));
    let wk_gain = weighting.map(|w| w.frequency_response(omega).norm());
    harmonic_outputs(vehicle, &x, wk_gain)
}

/// Outputs of the steady state with state amplitudes `x` (per the road's
/// velocity amplitude ωY) and Wk's gain `|Wk(jω)|` (None: not computed).
fn harmonic_outputs(vehicle: &VehicleSystem, x: &[Complex64], wk_gain: Option<f64>) -> Evaluation {
    let amp = |row: &[f64]| -> Complex64 { row.iter().zip(x).map(|(r, xi)| xi * *r).sum() };
    let rms = |row: &[f64]| amp(row).norm() / SQRT_2;
    let a_w_rms = wk_gain.map_or(f64::NAN, |g| g * rms(&vehicle.body_accel));
    // p(t) = p0 + Re(p2 e^{2jωt}) with p0 = ½ Re(Xᴴ Q X), p2 = ½ Xᵀ Q X.
    let n = vehicle.order();
    let (mut xhqx, mut xtqx) = (Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0));
    for i in 0..n {
        for j in 0..n {
            xhqx += x[i].conj() * x[j] * vehicle.q(i, j);
            xtqx += x[i] * x[j] * vehicle.q(i, j);
        }
    }
    let p0 = 0.5 * xhqx.re;
    let p2 = 0.5 * xtqx.norm();
    finish(vehicle, rms, a_w_rms, p0, p0 * p0 + 0.5 * p2 * p2)
}
