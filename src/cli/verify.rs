//! `holecomp verify`: at the machine, is this file the approved correction?
//!
//! Reads the stamp of the corrected program, finds the original and the sidecar (by
//! default beside it, as `correct` names them), checks the program's and every
//! measurement file's hash against the stamp, recomputes the correction and compares it
//! with the corrected program byte for byte. Writes nothing except `--report` files,
//! and those only when the program is verified.

use super::correct::default_sidecar;
use super::{dialect_for, Failure};
use holecomp::correct::{self as job, original_for, Models, Stamp, VERSION};
use holecomp::io::Staged;
use holecomp::report::{diff::Color, Report};
use holecomp::sidecar;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Options of `verify`.
#[derive(clap::Args, Debug, Clone)]
#[command(after_help = "\
Exit status: 0 verified; 1 not verified (no stamp, an input whose hash differs from the \
stamp's, or a line that differs from the recomputed correction: the message names it), or \
an input that cannot be read; 2 usage error. Nothing is written except --report files, \
and those only when the program is verified.")]
pub struct VerifyArgs {
    /// The corrected program (as `correct` wrote it, with its stamp)
    pub corrected: PathBuf,
    /// The original program (default: `<stem>.<ext>` beside `<stem>.corrected.<ext>`)
    #[arg(long, value_name = "PROGRAM")]
    pub original: Option<PathBuf>,
    /// The measurement sidecar (default: `<ORIGINAL without extension>.holecomp.toml`)
    #[arg(long, value_name = "FILE")]
    pub sidecar: Option<PathBuf>,
    /// Dialect: fanuc, haas, linuxcnc, sinumerik, heidenhain, or a dialect file (default: by the original's
    /// extension)
    #[arg(long, value_name = "NAME|FILE")]
    pub dialect: Option<String>,
    /// Write a report of the verified correction, as `correct --report` would (repeatable)
    #[arg(long, value_name = "FILE")]
    pub report: Vec<PathBuf>,
    /// How the original is read: as `correct` read it (`--units` where it had no units
    /// word)
    #[command(flatten)]
    pub read: super::ReadArgs,
}

/// The lines of a program, each with its line end (LF, CRLF or a lone CR).
fn lines(b: &[u8]) -> Vec<&[u8]> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < b.len() {
        let end = match b[i] {
            b'\n' => Some(i + 1),
            b'\r' if b.get(i + 1) == Some(&b'\n') => Some(i + 2),
            b'\r' => Some(i + 1),
            _ => None,
        };
        if let Some(e) = end {
            out.push(&b[start..e]);
            start = e;
            i = e;
        } else {
            i += 1;
        }
    }
    if start < b.len() {
        out.push(&b[start..]);
    }
    out
}

fn show(line: &[u8]) -> String {
    let t = String::from_utf8_lossy(line);
    let t = t.trim_end_matches(['\r', '\n']);
    let mut s: String = t.chars().take(120).collect();
    if t.chars().count() > 120 {
        s.push('…');
    }
    s
}

/// The first line where `got` and `want` differ, in words; `None` when they are equal.
pub fn first_difference(got: &[u8], want: &[u8]) -> Option<String> {
    if got == want {
        return None;
    }
    let (g, w) = (lines(got), lines(want));
    for (i, (a, b)) in g.iter().zip(&w).enumerate() {
        if a != b {
            let what = if show(a) == show(b) {
                " (only the line end differs)"
            } else {
                ""
            };
            return Some(format!(
                "line {} differs{what}: it reads `{}`, the correction writes `{}`",
                i + 1,
                show(a),
                show(b)
            ));
        }
    }
    Some(if g.len() < w.len() {
        format!(
            "it ends after line {}; the correction goes on with line {}: `{}`",
            g.len(),
            g.len() + 1,
            show(w[g.len()])
        )
    } else {
        format!(
            "line {} is extra: `{}` (the correction ends after line {})",
            w.len() + 1,
            show(g[w.len()]),
            w.len()
        )
    })
}

