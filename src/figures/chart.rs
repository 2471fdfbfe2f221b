//! A small SVG chart writer: panels of lines and markers on linear or
//! logarithmic axes, with limit lines, shaded intervals, a legend beside
//! the plot area (never over the data) and an optional colour scale.
//!
//! Tick labels are formatted with as many digits as it takes to make them
//! distinct, so no label appears twice. Series get a colour, a marker shape
//! and a dash pattern of their own, and earlier series are drawn wider, so
//! lines that coincide stay distinguishable. The SVG has no external
//! references (it can be inlined in an HTML page) and no `id`s.

use std::fmt::Write as _;

/// Colour-blind-safe palette (Okabe–Ito, black last).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
];

const DASHES: [&str; 4] = ["", "7 3", "2 2", "9 3 2 3"];

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    None,
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
    Plus,
}

const MARKERS: [Marker; 6] = [
    Marker::Circle,
    Marker::Square,
    Marker::Triangle,
    Marker::Diamond,
    Marker::Cross,
    Marker::Plus,
];

/// One axis of a panel.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Axis {
    pub label: String,
    pub log: bool,
    /// Fixed range (else the data's, padded).
    pub range: Option<[f64; 2]>,
}

/// A line and/or markers.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend entry (empty: none).
    pub name: String,
    pub points: Vec<[f64; 2]>,
    pub line: bool,
    pub marker: Marker,
    pub color: String,
    pub dash: String,
    pub width: f64,
    /// Per-point values mapped to the panel's colour scale (overrides
    /// `color` for markers).
    pub shades: Option<Vec<f64>>,
    pub opacity: f64,
}

impl Series {
    /// Series number `i` of a panel in the default style: its own colour,
    /// marker and dash; earlier series wider.
    pub fn styled(i: usize, name: impl Into<String>, points: Vec<[f64; 2]>, line: bool) -> Series {
        Series {
            name: name.into(),
            points,
            line,
            marker: MARKERS[i % MARKERS.len()],
            color: PALETTE[i % PALETTE.len()].into(),
            dash: if line {
                DASHES[i % DASHES.len()].into()
            } else {
                String::new()
            },
            width: (3.2 - 0.4 * i as f64).max(1.2),
            shades: None,
            opacity: 1.0,
        }
    }
}

/// A reference line: horizontal (`y = value`) or vertical (`x = value`).
#[derive(Debug, Clone, PartialEq)]
pub struct Limit {
    pub vertical: bool,
    pub value: f64,
    pub label: String,
}

/// A shaded interval `[lo, hi]` in x over a y range (e.g. a feasible
/// interval of one band).
#[derive(Debug, Clone, PartialEq)]
pub struct Shade {
    pub x: [f64; 2],
    pub y: [f64; 2],
    pub color: String,
}

/// One plot area.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub limits: Vec<Limit>,
    pub shades: Vec<Shade>,
    /// Colour scale of the series' `shades`: label and range.
    pub color_scale: Option<(String, [f64; 2])>,
    /// Heading of the legend (e.g. the column whose values name the lines).
    pub legend_title: String,
}

/// Most characters of a legend entry (longer ones are shortened with …).
const LEGEND_CHARS: usize = 40;

fn fit(text: &str, n: usize) -> String {
    if text.chars().count() <= n {
        return text.to_string();
    }
    let head: String = text.chars().take(n - 1).collect();
    format!("{head}…")
}

/// Panels in a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub title: String,
    pub panels: Vec<Panel>,
    pub columns: usize,
    /// Width and height of one panel's plot area, px.
    pub plot_size: [f64; 2],
    /// Notes printed under the title.
    pub notes: Vec<String>,
}

