//! Elimination of the kinematic state equations of a quarter car.
//!
//! With states `x = [z1, z2, v1, v2]` (suspension and tire deflection, body
//! and wheel velocity) the first two state equations are kinematic,
//! `z1' = v1 − v2` and `z2' = v2 − u`, and the body force does not depend on
//! the tire deflection, so the system matrix has the pattern
//!
//! ```text
//!     [ 0    0    1    -1  ]
//! A = [ 0    0    0     1  ]
//!     [ a20  0    a22  a23 ]
//!     [ a30  a31  a32  a33 ]
//! ```
//!
//! The kinematic rows are exact relations with unit coefficients. Substituting
//! them (additions only, no division) reduces
//!
//! - the Lyapunov equation `A P + P Aᵀ + S = 0` (10 symmetric unknowns) to a
//!   4×4 system,
//! - a shifted solve `(A + λ I) x = r` to a 2×2 system, and
//! - a block-row Sylvester equation `M Z + Z Aᵀ = R` (M 2×2) to a 4×4 one,
//!
//! which is what makes the per-design-point kernel cheap (DESIGN.md §5: the
//! quarter-car covariance costs about 10² flops). Every routine here is
//! checked against a dense solve in the unit tests below, and the whole
//! kernel against the general Lyapunov solver in `tests/kernel_vs_general.rs`.

use crate::linalg::solve_array;
use std::ops::{Add, Mul, Sub};

mod pair;
pub use pair::KinematicPair;

/// The free entries of a quarter-car system matrix with kinematic rows
/// (rad/s² for the stiffness terms `a20, a30, a31`, 1/s for the others).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KinematicQuarter {
    a20: f64,
    a22: f64,
    a23: f64,
    a30: f64,
    a31: f64,
    a32: f64,
    a33: f64,
}

impl KinematicQuarter {
    /// Recognises the pattern in a row-major 4×4 `a`; None for any other matrix.
    pub fn from_row_major(a: &[f64]) -> Option<Self> {
        let pattern = a.len() == 16
            && a[..4] == [0.0, 0.0, 1.0, -1.0]
            && a[4..8] == [0.0, 0.0, 0.0, 1.0]
            && a[9] == 0.0;
        pattern.then(|| KinematicQuarter {
            a20: a[8],
            a22: a[10],
            a23: a[11],
            a30: a[12],
            a31: a[13],
            a32: a[14],
            a33: a[15],
        })
    }

    /// The free entries `[a20, a22, a23, a30, a31, a32, a33]`.
    fn entries(&self) -> [f64; 7] {
        [
            self.a20, self.a22, self.a23, self.a30, self.a31, self.a32, self.a33,
        ]
    }

