//! The interpreter and the identity rewrite never panic; the identity rewrite of an
//! accepted program is byte-identical; an observer that is handed the usual block's
//! holes alone gets the holes the blocks' views hold, and the CSV listing made as the
//! holes are found is the listing of those holes.
#![no_main]
mod common;

use holecomp::interp::{BlockView, DrillPoint, Observer};
use holecomp::report::listing;
use holecomp::rewrite::{apply, rewrite, Target};
use libfuzzer_sys::fuzz_target;

/// The holes of every block, from its view.
#[derive(Default)]
struct Viewed(Vec<DrillPoint>);

impl Observer for Viewed {
    fn block(&mut self, v: &BlockView<'_>) {
        self.0.extend_from_slice(v.holes);
    }
}

fuzz_target!(|data: &[u8]| {
    for d in common::dialects() {
        let (holes, out) = holecomp::interp::holes(data, d);
        let mut viewed = Viewed::default();
        holecomp::interp::run(data, d, &mut viewed);
        // As text: a NaN coordinate (inf - inf in G91) is the same hole.
        assert_eq!(format!("{holes:?}"), format!("{:?}", viewed.0));
        let rw = rewrite(data, d, Target::of);
        if !out.has_errors() {
            assert!(rw.patches.is_empty());
            assert_eq!(apply(data, &rw.patches).unwrap(), data);
            let (csv, _) = listing::csv(data, d);
            assert_eq!(csv, listing::holes(&holes, d, listing::Format::Csv).as_bytes());
        }
    }
});
