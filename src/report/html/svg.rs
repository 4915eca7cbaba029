//! SVG primitives of the HTML report: coordinates, the frame that maps data into a
//! drawing, ticks and axes, the colour scale and its bar, reference-hole markers and the
//! bar chart. Every number is written with a fixed number of decimals.

use super::{esc, figure};
use crate::model::Role;
use std::fmt::Write as _;

/// A coordinate in an SVG: 2 decimals, no negative zero.
pub(super) fn px(v: f64) -> String {
    crate::report::fixed(v, 2)
}

/// The largest 1, 2 or 5 times a power of ten not above `v` (`v > 0`).
pub(super) fn nice_floor(v: f64) -> f64 {
    let p = 10f64.powf(v.log10().floor());
    let m = v / p;
    let k = if m >= 5.0 {
        5.0
    } else if m >= 2.0 {
        2.0
    } else {
        1.0
    };
    k * p
}

/// An exaggeration factor as text: `×200`, `×0.5`.
pub(super) fn factor_text(k: f64) -> String {
    if k >= 1.0 {
        format!("{k:.0}")
    } else {
        let d = (-k.log10()).ceil() as usize;
        format!("{k:.d$}")
    }
}

/// A sequential colour scale (dark blue → teal → yellow), `t` in 0..=1.
pub(super) fn colour(t: f64) -> String {
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let u = x - i as f64;
    let ch = |k: usize| (STOPS[i][k] + (STOPS[i + 1][k] - STOPS[i][k]) * u).round() as u8;
    format!("#{:02x}{:02x}{:02x}", ch(0), ch(1), ch(2))
}

/// Maps data coordinates into an SVG box with equal scale on both axes (y up).
pub(super) struct Frame {
    /// The data box, lower and upper corner.
    pub min: (f64, f64),
    pub max: (f64, f64),
    pub scale: f64,
    pub left: f64,
    pub top: f64,
    pub height: f64,
}

impl Frame {
    /// Fits the data box `min..max` into the drawing box at (`left`, `top`) of at most
    /// `width` × `max_height`, centred horizontally.
    pub(super) fn in_box(
        min: (f64, f64),
        max: (f64, f64),
        left: f64,
        top: f64,
        width: f64,
        max_height: f64,
    ) -> Frame {
        let w = (max.0 - min.0).max(1e-9);
        let h = (max.1 - min.1).max(1e-9);
        let scale = (width / w).min(max_height / h);
        Frame {
            min,
            max,
            scale,
            left: left + (width - w * scale) / 2.0,
            top,
            height: h * scale,
        }
    }
    pub(super) fn x(&self, x: f64) -> f64 {
        self.left + (x - self.min.0) * self.scale
    }
    pub(super) fn y(&self, y: f64) -> f64 {
        self.top + self.height - (y - self.min.1) * self.scale
    }

    /// Draws the data box `min..max` as a rectangle filled with `fill`, outlined with
    /// `stroke`.
    pub(super) fn data_box(
        &self,
        page: &mut String,
        min: (f64, f64),
        max: (f64, f64),
        fill: &str,
        stroke: &str,
    ) {
        let _ = writeln!(
            page,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\" stroke=\"{stroke}\"/>",
            px(self.x(min.0)),
            px(self.y(max.1)),
            px((max.0 - min.0) * self.scale),
            px((max.1 - min.1) * self.scale)
        );
    }
}

/// Opens a `<figure><svg>` of `width` × `height` px with its id and accessible label.
pub(super) fn open_figure(page: &mut String, id: &str, label: &str, width: f64, height: f64) {
    let _ = writeln!(
        page,
        "<figure><svg id=\"{}\" xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {} {}\" width=\"{}\" height=\"{}\" role=\"img\" aria-label=\"{}\">",
        esc(id),
        px(width),
        px(height),
        px(width),
        px(height),
        esc(label)
    );
}

