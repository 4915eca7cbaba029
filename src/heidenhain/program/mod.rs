//! The Klartext interpreter and writer: walks the blocks of a `.h` program, yields every
//! hole as the word-address interpreter does (absolute X Y, Z the hole bottom, R the
//! set-up clearance height), and, given a target per hole, patches the original bytes.

use super::grammar::Grammar;
use super::lex::{self, number, Block, Kind, Tok};
use super::table;
use super::write_number;
use crate::interp::{inherit, CycleId, DrillPoint};
use crate::rewrite::{Patch, Target};
use crate::syntax::Diagnostic;
use crate::units::Units;
use std::collections::BTreeMap;
use std::ops::Range;

mod cycles;
mod moves;
pub(crate) mod numbers;
mod patterns;

/// The point tables a program may select, by the name written in `SEL PATTERN`.
pub type Tables = BTreeMap<String, Vec<u8>>;

/// What a run found (and wrote).
#[derive(Debug, Default)]
pub struct Run {
    /// Every hole, in program order (those of point tables included).
    pub holes: Vec<DrillPoint>,
    /// Per hole: it comes from a point table (the program cannot move it).
    pub from_table: Vec<bool>,
    /// Errors and warnings.
    pub diagnostics: Vec<Diagnostic>,
    /// The patches (with a target only; none if anything was refused).
    pub patches: Vec<Patch>,
}

impl Run {
    /// Whether any diagnostic is an error.
    pub(crate) fn has_errors(&self) -> bool {
        self.diagnostics
            .iter()
            .any(|d| d.severity == crate::syntax::Severity::Error)
    }

    /// The holes the program itself places (not those of point tables).
    pub(crate) fn own_holes(&self) -> Vec<DrillPoint> {
        self.holes
            .iter()
            .zip(&self.from_table)
            .filter(|(_, t)| !**t)
            .map(|(h, _)| h.clone())
            .collect()
    }
}

/// The table name in `SEL PATTERN "..."` as the file beside the program: the last
/// component of a control path (`TNC:\nc_prog\holes.pnt` → `holes.pnt`).
pub fn table_file_name(written: &str) -> &str {
    written.rsplit(['\\', '/', ':']).next().unwrap_or(written)
}

/// The point tables a program selects (names as written), for the caller to read.
pub fn tables_used(src: &[u8]) -> Vec<String> {
    let (toks, _) = lex::lex(src);
    let mut out = Vec::new();
    for b in lex::blocks(&toks, src.len()) {
        let sig: Vec<&Tok> = toks[b.toks.clone()]
            .iter()
            .filter(|t| matches!(t.kind, Kind::Atom | Kind::Str))
            .collect();
        let mut k = 0;
        if sig
            .first()
            .is_some_and(|t| t.bytes(src).iter().all(u8::is_ascii_digit))
        {
            k = 1;
        }
        let up = |i: usize| -> String {
            sig.get(i)
                .map(|t| String::from_utf8_lossy(t.bytes(src)).to_ascii_uppercase())
                .unwrap_or_default()
        };
        if up(k) == "SEL" && up(k + 1) == "PATTERN" {
            if let Some(t) = sig.get(k + 2).filter(|t| t.kind == Kind::Str) {
                let s = t.bytes(src);
                let name = String::from_utf8_lossy(&s[1..s.len() - 1]).to_string();
                if !out.contains(&name) {
                    out.push(name);
                }
            }
        }
    }
    out
}

#[derive(Clone, Debug)]
struct QValue {
    value: f64,
    /// The whole `Q201=-5` word, for messages.
    word: Range<usize>,
    /// The number's bytes and its decimals.
    range: Range<usize>,
    frac: usize,
}

#[derive(Clone, Debug)]
struct CycleDef {
    cycle: usize,
    clearance: f64,
    depth: f64,
    surface: QValue,
    second: f64,
    /// The block's bytes (copied when a new definition must be inserted).
    start: usize,
    end: usize,
    /// Its block number's bytes.
    number: Option<Range<usize>>,
}

#[derive(Clone, Debug)]
struct Coord {
    value: f64,
    range: Range<usize>,
    frac: usize,
    incremental: bool,
}

#[derive(Clone, Debug)]
struct PatPoint {
    xyz: [Option<Coord>; 3],
    /// Where a missing Z is inserted (before the `)`).
    close: usize,
    /// The values the corrected program writes, once a hole used the point.
    written: Option<[f64; 3]>,
    units: Units,
}

