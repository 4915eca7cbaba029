//! Batch throughput against `--jobs`: 64 generated Fanuc G81 programs of 20,000 holes
//! each, with the launch-container sidecar (bilinear + genetic gravity fit), corrected by
//! `holecomp batch` with one and with two worker threads. Run with
//! `cargo bench --bench batch` (the binary is the one cargo builds for the bench profile).
//! `HOLECOMP_BENCH_PROGRAMS` and `HOLECOMP_BENCH_HOLES` change the sizes.

use std::fs;
use std::path::Path;
use std::process::Command;
use std::time::{Duration, Instant};

const RUNS: usize = 3;

fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A program of `holes` holes on a grid inside the corner lattice (X 50..6950, Y 50..950).
fn program(i: usize, holes: usize) -> String {
    let cols = 200;
    let mut s = String::with_capacity(holes * 24);
    s.push_str(&format!(
        "%\nO{:04} (BENCH {i})\nN10 G21 G17 G40 G49 G80 G90\nN20 T1 M06\nN30 G54\nN40 S3000 M03\n",
        1000 + i
    ));
    s.push_str("G00 X100. Y100.\nG43 H01 Z50. M08\n");
    let off = (i % 10) as f64 * 0.5;
    for k in 0..holes {
        let x = 100.0 + (k % cols) as f64 * 33.5 + off;
        let y = 100.0 + (k / cols % 100) as f64 * 8.0 + off;
        if k == 0 {
            s.push_str(&format!("G99 G81 X{x:.3} Y{y:.3} Z-6. R2. F200.\n"));
        } else {
            s.push_str(&format!("X{x:.3} Y{y:.3}\n"));
        }
    }
    s.push_str("G80\nM30\n%\n");
    s
}

fn run(dir: &Path, jobs: usize) -> Duration {
    let t = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_holecomp"))
        .current_dir(dir)
        .args([
            "batch",
            "programs",
            "--sidecar",
            "launch-container.holecomp.toml",
            "--out-dir",
            "out",
            "--jobs",
            &jobs.to_string(),
        ])
        .output()
        .expect("run holecomp batch");
    let elapsed = t.elapsed();
    assert!(
        out.status.success(),
        "holecomp batch failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    elapsed
}

fn main() {
    let programs = env_usize("HOLECOMP_BENCH_PROGRAMS", 64);
    let holes = env_usize("HOLECOMP_BENCH_HOLES", 20_000);
    let tmp = tempfile::TempDir::new().expect("temp dir");
    let dir = tmp.path();
    let sample = Path::new(env!("CARGO_MANIFEST_DIR")).join("samples/launch-container");
    for f in [
        "launch-container.holecomp.toml",
        "launch-container.refs.csv",
    ] {
        fs::copy(sample.join(f), dir.join(f)).expect("copy the sample sidecar");
    }
    fs::create_dir(dir.join("programs")).expect("programs folder");
    let mut bytes = 0;
    for i in 0..programs {
        let text = program(i, holes);
        bytes += text.len();
        fs::write(dir.join(format!("programs/p{i:03}.nc")), text).expect("write program");
    }
    println!(
        "batch: {programs} programs x {holes} holes ({:.1} MB), {} CPU(s), best of {RUNS}",
        bytes as f64 / 1e6,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    // Warm the page cache and check it works.
    run(dir, 2);
    let mut base = None;
    for jobs in [1, 2] {
        let best = (0..RUNS).map(|_| run(dir, jobs)).min().unwrap();
        let secs = best.as_secs_f64();
        let speedup = base.map_or(1.0, |b: f64| b / secs);
        base.get_or_insert(secs);
        println!(
            "  --jobs {jobs}: {secs:7.3} s  {:8.1} programs/s  {:10.0} holes/s  speed-up {speedup:.2}x",
            programs as f64 / secs,
            (programs * holes) as f64 / secs
        );
    }
}
