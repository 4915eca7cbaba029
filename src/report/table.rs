//! The per-hole reports: CSV (one header line, one row per hole) and Markdown (verdict,
//! summary, warnings, flagged holes, the holes table, the verdict's figures, the fit
//! reports and the command to verify at the machine).

use super::{flagged_entry, flags, round6, written, Report};
use crate::correct::HoleCorrection;
use crate::verdict::Verdict;

/// A length of a hole for a table: one decimal more than the resolution, no negative zero.
pub(crate) fn hole_length(v: f64, h: &HoleCorrection) -> String {
    let d = h.hole.units.min_decimals() + 1;
    super::fixed(round6(v), d)
}

/// The CSV report's header line: one column per field of a row.
const CSV_HEADER: [&str; 28] = [
    "index",
    "line",
    "cycle",
    "units",
    "x",
    "y",
    "z",
    "r",
    "x_new",
    "y_new",
    "z_new",
    "r_new",
    "ds_x",
    "ds_y",
    "ds_z",
    "dg_x",
    "dg_y",
    "dg_z",
    "axis_x",
    "axis_y",
    "axis_z",
    "magnitude",
    "flags",
    "units_source",
    "field_x",
    "field_y",
    "field_z",
    "sigma",
];

/// One row per hole under one header line; the `units_source` column says where the
/// program's units came from. Written by `csv::Writer` with its defaults: comma
/// separated, LF line ends, a field quoted only when it holds a comma, a quote, a CR or
/// an LF (quotes doubled).
pub(crate) fn csv(r: &Report<'_>) -> Result<String, csv::Error> {
    let units_source = r.summary().units_source;
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(CSV_HEADER)?;
    for h in &r.corrected.holes {
        let mut row = vec![
            h.hole.index.to_string(),
            h.hole.line.to_string(),
            h.cycle.to_string(),
            h.hole.units.to_string(),
        ];
        for v in [h.hole.x, h.hole.y, h.hole.z, h.hole.r] {
            row.push(hole_length(v, h));
        }
        for v in h.written {
            row.push(written(v, h));
        }
        for v in h.ds.iter().chain(&h.dg).chain(&h.axis) {
            row.push(hole_length(*v, h));
        }
        row.push(hole_length(h.magnitude, h));
        row.push(flags(h));
        row.push(units_source.clone());
        for v in h.field.iter().chain(std::iter::once(&h.sigma)) {
            row.push(hole_length(*v, h));
        }
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().map_err(|e| e.into_error())?;
    // Every field is a `str`, so the bytes are UTF-8.
    Ok(String::from_utf8_lossy(&bytes).into_owned())
}

/// Summary, per-hole table, then the fit details.
pub(crate) fn markdown(r: &Report<'_>) -> String {
    let s = r.summary();
    let u = s.units;
    let mut out = format!("# holecomp report: {}\n\n", r.program);
    let verdict = r.verdict();
    out.push_str(&format!("**Verdict: {}**\n\n", verdict.level));
    for c in &verdict.checks {
        out.push_str(&format!("- {} **{}**: {}\n", c.subject, c.level, c.reason));
    }
    out.push_str("\n## Summary\n\n");
    out.push_str(&format!("- corrected program: `{}`\n", r.output));
    out.push_str(&format!(
        "- sidecar: `{}` (units {})\n",
        r.sidecar.path.display(),
        r.sidecar.units
    ));
    out.push_str(&format!(
        "- dialect: {}\n- models: {}\n",
        r.dialect,
        r.models_in_words()
    ));
    out.push_str(&format!(
        "- holes: {} found, {} corrected; largest correction {:.4} {u}, mean {:.4} {u}; {} flagged\n",
        s.holes, s.corrected, s.max_correction, s.mean_correction, s.flagged
    ));
    out.push_str(&format!("- program units: {}\n", s.units_source));
    if s.milling_left > 0 {
        out.push_str(&format!(
            "- milling: {} plunge(s) left by a feed in the plane, left as programmed\n",
            s.milling_left
        ));
    }
    out.push_str(&format!(
        "- program `{}` sha256 `{}`\n",
        r.program, r.corrected.program_sha256
    ));
    out.push_str(&format!(
        "- measurements sha256 `{}` (the stamp's), over:\n",
        r.corrected.measurements_sha256
    ));
    for f in r.inputs() {
        out.push_str(&format!(
            "  - {} `{}` sha256 `{}`\n",
            f.role,
            f.path.display(),
            f.sha256
        ));
    }
    if !r.corrected.warnings.is_empty() {
        out.push_str("\n## Warnings\n\n");
        for w in r.warnings() {
            out.push_str(&format!("- {w}\n"));
        }
    }
    let flagged = r.flagged_holes();
    if !flagged.is_empty() {
        out.push_str("\n## Flagged holes\n\n");
        for h in flagged {
            out.push_str(&format!("- {}\n", flagged_entry(h)));
        }
    }
    out.push_str(&format!("\n## Holes ({u})\n\n| # | line | cycle | before X | before Y | before Z | after X | after Y | after Z | ΔS | ΔG | axis | \\|Δ\\| | flags | field | σ |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n"));
    for h in &r.corrected.holes {
        let v = |a: [f64; 3]| {
            format!(
                "{}, {}, {}",
                hole_length(a[0], h),
                hole_length(a[1], h),
                hole_length(a[2], h)
            )
        };
        out.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            h.hole.index,
            h.hole.line,
            h.cycle,
            hole_length(h.hole.x, h),
            hole_length(h.hole.y, h),
            hole_length(h.hole.z, h),
            written(h.written[0], h),
            written(h.written[1], h),
            written(h.written[2], h),
            v(h.ds),
            v(h.dg),
            v(h.axis),
            hole_length(h.magnitude, h),
            flags(h).replace('|', "/"),
            v(h.field),
            hole_length(h.sigma, h)
        ));
    }
    out.push_str(&verdict_figures_md(&verdict));
    if let Some(w) = &r.models.workpiece {
        out.push_str("\n## Workpiece fit\n\n```text\n");
        out.push_str(&w.render_text());
        out.push_str("```\n");
    }
    if let Some(a) = &r.models.axis {
        out.push_str("\n## Axis fit\n\n```text\n");
        out.push_str(&a.report_in(r.sidecar.units.name()).render_text());
        out.push_str("```\n");
    }
    out.push_str(&format!(
        "\n## Verify at the machine\n\n```sh\n{}\n```\n",
        r.verify_command()
    ));
    out
}

