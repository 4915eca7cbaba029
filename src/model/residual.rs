//! The residual field: a Gaussian-process (kriging) model of what the error models leave
//! at the reference points, one independent field per residual component.
//!
//! Model: the residual `r` of one component at points
//! `p_i` is a zero-mean Gaussian process with covariance
//! `k(p, q) = σ²·ρ(‖(p − q) ⊘ ℓ‖) + τ²·δ(p, q)`: `ρ` the squared-exponential or a Matérn
//! (3/2, 5/2) correlation, `ℓ` one length scale per input axis, `σ²` the signal variance,
//! `τ²` the nugget (measurement noise). Written `K = σ²·(R + λI)` with `λ = τ²/σ²`:
//!
//! - the mean field at `h` is `f(h) = ρ(h)ᵀ (R + λI)⁻¹ r`, its variance
//!   `σ²·(1 − ρ(h)ᵀ (R + λI)⁻¹ ρ(h))` (the nugget left out: it is the noise of a
//!   measurement, not of the field);
//! - the exact leave-one-out residual at `i` is `[A⁻¹r]_i / [A⁻¹]_ii` with `A = R + λI`
//!   (Rasmussen & Williams §5.4.2), which does not depend on `σ²`: one Cholesky
//!   factorisation per candidate `(ρ, ℓ, λ)` gives every leave-one-out residual;
//! - `σ²` is then profiled by maximum likelihood, `σ̂² = rᵀA⁻¹r / n` (or, with the noise
//!   fixed in the sidecar, `σ² = τ²/λ`).
//!
//! Hyper-parameters are chosen on a fixed grid (per kernel: length scales per axis ×
//! noise ratios, searched coordinate by coordinate from the middle of the grid), by the
//! largest marginal likelihood (the default) or the smallest leave-one-out RMS error: no
//! randomness, the same data give the same field. The **guard** switches a field on only
//! when its leave-one-out RMS error is at least [`GUARD`] (10 %) below that of the zero
//! field (the residuals themselves) **and** its log likelihood beats white noise by more
//! than the Bayesian information criterion charges for its parameters,
//! `(1 + axes)/2 · ln n`; otherwise the component stays uncorrected by the field, and the
//! report says why with the figures.

use serde::{Deserialize, Serialize};

/// The field must lower the leave-one-out RMS error by at least this fraction.
pub const GUARD: f64 = 0.10;

/// The white-noise model's log likelihood, `−n/2·(ln(2π·s²) + 1)` with `s²` the mean
/// square of the residuals: what the field's likelihood is compared with.
fn white_likelihood(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    let s2 = rms(values).powi(2);
    -0.5 * n * ((2.0 * std::f64::consts::PI * s2).ln() + 1.0)
}

/// Fewest fitting points a field is fitted on.
pub(crate) const MIN_POINTS: usize = 4;

/// The correlation function `ρ`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum Kernel {
    /// `exp(−d²/2)`: infinitely smooth.
    SquaredExponential,
    /// Matérn ν = 3/2: `(1 + √3·d)·exp(−√3·d)`.
    #[serde(rename = "matern32")]
    Matern32,
    /// Matérn ν = 5/2: `(1 + √5·d + 5d²/3)·exp(−√5·d)`.
    #[serde(rename = "matern52")]
    Matern52,
}

impl Kernel {
    /// All kernels, in the order `auto` tries them.
    pub(crate) const ALL: [Kernel; 3] = [
        Kernel::SquaredExponential,
        Kernel::Matern32,
        Kernel::Matern52,
    ];

    /// The sidecar's name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Kernel::SquaredExponential => "squared-exponential",
            Kernel::Matern32 => "matern32",
            Kernel::Matern52 => "matern52",
        }
    }

    /// `ρ(d)` for a scaled distance `d ≥ 0`.
    pub(crate) fn correlation(self, d: f64) -> f64 {
        match self {
            Kernel::SquaredExponential => (-0.5 * d * d).exp(),
            Kernel::Matern32 => {
                let s = 3f64.sqrt() * d;
                (1.0 + s) * (-s).exp()
            }
            Kernel::Matern52 => {
                let s = 5f64.sqrt() * d;
                (1.0 + s + s * s / 3.0) * (-s).exp()
            }
        }
    }
}

