//! `correct` and `fit`: the only code that reads sidecars and writes corrected programs.

use super::{
    dialect_for, print_diagnostics, read_program, to_stderr, to_stdout, ColorWhen, CorrectArgs,
    Failure,
};
use holecomp::correct::{DiffSink, Job, Models, Output, Refusal, Sinks};
use holecomp::io::staged::{identity, staged_error};
use holecomp::io::{Stage, Staged};
use holecomp::report::{diff::Color, Report};
use holecomp::sidecar;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

pub use holecomp::correct::{default_output, default_sidecar};

/// The files a correction reads, each with what it is ("the program x.nc"): the
/// program, the sidecar, every CSV the sidecar reads, and a dialect file.
pub fn inputs_of(
    program: &Path,
    sidecar_path: &Path,
    side: Option<&sidecar::Sidecar>,
    dialect: Option<&str>,
) -> Vec<(PathBuf, String)> {
    let mut v = vec![
        (
            program.to_path_buf(),
            format!("the program {}", program.display()),
        ),
        (
            sidecar_path.to_path_buf(),
            format!("the sidecar {}", sidecar_path.display()),
        ),
    ];
    if let Some(s) = side {
        if let Some(csv) = &s.reference_csv {
            v.push((
                csv.clone(),
                format!("the reference-hole CSV {}", csv.display()),
            ));
        }
        if let Some(a) = &s.axis {
            v.push((
                a.csv.clone(),
                format!("the tracker CSV {}", a.csv.display()),
            ));
        }
    }
    if let Some(spec) = dialect {
        if holecomp::dialect::Dialect::builtin(spec).is_none() {
            v.push((PathBuf::from(spec), format!("the dialect file {spec}")));
        }
    }
    v
}

/// The files a job (or a batch) reads, to look an output up in: two paths name one file
/// when they have the same canonical folder and name, or (for files that exist) the same
/// device and inode, so `..`, symbolic and hard links are seen through.
#[derive(Default)]
pub struct Inputs {
    paths: std::collections::HashMap<PathBuf, String>,
    inodes: std::collections::HashMap<(u64, u64), String>,
}

impl Inputs {
    /// The index of `files` (path, what it is).
    pub fn of(files: Vec<(PathBuf, String)>) -> Inputs {
        let mut v = Inputs::default();
        for (p, what) in files {
            v.add(&p, what);
        }
        v
    }

    /// Adds one input (the first description of a file is kept).
    pub fn add(&mut self, path: &Path, what: String) {
        if let Some(k) = inode(path) {
            self.inodes.entry(k).or_insert_with(|| what.clone());
        }
        self.paths.entry(identity(path)).or_insert(what);
    }

    /// What input `out` would overwrite, if any.
    pub fn named_by(&self, out: &Path) -> Option<&str> {
        self.paths
            .get(&identity(out))
            .or_else(|| inode(out).and_then(|k| self.inodes.get(&k)))
            .map(String::as_str)
    }

    /// Refuses an output that names an input: `outputs` are (what, path) pairs such as
    /// ("the output", x.nc) or ("the report", r.csv).
    pub fn refuse(&self, program: &Path, outputs: &[(&str, &Path)]) -> Result<(), Failure> {
        for (what, out) in outputs {
            if let Some(input) = self.named_by(out) {
                return Err(Failure(format!(
                    "{}: {what} {} would overwrite {input}; choose another output name; nothing was written",
                    program.display(),
                    out.display()
                )));
            }
        }
        Ok(())
    }
}

/// Device and inode of an existing file (following links).
fn inode(path: &Path) -> Option<(u64, u64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()))
    }
    #[cfg(not(unix))]
    {
        let _ = path;
        None
    }
}

/// Everything `correct` computes before writing: the outputs are staged (written into
/// temporary files beside their targets), [`write`] commits them.
pub struct Planned {
    /// The corrected program's path, or `None` for standard output.
    pub output: Option<PathBuf>,
    /// The corrected program for standard output (`-o -`); empty otherwise.
    pub program: Vec<u8>,
    /// The staged files, until [`write`] commits them.
    staged: std::cell::Cell<Option<Staged>>,
    /// The summary line(s) for standard error.
    pub summary: String,
    /// A short JSON value for batch mode.
    pub json: serde_json::Value,
    /// The diff for standard output (`--print-diff`), coloured per `--color`.
    pub diff: Option<Vec<u8>>,
}

/// Whether a report is a `.diff` (written during the correction, like the program).
fn is_diff(path: &Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("diff") || e.eq_ignore_ascii_case("patch"))
}

