//! Point tables (`.pnt`): `BEGIN name .PNT MM|INCH`, a header `NR X Y Z FADE ...`, one
//! row per point, `[END]`. Columns are fixed-width: a field runs from its header name to
//! the next one. Rows whose `FADE` is `1` (or `Y`) are hidden: the control skips them.

use super::lex::{number, Num};
use crate::syntax::Diagnostic;
use crate::units::Units;
use std::ops::Range;

/// One value of a row, with where it stands.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Field {
    /// Its value.
    pub value: f64,
    /// The number's bytes in the table.
    pub range: Range<usize>,
    /// Digits after the point.
    pub frac: usize,
    /// Bytes available for it: the number and the blanks after it up to the next
    /// column, less one separating blank (a longer number would shift the columns).
    pub room: usize,
}

/// A visible point of the table.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Row {
    /// 1-based line in the table.
    pub line: u32,
    /// Byte offset of the row.
    pub start: usize,
    /// X, Y, Z (Z absent: 0).
    pub xyz: [Option<Field>; 3],
}

/// A parsed point table.
#[derive(Clone, Debug, Default)]
pub(crate) struct Table {
    /// Its units.
    pub units: Option<Units>,
    /// The visible rows, in order.
    pub rows: Vec<Row>,
}

impl Row {
    /// The point's coordinate `a` (0 when the field is blank).
    pub(crate) fn coord(&self, a: usize) -> f64 {
        self.xyz[a].as_ref().map_or(0.0, |f| f.value)
    }
}

fn lines(src: &[u8]) -> Vec<Range<usize>> {
    let mut out = Vec::new();
    let mut s = 0;
    let mut i = 0;
    while i < src.len() {
        if src[i] == b'\n' || src[i] == b'\r' {
            out.push(s..i);
            if src[i] == b'\r' && src.get(i + 1) == Some(&b'\n') {
                i += 1;
            }
            s = i + 1;
        }
        i += 1;
    }
    if s < src.len() {
        out.push(s..src.len());
    }
    out
}

/// Parses a point table. Every problem is a diagnostic with its byte range.
pub(crate) fn parse(src: &[u8]) -> (Table, Vec<Diagnostic>) {
    parse_stated(src, None)
}

/// [`parse`] with the units stated on the command line (`--units`, the program's units):
/// a table whose BEGIN line names no units is read in them; one whose BEGIN line names
/// other units is refused (a table is never converted).
pub(crate) fn parse_stated(src: &[u8], stated: Option<Units>) -> (Table, Vec<Diagnostic>) {
    let mut t = Table::default();
    let mut diags = Vec::new();
    let ls = lines(src);
    let mut header: Option<(usize, Vec<(String, usize)>)> = None;
    let mut begun = false;
    let mut ended = false;
    for (li, r) in ls.iter().enumerate() {
        let text = &src[r.clone()];
        let trimmed: Vec<u8> = text
            .iter()
            .copied()
            .skip_while(|b| b.is_ascii_whitespace())
            .collect();
        if trimmed.is_empty() || ended {
            continue;
        }
        let upper = String::from_utf8_lossy(&trimmed).to_ascii_uppercase();
        if !begun {
            if !upper.starts_with("BEGIN") {
                diags.push(
                    Diagnostic::error(
                        r.clone(),
                        "a point table starts with `BEGIN name .PNT MM` (or INCH)",
                    )
                    .with_help("is this a point table? write the BEGIN line the control writes"),
                );
                return (t, diags);
            }
            let words: Vec<&str> = upper.split_whitespace().collect();
            t.units = match words.last() {
                Some(&"MM") => Some(Units::Mm),
                Some(&"INCH") => Some(Units::Inch),
                _ => None,
            };
            if !upper.contains(".PNT") {
                diags.push(Diagnostic::warning(
                    r.clone(),
                    "the BEGIN line does not name a .PNT table",
                ));
            }
            begun = true;
            continue;
        }
        if upper.starts_with("[END]") {
            ended = true;
            continue;
        }
        let Some((_, cols)) = &header else {
            let cols = header_columns(text);
            for need in ["X", "Y"] {
                if !cols.iter().any(|(n, _)| n == need) {
                    diags.push(
                        Diagnostic::error(
                            r.clone(),
                            format!("the table header has no {need} column"),
                        )
                        .with_help("the header names the columns: NR X Y Z FADE ..."),
                    );
                }
            }
            header = Some((li, cols));
            continue;
        };
        let cells = Cells {
            src,
            line: r.clone(),
            cols,
        };
        let fade = cells.field_of("FADE").map(|(range, _)| {
            String::from_utf8_lossy(&src[range])
                .trim()
                .to_ascii_uppercase()
        });
        if matches!(fade.as_deref(), Some("1" | "Y")) {
            continue;
        }
        let before = diags.len();
        let xyz = [
            cells.value("X", &mut diags),
            cells.value("Y", &mut diags),
            cells.value("Z", &mut diags),
        ];
        if diags.len() == before && (xyz[0].is_none() || xyz[1].is_none()) {
            diags.push(
                Diagnostic::error(r.clone(), "the point has no X or no Y")
                    .with_help("give every point its X and Y, or hide it with FADE 1"),
            );
        }
        t.rows.push(Row {
            line: li as u32 + 1,
            start: r.start,
            xyz,
        });
    }
    if begun && header.is_none() {
        diags.push(
            Diagnostic::error(src.len()..src.len(), "the point table has no header line")
                .with_help("after BEGIN comes the header: NR X Y Z FADE ..."),
        );
    }
    let begin_line = ls.first().cloned().unwrap_or(0..0);
    match (t.units, stated) {
        (Some(u), Some(s)) if u != s => diags.push(
            Diagnostic::error(
                begin_line.clone(),
                format!(
                    "the point table is in {} (its BEGIN line) but --units says {}",
                    u.name(),
                    s.name()
                ),
            )
            .with_help("correct the table with the units of its program (the table's own): drop --units or give the right one; holecomp never converts a table"),
        ),
        (None, Some(s)) if begun => t.units = Some(s),
        _ => {}
    }
    if begun && t.units.is_none() {
        diags.push(
            Diagnostic::error(
                ls.first().cloned().unwrap_or(0..0),
                "the BEGIN line does not say MM or INCH",
            )
            .with_help("end the BEGIN line with MM or INCH, as the control writes it"),
        );
    }
    if !begun {
        diags.push(
            Diagnostic::error(0..0, "the point table is empty")
                .with_help("a point table starts with `BEGIN name .PNT MM`"),
        );
    }
    (t, diags)
}

