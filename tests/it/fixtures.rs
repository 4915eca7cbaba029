//! Every fixture and sample, end to end: the holes holecomp finds against the
//! hand-computed CSVs, snapshots of the listing and of the `check` diagnostics, the
//! refused programs against `err/README.md`, the rewrite round trip, and the differential
//! test against LinuxCNC's rs274 before and after a synthetic rewrite.

use crate::common::{
    all_programs, err_fixtures, expected, shift, snapshot_settings, within_half_unit, Program,
};
use crate::rs274;
use holecomp::dialect::Dialect;
use holecomp::interp::{self, CycleId, DrillPoint};
use holecomp::report::listing::{self, Format};
use holecomp::rewrite::{apply, rewrite, Patch, Target};
use holecomp::syntax::diagnostic;
use holecomp::syntax::{number_at, LineIndex, Severity};

/// Tolerance of the comparison with the hand-computed CSVs.
const CSV_TOLERANCE: f64 = 1e-6;
/// Tolerance of the comparison with rs274, which prints 4 decimals.
const RS274_TOLERANCE: f64 = 1e-4;

/// The holes of an accepted program, or why it was refused.
fn holes_ok(p: &Program, src: &[u8], d: &Dialect) -> Result<Vec<DrillPoint>, String> {
    let (holes, out) = interp::holes(src, d);
    let errors: Vec<_> = out
        .diagnostics
        .iter()
        .filter(|x| x.severity == Severity::Error)
        .cloned()
        .collect();
    if !errors.is_empty() {
        return Err(format!(
            "refused:\n{}",
            diagnostic::render_all(&p.rel, src, &errors, 5)
        ));
    }
    if out.holes != holes.len() {
        return Err(format!(
            "Outcome.holes is {}, {} holes collected",
            out.holes,
            holes.len()
        ));
    }
    Ok(holes)
}

