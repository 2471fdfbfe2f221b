//! Independent references for the multi-wheel models (half-4dof,
//! full-7dof): the equations of motion written in generalised coordinates
//! `q = [x_b, θ, (φ), x_w,c…]` as `M q̈ + C q̇ + K q = f(road)` (no shared
//! code with src: mass, damping and stiffness matrices from the energy
//! and dissipation functions, a complex Gaussian elimination, the exact
//! road spectrum, ISO 2631 Wk from its section formulas and an adaptive
//! Gauss–Kronrod quadrature).
#![allow(dead_code, clippy::needless_range_loop)]

use num_complex::Complex64 as C;
use std::f64::consts::PI;

/// One corner: position (m), springs (N/m), dampers (N s/m), masses (kg).
#[derive(Clone, Copy, Debug)]
pub struct RefCorner {
    pub px: f64,
    pub py: f64,
    pub ks: f64,
    pub cp: f64,
    /// Electrical damping n k_a² / (r_c + R), N s/m.
    pub ce: f64,
    pub csky: f64,
    /// r_c / k_a², Ω A²/N² (the coil's share of F²).
    pub loss: f64,
    pub mw: f64,
    pub kt: f64,
    pub ct: f64,
}

/// A rigid body on corners.
#[derive(Clone, Debug)]
pub struct RefCar {
    pub m: f64,
    pub i_theta: f64,
    /// None: no roll DOF (half car).
    pub i_phi: Option<f64>,
    pub corners: Vec<RefCorner>,
    /// (left, right, k_arb N/m).
    pub arb: Vec<(usize, usize, f64)>,
    pub seat: [f64; 2],
}

/// Complex amplitudes of the response to road-velocity phasors.
#[derive(Clone, Debug)]
pub struct Amplitudes {
    pub seat_acc: C,
    pub pitch_acc: C,
    pub roll_acc: C,
    /// Per corner: body acceleration, tire deflection, travel, relative
    /// velocity, actuator force.
    pub corner: Vec<[C; 5]>,
}

pub fn solve(mut m: Vec<Vec<C>>, mut r: Vec<C>) -> Vec<C> {
    let n = r.len();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&a, &b| m[a][k].norm().partial_cmp(&m[b][k].norm()).unwrap())
            .unwrap();
        m.swap(k, p);
        r.swap(k, p);
        for i in k + 1..n {
            let f = m[i][k] / m[k][k];
            for j in k..n {
                let v = m[k][j];
                m[i][j] -= f * v;
            }
            let v = r[k];
            r[i] -= f * v;
        }
    }
    let mut x = vec![C::new(0.0, 0.0); n];
    for i in (0..n).rev() {
        let s: C = (i + 1..n).map(|j| m[i][j] * x[j]).sum();
        x[i] = (r[i] - s) / m[i][i];
    }
    x
}

impl RefCar {
    fn nb(&self) -> usize {
        if self.i_phi.is_some() {
            3
        } else {
            2
        }
    }

    fn dim(&self) -> usize {
        self.nb() + self.corners.len()
    }

    /// Row of the body displacement at (px, py) over q.
    fn body_point(&self, px: f64, py: f64) -> Vec<f64> {
        let mut r = vec![0.0; self.dim()];
        r[0] = 1.0;
        r[1] = px;
        if self.nb() == 3 {
            r[2] = py;
        }
        r
    }

    fn deflection(&self, c: usize) -> Vec<f64> {
        let k = &self.corners[c];
        let mut r = self.body_point(k.px, k.py);
        r[self.nb() + c] -= 1.0;
        r
    }

    fn outer(out: &mut [Vec<f64>], a: &[f64], b: &[f64], k: f64) {
        for i in 0..a.len() {
            for j in 0..b.len() {
                out[i][j] += k * a[i] * b[j];
            }
        }
    }

