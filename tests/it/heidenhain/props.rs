//! Property tests: generated programs in mm and inch through the rewrite and the whole
//! job, and mutated samples (what the `klartext` fuzz target does, seeded).

use super::*;

// ---------------------------------------------------------------------------------------
// Property tests: generated programs in mm and inch, every way of calling a cycle.

#[derive(Clone, Debug)]
enum Step {
    /// `L X Y` (absolute or incremental, each axis optional) with M99 or not.
    Move {
        x: Option<i32>,
        y: Option<i32>,
        inc: bool,
        m99: bool,
    },
    /// `CYCL CALL` at the current position.
    Call,
    /// A new cycle definition with this surface.
    Def(i32),
    /// `L Z+..` (a retract).
    Retract,
}

fn step() -> impl Strategy<Value = Step> {
    prop_oneof![
        6 => (proptest::option::of(-500i32..5000), proptest::option::of(-500i32..2000), any::<bool>(), any::<bool>())
            .prop_map(|(x, y, inc, m99)| Step::Move { x, y, inc, m99 }),
        2 => Just(Step::Call),
        1 => (-50i32..50).prop_map(Step::Def),
        1 => Just(Step::Retract),
    ]
}

fn render(steps: &[Step], inch: bool, m89: bool) -> String {
    let mut s = format!("0 BEGIN PGM P {}\n", if inch { "INCH" } else { "MM" });
    let def = |n: usize, surface: i32| -> String {
        format!("{n} CYCL DEF 200 DRILLING ~\n  Q200=+2 ;SET-UP CLEARANCE ~\n  Q201=-5.5 ;DEPTH ~\n  Q206=+150 ;FEED ~\n  Q203={:+.1} ;SURFACE COORDINATE ~\n  Q204=+10 ;2ND SET-UP CLEARANCE\n", surface as f64 / 10.0)
    };
    s.push_str(&def(1, 0));
    s.push_str(&format!(
        "2 L X+0 Y+0 R0 FMAX{}\n",
        if m89 { " M89" } else { "" }
    ));
    for (i, st) in steps.iter().enumerate() {
        let n = i + 3;
        match st {
            Step::Move { x, y, inc, m99 } => {
                let mut b = format!("{n} L");
                let p = if *inc { "I" } else { "" };
                if let Some(x) = x {
                    b.push_str(&format!(" {p}X{:+.2}", *x as f64 / 10.0));
                }
                if let Some(y) = y {
                    b.push_str(&format!(" {p}Y{:+.2}", *y as f64 / 10.0));
                }
                if x.is_none() && y.is_none() {
                    b.push_str(" Z+20");
                }
                b.push_str(" FMAX");
                if *m99 {
                    b.push_str(" M99");
                }
                s.push_str(&b);
                s.push('\n');
            }
            Step::Call => s.push_str(&format!("{n} CYCL CALL\n")),
            Step::Def(z) => s.push_str(&def(n, *z)),
            Step::Retract => s.push_str(&format!("{n} L Z+50 FMAX\n")),
        }
    }
    s.push_str(&format!("{} END PGM P MM\n", steps.len() + 3));
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn generated_programs_read_back_at_the_moved_holes(
        steps in proptest::collection::vec(step(), 1..24),
        inch in any::<bool>(),
        m89 in any::<bool>(),
    ) {
        let text = render(&steps, inch, m89);
        let src = text.as_bytes();
        let fe = Program::default();
        let (holes, diags) = fe.holes(src);
        prop_assert!(!diags.iter().any(|d| d.severity == Severity::Error), "{text}\n{diags:?}");
        let mut failures = synthetic_round_trip(Path::new("gen.h"), src);
        // Two holes from one positioning block that move differently are an honest
        // refusal (the synthetic shift depends on Z for cycles of different surfaces).
        failures.retain(|f| !f.contains("would move differently"));
        prop_assert!(failures.is_empty(), "{text}\n{}", failures.join("\n"));
        // Enough of the generated holes really move (the property is not vacuous).
        if holes.len() >= 4 {
            let moved = holes.iter().filter(|h| shift(h).iter().any(|d| !within(*d, 0.0, h.units))).count();
            prop_assert!(moved * 5 >= holes.len() * 4, "{moved} of {}", holes.len());
        }
    }

    #[test]
    fn any_bytes_lex_losslessly_and_interpret_without_panicking(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let (toks, _) = lex::lex(&bytes);
        let glued: Vec<u8> = toks.iter().flat_map(|t| t.bytes(&bytes).to_vec()).collect();
        prop_assert_eq!(glued, bytes.clone());
        let _ = heidenhain::holes(&bytes, &Tables::new());
        let _ = heidenhain::table_holes(&bytes);
    }
}

