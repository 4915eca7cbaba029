//! The workpiece plane through the measured reference holes (eqs. 6-9 of Hu et al.).
//!
//! The paper fits `z = a0·x + a1·y + a2`, which cannot represent a face parallel to `z`
//! (a vertical face, the launch container's case). A total-least-squares fit works for
//! every orientation: the normal is the right singular vector of the centred points with
//! the smallest singular value, and the distances to the plane give the flatness.

use serde::Serialize;

use super::Vec3;

/// A fitted plane.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlaneFit {
    /// Mean of the points; the plane passes through it.
    pub centroid: Vec3,
    /// Unit normal, oriented so its largest component is positive.
    pub normal: Vec3,
    /// Root-mean-square distance of the points from the plane.
    pub flatness_rms: f64,
    /// Largest distance of a point from the plane.
    pub flatness_max: f64,
    /// Number of points fitted.
    pub points: usize,
}

/// Why no plane fits.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlaneError {
    /// Fewer than three points.
    #[error("{0} points cannot define a plane; at least three are needed")]
    TooFew(usize),
    /// The points lie on a line.
    #[error(
        "the reference holes lie on a line, so they define no plane; add holes across the face"
    )]
    Collinear,
}

/// Fits a plane by total least squares.
pub(crate) fn fit_plane(points: &[Vec3]) -> Result<PlaneFit, PlaneError> {
    let n = points.len();
    if n < 3 {
        return Err(PlaneError::TooFew(n));
    }
    let centroid = points.iter().fold(Vec3::zeros(), |a, p| a + p) / n as f64;
    let m = nalgebra::DMatrix::from_fn(n, 3, |i, j| points[i][j] - centroid[j]);
    let svd = m.svd(false, true);
    let v_t = svd.v_t.as_ref().ok_or(PlaneError::Collinear)?;
    let sv = &svd.singular_values;
    // Singular values come sorted in decreasing order only by convention: find them.
    let mut idx: Vec<usize> = (0..sv.len()).collect();
    idx.sort_by(|&a, &b| sv[b].total_cmp(&sv[a]));
    if sv.len() < 3 || sv[idx[1]] <= 1e-12 * sv[idx[0]] {
        return Err(PlaneError::Collinear);
    }
    let row = v_t.row(idx[2]);
    let mut normal = Vec3::new(row[0], row[1], row[2]).normalize();
    let k = normal.iamax();
    if normal[k] < 0.0 {
        normal = -normal;
    }
    let d: Vec<f64> = points.iter().map(|p| (p - centroid).dot(&normal)).collect();
    let flatness_rms = (d.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
    let flatness_max = d.iter().fold(0.0_f64, |a, x| a.max(x.abs()));
    Ok(PlaneFit {
        centroid,
        normal,
        flatness_rms,
        flatness_max,
        points: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tilted_plane_normal() {
        // z = 0.1·x − 0.2·y + 3: normal ∝ (−0.1, 0.2, 1).
        let mut pts = Vec::new();
        for i in 0..5 {
            for j in 0..4 {
                let (x, y) = (i as f64 * 100.0, j as f64 * 70.0);
                pts.push(Vec3::new(x, y, 0.1 * x - 0.2 * y + 3.0));
            }
        }
        let p = fit_plane(&pts).unwrap();
        let expect = Vec3::new(-0.1, 0.2, 1.0).normalize();
        assert!((p.normal - expect).norm() < 1e-12, "{:?}", p.normal);
        assert!(p.flatness_max < 1e-9);
    }

    #[test]
    fn vertical_plane_and_flatness() {
        // The face x = 5 (parallel to z: the paper's form cannot fit it), with ±0.1 bumps.
        let pts: Vec<Vec3> = (0..8)
            .map(|i| {
                // Each corner of a 10 × 20 rectangle twice, once on each side of the plane.
                let bump = if i < 4 { 0.1 } else { -0.1 };
                let c = i % 4;
                Vec3::new(5.0 + bump, (c / 2) as f64 * 10.0, (c % 2) as f64 * 20.0)
            })
            .collect();
        let p = fit_plane(&pts).unwrap();
        assert!((p.normal - Vec3::x()).norm() < 1e-9, "{:?}", p.normal);
        assert!((p.flatness_rms - 0.1).abs() < 1e-9);
        assert!((p.flatness_max - 0.1).abs() < 1e-9);
    }

    #[test]
    fn collinear_points() {
        let pts: Vec<Vec3> = (0..4)
            .map(|i| Vec3::new(i as f64, 2.0 * i as f64, 0.0))
            .collect();
        assert_eq!(fit_plane(&pts), Err(PlaneError::Collinear));
    }
}
