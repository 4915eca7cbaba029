use super::*;
use crate::interp::holes;

fn dialect(name: &str) -> Dialect {
    Dialect::builtin(name).unwrap()
}

/// A synthetic correction: a function of the hole position, different for every hole.
fn shift(h: &DrillPoint) -> [f64; 3] {
    let k = if h.units == crate::units::Units::Inch {
        1.0 / 25.4
    } else {
        1.0
    };
    [
        k * (0.1 + h.x * 1e-3),
        k * (-0.05 + h.y * 2e-4 + h.x * 1e-4),
        k * (0.02 + h.x * 1e-5),
    ]
}

/// Moves every hole by `shift`, re-parses the output and checks that every hole moved by
/// exactly its offset (within half the resolution) and that every patch replaced a number.
fn round_trip(src: &str, d: &str) -> String {
    let d = dialect(d);
    let (before, out) = holes(src.as_bytes(), &d);
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    let rw = rewrite(src.as_bytes(), &d, |h| Target::moved(h, shift(h)));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let text = apply(src.as_bytes(), &rw.patches).unwrap();
    let (after, out2) = holes(&text, &d);
    assert!(
        !out2.has_errors(),
        "{:?}\n{}",
        out2.diagnostics,
        String::from_utf8_lossy(&text)
    );
    assert_eq!(
        before.len(),
        after.len(),
        "{}",
        String::from_utf8_lossy(&text)
    );
    for (b, a) in before.iter().zip(&after) {
        let s = shift(b);
        let decimals = d.min_decimals(b.units);
        // Explicit drilling keeps its approach height: only the plunge depth moves.
        let dr = if b.cycle.keeps_approach() { 0.0 } else { s[2] };
        for (k, (orig, new, ds)) in [
            (b.x, a.x, s[0]),
            (b.y, a.y, s[1]),
            (b.z, a.z, s[2]),
            (b.r, a.r, dr),
        ]
        .into_iter()
        .enumerate()
        {
            assert!(
                super::resolution::within_half_unit(new, orig + ds, decimals),
                "hole {} axis {k}: {orig} + {ds} != {new}\n{}",
                b.index,
                String::from_utf8_lossy(&text)
            );
        }
    }
    for p in &rw.patches {
        if !p.range.is_empty() {
            let old = &src.as_bytes()[p.range.clone()];
            let n = crate::syntax::number_at(old, 0, old.len(), true);
            assert!(
                n.is_some_and(|n| n.range().end == old.len()),
                "patch replaced non-number {:?}",
                String::from_utf8_lossy(old)
            );
        }
    }
    String::from_utf8(text).unwrap()
}

#[test]
fn no_correction_is_byte_identical() {
    for (src, d) in [
        ("%\nO1\nG90 G81 X1. Y2. Z-3. R1.\nX5.\nM30\n%\n", "fanuc"),
        ("G0 X0 Y0 Z5\nG91 G81 X10 R-3 Z-4 L4\nM2\n", "linuxcnc"),
    ] {
        let rw = rewrite(src.as_bytes(), &dialect(d), Target::of);
        assert!(rw.patches.is_empty(), "{:?}", rw.patches);
        assert_eq!(apply(src.as_bytes(), &rw.patches).unwrap(), src.as_bytes());
    }
}

#[test]
fn fanuc_continuation_keeps_style_and_inserts_inherited_words() {
    let src = "%\r\nO1000\r\nG90 G0 X0. Y0. Z50.\r\nG99 G81 X100. Y150. Z-6. R2. F100.\r\nX200.\r\nX300.\r\nG80\r\nG0 Z50.\r\nM30\r\n%\r\n";
    let out = round_trip(src, "fanuc");
    assert!(out.contains("X100.200 Y149.990 Z-5.979 R2.021"), "{out}");
    // The continuation block inherited Y, Z and R; they move differently now.
    assert!(
        out.contains("\r\nX200.300 Y150.000 Z-5.978 R2.022\r\n"),
        "{out}"
    );
    assert!(out.ends_with("M30\r\n%\r\n"));
}

#[test]
fn g91_repeats_expand_when_holes_move_differently() {
    let src = "G21 G90 G0 X0 Y0 Z10\nG91 G98 G81 X25 Y0 R-8 Z-5 L3\nG90 G80 G0 Z10\nM2\n";
    let out = round_trip(src, "linuxcnc");
    assert!(out.contains("L1"), "{out}");
}

