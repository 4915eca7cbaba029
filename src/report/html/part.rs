//! The part plot: every hole with its (exaggerated) correction vector, the reference
//! holes by role with labels placed clear of everything else, a scale bar and a caption.

use super::labels::{label_box, min_spacing, Obstacles, Rect};
use super::svg::{factor_text, nice_floor, open_figure, px, ref_marker, Axes, Frame};
use super::{esc, figure, figure_trimmed};
use crate::model::Role;
use crate::report::table::hole_length;
use crate::report::{flags, written, Report};
use crate::units::Units;
use std::fmt::Write as _;

/// Longest arrow on the part plot, as a share of the smallest hole spacing.
const ARROW_SHARE_OF_SPACING: f64 = 0.8;

/// Font size of the reference-hole labels on the part plot, px.
const LABEL_FONT: f64 = 10.0;

/// The part plot's geometry: the data box (with a margin), the frame mapping it into the
/// drawing, the drawing's size and the arrows' exaggeration.
struct PartView {
    /// Every hole's X/Y in the report's units.
    hole_pts: Vec<(f64, f64)>,
    /// Sidecar units to the report's.
    to_prog: f64,
    /// The larger side of the data box before the margin.
    extent: f64,
    fr: Frame,
    width: f64,
    height: f64,
    /// The largest in-plane correction.
    max_xy: f64,
    /// The smallest distance between two holes.
    spacing: Option<f64>,
    /// Arrow exaggeration.
    factor: f64,
}

impl PartView {
    /// The view of the holes and reference holes of `r` in `u`; `None` when there is
    /// nothing to draw.
    fn of(r: &Report<'_>, u: Units) -> Option<PartView> {
        let holes = &r.corrected.holes;
        let to_prog = r.sidecar.units.factor_to(u);
        let hole_pts: Vec<(f64, f64)> = holes
            .iter()
            .map(|h| {
                let k = h.hole.units.factor_to(u);
                (h.hole.x * k, h.hole.y * k)
            })
            .collect();
        let mut pts = hole_pts.clone();
        for rh in &r.sidecar.reference_holes {
            pts.push((rh.nominal.x * to_prog, rh.nominal.y * to_prog));
        }
        if pts.is_empty() {
            return None;
        }
        let min = pts.iter().fold((f64::INFINITY, f64::INFINITY), |a, p| {
            (a.0.min(p.0), a.1.min(p.1))
        });
        let max = pts
            .iter()
            .fold((f64::NEG_INFINITY, f64::NEG_INFINITY), |a, p| {
                (a.0.max(p.0), a.1.max(p.1))
            });
        let extent = (max.0 - min.0).max(max.1 - min.1).max(1e-9);
        let margin = 0.04 * extent;
        let (min, max) = (
            (min.0 - margin, min.1 - margin),
            (max.0 + margin, max.1 + margin),
        );
        let width = 1200.0;
        let (left, top, bottom) = (80.0, 20.0, 80.0);
        let fr = Frame::in_box(min, max, left, top, width - left - 20.0, 820.0);
        let height = top + fr.height + bottom;
        // Exaggeration: no arrow longer than 0.8 of the smallest hole spacing (nor than
        // 6 % of the part), rounded down to 1, 2 or 5 times a power of ten.
        let max_xy = holes
            .iter()
            .map(|h| {
                let k = h.hole.units.factor_to(u);
                (h.total[0] * k).hypot(h.total[1] * k)
            })
            .fold(0.0, f64::max);
        let spacing = min_spacing(&hole_pts);
        let longest = spacing.map_or(0.06 * extent, |s| {
            (ARROW_SHARE_OF_SPACING * s).min(0.06 * extent)
        });
        let factor = if max_xy > 0.0 {
            nice_floor(longest / max_xy)
        } else {
            1.0
        };
        Some(PartView {
            hole_pts,
            to_prog,
            extent,
            fr,
            width,
            height,
            max_xy,
            spacing,
            factor,
        })
    }

