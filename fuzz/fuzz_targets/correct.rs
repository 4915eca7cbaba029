//! `correct` on arbitrary programs with a fixed valid sidecar (the launch-container one,
//! extrapolating outside the corner lattice and the supports and without a limit, so
//! that mutated positions still reach the rewriter), in every dialect: never panics; an
//! accepted output re-parses without errors to the same holes, each at its corrected
//! position within the controller's resolution.
#![no_main]
mod common;

use holecomp::correct::{correct, Refusal};
use holecomp::interp::CycleId;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (side, models) = common::launch_container();
    for d in common::dialects() {
        let c = match correct(data, d, side, models, true) {
            Ok(c) => c,
            // correct() reads its output back itself: a mismatch is a rewriter fault.
            Err(Refusal::Unverified(m)) => panic!("{}: {m}", d.name),
            Err(_) => continue,
        };
        let (holes, out) = holecomp::interp::holes(&c.output, d);
        assert!(!out.has_errors(), "{}: {:?}", d.name, out.diagnostics);
        assert_eq!(holes.len(), c.holes.len(), "{}", d.name);
        for (h, a) in c.holes.iter().zip(&holes) {
            let decimals = d.min_decimals(h.hole.units);
            let mut axes = vec![(h.corrected[0], a.x), (h.corrected[1], a.y), (h.corrected[2], a.z)];
            if h.hole.cycle != CycleId::Explicit {
                axes.push((h.corrected[3], a.r));
            }
            for (k, (want, got)) in axes.into_iter().enumerate() {
                assert!(
                    holecomp::rewrite::resolution::within_half_unit(got, want, decimals),
                    "{}: hole {} axis {k}: corrected {want}, re-parsed {got}",
                    d.name,
                    h.hole.index
                );
            }
        }
    }
});
