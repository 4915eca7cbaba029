//! A tolerant reader for the measurement tables that metrology software exports.
//!
//! Vision systems and laser trackers write CSV in many local styles: a few comment lines
//! (`//` or `#`) before the header, a comma, semicolon, tab or runs of spaces between
//! fields, a unit suffix on the column names (`x_mm`, `x_in`) and sometimes a decimal
//! comma. This reader accepts all of them, keeps the 1-based line number of every row so
//! errors can point at it, and checks the unit suffixes against the sidecar's `units`.
//! Comment and blank lines are skipped and the separator is sniffed from the header line
//! here; the fields of each line are read by the `csv` crate (quotes, doubled quotes,
//! any number of fields per row), one line at a time so that a quote left open cannot
//! swallow the rows after it.
//! It knows nothing about what the columns mean: the two table kinds (reference holes and
//! tracker grid) pick their columns from it.

use std::fmt;

use crate::model::Vec3;
use crate::units::Units;

/// The field separator detected from the header line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Separator {
    /// `,`
    Comma,
    /// `;`
    Semicolon,
    /// A tab.
    Tab,
    /// One or more spaces.
    Spaces,
}

impl Separator {
    fn detect(header: &str) -> Separator {
        if header.contains('\t') {
            Separator::Tab
        } else if header.contains(';') {
            Separator::Semicolon
        } else if header.contains(',') {
            Separator::Comma
        } else {
            Separator::Spaces
        }
    }

    /// The field delimiter byte handed to the CSV reader.
    fn delimiter(self) -> u8 {
        match self {
            Separator::Comma => b',',
            Separator::Semicolon => b';',
            Separator::Tab => b'\t',
            Separator::Spaces => b' ',
        }
    }

    /// The CSV reader of one line: this delimiter, no header, any number of fields,
    /// double quotes (not with blanks as the separator).
    fn reader(self) -> csv::ReaderBuilder {
        let mut reader = csv::ReaderBuilder::new();
        reader
            .delimiter(self.delimiter())
            .has_headers(false)
            .flexible(true)
            .quoting(self != Separator::Spaces)
            .double_quote(true)
            // A line's stray carriage return is a blank inside it, not a record end.
            .terminator(csv::Terminator::Any(b'\n'));
        reader
    }

    /// Whether a decimal comma can be told apart from the separator.
    fn allows_decimal_comma(self) -> bool {
        self != Separator::Comma
    }
}

fn unquote(field: &str) -> String {
    let t = field.trim();
    let t = t
        .strip_prefix('"')
        .and_then(|s| s.strip_suffix('"'))
        .unwrap_or(t);
    t.trim().to_string()
}

/// Reads the fields of one line with the `csv` crate: trimmed, unquoted (`""` inside
/// quotes is one quote), each with the 1-based character column of its first non-blank
/// character (of the separator ending it when the field is empty, one past the line's
/// end for an empty last field). Lines are read one at a time, so a quote left open
/// ends with its line instead of swallowing the rows after it.
fn split_line(reader: &csv::ReaderBuilder, sep: Separator, line: &str) -> Vec<(String, usize)> {
    match sep {
        Separator::Spaces => {
            // Runs of any blank separate: every blank becomes one space (the same number
            // of characters, so columns are kept) and empty fields are dropped. Quotes
            // are not special here; one pair around a field is removed.
            let spaced: String = line
                .chars()
                .map(|c| if c.is_whitespace() { ' ' } else { c })
                .collect();
            let mut col = 1;
            let mut out = Vec::new();
            for f in &record(reader, &spaced) {
                if !f.is_empty() {
                    out.push((unquote(f), col));
                }
                col += f.chars().count() + 1;
            }
            out
        }
        _ => {
            let delim = sep.delimiter() as char;
            let (normalised, cols) = field_starts(line, delim);
            record(reader, &normalised)
                .iter()
                .zip(cols)
                .map(|(f, col)| (f.trim().to_string(), col))
                .collect()
        }
    }
}

/// The raw fields of one line as the CSV reader splits it (none for an empty line).
fn record(reader: &csv::ReaderBuilder, line: &str) -> Vec<String> {
    let mut rdr = reader.from_reader(line.as_bytes());
    let mut rec = csv::StringRecord::new();
    match rdr.read_record(&mut rec) {
        Ok(true) => rec.iter().map(str::to_string).collect(),
        // The text is UTF-8 and one line; nothing else can fail.
        _ => Vec::new(),
    }
}

