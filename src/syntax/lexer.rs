//! The line lexer. One call lexes one block (up to and including its line end), so the
//! interpreter can stream a million-line program through a reusable token buffer.

use super::number::{is_space, number_at, scan_number, scan_plain};
use super::{Diagnostic, Number, Token, TokenKind};

/// The lexical choices that differ between controllers (set by the dialect).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LexOptions {
    /// `(` opens a comment that `)` closes (Fanuc, LinuxCNC). Where false, `(` after an
    /// identifier opens an argument list (Sinumerik).
    pub paren_comments: bool,
    /// `;` opens a comment to the end of the line.
    pub semicolon_comments: bool,
    /// Spaces and tabs may stand inside a word (`X +0. 12`), as LinuxCNC allows.
    pub spaces_in_words: bool,
    /// `X=10.5` assigns a value to an address (Sinumerik).
    pub assign_words: bool,
    /// `o100` and `o<name>` are o-words (LinuxCNC) rather than program numbers.
    pub o_words: bool,
}

impl Default for LexOptions {
    fn default() -> Self {
        LexOptions {
            paren_comments: true,
            semicolon_comments: true,
            spaces_in_words: true,
            assign_words: false,
            o_words: false,
        }
    }
}

/// The end of the run of bytes from `i` (before `end`) that `keep` accepts.
fn run_end(src: &[u8], mut i: usize, end: usize, keep: impl Fn(u8) -> bool) -> usize {
    while i < end && keep(src[i]) {
        i += 1;
    }
    i
}

fn line_end(src: &[u8], pos: usize) -> usize {
    memchr_newline(&src[pos..]).map_or(src.len(), |k| pos + k)
}

fn memchr_newline(s: &[u8]) -> Option<usize> {
    memchr::memchr2(b'\n', b'\r', s)
}

/// Receives each word of a block as the lexer finds it: the interpreter's word buffer,
/// so a number goes from the digit loop to the block's words in one store.
pub(crate) trait WordSink {
    /// Whether the values are wanted (else a number is only delimited).
    const VALUES: bool;
    /// A word: the index of its token, its letter as written, its value when it is a
    /// literal number (and [`WordSink::VALUES`] is set).
    fn word(&mut self, tok: usize, letter: u8, num: Option<Number>);
}

/// Wants no words ([`lex_line`]).
struct NoWords;

impl WordSink for NoWords {
    const VALUES: bool = false;
    #[inline]
    fn word(&mut self, _: usize, _: u8, _: Option<Number>) {}
}

/// The kinds of the tokens of one block, as a set (bit `1 << kind as u32`), so the
/// interpreter asks "is there an assignment, an identifier, anything at all?" without
/// walking the tokens again.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Kinds(u32);

impl Kinds {
    /// Whether a token of `kind` is in the block.
    pub(crate) fn has(self, kind: TokenKind) -> bool {
        self.0 & (1 << kind as u32) != 0
    }

    /// The set of `kinds` (for a constant that [`Kinds::any`] tests in one step).
    pub(crate) const fn of(kinds: &[TokenKind]) -> Kinds {
        let mut bits = 0;
        let mut i = 0;
        while i < kinds.len() {
            bits |= 1 << kinds[i] as u32;
            i += 1;
        }
        Kinds(bits)
    }

    /// Whether a token of any of the kinds in `set` is in the block.
    pub(crate) fn any(self, set: Kinds) -> bool {
        self.0 & set.0 != 0
    }

    /// Whether the block has a token other than spaces, comments and its line end.
    pub(crate) fn significant(self) -> bool {
        const BLANK: Kinds = Kinds::of(&[TokenKind::Space, TokenKind::Comment, TokenKind::Newline]);
        self.0 & !BLANK.0 != 0
    }
}

