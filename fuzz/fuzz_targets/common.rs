//! What the fuzz targets share (a module of each target, not a target itself): the
//! shipped dialects and the launch-container measurements, each built once.
#![allow(dead_code)] // each target uses only part of it

use holecomp::correct::Models;
use holecomp::dialect::Dialect;
use holecomp::sidecar::Sidecar;
use std::sync::OnceLock;

/// The shipped dialects, compiled once (compiling them per input costs most of the time).
pub fn dialects() -> &'static [Dialect] {
    static D: OnceLock<Vec<Dialect>> = OnceLock::new();
    D.get_or_init(Dialect::builtins)
}

/// The Heidenhain Klartext dialect, built once.
pub fn klartext() -> &'static Dialect {
    static D: OnceLock<Dialect> = OnceLock::new();
    D.get_or_init(holecomp::heidenhain::dialect)
}

/// The launch-container sidecar, extrapolating outside the corner lattice and the
/// supports and without a practical limit (1e6; the default is 10 mm), so that mutated
/// positions still reach the rewriter, with its fitted models (as `tests/it/common.rs`
/// has it for the property tests).
pub fn launch_container() -> &'static (Sidecar, Models) {
    static S: OnceLock<(Sidecar, Models)> = OnceLock::new();
    S.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../samples/launch-container/launch-container.holecomp.toml");
        let text = std::fs::read_to_string(&p)
            .expect("sample sidecar")
            .replace("outside = \"refuse\"", "outside = \"extrapolate\"")
            .replace("[gravity]\n", "[gravity]\noutside = \"extrapolate\"\n")
            .replace("max_correction = 4.0", "max_correction = 1.0e6");
        assert!(text.contains("outside = \"extrapolate\"\nspan_axis") && text.contains("1.0e6"));
        let side = holecomp::sidecar::parse(&text, &p).expect("sample sidecar parses");
        let models = Models::fit(&side).expect("sample fits");
        (side, models)
    })
}
