//! The lossless syntax layer: bytes in, tokens and diagnostics out.
//!
//! It works over bytes, not `&str`, because shop files carry Latin-1 comments. Every input
//! byte belongs to exactly one token, so concatenating the tokens gives the input back for
//! any input, valid or not. Lexing never fails: content it does not understand becomes an
//! [`TokenKind::Error`] token with a [`Diagnostic`]. This layer knows nothing of machines:
//! the few lexical choices that differ between controllers (which characters open a
//! comment, whether a word may contain spaces) come in as [`LexOptions`].

pub mod diagnostic;
mod lexer;
mod number;

pub use diagnostic::{Diagnostic, Severity};
pub(crate) use lexer::lex_line;
pub use lexer::LexOptions;
pub(crate) use lexer::{lex_line_words, lex_plain_words, Kinds, WordSink};
pub use number::{number_at, Number};

use std::ops::Range;

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TokenKind {
    /// `\n`, `\r\n` or a lone `\r`.
    Newline,
    /// Spaces and tabs between other tokens.
    Space,
    /// A `( ... )` comment, or a `;` comment running to the end of the line.
    Comment,
    /// A `%` tape marker line, or a Sinumerik `%_N_NAME_MPF` header, up to the line end.
    Percent,
    /// Block delete `/` or `/1`..`/9` at the start of a block.
    BlockDelete,
    /// A letter and its value: `X-.5`, `G81`, `N10`, `X#101`, `X[1+2]`, `X=10.5`.
    Word,
    /// A `:` program number (`:1234`).
    ProgramNumber,
    /// A LinuxCNC/Fanuc `#` parameter reference outside a word: `#101`, `#<name>`.
    Param,
    /// A bracketed `[...]` expression outside a word.
    Expr,
    /// A multi-letter identifier: `MCALL`, `CYCLE81`, `ROT`, `GOTO`, `sub`.
    Ident,
    /// The parenthesised argument list after an identifier in dialects whose `(` is not
    /// a comment: `(10,0,2,-5)`.
    Args,
    /// An `=` of an assignment (`#1=5`, `R1=3`).
    Assign,
    /// A number that stands alone (the value of an assignment).
    Number,
    /// A LinuxCNC o-word: `o100`, `o<name>`.
    OWord,
    /// Bytes the lexer does not understand; always carries a diagnostic.
    Error,
}

/// A token: a kind and the byte range it covers in the source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Token {
    /// What it is.
    pub kind: TokenKind,
    /// First byte, as an offset into the whole source.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Token {
    /// The byte range of the token.
    pub fn range(&self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    /// The token's bytes.
    pub fn bytes<'a>(&self, src: &'a [u8]) -> &'a [u8] {
        &src[self.range()]
    }
}

/// A lossless token stream of a whole program, split into blocks (lines).
#[derive(Clone, Debug)]
pub struct Tree {
    /// Every token, in source order; they cover the source without gaps or overlaps.
    pub tokens: Vec<Token>,
    /// Each block as a range of `tokens`, newline token included.
    pub blocks: Vec<Range<usize>>,
    /// What the lexer could not understand.
    pub diagnostics: Vec<Diagnostic>,
}

impl Tree {
    /// Glues the tokens back together: the source, byte for byte.
    pub fn print(&self, src: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(src.len());
        for t in &self.tokens {
            out.extend_from_slice(t.bytes(src));
        }
        out
    }
}

/// Lexes a whole program into a [`Tree`]. Never fails.
pub fn parse(src: &[u8], opts: &LexOptions) -> Tree {
    let mut tokens = Vec::new();
    let mut blocks = Vec::new();
    let mut diagnostics = Vec::new();
    let mut pos = 0;
    while pos < src.len() {
        let first = tokens.len();
        pos = lex_line(src, pos, opts, &mut tokens, &mut diagnostics);
        blocks.push(first..tokens.len());
    }
    Tree {
        tokens,
        blocks,
        diagnostics,
    }
}

/// Maps byte offsets to 1-based line and column numbers.
///
/// Built only when something is shown to a user, so lexing itself never counts lines.
#[derive(Clone, Debug)]
pub struct LineIndex {
    starts: Vec<usize>,
}

impl LineIndex {
    /// Indexes the line starts of `src` (LF, CRLF and lone CR all end a line).
    pub fn new(src: &[u8]) -> LineIndex {
        let mut starts = vec![0];
        let mut i = 0;
        while i < src.len() {
            match src[i] {
                b'\n' => starts.push(i + 1),
                b'\r' if src.get(i + 1) != Some(&b'\n') => starts.push(i + 1),
                _ => {}
            }
            i += 1;
        }
        LineIndex { starts }
    }

    /// 1-based line and column (in bytes) of `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let line = match self.starts.binary_search(&offset) {
            Ok(i) => i,
            Err(i) => i - 1,
        };
        (line + 1, offset - self.starts[line] + 1)
    }

    /// Byte range of 1-based `line`, without its line end; an empty range at the end of
    /// `src` for a line that does not exist (0, or past the last line).
    pub(crate) fn line_range(&self, src: &[u8], line: usize) -> Range<usize> {
        let Some(&start) = line.checked_sub(1).and_then(|i| self.starts.get(i)) else {
            return src.len()..src.len();
        };
        let mut end = self.starts.get(line).copied().unwrap_or(src.len());
        while end > start && matches!(src[end - 1], b'\n' | b'\r') {
            end -= 1;
        }
        start..end
    }
}

#[cfg(test)]
mod tests;
