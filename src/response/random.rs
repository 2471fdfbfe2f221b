//! Stationary random-road outputs: the structured fast kernel with its
//! per-thread state ([`Evaluator`]) and the general dense route.

use super::harmonic::{fill_resolvent_system, harmonic_inputs, harmonic_outputs};
use super::outputs::{
    evaluate_columns, life, liftoff, Distribution, Evaluation, Moments, Outputs, INLINE_COLUMNS,
};
use crate::covariance::kinematic::{KinematicQuarter, MAX_RESIDUAL};
use crate::covariance::lyapunov::{solve_lyapunov, LyapunovError};
use crate::covariance::structured::{
    is_hurwitz, solve_blocks, solve_blocks_pair, BlockCovariance, Environment, Workspace,
};
use crate::linalg::solve_dense_in_place;
use crate::model::wheels::{DenseRoute, ModalRoute, Wheels};
use crate::model::{quarter, OutputSet, Vehicle, VehicleSystem};
use crate::road::{HarmonicRoad, RandomRoad};
use crate::statespace::Siso;
use crate::weighting::{wk_filter, wk_response};
use faer::Mat;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Largest vehicle model the allocation-free output kernels accept.
pub const MAX_VEHICLE_STATES: usize = 16;

/// `r P rᵀ` for a row-major n×n `p`.
#[inline]
fn quad(row: &[f64], p: &[f64]) -> f64 {
    if row.len() == 4 {
        return quad_fixed::<4>(row, p);
    }
    quad_sparse(row, p)
}

/// [`quad`] over the row's nonzero entries only (the multi-wheel models'
/// tire deflection and travel rows are unit rows): the zeros add exact
/// zeros, so the sum is the same.
#[inline(never)]
fn quad_sparse(row: &[f64], p: &[f64]) -> f64 {
    let n = row.len();
    let mut nonzero = [0usize; MAX_VEHICLE_STATES];
    if n > MAX_VEHICLE_STATES {
        return quad_dense(row, p);
    }
    let mut count = 0;
    for (i, r) in row.iter().enumerate() {
        if *r != 0.0 {
            nonzero[count] = i;
            count += 1;
        }
    }
    let nonzero = &nonzero[..count];
    let mut acc = 0.0;
    for &i in nonzero {
        let pi = &p[i * n..(i + 1) * n];
        let s: f64 = nonzero.iter().map(|&j| row[j] * pi[j]).sum();
        acc += row[i] * s;
    }
    acc
}

/// [`quad`] over every entry.
fn quad_dense(row: &[f64], p: &[f64]) -> f64 {
    let n = row.len();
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
#[inline]
fn quadratic_moments(q: &[f64], p: &[f64], n: usize) -> (f64, f64) {
    if n == 4 {
        return quadratic_moments_strided::<4>(q, 4, p);
    }
    let mut storage = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
    // Larger forms (the full car's band-limited ξ, 19 long) on the heap.
    let mut heap = Vec::new();
    let m = if n <= MAX_VEHICLE_STATES {
        &mut storage[..n * n]
    } else {
        heap.resize(n * n, 0.0);
        &mut heap[..]
    };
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

/// [`quadratic_moments`] with the order known at compile time, of the
/// leading N×N block of a form laid out with row length `stride` (N itself,
/// or the states' block of a form over `ξ`, read in place).
fn quadratic_moments_strided<const N: usize>(q: &[f64], stride: usize, p: &[f64]) -> (f64, f64) {
    let p = &p[..N * N];
    let mut m = [[0.0; N]; N];
    for (i, row) in m.iter_mut().enumerate() {
        let qi = &q[i * stride..i * stride + N];
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..N).map(|k| qi[k] * p[k * N + j]).sum();
        }
    }
    let trace: f64 = (0..N).map(|i| m[i][i]).sum();
    let trace_sq: f64 = (0..N * N).map(|k| m[k / N][k % N] * m[k % N][k / N]).sum();
    (trace, 2.0 * trace_sq + trace * trace)
}

