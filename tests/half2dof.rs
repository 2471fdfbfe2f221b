//! `model = "half-2dof"` (paper Fig. 2) on a harmonic road, through the CLI,
//! against references computed here:
//! - a complex solve of the 2-DOF equations of motion (heave x, rotation θ)
//!   written from the physics, every column, per end and for the vehicle;
//! - the paper's Eq. 5 by Cramer's rule in the paper's own sign convention;
//! - roll = pitch when a = b and the ends are equal;
//! - single-DOF closed forms where the ends decouple (symmetric bounce, and
//!   unit dynamic index I = M a b);
//! - ISO 2631-1 Wk for `a_w_rms`;
//! - the error contract for a white road, a foreign key, an unknown model.
//!
//! Conventions (the contract handed to the tests): front end at +a, rear at
//! −b; end displacements u_f = x + aθ, u_r = x − bθ; deflections
//! z = u − y; at each end the force on the body is
//! −k z − c_p ż + F, F = −n c_e ż − c_sky u̇;
//! M ẍ = G_f + G_r, I θ̈ = a G_f − b G_r.
//! Road: front y = Y sin ωt, rear +Y sin ωt ("bounce") or −Y sin ωt
//! ("pitch", "roll").

mod reference;

use num_complex::Complex64 as C;
use reference::*;
use std::f64::consts::PI;

const TOL: f64 = 1e-6;
const FREQS: [f64; 5] = [0.5, 1.0, 2.0, 5.0, 20.0];
const RESISTANCES: [f64; 3] = [5.0, 35.0, 200.0];
const GRID: [&str; 2] = ["road.frequency", "actuator.load_resistance"];

#[derive(Clone, Copy, Debug)]
struct Half {
    m: f64,
    inertia: f64,
    a: f64,
    b: f64,
    kf: f64,
    kr: f64,
    cpf: f64,
    cpr: f64,
}

impl Half {
    /// The paper's Ford Focus (Section III).
    fn paper() -> Half {
        Half {
            m: 1120.0,
            inertia: 1720.0,
            a: 1.056,
            b: 1.584,
            kf: 16000.0,
            kr: 20000.0,
            cpf: 0.0,
            cpr: 0.0,
        }
    }
    fn toml(&self) -> String {
        let mut s = format!(
            "[vehicle]\nmodel = \"half-2dof\"\nbody_mass = {:?}\ninertia = {:?}\nfront_distance = {:?}\nrear_distance = {:?}\nfront_stiffness = {:?}\nrear_stiffness = {:?}\n",
            self.m, self.inertia, self.a, self.b, self.kf, self.kr
        );
        // The passive dampers are optional (default 0): written only when set.
        if self.cpf != 0.0 {
            s += &format!("front_passive_damping = {:?}\n", self.cpf);
        }
        if self.cpr != 0.0 {
            s += &format!("rear_passive_damping = {:?}\n", self.cpr);
        }
        s
    }
}

/// Rear input sign of a mode.
fn rear_sign(mode: &str) -> f64 {
    match mode {
        "bounce" => 1.0,
        "pitch" | "roll" => -1.0,
        _ => panic!("test bug: mode {mode}"),
    }
}

