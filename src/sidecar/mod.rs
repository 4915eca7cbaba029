//! The measurement sidecar (`*.holecomp.toml`) and its CSV files.
//!
//! [`Sidecar::from_texts`] parses the TOML described in `docs/sidecar.md`, resolves the CSV
//! files relative to the sidecar, asks its caller for their bytes (from disk:
//! [`crate::io::read::sidecar`]), reads them with the tolerant [`table`] reader and
//! validates everything a model will rely on, so that a fit never starts on input that cannot be right. Every
//! problem is a [`SidecarError`] whose `Display` is the complete message a user reads: it
//! names the file and the field, or the CSV line and column, and says what to do.
//!
//! All lengths in a [`Sidecar`] are in its `units`; nothing is converted here.

mod config;
mod error;
mod messages;
mod refs;
pub mod table;
mod tracker;

use std::path::{Path, PathBuf};

use serde::Serialize;

pub use error::SidecarError;

use crate::model::axis::AxisOptions;
pub(crate) use crate::model::gravity::GravityOptions;
use crate::model::residual::ResidualSettings;
use crate::model::workpiece::{CornerLattice, FitError, WorkpieceFit, WorkpieceOptions};
use crate::model::{Outside, ReferenceHole, TrackerPoint, Vec3};
use crate::units::Units;

/// A loaded and validated sidecar.
#[derive(Clone, Debug, Serialize)]
pub struct Sidecar {
    /// The sidecar's path as the user gave it.
    pub path: PathBuf,
    /// The raw bytes of the sidecar file, for the sha256 stamp.
    #[serde(skip)]
    pub(crate) bytes: Vec<u8>,
    /// Units of the sidecar and of its CSV files.
    pub units: Units,
    /// Reference holes (empty when `[reference_holes]` is absent).
    pub reference_holes: Vec<ReferenceHole>,
    /// The reference-hole CSV, as resolved against the sidecar (absent when not given).
    pub reference_csv: Option<PathBuf>,
    /// `[bilinear]`: the non-gravity correction, if on.
    pub bilinear: Option<BilinearConfig>,
    /// `[gravity]`: the beam-sag correction, if on.
    pub gravity: Option<GravityOptions>,
    /// `[axis]`: the axis response-surface compensation, if on.
    pub axis: Option<AxisConfig>,
    /// `[limits]`.
    pub limits: Limits,
    /// Every file the sidecar consists of, the TOML first, then each CSV it reads, with
    /// its sha256: what the stamp's and the reports' measurement hash covers.
    pub inputs: Vec<InputFile>,
    /// `[residual]`: the residual field after the workpiece model.
    pub residual: ResidualSettings,
    /// The corner lattice of the reference holes, built when validating them (when
    /// `[bilinear]` or `[gravity]` is on); the workpiece fit uses it.
    #[serde(skip)]
    pub(crate) lattice: Option<CornerLattice>,
}

/// One file of the measurements.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InputFile {
    /// What it is: `sidecar` for the TOML, else the sidecar field that names it
    /// (`reference_holes.csv`, `axis.csv`).
    pub role: String,
    /// The path as resolved against the sidecar.
    pub path: PathBuf,
    /// Hex sha256 of its bytes.
    pub sha256: String,
}

/// Hex sha256 of some bytes.
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The one hash of the measurements: sha256 of the manifest that lists each input's
/// sha256 and role, one `<sha256>  <role>` line each, in the sidecar's order (the TOML,
/// then the reference-hole CSV, then the tracker CSV). Paths are left out, so moving the
/// folder keeps the hash; any changed byte in any file changes it.
pub fn measurements_sha256(inputs: &[InputFile]) -> String {
    let mut manifest = String::new();
    for f in inputs {
        manifest.push_str(&format!("{}  {}\n", f.sha256, f.role));
    }
    sha256_hex(manifest.as_bytes())
}

impl Sidecar {
    /// The workpiece models' options: `[bilinear]`, `[gravity]`, `[residual]`.
    pub(crate) fn workpiece_options(&self) -> WorkpieceOptions {
        WorkpieceOptions {
            units: self.units,
            bilinear: self.bilinear.as_ref().map(|b| b.outside),
            gravity: self.gravity.clone(),
            residual: self.residual.clone(),
        }
    }

    /// Fits the workpiece models the sidecar switches on, on the corner lattice built
    /// when it was validated.
    pub fn workpiece_fit(&self) -> Result<WorkpieceFit, FitError> {
        let opts = self.workpiece_options();
        match &self.lattice {
            Some(l) => WorkpieceFit::fit_on(l, &self.reference_holes, &opts),
            None => WorkpieceFit::fit(&self.reference_holes, &opts),
        }
    }

    /// The hash of the TOML and every file it reads ([`measurements_sha256`]).
    pub fn measurements_sha256(&self) -> String {
        measurements_sha256(&self.inputs)
    }

