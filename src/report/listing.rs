//! The `holes` listing: every drill point as a table, CSV or JSON.

use super::push_fixed;
use crate::dialect::Dialect;
use crate::interp::{self, BlockView, CycleId, DrillPoint, Observer, Outcome};
use crate::units::Units;
use std::fmt::Write as _;

/// Output format of the listing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Aligned columns for people.
    Table,
    /// `index,line,cycle,x,y,z,r,units,inherited`.
    Csv,
    /// An array of objects.
    Json,
}

/// The letters of a hole's inherited values (`XYZR` order).
fn inherited(h: &DrillPoint) -> &'static str {
    const NAMES: [&str; 16] = [
        "", "X", "Y", "XY", "Z", "XZ", "YZ", "XYZ", "R", "XR", "YR", "XYR", "ZR", "XZR", "YZR",
        "XYZR",
    ];
    NAMES[usize::from(h.inherited & 15)]
}

fn num(v: f64, h: &DrillPoint) -> String {
    let mut s = String::new();
    push_fixed(&mut s, v, h.units.min_decimals());
    s
}

/// The names of the cycles met so far: a program uses a handful, and a million holes
/// need not format a million names.
struct CycleNames<'d> {
    d: &'d Dialect,
    known: Vec<(CycleId, String)>,
}

impl CycleNames<'_> {
    fn of(&mut self, c: CycleId) -> &str {
        let i = match self.known.iter().position(|(k, _)| *k == c) {
            Some(i) => i,
            None => {
                self.known.push((c, c.name(self.d)));
                self.known.len() - 1
            }
        };
        &self.known[i].1
    }
}

/// A text of at most `N` bytes in a fixed array, so that it is copied into a row with one
/// fixed-size move; a longer one (a long call name) is kept in `long`.
#[derive(Clone)]
struct Field<const N: usize> {
    bytes: [u8; N],
    len: usize,
    long: Vec<u8>,
}

impl<const N: usize> Field<N> {
    fn new() -> Field<N> {
        Field {
            bytes: [0; N],
            len: 0,
            long: Vec::new(),
        }
    }

    fn set(&mut self, text: &[u8]) {
        self.len = text.len();
        if let Some(b) = self.bytes.get_mut(..text.len()) {
            b.copy_from_slice(text);
        } else {
            self.long.clear();
            self.long.extend_from_slice(text);
        }
    }
}

/// A whole number as decimal text and the comma after it, carried from row to row: the
/// index counts up by one and the line stays or grows by one, so the text of the last
/// row is copied into the listing and, where the number grew by one, its last digits are
/// counted up in place, in the copy and in the kept text (which is read again only a row
/// later, when those byte-wide writes are long done: a copy of bytes just written one
/// at a time would wait for them).
struct Decimal {
    /// The number of `bytes` (when `len` > 0).
    value: u64,
    /// The digits and the comma, left-aligned: `u64::MAX` has 20 digits.
    bytes: [u8; 24],
    /// The text's length with its comma; 0 before the first number.
    len: usize,
}

impl Decimal {
    fn new() -> Decimal {
        Decimal {
            value: 0,
            bytes: [0; 24],
            len: 0,
        }
    }

    /// Appends the text of `n` and a comma.
    #[inline(always)]
    fn put(&mut self, out: &mut Piece, n: u64) {
        let at = out.len;
        out.put(&self.bytes, 0);
        if n != self.value || self.len == 0 {
            let next = self.len > 0 && self.value.checked_add(1) == Some(n);
            if !(next && self.count_up(&mut out.buf[at..])) {
                self.format(n);
                out.put(&self.bytes, 0);
            }
            self.value = n;
        }
        out.len = at + self.len;
    }