/// Tick positions for `lo..=hi`: a step of 1, 2 or 5 times a power of ten giving about
/// `n` intervals, and the decimals that step needs.
pub(super) fn ticks(lo: f64, hi: f64, n: usize) -> (Vec<f64>, usize) {
    let span = hi - lo;
    if !(span.is_finite() && span > 0.0) {
        return (vec![lo], 1);
    }
    let raw = span / n.max(1) as f64;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let step = p * if m <= 1.0 {
        1.0
    } else if m <= 2.0 {
        2.0
    } else if m <= 5.0 {
        5.0
    } else {
        10.0
    };
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().max(0.0) as usize
    };
    let mut v = Vec::new();
    let mut k = (lo / step).ceil();
    while k * step <= hi + step * 1e-9 && v.len() < 100 {
        v.push(k * step);
        k += 1.0;
    }
    (v, decimals)
}

/// The axes of a frame: the data ranges, the axis names and unit, and whether to draw
/// gridlines.
pub(super) struct Axes<'a> {
    /// The x range in data units.
    pub x: (f64, f64),
    /// The y range in data units; `None` for a plot with one varying axis (no y ticks).
    pub y: Option<(f64, f64)>,
    pub x_name: &'a str,
    pub y_name: &'a str,
    pub unit: &'a str,
    /// Gridlines at every tick.
    pub grid: bool,
}

impl Axes<'_> {
    /// Draws the axes on `fr`: gridlines (when `grid`) and tick labels at every tick in
    /// data units, below for `x_name` and to the left for `y_name`, and the axis titles.
    pub(super) fn draw(&self, page: &mut String, fr: &Frame) {
        let (xr, yr, xname, yname, unit, grid) = (
            self.x,
            self.y,
            self.x_name,
            self.y_name,
            self.unit,
            self.grid,
        );
        let (bottom, top_y) = match yr {
            Some(y) => (fr.y(y.0), fr.y(y.1)),
            None => (fr.y(fr.min.1), fr.top),
        };
        let (xt, xd) = ticks(xr.0, xr.1, 10);
        page.push_str("<g class=\"axes\">\n");
        for t in &xt {
            let x = fr.x(*t);
            if grid {
                let _ = writeln!(
                    page,
                    "<line class=\"grid\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/>",
                    px(x),
                    px(top_y),
                    px(x),
                    px(bottom)
                );
            }
            let _ = writeln!(
                page,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#57606a\"/><text class=\"tick\" x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                px(x),
                px(bottom),
                px(x),
                px(bottom + 4.0),
                px(x),
                px(bottom + 16.0),
                figure(*t, xd)
            );
        }
        let _ = writeln!(
            page,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{} ({})</text>",
            px((fr.x(xr.0) + fr.x(xr.1)) / 2.0),
            px(bottom + 34.0),
            esc(xname),
            esc(unit)
        );
        if let Some(yr) = yr {
            let (yt, yd) = ticks(yr.0, yr.1, 6);
            let left = fr.x(xr.0);
            for t in &yt {
                let y = fr.y(*t);
                if grid {
                    let _ = writeln!(
                        page,
                        "<line class=\"grid\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/>",
                        px(left),
                        px(y),
                        px(fr.x(xr.1)),
                        px(y)
                    );
                }
                let _ = writeln!(
                    page,
                    "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#57606a\"/><text class=\"tick\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                    px(left - 4.0),
                    px(y),
                    px(left),
                    px(y),
                    px(left - 6.0),
                    px(y + 4.0),
                    figure(*t, yd)
                );
            }
            let my = (top_y + bottom) / 2.0;
            let tx = (left - 52.0).max(12.0);
            let _ = writeln!(
                page,
                "<text x=\"{}\" y=\"{}\" transform=\"rotate(-90 {} {})\" text-anchor=\"middle\">{} ({})</text>",
                px(tx),
                px(my),
                px(tx),
                px(my),
                esc(yname),
                esc(unit)
            );
        }
        page.push_str("</g>\n");
    }
}

/// A vertical colour bar with ticks, on the scale of [`colour`].
pub(super) struct ColourBar<'a> {
    /// Top left corner, px.
    pub x: f64,
    pub y: f64,
    /// Height, px.
    pub height: f64,
    /// The values at the bottom and the top.
    pub min: f64,
    pub max: f64,
    pub unit: &'a str,
    pub title: &'a str,
}

