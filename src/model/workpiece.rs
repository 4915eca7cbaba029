//! The combined hole position correction: `ΔP(p) = ΔS(u, v) + ΔG(h)` (Hu et al.).
//!
//! [`WorkpieceFit::fit`] builds the bilinear surface from the corner holes, fits the plane
//! through all measured reference holes, separates the gravity error of every interior
//! hole, `ΔG_i = ΔP_i − ΔS(u_i, v_i)`, and runs all five coefficient solvers side by side;
//! the sidecar's solver is the one that corrects. [`WorkpieceFit::correction`] gives the
//! correction of one drill point: target = `p + ds + dg`.
//!
//! One step goes further than the paper. The paper assumes the corner holes carry no
//! gravity error; that is exact only when they sit on the supports. Corners a little
//! inside the span sag a little, and the bilinear surface then carries that sag too. So
//! the sag model used for separation and correction is the beam curve minus its bilinear
//! blend at the corners, `f̃(p) = f(h) − Σ w_c(p)·f(h_c)`: the combined prediction
//! `ΔS + a·f̃·d` then equals the exact two-part model whatever the corner positions, and
//! is the paper's formula when the corners are on the supports. The report shows how
//! much the corners sag (`corner_sag_fraction`).

mod gravity_fit;
mod report;

use serde::Serialize;

use super::bilinear::{BilinearSurface, Corner, LatticeError, OutsideFlag};
use super::gravity::{GravityOptions, SupportFlag};
use super::plane::fit_plane;
use super::residual::{GpError, ResidualSettings, VectorField};
use super::solvers::{self, SolverKind};
use super::{Outside, ReferenceHole, Role, Vec3, AXIS_NAMES};
use crate::units::Units;
use gravity_fit::{Evaluated, GravityFit};

pub(crate) use report::render_components;
pub use report::{
    CheckResidual, CornerReport, GravityReport, HoleResidual, PlaneReport, ResidualReport,
    SolverReport, Stats, WorkpieceReport,
};

