//! Argument parsing and the commands.

mod batch;
mod correct;
mod stdout;
mod verify;

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use holecomp::dialect::Dialect;
use holecomp::interp;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Corrects the drill coordinates of NC programs for large aerospace structures, from
/// measured reference holes and the machine's measured positioning error.
#[derive(Parser, Debug)]
#[command(name = "holecomp", version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
enum HolesFormat {
    Table,
    Csv,
    Json,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
enum FitFormat {
    Text,
    Json,
}

/// When to colour the diff.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum ColorWhen {
    /// On a terminal.
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// Units named on the command line.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum UnitsArg {
    /// Millimetres (G21).
    Mm,
    /// Inches (G20).
    Inch,
}

/// How a program is read: options shared by `holes`, `check`, `correct` and `batch`.
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ReadArgs {
    /// Units of a program that has no units word (G20/G21) before its first move; without
    /// it the dialect's default (mm) is assumed, with a warning, and said in every report
    #[arg(long, value_enum, value_name = "mm|inch")]
    pub units: Option<UnitsArg>,
    /// Refuse a program that drills more holes than this
    #[arg(long, value_name = "N", default_value_t = holecomp::dialect::MAX_HOLES)]
    pub max_holes: usize,
}

impl ReadArgs {
    /// Applies the options to a dialect.
    pub fn apply(&self, d: &mut Dialect) {
        if let Some(u) = self.units {
            d.initial_units = match u {
                UnitsArg::Mm => holecomp::units::Units::Mm,
                UnitsArg::Inch => holecomp::units::Units::Inch,
            };
            d.units_stated = true;
        }
        d.max_holes = self.max_holes;
    }
}

/// Options of `correct`.
#[derive(clap::Args, Debug, Clone)]
pub struct CorrectArgs {
    /// The NC program
    pub program: PathBuf,
    /// The measurement sidecar (default: `<PROGRAM without extension>.holecomp.toml`)
    #[arg(long, value_name = "FILE")]
    pub sidecar: Option<PathBuf>,
    /// The corrected program; `-` for standard output (default: `<stem>.corrected.<ext>`)
    #[arg(short, long, value_name = "FILE")]
    pub output: Option<PathBuf>,
    /// A report to write; the format follows the extension: .diff, .md, .html, .json,
    /// .csv (repeatable). Report files are never coloured
    #[arg(long, value_name = "FILE")]
    pub report: Vec<PathBuf>,
    /// Print the unified diff of the correction to standard output (coloured per --color)
    #[arg(long)]
    pub print_diff: bool,
    /// Dialect: fanuc, haas, linuxcnc, sinumerik, heidenhain, or a dialect file (default: by extension)
    #[arg(long, value_name = "NAME|FILE")]
    pub dialect: Option<String>,
    /// Correct a program that already carries a holecomp stamp (the stamp is replaced)
    #[arg(long)]
    pub force: bool,
    /// No summary on standard error
    #[arg(short, long)]
    pub quiet: bool,
    /// Colour the diff of --print-diff: auto = when standard output is a terminal
    #[arg(long, value_enum, default_value_t = ColorWhen::Auto)]
    pub color: ColorWhen,
    /// How the program is read
    #[command(flatten)]
    pub read: ReadArgs,
    /// Refuse (exit 1, nothing written) when the job's verdict is at least this: `fail`
    /// (default: a check hole out of tolerance refuses), `warn` (a hard gate), `none`
    /// (write whatever the verdict; the reports still say it)
    #[arg(long, value_enum, value_name = "LEVEL", default_value_t = Deny::Fail)]
    pub deny: Deny,
}

/// Which verdict refuses a job.
#[derive(Clone, Copy, Debug, ValueEnum, PartialEq, Eq)]
pub enum Deny {
    /// `warn` and `fail` refuse.
    Warn,
    /// `fail` refuses.
    Fail,
    /// Nothing refuses.
    None,
}

