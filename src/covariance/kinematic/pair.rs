//! Two quarter cars' eliminations in the two lanes of a vector register.
//!
//! A fitted road's P_vf cascade solves `(A + λ I) x = r` once per filter
//! section, and Wk's block rows solve a Sylvester block each, with the same
//! λ and filter blocks for every design point. Two design points side by
//! side ([`crate::covariance::structured::solve_blocks_pair`]) do the same
//! operations on different numbers, so they are written here on
//! [`F64x2`], one packed SSE2 instruction for both cars. Each lane's
//! operations are those of [`KinematicQuarter::shifted_solve`],
//! [`KinematicQuarter::sylvester_block`] and [`crate::linalg::solve_array`],
//! in the same order and without fused multiply-adds, so each car's bits
//! are those of a point alone; the unit tests below hold each lane to the
//! scalar routine bit for bit.

use super::{square, KinematicQuarter};
use crate::simd::{F64x2, Mask2};

/// Two quarter cars with kinematic rows, entry by entry across the lanes.
#[derive(Debug, Clone, Copy)]
pub struct KinematicPair {
    cars: [KinematicQuarter; 2],
    /// `[a20, a22, a23, a30, a31, a32, a33]`, each for both cars.
    entries: [F64x2; 7],
    /// Each car's [`KinematicQuarter::frequency_scale`].
    scale: F64x2,
}

impl KinematicPair {
    /// The two cars `cars`, lane 0 and lane 1.
    #[inline(always)]
    pub fn new(cars: [&KinematicQuarter; 2]) -> Self {
        let [e0, e1] = cars.map(KinematicQuarter::entries);
        let [s0, s1] = cars.map(KinematicQuarter::frequency_scale);
        KinematicPair {
            cars: cars.map(|q| *q),
            entries: std::array::from_fn(|k| F64x2::new(e0[k], e1[k])),
            scale: F64x2::new(s0, s1),
        }
    }

    /// Car `l` (0 or 1).
    pub fn car(&self, l: usize) -> &KinematicQuarter {
        &self.cars[l]
    }

    /// [`KinematicQuarter::shifted_solve`] for both cars with the same
    /// shift λ: lane l of `r[i]` is entry i of car l's right-hand side, and
    /// so of the solution. Where both cars take the same branch of the
    /// elimination (λ within or beyond their frequency scale) it runs in
    /// packed arithmetic; a pair that parts there is solved car by car.
    #[inline(always)]
    pub fn shifted_solve(&self, lambda: f64, r: [F64x2; 4]) -> [F64x2; 4] {
        match F64x2::splat(lambda.abs()).le(self.scale).to_array() {
            [true, true] => self.near_shift(F64x2::splat(lambda), r),
            [false, false] => self.far_shift(lambda, r),
            _ => self.car_by_car(lambda, r),
        }
    }

    /// Each car by its own [`KinematicQuarter::shifted_solve`].
    #[inline(never)]
    fn car_by_car(&self, lambda: f64, r: [F64x2; 4]) -> [F64x2; 4] {
        let r = r.map(F64x2::to_array);
        let [x0, x1] = [0, 1].map(|l| self.cars[l].shifted_solve(lambda, r.map(|v| v[l])));
        std::array::from_fn(|i| F64x2::new(x0[i], x1[i]))
    }

