//! The bilinear error surface of the non-gravity correction (eqs. 1-4 of Hu et al.).
//!
//! The corner reference holes bound the drilling region. With four corners the region is
//! one bilinear patch `S(u, v)`; with a lattice of corners (rows × columns, recognised
//! from their nominal positions) it is a grid of patches, one per four neighbours, which
//! meet continuously along shared edges because a bilinear patch is linear along each
//! edge. The error surface `ΔS(u, v)` blends the corner errors with the same weights.
//!
//! The patches live in the plane of the two program axes along which the corners spread
//! the most; the third (the tool axis, for a face) is ignored when locating a point. A
//! drill point is located by inverting the nominal map `S0(u, v) = p` for a general convex
//! quadrilateral: the quadratic closed form, polished by Newton steps.

use serde::Serialize;

use super::{Outside, Vec3};

mod aligned;

/// One corner reference hole as the surface needs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// Nominal position.
    pub nominal: Vec3,
    /// Measured minus nominal.
    pub error: Vec3,
}

/// Why corner holes do not make a surface. Indices refer to the slice given to
/// [`BilinearSurface::new`].
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{}", self.describe(&|i| format!("#{i}")))]
#[non_exhaustive]
pub enum LatticeError {
    /// Fewer than four corners.
    TooFew {
        /// How many were given.
        found: usize,
    },
    /// Two corners share a nominal position.
    Coincident {
        /// First corner.
        a: usize,
        /// Second corner.
        b: usize,
    },
    /// The corners of a patch are collinear: zero area.
    Collinear {
        /// The patch's corners.
        corners: Vec<usize>,
    },
    /// A patch is not convex.
    NotConvex {
        /// The patch's corners in order.
        corners: [usize; 4],
        /// The corner that points inward.
        at: usize,
    },
    /// A patch's edges cross.
    SelfIntersecting {
        /// The patch's corners in order.
        corners: [usize; 4],
    },
    /// More than four corners that do not form rows × columns.
    NotALattice {
        /// What was recognised.
        detail: String,
    },
}

impl LatticeError {
    /// The message, naming each corner with `name`.
    pub fn describe(&self, name: &dyn Fn(usize) -> String) -> String {
        let list = |c: &[usize]| c.iter().map(|&i| name(i)).collect::<Vec<_>>().join(", ");
        match self {
            LatticeError::TooFew { found } => format!(
                "{found} corner holes found, at least four are needed; mark the holes at the corners of the drilling region with role `corner`"
            ),
            LatticeError::Coincident { a, b } => format!(
                "corner holes {} and {} have the same nominal position; correct the coordinates or remove one",
                name(*a),
                name(*b)
            ),
            LatticeError::Collinear { corners } => format!(
                "corner holes {} are degenerate: collinear, enclosing zero area; the corners must span the drilling region, check their nominal coordinates",
                list(corners)
            ),
            LatticeError::NotConvex { corners, at } => format!(
                "corner holes {} do not form a convex quadrilateral ({} points inward); use holes at the outer corners of the drilling region",
                list(corners),
                name(*at)
            ),
            LatticeError::SelfIntersecting { corners } => format!(
                "corner holes {} form a self-intersecting quadrilateral; check their nominal coordinates",
                list(corners)
            ),
            LatticeError::NotALattice { detail } => format!(
                "the corner holes do not form a lattice of rows and columns: {detail}; put one corner hole at every crossing of the lattice"
            ),
        }
    }
}

/// A point the policy refused: outside the corner lattice.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error(
    "point ({:.4}, {:.4}, {:.4}) lies {distance:.4} outside the corner lattice",
    point.x, point.y, point.z
)]
pub struct OutsideLattice {
    /// The point.
    pub point: Vec3,
    /// Its distance from the lattice, in the plane of the lattice.
    pub distance: f64,
}