// ---------------------------------------------------------------------------------------
// Mutated samples through the whole job (what the `klartext` fuzz target does, seeded):
// never a panic, never an output that fails its own read-back.

fn seeds() -> &'static Vec<(PathBuf, Vec<u8>)> {
    static S: std::sync::OnceLock<Vec<(PathBuf, Vec<u8>)>> = std::sync::OnceLock::new();
    S.get_or_init(|| {
        ok_programs()
            .into_iter()
            .filter(|p| !p.to_string_lossy().contains("launch-container"))
            .map(|p| {
                let b = fs::read(&p).unwrap();
                (p, b)
            })
            .collect()
    })
}

#[derive(Clone, Debug)]
enum Mutation {
    /// Replace the n-th number by this value.
    Number(usize, i32),
    /// Delete line n.
    Delete(usize),
    /// Duplicate line n.
    Duplicate(usize),
    /// Swap lines n and n+1.
    Swap(usize),
}

fn mutate(src: &[u8], muts: &[Mutation]) -> Vec<u8> {
    let mut text = String::from_utf8_lossy(src).to_string();
    for m in muts {
        match m {
            Mutation::Number(n, v) => {
                let spans: Vec<(usize, usize)> = {
                    let b = text.as_bytes();
                    let mut out = Vec::new();
                    let mut i = 0;
                    while i < b.len() {
                        if matches!(b[i], b'+' | b'-')
                            && b.get(i + 1).is_some_and(u8::is_ascii_digit)
                        {
                            let s = i;
                            i += 1;
                            while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
                                i += 1;
                            }
                            out.push((s, i));
                        } else {
                            i += 1;
                        }
                    }
                    out
                };
                if let Some(&(s, e)) = spans.get(n % spans.len().max(1)) {
                    text.replace_range(s..e, &format!("{:+.3}", *v as f64 / 100.0));
                }
            }
            Mutation::Delete(n) | Mutation::Duplicate(n) | Mutation::Swap(n) => {
                let mut lines: Vec<String> =
                    text.split_inclusive('\n').map(str::to_string).collect();
                if lines.len() < 2 {
                    continue;
                }
                let k = n % (lines.len() - 1);
                match m {
                    Mutation::Delete(_) => {
                        lines.remove(k);
                    }
                    Mutation::Duplicate(_) => {
                        let l = lines[k].clone();
                        lines.insert(k, l);
                    }
                    _ => lines.swap(k, k + 1),
                }
                text = lines.concat();
            }
        }
    }
    text.into_bytes()
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), -700000i32..700000).prop_map(|(n, v)| Mutation::Number(n, v)),
        1 => any::<usize>().prop_map(Mutation::Delete),
        1 => any::<usize>().prop_map(Mutation::Duplicate),
        1 => any::<usize>().prop_map(Mutation::Swap),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn mutated_programs_are_corrected_or_refused_never_written_wrong(
        seed in any::<usize>(),
        muts in proptest::collection::vec(mutation(), 1..4),
    ) {
        let (side, models) = extrapolating_launch_container();
        let (path, src) = &seeds()[seed % seeds().len()];
        let data = mutate(src, &muts);
        let d = heidenhain::dialect();
        let fe = front(path, &data);
        match correct_with(&data, &d, fe.as_ref(), side, models, true) {
            Ok(c) => {
                let (holes, diags) = fe.holes(&c.output);
                prop_assert!(!diags.iter().any(|g| g.severity == Severity::Error));
                prop_assert_eq!(holes.len(), c.holes.len());
            }
            Err(holecomp::correct::Refusal::Unverified(m)) => {
                prop_assert!(false, "{}: {m}\n{}", path.display(), String::from_utf8_lossy(&data));
            }
            Err(_) => {}
        }
    }
}

