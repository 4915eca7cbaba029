//! Word gathering: the tokens of a block become its address words, every word is
//! checked against the dialect, and the G and M codes are sorted into a [`BlockWords`]
//! value that the motion, cycle and call parts read.

use super::state::Interp;
use super::{Lossy, Motion, Word};
use crate::dialect::{code_of, Code, IntegerCoordinates};
use crate::syntax::{Kinds, Number, Token, TokenKind, WordSink};
use crate::units::Units;

/// The words of a block as the lexer hands them over, and what
/// [`Interp::coordinates_only`] asks of them, noted on the way in: so the usual block's
/// words are not walked again to find it is coordinates alone.
#[derive(Default)]
pub(super) struct WordBuf {
    pub(super) list: Vec<Word>,
    /// Every word so far is a literal number on X, Y, Z or R written with a point (or
    /// zero), or on N (a block number). Whether the dialect takes those letters as they
    /// stand is the interpreter's question ([`Interp::plain_letters`]).
    pub(super) plain: bool,
    /// One more than the index of the last X, Y, Z and R word (0: none).
    pub(super) at: [u32; 4],
    /// The values of those words (where [`WordBuf::at`] names one).
    pub(super) val: [f64; 4],
}

/// [`WordBuf::at`]'s slot of each letter (either case): X, Y, Z, R; 4 for N, 5 for
/// every other byte.
const SLOT: [u8; 256] = {
    let mut t = [5u8; 256];
    let mut k = 0;
    while k < 5 {
        let upper = b"XYZRN"[k];
        t[upper as usize] = k as u8;
        t[upper.to_ascii_lowercase() as usize] = k as u8;
        k += 1;
    }
    t
};

impl WordBuf {
    /// Empty, for the next block.
    #[inline]
    pub(super) fn clear(&mut self) {
        self.list.clear();
        self.plain = true;
        self.at = [0; 4];
    }

    /// Word `k` of [`WordBuf::at`], as a word index.
    #[inline]
    pub(super) fn at(&self, k: usize) -> Option<usize> {
        let v = self.at[k];
        (v != 0).then(|| v as usize - 1)
    }
}

/// The lexer hands each word of a block straight to the block's word buffer.
impl WordSink for WordBuf {
    const VALUES: bool = true;
    #[inline]
    fn word(&mut self, tok: usize, letter: u8, num: Option<Number>) {
        let slot = SLOT[letter as usize] as usize;
        let letter = letter.to_ascii_uppercase();
        match num {
            // Zero is zero in any increment; another whole number is the dialect's
            // question (least increments).
            Some(n) if slot < 4 && (n.has_point() || n.value == 0.0) => {
                // Blocks have fewer than 2^32 words: the source is below 4 GB.
                self.at[slot] = self.list.len() as u32 + 1;
                self.val[slot] = n.value;
            }
            Some(_) if slot == 4 => {}
            _ => self.plain = false,
        }
        self.list.push(Word { letter, tok, num });
    }
}

/// A Sinumerik drilling call written in a block.
#[derive(Clone, Copy, Default)]
pub(super) struct Calls {
    /// `MCALL` stands in the block (with a call: modal from now; alone: cancelled).
    pub mcall: bool,
    /// A drilling call: (its index in `Dialect::calls`, the index of its `Args` token).
    pub call: Option<(usize, usize)>,
}

/// What the words of a block ask for, once each is checked. Word references are indices
/// into the block's words.
#[derive(Default)]
pub(super) struct BlockWords {
    /// The motion mode a G code sets.
    pub new_motion: Option<Motion>,
    /// A canned-cycle code stands in the block, and its word.
    pub cycle_word: Option<usize>,
    /// G53: the axis words are machine coordinates.
    pub machine_coords: bool,
    /// An end code (M2, M30): the program ends after this block.
    pub end_after: bool,
    /// The X, Y and Z words that move (cleared for data and reference-point blocks).
    pub axis: [Option<usize>; 3],
    /// The X, Y and Z words as written (the depth of a rigid tap).
    pub tap_axis: [Option<usize>; 3],
    pub r_word: Option<usize>,
    pub repeat_word: Option<usize>,
    /// The units a G code sets.
    pub new_units: Option<Units>,
    /// G28/G30 on Z alone: up to the reference point.
    pub z_home: bool,
    pub f_word: Option<usize>,
    /// G33.1 and its word.
    pub rigid_tap: Option<usize>,
    /// The Sinumerik call of the block.
    pub calls: Calls,
}