impl std::fmt::Display for Kernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `[residual] method`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash, Default)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Fit, and apply where the guard says the field helps.
    #[default]
    Auto,
    /// Fit and apply (the guard's figures are still reported).
    Gp,
    /// No field.
    None,
}

/// How the hyper-parameters are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Select {
    /// Smallest exact leave-one-out RMS error.
    LeaveOneOut,
    /// Largest log marginal likelihood (the default: it is less optimistic about its
    /// own leave-one-out error, which the guard then judges).
    #[default]
    Likelihood,
}

impl Select {
    /// The sidecar's name.
    pub(crate) fn name(self) -> &'static str {
        match self {
            Select::LeaveOneOut => "leave-one-out",
            Select::Likelihood => "likelihood",
        }
    }
}

/// `[residual]` or `[axis.residual]` as the models use it.
#[derive(Clone, Debug, PartialEq, Serialize, Default)]
pub struct ResidualSettings {
    /// Whether to fit and apply.
    pub method: Method,
    /// A fixed kernel, or `None` for `auto` (every kernel tried).
    pub kernel: Option<Kernel>,
    /// Fixed length scales, one per input axis (sidecar units).
    pub length_scale: Option<Vec<f64>>,
    /// Fixed measurement noise τ (a standard deviation, sidecar units).
    pub noise: Option<f64>,
    /// How hyper-parameters are chosen.
    pub select: Select,
}

/// Why a field could not be fitted at all.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum GpError {
    /// Too few points.
    #[error("{0} fitting point(s); a field needs at least {MIN_POINTS}")]
    TooFew(usize),
    /// A fixed length scale of the wrong size.
    #[error("length_scale has {given} value(s) but the field has {wanted} input axis/axes ({axes}); write {wanted} length(s)")]
    LengthScale {
        /// Values given.
        given: usize,
        /// Values wanted.
        wanted: usize,
        /// The input axes' names.
        axes: String,
    },
    /// No candidate could be factorised (points on top of each other without noise).
    #[error("no kernel matrix could be factorised (coincident points and no noise); give a `noise` above zero")]
    Singular,
}

mod gp;

pub(crate) use gp::GpField;

/// Root mean square (0 for none).
pub(crate) fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        0.0
    } else {
        (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
    }
}

/// The report of one component's field.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ComponentFieldReport {
    /// `x`, `y` or `z`.
    pub component: &'static str,
    /// Whether the field corrects this component.
    pub applied: bool,
    /// Why (or why not), in words, with the figures.
    pub reason: String,
    /// Kernel chosen (absent when no field could be fitted).
    pub kernel: Option<Kernel>,
    /// Length scales, one per input axis.
    pub length_scale: Vec<f64>,
    /// Signal standard deviation σ.
    pub signal_sd: Option<f64>,
    /// Nugget (noise) standard deviation τ.
    pub noise_sd: Option<f64>,
    /// Log marginal likelihood at the chosen parameters.
    pub log_likelihood: Option<f64>,
    /// Leave-one-out RMS error without the field (the residuals themselves).
    pub loo_rmse_without: f64,
    /// Leave-one-out RMS error with the field.
    pub loo_rmse_with: Option<f64>,
    /// `1 − with/without`.
    pub improvement: Option<f64>,
    /// Log likelihood of the field minus that of white noise.
    pub likelihood_gain: Option<f64>,
    /// What the gain must exceed: `(1 + axes)/2 · ln n` (BIC).
    pub likelihood_gain_needed: f64,
    /// Candidates whose matrix was factorised.
    pub candidates: usize,
}

/// A component's fit: the field (when fitted) and its report.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ComponentField {
    /// The field, present when applied.
    pub field: Option<GpField>,
    /// The report.
    pub report: ComponentFieldReport,
}

