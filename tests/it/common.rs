//! Shared helpers of the integration tests: the insta settings (snapshot folder set once),
//! the fixture and sample lists, the hand-computed hole CSVs and the synthetic correction.

use holecomp::dialect::Dialect;
use holecomp::interp::DrillPoint;
use holecomp::units::Units;
use std::fs;
use std::path::{Path, PathBuf};

/// The insta settings every snapshot test uses: snapshots live in the top-level
/// `snapshots/` folder, named without the module prefix.
pub fn snapshot_settings() -> insta::Settings {
    let mut s = insta::Settings::clone_current();
    s.set_snapshot_path("../../snapshots");
    s.set_prepend_module_to_snapshot(false);
    s.set_omit_expression(true);
    s
}

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A program with hand-computed holes.
#[derive(Clone, Debug)]
pub struct Program {
    /// `ok` or `sample`.
    pub kind: &'static str,
    /// The file stem.
    pub name: String,
    /// The program.
    pub path: PathBuf,
    /// The path relative to the repository root, with `/`.
    pub rel: String,
    /// The hand-computed CSV.
    pub csv: PathBuf,
}

impl Program {
    /// The program's bytes.
    pub fn src(&self) -> Vec<u8> {
        fs::read(&self.path).unwrap_or_else(|e| panic!("{}: {e}", self.path.display()))
    }

    /// The dialect that follows from the extension (`haas-*.nc`: the haas dialect,
    /// which `--dialect haas` selects on the command line).
    pub fn dialect(&self) -> Dialect {
        dialect_of(&self.path)
    }

    /// A LinuxCNC program (rs274 can run it).
    pub fn is_ngc(&self) -> bool {
        self.path.extension().and_then(|e| e.to_str()) == Some("ngc")
    }
}

fn is_program(p: &Path) -> bool {
    matches!(
        p.extension().and_then(|e| e.to_str()),
        Some("nc" | "ngc" | "mpf")
    )
}

fn rel(p: &Path) -> String {
    p.strip_prefix(root())
        .unwrap_or(p)
        .to_string_lossy()
        .replace('\\', "/")
}

fn sorted_dir(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .flatten()
        .map(|e| e.path())
        .collect();
    v.sort();
    v
}

/// Every `tests/data/ok` program beside its `NAME.holes.csv`.
pub fn ok_fixtures() -> Vec<Program> {
    let out = programs_with_holes("ok");
    assert!(out.len() >= 25, "only {} ok fixtures found", out.len());
    out
}

/// A file holecomp itself writes beside a sample with its default names: the corrected
/// program (`NAME.corrected.EXT`) or a report `NAME.EXT` in a report format (the README's
/// first command writes these). The sample helpers ignore them.
pub fn is_holecomp_output(p: &Path, name: &str) -> bool {
    let file = p.file_name().unwrap_or_default().to_string_lossy();
    if file.contains(".corrected.") || file.ends_with(".corrected") {
        return true;
    }
    let Some(ext) = file.strip_prefix(&format!("{name}.")) else {
        return false;
    };
    matches!(
        ext,
        "diff" | "patch" | "md" | "html" | "htm" | "json" | "csv"
    )
}

/// The files a sample folder `samples/NAME/` may hold besides holecomp's own outputs:
/// the program, its sidecar, its hand-computed hole list and the CSVs the sidecar names.
/// Returns every other file, so a test can name it.
pub fn unexpected_sample_files(dir: &Path) -> Vec<PathBuf> {
    let name = dir.file_name().unwrap().to_string_lossy().into_owned();
    let sidecar = dir.join(format!("{name}.holecomp.toml"));
    let named: Vec<String> = fs::read_to_string(&sidecar)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            let v = v.split('#').next().unwrap_or("");
            (k.trim() == "csv").then(|| v.trim().trim_matches('"').to_string())
        })
        .collect();
    sorted_dir(dir)
        .into_iter()
        .filter(|p| {
            let file = p.file_name().unwrap().to_string_lossy().into_owned();
            let expected = (is_program(p) && p.file_stem().unwrap().to_string_lossy() == name)
                || file == format!("{name}.holecomp.toml")
                || file == format!("{name}.holes.expected.csv")
                // A Klartext sample: its program, its point table and the table's list.
                || file == format!("{name}.h")
                || file == format!("{name}.pnt")
                || file == format!("{name}.pnt.holes.expected.csv")
                || named.iter().any(|n| dir.join(n) == *p);
            !expected && !is_holecomp_output(p, &name)
        })
        .collect()
}

