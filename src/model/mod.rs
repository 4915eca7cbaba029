//! Error models fitted from measurements: the workpiece models of the combined hole
//! correction (bilinear surface, plane, gravity sag and its coefficient solvers) and the
//! axis response surface of the machine's positioning error.
//!
//! The plain data types shared by the sidecar loader and the models live here.

use serde::{Deserialize, Serialize};

/// A 3-vector of lengths, in the units of the sidecar unless said otherwise.
pub type Vec3 = nalgebra::Vector3<f64>;

/// The names of the three axes, in index order (0 = X, 1 = Y, 2 = Z), as the sidecar
/// and the reports write them.
pub(crate) const AXIS_NAMES: [&str; 3] = ["x", "y", "z"];

/// What a reference hole is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Role {
    /// On the frames: defines the bilinear lattice; carries no gravity error.
    Corner,
    /// Identifies the gravity coefficient.
    Interior,
    /// Not fitted: only evaluated, to show the fit's honest error.
    Check,
}

impl std::fmt::Display for Role {
    /// The role as the CSV `role` column writes it: `corner`, `interior`, `check`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Role::Corner => "corner",
            Role::Interior => "interior",
            Role::Check => "check",
        })
    }
}

/// One reference hole measured by the vision system.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ReferenceHole {
    /// Unique name from the CSV `id` column.
    pub id: String,
    /// What the hole is used for.
    pub role: Role,
    /// Nominal position, program coordinates.
    pub nominal: Vec3,
    /// Measured position, program coordinates.
    pub measured: Vec3,
    /// 1-based line number of the row in its CSV file (for error messages).
    pub row: usize,
}

impl ReferenceHole {
    /// Measured minus nominal.
    pub(crate) fn error(&self) -> Vec3 {
        self.measured - self.nominal
    }
}

/// Approach direction of a tracker measurement (ISO 230-2 `↑` / `↓`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
pub enum Approach {
    /// Approached in the positive direction (`+`).
    Positive,
    /// Approached in the negative direction (`-`).
    Negative,
}

/// One laser-tracker measurement of the machine's positioning.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TrackerPoint {
    /// Commanded position, machine coordinates.
    pub commanded: Vec3,
    /// Measured actual position, machine coordinates.
    pub measured: Vec3,
    /// The `run` column, when present.
    pub run: Option<String>,
    /// The `direction` column, when present.
    pub direction: Option<Approach>,
    /// 1-based line number of the row in its CSV file (for error messages).
    pub row: usize,
}

impl TrackerPoint {
    /// Positioning error: measured minus commanded.
    pub(crate) fn error(&self) -> Vec3 {
        self.measured - self.commanded
    }
}

/// What to do with a point outside the region a model was fitted on.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum Outside {
    /// Refuse the job, naming the point.
    #[default]
    Refuse,
    /// Evaluate the model outside its region (flagged).
    Extrapolate,
    /// Evaluate the model at the nearest point of its region (flagged).
    Clamp,
}

pub mod axis;
pub mod bilinear;
pub mod gravity;
pub mod iso230;
pub mod plane;
pub mod residual;
pub mod solvers;
pub mod surface;
pub mod workpiece;
