//! Column `life_hours` (paper Eq. 7, DESIGN §2) on every model with
//! actuators, through the CLI, against direct numerical expectations:
//!   L = (C/F_m)³ · S · 10⁶ (m), F_m³ = E|F0 + F|³, hours = L/(E|ż|·3600).
//! - random road (quarter car, white w = 2): F, ż zero-mean Gaussian,
//!   σ_F = `force_rms`, σ_ż = `rel_vel_rms` of the same row,
//!   E|F0 + σ_F g|³ by Simpson quadrature against the normal density,
//!   E|ż| = √(2/π) σ_ż;
//! - harmonic (quarter car, rig, half-2dof per end): F(t) = F0 + F̂ sin(ωt+φ),
//!   F̂ = √2 `force_rms`, time average of |F0 + F(t)|³ over a period by fine
//!   sampling, E|ż| = (2/π) · √2 `rel_vel_rms`;
//!
//! For preloads 0, 500 N and 5000 N and non-default C and S; plus the
//! stated figure L ≈ 5.24·10⁸ in at F_m = 500 N with the GSX20 defaults.

mod reference;

use num_complex::Complex64 as C;
use reference::*;
use std::f64::consts::PI;

const TOL: f64 = 1e-6;

/// (label, preload F0 N, C N, S m)
const LIFE_CASES: [(&str, f64, f64, f64); 6] = [
    ("defaults", 0.0, DEFAULT_C, DEFAULT_S),
    ("F0=500", 500.0, DEFAULT_C, DEFAULT_S),
    ("F0=5000", 5000.0, DEFAULT_C, DEFAULT_S),
    ("F0=500 C=20000 S=0.005", 500.0, 20000.0, 0.005),
    ("F0=0 C=3000 S=0.002", 0.0, 3000.0, 0.002),
    ("F0=5000 C=60000 S=0.02", 5000.0, 60000.0, 0.02),
];

fn quarter_vehicle() -> &'static str {
    "[vehicle]\nmodel = \"quarter\"\nsprung_mass = 280.0\nunsprung_mass = 28.0\nsuspension_stiffness = 16000.0\ntire_stiffness = 128000.0\ntire_damping = 0.0\npassive_damping = 0.0\n"
}

const QUARTER_GRID: &str = "\"actuator.motor_constant\" = [150.0, 209.6]\n\"actuator.load_resistance\" = [10.0, 35.0, 200.0]\n\"actuator.skyhook_gain\" = [0.0, 1500.0]\n";
const QUARTER_KEYS: [&str; 3] = [
    "actuator.motor_constant",
    "actuator.load_resistance",
    "actuator.skyhook_gain",
];

fn quarter_random(act: &Act, explicit: bool) -> String {
    format!(
        "name = \"life-quarter\"\n\n{}\n{}\n[road]\nkind = \"iso8608\"\nclass = \"C\"\nwaviness = 2.0\nspeed = 30.0\n\n[outputs]\nweighted_acceleration = false\n\n[grid]\n{QUARTER_GRID}",
        quarter_vehicle(),
        act.toml(explicit)
    )
}

fn quarter_harmonic(act: &Act) -> String {
    format!(
        "name = \"life-quarter-harmonic\"\n\n{}\n{}\n[road]\nkind = \"harmonic\"\namplitude = 0.01\nfrequency = 2.0\n\n[outputs]\nweighted_acceleration = false\n\n[grid]\n\"road.frequency\" = [0.7, 1.5, 2.0, 8.0, 15.0]\n\"actuator.skyhook_gain\" = [0.0, 1500.0]\n",
        quarter_vehicle(),
        act.toml(false)
    )
}

fn with_life(label: &str, f0: f64, c: f64, s: f64) -> (String, Act) {
    (
        label.to_string(),
        Act {
            preload: f0,
            c_rating: c,
            lead: s,
            ..Act::new(209.6, 0.0, 35.0, 0.0)
        },
    )
}

