//! The main job: combine the fitted models into one correction per drill point, enforce
//! the limits, and produce the corrected program (patched bytes plus the stamp).
//!
//! Order of the models: the workpiece correction says where the
//! hole really is (`t = p + ΔS + ΔG`, program coordinates); the axis compensation says
//! what to command so the machine arrives at `t` (`c + e(c) = t`, machine coordinates,
//! mapped with the work offset). Each is optional, but a sidecar that enables neither is
//! refused ([`Refusal::NoModel`]): its output would be the input under a corrected name.
//! Nothing here touches the file system.

mod expect;
mod hole;
mod job;
mod models;
mod readback;
mod stamp;
mod tally;

pub use job::{DiffSink, Job, Output, Sinks, Tamper};
pub use models::{ModelError, Models};
pub use readback::{verify, verify_with};
pub use stamp::{find_stamp, stamp_line, stamp_offset, Stamp, FINGERPRINT_DIGITS};
pub use tally::Tally;

use crate::dialect::Dialect;
use crate::interp::DrillPoint;
use crate::rewrite::{self, Emit, Patch, Target};
use crate::sidecar::{InputFile, Sidecar};
use crate::syntax::{Diagnostic, Severity};
use crate::units::Units;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The tool version written into stamps and reports.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// One corrected hole, in program units.
#[derive(Clone, Debug, Serialize)]
pub struct HoleCorrection {
    /// The drill point as programmed.
    pub hole: DrillPoint,
    /// The cycle's name (shared by every hole of the cycle, not one String per hole).
    pub cycle: std::sync::Arc<str>,
    /// Non-gravity part ΔS.
    pub ds: [f64; 3],
    /// Gravity part ΔG.
    pub dg: [f64; 3],
    /// Axis compensation (command minus target).
    pub axis: [f64; 3],
    /// Total correction.
    pub total: [f64; 3],
    /// Length of the total correction.
    pub magnitude: f64,
    /// Where the corrected program drills it.
    pub corrected: [f64; 4],
    /// Anything unusual (outside a model's region).
    pub flags: Vec<String>,
    /// Where the corrected program, read back, drills it: the values as written (rounded
    /// to the controller's resolution) or in force for inherited words. For an explicit
    /// hole R is the height its plunge starts from.
    pub written: [f64; 4],
    /// Whether any written coordinate differs from the original program's.
    pub moved: bool,
    /// A model was evaluated outside its region (`outside = "extrapolate"`).
    pub extrapolated: bool,
    /// A model was evaluated at the edge of its region (`outside = "clamp"`).
    pub clamped: bool,
    /// The workpiece residual field's part of the total: `total = ds + dg + field +
    /// axis`.
    pub field: [f64; 3],
    /// Predictive standard deviation of the correction per component.
    pub sd: [f64; 3],
    /// `‖sd‖`: the standard deviation of the corrected position (the per-hole
    /// uncertainty; `[limits] max_uncertainty` is compared with 2·sigma).
    pub sigma: f64,
    /// The axis residual field's share of `axis` (already in it).
    pub axis_field: [f64; 3],
}

/// What a correction produced.
pub struct Corrected {
    /// The corrected program ([`Job::in_memory`]; empty when it went to a sink).
    pub output: Vec<u8>,
    /// The patches it was made of (the stamp included), in the order of the program;
    /// empty unless the job keeps records ([`Job::records`]).
    pub patches: Vec<Patch>,
    /// Every hole and its correction, in program order; empty unless the job keeps
    /// records.
    pub holes: Vec<HoleCorrection>,
    /// The job's figures (kept whether or not the holes are).
    pub tally: Tally,
    /// Warnings from the interpreter and the rewriter.
    pub warnings: Vec<Diagnostic>,
    /// sha256 of the program as read (the input bytes, before any correction).
    pub program_sha256: String,
    /// sha256 of the sidecar's TOML alone.
    pub sidecar_sha256: String,
    /// The one hash of the measurements: the TOML and every file it reads
    /// ([`crate::sidecar::measurements_sha256`]); the stamp carries it.
    pub measurements_sha256: String,
    /// Every measurement file with its own sha256, the TOML first.
    pub inputs: Vec<InputFile>,
    /// Plunges left by a feed in the plane (milling, not holes), left as programmed.
    pub milling: usize,
    /// Where the program's units came from (assumed, stated with --units, or written).
    pub units_source: crate::interp::UnitsSource,
}

