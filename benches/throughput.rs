//! Throughput benchmark (not a test). Its input is a generated 1,000,000-hole Fanuc
//! program (about 18 MB: one G81 block, then `X123.456 Y789.012` continuation blocks);
//! its peer is the `gcode` crate (0.7) parsing the same text into its AST.
//!
//! Phases: `peer` (`gcode::parse`, summing every literal X so nothing is optimised away),
//! `parse` (the lossless token tree), `check` (what `holecomp check` does after reading
//! the file: interpret with an observer that keeps nothing, render the diagnostics),
//! `holes` (interpret and keep the drill points), `holes-csv` (`holes --format csv >
//! /dev/null`, as the issue measures it: the CSV listing made as the holes are found and
//! written in pieces through one reused buffer, as the command does), `holes-csv-file`
//! (the same into a file: `> listing.csv`), `holes-csv-mem` (held whole in memory, as the
//! command does for a pipe or a terminal; the 1M listing's sha256 is checked once per
//! child, outside the timed runs), `rewrite` (the identity rewrite: no patch, so
//! number formatting is not measured) and `correct` (the 1000 x 1000 grid of
//! `benches/support/grid.rs`, 5 mm pitch, four-corner bilinear sidecar, every hole moved:
//! fit, rewrite, read-back and the `.diff` report; its input is the grid program, about
//! 8 MB).
//!
//! Each phase runs in a fresh child process of this binary, `RUNS` times, reporting its
//! best time; the children are started in rounds (every phase once per round), and each
//! figure is the median over the rounds. The ratios against the peer come from other
//! children that alternate the peer's parse and the phase on the same input (`correct`:
//! the grid program), so both see the same load: the median of the per-pair ratios, then
//! the median over the rounds; the same ratio of CPU times (user and system, read with
//! `getrusage`) follows in brackets, and the `cpu s` column is a child's best CPU time:
//! both move less than the wall clock when other work shares the cores. A child resets
//! its peak-memory mark (`/proc/self/clear_refs`) after generating the input, so its
//! `VmHWM` is the input it holds plus what the phase needs. A scaling table runs
//! `check` and `holes-csv` at 10k, 100k and 1M holes (nanoseconds per hole).
//!
//! Run with `cargo bench --bench throughput`; `HOLECOMP_BENCH_ROUNDS` (default 5) sets
//! the rounds, `HOLECOMP_BENCH_PHASES` (comma-separated) picks phases.

#[path = "support/grid.rs"]
mod grid;

use holecomp::correct::{DiffSink, Job, Models, Output, Sinks};
use holecomp::dialect::Dialect;
use holecomp::interp::{self, BlockView, Observer};
use holecomp::rewrite::{apply, rewrite, Target};
use holecomp::syntax::parse;
use std::hint::black_box;
use std::process::Command;
use std::time::Instant;

const HOLES: usize = 1_000_000;
const RUNS: usize = 3;
const PHASES: [&str; 10] = [
    "peer",
    "parse",
    "check",
    "holes",
    "holes-csv",
    "holes-csv-file",
    "holes-csv-mem",
    "run",
    "rewrite",
    "correct",
];
/// Rows and columns of the issue-10 grid.
const GRID: usize = 1000;
/// sha256 of the corrected grid program and of its `.diff` (a/grid.nc, b/grid.corrected.nc,
/// 3 lines of context, no colour).
const GRID_OUTPUT_SHA256: &str = "fc325c890c9bb6c563f688a0d3d07d491a90a70b9792cbf797617b0d6e43558e";
const GRID_DIFF_SHA256: &str = "d5e5ea196edf0b8ea462b92a8387173e2e15b295a79aacada4398fd7ad76ead6";
/// sha256 of the `holes --format csv` listing of the 1M-hole program, as holecomp wrote
/// it before the listing's speed work (2026-12-15, 90a9446).
const HOLES_CSV_SHA256: &str = "e16c53a63eee022c60c21b13f26045e551e3230e72da8fcf96920a4cbea69708";
/// Hole counts of the scaling table.
const SCALING: [usize; 3] = [10_000, 100_000, 1_000_000];

/// A Fanuc program: one G81 block, then continuation blocks `X123.456 Y789.012`.
fn program(holes: usize) -> Vec<u8> {
    let mut s = String::with_capacity(holes * 19 + 200);
    s.push_str("%\nO1000 (THROUGHPUT)\nG21 G17 G90 G80\nG0 X0. Y0. Z50.\n");
    s.push_str("G99 G81 X0.000 Y0.000 Z-6. R2. F200.\n");
    for i in 1..holes {
        let x = (i % 1000) as f64 * 0.899 + 100.0;
        let y = (i / 1000) as f64 * 0.899 + 100.0;
        s.push_str(&format!("X{x:.3} Y{y:.3}\n"));
    }
    s.push_str("G80\nG0 Z50.\nM30\n%\n");
    s.into_bytes()
}

