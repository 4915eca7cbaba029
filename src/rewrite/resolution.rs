//! The one rule for "the same position" at the controller's resolution.
//!
//! A control reads a coordinate to its least increment (0.001 mm, 0.0001 inch, or what a
//! dialect sets): writing a target means rounding it to that resolution. So a hole is
//! *unchanged* when the target, written as the rewriter would write it, is the value
//! already in force as the program wrote it; and a corrected program is right when every
//! value in force is within half a unit of its target. The rewriter, the read-back
//! verifier, the reports' "corrected" count and the tests all decide with these
//! functions, so no two of them can disagree by a hair.

/// One unit of a resolution of `decimals` digits after the point (0.001 for 3).
pub(crate) fn unit(decimals: usize) -> f64 {
    // `powi` of a negative exponent is 1 / 10^d with 10^d exact, that is the correctly
    // rounded 10^-d, which the literals are: a table, as every check of every hole asks.
    const UNIT: [f64; 10] = [1.0, 1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9];
    match UNIT.get(decimals) {
        Some(u) => *u,
        None => 10f64.powi(-(decimals as i32)),
    }
}

/// 10^d, exact for d up to 22.
fn pow10(d: usize) -> f64 {
    const POW: [f64; 10] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
    match POW.get(d) {
        Some(p) => *p,
        None => 10f64.powi(d as i32),
    }
}

/// Half a unit: the largest error that rounding to the resolution makes.
pub(crate) fn half_unit(decimals: usize) -> f64 {
    0.5 * unit(decimals)
}

/// Floating-point noise allowed between two values that are the same decimal text
/// (one read from the program, one recomputed, e.g. a G91 sum): 1e-7 of a unit, 1e-10 mm,
/// a hundred times the rounding step of an f64 at 10 m and ten times below the hair of
/// the million-hole grid.
fn noise(decimals: usize) -> f64 {
    1e-7 * unit(decimals)
}

/// `value` as a program writes it with `decimals` digits after the point (the exact
/// rounding the rewriter's number formatter makes).
pub(crate) fn written(value: f64, decimals: usize) -> f64 {
    super::format::rounded(value, decimals)
}

/// The fewest digits after the point (at least `min`, at most `min + 3`) that write `v`,
/// or `None` when `v` is no such decimal (a value converted between mm and inch).
pub(crate) fn decimals_of(v: f64, min: usize) -> Option<usize> {
    // Whether `v` is a d-digit decimal needs no exact rounding (no tie matters), so it is
    // computed, not formatted: this runs for every inherited word of every hole.
    (min..=min + 3).find(|&d| {
        let s = pow10(d);
        same_value(round(v * s) / s, v, min)
    })
}

/// `x.round()` (half away from zero), by integer truncation where that is exact (`x - x
/// as i64` is exact below 2^52) instead of a call into the maths library. Only the sign
/// of a zero result may differ (`+0.0` for `-0.3`), which no caller can tell apart: both
/// are compared by their difference.
fn round(x: f64) -> f64 {
    const EXACT: f64 = 4_503_599_627_370_496.0; // 2^52
    if x.abs() < EXACT {
        let i = x as i64;
        let frac = x - i as f64;
        (i + i64::from(frac >= 0.5) - i64::from(frac <= -0.5)) as f64
    } else {
        x.round()
    }
}

/// [`decimals_of`] remembered for the values asked (the modal R and Z and the inherited
/// X/Y of a cycle series are asked about at every hole, and a new Y now and then): the
/// same function of the same bits, so the same answer. Direct-mapped by a hash of the
/// bits, so a lookup is one comparison and the few values in use rarely evict each
/// other (four slots in turn lost the modal R and Z at every other hole of the grid).
pub(crate) struct DecimalsMemo {
    /// (value's bits, min, answer); `min` is `usize::MAX` in an empty slot.
    slots: [std::cell::Cell<(u64, usize, Option<usize>)>; DecimalsMemo::SLOTS],
}

impl DecimalsMemo {
    const SLOTS: usize = 64;

    /// An empty memo.
    pub(crate) fn new() -> DecimalsMemo {
        DecimalsMemo {
            slots: std::array::from_fn(|_| std::cell::Cell::new((0, usize::MAX, None))),
        }
    }

