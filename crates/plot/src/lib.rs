//! # sedof-plot
//!
//! Minimal SVG charts (lines, dashed lines, markers) with labelled axes, nice ticks and a
//! legend: enough for validation reports and figure reproductions, with deterministic
//! output (same data, same bytes).
//!
//! ```
//! use sedof_plot::{Chart, Series, Style};
//! let mut c = Chart::new("Hill curve", "F_M (N)", "-dl_M/dt (m/s)");
//! c.push(Series::new("model", vec![(0.0, 0.15), (15.0, 0.04), (30.0, 0.0)], Style::Line));
//! let svg = c.to_svg();
//! assert!(svg.starts_with("<svg") && svg.contains("F_M (N)"));
//! ```

#![warn(missing_docs)]

use std::fmt::Write;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Style {
    /// Solid line.
    Line,
    /// Dashed line.
    Dashed,
    /// Dotted line.
    Dotted,
    /// Dash-dotted line.
    DashDot,
    /// Circles at the points, no line.
    Markers,
}

/// One data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points `(x, y)`; non-finite points are skipped (and break a line).
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: Style,
    /// Colour (CSS); `None` picks from the palette.
    pub color: Option<String>,
}

impl Series {
    /// A series with a palette colour.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Self {
        Self { name: name.into(), points, style, color: None }
    }
    /// Sets the colour.
    pub fn color(mut self, c: &str) -> Self {
        self.color = Some(c.to_string());
        self
    }
}

const PALETTE: [&str; 8] = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

/// A chart: title, axis labels (with units), series.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// X axis label.
    pub x_label: String,
    /// Y axis label.
    pub y_label: String,
    /// Series in drawing order.
    pub series: Vec<Series>,
    /// Width in px.
    pub width: f64,
    /// Height in px.
    pub height: f64,
    /// Fixed x range (`None`: from the data).
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range (`None`: from the data).
    pub y_range: Option<(f64, f64)>,
    /// A right-hand ordinate showing `factor · y` (for a quantity proportional to the
    /// left one), with its own label and ticks.
    pub y2: Option<SecondAxis>,
    /// Text placed at data coordinates (labels of points in a figure).
    pub notes: Vec<Note>,
}

/// A right-hand ordinate: its values are `factor` times the left ordinate's.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondAxis {
    /// Axis label (with unit).
    pub label: String,
    /// Right value per left value (non-zero).
    pub factor: f64,
}

/// A text label at data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Note {
    /// x in data units.
    pub x: f64,
    /// y in data units.
    pub y: f64,
    /// The text.
    pub text: String,
}

