//! The rewriter: moves holes by patching byte ranges of the original program.
//!
//! A rewrite is a list of non-overlapping [`Patch`]es applied to the original bytes; no
//! patch means the input, unchanged. The rewriter walks the program with the interpreter
//! and simulates the *corrected* program's own modal state beside the original's, so that
//! a hole that relied on a modal value gets the words it now needs, incremental (G91)
//! words are recomputed from corrected absolute positions, and no other motion changes:
//!
//! - a hole's X, Y, Z and R are written where they stand, or inserted where the hole
//!   inherited them and the corrected program's modal value would now be wrong;
//! - a non-hole move keeps the absolute end point of every axis it names; a move in the
//!   plane (X or Y named) also gets back the original X/Y it inherited, while a Z-only
//!   move (a retract) rises straight above the corrected hole;
//! - a K/L repeat whose holes move differently is expanded into one block per hole;
//! - explicit drilling (G0 X Y, then G1 Z down) moves the positioning block and every Z
//!   move of the hole (pecks, retracts and re-entry rapids) that ends below the height
//!   its first plunge started from, by the hole's tool-axis shift; a plunge left by a feed
//!   in the plane is milling and keeps its moves as programmed.

mod calls;
mod cycles;
mod explicit;
pub mod format;
mod patch;
pub mod resolution;
#[cfg(test)]
mod tests;

use crate::dialect::{Dialect, IncrementalR};
use crate::interp::{self, BlockView, Closure, CycleId, DrillPoint, Motion, Observer, Position};
use crate::syntax::{Diagnostic, TokenKind};
use explicit::OpenBuf;
use format::Style;
pub(crate) use patch::sort_mostly_sorted;
pub use patch::{apply, Emit, OverlapError, Patch};
pub(crate) use patch::{order_key, Pending};
use std::ops::Range;

/// Where a hole should be drilled: absolute, in the program's units at the hole.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    /// Hole X.
    pub x: f64,
    /// Hole Y.
    pub y: f64,
    /// Hole bottom Z.
    pub z: f64,
    /// R plane (start of the drilling feed).
    pub r: f64,
}

impl Target {
    /// The hole where the program drills it now.
    pub fn of(h: &DrillPoint) -> Target {
        Target {
            x: h.x,
            y: h.y,
            z: h.z,
            r: h.r,
        }
    }

    /// The hole moved by `d`; the tool-axis component moves R and Z together, so the
    /// depth below the surface is kept.
    pub fn moved(h: &DrillPoint, d: [f64; 3]) -> Target {
        Target {
            x: h.x + d[0],
            y: h.y + d[1],
            z: h.z + d[2],
            r: h.r + d[2],
        }
    }
}

/// The result of a rewrite.
#[derive(Debug, Default)]
pub struct Rewrite {
    /// The patches, in the order [`apply`] takes them (by position). Empty when the
    /// rewrite emitted them as it went ([`rewrite_into`]).
    pub patches: Vec<Patch>,
    /// What the interpreter and the rewriter found (errors refuse the rewrite).
    pub diagnostics: Vec<Diagnostic>,
    /// Number of holes.
    pub holes: usize,
    /// Milling plunges (left by a feed in the plane) left as programmed.
    pub milling: usize,
    /// Where the program's units came from.
    pub units_source: interp::UnitsSource,
}

impl Rewrite {
    /// Whether the rewrite must be refused.
    pub fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == crate::syntax::Severity::Error)
    }
}

/// Walks `src` and moves every hole to `target(hole)`. The closure sees each hole once,
/// in program order (an explicit hole before any plunge that deepens it).
pub fn rewrite(
    src: &[u8],
    dialect: &Dialect,
    target: impl FnMut(&DrillPoint) -> Target,
) -> Rewrite {
    let mut patches = Vec::new();
    let mut rw = rewrite_into(src, dialect, target, &mut patches);
    if !rw.has_errors() {
        rw.patches = patches;
    }
    rw
}

/// [`rewrite`], handing each patch to `to` in order as soon as no later patch can come
/// before it (the walk keeps a low-water mark: the block it is in, the positioning block
/// an explicit hole may still move, the open hole's Z moves), so the corrected program
/// can be written during the walk. A program without holes emits no patch. A refused
/// program may have emitted some: its output must be dropped.
pub fn rewrite_into(
    src: &[u8],
    dialect: &Dialect,
    target: impl FnMut(&DrillPoint) -> Target,
    to: &mut dyn Emit,
) -> Rewrite {
    rewrite_lexed::<false>(src, dialect, target, to)
}