/// Whether the 4×4 state block of the form `q` (row length `stride`)
/// vanishes outside rows and columns 2 and 3: the quarter car's power,
/// which reads the forces and velocities only, the states 2 and 3 in both
/// of its state choices (the deflections are 0 and 1).
fn vanishes_on_deflections(q: &[f64], stride: usize) -> bool {
    let row = |i: usize| &q[i * stride..i * stride + 4];
    row(0).iter().chain(row(1)).all(|&v| v == 0.0)
        && row(2)[..2].iter().chain(&row(3)[..2]).all(|&v| v == 0.0)
}

/// [`quadratic_moments_strided`]`::<4>` of a form that
/// [`vanishes_on_deflections`], bit for bit: the terms it leaves out are
/// exact zeros (a zero entry of `q` times a finite `p`), and adding a zero
/// to a sum does not change it, so what remains is the same sums in the
/// same order: `(QP)_ij = q_i2 p_2j + q_i3 p_3j` for i, j ∈ {2, 3}, its
/// trace `m22 + m33` and `tr((QP)²) = ((m22² + m23 m32) + m32 m23) + m33²`.
/// A quarter of the multiplications, on the quarter car's hot path.
fn velocity_block_moments(q: &[f64], stride: usize, p: &[f64]) -> (f64, f64) {
    let q = |i: usize, j: usize| q[i * stride + j];
    let m = |i: usize, j: usize| q(i, 2) * p[8 + j] + q(i, 3) * p[12 + j];
    let (m22, m23, m32, m33) = (m(2, 2), m(2, 3), m(3, 2), m(3, 3));
    let trace = m22 + m33;
    let trace_sq = ((m22 * m22 + m23 * m32) + m32 * m23) + m33 * m33;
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
        let bi = vehicle.b(i, 0);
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
                a[(o + i, j)] = w.b[i] * vehicle.signal(0)[j];
            }
            for j in 0..nw {
                a[(o + i, o + j)] = w.a[(i, j)];
            }
        }
    }
    (a, noise)
}

/// Why `vehicle` has no stationary random-road response of finite
/// variance by these routes, if it has none: one road input and no direct
/// feedthrough are needed (a white road velocity fed through is white).
pub fn random_road_refusal(vehicle: &VehicleSystem) -> Option<&'static str> {
    if vehicle.order() > MAX_VEHICLE_STATES {
        Some("vehicle model too large")
    } else if vehicle.inputs != 1 {
        Some("random roads need a model with one road input")
    } else if vehicle.has_feedthrough() {
        Some("the road velocity feeds through to the outputs: infinite variance")
    } else {
        None
    }
}

/// Stationary random-road outputs by the general route: one dense Lyapunov
/// solve `A P + P Aᵀ + b bᵀ = 0` of the whole augmented system (faer).
/// This is the reference the structured kernel is validated against.
pub fn random_response(
    vehicle: &VehicleSystem,
    columns: OutputSet,
    road: &RandomRoad,
    weighting: Option<&Siso>,
) -> Evaluation {
    if let Some(why) = random_road_refusal(vehicle) {
        return Evaluation::Invalid(why.into());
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
    outputs_from_covariance(vehicle, columns, &p_vv, a_w_var, deficit)
}

/// Outputs from the vehicle-block covariance `p_vv` of the fitted road
/// (row-major), the weighted-acceleration variance (NaN when not computed)
/// and the road-velocity variance the fit misses at very low frequency
/// ([`RandomRoad::low_frequency_deficit`]), which enters as the quasi-static
/// response `x_dc x_dcᵀ`, `x_dc = −A⁻¹ b`. (Wk's DC gain is zero, so
/// `a_w_rms` needs no such term.)
pub fn outputs_from_covariance(
    vehicle: &VehicleSystem,
    columns: OutputSet,
    p_vv: &[f64],
    a_w_var: f64,
    low_frequency_deficit: f64,
) -> Evaluation {
    let deficit = low_frequency_deficit;
    outputs_deferring(vehicle, columns, p_vv, a_w_var, deficit, Liftoff::Now)
}

/// When the quarter car's straight-line path computes its lift-off column.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Liftoff {
    #[default]
    Now,
    /// Left to [`Evaluation::finish`].
    Deferred,
}

