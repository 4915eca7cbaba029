//! The unified diff of a correction, built from the patch list: the changed lines are
//! known, so no general diff algorithm runs (it would be quadratic on a million changes).
//! Lines are what `patch` and `git apply` take them to be (ended by `\n`), written with
//! their own bytes, so the diff applies to LF, CR-LF, CR-only and mixed programs and to
//! programs without a final line end (see ARCHITECTURE.md for why not `similar`).

use crate::io::spill::Spill;
use crate::rewrite::Patch;
use std::io::Write;
use std::ops::Range;

/// Colours for a terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Color {
    /// Plain text.
    Never,
    /// ANSI colours.
    Always,
}

/// Splits `text` after every `\n`; a last piece without one is a line too (the tests'
/// reading of a diff; the writer uses [`lines`]).
#[cfg(test)]
fn split_lines(text: &[u8]) -> Vec<&[u8]> {
    text.split_inclusive(|&b| b == b'\n').collect()
}

/// Appends a diff line: `prefix` then the line's own bytes (its `\r\n` or `\n` kept); a
/// line without a line end gets one and the `\ No newline at end of file` marker, as
/// `diff` writes it. Colours end before the line end.
fn line(buf: &mut Vec<u8>, color: Color, prefix: u8, line: &[u8], code: &str) {
    if line.last() == Some(&b'\n') && (color == Color::Never || code.is_empty()) {
        // Uncoloured and ended: the prefix and the line's bytes as they are.
        buf.push(prefix);
        buf.extend_from_slice(line);
        return;
    }
    let body_end = if line.ends_with(b"\r\n") {
        line.len() - 2
    } else if line.ends_with(b"\n") {
        line.len() - 1
    } else {
        line.len()
    };
    let paint = color == Color::Always && !code.is_empty();
    if paint {
        self::paint(buf, code);
    }
    buf.push(prefix);
    buf.extend_from_slice(&line[..body_end]);
    if paint {
        buf.extend_from_slice(b"\x1b[0m");
    }
    if body_end == line.len() {
        buf.extend_from_slice(b"\n\\ No newline at end of file\n");
    } else {
        buf.extend_from_slice(&line[body_end..]);
    }
}

/// Every line of `text` (split after each `\n`; a last piece without one is a line).
fn lines(buf: &mut Vec<u8>, color: Color, prefix: u8, text: &[u8], code: &str) {
    if one_line(text) {
        line(buf, color, prefix, text, code);
        return;
    }
    for l in text.split_inclusive(|&b| b == b'\n') {
        line(buf, color, prefix, l, code);
    }
}

fn paint(buf: &mut Vec<u8>, code: &str) {
    buf.extend_from_slice(b"\x1b[");
    buf.extend_from_slice(code.as_bytes());
    buf.push(b'm');
}

/// A header line (`---`, `+++`, `@@`), coloured as a whole.
fn header(buf: &mut Vec<u8>, color: Color, t: std::fmt::Arguments<'_>, code: &str) {
    if color == Color::Always {
        paint(buf, code);
    }
    let _ = buf.write_fmt(t);
    if color == Color::Always {
        buf.extend_from_slice(b"\x1b[0m");
    }
    buf.push(b'\n');
}

/// The number of lines of `text` (as [`lines`] writes them).
fn count_lines(text: &[u8]) -> usize {
    if one_line(text) {
        return 1;
    }
    memchr::memchr_iter(b'\n', text).count()
        + usize::from(!text.is_empty() && !text.ends_with(b"\n"))
}

/// Whether `text` holds a `\n` or `\r`: byte by byte for a short one (a patch's number
/// or words: `memchr2`'s set-up costs more there than the bytes), else `memchr2`.
fn has_line_end(text: &[u8]) -> bool {
    if text.len() <= 64 {
        text.iter().any(|&b| b == b'\n' || b == b'\r')
    } else {
        memchr::memchr2(b'\n', b'\r', text).is_some()
    }
}

/// Whether `text` is one line with its line end (the usual changed run): its first `\n`
/// is its last byte.
fn one_line(text: &[u8]) -> bool {
    memchr::memchr(b'\n', text).is_some_and(|i| i + 1 == text.len())
}

