//! Properties of the whole job on random input, in the normal test run: a stamped output
//! is refused, formatted numbers read back within half a unit of their last digit, G91
//! increments are recomputed so every absolute position survives a move, and a move
//! commutes with re-parsing (every hole moves by exactly its offset, nothing else does).

use crate::common::{extrapolating_launch_container, honest_refusal, within_half_unit, MoveShare};
use crate::programs::{accepted_program, DIALECTS};
use approx::abs_diff_eq;
use holecomp::correct::{correct, find_stamp, Refusal};
use holecomp::dialect::Dialect;
use holecomp::interp::{self, BlockView, CycleId, DrillPoint, Motion, Observer};
use holecomp::rewrite::format::{format_number, Style};
use holecomp::rewrite::{apply, rewrite, Target};
use holecomp::syntax::{number_at, Severity};
use proptest::prelude::*;
use std::sync::OnceLock;

fn dialects() -> &'static [Dialect] {
    static D: OnceLock<Vec<Dialect>> = OnceLock::new();
    D.get_or_init(Dialect::builtins)
}

/// How the offsets are dealt out: by hole index, or by position (holes at one XY move
/// alike, as any correction that is a function of the position does).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Deal {
    PerHole,
    PerPosition,
}

/// The end point of every plane move (G0/G1 naming X or Y) that is not the positioning
/// move of an explicit hole: the axes it names, absolute. A move elsewhere in the program
/// must never change these.
#[derive(Default)]
struct PlaneMoves {
    moves: Vec<[Option<f64>; 3]>,
    /// Index in `moves` of the last plane move, until a hole or a Z move claims it.
    last: Option<usize>,
    positioning: Vec<usize>,
}

impl Observer for PlaneMoves {
    fn block(&mut self, v: &BlockView<'_>) {
        // The plane move before an explicit plunge, or before a Sinumerik cycle called in
        // place (its block names no position), is the hole's positioning move: it moves
        // with the hole.
        let call_here = v.call.as_ref().is_some_and(|c| c.here) && !v.holes.is_empty();
        if v.in_hole || call_here {
            if let Some(i) = self.last.take() {
                self.positioning.push(i);
            }
        }
        if v.in_hole || v.holes.iter().any(|h| h.cycle != CycleId::Explicit) {
            return;
        }
        if !matches!(v.motion, Some(Motion::Rapid | Motion::Feed)) {
            return;
        }
        let named = |l: u8| v.words.iter().any(|w| w.letter == l);
        if !(named(b'X') || named(b'Y')) {
            return;
        }
        let mut p = [None; 3];
        for (k, l) in [b'X', b'Y', b'Z'].into_iter().enumerate() {
            if named(l) {
                p[k] = v.after[k];
            }
        }
        self.last = Some(self.moves.len());
        self.moves.push(p);
    }
}

fn plane_moves(src: &[u8], d: &Dialect) -> Vec<[Option<f64>; 3]> {
    let mut m = PlaneMoves::default();
    interp::run(src, d, &mut m);
    m.moves
        .into_iter()
        .enumerate()
        .filter(|(i, _)| !m.positioning.contains(i))
        .map(|(_, p)| p)
        .collect()
}

/// Whether a refused rewrite may be waived as [`honest_refusal`] (programs generated
/// without regard to the unsafe cases) or fails the property (the accepted-program
/// generators, built so that no move is unsafe).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Waiver {
    Honest,
    None,
}