impl Deny {
    /// Whether a verdict of `level` is refused.
    pub fn refuses(self, level: holecomp::verdict::Level) -> bool {
        use holecomp::verdict::Level;
        match self {
            Deny::Warn => level >= Level::Warn,
            Deny::Fail => level >= Level::Fail,
            Deny::None => false,
        }
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// List every drill point the interpreter finds: index, line, cycle, absolute X Y Z R
    Holes {
        /// The NC program
        program: PathBuf,
        /// Output format
        #[arg(long, value_enum, default_value_t = HolesFormat::Table)]
        format: HolesFormat,
        /// Dialect: fanuc, haas, linuxcnc, sinumerik, heidenhain, or a dialect file (default: by extension)
        #[arg(long, value_name = "NAME|FILE")]
        dialect: Option<String>,
        /// How the program is read
        #[command(flatten)]
        read: ReadArgs,
    },
    /// Parse and interpret only; report every problem with file:line:column (exit 1 on error)
    Check {
        /// The NC program
        program: PathBuf,
        /// Dialect: fanuc, haas, linuxcnc, sinumerik, heidenhain, or a dialect file (default: by extension)
        #[arg(long, value_name = "NAME|FILE")]
        dialect: Option<String>,
        /// How the program is read
        #[command(flatten)]
        read: ReadArgs,
    },
    /// The main job: read PROGRAM and its sidecar, fit the models, write the corrected
    /// program and the reports
    Correct(CorrectArgs),
    /// `correct` for many programs (files, or folders searched recursively), in parallel:
    /// a failure fails only its program, the others are written; a summary at the end
    Batch(batch::BatchArgs),
    /// Fit the models of a sidecar alone and print the fit report
    Fit {
        /// The sidecar (`*.holecomp.toml`)
        sidecar: PathBuf,
        /// Output format
        #[arg(long, value_enum, default_value_t = FitFormat::Text)]
        format: FitFormat,
        /// Add the grid-length study of the axis tracker grid
        #[arg(long)]
        grid_study: bool,
        /// Largest acceptable mean residual of the grid study, in the sidecar's units
        /// (default: `[axis] grid_threshold`, else 0.02 mm)
        #[arg(long, value_name = "LENGTH")]
        grid_threshold: Option<f64>,
    },
    /// Check that a corrected program is holecomp's correction of its original with its
    /// measurements: every hash against the stamp, then the correction recomputed and
    /// compared byte for byte (exit 0 verified, 1 not, naming the line or the file)
    Verify(verify::VerifyArgs),
    /// Print shell completions
    Completions {
        /// The shell
        shell: clap_complete::Shell,
    },
    /// Print the man page (roff)
    Man,
}

/// Something that stops a command: the message is complete and says what to do.
#[derive(Debug)]
pub struct Failure(pub String);

impl<E: std::fmt::Display> From<E> for Failure {
    fn from(e: E) -> Self {
        Failure(e.to_string())
    }
}

/// Runs the command line; returns the exit status.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    if let Some(msg) = usage_error(&cli.command) {
        to_stderr(&format!(
            "error: {msg}\n\nFor more information, try '--help'.\n"
        ));
        return 2;
    }
    let result = match cli.command {
        Command::Holes {
            program,
            format,
            dialect,
            read,
        } => holes(&program, format, dialect.as_deref(), &read),
        Command::Check {
            program,
            dialect,
            read,
        } => check(&program, dialect.as_deref(), &read),
        Command::Correct(args) => correct::run(&args),
        Command::Batch(args) => batch::run(&args),
        Command::Verify(args) => verify::run(&args),
        Command::Fit {
            sidecar,
            format,
            grid_study,
            grid_threshold,
        } => correct::fit(
            &sidecar,
            format == FitFormat::Json,
            grid_study,
            grid_threshold,
        ),
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "holecomp", &mut out);
            to_stdout(&out, "the completions").map(|_| 0)
        }
        Command::Man => {
            let man = clap_mangen::Man::new(Cli::command());
            let mut out = Vec::new();
            man.render(&mut out)
                .map_err(Failure::from)
                .and_then(|_| to_stdout(&out, "the man page"))
                .map(|_| 0)
        }
    };
    let code = match result {
        Ok(code) => code,
        Err(Failure(msg)) => {
            to_stderr(&format!("error: {}\n", msg.trim_end()));
            1
        }
    };
    // A message that could not reach standard error (closed, full) is a failure too.
    if code == 0 && STDERR_FAILED.load(Ordering::Relaxed) {
        1
    } else {
        code
    }
}