impl ColourBar<'_> {
    /// Draws the bar from `min` (bottom) to `max` (top) with ticks and its title.
    pub(super) fn draw(&self, page: &mut String) {
        let (x, y, h, vmin, vmax, unit, title) = (
            self.x,
            self.y,
            self.height,
            self.min,
            self.max,
            self.unit,
            self.title,
        );
        for s in 0..50 {
            let t0 = s as f64 / 50.0;
            let _ = writeln!(
                page,
                "<rect x=\"{}\" y=\"{}\" width=\"18\" height=\"{}\" fill=\"{}\"/>",
                px(x),
                px(y + h - h * (s + 1) as f64 / 50.0),
                px(h / 50.0 + 0.3),
                colour(t0 + 0.01)
            );
        }
        let span = if vmax > vmin { vmax - vmin } else { 1.0 };
        let (ts, d) = ticks(vmin, vmax, 5);
        let d = d.max(1);
        for t in ts {
            let ty = y + h - (t - vmin) / span * h;
            let _ = writeln!(
                page,
                "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#24292f\"/><text class=\"tick\" x=\"{}\" y=\"{}\">{}</text>",
                px(x + 18.0),
                px(ty),
                px(x + 23.0),
                px(ty),
                px(x + 26.0),
                px(ty + 4.0),
                figure(t, d)
            );
        }
        let _ = writeln!(
            page,
            "<text x=\"{}\" y=\"{}\">{} ({})</text>",
            px(x - 4.0),
            px(y - 10.0),
            esc(title),
            esc(unit)
        );
    }
}

/// A reference-hole marker: corner square, interior diamond, check circle.
pub(super) fn ref_marker(page: &mut String, role: Role, x: f64, y: f64, title: &str) {
    let t = format!("<title>{}</title>", esc(title));
    match role {
        Role::Corner => {
            let _ = writeln!(
                page,
                "<rect class=\"ref-corner\" x=\"{}\" y=\"{}\" width=\"10\" height=\"10\" fill=\"none\" stroke=\"#8250df\" stroke-width=\"2\">{t}</rect>",
                px(x - 5.0),
                px(y - 5.0)
            );
        }
        Role::Interior => {
            let _ = writeln!(
                page,
                "<path class=\"ref-interior\" d=\"M{} {}l6 6l-6 6l-6 -6z\" fill=\"none\" stroke=\"#bf8700\" stroke-width=\"2\">{t}</path>",
                px(x),
                px(y - 6.0)
            );
        }
        Role::Check => {
            let _ = writeln!(
                page,
                "<circle class=\"ref-check\" cx=\"{}\" cy=\"{}\" r=\"6\" fill=\"none\" stroke=\"#0a7ea4\" stroke-width=\"2\">{t}</circle>",
                px(x),
                px(y)
            );
        }
    }
}

/// A horizontal reference line of a bar chart over bars `from..to`, labelled in the
/// right margin.
pub(super) struct RefLine<'a> {
    pub value: f64,
    pub name: &'a str,
    pub from: usize,
    pub to: usize,
    pub class: &'a str,
}

