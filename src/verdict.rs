//! The verdict a reviewer reads first: `ok`, `warn` or `fail` per model and for the job,
//! each with a one-line reason, from figures every report shows further down.
//!
//! - Workpiece: the largest residual at the check holes (measured error minus the
//!   correction the fitted models give there; check holes are not fitted, so this is the
//!   fit's honest error) against `[limits] tolerance`: `warn` above half of it, `fail`
//!   above it; `warn` with fewer than [`MIN_CHECK_HOLES`] check holes, or a check hole
//!   outside the models' region (not evaluated).
//! - Axis: per compensated component its R² and leave-one-out RMSD against the raw spread
//!   (standard deviation of the measured error over the tracker rows): `warn` when the
//!   surface explains less than half of the variance, or predicts a left-out point no
//!   better than no compensation at all.
//! - Job: flagged (extrapolated, clamped) holes, holes over `max_correction`, milling
//!   moves left uncorrected and assumed units each make a `warn`.
//!
//! The job's overall level is the worst of these. Every rule lives here; the reports,
//! the summary line of `correct` and `--deny` all call [`Verdict::of`].

use crate::correct::{Corrected, Models};
use crate::model::axis::AxisFit;
use crate::model::workpiece::WorkpieceFit;
use crate::model::Role;
use crate::sidecar::{AxisConfig, Sidecar};
use serde::Serialize;

/// Fewer check holes than this: the fit's honest error is not measured well enough.
pub const MIN_CHECK_HOLES: usize = 2;

/// A component's surface explaining less than this share of the variance is a `warn`.
pub const MIN_R_SQUARED: f64 = 0.5;

/// How good a model or the job is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Hash)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum Level {
    /// Nothing to remark.
    Ok,
    /// The reviewer should look at the reason before signing off.
    Warn,
    /// The correction is not trustworthy as it stands.
    Fail,
}

impl Level {
    /// `ok`, `warn`, `fail`.
    pub fn name(self) -> &'static str {
        match self {
            Level::Ok => "ok",
            Level::Warn => "warn",
            Level::Fail => "fail",
        }
    }
}

impl std::fmt::Display for Level {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One line of the verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Check {
    /// `workpiece`, `axis` or `job`.
    pub subject: &'static str,
    /// Its level.
    pub level: Level,
    /// Why, in one line, with the figures.
    pub reason: String,
}

/// A check hole's residual, for the figures below the verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckHole {
    /// The hole's id.
    pub id: String,
    /// 1-based CSV line of its row.
    pub row: usize,
    /// Measured error minus the correction the models give at it (sidecar units).
    pub residual: [f64; 3],
    /// Its length.
    pub norm: f64,
}

/// The figures of the workpiece verdict.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkpieceFigures {
    /// Units of every length (the sidecar's).
    pub units: crate::units::Units,
    /// `[limits] tolerance`.
    pub tolerance: f64,
    /// Every check hole.
    pub check_holes: Vec<CheckHole>,
    /// Largest check residual (0 without check holes).
    pub max_check_residual: f64,
    /// Mean check residual.
    pub mean_check_residual: f64,
}

/// The figures of one axis component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisComponentFigures {
    /// `x`, `y` or `z`.
    pub component: &'static str,
    /// Whether it is compensated (only compensated components are judged).
    pub compensated: bool,
    /// R² of the surface (`None`: the error is constant).
    pub r_squared: Option<f64>,
    /// RMSD of the fit.
    pub rmsd: f64,
    /// Leave-one-out RMSD (`None`: undefined, a point has leverage 1).
    pub loo_rmsd: Option<f64>,
    /// Standard deviation of the measured error component over the tracker rows.
    pub raw_spread: f64,
}

/// The verdict of one job.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Verdict {
    /// The worst of the checks.
    pub level: Level,
    /// Per model (`workpiece`, `axis`, when on) and the job, in that order.
    pub checks: Vec<Check>,
    /// The workpiece figures, when that model is on.
    pub workpiece: Option<WorkpieceFigures>,
    /// The axis figures per component, when that model is on.
    pub axis: Vec<AxisComponentFigures>,
}

