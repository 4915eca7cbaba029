//! Findings of the fuzz targets (`fuzz/`), each kept as the input that found it.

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
    let out = Command::new(env!("CARGO_BIN_EXE_holecomp"))
        .arg("correct")
        .arg(&prog)
        .arg("--sidecar")
        .arg(&p)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read(dir.path().join("p.corrected.nc")).unwrap(),
        b"%"
    );
}