/// Gaussian expectation from the row's own σ_F and σ_ż.
fn gaussian_hours(act: &Act, sigma_f: f64, sigma_v: f64) -> f64 {
    life_hours(
        act,
        gauss_abs_cube_mean(act.preload, sigma_f),
        (2.0 / PI).sqrt() * sigma_v,
    )
}

/// Harmonic expectation from the row's own RMS values (F̂ = √2 σ_F,
/// ż amplitude √2 σ_ż), via the general phasor helper.
fn harmonic_hours(act: &Act, sigma_f: f64, sigma_v: f64) -> f64 {
    let r2 = 2f64.sqrt();
    harmonic_life(act, C::new(r2 * sigma_f, 0.0), C::new(0.0, r2 * sigma_v))
}

#[test]
fn quarter_car_random_road_life_matches_gaussian_quadrature() {
    let mut ck = Checker::new();
    for (label, f0, c, s) in LIFE_CASES {
        let (label, act) = with_life(label, f0, c, s);
        let t = run_study(&quarter_random(&act, false)).table();
        t.assert_all_ok(&label);
        assert_eq!(t.rows.len(), 12, "{label}: row count");
        for row in 0..t.rows.len() {
            let (sf, sv) = (t.num(row, "force_rms"), t.num(row, "rel_vel_rms"));
            let ctx = format!(
                "[quarter iso8608 C 30 m/s, {label}] {} (force_rms={sf:e}, rel_vel_rms={sv:e})",
                grid_ctx(&t, row, &QUARTER_KEYS)
            );
            ck.col(
                &t,
                row,
                &ctx,
                "life_hours",
                gaussian_hours(&act, sf, sv),
                TOL,
            );
        }
    }
    ck.finish("quarter-car random-road life");
}

/// Omitting `dynamic_load_rating`, `lead`, `preload` is the same as giving
/// 1230 lbf = 5471.31 N, 0.4 in = 0.01016 m and 0 explicitly.
#[test]
fn life_defaults_are_the_gsx20_values() {
    let act = Act::new(209.6, 0.0, 35.0, 0.0);
    assert!(
        quarter_random(&act, true).contains("dynamic_load_rating = 5471.3125867704"),
        "test bug: explicit study does not state C"
    );
    let implicit = run_study(&quarter_random(&act, false)).table();
    let explicit = run_study(&quarter_random(&act, true)).table();
    assert_eq!(
        implicit.text, explicit.text,
        "explicit GSX20 defaults differ from the implicit defaults"
    );
}

#[test]
fn quarter_car_harmonic_life_matches_time_average() {
    let mut ck = Checker::new();
    for (label, f0, c, s) in LIFE_CASES {
        let (label, act) = with_life(label, f0, c, s);
        let t = run_study(&quarter_harmonic(&act)).table();
        t.assert_all_ok(&label);
        for row in 0..t.rows.len() {
            let (sf, sv) = (t.num(row, "force_rms"), t.num(row, "rel_vel_rms"));
            let ctx = format!(
                "[quarter harmonic Y=0.01, {label}] {} (force_rms={sf:e}, rel_vel_rms={sv:e})",
                grid_ctx(&t, row, &["road.frequency", "actuator.skyhook_gain"])
            );
            ck.col(
                &t,
                row,
                &ctx,
                "life_hours",
                harmonic_hours(&act, sf, sv),
                TOL,
            );
        }
    }
    ck.finish("quarter-car harmonic life");
}

fn rig_study(act: &Act, amp: f64, grid: &str) -> String {
    format!(
        "name = \"life-rig\"\n\n[vehicle]\nmodel = \"rig\"\nmass = 50.0\nstiffness = 20000.0\n\n{}\n[road]\nkind = \"harmonic\"\namplitude = {amp:?}\nfrequency = 5.0\n\n[outputs]\nweighted_acceleration = false\n\n[grid]\n{grid}",
        act.toml(false)
    )
}

