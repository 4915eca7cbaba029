//! The read-back (`holecomp::correct::verify`) is the last safety net before a corrected
//! program is written. These tests make the rewriter write a wrong number (through the
//! `Job::tamper` hook, which edits the patch list before the program is written) or
//! hand the verification a wrong output, and require a refusal: with `verify` replaced by
//! `Ok(())`, every one of them fails.

use crate::common::samples;
use holecomp::correct::{correct, verify, Job, Models, Refusal};
use holecomp::dialect::Dialect;
use holecomp::rewrite::Patch;
use holecomp::sidecar::Sidecar;

struct Sample {
    name: String,
    src: Vec<u8>,
    d: Dialect,
    side: Sidecar,
    models: Models,
}

/// Every sample whose sidecar enables a model.
fn jobs() -> Vec<Sample> {
    let mut v = Vec::new();
    for p in samples() {
        let side = holecomp::sidecar::load(&p.path.with_extension("holecomp.toml")).unwrap();
        let models = Models::fit(&side).unwrap();
        if !models.any() {
            continue;
        }
        v.push(Sample {
            name: p.name.clone(),
            src: p.src(),
            d: p.dialect(),
            side,
            models,
        });
    }
    assert!(v.len() >= 2, "samples with models: {}", v.len());
    v
}

/// Adds one unit of the last written decimal to the first number in `text` that has a
/// decimal point (`100.413` or ` Y149.550` becomes `100.414`, ` Y149.551`); `None` when
/// `text` has no such number. The rewriter's patches replace one number each, or insert
/// whole words.
fn bump(text: &str) -> Option<String> {
    let b = text.as_bytes();
    let is_num = |c: u8| c.is_ascii_digit() || b"+-.".contains(&c);
    let mut i = 0;
    while i < b.len() {
        if is_num(b[i]) {
            let start = i;
            let mut end = i;
            while end < b.len() && is_num(b[end]) {
                end += 1;
            }
            let num = &text[start..end];
            if let (Ok(v), Some(dot)) = (num.parse::<f64>(), num.find('.')) {
                let decimals = num.len() - dot - 1;
                let bumped = v + 10f64.powi(-(decimals as i32));
                return Some(format!(
                    "{}{:.*}{}",
                    &text[..start],
                    decimals,
                    bumped,
                    &text[end..]
                ));
            }
            i = end;
        } else {
            i += 1;
        }
    }
    None
}

/// The job of `j` with `tamper` applied to its patch list.
fn tampered(
    j: &Sample,
    tamper: &dyn Fn(&mut Vec<Patch>),
) -> Result<holecomp::correct::Corrected, Refusal> {
    Job {
        tamper: Some(tamper),
        ..Job::new(&j.d, &j.side, &j.models)
    }
    .in_memory(&j.src)
}

fn unverified(r: Result<holecomp::correct::Corrected, Refusal>) -> String {
    match r {
        Err(Refusal::Unverified(why)) => why,
        Err(e) => panic!("refused for another reason: {e}"),
        Ok(_) => panic!("a wrong number got through the read-back"),
    }
}

/// The line start offsets of `src`.
fn line_starts(src: &[u8]) -> Vec<usize> {
    let mut v = vec![0];
    for (i, &b) in src.iter().enumerate() {
        if b == b'\n' {
            v.push(i + 1);
        }
    }
    v
}

/// For the first, a middle and the last hole of every sample with a model: one unit more
/// on any number the rewriter wrote on that hole's block (X, Y, Z or R) is refused.
#[test]
fn a_wrong_number_written_for_a_hole_is_refused() {
    let mut checked = 0;
    for j in jobs() {
        let good = correct(&j.src, &j.d, &j.side, &j.models, false).unwrap();
        verify(&good.output, &j.d, &mut good.holes.clone()).expect("the true output verifies");
        let starts = line_starts(&j.src);
        let n = good.holes.len();
        for i in [0, n / 2, n - 1] {
            let line = good.holes[i].hole.line as usize;
            let block = starts[line - 1]..starts.get(line).copied().unwrap_or(j.src.len());
            // Every patch on the hole's block that writes a number, one at a time.
            let ks: Vec<usize> = (0..good.patches.len())
                .filter(|&k| {
                    block.contains(&good.patches[k].range.start)
                        && bump(&good.patches[k].text).is_some()
                })
                .collect();
            assert!(!ks.is_empty(), "{}: hole {i} has no patch", j.name);
            for k in ks {
                let tamper = |patches: &mut Vec<Patch>| {
                    patches[k].text = bump(&patches[k].text).unwrap();
                };
                let why = unverified(tampered(&j, &tamper));
                assert!(why.contains("instead of"), "{}: {why}", j.name);
                checked += 1;
            }
        }
    }
    assert!(checked >= 6, "only {checked} holes were tampered with");
}

