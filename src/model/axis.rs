//! Axis response-surface compensation: fits the machine's positioning error measured by a
//! laser tracker, and turns a wanted machine position into the command that reaches it.
//!
//! Repeated targets (several runs, either approach direction) are **averaged** per commanded
//! position before the surface is fitted. The least-squares fit on all points would give the
//! same coefficients when every target has the same number of runs, but averaging keeps the
//! leave-one-out error honest (leaving out one run of a repeated target would still leave
//! its twins in the fit) and makes `points` in the report mean distinct positions. The
//! reversal between approach directions is then part of the residual, as it must be for a
//! compensation that does not know the direction of approach; the ISO 230-2 figures show it.
//!
//! The measured box is the range of the commanded positions along each axis that varies.
//! Axes that do not vary (the fixed Z of a plane grid) are dropped from the fit: the error is
//! taken to be independent of them, and targets are not checked against them.

use std::collections::HashMap;
use std::fmt::Write as _;

use serde::Serialize;

use super::iso230::{self, Iso230Figures, TargetSamples};
use super::residual::{rms, ComponentFieldReport, ResidualSettings, VectorField};
use super::surface::{
    distinct_levels, position_tolerance, AxisScale, DroppedAxis, FitStats, OrderChoice,
    ResponseSurface, SurfaceError, AXIS_NAMES, MAX_ORDER,
};
use super::{Approach, Outside, TrackerPoint, Vec3};

/// Convergence tolerance of the command iteration, in the data's length unit (mm).
pub const COMMAND_TOLERANCE: f64 = 1e-6;

/// Most fixed-point steps before the command iteration is declared divergent.
pub(crate) const MAX_COMMAND_STEPS: usize = 50;

/// Default threshold of the grid-length study (the paper's 0.02 mm).
pub(crate) const DEFAULT_GRID_THRESHOLD: f64 = 0.02;

/// The polynomial order of the response surface.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum AxisOrder {
    /// A fixed order, 1 to 4.
    Fixed(u8),
    /// Chosen per component by leave-one-out error.
    Auto,
}

/// How to fit and apply the axis compensation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisOptions {
    /// Polynomial order.
    pub order: AxisOrder,
    /// Which error components (x, y, z) are compensated.
    pub components: [bool; 3],
    /// What to do with targets outside the measured box.
    pub outside: Outside,
    /// Threshold of the grid-length study, in the data's length unit.
    pub grid_threshold: f64,
    /// The residual field after the response surface (`[axis.residual]`).
    pub residual: ResidualSettings,
}

impl Default for AxisOptions {
    fn default() -> Self {
        AxisOptions {
            order: AxisOrder::Fixed(2),
            components: [true, false, false],
            outside: Outside::Refuse,
            grid_threshold: DEFAULT_GRID_THRESHOLD,
            residual: ResidualSettings::default(),
        }
    }
}

/// A target outside the measured box that was compensated anyway.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum AxisFlag {
    /// The surface was evaluated outside the box.
    Extrapolated {
        /// Distance of the target from the box.
        distance: f64,
    },
    /// The surface was evaluated at the nearest point of the box.
    Clamped {
        /// Distance of the target from the box.
        distance: f64,
    },
}

/// Why the axis compensation could not be fitted or applied. Messages say what to do.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum AxisError {
    /// The tracker data has no points.
    #[error("the axis grid has no points: the tracker CSV needs one row per commanded position")]
    NoPoints,
    /// A non-finite coordinate.
    #[error("tracker CSV row {row}: a coordinate is not a finite number")]
    NonFinite {
        /// CSV row.
        row: usize,
    },
    /// A component's surface could not be fitted.
    #[error("axis error surface of component {component}: {source}")]
    Surface {
        /// Component name.
        component: &'static str,
        /// The reason.
        #[source]
        source: SurfaceError,
    },
    /// `[axis.residual]` does not fit the data (e.g. length scales for other axes).
    #[error("[axis.residual]: {0}")]
    Residual(super::residual::GpError),
    /// Bad option value.
    #[error("axis option {name} = {value} is invalid: {hint}")]
    BadOption {
        /// Option name.
        name: &'static str,
        /// Value given.
        value: String,
        /// What is allowed.
        hint: &'static str,
    },
    /// A target outside the measured box with `outside = "refuse"`.
    #[error(
        "target ({:.4}, {:.4}, {:.4}) in machine coordinates is outside the measured box of the \
         axis grid ({axis} = {value:.4} is not within {min:.4}..{max:.4}): extend the tracker \
         grid, or set outside = \"clamp\" or \"extrapolate\" in [axis]",
        target.x, target.y, target.z
    )]
    Outside {
        /// The target.
        target: Vec3,
        /// First axis found outside.
        axis: &'static str,
        /// Its value.
        value: f64,
        /// Box minimum on that axis.
        min: f64,
        /// Box maximum on that axis.
        max: f64,
    },
    /// A target with a NaN or infinite coordinate.
    #[error("target ({}, {}, {}) has a coordinate that is not a finite number", target.x, target.y, target.z)]
    NonFiniteTarget {
        /// The target.
        target: Vec3,
    },
    /// The fixed-point iteration did not converge.
    #[error(
        "axis compensation did not converge for target ({:.4}, {:.4}, {:.4}) within {steps} \
         steps (last step {last_step:.3e}): the fitted error changes as fast as the position \
         itself, which no real axis does; check the tracker CSV for swapped or shifted \
         columns, or lower the order",
        target.x, target.y, target.z
    )]
    NoConvergence {
        /// The target.
        target: Vec3,
        /// Steps taken.
        steps: usize,
        /// Size of the last step.
        last_step: f64,
    },
}