    /// The hole position tolerance of the check-hole verdict, in the sidecar's units:
    /// `[limits] tolerance`, default 0.1 mm.
    pub fn tolerance(&self) -> f64 {
        self.limits
            .tolerance
            .unwrap_or(DEFAULT_TOLERANCE_MM * Units::Mm.factor_to(self.units))
    }
}

/// Default `[limits] tolerance`: 0.1 mm.
pub const DEFAULT_TOLERANCE_MM: f64 = 0.1;

/// `[bilinear]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BilinearConfig {
    /// Drill points outside the corner lattice.
    pub outside: Outside,
}

pub(crate) use crate::model::axis::AxisOrder;

/// `[axis]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisConfig {
    /// The tracker CSV, resolved against the sidecar.
    pub csv: PathBuf,
    /// The tracker measurements.
    pub tracker: Vec<TrackerPoint>,
    /// Polynomial order.
    pub order: AxisOrder,
    /// Which error components (X, Y, Z) are compensated.
    pub components: [bool; 3],
    /// Program origin in machine coordinates.
    pub work_offset: Vec3,
    /// Commanded points outside the measured box.
    pub outside: Outside,
    /// Largest acceptable mean residual in the grid-length study, in `units`
    /// (default 0.02 mm).
    pub grid_threshold: f64,
    /// `[axis.residual]`: the residual field after the response surface.
    pub residual: ResidualSettings,
}

impl AxisConfig {
    /// The axis fit's options.
    pub fn options(&self) -> AxisOptions {
        AxisOptions {
            order: self.order,
            components: self.components,
            outside: self.outside,
            grid_threshold: self.grid_threshold,
            residual: self.residual.clone(),
        }
    }
}

/// `[limits]`.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Limits {
    /// Largest total correction of one hole, in `units` ([`DEFAULT_MAX_CORRECTION_MM`]
    /// when the sidecar does not set it; `None` only in a `Sidecar` built by hand).
    pub max_correction: Option<f64>,
    /// Hole position tolerance for the check-hole verdict, in `units`
    /// (`None`: [`DEFAULT_TOLERANCE_MM`]; use [`Sidecar::tolerance`]).
    pub tolerance: Option<f64>,
    /// Flag holes whose correction's 2σ exceeds this, in `units` (off when absent).
    pub max_uncertainty: Option<f64>,
    /// `max_correction` is the default, not set in the sidecar.
    pub max_correction_is_default: bool,
}

/// `[limits] max_correction` when the sidecar does not set it: 10 mm. A real workpiece
/// or machine error of a drilled structure is a few tenths to a few mm; more than 10 mm
/// is a wrong measurement file (errors in the position columns, another part, another
/// datum), and a hole that far off is scrap, not a correction.
pub const DEFAULT_MAX_CORRECTION_MM: f64 = 10.0;

impl Limits {
    /// The limits of a sidecar without `[limits]`, in `units` (10 mm, or 10 mm in inch).
    pub(crate) fn default_in(units: Units) -> Limits {
        Limits {
            max_correction: Some(DEFAULT_MAX_CORRECTION_MM * Units::Mm.factor_to(units)),
            max_correction_is_default: true,
            tolerance: None,
            max_uncertainty: None,
        }
    }

    /// The limit in words, naming where it comes from.
    pub(crate) fn describe(&self, units: Units) -> String {
        match self.max_correction {
            Some(_) if self.max_correction_is_default => format!(
                "the default max_correction of {DEFAULT_MAX_CORRECTION_MM} mm{} (the sidecar sets no [limits] max_correction)",
                if units == Units::Inch {
                    format!(" = {:.4} inch", DEFAULT_MAX_CORRECTION_MM / 25.4)
                } else {
                    String::new()
                }
            ),
            Some(m) => format!("[limits] max_correction = {m} {units}"),
            None => "no limit".to_string(),
        }
    }
}

/// Share of the reference holes' span beyond which measured minus nominal cannot be a
/// workpiece error: the measured columns then hold something else.
pub const POSITIONS_HINT_SHARE: f64 = 0.05;

