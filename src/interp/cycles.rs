//! ISO canned cycles (G81..G89 and their kin): the cycle's modal data, the checks of a
//! cycle block, and the holes of a cycle series with its K/L repeats.

use super::state::{Emit, Interp, LeanCycle};
use super::words::{BlockWords, NOT_PLAIN};
use super::{
    inherit, Block, BlockView, Buffers, CycleExec, CycleId, DrillPoint, Lossy, Motion, Observer,
    Word, MAX_REPEAT,
};
use crate::dialect::{Code, CodeName, IncrementalR, ModeSwitch};

/// The Z, R and repeat count a cycle block drills with, as written or inherited.
struct CycleData {
    z_raw: f64,
    r_raw: f64,
    /// [`inherit`] bits of Z and R.
    inherited: u8,
    repeat: u32,
}

impl Interp<'_> {
    /// A new motion mode `m`: leaving the cycles (or switching between cycle codes where
    /// the dialect does not keep their data) forgets the cycle's Z, R and initial level.
    pub(super) fn enter_motion(&mut self, m: Motion) {
        let was = self.st.motion;
        match m {
            Motion::Cycle(_) => {
                if !matches!(was, Motion::Cycle(_)) {
                    self.st.cycle_z = None;
                    self.st.cycle_r = None;
                    self.st.initial_level = None;
                } else if was != m && !self.d.keep_data_across_codes {
                    self.st.cycle_z = None;
                    self.st.cycle_r = None;
                }
            }
            _ => {
                self.st.cycle_z = None;
                self.st.cycle_r = None;
                self.st.initial_level = None;
            }
        }
        self.st.motion = m;
    }

    /// A cycle block: every word must mean something to the dialect there.
    #[inline]
    pub(super) fn check_cycle_words(&mut self, b: &Block<'_>) {
        let d = self.d;
        for w in b.words {
            if !d.cycle_words[w.letter as usize]
                && d.letters[w.letter as usize]
                && w.letter.is_ascii_alphabetic()
            {
                self.no_cycle_word(b, w);
            }
        }
    }

    /// The error of a word `w` that means nothing on a canned-cycle block.
    #[cold]
    fn no_cycle_word(&mut self, b: &Block<'_>, w: &Word) {
        let d = self.d;
        let r = b.tokens[w.tok].range();
        let help = match (w.letter, d.repeat_word) {
            (b'K' | b'L', Some(rw)) => format!("the repeat count of the {} dialect is `{}`{}", d.name, rw as char, if w.letter == b'L' { "; for a Haas control, whose repeat count is L, use --dialect haas" } else { "" }),
            _ => "remove it, or list the letter in `cycles.cycle_words` of a dialect file if the control gives it a meaning that does not move the hole".to_string(),
        };
        self.err(r.clone(), format!("`{}` has no meaning on a canned-cycle block in the {} dialect, so holecomp cannot tell what the control does with it", Lossy(&b.src[r]), d.name), &help);
    }

    /// Whether a block in cycle mode `code` that names the cycle or an axis is refused
    /// (G53 beside the cycle, the G18/G19 planes; with its error); else it drills.
    #[inline]
    pub(super) fn cycle_refused(&mut self, b: &Block<'_>, bw: &BlockWords, code: Code) -> bool {
        if !bw.machine_coords && self.st.plane == 0 {
            return false;
        }
        self.cycle_refusal(b, bw, code)
    }

    /// The refusal [`Interp::cycle_refused`] found: G53 beside the cycle, or G18/G19.
    #[cold]
    fn cycle_refusal(&mut self, b: &Block<'_>, bw: &BlockWords, code: Code) -> bool {
        if bw.machine_coords {
            self.err(
                b.first.clone(),
                "G53 cannot stand in a block with a canned cycle".into(),
                "move in machine coordinates in a block of its own",
            );
            true
        } else if self.st.plane != 0 {
            let at = bw.cycle_word.map_or(b.first.clone(), |wi| b.word_range(wi));
            self.err(
                at,
                format!(
                    "canned cycle {} in G18/G19: only the XY plane (G17) is supported",
                    CodeName(b'G', code)
                ),
                "drill in G17 with the tool along Z",
            );
            true
        } else {
            false
        }
    }

    /// A cycle word's value: as given on the block, else the cycle's modal value (its
    /// `bit` set in `inherited`), else an error (`missing`, `hint`) and `None`.
    /// `missing` is what the message says after the cycle's `name`.
    #[inline]
    fn given_or_modal(
        &mut self,
        b: &Block<'_>,
        given: Option<f64>,
        modal: Option<f64>,
        (bit, inherited): (u8, &mut u8),
        (name, missing): (CodeName, &str),
        hint: &str,
    ) -> Option<f64> {
        if given.is_some() {
            return given;
        }
        if modal.is_some() {
            *inherited |= bit;
            return modal;
        }
        self.missing(b, name, missing, hint);
        None
    }

    /// The error of a cycle word neither given nor modal (out of the way of the blocks
    /// that have it; the message is built only here).
    #[cold]
    fn missing(&mut self, b: &Block<'_>, name: CodeName, missing: &str, hint: &str) {
        self.err(b.range.clone(), format!("{name}: {missing}"), hint);
    }

    /// The Z, R and repeat count of a cycle block, or a refusal (`None`, with its error).
    fn cycle_data(&mut self, b: &Block<'_>, bw: &BlockWords, name: CodeName) -> Option<CycleData> {
        let mut inherited = 0;
        let z_raw = self.given_or_modal(
            b,
            b.value(bw.axis[2]),
            self.st.cycle_z,
            (inherit::Z, &mut inherited),
            (name, "the hole bottom Z is not given"),
            "give Z in the first block of the cycle",
        )?;
        let r_raw = self.given_or_modal(
            b,
            b.value(bw.r_word),
            self.st.cycle_r,
            (inherit::R, &mut inherited),
            (name, "the R plane is not given"),
            "give R in the first block of the cycle",
        )?;
        if inherited & (inherit::Z | inherit::R) != 0
            && self.st.cycle_data_inc != self.st.incremental
            && self.d.mode_switch == ModeSwitch::Refuse
        {
            self.err(
                b.range.clone(),
                format!(
                    "{name} in {} with the cycle's Z and R given in {}: {} controls differ on whether the stored values now count as increments",
                    if self.st.incremental { "G91" } else { "G90" },
                    if self.st.incremental { "G90" } else { "G91" },
                    self.d.name
                ),
                "restate Z and R in this block (or set `cycles.stored_values_on_mode_switch` in a dialect file for your control)",
            );
            return None;
        }
        let repeat = match bw.repeat_word {
            Some(wi) => {
                let v = b.value(Some(wi)).unwrap_or(1.0);
                if v < 0.0 || v.fract() != 0.0 || v > MAX_REPEAT {
                    self.err(
                        b.word_range(wi),
                        format!(
                            "repeat count `{}` is not a whole number from 0 to {MAX_REPEAT}, the most the controls accept",
                            Lossy(&b.src[b.word_range(wi)])
                        ),
                        "write the repeat count as a whole number, e.g. `K4`; split a longer pattern into several blocks",
                    );
                    return None;
                }
                v as u32
            }
            None => self.st.repeat_default,
        };
        Some(CycleData {
            z_raw,
            r_raw,
            inherited,
            repeat,
        })
    }

    /// Drills the holes of cycle `code` in this block and moves the tool to where the
    /// cycle leaves it.
    pub(super) fn cycle(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        code: Code,
        holes: &mut Vec<DrillPoint>,
    ) -> Option<CycleExec> {
        let name = CodeName(b'G', code);
        // The series starts here unless an earlier block of it drilled; a refused block
        // leaves no state behind.
        let series_start = self.st.initial_level.is_none();
        let initial_level = if series_start {
            self.st.pos[2]
        } else {
            self.st.initial_level
        };
        let CycleData {
            z_raw,
            r_raw,
            mut inherited,
            repeat,
        } = self.cycle_data(b, bw, name)?;
        let (r_abs, z_abs, base, step);
        let mut xy = [self.st.pos[0], self.st.pos[1]];
        if self.st.incremental {
            let from = match self.d.incremental_r {
                IncrementalR::BlockStart => self.st.pos[2],
                IncrementalR::InitialLevel => initial_level,
            };
            let Some(from) = from else {
                self.err(
                    b.range.clone(),
                    format!("{name} in G91 from an unknown Z: R is measured from it"),
                    "give an absolute Z (G90) before the cycle",
                );
                return None;
            };
            base = from;
            r_abs = from + r_raw;
            z_abs = r_abs + z_raw;
            step = [
                b.value(bw.axis[0]).unwrap_or(0.0),
                b.value(bw.axis[1]).unwrap_or(0.0),
            ];
        } else {
            base = 0.0;
            r_abs = r_raw;
            z_abs = z_raw;
            step = [0.0, 0.0];
            xy = [b.value(bw.axis[0]).or(xy[0]), b.value(bw.axis[1]).or(xy[1])];
        }
        if bw.axis[0].is_none() {
            inherited |= inherit::X;
        }
        if bw.axis[1].is_none() {
            inherited |= inherit::Y;
        }
        if r_abs < z_abs {
            self.err(
                b.range.clone(),
                format!("{name}: the R plane ({r_abs}) is below the hole bottom ({z_abs})"),
                "check the signs of R and Z",
            );
            return None;
        }
        let (Some(mut x), Some(mut y)) = (xy[0], xy[1]) else {
            self.err(
                b.range.clone(),
                format!("{name}: the hole position is unknown (no X/Y given so far)"),
                "give absolute X and Y before or in the cycle block",
            );
            return None;
        };
        for k in 0..repeat {
            x += step[0];
            y += step[1];
            let at = Emit {
                start: b.start,
                line: b.line,
                cycle: CycleId::G(code),
                inherited,
                repeat: k,
            };
            self.emit(holes, at, [x, y, z_abs, r_abs]);
        }
        let clear = self.clearance(r_abs, initial_level);
        if repeat > 0 {
            self.st.pos = [Some(x), Some(y), clear];
        }
        self.st.initial_level = initial_level;
        self.st.cycle_z = Some(z_raw);
        self.st.cycle_r = Some(r_raw);
        if inherited & (inherit::Z | inherit::R) != inherit::Z | inherit::R {
            self.st.cycle_data_inc = self.st.incremental;
        }
        Some(CycleExec {
            code,
            series_start,
            r: r_abs,
            z: z_abs,
            r_base: base,
            repeat,
            retract_r: self.st.retract_r,
            step,
        })
    }

    /// Where the tool is in Z after a cycle's holes with R plane `r`: the R plane (G99),
    /// else the level it returns to (G98): the block's start level or the series'
    /// initial level, as the dialect says, never below R.
    #[inline]
    fn clearance(&self, r: f64, initial_level: Option<f64>) -> Option<f64> {
        if self.st.retract_r {
            Some(r)
        } else {
            let old = self.st.pos[2].map(|z| z.max(r));
            match self.d.incremental_r {
                IncrementalR::BlockStart => old,
                IncrementalR::InitialLevel => initial_level.map(|z| z.max(r)).or(old),
            }
        }
    }

    /// The lean cycle the state is in now, for the blocks of X and Y alone that follow
    /// (see [`Interp::cycle_lean`]): taken after every block that did not go that way.
    pub(super) fn lean_cycle(&self) -> Option<LeanCycle> {
        let st = &self.st;
        let Motion::Cycle(code) = st.motion else {
            return None;
        };
        if !self.lean_ways
            || st.incremental
            || st.plane != 0
            || st.repeat_default != 1
            || st.initial_level.is_none()
            || (st.cycle_data_inc != st.incremental && self.d.mode_switch == ModeSwitch::Refuse)
        {
            return None;
        }
        let (Some(z), Some(r)) = (st.cycle_z, st.cycle_r) else {
            return None;
        };
        // Refused by the general way, with its error.
        if r < z {
            return None;
        }
        Some(LeanCycle { code, z, r })
    }

    /// [`Interp::cycle`] for a block of coordinates alone, in the lean cycle `l` (the
    /// state [`Interp::lean_cycle`] found): the hole at the block's X and Y (`xy`, the
    /// values of its X and Y words, `None` where the block has none) with its Z and R
    /// (`zr`, likewise) or the stored ones, as the general way drills it; the block is
    /// at `start` on `line`. A Z or R given is stored as the cycle's (the caller takes
    /// the lean cycle again). `None` (nothing changed) where X or Y is still unknown or
    /// R is below Z: the general way says so.
    #[inline(always)]
    pub(super) fn cycle_lean(
        &mut self,
        (start, line): (usize, u32),
        xy: [Option<f64>; 2],
        zr: [Option<f64>; 2],
        l: LeanCycle,
        holes: &mut Vec<DrillPoint>,
    ) -> Option<CycleExec> {
        let pos = self.st.pos;
        let (Some(x), Some(y)) = (xy[0].or(pos[0]), xy[1].or(pos[1])) else {
            return None;
        };
        let (z, r) = (zr[0].unwrap_or(l.z), zr[1].unwrap_or(l.r));
        if r < z {
            return None;
        }
        // The general way adds the (zero) step of the repeat: `-0.` becomes `0.` there.
        let (x, y) = (x + 0.0, y + 0.0);
        let mut inherited = 0;
        if zr[0].is_none() {
            inherited |= inherit::Z;
        }
        if zr[1].is_none() {
            inherited |= inherit::R;
        }
        if xy[0].is_none() {
            inherited |= inherit::X;
        }
        if xy[1].is_none() {
            inherited |= inherit::Y;
        }
        let at = Emit {
            start,
            line,
            cycle: CycleId::G(l.code),
            inherited,
            repeat: 0,
        };
        self.emit(holes, at, [x, y, z, r]);
        let clear = self.clearance(r, self.st.initial_level);
        self.st.pos = [Some(x), Some(y), clear];
        if zr[0].is_some() || zr[1].is_some() {
            self.st.cycle_z = Some(z);
            self.st.cycle_r = Some(r);
            self.st.cycle_data_inc = self.st.incremental;
        }
        Some(CycleExec {
            code: l.code,
            series_start: false,
            r,
            z,
            r_base: 0.0,
            repeat: 1,
            retract_r: self.st.retract_r,
            step: [0.0, 0.0],
        })
    }
}

