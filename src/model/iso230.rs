//! ISO 230-2 positioning figures of a numerically controlled axis, from repeated
//! measurements at target positions in either approach direction.
//!
//! Definitions (ISO 230-2:2014, section 2), for targets `i = 1..m` and runs `j = 1..n`,
//! deviation `x_ij` = actual − target, `↑` positive and `↓` negative approach:
//!
//! - mean unidirectional positional deviation `x̄ᵢ↑ = (1/n) Σⱼ xᵢⱼ↑` (likewise `↓`);
//! - mean bidirectional positional deviation `x̄ᵢ = (x̄ᵢ↑ + x̄ᵢ↓)/2`;
//! - reversal value `Bᵢ = x̄ᵢ↑ − x̄ᵢ↓`, `B = max |Bᵢ|`, mean reversal `B̄ = (1/m) Σ Bᵢ`;
//! - estimator of the standard uncertainty `sᵢ↑ = √(Σⱼ (xᵢⱼ↑ − x̄ᵢ↑)² / (n − 1))`;
//! - unidirectional repeatability `Rᵢ↑ = 4sᵢ↑`, `R↑ = max Rᵢ↑` (likewise `↓`);
//! - bidirectional repeatability `Rᵢ = max(2sᵢ↑ + 2sᵢ↓ + |Bᵢ|, Rᵢ↑, Rᵢ↓)`, `R = max Rᵢ`;
//! - unidirectional systematic positional deviation `E↑ = max x̄ᵢ↑ − min x̄ᵢ↑` (likewise `↓`);
//! - bidirectional systematic positional deviation
//!   `E = max(x̄ᵢ↑, x̄ᵢ↓) − min(x̄ᵢ↑, x̄ᵢ↓)` over all targets and both directions;
//! - range of the mean bidirectional positional deviation `M = max x̄ᵢ − min x̄ᵢ`;
//! - unidirectional accuracy `A↑ = max(x̄ᵢ↑ + 2sᵢ↑) − min(x̄ᵢ↑ − 2sᵢ↑)` (likewise `↓`);
//! - bidirectional accuracy
//!   `A = max(x̄ᵢ↑ + 2sᵢ↑, x̄ᵢ↓ + 2sᵢ↓) − min(x̄ᵢ↑ − 2sᵢ↑, x̄ᵢ↓ − 2sᵢ↓)`.
//!
//! Every maximum and minimum is taken over the targets. When the data names no approach
//! direction, only the unidirectional figures are given (as `↑`), and the bidirectional
//! ones are absent rather than invented.

use serde::Serialize;

use super::Vec3;

/// The measurements at one target position.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TargetSamples {
    /// Commanded target position, machine coordinates.
    pub commanded: Vec3,
    /// Deviations measured on positive approach (or with no direction given).
    pub up: Vec<f64>,
    /// Deviations measured on negative approach (empty for unidirectional data).
    pub down: Vec<f64>,
}

/// Why the figures cannot be computed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub(crate) enum IsoError {
    /// No target has the repeats the figures need.
    #[error(
        "no target position was measured at least twice in each approach direction: ISO 230-2 \
         figures need repeated runs (add `run` and `direction` columns and repeat the targets)"
    )]
    NoRepeats,
}

/// The per-target figures.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IsoTarget {
    /// Commanded target position.
    pub commanded: Vec3,
    /// Runs in the positive (or unspecified) direction.
    pub runs_up: usize,
    /// Runs in the negative direction.
    pub runs_down: usize,
    /// `x̄ᵢ↑`.
    pub mean_up: f64,
    /// `x̄ᵢ↓`.
    pub mean_down: Option<f64>,
    /// `sᵢ↑`.
    pub s_up: f64,
    /// `sᵢ↓`.
    pub s_down: Option<f64>,
    /// `x̄ᵢ` (equal to `x̄ᵢ↑` for unidirectional data).
    pub mean: f64,
    /// `Bᵢ`.
    pub reversal: Option<f64>,
    /// `Rᵢ`.
    pub repeatability: Option<f64>,
}

