//! Dialects as data: what each controller means by its words.
//!
//! The three shipped dialects live in `grammars/*.toml` and are compiled in; a user's own
//! dialect file has the same shape and is validated with errors naming the field.

use crate::syntax::LexOptions;
use crate::units::Units;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::Path;

/// A G or M code as a number times ten (`G51.1` is 511, `G81` is 810).
pub type Code = u32;

/// Turns `"G81"`, `"g51.1"` or `"M30"` into its letter and [`Code`].
pub(crate) fn parse_code(s: &str) -> Option<(u8, Code)> {
    let b = s.as_bytes();
    if b.len() < 2 || !b[0].is_ascii_alphabetic() {
        return None;
    }
    let v: f64 = s[1..].parse().ok()?;
    if v > 10000.0 {
        return None;
    }
    Some((b[0].to_ascii_uppercase(), code_of(v)?))
}

/// The [`Code`] of a word value (`81.0` → 810, `84.2` → 842): exactly the number
/// written, so `80.96`, `-1` or `81.05` are no code at all (None), never rounded to one.
pub(crate) fn code_of(v: f64) -> Option<Code> {
    let t = v * 10.0;
    let r = t.round();
    if v.is_sign_negative() || !(0.0..=1.0e6).contains(&r) || (t - r).abs() > 1e-6 {
        return None;
    }
    Some(r as Code)
}

/// Writes a code back as text (`810` → `"81"`, `511` → `"51.1"`).
pub(crate) fn code_name(letter: u8, c: Code) -> String {
    CodeName(letter, c).to_string()
}

/// A G or M code as written (`G81`, `G84.2`), formatted only when shown: the interpreter
/// names the cycle of every block in its messages, and most blocks have none.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct CodeName(pub u8, pub Code);

impl std::fmt::Display for CodeName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let CodeName(letter, c) = *self;
        if c.is_multiple_of(10) {
            write!(f, "{}{}", letter as char, c / 10)
        } else {
            write!(f, "{}{}.{}", letter as char, c / 10, c % 10)
        }
    }
}

/// How the dialect writes a comment (used for the stamp).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CommentStyle {
    /// `(text)`
    Parens,
    /// `; text`
    Semicolon,
}

/// What a coordinate without a decimal point means.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IntegerCoordinates {
    /// Whole units (`X25` is 25 mm): "units" or "whole-units".
    #[serde(alias = "whole-units")]
    Units,
    /// Least increments of the control (`X25000` is 25 mm at 0.001 mm): the control's
    /// decimal-point mode, stated by the dialect file with its increment.
    LeastIncrement,
    /// Cannot be told from least increments: refused.
    Refuse,
}

