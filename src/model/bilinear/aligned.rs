//! The closed form's start of a patch that is a rectangle along the plane's axes (the
//! usual four corners of a grid): `u` from the point's first coordinate alone and `v`
//! from its second, two divisions that do not wait for each other. In the general form
//! ([`Inverse::start`]) `u` is computed from `v`, so its division waits for `v`'s: on a
//! grid that chain was most of the time of locating a hole.
//!
//! Why the values are the general form's, bit for bit. The patch is aligned when `e1`,
//! `f0`, `g0` and `g1` are zeros (of either sign), the quadratic is linear and `e0·e0` and
//! `e × f` are finite and not zero ([`is_aligned`]). For `h = p - q00`, with `t0 = h0·e0`
//! and `t1 = h1·e0`, [`start`] gives `u = t0 / (e0·e0)` and `v = t1 / (e × f)` only when
//! `h0`, `t0` and `t1` are not zero and `u`, `v` and `h1 - v·f1` are finite (so `h` is
//! finite). Then, in the general form:
//! - `k1 = e×f + (h0·g1 - h1·g0)`: both products are zeros (finite times a zero), so is
//!   their difference, and a non-zero number plus a zero is that number: `k1 = e×f`.
//! - `k0 = h0·e1 - h1·e0`: a zero minus `t1`, which is not zero, is exactly `-t1`; so
//!   `v = -k0 / k1 = t1 / (e×f)`, the same division.
//! - `a = e + v·g`: `v` is finite, so `v·g0` and `v·g1` are zeros; `a0 = e0` (not zero)
//!   and `a1` is a zero.
//! - `r = h - v·f`: `v·f0` is a zero and `h0` is not, so `r0 = h0`; `r1 = h1 - v·f1` is
//!   finite (checked), so `r1·a1` is a zero.
//! - `u = (r0·a0 + r1·a1) / (a0·a0 + a1·a1)`: the numerator is `t0` (not zero) plus a
//!   zero, `t0`; the denominator `e0·e0` (not zero) plus `+0`, `e0·e0`; the same division.
//!
//! Where a condition fails (a hole exactly on a corner's line, a zero or an overflow that
//! could give a zero's sign or a NaN its way through), the general form is taken.

use super::Inverse;

/// Whether the patch of `inv` is a rectangle along the plane's axes, as [`start`] needs.
pub(super) fn is_aligned(inv: &Inverse) -> bool {
    let e00 = inv.e[0] * inv.e[0];
    inv.e[1] == 0.0
        && inv.f[0] == 0.0
        && inv.g[0] == 0.0
        && inv.g[1] == 0.0
        && inv.linear
        && e00 != 0.0
        && e00.is_finite()
        && inv.exf != 0.0
        && inv.exf.is_finite()
}

/// The start of the inversion of an aligned patch (`inv.aligned`) for `h = p - q00`, bit
/// for bit [`Inverse::start`]'s; `None` where that is not shown (see the module).
#[inline(always)]
pub(super) fn start(inv: &Inverse, h: [f64; 2]) -> Option<[f64; 2]> {
    let e0 = inv.e[0];
    let t0 = h[0] * e0;
    let t1 = h[1] * e0;
    let u = t0 / (e0 * e0);
    let v = t1 / inv.exf;
    let given = (h[0] != 0.0)
        & (t0 != 0.0)
        & (t1 != 0.0)
        & u.is_finite()
        & v.is_finite()
        & (h[1] - v * inv.f[1]).is_finite();
    given.then_some([u, v])
}

#[cfg(test)]
mod tests {
    use super::super::{Patch, Vec3};
    use super::*;

    /// A small deterministic generator (xorshift), so a failure repeats.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }

        fn unit(&mut self) -> f64 {
            (self.next() >> 11) as f64 / (1u64 << 53) as f64
        }

