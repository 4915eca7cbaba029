//! The library's file system side: everything else is a function of bytes. `read`
//! reads sidecars, their measurement files and dialect files; `staged` stages outputs
//! and commits them atomically; `reason` says what an OS error means; `spill` holds
//! a growing buffer in a temporary file.

pub mod read;
mod reason;
pub mod spill;
pub mod staged;

pub use reason::reason;
pub use staged::{Stage, Staged, StagedError};
