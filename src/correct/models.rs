//! The fitted models of a sidecar, as one bundle the job evaluates per hole.

use crate::model::axis::{AxisError, AxisFit};
use crate::model::workpiece::{FitError, WorkpieceFit};
use crate::sidecar::Sidecar;
use std::path::PathBuf;

/// Why the models of a sidecar cannot be fitted; the text names the file and says
/// what is wrong.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ModelError {
    /// The workpiece model (`[bilinear]`, `[gravity]`) cannot be fitted to the sidecar's
    /// reference holes.
    #[error("{}: {source}{hint}", .sidecar.display())]
    Workpiece {
        /// The sidecar.
        sidecar: PathBuf,
        /// Why.
        source: FitError,
        /// Empty, or a new line and [`Sidecar::positions_hint`].
        hint: String,
    },
    /// The axis model (`[axis]`) cannot be fitted to its tracker CSV.
    #[error("{}: [axis]: {source}", .csv.display())]
    Axis {
        /// The tracker CSV.
        csv: PathBuf,
        /// Why.
        source: AxisError,
    },
}

/// The fitted models of a sidecar.
pub struct Models {
    /// Bilinear + gravity, when `[bilinear]` or `[gravity]` is on.
    pub workpiece: Option<WorkpieceFit>,
    /// The axis response surface, when `[axis]` is on.
    pub axis: Option<AxisFit>,
}

impl Models {
    /// Fits every model the sidecar configures.
    pub fn fit(sidecar: &Sidecar) -> Result<Models, ModelError> {
        let workpiece = if sidecar.bilinear.is_some() || sidecar.gravity.is_some() {
            Some(sidecar.workpiece_fit().map_err(|source| {
                ModelError::Workpiece {
                    sidecar: sidecar.path.clone(),
                    source,
                    hint: sidecar
                        .positions_hint()
                        .map_or(String::new(), |h| format!("\n{h}")),
                }
            })?)
        } else {
            None
        };
        let axis = match &sidecar.axis {
            Some(a) => {
                let opts = a.options();
                Some(
                    AxisFit::fit(&a.tracker, &opts).map_err(|source| ModelError::Axis {
                        csv: a.csv.clone(),
                        source,
                    })?,
                )
            }
            None => None,
        };
        Ok(Models { workpiece, axis })
    }

    /// Whether any model is on.
    pub fn any(&self) -> bool {
        self.workpiece.is_some() || self.axis.is_some()
    }
}