/// The block numbers of a Klartext text, in order (lines starting with a digit).
fn block_numbers(text: &str) -> Vec<u64> {
    text.lines()
        .filter(|l| l.starts_with(|c: char| c.is_ascii_digit()))
        .filter_map(|l| l.split_whitespace().next()?.parse().ok())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Through the whole job: a corrected generated program numbers its blocks 0, 1, 2, ...
    /// (copies of CYCL DEF and the stamp block included), correcting it again is refused
    /// naming the stamp's line, and `--force` replaces the stamp (one stamp, the numbers
    /// still in sequence).
    #[test]
    fn corrected_programs_number_their_blocks_in_sequence_and_are_stamped_once(
        steps in proptest::collection::vec(step(), 1..24),
        inch in any::<bool>(),
        m89 in any::<bool>(),
    ) {
        let text = render(&steps, inch, m89);
        let src = text.as_bytes();
        let (side, models) = extrapolating_launch_container();
        let d = heidenhain::dialect();
        let fe = Program::default();
        let c = match correct_with(src, &d, &fe, side, models, false) {
            Ok(c) => c,
            Err(holecomp::correct::Refusal::Program(diags))
                if diags.iter().any(|g| g.message.contains("would move differently")) =>
            {
                return Ok(());
            }
            // Generated inch programs reach 13 m: far outside the measured part.
            Err(holecomp::correct::Refusal::Limit { .. }) => return Ok(()),
            Err(e) => return Err(TestCaseError::fail(format!("{text}\n{e}"))),
        };
        if c.holes.is_empty() {
            prop_assert_eq!(&c.output, &src.to_vec());
            return Ok(());
        }
        let out = String::from_utf8(c.output.clone()).unwrap();
        let n = block_numbers(&out);
        prop_assert_eq!(&n, &(0..n.len() as u64).collect::<Vec<_>>(), "{}", out);
        let line = holecomp::correct::find_stamp(&c.output);
        prop_assert!(line.is_some());
        match correct_with(&c.output, &d, &fe, side, models, false) {
            Err(holecomp::correct::Refusal::Stamped(l)) => prop_assert_eq!(Some(l), line),
            Err(e) => prop_assert!(false, "refused for another reason: {e}"),
            Ok(_) => prop_assert!(false, "a stamped output was corrected again"),
        }
        match correct_with(&c.output, &d, &fe, side, models, true) {
            Ok(again) => {
                let again = String::from_utf8(again.output).unwrap();
                prop_assert_eq!(again.matches("program-sha256=").count(), 1, "{}", again);
                let n = block_numbers(&again);
                prop_assert_eq!(&n, &(0..n.len() as u64).collect::<Vec<_>>(), "{}", again);
            }
            Err(holecomp::correct::Refusal::Program(diags))
                if diags.iter().any(|g| g.message.contains("would move differently")) => {}
            Err(e) => prop_assert!(false, "--force refused: {e}"),
        }
    }
}

/// What the `klartext` fuzz target checks, on one input, as both a program and a table.
fn fuzz_case(data: &[u8]) -> Result<(), String> {
    let (toks, _) = lex::lex(data);
    let glued: Vec<u8> = toks.iter().flat_map(|t| t.bytes(data).to_vec()).collect();
    if glued != data {
        return Err("the lexer lost bytes".into());
    }
    let (side, models) = extrapolating_launch_container();
    let d = heidenhain::dialect();
    let fronts: [Box<dyn FrontEnd>; 2] = [
        Box::new(Program::default()),
        Box::new(PointTable::default()),
    ];
    for fe in &fronts {
        match correct_with(data, &d, fe.as_ref(), side, models, true) {
            Ok(c) => {
                let (holes, diags) = fe.holes(&c.output);
                if diags.iter().any(|g| g.severity == Severity::Error)
                    || holes.len() != c.holes.len()
                {
                    return Err("the output does not re-parse to its holes".into());
                }
            }
            Err(holecomp::correct::Refusal::Unverified(m)) => return Err(m),
            Err(_) => {}
        }
    }
    Ok(())
}

/// Inputs the `klartext` fuzz target found (`tests/data/heidenhain/fuzz/`), each a
/// regression test: `table-crlf-overflow.pnt` is a CR-LF point table whose mutated row
/// 7 ends before its Z column, which made the column width underflow (a panic, found
/// in the first minute of the first run).
#[test]
fn fuzz_findings_are_corrected_or_refused_without_a_panic() {
    let dir = root().join("tests/data/heidenhain/fuzz");
    let mut n = 0;
    for e in fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        let data = fs::read(&p).unwrap();
        fuzz_case(&data).unwrap_or_else(|m| panic!("{}: {m}", p.display()));
        n += 1;
    }
    assert!(n >= 1);
    // The short row is refused with its line, not listed.
    let data = fs::read(dir.join("table-crlf-overflow.pnt")).unwrap();
    let (_, diags) = heidenhain::table_holes(&data);
    assert!(diags.iter().any(|g| g.severity == Severity::Error));
}
