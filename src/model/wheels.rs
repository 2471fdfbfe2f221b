//! Random and harmonic roads on the multi-wheel models (`half-4dof`,
//! `full-7dof`): the multi-wheel road realisation (per-track shaping
//! filters, identical or independent tracks, the wheelbase delay by its
//! Padé approximant), the warp refusal, the structured route
//! ([`ModalRoute`]: left/right blocks, each with its road precomputed)
//! and the general dense route, its reference (one Lyapunov solve of the
//! whole augmented system; [`DenseRoute`] keeps the realisation per
//! thread across design points).
//!
//! Road realisation: `r' = A_R r + G_R w`, wheel velocities
//! `u = C_u r + D_u w`, `w` unit white noise, one per independent track
//! process. Processes: with the delay, one per side (`"independent"`) or
//! one in all (`"identical"`), the rear wheels fed through the Padé block
//! of their side; without it, one per wheel (`"independent"`) or one per
//! axle (`"identical"`: left equals right). The half car has one track.
//!
//! Warp (full car): the deflection states of [`super::corners`] satisfy
//! `g·x = −W`, `g` the warp vector on `z_s + z_t` and `W = Σ w_c y_c` the
//! road's warp displacement. Where `W` is stationary it is a linear form
//! of the road states (a cut-off makes each track's displacement a state;
//! the Padé block holds `y(t) − y(t−τ)` as `−C_p A_p⁻¹ p`), and the exact
//! invariant `g·x + W_r·r = 0` is used to eliminate one tire deflection:
//! this subtracts the quasi-static warp response and leaves a Hurwitz A.
//! Where it is not stationary (a random walk), travel, tire deflection and
//! tire load have infinite variance and the study is refused.

mod dense;
mod modal;

pub use self::dense::{augmented, Augmented, DenseRoute};
pub use self::modal::ModalRoute;

use self::dense::Reduction;
use super::axles::{Tracks, WheelRoad};
use super::{Vehicle, VehicleSystem};
use crate::covariance::lyapunov::{spectral_abscissa, LyapunovError};
use crate::response::harmonic::harmonic_outputs;
use crate::response::{state_amplitudes, Evaluation};
use crate::road::{HarmonicMode, HarmonicRoad, RandomRoad};
use crate::statespace::Siso;
use crate::weighting::wk_response;
use faer::Mat;
use num_complex::Complex64;
use std::f64::consts::PI;

/// Prepared parts a route keeps per key (a grid that sweeps the road or
/// the wheel geometry cycles through a few).
const KEPT: usize = 16;

/// A route's design-independent parts, kept per (wheels, road, Wk, model
/// shape) key: the [`KEPT`] most recently made.
#[derive(Debug)]
pub(crate) struct Kept<T> {
    entries: Vec<(KeptKey, T)>,
}

/// The key of a [`Kept`] part: wheels, road, Wk, and the model's states
/// and road inputs.
type KeptKey = (Wheels, RandomRoad, bool, (usize, usize));

impl<T> Default for Kept<T> {
    fn default() -> Self {
        Kept {
            entries: Vec::new(),
        }
    }
}

impl<T> Kept<T> {
    /// The part for the key of `wheels`, `sys`'s shape, `road` and Wk, made
    /// by `make` if it is not kept (the oldest is dropped beyond [`KEPT`]).
    pub(crate) fn get_or_make(
        &mut self,
        wheels: &Wheels,
        sys: &VehicleSystem,
        road: &RandomRoad,
        weighted: bool,
        make: impl FnOnce() -> T,
    ) -> &mut T {
        let key = (*wheels, *road, weighted, (sys.order(), sys.inputs));
        let slot = match self.entries.iter().position(|(k, _)| *k == key) {
            Some(i) => i,
            None => {
                // A Design refuses these roads when it is built
                // (DesignError::Warp, ::Delay): checked once per
                // realisation, not per point (the check allocates).
                debug_assert!(
                    warp_refusal(wheels, road).is_none() && delay_refusal(wheels, road).is_none()
                );
                if self.entries.len() == KEPT {
                    self.entries.remove(0);
                }
                self.entries.push((key, make()));
                self.entries.len() - 1
            }
        };
        &mut self.entries[slot].1
    }
}

/// The road-velocity variance a fitted track's rational fit misses at low
/// frequencies ((m/s)²): nonzero only for a fitted road without a cut-off.
fn fit_deficit(road: &RandomRoad) -> f64 {
    if road.cutoff == 0.0 && !road.is_rational() {
        road.low_frequency_deficit()
    } else {
        0.0
    }
}

/// What the road realisation needs to know of a multi-wheel model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wheels {
    /// Four corners `[fl, fr, rl, rr]` (true) or two `[front, rear]`.
    pub full: bool,
    /// a + b, m.
    pub wheelbase: f64,
    /// The road keys.
    pub road: WheelRoad,
    /// The road warp per unit wheel displacement (full car), 1/m.
    pub warp: Option<[f64; 4]>,
}

