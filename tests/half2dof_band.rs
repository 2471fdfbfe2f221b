//! Band-limited random-road outputs of `model = "half-2dof"` (paper Fig. 2)
//! against a reference written here from the equations of motion:
//!
//! - the frequency response of the 2-DOF body (heave x, rotation θ, front
//!   up), a complex 2×2 solve per frequency by Cramer's rule in the body
//!   velocities, with the rear road velocity `e^{−jωτ}` times the front's,
//!   `τ = (a + b)/V` exactly;
//! - the exact one-sided road-velocity PSD in Hz,
//!   `G_u(f) = (2πf)² G_q(f/V)/V` (power law `C_sp n^{−N}`, or ISO 8608
//!   `G_q(n0) (n/n0)^{−w}`, n0 = 0.1 cycles/m);
//! - adaptive Gauss–Kronrod (G7K15) quadrature in `ln f` over the band of
//!   `Re(H_i H_j*) G_u(f)` for every pair of output signals and of
//!   `|Wk|² |H_a|² G_u(f)`, to ~1e-13 relative;
//! - ISO 2631-1 Wk from the four sections of DESIGN.md §2 (checked against
//!   the standard's table);
//! - the mean power `E[p] = ∫ (−Re(F ż*) − l |F|²) G_u df`, `l = r_c/k_a²`,
//!   and `E[p²]` by Isserlis' theorem written out as a sum over index
//!   quadruples (`E[s_i s_j s_k s_l] = Σ_ij Σ_kl + Σ_ik Σ_jl + Σ_il Σ_jk`)
//!   for the real covariance Σ of `[F_f, ż_f, F_r, ż_r]`, so the summed
//!   power carries the cross-covariances between the ends.
//!
//! Conventions (DESIGN.md §2 and the model's docs): end deflections
//! `z_f = x + aθ − y_f`, `z_r = x − bθ − y_r`; per end the total force on
//! the body `F_tot = −k z − (c_p + n c_e) ż − c_sky v_end`, the actuator
//! force `F = −n c_e ż − c_sky v_end`, `c_e = k_a²/(r_c + R)`,
//! `v_end = ẋ + aθ̇` (front) or `ẋ − bθ̇` (rear), the power
//! `p = −F ż − (F/k_a)² r_c`; `M ẍ = F_f,tot + F_r,tot`,
//! `I θ̈ = a F_f,tot − b F_r,tot`.
//!
//! The function under test is `regenopt::bandlimited::band_response`; the
//! design comes from a study TOML. Nothing of regenopt is used to build the
//! reference. The CLI part checks that `regenopt run` refuses such a study
//! (direct feedthrough) and that `regenopt schedule` accepts it, writing
//! per-end band-limited columns that also match the reference.
// The Gauss–Kronrod nodes and weights are QUADPACK's published digits.
#![allow(clippy::excessive_precision)]

use num_complex::Complex64 as C;
use regenopt::bandlimited::band_response;
use regenopt::{Evaluation, Study};
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::path::Path;
use std::process::Command;

/// Relative agreement demanded of every column.
const TOL: f64 = 1e-10;
/// Relative accuracy the reference quadrature aims at.
const QUAD_TOL: f64 = 1e-13;
const BANDS: [[f64; 2]; 3] = [[0.5, 1.5], [1.5, 4.0], [8.0, 15.0]];
const RESISTANCES: [f64; 3] = [5.0, 35.0, 300.0];
/// Spatial reference frequency, cycles/m.
const N0: f64 = 0.1;

// ---------------------------------------------------------------------------
// Adaptive Gauss–Kronrod (G7K15) quadrature of a vector of integrands
// ---------------------------------------------------------------------------

/// Kronrod nodes on [0, 1) (symmetric; the last is the centre).
const XGK: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
];
/// Kronrod weights at XGK.
const WGK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
/// Gauss 7-point weights at XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

