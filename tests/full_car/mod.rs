//! A full-7dof car as study-file values, shared by the full-car tests:
//! its parameters, the paper's car, and its study text.
#![allow(dead_code)] // each test crate uses a part

/// A full-car design as study-file values.
#[derive(Clone, Debug)]
pub struct Car {
    pub m: f64,
    pub ip: f64,
    pub ir: f64,
    pub a: f64,
    pub b: f64,
    pub tf: f64,
    pub tr: f64,
    pub mwf: f64,
    pub mwr: f64,
    pub ksf: f64,
    pub ksr: f64,
    pub ktf: f64,
    pub ktr: f64,
    pub ct: f64,
    pub cpf: f64,
    pub cpr: f64,
    pub arbf: f64,
    pub arbr: f64,
    /// (k_a, r_c, R, c_sky) front and rear.
    pub front: [f64; 4],
    pub rear: [f64; 4],
    pub seat: [f64; 2],
}

/// The paper's car as a full car.
pub fn paper() -> Car {
    Car {
        m: 1120.0,
        ip: 1720.0,
        ir: 450.0,
        a: 1.056,
        b: 1.584,
        tf: 1.49,
        tr: 1.48,
        mwf: 30.0,
        mwr: 28.0,
        ksf: 16000.0,
        ksr: 20000.0,
        ktf: 128000.0,
        ktr: 128000.0,
        ct: 0.0,
        cpf: 0.0,
        cpr: 0.0,
        arbf: 0.0,
        arbr: 0.0,
        front: [209.6, 0.0, 35.0, 0.0],
        rear: [209.6, 0.0, 35.0, 0.0],
        seat: [0.0, 0.0],
    }
}

/// The study text of `car` on the `[road]` body `road`.
pub fn study_text(car: &Car, road: &str) -> String {
    let [kaf, rcf, rf, skf] = car.front;
    let [kar, rcr, rr, skr] = car.rear;
    format!(
        r#"name = "t"
[vehicle]
model = "full-7dof"
body_mass = {}
pitch_inertia = {}
roll_inertia = {}
front_distance = {}
rear_distance = {}
front_track = {}
rear_track = {}
front_unsprung_mass = {}
rear_unsprung_mass = {}
front_suspension_stiffness = {}
rear_suspension_stiffness = {}
front_tire_stiffness = {}
rear_tire_stiffness = {}
tire_damping = {}
front_passive_damping = {}
rear_passive_damping = {}
front_antiroll_stiffness = {}
rear_antiroll_stiffness = {}
[actuator]
motor_constant = {kaf:?}
coil_resistance = {rcf:?}
load_resistance = {rf:?}
skyhook_gain = {skf:?}
[actuator.rear]
motor_constant = {kar:?}
coil_resistance = {rcr:?}
load_resistance = {rr:?}
skyhook_gain = {skr:?}
[outputs]
seat = [{:?}, {:?}]
[road]
{road}
"#,
        car.m,
        car.ip,
        car.ir,
        car.a,
        car.b,
        car.tf,
        car.tr,
        car.mwf,
        car.mwr,
        car.ksf,
        car.ksr,
        car.ktf,
        car.ktr,
        car.ct,
        car.cpf,
        car.cpr,
        car.arbf,
        car.arbr,
        car.seat[0],
        car.seat[1],
    )
}

/// The paper's class C road at `speed` (m/s) with `extra` road keys.
pub fn iso_c(speed: f64, extra: &str) -> String {
    format!("kind = \"iso8608\"\nclass = \"C\"\nspeed = {speed:?}\n{extra}")
}

/// The quarter-car study (no `[schedule]`) of one corner of `car` with its
/// share of the body mass (front: `b/(a+b)` of `M/2`), on the `[road]` body
/// `road`: what each corner of the decoupled car must equal.
pub fn corner_quarter_text(car: &Car, rear: bool, road: &str) -> String {
    let share = if rear { car.a } else { car.b } / (car.a + car.b);
    let [ka, rc, r, sky] = if rear { car.rear } else { car.front };
    format!(
        "name = \"q\"\n[vehicle]\nmodel = \"quarter\"\nsprung_mass = {:?}\nunsprung_mass = {:?}\nsuspension_stiffness = {:?}\ntire_stiffness = {:?}\ntire_damping = {:?}\npassive_damping = {:?}\n[actuator]\nmotor_constant = {ka:?}\ncoil_resistance = {rc:?}\nload_resistance = {r:?}\nskyhook_gain = {sky:?}\n[road]\n{road}\n",
        car.m * share / 2.0,
        if rear { car.mwr } else { car.mwf },
        if rear { car.ksr } else { car.ksf },
        if rear { car.ktr } else { car.ktf },
        car.ct,
        if rear { car.cpr } else { car.cpf },
    )
}