/// Where an incremental R is measured from in a canned cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IncrementalR {
    /// The Z at the start of the cycle series (Fanuc's initial level).
    InitialLevel,
    /// The Z at the start of each block (LinuxCNC's rs274ngc).
    BlockStart,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LexerFile {
    paren_comments: bool,
    semicolon_comments: bool,
    spaces_in_words: bool,
    assign_words: bool,
    o_words: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NumbersFile {
    integer_coordinates: IntegerCoordinates,
    /// The least increment in mm and inch (`least-increment` only; IS-B: 0.001, 0.0001).
    #[serde(default)]
    least_increment_mm: Option<f64>,
    #[serde(default)]
    least_increment_inch: Option<f64>,
    resolution_mm: usize,
    resolution_inch: usize,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ProgramFile {
    initial_units: Units,
    end_codes: Vec<String>,
    inch: Vec<String>,
    mm: Vec<String>,
    absolute: Vec<String>,
    incremental: Vec<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CyclesFile {
    codes: Vec<String>,
    cancel: Vec<String>,
    repeat_word: String,
    incremental_r_from: IncrementalR,
    keep_data_across_codes: bool,
    return_initial: String,
    return_r: String,
    #[serde(default)]
    calls: BTreeMap<String, Vec<String>>,
    /// Letters that may stand on a block that runs a canned cycle (the repeat word is
    /// added); any other letter there is an error.
    #[serde(default)]
    cycle_words: Option<String>,
    /// What a Z and R stored in one distance mode mean after a G90/G91 switch.
    #[serde(default)]
    stored_values_on_mode_switch: ModeSwitch,
    /// `G33.1` is a rigid tap along Z (LinuxCNC).
    #[serde(default)]
    rigid_tap_g33_1: bool,
}

/// What the stored Z and R of a modal cycle mean after a G90/G91 switch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum ModeSwitch {
    /// Controls differ: refuse, asking for Z and R in the block.
    #[default]
    Refuse,
    /// The stored numbers are read in the new mode (rs274, LinuxCNC).
    Reinterpret,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GroupsFile {
    motion: Vec<String>,
    plane: Vec<String>,
    ignored: Vec<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RefuseFile {
    #[serde(default)]
    g: BTreeMap<String, String>,
    #[serde(default)]
    m: BTreeMap<String, String>,
    #[serde(default)]
    idents: BTreeMap<String, String>,
    /// `G10 L..` numbers that do not touch work offsets (LinuxCNC `L1`, a tool table
    /// entry): harmless although G10 is refused.
    #[serde(default)]
    g10_harmless_l: Vec<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DialectFile {
    name: String,
    description: String,
    extensions: Vec<String>,
    comment: CommentStyle,
    letters: String,
    /// Rotary (A/B/C) and parallel (U/V/W) axis letters this control's programs may carry
    /// without moving the hole (e.g. a clamped rotary table that never turns while
    /// drilling); every other such word is refused.
    #[serde(default)]
    harmless_axes: String,
    lexer: LexerFile,
    numbers: NumbersFile,
    program: ProgramFile,
    cycles: CyclesFile,
    modal_groups: GroupsFile,
    #[serde(default)]
    refuse: RefuseFile,
}

/// A drilling-cycle call (Sinumerik `CYCLE81(...)`) and its parameter names.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CycleCall {
    /// `CYCLE81`.
    pub name: String,
    /// Parameter names in order (`RTP`, `RFP`, `SDIS`, `DP`, `DPR`, ...).
    pub params: Vec<String>,
}

impl CycleCall {
    /// Position of parameter `name` in the argument list.
    pub(crate) fn index_of(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p == name)
    }
}

/// A controller dialect, compiled from its TOML description.
#[derive(Clone, Debug)]
pub struct Dialect {
    /// Short name (`fanuc`).
    pub name: String,
    /// One line for people.
    pub(crate) description: String,
    /// File extensions (lower case, no dot) that select it by default.
    pub extensions: Vec<String>,
    /// Comment syntax for inserted comments.
    pub(crate) comment: CommentStyle,
    /// Address letters (upper case); `letters[b]` is true for a known address.
    pub(crate) letters: [bool; 256],
    /// Lexer choices.
    pub lex: LexOptions,
    /// Meaning of a coordinate without a decimal point.
    pub(crate) integer_coordinates: IntegerCoordinates,
    /// What one least increment is in mm and in inch (`IntegerCoordinates::LeastIncrement`).
    pub(crate) least_increment: (f64, f64),
    /// Units at program start.
    pub initial_units: Units,
    /// Decimals of the controller's resolution in mm and inch.
    pub(crate) resolution: (usize, usize),
    /// M codes that end the program.
    pub(crate) end_codes: Vec<Code>,
    /// G codes selecting inch.
    pub(crate) inch: Vec<Code>,
    /// G codes selecting mm.
    pub(crate) mm: Vec<Code>,
    /// G codes selecting absolute distance mode.
    pub(crate) absolute: Vec<Code>,
    /// G codes selecting incremental distance mode.
    pub(crate) incremental: Vec<Code>,
    /// Canned-cycle G codes.
    pub(crate) cycles: Vec<Code>,
    /// G codes cancelling a canned cycle.
    pub(crate) cycle_cancel: Vec<Code>,
    /// Letter of the repeat count (`K`, `L`), if any.
    pub repeat_word: Option<u8>,
    /// Origin of an incremental R.
    pub(crate) incremental_r: IncrementalR,
    /// Whether Z and R survive a change of cycle code.
    pub(crate) keep_data_across_codes: bool,
    /// G code: return to the initial level.
    pub(crate) return_initial: Option<Code>,
    /// G code: return to the R plane.
    pub(crate) return_r: Option<Code>,
    /// Drilling-cycle calls by name.
    pub calls: Vec<CycleCall>,
    /// G0, G1, G2, G3 codes as this dialect writes them.
    pub(crate) motion: Vec<Code>,
    /// G17, G18, G19.
    pub(crate) plane: Vec<Code>,
    /// G codes that do not affect hole positions.
    pub(crate) ignored: Vec<Code>,
    /// Refused G codes and why.
    pub(crate) refuse_g: BTreeMap<Code, String>,
    /// Refused M codes and why.
    pub(crate) refuse_m: BTreeMap<Code, String>,
    /// Refused identifiers (upper case) and why.
    pub(crate) refuse_idents: BTreeMap<String, String>,
    /// `cycle_words`: letters allowed on a block that runs a canned cycle.
    pub(crate) cycle_words: [bool; 256],
    /// Stored cycle Z/R after a G90/G91 switch.
    pub(crate) mode_switch: ModeSwitch,
    /// Harmless `G10 L..` numbers.
    pub(crate) g10_harmless_l: Vec<u32>,
    /// Rotary/parallel axis letters declared harmless.
    pub(crate) harmless_axes: [bool; 256],
    /// Refuse a program that drills more holes than this (`--max-holes`).
    pub max_holes: usize,
    /// `G33.1` is a rigid tap along Z.
    pub(crate) rigid_tap: bool,
    /// Units the user stated for a program without a units word (`--units`); the
    /// program's own G20/G21 still rules from where it stands.
    pub units_stated: bool,
}

/// The default `--max-holes`.
pub const MAX_HOLES: usize = 10_000_000;

/// A dialect file that does not describe a usable dialect.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum DialectError {
    /// The file could not be read.
    #[error("cannot read dialect file {path}: {source}")]
    Read {
        /// The file.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// The TOML is malformed or a field is wrong.
    #[error("dialect file {path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong, naming the field.
        message: String,
    },
    /// An unknown dialect name.
    #[error(
        "unknown dialect `{0}`: use fanuc, haas, linuxcnc, sinumerik, heidenhain, or the path of a dialect file"
    )]
    Unknown(String),
}