/// One commanded position with all its measurements.
#[derive(Clone, Debug)]
struct Group {
    commanded: Vec3,
    errors: Vec<Vec3>,
    directions: Vec<Option<Approach>>,
}

impl Group {
    fn mean_error(&self) -> Vec3 {
        self.errors.iter().sum::<Vec3>() / self.errors.len() as f64
    }
}

fn group_points(points: &[TrackerPoint]) -> Result<Vec<Group>, AxisError> {
    if points.is_empty() {
        return Err(AxisError::NoPoints);
    }
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        if !(p.commanded.iter().chain(p.measured.iter())).all(|v| v.is_finite()) {
            return Err(AxisError::NonFinite { row: p.row });
        }
        lo = lo.inf(&p.commanded);
        hi = hi.sup(&p.commanded);
    }
    // Positions closer than the tolerance are the same target.
    let tol = (0..3)
        .map(|k| position_tolerance(lo[k], hi[k]))
        .fold(0.0, f64::max)
        .max(1e-9);
    let key = |c: &Vec3| {
        [
            (c.x / tol).round() as i64,
            (c.y / tol).round() as i64,
            (c.z / tol).round() as i64,
        ]
    };
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut groups: Vec<Group> = Vec::new();
    for p in points {
        let i = *index.entry(key(&p.commanded)).or_insert_with(|| {
            groups.push(Group {
                commanded: p.commanded,
                errors: Vec::new(),
                directions: Vec::new(),
            });
            groups.len() - 1
        });
        groups[i].errors.push(p.error());
        groups[i].directions.push(p.direction);
    }
    Ok(groups)
}

/// Whether a component's surface beats the zero model (no compensation) by
/// leave-one-out.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Significance {
    /// RMS of the measured errors: the leave-one-out error of the zero model.
    pub zero_rmse: f64,
    /// The surface's leave-one-out RMSE (absent when undefined).
    pub surface_loo_rmse: Option<f64>,
    /// Whether the surface is better.
    pub significant: bool,
    /// In words, with the figures.
    pub reason: String,
}

fn significance(values: &[f64], loo: Option<f64>) -> Significance {
    let zero = rms(values);
    let (significant, reason) = match loo {
        Some(l) if l < zero => (
            true,
            format!("the surface beats the zero model by leave-one-out: {l:.4} against {zero:.4}"),
        ),
        Some(l) => (
            false,
            format!(
                "the surface does not beat the zero model by leave-one-out ({l:.4} against {zero:.4}, the spread of the measured errors): not compensated"
            ),
        ),
        None => (
            true,
            format!("no leave-one-out error (the surface interpolates a point); compensated as asked (zero model {zero:.4})"),
        ),
    };
    Significance {
        zero_rmse: zero,
        surface_loo_rmse: loo,
        significant,
        reason,
    }
}

/// The fit of one error component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct ComponentFit {
    /// `x`, `y` or `z`.
    pub component: &'static str,
    /// Whether `command_for` uses it: asked for in `components` and significant.
    pub compensated: bool,
    /// Whether `components` asks for it.
    pub requested: bool,
    /// Whether the surface beats the zero model.
    pub significance: Significance,
    /// The surface.
    pub surface: ResponseSurface,
    /// How its order was chosen.
    pub order: OrderChoice,
}

