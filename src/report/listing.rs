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

/// A whole number as decimal text, kept from row to row: the index counts up by one and
/// the line stays or grows a little, so the text is mostly carried, not rewritten.
struct Decimal {
    value: Option<u64>,
    /// The digits, right-aligned; the text is `digits[start..]`.
    digits: [u8; 20],
    start: usize,
}

impl Decimal {
    fn new() -> Decimal {
        Decimal {
            value: None,
            digits: [b'0'; 20],
            start: 20,
        }
    }

    /// The text of `n`.
    fn of(&mut self, n: u64) -> &str {
        match self.value {
            Some(v) if v == n => {}
            Some(v) if v.checked_add(1) == Some(n) => {
                // Add one: carry through the trailing nines, into a new leading digit
                // when all were nines (the bytes before `start` are left from longer
                // numbers, not zeros). `v` < u64::MAX, so it is never twenty nines.
                let mut i = self.digits.len();
                loop {
                    i -= 1;
                    if i < self.start {
                        self.digits[i] = b'1';
                        self.start = i;
                        break;
                    }
                    if self.digits[i] == b'9' {
                        self.digits[i] = b'0';
                    } else {
                        self.digits[i] += 1;
                        break;
                    }
                }
            }
            _ => {
                let mut m = n;
                let mut i = self.digits.len();
                loop {
                    i -= 1;
                    self.digits[i] = b'0' + (m % 10) as u8;
                    m /= 10;
                    if m == 0 {
                        break;
                    }
                }
                self.start = i;
            }
        }
        self.value = Some(n);
        // ASCII digits are always UTF-8.
        std::str::from_utf8(&self.digits[self.start..]).unwrap_or_default()
    }
}

/// A coordinate's text, kept from row to row: along a row of holes one of X and Y stays
/// the same, and is then not formatted again.
#[derive(Default)]
struct Figure {
    /// The value's bits and the decimals it was written with.
    key: Option<(u64, usize)>,
    text: String,
}

impl Figure {
    /// The text of `v` with `decimals` decimals ([`push_fixed`]).
    fn of(&mut self, v: f64, decimals: usize) -> &str {
        let key = Some((v.to_bits(), decimals));
        if self.key != key {
            self.text.clear();
            push_fixed(&mut self.text, v, decimals);
            self.key = key;
        }
        &self.text
    }
}

/// The end of the last row written (`,z,r,units,inherited` and the line end), with what
/// it was written for: the bits of Z and R, the units and the inherited letters.
#[derive(Default)]
struct Tail {
    key: Option<(u64, u64, Units, u8)>,
    text: String,
}

/// The CSV listing, written row by row as the holes are found: every figure in place,
/// and formatted only when it differs from the row before (one of X and Y along a row
/// of holes; the end of the row, Z, R, units and inherited letters, along a cycle
/// series).
pub(crate) struct CsvRows<'d> {
    names: CycleNames<'d>,
    out: String,
    last: Tail,
    index: Decimal,
    line: Decimal,
    x: Figure,
    y: Figure,
}

impl<'d> CsvRows<'d> {
    /// The header alone, with room for `rows` rows.
    fn new(d: &'d Dialect, rows: usize) -> CsvRows<'d> {
        // About 50 bytes a row.
        let mut out = String::with_capacity(64 + rows * 56);
        out.push_str("index,line,cycle,x,y,z,r,units,inherited\n");
        CsvRows {
            names: CycleNames {
                d,
                known: Vec::new(),
            },
            out,
            last: Tail::default(),
            index: Decimal::new(),
            line: Decimal::new(),
            x: Figure::default(),
            y: Figure::default(),
        }
    }

    /// Appends the row of `h`.
    fn row(&mut self, h: &DrillPoint) {
        let out = &mut self.out;
        out.push_str(self.index.of(h.index as u64));
        out.push(',');
        out.push_str(self.line.of(u64::from(h.line)));
        out.push(',');
        out.push_str(self.names.of(h.cycle));
        out.push(',');
        let decimals = h.units.min_decimals();
        out.push_str(self.x.of(h.x, decimals));
        out.push(',');
        out.push_str(self.y.of(h.y, decimals));
        let key = Some((h.z.to_bits(), h.r.to_bits(), h.units, h.inherited));
        let tail = &mut self.last;
        if tail.key != key {
            tail.text.clear();
            for v in [h.z, h.r] {
                tail.text.push(',');
                push_fixed(&mut tail.text, v, decimals);
            }
            tail.text.push(',');
            tail.text.push_str(h.units.name());
            tail.text.push(',');
            tail.text.push_str(inherited(h));
            tail.text.push('\n');
            tail.key = key;
        }
        out.push_str(&tail.text);
    }
}

impl Observer for CsvRows<'_> {
    fn block(&mut self, view: &BlockView<'_>) {
        for h in view.holes {
            self.row(h);
        }
    }
}

/// Interprets a word-address program and writes its CSV listing as the holes are found
/// (no list of the holes is kept): the text of [`holes`] with [`Format::Csv`], and the
/// run's outcome. A caller that finds errors in the outcome discards the text.
pub fn csv(src: &[u8], d: &Dialect) -> (String, Outcome) {
    let mut rows = CsvRows::new(d, 0);
    let out = interp::run(src, d, &mut rows);
    (rows.out, out)
}

/// Renders the holes.
pub fn holes(holes: &[DrillPoint], d: &Dialect, format: Format) -> String {
    let mut names = CycleNames {
        d,
        known: Vec::new(),
    };
    match format {
        Format::Csv => {
            let mut rows = CsvRows::new(d, holes.len());
            for h in holes {
                rows.row(h);
            }
            rows.out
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
        let programs: [(&str, &[u8]); 5] = [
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
        for (dialect, src) in programs {
            let d = Dialect::builtin(dialect).unwrap();
            let (collected, out) = interp::holes(src, &d);
            assert!(!out.has_errors(), "{:?}", out.diagnostics);
            assert!(collected.len() > 3);
            let (streamed, out2) = csv(src, &d);
            assert_eq!(out2.holes, collected.len());
            assert_eq!(streamed, holes(&collected, &d, Format::Csv));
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
            assert_eq!(streamed, want);
        }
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
        // A random walk: mostly one up or the same, sometimes a jump either way.
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut n = 0u64;
        for _ in 0..50_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            n = match x % 8 {
                0 => x % 1_000_000,
                1 => n / 10,
                2 => n,
                _ => n + 1,
            };
            seq.push(n);
        }
        for n in seq {
            assert_eq!(d.of(n), n.to_string());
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
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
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
