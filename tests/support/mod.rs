//! Independent reference code for the integration tests.
//!
//! Nothing here uses the library's state-space models, shaping filters,
//! weighting filters, Lyapunov solver or frequency-response code. The only
//! things taken from the library are its plain parameter structs (to read
//! the numbers a design holds).
//!
//! * [`Car`]: the quarter car's frequency response solved directly from the
//!   2-DOF equations of motion in physical coordinates x1, x2 (a complex 2×2
//!   solve of `[-ω² M + jω C + K] X = road forcing` for `y = Y e^{jωt}`).
//! * [`wk`]: ISO 2631-1 Wk written from the section formulas of DESIGN.md §2.
//! * [`RefRoad`]: the exact (non-rational) one-sided road PSD.
//! * [`integrate`]: adaptive Gauss–Kronrod (G7K15) quadrature of a vector of
//!   integrands with per-component relative error control.
//! * [`random_reference`] / [`harmonic_reference`]: the nine outputs.
// The Gauss–Kronrod nodes and weights are QUADPACK's published digits.
#![allow(clippy::excessive_precision)]
#![allow(dead_code)]

use num_complex::Complex64 as C;
use regenopt::actuator::Actuator;
use regenopt::model::quarter::QuarterCar;
use std::f64::consts::PI;

/// Standard gravity used by `tire_load_ratio`, m/s².
pub const G: f64 = 9.80665;
/// ISO 8608 reference spatial frequency, cycles/m.
pub const N0: f64 = 0.1;

// ---------------------------------------------------------------------------
// Quarter car in physical coordinates
// ---------------------------------------------------------------------------

/// Quarter-car parameters with the actuator folded into viscous terms.
#[derive(Debug, Clone, Copy)]
pub struct Car {
    pub m1: f64,
    pub m2: f64,
    pub k1: f64,
    pub k2: f64,
    pub c2: f64,
    /// Parallel passive damper c_p.
    pub cp: f64,
    /// Electrical damping including the multiplier: n k_a² / (r_c + R).
    pub ce: f64,
    /// Skyhook gain.
    pub csky: f64,
    /// Coil loss coefficient r_c / k_a² (W per N²).
    pub loss: f64,
}

/// Complex amplitudes per unit road displacement amplitude Y (y = Y e^{jωt}).
#[derive(Debug, Clone, Copy)]
pub struct Response {
    pub x1: C,
    pub x2: C,
    /// Body acceleration ẍ1.
    pub accel: C,
    /// Suspension deflection z1 = x1 - x2.
    pub z1: C,
    /// Tire deflection z2 = x2 - y.
    pub z2: C,
    /// Relative velocity v1 - v2.
    pub rv: C,
    /// Body velocity v1.
    pub v1: C,
    /// Actuator force on the body F = -n c_e (v1 - v2) - c_sky v1.
    pub force: C,
}

impl Car {
    pub fn new(v: &QuarterCar, a: &Actuator) -> Car {
        Car {
            m1: v.sprung_mass,
            m2: v.unsprung_mass,
            k1: v.suspension_stiffness,
            k2: v.tire_stiffness,
            c2: v.tire_damping,
            cp: v.passive_damping,
            ce: a.damping_multiplier * a.motor_constant * a.motor_constant
                / (a.coil_resistance + a.load_resistance),
            csky: a.skyhook_gain,
            loss: a.coil_resistance / (a.motor_constant * a.motor_constant),
        }
    }

    /// Undamped natural frequencies (Hz) of the 2-DOF system, ascending.
    pub fn natural_frequencies(&self) -> [f64; 2] {
        // det(K - λ M) = 0 with K = [[k1, -k1], [-k1, k1 + k2]].
        let a = self.m1 * self.m2;
        let b = -(self.k1 * self.m2 + (self.k1 + self.k2) * self.m1);
        let c = self.k1 * self.k2;
        let disc = (b * b - 4.0 * a * c).sqrt();
        let l1 = (-b - disc) / (2.0 * a);
        let l2 = (-b + disc) / (2.0 * a);
        [l1.sqrt() / (2.0 * PI), l2.sqrt() / (2.0 * PI)]
    }

