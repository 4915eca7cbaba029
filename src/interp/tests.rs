//! Issue 9: reading programs as the control does.

use super::*;
use crate::dialect::code_of;
use crate::syntax::Severity;

fn d(name: &str) -> Dialect {
    Dialect::builtin(name).unwrap()
}

fn errors(src: &str, dialect: &str) -> Vec<String> {
    let (_, out) = holes(src.as_bytes(), &d(dialect));
    out.diagnostics
        .iter()
        .filter(|x| x.severity == Severity::Error)
        .map(|x| x.message.clone())
        .collect()
}

fn warnings(src: &str, dialect: &str) -> Vec<String> {
    let (_, out) = holes(src.as_bytes(), &d(dialect));
    out.diagnostics
        .iter()
        .filter(|x| x.severity == Severity::Warning)
        .map(|x| x.message.clone())
        .collect()
}

#[test]
fn codes_are_exactly_the_number_written() {
    assert_eq!(code_of(81.0), Some(810));
    assert_eq!(code_of(84.2), Some(842));
    assert_eq!(code_of(33.1), Some(331));
    assert_eq!(code_of(80.96), None);
    assert_eq!(code_of(-1.0), None);
    assert_eq!(code_of(29.96), None);
    let e = errors("G21 G90 G0 X0. Y0. Z5.\nG-1 X10.\nM29.96\nM30\n", "fanuc");
    assert_eq!(e.len(), 2, "{e:?}");
    assert!(e[0].contains("`G-1` is no G code"), "{e:?}");
}

#[test]
fn a_sinumerik_header_and_a_lone_percent_are_fine_text_after_percent_is_not() {
    let (h, out) = holes(
        b"%_N_PART_MPF\nG71 G90 G0 X0 Y0 Z50\nMCALL CYCLE81(10, 0, 2, -5, )\nX10 Y10\nMCALL\nM30\n",
        &d("sinumerik"),
    );
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(h.len(), 1);
    let (h, out) = holes(
        b"%\nG21 G90 G0 X0. Y0. Z5.\n%  \nG81 X1. Y1. R1. Z-1.\n",
        &d("fanuc"),
    );
    assert!(!out.has_errors());
    assert!(h.is_empty(), "the second % ends the program");
}

#[test]
fn fanuc_zero_without_a_point_is_zero_other_integers_stay_refused() {
    assert!(errors("G21 G90 G0 X0 Y0 Z10.\nG81 X5. Y5. R1. Z0\nM30\n", "fanuc").is_empty());
    let e = errors("G21 G90 G0 X0 Y0 Z10.\nG81 X5 Y5. R1. Z-1.\nM30\n", "fanuc");
    assert!(e.len() == 1 && e[0].contains("no decimal point"), "{e:?}");
}

#[test]
fn g10_l1_and_g28_on_z_alone_are_harmless() {
    let src = "G21 G90 G0 X0 Y0 Z10\nG10 L1 P1 Z0.5 R0.1\nG81 X5 Y5 R1 Z-2\nG80\nG91 G28 Z0\nG90\nG81 X9 Y5 R1 Z-2\nG80\nM2\n";
    let (h, out) = holes(src.as_bytes(), &d("linuxcnc"));
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(h.len(), 2);
    assert!(!errors("G21 G90 G0 X0 Y0 Z10\nG10 L2 P1 X0 Y0 Z0\nM2\n", "linuxcnc").is_empty());
    // X or Y through the reference point stays refused.
    assert!(!errors("G21 G90 G0 X0 Y0 Z10\nG28 X0 Z0\nM2\n", "linuxcnc").is_empty());
    // After G28 Z the height is unknown: a G91 cycle needs it.
    let e = errors(
        "G21 G90 G0 X0 Y0 Z10\nG28 Z0\nG91 G81 X5 R-1 Z-2\nM2\n",
        "linuxcnc",
    );
    assert!(e.iter().any(|m| m.contains("unknown Z")), "{e:?}");
}

