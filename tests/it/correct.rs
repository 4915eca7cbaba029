//! The main job end to end: corrected samples (snapshots and re-parsed positions), the
//! stamp, limits, and refusals that must leave nothing on disk.

use crate::common::{
    bin, files, read_json, rewrite_number_rows, root, run_ok, run_refused, sample_copy,
    snapshot_settings,
};
use approx::{abs_diff_eq, assert_abs_diff_eq};
use holecomp::correct::{correct, Models};
use holecomp::dialect::Dialect;
use holecomp::report::{diff::Color, Report};
use std::fs;

fn run_sample(name: &str, program: &str) -> (String, String) {
    let dir = root().join("samples").join(name);
    let path = dir.join(program);
    let src = fs::read(&path).unwrap();
    let d = Dialect::for_path(&path);
    let side = holecomp::sidecar::load(&path.with_extension("holecomp.toml")).unwrap();
    let models = Models::fit(&side).unwrap();
    let c = correct(&src, &d, &side, &models, false).unwrap();
    // Re-parse: every hole is where the correction put it, within the resolution.
    let (after, out) = holecomp::interp::holes(&c.output, &d);
    assert!(!out.has_errors());
    assert_eq!(after.len(), c.holes.len());
    for (h, a) in c.holes.iter().zip(&after) {
        for (k, got) in [a.x, a.y, a.z, a.r].into_iter().enumerate() {
            assert!(
                crate::common::within_half_unit(&d, h.hole.units, got, h.corrected[k]),
                "{name} hole {} axis {k}: {got} vs {}",
                h.hole.index,
                h.corrected[k]
            );
        }
    }
    let rel = format!("samples/{name}/{program}");
    let report = Report {
        program: rel.clone(),
        output: {
            let (stem, ext) = rel.rsplit_once('.').unwrap();
            format!("{stem}.corrected.{ext}")
        },
        dialect: d.name.clone(),
        source: &src,
        sidecar: &side,
        models: &models,
        corrected: &c,
    };
    (
        String::from_utf8(c.output.clone()).unwrap(),
        report.diff(Color::Never),
    )
}

#[test]
fn corrected_samples_and_their_diffs() {
    for p in crate::common::samples() {
        let (name, program) = (&p.name, p.path.file_name().unwrap().to_str().unwrap());
        let (text, diff) = run_sample(name, program);
        assert!(text.contains("holecomp 0.1.0 program-sha256="));
        snapshot_settings().bind(|| {
            insta::assert_snapshot!(format!("corrected__{name}"), text.replace("\r\n", "\n"));
            insta::assert_snapshot!(format!("diff__{name}"), diff);
        });
    }
}

#[test]
fn zero_measured_error_leaves_every_coordinate_alone() {
    let dir = sample_copy("launch-container");
    let csv = dir.path().join("launch-container.refs.csv");
    let text = fs::read_to_string(&csv).unwrap();
    let mut out = String::new();
    for line in text.lines() {
        let f: Vec<&str> = line.split(',').collect();
        if f.len() == 8 && f[1] != "role" {
            out.push_str(&format!(
                "{},{},{},{},{},{},{},{}\n",
                f[0], f[1], f[2], f[3], f[4], f[2], f[3], f[4]
            ));
        } else {
            out.push_str(line);
            out.push('\n');
        }
    }
    fs::write(&csv, out).unwrap();
    // The exact solver: zero error gives a zero coefficient (theory would not).
    let toml = dir.path().join("launch-container.holecomp.toml");
    let t = fs::read_to_string(&toml)
        .unwrap()
        .replace("solver = \"genetic\"", "solver = \"exact\"");
    fs::write(&toml, t).unwrap();
    let program = dir.path().join("launch-container.nc");
    let st = bin()
        .arg("correct")
        .arg(&program)
        .arg("-q")
        .status()
        .unwrap();
    assert!(st.success());
    let before = fs::read(&program).unwrap();
    let after = fs::read(dir.path().join("launch-container.corrected.nc")).unwrap();
    // Only the stamp line was added.
    let b: Vec<&[u8]> = before.split(|&c| c == b'\n').collect();
    let a: Vec<&[u8]> = after
        .split(|&c| c == b'\n')
        .filter(|l| !l.starts_with(b"(holecomp "))
        .collect();
    assert_eq!(a, b);
}

