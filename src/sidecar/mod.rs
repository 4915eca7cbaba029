//! The measurement sidecar (`*.holecomp.toml`) and its CSV files.