#[test]
fn an_incremental_move_from_an_unknown_start_is_overridden_before_any_hole() {
    let src = "G21 G17 G90\nG91 G0 Z15.\nG90 G0 Z15.\nG0 X10. Y10.\nG1 Z-2. F100.\nG0 Z5.\nM30\n";
    let (h, out) = holes(src.as_bytes(), &d("fanuc"));
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(h.len(), 1);
}

#[test]
fn zero_feed_and_a_missing_units_word_warn() {
    let w = warnings("G90 G0 X0. Y0. Z5.\nG1 Z-1. F0\nG0 Z5.\nM30\n", "fanuc");
    assert!(w.iter().any(|m| m.contains("zero feed rate")), "{w:?}");
    assert!(w.iter().any(|m| m.contains("no units word")), "{w:?}");
    let mut stated = d("fanuc");
    stated.units_stated = true;
    let (_, out) = holes(b"G90 G0 X0. Y0. Z5.\nG1 Z-1. F10.\nM30\n", &stated);
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    assert_eq!(out.units_source, UnitsSource::Stated);
}

#[test]
fn a_mode_switch_under_a_cycle_follows_rs274_on_linuxcnc_and_is_refused_on_fanuc() {
    let src =
        "G20 G17 G90 G80\nG0 X0 Y0 Z1\nG98 G81 X1 Y1 Z-0.2 R0.1 F10\nG91 X0.5 L3\nG90 G80\nM2\n";
    let (h, out) = holes(src.as_bytes(), &d("linuxcnc"));
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    // rs274: the stored R0.1 and Z-0.2 now count from the initial level Z1.
    assert_eq!(h.len(), 4);
    assert!(
        (h[1].r - 1.1).abs() < 1e-9 && (h[1].z - 0.9).abs() < 1e-9,
        "{h:?}"
    );
    let fanuc = src
        .replace(" L3", " K3")
        .replace("G0 X0 Y0 Z1", "G0 X0. Y0. Z1.");
    let e = errors(
        &fanuc.replace("X1 Y1 Z-0.2 R0.1 F10", "X1. Y1. Z-0.2 R0.1 F10."),
        "fanuc",
    );
    assert!(e.iter().any(|m| m.contains("controls differ")), "{e:?}");
}

#[test]
fn repeat_counts_are_bounded_and_holes_counted_against_the_limit() {
    let e = errors(
        "G21 G90 G0 X0. Y0. Z10.\nG91 G81 X1. R-9. Z-1. K10000\nM30\n",
        "fanuc",
    );
    assert!(e.iter().any(|m| m.contains("from 0 to 9999")), "{e:?}");
    let mut small = d("fanuc");
    small.max_holes = 5;
    let (h, out) = holes(
        b"G21 G90 G0 X0. Y0. Z10.\nG91 G81 X1. R-9. Z-1. K9\nM30\n",
        &small,
    );
    assert_eq!(h.len(), 5, "the holes past the limit are counted, not kept");
    assert!(
        out.diagnostics.iter().any(|x| x
            .message
            .contains("drills 9 holes, more than the limit of 5")),
        "{:?}",
        out.diagnostics
    );
}

#[test]
fn rotary_and_parallel_axes_are_refused_unless_declared_harmless() {
    for w in ["B30.", "W-50.", "U5.", "A90."] {
        let src = format!("G21 G90 G0 X0. Y0. Z10.\nG0 X900. {w}\nG81 X1. Y1. R1. Z-1.\nM30\n");
        let e = errors(&src, "fanuc");
        assert!(
            e.iter().any(|m| m.contains("rotary or parallel")),
            "{w}: {e:?}"
        );
    }
    let mut d2 = d("fanuc");
    d2.harmless_axes[b'B' as usize] = true;
    let (_, out) = holes(b"G21 G90 G0 X0. Y0. Z10. B0.\nM30\n", &d2);
    assert!(!out.has_errors());
}

