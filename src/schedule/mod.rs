//! Per-frequency-band load-resistance schedules (`regenopt schedule`).
//!
//! For every speed, road and frequency band of the study's `[schedule]`
//! section this module finds the load resistance `R` (optionally with a
//! skyhook gain `c_sky`) that is best for the band's band-limited outputs
//! ([`crate::bandlimited`]) under the schedule's constraints, and then
//! refines the per-band optima of each (speed, road) into one smooth,
//! bounded, rate-limited schedule with a QP.
//!
//! Conventions (README, "Resistance schedules"):
//! - The decision variable is `x = ln R`. A band's feasible set in `x` (at
//!   its `c_sky`) is an interval `[a_b, b_b]`: the bounds, cut by the
//!   constraints (boundaries bracketed by a scan of [`SCAN_POINTS`] values
//!   and refined by Brent root finding to 1e-12 in `x`).
//! - Per-band optimum `x*_b`: argmin's Brent minimiser on the objective
//!   inside the feasible interval (started in the best scanned cell); with
//!   `also = "actuator.skyhook_gain"`, Nelder–Mead over `(ln R, c_sky)` on a
//!   penalised objective first fixes `c_sky*_b`, then the `R` slice at that
//!   `c_sky` is solved exactly as above, so the optimum is feasible by
//!   construction. A per-axle schedule (`variable` one axle's R, `also`
//!   the other's, [`Also::Resistance`]) searches both jointly the same way, then
//!   refines the other axle by its own QP on each band's slice at the
//!   scheduled axle's refined R ([`compute_schedule`]).
//! - Curvature `h_b = φ_b''(x*_b)` by central differences (step
//!   [`CURVATURE_STEP`] in `ln R`) of the normalised objective
//!   `φ_b = ±J_b / |J_b(x*_b)|` (sign so that smaller is better), floored at
//!   `curvature_floor` (at a constrained optimum the objective may be flat
//!   or concave there).
//! - Refinement QP (clarabel), per (speed, road):
//!   `min Σ ½ h_b (x_b − x*_b)² + λ Σ (x_{b+1} − x_b)²` subject to
//!   `a_b ≤ x_b ≤ b_b` and `|x_{b+1} − x_b| ≤ Δ`. Infeasible bands are left
//!   out; two feasible bands separated by `g` infeasible ones are coupled
//!   with `λ/(g+1)` and `Δ (g+1)` (the values a free chain in between would
//!   give).

mod band;
mod compute;
mod qp;
mod report;
mod spec;
mod variables;

pub use self::band::*;
pub use self::compute::*;
pub use self::qp::*;
pub use self::report::*;
pub use self::spec::*;
