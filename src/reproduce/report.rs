//! `comparison.csv`: one row per quantity — the paper's value, regenopt's,
//! the unit, and a note giving the convention (model, parameters, RMS or
//! mean, per wheel or sum) and, where the paper cannot be reproduced from
//! its own models, why, with the numbers.

use super::compute::Results;
use super::numbers::sig;
use super::paper;
use crate::life::LBF;

/// One row of the comparison.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub quantity: &'static str,
    /// The paper's value (None: the paper quotes none).
    pub paper: Option<f64>,
    pub regenopt: f64,
    pub unit: &'static str,
    pub note: String,
}

/// Significant digits of the `regenopt` column.
pub const DIGITS: usize = 5;

/// The column header, exactly.
pub const HEADER: [&str; 5] = ["quantity", "paper", "regenopt", "unit", "note"];

fn half_car_note(r: &Results, k: usize) -> String {
    let t = &r.table1[k];
    let c = paper::c_eq();
    let mode = t.mode.name();
    let geometry = match t.mode {
        crate::road::HarmonicMode::Roll => format!(
            "roll model of Sec. II C: a = b = {} m (half of the assumed {} m track, DESIGN 4), k1 = k2 = 16 kN/m, I = {} kg m^2 (the paper's only inertia; DESIGN 4's 450 kg m^2 roll inertia gives {} W)",
            sig(paper::TRACK / 2.0, 4),
            paper::TRACK,
            paper::PITCH_INERTIA,
            sig(t.roll_alt_inertia_5mm.unwrap_or(f64::NAN), 5)
        ),
        _ => format!(
            "M = 1120 kg, I = 1720 kg m^2, k_f = 16 kN/m, k_r = 20 kN/m (Sec. III), a = {} m, b = {} m (assumed: DESIGN 4, the paper gives none)",
            paper::FRONT_DISTANCE,
            paper::REAR_DISTANCE
        ),
    };
    format!(
        "per wheel = mean of the two ends (Table I: 'average value for one wheel'; front {} W, rear {} W); half-2dof {mode} mode (Sec. II Eq. 4-5), 20 Hz, Y = 5 mm zero-to-peak (Sec. II; = Sec. III's 10 mm peak to peak), lossless damper c = 2 zeta sqrt(k m) = {} N s/m at each end (k_a = 209.6 N/A, R = k_a^2/c = {} ohm, r_c = 0, c_sky = 0); {geometry}. NOT REPRODUCIBLE from Eq. 5: at 20 Hz the body hardly moves, so every end gets about c w^2 Y^2/2 = {} W in every mode (the three modes differ by < 0.3 %, the paper's by 25 %); reading Y = 10 mm as the amplitude gives {} W, the abstract's 5 mm peak to peak {} W, the quarter car with tire (Eq. 3) {} W; none is {}",
        sig(t.ends_5mm.0, 5),
        sig(t.ends_5mm.1, 5),
        sig(c, 6),
        sig(paper::load_for(c), 5),
        sig(0.5 * c * (2.0 * std::f64::consts::PI * 20.0f64).powi(2) * paper::AMPLITUDE.powi(2), 4),
        sig(t.at_10mm, 5),
        sig(t.at_2_5mm, 4),
        sig(t.quarter_5mm, 4),
        t.paper_theory
    )
}

const QUARTER: &str =
    "quarter car (Fig. 1: m1 = 280 kg, m2 = 28 kg, k1 = 16 kN/m, k2 = 8 k1, c2 = 0)";

fn road_note(r: &Results) -> String {
    let c = paper::c_eq();
    format!(
        "{QUARTER}, damper c = n c_eq with c_eq = 2 zeta sqrt(k1 m1) = {} N s/m (k_a = 209.6 N/A, R = {} ohm, r_c = 0; actuator.damping_multiplier = n), smooth highway S(n) = 4.8e-7 n^-2.1 m^3 (one-sided, n in cycles/m) at 30 m/s (Sec. VI E); exact stationary covariance (the paper: one time-domain realisation). With the paper's R = 35 ohm (c = {} N s/m) the n = 1 values are rel_vel_rms {}, a_rms {}, tire_defl_rms {}, power_rms {}",
        sig(c, 6),
        sig(paper::load_for(c), 5),
        sig(paper::MOTOR_CONSTANT.powi(2) / 35.0, 5),
        sig(r.sec6_35ohm[0].rel_vel_rms, 4),
        sig(r.sec6_35ohm[0].a_rms, 4),
        sig(r.sec6_35ohm[0].tire_defl_rms, 4),
        sig(r.sec6_35ohm[0].power_rms, 4),
    )
}

