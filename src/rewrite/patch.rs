//! A rewrite as a list of byte-range patches on the original program, and applying them.

use std::ops::Range;

/// Replace `range` of the original bytes by `text` (an empty range inserts).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Patch {
    /// Byte range of the original to replace.
    pub range: Range<usize>,
    /// The new bytes.
    pub text: String,
}

/// Two patches that would touch the same bytes.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
#[error("overlapping patches at bytes {0:?} and {1:?}")]
pub struct OverlapError(pub Range<usize>, pub Range<usize>);

/// Applies `patches` to `src`. Patches are sorted by position (inserts at one offset
/// keep their order); overlapping patches are refused.
pub fn apply(src: &[u8], patches: &[Patch]) -> Result<Vec<u8>, OverlapError> {
    let mut order: Vec<usize> = (0..patches.len()).collect();
    sort_mostly_sorted(&mut order, |&i| {
        (
            patches[i].range.start,
            patches[i].range.end > patches[i].range.start,
            i,
        )
    });
    let extra: usize = patches.iter().map(|p| p.text.len()).sum();
    let mut out = Vec::with_capacity(src.len() + extra);
    let mut at = 0;
    let mut last: Option<&Range<usize>> = None;
    for i in order {
        let p = &patches[i];
        if p.range.start < at || p.range.end > src.len() || p.range.start > p.range.end {
            return Err(OverlapError(last.cloned().unwrap_or(0..0), p.range.clone()));
        }
        out.extend_from_slice(&src[at..p.range.start]);
        out.extend_from_slice(p.text.as_bytes());
        at = p.range.end;
        last = Some(&p.range);
    }
    out.extend_from_slice(&src[at..]);
    Ok(out)
}

/// Where finished patches go, in the order the corrected program has them (by start;
/// inserts at one offset in the order they were made, before a replacement there): the
/// job's writer of the corrected program and its `.diff`, or a list.
pub trait Emit {
    /// One patch of the original bytes, after every patch that comes before it.
    fn patch(&mut self, range: Range<usize>, text: &str);
}

impl Emit for Vec<Patch> {
    fn patch(&mut self, range: Range<usize>, text: &str) {
        self.push(Patch {
            range,
            text: text.to_string(),
        });
    }
}

/// The order of patches on the original bytes (as [`apply`] takes them): by start, an
/// insert before a replacement at one offset, then in the order they were made.
pub(crate) fn order_key(range: &Range<usize>, seq: usize) -> (usize, bool, usize) {
    (range.start, range.end > range.start, seq)
}

/// One patch not yet emitted: its text is a range of [`Pending::arena`].
struct Item {
    range: Range<usize>,
    text: Range<usize>,
    seq: usize,
}

/// The rewriter's patches that may still change (their text kept in one arena, not a
/// String each), numbered in the order they were made. Once the walk is past a byte
/// offset that no later patch can touch (the low-water mark), the patches before it are
/// emitted in order and forgotten, so the list stays as short as the distance between
/// the mark and the walk.
#[derive(Default)]
pub(crate) struct Pending {
    items: Vec<Item>,
    /// The texts, bytes of UTF-8 (numbers are written into it as bytes and the whole is
    /// checked once when patches are emitted).
    arena: Vec<u8>,
    next: usize,
    /// Reused for the patches being emitted, and for the arena.
    out: Vec<Item>,
    spare: Vec<u8>,
}

impl Pending {
    /// The number the next patch gets: `a..seq()` names the patches made since `a`.
    pub(crate) fn seq(&self) -> usize {
        self.next
    }

    /// How many patches wait.
    pub(crate) fn len(&self) -> usize {
        self.items.len()
    }

    /// Adds a patch.
    pub(crate) fn push(&mut self, range: Range<usize>, text: &str) {
        self.push_with(range, |t| t.extend_from_slice(text.as_bytes()));
    }

    /// Adds a patch whose text `write` appends to the arena; returns what `write` does.
    pub(crate) fn push_with<R>(
        &mut self,
        range: Range<usize>,
        write: impl FnOnce(&mut Vec<u8>) -> R,
    ) -> R {
        let at = self.arena.len();
        let r = write(&mut self.arena);
        self.items.push(Item {
            range,
            text: at..self.arena.len(),
            seq: self.next,
        });
        self.next += 1;
        r
    }

