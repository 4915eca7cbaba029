//! The gravity sag of a simply supported span (eqs. 5, 10-12 of Hu et al.).
//!
//! The structure is a bundle of beams hinged at one support and rolling at the other:
//! the deflection at distance `h` from the hinged end is `Z1(h) = a·f(h)` with
//! `f(h) = h·(l³ − 2·l·h² + h³)`. Gravity in the workpiece frame (X1 the span, Y1 the
//! normal of the fitted plane, Z1 = X1 × Y1) is `(sin β, sin α·cos β, cos α·cos β)`
//! (eq. 5). The paper drops the X1 (span) component, insensitive to gravity, and the Y1
//! (normal) component, taken up by the end effector's axial feed; what is left is the
//! load across the span in the face, `cos α·cos β` of gravity, along `±Z1`. So the sag is
//!
//! ```text
//! ΔG(p) = a · f(h) · cos α · cos β · d̂,    d̂ = ±Z1, the side gravity pulls towards
//! ```
//!
//! which keeps `a` the paper's `q/(24·E·I)` for the full load, so a theoretical
//! coefficient needs no conversion.

use serde::Serialize;

use super::plane::PlaneFit;
use super::solvers::SolverKind;
use super::{Outside, Vec3};

/// How to fit and apply the gravity sag (the sidecar's `[gravity]`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GravityOptions {
    /// Program axis along the span: 0 = X, 1 = Y, 2 = Z.
    pub span_axis: usize,
    /// Span-axis coordinates of the hinged end and the rolling end.
    pub supports: [f64; 2],
    /// Gravity direction in program coordinates, normalised.
    pub direction: Vec3,
    /// The solver whose coefficient is used for the correction.
    pub solver: SolverKind,
    /// The theoretical coefficient `a = q/(24·E·I)`, in 1/units³.
    pub coefficient: Option<f64>,
    /// Seed of the genetic solver.
    pub seed: u64,
    /// Population of the genetic solver.
    pub population: usize,
    /// Generations of the genetic solver.
    pub generations: usize,
    /// Drill points beyond the supports along the span (an extension of the contract:
    /// the beam curve means nothing there).
    pub outside: Outside,
}

/// The beam-curve shape `f(h) = h·(l³ − 2·l·h² + h³)`; its maximum is `5·l⁴/16` at `l/2`.
pub fn f(h: f64, l: f64) -> f64 {
    h * (l * l * l - 2.0 * l * h * h + h * h * h)
}

/// The workpiece frame and the part of gravity the sag model keeps.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SagDirection {
    /// X1: the span axis projected into the plane.
    pub x1: Vec3,
    /// Y1: the plane normal.
    pub y1: Vec3,
    /// Z1 = X1 × Y1.
    pub z1: Vec3,
    /// Deflection angle α (radians): gravity out of the face.
    pub alpha: f64,
    /// Deflection angle β (radians): gravity along the span.
    pub beta: f64,
    /// Unit sag direction `d̂` (±Z1, towards gravity).
    pub unit: Vec3,
    /// Fraction of gravity kept: `cos α·cos β`.
    pub kept: f64,
    /// Dropped span component of unit gravity: `sin β`.
    pub dropped_span: f64,
    /// Dropped normal component of unit gravity: `sin α·cos β`.
    pub dropped_normal: f64,
}

/// Why no sag direction exists.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SagError {
    /// The span axis is (nearly) the plane normal.
    #[error("the span axis is perpendicular to the face fitted through the reference holes; check [gravity] span_axis")]
    SpanAlongNormal,
    /// Gravity has no component across the span in the face.
    #[error(
        "gravity has no component across the span in the face (only {kept:.2e} of it is left once the span and normal components are dropped), so there is no sag to correct; remove [gravity] or check its direction"
    )]
    NoInPlaneGravity {
        /// What is left.
        kept: f64,
    },
}

impl SagDirection {
    /// The frame from the span axis, the fitted plane and gravity (unit).
    pub(crate) fn new(
        span_axis: usize,
        plane: &PlaneFit,
        gravity: Vec3,
    ) -> Result<SagDirection, SagError> {
        let g = gravity.normalize();
        let y1 = plane.normal;
        let e = Vec3::ith(span_axis, 1.0);
        let x1 = e - e.dot(&y1) * y1;
        if x1.norm() < 1e-6 {
            return Err(SagError::SpanAlongNormal);
        }
        let x1 = x1.normalize();
        let z1 = x1.cross(&y1);
        let (gx, gy, gz) = (g.dot(&x1), g.dot(&y1), g.dot(&z1));
        let kept = gz.abs();
        if kept < 1e-6 {
            return Err(SagError::NoInPlaneGravity { kept });
        }
        Ok(SagDirection {
            x1,
            y1,
            z1,
            alpha: gy.atan2(gz),
            beta: gx.clamp(-1.0, 1.0).asin(),
            unit: z1 * gz.signum(),
            kept,
            dropped_span: gx,
            dropped_normal: gy,
        })
    }
}

/// A point beyond the supports that the policy refused.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error(
    "point ({:.4}, {:.4}, {:.4}) lies beyond the supports: {h:.4} from the hinged end of a span of {l:.4}",
    point.x, point.y, point.z
)]
pub struct OutsideSupports {
    /// The point.
    pub point: Vec3,
    /// Its distance from the hinged end along the span (negative before it).
    pub h: f64,
    /// The span.
    pub l: f64,
}