impl BlockWords {
    /// A canned-cycle code stands in the block.
    #[inline]
    pub(super) fn has_cycle_code(&self) -> bool {
        self.cycle_word.is_some()
    }

    /// Any of X, Y, Z moves.
    #[inline]
    pub(super) fn has_axis(&self) -> bool {
        self.axis.iter().any(|a| a.is_some())
    }
}

/// Block-wide facts that decide what a single word means.
struct Context {
    /// Z stands without X and Y.
    z_alone: bool,
    /// `G65`/`G66`: the letters are macro arguments.
    macro_call: bool,
    /// The value of the L word.
    l_value: Option<f64>,
}

impl Context {
    /// The facts of `words`, in one pass.
    fn of(words: &[Word]) -> Context {
        let (mut x, mut y, mut z) = (false, false, false);
        let mut macro_call = false;
        let mut l_value = None;
        for w in words {
            match w.letter {
                b'X' => x = true,
                b'Y' => y = true,
                b'Z' => z = true,
                // `G65 P9010 A10. B20.`: macro arguments, not axes (the call is refused).
                b'G' => {
                    macro_call |= w
                        .num
                        .and_then(|n| code_of(n.value))
                        .is_some_and(|c| c == 650 || c == 660)
                }
                b'L' if l_value.is_none() => l_value = Some(w.num.map(|n| n.value)),
                _ => {}
            }
        }
        Context {
            z_alone: z && !x && !y,
            macro_call,
            l_value: l_value.flatten(),
        }
    }
}

/// The kinds of token a block of literal coordinates alone has none of (it has words,
/// spaces, comments and its line end only).
pub(super) const NOT_PLAIN: Kinds = Kinds::of(&[
    TokenKind::Percent,
    TokenKind::BlockDelete,
    TokenKind::ProgramNumber,
    TokenKind::Param,
    TokenKind::Expr,
    TokenKind::Ident,
    TokenKind::Args,
    TokenKind::Assign,
    TokenKind::Number,
    TokenKind::OWord,
    TokenKind::Error,
]);