/// Names the point-table row of the first line where `got` differs from `want` (the
/// verified table and its recomputed correction): ` (row NR 7)`, or empty when that line
/// is no row (the BEGIN line, the header, `[END]`) or the tables are equal.
pub fn row_named(got: &[u8], want: &[u8]) -> String {
    let (g, w) = (lines(got), lines(want));
    let at = (0..g.len().max(w.len())).find(|&i| {
        let a = g.get(i).map(|r| &got[r.clone()]);
        let b = w.get(i).map(|r| &want[r.clone()]);
        a != b
    });
    let Some(i) = at else {
        return String::new();
    };
    let Some(r) = g.get(i) else {
        return String::new();
    };
    let text = String::from_utf8_lossy(&got[r.clone()]);
    let nr = text.split_whitespace().next().unwrap_or_default();
    if i < 2 || nr.is_empty() || !nr.bytes().all(|b| b.is_ascii_digit()) {
        return String::new();
    }
    format!(" (the point table's row NR {nr})")
}

/// The column names of a header line and where each starts.
fn header_columns(text: &[u8]) -> Vec<(String, usize)> {
    let mut cols = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if text[i].is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let s = i;
        while i < text.len() && !text[i].is_ascii_whitespace() {
            i += 1;
        }
        cols.push((String::from_utf8_lossy(&text[s..i]).to_ascii_uppercase(), s));
    }
    cols
}

/// The cells of one row: a field runs from its header name to the next one.
struct Cells<'a> {
    src: &'a [u8],
    line: Range<usize>,
    cols: &'a [(String, usize)],
}

impl Cells<'_> {
    /// The bytes of column `name` in this row and its width.
    fn field_of(&self, name: &str) -> Option<(Range<usize>, usize)> {
        let (cols, r) = (self.cols, &self.line);
        let text = &self.src[r.clone()];
        let k = cols.iter().position(|(n, _)| n == name)?;
        let s = cols[k].1;
        let e = cols.get(k + 1).map_or(text.len(), |c| c.1).min(text.len());
        (s < e).then(|| (r.start + s..r.start + e, e - s))
    }

    /// The number in column `name`, `None` when blank (or refused, with a diagnostic).
    fn value(&self, name: &str, diags: &mut Vec<Diagnostic>) -> Option<Field> {
        let src = self.src;
        let (range, width) = self.field_of(name)?;
        let cell = &src[range.clone()];
        let lead = cell
            .iter()
            .take_while(|b| **b == b' ' || **b == b'\t')
            .count();
        let len = cell[lead..]
            .iter()
            .take_while(|b| !b.is_ascii_whitespace())
            .count();
        if len == 0 {
            return None;
        }
        let rest = &cell[lead + len..];
        if rest.iter().any(|b| !b.is_ascii_whitespace()) {
            diags.push(
                Diagnostic::error(
                    range.clone(),
                    format!("column {name}: the value does not fit its column"),
                )
                .with_help(
                    "keep every value under its header name, as the control writes the table",
                ),
            );
            return None;
        }
        let s = range.start + lead;
        match number(&src[s..s + len]) {
            Some(Num { value, frac }) => Some(Field {
                value,
                range: s..s + len,
                frac,
                room: (width - lead).saturating_sub(1).max(len),
            }),
            None => {
                diags.push(
                    Diagnostic::error(
                        s..s + len,
                        format!(
                            "column {name}: `{}` is not a number",
                            String::from_utf8_lossy(&src[s..s + len])
                        ),
                    )
                    .with_help("write the coordinate as a number, e.g. +25.5"),
                );
                None
            }
        }
    }
}