    /// Counts the text up by one, in itself and in `copy` (its copy in the listing),
    /// through the trailing nines; false (and the text left to be formatted afresh)
    /// when every digit is a nine, so that the number gains a digit.
    fn count_up(&mut self, copy: &mut [u8]) -> bool {
        // The digits end before the comma.
        let mut i = self.len - 1;
        while i > 0 {
            i -= 1;
            let d = self.bytes[i];
            if d != b'9' {
                self.bytes[i] = d + 1;
                copy[i] = d + 1;
                return true;
            }
            self.bytes[i] = b'0';
            copy[i] = b'0';
        }
        false
    }

    /// Formats `n` and a comma into the kept text.
    #[cold]
    fn format(&mut self, n: u64) {
        let len = crate::rewrite::format::digit_count(n);
        crate::rewrite::format::put_digits(&mut self.bytes[..len], n);
        self.bytes[len] = b',';
        self.len = len + 1;
    }
}

/// A coordinate's text, kept from row to row: along a row of holes one of X and Y stays
/// the same, and is then not formatted again but copied from where the last row has it.
/// A changed value is formatted straight into the listing: a text formatted into a
/// buffer of its own and copied at once would stall the copy until its byte-wide writes
/// are done; the last row's bytes are long written.
struct Figure {
    /// The value's bits and the decimals it was written with.
    key: Option<(u64, usize)>,
    /// Where its text (with the separator before it) is in the listing.
    at: usize,
    len: usize,
}

impl Figure {
    fn new() -> Figure {
        Figure {
            key: None,
            at: 0,
            len: 0,
        }
    }

    /// Appends a comma (where `comma`), then `v` with `decimals` decimals
    /// ([`push_fixed`]).
    #[inline(always)]
    fn put(&mut self, out: &mut Piece, memo: &mut Memo, comma: bool, v: f64, decimals: usize) {
        if self.key == Some((v.to_bits(), decimals)) {
            // A 16-byte window: the text and what follows it in its row, all written a
            // row ago (the piece has room after its text).
            let window = out.buf.get(self.at..self.at + 16);
            match window.map(<[u8; 16]>::try_from) {
                Some(Ok(w)) if self.len <= 16 => out.put(&w, self.len),
                _ => out.repeat(self.at, self.len),
            }
            return;
        }
        self.put_new(out, memo, comma, v, decimals);
    }

    /// [`Figure::put`] of a value other than the last.
    #[inline(always)]
    fn put_new(&mut self, out: &mut Piece, memo: &mut Memo, comma: bool, v: f64, decimals: usize) {
        let at = out.len;
        out.put(b",", usize::from(comma));
        let set = Memo::set(v, decimals);
        if let Some(known) = memo.get(set, v, decimals) {
            // Straight from the slot: a copy through a local would wait for its writes.
            out.put(&known.text, usize::from(known.len));
        } else {
            Figure::format(out, memo, set, v, decimals);
        }
        self.key = Some((v.to_bits(), decimals));
        self.at = at;
        self.len = out.len - at;
    }

    /// Appends `v` formatted afresh, and notes its text for the memo.
    #[inline(never)]
    fn format(out: &mut Piece, memo: &mut Memo, set: usize, v: f64, decimals: usize) {
        let k = out.len;
        match crate::rewrite::format::write_fixed(&mut out.buf[k..k + 32], v, decimals) {
            Some(len) => {
                out.len = k + len;
                if len <= 22 && memo.waiting < 2 {
                    memo.pending[memo.waiting] = Pending {
                        set,
                        bits: v.to_bits(),
                        decimals,
                        at: k,
                        len,
                    };
                    memo.waiting += 1;
                }
            }
            None => {
                let mut s = String::new();
                push_fixed(&mut s, v, decimals);
                out.extend(s.as_bytes());
            }
        }
    }
}

/// The texts of coordinates met before, by their bits: a grid of holes has as many X
/// values as it has columns, and each comes back in every row. Two slots a set; a newly
/// formatted text is filed at the start of the next row, copied from the listing then
/// (bytes a row old: a copy of bytes just written one at a time would wait for them).
struct Memo {
    slots: Vec<Slot>,
    /// The set, bits, decimals, place and length in the listing of the texts formatted
    /// in the last row (at most 22 bytes each; X and Y): the first `waiting`.
    pending: [Pending; 2],
    waiting: usize,
}

