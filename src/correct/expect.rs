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

    const SIZE: usize = 8 * 8 + 8 + 4 + 1;

    fn write(&self, to: &mut Vec<u8>) {
        for v in self.orig.iter().chain(&self.corrected) {
            to.extend_from_slice(&v.to_le_bytes());
        }
        to.extend_from_slice(&(self.index as u64).to_le_bytes());
        to.extend_from_slice(&self.line.to_le_bytes());
        to.push(u8::from(self.keeps_approach) | (u8::from(self.units == Units::Inch) << 1));
    }

    fn read(b: &[u8; Self::SIZE]) -> Expect {
        let f = |k: usize| {
            let mut w = [0u8; 8];
            w.copy_from_slice(&b[8 * k..8 * k + 8]);
            f64::from_le_bytes(w)
        };
        let mut idx = [0u8; 8];
        idx.copy_from_slice(&b[64..72]);
        let mut line = [0u8; 4];
        line.copy_from_slice(&b[72..76]);
        let bits = b[76];
        Expect {
            index: u64::from_le_bytes(idx) as usize,
            line: u32::from_le_bytes(line),
            units: if bits & 2 != 0 {
                Units::Inch
            } else {
                Units::Mm
            },
            keeps_approach: bits & 1 != 0,
            orig: [f(0), f(1), f(2), f(3)],
            corrected: [f(4), f(5), f(6), f(7)],
        }
    }
}

/// The expectations of every hole, in program order.
pub(crate) struct Expectations {
    spill: Spill,
    count: usize,
    /// The first write error (the scratch file), reported before the read-back.
    error: Option<std::io::Error>,
}

impl Expectations {
    /// An empty list spilling into `scratch` (none: memory).
    pub(crate) fn new(scratch: Option<Box<dyn Scratch>>) -> Expectations {
        Expectations {
            spill: Spill::new(scratch),
            count: 0,
            error: None,
        }
    }

    pub(crate) fn push(&mut self, e: &Expect) {
        e.write(self.spill.buf());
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
        })
    }
}

/// The expectations, one after the other.
pub(crate) struct Reader<'a> {
    from: Box<dyn Read + 'a>,
    left: usize,
}

impl Reader<'_> {
    /// The next hole's expectation; `None` after the last.
    pub(crate) fn next(&mut self) -> std::io::Result<Option<Expect>> {
        if self.left == 0 {
            return Ok(None);
        }
        self.left -= 1;
        let mut b = [0u8; Expect::SIZE];
        self.from.read_exact(&mut b)?;
        Ok(Some(Expect::read(&b)))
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
            line: i as u32 + 3,
            units: if i.is_multiple_of(3) {
                Units::Inch
            } else {
                Units::Mm
            },
            keeps_approach: i.is_multiple_of(2),
            orig: [i as f64, -0.1, 1e300, f64::MIN_POSITIVE],
            corrected: [i as f64 + 0.25, -0.0, -4.4795, 7.0],
        };
        let n = 40_000;
        for i in 0..n {
            list.push(&make(i));
        }
        assert_eq!(list.len(), n);
        let mut r = list.reader().unwrap();
        for i in 0..n {
            let e = r.next().unwrap().unwrap();
            assert_eq!(e, make(i));
            assert_eq!(e.corrected[1].to_bits(), (-0.0f64).to_bits());
        }
        assert!(r.next().unwrap().is_none());
    }
}
