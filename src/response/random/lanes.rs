//! Four quarter cars on one road at once: the [`Evaluator`]'s lane path,
//! whose results are its one-at-a-time path's bit for bit (see
//! [`crate::lanes`]).

use super::{refusal, settled, Evaluation, Evaluator};
use crate::covariance::structured::{solve_blocks, solve_blocks_lanes, BlockCovariance, Workspace};
use crate::lanes::LANES;
use crate::model::{OutputSet, VehicleSystem};
use crate::road::RandomRoad;

/// Each lane's vehicle system, work arrays and covariance blocks.
#[derive(Debug, Default)]
pub(super) struct LaneBuffers {
    systems: [VehicleSystem; LANES],
    ws: [Workspace; LANES],
    cov: [BlockCovariance; LANES],
}

impl Evaluator {
    /// The vehicle system buffer of lane `lane` (< [`LANES`]) that the next
    /// [`Evaluator::random_response_lanes`] uses.
    pub fn lane_system_mut(&mut self, lane: usize) -> &mut VehicleSystem {
        &mut self.lanes.systems[lane]
    }

    /// The vehicle system buffer of lane `lane`.
    pub fn lane_system(&self, lane: usize) -> &VehicleSystem {
        &self.lanes.systems[lane]
    }

    /// [`Evaluator::characteristic_polynomial`] of lane `lane` after
    /// [`Evaluator::random_response_lanes`].
    pub fn lane_characteristic_polynomial(&self, lane: usize) -> Option<[f64; 5]> {
        self.lanes.cov[lane].characteristic
    }

    /// [`Evaluator::random_response`] of the four vehicles in the lane
    /// systems ([`Evaluator::lane_system_mut`]) on one road: lane `l`'s
    /// result is the bits `random_response` gives for that vehicle alone.
    pub fn random_response_lanes(
        &mut self,
        road: &RandomRoad,
        columns: OutputSet,
    ) -> [Evaluation; LANES] {
        for cov in &mut self.lanes.cov {
            cov.characteristic = None;
        }
        let slot = match self.environment(road) {
            Ok(slot) => slot,
            Err(refused) => return std::array::from_fn(|_| refused.clone()),
        };
        let (_, _, env, deficit) = &self.envs[slot];
        let LaneBuffers { systems, ws, cov } = &mut self.lanes;
        let refused: [Option<Evaluation>; LANES] = std::array::from_fn(|l| refusal(&systems[l]));
        let stable = if refused.iter().all(Option::is_none) {
            solve_blocks_lanes(
                env,
                std::array::from_fn(|l| &systems[l].a[..]),
                std::array::from_fn(|l| &systems[l].b[..]),
                std::array::from_fn(|l| systems[l].state_signal(0)),
                ws,
                cov,
            )
        } else {
            std::array::from_fn(|l| {
                let sys = &systems[l];
                refused[l].is_none()
                    && solve_blocks(
                        env,
                        &sys.a,
                        &sys.b,
                        sys.state_signal(0),
                        &mut ws[l],
                        &mut cov[l],
                    )
            })
        };
        let mut refused = refused;
        std::array::from_fn(|l| {
            refused[l].take().unwrap_or_else(|| {
                settled(
                    stable[l],
                    &systems[l],
                    &cov[l],
                    columns,
                    *deficit,
                    self.liftoff,
                )
            })
        })
    }
}