impl Interp<'_> {
    /// The usual block of a cycle series, whole: X and/or Y alone (literal, with a
    /// point or zero; block numbers beside them) in the lean cycle ([`Interp::lean`]),
    /// no plunge open and no warning due, in a dialect that takes X, Y, Z, R and N as
    /// they stand, all as cycle words, and has no drilling calls. Drilled by
    /// [`Interp::cycle_lean`] and shown to `obs` as [`Interp::block`] shows it, without
    /// sorting the words into a [`BlockWords`] or going through the checks and steps
    /// such a block passes untouched. `false` (nothing changed) for any other block,
    /// which goes the general way.
    #[inline(always)]
    pub(super) fn lean_block<O: Observer>(
        &mut self,
        src: &[u8],
        start: usize,
        line: u32,
        buf: &mut Buffers,
        obs: &mut O,
    ) -> bool {
        let Some(l) = self.lean else {
            return false;
        };
        let w = &buf.words;
        let at = w.at;
        if !w.plain
            || (at[2] | at[3]) != 0
            || (at[0] | at[1]) == 0
            || buf.kinds.any(NOT_PLAIN)
            || self.st.open.is_some()
            || self.move_warning_due(true, true) != (false, false)
        {
            return false;
        }
        let value = |k: usize| (at[k] != 0).then_some(w.val[k]);
        let before = self.st.pos;
        let xy = [value(0), value(1)];
        let Some(cycle) = self.cycle_lean((start, line), xy, [None; 2], l, &mut buf.holes) else {
            return false;
        };
        self.seen_content = true;
        if O::HOLES_ALONE {
            obs.holes(&buf.holes);
            return true;
        }
        obs.block(&BlockView {
            src,
            tokens: &buf.tokens,
            words: &buf.words.list,
            line,
            start,
            units: self.st.units,
            incremental: self.st.incremental,
            before,
            after: self.st.pos,
            motion: Some(self.st.motion),
            cycle: Some(cycle),
            holes: &buf.holes,
            in_hole: false,
            closes: None,
            call: self.modal_call(),
        });
        true
    }
}