#[test]
fn g99_incremental_continuation_follows_linuxcnc() {
    let src = "G21 G90 G0 X0 Y50 Z10\nG99 G91 G81 X10 R-8 Z-5 L2\nX10\nG90 G80\nM2\n";
    round_trip(src, "linuxcnc");
}

#[test]
fn explicit_drilling_moves_the_positioning_block() {
    let src = "%\nO2\nG90 G0 X10. Y20.\nG0 Z2.\nG1 Z-5. F200.\nG0 Z5.\nG0 X30.\nG0 Z2.\nG1 Z-5.\nG0 Z5.\nM30\n%\n";
    let out = round_trip(src, "fanuc");
    // The second position inherited Y, which now has to be written.
    assert!(out.contains("G0 X30.130 Y19.957\n"), "{out}");
}

#[test]
fn sinumerik_mcall_shifts_the_cycle_depth() {
    let src = "%_N_PANEL_MPF\n;$PATH=/_N_MPF_DIR\nG71 G90 G0 X0 Y0 Z50\nMCALL CYCLE81(10, 0, 2, -5, )\nX10 Y10\nX20 Y10\nMCALL\nM30\n";
    let out = round_trip(src, "sinumerik");
    assert!(
        out.contains("MCALL CYCLE81(10, 0.020, 2, -4.980, )\nX10.110"),
        "{out}"
    );
}

#[test]
fn inch_program_gets_four_decimals() {
    let src =
        "%\nO3\nG20 G90 G0 X0. Y0. Z1.\nG83 X1.2500 Y2.5000 Z-.5 R.1 Q.1 F10.\nX2.5\nG80\nM30\n%\n";
    let out = round_trip(src, "fanuc");
    assert!(out.contains("Z-.4992 R.1008"), "{out}");
}

#[test]
fn plane_move_after_a_corrected_hole_is_restored() {
    let src = "G90 G0 X0 Y0 Z5\nG81 X10 Y10 R2 Z-3\nG80\nG0 X50\nG1 X60 Y0 F100\nM2\n";
    let out = round_trip(src, "linuxcnc");
    // `G0 X50` inherited Y from the corrected hole: it gets the original Y back.
    assert!(out.contains("G0 X50 Y10.000"), "{out}");
}

#[test]
fn overlapping_patches_are_refused() {
    let p = [
        Patch {
            range: 0..3,
            text: "a".into(),
        },
        Patch {
            range: 2..4,
            text: "b".into(),
        },
    ];
    assert!(apply(b"hello", &p).is_err());
}

/// Found by the near-G-code proptest: a Sinumerik drilling call in a block that also
/// moves must leave the identity rewrite byte-identical.
#[test]
fn regression_identity_with_call_and_move_in_one_block() {
    for src in [
        "X0\nY0CYCLE81(10,0,2,-5,)X1\ny0ff",
        "X0\nY0CYCLE81(10,0,2,-5,)X1\ny0\n",
    ] {
        let rw = rewrite(src.as_bytes(), &dialect("sinumerik"), Target::of);
        assert!(rw.patches.is_empty(), "{src:?}: {:?}", rw.patches);
    }
}

/// Found by the random-program proptest: an explicit plunge right after a G91 repeat
/// drills at the last repeat's position, which the expansion already moved there.
#[test]
fn regression_plunge_after_expanded_repeat() {
    let src = "G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG91 G81 X-55.000 R-8. Z-4. K3\nG1 Z-1. F50.\nG80 G90 G0 Z10.\nM30\n";
    round_trip(src, "fanuc");
}

/// Issue 9, case 1: a CAM post's expanded pecks are one hole; with +0.5 mm in Z every Z
/// move below the height the first plunge started from moves by +0.5 (the re-entry
/// rapids included), so each re-entry keeps its clearance above the corrected peck.
#[test]
fn expanded_pecks_are_one_hole_and_every_re_entry_moves() {
    let src = "G21 G90\nG0 X10. Y20. Z5.\nG1 Z-2. F100.\nG0 Z5.\nG0 Z-1.65\nG1 Z-4. F100.\nG0 Z5.\nG0 Z-3.65\nG1 Z-6. F100.\nG0 Z5.\nG0 X40.\nM30\n";
    let d = dialect("fanuc");
    let (h, out) = holes(src.as_bytes(), &d);
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(h.len(), 1, "{h:?}");
    assert_eq!(
        (h[0].line, h[0].x, h[0].y, h[0].z, h[0].r),
        (3, 10.0, 20.0, -6.0, 5.0)
    );
    let rw = rewrite(src.as_bytes(), &d, |h| Target::moved(h, [0.0, 0.0, 0.5]));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let text = String::from_utf8(apply(src.as_bytes(), &rw.patches).unwrap()).unwrap();
    assert_eq!(
        text,
        "G21 G90\nG0 X10. Y20. Z5.\nG1 Z-1.500 F100.\nG0 Z5.\nG0 Z-1.150\nG1 Z-3.500 F100.\nG0 Z5.\nG0 Z-3.150\nG1 Z-5.500 F100.\nG0 Z5.\nG0 X40.\nM30\n"
    );
    let (again, _) = holes(text.as_bytes(), &d);
    assert_eq!(again.len(), 1);
    assert!((again[0].z + 5.5).abs() < 1e-9);
}