/// A text to file: its set, the value's bits and decimals, its place and length in the
/// listing.
#[derive(Clone, Copy, Default)]
struct Pending {
    set: usize,
    bits: u64,
    decimals: usize,
    at: usize,
    len: usize,
}

/// A coordinate's bits and decimals, and its text (`len` 0: empty).
#[derive(Clone, Copy, Default)]
struct Slot {
    bits: u64,
    decimals: u8,
    len: u8,
    text: [u8; 22],
}

impl Memo {
    const SLOTS: usize = 4096;

    fn new() -> Memo {
        Memo {
            slots: vec![Slot::default(); Memo::SLOTS],
            pending: [Pending::default(); 2],
            waiting: 0,
        }
    }

    /// The first slot of the set of `v` with `decimals` decimals.
    fn set(v: f64, decimals: usize) -> usize {
        let h = (v.to_bits() ^ decimals as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        (h >> 53) as usize * 2 % Memo::SLOTS
    }

    /// The text of `v` with `decimals` decimals, if it was filed.
    fn get(&self, set: usize, v: f64, decimals: usize) -> Option<&Slot> {
        self.slots[set..set + 2]
            .iter()
            .find(|s| s.len > 0 && s.bits == v.to_bits() && usize::from(s.decimals) == decimals)
    }

    /// Files the texts formatted in the row before.
    #[inline(always)]
    fn file(&mut self, out: &[u8]) {
        if self.waiting > 0 {
            self.file_waiting(out);
        }
    }

    fn file_waiting(&mut self, out: &[u8]) {
        for i in 0..self.waiting.min(2) {
            self.file_one(out, self.pending[i]);
        }
        self.waiting = 0;
    }

    fn file_one(&mut self, out: &[u8], p: Pending) {
        let Pending {
            set,
            bits,
            decimals,
            at,
            len,
        } = p;
        let (Ok(short), Ok(d)) = (u8::try_from(len), u8::try_from(decimals)) else {
            return;
        };
        // Two slots a set: the empty one, else the one the value's bits pick.
        let slot = if self.slots[set].len == 0 {
            set
        } else if self.slots[set + 1].len == 0 {
            set + 1
        } else {
            set + usize::from(bits & 64 != 0)
        };
        // Straight into the slot: a copy through a local would wait for its writes.
        let s = &mut self.slots[slot];
        match out.get(at..at + 22) {
            Some(w) => s.text.copy_from_slice(w),
            None => s.text[..len].copy_from_slice(&out[at..at + len]),
        }
        s.bits = bits;
        s.decimals = d;
        s.len = short;
    }
}

/// The end of the last row written (`,z,r,units,inherited` and the line end), with what
/// it was written for: the bits of Z and R, the units and the inherited letters.
struct Tail {
    key: Option<(u64, u64, Units, u8)>,
    text: Field<32>,
}

/// Appends the text of `f` to `out`: a short one as the whole `N`-byte buffer, a
/// fixed-size move (the bytes after its text are written over by what follows).
#[inline(always)]
fn put<const N: usize>(out: &mut Piece, f: &Field<N>) {
    if f.len <= N {
        out.put(&f.bytes, f.len);
    } else {
        out.extend(&f.long);
    }
}

/// The piece of the listing being made: zeroed bytes of which the first `len` are made,
/// and after them always room for a row of usual fields ([`Piece::ROW`]), so that each
/// field is copied as a fixed-size array whose bytes after its text the next field
/// writes over; a longer field makes room for itself first.
struct Piece {
    buf: Vec<u8>,
    len: usize,
}

impl Piece {
    /// Room for a row of usual fields at their widest: two numbers (24 bytes each), a
    /// cycle name (32), two figures with their comma (1 + 32 each) and a tail (32).
    const ROW: usize = 256;

    /// An empty piece with room for `size` bytes and a row.
    fn new(size: usize) -> Piece {
        Piece {
            buf: vec![0; size + Piece::ROW],
            len: 0,
        }
    }