impl Interp<'_> {
    /// Judges the tokens of a block that are not words (its `words` the lexer found
    /// already): identifiers, drilling calls, o-words and values outside a word.
    /// `kinds` says which kinds of token the block has, so a block of words alone is
    /// not walked again.
    pub(super) fn gather(
        &mut self,
        src: &[u8],
        tokens: &[Token],
        kinds: Kinds,
        words: &[Word],
        assignment: bool,
    ) -> Calls {
        let mut calls = Calls::default();
        if !words.is_empty() {
            self.seen_content = true;
        }
        const JUDGED: Kinds = Kinds::of(&[
            TokenKind::Ident,
            TokenKind::OWord,
            TokenKind::Param,
            TokenKind::Expr,
            TokenKind::Number,
        ]);
        if !kinds.any(JUDGED) {
            return calls;
        }
        for (ti, t) in tokens.iter().enumerate() {
            let r = t.range();
            match t.kind {
                TokenKind::Ident => {
                    self.seen_content = true;
                    self.ident(src, tokens, ti, &mut calls);
                }
                TokenKind::OWord => {
                    self.seen_content = true;
                    let text = String::from_utf8_lossy(t.bytes(src)).to_string();
                    self.err(r, format!("o-word `{text}`: subroutines, loops and conditionals are not supported"), "expand the o-word code into plain blocks before correcting");
                }
                TokenKind::Param | TokenKind::Expr | TokenKind::Number if !assignment => {
                    let text = String::from_utf8_lossy(t.bytes(src)).to_string();
                    self.err(
                        r,
                        format!("unexpected `{text}` outside a word"),
                        "attach the value to an address (`X12.5`) or remove it",
                    );
                }
                _ => {}
            }
        }
        calls
    }

    /// An identifier at token `ti`: a named value, `MCALL`, a drilling call, or refused.
    fn ident(&mut self, src: &[u8], tokens: &[Token], ti: usize, calls: &mut Calls) {
        let d = self.d;
        let r = tokens[ti].range();
        let name = String::from_utf8_lossy(&src[r.clone()]).to_ascii_uppercase();
        let assigned = tokens
            .get(ti + 1)
            .is_some_and(|n| n.kind == TokenKind::Assign);
        if assigned {
            // `RPL=30`, `VAR=1`: a named value, judged with its instruction
            // (a refused frame, or a plain variable assignment).
        } else if name == "MCALL" && !d.calls.is_empty() {
            calls.mcall = true;
        } else if let Some(ci) = d.calls.iter().position(|c| c.name == name) {
            match tokens.get(ti + 1) {
                Some(a) if a.kind == TokenKind::Args => calls.call = Some((ci, ti + 1)),
                _ => self.err(
                    r,
                    format!("`{name}` needs its argument list"),
                    "write the call as `CYCLE81(RTP, RFP, SDIS, DP, DPR)`",
                ),
            }
        } else if let Some(why) = d.refuse_idents.get(&name) {
            self.err(
                r,
                format!("`{name}` is refused: {why}"),
                "rewrite the program without it, then run holecomp again",
            );
        } else if !d.calls.is_empty() {
            self.err(r, format!("`{name}` looks like a subprogram call, which can place holes holecomp cannot see"), "expand the subprogram into this program before correcting");
        } else {
            self.err(
                r,
                format!("unknown word `{name}`"),
                "remove it or put it in a comment",
            );
        }
    }

    /// The words of a block of literal coordinates alone (`X12.5 Y-3.`, `N20 Z-5.`: the
    /// letters X, Y, Z and R, each a number that [`Interp::sort_words`] takes as it
    /// stands, and block numbers), sorted into `bw` (a default [`BlockWords`]) as
    /// `sort_words` sorts them, without its checks, which such a block passes; `false`
    /// (and `bw` untouched) for any other block, which goes the general way. `kinds`: the
    /// kinds of the block's tokens (only words, spaces, comments and the line end here).
    /// Where the dialect takes all five letters as they stand, the buffer's own notes
    /// answer; else each word is asked.
    #[inline]
    pub(super) fn coordinates_only(
        &mut self,
        kinds: Kinds,
        words: &WordBuf,
        bw: &mut BlockWords,
    ) -> bool {
        if kinds.any(NOT_PLAIN) || words.list.is_empty() || !self.sort_fast {
            return false;
        }
        let axis = if self.plain_letters {
            if !words.plain {
                return false;
            }
            [words.at(0), words.at(1), words.at(2), words.at(3)]
        } else {
            match self.coordinate_words(&words.list) {
                Some(at) => at,
                None => return false,
            }
        };
        self.seen_content = true;
        // Both from the registers: copying `bw.axis` back out of memory right after
        // writing it stalled the load.
        bw.axis = [axis[0], axis[1], axis[2]];
        bw.tap_axis = [axis[0], axis[1], axis[2]];
        bw.r_word = axis[3];
        true
    }

    /// [`Interp::coordinates_only`] word by word, for a dialect that does not take all
    /// of X, Y, Z, R and N as they stand: the last X, Y, Z and R word, or `None`.
    fn coordinate_words(&self, words: &[Word]) -> Option<[Option<usize>; 4]> {
        let d = self.d;
        // X, Y, Z and R (the last of each letter, as the general way takes it).
        let (mut x, mut y, mut z, mut r) = (None, None, None, None);
        for (wi, w) in words.iter().enumerate() {
            let n = w.num?;
            // A whole number without a point is the dialect's question (least
            // increments); the repeat word and unknown letters are checked there too.
            if !d.letters[w.letter as usize] || d.repeat_word == Some(w.letter) {
                return None;
            }
            let slot = match w.letter {
                b'X' => &mut x,
                b'Y' => &mut y,
                b'Z' => &mut z,
                b'R' => &mut r,
                // A block number means nothing to the interpreter.
                b'N' => continue,
                _ => return None,
            };
            if !n.has_point() && n.value != 0.0 {
                return None;
            }
            *slot = Some(wi);
        }
        Some([x, y, z, r])
    }

    /// Checks each word against the dialect and sorts out the G and M codes. Modal
    /// settings without a motion of their own (G90/G91, the plane, G98/G99) take effect
    /// here, in word order.
    pub(super) fn sort_words(
        &mut self,
        src: &[u8],
        tokens: &[Token],
        words: &mut [Word],
        calls: Calls,
    ) -> BlockWords {
        let d = self.d;
        let mut bw = BlockWords {
            calls,
            ..BlockWords::default()
        };
        let mut data_block = false; // G10 L1: the words are table data, not a move
        let mut least_increments: Vec<usize> = Vec::new();
        let cx = Context::of(words);
        for wi in 0..words.len() {
            let w = &words[wi];
            let r = tokens[w.tok].range();
            let text = Lossy(&src[r.clone()]);
            let letter = w.letter;
            if !d.letters[letter as usize] {
                self.err(
                    r,
                    format!(
                        "unknown word `{text}`: `{}` is not an address of the {} dialect",
                        letter as char, d.name
                    ),
                    "remove it or put it in a comment",
                );
                continue;
            }
            if letter == b'@' || letter == b'^' {
                self.err(r, format!("polar coordinate `{text}` makes the hole position depend on a radius and an angle"), "write Cartesian X and Y instead");
                continue;
            }
            let Some(n) = w.num else {
                if matches!(
                    letter,
                    b'X' | b'Y' | b'Z' | b'R' | b'G' | b'M' | b'K' | b'L' | b'N'
                ) {
                    self.err(r, format!("parametric value in `{text}`: holecomp needs the literal number to know where the hole is"), "evaluate the parameters or expressions and write plain numbers");
                }
                continue;
            };
            match letter {
                b'G' => {
                    let Some(c) = code_of(n.value) else {
                        self.err(r, format!("`{text}` is no G code: a code is exactly the number written (`G81`, `G84.2`), never rounded to one"), "write the code as the control documents it");
                        continue;
                    };
                    data_block |= self.g_code(c, wi, r, text, &cx, &mut bw);
                }
                b'M' => self.m_code(n, r, text, &mut bw),
                b'X' | b'Y' | b'Z' | b'R' => {
                    // Zero is zero in any increment.
                    if !n.has_point() && n.value != 0.0 {
                        match d.integer_coordinates {
                            IntegerCoordinates::Refuse => self.err(r, format!("`{text}` has no decimal point: on {} controls it may mean least increments (e.g. 0.001 mm each) rather than whole units", d.name), &format!("write `{text}.` for whole units, or set `numbers.integer_coordinates` in a dialect file for your control")),
                            IntegerCoordinates::LeastIncrement => least_increments.push(wi),
                            IntegerCoordinates::Units => {}
                        }
                    }
                    match letter {
                        b'X' => bw.axis[0] = Some(wi),
                        b'Y' => bw.axis[1] = Some(wi),
                        b'Z' => bw.axis[2] = Some(wi),
                        _ => bw.r_word = Some(wi),
                    }
                }
                b'L' if d.repeat_word != Some(b'L') && !d.calls.is_empty() => {
                    self.err(r, format!("`{text}` is a subprogram call, which can place holes holecomp cannot see"), "expand the subprogram into this program before correcting");
                }
                b'A' | b'B' | b'C' | b'U' | b'V' | b'W'
                    if !d.harmless_axes[letter as usize] && !cx.macro_call =>
                {
                    self.err(r, format!("`{text}` moves a rotary or parallel axis (A/B/C, U/V/W): holecomp corrects holes drilled in G17 with the tool along Z only"), "remove the axis word, or declare the letter in `harmless_axes` of a dialect file if that axis never moves the part or the tool while drilling");
                }
                b'F' => {
                    self.st.feed = Some(n.value);
                    self.st.f0_warned = false;
                    bw.f_word = Some(wi);
                }
                _ => {}
            }
            if Some(letter) == d.repeat_word {
                bw.repeat_word = Some(wi);
            }
        }
        self.scale_least_increments(words, &least_increments, bw.new_units);
        bw.tap_axis = bw.axis;
        if bw.rigid_tap.is_some() {
            // `G33.1 Z-10 K1.25`: the Z is the tap's depth, not a move of its own.
            bw.axis = [None; 3];
            bw.new_motion = None;
        }
        if data_block || bw.z_home {
            // `G10 L1 P1 Z0.5`, `G28 Z0`: the axis words are data, not a move target.
            bw.axis = [None; 3];
            bw.r_word = None;
            bw.repeat_word = None;
        }
        if bw.new_units.is_some() {
            self.units_seen = true;
        }
        bw
    }

    /// A G code `c` (word `wi`, written `text` at `r`). Returns whether it makes the block table data
    /// (`G10` with a harmless L).
    fn g_code(
        &mut self,
        c: Code,
        wi: usize,
        r: std::ops::Range<usize>,
        text: Lossy<'_>,
        cx: &Context,
        bw: &mut BlockWords,
    ) -> bool {
        let d = self.d;
        if c == 100
            && cx
                .l_value
                .is_some_and(|l| l.fract() == 0.0 && d.g10_harmless_l.contains(&(l as u32)))
        {
            // A tool table entry: no offset changes where a hole is.
            return true;
        }
        if c == 331 && d.rigid_tap {
            bw.rigid_tap = Some(wi);
        } else if (c == 280 || c == 300) && cx.z_alone {
            // The usual retract before a tool change: Z goes up to the
            // reference point, X and Y stay.
            bw.z_home = true;
        } else if let Some(why) = d.refuse_g.get(&c) {
            self.err(
                r,
                format!("`{text}` is refused: {why}"),
                "rewrite the program without it, then run holecomp again",
            );
        } else if let Some(i) = d.motion.iter().position(|m| *m == c) {
            bw.new_motion = Some([Motion::Rapid, Motion::Feed, Motion::Arc, Motion::Arc][i]);
        } else if d.cycles.contains(&c) {
            bw.new_motion = Some(Motion::Cycle(c));
            bw.cycle_word = Some(wi);
        } else if d.cycle_cancel.contains(&c) {
            bw.new_motion = Some(Motion::None);
        } else if d.inch.contains(&c) {
            bw.new_units = Some(Units::Inch);
        } else if d.mm.contains(&c) {
            bw.new_units = Some(Units::Mm);
        } else if d.absolute.contains(&c) {
            self.st.incremental = false;
        } else if d.incremental.contains(&c) {
            self.st.incremental = true;
        } else if let Some(i) = d.plane.iter().position(|p| *p == c) {
            self.st.plane = i;
        } else if Some(c) == d.return_initial {
            self.st.retract_r = false;
        } else if Some(c) == d.return_r {
            self.st.retract_r = true;
        } else if c == 530 {
            bw.machine_coords = true;
        } else if !d.ignored.contains(&c) {
            self.err(r, format!("G code `{text}` is not known to the {} dialect", d.name), "if it does not move the machine or change coordinates, list it under `modal_groups.ignored` in a dialect file (--dialect FILE)");
        }
        false
    }

    /// An M code word with value `n` at `r`.
    fn m_code(
        &mut self,
        n: Number,
        r: std::ops::Range<usize>,
        text: Lossy<'_>,
        bw: &mut BlockWords,
    ) {
        let d = self.d;
        let Some(c) = code_of(n.value) else {
            self.err(r, format!("`{text}` is no M code: a code is exactly the number written (`M30`), never rounded to one"), "write the code as the control documents it");
            return;
        };
        if let Some(why) = d.refuse_m.get(&c) {
            self.err(
                r,
                format!("`{text}` is refused: {why}"),
                "rewrite the program without it, then run holecomp again",
            );
        } else if d.end_codes.contains(&c) {
            bw.end_after = true;
        }
    }

    /// `X25000` on a least-increment control: the increments of the units in force (a
    /// unit word in this block counts). A corrected value is written with a point,
    /// which such controls read as whole units.
    fn scale_least_increments(&self, words: &mut [Word], which: &[usize], units: Option<Units>) {
        if which.is_empty() {
            return;
        }
        let inc = match units.unwrap_or(self.st.units) {
            Units::Mm => self.d.least_increment.0,
            Units::Inch => self.d.least_increment.1,
        };
        for &wi in which {
            if let Some(n) = words[wi].num.as_mut() {
                n.value *= inc;
            }
        }
    }
}
