//! Output of a schedule: CSV, SVG and the text table.

use super::band::BandOutcome;
use super::compute::{compute_schedule, Schedule};
use super::spec::{context, sig, ScheduleError, ScheduleSpec};
use super::variables::{Also, Axis};
use crate::output::write_atomic;
use crate::study::Study;
use std::path::{Path, PathBuf};

use crate::output::push_f64;

/// Column names of `schedule.csv`.
pub fn csv_header(spec: &ScheduleSpec) -> Vec<String> {
    let mut h: Vec<String> = ["speed", "road", "band_lo_hz", "band_hi_hz"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let v = spec.variable.path;
    h.push(format!("{v}_band_opt"));
    h.push(v.to_string());
    h.push(damping_name(&spec.variable));
    match &spec.also {
        None => {}
        Some(Also::Skyhook(_)) => h.push(spec.second_path().to_string()),
        Some(Also::Resistance(a)) => {
            h.push(format!("{}_band_opt", a.path));
            h.push(a.path.to_string());
            h.push(damping_name(a));
        }
    }
    h.extend(
        spec.base
            .vehicle()
            .columns()
            .iter()
            .map(|c| c.name.to_string()),
    );
    h.push("binding".into());
    h.push("status".into());
    h.push("curvature".into());
    h.push(format!("{v}_feasible_lo"));
    h.push(format!("{v}_feasible_hi"));
    if let Some(Also::Resistance(a)) = &spec.also {
        h.push(format!("{}_curvature", a.path));
        h.push(format!("{}_feasible_lo", a.path));
        h.push(format!("{}_feasible_hi", a.path));
    }
    h
}

/// `c_e` of the actuator an R belongs to: `c_e`, or `c_e_front` /
/// `c_e_rear` for one axle's.
fn damping_name(axis: &Axis) -> String {
    axis.axle()
        .map_or("c_e".to_string(), |axle| format!("c_e_{axle}"))
}

fn float(v: f64) -> String {
    let mut b = Vec::new();
    push_f64(&mut b, v);
    String::from_utf8(b).expect("ascii")
}

/// `schedule.csv` as bytes.
pub fn schedule_csv(s: &Schedule) -> Vec<u8> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(csv_header(&s.spec))
        .expect("in-memory write");
    for g in &s.groups {
        for row in &g.rows {
            let mut rec = vec![
                float(g.speed),
                g.road.clone(),
                float(row.band[0]),
                float(row.band[1]),
            ];
            let opt = match &row.outcome {
                BandOutcome::Feasible(o) => Some(o),
                BandOutcome::Infeasible(_) => None,
            };
            rec.push(opt.map_or(String::new(), |o| float(o.load_resistance())));
            let r = row.refined.as_ref();
            rec.push(r.map_or(String::new(), |r| float(r.load_resistance)));
            rec.push(r.map_or(String::new(), |r| float(r.electrical_damping)));
            let other = r.and_then(|r| r.other_axle.as_ref());
            match &s.spec.also {
                None => {}
                Some(Also::Skyhook(_)) => rec.push(r.map_or(String::new(), |r| float(r.other))),
                Some(Also::Resistance(_)) => {
                    rec.push(opt.map_or(String::new(), |o| float(o.other)));
                    rec.push(r.map_or(String::new(), |r| float(r.other)));
                    rec.push(other.map_or(String::new(), |o| float(o.electrical_damping)));
                }
            }
            for k in 0..s.spec.base.vehicle().columns().len() {
                rec.push(r.map_or(String::new(), |r| float(r.outputs.values()[k])));
            }
            rec.push(r.map_or(String::new(), |r| r.binding.join("; ")));
            rec.push(row.status());
            rec.push(opt.map_or(String::new(), |o| float(o.curvature)));
            // A per-axle schedule's interval is its slice at the other
            // axle's refined R (the pair as written).
            let interval = other
                .and_then(|o| o.own_slice.as_ref())
                .or(opt)
                .map(|o| o.interval);
            rec.push(interval.map_or(String::new(), |i| float(s.spec.resistance(i[0]))));
            rec.push(interval.map_or(String::new(), |i| float(s.spec.resistance(i[1]))));
            if let Some(Also::Resistance(a)) = &s.spec.also {
                let slice = other.map(|o| &o.slice);
                rec.push(slice.map_or(String::new(), |o| float(o.curvature)));
                rec.push(slice.map_or(String::new(), |o| float(a.value(o.interval[0]))));
                rec.push(slice.map_or(String::new(), |o| float(a.value(o.interval[1]))));
            }
            w.write_record(&rec).expect("in-memory write");
        }
    }
    w.into_inner().expect("in-memory write")
}