/// The comparison rows, in a fixed order.
pub fn rows(r: &Results) -> Vec<Row> {
    let (n1, n5) = (r.sec6_at(1.0), r.sec6_at(5.0));
    let road = road_note(r);
    let mut rows = Vec::new();
    for (k, q) in ["table1_bounce_W", "table1_pitch_W", "table1_roll_W"]
        .into_iter()
        .enumerate()
    {
        rows.push(Row {
            quantity: q,
            paper: Some(r.table1[k].paper_theory),
            regenopt: r.table1[k].at_5mm,
            unit: "W",
            note: half_car_note(r, k),
        });
    }
    let sec6 = |quantity, paper, regenopt, unit, what: &str| Row {
        quantity,
        paper: Some(paper),
        regenopt,
        unit,
        note: format!("{what}; {road}"),
    };
    rows.push(sec6(
        "sec6_rel_vel_rms_n1",
        paper::SEC6_REL_VEL_RMS_N1,
        n1.rel_vel_rms,
        "m/s",
        "RMS relative velocity v1 - v2, n = 1 (Fig. 18)",
    ));
    rows.push(sec6(
        "sec6_a_rms_n1",
        paper::SEC6_A_RMS[0],
        n1.a_rms,
        "m/s^2",
        &format!(
            "RMS body acceleration, unweighted, n = 1 (Fig. 19; ISO 2631 Wk-weighted: {} m/s^2)",
            sig(n1.a_w_rms, 4)
        ),
    ));
    rows.push(sec6(
        "sec6_a_rms_n5",
        paper::SEC6_A_RMS[1],
        n5.a_rms,
        "m/s^2",
        &format!(
            "RMS body acceleration, unweighted, n = 5 (Fig. 19; Wk-weighted: {} m/s^2)",
            sig(n5.a_w_rms, 4)
        ),
    ));
    rows.push(sec6(
        "sec6_tire_defl_rms_n1",
        paper::SEC6_TIRE_DEFL_RMS[0],
        n1.tire_defl_rms,
        "m",
        "RMS dynamic tire deflection z2 = x2 - y, n = 1 (Sec. VI C)",
    ));
    rows.push(sec6(
        "sec6_tire_defl_rms_n5",
        paper::SEC6_TIRE_DEFL_RMS[1],
        n5.tire_defl_rms,
        "m",
        "RMS dynamic tire deflection z2, n = 5 (Sec. VI C)",
    ));
    rows.push(sec6(
        "sec6_power_rms_n1",
        paper::SEC6_POWER_RMS[0],
        n1.power_rms,
        "W",
        &format!(
            "RMS of the instantaneous harvested power sqrt(E[p^2]) (the paper's 'RMS value of the harvested energy', Fig. 20), one wheel, n = 1; the mean power E[p] is {} W",
            sig(n1.power_mean, 4)
        ),
    ));
    rows.push(sec6(
        "sec6_power_rms_n5",
        paper::SEC6_POWER_RMS[1],
        n5.power_rms,
        "W",
        &format!(
            "RMS of the instantaneous harvested power, one wheel, n = 5; mean power {} W",
            sig(n5.power_mean, 4)
        ),
    ));
    rows.push(Row {
        quantity: "sec6_power_mean_n1",
        paper: None,
        regenopt: n1.power_mean,
        unit: "W",
        note: format!("mean harvested power E[p], one wheel, n = 1 (the paper quotes only RMS values); {road}"),
    });
    rows.push(Row {
        quantity: "static_tire_deflection_m",
        paper: Some(paper::SEC6_STATIC_TIRE_DEFLECTION),
        regenopt: r.static_true,
        unit: "m",
        note: format!(
            "(m1 + m2) g / k2 with g = 9.80665 m/s^2, m1 + m2 = 308 kg, k2 = 128 kN/m. NOT REPRODUCIBLE as a length: the paper's x0 = (m1 + m2)/k2 = {} omits g (its unit is s^2, not m). With the correct value the RMS tire deflection (n = 1: {} m) is {} % of the static deflection (tire_load_ratio), not larger than it as Sec. VI C concludes",
            sig(r.static_paper, 4),
            sig(n1.tire_defl_rms, 4),
            sig(100.0 * n1.tire_load_ratio, 3)
        ),
    });
    rows.push(Row {
        quantity: "l10_travel_500N_in",
        paper: Some(paper::L10_QUOTED_IN),
        regenopt: r.l10_in,
        unit: "in",
        note: format!(
            "Eq. 7 L10 = (C/F)^3 S 10^6 in with the GSX20's C = 1230 lbf and S = 0.4 in (Sec. IV), F = 500 N = {} lbf. NOT REPRODUCIBLE: Eq. 7 gives the quoted 6e6 in at F = {} N = {} lbf, i.e. the figure matches a 500 lbf load, not 500 N",
            sig(500.0 / LBF, 4),
            sig(r.l10_quoted_load, 4),
            sig(r.l10_quoted_load / LBF, 4)
        ),
    });
    let coil = paper::COIL_RESISTANCE;
    let crossing = r.crossing(coil).unwrap_or(f64::NAN);
    rows.push(Row {
        quantity: "sec5_self_powered_skyhook_gain_Nsm",
        paper: None,
        regenopt: crossing,
        unit: "N s/m",
        note: format!(
            "skyhook gain at which the net mean electrical power E[-F dz - (F/k_a)^2 r_c] crosses zero (Brent root of the scan 0-{} N s/m; beyond it the actuator consumes more than it harvests: Sec. V Eq. 15-16), {QUARTER} on the smooth highway at 30 m/s, F = -c_e dz - c_sky dx1, k_a = 209.6 N/A, r_c = {coil} ohm (assumed; the paper gives no coil resistance), R = {} ohm so that k_a^2/(r_c + R) = c_eq; with r_c = 1 ohm: {} N s/m, 10 ohm: {} N s/m; with r_c = 0 the net power is the road's input power and never crosses zero",
            sig(super::compute::SKYHOOK_MAX, 3),
            sig(paper::load_for(paper::c_eq()) - coil, 5),
            sig(r.crossing(1.0).unwrap_or(f64::NAN), 4),
            sig(r.crossing(10.0).unwrap_or(f64::NAN), 4)
        ),
    });
    let last = r.rig.frequencies.len() - 1;
    rows.push(Row {
        quantity: "rig_power_10Hz_W",
        paper: None,
        regenopt: r.rig.power[last],
        unit: "W",
        note: format!(
            "mean power in the 100 ohm load at 10 Hz (top of Sec. IV's sweep; the paper's Fig. 10 value is not in its text), rig model: 50 kg, k = m (7.56 rad/s)^2 = {} N/m (assumed: the paper gives no spring; the quarter car's omega_n), k_a = 209.6 N/A (Sec. VI A), r_c = 0, shaker amplitude 5 mm zero-to-peak (assumed: not given), rectifier lossless (efficiency 1; with the paper's 80 % actuator efficiency as a power factor: {} W)",
            sig(super::rig::stiffness(), 5),
            sig(r.rig.power_eta[last], 4)
        ),
    });
    rows
}

/// The rows as CSV text (header [`HEADER`]; `paper` as the paper prints
/// it, `regenopt` with [`DIGITS`] significant digits).
pub fn csv_text(rows: &[Row]) -> Result<String, String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(HEADER).map_err(|e| e.to_string())?;
    for r in rows {
        let paper = r.paper.map(|p| format!("{p}")).unwrap_or_default();
        w.write_record([
            r.quantity,
            &paper,
            &sig(r.regenopt, DIGITS),
            r.unit,
            &r.note,
        ])
        .map_err(|e| e.to_string())?;
    }
    let bytes = w.into_inner().map_err(|e| e.to_string())?;
    String::from_utf8(bytes).map_err(|e| e.to_string())
}
