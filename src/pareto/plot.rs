//! Pictures of Pareto fronts (plotters, SVG backend). Text is written as
//! SVG `<text>` elements, so no fonts are needed to draw it.
//!
//! `pareto.svg` shows the front in its two most important projections: the
//! first objective against the second, and against the third if there is
//! one. Front points are coloured by a third column (the third objective,
//! or `tire_load_ratio`), refined points are black triangles, the
//! baseline design is a red cross, and, for inputs of fewer than 10⁵ rows,
//! every feasible row is drawn faintly behind the front.

use super::front_csv::{FrontResult, FrontRow};
use super::selection::Selection;
use super::summary::short;

use crate::design::PARAMETERS;

use plotters::coord::Shift;
use plotters::prelude::*;
use rayon::iter::{IntoParallelIterator, ParallelIterator};

/// Meaning and unit of every output column (the README's table).
/// The unit of a column, as drawn: an output column's (from the model
/// that has it), or a parameter's by its path.
pub fn column_unit(name: &str) -> Option<&'static str> {
    crate::model::output_column(name)
        .map(|c| drawn_unit(c.unit))
        .or_else(|| PARAMETERS.iter().find(|(p, _)| *p == name).map(|(_, u)| *u))
}

/// A unit as a figure shows it (superscripts, an en dash for none).
fn drawn_unit(unit: &'static str) -> &'static str {
    match unit {
        "m/s^2" => "m/s²",
        "rad/s^2" => "rad/s²",
        "-" => "–",
        other => other,
    }
}

/// An axis label: `name — meaning (unit)` for output columns, `name (unit)`
/// for parameters, the bare name otherwise.
pub fn column_label(name: &str) -> String {
    if let Some(c) = crate::model::output_column(name) {
        return format!("{name} — {} ({})", c.meaning, drawn_unit(c.unit));
    }
    match column_unit(name) {
        Some(unit) => format!("{name} ({unit})"),
        None => name.to_string(),
    }
}

/// Most front points drawn per panel (a larger front is thinned evenly).
pub const MAX_FRONT_POINTS: usize = 20_000;
/// Most background points drawn per panel.
pub const MAX_BACKGROUND_POINTS: usize = 20_000;

/// What one panel shows.
struct Panel {
    x: String,
    y: String,
    colour: Option<String>,
    /// (x, y, colour value or NaN, refined)
    front: Vec<(f64, f64, f64, bool)>,
    background: Vec<(f64, f64)>,
    baseline: Option<(f64, f64)>,
    thinned: usize,
    /// Constraint limits on x (vertical lines) and y (horizontal): value
    /// and the constraint's text.
    x_limits: Vec<(f64, String)>,
    y_limits: Vec<(f64, String)>,
}

fn viridis(t: f64) -> RGBColor {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (71, 44, 122),
        (59, 81, 139),
        (44, 113, 142),
        (33, 144, 141),
        (39, 173, 129),
        (92, 200, 99),
        (170, 220, 50),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

fn range_of(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    (lo <= hi).then_some((lo, hi))
}

/// The drawn range of data spanning `lo..=hi` (finite), 5 % padded. Total:
/// the axis is limited to ±[`AXIS_LIMIT`] so that its span is finite
/// (plotters' tick search never ends on an infinite span; points beyond
/// the limit are clipped), and an empty or sub-rounding span is widened.
fn padded((lo, hi): (f64, f64)) -> std::ops::Range<f64> {
    let (lo, hi) = (
        lo.clamp(-AXIS_LIMIT, AXIS_LIMIT),
        hi.clamp(-AXIS_LIMIT, AXIS_LIMIT),
    );
    let scale = lo.abs().max(hi.abs());
    let pad = (0.05 * (hi - lo)).max(1e-9 * scale);
    let pad = if pad > 0.0 { pad } else { 1e-12 };
    (lo - pad)..(hi + pad)
}

/// Tick labels for an axis spanning `r`: as many digits as its tick step
/// needs, so that neighbouring ticks never get the same label.
fn tick_format(r: &std::ops::Range<f64>) -> impl Fn(f64) -> String {
    let step = (r.end - r.start) / 10.0;
    let scale = r.start.abs().max(r.end.abs());
    let step_exp = if step > 0.0 && step.is_finite() {
        step.log10().floor() as i32
    } else {
        0
    };
    let scale_exp = if scale > 0.0 && scale.is_finite() {
        scale.log10().floor() as i32
    } else {
        0
    };
    move |v: f64| {
        if v == 0.0 || !v.is_finite() {
            return format!("{v}");
        }
        if (-3..5).contains(&scale_exp) {
            let decimals = (-step_exp).max(0) as usize;
            format!("{v:.decimals$}")
        } else {
            let digits = (scale_exp - step_exp).clamp(0, 15) as usize;
            format!("{v:.digits$e}")
        }
    }
}

/// Largest magnitude a plot axis shows (a quarter of f64::MAX, so that
/// every difference of two axis values is finite).
const AXIS_LIMIT: f64 = f64::MAX / 4.0;

/// Where a panel reads a plotted column of a front row.
enum Plotted {
    /// Objective `j`: the row's parsed value.
    Objective(usize),
    /// Any other column: parsed from the row's text.
    Column(String),
}

fn panels(result: &FrontResult, selection: &Selection) -> Vec<Panel> {
    let objs: Vec<&str> = selection
        .objectives
        .iter()
        .map(|o| o.column.as_str())
        .collect();
    let k = objs.len();
    let mut pairs: Vec<(usize, String, Option<String>)> = Vec::new();
    let has = |c: &str| result.column(c).is_some();
    if k >= 2 {
        let colour = if k >= 3 {
            Some(objs[2].to_string())
        } else {
            ["tire_load_ratio", "travel_rms", "a_w_rms", "power_mean"]
                .into_iter()
                .find(|c| has(c) && !objs.contains(c))
                .map(str::to_string)
        };
        pairs.push((1, objs[1].to_string(), colour));
        if k >= 3 {
            pairs.push((2, objs[2].to_string(), Some(objs[1].to_string())));
        }
    } else {
        let y = selection
            .design_columns
            .iter()
            .find(|c| has(c))
            .cloned()
            .unwrap_or_else(|| objs[0].to_string());
        pairs.push((usize::MAX, y, None));
    }
    let stride = result.rows.len().div_ceil(MAX_FRONT_POINTS).max(1);
    let source = |c: &str| match objs.iter().position(|o| *o == c) {
        Some(j) => Plotted::Objective(j),
        None => Plotted::Column(c.to_string()),
    };
    let read = |r: &FrontRow, from: &Plotted| match from {
        Plotted::Objective(j) => r.objectives[*j],
        Plotted::Column(c) => result.value(r, c).unwrap_or(f64::NAN),
    };
    pairs
        .into_iter()
        .map(|(yj, y, colour)| {
            let y_from = source(&y);
            let colour_from = colour.as_deref().map(source);
            let front = result
                .rows
                .iter()
                .step_by(stride)
                .map(|r| {
                    let c = colour_from.as_ref().map_or(f64::NAN, |from| read(r, from));
                    (r.objectives[0], read(r, &y_from), c, r.refined)
                })
                .collect();
            let background = match (&result.background, yj) {
                (Some(b), j) if j != usize::MAX => {
                    let n = b.len() / k;
                    let step = n.div_ceil(MAX_BACKGROUND_POINTS).max(1);
                    (0..n)
                        .step_by(step)
                        .map(|i| (b[i * k], b[i * k + j]))
                        .collect()
                }
                _ => Vec::new(),
            };
            let baseline = selection
                .baseline_value(objs[0])
                .zip(selection.baseline_value(&y));
            let limits_on = |col: &str| -> Vec<(f64, String)> {
                selection
                    .constraints
                    .iter()
                    .filter_map(|nc| {
                        let (c, v) = super::limits::simple_limit(&nc.constraint, selection)?;
                        (c == col && v.is_finite()).then(|| (v, nc.constraint.text.clone()))
                    })
                    .collect()
            };
            Panel {
                x_limits: limits_on(objs[0]),
                y_limits: limits_on(&y),
                x: objs[0].to_string(),
                y,
                colour,
                front,
                background,
                baseline,
                thinned: stride,
            }
        })
        .collect()
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;

fn draw_panel(area: &Area<'_>, p: &Panel) -> Result<(), String> {
    let err = |e: DrawingAreaErrorKind<_>| format!("drawing pareto.svg: {e}");
    let (w, _) = area.dim_in_pixel();
    let (chart_area, bar_area) = area.split_horizontally(w.saturating_sub(110));
    // Zoomed to the front (and the baseline): the feasible rows behind it
    // are drawn where they fall inside.
    let xs = p.front.iter().map(|f| f.0).chain(p.baseline.map(|b| b.0));
    let ys = p.front.iter().map(|f| f.1).chain(p.baseline.map(|b| b.1));
    let xr = padded(range_of(xs).unwrap_or((0.0, 1.0)));
    let yr = padded(range_of(ys).unwrap_or((0.0, 1.0)));
    let legend_at = emptiest_corner(p, &xr, &yr);
    let caption = if p.thinned > 1 {
        format!("{} vs {} (every {}th front point)", p.y, p.x, p.thinned)
    } else {
        format!("{} vs {}", p.y, p.x)
    };
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(12)
        .caption(caption, ("sans-serif", 16))
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(xr.clone(), yr.clone())
        .map_err(err)?;
    let (fx, fy) = (tick_format(&xr), tick_format(&yr));
    let xfmt = |v: &f64| fx(*v);
    let yfmt = |v: &f64| fy(*v);
    chart
        .configure_mesh()
        .x_desc(column_label(&p.x))
        .y_desc(column_label(&p.y))
        .x_label_formatter(&xfmt)
        .y_label_formatter(&yfmt)
        .axis_desc_style(("sans-serif", 14))
        .label_style(("sans-serif", 12))
        .max_light_lines(2)
        .light_line_style(RGBColor(240, 240, 240))
        .bold_line_style(RGBColor(215, 215, 215))
        .draw()
        .map_err(err)?;
    let grey = RGBColor(175, 175, 175).mix(0.45);
    if !p.background.is_empty() {
        chart
            .draw_series(
                p.background
                    .iter()
                    .filter(|(x, y)| xr.contains(x) && yr.contains(y))
                    .map(|&(x, y)| Circle::new((x, y), 1, grey.filled())),
            )
            .map_err(err)?
            .label("feasible rows")
            .legend(move |(x, y)| Circle::new((x, y), 3, grey.filled()));
    }
    let c_range = range_of(p.front.iter().map(|f| f.2));
    let colour_of = |c: f64| match c_range {
        Some((lo, hi)) if c.is_finite() => {
            let t = if hi > lo { (c - lo) / (hi - lo) } else { 0.5 };
            viridis(t)
        }
        _ => RGBColor(60, 90, 160),
    };
    chart
        .draw_series(
            p.front
                .iter()
                .filter(|f| !f.3)
                .map(|&(x, y, c, _)| Circle::new((x, y), 3, colour_of(c).filled())),
        )
        .map_err(err)?
        .label("Pareto front")
        .legend(|(x, y)| Circle::new((x, y), 3, viridis(0.5).filled()));
    if p.front.iter().any(|f| f.3) {
        chart
            .draw_series(
                p.front
                    .iter()
                    .filter(|f| f.3)
                    .map(|&(x, y, _, _)| TriangleMarker::new((x, y), 6, BLACK.filled())),
            )
            .map_err(err)?
            .label("refined (off-grid)")
            .legend(|(x, y)| TriangleMarker::new((x, y), 5, BLACK.filled()));
    }
    if let Some((bx, by)) = p.baseline {
        chart
            .draw_series(std::iter::once(Cross::new(
                (bx, by),
                7,
                RED.stroke_width(2),
            )))
            .map_err(err)?
            .label("baseline design")
            .legend(|(x, y)| Cross::new((x, y), 5, RED.stroke_width(2)));
    }
    // Constraint limits inside the zoomed axes, dashed (the legend names
    // them; no text over the markers).
    let dashed = |a: (f64, f64), b: (f64, f64)| {
        DashedLineSeries::new(vec![a, b], 6, 4, RGBColor(200, 0, 0).stroke_width(2))
    };
    let mut labelled = false;
    for (v, text) in &p.x_limits {
        if xr.contains(v) {
            let s = chart
                .draw_series(dashed((*v, yr.start), (*v, yr.end)))
                .map_err(err)?;
            if !labelled {
                s.label(format!("limit: {text}")).legend(|(x, y)| {
                    PathElement::new(
                        vec![(x - 8, y), (x + 8, y)],
                        RGBColor(200, 0, 0).stroke_width(2),
                    )
                });
                labelled = true;
            }
        }
    }
    for (v, text) in &p.y_limits {
        if yr.contains(v) {
            let s = chart
                .draw_series(dashed((xr.start, *v), (xr.end, *v)))
                .map_err(err)?;
            s.label(format!("limit: {text}")).legend(|(x, y)| {
                PathElement::new(
                    vec![(x - 8, y), (x + 8, y)],
                    RGBColor(200, 0, 0).stroke_width(2),
                )
            });
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(160, 160, 160))
        .label_font(("sans-serif", 12))
        .position(legend_at)
        .draw()
        .map_err(err)?;
    if let (Some(name), Some((lo, hi))) = (&p.colour, c_range) {
        colour_bar(&bar_area, name, lo, hi).map_err(err)?;
    }
    Ok(())
}

/// The corner of the panel (a quarter of each axis) with the fewest points.
fn emptiest_corner(
    p: &Panel,
    xr: &std::ops::Range<f64>,
    yr: &std::ops::Range<f64>,
) -> SeriesLabelPosition {
    let pts = p
        .front
        .iter()
        .map(|f| (f.0, f.1))
        .chain(p.background.iter().copied());
    let (mut counts, w, h) = ([0usize; 4], xr.end - xr.start, yr.end - yr.start);
    for (x, y) in pts {
        let (tx, ty) = ((x - xr.start) / w, (y - yr.start) / h);
        let right = tx > 0.55;
        let left = tx < 0.45;
        let top = ty > 0.7;
        let bottom = ty < 0.3;
        for (i, hit) in [top && right, top && left, bottom && right, bottom && left]
            .into_iter()
            .enumerate()
        {
            counts[i] += hit as usize;
        }
    }
    let best = (0..4).min_by_key(|&i| counts[i]).unwrap_or(0);
    [
        SeriesLabelPosition::UpperRight,
        SeriesLabelPosition::UpperLeft,
        SeriesLabelPosition::LowerRight,
        SeriesLabelPosition::LowerLeft,
    ][best]
        .clone()
}

fn colour_bar(
    area: &Area<'_>,
    name: &str,
    lo: f64,
    hi: f64,
) -> Result<(), DrawingAreaErrorKind<std::io::Error>> {
    let (_, h) = area.dim_in_pixel();
    let top = 60i32;
    let bottom = h as i32 - 70;
    let (x0, x1) = (10i32, 30i32);
    let steps = 60;
    for s in 0..steps {
        let t0 = s as f64 / steps as f64;
        let t1 = (s + 1) as f64 / steps as f64;
        let y0 = bottom - ((bottom - top) as f64 * t1).round() as i32;
        let y1 = bottom - ((bottom - top) as f64 * t0).round() as i32;
        area.draw(&Rectangle::new(
            [(x0, y0), (x1, y1)],
            viridis((t0 + t1) / 2.0).filled(),
        ))?;
    }
    area.draw(&Rectangle::new(
        [(x0, top), (x1, bottom)],
        BLACK.stroke_width(1),
    ))?;
    let font = ("sans-serif", 11).into_font();
    let unit = column_unit(name)
        .map(|u| format!(" ({u})"))
        .unwrap_or_default();
    area.draw(&Text::new(
        format!("{name}{unit}"),
        (2, top - 22),
        font.clone(),
    ))?;
    area.draw(&Text::new(short(hi), (x1 + 4, top - 4), font.clone()))?;
    area.draw(&Text::new(short(lo), (x1 + 4, bottom - 6), font))?;
    Ok(())
}

/// The SVG picture of a front.
pub fn front_svg(
    result: &FrontResult,
    selection: &Selection,
    title: &str,
) -> Result<String, String> {
    let panels = panels(result, selection);
    let heading = heading(result, title);
    // The panels are drawn side by side, each on a picture of its own with
    // the same background and title, and their elements put together
    // after that common part: the bytes one picture with every panel
    // gives (SVG elements are written one after another, each on its own).
    let (common, drawn) = rayon::join(
        || draw_picture(&panels, &heading, Drawn::Common),
        || {
            (0..panels.len())
                .into_par_iter()
                .map(|i| draw_picture(&panels, &heading, Drawn::Panel(i)))
                .collect::<Result<Vec<_>, String>>()
        },
    );
    match assemble(&common?, &drawn?) {
        Some(svg) => Ok(svg),
        // Not the layout assumed: the whole picture drawn at once.
        None => draw_picture(&panels, &heading, Drawn::All),
    }
}

/// The picture's title line.
fn heading(result: &FrontResult, title: &str) -> String {
    let c = &result.counts;
    format!(
        "{title}: {} front points of {} rows ({} unstable, {} infeasible)",
        result.rows.len(),
        c.rows,
        c.unstable + c.missing,
        c.infeasible
    )
}

/// The picture made of the `common` part (background and title) and the
/// pictures of one panel each, or None if they do not all begin with the
/// common part and end as a picture ends.
fn assemble(common: &str, drawn: &[String]) -> Option<String> {
    let prefix = common.strip_suffix(SVG_END)?;
    let mut svg = String::with_capacity(drawn.iter().map(String::len).sum());
    svg.push_str(prefix);
    for part in drawn {
        svg.push_str(part.strip_prefix(prefix)?.strip_suffix(SVG_END)?);
    }
    svg.push_str(SVG_END);
    Some(svg)
}

/// How the SVG backend ends a picture.
const SVG_END: &str = "</svg>\n";

/// Which panels [`draw_picture`] draws.
#[derive(Clone, Copy, PartialEq)]
enum Drawn {
    /// None: the background and the title only.
    Common,
    /// The one of this index.
    Panel(usize),
    /// Every one.
    All,
}

/// The picture's background and title, and the panels `drawn`.
fn draw_picture(panels: &[Panel], heading: &str, drawn: Drawn) -> Result<String, String> {
    let width = 720 * panels.len() as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, 560)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<_>| format!("drawing pareto.svg: {e}");
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(heading, ("sans-serif", 18)).map_err(err)?;
        let areas = root.split_evenly((1, panels.len()));
        for (i, (area, panel)) in areas.iter().zip(panels).enumerate() {
            if drawn == Drawn::All || drawn == Drawn::Panel(i) {
                draw_panel(area, panel)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pareto::{Counts, Sense};

    /// A front of `n` rows over columns a, b, c (c maximised) and x.
    fn front(n: usize) -> FrontResult {
        let rows = (0..n)
            .map(|i| {
                let t = i as f64 / n as f64;
                let v = [t, 1.0 - t * t, 0.5 + t, 10.0 * t];
                let mut record = csv::ByteRecord::new();
                for x in v {
                    record.push_field(x.to_string().as_bytes());
                }
                FrontRow {
                    id: i as u64,
                    record,
                    objectives: v[..3].to_vec(),
                    refined: i % 7 == 0,
                }
            })
            .collect();
        FrontResult {
            header: ["a", "b", "c", "x"].map(String::from).to_vec(),
            rows,
            counts: Counts {
                rows: 2 * n as u64,
                feasible: n as u64,
                ..Counts::default()
            },
            background: None,
            refined_column: true,
        }
    }

    #[test]
    fn panels_drawn_apart_assemble_into_the_picture_drawn_at_once() {
        let header: Vec<String> = ["a", "b", "c", "x"].map(String::from).to_vec();
        let senses = [
            vec![("a".to_string(), Sense::Minimize)],
            vec![
                ("a".to_string(), Sense::Minimize),
                ("b".to_string(), Sense::Minimize),
            ],
            vec![
                ("a".to_string(), Sense::Minimize),
                ("b".to_string(), Sense::Minimize),
                ("c".to_string(), Sense::Maximize),
            ],
        ];
        for objectives in &senses {
            let selection = Selection::for_csv(&header, objectives, &[]).unwrap();
            let result = front(300);
            let panels = panels(&result, &selection);
            let heading = heading(&result, "t");
            let whole = draw_picture(&panels, &heading, Drawn::All).unwrap();
            let common = draw_picture(&panels, &heading, Drawn::Common).unwrap();
            let drawn: Vec<String> = (0..panels.len())
                .map(|i| draw_picture(&panels, &heading, Drawn::Panel(i)).unwrap())
                .collect();
            let assembled = assemble(&common, &drawn).expect("the layout assumed");
            let k = objectives.len();
            assert!(assembled == whole, "{k} objectives: assembled");
            let svg = front_svg(&result, &selection, "t").unwrap();
            assert!(svg == whole, "{k} objectives: front_svg");
            assert!(whole.matches("<circle").count() >= 200, "{k} objectives");
        }
    }
}