/// Kronrod and Gauss estimates of `∫_a^b g` (vector-valued, length `dim`).
fn gk15(g: &dyn Fn(f64, &mut [f64]), a: f64, b: f64, dim: usize) -> (Vec<f64>, Vec<f64>) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mut k = vec![0.0; dim];
    let mut gs = vec![0.0; dim];
    let mut v = vec![0.0; dim];
    for (i, (&x, &wk)) in XGK.iter().zip(&WGK).enumerate() {
        let points: &[f64] = if x == 0.0 { &[0.0] } else { &[-x, x] };
        for &t in points {
            g(c + h * t, &mut v);
            for d in 0..dim {
                k[d] += wk * v[d];
                if i % 2 == 1 {
                    gs[d] += WG[i / 2] * v[d];
                }
            }
        }
    }
    for d in 0..dim {
        k[d] *= h;
        gs[d] *= h;
    }
    (k, gs)
}

/// `∫_a^b g` with `|K15 − G7|` on every accepted interval below
/// `tol · scale_d · (width share)` for every component `d`, where
/// `scale(estimate)` gives the scale of each component from a pilot
/// estimate (so cross terms are judged against their diagonal entries).
fn integrate(
    g: &dyn Fn(f64, &mut [f64]),
    a: f64,
    b: f64,
    dim: usize,
    tol: f64,
    scale: &dyn Fn(&[f64]) -> Vec<f64>,
) -> Vec<f64> {
    let pilot_panels = 16;
    let h = (b - a) / pilot_panels as f64;
    let mut pilot = vec![0.0; dim];
    for p in 0..pilot_panels {
        let (k, _) = gk15(g, a + p as f64 * h, a + (p + 1) as f64 * h, dim);
        for d in 0..dim {
            pilot[d] += k[d];
        }
    }
    let s = scale(&pilot);
    assert!(s.iter().all(|v| *v > 0.0 && v.is_finite()), "scales {s:?}");
    let mut total = vec![0.0; dim];
    let mut stack = vec![(a, b, 0usize)];
    while let Some((lo, hi, depth)) = stack.pop() {
        let (k, gs) = gk15(g, lo, hi, dim);
        let share = (hi - lo) / (b - a);
        let ok = (0..dim).all(|d| (k[d] - gs[d]).abs() <= tol * s[d] * share);
        if ok {
            for d in 0..dim {
                total[d] += k[d];
            }
        } else {
            assert!(
                depth < 40,
                "reference quadrature did not converge on [{lo}, {hi}]"
            );
            let mid = 0.5 * (lo + hi);
            stack.push((lo, mid, depth + 1));
            stack.push((mid, hi, depth + 1));
        }
    }
    total
}

#[test]
fn gauss_kronrod_digits_integrate_polynomials_exactly() {
    let dim = 24;
    let g = |x: f64, out: &mut [f64]| {
        for (k, o) in out.iter_mut().enumerate() {
            *o = x.powi(k as i32);
        }
    };
    let (k, gs) = gk15(&g, -1.0, 1.0, dim);
    for p in 0..dim {
        let exact = if p % 2 == 1 {
            0.0
        } else {
            2.0 / (p + 1) as f64
        };
        if p <= 22 {
            assert!(
                (k[p] - exact).abs() < 1e-15,
                "K15 x^{p}: {} vs {exact}",
                k[p]
            );
        }
        if p <= 13 {
            assert!(
                (gs[p] - exact).abs() < 1e-15,
                "G7 x^{p}: {} vs {exact}",
                gs[p]
            );
        }
    }
    // And the adaptive driver on something with a known integral.
    let e = integrate(
        &|t: f64, out: &mut [f64]| out[0] = 1.0 / (1.0 + 400.0 * (t - 0.3) * (t - 0.3)),
        0.0,
        1.0,
        1,
        QUAD_TOL,
        &|p: &[f64]| p.to_vec(),
    );
    let exact = ((0.7 * 20.0f64).atan() + (0.3 * 20.0f64).atan()) / 20.0;
    assert!((e[0] / exact - 1.0).abs() < 1e-14, "{} vs {exact}", e[0]);
}

// ---------------------------------------------------------------------------
// ISO 2631-1 Wk from its four sections (DESIGN.md §2)
// ---------------------------------------------------------------------------

