//! The Heidenhain Klartext front end: lexer round trip on every `.h`/`.pnt` file, hole
//! lists against hand-computed CSVs, refusals at the documented line and column, the
//! synthetic rewrite (re-parses to the moved holes within half a unit; nothing but
//! numbers, inserted words, inserted cycle definitions and the stamp changed), property
//! tests on generated programs, snapshots of the corrected samples and their reports, and
//! the command line (`holes`, `check`, `correct`, `batch`, `verify`) by extension.
//! `props`: generated and mutated programs; `samples`: the samples, reports and command
//! line.

mod props;
mod samples;

use crate::common::{bin, expected, root, shift, snapshot_settings};
use holecomp::correct::{Corrected, FrontEnd, Job, Models, Refusal};
use holecomp::dialect::Dialect;
use holecomp::heidenhain::{self, lex, program, PointTable, Program, Tables};
use holecomp::interp::DrillPoint;
use holecomp::report::{diff::Color, Report};
use holecomp::rewrite::{apply, Patch, Target};
use holecomp::syntax::{LineIndex, Severity};
use holecomp::units::Units;
use proptest::prelude::*;
use std::fs;
use std::path::{Path, PathBuf};

/// `correct` through the front end `fe`, in memory.
fn correct_with(
    src: &[u8],
    d: &Dialect,
    fe: &dyn FrontEnd,
    side: &holecomp::sidecar::Sidecar,
    models: &Models,
    force: bool,
) -> Result<Corrected, Refusal> {
    Job {
        front: Some(fe),
        force,
        ..Job::new(d, side, models)
    }
    .in_memory(src)
}

const SAMPLES: [&str; 3] = [
    "heidenhain-launch-container",
    "heidenhain-point-table",
    "heidenhain-pattern",
];

fn klartext_files() -> Vec<PathBuf> {
    let mut dirs = vec![
        root().join("tests/data/heidenhain/ok"),
        root().join("tests/data/heidenhain/err"),
        root().join("tests/data/heidenhain/fuzz"),
    ];
    dirs.extend(SAMPLES.iter().map(|s| root().join("samples").join(s)));
    let mut out = Vec::new();
    for d in dirs {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            if (ext == "h" || ext == "pnt") && !p.to_string_lossy().contains(".corrected.") {
                out.push(p);
            }
        }
    }
    out.sort();
    assert!(out.len() >= 40, "only {} Klartext files", out.len());
    out
}

/// The tables a program selects, read from its folder.
fn tables_beside(path: &Path, src: &[u8]) -> Tables {
    heidenhain::tables_used(src)
        .into_iter()
        .filter_map(|n| {
            let f = path.parent().unwrap().join(program::table_file_name(&n));
            fs::read(f).ok().map(|b| (n, b))
        })
        .collect()
}

fn front(path: &Path, src: &[u8]) -> Box<dyn FrontEnd> {
    if heidenhain::is_table_path(path) {
        Box::new(PointTable::default())
    } else {
        Box::new(Program {
            tables: tables_beside(path, src),
            units: None,
        })
    }
}

/// Every hole of a file as the `holes` command lists it.
fn listed(path: &Path, src: &[u8]) -> (Vec<DrillPoint>, Vec<holecomp::syntax::Diagnostic>) {
    if heidenhain::is_table_path(path) {
        heidenhain::table_holes(src)
    } else {
        heidenhain::holes(src, &tables_beside(path, src))
    }
}

#[test]
fn lexer_round_trip_on_every_klartext_file() {
    for p in klartext_files() {
        let src = fs::read(&p).unwrap();
        let (toks, _) = lex::lex(&src);
        let mut glued = Vec::new();
        let mut at = 0;
        for t in &toks {
            assert_eq!(t.start as usize, at, "{}: gap at byte {at}", p.display());
            glued.extend_from_slice(t.bytes(&src));
            at = t.end as usize;
        }
        assert_eq!(glued, src, "{}", p.display());
        // Blocks cover every token once, in order.
        let blocks = lex::blocks(&toks, src.len());
        let mut next = 0;
        for b in &blocks {
            assert_eq!(b.toks.start, next, "{}", p.display());
            next = b.toks.end;
        }
        assert_eq!(next, toks.len(), "{}", p.display());
    }
}

