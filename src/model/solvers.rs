//! The five solvers of the gravity coefficient `a` (eqs. 13-19 of Hu et al.).
//!
//! Every interior hole `i` gives a gravity error `b_i = ΔG_i` and a shape value `x_i`
//! (the sag per unit coefficient, along the unit sag direction `d̂`); the model is
//! `ΔG_i(a) = a·x_i·d̂`. The solvers:
//!
//! - `average` (eqs. 13-14): `a_i = ‖b_i‖ / |x_i|`, `a = mean(a_i)`;
//! - `least-squares` (eqs. 15-18): `y_i = ‖b_i‖`, `x_i = |x_i|`, `y = a·x` through the
//!   origin, `a = Σxy / Σx²`. The paper's printed eq. 18 is the slope of a fit *with* an
//!   intercept; it is computed too and reported beside it, but the stated model is used;
//! - `genetic` (eq. 19): a seeded real-coded genetic search of
//!   `F(a) = Σ‖b_i − a·x_i·d̂‖` over a bracket;
//! - `exact`: the deterministic minimiser of the same `F`, which is a sum of Euclidean
//!   norms of affine functions of one scalar, hence convex;
//! - `theory`: the given `q/(24·E·I)`.

use serde::{Deserialize, Serialize};

use super::Vec3;

/// The coefficient solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Hash)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// Mean of the per-hole coefficients.
    Average,
    /// Least squares through the origin.
    LeastSquares,
    /// Seeded genetic search of the objective.
    Genetic,
    /// Exact minimiser of the objective.
    Exact,
    /// The theoretical coefficient from the sidecar.
    Theory,
}

impl SolverKind {
    /// Every solver, in report order.
    pub const ALL: [SolverKind; 5] = [
        SolverKind::Average,
        SolverKind::LeastSquares,
        SolverKind::Genetic,
        SolverKind::Exact,
        SolverKind::Theory,
    ];

    /// The name as written in the sidecar.
    pub(crate) fn name(self) -> &'static str {
        match self {
            SolverKind::Average => "average",
            SolverKind::LeastSquares => "least-squares",
            SolverKind::Genetic => "genetic",
            SolverKind::Exact => "exact",
            SolverKind::Theory => "theory",
        }
    }
}

impl std::fmt::Display for SolverKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The data of the coefficient fit.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct SagData {
    /// Shape value `x_i` of each interior hole (sag per unit coefficient).
    pub x: Vec<f64>,
    /// Gravity error `b_i` of each interior hole.
    pub b: Vec<Vec3>,
    /// Unit sag direction.
    pub d: Vec3,
}

impl SagData {
    /// The objective `F(a) = Σ‖b_i − a·x_i·d̂‖`.
    pub(crate) fn objective(&self, a: f64) -> f64 {
        self.x
            .iter()
            .zip(&self.b)
            .map(|(&x, b)| (b - a * x * self.d).norm())
            .sum()
    }

    /// Indices of the holes with a usable shape value (not at a support).
    fn informative(&self) -> impl Iterator<Item = usize> + '_ {
        let scale = self.x.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        (0..self.x.len()).filter(move |&i| self.x[i].abs() > 1e-9 * scale && scale > 0.0)
    }
}

/// The average solver's answer.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct Average {
    /// The coefficient.
    pub a: f64,
    /// Indices of holes skipped because they sit at a support (`x_i ≈ 0`).
    pub skipped: Vec<usize>,
}

/// The least-squares solver's answers: both shapes of eq. 18.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub(crate) struct LeastSquares {
    /// `a = Σxy / Σx²` (the model `y = a·x`): the one used.
    pub through_origin: f64,
    /// The paper's printed eq. 18, `(nΣxy − ΣxΣy) / (nΣx² − (Σx)²)`, when defined.
    pub with_intercept_slope: Option<f64>,
    /// The intercept of that fit.
    pub with_intercept_intercept: Option<f64>,
}

/// No hole carries information about the coefficient.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("no interior hole lies away from the supports, so the gravity coefficient cannot be fitted; add interior holes near mid-span")]
pub struct NoInformation;

/// Eqs. 13-14.
pub(crate) fn average(data: &SagData) -> Result<Average, NoInformation> {
    let used: Vec<usize> = data.informative().collect();
    if used.is_empty() {
        return Err(NoInformation);
    }
    let a = used
        .iter()
        .map(|&i| data.b[i].norm() / data.x[i].abs())
        .sum::<f64>()
        / used.len() as f64;
    let skipped = (0..data.x.len()).filter(|i| !used.contains(i)).collect();
    Ok(Average { a, skipped })
}