/// A hole lost (its block turned into a comment-free blank) or a hole added (its block
/// written twice) is refused with the count.
#[test]
fn a_hole_lost_or_added_is_refused() {
    for j in jobs() {
        let good = correct(&j.src, &j.d, &j.side, &j.models, false).unwrap();
        let starts = line_starts(&j.src);
        let h = &good.holes[good.holes.len() / 2];
        let line = h.hole.line as usize;
        let block = starts[line - 1]..starts[line];
        let text = String::from_utf8_lossy(&j.src[block.clone()]).into_owned();
        // Added: the hole's block once more, right after it (a canned cycle in force or
        // a Sinumerik MCALL drills again; explicit drilling repeats its plunge, which
        // drills nothing new, so it is left out).
        if h.hole.cycle != holecomp::interp::CycleId::Explicit {
            let add = |patches: &mut Vec<Patch>| {
                patches.retain(|p| !block.contains(&p.range.start));
                patches.push(Patch {
                    range: block.end..block.end,
                    text: text.clone(),
                });
                patches.sort_by_key(|p| p.range.start);
            };
            let why = unverified(tampered(&j, &add));
            assert!(why.contains("hole(s) instead of"), "{}: {why}", j.name);
        }
        // Lost: the last hole's block emptied.
        let last = good.holes.last().unwrap().hole.line as usize;
        let last_block = starts[last - 1]..starts[last] - 1;
        let lose = |patches: &mut Vec<Patch>| {
            patches.retain(|p| !last_block.contains(&p.range.start));
            patches.push(Patch {
                range: last_block.clone(),
                text: String::new(),
            });
            patches.sort_by_key(|p| p.range.start);
        };
        let why = unverified(tampered(&j, &lose));
        assert!(why.contains("instead of"), "{}: {why}", j.name);
    }
}

/// The verification on its own: the uncorrected program is refused against the corrected
/// hole list (every sample with a model moves some hole by more than half a unit), and a
/// corrected position moved by one unit in the hole list is refused too.
#[test]
fn verify_refuses_an_output_that_does_not_drill_the_corrected_holes() {
    for j in jobs() {
        let good = correct(&j.src, &j.d, &j.side, &j.models, false).unwrap();
        assert!(
            verify(&j.src, &j.d, &mut good.holes.clone()).is_err(),
            "{}: the uncorrected program verified as corrected",
            j.name
        );
        let mut holes = good.holes.clone();
        let unit = 10f64.powi(-(j.d.min_decimals(holes[0].hole.units) as i32));
        holes[0].corrected[1] += unit;
        let Err(Refusal::Unverified(why)) = verify(&good.output, &j.d, &mut holes) else {
            panic!("{}: a hole one unit off verified", j.name);
        };
        assert!(why.contains("Y is"), "{why}");
    }
}

/// The read-back walks the corrected program with an observer that reads no tokens (the
/// interpreter's token-less path for blocks of literal coordinates): it must find the
/// holes and the diagnostics the interpreter's hole list finds with every token, on every
/// word-address program, every refused fixture and every corrected sample.
#[test]
fn the_read_back_walk_finds_what_the_hole_list_finds() {
    use holecomp::correct::{FrontEnd, WordAddress};
    let same = |name: &str, src: &[u8], d: &Dialect| {
        let (want, want_diags) = holecomp::interp::holes(src, d);
        let mut got = Vec::new();
        let diags = WordAddress(d).walk_holes(src, &mut |h| got.push(h.clone()));
        assert_eq!(got, want, "{name}: the holes differ");
        assert_eq!(
            format!("{diags:?}"),
            format!("{:?}", want_diags.diagnostics),
            "{name}: the diagnostics differ"
        );
        want.len()
    };
    let mut holes = 0;
    for p in crate::common::all_programs() {
        let d = p.dialect();
        if holecomp::heidenhain::is_klartext(&d) {
            continue;
        }
        holes += same(&p.name, &p.src(), &d);
    }
    for e in crate::common::err_fixtures() {
        let d = crate::common::dialect_of(&e.path);
        if holecomp::heidenhain::is_klartext(&d) {
            continue;
        }
        same(&e.file, &std::fs::read(&e.path).unwrap(), &d);
    }
    for j in jobs() {
        let good = correct(&j.src, &j.d, &j.side, &j.models, false).unwrap();
        holes += same(&format!("{} corrected", j.name), &good.output, &j.d);
    }
    assert!(holes > 100, "only {holes} holes compared");
}
