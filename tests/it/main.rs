//! The single integration-test binary.

mod batch;
mod cli;
mod common;
mod correct;
mod fixtures;
mod fuzz_regressions;
mod lexer;
mod props;
mod rs274;