    /// `det(sI − A) = s⁴ + c1 s³ + c2 s² + c3 s + c4`, as `[1, c1, c2, c3, c4]`.
    ///
    /// Eliminating `z = [z1, z2]` (`s z = K v`) leaves the 2×2 polynomial
    /// matrix `s² I − s A_vv − A_vz K` whose determinant this is.
    pub fn characteristic_polynomial(&self) -> [f64; 5] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries();
        let t = a30 - a31;
        [
            1.0,
            -(a22 + a33),
            t + a22 * a33 - a20 - a23 * a32,
            a20 * a33 - a22 * t + a20 * a32 - a23 * a30,
            a20 * a31,
        ]
    }

    /// A rough upper scale of `|λ(A)|`, rad/s: which unknowns to eliminate
    /// in [`KinematicQuarter::shifted_solve`].
    fn frequency_scale(&self) -> f64 {
        (self.a20.abs() + self.a30.abs() + self.a31.abs()).sqrt() + self.a22.abs() + self.a33.abs()
    }

    /// Solves `(A + λ I) x = r`.
    ///
    /// For `|λ|` up to the system's own frequency scale the kinematic rows
    /// give `x3 = r1 − λ x1`, `x2 = r0 + r1 − λ (x0 + x1)` (no division, exact
    /// for λ = 0); for a larger shift they are solved for `x0`, `x1` instead
    /// (dividing by λ), so that no unknown is obtained as a small difference
    /// of large terms.
    ///
    /// Always inlined: a fitted road's cascade solves one shift per filter
    /// section, each from the last one's solution, and as a call that
    /// chain went through memory (the callee's stores, the caller's loads).
    #[inline(always)]
    pub fn shifted_solve(&self, lambda: f64, r: [f64; 4]) -> [f64; 4] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries();
        let (d2, d3) = (a22 + lambda, a33 + lambda);
        if lambda.abs() <= self.frequency_scale() {
            let [x0, x1] = solve_array(
                [
                    [a20 - lambda * d2, -lambda * (d2 + a23)],
                    [a30 - lambda * a32, a31 - lambda * (a32 + d3)],
                ],
                [
                    r[2] - d2 * (r[0] + r[1]) - a23 * r[1],
                    r[3] - a32 * (r[0] + r[1]) - d3 * r[1],
                ],
            );
            let x3 = r[1] - lambda * x1;
            [x0, x1, r[0] + r[1] - lambda * (x0 + x1), x3]
        } else {
            let inv = 1.0 / lambda;
            let [x2, x3] = solve_array(
                [
                    [d2 - a20 * inv, a23 + a20 * inv],
                    [a32 - a30 * inv, d3 + (a30 - a31) * inv],
                ],
                [
                    r[2] - a20 * r[0] * inv,
                    r[3] - (a30 * r[0] + a31 * r[1]) * inv,
                ],
            );
            [(r[0] - x2 + x3) * inv, (r[1] - x3) * inv, x2, x3]
        }
    }

    /// Solves `M Z + Z Aᵀ = R` for the 2×4 `Z` (row-major `[row][state]`),
    /// the block-row equation of a second-order filter driven by the vehicle.
    ///
    /// Columns 0 and 1 of the equation are kinematic:
    /// `Z₃ = R₁ − M Z₁`, `Z₂ = R₀ + R₁ − M (Z₀ + Z₁)` (`Z_c` column c); the
    /// remaining two columns are a 4×4 system in `Z₀, Z₁`. The filter's
    /// poles stay within a few times the vehicle's frequency scale, where
    /// this elimination is accurate.
    pub fn sylvester_block(&self, m: [[f64; 2]; 2], r: [[f64; 4]; 2]) -> [[f64; 4]; 2] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries();
        let mv = |v: [f64; 2]| {
            [
                m[0][0] * v[0] + m[0][1] * v[1],
                m[1][0] * v[0] + m[1][1] * v[1],
            ]
        };
        let col = |c: usize| [r[0][c], r[1][c]];
        let (r0, r1, r2, r3) = (col(0), col(1), col(2), col(3));
        let r01 = [r0[0] + r1[0], r0[1] + r1[1]];
        // M², as the coefficient blocks need (M + aI) M = M² + a M.
        let m2 = square(m);
        let eye = |i: usize, j: usize| if i == j { 1.0 } else { 0.0 };
        let mut c = [[0.0; 4]; 4];
        for i in 0..2 {
            for j in 0..2 {
                let d2 = m2[i][j] + a22 * m[i][j];
                let d3 = m2[i][j] + a33 * m[i][j];
                c[i][j] = a20 * eye(i, j) - d2;
                c[i][j + 2] = -d2 - a23 * m[i][j];
                c[i + 2][j] = a30 * eye(i, j) - a32 * m[i][j];
                c[i + 2][j + 2] = a31 * eye(i, j) - a32 * m[i][j] - d3;
            }
        }
        let (m_r01, m_r1) = (mv(r01), mv(r1));
        let rhs = [
            r2[0] - m_r01[0] - a22 * r01[0] - a23 * r1[0],
            r2[1] - m_r01[1] - a22 * r01[1] - a23 * r1[1],
            r3[0] - m_r1[0] - a33 * r1[0] - a32 * r01[0],
            r3[1] - m_r1[1] - a33 * r1[1] - a32 * r01[1],
        ];
        let [z00, z10, z01, z11] = solve_array(c, rhs);
        let (z0, z1) = ([z00, z10], [z01, z11]);
        let m_z1 = mv(z1);
        let m_z01 = mv([z0[0] + z1[0], z0[1] + z1[1]]);
        let row = |i: usize| [z0[i], z1[i], r01[i] - m_z01[i], r1[i] - m_z1[i]];
        [row(0), row(1)]
    }

    /// Solves `A P + P Aᵀ + S = 0` for symmetric P (S symmetric; both
    /// row-major 4×4).
    ///
    /// Equations (0,0), (0,1), (1,1) give `P20`, `P21`, `P31`; (1,2), (1,3),
    /// (0,2) give `P32`, `P33`, `P22`, each as an affine function of
    /// `u = [P00, P01, P11, P30]`; equations (0,3), (2,2), (2,3), (3,3) are
    /// then a 4×4 system for `u`, solved with row equilibration and partial
    /// pivoting.
    pub fn lyapunov(&self, s: &[f64; 16]) -> [f64; 16] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries();
        let s = |i: usize, j: usize| s[i * 4 + j];
        // Arrays written out, not `.map`ped: the hot loop must not depend
        // on whether the compiler inlines the iterator adapters.
        let [p00, p01, p11, p30] = [
            Affine::unknown(0),
            Affine::unknown(1),
            Affine::unknown(2),
            Affine::unknown(3),
        ];
        let p31 = Affine::constant(-0.5 * s(1, 1));
        let p20 = p30 - 0.5 * s(0, 0);
        let p21 = p31 - p30 - s(0, 1);
        let p32 = (p01 * a20 + p21 * a22 + p31 * a23) * -1.0 - s(1, 2);
        let p33 = (p01 * a30 + p11 * a31 + p21 * a32 + p31 * a33) * -1.0 - s(1, 3);
        let p22 = p32 - (p00 * a20 + p20 * a22 + p30 * a23) - s(0, 2);
        let equations = [
            p32 - p33 + p00 * a30 + p01 * a31 + p20 * a32 + p30 * a33 + s(0, 3),
            (p20 * a20 + p22 * a22 + p32 * a23) * 2.0 + s(2, 2),
            p30 * a20
                + p32 * a22
                + p33 * a23
                + p20 * a30
                + p21 * a31
                + p22 * a32
                + p32 * a33
                + s(2, 3),
            (p30 * a30 + p31 * a31 + p32 * a32 + p33 * a33) * 2.0 + s(3, 3),
        ];
        let mut m = [[0.0; 4]; 4];
        let mut rhs = [0.0; 4];
        for (k, e) in equations.iter().enumerate() {
            let scale = e.0[1..].iter().fold(0.0f64, |acc, c| acc.max(c.abs()));
            let inv = if scale > 0.0 { 1.0 / scale } else { 1.0 };
            for (mkj, c) in m[k].iter_mut().zip(&e.0[1..]) {
                *mkj = c * inv;
            }
            rhs[k] = -e.0[0] * inv;
        }
        let u = solve_array(m, rhs);
        let [v00, v01, v11, v30] = u;
        let [v20, v21, v22, v31, v32, v33] = [
            p20.at(&u),
            p21.at(&u),
            p22.at(&u),
            p31.at(&u),
            p32.at(&u),
            p33.at(&u),
        ];
        [
            v00, v01, v20, v30, //
            v01, v11, v21, v31, //
            v20, v21, v22, v32, //
            v30, v31, v32, v33,
        ]
    }
}