fn wk(f: f64) -> C {
    let s = C::new(0.0, 2.0 * PI * f);
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let (q1, q2, q4, q5, q6) = (
        std::f64::consts::FRAC_1_SQRT_2,
        std::f64::consts::FRAC_1_SQRT_2,
        0.63,
        0.91,
        0.91,
    );
    let high_pass = s * s / (s * s + s * w1 / q1 + w1 * w1);
    let low_pass = w2 * w2 / (s * s + s * w2 / q2 + w2 * w2);
    let transition = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let step = (s * s + s * w5 / q5 + w5 * w5) / (s * s + s * w6 / q6 + w6 * w6);
    high_pass * low_pass * transition * step
}

#[test]
fn wk_matches_the_standards_table() {
    for (f, table) in [(1.0, 0.482), (5.0, 1.039), (6.3, 1.054), (16.0, 0.768)] {
        let got = wk(f).norm();
        assert!(
            (got - table).abs() <= 0.0015,
            "|Wk({f} Hz)| = {got}, table {table}"
        );
    }
}

// ---------------------------------------------------------------------------
// The half car and its road
// ---------------------------------------------------------------------------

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
}

#[derive(Clone, Copy, Debug)]
struct Act {
    ka: f64,
    rc: f64,
    r: f64,
    csky: f64,
    n: f64,
}

impl Act {
    fn ce(&self) -> f64 {
        self.ka * self.ka / (self.rc + self.r)
    }
}

#[derive(Clone, Copy, Debug)]
enum Road {
    /// Wong's `C_sp n^{−N}`.
    PowerLaw {
        c_sp: f64,
        exponent: f64,
        speed: f64,
    },
    /// ISO 8608 class C: `G_q(n0) = 256e-6 m³`, `(n/n0)^{−w}`.
    IsoC { waviness: f64, speed: f64 },
}

impl Road {
    fn speed(&self) -> f64 {
        match *self {
            Road::PowerLaw { speed, .. } | Road::IsoC { speed, .. } => speed,
        }
    }
    /// One-sided spatial displacement PSD, m³, n in cycles/m.
    fn gq(&self, n: f64) -> f64 {
        match *self {
            Road::PowerLaw { c_sp, exponent, .. } => c_sp * n.powf(-exponent),
            Road::IsoC { waviness, .. } => 256e-6 * (n / N0).powf(-waviness),
        }
    }
    /// One-sided road-velocity PSD in Hz, (m/s)²/Hz.
    fn gu(&self, f: f64) -> f64 {
        let v = self.speed();
        (2.0 * PI * f).powi(2) * self.gq(f / v) / v
    }
    fn toml(&self) -> String {
        match *self {
            Road::PowerLaw {
                c_sp,
                exponent,
                speed,
            } => format!(
                "[road]\nkind = \"power-law\"\nroughness = {c_sp:?}\nwaviness = {exponent:?}\nspeed = {speed:?}\n"
            ),
            Road::IsoC { waviness, speed } => format!(
                "[road]\nkind = \"iso8608\"\nclass = \"C\"\nwaviness = {waviness:?}\nspeed = {speed:?}\n"
            ),
        }
    }
}

fn study_toml(h: &Half, act: &Act, road: &Road) -> String {
    let mut s = format!(
        "name = \"t\"\n\n[vehicle]\nmodel = \"half-2dof\"\nbody_mass = {:?}\ninertia = {:?}\nfront_distance = {:?}\nrear_distance = {:?}\nfront_stiffness = {:?}\nrear_stiffness = {:?}\n",
        h.m, h.inertia, h.a, h.b, h.kf, h.kr
    );
    if h.cpf != 0.0 {
        s += &format!("front_passive_damping = {:?}\n", h.cpf);
    }
    if h.cpr != 0.0 {
        s += &format!("rear_passive_damping = {:?}\n", h.cpr);
    }
    s += &format!(
        "\n[actuator]\nmotor_constant = {:?}\ncoil_resistance = {:?}\nload_resistance = {:?}\nskyhook_gain = {:?}\n",
        act.ka, act.rc, act.r, act.csky
    );
    if act.n != 1.0 {
        s += &format!("damping_multiplier = {:?}\n", act.n);
    }
    s + "\n" + &road.toml()
}

