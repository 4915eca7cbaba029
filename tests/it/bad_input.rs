//! The bad-input suite through the binary: for every kind of bad input, the exit status,
//! the message (snapshots, with the temporary folder shown as `[DIR]`) and that no
//! output file exists afterwards. Each case runs in a `TempDir` copy of a sample.

use crate::common::{bin, edit, files, read_json, run_ok, sample_copy, snapshot_settings};
use std::fs;
use std::path::Path;
use std::process::Output;

fn stderr(out: &Output, dir: &Path) -> String {
    String::from_utf8_lossy(&out.stderr)
        .replace(&dir.display().to_string(), "[DIR]")
        .replace('\\', "/")
}

/// `correct DIR/PROGRAM --report DIR/r.json`.
fn correct_with_json_report(dir: &Path, program: &str) -> std::process::Output {
    bin()
        .arg("correct")
        .arg(dir.join(program))
        .arg("--report")
        .arg(dir.join("r.json"))
        .output()
        .unwrap()
}

/// Runs `correct PROGRAM --report r.json` in `dir`; asserts exit 1 and that nothing was
/// written (the folder lists exactly the files it had); returns standard error.
fn refused(dir: &Path, program: &str) -> String {
    let before = files(dir);
    let out = correct_with_json_report(dir, program);
    let err = stderr(&out, dir);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(files(dir), before, "nothing may be written:\n{err}");
    err
}

/// Runs `correct PROGRAM --report r.json`; asserts exit 0; returns (stderr, report).
fn accepted(dir: &Path, program: &str) -> (String, serde_json::Value) {
    let out = correct_with_json_report(dir, program);
    let err = stderr(&out, dir);
    assert_eq!(out.status.code(), Some(0), "{err}");
    let json = read_json(dir.join("r.json"));
    (err, json)
}

const LC: &str = "launch-container.nc";
const LC_TOML: &str = "launch-container.holecomp.toml";
const LC_CSV: &str = "launch-container.refs.csv";

/// Every validation error of the sidecar and its CSV files, through the CLI.
#[test]
fn every_sidecar_validation_error_is_refused_with_its_message() {
    // (snapshot name, file, from, to, words the message must contain)
    let cases: &[(&str, &str, &str, &str, &[&str])] = &[
        (
            "unknown-field",
            LC_TOML,
            "outside = \"refuse\"",
            "outside = \"refuse\"\ncolour = 1",
            &["colour", "bilinear"],
        ),
        (
            "missing-field",
            LC_TOML,
            "span_axis = \"x\"\n",
            "",
            &["gravity.span_axis", "missing"],
        ),
        (
            "bad-units",
            LC_TOML,
            "units = \"mm\"",
            "units = \"furlong\"",
            &["furlong", "units"],
        ),
        (
            "nan-in-csv",
            LC_CSV,
            "C2,corner,6950.000",
            "C2,corner,NaN",
            &["refs.csv:5:11:", "`x_mm`"],
        ),
        (
            "inf-in-toml",
            LC_TOML,
            "supports = [0.0, 7000.0]",
            "supports = [0.0, inf]",
            &["supports"],
        ),
        (
            "inf-in-csv",
            LC_CSV,
            "C3,corner,6950.000,950.000,0.000,6950.3856",
            "C3,corner,6950.000,950.000,0.000,inf",
            &["mx"],
        ),
        (
            "duplicate-id",
            LC_CSV,
            "C2,corner",
            "C1,corner",
            &["C1", "line"],
        ),
        (
            "unknown-role",
            LC_CSV,
            "R03,interior",
            "R03,middle",
            &["middle", "role"],
        ),
        (
            "three-corners",
            LC_CSV,
            "C4,corner",
            "C4,interior",
            &["3 corner", "four"],
        ),
        (
            "collinear-corners",
            LC_CSV,
            "C4,corner,50.000,950.000",
            "C4,corner,3500.000,50.000",
            &["C4"],
        ),
        (
            "degenerate-corners",
            LC_CSV,
            "C3,corner,6950.000,950.000",
            "C3,corner,6950.000,50.000",
            &["C3"],
        ),
        (
            "interior-outside-supports",
            LC_TOML,
            "supports = [0.0, 7000.0]",
            "supports = [0.0, 6000.0]",
            &["R10", "supports"],
        ),
        (
            "missing-csv",
            LC_TOML,
            "csv = \"launch-container.refs.csv\"",
            "csv = \"missing.csv\"",
            &["missing.csv"],
        ),
        // A misspelt table is an unknown table, at its header's line and column.
        (
            "unknown-table",
            LC_TOML,
            "[gravity]",
            "[gravty]",
            &[":12:1: unknown table `[gravty]`", "`[gravity]`"],
        ),
        (
            "unknown-solver",
            LC_TOML,
            "solver = \"genetic\"",
            "solver = \"genetc\"",
            &["genetc", "use one of `average`"],
        ),
        // The column is named as the header writes it, at the value's column.
        (
            "bad-number-in-suffixed-column",
            LC_CSV,
            "C3,corner,6950.000,950.000,0.000,6950.3856",
            "C3,corner,6950.000,950.000,0.000,6950.38x",
            &["refs.csv:6:34: column `mx_mm`: `6950.38x` is not a number"],
        ),
        (
            "bad-header",
            LC_CSV,
            "id,role,x_mm,",
            "id,role,xx_mm,",
            &["refs.csv:3:1: header: column `x` is missing", "`x_mm`"],
        ),
        (
            "unknown-field-column",
            LC_TOML,
            "seed = 1",
            "  sead = 1",
            &[":18:3: unknown field `gravity.sead`"],
        ),
    ];
    let mut seen = Vec::new();
    for (name, file, from, to, needles) in cases {
        assert!(
            !needles.iter().any(|n| n.contains("one of one of")),
            "{name}"
        );
        let dir = sample_copy("launch-container");
        edit(&dir.path().join(file), from, to);
        let err = refused(dir.path(), LC);
        for n in *needles {
            assert!(err.contains(n), "{name}: `{n}` not in\n{err}");
        }
        assert!(!err.contains("one of one of"), "{name}: {err}");
        seen.push(format!("== {name}: {file}: `{from}` -> `{to}`\n{err}"));
    }
    snapshot_settings().bind(|| {
        insta::assert_snapshot!("bad_input__sidecar_errors", seen.join("\n"));
    });
}

