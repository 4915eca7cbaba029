//! `correct` and `fit`: the only code that reads sidecars and writes corrected programs.

use super::{dialect_for, print_diagnostics, read_program, ColorWhen, CorrectArgs, Failure};
use holecomp::correct::{self as job, Models, Refusal};
use holecomp::report::{diff::Color, Report};
use holecomp::sidecar;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};

/// `<PROGRAM without extension>.holecomp.toml`.
pub fn default_sidecar(program: &Path) -> PathBuf {
    program.with_extension("holecomp.toml")
}

/// `<stem>.corrected.<ext>` beside the program.
pub fn default_output(program: &Path) -> PathBuf {
    let stem = program
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let name = match program.extension() {
        Some(e) => format!("{stem}.corrected.{}", e.to_string_lossy()),
        None => format!("{stem}.corrected"),
    };
    program.with_file_name(name)
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

/// Files staged in temporary files beside their targets, renamed only when every one
/// was written: nothing half-done reaches the disk.
pub struct Staged {
    files: Vec<(tempfile::NamedTempFile, PathBuf)>,
}

impl Staged {
    /// An empty set.
    pub fn new() -> Staged {
        Staged { files: Vec::new() }
    }

    /// Writes `bytes` to a temporary file in `path`'s folder.
    pub fn add(&mut self, path: &Path, bytes: &[u8]) -> Result<(), Failure> {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let mut tmp = tempfile::Builder::new()
            .prefix(".holecomp-")
            .tempfile_in(&dir)
            .map_err(|e| {
                Failure(format!(
                    "cannot write {}: {e} (nothing was written)",
                    path.display()
                ))
            })?;
        tmp.write_all(bytes)
            .and_then(|_| tmp.as_file().sync_all())
            .map_err(|e| {
                Failure(format!(
                    "cannot write {}: {e} (nothing was written)",
                    path.display()
                ))
            })?;
        self.files.push((tmp, path.to_path_buf()));
        Ok(())
    }

    /// Renames every staged file into place.
    pub fn commit(self) -> Result<(), Failure> {
        for (tmp, path) in self.files {
            tmp.persist(&path)
                .map_err(|e| Failure(format!("cannot write {}: {}", path.display(), e.error)))?;
        }
        Ok(())
    }
}

/// Everything `correct` computes before writing.
pub struct Planned {
    /// (path, bytes) of the corrected program, or `None` for standard output.
    pub output: Option<PathBuf>,
    /// The corrected program.
    pub program: Vec<u8>,
    /// (path, bytes) of each report.
    pub reports: Vec<(PathBuf, Vec<u8>)>,
    /// The summary line(s) for standard error.
    pub summary: String,
    /// A short JSON value for batch mode.
    pub json: serde_json::Value,
    /// The diff for standard output (`--print-diff`), coloured per `--color`.
    pub diff: Option<String>,
}

/// Reads, fits, corrects and renders; writes nothing. The diagnostics of a refused
/// program are printed to standard error.
pub fn plan(args: &CorrectArgs, out_dir: Option<&Path>) -> Result<Planned, Failure> {
    plan_with(args, out_dir, false)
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
    if args.print_diff && args.output.as_deref().is_some_and(|o| o.as_os_str() == "-") {
        return Err(Failure(format!(
            "{}: --print-diff and -o - would both write to standard output; write the program to a file, or the diff with --report FILE.diff",
            path.display()
        )));
    }
    let src = read_program(path)?;
    let d = dialect_for(path, args.dialect.as_deref())?;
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
    let models = Models::fit(&side).map_err(Failure)?;
    let corrected = match job::correct(&src, &d, &side, &models, args.force) {
        Ok(c) => c,
        Err(Refusal::Program(diags)) => {
            let mut msg = format!(
                "{}: the program was refused; nothing was written",
                path.display()
            );
            if capture {
                msg.push('\n');
                msg.push_str(&holecomp::render::diagnostics(
                    &path.display().to_string(),
                    &src,
                    &diags,
                    50,
                ));
            } else {
                print_diagnostics(path, &src, &diags);
            }
            return Err(Failure(msg));
        }
        Err(e) => {
            return Err(Failure(format!(
                "{}: {e}\nnothing was written",
                path.display()
            )))
        }
    };
    let output = match &args.output {
        Some(p) if p.as_os_str() == "-" => None,
        Some(p) => Some(p.clone()),
        None => Some(match out_dir {
            Some(dir) => dir.join(default_output(path).file_name().unwrap_or_default()),
            None => default_output(path),
        }),
    };
    if let Some(o) = &output {
        if same_file(o, path) {
            return Err(Failure(format!(
                "{}: the output would overwrite the input program; choose another -o",
                o.display()
            )));
        }
    }
    let out_name = output
        .as_ref()
        .map_or("-".to_string(), |p| p.display().to_string());
    let report = Report {
        program: path.display().to_string(),
        output: out_name.clone(),
        dialect: d.name.clone(),
        source: &src,
        sidecar: &side,
        models: &models,
        corrected: &corrected,
    };
    let mut reports = Vec::new();
    for r in &args.report {
        if same_file(r, path) {
            return Err(Failure(format!(
                "{}: a report would overwrite the input program",
                r.display()
            )));
        }
        reports.push((
            r.clone(),
            report.render_for(r, Color::Never).map_err(Failure)?,
        ));
    }
    let s = report.summary();
    let mut summary = format!(
        "{}: {} hole(s), {} corrected by {}; largest {:.4} {u}, mean {:.4} {u}; {} flagged\n",
        path.display(),
        s.holes,
        s.corrected,
        report.models_in_words(),
        s.max_correction,
        s.mean_correction,
        s.flagged,
        u = s.units
    );
    if s.holes == 0 {
        summary = format!(
            "{}: no drill points found; the output is the input\n",
            path.display()
        );
    }
    for w in &corrected.warnings {
        summary.push_str(&format!("  warning: {}\n", w.message));
    }
    summary.push_str(&format!("  wrote {out_name}"));
    for (r, _) in &reports {
        summary.push_str(&format!(", {}", r.display()));
    }
    summary.push('\n');
    let json = serde_json::json!({
        "program": path.display().to_string(),
        "status": "ok",
        "output": out_name,
        "holes": s.holes,
        "corrected": s.corrected,
        "max_correction": holecomp::report::round6(s.max_correction),
        "mean_correction": holecomp::report::round6(s.mean_correction),
        "flagged": s.flagged,
        "units": s.units,
        "reports": reports.iter().map(|(r, _)| r.display().to_string()).collect::<Vec<_>>(),
        "warnings": corrected.warnings.iter().map(|w| w.message.clone()).collect::<Vec<_>>(),
    });
    let diff = args.print_diff.then(|| {
        let color = match args.color {
            ColorWhen::Always => Color::Always,
            ColorWhen::Never => Color::Never,
            ColorWhen::Auto if std::io::stdout().is_terminal() => Color::Always,
            ColorWhen::Auto => Color::Never,
        };
        report.diff(color)
    });
    Ok(Planned {
        output,
        program: corrected.output,
        reports,
        summary,
        json,
        diff,
    })
}

/// Writes a plan atomically.
pub fn write(p: &Planned) -> Result<(), Failure> {
    let mut staged = Staged::new();
    if let Some(o) = &p.output {
        staged.add(o, &p.program)?;
    }
    for (path, bytes) in &p.reports {
        staged.add(path, bytes)?;
    }
    staged.commit()?;
    if p.output.is_none() {
        let mut out = std::io::stdout().lock();
        if let Err(e) = out.write_all(&p.program) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                return Err(Failure(format!(
                    "cannot write the corrected program to standard output: {e}"
                )));
            }
        }
    }
    if let Some(d) = &p.diff {
        let mut out = std::io::stdout().lock();
        if let Err(e) = out.write_all(d.as_bytes()).and_then(|_| out.flush()) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                return Err(Failure(format!(
                    "cannot write the diff to standard output: {e}"
                )));
            }
        }
    }
    Ok(())
}

/// `holecomp correct`.
pub fn run(args: &CorrectArgs) -> Result<i32, Failure> {
    let p = plan(args, None)?;
    write(&p)?;
    if !args.quiet {
        eprint!("{}", p.summary);
    }
    Ok(0)
}

/// `holecomp fit`.
pub fn fit(
    path: &Path,
    json: bool,
    grid_study: bool,
    threshold: Option<f64>,
) -> Result<i32, Failure> {
    let side = sidecar::load(path)?;
    let models = Models::fit(&side).map_err(Failure)?;
    let study = match (&side.axis, grid_study) {
        (Some(a), true) => {
            let opts = job::axis_options(a);
            let t = threshold.unwrap_or(a.grid_threshold);
            Some(
                holecomp::model::axis::grid_study(&a.tracker, &opts, t)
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
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_all(out.as_bytes()) {
        if e.kind() != std::io::ErrorKind::BrokenPipe {
            return Err(Failure(format!("cannot write the fit report: {e}")));
        }
    }
    Ok(0)
}