/// Counts holes and blocks without keeping them.
#[derive(Default)]
struct Counter {
    holes: usize,
    blocks: usize,
}

impl Observer for Counter {
    fn block(&mut self, view: &BlockView<'_>) {
        self.holes += view.holes.len();
        self.blocks += 1;
    }
}

/// Keeps nothing and reads no tokens, as `holecomp check` does.
struct Ignore;

impl Observer for Ignore {
    const TOKENS: bool = false;
    fn block(&mut self, _: &BlockView<'_>) {}
}

fn status_kb(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with(field))?
        .split_whitespace()
        .nth(1)?
        .parse()
        .ok()
}

/// Resets the peak-memory mark to the memory in use now (Linux 4.0 and later).
fn reset_peak() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The `gcode` crate's parse of the program, summing every literal X.
fn peer(src: &[u8]) -> usize {
    let text = std::str::from_utf8(src).expect("the program is ASCII");
    let program = gcode::parse(text).expect("the peer parses the program");
    let mut sum = 0.0f64;
    let mut x = |letter: char, value: &gcode::Value| {
        if let (true, gcode::Value::Literal(v)) = (letter == 'X', value) {
            sum += f64::from(*v);
        }
    };
    for block in &program.blocks {
        for w in &block.word_addresses {
            x(w.letter, &w.value);
        }
        for code in &block.codes {
            if let gcode::Code::General(g) = code {
                for a in &g.args {
                    x(a.letter, &a.value);
                }
            }
        }
    }
    program.blocks.len() + sum as usize
}

/// Runs one phase once, returning a check value (holes or bytes) so nothing is optimized
/// away.
fn phase(name: &str, src: &[u8], d: &Dialect) -> usize {
    match name {
        "peer" => peer(src),
        "parse" => {
            let tree = parse(src, &d.lex);
            tree.tokens.len()
        }
        "check" => {
            let out = interp::run(src, d, &mut Ignore);
            let text =
                holecomp::syntax::diagnostic::render_all("big.nc", src, &out.diagnostics, 50);
            assert!(!out.has_errors() && text.is_empty(), "{text}");
            out.holes + text.len()
        }
        "holes" => {
            let (holes, out) = interp::holes(src, d);
            assert!(!out.has_errors(), "{:?}", &out.diagnostics[..1]);
            holes.len()
        }
        "holes-csv" => {
            // As `holes --format csv > /dev/null` does (the measure): the rows
            // written in pieces as the holes are found, through one reused buffer.
            let null = std::fs::OpenOptions::new()
                .write(true)
                .open("/dev/null")
                .expect("/dev/null");
            let (out, written) = holecomp::report::listing::csv_to(src, d, null);
            assert!(!out.has_errors());
            written.expect("listing written") as usize
        }
        "holes-csv-file" => {
            // As `holes --format csv > listing.csv` does: the same pieces, into a file.
            let file = std::fs::File::create(listing_path()).expect("listing file");
            let (out, written) = holecomp::report::listing::csv_to(src, d, file);
            assert!(!out.has_errors());
            written.expect("listing written") as usize
        }
        "holes-csv-mem" => {
            // As `holes --format csv | …` does: the listing held whole (nothing may reach
            // a pipe before the program is known to have no error).
            let (text, out) = holecomp::report::listing::csv(src, d);
            assert!(!out.has_errors());
            text.len()
        }
        "run" => {
            let mut c = Counter::default();
            let out = interp::run(src, d, &mut c);
            assert!(!out.has_errors());
            assert!(c.blocks > 0);
            c.holes
        }
        "rewrite" => {
            let rw = rewrite(src, d, Target::of);
            assert!(rw.patches.is_empty());
            let out = apply(src, &rw.patches).expect("no overlap");
            assert_eq!(out.len(), src.len());
            rw.holes + out.len()
        }
        "correct" => {
            let dir = tempfile::tempdir().expect("temp dir");
            let (out, diff) = correct_grid(src, d, dir.path());
            out + diff
        }
        _ => panic!("unknown phase {name}"),
    }
}

