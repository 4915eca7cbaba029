//! What the crate's randomised tests share.

/// A deterministic xorshift64 generator from `seed` (non-zero): the same programs and
/// numbers on every run, so a failure can be replayed.
pub(crate) fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    }
}