    /// Whether box `b` lies inside the data box on the drawing.
    fn contains(&self, b: &Rect) -> bool {
        let fr = &self.fr;
        b.x0 >= fr.x(fr.min.0)
            && b.x1 <= fr.x(fr.max.0)
            && b.y0 >= fr.y(fr.max.1)
            && b.y1 <= fr.y(fr.min.1)
    }
}

/// The part section: what the arrows mean, the legend, the plot and its caption.
pub(super) fn plot_part(page: &mut String, r: &Report<'_>, u: Units) {
    page.push_str("<section id=\"part\">\n<h2>Part: holes and their corrections</h2>\n");
    let Some(view) = PartView::of(r, u) else {
        page.push_str("<p>No drill points and no reference holes.</p>\n</section>\n");
        return;
    };
    let _ = writeln!(
        page,
        "<p>Program X/Y in {u}, seen from the tool (+Z towards you). Arrows: the in-plane \
         (X/Y) part of each hole's total correction, <strong>exaggerated ×{}</strong> \
         (an arrow 1 {u} long on the drawing's scale is a correction of {} {u}), so that no \
         arrow is longer than {} of the smallest hole spacing{}; the Z part is in the \
         table. Largest in-plane correction {} {u}.</p>",
        factor_text(view.factor),
        figure_trimmed(1.0 / view.factor, 6),
        figure_trimmed(ARROW_SHARE_OF_SPACING, 1),
        view.spacing.map_or(String::new(), |s| format!(
            " ({} {u})",
            figure_trimmed(s, 3)
        )),
        figure(view.max_xy, 4)
    );
    legend(page, r);
    let (fr, min, max) = (&view.fr, view.fr.min, view.fr.max);
    open_figure(page, "part-plot", "part plot", view.width, view.height);
    page.push_str("<defs><marker id=\"arrow\" viewBox=\"0 0 10 10\" refX=\"9\" refY=\"5\" markerWidth=\"6\" markerHeight=\"6\" orient=\"auto-start-reverse\"><path d=\"M0 0L10 5L0 10z\" fill=\"#cf222e\"/></marker></defs>\n");
    fr.data_box(page, min, max, "#ffffff", "#d0d7de");
    Axes {
        x: (min.0, max.0),
        y: Some((min.1, max.1)),
        x_name: "X",
        y_name: "Y",
        unit: u.name(),
        grid: true,
    }
    .draw(page, fr);
    let mut obstacles = Obstacles::new(24.0);
    holes_layer(page, r, u, &view, &mut obstacles);
    let unlabelled = reference_holes_layer(page, r, &view, &mut obstacles);
    scale_bar(page, &view, u);
    page.push_str("</svg>\n");
    caption(page, r, &unlabelled);
    page.push_str("</section>\n");
}

/// The legend above the plot: the marks that are on it.
fn legend(page: &mut String, r: &Report<'_>) {
    let mut legend = String::from(
        "<div class=\"legend\">\
         <span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\"><circle cx=\"7\" cy=\"7\" r=\"3\" fill=\"#24292f\"/></svg>hole</span>\
         <span><svg width=\"26\" height=\"14\" viewBox=\"0 0 26 14\"><line x1=\"2\" y1=\"7\" x2=\"22\" y2=\"7\" stroke=\"#cf222e\" stroke-width=\"1.5\"/><path d=\"M22 7l-5 -3v6z\" fill=\"#cf222e\"/></svg>correction (exaggerated)</span>",
    );
    if r.corrected.holes.iter().any(|h| !h.flags.is_empty()) {
        legend.push_str("<span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\"><circle cx=\"7\" cy=\"7\" r=\"5.5\" fill=\"none\" stroke=\"#ff00aa\" stroke-width=\"2.5\"/></svg>flagged hole</span>");
    }
    if count_role(r, Role::Corner) > 0 {
        legend.push_str("<span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\"><rect x=\"2\" y=\"2\" width=\"10\" height=\"10\" fill=\"none\" stroke=\"#8250df\" stroke-width=\"2\"/></svg>corner reference hole</span>");
    }
    if count_role(r, Role::Interior) > 0 {
        legend.push_str("<span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\"><path d=\"M7 1l6 6l-6 6l-6 -6z\" fill=\"none\" stroke=\"#bf8700\" stroke-width=\"2\"/></svg>interior reference hole</span>");
    }
    if count_role(r, Role::Check) > 0 {
        legend.push_str("<span><svg width=\"14\" height=\"14\" viewBox=\"0 0 14 14\"><circle cx=\"7\" cy=\"7\" r=\"5\" fill=\"none\" stroke=\"#0a7ea4\" stroke-width=\"2\"/></svg>check reference hole</span>");
    }
    legend.push_str("</div>\n");
    page.push_str(&legend);
}