/// Rewrites `src` moving every hole by one of `offsets` (zero when `offsets` is empty),
/// dealt out by `deal`; checks that re-parsing finds every hole at its target and every
/// other plane move where it was. Returns how many holes were checked at a target away
/// from where the program drilled them (0 when the dialect refuses the program or the
/// refusal was waived).
fn check_move(
    src: &[u8],
    d: &Dialect,
    offsets: &[[f64; 3]],
    deal: Deal,
    waiver: Waiver,
) -> Result<usize, TestCaseError> {
    let owned = crate::common::with_repeat_word(src, d);
    let src = &owned[..];
    let (before, out) = interp::holes(src, d);
    if out.has_errors() {
        return Ok(0);
    }
    let offset = |h: &DrillPoint| {
        if offsets.is_empty() {
            [0.0; 3]
        } else {
            let key = match deal {
                Deal::PerHole => h.index,
                Deal::PerPosition => {
                    // By the position in µm, whatever the units in force.
                    let mm = h.units.factor_to(holecomp::units::Units::Mm);
                    ((h.x * mm * 1000.0).round() as i64 * 31 + (h.y * mm * 1000.0).round() as i64)
                        .unsigned_abs() as usize
                }
            };
            let o = offsets[key % offsets.len()];
            let k = if h.units == holecomp::units::Units::Inch {
                1.0 / 25.4
            } else {
                1.0
            };
            [o[0] * k, o[1] * k, o[2] * k]
        }
    };
    let rw = rewrite(src, d, |h| Target::moved(h, offset(h)));
    if waiver == Waiver::Honest
        && !offsets.is_empty()
        && rw.has_errors()
        && honest_refusal(&rw.diagnostics, deal == Deal::PerHole)
    {
        return Ok(0);
    }
    prop_assert!(
        !rw.has_errors(),
        "{}: rewrite refused: {:?}",
        d.name,
        rw.diagnostics
    );
    if offsets.is_empty() {
        prop_assert!(
            rw.patches.is_empty(),
            "{}: a zero move patched {:?}",
            d.name,
            rw.patches
        );
    }
    let text = apply(src, &rw.patches).unwrap();
    let shown = String::from_utf8_lossy(&text).into_owned();
    let (after, out2) = interp::holes(&text, d);
    prop_assert!(
        !out2.has_errors(),
        "{}: the moved program is refused: {:?}\n{}",
        d.name,
        out2.diagnostics,
        shown
    );
    let moved = crate::common::check_moved_holes(
        d,
        &before,
        &after,
        &|b| Target::moved(b, offset(b)),
        &shown,
    )
    .map_err(TestCaseError::fail)?;
    let (m0, m1) = (plane_moves(src, d), plane_moves(&text, d));
    prop_assert_eq!(m0.len(), m1.len(), "{}: plane moves\n{}", d.name, shown);
    for (i, (p, q)) in m0.iter().zip(&m1).enumerate() {
        for k in 0..3 {
            let ok = match (p[k], q[k]) {
                // G90 words are untouched; a G91 increment recomputed after a G20/G21
                // switch is rounded to the block's resolution, so it may land up to half
                // an inch unit (0.00005 in) off.
                (Some(x), Some(y)) => within_half_unit(d, holecomp::units::Units::Inch, y, x),
                (None, _) => true,
                (Some(_), None) => false,
            };
            prop_assert!(
                ok,
                "{}: plane move {} axis {}: {:?} became {:?}\n{}",
                d.name,
                i,
                k,
                p[k],
                q[k],
                shown
            );
        }
    }
    Ok(moved)
}

/// A number in the given step of 0.001: `12.345`, `-12.345`, `.5`, `+2.0`.
fn inc(lo: i32, hi: i32) -> impl Strategy<Value = String> {
    (lo..hi, 0usize..3).prop_map(|(v, style)| {
        let sign = if v < 0 { "-" } else { "" };
        let a = v.unsigned_abs();
        match style {
            0 => format!("{sign}{}.{:03}", a / 1000, a % 1000),
            1 if a % 1000 == 0 => format!("{sign}{}.", a / 1000),
            _ if a < 1000 => format!("{sign}.{:03}", a),
            _ => format!("{sign}{}.{:03}", a / 1000, a % 1000),
        }
    })
}