/// Signals of the reference, per unit front road velocity.
const A: usize = 0; // heave acceleration at the CG
const PITCH: usize = 1; // θ̈
const A_F: usize = 2; // vertical acceleration of the front end
const A_R: usize = 3;
const Z_F: usize = 4; // deflection
const Z_R: usize = 5;
const ZD_F: usize = 6; // relative (stroke) velocity ż
const ZD_R: usize = 7;
const F_F: usize = 8; // actuator force
const F_R: usize = 9;
const NS: usize = 10;

/// Phasors of the signals at frequency `f` (Hz) for a unit front road
/// velocity and the rear's `e^{−jωτ}`.
fn phasors(h: &Half, act: &Act, speed: f64, f: f64) -> [C; NS] {
    let omega = 2.0 * PI * f;
    let s = C::new(0.0, omega);
    let uf = C::new(1.0, 0.0);
    let ur = C::from_polar(1.0, -omega * (h.a + h.b) / speed);
    let nce = act.n * act.ce();
    // Per end, with V = ẋ and W = θ̇ phasors, v_end = V ± (a|b) W:
    // F_tot = −(k/s + c)(v_end − u) − c_sky v_end = −D v_end + E u.
    let (cf, cr) = (h.cpf + nce, h.cpr + nce);
    let ef = h.kf / s + cf;
    let er = h.kr / s + cr;
    let df = ef + act.csky;
    let dr = er + act.csky;
    // M s V = F_f,tot + F_r,tot ; I s W = a F_f,tot − b F_r,tot
    let m11 = h.m * s + df + dr;
    let m12 = h.a * df - h.b * dr;
    let m21 = m12;
    let m22 = h.inertia * s + h.a * h.a * df + h.b * h.b * dr;
    let r1 = ef * uf + er * ur;
    let r2 = h.a * ef * uf - h.b * er * ur;
    let det = m11 * m22 - m12 * m21;
    let v = (r1 * m22 - m12 * r2) / det;
    let w = (m11 * r2 - m21 * r1) / det;
    let vf = v + h.a * w;
    let vr = v - h.b * w;
    let zdf = vf - uf;
    let zdr = vr - ur;
    let mut out = [C::new(0.0, 0.0); NS];
    out[A] = s * v;
    out[PITCH] = s * w;
    out[A_F] = s * vf;
    out[A_R] = s * vr;
    out[Z_F] = zdf / s;
    out[Z_R] = zdr / s;
    out[ZD_F] = zdf;
    out[ZD_R] = zdr;
    out[F_F] = -nce * zdf - act.csky * vf;
    out[F_R] = -nce * zdr - act.csky * vr;
    // Self-check of the solve: the equations of motion hold.
    let ftf = -(h.kf / s) * zdf - cf * zdf - act.csky * vf;
    let ftr = -(h.kr / s) * zdr - cr * zdr - act.csky * vr;
    let res1 = h.m * out[A] - ftf - ftr;
    let res2 = h.inertia * out[PITCH] - h.a * ftf + h.b * ftr;
    let scale = ftf.norm() + ftr.norm() + h.m * out[A].norm();
    assert!(res1.norm() <= 1e-12 * scale && res2.norm() <= 1e-12 * (h.a + h.b) * scale);
    out
}

/// Index of the pair (i ≤ j) in the packed upper triangle, then the
/// weighted acceleration last.
fn pair(i: usize, j: usize) -> usize {
    let (i, j) = if i <= j { (i, j) } else { (j, i) };
    i * NS - i * (i + 1) / 2 + j
}
const NPAIRS: usize = NS * (NS + 1) / 2;
const WEIGHTED: usize = NPAIRS;