/// How a point beyond the supports was treated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub(crate) enum SupportFlag {
    /// The beam polynomial was evaluated beyond the support.
    Extrapolated {
        /// Distance beyond the nearer support.
        beyond: f64,
    },
    /// Evaluated at the support (no sag).
    Clamped {
        /// Distance beyond the nearer support.
        beyond: f64,
    },
}

/// The span: where the supports are.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct Span {
    /// Program axis along the span.
    pub axis: usize,
    /// Coordinate of the hinged end.
    pub hinged: f64,
    /// Coordinate of the rolling end.
    pub rolling: f64,
}

impl Span {
    /// The span of the gravity options.
    pub(crate) fn from_options(g: &GravityOptions) -> Span {
        Span {
            axis: g.span_axis,
            hinged: g.supports[0],
            rolling: g.supports[1],
        }
    }

    /// Length `l`.
    pub(crate) fn length(&self) -> f64 {
        (self.rolling - self.hinged).abs()
    }

    /// Distance `h` from the hinged end towards the rolling end.
    pub(crate) fn h(&self, p: Vec3) -> f64 {
        (p[self.axis] - self.hinged) * (self.rolling - self.hinged).signum()
    }

    /// `f(h)` at `p`, following `outside` beyond the supports.
    pub(crate) fn shape(
        &self,
        p: Vec3,
        outside: Outside,
    ) -> Result<(f64, Option<SupportFlag>), OutsideSupports> {
        let l = self.length();
        let h = self.h(p);
        if (0.0..=l).contains(&h) {
            return Ok((f(h, l), None));
        }
        let beyond = if h < 0.0 { -h } else { h - l };
        match outside {
            Outside::Refuse => Err(OutsideSupports { point: p, h, l }),
            Outside::Extrapolate => Ok((f(h, l), Some(SupportFlag::Extrapolated { beyond }))),
            Outside::Clamp => Ok((0.0, Some(SupportFlag::Clamped { beyond }))),
        }
    }

    /// `f(h)` with `h` clamped to the span: for corner holes, which sit on the frames.
    pub(crate) fn shape_clamped(&self, p: Vec3) -> f64 {
        let l = self.length();
        f(self.h(p).clamp(0.0, l), l)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f_peaks_at_mid_span() {
        let l = 7000.0;
        let peak = f(l / 2.0, l);
        assert!((peak - 5.0 * l.powi(4) / 16.0).abs() <= 1e-12 * peak);
        assert_eq!(f(0.0, l), 0.0);
        assert_eq!(f(l, l), 0.0);
        for k in 1..100 {
            let h = l * k as f64 / 100.0;
            assert!(f(h, l) <= peak * (1.0 + 1e-15));
            // Symmetric about mid-span.
            assert!((f(h, l) - f(l - h, l)).abs() <= 1e-9 * peak);
        }
    }

    #[test]
    fn sag_direction_of_a_vertical_face() {
        let plane = PlaneFit {
            centroid: Vec3::zeros(),
            normal: Vec3::z(),
            flatness_rms: 0.0,
            flatness_max: 0.0,
            points: 4,
        };
        let s = SagDirection::new(0, &plane, Vec3::new(0.0, -1.0, 0.0)).unwrap();
        assert!((s.unit - Vec3::new(0.0, -1.0, 0.0)).norm() < 1e-15);
        assert_eq!(s.kept, 1.0);
        assert_eq!(s.alpha, 0.0);
        assert_eq!(s.beta, 0.0);
        // Tilted gravity: 30° out of the face and a span slope of 10°.
        let (a, b) = (30f64.to_radians(), 10f64.to_radians());
        // In the workpiece frame (x1, y1, z1) = (x, z, -y) gravity is (sin β, sin α cos β, cos α cos β).
        let g = s.x1 * b.sin() + s.y1 * a.sin() * b.cos() + s.z1 * a.cos() * b.cos();
        let t = SagDirection::new(0, &plane, g).unwrap();
        assert!((t.alpha - a).abs() < 1e-12 && (t.beta - b).abs() < 1e-12);
        assert!((t.kept - a.cos() * b.cos()).abs() < 1e-12);
        // Gravity along the normal leaves nothing.
        assert!(SagDirection::new(0, &plane, Vec3::z()).is_err());
    }

    #[test]
    fn span_outside_policies() {
        let s = Span {
            axis: 0,
            hinged: 7000.0,
            rolling: 0.0,
        };
        assert_eq!(s.h(Vec3::new(6000.0, 0.0, 0.0)), 1000.0);
        let p = Vec3::new(7100.0, 0.0, 0.0);
        assert!(s.shape(p, Outside::Refuse).is_err());
        let (v, flag) = s.shape(p, Outside::Clamp).unwrap();
        assert_eq!(v, 0.0);
        assert!(
            matches!(flag, Some(SupportFlag::Clamped { beyond }) if (beyond - 100.0).abs() < 1e-9)
        );
        let (v, _) = s.shape(p, Outside::Extrapolate).unwrap();
        assert_eq!(v, f(-100.0, 7000.0));
    }
}