/// The rewriter as the interpreter sees it: with `TOKENS` false (every rewrite) the
/// usual block comes without its tokens ([`Ctx::tokenless`]); the test that holds that
/// reading to the tokens' runs it with them too.
struct Lexed<'r, R, const TOKENS: bool>(&'r mut R);

impl<R: Observer, const T: bool> Observer for Lexed<'_, R, T> {
    const TOKENS: bool = T;

    #[inline(always)]
    fn block(&mut self, view: &BlockView<'_>) {
        self.0.block(view);
    }
}

/// [`rewrite_into`], every block lexed with its tokens when `TOKENS` is true.
fn rewrite_lexed<const TOKENS: bool>(
    src: &[u8],
    dialect: &Dialect,
    target: impl FnMut(&DrillPoint) -> Target,
    to: &mut dyn Emit,
) -> Rewrite {
    let mut rw = Rewriter {
        d: dialect,
        target,
        patches: Pending::default(),
        to,
        seen_hole: false,
        spare: Vec::new(),
        diags: Vec::new(),
        cpos: [None; 3],
        c_cycle_z: None,
        c_cycle_r: None,
        c_initial: None,
        plane: None,
        after_arc: false,
        open: None,
        milling: 0,
        call_dz: 0.0,
        units: dialect.initial_units,
        newline: first_newline(src),
        tol_mm_inch: (
            half_unit(dialect, crate::units::Units::Mm),
            half_unit(dialect, crate::units::Units::Inch),
        ),
        decimals: resolution::DecimalsMemo::new(),
    };
    let out = interp::run(src, dialect, &mut Lexed::<_, TOKENS>(&mut rw));
    let mut diagnostics = out.diagnostics;
    diagnostics.append(&mut rw.diags);
    diagnostics.sort_by_key(|d| d.range.start);
    // A refused program is never rewritten: no half-right patches leave this function
    // (the ones emitted already go with an output that is dropped).
    let refused = diagnostics
        .iter()
        .any(|d| d.severity == crate::syntax::Severity::Error);
    if !refused && out.holes > 0 {
        rw.patches.flush_all(rw.to);
    }
    Rewrite {
        patches: Vec::new(),
        diagnostics,
        holes: out.holes,
        milling: rw.milling,
        units_source: out.units_source,
    }
}

/// Half a unit of the controller's resolution in `u`.
fn half_unit(d: &Dialect, u: crate::units::Units) -> f64 {
    resolution::half_unit(d.min_decimals(u))
}

/// The line end the file uses first (`\n` when it has none).
pub fn first_newline(src: &[u8]) -> String {
    match src.iter().position(|&b| b == b'\n' || b == b'\r') {
        Some(i) if src[i] == b'\r' && src.get(i + 1) == Some(&b'\n') => "\r\n".into(),
        Some(i) if src[i] == b'\r' => "\r".into(),
        _ => "\n".into(),
    }
}

/// Whether the interpreter showed `v` without its tokens ([`Observer::TOKENS`]): a block
/// with words and no token (the empty view at the end of the program has neither).
fn tokenless(v: &BlockView<'_>) -> bool {
    v.tokens.is_empty() && !v.words.is_empty()
}

/// The end of block `v`, its line end included (where the next block starts).
fn block_end(v: &BlockView<'_>) -> usize {
    if tokenless(v) {
        let last = v
            .words
            .last()
            .and_then(|w| w.num)
            .map_or(v.start, |n| n.range().end);
        line_end_after(v.src, last).0
    } else {
        v.tokens.last().map_or(v.start, |t| t.end as usize)
    }
}

/// The end of the line that `at` is in, its line end included, and the line end's
/// range: the first `\n`, `\r\n` or `\r` from `at` (none: the end of the source). The
/// end of a token-less block from its last word ([`tokenless`]): nothing after it holds
/// a line end but the line end (a `( )` comment with one inside is not such a block).
fn line_end_after(src: &[u8], at: usize) -> (usize, Option<Range<usize>>) {
    // A byte loop: the line end mostly stands right after the last word, where a
    // `memchr2` call costs more than it finds.
    match src[at..].iter().position(|&b| b == b'\n' || b == b'\r') {
        Some(k) => {
            let at = at + k;
            let len = if src[at] == b'\r' && src.get(at + 1) == Some(&b'\n') {
                2
            } else {
                1
            };
            (at + len, Some(at..at + len))
        }
        None => (src.len(), None),
    }
}

