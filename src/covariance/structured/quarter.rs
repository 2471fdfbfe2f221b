//! The quarter car's route through the structured kernel: every block by
//! the reduced eliminations of [`KinematicQuarter`], on stack arrays, one
//! car at a time or two side by side ([`solve_blocks_pair`]).

use super::{
    solve_blocks, solve_p_vf_4, weighted_variance, BlockCovariance, Environment, WeightingBlock,
    Workspace,
};
use crate::covariance::kinematic::{KinematicPair, KinematicQuarter, MAX_RESIDUAL};
use crate::covariance::small::routh_hurwitz_4;
use crate::simd::F64x2;

/// [`solve_blocks`] for a quarter car with kinematic rows: every solve is
/// the reduced elimination of [`KinematicQuarter`], on stack arrays.
/// Inlined into [`solve_blocks`] (its own module would otherwise make it a
/// call, the white road ~8 % slower).
#[inline]
pub(super) fn solve_blocks_kinematic(
    env: &Environment,
    quarter: &KinematicQuarter,
    a_v: &[f64],
    b_v: &[f64],
    c_a: &[f64],
    ws: &mut Workspace,
    out: &mut BlockCovariance,
) -> bool {
    if !kinematic_stable(quarter, a_v, out) {
        return false;
    }
    let b = [b_v[0], b_v[1], b_v[2], b_v[3]];
    solve_p_vf_4(env, &b, &mut ws.p_vf[..4 * env.nf], |akk, r| {
        quarter.shifted_solve(akk, r)
    });
    let p = kinematic_vehicle_block(env, quarter, &b, &ws.p_vf, out);
    out.a_w_var = match kinematic_weighted_variance(env, quarter, &b, c_a, &p, &ws.p_vf) {
        Some(var) => var,
        // A weighting of another order: the generic block rows.
        None => weighted_variance(env, env.wk.as_ref().unwrap(), a_v, b_v, c_a, &p, ws),
    };
    true
}

/// `var(a_w)` of a quarter car with kinematic rows on stack arrays
/// ([`weighted_variance_kinematic`]), NaN without a weighting; None for a
/// weighting other than Wk's [`KINEMATIC_NW`] states.
#[inline(always)]
fn kinematic_weighted_variance(
    env: &Environment,
    quarter: &KinematicQuarter,
    b: &[f64; 4],
    c_a: &[f64],
    p_vv: &[f64; 16],
    p_vf: &[f64],
) -> Option<f64> {
    match &env.wk {
        Some(w) if w.n == KINEMATIC_NW => {
            let c_a = [c_a[0], c_a[1], c_a[2], c_a[3]];
            Some(weighted_variance_kinematic(
                env, w, quarter, b, &c_a, p_vv, p_vf,
            ))
        }
        Some(_) => None,
        None => Some(f64::NAN),
    }
}

/// A vehicle as [`solve_blocks`] takes it: `(a_v, b_v, c_a)`.
pub type VehicleBlocks<'a> = (&'a [f64], &'a [f64], &'a [f64]);

