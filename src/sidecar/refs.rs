//! The reference-hole CSV: one row per hole measured by the vision system.

use std::collections::HashMap;

use super::config::{evaluated_by_gravity, within_supports};
use super::table::Table;
use super::{GravityOptions, SidecarError};
use crate::model::solvers::SolverKind;
use crate::model::workpiece::CornerLattice;
use crate::model::{ReferenceHole, Role};
use crate::units::Units;

const ROLES: &str = "`corner`, `interior`, `check`";

/// Reads the rows of a reference-hole table; `csv` is the path shown in messages.
pub(super) fn parse(
    text: &str,
    csv: &str,
    units: Units,
) -> Result<Vec<ReferenceHole>, SidecarError> {
    let table_err = |problem| SidecarError::Table {
        csv: csv.to_string(),
        problem,
    };
    let t = Table::parse(text).map_err(table_err)?;
    let col = |name: &str| t.require(name, units).map_err(table_err);
    let id = col("id")?;
    let role = col("role")?;
    let cols = t.positions(units).map_err(table_err)?;
    if t.rows.is_empty() {
        return Err(table_err(super::table::TableProblem::NoRows));
    }
    let mut holes = Vec::with_capacity(t.rows.len());
    let mut seen: HashMap<String, usize> = HashMap::new();
    for row in &t.rows {
        let id_text = t.text(row, id).map_err(table_err)?.to_string();
        if let Some(first) = seen.get(&id_text) {
            return Err(SidecarError::Rows {
                csv: csv.to_string(),
                at: Some((row.line, row.col(id))),
                problem: format!(
                    "column `id`: `{id_text}` is used again (first on line {first}); give every hole a unique id"
                ),
            });
        }
        seen.insert(id_text.clone(), row.line);
        let role_text = t.text(row, role).map_err(table_err)?;
        let role = match role_text.to_ascii_lowercase().as_str() {
            "corner" => Role::Corner,
            "interior" => Role::Interior,
            "check" => Role::Check,
            _ => {
                return Err(SidecarError::Rows {
                    csv: csv.to_string(),
                    at: Some((row.line, row.col(role))),
                    problem: format!(
                        "column `role`: unknown role `{role_text}`; use one of {ROLES}"
                    ),
                })
            }
        };
        let (nominal, measured) = t.position_pair(row, &cols).map_err(table_err)?;
        holes.push(ReferenceHole {
            id: id_text,
            role,
            nominal,
            measured,
            row: row.line,
        });
    }
    Ok(holes)
}

/// Checks what the workpiece models need: a valid corner lattice (returned, for the fit),
/// and with gravity on, interior holes to fit and every evaluated hole between the
/// supports.
pub(super) fn validate(
    holes: &[ReferenceHole],
    csv: &str,
    gravity: Option<&GravityOptions>,
) -> Result<CornerLattice, SidecarError> {
    // A row's problem found after reading: the row's line, column 1.
    let rows = |line: Option<usize>, problem: String| SidecarError::Rows {
        csv: csv.to_string(),
        at: line.map(|l| (l, 1)),
        problem,
    };
    let corners: Vec<&ReferenceHole> = holes.iter().filter(|h| h.role == Role::Corner).collect();
    if corners.len() < 4 {
        let lines = if corners.is_empty() {
            "none".to_string()
        } else {
            corners
                .iter()
                .map(|h| format!("`{}` on line {}", h.id, h.row))
                .collect::<Vec<_>>()
                .join(", ")
        };
        return Err(rows(
            None,
            format!(
                "column `role`: {} corner holes found ({lines}), at least four are needed, one at each corner of the drilling region; mark them with role `corner`",
                corners.len()
            ),
        ));
    }
    let lattice = CornerLattice::of(holes).map_err(|e| rows(None, e.to_string()))?;
    if let Some(g) = gravity {
        let axis = crate::model::AXIS_NAMES[g.span_axis];
        for h in holes.iter().filter(|h| evaluated_by_gravity(h.role)) {
            if !within_supports(g, h.nominal) {
                return Err(rows(
                    Some(h.row),
                    format!(
                        "column `{axis}`: {} hole `{}` at {axis} = {} lies outside the supports [{}, {}]; move it between the supports or check [gravity] supports",
                        h.role,
                        h.id,
                        h.nominal[g.span_axis],
                        g.supports[0],
                        g.supports[1]
                    ),
                ));
            }
        }
        if g.solver != SolverKind::Theory && !holes.iter().any(|h| h.role == Role::Interior) {
            return Err(rows(
                None,
                "column `role`: no interior holes, so the gravity coefficient cannot be fitted; add rows with role `interior` or use solver = \"theory\""
                    .to_string(),
            ));
        }
    }
    Ok(lattice)
}
