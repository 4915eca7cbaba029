//! Reviewer sign-off end to end: the stamp's hash covers every measurement file, the
//! verdict gates `correct` (`--deny`), and `holecomp verify` at the machine names the
//! line or the file that differs.

use crate::common::{
    assert_mentions, edit, files, ok_in, read_json, refused_in, run_in, sample_copy,
};
use std::fs;
use std::path::Path;

fn stamp_of(program: &Path) -> String {
    fs::read_to_string(program)
        .unwrap()
        .lines()
        .find(|l| l.contains("program-sha256="))
        .expect("a stamp")
        .to_string()
}

/// A copy of the sample `name`, corrected (`holecomp correct PROGRAM` succeeded in it).
fn corrected_copy(name: &str, program: &str) -> tempfile::TempDir {
    let dir = sample_copy(name);
    ok_in(dir.path(), &["correct", program]);
    dir
}

const LC: &str = "launch-container.nc";
const LC_OUT: &str = "launch-container.corrected.nc";

#[test]
fn moving_a_corner_hole_by_1_mm_in_the_csv_changes_the_stamps_measurement_hash() {
    let dir = corrected_copy("launch-container", LC);
    let before = stamp_of(&dir.path().join(LC_OUT));
    // C1's measured x, 1 mm further.
    edit(
        &dir.path().join("launch-container.refs.csv"),
        "C1,corner,50.000,50.000,0.000,50.4202,",
        "C1,corner,50.000,50.000,0.000,51.4202,",
    );
    ok_in(
        dir.path(),
        &["correct", LC, "--deny", "none", "-o", "again.nc"],
    );
    let after = stamp_of(&dir.path().join("again.nc"));
    let field = |s: &str, key: &str| {
        s.split_whitespace()
            .find_map(|w| {
                w.strip_prefix(key)
                    .map(|v| v.trim_end_matches(')').to_string())
            })
            .unwrap_or_else(|| panic!("no {key} in {s}"))
    };
    assert_eq!(
        field(&before, "program-sha256="),
        field(&after, "program-sha256=")
    );
    assert_ne!(
        field(&before, "measurements-sha256="),
        field(&after, "measurements-sha256="),
        "{before}\n{after}"
    );
    assert_eq!(field(&before, "sidecar="), field(&after, "sidecar="));
    assert_ne!(
        field(&before, "reference_holes.csv="),
        field(&after, "reference_holes.csv=")
    );
}

#[test]
fn every_report_names_each_input_file_with_its_sha256() {
    let dir = sample_copy("fuselage-joint");
    ok_in(
        dir.path(),
        &[
            "correct",
            "fuselage-joint.ngc",
            "--report",
            "r.md",
            "--report",
            "r.json",
            "--report",
            "r.html",
        ],
    );
    let sha = |name: &str| holecomp::correct::sha256(&fs::read(dir.path().join(name)).unwrap());
    for r in ["r.md", "r.json", "r.html"] {
        let text = fs::read_to_string(dir.path().join(r)).unwrap();
        for input in [
            "fuselage-joint.ngc",
            "fuselage-joint.holecomp.toml",
            "fuselage-joint.tracker.csv",
        ] {
            assert!(text.contains(input), "{r} does not name {input}");
            assert!(
                text.contains(&sha(input)),
                "{r} lacks the sha256 of {input}"
            );
        }
        assert!(
            text.contains("holecomp verify fuselage-joint.corrected.ngc"),
            "{r} does not end with the verify command"
        );
    }
}

#[test]
fn the_summary_line_ends_with_the_verdict_and_deny_warn_refuses_writing_nothing() {
    let dir = sample_copy("fuselage-joint");
    // The y surface explains 22.7 % of the variance: a warn.
    let err = refused_in(
        dir.path(),
        &[
            "correct",
            "fuselage-joint.ngc",
            "--deny",
            "warn",
            "--report",
            "r.md",
        ],
    );
    assert_mentions(
        &err,
        &["the verdict is warn", "R² 22.7 %", "nothing was written"],
    );
    let (_, err) = ok_in(dir.path(), &["correct", "fuselage-joint.ngc"]);
    let first = err.lines().next().unwrap();
    assert!(
        first.contains("; verdict warn (axis: y: R² 22.7 %"),
        "{first}"
    );
}

#[test]
fn a_check_hole_out_of_tolerance_fails_and_refuses_unless_deny_none() {
    let dir = sample_copy("launch-container");
    // K1's residual is 0.0569 mm: out of a 0.05 mm tolerance.
    edit(
        &dir.path().join("launch-container.holecomp.toml"),
        "[limits]\n",
        "[limits]\ntolerance = 0.05\n",
    );
    let err = refused_in(dir.path(), &["correct", LC, "--report", "r.json"]);
    assert_mentions(
        &err,
        &["the verdict is fail", "0.0569 mm (K1)", "--deny none"],
    );
    ok_in(
        dir.path(),
        &["correct", LC, "--deny", "none", "--report", "r.json"],
    );
    let v: serde_json::Value = read_json(dir.path().join("r.json"));
    assert_eq!(v["verdict"]["level"], "fail");
    assert_eq!(v["verdict"]["checks"][0]["subject"], "workpiece");
    assert_eq!(v["verdict"]["workpiece"]["tolerance"], 0.05);
    assert_eq!(v["verdict"]["workpiece"]["check_holes"][0]["id"], "K1");
    // Half the default tolerance is 0.05 too: the sample itself is a warn, written.
    let dir = sample_copy("launch-container");
    let (_, err) = ok_in(dir.path(), &["correct", LC]);
    assert!(err.contains("verdict warn (workpiece: largest check-hole residual 0.0569 mm (K1) against tolerance 0.1000 mm"), "{err}");
}

