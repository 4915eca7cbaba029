//! `correct` on arbitrary programs with a fixed valid sidecar: never panics; an accepted
//! program re-parses to the same number of holes.
#![no_main]
use holecomp::correct::{correct, Models};
use holecomp::dialect::Dialect;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

fn setup() -> &'static (holecomp::sidecar::Sidecar, Models) {
    static S: OnceLock<(holecomp::sidecar::Sidecar, Models)> = OnceLock::new();
    S.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../samples/launch-container/launch-container.holecomp.toml");
        let s = holecomp::sidecar::load(&p).expect("sample sidecar");
        let m = Models::fit(&s).expect("sample fits");
        (s, m)
    })
}

fuzz_target!(|data: &[u8]| {
    let (side, models) = setup();
    let d = Dialect::builtin("fanuc").unwrap();
    if let Ok(c) = correct(data, &d, side, models, true) {
        let (holes, out) = holecomp::interp::holes(&c.output, &d);
        assert!(!out.has_errors());
        assert_eq!(holes.len(), c.holes.len());
    }
});
