//! The lexer is lossless and never panics, for every dialect's options.
#![no_main]
use holecomp::dialect::Dialect;
use holecomp::syntax::parse;
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

/// The shipped dialects, compiled once (compiling them per input costs most of the time).
fn dialects() -> &'static [Dialect] {
    static D: OnceLock<Vec<Dialect>> = OnceLock::new();
    D.get_or_init(Dialect::builtins)
}

fuzz_target!(|data: &[u8]| {
    for d in dialects() {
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
