//! What the read-back expects of each hole, kept compactly while the walk writes the
//! corrected program: the position as programmed and as corrected, records coded against
//! the hole before (a grid's hole in 26 bytes) in a buffer that spills into a scratch file
//! (so a million holes take no memory).

use crate::interp::DrillPoint;
use crate::io::spill::{Scratch, Spill};
use crate::units::Units;
use std::io::Read;

/// One hole as the read-back checks it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Expect {
    /// 0-based hole number and the line of its block in the original program.
    pub(crate) index: usize,
    pub(crate) line: u32,
    pub(crate) units: Units,
    /// Whether the cycle keeps its approach (an explicit hole: R is where the tool is,
    /// not compared).
    pub(crate) keeps_approach: bool,
    /// X Y Z R as programmed.
    pub(crate) orig: [f64; 4],
    /// X Y Z R where the corrected program must drill it.
    pub(crate) corrected: [f64; 4],
}

impl Expect {
    /// The expectation of hole `h` corrected to `corrected`.
    #[inline]
    pub(crate) fn of(h: &DrillPoint, corrected: [f64; 4]) -> Expect {
        Expect {
            index: h.index,
            line: h.line,
            units: h.units,
            keeps_approach: h.cycle.keeps_approach(),
            orig: [h.x, h.y, h.z, h.r],
            corrected,
        }
    }

    /// The corrected position as `orig` moved by `d` (Z and R together, R kept where the
    /// cycle keeps its approach): how a record of form [`MOVED`] gives it back.
    #[inline]
    fn moved(orig: &[f64; 4], d: &[f64; 3], keeps_approach: bool) -> [f64; 4] {
        [
            orig[0] + d[0],
            orig[1] + d[1],
            orig[2] + d[2],
            if keeps_approach {
                orig[3]
            } else {
                orig[3] + d[2]
            },
        ]
    }