#[test]
fn rig_life_matches_time_average() {
    let mut ck = Checker::new();
    for (label, f0, c, s) in LIFE_CASES {
        let act = Act {
            preload: f0,
            c_rating: c,
            lead: s,
            ..Act::new(50.0, 1.0, 100.0, 0.0)
        };
        let grid = "\"road.frequency\" = [1.0, 3.0, 5.0, 10.0]\n\"actuator.skyhook_gain\" = [0.0, 400.0]\n";
        let t = run_study(&rig_study(&act, 0.005, grid)).table();
        t.assert_all_ok(label);
        for row in 0..t.rows.len() {
            let (sf, sv) = (t.num(row, "force_rms"), t.num(row, "rel_vel_rms"));
            let ctx = format!(
                "[rig, {label}] {} (force_rms={sf:e}, rel_vel_rms={sv:e})",
                grid_ctx(&t, row, &["road.frequency", "actuator.skyhook_gain"])
            );
            ck.col(
                &t,
                row,
                &ctx,
                "life_hours",
                harmonic_hours(&act, sf, sv),
                TOL,
            );
        }
    }
    ck.finish("rig harmonic life");
}

/// half-2dof: each end's life from that end's columns; the vehicle's
/// `life_hours` is the smaller of the two.
#[test]
fn half2dof_life_per_end_and_minimum() {
    let mut ck = Checker::new();
    for (label, f0, c, s) in LIFE_CASES {
        let act = Act {
            preload: f0,
            c_rating: c,
            lead: s,
            ..Act::new(209.6, 1.0, 35.0, 300.0)
        };
        for mode in ["bounce", "pitch"] {
            let text = format!(
                "name = \"life-half2\"\n\n[vehicle]\nmodel = \"half-2dof\"\nbody_mass = 1120.0\ninertia = 1720.0\nfront_distance = 1.056\nrear_distance = 1.584\nfront_stiffness = 16000.0\nrear_stiffness = 20000.0\n\n{}\n[road]\nkind = \"harmonic\"\namplitude = 0.005\nfrequency = 2.0\nmode = \"{mode}\"\n\n[outputs]\nweighted_acceleration = false\n\n[grid]\n\"road.frequency\" = [0.5, 1.0, 2.0, 5.0, 20.0]\n",
                act.toml(false)
            );
            let t = run_study(&text).table();
            t.assert_all_ok(label);
            for row in 0..t.rows.len() {
                let ctx = format!(
                    "[half-2dof {mode}, {label}] road.frequency={}",
                    t.raw(row, "road.frequency")
                );
                let mut ends = Vec::new();
                for e in ["front", "rear"] {
                    let sf = t.num(row, &format!("force_rms_{e}"));
                    let sv = t.num(row, &format!("rel_vel_rms_{e}"));
                    let h = harmonic_hours(&act, sf, sv);
                    ck.col(&t, row, &ctx, &format!("life_hours_{e}"), h, TOL);
                    ends.push(h);
                }
                ck.col(&t, row, &ctx, "life_hours", ends[0].min(ends[1]), TOL);
            }
        }
    }
    ck.finish("half-2dof life");
}