    /// The bytes made.
    fn made(&self) -> &[u8] {
        &self.buf[..self.len]
    }

    /// Makes sure `extra` bytes and a row fit after the bytes made.
    #[inline(always)]
    fn room(&mut self, extra: usize) {
        if self.len + extra + Piece::ROW > self.buf.len() {
            self.grow(extra);
        }
    }

    #[cold]
    fn grow(&mut self, extra: usize) {
        let want = (self.len + extra + Piece::ROW).max(2 * self.buf.len());
        self.buf.resize(want, 0);
    }

    /// Copies all of `bytes` after the bytes made and counts the first `n` of them made.
    #[inline(always)]
    fn put<const N: usize>(&mut self, bytes: &[u8; N], n: usize) {
        self.buf[self.len..self.len + N].copy_from_slice(bytes);
        self.len += n;
    }

    /// Appends `bytes` of any length.
    fn extend(&mut self, bytes: &[u8]) {
        self.room(bytes.len());
        self.buf[self.len..self.len + bytes.len()].copy_from_slice(bytes);
        self.len += bytes.len();
    }

    /// Appends again the `n` bytes made at `at`.
    fn repeat(&mut self, at: usize, n: usize) {
        self.room(n);
        self.buf.copy_within(at..at + n, self.len);
        self.len += n;
    }
}

/// The CSV listing, written row by row as the holes are found: every figure in place,
/// and formatted only when it differs from the row before (one of X and Y along a row
/// of holes; the end of the row, Z, R, units and inherited letters, along a cycle
/// series).
pub(crate) struct CsvRows<'d> {
    names: CycleNames<'d>,
    /// The cycle of the last row, and its name and a comma.
    cycle: Option<CycleId>,
    name: Field<32>,
    out: Piece,
    tail: Tail,
    index: Decimal,
    line: Decimal,
    x: Figure,
    y: Figure,
    memo: Memo,
}

impl<'d> CsvRows<'d> {
    /// The header alone, in a piece with room for `piece` bytes.
    fn new(d: &'d Dialect, piece: usize) -> CsvRows<'d> {
        let mut out = Piece::new(piece);
        out.extend(b"index,line,cycle,x,y,z,r,units,inherited\n");
        CsvRows {
            names: CycleNames {
                d,
                known: Vec::new(),
            },
            cycle: None,
            name: Field::new(),
            out,
            tail: Tail {
                key: None,
                text: Field::new(),
            },
            index: Decimal::new(),
            line: Decimal::new(),
            x: Figure::new(),
            y: Figure::new(),
            memo: Memo::new(),
        }
    }

    /// Appends the row of `h`: six fields, each with its separators.
    fn row(&mut self, h: &DrillPoint) {
        self.out.room(0);
        self.memo.file(self.out.made());
        // Compared in place: a copy of the hole's cycle, just written field by field,
        // would wait for those writes.
        if self.cycle.as_ref() != Some(&h.cycle) {
            let mut name = self.names.of(h.cycle).as_bytes().to_vec();
            name.push(b',');
            self.name.set(&name);
            self.cycle = Some(h.cycle);
        }
        let decimals = h.units.min_decimals();
        // Field by field with early exits: one wide load of Z and R together would wait
        // for the interpreter's two writes of them.
        let same = self.tail.key.is_some_and(|(z, r, units, inherited)| {
            z == h.z.to_bits() && r == h.r.to_bits() && units == h.units && inherited == h.inherited
        });
        if !same {
            let key = Some((h.z.to_bits(), h.r.to_bits(), h.units, h.inherited));
            let mut t = String::new();
            for v in [h.z, h.r] {
                t.push(',');
                push_fixed(&mut t, v, decimals);
            }
            t.push(',');
            t.push_str(h.units.name());
            t.push(',');
            t.push_str(inherited(h));
            t.push('\n');
            self.tail.text.set(t.as_bytes());
            self.tail.key = key;
        }
        let out = &mut self.out;
        self.index.put(out, h.index as u64);
        self.line.put(out, u64::from(h.line));
        put(out, &self.name);
        self.x.put(out, &mut self.memo, false, h.x, decimals);
        self.y.put(out, &mut self.memo, true, h.y, decimals);
        put(out, &self.tail.text);
    }
}

/// Interprets a word-address program and writes its CSV listing as the holes are found
/// (no list of the holes is kept): the text of [`holes`] with [`Format::Csv`] (as bytes:
/// every figure is ASCII, and 50 MB are not checked again for UTF-8), and the run's
/// outcome. A caller that finds errors in the outcome discards the text.
pub fn csv(src: &[u8], d: &Dialect) -> (Vec<u8>, Outcome) {
    // Made in pieces in a buffer that stays in the cache, each piece then appended to
    // room for rows three times as long as the lines, so that the text is not copied as
    // it grows: the rows of continuation blocks like `X123.456 Y789.012` are.
    // Untouched room costs no memory, and a longer listing grows as usual. At most 16M
    // rows (under 1 GB) are asked for at once, so that a huge program is not refused
    // room it may never need.
    let mut whole = crate::io::large_buffer(64 + (src.len() / 19 + 1).min(1 << 24) * 56);
    let (out, written) = csv_to(src, d, &mut whole);
    debug_assert!(written.is_ok(), "a Vec takes every write");
    (whole, out)
}

/// The listing written out in pieces of about this size: small enough to stay in the
/// cache and to reuse the same memory (a listing held whole is fresh memory the kernel
/// must clear page by page), large enough that the writes cost little.
const PIECE: usize = 128 << 10;

/// The CSV listing written to `to` in pieces as the holes are found.
struct Streamed<'d, W> {
    rows: CsvRows<'d>,
    to: W,
    /// Bytes written so far, or the first write's failure (nothing is written after it).
    written: std::io::Result<u64>,
    piece: usize,
}