/// Renders `old` against the result of `patches` as a unified diff with `context` lines,
/// as bytes: every line as the program has it (CR-LF kept, a missing last line end
/// marked), so `patch -p1` and `git apply` reproduce the new program byte for byte. The
/// changed lines come from the patch list; no general diff algorithm runs.
pub fn unified(
    old: &[u8],
    patches: &[Patch],
    old_name: &str,
    new_name: &str,
    context: usize,
    color: Color,
) -> Vec<u8> {
    let mut out = Vec::new();
    let mut order: Vec<usize> = (0..patches.len()).collect();
    crate::rewrite::sort_mostly_sorted(&mut order, |&i| {
        crate::rewrite::order_key(&patches[i].range, i)
    });
    let mut s = Stream::new(&mut out, old, old_name, new_name, context, color, None);
    for i in order {
        crate::rewrite::Emit::patch(&mut s, patches[i].range.clone(), &patches[i].text);
    }
    // Writing into a Vec cannot fail.
    let _ = s.finish();
    out
}

/// One changed run of old lines, gathered until no later patch joins it (its patches
/// are [`Stream::patches`]).
#[derive(Clone)]
struct Group {
    /// First and last old line (0-based, inclusive) and their bytes.
    lo: usize,
    hi: usize,
    bytes: Range<usize>,
}

/// The hunk being written: its body waits (in a [`Spill`]) for the header's counts.
struct Hunk {
    /// First old line of the hunk (0-based).
    first: usize,
    /// Its first new line number (1-based, before clamping).
    new_start: isize,
    old_count: usize,
    new_count: usize,
    /// The last changed old line so far, and the byte where it ends.
    last_hi: usize,
    last_end: usize,
}

/// The unified diff written as the patches come, in the order the corrected program has
/// them ([`crate::rewrite::Emit`]): lines are found with a forward cursor (no index of
/// the file), a changed run of lines is closed when a patch beyond it comes, and a hunk
/// is written when a change too far from it comes. A hunk's body waits for its header's
/// counts in a buffer that spills into `scratch` once it is large, so a dense program's
/// one giant hunk does not stay in memory. Write errors are kept and returned by
/// [`Stream::finish`].
pub(crate) struct Stream<'s, 'w> {
    old: &'s [u8],
    to: &'w mut dyn Write,
    names: Option<(String, String)>,
    context: usize,
    color: Color,
    /// The line the cursor is on: its number and bytes.
    cur: (usize, Range<usize>),
    group: Option<Group>,
    /// The open group's patches: (range on the old bytes, text in [`Stream::texts`]), in
    /// order; one list for every group (no allocation, nor a move of the list, per
    /// changed line).
    patches: Vec<(Range<usize>, Range<usize>)>,
    texts: String,
    /// The open group's new text (rebuilt when it closes; for an empty program, all of it).
    new: Vec<u8>,
    hunk: Option<Hunk>,
    body: Spill,
    /// New line number minus old line number after the changes so far.
    shift: isize,
    error: Option<std::io::Error>,
    /// Whether [`Stream::one_line_change`] may write the usual group (off in a test that
    /// holds it to the general way).
    fast: bool,
}

impl<'s, 'w> Stream<'s, 'w> {
    /// A diff of `old` named `old_name` / `new_name`, into `to`; `scratch` holds a large
    /// hunk (none: memory).
    pub(crate) fn new(
        to: &'w mut dyn Write,
        old: &'s [u8],
        old_name: &str,
        new_name: &str,
        context: usize,
        color: Color,
        scratch: Option<Box<dyn crate::io::spill::Scratch>>,
    ) -> Stream<'s, 'w> {
        let first_end = memchr::memchr(b'\n', old).map_or(old.len(), |i| i + 1);
        Stream {
            old,
            to,
            names: Some((old_name.to_string(), new_name.to_string())),
            context,
            color,
            cur: (0, 0..first_end),
            group: None,
            patches: Vec::new(),
            texts: String::new(),
            new: Vec::new(),
            hunk: None,
            body: Spill::new(scratch),
            shift: 0,
            error: None,
            fast: true,
        }
    }