/// One bar per item: `(axis label, tooltip, value, colour class)`; reference lines
/// labelled in the right margin, clear of the bars and of each other.
pub(super) fn bar_chart(
    page: &mut String,
    id: &str,
    bars: &[(String, String, f64, &str)],
    unit: &str,
    what: &str,
    lines: &[RefLine<'_>],
) {
    let n = bars.len().max(1);
    let (left, right, top, bottom) = (80.0, 230.0, 20.0, 90.0);
    let width = 1200.0;
    let plot_h = 240.0;
    let height = top + plot_h + bottom;
    let vmax = bars
        .iter()
        .map(|b| b.2)
        .chain(lines.iter().map(|l| l.value))
        .fold(0.0, f64::max);
    let vmax = if vmax > 0.0 { vmax * 1.1 } else { 1.0 };
    let step = (width - left - right) / n as f64;
    let bw = (step * 0.7).max(1.0);
    let yv = |v: f64| top + plot_h - v / vmax * plot_h;
    open_figure(page, id, what, width, height);
    let (ts, d) = ticks(0.0, vmax, 5);
    for t in ts {
        let _ = writeln!(
            page,
            "<line class=\"grid\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\"/><text class=\"tick\" x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            px(left),
            px(yv(t)),
            px(width - right),
            px(yv(t)),
            px(left - 6.0),
            px(yv(t) + 4.0),
            figure(t, d)
        );
    }
    let _ = writeln!(
        page,
        "<text x=\"18\" y=\"{}\" transform=\"rotate(-90 18 {})\" text-anchor=\"middle\">{} ({})</text>",
        px(top + plot_h / 2.0),
        px(top + plot_h / 2.0),
        esc(what),
        esc(unit)
    );
    let label_every = n.div_ceil(40).max(1);
    for (i, (label, tip, v, class)) in bars.iter().enumerate() {
        let x = left + step * i as f64 + (step - bw) / 2.0;
        let _ = writeln!(
            page,
            "<rect class=\"{}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"><title>{}: {} {}</title></rect>",
            esc(class),
            px(x),
            px(yv(*v)),
            px(bw),
            px(top + plot_h - yv(*v)),
            esc(tip),
            figure(*v, 4),
            esc(unit)
        );
        if i % label_every == 0 {
            let lx = x + bw / 2.0;
            let ly = top + plot_h + 12.0;
            let _ = writeln!(
                page,
                "<text x=\"{}\" y=\"{}\" font-size=\"10\" text-anchor=\"end\" transform=\"rotate(-45 {} {})\">{}</text>",
                px(lx),
                px(ly),
                px(lx),
                px(ly),
                esc(label)
            );
        }
    }
    // Line labels in the right margin, at least 14 px apart.
    let mut order: Vec<usize> = (0..lines.len()).collect();
    order.sort_by(|&a, &b| lines[b].value.total_cmp(&lines[a].value));
    let mut last_y = f64::NEG_INFINITY;
    for &i in &order {
        let l = &lines[i];
        let x0 = left + step * l.from as f64;
        let x1 = left + step * l.to.min(n) as f64;
        let y = yv(l.value);
        let ty = (y + 4.0).max(last_y + 14.0);
        last_y = ty;
        let _ = writeln!(
            page,
            "<line class=\"{}\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke-dasharray=\"6 4\"/><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#8c959f\" stroke-width=\"0.8\"/><text class=\"line-label\" x=\"{}\" y=\"{}\">{} {} {}</text>",
            esc(l.class),
            px(x0),
            px(y),
            px(x1),
            px(y),
            px(x1),
            px(y),
            px(width - right + 6.0),
            px(ty - 4.0),
            px(width - right + 10.0),
            px(ty),
            esc(l.name),
            figure(l.value, 4),
            esc(unit)
        );
    }
    page.push_str("</svg>\n");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_factors() {
        assert_eq!(nice_floor(140.0), 100.0);
        assert_eq!(nice_floor(98.0), 50.0);
        assert_eq!(nice_floor(0.3), 0.2);
        assert_eq!(factor_text(0.2), "0.2");
        assert_eq!(factor_text(500.0), "500");
    }

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        assert_eq!(
            ticks(0.0, 1000.0, 10),
            ((0..=10).map(|k| k as f64 * 100.0).collect(), 0)
        );
        let (t, d) = ticks(0.0, 0.066, 5);
        assert_eq!(d, 2);
        assert_eq!(t.len(), 4);
        assert!((t[3] - 0.06).abs() < 1e-12);
        let (t, _) = ticks(-3.5, 7250.0, 10);
        assert_eq!((t[0], *t.last().unwrap()), (0.0, 7000.0));
    }

    #[test]
    fn colour_scale_ends() {
        assert_eq!(colour(0.0), "#440154");
        assert_eq!(colour(1.0), "#fde725");
        assert_eq!(colour(f64::NAN), "#440154");
    }
}