impl Wheels {
    /// Number of wheels.
    pub fn count(&self) -> usize {
        if self.full {
            4
        } else {
            2
        }
    }

    /// Whether wheel `c` is on the rear axle.
    fn is_rear(&self, c: usize) -> bool {
        c >= self.count() / 2
    }

    /// The delay τ = (a + b)/V, s, if the road has it.
    pub fn delay(&self, speed: f64) -> Option<f64> {
        self.road.wheelbase_delay.then(|| self.wheelbase / speed)
    }

    /// Independent processes and the one feeding each wheel: `(process,
    /// delayed)` per wheel.
    fn sources(&self) -> (usize, Vec<(usize, bool)>) {
        let map: Vec<(usize, bool)> = (0..self.count()).map(|c| self.source(c)).collect();
        (self.processes(), map)
    }

    /// The independent track process feeding wheel `c`, and whether it
    /// arrives there a wheelbase late.
    pub fn source(&self, c: usize) -> (usize, bool) {
        let rear = self.is_rear(c);
        let side = if self.full { c % 2 } else { 0 };
        match (
            self.road.wheelbase_delay,
            self.road.tracks == Tracks::Identical,
        ) {
            (true, true) => (0, rear),
            (true, false) => (side, rear),
            (false, true) => (usize::from(rear), false),
            (false, false) => (c, false),
        }
    }

    /// Number of independent track processes (1 to 4).
    pub fn processes(&self) -> usize {
        (0..self.count())
            .map(|c| self.source(c).0 + 1)
            .max()
            .unwrap_or(0)
    }
}

/// One track process's filter from unit white noise: velocity
/// `u = c_v r + d_v w`, displacement `y = c_d r` where stationary.
struct Track {
    a: Mat<f64>,
    b: Vec<f64>,
    cv: Vec<f64>,
    dv: f64,
    cd: Option<Vec<f64>>,
}

fn track(road: &RandomRoad) -> Track {
    let fit = road.rational_fit();
    if fit.omega_c > 0.0 {
        // Displacement gain/(s + ω_c) ∏ sections; velocity its derivative.
        let first = Siso {
            a: Mat::from_fn(1, 1, |_, _| -fit.omega_c),
            b: vec![1.0],
            c: vec![1.0],
            d: 0.0,
        };
        let sections: Vec<Siso> = fit
            .pairs
            .iter()
            .map(|&(z, p)| Siso::first_order(fit.omega_c + z, fit.omega_c + p))
            .collect();
        let disp = std::iter::once(&first)
            .chain(sections.iter())
            .fold(Siso::gain(1.0), |acc, s| acc.then(s))
            .scaled(fit.gain);
        let n = disp.order();
        let cv = (0..n)
            .map(|j| (0..n).map(|i| disp.c[i] * disp.a[(i, j)]).sum())
            .collect();
        let dv = disp.c.iter().zip(&disp.b).map(|(c, b)| c * b).sum();
        Track {
            cv,
            dv,
            cd: Some(disp.c.clone()),
            a: disp.a,
            b: disp.b,
        }
    } else {
        let f = road.shaping_filter();
        Track {
            cv: f.c.clone(),
            dv: f.d,
            cd: None,
            a: f.a,
            b: f.b,
        }
    }
}

/// The multi-wheel road realisation (see the module docs).
#[derive(Debug)]
pub struct Realisation {
    pub a: Mat<f64>,
    /// Noise input, states × processes.
    pub g: Mat<f64>,
    /// Wheel velocities over the states, wheels × states.
    pub cu: Mat<f64>,
    /// Wheel velocities over the noise, wheels × processes.
    pub du: Mat<f64>,
    /// The road warp `W` over the states (full car, where stationary).
    pub warp: Option<Vec<f64>>,
}

/// Why the wheelbase delay of `road` on `wheels` is longer than the
/// automatic Padé order is verified for, if it is.
pub fn delay_refusal(wheels: &Wheels, road: &RandomRoad) -> Option<String> {
    let tau = wheels.delay(road.speed)?;
    let max = super::axles::MAX_AUTO_DELAY;
    (wheels.road.pade_order == super::axles::AUTO_PADE_ORDER && tau > max).then(|| {
        format!(
            "the wheelbase delay τ = (a + b)/V = {tau:.3} s is longer than {max} s, the longest for which the automatic road.pade_order is verified to hold every output within 1e-3 (it needs V >= {:.3} m/s on this wheelbase): set road.pade_order (1..{}) explicitly, or road.wheelbase_delay = false",
            wheels.wheelbase / max,
            super::axles::MAX_PADE_ORDER
        )
    })
}