    /// The end of the line that starts at `start` (after its `\n`, or the end).
    fn end_of_line(&self, start: usize) -> usize {
        memchr::memchr(b'\n', &self.old[start..]).map_or(self.old.len(), |i| start + i + 1)
    }

    /// Moves the cursor forward to the line holding byte `at`: its number and bytes. A
    /// line starts after a `\n` that is not the last byte.
    fn locate(&mut self, at: usize) -> (usize, Range<usize>) {
        while self.cur.1.end <= at && self.cur.1.end < self.old.len() {
            let start = self.cur.1.end;
            self.cur = (self.cur.0 + 1, start..self.end_of_line(start));
        }
        self.cur.clone()
    }

    fn add(&mut self, range: Range<usize>, text: &str) -> std::io::Result<()> {
        if self.old.is_empty() {
            // An empty program: everything is added, in one change.
            self.new.extend_from_slice(text.as_bytes());
            return Ok(());
        }
        // The old lines the patch touches: a replacement by its bytes, an insert at a
        // line start to the line it follows (the first line for one at the very start).
        let ((lo, a), (hi, b)) = if range.is_empty() {
            let l = self.locate(range.start.saturating_sub(1));
            (l.clone(), l)
        } else {
            let a = self.locate(range.start);
            (a, self.locate(range.end - 1))
        };
        loop {
            match &mut self.group {
                Some(g) if lo <= g.hi => {
                    if hi > g.hi {
                        g.hi = hi;
                        g.bytes.end = b.end;
                    }
                    let t = self.texts.len();
                    self.texts.push_str(text);
                    self.patches.push((range, t..self.texts.len()));
                    return Ok(());
                }
                Some(_) => self.close_group()?,
                None => {
                    self.texts.clear();
                    self.texts.push_str(text);
                    self.patches.clear();
                    self.patches.push((range, 0..self.texts.len()));
                    self.group = Some(Group {
                        lo,
                        hi,
                        bytes: a.start..b.end,
                    });
                    return Ok(());
                }
            }
        }
    }

    /// Rebuilds the open group's new text; closes it, or (when the new text no longer
    /// ends its last line: an insert whose line end is a lone CR, at the start of the
    /// next line) takes the next old line into it and leaves it open.
    fn close_group(&mut self) -> std::io::Result<()> {
        // Field by field (a copy of the whole would wait for the stores of the last
        // patch that widened it).
        let mut g = match &self.group {
            Some(g) => Group {
                lo: g.lo,
                hi: g.hi,
                bytes: g.bytes.start..g.bytes.end,
            },
            None => return Ok(()),
        };
        self.group = None;
        if self.one_line_change(&g)? {
            return Ok(());
        }
        let old = self.old;
        self.new.clear();
        let mut at = g.bytes.start;
        for (r, t) in &self.patches {
            let s = r.start.clamp(at, old.len());
            self.new.extend_from_slice(&old[at..s]);
            self.new.extend_from_slice(self.texts[t.clone()].as_bytes());
            at = r.end.max(s);
        }
        if at < g.bytes.end {
            self.new.extend_from_slice(&old[at..g.bytes.end]);
        }
        if g.bytes.end < old.len() && !self.new.ends_with(b"\n") {
            g.hi += 1;
            g.bytes.end = self.end_of_line(g.bytes.end);
            self.group = Some(g);
            return Ok(());
        }
        let changed = self.new[..] != old[g.bytes.clone()];
        if changed {
            self.change(g.lo, g.hi, g.bytes)?;
        }
        Ok(())
    }