    /// Appends `self` to `to`, coded against the hole before (`prev`, with `step` the
    /// change of each programmed coordinate from the hole before it). A two-byte tag:
    /// two bits per programmed coordinate (written out, the same as the hole before, or
    /// the hole before plus the same step again: a row of equally spaced holes; each bit
    /// for bit), the cycle kind, the units, whether hole number and line are the next
    /// ones (else zig-zag varints of their differences follow), and whether the
    /// corrected position is the programmed one moved by `d`, the job's correction
    /// (then its three components are written instead of the four corrected
    /// coordinates). Then the coordinates written out, 8 bytes each. Every form is
    /// chosen only where decoding gives the same bits back. A grid's hole takes 26
    /// bytes.
    #[inline(always)]
    fn write(&self, prev: &Expect, step: &[f64; 4], d: Option<[f64; 3]>, to: &mut Vec<u8>) {
        let mut tag =
            u16::from(self.keeps_approach) << KEEPS | u16::from(self.units == Units::Inch) << INCH;
        // Appended piece by piece, each of a fixed size (a store, no call), the tag
        // filled in last; into room made first (a record is short).
        to.reserve(Expect::MAX);
        let start = to.len();
        to.extend_from_slice(&[0; 2]);
        let next =
            self.index == prev.index.wrapping_add(1) && self.line == prev.line.wrapping_add(1);
        if next {
            tag |= 1 << NEXT;
        } else {
            varint(to, self.index as i64 - prev.index as i64);
            varint(to, i64::from(self.line) - i64::from(prev.line));
        }
        for k in 0..4 {
            let v = self.orig[k].to_bits();
            let code = if v == prev.orig[k].to_bits() {
                SAME
            } else if v == (prev.orig[k] + step[k]).to_bits() {
                STEP
            } else {
                to.extend_from_slice(&self.orig[k].to_le_bytes());
                OWN
            };
            tag |= code << (2 * k);
        }
        let by = d.filter(|d| {
            let m = Expect::moved(&self.orig, d, self.keeps_approach);
            (0..4).all(|k| m[k].to_bits() == self.corrected[k].to_bits())
        });
        match by {
            Some(d) => {
                tag |= 1 << MOVED;
                for v in d {
                    to.extend_from_slice(&v.to_le_bytes());
                }
            }
            None => {
                for v in &self.corrected {
                    to.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        to[start..start + 2].copy_from_slice(&tag.to_le_bytes());
    }

    /// The longest record: tag, two varints, eight coordinates.
    const MAX: usize = 2 + 10 + 10 + 8 * 8;

    /// Decodes one record written by [`Expect::write`] after `self` (`step` as it was
    /// written with, updated) from the start of `b` into `self` (in place: the record
    /// is read where it is used); returns its length. `None`: `b` is cut short (and
    /// `self` is partly decoded).
    fn read_after(&mut self, step: &mut [f64; 4], b: &[u8]) -> Option<usize> {
        let tag = u16::from_le_bytes(b.get(..2)?.try_into().ok()?);
        let mut at = 2;
        if tag & (1 << NEXT) != 0 {
            self.index = self.index.wrapping_add(1);
            self.line = self.line.wrapping_add(1);
        } else {
            self.index = (self.index as i64 + read_varint(b, &mut at)?) as usize;
            self.line = (i64::from(self.line) + read_varint(b, &mut at)?) as u32;
        }
        let mut f = || -> Option<f64> {
            let w: [u8; 8] = b.get(at..at + 8)?.try_into().ok()?;
            at += 8;
            Some(f64::from_le_bytes(w))
        };
        for k in 0..4 {
            let prev = self.orig[k];
            self.orig[k] = match (tag >> (2 * k)) & 3 {
                SAME => prev,
                STEP => prev + step[k],
                _ => f()?,
            };
            step[k] = self.orig[k] - prev;
        }
        self.keeps_approach = tag & (1 << KEEPS) != 0;
        if tag & (1 << MOVED) != 0 {
            let d = [f()?, f()?, f()?];
            self.corrected = Expect::moved(&self.orig, &d, self.keeps_approach);
        } else {
            for k in 0..4 {
                self.corrected[k] = f()?;
            }
        }
        self.units = if tag & (1 << INCH) != 0 {
            Units::Inch
        } else {
            Units::Mm
        };
        Some(at)
    }

    /// What the first hole is coded against.
    const START: Expect = Expect {
        index: 0,
        line: 0,
        units: Units::Mm,
        keeps_approach: false,
        orig: [0.0; 4],
        corrected: [0.0; 4],
    };
}

/// A programmed coordinate's two tag bits: written out, the hole before's, or the hole
/// before's plus the step before.
const OWN: u16 = 0;
const SAME: u16 = 1;
const STEP: u16 = 2;
/// The tag's other bits: the cycle keeps its approach, inch, hole number and line are
/// the next ones, the corrected position is the programmed one moved.
const KEEPS: u16 = 8;
const INCH: u16 = 9;
const NEXT: u16 = 10;
const MOVED: u16 = 11;

/// Appends a zig-zag varint (10 bytes at most).
fn varint(to: &mut Vec<u8>, v: i64) {
    let mut z = ((v << 1) ^ (v >> 63)) as u64;
    while z >= 0x80 {
        to.push((z as u8) | 0x80);
        z >>= 7;
    }
    to.push(z as u8);
}

fn read_varint(b: &[u8], at: &mut usize) -> Option<i64> {
    let (mut z, mut shift) = (0u64, 0);
    loop {
        let byte = *b.get(*at)?;
        *at += 1;
        if shift >= 64 {
            return None;
        }
        z |= u64::from(byte & 0x7f) << shift;
        if byte < 0x80 {
            break;
        }
        shift += 7;
    }
    Some(((z >> 1) as i64) ^ -((z & 1) as i64))
}

/// The expectations of every hole, in program order.
pub(crate) struct Expectations {
    spill: Spill,
    count: usize,
    /// The last one pushed (the next is coded against it) and the change of its
    /// programmed coordinates from the one before.
    last: Expect,
    step: [f64; 4],
    /// The first write error (the scratch file), reported before the read-back.
    error: Option<std::io::Error>,
}

impl Expectations {
    /// An empty list spilling into `scratch` (none: memory).
    pub(crate) fn new(scratch: Option<Box<dyn Scratch>>) -> Expectations {
        Expectations {
            spill: Spill::new(scratch),
            count: 0,
            last: Expect::START,
            step: [0.0; 4],
            error: None,
        }
    }

    /// Appends `e`; `d`: the correction its corrected position is the programmed one
    /// moved by ([`rewrite::Target::moved`](crate::rewrite::Target::moved)), which
    /// codes it shorter. Inlined with [`Expect::write`] into the evaluator, so the
    /// record's fields come in registers (read back from the record just stored, they
    /// waited for the stores).
    #[inline(always)]
    pub(crate) fn push(&mut self, e: &Expect, d: Option<[f64; 3]>) {
        e.write(&self.last, &self.step, d, self.spill.buf());
        for k in 0..4 {
            self.step[k] = e.orig[k] - self.last.orig[k];
        }
        self.last = *e;
        self.count += 1;
        if let Err(err) = self.spill.relieve() {
            self.error.get_or_insert(err);
        }
    }

    /// How many holes.
    pub(crate) fn len(&self) -> usize {
        self.count
    }

    /// Reads them back in order.
    pub(crate) fn reader(&mut self) -> std::io::Result<Reader<'_>> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        Ok(Reader {
            from: Box::new(self.spill.reader()?),
            left: self.count,
            last: Expect::START,
            step: [0.0; 4],
            // Large reads (the scratch file is read straight into it).
            buf: vec![0; 1 << 18],
            at: 0,
            end: 0,
        })
    }
}

/// The expectations, one after the other.
pub(crate) struct Reader<'a> {
    from: Box<dyn Read + 'a>,
    left: usize,
    last: Expect,
    step: [f64; 4],
    /// Read ahead: `buf[at..end]` is not decoded yet.
    buf: Vec<u8>,
    at: usize,
    end: usize,
}