struct Lexer<'a, 'b, W> {
    src: &'a [u8],
    end: usize,
    opts: &'a LexOptions,
    tokens: &'b mut Vec<Token>,
    diags: &'b mut Vec<Diagnostic>,
    /// Where each word goes as it is found, with its value, so the interpreter need not
    /// scan it again.
    words: &'b mut W,
    /// The kinds of the tokens pushed.
    kinds: u32,
}

impl<W: WordSink> Lexer<'_, '_, W> {
    /// The error of a word letter `b` (at `i`, its token from `start`) without a value:
    /// `prefix` says what it is (`"address "`, or nothing). Returns the offset after it.
    fn no_value(&mut self, start: usize, i: usize, b: u8, prefix: &str, help: &str) -> usize {
        let i = i + 1;
        self.error(
            start,
            i,
            format!("{prefix}`{}` has no value", b as char),
            help,
        );
        i
    }

    /// The line end at `self.end` (CR-LF, LF or a lone CR) as a newline token; the offset
    /// after it (the next line's start), or `self.end` at the end of the source.
    fn line_end_token(&mut self) -> usize {
        let (src, end) = (self.src, self.end);
        if end >= src.len() {
            return end;
        }
        let nl = if src[end] == b'\r' && src.get(end + 1) == Some(&b'\n') {
            2
        } else {
            1
        };
        self.push(TokenKind::Newline, end, end + nl);
        end + nl
    }

    #[inline]
    fn push(&mut self, kind: TokenKind, start: usize, end: usize) {
        self.kinds |= 1 << kind as u32;
        if kind == TokenKind::Error {
            if let Some(last) = self.tokens.last_mut() {
                if last.kind == TokenKind::Error && last.end as usize == start {
                    last.end = end as u32;
                    if let Some(d) = self.diags.last_mut() {
                        if d.range.end == start {
                            d.range.end = end;
                        }
                    }
                    return;
                }
            }
        }
        self.tokens.push(Token {
            kind,
            start: start as u32,
            end: end as u32,
        });
    }

    fn error(&mut self, start: usize, end: usize, message: String, help: &str) {
        let merged = matches!(self.tokens.last(), Some(t) if t.kind == TokenKind::Error && t.end as usize == start);
        if !merged {
            self.diags
                .push(Diagnostic::error(start..end, message).with_help(help));
        }
        self.push(TokenKind::Error, start, end);
    }

    /// The end of a bracketed run opened at `start` (`[`/`]` or `(`/`)`), nesting allowed.
    fn balanced(&self, start: usize, open: u8, close: u8) -> Option<usize> {
        let mut depth = 0usize;
        for i in start..self.end {
            let b = self.src[i];
            if b == open {
                depth += 1;
            } else if b == close {
                depth -= 1;
                if depth == 0 {
                    return Some(i + 1);
                }
            }
        }
        None
    }

    /// After an address letter (or `=`): the value, returning the end of the word and,
    /// when the caller asked for numbers, its number. Returned by value (not kept in the
    /// lexer), so the number stays in registers on its way to the caller's buffer.
    #[inline]
    fn word_value(&mut self, letter_at: usize, mut i: usize) -> Option<(usize, Option<Number>)> {
        let src = self.src;
        if self.opts.spaces_in_words {
            while i < self.end && is_space(src[i]) {
                i += 1;
            }
        }
        if i >= self.end {
            return None;
        }
        match src[i] {
            b'#' => Some((self.param_end(i), None)),
            b'[' => self.balanced(i, b'[', b']').map(|e| (e, None)),
            b'0'..=b'9' | b'.' | b'+' | b'-' => {
                let n = scan_number(src, i, self.end, self.opts.spaces_in_words, W::VALUES)?;
                Some((n.end as usize, Some(n)))
            }
            b'=' if self.opts.assign_words && i == letter_at + 1 => {
                // `X=10.5`, `X=IC(5)`, `X=R1`: the value runs to the next space or comment.
                let mut j = i + 1;
                let mut depth = 0i32;
                while j < self.end {
                    let b = src[j];
                    if depth == 0 && (is_space(b) || b == b';') {
                        break;
                    }
                    if b == b'(' {
                        depth += 1;
                    } else if b == b')' {
                        depth -= 1;
                    }
                    j += 1;
                }
                if j == i + 1 {
                    None
                } else {
                    let n = W::VALUES
                        .then(|| number_at(src, i + 1, j, false).filter(|n| n.end as usize == j))
                        .flatten();
                    Some((j, n))
                }
            }
            _ => None,
        }
    }

