//! One component's Gaussian-process field: the Cholesky factor, the field's prediction
//! and leave-one-out residuals, and the search of its hyper-parameters on a fixed grid.

use super::{rms, GpError, Kernel, ResidualSettings, Select};

/// Length-scale candidates, as fractions of the data's extent along each axis.
const LENGTH_FRACTIONS: [f64; 4] = [0.1, 0.25, 0.5, 1.0];

/// Noise-to-signal variance ratios `λ = τ²/σ²` tried.
const NOISE_RATIOS: [f64; 6] = [0.01, 0.03, 0.1, 0.3, 1.0, 3.0];

/// A dense symmetric positive definite matrix's Cholesky factor `L` (row-major, lower),
/// written out rather than taken from nalgebra: the matrices are small (tens to a few
/// hundred points), and nalgebra's generic code is compiled at the calling crate's
/// optimisation level, which made the unoptimised test builds a hundred times slower.
#[derive(Clone, Debug, PartialEq)]
struct Cholesky {
    n: usize,
    l: Vec<f64>,
}

impl Cholesky {
    /// `None` unless `a` (row-major n × n) is numerically positive definite.
    fn new(mut a: Vec<f64>, n: usize) -> Option<Cholesky> {
        for j in 0..n {
            let mut d = a[j * n + j];
            for k in 0..j {
                d -= a[j * n + k] * a[j * n + k];
            }
            if !(d.is_finite() && d > 0.0) {
                return None;
            }
            let d = d.sqrt();
            a[j * n + j] = d;
            for i in j + 1..n {
                let mut s = a[i * n + j];
                for k in 0..j {
                    s -= a[i * n + k] * a[j * n + k];
                }
                a[i * n + j] = s / d;
            }
            for k in j + 1..n {
                a[j * n + k] = 0.0;
            }
        }
        Some(Cholesky { n, l: a })
    }

    /// `L⁻¹ b`.
    fn forward(&self, b: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut y = b.to_vec();
        for i in 0..n {
            let mut s = y[i];
            for k in 0..i {
                s -= self.l[i * n + k] * y[k];
            }
            y[i] = s / self.l[i * n + i];
        }
        y
    }

    /// `L⁻ᵀ y`.
    fn backward(&self, y: &[f64]) -> Vec<f64> {
        let n = self.n;
        let mut x = y.to_vec();
        for i in (0..n).rev() {
            let mut s = x[i];
            for k in i + 1..n {
                s -= self.l[k * n + i] * x[k];
            }
            x[i] = s / self.l[i * n + i];
        }
        x
    }

    /// `A⁻¹ b`.
    fn solve(&self, b: &[f64]) -> Vec<f64> {
        self.backward(&self.forward(b))
    }

    /// The diagonal of `A⁻¹`: `[A⁻¹]_ii = ‖L⁻¹ e_i‖²`, from `L⁻¹` column by column.
    fn inverse_diagonal(&self) -> Vec<f64> {
        let n = self.n;
        // Rows of M = L⁻¹ (lower triangular): [A⁻¹]_ii = Σ_k M_ki².
        let mut m = vec![0.0; n * n];
        for c in 0..n {
            m[c * n + c] = 1.0 / self.l[c * n + c];
            for i in c + 1..n {
                let mut s = 0.0;
                for k in c..i {
                    s -= self.l[i * n + k] * m[k * n + c];
                }
                m[i * n + c] = s / self.l[i * n + i];
            }
        }
        (0..n)
            .map(|i| (i..n).map(|k| m[k * n + i] * m[k * n + i]).sum())
            .collect()
    }

    /// `log |A|`.
    fn log_det(&self) -> f64 {
        2.0 * (0..self.n)
            .map(|i| self.l[i * self.n + i].ln())
            .sum::<f64>()
    }
}

/// One fitted component field.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GpField {
    kernel: Kernel,
    length: Vec<f64>,
    signal_var: f64,
    ratio: f64,
    points: Vec<Vec<f64>>,
    /// `A⁻¹ r`.
    weights: Vec<f64>,
    /// The factor of `A`, for the predictive variance.
    chol: Cholesky,
    loo: Vec<f64>,
    log_likelihood: f64,
}

/// The scaled distance between two points.
/// Squared coordinate differences of every pair of points, per axis (lower triangle,
/// row by row), computed once for all candidates.
struct Distances {
    n: usize,
    per_axis: Vec<Vec<f64>>,
}

impl Distances {
    fn new(points: &[Vec<f64>]) -> Distances {
        let n = points.len();
        let dims = points.first().map_or(0, Vec::len);
        let per_axis = (0..dims)
            .map(|k| {
                let mut v = Vec::with_capacity(n * n.saturating_sub(1) / 2);
                for i in 0..n {
                    for j in 0..i {
                        v.push((points[i][k] - points[j][k]).powi(2));
                    }
                }
                v
            })
            .collect();
        Distances { n, per_axis }
    }
}