/// Runs `check` on every item, collecting failures (panics included, e.g. a snapshot
/// mismatch) so that one bad fixture does not hide the others.
fn each<T>(
    what: &str,
    items: &[T],
    name: impl Fn(&T) -> String,
    check: impl Fn(&T) -> Vec<String>,
) {
    let mut failures = Vec::new();
    for item in items {
        let problems = match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| check(item)))
        {
            Ok(p) => p,
            Err(e) => vec![e
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "panicked".into())],
        };
        if !problems.is_empty() {
            failures.push(format!("{}:\n  {}", name(item), problems.join("\n  ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{what}: {} of {} fail:\n{}",
        failures.len(),
        items.len(),
        failures.join("\n")
    );
}

/// `check` on an accepted program, given its bytes, its dialect and its holes; a refused
/// program is the one problem.
fn on_accepted(
    p: &Program,
    check: impl Fn(&Program, &[u8], &Dialect, Vec<DrillPoint>) -> Vec<String>,
) -> Vec<String> {
    let d = p.dialect();
    let src = p.src();
    match holes_ok(p, &src, &d) {
        Ok(holes) => check(p, &src, &d, holes),
        Err(e) => vec![e],
    }
}

/// [`each`] with [`on_accepted`].
fn each_accepted(
    what: &str,
    programs: &[Program],
    check: impl Fn(&Program, &[u8], &Dialect, Vec<DrillPoint>) -> Vec<String>,
) {
    each(
        what,
        programs,
        |p| p.rel.clone(),
        |p| on_accepted(p, &check),
    );
}

/// The differences between holecomp's holes and the hand-computed CSV.
fn compare_with_csv(p: &Program, _: &[u8], d: &Dialect, got: Vec<DrillPoint>) -> Vec<String> {
    let want = expected(&p.csv);
    let mut problems = Vec::new();
    if got.len() != want.len() {
        problems.push(format!(
            "holecomp finds {} holes, the CSV has {}",
            got.len(),
            want.len()
        ));
    }
    for (g, w) in got.iter().zip(&want) {
        let close = |a: f64, b: f64| (a - b).abs() <= CSV_TOLERANCE;
        let name = g.cycle.name(d);
        if g.index != w.index
            || g.line != w.line
            || name != w.cycle
            || !close(g.x, w.x)
            || !close(g.y, w.y)
            || !close(g.z, w.z)
            || !close(g.r, w.r)
        {
            problems.push(format!(
                "hole {}: expected line {} {} x={} y={} z={} r={}, got index {} line {} {} x={} y={} z={} r={}",
                w.index, w.line, w.cycle, w.x, w.y, w.z, w.r,
                g.index, g.line, name, g.x, g.y, g.z, g.r
            ));
        }
    }
    problems
}

/// The real assertion on positions: every ok fixture and every sample against its
/// hand-computed CSV (count, index, line, cycle, x y z r within 1e-6).
#[test]
fn holes_equal_the_hand_computed_csvs() {
    each_accepted("hand-computed holes", &all_programs(), compare_with_csv);
}

#[test]
fn holes_listing_snapshots() {
    each_accepted("holes listing", &all_programs(), |p, _, d, holes| {
        let text = listing::holes(&holes, d, Format::Csv);
        // One row per hole below the header.
        if text.lines().count() != holes.len() + 1 {
            return vec![format!(
                "{} rows for {} holes",
                text.lines().count() - 1,
                holes.len()
            )];
        }
        snapshot_settings().bind(|| {
            insta::assert_snapshot!(format!("holes__{}__{}", p.kind, p.name), text);
        });
        vec![]
    });
}

/// What `holecomp check` prints for a program's diagnostics (the summary line aside).
fn check_text(rel: &str, src: &[u8], d: &Dialect) -> String {
    let (_, out) = interp::holes(src, d);
    diagnostic::render_all(rel, src, &out.diagnostics, 50)
}

/// Accepted programs may still warn (a hole behind block delete): their `check` output
/// is a snapshot too.
#[test]
fn check_snapshots_of_accepted_programs() {
    each_accepted(
        "check on accepted programs",
        &all_programs(),
        |p, src, d, _| {
            let text = check_text(&p.rel, src, d);
            snapshot_settings().bind(|| {
                insta::assert_snapshot!(format!("check__{}__{}", p.kind, p.name), text);
            });
            vec![]
        },
    );
}

/// Every refused program has an error, and the first one is at the line and column of
/// `err/README.md`'s table (computed with `LineIndex`).
///
/// Fails today (holecomp bugs, not fixture bugs; see the closing note of work-e):
/// - `cycle-in-g18.nc`, `cycle-in-g19.ngc`: the error points at the block start (6:1,
///   4:1) instead of the cycle word `G81` (6:5, 4:5);
/// - `empty.nc`: accepted (no diagnostic at all) instead of refused at 1:1;
/// - `sinumerik-subprogram-call.mpf`: the lexer's error on `"` (7:10) comes before the
///   interpreter's error on `CALL` (7:5): diagnostics are not in source order.
#[test]
fn refused_programs_fail_at_the_documented_line_and_column() {
    each(
        "refused programs",
        &err_fixtures(),
        |f| f.rel.clone(),
        |f| {
            let src = std::fs::read(&f.path).unwrap();
            let d = Dialect::for_path(&f.path);
            let (_, out) = interp::holes(&src, &d);
            let index = LineIndex::new(&src);
            let errors: Vec<_> = out
                .diagnostics
                .iter()
                .filter(|x| x.severity == Severity::Error)
                .collect();
            let Some(first) = errors.first() else {
                return vec![format!(
                    "accepted, expected an error at {}:{}",
                    f.at.0, f.at.1
                )];
            };
            let mut problems = Vec::new();
            let at = index.line_col(first.range.start);
            if at != f.at {
                problems.push(format!(
                    "first error at {}:{} ({}), err/README.md says {}:{}",
                    at.0, at.1, first.message, f.at.0, f.at.1
                ));
            }
            // The diagnostics are documented to be in source order.
            let earliest = errors.iter().map(|e| e.range.start).min().unwrap();
            if earliest != first.range.start {
                let (l, c) = index.line_col(earliest);
                problems.push(format!(
                    "the first error is not the earliest: another starts at {l}:{c}"
                ));
            }
            problems
        },
    );
}

#[test]
fn check_snapshots_of_refused_programs() {
    each(
        "check on refused programs",
        &err_fixtures(),
        |f| f.rel.clone(),
        |f| {
            let src = std::fs::read(&f.path).unwrap();
            let d = Dialect::for_path(&f.path);
            let text = check_text(&f.rel, &src, &d);
            // A snapshot must not record a wrong position: the documented one comes first.
            let want = format!("{}:{}:{}: error: ", f.rel, f.at.0, f.at.1);
            if !text.starts_with(&want) {
                return vec![format!(
                    "the rendered diagnostics do not start with `{want}`:\n{text}"
                )];
            }
            snapshot_settings().bind(|| {
                insta::assert_snapshot!(format!("check__err__{}", f.file), text);
            });
            vec![]
        },
    );
}

/// Where a moved hole must be found again: explicit drilling keeps its approach height
/// (only X, Y and the plunge Z move), a cycle moves R and Z together.
fn target_of(h: &DrillPoint) -> [f64; 4] {
    let t = Target::moved(h, shift(h));
    let r = if h.cycle.keeps_approach() { h.r } else { t.r };
    [t.x, t.y, t.z, r]
}

/// The synthetic rewrite of `src`: the patched program and its patches.
fn moved_program(p: &Program, src: &[u8], d: &Dialect) -> Result<(Vec<u8>, Vec<Patch>), String> {
    let rw = rewrite(src, d, |h| Target::moved(h, shift(h)));
    if rw.has_errors() {
        return Err(format!(
            "the rewrite is refused:\n{}",
            diagnostic::render_all(&p.rel, src, &rw.diagnostics, 5)
        ));
    }
    let text = apply(src, &rw.patches).map_err(|e| e.to_string())?;
    Ok((text, rw.patches))
}

/// Moves every hole by [`shift`], re-parses, and checks each hole is at its target, that
/// every replacing patch replaced a number, and that the identity rewrite changes nothing.
fn rewrite_round_trip(
    p: &Program,
    src: &[u8],
    d: &Dialect,
    before: Vec<DrillPoint>,
) -> Vec<String> {
    let mut problems = Vec::new();
    // The identity rewrite changes nothing.
    let id = rewrite(src, d, Target::of);
    if !id.patches.is_empty() {
        problems.push(format!("identity rewrite made patches: {:?}", id.patches));
    }
    if apply(src, &id.patches).ok().as_deref() != Some(src) {
        problems.push("identity rewrite is not byte-identical".into());
    }
    let (text, patches) = match moved_program(p, src, d) {
        Ok(t) => t,
        Err(e) => {
            problems.push(e);
            return problems;
        }
    };
    if patches.is_empty() && !before.is_empty() {
        problems.push("every hole moves, yet there is no patch".into());
    }
    for q in &patches {
        if q.range.is_empty() {
            continue;
        }
        let old = &src[q.range.clone()];
        let n = number_at(old, 0, old.len(), d.lex.spaces_in_words);
        if n.is_none_or(|n| n.range().end != old.len()) {
            problems.push(format!(
                "patch {:?} replaced `{}`, not a number",
                q.range,
                String::from_utf8_lossy(old)
            ));
        }
    }
    let (after, out) = interp::holes(&text, d);
    if out.has_errors() {
        problems.push(format!(
            "the rewritten program is refused:\n{}",
            diagnostic::render_all(&p.rel, &text, &out.diagnostics, 5)
        ));
    }
    if before.len() != after.len() {
        problems.push(format!(
            "{} holes before, {} after",
            before.len(),
            after.len()
        ));
    }
    for (b, a) in before.iter().zip(&after) {
        let want = target_of(b);
        let got = [a.x, a.y, a.z, a.r];
        if a.cycle != b.cycle || a.units != b.units {
            problems.push(format!("hole {}: cycle or units changed", b.index));
        }
        for (k, axis) in ["x", "y", "z", "r"].iter().enumerate() {
            if !within_half_unit(d, b.units, got[k], want[k]) {
                problems.push(format!(
                    "hole {} (line {}): {axis} was {}, target {}, found {}",
                    b.index,
                    b.line,
                    [b.x, b.y, b.z, b.r][k],
                    want[k],
                    got[k]
                ));
            }
        }
    }
    if !problems.is_empty() && std::env::var_os("HOLECOMP_SHOW").is_some() {
        problems.push(String::from_utf8_lossy(&text).into_owned());
    }
    problems
}

#[test]
fn rewrite_round_trip_on_every_program() {
    each_accepted("rewrite round trip", &all_programs(), rewrite_round_trip);
}

/// holecomp's holes against rs274's drill points: count, x, y, z and the feed start.
fn compare_with_rs274(ours: &[DrillPoint], canon: &str) -> Vec<String> {
    let theirs = rs274::drill_points(canon);
    let mut problems = Vec::new();
    if ours.len() != theirs.len() {
        problems.push(format!(
            "holecomp finds {} holes, rs274 {}",
            ours.len(),
            theirs.len()
        ));
    }
    for (h, t) in ours.iter().zip(&theirs) {
        let mine = [h.x, h.y, h.z, h.r];
        if mine
            .iter()
            .zip(t)
            .any(|(a, b)| (a - b).abs() > RS274_TOLERANCE)
        {
            problems.push(format!(
                "hole {} (line {}): holecomp x={} y={} z={} r={}, rs274 x={} y={} z={} start={}",
                h.index, h.line, h.x, h.y, h.z, h.r, t[0], t[1], t[2], t[3]
            ));
        }
    }
    problems
}

/// Every Z move rs274 makes inside each explicit hole (the pecks, retracts and re-entry
/// rapids the program writes), original against rewritten: as many, each moved by the
/// hole's Z shift or not at all, and every move that ends below the height the hole's
/// first plunge started from moved by the shift, so a re-entry keeps its clearance above
/// the corrected material. (Inside a canned cycle the moves are the control's, made from
/// R and Z, which `compare_with_rs274` compares; rs274's float loop may add a zero-length
/// peck there.)
fn compare_z_moves(holes: &[DrillPoint], orig: &str, moved: &str) -> Vec<String> {
    let a = rs274::drill_points_with_moves(orig);
    let b = rs274::drill_points_with_moves(moved);
    let mut problems = Vec::new();
    for ((h, (ha, ma)), (_, mb)) in holes.iter().zip(&a).zip(&b) {
        if h.cycle != CycleId::Explicit {
            continue;
        }
        let dz = shift(h)[2];
        if ma.len() != mb.len() {
            problems.push(format!(
                "hole {} (line {}): {} Z moves inside it, {} after the rewrite: {ma:?} vs {mb:?}",
                h.index,
                h.line,
                ma.len(),
                mb.len()
            ));
            continue;
        }
        for (k, (za, zb)) in ma.iter().zip(mb).enumerate() {
            let moved_by = zb - za;
            let shifted = (moved_by - dz).abs() <= RS274_TOLERANCE + 1e-3;
            let kept = moved_by.abs() <= RS274_TOLERANCE;
            let below = *za < ha[3] - RS274_TOLERANCE;
            if !(shifted || (kept && !below)) {
                problems.push(format!(
                    "hole {} (line {}): Z move {k} inside it went to {zb} instead of {za} + {dz}",
                    h.index, h.line
                ));
            }
        }
    }
    problems
}

/// rs274 on a program given as bytes (written to a temp `.ngc` file).
fn rs274_on(text: &[u8]) -> Result<String, String> {
    let tmp = tempfile::Builder::new()
        .prefix("holecomp-moved-")
        .suffix(".ngc")
        .tempfile()
        .map_err(|e| e.to_string())?;
    std::fs::write(tmp.path(), text).map_err(|e| e.to_string())?;
    rs274::run(tmp.path())
}

/// The differential test: for every LinuxCNC fixture and sample, holecomp's holes equal
/// rs274's drill points, before and after the synthetic rewrite.
#[test]
fn rs274_agrees_before_and_after_a_synthetic_rewrite() {
    if rs274::rs274().is_none()
        && crate::common::external_tool_missing(
            "rs274",
            "run bash .ci/install-rs274.sh or set HOLECOMP_RS274",
        )
    {
        return;
    }
    let programs: Vec<Program> = all_programs().into_iter().filter(Program::is_ngc).collect();
    assert!(
        programs.len() >= 10,
        "only {} LinuxCNC programs",
        programs.len()
    );
    each_accepted("rs274 differential", &programs, |p, src, d, before| {
        let mut problems = Vec::new();
        match rs274::run(&p.path) {
            Ok(canon) => problems.extend(
                compare_with_rs274(&before, &canon)
                    .into_iter()
                    .map(|s| format!("original: {s}")),
            ),
            Err(e) => problems.push(format!("original: {e}")),
        }
        let text = match moved_program(p, src, d) {
            Ok((t, _)) => t,
            Err(e) => {
                problems.push(e);
                return problems;
            }
        };
        let (after, out) = interp::holes(&text, d);
        if out.has_errors() {
            problems.push("the rewritten program is refused by holecomp".into());
        }
        if after.len() != before.len() {
            problems.push(format!(
                "{} holes before the rewrite, {} after",
                before.len(),
                after.len()
            ));
        }
        match (rs274_on(&text), rs274::run(&p.path)) {
            (Ok(canon), Ok(orig)) => {
                problems.extend(
                    compare_with_rs274(&after, &canon)
                        .into_iter()
                        .map(|s| format!("rewritten: {s}")),
                );
                problems.extend(compare_z_moves(&before, &orig, &canon));
            }
            (Err(e), _) | (_, Err(e)) => problems.push(format!("rewritten: {e}")),
        }
        if problems.is_empty() {
            eprintln!(
                "rs274 agrees before and after the rewrite: {} ({} holes)",
                p.rel,
                before.len()
            );
        }
        problems
    });
}

/// Moves every hole of `src` by [`shift`] and returns what is wrong after re-parsing.
fn round_trip_text(name: &str, src: &str, dialect: &str) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(name);
    std::fs::write(&path, src).unwrap();
    let p = Program {
        kind: "regression",
        name: name.into(),
        rel: name.into(),
        csv: path.clone(),
        path,
    };
    assert_eq!(p.dialect().name, dialect);
    on_accepted(&p, rewrite_round_trip)
}

/// Found by `random_drilling_programs_round_trip_and_move_exactly`. Fails today
/// (holecomp bug): the second `G1 Z-8.` is a no-op in the original, but after the
/// plunge above it is corrected to Z-7.98 it becomes a feed down to Z-8 again, so the
/// corrected hole is drilled 0.02 mm deeper than its target.
#[test]
fn regression_repeated_plunge_redrills_to_the_original_depth() {
    let src =
        "G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG1 Z-8. F50.\nG1 Z-8. F50.\nG80 G90 G0 Z10.\nM30\n";
    let problems = round_trip_text("repeated-plunge.nc", src, "fanuc");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

/// Found by the same proptest. Fails today (holecomp bug): a G91 `K2` whose two holes
/// are at one spot (X0) is rewritten to `K1` without the expanded second block when the
/// next block is a zero-length `G1 X0.000 Y0.000`: the corrected program has one hole
/// fewer.
#[test]
fn regression_k_repeat_expansion_lost_before_a_zero_plane_move() {
    let src = "G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG91 G81 X0.000 R-8. Z-4. K2\nG1 X0.000 Y0.000 F100.\nG1 Z-1.609 F50.\nG80 G90 G0 Z10.\nM30\n";
    let problems = round_trip_text("k-repeat-zero-step.nc", src, "fanuc");
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}