    /// Steady-state response at frequency `f` (Hz) to `y = e^{jωt}`.
    ///
    /// Equations of motion (cr = c_p + n c_e, cs = c_sky):
    ///   m1 ẍ1 = -k1 (x1 - x2) - cr (ẋ1 - ẋ2) - cs ẋ1
    ///   m2 ẍ2 =  k1 (x1 - x2) + cr (ẋ1 - ẋ2) + cs ẋ1 - k2 (x2 - y) - c2 (ẋ2 - ẏ)
    /// i.e. [-ω² M + jω C + K] X = [0, k2 + jω c2]ᵀ Y, solved by Cramer's rule.
    pub fn response(&self, f: f64) -> Response {
        let w = 2.0 * PI * f;
        let jw = C::new(0.0, w);
        let w2 = w * w;
        let cr = self.cp + self.ce;
        let cs = self.csky;
        // Relative impedance K = k1 + jω cr and tire impedance T = k2 + jω c2.
        let kk = C::new(self.k1, 0.0) + jw * cr;
        let t = C::new(self.k2, 0.0) + jw * self.c2;
        let a11 = kk + jw * cs - w2 * self.m1;
        let a12 = -kk;
        let a21 = -(kk + jw * cs);
        let a22 = kk + t - w2 * self.m2;
        let det = a11 * a22 - a12 * a21;
        let x1 = -a12 * t / det;
        let x2 = a11 * t / det;
        // Differences written out so that they carry no cancellation:
        // x1 - x2 = -(a12 + a11) t / det = (ω² m1 - jω cs) t / det,
        // x2 - 1  = (a11 t - det) / det = ω² [(K + jω cs) m2 + m1 K - ω² m1 m2] / det.
        let z1 = (C::new(w2 * self.m1, 0.0) - jw * cs) * t / det;
        let z2 = w2 * ((kk + jw * cs) * self.m2 + kk * self.m1 - w2 * self.m1 * self.m2) / det;
        let rv = jw * z1;
        let v1 = jw * x1;
        let force = -self.ce * rv - cs * v1;
        Response {
            x1,
            x2,
            accel: -w2 * x1,
            z1,
            z2,
            rv,
            v1,
            force,
        }
    }
}

// ---------------------------------------------------------------------------
// ISO 2631-1 Wk
// ---------------------------------------------------------------------------

/// Convention of the upward-step section.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepConvention {
    /// DESIGN.md §2: `(s² + ω5 s/Q5 + ω5²)/(s² + ω6 s/Q6 + ω6²)`, DC gain (f5/f6)².
    Design,
    /// The same multiplied by (ω6/ω5)² (unit DC gain).
    UnitDc,
}

/// Complex Wk(j2πf) as the product of the four sections of DESIGN.md §2.
pub fn wk_with(f: f64, step: StepConvention) -> C {
    let s = C::new(0.0, 2.0 * PI * f);
    let om = |fi: f64| 2.0 * PI * fi;
    let (w1, w2, w3, w4, w5, w6) = (om(0.4), om(100.0), om(12.5), om(12.5), om(2.37), om(3.35));
    let (q1, q2, q4, q5, q6) = (1.0 / 2f64.sqrt(), 1.0 / 2f64.sqrt(), 0.63, 0.91, 0.91);
    let high = s * s / (s * s + s * (w1 / q1) + w1 * w1);
    let low = C::new(w2 * w2, 0.0) / (s * s + s * (w2 / q2) + w2 * w2);
    let trans = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let mut stepf = (s * s + s * (w5 / q5) + w5 * w5) / (s * s + s * (w6 / q6) + w6 * w6);
    if step == StepConvention::UnitDc {
        stepf *= (w6 * w6) / (w5 * w5);
    }
    high * low * trans * stepf
}

/// |Wk(j2πf)| in the DESIGN.md convention.
pub fn wk(f: f64) -> f64 {
    wk_with(f, StepConvention::Design).norm()
}

