//! Which route evaluates a design point: the fast structured kernel where
//! its cheap checks pass, else the closed form or the general certified
//! solve, cross-checked; the multi-wheel models by their dense route.

use super::{Design, RoadSpec};
use crate::model::{Rule, Structure, Vehicle, VehicleSystem};
use crate::response::{
    harmonic_response, random_response, EvalOptions, Evaluation, Evaluator, Outputs, ACCURACY,
};
use crate::weighting::wk_filter;

/// Largest stiffness ratio ([`stiffness_ratio`]) at which the fast kernel's
/// result is written without a second route. Its rounding error grows like
/// ε·ρ² (measured: 2e-7 relative in the mean power at ρ ≈ 7.5e4, none
/// visible at ρ ≤ 1e3), so at 1e3 it stays below 1e-9.
pub const MAX_FAST_STIFFNESS_RATIO: f64 = 1e3;

/// The cheap accuracy check of the fast kernel: the spread of the
/// eigenvalue scales of A, `max(|c1|, |c2|^½, |c3|^⅓) / |c4|^¼` for
/// `det(sI − A) = s⁴ + c1 s³ + c2 s² + c3 s + c4` (about 3 for the paper's
/// car; huge when the suspension is nearly locked, R → 0, or the body is,
/// c_sky → ∞). Infinite for a matrix without the quarter car's pattern.
pub fn stiffness_ratio(system: &crate::model::VehicleSystem) -> f64 {
    match crate::covariance::kinematic::KinematicQuarter::from_row_major(&system.a) {
        Some(q) => {
            let [_, c1, c2, c3, c4] = q.characteristic_polynomial();
            let scale = c1.abs().max(c2.abs().sqrt()).max(c3.abs().cbrt());
            let ratio = scale / c4.abs().powf(0.25);
            if ratio.is_nan() {
                f64::INFINITY
            } else {
                ratio
            }
        }
        None => f64::INFINITY,
    }
}

/// `stiffness_ratio <= MAX_FAST_STIFFNESS_RATIO` without roots, from the
/// characteristic polynomial the kernel computed: `|c1|⁴, c2², |c3|^{4/3}`
/// against `T⁴ |c4|` (a few multiplications per point, the only cost the
/// check adds to the common regime).
fn within_fast_range(characteristic: [f64; 5]) -> bool {
    let [_, c1, c2, c3, c4] = characteristic;
    let t2 = MAX_FAST_STIFFNESS_RATIO * MAX_FAST_STIFFNESS_RATIO;
    let bound = t2 * t2 * c4.abs();
    let c1sq = c1 * c1;
    // |c3|^{4/3} <= bound  <=>  c3⁴ <= bound³.
    let c3sq = c3 * c3;
    c1sq * c1sq <= bound && c2 * c2 <= bound && c3sq * c3sq <= bound * bound * bound
}

/// Whether `e` is a stable result with every output it should have: all
/// finite, `a_w_rms` included when Wk is on.
fn complete(e: &Evaluation, options: EvalOptions) -> bool {
    match e {
        // Every value is admissible already (`Outputs::from_values` checks
        // it); what remains is that a requested Wk RMS was computed.
        Evaluation::Stable(o) => {
            !options.weighted_acceleration
                // The value first: the rule is read only where a value is
                // not finite (this runs on every weighted point).
                || o.columns()
                    .iter()
                    .zip(o.provisional_values())
                    .all(|(c, v)| v.is_finite() || !matches!(c.rule, Rule::WeightedRms))
        }
        _ => true,
    }
}

/// Whether two results agree to [`ACCURACY`] in every output (relative to
/// the larger magnitude; NaN where both are NaN).
fn agree(a: &Outputs, b: &Outputs) -> bool {
    a.values().iter().zip(b.values()).all(|(x, y)| {
        x == y || (x.is_nan() && y.is_nan()) || (x - y).abs() <= ACCURACY * x.abs().max(y.abs())
    })
}

