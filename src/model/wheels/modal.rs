//! The structured route of the multi-wheel models on a random road.
//!
//! **Left/right symmetry.** The full car's parameters are per axle, so
//! its dynamics are mirror-symmetric about the centre line (the seat
//! point only reads the response). In the coordinates
//! `x_l = x_s + x_a`, `x_r = x_s − x_a` of every left/right pair of
//! states, with heave and pitch symmetric and roll antisymmetric, A
//! splits into a symmetric block (heave, pitch and the axles' in-phase
//! motion, 8 states) and an antisymmetric one (roll and the axles'
//! out-of-phase motion, 7 states); the anti-roll bars act in the second
//! only. The road splits alike: `(y_l + y_r)/2` and `(y_l − y_r)/2` of
//! two independent tracks are independent tracks with half the spectrum
//! (amplitude `1/√2`), and identical tracks have no antisymmetric part.
//! Each block is therefore a half car on its own road, with its own
//! wheelbase delay, and the two are uncorrelated: the full car's
//! covariance is the sum of the blocks' mapped back, and the Wk variance
//! of the seat the sum of theirs. The warp invariant lives in the
//! antisymmetric block only (it is eliminated there). The half car is one
//! block of its own.
//!
//! **Per block** the road (its filters and Padé blocks) is fixed; the
//! kernel of [`crate::covariance::coupled`] solves the coupled blocks per
//! design point with everything design-independent precomputed per road
//! ([`ModalRoute`] keeps it per thread). The general dense route
//! ([`super::DenseRoute`]) stays the reference and takes over where this
//! one does not apply: a road realisation that is not block lower
//! triangular, or a block whose solve fails its checks. A road fit's
//! low-frequency deficit enters as the dense route adds it: the
//! quasi-static response to a constant velocity per process.

use super::{fit_deficit, realise_track, track, unit_track, Kept, Wheels};
use crate::covariance::coupled::{solve_block, BlockSolution, BlockSystem, CoupledWork, FixedRoad};
use crate::model::{OutputSet, VehicleSystem};
use crate::response::{evaluate_columns, Covariance, Distribution, Evaluation, Moments};
use crate::road::RandomRoad;
use crate::weighting::wk_filter;
use std::f64::consts::FRAC_1_SQRT_2;

/// One coordinate of a block: full state `first` and, for a left/right
/// pair, `second` with the block's sign.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Coord {
    first: usize,
    second: Option<usize>,
}

impl Coord {
    fn single(i: usize) -> Coord {
        Coord {
            first: i,
            second: None,
        }
    }

    fn pair(l: usize, r: usize) -> Coord {
        Coord {
            first: l,
            second: Some(r),
        }
    }

    /// `(state, sign)` of each full state in the coordinate.
    fn states(self, sign: f64) -> impl Iterator<Item = (usize, f64)> {
        std::iter::once((self.first, 1.0)).chain(self.second.map(|r| (r, sign)))
    }

    /// Number of full states in it.
    fn size(self) -> f64 {
        if self.second.is_some() {
            2.0
        } else {
            1.0
        }
    }
}

/// One block: its coordinates over the full states, its sign, its
/// wheel inputs, the warp invariant and its fixed road.
#[derive(Debug, Clone)]
struct Block {
    coords: Vec<Coord>,
    sign: f64,
    inputs: [Coord; 2],
    /// The warp invariant over the block's coordinates and the coordinate
    /// it eliminates.
    warp: Option<(Vec<f64>, usize)>,
    road: FixedRoad,
}