    /// The usual group (numbers replaced and words inserted inside one line, in the hunk
    /// being gathered, uncoloured): written straight into the hunk, as
    /// [`Stream::close_group`] and [`Stream::change`] write it (`-` the old line, `+` the
    /// new one), without counting its lines or going through the general writer; one
    /// patch without even building the new line apart. Returns whether it was that
    /// group.
    fn one_line_change(&mut self, g: &Group) -> std::io::Result<bool> {
        let (old, b) = (self.old, g.bytes.clone());
        let texts = self.texts.as_bytes();
        let reach = 2 * self.context + 1;
        let joins = self
            .hunk
            .as_ref()
            .is_some_and(|h| g.lo <= h.last_hi + reach);
        // One line whose line end the patches leave alone and whose texts add none: the
        // new text is one line too. The group's texts are `texts` end to end (each patch's
        // appended as it came), so one search covers them all.
        if !self.fast
            || g.lo != g.hi
            || self.color != Color::Never
            || !joins
            || old[b.end - 1] != b'\n'
            || has_line_end(texts)
            || self
                .patches
                .iter()
                .any(|(r, _)| r.start < b.start || r.end >= b.end)
        {
            return Ok(false);
        }
        // Whether the new line was built apart (in `new`).
        let built = match &self.patches[..] {
            // One patch: the line differs exactly when the patch's text does.
            [(r, t)] => {
                if texts[t.clone()] == old[r.clone()] {
                    return Ok(true);
                }
                false
            }
            // Several patches that change the line's length: it differs (the usual
            // number replaced and words inserted), no comparison needed.
            patches
                if patches
                    .iter()
                    .map(|(r, t)| t.len() as isize - r.len() as isize)
                    .sum::<isize>()
                    != 0 =>
            {
                false
            }
            patches => {
                // Of the same length: the new line, built apart to be compared whole
                // (patches may give the old line back).
                self.new.clear();
                let mut at = b.start;
                for (r, t) in patches {
                    self.new.extend_from_slice(&old[at..r.start]);
                    self.new.extend_from_slice(&texts[t.clone()]);
                    at = r.end;
                }
                self.new.extend_from_slice(&old[at..b.end]);
                if self.new[..] == old[b.clone()] {
                    return Ok(true);
                }
                true
            }
        };
        if let Some(h) = &self.hunk {
            let (from, gap) = (h.last_end, g.lo - h.last_hi - 1);
            self.context_lines(from, gap, b.start);
        }
        let texts = self.texts.as_bytes();
        let buf = self.body.buf();
        buf.push(b'-');
        buf.extend_from_slice(&old[b.clone()]);
        buf.push(b'+');
        if built {
            buf.extend_from_slice(&self.new);
        } else {
            // The new line's pieces straight into the hunk.
            let mut at = b.start;
            for (r, t) in &self.patches {
                buf.extend_from_slice(&old[at..r.start]);
                buf.extend_from_slice(&texts[t.clone()]);
                at = r.end;
            }
            buf.extend_from_slice(&old[at..b.end]);
        }
        if let Some(h) = &mut self.hunk {
            h.old_count += 1;
            h.new_count += 1;
            h.last_hi = g.hi;
            h.last_end = b.end;
        }
        self.body.relieve()?;
        Ok(true)
    }

    /// Unchanged lines from byte `from`, `count` of them at most and none past `until`;
    /// returns where they end.
    fn context_lines(&mut self, mut from: usize, count: usize, until: usize) -> usize {
        for _ in 0..count {
            if from >= until {
                break;
            }
            let e = self.end_of_line(from);
            line(self.body.buf(), self.color, b' ', &self.old[from..e], "");
            if let Some(h) = &mut self.hunk {
                h.old_count += 1;
                h.new_count += 1;
            }
            from = e;
        }
        from
    }

