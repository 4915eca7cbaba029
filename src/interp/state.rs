//! The interpreter's state between blocks (the modal values, the open explicit hole, the
//! modal drilling call), the change of units, and the emission of holes.

use super::{inherit, Closure, CycleId, DrillPoint, Motion, Observer, Position, UnitsSource};
use crate::dialect::Dialect;
use crate::syntax::Diagnostic;
use crate::units::Units;
use std::ops::Range;

/// A drilling-cycle call (Sinumerik `CYCLE81(...)`) read from its argument list.
#[derive(Clone)]
pub(super) struct CallState {
    pub call: usize,
    pub args: Range<usize>,
    pub rfp: f64,
    pub sdis: f64,
    pub depth: f64,
}

/// The modal state of the machine between blocks.
pub(super) struct State {
    pub units: Units,
    pub incremental: bool,
    pub plane: usize,
    pub motion: Motion,
    pub pos: Position,
    pub cycle_z: Option<f64>,
    pub cycle_r: Option<f64>,
    pub initial_level: Option<f64>,
    pub retract_r: bool,
    pub repeat_default: u32,
    pub mcall: Option<CallState>,
    /// The explicit plunge the tool is in, until it moves in X/Y.
    pub open: Option<OpenHole>,
    /// The modal feed rate.
    pub feed: Option<f64>,
    /// `F0` was warned about since the last F word.
    pub f0_warned: bool,
    /// The distance mode (G91) the stored cycle Z and R were written in.
    pub cycle_data_inc: bool,
}

impl State {
    /// The state at the program start.
    fn new(d: &Dialect) -> State {
        State {
            units: d.initial_units,
            incremental: false,
            plane: 0,
            motion: Motion::None,
            pos: [None; 3],
            cycle_z: None,
            cycle_r: None,
            initial_level: None,
            retract_r: false,
            repeat_default: 1,
            mcall: None,
            open: None,
            feed: None,
            f0_warned: false,
            cycle_data_inc: false,
        }
    }

    /// Switches to units `u`: every known position and the cycle's absolute data are
    /// converted (stored increments are not, as the controls do).
    pub(super) fn set_units(&mut self, u: Units) {
        if u == self.units {
            return;
        }
        let f = self.units.factor_to(u);
        let conv = |v: &mut Option<f64>| {
            if let Some(x) = v {
                *x *= f;
            }
        };
        for p in self.pos.iter_mut() {
            conv(p);
        }
        conv(&mut self.initial_level);
        if !self.incremental {
            conv(&mut self.cycle_z);
            conv(&mut self.cycle_r);
        }
        self.units = u;
    }
}

/// An explicit hole being drilled: every plunge at one XY until the tool moves in X/Y.
#[derive(Clone, Debug)]
pub(super) struct OpenHole {
    pub xy: [f64; 2],
    /// Z where its first plunge started.
    pub start: f64,
    /// The deepest Z fed to so far.
    pub bottom: f64,
    pub line: u32,
    pub block: u32,
    pub units: Units,
    /// The tool is out of the material (upward rapid, or back at `start`).
    pub out: bool,
}

/// The interpreter: the dialect, the state, and what it found so far.
pub(super) struct Interp<'d> {
    pub d: &'d Dialect,
    pub st: State,
    pub diags: Vec<Diagnostic>,
    pub holes_emitted: usize,
    pub milling: usize,
    /// Holes past `Dialect::max_holes` (counted, not kept) and where the first was.
    pub over_limit: usize,
    pub over_at: Option<usize>,
    pub units_seen: bool,
    pub units_source: Option<UnitsSource>,
    pub ended: bool,
    pub seen_content: bool,
    /// Blocks of coordinates alone are sorted by `coordinates_only` (false only in the
    /// test that compares it with the general way).
    pub sort_fast: bool,
    /// The dialect takes X, Y, Z, R and N as they stand: all are address letters and
    /// none is the repeat word (`coordinates_only` then asks the word buffer's notes).
    pub plain_letters: bool,
    /// X, Y, Z, R and N all mean something on a canned-cycle block of the dialect
    /// (`check_cycle_words` finds nothing to say about a block of coordinates alone).
    pub plain_cycle_words: bool,
    /// The canned cycle a block of X and Y alone drills by [`Interp::cycle_lean`], as
    /// the state after the last block that was not such a block left it (`None`: the
    /// general way).
    pub lean: Option<LeanCycle>,
    /// [`Interp::lean`] is kept (false only in the test that compares it with the
    /// general way).
    pub lean_ways: bool,
    /// Blocks of X and Y alone in the lean cycle go by `Interp::lean_block` (the
    /// dialect allows it; false in the test that compares it with the other ways).
    pub lean_blocks: bool,
}