fn scaled_distance(p: &[f64], q: &[f64], length: &[f64]) -> f64 {
    p.iter()
        .zip(q)
        .zip(length)
        .map(|((a, b), l)| ((a - b) / l).powi(2))
        .sum::<f64>()
        .sqrt()
}

impl GpField {
    #[cfg(test)]
    /// Fits a field with fixed hyper-parameters: kernel, length scales, signal variance
    /// `σ²` (> 0) and nugget `τ²` (≥ 0). `None` when `R + λI` cannot be factorised.
    pub(crate) fn with_parameters(
        points: &[Vec<f64>],
        values: &[f64],
        kernel: Kernel,
        length: &[f64],
        signal_var: f64,
        noise_var: f64,
    ) -> Option<GpField> {
        let mut f = Self::factorise(
            &Distances::new(points),
            points,
            values,
            kernel,
            length,
            noise_var / signal_var,
            true,
        )?;
        f.signal_var = signal_var;
        f.log_likelihood = f.likelihood_at(values, signal_var);
        Some(f)
    }

    /// `A = R + λI` factorised, `σ²` left at 1 (profiled by the caller).
    fn factorise(
        dist: &Distances,
        points: &[Vec<f64>],
        values: &[f64],
        kernel: Kernel,
        length: &[f64],
        ratio: f64,
        with_loo: bool,
    ) -> Option<GpField> {
        let n = dist.n;
        let inv2: Vec<f64> = length.iter().map(|l| 1.0 / (l * l)).collect();
        let mut d2 = vec![0.0; n * n.saturating_sub(1) / 2];
        for (axis, w) in dist.per_axis.iter().zip(&inv2) {
            for (d, a) in d2.iter_mut().zip(axis) {
                *d += a * w;
            }
        }
        let mut a = vec![0.0; n * n];
        let mut t = 0;
        for i in 0..n {
            a[i * n + i] = 1.0 + ratio;
            for j in 0..i {
                let v = kernel.correlation(d2[t].sqrt());
                t += 1;
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
        }
        let chol = Cholesky::new(a, n)?;
        let weights = chol.solve(values);
        let log_det_a = chol.log_det();
        let mut f = GpField {
            kernel,
            length: length.to_vec(),
            signal_var: 1.0,
            ratio,
            points: points.to_vec(),
            weights,
            chol,
            loo: Vec::new(),
            // Stashed: log|A|, turned into the likelihood once σ² is known.
            log_likelihood: log_det_a,
        };
        if with_loo && !f.compute_loo() {
            return None;
        }
        Some(f)
    }

    /// Fills the leave-one-out residuals (one `O(n³)` step, so only done for the
    /// candidates that need it); false when one is not finite.
    fn compute_loo(&mut self) -> bool {
        let diag = self.chol.inverse_diagonal();
        self.loo = self.weights.iter().zip(&diag).map(|(w, d)| w / d).collect();
        self.loo.iter().all(|v| v.is_finite())
    }

    /// `rᵀA⁻¹r`.
    fn quad(&self, values: &[f64]) -> f64 {
        values
            .iter()
            .zip(self.weights.iter())
            .map(|(r, w)| r * w)
            .sum()
    }

    /// Log marginal likelihood at `σ²`, with `log|A|` stashed in `log_likelihood`.
    fn likelihood_at(&self, values: &[f64], signal_var: f64) -> f64 {
        let n = values.len() as f64;
        let log_det_k = n * signal_var.ln() + self.log_likelihood;
        -0.5 * self.quad(values) / signal_var
            - 0.5 * log_det_k
            - 0.5 * n * (2.0 * std::f64::consts::PI).ln()
    }

    /// Predictive mean and standard deviation of the field (no nugget) at `p`.
    pub(crate) fn predict(&self, p: &[f64]) -> (f64, f64) {
        let k: Vec<f64> = self
            .points
            .iter()
            .map(|q| self.kernel.correlation(scaled_distance(p, q, &self.length)))
            .collect();
        let mean: f64 = k.iter().zip(&self.weights).map(|(a, b)| a * b).sum();
        let reduction: f64 = self.chol.forward(&k).iter().map(|v| v * v).sum();
        let var = self.signal_var * (1.0 - reduction).max(0.0);
        (mean, var.sqrt())
    }

    /// The predictive mean alone (`O(n)`, for the command iteration).
    pub(crate) fn predict_mean(&self, p: &[f64]) -> f64 {
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(q, w)| w * self.kernel.correlation(scaled_distance(p, q, &self.length)))
            .sum()
    }

    #[cfg(test)]
    /// Exact leave-one-out residuals: the value at `i` minus the field fitted without `i`.
    pub(crate) fn loo_residuals(&self) -> &[f64] {
        &self.loo
    }

    /// RMS of the leave-one-out residuals.
    pub(crate) fn loo_rmse(&self) -> f64 {
        rms(&self.loo)
    }

    /// The kernel.
    pub(crate) fn kernel(&self) -> Kernel {
        self.kernel
    }

    /// Length scales, one per input axis.
    pub(crate) fn length_scale(&self) -> &[f64] {
        &self.length
    }