fn hand_lists() -> Vec<(PathBuf, PathBuf)> {
    let mut out = Vec::new();
    let ok = root().join("tests/data/heidenhain/ok");
    for e in fs::read_dir(&ok).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if let Some(stem) = name.strip_suffix(".holes.csv") {
            out.push((
                ok.join(stem.to_string() + if stem.ends_with(".pnt") { "" } else { ".h" }),
                p.clone(),
            ));
        }
    }
    for s in SAMPLES {
        let d = root().join("samples").join(s);
        out.push((
            d.join(format!("{s}.h")),
            d.join(format!("{s}.holes.expected.csv")),
        ));
    }
    let d = root().join("samples/heidenhain-point-table");
    out.push((
        d.join("heidenhain-point-table.pnt"),
        d.join("heidenhain-point-table.pnt.holes.expected.csv"),
    ));
    out.sort();
    assert!(out.len() >= 11, "{out:?}");
    out
}

#[test]
fn holes_equal_the_hand_computed_csvs() {
    let mut failures = Vec::new();
    for (prog, csv) in hand_lists() {
        let src = fs::read(&prog).unwrap_or_else(|e| panic!("{}: {e}", prog.display()));
        let (holes, diags) = listed(&prog, &src);
        if let Some(e) = diags.iter().find(|d| d.severity == Severity::Error) {
            failures.push(format!("{}: refused: {}", prog.display(), e.message));
            continue;
        }
        let want = expected(&csv);
        if want.len() != holes.len() {
            failures.push(format!(
                "{}: {} holes, want {}",
                prog.display(),
                holes.len(),
                want.len()
            ));
            continue;
        }
        let d = heidenhain::dialect();
        for (h, w) in holes.iter().zip(&want) {
            let got = [h.x, h.y, h.z, h.r];
            let exp = [w.x, w.y, w.z, w.r];
            let same = (0..4).all(|k| (got[k] - exp[k]).abs() < 1e-9);
            if !same || h.line != w.line || h.cycle.name(&d) != w.cycle || h.index != w.index {
                failures.push(format!(
                    "{}: hole {}: got {:?} line {} {}, want {w:?}",
                    prog.display(),
                    h.index,
                    got,
                    h.line,
                    h.cycle.name(&d)
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn refused_programs_fail_at_the_documented_line_and_column() {
    let dir = root().join("tests/data/heidenhain/err");
    let readme = fs::read_to_string(dir.join("README.md")).unwrap();
    let mut rows = 0;
    let mut failures = Vec::new();
    for line in readme.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 || !cells[1].starts_with('`') {
            continue;
        }
        let file = cells[1].trim_matches('`');
        let Some((l, c)) = cells[2].split_once(':') else {
            continue;
        };
        let want: (usize, usize) = (l.parse().unwrap(), c.parse().unwrap());
        rows += 1;
        let p = dir.join(file);
        let src = fs::read(&p).unwrap_or_else(|e| panic!("{file}: {e}"));
        let (_, diags) = listed(&p, &src);
        match diags.iter().find(|d| d.severity == Severity::Error) {
            Some(e) => {
                let at = LineIndex::new(&src).line_col(e.range.start);
                if at != want {
                    failures.push(format!(
                        "{file}: refused at {at:?}, documented {want:?}: {}",
                        e.message
                    ));
                }
                if e.help.as_deref().is_none_or(str::is_empty) {
                    failures.push(format!(
                        "{file}: the error says not what to do: {}",
                        e.message
                    ));
                }
            }
            None => failures.push(format!("{file}: accepted")),
        }
    }
    let files = fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "h")
        })
        .count();
    assert_eq!(rows, files, "every err file has a README row");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// What a patch may be: a number replaced by a number, a block number by a block number
/// (after an inserted block), an inserted axis word, an inserted copy of a cycle
/// definition whose only differences are Q203 and its block number, the stamp (a comment
/// block), or (in a point table) a number with the blanks after it replaced by a number
/// and blanks.
fn patch_is_allowed(src: &[u8], p: &Patch) -> Result<(), String> {
    let old = String::from_utf8_lossy(&src[p.range.clone()]).to_string();
    let num = |s: &str| lex::number(s.trim_end_matches(' ').as_bytes()).is_some();
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    let at_block_start = src[..p.range.start]
        .iter()
        .rev()
        .take_while(|b| **b != b'\n' && **b != b'\r')
        .all(|b| *b == b' ' || *b == b'\t');
    if digits(&old) && digits(&p.text) && at_block_start {
        return Ok(());
    }
    if !old.is_empty() {
        let same_len = old.trim_end_matches(' ').len() == old.len() || old.len() == p.text.len();
        if num(&old) && num(&p.text) && p.text.starts_with(['+', '-']) && same_len {
            return Ok(());
        }
        return Err(format!("replaced `{old}` by `{}`", p.text));
    }
    let t = p.text.as_str();
    if let Some(rest) = t
        .strip_prefix(" X")
        .or(t.strip_prefix(" Y"))
        .or(t.strip_prefix(" Z"))
    {
        if num(rest) && rest.starts_with(['+', '-']) {
            return Ok(());
        }
    }
    let t = t.trim_start_matches(|c: char| c.is_ascii_digit());
    if t.trim_start().starts_with("; holecomp ") && t.contains("program-sha256=") {
        return Ok(());
    }
    if t.contains("CYCL DEF") {
        let norm = |s: &str| -> String {
            let mut out = String::new();
            let mut rest = s;
            while let Some(i) = rest.find("Q203=") {
                out.push_str(&rest[..i + 5]);
                rest = rest[i + 5..].trim_start_matches(|c: char| {
                    c == '+' || c == '-' || c == '.' || c.is_ascii_digit()
                });
            }
            out.push_str(rest);
            out
        };
        if norm(&String::from_utf8_lossy(src)).contains(&norm(t)) {
            return Ok(());
        }
    }
    Err(format!("inserted `{t}`"))
}

/// The one read-back rule (`rewrite::resolution`).
fn within(actual: f64, target: f64, u: Units) -> bool {
    holecomp::rewrite::resolution::within_half_unit(
        actual,
        target,
        heidenhain::dialect().min_decimals(u),
    )
}

/// Moves every hole by the synthetic shift, applies the patches, reads the output back.
fn synthetic_round_trip(path: &Path, src: &[u8]) -> Vec<String> {
    let fe = front(path, src);
    let mut targets = Vec::new();
    let rw = fe.rewrite(src, &mut |h| {
        let t = Target::moved(h, shift(h));
        targets.push((h.clone(), t));
        t
    });
    let name = path.display();
    if rw.has_errors() {
        return vec![format!(
            "{name}: refused: {:?}",
            rw.diagnostics
                .iter()
                .find(|d| d.severity == Severity::Error)
                .map(|d| &d.message)
        )];
    }
    let mut failures = Vec::new();
    for p in &rw.patches {
        if let Err(e) = patch_is_allowed(src, p) {
            failures.push(format!("{name}: {e}"));
        }
    }
    let out = match apply(src, &rw.patches) {
        Ok(o) => o,
        Err(e) => return vec![format!("{name}: {e}")],
    };
    let (again, diags) = fe.holes(&out);
    if let Some(e) = diags.iter().find(|d| d.severity == Severity::Error) {
        failures.push(format!("{name}: the output is refused: {}", e.message));
        return failures;
    }
    if again.len() != targets.len() {
        failures.push(format!(
            "{name}: {} holes after, {} before",
            again.len(),
            targets.len()
        ));
        return failures;
    }
    for ((h, t), a) in targets.iter().zip(&again) {
        let want = [t.x, t.y, t.z, t.r];
        let got = [a.x, a.y, a.z, a.r];
        for k in 0..4 {
            if !within(got[k], want[k], h.units) {
                failures.push(format!(
                    "{name}: hole {} (line {}): {} is {} instead of {}",
                    h.index,
                    h.line,
                    ["X", "Y", "Z", "R"][k],
                    got[k],
                    want[k]
                ));
            }
        }
    }
    // A point table keeps its columns: every line as long as before.
    if heidenhain::is_table_path(path) {
        let a: Vec<usize> = src.split(|b| *b == b'\n').map(<[u8]>::len).collect();
        let b: Vec<usize> = out.split(|b| *b == b'\n').map(<[u8]>::len).collect();
        if a != b {
            failures.push(format!("{name}: the table's columns moved"));
        }
    }
    failures
}

fn ok_programs() -> Vec<PathBuf> {
    klartext_files()
        .into_iter()
        .filter(|p| {
            let p = p.to_string_lossy();
            !p.contains("/err/") && !p.contains("/fuzz/")
        })
        .collect()
}

#[test]
fn synthetic_rewrite_reads_back_and_changes_only_numbers_words_and_definitions() {
    let mut failures = Vec::new();
    let mut moved = 0;
    for p in ok_programs() {
        let src = fs::read(&p).unwrap();
        failures.extend(synthetic_round_trip(&p, &src));
        moved += 1;
    }
    assert!(moved >= 10);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_different_tool_axis_shift_inserts_a_cycle_definition_before_the_hole() {
    let src = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX M99\n3 L X+20 FMAX M99\n4 L X+30 FMAX M99\n5 END PGM T MM\n";
    let fe = Program::default();
    // Holes 0 and 2 sink 0.1 mm, hole 1 rises 0.2 mm.
    let rw = fe.rewrite(src, &mut |h| {
        Target::moved(h, [0.0, 0.0, if h.index == 1 { 0.2 } else { -0.1 }])
    });
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = String::from_utf8(apply(src, &rw.patches).unwrap()).unwrap();
    assert_eq!(
        out,
        "0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=-0.100 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX M99\n3 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0.200 Q204=+10 Q211=+0\n4 L X+20 FMAX M99\n5 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=-0.100 Q204=+10 Q211=+0\n6 L X+30 FMAX M99\n7 END PGM T MM\n",
        "the copies are numbered in sequence and every later block follows them"
    );
}

#[test]
fn modal_positions_get_the_words_they_now_need() {
    // Hole 0 moves in Y; the X-only block after it must get the original Y back when it
    // is not a hole, and its own corrected Y when it is one.
    let src = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX M99\n3 L X+20 FMAX\n4 L IX+10 FMAX M99\n5 END PGM T MM\n";
    let fe = Program::default();
    let rw = fe.rewrite(src, &mut |h| {
        Target::moved(h, [0.25, if h.index == 0 { 0.5 } else { -0.5 }, 0.0])
    });
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = String::from_utf8(apply(src, &rw.patches).unwrap()).unwrap();
    assert_eq!(
        out,
        "0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10.250 Y+10.500 R0 FMAX M99\n3 L X+20 Y+10.000 FMAX\n4 L IX+10.250 Y+9.500 FMAX M99\n5 END PGM T MM\n"
    );
}

#[test]
fn two_holes_from_one_positioning_block_that_move_differently_are_refused() {
    let src = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX\n3 CYCL CALL\n4 CYCL CALL\n5 END PGM T MM\n";
    let fe = Program::default();
    let rw = fe.rewrite(src, &mut |h| Target::moved(h, [h.index as f64, 0.0, 0.0]));
    let e = rw
        .diagnostics
        .iter()
        .find(|d| d.severity == Severity::Error)
        .expect("refused");
    assert!(
        e.message.contains("positioning block at line 3"),
        "{}",
        e.message
    );
    assert!(rw.patches.is_empty());
}

#[test]
fn odd_bytes_in_blocks_are_refused_not_panicked_on() {
    for src in [
        "0 BEGIN PGM T MM\n1 L \u{e9}X+1 M99\n".as_bytes(),
        b"0 BEGIN PGM T MM\n1 CYCL\n2 CYCL DEF\n3 CYCL CALL POS\n4 SEL\n5 PATTERN\n6 FN\n7 L\n",
        b"L X+1 Y+1 M99\n\"",
        b"\xff\xfe CYCL DEF 200 Q201=\xe9",
    ] {
        let (_, diags) = heidenhain::holes(src, &Tables::new());
        assert!(
            diags.iter().any(|d| d.severity == Severity::Error),
            "{}",
            String::from_utf8_lossy(src)
        );
    }
}

#[test]
fn the_read_back_check_catches_a_number_off_by_one_unit() {
    // The mutation check of the synthetic round trip: a corrected X written one unit off
    // must be seen by re-parsing, so the round-trip test above can fail.
    let p = root().join("tests/data/heidenhain/ok/cycles.h");
    let src = fs::read(&p).unwrap();
    let fe = front(&p, &src);
    let mut targets = Vec::new();
    let rw = fe.rewrite(&src, &mut |h| {
        let t = Target::moved(h, shift(h));
        targets.push(t);
        t
    });
    let mut patches = rw.patches.clone();
    let k = patches.iter().position(|p| !p.range.is_empty()).unwrap();
    let v = heidenhain::read_number(&patches[k].text) + 0.001;
    patches[k].text = heidenhain::write_number(v, 3, 3);
    let out = apply(&src, &patches).unwrap();
    let (again, _) = fe.holes(&out);
    let off = targets.iter().zip(&again).any(|(t, a)| {
        [t.x - a.x, t.y - a.y, t.z - a.z, t.r - a.r]
            .iter()
            .any(|d| !within(*d, 0.0, Units::Mm))
    });
    assert!(off, "a changed number went unnoticed");
}

#[test]
fn the_library_correct_dispatches_klartext_by_dialect() {
    let (side, models) = fuzz_setup();
    let d = Dialect::builtin("heidenhain").unwrap();
    for rel in [
        "tests/data/heidenhain/ok/cycles.h",
        "tests/data/heidenhain/ok/point-table.pnt",
    ] {
        let src = fs::read(root().join(rel)).unwrap();
        let c = holecomp::correct::correct(&src, &d, side, models, false)
            .unwrap_or_else(|e| panic!("{rel}: {e}"));
        assert!(!c.holes.is_empty() && !c.patches.is_empty(), "{rel}");
    }
}

#[test]
fn m91_machine_positions_are_unknown_in_program_coordinates() {
    // A retract in machine coordinates is fine; a hole at a machine-referenced X/Y is not.
    let ok = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L Z-5 R0 FMAX M91\n3 L X+10 Y+10 R0 FMAX M99\n4 END PGM T MM\n";
    let (holes, diags) = heidenhain::holes(ok, &Tables::new());
    assert_eq!(holes.len(), 1, "{diags:?}");
    let bad = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX M91 M99\n3 END PGM T MM\n";
    let (_, diags) = heidenhain::holes(bad, &Tables::new());
    let e = diags
        .iter()
        .find(|d| d.severity == Severity::Error)
        .expect("refused");
    assert!(e.message.contains("not known"), "{}", e.message);
}

#[test]
fn m140_mb_max_makes_z_unknown() {
    let src = b"0 BEGIN PGM T MM\n1 CYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\n2 L X+10 Y+10 R0 FMAX M99\n3 L M140 MB MAX\n4 L IZ-5 FMAX\n5 END PGM T MM\n";
    let (holes, diags) = heidenhain::holes(src, &Tables::new());
    assert_eq!(holes.len(), 1);
    let e = diags
        .iter()
        .find(|d| d.severity == Severity::Error)
        .expect("IZ from an unknown Z");
    assert_eq!(LineIndex::new(src).line_col(e.range.start), (5, 5));
}

#[test]
fn numbers_are_written_klartext_style() {
    assert_eq!(heidenhain::write_number(100.4126, 0, 3), "+100.413");
    assert_eq!(heidenhain::write_number(-0.0001, 0, 3), "+0.000");
    assert_eq!(heidenhain::write_number(-2.5, 0, 4), "-2.5000");
    assert_eq!(heidenhain::write_number(1.23456, 5, 3), "+1.23456");
}

/// The launch-container measurements, extrapolating and without a limit (as the fuzz
/// target has them).
fn fuzz_setup() -> &'static (holecomp::sidecar::Sidecar, Models) {
    static S: std::sync::OnceLock<(holecomp::sidecar::Sidecar, Models)> =
        std::sync::OnceLock::new();
    S.get_or_init(|| {
        let p = root().join("samples/launch-container/launch-container.holecomp.toml");
        let text = fs::read_to_string(&p)
            .unwrap()
            .replace("outside = \"refuse\"", "outside = \"extrapolate\"")
            .replace("[gravity]\n", "[gravity]\noutside = \"extrapolate\"\n")
            .replace("max_correction = 4.0", "");
        let side = holecomp::sidecar::parse(&text, &p).unwrap();
        let models = Models::fit(&side).unwrap();
        (side, models)
    })
}

/// A program without block numbers gets none: the copies are inserted as written and no
/// other byte changes (the control numbers such a program itself).
#[test]
fn a_program_without_block_numbers_gets_unnumbered_copies() {
    let src = b"BEGIN PGM T MM\nCYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0 Q204=+10 Q211=+0\nL X+10 Y+10 R0 FMAX M99\nL X+20 FMAX M99\nEND PGM T MM\n";
    let fe = Program::default();
    let rw = fe.rewrite(src, &mut |h| {
        Target::moved(h, [0.0, 0.0, if h.index == 1 { 0.2 } else { -0.1 }])
    });
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = String::from_utf8(apply(src, &rw.patches).unwrap()).unwrap();
    assert_eq!(
        out,
        "BEGIN PGM T MM\nCYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=-0.100 Q204=+10 Q211=+0\nL X+10 Y+10 R0 FMAX M99\nCYCL DEF 200 DRILLING Q200=+2 Q201=-5 Q206=+150 Q202=+5 Q210=+0 Q203=+0.200 Q204=+10 Q211=+0\nL X+20 FMAX M99\nEND PGM T MM\n"
    );
}
