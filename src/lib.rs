//! holecomp: corrects the drill coordinates of NC programs for large aerospace
//! structures from measured reference holes and the machine's measured positioning error.
//!
//! The pipeline runs in one direction, each stage a function of the one before:
//! [`syntax`] (lossless tokens) → [`interp`] (drill points) → models fitted from the
//! sidecar → [`rewrite`] (range patches on the original bytes) → reports.
//!
//! Everything but [`io`] is a function of bytes, so a program and its measurements can
//! be corrected entirely in memory. The job the `holecomp correct` command runs, as a
//! library user writes it: list the holes, load a validated sidecar from memory, fit
//! the models, correct the program (read back before it is returned) and make the diff a
//! reviewer reads. `correct` keeps the corrected program, every hole's correction and
//! the patch list in memory; for a large program, [`correct::Job::run`] writes the
//! program and its diffs into sinks (files) during the walk instead, with memory that
//! does not grow with the program (`holecomp correct` does that).
//!
//! ```
//! use holecomp::correct::{correct, Models};
//! use holecomp::dialect::Dialect;
//! use holecomp::report::diff::{unified, Color};
//! use holecomp::sidecar::Sidecar;
//! use std::path::Path;
//!
//! let program = b"%\nO1000\nG21 G90 G17\nG0 X100. Y100.\nG81 X100. Y100. Z-12. R2. F300\n\
//!                 X400.\nX700.\nG80\nM30\n%\n";
//! let fanuc = Dialect::builtin("fanuc").unwrap();
//!
//! // The drill points, as the control will drill them.
//! let (holes, outcome) = holecomp::interp::holes(program, &fanuc);
//! assert!(outcome.diagnostics.is_empty());
//! assert_eq!(holes.len(), 3);
//! assert_eq!((holes[1].x, holes[1].y, holes[1].z), (400.0, 100.0, -12.0));
//!
//! // Four corner reference holes measured 0.1 to 0.2 mm off in X: a bilinear surface.
//! let toml = b"units = \"mm\"\n[reference_holes]\ncsv = \"refs.csv\"\n[bilinear]\n";
//! let refs = "id,role,x,y,z,mx,my,mz\n\
//!             C1,corner,0,0,0,0.1,0,0\n\
//!             C2,corner,800,0,0,800.1,0,0\n\
//!             C3,corner,800,200,0,800.2,200,0\n\
//!             C4,corner,0,200,0,0.2,200,0\n";
//! let sidecar = Sidecar::from_texts(Path::new("job.holecomp.toml"), toml, |_| {
//!     Ok(refs.as_bytes().to_vec())
//! })?;
//! let models = Models::fit(&sidecar)?;
//!
//! // The corrected program: every hole moved by the surface (at the dialect's 3
//! // decimals), a stamp comment added, nothing else changed.
//! let done = correct(program, &fanuc, &sidecar, &models, false)?;
//! let text = String::from_utf8(done.output.clone())?;
//! assert!(text.contains("G81 X100.150 Y100. Z-12. R2. F300"));
//! assert!(text.contains("\nX400.150\n"));
//! assert!((done.holes[2].total[0] - 0.15).abs() < 1e-9);
//!
//! // The reviewer's diff, which `patch -p1` applies to the original.
//! let diff = unified(program, &done.patches, "job.nc", "job.corrected.nc", 3, Color::Never);
//! let diff = String::from_utf8(diff)?;
//! assert!(diff.contains("-X400.\n+X400.150\n"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// Axis loops (`for a in 0..3`) index several per-axis arrays at once; iterators would
// hide that the index is the axis.
#![allow(clippy::needless_range_loop)]
// No function over 150 lines (the threshold is in clippy.toml): one idea per function.
#![warn(clippy::too_many_lines)]
// A type a public item hands out can be named by the embedder who receives it.
#![warn(unnameable_types)]
// An item the crate root cannot reach is `pub(crate)`, so `pub` means public API.
#![warn(unreachable_pub)]

pub mod correct;
pub mod dialect;
pub mod heidenhain;
pub mod interp;
pub mod io;
pub mod model;
pub mod report;
pub mod rewrite;
pub mod sidecar;
pub mod syntax;
#[cfg(test)]
mod testing;
pub mod units;
pub mod verdict;
