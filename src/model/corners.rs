//! The state-space form shared by the multi-wheel models: a rigid body
//! (heave, pitch and, for the full car, roll) on `nc` corners, each with a
//! suspension spring, a parallel damper and an actuator between the body
//! and an unsprung mass, and a tire (spring and damper) to the road.
//!
//! States `x = [z_s (nc), z_t (nc), v_b (nb), v_w (nc)]`: suspension
//! deflections `z_s,c = x_b + p_x,c θ + p_y,c φ − x_w,c` (m), tire
//! deflections `z_t,c = x_w,c − y_c` (m), body heave/pitch/roll rates
//! (m/s, rad/s, rad/s) and wheel velocities (m/s). Inputs: the road
//! velocities `u_c = ẏ_c` (m/s), one per corner. About the static
//! equilibrium (gravity drops out).
//!
//! Corner force on the body `T_c = −k_s z_s − c_p ż_s + F_c − F_arb,c`,
//! actuator `F_c = −n c_e ż_s − c_sky (body velocity at c)`, anti-roll bar
//! `F_arb = k_arb (z_s,l − z_s,r)` on the left corner and its negative on
//! the right. `M v̇_b = Σ T_c`, `I_θ θ̈ = Σ p_x T_c`, `I_φ φ̈ = Σ p_y T_c`,
//! `m_w v̇_w = −T_c − k_t z_t − c_t ż_t`.
//!
//! With four corners this choice of states has one exact zero eigenvalue:
//! the warp of `z_s + z_t` (a rigid body cannot take the road's warp) has
//! no restoring force in these coordinates (see the `wheels` module, which
//! removes it before any solve).

use super::columns::{column, Column, Rule};
use super::VehicleSystem;
use crate::actuator::Actuator;

/// One corner (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corner {
    /// Position from the CG: x forward, y left, m.
    pub px: f64,
    pub py: f64,
    /// Suspension stiffness, N/m.
    pub suspension_stiffness: f64,
    /// Parallel viscous damping, N s/m.
    pub passive_damping: f64,
    /// Unsprung mass, kg.
    pub unsprung_mass: f64,
    /// Tire stiffness, N/m.
    pub tire_stiffness: f64,
    /// Tire damping, N s/m.
    pub tire_damping: f64,
    /// Static wheel load (body share plus unsprung weight), N.
    pub static_load: f64,
    /// The corner's actuator.
    pub actuator: Actuator,
}

/// The body: mass (kg) and inertias (kg m²); `roll_inertia` None for a
/// half car (heave and pitch only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub mass: f64,
    pub pitch_inertia: f64,
    pub roll_inertia: Option<f64>,
}

impl Body {
    /// Body degrees of freedom (2 or 3).
    pub fn dof(&self) -> usize {
        if self.roll_inertia.is_some() {
            3
        } else {
            2
        }
    }
}

/// Largest extended length `n + m` of a multi-wheel system (full car: 15 + 4).
pub const MAX_EXTENDED: usize = 19;

/// Index of the first per-corner signal (after seat, pitch, roll).
pub const fn corner_signal(nb: usize, c: usize) -> usize {
    nb + 5 * c
}