/// A canned-cycle block valid in G91 and in G90 alike: the bottom is below the R plane
/// either way (`R-r Z-(r+z)`).
fn g91_cycle_block() -> impl Strategy<Value = String> {
    (
        prop::sample::select(vec!["G81", "G82 P1.", "G83 Q1.", "G73 Q1."]),
        prop::sample::select(vec!["G98", "G99"]),
        inc(-60000, 60000),
        inc(-60000, 60000),
        1u32..6,
        1u32..9,
    )
        .prop_map(|(g, rm, x, y, r, z)| format!("{rm} {g} X{x} Y{y} R-{r}. Z-{}. F100.", r + z))
}

/// One block of an incremental drilling program (mostly G91, now and then G90).
fn g91_block() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => g91_cycle_block(),
        2 => (inc(-60000, 60000), inc(-60000, 60000), 1u32..4)
            .prop_map(|(x, y, k)| format!("G81 X{x} Y{y} R-2. Z-5. {{REP}}{k}")),
        4 => (inc(-60000, 60000), inc(-60000, 60000)).prop_map(|(x, y)| format!("X{x} Y{y}")),
        2 => inc(-60000, 60000).prop_map(|x| format!("X{x}")),
        2 => inc(-60000, 60000).prop_map(|y| format!("Y{y}")),
        2 => Just("G80".to_string()),
        2 => (inc(-60000, 60000), inc(-60000, 60000)).prop_map(|(x, y)| format!("G0 X{x} Y{y}")),
        1 => (inc(-60000, 60000), inc(-60000, 60000))
            .prop_map(|(x, y)| format!("G1 X{x} Y{y} F200.")),
        1 => inc(-5000, 5000).prop_map(|z| format!("G0 Z{z}")),
        // Explicit plunges, each from a positioning move of its own and left by a
        // retract well above where it started (in G90 and in G91 alike), so the plane
        // moves after it are safe.
        1 => (inc(-60000, 60000), inc(-60000, 60000), 1u32..9).prop_map(|(x, y, z)| {
            format!("G80 G0 X{x} Y{y}{{NL}}G1 Z-{z}. F50.{{NL}}G0 Z{}.", z + 20)
        }),
        2 => (inc(-60000, 60000), inc(-60000, 60000), 1u32..9, 1u32..9).prop_map(
            |(x, y, r, z)| {
                format!(
                    "G80 G0 X{x} Y{y}{{NL}}G0 Z{r}.{{NL}}G1 Z-{z}. F50.{{NL}}G0 Z{}.",
                    z + 20
                )
            }
        ),
        1 => (1u32..9).prop_map(|z| format!("G0 Z{z}.")),
        1 => Just("G90".to_string()),
        2 => Just("G91".to_string()),
    ]
}

/// A G91 program that drills: its first block is a canned cycle.
fn g91_program() -> impl Strategy<Value = String> {
    (
        g91_cycle_block(),
        prop::collection::vec(g91_block(), 0..25),
        any::<bool>(),
    )
        .prop_map(|(first, blocks, crlf)| {
            let nl = if crlf { "\r\n" } else { "\n" };
            let mut s = format!("G21 G17 G90 G80{nl}G0 X100. Y100. Z10.{nl}G91{nl}");
            for b in std::iter::once(first).chain(blocks) {
                s.push_str(&b.replace("{NL}", nl));
                s.push_str(nl);
            }
            // A final incremental plane move: its absolute end point must survive too.
            s.push_str(&format!("G80 G91 G0 X5. Y-5.{nl}G90 G0 Z10.{nl}M30{nl}"));
            s
        })
}

fn offset3() -> impl Strategy<Value = [f64; 3]> {
    (-2.0f64..2.0, -2.0f64..2.0, -1.0f64..1.0).prop_map(|(x, y, z)| [x, y, z])
}