/// The symmetric and antisymmetric coordinates of a model with wheels
/// `wheels` (states as in [`super::super::corners`]).
fn coordinates(wheels: &Wheels) -> (Vec<Coord>, Option<Vec<Coord>>, [Coord; 2]) {
    if !wheels.full {
        // zs (2), zt (2), heave, pitch, vw (2): one block, as it is.
        return (
            (0..8).map(Coord::single).collect(),
            None,
            [Coord::single(0), Coord::single(1)],
        );
    }
    // zs (0..4), zt (4..8), heave 8, pitch 9, roll 10, vw (11..15).
    let pairs = |start: usize| {
        [
            Coord::pair(start, start + 1),
            Coord::pair(start + 2, start + 3),
        ]
    };
    let mut sym = Vec::new();
    let mut anti = Vec::new();
    for start in [0, 4] {
        sym.extend(pairs(start));
        anti.extend(pairs(start));
    }
    sym.extend([Coord::single(8), Coord::single(9)]);
    anti.push(Coord::single(10));
    sym.extend(pairs(11));
    anti.extend(pairs(11));
    (sym, Some(anti), [Coord::pair(0, 1), Coord::pair(2, 3)])
}

/// The blocks of `wheels` on `road`, or None where this route does not
/// apply (see the module docs).
fn blocks(wheels: &Wheels, road: &RandomRoad, weighted: bool) -> Option<Vec<Block>> {
    let deficit = fit_deficit(road);
    let wk = weighted.then(wk_filter);
    let t = track(road);
    let (sym, anti, inputs) = coordinates(wheels);
    let half = Wheels {
        full: false,
        warp: None,
        ..*wheels
    };
    let identical = wheels.road.tracks == super::super::axles::Tracks::Identical;
    let scale = if wheels.full && !identical {
        FRAC_1_SQRT_2
    } else {
        1.0
    };
    let block = |coords: Vec<Coord>, sign: f64, half: Wheels, warp: Option<(Vec<f64>, usize)>| {
        let scaled = |track: &super::Track| {
            let mut r = realise_track(&half, track, road.speed, true);
            r.g *= faer::Scale(scale);
            r.du *= faer::Scale(scale);
            r
        };
        let r = scaled(&t);
        let mut fixed = FixedRoad::new(
            r.a.as_ref(),
            r.g.as_ref(),
            r.cu.as_ref(),
            r.du.as_ref(),
            r.warp.as_deref(),
            wk.as_ref(),
        )
        .ok()?;
        if deficit != 0.0 {
            // The quasi-static term, as the dense route adds it.
            let q = scaled(&unit_track());
            fixed = fixed.with_quasi_static(
                deficit,
                q.a.as_ref(),
                q.g.as_ref(),
                q.cu.as_ref(),
                q.du.as_ref(),
                q.warp.as_deref(),
            );
        }
        Some(Block {
            coords,
            sign,
            inputs,
            warp,
            road: fixed,
        })
    };
    let mut out = vec![block(sym, 1.0, half, None)?];
    if let (Some(anti), false) = (anti, identical) {
        let w = wheels.warp.expect("a full car has a warp vector");
        // The warp over the pairs' out-of-phase parts, on both deflections.
        let g: Vec<f64> = anti
            .iter()
            .map(|c| match c.second {
                Some(r) if c.first < 8 => {
                    let (l, r) = (c.first % 4, r % 4);
                    w[l] - w[r]
                }
                _ => 0.0,
            })
            .collect();
        // Eliminate the front tire deflection (full state 4), as the dense
        // route does.
        let k = anti.iter().position(|c| c.first == 4).expect("zt_f");
        let half_warp = Wheels {
            warp: Some([w[0] - w[1], w[2] - w[3], 0.0, 0.0]),
            ..half
        };
        out.push(block(anti, -1.0, half_warp, Some((g, k)))?);
    }
    Some(out)
}

/// Per-point arrays of one block.
#[derive(Debug, Default)]
struct BlockArrays {
    a: Vec<f64>,
    b: Vec<f64>,
    accel: Vec<f64>,
    /// `A E` and `B E_u` of the projection.
    ae: Vec<f64>,
    bu: Vec<f64>,
}

