//! Explicit drilling (a positioning move, then Z moves down and up): the Z moves of an
//! open hole are kept until the tool leaves it, then written moved by the hole's shift.

use super::*;

/// One Z move inside an open explicit hole, kept until the hole is known.
pub(super) struct HoleMove {
    pub(super) slot: Option<Slot>,
    pub(super) insert_at: usize,
    pub(super) incremental: bool,
    /// The original absolute Z after the move.
    pub(super) orig: Option<f64>,
    pub(super) spaced: bool,
    pub(super) lower: bool,
    pub(super) sib: Style,
    pub(super) range: Range<usize>,
}

/// The Z moves of the explicit hole the tool is in, and the corrected Z before them.
pub(super) struct OpenBuf {
    pub(super) start_c: Option<f64>,
    pub(super) moves: Vec<HoleMove>,
}

impl<F: FnMut(&DrillPoint) -> Target> Rewriter<'_, '_, F> {
    /// Moves the XY of the last positioning block to `xy` (explicit drilling and in-place
    /// drilling calls). Returns false when there is no such block.
    pub(super) fn reposition(&mut self, xy: [f64; 2], range: Range<usize>) -> bool {
        let (Some(cx), Some(cy)) = (self.cpos[0], self.cpos[1]) else {
            if self.diags.is_empty() {
                self.diags.push(
                    Diagnostic::error(range, "the corrected program's position before this hole is not known, so holecomp cannot move it".to_string())
                        .with_help("position with G0 X.. Y.. in the block before the plunge"),
                );
            }
            return false;
        };
        // Nothing is written here: the plunge drills where the tool is, which is right when
        // it is within half a unit of the target, the read-back's own test (e.g. a cycle
        // hole just written to the same target, rounded; in G91 the rounded increments
        // need not add up to the target written absolutely).
        let dec = self.dec();
        if resolution::within_half_unit(cx, xy[0], dec)
            && resolution::within_half_unit(cy, xy[1], dec)
        {
            // Already there; the positioning block (if any) is this hole's now.
            self.plane = None;
            return true;
        }
        let Some(pm) = self.plane.take() else {
            if !self.diags.is_empty() {
                // An earlier refusal (a refused plane move) explains this one.
                return false;
            }
            self.diags.push(if self.after_arc {
                Diagnostic::error(range, "this hole's position was reached by an arc, whose end point holecomp cannot move without changing its shape".to_string())
                    .with_help("position with G0 X.. Y.. after the arc, in the block before the plunge")
            } else {
                Diagnostic::error(range, "this hole's position was not reached by a positioning move that holecomp can correct".to_string())
                    .with_help("position with G0 X.. Y.. in the block before the plunge")
            });
            return false;
        };
        self.patches.remove(pm.patches.clone());
        // The positioning block is written in its own units (G20/G21 may stand between it
        // and the plunge): convert the target there and the written values back.
        let to_pm = self.units.factor_to(pm.units);
        let xy = [xy[0] * to_pm, xy[1] * to_pm];
        let here_units = std::mem::replace(&mut self.units, pm.units);
        let mut ins = self.writer(pm.spaced, pm.lower, Self::sibling(&pm.slots));
        for a in 0..3 {
            let slot = pm.slots[a].as_ref();
            let desired = if a < 2 { Some(xy[a]) } else { pm.orig_after[2] };
            let Some(desired) = desired else { continue };
            if a == 2 && slot.is_none() {
                continue;
            }
            let base = pm.before[a];
            let origin = match (pm.incremental, base) {
                (true, Some(b)) => b,
                (true, None) => continue,
                (false, _) => 0.0,
            };
            let implied = base.map(|b| b - origin);
            let w = self.put_from(LETTERS[a], slot, desired, origin, implied, &mut ins);
            if a < 2 {
                self.cpos[a] = Some(w / to_pm);
            }
        }
        self.units = here_units;
        self.flush(pm.insert_at, ins);
        // The positioning block now belongs to this hole: it stays claimed (`self.plane`
        // stays empty), so a later hole reached from it (a retract and a second plunge)
        // cannot move it again and silently drag this hole along; such a hole, if it must
        // move elsewhere, is refused as one without a positioning move of its own.
        true
    }

