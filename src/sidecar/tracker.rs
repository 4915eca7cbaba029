//! The laser-tracker CSV of the axis grid: one row per commanded point and run.

use super::table::{Table, TableProblem};
use super::SidecarError;
use crate::model::{Approach, TrackerPoint};
use crate::units::Units;

/// Reads the rows of a tracker table; `csv` is the path shown in messages.
pub(super) fn parse(
    text: &str,
    csv: &str,
    units: Units,
) -> Result<Vec<TrackerPoint>, SidecarError> {
    let table_err = |problem| SidecarError::Table {
        csv: csv.to_string(),
        problem,
    };
    let t = Table::parse(text).map_err(table_err)?;
    let cols = t.positions(units).map_err(table_err)?;
    let run = t.find("run", units).map_err(table_err)?;
    let direction = t.find("direction", units).map_err(table_err)?;
    if t.rows.is_empty() {
        return Err(table_err(TableProblem::NoRows));
    }
    let mut points = Vec::with_capacity(t.rows.len());
    for row in &t.rows {
        let (commanded, measured) = t.position_pair(row, &cols).map_err(table_err)?;
        let dir = match t.opt_text(row, direction) {
            None => None,
            Some("+") => Some(Approach::Positive),
            Some("-") => Some(Approach::Negative),
            Some(other) => {
                return Err(SidecarError::Rows {
                    csv: csv.to_string(),
                    at: Some((row.line, row.col(direction.unwrap_or(0)))),
                    problem: format!(
                    "column `direction`: `{other}` is not an approach direction; write `+` or `-`"
                ),
                })
            }
        };
        points.push(TrackerPoint {
            commanded,
            measured,
            run: t.opt_text(row, run).map(str::to_string),
            direction: dir,
            row: row.line,
        });
    }
    Ok(points)
}
