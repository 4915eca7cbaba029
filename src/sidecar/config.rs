//! The TOML half of the sidecar: serde structs that mirror the file, the translation of
//! serde's messages into ours, and the checks that tie the tables together.

use std::path::Path;

use serde::Deserialize;

use super::messages::{dotted, translate, Locator};
use super::{
    refs, resolve, sha256_hex, tracker, AxisConfig, AxisOrder, BilinearConfig, GravityOptions,
    InputFile, Limits, Sidecar, SidecarError,
};
use crate::model::residual::{Kernel, Method, ResidualSettings, Select};
use crate::model::solvers::SolverKind;
use crate::model::{Outside, Role, Vec3};
use crate::units::Units;

/// Default seed of the genetic solver.
pub(crate) const DEFAULT_SEED: u64 = 1;
/// Default population of the genetic solver.
pub(crate) const DEFAULT_POPULATION: usize = 64;
/// Default generations of the genetic solver.
pub(crate) const DEFAULT_GENERATIONS: usize = 120;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    units: Units,
    reference_holes: Option<RawRefs>,
    bilinear: Option<RawBilinear>,
    gravity: Option<RawGravity>,
    axis: Option<RawAxis>,
    limits: Option<RawLimits>,
    residual: Option<RawResidual>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawResidual {
    method: Option<Method>,
    kernel: Option<String>,
    length_scale: Option<Vec<f64>>,
    noise: Option<f64>,
    select: Option<Select>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRefs {
    csv: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBilinear {
    #[serde(default)]
    outside: Outside,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGravity {
    span_axis: String,
    supports: Vec<f64>,
    direction: Vec<f64>,
    solver: Option<SolverKind>,
    coefficient: Option<f64>,
    seed: Option<u64>,
    population: Option<usize>,
    generations: Option<usize>,
    outside: Option<Outside>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAxis {
    csv: String,
    order: Option<toml::Value>,
    components: Option<Vec<String>>,
    work_offset: Option<Vec<f64>>,
    outside: Option<Outside>,
    grid_threshold: Option<f64>,
    residual: Option<RawResidual>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLimits {
    max_correction: Option<f64>,
    tolerance: Option<f64>,
    max_uncertainty: Option<f64>,
}

/// Checks and converts the sidecar text; `read` gives the bytes of a CSV file by its path
/// as resolved against `path`.
pub(super) fn parse(
    text: &str,
    path: &Path,
    read: &mut dyn FnMut(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<Sidecar, SidecarError> {
    let file = path.display().to_string();
    let raw: Raw = toml::from_str(text).map_err(|e| translate(e, text, &file))?;
    let loc = Locator { text };
    let invalid = |table: &str, key: &str, problem: String| SidecarError::Invalid {
        file: file.clone(),
        at: loc.find_key(table, key),
        field: Some(dotted(table, key)),
        problem,
    };
    let units = raw.units;

    // The reference holes are needed by both workpiece models and only by them.
    let needed_by = match (&raw.bilinear, &raw.gravity) {
        (Some(_), Some(_)) => Some("[bilinear] and [gravity] are"),
        (Some(_), None) => Some("[bilinear] is"),
        (None, Some(_)) => Some("[gravity] is"),
        (None, None) => None,
    };
    let mut inputs = vec![InputFile {
        role: "sidecar".to_string(),
        path: path.to_path_buf(),
        sha256: sha256_hex(text.as_bytes()),
    }];
    let (reference_holes, reference_csv) = match (&raw.reference_holes, needed_by) {
        (None, Some(by)) => {
            return Err(SidecarError::Missing {
                file,
                at: None,
                what: "table [reference_holes]".to_string(),
                advice: format!(
                "it is required when {by} on; add `[reference_holes]` with `csv = \"<holes>.csv\"`"
            ),
            })
        }
        (None, None) => (Vec::new(), None),
        (Some(r), _) => {
            let at = loc.find_key("reference_holes", "csv");
            let csv = read_csv(
                path,
                &file,
                CsvField {
                    field: "reference_holes.csv",
                    written: &r.csv,
                    at,
                },
                &mut inputs,
                read,
            )?;
            let holes = refs::parse(&csv.1, &csv.0.display().to_string(), units)?;
            (holes, Some(csv.0))
        }
    };

    let bilinear = raw.bilinear.map(|b| BilinearConfig { outside: b.outside });

    let gravity = match raw.gravity {
        None => None,
        Some(g) => {
            let header = loc.find_header("gravity").map(|l| loc.line_start(l));
            Some(gravity_config(g, &invalid, &file, header)?)
        }
    };

    let lattice = match needed_by {
        None => None,
        Some(_) => {
            let csv = reference_csv
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default();
            Some(refs::validate(&reference_holes, &csv, gravity.as_ref())?)
        }
    };

    let axis = match raw.axis {
        None => None,
        Some(a) => {
            let order = axis_order(a.order.as_ref(), &invalid)?;
            let components = axis_components(a.components.as_deref(), &invalid)?;
            let work_offset = work_offset(a.work_offset.as_deref(), &invalid)?;
            let grid_threshold = grid_threshold(a.grid_threshold, units, &invalid)?;
            let residual = residual_settings(a.residual, "axis.residual", &invalid, units)?;
            let at = loc.find_key("axis", "csv");
            let (csv_path, csv_text) = read_csv(
                path,
                &file,
                CsvField {
                    field: "axis.csv",
                    written: &a.csv,
                    at,
                },
                &mut inputs,
                read,
            )?;
            let tracker = tracker::parse(&csv_text, &csv_path.display().to_string(), units)?;
            Some(AxisConfig {
                csv: csv_path,
                tracker,
                order,
                components,
                work_offset,
                outside: a.outside.unwrap_or_default(),
                grid_threshold,
                residual,
            })
        }
    };

    let limits = limits(raw.limits, units, &invalid)?;

    if raw.residual.is_some() && needed_by.is_none() {
        // The field models what the workpiece model leaves; without one it would be
        // parsed and silently never fitted.
        return Err(SidecarError::Invalid {
            file: file.clone(),
            at: loc.find_header("residual").map(|l| loc.line_start(l)),
            field: Some("residual".to_string()),
            problem: "it fits a field to what the workpiece model leaves, but neither \
                      [bilinear] nor [gravity] is on; add one of them, or remove [residual] \
                      (the axis surface's own field is [axis.residual])"
                .to_string(),
        });
    }
    let residual = residual_settings(raw.residual, "residual", &invalid, units)?;

    Ok(Sidecar {
        path: path.to_path_buf(),
        bytes: text.as_bytes().to_vec(),
        units,
        reference_holes,
        reference_csv,
        bilinear,
        gravity,
        axis,
        limits,
        inputs,
        residual,
        lattice,
    })
}

/// `[axis] order`: an integer from 1 to 4 or `"auto"` (default 2).
fn axis_order(
    order: Option<&toml::Value>,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
) -> Result<AxisOrder, SidecarError> {
    Ok(match order {
        None => AxisOrder::Fixed(2),
        Some(toml::Value::Integer(n)) if (1..=4).contains(n) => AxisOrder::Fixed(*n as u8),
        Some(toml::Value::String(s)) if s.eq_ignore_ascii_case("auto") => AxisOrder::Auto,
        Some(other) => {
            return Err(invalid(
                "axis",
                "order",
                format!("{other} is not an order; write an integer from 1 to 4 or \"auto\""),
            ))
        }
    })
}

/// `[axis] components`: which of x, y, z are compensated (default all three).
fn axis_components(
    components: Option<&[String]>,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
) -> Result<[bool; 3], SidecarError> {
    Ok(match components {
        None => [true; 3],
        Some(list) => {
            let mut c = [false; 3];
            for s in list {
                match axis_index(s) {
                    Some(i) => c[i] = true,
                    None => {
                        return Err(invalid(
                            "axis",
                            "components",
                            format!("unknown component \"{s}\"; use \"x\", \"y\" or \"z\""),
                        ))
                    }
                }
            }
            if c == [false; 3] {
                return Err(invalid(
                    "axis",
                    "components",
                    "the list is empty; name at least one of \"x\", \"y\", \"z\" or remove [axis]"
                        .to_string(),
                ));
            }
            c
        }
    })
}

/// `[axis] work_offset`: the program origin in machine coordinates (default zero).
fn work_offset(
    v: Option<&[f64]>,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
) -> Result<Vec3, SidecarError> {
    Ok(match v {
        None => Vec3::zeros(),
        Some(v) => vec3(v).ok_or_else(|| {
            invalid(
                "axis",
                "work_offset",
                format!(
                    "expected three numbers [x, y, z], found {}; write [x, y, z]",
                    v.len()
                ),
            )
        })?,
    })
}

/// `[axis] grid_threshold`: a positive length (default 0.02 mm in `units`).
fn grid_threshold(
    t: Option<f64>,
    units: Units,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
) -> Result<f64, SidecarError> {
    Ok(match t {
        None => 0.02 * Units::Mm.factor_to(units),
        Some(t) if t.is_finite() && t > 0.0 => t,
        Some(t) => {
            return Err(invalid(
                "axis",
                "grid_threshold",
                format!("{t} is not a positive length; write a length in {units}"),
            ))
        }
    })
}

/// `[limits]`: every length positive; absent, the defaults in `units`.
fn limits(
    limits: Option<RawLimits>,
    units: Units,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
) -> Result<Limits, SidecarError> {
    Ok(match limits {
        None => Limits::default_in(units),
        Some(l) => {
            if let Some(m) = l.max_correction {
                if !(m.is_finite() && m > 0.0) {
                    return Err(invalid(
                        "limits",
                        "max_correction",
                        format!("{m} is not a positive length; write a length in {units}"),
                    ));
                }
            }
            if let Some(t) = l.tolerance {
                if !(t.is_finite() && t > 0.0) {
                    return Err(invalid(
                        "limits",
                        "tolerance",
                        format!("{t} is not a positive length; write the hole position tolerance in {units}"),
                    ));
                }
            }
            if let Some(m) = l.max_uncertainty {
                if !(m.is_finite() && m > 0.0) {
                    return Err(invalid(
                        "limits",
                        "max_uncertainty",
                        format!("{m} is not a positive length; write the largest acceptable 2σ of a correction in {units}, or remove the key to turn the check off"),
                    ));
                }
            }
            Limits {
                max_correction: l
                    .max_correction
                    .or(Limits::default_in(units).max_correction),
                max_correction_is_default: l.max_correction.is_none(),
                tolerance: l.tolerance,
                max_uncertainty: l.max_uncertainty,
            }
        }
    })
}

/// `[residual]` or `[axis.residual]` (`table`); absent means every default
/// (`method = "auto"`, every kernel, parameters fitted).
fn residual_settings(
    r: Option<RawResidual>,
    table: &str,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
    units: Units,
) -> Result<ResidualSettings, SidecarError> {
    let Some(r) = r else {
        return Ok(ResidualSettings::default());
    };
    let kernel = match r.kernel.as_deref().map(|k| k.trim().to_ascii_lowercase()) {
        None => None,
        Some(k) if k == "auto" => None,
        Some(k) => Some(
            Kernel::ALL
                .into_iter()
                .find(|c| c.name() == k)
                .ok_or_else(|| {
                    invalid(
                        table,
                        "kernel",
                        format!("unknown kernel \"{k}\"; use one of \"auto\", \"squared-exponential\", \"matern32\", \"matern52\""),
                    )
                })?,
        ),
    };
    if let Some(l) = &r.length_scale {
        if l.is_empty() || l.len() > 3 || !l.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err(invalid(
                table,
                "length_scale",
                format!("expected one positive length per input axis in {units} (two, [lx, ly], for the workpiece face), found {l:?}; correct it or remove it to fit the length scales"),
            ));
        }
    }
    if let Some(t) = r.noise {
        if !(t.is_finite() && t >= 0.0) {
            return Err(invalid(
                table,
                "noise",
                format!("{t} is not a length; write the measurement noise as a standard deviation in {units} (0 or more), or remove it to fit it"),
            ));
        }
    }
    Ok(ResidualSettings {
        method: r.method.unwrap_or_default(),
        kernel,
        length_scale: r.length_scale,
        noise: r.noise,
        select: r.select.unwrap_or_default(),
    })
}

fn gravity_config(
    g: RawGravity,
    invalid: &dyn Fn(&str, &str, String) -> SidecarError,
    file: &str,
    header: Option<(usize, usize)>,
) -> Result<GravityOptions, SidecarError> {
    let span_axis = axis_index(&g.span_axis).ok_or_else(|| {
        invalid(
            "gravity",
            "span_axis",
            format!(
                "unknown axis \"{}\"; use \"x\", \"y\" or \"z\"",
                g.span_axis
            ),
        )
    })?;
    let supports: [f64; 2] = match g.supports.as_slice() {
        [a, b] => [*a, *b],
        other => {
            return Err(invalid(
                "gravity",
                "supports",
                format!(
                    "expected two numbers [hinged end, rolling end], found {}; write [start, end]",
                    other.len()
                ),
            ))
        }
    };
    if !supports.iter().all(|s| s.is_finite()) || supports[0] == supports[1] {
        return Err(invalid(
            "gravity",
            "supports",
            "the two supports must be different finite positions along the span; correct them"
                .to_string(),
        ));
    }
    let direction = vec3(&g.direction).ok_or_else(|| {
        invalid(
            "gravity",
            "direction",
            format!(
                "expected three numbers [x, y, z], found {}; write e.g. [0.0, -1.0, 0.0]",
                g.direction.len()
            ),
        )
    })?;
    let norm = direction.norm();
    if !(norm.is_finite() && norm > 0.0) {
        return Err(invalid(
            "gravity",
            "direction",
            "the gravity direction is zero; write the direction of gravity in program coordinates, e.g. [0.0, -1.0, 0.0]"
                .to_string(),
        ));
    }
    let solver = g.solver.unwrap_or(SolverKind::Exact);
    if let Some(c) = g.coefficient {
        if !(c.is_finite() && c > 0.0) {
            return Err(invalid(
                "gravity",
                "coefficient",
                format!("{c} is not a positive coefficient; write a = q/(24·E·I) in 1/units³"),
            ));
        }
    }
    if solver == SolverKind::Theory && g.coefficient.is_none() {
        return Err(SidecarError::Missing {
            file: file.to_string(),
            at: header,
            what: "field `gravity.coefficient`".to_string(),
            advice: "solver = \"theory\" uses it; add `coefficient = <q/(24·E·I)>` under [gravity] or choose another solver"
                .to_string(),
        });
    }
    let population = g.population.unwrap_or(super::config::DEFAULT_POPULATION);
    if population < 4 {
        return Err(invalid(
            "gravity",
            "population",
            format!("{population} is too small; use at least 4"),
        ));
    }
    let generations = g.generations.unwrap_or(DEFAULT_GENERATIONS);
    if generations == 0 {
        return Err(invalid(
            "gravity",
            "generations",
            "0 generations do nothing; use at least 1".to_string(),
        ));
    }
    Ok(GravityOptions {
        span_axis,
        supports,
        direction: direction / norm,
        solver,
        coefficient: g.coefficient,
        seed: g.seed.unwrap_or(DEFAULT_SEED),
        population,
        generations,
        outside: g.outside.unwrap_or_default(),
    })
}

fn axis_index(s: &str) -> Option<usize> {
    match s.trim().to_ascii_lowercase().as_str() {
        "x" => Some(0),
        "y" => Some(1),
        "z" => Some(2),
        _ => None,
    }
}

fn vec3(v: &[f64]) -> Option<Vec3> {
    match v {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Some(Vec3::new(*x, *y, *z)),
        _ => None,
    }
}

/// A sidecar field that names a CSV file.
struct CsvField<'a> {
    /// The dotted field (`axis.csv`).
    field: &'a str,
    /// The path as written.
    written: &'a str,
    /// Where the field is in the sidecar.
    at: Option<(usize, usize)>,
}

/// Gets a CSV named by the sidecar from `read`; returns the resolved path and the text,
/// and adds the file with its sha256 to `inputs`.
fn read_csv(
    sidecar: &Path,
    file: &str,
    csv: CsvField<'_>,
    inputs: &mut Vec<InputFile>,
    read: &mut dyn FnMut(&Path) -> std::io::Result<Vec<u8>>,
) -> Result<(std::path::PathBuf, String), SidecarError> {
    let CsvField { field, written, at } = csv;
    let resolved = resolve(sidecar, written);
    let unreadable = |reason: String| SidecarError::CsvUnreadable {
        file: match at {
            Some((l, c)) => format!("{file}:{l}:{c}"),
            None => file.to_string(),
        },
        field: field.to_string(),
        written: written.to_string(),
        shown: resolved.display().to_string(),
        reason,
    };
    let bytes = read(&resolved).map_err(|e| {
        unreadable(match e.kind() {
            std::io::ErrorKind::NotFound => "no such file".to_string(),
            _ => crate::io::reason(&e),
        })
    })?;
    inputs.push(InputFile {
        role: field.to_string(),
        path: resolved.clone(),
        sha256: sha256_hex(&bytes),
    });
    let text = String::from_utf8(bytes).map_err(|e| {
        unreadable(format!(
            "not UTF-8 text (byte {}); export it as UTF-8",
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok((resolved, text))
}

/// Interior and check holes must lie between the supports along the span.
pub(super) fn within_supports(g: &GravityOptions, p: Vec3) -> bool {
    let s = p[g.span_axis];
    let (lo, hi) = if g.supports[0] < g.supports[1] {
        (g.supports[0], g.supports[1])
    } else {
        (g.supports[1], g.supports[0])
    };
    let tol = 1e-9 * (hi - lo);
    s >= lo - tol && s <= hi + tol
}

/// Roles that the gravity fit evaluates along the span.
pub(super) fn evaluated_by_gravity(role: Role) -> bool {
    matches!(role, Role::Interior | Role::Check)
}
