//! Writes a corrected number in the style of the number it replaces.

use crate::syntax::Number;

/// How a number was written, to write its replacement the same way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Style {
    /// Digits after the point in the source.
    pub frac_digits: usize,
    /// The source wrote a `+` sign.
    pub plus: bool,
    /// The source wrote no digit before the point (`.5`, `-.5`).
    pub bare_point: bool,
    /// Width of a zero-padded integer part (`007.5` → 3), 0 when not padded.
    pub pad: usize,
}

impl Style {
    /// The style of `n`, whose text is in `src`.
    pub fn of(n: &Number, src: &[u8]) -> Style {
        let text = &src[n.range()];
        let first_digit = text.iter().position(|b| b.is_ascii_digit() || *b == b'.');
        let padded = n.int_digits() > 1 && first_digit.is_some_and(|i| text[i] == b'0');
        Style {
            frac_digits: n.frac_digits(),
            plus: n.sign() == Some(b'+'),
            bare_point: n.int_digits() == 0,
            pad: if padded { n.int_digits() } else { 0 },
        }
    }
}

/// Formats `value` in `style` with at least `min_decimals` digits after the point.
/// The result always has a decimal point, so `100.` never turns into `100`, which
/// Fanuc-style controls would read as least increments.
pub fn format_number(value: f64, style: Style, min_decimals: usize) -> String {
    let mut out = String::new();
    push_number(&mut out, value, style, min_decimals);
    out
}

/// [`format_number`] appended to `out`; returns the value the text reads back as
/// ([`value_of`] of it), computed without parsing the text again.
pub(crate) fn push_number(out: &mut String, value: f64, style: Style, min_decimals: usize) -> f64 {
    let decimals = style.frac_digits.max(min_decimals);
    let mut buf = [0u8; TEXT_MAX];
    match number_text(&mut buf, value, style, decimals) {
        Some((from, v)) => {
            push_ascii(out, &buf[from..]);
            v
        }
        None => push_number_slow(out, value, style, decimals),
    }
}

/// [`push_number`] appended to bytes: the rewriter's patch arena, whose text is checked
/// as UTF-8 once for a batch of patches instead of once a number.
pub(crate) fn push_number_bytes(
    out: &mut Vec<u8>,
    value: f64,
    style: Style,
    min_decimals: usize,
) -> f64 {
    let decimals = style.frac_digits.max(min_decimals);
    let mut buf = [0u8; TEXT_MAX];
    match number_text(&mut buf, value, style, decimals) {
        Some((from, v)) => {
            out.extend_from_slice(&buf[from..]);
            v
        }
        None => {
            let mut text = String::new();
            let v = push_number_slow(&mut text, value, style, decimals);
            out.extend_from_slice(text.as_bytes());
            v
        }
    }
}

/// The integer path of [`push_number`]: the text of `value` in `style` with `decimals`
/// digits at the end of `buf` (from the returned offset) and the value it reads back as.
/// `None` where the standard formatter's path is taken ([`push_number_slow`]).
#[inline]
fn number_text(
    buf: &mut [u8; TEXT_MAX],
    value: f64,
    style: Style,
    decimals: usize,
) -> Option<(usize, f64)> {
    let n = fixed_digits(value, decimals)?;
    let negative = value < 0.0 && n != 0;
    let sign = if negative {
        Some(b'-')
    } else if style.plus {
        Some(b'+')
    } else {
        None
    };
    let from = write_back(buf, n, decimals, sign, style)?;
    let v = match exact_value(n, decimals) {
        Some(v) if negative => -v,
        Some(v) => v,
        None => std::str::from_utf8(&buf[from..]).map_or(f64::NAN, value_of),
    };
    Some((from, v))
}