/// [`outputs_from_covariance`] with the quarter car's lift-off column
/// computed `liftoff`.
fn outputs_deferring(
    vehicle: &VehicleSystem,
    columns: OutputSet,
    p_vv: &[f64],
    a_w_var: f64,
    low_frequency_deficit: f64,
    liftoff: Liftoff,
) -> Evaluation {
    let n = vehicle.order();
    // Written (and so zeroed) only when the deficit needs a copy; the
    // quarter car's on a small array (zeroing the large one, 2 KiB, cost a
    // fitted-road point ~130 instructions and ~3 % of its time).
    let mut small = [0.0; 16];
    let mut large;
    let p = if low_frequency_deficit == 0.0 {
        &p_vv[..n * n]
    } else {
        let p = if n <= 4 {
            &mut small[..n * n]
        } else {
            large = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
            &mut large[..n * n]
        };
        p.copy_from_slice(&p_vv[..n * n]);
        let mut x_dc = [0.0; MAX_VEHICLE_STATES];
        for (x, b) in x_dc.iter_mut().zip(&vehicle.b[..n]) {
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
    let a_w_rms = if a_w_var.is_nan() {
        f64::NAN
    } else {
        a_w_var.max(0.0).sqrt()
    };
    let moments = Covariance {
        p,
        dim: n,
        stride: vehicle.extended(),
        a_w_rms,
    };
    if std::ptr::eq(columns, quarter::COLUMNS) && n == 4 {
        let values = quarter_values(vehicle, &moments);
        return match liftoff {
            Liftoff::Now => quarter_outputs(values),
            Liftoff::Deferred => Outputs::quarter_deferring_liftoff(values),
        };
    }
    evaluate_columns(vehicle, columns, &moments)
}

/// The quarter car's output set ([`quarter::COLUMNS`]) in straight-line
/// code: the same arithmetic as [`evaluate_columns`] applies to its rules
/// (bit for bit, a test checks it), without the rule dispatch, which costs
/// the hot loop about a fifth of its time.
pub fn quarter_columns(sys: &VehicleSystem, m: &Covariance) -> Evaluation {
    quarter_outputs(quarter_values(sys, m))
}

/// The quarter car's outputs from [`quarter_values`], lift-off computed.
fn quarter_outputs(mut values: [f64; INLINE_COLUMNS]) -> Evaluation {
    let ratio = values[quarter::LOAD_RATIO_COLUMN];
    values[quarter::LIFTOFF_COLUMN] = liftoff(ratio, Distribution::Gaussian);
    Outputs::from_inline(quarter::COLUMNS, values)
}

/// The values of [`quarter_columns`] but the lift-off column (zero).
fn quarter_values(sys: &VehicleSystem, m: &Covariance) -> [f64; INLINE_COLUMNS] {
    let signal = |s: usize| m.rms(sys.signal(s));
    // Tire deflection and travel are the states z2 and z1 in both of the
    // quarter car's state choices: their rows are unit vectors, and the
    // quadratic form of a unit row is the diagonal entry bit for bit (the
    // other terms are exact zeros), so it is read directly.
    debug_assert_eq!(sys.signal(1)[..4], [0.0, 1.0, 0.0, 0.0]);
    debug_assert_eq!(sys.signal(2)[..4], [1.0, 0.0, 0.0, 0.0]);
    let diagonal = |k: usize| m.p[k * 4 + k].max(0.0).sqrt();
    let rms = [signal(0), diagonal(1), diagonal(0), signal(3), signal(4)];
    let (mean, mean_sq) = m.power(sys.power(0));
    let ratio = rms[1] * sys.scales[0];
    let a = &sys.actuators[0];
    [
        rms[0],
        m.a_w_rms,
        rms[1],
        ratio,
        rms[2],
        rms[3],
        rms[4],
        mean,
        mean_sq.max(0.0).sqrt(),
        life(
            a,
            rms[a.force],
            rms[a.stroke_velocity],
            Distribution::Gaussian,
        ),
        0.0,
    ]
}

/// A Gaussian response's covariance as [`Moments`]: `p` (row-major
/// dim×dim) over the first `dim` entries of `ξ` (the states, or all of
/// `ξ`); signals and forms must vanish beyond them. `stride` is the length
/// of `ξ` the forms are laid out over.
pub struct Covariance<'a> {
    pub p: &'a [f64],
    pub dim: usize,
    pub stride: usize,
    /// Wk-weighted RMS acceleration (NaN when not computed).
    pub a_w_rms: f64,
}

impl Moments for Covariance<'_> {
    fn rms(&self, row: &[f64]) -> f64 {
        quad(&row[..self.dim], self.p).max(0.0).sqrt()
    }

    fn power(&self, q: &[f64]) -> (f64, f64) {
        let (d, e) = (self.dim, self.stride);
        if d == e {
            return quadratic_moments(q, self.p, d);
        }
        if d == 4 {
            // The quarter car's state block, read in place.
            if vanishes_on_deflections(q, e) {
                return velocity_block_moments(q, e, self.p);
            }
            return quadratic_moments_strided::<4>(q, e, self.p);
        }
        let mut block = [0.0; MAX_VEHICLE_STATES * MAX_VEHICLE_STATES];
        for i in 0..d {
            block[i * d..(i + 1) * d].copy_from_slice(&q[i * e..i * e + d]);
        }
        quadratic_moments(&block[..d * d], self.p, d)
    }

    fn weighted_rms(&self) -> f64 {
        self.a_w_rms
    }

    fn distribution(&self) -> Distribution {
        Distribution::Gaussian
    }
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
    /// The second design of [`Evaluator::random_response_pair`].
    pair: (VehicleSystem, BlockCovariance),
    /// Routh–Hurwitz work arrays of the harmonic path.
    routh: (Vec<f64>, Vec<f64>),
    /// The multi-wheel models' dense route: road realisations by (road,
    /// wheels) and its work arrays.
    wheels: DenseRoute,
    /// Their structured route (tried first unless `dense_only`).
    modal: ModalRoute,
    /// Whether the multi-wheel models take the dense route only (the
    /// reference).
    dense_only: bool,
    /// When the quarter car's kernel computes its lift-off column.
    liftoff: Liftoff,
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

    /// An evaluator whose multi-wheel models take the general dense route
    /// only (the reference for their structured route).
    pub fn dense_reference(options: EvalOptions) -> Self {
        Evaluator {
            options,
            dense_only: true,
            ..Self::default()
        }
    }

    /// This evaluator, with the quarter car kernel's lift-off column left
    /// to [`Evaluation::finish`]: the caller must finish every result
    /// before reading it. For sweeps: finished over a block of points,
    /// the lift-off's latency chain (divisions and an exponential at the
    /// end of each point) runs at throughput. The finished values are
    /// the same bits as an evaluator that does not defer.
    pub fn deferring_liftoff(mut self) -> Self {
        self.liftoff = Liftoff::Deferred;
        self
    }

    /// The options this evaluator applies.
    pub fn options(&self) -> EvalOptions {
        self.options
    }

    /// Random-road outputs (the columns `columns`) of the vehicle in
    /// [`Evaluator::system`] (filled by the model's `state_space_into`) on
    /// `road`.
    pub fn random_response(&mut self, road: &RandomRoad, columns: OutputSet) -> Evaluation {
        self.cov.characteristic = None;
        let slot = match self.environment(road) {
            Ok(slot) => slot,
            Err(why) => return Evaluation::Invalid(why),
        };
        let (_, _, env, deficit) = &self.envs[slot];
        let sys = &self.system;
        if let Some(refusal) = structured_refusal(sys) {
            return refusal;
        }
        let stable = solve_blocks(
            env,
            &sys.a,
            &sys.b,
            sys.state_signal(0),
            &mut self.ws,
            &mut self.cov,
        );
        block_outputs(sys, &self.cov, stable, columns, *deficit, self.liftoff)
    }

    /// [`Evaluator::random_response`] of the vehicles in
    /// [`Evaluator::system`] and [`Evaluator::pair_system_mut`] on one
    /// road: the same results bit for bit, two quarter cars' road-filter
    /// cascades solved side by side ([`solve_blocks_pair`]).
    pub fn random_response_pair(
        &mut self,
        road: &RandomRoad,
        columns: OutputSet,
    ) -> [Evaluation; 2] {
        self.cov.characteristic = None;
        self.pair.1.characteristic = None;
        let slot = match self.environment(road) {
            Ok(slot) => slot,
            Err(why) => return [Evaluation::Invalid(why.clone()), Evaluation::Invalid(why)],
        };
        if structured_refusal(&self.system).is_some() || structured_refusal(&self.pair.0).is_some()
        {
            // Each design its own verdict (a pair is two quarter cars, so
            // in practice never).
            let first = self.random_response(road, columns);
            self.swap_pair();
            let second = self.random_response(road, columns);
            self.swap_pair();
            return [first, second];
        }
        let (_, _, env, deficit) = &self.envs[slot];
        let (sys, (pair_sys, pair_cov)) = (&self.system, &mut self.pair);
        fn blocks(s: &VehicleSystem) -> (&[f64], &[f64], &[f64]) {
            (&s.a, &s.b, s.state_signal(0))
        }
        let stable = solve_blocks_pair(
            env,
            [blocks(sys), blocks(pair_sys)],
            &mut self.ws,
            [&mut self.cov, pair_cov],
        );
        [
            block_outputs(sys, &self.cov, stable[0], columns, *deficit, self.liftoff),
            block_outputs(
                pair_sys,
                pair_cov,
                stable[1],
                columns,
                *deficit,
                self.liftoff,
            ),
        ]
    }

    /// Exchanges the first design's system and blocks with the second's.
    fn swap_pair(&mut self) {
        std::mem::swap(&mut self.system, &mut self.pair.0);
        std::mem::swap(&mut self.cov, &mut self.pair.1);
    }

    /// The slot of `road`'s environment (with this evaluator's weighting),
    /// made and kept on first use; the reason it cannot be made otherwise.
    #[inline(always)]
    fn environment(&mut self, road: &RandomRoad) -> Result<usize, String> {
        let weighted = self.options.weighted_acceleration;
        let cached = self
            .envs
            .iter()
            .position(|(r, w, _, _)| r == road && *w == weighted);
        if let Some(slot) = cached {
            return Ok(slot);
        }
        let wk = weighted.then(wk_filter);
        let env =
            Environment::new(&road.shaping_filter(), wk.as_ref()).map_err(|e| e.to_string())?;
        if self.envs.len() == ROAD_CACHE {
            self.envs.remove(0);
        }
        self.envs
            .push((*road, weighted, env, road.low_frequency_deficit()));
        Ok(self.envs.len() - 1)
    }

    /// `[1, c1, c2, c3, c4]` of `det(sI − A)` for the quarter car the last
    /// [`Evaluator::random_response`] solved by the kinematic kernel (None
    /// for another route or an early refusal).
    pub fn characteristic_polynomial(&self) -> Option<[f64; 5]> {
        self.cov.characteristic
    }

    /// [`Evaluator::characteristic_polynomial`] of the second design of
    /// the last [`Evaluator::random_response_pair`].
    pub fn pair_characteristic_polynomial(&self) -> Option<[f64; 5]> {
        self.pair.1.characteristic
    }

    /// Harmonic steady-state outputs of the vehicle in [`Evaluator::system`]
    /// on `road` (as [`super::harmonic_response`], allocation-free): stability by
    /// the Routh–Hurwitz test of the random-road kernel, the state
    /// amplitudes by a complex solve on the stack, and Wk from its section
    /// formulas ([`wk_response`]).
    pub fn harmonic_response(&mut self, road: &HarmonicRoad, model: &Vehicle) -> Evaluation {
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
        let (inputs, e) = (sys.inputs, sys.extended());
        if e > MAX_VEHICLE_STATES {
            return Evaluation::Invalid("vehicle model too large".into());
        }
        let mut u = [zero; MAX_VEHICLE_STATES];
        harmonic_inputs(model, road, &mut u[..inputs]);
        fill_resolvent_system(sys, omega, &u[..inputs], &mut m[..n], &mut x[..n]);
        crate::linalg::complex_solve_in_place(&mut m[..n], &mut x[..n]);
        x[n..e].copy_from_slice(&u[..inputs]);
        let wk_gain = self
            .options
            .weighted_acceleration
            .then(|| wk_response(omega).norm());
        harmonic_outputs(sys, model.columns(), &x[..e], wk_gain)
    }

    /// Random-road outputs of the multi-wheel model (wheels `wheels`) in
    /// [`Evaluator::system`] on `road` by the dense route, the road's
    /// realisation made once per (road, wheels) and kept.
    pub fn wheels_random_response(
        &mut self,
        wheels: &Wheels,
        road: &RandomRoad,
        columns: OutputSet,
    ) -> Evaluation {
        let weighted = self.options.weighted_acceleration;
        if !self.dense_only {
            let modal = self
                .modal
                .random_response(wheels, &self.system, columns, road, weighted);
            if let Some(e) = modal {
                return e;
            }
        }
        self.wheels
            .random_response(wheels, &self.system, columns, road, weighted)
    }

    /// The vehicle system buffer that the next evaluation uses.
    pub fn system_mut(&mut self) -> &mut VehicleSystem {
        &mut self.system
    }

    /// The vehicle system buffer.
    pub fn system(&self) -> &VehicleSystem {
        &self.system
    }

    /// The second design's system buffer of
    /// [`Evaluator::random_response_pair`].
    pub fn pair_system_mut(&mut self) -> &mut VehicleSystem {
        &mut self.pair.0
    }

    /// The second design's system buffer.
    pub fn pair_system(&self) -> &VehicleSystem {
        &self.pair.0
    }
}