#[test]
fn haas_takes_l_as_the_repeat_count_and_fanuc_refuses_it() {
    let src = "G21 G90 G0 X0. Y0. Z5.\nG91 G99 G81 X0.5 R-3. Z-2. L3\nG90 G80\nM30\n";
    let (h, out) = holes(src.as_bytes(), &d("haas"));
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(h.len(), 3);
    assert!(errors(src, "fanuc")
        .iter()
        .any(|m| m.contains("`L3` has no meaning")));
    // LinuxCNC refuses K on a cycle (rs274: "K word with no G2, G3, ... to use it").
    let e = errors("G21 G90 G0 X0 Y0 Z5\nG81 X1 Y1 R1 Z-1 K2\nM2\n", "linuxcnc");
    assert!(e.iter().any(|m| m.contains("`K2` has no meaning")), "{e:?}");
}

#[test]
fn expanded_pecks_milling_and_touch_offs_share_one_hole_definition() {
    let src = "G21 G90\nG0 X0. Y0. Z5.\nG1 Z0. F10.\nG1 X4.5 F25.\nG0 Z5.\nG0 X10. Y0.\nG1 Z-2. F50.\nG0 Z5.\nG0 Z-1.5\nG1 Z-4. F50.\nG0 Z0.5\nG0 X20.\nG1 Z-1. F50.\nM30\n";
    let (h, out) = holes(src.as_bytes(), &d("fanuc"));
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(out.milling, 1, "the face-mill entry");
    let got: Vec<_> = h.iter().map(|h| (h.line, h.x, h.z, h.r)).collect();
    assert_eq!(got, vec![(7, 10.0, -4.0, 5.0), (13, 20.0, -1.0, 0.5)]);
}

#[test]
fn a_dialect_file_can_state_least_increments() {
    let text = include_str!("../../grammars/fanuc.toml").replace(
        "integer_coordinates = \"refuse\"",
        "integer_coordinates = \"least-increment\"\nleast_increment_mm = 0.001",
    );
    let li = Dialect::from_toml(&text, "shop.toml").unwrap();
    let src = "G21 G90 G0 X0 Y0 Z10000\nG99 G81 X25000 Y12500 R2000 Z-3. F100.\nG80\nM30\n";
    let (h, out) = holes(src.as_bytes(), &li);
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!((h[0].x, h[0].y, h[0].z, h[0].r), (25.0, 12.5, -3.0, 2.0));
    let rw = crate::rewrite::rewrite(src.as_bytes(), &li, |h| {
        crate::rewrite::Target::moved(h, [0.1, 0.0, 0.0])
    });
    let out = crate::rewrite::apply(src.as_bytes(), &rw.patches).unwrap();
    let text = String::from_utf8(out).unwrap();
    // Written with a point: whole units on any Fanuc control.
    assert!(text.contains("G81 X25.100 Y12500 R2000"), "{text}");
    let (again, _) = holes(text.as_bytes(), &li);
    assert!((again[0].x - 25.1).abs() < 1e-9 && again[0].y == 12.5);
    let whole = include_str!("../../grammars/fanuc.toml").replace(
        "integer_coordinates = \"refuse\"",
        "integer_coordinates = \"whole-units\"",
    );
    let (h, _) = holes(
        src.as_bytes(),
        &Dialect::from_toml(&whole, "w.toml").unwrap(),
    );
    assert_eq!(h[0].x, 25000.0);
}

#[test]
fn a_rapid_sideways_from_the_bottom_of_a_hole_warns_in_check() {
    let w = warnings(
        "G21 G90 G0 X0. Y0. Z5.\nG1 Z-2. F50.\nG0 X10.\nG0 Z5.\nM30\n",
        "fanuc",
    );
    assert!(
        w.iter()
            .any(|m| m.contains("leaves the hole drilled at line 2 sideways")),
        "{w:?}"
    );
    let w = warnings(
        "G21 G90 G0 X0. Y0. Z5.\nG1 Z-2. F50.\nG0 Z1.\nG0 X10.\nM30\n",
        "fanuc",
    );
    assert!(w.iter().all(|m| !m.contains("sideways")), "{w:?}");
}