fn fmt_len(v: f64) -> String {
    crate::report::fixed(v, 4)
}

fn pct(v: f64) -> String {
    format!("{:.1} %", 100.0 * v)
}

impl Verdict {
    /// The verdict of a correction.
    pub fn of(sidecar: &Sidecar, models: &Models, corrected: &Corrected) -> Verdict {
        let mut checks = Vec::new();
        let workpiece = models.workpiece.as_ref().map(|w| {
            let (check, figures) = workpiece_check(sidecar, w);
            checks.push(check);
            figures
        });
        let mut axis = Vec::new();
        if let (Some(a), Some(cfg)) = (&models.axis, &sidecar.axis) {
            let (check, figures) = axis_check(sidecar, a, cfg);
            checks.push(check);
            axis = figures;
        }
        checks.push(job_check(sidecar, corrected));
        let level = checks.iter().map(|c| c.level).max().unwrap_or(Level::Ok);
        Verdict {
            level,
            checks,
            workpiece,
            axis,
        }
    }

    /// The one-line form for the summary of `correct`: `verdict warn (axis: ...)`.
    pub fn one_line(&self) -> String {
        let worst: Vec<String> = self
            .checks
            .iter()
            .filter(|c| c.level == self.level && c.level != Level::Ok)
            .map(|c| format!("{}: {}", c.subject, c.reason))
            .collect();
        if worst.is_empty() {
            format!("verdict {}", self.level)
        } else {
            format!("verdict {} ({})", self.level, worst.join("; "))
        }
    }
}

/// The workpiece line of the verdict and its figures: every check hole's residual
/// against `[limits] tolerance`.
fn workpiece_check(sidecar: &Sidecar, w: &WorkpieceFit) -> (Check, WorkpieceFigures) {
    let u = sidecar.units;
    let tolerance = sidecar.tolerance();
    let mut holes = Vec::new();
    let mut unevaluated = Vec::new();
    for h in sidecar
        .reference_holes
        .iter()
        .filter(|h| h.role == Role::Check)
    {
        match w.correction(h.nominal) {
            Ok(c) => {
                let r = h.error() - c.total();
                holes.push(CheckHole {
                    id: h.id.clone(),
                    row: h.row,
                    residual: [r.x, r.y, r.z],
                    norm: r.norm(),
                });
            }
            Err(_) => unevaluated.push(h.id.clone()),
        }
    }
    let max = holes.iter().map(|h| h.norm).fold(0.0, f64::max);
    let mean = if holes.is_empty() {
        0.0
    } else {
        holes.iter().map(|h| h.norm).sum::<f64>() / holes.len() as f64
    };
    let worst = holes
        .iter()
        .max_by(|a, b| a.norm.total_cmp(&b.norm))
        .map(|h| h.id.clone())
        .unwrap_or_default();
    let figures = format!(
        "largest check-hole residual {} {u} ({worst}) against tolerance {} {u}",
        fmt_len(max),
        fmt_len(tolerance)
    );
    let (level, reason) = if !max.is_finite() || max > tolerance {
        (
            Level::Fail,
            format!("{figures}: out of tolerance, the correction is not trustworthy"),
        )
    } else if !unevaluated.is_empty() {
        (
            Level::Warn,
            format!(
                "check hole(s) {} lie outside the models' region and were not evaluated; {figures}",
                unevaluated.join(", ")
            ),
        )
    } else if holes.len() < MIN_CHECK_HOLES {
        (
            Level::Warn,
            format!(
                "{} check hole(s), fewer than {MIN_CHECK_HOLES}: the fit's honest error is not measured{}",
                holes.len(),
                if holes.is_empty() {
                    String::new()
                } else {
                    format!(" ({figures})")
                }
            ),
        )
    } else if max > 0.5 * tolerance {
        (
            Level::Warn,
            format!("{figures}: more than half of the tolerance"),
        )
    } else {
        (
            Level::Ok,
            format!(
                "{figures}, mean {} {u} over {} check holes",
                fmt_len(mean),
                holes.len()
            ),
        )
    };
    let check = Check {
        subject: "workpiece",
        level,
        reason,
    };
    let figures = WorkpieceFigures {
        units: u,
        tolerance,
        check_holes: holes,
        max_check_residual: max,
        mean_check_residual: mean,
    };
    (check, figures)
}

