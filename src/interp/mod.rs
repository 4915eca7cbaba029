//! The interpreter: a modal state machine that walks the blocks of a program and yields
//! every drill point with the absolute position it drills, in program units.
//!
//! It streams: each block is lexed into a reusable buffer, interpreted, and shown to an
//! [`Observer`] together with the state before and after it, so the same walk serves the
//! hole listing, the checker and the rewriter. Anything that makes a hole position
//! unknowable or ambiguous is refused with a diagnostic; refusing is a feature.

mod calls;
mod cycles;
mod motion;
mod state;
mod words;

use crate::dialect::{code_name, Code, CodeName, Dialect};
use crate::syntax::{lex_line_words, lex_plain_words, Diagnostic, Kinds, Number, Token, TokenKind};
use crate::units::Units;
use serde::Serialize;
use state::Interp;
use std::ops::Range;
use words::{BlockWords, WordBuf};

/// How a hole is drilled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CycleId {
    /// An ISO canned cycle (`G81`), as its [`Code`].
    G(Code),
    /// A drilling-cycle call (`CYCLE81`), as its index in [`Dialect::calls`].
    Call(usize),
    /// A feed along the tool axis alone, without a cycle.
    Explicit,
    /// A rigid tap along Z at the current XY (LinuxCNC `G33.1`): the tool returns to
    /// where it started.
    RigidTap,
}

impl CycleId {
    /// The name users know it by (`G81`, `CYCLE81`, `explicit`).
    pub fn name(&self, d: &Dialect) -> String {
        match self {
            CycleId::G(c) => code_name(b'G', *c),
            CycleId::Call(i) => d
                .calls
                .get(*i)
                .map_or("CYCLE?".to_string(), |c| c.name.clone()),
            CycleId::Explicit => "explicit".to_string(),
            CycleId::RigidTap => "G33.1".to_string(),
        }
    }

    /// The hole starts where the tool happens to be (no R plane): a correction moves
    /// its bottom, not where its feed starts.
    pub fn keeps_approach(&self) -> bool {
        matches!(self, CycleId::Explicit | CycleId::RigidTap)
    }
}

/// Bits of [`DrillPoint::inherited`].
pub(crate) mod inherit {
    /// X came from the modal state.
    pub(crate) const X: u8 = 1;
    /// Y came from the modal state.
    pub(crate) const Y: u8 = 2;
    /// Z came from the modal state.
    pub(crate) const Z: u8 = 4;
    /// R came from the modal state.
    pub(crate) const R: u8 = 8;
}

/// One drilling operation.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DrillPoint {
    /// 0-based, in program order.
    pub index: usize,
    /// 1-based line of the block that drills.
    pub line: u32,
    /// Byte offset of that block.
    #[serde(skip)]
    pub block: u32,
    /// The cycle.
    #[serde(skip)]
    pub cycle: CycleId,
    /// Absolute X of the hole, program units.
    pub x: f64,
    /// Absolute Y of the hole, program units.
    pub y: f64,
    /// Absolute Z of the hole bottom, program units.
    pub z: f64,
    /// Absolute Z where the drilling feed starts (the R plane), program units.
    pub r: f64,
    /// Program units in force at the hole.
    pub units: Units,
    /// Which values were inherited modally (bits X = 1, Y = 2, Z = 4, R = 8).
    pub inherited: u8,
    /// Which repeat of its block (0 for the first; K/L repeats count up).
    pub repeat: u32,
}

/// An address word of a block.
#[derive(Clone, Debug, PartialEq)]
pub struct Word {
    /// Upper-case letter (`@` and `^` for LinuxCNC polar words).
    pub letter: u8,
    /// Index of its token in [`BlockView::tokens`].
    pub tok: usize,
    /// Its value, when it is a literal number.
    pub num: Option<Number>,
}