/// A dialect file's TOML error as one message at `file:line:col` (the parser's own
/// multi-line rendering with its source excerpt does not fit a one-line error).
fn toml_error(e: &toml::de::Error, text: &str, path: &str) -> DialectError {
    let message = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
    let at = e.span().map(|s| {
        let start = s.start.min(text.len());
        let line = text[..start].matches('\n').count() + 1;
        let from = text[..start].rfind('\n').map_or(0, |i| i + 1);
        let col = text.get(from..start).map_or(0, |t| t.chars().count()) + 1;
        format!(":{line}:{col}")
    });
    DialectError::Invalid {
        path: format!("{path}{}", at.unwrap_or_default()),
        message: format!("{message}; see grammars/README.md for the fields"),
    }
}

/// A dialect file's field at fault.
fn invalid_field(path: &str, message: String) -> DialectError {
    DialectError::Invalid {
        path: path.to_string(),
        message,
    }
}

/// The codes of `field`, each a `letter` code (`G81`).
fn list_codes(
    path: &str,
    field: &str,
    letter: u8,
    list: &[String],
) -> Result<Vec<Code>, DialectError> {
    list.iter()
        .map(|s| match parse_code(s) {
            Some((l, c)) if l == letter => Ok(c),
            _ => Err(invalid_field(
                path,
                format!(
                    "`{field}`: `{s}` is not a {} code; write it like `{}81`",
                    letter as char, letter as char
                ),
            )),
        })
        .collect()
}

/// `letters`: the address letters (and `@`, `^`) of the dialect.
fn address_letters(path: &str, text: &str) -> Result<[bool; 256], DialectError> {
    let mut letters = [false; 256];
    for b in text.bytes() {
        if !(b.is_ascii_alphabetic() || b == b'@' || b == b'^') {
            return Err(invalid_field(
                path,
                format!("`letters`: `{}` is not an address letter", b as char),
            ));
        }
        letters[b.to_ascii_uppercase() as usize] = true;
    }
    Ok(letters)
}

/// A set of letters of `field`.
fn letter_set(path: &str, field: &str, text: &str) -> Result<[bool; 256], DialectError> {
    let mut set = [false; 256];
    for b in text.bytes() {
        if !b.is_ascii_alphabetic() {
            return Err(invalid_field(
                path,
                format!("`{field}`: `{}` is not an address letter", b as char),
            ));
        }
        set[b.to_ascii_uppercase() as usize] = true;
    }
    Ok(set)
}

/// `cycles.calls`: each drilling-cycle call with its parameter list, which must name the
/// parameters the hole position is computed from.
fn cycle_calls(
    path: &str,
    calls: &BTreeMap<String, Vec<String>>,
) -> Result<Vec<CycleCall>, DialectError> {
    let calls = calls
        .iter()
        .map(|(name, params)| CycleCall {
            name: name.to_ascii_uppercase(),
            params: params.iter().map(|p| p.to_ascii_uppercase()).collect(),
        })
        .collect::<Vec<_>>();
    for c in &calls {
        for needed in ["RTP", "RFP", "SDIS", "DP", "DPR"] {
            if c.index_of(needed).is_none() {
                return Err(invalid_field(
                    path,
                    format!(
                        "`cycles.calls.{}`: the parameter list needs {needed}",
                        c.name
                    ),
                ));
            }
        }
    }
    Ok(calls)
}

