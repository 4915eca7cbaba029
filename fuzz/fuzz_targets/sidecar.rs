//! Sidecar TOML and CSV parsing never panic on any text.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let dir = std::env::temp_dir();
        let _ = holecomp::sidecar::parse(text, &dir.join("fuzz.holecomp.toml"));
        let _ = holecomp::sidecar::table::Table::parse(text);
    }
});
