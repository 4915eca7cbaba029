//! Block numbers of the corrected program. A TNC numbers the blocks of a program
//! consecutively (its editor renumbers every later block when one is inserted), and
//! operators address blocks by number (GOTO, mid-program start after a tool break, the
//! control's error messages). So an inserted `CYCL DEF` copy takes the number of the block
//! it is inserted before, and every later block's number goes up by one per copy before
//! it, as the control's editor would number them. A program without block numbers gets
//! none.

use super::lex::{Block, Kind, Tok};
use crate::rewrite::Patch;
use std::ops::Range;

/// An inserted copy of a cycle definition: its patch, and where the definition's block
/// number stands in the copied text (none when the definition has no number).
#[derive(Clone, Debug)]
pub(super) struct Copy {
    pub(super) patch: usize,
    pub(super) number: Option<Range<usize>>,
}

/// The range of a block's number: its first token, when that is all digits.
pub(crate) fn block_number(toks: &[Tok], src: &[u8], b: &Block) -> Option<Range<usize>> {
    let t = toks[b.toks.clone()]
        .iter()
        .find(|t| !matches!(t.kind, Kind::Space))?;
    (t.kind == Kind::Atom && t.bytes(src).iter().all(u8::is_ascii_digit)).then(|| t.range())
}

fn value(src: &[u8], r: &Range<usize>) -> u64 {
    std::str::from_utf8(&src[r.clone()])
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0)
}

/// Numbers the inserted copies and shifts the numbers of the blocks after them.
pub(super) fn renumber(
    src: &[u8],
    toks: &[Tok],
    blocks: &[Block],
    patches: &mut Vec<Option<Patch>>,
    copies: &[Copy],
) {
    let mut copies: Vec<&Copy> = copies
        .iter()
        .filter(|c| c.number.is_some() && patches[c.patch].is_some())
        .collect();
    if copies.is_empty() {
        return;
    }
    let at = |c: &Copy, p: &[Option<Patch>]| p[c.patch].as_ref().map_or(0, |p| p.range.start);
    copies.sort_by_key(|c| (at(c, patches), c.patch));
    let mut shift = 0u64;
    let mut next = 0;
    let mut last = None;
    let number_copy = |c: &Copy, n: u64, patches: &mut Vec<Option<Patch>>| {
        if let (Some(p), Some(r)) = (patches[c.patch].as_mut(), c.number.as_ref()) {
            p.text = format!("{}{n}{}", &p.text[..r.start], &p.text[r.end..]);
        }
    };
    for b in blocks {
        let Some(r) = block_number(toks, src, b) else {
            continue;
        };
        let n = value(src, &r);
        while next < copies.len() && at(copies[next], patches) <= b.start {
            number_copy(copies[next], n + shift, patches);
            shift += 1;
            next += 1;
        }
        if shift > 0 {
            patches.push(Some(Patch {
                range: r,
                text: (n + shift).to_string(),
            }));
        }
        last = Some(n + shift);
    }
    // Copies after the last numbered block (a program without END PGM).
    for c in &copies[next..] {
        let n = last.map_or(0, |l| l + 1);
        number_copy(c, n, patches);
        last = Some(n);
    }
}