/// ISO 230-2 figures of one axis, before and (predicted) after compensation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IsoAxis {
    /// The axis whose positioning deviation is evaluated (its own error component).
    pub axis: &'static str,
    /// Measured, before compensation.
    pub before: Iso230Figures,
    /// Predicted after compensation: each deviation minus the surface's prediction at its
    /// target. Equal to `before` when the component is not compensated.
    pub after: Iso230Figures,
    /// Whether the component is compensated.
    pub compensated: bool,
}

/// A fitted axis compensation.
#[derive(Clone, Debug, PartialEq)]
pub struct AxisFit {
    fits: Vec<ComponentFit>,
    components: [bool; 3],
    outside: Outside,
    box_min: Vec3,
    box_max: Vec3,
    varying: Vec<usize>,
    dropped: Vec<DroppedAxis>,
    points: usize,
    targets: usize,
    repeated_targets: usize,
    iso: Vec<IsoAxis>,
    notes: Vec<String>,
    field: Option<VectorField>,
    field_report: Option<AxisFieldReport>,
}

/// The residual field after the axis surface, in the fit report.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisFieldReport {
    /// `[axis.residual]` as given.
    pub settings: ResidualSettings,
    /// Input axes (the varying ones).
    pub inputs: Vec<&'static str>,
    /// Targets fitted (every distinct commanded position).
    pub points: usize,
    /// Whether any component is applied.
    pub applied: bool,
    /// Per component x, y, z (only compensated components are fitted).
    pub components: Vec<ComponentFieldReport>,
}

fn check_order(order: AxisOrder) -> Result<(), AxisError> {
    match order {
        AxisOrder::Fixed(n) if !(1..=MAX_ORDER).contains(&n) => Err(AxisError::BadOption {
            name: "order",
            value: n.to_string(),
            hint: "use an order from 1 to 4 or \"auto\"",
        }),
        _ => Ok(()),
    }
}

fn fit_component(
    k: usize,
    coords: &[Vec3],
    values: &[f64],
    order: AxisOrder,
) -> Result<(ResponseSurface, OrderChoice), AxisError> {
    let wrap = |source| AxisError::Surface {
        component: AXIS_NAMES[k],
        source,
    };
    match order {
        AxisOrder::Fixed(n) => {
            let s = ResponseSurface::fit(coords, values, n).map_err(wrap)?;
            let choice = OrderChoice {
                chosen: n,
                auto: false,
                candidates: Vec::new(),
                reason: format!("order {n} set in the sidecar"),
            };
            Ok((s, choice))
        }
        AxisOrder::Auto => ResponseSurface::fit_auto(coords, values).map_err(wrap),
    }
}

impl AxisFit {
    /// Fits a response surface to each error component (all three are fitted and reported;
    /// only those in `opts.components` are compensated), and the ISO 230-2 figures where
    /// targets repeat.
    pub fn fit(points: &[TrackerPoint], opts: &AxisOptions) -> Result<AxisFit, AxisError> {
        check_order(opts.order)?;
        let groups = group_points(points)?;
        let coords: Vec<Vec3> = groups.iter().map(|g| g.commanded).collect();
        let means: Vec<Vec3> = groups.iter().map(Group::mean_error).collect();
        let mut fits = Vec::new();
        for k in 0..3 {
            let values: Vec<f64> = means.iter().map(|e| e[k]).collect();
            let (surface, order) = fit_component(k, &coords, &values, opts.order)?;
            let sig = significance(&values, surface.stats.loo_rmse);
            fits.push(ComponentFit {
                component: AXIS_NAMES[k],
                compensated: opts.components[k] && sig.significant,
                requested: opts.components[k],
                significance: sig,
                surface,
                order,
            });
        }
        let mut notes = Vec::new();
        for f in &fits {
            if f.requested && !f.significance.significant {
                notes.push(format!(
                    "component {} is asked for in [axis] components but not compensated: {}",
                    f.component, f.significance.reason
                ));
            }
        }
        let applied: [bool; 3] = [
            fits[0].compensated,
            fits[1].compensated,
            fits[2].compensated,
        ];
        let s0 = &fits[0].surface;
        let (box_min, box_max) = (s0.box_min, s0.box_max);
        let varying = s0.varying_axes().to_vec();
        let dropped = s0.dropped.clone();
        let repeated_targets = groups.iter().filter(|g| g.errors.len() > 1).count();
        let residuals: Vec<Vec3> = coords
            .iter()
            .zip(&means)
            .map(|(c, m)| {
                Vec3::new(
                    m.x - fits[0].surface.eval(c),
                    m.y - fits[1].surface.eval(c),
                    m.z - fits[2].surface.eval(c),
                )
            })
            .collect();
        let mut vf = VectorField::fit(&varying, &coords, &residuals, applied, &opts.residual)
            .map_err(AxisError::Residual)?;
        // A component asked for but not significant keeps its whole error: its
        // uncertainty is the zero model's.
        for (k, f) in fits.iter().enumerate() {
            if f.requested && !f.significance.significant {
                vf.off_sd[k] = f.significance.zero_rmse;
            }
        }
        let field_report = AxisFieldReport {
            settings: opts.residual.clone(),
            inputs: vf.input_names(),
            points: coords.len(),
            applied: vf.any(),
            components: vf.reports(),
        };
        for d in &dropped {
            notes.push(format!(
                "{} is constant at {:.4} in the tracker data: dropped from the fit, the error is \
                 taken to be independent of {}",
                d.axis, d.value, d.axis
            ));
        }
        let mut fit = AxisFit {
            fits,
            components: applied,
            outside: opts.outside,
            box_min,
            box_max,
            varying,
            dropped,
            points: points.len(),
            targets: groups.len(),
            repeated_targets,
            iso: Vec::new(),
            notes,
            field: Some(vf),
            field_report: Some(field_report),
        };
        if repeated_targets > 0 {
            fit.iso_figures(&groups);
        }
        Ok(fit)
    }