/// `M²` of a filter's 2×2 block, as [`KinematicQuarter::sylvester_block`]
/// forms its coefficient blocks `(M + aI) M = M² + a M`.
#[inline(always)]
fn square(m: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            m[0][0] * m[0][0] + m[0][1] * m[1][0],
            m[0][0] * m[0][1] + m[0][1] * m[1][1],
        ],
        [
            m[1][0] * m[0][0] + m[1][1] * m[1][0],
            m[1][0] * m[0][1] + m[1][1] * m[1][1],
        ],
    ]
}

/// Largest componentwise relative residual of the kinematic covariance
/// solve at which its outputs are written (a backward-stable solve leaves a
/// few ulps).
pub const MAX_RESIDUAL: f64 = 1e-12;

impl KinematicQuarter {
    /// `max_ij |R_ij| / (Σ_k |A_ik P_kj| + |P_ik A_jk| + |S_ij|)` with
    /// `R = A P + P Aᵀ + S` (P, S symmetric, row-major): the backward error
    /// of a solution of [`KinematicQuarter::lyapunov`], entry by entry.
    /// Needed because the solve substitutes before it pivots, so it is not
    /// backward stable everywhere (skyhook-locked bodies on stiff tires).
    pub fn residual(&self, p: &[f64; 16], s: &[f64; 16]) -> f64 {
        let (r, scale) = self.residual_terms(p, s);
        // 0/0 (an entry with no terms) is NaN and compares false.
        (0..10).fold(0.0f64, |worst, k| {
            let e = r[k] / scale[k];
            if e > worst {
                e
            } else {
                worst
            }
        })
    }

