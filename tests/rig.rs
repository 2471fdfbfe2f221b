//! `model = "rig"` (paper Section IV: a mass on support springs and the
//! regenerative actuator, base driven by a shaker y = Y sin ωt), through
//! the CLI, against the single-DOF steady state written out by hand.
//!
//! m ẍ = −k z − c_p ż + F, z = x − y, F = −n c_e ż − c_sky ẋ.
//! Phasors (s = jω, d = c_p + n c_e):
//!   X/Y = (k + jωd) / (k − mω² + jω(d + c_sky))
//!   Z/Y = (mω² − jω c_sky) / (k − mω² + jω(d + c_sky))
//! and, for c_sky = 0, the real transmissibilities
//!   |X|/Y = √(k² + (ωd)²) / √((k − mω²)² + (ωd)²),
//!   |Z|/Y = mω² / √((k − mω²)² + (ωd)²).

mod reference;

use num_complex::Complex64 as C;
use reference::*;
use std::f64::consts::PI;

const TOL: f64 = 1e-6;
/// 3.1831 Hz is the undamped resonance √(k/m) = 20 rad/s of the base rig.
const FREQS: [f64; 6] = [1.0, 3.0, 3.1831, 5.0, 10.0, 20.0];
const RESISTANCES: [f64; 3] = [10.0, 100.0, 1000.0];
const GRID: [&str; 2] = ["road.frequency", "actuator.load_resistance"];

#[derive(Clone, Copy, Debug)]
struct Rig {
    m: f64,
    k: f64,
    cp: f64,
    /// `rectifier_efficiency`; None = key omitted (default 1).
    eta: Option<f64>,
}

const RIG: Rig = Rig {
    m: 50.0,
    k: 20000.0,
    cp: 0.0,
    eta: None,
};

fn study(rig: &Rig, act: &Act, amp: f64, grid: &str) -> String {
    let mut v = format!(
        "[vehicle]\nmodel = \"rig\"\nmass = {:?}\nstiffness = {:?}\n",
        rig.m, rig.k
    );
    if rig.cp != 0.0 {
        v += &format!("passive_damping = {:?}\n", rig.cp);
    }
    if let Some(e) = rig.eta {
        v += &format!("rectifier_efficiency = {e:?}\n");
    }
    format!(
        "name = \"rig-ref\"\n\n{v}\n{}\n[road]\nkind = \"harmonic\"\namplitude = {amp:?}\nfrequency = 5.0\n\n[outputs]\nweighted_acceleration = false\n\n[grid]\n{grid}",
        act.toml(false)
    )
}

fn default_grid() -> String {
    format!(
        "\"road.frequency\" = {}\n\"actuator.load_resistance\" = {}\n",
        list(&FREQS),
        list(&RESISTANCES)
    )
}

/// Runs the study and yields each row with its actuator (R from the grid).
fn rows(text: &str, act: &Act) -> (Table, Vec<(usize, f64, Act)>) {
    let t = run_study(text).table();
    t.assert_all_ok("rig");
    assert_eq!(
        t.rows.len(),
        FREQS.len() * RESISTANCES.len(),
        "rig row count"
    );
    let v = (0..t.rows.len())
        .map(|r| {
            (
                r,
                t.num(r, "road.frequency"),
                Act {
                    r_load: t.num(r, "actuator.load_resistance"),
                    ..*act
                },
            )
        })
        .collect();
    (t, v)
}