    fn iso_figures(&mut self, groups: &[Group]) {
        let any_direction = groups
            .iter()
            .any(|g| g.directions.iter().any(Option::is_some));
        let skipped_rows = if any_direction {
            groups
                .iter()
                .flat_map(|g| &g.directions)
                .filter(|d| d.is_none())
                .count()
        } else {
            0
        };
        for &k in &self.varying.clone() {
            let fit = &self.fits[k];
            let mut before = Vec::new();
            let mut after = Vec::new();
            for g in groups {
                let predicted = if fit.compensated {
                    fit.surface.eval(&g.commanded) + self.field_at(&g.commanded).0[k]
                } else {
                    0.0
                };
                let mut b = TargetSamples {
                    commanded: g.commanded,
                    up: Vec::new(),
                    down: Vec::new(),
                };
                for (e, d) in g.errors.iter().zip(&g.directions) {
                    match (any_direction, d) {
                        (false, _) | (true, Some(Approach::Positive)) => b.up.push(e[k]),
                        (true, Some(Approach::Negative)) => b.down.push(e[k]),
                        (true, None) => {}
                    }
                }
                let a = TargetSamples {
                    commanded: g.commanded,
                    up: b.up.iter().map(|v| v - predicted).collect(),
                    down: b.down.iter().map(|v| v - predicted).collect(),
                };
                before.push(b);
                after.push(a);
            }
            match (iso230::figures(&before), iso230::figures(&after)) {
                (Ok(before), Ok(after)) => self.iso.push(IsoAxis {
                    axis: AXIS_NAMES[k],
                    before,
                    after,
                    compensated: fit.compensated,
                }),
                (Err(e), _) | (_, Err(e)) => {
                    self.notes.push(format!("no ISO 230-2 figures: {e}"));
                    break;
                }
            }
        }
        if skipped_rows > 0 {
            self.notes.push(format!(
                "{} tracker rows without a direction were left out of the ISO 230-2 figures \
                 (other rows name one)",
                skipped_rows
            ));
        }
        if self.varying.len() > 1 && !self.iso.is_empty() {
            self.notes.push(
                "ISO 230-2 figures are taken over every target of the grid, per error component"
                    .to_string(),
            );
        }
    }

    /// The predicted positioning error (all three components, compensated or not) at a
    /// commanded machine position, without any box check.
    pub(crate) fn error_at(&self, commanded: &Vec3) -> Vec3 {
        Vec3::new(
            self.fits[0].surface.eval(commanded),
            self.fits[1].surface.eval(commanded),
            self.fits[2].surface.eval(commanded),
        ) + self
            .field
            .as_ref()
            .map_or_else(Vec3::zeros, |f| f.predict_mean(commanded))
    }

    /// Whether the residual field corrects at least one component.
    pub(crate) fn field_applied(&self) -> bool {
        self.field.as_ref().is_some_and(VectorField::any)
    }