/// Every hole: a dot with its figures as a tooltip, its correction arrow, a ring when
/// it is flagged; each an obstacle for the labels.
fn holes_layer(
    page: &mut String,
    r: &Report<'_>,
    u: Units,
    view: &PartView,
    obstacles: &mut Obstacles,
) {
    let (fr, factor) = (&view.fr, view.factor);
    page.push_str("<g id=\"holes\">\n");
    for (h, &(hx, hy)) in r.corrected.holes.iter().zip(&view.hole_pts) {
        let k = h.hole.units.factor_to(u);
        let (x, y) = (fr.x(hx), fr.y(hy));
        let title = format!(
            "hole {} (line {}) X {} Y {} → X {} Y {}; |Δ| {} {}{}",
            h.hole.index,
            h.hole.line,
            hole_length(h.hole.x, h),
            hole_length(h.hole.y, h),
            written(h.written[0], h),
            written(h.written[1], h),
            hole_length(h.magnitude, h),
            h.hole.units,
            if h.flags.is_empty() {
                String::new()
            } else {
                format!("; {}", flags(h))
            }
        );
        let _ = write!(
            page,
            "<g><title>{}</title><circle cx=\"{}\" cy=\"{}\" r=\"2.5\" fill=\"#24292f\"/>",
            esc(&title),
            px(x),
            px(y)
        );
        obstacles.add_box(Rect::around(x, y, 3.0));
        let dx = h.total[0] * k * factor * fr.scale;
        let dy = -h.total[1] * k * factor * fr.scale;
        if dx.hypot(dy) >= 0.5 {
            let _ = write!(
                page,
                "<line class=\"arrow\" x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#cf222e\" stroke-width=\"1.2\" marker-end=\"url(#arrow)\"/>",
                px(x),
                px(y),
                px(x + dx),
                px(y + dy)
            );
            obstacles.add_segment((x, y), (x + dx, y + dy));
            obstacles.add_box(Rect::around(x + dx, y + dy, 2.5));
        }
        if !h.flags.is_empty() {
            let _ = write!(
                page,
                "<circle class=\"flagged\" cx=\"{}\" cy=\"{}\" r=\"7\" fill=\"none\" stroke=\"#ff00aa\" stroke-width=\"2.5\"/>",
                px(x),
                px(y)
            );
            obstacles.add_box(Rect::around(x, y, 8.5));
        }
        page.push_str("</g>\n");
    }
    page.push_str("</g>\n");
}

/// Every reference hole's marker, then the labels that found room; returns the ids of
/// the reference holes whose label did not.
fn reference_holes_layer(
    page: &mut String,
    r: &Report<'_>,
    view: &PartView,
    obstacles: &mut Obstacles,
) -> Vec<String> {
    let (fr, to_prog) = (&view.fr, view.to_prog);
    page.push_str("<g id=\"reference-holes\">\n");
    let refs: Vec<(f64, f64)> = r
        .sidecar
        .reference_holes
        .iter()
        .map(|rh| (fr.x(rh.nominal.x * to_prog), fr.y(rh.nominal.y * to_prog)))
        .collect();
    for &(x, y) in &refs {
        obstacles.add_box(Rect::around(x, y, 7.0));
    }
    let mut unlabelled = Vec::new();
    let mut labels = String::new();
    for (rh, &(x, y)) in r.sidecar.reference_holes.iter().zip(&refs) {
        let e = rh.error();
        let title = format!(
            "{} ({}) at X {} Y {} {}; measured error {} {} {} {}",
            rh.id,
            rh.role,
            figure(rh.nominal.x, 3),
            figure(rh.nominal.y, 3),
            r.sidecar.units,
            figure(e.x, 4),
            figure(e.y, 4),
            figure(e.z, 4),
            r.sidecar.units
        );
        ref_marker(page, rh.role, x, y, &title);
        match place_label(view, obstacles, x, y, rh.id.chars().count()) {
            Some((lx, ly, b)) => {
                obstacles.add_box(b);
                let _ = writeln!(
                    labels,
                    "<text class=\"label\" x=\"{}\" y=\"{}\" font-size=\"{}\">{}</text>",
                    px(lx),
                    px(ly),
                    figure_trimmed(LABEL_FONT, 1),
                    esc(&rh.id)
                );
            }
            None => unlabelled.push(rh.id.clone()),
        }
    }
    page.push_str(&labels);
    page.push_str("</g>\n");
    unlabelled
}