// ---------------------------------------------------------------------------
// Road
// ---------------------------------------------------------------------------

/// Exact road roughness (one-sided spatial PSD in cycles/m).
#[derive(Debug, Clone, Copy)]
pub struct RefRoad {
    /// Spatial PSD level: G_q(n) = level_at_n0 (n0² / (n² + n_c²))^(w/2).
    pub gq_n0: f64,
    pub w: f64,
    pub speed: f64,
    pub cutoff: f64,
}

impl RefRoad {
    /// ISO 8608 form.
    pub fn iso(gq_n0: f64, w: f64, speed: f64, cutoff: f64) -> RefRoad {
        RefRoad {
            gq_n0,
            w,
            speed,
            cutoff,
        }
    }

    /// Wong's form C_sp n^-N: G_q(n0) = C_sp n0^-N.
    pub fn power_law(c_sp: f64, w: f64, speed: f64, cutoff: f64) -> RefRoad {
        RefRoad {
            gq_n0: c_sp / N0.powf(w),
            w,
            speed,
            cutoff,
        }
    }

    /// One-sided spatial displacement PSD, m³ (n in cycles/m).
    pub fn spatial(&self, n: f64) -> f64 {
        self.gq_n0 * (N0 * N0 / (n * n + self.cutoff * self.cutoff)).powf(self.w / 2.0)
    }

    /// One-sided temporal displacement PSD, m²/Hz: G(f) = G_q(f/V)/V.
    pub fn displacement_psd(&self, f: f64) -> f64 {
        self.spatial(f / self.speed) / self.speed
    }

    /// White-velocity intensity q = 2 π² G_q(n0) n0² V (m²/s).
    pub fn q(&self) -> f64 {
        2.0 * PI * PI * self.gq_n0 * N0 * N0 * self.speed
    }
}

// ---------------------------------------------------------------------------
// Adaptive Gauss–Kronrod quadrature (G7K15)
// ---------------------------------------------------------------------------

/// Kronrod 15-point abscissae (non-negative half, descending), QUADPACK qk15.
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
/// Kronrod weights.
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

/// One G7K15 panel: (Kronrod estimate, |Kronrod - Gauss|) per component.
pub fn gk15<const N: usize>(g: &impl Fn(f64) -> [f64; N], a: f64, b: f64) -> ([f64; N], [f64; N]) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let mut k = [0.0; N];
    let mut gs = [0.0; N];
    for i in 0..8 {
        let pts: &[f64] = if i == 7 { &[0.0] } else { &[-1.0, 1.0] };
        for &sgn in pts {
            let v = g(c + sgn * h * XGK[i]);
            for m in 0..N {
                k[m] += WGK[i] * v[m];
                if i % 2 == 1 {
                    gs[m] += WG[i / 2] * v[m];
                }
            }
        }
    }
    let mut est = [0.0; N];
    let mut err = [0.0; N];
    for m in 0..N {
        est[m] = h * k[m];
        err[m] = (h * (k[m] - gs[m])).abs();
    }
    (est, err)
}

/// Result of [`integrate`].
#[derive(Debug, Clone)]
pub struct Quad<const N: usize> {
    pub value: [f64; N],
    pub error: [f64; N],
    pub panels: usize,
}