    /// The slot of `(bits, min)`: the top bits of a multiplicative hash, so values a unit
    /// apart land apart.
    #[inline]
    fn slot(&self, bits: u64, min: usize) -> &std::cell::Cell<(u64, usize, Option<usize>)> {
        let key = (bits ^ min as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        &self.slots[(key >> 58) as usize % Self::SLOTS]
    }

    /// `decimals_of(v, min)`.
    #[inline]
    pub(crate) fn of(&self, v: f64, min: usize) -> Option<usize> {
        let bits = v.to_bits();
        let slot = self.slot(bits, min);
        let (b, m, d) = slot.get();
        if b == bits && m == min {
            return d;
        }
        let d = decimals_of(v, min);
        slot.set((bits, min, d));
        d
    }

    /// Remembers `decimals_of(v, min)` for `v`, the value a number just written with
    /// `decimals` digits after the point reads back as (a word the rewriter inserts: the
    /// value in force it asks about at the next holes), where it is known without
    /// computing it: `Some(min)` when `decimals` is `min` (below 10) and the digits, as
    /// an integer `n`, are below 2^49. Why: the text's value is `n / 10^min` correctly
    /// rounded (the formatter's integer path divides the two exact numbers, the standard
    /// formatter's is parsed); times `10^min` that is `n` within `n·2^-52 < 1/8`, which
    /// [`round`] takes to `n`, and `n / 10^min` is `v` again, the same division: the
    /// first digit count [`decimals_of`] tries is `min`, and it writes `v`. (A G20/G21
    /// conversion or a finer style asks `decimals_of` as before.) A test holds it to
    /// `decimals_of`. Without it, every new Z, R or Y in force missed the memo once.
    #[inline]
    pub(crate) fn written(&self, v: f64, decimals: usize, min: usize) {
        const DIGITS_BELOW: f64 = (1u64 << 49) as f64;
        if decimals == min && min < 10 && v.abs() * pow10(min) < DIGITS_BELOW {
            self.slot(v.to_bits(), min)
                .set((v.to_bits(), min, Some(min)));
        }
    }
}

/// Two values that read the same (equal up to float noise at `decimals`).
pub(crate) fn same_value(a: f64, b: f64, decimals: usize) -> bool {
    (a - b).abs() <= noise(decimals)
}

/// The rewriter's "unchanged": `target`, written at the controller's resolution of
/// `decimals` digits (or at the finer resolution `in_force` was itself written with), is
/// the value `in_force`. Then no word needs to be written or changed. A value in force
/// that no text of up to `decimals + 3` digits writes (one converted by a G20/G21
/// switch) is compared with both rounded to `decimals + 3` digits.
pub(crate) fn same_as_written(target: f64, in_force: f64, decimals: usize) -> bool {
    same_as_written_by(target, in_force, decimals, decimals_of)
}

/// [`same_as_written`] with `decimals_of` computed by `digits` (the rewriter remembers
/// it for the few values in force it asks about again and again: [`DecimalsMemo`]).
/// Inlined: the rewriter asks it for every word of every hole.
#[inline(always)]
pub(crate) fn same_as_written_by(
    target: f64,
    in_force: f64,
    decimals: usize,
    digits: impl FnOnce(f64, usize) -> Option<usize>,
) -> bool {
    let gap = (target - in_force).abs();
    // Writing moves a value by at most half a unit: farther is never the same, and
    // equal values always are (the common cases, without formatting a number).
    if gap.is_nan() || gap > half_unit(decimals) + noise(decimals) {
        return false;
    }
    if gap == 0.0 {
        return true;
    }
    match digits(in_force, decimals) {
        // `in_force` is k / 10^d up to the noise: a target nearer to it than half a unit
        // of d digits, with a margin far above every rounding error of the scaled
        // values, is written as k there, that is as `in_force` (small values only, for
        // which the formatter rounds in integers and 10^d·in_force is exact).
        Some(d) if d < 10 && gap <= 0.499 * unit(d) && in_force.abs() * pow10(d) < 1e8 => true,
        Some(d) => same_value(written(target, d), in_force, decimals),
        None => {
            let d = decimals + 3;
            same_value(written(target, d), written(in_force, d), decimals)
        }
    }
}

/// The verifier's and the tests' check: `actual` (read back from a program) is within
/// half a unit of `target`, which is what writing `target` at `decimals` digits (or more)
/// guarantees. False when either is NaN.
pub fn within_half_unit(actual: f64, target: f64, decimals: usize) -> bool {
    (actual - target).abs() <= half_unit(decimals) + 2.0 * noise(decimals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unit_table_is_what_powi_computes() {
        for d in 0..14 {
            assert_eq!(unit(d).to_bits(), 10f64.powi(-(d as i32)).to_bits(), "{d}");
            assert_eq!(pow10(d).to_bits(), 10f64.powi(d as i32).to_bits(), "{d}");
        }
    }

    #[test]
    fn the_hair_that_refused_a_million_holes() {
        // 0.0000010 mm more than half a unit from the modal -4.48: it must be written.
        let target = -4.479499999003988;
        assert!(!same_as_written(target, -4.48, 3));
        assert_eq!(written(target, 3), -4.479);
        assert!(within_half_unit(-4.479, target, 3));
        assert!(!within_half_unit(-4.48, target, 3));
    }

    #[test]
    fn unchanged_means_the_same_text() {
        assert!(same_as_written(-4.5000004, -4.5, 3));
        assert!(same_as_written(10.0004, 10.0, 3));
        assert!(!same_as_written(10.0006, 10.0, 3));
        // A value in force written finer than the resolution is kept when the target
        // writes the same at that resolution, and only then.
        assert!(same_as_written(-4.4796, -4.4796, 3));
        assert!(!same_as_written(-4.4793, -4.4796, 3));
        // Recomputed sums carry float noise.
        assert!(same_as_written(0.1 + 0.2, 0.3, 3));
        // Values converted to inch are no short decimal.
        let x = 0.1 / 25.4;
        assert!(same_as_written(x, x, 4));
        assert!(same_as_written(x + 1e-9, x, 4));
        assert!(!same_as_written(x + 0.00006, x, 4));
        assert!(!same_as_written(f64::NAN, 0.3, 3));
    }

    /// The rule as it was written before its fast paths: [`decimals_of`] with the
    /// library's rounding, [`same_as_written`] formatting the target every time.
    fn same_as_written_reference(target: f64, in_force: f64, decimals: usize) -> bool {
        let gap = (target - in_force).abs();
        if gap.is_nan() || gap > half_unit(decimals) + noise(decimals) {
            return false;
        }
        let decimals_of = |v: f64, min: usize| {
            (min..=min + 3).find(|&d| {
                let s = pow10(d);
                same_value((v * s).round() / s, v, min)
            })
        };
        match decimals_of(in_force, decimals) {
            Some(d) => same_value(written(target, d), in_force, decimals),
            None => {
                let d = decimals + 3;
                same_value(written(target, d), written(in_force, d), decimals)
            }
        }
    }

    #[test]
    fn the_fast_paths_decide_as_the_reference_does() {
        // Values in force as programs write them (short decimals of every size and
        // sign, converted ones, large ones) against targets spread around them,
        // thickest near half a unit, where the fast path hands over to formatting.
        let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15);
        let mut near_half = 0;
        for i in 0..400_000u32 {
            let r = next();
            let decimals = [3usize, 4, 2, 0, 5][(r % 5) as usize];
            let mag = [1.0, 10.0, 1e3, 1e5, 1e7, 1e-3][((r >> 3) % 6) as usize];
            let k = ((next() >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0 * mag;
            let finer = ((r >> 8) % 5) as usize;
            let in_force = match (r >> 12) % 4 {
                0 => k / 25.4,
                _ => written(k, decimals + finer.min(3)),
            };
            let u = unit(decimals);
            let f = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let off = match (r >> 16) % 4 {
                0 => (f - 0.5) * 2.2 * u,
                1 => (0.5 + (f - 0.5) * 1e-5) * u,
                2 => (0.499 + (f - 0.5) * 1e-6) * unit(decimals + finer.min(3)),
                _ => (f - 0.5) * 1e-12 * u.max(in_force.abs()),
            };
            let target = in_force + if i % 2 == 0 { off } else { -off };
            near_half += usize::from((off.abs() / u - 0.5).abs() < 1e-4);
            assert_eq!(
                same_as_written(target, in_force, decimals),
                same_as_written_reference(target, in_force, decimals),
                "{target:e} {in_force:e} {decimals}"
            );
            for v in [in_force, target, k] {
                assert_eq!(
                    decimals_of(v, decimals),
                    (decimals..=decimals + 3).find(|&d| {
                        let s = pow10(d);
                        same_value((v * s).round() / s, v, decimals)
                    }),
                    "{v:e} {decimals}"
                );
            }
        }
        assert!(near_half > 10_000, "{near_half}");
    }

    #[test]
    fn the_memo_answers_as_decimals_of() {
        let memo = DecimalsMemo::new();
        let values = [
            2.418,
            -4.5,
            0.1 / 25.4,
            10.0004,
            2.418,
            0.0,
            -0.0,
            7.25,
            1e300,
        ];
        for round in 0..3 {
            for (i, &v) in values.iter().enumerate() {
                for min in [3, 4, 0] {
                    let v = if round == 2 { v + i as f64 } else { v };
                    assert_eq!(memo.of(v, min), decimals_of(v, min), "{v} {min}");
                }
            }
        }
        // Many values, so slots are shared and evicted: asked again, each still gets
        // its own answer.
        let mut next = crate::testing::xorshift(0x2545_f491_4f6c_dd1d);
        let many: Vec<f64> = (0..500)
            .map(|_| (next() % 2_000_000) as f64 / [1e3, 1e4, 3e3][(next() % 3) as usize])
            .collect();
        for _ in 0..3 {
            for &v in &many {
                for min in [3, 4] {
                    assert_eq!(memo.of(v, min), decimals_of(v, min), "{v} {min}");
                }
            }
        }
    }

    /// What [`DecimalsMemo::written`] remembers for a number written by the formatter is
    /// `decimals_of`'s answer: values of every size and sign (some past the bound, some
    /// ties), at the digit counts and styles the rewriter writes with.
    #[test]
    fn a_written_number_is_remembered_as_decimals_of_answers() {
        use crate::rewrite::format::{push_number, Style};
        let mut next = crate::testing::xorshift(0x51af_d7ed_558c_cd01);
        let mut remembered = 0;
        for i in 0..300_000u32 {
            let scale = 10f64.powi((next() % 17) as i32 - 6);
            let f = (next() >> 11) as f64 / (1u64 << 53) as f64;
            let v = match i % 5 {
                0 => (f - 0.5) * scale,
                // On a grid, near a tie, huge, or tiny.
                1 => (next() % 10_000_000) as f64 * 0.0005 - 2000.0,
                2 => ((next() % 2_000_000) as f64 + 0.5) / 1000.0,
                3 => (f - 0.5) * 1e13,
                _ => f64::from_bits(next()),
            };
            let min = [3, 4, 0, 1, 9, 3][(i % 6) as usize];
            let frac = [0, 3, 4, 2][((i / 6) % 4) as usize];
            let style = Style {
                frac_digits: frac,
                plus: i % 7 == 0,
                bare_point: i % 11 == 0,
                pad: if i % 13 == 0 { 3 } else { 0 },
            };
            let mut text = String::new();
            let w = push_number(&mut text, v, style, min);
            let memo = DecimalsMemo::new();
            memo.written(w, frac.max(min), min);
            let (b, m, d) = memo.slot(w.to_bits(), min).get();
            if b == w.to_bits() && m == min {
                remembered += 1;
                assert_eq!(d, decimals_of(w, min), "{v:e} -> {text} ({w:e}) at {min}");
            }
            assert_eq!(memo.of(w, min), decimals_of(w, min), "{v:e} {text} {min}");
        }
        assert!(remembered > 100_000, "{remembered}");
    }

    #[test]
    fn round_is_the_library_round() {
        for x in [
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            0.49999999999999994,
            -0.49999999999999994,
            1e15 + 0.5,
            4503599627370495.5,
            4503599627370496.0,
            9.1e18,
            -9.3e18,
            1e300,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.0,
            -0.0,
            2.4999999999999996,
            1234.5000000000002,
        ] {
            assert_eq!(round(x), x.round(), "{x:e}");
        }
        assert!(round(f64::NAN).is_nan());
        let mut s: u64 = 1;
        for _ in 0..200_000 {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let x = f64::from_bits(s >> 2) * if s & 1 == 0 { 1.0 } else { -1.0 };
            let y = ((s >> 11) as f64 - 4e15) / 7.0;
            for v in [x, y, y * 1e-6, y.trunc() + 0.5] {
                if v.is_finite() {
                    let (a, b) = (round(v), v.round());
                    assert!(a == b, "{v:e}: {a:e} vs {b:e}");
                }
            }
        }
    }

    #[test]
    fn unchanged_is_within_half_a_unit() {
        for i in 0..20_000 {
            let target = (i as f64 - 10_000.0) * 0.000_123_7 + 0.000_000_3;
            for in_force in [written(target, 3), written(target, 4), 0.0, 1.0] {
                if same_as_written(target, in_force, 3) {
                    assert!(within_half_unit(in_force, target, 3), "{target} {in_force}");
                }
            }
            assert!(within_half_unit(written(target, 3), target, 3));
        }
    }
}
