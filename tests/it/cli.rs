//! The `holecomp` binary: listings in every format, `check`'s exit codes and its
//! `file:line:col` diagnostics, usage errors and `--help`.

use crate::common::{err_fixtures, expected, ok_fixtures, root, samples};
use approx::{abs_diff_eq, assert_abs_diff_eq};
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
        assert!(abs_diff_eq!(x, w.x, epsilon = 1e-6), "{row}");
    }

    let out = holecomp(&["holes", &p.rel, "--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).expect("valid JSON");
    let arr = json.as_array().expect("an array");
    assert_eq!(arr.len(), want.len());
    assert_eq!(arr[0]["cycle"], "G81");
    assert_eq!(arr[0]["units"], "mm");
    assert_abs_diff_eq!(arr[0]["x"].as_f64().unwrap(), want[0].x, epsilon = 1e-9);
    assert_abs_diff_eq!(arr[0]["z"].as_f64().unwrap(), want[0].z, epsilon = 1e-9);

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

/// `holes --format csv` written to a file as it is made (`> listing.csv`, `>>`) or to
/// `/dev/null` lists what it lists through a pipe, byte for byte; a program refused after
/// more holes than one piece of the listing leaves the file as it was (cut back to its
/// old end), and one opened for writing from its start (`1<>`) is held whole and written
/// only when the program has no error.
#[test]
fn a_csv_listing_written_as_it_is_made_is_the_piped_one_and_a_refusal_leaves_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut good = String::from("G21 G90 G0 X0. Y0. Z50.\nG99 G81 X0. Y0. Z-5. R2. F100.\n");
    for i in 1..20_000 {
        good.push_str(&format!("X{}.{:03} Y{}.5\n", i % 300, i % 1000, i / 300));
    }
    let bad = format!("{good}X#101 Y3.\nG80\nM30\n");
    good.push_str("G80\nM30\n");
    std::fs::write(dir.path().join("good.nc"), &good).unwrap();
    std::fs::write(dir.path().join("bad.nc"), &bad).unwrap();
    let run = |program: &str, to: std::process::Stdio| {
        Command::new(env!("CARGO_BIN_EXE_holecomp"))
            .args(["holes", program, "--format", "csv"])
            .current_dir(dir.path())
            .stdout(to)
            .output()
            .expect("run holecomp")
    };
    let piped = run("good.nc", std::process::Stdio::piped());
    assert_eq!(piped.status.code(), Some(0), "{}", text(&piped.stderr));
    assert!(piped.stdout.len() > 500_000, "{}", piped.stdout.len());
    let listing = dir.path().join("listing.csv");
    let open = |truncate: bool, append: bool| {
        std::fs::OpenOptions::new()
            .write(true)
            .create(true)
            .truncate(truncate)
            .append(append)
            .open(&listing)
            .unwrap()
    };
    // `> listing.csv`
    let out = run("good.nc", open(true, false).into());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(std::fs::read(&listing).unwrap(), piped.stdout);
    // `>> listing.csv`: after what the file held.
    let out = run("good.nc", open(false, true).into());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    assert_eq!(
        std::fs::read(&listing).unwrap(),
        [&piped.stdout[..], &piped.stdout[..]].concat()
    );
    // Refused: the file is cut back to what it held, with `>` (nothing) and `>>`.
    std::fs::write(&listing, b"kept\n").unwrap();
    let out = run("bad.nc", open(false, true).into());
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("nothing listed"),
        "{}",
        text(&out.stderr)
    );
    assert!(
        text(&out.stderr).contains("bad.nc:20002:1"),
        "{}",
        text(&out.stderr)
    );
    assert_eq!(std::fs::read(&listing).unwrap(), b"kept\n");
    let out = run("bad.nc", open(true, false).into());
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read(&listing).unwrap(), b"");
    // `1<> listing.csv`: written from its start, over what it holds: held whole.
    std::fs::write(&listing, b"kept\n").unwrap();
    let rw = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&listing)
        .unwrap();
    let out = run("bad.nc", rw.into());
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read(&listing).unwrap(), b"kept\n");
    // A write that fails (the file size limit, as a full disk would) is taken back too,
    // with `>` and with `>>` (streamed there as well: held whole, the limit would leave
    // the part written before it).
    for (redirect, before) in [(">", &b""[..]), (">>", &b"kept\n"[..])] {
        std::fs::write(&listing, before).unwrap();
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "trap '' XFSZ; ulimit -f 200; exec \"$0\" holes good.nc --format csv {redirect} listing.csv"
            ))
            .arg(env!("CARGO_BIN_EXE_holecomp"))
            .current_dir(dir.path())
            .output()
            .expect("run holecomp under a file size limit");
        assert_eq!(out.status.code(), Some(1), "{}", text(&out.stderr));
        assert!(
            text(&out.stderr).contains("cannot write the listing to standard output"),
            "{}",
            text(&out.stderr)
        );
        let left = std::fs::read(&listing).unwrap();
        assert!(left == before, "{redirect}: {} bytes left", left.len());
    }
    // `> /dev/null`
    let null = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/null")
        .unwrap();
    let out = run("good.nc", null.into());
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let null = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/null")
        .unwrap();
    let out = run("bad.nc", null.into());
    assert_eq!(out.status.code(), Some(1));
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

