//! The response surface of one positioning-error component: a full polynomial of order
//! 1 to 4 in the machine coordinates that actually vary in the data.
//!
//! A tracker grid laid in the working plane at one fixed Z has a constant `z` column, so
//! the paper's `B = (XᵀX)⁻¹XᵀY` is singular there. This module detects coordinates that do
//! not vary and drops them (saying so), centres and scales the remaining ones onto
//! `[-1, 1]`, and solves the least-squares problem with a singular value decomposition of
//! the design matrix itself, never forming `XᵀX`. A rank-deficient design is an error, not
//! a silently regularised answer.
//!
//! The fit is evaluated in the scaled basis, which is well conditioned. The coefficients in
//! physical units (powers of the machine coordinates themselves) are expanded from it for
//! the report.

use std::collections::BTreeMap;

use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use super::Vec3;

/// Names of the machine axes, indexed 0, 1, 2.
pub(crate) use super::AXIS_NAMES;

/// Highest polynomial order supported.
pub(crate) const MAX_ORDER: u8 = 4;

/// With `order = auto`, an order is only considered when the data has at least this many
/// points per polynomial term.
pub(crate) const AUTO_POINTS_PER_TERM: usize = 2;

/// With `order = auto`, the lowest order whose leave-one-out RMSE is within this fraction
/// of the best one wins: a higher order must earn its extra terms.
pub(crate) const AUTO_TOLERANCE: f64 = 0.05;

/// Relative singular value below which the design matrix counts as rank deficient.
const RANK_TOLERANCE: f64 = 1e-9;

/// Leverage above which a point is interpolated exactly (leave-one-out undefined).
const MAX_LEVERAGE: f64 = 1.0 - 1e-9;

/// Why a response surface could not be fitted. Messages say what to do.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SurfaceError {
    /// No points at all.
    #[error("no tracker points to fit: the axis grid CSV has no data rows")]
    NoPoints,
    /// Coordinates and values of different lengths (a programming error upstream).
    #[error("{points} points but {values} error values")]
    LengthMismatch {
        /// Number of coordinates.
        points: usize,
        /// Number of values.
        values: usize,
    },
    /// An order outside 1..=4.
    #[error("polynomial order {0} is not supported: use an order from 1 to 4 or \"auto\"")]
    BadOrder(u8),
    /// A NaN or infinite coordinate or value.
    #[error("point {index} has a non-finite coordinate or error value")]
    NonFinite {
        /// 0-based index of the point.
        index: usize,
    },
    /// Every point sits at the same commanded position.
    #[error(
        "all {points} points are at the same commanded position, so no error surface can be \
         fitted: measure a grid of positions over the working area"
    )]
    NoVaryingAxis {
        /// Number of points.
        points: usize,
    },
    /// Too few distinct positions along an axis for the order.
    #[error(
        "order {order} needs at least {needed} distinct {axis} positions but the data has \
         {found}: lower the order or measure more grid lines along {axis}"
    )]
    TooFewLevels {
        /// Polynomial order asked for.
        order: u8,
        /// The axis.
        axis: &'static str,
        /// Distinct positions needed.
        needed: usize,
        /// Distinct positions found.
        found: usize,
    },
    /// Fewer distinct points than terms (plus one degree of freedom for the residual).
    #[error(
        "order {order} in {axes} has {terms} terms, which needs more than {terms} distinct \
         positions, but the data has {points}: lower the order or measure a finer grid"
    )]
    TooFewPoints {
        /// Polynomial order asked for.
        order: u8,
        /// The varying axes, e.g. "x, y".
        axes: String,
        /// Number of polynomial terms.
        terms: usize,
        /// Number of distinct positions.
        points: usize,
    },
    /// The design matrix is singular (points on a line in a plane, for example).
    #[error(
        "the positions do not determine an order-{order} surface in {axes} (rank {rank} of \
         {terms} terms): lower the order or measure a full grid rather than a line or a few \
         scattered points"
    )]
    RankDeficient {
        /// Polynomial order asked for.
        order: u8,
        /// The varying axes.
        axes: String,
        /// Numerical rank found.
        rank: usize,
        /// Number of terms.
        terms: usize,
    },
    /// `order = auto` found no order that the data supports.
    #[error(
        "order \"auto\" found no usable order: no order from 1 to 4 fits {points} distinct \
         positions with at least {points_per_term} points per term and a defined leave-one-out \
         error; give a fixed order or measure more points"
    )]
    NoAutoOrder {
        /// Distinct positions.
        points: usize,
        /// The guard.
        points_per_term: usize,
    },
}