const FANUC: &str = include_str!("../../grammars/fanuc.toml");
const LINUXCNC: &str = include_str!("../../grammars/linuxcnc.toml");
const SINUMERIK: &str = include_str!("../../grammars/sinumerik.toml");
const HAAS: &str = include_str!("../../grammars/haas.toml");

impl Dialect {
    /// A shipped dialect by name.
    pub fn builtin(name: &str) -> Option<Dialect> {
        let text = match name {
            "fanuc" => FANUC,
            "linuxcnc" => LINUXCNC,
            "sinumerik" => SINUMERIK,
            "haas" => HAAS,
            "heidenhain" => return Some(crate::heidenhain::dialect()),
            _ => return None,
        };
        Some(
            Dialect::from_toml(text, &format!("grammars/{name}.toml"))
                .expect("shipped dialects are valid"),
        )
    }

    /// All shipped dialects.
    pub fn builtins() -> Vec<Dialect> {
        ["fanuc", "linuxcnc", "sinumerik", "haas"]
            .iter()
            .filter_map(|n| Dialect::builtin(n))
            .collect()
    }

    /// The default dialect for a program path: by extension, Fanuc for anything else.
    pub fn for_path(path: &Path) -> Dialect {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(|e| e.to_ascii_lowercase())
            .unwrap_or_default();
        if crate::heidenhain::grammar::Grammar::get()
            .extensions
            .contains(&ext)
        {
            return crate::heidenhain::dialect();
        }
        for name in ["linuxcnc", "sinumerik"] {
            let d = Dialect::builtin(name).expect("shipped");
            if d.extensions.contains(&ext) {
                return d;
            }
        }
        Dialect::builtin("fanuc").expect("shipped")
    }

    /// Compiles a dialect from TOML text; `path` names it in errors.
    pub fn from_toml(text: &str, path: &str) -> Result<Dialect, DialectError> {
        let invalid = |message: String| DialectError::Invalid {
            path: path.to_string(),
            message,
        };
        let f: DialectFile = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        let codes =
            |field: &str, letter: u8, list: &[String]| list_codes(path, field, letter, list);
        let one = |field: &str, s: &str| -> Result<Option<Code>, DialectError> {
            if s.is_empty() {
                Ok(None)
            } else {
                Ok(Some(codes(field, b'G', &[s.to_string()])?[0]))
            }
        };
        let letters = address_letters(path, &f.letters)?;
        if f.extensions.is_empty() {
            return Err(invalid(
                "`extensions`: give at least one file extension".into(),
            ));
        }
        if f.numbers.resolution_mm > 6 || f.numbers.resolution_inch > 6 {
            return Err(invalid(
                "`numbers.resolution_mm`/`resolution_inch`: at most 6 decimals".into(),
            ));
        }
        let repeat_word = match f.cycles.repeat_word.as_bytes() {
            [] => None,
            [b] if b.is_ascii_alphabetic() => Some(b.to_ascii_uppercase()),
            _ => {
                return Err(invalid(format!(
                    "`cycles.repeat_word`: `{}` is not one letter",
                    f.cycles.repeat_word
                )))
            }
        };
        let cycles = codes("cycles.codes", b'G', &f.cycles.codes)?;
        let letter_set = |field: &str, text: &str| letter_set(path, field, text);
        let mut cycle_words = letter_set(
            "cycles.cycle_words",
            f.cycles
                .cycle_words
                .as_deref()
                .unwrap_or("DFGHIJMNOPQRSTXYZ"),
        )?;
        if let Some(r) = repeat_word {
            cycle_words[r as usize] = true;
        }
        let harmless_axes = letter_set("harmless_axes", &f.harmless_axes)?;
        let motion = codes("modal_groups.motion", b'G', &f.modal_groups.motion)?;
        if motion.len() != 4 {
            return Err(invalid(
                "`modal_groups.motion`: list G0, G1, G2 and G3 in that order".into(),
            ));
        }
        if let Some(c) = cycles.iter().find(|c| motion.contains(c)) {
            return Err(invalid(format!(
                "`cycles.codes`: {} is also a motion code",
                code_name(b'G', *c)
            )));
        }
        let mut refuse_g = BTreeMap::new();
        for (k, v) in &f.refuse.g {
            refuse_g.insert(
                codes("refuse.g", b'G', std::slice::from_ref(k))?[0],
                v.clone(),
            );
        }
        let mut refuse_m = BTreeMap::new();
        for (k, v) in &f.refuse.m {
            refuse_m.insert(
                codes("refuse.m", b'M', std::slice::from_ref(k))?[0],
                v.clone(),
            );
        }
        let calls = cycle_calls(path, &f.cycles.calls)?;
        Ok(Dialect {
            name: f.name,
            description: f.description,
            extensions: f
                .extensions
                .iter()
                .map(|e| e.trim_start_matches('.').to_ascii_lowercase())
                .collect(),
            comment: f.comment,
            letters,
            lex: LexOptions {
                paren_comments: f.lexer.paren_comments,
                semicolon_comments: f.lexer.semicolon_comments,
                spaces_in_words: f.lexer.spaces_in_words,
                assign_words: f.lexer.assign_words,
                o_words: f.lexer.o_words,
            },
            integer_coordinates: f.numbers.integer_coordinates,
            least_increment: {
                let inc = (
                    f.numbers.least_increment_mm.unwrap_or(0.001),
                    f.numbers.least_increment_inch.unwrap_or(0.0001),
                );
                if !(inc.0 > 0.0 && inc.0 <= 1.0 && inc.1 > 0.0 && inc.1 <= 1.0) {
                    return Err(invalid(
                        "`numbers.least_increment_mm`/`least_increment_inch`: a length between 0 and 1".into(),
                    ));
                }
                inc
            },
            initial_units: f.program.initial_units,
            resolution: (f.numbers.resolution_mm, f.numbers.resolution_inch),
            end_codes: codes("program.end_codes", b'M', &f.program.end_codes)?,
            inch: codes("program.inch", b'G', &f.program.inch)?,
            mm: codes("program.mm", b'G', &f.program.mm)?,
            absolute: codes("program.absolute", b'G', &f.program.absolute)?,
            incremental: codes("program.incremental", b'G', &f.program.incremental)?,
            cycles,
            cycle_cancel: codes("cycles.cancel", b'G', &f.cycles.cancel)?,
            repeat_word,
            incremental_r: f.cycles.incremental_r_from,
            keep_data_across_codes: f.cycles.keep_data_across_codes,
            return_initial: one("cycles.return_initial", &f.cycles.return_initial)?,
            return_r: one("cycles.return_r", &f.cycles.return_r)?,
            calls,
            motion,
            plane: codes("modal_groups.plane", b'G', &f.modal_groups.plane)?,
            ignored: codes("modal_groups.ignored", b'G', &f.modal_groups.ignored)?,
            refuse_g,
            refuse_m,
            refuse_idents: f
                .refuse
                .idents
                .into_iter()
                .map(|(k, v)| (k.to_ascii_uppercase(), v))
                .collect(),
            cycle_words,
            mode_switch: f.cycles.stored_values_on_mode_switch,
            g10_harmless_l: f.refuse.g10_harmless_l,
            harmless_axes,
            max_holes: MAX_HOLES,
            rigid_tap: f.cycles.rigid_tap_g33_1,
            units_stated: false,
        })
    }