impl BlockArrays {
    /// Projects `sys` onto `block`'s coordinates (see the module docs):
    /// `A_b = W Eᵀ A E` with `E` the coordinates' columns (±1 entries) and
    /// `W` the averaging weights, by columns first (`A E`), then rows.
    fn project(&mut self, block: &Block, sys: &VehicleSystem) {
        let (nb, nf, m) = (block.coords.len(), sys.order(), sys.inputs);
        let s = block.sign;
        let combine = |c: Coord, at: &dyn Fn(usize) -> f64| match c.second {
            Some(r) => at(c.first) + s * at(r),
            None => at(c.first),
        };
        // A E (nf × nb) and B E_u (nf × 2), row-major.
        self.ae.clear();
        self.bu.clear();
        for i in 0..nf {
            let row = &sys.a[i * nf..(i + 1) * nf];
            for &j in &block.coords {
                self.ae.push(combine(j, &|l| row[l]));
            }
            let brow = &sys.b[i * m..(i + 1) * m];
            for &u in &block.inputs {
                self.bu.push(combine(u, &|c| brow[c]));
            }
        }
        self.a.clear();
        self.b.clear();
        self.accel.clear();
        let accel = sys.state_signal(0);
        for &k in &block.coords {
            let w = 1.0 / k.size();
            for j in 0..nb {
                self.a.push(w * combine(k, &|i| self.ae[i * nb + j]));
            }
            for u in 0..2 {
                self.b.push(w * combine(k, &|i| self.bu[i * 2 + u]));
            }
            self.accel.push(combine(k, &|i| accel[i]));
        }
    }
}

/// The structured route's per-thread state (see the module docs).
#[derive(Debug, Default)]
pub struct ModalRoute {
    /// The blocks per key; None where the route does not apply.
    prepared: Kept<Option<Vec<Block>>>,
    ws: CoupledWork,
    arrays: BlockArrays,
    solution: BlockSolution,
    /// Each block's state covariance, row-major.
    block_p: Vec<Vec<f64>>,
}

impl ModalRoute {
    /// Stationary random-road outputs of a multi-wheel model by the
    /// structured route, or None where it does not apply (the caller takes
    /// the dense route). The caller has refused the roads neither route
    /// can evaluate (warp and delay refusals).
    pub fn random_response(
        &mut self,
        wheels: &Wheels,
        sys: &VehicleSystem,
        columns: OutputSet,
        road: &RandomRoad,
        weighted: bool,
    ) -> Option<Evaluation> {
        // The power moments come from the actuators' signals: a model
        // whose forms are not theirs takes the dense route.
        if !sys.has_actuator_forms() {
            return None;
        }
        let blocks = self
            .prepared
            .get_or_make(wheels, sys, road, weighted, || {
                blocks(wheels, road, weighted)
            })
            .as_ref()?;
        let mut a_w_var = 0.0;
        self.block_p.resize_with(blocks.len(), Vec::new);
        for (block, pb) in blocks.iter().zip(&mut self.block_p) {
            self.arrays.project(block, sys);
            let system = BlockSystem {
                a: &self.arrays.a,
                b: &self.arrays.b,
                accel: &self.arrays.accel,
                warp: block.warp.as_ref().map(|(g, k)| (g.as_slice(), *k)),
            };
            solve_block(&block.road, &system, &mut self.ws, &mut self.solution).ok()?;
            a_w_var += self.solution.a_w_var;
            pb.clear();
            pb.extend_from_slice(&self.solution.p);
        }
        let a_w_rms = if a_w_var.is_nan() {
            f64::NAN
        } else {
            a_w_var.max(0.0).sqrt()
        };
        let moments = WheelMoments {
            blocks,
            block_p: &self.block_p,
            dim: sys.order(),
            stride: sys.extended(),
            a_w_rms,
            forms: actuator_forms(sys, blocks, &self.block_p),
        };
        Some(evaluate_columns(sys, columns, &moments))
    }
}