/// Reads, fits, corrects into staging files and renders; commits nothing. The
/// diagnostics of a refused program are printed to standard error.
pub fn plan(args: &CorrectArgs, out_dir: Option<&Path>) -> Result<Planned, Failure> {
    plan_with(args, out_dir, false)
}

/// The colour of `--print-diff`.
fn print_color(args: &CorrectArgs) -> Color {
    match args.color {
        ColorWhen::Always => Color::Always,
        ColorWhen::Never => Color::Never,
        ColorWhen::Auto if no_color() => Color::Never,
        ColorWhen::Auto if std::io::stdout().is_terminal() => Color::Always,
        ColorWhen::Auto => Color::Never,
    }
}

/// A scratch file for the job (a large hunk, the read-back's list); where no temporary
/// file can be made, memory (the job is the same, only larger).
fn scratch() -> std::io::Result<Box<dyn holecomp::io::spill::Scratch>> {
    holecomp::io::spill::scratch_file()
        .or_else(|_| Ok(Box::new(std::io::Cursor::new(Vec::new())) as Box<_>))
}

/// [`plan`], but with `capture` the diagnostics of a refused program are appended to
/// the failure message (after its first line) instead of printed: for batch mode, where
/// programs run in parallel and each failure must stay in one piece.
pub fn plan_with(
    args: &CorrectArgs,
    out_dir: Option<&Path>,
    capture: bool,
) -> Result<Planned, Failure> {
    let path = &args.program;
    // `--print-diff` with `-o -` and unknown report formats are usage errors, refused
    // before this runs (cli::usage_error).
    let src = read_program(path)?;
    let mut d = dialect_for(path, args.dialect.as_deref())?;
    args.read.apply(&mut d);
    let sidecar_path = args
        .sidecar
        .clone()
        .unwrap_or_else(|| default_sidecar(path));
    if !sidecar_path.exists() {
        return Err(Failure(format!(
            "{}: no sidecar at {}: write one (see the README), or name it with --sidecar",
            path.display(),
            sidecar_path.display()
        )));
    }
    let side = sidecar::load(&sidecar_path)?;
    let output = match &args.output {
        Some(p) if p.as_os_str() == "-" => None,
        Some(p) => Some(p.clone()),
        None => Some(match out_dir {
            Some(dir) => dir.join(default_output(path).file_name().unwrap_or_default()),
            None => default_output(path),
        }),
    };
    // Before any work: no output may replace a file this correction reads.
    let mut inputs = inputs_of(path, &sidecar_path, Some(&side), args.dialect.as_deref());
    // A Klartext program's point tables are inputs too.
    if holecomp::heidenhain::is_klartext(&d) {
        for t in super::klartext_table_paths(path, &src) {
            let what = format!("the point table {}", t.display());
            inputs.push((t, what));
        }
    }
    let mut targets: Vec<(&str, &Path)> = Vec::new();
    if let Some(o) = &output {
        targets.push(("the output", o));
    }
    for r in &args.report {
        targets.push(("the report", r));
    }
    Inputs::of(inputs).refuse(path, &targets)?;
    let models = Models::fit(&side)?;
    let out_name = output
        .as_ref()
        .map_or("-".to_string(), |p| p.display().to_string());
    let out_words = output
        .as_ref()
        .map_or("standard output".to_string(), |p| p.display().to_string());
    // The corrected program and every `.diff` are written during the walk, into their
    // staging files; the reports that list holes need the holes kept.
    let mut staged = Staged::new();
    let mut out_stage = output.as_deref().map(|o| staged.open(o)).transpose()?;
    let mut diff_stages: Vec<Stage> = Vec::new();
    for r in args.report.iter().filter(|r| is_diff(r)) {
        diff_stages.push(staged.open(r)?);
    }
    let mut stdout_program = Vec::new();
    let mut print = args.print_diff.then(Vec::new);
    let klartext =
        holecomp::heidenhain::is_klartext(&d).then(|| super::klartext_front(path, &src, &d));
    let job = Job {
        front: klartext.as_deref(),
        force: args.force,
        records: args.report.iter().any(|r| !is_diff(r)),
        ..Job::new(&d, &side, &models)
    };
    let (a, b) = (format!("a/{}", path.display()), format!("b/{out_name}"));
    let mut diffs: Vec<DiffSink<'_>> = diff_stages
        .iter_mut()
        .map(|s| DiffSink {
            to: s,
            old_name: a.clone(),
            new_name: b.clone(),
            color: Color::Never,
        })
        .collect();
    if let Some(p) = print.as_mut() {
        diffs.push(DiffSink {
            to: p,
            old_name: a.clone(),
            new_name: b.clone(),
            color: print_color(args),
        });
    }
    let mut make_scratch = scratch;
    let sinks = Sinks {
        output: match out_stage.as_mut() {
            Some(s) => s as &mut dyn Output,
            None => &mut stdout_program,
        },
        diffs,
        scratch: Some(&mut make_scratch),
    };
    let corrected = job
        .run(&src, sinks)
        .map_err(|e| refused(path, &src, e, capture))?;
    let report = Report {
        program: path.display().to_string(),
        output: out_name.clone(),
        dialect: d.name.clone(),
        source: &src,
        sidecar: &side,
        models: &models,
        corrected: &corrected,
    };
    let verdict = report.verdict();
    deny(args, path, &verdict)?;
    // Every output is staged in the order it was named: the program, then the reports.
    if let Some(s) = out_stage {
        staged.finish(s)?;
    }
    let mut diff_stages = diff_stages.into_iter();
    for r in &args.report {
        if !is_diff(r) {
            staged.add(r, &report.render_for(r, Color::Never)?)?;
        } else if let Some(s) = diff_stages.next() {
            staged.finish(s)?;
        }
    }
    let s = report.summary();
    let warnings = report.warnings();
    let summary = summary_text(
        path,
        &report,
        &s,
        &verdict,
        &warnings,
        &args.report,
        &out_words,
    );
    let json = summary_json(path, &out_name, &s, &verdict, &args.report, &warnings);
    Ok(Planned {
        output,
        program: stdout_program,
        staged: std::cell::Cell::new(Some(staged)),
        summary,
        json,
        diff: print,
    })
}