/// The ISO 230-2 figures of one axis, in the data's length unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Iso230Figures {
    /// True when both approach directions were measured.
    pub bidirectional: bool,
    /// Targets used.
    pub targets: Vec<IsoTarget>,
    /// Reversal value `B = max |Bᵢ|`.
    pub reversal: Option<f64>,
    /// Mean reversal value `B̄`.
    pub mean_reversal: Option<f64>,
    /// `R↑`.
    pub repeatability_up: f64,
    /// `R↓`.
    pub repeatability_down: Option<f64>,
    /// `R`.
    pub repeatability: Option<f64>,
    /// `E↑`.
    pub systematic_up: f64,
    /// `E↓`.
    pub systematic_down: Option<f64>,
    /// `E`.
    pub systematic: Option<f64>,
    /// `M`.
    pub mean_range: Option<f64>,
    /// `A↑`.
    pub accuracy_up: f64,
    /// `A↓`.
    pub accuracy_down: Option<f64>,
    /// `A`.
    pub accuracy: Option<f64>,
}

impl Iso230Figures {
    /// The figures as the standard's table lists them, by symbol: B, then R, E (upward,
    /// downward, both), M, then A. A figure of the downward runs is `None` for an
    /// unidirectional axis.
    pub(crate) fn table(&self) -> [(&'static str, Option<f64>); 11] {
        [
            ("B", self.reversal),
            ("R↑", Some(self.repeatability_up)),
            ("R↓", self.repeatability_down),
            ("R", self.repeatability),
            ("E↑", Some(self.systematic_up)),
            ("E↓", self.systematic_down),
            ("E", self.systematic),
            ("M", self.mean_range),
            ("A↑", Some(self.accuracy_up)),
            ("A↓", self.accuracy_down),
            ("A", self.accuracy),
        ]
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample standard deviation with the `n − 1` divisor (`n ≥ 2`).
fn std_dev(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn max_of(it: impl Iterator<Item = f64>) -> f64 {
    it.fold(f64::NEG_INFINITY, f64::max)
}

fn min_of(it: impl Iterator<Item = f64>) -> f64 {
    it.fold(f64::INFINITY, f64::min)
}

/// Computes the figures. Bidirectional when any target has negative-approach data; then
/// only targets with at least two runs in each direction count. Unidirectional data needs
/// at least two runs per target. Targets short of runs are left out (the caller can compare
/// `targets.len()`).
pub(crate) fn figures(samples: &[TargetSamples]) -> Result<Iso230Figures, IsoError> {
    let bidirectional = samples.iter().any(|t| !t.down.is_empty());
    let used: Vec<&TargetSamples> = samples
        .iter()
        .filter(|t| t.up.len() >= 2 && (!bidirectional || t.down.len() >= 2))
        .collect();
    if used.is_empty() {
        return Err(IsoError::NoRepeats);
    }
    let targets: Vec<IsoTarget> = used
        .iter()
        .map(|t| {
            let mean_up = mean(&t.up);
            let s_up = std_dev(&t.up);
            if bidirectional {
                let mean_down = mean(&t.down);
                let s_down = std_dev(&t.down);
                let b = mean_up - mean_down;
                IsoTarget {
                    commanded: t.commanded,
                    runs_up: t.up.len(),
                    runs_down: t.down.len(),
                    mean_up,
                    mean_down: Some(mean_down),
                    s_up,
                    s_down: Some(s_down),
                    mean: 0.5 * (mean_up + mean_down),
                    reversal: Some(b),
                    repeatability: Some(
                        (2.0 * s_up + 2.0 * s_down + b.abs())
                            .max(4.0 * s_up)
                            .max(4.0 * s_down),
                    ),
                }
            } else {
                IsoTarget {
                    commanded: t.commanded,
                    runs_up: t.up.len(),
                    runs_down: 0,
                    mean_up,
                    mean_down: None,
                    s_up,
                    s_down: None,
                    mean: mean_up,
                    reversal: None,
                    repeatability: None,
                }
            }
        })
        .collect();
    let up = |f: fn(&IsoTarget) -> f64| targets.iter().map(f);
    let repeatability_up = max_of(up(|t| 4.0 * t.s_up));
    let systematic_up = max_of(up(|t| t.mean_up)) - min_of(up(|t| t.mean_up));
    let accuracy_up =
        max_of(up(|t| t.mean_up + 2.0 * t.s_up)) - min_of(up(|t| t.mean_up - 2.0 * t.s_up));
    let mut fig = Iso230Figures {
        bidirectional,
        targets: Vec::new(),
        reversal: None,
        mean_reversal: None,
        repeatability_up,
        repeatability_down: None,
        repeatability: None,
        systematic_up,
        systematic_down: None,
        systematic: None,
        mean_range: None,
        accuracy_up,
        accuracy_down: None,
        accuracy: None,
    };
    if bidirectional {
        // Every used target has `Some` down figures here.
        let md = |t: &IsoTarget| t.mean_down.unwrap_or(f64::NAN);
        let sd = |t: &IsoTarget| t.s_down.unwrap_or(f64::NAN);
        let b = |t: &IsoTarget| t.reversal.unwrap_or(f64::NAN);
        let it = || targets.iter();
        fig.reversal = Some(max_of(it().map(|t| b(t).abs())));
        fig.mean_reversal = Some(it().map(b).sum::<f64>() / targets.len() as f64);
        fig.repeatability_down = Some(max_of(it().map(|t| 4.0 * sd(t))));
        fig.repeatability = Some(max_of(it().map(|t| t.repeatability.unwrap_or(f64::NAN))));
        fig.systematic_down = Some(max_of(it().map(md)) - min_of(it().map(md)));
        fig.systematic = Some(
            max_of(it().map(|t| t.mean_up.max(md(t)))) - min_of(it().map(|t| t.mean_up.min(md(t)))),
        );
        fig.mean_range = Some(max_of(it().map(|t| t.mean)) - min_of(it().map(|t| t.mean)));
        fig.accuracy_down = Some(
            max_of(it().map(|t| md(t) + 2.0 * sd(t))) - min_of(it().map(|t| md(t) - 2.0 * sd(t))),
        );
        fig.accuracy = Some(
            max_of(it().map(|t| (t.mean_up + 2.0 * t.s_up).max(md(t) + 2.0 * sd(t))))
                - min_of(it().map(|t| (t.mean_up - 2.0 * t.s_up).min(md(t) - 2.0 * sd(t)))),
        );
    }
    fig.targets = targets;
    Ok(fig)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() < 1e-12, "{a} != {b}");
    }

    fn at(x: f64) -> Vec3 {
        Vec3::new(x, 0.0, 0.0)
    }

    /// Two targets, three runs each way (deviations in µm-like round numbers, mm units).
    ///
    /// Target 1 (x = 0):   ↑ 1, 2, 3   → x̄↑ = 2,  s↑ = √((1+0+1)/2) = 1
    ///                     ↓ -1, 0, 1  → x̄↓ = 0,  s↓ = 1
    ///                     B₁ = 2, x̄₁ = 1, R₁↑ = R₁↓ = 4, R₁ = max(2+2+2, 4, 4) = 6
    /// Target 2 (x = 10):  ↑ 4, 4, 4   → x̄↑ = 4,  s↑ = 0
    ///                     ↓ 5, 7, 9   → x̄↓ = 7,  s↓ = √((4+0+4)/2) = 2
    ///                     B₂ = -3, x̄₂ = 5.5, R₂↑ = 0, R₂↓ = 8, R₂ = max(0+4+3, 0, 8) = 8
    ///
    /// B = max(|2|, |-3|) = 3; B̄ = (2 − 3)/2 = -0.5
    /// R↑ = max(4, 0) = 4; R↓ = max(4, 8) = 8; R = max(6, 8) = 8
    /// E↑ = 4 − 2 = 2; E↓ = 7 − 0 = 7; E = max(2, 0, 4, 7) − min(2, 0, 4, 7) = 7
    /// M = 5.5 − 1 = 4.5
    /// A↑ = max(2+2, 4+0) − min(2−2, 4−0) = 4 − 0 = 4
    /// A↓ = max(0+2, 7+4) − min(0−2, 7−4) = 11 − (−2) = 13
    /// A = max(4, 4, 2, 11) − min(0, 4, −2, 3) = 11 + 2 = 13
    #[test]
    fn hand_computed_bidirectional() {
        let s = vec![
            TargetSamples {
                commanded: at(0.0),
                up: vec![1.0, 2.0, 3.0],
                down: vec![-1.0, 0.0, 1.0],
            },
            TargetSamples {
                commanded: at(10.0),
                up: vec![4.0, 4.0, 4.0],
                down: vec![5.0, 7.0, 9.0],
            },
        ];
        let f = figures(&s).unwrap();
        assert!(f.bidirectional);
        close(f.targets[0].mean_up, 2.0);
        close(f.targets[0].s_up, 1.0);
        close(f.targets[0].s_down.unwrap(), 1.0);
        close(f.targets[0].reversal.unwrap(), 2.0);
        close(f.targets[0].repeatability.unwrap(), 6.0);
        close(f.targets[1].s_down.unwrap(), 2.0);
        close(f.targets[1].reversal.unwrap(), -3.0);
        close(f.targets[1].mean, 5.5);
        close(f.targets[1].repeatability.unwrap(), 8.0);
        close(f.reversal.unwrap(), 3.0);
        close(f.mean_reversal.unwrap(), -0.5);
        close(f.repeatability_up, 4.0);
        close(f.repeatability_down.unwrap(), 8.0);
        close(f.repeatability.unwrap(), 8.0);
        close(f.systematic_up, 2.0);
        close(f.systematic_down.unwrap(), 7.0);
        close(f.systematic.unwrap(), 7.0);
        close(f.mean_range.unwrap(), 4.5);
        close(f.accuracy_up, 4.0);
        close(f.accuracy_down.unwrap(), 13.0);
        close(f.accuracy.unwrap(), 13.0);
    }

    /// Where the reversal term dominates Rᵢ: ↑ 0, 2 (x̄↑ = 1, s↑ = √2), ↓ -10, -12
    /// (x̄↓ = -11, s↓ = √2): Rᵢ = 2√2 + 2√2 + 12 = 12 + 4√2 > 4√2.
    #[test]
    fn reversal_dominates_bidirectional_repeatability() {
        let f = figures(&[TargetSamples {
            commanded: at(0.0),
            up: vec![0.0, 2.0],
            down: vec![-10.0, -12.0],
        }])
        .unwrap();
        close(f.repeatability.unwrap(), 12.0 + 4.0 * 2f64.sqrt());
        close(f.repeatability_up, 4.0 * 2f64.sqrt());
        // One target: E↑ = 0, E = 1 − (−11) = 12, M = 0.
        close(f.systematic_up, 0.0);
        close(f.systematic.unwrap(), 12.0);
        close(f.mean_range.unwrap(), 0.0);
    }

    /// No direction column: ↑ only. Target 1: 1, 3 (x̄ = 2, s = √2); target 2: -1, -1
    /// (x̄ = -1, s = 0). E↑ = 3, R↑ = 4√2, A↑ = (2 + 2√2) − (−1) = 3 + 2√2.
    #[test]
    fn unidirectional_has_no_reversal() {
        let f = figures(&[
            TargetSamples {
                commanded: at(0.0),
                up: vec![1.0, 3.0],
                down: vec![],
            },
            TargetSamples {
                commanded: at(5.0),
                up: vec![-1.0, -1.0],
                down: vec![],
            },
            TargetSamples {
                commanded: at(9.0),
                up: vec![100.0],
                down: vec![],
            },
        ])
        .unwrap();
        assert!(!f.bidirectional);
        assert_eq!(f.targets.len(), 2, "the single-run target is left out");
        close(f.systematic_up, 3.0);
        close(f.repeatability_up, 4.0 * 2f64.sqrt());
        close(f.accuracy_up, 3.0 + 2.0 * 2f64.sqrt());
        assert_eq!(f.reversal, None);
        assert_eq!(f.accuracy, None);
    }

    #[test]
    fn no_repeats_is_an_error() {
        let r = figures(&[TargetSamples {
            commanded: at(0.0),
            up: vec![1.0],
            down: vec![2.0],
        }]);
        assert_eq!(r, Err(IsoError::NoRepeats));
    }
}
