//! The read-back: the corrected program is walked again by the interpreter, and every
//! hole it drills is compared with the corrected hole it must be.

use super::expect::{Expect, Expectations};
use super::{FrontEnd, HoleCorrection, Refusal, WordAddress};
use crate::dialect::Dialect;
use crate::interp::DrillPoint;
use crate::rewrite;
use crate::syntax::{LineIndex, Severity};

/// Reads the corrected program back and checks that it drills exactly the corrected
/// holes: as many, each within half the controller's resolution of its corrected
/// position (the R plane of explicit holes is where the tool happens to be, so it is not
/// compared). The rewriter is built to make this true; this makes sure no program that
/// breaks it is ever written. Public so the tests can feed it hand-made outputs.
pub fn verify(output: &[u8], d: &Dialect, holes: &mut [HoleCorrection]) -> Result<(), Refusal> {
    verify_with(output, d, &WordAddress(d), holes)
}

/// [`verify`] through any [`FrontEnd`].
pub fn verify_with(
    output: &[u8],
    d: &Dialect,
    front: &dyn FrontEnd,
    holes: &mut [HoleCorrection],
) -> Result<(), Refusal> {
    let mut expect = Expectations::new(None);
    for h in holes.iter() {
        expect.push(&Expect::of(&h.hole, h.corrected), Some(h.total));
    }
    read_back(output, d, front, &mut expect, Some(holes)).map(|_| ())
}

/// The read-back of the job: the corrected program is walked once and each hole it
/// drills compared, as it is found, with the next of `expect`; `holes` (when kept) get
/// what was written and whether it moved. Returns how many holes moved.
pub(super) fn read_back(
    output: &[u8],
    d: &Dialect,
    front: &dyn FrontEnd,
    expect: &mut Expectations,
    mut holes: Option<&mut [HoleCorrection]>,
) -> Result<usize, Refusal> {
    let want = expect.len();
    let mut next = expect.reader().map_err(Refusal::from_io)?;
    let (mut found, mut moved) = (0usize, 0usize);
    let mut wrong: Option<String> = None;
    let mut failed: Option<std::io::Error> = None;
    let diagnostics = front.walk_holes(output, &mut |a| {
        let k = found;
        found += 1;
        if wrong.is_some() || failed.is_some() {
            return;
        }
        let e = match next.next() {
            Ok(Some(e)) => e,
            Ok(None) => return,
            Err(err) => {
                failed = Some(err);
                return;
            }
        };
        match compare(e, a, d) {
            Ok((written, m)) => {
                moved += usize::from(m);
                if let Some(h) = holes.as_deref_mut().and_then(|h| h.get_mut(k)) {
                    h.written = written;
                    h.moved = m;
                }
            }
            Err(why) => wrong = Some(why),
        }
    });
    if let Some(err) = failed {
        return Err(Refusal::from_io(err));
    }
    if let Some(e) = diagnostics.iter().find(|g| g.severity == Severity::Error) {
        let (line, col) = LineIndex::new(output).line_col(e.range.start);
        return Err(Refusal::Unverified(format!(
            "it is refused at its line {line}:{col}: {}",
            e.message
        )));
    }
    if found != want {
        return Err(Refusal::Unverified(format!(
            "it drills {found} hole(s) instead of {want}"
        )));
    }
    match wrong {
        Some(why) => Err(Refusal::Unverified(why)),
        None => Ok(moved),
    }
}

/// Compares the hole the corrected program drills (`a`) with what is expected of it:
/// when it is within half a unit on every compared axis, what was written and whether it
/// moved; else what is wrong.
fn compare(e: &Expect, a: &DrillPoint, d: &Dialect) -> Result<([f64; 4], bool), String> {
    let decimals = d.min_decimals(e.units);
    let got = [a.x, a.y, a.z, a.r];
    let axes = if e.keeps_approach { 3 } else { 4 };
    for k in 0..axes {
        let want = e.corrected[k];
        if !rewrite::resolution::within_half_unit(got[k], want, decimals) {
            return Err(format!(
                "hole {} (line {}): {} is {} instead of {}",
                e.index,
                e.line,
                ["X", "Y", "Z", "R"][k],
                got[k],
                want
            ));
        }
    }
    let moved = (0..axes).any(|k| !rewrite::resolution::same_value(got[k], e.orig[k], decimals));
    Ok((got, moved))
}
