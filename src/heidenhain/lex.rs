//! The lossless Klartext lexer: every byte of a `.h` program or `.pnt` table belongs to
//! exactly one token, for any bytes. Lexing never fails: what it does not understand
//! becomes an [`Kind::Error`] token with a diagnostic.

use crate::syntax::Diagnostic;
use std::ops::Range;

/// What a Klartext token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// `\n`, `\r\n` or a lone `\r`.
    Newline,
    /// Spaces and tabs.
    Space,
    /// A `;` comment to the end of the line (a trailing `~` is not part of it), or a `*`
    /// structure block.
    Comment,
    /// The `~` that continues a block on the next line.
    Tilde,
    /// A `"..."` string.
    Str,
    /// `(`.
    Open,
    /// `)`.
    Close,
    /// Anything else between those: `L`, `X+10.5`, `IX-5`, `Q200=+2`, `200`, `FMAX`.
    Atom,
    /// Bytes the lexer does not understand; always carries a diagnostic.
    Error,
}

/// A token: kind and byte range in the whole source.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tok {
    /// What it is.
    pub kind: Kind,
    /// First byte.
    pub start: u32,
    /// One past the last byte.
    pub end: u32,
}

impl Tok {
    /// Its byte range.
    pub(crate) fn range(&self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    /// Its bytes.
    pub fn bytes<'a>(&self, src: &'a [u8]) -> &'a [u8] {
        &src[self.range()]
    }
}

fn special(b: u8) -> bool {
    matches!(
        b,
        b' ' | b'\t' | b'\r' | b'\n' | b';' | b'~' | b'"' | b'(' | b')'
    ) || (b < 0x20)
        || b == 0x7f
}

/// Lexes a whole source.
pub fn lex(src: &[u8]) -> (Vec<Tok>, Vec<Diagnostic>) {
    let mut toks = Vec::new();
    let mut diags = Vec::new();
    let mut i = 0;
    // Significant atoms on the current line so far, and whether the first was a number.
    let mut atoms = 0usize;
    let mut first_numeric = false;
    let n = src.len();
    let line_end = |from: usize| -> usize {
        src[from..]
            .iter()
            .position(|&b| b == b'\n' || b == b'\r')
            .map_or(n, |p| from + p)
    };
    while i < n {
        let b = src[i];
        let start = i;
        let kind = match b {
            b'\n' => {
                i += 1;
                Kind::Newline
            }
            b'\r' => {
                i += if src.get(i + 1) == Some(&b'\n') { 2 } else { 1 };
                Kind::Newline
            }
            b' ' | b'\t' => {
                while i < n && (src[i] == b' ' || src[i] == b'\t') {
                    i += 1;
                }
                Kind::Space
            }
            b';' => {
                let e = line_end(i);
                // A trailing `~` (then spaces) continues the block: not part of the comment.
                let mut t = e;
                while t > i + 1 && (src[t - 1] == b' ' || src[t - 1] == b'\t') {
                    t -= 1;
                }
                i = if t > i + 1 && src[t - 1] == b'~' {
                    t - 1
                } else {
                    e
                };
                Kind::Comment
            }
            b'*' if atoms == 0 || (atoms == 1 && first_numeric) => {
                i = line_end(i);
                Kind::Comment
            }
            b'~' => {
                i += 1;
                Kind::Tilde
            }
            b'"' => {
                let e = line_end(i);
                match src[i + 1..e].iter().position(|&c| c == b'"') {
                    Some(p) => {
                        i += p + 2;
                        Kind::Str
                    }
                    None => {
                        i = e;
                        diags.push(
                            Diagnostic::error(start..e, "unterminated string")
                                .with_help("close the string with `\"` on the same line"),
                        );
                        Kind::Error
                    }
                }
            }
            b'(' => {
                i += 1;
                Kind::Open
            }
            b')' => {
                i += 1;
                Kind::Close
            }
            _ if b < 0x20 || b == 0x7f => {
                while i < n
                    && (src[i] < 0x20 || src[i] == 0x7f)
                    && src[i] != b'\n'
                    && src[i] != b'\r'
                    && src[i] != b'\t'
                {
                    i += 1;
                }
                diags.push(
                    Diagnostic::error(
                        start..i,
                        format!("unexpected control byte 0x{b:02x} in a Klartext program"),
                    )
                    .with_help("is this a binary file? Klartext programs are plain text"),
                );
                Kind::Error
            }
            _ => {
                while i < n && !special(src[i]) {
                    i += 1;
                }
                Kind::Atom
            }
        };
        match kind {
            Kind::Newline => {
                atoms = 0;
                first_numeric = false;
            }
            Kind::Atom => {
                if atoms == 0 {
                    first_numeric = src[start..i].iter().all(|b| b.is_ascii_digit());
                }
                atoms += 1;
            }
            Kind::Str | Kind::Open | Kind::Close | Kind::Error => atoms += 1,
            _ => {}
        }
        toks.push(Tok {
            kind,
            start: start as u32,
            end: i as u32,
        });
    }
    (toks, diags)
}

