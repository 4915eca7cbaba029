//! The samples: snapshots of the corrected programs and reports, the command line,
//! `verify` and `--units`.

use super::*;
use crate::common::{ok_in, run_in};

/// The shared snapshot settings, with the folder named from the repository root (this
/// file is one level deeper than the others).
fn settings() -> insta::Settings {
    let mut s = snapshot_settings();
    s.set_snapshot_path(root().join("snapshots"));
    s
}

// ---------------------------------------------------------------------------------------
// The samples: snapshots of the corrected programs and reports, and the command line.

struct Job {
    rel: String,
    src: Vec<u8>,
    sidecar: holecomp::sidecar::Sidecar,
    models: Models,
    corrected: holecomp::correct::Corrected,
}

impl Job {
    fn new(rel: &str) -> Job {
        let path = PathBuf::from(rel);
        let src = fs::read(root().join(&path)).unwrap();
        let d = Dialect::for_path(&path);
        assert_eq!(d.name, "heidenhain");
        let sidecar_path = path.with_file_name(format!(
            "{}.holecomp.toml",
            path.file_stem().unwrap().to_string_lossy()
        ));
        let sidecar =
            holecomp::sidecar::load(&sidecar_path).unwrap_or_else(|e| panic!("{rel}: {e}"));
        let models = Models::fit(&sidecar).unwrap();
        let fe = front(&root().join(&path), &src);
        let corrected = correct_with(&src, &d, fe.as_ref(), &sidecar, &models, false)
            .unwrap_or_else(|e| panic!("{rel}: {e}"));
        Job {
            rel: rel.to_string(),
            src,
            sidecar,
            models,
            corrected,
        }
    }

    fn render(&self, ext: &str) -> String {
        let (stem, e) = self.rel.rsplit_once('.').unwrap();
        let r = Report {
            program: self.rel.clone(),
            output: format!("{stem}.corrected.{e}"),
            dialect: "heidenhain".into(),
            source: &self.src,
            sidecar: &self.sidecar,
            models: &self.models,
            corrected: &self.corrected,
        };
        String::from_utf8(
            r.render_for(Path::new(&format!("r.{ext}")), Color::Never)
                .unwrap(),
        )
        .unwrap()
    }
}

#[test]
fn corrected_samples_and_reports_are_snapshotted() {
    let jobs = [
        "samples/heidenhain-launch-container/heidenhain-launch-container.h",
        "samples/heidenhain-pattern/heidenhain-pattern.h",
        "samples/heidenhain-point-table/heidenhain-point-table.h",
        "samples/heidenhain-point-table/heidenhain-point-table.pnt",
    ];
    for rel in jobs {
        let j = Job::new(rel);
        let name = Path::new(rel)
            .file_name()
            .unwrap()
            .to_string_lossy()
            .replace('.', "_");
        let out = String::from_utf8(j.corrected.output.clone()).unwrap();
        settings().bind(|| {
            insta::assert_snapshot!(format!("heidenhain__{name}__corrected"), out);
            insta::assert_snapshot!(format!("heidenhain__{name}__md"), j.render("md"));
        });
    }
}

#[test]
fn the_program_that_uses_a_table_gets_only_the_stamp() {
    let j = Job::new("samples/heidenhain-point-table/heidenhain-point-table.h");
    // The stamp: a comment block taking END PGM's number 8, END PGM taking 9.
    assert_eq!(j.corrected.patches.len(), 2, "{:?}", j.corrected.patches);
    assert!(j.corrected.patches[0].text.starts_with("8 ; holecomp "));
    assert_eq!(j.corrected.patches[1].text, "9");
    assert!(j.corrected.holes.is_empty());
    assert!(j
        .corrected
        .warnings
        .iter()
        .any(|w| w.message.contains("point table")));
    // The table itself: every visible row moved, the hidden one and every other byte kept.
    let t = Job::new("samples/heidenhain-point-table/heidenhain-point-table.pnt");
    assert_eq!(t.corrected.holes.len(), 20);
    let out = String::from_utf8(t.corrected.output.clone()).unwrap();
    let src = String::from_utf8(t.src.clone()).unwrap();
    assert_eq!(out.lines().count(), src.lines().count());
    for (a, b) in src.lines().zip(out.lines()) {
        assert_eq!(a.len(), b.len());
        if a.contains("      1     ") || !a.starts_with(|c: char| c.is_ascii_digit()) {
            assert_eq!(a, b, "a hidden row, the header and BEGIN/[END] are kept");
        } else {
            assert_ne!(a, b);
        }
    }
    assert!(out.contains("\r\n") && !out.replace("\r\n", "").contains('\n'));
}

/// The samples with the launch-container measurements they share, in a temporary folder.
fn samples_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for s in SAMPLES.iter().chain(["launch-container"].iter()) {
        let to = dir.path().join(s);
        fs::create_dir(&to).unwrap();
        for e in fs::read_dir(root().join("samples").join(s)).unwrap() {
            let p = e.unwrap().path();
            if !p.to_string_lossy().contains(".corrected.") {
                fs::copy(&p, to.join(p.file_name().unwrap())).unwrap();
            }
        }
    }
    dir
}