    /// Whether [`KinematicQuarter::residual`] is at most `tol`, without its
    /// ten divisions (the hot path asks only this).
    pub fn residual_within(&self, p: &[f64; 16], s: &[f64; 16], tol: f64) -> bool {
        let (r, scale) = self.residual_terms(p, s);
        (0..10).all(|k| r[k] <= tol * scale[k])
    }

    /// `|R_ij|` and its scale `Σ_k |A_ik P_kj| + |P_ik A_jk| + |S_ij|` for
    /// the ten entries i ≤ j. Rows 0 and 1 of A are kinematic (`[0 0 1 −1]`,
    /// `[0 0 0 1]`), so only rows 2 and 3 multiply, and no zero is added.
    fn residual_terms(&self, p: &[f64; 16], s: &[f64; 16]) -> ([f64; 10], [f64; 10]) {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries();
        // (A P)_ij and Σ_k |A_ik P_kj|, column j of P at a time.
        let mut m = [[0.0; 4]; 4];
        let mut t = [[0.0; 4]; 4];
        for j in 0..4 {
            let [p0, p1, p2, p3] = [p[j], p[4 + j], p[8 + j], p[12 + j]];
            m[0][j] = p2 - p3;
            t[0][j] = p2.abs() + p3.abs();
            m[1][j] = p3;
            t[1][j] = p3.abs();
            let row2 = [a20 * p0, a22 * p2, a23 * p3];
            m[2][j] = row2[0] + row2[1] + row2[2];
            t[2][j] = row2[0].abs() + row2[1].abs() + row2[2].abs();
            let row3 = [a30 * p0, a31 * p1, a32 * p2, a33 * p3];
            m[3][j] = row3[0] + row3[1] + row3[2] + row3[3];
            t[3][j] = row3[0].abs() + row3[1].abs() + row3[2].abs() + row3[3].abs();
        }
        let mut r = [0.0; 10];
        let mut scale = [0.0; 10];
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                let sij = s[i * 4 + j];
                r[k] = (m[i][j] + m[j][i] + sij).abs();
                scale[k] = t[i][j] + t[j][i] + sij.abs();
                k += 1;
            }
        }
        (r, scale)
    }
}

/// `c₀ + Σ c_k u_k` over the four unknowns of [`KinematicQuarter::lyapunov`].
#[derive(Debug, Clone, Copy)]
struct Affine([f64; 5]);

impl Affine {
    fn constant(c: f64) -> Self {
        Affine([c, 0.0, 0.0, 0.0, 0.0])
    }

    fn unknown(k: usize) -> Self {
        let mut a = [0.0; 5];
        a[k + 1] = 1.0;
        Affine(a)
    }

    fn at(&self, u: &[f64; 4]) -> f64 {
        self.0[0] + self.0[1] * u[0] + self.0[2] * u[1] + self.0[3] * u[2] + self.0[4] * u[3]
    }
}

impl Add for Affine {
    type Output = Affine;
    fn add(self, o: Affine) -> Affine {
        let (a, b) = (self.0, o.0);
        Affine([
            a[0] + b[0],
            a[1] + b[1],
            a[2] + b[2],
            a[3] + b[3],
            a[4] + b[4],
        ])
    }
}

impl Sub for Affine {
    type Output = Affine;
    fn sub(self, o: Affine) -> Affine {
        let (a, b) = (self.0, o.0);
        Affine([
            a[0] - b[0],
            a[1] - b[1],
            a[2] - b[2],
            a[3] - b[3],
            a[4] - b[4],
        ])
    }
}

/// Adds a constant.
impl Add<f64> for Affine {
    type Output = Affine;
    fn add(mut self, c: f64) -> Affine {
        self.0[0] += c;
        self
    }
}

/// Subtracts a constant.
impl Sub<f64> for Affine {
    type Output = Affine;
    fn sub(mut self, c: f64) -> Affine {
        self.0[0] -= c;
        self
    }
}