/// Issue 9, case 2: a plunge left by a feed in the plane is milling (left as it is and
/// counted); a touch-off left by an upward rapid is a hole, and the cycle after it may
/// start from the corrected retract height.
#[test]
fn milling_is_left_alone_and_a_touch_off_is_a_hole() {
    let src = "G21 G90\nG0 X0. Y0. Z5.\nG1 Z0. F10.\nG1 X4.5 F25.\nG0 Z5.\nG0 X20. Y20.\nG1 Z0. F20.\nG0 Z0.5\nG99 G82 X30. Y30. R0.5 Z-1. P100 F50.\nG80\nM30\n";
    let d = dialect("fanuc");
    let (h, out) = holes(src.as_bytes(), &d);
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    assert_eq!(out.milling, 1);
    assert_eq!(h.len(), 2, "{h:?}");
    assert_eq!((h[0].line, h[0].x, h[0].z, h[0].r), (7, 20.0, 0.0, 5.0));
    let rw = rewrite(src.as_bytes(), &d, |h| Target::moved(h, [0.1, 0.0, -0.2]));
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    assert_eq!(rw.milling, 1);
    let text = String::from_utf8(apply(src.as_bytes(), &rw.patches).unwrap()).unwrap();
    assert!(text.contains("G1 Z0. F10.\nG1 X4.5 F25.\n"), "{text}");
    assert!(
        text.contains("G0 X20.100 Y20.\nG1 Z-0.200 F20.\nG0 Z0.300\n"),
        "{text}"
    );
}

/// A program over the hole limit is refused, never a panic, even where an explicit hole
/// past the limit is closed by a cycle block.
#[test]
fn over_the_hole_limit_is_refused_without_a_panic() {
    let mut d = dialect("fanuc");
    d.max_holes = 1;
    let src = "G21 G90 G0 X0. Y0. Z5.\nG1 Z-1. F50.\nG0 Z5.\nG0 X5.\nG1 Z-1. F50.\nG81 X9. Y9. R1. Z-2.\nG80\nM30\n";
    let rw = rewrite(src.as_bytes(), &d, |h| Target::moved(h, [0.1, 0.0, 0.0]));
    assert!(rw.has_errors());
    assert!(rw.patches.is_empty());
}

/// The hair of the 1,000,000-hole grid (hole 513322): the continuation block inherits
/// Z-4.48 from the hole before it, and its target is 0.000000996 mm more than half a unit
/// away. Writing the target at the resolution gives Z-4.479, not the value in force, so
/// the word must be inserted; the old "within half a unit plus 1e-9" rule left it out and
/// the read-back refused the program.
#[test]
fn a_target_a_hair_over_half_a_unit_from_the_modal_value_is_written() {
    let src = "%\nO1\nG90 G21 G17 G0 X0. Y0. Z10.\nG99 G81 X5.000 Y5.000 Z-4.5 R2. F400\nX10.000\nG80\nM30\n%\n";
    let d = dialect("fanuc");
    let zs = [-4.4800001, -4.479499999003988];
    let rw = rewrite(src.as_bytes(), &d, |h| Target {
        z: zs[h.index],
        ..Target::of(h)
    });
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let text = String::from_utf8(apply(src.as_bytes(), &rw.patches).unwrap()).unwrap();
    assert!(text.contains("Z-4.480 R2."), "{text}");
    assert!(text.contains("\nX10.000 Z-4.479\n"), "{text}");
    let (after, _) = holes(text.as_bytes(), &d);
    for (h, z) in after.iter().zip(zs) {
        assert!(
            resolution::within_half_unit(h.z, z, 3),
            "{} vs {z}\n{text}",
            h.z
        );
    }
}