/// How a point outside the lattice was treated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum OutsideFlag {
    /// The nearest patch was evaluated beyond its edge.
    Extrapolated {
        /// Distance from the lattice.
        distance: f64,
    },
    /// The nearest patch was evaluated at its edge.
    Clamped {
        /// Distance from the lattice.
        distance: f64,
    },
}

/// The surface evaluated at a point.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SurfacePoint {
    /// The error surface `ΔS`, all three components.
    pub ds: Vec3,
    /// Patch parameters `(u, v)` (outside `[0, 1]` when extrapolated).
    pub uv: [f64; 2],
    /// The blend: (corner index, weight) for the four corners of the patch.
    pub weights: [(usize, f64); 4],
    /// Set when the point was outside the lattice.
    pub outside: Option<OutsideFlag>,
}

#[derive(Clone, Copy, Debug)]
struct Patch {
    /// Corner indices in the order P00, P10, P11, P01.
    corners: [usize; 4],
    /// Their in-plane nominal positions.
    q: [[f64; 2]; 4],
    /// What [`Patch::invert`] needs of the corners, computed once (the same arithmetic
    /// as per point, so every inversion is bit for bit what it was).
    inv: Inverse,
}

/// The constants of a patch's inversion: the edge vectors `e = q10 - q00`, `f = q01 -
/// q00`, the twist `g`, `k2 = g × f`, `e × f`, whether the quadratic in `v` is linear,
/// and whether the patch is a rectangle along the plane's axes ([`aligned`]).
#[derive(Clone, Copy, Debug)]
struct Inverse {
    e: [f64; 2],
    f: [f64; 2],
    g: [f64; 2],
    k2: f64,
    exf: f64,
    linear: bool,
    aligned: bool,
}

/// The (piecewise) bilinear error surface.
#[derive(Clone, Debug)]
pub struct BilinearSurface {
    axes: [usize; 2],
    errors: Vec<Vec3>,
    patches: Vec<Patch>,
    rows: usize,
    cols: usize,
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}

fn dist(a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = sub(a, b);
    d[0].hypot(d[1])
}

/// Whether segments ab and cd cross at an interior point.
fn segments_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let d1 = cross(sub(b, a), sub(c, a));
    let d2 = cross(sub(b, a), sub(d, a));
    let d3 = cross(sub(d, c), sub(a, c));
    let d4 = cross(sub(d, c), sub(b, c));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Groups sorted 1-D values into clusters separated by more than `tol`; returns each
/// value's cluster index (in the order of the input) and the cluster means.
fn cluster(values: &[f64], tol: f64) -> (Vec<usize>, Vec<f64>) {
    let mut order: Vec<usize> = (0..values.len()).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut index = vec![0; values.len()];
    let mut means: Vec<(f64, usize)> = Vec::new();
    let mut prev = f64::NEG_INFINITY;
    for &i in &order {
        if means.is_empty() || values[i] - prev > tol {
            means.push((0.0, 0));
        }
        let k = means.len() - 1;
        means[k].0 += values[i];
        means[k].1 += 1;
        index[i] = k;
        prev = values[i];
    }
    (index, means.iter().map(|(s, n)| s / *n as f64).collect())
}

impl Patch {
    fn new(corners: [usize; 4], q: [[f64; 2]; 4]) -> Patch {
        let [q00, q10, q11, q01] = q;
        let e = sub(q10, q00);
        let f = sub(q01, q00);
        let g = [
            q00[0] - q10[0] + q11[0] - q01[0],
            q00[1] - q10[1] + q11[1] - q01[1],
        ];
        let k2 = cross(g, f);
        let exf = cross(e, f);
        let linear = k2.abs() <= 1e-12 * exf.abs();
        let mut inv = Inverse {
            e,
            f,
            g,
            k2,
            exf,
            linear,
            aligned: false,
        };
        inv.aligned = aligned::is_aligned(&inv);
        Patch { corners, q, inv }
    }