#[derive(Clone, Debug)]
enum Pattern {
    Def(Vec<PatPoint>),
    Table(String, Vec<[f64; 3]>),
}

struct PlaneMove {
    slots: [Option<Coord>; 2],
    insert_at: usize,
    corr_before: [Option<f64>; 3],
    xy_patches: Vec<usize>,
    claimed: bool,
    line: u32,
    units: Units,
}

struct Writer<'t> {
    target: &'t mut dyn FnMut(&DrillPoint) -> Target,
    patches: Vec<Option<Patch>>,
    corr: [Option<f64>; 3],
    last_plane: Option<PlaneMove>,
    /// Q203 of the corrected program's cycle in force, as written.
    c_surface: Option<f64>,
    /// A hole used the corrected program's cycle definition in force.
    c_def_used: bool,
    nl: String,
    /// The inserted copies of cycle definitions, numbered at the end.
    copies: Vec<numbers::Copy>,
}

struct Interp<'a> {
    src: &'a [u8],
    toks: &'a [Tok],
    g: &'static Grammar,
    tables: &'a Tables,
    units: Units,
    /// The units stated on the command line (`--units`), if any.
    stated: Option<Units>,
    saw_begin: bool,
    pos: [Option<f64>; 3],
    def: Option<CycleDef>,
    /// The last cycle definition was refused: its calls are not refused again.
    def_failed: bool,
    pattern: Option<Pattern>,
    /// The last pattern definition was refused: its calls are not refused again.
    pattern_failed: bool,
    m89: bool,
    /// RL/RR radius compensation in force.
    radius_comp: bool,
    run: Run,
    w: Option<Writer<'a>>,
}

fn up(src: &[u8], t: &Tok) -> String {
    String::from_utf8_lossy(t.bytes(src)).to_ascii_uppercase()
}

/// The one "unchanged" rule (`rewrite::resolution`): `target` written at `decimals` is
/// the value in force.
fn same(target: f64, in_force: f64, decimals: usize) -> bool {
    crate::rewrite::resolution::same_as_written(target, in_force, decimals)
}

impl<'a> Interp<'a> {
    fn err(&mut self, range: Range<usize>, msg: impl Into<String>, help: impl Into<String>) {
        self.run
            .diagnostics
            .push(Diagnostic::error(range, msg).with_help(help));
    }

    /// Parses an axis atom `X+10`, `IX-5`: axis, incremental, value. Errors for
    /// parametric or malformed values.
    fn coord(&mut self, t: &Tok) -> Option<(usize, Coord)> {
        let b = t.bytes(self.src);
        let (inc, rest) = match b.first() {
            Some(b'I' | b'i') => (true, &b[1..]),
            _ => (false, b),
        };
        let axis = match rest.first().map(|c| c.to_ascii_uppercase()) {
            Some(b'X') => 0,
            Some(b'Y') => 1,
            Some(b'Z') => 2,
            _ => return None,
        };
        let num = &rest[1..];
        let at = t.start as usize + (b.len() - num.len());
        // A coordinate that cannot be read is NaN with its error: the block is refused.
        let coord = |value: f64, frac: usize| {
            let range = at..t.end as usize;
            Some((
                axis,
                Coord {
                    value,
                    range,
                    frac,
                    incremental: inc,
                },
            ))
        };
        if num.iter().any(|c| *c == b'Q' || *c == b'q') {
            self.err(
                t.range(),
                format!(
                    "`{}`: a Q parameter in a position is known only at run time",
                    String::from_utf8_lossy(b)
                ),
                "write the coordinate as a number (expand the Q parameters in CAM)",
            );
            return coord(f64::NAN, 0);
        }
        match number(num) {
            Some(n) => coord(n.value, n.frac),
            None => {
                self.err(
                    t.range(),
                    format!("`{}` is not a coordinate", String::from_utf8_lossy(b)),
                    "write it as the control does, e.g. X+25.5 or IX-10",
                );
                coord(f64::NAN, 0)
            }
        }
    }