/// The centring and scaling of one varying axis: `u = (x − centre) / half_range`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisScale {
    /// Axis name.
    pub axis: &'static str,
    /// Middle of the measured range.
    pub centre: f64,
    /// Half the measured range.
    pub half_range: f64,
}

/// An axis left out of the fit because its commanded coordinate never changes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DroppedAxis {
    /// Axis name.
    pub axis: &'static str,
    /// The one commanded value it has.
    pub value: f64,
}

/// One term of the polynomial in physical units: `coefficient · x^px · y^py · z^pz`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct Term {
    /// Powers of x, y, z.
    pub powers: [u8; 3],
    /// Coefficient, in mm^(1 − total degree) when the data is in mm.
    pub coefficient: f64,
}

impl Term {
    /// Monomial as text, e.g. `x^2·y`, or `1` for the constant.
    pub(crate) fn monomial(&self) -> String {
        let parts: Vec<String> = self
            .powers
            .iter()
            .zip(AXIS_NAMES)
            .filter(|(p, _)| **p > 0)
            .map(|(p, n)| {
                if *p == 1 {
                    n.to_string()
                } else {
                    format!("{n}^{p}")
                }
            })
            .collect();
        if parts.is_empty() {
            "1".to_string()
        } else {
            parts.join("·")
        }
    }

    /// Unit of the coefficient for data in `unit`, e.g. `mm`, `1`, `1/mm^2`.
    pub(crate) fn unit(&self, unit: &str) -> String {
        let degree: u8 = self.powers.iter().sum();
        match degree {
            0 => unit.to_string(),
            1 => "1".to_string(),
            2 => format!("1/{unit}"),
            d => format!("1/{unit}^{}", d - 1),
        }
    }
}

/// Fit quality of one surface.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitStats {
    /// Points fitted.
    pub points: usize,
    /// Polynomial terms.
    pub terms: usize,
    /// Coefficient of determination `1 − SSE/SST`; `None` when the data is constant.
    pub r_squared: Option<f64>,
    /// Root-mean-square deviation `√(SSE/n)` of the fit from the data.
    pub rmsd: f64,
    /// Largest absolute residual.
    pub max_residual: f64,
    /// Where the largest residual is (commanded position).
    pub max_residual_at: Vec3,
    /// Leave-one-out RMSE from the hat-matrix shortcut `rᵢ/(1 − hᵢᵢ)`; `None` when some
    /// point has leverage 1 (the fit interpolates it, so leaving it out is undefined).
    pub loo_rmse: Option<f64>,
}

/// A fitted polynomial error surface of one component.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct ResponseSurface {
    /// Polynomial order.
    pub order: u8,
    /// Axes fitted, with their scaling.
    pub scales: Vec<AxisScale>,
    /// Axes dropped because they do not vary.
    pub dropped: Vec<DroppedAxis>,
    /// Coefficients in the scaled basis, one per entry of `scaled_powers`.
    pub scaled_coefficients: Vec<f64>,
    /// Powers of the scaled coordinates (over `scales`) of each scaled coefficient.
    pub scaled_powers: Vec<Vec<u8>>,
    /// Coefficients in physical units, ordered by degree.
    pub physical: Vec<Term>,
    /// Fit quality.
    pub stats: FitStats,
    /// Smallest commanded coordinate per axis.
    pub box_min: Vec3,
    /// Largest commanded coordinate per axis.
    pub box_max: Vec3,
    #[serde(skip)]
    axes: Vec<usize>,
    /// `s·Σ⁻¹Vᵀ` (terms × terms, row-major), `s² = SSE/(n − terms)`: the standard
    /// deviation of the prediction at `p` is `‖s·Σ⁻¹Vᵀ·m(p)‖` (least-squares parameter
    /// covariance `s²·VΣ⁻²Vᵀ`).
    #[serde(skip)]
    sd_rows: Vec<f64>,
}