/// The axis line of the verdict and every component's figures: R² and leave-one-out
/// RMSD of each compensated component against the raw spread of its measured error.
fn axis_check(
    sidecar: &Sidecar,
    a: &AxisFit,
    cfg: &AxisConfig,
) -> (Check, Vec<AxisComponentFigures>) {
    let u = sidecar.units;
    let mut axis = Vec::new();
    for c in a.components() {
        let k = match c.component {
            "x" => 0,
            "y" => 1,
            _ => 2,
        };
        let errs: Vec<f64> = cfg.tracker.iter().map(|p| p.error()[k]).collect();
        let n = errs.len().max(1) as f64;
        let mean = errs.iter().sum::<f64>() / n;
        let raw_spread = (errs.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n).sqrt();
        let st = &c.surface.stats;
        axis.push(AxisComponentFigures {
            component: c.component,
            compensated: c.compensated,
            r_squared: st.r_squared,
            rmsd: st.rmsd,
            loo_rmsd: st.loo_rmse,
            raw_spread,
        });
    }
    let mut weak = Vec::new();
    let mut fine = Vec::new();
    for f in axis.iter().filter(|f| f.compensated) {
        let loo = f
            .loo_rmsd
            .map_or("undefined".to_string(), |l| format!("{} {u}", fmt_len(l)));
        let text = format!(
            "{}: R² {}, leave-one-out RMSD {loo} vs raw spread {} {u}",
            f.component,
            f.r_squared.map_or("- (constant error)".to_string(), pct),
            fmt_len(f.raw_spread)
        );
        let low_r2 = f.r_squared.is_some_and(|r| r < MIN_R_SQUARED);
        let no_better = f.raw_spread > 0.0 && f.loo_rmsd.is_some_and(|l| l >= f.raw_spread);
        if low_r2 {
            weak.push(format!(
                "{text}: the surface explains less than half of the variance"
            ));
        } else if no_better {
            weak.push(format!(
                "{text}: it predicts a left-out point no better than no compensation"
            ));
        } else {
            fine.push(text);
        }
    }
    let (level, reason) = if weak.is_empty() {
        (Level::Ok, fine.join("; "))
    } else {
        (Level::Warn, weak.join("; "))
    };
    let check = Check {
        subject: "axis",
        level,
        reason,
    };
    (check, axis)
}

/// The job line of the verdict: flagged holes, holes over the limit, milling left
/// uncorrected, assumed units.
fn job_check(sidecar: &Sidecar, c: &Corrected) -> Check {
    let t = &c.tally;
    let (flagged, extrapolated, clamped) = (t.flagged, t.extrapolated, t.clamped);
    let over_limit = if sidecar.limits.max_correction.is_some() {
        t.over_limit
    } else {
        0
    };
    let mut issues = Vec::new();
    if flagged > 0 {
        issues.push(format!(
            "{flagged} flagged hole(s) ({extrapolated} extrapolated, {clamped} clamped)"
        ));
    }
    if over_limit > 0 {
        issues.push(format!("{over_limit} hole(s) over [limits] max_correction"));
    }
    if c.milling > 0 {
        issues.push(format!("{} milling move(s) left uncorrected", c.milling));
    }
    if c.units_source == crate::interp::UnitsSource::Assumed {
        issues.push("the program names no units, so they were assumed".to_string());
    }
    if issues.is_empty() {
        Check {
            subject: "job",
            level: Level::Ok,
            reason: format!(
                "{} hole(s), none flagged, extrapolated or clamped, none over the limit",
                t.holes
            ),
        }
    } else {
        Check {
            subject: "job",
            level: Level::Warn,
            reason: issues.join("; "),
        }
    }
}