/// Band-limited covariance `Σ_ij = ∫ Re(H_i H_j*) G_u df` of every pair of
/// signals and the Wk-weighted acceleration variance.
fn covariances(h: &Half, act: &Act, road: &Road, band: [f64; 2]) -> Vec<f64> {
    let speed = road.speed();
    let g = |t: f64, out: &mut [f64]| {
        let f = t.exp();
        let x = phasors(h, act, speed, f);
        let weight = f * road.gu(f); // d f = f d(ln f)
        for i in 0..NS {
            for j in i..NS {
                out[pair(i, j)] = weight * (x[i] * x[j].conj()).re;
            }
        }
        out[WEIGHTED] = weight * wk(f).norm_sqr() * x[A].norm_sqr();
    };
    let scale = |p: &[f64]| -> Vec<f64> {
        let mut s = vec![0.0; NPAIRS + 1];
        for i in 0..NS {
            for j in i..NS {
                s[pair(i, j)] = (p[pair(i, i)] * p[pair(j, j)]).sqrt();
            }
        }
        s[WEIGHTED] = p[WEIGHTED];
        s
    };
    integrate(&g, band[0].ln(), band[1].ln(), NPAIRS + 1, QUAD_TOL, &scale)
}

/// `E[p²]` for `p = sᵀ Q s`, zero-mean jointly Gaussian `s` of covariance
/// `cov`, by Isserlis' theorem term by term.
fn isserlis_second_moment(q: &[Vec<f64>], cov: &[Vec<f64>]) -> f64 {
    let n = q.len();
    let mut e = 0.0;
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                for l in 0..n {
                    e += q[i][j]
                        * q[k][l]
                        * (cov[i][j] * cov[k][l] + cov[i][k] * cov[j][l] + cov[i][l] * cov[j][k]);
                }
            }
        }
    }
    e
}

/// The reference outputs, keyed by column name.
fn reference(h: &Half, act: &Act, road: &Road, band: [f64; 2]) -> BTreeMap<&'static str, f64> {
    let p = covariances(h, act, road, band);
    let var = |i: usize| p[pair(i, i)];
    let rms = |i: usize| var(i).sqrt();
    let loss = act.rc / (act.ka * act.ka);
    let mut out = BTreeMap::new();
    out.insert("a_rms", rms(A));
    out.insert("a_w_rms", p[WEIGHTED].sqrt());
    out.insert("pitch_acc_rms", rms(PITCH));
    out.insert("a_rms_front", rms(A_F));
    out.insert("a_rms_rear", rms(A_R));
    out.insert("travel_rms_front", rms(Z_F));
    out.insert("travel_rms_rear", rms(Z_R));
    out.insert("rel_vel_rms_front", rms(ZD_F));
    out.insert("rel_vel_rms_rear", rms(ZD_R));
    out.insert("force_rms_front", rms(F_F));
    out.insert("force_rms_rear", rms(F_R));
    out.insert("travel_rms", rms(Z_F).max(rms(Z_R)));
    out.insert("rel_vel_rms", rms(ZD_F).max(rms(ZD_R)));
    out.insert("force_rms", rms(F_F).max(rms(F_R)));
    let mean = |f: usize, zd: usize| -p[pair(f, zd)] - loss * var(f);
    out.insert("power_mean_front", mean(F_F, ZD_F));
    out.insert("power_mean_rear", mean(F_R, ZD_R));
    out.insert("power_mean", mean(F_F, ZD_F) + mean(F_R, ZD_R));
    // Signals s = [F_f, ż_f, F_r, ż_r]; p = Σ_end (−F ż − l F²).
    let sig = [F_F, ZD_F, F_R, ZD_R];
    let cov: Vec<Vec<f64>> = sig
        .iter()
        .map(|&i| sig.iter().map(|&j| p[pair(i, j)]).collect())
        .collect();
    let end_q = [vec![-loss, -0.5], vec![-0.5, 0.0]];
    let mut q = vec![vec![0.0; 4]; 4];
    for e in 0..2 {
        for i in 0..2 {
            for j in 0..2 {
                q[2 * e + i][2 * e + j] = end_q[i][j];
            }
        }
    }
    out.insert("power_rms", isserlis_second_moment(&q, &cov).sqrt());
    for (e, name) in [(0, "power_rms_front"), (1, "power_rms_rear")] {
        let c: Vec<Vec<f64>> = (0..2)
            .map(|i| (0..2).map(|j| cov[2 * e + i][2 * e + j]).collect())
            .collect();
        out.insert(name, isserlis_second_moment(&end_q, &c).sqrt());
    }
    out
}