/// The text [`Layout::write`] writes for `n` / 10^`decimals` with `sign` and `style`'s
/// padding and bare point, and always a point, written from the end of `buf` back (the
/// last decimal first, so no length is needed before writing: no digit count); returns
/// where it starts. `None` (some bytes written) when it would not fit `buf`.
#[inline]
fn write_back(
    buf: &mut [u8; TEXT_MAX],
    n: u64,
    decimals: usize,
    sign: Option<u8>,
    style: Style,
) -> Option<usize> {
    // At most 20 digits of `n` beyond the decimals, the point and the sign.
    if decimals + style.pad.max(20) + 2 > TEXT_MAX {
        return None;
    }
    let mut at = TEXT_MAX;
    let mut x = n;
    let mut left = decimals;
    while left >= 2 {
        let r = (x % 100) as usize * 2;
        x /= 100;
        at -= 2;
        buf[at..at + 2].copy_from_slice(&PAIRS[r..r + 2]);
        left -= 2;
    }
    if left == 1 {
        at -= 1;
        buf[at] = b'0' + (x % 10) as u8;
        x /= 10;
    }
    at -= 1;
    buf[at] = b'.';
    let point = at;
    // The integer part: no digit only for a bare point before decimals (`.5`).
    if x > 0 || !(style.bare_point && decimals > 0) {
        while x >= 100 {
            let r = (x % 100) as usize * 2;
            x /= 100;
            at -= 2;
            buf[at..at + 2].copy_from_slice(&PAIRS[r..r + 2]);
        }
        if x >= 10 {
            at -= 2;
            let r = x as usize * 2;
            buf[at..at + 2].copy_from_slice(&PAIRS[r..r + 2]);
        } else {
            at -= 1;
            buf[at] = b'0' + x as u8;
        }
    }
    while point - at < style.pad {
        at -= 1;
        buf[at] = b'0';
    }
    if let Some(s) = sign {
        at -= 1;
        buf[at] = s;
    }
    Some(at)
}

/// [`push_number`] through the standard formatter's text, edited into the style: for
/// what [`fixed_digits`] does not cover (NaN, infinities, values whose digits do not fit
/// a `u64`) and for styles wider than [`TEXT_MAX`].
fn push_number_slow(out: &mut String, value: f64, style: Style, decimals: usize) -> f64 {
    use std::fmt::Write as _;
    let start = out.len();
    let _ = write!(out, "{:.decimals$}", value.abs());
    let negative = value < 0.0
        && out.as_bytes()[start..]
            .iter()
            .any(|b| (b'1'..=b'9').contains(b));
    if style.bare_point && out[start..].starts_with("0.") {
        out.remove(start);
    }
    if style.pad > 0 {
        let int_len = out[start..].find('.').unwrap_or(out.len() - start);
        if int_len < style.pad {
            for _ in int_len..style.pad {
                out.insert(start, '0');
            }
        }
    }
    if !out[start..].contains('.') {
        out.push('.');
    }
    if negative {
        out.insert(start, '-');
    } else if style.plus {
        out.insert(start, '+');
    }
    value_of(&out[start..])
}

/// The value a formatted number reads back as.
pub(crate) fn value_of(text: &str) -> f64 {
    text.parse().unwrap_or(f64::NAN)
}

/// Powers of ten, exact in an f64 (10^22 is the last that is).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Powers of ten in a `u64` (10^19 is the last that fits): the decimals the integer path
/// writes.
const POW10_INT: [u64; 20] = {
    let mut p = [1u64; 20];
    let mut i = 1;
    while i < 20 {
        p[i] = p[i - 1] * 10;
        i += 1;
    }
    p
};

/// `00` to `99`, two ASCII digits each.
const PAIRS: [u8; 200] = {
    let mut t = [0u8; 200];
    let mut i = 0;
    while i < 100 {
        t[2 * i] = b'0' + (i / 10) as u8;
        t[2 * i + 1] = b'0' + (i % 10) as u8;
        i += 1;
    }
    t
};

