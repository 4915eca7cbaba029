//! Findings of the fuzz targets (`fuzz/`), each kept as the input that found it.

use crate::common::{extrapolating_launch_container, run_ok};
use approx::abs_diff_eq;
use holecomp::correct::{correct, find_stamp, stamp_offset, Models};
use holecomp::dialect::Dialect;
use std::process::Command;

/// Found by the `correct` fuzz target (`%_N_SI(N`, no line end): a program whose only
/// line starts with `%` made the stamp placement ask for line 2, and `LineIndex`
/// indexed past its line starts: `holecomp correct` panicked (exit 101) on a file
/// holding just `%`. Now the stamp goes on a new line after it (and a program without
/// holes is not stamped at all).
#[test]
fn regression_lone_percent_line_without_line_end_panicked_placing_the_stamp() {
    for src in [&b"%_N_SI(N"[..], b"%", b"%\n", b"%\r", b"%\nO1"] {
        assert_eq!(stamp_offset(src), src.len(), "{src:?}");
    }
    let p = crate::common::root().join("samples/launch-container/launch-container.holecomp.toml");
    let side = holecomp::sidecar::load(&p).unwrap();
    let models = Models::fit(&side).unwrap();
    for src in [&b"%_N_SI(N"[..], b"%", b"%\n", b"%\r"] {
        for d in Dialect::builtins() {
            let c = correct(src, &d, &side, &models, false)
                .unwrap_or_else(|e| panic!("{}: {src:?} refused: {e}", d.name));
            assert!(c.holes.is_empty());
            assert_eq!(c.output, src, "{}: no holes, no change", d.name);
        }
    }
    // A lone `%` before a hole, without a line end after the last block.
    let src = b"%\nG0 X100. Y150. Z10.\nG81 X100. Y150. R2. Z-6. F100.";
    let d = Dialect::builtin("fanuc").unwrap();
    let c = correct(src, &d, &side, &models, false).unwrap();
    assert_eq!(find_stamp(&c.output), Some(2));
    let dir = tempfile::tempdir().unwrap();
    let prog = dir.path().join("p.nc");
    std::fs::write(&prog, b"%").unwrap();
    run_ok(
        Command::new(env!("CARGO_BIN_EXE_holecomp"))
            .arg("correct")
            .arg(&prog)
            .arg("--sidecar")
            .arg(&p),
    );
    assert_eq!(
        std::fs::read(dir.path().join("p.corrected.nc")).unwrap(),
        b"%"
    );
}

/// Found by the `correct` fuzz target (its read-back check): a first cycle block with no
/// move before it (`G99 G81 X2. Y2. Z-1. R1.` right after `O10.`). The corrected
/// program's position before it was unknown, and the rewriter gave up on the hole after
/// moving its R and Z but not its X and Y; only `correct`'s read-back stopped the
/// half-corrected program. In G90 X and Y do not need the position before: written now.
#[test]
fn regression_first_cycle_without_a_move_before_kept_its_xy() {
    let src = b"%\nO10.\nG99 G81 X2. Y2. Z-1. R1. F100.\nG80\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let shift = [0.423, -0.311, 0.05];
    let rw = holecomp::rewrite::rewrite(src, &d, |h| holecomp::rewrite::Target::moved(h, shift));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = holecomp::rewrite::apply(src, &rw.patches).unwrap();
    let (holes, o) = holecomp::interp::holes(&out, &d);
    assert!(!o.has_errors());
    assert_eq!(holes.len(), 1);
    let h = &holes[0];
    let want = [2.423, 1.689, -0.95, 1.05];
    for (got, want) in [h.x, h.y, h.z, h.r].into_iter().zip(want) {
        assert!(
            abs_diff_eq!(got, want, epsilon = 1e-9),
            "{}",
            String::from_utf8_lossy(&out)
        );
    }
    // Through correct() with the sample sidecar (extrapolating: X2 is off the lattice).
    let (side, models) = extrapolating_launch_container();
    let c = correct(src, &d, side, models, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.holes.len(), 1);
}

/// Found by the `correct` fuzz target (its read-back check), Sinumerik in inch under
/// `MCALL`: a hole whose shift differed from the call in force by less than half a unit
/// kept that call, but the call's DP had itself been rounded when written, so the errors
/// added up to more than half a unit (Z -0.476 for -0.47606 in). Later holes now compare
/// their shift with the call as written.
#[test]
fn regression_mcall_depth_rounding_added_up_past_half_a_unit() {
    let src = b"%_N_G70_INCH_MPF\n;$PATH;CYCLE A BLOCK ITHOUT\"X/~Y DRILL\nN10 G17 G90 G70\nN20 G1 X0 Y0 Z2\nN30 MCALL CYCLE81(2, 0, 0.1, -0.5, )\nN40 X1.25 Y0.75\nN45 M8\nN50 X2.5\nN60 MCALL\nN70 X4 Y4\nN80 M30\n";
    let d = Dialect::builtin("sinumerik").unwrap();
    let (side, models) = extrapolating_launch_container();
    let c = correct(src, &d, side, models, false).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(c.holes.len(), 2);
    // And with shifts half a unit apart, through the rewriter alone.
    for (a, b) in [(0.02394, 0.02399), (0.02399, 0.02394), (-0.01, -0.01004)] {
        let rw = holecomp::rewrite::rewrite(src, &d, |h| {
            holecomp::rewrite::Target::moved(h, [0.0, 0.0, if h.index == 0 { a } else { b }])
        });
        assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
        let out = holecomp::rewrite::apply(src, &rw.patches).unwrap();
        let (after, _) = holecomp::interp::holes(&out, &d);
        let (before, _) = holecomp::interp::holes(src, &d);
        for (h, (x, dz)) in after.iter().zip(before.iter().zip([a, b])) {
            assert!(
                abs_diff_eq!(h.z, x.z + dz, epsilon = 0.00005 + 1e-12),
                "hole {}: {} vs {}\n{}",
                h.index,
                h.z,
                x.z + dz,
                String::from_utf8_lossy(&out)
            );
        }
    }
}