/// `schedule.svg`: the refined R against frequency (one step line per
/// speed and road, log axes), the per-band optima as circles.
pub fn schedule_svg(s: &Schedule) -> Result<String, String> {
    use crate::figures::{Axis, Figure, Limit, Panel, Shade, PALETTE};
    let mut panel = Panel {
        title: format!(
            "{} {} per band",
            if s.spec.goal.maximize { "max" } else { "min" },
            s.spec.goal.text
        ),
        x: Axis {
            label: "frequency band (Hz)".into(),
            log: true,
            range: Some([s.spec.bands[0][0], s.spec.bands[s.spec.bands.len() - 1][1]]),
        },
        y: Axis {
            label: "load resistance R (ohm)".into(),
            log: true,
            range: None,
        },
        legend_title: "speed, road".into(),
        ..Panel::default()
    };
    for (gi, g) in s.groups.iter().enumerate() {
        // The refined schedule as steps (a gap at an infeasible band), the
        // per-band optima as markers, the feasible intervals shaded.
        let mut steps = Vec::new();
        let mut optima = Vec::new();
        // A per-axle schedule's other axle: its refined R and joint optima.
        let (mut other_steps, mut other_optima) = (Vec::new(), Vec::new());
        for row in &g.rows {
            match (&row.outcome, &row.refined) {
                (BandOutcome::Feasible(o), Some(r)) => {
                    steps.push([row.band[0], r.load_resistance]);
                    steps.push([row.band[1], r.load_resistance]);
                    let centre = (row.band[0] * row.band[1]).sqrt();
                    optima.push([centre, o.load_resistance()]);
                    if r.other_axle.is_some() {
                        other_steps.push([row.band[0], r.other]);
                        other_steps.push([row.band[1], r.other]);
                        other_optima.push([centre, o.other]);
                    }
                    // As in schedule.csv: a per-axle schedule's interval
                    // is its slice at the other axle's refined R.
                    let interval = r
                        .other_axle
                        .as_ref()
                        .and_then(|a| a.own_slice.as_ref())
                        .map_or(o.interval, |own| own.interval);
                    panel.shades.push(Shade {
                        x: row.band,
                        y: [interval[0].exp(), interval[1].exp()],
                        color: PALETTE[gi % PALETTE.len()].into(),
                    });
                }
                _ => {
                    steps.push([f64::NAN, f64::NAN]);
                    other_steps.push([f64::NAN, f64::NAN]);
                }
            }
        }
        let axle = |a: &super::variables::Axis| {
            a.axle().map_or(String::new(), |axle| format!(" ({axle})"))
        };
        let own = axle(&s.spec.variable);
        let name = format!("{} m/s, {}", g.speed, g.road);
        let (line, opt) = axle_series(gi, &format!("{name}: "), &own, steps, optima);
        panel.series.extend([line, opt]);
        if let Some(Also::Resistance(a)) = &s.spec.also {
            let (mut line, mut opt) = axle_series(
                gi,
                &format!("{name}: "),
                &axle(a),
                other_steps,
                other_optima,
            );
            line.dash = "6 3".into();
            opt.marker = crate::figures::Marker::Square;
            panel.series.extend([line, opt]);
        }
    }
    let bounds = s.spec.variable.bounds;
    let mut lines = vec![
        (bounds[0], "R_min".to_string()),
        (bounds[1], "R_max".to_string()),
    ];
    // A per-axle schedule's other axle, where its bounds differ.
    if let Some(Also::Resistance(a)) = &s.spec.also {
        if a.bounds != bounds {
            let axle = a.axle().unwrap_or("other");
            lines.push((a.bounds[0], format!("R_min ({axle})")));
            lines.push((a.bounds[1], format!("R_max ({axle})")));
        }
    }
    for (v, what) in lines {
        if v > 0.0 {
            panel.limits.push(Limit {
                vertical: false,
                value: v,
                label: format!("bound {what} = {}", crate::figures::number(v, 4)),
            });
        }
    }
    let fig = Figure {
        title: format!("{}: resistance schedule", s.name),
        panels: vec![panel],
        columns: 1,
        plot_size: [620.0, 380.0],
        notes: vec![match &s.spec.also {
            Some(Also::Resistance(_)) => "solid, circles: refined R, band optimum; dashed, squares: the other axle's; shaded: feasible R; red: bounds",
            _ => "lines: refined R; circles: per-band optimum; shaded: each band's feasible R interval; dashed red: the bounds",
        }
        .into()],
    };
    Ok(fig.render())
}