    /// One changed run of old lines `lo..=hi` (their `bytes`), its new text in `new`.
    fn change(&mut self, lo: usize, hi: usize, bytes: Range<usize>) -> std::io::Result<()> {
        let reach = 2 * self.context + 1;
        match &self.hunk {
            Some(h) if lo <= h.last_hi + reach => {
                // Changes closer than 2 * context lines join one hunk.
                let (from, gap) = (h.last_end, lo - h.last_hi - 1);
                self.context_lines(from, gap, bytes.start);
            }
            _ => {
                self.close_hunk()?;
                let first = lo.saturating_sub(self.context);
                // The leading context: back from the change's first line.
                let mut from = bytes.start;
                for _ in first..lo {
                    from = memchr::memrchr(b'\n', &self.old[..from - 1]).map_or(0, |i| i + 1);
                }
                self.hunk = Some(Hunk {
                    first,
                    new_start: first as isize + 1 + self.shift,
                    old_count: 0,
                    new_count: 0,
                    last_hi: lo,
                    last_end: bytes.start,
                });
                self.context_lines(from, lo - first, bytes.start);
            }
        }
        let (old, color) = (self.old, self.color);
        let new = &self.new[..];
        let olds = hi + 1 - lo;
        let news = count_lines(new);
        self.shift += news as isize - olds as isize;
        // The first old line (the whole run when it is one line).
        let o = if olds == 1 {
            &old[bytes.clone()]
        } else {
            &old[bytes.start..self.end_of_line(bytes.start).min(bytes.end)]
        };
        let single = olds == 1 && o.ends_with(b"\n");
        let buf = self.body.buf();
        if single && new.starts_with(o) {
            // Lines inserted after an unchanged line show as additions only.
            line(buf, color, b' ', o, "");
            lines(buf, color, b'+', &new[o.len()..], "32");
        } else if olds == 1 && new.ends_with(o) && ends_a_line(new, new.len() - o.len()) {
            lines(buf, color, b'+', &new[..new.len() - o.len()], "32");
            line(buf, color, b' ', o, "");
        } else {
            lines(buf, color, b'-', &old[bytes.clone()], "31");
            lines(buf, color, b'+', new, "32");
        }
        if let Some(h) = &mut self.hunk {
            h.old_count += olds;
            h.new_count += news;
            h.last_hi = hi;
            h.last_end = bytes.end;
        }
        self.body.relieve()
    }

    /// Writes the hunk being gathered: its trailing context, the header, the body.
    fn close_hunk(&mut self) -> std::io::Result<()> {
        let Some(h) = &self.hunk else { return Ok(()) };
        let from = h.last_end;
        self.context_lines(from, self.context, self.old.len());
        let Some(h) = self.hunk.take() else {
            return Ok(());
        };
        let mut head = Vec::new();
        if let Some((a, b)) = self.names.take() {
            header(&mut head, self.color, format_args!("--- {a}"), "1");
            header(&mut head, self.color, format_args!("+++ {b}"), "1");
        }
        header(
            &mut head,
            self.color,
            format_args!(
                "@@ -{},{} +{},{} @@",
                h.first + 1,
                h.old_count,
                h.new_start.max(1),
                h.new_count
            ),
            "36",
        );
        self.to.write_all(&head)?;
        self.body.drain_to(self.to)
    }

    /// Writes what is left; returns the first write error.
    pub(crate) fn finish(mut self) -> std::io::Result<()> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        if self.old.is_empty() {
            if !self.new.is_empty() {
                let mut buf = Vec::new();
                let (a, b) = self.names.take().unwrap_or_default();
                header(&mut buf, self.color, format_args!("--- {a}"), "1");
                header(&mut buf, self.color, format_args!("+++ {b}"), "1");
                let n = count_lines(&self.new);
                header(
                    &mut buf,
                    self.color,
                    format_args!("@@ -0,0 +1,{n} @@"),
                    "36",
                );
                lines(&mut buf, self.color, b'+', &self.new, "32");
                self.to.write_all(&buf)?;
            }
            return self.to.flush();
        }
        while self.group.is_some() {
            self.close_group()?;
        }
        self.close_hunk()?;
        self.to.flush()
    }
}

impl crate::rewrite::Emit for Stream<'_, '_> {
    fn patch(&mut self, range: Range<usize>, text: &str) {
        if self.error.is_none() {
            if let Err(e) = self.add(range, text) {
                self.error = Some(e);
            }
        }
    }
}

