//! The Heidenhain Klartext front end on arbitrary bytes, as a `.h` program and as a `.pnt`
//! point table: the lexer is lossless, nothing panics, and `correct` with the
//! launch-container sidecar (extrapolating, no limit) either refuses or writes an output
//! that `correct` itself has read back (a failed read-back, `Unverified`, is a finding);
//! that output re-parses without errors to as many holes.
#![no_main]
use holecomp::correct::{FrontEnd, Job, Models, Refusal};
use holecomp::heidenhain::{self, lex, PointTable, Program};
use libfuzzer_sys::fuzz_target;
use std::sync::OnceLock;

struct Setup {
    side: holecomp::sidecar::Sidecar,
    models: Models,
    dialect: holecomp::dialect::Dialect,
}

fn setup() -> &'static Setup {
    static S: OnceLock<Setup> = OnceLock::new();
    S.get_or_init(|| {
        let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../samples/launch-container/launch-container.holecomp.toml");
        let text = std::fs::read_to_string(&p)
            .expect("sample sidecar")
            .replace("outside = \"refuse\"", "outside = \"extrapolate\"")
            .replace("[gravity]\n", "[gravity]\noutside = \"extrapolate\"\n")
            .replace("max_correction = 4.0", "");
        let side = holecomp::sidecar::parse(&text, &p).expect("sample sidecar parses");
        let models = Models::fit(&side).expect("sample fits");
        Setup {
            side,
            models,
            dialect: heidenhain::dialect(),
        }
    })
}

fuzz_target!(|data: &[u8]| {
    let (toks, _) = lex::lex(data);
    let mut at = 0;
    for t in &toks {
        assert_eq!(t.start as usize, at);
        assert!(t.end > t.start);
        at = t.end as usize;
    }
    assert_eq!(at, data.len());
    let s = setup();
    let fronts: [Box<dyn FrontEnd>; 2] = [
        Box::new(Program::default()),
        Box::new(PointTable::default()),
    ];
    for fe in &fronts {
        let job = Job {
            front: Some(fe.as_ref()),
            force: true,
            ..Job::new(&s.dialect, &s.side, &s.models)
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
