//! Moves with axis words outside the cycles (G0/G1/G2/G3), the explicit hole they may
//! drill (every plunge at one XY until the tool moves in X/Y), and the rigid tap G33.1.

use super::state::{Emit, Interp, OpenHole};
use super::words::BlockWords;
use super::{inherit, Block, Closure, CycleId, DrillPoint, Motion, Position};
use crate::syntax::Diagnostic;

impl Interp<'_> {
    /// The tool leaves an open explicit plunge when it moves in X/Y (a plane move, a
    /// canned cycle, a drilling call), or when the hole's frame changes (machine
    /// coordinates, units, a reference-point return). `cycle_runs`: a canned cycle
    /// drills in this block; `eff`: the motion mode in force for it.
    #[inline]
    pub(super) fn leave_hole(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        cycle_runs: bool,
        eff: Motion,
        holes: &mut Vec<DrillPoint>,
    ) -> Option<Closure> {
        // No plunge is open in most blocks.
        self.st.open.as_ref()?;
        self.leave_open_hole(b, bw, cycle_runs, eff, holes)
    }

    /// [`Interp::leave_hole`] with a plunge open.
    fn leave_open_hole(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        cycle_runs: bool,
        eff: Motion,
        holes: &mut Vec<DrillPoint>,
    ) -> Option<Closure> {
        let has_xy = bw.axis[0].is_some() || bw.axis[1].is_some();
        let units_change = bw.new_units.is_some_and(|u| u != self.st.units);
        let leaves = has_xy
            || cycle_runs
            || (bw.machine_coords && bw.has_axis())
            || units_change
            || bw.z_home
            || bw.calls.call.is_some();
        let h = self.st.open.as_ref().filter(|_| leaves)?;
        let milling = has_xy
            && !cycle_runs
            && !bw.machine_coords
            && matches!(eff, Motion::Feed | Motion::Arc)
            && !h.out;
        if !milling && !h.out && (has_xy || cycle_runs) && !bw.machine_coords {
            // A rapid sideways from the bottom of a hole: `correct` refuses
            // to move such a hole (it would cut sideways from the moved hole).
            let line = h.line;
            self.diags.push(
                Diagnostic::warning(b.first.clone(), format!("the tool leaves the hole drilled at line {line} sideways at rapid, from below where its plunge started"))
                    .with_help("retract with G0 along Z first; `correct` refuses to move a hole left this way"),
            );
        }
        self.close_hole(holes, milling, has_xy || cycle_runs)
    }

    /// A move with axis words in G0/G1/G2/G3 (or in no motion mode) from `before`.
    /// Returns whether the block is a Z move inside the open explicit hole.
    pub(super) fn plane_move(&mut self, b: &Block<'_>, bw: &BlockWords, before: Position) -> bool {
        let mut target = self.st.pos;
        for a in 0..3 {
            if let Some(v) = b.value(bw.axis[a]) {
                if bw.machine_coords {
                    target[a] = None;
                } else if self.st.incremental {
                    // From an unknown start the axis stays unknown: an absolute move
                    // (`G91 G0 Z15` then `G90 G0 Z15.`) makes it known again, and a
                    // hole that needs it is refused where it stands.
                    target[a] = self.st.pos[a].map(|p| p + v);
                } else {
                    target[a] = Some(v);
                }
            }
        }
        let z_only = bw.axis[2].is_some() && bw.axis[0].is_none() && bw.axis[1].is_none();
        let mut in_hole = false;
        if z_only && !bw.machine_coords {
            self.unknown_plunge(b, bw, before, target);
            if let (Some(z0), Some(z1)) = (before[2], target[2]) {
                in_hole = self.plunge(b, before, z0, z1);
            }
        }
        self.st.pos = target;
        in_hole
    }

    /// Explicit drilling: a feed along Z alone, downwards, needs a known position to be
    /// seen as a hole. As the first move it is usually a rise to a safe height (a
    /// warning); later it is refused.
    fn unknown_plunge(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        before: Position,
        target: Position,
    ) {
        let feed = matches!(self.st.motion, Motion::Feed | Motion::Arc);
        let unknown = before.iter().any(|p| p.is_none()) || target[2].is_none();
        let down = match (before[2], target[2]) {
            (Some(a), Some(b)) => b < a,
            _ => true,
        };
        if !(feed && unknown && down) {
            return;
        }
        let r = b.word_range(bw.axis[2].unwrap_or(0));
        if before.iter().all(|p| p.is_none()) {
            // `G1 Z5. F300.` as the first move.
            self.diags.push(
                Diagnostic::warning(r, "a feed along Z before any position is known: if it drills, holecomp cannot see that hole".to_string())
                    .with_help("position X, Y and Z with absolute moves before the first feed"),
            );
        } else {
            self.err(r, "a feed along Z from an unknown position (after G28/G53 or an incremental move from an unknown start, or before X, Y and Z are given): holecomp cannot tell where or whether it drills a hole".to_string(), "position X, Y and Z with absolute moves (G90 G0 X.. Y.. Z..) before the plunge");
        }
    }

    /// A Z move from `z0` to `z1` at the current XY: a downward feed opens a hole (or
    /// deepens the open one); every Z move at that XY belongs to it until the tool moves
    /// in X/Y. Returns whether the move is inside the open hole.
    fn plunge(&mut self, b: &Block<'_>, before: Position, z0: f64, z1: f64) -> bool {
        let feed = matches!(self.st.motion, Motion::Feed | Motion::Arc);
        match &mut self.st.open {
            Some(h) => {
                if feed && z1 < z0 {
                    h.bottom = h.bottom.min(z1);
                    h.out = false;
                }
                // An upward rapid, or any move back up to where the plunge started,
                // takes the tool out of the material; the hole stays open (later plunges
                // at this XY still belong to it) until the tool moves in X/Y.
                if (!feed && z1 > z0) || z1 >= h.start {
                    h.out = true;
                }
                true
            }
            None if feed && z1 < z0 => {
                let (Some(x), Some(y)) = (before[0], before[1]) else {
                    return false;
                };
                self.st.open = Some(OpenHole {
                    xy: [x, y],
                    start: z0,
                    bottom: z1,
                    line: b.line,
                    block: b.start as u32,
                    units: self.st.units,
                    out: false,
                });
                true
            }
            None => false,
        }
    }

    /// `G33.1 Z.. K..` (word `wi`): a rigid tap to Z at the current XY, back to the start.
    pub(super) fn rigid_tap(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        wi: usize,
        holes: &mut Vec<DrillPoint>,
    ) {
        let at = b.word_range(wi);
        let axis = bw.tap_axis;
        if axis[0].is_some() || axis[1].is_some() {
            self.err(
                at,
                "G33.1 with X or Y: holecomp takes a rigid tap along Z at the current position"
                    .into(),
                "position with G0 X.. Y.. in the block before the G33.1",
            );
            return;
        }
        let (Some(x), Some(y), Some(z0), Some(v)) = (
            self.st.pos[0],
            self.st.pos[1],
            self.st.pos[2],
            b.value(axis[2]),
        ) else {
            self.err(
                at,
                "G33.1 needs Z and a known position (X, Y and Z given before it)".into(),
                "position with G0 X.. Y.. Z.. before the G33.1 and give its depth Z",
            );
            return;
        };
        let z1 = if self.st.incremental { z0 + v } else { v };
        if z1 >= z0 {
            self.err(
                at,
                "G33.1 does not go down: the tap ends at or above where it starts".into(),
                "check the sign of Z",
            );
            return;
        }
        let emit = Emit {
            start: b.start,
            line: b.line,
            cycle: CycleId::RigidTap,
            inherited: inherit::X | inherit::Y,
            repeat: 0,
        };
        self.emit(holes, emit, [x, y, z1, z0]);
        // The tool comes back to where it started.
        self.st.pos[2] = Some(z0);
    }
}