/// Why the road's warp displacement is not stationary on `wheels`, if it
/// is not: a message naming the cause and the remedies.
pub fn warp_refusal(wheels: &Wheels, road: &RandomRoad) -> Option<String> {
    let warp = wheels.warp?;
    if road.cutoff > 0.0 {
        return None;
    }
    // Checked at every grid point that changes the vehicle or road: no Vec.
    let scale = warp.iter().fold(0.0f64, |m, w| m.max(w.abs()));
    let unbalanced = (0..wheels.processes()).any(|k| {
        let sigma: f64 = (0..wheels.count())
            .filter(|&c| wheels.source(c).0 == k)
            .map(|c| warp[c])
            .sum();
        sigma.abs() > 1e-12 * scale
    });
    if !unbalanced {
        return None;
    }
    let cause = if wheels.road.wheelbase_delay {
        "with road.wheelbase_delay and unequal front and rear tracks (vehicle.front_track != vehicle.rear_track) the rear wheels do not run in the front wheels' ruts, so"
    } else {
        "without road.wheelbase_delay each wheel has its own independent track, so"
    };
    Some(format!(
        "full-7dof on this random road: a rigid body on four wheels cannot follow the road's warp; {cause} the warp displacement (y_fl - y_fr)/t_f - (y_rl - y_rr)/t_r is a random walk on a road without a low-frequency cut-off, and suspension travel, tire deflection and tire load have infinite variance. Remedies: set road.cutoff (cycles/m, e.g. 0.01) to make the road displacement stationary, or road.tracks = \"identical\", or (with road.wheelbase_delay = true) equal front and rear tracks"
    ))
}

/// The multi-wheel realisation of `road` at `wheels` (no refusal check:
/// the warp row is None where the warp is not stationary).
pub fn realise(wheels: &Wheels, road: &RandomRoad) -> Realisation {
    let stationary = warp_refusal(wheels, road).is_none();
    realise_track(wheels, &track(road), road.speed, stationary)
}

/// [`realise`] with the track filter `t` at `speed` (m/s); `stationary`:
/// whether the warp row is wanted (the warp is stationary).
fn realise_track(wheels: &Wheels, t: &Track, speed: f64, stationary: bool) -> Realisation {
    let (processes, map) = wheels.sources();
    let nt = t.a.nrows();
    let tau = wheels.delay(speed);
    let pade = tau.map(|tau| super::pade::delay(tau, wheels.road.order_for(tau)));
    let np = pade.as_ref().map_or(0, Siso::order);
    let delayed: Vec<usize> = (0..processes)
        .filter(|k| map.iter().any(|&(p, d)| p == *k && d))
        .collect();
    let nr = processes * nt + delayed.len() * np;
    let m = wheels.count();
    let mut a = Mat::zeros(nr, nr);
    let mut g = Mat::zeros(nr, processes);
    let mut cu = Mat::zeros(m, nr);
    let mut du = Mat::zeros(m, processes);
    for k in 0..processes {
        let o = k * nt;
        for i in 0..nt {
            for j in 0..nt {
                a[(o + i, o + j)] = t.a[(i, j)];
            }
            g[(o + i, k)] = t.b[i];
        }
    }
    // Velocity of process k as a row over the states and its noise coefficient.
    let velocity_row = |k: usize| {
        let mut row = vec![0.0; nr];
        row[k * nt..(k + 1) * nt].copy_from_slice(&t.cv);
        row
    };
    let pade_start =
        |k: usize| processes * nt + np * delayed.iter().position(|&d| d == k).expect("delayed");
    if let Some(p) = &pade {
        for &k in &delayed {
            let o = pade_start(k);
            let v = velocity_row(k);
            for i in 0..np {
                for j in 0..np {
                    a[(o + i, o + j)] = p.a[(i, j)];
                }
                for (j, vj) in v.iter().enumerate() {
                    a[(o + i, j)] += p.b[i] * vj;
                }
                g[(o + i, k)] += p.b[i] * t.dv;
            }
        }
    }
    // y(t) − y(t − τ) over the Padé states: L = −C_p A_p⁻¹.
    let lag_row = pade.as_ref().map(|p| {
        let mut at = vec![0.0; np * np];
        for i in 0..np {
            for j in 0..np {
                at[i * np + j] = p.a[(j, i)];
            }
        }
        let mut l: Vec<f64> = p.c.iter().map(|c| -c).collect();
        crate::linalg::solve_dense_in_place(&mut at, &mut l, np);
        l
    });
    for (c, &(k, d)) in map.iter().enumerate() {
        let v = velocity_row(k);
        if d {
            let p = pade.as_ref().expect("a delayed wheel has a Padé block");
            let o = pade_start(k);
            for j in 0..nr {
                cu[(c, j)] = p.d * v[j];
            }
            for i in 0..np {
                cu[(c, o + i)] += p.c[i];
            }
            du[(c, k)] = p.d * t.dv;
        } else {
            for j in 0..nr {
                cu[(c, j)] = v[j];
            }
            du[(c, k)] = t.dv;
        }
    }
    let warp = wheels.warp.and_then(|w| {
        if !stationary {
            return None;
        }
        let mut row = vec![0.0; nr];
        for (c, &(k, d)) in map.iter().enumerate() {
            if let Some(cd) = &t.cd {
                for (j, v) in cd.iter().enumerate() {
                    row[k * nt + j] += w[c] * v;
                }
            }
            if d {
                let o = pade_start(k);
                let l = lag_row.as_ref().expect("Padé lag");
                for (i, li) in l.iter().enumerate() {
                    row[o + i] -= w[c] * li;
                }
            }
        }
        Some(row)
    });
    Realisation { a, g, cu, du, warp }
}