#[test]
fn stamped_output_is_refused_unless_forced() {
    let dir = sample_copy("launch-container");
    let program = dir.path().join("launch-container.nc");
    assert!(bin()
        .arg("correct")
        .arg(&program)
        .arg("-q")
        .status()
        .unwrap()
        .success());
    let once = dir.path().join("launch-container.corrected.nc");
    let again = dir.path().join("again.nc");
    let err = run_refused(
        bin()
            .arg("correct")
            .arg(&once)
            .arg("--sidecar")
            .arg(dir.path().join("launch-container.holecomp.toml"))
            .arg("-o")
            .arg(&again),
    );
    assert!(
        err.contains("line 3") && err.contains("stamp") && err.contains("--force"),
        "{err}"
    );
    assert!(!again.exists());
    run_ok(
        bin()
            .arg("correct")
            .arg(&once)
            .arg("--sidecar")
            .arg(dir.path().join("launch-container.holecomp.toml"))
            .arg("-o")
            .arg(&again)
            .arg("--force")
            .arg("-q"),
    );
    let text = fs::read_to_string(&again).unwrap();
    assert_eq!(
        text.matches("(holecomp ").count(),
        1,
        "the stamp is replaced, not added"
    );
}

#[test]
fn corrections_over_the_limit_are_refused_naming_the_worst_holes() {
    let dir = sample_copy("launch-container");
    let toml = dir.path().join("launch-container.holecomp.toml");
    let t = fs::read_to_string(&toml)
        .unwrap()
        .replace("max_correction = 4.0", "max_correction = 1.0");
    fs::write(&toml, t).unwrap();
    let before = files(dir.path());
    // With a `.json` report the holes are kept; with a `.diff` alone the program and the
    // diff are streamed into their staging files during the walk, which the refusal
    // must drop. The refusal is the same.
    let mut refusals = Vec::new();
    for report in ["r.json", "r.diff"] {
        let err = run_refused(
            bin()
                .arg("correct")
                .arg(dir.path().join("launch-container.nc"))
                .arg("--report")
                .arg(dir.path().join(report)),
        );
        assert!(
            err.contains("max_correction = 1") && err.contains("hole ") && err.contains("(line "),
            "{err}"
        );
        assert!(err.contains("nothing was written"), "{err}");
        assert_eq!(
            files(dir.path()),
            before,
            "{report}: nothing may be written"
        );
        refusals.push(err);
    }
    assert_eq!(refusals[0], refusals[1]);
}

#[test]
fn sidecar_errors_write_nothing_and_name_the_problem() {
    let cases: [(&str, &str, &str, &[&str]); 5] = [
        (
            "launch-container.holecomp.toml",
            "outside = \"refuse\"",
            "outside = \"refuse\"\ncolour = 1",
            &["colour", "known"],
        ),
        (
            "launch-container.holecomp.toml",
            "units = \"mm\"",
            "units = \"furlong\"",
            &["units"],
        ),
        (
            "launch-container.holecomp.toml",
            "csv = \"launch-container.refs.csv\"",
            "csv = \"missing.csv\"",
            &["missing.csv"],
        ),
        (
            "launch-container.refs.csv",
            "C2,corner",
            "C1,corner",
            &["C1", "line"],
        ),
        (
            "launch-container.refs.csv",
            "C2,corner,6950.000",
            "C2,corner,NaN",
            &["refs.csv:5:11:", "`x_mm`"],
        ),
    ];
    for (file, from, to, needles) in cases {
        let dir = sample_copy("launch-container");
        let p = dir.path().join(file);
        let t = fs::read_to_string(&p).unwrap();
        assert!(t.contains(from), "{file}: {from}");
        fs::write(&p, t.replacen(from, to, 1)).unwrap();
        let before = files(dir.path());
        let out = bin()
            .arg("correct")
            .arg(dir.path().join("launch-container.nc"))
            .arg("--report")
            .arg(dir.path().join("r.diff"))
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{to}");
        let err = String::from_utf8_lossy(&out.stderr);
        for n in needles {
            assert!(err.contains(n), "{to}: `{n}` not in {err}");
        }
        assert_eq!(files(dir.path()), before, "{to}: nothing may be written");
    }
}

#[test]
fn refused_program_writes_nothing() {
    let dir = sample_copy("launch-container");
    let p = dir.path().join("launch-container.nc");
    let t = fs::read_to_string(&p)
        .unwrap()
        .replacen("G99 G81", "G68 X0. Y0. R1.\r\nG99 G81", 1);
    fs::write(&p, t).unwrap();
    let before = files(dir.path());
    let out = bin().arg("correct").arg(&p).output().unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("launch-container.nc:") && err.contains("G68"),
        "{err}"
    );
    assert_eq!(files(dir.path()), before);
}

