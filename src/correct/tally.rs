//! The job's figures, gathered hole by hole as the walk evaluates them (no list of holes
//! is needed for them): the summary line, the verdict's job check and the limits refusal
//! (how many holes are over `[limits] max_correction`, and the five worst).

use crate::interp::DrillPoint;
use crate::units::Units;

/// One hole over the limit, as the refusal names it.
#[derive(Clone, Debug, PartialEq)]
struct Over {
    /// |correction| in program units (the order of the list).
    magnitude: f64,
    index: usize,
    line: u32,
    x: f64,
    y: f64,
    /// |correction| in the sidecar's units (as shown).
    shown: f64,
}

/// The job's figures.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tally {
    /// Holes evaluated.
    pub holes: usize,
    /// Holes the corrected program drills elsewhere (set by the read-back).
    pub moved: usize,
    /// Holes with a flag.
    pub flagged: usize,
    /// Holes a model extrapolated or clamped.
    pub extrapolated: usize,
    /// Holes clamped to a model's region.
    pub clamped: usize,
    /// Holes over `[limits] max_correction`.
    pub over_limit: usize,
    /// The units of the first hole, and whether every hole has them.
    pub first_units: Option<Units>,
    mixed_units: bool,
    /// Sum and maximum of |correction| and the maximum σ in the holes' own units (the
    /// figures when every hole has the same units), and in the sidecar's.
    own: Sums,
    side: Sums,
    /// The holes over the limit with the largest corrections, largest first (program
    /// order among equals), at most [`Tally::WORST`].
    worst: Vec<Over>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sums {
    sum: f64,
    max: f64,
    max_sigma: f64,
}

impl Sums {
    fn add(&mut self, magnitude: f64, sigma: f64) {
        self.sum += magnitude;
        self.max = self.max.max(magnitude);
        self.max_sigma = self.max_sigma.max(sigma);
    }
}

/// What the tally counts of one hole: |correction| and σ in program units, and its flags.
pub(crate) struct Seen {
    /// The factor from the hole's units to the sidecar's.
    pub(crate) to_side: f64,
    pub(crate) magnitude: f64,
    pub(crate) sigma: f64,
    pub(crate) flagged: bool,
    pub(crate) extrapolated: bool,
    pub(crate) clamped: bool,
}

/// The summary's figures in one unit.
pub(crate) struct Figures {
    pub(crate) units: Units,
    pub(crate) max_correction: f64,
    pub(crate) mean_correction: f64,
    pub(crate) max_sigma: f64,
}

impl Tally {
    /// How many of the worst holes a limits refusal names.
    pub(crate) const WORST: usize = 5;

    /// Counts one evaluated hole; `limit` is the sidecar's `[limits] max_correction`.
    #[inline]
    pub(crate) fn add(&mut self, h: &DrillPoint, seen: Seen, limit: Option<f64>) {
        let Seen {
            to_side,
            magnitude,
            sigma,
            flagged,
            extrapolated,
            clamped,
        } = seen;
        self.holes += 1;
        match self.first_units {
            None => self.first_units = Some(h.units),
            Some(u) if u != h.units => self.mixed_units = true,
            Some(_) => {}
        }
        self.own.add(magnitude, sigma);
        self.side.add(magnitude * to_side, sigma * to_side);
        self.flagged += usize::from(flagged);
        self.extrapolated += usize::from(extrapolated);
        self.clamped += usize::from(clamped);
        if limit.is_some_and(|l| magnitude * to_side > l) {
            self.over_limit += 1;
            // After every listed hole at least as large: a stable sort's order.
            let at = self
                .worst
                .iter()
                .position(|o| o.magnitude.total_cmp(&magnitude).is_lt())
                .unwrap_or(self.worst.len());
            if at < Self::WORST {
                self.worst.insert(
                    at,
                    Over {
                        magnitude,
                        index: h.index,
                        line: h.line,
                        x: h.x,
                        y: h.y,
                        shown: magnitude * to_side,
                    },
                );
                self.worst.truncate(Self::WORST);
            }
        }
    }

    /// The worst holes over the limit, one line each, in `su`.
    pub(crate) fn worst_lines(&self, su: Units) -> String {
        self.worst
            .iter()
            .map(|o| {
                format!(
                    "  hole {} (line {}) at X{:.3} Y{:.3}: {:.3} {}",
                    o.index, o.line, o.x, o.y, o.shown, su
                )
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    /// The summary's figures: in the program's units, or in the sidecar's `su` for a
    /// program that switches between G20 and G21 (or has no hole), so no sum or maximum
    /// mixes mm and inch.
    pub(crate) fn figures(&self, su: Units) -> Figures {
        let (units, s) = match self.first_units {
            Some(u) if !self.mixed_units => (u, self.own),
            _ => (su, self.side),
        };
        Figures {
            units,
            max_correction: s.max,
            mean_correction: if self.holes == 0 {
                0.0
            } else {
                s.sum / self.holes as f64
            },
            max_sigma: s.max_sigma,
        }
    }
}