    /// End of a `#` parameter reference starting at `i` (`#12`, `#<name>`, `#[..]`, `##1`).
    fn param_end(&self, i: usize) -> usize {
        let src = self.src;
        let mut j = i + 1;
        while j < self.end && src[j] == b'#' {
            j += 1;
        }
        if j < self.end && src[j] == b'<' {
            return src[j..self.end]
                .iter()
                .position(|&b| b == b'>')
                .map_or(self.end, |k| j + k + 1);
        }
        if j < self.end && src[j] == b'[' {
            return self.balanced(j, b'[', b']').unwrap_or(self.end);
        }
        while j < self.end && src[j].is_ascii_digit() {
            j += 1;
        }
        j
    }

    /// The general lexer, from `i` to the line end; `at_block_start`: no token but
    /// spaces stands before `i` in the block.
    fn run(&mut self, mut i: usize, mut at_block_start: bool) {
        let src = self.src;
        while i < self.end {
            let b = src[i];
            let start = i;
            match b {
                b' ' | b'\t' => {
                    i = run_end(src, i, self.end, is_space);
                    self.push(TokenKind::Space, start, i);
                    continue;
                }
                b'(' if self.opts.paren_comments => {
                    match src[i..self.end].iter().position(|&c| c == b')') {
                        Some(k) => {
                            i += k + 1;
                            self.push(TokenKind::Comment, start, i);
                        }
                        None => {
                            i = self.end;
                            self.error(
                                start,
                                i,
                                "unterminated comment: `(` has no closing `)` on this line".into(),
                                "close the comment with `)` before the end of the line",
                            );
                        }
                    }
                }
                b';' if self.opts.semicolon_comments => {
                    i = self.end;
                    self.push(TokenKind::Comment, start, i);
                }
                b'%' => {
                    i = self.end;
                    self.push(TokenKind::Percent, start, i);
                }
                b'/' if at_block_start => {
                    i += 1;
                    if i < self.end && (b'1'..=b'9').contains(&src[i]) {
                        i += 1;
                    }
                    self.push(TokenKind::BlockDelete, start, i);
                }
                b'#' => {
                    i = self.param_end(i);
                    self.push(TokenKind::Param, start, i);
                }
                b'[' => match self.balanced(i, b'[', b']') {
                    Some(e) => {
                        i = e;
                        self.push(TokenKind::Expr, start, i);
                    }
                    None => {
                        i = self.end;
                        self.error(
                            start,
                            i,
                            "unterminated expression: `[` has no closing `]` on this line".into(),
                            "close the expression with `]`",
                        );
                    }
                },
                b'=' => {
                    i += 1;
                    self.push(TokenKind::Assign, start, i);
                }
                b':' if i + 1 < self.end && src[i + 1].is_ascii_digit() => {
                    i = run_end(src, i + 1, self.end, |b| b.is_ascii_digit());
                    self.push(TokenKind::ProgramNumber, start, i);
                }
                b'0'..=b'9' | b'.' | b'+' | b'-' => {
                    match scan_number(src, i, self.end, self.opts.spaces_in_words, false) {
                        Some(n) => {
                            i = n.end as usize;
                            if i < self.end && (src[i] == b'.' || src[i].is_ascii_digit()) {
                                let e = self.malformed_end(i);
                                self.error(
                                    start,
                                    e,
                                    "malformed number".into(),
                                    "write one decimal number, e.g. `12.5`",
                                );
                                i = e;
                            } else {
                                self.push(TokenKind::Number, start, i);
                            }
                        }
                        None => {
                            i += 1;
                            self.error(
                                start,
                                i,
                                format!("unexpected `{}`", show_byte(b)),
                                "remove it or put it in a comment",
                            );
                        }
                    }
                }
                b'@' | b'^' => {
                    // LinuxCNC polar words: lexed as words so the interpreter can refuse them.
                    match self.word_value(i, i + 1) {
                        Some((e, n)) => {
                            i = e;
                            self.push(TokenKind::Word, start, i);
                            self.hand_over(b, n);
                        }
                        None => i = self.no_value(start, i, b, "", "give the word a number"),
                    }
                }
                _ if b.is_ascii_alphabetic() => i = self.letters(start),
                _ => {
                    i += 1;
                    self.error(
                        start,
                        i,
                        format!("unexpected {}", describe_byte(b)),
                        "remove it, or put it in a comment",
                    );
                }
            }
            at_block_start = false;
        }
    }