/// Why the workpiece model cannot be fitted or applied.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FitError {
    /// Neither the bilinear surface nor the gravity sag is on.
    #[error("neither [bilinear] nor [gravity] is on, so there is no workpiece model to fit")]
    NoModel,
    /// The corner holes make no surface.
    #[error("corner holes: {0}")]
    Lattice(#[from] CornerLatticeError),
    /// No plane through the reference holes.
    #[error("reference holes: {0}")]
    Plane(#[from] super::plane::PlaneError),
    /// No usable sag direction.
    #[error("[gravity]: {0}")]
    Sag(#[from] super::gravity::SagError),
    /// The coefficient cannot be fitted.
    #[error("[gravity]: {0}")]
    Solver(#[from] solvers::NoInformation),
    /// `[residual]` does not fit the reference holes.
    #[error("[residual]: {0}")]
    Residual(GpError),
    /// A solver whose coefficient this fit did not compute (`theory` without a
    /// coefficient).
    #[error("the {0} solver has no coefficient for this fit")]
    NoCoefficient(SolverKind),
    /// A drill point is outside the corner lattice and `[bilinear] outside = "refuse"`.
    #[error("{0}; set [bilinear] outside = \"extrapolate\" or \"clamp\" to correct it anyway, or add corner holes around it")]
    OutsideLattice(#[from] super::bilinear::OutsideLattice),
    /// A drill point is beyond the supports and `[gravity] outside = "refuse"`.
    #[error("{0}; set [gravity] outside = \"clamp\" or \"extrapolate\" to correct it anyway, or check [gravity] supports")]
    OutsideSupports(#[from] super::gravity::OutsideSupports),
}

/// Corner holes that make no bilinear surface: the lattice error and the name of each
/// corner it refers to (`` `C1` (line 4) ``).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", error.describe(&|i| names.get(i).cloned().unwrap_or_else(|| format!("#{i}"))))]
pub struct CornerLatticeError {
    /// What is wrong, by corner index.
    pub error: LatticeError,
    /// The corners' names, in index order.
    pub names: Vec<String>,
}

/// The bilinear surface through the corner holes of a set of reference holes, built
/// once: the sidecar builds it to validate the holes, the fit uses it.
#[derive(Clone, Debug)]
pub struct CornerLattice {
    surface: BilinearSurface,
    /// Indices of the corner holes, in the surface's corner order.
    corners: Vec<usize>,
    /// What the surface was built from.
    input: Vec<Corner>,
}

impl CornerLattice {
    /// The surface through the holes of role `corner`.
    pub(crate) fn of(holes: &[ReferenceHole]) -> Result<CornerLattice, CornerLatticeError> {
        let corners: Vec<usize> = (0..holes.len())
            .filter(|&i| holes[i].role == Role::Corner)
            .collect();
        let input = corner_input(holes, &corners);
        let surface = BilinearSurface::new(&input).map_err(|error| CornerLatticeError {
            error,
            names: corners
                .iter()
                .map(|&i| format!("`{}` (line {})", holes[i].id, holes[i].row))
                .collect(),
        })?;
        Ok(CornerLattice {
            surface,
            corners,
            input,
        })
    }

    /// Whether this lattice was built from the corner holes of `holes` (not from holes
    /// changed since).
    fn is_of(&self, holes: &[ReferenceHole]) -> bool {
        let corners: Vec<usize> = (0..holes.len())
            .filter(|&i| holes[i].role == Role::Corner)
            .collect();
        corners == self.corners && corner_input(holes, &corners) == self.input
    }
}

/// The surface's input: nominal position and error of the holes at `corners`.
fn corner_input(holes: &[ReferenceHole], corners: &[usize]) -> Vec<Corner> {
    corners
        .iter()
        .map(|&i| Corner {
            nominal: holes[i].nominal,
            error: holes[i].error(),
        })
        .collect()
}

/// Which workpiece models to fit and how (the sidecar's `[bilinear]`, `[gravity]` and
/// `[residual]`).
#[derive(Clone, Debug, PartialEq)]
pub struct WorkpieceOptions {
    /// Units of every length of the reference holes.
    pub units: Units,
    /// `[bilinear]` on: what to do with drill points outside the corner lattice. Off
    /// (`None`), the surface only separates the gravity error.
    pub bilinear: Option<Outside>,
    /// `[gravity]` on: the sag model.
    pub gravity: Option<GravityOptions>,
    /// The residual field after the models.
    pub residual: ResidualSettings,
}

/// Something unusual about one corrected point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum PointFlag {
    /// Outside the corner lattice: the bilinear surface was extrapolated.
    LatticeExtrapolated {
        /// Distance from the lattice.
        distance: f64,
    },
    /// Outside the corner lattice: evaluated at its edge.
    LatticeClamped {
        /// Distance from the lattice.
        distance: f64,
    },
    /// Beyond a support: the beam curve was extrapolated.
    SupportsExtrapolated {
        /// Distance beyond the support.
        beyond: f64,
    },
    /// Beyond a support: no sag applied.
    SupportsClamped {
        /// Distance beyond the support.
        beyond: f64,
    },
}

impl std::fmt::Display for PointFlag {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            PointFlag::LatticeExtrapolated { distance } => {
                write!(f, "{distance:.3} outside the corner lattice, extrapolated")
            }
            PointFlag::LatticeClamped { distance } => {
                write!(
                    f,
                    "{distance:.3} outside the corner lattice, clamped to its edge"
                )
            }
            PointFlag::SupportsExtrapolated { beyond } => {
                write!(f, "{beyond:.3} beyond a support, beam curve extrapolated")
            }
            PointFlag::SupportsClamped { beyond } => {
                write!(f, "{beyond:.3} beyond a support, no sag applied")
            }
        }
    }
}

/// The correction of one point, in sidecar units.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointCorrection {
    /// Non-gravity part `ΔS` (zero when `[bilinear]` is off).
    pub ds: Vec3,
    /// Gravity part `ΔG` (zero when `[gravity]` is off).
    pub dg: Vec3,
    /// Anything unusual (outside the lattice or the supports).
    pub flags: Vec<PointFlag>,
    /// The residual field's part (zero where the field is off).
    pub field: Vec3,
    /// Predictive standard deviation of the correction per component: the field's
    /// posterior where it is on, the RMS of the fitting residuals where it is off, and
    /// the gravity coefficient's standard error.
    pub sd: Vec3,
}

impl PointCorrection {
    /// `ds + dg + field`.
    pub fn total(&self) -> Vec3 {
        self.ds + self.dg + self.field
    }
}

/// The flags of one point: at most one of the bilinear surface and one of the sag, in
/// that order (a fixed-size value, so a correction is made without an allocation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct Flags {
    lattice: Option<PointFlag>,
    supports: Option<PointFlag>,
}

impl Flags {
    /// The flags, lattice first.
    pub(crate) fn iter(&self) -> impl Iterator<Item = &PointFlag> {
        self.lattice.iter().chain(self.supports.iter())
    }
}