/// A sidecar that enables no model would give a `*.corrected.*` that is the input: it is
/// refused, and nothing is written.
#[test]
fn a_sidecar_that_enables_no_model_is_refused() {
    let dir = sample_copy("launch-container");
    fs::write(
        dir.path().join("launch-container.holecomp.toml"),
        "units = \"mm\"\n[reference_holes]\ncsv = \"launch-container.refs.csv\"\n",
    )
    .unwrap();
    let before = files(dir.path());
    let p = dir.path().join("launch-container.nc");
    for extra in [&["-o", "-"][..], &["--report", "x.diff"][..]] {
        let out = bin().arg("correct").arg(&p).args(extra).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.contains("the sidecar enables no model"), "{err}");
        assert!(err.contains("nothing was written"), "{err}");
        assert!(out.stdout.is_empty());
        assert_eq!(files(dir.path()), before);
    }
}

#[test]
fn output_never_overwrites_the_input() {
    let dir = sample_copy("launch-container");
    let p = dir.path().join("launch-container.nc");
    let before = fs::read(&p).unwrap();
    let out = bin()
        .arg("correct")
        .arg(&p)
        .arg("-o")
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("would overwrite the program"));
    assert_eq!(fs::read(&p).unwrap(), before);
}

#[test]
fn write_failure_leaves_no_partial_file() {
    let dir = sample_copy("launch-container");
    let ro = dir.path().join("ro");
    fs::create_dir(&ro).unwrap();
    let mut perm = fs::metadata(&ro).unwrap().permissions();
    perm.set_readonly(true);
    fs::set_permissions(&ro, perm).unwrap();
    // Root ignores read-only folders; a missing folder fails for everyone.
    let target = dir.path().join("no-such-folder").join("out.nc");
    let err = run_refused(
        bin()
            .arg("correct")
            .arg(dir.path().join("launch-container.nc"))
            .arg("-o")
            .arg(&target),
    );
    assert!(
        err.contains("cannot write") && err.contains("out.nc"),
        "{err}"
    );
    assert!(!target.exists());
    assert!(!files(dir.path())
        .iter()
        .any(|f| f.starts_with(".holecomp-")));
}

#[test]
fn fit_reports_every_solver_and_the_grid_study() {
    let out = bin()
        .arg("fit")
        .arg(root().join("samples/launch-container/launch-container.holecomp.toml"))
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for s in [
        "average",
        "least-squares",
        "genetic",
        "exact",
        "theory",
        "check",
    ] {
        assert!(text.contains(s), "{s} missing:\n{text}");
    }
    let out = bin()
        .arg("fit")
        .arg(root().join("samples/fuselage-joint/fuselage-joint.holecomp.toml"))
        .arg("--grid-study")
        .arg("--format")
        .arg("json")
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["grid_study"].is_object(), "{v}");
    assert_eq!(v["schema_version"], holecomp::report::json::SCHEMA_VERSION);
}

#[test]
fn inch_program_with_a_mm_sidecar_moves_by_the_converted_amount() {
    // The sidecar is in mm; the program in inch. Every corner measured 0.254 mm (0.01 in)
    // off in X and 0.127 mm (0.005 in) in Z: the bilinear surface moves every hole by
    // exactly that, written in inch with four decimals.
    let dir = sample_copy("inch-plate");
    let corners = [(0.0, 0.0), (8.0, 0.0), (8.0, 5.0), (0.0, 5.0)];
    let mut csv = String::from("id,role,x,y,z,mx,my,mz\n");
    for (k, (x, y)) in corners.iter().enumerate() {
        let (x, y) = (x * 25.4, y * 25.4);
        csv.push_str(&format!("C{k},corner,{x},{y},0,{},{y},0.127\n", x + 0.254));
    }
    fs::write(dir.path().join("plate.refs.csv"), csv).unwrap();
    fs::write(
        dir.path().join("inch-plate.holecomp.toml"),
        "units = \"mm\"\n[reference_holes]\ncsv = \"plate.refs.csv\"\n[bilinear]\noutside = \"refuse\"\n",
    )
    .unwrap();
    run_ok(
        bin()
            .arg("correct")
            .arg(dir.path().join("inch-plate.nc"))
            .arg("-q"),
    );
    let text = fs::read_to_string(dir.path().join("inch-plate.corrected.nc")).unwrap();
    assert!(
        text.contains("G98 G83 X1.2600 Y0.7500 Z-0.6200 R0.1050 Q0.1500 F8.0"),
        "{text}"
    );
    assert!(
        text.contains("\nX2.5100\n") || text.contains("\r\nX2.5100\r\n"),
        "{text}"
    );
}