/// Every `samples/NAME/NAME.EXT` beside its `NAME.holes.expected.csv`.
pub fn samples() -> Vec<Program> {
    samples_in(&root())
}

/// [`samples`] of a copy of the repository at `base`.
pub fn samples_in(base: &Path) -> Vec<Program> {
    let mut out = Vec::new();
    for dir in sorted_dir(&base.join("samples")) {
        if !dir.is_dir() {
            continue;
        }
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let progs: Vec<PathBuf> = sorted_dir(&dir)
            .into_iter()
            .filter(|p| is_program(p) && !is_holecomp_output(p, &name))
            .collect();
        // Heidenhain Klartext samples (`.h`) have their own tests (tests/it/heidenhain.rs).
        if progs.is_empty()
            && sorted_dir(&dir)
                .iter()
                .any(|p| p.extension().is_some_and(|e| e == "h"))
        {
            continue;
        }
        assert_eq!(
            progs.len(),
            1,
            "{}: expected one program, found {:?}",
            dir.display(),
            progs
        );
        let p = progs.into_iter().next().unwrap();
        let csv = dir.join(format!("{name}.holes.expected.csv"));
        assert!(csv.is_file(), "{} is missing", csv.display());
        out.push(Program {
            kind: "sample",
            rel: rel(&p),
            name,
            path: p,
            csv,
        });
    }
    assert!(out.len() >= 6, "only {} samples found", out.len());
    out
}

/// The dialect of a fixture: by extension, `haas-*.nc` the haas dialect.
pub fn dialect_of(path: &Path) -> Dialect {
    let haas = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with("haas-"));
    if haas {
        Dialect::builtin("haas").expect("shipped")
    } else {
        Dialect::for_path(path)
    }
}

/// Every `tests/data/realworld` program (written in the style of CAM posts and shop
/// habits) beside its hand-computed `NAME.holes.csv`.
pub fn realworld() -> Vec<Program> {
    let out = programs_with_holes("realworld");
    assert!(
        out.len() >= 8,
        "only {} realworld programs found",
        out.len()
    );
    out
}

/// Every ok fixture and every sample.
pub fn all_programs() -> Vec<Program> {
    let mut v = ok_fixtures();
    v.extend(realworld());
    v.extend(samples());
    v
}

/// A refused program and the `line:column` `err/README.md` gives for it.
#[derive(Clone, Debug)]
pub struct Refused {
    /// The file name.
    pub file: String,
    /// The program.
    pub path: PathBuf,
    /// The path relative to the repository root.
    pub rel: String,
    /// Expected 1-based line and column.
    pub at: (usize, usize),
}

/// Every `tests/data/err` program, with its row of the README table. Every program has a
/// row and every row a program.
pub fn err_fixtures() -> Vec<Refused> {
    let dir = root().join("tests/data/err");
    let readme = fs::read_to_string(dir.join("README.md")).expect("err/README.md");
    let mut table = std::collections::BTreeMap::new();
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 {
            continue;
        }
        let file = cells[1].trim_matches('`');
        let Some((l, c)) = cells[2].split_once(':') else {
            continue;
        };
        let (Ok(l), Ok(c)) = (l.parse::<usize>(), c.parse::<usize>()) else {
            continue;
        };
        assert!(
            table.insert(file.to_string(), (l, c)).is_none(),
            "{file} twice in err/README.md"
        );
    }
    let mut out = Vec::new();
    for p in sorted_dir(&dir) {
        if !is_program(&p) {
            continue;
        }
        let file = p.file_name().unwrap().to_string_lossy().into_owned();
        let at = table
            .remove(&file)
            .unwrap_or_else(|| panic!("{file} has no row in err/README.md"));
        out.push(Refused {
            file,
            rel: rel(&p),
            path: p,
            at,
        });
    }
    assert!(
        table.is_empty(),
        "err/README.md lists files that do not exist: {:?}",
        table.keys()
    );
    assert!(out.len() >= 30, "only {} err fixtures found", out.len());
    out
}

/// One row of a hand-computed `index,line,cycle,x,y,z,r` CSV.
#[derive(Clone, Debug, PartialEq)]
pub struct Expected {
    pub index: usize,
    pub line: u32,
    pub cycle: String,
    pub x: f64,
    pub y: f64,
    pub z: f64,
    pub r: f64,
}