impl Design {
    /// The multi-wheel route (half-4dof, full-7dof): the general dense
    /// solve of the vehicle with its multi-wheel road, or the harmonic
    /// steady state, with `ev`'s options, system buffer and kept road
    /// realisations. None for the other models.
    fn evaluate_wheels(&self, ev: &mut Evaluator) -> Option<Evaluation> {
        let wheels = self.vehicle.wheels()?;
        self.vehicle
            .state_space_into(&self.actuator, ev.system_mut());
        let weighted = ev.options().weighted_acceleration;
        Some(match self.road {
            RoadSpec::Harmonic(h) => crate::model::wheels::harmonic_response(
                &self.vehicle,
                &wheels,
                ev.system(),
                &h,
                weighted,
            ),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                ev.wheels_random_response(&wheels, &road, self.vehicle.columns())
            }
        })
    }

    /// Evaluates the point: stationary random-road statistics or the
    /// harmonic steady state (the design is valid by construction).
    pub fn evaluate(&self) -> Evaluation {
        self.evaluate_with(&mut Evaluator::new())
    }

    /// [`Design::evaluate`] with a reusable per-thread [`Evaluator`]: the
    /// structured covariance kernel, allocation-free once warm.
    pub fn evaluate_with(&self, ev: &mut Evaluator) -> Evaluation {
        if let Some(e) = self.evaluate_wheels(ev) {
            return e;
        }
        self.vehicle
            .state_space_into(&self.actuator, ev.system_mut());
        let columns = self.vehicle.columns();
        match self.road {
            RoadSpec::Harmonic(h) => ev.harmonic_response(&h, &self.vehicle),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                if self.vehicle.structure() == Structure::General {
                    let wk = ev.options().weighted_acceleration.then(wk_filter);
                    return random_response(ev.system(), columns, &road, wk.as_ref());
                }
                let fast = ev.random_response(&road, columns);
                let characteristic = ev.characteristic_polynomial();
                self.checked_fast(fast, characteristic, ev.system(), ev.options())
            }
        }
    }

    /// [`Design::evaluate_with`] of two designs, with the same results bit
    /// for bit: two quarter cars on one random road that is fitted or with
    /// Wk ([`Design::pairs_with`]) go through
    /// [`Evaluator::random_response_pair`] (their road-filter cascades and
    /// Wk block rows side by side), any other pair one after the other.
    pub fn evaluate_pair_with(pair: [&Design; 2], ev: &mut Evaluator) -> [Evaluation; 2] {
        let [first, second] = pair;
        let road = first
            .road
            .random_road()
            .filter(|_| first.pairs_with(second, ev.options()));
        let Some(road) = road else {
            return [first.evaluate_with(ev), second.evaluate_with(ev)];
        };
        first
            .vehicle
            .state_space_into(&first.actuator, ev.system_mut());
        second
            .vehicle
            .state_space_into(&second.actuator, ev.pair_system_mut());
        let [a, b] = ev.random_response_pair(&road, first.vehicle.columns());
        let options = ev.options();
        [
            first.checked_fast(a, ev.characteristic_polynomial(), ev.system(), options),
            second.checked_fast(
                b,
                ev.pair_characteristic_polynomial(),
                ev.pair_system(),
                options,
            ),
        ]
    }

    /// Whether designs of this one's kind are evaluated side by side by
    /// [`Design::evaluate_pair_with`] under `options`: a quarter car (the
    /// structured kernel's model) on a random road that is fitted (w ≠ 2:
    /// the road-filter cascade is a chain to overlap) or with Wk (its block
    /// rows are one). A rational (w = 2) road's filter has a state or two,
    /// and without Wk pairing would only add work (3.5 % of a white point).
    pub fn takes_pairs(&self, options: EvalOptions) -> bool {
        let weighted = options.weighted_acceleration;
        matches!(self.vehicle, Vehicle::Quarter(_))
            && matches!(self.road, RoadSpec::Random { waviness, .. } if waviness != 2.0 || weighted)
    }

    /// Whether [`Design::evaluate_pair_with`] evaluates `self` and `other`
    /// side by side under `options`: both [`Design::takes_pairs`], on the
    /// same road.
    pub fn pairs_with(&self, other: &Design, options: EvalOptions) -> bool {
        self.takes_pairs(options) && other.takes_pairs(options) && self.road == other.road
    }

    /// The fast kernel's result `fast` for this design if its checks pass
    /// (`characteristic` and `system` are the kernel's), else the
    /// cross-checked one ([`Design::cross_checked`]).
    #[inline(always)]
    fn checked_fast(
        &self,
        fast: Evaluation,
        characteristic: Option<[f64; 5]>,
        system: &VehicleSystem,
        options: EvalOptions,
    ) -> Evaluation {
        // A damped quarter car is stable: an `Unstable` verdict for
        // one is the stability test's tolerance, not the physics.
        let plausible = !matches!(fast, Evaluation::Unstable) || !self.is_damped();
        // The kernel's own residual check.
        let accurate = !matches!(fast, Evaluation::IllConditioned(_));
        if characteristic.is_some_and(within_fast_range)
            && complete(&fast, options)
            && plausible
            && accurate
        {
            return fast;
        }
        self.cross_checked(fast, options, stiffness_ratio(system))
    }

    /// Where the fast kernel's accuracy check fails: the accurate route
    /// ([`Design::evaluate_accurate`]) must give a stable result that agrees
    /// with the fast one to [`ACCURACY`] in every output; otherwise neither
    /// is trusted and the point is ill-conditioned (stable when any damping
    /// acts, as a passive quarter car with damping always is).
    /// `ratio` is the fast system's [`stiffness_ratio`], for the message.
    fn cross_checked(&self, mut fast: Evaluation, options: EvalOptions, ratio: f64) -> Evaluation {
        // Compared column by column below: complete it first.
        fast.finish();
        if let Some(limit) = self.closed_form(options) {
            return limit;
        }
        // The accurate route confirms a fast result; it cannot stand in for
        // an unstable or withheld one, so it is not run for those.
        if let Evaluation::Stable(f) = &fast {
            let accurate = self.evaluate_accurate(options);
            if let Evaluation::Stable(a) = &accurate {
                if complete(&accurate, options) && agree(a, f) {
                    return accurate;
                }
            }
        }
        if !self.is_damped() {
            return fast;
        }
        Evaluation::IllConditioned(format!(
            "no route reached relative accuracy {ACCURACY:e} (stiffness ratio {ratio:.3e})"
        ))
    }

    /// The quarter car's closed-form route on a white road
    /// ([`crate::response::closed_form`]): exact in cancellation-free
    /// parameter groups, so accurate however nearly locked the suspension
    /// or the body is; None where it does not apply or its error estimate
    /// exceeds the tolerance.
    fn closed_form(&self, options: EvalOptions) -> Option<Evaluation> {
        let (Vehicle::Quarter(car), Some(road)) = (&self.vehicle, self.road.random_road()) else {
            return None;
        };
        crate::response::closed_form::white_road_outputs(
            car,
            &self.actuator,
            &road,
            options.weighted_acceleration,
        )
    }

    /// Whether damping acts on every mode: the model is then
    /// asymptotically stable.
    fn is_damped(&self) -> bool {
        self.vehicle.is_damped(&self.actuator)
    }

    /// The same outputs by the general route (one dense faer Lyapunov solve
    /// of the whole augmented system): the reference for the fast kernel.
    pub fn evaluate_reference(&self) -> Evaluation {
        let mut dense = Evaluator::dense_reference(EvalOptions::default());
        if let Some(e) = self.evaluate_wheels(&mut dense) {
            return e;
        }
        let system = self.vehicle.state_space(&self.actuator);
        let wk = wk_filter();
        match self.road {
            RoadSpec::Harmonic(h) => harmonic_response(&self.vehicle, &system, &h, Some(&wk)),
            RoadSpec::Random { .. } => {
                let road = self.road.random_road().expect("random road");
                random_response(&system, self.vehicle.columns(), &road, Some(&wk))
            }
        }
    }

    /// The accurate route for random roads: the general dense Lyapunov solve
    /// (with its certificate) in the relative-velocity states of
    /// [`crate::model::quarter::QuarterCar::relative_state_space_into`]. Used where the fast
    /// kernel's accuracy check fails (extreme damping); harmonic roads are
    /// solved directly and need no second route.
    pub fn evaluate_accurate(&self, options: EvalOptions) -> Evaluation {
        if let Some(e) = self.evaluate_wheels(&mut Evaluator::with_options(options)) {
            return e;
        }
        let mut system = crate::model::VehicleSystem::default();
        match &self.vehicle {
            Vehicle::Quarter(q) => q.relative_state_space_into(&self.actuator, &mut system),
            other => other.state_space_into(&self.actuator, &mut system),
        }
        let wk = options.weighted_acceleration.then(wk_filter);
        match self.road.random_road() {
            Some(road) => random_response(&system, self.vehicle.columns(), &road, wk.as_ref()),
            None => self.evaluate_with(&mut Evaluator::with_options(options)),
        }
    }
}