#[test]
fn an_empty_program_is_refused() {
    let dir = sample_copy("launch-container");
    fs::write(dir.path().join(LC), b"").unwrap();
    let err = refused(dir.path(), LC);
    snapshot_settings().bind(|| insta::assert_snapshot!("bad_input__empty", err));
}

#[test]
fn a_binary_program_is_refused() {
    let dir = sample_copy("launch-container");
    // Deterministic bytes of every value, NULs included.
    let bytes: Vec<u8> = (0..4096u32)
        .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
        .collect();
    fs::write(dir.path().join(LC), &bytes).unwrap();
    let err = refused(dir.path(), LC);
    assert!(err.contains("the program was refused"), "{err}");
    // At most 50 diagnostics are shown, then a count of the rest.
    assert!(err.lines().count() < 600, "{} lines", err.lines().count());
    let out = bin()
        .arg("check")
        .arg(dir.path().join(LC))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
}

/// A 50 MB program, generated here: `check` answers (no timing assertion) and reports
/// the count; `holes`-free checking keeps no per-hole data. Then 50 MB of bad lines:
/// refused, with a bounded message.
#[test]
fn a_fifty_megabyte_program_is_checked() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("big.nc");
    let mut s = String::with_capacity(50 << 20);
    s.push_str(
        "%\nO1000\nG21 G17 G90 G80\nG0 X0. Y0. Z50.\nG99 G81 X0.000 Y0.000 Z-6. R2. F200.\n",
    );
    let mut holes = 1;
    while s.len() < 50 << 20 {
        let i = holes;
        s.push_str(&format!(
            "X{:.3} Y{:.3}\n",
            (i % 1000) as f64 * 0.9,
            (i / 1000) as f64 * 0.9
        ));
        holes += 1;
    }
    s.push_str("G80\nG0 Z50.\nM30\n%\n");
    fs::write(&p, &s).unwrap();
    drop(s);
    let out = bin().arg("check").arg(&p).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains(&format!("ok, {holes} drill point(s)")),
        "{err}"
    );

    let bad = "G81 X#1 Y[2] Q\n".repeat((50 << 20) / 15);
    fs::write(&p, bad).unwrap();
    let out = bin().arg("check").arg(&p).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.len() < 64 << 10, "{} bytes of diagnostics", err.len());
    assert!(err.contains("the program would be refused"), "{err}");
}