/// The grid of issue 10 at 60 x 60 holes (the 1000 x 1000 case runs in release in
/// `benches/throughput.rs`): every hole moves by a few tenths, the read-back accepts the
/// program, and every hole the correction moves by at least a unit is rewritten.
#[test]
fn the_issue_10_grid_corrects_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let n = 60;
    fs::write(dir.path().join("grid.nc"), crate::grid::program(n)).unwrap();
    crate::grid::sidecar(dir.path(), n);
    run_ok(
        bin()
            .current_dir(dir.path())
            .args(["correct", "grid.nc", "--report", "grid.json"]),
    );
    let json: serde_json::Value = read_json(dir.path().join("grid.json"));
    assert_eq!(json["summary"]["holes"], n * n);
    assert_eq!(json["summary"]["corrected"], n * n);
}

/// The launch-container sidecar without `[limits]` and with the errors (measured minus
/// nominal) written into the measured-position columns, the mistake of a first sidecar.
fn errors_in_the_position_columns(dir: &std::path::Path) {
    let toml = dir.join("launch-container.holecomp.toml");
    let text = fs::read_to_string(&toml).unwrap();
    fs::write(&toml, text.replace("[limits]\nmax_correction = 4.0\n", "")).unwrap();
    let csv = dir.join("launch-container.refs.csv");
    let rows: Vec<String> = fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            match f.get(2).and_then(|v| v.parse::<f64>().ok()) {
                Some(_) => {
                    let n = |i: usize| f[i].parse::<f64>().unwrap();
                    format!(
                        "{},{},{},{},{},{:.4},{:.4},{:.4}",
                        f[0],
                        f[1],
                        f[2],
                        f[3],
                        f[4],
                        n(5) - n(2),
                        n(6) - n(3),
                        n(7) - n(4)
                    )
                }
                None => l.to_string(),
            }
        })
        .collect();
    fs::write(&csv, rows.join("\n") + "\n").unwrap();
}

/// Without `[limits]` the 10 mm default applies: errors in the measured-position columns
/// are refused, naming the worst holes, the default setting, and what the columns hold.
#[test]
fn errors_in_the_position_columns_are_refused_by_the_default_limit() {
    let dir = sample_copy("launch-container");
    errors_in_the_position_columns(dir.path());
    let out = bin()
        .current_dir(dir.path())
        .args(["correct", "launch-container.nc", "--report", "lc.md"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("hold the measured positions of the holes, not their errors"),
        "{err}"
    );
    assert!(err.contains("nothing was written"), "{err}");
    let left = files(dir.path());
    assert!(
        !left.iter().any(|f| f.contains("corrected") || f == "lc.md"),
        "{left:?}"
    );
}

/// The default limit is 10 mm, in inch for an inch sidecar, and it is named when it
/// refuses.
#[test]
fn the_default_limit_is_ten_mm_and_is_named() {
    use holecomp::sidecar::{Limits, DEFAULT_MAX_CORRECTION_MM};
    use holecomp::units::Units;
    assert_eq!(DEFAULT_MAX_CORRECTION_MM, 10.0);
    let inch = Limits::default_in(Units::Inch).max_correction.unwrap();
    assert_abs_diff_eq!(inch, 10.0 / 25.4, epsilon = 1e-12);
    // A correction of 10.2 mm: the launch container moved as a whole by 10 mm more.
    let dir = sample_copy("launch-container");
    let toml = dir.path().join("launch-container.holecomp.toml");
    let text = fs::read_to_string(&toml).unwrap();
    fs::write(&toml, text.replace("[limits]\nmax_correction = 4.0\n", "")).unwrap();
    let csv = dir.path().join("launch-container.refs.csv");
    let rows: Vec<String> = fs::read_to_string(&csv)
        .unwrap()
        .lines()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            match f.get(5).and_then(|v| v.parse::<f64>().ok()) {
                Some(mx) => {
                    let mut g: Vec<String> = f.iter().map(|s| s.to_string()).collect();
                    g[5] = format!("{:.4}", mx + 10.0);
                    g.join(",")
                }
                None => l.to_string(),
            }
        })
        .collect();
    fs::write(&csv, rows.join("\n") + "\n").unwrap();
    let out = bin()
        .current_dir(dir.path())
        .args(["correct", "launch-container.nc"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "the default max_correction of 10 mm (the sidecar sets no [limits] max_correction)"
        ),
        "{err}"
    );
    assert!(err.contains("hole ") && err.contains("(line "), "{err}");
    // 10 mm in a 6.9 m span is no sign of swapped columns.
    assert!(!err.contains("not their errors"), "{err}");
}