/// Where each field of a `delim`-separated line starts (1-based character column of its
/// first non-blank character), following the CSV reader's quoting: a field is quoted
/// when its first non-blank character is a double quote, a quote inside a quoted field
/// is written twice. Also the line with the blanks before an opening quote removed, so
/// the reader sees the quote at the start of its field (`a, "b, c"` is `a` and `b, c`).
fn field_starts(line: &str, delim: char) -> (String, Vec<usize>) {
    let mut normalised = String::with_capacity(line.len());
    let mut starts = Vec::new();
    let mut chars = line.chars().peekable();
    let mut col = 0;
    // Blanks seen at the start of the current field, not yet written.
    let mut pending = String::new();
    let (mut start, mut at_start, mut quoted) = (None, true, false);
    while let Some(c) = chars.next() {
        col += 1;
        if quoted {
            normalised.push(c);
            if c == '"' {
                if chars.peek() == Some(&'"') {
                    normalised.push('"');
                    chars.next();
                    col += 1;
                } else {
                    quoted = false;
                }
            }
            continue;
        }
        if c == delim {
            normalised.push_str(&pending);
            pending.clear();
            normalised.push(c);
            starts.push(start.unwrap_or(col));
            (start, at_start) = (None, true);
            continue;
        }
        if at_start && c.is_whitespace() {
            pending.push(c);
            continue;
        }
        if at_start && c == '"' {
            quoted = true;
        } else {
            normalised.push_str(&pending);
        }
        pending.clear();
        normalised.push(c);
        if start.is_none() && !c.is_whitespace() {
            start = Some(col);
        }
        at_start = false;
    }
    normalised.push_str(&pending);
    starts.push(start.unwrap_or(col + 1));
    (normalised, starts)
}

fn is_skippable(line: &str) -> bool {
    let t = line.trim();
    t.is_empty() || t.starts_with("//") || t.starts_with('#')
}

/// What went wrong in a table, without the file name (the caller adds it).
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum TableProblem {
    /// No header line at all.
    Empty,
    /// A required column is missing from the header.
    MissingColumn {
        /// The column's canonical name.
        column: String,
        /// The sidecar's units (the suffix a column may carry).
        units: Units,
        /// The header's column names as written.
        found: Vec<String>,
        /// The header's 1-based line number.
        line: usize,
    },
    /// Two header columns mean the same thing.
    DuplicateColumn {
        /// The column's canonical name.
        column: String,
    },
    /// A column's unit suffix contradicts the sidecar `units`.
    UnitMismatch {
        /// The column name as written in the header.
        column: String,
        /// The unit the suffix names.
        column_units: Units,
        /// The sidecar's `units`.
        sidecar_units: Units,
    },
    /// A row has no value for a column.
    MissingValue {
        /// 1-based line number.
        line: usize,
        /// 1-based character column where the value belongs.
        col: usize,
        /// The column's name as the header writes it (`mx_mm`).
        column: String,
    },
    /// A value is not a number.
    NotANumber {
        /// 1-based line number.
        line: usize,
        /// 1-based character column of the value.
        col: usize,
        /// The column's name as the header writes it (`mx_mm`).
        column: String,
        /// The text found.
        text: String,
    },
    /// A value is NaN or infinite.
    NotFinite {
        /// 1-based line number.
        line: usize,
        /// 1-based character column of the value.
        col: usize,
        /// The column's name as the header writes it (`mx_mm`).
        column: String,
        /// The text found.
        text: String,
    },
    /// No data rows after the header.
    NoRows,
}

impl fmt::Display for TableProblem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TableProblem::Empty => write!(
                f,
                "the file has no header line; add a header naming the columns"
            ),
            TableProblem::MissingColumn {
                column,
                units,
                found,
                ..
            } => write!(
                f,
                "header: column `{column}` is missing (found {}); name a column `{column}` or `{column}_{}` (the suffix gives the units)",
                if found.is_empty() {
                    "no columns".to_string()
                } else {
                    found
                        .iter()
                        .map(|c| format!("`{c}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                },
                units.name()
            ),
            TableProblem::DuplicateColumn { column } => write!(
                f,
                "header: column `{column}` appears more than once; keep one of them"
            ),
            TableProblem::UnitMismatch {
                column,
                column_units,
                sidecar_units,
            } => write!(
                f,
                "header: column `{column}` is in {column_units} but the sidecar says units = \"{sidecar_units}\"; \
                 set `units` in the sidecar to \"{column_units}\" or export the table in {sidecar_units}"
            ),
            TableProblem::MissingValue { column, .. } => write!(
                f,
                "column `{column}` has no value; fill it in or delete the row"
            ),
            TableProblem::NotANumber { column, text, .. } => write!(
                f,
                "column `{column}`: `{text}` is not a number; write a decimal number"
            ),
            TableProblem::NotFinite { column, text, .. } => write!(
                f,
                "column `{column}`: `{text}` is not a finite number; re-measure the point or delete the row"
            ),
            TableProblem::NoRows => write!(
                f,
                "the file has a header but no data rows; add the measured rows"
            ),
        }
    }
}