/// `P += E P_b Eᵀ` for the block's coordinates `E` (n full states):
/// entry (i, l) gains `σ_i σ_l P_b[k(i)][k(l)]` where full state i is in
/// coordinate k(i) with sign σ_i.
fn add_mapped(block: &Block, pb: &[f64], p: &mut [f64], n: usize) {
    const MAX_STATES: usize = 16;
    let nb = block.coords.len();
    let mut slot = [(usize::MAX, 0.0); MAX_STATES];
    for (k, c) in block.coords.iter().enumerate() {
        for (i, si) in c.states(block.sign) {
            slot[i] = (k, si);
        }
    }
    for (i, &(ki, si)) in slot.iter().enumerate().take(n) {
        if ki == usize::MAX {
            continue;
        }
        let row = &pb[ki * nb..(ki + 1) * nb];
        let out = &mut p[i * n..(i + 1) * n];
        for (o, &(kl, sl)) in out.iter_mut().zip(&slot[..n]) {
            if kl != usize::MAX {
                *o += si * sl * row[kl];
            }
        }
    }
}

/// Most actuators of a multi-wheel model.
const MAX_ACTUATORS: usize = 4;

/// Most coordinates of a block.
const MAX_BLOCK: usize = 16;

/// The moments of a multi-wheel model from its blocks' covariances: a
/// signal's variance is the sum of its projections' quadratic forms (the
/// blocks are uncorrelated), the power forms come from the covariance of
/// the actuators' force and stroke signals ([`actuator_forms`]).
struct WheelMoments<'a> {
    blocks: &'a [Block],
    block_p: &'a [Vec<f64>],
    /// The model's states and the length of `ξ` its forms are laid out over.
    dim: usize,
    stride: usize,
    a_w_rms: f64,
    /// Every power form's mean and mean square.
    forms: [(f64, f64); MAX_ACTUATORS + 1],
}

/// The row `row` (over the full states) on `block`'s coordinates: entry
/// k is `row·E_k`.
fn project_row(block: &Block, row: &[f64]) -> [f64; MAX_BLOCK] {
    let mut out = [0.0; MAX_BLOCK];
    for (o, c) in out.iter_mut().zip(&block.coords) {
        *o = match c.second {
            Some(r) => row[c.first] + block.sign * row[r],
            None => row[c.first],
        };
    }
    out
}

/// `x P yᵀ` for the nb×nb row-major `p`.
fn bilinear(x: &[f64], p: &[f64], y: &[f64]) -> f64 {
    let nb = x.len();
    let mut acc = 0.0;
    for (i, xi) in x.iter().enumerate() {
        if *xi != 0.0 {
            let s: f64 = p[i * nb..(i + 1) * nb]
                .iter()
                .zip(y)
                .map(|(a, b)| a * b)
                .sum();
            acc += xi * s;
        }
    }
    acc
}

impl Moments for WheelMoments<'_> {
    fn rms(&self, row: &[f64]) -> f64 {
        let var: f64 = self
            .blocks
            .iter()
            .zip(self.block_p)
            .map(|(b, p)| {
                let x = project_row(b, row);
                let x = &x[..b.coords.len()];
                bilinear(x, p, x)
            })
            .sum();
        var.max(0.0).sqrt()
    }

    /// A form read whole (the outputs read the model's forms through
    /// [`Moments::form`]): from the full covariance, mapped back.
    fn power(&self, q: &[f64]) -> (f64, f64) {
        let n = self.dim;
        let mut p = [0.0; MAX_BLOCK * MAX_BLOCK];
        for (b, pb) in self.blocks.iter().zip(self.block_p) {
            add_mapped(b, pb, &mut p[..n * n], n);
        }
        let full = Covariance {
            p: &p[..n * n],
            dim: n,
            stride: self.stride,
            a_w_rms: self.a_w_rms,
        };
        full.power(q)
    }

    fn form(&self, _sys: &VehicleSystem, k: usize) -> (f64, f64) {
        self.forms[k]
    }

    fn weighted_rms(&self) -> f64 {
        self.a_w_rms
    }

    fn distribution(&self) -> Distribution {
        Distribution::Gaussian
    }
}

