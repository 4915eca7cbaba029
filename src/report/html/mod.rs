//! The HTML report: one self-contained file (no network, no external scripts or fonts):
//! the verdict, the summary, a plot of the part with every hole and its correction
//! vector, the reference holes by role, the residual field beside the per-hole
//! uncertainty (two maps over the part), residual plots of each fit, a heat map of the
//! axis response surface, the verdict's figures, the per-hole table (sortable by
//! clicking a header), the diff, the fit details and the command to verify at the
//! machine, in that order.
//!
//! Plots are SVG written by hand. Every text is escaped; every number is formatted with a
//! fixed number of decimals, so the same input gives the same bytes.
//!
//! The page is put together here; `svg` holds the drawing primitives (frame, axes,
//! colour scale, markers, bar chart), `labels` the label placement, and one module
//! per part of the page: `sections` (verdict, summary, workpiece residuals, holes
//! table, diff, fit details, verify), `part` (the part plot), `field` (the residual
//! field and uncertainty maps), `axis` (the axis heat map and tracker residuals). The
//! style sheet and the script are `report.css` and `report.js`.

mod axis;
mod field;
mod labels;
mod part;
mod sections;
mod svg;

use super::Report;
use std::fmt::Write as _;

/// Escapes text for HTML element content and attribute values.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// A figure with `d` decimals, no negative zero.
pub(super) fn figure(v: f64, d: usize) -> String {
    super::fixed(super::round6(v), d)
}

/// A figure with at most `d` decimals, trailing zeros dropped.
pub(super) fn figure_trimmed(v: f64, d: usize) -> String {
    let t = figure(v, d);
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// The report's style sheet (screen and print), inlined into every page.
const STYLE: &str = include_str!("report.css");

/// The report's script (sorting the holes table), inlined into every page.
const SCRIPT: &str = include_str!("report.js");

/// Renders the HTML report.
pub(crate) fn render(r: &Report<'_>) -> String {
    let s = r.summary();
    let u = s.units;
    let mut page = String::new();
    let _ = write!(
        page,
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n\
         <meta name=\"generator\" content=\"holecomp {}\">\n\
         <title>holecomp report: {}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n",
        esc(crate::correct::VERSION),
        esc(&r.program)
    );
    let _ = writeln!(
        page,
        "<h1>holecomp report: <code>{}</code></h1>",
        esc(&r.program)
    );
    sections::verdict_section(&mut page, r);
    sections::summary(&mut page, r);
    part::plot_part(&mut page, r, u);
    field::field_maps(&mut page, r, u);
    if let Some(w) = &r.models.workpiece {
        sections::workpiece_residuals(&mut page, r, w);
    }
    if let Some(a) = &r.models.axis {
        axis::axis_section(&mut page, r, a);
    }
    sections::verdict_figures(&mut page, r);
    sections::hole_table(&mut page, r, u);
    sections::diff_section(&mut page, r);
    sections::fit_details(&mut page, r);
    sections::verify_section(&mut page, r);
    let _ = write!(page, "<script>{SCRIPT}</script>\n</body>\n</html>\n");
    page
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_every_special_character() {
        assert_eq!(
            esc("<a href=\"x\">&'</a>"),
            "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;"
        );
    }
}