/// Globally adaptive G7K15 integration of the vector integrand `g` over
/// `[a, b]`, starting from `initial` equal panels plus the extra breakpoints
/// `breaks`. Bisects the panel with the largest normalised error until, for
/// every component, the summed |K - G| estimate is below `rel_tol · scale_m`
/// where `scale` maps the current estimate to a per-component scale.
pub fn integrate<const N: usize>(
    g: impl Fn(f64) -> [f64; N],
    a: f64,
    b: f64,
    initial: usize,
    breaks: &[f64],
    rel_tol: f64,
    scale: impl Fn(&[f64; N]) -> [f64; N],
) -> Quad<N> {
    let mut edges: Vec<f64> = (0..=initial)
        .map(|i| a + (b - a) * i as f64 / initial as f64)
        .chain(breaks.iter().copied().filter(|x| *x > a && *x < b))
        .collect();
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut panels: Vec<(f64, f64, [f64; N], [f64; N])> = edges
        .windows(2)
        .map(|w| {
            let (e, r) = gk15(&g, w[0], w[1]);
            (w[0], w[1], e, r)
        })
        .collect();
    for _ in 0..200_000 {
        let mut total = [0.0; N];
        let mut err = [0.0; N];
        for p in &panels {
            for m in 0..N {
                total[m] += p.2[m];
                err[m] += p.3[m];
            }
        }
        let sc = scale(&total);
        let ok = (0..N).all(|m| err[m] <= rel_tol * sc[m].abs() || err[m] == 0.0);
        if ok {
            return Quad {
                value: total,
                error: err,
                panels: panels.len(),
            };
        }
        // Worst panel by normalised error.
        let norm = |p: &(f64, f64, [f64; N], [f64; N])| -> f64 {
            (0..N)
                .map(|m| {
                    if sc[m] == 0.0 {
                        0.0
                    } else {
                        p.3[m] / sc[m].abs()
                    }
                })
                .fold(0.0, f64::max)
        };
        let (idx, _) = panels
            .iter()
            .enumerate()
            .map(|(i, p)| (i, norm(p)))
            .fold((0, -1.0), |acc, x| if x.1 > acc.1 { x } else { acc });
        let (pa, pb, _, _) = panels.swap_remove(idx);
        let mid = 0.5 * (pa + pb);
        let (e1, r1) = gk15(&g, pa, mid);
        let (e2, r2) = gk15(&g, mid, pb);
        panels.push((pa, mid, e1, r1));
        panels.push((mid, pb, e2, r2));
    }
    panic!("adaptive quadrature did not converge");
}

/// Integral of `e^{α t}`-like tails beyond the end `t_end` of a log-frequency
/// integral: g(t) ≈ g(t_end) e^{α (t - t_end)}. `inward` is the distance to a
/// second sample on the inside of the range; returns the tail estimate per
/// component (panics if a non-negligible tail is not decaying).
fn tail<const N: usize>(
    g: &impl Fn(f64) -> [f64; N],
    t_end: f64,
    inward: f64,
    negligible: &[f64; N],
) -> [f64; N] {
    let g0 = g(t_end);
    let g1 = g(t_end + inward);
    let mut out = [0.0; N];
    for m in 0..N {
        if g0[m].abs() <= negligible[m] {
            continue;
        }
        // Decay rate away from the range (per unit of t outward).
        let alpha = (g1[m].abs() / g0[m].abs()).ln() / inward.abs();
        assert!(
            alpha > 0.05 && g0[m].signum() == g1[m].signum(),
            "tail of component {m} at t = {t_end} does not decay (alpha = {alpha}, g = {} vs {})",
            g0[m],
            g1[m]
        );
        out[m] = g0[m] / alpha;
    }
    out
}

// ---------------------------------------------------------------------------
// Reference outputs
// ---------------------------------------------------------------------------