#[test]
fn the_command_line_works_on_h_and_pnt_by_extension() {
    let dir = samples_copy();
    let lc = dir
        .path()
        .join("heidenhain-launch-container/heidenhain-launch-container.h");
    let o = bin()
        .arg("holes")
        .arg(&lc)
        .args(["--format", "csv"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 277);
    let pnt = dir
        .path()
        .join("heidenhain-point-table/heidenhain-point-table.pnt");
    let o = bin().arg("holes").arg(&pnt).output().unwrap();
    assert!(o.status.success());
    let o = bin().arg("check").arg(&lc).output().unwrap();
    assert!(o.status.success());
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("276 drill point(s)"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A refusal names file:line:col and exits 1.
    let bad = root().join("tests/data/heidenhain/err/cycle-220.h");
    let o = bin().arg("check").arg(&bad).output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("cycle-220.h:3:3"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // correct: the stamp after BEGIN PGM, reports, and a second run refused as stamped.
    let o = bin()
        .arg("correct")
        .arg(&lc)
        .arg("--report")
        .arg(dir.path().join("lc.diff"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let out =
        fs::read_to_string(lc.with_file_name("heidenhain-launch-container.corrected.h")).unwrap();
    // The stamp is the block before END PGM, numbered in sequence.
    let lines: Vec<&str> = out.lines().collect();
    let n = lines.len();
    assert!(
        lines[n - 2].starts_with("614 ; holecomp "),
        "{}",
        lines[n - 2]
    );
    assert!(lines[n - 1].starts_with("615 END PGM"), "{}", lines[n - 1]);
    let again = lc.with_file_name("heidenhain-launch-container.corrected.h");
    let o = bin()
        .arg("correct")
        .arg(&again)
        .arg("--sidecar")
        .arg(lc.with_file_name("heidenhain-launch-container.holecomp.toml"))
        .arg("-o")
        .arg(dir.path().join("twice.h"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("stamp"));
    // The program's output may not overwrite the table it reads.
    let pt = pnt.with_extension("h");
    let o = bin()
        .arg("correct")
        .arg(&pt)
        .arg("-o")
        .arg(&pnt)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("point table"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let o = bin().arg("correct").arg(&pnt).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(pnt
        .with_file_name("heidenhain-point-table.corrected.pnt")
        .exists());
}

#[test]
fn batch_finds_and_corrects_klartext_programs_and_tables() {
    let dir = samples_copy();
    let out = dir.path().join("out");
    let o = bin()
        .arg("batch")
        .arg(dir.path().join("heidenhain-pattern"))
        .arg(dir.path().join("heidenhain-point-table"))
        .arg("--out-dir")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".corrected."))
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "heidenhain-pattern.corrected.h",
            "heidenhain-point-table.corrected.h",
            "heidenhain-point-table.corrected.pnt"
        ]
    );
}

#[test]
fn refusal_messages_are_snapshotted() {
    // One snapshot of every refused fixture's diagnostics as `check` prints them, so a
    // reviewer reads every message (and what it says to do) in one place.
    let dir = root().join("tests/data/heidenhain/err");
    let mut files: Vec<PathBuf> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "h"))
        .collect();
    files.sort();
    let mut text = String::new();
    for p in files {
        let src = fs::read(&p).unwrap();
        let (_, diags) = listed(&p, &src);
        let name = format!(
            "tests/data/heidenhain/err/{}",
            p.file_name().unwrap().to_string_lossy()
        );
        text.push_str(&holecomp::syntax::diagnostic::render_all(
            &name, &src, &diags, 50,
        ));
        text.push('\n');
    }
    settings().bind(|| insta::assert_snapshot!("heidenhain__check_err", text));
}

// ---------------------------------------------------------------------------------------
// `verify` on a corrected point table and on a program that uses one; `--units` against
// the units a program or table states.

#[test]
fn verify_checks_a_corrected_point_table_byte_for_byte_and_names_an_edited_row() {
    let dir = samples_copy();
    let d = dir.path().join("heidenhain-point-table");
    for f in ["heidenhain-point-table.pnt", "heidenhain-point-table.h"] {
        ok_in(&d, &["correct", f]);
    }
    // The table itself: no stamp (every byte but the numbers kept), recomputed instead.
    let table = d.join("heidenhain-point-table.corrected.pnt");
    let text = fs::read_to_string(&table).unwrap();
    assert!(!text.contains("holecomp"), "{text}");
    let (code, said, err) = run_in(&d, &["verify", "heidenhain-point-table.corrected.pnt"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        said.starts_with("verified: heidenhain-point-table.corrected.pnt is holecomp")
            && said.contains("a point table carries no stamp"),
        "{said}"
    );
    // The program that uses the table verifies with the table beside it.
    let (code, said, err) = run_in(&d, &["verify", "heidenhain-point-table.corrected.h"]);
    assert_eq!(code, 0, "{err}");
    assert!(said.starts_with("verified:"), "{said}");
    // Row NR 12 edited by one unit in Y on the control: the line and the row are named.
    let (i, line) = text
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("12 "))
        .unwrap();
    let y = line.split_whitespace().nth(2).unwrap();
    let v: f64 = y.parse().unwrap();
    let edited = line.replacen(y, &format!("{:+.3}", v + 0.001), 1);
    assert_ne!(edited, line);
    fs::write(&table, text.replacen(line, &edited, 1)).unwrap();
    let (code, _, err) = run_in(&d, &["verify", "heidenhain-point-table.corrected.pnt"]);
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains(&format!("line {} differs", i + 1)) && err.contains("row NR 12"),
        "{err}"
    );
    // A table named otherwise needs --original; one that is no correction of it fails.
    let other = d.join("other.pnt");
    fs::copy(d.join("heidenhain-point-table.pnt"), &other).unwrap();
    let (code, _, err) = run_in(
        &d,
        &[
            "verify",
            "other.pnt",
            "--original",
            "heidenhain-point-table.pnt",
            "--sidecar",
            "heidenhain-point-table.holecomp.toml",
        ],
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("line 3 differs") && err.contains("row NR 0"),
        "{err}"
    );
}