#[test]
fn verify_passes_on_the_correction_and_writes_nothing_but_its_report() {
    let dir = corrected_copy("launch-container", LC);
    let before = files(dir.path());
    let (out, _) = ok_in(dir.path(), &["verify", LC_OUT]);
    let program_sha = holecomp::correct::sha256(&fs::read(dir.path().join(LC)).unwrap());
    assert!(
        out.starts_with(&format!(
            "verified: {LC_OUT} is holecomp {}'s correction of {LC} (sha256 {program_sha}) with the measurements launch-container.holecomp.toml (sha256 ",
            holecomp::correct::VERSION
        )),
        "{out}"
    );
    assert!(out.contains("launch-container.refs.csv (sha256 "), "{out}");
    assert_eq!(files(dir.path()), before, "verify writes nothing");
    // --report writes what correct would have written.
    ok_in(dir.path(), &["verify", LC_OUT, "--report", "v.md"]);
    ok_in(dir.path(), &["correct", LC, "--report", "c.md"]);
    assert_eq!(
        fs::read(dir.path().join("v.md")).unwrap(),
        fs::read(dir.path().join("c.md")).unwrap()
    );
    // Explicit --original and --sidecar, from elsewhere.
    let out_dir = tempfile::tempdir().unwrap();
    fs::copy(
        dir.path().join(LC_OUT),
        out_dir.path().join("on-the-control.nc"),
    )
    .unwrap();
    let (out, _) = ok_in(
        out_dir.path(),
        &[
            "verify",
            "on-the-control.nc",
            "--original",
            dir.path().join(LC).to_str().unwrap(),
            "--sidecar",
            dir.path()
                .join("launch-container.holecomp.toml")
                .to_str()
                .unwrap(),
        ],
    );
    assert!(out.starts_with("verified: on-the-control.nc is"), "{out}");
    // Without a default name, --original is asked for.
    let (code, _, err) = run_in(out_dir.path(), &["verify", "on-the-control.nc"]);
    assert_eq!(code, 1);
    assert!(err.contains("--original"), "{err}");
}

#[test]
fn verify_names_the_line_edited_by_hand() {
    let dir = corrected_copy("launch-container", LC);
    let path = dir.path().join(LC_OUT);
    let text = fs::read_to_string(&path).unwrap();
    let (n, line) = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with('X'))
        .nth(10)
        .unwrap();
    let x: String = line[1..].split(' ').next().unwrap().to_string();
    let edited = line.replacen(&x, &format!("{:.3}", x.parse::<f64>().unwrap() + 0.1), 1);
    edit(&path, line, &edited);
    // Nothing written, not even --report.
    let err = refused_in(dir.path(), &["verify", LC_OUT, "--report", "v.md"]);
    assert!(
        err.contains(&format!(
            "not verified: line {} differs: it reads `{edited}`, the correction writes `{line}`",
            n + 1
        )),
        "{err}"
    );
}