const LEFT: f64 = 78.0;
const BOTTOM: f64 = 46.0;
const TOP: f64 = 30.0;
const RIGHT: f64 = 18.0;
const LEGEND: f64 = 110.0;
const SCALE: f64 = 70.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A viridis-like ramp, `t` in [0, 1].
pub fn ramp(t: f64) -> String {
    let stops = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (stops.len() - 1) as f64;
    let i = (x.floor() as usize).min(stops.len() - 2);
    let f = x - i as f64;
    let (a, b) = (stops[i], stops[i + 1]);
    let c = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    format!("#{:02x}{:02x}{:02x}", c(a.0, b.0), c(a.1, b.1), c(a.2, b.2))
}

/// Formats numbers with the fewest significant digits (at least 1, at
/// most 12) that make every label distinct.
pub fn tick_labels(values: &[f64]) -> Vec<String> {
    for digits in 1..=12 {
        let labels: Vec<String> = values.iter().map(|v| number(*v, digits)).collect();
        let mut sorted = labels.clone();
        sorted.sort();
        sorted.dedup();
        if sorted.len() == labels.len() {
            return labels;
        }
    }
    values.iter().map(|v| number(*v, 12)).collect()
}

/// `v` with `digits` significant digits, plain for 1e-3..1e5, else
/// scientific.
pub fn number(v: f64, digits: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if (-3..5).contains(&mag) {
        let decimals = (digits as i32 - 1 - mag).max(0) as usize;
        let s = format!("{v:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        let s = format!("{:.*e}", digits.saturating_sub(1), v);
        // 1.50e3 -> 1.5e3
        match s.split_once('e') {
            Some((m, e)) if m.contains('.') => {
                format!("{}e{e}", m.trim_end_matches('0').trim_end_matches('.'))
            }
            _ => s,
        }
    }
}

/// Tick positions for `[lo, hi]` (data units).
pub fn ticks(lo: f64, hi: f64, log: bool) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    if log {
        let (a, b) = (lo.log10(), hi.log10());
        let mut out = Vec::new();
        let mults: &[f64] = if b - a < 1.2 {
            &[1.0, 2.0, 3.0, 5.0]
        } else if b - a < 3.5 {
            &[1.0, 2.0, 5.0]
        } else {
            &[1.0]
        };
        let step = ((b - a) / 8.0).ceil().max(1.0) as i32;
        let mut e = a.floor() as i32;
        while (e as f64) <= b.ceil() {
            for m in mults {
                let v = m * 10f64.powi(e);
                if v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9) {
                    out.push(v);
                }
            }
            e += step;
        }
        if out.len() < 2 {
            return ticks(lo, hi, false);
        }
        return out;
    }
    let raw = (hi - lo) / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut v = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while v <= hi + step * 1e-9 {
        out.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
        v += step;
    }
    out
}

