//! Two quarter cars' shifted solves in the two lanes of a vector register.
//!
//! A fitted road's P_vf cascade solves `(A + λ I) x = r` once per filter
//! section, for every design point with the same λ. Two design points'
//! cascades side by side ([`crate::covariance::structured::solve_blocks_pair`])
//! do the same operations on different numbers, so they are written here
//! lane by lane on `[f64; 2]`, which the compiler turns into packed SSE2
//! arithmetic (one instruction for both cars). Each lane's operations are
//! those of [`KinematicQuarter::shifted_solve`], in the same order and
//! without fused multiply-adds (Rust never contracts), so each car's bits
//! are those of a point alone; a unit test below holds the two to each
//! other bit for bit.

use super::KinematicQuarter;
use crate::simd::F64x2;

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
        let [x0, x1] = solve_2(m, rhs);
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
        let [x2, x3] = solve_2(m, rhs);
        let x0 = (r[0] - x2 + x3) * inv;
        let x1 = (r[1] - x3) * inv;
        [x0, x1, x2, x3]
    }
}

/// [`crate::linalg::solve_array`] for N = 2 in both lanes: partial pivoting
/// (row 1 first where its |entry| is the larger, per lane), one elimination
/// step, back-substitution; the same operations in the same order.
#[inline(always)]
fn solve_2(m: [[F64x2; 2]; 2], r: [F64x2; 2]) -> [F64x2; 2] {
    let swap = m[1][0].abs().gt(m[0][0].abs());
    let [top, bottom] = m;
    let row0 = [
        swap.select(bottom[0], top[0]),
        swap.select(bottom[1], top[1]),
    ];
    let row1 = [
        swap.select(top[0], bottom[0]),
        swap.select(top[1], bottom[1]),
    ];
    let (r0, r1) = (swap.select(r[1], r[0]), swap.select(r[0], r[1]));
    let f = row1[0] * (F64x2::splat(1.0) / row0[0]);
    let m11 = row1[1] - f * row0[1];
    let x1 = (r1 - f * r0) / m11;
    let x0 = (r0 - row0[1] * x1) / row0[0];
    [x0, x1]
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
}