    /// Signal standard deviation σ.
    pub(crate) fn signal_sd(&self) -> f64 {
        self.signal_var.sqrt()
    }

    /// Nugget standard deviation τ.
    pub(crate) fn noise_sd(&self) -> f64 {
        (self.ratio * self.signal_var).sqrt()
    }

    /// Log marginal likelihood of the data under the fitted hyper-parameters.
    pub(crate) fn log_likelihood(&self) -> f64 {
        self.log_likelihood
    }
}

fn extent(points: &[Vec<f64>], k: usize) -> f64 {
    let (lo, hi) = points
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[k]), b.max(p[k]))
        });
    hi - lo
}

/// The hyper-parameters of the best field of `values` at `points` (of `dims` coordinates)
/// on the candidate grid
/// (by `settings.select`), with its leave-one-out residuals, and how many candidates
/// could be factorised.
pub(super) fn best_field(
    points: &[Vec<f64>],
    values: &[f64],
    dims: usize,
    settings: &ResidualSettings,
) -> Result<(GpField, usize), GpError> {
    let n = points.len();
    // Length-scale candidates per axis: fixed, or fractions of the data's extent
    // (an axis along which the points do not vary gets one nominal scale).
    let per_axis: Vec<Vec<f64>> = (0..dims)
        .map(|k| match &settings.length_scale {
            Some(l) => vec![l[k]],
            None => {
                let e = extent(points, k);
                if e > 0.0 {
                    LENGTH_FRACTIONS.iter().map(|f| f * e).collect()
                } else {
                    vec![1.0]
                }
            }
        })
        .collect();
    let kernels: Vec<Kernel> = match settings.kernel {
        Some(k) => vec![k],
        None => Kernel::ALL.to_vec(),
    };
    // With the noise fixed, λ = τ²/σ² is still searched (σ² follows from it).
    let tau2 = settings.noise.map(|t| t * t);
    // Noise fixed at zero: interpolation, with a jitter of 1e-8 of the signal variance.
    let ratios: &[f64] = if tau2 == Some(0.0) {
        &[1e-8]
    } else {
        &NOISE_RATIOS
    };
    let dist = Distances::new(points);
    let with_loo = settings.select == Select::LeaveOneOut;
    // One candidate: (length index per axis, ratio index). Scored lower-is-better.
    let evaluate = |kernel: Kernel, idx: &[usize]| -> Option<(f64, GpField)> {
        let length: Vec<f64> = (0..dims).map(|k| per_axis[k][idx[k]]).collect();
        let ratio = ratios[idx[dims]];
        let mut f = GpField::factorise(&dist, points, values, kernel, &length, ratio, with_loo)?;
        let signal_var = match tau2 {
            Some(t2) if t2 > 0.0 => t2 / ratio,
            _ => f.quad(values) / n as f64,
        };
        if !(signal_var.is_finite() && signal_var > 0.0) {
            return None;
        }
        f.log_likelihood = f.likelihood_at(values, signal_var);
        f.signal_var = signal_var;
        let score = match settings.select {
            Select::LeaveOneOut => f.loo_rmse(),
            Select::Likelihood => -f.log_likelihood,
        };
        score.is_finite().then_some((score, f))
    };
    // Coordinate search on the grid, per kernel: from the middle of the grid, try every
    // value of one parameter with the others fixed, keep the best, and sweep until
    // nothing changes. Deterministic, and a few dozen factorisations instead of the
    // whole product grid.
    let sizes: Vec<usize> = per_axis
        .iter()
        .map(Vec::len)
        .chain(std::iter::once(ratios.len()))
        .collect();
    let mut best: Option<(f64, GpField)> = None;
    let mut tried = 0;
    for &kernel in &kernels {
        let mut seen: std::collections::HashMap<Vec<usize>, Option<f64>> =
            std::collections::HashMap::new();
        let mut at: Vec<usize> = sizes.iter().map(|&m| m / 2).collect();
        let mut here: Option<(f64, GpField)> = None;
        for _sweep in 0..6 {
            let mut moved = false;
            for p in 0..sizes.len() {
                for v in 0..sizes[p] {
                    let mut idx = at.clone();
                    idx[p] = v;
                    if seen.contains_key(&idx) {
                        continue;
                    }
                    let r = evaluate(kernel, &idx);
                    tried += usize::from(r.is_some());
                    seen.insert(idx.clone(), r.as_ref().map(|(sc, _)| *sc));
                    if let Some((sc, f)) = r {
                        if here.as_ref().is_none_or(|(b, _)| sc < *b) {
                            here = Some((sc, f));
                            at = idx;
                            moved = true;
                        }
                    }
                }
            }
            if !moved {
                break;
            }
        }
        if let Some((sc, f)) = here {
            if best.as_ref().is_none_or(|(b, _)| sc < *b) {
                best = Some((sc, f));
            }
        }
    }
    let Some((_, mut field)) = best else {
        return Err(GpError::Singular);
    };
    if field.loo.is_empty() && !field.compute_loo() {
        return Err(GpError::Singular);
    }
    Ok((field, tried))
}
