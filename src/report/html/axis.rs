//! The axis section: a heat map of the fitted response surface's error over the measured
//! box, and the residual of every tracker point as a map over the grid.

use super::figure;
use super::svg::{colour, open_figure, px, Axes, ColourBar, Frame};
use crate::model::axis::AxisFit;
use crate::model::{TrackerPoint, Vec3};
use crate::report::Report;
use std::fmt::Write as _;

/// Axis names as the maps label them.
const NAMES: [&str; 3] = ["X", "Y", "Z"];

/// Component names as the text names them.
const COMPONENTS: [&str; 3] = crate::model::AXIS_NAMES;

/// What both maps show: the measured box, the axes they are drawn over and the error
/// components whose length they plot.
struct AxisView<'a> {
    fit: &'a AxisFit,
    unit: &'a str,
    bmin: Vec3,
    bmax: Vec3,
    /// The first varying axis (the maps' x).
    ax: usize,
    /// The second varying axis (the maps' y), if any.
    ay: Option<usize>,
    ymin: f64,
    ymax: f64,
    /// The compensated components (empty: none is).
    comps: Vec<usize>,
    /// The components the maps show: the compensated ones, or all three.
    shown: Vec<usize>,
}

impl AxisView<'_> {
    /// The length of `e` over the shown components.
    fn magnitude(&self, e: &Vec3) -> f64 {
        self.shown.iter().map(|&k| e[k] * e[k]).sum::<f64>().sqrt()
    }

    fn frame(&self) -> Frame {
        let (ax, ymin, ymax) = (self.ax, self.ymin, self.ymax);
        Frame::in_box(
            (self.bmin[ax], ymin),
            (self.bmax[ax], ymax),
            LEFT,
            TOP,
            940.0,
            600.0,
        )
    }

    /// The drawing's y of a point whose coordinates are `p` (the middle of the band
    /// when only one axis varies).
    fn y_of(&self, p: &Vec3) -> f64 {
        self.ay
            .map_or(self.ymin + (self.ymax - self.ymin) / 2.0, |k| p[k])
    }

    fn axes(&self, grid: bool) -> Axes<'_> {
        Axes {
            x: (self.bmin[self.ax], self.bmax[self.ax]),
            y: self.ay.map(|_| (self.ymin, self.ymax)),
            x_name: NAMES[self.ax],
            y_name: self.ay.map_or("", |k| NAMES[k]),
            unit: self.unit,
            grid,
        }
    }

    fn shown_names(&self) -> Vec<&'static str> {
        self.shown.iter().map(|&k| COMPONENTS[k]).collect()
    }
}

/// Left and top margins of both maps, px.
const LEFT: f64 = 80.0;
const TOP: f64 = 30.0;

/// The axis section: the heat map, then the residual per tracker point.
pub(super) fn axis_section(page: &mut String, r: &Report<'_>, a: &AxisFit) {
    let unit = r.sidecar.units.name();
    let rep = a.report_in(unit);
    page.push_str("<section id=\"axis-fit\">\n<h2>Axis fit: response surface and residuals</h2>\n");
    let (bmin, bmax) = a.measured_box();
    let varying: Vec<usize> = (0..3).filter(|&k| bmax[k] > bmin[k]).collect();
    let comps: Vec<usize> = rep
        .components
        .iter()
        .enumerate()
        .filter(|(_, c)| c.compensated)
        .map(|(k, _)| k)
        .collect();
    let shown: Vec<usize> = if comps.is_empty() {
        vec![0, 1, 2]
    } else {
        comps.clone()
    };
    if varying.is_empty() {
        page.push_str("<p>The tracker data does not vary along any axis: no surface to map.</p>\n</section>\n");
        return;
    }
    // Maps over the first two varying axes (others at the box centre).
    let ax = varying[0];
    let ay = varying.get(1).copied();
    let view = AxisView {
        fit: a,
        unit,
        bmin,
        bmax,
        ax,
        ay,
        ymin: ay.map_or(0.0, |k| bmin[k]),
        ymax: ay.map_or((bmax[ax] - bmin[ax]) * 0.1, |k| bmax[k]),
        comps,
        shown,
    };
    heat_map(page, r, &view);
    if let Some(cfg) = &r.sidecar.axis {
        tracker_residuals(page, &cfg.tracker, &view);
    }
    page.push_str("</section>\n");
}