/// The geometry of a point set, shared by every order and component fitted on it.
#[derive(Clone, Debug)]
struct Design {
    axes: Vec<usize>,
    scales: Vec<AxisScale>,
    dropped: Vec<DroppedAxis>,
    levels: Vec<usize>,
    box_min: Vec3,
    box_max: Vec3,
}

/// Tolerance under which two coordinates count as the same position.
pub(crate) fn position_tolerance(min: f64, max: f64) -> f64 {
    1e-9 * (1.0 + min.abs().max(max.abs()))
}

/// Distinct values of `values` (sorted), merging values closer than the tolerance.
pub(crate) fn distinct_levels(values: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(|a, b| a.total_cmp(b));
    let (Some(&lo), Some(&hi)) = (v.first(), v.last()) else {
        return Vec::new();
    };
    let tol = position_tolerance(lo, hi);
    let mut out: Vec<f64> = Vec::new();
    for x in v {
        match out.last() {
            Some(&l) if x - l <= tol => {}
            _ => out.push(x),
        }
    }
    out
}

impl Design {
    fn new(coords: &[Vec3]) -> Result<Design, SurfaceError> {
        if coords.is_empty() {
            return Err(SurfaceError::NoPoints);
        }
        let mut box_min = Vec3::repeat(f64::INFINITY);
        let mut box_max = Vec3::repeat(f64::NEG_INFINITY);
        for (index, c) in coords.iter().enumerate() {
            if !c.iter().all(|v| v.is_finite()) {
                return Err(SurfaceError::NonFinite { index });
            }
            box_min = box_min.inf(c);
            box_max = box_max.sup(c);
        }
        let mut axes = Vec::new();
        let mut scales = Vec::new();
        let mut dropped = Vec::new();
        let mut levels = Vec::new();
        for k in 0..3 {
            let (lo, hi) = (box_min[k], box_max[k]);
            if hi - lo > position_tolerance(lo, hi) {
                axes.push(k);
                scales.push(AxisScale {
                    axis: AXIS_NAMES[k],
                    centre: 0.5 * (lo + hi),
                    half_range: 0.5 * (hi - lo),
                });
                let column: Vec<f64> = coords.iter().map(|c| c[k]).collect();
                levels.push(distinct_levels(&column).len());
            } else {
                dropped.push(DroppedAxis {
                    axis: AXIS_NAMES[k],
                    value: lo,
                });
            }
        }
        if axes.is_empty() {
            return Err(SurfaceError::NoVaryingAxis {
                points: coords.len(),
            });
        }
        Ok(Design {
            axes,
            scales,
            dropped,
            levels,
            box_min,
            box_max,
        })
    }

    fn axes_text(&self) -> String {
        self.scales
            .iter()
            .map(|s| s.axis)
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn scaled(&self, p: &Vec3) -> Vec<f64> {
        scaled(&self.axes, &self.scales, p)
    }
}

/// The scaled coordinates of `p` along `axes`: `u = (x − centre) / half_range`, each in
/// [-1, 1] inside the measured box.
fn scaled(axes: &[usize], scales: &[AxisScale], p: &Vec3) -> Vec<f64> {
    axes.iter()
        .zip(scales)
        .map(|(&k, s)| (p[k] - s.centre) / s.half_range)
        .collect()
}

/// All exponent vectors over `nvars` variables of total degree ≤ `order`, by degree and
/// then lexicographically (highest power of the first variable first).
pub(crate) fn monomial_powers(nvars: usize, order: u8) -> Vec<Vec<u8>> {
    fn rec(nvars: usize, remaining: u8, prefix: &mut Vec<u8>, out: &mut Vec<Vec<u8>>) {
        if prefix.len() == nvars - 1 {
            prefix.push(remaining);
            out.push(prefix.clone());
            prefix.pop();
            return;
        }
        for p in (0..=remaining).rev() {
            prefix.push(p);
            rec(nvars, remaining - p, prefix, out);
            prefix.pop();
        }
    }
    let mut out = Vec::new();
    for degree in 0..=order {
        rec(nvars, degree, &mut Vec::new(), &mut out);
    }
    out
}

/// Number of terms of a full polynomial of `order` in `nvars` variables.
pub(crate) fn term_count(nvars: usize, order: u8) -> usize {
    monomial_powers(nvars, order).len()
}

fn eval_monomials(u: &[f64], powers: &[Vec<u8>]) -> Vec<f64> {
    powers
        .iter()
        .map(|p| p.iter().zip(u).map(|(&e, &x)| x.powi(e as i32)).product())
        .collect()
}

fn binomial(n: u8, k: u8) -> f64 {
    (0..k).fold(1.0, |acc, i| acc * f64::from(n - i) / f64::from(i + 1))
}

/// How an order was chosen, with every candidate's figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrderChoice {
    /// The order used.
    pub chosen: u8,
    /// True when `order = "auto"` chose it.
    pub auto: bool,
    /// Each order considered.
    pub candidates: Vec<OrderCandidate>,
    /// One sentence on why.
    pub reason: String,
}