    /// A token starting with a letter at `start`: an o-word, a multi-letter identifier
    /// (with its argument list where `(` opens one), or an address word. Returns its end.
    fn letters(&mut self, start: usize) -> usize {
        let src = self.src;
        let b = src[start];
        let mut i = start;
        let letters = src[i..self.end]
            .iter()
            .take_while(|c| c.is_ascii_alphabetic() || **c == b'_')
            .count();
        if self.opts.o_words
            && (b == b'o' || b == b'O')
            && i + 1 < self.end
            && (src[i + 1] == b'<' || src[i + 1].is_ascii_digit())
        {
            i += 1;
            if src[i] == b'<' {
                i = src[i..self.end]
                    .iter()
                    .position(|&c| c == b'>')
                    .map_or(self.end, |k| i + k + 1);
            } else {
                while i < self.end && src[i].is_ascii_digit() {
                    i += 1;
                }
            }
            self.push(TokenKind::OWord, start, i);
        } else if letters >= 2 {
            i += src[i..self.end]
                .iter()
                .take_while(|c| c.is_ascii_alphanumeric() || **c == b'_')
                .count();
            self.push(TokenKind::Ident, start, i);
            if !self.opts.paren_comments && i < self.end && src[i] == b'(' {
                let s = i;
                match self.balanced(i, b'(', b')') {
                    Some(e) => {
                        i = e;
                        self.push(TokenKind::Args, s, i);
                    }
                    None => {
                        i = self.end;
                        self.error(
                            s,
                            i,
                            "unterminated argument list: `(` has no closing `)`".into(),
                            "close the argument list with `)`",
                        );
                    }
                }
            }
        } else {
            match self.word_value(i, i + 1) {
                Some((e, n)) => {
                    i = e;
                    if i < self.end && (src[i] == b'.' || src[i].is_ascii_digit()) {
                        let e = self.malformed_end(i);
                        self.error(
                            start,
                            e,
                            format!("malformed number in `{}` word", b as char),
                            "write one decimal number, e.g. `X12.5`",
                        );
                        i = e;
                    } else {
                        self.push(TokenKind::Word, start, i);
                        self.hand_over(b, n);
                    }
                }
                None => {
                    i = self.no_value(
                        start,
                        i,
                        b,
                        "address ",
                        "give the address a number, e.g. `X12.5`, or put the text in a comment",
                    )
                }
            }
        }
        i
    }

    /// Gives the word just pushed (its letter `letter`, its value `n`) to the sink.
    #[inline]
    fn hand_over(&mut self, letter: u8, n: Option<Number>) {
        self.words.word(self.tokens.len() - 1, letter, n);
    }

    fn malformed_end(&self, mut i: usize) -> usize {
        while i < self.end && (self.src[i] == b'.' || self.src[i].is_ascii_digit()) {
            i += 1;
        }
        i
    }
}

fn show_byte(b: u8) -> String {
    if b.is_ascii_graphic() {
        (b as char).to_string()
    } else {
        format!("\\x{b:02x}")
    }
}