/// [`solve_blocks`] for two vehicles on one environment, with the same
/// results bit for bit. Where both are stable quarter cars with kinematic
/// rows (and the weighting, if any, is Wk), their road-filter cascades run
/// side by side: each filter state's shifted solve waits on the last one's
/// solution (two divisions per state, a fitted road's twenty states one
/// after another), and the other car's chain fills those waits. Any other
/// pair is solved one after the other.
pub fn solve_blocks_pair(
    env: &Environment,
    vehicles: [VehicleBlocks; 2],
    ws: &mut Workspace,
    out: [&mut BlockCovariance; 2],
) -> [bool; 2] {
    let [first, second] = out;
    let one_by_one =
        |ws: &mut Workspace, first: &mut BlockCovariance, second: &mut BlockCovariance| {
            let [(a0, b0, c0), (a1, b1, c1)] = vehicles;
            [
                solve_blocks(env, a0, b0, c0, ws, first),
                solve_blocks(env, a1, b1, c1, ws, second),
            ]
        };
    let quarters = vehicles
        .map(|(a_v, b_v, _)| KinematicQuarter::from_row_major(a_v).filter(|_| b_v.len() == 4));
    let [Some(q0), Some(q1)] = quarters else {
        return one_by_one(ws, first, second);
    };
    if env.wk.as_ref().is_some_and(|w| w.n != KINEMATIC_NW) {
        return one_by_one(ws, first, second);
    }
    let stable = [
        kinematic_stable(&q0, vehicles[0].0, first),
        kinematic_stable(&q1, vehicles[1].0, second),
    ];
    if stable != [true, true] {
        // Rare (an unstable design): no cascade to overlap.
        return one_by_one(ws, first, second);
    }
    ws.reserve(4, env);
    let column = |v: &[f64]| [v[0], v[1], v[2], v[3]];
    let b = [column(vehicles[0].1), column(vehicles[1].1)];
    let q = [q0, q1];
    let pair = KinematicPair::new([&q[0], &q[1]]);
    let nf = env.nf;
    solve_p_vf_4_pair(
        env,
        [&b[0], &b[1]],
        &pair,
        [&mut ws.p_vf[..4 * nf], &mut ws.p_vf_pair[..4 * nf]],
    );
    let p_vf = [&ws.p_vf[..4 * nf], &ws.p_vf_pair[..4 * nf]];
    let p = [
        kinematic_vehicle_block(env, &q[0], &b[0], p_vf[0], first),
        kinematic_vehicle_block(env, &q[1], &b[1], p_vf[1], second),
    ];
    let var = match &env.wk {
        Some(w) => {
            let c_a = [column(vehicles[0].2), column(vehicles[1].2)];
            weighted_variance_pair(env, w, &pair, &b, &c_a, &p, p_vf)
        }
        None => [f64::NAN; 2],
    };
    (first.a_w_var, second.a_w_var) = (var[0], var[1]);
    [true, true]
}

/// Records the quarter car's characteristic polynomial in `out` (the
/// route's accuracy check reads it) and whether `a_v` is finite and Hurwitz.
#[inline(always)]
fn kinematic_stable(quarter: &KinematicQuarter, a_v: &[f64], out: &mut BlockCovariance) -> bool {
    let characteristic = quarter.characteristic_polynomial();
    out.characteristic = Some(characteristic);
    !a_v.iter().any(|v| !v.is_finite()) && routh_hurwitz_4(&characteristic)
}

/// P_vv of a quarter car with kinematic rows from its P_vf (4×nf,
/// column-major), with the residual check, into `out`; returns P_vv.
#[inline(always)]
fn kinematic_vehicle_block(
    env: &Environment,
    quarter: &KinematicQuarter,
    b: &[f64; 4],
    p_vf: &[f64],
    out: &mut BlockCovariance,
) -> [f64; 16] {
    let mut h = [0.0; 4];
    for (column, cf) in p_vf[..4 * env.nf].chunks_exact(4).zip(&env.cf) {
        for i in 0..4 {
            h[i] += column[i] * cf;
        }
    }
    let d2 = env.d * env.d;
    let mut s = [0.0; 16];
    for (k, sk) in s.iter_mut().enumerate() {
        let (i, j) = (k / 4, k % 4);
        *sk = b[i] * h[j] + h[i] * b[j] + d2 * b[i] * b[j];
    }
    let p = quarter.lyapunov(&s);
    out.residual = if quarter.residual_within(&p, &s, MAX_RESIDUAL) {
        0.0
    } else {
        quarter.residual(&p, &s)
    };
    out.p_vv.clear();
    out.p_vv.extend_from_slice(&p);
    p
}