/// A usage error the argument parser cannot see (exit status 2, before anything is read):
/// a report format that does not exist, `--print-diff` with `-o -`, a dialect that is
/// neither a shipped name nor a file.
fn usage_error(command: &Command) -> Option<String> {
    let dialect = |spec: &Option<String>| -> Option<String> {
        let s = spec.as_deref()?;
        match holecomp::io::read::dialect(s) {
            Err(e @ holecomp::dialect::DialectError::Unknown(_)) => {
                Some(format!("--dialect {s}: {e}"))
            }
            _ => None,
        }
    };
    match command {
        Command::Holes { dialect: d, .. } | Command::Check { dialect: d, .. } => dialect(d),
        Command::Correct(args) => {
            if args.print_diff && args.output.as_deref().is_some_and(|o| o.as_os_str() == "-") {
                return Some(
                    "--print-diff and -o - would both write to standard output; write the program to a file, or the diff with --report FILE.diff"
                        .to_string(),
                );
            }
            if let Some(r) = args
                .report
                .iter()
                .find(|r| !holecomp::report::known_format(r))
            {
                return Some(format!(
                    "--report {}: unknown report format; name a file ending in {}",
                    r.display(),
                    holecomp::report::FORMATS_IN_WORDS
                ));
            }
            dialect(&args.dialect)
        }
        Command::Batch(args) => batch::usage_error(args).or_else(|| dialect(&args.dialect)),
        _ => None,
    }
}

/// Set when a message could not be written to standard error.
static STDERR_FAILED: AtomicBool = AtomicBool::new(false);

/// Writes a message to standard error. Standard error closed or full cannot be reported
/// anywhere, but it makes the exit status 1 (never a panic, as `eprint!` would).
pub fn to_stderr(text: &str) {
    let mut err = std::io::stderr().lock();
    if err
        .write_all(text.as_bytes())
        .and_then(|_| err.flush())
        .is_err()
    {
        STDERR_FAILED.store(true, Ordering::Relaxed);
    }
}

/// Writes `what` to standard output and flushes it: a closed pipe or a full disk is a
/// failure naming `what` (exit status 1), never a silent success.
pub fn to_stdout(bytes: &[u8], what: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    out.write_all(bytes)
        .and_then(|_| out.flush())
        .map_err(|e| stdout_failure(what, &e))
}

/// The failure of a write of `what` to standard output.
pub fn stdout_failure(what: &str, e: &std::io::Error) -> Failure {
    Failure(format!(
        "cannot write {what} to standard output: {}",
        holecomp::io::reason(e)
    ))
}

/// Reads a program, naming the file in the error.
pub fn read_program(path: &Path) -> Result<Vec<u8>, Failure> {
    if path.is_dir() {
        return Err(Failure(format!(
            "cannot read program {}: it is a folder, not a program; to correct every program in it, run `holecomp batch {}`",
            path.display(),
            path.display()
        )));
    }
    holecomp::io::read::program(path).map_err(|e| {
        Failure(format!(
            "cannot read program {}: {}",
            path.display(),
            holecomp::io::reason(&e)
        ))
    })
}

/// The dialect for a program: `--dialect` or by extension.
pub fn dialect_for(path: &Path, spec: Option<&str>) -> Result<Dialect, Failure> {
    match spec {
        Some(s) => holecomp::io::read::dialect(s).map_err(Failure::from),
        None => Ok(Dialect::for_path(path)),
    }
}