/// Fits the field of one component (`name` for the report) at `points` (each of
/// `dims` coordinates, `axes` their names) with residuals `values`, and decides
/// whether it is applied.
pub(crate) fn fit_component(
    name: &'static str,
    axes: &[&str],
    points: &[Vec<f64>],
    values: &[f64],
    settings: &ResidualSettings,
) -> Result<ComponentField, GpError> {
    let n = points.len();
    let without = rms(values);
    let mut report = ComponentFieldReport {
        component: name,
        applied: false,
        reason: String::new(),
        kernel: None,
        length_scale: Vec::new(),
        signal_sd: None,
        noise_sd: None,
        log_likelihood: None,
        loo_rmse_without: without,
        loo_rmse_with: None,
        improvement: None,
        likelihood_gain: None,
        likelihood_gain_needed: 0.0,
        candidates: 0,
    };
    let dims = axes.len();
    if let Some(l) = &settings.length_scale {
        if l.len() != dims {
            return Err(GpError::LengthScale {
                given: l.len(),
                wanted: dims,
                axes: axes.join(", "),
            });
        }
    }
    if settings.method == Method::None {
        report.reason = "[residual] method = \"none\"".to_string();
        return Ok(ComponentField {
            field: None,
            report,
        });
    }
    if n < MIN_POINTS {
        report.reason =
            format!("{n} fitting point(s): too few for a field (at least {MIN_POINTS})");
        return Ok(ComponentField {
            field: None,
            report,
        });
    }
    let scale = values.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if without <= 1e-12 * (1.0 + scale) || !without.is_finite() {
        report.reason = "the residuals are zero: nothing to model".to_string();
        return Ok(ComponentField {
            field: None,
            report,
        });
    }

    let (field, tried) = gp::best_field(points, values, dims, settings)?;
    report.candidates = tried;
    let with = field.loo_rmse();
    let improvement = 1.0 - with / without;
    // Second half of the guard: the field's likelihood must beat white noise by more
    // than the Bayesian information criterion charges for its extra parameters
    // (σ² and one length scale per axis), so that a chance pattern in pure noise does not
    // switch it on.
    let extra = 1 + dims;
    let gain = field.log_likelihood() - white_likelihood(values);
    let needed = 0.5 * extra as f64 * (n as f64).ln();
    report.likelihood_gain = Some(gain);
    report.likelihood_gain_needed = needed;
    report.kernel = Some(field.kernel());
    report.length_scale = field.length_scale().to_vec();
    report.signal_sd = Some(field.signal_sd());
    report.noise_sd = Some(field.noise_sd());
    report.log_likelihood = Some(field.log_likelihood());
    report.loo_rmse_with = Some(with);
    report.improvement = Some(improvement);
    let figures = format!(
        "leave-one-out RMS {with:.4} with the field against {without:.4} without ({:+.1} %)",
        -100.0 * improvement
    );
    report.applied = match settings.method {
        Method::Gp => {
            report.reason = format!("applied ([residual] method = \"gp\"): {figures}");
            true
        }
        _ if improvement >= GUARD && gain > needed => {
            report.reason = format!("applied: {figures}, at least {:.0} % better", 100.0 * GUARD);
            true
        }
        _ if improvement < GUARD => {
            report.reason = format!(
                "off: {figures}, less than the {:.0} % the guard asks for",
                100.0 * GUARD
            );
            false
        }
        _ => {
            report.reason = format!(
                "off: {figures}, but its log likelihood beats white noise by only {gain:.2} \
                 (the guard asks for more than {needed:.2}, the information criterion's \
                 charge for its {extra} extra parameters): the pattern is not significant"
            );
            false
        }
    };
    Ok(ComponentField {
        field: report.applied.then_some(field),
        report,
    })
}

/// A fitted residual field over three components (x, y, z of the error), each on or
/// off; `axes` names the input coordinates taken from a 3-vector.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct VectorField {
    /// Input coordinate indices (0 = x, 1 = y, 2 = z) of a position.
    pub inputs: Vec<usize>,
    /// Per component x, y, z.
    pub components: Vec<ComponentField>,
    /// Standard deviation of a component whose field is off: the RMS of its residuals
    /// (what the models leave unexplained), zero for a component not fitted.
    pub off_sd: super::Vec3,
}