    fn check(&self) -> Result<(), LatticeError> {
        let q = self.q;
        let diam = (0..4)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| dist(q[i], q[j]))
            .fold(0.0, f64::max);
        for i in 0..4 {
            for j in i + 1..4 {
                if dist(q[i], q[j]) <= 1e-9 * diam.max(f64::MIN_POSITIVE) {
                    return Err(LatticeError::Coincident {
                        a: self.corners[i],
                        b: self.corners[j],
                    });
                }
            }
        }
        if segments_cross(q[0], q[1], q[2], q[3]) || segments_cross(q[1], q[2], q[3], q[0]) {
            return Err(LatticeError::SelfIntersecting {
                corners: self.corners,
            });
        }
        let area2 = (0..4).map(|k| cross(q[k], q[(k + 1) % 4])).sum::<f64>();
        let eps = 1e-9 * diam * diam;
        if area2.abs() <= eps {
            return Err(LatticeError::Collinear {
                corners: self.corners.to_vec(),
            });
        }
        for k in 0..4 {
            let prev = q[(k + 3) % 4];
            let next = q[(k + 1) % 4];
            let turn = cross(sub(q[k], prev), sub(next, q[k]));
            if turn.abs() <= eps {
                // Three consecutive corners on a line: a triangle, not a quadrilateral.
                return Err(LatticeError::Collinear {
                    corners: vec![
                        self.corners[(k + 3) % 4],
                        self.corners[k],
                        self.corners[(k + 1) % 4],
                    ],
                });
            }
            if turn * area2 < 0.0 {
                return Err(LatticeError::NotConvex {
                    corners: self.corners,
                    at: self.corners[k],
                });
            }
        }
        Ok(())
    }

    fn map(&self, u: f64, v: f64) -> [f64; 2] {
        let w = weights(u, v);
        let mut p = [0.0; 2];
        for (wk, qk) in w.iter().zip(&self.q) {
            p[0] += wk * qk[0];
            p[1] += wk * qk[1];
        }
        p
    }

    /// Inverts `S0(u, v) = p`: the closed form of the quadratic in `v`, then Newton
    /// steps to polish (and to recover when far outside the patch the quadratic has no
    /// real root). Inlined: the point comes in registers (through memory, its load
    /// waited for the two stores that made it).
    #[inline(always)]
    fn invert(&self, p: [f64; 2]) -> [f64; 2] {
        let Inverse { e, f, g, .. } = self.inv;
        let h = sub(p, self.q[0]);
        // An aligned patch's start, where it is given, is the closed form's, bit for bit.
        let start = self
            .inv
            .aligned
            .then(|| aligned::start(&self.inv, h))
            .flatten();
        let mut best = start.unwrap_or_else(|| self.inv.start(h));
        if !best.iter().all(|c| c.is_finite()) {
            best = [0.5, 0.5];
        }
        // Newton on S0(u, v) - p = 0; the Jacobian columns are e + v·g and f + u·g.
        // A step is a function of the point alone, so a step that changes nothing, or
        // one back to the point before (rounding flipping a last bit to and fro),
        // repeats itself: the result of the remaining steps is known without them.
        const STEPS: usize = 4;
        let mut before = [f64::NAN; 2];
        for step in 0..STEPS {
            let [u, v] = best;
            let s = self.map(u, v);
            let r = sub(s, p);
            if r[0] == 0.0 && r[1] == 0.0 {
                break;
            }
            let ju = [e[0] + v * g[0], e[1] + v * g[1]];
            let jv = [f[0] + u * g[0], f[1] + u * g[1]];
            let det = cross(ju, jv);
            if det == 0.0 || !det.is_finite() {
                break;
            }
            let du = cross(r, jv) / det;
            let dv = cross(ju, r) / det;
            let next = [u - du, v - dv];
            if !next.iter().all(|c| c.is_finite()) || next == best {
                break;
            }
            if next == before {
                // best, next, best, ...: after the steps left, this one included.
                if (STEPS - 1 - step).is_multiple_of(2) {
                    best = next;
                }
                break;
            }
            before = best;
            best = next;
        }
        best
    }
}