/// The failure of a refused job. A refused program's diagnostics are printed, or with
/// `capture` appended to the message; a staging file's write error is its own message.
fn refused(path: &Path, src: &[u8], e: Refusal, capture: bool) -> Failure {
    match e {
        Refusal::Program(diags) => {
            let mut msg = format!(
                "{}: the program was refused; nothing was written",
                path.display()
            );
            if capture {
                msg.push('\n');
                msg.push_str(&holecomp::syntax::diagnostic::render_all(
                    &path.display().to_string(),
                    src,
                    &diags,
                    50,
                ));
            } else {
                print_diagnostics(path, src, &diags);
            }
            Failure(msg)
        }
        Refusal::Sink(e) if staged_error(&e).is_some() => Failure(e.to_string()),
        e => Failure(format!("{}: {e}\nnothing was written", path.display())),
    }
}

/// The short JSON value of a job for batch mode.
fn summary_json(
    path: &Path,
    out_name: &str,
    s: &holecomp::report::Summary,
    verdict: &holecomp::verdict::Verdict,
    reports: &[PathBuf],
    warnings: &[String],
) -> serde_json::Value {
    serde_json::json!({
        "program": path.display().to_string(),
        "status": "ok",
        "output": out_name,
        "holes": s.holes,
        "corrected": s.corrected,
        "max_correction": holecomp::report::round6(s.max_correction),
        "mean_correction": holecomp::report::round6(s.mean_correction),
        "flagged": s.flagged,
        "units": s.units,
        "verdict": verdict.level,
        "reports": reports.iter().map(|r| r.display().to_string()).collect::<Vec<_>>(),
        "warnings": warnings,
    })
}

/// `--deny`: refuses a verdict at or over the level it names, listing the reasons.
fn deny(
    args: &CorrectArgs,
    path: &Path,
    verdict: &holecomp::verdict::Verdict,
) -> Result<(), Failure> {
    if args.deny.refuses(verdict.level) {
        let lines: Vec<String> = verdict
            .checks
            .iter()
            .filter(|c| args.deny.refuses(c.level))
            .map(|c| format!("  {} {}: {}", c.subject, c.level, c.reason))
            .collect();
        let advice = match args.deny {
            super::Deny::Warn => "--deny warn refuses a warn verdict; look at the reasons, or drop --deny warn to accept warnings",
            _ => "a fail verdict means the correction is not trustworthy: check the measurements (a check hole out of tolerance is a mismeasured hole or a model that does not fit the part); `--deny none` writes it anyway, with the fail verdict in every report",
        };
        return Err(Failure(format!(
            "{}: the verdict is {}:\n{}\n{advice}\nnothing was written",
            path.display(),
            verdict.level,
            lines.join("\n")
        )));
    }
    Ok(())
}