#[test]
fn a_cycle_without_z_or_r_is_refused_and_later_blocks_inherit_them() {
    let e = errors(
        "G21 G90 G0 X0. Y0. Z5.\nG81 X10. Y10. R2. F100.\nG80\nM30\n",
        "fanuc",
    );
    assert!(
        e.iter()
            .any(|m| m.contains("G81: the hole bottom Z is not given")),
        "{e:?}"
    );
    let e = errors(
        "G21 G90 G0 X0. Y0. Z5.\nG81 X10. Y10. Z-5. F100.\nG80\nM30\n",
        "fanuc",
    );
    assert!(
        e.iter()
            .any(|m| m.contains("G81: the R plane is not given")),
        "{e:?}"
    );
    let (h, out) = holes(
        b"G21 G90 G0 X0. Y0. Z5.\nG81 X10. Y10. Z-5. R2. F100.\nX20.\nG80\nM30\n",
        &d("fanuc"),
    );
    assert!(out.diagnostics.is_empty(), "{:?}", out.diagnostics);
    assert_eq!((h[1].z, h[1].r), (-5.0, 2.0));
    assert_eq!(h[0].inherited & (inherit::Z | inherit::R), 0);
    assert_eq!(
        h[1].inherited & (inherit::Z | inherit::R),
        inherit::Z | inherit::R
    );
}

/// Every block as an observer sees it, in words; with `TOKENS` false, as an observer
/// that reads no tokens sees it (the tokens and the words' token indices left out).
#[derive(Default)]
struct Seen<const TOKENS: bool>(Vec<String>);

impl<const T: bool> Observer for Seen<T> {
    const TOKENS: bool = T;
    fn block(&mut self, v: &BlockView<'_>) {
        let words: Vec<_> = v.words.iter().map(|w| (w.letter, w.num)).collect();
        let (tokens, words) = if T {
            (format!("{:?}", v.tokens), format!("{:?}", v.words))
        } else {
            (String::new(), format!("{words:?}"))
        };
        self.0.push(format!(
            "{} {} {} {} {:?} {} {:?} {:?} {:?} {:?} {:?} {} {:?} {:?}",
            tokens,
            words,
            v.line,
            v.start,
            v.units,
            v.incremental,
            v.before,
            v.after,
            v.motion,
            v.cycle,
            v.holes,
            v.in_hole,
            v.closes,
            v.call
        ));
    }
}

/// Blocks of coordinates alone, sorted without the general checks (by the word buffer's
/// notes, or asking each word; lexed without their tokens for an observer that reads
/// none), give every observer and every outcome what the general way gives: on random programs of the words that
/// decide between the two (coordinates with and without a point, parametric values,
/// block numbers, repeat words, codes, comments, errors) in every word-address dialect.
#[test]
fn coordinate_blocks_sorted_fast_are_sorted_as_the_general_way_sorts_them() {
    let vocabulary = [
        "G0",
        "G1",
        "G2",
        "G81",
        "G83",
        "G80",
        "G90",
        "G91",
        "G98",
        "G99",
        "G20",
        "G21",
        "G18",
        "G28",
        "G53",
        "G17",
        "X1.",
        "X-2.5",
        "Y3.",
        "Y0",
        "X0",
        "Z-5.",
        "Z10.",
        "Z.5",
        "R2.",
        "R-1.",
        "X5",
        "Y7",
        "Z-3",
        "R1",
        "K2",
        "L3",
        "N10",
        "n20",
        "F100.",
        "F0",
        "M30",
        "Q1.",
        "(c)",
        "; c",
        "#1=2",
        "X#1",
        "/",
        "x1.5",
        "y-1.",
        "A1.",
        "P1",
        "X[1+2]",
        "CYCLE81(10,0,2,-5)",
        "MCALL",
        "X1.2.3",
        "&",
        "X-0.",
        "Y-0.",
    ];
    let dialects = word_address_dialects();
    let mut next = crate::testing::xorshift(0x2545_f491_4f6c_dd1du64);
    let mut fast_blocks = 0;
    for case in 0..6000 {
        let mut src = String::from("G21 G90 G0 X0. Y0. Z50.\n");
        for _ in 0..(next() % 12) {
            let words = 1 + next() % 4;
            let line: Vec<&str> = (0..words)
                .map(|_| vocabulary[(next() % vocabulary.len() as u64) as usize])
                .collect();
            src.push_str(&line.join(" "));
            src.push('\n');
        }
        let d = &dialects[case % dialects.len()];
        assert_every_way_agrees(&src, d);
        fast_blocks += src
            .lines()
            .filter(|l| {
                l.split(' ')
                    .all(|w| w.starts_with(['X', 'Y', 'Z', 'R', 'N']) && w.contains('.'))
            })
            .count();
    }
    // The comparison is worth something only if many blocks took the fast way.
    assert!(fast_blocks > 1500, "{fast_blocks}");
}

