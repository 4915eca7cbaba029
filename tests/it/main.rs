//! The single integration-test binary.

mod common;
mod fixtures;
mod rs274;
