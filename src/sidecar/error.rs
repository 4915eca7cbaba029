//! Errors of the sidecar loader: each one's `Display` is the whole message a user reads.

use super::table::TableProblem;

/// Why a sidecar could not be loaded. `Display` names the file and the field (with its
/// line) or the CSV line and column, and says what to do.
#[derive(Debug, thiserror::Error)]
pub enum SidecarError {
    /// The sidecar file cannot be read.
    #[error("cannot read sidecar `{path}`: {source}; check the path or pass --sidecar")]
    Io {
        /// The sidecar path as given.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The TOML does not parse.
    #[error("{file}{}: invalid TOML: {message}; fix the syntax", line_suffix(*.line))]
    Syntax {
        /// The sidecar path.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The parser's description.
        message: String,
    },
    /// A field the sidecar does not know.
    #[error(
        "{file}{}: unknown field `{field}` in {table}; the known fields are {}; fix the spelling or remove it",
        line_suffix(*.line), list(known)
    )]
    UnknownField {
        /// The sidecar path.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The field as written (dotted with its table).
        field: String,
        /// `the top level` or `[table]`.
        table: String,
        /// The fields allowed there.
        known: Vec<&'static str>,
    },
    /// A required field or table is absent.
    #[error("{file}: {what} is missing; {advice}")]
    Missing {
        /// The sidecar path.
        file: String,
        /// What is missing, e.g. "field `gravity.supports`".
        what: String,
        /// What to write.
        advice: String,
    },
    /// A field has a value of the wrong type.
    #[error(
        "{file}{}: field `{field}` has the wrong type: expected {expected}, found {found}; write {expected}",
        line_suffix(*.line)
    )]
    WrongType {
        /// The sidecar path.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The dotted field name.
        field: String,
        /// What was expected.
        expected: String,
        /// What was found.
        found: String,
    },
    /// A field's value (or a combination of fields) cannot be used.
    #[error("{file}{}: {}{problem}", line_suffix(*.line), field_prefix(field))]
    Invalid {
        /// The sidecar path.
        file: String,
        /// 1-based line, when known.
        line: Option<usize>,
        /// The dotted field name, when one field is at fault.
        field: Option<String>,
        /// What is wrong and what to do.
        problem: String,
    },
    /// A CSV file named by the sidecar does not exist or cannot be read.
    #[error(
        "{file}: {field} = \"{written}\": cannot read `{shown}`: {reason}; the path is relative to the sidecar, correct it or create the file"
    )]
    CsvUnreadable {
        /// The sidecar path.
        file: String,
        /// The dotted field naming the CSV.
        field: String,
        /// The path as written in the sidecar.
        written: String,
        /// The path as resolved against the sidecar.
        shown: String,
        /// Why it cannot be read.
        reason: String,
    },
    /// A CSV file is malformed.
    #[error("{csv}: {problem}")]
    Table {
        /// The CSV path (resolved against the sidecar as the user gave it).
        csv: String,
        /// What is wrong.
        problem: TableProblem,
    },
    /// A CSV row or set of rows cannot be used (duplicate id, unknown role, corners...).
    #[error("{csv}{}: {problem}", line_suffix(*.line))]
    Rows {
        /// The CSV path.
        csv: String,
        /// 1-based line, when one row is at fault.
        line: Option<usize>,
        /// What is wrong and what to do.
        problem: String,
    },
}

fn line_suffix(line: Option<usize>) -> String {
    line.map(|l| format!(":{l}")).unwrap_or_default()
}

fn field_prefix(field: &Option<String>) -> String {
    field
        .as_ref()
        .map(|f| format!("field `{f}`: "))
        .unwrap_or_default()
}

fn list(known: &[&str]) -> String {
    known
        .iter()
        .map(|k| format!("`{k}`"))
        .collect::<Vec<_>>()
        .join(", ")
}