/// |`v`| × 10^`decimals` rounded to a whole number exactly as the standard formatter
/// rounds it: `format!("{:.*}", decimals, v.abs())` without the point, as an integer.
/// That formatter rounds the exact binary value, half to even, and so does this, in
/// integers: |`v`| is m × 2^e (m < 2^53), so the scaled value is m × 10^decimals (below
/// 2^117, exact in a `u128`) shifted by e, and the bits shifted out decide the rounding
/// against exactly one half. No tolerance and no fallback: the result is the formatter's
/// for every f64. `None` for NaN and infinities, more than 19 decimals and results from
/// 2^64 up.
pub(crate) fn fixed_digits(v: f64, decimals: usize) -> Option<u64> {
    let p10 = *POW10_INT.get(decimals)?;
    let bits = v.to_bits() & !(1 << 63);
    let biased = (bits >> 52) as i32;
    if biased == 0x7ff {
        return None;
    }
    let fraction = bits & ((1 << 52) - 1);
    // A subnormal has no implicit leading bit and the exponent of the smallest normal.
    let (m, e) = if biased == 0 {
        (fraction, -1074)
    } else {
        (fraction | 1 << 52, biased - 1075)
    };
    let p = u128::from(m) * u128::from(p10);
    if e >= 0 {
        // A whole number (m ≥ 2^52): the digits are p × 2^e, fitting a u64 only for
        // small e.
        if e > 11 {
            return None;
        }
        return u64::try_from(p << e).ok();
    }
    let s = e.unsigned_abs();
    // p < 2^117 ≤ 2^(s-1): less than half a unit, so it rounds to zero.
    if s >= 118 {
        return Some(0);
    }
    let q = p >> s;
    let rest = p & ((1u128 << s) - 1);
    let half = 1u128 << (s - 1);
    let up = rest > half || (rest == half && q & 1 == 1);
    u64::try_from(q + u128::from(up)).ok()
}

/// The value of the text of `n` / 10^`decimals` as the parser reads it: the quotient of
/// two numbers exact in an f64 is the correctly rounded value. `None` when `n` is not
/// exact in an f64 (from 2^53 up).
fn exact_value(n: u64, decimals: usize) -> Option<f64> {
    (n <= 1 << 53).then(|| n as f64 / POW10[decimals])
}

/// The longest text the integer path writes in place; longer (zero-padded) styles take
/// the standard formatter's path.
pub(crate) const TEXT_MAX: usize = 64;

/// How a fixed-point number is laid out around its digits.
#[derive(Clone, Copy)]
pub(crate) struct Layout {
    /// A sign written first.
    pub(crate) sign: Option<u8>,
    /// The integer part zero-padded to this many digits.
    pub(crate) pad: usize,
    /// No integer digit when the integer part is 0 and there are decimals (`.5`).
    pub(crate) bare_point: bool,
    /// A point also without decimals (`12.`, as the rewriter writes), else only before
    /// decimals (`12`, as `format!` writes).
    pub(crate) point: bool,
}

impl Layout {
    /// Plain `format!("{:.*}")` digits: no sign, no padding.
    pub(crate) const PLAIN: Layout = Layout {
        sign: None,
        pad: 0,
        bare_point: false,
        point: false,
    };

    /// Writes `n` / 10^`decimals` from the start of `dst`; returns its length, or `None`
    /// (nothing written) when `dst` is too short. The lengths come from the digit count
    /// and the integer part from writing the decimals: no division by a power of ten
    /// that is not a constant.
    pub(crate) fn write(self, dst: &mut [u8], n: u64, decimals: usize) -> Option<usize> {
        let total = digit_count(n);
        let int_zero = n == 0 || total <= decimals;
        let int_len = if self.bare_point && int_zero && decimals > 0 {
            0
        } else {
            total.saturating_sub(decimals).max(1)
        };
        let sign_len = usize::from(self.sign.is_some());
        let int_width = int_len.max(self.pad);
        let point = self.point || decimals > 0;
        let len = sign_len + int_width + usize::from(point) + decimals;
        let dst = dst.get_mut(..len)?;
        if let Some(s) = self.sign {
            dst[0] = s;
        }
        // A loop, not `fill`: usually nothing to pad, and no call for it.
        for b in &mut dst[sign_len..sign_len + int_width - int_len] {
            *b = b'0';
        }
        let int_end = sign_len + int_width;
        if point {
            dst[int_end] = b'.';
        }
        let int = put_digits(&mut dst[len - decimals..], n);
        put_digits(&mut dst[int_end - int_len..int_end], int);
        Some(len)
    }
}