/// One axle's refined schedule (a step line without markers) and its
/// per-band optima (circles), in series style `i`, named `<prefix>refined<suffix>`
/// and `<prefix>band optimum<suffix>`.
fn axle_series(
    i: usize,
    prefix: &str,
    suffix: &str,
    steps: Vec<[f64; 2]>,
    optima: Vec<[f64; 2]>,
) -> (crate::figures::Series, crate::figures::Series) {
    use crate::figures::{Marker, Series};
    let mut line = Series::styled(i, format!("{prefix}refined{suffix}"), steps, true);
    line.marker = Marker::None;
    let mut opt = Series::styled(i, format!("{prefix}band optimum{suffix}"), optima, false);
    opt.marker = Marker::Circle;
    (line, opt)
}

/// Output columns the goal and constraints use, in order of appearance.
fn used_outputs(spec: &ScheduleSpec) -> Vec<&'static str> {
    let mut out: Vec<&'static str> = Vec::new();
    let vars = spec
        .goal
        .expr
        .variables()
        .into_iter()
        .chain(spec.constraints.iter().flat_map(|c| c.variables()));
    for v in vars {
        if let Some(name) = spec
            .base
            .vehicle()
            .columns()
            .iter()
            .map(|c| &c.name)
            .find(|n| **n == v)
        {
            if !out.contains(name) {
                out.push(name);
            }
        }
    }
    out
}