/// Why a correction was refused. Every variant's text is a complete message.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// The program has errors (rendered by the caller, who has the path).
    #[error("the program has {} error(s)", .0.iter().filter(|d| d.severity == Severity::Error).count())]
    Program(Vec<Diagnostic>),
    /// The sidecar enables no model: the output would be the input, named corrected.
    #[error("the sidecar enables no model ({0} has no [bilinear], [gravity] or [axis] table), so nothing would be corrected: enable the models its measurements support (see docs/sidecar.md)")]
    NoModel(String),
    /// The input already carries a stamp.
    #[error("line {0}: the program already carries a holecomp stamp, so it was corrected before; correct the original program, or pass --force to correct it again")]
    Stamped(usize),
    /// The rewriter made patches that overlap: a fault of holecomp, caught before
    /// anything is written.
    #[error("internal error, please report: {0}")]
    Overlap(#[from] crate::rewrite::OverlapError),
    /// Holes a model refuses (outside its region, no convergence), and empty or a new
    /// line and [`Sidecar::positions_hint`].
    #[error("{} hole(s) cannot be corrected:\n{}{}", .0.len(), .0.iter().take(20).map(|s| format!("  {s}")).collect::<Vec<_>>().join("\n"), .1)]
    Holes(Vec<String>, String),
    /// The corrected program, read back, does not drill the corrected holes: a fault of
    /// holecomp, caught before anything is written.
    #[error("internal error, please report it: the corrected program does not drill what the correction computed ({0}); nothing was written")]
    Unverified(String),
    /// A sink could not be written (a full disk): the caller drops what was written.
    #[error("{0}")]
    Sink(std::io::Error),
    /// Corrections over `[limits] max_correction` (or its default).
    #[error("{count} hole(s) would move more than {setting}; the largest:\n{worst}\ncheck the measurements, or set [limits] max_correction higher if the part really is that far off{hint}")]
    Limit {
        /// How many.
        count: usize,
        /// The limit.
        limit: f64,
        /// Its units.
        units: Units,
        /// The setting in words (`[limits] max_correction = 1 mm`, or the default).
        setting: String,
        /// The worst holes, one per line.
        worst: String,
        /// Empty, or a new line and [`Sidecar::positions_hint`].
        hint: String,
    },
}

impl Refusal {
    /// A sink's write error.
    pub(crate) fn from_io(e: std::io::Error) -> Refusal {
        Refusal::Sink(e)
    }
}

/// The sidecar `correct` reads by default: `<PROGRAM without extension>.holecomp.toml`.
pub fn default_sidecar(program: &Path) -> PathBuf {
    program.with_extension("holecomp.toml")
}

/// The corrected program `correct` writes by default: `<stem>.corrected.<ext>` beside
/// the program.
pub fn default_output(program: &Path) -> PathBuf {
    let stem = program
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match program.extension() {
        Some(e) => format!("{stem}.corrected.{}", e.to_string_lossy()),
        None => format!("{stem}.corrected"),
    };
    program.with_file_name(name)
}

/// The original a corrected program was made from when `correct` named it by default:
/// `<stem>.corrected.<ext>` → `<stem>.<ext>`; `None` for any other name.
pub fn original_for(corrected: &Path) -> Option<PathBuf> {
    let name = corrected.file_name()?.to_string_lossy().into_owned();
    let original = if let Some(stem) = name.strip_suffix(".corrected") {
        stem.to_string()
    } else {
        let (head, ext) = name.rsplit_once('.')?;
        let stem = head.strip_suffix(".corrected")?;
        format!("{stem}.{ext}")
    };
    if original.is_empty() || original.starts_with('.') {
        return None;
    }
    Some(corrected.with_file_name(original))
}

/// Hex sha256 of `bytes` (the sidecar's: one implementation for the stamp, the reports
/// and the measurement manifest).
pub use crate::sidecar::sha256_hex as sha256;