        /// A coordinate: mostly ordinary, sometimes a corner's own, a zero of either
        /// sign, a huge or tiny one, or not finite.
        fn coord(&mut self, corner: f64, span: f64) -> f64 {
            match self.next() % 16 {
                0 => corner,
                1 => 0.0,
                2 => -0.0,
                3 => corner + span,
                4 => f64::from_bits(self.next()),
                5 => 1e300 * (self.unit() - 0.5),
                6 => 1e-300 * (self.unit() - 0.5),
                7 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY][(self.next() % 3) as usize],
                // On a grid: whole multiples of a pitch.
                8 | 9 => corner + (self.next() % 2000) as f64 * span / 1000.0,
                _ => corner + span * (3.0 * self.unit() - 1.0),
            }
        }
    }

    fn bits(v: [f64; 2]) -> [u64; 2] {
        v.map(f64::to_bits)
    }

    #[test]
    fn the_aligned_start_is_the_closed_forms_bit_for_bit() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut given, mut taken) = (0, 0);
        for case in 0..4000 {
            // Rectangles along the axes at every scale and either orientation, some far
            // from the origin (the corners' differences round).
            let scale = 10f64.powi((rng.next() % 12) as i32 - 4);
            let x0 = scale * (rng.unit() - 0.5) * [1.0, 1e3, 1e9][case % 3];
            let y0 = scale * (rng.unit() - 0.5) * [1.0, 1e3, 1e9][(case / 3) % 3];
            let w = scale
                * (0.01 + rng.unit())
                * if rng.next().is_multiple_of(4) {
                    -1.0
                } else {
                    1.0
                };
            let t = scale
                * (0.01 + rng.unit())
                * if rng.next().is_multiple_of(4) {
                    -1.0
                } else {
                    1.0
                };
            let q = [[x0, y0], [x0 + w, y0], [x0 + w, y0 + t], [x0, y0 + t]];
            let patch = Patch::new([0, 1, 2, 3], q);
            if !patch.inv.aligned {
                continue;
            }
            for _ in 0..50 {
                let p = [rng.coord(x0, w), rng.coord(y0, t)];
                let h = [p[0] - q[0][0], p[1] - q[0][1]];
                let general = patch.inv.start(h);
                taken += 1;
                if let Some(s) = start(&patch.inv, h) {
                    given += 1;
                    assert_eq!(bits(s), bits(general), "{q:?} at {p:?}");
                    // And the whole inversion: the same start, the same steps.
                    let mut plain = patch;
                    plain.inv.aligned = false;
                    assert_eq!(
                        bits(patch.invert(p)),
                        bits(plain.invert(p)),
                        "{q:?} at {p:?}"
                    );
                }
            }
        }
        // Most points are given the aligned start.
        assert!(given * 2 > taken, "{given} of {taken}");
    }

    #[test]
    fn only_a_rectangle_along_the_axes_is_aligned() {
        let aligned = |q: [[f64; 2]; 4]| Patch::new([0, 1, 2, 3], q).inv.aligned;
        assert!(aligned([
            [5.0, 5.0],
            [5000.0, 5.0],
            [5000.0, 5000.0],
            [5.0, 5000.0]
        ]));
        // Turned a little, sheared, or a trapezoid: not aligned.
        assert!(!aligned([[0.0, 0.0], [10.0, 0.1], [10.1, 5.1], [0.1, 5.0]]));
        assert!(!aligned([[0.0, 0.0], [10.0, 0.0], [11.0, 5.0], [1.0, 5.0]]));
        assert!(!aligned([[0.0, 0.0], [10.0, 0.0], [9.0, 5.0], [1.0, 5.0]]));
        // The grid's surface locates its holes as before.
        let corners: Vec<super::super::Corner> =
            [(5.0, 5.0), (5000.0, 5.0), (5000.0, 5000.0), (5.0, 5000.0)]
                .iter()
                .map(|&(x, y)| super::super::Corner {
                    nominal: Vec3::new(x, y, 0.0),
                    error: Vec3::new(0.3, -0.2, 0.4),
                })
                .collect();
        let s = super::super::BilinearSurface::new(&corners).unwrap();
        let sp = s
            .eval(
                Vec3::new(2500.0, 1000.0, 0.0),
                super::super::Outside::Refuse,
            )
            .unwrap();
        assert!((sp.ds - Vec3::new(0.3, -0.2, 0.4)).norm() < 1e-12);
    }
}