impl<'d, W: std::io::Write> Streamed<'d, W> {
    /// Nothing written yet into `to`, rows made in pieces of `piece` bytes.
    fn new(d: &'d Dialect, to: W, piece: usize) -> Streamed<'d, W> {
        Streamed {
            rows: CsvRows::new(d, piece),
            to,
            written: Ok(0),
            piece,
        }
    }

    /// Writes what the rows hold and starts the next piece empty.
    fn flush(&mut self) {
        let rows = &mut self.rows;
        // The texts formatted in the last row are filed before their bytes go, and no
        // figure is copied from bytes that are gone.
        rows.memo.file(rows.out.made());
        rows.x.key = None;
        rows.y.key = None;
        if let Ok(n) = &mut self.written {
            match self.to.write_all(rows.out.made()) {
                Ok(()) => *n += rows.out.len as u64,
                Err(e) => self.written = Err(e),
            }
        }
        rows.out.len = 0;
    }
}

impl<W: std::io::Write> Observer for Streamed<'_, W> {
    /// A row is made of the holes alone, so the usual block is read without its tokens,
    /// and its holes are handed without its view.
    const TOKENS: bool = false;
    const HOLES_ALONE: bool = true;

    fn block(&mut self, view: &BlockView<'_>) {
        self.holes(view.holes);
    }

    fn holes(&mut self, holes: &[DrillPoint]) {
        for h in holes {
            self.rows.row(h);
        }
        if self.rows.out.len >= self.piece {
            self.flush();
        }
    }
}

/// Interprets a word-address program and writes its CSV listing to `to` as the holes are
/// found, in pieces that reuse one buffer: the same bytes as [`csv`], with the run's
/// outcome and the bytes written (or the first write's failure; nothing more is written
/// after it). The listing of a program with errors is written as far as it goes: a
/// caller that must write nothing then takes back what was written (truncates a file) or
/// writes to memory with [`csv`].
pub fn csv_to<W: std::io::Write>(
    src: &[u8],
    d: &Dialect,
    to: W,
) -> (Outcome, std::io::Result<u64>) {
    csv_in_pieces(src, d, to, PIECE)
}

