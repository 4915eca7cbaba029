//! Decimal numbers as written: the two-loop scanner of the usual number, the
//! byte-by-byte one for numbers with spaces inside (LinuxCNC), and the packed
//! [`Number`] the lexer hands to the interpreter.

use std::num::NonZeroU64;
use std::ops::Range;

/// A decimal number as it was written, and its value.
///
/// Three words: the value, the byte range, and how it was written packed into one
/// non-zero word (so `Option<Number>` needs no tag). The interpreter copies a number per
/// word of every block; written at once, the packed fields do not stall the loads that
/// follow (a field-by-field copy measured 24 % slower on the 1,000,000-hole program).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number {
    /// The value.
    pub value: f64,
    pub(super) start: u32,
    pub(super) end: u32,
    /// [`form`] bits: digit counts, sign, point, spaces.
    pub(super) form: NonZeroU64,
}

/// The bits of [`Number::form`].
mod form {
    /// Always set, so the word is never zero.
    pub(super) const PRESENT: u64 = 1;
    pub(super) const POINT: u64 = 1 << 1;
    pub(super) const SPACES: u64 = 1 << 2;
    pub(super) const PLUS: u64 = 1 << 3;
    pub(super) const MINUS: u64 = 1 << 4;
    /// Digits before the point, from this bit (8 bits; at most 60 digits are accepted).
    pub(super) const INT_SHIFT: u32 = 8;
    /// Digits after the point, from this bit.
    pub(super) const FRAC_SHIFT: u32 = 16;
}

impl Number {
    /// The byte range of the number's text (sign to last digit).
    pub fn range(&self) -> Range<usize> {
        self.start as usize..self.end as usize
    }

    /// `b'+'`, `b'-'` or none.
    pub fn sign(&self) -> Option<u8> {
        let f = self.form.get();
        if f & form::MINUS != 0 {
            Some(b'-')
        } else if f & form::PLUS != 0 {
            Some(b'+')
        } else {
            None
        }
    }

    /// Digits before the decimal point (0 for `.5`).
    pub fn int_digits(&self) -> usize {
        ((self.form.get() >> form::INT_SHIFT) & 0xff) as usize
    }

    /// A decimal point was written.
    pub fn has_point(&self) -> bool {
        self.form.get() & form::POINT != 0
    }

    /// Digits after the decimal point.
    pub fn frac_digits(&self) -> usize {
        ((self.form.get() >> form::FRAC_SHIFT) & 0xff) as usize
    }
}

pub(super) fn is_space(b: u8) -> bool {
    b == b' ' || b == b'\t'
}

/// Parses a number starting at `start` (a sign, digits, a point), allowing spaces inside
/// when `spaces_inside` is set. `end` bounds the search (the line end). Returns `None`
/// when there is no digit.
pub fn number_at(src: &[u8], start: usize, end: usize, spaces_inside: bool) -> Option<Number> {
    scan_number(src, start, end, spaces_inside, true)
}

/// Like [`number_at`]; with `parse` false the value is left at zero (the lexer only
/// needs where a number ends, and the interpreter parses it once).
#[inline]
pub(super) fn scan_number(
    src: &[u8],
    start: usize,
    end: usize,
    spaces_inside: bool,
    parse: bool,
) -> Option<Number> {
    // The usual number (`-12.345`, no space inside) by [`scan_plain`]; a space that more
    // of the number follows goes the general way.
    scan_plain(src, start, end, spaces_inside, parse).or_else(|| {
        if spaces_inside {
            scan_spaced_number(src, start, end, parse)
        } else {
            None
        }
    })
}

/// A number without spaces inside (`-12.345`, `.5`, `7.`) from `start`, before `end`:
/// its digit runs read by [`digit_run`]. `None` when there is no digit,
/// more than 60, or (with `spaces_inside`) spaces that more of the number follows: the
/// caller reads those byte by byte ([`scan_spaced_number`]). Always inlined: a call per
/// number costs more than its body in the lexer's fast paths.
#[inline(always)]
pub(super) fn scan_plain(
    src: &[u8],
    start: usize,
    end: usize,
    spaces_inside: bool,
    parse: bool,
) -> Option<Number> {
    let mut i = start;
    let mut sign = None;
    if i < end && (src[i] == b'+' || src[i] == b'-') {
        sign = Some(src[i]);
        i += 1;
    }
    // Exact while at most 15 digits were read, the only case in which it is used.
    let (int_end, mut mantissa) = digit_run(src, i, end, 0);
    let int_digits = int_end - i;
    i = int_end;
    let has_point = i < end && src[i] == b'.';
    let mut frac_digits = 0;
    if has_point {
        let (frac_end, m) = digit_run(src, i + 1, end, mantissa);
        frac_digits = frac_end - (i + 1);
        mantissa = m;
        i = frac_end;
    }
    if spaces_inside && i < end && is_space(src[i]) {
        let mut j = i + 1;
        while j < end && is_space(src[j]) {
            j += 1;
        }
        if j < end && (src[j].is_ascii_digit() || (src[j] == b'.' && !has_point)) {
            return None;
        }
    }
    let value = number_value(parse, int_digits, frac_digits, mantissa, &src[start..i])?;
    let bits = form_bits(sign, int_digits, frac_digits, has_point, false);
    number(value, start, i, bits)
}