/// Without skyhook: every column from the real transmissibility, in closed
/// form: a = ω²|X|/√2, z = |Z|/√2, ż = ω|Z|/√2, F = n c_e ω|Z|/√2;
/// p = κ ż² with κ = n c_e (1 − n c_e r_c/k_a²), so mean ½κ(ω|Z|)² and
/// RMS √(3/8)·κ(ω|Z|)²; life with F_m³ = (4/3π) F̂³ (F0 = 0) and
/// E|ż| = (2/π) ω|Z|.
#[test]
fn closed_form_without_skyhook() {
    let amp = 0.005;
    let mut ck = Checker::new();
    for (rig, act, label) in [
        (RIG, Act::new(50.0, 1.0, 100.0, 0.0), "paper rig"),
        (
            Rig { cp: 200.0, ..RIG },
            Act::new(50.0, 1.0, 100.0, 0.0),
            "passive 200",
        ),
        (RIG, Act::new(209.6, 0.0, 100.0, 0.0), "GSX20 k_a, r_c=0"),
        (
            Rig { cp: 50.0, ..RIG },
            Act {
                n: 0.5,
                ..Act::new(80.0, 4.0, 100.0, 0.0)
            },
            "n=0.5",
        ),
    ] {
        let (t, rs) = rows(&study(&rig, &act, amp, &default_grid()), &act);
        for (row, f_hz, a) in rs {
            let w = 2.0 * PI * f_hz;
            let d = rig.cp + a.c_damp();
            let (mx, mz) = sdof_magnitudes(rig.m, rig.k, d, w);
            let (x, z) = (mx * amp, mz * amp);
            let v = w * z;
            let f = a.c_damp() * v;
            let kappa = a.c_damp() * (1.0 - a.c_damp() * a.r_c / (a.k_a * a.k_a));
            let pmean = 0.5 * kappa * v * v;
            let prms = (3.0f64 / 8.0).sqrt() * kappa * v * v;
            let fm3 = 4.0 / (3.0 * PI) * f.powi(3);
            let hours = a.c_rating.powi(3) / fm3 * a.lead * 1e6 / (2.0 / PI * v * 3600.0);
            let ctx = format!(
                "[rig {label}] {rig:?} {a:?} Y={amp} {}",
                grid_ctx(&t, row, &GRID)
            );
            let r2 = 2f64.sqrt();
            ck.col(&t, row, &ctx, "a_rms", w * w * x / r2, TOL);
            ck.col(&t, row, &ctx, "travel_rms", z / r2, TOL);
            ck.col(&t, row, &ctx, "rel_vel_rms", v / r2, TOL);
            ck.col(&t, row, &ctx, "force_rms", f / r2, TOL);
            ck.col(&t, row, &ctx, "power_mean", pmean, TOL);
            ck.col(&t, row, &ctx, "power_rms", prms, TOL);
            ck.col(&t, row, &ctx, "life_hours", hours, TOL);
        }
    }
    ck.finish("rig closed form, no skyhook");
}

/// With skyhook (and a damping multiplier, passive damping, coil
/// resistance, a preload): the complex closed-form ratio, with the period
/// averages of p = −Fż − (F/k_a)² r_c from the phasor identities
/// mean = −½Re(F Ż*) − ½|F|² r_c/k_a², RMS = √(P0² + |P2|²/2),
/// P2 = −½ F Ż − ½ F² r_c/k_a², and the life from a fine time average.
#[test]
fn closed_form_with_skyhook() {
    let amp = 0.004;
    let rig = Rig { cp: 80.0, ..RIG };
    let mut ck = Checker::new();
    for act in [
        Act {
            n: 1.5,
            preload: 500.0,
            ..Act::new(50.0, 1.0, 100.0, 300.0)
        },
        Act {
            c_rating: 8000.0,
            lead: 0.005,
            preload: 5000.0,
            ..Act::new(120.0, 2.0, 100.0, 1500.0)
        },
    ] {
        let (t, rs) = rows(&study(&rig, &act, amp, &default_grid()), &act);
        for (row, f_hz, a) in rs {
            let w = 2.0 * PI * f_hz;
            let s = C::new(0.0, w);
            let (x, z) = sdof(
                rig.m,
                rig.k,
                rig.cp + a.c_damp(),
                a.c_sky,
                w,
                C::new(amp, 0.0),
            );
            let v = s * z;
            let f = -a.c_damp() * v - a.c_sky * s * x;
            let r = a.r_c / (a.k_a * a.k_a);
            let p0 = -0.5 * (f * v.conj()).re - 0.5 * f.norm_sqr() * r;
            let p2 = -0.5 * f * v - 0.5 * f * f * r;
            let prms = (p0 * p0 + p2.norm_sqr() / 2.0).sqrt();
            let hours = life_hours(
                &a,
                harmonic_abs_cube_mean(a.preload, f.norm()),
                2.0 / PI * v.norm(),
            );
            let ctx = format!(
                "[rig skyhook] {rig:?} {a:?} Y={amp} {}",
                grid_ctx(&t, row, &GRID)
            );
            let r2 = 2f64.sqrt();
            ck.col(&t, row, &ctx, "a_rms", w * w * x.norm() / r2, TOL);
            ck.col(&t, row, &ctx, "travel_rms", z.norm() / r2, TOL);
            ck.col(&t, row, &ctx, "rel_vel_rms", v.norm() / r2, TOL);
            ck.col(&t, row, &ctx, "force_rms", f.norm() / r2, TOL);
            ck.col_floor(&t, row, &ctx, "power_mean", p0, prms, TOL);
            ck.col(&t, row, &ctx, "power_rms", prms, TOL);
            ck.col(&t, row, &ctx, "life_hours", hours, TOL);
        }
    }
    ck.finish("rig closed form with skyhook");
}