/// `holecomp verify`.
pub fn run(args: &VerifyArgs) -> Result<i32, Failure> {
    let cpath = &args.corrected;
    let c = cpath.display();
    let not = |why: String| Failure(format!("{c}: not verified: {why}"));
    let corrected = std::fs::read(cpath)
        .map_err(|e| Failure(format!("cannot read corrected program {c}: {e}")))?;
    // A Heidenhain point table has no comment syntax, so no stamp: it is verified by
    // recomputing its correction alone (see `table_stamp`).
    let table = holecomp::heidenhain::is_table_path(cpath);
    let stamp = match Stamp::read(&corrected) {
        None if table => table_stamp(),
        None => return Err(not("no stamp: it carries no holecomp stamp, so it is not a program holecomp corrected, or the stamp was removed (a program without drill points comes out of `correct` unstamped, equal to its original)".to_string())),
        Some(Err(e)) => return Err(not(e)),
        Some(Ok(s)) => s,
    };
    let original: PathBuf = match &args.original {
        Some(o) => o.clone(),
        None => original_for(cpath).ok_or_else(|| {
            Failure(format!(
                "{c}: the name is not `<stem>.corrected.<ext>`, so the original cannot be found beside it; name it with --original"
            ))
        })?,
    };
    let o = original.display();
    let src = std::fs::read(&original).map_err(|e| {
        Failure(format!(
            "cannot read the original program {o}: {e}; name it with --original"
        ))
    })?;
    let program_sha = job::sha256(&src);
    if program_sha != stamp.program_sha256 && !table {
        return Err(not(format!(
            "the original program {o} has sha256 {program_sha}, the stamp (line {}) records {}: the program changed since the correction, or it is not the one corrected",
            stamp.line, stamp.program_sha256
        )));
    }
    let sidecar_path = args
        .sidecar
        .clone()
        .unwrap_or_else(|| default_sidecar(&original));
    if !sidecar_path.exists() {
        return Err(Failure(format!(
            "{c}: no sidecar at {}: name it with --sidecar",
            sidecar_path.display()
        )));
    }
    let side = sidecar::load(&sidecar_path)
        .map_err(|e| not(format!("the measurements cannot be read: {e}")))?;
    if !table {
        check_inputs(&stamp, &side).map_err(not)?;
    }
    if stamp.version != VERSION {
        return Err(not(format!(
            "it was stamped by holecomp {}, this is holecomp {VERSION}; verify with holecomp {}",
            stamp.version, stamp.version
        )));
    }
    let mut d = dialect_for(&original, args.dialect.as_deref())?;
    args.read.apply(&mut d);
    let models =
        Models::fit(&side).map_err(|e| not(format!("the models cannot be fitted: {e}")))?;
    // A Klartext program with the point tables beside it, or a point table.
    let klartext =
        holecomp::heidenhain::is_klartext(&d).then(|| super::klartext_front(&original, &src, &d));
    // The holes and patches are kept only for the reports.
    let again = job::Job {
        front: klartext.as_deref(),
        force: true,
        records: !args.report.is_empty(),
        ..job::Job::new(&d, &side, &models)
    }
    .in_memory(&src)
    .map_err(|e| not(format!("recomputing the correction was refused: {e}")))?;
    if let Some(diff) = first_difference(&corrected, &again.output) {
        if table {
            let row = holecomp::heidenhain::table::row_named(&corrected, &again.output);
            return Err(not(format!(
                "{diff}{row}; the corrected table was changed after the correction (a hand edit, or a transfer that altered it), or the original table or the measurements changed since (a point table carries no stamp to tell which)"
            )));
        }
        return Err(not(format!(
            "{diff}; it was changed after the correction (a hand edit, or a transfer that altered it)"
        )));
    }
    let report = Report {
        program: original.display().to_string(),
        output: cpath.display().to_string(),
        dialect: d.name.clone(),
        source: &src,
        sidecar: &side,
        models: &models,
        corrected: &again,
    };
    let inputs = std::iter::once(&original)
        .chain(std::iter::once(cpath))
        .cloned()
        .chain(side.inputs.iter().map(|f| f.path.clone()))
        .collect::<Vec<_>>();
    let mut staged = Staged::new();
    for r in &args.report {
        if inputs.iter().any(|i| same_file(i, r)) {
            return Err(Failure(format!(
                "{}: the report would overwrite an input; choose another name (nothing was written)",
                r.display()
            )));
        }
        staged.add(r, &report.render_for(r, Color::Never)?)?;
    }
    staged.commit()?;
    let files: Vec<String> = side
        .inputs
        .iter()
        .map(|f| format!("{} (sha256 {})", f.path.display(), f.sha256))
        .collect();
    let verdict = report.verdict();
    let how = if table {
        " (a point table carries no stamp: recomputed from the original and the measurements and found identical byte for byte)"
    } else {
        ""
    };
    let text = format!(
        "verified: {c} is holecomp {VERSION}'s correction of {o} (sha256 {program_sha}) with the measurements {} (measurements sha256 {}){how}; {}\n",
        files.join(", "),
        again.measurements_sha256,
        verdict.one_line()
    );
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(Failure(format!(
                "cannot write to standard output: {e} ({c} was verified)"
            )));
        }
    }
    Ok(0)
}