    /// (M, C, K).
    pub fn matrices(&self) -> (Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>) {
        let n = self.dim();
        let nb = self.nb();
        let mut mass = vec![self.m, self.i_theta];
        if let Some(i) = self.i_phi {
            mass.push(i);
        }
        mass.extend(self.corners.iter().map(|c| c.mw));
        let mut cm = vec![vec![0.0; n]; n];
        let mut km = vec![vec![0.0; n]; n];
        for (c, k) in self.corners.iter().enumerate() {
            let s = self.deflection(c);
            let j = self.body_point(k.px, k.py);
            let mut w = vec![0.0; n];
            w[nb + c] = 1.0;
            Self::outer(&mut km, &s, &s, k.ks);
            Self::outer(&mut km, &w, &w, k.kt);
            Self::outer(&mut cm, &s, &s, k.cp + k.ce);
            // The actuator acts between body and wheel: F = −c_sky J q̇
            // along the deflection (body +F, wheel −F).
            Self::outer(&mut cm, &s, &j, k.csky);
            Self::outer(&mut cm, &w, &w, k.ct);
        }
        for &(l, r, k) in &self.arb {
            let d: Vec<f64> = self
                .deflection(l)
                .iter()
                .zip(self.deflection(r))
                .map(|(a, b)| a - b)
                .collect();
            Self::outer(&mut km, &d, &d, k);
        }
        (mass, cm, km)
    }

    /// Steady-state amplitudes at ω (rad/s, > 0) for road velocity phasors `u`.
    pub fn amplitudes(&self, omega: f64, u: &[C]) -> Amplitudes {
        let (mass, cm, km) = self.matrices();
        let n = self.dim();
        let nb = self.nb();
        let jw = C::new(0.0, omega);
        let y: Vec<C> = u.iter().map(|v| v / jw).collect();
        let dyn_m: Vec<Vec<C>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        let m = if i == j { mass[i] } else { 0.0 };
                        C::new(km[i][j] - omega * omega * m, omega * cm[i][j])
                    })
                    .collect()
            })
            .collect();
        let mut f = vec![C::new(0.0, 0.0); n];
        for (c, k) in self.corners.iter().enumerate() {
            f[nb + c] = (k.kt + jw * k.ct) * y[c];
        }
        let q = solve(dyn_m, f);
        let dot = |row: &[f64]| -> C { row.iter().zip(&q).map(|(r, x)| x * *r).sum() };
        let acc = -omega * omega;
        let seat = dot(&self.body_point(self.seat[0], self.seat[1])) * acc;
        let corner = self
            .corners
            .iter()
            .enumerate()
            .map(|(c, k)| {
                let body = dot(&self.body_point(k.px, k.py));
                let travel = dot(&self.deflection(c));
                let relvel = jw * travel;
                let force = -k.ce * relvel - k.csky * jw * body;
                [body * acc, q[nb + c] - y[c], travel, relvel, force]
            })
            .collect();
        Amplitudes {
            seat_acc: seat,
            pitch_acc: q[1] * acc,
            roll_acc: if nb == 3 {
                q[2] * acc
            } else {
                C::new(0.0, 0.0)
            },
            corner,
        }
    }
}

/// Exact one-sided road velocity PSD, (m/s)²/Hz: `(2πf)² G_q(f/V)/V`,
/// `G_q(n) = G_q(n0) (n0² / (n² + n_c²))^(w/2)`, n0 = 0.1 cycles/m.
pub fn velocity_psd(gq_n0: f64, w: f64, speed: f64, cutoff: f64, f: f64) -> f64 {
    let n = f / speed;
    let n0 = 0.1;
    let gq = gq_n0 * (n0 * n0 / (n * n + cutoff * cutoff)).powf(w / 2.0);
    (2.0 * PI * f).powi(2) * gq / speed
}

/// ISO 2631-1 Wk at s = jω (DESIGN.md §2's four sections).
pub fn wk(omega: f64) -> C {
    let s = C::new(0.0, omega);
    let w = |f: f64| 2.0 * PI * f;
    let (w1, w2, w3, w4, w5, w6) = (w(0.4), w(100.0), w(12.5), w(12.5), w(2.37), w(3.35));
    let q1 = 1.0 / 2f64.sqrt();
    let q2 = q1;
    let (q4, q5, q6) = (0.63, 0.91, 0.91);
    let hp = s * s / (s * s + s * w1 / q1 + w1 * w1);
    let lp = w2 * w2 / (s * s + s * w2 / q2 + w2 * w2);
    let t = (1.0 + s / w3) / (1.0 + s / (q4 * w4) + s * s / (w4 * w4));
    let st = (s * s + s * w5 / q5 + w5 * w5) / (s * s + s * w6 / q6 + w6 * w6);
    hp * lp * t * st
}

