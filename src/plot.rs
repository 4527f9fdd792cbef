//! Plain hand-written SVG line plots of result histories: force (N)
//! against driver displacement u (mm), for `plot.svg` of a job (shear and
//! normal force) and of a sweep (the jobs' curves overlaid, as in the
//! paper's Fig. 4). NaN values break a curve.

use crate::text;
use std::fmt::{self, Write};

/// One curve.
pub struct Series<'a> {
    pub label: String,
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub color: &'static str,
    pub dashed: bool,
}

/// Colours of successive curves (colour-blind safe, Okabe-Ito).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#F0E442", "#000000",
];

const W: f64 = 760.0;
const H: f64 = 480.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 60.0;

/// Text for SVG: markup characters escaped, and control characters (which
/// XML 1.0 does not allow, escaped or not) shown as U+FFFD.
fn escape(s: &str) -> String {
    s.chars()
        .map(|c| if c.is_control() { '\u{FFFD}' } else { c })
        .collect::<String>()
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// About five round tick values covering [lo, hi].
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).max(f64::EPSILON);
    let raw = span / 5.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

fn range<'a>(values: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi - lo < 1e-300 {
        (
            lo - 0.5 * lo.abs().max(1e-12),
            hi + 0.5 * hi.abs().max(1e-12),
        )
    } else {
        (lo, hi)
    }
}

/// The plotting area: data ranges and the size in pixels between the margins.
struct Frame {
    x: (f64, f64),
    y: (f64, f64),
    width: f64,
    height: f64,
}

impl Frame {
    fn sx(&self, x: f64) -> f64 {
        LEFT + (x - self.x.0) / (self.x.1 - self.x.0) * self.width
    }

    fn sy(&self, y: f64) -> f64 {
        TOP + self.height - (y - self.y.0) / (self.y.1 - self.y.0) * self.height
    }
}

/// The plot as an SVG document.
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[Series<'_>]) -> String {
    let f = Frame {
        x: range(series.iter().flat_map(|s| s.x.iter())),
        y: range(series.iter().flat_map(|s| s.y.iter()).chain([0.0].iter())),
        width: W - LEFT - RIGHT,
        height: H - TOP - BOTTOM,
    };
    text::build(|s| {
        axes(s, &f, title, x_label, y_label)?;
        for (i, c) in series.iter().enumerate() {
            curve(s, &f, i, c)?;
        }
        s.push_str("</svg>\n");
        Ok(())
    })
}

/// The document's head, the title, the grid with its tick labels, the
/// frame and the axis labels.
fn axes(s: &mut String, f: &Frame, title: &str, x_label: &str, y_label: &str) -> fmt::Result {
    let (pw, ph) = (f.width, f.height);
    write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
    )?;
    write!(s, r#"<rect width="{W}" height="{H}" fill="white"/>"#)?;
    write!(
        s,
        r#"<text x="{}" y="24" text-anchor="middle" font-size="15">{}</text>"#,
        W / 2.0,
        escape(title)
    )?;
    for t in ticks(f.x.0, f.x.1) {
        let x = f.sx(t);
        write!(
            s,
            r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            TOP + ph,
            TOP + ph + 16.0,
            fmt_tick(t)
        )?;
    }
    for t in ticks(f.y.0, f.y.1) {
        let y = f.sy(t);
        write!(
            s,
            r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="{}"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            LEFT + pw,
            if t == 0.0 { "#999" } else { "#ddd" },
            LEFT - 6.0,
            y + 4.0,
            fmt_tick(t)
        )?;
    }
    write!(
        s,
        r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
    )?;
    write!(
        s,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
        LEFT + pw / 2.0,
        H - 18.0,
        escape(x_label)
    )?;
    write!(
        s,
        r#"<text transform="translate(20 {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
        TOP + ph / 2.0,
        escape(y_label)
    )?;
    Ok(())
}

/// Series `i`: its path (NaN, no value, splits it into pieces) and its
/// legend entry.
fn curve(s: &mut String, f: &Frame, i: usize, c: &Series<'_>) -> fmt::Result {
    let dash = if c.dashed {
        r#" stroke-dasharray="6 4""#
    } else {
        ""
    };
    let mut d = String::new();
    let mut pen_down = false;
    for (&x, &y) in c.x.iter().zip(c.y) {
        if x.is_finite() && y.is_finite() {
            write!(
                d,
                "{}{:.1},{:.1} ",
                if pen_down { "L" } else { "M" },
                f.sx(x),
                f.sy(y)
            )?;
            pen_down = true;
        } else {
            pen_down = false;
        }
    }
    write!(
        s,
        r#"<path d="{}" fill="none" stroke="{}" stroke-width="1.6"{dash}/>"#,
        d.trim_end(),
        c.color
    )?;
    let ly = TOP + 16.0 + 16.0 * i as f64;
    write!(
        s,
        r#"<line x1="{:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
        LEFT + 10.0,
        LEFT + 34.0,
        c.color,
        LEFT + 40.0,
        ly + 4.0,
        escape(&c.label)
    )?;
    Ok(())
}

fn fmt_tick(t: f64) -> String {
    let a = t.abs();
    if a != 0.0 && !(1e-3..1e4).contains(&a) {
        format!("{t:.0e}")
    } else {
        let s = format!("{t:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let t = ticks(0.0, 1.0);
        assert_eq!(t.len(), 6, "{t:?}");
        assert!((t[1] - 0.2).abs() < 1e-12 && (t[5] - 1.0).abs() < 1e-12);
        let t = ticks(-0.013, 0.051);
        assert!(t.iter().all(|v| (-0.013..=0.051).contains(v)), "{t:?}");
        assert!(t.len() >= 3);
    }

    #[test]
    fn nan_breaks_the_curve_and_labels_are_escaped() {
        let x = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, f64::NAN, 1.0, 2.0];
        let svg = line_plot(
            "a < b",
            "u (mm)",
            "F (N)",
            &[Series {
                label: "H_c = 2.8 & l_x = 1".into(),
                x: &x,
                y: &y,
                color: PALETTE[0],
                dashed: false,
            }],
        );
        assert!(svg.starts_with("<svg") && svg.ends_with("</svg>\n"));
        assert!(svg.contains("a &lt; b") && svg.contains("&amp; l_x"));
        assert_eq!(svg.matches(" M").count() + svg.matches("\"M").count(), 2);
    }

    #[test]
    fn control_characters_never_reach_the_svg() {
        let svg = line_plot("nul\u{0} esc\u{1b}", "u", "F", &[]);
        assert!(!svg.chars().any(|c| c.is_control() && c != '\n'), "{svg:?}");
        assert!(svg.contains("nul\u{FFFD} esc\u{FFFD}"));
    }
}