fn describe_byte(b: u8) -> String {
    if b.is_ascii_graphic() {
        format!("`{}`", b as char)
    } else {
        format!("byte 0x{b:02x}")
    }
}

/// The usual shape of a block in one pass, without first finding its line end:
/// address words with literal numbers (`X12.5`), spaces, `( )` and `;` comments and the
/// line end, pushed as the general lexer pushes them, the kinds of the tokens going to
/// `kinds`. At the first byte that could mean anything else (another token, an error, a
/// number with spaces inside, a value after a space) it stops at that token's start:
/// `Err(i)` with `i` where the general lexer goes on (the tokens before it are the ones
/// it would have made, for it looks at nothing before a token but whether one stood
/// there). `Ok(next)` when the block is done, `next` being the offset of the next block.
/// A function of its own, not a [`Lexer`] method: the usual block builds no lexer, and
/// the buffers and kinds stay in registers (the kinds, updated in memory by byte-wide
/// writes, stalled the word-wide load after them).
/// With `TOKENS` false no token is stored (the kinds are still gathered), and each word
/// goes to the sink with the token index `usize::MAX` ([`lex_plain_words`]).
#[inline(always)]
fn fast<W: WordSink, const TOKENS: bool>(
    src: &[u8],
    pos: usize,
    opts: &LexOptions,
    tokens: &mut Vec<Token>,
    words: &mut W,
    kinds: &mut u32,
) -> Result<usize, usize> {
    let n = src.len();
    let mut i = pos;
    let mut token = |tokens: &mut Vec<Token>, kind: TokenKind, start: usize, end: usize| {
        *kinds |= 1 << kind as u32;
        if TOKENS {
            tokens.push(Token {
                kind,
                start: start as u32,
                end: end as u32,
            });
        }
    };
    while i < n {
        let b = src[i];
        let start = i;
        match b {
            b' ' | b'\t' => {
                // Mostly one space between words.
                i += 1;
                if i < n && is_space(src[i]) {
                    i = run_end(src, i, n, is_space);
                }
                token(tokens, TokenKind::Space, start, i);
            }
            b'\n' | b'\r' => {
                let nl = if b == b'\r' && src.get(i + 1) == Some(&b'\n') {
                    2
                } else {
                    1
                };
                token(tokens, TokenKind::Newline, i, i + nl);
                return Ok(i + nl);
            }
            b'(' if opts.paren_comments => match memchr::memchr3(b')', b'\n', b'\r', &src[i..]) {
                Some(k) if src[i + k] == b')' => {
                    i += k + 1;
                    token(tokens, TokenKind::Comment, start, i);
                }
                _ => return Err(start),
            },
            b';' if opts.semicolon_comments => {
                i = line_end(src, i);
                token(tokens, TokenKind::Comment, start, i);
            }
            b'A'..=b'Z' | b'a'..=b'z' => {
                // One letter and a number right after it; `o` words and letters followed
                // by anything else (no digit right after the letter, or a number with
                // spaces inside) go the general way.
                if opts.o_words && (b == b'o' || b == b'O') {
                    return Err(start);
                }
                let Some(num) = scan_plain(src, i + 1, n, opts.spaces_in_words, W::VALUES) else {
                    return Err(start);
                };
                i = num.end as usize;
                // A second point (`X1.2.3`) is malformed; no digit follows the number
                // (its digit runs end at a byte that is none, or at `n`).
                if src.get(i) == Some(&b'.') {
                    return Err(start);
                }
                token(tokens, TokenKind::Word, start, i);
                let tok = if TOKENS { tokens.len() - 1 } else { usize::MAX };
                words.word(tok, b, Some(num));
            }
            _ => return Err(start),
        }
    }
    Ok(n)
}

/// Lexes the block starting at `pos` up to and including its line end, appending tokens
/// and diagnostics. Returns the offset of the next block.
pub(crate) fn lex_line(
    src: &[u8],
    pos: usize,
    opts: &LexOptions,
    tokens: &mut Vec<Token>,
    diags: &mut Vec<Diagnostic>,
) -> usize {
    lex_line_words(src, pos, opts, tokens, diags, &mut NoWords).0
}