fn study(h: &Half, act: &Act, amp: f64, mode: &str, weighted: bool, grid: &str) -> String {
    format!(
        "name = \"half2dof-ref\"\n\n{}\n{}\n[road]\nkind = \"harmonic\"\namplitude = {amp:?}\nfrequency = 2.0\nmode = \"{mode}\"\n\n[outputs]\nweighted_acceleration = {weighted}\n\n[grid]\n{grid}",
        h.toml(),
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

/// Phasors of one end.
#[derive(Clone, Copy, Debug)]
struct End {
    /// body end point displacement u
    u: C,
    /// deflection z = u − y
    z: C,
    /// actuator force F
    f: C,
}

/// Steady-state phasors: (X, Θ, [front, rear]).
struct Resp {
    x: C,
    th: C,
    ends: [End; 2],
    omega: f64,
}

/// The complex solve of the equations of motion. With s = jω and
/// K_i = k_i + s(c_p,i + n c_e), the force on the body at end i is
/// G_i = −K_i (U_i − Y_i) − s c_sky U_i; U_i = X + l_i Θ (l_f = a, l_r = −b):
///   [M s² 0; 0 I s²] [X; Θ] = Σ_i [1; l_i] G_i.
fn solve(h: &Half, act: &Act, amp: f64, f_hz: f64, mode: &str) -> Resp {
    let omega = 2.0 * PI * f_hz;
    let s = C::new(0.0, omega);
    let lever = [h.a, -h.b];
    let k = [h.kf, h.kr];
    let cp = [h.cpf, h.cpr];
    let y = [C::new(amp, 0.0), C::new(amp * rear_sign(mode), 0.0)];
    let mut a = vec![
        vec![h.m * s * s, C::new(0.0, 0.0)],
        vec![C::new(0.0, 0.0), h.inertia * s * s],
    ];
    let mut rhs = vec![C::new(0.0, 0.0); 2];
    for i in 0..2 {
        let kk = k[i] + s * (cp[i] + act.c_damp());
        let diag = kk + s * act.c_sky; // coefficient of U_i in −G_i
        let l = lever[i];
        a[0][0] += diag;
        a[0][1] += diag * l;
        a[1][0] += diag * l;
        a[1][1] += diag * l * l;
        rhs[0] += kk * y[i];
        rhs[1] += kk * y[i] * l;
    }
    let q = csolve(a, rhs);
    let (x, th) = (q[0], q[1]);
    let ends = [0, 1].map(|i| {
        let u = x + lever[i] * th;
        let z = u - y[i];
        let f = -act.c_damp() * s * z - act.c_sky * s * u;
        End { u, z, f }
    });
    Resp { x, th, ends, omega }
}

/// Every column of one row: (name, expected, floor for relative error).
fn expected(h: &Half, act: &Act, amp: f64, f_hz: f64, mode: &str) -> Vec<(String, f64, f64)> {
    let r = solve(h, act, amp, f_hz, mode);
    let s = C::new(0.0, r.omega);
    let mut out = Vec::new();
    let mut per = Vec::new();
    for (i, suffix) in ["front", "rear"].iter().enumerate() {
        let e = r.ends[i];
        let v = s * e.z;
        let (pm, pr) = power_stats(act, &[(e.f, v)]);
        let life = harmonic_life(act, e.f, v);
        let vals = [
            ("a_rms", rms(s * s * e.u), 0.0),
            ("travel_rms", rms(e.z), 0.0),
            ("rel_vel_rms", rms(v), 0.0),
            ("force_rms", rms(e.f), 0.0),
            ("power_mean", pm, pr),
            ("power_rms", pr, 0.0),
            ("life_hours", life, 0.0),
        ];
        for (n, x, fl) in vals {
            out.push((format!("{n}_{suffix}"), x, fl));
        }
        per.push((rms(e.z), rms(v), rms(e.f), life, (e.f, v)));
    }
    let (pm, pr) = power_stats(act, &[per[0].4, per[1].4]);
    // Heave or rotation vanish by symmetry in some configurations (a = b,
    // equal ends): compare those relative to the end accelerations.
    let end_acc = rms(s * s * r.ends[0].u).max(rms(s * s * r.ends[1].u));
    out.push(("a_rms".into(), rms(s * s * r.x), end_acc));
    out.push((
        "pitch_acc_rms".into(),
        rms(s * s * r.th),
        end_acc / (h.a + h.b),
    ));
    out.push(("travel_rms".into(), per[0].0.max(per[1].0), 0.0));
    out.push(("rel_vel_rms".into(), per[0].1.max(per[1].1), 0.0));
    out.push(("force_rms".into(), per[0].2.max(per[1].2), 0.0));
    out.push(("power_mean".into(), pm, pr));
    out.push(("power_rms".into(), pr, 0.0));
    out.push(("life_hours".into(), per[0].3.min(per[1].3), 0.0));
    out
}

/// Runs one configuration over the default grid and checks every column
/// of every row against `expected`.
fn check_config(ck: &mut Checker, name: &str, h: &Half, act: &Act, amp: f64, mode: &str) {
    let text = study(h, act, amp, mode, false, &default_grid());
    let t = run_study(&text).table();
    t.assert_all_ok(name);
    assert_eq!(
        t.rows.len(),
        FREQS.len() * RESISTANCES.len(),
        "{name}: row count"
    );
    for row in 0..t.rows.len() {
        let f_hz = t.num(row, "road.frequency");
        let act_r = Act {
            r_load: t.num(row, "actuator.load_resistance"),
            ..*act
        };
        let ctx = format!(
            "[{name}] mode={mode} {}, {h:?}, {act_r:?}, Y={amp}",
            grid_ctx(&t, row, &GRID)
        );
        for (col, want, floor) in expected(h, &act_r, amp, f_hz, mode) {
            ck.col_floor(&t, row, &ctx, &col, want, floor, TOL);
        }
    }
}

/// Every column against the complex solve: the paper's car in pitch and
/// bounce (no coil resistance, no skyhook), then with coil resistance,
/// skyhook, passive dampers, a damping multiplier, preloads and
/// non-default C and S, and a roll configuration (a = b).
#[test]
fn every_column_matches_complex_solve() {
    let mut ck = Checker::new();
    let paper = Half::paper();
    let plain = Act::new(209.6, 0.0, 35.0, 0.0);
    check_config(&mut ck, "paper pitch", &paper, &plain, 0.005, "pitch");
    check_config(&mut ck, "paper bounce", &paper, &plain, 0.005, "bounce");

    let damped = Half {
        cpf: 300.0,
        cpr: 500.0,
        ..paper
    };
    let sky = Act {
        preload: 500.0,
        c_rating: 20000.0,
        lead: 0.005,
        ..Act::new(209.6, 2.0, 35.0, 600.0)
    };
    check_config(
        &mut ck,
        "sky+rc+passive, F0=500, C, S",
        &damped,
        &sky,
        0.005,
        "pitch",
    );
    let multi = Act {
        n: 1.5,
        preload: 5000.0,
        ..Act::new(150.0, 5.0, 35.0, 1200.0)
    };
    check_config(
        &mut ck,
        "sky+rc, n=1.5, F0=5000",
        &paper,
        &multi,
        0.01,
        "bounce",
    );

    let roll = Half {
        m: 1120.0,
        inertia: 450.0,
        a: 0.745,
        b: 0.745,
        kf: 16000.0,
        kr: 16000.0,
        cpf: 0.0,
        cpr: 0.0,
    };
    check_config(
        &mut ck,
        "roll rc+sky",
        &roll,
        &Act::new(209.6, 1.0, 35.0, 300.0),
        0.005,
        "roll",
    );
    ck.finish("half-2dof vs complex solve");
}

/// Paper Eq. 5, P_total = c₁ω²/2 |Δ₁/Δ₀ − aΔ₂/Δ₀ − Y₁|² + c₂ω²/2 |Δ₁/Δ₀ +
/// bΔ₂/Δ₀ − Y₂|², by Cramer's rule in the paper's sign convention
/// (z₁ = x − aθ − y₁ front, z₂ = x + bθ − y₂ rear: its θ is minus ours,
/// which leaves every power unchanged).
///
/// Eq. 5 is the power of a lossless viscous damper c at each end, so it
/// coincides with `power_mean_front` / `_rear` / `power_mean` exactly when
/// the actuator is the only damper and lossless in the harvesting sense:
/// no coil resistance (r_c = 0, else p = n c_e ż² (1 − n c_e r_c/k_a²)),
/// no skyhook (c_sky = 0), no passive dampers, and c₁ = c₂ = n c_e
/// (n = 1 is the paper's c = c_eq = k_a²/R; DESIGN §2 scales c = n c_eq).
fn paper_eq5(h: &Half, c: f64, amp: f64, f_hz: f64, mode: &str) -> (f64, f64) {
    let w = 2.0 * PI * f_hz;
    let s = C::new(0.0, w);
    let (y1, y2) = (C::new(amp, 0.0), C::new(amp * rear_sign(mode), 0.0));
    let k1 = h.kf + s * c;
    let k2 = h.kr + s * c;
    // M s² X = −K₁(X − aΘ − Y₁) − K₂(X + bΘ − Y₂)
    // I s² Θ =  aK₁(X − aΘ − Y₁) − bK₂(X + bΘ − Y₂)
    let a11 = h.m * s * s + k1 + k2;
    let a12 = -h.a * k1 + h.b * k2;
    let a21 = a12;
    let a22 = h.inertia * s * s + h.a * h.a * k1 + h.b * h.b * k2;
    let r1 = k1 * y1 + k2 * y2;
    let r2 = -h.a * k1 * y1 + h.b * k2 * y2;
    let d0 = a11 * a22 - a12 * a21;
    let d1 = r1 * a22 - a12 * r2;
    let d2 = a11 * r2 - r1 * a21;
    let p1 = c * w * w / 2.0 * (d1 / d0 - h.a * d2 / d0 - y1).norm_sqr();
    let p2 = c * w * w / 2.0 * (d1 / d0 + h.b * d2 / d0 - y2).norm_sqr();
    (p1, p2)
}

#[test]
fn power_matches_paper_eq5_for_a_lossless_damper() {
    let mut ck = Checker::new();
    let roll_car = Half {
        a: 0.745,
        b: 0.745,
        inertia: 450.0,
        kr: 16000.0,
        ..Half::paper()
    };
    for (h, label, modes) in [
        (Half::paper(), "paper car", &["bounce", "pitch"][..]),
        (roll_car, "roll car", &["bounce", "roll"][..]),
    ] {
        for n in [1.0, 2.0] {
            let act = Act {
                n,
                ..Act::new(209.6, 0.0, 35.0, 0.0)
            };
            for &mode in modes {
                let t = run_study(&study(&h, &act, 0.005, mode, false, &default_grid())).table();
                t.assert_all_ok(label);
                for row in 0..t.rows.len() {
                    let f_hz = t.num(row, "road.frequency");
                    let r = t.num(row, "actuator.load_resistance");
                    let c = n * 209.6f64.powi(2) / r;
                    let (p1, p2) = paper_eq5(&h, c, 0.005, f_hz, mode);
                    let ctx = format!(
                        "[Eq. 5, {label}] mode={mode} n={n} {} (c = {c:.3} N s/m)",
                        grid_ctx(&t, row, &GRID)
                    );
                    ck.col(&t, row, &ctx, "power_mean_front", p1, TOL);
                    ck.col(&t, row, &ctx, "power_mean_rear", p2, TOL);
                    ck.col(&t, row, &ctx, "power_mean", p1 + p2, TOL);
                }
            }
        }
    }
    ck.finish("half-2dof vs paper Eq. 5");
}

/// Roll is the pitch model with a = b and equal ends (paper Section II.C):
/// the same study with mode "roll" and "pitch" gives identical rows (every
/// field byte for byte), and both match the reference.
#[test]
fn roll_equals_pitch_with_symmetric_ends() {
    let h = Half {
        m: 1120.0,
        inertia: 450.0,
        a: 0.745,
        b: 0.745,
        kf: 16000.0,
        kr: 16000.0,
        cpf: 150.0,
        cpr: 150.0,
    };
    let act = Act::new(209.6, 1.5, 35.0, 400.0);
    let roll = run_study(&study(&h, &act, 0.005, "roll", false, &default_grid())).table();
    let pitch = run_study(&study(&h, &act, 0.005, "pitch", false, &default_grid())).table();
    assert_eq!(roll.header, pitch.header, "roll and pitch headers differ");
    assert_eq!(roll.rows.len(), pitch.rows.len());
    let mut diffs = Vec::new();
    for row in 0..roll.rows.len() {
        for (j, col) in roll.header.iter().enumerate() {
            if roll.rows[row][j] != pitch.rows[row][j] {
                diffs.push(format!(
                    "row {row} ({}) column `{col}`: roll {} vs pitch {}",
                    grid_ctx(&roll, row, &GRID),
                    roll.rows[row][j],
                    pitch.rows[row][j]
                ));
            }
        }
    }
    assert!(
        diffs.is_empty(),
        "roll != pitch with a = b, equal ends:\n{}",
        diffs.join("\n")
    );
    let mut ck = Checker::new();
    for row in 0..roll.rows.len() {
        let f_hz = roll.num(row, "road.frequency");
        let a = Act {
            r_load: roll.num(row, "actuator.load_resistance"),
            ..act
        };
        let ctx = format!("[roll] {}", grid_ctx(&roll, row, &GRID));
        for (col, want, floor) in expected(&h, &a, 0.005, f_hz, "roll") {
            ck.col_floor(&roll, row, &ctx, &col, want, floor, TOL);
        }
    }
    ck.finish("roll vs reference");
}

/// Per-end single-DOF expectations: mass `m` on spring `k`, passive `cp`,
/// base phasor `y`. Returns the end's (name, value) pairs and its
/// (F, Ż) for sums.
fn sdof_end(
    m: f64,
    k: f64,
    cp: f64,
    act: &Act,
    w: f64,
    y: C,
    suffix: &str,
) -> (Vec<(String, f64)>, (C, C), C) {
    let (x, z) = sdof(m, k, cp + act.c_damp(), act.c_sky, w, y);
    let s = C::new(0.0, w);
    let v = s * z;
    let f = -act.c_damp() * v - act.c_sky * s * x;
    let (pm, pr) = power_stats(act, &[(f, v)]);
    let vals = vec![
        (format!("a_rms_{suffix}"), w * w * x.norm() / 2f64.sqrt()),
        (format!("travel_rms_{suffix}"), z.norm() / 2f64.sqrt()),
        (format!("rel_vel_rms_{suffix}"), w * z.norm() / 2f64.sqrt()),
        (format!("force_rms_{suffix}"), f.norm() / 2f64.sqrt()),
        (format!("power_mean_{suffix}"), pm),
        (format!("power_rms_{suffix}"), pr),
        (format!("life_hours_{suffix}"), harmonic_life(act, f, v)),
    ];
    (vals, (f, v), s * s * x)
}

/// Bounce with a = b and equal ends: by symmetry the rotation is not
/// excited whatever I (the heave–rotation coupling terms Σ l_i K_i = a K −
/// a K vanish, for stiffness, damping and skyhook alike), so θ ≡ 0 and each
/// end is a 1-DOF system of mass M/2 on k and the actuator. I = 1720 is
/// deliberately not M a² (that would decouple the ends for any input,
/// tested below). Closed forms: `sdof` and, without skyhook, the real
/// transmissibility |Z|/Y = mω²/√((k − mω²)² + (ωd)²) with mean power
/// ½ n c_e ω²|Z|² (1 − n c_e r_c/k_a²) and RMS power √(3/2)× that.
#[test]
fn symmetric_bounce_is_two_single_dof_systems() {
    let h = Half {
        m: 1120.0,
        inertia: 1720.0,
        a: 1.3,
        b: 1.3,
        kf: 18000.0,
        kr: 18000.0,
        cpf: 200.0,
        cpr: 200.0,
    };
    let mut ck = Checker::new();
    for act in [
        Act::new(209.6, 2.0, 35.0, 500.0),
        Act::new(209.6, 2.0, 35.0, 0.0),
    ] {
        let t = run_study(&study(&h, &act, 0.005, "bounce", false, &default_grid())).table();
        t.assert_all_ok("symmetric bounce");
        for row in 0..t.rows.len() {
            let f_hz = t.num(row, "road.frequency");
            let a = Act {
                r_load: t.num(row, "actuator.load_resistance"),
                ..act
            };
            let w = 2.0 * PI * f_hz;
            let ctx = format!(
                "[symmetric bounce, c_sky={}] {}",
                a.c_sky,
                grid_ctx(&t, row, &GRID)
            );
            let y = C::new(0.005, 0.0);
            let mut fv = Vec::new();
            let mut acc = C::new(0.0, 0.0);
            for suffix in ["front", "rear"] {
                let (vals, pair, ac) = sdof_end(h.m / 2.0, h.kf, h.cpf, &a, w, y, suffix);
                for (col, want) in vals {
                    let floor = if col.starts_with("power_mean") {
                        1e-3
                    } else {
                        0.0
                    };
                    ck.col_floor(&t, row, &ctx, &col, want, floor, TOL);
                }
                fv.push(pair);
                acc = ac;
            }
            let (pm, pr) = power_stats(&a, &fv);
            ck.col(&t, row, &ctx, "a_rms", acc.norm() / 2f64.sqrt(), TOL);
            ck.col(&t, row, &ctx, "power_mean", pm, TOL);
            ck.col(&t, row, &ctx, "power_rms", pr, TOL);
            // θ̈ ≡ 0: absolute tolerance relative to the heave acceleration
            // seen at a lever of 1 m.
            let scale = acc.norm() / h.a;
            ck.abs(
                &ctx,
                "pitch_acc_rms",
                t.num(row, "pitch_acc_rms"),
                0.0,
                1e-9 * scale,
            );
            if a.c_sky == 0.0 {
                // The real-arithmetic transmissibility, no complex numbers.
                let d = h.cpf + a.c_damp();
                let (mx, mz) = sdof_magnitudes(h.m / 2.0, h.kf, d, w);
                let zdot = w * mz * 0.005;
                let kappa = a.c_damp() * (1.0 - a.c_damp() * a.r_c / (a.k_a * a.k_a));
                let pmean = 0.5 * kappa * zdot * zdot;
                ck.col(
                    &t,
                    row,
                    &ctx,
                    "travel_rms_front",
                    mz * 0.005 / 2f64.sqrt(),
                    TOL,
                );
                ck.col(
                    &t,
                    row,
                    &ctx,
                    "a_rms",
                    w * w * mx * 0.005 / 2f64.sqrt(),
                    TOL,
                );
                ck.col(&t, row, &ctx, "power_mean_front", pmean, TOL);
                ck.col(&t, row, &ctx, "power_mean_rear", pmean, TOL);
                ck.col(&t, row, &ctx, "power_rms_front", pmean * 1.5f64.sqrt(), TOL);
                // Both ends in phase: the summed power is twice one end's.
                ck.col(&t, row, &ctx, "power_rms", 2.0 * pmean * 1.5f64.sqrt(), TOL);
            }
        }
    }
    ck.finish("symmetric bounce vs two 1-DOF systems");
}

/// With unit dynamic index I = M a b the kinetic energy
/// ½Mẋ² + ½Iθ̇² = ½[M(b u̇_f + a u̇_r)² + I(u̇_f − u̇_r)²]/(a+b)² has no
/// cross term u̇_f u̇_r (its coefficient is (M a b − I)/(a+b)²), and every
/// end force depends on that end's u and y only, so the ends are two
/// independent 1-DOF systems: front mass M b/(a+b) on k_f, rear mass
/// M a/(a+b) on k_r, for any a ≠ b, any stiffnesses and any mode.
#[test]
fn unit_dynamic_index_decouples_the_ends() {
    let mut h = Half {
        cpf: 100.0,
        cpr: 250.0,
        ..Half::paper()
    };
    h.inertia = h.m * h.a * h.b;
    let l = h.a + h.b;
    let act = Act {
        preload: 500.0,
        ..Act::new(180.0, 1.5, 35.0, 400.0)
    };
    let mut ck = Checker::new();
    for mode in ["bounce", "pitch"] {
        let t = run_study(&study(&h, &act, 0.005, mode, false, &default_grid())).table();
        t.assert_all_ok("unit dynamic index");
        for row in 0..t.rows.len() {
            let f_hz = t.num(row, "road.frequency");
            let a = Act {
                r_load: t.num(row, "actuator.load_resistance"),
                ..act
            };
            let w = 2.0 * PI * f_hz;
            let ctx = format!(
                "[I = M a b = {:.4}] mode={mode} {}",
                h.inertia,
                grid_ctx(&t, row, &GRID)
            );
            let (vf, pf, af) = sdof_end(
                h.m * h.b / l,
                h.kf,
                h.cpf,
                &a,
                w,
                C::new(0.005, 0.0),
                "front",
            );
            let (vr, pr_, ar) = sdof_end(
                h.m * h.a / l,
                h.kr,
                h.cpr,
                &a,
                w,
                C::new(0.005 * rear_sign(mode), 0.0),
                "rear",
            );
            for (col, want) in vf.into_iter().chain(vr) {
                let floor = if col.starts_with("power_mean") {
                    1e-3
                } else {
                    0.0
                };
                ck.col_floor(&t, row, &ctx, &col, want, floor, TOL);
            }
            let (pm, prms) = power_stats(&a, &[pf, pr_]);
            ck.col_floor(&t, row, &ctx, "power_mean", pm, prms, TOL);
            ck.col(&t, row, &ctx, "power_rms", prms, TOL);
            let heave = (h.b * af + h.a * ar) / l;
            let pitch = (af - ar) / l;
            ck.col(&t, row, &ctx, "a_rms", heave.norm() / 2f64.sqrt(), TOL);
            ck.col(
                &t,
                row,
                &ctx,
                "pitch_acc_rms",
                pitch.norm() / 2f64.sqrt(),
                TOL,
            );
        }
    }
    ck.finish("unit dynamic index vs two 1-DOF systems");
}

/// `a_w_rms = |Wk(j2πf)| · a_rms` for a harmonic road (heave at the
/// default seat, the CG), with Wk from DESIGN §2's four sections.
#[test]
fn weighted_acceleration_is_wk_times_heave_rms() {
    let h = Half::paper();
    let act = Act::new(209.6, 1.0, 35.0, 300.0);
    let grid = format!(
        "\"road.frequency\" = {}\n",
        list(&[0.5, 1.0, 2.0, 5.0, 6.3, 16.0, 20.0])
    );
    let mut ck = Checker::new();
    for mode in ["bounce", "pitch"] {
        let t = run_study(&study(&h, &act, 0.005, mode, true, &grid)).table();
        t.assert_all_ok("a_w_rms");
        for row in 0..t.rows.len() {
            let f_hz = t.num(row, "road.frequency");
            let r = solve(&h, &act, 0.005, f_hz, mode);
            let s = C::new(0.0, r.omega);
            let a_ref = rms(s * s * r.x);
            let ctx = format!(
                "[a_w_rms] mode={mode} f={f_hz} Hz, |Wk|={:.6}",
                wk_abs(f_hz)
            );
            ck.col(&t, row, &ctx, "a_rms", a_ref, TOL);
            ck.col(&t, row, &ctx, "a_w_rms", wk_abs(f_hz) * a_ref, TOL);
        }
    }
    ck.finish("half-2dof a_w_rms");
}

// ------------------------------------------------------------ refusals

fn base_text() -> String {
    study(
        &Half::paper(),
        &Act::new(209.6, 0.0, 35.0, 0.0),
        0.005,
        "pitch",
        false,
        "\"road.frequency\" = [1.0, 2.0]\n",
    )
}

#[test]
fn base_refusal_study_is_valid() {
    let t = run_study(&base_text()).table();
    t.assert_all_ok("base");
}

/// A white (w = 2) random road on half-2dof: the road velocity feeds
/// through the springs' and actuators' forces straight into the body
/// acceleration, force and power, so their variances are infinite. Must be
/// refused in one stderr line naming `road.kind` (or `road`), the line of
/// `kind` (or of `[road]`), and saying why.
#[test]
fn white_random_road_is_refused() {
    let text = base_text().replace(
        "kind = \"harmonic\"\namplitude = 0.005\nfrequency = 2.0\nmode = \"pitch\"\n",
        "kind = \"iso8608\"\nclass = \"C\"\nspeed = 30.0\n",
    );
    assert!(text.contains("iso8608"), "test bug: replacement failed");
    let text = text.replace(
        "\"road.frequency\" = [1.0, 2.0]\n",
        "\"actuator.load_resistance\" = [35.0]\n",
    );
    let lines = [
        line_of(&text, "kind = \"iso8608\""),
        line_of(&text, "[road]"),
    ];
    expect_refusal(
        "half-2dof on iso8608",
        &text,
        &["road.kind", "road"],
        &lines,
        &["feedthrough", "feed-through", "feeds through", "infinite"],
    );
}

#[test]
fn key_of_another_model_is_refused() {
    let text = base_text().replace(
        "inertia = 1720.0\n",
        "inertia = 1720.0\nsprung_mass = 280.0\n",
    );
    let line = line_of(&text, "sprung_mass");
    expect_refusal(
        "sprung_mass in half-2dof",
        &text,
        &["sprung_mass"],
        &[line],
        &[],
    );
}

#[test]
fn unknown_model_is_refused() {
    let text = base_text().replace("model = \"half-2dof\"", "model = \"half-3dof\"");
    let line = line_of(&text, "model = \"half-3dof\"");
    expect_refusal("model half-3dof", &text, &["vehicle.model"], &[line], &[]);
}

// ------------------------------------------------- reference self-checks

/// The reference's independent routes agree with each other: the general
/// complex solve against (i) Eq. 5 by Cramer's rule in the paper's
/// convention, (ii) the single-DOF closed forms where the ends decouple.
#[test]
fn reference_routes_agree() {
    for f_hz in [0.5, 1.3, 2.0, 7.0, 20.0] {
        let w = 2.0 * PI * f_hz;
        let h = Half::paper();
        let act = Act::new(209.6, 0.0, 35.0, 0.0);
        for mode in ["bounce", "pitch"] {
            let e = expected(&h, &act, 0.005, f_hz, mode);
            let get = |n: &str| e.iter().find(|(c, _, _)| c == n).unwrap().1;
            let (p1, p2) = paper_eq5(&h, act.c_e(), 0.005, f_hz, mode);
            assert!(
                (get("power_mean_front") / p1 - 1.0).abs() < 1e-10,
                "f={f_hz} {mode}"
            );
            assert!(
                (get("power_mean_rear") / p2 - 1.0).abs() < 1e-10,
                "f={f_hz} {mode}"
            );
        }
        let mut d = Half {
            cpf: 100.0,
            cpr: 250.0,
            ..Half::paper()
        };
        d.inertia = d.m * d.a * d.b;
        let act = Act::new(180.0, 1.5, 35.0, 400.0);
        let e = expected(&d, &act, 0.005, f_hz, "pitch");
        let get = |n: &str| e.iter().find(|(c, _, _)| c == n).unwrap().1;
        let l = d.a + d.b;
        let (vf, _, _) = sdof_end(
            d.m * d.b / l,
            d.kf,
            d.cpf,
            &act,
            w,
            C::new(0.005, 0.0),
            "front",
        );
        let (vr, _, _) = sdof_end(
            d.m * d.a / l,
            d.kr,
            d.cpr,
            &act,
            w,
            C::new(-0.005, 0.0),
            "rear",
        );
        for (col, want) in vf.into_iter().chain(vr) {
            let got = get(&col);
            assert!(
                (got - want).abs() <= 1e-9 * want.abs().max(1e-3),
                "f={f_hz} {col}: {got} vs {want}"
            );
        }
    }
}

/// The phasor assembly against a time-domain integration of the contract's
/// equations written directly in x, θ (classical RK4, dt = T/4000, from
/// rest until the transient has decayed by e⁻⁴⁰, then one period sampled).
/// Approximate reference (discretisation error ~ (ω dt)⁴): 1e-6.
#[test]
fn reference_solve_matches_time_integration() {
    let h = Half {
        cpf: 300.0,
        cpr: 500.0,
        ..Half::paper()
    };
    let act = Act {
        preload: 500.0,
        ..Act::new(209.6, 2.0, 35.0, 600.0)
    };
    let (amp, f_hz, mode) = (0.005, 2.0, "pitch");
    let w = 2.0 * PI * f_hz;
    let sr = rear_sign(mode);
    let cd = act.c_damp();
    // state [x, θ, ẋ, θ̇]; returns derivative and the two actuator (F, ż)
    let rhs = |t: f64, q: [f64; 4]| -> ([f64; 4], [(f64, f64); 2], f64) {
        let y = [amp * (w * t).sin(), sr * amp * (w * t).sin()];
        let yd = [amp * w * (w * t).cos(), sr * amp * w * (w * t).cos()];
        let lever = [h.a, -h.b];
        let (k, cp) = ([h.kf, h.kr], [h.cpf, h.cpr]);
        let mut g = [0.0; 2];
        let mut fz = [(0.0, 0.0); 2];
        for i in 0..2 {
            let u = q[0] + lever[i] * q[1];
            let ud = q[2] + lever[i] * q[3];
            let (z, zd) = (u - y[i], ud - yd[i]);
            let f = -cd * zd - act.c_sky * ud;
            g[i] = -k[i] * z - cp[i] * zd + f;
            fz[i] = (f, zd);
        }
        let xdd = (g[0] + g[1]) / h.m;
        let tdd = (h.a * g[0] - h.b * g[1]) / h.inertia;
        ([q[2], q[3], xdd, tdd], fz, xdd)
    };
    let period = 1.0 / f_hz;
    let steps = 4000usize;
    let dt = period / steps as f64;
    let mut q = [0.0; 4];
    let mut t = 0.0;
    let add = |a: [f64; 4], b: [f64; 4], s: f64| {
        [
            a[0] + s * b[0],
            a[1] + s * b[1],
            a[2] + s * b[2],
            a[3] + s * b[3],
        ]
    };
    let n_periods = 60; // slowest decay rate > 1.3/s, 30 s
    let mut acc2 = 0.0;
    let mut pf = 0.0;
    let mut pr2 = 0.0;
    for p in 0..n_periods {
        for _ in 0..steps {
            if p == n_periods - 1 {
                let (_, fz, xdd) = rhs(t, q);
                acc2 += xdd * xdd;
                let pfront = inst_power(&act, fz[0].0, fz[0].1);
                let prear = inst_power(&act, fz[1].0, fz[1].1);
                pf += pfront;
                pr2 += (pfront + prear).powi(2);
            }
            let k1 = rhs(t, q).0;
            let k2 = rhs(t + dt / 2.0, add(q, k1, dt / 2.0)).0;
            let k3 = rhs(t + dt / 2.0, add(q, k2, dt / 2.0)).0;
            let k4 = rhs(t + dt, add(q, k3, dt)).0;
            for j in 0..4 {
                q[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
            t += dt;
        }
    }
    let n = steps as f64;
    let e = expected(&h, &act, amp, f_hz, mode);
    let get = |c: &str| e.iter().find(|(n, _, _)| n == c).unwrap().1;
    for (name, td) in [
        ("a_rms", (acc2 / n).sqrt()),
        ("power_mean_front", pf / n),
        ("power_rms", (pr2 / n).sqrt()),
    ] {
        let want = get(name);
        assert!(
            (td / want - 1.0).abs() < 1e-6,
            "{name}: time domain {td} vs phasor {want}"
        );
    }
}