/// The motion modes of the interpreter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// G0.
    Rapid,
    /// G1.
    Feed,
    /// G2/G3.
    Arc,
    /// A canned cycle.
    Cycle(Code),
    /// No motion mode (after G80).
    None,
}

/// What a canned-cycle block did, for the rewriter.
#[derive(Clone, Debug, PartialEq)]
pub struct CycleExec {
    /// The cycle's code.
    pub code: Code,
    /// First block of a cycle series (the mode was entered here).
    pub series_start: bool,
    /// Absolute R plane.
    pub r: f64,
    /// Absolute hole bottom.
    pub z: f64,
    /// Incremental mode: R was measured from this Z.
    pub r_base: f64,
    /// The repeat count.
    pub repeat: u32,
    /// G99 in force: the tool returns to the R plane (else to the initial level).
    pub retract_r: bool,
    /// X and Y increment per repeat (incremental mode), else zero.
    pub step: [f64; 2],
}

/// Source bytes shown in a message; converted only when a message is written, so the
/// hot path allocates nothing for words that are fine.
#[derive(Clone, Copy)]
struct Lossy<'a>(&'a [u8]);

impl std::fmt::Display for Lossy<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&String::from_utf8_lossy(self.0))
    }
}

/// A position: each axis known or not.
pub type Position = [Option<f64>; 3];

/// One interpreted block, as shown to an [`Observer`].
pub struct BlockView<'a> {
    /// The whole source.
    pub src: &'a [u8],
    /// The block's tokens (offsets into `src`), newline included.
    pub tokens: &'a [Token],
    /// Its address words.
    pub words: &'a [Word],
    /// 1-based line number.
    pub line: u32,
    /// Byte offset of the block.
    pub start: usize,
    /// Units in force.
    pub units: Units,
    /// G91 in force.
    pub incremental: bool,
    /// Position before the block.
    pub before: Position,
    /// Position after the block.
    pub after: Position,
    /// The motion this block executed: `Some(Rapid|Feed|Arc)` for a move with axis words,
    /// `Some(Cycle)` for a cycle that drilled, `None` for no motion.
    pub motion: Option<Motion>,
    /// The cycle details when a canned cycle ran.
    pub cycle: Option<CycleExec>,
    /// Holes drilled by this block.
    pub holes: &'a [DrillPoint],
    /// This block is a move along Z alone inside the open explicit hole (its first plunge
    /// included): the hole is known, with its bottom, only when the tool leaves it.
    pub in_hole: bool,
    /// This block (or the end of the program) closes the explicit plunge that was open,
    /// before its own motion: when it was a hole, `holes[0]` is that hole.
    pub closes: Option<Closure>,
    /// The Sinumerik call in force or in this block, with its argument token index.
    pub call: Option<CallView>,
}

/// The drilling-cycle call that drilled a hole in this block.
#[derive(Clone, Debug, PartialEq)]
pub struct CallView {
    /// Index in [`Dialect::calls`].
    pub call: usize,
    /// Byte range of the `(...)` argument list in the source.
    pub args: std::ops::Range<usize>,
    /// The call is in this very block (not modal from an earlier MCALL).
    pub here: bool,
}

/// How an explicit plunge ended (see [`BlockView::closes`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Closure {
    /// The plunge was left by a feed in the plane: milling, not a hole.
    pub milling: bool,
    /// The tool was out of it (an upward rapid, or back at the height the plunge
    /// started from) when it left.
    pub out: bool,
    /// The tool left by a move in the plane (a plane move or a canned cycle, whose first
    /// move is a rapid in the plane), not along Z or at the end of the program.
    pub sideways: bool,
}

/// Sees every block the interpreter executes.
pub trait Observer {
    /// Whether the observer reads [`BlockView::tokens`] (and [`Word::tok`]). One that
    /// does not (a checker that needs only the [`Outcome`]) lets the interpreter skip
    /// storing the tokens of the usual block (literal coordinates alone): that block's
    /// view then has no tokens, and its words the token index `usize::MAX`.
    const TOKENS: bool = true;