    fn block(&mut self, b: &Block) -> bool {
        let sig: Vec<Tok> = self.toks[b.toks.clone()]
            .iter()
            .filter(|t| {
                matches!(
                    t.kind,
                    Kind::Atom | Kind::Str | Kind::Open | Kind::Close | Kind::Error
                )
            })
            .copied()
            .collect();
        if sig.iter().any(|t| t.kind == Kind::Error) {
            // Already refused by the lexer: what this block defined is unknown, so calls
            // relying on it are not refused a second time.
            self.def_failed |= self.def.is_none();
            self.pattern_failed |= self.pattern.is_none();
            return true;
        }
        let mut k = 0;
        if sig.first().is_some_and(|t| {
            t.kind == Kind::Atom && t.bytes(self.src).iter().all(u8::is_ascii_digit)
        }) {
            k = 1;
        }
        let Some(first) = sig.get(k).copied() else {
            return true;
        };
        let kw = up(self.src, &first);
        let word = |i: usize| -> String { sig.get(i).map(|t| up(self.src, t)).unwrap_or_default() };
        let g = self.g;
        if let Some(why) = g.refuse_keywords.get(&kw) {
            self.err(
                first.range(),
                format!("`{kw}` cannot be corrected"),
                why.clone(),
            );
            return true;
        }
        match kw.as_str() {
            "BEGIN" => {
                if word(k + 1) != "PGM" {
                    self.err(
                        first.range(),
                        "`BEGIN` without `PGM`",
                        "a Klartext program starts with BEGIN PGM name MM (or INCH)",
                    );
                    return true;
                }
                match word(k + 3).as_str() {
                    "MM" => self.units = Units::Mm,
                    "INCH" => self.units = Units::Inch,
                    _ => {
                        self.err(
                            first.range(),
                            "the BEGIN PGM line does not say MM or INCH",
                            "end it with MM or INCH, e.g. BEGIN PGM PART MM",
                        );
                    }
                }
                if let Some(u) = self.stated.filter(|u| *u != self.units) {
                    self.err(
                        first.range(),
                        format!(
                            "the program is in {} (its BEGIN PGM line) but --units says {}",
                            self.units.name(),
                            u.name()
                        ),
                        "a Klartext program states its units itself: drop --units, or give the units it is written in",
                    );
                }
                self.saw_begin = true;
            }
            "END" => return false,
            "BLK" | "TOOL" | "STOP" | "RND" | "CHF" => {
                if kw == "TOOL" && word(k + 1) == "CALL" {
                    for t in &sig[k + 2..] {
                        let w = up(self.src, t);
                        if t.kind == Kind::Atom && matches!(w.as_str(), "X" | "Y") {
                            self.err(
                                t.range(),
                                format!("tool axis {w}: only tool axis Z is supported"),
                                "drill with TOOL CALL ... Z",
                            );
                        }
                    }
                }
                if kw == "STOP" {
                    return !self.ends(&sig[k + 1..]);
                }
            }
            "FN" => {
                let n: Option<u32> = word(k + 1).trim_end_matches(':').parse().ok();
                if let Some(why) = n.and_then(|n| g.refuse_fn.get(&n)) {
                    self.err(
                        first.range().start..sig[(k + 1).min(sig.len() - 1)].end as usize,
                        format!("`FN {}` cannot be corrected", n.unwrap_or(0)),
                        why.clone(),
                    );
                }
            }
            _ if kw.starts_with('Q')
                && kw[1..]
                    .bytes()
                    .next()
                    .is_some_and(|c| c.is_ascii_digit() || c == b'R' || c == b'L' || c == b'S') =>
            {
                // A Q-parameter assignment: harmless unless a position uses it (refused there).
            }
            "L" => return self.linear(b, &sig[k..]),
            "C" | "CR" | "CT" => return self.arc(&sig[k..]),
            "CYCL" => match word(k + 1).as_str() {
                "DEF" => self.cycle_def(b, &sig[k..]),
                "CALL" => return self.cycle_call(b, &sig[k..]),
                _ => self.err(
                    first.range(),
                    "`CYCL` without DEF or CALL",
                    "write CYCL DEF n or CYCL CALL",
                ),
            },
            "PATTERN" | "SEL" => {
                self.pattern = None;
                if kw == "SEL" {
                    self.select(&sig[k..]);
                } else {
                    self.pattern_def(&sig[k..]);
                }
                self.pattern_failed = self.pattern.is_none();
            }
            _ => {
                let shown: String = kw.chars().take(24).collect();
                self.err(
                    first.range(),
                    format!("unknown Klartext block `{shown}`"),
                    "holecomp refuses what it cannot interpret: remove the block, or correct a program without it",
                );
            }
        }
        true
    }