/// Reads a hand-computed hole CSV (header `index,line,cycle,x,y,z,r`).
pub fn expected(csv: &Path) -> Vec<Expected> {
    let text = fs::read_to_string(csv).unwrap_or_else(|e| panic!("{}: {e}", csv.display()));
    let mut lines = text.lines();
    let header = lines.next().unwrap_or("").trim();
    assert_eq!(
        header,
        "index,line,cycle,x,y,z,r",
        "{}: unexpected header",
        csv.display()
    );
    let mut out = Vec::new();
    for (i, row) in lines.enumerate() {
        if row.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = row.split(',').map(str::trim).collect();
        assert_eq!(f.len(), 7, "{}: row {}: {row}", csv.display(), i + 2);
        let num = |k: usize| -> f64 {
            f[k].parse()
                .unwrap_or_else(|_| panic!("{}: row {}: bad field {}", csv.display(), i + 2, k))
        };
        out.push(Expected {
            index: f[0].parse().expect("index"),
            line: f[1].parse().expect("line"),
            cycle: f[2].to_string(),
            x: num(3),
            y: num(4),
            z: num(5),
            r: num(6),
        });
    }
    out
}

/// The synthetic correction of the rewrite tests, in program units: a function of the
/// hole position, so every hole moves differently (mm figures, scaled for inch).
pub fn shift(h: &DrillPoint) -> [f64; 3] {
    let k = if h.units == Units::Inch {
        1.0 / 25.4
    } else {
        1.0
    };
    // The position terms use the hole in mm, so an inch hole moves like its mm twin.
    let (x, y) = (h.x / k, h.y / k);
    [
        k * (0.1 + x * 1e-3),
        k * (-0.05 + y * 2e-4 + x * 1e-4),
        k * (0.02 + x * 1e-5),
    ]
}

/// The round-trip check of every test: `got` (read back) is within half a unit of the
/// controller's resolution of `want`, by the rule the verifier uses.
pub fn within_half_unit(d: &Dialect, units: Units, got: f64, want: f64) -> bool {
    holecomp::rewrite::resolution::within_half_unit(got, want, d.min_decimals(units))
}

/// The holecomp binary built for the tests.
pub fn bin() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_holecomp"))
}