/// Writes the last `dst.len()` decimal digits of `x` into `dst` (zero-padded), two at a
/// time; returns the digits before them (`x` / 10^`dst.len()`).
pub(crate) fn put_digits(dst: &mut [u8], mut x: u64) -> u64 {
    let mut end = dst.len();
    while end >= 2 {
        let r = (x % 100) as usize * 2;
        x /= 100;
        dst[end - 2..end].copy_from_slice(&PAIRS[r..r + 2]);
        end -= 2;
    }
    if end == 1 {
        dst[0] = b'0' + (x % 10) as u8;
        x /= 10;
    }
    x
}

/// Appends ASCII `bytes` to `out`.
pub(crate) fn push_ascii(out: &mut String, bytes: &[u8]) {
    // ASCII is UTF-8 as it stands: one check of the few bytes and one copy, not a push
    // (and its encoding) per byte.
    match std::str::from_utf8(bytes) {
        Ok(text) => out.push_str(text),
        Err(_) => out.extend(bytes.iter().map(|&b| char::from(b))),
    }
}

/// `value` rounded to `decimals` places as the standard formatter rounds it, read back:
/// `format!("{value:.decimals$}").parse()`, without the text where the integer path
/// covers it (the sign kept, so -0.0001 at 3 places is -0.0 as the text `-0.000` reads).
pub(crate) fn rounded(value: f64, decimals: usize) -> f64 {
    match fixed_digits(value, decimals).and_then(|n| exact_value(n, decimals)) {
        Some(v) if value.is_sign_negative() => -v,
        Some(v) => v,
        None => format!("{value:.decimals$}").parse().unwrap_or(f64::NAN),
    }
}

/// Appends |`v`| with `decimals` digits after the point, byte for byte what
/// `format!("{:.*}", decimals, v.abs())` writes (rounding the exact binary value, half to
/// even: [`fixed_digits`]); through the standard formatter where the digits do not fit a
/// `u64`. Returns the written digits as an integer when the integer path wrote them.
pub(crate) fn push_fixed(out: &mut String, v: f64, decimals: usize) -> Option<u64> {
    if let Some(n) = fixed_digits(v, decimals) {
        let mut buf = [0u8; TEXT_MAX];
        if let Some(len) = Layout::PLAIN.write(&mut buf, n, decimals) {
            push_ascii(out, &buf[..len]);
            return Some(n);
        }
    }
    use std::fmt::Write as _;
    let _ = write!(out, "{:.decimals$}", v.abs());
    None
}

/// `v` with `decimals` digits after the point and never a negative zero (`-0.000` is
/// `0.000`), written from the start of `dst`: the reports' figure
/// ([`crate::report::push_fixed`]) as bytes. Returns its length; `None` (nothing
/// written) where the integer path does not cover `v` or `dst` is too short.
pub(crate) fn write_fixed(dst: &mut [u8], v: f64, decimals: usize) -> Option<usize> {
    let n = fixed_digits(v, decimals)?;
    // [`Layout::write`] for a sign alone, with fewer branches (the listing's figures),
    // and no division by a power of ten that is not a constant: the lengths come from
    // the digit count, the integer part from writing the decimals.
    let sign = usize::from(v < 0.0 && n != 0);
    let int_len = digit_count(n).saturating_sub(decimals).max(1);
    let int_end = sign + int_len;
    let len = int_end + usize::from(decimals > 0) + decimals;
    let dst = dst.get_mut(..len)?;
    if sign == 1 {
        dst[0] = b'-';
    }
    let int = if decimals > 0 {
        dst[int_end] = b'.';
        put_digits(&mut dst[int_end + 1..], n)
    } else {
        n
    };
    put_digits(&mut dst[sign..int_end], int);
    Some(len)
}