/// One order considered by `order = "auto"`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OrderCandidate {
    /// Order.
    pub order: u8,
    /// Number of terms.
    pub terms: usize,
    /// RMSD of the fit, when it was fitted.
    pub rmsd: Option<f64>,
    /// Leave-one-out RMSE, when defined.
    pub loo_rmse: Option<f64>,
    /// Why it was skipped, if it was.
    pub skipped: Option<String>,
}

impl ResponseSurface {
    /// Fits a full polynomial of `order` to `values` at `coords` (one value per point).
    /// Repeated positions should be averaged by the caller: leave-one-out is only honest
    /// when each point is a distinct position.
    pub(crate) fn fit(coords: &[Vec3], values: &[f64], order: u8) -> Result<Self, SurfaceError> {
        let design = Design::new(coords)?;
        Self::fit_design(&design, coords, values, order)
    }

    /// Fits orders 1 to 4 and keeps the lowest order whose leave-one-out RMSE is within
    /// [`AUTO_TOLERANCE`] of the best; orders with fewer than [`AUTO_POINTS_PER_TERM`]
    /// points per term are skipped.
    pub(crate) fn fit_auto(
        coords: &[Vec3],
        values: &[f64],
    ) -> Result<(Self, OrderChoice), SurfaceError> {
        let design = Design::new(coords)?;
        let nvars = design.axes.len();
        let mut fits: Vec<ResponseSurface> = Vec::new();
        let mut candidates = Vec::new();
        for order in 1..=MAX_ORDER {
            let terms = term_count(nvars, order);
            let mut cand = OrderCandidate {
                order,
                terms,
                rmsd: None,
                loo_rmse: None,
                skipped: None,
            };
            if coords.len() < AUTO_POINTS_PER_TERM * terms {
                cand.skipped = Some(format!(
                    "{} points for {terms} terms, fewer than {AUTO_POINTS_PER_TERM} per term",
                    coords.len()
                ));
            } else {
                match Self::fit_design(&design, coords, values, order) {
                    Ok(s) => {
                        cand.rmsd = Some(s.stats.rmsd);
                        cand.loo_rmse = s.stats.loo_rmse;
                        if s.stats.loo_rmse.is_none() {
                            cand.skipped =
                                Some("leave-one-out undefined (a point has leverage 1)".into());
                        } else {
                            fits.push(s);
                        }
                    }
                    Err(e) => cand.skipped = Some(e.to_string()),
                }
            }
            candidates.push(cand);
        }
        let best = fits
            .iter()
            .filter_map(|s| s.stats.loo_rmse)
            .fold(f64::INFINITY, f64::min);
        let Some(pick) = fits.into_iter().find(|s| {
            s.stats
                .loo_rmse
                .is_some_and(|l| l <= best * (1.0 + AUTO_TOLERANCE))
        }) else {
            return Err(SurfaceError::NoAutoOrder {
                points: coords.len(),
                points_per_term: AUTO_POINTS_PER_TERM,
            });
        };
        let loo = pick.stats.loo_rmse.unwrap_or(f64::NAN);
        let reason = if (loo - best).abs() <= f64::EPSILON * best.max(1e-300) {
            format!(
                "order {} has the smallest leave-one-out RMSE ({:.4}) of the orders tried",
                pick.order, loo
            )
        } else {
            format!(
                "order {} is the lowest order whose leave-one-out RMSE ({:.4}) is within {:.0} % \
                 of the smallest ({:.4})",
                pick.order,
                loo,
                AUTO_TOLERANCE * 100.0,
                best
            )
        };
        let choice = OrderChoice {
            chosen: pick.order,
            auto: true,
            candidates,
            reason,
        };
        Ok((pick, choice))
    }