const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One G7–K15 panel of the vector integrand on [a, b]: (Kronrod, error).
fn panel(g: &dyn Fn(f64) -> Vec<f64>, a: f64, b: f64) -> (Vec<f64>, Vec<f64>) {
    let (c, h) = (0.5 * (a + b), 0.5 * (b - a));
    let mid = g(c);
    let mut k: Vec<f64> = mid.iter().map(|v| v * WGK[7]).collect();
    let mut gs: Vec<f64> = mid.iter().map(|v| v * WG[3]).collect();
    for i in 0..7 {
        let (l, r) = (g(c - h * XGK[i]), g(c + h * XGK[i]));
        for o in 0..k.len() {
            k[o] += WGK[i] * (l[o] + r[o]);
            if i % 2 == 1 {
                gs[o] += WG[i / 2] * (l[o] + r[o]);
            }
        }
    }
    let err = k.iter().zip(&gs).map(|(a, b)| (a - b).abs() * h).collect();
    (k.iter().map(|v| v * h).collect(), err)
}

/// Adaptive Gauss–Kronrod of a vector integrand over [a, b]: bisects the
/// panel with the largest error relative to each component's scale (its
/// magnitude from the first pass) until the summed error estimate
/// (|K15 − G7|, pessimistic once converged) is below `rtol` of every
/// component.
pub fn integrate(g: &dyn Fn(f64) -> Vec<f64>, a: f64, b: f64, rtol: f64) -> Vec<f64> {
    use std::collections::BinaryHeap;
    /// A panel ordered by its largest relative error.
    struct Panel(f64, f64, f64, Vec<f64>, Vec<f64>);
    impl PartialEq for Panel {
        fn eq(&self, o: &Self) -> bool {
            self.0 == o.0
        }
    }
    impl Eq for Panel {}
    impl PartialOrd for Panel {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Panel {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            self.0.total_cmp(&o.0)
        }
    }
    let start = 256;
    let first: Vec<(f64, f64, Vec<f64>, Vec<f64>)> = (0..start)
        .map(|i| {
            let x0 = a + (b - a) * i as f64 / start as f64;
            let x1 = a + (b - a) * (i + 1) as f64 / start as f64;
            let (v, e) = panel(g, x0, x1);
            (x0, x1, v, e)
        })
        .collect();
    let m = first[0].2.len();
    // Components that vanish (roll on a symmetric road) are judged
    // against 1e-16 of the largest magnitude.
    let mags: Vec<f64> = (0..m)
        .map(|o| first.iter().map(|p| p.2[o].abs()).sum::<f64>())
        .collect();
    let floor = 1e-16 * mags.iter().fold(0.0f64, |a, b| a.max(*b));
    let scale: Vec<f64> = mags.iter().map(|v| v.max(floor).max(1e-300)).collect();
    let rel = |e: &[f64]| (0..m).map(|o| e[o] / scale[o]).fold(0.0, f64::max);
    let mut total: Vec<f64> = (0..m).map(|o| first.iter().map(|p| p.2[o]).sum()).collect();
    let mut err: Vec<f64> = (0..m).map(|o| first.iter().map(|p| p.3[o]).sum()).collect();
    let mut heap: BinaryHeap<Panel> = first
        .into_iter()
        .map(|(x0, x1, v, e)| Panel(rel(&e), x0, x1, v, e))
        .collect();
    for _ in 0..400_000 {
        if (0..m).map(|o| err[o] / scale[o]).fold(0.0, f64::max) < rtol {
            return total;
        }
        let Panel(_, x0, x1, v, e) = heap.pop().expect("panels");
        for o in 0..m {
            total[o] -= v[o];
            err[o] -= e[o];
        }
        let xm = 0.5 * (x0 + x1);
        for (l, r) in [(x0, xm), (xm, x1)] {
            let (v, e) = panel(g, l, r);
            for o in 0..m {
                total[o] += v[o];
                err[o] += e[o];
            }
            heap.push(Panel(rel(&e), l, r, v, e));
        }
    }
    panic!("adaptive quadrature did not converge");
}

/// Above this frequency (Hz) the reference drops the coupling between a
/// track's front and delayed rear wheels (their cross-spectral terms):
/// [`random_moments`] checks that a wheel's input moves another corner's
/// deflections and force by less than 5e-5 of the own wheel's there; with
/// at most 3e-4 of any variance above 1e4 Hz (the f⁻² tail of the tire
/// deflection) the dropped terms are below 3e-8 of every output.
pub const DELAY_COUPLING_LIMIT: f64 = 1e4;