/// Writes the state space of `body` on `corners` into `sys`. `antiroll`
/// lists `(left corner, right corner, k_arb N/m)`; `seat` is `[p_x, p_y]`.
///
/// Signals: 0 seat acceleration (m/s²), 1 pitch acceleration (rad/s²),
/// 2 roll acceleration (full car), then per corner `c` from
/// [`corner_signal`]: body acceleration at the corner, tire deflection,
/// suspension travel, relative velocity, actuator force. Power forms: 0 the
/// total, then one per corner (the actuators' own forms,
/// [`VehicleSystem::use_actuator_forms`]). Scales: per corner `k_t / static load` (1/m).
pub fn build(
    body: &Body,
    corners: &[Corner],
    antiroll: &[(usize, usize, f64)],
    seat: [f64; 2],
    sys: &mut VehicleSystem,
) {
    let nc = corners.len();
    let nb = body.dof();
    let n = 3 * nc + nb;
    let e = n + nc;
    debug_assert!(e <= MAX_EXTENDED);
    type Row = [f64; MAX_EXTENDED];
    let zero: Row = [0.0; MAX_EXTENDED];
    let (zs, zt, vb, vw, u) = (0, nc, 2 * nc, 2 * nc + nb, n);
    let unit = |i: usize| {
        let mut r = zero;
        r[i] = 1.0;
        r
    };
    let combine = |terms: &[(f64, &Row)]| {
        let mut r = zero;
        for (k, row) in terms {
            for j in 0..e {
                r[j] += k * row[j];
            }
        }
        r
    };
    // Body velocity at a point (p_x, p_y).
    let point_velocity = |px: f64, py: f64| {
        let mut r = unit(vb);
        r[vb + 1] = px;
        if nb == 3 {
            r[vb + 2] = py;
        }
        r
    };
    let mut strokes = [zero; 4];
    let mut forces = [zero; 4];
    let mut totals = [zero; 4];
    for (c, k) in corners.iter().enumerate() {
        let body_c = point_velocity(k.px, k.py);
        let stroke = combine(&[(1.0, &body_c), (-1.0, &unit(vw + c))]);
        let ce = k.actuator.electrical_damping();
        let force = combine(&[(-ce, &stroke), (-k.actuator.skyhook_gain, &body_c)]);
        let mut total = combine(&[(1.0, &force), (-k.passive_damping, &stroke)]);
        total[zs + c] -= k.suspension_stiffness;
        strokes[c] = stroke;
        forces[c] = force;
        totals[c] = total;
    }
    for &(l, r, k) in antiroll {
        totals[l][zs + l] -= k;
        totals[l][zs + r] += k;
        totals[r][zs + r] -= k;
        totals[r][zs + l] += k;
    }
    let mut rates = [zero; MAX_EXTENDED];
    for c in 0..nc {
        rates[zs + c] = strokes[c];
        rates[zt + c] = combine(&[(1.0, &unit(vw + c)), (-1.0, &unit(u + c))]);
    }
    let mut body_acc = [zero; 3];
    for (c, k) in corners.iter().enumerate() {
        let t = totals[c];
        let lever = [1.0, k.px, k.py];
        let inertia = [
            body.mass,
            body.pitch_inertia,
            body.roll_inertia.unwrap_or(1.0),
        ];
        for d in 0..nb {
            for j in 0..e {
                body_acc[d][j] += lever[d] * t[j] / inertia[d];
            }
        }
    }
    rates[vb..vb + nb].copy_from_slice(&body_acc[..nb]);
    for (c, k) in corners.iter().enumerate() {
        let tire_rate = rates[zt + c];
        let mut r = combine(&[(-1.0, &totals[c]), (-k.tire_damping, &tire_rate)]);
        r[zt + c] -= k.tire_stiffness;
        for v in r.iter_mut() {
            *v /= k.unsprung_mass;
        }
        rates[vw + c] = r;
    }
    sys.clear(n, nc);
    for (i, row) in rates.iter().enumerate().take(n) {
        sys.a[i * n..(i + 1) * n].copy_from_slice(&row[..n]);
        sys.b[i * nc..(i + 1) * nc].copy_from_slice(&row[n..e]);
    }
    let point_acc = |px: f64, py: f64| {
        let terms = [(1.0, &body_acc[0]), (px, &body_acc[1]), (py, &body_acc[2])];
        combine(&terms[..nb])
    };
    sys.push_signal(&point_acc(seat[0], seat[1])[..e]);
    for acc in body_acc.iter().take(nb).skip(1) {
        sys.push_signal(&acc[..e]);
    }
    for (c, k) in corners.iter().enumerate() {
        sys.push_signal(&point_acc(k.px, k.py)[..e]);
        sys.push_signal(&unit(zt + c)[..e]);
        sys.push_signal(&unit(zs + c)[..e]);
        sys.push_signal(&strokes[c][..e]);
        sys.push_signal(&forces[c][..e]);
    }
    for k in corners {
        sys.scales.push(k.tire_stiffness / k.static_load);
    }
    for (c, k) in corners.iter().enumerate() {
        let s = corner_signal(nb, c);
        sys.actuators.push(k.actuator.signals(s + 4, s + 3));
    }
    // Each corner's power over its force and stroke-velocity signals.
    sys.use_actuator_forms();
}

/// Number of per-corner columns.
pub const CORNER_COLUMNS: usize = 10;

/// The ten per-corner columns with the corner's suffix: names and meanings.
macro_rules! corner_names {
    ($s:literal, $where:literal) => {
        [
            (
                concat!("a_rms_", $s),
                concat!("RMS vertical body acceleration at the ", $where),
            ),
            (
                concat!("tire_defl_rms_", $s),
                concat!("RMS tire deflection at the ", $where),
            ),
            (
                concat!("tire_load_ratio_", $s),
                concat!("dynamic / static tire load at the ", $where),
            ),
            (
                concat!("travel_rms_", $s),
                concat!("RMS suspension travel at the ", $where),
            ),
            (
                concat!("rel_vel_rms_", $s),
                concat!("RMS relative velocity at the ", $where),
            ),
            (
                concat!("force_rms_", $s),
                concat!("RMS actuator force at the ", $where),
            ),
            (
                concat!("power_mean_", $s),
                concat!("mean harvested power at the ", $where),
            ),
            (
                concat!("power_rms_", $s),
                concat!("RMS instantaneous power at the ", $where),
            ),
            (
                concat!("life_hours_", $s),
                concat!("actuator L10 travel life at the ", $where),
            ),
            (
                concat!("liftoff_probability_", $s),
                concat!("probability the tire leaves the road at the ", $where),
            ),
        ]
    };
}
pub(crate) use corner_names;

/// Units of the per-corner columns, in their order.
const CORNER_UNITS: [&str; CORNER_COLUMNS] =
    ["m/s^2", "m", "-", "m", "m/s", "N", "W", "W", "h", "-"];

/// The per-corner columns of corner `c` of a body with `nb` DOF.
pub const fn corner_block(
    names: [(&'static str, &'static str); CORNER_COLUMNS],
    nb: usize,
    c: usize,
) -> [Column; CORNER_COLUMNS] {
    let s = corner_signal(nb, c);
    let rules = [
        Rule::Rms(s),
        Rule::Rms(s + 1),
        Rule::RmsScaled(s + 1, c),
        Rule::Rms(s + 2),
        Rule::Rms(s + 3),
        Rule::Rms(s + 4),
        Rule::PowerMean(1 + c),
        Rule::PowerRms(1 + c),
        Rule::LifeHours(c),
        Rule::Liftoff(s + 1, c),
    ];
    let mut out = [column("", "", "", Rule::Rms(0)); CORNER_COLUMNS];
    let mut k = 0;
    while k < CORNER_COLUMNS {
        out[k] = column(names[k].0, CORNER_UNITS[k], names[k].1, rules[k]);
        k += 1;
    }
    out
}