/// The `correct` phase as `holecomp correct grid.nc --report grid.diff` runs it: the
/// corrected program and its `.diff` streamed into staging files in `dir` during the
/// walk, read back, committed. Returns the sizes of the two files.
fn correct_grid(src: &[u8], d: &Dialect, dir: &std::path::Path) -> (usize, usize) {
    let side = holecomp::sidecar::load(&grid::sidecar(dir, GRID)).expect("sidecar");
    let models = Models::fit(&side).expect("fit");
    let (out_path, diff_path) = (dir.join("grid.corrected.nc"), dir.join("grid.diff"));
    let mut staged = holecomp::io::Staged::new();
    let mut out = staged.open(&out_path).expect("stage the program");
    let mut diff = staged.open(&diff_path).expect("stage the diff");
    let job = Job {
        records: false,
        ..Job::new(d, &side, &models)
    };
    let mut scratch = holecomp::io::spill::scratch_file;
    let sinks = Sinks {
        output: &mut out as &mut dyn Output,
        diffs: vec![DiffSink {
            to: &mut diff,
            old_name: "a/grid.nc".into(),
            new_name: "b/grid.corrected.nc".into(),
            color: holecomp::report::diff::Color::Never,
        }],
        scratch: Some(&mut scratch),
    };
    // The job reads its output back and refuses it unless every hole is within half a
    // unit of its target.
    let c = job.run(src, sinks).expect("the grid corrects");
    assert_eq!(c.tally.moved, GRID * GRID, "every hole moves");
    staged.finish(out).expect("program staged");
    staged.finish(diff).expect("diff staged");
    staged.commit().expect("commit");
    let len = |p: &std::path::Path| std::fs::metadata(p).map_or(0, |m| m.len() as usize);
    (len(&out_path), len(&diff_path))
}

/// Speed work keeps every output byte-identical: the corrected grid program and its
/// `.diff`, as holecomp wrote them before (2026-12-15, 4b95fc0). Checked once per child,
/// outside the timed runs.
fn check_grid(src: &[u8], d: &Dialect) {
    let dir = tempfile::tempdir().expect("temp dir");
    correct_grid(src, d, dir.path());
    let read = |n: &str| std::fs::read(dir.path().join(n)).expect("the committed file");
    assert_eq!(
        holecomp::correct::sha256(&read("grid.corrected.nc")),
        GRID_OUTPUT_SHA256,
        "the corrected 1M program changed"
    );
    assert_eq!(
        holecomp::correct::sha256(&read("grid.diff")),
        GRID_DIFF_SHA256,
        "the 1M program's .diff changed"
    );
}

/// Untimed, before each run of a phase: the last run's listing file is removed, as the
/// shell has emptied `listing.csv` before `holes --format csv > listing.csv` starts (the
/// run would otherwise pay for dropping the last run's 53 MB from the page cache).
fn before_run(name: &str) {
    if name == "holes-csv-file" {
        let _ = std::fs::remove_file(listing_path());
    }
}

/// The file the `holes-csv-file` phase writes its listing to (one per child).
fn listing_path() -> std::path::PathBuf {
    std::env::temp_dir().join(format!("holecomp-bench-{}.csv", std::process::id()))
}

/// CPU time of this process so far (user and system, all threads), in seconds: less
/// disturbed by other work on a shared machine than the wall clock.
#[cfg(target_os = "linux")]
fn cpu_seconds() -> f64 {
    // SAFETY: `getrusage` only writes the struct it is given, which is plain data.
    let mut u: libc::rusage = unsafe { std::mem::zeroed() };
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut u) } != 0 {
        return f64::NAN;
    }
    let t = |v: libc::timeval| v.tv_sec as f64 + v.tv_usec as f64 * 1e-6;
    t(u.ru_utime) + t(u.ru_stime)
}

#[cfg(not(target_os = "linux"))]
fn cpu_seconds() -> f64 {
    f64::NAN
}

/// The child: generates the input, runs the phase `RUNS` times, prints one line.
fn child(name: &str, holes: usize) {
    let src = if name == "correct" {
        grid::program(GRID)
    } else {
        program(holes)
    };
    let d = Dialect::builtin("fanuc").unwrap();
    let reset = reset_peak();
    let base = status_kb("VmRSS:").unwrap_or(0);
    let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
    let mut check = 0;
    for _ in 0..RUNS {
        before_run(name);
        let (t, cpu) = (Instant::now(), cpu_seconds());
        check = black_box(phase(name, black_box(&src), &d));
        best = best.min(t.elapsed().as_secs_f64());
        best_cpu = best_cpu.min(cpu_seconds() - cpu);
    }
    let peak = status_kb("VmHWM:").unwrap_or(0);
    if name == "correct" {
        check_grid(&src, &d);
    }
    if name.starts_with("holes-csv") && holes == HOLES {
        // Outside the timed runs: the listing is byte for byte what it was.
        let text = if name == "holes-csv-file" {
            std::fs::read(listing_path()).expect("the listing written")
        } else {
            // What the pieces of `holes-csv` are, written one after the other.
            let mut whole = Vec::new();
            let (_, written) = holecomp::report::listing::csv_to(&src, &d, &mut whole);
            written.expect("listing written");
            if name == "holes-csv-mem" {
                assert_eq!(holecomp::report::listing::csv(&src, &d).0, whole);
            }
            whole
        };
        assert_eq!(
            holecomp::correct::sha256(&text),
            HOLES_CSV_SHA256,
            "the 1M program's CSV listing changed"
        );
    }
    if name == "holes-csv-file" {
        let _ = std::fs::remove_file(listing_path());
    }
    println!(
        "RESULT {name} {} {best} {base} {peak} {check} {} {best_cpu}",
        src.len(),
        u8::from(reset)
    );
}

