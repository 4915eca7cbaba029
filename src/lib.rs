//! holecomp: corrects the drill coordinates of NC programs for large aerospace
//! structures from measured reference holes and the machine's measured positioning error.

pub mod model;
pub mod sidecar;
pub mod units;