/// `rectifier_efficiency = 0.8` multiplies `power_mean` and `power_rms` by
/// exactly 0.8 (to 1e-12: one rounding of the product) and leaves every
/// other column byte-identical (forces, motion and life unchanged); an
/// explicit 1.0 is the default.
#[test]
fn rectifier_efficiency_scales_power_only() {
    let act = Act::new(50.0, 1.0, 100.0, 200.0);
    let base = run_study(&study(&RIG, &act, 0.005, &default_grid())).table();
    let one = run_study(&study(
        &Rig {
            eta: Some(1.0),
            ..RIG
        },
        &act,
        0.005,
        &default_grid(),
    ))
    .table();
    let eta = run_study(&study(
        &Rig {
            eta: Some(0.8),
            ..RIG
        },
        &act,
        0.005,
        &default_grid(),
    ))
    .table();
    assert_eq!(
        base.text, one.text,
        "rectifier_efficiency = 1.0 differs from the default"
    );
    assert_eq!(base.header, eta.header);
    let mut ck = Checker::new();
    for row in 0..base.rows.len() {
        let ctx = format!("[rectifier 0.8] {}", grid_ctx(&base, row, &GRID));
        for (j, col) in base.header.iter().enumerate() {
            if col == "power_mean" || col == "power_rms" {
                ck.col(&eta, row, &ctx, col, 0.8 * base.num(row, col), 1e-12);
            } else {
                ck.checked += 1;
                if base.rows[row][j] != eta.rows[row][j] {
                    ck.failures.push(format!(
                        "{ctx}: column `{col}` changed with the efficiency: {} -> {}",
                        base.rows[row][j], eta.rows[row][j]
                    ));
                }
            }
        }
    }
    ck.finish("rectifier efficiency");
}

#[test]
fn rectifier_efficiency_out_of_range_is_refused() {
    let act = Act::new(50.0, 1.0, 100.0, 0.0);
    for bad in [1.5, 0.0, -0.2] {
        let text = study(
            &Rig {
                eta: Some(bad),
                ..RIG
            },
            &act,
            0.005,
            "\"road.frequency\" = [5.0]\n",
        );
        let line = line_of(&text, "rectifier_efficiency");
        expect_refusal(
            &format!("rectifier_efficiency = {bad}"),
            &text,
            &["vehicle.rectifier_efficiency"],
            &[line],
            &[],
        );
    }
}

#[test]
fn key_of_another_model_is_refused() {
    let act = Act::new(50.0, 1.0, 100.0, 0.0);
    let text = study(&RIG, &act, 0.005, "\"road.frequency\" = [5.0]\n").replace(
        "stiffness = 20000.0\n",
        "stiffness = 20000.0\nbody_mass = 1120.0\n",
    );
    let line = line_of(&text, "body_mass");
    expect_refusal("body_mass in rig", &text, &["body_mass"], &[line], &[]);
}