/// What every hole of a modal canned cycle shares while blocks of X and Y alone follow
/// each other: absolute (G90), in G17, no repeat count, the series under way, with its
/// Z and R stored and R above Z.
#[derive(Clone, Copy)]
pub(super) struct LeanCycle {
    pub code: crate::dialect::Code,
    /// The stored hole bottom, absolute.
    pub z: f64,
    /// The stored R plane, absolute.
    pub r: f64,
}

impl<'d> Interp<'d> {
    /// The interpreter at the start of a program.
    pub(super) fn new(d: &'d Dialect) -> Interp<'d> {
        Interp {
            d,
            st: State::new(d),
            diags: Vec::new(),
            holes_emitted: 0,
            milling: 0,
            over_limit: 0,
            over_at: None,
            units_seen: false,
            units_source: None,
            ended: false,
            seen_content: false,
            sort_fast: true,
            plain_letters: b"XYZRN"
                .iter()
                .all(|&l| d.letters[l as usize] && d.repeat_word != Some(l)),
            plain_cycle_words: b"XYZRN".iter().all(|&l| d.cycle_words[l as usize]),
            lean: None,
            lean_ways: true,
            lean_blocks: false,
        }
    }

    pub(super) fn err(&mut self, range: Range<usize>, msg: String, help: &str) {
        self.diags
            .push(Diagnostic::error(range, msg).with_help(help));
    }

    /// A hole drilled by the block at `start`, in the units in force; past
    /// `Dialect::max_holes` it is only counted. `p` is X, Y, Z (bottom) and R.
    #[inline]
    pub(super) fn emit(&mut self, holes: &mut Vec<DrillPoint>, at: Emit, p: [f64; 4]) {
        if self.holes_emitted >= self.d.max_holes {
            self.over_limit += 1;
            self.over_at.get_or_insert(at.start);
            return;
        }
        holes.push(DrillPoint {
            index: self.holes_emitted,
            line: at.line,
            block: at.start as u32,
            cycle: at.cycle,
            x: p[0],
            y: p[1],
            z: p[2],
            r: p[3],
            units: self.st.units,
            inherited: at.inherited,
            repeat: at.repeat,
        });
        self.holes_emitted += 1;
    }

    /// Ends the open explicit plunge, if any: a hole (pushed to `holes`) unless
    /// `milling`.
    pub(super) fn close_hole(
        &mut self,
        holes: &mut Vec<DrillPoint>,
        milling: bool,
        sideways: bool,
    ) -> Option<Closure> {
        let h = self.st.open.take()?;
        if milling {
            self.milling += 1;
        } else if self.holes_emitted >= self.d.max_holes {
            self.over_limit += 1;
            self.over_at.get_or_insert(h.block as usize);
        } else {
            holes.push(DrillPoint {
                index: self.holes_emitted,
                line: h.line,
                block: h.block,
                cycle: CycleId::Explicit,
                x: h.xy[0],
                y: h.xy[1],
                z: h.bottom,
                r: h.start,
                units: h.units,
                inherited: inherit::X | inherit::Y,
                repeat: 0,
            });
            self.holes_emitted += 1;
        }
        Some(Closure {
            milling,
            out: h.out,
            sideways,
        })
    }

    /// At the end of the program, the open explicit plunge is a hole: shown to `obs` in
    /// an empty block at `at`.
    pub(super) fn finish_hole(
        &mut self,
        src: &[u8],
        at: usize,
        line: u32,
        obs: &mut impl Observer,
    ) {
        let mut holes = Vec::new();
        let Some(closes) = self.close_hole(&mut holes, false, false) else {
            return;
        };
        obs.block(&super::BlockView {
            src,
            tokens: &[],
            words: &[],
            line,
            start: at,
            units: self.st.units,
            incremental: self.st.incremental,
            before: self.st.pos,
            after: self.st.pos,
            motion: None,
            cycle: None,
            holes: &holes,
            in_hole: false,
            closes: Some(closes),
            call: None,
        });
    }
}

/// Where and how a hole is drilled, besides its position.
#[derive(Clone, Copy)]
pub(super) struct Emit {
    /// Byte offset of the block.
    pub start: usize,
    /// 1-based line.
    pub line: u32,
    pub cycle: CycleId,
    /// [`inherit`] bits.
    pub inherited: u8,
    /// Which repeat of its block.
    pub repeat: u32,
}