/// The README's first command, taken from the README itself, run in a copy of the
/// samples: what it writes (the corrected program and two reports beside it) leaves the
/// sample helpers of the tests (`samples()`) and the folder check untouched, so the
/// README's second command (`bash .ci/test`) still passes.
#[test]
fn the_readme_first_command_leaves_the_samples_usable_by_the_tests() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let cmd = readme
        .lines()
        .find(|l| l.starts_with("cargo run -- correct "))
        .expect("the README's first command");
    let args: Vec<&str> = cmd
        .strip_prefix("cargo run -- ")
        .unwrap()
        .split_whitespace()
        .collect();
    let copy = tempfile::tempdir().unwrap();
    for dir in std::fs::read_dir(root().join("samples")).unwrap() {
        let dir = dir.unwrap().path();
        let name = dir.file_name().unwrap().to_string_lossy().into_owned();
        let to = copy.path().join("samples").join(&name);
        std::fs::create_dir_all(&to).unwrap();
        let from = crate::common::sample_copy(&name);
        for f in crate::common::files(from.path()) {
            std::fs::copy(from.path().join(&f), to.join(&f)).unwrap();
        }
    }
    let out = crate::common::bin()
        .args(&args)
        .current_dir(copy.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", text(&out.stderr));
    let lc = copy.path().join("samples/launch-container");
    for f in [
        "launch-container.corrected.nc",
        "launch-container.diff",
        "launch-container.md",
    ] {
        assert!(
            lc.join(f).is_file(),
            "the README's first command wrote no {f}"
        );
    }
    let written: Vec<String> = crate::common::files(copy.path());
    assert_eq!(written, ["samples"], "outputs outside the sample folder");
    assert_eq!(
        crate::common::samples_in(copy.path()).len(),
        crate::common::samples().len()
    );
    assert!(crate::common::unexpected_sample_files(&lc).is_empty());
    // The program the first command wrote is not taken for a second sample program.
    let names: Vec<String> = crate::common::samples_in(copy.path())
        .iter()
        .map(|p| p.path.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.contains(&"launch-container.nc".to_string()),
        "{names:?}"
    );
}

/// A sample folder holds its program, sidecar, hand-computed hole list and the CSVs its
/// sidecar names, and nothing else (holecomp's own outputs aside): a stray file is named.
#[test]
fn every_sample_folder_holds_only_its_own_files() {
    for dir in std::fs::read_dir(root().join("samples")).unwrap() {
        let dir = dir.unwrap().path();
        if !dir.is_dir() {
            continue;
        }
        let extra = crate::common::unexpected_sample_files(&dir);
        assert!(
            extra.is_empty(),
            "{}: files that are not part of the sample: {extra:?}; remove them or name them in the sidecar",
            dir.display()
        );
    }
    // The check itself names a stray file.
    let copy = crate::common::sample_copy("inch-plate");
    let dir = copy.path().join("inch-plate");
    std::fs::create_dir(&dir).unwrap();
    for f in crate::common::files(copy.path()) {
        if f != "inch-plate" {
            std::fs::copy(copy.path().join(&f), dir.join(&f)).unwrap();
        }
    }
    std::fs::write(dir.join("setup-notes.txt"), "notes").unwrap();
    std::fs::write(dir.join("inch-plate.corrected.nc"), "x").unwrap();
    assert_eq!(
        crate::common::unexpected_sample_files(&dir),
        [dir.join("setup-notes.txt")]
    );
}