    /// The residual field's predicted error and its standard deviation at a commanded
    /// position (zero where the field is off; only compensated components have one).
    ///
    /// The standard deviation also carries, for each compensated component, the
    /// surface's own parameter uncertainty at that position.
    pub(crate) fn field_at(&self, commanded: &Vec3) -> (Vec3, Vec3) {
        let (m, mut sd) = match &self.field {
            Some(f) => f.predict(commanded),
            None => (Vec3::zeros(), Vec3::zeros()),
        };
        for (k, f) in self.fits.iter().enumerate() {
            if f.compensated {
                sd[k] = sd[k].hypot(f.surface.prediction_sd(commanded));
            }
        }
        (m, sd)
    }

    /// The part of [`error_at`](Self::error_at) that compensation removes.
    fn compensated_error(&self, commanded: &Vec3) -> Vec3 {
        let e = self.error_at(commanded);
        Vec3::from_fn(|k, _| if self.components[k] { e[k] } else { 0.0 })
    }

    /// Smallest and largest commanded position of the tracker data (dropped axes have
    /// min = max).
    pub(crate) fn measured_box(&self) -> (Vec3, Vec3) {
        (self.box_min, self.box_max)
    }

    /// The fits of the x, y and z components.
    pub(crate) fn components(&self) -> &[ComponentFit] {
        &self.fits
    }

    /// The nearest point of the measured box (varying axes only).
    pub(crate) fn clamp_to_box(&self, p: &Vec3) -> Vec3 {
        let mut q = *p;
        for &k in &self.varying {
            q[k] = q[k].clamp(self.box_min[k], self.box_max[k]);
        }
        q
    }

    /// The first varying axis on which `p` is outside the box (beyond a tolerance of
    /// [`COMMAND_TOLERANCE`]), and the distance of `p` from the box.
    fn outside_box(&self, p: &Vec3) -> Option<(usize, f64)> {
        let q = self.clamp_to_box(p);
        let distance = (p - q).norm();
        if distance <= COMMAND_TOLERANCE {
            return None;
        }
        let k = self
            .varying
            .iter()
            .copied()
            .find(|&k| (p[k] - q[k]).abs() > 0.0)?;
        Some((k, distance))
    }

    /// The command `c` that makes the machine arrive at `target` (machine coordinates):
    /// the solution of `c + e(c) = t` by the fixed-point iteration `c ← t − e(c)` from
    /// `c = t`, stopped when a step is shorter than [`COMMAND_TOLERANCE`]. Only the
    /// compensated components change.
    ///
    /// The box check applies to the target. A target inside the box is solved with the
    /// surface as fitted (the command may leave the box by the size of the correction, over
    /// which the polynomial is continued), whatever `outside` says. A target outside follows
    /// `outside`: refused with an error, extrapolated, or solved with the error evaluated at
    /// the nearest point of the box; the last two return a flag.
    pub fn command_for(&self, target: Vec3) -> Result<(Vec3, Option<AxisFlag>), AxisError> {
        if !target.iter().all(|v| v.is_finite()) {
            return Err(AxisError::NonFiniteTarget { target });
        }
        let (clamp, flag) = match self.outside_box(&target) {
            None => (false, None),
            Some((k, distance)) => match self.outside {
                Outside::Refuse => {
                    return Err(AxisError::Outside {
                        target,
                        axis: AXIS_NAMES[k],
                        value: target[k],
                        min: self.box_min[k],
                        max: self.box_max[k],
                    })
                }
                Outside::Extrapolate => (false, Some(AxisFlag::Extrapolated { distance })),
                Outside::Clamp => (true, Some(AxisFlag::Clamped { distance })),
            },
        };
        if !self.components.iter().any(|&c| c) {
            return Ok((target, flag));
        }
        let error = |c: &Vec3| {
            if clamp {
                self.compensated_error(&self.clamp_to_box(c))
            } else {
                self.compensated_error(c)
            }
        };
        let mut c = target;
        let mut last_step = f64::NAN;
        for _ in 0..MAX_COMMAND_STEPS {
            let next = target - error(&c);
            last_step = (next - c).norm();
            if !last_step.is_finite() {
                break;
            }
            c = next;
            if last_step < COMMAND_TOLERANCE {
                return Ok((c, flag));
            }
        }
        Err(AxisError::NoConvergence {
            target,
            steps: MAX_COMMAND_STEPS,
            last_step,
        })
    }
}

mod grid_study;
mod report;

pub use grid_study::{grid_study, grid_study_in, GridRow, GridStudy};
pub use report::{AxisRange, AxisReport, CoefficientReport, ComponentReport};

#[cfg(test)]
mod tests;
