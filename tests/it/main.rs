//! The single integration-test binary.

mod batch;
mod cli;
mod common;
mod correct;
mod fixtures;
mod lexer;
mod props;
mod rs274;