/// [`lex_line`], also handing every word to `words` as it is found (with its value,
/// when the sink wants values), so the interpreter scans each number once. Returns the
/// offset of the next block and the kinds of the block's tokens.
#[inline]
pub(crate) fn lex_line_words<W: WordSink>(
    src: &[u8],
    pos: usize,
    opts: &LexOptions,
    tokens: &mut Vec<Token>,
    diags: &mut Vec<Diagnostic>,
    words: &mut W,
) -> (usize, Kinds) {
    let mut kinds = 0;
    let at = match fast::<W, true>(src, pos, opts, tokens, words, &mut kinds) {
        Ok(next) => return (next, Kinds(kinds)),
        Err(at) => at,
    };
    let mut lx = Lexer {
        src,
        end: line_end(src, at),
        opts,
        tokens,
        diags,
        words,
        kinds,
    };
    // The block's tokens so far are spaces, or there are none.
    let at_block_start = lx.kinds & !(1 << TokenKind::Space as u32) == 0;
    lx.run(at, at_block_start);
    let next = lx.line_end_token();
    (next, Kinds(lx.kinds))
}

/// The usual block at `pos` (address words with literal numbers, spaces, comments, the
/// line end: what [`lex_line_words`] reads in its one-pass fast path) without storing
/// its tokens, for a reader that needs none: its words go to `words` with the token
/// index `usize::MAX`. `Some` (the next block's offset and the block's kinds) when the
/// block was read whole; `None` when it is anything else, for the caller to lex again
/// with [`lex_line_words`] (after clearing `words`).
#[inline(always)]
pub(crate) fn lex_plain_words<W: WordSink>(
    src: &[u8],
    pos: usize,
    opts: &LexOptions,
    words: &mut W,
) -> Option<(usize, Kinds)> {
    let mut kinds = 0;
    let mut none = Vec::new();
    fast::<W, false>(src, pos, opts, &mut none, words, &mut kinds)
        .ok()
        .map(|next| (next, Kinds(kinds)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Collects the words for the tests.
    impl WordSink for Vec<(usize, u8, Option<Number>)> {
        const VALUES: bool = true;
        fn word(&mut self, tok: usize, letter: u8, num: Option<Number>) {
            self.push((tok, letter, num));
        }
    }

    /// Lexed words, for comparing: token index, letter and the number's bits.
    type Words = Vec<(usize, u8, Option<Number>)>;

    /// Every block of `src` by the general lexer alone (no fast path).
    fn general(src: &[u8], opts: &LexOptions) -> (Vec<Token>, Vec<Diagnostic>, Words, Vec<u32>) {
        let (mut tokens, mut diags, mut words, mut kinds) = (vec![], vec![], vec![], vec![]);
        let mut pos = 0;
        while pos < src.len() {
            let end = line_end(src, pos);
            let mut lx = Lexer {
                src,
                end,
                opts,
                tokens: &mut tokens,
                diags: &mut diags,
                words: &mut words,
                kinds: 0,
            };
            lx.run(pos, true);
            pos = lx.line_end_token();
            kinds.push(lx.kinds);
        }
        (tokens, diags, words, kinds)
    }

    /// Every block of `src` as the interpreter lexes it (fast path first). Where the
    /// block can be read without its tokens ([`lex_plain_words`]), that reading must
    /// give the same next offset, kinds and words (but the token indices); returns how
    /// many blocks were so read, last.
    fn fused(
        src: &[u8],
        opts: &LexOptions,
    ) -> (Vec<Token>, Vec<Diagnostic>, Words, Vec<u32>, usize) {
        let (mut tokens, mut diags, mut words, mut kinds) = (vec![], vec![], vec![], vec![]);
        let mut pos = 0;
        let mut plain = 0;
        while pos < src.len() {
            let from = words.len();
            let (next, k) = lex_line_words(src, pos, opts, &mut tokens, &mut diags, &mut words);
            let mut alone: Words = vec![];
            if let Some((n, pk)) = lex_plain_words(src, pos, opts, &mut alone) {
                plain += 1;
                assert_eq!((n, pk), (next, k), "{:?}", String::from_utf8_lossy(src));
                assert_eq!(alone.len(), words.len() - from);
                for (a, w) in alone.iter().zip(&words[from..]) {
                    assert!(
                        a.0 == usize::MAX && a.1 == w.1 && a.2 == w.2,
                        "{a:?} vs {w:?}"
                    );
                }
            }
            kinds.push(k.0);
            pos = next;
        }
        (tokens, diags, words, kinds, plain)
    }

    /// The one-pass path for the usual block makes exactly the tokens, words, values,
    /// diagnostics and kinds the general lexer makes, on random programs of the bytes
    /// that decide between them, in every lexical choice of the dialects.
    #[test]
    fn the_fast_block_path_agrees_with_the_general_lexer() {
        let alphabet: &[&[u8]] = &[
            b"X",
            b"y",
            b"O",
            b"o",
            b"G",
            b"N",
            b"1",
            b"25",
            b"0",
            b".",
            b"-",
            b"+",
            b" ",
            b"\t",
            b"(",
            b")",
            b";",
            b"\n",
            b"\r",
            b"\r\n",
            b"%",
            b"/",
            b"#",
            b"[",
            b"]",
            b"=",
            b"@",
            b"_",
            b"\xe9",
            b"12345678901234567",
            b"MCALL",
            b"X12.5",
            b"Y-.5 ",
            b"Z1.",
        ];
        let options = [
            LexOptions::default(),
            LexOptions {
                spaces_in_words: false,
                ..LexOptions::default()
            },
            LexOptions {
                paren_comments: false,
                assign_words: true,
                spaces_in_words: false,
                ..LexOptions::default()
            },
            LexOptions {
                o_words: true,
                semicolon_comments: false,
                ..LexOptions::default()
            },
        ];
        let mut next = crate::testing::xorshift(0x853c_49e6_748f_ea9bu64);
        let mut plain_blocks = 0;
        for case in 0..40_000 {
            let len = (next() % 24) as usize;
            let src: Vec<u8> = (0..len)
                .flat_map(|_| {
                    alphabet[(next() % alphabet.len() as u64) as usize]
                        .iter()
                        .copied()
                })
                .collect();
            let opts = &options[case % options.len()];
            let (gt, gd, gw, gk) = general(&src, opts);
            let (ft, fd, fw, fk, plain) = fused(&src, opts);
            plain_blocks += plain;
            let shown = String::from_utf8_lossy(&src);
            assert_eq!(ft, gt, "tokens of {shown:?} with {opts:?}");
            assert_eq!(fk, gk, "kinds of {shown:?} with {opts:?}");
            assert_eq!(fw.len(), gw.len(), "words of {shown:?}");
            for (f, g) in fw.iter().zip(&gw) {
                let same_num = match (f.2, g.2) {
                    (Some(a), Some(b)) => {
                        a.range() == b.range()
                            && a.form == b.form
                            && a.value.to_bits() == b.value.to_bits()
                    }
                    (a, b) => a.is_none() && b.is_none(),
                };
                assert!(
                    f.0 == g.0 && f.1 == g.1 && same_num,
                    "word {f:?} vs {g:?} of {shown:?}"
                );
            }
            let fd: Vec<_> = fd.iter().map(|d| format!("{d:?}")).collect();
            let gd: Vec<_> = gd.iter().map(|d| format!("{d:?}")).collect();
            assert_eq!(fd, gd, "diagnostics of {shown:?} with {opts:?}");
        }
        // The token-less reading is worth comparing only if it read many blocks.
        assert!(plain_blocks > 10_000, "{plain_blocks}");
    }
}