#[derive(Clone, Debug)]
struct Slot {
    range: Range<usize>,
    style: Style,
    value: f64,
}

/// What the rewriter needs to know of a block's text.
struct Ctx {
    slots: [Option<Slot>; 4], // X Y Z R
    repeat: Option<Slot>,
    insert_at: usize,
    block_end: usize,
    /// The block's own line end (a byte range), if it has one.
    newline: Option<Range<usize>>,
    spaced: bool,
    lower: bool,
}

impl Ctx {
    /// Fills the context of block `v` in place: inlined into its one caller, which
    /// keeps one context for the walk (a context returned by value, 288 bytes, was
    /// copied at every block).
    #[inline(always)]
    fn fill(&mut self, v: &BlockView<'_>, d: &Dialect) {
        (
            self.insert_at,
            self.block_end,
            self.newline,
            self.spaced,
            self.lower,
        ) = if tokenless(v) {
            Self::tokenless(v)
        } else {
            Self::from_tokens(v)
        };
        self.slots = [None, None, None, None];
        self.repeat = None;
        for w in v.words {
            let Some(n) = &w.num else { continue };
            let slot = match w.letter {
                b'X' => &mut self.slots[0],
                b'Y' => &mut self.slots[1],
                b'Z' => &mut self.slots[2],
                b'R' => &mut self.slots[3],
                l if Some(l) == d.repeat_word => &mut self.repeat,
                _ => continue,
            };
            *slot = Some(Slot {
                range: n.range(),
                style: Style::of(n, v.src),
                value: n.value,
            });
        }
    }

    /// Where words are inserted, the block's end and line end, its spacing and letter
    /// case, from its tokens.
    fn from_tokens(v: &BlockView<'_>) -> (usize, usize, Option<Range<usize>>, bool, bool) {
        let insert_at = v
            .tokens
            .iter()
            .rev()
            .find(|t| matches!(t.kind, TokenKind::Word | TokenKind::Ident | TokenKind::Args))
            .map_or(v.start, |t| t.end as usize);
        // Words are separated by spaces unless the block packs two or more words tightly.
        let spaced = v.words.len() < 2
            || v.tokens
                .windows(2)
                .any(|w| w[0].kind == TokenKind::Space && w[1].kind == TokenKind::Word);
        let lower = v
            .words
            .first()
            .map(|w| v.src[v.tokens[w.tok].start as usize].is_ascii_lowercase())
            .unwrap_or(false);
        let nl = v.tokens.last().filter(|t| t.kind == TokenKind::Newline);
        let block_end = v.tokens.last().map_or(v.start, |t| t.end as usize);
        (insert_at, block_end, nl.map(|t| t.range()), spaced, lower)
    }

    /// [`Ctx::from_tokens`] for a block the interpreter lexed without its tokens (an
    /// observer that reads none, [`Observer::TOKENS`]): the usual block of address words
    /// whose number stands right after the letter, spaces, `( )` comments without a line
    /// end inside and a `;` comment to the line end, then the line end. Each word's
    /// token is its letter and number, a space before a word is the end of a space
    /// token, and the block ends at its first line end after the last word.
    fn tokenless(v: &BlockView<'_>) -> (usize, usize, Option<Range<usize>>, bool, bool) {
        let src = v.src;
        // The letter stands right before its number.
        let letter_at = |w: &crate::interp::Word| w.num.map_or(v.start, |n| n.range().start - 1);
        let insert_at = v
            .words
            .last()
            .and_then(|w| w.num)
            .map_or(v.start, |n| n.range().end);
        let spaced = v.words.len() < 2
            || v.words.iter().any(|w| {
                let at = letter_at(w);
                at > v.start && matches!(src[at - 1], b' ' | b'\t')
            });
        let lower = v
            .words
            .first()
            .is_some_and(|w| src[letter_at(w)].is_ascii_lowercase());
        let (block_end, newline) = line_end_after(src, insert_at);
        (insert_at, block_end, newline, spaced, lower)
    }
}

/// The words inserted into one block, written the way the block writes its own: with
/// or without a space before each, in its letter case, numbers in the style of a word
/// it has (`sibling`) but never signed, bare or padded.
struct Writer {
    /// The words, ASCII (checked as UTF-8 with the patch arena, as replaced numbers are).
    text: Vec<u8>,
    spaced: bool,
    lower: bool,
    sibling: Style,
}

