//! Reports: one [`Report`] value per job, rendered by one module per format. Every
//! renderer is deterministic: the same input gives the same bytes.

pub mod diff;
pub mod html;
pub mod json;
pub mod listing;
pub mod table;

use crate::correct::{Corrected, HoleCorrection, Models};
use crate::sidecar::Sidecar;
use crate::units::Units;
use crate::verdict::Verdict;
use serde::Serialize;

/// Everything a reviewer needs to sign off one job.
pub struct Report<'a> {
    /// The program's path as given.
    pub program: String,
    /// The corrected program's path (or `-`).
    pub output: String,
    /// The dialect's name.
    pub dialect: String,
    /// The original program.
    pub source: &'a [u8],
    /// The sidecar.
    pub sidecar: &'a Sidecar,
    /// The fitted models.
    pub models: &'a Models,
    /// The correction.
    pub corrected: &'a Corrected,
}

/// Summary figures of a correction.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Summary {
    /// Holes found.
    pub holes: usize,
    /// Holes the corrected program drills elsewhere: a written coordinate differs from
    /// the original's (the correction rounds to at least one unit of the resolution).
    pub corrected: usize,
    /// Largest |correction|.
    pub max_correction: f64,
    /// Mean |correction|.
    pub mean_correction: f64,
    /// Holes with a flag.
    pub flagged: usize,
    /// Units of the figures: the program's, or the sidecar's for a program that switches
    /// between G20 and G21.
    pub units: Units,
    /// Milling plunges left as programmed (not holes; holecomp corrects holes only).
    pub milling_left: usize,
    /// The program's units and where they came from, in words.
    pub units_source: String,
    /// Largest per-hole standard deviation of the correction, in `units` (converted
    /// like the corrections for a program that switches between G20 and G21).
    pub max_sigma: f64,
}

impl Report<'_> {
    /// The verdict, per model and for the job ([`Verdict::of`]).
    pub fn verdict(&self) -> Verdict {
        Verdict::of(self.sidecar, self.models, self.corrected)
    }

    /// The exact `holecomp verify` command line to run at the machine: the corrected
    /// program, plus `--original`, `--sidecar` and `--dialect` where `verify` would not
    /// find them by itself.
    pub(crate) fn verify_command(&self) -> String {
        use crate::correct::{default_sidecar, original_for};
        use std::path::Path;
        let mut cmd = String::from("holecomp verify ");
        let program = Path::new(&self.program);
        let original_found = if self.output == "-" {
            cmd.push_str("CORRECTED-PROGRAM");
            false
        } else {
            cmd.push_str(&shell_word(&self.output));
            original_for(Path::new(&self.output)).as_deref() == Some(program)
        };
        if !original_found {
            cmd.push_str(" --original ");
            cmd.push_str(&shell_word(&self.program));
        }
        if default_sidecar(program) != self.sidecar.path {
            cmd.push_str(" --sidecar ");
            cmd.push_str(&shell_word(&self.sidecar.path.display().to_string()));
        }
        if crate::dialect::Dialect::for_path(program).name != self.dialect {
            cmd.push_str(" --dialect ");
            cmd.push_str(&shell_word(&self.dialect));
        }
        if self.corrected.units_source == crate::interp::UnitsSource::Stated {
            if let Some(u) = self.corrected.tally.first_units {
                cmd.push_str(&format!(" --units {u}"));
            }
        }
        cmd
    }

    /// Every measurement file the job read, each with its role, path and own sha256 (the
    /// reports list them one per line).
    pub fn inputs(&self) -> &[crate::sidecar::InputFile] {
        &self.corrected.inputs
    }

    /// The summary figures (from the job's tally: no list of holes is needed).
    pub fn summary(&self) -> Summary {
        let t = &self.corrected.tally;
        // The program's unit; a program that switches G20/G21 gets its figures converted
        // to the sidecar's unit, so no sum or maximum mixes mm and inch.
        let f = t.figures(self.sidecar.units);
        Summary {
            holes: t.holes,
            corrected: t.moved,
            max_correction: f.max_correction,
            mean_correction: f.mean_correction,
            flagged: t.flagged,
            units: f.units,
            milling_left: self.corrected.milling,
            units_source: self.corrected.units_source.describe(f.units),
            max_sigma: f.max_sigma,
        }
    }

    /// The models that are on, in words.
    pub fn models_in_words(&self) -> String {
        let mut v = Vec::new();
        if self.sidecar.bilinear.is_some() {
            v.push("bilinear non-gravity surface");
        }
        if self.sidecar.gravity.is_some() {
            v.push("gravity sag");
        }
        if self
            .models
            .workpiece
            .as_ref()
            .is_some_and(|w| w.field_applied())
        {
            v.push("residual field");
        }
        if self.sidecar.axis.is_some() {
            v.push("axis response surface");
        }
        if self.models.axis.as_ref().is_some_and(|a| a.field_applied()) {
            v.push("axis residual field");
        }
        if v.is_empty() {
            "none (output is the input, unchanged)".to_string()
        } else {
            v.join(" + ")
        }
    }

    /// Renders the report in the format named by `path`'s extension.
    pub fn render_for(
        &self,
        path: &std::path::Path,
        color: diff::Color,
    ) -> Result<Vec<u8>, ReportError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default();
        match ext.as_str() {
            "diff" | "patch" => Ok(self.diff_bytes(color)),
            "json" => Ok(json::render(self)?.into_bytes()),
            "csv" => Ok(table::csv(self)?.into_bytes()),
            "md" => Ok(table::markdown(self).into_bytes()),
            "html" | "htm" => Ok(html::render(self).into_bytes()),
            _ => Err(ReportError::UnknownFormat {
                path: path.to_path_buf(),
                ext,
            }),
        }
    }

    /// The holes with a flag, in program order.
    pub(crate) fn flagged_holes(&self) -> Vec<&HoleCorrection> {
        self.corrected
            .holes
            .iter()
            .filter(|h| !h.flags.is_empty())
            .collect()
    }

    /// Every warning with its place: `program:line:column: message`, as `check` shows it.
    pub fn warnings(&self) -> Vec<String> {
        if self.corrected.warnings.is_empty() {
            return Vec::new();
        }
        let idx = crate::syntax::LineIndex::new(self.source);
        self.corrected
            .warnings
            .iter()
            .map(|w| {
                let (line, col) = idx.line_col(w.range.start);
                format!("{}:{line}:{col}: {}", self.program, w.message)
            })
            .collect()
    }

    /// The unified diff, as text for a screen or a page (bytes that are no UTF-8 are
    /// shown as U+FFFD; the `.diff` file is the raw bytes).
    pub fn diff(&self, color: diff::Color) -> String {
        String::from_utf8_lossy(&self.diff_bytes(color)).into_owned()
    }

    /// The unified diff as bytes: `patch -p1` or `git apply` turns the program into the
    /// corrected one byte for byte.
    pub(crate) fn diff_bytes(&self, color: diff::Color) -> Vec<u8> {
        diff::unified(
            self.source,
            &self.corrected.patches,
            &format!("a/{}", self.program),
            &format!("b/{}", self.output),
            3,
            color,
        )
    }
}