/// [`PointCorrection`] as the job evaluates it per hole: the same values, its flags in
/// a [`Flags`] (no `Vec`), `Copy`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Parts {
    pub(crate) ds: Vec3,
    pub(crate) dg: Vec3,
    pub(crate) flags: Flags,
    pub(crate) field: Vec3,
    pub(crate) sd: Vec3,
}

impl Parts {
    fn into_correction(self) -> PointCorrection {
        PointCorrection {
            ds: self.ds,
            dg: self.dg,
            flags: self.flags.iter().copied().collect(),
            field: self.field,
            sd: self.sd,
        }
    }
}

/// `a.hypot(b)`, without the library call when `a` is zero (no gravity coefficient's
/// error to combine, the usual case), where the library's answer is `|b|` (C99 F.10.4.3).
fn hypot(a: f64, b: f64) -> f64 {
    if a == 0.0 {
        b.abs()
    } else {
        a.hypot(b)
    }
}

/// The bilinear blend at a point: (corner index, weight) for the four corners of its
/// patch.
type Blend = [(usize, f64); 4];

/// The fitted workpiece model.
#[derive(Clone, Debug)]
pub struct WorkpieceFit {
    surface: BilinearSurface,
    bilinear: Option<Outside>,
    gravity: Option<GravityFit>,
    field: Option<VectorField>,
    report: WorkpieceReport,
}

impl WorkpieceFit {
    /// Fits the models `opts` switches on (`[bilinear]` or `[gravity]` or both) to the
    /// reference holes.
    pub fn fit(holes: &[ReferenceHole], opts: &WorkpieceOptions) -> Result<WorkpieceFit, FitError> {
        if opts.bilinear.is_none() && opts.gravity.is_none() {
            return Err(FitError::NoModel);
        }
        let lattice = CornerLattice::of(holes)?;
        WorkpieceFit::fit_on(&lattice, holes, opts)
    }

    /// [`WorkpieceFit::fit`] on the corner lattice already built from `holes` (built
    /// again when `holes` changed since).
    pub(crate) fn fit_on(
        lattice: &CornerLattice,
        holes: &[ReferenceHole],
        opts: &WorkpieceOptions,
    ) -> Result<WorkpieceFit, FitError> {
        if opts.bilinear.is_none() && opts.gravity.is_none() {
            return Err(FitError::NoModel);
        }
        let rebuilt;
        let lattice = if lattice.is_of(holes) {
            lattice
        } else {
            rebuilt = CornerLattice::of(holes)?;
            &rebuilt
        };
        let surface = lattice.surface.clone();
        let corners: Vec<&ReferenceHole> = lattice.corners.iter().map(|&i| &holes[i]).collect();
        let measured: Vec<Vec3> = holes.iter().map(|h| h.measured).collect();
        let plane = fit_plane(&measured)?;
        let mut warnings = Vec::new();

        // ΔS at every interior and check hole, extrapolated where needed (and said so).
        let evaluated: Vec<&ReferenceHole> =
            holes.iter().filter(|h| h.role != Role::Corner).collect();
        let mut at_holes = Vec::with_capacity(evaluated.len());
        for h in &evaluated {
            let sp = surface
                .eval(h.nominal, Outside::Extrapolate)
                .map_err(FitError::OutsideLattice)?;
            if let Some(OutsideFlag::Extrapolated { distance }) = sp.outside {
                warnings.push(format!(
                    "{} hole `{}` (line {}) lies {distance:.3} {} outside the corner lattice; its bilinear error is extrapolated",
                    h.role, h.id, h.row, opts.units
                ));
            }
            at_holes.push(sp);
        }
        let e = Evaluated {
            corners: &corners,
            holes: &evaluated,
            at_holes: &at_holes,
            plane: &plane,
        };
        let (gravity, gravity_report) = match &opts.gravity {
            None => (None, None),
            Some(g) => {
                let (fit, report) = gravity_fit::fit(g, &e, &mut warnings)?;
                (Some(fit), Some(report))
            }
        };

        let axes = surface.axes();
        let report = WorkpieceReport {
            units: opts.units,
            bilinear_on: opts.bilinear.is_some(),
            lattice: surface.shape(),
            lattice_axes: [AXIS_NAMES[axes[0]], AXIS_NAMES[axes[1]]],
            corners: corners
                .iter()
                .map(|h| CornerReport {
                    id: h.id.clone(),
                    row: h.row,
                    nominal: h.nominal,
                    error: h.error(),
                    error_norm: h.error().norm(),
                })
                .collect(),
            plane: PlaneReport {
                alpha_deg: gravity.as_ref().map(|g| g.sag.alpha.to_degrees()),
                beta_deg: gravity.as_ref().map(|g| g.sag.beta.to_degrees()),
                fit: plane,
            },
            gravity: gravity_report,
            warnings,
            residual: None,
        };
        let mut fit = WorkpieceFit {
            surface,
            bilinear: opts.bilinear,
            gravity,
            field: None,
            report,
        };
        fit.fit_field(holes, &opts.residual)?;
        Ok(fit)
    }