/// What a point table is checked against instead of a stamp it cannot carry: this
/// holecomp's version (the table is recomputed by it), no recorded hashes.
fn table_stamp() -> Stamp {
    Stamp {
        line: 0,
        version: VERSION.to_string(),
        program_sha256: String::new(),
        measurements_sha256: String::new(),
        files: Vec::new(),
    }
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Every measurement file against the stamp: the first whose hash differs, a file the
/// stamp names that the sidecar no longer reads, or one it reads that the stamp does not
/// name; then the one measurement hash over all of them.
fn check_inputs(stamp: &Stamp, side: &sidecar::Sidecar) -> Result<(), String> {
    for (role, fp) in &stamp.files {
        match side.inputs.iter().find(|f| &f.role == role) {
            None => {
                return Err(format!(
                    "the stamp records a {role} file (sha256 {fp}…) that {} no longer reads: the measurements changed since the correction",
                    side.path.display()
                ))
            }
            Some(f) if !f.sha256.starts_with(fp.as_str()) => {
                return Err(format!(
                    "{} ({role}) has sha256 {}, the stamp records {fp}…: the file changed since the correction",
                    f.path.display(),
                    f.sha256
                ))
            }
            Some(_) => {}
        }
    }
    if let Some(f) = side
        .inputs
        .iter()
        .find(|f| !stamp.files.iter().any(|(r, _)| r == &f.role))
    {
        return Err(format!(
            "{} now reads {} ({}), which the correction did not: the measurements changed since the correction",
            side.path.display(),
            f.path.display(),
            f.role
        ));
    }
    let m = side.measurements_sha256();
    if m != stamp.measurements_sha256 {
        return Err(format!(
            "the measurements have sha256 {m}, the stamp records {}: they changed since the correction",
            stamp.measurements_sha256
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::first_difference;

    #[test]
    fn the_first_differing_line_is_named_with_both_texts() {
        let d = first_difference(b"%\nG81 X1.000\nM30\n", b"%\nG81 X1.001\nM30\n").unwrap();
        assert_eq!(
            d,
            "line 2 differs: it reads `G81 X1.000`, the correction writes `G81 X1.001`"
        );
        assert!(first_difference(b"a\r\nb\r\n", b"a\r\nb\r\n").is_none());
        let d = first_difference(b"a\r\nb\r\n", b"a\r\nb\n").unwrap();
        assert!(d.contains("line 2") && d.contains("line end"), "{d}");
        let d = first_difference(b"a\n", b"a\nb\n").unwrap();
        assert!(d.contains("ends after line 1") && d.contains("`b`"), "{d}");
        let d = first_difference(b"a\nb\n", b"a\n").unwrap();
        assert!(d.contains("line 2 is extra"), "{d}");
    }
}
