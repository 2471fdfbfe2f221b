//! The report's SVG figures (plotters, SVG backend: text is written as
//! `<text>` elements and sized without fonts, so the files depend only on
//! the data). Log axes are drawn as log10-transformed linear axes with
//! ticks at the decades (and at 2 and 5 when a decade or less is shown).

use super::numbers::sig;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

/// One curve.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
    /// Index into the palette.
    pub color: usize,
    pub dashed: bool,
}

/// One panel: axes, curves, marked x values and labelled points.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Panel {
    pub title: String,
    pub x_desc: String,
    pub y_desc: String,
    pub x_log: bool,
    pub y_log: bool,
    pub series: Vec<Series>,
    /// Vertical dashed lines with a label at the top.
    pub vlines: Vec<(f64, String)>,
    /// Circled points with a label beside them.
    pub markers: Vec<(f64, f64, String)>,
    /// A horizontal line (e.g. zero net power).
    pub hline: Option<f64>,
    /// The legend in the lower left corner instead of the upper left.
    pub legend_lower: bool,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(90, 90, 90),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// "Nice" linear ticks over `[lo, hi]`.
fn linear_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| span / s <= 8.0)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// Ticks of a log axis over log10 values `[lo, hi]`, as log10 values.
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mantissas: &[f64] = if hi - lo <= 1.3 {
        &[1.0, 2.0, 5.0]
    } else if hi - lo <= 2.5 {
        &[1.0, 3.0]
    } else {
        &[1.0]
    };
    let mut out = Vec::new();
    for d in (lo.floor() as i64)..=(hi.ceil() as i64) {
        for m in mantissas {
            let t = d as f64 + m.log10();
            if t >= lo - 1e-12 && t <= hi + 1e-12 {
                out.push(t);
            }
        }
    }
    out
}

/// The drawn range of `values` (already transformed), padded.
fn range(values: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return (0.0, 1.0);
    }
    let pad = if log { 0.04 } else { 0.05 } * (hi - lo).max(1e-12);
    (lo - pad, hi + pad)
}

fn tick_label(v: f64, log: bool) -> String {
    let x = if log { 10f64.powf(v) } else { v };
    let s = sig(x, 3);
    if s.contains('.') && !s.contains('e') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// A linear axis over `[lo, hi]` with the given ticks (log axes are drawn
/// on log10 values). plotters' own key-point wrapper has no label
/// formatter, so the mesh could not be drawn with it.
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let t = (value - self.lo) / (self.hi - self.lo);
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

fn axis(lo: f64, hi: f64, log: bool) -> Axis {
    let ticks = if log {
        log_ticks(lo, hi)
    } else {
        linear_ticks(lo, hi)
    };
    Axis { lo, hi, ticks }
}

fn tx(v: f64, log: bool) -> f64 {
    if log {
        if v > 0.0 {
            v.log10()
        } else {
            f64::NAN
        }
    } else {
        v
    }
}

/// Draws `panels` stacked vertically, `width` × `height` pixels each.
pub fn svg(panels: &[Panel], width: u32, height: u32) -> Result<String, String> {
    let mut text = String::new();
    {
        let total = height * panels.len() as u32;
        let root = SVGBackend::with_string(&mut text, (width, total)).into_drawing_area();
        let e = |e: DrawingAreaErrorKind<_>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let areas = root.split_evenly((panels.len(), 1));
        for (area, p) in areas.iter().zip(panels) {
            draw_panel(area, p)?;
        }
        root.present().map_err(e)?;
    }
    Ok(text)
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    p: &Panel,
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let xs = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| tx(q.0, p.x_log)));
    let ys = p
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|q| tx(q.1, p.y_log)))
        .chain(p.hline.map(|h| tx(h, p.y_log)))
        .chain(p.markers.iter().map(|m| tx(m.1, p.y_log)));
    let (x0, x1) = range(xs, p.x_log);
    let (y0, y1) = range(ys, p.y_log);
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(42)
        .y_label_area_size(70)
        .build_cartesian_2d(axis(x0, x1, p.x_log), axis(y0, y1, p.y_log))
        .map_err(e)?;
    let (xl, yl) = (p.x_log, p.y_log);
    chart
        .configure_mesh()
        .light_line_style(TRANSPARENT)
        .bold_line_style(BLACK.mix(0.12))
        .x_label_formatter(&|v| tick_label(*v, xl))
        .y_label_formatter(&|v| tick_label(*v, yl))
        .x_desc(p.x_desc.as_str())
        .y_desc(p.y_desc.as_str())
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 14))
        .draw()
        .map_err(e)?;
    if let Some(h) = p.hline {
        let y = tx(h, yl);
        chart
            .draw_series(LineSeries::new(
                vec![(x0, y), (x1, y)],
                BLACK.mix(0.6).stroke_width(1),
            ))
            .map_err(e)?;
    }
    for (x, label) in &p.vlines {
        let x = tx(*x, xl);
        let grey = RGBColor(110, 110, 110);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x, y0), (x, y1)],
                6,
                4,
                grey.stroke_width(1),
            ))
            .map_err(e)?;
        chart
            .draw_series(std::iter::once(Text::new(
                label.clone(),
                (x, y1),
                ("sans-serif", 12).into_font().color(&grey),
            )))
            .map_err(e)?;
    }
    for s in &p.series {
        let c = color(s.color);
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .map(|q| (tx(q.0, xl), tx(q.1, yl)))
            .filter(|q| q.0.is_finite() && q.1.is_finite())
            .collect();
        let style = c.stroke_width(2);
        let drawn = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, style))
                .map_err(e)?
        } else {
            chart.draw_series(LineSeries::new(pts, style)).map_err(e)?
        };
        let dashed = s.dashed;
        drawn.label(s.label.as_str()).legend(move |(x, y)| {
            // Two segments with a gap for a dashed curve, one line otherwise.
            let (a, b) = if dashed { (9, 13) } else { (22, 0) };
            EmptyElement::at((x, y))
                + PathElement::new(vec![(0, 0), (a, 0)], c.stroke_width(2))
                + PathElement::new(vec![(b, 0), (22, 0)], c.stroke_width(2))
        });
    }
    for (x, y, label) in &p.markers {
        let at = (tx(*x, xl), tx(*y, yl));
        chart
            .draw_series(std::iter::once(Circle::new(at, 5, BLACK.stroke_width(2))))
            .map_err(e)?;
        // Above the point; to its left in the right third of the axis.
        let right = at.0 > x0 + 0.7 * (x1 - x0);
        let (h, text) = if right {
            (HPos::Right, format!("{label}  "))
        } else {
            (HPos::Left, format!("  {label}"))
        };
        let font = TextStyle::from(("sans-serif", 13).into_font()).pos(Pos::new(h, VPos::Bottom));
        chart
            .draw_series(std::iter::once(Text::new(text, at, font)))
            .map_err(e)?;
    }
    chart
        .configure_series_labels()
        .position(if p.legend_lower {
            SeriesLabelPosition::LowerLeft
        } else {
            SeriesLabelPosition::UpperLeft
        })
        .border_style(BLACK.mix(0.5))
        .background_style(WHITE.mix(0.9))
        .label_font(("sans-serif", 13))
        .draw()
        .map_err(e)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks() {
        assert_eq!(linear_ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        // 1.6 decades: ticks at 1, 3 and 10.
        let t = log_ticks(-0.31, 1.31);
        assert_eq!(t.len(), 3);
        assert_eq!(tick_label(t[1], true), "3");
    }
}
