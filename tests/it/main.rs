//! The single integration-test binary.

mod cli;
mod common;
mod fixtures;
mod lexer;
mod rs274;