    fn fit_design(
        design: &Design,
        coords: &[Vec3],
        values: &[f64],
        order: u8,
    ) -> Result<Self, SurfaceError> {
        if !(1..=MAX_ORDER).contains(&order) {
            return Err(SurfaceError::BadOrder(order));
        }
        if coords.len() != values.len() {
            return Err(SurfaceError::LengthMismatch {
                points: coords.len(),
                values: values.len(),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(SurfaceError::NonFinite { index });
        }
        for (s, &found) in design.scales.iter().zip(&design.levels) {
            let needed = order as usize + 1;
            if found < needed {
                return Err(SurfaceError::TooFewLevels {
                    order,
                    axis: s.axis,
                    needed,
                    found,
                });
            }
        }
        let nvars = design.axes.len();
        let powers = monomial_powers(nvars, order);
        let terms = powers.len();
        let n = coords.len();
        if n <= terms {
            return Err(SurfaceError::TooFewPoints {
                order,
                axes: design.axes_text(),
                terms,
                points: n,
            });
        }
        let scaled: Vec<Vec<f64>> = coords.iter().map(|c| design.scaled(c)).collect();
        let a = DMatrix::from_fn(n, terms, |i, j| {
            powers[j]
                .iter()
                .zip(&scaled[i])
                .map(|(&e, &x)| x.powi(e as i32))
                .product()
        });
        let b = DVector::from_column_slice(values);
        let svd = a.clone().svd(true, true);
        let (Some(u), Some(v_t)) = (svd.u.as_ref(), svd.v_t.as_ref()) else {
            unreachable!("SVD was asked for U and Vᵀ");
        };
        let sv = &svd.singular_values;
        let smax = sv.iter().cloned().fold(0.0, f64::max);
        let rank = sv.iter().filter(|&&s| s > smax * RANK_TOLERANCE).count();
        if rank < terms {
            return Err(SurfaceError::RankDeficient {
                order,
                axes: design.axes_text(),
                rank,
                terms,
            });
        }
        // x = V Σ⁻¹ Uᵀ b.
        let utb = u.transpose() * &b;
        let scaled_coef = v_t.transpose() * DVector::from_fn(terms, |j, _| utb[j] / sv[j]);
        let fitted = &a * &scaled_coef;
        let residuals = &b - &fitted;

        let mean = b.mean();
        let sst: f64 = b.iter().map(|v| (v - mean).powi(2)).sum();
        let sse: f64 = residuals.iter().map(|r| r * r).sum();
        let r_squared = if sst > 1e-30 * n as f64 {
            Some(1.0 - sse / sst)
        } else {
            None
        };
        let (imax, max_residual) = residuals
            .iter()
            .map(|r| r.abs())
            .enumerate()
            .fold((0, 0.0), |acc, (i, r)| if r > acc.1 { (i, r) } else { acc });
        // Hat diagonal hᵢᵢ = ‖row i of U‖² for a full-rank thin U.
        let mut loo_sse = 0.0;
        let mut loo_ok = true;
        for i in 0..n {
            let h: f64 = (0..terms).map(|j| u[(i, j)] * u[(i, j)]).sum();
            if h > MAX_LEVERAGE {
                loo_ok = false;
                break;
            }
            loo_sse += (residuals[i] / (1.0 - h)).powi(2);
        }
        let stats = FitStats {
            points: n,
            terms,
            r_squared,
            rmsd: (sse / n as f64).sqrt(),
            max_residual,
            max_residual_at: coords[imax],
            loo_rmse: loo_ok.then(|| (loo_sse / n as f64).sqrt()),
        };
        let s = (sse / (n - terms) as f64).sqrt();
        let mut sd_rows = Vec::with_capacity(terms * terms);
        for j in 0..terms {
            for c in 0..terms {
                sd_rows.push(s * v_t[(j, c)] / sv[j]);
            }
        }
        let scaled_coefficients: Vec<f64> = scaled_coef.iter().cloned().collect();
        let physical = expand_physical(&design.axes, &design.scales, &powers, &scaled_coefficients);
        Ok(ResponseSurface {
            order,
            scales: design.scales.clone(),
            dropped: design.dropped.clone(),
            scaled_coefficients,
            scaled_powers: powers,
            physical,
            stats,
            box_min: design.box_min,
            box_max: design.box_max,
            axes: design.axes.clone(),
            sd_rows,
        })
    }

    /// The scaled coordinates (each fitted axis mapped onto [-1, 1]) of machine position
    /// `p`.
    fn scaled(&self, p: &Vec3) -> Vec<f64> {
        scaled(&self.axes, &self.scales, p)
    }

    /// Standard deviation of the predicted error at `p` from the coefficients'
    /// least-squares uncertainty (the residual variance over `n − terms` degrees of
    /// freedom).
    pub(crate) fn prediction_sd(&self, p: &Vec3) -> f64 {
        let u = self.scaled(p);
        let m = eval_monomials(&u, &self.scaled_powers);
        let t = m.len();
        (0..t)
            .map(|j| {
                let r: f64 = (0..t).map(|c| self.sd_rows[j * t + c] * m[c]).sum();
                r * r
            })
            .sum::<f64>()
            .sqrt()
    }

    /// The predicted error at machine position `p`. Dropped axes are ignored: the surface
    /// is constant along them.
    pub(crate) fn eval(&self, p: &Vec3) -> f64 {
        let u = self.scaled(p);
        eval_monomials(&u, &self.scaled_powers)
            .iter()
            .zip(&self.scaled_coefficients)
            .map(|(m, c)| m * c)
            .sum()
    }

    /// Indices (0 = x, 1 = y, 2 = z) of the axes the surface depends on.
    pub(crate) fn varying_axes(&self) -> &[usize] {
        &self.axes
    }

    #[cfg(test)]
    /// The coefficient of the physical monomial with these powers (0 when absent).
    pub(crate) fn physical_coefficient(&self, powers: [u8; 3]) -> f64 {
        self.physical
            .iter()
            .find(|t| t.powers == powers)
            .map_or(0.0, |t| t.coefficient)
    }
}

/// Expands `Σ β·Π ((x_k − c_k)/h_k)^{a_k}` into `Σ γ·Π x_k^{j_k}`.
fn expand_physical(
    axes: &[usize],
    scales: &[AxisScale],
    powers: &[Vec<u8>],
    coef: &[f64],
) -> Vec<Term> {
    let mut acc: BTreeMap<[u8; 3], f64> = BTreeMap::new();
    for (p, &beta) in powers.iter().zip(coef) {
        // Each factor ((x − c)/h)^a = Σ_j C(a, j) x^j (−c)^(a−j) / h^a.
        let mut partial: Vec<([u8; 3], f64)> = vec![([0; 3], beta)];
        for ((&k, s), &a) in axes.iter().zip(scales).zip(p) {
            let mut next = Vec::new();
            for (pw, c) in &partial {
                for j in 0..=a {
                    let f = binomial(a, j) * (-s.centre).powi(i32::from(a - j))
                        / s.half_range.powi(i32::from(a));
                    let mut q = *pw;
                    q[k] += j;
                    next.push((q, c * f));
                }
            }
            partial = next;
        }
        for (q, c) in partial {
            *acc.entry(q).or_insert(0.0) += c;
        }
    }
    let mut terms: Vec<Term> = acc
        .into_iter()
        .map(|(powers, coefficient)| Term {
            powers,
            coefficient,
        })
        .collect();
    terms.sort_by_key(|t| {
        let d: u8 = t.powers.iter().sum();
        (d, std::cmp::Reverse(t.powers))
    });
    terms
}

#[cfg(test)]
pub(crate) mod tests;