/// The pairing child: runs the peer and `name` alternately on the same input, `RUNS`
/// times each, and prints the median of the per-pair ratios (peer time / phase time).
/// The `correct` phase is paired with the peer's parse of the grid program it corrects.
fn pair_child(name: &str, holes: usize) {
    let src = if name == "correct" {
        grid::program(GRID)
    } else {
        program(holes)
    };
    let d = Dialect::builtin("fanuc").unwrap();
    let (mut ratios, mut cpu_ratios) = (Vec::new(), Vec::new());
    for _ in 0..RUNS {
        let (t, cpu) = (Instant::now(), cpu_seconds());
        black_box(peer(black_box(&src)));
        let (peer_s, peer_cpu) = (t.elapsed().as_secs_f64(), cpu_seconds() - cpu);
        before_run(name);
        let (t, cpu) = (Instant::now(), cpu_seconds());
        black_box(phase(name, black_box(&src), &d));
        ratios.push(peer_s / t.elapsed().as_secs_f64());
        cpu_ratios.push(peer_cpu / (cpu_seconds() - cpu));
    }
    println!("PAIR {name} {} {}", median(ratios), median(cpu_ratios));
}

/// One child's figures.
#[derive(Clone, Copy)]
struct Figures {
    size: f64,
    secs: f64,
    /// Best CPU time of the runs (user and system).
    cpu: f64,
    base_kb: f64,
    peak_kb: f64,
    reset: bool,
}

/// Runs `name` in a fresh child pinned to one CPU where `taskset` exists.
fn run_child(name: &str, holes: usize) -> Option<Figures> {
    let exe = std::env::current_exe().expect("own path");
    let holes = holes.to_string();
    let args = ["--phase", name, "--holes", &holes];
    let out = Command::new("taskset")
        .args(["-c", "0"])
        .arg(&exe)
        .args(args)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .or_else(|| Command::new(&exe).args(args).output().ok())
        .expect("run the phase");
    let text = String::from_utf8_lossy(&out.stdout);
    let Some(line) = text.lines().find(|l| l.starts_with("RESULT ")) else {
        eprintln!("{name}: failed:\n{}", String::from_utf8_lossy(&out.stderr));
        return None;
    };
    let f: Vec<&str> = line.split_whitespace().collect();
    Some(Figures {
        size: f[2].parse().ok()?,
        secs: f[3].parse().ok()?,
        cpu: f.get(8).and_then(|c| c.parse().ok()).unwrap_or(f64::NAN),
        base_kb: f[4].parse().ok()?,
        peak_kb: f[5].parse().ok()?,
        reset: f[7] == "1",
    })
}

