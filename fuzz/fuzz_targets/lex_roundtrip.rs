//! The lexer is lossless and never panics, for every dialect's options.
#![no_main]
mod common;

use holecomp::syntax::parse;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    for d in common::dialects() {
        let tree = parse(data, &d.lex);
        assert_eq!(tree.print(data), data);
        let mut at = 0;
        for t in &tree.tokens {
            assert_eq!(t.start as usize, at);
            assert!(t.end > t.start);
            at = t.end as usize;
        }
        assert_eq!(at, data.len());
    }
});