    /// Whether the observer reads nothing of the usual block (literal coordinates alone
    /// in a cycle series) but its holes. One that does (a listing) is handed them with
    /// [`Observer::holes`] instead of the block's whole view; one that does not never
    /// gets that call.
    const HOLES_ALONE: bool = false;

    /// Called once per block, in program order, until the program ends.
    fn block(&mut self, view: &BlockView<'_>);

    /// The holes of a usual block, in place of [`Observer::block`], for an observer with
    /// [`Observer::HOLES_ALONE`]. It must implement this: the default does nothing.
    fn holes(&mut self, holes: &[DrillPoint]) {
        let _ = holes;
    }
}

/// Collects the holes of a program.
#[derive(Default)]
pub(crate) struct HoleCollector {
    /// The holes, in program order.
    pub holes: Vec<DrillPoint>,
}

impl Observer for HoleCollector {
    // Reads the holes alone.
    const TOKENS: bool = false;
    const HOLES_ALONE: bool = true;

    fn block(&mut self, view: &BlockView<'_>) {
        self.holes(view.holes);
    }

    fn holes(&mut self, holes: &[DrillPoint]) {
        self.holes.extend_from_slice(holes);
    }
}

/// Where the units of a program come from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnitsSource {
    /// A units word (G20/G21, G70/G71) stands before the first move (or nothing moves).
    #[default]
    Program,
    /// No units word before the first move; the user stated them (`--units`).
    Stated,
    /// No units word before the first move: the dialect's default was assumed (a warning).
    Assumed,
}

impl UnitsSource {
    /// In words, for reports: `"mm (G21 in the program)"`.
    pub fn describe(&self, units: Units) -> String {
        match self {
            UnitsSource::Program => format!("{units} (set by the program)"),
            UnitsSource::Stated => format!("{units} (stated with --units; the program has no units word before its first move)"),
            UnitsSource::Assumed => format!("{units} (ASSUMED: the program has no units word before its first move)"),
        }
    }
}

/// What a run found besides the holes.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// Errors and warnings, in source order.
    pub diagnostics: Vec<Diagnostic>,
    /// Number of holes.
    pub holes: usize,
    /// Plunges left by a feed in the plane (milling, not holes): `correct` leaves them
    /// as they are.
    pub milling: usize,
    /// Number of blocks read.
    pub blocks: usize,
    /// Where the program's units came from.
    pub units_source: UnitsSource,
    /// Byte offset where interpretation stopped (M2/M30 or the closing `%`), if it did.
    pub ended_at: Option<usize>,
}

impl Outcome {
    /// Whether any diagnostic is an error.
    pub fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == crate::syntax::Severity::Error)
    }
}

/// Interprets `src` and collects its holes.
pub fn holes(src: &[u8], dialect: &Dialect) -> (Vec<DrillPoint>, Outcome) {
    let mut c = HoleCollector::default();
    let out = run(src, dialect, &mut c);
    (c.holes, out)
}

/// The largest repeat count (Fanuc K, LinuxCNC and Haas L) a control accepts.
pub(crate) const MAX_REPEAT: f64 = 9999.0;

/// The block being interpreted, as every part of the interpreter sees it.
struct Block<'a> {
    /// The whole source.
    src: &'a [u8],
    /// Byte offset of the block.
    start: usize,
    /// 1-based line number.
    line: u32,
    /// The block's tokens, newline included.
    tokens: &'a [Token],
    /// Its address words, checked.
    words: &'a [Word],
    /// Byte range of its first significant token (where block-wide messages point).
    first: Range<usize>,
    /// Byte range of the whole block, line end included.
    range: Range<usize>,
}

