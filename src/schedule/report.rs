//! Output of a schedule: CSV, SVG and the text table.

use super::band::BandOutcome;
use super::compute::{compute_schedule, Schedule};
use super::spec::{context, sig, ScheduleError, ScheduleSpec, SKYHOOK, VARIABLE};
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
    h.push(format!("{VARIABLE}_band_opt"));
    h.push(VARIABLE.to_string());
    h.push("c_e".to_string());
    if spec.skyhook.is_some() {
        h.push(SKYHOOK.to_string());
    }
    h.extend(
        spec.base
            .vehicle
            .columns()
            .iter()
            .map(|c| c.name.to_string()),
    );
    h.push("binding".into());
    h.push("status".into());
    h.push("curvature".into());
    h.push(format!("{VARIABLE}_feasible_lo"));
    h.push(format!("{VARIABLE}_feasible_hi"));
    h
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
            if s.spec.skyhook.is_some() {
                rec.push(r.map_or(String::new(), |r| float(r.skyhook_gain)));
            }
            for k in 0..s.spec.base.vehicle.columns().len() {
                rec.push(r.map_or(String::new(), |r| float(r.outputs.values()[k])));
            }
            rec.push(r.map_or(String::new(), |r| r.binding.join("; ")));
            rec.push(row.status());
            rec.push(opt.map_or(String::new(), |o| float(o.curvature)));
            rec.push(opt.map_or(String::new(), |o| float(s.spec.resistance(o.interval[0]))));
            rec.push(opt.map_or(String::new(), |o| float(s.spec.resistance(o.interval[1]))));
            w.write_record(&rec).expect("in-memory write");
        }
    }
    w.into_inner().expect("in-memory write")
}

/// `schedule.svg`: the refined R against frequency (one step line per
/// speed and road, log axes), the per-band optima as circles.
pub fn schedule_svg(s: &Schedule) -> Result<String, String> {
    use plotters::prelude::*;
    let mut text = String::new();
    let bands = &s.spec.bands;
    let (f_lo, f_hi) = (bands[0][0], bands[bands.len() - 1][1]);
    let mut rs: Vec<f64> = Vec::new();
    for g in &s.groups {
        for row in &g.rows {
            if let (BandOutcome::Feasible(o), Some(r)) = (&row.outcome, &row.refined) {
                rs.push(o.load_resistance());
                rs.push(r.load_resistance);
            }
        }
    }
    let (r_min, r_max) = if rs.is_empty() {
        (s.spec.search[0].exp(), s.spec.bounds[1])
    } else {
        let lo = rs.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = rs.iter().copied().fold(0.0, f64::max);
        // Start at a power of ten: plotters labels a log axis from there.
        (10f64.powf((lo / 1.2).log10().floor()), hi * 1.5)
    };
    {
        let root = SVGBackend::with_string(&mut text, (900, 560)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "{}: {} {} per band (lines: refined, circles: per-band optimum)",
                    s.name,
                    if s.spec.goal.maximize { "max" } else { "min" },
                    s.spec.goal.text
                ),
                ("sans-serif", 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d((f_lo..f_hi).log_scale(), (r_min..r_max).log_scale())
            .map_err(e)?;
        let label = |v: &f64| {
            sig(*v)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        };
        chart
            .configure_mesh()
            .light_line_style(WHITE)
            .bold_line_style(BLACK.mix(0.15))
            .x_labels(12)
            .y_labels(30)
            .x_label_formatter(&label)
            .y_label_formatter(&label)
            .x_desc("frequency band, Hz")
            .y_desc("load resistance R, ohm")
            .draw()
            .map_err(e)?;
        for (gi, g) in s.groups.iter().enumerate() {
            let color = Palette99::pick(gi).to_rgba();
            let mut segments: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
            for row in &g.rows {
                match &row.refined {
                    Some(r) => {
                        let seg = segments.last_mut().expect("segment");
                        seg.push((row.band[0], r.load_resistance));
                        seg.push((row.band[1], r.load_resistance));
                    }
                    None => segments.push(Vec::new()),
                }
            }
            let label = format!("{} m/s, {}", g.speed, g.road);
            let mut labelled = false;
            for seg in segments.into_iter().filter(|s| !s.is_empty()) {
                let series = chart
                    .draw_series(LineSeries::new(seg, color.stroke_width(2)))
                    .map_err(e)?;
                if !labelled {
                    series.label(label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
                    labelled = true;
                }
            }
            let optima: Vec<(f64, f64)> = g
                .rows
                .iter()
                .filter_map(|row| match &row.outcome {
                    BandOutcome::Feasible(o) => {
                        Some(((row.band[0] * row.band[1]).sqrt(), o.load_resistance()))
                    }
                    BandOutcome::Infeasible(_) => None,
                })
                .collect();
            chart
                .draw_series(
                    optima
                        .into_iter()
                        .map(|p| Circle::new(p, 5, color.stroke_width(2))),
                )
                .map_err(e)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .border_style(BLACK)
            .background_style(WHITE.mix(0.85))
            .draw()
            .map_err(e)?;
        root.present().map_err(e)?;
    }
    Ok(text)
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
            .vehicle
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
    out.push_str(&format!(
        "R in [{}, {}] ohm, x = ln R, smoothing λ = {}, max_step Δ = {}\n",
        spec.bounds[0],
        spec.bounds[1],
        spec.smoothing,
        spec.max_step.map_or("none".into(), |d| d.to_string())
    ));
    let cols = used_outputs(spec);
    let mut header: Vec<String> = vec![
        "band Hz".into(),
        "R_opt ohm".into(),
        "R ohm".into(),
        "c_e N s/m".into(),
    ];
    if spec.skyhook.is_some() {
        header.push("c_sky N s/m".into());
    }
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
                    if spec.skyhook.is_some() {
                        cells.push(sig(r.skyhook_gain));
                    }
                    cells.extend(
                        cols.iter()
                            .map(|c| sig(r.outputs.get(c).unwrap_or(f64::NAN))),
                    );
                    cells.push(r.binding.join("; "));
                }
                _ => {
                    let blanks = 3 + spec.skyhook.is_some() as usize + cols.len();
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