/// The nine outputs in the library's order (names in [`NAMES`]).
pub const NAMES: [&str; 9] = [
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

/// Reference outputs of one design point.
#[derive(Debug, Clone, Copy)]
pub struct RefOutputs {
    pub values: [f64; 9],
}

impl RefOutputs {
    pub fn get(&self, name: &str) -> f64 {
        self.values[NAMES.iter().position(|n| *n == name).expect("output name")]
    }
}

/// The library's outputs as an array in [`NAMES`] order (independent of its
/// own `values()` helper, so a swapped field would show).
pub fn lib_values(o: &regenopt::Outputs) -> [f64; 9] {
    [
        o.a_rms(),
        o.a_w_rms(),
        o.tire_defl_rms(),
        o.tire_load_ratio(),
        o.travel_rms(),
        o.rel_vel_rms(),
        o.force_rms(),
        o.power_mean(),
        o.power_rms(),
    ]
}

/// Mean and mean square of p = -F·rv - loss·F² for zero-mean jointly
/// Gaussian (F, rv) with E[F²] = sff, E[rv²] = svv, E[F rv] = sfv.
/// p = wᵀ S w with w = (F, rv), S = [[-loss, -½], [-½, 0]];
/// E[p] = tr(SΣ), E[p²] = tr(SΣ)² + 2 tr((SΣ)²) (Isserlis).
pub fn gaussian_power_moments(loss: f64, sff: f64, svv: f64, sfv: f64) -> (f64, f64) {
    let s = [[-loss, -0.5], [-0.5, 0.0]];
    let sig = [[sff, sfv], [sfv, svv]];
    let mut m = [[0.0; 2]; 2];
    for i in 0..2 {
        for j in 0..2 {
            m[i][j] = (0..2).map(|k| s[i][k] * sig[k][j]).sum();
        }
    }
    let tr = m[0][0] + m[1][1];
    let tr2 = m[0][0] * m[0][0] + 2.0 * m[0][1] * m[1][0] + m[1][1] * m[1][1];
    (tr, tr * tr + 2.0 * tr2)
}

/// Spectral integrals of a random-road case (one-sided PSDs, so every
/// (co)variance is ∫₀^∞ Re(H_a conj H_b) G_y(f) df).
#[derive(Debug, Clone, Copy)]
pub struct Spectral {
    /// [E a², E a_w², E z2², E z1², E rv², E F², E[F rv]]
    pub moments: [f64; 7],
    /// Tail corrections that were added (same order).
    pub tails: [f64; 7],
    /// Quadrature error estimates (same order).
    pub errors: [f64; 7],
    pub panels: usize,
}

/// Lower and upper ends of the log-frequency integration, Hz.
pub const F_LO: f64 = 1e-12;
pub const F_HI: f64 = 1e14;

/// Spectral integrals for `car` on `road` by adaptive G7K15 in t = ln f over
/// [F_LO, F_HI], with power-law tail corrections beyond both ends.
pub fn spectral(car: &Car, road: &RefRoad, rel_tol: f64) -> Spectral {
    spectral_range(car, road, rel_tol, F_LO, F_HI, true)
}

pub fn spectral_range(
    car: &Car,
    road: &RefRoad,
    rel_tol: f64,
    f_lo: f64,
    f_hi: f64,
    tails: bool,
) -> Spectral {
    let g = |t: f64| -> [f64; 7] {
        let f = t.exp();
        let r = car.response(f);
        let gy = road.displacement_psd(f) * f; // df = f dt
        let wkf = wk(f);
        [
            r.accel.norm_sqr() * gy,
            r.accel.norm_sqr() * wkf * wkf * gy,
            r.z2.norm_sqr() * gy,
            r.z1.norm_sqr() * gy,
            r.rv.norm_sqr() * gy,
            r.force.norm_sqr() * gy,
            (r.force * r.rv.conj()).re * gy,
        ]
    };
    // Cross term scaled by sqrt(E F² E rv²) (Cauchy–Schwarz bound).
    let scale = |v: &[f64; 7]| -> [f64; 7] {
        let mut s = *v;
        s[6] = (v[5].abs() * v[4].abs()).sqrt();
        s
    };
    let (a, b) = (f_lo.ln(), f_hi.ln());
    let [fb, fw] = car.natural_frequencies();
    let breaks: Vec<f64> = [fb, fw]
        .iter()
        .flat_map(|f| [0.9, 0.97, 1.0, 1.03, 1.1].map(|k| (k * f).ln()))
        .collect();
    let initial = ((b - a) / 0.1).ceil() as usize;
    let quad = integrate(g, a, b, initial, &breaks, rel_tol, scale);
    let mut moments = quad.value;
    let mut tail_sum = [0.0; 7];
    if tails {
        let sc = scale(&quad.value);
        let negligible: [f64; 7] = sc.map(|s| 1e-16 * s.abs());
        let lo = tail(&g, a, 0.5, &negligible);
        let hi = tail(&g, b, -0.5, &negligible);
        for m in 0..7 {
            tail_sum[m] = lo[m] + hi[m];
            moments[m] += tail_sum[m];
        }
    }
    Spectral {
        moments,
        tails: tail_sum,
        errors: quad.error,
        panels: quad.panels,
    }
}

/// Reference outputs for a random road from the spectral integrals.
pub fn random_reference(car: &Car, road: &RefRoad) -> RefOutputs {
    outputs_from_spectral(car, &spectral(car, road, 1e-11))
}

pub fn outputs_from_spectral(car: &Car, s: &Spectral) -> RefOutputs {
    let [a2, aw2, z22, z12, rv2, ff, frv] = s.moments;
    let (mean, mean_sq) = gaussian_power_moments(car.loss, ff, rv2, frv);
    let tire = z22.sqrt();
    RefOutputs {
        values: [
            a2.sqrt(),
            aw2.sqrt(),
            tire,
            car.k2 * tire / ((car.m1 + car.m2) * G),
            z12.sqrt(),
            rv2.sqrt(),
            ff.sqrt(),
            mean,
            mean_sq.sqrt(),
        ],
    }
}

/// Harmonic steady state for y = Y sin(2π f t).
///
/// Each signal is s(t) = Im(Ŝ Y e^{jωt}) with Ŝ the response per unit Y, so
/// its RMS over a period is |Ŝ| Y / √2. For two such signals,
/// Im(â e)·Im(b̂ e) = ½ Re(â conj b̂) − ½ Re(â b̂ e^{2jωt}), hence
/// p(t) = −F rv − loss F² = p0 + Re(p2 e^{2jωt}) with
///   p0 = −½ Re(F̂ conj R̂) − ½ loss |F̂|²,   p2 = ½ F̂ R̂ + ½ loss F̂²,
/// mean power p0 and RMS power sqrt(p0² + |p2|²/2).
pub fn harmonic_reference(car: &Car, amplitude: f64, f: f64) -> RefOutputs {
    let r = car.response(f);
    let y = amplitude;
    let rms = |c: C| c.norm() * y / 2f64.sqrt();
    let fh = r.force * y;
    let rh = r.rv * y;
    let p0 = -0.5 * (fh * rh.conj()).re - 0.5 * car.loss * fh.norm_sqr();
    let p2 = 0.5 * fh * rh + 0.5 * car.loss * fh * fh;
    let tire = rms(r.z2);
    RefOutputs {
        values: [
            rms(r.accel),
            wk(f) * rms(r.accel),
            tire,
            car.k2 * tire / ((car.m1 + car.m2) * G),
            rms(r.z1),
            rms(r.rv),
            rms(r.force),
            p0,
            (p0 * p0 + 0.5 * p2.norm_sqr()).sqrt(),
        ],
    }
}

/// Harmonic mean and RMS power by direct time averaging of p(t) over one
/// period (N-point rectangle rule, exact for trigonometric polynomials of
/// degree < N) — a check of the p0/p2 algebra above.
pub fn harmonic_power_by_sampling(car: &Car, amplitude: f64, f: f64, samples: usize) -> (f64, f64) {
    let r = car.response(f);
    let (mut s1, mut s2) = (0.0, 0.0);
    for i in 0..samples {
        let phase = 2.0 * PI * i as f64 / samples as f64;
        let e = C::new(phase.cos(), phase.sin());
        let force = (r.force * amplitude * e).im;
        let rv = (r.rv * amplitude * e).im;
        let p = -force * rv - car.loss * force * force;
        s1 += p;
        s2 += p * p;
    }
    (s1 / samples as f64, (s2 / samples as f64).sqrt())
}

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

/// Relative difference |a - b| / |b| (absolute if b == 0).
pub fn rel(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a.abs()
    } else {
        (a - b).abs() / b.abs()
    }
}

/// SplitMix64: a tiny deterministic generator for parameter sweeps.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Log-uniform in [lo, hi].
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }
}