impl Block<'_> {
    /// The byte range of word `wi`. A block lexed without its tokens
    /// ([`Observer::TOKENS`]) holds only words whose number follows the letter, so the
    /// word is the letter and its number.
    fn word_range(&self, wi: usize) -> Range<usize> {
        let w = &self.words[wi];
        match (self.tokens.get(w.tok), w.num) {
            (Some(t), _) => t.range(),
            (None, Some(n)) => n.range().start - 1..n.range().end,
            (None, None) => self.first.clone(),
        }
    }

    /// The literal value of word `wi`, if there is one.
    fn value(&self, wi: Option<usize>) -> Option<f64> {
        wi.and_then(|i| self.words[i].num.map(|n| n.value))
    }

    /// The literal values of the X and Y words that move in `bw`.
    fn xy(&self, bw: &BlockWords) -> [Option<f64>; 2] {
        [self.value(bw.axis[0]), self.value(bw.axis[1])]
    }
}

/// The buffers one block is interpreted in, reused from block to block.
#[derive(Default)]
struct Buffers {
    tokens: Vec<Token>,
    lex_diags: Vec<Diagnostic>,
    /// The block's words, as the lexer found them (then checked).
    words: WordBuf,
    /// The kinds of the block's tokens.
    kinds: Kinds,
    holes: Vec<DrillPoint>,
}

/// Walks the whole program, showing each block to `obs`. Never panics on any input.
pub fn run(src: &[u8], dialect: &Dialect, obs: &mut impl Observer) -> Outcome {
    run_with(src, dialect, obs, Ways::FAST)
}

/// Which shortcuts a run takes: all of them, but in the test that compares each with the
/// general way.
#[derive(Clone, Copy)]
struct Ways {
    /// Blocks of coordinates alone are sorted by `coordinates_only`.
    coordinates: bool,
    /// `coordinates_only` takes the word buffer's notes, and `check_cycle_words` is
    /// skipped for such a block, where the dialect allows (else each word is asked).
    notes: bool,
    /// Blocks of X and Y alone in a canned cycle drill by `Interp::cycle_lean`.
    lean: bool,
    /// The usual such block goes by `Interp::lean_block`, where the dialect allows.
    lean_blocks: bool,
}

impl Ways {
    const FAST: Ways = Ways {
        coordinates: true,
        notes: true,
        lean: true,
        lean_blocks: true,
    };
}