    /// Keeps a Z move of the open explicit hole until the hole is known.
    pub(super) fn hole_move(&mut self, v: &BlockView<'_>, ctx: &Ctx) {
        let m = HoleMove {
            slot: ctx.slots[2].clone(),
            insert_at: ctx.insert_at,
            incremental: v.incremental,
            orig: v.after[2],
            spaced: ctx.spaced,
            lower: ctx.lower,
            sib: Self::sibling(&ctx.slots),
            range: v.start..ctx.block_end,
        };
        let start_c = self.cpos[2];
        self.open
            .get_or_insert_with(|| OpenBuf {
                start_c,
                moves: Vec::new(),
            })
            .moves
            .push(m);
    }

    /// Writes the kept Z moves of a closed plunge, each to `goal(original Z)`, from the
    /// corrected Z before them. Returns the corrected Z the first move (the plunge)
    /// reaches.
    pub(super) fn replay(&mut self, buf: &OpenBuf, goal: impl Fn(f64) -> f64) -> Option<f64> {
        self.cpos[2] = buf.start_c;
        let mut first = None;
        for (i, m) in buf.moves.iter().enumerate() {
            let Some(orig) = m.orig else {
                self.cpos[2] = None;
                continue;
            };
            let mut ins = self.writer(m.spaced, m.lower, m.sib);
            let w = match (m.incremental, self.cpos[2]) {
                (true, None) => None,
                (inc, before) => {
                    let origin = if inc { before.unwrap_or(0.0) } else { 0.0 };
                    Some(self.put_from(b'Z', m.slot.as_ref(), goal(orig), origin, None, &mut ins))
                }
            };
            self.flush(m.insert_at, ins);
            self.cpos[2] = w;
            if i == 0 {
                first = w;
            }
        }
        first
    }

    /// The tool left an explicit plunge: a hole moves its positioning block and every Z
    /// move below the height its plunge started from by its shift; milling keeps every
    /// move as programmed.
    pub(super) fn close(&mut self, v: &BlockView<'_>, c: Closure) {
        let Some(buf) = self.open.take() else { return };
        let Some(h) = v
            .holes
            .first()
            .filter(|h| !c.milling && h.cycle == CycleId::Explicit)
        else {
            self.milling += 1;
            self.replay(&buf, |z| z);
            return;
        };
        let plunge = buf
            .moves
            .first()
            .map_or(v.start..v.start, |m| m.range.clone());
        let t = (self.target)(h);
        let tol = self.tol();
        let dz = t.z - h.z;
        let moved = !(self.same(t.x, h.x) && self.same(t.y, h.y) && self.same(t.z, h.z));
        if moved && c.sideways && !c.out {
            let range = v.start..block_end(v);
            self.diags.push(if v.cycle.is_some() {
                Diagnostic::error(range, "a canned cycle starts inside a corrected hole (below the height its plunge started from, with no rapid out of it): its first move would cut sideways".to_string())
                    .with_help("retract along Z with G0 before the cycle")
            } else {
                Diagnostic::error(range, "a rapid in the plane starts inside a corrected hole (below the height its plunge started from, with no rapid out of it): it would cut sideways from the moved hole".to_string())
                    .with_help("retract along Z with G0 before moving in X or Y")
            });
            return;
        }
        if !self.reposition([t.x, t.y], plunge.clone()) {
            return;
        }
        let r = h.r;
        let before = buf.start_c;
        let first = self.replay(&buf, |z| if z < r - tol { z + dz } else { z });
        // The plunge keeps its start (where the corrected program leaves the tool, which
        // an earlier corrected hole may have raised): it must still go down, or the hole
        // is gone from the corrected program.
        if let (Some(b), Some(w)) = (before, first) {
            if w >= b {
                self.diags.push(
                    Diagnostic::error(plunge, format!("the corrected plunge would not go down: the corrected program reaches it at Z{b} and its corrected first plunge ends at Z{w}, so this hole would not be drilled"))
                        .with_help("retract with G0 to a height above the hole before the plunge"),
                );
            }
        }
    }
}
