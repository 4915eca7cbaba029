//! What the read-back expects of each hole, kept compactly while the walk writes the
//! corrected program: the position as programmed and as corrected, fixed-size records in
//! a buffer that spills into a scratch file (so a million holes take no memory).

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

    /// Appends `self` to `to`, coded against the hole before (`prev`): a tag byte (which
    /// programmed coordinates are the previous hole's, bit for bit; the cycle kind and
    /// the units), the hole number and line as differences (zig-zag varints), then the
    /// programmed coordinates that differ and the four corrected ones, 8 bytes each. A
    /// grid's hole takes about 43 bytes instead of 77.
    fn write(&self, prev: &Expect, to: &mut Vec<u8>) {
        let mut tag = u8::from(self.keeps_approach) << 4 | u8::from(self.units == Units::Inch) << 5;
        for k in 0..4 {
            if self.orig[k].to_bits() == prev.orig[k].to_bits() {
                tag |= 1 << k;
            }
        }
        // Coded into a record on the stack and appended whole (a copy of a fixed size,
        // no call), the unused end cut off again.
        let mut b = [0u8; Expect::MAX];
        b[0] = tag;
        let mut n = 1;
        n += varint(&mut b[n..], self.index as i64 - prev.index as i64);
        n += varint(&mut b[n..], i64::from(self.line) - i64::from(prev.line));
        for k in 0..4 {
            if tag & (1 << k) == 0 {
                b[n..n + 8].copy_from_slice(&self.orig[k].to_le_bytes());
                n += 8;
            }
        }
        for v in &self.corrected {
            b[n..n + 8].copy_from_slice(&v.to_le_bytes());
            n += 8;
        }
        to.extend_from_slice(&b);
        to.truncate(to.len() - (Expect::MAX - n));
    }

    /// The longest record: tag, two varints, eight coordinates.
    const MAX: usize = 1 + 10 + 10 + 8 * 8;

    /// Decodes one record written by [`Expect::write`] after `self` from the start of
    /// `b` into `self` (in place: the record is read where it is used); returns its
    /// length. `None`: `b` is cut short (and `self` is partly decoded).
    fn read_after(&mut self, b: &[u8]) -> Option<usize> {
        let tag = *b.first()?;
        let mut at = 1;
        self.index = (self.index as i64 + read_varint(b, &mut at)?) as usize;
        self.line = (i64::from(self.line) + read_varint(b, &mut at)?) as u32;
        let mut f = || -> Option<f64> {
            let w: [u8; 8] = b.get(at..at + 8)?.try_into().ok()?;
            at += 8;
            Some(f64::from_le_bytes(w))
        };
        for k in 0..4 {
            if tag & (1 << k) == 0 {
                self.orig[k] = f()?;
            }
        }
        for k in 0..4 {
            self.corrected[k] = f()?;
        }
        self.units = if tag & (1 << 5) != 0 {
            Units::Inch
        } else {
            Units::Mm
        };
        self.keeps_approach = tag & (1 << 4) != 0;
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

/// A zig-zag varint at the start of `to` (10 bytes at most); returns its length.
fn varint(to: &mut [u8], v: i64) -> usize {
    let mut z = ((v << 1) ^ (v >> 63)) as u64;
    let mut n = 0;
    while z >= 0x80 {
        to[n] = (z as u8) | 0x80;
        z >>= 7;
        n += 1;
    }
    to[n] = z as u8;
    n + 1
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
    /// The last one pushed (the next is coded against it).
    last: Expect,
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
            error: None,
        }
    }

    #[inline]
    pub(crate) fn push(&mut self, e: &Expect) {
        e.write(&self.last, self.spill.buf());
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
            buf: vec![0; 1 << 16],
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
            .read_after(&self.buf[self.at..self.end])
            .ok_or_else(|| std::io::Error::other("the scratch file was cut short"))?;
        self.at += n;
        Ok(Some(&self.last))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expectations_read_back_as_written_through_a_scratch_file() {
        let mut list = Expectations::new(Some(crate::io::spill::scratch_file().unwrap()));
        let make = |i: usize| Expect {
            index: i,
            line: (i as u32 + 3) ^ 5,
            units: if i.is_multiple_of(3) {
                Units::Inch
            } else {
                Units::Mm
            },
            keeps_approach: i.is_multiple_of(2),
            orig: [i as f64, -0.1, 1e300 * (i % 7) as f64, f64::MIN_POSITIVE],
            corrected: [i as f64 + 0.25, -0.0, -4.4795, 7.0],
        };
        let n = 40_000;
        for i in 0..n {
            list.push(&make(i));
        }
        assert_eq!(list.len(), n);
        let mut r = list.reader().unwrap();
        for i in 0..n {
            let e = *r.next().unwrap().unwrap();
            assert_eq!(e, make(i));
            assert_eq!(e.corrected[1].to_bits(), (-0.0f64).to_bits());
        }
        assert!(r.next().unwrap().is_none());
    }
}
