//! The library's file system side: everything else is a function of bytes. `read`
//! reads sidecars, their measurement files and dialect files; `staged` stages outputs
//! and commits them atomically; `buffer` makes large output buffers; `reason` says what an OS error means; `spill` holds
//! a growing buffer in a temporary file.

mod buffer;
pub mod read;
mod reason;
pub mod spill;
pub mod staged;

pub(crate) use buffer::large_buffer;
pub use reason::reason;
pub use staged::{Stage, Staged, StagedError};
