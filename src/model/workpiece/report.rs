//! The workpiece fit's report: the figures of every model and solver, and their text.

use std::fmt::Write as _;

use serde::Serialize;

use super::super::gravity::SagDirection;
use super::super::plane::PlaneFit;
use super::super::residual::{ComponentFieldReport, ResidualSettings};
use super::super::solvers::{GeneticSettings, SolverKind};
use super::super::{Role, Vec3};
use crate::units::Units;

/// Mean, RMS and largest of a set of residual lengths.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Stats {
    /// How many.
    pub n: usize,
    /// Mean length.
    pub mean: f64,
    /// Root mean square.
    pub rms: f64,
    /// Largest.
    pub max: f64,
}

impl Stats {
    /// Over some lengths.
    pub(crate) fn of(values: impl IntoIterator<Item = f64>) -> Stats {
        let v: Vec<f64> = values.into_iter().collect();
        if v.is_empty() {
            return Stats::default();
        }
        let n = v.len() as f64;
        Stats {
            n: v.len(),
            mean: v.iter().sum::<f64>() / n,
            rms: (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            max: v.iter().fold(0.0, |a: f64, &x| a.max(x)),
        }
    }
}

/// A reference hole's residual after a correction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HoleResidual {
    /// Hole id.
    pub id: String,
    /// Its role.
    pub role: Role,
    /// Measured error minus predicted error.
    pub residual: Vec3,
    /// Its length.
    pub norm: f64,
}

/// One solver's answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SolverReport {
    /// Which solver.
    pub solver: SolverKind,
    /// The coefficient, 1/units³.
    pub a: f64,
    /// `F(a) = Σ‖ΔG_i − a·f̃_i·d‖` over the interior holes.
    pub objective: f64,
    /// Residual lengths at the interior (fitted) holes.
    pub interior: Stats,
    /// Residual lengths at the check holes (not fitted: the honest figure).
    pub check: Stats,
    /// Every interior and check hole.
    pub holes: Vec<HoleResidual>,
}

/// A corner hole in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CornerReport {
    /// Hole id.
    pub id: String,
    /// CSV line.
    pub row: usize,
    /// Nominal position.
    pub nominal: Vec3,
    /// Measured minus nominal.
    pub error: Vec3,
    /// Its length.
    pub error_norm: f64,
}

/// The plane in the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaneReport {
    /// The fit.
    #[serde(flatten)]
    pub fit: PlaneFit,
    /// α in degrees (present with `[gravity]`).
    pub alpha_deg: Option<f64>,
    /// β in degrees (present with `[gravity]`).
    pub beta_deg: Option<f64>,
}

/// The gravity half of the report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GravityReport {
    /// Span axis name.
    pub span_axis: &'static str,
    /// Hinged and rolling end.
    pub supports: [f64; 2],
    /// Span length.
    pub span: f64,
    /// Gravity as configured (unit).
    pub gravity: Vec3,
    /// The workpiece frame and the kept and dropped parts of gravity.
    pub sag: SagDirection,
    /// Largest corner sag as a fraction of the mid-span sag (0 when the corners are on
    /// the supports); removed from the sag model, see the module docs.
    pub corner_sag_fraction: f64,
    /// Every solver side by side (theory only with a coefficient).
    pub solvers: Vec<SolverReport>,
    /// The solver that corrects.
    pub chosen: SolverKind,
    /// Which least-squares shape `least-squares` uses.
    pub least_squares_shape: &'static str,
    /// The paper's eq. 18 (with intercept): slope and intercept, for comparison.
    pub least_squares_with_intercept: Option<[f64; 2]>,
    /// The genetic search's settings, bracket included.
    pub genetic: GeneticSettings,
    /// Where the genetic bracket came from.
    pub genetic_bracket_from: &'static str,
    /// Interior holes the average solver skipped (at a support).
    pub average_skipped: Vec<String>,
    /// Residual lengths at interior and check holes with the bilinear surface only.
    pub bilinear_only_interior: Stats,
    /// See `bilinear_only_interior`.
    pub bilinear_only_check: Stats,
}

