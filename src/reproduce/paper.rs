//! The paper's parameters and quoted results, each cited to the section
//! it comes from, and the few values it does not give (marked as
//! assumptions, with where they come from instead).
//!
//! "The paper" is *Energy regeneration from suspension dynamic modes and
//! self-powered actuation* (`../shared/paper.txt`); DESIGN is
//! `../shared/DESIGN.md`.

use crate::actuator::Actuator;
use crate::design::{RoadLevel, RoadSpec};
use crate::model::half2dof::HalfCar2;
use crate::model::quarter::QuarterCar;
use crate::road::FilterFit;

/// Quarter-car sprung mass m1, kg (Sec. II: m = 280 kg; Sec. VI).
pub const M1: f64 = 280.0;
/// Unsprung (tire) mass m2 = m1/10, kg (Sec. II: m_tire = m_vehicle/10).
pub const M2: f64 = M1 / 10.0;
/// Suspension stiffness k1, N/m (Sec. II: k = 16 kN/m).
pub const K1: f64 = 16_000.0;
/// Tire stiffness k2 = 8 k1, N/m (Sec. II: k_tire = 8 k_suspension).
pub const K2: f64 = 8.0 * K1;
/// Damping ratio of the shock absorber, – (Sec. III Eq. 6; Sec. V).
pub const ZETA: f64 = 0.3;
/// The paper's rounded natural frequency ω_n = √(k/m), rad/s (Sec. II, III).
pub const OMEGA_N_QUOTED: f64 = 7.56;
/// Motor constant of the Exlar GSX20-0304, N/A = V s/m (Sec. VI A:
/// "209.6 Volts/m/s").
pub const MOTOR_CONSTANT: f64 = 209.6;
/// The paper's armature resistance for its c_eq, Ω (Sec. VI A: r = 35 Ω).
pub const PAPER_RESISTANCE: f64 = 35.0;
/// The paper's equivalent damping quoted for r = 35 Ω, N s/m (Sec. VI A).
pub const PAPER_C_EQ: f64 = 1270.0;

/// Equivalent viscous damping `c = 2 ζ ω_n m1 = 2 ζ √(k1 m1)`, N s/m
/// (Sec. III Eq. 6 and Sec. V, with ω_n = √(k1/m1) unrounded: 1269.96).
pub fn c_eq() -> f64 {
    2.0 * ZETA * (K1 * M1).sqrt()
}

/// Load resistance that makes the GSX20's `k_a²/R` equal `c`, Ω
/// (c_eq = 1269.96 N s/m needs R = 34.594 Ω; the paper's 35 Ω gives
/// 1255.2 N s/m, not its quoted 1270).
pub fn load_for(c: f64) -> f64 {
    MOTOR_CONSTANT * MOTOR_CONSTANT / c
}

/// A lossless electrical damper of damping `c` (N s/m): the GSX20's k_a,
/// no coil resistance, no skyhook, `R = k_a²/c`.
pub fn lossless_damper(c: f64) -> Actuator {
    Actuator {
        motor_constant: MOTOR_CONSTANT,
        coil_resistance: 0.0,
        load_resistance: load_for(c),
        skyhook_gain: 0.0,
        damping_multiplier: 1.0,
        ..Actuator::default()
    }
}

/// The quarter car of Sec. II and VI (Fig. 1), tire damping ignored.
pub fn quarter_car() -> QuarterCar {
    QuarterCar {
        sprung_mass: M1,
        unsprung_mass: M2,
        suspension_stiffness: K1,
        tire_stiffness: K2,
        tire_damping: 0.0,
        passive_damping: 0.0,
    }
}

/// Body mass M of the Ford Focus, kg (Sec. III).
pub const BODY_MASS: f64 = 1120.0;
/// Pitch inertia I about the CG, kg m² (Sec. III; the paper gives no roll
/// inertia and Sec. II C repeats the pitch model with a = b).
pub const PITCH_INERTIA: f64 = 1720.0;
/// Front and rear suspension stiffness, N/m (Sec. III).
pub const FRONT_STIFFNESS: f64 = 16_000.0;
pub const REAR_STIFFNESS: f64 = 20_000.0;
/// Assumption: CG to front and rear axle, m. The paper gives no a, b;
/// these are DESIGN §4's half-car example (wheelbase 2.64 m).
pub const FRONT_DISTANCE: f64 = 1.056;
pub const REAR_DISTANCE: f64 = 1.584;
/// Assumption: track, m (DESIGN §4's full-car example `front_track`);
/// the roll model has a = b = track/2.
pub const TRACK: f64 = 1.49;
/// Assumption, used only for a sensitivity note: a roll inertia, kg m²
/// (DESIGN §4's full-car example `roll_inertia`).
pub const ROLL_INERTIA_ALT: f64 = 450.0;