/// LF, CRLF and lone CR mixed in one program: every line end survives, and the holes
/// and their corrections are those of the LF program.
#[test]
fn mixed_line_ends_are_kept_and_change_nothing_else() {
    let dir = sample_copy("launch-container");
    let lf = fs::read_to_string(dir.path().join(LC))
        .unwrap()
        .replace("\r\n", "\n");
    let ends = ["\n", "\r\n", "\r"];
    let mixed: String = lf
        .split_inclusive('\n')
        .enumerate()
        .map(|(i, l)| format!("{}{}", l.trim_end_matches('\n'), ends[i % 3]))
        .collect();
    fs::write(dir.path().join("lf.nc"), &lf).unwrap();
    fs::write(dir.path().join("mixed.nc"), &mixed).unwrap();
    for n in ["lf", "mixed"] {
        fs::copy(
            dir.path().join(LC_TOML),
            dir.path().join(format!("{n}.holecomp.toml")),
        )
        .unwrap();
    }
    run_ok(bin().arg("check").arg(dir.path().join("mixed.nc")));
    let (_, a) = accepted(dir.path(), "lf.nc");
    let (_, b) = accepted(dir.path(), "mixed.nc");
    assert_eq!(
        a["holes"], b["holes"],
        "the same holes, lines and corrections"
    );
    let out_lf = fs::read(dir.path().join("lf.corrected.nc")).unwrap();
    let out_mixed = fs::read(dir.path().join("mixed.corrected.nc")).unwrap();
    // The same program but for the line ends, which are the input's, line by line.
    let norm = |b: &[u8]| {
        String::from_utf8_lossy(b)
            .replace("\r\n", "\n")
            .replace('\r', "\n")
    };
    assert_eq!(
        norm(&out_lf).replace(&a["program"]["sha256"].as_str().unwrap().to_string(), "SHA"),
        norm(&out_mixed).replace(&b["program"]["sha256"].as_str().unwrap().to_string(), "SHA")
    );
    // Line by line, each line end is the input's (the stamp line takes the first one).
    let text = String::from_utf8_lossy(&out_mixed).into_owned();
    let stamp = text.find("(holecomp ").unwrap();
    let stamp_end = stamp + text[stamp..].find('\n').unwrap() + 1;
    let without = format!("{}{}", &text[..stamp], &text[stamp_end..]);
    assert_eq!(ends_of(&without), ends_of(&mixed));
}

/// The line ends of `text`, in order.
fn ends_of(text: &str) -> Vec<&'static str> {
    let b = text.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'\r' if b.get(i + 1) == Some(&b'\n') => {
                v.push("\r\n");
                i += 1;
            }
            b'\r' => v.push("\r"),
            b'\n' => v.push("\n"),
            _ => {}
        }
        i += 1;
    }
    v
}

/// No holes is not an error: exit 0, a clear notice, the output byte-identical.
#[test]
fn a_program_without_holes_is_a_notice_and_comes_out_unchanged() {
    let dir = sample_copy("launch-container");
    let src = "%\nO1002 (NO HOLES)\nG21 G17 G90 G80\nG0 X100. Y150. Z50.\nG1 X200. F500.\nG0 Z100.\nM30\n%\n";
    fs::write(dir.path().join(LC), src).unwrap();
    let out = bin()
        .arg("correct")
        .arg(dir.path().join(LC))
        .output()
        .unwrap();
    let err = stderr(&out, dir.path());
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(
        err.contains("no drill points found; the output is the input"),
        "{err}"
    );
    let got = fs::read(dir.path().join("launch-container.corrected.nc")).unwrap();
    assert_eq!(got, src.as_bytes());
    snapshot_settings().bind(|| insta::assert_snapshot!("bad_input__no_holes", err));
}

/// Adds a hole at `xy` to the launch-container program (inside the supports, outside
/// the corner lattice for X < 50 or Y < 50).
fn lc_with_hole(dir: &Path, xy: &str) {
    edit(&dir.join(LC), "G80\r\n", &format!("X{xy}\r\nG80\r\n"));
}