/// Blocks of X and Y alone in a canned cycle, drilled by `Interp::cycle_lean`, give
/// every observer and every outcome what the general way gives: on random cycle series
/// (absolute and incremental, G98/G99, repeat words, units, planes, mode switches, Z and
/// R restated, unknown positions, other motions) in every word-address dialect.
#[test]
fn cycle_holes_drilled_lean_are_drilled_as_the_general_way_drills_them() {
    let starts = [
        "G81 X1. Y2. Z-5. R2.",
        "G99 G83 Z-8. R1. Q2.",
        "G98 G82 X3. Z-4. R3. P100",
        "G91 G81 X1. Z-5. R-2.",
        "G91 G81 X1. Z-1. R-10.",
        "G81 Z-5. R2. K2",
        "G73 X1. Y1. Z2. R1.",
        "G81 X0 Y0 Z-1. R0",
        "G84 Z-6. R4.",
        "G85 Z-6.",
        "G81 R2.",
    ];
    let others = [
        "G90",
        "G91",
        "G98",
        "G99",
        "G20",
        "G21",
        "G18",
        "G17",
        "G80",
        "G0 X5. Y5.",
        "G0 Z20.",
        "G28 Z0",
        "Z-7.",
        "R3.",
        "Z-2. R1.",
        "K3",
        "L2",
        "X4. K0",
        "F0",
        "F100.",
        "(c)",
        "N5",
        "M30",
        "X#1",
        "#1=2",
        "G53 X1.",
        "G81",
        "G83 Z-9. R1. Q1.",
        "X1.2.3",
    ];
    let coordinates = [
        "X", "Y", "X- Y", "Y- X", "x", "X-0.", "Y-0.", "N7 X", "X Z", "X Y Z R", "Z R", "Y r",
    ];
    let dialects = word_address_dialects();
    let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15u64);
    let mut xy_blocks = 0;
    let mut handed = 0;
    for case in 0..3000 {
        let mut src = String::from("G21 G90 G17 G0 X0. Y0. Z50.\n");
        if next().is_multiple_of(8) {
            src = String::from("G21 G90 G17\n");
        }
        src.push_str(starts[(next() % starts.len() as u64) as usize]);
        src.push('\n');
        for _ in 0..(next() % 16) {
            if next().is_multiple_of(3) {
                src.push_str(others[(next() % others.len() as u64) as usize]);
            } else {
                let c = coordinates[(next() % coordinates.len() as u64) as usize];
                let v = |n: u64| format!("{}.{}", n % 50, n % 7);
                let line = match c {
                    "X" | "Y" | "x" => format!("{c}{}", v(next())),
                    "X- Y" => format!("X-{} Y{}", v(next()), v(next())),
                    "Y- X" => format!("Y-{} X{}", v(next()), v(next())),
                    "N7 X" => format!("N7 X{} Y{}", v(next()), v(next())),
                    "X Z" => format!("X{} Z-{}", v(next()), v(next())),
                    "X Y Z R" => {
                        let (x, y, z, r) = (v(next()), v(next()), v(next()), v(next()));
                        format!("X{x} Y{y} Z-{z} R{r}")
                    }
                    // R below Z now and then: refused, by every way alike.
                    "Z R" => format!("Z{} R{}", v(next()), v(next())),
                    "Y r" => format!("Y{} r{}", v(next()), v(next())),
                    other => other.to_string(),
                };
                src.push_str(&line);
                xy_blocks += 1;
            }
            src.push('\n');
        }
        let d = &dialects[case % dialects.len()];
        handed += assert_every_way_agrees(&src, d);
    }
    assert!(xy_blocks > 10_000, "{xy_blocks}");
    // The holes-alone comparison is worth something only if many blocks were handed so.
    assert!(handed > 3000, "{handed}");
}