/// A word for a POSIX shell: as it is when it is plain, else in single quotes.
pub(crate) fn shell_word(s: &str) -> String {
    if !s.is_empty()
        && s.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./+,:=@%".contains(&b))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// `v` with `d` decimals, never a negative zero (`-0.000` is written `0.000`): the one
/// fixed-point figure of every report, the verdict and the hole listing.
pub(crate) fn fixed(v: f64, d: usize) -> String {
    let mut s = String::new();
    push_fixed(&mut s, v, d);
    s
}

/// [`fixed`], appended to `out`: `d` decimals, rounded as `format!("{v:.d$}")` rounds
/// the exact value (through the rewriter's one fixed-point formatter,
/// [`crate::rewrite::format::push_fixed`]), and no negative zero.
pub(crate) fn push_fixed(out: &mut String, v: f64, d: usize) {
    use crate::rewrite::format;
    let mut buf = [0u8; format::TEXT_MAX];
    if let Some(len) = format::write_fixed(&mut buf, v, d) {
        format::push_ascii(out, &buf[..len]);
        return;
    }
    let at = out.len();
    if v < 0.0 {
        out.push('-');
    }
    crate::rewrite::format::push_fixed(out, v.abs(), d);
    let written = &out.as_bytes()[at..];
    if written.first() == Some(&b'-') && written[1..].iter().all(|&b| b == b'0' || b == b'.') {
        out.remove(at);
    }
}

/// Rounds for reports: 6 decimals, no negative zero.
pub fn round6(v: f64) -> f64 {
    let r = (v * 1e6).round() / 1e6;
    if r == 0.0 {
        0.0
    } else {
        r
    }
}

/// A coordinate as the corrected program writes it (`h.written`): at the resolution of
/// the hole's units, or with the more digits the program itself used; no negative zero.
pub(crate) fn written(v: f64, h: &HoleCorrection) -> String {
    let min = h.hole.units.min_decimals();
    let d = crate::rewrite::resolution::decimals_of(v, min).unwrap_or(min + 3);
    fixed(v, d)
}

/// A hole's flags as one string.
pub(crate) fn flags(h: &HoleCorrection) -> String {
    h.flags.join("; ")
}

/// A flagged hole as the reports list it: `hole N (line L): flags`.
pub(crate) fn flagged_entry(h: &HoleCorrection) -> String {
    format!("hole {} (line {}): {}", h.hole.index, h.hole.line, flags(h))
}

/// Why a report could not be rendered.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReportError {
    /// The file's extension names no report format.
    #[error("{}: unknown report format `.{ext}`: use {FORMATS_IN_WORDS}", path.display())]
    UnknownFormat {
        /// The report's path as given.
        path: std::path::PathBuf,
        /// Its extension in lower case (empty when it has none).
        ext: String,
    },
    /// The CSV writer failed (it writes into memory, so only on a bug of its own).
    #[error("writing the CSV report: {0}")]
    Csv(#[from] csv::Error),
    /// A part of the JSON report could not be turned into JSON (a bug, not the input).
    #[error("writing the JSON report: {0}")]
    Json(#[from] serde_json::Error),
}

/// The report file extensions (compared in lower case); `.patch` is `.diff`, `.htm` is
/// `.html`.
pub(crate) const FORMATS: &[&str] = &["diff", "patch", "md", "html", "htm", "json", "csv"];

/// The report formats as a user names them.
pub const FORMATS_IN_WORDS: &str = ".diff (or .patch), .md, .html, .json or .csv";

/// Whether `path`'s extension names a report format.
pub fn known_format(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| FORMATS.contains(&e.to_ascii_lowercase().as_str()))
}