/// The Klartext front end of a program: a point table corrected on its own, or a `.h`
/// program with the point tables it selects, read from beside it (a table that cannot
/// be read is refused by the interpreter at its `SEL PATTERN`).
/// `--units` (the dialect's units when stated) is checked against the program's
/// `BEGIN PGM` line or the table's BEGIN line.
pub fn klartext_front(
    path: &Path,
    src: &[u8],
    d: &Dialect,
) -> Box<dyn holecomp::correct::FrontEnd> {
    use holecomp::heidenhain;
    let units = d.units_stated.then_some(d.initial_units);
    if heidenhain::is_table_path(path) {
        Box::new(heidenhain::PointTable { units })
    } else {
        Box::new(heidenhain::Program {
            tables: klartext_tables(path, src),
            units,
        })
    }
}

/// The files of the point tables a Klartext program selects: beside the program.
pub fn klartext_table_paths(path: &Path, src: &[u8]) -> Vec<PathBuf> {
    let dir = path.parent().unwrap_or(Path::new("."));
    holecomp::heidenhain::tables_used(src)
        .iter()
        .map(|name| dir.join(holecomp::heidenhain::program::table_file_name(name)))
        .collect()
}

/// The point tables a Klartext program selects, read from the program's folder.
pub fn klartext_tables(path: &Path, src: &[u8]) -> holecomp::heidenhain::Tables {
    holecomp::heidenhain::tables_used(src)
        .into_iter()
        .zip(klartext_table_paths(path, src))
        .filter_map(|(name, file)| std::fs::read(file).ok().map(|b| (name, b)))
        .collect()
}

/// Every hole of a program and its diagnostics, through its front end.
fn program_holes(
    path: &Path,
    src: &[u8],
    d: &Dialect,
) -> (
    Vec<holecomp::interp::DrillPoint>,
    Vec<holecomp::syntax::Diagnostic>,
) {
    use holecomp::heidenhain;
    if !heidenhain::is_klartext(d) {
        let (h, out) = interp::holes(src, d);
        return (h, out.diagnostics);
    }
    if heidenhain::is_table_path(path) {
        heidenhain::table_holes_stated(src, d.units_stated.then_some(d.initial_units))
    } else {
        let stated = d.units_stated.then_some(d.initial_units);
        let r = heidenhain::program::run_stated(src, &klartext_tables(path, src), stated, None);
        (r.holes, r.diagnostics)
    }
}

/// Prints the diagnostics of a program to standard error.
pub fn print_diagnostics(path: &Path, src: &[u8], diags: &[holecomp::syntax::Diagnostic]) {
    let text =
        holecomp::syntax::diagnostic::render_all(&path.display().to_string(), src, diags, 50);
    to_stderr(&text);
}

fn holes(
    path: &Path,
    format: HolesFormat,
    dialect: Option<&str>,
    read: &ReadArgs,
) -> Result<i32, Failure> {
    let src = read_program(path)?;
    let mut d = dialect_for(path, dialect)?;
    read.apply(&mut d);
    // A word-address program's CSV is made as its holes are found (no list kept), and
    // written as it is made where standard output can take it back or keeps nothing.
    let streamed = matches!(format, HolesFormat::Csv) && !holecomp::heidenhain::is_klartext(&d);
    if streamed {
        match stdout::Stdout::now() {
            stdout::Stdout::File { file, start } => {
                return holes_csv_written(path, &src, &d, file, Some(start))
            }
            stdout::Stdout::Null(file) => return holes_csv_written(path, &src, &d, file, None),
            stdout::Stdout::Held => {}
        }
    }
    let (holes, listed, diagnostics) = if streamed {
        let (text, out) = holecomp::report::listing::csv(&src, &d);
        (Vec::new(), Some(text), out.diagnostics)
    } else {
        let (holes, diagnostics) = program_holes(path, &src, &d);
        (holes, None, diagnostics)
    };
    let errors = diagnostics
        .iter()
        .any(|g| g.severity == holecomp::syntax::Severity::Error);
    if errors {
        print_diagnostics(path, &src, &diagnostics);
        return Err(nothing_listed(path));
    }
    let text = listed.unwrap_or_else(|| {
        holecomp::report::listing::holes(
            &holes,
            &d,
            match format {
                HolesFormat::Table => holecomp::report::listing::Format::Table,
                HolesFormat::Csv => holecomp::report::listing::Format::Csv,
                HolesFormat::Json => holecomp::report::listing::Format::Json,
            },
        )
        .into_bytes()
    });
    print_diagnostics(path, &src, &diagnostics);
    to_stdout(&text, "the listing")?;
    Ok(0)
}