/// The built-in word-address dialects the randomised tests run every program through.
fn word_address_dialects() -> Vec<Dialect> {
    ["fanuc", "linuxcnc", "haas", "sinumerik"]
        .iter()
        .map(|n| d(n))
        .collect()
}

/// `src` run every fast way (the word buffer's notes; without them each word asked, as
/// for a dialect that does not take X, Y, Z, R and N as they stand; an observer that
/// reads no tokens) gives every observer and the outcome what the general way gives.
fn assert_every_way_agrees(src: &str, d: &Dialect) -> usize {
    let general_way = Ways {
        coordinates: false,
        notes: false,
        lean: false,
        lean_blocks: false,
    };
    let word_by_word = Ways {
        coordinates: true,
        notes: false,
        lean: true,
        lean_blocks: true,
    };
    // The lean cycle inside the general block, without `Interp::lean_block`.
    let lean_in_block = Ways {
        lean_blocks: false,
        ..Ways::FAST
    };
    let mut general = Seen::<true>::default();
    let b = run_with(src.as_bytes(), d, &mut general, general_way);
    for ways in [Ways::FAST, word_by_word, lean_in_block] {
        let mut fast = Seen::<true>::default();
        let a = run_with(src.as_bytes(), d, &mut fast, ways);
        assert_eq!(fast.0, general.0, "{src}");
        assert_eq!(format!("{:?}", a), format!("{:?}", b), "{src}");
    }
    // An observer that reads no tokens: the usual blocks are lexed without them.
    let mut general = Seen::<false>::default();
    run_with(src.as_bytes(), d, &mut general, general_way);
    for ways in [Ways::FAST, lean_in_block] {
        let mut fast = Seen::<false>::default();
        let a = run_with(src.as_bytes(), d, &mut fast, ways);
        assert_eq!(fast.0, general.0, "{src}");
        assert_eq!(format!("{:?}", a), format!("{:?}", b), "{src}");
    }
    // An observer that reads the holes alone: handed the usual block's holes without
    // its view, it gets every hole the general way's views hold.
    let mut general = HolesAlone::<false>::default();
    run_with(src.as_bytes(), d, &mut general, general_way);
    let mut alone = HolesAlone::<true>::default();
    let a = run_with(src.as_bytes(), d, &mut alone, Ways::FAST);
    assert_eq!(alone.holes, general.holes, "{src}");
    assert_eq!(format!("{:?}", a), format!("{:?}", b), "{src}");
    alone.handed
}

/// The holes of every block; with `ALONE`, as an observer that reads nothing else is
/// handed them ([`Observer::holes`], counted in `handed`).
#[derive(Default)]
struct HolesAlone<const ALONE: bool> {
    holes: Vec<DrillPoint>,
    handed: usize,
}

impl<const A: bool> Observer for HolesAlone<A> {
    const TOKENS: bool = false;
    const HOLES_ALONE: bool = A;
    fn block(&mut self, v: &BlockView<'_>) {
        self.holes.extend_from_slice(v.holes);
    }
    fn holes(&mut self, holes: &[DrillPoint]) {
        assert!(A, "handed holes alone without asking");
        self.holes.extend_from_slice(holes);
        self.handed += 1;
    }
}