/// The summary `correct` prints on standard error: the figures and the verdict, then
/// warnings, the milling notice and what was written.
fn summary_text(
    path: &Path,
    report: &Report<'_>,
    s: &holecomp::report::Summary,
    verdict: &holecomp::verdict::Verdict,
    warnings: &[String],
    reports: &[PathBuf],
    out_words: &str,
) -> String {
    let mut summary = format!(
        "{}: {} hole(s), {} corrected by {}; largest {:.4} {u}, mean {:.4} {u}; {} flagged; {}\n",
        path.display(),
        s.holes,
        s.corrected,
        report.models_in_words(),
        s.max_correction,
        s.mean_correction,
        s.flagged,
        verdict.one_line(),
        u = s.units
    );
    if s.holes == 0 && report.corrected.patches.is_empty() {
        summary = format!(
            "{}: no drill points found; the output is the input\n",
            path.display()
        );
    }
    for w in warnings {
        summary.push_str(&format!("  warning: {w}\n"));
    }
    if report.corrected.milling > 0 {
        summary.push_str(&format!(
            "  notice: {} milling plunge(s) (left by a feed in the plane) left as programmed: holecomp corrects holes, not contours\n",
            report.corrected.milling
        ));
    }
    summary.push_str(&format!("  wrote {out_words}"));
    for r in reports {
        summary.push_str(&format!(", {}", r.display()));
    }
    summary.push('\n');
    summary
}

/// Commits a plan's staged files atomically, then writes what goes to standard output.
pub fn write(p: &Planned) -> Result<(), Failure> {
    if let Some(staged) = p.staged.take() {
        staged.commit()?;
    }
    if p.output.is_none() {
        to_stdout(&p.program, "the corrected program")?;
    }
    if let Some(d) = &p.diff {
        to_stdout(d, "the diff")?;
    }
    Ok(())
}

/// `NO_COLOR` set to anything but the empty string (<https://no-color.org>): `--color
/// auto` does not colour; `--color always` still does.
pub fn no_color() -> bool {
    std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty())
}

/// `holecomp correct`.
pub fn run(args: &CorrectArgs) -> Result<i32, Failure> {
    let p = plan(args, None)?;
    write(&p)?;
    if !args.quiet {
        to_stderr(&p.summary);
    }
    Ok(0)
}

/// `fit` given something that is not a sidecar (an NC program, most likely): says what
/// `fit` takes, and names the program's own sidecar.
fn not_a_sidecar(path: &Path) -> Option<Failure> {
    let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
    if ext == "toml" || path.is_dir() || !path.exists() {
        return None;
    }
    Some(Failure(format!(
        "{}: this is not a sidecar (a `.{ext}` file, an NC program?): `holecomp fit` takes a measurement sidecar `*.holecomp.toml`; for this program's, run `holecomp fit {}`",
        path.display(),
        default_sidecar(path).display()
    )))
}

/// `holecomp fit`.
pub fn fit(
    path: &Path,
    json: bool,
    grid_study: bool,
    threshold: Option<f64>,
) -> Result<i32, Failure> {
    let side = sidecar::load(path).map_err(|e| not_a_sidecar(path).unwrap_or(Failure::from(e)))?;
    let models = Models::fit(&side)?;
    let study = match (&side.axis, grid_study) {
        (Some(a), true) => {
            let opts = a.options();
            let t = threshold.unwrap_or(a.grid_threshold);
            Some(
                holecomp::model::axis::grid_study_in(&a.tracker, &opts, t, side.units.name())
                    .map_err(|e| Failure(format!("{}: [axis]: {e}", a.csv.display())))?,
            )
        }
        (None, true) => {
            return Err(Failure(format!(
                "{}: --grid-study needs an [axis] table with a tracker CSV",
                path.display()
            )))
        }
        _ => None,
    };
    let mut out = String::new();
    if json {
        let v = serde_json::json!({
            "schema_version": holecomp::report::json::SCHEMA_VERSION,
            "sidecar": path.display().to_string(),
            "units": side.units,
            "workpiece": models.workpiece.as_ref().map(|w| serde_json::to_value(w.report()).unwrap_or_default()),
            "axis": models.axis.as_ref().map(|a| serde_json::to_value(a.report_in(side.units.name())).unwrap_or_default()),
            "grid_study": study.as_ref().map(|s| serde_json::to_value(s).unwrap_or_default()),
        });
        out = serde_json::to_string_pretty(&v).unwrap_or_default();
        out.push('\n');
    } else {
        if !models.any() {
            out.push_str(&format!(
                "{}: no model is configured ([bilinear], [gravity] and [axis] are all absent)\n",
                path.display()
            ));
        }
        if let Some(w) = &models.workpiece {
            out.push_str(&w.render_text());
        }
        if let Some(a) = &models.axis {
            out.push_str(&a.report_in(side.units.name()).render_text());
        }
        if let Some(s) = &study {
            out.push_str(&s.render_text());
        }
    }
    to_stdout(out.as_bytes(), "the fit report")?;
    Ok(0)
}