/// A target that writes as the value in force leaves the block alone, even when the value
/// in force was written finer than the controller's resolution.
#[test]
fn a_target_that_writes_as_the_value_in_force_changes_nothing() {
    let src = "%\nO1\nG90 G0 X0. Y0. Z10.\nG99 G81 X5.000 Y5.000 Z-4.4796 R2. F400\nX10.000\nG80\nM30\n%\n";
    let d = dialect("fanuc");
    let rw = rewrite(src.as_bytes(), &d, |h| Target {
        x: h.x + 0.0004,
        z: h.z - 0.00004,
        ..Target::of(h)
    });
    assert!(rw.patches.is_empty(), "{:?}", rw.patches);
}

/// Targets a hair either side of half a unit from the modal Z and R in force, for many
/// holes in a row: every hole read back is within half a unit of its target (the old
/// tolerance pair failed on every hair under 1e-9 mm beyond half a unit).
#[test]
fn hairs_around_half_a_unit_always_read_back_within_half_a_unit() {
    let n = 400;
    let mut src =
        String::from("%\nO1\nG90 G21 G17 G0 X0. Y0. Z10.\nG99 G81 X1.000 Y5.000 Z-4.5 R2. F400\n");
    for i in 2..=n {
        src.push_str(&format!("X{i}.000\n"));
    }
    src.push_str("G80\nM30\n%\n");
    let d = dialect("fanuc");
    let hairs = [0.0, 1e-12, 1e-10, 9.96e-10, 1e-9, 2e-9, 1e-7];
    let target = |i: usize| {
        // Around the value the previous hole writes: -4.480 then a half unit off it.
        let hair = hairs[i % hairs.len()] * if i.is_multiple_of(2) { 1.0 } else { -1.0 };
        let off = if (i / hairs.len()).is_multiple_of(2) {
            0.0005
        } else {
            -0.0005
        };
        (-4.48 + off + hair, 2.52 - off - hair)
    };
    let rw = rewrite(src.as_bytes(), &d, |h| {
        let (z, r) = target(h.index);
        Target {
            z,
            r,
            ..Target::of(h)
        }
    });
    assert!(!rw.has_errors(), "{:?}", rw.diagnostics);
    let text = apply(src.as_bytes(), &rw.patches).unwrap();
    let (after, _) = holes(&text, &d);
    assert_eq!(after.len(), n);
    for h in &after {
        let (z, r) = target(h.index);
        assert!(
            resolution::within_half_unit(h.z, z, 3),
            "hole {}: Z {} for {z}",
            h.index,
            h.z
        );
        assert!(
            resolution::within_half_unit(h.r, r, 3),
            "hole {}: R {} for {r}",
            h.index,
            h.r
        );
    }
}

/// A plunge after a G91 repeat drills where the last repeat left the tool: a sum of
/// rounded increments, within half a unit of the target but not the target written
/// absolutely. It is accepted (found by the property test, seed 123456).
#[test]
fn a_plunge_after_g91_repeats_is_where_the_rounded_increments_end() {
    let src = "G21 G17 G90 G80\nG0 X0. Y0. Z10.\nG91 G81 X-32.5 R-8. Z-4. K3\nG1 Z-1. F50.\nG80 G90 G0 Z10.\nM30\n";
    round_trip(src, "fanuc");
}

/// Counts the blocks an observer that reads no tokens is shown without them.
#[derive(Default)]
struct Tokenless(usize);

impl crate::interp::Observer for Tokenless {
    const TOKENS: bool = false;
    fn block(&mut self, v: &BlockView<'_>) {
        self.0 += usize::from(tokenless(v));
    }
}

