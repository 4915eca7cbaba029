//! The stamp: the comment line a corrected program carries, naming the tool version, the
//! program's sha256 and the measurements' sha256; where it goes and how it reads back.

use super::VERSION;
use crate::dialect::{CommentStyle, Dialect};
use crate::sidecar::InputFile;
use crate::syntax::LineIndex;

/// Finds an existing holecomp stamp: its 1-based line.
pub fn find_stamp(src: &[u8]) -> Option<usize> {
    find_stamp_line(src).map(|(line, _)| line)
}

/// The byte range of a stamp line without its line end, for replacing it.
pub(super) fn stamp_range(src: &[u8]) -> Option<std::ops::Range<usize>> {
    let (_, r) = find_stamp_line(src)?;
    let mut end = r.end;
    while end > r.start && matches!(src[end - 1], b'\n' | b'\r') {
        end -= 1;
    }
    Some(r.start..end)
}

/// The first line that holds both `holecomp ` and `program-sha256=`: its 1-based line
/// and its bytes with the line end. Lines end at LF, CR-LF or a lone CR, as in
/// [`LineIndex`]. Found with a substring search; lines are counted only up to the stamp.
fn find_stamp_line(src: &[u8]) -> Option<(usize, std::ops::Range<usize>)> {
    let is_end = |i: usize| src[i] == b'\n' || (src[i] == b'\r' && src.get(i + 1) != Some(&b'\n'));
    for at in memchr::memmem::find_iter(src, b"program-sha256=") {
        // A lone CR or an LF before `at` ends the line before (a CR right before `at`
        // cannot be part of a CR-LF).
        let start = memchr::memrchr2(b'\n', b'\r', &src[..at]).map_or(0, |i| i + 1);
        let end = match memchr::memchr2(b'\n', b'\r', &src[at..]) {
            Some(i) if src[at + i] == b'\r' && src.get(at + i + 1) == Some(&b'\n') => at + i + 2,
            Some(i) => at + i + 1,
            None => src.len(),
        };
        if memchr::memmem::find(&src[start..end], b"holecomp ").is_some() {
            let line = 1 + memchr::memchr2_iter(b'\n', b'\r', &src[..start])
                .filter(|&i| is_end(i))
                .count();
            return Some((line, start..end));
        }
    }
    None
}

/// Hex digits of a measurement file's fingerprint in the stamp: enough to say which
/// file changed (the full `measurements-sha256` is the integrity check).
pub const FINGERPRINT_DIGITS: usize = 12;

/// What a stamp records: the tool version, the program's sha256, the measurements'
/// sha256 (the TOML and every file it reads) and a short fingerprint of each of those
/// files by role, so `verify` can name the file that changed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Stamp {
    /// 1-based line of the stamp in the program that carries it (0 when not read).
    pub line: usize,
    /// The version of holecomp that wrote it.
    pub version: String,
    /// sha256 of the original program.
    pub program_sha256: String,
    /// [`crate::sidecar::measurements_sha256`] of the measurements.
    pub measurements_sha256: String,
    /// (role, first [`FINGERPRINT_DIGITS`] hex digits of its sha256) per measurement file.
    pub files: Vec<(String, String)>,
}

impl Stamp {
    /// The stamp of a correction of a program with `program_sha256` by these inputs.
    pub(crate) fn new(program_sha256: &str, inputs: &[InputFile]) -> Stamp {
        Stamp {
            line: 0,
            version: VERSION.to_string(),
            program_sha256: program_sha256.to_string(),
            measurements_sha256: crate::sidecar::measurements_sha256(inputs),
            files: inputs
                .iter()
                .map(|f| {
                    (
                        f.role.clone(),
                        f.sha256.chars().take(FINGERPRINT_DIGITS).collect(),
                    )
                })
                .collect(),
        }
    }

    /// The stamp's text, without comment delimiters.
    pub(crate) fn text(&self) -> String {
        let mut t = format!(
            "holecomp {} program-sha256={} measurements-sha256={}",
            self.version, self.program_sha256, self.measurements_sha256
        );
        for (role, fp) in &self.files {
            t.push_str(&format!(" {role}={fp}"));
        }
        t
    }

