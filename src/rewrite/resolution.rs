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
        same_value((v * s).round() / s, v, min)
    })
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
    let gap = (target - in_force).abs();
    // Writing moves a value by at most half a unit: farther is never the same, and
    // equal values always are (the common cases, without formatting a number).
    if gap.is_nan() || gap > half_unit(decimals) + noise(decimals) {
        return false;
    }
    if gap == 0.0 {
        return true;
    }
    match decimals_of(in_force, decimals) {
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