/// Data range of one axis over the panel's drawable values, padded.
fn range_of(values: impl Iterator<Item = f64>, axis: &Axis) -> [f64; 2] {
    if let Some(r) = axis.range {
        return r;
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        if v.is_finite() && (!axis.log || v > 0.0) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    if !lo.is_finite() {
        return if axis.log { [1.0, 10.0] } else { [0.0, 1.0] };
    }
    if axis.log {
        let (a, b) = (lo.log10(), hi.log10());
        let pad = ((b - a) * 0.04).max(0.02);
        return [10f64.powf(a - pad), 10f64.powf(b + pad)];
    }
    // Constant up to rounding (e.g. the white-road power ceiling): a flat
    // line in a ±5 % band, not a zoom into the last digits.
    if hi - lo <= 1e-9 * lo.abs().max(hi.abs()).max(f64::MIN_POSITIVE) {
        let d = if lo == 0.0 { 1.0 } else { lo.abs() * 0.05 };
        return [lo - d, hi + d];
    }
    let pad = (hi - lo) * 0.05;
    [lo - pad, hi + pad]
}

struct Map {
    x0: f64,
    y0: f64,
    w: f64,
    h: f64,
    xr: [f64; 2],
    yr: [f64; 2],
    xlog: bool,
    ylog: bool,
}

impl Map {
    fn t(v: f64, r: [f64; 2], log: bool) -> f64 {
        if log {
            (v.log10() - r[0].log10()) / (r[1].log10() - r[0].log10())
        } else {
            (v - r[0]) / (r[1] - r[0])
        }
    }
    fn x(&self, v: f64) -> f64 {
        self.x0 + self.w * Map::t(v, self.xr, self.xlog)
    }
    fn y(&self, v: f64) -> f64 {
        self.y0 + self.h * (1.0 - Map::t(v, self.yr, self.ylog))
    }
    fn ok(&self, p: [f64; 2]) -> bool {
        p[0].is_finite()
            && p[1].is_finite()
            && (!self.xlog || p[0] > 0.0)
            && (!self.ylog || p[1] > 0.0)
            && p[0] >= self.xr[0]
            && p[0] <= self.xr[1]
            && p[1] >= self.yr[0]
            && p[1] <= self.yr[1]
    }
}

fn marker(svg: &mut String, m: Marker, x: f64, y: f64, color: &str, opacity: f64) {
    let r = 3.6;
    let style =
        format!("fill=\"none\" stroke=\"{color}\" stroke-width=\"1.4\" opacity=\"{opacity}\"");
    let _ = match m {
        Marker::None => Ok(()),
        Marker::Circle => write!(
            svg,
            "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"{r}\" {style}/>"
        ),
        Marker::Square => write!(
            svg,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" {style}/>",
            x - r * 0.85,
            y - r * 0.85,
            r * 1.7,
            r * 1.7
        ),
        Marker::Triangle => write!(
            svg,
            "<path d=\"M{x:.1} {:.1}L{:.1} {:.1}L{:.1} {:.1}Z\" {style}/>",
            y - r,
            x + r,
            y + r * 0.8,
            x - r,
            y + r * 0.8
        ),
        Marker::Diamond => write!(
            svg,
            "<path d=\"M{x:.1} {:.1}L{:.1} {y:.1}L{x:.1} {:.1}L{:.1} {y:.1}Z\" {style}/>",
            y - r,
            x + r,
            y + r,
            x - r
        ),
        Marker::Cross => write!(
            svg,
            "<path d=\"M{:.1} {:.1}L{:.1} {:.1}M{:.1} {:.1}L{:.1} {:.1}\" {style}/>",
            x - r,
            y - r,
            x + r,
            y + r,
            x - r,
            y + r,
            x + r,
            y - r
        ),
        Marker::Plus => write!(
            svg,
            "<path d=\"M{:.1} {y:.1}L{:.1} {y:.1}M{x:.1} {:.1}L{x:.1} {:.1}\" {style}/>",
            x - r,
            x + r,
            y - r,
            y + r
        ),
    };
}

fn filled_dot(svg: &mut String, x: f64, y: f64, color: &str, opacity: f64) {
    let _ = write!(
        svg,
        "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"3\" fill=\"{color}\" fill-opacity=\"{opacity}\" stroke=\"none\"/>"
    );
}

impl Panel {
    fn legend_width(&self) -> f64 {
        let chars = self
            .series
            .iter()
            .map(|s| s.name.chars().count())
            .chain(self.limits.iter().map(|l| l.label.chars().count()))
            .chain(std::iter::once(
                self.legend_title.chars().count().saturating_sub(4),
            ))
            .max()
            .unwrap_or(0)
            .min(LEGEND_CHARS);
        let named = self.series.iter().any(|s| !s.name.is_empty()) || !self.limits.is_empty();
        let legend = if named {
            LEGEND.max(40.0 + 6.2 * chars as f64)
        } else {
            0.0
        };
        legend
            + if self.color_scale.is_some() {
                SCALE
            } else {
                0.0
            }
    }

    fn render(&self, svg: &mut String, ox: f64, oy: f64, size: [f64; 2]) {
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p[0]))
            .chain(self.limits.iter().filter(|l| l.vertical).map(|l| l.value));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p[1]))
            .chain(self.limits.iter().filter(|l| !l.vertical).map(|l| l.value));
        let m = Map {
            x0: ox + LEFT,
            y0: oy + TOP,
            w: size[0],
            h: size[1],
            xr: range_of(xs, &self.x),
            yr: range_of(ys, &self.y),
            xlog: self.x.log,
            ylog: self.y.log,
        };
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"13\" font-weight=\"bold\" text-anchor=\"middle\">{}</text>",
            m.x0 + m.w / 2.0,
            oy + 18.0,
            esc(&self.title)
        );
        let _ = write!(
            svg,
            "<rect x=\"{:.1}\" y=\"{:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"#fff\" stroke=\"#444\"/>",
            m.x0, m.y0, m.w, m.h
        );
        for s in &self.shades {
            let (x1, x2) = (m.x(s.x[0].max(m.xr[0])), m.x(s.x[1].min(m.xr[1])));
            let (y1, y2) = (m.y(s.y[1].min(m.yr[1])), m.y(s.y[0].max(m.yr[0])));
            if x2 > x1 && y2 > y1 {
                let _ = write!(
                    svg,
                    "<rect x=\"{x1:.1}\" y=\"{y1:.1}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"{}\" fill-opacity=\"0.35\" stroke=\"none\"/>",
                    x2 - x1,
                    y2 - y1,
                    s.color
                );
            }
        }
        // Ticks and grid.
        let xt = ticks(m.xr[0], m.xr[1], m.xlog);
        for (v, label) in xt.iter().zip(tick_labels(&xt)) {
            let x = m.x(*v);
            let _ = write!(
                svg,
                "<line x1=\"{x:.1}\" y1=\"{:.1}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#ddd\"/><text x=\"{x:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"middle\">{}</text>",
                m.y0,
                m.y0 + m.h,
                m.y0 + m.h + 14.0,
                esc(&label)
            );
        }
        let yt = ticks(m.yr[0], m.yr[1], m.ylog);
        for (v, label) in yt.iter().zip(tick_labels(&yt)) {
            let y = m.y(*v);
            let _ = write!(
                svg,
                "<line x1=\"{:.1}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#ddd\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\" text-anchor=\"end\">{}</text>",
                m.x0,
                m.x0 + m.w,
                m.x0 - 5.0,
                y + 4.0,
                esc(&label)
            );
        }
        let _ = write!(
            svg,
            "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"12\" text-anchor=\"middle\">{}</text>",
            m.x0 + m.w / 2.0,
            m.y0 + m.h + 34.0,
            esc(&self.x.label)
        );
        let (lx, ly) = (ox + 16.0, m.y0 + m.h / 2.0);
        let _ = write!(
            svg,
            "<text x=\"{lx:.1}\" y=\"{ly:.1}\" font-size=\"12\" text-anchor=\"middle\" transform=\"rotate(-90 {lx:.1} {ly:.1})\">{}</text>",
            esc(&self.y.label)
        );
        // Data, clipped to the plot area by dropping points outside it.
        for s in &self.series {
            if s.line {
                let mut d = String::new();
                let mut pen = false;
                for p in &s.points {
                    if m.ok(*p) {
                        let _ = write!(
                            d,
                            "{}{:.1} {:.1}",
                            if pen { "L" } else { "M" },
                            m.x(p[0]),
                            m.y(p[1])
                        );
                        pen = true;
                    } else {
                        pen = false;
                    }
                }
                if !d.is_empty() {
                    let dash = if s.dash.is_empty() {
                        String::new()
                    } else {
                        format!(" stroke-dasharray=\"{}\"", s.dash)
                    };
                    let _ = write!(
                        svg,
                        "<path d=\"{d}\" fill=\"none\" stroke=\"{}\" stroke-width=\"{:.1}\" stroke-opacity=\"{}\"{dash}/>",
                        s.color, s.width, s.opacity
                    );
                }
            }
            for (i, p) in s.points.iter().enumerate() {
                if !m.ok(*p) {
                    continue;
                }
                match (&s.shades, &self.color_scale) {
                    (Some(sh), Some((_, r))) => {
                        let t = (sh[i] - r[0]) / (r[1] - r[0]).max(f64::MIN_POSITIVE);
                        filled_dot(svg, m.x(p[0]), m.y(p[1]), &ramp(t), s.opacity)
                    }
                    _ => marker(svg, s.marker, m.x(p[0]), m.y(p[1]), &s.color, s.opacity),
                }
            }
        }
        for l in &self.limits {
            let (x1, y1, x2, y2) = if l.vertical {
                (m.x(l.value), m.y0, m.x(l.value), m.y0 + m.h)
            } else {
                (m.x0, m.y(l.value), m.x0 + m.w, m.y(l.value))
            };
            if x1.is_finite()
                && y1.is_finite()
                && x1 >= m.x0 - 0.5
                && x1 <= m.x0 + m.w + 0.5
                && y1 >= m.y0 - 0.5
                && y1 <= m.y0 + m.h + 0.5
            {
                let _ = write!(
                    svg,
                    "<line x1=\"{x1:.1}\" y1=\"{y1:.1}\" x2=\"{x2:.1}\" y2=\"{y2:.1}\" stroke=\"#c00\" stroke-width=\"1.5\" stroke-dasharray=\"5 4\"/>"
                );
            }
        }
        // Legend beside the plot area.
        let mut ly = m.y0 + 6.0;
        let lx = m.x0 + m.w + 12.0;
        if !self.legend_title.is_empty() {
            let _ = write!(
                svg,
                "<text x=\"{lx:.1}\" y=\"{:.1}\" font-size=\"11\" font-weight=\"bold\">{}</text>",
                ly + 4.0,
                esc(&fit(&self.legend_title, LEGEND_CHARS + 4))
            );
            ly += 16.0;
        }
        for s in self.series.iter().filter(|s| !s.name.is_empty()) {
            if s.line {
                let dash = if s.dash.is_empty() {
                    String::new()
                } else {
                    format!(" stroke-dasharray=\"{}\"", s.dash)
                };
                let _ = write!(
                    svg,
                    "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"{}\" stroke-width=\"{:.1}\"{dash}/>",
                    lx + 24.0,
                    s.color,
                    s.width
                );
            }
            marker(svg, s.marker, lx + 12.0, ly, &s.color, 1.0);
            let _ = write!(
                svg,
                "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{}</text>",
                lx + 30.0,
                ly + 4.0,
                esc(&fit(&s.name, LEGEND_CHARS))
            );
            ly += 16.0;
        }
        for l in &self.limits {
            let _ = write!(
                svg,
                "<line x1=\"{lx:.1}\" y1=\"{ly:.1}\" x2=\"{:.1}\" y2=\"{ly:.1}\" stroke=\"#c00\" stroke-width=\"1.5\" stroke-dasharray=\"5 4\"/><text x=\"{:.1}\" y=\"{:.1}\" font-size=\"11\">{}</text>",
                lx + 24.0,
                lx + 30.0,
                ly + 4.0,
                esc(&fit(&l.label, LEGEND_CHARS))
            );
            ly += 16.0;
        }
        if let Some((label, r)) = &self.color_scale {
            let sx = m.x0 + m.w + self.legend_width() - SCALE + 8.0;
            let n = 32;
            for i in 0..n {
                let t = i as f64 / (n - 1) as f64;
                let y = m.y0 + m.h * (1.0 - (i + 1) as f64 / n as f64);
                let _ = write!(
                    svg,
                    "<rect x=\"{sx:.1}\" y=\"{y:.1}\" width=\"12\" height=\"{:.2}\" fill=\"{}\" stroke=\"none\"/>",
                    m.h / n as f64 + 0.5,
                    ramp(t)
                );
            }
            let vals = [r[0], (r[0] + r[1]) / 2.0, r[1]];
            for (v, text) in vals.iter().zip(tick_labels(&vals)) {
                let y = m.y0 + m.h * (1.0 - (v - r[0]) / (r[1] - r[0]).max(f64::MIN_POSITIVE));
                let _ = write!(
                    svg,
                    "<text x=\"{:.1}\" y=\"{:.1}\" font-size=\"10\">{}</text>",
                    sx + 15.0,
                    y + 4.0,
                    esc(&text)
                );
            }
            let (tx, ty) = (sx + 58.0, m.y0 + m.h / 2.0);
            let _ = write!(
                svg,
                "<text x=\"{tx:.1}\" y=\"{ty:.1}\" font-size=\"11\" text-anchor=\"middle\" transform=\"rotate(-90 {tx:.1} {ty:.1})\">{}</text>",
                esc(label)
            );
        }
    }
}