/// A length of the verdict's figures: 4 decimals, no negative zero.
fn figure4(v: f64) -> String {
    super::fixed(round6(v), 4)
}

/// The figures the verdict is drawn from: the check holes' residuals against the
/// tolerance, and the axis components' R², leave-one-out RMSD and raw spread.
fn verdict_figures_md(v: &Verdict) -> String {
    let mut out = String::new();
    if let Some(w) = &v.workpiece {
        let u = w.units;
        out.push_str(&format!(
            "\n## Check holes (not fitted; tolerance {} {u})\n\n",
            figure4(w.tolerance)
        ));
        if w.check_holes.is_empty() {
            out.push_str("No check holes in the reference-hole CSV.\n");
        } else {
            out.push_str(&format!(
                "| id | CSV line | residual x | residual y | residual z | \\|r\\| ({u}) | share of tolerance |\n|---|---|---|---|---|---|---|\n"
            ));
            for h in &w.check_holes {
                out.push_str(&format!(
                    "| {} | {} | {} | {} | {} | {} | {:.0} % |\n",
                    h.id.replace('|', "/"),
                    h.row,
                    figure4(h.residual[0]),
                    figure4(h.residual[1]),
                    figure4(h.residual[2]),
                    figure4(h.norm),
                    100.0 * h.norm / w.tolerance
                ));
            }
            out.push_str(&format!(
                "\nLargest {} {u}, mean {} {u}.\n",
                figure4(w.max_check_residual),
                figure4(w.mean_check_residual)
            ));
        }
    }
    if !v.axis.is_empty() {
        out.push_str("\n## Axis components\n\n| component | compensated | R² | RMSD | leave-one-out RMSD | raw spread (std) |\n|---|---|---|---|---|---|\n");
        for c in &v.axis {
            out.push_str(&format!(
                "| {} | {} | {} | {} | {} | {} |\n",
                c.component,
                if c.compensated { "yes" } else { "no" },
                c.r_squared
                    .map_or("-".to_string(), |r| format!("{:.1} %", 100.0 * r)),
                figure4(c.rmsd),
                c.loo_rmsd.map_or("-".to_string(), figure4),
                figure4(c.raw_spread)
            ));
        }
    }
    out
}