/// A front end: how a program's holes are found and how it is rewritten. The
/// word-address dialects are one ([`WordAddress`]); Heidenhain Klartext programs and
/// point tables are others (`crate::heidenhain`).
pub trait FrontEnd {
    /// Walks `src` and moves every hole the program places to `target(hole)`.
    fn rewrite(
        &self,
        src: &[u8],
        target: &mut dyn FnMut(&DrillPoint) -> Target,
    ) -> rewrite::Rewrite;
    /// [`FrontEnd::rewrite`], handing the patches to `to` in order during the walk
    /// instead of returning them ([`rewrite::rewrite_into`]); `None` (without calling
    /// `target`) when this front end collects its patches: the job then calls
    /// `rewrite`. A front end that streams takes the default [`FrontEnd::stamp`].
    fn rewrite_into(
        &self,
        _src: &[u8],
        _target: &mut dyn FnMut(&DrillPoint) -> Target,
        _to: &mut dyn Emit,
    ) -> Option<rewrite::Rewrite> {
        None
    }
    /// The holes `rewrite` moves (in the same order), and the diagnostics.
    fn holes(&self, src: &[u8]) -> (Vec<DrillPoint>, Vec<Diagnostic>);
    /// Where the stamp goes; `None`: the format has no comments, no stamp.
    fn stamp_offset(&self, src: &[u8]) -> Option<usize>;
    /// Adds the stamp `line` at `at` (from [`FrontEnd::stamp_offset`]) to the rewrite's
    /// `patches`; a format may shape it (Klartext gives it a block number).
    fn stamp(&self, _src: &[u8], at: usize, line: String, patches: &mut Vec<Patch>) {
        patches.push(Patch {
            range: at..at,
            text: line,
        });
    }
    /// Hands every hole [`FrontEnd::holes`] finds to `each` as it is found, in the same
    /// order, without keeping them; returns the diagnostics. The read-back walks the
    /// corrected program this way.
    fn walk_holes(&self, src: &[u8], each: &mut dyn FnMut(&DrillPoint)) -> Vec<Diagnostic> {
        let (holes, diagnostics) = self.holes(src);
        holes.iter().for_each(each);
        diagnostics
    }
}

/// The word-address front end of a [`Dialect`].
pub struct WordAddress<'d>(pub &'d Dialect);

impl FrontEnd for WordAddress<'_> {
    fn rewrite(
        &self,
        src: &[u8],
        target: &mut dyn FnMut(&DrillPoint) -> Target,
    ) -> rewrite::Rewrite {
        rewrite::rewrite(src, self.0, target)
    }

    fn rewrite_into(
        &self,
        src: &[u8],
        target: &mut dyn FnMut(&DrillPoint) -> Target,
        to: &mut dyn Emit,
    ) -> Option<rewrite::Rewrite> {
        Some(rewrite::rewrite_into(src, self.0, target, to))
    }

    fn holes(&self, src: &[u8]) -> (Vec<DrillPoint>, Vec<Diagnostic>) {
        let (h, out) = crate::interp::holes(src, self.0);
        (h, out.diagnostics)
    }

    fn stamp_offset(&self, src: &[u8]) -> Option<usize> {
        Some(stamp_offset(src))
    }

    fn walk_holes(&self, src: &[u8], each: &mut dyn FnMut(&DrillPoint)) -> Vec<Diagnostic> {
        // The read-back needs the holes and the diagnostics alone: no tokens, so the
        // usual block (literal coordinates) is read by the interpreter's token-less path.
        struct Each<'a>(&'a mut dyn FnMut(&DrillPoint));
        impl crate::interp::Observer for Each<'_> {
            const TOKENS: bool = false;
            fn block(&mut self, view: &crate::interp::BlockView<'_>) {
                view.holes.iter().for_each(&mut *self.0);
            }
        }
        crate::interp::run(src, self.0, &mut Each(each)).diagnostics
    }
}

/// The flag of a hole whose 2σ (`sigma` in sidecar units) exceeds `[limits]
/// max_uncertainty`; the hole is still corrected (the flag asks for a look, as the
/// uncertainty is of the correction, not a refusal of it).
pub(crate) fn uncertainty_flag(sigma: f64, limit: f64, units: Units) -> Option<String> {
    (2.0 * sigma > limit).then(|| {
        format!(
            "2σ = {:.4} {units} exceeds [limits] max_uncertainty = {limit} {units}",
            2.0 * sigma
        )
    })
}

/// Corrects `src` with the fitted `models`, in memory, keeping every hole's correction
/// and the patch list: [`Job::in_memory`] of [`Job::new`]. `sidecar` gives units, limits
/// and the work offset. Refuses on any program error, model refusal or limit. For
/// another front end, a test hook or sinks that stream, build a [`Job`].
pub fn correct(
    src: &[u8],
    d: &Dialect,
    sidecar: &Sidecar,
    models: &Models,
    force: bool,
) -> Result<Corrected, Refusal> {
    Job {
        force,
        ..Job::new(d, sidecar, models)
    }
    .in_memory(src)
}