/// Eqs. 15-18, both shapes.
pub(crate) fn least_squares(data: &SagData) -> Result<LeastSquares, NoInformation> {
    let xs: Vec<f64> = data.x.iter().map(|x| x.abs()).collect();
    let ys: Vec<f64> = data.b.iter().map(|b| b.norm()).collect();
    let sxx: f64 = xs.iter().map(|x| x * x).sum();
    if sxx <= 0.0 || data.informative().next().is_none() {
        return Err(NoInformation);
    }
    let sxy: f64 = xs.iter().zip(&ys).map(|(x, y)| x * y).sum();
    let sx: f64 = xs.iter().sum();
    let sy: f64 = ys.iter().sum();
    let n = xs.len() as f64;
    let den = n * sxx - sx * sx;
    let (slope, intercept) = if xs.len() >= 2 && den.abs() > 1e-12 * n * sxx {
        let slope = (n * sxy - sx * sy) / den;
        (Some(slope), Some((sy - slope * sx) / n))
    } else {
        (None, None)
    };
    Ok(LeastSquares {
        through_origin: sxy / sxx,
        with_intercept_slope: slope,
        with_intercept_intercept: intercept,
    })
}

/// The exact minimiser of the convex objective over all real `a`.
///
/// Each term `‖b_i − a·x_i·d̂‖` is smallest at `a_i = b_i·d̂ / x_i`, so the minimiser lies
/// in `[min a_i, max a_i]`; there the derivative (a subgradient at kinks) is
/// non-decreasing and is bisected down to adjacent floating-point numbers. The kinks
/// (where a term vanishes) are tried as candidates too, so a noise-free case lands on
/// its answer exactly.
pub(crate) fn exact(data: &SagData) -> Result<f64, NoInformation> {
    let cand: Vec<f64> = data
        .informative()
        .map(|i| data.b[i].dot(&data.d) / data.x[i])
        .collect();
    if cand.is_empty() {
        return Err(NoInformation);
    }
    let mut lo = cand.iter().copied().fold(f64::INFINITY, f64::min);
    let mut hi = cand.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo == hi {
        return Ok(lo);
    }
    let slope = |a: f64| -> f64 {
        data.x
            .iter()
            .zip(&data.b)
            .map(|(&x, b)| {
                let c = x * data.d;
                let r = b - a * c;
                let n = r.norm();
                if n > 0.0 {
                    -c.dot(&r) / n
                } else {
                    0.0
                }
            })
            .sum()
    };
    for _ in 0..2000 {
        let mid = lo + 0.5 * (hi - lo);
        if mid <= lo || mid >= hi {
            break;
        }
        if slope(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    let mut best = lo;
    let mut best_f = data.objective(lo);
    for a in cand.into_iter().chain([hi]) {
        let fa = data.objective(a);
        if fa < best_f {
            best = a;
            best_f = fa;
        }
    }
    Ok(best)
}

/// A small deterministic generator (splitmix64): the genetic search must give the same
/// answer for the same seed on every machine.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// Seeded.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// Next 64 random bits.
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Standard normal (Box-Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }

    /// Uniform index below `n`.
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next_f64() * n as f64) as usize % n.max(1)
    }
}

/// Settings of the genetic search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GeneticSettings {
    /// Search interval for `a`.
    pub bracket: [f64; 2],
    /// Seed.
    pub seed: u64,
    /// Individuals per generation.
    pub population: usize,
    /// Generations (the stopping rule, as in the paper).
    pub generations: usize,
}