#[test]
fn verify_names_the_measurement_file_that_changed() {
    let dir = corrected_copy("launch-container", LC);
    edit(
        &dir.path().join("launch-container.refs.csv"),
        "K2,check,2950.000,550.000,0.000,2950.4220,",
        "K2,check,2950.000,550.000,0.000,2950.4230,",
    );
    let (code, _, err) = run_in(dir.path(), &["verify", LC_OUT]);
    assert_eq!(code, 1, "{err}");
    assert_mentions(
        &err,
        &[
            "not verified: launch-container.refs.csv (reference_holes.csv) has sha256",
            "changed since the correction",
        ],
    );
    // The sidecar itself.
    let dir = corrected_copy("fuselage-joint", "fuselage-joint.ngc");
    edit(
        &dir.path().join("fuselage-joint.holecomp.toml"),
        "[axis]\n",
        "[axis]\n# re-measured\n",
    );
    let (code, _, err) = run_in(dir.path(), &["verify", "fuselage-joint.corrected.ngc"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("fuselage-joint.holecomp.toml (sidecar) has sha256"),
        "{err}"
    );
}

#[test]
fn verify_refuses_a_program_without_a_stamp_or_with_a_changed_original() {
    let dir = sample_copy("launch-container");
    let (code, _, err) = run_in(dir.path(), &["verify", LC, "--original", LC]);
    assert_eq!(code, 1);
    assert!(err.contains("not verified: no stamp"), "{err}");
    ok_in(dir.path(), &["correct", LC]);
    edit(&dir.path().join(LC), "M30", "M30 ");
    let (code, _, err) = run_in(dir.path(), &["verify", LC_OUT]);
    assert_eq!(code, 1);
    assert!(
        err.contains("the original program launch-container.nc has sha256"),
        "{err}"
    );
}

#[test]
fn fewer_than_two_check_holes_is_a_warn_saying_the_honest_error_is_not_measured() {
    let dir = sample_copy("launch-container");
    let refs = dir.path().join("launch-container.refs.csv");
    let text = fs::read_to_string(&refs).unwrap();
    let kept: String = text
        .lines()
        .filter(|l| !(l.starts_with("K2,") || l.starts_with("K3,") || l.starts_with("K4,")))
        .map(|l| format!("{l}\n"))
        .collect();
    fs::write(&refs, kept).unwrap();
    let (_, err) = ok_in(dir.path(), &["correct", LC, "--report", "r.md"]);
    assert!(
        err.contains("verdict warn (workpiece: 1 check hole(s), fewer than 2: the fit's honest error is not measured"),
        "{err}"
    );
    let md = fs::read_to_string(dir.path().join("r.md")).unwrap();
    assert!(
        md.starts_with("# holecomp report: launch-container.nc\n\n**Verdict: warn**\n"),
        "{md}"
    );
    assert!(md.contains("| K1 | 18 |"), "{md}");
}

#[test]
fn batch_carries_the_verdict_and_honours_deny() {
    let dir = sample_copy("fuselage-joint");
    let (out, _) = ok_in(dir.path(), &["batch", "."]);
    let line: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    assert_eq!(line["status"], "corrected", "{out}");
    assert_eq!(line["verdict"], "warn", "{out}");
    let dir = sample_copy("fuselage-joint");
    let before = files(dir.path());
    let (code, out, err) = run_in(dir.path(), &["batch", ".", "--deny", "warn"]);
    assert_eq!(code, 1, "{out}{err}");
    let line: serde_json::Value = serde_json::from_str(out.lines().next().unwrap()).unwrap();
    assert_eq!(line["status"], "error", "{out}");
    assert!(
        line["error"]
            .as_str()
            .unwrap()
            .contains("the verdict is warn"),
        "{out}"
    );
    assert_eq!(files(dir.path()), before, "nothing may be written");
}

#[test]
fn an_axis_component_that_explains_its_variance_is_ok_with_its_figures() {
    let dir = sample_copy("fuselage-joint");
    edit(
        &dir.path().join("fuselage-joint.holecomp.toml"),
        "components = [\"x\", \"y\"]",
        "components = [\"x\"]",
    );
    let (_, err) = ok_in(
        dir.path(),
        &[
            "correct",
            "fuselage-joint.ngc",
            "--deny",
            "warn",
            "--report",
            "r.json",
        ],
    );
    assert!(
        err.lines().next().unwrap().ends_with("; verdict ok"),
        "{err}"
    );
    let v: serde_json::Value = read_json(dir.path().join("r.json"));
    let axis = &v["verdict"]["checks"][0];
    assert_eq!(axis["subject"], "axis");
    assert_eq!(axis["level"], "ok");
    assert_eq!(
        axis["reason"],
        "x: R² 98.5 %, leave-one-out RMSD 0.0043 mm vs raw spread 0.0339 mm"
    );
}

/// `verify` works on a Klartext program too: the Heidenhain sample's correction
/// verifies, and a number edited on the control is named with its line.
#[test]
fn verify_checks_a_heidenhain_program() {
    let tmp = tempfile::tempdir().unwrap();
    // The sample reads the launch-container's reference holes from its sibling folder.
    for name in ["heidenhain-launch-container", "launch-container"] {
        let from = crate::common::root().join("samples").join(name);
        let to = tmp.path().join(name);
        fs::create_dir(&to).unwrap();
        for e in fs::read_dir(&from).unwrap() {
            let p = e.unwrap().path();
            if !p.to_string_lossy().contains(".corrected.") {
                fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    let dir = tmp.path().join("heidenhain-launch-container");
    ok_in(&dir, &["correct", "heidenhain-launch-container.h"]);
    let out = "heidenhain-launch-container.corrected.h";
    let before = files(&dir);
    let (code, said, err) = run_in(&dir, &["verify", out]);
    assert_eq!(code, 0, "{err}");
    assert!(said.contains("verified:"), "{said}{err}");
    assert_eq!(files(&dir), before, "verify writes nothing");
    // One X of a positioning block changed by a micrometre on the control.
    let text = fs::read_to_string(dir.join(out)).unwrap();
    let (i, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.contains(" L ") && l.contains(" X+"))
        .expect("a positioning block with X");
    let x = line.find(" X+").unwrap() + 3;
    let end = x + line[x..].find(' ').unwrap();
    let v: f64 = line[x..end].parse().unwrap();
    let edited = format!("{}{:.3}{}", &line[..x], v + 0.001, &line[end..]);
    edit(&dir.join(out), line, &edited);
    let (code, _, err) = run_in(&dir, &["verify", out]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains(&format!("line {} differs", i + 1)), "{err}");
}
