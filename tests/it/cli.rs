//! The `holecomp` binary: listings in every format, `check`'s exit codes and its
//! `file:line:col` diagnostics, usage errors and `--help`.

use crate::common::{err_fixtures, expected, ok_fixtures, root, samples};
use std::process::{Command, Output};

fn holecomp(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_holecomp"))
        .args(args)
        .current_dir(root())
        .output()
        .expect("run holecomp")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

#[test]
fn holes_lists_a_sample_in_every_format() {
    let p = samples()
        .into_iter()
        .find(|p| p.name == "launch-container")
        .expect("the launch-container sample");
    let want = expected(&p.csv);
    assert!(want.len() > 100);

    let out = holecomp(&["holes", &p.rel, "--format", "csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let csv = text(&out.stdout);
    let mut rows = csv.lines();
    assert_eq!(
        rows.next(),
        Some("index,line,cycle,x,y,z,r,units,inherited")
    );
    let rows: Vec<&str> = rows.collect();
    assert_eq!(rows.len(), want.len());
    for (row, w) in rows.iter().zip(&want) {
        let f: Vec<&str> = row.split(',').collect();
        assert_eq!(f[0].parse::<usize>().unwrap(), w.index, "{row}");
        assert_eq!(f[1].parse::<u32>().unwrap(), w.line, "{row}");
        assert_eq!(f[2], w.cycle, "{row}");
        let x: f64 = f[3].parse().unwrap();
        assert!((x - w.x).abs() < 1e-6, "{row}");
    }

    let out = holecomp(&["holes", &p.rel, "--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let arr = json.as_array().expect("an array");
    assert_eq!(arr.len(), want.len());
    assert_eq!(arr[0]["cycle"], "G81");
    assert_eq!(arr[0]["units"], "mm");
    assert!((arr[0]["x"].as_f64().unwrap() - want[0].x).abs() < 1e-9);
    assert!((arr[0]["z"].as_f64().unwrap() - want[0].z).abs() < 1e-9);

    for args in [
        vec!["holes", &p.rel],
        vec!["holes", &p.rel, "--format", "table"],
    ] {
        let out = holecomp(&args);
        assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
        let table = text(&out.stdout);
        // A header, one line per hole, the count.
        assert_eq!(table.lines().count(), want.len() + 2, "{table}");
        assert!(
            table.ends_with(&format!("{} drill point(s)\n", want.len())),
            "{table}"
        );
    }
}

#[test]
fn holes_lists_an_inch_sample_with_its_units() {
    let p = samples()
        .into_iter()
        .find(|p| p.name == "inch-plate")
        .expect("the inch-plate sample");
    let out = holecomp(&["holes", &p.rel, "--format", "csv"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let csv = text(&out.stdout);
    assert_eq!(csv.lines().count(), expected(&p.csv).len() + 1);
    assert!(csv.lines().skip(1).all(|l| l.contains(",inch,")), "{csv}");
}

/// Fails today for `spaces-in-words.ngc` and `fuselage-joint.ngc` (holecomp refuses a
/// word with a space after its letter, `X 9 0`, as parametric).
#[test]
fn check_accepts_every_ok_fixture_and_sample() {
    let mut failures = Vec::new();
    let mut programs = ok_fixtures();
    programs.extend(samples());
    for p in &programs {
        let out = holecomp(&["check", &p.rel]);
        let err = text(&out.stderr);
        if out.status.code() != Some(0) || err.contains(": error: ") {
            failures.push(format!("{}: exit {:?}\n{err}", p.rel, out.status.code()));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `check` refuses each err fixture with exit 1 and names `file:line:col` of the
/// documented error. Fails today for the err fixtures listed at
/// `fixtures::refused_programs_fail_at_the_documented_line_and_column`.
#[test]
fn check_refuses_every_err_fixture_at_its_line_and_column() {
    let mut failures = Vec::new();
    for f in err_fixtures() {
        let out = holecomp(&["check", &f.rel]);
        let err = text(&out.stderr);
        let at = format!("{}:{}:{}: error: ", f.rel, f.at.0, f.at.1);
        if out.status.code() != Some(1) {
            failures.push(format!(
                "{}: exit {:?}, expected 1",
                f.rel,
                out.status.code()
            ));
        }
        if !err.lines().next().is_some_and(|l| l.starts_with(&at)) {
            failures.push(format!(
                "{}: stderr does not start with `{at}`:\n{err}",
                f.rel
            ));
        }
        if !out.stdout.is_empty() {
            failures.push(format!("{}: check printed on stdout", f.rel));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn holes_refuses_an_err_fixture_with_exit_1() {
    let f = err_fixtures()
        .into_iter()
        .find(|f| f.file == "g68-rotation.nc")
        .expect("g68-rotation.nc");
    let out = holecomp(&["holes", &f.rel]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "nothing is listed");
    assert!(text(&out.stderr).contains(&format!("{}:5:1: error: ", f.rel)));
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        vec![],
        vec!["frobnicate"],
        vec!["holes"],
        vec!["check"],
        vec![
            "holes",
            "samples/inch-plate/inch-plate.nc",
            "--format",
            "xml",
        ],
        vec![
            "check",
            "samples/inch-plate/inch-plate.nc",
            "--no-such-flag",
        ],
    ] {
        let out = holecomp(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(!out.stderr.is_empty(), "{args:?}: a usage error says why");
    }
}

#[test]
fn a_missing_program_exits_1_and_names_it() {
    let out = holecomp(&["check", "no/such/program.nc"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("no/such/program.nc"));
}

#[test]
fn help_of_every_subcommand_exits_0() {
    for args in [
        vec!["--help"],
        vec!["help"],
        vec!["holes", "--help"],
        vec!["check", "--help"],
        vec!["completions", "--help"],
        vec!["man", "--help"],
        vec!["help", "holes"],
        vec!["--version"],
    ] {
        let out = holecomp(&args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{args:?}: {}",
            text(&out.stderr)
        );
        assert!(!out.stdout.is_empty(), "{args:?} prints on stdout");
    }
    let help = text(&holecomp(&["holes", "--help"]).stdout);
    assert!(help.contains("--format"), "{help}");
    assert!(help.contains("--dialect"), "{help}");
}