impl Writer {
    fn new(spaced: bool, lower: bool, sibling: Style) -> Writer {
        Writer {
            text: Vec::new(),
            spaced,
            lower,
            sibling,
        }
    }

    /// Appends the word `letter value`; returns the value as written.
    fn word(&mut self, letter: u8, value: f64, min_decimals: usize) -> f64 {
        let style = Style {
            plus: false,
            bare_point: false,
            pad: 0,
            ..self.sibling
        };
        if self.spaced {
            self.text.push(b' ');
        }
        let letter = if self.lower {
            letter.to_ascii_lowercase() as char
        } else {
            letter as char
        };
        let mut utf8 = [0; 4];
        self.text
            .extend_from_slice(letter.encode_utf8(&mut utf8).as_bytes());
        // The bytes of `push_number`'s text and its value, without a UTF-8 check a word.
        format::push_number_bytes(&mut self.text, value, style, min_decimals)
    }
}

struct PlaneMove {
    /// The patches this block made (their numbers in `Rewriter::patches`).
    patches: Range<usize>,
    /// Where the block starts: no patch before it is emitted while it may still move.
    start: usize,
    insert_at: usize,
    slots: [Option<Slot>; 3],
    incremental: bool,
    before: Position,
    orig_after: Position,
    spaced: bool,
    lower: bool,
    /// Units in force at the positioning block.
    units: crate::units::Units,
}

struct Rewriter<'d, 'e, F> {
    d: &'d Dialect,
    target: F,
    patches: Pending,
    /// Where the patches go once no later one can come before them.
    to: &'e mut dyn Emit,
    /// Whether a hole was seen: a program without holes is left as it is (no patch).
    seen_hole: bool,
    /// Buffers of used [`Writer`]s.
    spare: Vec<Vec<u8>>,
    diags: Vec<Diagnostic>,
    /// The corrected program's position.
    cpos: Position,
    /// The corrected program's modal cycle Z and R, as written (raw).
    c_cycle_z: Option<f64>,
    c_cycle_r: Option<f64>,
    c_initial: Option<f64>,
    plane: Option<PlaneMove>,
    /// The last move in the plane was an arc (so there is no positioning block to move).
    after_arc: bool,
    /// The explicit hole the tool is in (its moves are written when it is closed).
    open: Option<OpenBuf>,
    /// Milling plunges left as programmed.
    milling: usize,
    /// The tool-axis shift the corrected program's modal drilling call carries.
    call_dz: f64,
    units: crate::units::Units,
    newline: String,
    /// [`Rewriter::tol`] in mm and in inch, computed once.
    tol_mm_inch: (f64, f64),
    /// [`resolution::decimals_of`] of the values in force [`Rewriter::same`] asks about.
    decimals: resolution::DecimalsMemo,
}

const LETTERS: [u8; 4] = [b'X', b'Y', b'Z', b'R'];

impl<F: FnMut(&DrillPoint) -> Target> Rewriter<'_, '_, F> {
    /// Half a unit of the controller's resolution: the depth margin of the geometric
    /// checks (is the tool inside a hole). Whether a value needs writing is decided by
    /// [`Rewriter::same`].
    fn tol(&self) -> f64 {
        match self.units {
            crate::units::Units::Mm => self.tol_mm_inch.0,
            crate::units::Units::Inch => self.tol_mm_inch.1,
        }
    }

    fn dec(&self) -> usize {
        self.d.min_decimals(self.units)
    }

    /// Whether `target`, written at the controller's resolution, is the value `in_force`
    /// (the one rule of [`resolution::same_as_written`]).
    fn same(&self, target: f64, in_force: f64) -> bool {
        resolution::same_as_written_by(target, in_force, self.dec(), |v, min| {
            self.decimals.of(v, min)
        })
    }

    /// Writes `value` into `slot`, or, when the block lacks the word, inserts it into
    /// `w` unless `implied` (what the corrected program would use without it; `None`:
    /// nothing, so the word is always written) is already right. Returns the value the
    /// corrected program will use. Inlined: each caller passes some of its arguments as
    /// constants (no slot, nothing implied), which leaves a few tests of the usual case.
    #[inline(always)]
    fn put(
        &mut self,
        letter: u8,
        slot: Option<&Slot>,
        value: f64,
        implied: Option<f64>,
        w: &mut Writer,
    ) -> f64 {
        let dec = self.dec();
        match slot {
            Some(s) => {
                if self.same(value, s.value) {
                    return s.value;
                }
                self.patches.push_with(s.range.clone(), |text| {
                    format::push_number_bytes(text, value, s.style, dec)
                })
            }
            None => {
                if let Some(v) = implied {
                    if self.same(value, v) {
                        return v;
                    }
                }
                let written = w.word(letter, value, dec);
                // In force from here on: the next holes ask about it.
                self.decimals
                    .written(written, w.sibling.frac_digits.max(dec), dec);
                written
            }
        }
    }

