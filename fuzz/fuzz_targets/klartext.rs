//! The Heidenhain Klartext front end on arbitrary bytes, as a `.h` program and as a `.pnt`
//! point table: the lexer is lossless, nothing panics, and `correct` with the
//! launch-container sidecar (extrapolating, no limit) either refuses or writes an output
//! that `correct` itself has read back (a failed read-back, `Unverified`, is a finding);
//! that output re-parses without errors to as many holes.
#![no_main]
mod common;

use holecomp::correct::{FrontEnd, Job, Refusal};
use holecomp::heidenhain::{lex, PointTable, Program};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let (toks, _) = lex::lex(data);
    let mut at = 0;
    for t in &toks {
        assert_eq!(t.start as usize, at);
        assert!(t.end > t.start);
        at = t.end as usize;
    }
    assert_eq!(at, data.len());
    let (side, models) = common::launch_container();
    let fronts: [Box<dyn FrontEnd>; 2] = [
        Box::new(Program::default()),
        Box::new(PointTable::default()),
    ];
    for fe in &fronts {
        let job = Job {
            front: Some(fe.as_ref()),
            force: true,
            ..Job::new(common::klartext(), side, models)
        };
        match job.in_memory(data) {
            Ok(c) => {
                let (holes, diags) = fe.holes(&c.output);
                assert!(!diags
                    .iter()
                    .any(|d| d.severity == holecomp::syntax::Severity::Error));
                assert_eq!(holes.len(), c.holes.len());
            }
            Err(Refusal::Unverified(m)) => panic!("{m}"),
            Err(_) => {}
        }
    }
});