    /// Reads the stamp of a program, if it has one. `Err` when a stamp line is there
    /// but cannot be read (written by hand, or cut short): the message says what is wrong.
    pub fn read(src: &[u8]) -> Option<Result<Stamp, String>> {
        let (line, range) = find_stamp_line(src)?;
        let text = String::from_utf8_lossy(&src[range]);
        let bad = |what: &str| Err(format!("line {line}: the holecomp stamp {what}"));
        let Some(at) = text.find("holecomp ") else {
            return Some(bad("has no `holecomp VERSION`"));
        };
        let mut words = text[at + "holecomp ".len()..]
            .split(|c: char| c.is_whitespace() || c == ')')
            .filter(|w| !w.is_empty());
        let version = words.next().unwrap_or_default().to_string();
        let (mut program, mut measurements, mut files) = (None, None, Vec::new());
        for w in words {
            match w.split_once('=') {
                Some(("program-sha256", v)) => program = Some(v.to_string()),
                Some(("measurements-sha256", v)) => measurements = Some(v.to_string()),
                Some((role, v)) => files.push((role.to_string(), v.to_string())),
                None => {}
            }
        }
        let hex64 = |v: &Option<String>| {
            v.as_ref()
                .is_some_and(|v| v.len() == 64 && v.bytes().all(|b| b.is_ascii_hexdigit()))
        };
        if !hex64(&program) {
            return Some(bad("has no 64-digit program-sha256"));
        }
        if !hex64(&measurements) {
            return Some(bad(
                "has no 64-digit measurements-sha256 (a stamp of an older holecomp, or edited)",
            ));
        }
        Some(Ok(Stamp {
            line,
            version,
            program_sha256: program.unwrap_or_default(),
            measurements_sha256: measurements.unwrap_or_default(),
            files,
        }))
    }
}

/// Where the stamp goes: after the program start line (`%`, and a Fanuc `O` number or a
/// Sinumerik `;$PATH` line right after it), else at the top.
pub fn stamp_offset(src: &[u8]) -> usize {
    // Only the first two lines are looked at: index the first three, not the file.
    let idx = LineIndex::new(&src[..lines_end(src, 3)]);
    let line_end = |n: usize| -> Option<usize> {
        let r = idx.line_range(src, n);
        if r.start >= src.len() {
            return None;
        }
        let mut e = r.end;
        if src.get(e) == Some(&b'\r') {
            e += 1;
        }
        if src.get(e) == Some(&b'\n') {
            e += 1;
        }
        Some(e)
    };
    let text = |n: usize| -> Vec<u8> {
        let r = idx.line_range(src, n);
        src[r]
            .iter()
            .copied()
            .skip_while(|b| *b == b' ' || *b == b'\t')
            .collect()
    };
    let first = text(1);
    if !first.starts_with(b"%") {
        return 0;
    }
    let mut at = line_end(1).unwrap_or(src.len());
    let second = text(2);
    if at < src.len()
        && (second
            .first()
            .is_some_and(|b| *b == b'O' || *b == b'o' || *b == b':')
            || second.starts_with(b";$PATH"))
    {
        at = line_end(2).unwrap_or(src.len());
    }
    at
}

/// The end of the first `n` lines of `src` (after the line end of the `n`th; the end of
/// `src` when it has fewer), with [`LineIndex`]'s line ends.
fn lines_end(src: &[u8], n: usize) -> usize {
    let mut left = n;
    let mut i = 0;
    while i < src.len() {
        let end = match src[i] {
            b'\n' => true,
            b'\r' => src.get(i + 1) != Some(&b'\n'),
            _ => false,
        };
        i += 1;
        if end {
            left -= 1;
            if left == 0 {
                return i;
            }
        }
    }
    src.len()
}

