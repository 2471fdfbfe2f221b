//! The quarter car's outputs on a white road-velocity input from the
//! closed-form moments ([`crate::covariance::closed_form`]): the accurate
//! route where the fast kernel's conditioning check fails and the dense
//! solver cannot resolve the slow modes (nearly locked suspension or body).
//! Every output carries an error estimate; the route answers only when all
//! are within the stated accuracy.

use super::outputs::{life, liftoff, Distribution, Evaluation, Outputs, ACCURACY};
use crate::actuator::Actuator;
use crate::covariance::closed_form::{QuarterParameters, WhiteQuarter};
use crate::model::quarter::{QuarterCar, COLUMNS};
use crate::model::VehicleSystem;
use crate::road::RandomRoad;

/// The largest error estimate (relative to each output) a result of this
/// route may have: well inside [`ACCURACY`], as the estimates are first
/// order.
const MAX_ESTIMATE: f64 = 1e-3 * ACCURACY;

/// Outputs of `car` with `actuator` on `road` by the closed form, if it
/// applies (a white road-velocity spectrum: waviness 2, no cut-off) and
/// reaches `MAX_ESTIMATE` in every output; `weighted` asks for `a_w_rms`.
pub fn white_road_outputs(
    car: &QuarterCar,
    actuator: &Actuator,
    road: &RandomRoad,
    weighted: bool,
) -> Option<Evaluation> {
    if !(road.is_rational() && road.cutoff == 0.0) {
        return None;
    }
    // With skyhook the Wk residue route disagrees with quadrature (0.5 % in
    // a_w_rms on the paper's car with c_sky = 2500 N s/m, after its
    // characteristic polynomial's c_sky k1 term was mended; the causal
    // spectrum's numerator is suspect): declined, not written.
    if weighted && actuator.skyhook_gain > 0.0 {
        return None;
    }
    let p = QuarterParameters {
        m1: car.sprung_mass,
        m2: car.unsprung_mass,
        k1: car.suspension_stiffness,
        k2: car.tire_stiffness,
        c_p: car.passive_damping,
        c_e: actuator.electrical_damping(),
        c_sky: actuator.skyhook_gain,
        c2: car.tire_damping,
    };
    let m = WhiteQuarter::new(p, road.white_intensity())?;
    // The model's own scales and actuator signals.
    let mut sys = VehicleSystem::default();
    car.relative_state_space_into(actuator, &mut sys);
    let rel = m.relative_error;
    // Power p = −F w − (r_c/k_a²) F² (DESIGN.md §2) as a quadratic form in
    // (w, F), whose covariance is [[E w², −E[−F w]], [·, E F²]].
    let loss = actuator.coil_resistance / actuator.motor_constant.powi(2);
    let q = [[0.0, -0.5], [-0.5, -loss]];
    let s = [[m.rel_vel, -m.absorbed], [-m.absorbed, m.force]];
    let e = [
        [rel * m.rel_vel, m.absorbed_error],
        [m.absorbed_error, rel * m.force],
    ];
    let (mean, mean_sq, mean_err, mean_sq_err) = power_moments(&q, &s, &e);
    let (a_w_var, a_w_err) = if weighted {
        m.weighted_acceleration()
    } else {
        (f64::NAN, 0.0)
    };
    let estimates = [
        rel,
        mean_err / mean.abs(),
        mean_sq_err / mean_sq,
        if weighted { a_w_err } else { 0.0 },
    ];
    if !estimates.iter().all(|v| *v <= MAX_ESTIMATE) {
        return None;
    }
    let force_var = m.force;
    let rms = |v: f64| v.max(0.0).sqrt();
    let tire = rms(m.tire);
    let ratio = tire * sys.scales[0];
    let a = &sys.actuators[0];
    let (force, rel_vel) = (rms(force_var), rms(m.rel_vel));
    let values = [
        rms(m.accel),
        if weighted { rms(a_w_var) } else { f64::NAN },
        tire,
        ratio,
        rms(m.travel),
        rel_vel,
        force,
        mean,
        rms(mean_sq),
        life(a, force, rel_vel, Distribution::Gaussian),
        liftoff(ratio, Distribution::Gaussian),
    ];
    Some(Outputs::from_values(COLUMNS, &values))
}

/// `E[p]`, `E[p²]` for `p = xᵀ Q x`, Gaussian x of covariance S (2×2), and
/// first-order bounds of their errors from S's absolute errors `e`:
/// `E[p] = tr(QS)`, `E[p²] = 2 tr((QS)²) + tr(QS)²`, whose derivative in S
/// is `4 QSQ + 2 tr(QS) Q`.
fn power_moments(q: &[[f64; 2]; 2], s: &[[f64; 2]; 2], e: &[[f64; 2]; 2]) -> (f64, f64, f64, f64) {
    let mul = |a: &[[f64; 2]; 2], b: &[[f64; 2]; 2]| {
        let mut r = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j];
            }
        }
        r
    };
    let abs = |a: &[[f64; 2]; 2]| a.map(|row| row.map(f64::abs));
    let qs = mul(q, s);
    let tr = qs[0][0] + qs[1][1];
    let tr2 = qs[0][0] * qs[0][0] + 2.0 * qs[0][1] * qs[1][0] + qs[1][1] * qs[1][1];
    let mean_sq = 2.0 * tr2 + tr * tr;
    let (qa, sa) = (abs(q), abs(s));
    let qsa = mul(&qa, &sa);
    let tra = qsa[0][0] + qsa[1][1];
    let tr2a = qsa[0][0] * qsa[0][0] + 2.0 * qsa[0][1] * qsa[1][0] + qsa[1][1] * qsa[1][1];
    let rounding = 16.0 * f64::EPSILON;
    let dq = mul(&qsa, &qa);
    let mut mean_err = rounding * tra;
    let mut mean_sq_err = rounding * (2.0 * tr2a + tra * tra);
    for i in 0..2 {
        for j in 0..2 {
            mean_err += qa[i][j] * e[j][i];
            mean_sq_err += (4.0 * dq[i][j] + 2.0 * tra * qa[i][j]) * e[j][i];
        }
    }
    (tr, mean_sq, mean_err, mean_sq_err)
}