impl TableProblem {
    /// Where in the file the problem is: 1-based line and character column (the header
    /// line's first column for a header problem), when one place is at fault.
    pub(crate) fn at(&self) -> Option<(usize, usize)> {
        match self {
            TableProblem::MissingColumn { line, .. } => Some((*line, 1)),
            TableProblem::MissingValue { line, col, .. }
            | TableProblem::NotANumber { line, col, .. }
            | TableProblem::NotFinite { line, col, .. } => Some((*line, *col)),
            _ => None,
        }
    }
}

/// A parsed table: the header and the data rows, each with its line number.
#[derive(Clone, Debug)]
pub struct Table {
    /// Column names as written in the header (trimmed, quotes removed).
    pub(crate) header: Vec<String>,
    /// Canonical column names: lower case, unit suffix removed.
    canonical: Vec<String>,
    /// The units named by each column's suffix, if any.
    column_units: Vec<Option<Units>>,
    /// The separator found on the header line.
    pub(crate) separator: Separator,
    /// The header's 1-based line number.
    pub(crate) header_line: usize,
    /// Data rows: 1-based line number and the fields.
    pub(crate) rows: Vec<Row>,
}

/// One data row.
#[derive(Clone, Debug)]
pub struct Row {
    /// 1-based line number in the file.
    pub line: usize,
    /// The fields, trimmed and unquoted.
    pub fields: Vec<String>,
    /// The 1-based character column each field starts at.
    pub cols: Vec<usize>,
    /// The length of the line in characters (where a missing field would go).
    pub width: usize,
}

impl Row {
    /// The 1-based character column of field `i` (past the end for a missing field).
    pub(crate) fn col(&self, i: usize) -> usize {
        self.cols.get(i).copied().unwrap_or(self.width + 1)
    }
}

/// Splits a header name into its canonical name and the unit its suffix names.
fn canonical_name(name: &str) -> (String, Option<Units>) {
    let lower = name.trim().to_ascii_lowercase();
    // Bracketed units: `x [mm]`, `x (in)`.
    for (open, close) in [('[', ']'), ('(', ')')] {
        if let (Some(o), true) = (lower.rfind(open), lower.ends_with(close)) {
            let unit = lower[o + 1..lower.len() - 1].trim().to_string();
            if let Some(u) = unit_of(&unit) {
                return (lower[..o].trim().to_string(), Some(u));
            }
        }
    }
    for (suffix, u) in [
        ("_mm", Units::Mm),
        ("_inch", Units::Inch),
        ("_in", Units::Inch),
    ] {
        if let Some(stem) = lower.strip_suffix(suffix) {
            if !stem.is_empty() {
                return (stem.to_string(), Some(u));
            }
        }
    }
    (lower, None)
}

fn unit_of(s: &str) -> Option<Units> {
    match s {
        "mm" => Some(Units::Mm),
        "in" | "inch" | "inches" => Some(Units::Inch),
        _ => None,
    }
}