    /// Drops the patches numbered `seqs` (a positioning block rewritten for its hole).
    pub(crate) fn remove(&mut self, seqs: Range<usize>) {
        self.items.retain(|i| !seqs.contains(&i.seq));
    }

    /// Emits, in order, every patch that starts before `mark` (no later patch may touch
    /// the bytes before it), and forgets them.
    pub(crate) fn flush_below(&mut self, mark: usize, to: &mut dyn Emit) {
        if self.items.iter().all(|i| i.range.start < mark) {
            // The usual case (nothing waits for a later block): the list as it is.
            std::mem::swap(&mut self.out, &mut self.items);
        } else {
            self.out
                .extend(self.items.extract_if(.., |i| i.range.start < mark));
        }
        self.emit_out(to);
    }

    /// Emits every patch, in order.
    pub(crate) fn flush_all(&mut self, to: &mut dyn Emit) {
        self.out.append(&mut self.items);
        self.emit_out(to);
    }

    fn emit_out(&mut self, to: &mut dyn Emit) {
        if self.out.is_empty() {
            return;
        }
        // Mostly in order already (a block's patches come in order).
        if !self.out.is_sorted_by_key(|i| order_key(&i.range, i.seq)) {
            self.out
                .sort_unstable_by_key(|i| order_key(&i.range, i.seq));
        }
        // One check of the whole arena: every text in it is UTF-8 (strs and the ASCII
        // of numbers), so each patch's text is a slice of it.
        let texts = std::str::from_utf8(&self.arena).ok();
        for i in &self.out {
            match texts.and_then(|t| t.get(i.text.clone())) {
                Some(text) => to.patch(i.range.clone(), text),
                None => to.patch(
                    i.range.clone(),
                    &String::from_utf8_lossy(&self.arena[i.text.clone()]),
                ),
            }
        }
        self.out.clear();
        // The arena keeps only the texts still waiting (few: the current block's and
        // a positioning block's).
        let mut kept = std::mem::take(&mut self.spare);
        kept.clear();
        for i in &mut self.items {
            let at = kept.len();
            kept.extend_from_slice(&self.arena[i.text.clone()]);
            i.text = at..kept.len();
        }
        self.spare = std::mem::replace(&mut self.arena, kept);
    }
}

/// Sorts `v` by `key` (keys all different), fast for what the rewriter makes: a list in
/// order but for a few items at its end (the stamp is made last and goes near the top).
/// The sorted start is kept and each late item inserted where it belongs; a list with
/// more late items is sorted.
pub(crate) fn sort_mostly_sorted<T, K: Ord>(v: &mut Vec<T>, key: impl Fn(&T) -> K) {
    const FEW: usize = 16;
    let sorted = 1 + v.windows(2).take_while(|w| key(&w[0]) < key(&w[1])).count();
    if sorted >= v.len() {
        return;
    }
    if v.len() - sorted > FEW {
        v.sort_by_key(key);
        return;
    }
    let late = v.split_off(sorted);
    for item in late {
        let k = key(&item);
        let at = v.partition_point(|x| key(x) < k);
        v.insert(at, item);
    }
}

#[cfg(test)]
mod tests {
    use super::sort_mostly_sorted;

    #[test]
    fn a_mostly_sorted_list_sorts_as_a_full_sort_does() {
        let mut x: u64 = 7;
        for n in [0usize, 1, 2, 5, 40, 300] {
            for late in [0usize, 1, 3, 16, 17, 50] {
                let mut v: Vec<u64> = (0..n as u64).map(|i| i * 3).collect();
                for _ in 0..late {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    v.push((x >> 33) * 3 + 1 + (v.len() as u64 % 2));
                }
                let mut seen = std::collections::HashSet::new();
                v.retain(|i| seen.insert(*i));
                let mut want = v.clone();
                want.sort();
                sort_mostly_sorted(&mut v, |&i| i);
                assert_eq!(v, want, "n {n} late {late}");
            }
        }
    }
}