/// The schedule as a readable text table.
pub fn format_table(s: &Schedule) -> String {
    let spec = &s.spec;
    let mut out = String::new();
    let constraints: Vec<&str> = spec.constraints.iter().map(|c| c.text.as_str()).collect();
    out.push_str(&format!(
        "schedule {}: {} {}{}\n",
        s.name,
        if spec.goal.maximize {
            "maximize"
        } else {
            "minimize"
        },
        spec.goal.text,
        if constraints.is_empty() {
            String::new()
        } else {
            format!(" subject to {}", constraints.join(", "))
        }
    ));
    let also_bounds = match &spec.also {
        Some(Also::Resistance(a)) if a.bounds != spec.variable.bounds => {
            format!(" ({} in [{}, {}] ohm)", a.path, a.bounds[0], a.bounds[1])
        }
        _ => String::new(),
    };
    out.push_str(&format!(
        "R in [{}, {}] ohm{also_bounds}, x = ln R, smoothing λ = {}, max_step Δ = {}\n",
        spec.variable.bounds[0],
        spec.variable.bounds[1],
        spec.smoothing,
        spec.max_step.map_or("none".into(), |d| d.to_string())
    ));
    let cols = used_outputs(spec);
    let label = |a: &Axis| a.axle().map_or(String::new(), |axle| format!("_{axle}"));
    let own = label(&spec.variable);
    let mut header: Vec<String> = vec![
        "band Hz".into(),
        format!("R{own}_opt ohm"),
        format!("R{own} ohm"),
        format!("c_e{own} N s/m"),
    ];
    let extra = match &spec.also {
        None => 0,
        Some(Also::Skyhook(_)) => {
            header.push("c_sky N s/m".into());
            1
        }
        Some(Also::Resistance(a)) => {
            let l = label(a);
            header.extend([
                format!("R{l}_opt ohm"),
                format!("R{l} ohm"),
                format!("c_e{l} N s/m"),
            ]);
            3
        }
    };
    header.extend(cols.iter().map(|c| c.to_string()));
    header.push("binding / status".into());
    for g in &s.groups {
        out.push_str(&format!(
            "\n{} (QP: {})\n",
            context(g.speed, &g.road),
            g.qp_status
        ));
        let mut table: Vec<Vec<String>> = vec![header.clone()];
        for row in &g.rows {
            let mut cells = vec![format!("{}–{}", row.band[0], row.band[1])];
            match (&row.outcome, &row.refined) {
                (BandOutcome::Feasible(o), Some(r)) => {
                    cells.push(sig(o.load_resistance()));
                    cells.push(sig(r.load_resistance));
                    cells.push(sig(r.electrical_damping));
                    match (&spec.also, &r.other_axle) {
                        (Some(Also::Skyhook(_)), _) => cells.push(sig(r.other)),
                        (Some(Also::Resistance(_)), Some(a)) => {
                            cells.extend([sig(o.other), sig(r.other), sig(a.electrical_damping)])
                        }
                        _ => {}
                    }
                    cells.extend(
                        cols.iter()
                            .map(|c| sig(r.outputs.get(c).unwrap_or(f64::NAN))),
                    );
                    cells.push(r.binding.join("; "));
                }
                _ => {
                    let blanks = 3 + extra + cols.len();
                    cells.extend(std::iter::repeat_n("-".to_string(), blanks));
                    cells.push(row.status());
                }
            }
            table.push(cells);
        }
        let widths: Vec<usize> = (0..header.len())
            .map(|k| {
                table
                    .iter()
                    .map(|r| r[k].chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for r in &table {
            let mut line = String::from(" ");
            for (k, cell) in r.iter().enumerate() {
                let pad = widths[k] - cell.chars().count();
                if k == 0 || k == r.len() - 1 {
                    line.push_str(&format!(" {cell}{}", " ".repeat(pad)));
                } else {
                    line.push_str(&format!(" {}{cell}", " ".repeat(pad)));
                }
            }
            out.push_str(line.trim_end());
            out.push('\n');
        }
    }
    out
}

/// What [`run_schedule`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ScheduleReport {
    pub schedule: Schedule,
    /// `DIR/schedule.csv`.
    pub csv: PathBuf,
    /// `DIR/schedule.svg`.
    pub svg: PathBuf,
}

impl ScheduleReport {
    /// The schedule as a readable text table (what the CLI prints).
    pub fn table(&self) -> String {
        format_table(&self.schedule)
    }
}

/// Computes the schedule of `study` and writes `out_dir/schedule.csv` and
/// `out_dir/schedule.svg` (each atomically; nothing is written when the
/// study or the computation fails).
pub fn run_schedule(study: &Study, out_dir: &Path) -> Result<ScheduleReport, ScheduleError> {
    let schedule = compute_schedule(study)?;
    let csv_bytes = schedule_csv(&schedule);
    let svg_text = schedule_svg(&schedule).map_err(|reason| ScheduleError::Evaluation {
        context: "schedule.svg".into(),
        reason,
    })?;
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| ScheduleError::Io { path, error }
    };
    std::fs::create_dir_all(out_dir).map_err(io(out_dir))?;
    let lock_error = |e: crate::lock::LockError| ScheduleError::Io {
        path: out_dir.to_path_buf(),
        error: std::io::Error::other(e.to_string()),
    };
    let mut lock = crate::lock::DirLock::acquire(out_dir).map_err(lock_error)?;
    lock.announce().map_err(lock_error)?;
    let csv = out_dir.join("schedule.csv");
    let svg = out_dir.join("schedule.svg");
    write_atomic(&csv, &csv_bytes).map_err(io(&csv))?;
    write_atomic(&svg, svg_text.as_bytes()).map_err(io(&svg))?;
    Ok(ScheduleReport { schedule, csv, svg })
}