impl Figure {
    /// The figure as an SVG document.
    pub fn render(&self) -> String {
        let cols = self.columns.max(1).min(self.panels.len().max(1));
        let rows = self.panels.len().div_ceil(cols).max(1);
        let legend = self
            .panels
            .iter()
            .map(Panel::legend_width)
            .fold(0.0, f64::max);
        let cell_w = LEFT + self.plot_size[0] + RIGHT + legend;
        let cell_h = TOP + self.plot_size[1] + BOTTOM;
        let head = 30.0 + 16.0 * self.notes.len() as f64;
        let (w, h) = (
            cell_w * cols as f64 + 10.0,
            head + cell_h * rows as f64 + 10.0,
        );
        let mut svg = format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\" font-family=\"sans-serif\">"
        );
        let _ = write!(
            svg,
            "<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/><text x=\"10\" y=\"20\" font-size=\"15\" font-weight=\"bold\">{}</text>",
            esc(&self.title)
        );
        for (i, n) in self.notes.iter().enumerate() {
            let _ = write!(
                svg,
                "<text x=\"10\" y=\"{:.0}\" font-size=\"11\" fill=\"#333\">{}</text>",
                38.0 + 16.0 * i as f64,
                esc(n)
            );
        }
        for (i, p) in self.panels.iter().enumerate() {
            let (r, c) = (i / cols, i % cols);
            p.render(
                &mut svg,
                c as f64 * cell_w,
                head + r as f64 * cell_h,
                self.plot_size,
            );
        }
        svg.push_str("</svg>\n");
        svg
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_are_distinct() {
        let t = ticks(0.0, 1.0, false);
        assert_eq!(t, vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
        assert_eq!(tick_labels(&t), vec!["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        let t = ticks(100.0, 100.5, false);
        let l = tick_labels(&t);
        let mut d = l.clone();
        d.dedup();
        assert_eq!(d.len(), l.len(), "{l:?}");
        let t = ticks(5.0, 200.0, true);
        assert!(t.contains(&10.0) && t.contains(&100.0), "{t:?}");
        assert_eq!(number(1500000.0, 2), "1.5e6");
        assert_eq!(number(0.000012, 2), "1.2e-5");
    }

    #[test]
    fn renders_a_closed_svg_without_ids() {
        let mut p = Panel {
            title: "t <1>".into(),
            ..Panel::default()
        };
        p.series
            .push(Series::styled(0, "a", vec![[1.0, 2.0], [2.0, 3.0]], true));
        p.series
            .push(Series::styled(1, "b", vec![[1.0, 2.0], [2.0, 3.0]], true));
        p.limits.push(Limit {
            vertical: false,
            value: 2.5,
            label: "limit".into(),
        });
        let f = Figure {
            title: "x".into(),
            panels: vec![p],
            columns: 1,
            plot_size: [300.0, 200.0],
            notes: vec![],
        };
        let svg = f.render();
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("t &lt;1&gt;"));
        assert!(!svg.contains(" id="));
        assert!(
            svg.contains("stroke-dasharray=\"7 3\""),
            "the second line is dashed"
        );
    }
}