impl Mul<f64> for Affine {
    type Output = Affine;
    fn mul(self, f: f64) -> Affine {
        let a = self.0;
        Affine([a[0] * f, a[1] * f, a[2] * f, a[3] * f, a[4] * f])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::covariance::lyapunov::solve_lyapunov;

    /// A deterministic generator of quarter-car-like matrices over wide
    /// parameter ranges (log-uniform), with the kinematic pattern.
    struct Gen(u64);

    impl Gen {
        fn unit(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }

        fn log(&mut self, lo: f64, hi: f64) -> f64 {
            lo * (hi / lo).powf(self.unit())
        }

        /// Row-major A of a random quarter car (masses, stiffnesses, dampers,
        /// skyhook) — always stable.
        fn quarter(&mut self) -> [f64; 16] {
            let (m1, m2) = (self.log(100.0, 800.0), self.log(10.0, 100.0));
            let (k1, k2) = (self.log(3e3, 8e4), self.log(5e4, 5e5));
            let c = self.log(50.0, 5e4);
            let sky = if self.unit() < 0.5 {
                0.0
            } else {
                self.log(10.0, 8e3)
            };
            let c2 = if self.unit() < 0.5 {
                0.0
            } else {
                self.log(1.0, 800.0)
            };
            [
                [0.0, 0.0, 1.0, -1.0],
                [0.0, 0.0, 0.0, 1.0],
                [-k1 / m1, 0.0, -(c + sky) / m1, c / m1],
                [k1 / m2, -k2 / m2, (c + sky) / m2, -(c + c2) / m2],
            ]
            .concat()
            .try_into()
            .unwrap()
        }
    }

    fn dense(a: &[f64; 16], lambda: f64) -> [[f64; 4]; 4] {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| a[i * 4 + j] + if i == j { lambda } else { 0.0 })
        })
    }

    fn rel(x: &[f64], y: &[f64]) -> f64 {
        let norm = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        x.iter()
            .zip(y)
            .fold(0.0f64, |m, (a, b)| m.max((a - b).abs() / norm))
    }

    #[test]
    fn pattern_is_recognised_and_nothing_else() {
        let mut g = Gen(1);
        let a = g.quarter();
        assert!(KinematicQuarter::from_row_major(&a).is_some());
        for k in [0, 2, 5, 9] {
            let mut b = a;
            b[k] += 0.5;
            assert!(KinematicQuarter::from_row_major(&b).is_none(), "entry {k}");
        }
        assert!(KinematicQuarter::from_row_major(&a[..9]).is_none());
    }

    #[test]
    fn characteristic_polynomial_has_the_eigenvalues_as_roots() {
        let mut g = Gen(2);
        for _ in 0..200 {
            let a = g.quarter();
            let c = KinematicQuarter::from_row_major(&a)
                .unwrap()
                .characteristic_polynomial();
            let m = faer::Mat::from_fn(4, 4, |i, j| a[i * 4 + j]);
            for ev in m.eigenvalues().unwrap() {
                let ev = num_complex::Complex64::new(ev.re, ev.im);
                let value = c
                    .iter()
                    .fold(num_complex::Complex64::new(0.0, 0.0), |acc, ck| {
                        acc * ev + ck
                    });
                let scale = c
                    .iter()
                    .enumerate()
                    .map(|(k, ck)| ck.abs() * ev.norm().powi(4 - k as i32))
                    .sum::<f64>();
                assert!(value.norm() <= 1e-11 * scale, "p(λ) = {value} for {a:?}");
            }
        }
    }

    #[test]
    fn shifted_solve_matches_dense_elimination_for_all_shifts() {
        let mut g = Gen(3);
        for _ in 0..300 {
            let a = g.quarter();
            let q = KinematicQuarter::from_row_major(&a).unwrap();
            let r = [0.0; 4].map(|_: f64| g.unit() * 2.0 - 1.0);
            for lambda in [0.0, -1e-6, -0.3, -7.0, -60.0, -900.0, -3e4, -2e6, -1e8] {
                let x = q.shifted_solve(lambda, r);
                let reference = solve_array(dense(&a, lambda), r);
                assert!(
                    rel(&x, &reference) < 1e-11,
                    "λ = {lambda}: {x:?} vs {reference:?}"
                );
            }
        }
    }

    #[test]
    fn sylvester_block_matches_the_kronecker_system() {
        let mut g = Gen(4);
        let mut worst: f64 = 0.0;
        for _ in 0..300 {
            let a = g.quarter();
            let q = KinematicQuarter::from_row_major(&a).unwrap();
            // A stable second-order filter block (Wk-like poles, 1–700 rad/s).
            let (w, zeta) = (g.log(1.0, 700.0), g.log(0.3, 1.5));
            let m = [[0.0, 1.0], [-w * w, -2.0 * zeta * w]];
            let r = [[0.0; 4]; 2].map(|row: [f64; 4]| row.map(|_| g.unit() - 0.5));
            let z = q.sylvester_block(m, r);
            // Reference: the 8×8 Kronecker form, unknown (i, c) at 4 i + c.
            let mut k = [[0.0; 8]; 8];
            let mut rhs = [0.0; 8];
            for i in 0..2 {
                for c in 0..4 {
                    for b in 0..2 {
                        k[4 * i + c][4 * b + c] += m[i][b];
                    }
                    for j in 0..4 {
                        k[4 * i + c][4 * i + j] += a[c * 4 + j];
                    }
                    rhs[4 * i + c] = r[i][c];
                }
            }
            let reference = solve_array(k, rhs);
            let err = rel(&z.concat(), &reference);
            worst = worst.max(err);
            assert!(err < 1e-10, "{z:?} vs {reference:?}");
        }
        println!("sylvester block: worst {worst:e}");
    }

    #[test]
    fn lyapunov_matches_the_general_solver() {
        let mut g = Gen(5);
        let mut worst: f64 = 0.0;
        for trial in 0..500 {
            let a = g.quarter();
            let q = KinematicQuarter::from_row_major(&a).unwrap();
            // White road velocity (b bᵀ) or a general symmetric PSD S.
            let s: [f64; 16] = if trial % 2 == 0 {
                let b = [0.0, -1.0, 0.0, g.unit() * 10.0];
                std::array::from_fn(|k| b[k / 4] * b[k % 4])
            } else {
                let v: [f64; 8] = std::array::from_fn(|_| g.unit() - 0.5);
                std::array::from_fn(|k| {
                    let (i, j) = (k / 4, k % 4);
                    v[i] * v[j] + v[i + 4] * v[j + 4]
                })
            };
            let p = q.lyapunov(&s);
            let am = faer::Mat::from_fn(4, 4, |i, j| a[i * 4 + j]);
            let sm = faer::Mat::from_fn(4, 4, |i, j| s[i * 4 + j]);
            let reference = solve_lyapunov(am.as_ref(), sm.as_ref()).unwrap();
            // Compare entries relative to the diagonal scale of their row and column.
            for i in 0..4 {
                for j in 0..4 {
                    let scale = (reference[(i, i)] * reference[(j, j)]).sqrt();
                    let err = (p[i * 4 + j] - reference[(i, j)]).abs() / scale;
                    worst = worst.max(err);
                    assert!(
                        err < 1e-10,
                        "P[{i}][{j}]: {} vs {}",
                        p[i * 4 + j],
                        reference[(i, j)]
                    );
                }
            }
        }
        println!("worst {worst:e}");
    }

    /// The residual against `A P + P Aᵀ + S` formed by plain dense
    /// products; a backward-stable solution passes, a perturbed one fails.
    #[test]
    fn residual_is_the_componentwise_backward_error() {
        let mut g = Gen(9);
        for _ in 0..200 {
            let a = g.quarter();
            let q = KinematicQuarter::from_row_major(&a).unwrap();
            let b = [0.0, -1.0, 0.0, g.unit() * 10.0];
            let s: [f64; 16] = std::array::from_fn(|k| b[k / 4] * b[k % 4]);
            let mut p = q.lyapunov(&s);
            assert!(
                q.residual_within(&p, &s, MAX_RESIDUAL),
                "{}",
                q.residual(&p, &s)
            );
            // Perturb one off-diagonal pair by 1e-6 of its size.
            let k = 1 + (g.unit() * 2.999) as usize;
            p[k] *= 1.0 + 1e-6;
            p[k * 4] = p[k];
            let mut worst = 0.0f64;
            for i in 0..4 {
                for j in 0..4 {
                    let (mut r, mut t) = (s[i * 4 + j], s[i * 4 + j].abs());
                    for l in 0..4 {
                        let (x, y) = (a[i * 4 + l] * p[l * 4 + j], p[i * 4 + l] * a[j * 4 + l]);
                        r += x + y;
                        t += x.abs() + y.abs();
                    }
                    if t > 0.0 {
                        worst = worst.max(r.abs() / t);
                    }
                }
            }
            let got = q.residual(&p, &s);
            // Both are |R|/T with R a cancelling sum: they agree to rounding
            // in T, a few ulps of 1 (not of R).
            assert!((got - worst).abs() <= 1e-15, "{got:e} vs {worst:e}");
            assert_eq!(
                q.residual_within(&p, &s, MAX_RESIDUAL),
                worst <= MAX_RESIDUAL
            );
            assert!(worst > MAX_RESIDUAL, "a 1e-6 perturbation left {worst:e}");
        }
    }
}
