//! The report's figures from the computed results (what is drawn; the
//! drawing itself is [`super::figures`]).

use super::compute::Results;
use super::figures::{Panel, Series};
use super::numbers::sig;
use super::paper;
use super::trends::QUANTITIES;

fn zip(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter().copied().zip(y.iter().copied()).collect()
}

fn line(label: impl Into<String>, points: Vec<(f64, f64)>, color: usize, dashed: bool) -> Series {
    Series {
        label: label.into(),
        points,
        color,
        dashed,
    }
}

/// Fig. 3: power per wheel against frequency, three modes (half-2dof)
/// and the quarter car (Eq. 3); Table I's theoretical values at 20 Hz.
pub fn fig3(r: &Results) -> Vec<Panel> {
    let f = &r.fig3.frequencies;
    let mut series: Vec<Series> = ["bounce", "pitch", "roll"]
        .iter()
        .enumerate()
        .map(|(k, name)| {
            line(
                format!("{name} (half-2dof, mean of the two ends)"),
                zip(f, &r.fig3.modes[k]),
                k,
                false,
            )
        })
        .collect();
    series.push(line(
        "quarter car with tire (Fig. 1, Eq. 3)",
        zip(f, &r.fig3.quarter),
        5,
        true,
    ));
    let markers = r
        .table1
        .iter()
        .enumerate()
        .map(|(k, t)| {
            let label = if k == 0 {
                "Table I theory (paper): 880.5-1106 W".to_string()
            } else {
                String::new()
            };
            (paper::TABLE1_FREQUENCY, t.paper_theory, label)
        })
        .collect();
    vec![Panel {
        title: "Fig. 3: harvestable power per wheel, Y = 5 mm, lossless c = 1270 N s/m".into(),
        x_desc: "excitation frequency, Hz".into(),
        y_desc: "mean power per wheel, W".into(),
        x_log: true,
        y_log: true,
        series,
        markers,
        ..Panel::default()
    }]
}

/// Table II: acceleration, tire deflection and power against frequency
/// for n = 0.5, 1, 5, with the ranges' edges.
pub fn table2(r: &Results) -> Vec<Panel> {
    let (fb, fw) = r.natural_frequencies;
    let units = ["m/s^2", "m", "W"];
    let rules = [
        "RMS body acceleration",
        "RMS tire deflection",
        "mean harvested power",
    ];
    (0..QUANTITIES.len())
        .map(|q| Panel {
            title: format!(
                "Table II: {} of the quarter car, harmonic Y = 5 mm, c = n c_eq",
                rules[q]
            ),
            x_desc: "excitation frequency, Hz".into(),
            y_desc: format!("{} ({}), {}", QUANTITIES[q].0, rules[q], units[q]),
            x_log: true,
            y_log: true,
            series: paper::TABLE2_N
                .iter()
                .enumerate()
                .map(|(k, n)| {
                    line(
                        format!("n = {n}"),
                        zip(&r.trends.frequencies, &r.trends.values[k][q]),
                        k,
                        false,
                    )
                })
                .collect(),
            vlines: vec![
                (fb, format!(" body {} Hz", sig(fb, 3))),
                (fw, format!(" wheel hop {} Hz", sig(fw, 3))),
            ],
            ..Panel::default()
        })
        .collect()
}

/// Sec. V: net power and comfort against the skyhook gain.
pub fn self_powered(r: &Results) -> Vec<Panel> {
    let b = &r.balance;
    let g: Vec<f64> = b.gains.iter().map(|g| g / 1000.0).collect();
    let coil = paper::COIL_RESISTANCE;
    let markers = r
        .crossing(coil)
        .map(|c| {
            vec![(
                c / 1000.0,
                0.0,
                format!("zero at c_sky = {} kN s/m", sig(c / 1000.0, 4)),
            )]
        })
        .unwrap_or_default();
    vec![
        Panel {
            title: "Sec. V: net mean electrical power vs skyhook gain (smooth highway, 30 m/s)"
                .into(),
            x_desc: "skyhook gain c_sky, kN s/m".into(),
            y_desc: "net mean power, W (< 0: consumes)".into(),
            series: vec![
                line(
                    format!(
                        "coil r_c = {coil} ohm (assumed), R = {} ohm",
                        sig(paper::load_for(paper::c_eq()) - coil, 4)
                    ),
                    zip(&g, &b.net_power),
                    1,
                    false,
                ),
                line(
                    "lossless coil r_c = 0 (net power = road input)",
                    zip(&g, &b.lossless_power),
                    0,
                    true,
                ),
            ],
            markers,
            hline: Some(0.0),
            legend_lower: true,
            ..Panel::default()
        },
        Panel {
            title: "what the skyhook buys: Wk-weighted body acceleration".into(),
            x_desc: "skyhook gain c_sky, kN s/m".into(),
            y_desc: "a_w_rms, m/s^2".into(),
            series: vec![line("a_w_rms", zip(&g, &b.a_w_rms), 2, false)],
            ..Panel::default()
        },
    ]
}

/// Sec. IV: the rig's power in 100 Ω and its stroke velocity.
pub fn rig(r: &Results) -> Vec<Panel> {
    let c = &r.rig;
    vec![
        Panel {
            title: "Sec. IV rig: 50 kg, GSX20 on 100 ohm, shaker Y = 5 mm (assumed)".into(),
            x_desc: "excitation frequency, Hz".into(),
            y_desc: "mean power in the load, W".into(),
            x_log: true,
            y_log: true,
            series: vec![
                line(
                    "lossless rectifier",
                    zip(&c.frequencies, &c.power),
                    0,
                    false,
                ),
                line(
                    "x 0.8 (the paper's actuator efficiency)",
                    zip(&c.frequencies, &c.power_eta),
                    1,
                    true,
                ),
            ],
            ..Panel::default()
        },
        Panel {
            title: "peak stroke velocity (GSX20 limit 33.33 in/s = 0.847 m/s)".into(),
            x_desc: "excitation frequency, Hz".into(),
            y_desc: "peak stroke velocity, m/s".into(),
            x_log: true,
            y_log: false,
            series: vec![line(
                "sqrt(2) rel_vel_rms",
                zip(&c.frequencies, &c.peak_velocity),
                2,
                false,
            )],
            hline: Some(paper::MAX_VELOCITY),
            legend_lower: false,
            ..Panel::default()
        },
    ]
}