/// The scale a column's error is measured against: its own magnitude, and
/// for mean power (which can cross zero with skyhook) `force_rms ·
/// rel_vel_rms` of the end (summed over the ends for the vehicle).
fn error_scale(name: &str, r: &BTreeMap<&'static str, f64>) -> f64 {
    let own = r[name].abs();
    let end = |e: &str| r[&*format!("force_rms_{e}")] * r[&*format!("rel_vel_rms_{e}")];
    match name {
        "power_mean_front" => own.max(end("front")),
        "power_mean_rear" => own.max(end("rear")),
        "power_mean" => own.max(end("front") + end("rear")),
        _ => own,
    }
}

fn design(text: &str) -> regenopt::Design {
    Study::from_toml(text, "t.toml").unwrap().base
}

fn outputs_of(text: &str, band: [f64; 2], weighted: bool) -> regenopt::Outputs {
    match band_response(&design(text), band, weighted) {
        Evaluation::Stable(o) => o,
        other => panic!("band {band:?}: {other:?}\n{text}"),
    }
}

#[derive(Default)]
struct Worst {
    rel: f64,
    case: String,
}

#[test]
fn band_limited_outputs_match_the_reference() {
    let roads = [
        Road::PowerLaw {
            c_sp: 4.8e-7,
            exponent: 2.1,
            speed: 30.0,
        },
        Road::IsoC {
            waviness: 2.0,
            speed: 30.0,
        },
    ];
    let paper = Half::paper();
    let damped = Half {
        cpf: 400.0,
        cpr: 650.0,
        ..paper
    };
    let base = Act {
        ka: 209.6,
        rc: 0.0,
        r: 35.0,
        csky: 0.0,
        n: 1.0,
    };
    // (vehicle, actuator variant, label)
    let variants: [(Half, Act, &str); 4] = [
        (paper, base, "r_c=0 c_sky=0"),
        (paper, Act { rc: 3.0, ..base }, "r_c=3 c_sky=0"),
        (
            paper,
            Act {
                rc: 3.0,
                csky: 1500.0,
                ..base
            },
            "r_c=3 c_sky=1500",
        ),
        (
            damped,
            Act {
                rc: 1.5,
                csky: 600.0,
                n: 1.7,
                ..base
            },
            "c_p=400/650 n=1.7 r_c=1.5 c_sky=600",
        ),
    ];
    let mut worst: BTreeMap<&'static str, Worst> = BTreeMap::new();
    let mut cases = 0;
    for road in &roads {
        for &(h, act0, label) in &variants {
            for r in RESISTANCES {
                let act = Act { r, ..act0 };
                let text = study_toml(&h, &act, road);
                for band in BANDS {
                    let got = outputs_of(&text, band, true);
                    let want = reference(&h, &act, road, band);
                    let case = format!("{road:?}, {label}, R={r}, band {band:?}");
                    for (&name, &w) in &want {
                        let g = got
                            .get(name)
                            .unwrap_or_else(|| panic!("no column {name} ({case})"));
                        let rel = (g - w).abs() / error_scale(name, &want);
                        let entry = worst.entry(name).or_default();
                        if rel.is_nan() || rel > entry.rel {
                            *entry = Worst {
                                rel,
                                case: format!("{case}: got {g:e}, reference {w:e}"),
                            };
                        }
                    }
                    cases += 1;
                }
            }
        }
    }
    eprintln!("{cases} cases; worst relative difference per column:");
    for (name, w) in &worst {
        eprintln!("  {name:18} {:.2e}  ({})", w.rel, w.case);
    }
    let failures: Vec<String> = worst
        .iter()
        .filter(|(_, w)| w.rel.is_nan() || w.rel > TOL)
        .map(|(name, w)| format!("{name}: {:.3e} at {}", w.rel, w.case))
        .collect();
    assert!(
        failures.is_empty(),
        "columns beyond {TOL:e}:\n{}",
        failures.join("\n")
    );
}