impl Sidecar {
    /// When a reference hole's measured position is farther from its nominal one than
    /// [`POSITIONS_HINT_SHARE`] of the reference holes' span (the diagonal of their
    /// nominal bounding box), a sentence saying that the `mx, my, mz` columns hold
    /// measured positions, not errors: the usual mistake behind an absurd correction.
    /// The same test is made on the tracker points of `[axis]` (measured against
    /// commanded, span of the commanded box).
    pub fn positions_hint(&self) -> Option<String> {
        let u = self.units;
        let share = POSITIONS_HINT_SHARE * 100.0;
        let refs: Vec<(Vec3, Vec3, usize, String)> = self
            .reference_holes
            .iter()
            .map(|r| {
                (
                    r.nominal,
                    r.measured,
                    r.row,
                    format!("reference hole {}", r.id),
                )
            })
            .collect();
        if let Some((what, row, off, span)) = far_off(&refs) {
            let csv = self
                .reference_csv
                .as_ref()
                .map_or("the reference-hole CSV".to_string(), |p| {
                    p.display().to_string()
                });
            return Some(format!(
                "note: {what} (line {row} of {csv}) was measured {off:.3} {u} from its nominal position, more than {share:.0} % of the reference holes' span ({span:.3} {u}): the mx, my, mz columns hold the measured positions of the holes, not their errors (measured minus nominal); check that the file is this part's and that those columns are positions"
            ));
        }
        // The same test on the tracker points of [axis], against the commanded positions.
        let a = self.axis.as_ref()?;
        let points: Vec<(Vec3, Vec3, usize, String)> = a
            .tracker
            .iter()
            .map(|t| (t.commanded, t.measured, t.row, "tracker point".to_string()))
            .collect();
        let (what, row, off, span) = far_off(&points)?;
        Some(format!(
            "note: the {what} on line {row} of {} was measured {off:.3} {u} from its commanded position, more than {share:.0} % of the tracker points' span ({span:.3} {u}): the mx, my, mz columns hold the measured positions, not the errors (measured minus commanded); check that the file is this machine's and that those columns are positions",
            a.csv.display()
        ))
    }
}

/// Of (nominal, measured, row, name) points, the one measured farthest from its nominal
/// position when that is more than [`POSITIONS_HINT_SHARE`] of the points' span (the
/// diagonal of their nominal bounding box): (name, row, distance, span).
fn far_off(points: &[(Vec3, Vec3, usize, String)]) -> Option<(String, usize, f64, f64)> {
    let first = points.first()?;
    let (mut lo, mut hi) = (first.0, first.0);
    for p in points {
        lo = lo.inf(&p.0);
        hi = hi.sup(&p.0);
    }
    let span = (hi - lo).norm();
    let worst = points
        .iter()
        .max_by(|a, b| (a.1 - a.0).norm().total_cmp(&(b.1 - b.0).norm()))?;
    let off = (worst.1 - worst.0).norm();
    if off.is_nan() || off <= POSITIONS_HINT_SHARE * span {
        return None;
    }
    Some((worst.3.clone(), worst.2, off, span))
}

impl Sidecar {
    /// Validates a sidecar from memory: `toml` is the sidecar file's bytes, `path` its
    /// name (shown in every message, and the folder the CSV paths it names are resolved
    /// against), `csv` gives the bytes of each CSV file by its resolved path (an
    /// `ErrorKind::NotFound` error reads "no such file"). The same checks and messages
    /// as reading from disk ([`crate::io::read::sidecar`]).
    ///
    /// ```
    /// use std::path::Path;
    /// use holecomp::sidecar::Sidecar;
    ///
    /// let toml = b"units = \"mm\"\n[reference_holes]\ncsv = \"panel.csv\"\n[bilinear]\n";
    /// let csv = "id,role,x,y,z,mx,my,mz\n\
    ///            C1,corner,0,0,0,0.1,0,0\n\
    ///            C2,corner,1000,0,0,1000.1,0,0\n\
    ///            C3,corner,1000,500,0,1000.2,500,0\n\
    ///            C4,corner,0,500,0,0.2,500,0\n";
    /// let side = Sidecar::from_texts(Path::new("job/panel.holecomp.toml"), toml, |p: &Path| {
    ///     assert_eq!(p, Path::new("job/panel.csv"));
    ///     Ok(csv.as_bytes().to_vec())
    /// })?;
    /// let fit = side.workpiece_fit()?;
    /// let c = fit.correction([500.0, 250.0, 0.0].into())?;
    /// assert!((c.ds.x - 0.15).abs() < 1e-9);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn from_texts<F>(path: &Path, toml: &[u8], mut csv: F) -> Result<Sidecar, SidecarError>
    where
        F: FnMut(&Path) -> std::io::Result<Vec<u8>>,
    {
        let text = std::str::from_utf8(toml).map_err(|e| SidecarError::Invalid {
            file: path.display().to_string(),
            at: None,
            field: None,
            problem: format!(
                "the file is not UTF-8 text (byte {}); save it as UTF-8",
                e.valid_up_to()
            ),
        })?;
        config::parse(text, path, &mut csv)
    }
}

/// Reads and validates a sidecar file (the reading is [`crate::io::read::sidecar`]).
pub use crate::io::read::sidecar as load;
/// Parses and validates sidecar text whose CSV files are read from disk, resolved
/// against `path` (the reading is [`crate::io::read::sidecar_text`]).
pub use crate::io::read::sidecar_text as parse;

/// Resolves a path written in the sidecar against the sidecar's folder, keeping the
/// sidecar's path as the user gave it so the result is meaningful from where they are.
pub(crate) fn resolve(sidecar: &Path, written: &str) -> PathBuf {
    match sidecar.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir.join(written),
        _ => PathBuf::from(written),
    }
}

#[cfg(test)]
mod tests;