    /// [`Rewriter::put`] of an absolute `desired` relative to `origin` (0 in G90, the
    /// position an increment starts from in G91); `implied` is raw, as `put` takes it.
    /// Returns the absolute value in force afterwards.
    fn put_from(
        &mut self,
        letter: u8,
        slot: Option<&Slot>,
        desired: f64,
        origin: f64,
        implied: Option<f64>,
        w: &mut Writer,
    ) -> f64 {
        origin + self.put(letter, slot, desired - origin, implied, w)
    }

    fn sibling(slots: &[Option<Slot>]) -> Style {
        slots
            .iter()
            .flatten()
            .next()
            .map(|s| s.style)
            .unwrap_or_default()
    }

    fn flush(&mut self, at: usize, w: Writer) {
        if !w.text.is_empty() {
            self.patches
                .push_with(at..at, |t| t.extend_from_slice(&w.text));
        }
        self.recycle(w);
    }

    /// A [`Writer`] for a block, its buffer reused (no allocation per block).
    fn writer(&mut self, spaced: bool, lower: bool, sibling: Style) -> Writer {
        let mut w = Writer::new(spaced, lower, sibling);
        if let Some(t) = self.spare.pop() {
            w.text = t;
        }
        w
    }

    /// An empty writer for the same block as `w`, for words a block rarely needs (a
    /// cycle's R and Z): a kept buffer (recycled after the hole), else one allocated
    /// only if it writes.
    fn another(&mut self, w: &Writer) -> Writer {
        self.writer(w.spaced, w.lower, w.sibling)
    }

    /// Keeps a used writer's buffer for the next.
    fn recycle(&mut self, mut w: Writer) {
        if self.spare.len() < 8 && w.text.capacity() > 0 {
            w.text.clear();
            self.spare.push(w.text);
        }
    }

    fn plain_move(&mut self, v: &BlockView<'_>, ctx: &Ctx, motion: Motion) {
        let tol = self.tol();
        let before_c = self.cpos;
        let plane_move = ctx.slots[0].is_some() || ctx.slots[1].is_some();
        if motion == Motion::Arc {
            for a in 0..2 {
                if let (Some(c), Some(o)) = (before_c[a], v.before[a]) {
                    if (c - o).abs() >= tol {
                        self.diags.push(
                            Diagnostic::error(v.start..ctx.block_end, "an arc starts where a corrected hole left the tool, so its shape would change".to_string())
                                .with_help("position with G0 X.. Y.. before the arc, after the drilling"),
                        );
                        return;
                    }
                }
            }
        }
        let mut ins = self.writer(ctx.spaced, ctx.lower, Self::sibling(&ctx.slots));
        let first_patch = self.patches.seq();
        for a in 0..3 {
            let slot = ctx.slots[a].clone();
            match (&slot, v.after[a]) {
                (Some(s), Some(orig)) => {
                    let mut goal = orig;
                    if a == 2 && motion == Motion::Feed && !plane_move {
                        // A Z feed that does not plunge in the original never plunges in
                        // the corrected program (it would drill a hole nobody asked for).
                        if let (Some(c), Some(from)) = (before_c[2], v.before[2]) {
                            if orig >= from && goal < c - tol {
                                goal = c;
                            }
                        }
                    }
                    match (v.incremental, before_c[a]) {
                        (true, None) => self.cpos[a] = None,
                        (inc, before) => {
                            let origin = if inc { before.unwrap_or(0.0) } else { 0.0 };
                            let w =
                                self.put_from(LETTERS[a], Some(s), goal, origin, None, &mut ins);
                            self.cpos[a] = Some(w);
                        }
                    }
                }
                (Some(_), None) | (None, None) => self.cpos[a] = None,
                (None, Some(orig)) => {
                    if a < 2 && plane_move && motion != Motion::Arc {
                        if let Some(c) = before_c[a] {
                            if (c - orig).abs() >= tol {
                                let origin = if v.incremental { c } else { 0.0 };
                                let w =
                                    self.put_from(LETTERS[a], None, orig, origin, None, &mut ins);
                                self.cpos[a] = Some(w);
                            }
                        } else {
                            self.cpos[a] = Some(orig);
                        }
                    }
                }
            }
        }
        self.flush(ctx.insert_at, ins);
        if plane_move && motion != Motion::Arc {
            self.plane = Some(PlaneMove {
                patches: first_patch..self.patches.seq(),
                start: v.start,
                insert_at: ctx.insert_at,
                slots: [
                    ctx.slots[0].clone(),
                    ctx.slots[1].clone(),
                    ctx.slots[2].clone(),
                ],
                incremental: v.incremental,
                before: before_c,
                orig_after: v.after,
                spaced: ctx.spaced,
                lower: ctx.lower,
                units: self.units,
            });
        } else if motion == Motion::Arc {
            self.plane = None;
        }
        if plane_move {
            self.after_arc = motion == Motion::Arc;
        }
    }
}