    /// [`KinematicQuarter::sylvester_block`] for both cars with the same
    /// filter block `m`: lane l of `r[row][state]` is car l's.
    #[inline(always)]
    pub fn sylvester_block(&self, m: [[f64; 2]; 2], r: [[F64x2; 4]; 2]) -> [[F64x2; 4]; 2] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries;
        let s = m.map(|row| row.map(F64x2::splat));
        let mv = |v: [F64x2; 2]| {
            [
                s[0][0] * v[0] + s[0][1] * v[1],
                s[1][0] * v[0] + s[1][1] * v[1],
            ]
        };
        let col = |c: usize| [r[0][c], r[1][c]];
        let (r0, r1, r2, r3) = (col(0), col(1), col(2), col(3));
        let r01 = [r0[0] + r1[0], r0[1] + r1[1]];
        // M², the same for both cars.
        let m2 = square(m);
        let eye = |i: usize, j: usize| F64x2::splat(if i == j { 1.0 } else { 0.0 });
        let mut c = [[F64x2::splat(0.0); 4]; 4];
        for i in 0..2 {
            for j in 0..2 {
                let (m2, mij) = (F64x2::splat(m2[i][j]), s[i][j]);
                let d2 = m2 + a22 * mij;
                let d3 = m2 + a33 * mij;
                c[i][j] = a20 * eye(i, j) - d2;
                c[i][j + 2] = -d2 - a23 * mij;
                c[i + 2][j] = a30 * eye(i, j) - a32 * mij;
                c[i + 2][j + 2] = a31 * eye(i, j) - a32 * mij - d3;
            }
        }
        let (m_r01, m_r1) = (mv(r01), mv(r1));
        let rhs = [
            r2[0] - m_r01[0] - a22 * r01[0] - a23 * r1[0],
            r2[1] - m_r01[1] - a22 * r01[1] - a23 * r1[1],
            r3[0] - m_r1[0] - a33 * r1[0] - a32 * r01[0],
            r3[1] - m_r1[1] - a33 * r1[1] - a32 * r01[1],
        ];
        let [z00, z10, z01, z11] = solve_lanes(c, rhs);
        let (z0, z1) = ([z00, z10], [z01, z11]);
        let m_z1 = mv(z1);
        let m_z01 = mv([z0[0] + z1[0], z0[1] + z1[1]]);
        let row = |i: usize| [z0[i], z1[i], r01[i] - m_z01[i], r1[i] - m_z1[i]];
        [row(0), row(1)]
    }

    /// The branch of `|λ|` up to the frequency scale: the kinematic rows
    /// give `x3 = r1 − λ x1`, `x2 = r0 + r1 − λ (x0 + x1)`.
    #[inline(always)]
    fn near_shift(&self, lambda: F64x2, r: [F64x2; 4]) -> [F64x2; 4] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries;
        let (d2, d3) = (a22 + lambda, a33 + lambda);
        let minus_lambda = -lambda;
        let r01 = r[0] + r[1];
        let m = [
            [a20 - lambda * d2, minus_lambda * (d2 + a23)],
            [a30 - lambda * a32, a31 - lambda * (a32 + d3)],
        ];
        let rhs = [r[2] - d2 * r01 - a23 * r[1], r[3] - a32 * r01 - d3 * r[1]];
        let [x0, x1] = solve_lanes(m, rhs);
        let x3 = r[1] - lambda * x1;
        let x2 = r01 - lambda * (x0 + x1);
        [x0, x1, x2, x3]
    }

    /// The branch of a larger shift: the kinematic rows solved for `x0`,
    /// `x1`, dividing by λ.
    #[inline(always)]
    fn far_shift(&self, lambda: f64, r: [F64x2; 4]) -> [F64x2; 4] {
        let [a20, a22, a23, a30, a31, a32, a33] = self.entries;
        let inv = F64x2::splat(1.0 / lambda);
        let lambda = F64x2::splat(lambda);
        let (d2, d3) = (a22 + lambda, a33 + lambda);
        let m = [
            [d2 - a20 * inv, a23 + a20 * inv],
            [a32 - a30 * inv, d3 + (a30 - a31) * inv],
        ];
        let rhs = [
            r[2] - a20 * r[0] * inv,
            r[3] - (a30 * r[0] + a31 * r[1]) * inv,
        ];
        let [x2, x3] = solve_lanes(m, rhs);
        let x0 = (r[0] - x2 + x3) * inv;
        let x1 = (r[1] - x3) * inv;
        [x0, x1, x2, x3]
    }
}