/// The fit report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorkpieceReport {
    /// Units of every length (and of `a`: 1/units³).
    pub units: Units,
    /// Whether `[bilinear]` corrects.
    pub bilinear_on: bool,
    /// Corner lattice: rows × columns.
    pub lattice: (usize, usize),
    /// The program axes of the lattice plane.
    pub lattice_axes: [&'static str; 2],
    /// Corner errors.
    pub corners: Vec<CornerReport>,
    /// The plane through the measured reference holes.
    pub plane: PlaneReport,
    /// The gravity model, when on.
    pub gravity: Option<GravityReport>,
    /// Things worth knowing.
    pub warnings: Vec<String>,
    /// The residual field after the models.
    pub residual: Option<ResidualReport>,
}

/// A check hole's residual before and after the residual field.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckResidual {
    /// Hole id.
    pub id: String,
    /// CSV line.
    pub row: usize,
    /// Measured error minus the models' prediction.
    pub before: Vec3,
    /// The same minus the field.
    pub after: Vec3,
    /// Length of `before`.
    pub before_norm: f64,
    /// Length of `after`.
    pub after_norm: f64,
    /// Predictive standard deviation of the correction there, per component.
    pub sd: Vec3,
}

/// The residual field's part of the fit report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResidualReport {
    /// `[residual]` as given.
    pub settings: ResidualSettings,
    /// The input axes of the field (the lattice plane's).
    pub inputs: Vec<&'static str>,
    /// Fitting holes (corner and interior); check holes never enter the field.
    pub points: usize,
    /// Whether any component is applied.
    pub applied: bool,
    /// Per component x, y, z.
    pub components: Vec<ComponentFieldReport>,
    /// Residual lengths at the check holes with the models alone.
    pub check_before: Stats,
    /// Residual lengths at the check holes with the field (equal to `check_before`
    /// when it is off).
    pub check_after: Stats,
    /// Every check hole.
    pub check: Vec<CheckResidual>,
    /// Standard deviation of the gravity coefficient (1/units³), when fitted.
    pub coefficient_sd: Option<f64>,
}

impl WorkpieceReport {
    /// The report as text for people, every number with its unit.
    pub(crate) fn render_text(&self) -> String {
        let r = self;
        let u = r.units.name();
        let mut s = String::new();
        let v = |p: &Vec3| format!("({:+.4}, {:+.4}, {:+.4})", p.x, p.y, p.z);
        let _ = writeln!(s, "workpiece model (lengths in {u})");
        let _ = writeln!(
            s,
            "bilinear surface: {} × {} corner lattice in the {}{} plane{}",
            r.lattice.0,
            r.lattice.1,
            r.lattice_axes[0],
            r.lattice_axes[1],
            if r.bilinear_on {
                ""
            } else {
                " (used to separate gravity only: [bilinear] is off)"
            }
        );
        let _ = writeln!(s, "  corner errors:");
        for c in &r.corners {
            let _ = writeln!(
                s,
                "    {:<10} line {:<4} at {}  error {} {u}  |{:.4}| {u}",
                c.id,
                c.row,
                v(&c.nominal),
                v(&c.error),
                c.error_norm
            );
        }
        let p = &r.plane;
        let _ = writeln!(
            s,
            "plane through {} measured reference holes: normal {}, flatness rms {:.4} {u}, max {:.4} {u}",
            p.fit.points,
            v(&p.fit.normal),
            p.fit.flatness_rms,
            p.fit.flatness_max
        );
        if let Some(g) = &r.gravity {
            let _ = writeln!(
                s,
                "gravity sag: span along {} from {} to {} {u} (l = {} {u}); α = {:.4}°, β = {:.4}°",
                g.span_axis,
                g.supports[0],
                g.supports[1],
                g.span,
                g.sag.alpha.to_degrees(),
                g.sag.beta.to_degrees()
            );
            let _ = writeln!(
                s,
                "  sag direction {} keeps {:.2}% of gravity; dropped: span component {:+.4}, normal component {:+.4} (unit gravity)",
                v(&g.sag.unit),
                100.0 * g.sag.kept,
                g.sag.dropped_span,
                g.sag.dropped_normal
            );
            let _ = writeln!(
                s,
                "  corner holes sag {:.2}% of mid-span (removed from the sag model)",
                100.0 * g.corner_sag_fraction
            );
            let _ = writeln!(
                s,
                "  bilinear only: interior mean {:.4} {u} max {:.4} {u}; check mean {:.4} {u} max {:.4} {u}",
                g.bilinear_only_interior.mean,
                g.bilinear_only_interior.max,
                g.bilinear_only_check.mean,
                g.bilinear_only_check.max
            );
            let _ = writeln!(
                s,
                "  {:<15} {:>14} {:>12} {:>11} {:>11} {:>11} {:>11}",
                "solver",
                format!("a (1/{u}³)"),
                format!("F(a) {u}"),
                "int. mean",
                "int. max",
                "check mean",
                "check max"
            );
            for sr in &g.solvers {
                let _ = writeln!(
                    s,
                    "  {:<15} {:>14.6e} {:>12.4} {:>11.4} {:>11.4} {:>11.4} {:>11.4}",
                    format!(
                        "{}{}",
                        sr.solver,
                        if sr.solver == g.chosen { " *" } else { "" }
                    ),
                    sr.a,
                    sr.objective,
                    sr.interior.mean,
                    sr.interior.max,
                    sr.check.mean,
                    sr.check.max,
                );
            }
            let _ = writeln!(s, "  * = used for the correction; residuals in {u}");
            let _ = writeln!(s, "  least squares: {}", g.least_squares_shape);
            if let Some([slope, icpt]) = g.least_squares_with_intercept {
                let _ = writeln!(
                    s,
                    "  least squares with intercept (eq. 18 as printed): a = {slope:.6e} 1/{u}³, intercept {icpt:.4} {u} (not used)"
                );
            }
            let _ = writeln!(
                s,
                "  genetic: bracket [{:.4e}, {:.4e}] 1/{u}³ from {}, seed {}, population {}, generations {}",
                g.genetic.bracket[0],
                g.genetic.bracket[1],
                g.genetic_bracket_from,
                g.genetic.seed,
                g.genetic.population,
                g.genetic.generations
            );
            if !g.average_skipped.is_empty() {
                let _ = writeln!(
                    s,
                    "  average skipped (at a support): {}",
                    g.average_skipped.join(", ")
                );
            }
        }
        if let Some(f) = &r.residual {
            s.push_str(&render_residual(f, u));
        }
        for w in &r.warnings {
            let _ = writeln!(s, "warning: {w}");
        }
        s
    }
}