/// [`run`], taking the shortcuts `ways` allows.
fn run_with<O: Observer>(src: &[u8], dialect: &Dialect, obs: &mut O, ways: Ways) -> Outcome {
    let mut it = Interp::new(dialect);
    it.sort_fast = ways.coordinates;
    it.plain_letters &= ways.notes;
    it.plain_cycle_words &= ways.notes;
    it.lean_ways = ways.lean;
    it.lean_blocks = ways.lean_blocks
        && ways.lean
        && it.sort_fast
        && it.plain_letters
        && it.plain_cycle_words
        && dialect.calls.is_empty();
    let mut buf = Buffers {
        tokens: Vec::with_capacity(32),
        words: WordBuf {
            list: Vec::with_capacity(16),
            ..WordBuf::default()
        },
        holes: Vec::with_capacity(4),
        lex_diags: Vec::new(),
        kinds: Kinds::default(),
    };
    // An observer that reads no tokens gets none for the blocks of literal coordinates
    // alone that need none either: such a block (the buffer's notes say so) passes every
    // check the words could fail, where the dialect takes those letters as they stand.
    let tokenless = !O::TOKENS && it.sort_fast && it.plain_letters && it.plain_cycle_words;
    let mut pos = 0;
    let mut line = 0u32;
    let mut outcome = Outcome::default();
    while pos < src.len() {
        line += 1;
        buf.tokens.clear();
        buf.lex_diags.clear();
        buf.words.clear();
        let start = pos;
        let plain = if tokenless {
            lex_plain_words(src, pos, &dialect.lex, &mut buf.words).filter(|_| buf.words.plain)
        } else {
            None
        };
        (pos, buf.kinds) = match plain {
            Some(lexed) => lexed,
            None => {
                if tokenless {
                    buf.words.clear();
                }
                lex_line_words(
                    src,
                    pos,
                    &dialect.lex,
                    &mut buf.tokens,
                    &mut buf.lex_diags,
                    &mut buf.words,
                )
            }
        };
        outcome.blocks += 1;
        if it.ended {
            continue;
        }
        if !buf.lex_diags.is_empty() {
            it.diags.append(&mut buf.lex_diags);
        }
        buf.holes.clear();
        it.block(src, start..pos, line, &mut buf, obs);
        if it.ended && outcome.ended_at.is_none() {
            outcome.ended_at = Some(pos);
            it.finish_hole(src, pos, line, obs);
        }
    }
    if !it.ended {
        it.finish_hole(src, src.len(), line, obs);
    }
    if src.iter().all(|b| b.is_ascii_whitespace()) {
        it.diags.push(
            Diagnostic::error(0..src.len(), "the program is empty".to_string())
                .with_help("check that the file was transferred completely"),
        );
    }
    if let Some(at) = it.over_at {
        let total = it.holes_emitted + it.over_limit;
        it.diags.push(
            Diagnostic::error(at..at, format!("the program drills {total} holes, more than the limit of {} (the hole at this block is the first over it)", dialect.max_holes))
                .with_help("check the repeat counts (K/L); if the program really drills that many, raise the limit with --max-holes"),
        );
    }
    it.diags.sort_by_key(|d| d.range.start);
    outcome.diagnostics = it.diags;
    outcome.units_source = it.units_source.unwrap_or(if dialect.units_stated {
        UnitsSource::Stated
    } else {
        UnitsSource::Program
    });
    outcome.holes = it.holes_emitted;
    outcome.milling = it.milling;
    outcome
}