impl Chart {
    /// An empty 720 x 480 chart.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            width: 720.0,
            height: 480.0,
            x_range: None,
            y_range: None,
            y2: None,
            notes: Vec::new(),
        }
    }

    /// Adds a text label at `(x, y)` in data units.
    pub fn note(&mut self, x: f64, y: f64, text: impl Into<String>) {
        self.notes.push(Note { x, y, text: text.into() });
    }

    /// Adds a series.
    pub fn push(&mut self, s: Series) {
        self.series.push(s);
    }

    fn range(&self, pick: impl Fn(&(f64, f64)) -> f64, fixed: Option<(f64, f64)>) -> (f64, f64) {
        if let Some(r) = fixed {
            return r;
        }
        let vals =
            self.series.iter().flat_map(|s| s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()).map(&pick));
        let (lo, hi) = vals.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        if !lo.is_finite() {
            return (0.0, 1.0);
        }
        if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
            let pad = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
            return (lo - pad, hi + pad);
        }
        let pad = 0.04 * (hi - lo);
        (lo - pad, hi + pad)
    }

    /// Renders the chart as a standalone SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let mr = if self.y2.is_some() { 80.0 } else { 20.0 };
        let (ml, mt, mb) = (80.0, 40.0, 60.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let (x0, x1) = self.range(|p| p.0, self.x_range);
        let (y0, y1) = self.range(|p| p.1, self.y_range);
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| mt + ph - (y - y0) / (y1 - y0) * ph;
        let mut o = String::new();
        let _ = writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(o, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            w / 2.0,
            esc(&self.title)
        );
        for t in ticks(x0, x1) {
            let x = sx(t);
            let _ = writeln!(o, r##"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{:.2}" stroke="#e6e6e6"/>"##, mt + ph);
            let _ = writeln!(
                o,
                r#"<text x="{x:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
                mt + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(y0, y1) {
            let y = sy(t);
            let _ = writeln!(o, r##"<line x1="{ml}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#e6e6e6"/>"##, ml + pw);
            let _ =
                writeln!(o, r#"<text x="{:.2}" y="{:.2}" text-anchor="end">{}</text>"#, ml - 6.0, y + 4.0, fmt_tick(t));
        }
        if let Some(ax) = self.y2.as_ref().filter(|a| a.factor != 0.0 && a.factor.is_finite()) {
            // Ticks at round values of the right-hand quantity, placed where the left
            // ordinate has `value / factor`.
            let (r0, r1) = (y0 * ax.factor, y1 * ax.factor);
            let xr = ml + pw;
            for t in ticks(r0.min(r1), r0.max(r1)) {
                let y = sy(t / ax.factor);
                let _ =
                    writeln!(o, r##"<line x1="{xr:.2}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#333"/>"##, xr + 5.0);
                let _ = writeln!(
                    o,
                    r#"<text x="{:.2}" y="{:.2}" text-anchor="start">{}</text>"#,
                    xr + 8.0,
                    y + 4.0,
                    fmt_tick(t)
                );
            }
            let xl = w - 14.0;
            let _ = writeln!(
                o,
                r#"<text x="{xl:.2}" y="{:.2}" text-anchor="middle" transform="rotate(90 {xl:.2} {:.2})">{}</text>"#,
                mt + ph / 2.0,
                mt + ph / 2.0,
                esc(&ax.label)
            );
        }
        let _ = writeln!(o, r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#333"/>"##);
        let _ = writeln!(
            o,
            r#"<text x="{:.2}" y="{:.2}" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 18.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text x="18" y="{:.2}" text-anchor="middle" transform="rotate(-90 18 {:.2})">{}</text>"#,
            mt + ph / 2.0,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        let _ = writeln!(o, r#"<clipPath id="plot"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath>"#);
        for (i, s) in self.series.iter().enumerate() {
            let color = s.color.clone().unwrap_or_else(|| PALETTE[i % PALETTE.len()].to_string());
            match s.style {
                Style::Markers => {
                    for p in s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
                        let _ = writeln!(
                            o,
                            r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="none" stroke="{color}" clip-path="url(#plot)"/>"#,
                            sx(p.0),
                            sy(p.1)
                        );
                    }
                }
                style => {
                    let dash = dash_of(style);
                    for run in s.points.split(|p| !(p.0.is_finite() && p.1.is_finite())) {
                        if run.len() < 2 {
                            continue;
                        }
                        let pts: Vec<String> = run.iter().map(|p| format!("{:.2},{:.2}", sx(p.0), sy(p.1))).collect();
                        let _ = writeln!(
                            o,
                            r#"<polyline points="{}" fill="none" stroke="{color}" stroke-width="1.6"{dash} clip-path="url(#plot)"/>"#,
                            pts.join(" ")
                        );
                    }
                }
            }
            // Legend inside the top-right corner, wide enough for the longest name (about
            // 6.5 px per character at 12 px), with the series' own mark; a series without
            // a name has no legend entry.
            if s.name.is_empty() {
                continue;
            }
            let row = self.series[..i].iter().filter(|s| !s.name.is_empty()).count();
            let longest = self.series.iter().map(|s| s.name.chars().count()).max().unwrap_or(0) as f64;
            let ly = mt + 14.0 + 16.0 * row as f64;
            let lx = (ml + pw - 40.0 - 6.5 * longest).max(ml + 4.0);
            let mark = match s.style {
                Style::Markers => {
                    format!(
                        r#"<circle cx="{:.2}" cy="{:.2}" r="3" fill="none" stroke="{color}"/>"#,
                        lx + 11.0,
                        ly - 4.0
                    )
                }
                style => {
                    let dash = dash_of(style);
                    format!(
                        r#"<line x1="{lx:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{color}" stroke-width="2"{dash}/>"#,
                        ly - 4.0,
                        lx + 22.0,
                        ly - 4.0
                    )
                }
            };
            let _ = writeln!(o, "{mark}");
            let _ = writeln!(o, r#"<text x="{:.2}" y="{ly:.2}">{}</text>"#, lx + 28.0, esc(&s.name));
        }
        for n in self.notes.iter().filter(|n| n.x.is_finite() && n.y.is_finite()) {
            let _ =
                writeln!(o, r#"<text x="{:.2}" y="{:.2}" font-size="12">{}</text>"#, sx(n.x), sy(n.y), esc(&n.text));
        }
        o.push_str("</svg>\n");
        o
    }
}

/// The SVG dash pattern of a line style.
fn dash_of(style: Style) -> &'static str {
    match style {
        Style::Dashed => r#" stroke-dasharray="7 4""#,
        Style::Dotted => r#" stroke-dasharray="2 3""#,
        Style::DashDot => r#" stroke-dasharray="8 3 2 3""#,
        _ => "",
    }
}

/// Tick positions at 1, 2 or 5 times a power of ten, about six per axis.
pub fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = hi - lo;
    if span.is_nan() || span <= 0.0 || !span.is_finite() {
        return vec![lo];
    }
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

fn fmt_tick(t: f64) -> String {
    if t == 0.0 {
        return "0".into();
    }
    let a = t.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{t:.1e}");
    }
    let s = format!("{t:.6}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(0.0, 0.152);
        assert!(t.len() >= 4 && t.len() <= 10, "{t:?}");
        assert!(t.iter().all(|x| (0.0..=0.152).contains(x)));
        assert!((t[1] - t[0] - 0.02).abs() < 1e-12 || (t[1] - t[0] - 0.05).abs() < 1e-12);
    }

    #[test]
    fn same_data_same_bytes_and_no_nan_in_output() {
        let mut c = Chart::new("t", "x (s)", "y (N)");
        c.push(Series::new("a", vec![(0.0, 1.0), (f64::NAN, 2.0), (1.0, 3.0), (2.0, 2.0)], Style::Dashed));
        c.push(Series::new("b", vec![(0.5, 1.5)], Style::Markers));
        let s1 = c.to_svg();
        assert_eq!(s1, c.to_svg());
        assert!(!s1.contains("NaN"));
        assert!(s1.contains("stroke-dasharray") && s1.contains("<circle"));
    }

    #[test]
    fn second_axis_ticks_are_the_scaled_left_values_and_dash_dot_differs() {
        let mut c = Chart::new("t", "x", "v (m/s)");
        c.push(Series::new("a", vec![(0.0, -0.15), (1.0, 0.05)], Style::DashDot));
        c.y_range = Some((-0.15, 0.05));
        c.y2 = Some(SecondAxis { label: "v_SE (m/s)".into(), factor: 0.1 });
        c.note(0.5, 0.0, "(1)");
        let s = c.to_svg();
        assert!(s.contains("v_SE (m/s)") && s.contains("rotate(90"));
        assert!(s.contains(">-0.01<") && s.contains(">0.005<"), "right-hand ticks in v_SE units");
        assert!(s.contains(r#"stroke-dasharray="8 3 2 3""#));
        assert!(s.contains(">(1)</text>"));
        assert!(!Chart::new("t", "x", "y").to_svg().contains("rotate(90"));
    }
}