/// Mean and mean square of the power forms of `sys` (state covariance
/// `p`): form `1 + c` is actuator c's `p_c = −F_c ż_c − ℓ_c F_c²`
/// (`ℓ_c` its coil loss), form 0 their total, as `corners::build` writes
/// them. For Gaussian states `E[p_c] = −S_Fż − ℓ S_FF` and
/// `E[p_c p_d] = E[p_c] E[p_d] + 2 tr(M_c S_cd M_d S_dc)`, with `S` the
/// covariance of the forces and stroke velocities and
/// `M_c = [[−ℓ_c, −½], [−½, 0]]` the form over `(F_c, ż_c)`: the same
/// moments as the forms' `tr(QP)` and `(tr QP)² + 2 tr(QPQP)` from 2na
/// signals instead of n³ products per form.
fn actuator_forms(
    sys: &VehicleSystem,
    blocks: &[Block],
    block_p: &[Vec<f64>],
) -> [(f64, f64); MAX_ACTUATORS + 1] {
    let na = sys.actuators.len();
    debug_assert!(na <= MAX_ACTUATORS && sys.power_count() == na + 1);
    // Rows 2c, 2c+1: actuator c's force and stroke velocity; S = Σ_b W_b P_b W_bᵀ.
    let row = |r: usize| {
        let a = &sys.actuators[r / 2];
        sys.state_signal(if r.is_multiple_of(2) {
            a.force
        } else {
            a.stroke_velocity
        })
    };
    let mut s = [[0.0; 2 * MAX_ACTUATORS]; 2 * MAX_ACTUATORS];
    for (b, p) in blocks.iter().zip(block_p) {
        let nb = b.coords.len();
        let mut w = [[0.0; MAX_BLOCK]; 2 * MAX_ACTUATORS];
        for (r, wr) in w.iter_mut().enumerate().take(2 * na) {
            *wr = project_row(b, row(r));
        }
        #[allow(clippy::needless_range_loop)] // s[r][c] and s[c][r] at once
        for r in 0..2 * na {
            for c in r..2 * na {
                let v = bilinear(&w[r][..nb], p, &w[c][..nb]);
                s[r][c] += v;
                if c != r {
                    s[c][r] += v;
                }
            }
        }
    }
    let m = |c: usize| {
        let l = sys.actuators[c].coil_loss;
        [[-l, -0.5], [-0.5, 0.0]]
    };
    let block = |c: usize, d: usize| {
        [
            [s[2 * c][2 * d], s[2 * c][2 * d + 1]],
            [s[2 * c + 1][2 * d], s[2 * c + 1][2 * d + 1]],
        ]
    };
    // tr(M_c S_cd M_d S_cdᵀ).
    let coupling = |c: usize, d: usize| {
        let (mc, md, b) = (m(c), m(d), block(c, d));
        let mut t = 0.0;
        for i in 0..2 {
            for j in 0..2 {
                for k in 0..2 {
                    for l in 0..2 {
                        t += mc[i][j] * b[j][k] * md[k][l] * b[i][l];
                    }
                }
            }
        }
        t
    };
    let mut forms = [(0.0, 0.0); MAX_ACTUATORS + 1];
    let mut mean = [0.0; MAX_ACTUATORS];
    for c in 0..na {
        let b = block(c, c);
        mean[c] = -b[0][1] - sys.actuators[c].coil_loss * b[0][0];
        forms[1 + c] = (mean[c], mean[c] * mean[c] + 2.0 * coupling(c, c));
    }
    let total: f64 = mean[..na].iter().sum();
    let mut cross = 0.0;
    for c in 0..na {
        for d in 0..na {
            cross += coupling(c, d);
        }
    }
    forms[0] = (total, total * total + 2.0 * cross);
    forms
}