/// The 2-DOF half car of Sec. II B (Fig. 2) with Sec. III's values, ends
/// at the front and rear axle.
pub fn pitch_car() -> HalfCar2 {
    HalfCar2 {
        body_mass: BODY_MASS,
        inertia: PITCH_INERTIA,
        front_distance: FRONT_DISTANCE,
        rear_distance: REAR_DISTANCE,
        front_stiffness: FRONT_STIFFNESS,
        rear_stiffness: REAR_STIFFNESS,
        front_passive_damping: 0.0,
        rear_passive_damping: 0.0,
    }
}

/// The roll model of Sec. II C: Fig. 2 with a = b (half the track),
/// k1 = k2 (the front value, the paper's quarter-car k) and c1 = c2; the
/// body mass and the only inertia the paper gives.
pub fn roll_car(inertia: f64) -> HalfCar2 {
    HalfCar2 {
        body_mass: BODY_MASS,
        inertia,
        front_distance: TRACK / 2.0,
        rear_distance: TRACK / 2.0,
        front_stiffness: FRONT_STIFFNESS,
        rear_stiffness: FRONT_STIFFNESS,
        front_passive_damping: 0.0,
        rear_passive_damping: 0.0,
    }
}

/// Harmonic amplitude (zero-to-peak), m: Sec. II "Y = 0.005 m", and
/// Sec. III's 10 mm peak to peak.
pub const AMPLITUDE: f64 = 0.005;
/// Frequency of Table I, Hz (Sec. III).
pub const TABLE1_FREQUENCY: f64 = 20.0;
/// The shaker rig's frequency sweep, Hz (Sec. III: 0.5 Hz to 20 Hz).
pub const SWEEP: [f64; 2] = [0.5, 20.0];

/// Table I, theoretical power per wheel at 20 Hz, W (bounce, pitch, roll).
pub const TABLE1_THEORY: [f64; 3] = [1106.0, 880.5, 974.5];
/// Table I, experimental power per wheel at 20 Hz, W.
pub const TABLE1_EXPERIMENT: [f64; 3] = [984.0, 741.0, 786.0];

/// The smooth highway of Sec. VI E: `S(n) = C_sp n^-N`.
pub const ROAD_C_SP: f64 = 4.8e-7;
pub const ROAD_N: f64 = 2.1;
/// Vehicle speed, m/s (Sec. VI E: "the vehicle speed is 30 m/s").
pub const SPEED: f64 = 30.0;

/// The smooth highway at 30 m/s (default filter fit).
pub fn smooth_highway() -> RoadSpec {
    RoadSpec::Random {
        level: RoadLevel::PowerLaw(ROAD_C_SP),
        waviness: ROAD_N,
        speed: SPEED,
        cutoff: 0.0,
        fit: FilterFit::default(),
    }
}

/// Sec. VI quoted values.
pub const SEC6_REL_VEL_RMS_N1: f64 = 0.1356;
pub const SEC6_A_RMS: [f64; 2] = [0.7715, 1.2893];
pub const SEC6_TIRE_DEFL_RMS: [f64; 2] = [0.0027, 0.0032];
pub const SEC6_POWER_RMS: [f64; 2] = [40.47, 42.39];
/// Sec. VI C: x0 = (m1 + m2)/k2 "= 0.0024 m".
pub const SEC6_STATIC_TIRE_DEFLECTION: f64 = 0.0024;

/// Table II's control parameters n (Sec. VI B–D, Figs. 14–16).
pub const TABLE2_N: [f64; 3] = [0.5, 1.0, 5.0];

/// Sec. IV: the rig's moving mass, kg, and its load resistance, Ω.
pub const RIG_MASS: f64 = 50.0;
pub const RIG_LOAD: f64 = 100.0;
/// Sec. IV B: the rig's sine sweep, Hz.
pub const RIG_SWEEP: [f64; 2] = [1.0, 10.0];
/// Sec. IV C: "The efficiency of this actuator is 80%".
pub const ACTUATOR_EFFICIENCY: f64 = 0.8;
/// Sec. IV: GSX20 maximum velocity 33.33 in/s, m/s.
pub const MAX_VELOCITY: f64 = 33.33 * crate::life::INCH;

/// Sec. IV D: load for the L10 example, N, and the quoted travel, in.
pub const L10_LOAD: f64 = 500.0;
pub const L10_QUOTED_IN: f64 = 6e6;

/// Assumption for Sec. V: coil resistance of the GSX20, Ω (not in the
/// paper; the README's schedule example uses the same typical value).
pub const COIL_RESISTANCE: f64 = 3.0;