    /// Fits the residual field to what the models leave at the corner and interior
    /// holes (evaluated as the correction would, but extrapolated where a hole lies
    /// outside the lattice or the supports), and reports the check holes before and
    /// after it.
    fn fit_field(
        &mut self,
        holes: &[ReferenceHole],
        settings: &ResidualSettings,
    ) -> Result<(), FitError> {
        let solver = self.gravity.as_ref().map(|g| g.opts.solver);
        let mut fitting_at = Vec::new();
        let mut fitting_r = Vec::new();
        let mut check = Vec::new();
        for h in holes {
            let c = self.base_correction(h.nominal, solver, true)?;
            let r = h.error() - c.ds - c.dg;
            if h.role == Role::Check {
                check.push((h, r, c.sd));
            } else {
                fitting_at.push(h.nominal);
                fitting_r.push(r);
            }
        }
        let inputs = self.surface.axes().to_vec();
        let field = VectorField::fit(&inputs, &fitting_at, &fitting_r, [true; 3], settings)
            .map_err(FitError::Residual)?;
        let check: Vec<CheckResidual> = check
            .into_iter()
            .map(|(h, r, sd0)| {
                let (m, sd) = field.predict(&h.nominal);
                let after = r - m;
                CheckResidual {
                    id: h.id.clone(),
                    row: h.row,
                    before: r,
                    after,
                    before_norm: r.norm(),
                    after_norm: after.norm(),
                    sd: sd.zip_map(&sd0, |a, b| a.hypot(b)),
                }
            })
            .collect();
        self.report.residual = Some(ResidualReport {
            settings: settings.clone(),
            inputs: field.input_names(),
            points: fitting_at.len(),
            applied: field.any(),
            components: field.reports(),
            check_before: Stats::of(check.iter().map(|c| c.before_norm)),
            check_after: Stats::of(check.iter().map(|c| c.after_norm)),
            check,
            coefficient_sd: self.gravity.as_ref().and_then(|g| g.a_sd),
        });
        self.field = Some(field);
        // The check holes' σ exactly as a drill point there would get it.
        let sds: Vec<Option<Vec3>> = holes
            .iter()
            .filter(|h| h.role == Role::Check)
            .map(|h| self.correction(h.nominal).ok().map(|c| c.sd))
            .collect();
        if let Some(r) = self.report.residual.as_mut() {
            for (c, sd) in r.check.iter_mut().zip(sds) {
                if let Some(sd) = sd {
                    c.sd = sd;
                }
            }
        }
        Ok(())
    }

    /// Whether the residual field corrects at least one component.
    pub(crate) fn field_applied(&self) -> bool {
        self.field.as_ref().is_some_and(VectorField::any)
    }

    /// The report of the fit.
    pub fn report(&self) -> &WorkpieceReport {
        &self.report
    }

    #[cfg(test)]
    /// The coefficient a solver found (`None` when it did not run, e.g. `theory`
    /// without a coefficient, or gravity off).
    pub(crate) fn coefficient(&self, solver: SolverKind) -> Option<f64> {
        self.gravity
            .as_ref()?
            .coefficients
            .iter()
            .find(|(k, _)| *k == solver)
            .map(|(_, a)| *a)
    }

    /// The correction at drill point `p` (sidecar units, program coordinates), with the
    /// sidecar's solver. Target = `p + ds + dg`.
    /// The residual field, where on, is added (`field`) and its standard deviation
    /// combined with the coefficient's in `sd`.
    pub fn correction(&self, p: Vec3) -> Result<PointCorrection, FitError> {
        self.parts(p).map(Parts::into_correction)
    }