impl Reader<'_> {
    /// The next hole's expectation; `None` after the last.
    pub(crate) fn next(&mut self) -> std::io::Result<Option<&Expect>> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        if self.end - self.at < Expect::MAX {
            self.buf.copy_within(self.at..self.end, 0);
            self.end -= self.at;
            self.at = 0;
            while self.end < self.buf.len() {
                match self.from.read(&mut self.buf[self.end..]) {
                    Ok(0) => break,
                    Ok(n) => self.end += n,
                    Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                    Err(e) => return Err(e),
                }
            }
        }
        let n = self
            .last
            .read_after(&mut self.step, &self.buf[self.at..self.end])
            .ok_or_else(|| std::io::Error::other("the scratch file was cut short"))?;
        self.at += n;
        Ok(Some(&self.last))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A random hole list with every form of the coding: rows of equally spaced holes,
    /// repeated and jumping numbers and lines, both cycle kinds and units, corrected
    /// positions that are the programmed ones moved by the correction given, others
    /// that are not, and values whose bits matter (-0.0, a subnormal, huge ones).
    fn holes(n: usize, seed: u64) -> Vec<(Expect, Option<[f64; 3]>)> {
        let mut rnd = crate::testing::xorshift(seed);
        let mut pick = |n: u64| rnd() % n;
        let odd = [-0.0, 0.0, f64::MIN_POSITIVE / 4.0, 1e300, -4.4795, 0.1, 2.0];
        let mut prev = Expect::START;
        let mut v = Vec::new();
        for _ in 0..n {
            let mut e = prev;
            match pick(4) {
                0 => {}
                1 => e.index += 1,
                _ => {
                    e.index += 1;
                    e.line += 1;
                }
            }
            if pick(10) == 0 {
                e.index = pick(1 << 40) as usize;
                e.line = pick(1 << 32) as u32;
            }
            e.units = if pick(5) == 0 { Units::Inch } else { Units::Mm };
            e.keeps_approach = pick(3) == 0;
            for k in 0..4 {
                e.orig[k] = match pick(6) {
                    0 => odd[pick(odd.len() as u64) as usize],
                    1 => prev.orig[k],
                    2 | 3 => prev.orig[k] + 5.0,
                    4 => prev.orig[k] + 0.001 * pick(3) as f64,
                    _ => (pick(2_000_000) as f64 - 1e6) / 1000.0,
                };
            }
            let d = [0, 1, 2].map(|_| match pick(5) {
                0 => 0.0,
                _ => (pick(2001) as f64 - 1000.0) / 3333.0,
            });
            let moved = Expect::moved(&e.orig, &d, e.keeps_approach);
            e.corrected = match pick(5) {
                0 => [0, 1, 2, 3].map(|_| odd[pick(odd.len() as u64) as usize]),
                // Equal to the moved position, but not bit for bit where it is zero.
                1 => moved.map(|v| if v == 0.0 { -v } else { v }),
                _ => moved,
            };
            let given = match pick(4) {
                0 => None,
                1 => Some([d[0], d[1], -d[2]]),
                _ => Some(d),
            };
            v.push((e, given));
            prev = e;
        }
        v
    }

    #[test]
    fn expectations_read_back_bit_for_bit_through_a_scratch_file() {
        for seed in [1, 0x5eed, 20261215] {
            let want = holes(40_000, seed);
            for scratch in [None, Some(crate::io::spill::scratch_file().unwrap())] {
                let mut list = Expectations::new(scratch);
                for (e, d) in &want {
                    list.push(e, *d);
                }
                assert_eq!(list.len(), want.len());
                let mut r = list.reader().unwrap();
                for (i, (w, _)) in want.iter().enumerate() {
                    let e = *r.next().unwrap().unwrap();
                    let bits =
                        |e: &Expect| (e.orig.map(f64::to_bits), e.corrected.map(f64::to_bits));
                    assert_eq!(
                        (e.index, e.line, e.units, e.keeps_approach, bits(&e)),
                        (w.index, w.line, w.units, w.keeps_approach, bits(w)),
                        "seed {seed}, hole {i}"
                    );
                }
                assert!(r.next().unwrap().is_none());
            }
        }
    }

    #[test]
    fn a_row_of_moved_holes_takes_a_tag_and_the_correction() {
        let mut list = Expectations::new(None);
        let mut e = Expect::START;
        let n = 1000;
        for i in 0..n {
            e.index = i;
            e.line = 10 + i as u32;
            e.orig = [5.0 * i as f64, 5.0, -4.5, 2.0];
            let d = [0.3, -0.27, 0.41 + i as f64 * 1e-5];
            e.corrected = Expect::moved(&e.orig, &d, false);
            list.push(&e, Some(d));
        }
        // The second hole writes its X (no step yet: the first one's is the start's
        // 0.0), the first its Y, Z and R and its number and line as varints.
        let bytes = list.spill.buf().len();
        assert_eq!(bytes, n * (2 + 24) + 8 + 3 * 8 + 2, "{bytes}");
    }
}