/// Eq. 19: a real-coded genetic search of `F(a)` over the bracket.
///
/// Tournament selection, blend (BLX-0.5) crossover, Gaussian mutation whose width shrinks
/// over the generations, two elites; the bracket's ends and middle are in the first
/// generation. Returns the best individual ever seen.
pub(crate) fn genetic(data: &SagData, s: &GeneticSettings) -> f64 {
    let [lo, hi] = s.bracket;
    if hi <= lo {
        return lo;
    }
    let width = hi - lo;
    let mut rng = SplitMix64::new(s.seed);
    let n = s.population.max(4);
    let mut pop: Vec<f64> = vec![lo, hi, lo + 0.5 * width];
    while pop.len() < n {
        pop.push(lo + rng.next_f64() * width);
    }
    let mut fit: Vec<f64> = pop.iter().map(|&a| data.objective(a)).collect();
    let mut best = (pop[0], fit[0]);
    for g in 0..s.generations {
        for (a, fa) in pop.iter().zip(&fit) {
            if *fa < best.1 {
                best = (*a, *fa);
            }
        }
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&i, &j| fit[i].total_cmp(&fit[j]));
        let mut next = vec![pop[order[0]], pop[order[1]]];
        let sigma = 0.1 * width * (1.0 - g as f64 / s.generations as f64).powi(2);
        let pick = |rng: &mut SplitMix64| {
            let mut w = rng.below(n);
            for _ in 0..2 {
                let c = rng.below(n);
                if fit[c] < fit[w] {
                    w = c;
                }
            }
            pop[w]
        };
        while next.len() < n {
            let (p1, p2) = (pick(&mut rng), pick(&mut rng));
            let (a, b) = (p1.min(p2), p1.max(p2));
            let span = b - a;
            let mut child = a - 0.5 * span + rng.next_f64() * 2.0 * span;
            if rng.next_f64() < 0.3 {
                child += sigma * rng.normal();
            }
            next.push(child.clamp(lo, hi));
        }
        pop = next;
        fit = pop.iter().map(|&a| data.objective(a)).collect();
    }
    for (a, fa) in pop.iter().zip(&fit) {
        if *fa < best.1 {
            best = (*a, *fa);
        }
    }
    best.0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(a: f64, noise: &[Vec3]) -> SagData {
        let d = Vec3::new(0.0, -1.0, 0.0);
        let x: Vec<f64> = vec![1.0, 2.0, 3.0, 4.0, 2.5];
        let b = x
            .iter()
            .zip(noise.iter().cycle())
            .map(|(&x, n)| a * x * d + n)
            .collect();
        SagData { x, b, d }
    }

    #[test]
    fn noise_free_every_solver_finds_a() {
        let s = data(0.7, &[Vec3::zeros()]);
        assert!((average(&s).unwrap().a - 0.7).abs() < 1e-15);
        let ls = least_squares(&s).unwrap();
        assert!((ls.through_origin - 0.7).abs() < 1e-15);
        assert!((ls.with_intercept_slope.unwrap() - 0.7).abs() < 1e-12);
        assert!(ls.with_intercept_intercept.unwrap().abs() < 1e-12);
        assert!((exact(&s).unwrap() - 0.7).abs() < 1e-15);
        let g = genetic(
            &s,
            &GeneticSettings {
                bracket: [0.0, 2.0],
                seed: 7,
                population: 64,
                generations: 120,
            },
        );
        assert!(((g - 0.7) / 0.7).abs() < 1e-3, "{g}");
    }

    #[test]
    fn least_squares_shapes_by_hand() {
        // y = 2x + 1 on x = 1, 2, 3: with intercept slope 2 / intercept 1; through the
        // origin Σxy/Σx² = (3 + 10 + 21) / 14 = 34/14.
        let d = Vec3::x();
        let s = SagData {
            x: vec![1.0, 2.0, 3.0],
            b: vec![3.0 * d, 5.0 * d, 7.0 * d],
            d,
        };
        let ls = least_squares(&s).unwrap();
        assert!((ls.through_origin - 34.0 / 14.0).abs() < 1e-15);
        assert!((ls.with_intercept_slope.unwrap() - 2.0).abs() < 1e-12);
        assert!((ls.with_intercept_intercept.unwrap() - 1.0).abs() < 1e-12);
        // Average: mean of 3, 2.5, 7/3.
        assert!((average(&s).unwrap().a - (3.0 + 2.5 + 7.0 / 3.0) / 3.0).abs() < 1e-15);
    }

    #[test]
    fn exact_is_a_weighted_median_on_collinear_data() {
        // All b parallel to d: F(a) = Σ|x_i|·|a_i − a|, minimised by the weighted median
        // of a_i = 1, 2, 10 with weights 1, 1, 1 -> 2.
        let d = Vec3::z();
        let s = SagData {
            x: vec![1.0, 1.0, 1.0],
            b: vec![d, 2.0 * d, 10.0 * d],
            d,
        };
        assert_eq!(exact(&s).unwrap(), 2.0);
    }

    #[test]
    fn exact_beats_everything_and_genetic_comes_close() {
        let noise = [
            Vec3::new(0.03, 0.01, 0.0),
            Vec3::new(-0.02, 0.04, 0.01),
            Vec3::new(0.0, -0.03, 0.02),
        ];
        let s = data(0.5, &noise);
        let e = exact(&s).unwrap();
        let settings = GeneticSettings {
            bracket: [0.0, 1.0],
            seed: 1,
            population: 64,
            generations: 120,
        };
        let g = genetic(&s, &settings);
        let fe = s.objective(e);
        for a in [
            g,
            average(&s).unwrap().a,
            least_squares(&s).unwrap().through_origin,
            e + 1e-9,
            e - 1e-9,
        ] {
            assert!(fe <= s.objective(a) + 1e-15, "{a} beats {e}");
        }
        assert!((s.objective(g) - fe) / fe < 1e-6);
        // Deterministic for a seed.
        assert_eq!(g, genetic(&s, &settings));
    }

    #[test]
    fn holes_at_the_supports_carry_nothing() {
        let d = Vec3::x();
        let s = SagData {
            x: vec![0.0, 0.0],
            b: vec![d, d],
            d,
        };
        assert!(average(&s).is_err());
        assert!(least_squares(&s).is_err());
        assert!(exact(&s).is_err());
    }

    #[test]
    fn zero_data_gives_exactly_zero() {
        let s = data(0.0, &[Vec3::zeros()]);
        assert_eq!(average(&s).unwrap().a, 0.0);
        assert_eq!(least_squares(&s).unwrap().through_origin, 0.0);
        assert_eq!(exact(&s).unwrap(), 0.0);
        let g = genetic(
            &s,
            &GeneticSettings {
                bracket: [0.0, 1e-15],
                seed: 3,
                population: 16,
                generations: 10,
            },
        );
        assert_eq!(g, 0.0);
    }
}