/// The end of the run of ASCII digits from `i` (before `end`), and `m` with those digits
/// appended (`m * 10^k + digits`, wrapping: exact for up to 19 digits in all). Four
/// bytes at a time, each tested and added in turn (one bounds test per four, a branch
/// per digit that the processor predicts, so the next token's position does not wait
/// for the digits: 8-byte SWAR runs measured 8 % slower on the 1,000,000-hole program,
/// whose digit counts repeat); the last bytes one by one.
#[inline]
fn digit_run(src: &[u8], mut i: usize, end: usize, mut m: u64) -> (usize, u64) {
    let s = &src[..end.min(src.len())];
    let digit = |b: u8| {
        let d = u32::from(b).wrapping_sub(u32::from(b'0'));
        (d <= 9).then_some(u64::from(d))
    };
    while let Some(&[a, b, c, d]) = s.get(i..i + 4) {
        let Some(a) = digit(a) else { return (i, m) };
        m = m.wrapping_mul(10).wrapping_add(a);
        let Some(b) = digit(b) else {
            return (i + 1, m);
        };
        m = m.wrapping_mul(10).wrapping_add(b);
        let Some(c) = digit(c) else {
            return (i + 2, m);
        };
        m = m.wrapping_mul(10).wrapping_add(c);
        let Some(d) = digit(d) else {
            return (i + 3, m);
        };
        m = m.wrapping_mul(10).wrapping_add(d);
        i += 4;
    }
    while let Some(d) = s.get(i).and_then(|&b| digit(b)) {
        m = m.wrapping_mul(10).wrapping_add(d);
        i += 1;
    }
    (i, m)
}

/// The value of a number of `int_digits` + `frac_digits` digits whose digits read as
/// the integer `mantissa` (`text` is the number as written, for the long path); `None`
/// for no digits or more than 60. Without `parse`, 0 (only the form is wanted).
#[inline]
fn number_value(
    parse: bool,
    int_digits: usize,
    frac_digits: usize,
    mantissa: u64,
    text: &[u8],
) -> Option<f64> {
    let digits = int_digits + frac_digits;
    if digits == 0 || digits > 60 {
        return None;
    }
    Some(if !parse {
        0.0
    } else if digits <= 15 && frac_digits < POW10.len() {
        // Mantissa and power of ten are exact in an f64, so one division rounds
        // correctly (Clinger's fast path). The mantissa is below 10^15, so the signed
        // conversion (one instruction) gives the same value as the unsigned one.
        (mantissa as i64) as f64 / POW10[frac_digits]
    } else {
        long_value(text)?
    })
}

/// The value of a number of more than 15 digits: Rust's float syntax accepts `.5` and
/// `5.` as written (signs and spaces are dropped; the caller applies the sign).
#[cold]
#[inline(never)]
fn long_value(text: &[u8]) -> Option<f64> {
    let text: String = text
        .iter()
        .filter(|b| b.is_ascii_digit() || **b == b'.')
        .map(|&b| b as char)
        .collect();
    text.parse::<f64>().ok()
}

/// A number in which spaces stand (LinuxCNC `X- 1 2.5`): [`scan_number`] byte by byte.
fn scan_spaced_number(src: &[u8], start: usize, end: usize, parse: bool) -> Option<Number> {
    let spaces_inside = true;
    let mut i = start;
    let mut sign = None;
    let skip_spaces = |mut j: usize| {
        while j < end && (src[j] == b' ' || src[j] == b'\t') {
            j += 1;
        }
        j
    };
    if i < end && (src[i] == b'+' || src[i] == b'-') {
        sign = Some(src[i]);
        i += 1;
        if spaces_inside {
            i = skip_spaces(i);
        }
    }
    let (mut int_digits, mut frac_digits) = (0usize, 0usize);
    let mut has_point = false;
    let mut has_spaces = false;
    let mut mantissa: u64 = 0;
    let mut last = i;
    while i < end {
        let b = src[i];
        if b.is_ascii_digit() {
            if int_digits + frac_digits < 19 {
                mantissa = mantissa * 10 + u64::from(b - b'0');
            }
            if has_point {
                frac_digits += 1;
            } else {
                int_digits += 1;
            }
            i += 1;
            last = i;
        } else if b == b'.' && !has_point {
            has_point = true;
            i += 1;
            last = i;
        } else if spaces_inside && (b == b' ' || b == b'\t') {
            // Spaces count as inside the number only when more of it follows.
            let j = skip_spaces(i);
            if j < end && (src[j].is_ascii_digit() || (src[j] == b'.' && !has_point)) {
                has_spaces = true;
                i = j;
            } else {
                break;
            }
        } else {
            break;
        }
    }
    let value = number_value(parse, int_digits, frac_digits, mantissa, &src[start..last])?;
    let bits = form_bits(sign, int_digits, frac_digits, has_point, has_spaces);
    number(value, start, last, bits)
}