fn csv_in_pieces<W: std::io::Write>(
    src: &[u8],
    d: &Dialect,
    to: W,
    piece: usize,
) -> (Outcome, std::io::Result<u64>) {
    let mut s = Streamed::new(d, to, piece);
    let out = interp::run(src, d, &mut s);
    s.flush();
    if s.written.is_ok() {
        if let Err(e) = s.to.flush() {
            s.written = Err(e);
        }
    }
    (out, s.written)
}

/// Renders the holes.
pub fn holes(holes: &[DrillPoint], d: &Dialect, format: Format) -> String {
    let mut names = CycleNames {
        d,
        known: Vec::new(),
    };
    match format {
        Format::Csv => {
            let mut s = Streamed::new(d, Vec::new(), PIECE);
            // A few holes at a time, so that the piece is written out as it fills.
            for some in holes.chunks(256) {
                s.holes(some);
            }
            s.flush();
            // Built from ASCII figures and the names' UTF-8: never lossy.
            String::from_utf8(s.to)
                .unwrap_or_else(|e| String::from_utf8_lossy(e.as_bytes()).into_owned())
        }
        Format::Json => {
            let rows: Vec<serde_json::Value> = holes
                .iter()
                .map(|h| {
                    serde_json::json!({
                        "index": h.index,
                        "line": h.line,
                        "cycle": names.of(h.cycle),
                        "x": h.x, "y": h.y, "z": h.z, "r": h.r,
                        "units": h.units,
                        "inherited": inherited(h),
                    })
                })
                .collect();
            let mut out = serde_json::to_string_pretty(&rows).unwrap_or_default();
            out.push('\n');
            out
        }
        Format::Table => {
            let mut out = format!(
                "{:>6} {:>6} {:<8} {:>12} {:>12} {:>12} {:>12}  {:<5} {}\n",
                "index", "line", "cycle", "x", "y", "z", "r", "units", "inherited"
            );
            for h in holes {
                let _ = writeln!(
                    out,
                    "{:>6} {:>6} {:<8} {:>12} {:>12} {:>12} {:>12}  {:<5} {}",
                    h.index,
                    h.line,
                    names.of(h.cycle),
                    num(h.x, h),
                    num(h.y, h),
                    num(h.z, h),
                    num(h.r, h),
                    h.units.name(),
                    inherited(h)
                );
            }
            let _ = writeln!(out, "{} drill point(s)", holes.len());
            out
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{fixed, push_fixed};
    use super::{csv, holes, Format};
    use crate::dialect::Dialect;
    use crate::interp;

    /// The CSV written as the holes are found is the listing of the collected holes, byte
    /// for byte: on the samples of every word-address dialect (cycle series with
    /// inherited Z and R, K/L repeats, inch, explicit holes, Sinumerik calls) and on a
    /// program whose depth, R plane and units change between the rows.
    #[test]
    fn the_streamed_csv_is_the_listing_of_the_collected_holes() {
        let samples: [(&str, &[u8]); 5] = [
            (
                "fanuc",
                include_bytes!("../../samples/inch-plate/inch-plate.nc"),
            ),
            (
                "linuxcnc",
                include_bytes!("../../samples/incremental-repeat/incremental-repeat.ngc"),
            ),
            (
                "fanuc",
                include_bytes!("../../samples/explicit-drill/explicit-drill.nc"),
            ),
            (
                "sinumerik",
                include_bytes!("../../samples/sinumerik-panel/sinumerik-panel.mpf"),
            ),
            (
                "fanuc",
                b"G21 G90 G0 X0. Y0. Z50.\nG99 G81 X1. Y2. Z-5. R2. F100.\nX3.\nX4. Z-6.\n\
                  X5. R3.\nG98 G83 X6. Y1. Z-6. R3. Q1.\nG80\nG20\nG81 X1. Y1. Z-.2 R.1\nX2.\n\
                  G80\nG21 G0 X7. Y7.\nG1 Z-5.\nG0 Z50.\nM30\n",
            ),
        ];
        let mut programs: Vec<(Dialect, &[u8])> = samples
            .into_iter()
            .map(|(name, src)| (Dialect::builtin(name).unwrap(), src))
            .collect();
        // Fields longer than their fixed buffers: a call name of 40 bytes, and figures
        // of more than 32 (digits beyond a u64 go through the standard formatter).
        let mut long = Dialect::builtin("sinumerik").unwrap();
        let mut call = long.calls[0].clone();
        call.name = "DRILL_WITH_A_NAME_LONGER_THAN_THIRTY_TWO".into();
        long.calls.push(call);
        programs.push((
            long,
            b"G17 G90 G71\nG0 X0 Y0 Z50\nMCALL DRILL_WITH_A_NAME_LONGER_THAN_THIRTY_TWO(50, 0, 2, -5, )\n\
              X20 Y20\nX123456789012345678901234567890.5 Y-98765432109876543210987654321.25\n\
              X40\nX60\nMCALL\nM30\n",
        ));
        programs.push((
            Dialect::builtin("fanuc").unwrap(),
            b"G21 G90 G0 X0. Y0. Z50.\nG99 G81 X1. Y2. Z-123456789012345678901234567890.1 R2. F100.\n\
              X99999999999999999999. Y-18446744073709551.616\nX3.\nX4.\nG80\nM30\n",
        ));
        let mut long_rows = 0;
        // A grid whose X values come back in every row (texts reused by their bits),
        // with negative values and a column at X0.
        let mut grid = String::from("G21 G90 G0 X0. Y0. Z50.\nG99 G81 X0. Y0. Z-5. R2. F100.\n");
        for i in 1..600 {
            grid.push_str(&format!(
                "X{:.3} Y{:.3}\n",
                (i % 37) as f64 * 0.899 - 9.0,
                (i / 37) as f64 * 1.25
            ));
        }
        grid.push_str("G80\nM30\n");
        let grid = grid.into_bytes();
        programs.push((Dialect::builtin("fanuc").unwrap(), &grid));
        for (d, src) in programs {
            let (collected, out) = interp::holes(src, &d);
            assert!(!out.has_errors(), "{:?}", out.diagnostics);
            assert!(collected.len() > 3);
            let (streamed, out2) = csv(src, &d);
            assert_eq!(out2.holes, collected.len());
            assert_eq!(streamed, holes(&collected, &d, Format::Csv).as_bytes());
            // Every field written afresh, nothing cached.
            let mut want = String::from("index,line,cycle,x,y,z,r,units,inherited\n");
            for h in &collected {
                let n = h.units.min_decimals();
                want.push_str(&format!(
                    "{},{},{},{},{},{},{},{},{}\n",
                    h.index,
                    h.line,
                    h.cycle.name(&d),
                    fixed(h.x, n),
                    fixed(h.y, n),
                    fixed(h.z, n),
                    fixed(h.r, n),
                    h.units.name(),
                    super::inherited(h)
                ));
            }
            assert_eq!(streamed, want.as_bytes());
            // Written out in pieces (after every block, after a few, in the usual size):
            // the same bytes, whatever the pieces' boundaries.
            for piece in [0, 1, 50, 333, super::PIECE] {
                let mut to = Vec::new();
                let (out3, written) = super::csv_in_pieces(src, &d, &mut to, piece);
                assert_eq!(out3.holes, collected.len());
                assert_eq!(written.unwrap(), to.len() as u64);
                assert_eq!(to, want.as_bytes(), "pieces of {piece}");
            }
            long_rows += want
                .lines()
                .filter(|row| row.split(',').any(|f| f.len() > 32))
                .count();
        }
        assert!(long_rows >= 4, "{long_rows}");
    }

    /// A write that fails stops the writing: its failure is returned, and nothing is
    /// written after it, while the program is read to its end.
    #[test]
    fn a_failed_write_is_returned_and_nothing_follows_it() {
        struct Fails {
            room: usize,
            got: Vec<u8>,
            calls_after: usize,
        }
        impl std::io::Write for Fails {
            fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
                if self.room == 0 {
                    self.calls_after += 1;
                    return Err(std::io::Error::other("disk full"));
                }
                let n = b.len().min(self.room);
                self.room -= n;
                self.got.extend_from_slice(&b[..n]);
                Ok(n)
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Ok(())
            }
        }
        let mut src = String::from("G21 G90 G0 X0. Y0. Z50.\nG99 G81 X0. Y0. Z-5. R2. F100.\n");
        for i in 1..500 {
            src.push_str(&format!("X{i}. Y{}.\n", i % 7));
        }
        src.push_str("G80\nM30\n");
        let d = Dialect::builtin("fanuc").unwrap();
        let mut to = Fails {
            room: 1000,
            got: Vec::new(),
            calls_after: 0,
        };
        let (out, written) = super::csv_in_pieces(src.as_bytes(), &d, &mut to, 64);
        assert_eq!(out.holes, 500);
        assert_eq!(written.unwrap_err().to_string(), "disk full");
        assert_eq!(to.got.len(), 1000);
        assert_eq!(to.calls_after, 1);
        let (whole, _) = csv(src.as_bytes(), &d);
        assert_eq!(to.got, whole[..1000]);
    }

    /// The carried decimal text is the number's, counting up, staying, jumping (also
    /// down, to fewer digits) and carrying through nines into a new digit.
    #[test]
    fn decimal_text_carried_from_row_to_row_is_the_numbers() {
        let mut d = super::Decimal::new();
        let mut seq: Vec<u64> = vec![0, 0, 1, 9, 10, 99, 100, 101, 7, 8, 999_999, 1_000_000];
        seq.extend(0..2_000);
        seq.extend([u64::MAX - 1, u64::MAX, 5, 19, 20, 20, 21]);
        // A jump down leaves the longer number's digits before the text.
        seq.extend([123, 9, 10, 11, 5_000, 99, 100, 7_777_777, 999, 1_000, 1_001]);
        seq.extend([0, u64::MAX, 0, 1]);
        // A random walk: mostly one up or the same, sometimes a jump either way.
        let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut n = 0u64;
        for _ in 0..50_000 {
            let x = next();
            n = match x % 8 {
                0 => x % 1_000_000,
                1 => n / 10,
                2 => n,
                _ => n + 1,
            };
            seq.push(n);
        }
        // Written after what is already in the listing, as in a row.
        let mut out = super::Piece::new(0);
        out.extend(b"row,");
        for n in seq {
            out.len = 4;
            d.put(&mut out, n);
            assert_eq!(out.made(), format!("row,{n},").as_bytes());
        }
    }

    /// The in-place formatter writes what `format!` writes (without negative zero), on
    /// ties, near-ties, large values and every decimal count the listing uses.
    #[test]
    fn push_fixed_is_the_standard_rounding() {
        let mut values = vec![
            0.0, -0.0, 0.0005, -0.0005, 1.0005, 2.5, -2.5, 0.125, 1e9, -1e12,
        ];
        values.extend([
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            123.4565,
            99.9995,
        ]);
        let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        for _ in 0..20_000 {
            let x = next();
            let v = (x % 2_000_000_000) as f64 / 1000.0 - 1_000_000.0;
            values.push(v);
            values.push(v / 7.0);
            values.push((x % 100_000) as f64 * 0.0005);
        }
        for v in values {
            for d in [0, 1, 3, 4, 6] {
                let t = format!("{v:.d$}");
                let want = if t
                    .trim_start_matches('-')
                    .bytes()
                    .all(|b| b == b'0' || b == b'.')
                {
                    t.trim_start_matches('-').to_string()
                } else {
                    t
                };
                let mut got = String::from("x");
                push_fixed(&mut got, v, d);
                assert_eq!(&got[1..], want, "{v} with {d} decimals");
                assert_eq!(fixed(v, d), want);
            }
        }
    }
}