/// The predicted error's length on a grid of cells over the measured box, with the
/// tracker points and the program's holes (as commanded targets) on it.
fn heat_map(page: &mut String, r: &Report<'_>, view: &AxisView<'_>) {
    let (bmin, bmax, ax, ay) = (view.bmin, view.bmax, view.ax, view.ay);
    let (ymin, ymax, unit) = (view.ymin, view.ymax, view.unit);
    let centre = (bmin + bmax) / 2.0;
    let (nx, ny) = (48usize, if ay.is_some() { 36usize } else { 1 });
    let mut vals = vec![0.0; nx * ny];
    let mut vmin = f64::INFINITY;
    let mut vmax = f64::NEG_INFINITY;
    for j in 0..ny {
        for i in 0..nx {
            let mut p = centre;
            p[ax] = bmin[ax] + (bmax[ax] - bmin[ax]) * (i as f64 + 0.5) / nx as f64;
            if let Some(ay) = ay {
                p[ay] = bmin[ay] + (bmax[ay] - bmin[ay]) * (j as f64 + 0.5) / ny as f64;
            }
            let v = view.magnitude(&view.fit.error_at(&p));
            vals[j * nx + i] = v;
            vmin = vmin.min(v);
            vmax = vmax.max(v);
        }
    }
    let span = if vmax > vmin { vmax - vmin } else { 1.0 };
    let others: Vec<String> = (0..3)
        .filter(|k| *k != ax && Some(*k) != ay)
        .map(|k| format!("{} = {} {unit}", NAMES[k], figure(centre[k], 3)))
        .collect();
    let comp_names: Vec<&str> = view.comps.iter().map(|&k| COMPONENTS[k]).collect();
    let _ = writeln!(
        page,
        "<p>Predicted positioning error |e| = √({}) of the fitted surface over the measured box, machine coordinates in {unit} ({}{}); evaluated at the centre of each of {}×{} cells. Dots: tracker points; crosses: the program's holes as commanded targets (program position + work offset).</p>",
        view.shown_names()
            .iter()
            .map(|n| format!("e{n}²"))
            .collect::<Vec<_>>()
            .join(" + "),
        if view.comps.is_empty() {
            "no component is compensated; all three shown".to_string()
        } else {
            format!("compensated components {}", comp_names.join(", "))
        },
        if others.is_empty() {
            String::new()
        } else {
            format!("; {}", others.join(", "))
        },
        nx,
        ny
    );
    let fr = view.frame();
    let (width, height) = (1200.0, TOP + fr.height + 60.0);
    open_figure(page, "axis-heatmap", "axis error heat map", width, height);
    let cw = (bmax[ax] - bmin[ax]) / nx as f64 * fr.scale;
    let chh = (ymax - ymin) / ny as f64 * fr.scale;
    page.push_str("<g shape-rendering=\"crispEdges\">\n");
    for j in 0..ny {
        for i in 0..nx {
            let v = vals[j * nx + i];
            let _ = writeln!(
                page,
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{}\"/>",
                px(fr.x(bmin[ax]) + cw * i as f64),
                px(fr.y(ymin) - chh * (j + 1) as f64),
                px(cw + 0.3),
                px(chh + 0.3),
                colour((v - vmin) / span)
            );
        }
    }
    page.push_str("</g>\n");
    if let Some(cfg) = &r.sidecar.axis {
        for tp in &cfg.tracker {
            let _ = writeln!(
                page,
                "<circle cx=\"{}\" cy=\"{}\" r=\"1.6\" fill=\"#ffffff\" fill-opacity=\"0.8\"/>",
                px(fr.x(tp.commanded[ax])),
                px(fr.y(view.y_of(&tp.commanded)))
            );
        }
        let su = r.sidecar.units;
        for h in &r.corrected.holes {
            let k = h.hole.units.factor_to(su);
            let p = Vec3::new(h.hole.x, h.hole.y, h.hole.z) * k + cfg.work_offset;
            let hx = fr.x(p[ax]);
            let hy = fr.y(view.y_of(&p));
            let _ = writeln!(
                page,
                "<path d=\"M{} {}l6 6M{} {}l-6 6\" stroke=\"#cf222e\" stroke-width=\"1.5\"/>",
                px(hx - 3.0),
                px(hy - 3.0),
                px(hx + 3.0),
                px(hy - 3.0)
            );
        }
    }
    fr.data_box(page, (bmin[ax], ymin), (bmax[ax], ymax), "none", "#24292f");
    view.axes(false).draw(page, &fr);
    ColourBar {
        x: width - 120.0,
        y: TOP + 10.0,
        height: fr.height.clamp(120.0, 400.0),
        min: vmin,
        max: vmax,
        unit,
        title: "|e|",
    }
    .draw(page);
    page.push_str("</svg>\n");
    let _ = writeln!(
        page,
        "<figcaption>|e| ranges from {} to {} {unit} over the box.</figcaption></figure>",
        figure(vmin, 4),
        figure(vmax, 4)
    );
}