fn style() -> impl Strategy<Value = Style> {
    (0usize..7, any::<bool>(), any::<bool>(), 0usize..6).prop_map(
        |(frac_digits, plus, bare_point, pad)| Style {
            frac_digits,
            plus,
            bare_point,
            // A source number is bare (`.5`) or padded (`007.5`), never both.
            pad: if pad == 1 || bare_point { 0 } else { pad },
        },
    )
}

/// Values programs carry: anything in ±10 m, near zero, and on a rounding boundary.
fn value() -> impl Strategy<Value = f64> {
    prop_oneof![
        -10000.0f64..10000.0,
        -1.0f64..1.0,
        -0.001f64..0.001,
        (
            -1_000_000i64..1_000_000,
            prop::sample::select(vec![0.0005, 0.00005, 0.0])
        )
            .prop_map(|(n, h)| n as f64 * 0.001 + h),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// A corrected output (of a program with holes) carries a stamp, so correcting it
    /// again without `--force` is refused, naming the stamp's line; with `--force` the
    /// stamp is replaced, not added.
    #[test]
    fn stamped_output_is_refused(src in crate::lexer::drilling_program()) {
        let (side, models) = extrapolating_launch_container();
        for d in dialects() {
            let src = crate::common::with_repeat_word(src.as_bytes(), d);
            let src = String::from_utf8(src).unwrap();
            let Ok(c) = correct(src.as_bytes(), d, side, models, false) else {
                continue;
            };
            if c.holes.is_empty() {
                // Nothing to correct: the output is the input, unstamped.
                prop_assert_eq!(&c.output, src.as_bytes());
                continue;
            }
            let line = find_stamp(&c.output);
            prop_assert!(line.is_some(), "{}: no stamp in the output", d.name);
            match correct(&c.output, d, side, models, false) {
                Err(Refusal::Stamped(l)) => prop_assert_eq!(Some(l), line),
                Err(e) => prop_assert!(false, "{}: refused for another reason: {e}", d.name),
                Ok(_) => prop_assert!(false, "{}: a stamped output was corrected again", d.name),
            }
            let again = correct(&c.output, d, side, models, true);
            if let Err(Refusal::Program(diags)) = &again {
                if honest_refusal(diags, false) {
                    continue;
                }
            }
            prop_assert!(again.is_ok(), "{}: --force refused: {:?}", d.name, again.err());
            let again = again.unwrap().output;
            let text = String::from_utf8_lossy(&again);
            prop_assert_eq!(text.matches("program-sha256=").count(), 1, "{}", text);
        }
    }

    /// The printed number reads back (as the lexer reads it) within half a unit of its
    /// last digit, with a point, in the source's style, never as `-0`.
    #[test]
    fn formatted_numbers_read_back_within_half_a_unit(
        v in value(),
        st in style(),
        min in 3usize..5,
    ) {
        let text = format_number(v, st, min);
        let n = number_at(text.as_bytes(), 0, text.len(), false);
        prop_assert!(n.is_some(), "{v} -> `{text}` does not lex as a number");
        let n = n.unwrap();
        prop_assert_eq!(n.range(), 0..text.len(), "`{}` is not one number", text);
        prop_assert!(n.has_point(), "`{}` has no point", text);
        let decimals = st.frac_digits.max(min);
        prop_assert_eq!(n.frac_digits(), decimals, "`{}`", text);
        let half = 0.5 * 10f64.powi(-(decimals as i32));
        prop_assert!(
            (n.value - v).abs() <= half * (1.0 + 1e-9) + v.abs() * 1e-15,
            "{v} -> `{text}` reads back as {}", n.value
        );
        if n.value == 0.0 {
            prop_assert!(!text.starts_with('-'), "negative zero `{}`", text);
        }
        if v >= 0.0 && st.plus {
            prop_assert!(text.starts_with('+'), "`{}` lost its plus", text);
        }
        if st.bare_point && v.abs() < 0.5 {
            prop_assert!(text.trim_start_matches(['-', '+']).starts_with('.'), "`{}`", text);
        }
        if st.pad > 0 {
            prop_assert!(n.int_digits() >= st.pad, "`{}` lost its padding {}", text, st.pad);
        }
    }
}

/// Runs `cases` cases of a move property with proptest's runner (seeded by
/// `PROPTEST_RNG_SEED` like the `proptest!` tests, and shrinking a failure); `case`
/// returns, per dialect it checked, whether it checked a moved hole.
fn run_move_property<S: Strategy>(
    name: &str,
    cases: u32,
    strategy: S,
    dialects: &[&str],
    case: impl Fn(&S::Value) -> Result<Vec<(String, bool)>, TestCaseError>,
) where
    S::Value: std::fmt::Debug,
{
    use proptest::test_runner::{Config, TestRunner};
    let share = std::cell::RefCell::new(MoveShare::default());
    let mut runner = TestRunner::new(Config {
        cases,
        // The saved regressions are explicit tests below, as for the other properties.
        failure_persistence: None,
        ..Config::default()
    });
    let result = runner.run(&strategy, |v| {
        let seen = case(&v)?;
        for (d, moved) in seen {
            share.borrow_mut().record(&d, moved);
        }
        Ok(())
    });
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
    // Shrinking re-runs failing cases; a passing run records each case once.
    share.into_inner().require(name, dialects, 0.8);
}

/// G91 programs moved by zero are untouched; moved by random offsets per hole, every
/// hole lands on its target and every other plane move keeps its absolute end point.
/// Fanuc and LinuxCNC only (Sinumerik drills with cycle calls, see the next property).
#[test]
fn g91_recomputation_preserves_every_absolute_position() {
    let strategy = (g91_program(), prop::collection::vec(offset3(), 1..6));
    run_move_property(
        "g91_recomputation_preserves_every_absolute_position",
        128,
        strategy,
        &["fanuc", "linuxcnc"],
        |(src, offsets)| {
            let mut seen = Vec::new();
            for name in ["fanuc", "linuxcnc"] {
                let d = Dialect::builtin(name).unwrap();
                let src = src.as_bytes();
                check_move(src, &d, &[], Deal::PerHole, Waiver::Honest)?;
                check_move(src, &d, &[[0.0; 3]], Deal::PerHole, Waiver::Honest)?;
                let a = check_move(src, &d, offsets, Deal::PerHole, Waiver::Honest)?;
                let b = check_move(src, &d, offsets, Deal::PerPosition, Waiver::Honest)?;
                seen.push((name.to_string(), a > 0 && b > 0));
            }
            Ok(seen)
        },
    );
}

/// Programs each dialect accepts (Sinumerik MCALL and in-place cycle calls included),
/// moved by random offsets per hole or per position, re-parse to the moved holes and
/// nothing else moves; no refusal is waived, and at least 80 % of the cases must check
/// a moved hole in every dialect.
#[test]
fn a_move_commutes_with_reparsing() {
    for name in DIALECTS {
        let d = Dialect::builtin(name).unwrap();
        let strategy = (
            accepted_program(name),
            prop::collection::vec(offset3(), 1..6),
        );
        run_move_property(
            &format!("a_move_commutes_with_reparsing[{name}]"),
            96,
            strategy,
            &[name],
            |(src, offsets)| {
                let src = src.as_bytes();
                prop_assert!(!interp::holes(src, &d).1.has_errors(), "{name} refuses");
                check_move(src, &d, &[], Deal::PerHole, Waiver::None)?;
                let a = check_move(src, &d, offsets, Deal::PerHole, Waiver::None)?;
                let b = check_move(src, &d, offsets, Deal::PerPosition, Waiver::None)?;
                Ok(vec![(name.to_string(), a > 0 && b > 0)])
            },
        );
    }
}

/// The G91 generator is not vacuous: its programs are accepted by Fanuc and LinuxCNC
/// and drill holes.
#[test]
fn g91_programs_are_accepted_and_drill() {
    use proptest::strategy::ValueTree;
    use proptest::test_runner::TestRunner;
    let mut runner = TestRunner::deterministic();
    let (mut accepted, mut holes) = (0, 0);
    for _ in 0..64 {
        let src = g91_program().new_tree(&mut runner).unwrap().current();
        for name in ["fanuc", "linuxcnc"] {
            let d = Dialect::builtin(name).unwrap();
            let src = crate::common::with_repeat_word(src.as_bytes(), &d);
            let (h, out) = interp::holes(&src, &d);
            if !out.has_errors() {
                accepted += 1;
                holes += h.len();
            }
        }
    }
    assert!(accepted >= 100, "only {accepted} of 128 accepted");
    assert!(holes >= 200, "only {holes} holes");
}

/// Found by `g91_recomputation_preserves_every_absolute_position`: two explicit plunges
/// from one positioning move (a retract between them) were two holes that the correction
/// could move differently, so the positioning block was moved twice. Since issue 9 they
/// are one hole, as rs274 counts it: every plunge at one XY until the tool moves in X/Y;
/// both plunges move by its shift, the positioning block once.
#[test]
fn regression_second_plunge_from_one_positioning_move_dragged_the_first_hole() {
    let src = b"G21 G17 G90 G80\nG0 X100. Y100. Z10.\nG1 Z-1. F50.\nG0 Z10.\nG1 Z-1. F50.\nG0 Z10.\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let (holes, _) = interp::holes(src, &d);
    assert_eq!(holes.len(), 1, "{holes:?}");
    assert_eq!((holes[0].line, holes[0].z, holes[0].r), (3, -1.0, 10.0));
    let rw = rewrite(src, &d, |h| Target::moved(h, [0.25, -0.5, -0.2]));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = apply(src, &rw.patches).unwrap();
    assert_eq!(
        String::from_utf8_lossy(&out),
        "G21 G17 G90 G80\nG0 X100.250 Y99.500 Z10.\nG1 Z-1.200 F50.\nG0 Z10.\nG1 Z-1.200 F50.\nG0 Z10.\nM30\n"
    );
}

/// Found by `g91_recomputation_preserves_every_absolute_position`: a feed along Z that
/// goes nowhere in the program (from the R plane to the R plane) starts, in the
/// corrected program, from the raised R plane, so it would go down: a hole the original
/// does not have and no report lists. A Z feed that does not plunge in the original now
/// never plunges in the corrected program: it stays where the corrected tool is.
#[test]
fn regression_z_feed_from_a_corrected_r_plane_became_a_new_hole() {
    let src = b"G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG99 G81 X0. Y0. R-1. Z-1. F100.\nG80 G1 Z-1. F50.\nG0 Z10.\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let (before, _) = interp::holes(src, &d);
    assert_eq!(before.len(), 1);
    for dz in [0.285, -0.285] {
        let rw = rewrite(src, &d, |h| Target::moved(h, [0.0, 0.0, dz]));
        assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
        let out = apply(src, &rw.patches).unwrap();
        let (after, _) = interp::holes(&out, &d);
        assert_eq!(after.len(), 1, "{}", String::from_utf8_lossy(&out));
        if dz > 0.0 {
            // Raised: the feed is written to the raised R plane, a no-op as before.
            assert!(
                String::from_utf8_lossy(&out).contains("G80 G1 Z-0.715 F50."),
                "{}",
                String::from_utf8_lossy(&out)
            );
        }
    }
}

/// Found by `a_move_commutes_with_reparsing`: an explicit plunge right after a cycle at
/// the same XY starts from the cycle's R plane; when the correction raises that R plane
/// above the plunge's corrected bottom, the corrected "plunge" rises and the hole is no
/// longer drilled. It is refused now.
#[test]
fn regression_explicit_plunge_after_a_raised_r_plane_was_lost() {
    let src = b"G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG99 G81 X0. Y0. R0. Z-1. F100.\nG80 G1 Z-0.5 F50.\nG0 Z10.\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let (before, _) = interp::holes(src, &d);
    assert_eq!(before.len(), 2);
    let dz = |h: &DrillPoint| if h.index == 0 { 1.0 } else { 1.6 };
    let rw = rewrite(src, &d, |h| Target::moved(h, [0.0, 0.0, dz(h)]));
    let e = rw
        .diagnostics
        .iter()
        .find(|d| d.severity == Severity::Error);
    assert!(
        e.is_some(),
        "accepted: {}",
        String::from_utf8_lossy(&apply(src, &rw.patches).unwrap())
    );
    let e = e.unwrap();
    assert!(e.message.contains("would not go down"), "{e:?}");
    assert_eq!(&src[e.range.clone()], b"G80 G1 Z-0.5 F50.\n".as_slice());
    // Moved alike, the plunge still goes down.
    let rw = rewrite(src, &d, |h| Target::moved(h, [0.0, 0.0, 1.0]));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = apply(src, &rw.patches).unwrap();
    assert_eq!(interp::holes(&out, &d).0.len(), 2);
}

/// Found by `a_move_commutes_with_reparsing`: under G98 the rewriter inferred the return
/// mode from where the original tool ended, which is ambiguous when the R plane equals
/// the initial level (in G91, `R0.` from the initial level). It then assumed the
/// corrected program returns to the corrected R plane, while G98 returns to the initial
/// level, and the next incremental cycle was left unmoved.
#[test]
fn regression_g98_with_r_at_the_initial_level_returned_to_the_wrong_height() {
    // Z and R restated in the G91 block: a Fanuc-family control's reading of stored G90
    // values after G91 is refused since issue 9.
    let src = b"G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG99 G81 X0. Y0. R0. Z-1. F100.\nG98\nG91\nX0. Y0. R0. Z-1.\nG80\nG99 G81 X0. Y0. R0. Z-1. F100.\nG80 G90 G0 Z10.\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let (before, _) = interp::holes(src, &d);
    assert_eq!(before.len(), 3);
    assert_eq!((before[1].r, before[2].r), (10.0, 10.0));
    let dz = -0.4455;
    let rw = rewrite(src, &d, |h| Target::moved(h, [0.0, 0.0, dz]));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = apply(src, &rw.patches).unwrap();
    let (after, o) = interp::holes(&out, &d);
    assert!(!o.has_errors());
    assert_eq!(after.len(), 3);
    for (b, a) in before.iter().zip(&after) {
        for (want, got) in [(b.z + dz, a.z), (b.r + dz, a.r)] {
            assert!(
                abs_diff_eq!(want, got, epsilon = 0.0005 + 1e-9),
                "hole {}: {want} vs {got}\n{}",
                b.index,
                String::from_utf8_lossy(&out)
            );
        }
    }
}

/// Found by `random_drilling_programs_round_trip_and_move_exactly` (lexer.rs): a cycle
/// hole and an explicit plunge right after it at the same XY have the same target, but
/// the cycle hole's written (rounded) X was exactly half a unit from it, and the strict
/// comparison asked for a positioning move the plunge does not have: refused for
/// nothing.
#[test]
fn regression_plunge_after_a_cycle_hole_refused_at_half_a_unit() {
    let src = b"G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG99 G81 X0.000 Y0.000 R0. Z-1. Q1. P1. F100.\nX98.5\nG1 Z-1. F50.\nG80 G90 G0 Z10.\nM30\n";
    let d = Dialect::builtin("fanuc").unwrap();
    let rw = rewrite(src, &d, |h| Target::moved(h, crate::common::shift(h)));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let out = apply(src, &rw.patches).unwrap();
    let (after, o) = interp::holes(&out, &d);
    assert!(!o.has_errors());
    assert_eq!(after.len(), 3, "{}", String::from_utf8_lossy(&out));
}