    /// M2 / M30 among `words`: the program ends after this block.
    fn ends(&self, words: &[Tok]) -> bool {
        words
            .iter()
            .any(|t| matches!(up(self.src, t).as_str(), "M2" | "M02" | "M30"))
    }
}

/// Interprets (and, with `target`, rewrites) a Klartext program. Never panics on input.
pub(crate) fn run(
    src: &[u8],
    tables: &Tables,
    target: Option<&mut dyn FnMut(&DrillPoint) -> Target>,
) -> Run {
    run_stated(src, tables, None, target)
}

/// Runs the program with the units stated on the command line (`--units`): a program without a
/// `BEGIN PGM` line is read in them, one whose `BEGIN PGM` line says otherwise is refused.
pub fn run_stated(
    src: &[u8],
    tables: &Tables,
    stated: Option<Units>,
    target: Option<&mut dyn FnMut(&DrillPoint) -> Target>,
) -> Run {
    let (toks, diags) = lex::lex(src);
    let blocks = lex::blocks(&toks, src.len());
    let mut it = Interp {
        src,
        toks: &toks,
        g: Grammar::get(),
        tables,
        units: stated.unwrap_or(Units::Mm),
        stated,
        saw_begin: false,
        pos: [None; 3],
        def: None,
        def_failed: false,
        pattern: None,
        pattern_failed: false,
        m89: false,
        radius_comp: false,
        run: Run {
            diagnostics: diags,
            ..Run::default()
        },
        w: target.map(|t| Writer {
            target: t,
            patches: Vec::new(),
            corr: [None; 3],
            last_plane: None,
            c_surface: None,
            c_def_used: false,
            nl: crate::rewrite::first_newline(src),
            copies: Vec::new(),
        }),
    };
    for b in &blocks {
        if !it.block(b) {
            break;
        }
    }
    if !it.saw_begin && !it.run.holes.is_empty() && stated.is_none() {
        it.run.diagnostics.push(
            Diagnostic::warning(0..0, "no BEGIN PGM line: the program is taken as mm")
                .with_help("start the program with BEGIN PGM name MM (or INCH)"),
        );
    }
    let mut run = it.run;
    run.diagnostics.sort_by_key(|d| d.range.start);
    if let Some(mut w) = it.w {
        if !run.has_errors() {
            numbers::renumber(src, &toks, &blocks, &mut w.patches, &w.copies);
            run.patches = w.patches.into_iter().flatten().collect();
        }
    }
    run
}

/// The `END PGM` block: its start and its block number's bytes.
pub(crate) fn end_block(src: &[u8]) -> Option<(usize, Option<Range<usize>>)> {
    let (toks, _) = lex::lex(src);
    lex::blocks(&toks, src.len()).into_iter().find_map(|b| {
        let number = numbers::block_number(&toks, src, &b);
        let first = toks[b.toks.clone()]
            .iter()
            .filter(|t| t.kind == Kind::Atom)
            .nth(usize::from(number.is_some()))?;
        (up(src, first) == "END").then_some((b.start, number))
    })
}

/// Where the stamp goes: before the `END PGM` block (as a numbered comment block when the
/// program numbers its blocks, so no other block number changes), else after the
/// `BEGIN PGM` line, else at the top.
pub(crate) fn stamp_offset(src: &[u8]) -> usize {
    if let Some((at, _)) = end_block(src) {
        return at;
    }
    begin_end(src)
}

/// The end of the `BEGIN PGM` block, or 0.
fn begin_end(src: &[u8]) -> usize {
    let (toks, _) = lex::lex(src);
    for b in lex::blocks(&toks, src.len()) {
        let sig: Vec<String> = toks[b.toks.clone()]
            .iter()
            .filter(|t| t.kind == Kind::Atom)
            .take(3)
            .map(|t| up(src, t))
            .collect();
        let k = usize::from(
            sig.first()
                .is_some_and(|s| s.bytes().all(|c| c.is_ascii_digit())),
        );
        if sig.get(k).map(String::as_str) == Some("BEGIN") {
            return b.end;
        }
    }
    0
}
