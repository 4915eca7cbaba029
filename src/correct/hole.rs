//! One hole's correction: the fitted models evaluated at the programmed position, the
//! parts and the total in program units, and why a hole is refused.

use super::expect::{Expect, Expectations};
use super::tally::{Seen, Tally};
use super::{uncertainty_flag, HoleCorrection, Models};
use crate::dialect::Dialect;
use crate::interp::{CycleId, DrillPoint};
use crate::model::axis::AxisFlag;
use crate::model::workpiece::PointFlag;
use crate::model::Vec3;
use crate::rewrite::Target;
use crate::sidecar::Sidecar;
use crate::units::Units;
use std::sync::Arc;

/// Evaluates the models per hole: counts it in the tally, keeps what the read-back
/// expects of it, and (when the reports list holes) its whole correction; keeps every
/// refusal.
pub(super) struct Evaluator<'a> {
    d: &'a Dialect,
    models: &'a Models,
    /// The sidecar's units.
    su: Units,
    /// From a hole's units (mm, inch) to the sidecar's and back: two divisions made once,
    /// not per hole.
    factors: [(f64, f64); 2],
    /// `[limits] max_correction` and `max_uncertainty`.
    max_correction: Option<f64>,
    max_uncertainty: Option<f64>,
    /// The work offset of the axis model (machine = program + offset).
    offset: Vec3,
    /// The few cycles' names, made once and shared by their holes.
    names: Vec<(CycleId, Arc<str>)>,
    /// Every hole's correction, in program order, when they are kept.
    pub(super) holes: Option<Vec<HoleCorrection>>,
    /// The holes a model refuses, one message each.
    pub(super) refused: Vec<String>,
    /// The job's figures.
    pub(super) tally: Tally,
    /// What the read-back must find, per hole.
    pub(super) expect: Expectations,
}

impl<'a> Evaluator<'a> {
    pub(super) fn new(
        d: &'a Dialect,
        sidecar: &Sidecar,
        models: &'a Models,
        records: bool,
        expect: Expectations,
    ) -> Evaluator<'a> {
        Evaluator {
            d,
            models,
            su: sidecar.units,
            factors: [Units::Mm, Units::Inch]
                .map(|u| (u.factor_to(sidecar.units), sidecar.units.factor_to(u))),
            max_correction: sidecar.limits.max_correction,
            max_uncertainty: sidecar.limits.max_uncertainty,
            offset: sidecar
                .axis
                .as_ref()
                .map(|a| a.work_offset)
                .unwrap_or_else(Vec3::zeros),
            names: Vec::new(),
            holes: records.then(Vec::new),
            refused: Vec::new(),
            tally: Tally::default(),
            expect,
        }
    }

    /// The shared name of cycle `id` among `names` (made and kept the first time).
    fn cycle_name(names: &mut Vec<(CycleId, Arc<str>)>, d: &Dialect, id: CycleId) -> Arc<str> {
        if let Some((_, name)) = names.iter().find(|(i, _)| *i == id) {
            return name.clone();
        }
        let name: Arc<str> = id.name(d).into();
        names.push((id, name.clone()));
        name
    }

    /// Where hole `h` is to be drilled; its correction is kept.
    pub(super) fn target(&mut self, h: &DrillPoint) -> Target {
        let (models, su, offset) = (self.models, self.su, self.offset);
        let refused = &mut self.refused;
        // The flags as text only for the records that show them; else whether any.
        let keep = self.holes.is_some();
        let mut flags = Vec::new();
        let mut flagged = false;
        let (to_side, to_prog) = self.factors[usize::from(h.units == Units::Inch)];
        let p = Vec3::new(h.x, h.y, h.z) * to_side;
        let (mut extrapolated, mut clamped) = (false, false);
        let (mut ds, mut dg) = (Vec3::zeros(), Vec3::zeros());
        let (mut wp_field, mut sd) = (Vec3::zeros(), Vec3::zeros());
        if let Some(w) = &models.workpiece {
            match w.parts(p) {
                Ok(c) => {
                    ds = c.ds;
                    dg = c.dg;
                    wp_field = c.field;
                    sd = c.sd;
                    for f in c.flags.iter() {
                        flagged = true;
                        if keep {
                            flags.push(f.to_string());
                        }
                        match f {
                            PointFlag::LatticeExtrapolated { .. }
                            | PointFlag::SupportsExtrapolated { .. } => extrapolated = true,
                            PointFlag::LatticeClamped { .. }
                            | PointFlag::SupportsClamped { .. } => clamped = true,
                        }
                    }
                }
                Err(e) => refused.push(format!("hole {} (line {}): {e}", h.index, h.line)),
            }
        }
        let t = p + ds + dg + wp_field;
        // The axis field's share of the axis compensation (the command is moved against
        // the predicted error).
        let mut axis_field = Vec3::zeros();
        let mut axis = Vec3::zeros();
        if let Some(a) = &models.axis {
            let m = t + offset;
            match a.command_for(m) {
                Ok((c, flag)) => {
                    axis = c - m;
                    let (af, asd) = a.field_at(&c);
                    axis_field = -af;
                    sd = sd.zip_map(&asd, |a, b| a.hypot(b));
                    let text = match flag {
                        Some(AxisFlag::Extrapolated { distance }) => {
                            extrapolated = true;
                            Some((distance, "extrapolated"))
                        }
                        Some(AxisFlag::Clamped { distance }) => {
                            clamped = true;
                            Some((distance, "clamped"))
                        }
                        None => None,
                    };
                    if let Some((distance, how)) = text {
                        flagged = true;
                        if keep {
                            flags.push(format!("{distance:.3} outside the tracker box, {how}"));
                        }
                    }
                }
                Err(e) => refused.push(format!("hole {} (line {}): [axis]: {e}", h.index, h.line)),
            }
        }
        let total = (ds + dg + wp_field + axis) * to_prog;
        if !(total.x.is_finite() && total.y.is_finite() && total.z.is_finite()) {
            refused.push(format!(
                "hole {} (line {}): the correction is not a finite number (the position is too far outside the measured region)",
                h.index, h.line
            ));
        }
        let target = Target::moved(h, v3(total));
        let dr = if h.cycle.keeps_approach() {
            h.r
        } else {
            target.r
        };
        let magnitude = total.norm();
        let sigma = sd.norm() * to_prog;
        if let Some(limit) = self.max_uncertainty {
            // Formatted only for a hole over the limit (a rare one).
            if let Some(f) = uncertainty_flag(sigma * to_side, limit, su) {
                flagged = true;
                if keep {
                    flags.push(f);
                }
            }
        }
        let corrected = [target.x, target.y, target.z, dr];
        let seen = Seen {
            to_side,
            magnitude,
            sigma,
            flagged,
            extrapolated,
            clamped,
        };
        self.tally.add(h, seen, self.max_correction);
        self.expect.push(&Expect::of(h, corrected), Some(v3(total)));
        if let Some(holes) = &mut self.holes {
            let cycle = Self::cycle_name(&mut self.names, self.d, h.cycle);
            holes.push(HoleCorrection {
                hole: h.clone(),
                cycle,
                ds: v3(ds * to_prog),
                dg: v3(dg * to_prog),
                axis: v3(axis * to_prog),
                total: v3(total),
                magnitude,
                corrected,
                flags,
                written: corrected,
                moved: false,
                extrapolated,
                clamped,
                field: v3(wp_field * to_prog),
                sd: v3(sd * to_prog),
                sigma,
                axis_field: v3(axis_field * to_prog),
            });
        }
        target
    }
}

fn v3(v: Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}
