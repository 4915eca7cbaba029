//! The machine-readable report: a versioned schema (`schema_version`, described by
//! `schemas/report.schema.json`), stable key order, every length with its unit: the
//! top-level `units` says which unit each part is in, and every object with lengths
//! names its unit again (`units` or `unit`).
//!
//! Version 2 added the top-level `units` object and labels the axis fit in the
//! sidecar's units (version 1 always said mm). Version 3: a hole's `corrected` is the
//! position as the corrected program writes it (rounded to the resolution, or the modal
//! value in force), `computed` the unrounded target beside it; `summary.corrected`
//! counts holes whose written position differs from the original; `warnings` carry
//! `program:line:column:`.
//! Version 4 added `summary.milling_left` and `summary.units_source`.
//! Version 5 added `verdict` (first after `tool`), `measurements` (the stamp's hash
//! and every input file with its own sha256) and `verify_command`.
//! Version 6 added the residual fields (`models.*.residual`), each hole's `field`, `sd`,
//! `sigma` and `axis_field`, `summary.max_sigma`, and the axis components' `requested`
//! and `significance`.

use super::{round6, Report};
use serde_json::{json, Value};

/// Version of the JSON report's schema (`schemas/report.schema.json`).
pub const SCHEMA_VERSION: u32 = 6;

/// A 3-vector as a JSON array, each component rounded to 6 decimals.
fn vector3(v: [f64; 3]) -> Value {
    json!([round6(v[0]), round6(v[1]), round6(v[2])])
}

/// Renders the JSON report. Fails only if a fit report cannot be turned into JSON (a
/// bug, never the input): the error says so rather than writing `null` or nothing.
pub(crate) fn render(r: &Report<'_>) -> Result<String, serde_json::Error> {
    let s = r.summary();
    let holes: Vec<Value> = r
        .corrected
        .holes
        .iter()
        .map(|h| {
            json!({
                "index": h.hole.index,
                "line": h.hole.line,
                "cycle": h.cycle,
                "units": h.hole.units,
                "nominal": {"x": round6(h.hole.x), "y": round6(h.hole.y), "z": round6(h.hole.z), "r": round6(h.hole.r)},
                "corrected": {"x": round6(h.written[0]), "y": round6(h.written[1]), "z": round6(h.written[2]), "r": round6(h.written[3])},
                "computed": {"x": round6(h.corrected[0]), "y": round6(h.corrected[1]), "z": round6(h.corrected[2]), "r": round6(h.corrected[3])},
                "ds": vector3(h.ds),
                "dg": vector3(h.dg),
                "axis": vector3(h.axis),
                "total": vector3(h.total),
                "magnitude": round6(h.magnitude),
                "flags": h.flags,
                "field": vector3(h.field),
                "sd": vector3(h.sd),
                "sigma": round6(h.sigma),
                "axis_field": vector3(h.axis_field),
            })
        })
        .collect();
    let workpiece = match &r.models.workpiece {
        Some(w) => Some(serde_json::to_value(w.report())?),
        None => None,
    };
    let axis = match &r.models.axis {
        Some(a) => Some(serde_json::to_value(a.report_in(r.sidecar.units.name()))?),
        None => None,
    };
    let models = json!({
        "workpiece": workpiece,
        "axis": axis,
    });
    let verdict = r.verdict();
    let verdict = json!({
        "level": verdict.level,
        "checks": verdict.checks.iter().map(|c| json!({"subject": c.subject, "level": c.level, "reason": c.reason})).collect::<Vec<_>>(),
        "workpiece": verdict.workpiece.as_ref().map(|w| json!({
            "units": w.units,
            "tolerance": round6(w.tolerance),
            "check_holes": w.check_holes.iter().map(|h| json!({"id": h.id, "row": h.row, "residual": vector3(h.residual), "norm": round6(h.norm)})).collect::<Vec<_>>(),
            "max_check_residual": round6(w.max_check_residual),
            "mean_check_residual": round6(w.mean_check_residual),
        })),
        "axis": verdict.axis.iter().map(|c| json!({
            "component": c.component,
            "compensated": c.compensated,
            "r_squared": c.r_squared.map(round6),
            "rmsd": round6(c.rmsd),
            "loo_rmsd": c.loo_rmsd.map(round6),
            "raw_spread": round6(c.raw_spread),
            "unit": r.sidecar.units,
        })).collect::<Vec<_>>(),
    });
    let v = json!({
        "schema_version": SCHEMA_VERSION,
        "tool": format!("holecomp {}", crate::correct::VERSION),
        "verdict": verdict,
        "units": {
            "holes": s.units,
            "models": r.sidecar.units,
            "angles": "rad, except keys ending in _deg (degrees)",
            "gravity_coefficient": format!("1/{}^3", r.sidecar.units),
        },
        "program": {"path": r.program, "sha256": r.corrected.program_sha256, "dialect": r.dialect},
        "output": r.output,
        "sidecar": {"path": r.sidecar.path.display().to_string(), "sha256": r.corrected.sidecar_sha256, "units": r.sidecar.units},
        "measurements": {
            "sha256": r.corrected.measurements_sha256,
            "files": r.inputs().iter().map(|f| json!({"role": f.role, "path": f.path.display().to_string(), "sha256": f.sha256})).collect::<Vec<_>>(),
        },
        "models_on": r.models_in_words(),
        "summary": {
            "holes": s.holes,
            "corrected": s.corrected,
            "max_correction": round6(s.max_correction),
            "mean_correction": round6(s.mean_correction),
            "flagged": s.flagged,
            "units": s.units,
            "milling_left": s.milling_left,
            "units_source": s.units_source,
            "max_sigma": round6(s.max_sigma),
        },
        "models": models,
        "holes": holes,
        "warnings": r.warnings(),
        "verify_command": r.verify_command(),
    });
    let mut out = serde_json::to_string_pretty(&v)?;
    out.push('\n');
    Ok(out)
}