/// How a number was written, packed into [`Number::form`] bits.
fn form_bits(
    sign: Option<u8>,
    int_digits: usize,
    frac_digits: usize,
    has_point: bool,
    has_spaces: bool,
) -> u64 {
    // Both digit counts are at most 60 here, so each fits its 8 bits.
    form::PRESENT
        | (u64::from(has_point) * form::POINT)
        | (u64::from(has_spaces) * form::SPACES)
        | (u64::from(sign == Some(b'+')) * form::PLUS)
        | (u64::from(sign == Some(b'-')) * form::MINUS)
        | ((int_digits as u64) << form::INT_SHIFT)
        | ((frac_digits as u64) << form::FRAC_SHIFT)
}

/// A [`Number`] of `value` (without its sign) over `start..end`, written as `bits` say.
#[inline]
fn number(value: f64, start: usize, end: usize, bits: u64) -> Option<Number> {
    let value = if bits & form::MINUS != 0 {
        -value
    } else {
        value
    };
    Some(Number {
        value,
        start: start as u32,
        end: end as u32,
        form: NonZeroU64::new(bits)?,
    })
}

/// Powers of ten that are exact in an f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

#[cfg(test)]
mod tests {
    use super::*;

    /// Every number the usual way reads (a sign, digits, a point, digits: up to 24
    /// digits, so the long path is read too) has the value Rust's own correctly rounded
    /// `str::parse::<f64>` gives its text, to the bit, and the digit counts, sign and
    /// end as written.
    #[test]
    fn plain_numbers_read_as_str_parse_reads_them() {
        let mut next = crate::testing::xorshift(0x6a09_e667_f3bc_c909);
        let mut long = 0;
        for _ in 0..300_000 {
            let r = next();
            let digits = |n: u64, next: &mut dyn FnMut() -> u64| -> String {
                (0..n)
                    .map(|_| char::from(b'0' + (next() % 10) as u8))
                    .collect()
            };
            // Mostly short numbers as programs write them, some long ones.
            let (ni, nf) = if r.is_multiple_of(16) {
                (r >> 8 & 15, r >> 12 & 15)
            } else {
                (r >> 8 & 3, r >> 12 & 3)
            };
            let int = digits(ni, &mut next);
            let frac = digits(nf, &mut next);
            let point = nf > 0 || r >> 16 & 1 == 1;
            let sign = ["", "-", "+"][(r >> 20) as usize % 3];
            let text = format!("{sign}{int}{}{frac}", if point { "." } else { "" });
            let with_end = format!("{text} X");
            let src = with_end.as_bytes();
            let got = scan_plain(src, 0, src.len(), true, true);
            if int.is_empty() && frac.is_empty() {
                assert!(got.is_none(), "{text:?}: {got:?}");
                continue;
            }
            let n = got.unwrap_or_else(|| panic!("{text:?} read as no number"));
            let want: f64 = text.parse().unwrap();
            assert_eq!(n.value.to_bits(), want.to_bits(), "{text:?}");
            assert_eq!(n.range(), 0..text.len(), "{text:?}");
            assert_eq!((n.int_digits(), n.frac_digits()), (int.len(), frac.len()));
            assert_eq!(n.has_point(), point, "{text:?}");
            assert_eq!(n.sign(), sign.bytes().next(), "{text:?}");
            long += usize::from(int.len() + frac.len() > 15);
        }
        assert!(long > 5_000, "{long}");
    }

    /// The two-loop path and the byte-by-byte path read every number alike: the same
    /// end, value and form, on random runs of signs, digits, points, spaces and letters.
    #[test]
    fn the_fast_number_path_agrees_with_the_general_one() {
        let alphabet = b"0123456789..+- \tX";
        let mut next = crate::testing::xorshift(0x2545_f491_4f6c_dd1d);
        for _ in 0..200_000 {
            let state = next();
            let len = 1 + (state % 12) as usize;
            let text: Vec<u8> = (0..len)
                .map(|k| alphabet[((state >> (4 * k + 4)) % alphabet.len() as u64) as usize])
                .collect();
            for parse in [false, true] {
                let fast = scan_number(&text, 0, text.len(), true, parse);
                let general = scan_spaced_number(&text, 0, text.len(), parse);
                let same = match (fast, general) {
                    (Some(a), Some(b)) => {
                        a.range() == b.range()
                            && a.form == b.form
                            && (a.value == b.value || a.value.is_nan() && b.value.is_nan())
                    }
                    (a, b) => a.is_none() && b.is_none(),
                };
                assert!(
                    same,
                    "{:?}: {fast:?} vs {general:?}",
                    String::from_utf8_lossy(&text)
                );
            }
        }
    }
}