impl Table {
    /// Reads a table from text. Comment lines and blank lines before the header and
    /// between rows are skipped.
    pub fn parse(text: &str) -> Result<Table, TableProblem> {
        let mut lines = text
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.strip_suffix('\r').unwrap_or(l)));
        let (header_at, header_line) = loop {
            match lines.next() {
                None => return Err(TableProblem::Empty),
                Some((_, l)) if is_skippable(l.trim_start_matches('\u{feff}')) => continue,
                Some((n, l)) => break (n, l.trim_start_matches('\u{feff}')),
            }
        };
        let separator = Separator::detect(header_line);
        let reader = separator.reader();
        let header: Vec<String> = split_line(&reader, separator, header_line)
            .into_iter()
            .map(|(f, _)| f)
            .collect();
        let (canonical, column_units): (Vec<_>, Vec<_>) =
            header.iter().map(|h| canonical_name(h)).unzip();
        let rows = lines
            .filter(|(_, l)| !is_skippable(l))
            .map(|(line, l)| {
                let (fields, cols) = split_line(&reader, separator, l).into_iter().unzip();
                Row {
                    line,
                    fields,
                    cols,
                    width: l.chars().count(),
                }
            })
            .collect();
        Ok(Table {
            header,
            canonical,
            column_units,
            separator,
            header_line: header_at,
            rows,
        })
    }

    /// Index of a column by canonical name, checking its unit suffix against `units`.
    /// `Ok(None)` when the column is absent.
    pub(crate) fn find(&self, name: &str, units: Units) -> Result<Option<usize>, TableProblem> {
        let mut found = None;
        for (i, c) in self.canonical.iter().enumerate() {
            if c == name {
                if found.is_some() {
                    return Err(TableProblem::DuplicateColumn {
                        column: name.to_string(),
                    });
                }
                found = Some(i);
            }
        }
        if let Some(i) = found {
            if let Some(u) = self.column_units[i] {
                if u != units {
                    return Err(TableProblem::UnitMismatch {
                        column: self.header[i].clone(),
                        column_units: u,
                        sidecar_units: units,
                    });
                }
            }
        }
        Ok(found)
    }

    /// Index of a required column.
    pub(crate) fn require(&self, name: &str, units: Units) -> Result<usize, TableProblem> {
        self.find(name, units)?
            .ok_or_else(|| TableProblem::MissingColumn {
                column: name.to_string(),
                units,
                found: self.header.clone(),
                line: self.header_line,
            })
    }

    /// The columns of a position and its measurement, `x, y, z, mx, my, mz`, in that
    /// order (the first missing one is the error).
    pub(crate) fn positions(&self, units: Units) -> Result<[usize; 6], TableProblem> {
        let mut cols = [0; 6];
        for (c, name) in cols.iter_mut().zip(["x", "y", "z", "mx", "my", "mz"]) {
            *c = self.require(name, units)?;
        }
        Ok(cols)
    }

    /// A row's position and its measurement, read from the [`positions`](Self::positions)
    /// columns in their order (the first field that is not a number is the error).
    pub(crate) fn position_pair(
        &self,
        row: &Row,
        cols: &[usize; 6],
    ) -> Result<(Vec3, Vec3), TableProblem> {
        let mut v = [0.0; 6];
        for (k, &c) in cols.iter().enumerate() {
            v[k] = self.number(row, c)?;
        }
        Ok((Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5])))
    }

    /// The text of a field, or a missing-value error.
    pub(crate) fn text<'a>(&self, row: &'a Row, col: usize) -> Result<&'a str, TableProblem> {
        match row.fields.get(col) {
            Some(s) if !s.is_empty() => Ok(s),
            _ => Err(TableProblem::MissingValue {
                line: row.line,
                col: row.col(col),
                column: self.header[col].clone(),
            }),
        }
    }

    /// The text of an optional field (`None` when empty or absent).
    pub(crate) fn opt_text<'a>(&self, row: &'a Row, col: Option<usize>) -> Option<&'a str> {
        let s = row.fields.get(col?)?;
        (!s.is_empty()).then_some(s.as_str())
    }

    /// A finite number.
    pub(crate) fn number(&self, row: &Row, col: usize) -> Result<f64, TableProblem> {
        let text = self.text(row, col)?;
        let parsed = text.parse::<f64>().ok().or_else(|| {
            if self.separator.allows_decimal_comma() && text.contains(',') && !text.contains('.') {
                text.replace(',', ".").parse::<f64>().ok()
            } else {
                None
            }
        });
        match parsed {
            None => Err(TableProblem::NotANumber {
                line: row.line,
                col: row.col(col),
                column: self.header[col].clone(),
                text: text.to_string(),
            }),
            Some(v) if !v.is_finite() => Err(TableProblem::NotFinite {
                line: row.line,
                col: row.col(col),
                column: self.header[col].clone(),
                text: text.to_string(),
            }),
            Some(v) => Ok(v),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_and_separators() {
        for (text, sep) in [
            ("// export\n# v2\n\nid,x\nA,1.5\n", Separator::Comma),
            ("id;x\nA;1,5\n", Separator::Semicolon),
            ("id\tx\nA\t1.5\n", Separator::Tab),
            ("id    x\n  A   1.5  \n", Separator::Spaces),
        ] {
            let t = Table::parse(text).unwrap();
            assert_eq!(t.separator, sep, "{text:?}");
            let x = t.require("x", Units::Mm).unwrap();
            assert_eq!(t.number(&t.rows[0], x).unwrap(), 1.5);
        }
    }

    #[test]
    fn line_numbers_count_comments() {
        let t = Table::parse("# c\nid,x\n\nA,1\n# mid\nB,2\n").unwrap();
        assert_eq!(
            t.rows.iter().map(|r| r.line).collect::<Vec<_>>(),
            vec![4, 6]
        );
    }

    #[test]
    fn header_case_and_units() {
        let t = Table::parse(" ID , X_MM ,Y [mm], z_in\n").unwrap();
        assert_eq!(t.require("id", Units::Mm).unwrap(), 0);
        assert_eq!(t.require("x", Units::Mm).unwrap(), 1);
        assert_eq!(t.require("y", Units::Mm).unwrap(), 2);
        let err = t.require("z", Units::Mm).unwrap_err();
        assert!(err.to_string().contains("`z_in`"), "{err}");
        assert!(err.to_string().contains("inch"), "{err}");
    }

    #[test]
    fn nan_and_garbage() {
        let t = Table::parse("x\nnan\nabc\n\"\"\n").unwrap();
        let e = t.number(&t.rows[0], 0).unwrap_err();
        assert_eq!(e.at(), Some((2, 1)));
        assert!(e.to_string().contains("`x`"), "{e}");
        let e = t.number(&t.rows[1], 0).unwrap_err();
        assert_eq!(e.at(), Some((3, 1)));
        assert!(e.to_string().contains("not a number"), "{e}");
        let e = t.number(&t.rows[2], 0).unwrap_err();
        assert_eq!(e.at(), Some((4, 1)));
        assert!(e.to_string().contains("no value"), "{e}");
    }

    #[test]
    fn problems_name_the_column_as_written_at_its_character_column() {
        for (text, col) in [
            ("id,mx_mm\nA, 1.5x\n", 4),
            ("id;mx_mm\nA;1.5x\n", 3),
            ("id\tmx_mm\nA\t1.5x\n", 3),
            ("id   mx_mm\n  A   1.5x\n", 7),
        ] {
            let t = Table::parse(text).unwrap();
            let c = t.require("mx", Units::Mm).unwrap();
            let e = t.number(&t.rows[0], c).unwrap_err();
            assert_eq!(e.at(), Some((2, col)), "{text:?}");
            assert!(e.to_string().starts_with("column `mx_mm`: `1.5x`"), "{e}");
        }
        let t = Table::parse("# c\nid,x_mm\nA\n").unwrap();
        let c = t.require("x", Units::Mm).unwrap();
        assert_eq!(t.number(&t.rows[0], c).unwrap_err().at(), Some((3, 2)));
        let e = t.require("y", Units::Mm).unwrap_err();
        assert_eq!(e.at(), Some((2, 1)));
        assert!(e.to_string().contains("name a column `y` or `y_mm`"), "{e}");
    }

    /// What the reader accepts, as the hand-written reader before it did: quotes after
    /// blanks, doubled quotes, separators inside quotes, text after a closing quote, stray
    /// carriage returns, empty fields (at the separator's column, one past the end last).
    #[test]
    fn fields_and_their_columns() {
        let reader = Separator::Comma.reader();
        let s = |f: &str, c: usize| (f.to_string(), c);
        for (line, want) in [
            ("a, \"b, c\" ,d", vec![s("a", 1), s("b, c", 4), s("d", 12)]),
            (r#""""x""""#, vec![s("\"x\"", 1)]),
            (r#""a"b,c"#, vec![s("ab", 1), s("c", 6)]),
            ("a\rb,c\r", vec![s("a\rb", 1), s("c", 5)]),
            (" ,,x,", vec![s("", 2), s("", 3), s("x", 4), s("", 6)]),
            ("é, ü ,ö", vec![s("é", 1), s("ü", 4), s("ö", 7)]),
        ] {
            assert_eq!(
                split_line(&reader, Separator::Comma, line),
                want,
                "{line:?}"
            );
        }
        assert_eq!(
            split_line(
                &Separator::Spaces.reader(),
                Separator::Spaces,
                " \"A\"\t 1,5  x\"y"
            ),
            vec![s("A", 2), s("1,5", 7), s("x\"y", 12)]
        );
    }

    #[test]
    fn quoted_fields() {
        assert_eq!(
            split_line(
                &Separator::Comma.reader(),
                Separator::Comma,
                r#""a,b", "c""d" ,e"#
            ),
            vec![
                ("a,b".to_string(), 1),
                ("c\"d".to_string(), 8),
                ("e".to_string(), 16)
            ]
        );
    }
}