#[test]
fn holes_outside_the_reference_lattice() {
    let dir = sample_copy("launch-container");
    lc_with_hole(dir.path(), "20. Y150.");
    let err = refused(dir.path(), LC);
    assert!(err.contains("hole ") && err.contains("outside"), "{err}");
    snapshot_settings().bind(|| insta::assert_snapshot!("bad_input__outside_lattice", err));
    for mode in ["extrapolate", "clamp"] {
        let dir = sample_copy("launch-container");
        lc_with_hole(dir.path(), "20. Y150.");
        edit(
            &dir.path().join(LC_TOML),
            "outside = \"refuse\"",
            &format!("outside = \"{mode}\""),
        );
        let (_, r) = accepted(dir.path(), LC);
        let flagged = flagged_holes(&r);
        assert_eq!(flagged.len(), 1, "{mode}: {flagged:?}");
        assert_eq!(flagged[0]["nominal"]["x"], 20.0, "{mode}");
        assert_eq!(r["summary"]["flagged"], 1, "{mode}");
    }
}

/// The holes of a JSON report that carry a flag.
fn flagged_holes(report: &serde_json::Value) -> Vec<&serde_json::Value> {
    report["holes"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|h| !h["flags"].as_array().unwrap().is_empty())
        .collect()
}

fn fj_with_hole(dir: &Path) {
    // Program X 0..280 maps to the tracker's X 500..780: X300 is 20 mm outside.
    edit(&dir.join("fuselage-joint.ngc"), "X130\n", "X130\nX300\n");
}

#[test]
fn holes_outside_the_tracker_box() {
    let dir = sample_copy("fuselage-joint");
    fj_with_hole(dir.path());
    let err = refused(dir.path(), "fuselage-joint.ngc");
    assert!(err.contains("hole ") && err.contains("[axis]"), "{err}");
    snapshot_settings().bind(|| insta::assert_snapshot!("bad_input__outside_tracker_box", err));
    for mode in ["extrapolate", "clamp"] {
        let dir = sample_copy("fuselage-joint");
        fj_with_hole(dir.path());
        edit(
            &dir.path().join("fuselage-joint.holecomp.toml"),
            "outside = \"refuse\"",
            &format!("outside = \"{mode}\""),
        );
        let (_, r) = accepted(dir.path(), "fuselage-joint.ngc");
        let flagged = flagged_holes(&r);
        assert_eq!(flagged.len(), 1, "{mode}: {flagged:?}");
        assert_eq!(flagged[0]["nominal"]["x"], 300.0, "{mode}");
        let flag = flagged[0]["flags"][0].as_str().unwrap();
        assert!(
            flag.contains("tracker box")
                && flag.contains(if mode == "clamp" {
                    "clamped"
                } else {
                    "extrapolated"
                }),
            "{flag}"
        );
    }
}

#[test]
fn corrections_over_the_limit() {
    let dir = sample_copy("launch-container");
    edit(
        &dir.path().join(LC_TOML),
        "max_correction = 4.0",
        "max_correction = 0.5",
    );
    let err = refused(dir.path(), LC);
    assert!(err.contains("max_correction = 0.5"), "{err}");
    snapshot_settings().bind(|| insta::assert_snapshot!("bad_input__over_the_limit", err));
}

/// `fit` given a missing file or an NC program, and a dialect file with a TOML error:
/// each message is one line at `file:line:col` (for TOML) and says what to do; `fit`
/// never suggests `--sidecar`, which it does not have.
#[test]
fn fit_and_dialect_file_messages() {
    let dir = sample_copy("launch-container");
    let d = dir.path();
    fs::write(d.join("type.toml"), "# my control\nletters = 5\n").unwrap();
    fs::write(
        d.join("syntax.toml"),
        "letters = \"ABC\nextensions = [\"nc\"]\n",
    )
    .unwrap();
    let mut seen = Vec::new();
    for args in [
        &["fit", "nope.holecomp.toml"][..],
        &["fit", "launch-container.nc"],
        &["check", "launch-container.nc", "--dialect", "type.toml"],
        &["check", "launch-container.nc", "--dialect", "syntax.toml"],
    ] {
        let out = bin().current_dir(d).args(args).output().unwrap();
        let err = stderr(&out, d);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: one line:\n{err}");
        assert!(
            !err.contains("--sidecar") && !err.contains("os error"),
            "{err}"
        );
        seen.push(format!("== {}\n{err}", args.join(" ")));
    }
    assert!(
        seen[1].contains("holecomp fit launch-container.holecomp.toml"),
        "{}",
        seen[1]
    );
    assert!(seen[2].contains("type.toml:2:11: "), "{}", seen[2]);
    snapshot_settings().bind(|| {
        insta::assert_snapshot!("bad_input__fit_and_dialect_errors", seen.join("\n"));
    });
}