    /// Decimals of the controller's resolution in `units`.
    pub fn min_decimals(&self, units: Units) -> usize {
        match units {
            Units::Mm => self.resolution.0,
            Units::Inch => self.resolution.1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_dialects_compile() {
        for d in Dialect::builtins() {
            assert!(!d.extensions.is_empty(), "{}", d.name);
        }
        assert_eq!(Dialect::for_path(Path::new("a.NGC")).name, "linuxcnc");
        assert_eq!(Dialect::for_path(Path::new("a.mpf")).name, "sinumerik");
        assert_eq!(Dialect::for_path(Path::new("a.nc")).name, "fanuc");
        assert_eq!(Dialect::for_path(Path::new("a")).name, "fanuc");
        assert_eq!(Dialect::for_path(Path::new("a.H")).name, "heidenhain");
        assert_eq!(Dialect::for_path(Path::new("a.pnt")).name, "heidenhain");
    }

    #[test]
    fn codes_round_trip() {
        assert_eq!(parse_code("G51.1"), Some((b'G', 511)));
        assert_eq!(code_name(b'G', 511), "G51.1");
        assert_eq!(code_name(b'M', 300), "M30");
    }

    #[test]
    fn bad_dialect_names_the_field() {
        let text = FANUC.replace("repeat_word = \"K\"", "repeat_word = \"KK\"");
        let e = Dialect::from_toml(&text, "mine.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mine.toml") && e.contains("cycles.repeat_word"),
            "{e}"
        );
        let text = FANUC.replace("name = \"fanuc\"", "name = \"fanuc\"\ncolour = 1");
        let e = Dialect::from_toml(&text, "mine.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("colour"), "{e}");
        let text = FANUC.replace("\"G81\", ", "\"X81\", ");
        let e = Dialect::from_toml(&text, "mine.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cycles.codes") && e.contains("X81"), "{e}");
    }
}
