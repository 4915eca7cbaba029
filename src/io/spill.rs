//! A buffer that spills into a scratch store once it grows past a size: the `.diff`
//! writer keeps one hunk in it (its header needs the hunk's line counts, and a dense
//! program is one hunk of every line), the job its per-hole read-back expectations. With
//! a temporary file as the store, memory stays at the buffer's size whatever the input;
//! without one (in-memory jobs), the buffer grows.

use std::io::{Read, Seek, SeekFrom, Write};

/// A scratch store: a temporary file ([`scratch_file`]) or a `Cursor<Vec<u8>>`.
pub trait Scratch: Read + Write + Seek + Send {}
impl<T: Read + Write + Seek + Send> Scratch for T {}

/// An anonymous temporary file (removed by the system when it is closed) as a store.
pub fn scratch_file() -> std::io::Result<Box<dyn Scratch>> {
    Ok(Box::new(tempfile::tempfile()?))
}

/// Bytes appended in memory, moved to the store whenever they pass [`Spill::LIMIT`].
pub(crate) struct Spill {
    buf: Vec<u8>,
    store: Option<Box<dyn Scratch>>,
    /// Bytes in the store (from its start).
    spilled: u64,
}

impl Spill {
    /// How much stays in memory before it goes to the store.
    pub(crate) const LIMIT: usize = 1 << 20;

    /// An empty buffer spilling into `store` (none: it only grows).
    pub(crate) fn new(store: Option<Box<dyn Scratch>>) -> Spill {
        Spill {
            buf: Vec::new(),
            store,
            spilled: 0,
        }
    }

    /// The in-memory end, to append to.
    pub(crate) fn buf(&mut self) -> &mut Vec<u8> {
        &mut self.buf
    }

    /// Moves the buffer to the store when it has passed the limit.
    pub(crate) fn relieve(&mut self) -> std::io::Result<()> {
        if self.buf.len() < Self::LIMIT {
            return Ok(());
        }
        if let Some(store) = &mut self.store {
            store.write_all(&self.buf)?;
            self.spilled += self.buf.len() as u64;
            self.buf.clear();
        }
        Ok(())
    }

    /// Writes everything held, in order, to `to`, and empties the buffer for reuse.
    pub(crate) fn drain_to(&mut self, to: &mut dyn Write) -> std::io::Result<()> {
        if self.spilled > 0 {
            if let Some(store) = &mut self.store {
                store.flush()?;
                store.seek(SeekFrom::Start(0))?;
                // In large pieces (a dense program's hunk is most of its diff).
                let mut piece = vec![0u8; 1 << 18];
                let mut left = self.spilled;
                while left > 0 {
                    let n = piece.len().min(left as usize);
                    store.read_exact(&mut piece[..n])?;
                    to.write_all(&piece[..n])?;
                    left -= n as u64;
                }
                store.seek(SeekFrom::Start(0))?;
            }
            self.spilled = 0;
        }
        to.write_all(&self.buf)?;
        self.buf.clear();
        Ok(())
    }

    /// Everything held, in order, as a reader (the store from its start, then the
    /// buffer); the buffer is not emptied. Unbuffered: the reader reads in large pieces
    /// of its own (a buffer here would copy every byte once more).
    pub(crate) fn reader(&mut self) -> std::io::Result<impl Read + '_> {
        let stored: Box<dyn Read + '_> = match &mut self.store {
            Some(store) if self.spilled > 0 => {
                store.flush()?;
                store.seek(SeekFrom::Start(0))?;
                Box::new((&mut **store).take(self.spilled))
            }
            _ => Box::new(std::io::empty()),
        };
        Ok(stored.chain(&self.buf[..]))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_spilled_buffer_reads_back_in_order_and_drains_for_reuse() {
        for store in [None, Some(scratch_file().unwrap())] {
            let mut s = Spill::new(store);
            let mut want = Vec::new();
            for i in 0..300_000u32 {
                let b = i.to_le_bytes();
                s.buf().extend_from_slice(&b);
                want.extend_from_slice(&b);
                s.relieve().unwrap();
            }
            let mut got = Vec::new();
            s.reader().unwrap().read_to_end(&mut got).unwrap();
            assert_eq!(got, want);
            let mut drained = Vec::new();
            s.drain_to(&mut drained).unwrap();
            assert_eq!(drained, want);
            let mut left = Vec::new();
            s.reader().unwrap().read_to_end(&mut left).unwrap();
            assert!(left.is_empty());
            s.buf().extend_from_slice(b"again");
            let mut d = Vec::new();
            s.drain_to(&mut d).unwrap();
            assert_eq!(d, b"again");
        }
    }
}