impl VectorField {
    /// Fits one field per component where `fit[k]` is true, on positions `at` (only the
    /// `inputs` coordinates are used) with residual vectors `residuals`.
    pub(crate) fn fit(
        inputs: &[usize],
        at: &[super::Vec3],
        residuals: &[super::Vec3],
        fit: [bool; 3],
        settings: &ResidualSettings,
    ) -> Result<VectorField, GpError> {
        let axes: Vec<&str> = inputs.iter().map(|&k| super::AXIS_NAMES[k]).collect();
        let points: Vec<Vec<f64>> = at
            .iter()
            .map(|p| inputs.iter().map(|&k| p[k]).collect())
            .collect();
        // The three components are independent: fitted in parallel, collected in order
        // (so the result does not depend on the scheduling).
        use rayon::prelude::*;
        let fitted: Vec<(ComponentField, f64)> = (0..3)
            .into_par_iter()
            .map(|k| {
                let values: Vec<f64> = residuals.iter().map(|r| r[k]).collect();
                let off = ResidualSettings {
                    method: Method::None,
                    ..settings.clone()
                };
                let mut c = fit_component(
                    super::AXIS_NAMES[k],
                    &axes,
                    &points,
                    &values,
                    if fit[k] { settings } else { &off },
                )?;
                let mut sd = 0.0;
                if !fit[k] {
                    c.report.reason = "component not compensated".to_string();
                } else if c.field.is_none() {
                    sd = rms(&values);
                }
                Ok((c, sd))
            })
            .collect::<Result<_, GpError>>()?;
        let mut off_sd = super::Vec3::zeros();
        let mut components = Vec::new();
        for (k, (c, sd)) in fitted.into_iter().enumerate() {
            off_sd[k] = sd;
            components.push(c);
        }
        Ok(VectorField {
            inputs: inputs.to_vec(),
            components,
            off_sd,
        })
    }

    /// Whether any component is applied.
    pub(crate) fn any(&self) -> bool {
        self.components.iter().any(|c| c.field.is_some())
    }

    /// Mean and standard deviation of each component at `p`: the field's where it is
    /// on; where it is off, mean zero and [`off_sd`](Self::off_sd).
    /// Inlined, so the usual answer (every component off) is not returned through memory.
    #[inline]
    pub(crate) fn predict(&self, p: &super::Vec3) -> (super::Vec3, super::Vec3) {
        if !self.any() {
            // Every component off (the usual few reference holes): nothing to evaluate.
            return (super::Vec3::zeros(), self.off_sd);
        }
        self.predict_fields(p)
    }

    /// [`VectorField::predict`] where a component is on.
    #[inline(never)]
    fn predict_fields(&self, p: &super::Vec3) -> (super::Vec3, super::Vec3) {
        let mut mean = super::Vec3::zeros();
        let mut sd = self.off_sd;
        let q: Vec<f64> = self.inputs.iter().map(|&k| p[k]).collect();
        for (k, c) in self.components.iter().enumerate() {
            if let Some(f) = &c.field {
                let (m, s) = f.predict(&q);
                mean[k] = m;
                sd[k] = s;
            }
        }
        (mean, sd)
    }

    /// The mean of each component at `p` (zero where off).
    pub(crate) fn predict_mean(&self, p: &super::Vec3) -> super::Vec3 {
        let q: Vec<f64> = self.inputs.iter().map(|&k| p[k]).collect();
        let mut mean = super::Vec3::zeros();
        for (k, c) in self.components.iter().enumerate() {
            if let Some(f) = &c.field {
                mean[k] = f.predict_mean(&q);
            }
        }
        mean
    }

    /// The component reports.
    pub(crate) fn reports(&self) -> Vec<ComponentFieldReport> {
        self.components.iter().map(|c| c.report.clone()).collect()
    }

    /// The input axes' names.
    pub(crate) fn input_names(&self) -> Vec<&'static str> {
        self.inputs.iter().map(|&k| super::AXIS_NAMES[k]).collect()
    }
}

#[cfg(test)]
mod tests;