/// [`solve_p_vf_4`] for two quarter cars with kinematic rows, on a cascade
/// road filter column by column side by side: each car's operations are
/// those of [`solve_p_vf_4`], in the same order, so its bits are too. Any
/// other lower-triangular filter is solved for one car after the other.
fn solve_p_vf_4_pair(
    env: &Environment,
    b: [&[f64; 4]; 2],
    pair: &KinematicPair,
    p_vf: [&mut [f64]; 2],
) {
    let [p0, p1] = p_vf;
    let Some(steps) = &env.cascade else {
        solve_p_vf_4(env, b[0], p0, |akk, r| pair.car(0).shifted_solve(akk, r));
        solve_p_vf_4(env, b[1], p1, |akk, r| pair.car(1).shifted_solve(akk, r));
        return;
    };
    let b: [F64x2; 4] = std::array::from_fn(|i| F64x2::new(b[0][i], b[1][i]));
    let mut running = [F64x2::splat(0.0); 4];
    let columns = p0.chunks_exact_mut(4).zip(p1.chunks_exact_mut(4));
    for (step, (c0, c1)) in steps.iter().zip(columns) {
        let (drive, gain) = (F64x2::splat(step.drive), F64x2::splat(step.gain));
        let r = std::array::from_fn(|i| -b[i] * drive - running[i]);
        let x = pair.shifted_solve(step.shift, r);
        for i in 0..4 {
            running[i] = running[i] + gain * x[i];
        }
        let [x0, x1] = [0, 1].map(|l| x.map(|v| v.to_array()[l]));
        c0.copy_from_slice(&x0);
        c1.copy_from_slice(&x1);
    }
}

/// [`super::filter_term`] for a 4-state vehicle and an NW-state weighting,
/// the same sums in the same order on arrays of known size (vectorised
/// across the rows).
fn filter_term_fixed<const NW: usize>(coupling: &[f64], c_a: &[f64; 4], p_vf: &[f64]) -> [f64; NW] {
    let mut out = [-0.0; NW];
    for (x, g) in p_vf.chunks_exact(4).zip(coupling.chunks_exact(NW)) {
        let rk = ((c_a[0] * x[0] + c_a[1] * x[1]) + c_a[2] * x[2]) + c_a[3] * x[3];
        let g: &[f64; NW] = g.try_into().expect("a column of G");
        for (o, g) in out.iter_mut().zip(g) {
            *o += g * rk;
        }
    }
    out
}

/// `c_a P_vv`: the body-acceleration row of the vehicle block.
#[inline(always)]
fn acceleration_row(c_a: &[f64; 4], p_vv: &[f64; 16]) -> [f64; 4] {
    std::array::from_fn(|c| {
        ((c_a[0] * p_vv[c] + c_a[1] * p_vv[4 + c]) + c_a[2] * p_vv[8 + c]) + c_a[3] * p_vv[12 + c]
    })
}

/// Order of the weighting filter the quarter car's route solves on stack
/// arrays: Wk's eight states. Another order takes [`weighted_variance`].
const KINEMATIC_NW: usize = 8;

/// [`weighted_variance`] for a quarter car with kinematic rows and a
/// weighting filter of [`KINEMATIC_NW`] states: each block row of `P_wv` by
/// [`KinematicQuarter::shifted_solve`] or
/// [`KinematicQuarter::sylvester_block`], every array on the stack and of
/// a size known to the compiler (the generic loops' bounds checks and
/// iterator steps had cost more than their arithmetic). Out of line: inlined
/// into [`solve_blocks`], it slowed the unweighted points by ~5 %.
#[inline(never)]
fn weighted_variance_kinematic(
    env: &Environment,
    w: &WeightingBlock,
    q: &KinematicQuarter,
    b_v: &[f64; 4],
    c_a: &[f64; 4],
    p_vv: &[f64; 16],
    p_vf: &[f64],
) -> f64 {
    const NW: usize = KINEMATIC_NW;
    let pwf_cf = filter_term_fixed::<NW>(&w.coupling, c_a, &p_vf[..4 * env.nf]);
    let ca_p = acceleration_row(c_a, p_vv);
    let mut p_wv = [[0.0; 4]; NW];
    let w_a: &[f64; NW * NW] = w.a[..].try_into().expect("an 8-state weighting");
    for &(start, size) in &w.blocks {
        // -(R_r + Σ_{j<start} A_rj Z_j), R = b_w (c_a P_vv) + (P_wf c_fᵀ) b_vᵀ.
        let rhs = |r: usize, p_wv: &[[f64; 4]; NW]| -> [f64; 4] {
            let mut out = [0.0; 4];
            for (c, o) in out.iter_mut().enumerate() {
                *o = -(w.b[r] * ca_p[c] + pwf_cf[r] * b_v[c]);
            }
            for (col, z) in p_wv[..start].iter().enumerate() {
                let a = w_a[r * NW + col];
                for (o, z) in out.iter_mut().zip(z) {
                    *o -= a * z;
                }
            }
            out
        };
        let a = |i: usize, j: usize| w_a[(start + i) * NW + start + j];
        if size == 1 {
            p_wv[start] = q.shifted_solve(a(0, 0), rhs(start, &p_wv));
        } else {
            let m = [[a(0, 0), a(0, 1)], [a(1, 0), a(1, 1)]];
            let [z0, z1] = q.sylvester_block(m, [rhs(start, &p_wv), rhs(start + 1, &p_wv)]);
            p_wv[start] = z0;
            p_wv[start + 1] = z1;
        }
    }
    // var(a_w) = 2 (P_wv c_aᵀ)·(L b_w)
    let mut sum = -0.0;
    for (z, lb) in p_wv.iter().zip(&w.lb) {
        sum += (((z[0] * c_a[0] + z[1] * c_a[1]) + z[2] * c_a[2]) + z[3] * c_a[3]) * lb;
    }
    2.0 * sum
}