/// No output names an input: the program, the sidecar, the CSV it reads or a dialect
/// file, spelled directly, through `..`, or through a hard link. Refused with exit 1,
/// naming both, before anything is written.
#[test]
fn no_output_may_name_an_input() {
    let dir = sample_copy("launch-container");
    let d = dir.path();
    fs::create_dir(d.join("sub")).unwrap();
    fs::copy(root().join("grammars/fanuc.toml"), d.join("my-fanuc.toml")).unwrap();
    fs::hard_link(d.join("launch-container.refs.csv"), d.join("linked.csv")).unwrap();
    let before: Vec<(String, Vec<u8>)> = files(d)
        .into_iter()
        .filter(|f| d.join(f).is_file())
        .map(|f| {
            let b = fs::read(d.join(&f)).unwrap();
            (f, b)
        })
        .collect();
    for (flag, target, input) in [
        ("-o", "launch-container.holecomp.toml", "the sidecar"),
        (
            "--report",
            "launch-container.refs.csv",
            "the reference-hole CSV",
        ),
        (
            "--report",
            "sub/../launch-container.refs.csv",
            "the reference-hole CSV",
        ),
        ("--report", "linked.csv", "the reference-hole CSV"),
        ("--report", "my-fanuc.toml.md", ""),
        ("-o", "launch-container.nc", "the program"),
        ("--report", "./launch-container.nc.diff", ""),
    ] {
        let mut cmd = bin();
        cmd.current_dir(d).args([
            "correct",
            "launch-container.nc",
            "--dialect",
            "my-fanuc.toml",
        ]);
        // A report name that is no input must pass; these two are only there to show
        // the check does not refuse by prefix.
        if input.is_empty() {
            cmd.args([flag, target, "-o", "out.nc"]);
            let out = cmd.output().unwrap();
            assert!(
                out.status.success(),
                "{target}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            fs::remove_file(d.join(target)).unwrap();
            fs::remove_file(d.join("out.nc")).unwrap();
            continue;
        }
        cmd.args([flag, target]);
        let out = cmd.output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{target}: {err}");
        assert!(
            err.contains(&format!("{target} would overwrite {input}"))
                && err.contains("nothing was written"),
            "{target}: {err}"
        );
    }
    let mut cmd = bin();
    let out = cmd
        .current_dir(d)
        .args([
            "correct",
            "launch-container.nc",
            "--dialect",
            "my-fanuc.toml",
            "-o",
            "my-fanuc.toml",
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("would overwrite the dialect file my-fanuc.toml"),
        "{err}"
    );
    for (f, b) in before {
        assert_eq!(fs::read(d.join(&f)).unwrap(), b, "{f} changed");
    }
    let mut now = files(d);
    now.retain(|f| d.join(f).is_file());
    assert!(
        !now.iter()
            .any(|f| f.contains("corrected") || f.starts_with(".holecomp")),
        "{now:?}"
    );
}

/// A program that switches G21 to G20: the summary converts every figure to the
/// sidecar's unit instead of averaging mm and inch (two holes of about 0.84 mm each).
#[test]
fn the_summary_of_a_program_switching_units_is_in_one_unit() {
    let dir = sample_copy("launch-container");
    let prog = "%\nO0001\nG21 G17 G90 G80\nG0 X0. Y0. Z50.\nG99 G81 X100. Y150. Z-6. R2. F200.\nG80\nG20\nG99 G81 X7.8740 Y5.9055 Z-0.2362 R0.0787 F8.\nG80\nM30\n%\n";
    let path = dir.path().join("mixed.nc");
    fs::write(&path, prog).unwrap();
    let d = Dialect::for_path(&path);
    let side = holecomp::sidecar::load(&dir.path().join("launch-container.holecomp.toml")).unwrap();
    let models = Models::fit(&side).unwrap();
    let c = correct(prog.as_bytes(), &d, &side, &models, false).unwrap();
    assert_ne!(c.holes[0].hole.units, c.holes[1].hole.units);
    let r = Report {
        program: "mixed.nc".into(),
        output: "-".into(),
        dialect: d.name.clone(),
        source: prog.as_bytes(),
        sidecar: &side,
        models: &models,
        corrected: &c,
    };
    let s = r.summary();
    assert_eq!(s.units, holecomp::units::Units::Mm);
    assert!(s.mean_correction > 0.8 && s.mean_correction < 0.9, "{s:?}");
    assert!(s.max_correction > 0.8 && s.max_correction < 0.9, "{s:?}");
    // The largest σ too: the inch hole's σ is counted in mm, not as a bare number.
    let sigma_mm: Vec<f64> = c
        .holes
        .iter()
        .map(|h| h.sigma * h.hole.units.factor_to(holecomp::units::Units::Mm))
        .collect();
    assert!(sigma_mm[1] > 0.0, "{sigma_mm:?}");
    let want = sigma_mm.iter().copied().fold(0.0, f64::max);
    assert!((s.max_sigma - want).abs() < 1e-12, "{s:?} {sigma_mm:?}");
}

/// The grid-length study of an inch sidecar says inch, never mm.
#[test]
fn the_grid_study_of_an_inch_tracker_is_labelled_inch() {
    let dir = sample_copy("fuselage-joint");
    let d = dir.path();
    rewrite_number_rows(&d.join("fuselage-joint.tracker.csv"), |v| {
        v.iter()
            .map(|x| format!("{:.6}", x / 25.4))
            .collect::<Vec<_>>()
            .join(",")
    });
    let toml = fs::read_to_string(d.join("fuselage-joint.holecomp.toml"))
        .unwrap()
        .replace("units = \"mm\"", "units = \"inch\"")
        .replace(
            "[500.0, 300.0, -100.0]",
            "[19.685039, 11.811024, -3.937008]",
        )
        .replace("max_correction = 1.0", "max_correction = 0.04");
    fs::write(d.join("fuselage-joint.holecomp.toml"), toml).unwrap();
    let out = bin()
        .current_dir(d)
        .args(["fit", "fuselage-joint.holecomp.toml", "--grid-study"])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let study = &text[text.find("grid-length study").expect("a grid study")..];
    assert!(study.contains("grid length inch"), "{study}");
    assert!(study.contains(" inch") && !study.contains(" mm"), "{study}");
    assert!(
        !study.contains("0.0007874015748"),
        "the threshold is rounded: {study}"
    );
}

/// Errors written into the tracker CSV's measured columns of an axis-only sidecar: the
/// default limit refuses and the message says those columns hold measured positions.
#[test]
fn tracker_errors_in_the_position_columns_get_the_hint() {
    let dir = sample_copy("fuselage-joint");
    let d = dir.path();
    rewrite_number_rows(&d.join("fuselage-joint.tracker.csv"), |v| {
        format!(
            "{},{},{},{:.4},{:.4},{:.4}",
            v[0],
            v[1],
            v[2],
            v[3] - v[0],
            v[4] - v[1],
            v[5] - v[2]
        )
    });
    let toml = fs::read_to_string(d.join("fuselage-joint.holecomp.toml")).unwrap();
    fs::write(
        d.join("fuselage-joint.holecomp.toml"),
        toml.replace("[limits]\nmax_correction = 1.0\n", "")
            .replace("outside = \"refuse\"", "outside = \"extrapolate\""),
    )
    .unwrap();
    let out = bin()
        .current_dir(d)
        .args(["correct", "fuselage-joint.ngc"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("hold the measured positions, not the errors"),
        "{err}"
    );
    assert!(!d.join("fuselage-joint.corrected.ngc").exists());
}

/// One hole of each sample whose sidecar enables only the bilinear surface, against an
/// independent computation (Python, from the refs CSV: corners form a rectangle, so
/// u = (x - x0)/(x1 - x0), v = (y - y0)/(y1 - y0), error = the bilinear blend of the four
/// corner errors measured - nominal, corrected = nominal + error; Z and R move by the same
/// tool-axis error, except the approach height of explicit drilling), and the words the
/// corrected program writes for it.
#[test]
fn the_small_samples_agree_with_an_independent_bilinear_computation() {
    // (sample, program, hole index, corrected x y z r, text the corrected program holds)
    let cases: [(&str, &str, usize, [f64; 4], &str); 4] = [
        (
            "explicit-drill",
            "explicit-drill.nc",
            5,
            [52.669935, 44.897063, -4.904773, 2.0],
            "G00 X52.670 Y44.897\nG00 Z2.\nG01 Z-4.905 F200.",
        ),
        (
            "inch-plate",
            "inch-plate.nc",
            7,
            [3.757938, 2.007780, -0.626675, 0.098325],
            "X3.7579 Y2.0078 Z-0.6267 R0.0983",
        ),
        (
            "incremental-repeat",
            "incremental-repeat.ngc",
            17,
            [62.305660, 70.252782, -3.392416, 1.107584],
            // Hole 16 at X37.307 (12.5 + 24.807), then +24.999; R is incremental from
            // the initial level Z10, Z from R.
            "G98 G91 G81 X24.807 Y0.241 R-8.881 Z-4.5 L1 F150\nX24.999 Y0.012 R-8.892\n",
        ),
        (
            "sinumerik-panel",
            "sinumerik-panel.mpf",
            16,
            [60.298271, 60.091847, -9.597631, 0.402369],
            // RFP -1.5 - 0.098, DP empty (DPR 8 keeps the depth below the surface).
            "MCALL CYCLE82(50, -1.598, 2, , 8, 0.5)\nN260 X60.298 Y60.092",
        ),
    ];
    for (name, program, i, want, text) in cases {
        let dir = root().join("samples").join(name);
        let path = dir.join(program);
        let src = fs::read(&path).unwrap();
        let d = Dialect::for_path(&path);
        let side = holecomp::sidecar::load(&path.with_extension("holecomp.toml")).unwrap();
        let models = Models::fit(&side).unwrap();
        let c = correct(&src, &d, &side, &models, false).unwrap();
        let h = &c.holes[i];
        for (k, w) in want.iter().enumerate() {
            assert!(
                abs_diff_eq!(h.corrected[k], *w, epsilon = 2e-6),
                "{name} hole {i} axis {k}: {} vs {w}",
                h.corrected[k]
            );
        }
        let out = String::from_utf8(c.output).unwrap().replace("\r\n", "\n");
        assert!(out.contains(text), "{name}: `{text}` not in\n{out}");
    }
}

/// The residual field end to end: forced on (`method = "gp"`) for the launch container,
/// every report carries each hole's field part and σ, the total is the sum of its parts,
/// `[limits] max_uncertainty` flags exactly the holes whose 2σ exceeds it, and `fit
/// --format json` shows the field and the check holes before and after it.
#[test]
fn residual_field_and_uncertainty_end_to_end() {
    let dir = sample_copy("launch-container");
    let side = dir.path().join("launch-container.holecomp.toml");
    let mut text = std::fs::read_to_string(&side).unwrap();
    text.push_str(
        "max_uncertainty = 0.028\n\n[residual]\nmethod = \"gp\"\nkernel = \"matern52\"\n",
    );
    std::fs::write(&side, text).unwrap();
    run_ok(bin().current_dir(dir.path()).args([
        "correct",
        "launch-container.nc",
        "--report",
        "r.json",
        "--report",
        "r.csv",
        "--report",
        "r.html",
    ]));
    let v: serde_json::Value = read_json(dir.path().join("r.json"));
    let res = &v["models"]["workpiece"]["residual"];
    assert_eq!(res["applied"], true, "{res}");
    assert!(
        v["models_on"]
            .as_str()
            .unwrap()
            .contains("gravity sag + residual field"),
        "{}",
        v["models_on"]
    );
    assert!(res["components"]
        .as_array()
        .unwrap()
        .iter()
        .all(|c| c["kernel"] == "matern52"));
    let holes = v["holes"].as_array().unwrap();
    let mut flagged = 0;
    let mut moved_by_field = 0;
    for h in holes {
        let g = |k: &str, i: usize| h[k][i].as_f64().unwrap();
        for i in 0..3 {
            let sum = g("ds", i) + g("dg", i) + g("field", i) + g("axis", i);
            assert!(abs_diff_eq!(sum, g("total", i), epsilon = 3e-6), "{h}");
        }
        moved_by_field +=
            usize::from(g("field", 0).abs() + g("field", 1).abs() + g("field", 2).abs() > 1e-4);
        let sigma = h["sigma"].as_f64().unwrap();
        assert!(sigma > 0.0, "{h}");
        let flag = h["flags"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f.as_str().unwrap().contains("max_uncertainty"));
        assert_eq!(flag, 2.0 * sigma > 0.028, "{h}");
        flagged += usize::from(flag);
    }
    assert!(moved_by_field > holes.len() / 2, "{moved_by_field}");
    assert!(
        flagged > 0 && flagged < holes.len(),
        "{flagged} of {}",
        holes.len()
    );
    assert_eq!(v["summary"]["flagged"].as_u64().unwrap() as usize, flagged);
    let csv = std::fs::read_to_string(dir.path().join("r.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .ends_with(",flags,units_source,field_x,field_y,field_z,sigma"));
    let html = std::fs::read_to_string(dir.path().join("r.html")).unwrap();
    assert!(html.contains("id=\"field-map\"") && html.contains("id=\"uncertainty-map\""));
    let maps = &html[html.find("id=\"residual-field\"").unwrap()..];
    let maps = &maps[..maps.find("</section>").unwrap()];
    // Both maps mark the 4 corner + 10 interior fitting holes and the 4 check holes.
    assert_eq!(maps.matches("<title>check reference hole").count(), 2 * 4);
    assert_eq!(
        maps.matches("<title>interior reference hole").count(),
        2 * 10
    );

    let out = bin()
        .args(["fit", "--format", "json"])
        .arg(&side)
        .output()
        .unwrap();
    assert!(out.status.success());
    let f: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &f["workpiece"]["residual"];
    assert_eq!(r["points"], 14, "corner and interior holes only");
    let check = r["check"].as_array().unwrap();
    assert_eq!(check.len(), 4);
    assert!(check
        .iter()
        .all(|c| c["after_norm"].is_number() && c["before_norm"].is_number()));
    for c in r["components"].as_array().unwrap() {
        assert!(
            c["loo_rmse_with"].is_number() && c["loo_rmse_without"].is_number(),
            "{c}"
        );
        assert!(c["reason"]
            .as_str()
            .unwrap()
            .starts_with("applied ([residual] method = \"gp\")"));
    }
    let out = bin().arg("fit").arg(&side).output().unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("residual field ([residual] method = \"gp\"") && text.contains("matern52"),
        "{text}"
    );
}

/// The axis residual field forced on for the fuselage joint: its share sits inside `axis`
/// (reported as `axis_field`), the total stays `ds + dg + field + axis`, and sigma carries
/// the field's and the surface's uncertainty.
#[test]
fn axis_residual_field_is_inside_the_axis_compensation() {
    let dir = sample_copy("fuselage-joint");
    let side = dir.path().join("fuselage-joint.holecomp.toml");
    let text = std::fs::read_to_string(&side).unwrap().replace(
        "outside = \"refuse\"\n",
        "outside = \"refuse\"\n\n[axis.residual]\nmethod = \"gp\"\n",
    );
    std::fs::write(&side, text).unwrap();
    run_ok(bin().current_dir(dir.path()).args([
        "correct",
        "fuselage-joint.ngc",
        "--report",
        "r.json",
    ]));
    let v: serde_json::Value = read_json(dir.path().join("r.json"));
    assert_eq!(v["models"]["axis"]["residual"]["applied"], true);
    assert!(
        v["models_on"]
            .as_str()
            .unwrap()
            .ends_with("axis residual field"),
        "{}",
        v["models_on"]
    );
    let mut moved = 0;
    for h in v["holes"].as_array().unwrap() {
        let g = |k: &str, i: usize| h[k][i].as_f64().unwrap();
        for i in 0..3 {
            let sum = g("ds", i) + g("dg", i) + g("field", i) + g("axis", i);
            assert!(abs_diff_eq!(sum, g("total", i), epsilon = 3e-6), "{h}");
            assert_eq!(g("field", i), 0.0, "no workpiece model, no workpiece field");
        }
        moved += usize::from(g("axis_field", 0).abs() > 1e-6);
        assert!(h["sigma"].as_f64().unwrap() > 0.0);
    }
    assert!(moved > 0);
}

/// The streaming job without records (the CLI's path for a `.diff` alone) writes, for
/// every sample with a model, the program and the diff that the in-memory job with
/// records gives (its output and `unified` of its patch list), with the same figures;
/// the scratch files are used (a spill that lost bytes would fail the read-back).
#[test]
fn the_streaming_job_writes_what_the_job_with_records_gives() {
    use holecomp::correct::{DiffSink, Job, Sinks};
    let mut checked = 0;
    for p in crate::common::samples() {
        let side = holecomp::sidecar::load(&p.path.with_extension("holecomp.toml")).unwrap();
        let models = Models::fit(&side).unwrap();
        if !models.any() {
            continue;
        }
        let (src, d) = (p.src(), p.dialect());
        let kept = correct(&src, &d, &side, &models, false).unwrap();
        let want_diff =
            holecomp::report::diff::unified(&src, &kept.patches, "a/p", "b/q", 3, Color::Never);
        let (mut out, mut diff) = (Vec::new(), Vec::new());
        let mut scratch = holecomp::io::spill::scratch_file;
        let job = Job {
            records: false,
            ..Job::new(&d, &side, &models)
        };
        let streamed = job
            .run(
                &src,
                Sinks {
                    output: &mut out,
                    diffs: vec![DiffSink {
                        to: &mut diff,
                        old_name: "a/p".into(),
                        new_name: "b/q".into(),
                        color: Color::Never,
                    }],
                    scratch: Some(&mut scratch),
                },
            )
            .unwrap();
        assert_eq!(out, kept.output, "{}", p.name);
        assert_eq!(diff, want_diff, "{}", p.name);
        assert_eq!(streamed.tally, kept.tally, "{}", p.name);
        assert!(streamed.holes.is_empty() && streamed.patches.is_empty());
        assert_eq!(
            streamed.tally.moved,
            kept.holes.iter().filter(|h| h.moved).count()
        );
        checked += 1;
    }
    assert!(checked >= 3, "{checked}");
}