/// Why the structured kernel refuses `sys`, if it does: its own shape
/// check (feedthrough is the caller's to refuse; a model declaring the
/// quarter car's structure has none).
#[inline(always)]
fn structured_refusal(sys: &VehicleSystem) -> Option<Evaluation> {
    (sys.order() > MAX_VEHICLE_STATES || sys.inputs != 1)
        .then(|| Evaluation::Invalid("not a single-input vehicle model".into()))
}

/// The outputs of a structured solve of `sys` (`stable` its verdict, `cov`
/// its blocks).
#[inline(always)]
fn block_outputs(
    sys: &VehicleSystem,
    cov: &BlockCovariance,
    stable: bool,
    columns: OutputSet,
    deficit: f64,
    liftoff: Liftoff,
) -> Evaluation {
    if !stable {
        return Evaluation::Unstable;
    }
    if cov.residual > MAX_RESIDUAL {
        return Evaluation::IllConditioned(format!(
            "the kinematic covariance solve's residual {:.3e} exceeds {MAX_RESIDUAL:e}",
            cov.residual
        ));
    }
    outputs_deferring(sys, columns, &cov.p_vv, cov.a_w_var, deficit, liftoff)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deferring evaluator's results, finished four lanes at a time (and
    /// the remainder one by one), are an ordinary evaluator's bit for bit,
    /// on fitted and white roads, lift-off probabilities from ~1e-60 to
    /// ~0.3, with failed evaluations in between.
    #[test]
    fn deferred_liftoff_finishes_to_the_same_bits() {
        assert_eq!(
            quarter::COLUMNS[quarter::LOAD_RATIO_COLUMN].name,
            "tire_load_ratio"
        );
        assert_eq!(
            quarter::COLUMNS[quarter::LIFTOFF_COLUMN].name,
            "liftoff_probability"
        );
        let (mut now, mut later) = (Evaluator::new(), Evaluator::new().deferring_liftoff());
        let mut deferred = Vec::new();
        let mut direct = Vec::new();
        for (k, w) in [2.0, 2.1].into_iter().enumerate() {
            for i in 0..23 {
                let d = crate::bench::paper_design(w)
                    .with("actuator.load_resistance", 0.2 + 9.0 * i as f64)
                    .unwrap()
                    .with("vehicle.tire_stiffness", 2e4 + 4e5 * (i % 5) as f64)
                    .unwrap();
                let d = d.with("road.speed", 10.0 + 30.0 * k as f64).unwrap();
                deferred.push(d.evaluate_with(&mut later));
                direct.push(d.evaluate_with(&mut now));
                if i % 7 == 3 {
                    deferred.push(Evaluation::Unstable);
                    direct.push(Evaluation::Unstable);
                }
            }
        }
        crate::response::finish_all(&mut deferred);
        let bits = |e: &Evaluation| match e {
            Evaluation::Stable(o) => o.values().iter().map(|v| v.to_bits()).collect(),
            _ => Vec::new(),
        };
        let liftoffs: Vec<f64> = direct
            .iter()
            .filter_map(|e| match e {
                Evaluation::Stable(o) => o.get("liftoff_probability"),
                _ => None,
            })
            .collect();
        assert!(liftoffs.iter().any(|&p| p < 1e-30) && liftoffs.iter().any(|&p| p > 1e-3));
        for (a, b) in deferred.iter().zip(&direct) {
            assert_eq!(bits(a), bits(b));
        }
    }

    /// The velocity-block power moments are the full 4×4 ones bit for bit,
    /// on power forms of random forces and velocities (the arithmetic of
    /// `Actuator::power_form`) and random covariances; a form that reads a
    /// deflection is not taken for one.
    #[test]
    fn velocity_block_moments_are_the_full_ones_bit_for_bit() {
        let mut state = 3u64;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for case in 0..20_000 {
            let (f, g) = (
                [0.0, 0.0, next(), next(), next()],
                [0.0, 0.0, 1.0, -1.0, 0.0],
            );
            let loss = if case % 2 == 0 { 0.0 } else { next().abs() };
            let mut q = [0.0; 25];
            for i in 0..5 {
                for j in 0..5 {
                    q[i * 5 + j] = -0.5 * (f[i] * g[j] + g[i] * f[j]) - loss * f[i] * f[j];
                }
            }
            // P = L Lᵀ, symmetric positive semi-definite.
            let l: [f64; 16] = std::array::from_fn(|_| next());
            let p: [f64; 16] = std::array::from_fn(|k| {
                (0..4)
                    .map(|m| l[(k / 4) * 4 + m] * l[(k % 4) * 4 + m])
                    .sum()
            });
            assert!(vanishes_on_deflections(&q, 5));
            let (a, b) = (
                velocity_block_moments(&q, 5, &p),
                quadratic_moments_strided::<4>(&q, 5, &p),
            );
            assert_eq!(
                (a.0.to_bits(), a.1.to_bits()),
                (b.0.to_bits(), b.1.to_bits())
            );
            let mut reads_deflection = q;
            reads_deflection[(case % 2) * 5 + 2 + case % 2] = 1.0;
            assert!(!vanishes_on_deflections(&reads_deflection, 5));
        }
    }

    /// The quarter car's straight-line outputs equal the rule-driven ones
    /// bit for bit, across damping, skyhook, preload and roads.
    #[test]
    fn quarter_columns_equal_the_generic_rules() {
        let mut ev = Evaluator::new();
        for (i, w) in [2.0, 2.1, 2.6].into_iter().enumerate() {
            let mut d = crate::bench::paper_design(w);
            for (r, sky, preload) in [(0.5, 0.0, 0.0), (35.0, 800.0, 500.0), (400.0, 3000.0, 5e3)] {
                d = d.with("actuator.load_resistance", r).unwrap();
                d = d.with("actuator.skyhook_gain", sky).unwrap();
                d = d.with("actuator.preload", preload + i as f64).unwrap();
                d.vehicle().state_space_into(d.actuator(), ev.system_mut());
                let road = d.road().random_road().unwrap();
                let Evaluation::Stable(fast) = ev.random_response(&road, quarter::COLUMNS) else {
                    panic!("stable");
                };
                // The same covariance through the generic rules.
                let sys = ev.system();
                let p = &ev.cov.p_vv;
                let deficit = road.low_frequency_deficit();
                let m = Covariance {
                    p,
                    dim: 4,
                    stride: 5,
                    a_w_rms: fast.a_w_rms(),
                };
                if deficit == 0.0 {
                    let Evaluation::Stable(generic) = evaluate_columns(sys, quarter::COLUMNS, &m)
                    else {
                        panic!("stable");
                    };
                    let bits =
                        |o: &Outputs| o.values().iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&fast), bits(&generic), "w = {w}, R = {r}");
                }
            }
        }
    }
}