/// `holes --format csv` of a word-address program, written to standard output (`file`)
/// as it is made: a regular file ending at `start` bytes, cut back there if the program
/// is refused or a write fails, or `/dev/null` (`start` none).
fn holes_csv_written(
    path: &Path,
    src: &[u8],
    d: &Dialect,
    mut file: std::fs::File,
    start: Option<u64>,
) -> Result<i32, Failure> {
    let (out, written) = holecomp::report::listing::csv_to(src, d, &file);
    let refused = out.has_errors();
    // What was written is taken back (if anything was).
    let mut left = None;
    if let (true, Some(start)) = (refused || written.is_err(), start) {
        let grown = file.metadata().map_or(true, |m| m.len() != start);
        if grown {
            left = stdout::cut_back(&mut file, start).err();
        }
    }
    print_diagnostics(path, src, &out.diagnostics);
    if let (Some(e), Some(start)) = (left, start) {
        return Err(Failure(format!(
            "{}: {}; the listing written to standard output could not be taken back ({}): its file holds a partial listing after its first {start} bytes: delete what follows them",
            path.display(),
            if refused { "the program was refused" } else { "the listing could not be written" },
            holecomp::io::reason(&e)
        )));
    }
    if refused {
        return Err(nothing_listed(path));
    }
    written.map_err(|e| stdout_failure("the listing", &e))?;
    Ok(0)
}

/// The refusal of `holes` for a program with errors.
fn nothing_listed(path: &Path) -> Failure {
    Failure(format!(
        "{}: the program was refused; nothing listed",
        path.display()
    ))
}

/// Sees every block and keeps nothing: `check` needs only the counts of the outcome, so
/// a large program costs no memory per hole.
struct Ignore;

impl interp::Observer for Ignore {
    // Reads no tokens: the usual block is lexed without them.
    const TOKENS: bool = false;
    fn block(&mut self, _: &interp::BlockView<'_>) {}
}

fn check(path: &Path, dialect: Option<&str>, read: &ReadArgs) -> Result<i32, Failure> {
    let src = read_program(path)?;
    let mut d = dialect_for(path, dialect)?;
    read.apply(&mut d);
    let out = if holecomp::heidenhain::is_klartext(&d) {
        let (h, diagnostics) = program_holes(path, &src, &d);
        interp::Outcome {
            diagnostics,
            holes: h.len(),
            ..interp::Outcome::default()
        }
    } else {
        interp::run(&src, &d, &mut Ignore)
    };
    print_diagnostics(path, &src, &out.diagnostics);
    let errors = out
        .diagnostics
        .iter()
        .filter(|d| d.severity == holecomp::syntax::Severity::Error)
        .count();
    let warnings = out.diagnostics.len() - errors;
    if errors > 0 {
        to_stderr(&format!(
            "{}: {errors} error(s), {warnings} warning(s); the program would be refused\n",
            path.display()
        ));
        return Ok(1);
    }
    if out.holes == 0 {
        to_stderr(&format!(
            "{}: no drill points found (dialect {}); nothing to correct\n",
            path.display(),
            d.name
        ));
    } else {
        to_stderr(&format!(
            "{}: ok, {} drill point(s), {warnings} warning(s) (dialect {})\n",
            path.display(),
            out.holes,
            d.name
        ));
    }
    Ok(0)
}

#[cfg(test)]
mod tests {
    use super::Deny;
    use holecomp::verdict::Level;

    #[test]
    fn deny_refuses_from_its_level_up() {
        for (deny, refused) in [
            (Deny::Warn, [false, true, true]),
            (Deny::Fail, [false, false, true]),
            (Deny::None, [false, false, false]),
        ] {
            let got = [Level::Ok, Level::Warn, Level::Fail].map(|l| deny.refuses(l));
            assert_eq!(got, refused, "{deny:?}");
        }
    }
}