/// The residual field's part of the text report.
fn render_residual(f: &ResidualReport, u: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "residual field ([residual] method = \"{}\", hyper-parameters by {}): {} fitting holes (corner and interior) over {}; check holes are not in it",
        match f.settings.method {
            super::super::residual::Method::Auto => "auto",
            super::super::residual::Method::Gp => "gp",
            super::super::residual::Method::None => "none",
        },
        f.settings.select.name(),
        f.points,
        f.inputs.join("")
    );
    s.push_str(&render_components(&f.components, u));
    if let Some(a) = f.coefficient_sd {
        let _ = writeln!(
            s,
            "  gravity coefficient standard deviation {a:.4e} 1/{u}³ (in the per-hole σ)"
        );
    }
    let _ = writeln!(
        s,
        "  check holes: mean {:.4} {u} max {:.4} {u} without the field; mean {:.4} {u} max {:.4} {u} with it",
        f.check_before.mean, f.check_before.max, f.check_after.mean, f.check_after.max
    );
    for c in &f.check {
        let _ = writeln!(
            s,
            "    {:<10} line {:<4} |{:.4}| → |{:.4}| {u}  2σ {:.4} {u}",
            c.id,
            c.row,
            c.before_norm,
            c.after_norm,
            2.0 * c.sd.norm()
        );
    }
    s
}

/// One line per component field (shared with the axis report).
pub(crate) fn render_components(components: &[ComponentFieldReport], u: &str) -> String {
    let mut s = String::new();
    for c in components {
        let params = match (c.kernel, c.signal_sd, c.noise_sd) {
            (Some(k), Some(sig), Some(noise)) => format!(
                "{k}, length {} {u}, σ {sig:.4} {u}, noise τ {noise:.4} {u}; ",
                c.length_scale
                    .iter()
                    .map(|l| format!("{l:.1}"))
                    .collect::<Vec<_>>()
                    .join(" × ")
            ),
            _ => String::new(),
        };
        let _ = writeln!(s, "  {}: {params}{}", c.component, c.reason);
    }
    s
}