/// The residual per tracker point (measured error minus the fitted surface), drawn
/// where the point was commanded, coloured and sized by its length.
fn tracker_residuals(page: &mut String, tracker: &[TrackerPoint], view: &AxisView<'_>) {
    let (bmin, bmax, ax) = (view.bmin, view.bmax, view.ax);
    let (ymin, ymax, unit) = (view.ymin, view.ymax, view.unit);
    let res: Vec<(f64, &TrackerPoint)> = tracker
        .iter()
        .map(|tp| {
            let e = tp.error() - view.fit.error_at(&tp.commanded);
            (view.magnitude(&e), tp)
        })
        .collect();
    if res.is_empty() {
        return;
    }
    let rms = (res.iter().map(|b| b.0 * b.0).sum::<f64>() / res.len() as f64).sqrt();
    let vmax = res.iter().map(|b| b.0).fold(0.0, f64::max);
    let worst = res
        .iter()
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|b| b.1.row)
        .unwrap_or(0);
    let _ = writeln!(
        page,
        "<h3>Residual per tracker point</h3>\n<p>Measured error minus the fitted surface at each tracker point (components {}), in {unit}, drawn where the point was commanded (machine coordinates); colour and size by the residual, repeated points drawn over each other. rms {} {unit}, largest {} {unit} (CSV line {worst}).</p>",
        view.shown_names().join(", "),
        figure(rms, 4),
        figure(vmax, 4)
    );
    let fr = view.frame();
    let (width, height) = (1200.0, TOP + fr.height + 60.0);
    open_figure(
        page,
        "axis-residuals",
        "tracker residual map",
        width,
        height,
    );
    fr.data_box(
        page,
        (bmin[ax], ymin),
        (bmax[ax], ymax),
        "#ffffff",
        "#d0d7de",
    );
    view.axes(true).draw(page, &fr);
    let scale = if vmax > 0.0 { vmax } else { 1.0 };
    for (v, tp) in &res {
        let _ = writeln!(
            page,
            "<circle class=\"res-pt\" cx=\"{}\" cy=\"{}\" r=\"{}\" fill=\"{}\" stroke=\"#24292f\" stroke-width=\"0.5\"><title>CSV line {} at ({}, {}, {}): residual {} {unit}</title></circle>",
            px(fr.x(tp.commanded[ax])),
            px(fr.y(view.y_of(&tp.commanded))),
            px(2.5 + 4.5 * v / scale),
            colour(v / scale),
            tp.row,
            figure(tp.commanded.x, 3),
            figure(tp.commanded.y, 3),
            figure(tp.commanded.z, 3),
            figure(*v, 4)
        );
    }
    ColourBar {
        x: width - 120.0,
        y: TOP + 10.0,
        height: fr.height.clamp(120.0, 400.0),
        min: 0.0,
        max: vmax,
        unit,
        title: "residual",
    }
    .draw(page);
    page.push_str("</svg>\n");
    page.push_str("<figcaption>Hover a point for its CSV line, commanded position and residual.</figcaption></figure>\n");
}