impl Interp<'_> {
    /// Interprets one lexed block (in `buf`) and shows it to `obs`. Inlined into the
    /// loop of [`run_with`], its only caller (measured 5 % faster on the 1,000,000-hole
    /// program: no call, and the buffers stay where the loop keeps them).
    #[inline(always)]
    /// `range`: the block's bytes, line end included.
    fn block(
        &mut self,
        src: &[u8],
        range: Range<usize>,
        line: u32,
        buf: &mut Buffers,
        obs: &mut impl Observer,
    ) {
        let start = range.start;
        if !buf.kinds.significant() {
            return;
        }
        if self.lean_blocks && self.lean_block(src, start, line, buf, obs) {
            return;
        }
        let tokens = &buf.tokens[..];
        let (first, block_delete) = if tokens.is_empty() {
            // Lexed without its tokens (see `run_with`): literal coordinates alone, each
            // number right after its letter. Block-wide messages point at the first word.
            let Some(n) = buf.words.list.first().and_then(|w| w.num) else {
                return;
            };
            (n.range().start - 1..n.range().end, false)
        } else {
            let significant = tokens.iter().position(|t| {
                !matches!(
                    t.kind,
                    TokenKind::Space | TokenKind::Newline | TokenKind::Comment
                )
            });
            let Some(first) = significant else {
                return;
            };
            if tokens[first].kind == TokenKind::Percent {
                self.percent(src, tokens[first].range());
                return;
            }
            (
                tokens[first].range(),
                tokens[first].kind == TokenKind::BlockDelete,
            )
        };
        // The usual block (coordinates alone) is sorted without the general checks.
        let mut bw = BlockWords::default();
        let plain = self.coordinates_only(buf.kinds, &buf.words, &mut bw);
        // A block of coordinates alone drills in the lean cycle, if the state is in
        // one; after any other block (and one giving Z or R) the state is asked again.
        let lean = self.lean.filter(|_| plain);
        let mut leaned = false;
        if !plain {
            self.lean = None;
            let assignment = buf.kinds.has(TokenKind::Assign);
            // The lexer put each word with its value in `buf.words` already.
            let calls = self.gather(src, tokens, buf.kinds, &buf.words.list, assignment);
            if assignment {
                // `#1=5`, `R1=3`: a parameter assignment moves nothing. Parametric
                // words that would use it are refused where they stand.
                return;
            }
            bw = self.sort_words(src, tokens, &mut buf.words.list, calls);
        }
        let b = Block {
            src,
            start,
            line,
            tokens,
            words: &buf.words.list,
            first,
            range: start..tokens.last().map_or(range.end, |t| t.end as usize),
        };
        let holes = &mut buf.holes;

        let eff = bw.new_motion.unwrap_or(self.st.motion);
        let cycle_runs = matches!(eff, Motion::Cycle(_)) && (bw.has_cycle_code() || bw.has_axis());
        // Coordinates alone pass where the dialect's cycle blocks take all their letters.
        if cycle_runs && !(plain && self.plain_cycle_words) {
            self.check_cycle_words(&b);
        }
        let closes = self.leave_hole(&b, &bw, cycle_runs, eff, holes);
        if let Some(u) = bw.new_units {
            self.st.set_units(u);
        }
        let before = self.st.pos;
        if let Some(m) = bw.new_motion {
            self.enter_motion(m);
        }
        let mut motion_done = None;
        let mut cycle_exec = None;
        let mut in_hole = false;
        if let Motion::Cycle(code) = self.st.motion {
            if bw.has_cycle_code() || bw.has_axis() {
                let zr = [b.value(bw.axis[2]), b.value(bw.r_word)];
                cycle_exec =
                    lean.and_then(|l| self.cycle_lean((start, line), b.xy(&bw), zr, l, holes));
                // A new Z or R: the lean cycle is taken again after the block.
                leaned = cycle_exec.is_some() && zr == [None; 2];
                if cycle_exec.is_none() {
                    cycle_exec = if self.cycle_refused(&b, &bw, code) {
                        None
                    } else {
                        self.cycle(&b, &bw, code, holes)
                    };
                }
                if cycle_exec.is_some() {
                    motion_done = Some(self.st.motion);
                }
            }
        } else if bw.has_axis() {
            in_hole = self.plane_move(&b, &bw, before);
            motion_done = Some(self.st.motion);
        }
        if bw.z_home {
            // Up to the reference point: above the part, at a height holecomp cannot see.
            self.st.pos[2] = None;
        }
        if let Some(wi) = bw.rigid_tap {
            self.rigid_tap(&b, &bw, wi, holes);
            if !holes.is_empty() {
                motion_done = Some(Motion::Feed);
            }
        }
        self.warn_after_move(&b, &bw, motion_done, cycle_exec.is_some());

        // Sinumerik drilling calls: modal (MCALL) after every move, or once in place.
        if !self.d.calls.is_empty() {
            self.calls(&b, &bw, motion_done.is_some() && bw.has_axis(), holes);
        }
        if block_delete && !holes.is_empty() {
            self.diags.push(
                Diagnostic::warning(
                    b.first.clone(),
                    "hole on a block-delete line: it is drilled only when block delete is off"
                        .to_string(),
                )
                .with_help("holecomp corrects it as if block delete were off"),
            );
        }

        // The call that drills here: one written in this block, else the modal one.
        let call_view = match bw.calls.call {
            Some((ci, ai)) => Some(CallView {
                call: ci,
                args: tokens[ai].range(),
                here: true,
            }),
            None => self.modal_call(),
        };
        obs.block(&BlockView {
            src,
            tokens,
            words: b.words,
            line,
            start,
            units: self.st.units,
            incremental: self.st.incremental,
            before,
            after: self.st.pos,
            motion: motion_done,
            cycle: cycle_exec,
            holes,
            in_hole,
            closes,
            call: call_view,
        });
        if bw.end_after {
            self.ended = true;
        }
        if !leaned {
            self.lean = self.lean_cycle();
        }
    }

    /// The Sinumerik call in force from an earlier `MCALL`, as a block's view shows it.
    fn modal_call(&self) -> Option<CallView> {
        self.st.mcall.as_ref().map(|c| CallView {
            call: c.call,
            args: c.args.clone(),
            here: false,
        })
    }

    /// A block whose first token is `%` (at `r`). Only `%` alone (plus spaces) is the
    /// tape delimiter; a Sinumerik file header (`%_N_NAME_MPF`) names the program.
    /// Anything else is not a delimiter, and ending the program there would drop every
    /// hole after it.
    fn percent(&mut self, src: &[u8], r: Range<usize>) {
        let text = &src[r.start + 1..r.end];
        let lead = text
            .iter()
            .take_while(|b| matches!(b, b' ' | b'\t'))
            .count();
        let rest = &text[lead..];
        let trimmed = rest
            .iter()
            .rposition(|b| !matches!(b, b' ' | b'\t' | b'\r' | b'\n'))
            .map_or(0, |i| i + 1);
        if trimmed > 0 && !rest.starts_with(b"_N_") {
            let at = r.start + 1 + lead;
            self.err(
                at..at + trimmed,
                format!(
                    "text after `%`: `{}`; only a line holding `%` alone is the program delimiter",
                    Lossy(&rest[..trimmed])
                ),
                "remove the text, or put it in a comment on its own line",
            );
            self.seen_content = true;
            return;
        }
        if self.seen_content {
            self.ended = true;
        }
    }

    /// The warnings a move may earn: `F0` on a feed, and no units word before the first
    /// move (unless the units were stated).
    #[inline]
    fn warn_after_move(
        &mut self,
        b: &Block<'_>,
        bw: &BlockWords,
        motion_done: Option<Motion>,
        cycled: bool,
    ) {
        let feeds = cycled || matches!(motion_done, Some(Motion::Feed | Motion::Arc));
        let (f0, units) = self.move_warning_due(feeds, motion_done.is_some());
        if f0 || units {
            self.move_warnings(b, bw, f0, units);
        }
    }

    /// The warnings a block that `feeds` (a feed move or a cycle) and `moved` has earned:
    /// the first `F0` feed, and the first move without a units word.
    #[inline]
    fn move_warning_due(&self, feeds: bool, moved: bool) -> (bool, bool) {
        let f0 = feeds && self.st.feed == Some(0.0) && !self.st.f0_warned;
        let units = moved && !self.units_seen && self.units_source.is_none();
        (f0, units)
    }

    /// The warnings [`Interp::warn_after_move`] found due: `f0`, the first `F0` feed;
    /// `units`, the first move without a units word (out of the way of the blocks that
    /// earn none).
    #[cold]
    fn move_warnings(&mut self, b: &Block<'_>, bw: &BlockWords, f0: bool, units: bool) {
        let d = self.d;
        if f0 {
            self.st.f0_warned = true;
            let at = bw.f_word.map_or(b.first.clone(), |wi| b.word_range(wi));
            self.diags.push(
                Diagnostic::warning(at, "zero feed rate `F0` on a feed move: rs274 refuses to run it, and a control stops or alarms".to_string())
                    .with_help("give the feed rate the hole needs"),
            );
        }
        if units {
            self.units_source = Some(if d.units_stated {
                UnitsSource::Stated
            } else {
                self.diags.push(
                    Diagnostic::warning(b.first.clone(), format!("no units word ({} or {}) before the first move: holecomp takes the program as {}, the {} dialect's default", CodeName(b'G', d.inch.first().copied().unwrap_or(200)), CodeName(b'G', d.mm.first().copied().unwrap_or(210)), self.st.units, d.name))
                        .with_help("write the units word before the first move, or state the units with --units mm|inch"),
                );
                UnitsSource::Assumed
            });
        }
    }
}

#[cfg(test)]
mod tests;
