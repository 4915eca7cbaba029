//! The interpreter and the identity rewrite never panic; the identity rewrite of an
//! accepted program is byte-identical.
#![no_main]
use holecomp::dialect::Dialect;
use holecomp::rewrite::{apply, rewrite, Target};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

/// The shipped dialects, compiled once (compiling them per input costs most of the time).
fn dialects() -> &'static [Dialect] {
    static D: OnceLock<Vec<Dialect>> = OnceLock::new();
    D.get_or_init(Dialect::builtins)
}

fuzz_target!(|data: &[u8]| {
    for d in dialects() {
        let (_, out) = holecomp::interp::holes(data, d);
        let rw = rewrite(data, d, Target::of);
        if !out.has_errors() {
            assert!(rw.patches.is_empty());
            assert_eq!(apply(data, &rw.patches).unwrap(), data);
        }
    }
});