/// The stated figure (DESIGN §2, paper Eq. 7): with F_m = 500 N and the
/// GSX20 defaults, L = (C/500)³ · 0.4 · 10⁶ in ≈ 5.24·10⁸ in. The rig's
/// amplitude is chosen from the hand-written single-DOF closed form so that
/// the actuator's cubic-mean force is exactly 500 N
/// (F_m = F̂ (4/3π)^{1/3}, F̂ = c_e ω|Z|, |Z| ∝ Y); the CLI's hours times
/// E|ż|·3600 is then the travel L, which must be 5.24·10⁸ in.
#[test]
fn stated_figure_l10_at_500_newtons() {
    let act = Act::new(50.0, 1.0, 100.0, 0.0);
    let f_hz = 5.0;
    let w = 2.0 * PI * f_hz;
    let (_, mz) = sdof_magnitudes(50.0, 20000.0, act.c_damp(), w);
    let f_hat_per_m = act.c_damp() * w * mz; // N per m of Y
    let f_hat = 500.0 / (4.0 / (3.0 * PI)).powf(1.0 / 3.0);
    let amp = f_hat / f_hat_per_m;
    let t = run_study(&rig_study(&act, amp, "\"road.frequency\" = [5.0]\n")).table();
    t.assert_all_ok("F_m = 500 N");
    let sf = t.num(0, "force_rms");
    let mut ck = Checker::new();
    let ctx = format!("[rig Y={amp:e} m, f=5 Hz, F_m = 500 N]");
    ck.rel(&ctx, "force_rms", sf, f_hat / 2f64.sqrt(), TOL);
    let mean_speed = 2.0 / PI * w * mz * amp;
    let travel_in = t.num(0, "life_hours") * 3600.0 * mean_speed / INCH;
    let hand = (1230.0 * LBF / 500.0f64).powi(3) * 0.4 * 1e6;
    ck.rel(
        &ctx,
        "life_hours * 3600 * E|zdot| / in (L10 travel)",
        travel_in,
        hand,
        TOL,
    );
    ck.rel(
        &ctx,
        "L10 travel vs the stated 5.24e8 in",
        travel_in,
        5.24e8,
        5e-3,
    );
    ck.finish("stated figure");
}

/// Calibration of the reference plumbing on the model that already exists:
/// the quarter car on a harmonic road, every non-life column against this
/// file's own complex solve of its two equations of motion
///   m1 ẍ1 = −k1 z1 − c_p ż1 + F,  m2 ẍ2 = k1 z1 + c_p ż1 − F − k2 (x2 − y),
///   F = −n c_e ż1 − c_sky ẋ1,  z1 = x1 − x2
/// (tire damping 0). This pins the conventions the other tests share
/// (phasor RMS, sign of the power, skyhook on the absolute body velocity,
/// CSV parsing by column name) to what the CLI already does.
#[test]
fn quarter_car_harmonic_calibrates_the_reference() {
    let (m1, m2, k1, k2) = (280.0, 28.0, 16000.0, 128000.0);
    let amp = 0.01;
    let mut ck = Checker::new();
    for act in [
        Act::new(209.6, 0.0, 35.0, 0.0),
        Act::new(209.6, 3.0, 35.0, 1500.0),
    ] {
        let t = run_study(&quarter_harmonic(&act)).table();
        t.assert_all_ok("quarter calibration");
        for row in 0..t.rows.len() {
            let f_hz = t.num(row, "road.frequency");
            let a = Act {
                c_sky: t.num(row, "actuator.skyhook_gain"),
                ..act
            };
            let s = C::new(0.0, 2.0 * PI * f_hz);
            let d = a.c_damp();
            let y = C::new(amp, 0.0);
            let m = vec![
                vec![m1 * s * s + k1 + s * (d + a.c_sky), -(k1 + s * d)],
                vec![-(k1 + s * d) - s * a.c_sky, m2 * s * s + k1 + s * d + k2],
            ];
            let q = csolve(m, vec![C::new(0.0, 0.0), k2 * y]);
            let z1 = q[0] - q[1];
            let v = s * z1;
            let f = -d * v - a.c_sky * s * q[0];
            let (pm, pr) = power_stats(&a, &[(f, v)]);
            let ctx = format!(
                "[quarter calibration] {} {a:?}",
                grid_ctx(&t, row, &["road.frequency", "actuator.skyhook_gain"])
            );
            ck.col(&t, row, &ctx, "a_rms", rms(s * s * q[0]), TOL);
            ck.col(&t, row, &ctx, "tire_defl_rms", rms(q[1] - y), TOL);
            ck.col(&t, row, &ctx, "travel_rms", rms(z1), TOL);
            ck.col(&t, row, &ctx, "rel_vel_rms", rms(v), TOL);
            ck.col(&t, row, &ctx, "force_rms", rms(f), TOL);
            ck.col_floor(&t, row, &ctx, "power_mean", pm, pr, TOL);
            ck.col(&t, row, &ctx, "power_rms", pr, TOL);
        }
    }
    ck.finish("quarter-car calibration");
}