/// The stamp line, in the dialect's comment syntax, with the file's line end.
pub fn stamp_line(d: &Dialect, stamp: &Stamp, newline: &str) -> String {
    let text = stamp.text();
    let c = match d.comment {
        CommentStyle::Parens => format!("({text})"),
        CommentStyle::Semicolon => format!("; {text}"),
    };
    format!("{c}{newline}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::correct::sha256;

    #[test]
    fn a_stamp_reads_back_as_written_in_either_comment_style() {
        let inputs = vec![
            InputFile {
                role: "sidecar".into(),
                path: "p.holecomp.toml".into(),
                sha256: sha256(b"toml"),
            },
            InputFile {
                role: "axis.csv".into(),
                path: "t.csv".into(),
                sha256: sha256(b"csv"),
            },
        ];
        let s = Stamp::new(&sha256(b"program"), &inputs);
        assert_eq!(
            s.files[1],
            ("axis.csv".to_string(), sha256(b"csv")[..12].to_string())
        );
        for d in [Dialect::builtin("fanuc"), Dialect::builtin("sinumerik")] {
            let d = d.unwrap();
            let text = format!("%\n{}G81 X1.\n", stamp_line(&d, &s, "\n"));
            let back = Stamp::read(text.as_bytes()).unwrap().unwrap();
            assert_eq!(
                back,
                Stamp {
                    line: 2,
                    ..s.clone()
                }
            );
        }
        assert!(Stamp::read(b"G81 X1.\n").is_none());
        let cut = format!("(holecomp 0.1.0 program-sha256={})\n", sha256(b"p"));
        assert!(Stamp::read(cut.as_bytes())
            .unwrap()
            .unwrap_err()
            .contains("measurements-sha256"));
    }

    /// The line-by-line search the substring search replaced, as the reference.
    fn reference(src: &[u8]) -> Option<(usize, &[u8])> {
        let mut line = 1;
        let mut start = 0;
        for (i, &b) in src.iter().enumerate() {
            let end_of_line = b == b'\n' || (b == b'\r' && src.get(i + 1) != Some(&b'\n'));
            if end_of_line || i + 1 == src.len() {
                let l = &src[start..=i];
                if l.windows(9).any(|w| w == b"holecomp ")
                    && l.windows(15).any(|w| w == b"program-sha256=")
                {
                    return Some((line, l));
                }
                line += 1;
                start = i + 1;
            }
        }
        None
    }

    #[test]
    fn the_stamp_is_found_on_the_same_line_for_every_line_end() {
        let stamp = "(holecomp 0.1.0 program-sha256=ab)";
        let pieces = [
            "%",
            "O1",
            "G81 X1.",
            "(program-sha256= alone)",
            "(holecomp alone)",
            stamp,
            "",
        ];
        for nl in ["\n", "\r\n", "\r", "\r\r\n", "\n\r"] {
            for k in 0..pieces.len() {
                for last in [true, false] {
                    let mut t: Vec<&str> = pieces.to_vec();
                    t.rotate_left(k);
                    let mut text = t.join(nl);
                    if last {
                        text.push_str(nl);
                    }
                    let src = text.as_bytes();
                    let want = reference(src);
                    let got = find_stamp_line(src).map(|(l, r)| (l, &src[r]));
                    assert_eq!(got, want, "{text:?}");
                    assert_eq!(find_stamp(src), want.map(|w| w.0));
                    if let (Some(r), Some((line, _))) = (stamp_range(src), want) {
                        assert_eq!(r, LineIndex::new(src).line_range(src, line), "{text:?}");
                    }
                }
            }
        }
        assert_eq!(find_stamp(b""), None);
        assert_eq!(find_stamp(stamp.as_bytes()), Some(1));
    }

    /// The offsets worked out by hand: after `%` and a Fanuc `O` number, a `:` program
    /// number or a Sinumerik `;$PATH` line right after it (leading blanks allowed, any
    /// line end), else after `%` alone, else at the top.
    #[test]
    fn the_stamp_goes_after_the_program_start() {
        for (text, want) in [
            ("%\nO1000\nG0 X1.\n", 8),
            ("%\r\nO1\r\nX1.\r\n", 7),
            ("%\rO1\rX1.", 5),
            ("%", 1),
            ("%\n", 2),
            ("%\n;$PATH=/x\nG0\n", 12),
            ("%\nG0 X1.\nO2\n", 2),
            ("G0\n", 0),
            ("", 0),
            ("  %\n  o2\n", 9),
            ("%\r\n:12", 6),
            ("(x)\n%\nO1\n", 0),
        ] {
            assert_eq!(stamp_offset(text.as_bytes()), want, "{text:?}");
        }
    }
}