/// A random block for [`the_rewriter_reads_blocks_without_tokens_as_it_reads_them_with`]:
/// mostly cycle series and explicit holes, written with every spacing, case, comment and
/// block number the token-less reading has to get right.
fn random_block(next: &mut impl FnMut() -> u64, d: &Dialect) -> String {
    const WORDS: [&[&str]; 14] = [
        &["G99", "G81", "X1.", "Y2.", "Z-5.", "R2.", "F100."],
        &["G98", "G83", "X-3.5", "Y.5", "Z-8.", "R1.", "Q2."],
        &["X5."],
        &["X5.", "Y6."],
        &["Y-2.5"],
        &["X+7.25", "Y007.5"],
        &["X10.", "REPEAT2"],
        &["G80"],
        &["G0", "X10.", "Y10."],
        &["G0", "Z2."],
        &["G1", "Z-5.", "F100."],
        &["G0", "Z5."],
        &["G91"],
        &["G90"],
    ];
    // Sinumerik drills by calls, and has no G-code canned cycles.
    const CALLS: [&[&str]; 2] = [&["MCALL", "CYCLE81(50,0,2,-5,)"], &["MCALL"]];
    let mut pick = |n: usize| (next() % n as u64) as usize;
    let mut k = pick(WORDS.len());
    let calls = d.repeat_word.is_none();
    while calls
        && WORDS[k]
            .iter()
            .any(|w| w.starts_with("G8") || w.starts_with("G9"))
    {
        k = pick(WORDS.len());
    }
    let chosen = match k {
        0 | 1 if calls => CALLS[k],
        _ => WORDS[k],
    };
    let repeat = d.repeat_word.map_or('K', char::from);
    let mut words: Vec<String> = chosen
        .iter()
        .map(|w| w.replace("REPEAT", &repeat.to_string()))
        .collect();
    if pick(4) == 0 {
        words.insert(0, format!("N{}", 10 * (1 + pick(99))));
    }
    if pick(5) == 0 {
        words = words.into_iter().map(|w| w.to_ascii_lowercase()).collect();
    } else if pick(8) == 0 {
        words[0] = words[0].to_ascii_lowercase();
    }
    let seps = ["", " ", "  ", "\t", " \t"];
    let mut line = String::new();
    if pick(8) == 0 {
        line.push_str(seps[1 + pick(seps.len() - 1)]);
    }
    if pick(16) == 0 {
        line.push('/');
    }
    for (i, w) in words.iter().enumerate() {
        if i > 0 {
            // Mostly one way within a block, sometimes mixed.
            line.push_str(if pick(6) == 0 {
                seps[pick(seps.len())]
            } else {
                " "
            });
        }
        if d.lex.paren_comments && pick(12) == 0 {
            line.push_str("(c)");
        }
        line.push_str(w);
    }
    match pick(60) {
        0..=11 if !d.lex.paren_comments => line.push_str(";note"),
        0..=5 => line.push_str(" (end)"),
        6..=11 => line.push_str("(end)"),
        12..=17 => line.push_str(" ; note"),
        18..=23 => line.push(' '),
        24 => line.push_str("(open"),
        _ => {}
    }
    line
}

/// The rewriter reads the usual block (lexed without its tokens for an observer that
/// reads none) from its words and bytes: the same insertion point, spacing, letter case,
/// block end and line end as from its tokens. On random programs in every word-address
/// dialect (spaces, tabs, packed words, comments, lowercase, block numbers, block
/// delete, LF, CR-LF and CR, with and without a final line end), the rewrite lexed
/// both ways makes the same patches, diagnostics and counts.
#[test]
fn the_rewriter_reads_blocks_without_tokens_as_it_reads_them_with() {
    let dialects: Vec<Dialect> = ["fanuc", "linuxcnc", "haas", "sinumerik"]
        .iter()
        .map(|n| dialect(n))
        .collect();
    let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15);
    let (mut tokenless_blocks, mut patched) = (0, 0);
    for case in 0..3000 {
        let d = &dialects[case % dialects.len()];
        let nl = ["\n", "\r\n", "\r"][(next() % 3) as usize];
        let units = if d.repeat_word.is_none() {
            "G71"
        } else {
            "G21"
        };
        let mut src = format!("{units} G17 G90 G0 X0. Y0. Z50.{nl}");
        for _ in 0..(1 + next() % 14) {
            src.push_str(&random_block(&mut next, d));
            src.push_str(nl);
        }
        if next().is_multiple_of(4) {
            src.truncate(src.len() - nl.len());
        }
        let bytes = src.as_bytes();
        let target = |h: &DrillPoint| Target::moved(h, shift(h));
        let (mut without, mut with) = (Vec::<Patch>::new(), Vec::<Patch>::new());
        let a = rewrite_lexed::<false>(bytes, d, target, &mut without);
        let b = rewrite_lexed::<true>(bytes, d, target, &mut with);
        assert_eq!(without, with, "{} {src:?}", d.name);
        assert_eq!(
            format!("{:?}", (&a.diagnostics, a.holes, a.milling, a.units_source)),
            format!("{:?}", (&b.diagnostics, b.holes, b.milling, b.units_source)),
            "{} {src:?}",
            d.name
        );
        let mut count = Tokenless::default();
        crate::interp::run(bytes, d, &mut count);
        tokenless_blocks += count.0;
        patched += usize::from(!with.is_empty());
    }
    // The comparison is worth something only if many blocks were read without tokens
    // and many rewrites patched.
    assert!(tokenless_blocks > 5000, "{tokenless_blocks}");
    assert!(patched > 1000, "{patched}");
}