#[test]
fn unweighted_call_leaves_a_w_rms_out_and_keeps_the_rest() {
    let h = Half::paper();
    let act = Act {
        ka: 209.6,
        rc: 3.0,
        r: 35.0,
        csky: 800.0,
        n: 1.0,
    };
    let road = Road::IsoC {
        waviness: 2.0,
        speed: 20.0,
    };
    let text = study_toml(&h, &act, &road);
    let band = [1.5, 4.0];
    let got = outputs_of(&text, band, false);
    let want = reference(&h, &act, &road, band);
    assert!(
        got.get("a_w_rms").is_none_or(|v| v.is_nan()),
        "a_w_rms = {:?} without weighting",
        got.get("a_w_rms")
    );
    for (&name, &w) in want.iter().filter(|(n, _)| **n != "a_w_rms") {
        let g = got.get(name).unwrap();
        let rel = (g - w).abs() / error_scale(name, &want);
        assert!(rel <= TOL, "{name}: {g:e} vs {w:e} ({rel:.2e})");
    }
}

// ---------------------------------------------------------------------------
// The CLI: `run` refuses a random road, `schedule` takes it band by band
// ---------------------------------------------------------------------------

fn regenopt(args: &[&str], dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_regenopt"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("regenopt runs")
}

const SCHEDULE_BANDS: [[f64; 2]; 3] = [[0.5, 1.5], [1.5, 4.0], [8.0, 15.0]];

#[test]
fn run_refuses_the_random_road_and_schedule_takes_it() {
    let h = Half::paper();
    let act = Act {
        ka: 209.6,
        rc: 3.0,
        r: 35.0,
        csky: 0.0,
        n: 1.0,
    };
    let road = Road::PowerLaw {
        c_sp: 4.8e-7,
        exponent: 2.1,
        speed: 30.0,
    };
    let dir = tempfile::tempdir().unwrap();
    let study = study_toml(&h, &act, &road);
    std::fs::write(dir.path().join("s.toml"), &study).unwrap();

    let out = regenopt(&["run", "s.toml", "--out", "run"], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "run accepted a random road: {stderr}"
    );
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    assert_eq!(lines.len(), 1, "not one line: {stderr}");
    assert!(
        lines[0].contains("road.kind") && lines[0].contains("feedthrough"),
        "{}",
        lines[0]
    );
    assert!(!dir.path().join("run/points.csv").exists());

    let bands: Vec<String> = SCHEDULE_BANDS
        .iter()
        .map(|b| format!("[{:?}, {:?}]", b[0], b[1]))
        .collect();
    let with_schedule = format!(
        "{study}\n[schedule]\nbands = [{}]\nvariable = \"actuator.load_resistance\"\nbounds = [1.0, 500.0]\nmaximize = \"power_mean\"\nconstraints = [\"a_w_rms <= 2.0\"]\nsmoothing = 0.0\nmax_step = 0.7\n",
        bands.join(", ")
    );
    std::fs::write(dir.path().join("sched.toml"), &with_schedule).unwrap();
    let out = regenopt(&["schedule", "sched.toml", "--out", "sched"], dir.path());
    assert!(
        out.status.success(),
        "schedule failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut reader = csv::Reader::from_path(dir.path().join("sched/schedule.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .unwrap_or_else(|| panic!("schedule.csv has no column {name}: {header:?}"))
    };
    let rows: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), SCHEDULE_BANDS.len());
    let names = reference(&h, &act, &road, SCHEDULE_BANDS[0]);
    for name in names.keys() {
        col(name);
    }
    // The refined R of each band: its band-limited outputs are the
    // reference's at that R.
    for (row, band) in rows.iter().zip(SCHEDULE_BANDS) {
        let num = |name: &str| -> f64 { row[col(name)].parse().unwrap() };
        assert_eq!([num("band_lo_hz"), num("band_hi_hz")], band);
        let r = num("actuator.load_resistance");
        assert!((1.0..=500.0).contains(&r), "R = {r}");
        let at = Act { r, ..act };
        let want = reference(&h, &at, &road, band);
        for (&name, &w) in &want {
            let g = num(name);
            let rel = (g - w).abs() / error_scale(name, &want);
            assert!(
                rel <= TOL,
                "schedule.csv band {band:?}, R = {r}: {name} = {g:e}, reference {w:e} ({rel:.2e})"
            );
        }
    }
}