/// The number of decimal digits of `x` (1 for 0).
pub(crate) fn digit_count(x: u64) -> usize {
    match x {
        0..=9 => 1,
        10..=99 => 2,
        100..=999 => 3,
        1_000..=9_999 => 4,
        10_000..=99_999 => 5,
        100_000..=999_999 => 6,
        1_000_000..=9_999_999 => 7,
        10_000_000..=99_999_999 => 8,
        _ => x.ilog10() as usize + 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn style(s: &str) -> Style {
        let n = crate::syntax::number_at(s.as_bytes(), 0, s.len(), false).unwrap();
        Style::of(&n, s.as_bytes())
    }

    #[test]
    fn keeps_the_source_style() {
        assert_eq!(format_number(100.1234, style("100."), 3), "100.123");
        assert_eq!(format_number(-0.5004, style("-.5"), 3), "-.500");
        assert_eq!(format_number(2.25, style("+2"), 3), "+2.250");
        assert_eq!(format_number(7.5, style("007.5"), 3), "007.500");
        assert_eq!(format_number(1.25, style("1.2500"), 4), "1.2500");
        assert_eq!(format_number(1.234567, style("1.2"), 4), "1.2346");
    }

    #[test]
    fn never_writes_negative_zero() {
        assert_eq!(format_number(-0.0001, style("1."), 3), "0.000");
        assert_eq!(format_number(-0.0001, style("-.5"), 3), ".000");
    }

    #[test]
    fn round_trips_within_half_a_unit() {
        for i in 0..2000 {
            let v = (i as f64 - 1000.0) * 1.2345678;
            let t = format_number(v, Style::default(), 3);
            assert!((value_of(&t) - v).abs() <= 0.0005 + 1e-12, "{v} -> {t}");
        }
    }

    /// The formatter as it was before the fixed-point path: `format!` rounding, then the
    /// style. The fast path must write the same bytes and read back the same value.
    fn reference(value: f64, style: Style, min_decimals: usize) -> String {
        let decimals = style.frac_digits.max(min_decimals);
        let mut body = format!("{:.*}", decimals, value.abs());
        let negative = value < 0.0 && body.bytes().any(|b| b.is_ascii_digit() && b != b'0');
        if style.bare_point && body.starts_with("0.") {
            body.remove(0);
        }
        if style.pad > 0 {
            let int_len = body.find('.').unwrap_or(body.len());
            if int_len < style.pad {
                body.insert_str(0, &"0".repeat(style.pad - int_len));
            }
        }
        if !body.contains('.') {
            body.push('.');
        }
        if negative {
            format!("-{body}")
        } else if style.plus {
            format!("+{body}")
        } else {
            body
        }
    }

    #[test]
    fn the_fixed_point_path_writes_what_the_standard_formatter_writes() {
        let styles = [
            "1.",
            "-.5",
            "+2",
            "007.5",
            "1.2500",
            "1.2",
            "0",
            "12.123456789",
        ];
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            1.5,
            2.5,
            -2.5,
            0.0005,
            0.0015,
            0.0025,
            1.0005,
            2.675,
            1.005,
            -0.0004999,
            0.00049999999,
            999_999.999_5,
            1e9,
            1e12,
            -1e12,
            123_456_789.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            4.35,
            0.145,
        ];
        // Ties of every kind at 3 and 4 decimals, and values just either side of them.
        for i in 0..20_000 {
            let t = (i as f64 - 10_000.0) * 0.0005 + 0.000_05 * (i % 3) as f64;
            values.extend([t, t + 1e-12, t - 1e-12, t * 1.000_000_1, t * 7.31]);
        }
        let mut next = crate::testing::xorshift(0x9E37_79B9_7F4A_7C15);
        for _ in 0..20_000 {
            let x = next();
            values.push((x % 2_000_000_000) as f64 / 1000.0 - 1_000_000.0 + (x % 7) as f64 * 1e-7);
        }
        for st in styles {
            let st = style(st);
            for &v in &values {
                for min in [0, 3, 4, 6] {
                    let want = reference(v, st, min);
                    let mut got = String::from("X");
                    let back = push_number(&mut got, v, st, min);
                    assert_eq!(&got[1..], want, "{v:e} {st:?} {min}");
                    // The bytes the rewriter's arena takes are the same, read back the same.
                    let mut bytes = b"X".to_vec();
                    let back_bytes = push_number_bytes(&mut bytes, v, st, min);
                    assert_eq!(&bytes[1..], want.as_bytes(), "{v:e} {st:?} {min}");
                    assert!(
                        back_bytes.to_bits() == back.to_bits()
                            || (back.is_nan() && back_bytes.is_nan()),
                        "{v:e} {st:?} {min}"
                    );
                    let parsed = value_of(&want);
                    assert!(
                        back.to_bits() == parsed.to_bits() || (back.is_nan() && parsed.is_nan()),
                        "{v:e} {st:?} {min}: {back} vs {parsed}"
                    );
                }
            }
        }
    }

    /// The values of the exhaustive-by-sampling test: random bit patterns (every
    /// exponent: subnormals, huge values, NaN, infinities), decimal ties `(k + 0.5) /
    /// 10^d` as the nearest f64 and their neighbours a few ulps either side, exact
    /// binary ties (`k / 2^t`, which are ties at 3 or 4 decimals when `t` ≤ 4 or 5),
    /// drilling coordinates on fine grids, each also negated.
    fn sample_values(count: usize, seed: u64) -> Vec<f64> {
        let mut next = crate::testing::xorshift(seed);
        let mut values = vec![0.0, f64::MIN_POSITIVE, 5e-324, f64::MAX, 2f64.powi(53)];
        values.extend([2f64.powi(64), 2f64.powi(64) - 2048.0, 1.8446744073709552e19]);
        while values.len() < count {
            let r = next();
            let v = match r % 6 {
                0 => f64::from_bits(next()),
                1 | 2 => {
                    let d = (r >> 8) % 8;
                    let k = (next() % 2_000_000_000) as f64;
                    let tie = (k + 0.5) / 10f64.powi(d as i32);
                    let ulps = (next() % 7) as i64 - 3;
                    let bits = tie.to_bits() as i64 + ulps;
                    f64::from_bits(bits as u64)
                }
                3 => {
                    let t = (r >> 8) % 12;
                    (next() % 100_000_000) as f64 / 2f64.powi(t as i32)
                }
                4 => {
                    let v = (next() % 4_000_000) as f64 * 0.0005 - 1000.0;
                    match (r >> 8) % 3 {
                        0 => v,
                        1 => v.next_up(),
                        _ => v.next_down(),
                    }
                }
                _ => {
                    let e = (r >> 8) % 80;
                    let m = (next() % 1_000_000_007) as f64;
                    m * 10f64.powi(e as i32 - 40)
                }
            };
            values.push(v);
            values.push(-v);
        }
        values
    }

    /// `format!("{:.*}")`'s digits without the point, as an integer, where they fit.
    fn reference_digits(v: f64, d: usize) -> Option<u64> {
        let t = format!("{:.*}", d, v.abs());
        t.bytes().filter(|b| *b != b'.').try_fold(0u64, |n, b| {
            b.is_ascii_digit()
                .then_some(())
                .and(n.checked_mul(10)?.checked_add(u64::from(b - b'0')))
        })
    }

    /// Every path of the integer formatter against the standard formatter, on about
    /// three million (value, decimals) pairs: the digits, the plain text, the reports'
    /// figure without negative zero, the value read back, and the rewriter's styles.
    #[test]
    fn the_integer_path_is_the_standard_formatter_for_sampled_f64s() {
        let styles = ["1.", "-.5", "+2", "007.5", "1.2500"].map(style);
        let values = sample_values(400_000, 0x2545_F491_4F6C_DD1D);
        let mut covered = 0usize;
        for (i, &v) in values.iter().enumerate() {
            for d in [(i % 23), 3, 4] {
                let want = format!("{:.*}", d, v.abs());
                let digits = fixed_digits(v, d);
                if let Some(n) = digits {
                    covered += 1;
                    assert_eq!(Some(n), reference_digits(v, d), "{v:e} at {d}");
                }
                let mut got = String::from("X");
                assert_eq!(push_fixed(&mut got, v, d), digits, "{v:e} at {d}");
                assert_eq!(&got[1..], want, "{v:e} at {d}");
                let signed = format!("{v:.d$}");
                let want_signed = if signed.bytes().any(|b| (b'1'..=b'9').contains(&b)) {
                    signed
                } else {
                    want.clone()
                };
                assert_eq!(crate::report::fixed(v, d), want_signed, "{v:e} at {d}");
                let back: f64 = format!("{v:.d$}").parse().unwrap_or(f64::NAN);
                let r = rounded(v, d);
                assert!(
                    r.to_bits() == back.to_bits() || (r.is_nan() && back.is_nan()),
                    "{v:e} at {d}: {r:e} vs {back:e}"
                );
            }
            let st = styles[i % styles.len()];
            let min = [0, 3, 4][i % 3];
            let mut got = String::from("X");
            let back = push_number(&mut got, v, st, min);
            let want = reference(v, st, min);
            assert_eq!(&got[1..], want, "{v:e} {st:?} {min}");
            let parsed = value_of(&want);
            assert!(
                back.to_bits() == parsed.to_bits() || (back.is_nan() && parsed.is_nan()),
                "{v:e} {st:?} {min}: {back} vs {parsed}"
            );
        }
        // The integer path, not the fallback, decides nearly everything sampled.
        assert!(
            covered > values.len() * 2,
            "{covered} of {}",
            values.len() * 3
        );
    }

    /// Every exact binary tie at 0 to 4 decimals up to 1000 (`k / 2^t`, half a unit
    /// exactly), and its neighbours: half to even, as the standard formatter rounds.
    #[test]
    fn exact_ties_round_half_to_even() {
        for d in 0..=4usize {
            // (2j + 1) / (2 × 10^d) is exact in binary only as an odd multiple of
            // 2^-(d + 1) (5^d divides 2j + 1): walk the multiples of 2^-(d + 1).
            let step = 0.5f64.powi(d as i32 + 1);
            let mut v = 0.0f64;
            while v < 1000.0 {
                for w in [v, v.next_up(), v.next_down().max(0.0)] {
                    let mut got = String::new();
                    push_fixed(&mut got, w, d);
                    assert_eq!(got, format!("{w:.d$}"), "{w:e} at {d}");
                }
                v += step;
            }
        }
        assert_eq!(fixed_digits(0.125, 2), Some(12));
        assert_eq!(fixed_digits(0.375, 2), Some(38));
        assert_eq!(fixed_digits(2.5, 0), Some(2));
        assert_eq!(fixed_digits(0.0625, 3), Some(62));
        assert_eq!(fixed_digits(1.0005, 3), Some(1000));
    }

    #[test]
    fn rounded_is_the_standard_formatter_read_back() {
        let mut next = crate::testing::xorshift(0x2545_F491_4F6C_DD1D);
        let mut values = vec![
            0.0,
            -0.0,
            -0.0001,
            0.0005,
            -0.0005,
            2.675,
            f64::NAN,
            1e12,
            -3.5,
        ];
        for i in 0..40_000 {
            let x = next();
            let t = (i as f64 - 20_000.0) * 0.0005;
            values.extend([t, (x % 4_000_000_000) as f64 / 1e6 - 2000.0]);
        }
        for v in values {
            for d in [0, 3, 4, 6, 7, 9, 12] {
                let want: f64 = format!("{v:.d$}").parse().unwrap_or(f64::NAN);
                let got = rounded(v, d);
                assert!(
                    got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                    "{v:e} at {d}: {got:e} vs {want:e}"
                );
            }
        }
    }
}
