//! The unified diff of a correction, built from the patch list: the changed lines are
//! known, so no general diff algorithm runs (it would be quadratic on a million changes).

use crate::rewrite::Patch;

/// Colours for a terminal.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Color {
    /// Plain text.
    Never,
    /// ANSI colours.
    Always,
}

fn line_starts(src: &[u8]) -> Vec<usize> {
    let mut v = vec![0];
    for (i, &b) in src.iter().enumerate() {
        if b == b'\n' || (b == b'\r' && src.get(i + 1) != Some(&b'\n')) {
            v.push(i + 1);
        }
    }
    if *v.last().unwrap_or(&0) == src.len() && v.len() > 1 {
        v.pop();
    }
    v
}

fn show(bytes: &[u8]) -> String {
    let t = String::from_utf8_lossy(bytes);
    t.trim_end_matches(['\n', '\r']).to_string()
}

/// Renders `old` against the result of `patches` as a unified diff with `context` lines.
pub fn unified(
    old: &[u8],
    patches: &[Patch],
    old_name: &str,
    new_name: &str,
    context: usize,
    color: Color,
) -> String {
    let starts = line_starts(old);
    let n = starts.len();
    let range = |i: usize| starts[i]..starts.get(i + 1).copied().unwrap_or(old.len());
    // Which line each patch belongs to: replacements by their start, inserts at a line
    // boundary to the line they follow.
    let mut per_line: Vec<(usize, usize)> = Vec::with_capacity(patches.len());
    for (pi, p) in patches.iter().enumerate() {
        let probe = if p.range.is_empty() && p.range.start > 0 {
            p.range.start - 1
        } else {
            p.range.start
        };
        let li = match starts.binary_search(&probe) {
            Ok(i) => i,
            Err(i) => i.saturating_sub(1),
        };
        per_line.push((li.min(n.saturating_sub(1)), pi));
    }
    per_line.sort();
    // New text of each changed line.
    let mut changed: Vec<(usize, Vec<u8>)> = Vec::new();
    let mut k = 0;
    while k < per_line.len() {
        let li = per_line[k].0;
        let r = if n == 0 { 0..0 } else { range(li) };
        let mut ps: Vec<&Patch> = Vec::new();
        while k < per_line.len() && per_line[k].0 == li {
            ps.push(&patches[per_line[k].1]);
            k += 1;
        }
        ps.sort_by_key(|p| (p.range.start, !p.range.is_empty()));
        let mut text = Vec::new();
        let mut at = r.start;
        for p in ps {
            let s = p.range.start.clamp(at, old.len());
            text.extend_from_slice(&old[at..s]);
            text.extend_from_slice(p.text.as_bytes());
            at = p.range.end.max(s);
        }
        if at < r.end {
            text.extend_from_slice(&old[at..r.end]);
        }
        if text != old[r.clone()] {
            changed.push((li, text));
        }
    }
    // Each line is coloured on its own, the reset before its line end (as git does).
    let paint = |s: String, code: &str| {
        if color == Color::Always {
            match s.strip_suffix('\n') {
                Some(body) => format!("\x1b[{code}m{body}\x1b[0m\n"),
                None => format!("\x1b[{code}m{s}\x1b[0m"),
            }
        } else {
            s
        }
    };
    let mut out = String::new();
    if changed.is_empty() {
        return out;
    }
    out.push_str(&paint(format!("--- {old_name}\n"), "1"));
    out.push_str(&paint(format!("+++ {new_name}\n"), "1"));
    let mut ci = 0;
    let mut new_shift: isize = 0; // new line number minus old line number so far
    while ci < changed.len() {
        // One hunk: changes closer than 2 * context lines join.
        let mut cj = ci;
        while cj + 1 < changed.len() && changed[cj + 1].0 <= changed[cj].0 + 2 * context + 1 {
            cj += 1;
        }
        let first = changed[ci].0.saturating_sub(context);
        let last = (changed[cj].0 + context).min(n - 1);
        let mut body = String::new();
        let mut old_count = 0;
        let mut new_count = 0;
        let mut c = ci;
        let shift_before = new_shift;
        for li in first..=last {
            let r = range(li);
            if c <= cj && changed[c].0 == li {
                let new_text = &changed[c].1;
                let new_lines: Vec<&[u8]> = split_lines(new_text);
                let old_line = &old[r];
                old_count += 1;
                new_count += new_lines.len();
                new_shift += new_lines.len() as isize - 1;
                // Lines inserted after or before an unchanged line show as additions only.
                if new_lines.first() == Some(&old_line) {
                    body.push_str(&format!(" {}\n", show(old_line)));
                    for nl in &new_lines[1..] {
                        body.push_str(&paint(format!("+{}\n", show(nl)), "32"));
                    }
                } else if new_lines.last() == Some(&old_line) {
                    for nl in &new_lines[..new_lines.len() - 1] {
                        body.push_str(&paint(format!("+{}\n", show(nl)), "32"));
                    }
                    body.push_str(&format!(" {}\n", show(old_line)));
                } else {
                    body.push_str(&paint(format!("-{}\n", show(old_line)), "31"));
                    for nl in &new_lines {
                        body.push_str(&paint(format!("+{}\n", show(nl)), "32"));
                    }
                }
                c += 1;
            } else {
                body.push_str(&format!(" {}\n", show(&old[r])));
                old_count += 1;
                new_count += 1;
            }
        }
        let new_start = (first as isize + 1 + shift_before).max(1);
        out.push_str(&paint(
            format!(
                "@@ -{},{} +{},{} @@\n",
                first + 1,
                old_count,
                new_start,
                new_count
            ),
            "36",
        ));
        out.push_str(&body);
        ci = cj + 1;
    }
    out
}

fn split_lines(text: &[u8]) -> Vec<&[u8]> {
    let mut v = Vec::new();
    let mut s = 0;
    let mut i = 0;
    while i < text.len() {
        if text[i] == b'\n' || text[i] == b'\r' {
            let e = if text[i] == b'\r' && text.get(i + 1) == Some(&b'\n') {
                i + 2
            } else {
                i + 1
            };
            v.push(&text[s..e]);
            s = e;
            i = e;
        } else {
            i += 1;
        }
    }
    if s < text.len() || v.is_empty() {
        v.push(&text[s..]);
    }
    v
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
        let ours = unified(old, &patches, "a", "b", 1, Color::Never);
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
        let plain = unified(old, &patches, "a", "b", 1, Color::Never);
        let coloured = unified(old, &patches, "a", "b", 1, Color::Always);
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
    fn no_patches_no_diff() {
        assert_eq!(unified(b"a\n", &[], "a", "b", 3, Color::Never), "");
    }
}