impl<F: FnMut(&DrillPoint) -> Target> Observer for Rewriter<'_, '_, F> {
    fn block(&mut self, v: &BlockView<'_>) {
        self.seen_hole |= !v.holes.is_empty();
        self.block_patches(v);
        // Emit what no later block can touch: everything before the next block, the
        // positioning block an explicit hole may still move and the open hole's moves.
        const BATCH: usize = 64;
        if self.seen_hole && self.patches.len() >= BATCH {
            let mut mark = block_end(v);
            if let Some(pm) = &self.plane {
                mark = mark.min(pm.start);
            }
            if let Some(m) = self.open.as_ref().and_then(|o| o.moves.first()) {
                mark = mark.min(m.range.start);
            }
            self.patches.flush_below(mark, self.to);
        }
    }
}

impl<F: FnMut(&DrillPoint) -> Target> Rewriter<'_, '_, F> {
    fn block_patches(&mut self, v: &BlockView<'_>) {
        // The plunge the tool leaves is written first, in the units it was drilled in.
        let skip = match v.closes {
            Some(c) => {
                self.close(v, c);
                // A hole past --max-holes is counted, not listed (the program is refused).
                let listed = v
                    .holes
                    .first()
                    .is_some_and(|h| h.cycle == CycleId::Explicit);
                usize::from(!c.milling && listed)
            }
            None => 0,
        };
        if v.units != self.units {
            let f = self.units.factor_to(v.units);
            for p in self.cpos.iter_mut().flatten() {
                *p *= f;
            }
            if let Some(z) = self.c_initial.as_mut() {
                *z *= f;
            }
            if !v.incremental {
                for m in [&mut self.c_cycle_z, &mut self.c_cycle_r]
                    .into_iter()
                    .flatten()
                {
                    *m *= f;
                }
            }
            self.units = v.units;
        }
        let mut ctx = Ctx {
            slots: [None, None, None, None],
            repeat: None,
            insert_at: 0,
            block_end: 0,
            newline: None,
            spaced: false,
            lower: false,
        };
        ctx.fill(v, self.d);
        if v.in_hole {
            self.hole_move(v, &ctx);
            return;
        }
        let rest;
        let v = if skip > 0 {
            rest = BlockView {
                src: v.src,
                tokens: v.tokens,
                words: v.words,
                line: v.line,
                start: v.start,
                units: v.units,
                incremental: v.incremental,
                before: v.before,
                after: v.after,
                motion: v.motion,
                cycle: v.cycle.clone(),
                holes: &v.holes[skip..],
                in_hole: false,
                closes: None,
                call: v.call.clone(),
            };
            &rest
        } else {
            v
        };
        if let Some(call) = &v.call {
            if call.here && v.holes.is_empty() {
                // An MCALL line of the original: the corrected program's call is it again.
                self.call_dz = 0.0;
            }
        }
        let call_hole = v
            .holes
            .first()
            .is_some_and(|h| matches!(h.cycle, CycleId::Call(_)));
        let tap_hole = v
            .holes
            .first()
            .is_some_and(|h| h.cycle == CycleId::RigidTap);
        match v.motion {
            Some(Motion::Cycle(_)) => self.cycle_block(v, &ctx),
            _ if call_hole => self.call_block(v, &ctx),
            _ if tap_hole => self.tap_block(v, &ctx),
            Some(m) => self.plain_move(v, &ctx, m),
            None => {}
        }
    }
}