/// Whether a line of `text` starts at `at` (the start, or right after a `\n`).
fn ends_a_line(text: &[u8], at: usize) -> bool {
    at == 0 || text[at - 1] == b'\n'
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hunks_from_patches_match_a_general_diff() {
        let old = b"a\nX1.\nb\nc\nd\ne\nf\ng\nh\nX2.\n";
        let patches = vec![
            Patch {
                range: 3..5,
                text: "1.500".into(),
            },
            Patch {
                range: 2..2,
                text: "(stamp)\n".into(),
            },
            Patch {
                range: 21..23,
                text: "2.500".into(),
            },
        ];
        let new = crate::rewrite::apply(old, &patches).unwrap();
        let ours = String::from_utf8(unified(old, &patches, "a", "b", 1, Color::Never)).unwrap();
        let general = similar::TextDiff::from_lines(
            std::str::from_utf8(old).unwrap(),
            std::str::from_utf8(&new).unwrap(),
        )
        .unified_diff()
        .context_radius(1)
        .header("a", "b")
        .to_string();
        // Same changed lines; the general algorithm may order -/+ differently.
        let norm = |s: &str| {
            let mut v: Vec<String> = s
                .lines()
                .filter(|l| l.starts_with('+') || l.starts_with('-'))
                .map(String::from)
                .collect();
            v.sort();
            v
        };
        assert_eq!(norm(&ours), norm(&general), "{ours}\n{general}");
        assert!(ours.contains("@@ -1,3 +1,4 @@"), "{ours}");
    }

    #[test]
    fn colours_end_before_each_line_end() {
        let old = b"a\nX1.\nb\n";
        let patches = vec![Patch {
            range: 3..5,
            text: "1.500".into(),
        }];
        let plain = String::from_utf8(unified(old, &patches, "a", "b", 1, Color::Never)).unwrap();
        let coloured =
            String::from_utf8(unified(old, &patches, "a", "b", 1, Color::Always)).unwrap();
        assert_eq!(
            coloured,
            "\x1b[1m--- a\x1b[0m\n\x1b[1m+++ b\x1b[0m\n\x1b[36m@@ -1,3 +1,3 @@\x1b[0m\n a\n\x1b[31m-X1.\x1b[0m\n\x1b[32m+X1.500\x1b[0m\n b\n"
        );
        // Without the escapes it is the plain diff.
        let stripped = coloured
            .replace("\x1b[0m", "")
            .replace("\x1b[1m", "")
            .replace("\x1b[31m", "")
            .replace("\x1b[32m", "")
            .replace("\x1b[36m", "");
        assert_eq!(stripped, plain);
    }

    #[test]
    fn a_hunk_spilled_into_a_scratch_file_is_the_hunk_kept_in_memory() {
        // Every line changed: one hunk of 200,000 lines, past the spill limit.
        let old: Vec<u8> = (0..200_000)
            .flat_map(|i| format!("X{i}.000\n").into_bytes())
            .collect();
        let mut patches = Vec::new();
        let mut at = 0;
        for l in old.split_inclusive(|&b| b == b'\n') {
            patches.push(Patch {
                range: at + 1..at + l.len() - 1,
                text: "7.5".into(),
            });
            at += l.len();
        }
        let want = unified(&old, &patches, "a", "b", 3, Color::Never);
        let mut got = Vec::new();
        let scratch = crate::io::spill::scratch_file().unwrap();
        let mut s = Stream::new(&mut got, &old, "a", "b", 3, Color::Never, Some(scratch));
        for p in &patches {
            crate::rewrite::Emit::patch(&mut s, p.range.clone(), &p.text);
        }
        s.finish().unwrap();
        assert!(want.len() > 2 * crate::io::spill::Spill::LIMIT);
        assert_eq!(got, want);
    }

    #[test]
    fn no_patches_no_diff() {
        assert!(unified(b"a\n", &[], "a", "b", 3, Color::Never).is_empty());
    }

    fn one(old: &[u8], at: std::ops::Range<usize>, text: &str) -> String {
        let p = [Patch {
            range: at,
            text: text.into(),
        }];
        String::from_utf8(unified(old, &p, "a", "b", 1, Color::Never)).unwrap()
    }

    #[test]
    fn line_ends_are_kept_and_a_missing_one_is_marked() {
        let cases: [(&[u8], std::ops::Range<usize>, &str, &str); 4] = [
            (
                b"a\r\nX1.\r\nb\r\n",
                4..6,
                "1.500",
                "--- a\n+++ b\n@@ -1,3 +1,3 @@\n a\r\n-X1.\r\n+X1.500\r\n b\r\n",
            ),
            (
                b"a\nX1.",
                3..5,
                "1.500",
                "--- a\n+++ b\n@@ -1,2 +1,2 @@\n a\n-X1.\n\\ No newline at end of file\n+X1.500\n\\ No newline at end of file\n",
            ),
            // A CR-only program is one line to patch and git.
            (
                b"a\rX1.\rb\r",
                3..5,
                "1.500",
                "--- a\n+++ b\n@@ -1,1 +1,1 @@\n-a\rX1.\rb\r\n\\ No newline at end of file\n+a\rX1.500\rb\r\n\\ No newline at end of file\n",
            ),
            // A line appended after a last line without a line end changes that line.
            (
                b"a\nb",
                3..3,
                "\n(s)",
                "--- a\n+++ b\n@@ -1,2 +1,3 @@\n a\n-b\n\\ No newline at end of file\n+b\n+(s)\n\\ No newline at end of file\n",
            ),
        ];
        for (src, range, text, want) in cases {
            assert_eq!(one(src, range, text), want);
        }
    }

    /// Applies a unified diff as `patch` does (lines end at `\n`; a `\` line removes the
    /// line end of the line before it), checking every context and removed line.
    fn apply_diff(old: &[u8], diff: &[u8]) -> Vec<u8> {
        let olds = split_lines(old);
        let lines = split_lines(diff);
        let mut out: Vec<u8> = Vec::new();
        let mut at = 0; // next old line
        let mut k = 2; // after the --- and +++ lines
                       // Lines of the current hunk still expected by its header: (old, new).
        let mut left = (0usize, 0usize);
        let new_lines = |out: &[u8]| out.iter().filter(|&&b| b == b'\n').count();
        while k < lines.len() {
            let mut l = lines[k];
            k += 1;
            // A line followed by the marker has no line end of its own.
            if lines.get(k).is_some_and(|m| m.starts_with(b"\\")) {
                l = &l[..l.len() - 1];
                k += 1;
            }
            if l.starts_with(b"@@ ") {
                assert_eq!(left, (0, 0), "the hunk before has other counts");
                let t = std::str::from_utf8(l).unwrap();
                let n: Vec<usize> = t[3..]
                    .split(|c: char| !c.is_ascii_digit())
                    .filter(|s| !s.is_empty())
                    .map(|s| s.parse().unwrap())
                    .collect();
                let start = n[0].saturating_sub(1);
                while at < start {
                    out.extend_from_slice(olds[at]);
                    at += 1;
                }
                assert_eq!(n[2], new_lines(&out) + 1, "new start of {t}");
                left = (n[1], n[3]);
                continue;
            }
            match l[0] {
                b' ' => {
                    assert_eq!(&l[1..], olds[at], "context line {at}");
                    out.extend_from_slice(olds[at]);
                    at += 1;
                    left = (left.0 - 1, left.1 - 1);
                }
                b'-' => {
                    assert_eq!(&l[1..], olds[at], "removed line {at}");
                    at += 1;
                    left.0 -= 1;
                }
                b'+' => {
                    out.extend_from_slice(&l[1..]);
                    left.1 -= 1;
                }
                _ => panic!("bad diff line {:?}", String::from_utf8_lossy(l)),
            }
        }
        assert_eq!(left, (0, 0), "the last hunk has other counts");
        while at < olds.len() {
            out.extend_from_slice(olds[at]);
            at += 1;
        }
        out
    }

    /// [`unified`] without [`Stream::one_line_change`].
    fn unified_general(old: &[u8], patches: &[Patch], context: usize) -> Vec<u8> {
        let mut out = Vec::new();
        let mut s = Stream::new(&mut out, old, "a", "b", context, Color::Never, None);
        s.fast = false;
        let mut order: Vec<usize> = (0..patches.len()).collect();
        crate::rewrite::sort_mostly_sorted(&mut order, |&i| {
            crate::rewrite::order_key(&patches[i].range, i)
        });
        for i in order {
            crate::rewrite::Emit::patch(&mut s, patches[i].range.clone(), &patches[i].text);
        }
        s.finish().unwrap();
        out
    }

    /// Patches inside one line that give it back (a digit removed and put back after
    /// it) make no change, however the line is written.
    #[test]
    fn patches_that_give_a_line_back_change_nothing() {
        let old = b"G0 X0.\nX12 Y3\nX4\n";
        let patches = vec![
            Patch {
                range: 10..10,
                text: "2".into(),
            },
            Patch {
                range: 8..10,
                text: "1".into(),
            },
            Patch {
                range: 15..16,
                text: "5".into(),
            },
        ];
        let mut sorted = patches.clone();
        sorted.sort_by_key(|p| crate::rewrite::order_key(&p.range, 0));
        assert_eq!(
            crate::rewrite::apply(old, &sorted).unwrap(),
            b"G0 X0.\nX12 Y3\nX5\n"
        );
        for context in [0, 1, 3] {
            let d = unified(old, &patches, "a", "b", context, Color::Never);
            assert_eq!(d, unified_general(old, &patches, context));
            let text = String::from_utf8(d).unwrap();
            assert!(!text.contains("-X12"), "{text}");
            assert!(text.contains("-X4\n+X5\n"), "{text}");
        }
    }

    /// Random programs (every kind of line end, with or without a last one) and random
    /// patch lists (numbers replaced, lines inserted at line starts and at the end): the
    /// diff, applied, gives exactly what the patches give, with every context.
    #[test]
    fn random_patches_on_random_line_ends_apply_exactly() {
        let mut seed: u64 = 0x5eed;
        let mut next = |n: u64| {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 33) % n
        };
        for case in 0..3000 {
            let n_lines = 1 + next(14) as usize;
            let mut old = Vec::new();
            for li in 0..n_lines {
                old.extend_from_slice(format!("X{}.5 Y{}", li, next(100)).as_bytes());
                if next(5) == 0 {
                    // A long line (a comment), and patch texts past 64 bytes below.
                    let n = 40 + next(80) as usize;
                    old.extend_from_slice(format!(" ({})", "c".repeat(n)).as_bytes());
                }
                let last = li + 1 == n_lines;
                match next(if last { 4 } else { 3 }) {
                    0 => old.push(b'\n'),
                    1 => old.extend_from_slice(b"\r\n"),
                    2 => old.push(b'\r'),
                    _ => {}
                }
            }
            let mut patches = Vec::new();
            let mut pos = 0;
            while pos < old.len() {
                pos += next(12) as usize;
                if pos >= old.len() {
                    break;
                }
                let is_line_start = pos == 0 || old[pos - 1] == b'\n';
                if !is_line_start && next(5) == 0 {
                    // Words inserted inside a line (an empty one gives the line back).
                    let text = match next(5) {
                        0 => String::new(),
                        // Long words, with a line end in them or not.
                        1 => format!(" ({})", "w".repeat(70)),
                        2 => format!(" ({})\n(", "w".repeat(70)),
                        _ => format!(" Z{}", next(100)),
                    };
                    patches.push(Patch {
                        range: pos..pos,
                        text,
                    });
                } else if is_line_start && next(3) == 0 {
                    let nl = ["\n", "\r\n", "\r"][next(3) as usize];
                    patches.push(Patch {
                        range: pos..pos,
                        text: format!("(ins {case}){nl}"),
                    });
                } else if old[pos].is_ascii_digit() {
                    let mut end = pos;
                    while end < old.len() && old[end].is_ascii_digit() {
                        end += 1;
                    }
                    patches.push(Patch {
                        range: pos..end,
                        text: format!("{}", next(1000)),
                    });
                    pos = end;
                }
                pos += 1;
            }
            if next(4) == 0 {
                patches.push(Patch {
                    range: old.len()..old.len(),
                    text: "(end)".into(),
                });
            }
            let new = crate::rewrite::apply(&old, &patches).unwrap();
            for context in [0, 1, 3] {
                let d = unified(&old, &patches, "a", "b", context, Color::Never);
                assert_eq!(
                    d,
                    unified_general(&old, &patches, context),
                    "case {case}, context {context}: the one-line way wrote other bytes"
                );
                if new == old {
                    assert!(d.is_empty());
                    continue;
                }
                let got = std::panic::catch_unwind(|| apply_diff(&old, &d)).unwrap_or_else(|_| {
                    panic!(
                        "case {case}, context {context}: old {:?}\npatches {patches:?}\n{}",
                        String::from_utf8_lossy(&old),
                        String::from_utf8_lossy(&d)
                    )
                });
                assert_eq!(
                    got,
                    new,
                    "case {case}, context {context}:\n{}",
                    String::from_utf8_lossy(&d)
                );
            }
        }
    }
}