/// [`weighted_variance_kinematic`] for two quarter cars, lane by lane in
/// [`F64x2`]: their block rows solved together by
/// [`KinematicPair::shifted_solve`] and [`KinematicPair::sylvester_block`].
/// Each car's operations are those of [`weighted_variance_kinematic`], in
/// the same order, so its bits are too. Out of line, as that one.
#[inline(never)]
fn weighted_variance_pair(
    env: &Environment,
    w: &WeightingBlock,
    pair: &KinematicPair,
    b_v: &[[f64; 4]; 2],
    c_a: &[[f64; 4]; 2],
    p_vv: &[[f64; 16]; 2],
    p_vf: [&[f64]; 2],
) -> [f64; 2] {
    const NW: usize = KINEMATIC_NW;
    let [f0, f1] =
        [0, 1].map(|l| filter_term_fixed::<NW>(&w.coupling, &c_a[l], &p_vf[l][..4 * env.nf]));
    let pwf_cf: [F64x2; NW] = std::array::from_fn(|r| F64x2::new(f0[r], f1[r]));
    let [g0, g1] = [0, 1].map(|l| acceleration_row(&c_a[l], &p_vv[l]));
    let ca_p: [F64x2; 4] = std::array::from_fn(|c| F64x2::new(g0[c], g1[c]));
    let b_v: [F64x2; 4] = std::array::from_fn(|c| F64x2::new(b_v[0][c], b_v[1][c]));
    let c_a: [F64x2; 4] = std::array::from_fn(|c| F64x2::new(c_a[0][c], c_a[1][c]));
    let mut p_wv = [[F64x2::splat(0.0); 4]; NW];
    let w_a: &[f64; NW * NW] = w.a[..].try_into().expect("an 8-state weighting");
    for &(start, size) in &w.blocks {
        // -(R_r + Σ_{j<start} A_rj Z_j), R = b_w (c_a P_vv) + (P_wf c_fᵀ) b_vᵀ.
        let rhs = |r: usize, p_wv: &[[F64x2; 4]; NW]| -> [F64x2; 4] {
            let b_r = F64x2::splat(w.b[r]);
            let mut out: [F64x2; 4] =
                std::array::from_fn(|c| -(b_r * ca_p[c] + pwf_cf[r] * b_v[c]));
            for (col, z) in p_wv[..start].iter().enumerate() {
                let a = F64x2::splat(w_a[r * NW + col]);
                for (o, z) in out.iter_mut().zip(z) {
                    *o = *o - a * *z;
                }
            }
            out
        };
        let a = |i: usize, j: usize| w_a[(start + i) * NW + start + j];
        if size == 1 {
            p_wv[start] = pair.shifted_solve(a(0, 0), rhs(start, &p_wv));
        } else {
            let m = [[a(0, 0), a(0, 1)], [a(1, 0), a(1, 1)]];
            let [z0, z1] = pair.sylvester_block(m, [rhs(start, &p_wv), rhs(start + 1, &p_wv)]);
            p_wv[start] = z0;
            p_wv[start + 1] = z1;
        }
    }
    // var(a_w) = 2 (P_wv c_aᵀ)·(L b_w)
    let mut sum = F64x2::splat(-0.0);
    for (z, lb) in p_wv.iter().zip(&w.lb) {
        sum = sum
            + (((z[0] * c_a[0] + z[1] * c_a[1]) + z[2] * c_a[2]) + z[3] * c_a[3])
                * F64x2::splat(*lb);
    }
    (F64x2::splat(2.0) * sum).to_array()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::road::{FilterFit, RandomRoad};
    use crate::weighting::wk_filter;
    use rand::rngs::StdRng;
    use rand::{Rng, SeedableRng};

    /// Bits of every field [`solve_blocks`] writes, with its verdict.
    fn bits(stable: bool, c: &BlockCovariance) -> (bool, Vec<u64>, u64, u64, Option<[u64; 5]>) {
        (
            stable,
            c.p_vv.iter().map(|v| v.to_bits()).collect(),
            c.a_w_var.to_bits(),
            c.residual.to_bits(),
            c.characteristic.map(|p| p.map(f64::to_bits)),
        )
    }

    /// A random quarter car `(A, b_v)` with kinematic rows (row-major A;
    /// its body-acceleration row is A's third), with a negative damper
    /// (unstable) when `unstable`.
    fn quarter(u: &mut impl FnMut() -> f64, unstable: bool) -> ([f64; 16], [f64; 4]) {
        let log = |u: &mut dyn FnMut() -> f64, lo: f64, hi: f64| lo * (hi / lo).powf(u());
        let (m1, m2) = (log(u, 100.0, 800.0), log(u, 10.0, 100.0));
        let (k1, k2) = (log(u, 3e3, 8e4), log(u, 5e4, 5e5));
        let c = log(u, 50.0, 5e4) * if unstable { -1.0 } else { 1.0 };
        let (sky, c2) = (log(u, 1.0, 8e3), log(u, 1.0, 800.0));
        let a = [
            0.0,
            0.0,
            1.0,
            -1.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            -k1 / m1,
            0.0,
            -(c + sky) / m1,
            c / m1, //
            k1 / m2,
            -k2 / m2,
            c / m2,
            -(c + c2) / m2,
        ];
        (a, [0.0, -1.0, 0.0, c2 / m2])
    }

    /// [`solve_blocks_pair`] writes what [`solve_blocks`] writes for each of
    /// its two vehicles, bit for bit, verdicts included: stable pairs on
    /// fitted and cascade roads with and without Wk (the cascades side by
    /// side), and pairs with an unstable car (one after the other).
    #[test]
    fn a_pair_is_two_single_solves_bit_for_bit() {
        let mut rng = StdRng::seed_from_u64(15);
        let mut u = move || rng.random::<f64>();
        let road = |waviness: f64, cutoff: f64| RandomRoad {
            gq_n0: 256e-6,
            waviness,
            speed: 30.0,
            cutoff,
            fit: FilterFit::default(),
        };
        let wk = wk_filter();
        let mut paired = 0;
        for r in [road(2.1, 0.0), road(2.5, 0.01), road(2.0, 0.0)] {
            for weighting in [Some(&wk), None] {
                let env = Environment::new(&r.shaping_filter(), weighting).unwrap();
                let (mut ws, mut pair_ws) = (Workspace::default(), Workspace::default());
                for i in 0..200 {
                    let (a0, b0) = quarter(&mut u, i % 7 == 3);
                    let (a1, b1) = quarter(&mut u, i % 11 == 5);
                    let (mut want0, mut want1) = Default::default();
                    let s0 = solve_blocks(&env, &a0, &b0, &a0[8..12], &mut ws, &mut want0);
                    let s1 = solve_blocks(&env, &a1, &b1, &a1[8..12], &mut ws, &mut want1);
                    let (mut got0, mut got1) = Default::default();
                    let [g0, g1] = solve_blocks_pair(
                        &env,
                        [(&a0, &b0, &a0[8..12]), (&a1, &b1, &a1[8..12])],
                        &mut pair_ws,
                        [&mut got0, &mut got1],
                    );
                    if !(s0 && s1) {
                        assert_eq!((g0, g1), (s0, s1), "verdicts, pair {i}");
                        continue;
                    }
                    paired += 1;
                    assert_eq!(bits(g0, &got0), bits(s0, &want0), "first of pair {i}");
                    assert_eq!(bits(g1, &got1), bits(s1, &want1), "second of pair {i}");
                }
            }
        }
        assert!(paired > 800, "{paired} stable pairs");
    }
}
