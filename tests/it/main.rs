//! The single integration-test binary.

mod common;
mod fixtures;
mod lexer;
mod rs274;