/// [`crate::linalg::solve_array`] in both lanes: partial pivoting (the
/// first largest |entry| of the column, per lane, by selections), the same
/// eliminations and back-substitution, the same operations in the same
/// order.
#[allow(clippy::needless_range_loop)] // m[i][c] against m[k][c]: two rows at once
#[inline(always)]
fn solve_lanes<const N: usize>(mut m: [[F64x2; N]; N], mut r: [F64x2; N]) -> [F64x2; N] {
    for k in 0..N {
        // take[i]: row i is the pivot row (at most one per lane).
        let mut take = [Mask2::none(); N];
        let mut best = m[k][k].abs();
        for i in k + 1..N {
            let larger = m[i][k].abs().gt(best);
            best = larger.select(m[i][k].abs(), best);
            for t in &mut take[k + 1..i] {
                *t = t.and_not(larger);
            }
            take[i] = larger;
        }
        for i in k + 1..N {
            let (row_k, row_i, r_k, r_i) = (m[k], m[i], r[k], r[i]);
            m[k] = std::array::from_fn(|c| take[i].select(row_i[c], row_k[c]));
            m[i] = std::array::from_fn(|c| take[i].select(row_k[c], row_i[c]));
            r[k] = take[i].select(r_i, r_k);
            r[i] = take[i].select(r_k, r_i);
        }
        let inv = F64x2::splat(1.0) / m[k][k];
        for i in k + 1..N {
            let f = m[i][k] * inv;
            for c in k + 1..N {
                m[i][c] = m[i][c] - f * m[k][c];
            }
            r[i] = r[i] - f * r[k];
        }
    }
    for k in (0..N).rev() {
        let mut v = r[k];
        for c in k + 1..N {
            v = v - m[k][c] * r[c];
        }
        r[k] = v / m[k][k];
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// A random quarter car with kinematic rows (the unit test of
    /// `structured::quarter` draws the same ranges), a negative damper
    /// for some.
    fn quarter(rng: &mut StdRng) -> KinematicQuarter {
        let mut log = |lo: f64, hi: f64| lo * (hi / lo).powf(rng.random::<f64>());
        let (m1, m2) = (log(100.0, 800.0), log(10.0, 100.0));
        let (k1, k2) = (log(3e3, 8e4), log(5e4, 5e5));
        let (c, sky, c2) = (log(50.0, 5e4), log(1.0, 8e3), log(1.0, 800.0));
        let sign = if log(1.0, 2.0) < 1.1 { -1.0 } else { 1.0 };
        let c = sign * c;
        #[rustfmt::skip]
        let a = [
            0.0, 0.0, 1.0, -1.0,
            0.0, 0.0, 0.0, 1.0,
            -k1 / m1, 0.0, -(c + sky) / m1, c / m1,
            k1 / m2, -k2 / m2, c / m2, -(c + c2) / m2,
        ];
        KinematicQuarter::from_row_major(&a).unwrap()
    }

    /// Both lanes give the bits of [`KinematicQuarter::shifted_solve`] for
    /// their car: shifts on both sides of either car's frequency scale
    /// (both branches, and pairs that part), right-hand sides with exact
    /// zeros and ties, and pivots either way in both lanes.
    #[test]
    fn a_pair_solves_as_two_cars_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(2);
        let mut branches = [0usize; 3];
        for _ in 0..4000 {
            let cars = [quarter(&mut rng), quarter(&mut rng)];
            let pair = KinematicPair::new([&cars[0], &cars[1]]);
            let lambda = -10f64.powf(rng.random_range(-7.0..5.0));
            let mut entry = || match rng.random_range(0..6) {
                0 => 0.0,
                1 => 1.0,
                _ => rng.random_range(-1.0..1.0),
            };
            let r: [[f64; 2]; 4] = std::array::from_fn(|_| [entry(), entry()]);
            let near = pair.scale.to_array().map(|s| lambda.abs() <= s);
            branches[near.iter().filter(|&&n| n).count()] += 1;
            let x = pair.shifted_solve(lambda, r.map(|[lo, hi]| F64x2::new(lo, hi)));
            for (l, car) in cars.iter().enumerate() {
                let want = car.shifted_solve(lambda, r.map(|v| v[l]));
                let got = x.map(|v| v.to_array()[l]);
                assert_eq!(
                    got.map(f64::to_bits),
                    want.map(f64::to_bits),
                    "car {l}, λ = {lambda}: {got:?} against {want:?}"
                );
            }
        }
        assert!(branches.iter().all(|&n| n > 100), "branches {branches:?}");
    }

    /// Bits of an array of results, NaN as one pattern.
    fn bits<const N: usize>(x: [f64; N]) -> [u64; N] {
        x.map(|v| if v.is_nan() { u64::MAX } else { v.to_bits() })
    }

    /// [`solve_lanes`] gives each lane the bits of
    /// [`crate::linalg::solve_array`] on its own system: N = 2, 3, 4, with
    /// pivot ties, exact zeros, signed zeros and NaN among the entries, and
    /// the two lanes pivoting differently.
    #[test]
    fn solve_lanes_is_solve_array_in_each_lane() {
        fn check<const N: usize>(rng: &mut StdRng) {
            let mut entry = || match rng.random_range(0..10) {
                0 => 0.0,
                1 => -0.0,
                2 => 1.0,
                3 => -1.0,
                4 => 0.5,
                5 if rng.random_range(0..20) == 0 => f64::NAN,
                _ => rng.random_range(-2.0..2.0),
            };
            let m: [[[f64; N]; N]; 2] =
                std::array::from_fn(|_| std::array::from_fn(|_| std::array::from_fn(|_| entry())));
            let r: [[f64; N]; 2] = std::array::from_fn(|_| std::array::from_fn(|_| entry()));
            let lanes_m = std::array::from_fn(|i| {
                std::array::from_fn(|j| F64x2::new(m[0][i][j], m[1][i][j]))
            });
            let lanes_r = std::array::from_fn(|i| F64x2::new(r[0][i], r[1][i]));
            let x = solve_lanes::<N>(lanes_m, lanes_r);
            for l in 0..2 {
                let want = crate::linalg::solve_array(m[l], r[l]);
                assert_eq!(
                    bits(x.map(|v| v.to_array()[l])),
                    bits(want),
                    "N = {N}, lane {l}"
                );
            }
        }
        let mut rng = StdRng::seed_from_u64(7);
        for _ in 0..5000 {
            check::<2>(&mut rng);
            check::<3>(&mut rng);
            check::<4>(&mut rng);
        }
    }

    /// [`KinematicPair::sylvester_block`] gives each car the bits of
    /// [`KinematicQuarter::sylvester_block`]: Wk's own 2×2 blocks and
    /// random ones.
    #[test]
    fn a_pair_solves_sylvester_blocks_as_two_cars_bit_for_bit() {
        let wk = crate::weighting::wk_filter();
        let n = wk.order();
        let wk_blocks: Vec<[[f64; 2]; 2]> = (0..n / 2)
            .map(|b| {
                let a = |i: usize, j: usize| wk.a[(2 * b + i, 2 * b + j)];
                [[a(0, 0), a(0, 1)], [a(1, 0), a(1, 1)]]
            })
            .collect();
        let mut rng = StdRng::seed_from_u64(8);
        for k in 0..4000 {
            let cars = [quarter(&mut rng), quarter(&mut rng)];
            let pair = KinematicPair::new([&cars[0], &cars[1]]);
            let m = match wk_blocks.get(k % 8) {
                Some(&m) => m,
                None => {
                    std::array::from_fn(|_| std::array::from_fn(|_| rng.random_range(-50.0..50.0)))
                }
            };
            let r: [[[f64; 2]; 4]; 2] = std::array::from_fn(|_| {
                std::array::from_fn(|_| [rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0)])
            });
            let lanes = r.map(|row| row.map(|[lo, hi]| F64x2::new(lo, hi)));
            let z = pair.sylvester_block(m, lanes);
            for (l, car) in cars.iter().enumerate() {
                let want = car.sylvester_block(m, r.map(|row| row.map(|v| v[l])));
                for row in 0..2 {
                    let got = z[row].map(|v| v.to_array()[l]);
                    assert_eq!(bits(got), bits(want[row]), "car {l}, row {row}, M = {m:?}");
                }
            }
        }
    }
}
