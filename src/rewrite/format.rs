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
    let sign_at = out.len();
    let start = sign_at;
    let digits = push_fixed(out, value.abs(), decimals);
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
        out.insert(sign_at, '-');
    } else if style.plus {
        out.insert(sign_at, '+');
    }
    match digits {
        // The written digits over 10^decimals: both exact in an f64, so the division is
        // the correctly rounded value the parser would return.
        Some(n) => {
            let v = n as f64 / POW10[decimals];
            if negative {
                -v
            } else {
                v
            }
        }
        None => value_of(&out[sign_at..]),
    }
}

/// The value a formatted number reads back as.
pub(crate) fn value_of(text: &str) -> f64 {
    text.parse().unwrap_or(f64::NAN)
}

/// Powers of ten that the fixed-point path scales by (exact in an f64).
const POW10: [f64; 10] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9];
const POW10_INT: [u64; 10] = [
    1,
    10,
    100,
    1_000,
    10_000,
    100_000,
    1_000_000,
    10_000_000,
    100_000_000,
    1_000_000_000,
];

/// The digits of `v` (not negative) rounded to `decimals` places as an integer (`v` ×
/// 10^decimals), where the integer path is sure to round as the standard formatter does
/// (see [`push_fixed`]); `None` near a tie, for large values and for NaN.
fn fixed_digits(v: f64, decimals: usize) -> Option<u64> {
    let scale = *POW10.get(decimals)?;
    let scaled = v * scale;
    if scaled.is_nan() || scaled >= 1e9 {
        return None;
    }
    let floor = scaled.floor();
    let frac = scaled - floor;
    if (frac - 0.5).abs() <= 1e-6 {
        return None;
    }
    Some(if frac > 0.5 { floor + 1.0 } else { floor } as u64)
}

/// `value` rounded to `decimals` places as the standard formatter rounds it, read back:
/// `format!("{value:.decimals$}").parse()`, without the text where the integer path is
/// sure (the sign kept, so -0.0001 at 3 places is -0.0 as the text `-0.000` reads).
pub(crate) fn rounded(value: f64, decimals: usize) -> f64 {
    match fixed_digits(value.abs(), decimals) {
        Some(n) => {
            let v = n as f64 / POW10[decimals];
            if value.is_sign_negative() {
                -v
            } else {
                v
            }
        }
        None => format!("{value:.decimals$}").parse().unwrap_or(f64::NAN),
    }
}

/// Appends `v` (not negative) with `decimals` digits after the point, byte for byte what
/// `format!("{:.*}", decimals, v)` writes: that formatter rounds the exact binary value,
/// half to even. The fast path scales into an integer; the product is within 2e-7 of the
/// exact scaled value below 1e9, so it rounds the same way except within that distance of
/// a tie, where the standard formatter decides. Returns the written digits as an integer
/// when the fast path wrote them.
pub(crate) fn push_fixed(out: &mut String, v: f64, decimals: usize) -> Option<u64> {
    let Some(n) = fixed_digits(v, decimals) else {
        use std::fmt::Write as _;
        let _ = write!(out, "{v:.decimals$}");
        return None;
    };
    let (mut int, mut fr) = (n / POW10_INT[decimals], n % POW10_INT[decimals]);
    // At most 9 integer digits, a point and 9 decimals.
    let mut buf = [0u8; 20];
    let mut i = buf.len();
    for _ in 0..decimals {
        i -= 1;
        buf[i] = b'0' + (fr % 10) as u8;
        fr /= 10;
    }
    if decimals > 0 {
        i -= 1;
        buf[i] = b'.';
    }
    loop {
        i -= 1;
        buf[i] = b'0' + (int % 10) as u8;
        int /= 10;
        if int == 0 {
            break;
        }
    }
    out.extend(buf[i..].iter().map(|&b| b as char));
    Some(n)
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
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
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
                    let parsed = value_of(&want);
                    assert!(
                        back.to_bits() == parsed.to_bits() || (back.is_nan() && parsed.is_nan()),
                        "{v:e} {st:?} {min}: {back} vs {parsed}"
                    );
                }
            }
        }
    }

    #[test]
    fn rounded_is_the_standard_formatter_read_back() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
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
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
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