    /// [`WorkpieceFit::correction`] as [`Parts`] (what the job evaluates per hole).
    /// Inlined into its caller with [`WorkpieceFit::base_parts`], so the parts are not
    /// handed back through memory (a copy right after the stores that wrote it waits for
    /// them).
    #[inline(always)]
    pub(crate) fn parts(&self, p: Vec3) -> Result<Parts, FitError> {
        let solver = self.gravity.as_ref().map(|g| g.opts.solver);
        let (mut c, blend) = self.base_parts(p, solver, false)?;
        if let Some(f) = &self.field {
            let (m, mut sd) = f.predict(&p);
            c.field = m;
            // Where the field is on, its posterior treats the corners as exact (the
            // bilinear surface interpolates them); their measurement noise, the field's
            // nugget τ, reaches the hole through the bilinear weights: τ·‖w‖ (the
            // weights the models' surface evaluation found, at the same point with the
            // same policy).
            if let Some(weights) = blend {
                let w = || weights.iter().map(|&(_, w)| w * w).sum::<f64>().sqrt();
                for (k, comp) in f.components.iter().enumerate() {
                    if let (Some(_), Some(tau)) = (&comp.field, comp.report.noise_sd) {
                        sd[k] = sd[k].hypot(tau * w());
                    }
                }
            }
            c.sd = c.sd.zip_map(&sd, hypot);
        }
        Ok(c)
    }

    /// The correction at `p` by the models alone (no residual field) with a given
    /// solver's coefficient (for comparing solvers).
    pub fn correction_with(
        &self,
        p: Vec3,
        solver: Option<SolverKind>,
    ) -> Result<PointCorrection, FitError> {
        self.base_correction(p, solver, false)
    }

    /// The models' correction; `extrapolate` evaluates both models outside their
    /// regions whatever the sidecar says (for the residuals at the reference holes).
    fn base_correction(
        &self,
        p: Vec3,
        solver: Option<SolverKind>,
        extrapolate: bool,
    ) -> Result<PointCorrection, FitError> {
        self.base_parts(p, solver, extrapolate)
            .map(|(c, _)| c.into_correction())
    }

    /// [`WorkpieceFit::base_correction`] and the bilinear blend it used (`None` when
    /// `[bilinear]` is off).
    #[inline(always)]
    fn base_parts(
        &self,
        p: Vec3,
        solver: Option<SolverKind>,
        extrapolate: bool,
    ) -> Result<(Parts, Option<Blend>), FitError> {
        let mut flags = Flags::default();
        let mut ds = Vec3::zeros();
        let mut sd = Vec3::zeros();
        let mut blend = None;
        if let Some(outside) = self.bilinear {
            let outside = if extrapolate {
                Outside::Extrapolate
            } else {
                outside
            };
            let sp = self.surface.eval(p, outside)?;
            match sp.outside {
                Some(OutsideFlag::Extrapolated { distance }) => {
                    flags.lattice = Some(PointFlag::LatticeExtrapolated { distance })
                }
                Some(OutsideFlag::Clamped { distance }) => {
                    flags.lattice = Some(PointFlag::LatticeClamped { distance })
                }
                None => {}
            }
            ds = sp.ds;
            blend = Some(sp.weights);
        }
        let mut dg = Vec3::zeros();
        if let (Some(g), Some(solver)) = (&self.gravity, solver) {
            let a = g
                .coefficients
                .iter()
                .find(|(k, _)| *k == solver)
                .map(|(_, a)| *a)
                .ok_or(FitError::NoCoefficient(solver))?;
            let outside = if extrapolate {
                Outside::Extrapolate
            } else {
                g.opts.outside
            };
            let (fh, flag) = g.span.shape(p, outside)?;
            match flag {
                Some(SupportFlag::Extrapolated { beyond }) => {
                    flags.supports = Some(PointFlag::SupportsExtrapolated { beyond })
                }
                Some(SupportFlag::Clamped { beyond }) => {
                    flags.supports = Some(PointFlag::SupportsClamped { beyond })
                }
                None => {}
            }
            // With the bilinear surface on, it already carries the corners' own sag.
            let corner: f64 = blend
                .map(|w| w.iter().map(|&(c, w)| w * g.corner_f[c]).sum())
                .unwrap_or(0.0);
            dg = (a * g.sag.kept * (fh - corner)) * g.sag.unit;
            if let (Some(a_sd), true) = (g.a_sd, solver == g.opts.solver) {
                sd = (a_sd * g.sag.kept * (fh - corner)).abs() * g.sag.unit.abs();
            }
        }
        let c = Parts {
            ds,
            dg,
            flags,
            field: Vec3::zeros(),
            sd,
        };
        Ok((c, blend))
    }

    /// The report as text for people, every number with its unit.
    pub fn render_text(&self) -> String {
        self.report.render_text()
    }
}

#[cfg(test)]
mod tests;