/// A random road on the wheels: processes with the wheels they feed and
/// each wheel's delay (s).
pub struct RefRoad {
    pub gq_n0: f64,
    pub waviness: f64,
    pub speed: f64,
    pub cutoff: f64,
    /// Per wheel: (process, delay s).
    pub wheels: Vec<(usize, f64)>,
    pub processes: usize,
}

/// Stationary second moments by quadrature of the exact cross-spectral
/// matrix (exact delays e^{−jωτ}). Returns, in order: seat acc, pitch acc,
/// roll acc, Wk-weighted seat acc (variances), then per corner: variances
/// of body acc, tire deflection, travel, relative velocity, force, and the
/// mean electrical power −E[F ż] − loss E[F²].
pub fn random_moments(car: &RefCar, road: &RefRoad, rtol: f64) -> Vec<f64> {
    random_moments_in(car, road, rtol, [1e-10, 1e8])
}

/// [`random_moments`] of the road's power between `band[0]` and `band[1]`
/// Hz only (a brick-wall band).
#[allow(dead_code)] // not every test binary that includes this module uses it
pub fn random_moments_in(car: &RefCar, road: &RefRoad, rtol: f64, band: [f64; 2]) -> Vec<f64> {
    let nc = car.corners.len();
    let g = |t: f64| -> Vec<f64> {
        let f = t.exp();
        let omega = 2.0 * PI * f;
        let psd = velocity_psd(road.gq_n0, road.waviness, road.speed, road.cutoff, f);
        let wk2 = wk(omega).norm_sqr();
        let mut out = vec![0.0; 4 + 6 * nc];
        // Sub-processes: a process, or above the limit its undelayed and
        // its delayed wheels apart.
        let split = f > DELAY_COUPLING_LIMIT;
        let groups: Vec<(usize, Option<bool>)> = (0..road.processes)
            .flat_map(|p| {
                if split {
                    vec![(p, Some(false)), (p, Some(true))]
                } else {
                    vec![(p, None)]
                }
            })
            .collect();
        for (p, part) in groups {
            let u: Vec<C> = road
                .wheels
                .iter()
                .map(|&(k, tau)| {
                    let member = k == p && part.is_none_or(|d| d == (tau > 0.0));
                    if member {
                        C::from_polar(1.0, -omega * tau)
                    } else {
                        C::new(0.0, 0.0)
                    }
                })
                .collect();
            if u.iter().all(|v| v.norm() == 0.0) {
                continue;
            }
            let a = car.amplitudes(omega, &u);
            let w = psd * f; // d f = f d(ln f)
            out[0] += w * a.seat_acc.norm_sqr();
            out[1] += w * a.pitch_acc.norm_sqr();
            out[2] += w * a.roll_acc.norm_sqr();
            out[3] += w * wk2 * a.seat_acc.norm_sqr();
            for (c, k) in car.corners.iter().enumerate() {
                let v = &a.corner[c];
                for s in 0..5 {
                    out[4 + 6 * c + s] += w * v[s].norm_sqr();
                }
                let fz = (v[4] * v[3].conj()).re;
                out[4 + 6 * c + 5] += w * (-fz - k.loss * v[4].norm_sqr());
            }
        }
        out
    };
    check_coupling(car, road);
    integrate(&g, band[0].ln(), band[1].ln(), rtol)
}

/// At and above [`DELAY_COUPLING_LIMIT`] a front wheel's input moves every
/// rear-corner output by less than 5e-5 of what the rear wheel's own input
/// does, and vice versa.
fn check_coupling(car: &RefCar, road: &RefRoad) {
    let nc = car.corners.len();
    for f in [DELAY_COUPLING_LIMIT, 3.0 * DELAY_COUPLING_LIMIT] {
        let omega = 2.0 * PI * f;
        for (c, &(pc, tau)) in road.wheels.iter().enumerate() {
            let unit = |i: usize| -> Vec<C> {
                (0..nc)
                    .map(|k| C::new(if k == i { 1.0 } else { 0.0 }, 0.0))
                    .collect()
            };
            let own = car.amplitudes(omega, &unit(c));
            for (d, &(pd, tau_d)) in road.wheels.iter().enumerate() {
                if pd != pc || (tau > 0.0) == (tau_d > 0.0) {
                    continue;
                }
                let other = car.amplitudes(omega, &unit(d));
                for s in 1..5 {
                    let ratio = other.corner[c][s].norm() / own.corner[c][s].norm();
                    assert!(ratio < 5e-5, "coupling {d} -> {c} at {f} Hz: {ratio:e}");
                }
            }
        }
    }
}