/// Runs the pairing child of `name`, returning its median ratios (wall clock, CPU time).
fn run_pair(name: &str) -> Option<(f64, f64)> {
    let exe = std::env::current_exe().expect("own path");
    let out = Command::new("taskset")
        .args(["-c", "0"])
        .arg(&exe)
        .args(["--pair", name])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .or_else(|| Command::new(&exe).args(["--pair", name]).output().ok())?;
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text.lines().find(|l| l.starts_with("PAIR "))?;
    let mut f = line.split_whitespace().skip(2).map(|v| v.parse().ok());
    Some((f.next()??, f.next().flatten().unwrap_or(f64::NAN)))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--pair") {
        pair_child(&args[i + 1], HOLES);
        return;
    }
    if let Some(i) = args.iter().position(|a| a == "--phase") {
        let holes = args
            .iter()
            .position(|a| a == "--holes")
            .and_then(|j| args.get(j + 1)?.parse().ok())
            .unwrap_or(HOLES);
        child(&args[i + 1], holes);
        return;
    }
    let rounds: usize = std::env::var("HOLECOMP_BENCH_ROUNDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(5)
        .max(1);
    let picked = std::env::var("HOLECOMP_BENCH_PHASES").ok();
    let phases: Vec<&str> = PHASES
        .iter()
        .copied()
        .filter(|p| {
            picked
                .as_deref()
                .is_none_or(|s| s.split(',').any(|q| q == *p))
        })
        .collect();
    println!(
        "holecomp throughput: {HOLES} holes, Fanuc G81 continuation blocks; best of {RUNS} per child, median of {rounds} rounds, one core"
    );
    let mut got: Vec<Vec<Figures>> = vec![Vec::new(); phases.len()];
    for _ in 0..rounds {
        for (i, name) in phases.iter().enumerate() {
            if let Some(f) = run_child(name, HOLES) {
                got[i].push(f);
            }
        }
    }
    println!(
        "{:<14} {:>9} {:>10} {:>9} {:>10} {:>11} {:>12}",
        "phase", "MB/s", "median s", "cpu s", "peak MB", "peak/input", "phase MB"
    );
    let mut secs = Vec::new();
    for (name, figs) in phases.iter().zip(&got) {
        let Some(first) = figs.first() else { continue };
        let s = median(figs.iter().map(|f| f.secs).collect());
        let cpu = median(figs.iter().map(|f| f.cpu).collect());
        let peak = median(figs.iter().map(|f| f.peak_kb).collect());
        let base = median(figs.iter().map(|f| f.base_kb).collect());
        secs.push((*name, s));
        println!(
            "{name:<14} {:>9.1} {:>10.4} {:>9.4} {:>10.1} {:>10.2}x {:>12.1}{}",
            first.size / 1e6 / s,
            s,
            cpu,
            peak * 1024.0 / 1e6,
            peak * 1024.0 / first.size,
            (peak - base) * 1024.0 / 1e6,
            if first.reset {
                ""
            } else {
                "  (peak not reset: includes the generator)"
            }
        );
    }
    // Ratios against the peer: each from a child that alternates the peer and the phase
    // on the same input (the same load), the median over the rounds.
    if phases.contains(&"peer") {
        for name in phases.iter().filter(|p| **p != "peer") {
            let pairs: Vec<(f64, f64)> = (0..rounds).filter_map(|_| run_pair(name)).collect();
            let what = if *name == "correct" {
                "the peer's parse time of the grid program it corrects"
            } else {
                "the peer's parse speed"
            };
            println!(
                "{name:<14} {:>6.2}x {what} (median of {} rounds of {RUNS} alternating runs; CPU time {:.2}x)",
                median(pairs.iter().map(|p| p.0).collect()),
                rounds,
                median(pairs.iter().map(|p| p.1).collect()),
            );
        }
    }
    if let Some(ch) = secs.iter().find(|s| s.0 == "check").map(|s| s.1) {
        for name in ["holes-csv", "holes-csv-file", "holes-csv-mem"] {
            if let Some(csv) = secs.iter().find(|s| s.0 == name).map(|s| s.1) {
                println!("{name:<14} {:>6.2}x the time of check", csv / ch);
            }
        }
    }
    // Scaling: per-hole cost of check and holes-csv from 10k to 1M holes.
    if picked.is_none() || std::env::var("HOLECOMP_BENCH_SCALING").is_ok() {
        println!(
            "{:<14} {:>12} {:>12} {:>12}",
            "ns/hole", "10k", "100k", "1M"
        );
        for name in ["check", "holes-csv"] {
            let cells: Vec<f64> = SCALING
                .iter()
                .map(|&n| {
                    let v: Vec<f64> = (0..rounds)
                        .filter_map(|_| run_child(name, n))
                        .map(|f| f.secs)
                        .collect();
                    median(v) * 1e9 / n as f64
                })
                .collect();
            println!(
                "{name:<14} {:>12.1} {:>12.1} {:>12.1}   (1M / 100k: {:.2})",
                cells[0],
                cells[1],
                cells[2],
                cells[2] / cells[1]
            );
        }
    }
    println!(
        "input: {:.1} MB; goals (issue 12): check >= 10x the peer, peak <= 2x input; holes-csv <= 2x check; per-hole time at 1M within 1.3x of 100k",
        program(HOLES).len() as f64 / 1e6
    );
    println!(
        "correct: the {GRID} x {GRID} grid ({:.1} MB), four-corner fit + rewrite of every hole + read-back + .diff; goal: >= 1.0x the peer's parse time, peak <= 4x input",
        grid::program(GRID).len() as f64 / 1e6
    );
}