/// A copy of a sample folder in a temporary folder (outputs land there), without any
/// corrected program or report a developer left beside the sample.
pub fn sample_copy(name: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for e in fs::read_dir(root().join("samples").join(name)).unwrap() {
        let p = e.unwrap().path();
        if is_holecomp_output(&p, name) {
            continue;
        }
        fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    dir
}

/// The names of the files in `dir`, sorted.
pub fn files(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Whether a test that needs an external tool (rs274, chromium, root for a tmpfs or
/// `chattr +i`, `script`) must be skipped. A missing tool fails the test with `install`
/// (the command that provides it), so a skip is never silent; only
/// `HOLECOMP_SKIP_EXTERNAL=1` turns the failure into a skip, and then the notice is
/// printed outside libtest's capture (to the terminal when there is one).
#[track_caller]
pub fn external_tool_missing(tool: &str, install: &str) -> bool {
    if std::env::var("HOLECOMP_SKIP_EXTERNAL").as_deref() != Ok("1") {
        panic!(
            "{tool} is not available: {install} (or set HOLECOMP_SKIP_EXTERNAL=1 to skip the tests that need it)"
        );
    }
    let notice = format!(
        "notice: {tool} is not available; skipped because HOLECOMP_SKIP_EXTERNAL=1 ({install})\n"
    );
    let _ = std::io::Write::write_all(&mut std::io::stderr(), notice.as_bytes());
    if let Ok(mut tty) = fs::OpenOptions::new().write(true).open("/dev/tty") {
        let _ = std::io::Write::write_all(&mut tty, notice.as_bytes());
    }
    true
}

/// The refusals a move may honestly earn, because doing it would be unsafe (README,
/// "Inside a moved hole"): moving sideways, or starting a cycle, at the bottom of a hole
/// the correction moved; an arc starting where a moved hole left the tool (its shape
/// would change); a plunge whose position an arc reached; a plunge that a raised hole
/// before it would turn upwards; and, when holes at one XY move differently (`per_hole`),
/// an explicit hole whose position another hole reached. Only the properties on programs
/// generated without regard to these cases use it, and their share of checked moves
/// (below) counts a waived case as not checked.
pub fn honest_refusal(diags: &[holecomp::syntax::Diagnostic], per_hole: bool) -> bool {
    diags
        .iter()
        .filter(|d| d.severity == holecomp::syntax::Severity::Error)
        .all(|d| {
            d.message.contains("inside a corrected hole")
                || d.message.contains("reached by an arc")
                || d.message
                    .contains("an arc starts where a corrected hole left the tool")
                || d.message.contains("corrected plunge would not go down")
                || (per_hole && d.message.contains("not reached by a positioning move"))
        })
}

/// Checks a moved program's holes against their targets: the same count, each hole's
/// cycle and units kept, and X, Y, Z (and R, except for explicit drilling, whose plunge
/// starts wherever the tool is) within half a unit of the target. Returns how many holes were
/// checked whose target differs from where the program drilled them.
pub fn check_moved_holes(
    d: &Dialect,
    before: &[DrillPoint],
    after: &[DrillPoint],
    target: &dyn Fn(&DrillPoint) -> holecomp::rewrite::Target,
    shown: &str,
) -> Result<usize, String> {
    let dialect = &d.name;
    if before.len() != after.len() {
        return Err(format!(
            "{dialect}: {} holes became {}\n{shown}",
            before.len(),
            after.len()
        ));
    }
    let mut moved = 0;
    for (b, a) in before.iter().zip(after) {
        if b.cycle != a.cycle || b.units != a.units {
            return Err(format!(
                "{dialect}: hole {} was {:?} in {:?}, is {:?} in {:?}\n{shown}",
                b.index, b.cycle, b.units, a.cycle, a.units
            ));
        }
        let t = target(b);
        let mut axes = vec![(b.x, t.x, a.x), (b.y, t.y, a.y), (b.z, t.z, a.z)];
        if b.cycle != holecomp::interp::CycleId::Explicit {
            axes.push((b.r, t.r, a.r));
        }
        for (k, &(_, want, got)) in axes.iter().enumerate() {
            if !within_half_unit(d, b.units, got, want) {
                return Err(format!(
                    "{dialect}: hole {} axis {}: target {want}, found {got}\n{shown}",
                    b.index,
                    ["x", "y", "z", "r"][k]
                ));
            }
        }
        if axes
            .iter()
            .any(|&(was, want, _)| !within_half_unit(d, b.units, was, want))
        {
            moved += 1;
        }
    }
    Ok(moved)
}

/// The share of a move property's cases that checked at least one moved hole, per
/// dialect; [`MoveShare::require`] prints it (to the terminal too, so a plain
/// `cargo test` shows it) and fails below the given share.
#[derive(Default)]
pub struct MoveShare {
    counts: std::collections::BTreeMap<String, (usize, usize)>,
}

impl MoveShare {
    /// One case in `dialect`: whether it checked a moved hole.
    pub fn record(&mut self, dialect: &str, checked_a_move: bool) {
        let c = self.counts.entry(dialect.to_string()).or_default();
        c.0 += 1;
        c.1 += usize::from(checked_a_move);
    }

    /// Prints the shares and fails when any dialect's is below `min` (0..1).
    pub fn require(&self, property: &str, dialects: &[&str], min: f64) {
        let mut lines = Vec::new();
        let mut low = Vec::new();
        for d in dialects {
            let (n, m) = self.counts.get(*d).copied().unwrap_or_default();
            let share = if n == 0 { 0.0 } else { m as f64 / n as f64 };
            lines.push(format!(
                "{property}: {d}: {m} of {n} cases checked a moved hole ({:.0} %)",
                100.0 * share
            ));
            if share < min {
                low.push(d.to_string());
            }
        }
        let text = lines.join("\n") + "\n";
        let _ = std::io::Write::write_all(&mut std::io::stderr(), text.as_bytes());
        if let Ok(mut tty) = fs::OpenOptions::new().write(true).open("/dev/tty") {
            let _ = std::io::Write::write_all(&mut tty, text.as_bytes());
        }
        assert!(
            low.is_empty(),
            "{property}: fewer than {:.0} % of the cases checked a moved hole in {low:?}:\n{text}",
            100.0 * min
        );
    }
}

/// A generated program for dialect `d`: `{REP}` becomes its repeat-count letter (`K`
/// on Fanuc, `L` on LinuxCNC and Haas), since a repeat word a dialect does not know is
/// an error on a cycle block.
pub fn with_repeat_word(src: &[u8], d: &holecomp::dialect::Dialect) -> Vec<u8> {
    let rep = d
        .repeat_word
        .map_or("K".to_string(), |c| (c as char).to_string());
    String::from_utf8_lossy(src)
        .replace("{REP}", &rep)
        .into_bytes()
}

/// Every program of the folder `tests/data/KIND` beside its hand-computed
/// `NAME.holes.csv` (which must exist).
fn programs_with_holes(kind: &'static str) -> Vec<Program> {
    let dir = root().join("tests/data").join(kind);
    sorted_dir(&dir)
        .into_iter()
        .filter(|p| is_program(p))
        .map(|p| {
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let csv = dir.join(format!("{name}.holes.csv"));
            assert!(csv.is_file(), "{} has no {}", p.display(), csv.display());
            Program {
                kind,
                rel: rel(&p),
                name,
                path: p,
                csv,
            }
        })
        .collect()
}

/// One `correct` job on a shipped sample, in memory, with paths relative to the
/// repository root (the tests' working folder) so that reports name the same paths
/// everywhere.
pub struct SampleJob {
    /// `samples/NAME/PROGRAM`.
    pub rel: String,
    pub src: Vec<u8>,
    pub dialect: Dialect,
    pub sidecar: holecomp::sidecar::Sidecar,
    pub models: holecomp::correct::Models,
    pub corrected: holecomp::correct::Corrected,
}

impl SampleJob {
    /// Reads, fits and corrects `samples/NAME/PROGRAM` with its own sidecar.
    pub fn new(name: &str, program: &str) -> SampleJob {
        let rel = format!("samples/{name}/{program}");
        let path = PathBuf::from(&rel);
        let src = fs::read(root().join(&path)).unwrap();
        let dialect = Dialect::for_path(&path);
        let sidecar = holecomp::sidecar::load(&path.with_extension("holecomp.toml"))
            .unwrap_or_else(|e| panic!("{rel}: {e}"));
        let models = holecomp::correct::Models::fit(&sidecar).unwrap();
        let corrected =
            holecomp::correct::correct(&src, &dialect, &sidecar, &models, false).unwrap();
        SampleJob {
            rel,
            src,
            dialect,
            sidecar,
            models,
            corrected,
        }
    }

    /// The corrected program's name as `correct` gives it: `samples/NAME/STEM.corrected.EXT`.
    pub fn default_output(&self) -> String {
        let (stem, ext) = self.rel.rsplit_once('.').unwrap();
        format!("{stem}.corrected.{ext}")
    }

    /// The report in the format `ext` names (`diff`, `md`, `json`, `csv`, `html`), the
    /// corrected program under its default name.
    pub fn render(&self, ext: &str) -> String {
        render(&self.report(&self.default_output()), ext)
    }

    /// The job's report, its corrected program named `output`.
    pub fn report(&self, output: &str) -> holecomp::report::Report<'_> {
        holecomp::report::Report {
            program: self.rel.clone(),
            output: output.to_string(),
            dialect: self.dialect.name.clone(),
            source: &self.src,
            sidecar: &self.sidecar,
            models: &self.models,
            corrected: &self.corrected,
        }
    }
}

/// Runs `cmd` and requires exit status 0 (failing with its standard error); returns
/// its output.
#[track_caller]
pub fn run_ok(cmd: &mut std::process::Command) -> std::process::Output {
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Rewrites the CSV file at `path` row by row: a line of comma-separated numbers
/// becomes `row(numbers)` (without its line end), every other line (header, comment)
/// stays; each line ends with LF.
pub fn rewrite_number_rows(path: &Path, row: impl Fn(&[f64]) -> String) {
    rewrite_rows(path, |fields| {
        let v = fields
            .iter()
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<_>, _>>()
            .ok()?;
        Some(row(&v))
    });
}

/// Rewrites the CSV file at `path` line by line: a line whose comma-separated fields
/// `row` answers with `Some(text)` becomes that text, every other line stays; each line
/// ends with LF.
pub fn rewrite_rows(path: &Path, row: impl Fn(&[&str]) -> Option<String>) {
    let text = fs::read_to_string(path).unwrap();
    let out: String = text
        .lines()
        .map(|l| {
            let fields: Vec<&str> = l.split(',').collect();
            row(&fields).unwrap_or_else(|| l.to_string()) + "\n"
        })
        .collect();
    fs::write(path, out).unwrap();
}

/// The JSON file at `path`, parsed.
#[track_caller]
pub fn read_json(path: impl AsRef<Path>) -> serde_json::Value {
    let path = path.as_ref();
    let text = fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_slice(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Runs `cmd` and requires exit status 1 (a refusal or failure; failing with its
/// standard error otherwise); returns its standard error.
#[track_caller]
pub fn run_refused(cmd: &mut std::process::Command) -> String {
    let out = cmd.output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(1), "{err}");
    err
}

/// A report rendered as the `correct` command renders it for an output named `*.{ext}`
/// (`json`, `csv`, `md`, `html`): through the one public entry, `Report::render_for`.
#[track_caller]
pub fn render(r: &holecomp::report::Report<'_>, ext: &str) -> String {
    let bytes = r
        .render_for(
            Path::new(&format!("report.{ext}")),
            holecomp::report::diff::Color::Never,
        )
        .unwrap_or_else(|e| panic!("{ext}: {e}"));
    String::from_utf8(bytes).unwrap()
}

/// Runs the holecomp binary in `dir`: exit status (-1 when killed), standard output,
/// standard error.
pub fn run_in(dir: &Path, args: &[&str]) -> (i32, String, String) {
    let out = bin().current_dir(dir).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Replaces the first `from` in the file at `path`, which must contain it.
#[track_caller]
pub fn edit(path: &Path, from: &str, to: &str) {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains(from), "{} has no `{from}`", path.display());
    fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// The launch-container sidecar text, extrapolating outside its corner lattice and its
/// supports and without a practical limit (1e6; the default is 10 mm), so that any
/// program that drills gets corrected: the setup of the property tests and the fuzz
/// regressions, as the fuzz targets have it (`fuzz/fuzz_targets/common.rs`).
fn extrapolating_without_limit(sidecar: &str) -> String {
    let text = sidecar
        .replace("outside = \"refuse\"", "outside = \"extrapolate\"")
        .replace("[gravity]\n", "[gravity]\noutside = \"extrapolate\"\n")
        .replace("max_correction = 4.0", "max_correction = 1.0e6");
    assert!(
        text.contains("outside = \"extrapolate\"\nspan_axis") && text.contains("1.0e6"),
        "the sample sidecar changed: {text}"
    );
    text
}

/// [`extrapolating_without_limit`] of the launch-container sample, loaded and fitted once.
pub fn extrapolating_launch_container(
) -> &'static (holecomp::sidecar::Sidecar, holecomp::correct::Models) {
    static S: std::sync::OnceLock<(holecomp::sidecar::Sidecar, holecomp::correct::Models)> =
        std::sync::OnceLock::new();
    S.get_or_init(|| {
        let p = root().join("samples/launch-container/launch-container.holecomp.toml");
        let text = extrapolating_without_limit(&fs::read_to_string(&p).unwrap());
        let side = holecomp::sidecar::parse(&text, &p).unwrap();
        let models = holecomp::correct::Models::fit(&side).unwrap();
        (side, models)
    })
}

/// [`run_in`], requiring exit status 0 (failing with its standard error otherwise):
/// standard output and standard error.
#[track_caller]
pub fn ok_in(dir: &Path, args: &[&str]) -> (String, String) {
    let (code, out, err) = run_in(dir, args);
    assert_eq!(code, 0, "{args:?}: {err}");
    (out, err)
}

/// [`run_in`], requiring a refusal: exit status 1 and the folder holding the same files
/// as before; standard error.
#[track_caller]
pub fn refused_in(dir: &Path, args: &[&str]) -> String {
    let before = files(dir);
    let (code, out, err) = run_in(dir, args);
    assert_eq!(code, 1, "{args:?}: {out}{err}");
    assert_eq!(files(dir), before, "{args:?}: nothing may be written");
    err
}

/// Requires `text` to contain each of `needles`, failing with the first one missing and
/// the whole text.
#[track_caller]
pub fn assert_mentions(text: &str, needles: &[&str]) {
    for n in needles {
        assert!(text.contains(n), "no `{n}` in:\n{text}");
    }
}