/// Blend weights of P00, P10, P11, P01.
fn weights(u: f64, v: f64) -> [f64; 4] {
    [(1.0 - u) * (1.0 - v), u * (1.0 - v), u * v, (1.0 - u) * v]
}

impl Inverse {
    /// The closed form of `S0(u, v) = q00 + h`: the root of the quadratic in `v` (the
    /// linear equation when the patch has no twist) and the `u` of it; the one nearer
    /// the patch of the two roots. May be NaN or infinite (far outside, or no real root).
    #[inline(always)]
    fn start(&self, h: [f64; 2]) -> [f64; 2] {
        let Inverse {
            e,
            f,
            g,
            k2,
            exf,
            linear,
            ..
        } = *self;
        let k1 = exf + cross(h, g);
        let k0 = cross(h, e);
        let u_of = |v: f64| {
            let a = [e[0] + v * g[0], e[1] + v * g[1]];
            let r = [h[0] - v * f[0], h[1] - v * f[1]];
            (r[0] * a[0] + r[1] * a[1]) / (a[0] * a[0] + a[1] * a[1])
        };
        if linear {
            let v = -k0 / k1;
            return [u_of(v), v];
        }
        let disc = (k1 * k1 - 4.0 * k0 * k2).max(0.0);
        let qq = -0.5 * (k1 + k1.signum() * disc.sqrt());
        let roots = [qq / k2, if qq != 0.0 { k0 / qq } else { qq / k2 }];
        let mut best = [f64::NAN; 2];
        let mut best_d = f64::INFINITY;
        for v in roots {
            let u = u_of(v);
            let d = (u - u.clamp(0.0, 1.0)).abs() + (v - v.clamp(0.0, 1.0)).abs();
            if u.is_finite() && v.is_finite() && d < best_d {
                best = [u, v];
                best_d = d;
            }
        }
        best
    }
}

impl BilinearSurface {
    /// Builds the surface from four corners (any convex quadrilateral, in any order) or
    /// from a lattice of rows × columns of corners.
    pub fn new(corners: &[Corner]) -> Result<BilinearSurface, LatticeError> {
        if corners.len() < 4 {
            return Err(LatticeError::TooFew {
                found: corners.len(),
            });
        }
        // The plane of the lattice: drop the axis along which the corners spread least.
        let spread = |k: usize| {
            let (lo, hi) = corners
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |acc, c| {
                    (acc.0.min(c.nominal[k]), acc.1.max(c.nominal[k]))
                });
            hi - lo
        };
        let s = [spread(0), spread(1), spread(2)];
        let drop = (0..3).min_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap_or(2);
        let axes = match drop {
            0 => [1, 2],
            1 => [0, 2],
            _ => [0, 1],
        };
        let q: Vec<[f64; 2]> = corners
            .iter()
            .map(|c| [c.nominal[axes[0]], c.nominal[axes[1]]])
            .collect();
        let errors = corners.iter().map(|c| c.error).collect();