/// A block: one line, or several joined by a trailing `~`.
#[derive(Clone, Debug)]
pub struct Block {
    /// Token index range (newlines included).
    pub toks: Range<usize>,
    /// 1-based first line.
    pub line: u32,
    /// Byte offset of the block.
    pub start: usize,
    /// Byte offset one past its last newline (or the end of the source).
    pub end: usize,
}

/// Splits tokens into blocks.
pub fn blocks(toks: &[Tok], src_len: usize) -> Vec<Block> {
    let mut out = Vec::new();
    let mut line = 1u32;
    let mut first = 0usize;
    let mut first_line = 1u32;
    let mut continued = false;
    for (i, t) in toks.iter().enumerate() {
        match t.kind {
            Kind::Newline => {
                line += 1;
                if !continued {
                    out.push(Block {
                        toks: first..i + 1,
                        line: first_line,
                        start: toks[first].start as usize,
                        end: t.end as usize,
                    });
                    first = i + 1;
                    first_line = line;
                }
                continued = false;
            }
            Kind::Tilde => continued = true,
            Kind::Space | Kind::Comment => {}
            _ => continued = false,
        }
    }
    if first < toks.len() {
        out.push(Block {
            toks: first..toks.len(),
            line: first_line,
            start: toks[first].start as usize,
            end: src_len,
        });
    }
    out
}

/// A literal Klartext number: `+10`, `-5.25`, `10.`, `.5`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num {
    /// Its value.
    pub value: f64,
    /// Digits after the point.
    pub frac: usize,
}

/// Parses a whole literal number, or `None`.
pub fn number(text: &[u8]) -> Option<Num> {
    let mut i = 0;
    if matches!(text.first(), Some(b'+' | b'-')) {
        i = 1;
    }
    let int = text[i..].iter().take_while(|b| b.is_ascii_digit()).count();
    i += int;
    let mut frac = 0;
    if text.get(i) == Some(&b'.') {
        i += 1;
        frac = text[i..].iter().take_while(|b| b.is_ascii_digit()).count();
        i += frac;
    }
    if i != text.len() || int + frac == 0 {
        return None;
    }
    let value: f64 = std::str::from_utf8(text).ok()?.parse().ok()?;
    value.is_finite().then_some(Num { value, frac })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glue(src: &[u8]) -> Vec<u8> {
        let (t, _) = lex(src);
        let mut out = Vec::new();
        let mut at = 0;
        for k in &t {
            assert_eq!(k.start as usize, at, "gap at {at}");
            out.extend_from_slice(k.bytes(src));
            at = k.end as usize;
        }
        out
    }

    #[test]
    fn lossless_on_odd_input() {
        for s in [
            &b"0 BEGIN PGM A MM\r\n1 L X+10 Y+5 R0 FMAX M99\n"[..],
            b"  Q200=+2 ;SET-UP CLEARANCE ~\n",
            b"\"open\n\x00\x01(;)~~* x\r\r\n",
            b"",
            b";",
            b"~",
            b"\xff\xfe L",
        ] {
            assert_eq!(glue(s), s);
        }
    }

    #[test]
    fn comment_stops_before_the_tilde() {
        let src = b"  Q200=+2 ;SET-UP CLEARANCE ~ \nQ201=-5\n";
        let (t, d) = lex(src);
        assert!(d.is_empty());
        let kinds: Vec<Kind> = t.iter().map(|t| t.kind).collect();
        assert_eq!(
            kinds,
            [
                Kind::Space,
                Kind::Atom,
                Kind::Space,
                Kind::Comment,
                Kind::Tilde,
                Kind::Space,
                Kind::Newline,
                Kind::Atom,
                Kind::Newline
            ]
        );
        let b = blocks(&t, src.len());
        assert_eq!(b.len(), 1);
    }

    #[test]
    fn numbers() {
        assert_eq!(number(b"+10").unwrap().value, 10.0);
        assert_eq!(number(b"-.5").unwrap().frac, 1);
        assert!(number(b"+").is_none());
        assert!(number(b"Q5").is_none());
        assert!(number(b"1e5").is_none());
    }
}