/// The warp invariant over the vehicle states of a full car: `g·x = −W`
/// (`w` on both the suspension and the tire deflection of each corner).
pub(crate) fn vehicle_warp(wheels: &Wheels, n: usize) -> Option<Vec<f64>> {
    let w = wheels.warp?;
    let mut g = vec![0.0; n];
    g[..4].copy_from_slice(&w);
    g[4..8].copy_from_slice(&w);
    Some(g)
}

/// A track process of unit white velocity (no filter states): the
/// realisation of a unit constant velocity per process, whose DC response
/// is the quasi-static term of the road fit's deficit.
fn unit_track() -> Track {
    Track {
        a: Mat::zeros(0, 0),
        b: Vec::new(),
        cv: Vec::new(),
        dv: 1.0,
        cd: None,
    }
}

/// Road velocity at each wheel per unit, for a harmonic excitation in
/// `mode` (the shaker rig: no delay). Wheels `[fl, fr, rl, rr]` or
/// `[front, rear]`.
pub fn mode_pattern(full: bool, mode: HarmonicMode, out: &mut [Complex64]) {
    let signs: &[f64] = match (full, mode) {
        (true, HarmonicMode::Bounce) => &[1.0, 1.0, 1.0, 1.0],
        (true, HarmonicMode::Pitch) => &[1.0, 1.0, -1.0, -1.0],
        (true, HarmonicMode::Roll) => &[1.0, -1.0, 1.0, -1.0],
        (true, HarmonicMode::Warp) => &[1.0, -1.0, -1.0, 1.0],
        (false, HarmonicMode::Pitch) => &[1.0, -1.0],
        (false, _) => &[1.0, 1.0],
    };
    for (o, s) in out.iter_mut().zip(signs) {
        *o = Complex64::new(*s, 0.0);
    }
}

/// The spectral abscissa of a multi-wheel model's A with the warp
/// invariant removed: the warp's exact zero eigenvalue (no restoring force
/// in these states, see [`super::corners`]) is not an instability.
pub fn stability_abscissa(wheels: &Wheels, sys: &VehicleSystem) -> Result<f64, LyapunovError> {
    let n = sys.order();
    let a = Mat::from_fn(n, n, |i, j| sys.a(i, j));
    let reduced = match vehicle_warp(wheels, n) {
        Some(h) => {
            let (mut ar, mut gr) = (Mat::zeros(0, 0), Mat::zeros(0, 0));
            Reduction::new(&h, 4).apply(a.as_ref(), Mat::zeros(n, 0).as_ref(), &mut ar, &mut gr);
            ar
        }
        None => a,
    };
    spectral_abscissa(reduced.as_ref())
}

/// Harmonic steady-state outputs of a multi-wheel model: stability of the
/// model with the warp invariant removed, then the direct complex solve
/// `(jωI − A) X = B U` (regular at ω > 0 even where A has the warp's zero
/// eigenvalue).
pub fn harmonic_response(
    model: &Vehicle,
    wheels: &Wheels,
    sys: &VehicleSystem,
    road: &HarmonicRoad,
    weighted: bool,
) -> Evaluation {
    match stability_abscissa(wheels, sys) {
        Ok(max_re) if max_re < 0.0 => {}
        Ok(_) | Err(LyapunovError::NotStable { .. }) => return Evaluation::Unstable,
        Err(e) => return Evaluation::Invalid(e.to_string()),
    }
    let omega = 2.0 * PI * road.frequency;
    let mut u = vec![Complex64::new(0.0, 0.0); sys.inputs];
    crate::response::harmonic_inputs(model, road, &mut u);
    let mut xi = state_amplitudes(sys, omega, &u);
    xi.extend_from_slice(&u);
    let wk_gain = weighted.then(|| wk_response(omega).norm());
    harmonic_outputs(sys, model.columns(), &xi, wk_gain)
}