        let (patches, rows, cols) = if corners.len() == 4 {
            (vec![Self::quad(&q)?], 2, 2)
        } else {
            Self::lattice(&q, [s[axes[0]], s[axes[1]]], axes)?
        };
        Ok(BilinearSurface {
            axes,
            errors,
            patches,
            rows,
            cols,
        })
    }

    /// Four corners in any order: sorted counter-clockwise around their centroid,
    /// starting from the one with the smallest coordinate sum.
    fn quad(q: &[[f64; 2]]) -> Result<Patch, LatticeError> {
        let c = [
            q.iter().map(|p| p[0]).sum::<f64>() / 4.0,
            q.iter().map(|p| p[1]).sum::<f64>() / 4.0,
        ];
        let mut order: Vec<usize> = (0..4).collect();
        order.sort_by(|&a, &b| {
            let aa = (q[a][1] - c[1]).atan2(q[a][0] - c[0]);
            let ab = (q[b][1] - c[1]).atan2(q[b][0] - c[0]);
            aa.total_cmp(&ab)
        });
        let start = (0..4)
            .min_by(|&i, &j| {
                let si = q[order[i]][0] + q[order[i]][1];
                let sj = q[order[j]][0] + q[order[j]][1];
                si.total_cmp(&sj)
            })
            .unwrap_or(0);
        let idx = [0, 1, 2, 3].map(|k| order[(start + k) % 4]);
        let patch = Patch::new(idx, idx.map(|i| q[i]));
        patch.check()?;
        Ok(patch)
    }

    /// More than four corners: columns and rows recognised by clustering the in-plane
    /// coordinates (2 % of the spread apart at least).
    fn lattice(
        q: &[[f64; 2]],
        spread: [f64; 2],
        axes: [usize; 2],
    ) -> Result<(Vec<Patch>, usize, usize), LatticeError> {
        let a: Vec<f64> = q.iter().map(|p| p[0]).collect();
        let b: Vec<f64> = q.iter().map(|p| p[1]).collect();
        let (ci, cm) = cluster(&a, 0.02 * spread[0]);
        let (ri, rm) = cluster(&b, 0.02 * spread[1]);
        let (cols, rows) = (cm.len(), rm.len());
        let names = super::AXIS_NAMES;
        let fmt = |m: &[f64]| {
            m.iter()
                .map(|v| format!("{v:.3}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let detail = || {
            format!(
                "{} corner holes, {cols} columns at {} ≈ {} and {rows} rows at {} ≈ {}",
                q.len(),
                names[axes[0]],
                fmt(&cm),
                names[axes[1]],
                fmt(&rm)
            )
        };
        if cols < 2 || rows < 2 {
            return Err(LatticeError::NotALattice { detail: detail() });
        }
        let mut grid: Vec<Option<usize>> = vec![None; rows * cols];
        for i in 0..q.len() {
            let slot = &mut grid[ri[i] * cols + ci[i]];
            if let Some(j) = *slot {
                return Err(LatticeError::NotALattice {
                    detail: format!(
                        "{}; corner holes #{j} and #{i} fall on the same crossing",
                        detail()
                    ),
                });
            }
            *slot = Some(i);
        }
        if let Some(k) = grid.iter().position(Option::is_none) {
            return Err(LatticeError::NotALattice {
                detail: format!(
                    "{}; no corner hole near {} = {:.3}, {} = {:.3}",
                    detail(),
                    names[axes[0]],
                    cm[k % cols],
                    names[axes[1]],
                    rm[k / cols]
                ),
            });
        }
        let node = |r: usize, c: usize| grid[r * cols + c].unwrap_or(0);
        let mut patches = Vec::with_capacity((rows - 1) * (cols - 1));
        for r in 0..rows - 1 {
            for c in 0..cols - 1 {
                let idx = [
                    node(r, c),
                    node(r, c + 1),
                    node(r + 1, c + 1),
                    node(r + 1, c),
                ];
                let patch = Patch::new(idx, idx.map(|i| q[i]));
                patch.check()?;
                patches.push(patch);
            }
        }
        Ok((patches, rows, cols))
    }

    /// The program axes spanning the lattice's plane.
    pub fn axes(&self) -> [usize; 2] {
        self.axes
    }

    /// Lattice size: (rows, columns) of corner holes.
    pub fn shape(&self) -> (usize, usize) {
        (self.rows, self.cols)
    }

    /// Evaluates the error surface at `p`, following `outside` for points beyond the
    /// lattice. Every such point is flagged; `Refuse` returns an error. Inlined, so the
    /// job's per-hole evaluation gets the point in registers, not through memory.
    #[inline(always)]
    pub fn eval(&self, p: Vec3, outside: Outside) -> Result<SurfacePoint, OutsideLattice> {
        let p2 = [p[self.axes[0]], p[self.axes[1]]];
        const EPS: f64 = 1e-9;
        let mut nearest: Option<(usize, [f64; 2], f64)> = None;
        for (k, patch) in self.patches.iter().enumerate() {
            let uv = patch.invert(p2);
            if uv.iter().all(|c| (-EPS..=1.0 + EPS).contains(c)) {
                return Ok(self.blend(patch, uv, None));
            }
            let clamped = uv.map(|c| c.clamp(0.0, 1.0));
            let d = dist(patch.map(clamped[0], clamped[1]), p2);
            if nearest.is_none_or(|n| d < n.2) {
                nearest = Some((k, uv, d));
            }
        }
        let (k, uv, distance) = nearest.unwrap_or((0, [0.5, 0.5], f64::INFINITY));
        let patch = &self.patches[k];
        match outside {
            Outside::Refuse => Err(OutsideLattice { point: p, distance }),
            Outside::Extrapolate => {
                Ok(self.blend(patch, uv, Some(OutsideFlag::Extrapolated { distance })))
            }
            Outside::Clamp => Ok(self.blend(
                patch,
                uv.map(|c| c.clamp(0.0, 1.0)),
                Some(OutsideFlag::Clamped { distance }),
            )),
        }
    }

    #[inline(always)]
    fn blend(&self, patch: &Patch, uv: [f64; 2], outside: Option<OutsideFlag>) -> SurfacePoint {
        let w = weights(uv[0], uv[1]);
        let mut ds = Vec3::zeros();
        for (wk, &c) in w.iter().zip(&patch.corners) {
            ds += *wk * self.errors[c];
        }
        SurfacePoint {
            ds,
            uv,
            weights: [0, 1, 2, 3].map(|k| (patch.corners[k], w[k])),
            outside,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(x: f64, y: f64, e: [f64; 3]) -> Corner {
        Corner {
            nominal: Vec3::new(x, y, 0.0),
            error: Vec3::new(e[0], e[1], e[2]),
        }
    }

    fn rect() -> Vec<Corner> {
        // Deliberately out of order: the surface sorts them.
        vec![
            corner(100.0, 50.0, [0.2, 0.0, 0.0]),
            corner(0.0, 0.0, [0.0, 0.0, 0.0]),
            corner(0.0, 50.0, [0.0, 0.4, 0.0]),
            corner(100.0, 0.0, [0.0, 0.0, 1.0]),
        ]
    }

    fn close(a: Vec3, b: Vec3) {
        assert!((a - b).norm() < 1e-12, "{a:?} vs {b:?}");
    }

    #[test]
    fn corners_and_centre_by_hand() {
        let s = BilinearSurface::new(&rect()).unwrap();
        for c in rect() {
            let sp = s.eval(c.nominal, Outside::Refuse).unwrap();
            close(sp.ds, c.error);
        }
        // Centre: a quarter of each corner error.
        let sp = s.eval(Vec3::new(50.0, 25.0, 3.0), Outside::Refuse).unwrap();
        close(sp.ds, Vec3::new(0.05, 0.1, 0.25));
        // (25, 10): u = 0.25, v = 0.2; weights P00 0.6, P10 0.2, P11 0.05, P01 0.15.
        let sp = s.eval(Vec3::new(25.0, 10.0, 0.0), Outside::Refuse).unwrap();
        close(sp.ds, Vec3::new(0.2 * 0.05, 0.4 * 0.15, 0.2));
    }

    #[test]
    fn general_convex_quad_inverts_analytically() {
        // A trapezoid-like convex quad; pick (u, v), map forward, invert, compare.
        let q = [[0.0, 0.0], [10.0, 1.0], [8.0, 7.0], [-1.0, 5.0]];
        let patch = Patch::new([0, 1, 2, 3], q);
        patch.check().unwrap();
        for &(u, v) in &[(0.3, 0.7), (0.0, 0.0), (1.0, 1.0), (0.5, 0.5), (0.91, 0.13)] {
            let p = patch.map(u, v);
            let uv = patch.invert(p);
            assert!(
                (uv[0] - u).abs() < 1e-12 && (uv[1] - v).abs() < 1e-12,
                "{uv:?}"
            );
        }
        // Analytic case: at v = 1/2, the point halfway along the mid-line.
        // Mid-edge points: (q00+q01)/2 = (-0.5, 2.5), (q10+q11)/2 = (9, 4) -> p(0.5, 0.5) = (4.25, 3.25).
        let uv = patch.invert([4.25, 3.25]);
        assert!((uv[0] - 0.5).abs() < 1e-13 && (uv[1] - 0.5).abs() < 1e-13);
        // And through the surface: the error is the average of the corner errors.
        let corners: Vec<Corner> = q
            .iter()
            .enumerate()
            .map(|(i, p)| corner(p[0], p[1], [i as f64, 0.0, 0.0]))
            .collect();
        let s = BilinearSurface::new(&corners).unwrap();
        let sp = s.eval(Vec3::new(4.25, 3.25, 0.0), Outside::Refuse).unwrap();
        close(sp.ds, Vec3::new(1.5, 0.0, 0.0));
    }

    #[test]
    fn degenerate_quads() {
        let collinear = vec![
            corner(0.0, 0.0, [0.0; 3]),
            corner(1.0, 0.0, [0.0; 3]),
            corner(2.0, 0.0, [0.0; 3]),
            corner(3.0, 0.0, [0.0; 3]),
        ];
        assert!(matches!(
            BilinearSurface::new(&collinear),
            Err(LatticeError::Collinear { .. })
        ));
        let triangle = vec![
            corner(0.0, 0.0, [0.0; 3]),
            corner(1.0, 0.0, [0.0; 3]),
            corner(2.0, 0.0, [0.0; 3]),
            corner(1.0, 1.0, [0.0; 3]),
        ];
        assert!(matches!(
            BilinearSurface::new(&triangle),
            Err(LatticeError::Collinear { .. })
        ));
        let dart = vec![
            corner(0.0, 0.0, [0.0; 3]),
            corner(10.0, 0.0, [0.0; 3]),
            corner(2.0, 2.0, [0.0; 3]),
            corner(0.0, 10.0, [0.0; 3]),
        ];
        assert!(matches!(
            BilinearSurface::new(&dart),
            Err(LatticeError::NotConvex { .. })
        ));
        let same = vec![
            corner(0.0, 0.0, [0.0; 3]),
            corner(10.0, 0.0, [0.0; 3]),
            corner(10.0, 0.0, [0.0; 3]),
            corner(0.0, 10.0, [0.0; 3]),
        ];
        assert!(matches!(
            BilinearSurface::new(&same),
            Err(LatticeError::Coincident { .. })
        ));
        let bowtie = Patch::new(
            [0, 1, 2, 3],
            [[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0]],
        );
        assert!(matches!(
            bowtie.check(),
            Err(LatticeError::SelfIntersecting { .. })
        ));
    }

    fn lattice() -> Vec<Corner> {
        let mut c = Vec::new();
        for (j, y) in [0.0, 40.0, 100.0].into_iter().enumerate() {
            for (i, x) in [0.0, 30.0, 70.0, 100.0].into_iter().enumerate() {
                // Non-bilinear corner errors, so continuity is a real test.
                let e = [(i * i) as f64 * 0.1, (j * i) as f64 * 0.05, (j * j) as f64];
                c.push(corner(x + 0.01 * y, y, e));
            }
        }
        c
    }

    #[test]
    fn lattice_is_continuous_and_interpolating() {
        let c = lattice();
        let s = BilinearSurface::new(&c).unwrap();
        assert_eq!(s.shape(), (3, 4));
        for k in &c {
            close(s.eval(k.nominal, Outside::Refuse).unwrap().ds, k.error);
        }
        // Across the vertical edge x ≈ 30 (+0.01·y) and the horizontal edge y = 40.
        for y in [5.0, 20.0, 39.0, 60.0, 95.0] {
            let x = 30.0 + 0.01 * y;
            let l = s
                .eval(Vec3::new(x - 1e-9, y, 0.0), Outside::Refuse)
                .unwrap()
                .ds;
            let r = s
                .eval(Vec3::new(x + 1e-9, y, 0.0), Outside::Refuse)
                .unwrap()
                .ds;
            assert!((l - r).norm() < 1e-8, "{l:?} {r:?}");
        }
        for x in [3.0, 29.0, 50.0, 90.0] {
            let xx = x + 0.4;
            let below = s
                .eval(Vec3::new(xx, 40.0 - 1e-9, 0.0), Outside::Refuse)
                .unwrap()
                .ds;
            let above = s
                .eval(Vec3::new(xx, 40.0 + 1e-9, 0.0), Outside::Refuse)
                .unwrap()
                .ds;
            assert!((below - above).norm() < 1e-8);
        }
    }

    #[test]
    fn lattice_with_a_hole_missing() {
        let mut c = lattice();
        c.remove(5);
        let e = BilinearSurface::new(&c).unwrap_err();
        assert!(matches!(e, LatticeError::NotALattice { .. }), "{e}");
        assert!(e.to_string().contains("no corner hole near x = 30"), "{e}");
    }

    #[test]
    fn outside_policies() {
        let s = BilinearSurface::new(&rect()).unwrap();
        let p = Vec3::new(120.0, 25.0, 0.0);
        let e = s.eval(p, Outside::Refuse).unwrap_err();
        assert!((e.distance - 20.0).abs() < 1e-9);
        // Extrapolate: u = 1.2, v = 0.5.
        let sp = s.eval(p, Outside::Extrapolate).unwrap();
        assert!(matches!(sp.outside, Some(OutsideFlag::Extrapolated { .. })));
        let w = weights(1.2, 0.5);
        // P00 (0), P10 (1,0,0)->[0,0,1], P11 [0.2,0,0], P01 [0,0.4,0].
        close(sp.ds, Vec3::new(0.2 * w[2], 0.4 * w[3], w[1]));
        // Clamp: evaluated at the edge u = 1.
        let sp = s.eval(p, Outside::Clamp).unwrap();
        assert!(
            matches!(sp.outside, Some(OutsideFlag::Clamped { distance }) if (distance - 20.0).abs() < 1e-9)
        );
        close(sp.ds, Vec3::new(0.1, 0.0, 0.5));
        // Inside points are not flagged.
        assert!(s
            .eval(Vec3::new(1.0, 1.0, 0.0), Outside::Refuse)
            .unwrap()
            .outside
            .is_none());
    }

    #[test]
    fn plane_is_chosen_by_spread() {
        // A face in the XZ plane (Y constant).
        let c: Vec<Corner> = [(0.0, 0.0), (10.0, 0.0), (10.0, 5.0), (0.0, 5.0)]
            .iter()
            .map(|&(x, z)| Corner {
                nominal: Vec3::new(x, 7.0, z),
                error: Vec3::new(0.0, x, 0.0),
            })
            .collect();
        let s = BilinearSurface::new(&c).unwrap();
        assert_eq!(s.axes(), [0, 2]);
        close(
            s.eval(Vec3::new(5.0, 0.0, 2.5), Outside::Refuse)
                .unwrap()
                .ds,
            Vec3::new(0.0, 5.0, 0.0),
        );
    }
}