/// The first place around the marker at (`x`, `y`), nearest first, where a label of
/// `chars` characters touches no hole, arrow, marker or other label and stays inside the
/// drawing: the label's anchor and its box.
fn place_label(
    view: &PartView,
    obstacles: &Obstacles,
    x: f64,
    y: f64,
    chars: usize,
) -> Option<(f64, f64, Rect)> {
    let w = 0.66 * LABEL_FONT * chars as f64 + 2.0;
    for d in [9.0, 14.0, 20.0, 28.0, 38.0] {
        for (ox, oy) in [
            (d, -d * 0.6),
            (d, d * 0.6 + LABEL_FONT),
            (-d - w, -d * 0.6),
            (-d - w, d * 0.6 + LABEL_FONT),
            (-w / 2.0, -d),
            (-w / 2.0, d + LABEL_FONT),
            (d, LABEL_FONT * 0.3),
            (-d - w, LABEL_FONT * 0.3),
        ] {
            let b = label_box(x + ox, y + oy, chars, LABEL_FONT);
            if view.contains(&b) && obstacles.free(&b) {
                return Some((x + ox, y + oy, b));
            }
        }
    }
    None
}

/// Scale bar: a length of the part, and what it means as an arrow.
fn scale_bar(page: &mut String, view: &PartView, u: Units) {
    let (fr, factor) = (&view.fr, view.factor);
    let bar_len = nice_floor(0.2 * view.extent);
    let bx = fr.x(fr.min.0);
    let by = view.height - 12.0;
    let _ = writeln!(
        page,
        "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#24292f\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{} {u} of part; as an arrow: {} {u} of correction (×{})</text>",
        px(bx),
        px(by),
        px(bx + bar_len * fr.scale),
        px(by),
        px(bx + bar_len * fr.scale + 8.0),
        px(by + 4.0),
        figure_trimmed(bar_len, 1),
        figure_trimmed(bar_len / factor, 6),
        factor_text(factor)
    );
}

/// The caption: how many holes and reference holes of each role, and the labels that
/// found no room.
fn caption(page: &mut String, r: &Report<'_>, unlabelled: &[String]) {
    let n_refs = r.sidecar.reference_holes.len();
    let mut caption = format!("{} holes", r.corrected.holes.len());
    if n_refs > 0 {
        let kinds: Vec<String> = [Role::Corner, Role::Interior, Role::Check]
            .into_iter()
            .filter(|&k| count_role(r, k) > 0)
            .map(|k| format!("{} {}", count_role(r, k), k))
            .collect();
        caption.push_str(&format!(
            ", {n_refs} reference holes ({})",
            kinds.join(", ")
        ));
    }
    caption.push_str("; hover a hole or marker for its figures.");
    if !unlabelled.is_empty() {
        caption.push_str(&format!(
            " No room for the label of {} (it would cover a hole or an arrow): hover the marker.",
            unlabelled.join(", ")
        ));
    }
    let _ = writeln!(page, "<figcaption>{}</figcaption></figure>", esc(&caption));
}

/// How many reference holes have `role`.
fn count_role(r: &Report<'_>, role: Role) -> usize {
    r.sidecar
        .reference_holes
        .iter()
        .filter(|h| h.role == role)
        .count()
}
