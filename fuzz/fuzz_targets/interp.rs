//! The interpreter and the identity rewrite never panic; the identity rewrite of an
//! accepted program is byte-identical.
#![no_main]
mod common;

use holecomp::rewrite::{apply, rewrite, Target};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for d in common::dialects() {
        let (_, out) = holecomp::interp::holes(data, d);
        let rw = rewrite(data, d, Target::of);
        if !out.has_errors() {
            assert!(rw.patches.is_empty());
            assert_eq!(apply(data, &rw.patches).unwrap(), data);
        }
    }
});