#[test]
fn units_on_the_command_line_must_agree_with_the_table_and_the_program() {
    let dir = samples_copy();
    let d = dir.path().join("heidenhain-point-table");
    // The table says MM: --units mm is accepted, --units inch refused with the BEGIN line.
    ok_in(
        &d,
        &[
            "correct",
            "heidenhain-point-table.pnt",
            "--units",
            "mm",
            "-o",
            "a.pnt",
        ],
    );
    for cmd in [&["holes"][..], &["check"], &["correct", "-o", "b.pnt"]] {
        let mut args = cmd.to_vec();
        args.extend(["heidenhain-point-table.pnt", "--units", "inch"]);
        let (code, _, err) = run_in(&d, &args);
        assert_eq!(code, 1, "{args:?}: {err}");
        assert!(
            err.contains("heidenhain-point-table.pnt:1:1")
                && err.contains("the point table is in mm (its BEGIN line) but --units says inch"),
            "{args:?}: {err}"
        );
    }
    assert!(!d.join("b.pnt").exists());
    // The program: its BEGIN PGM line against --units.
    let (code, _, err) = run_in(
        &d,
        &["check", "heidenhain-point-table.h", "--units", "inch"],
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("the program is in mm (its BEGIN PGM line) but --units says inch"),
        "{err}"
    );
    // A table whose BEGIN line names no units is refused, unless --units states them.
    let src = fs::read_to_string(d.join("heidenhain-point-table.pnt")).unwrap();
    fs::write(d.join("bare.pnt"), src.replacen(".PNT MM", ".PNT", 1)).unwrap();
    let (code, _, err) = run_in(&d, &["holes", "bare.pnt", "--format", "csv"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("does not say MM or INCH"), "{err}");
    let (code, mm, err) = run_in(
        &d,
        &["holes", "bare.pnt", "--format", "csv", "--units", "mm"],
    );
    assert_eq!(code, 0, "{err}");
    let (_, listed, _) = run_in(
        &d,
        &["holes", "heidenhain-point-table.pnt", "--format", "csv"],
    );
    assert_eq!(mm, listed);
    let (code, inch, err) = run_in(
        &d,
        &["holes", "bare.pnt", "--format", "csv", "--units", "inch"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(inch.contains("inch") && !listed.contains("inch"), "{inch}");
}

/// The tool-axis shift is carried alike in every dialect: the Klartext launch-container
/// sample (Q203 moved, copies of the CYCL DEF) drills each hole where the Fanuc sample of
/// the same job (R and Z of G81 moved together) drills it, Z (bottom) and R included.
#[test]
fn the_klartext_sample_drills_where_the_fanuc_sample_of_the_same_job_drills() {
    let k = Job::new("samples/heidenhain-launch-container/heidenhain-launch-container.h");
    let path = root().join("samples/launch-container/launch-container.nc");
    let src = fs::read(&path).unwrap();
    let d = Dialect::for_path(&path);
    let side = holecomp::sidecar::load(&path.with_extension("holecomp.toml")).unwrap();
    let models = Models::fit(&side).unwrap();
    let f = holecomp::correct::correct(&src, &d, &side, &models, false).unwrap();
    assert_eq!(k.corrected.holes.len(), f.holes.len());
    assert_eq!(k.corrected.holes.len(), 276);
    for (a, b) in k.corrected.holes.iter().zip(&f.holes) {
        assert_eq!(
            [a.hole.x, a.hole.y, a.hole.z, a.hole.r],
            [b.hole.x, b.hole.y, b.hole.z, b.hole.r]
        );
        for i in 0..4 {
            assert!(
                within(a.written[i], b.written[i], Units::Mm),
                "hole {}: {:?} against {:?}",
                a.hole.index,
                a.written,
                b.written
            );
        }
        // Depth below the surface kept: bottom and R moved by the same shift.
        let (dz, dr) = (a.written[2] - a.hole.z, a.written[3] - a.hole.r);
        assert!((dz - dr).abs() < 1.5e-3, "hole {}: {dz} {dr}", a.hole.index);
    }
}
