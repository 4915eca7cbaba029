use super::*;

#[test]
fn numbers_parse_exactly_like_the_standard_parser() {
    // Deterministic pseudo-random decimals of every length and style.
    let mut next = crate::testing::xorshift(0x9e37_79b9_7f4a_7c15u64);
    for _ in 0..20000 {
        let r = next();
        let int_len = (r % 9) as usize;
        let frac_len = ((r >> 8) % 9) as usize;
        let mut s = String::new();
        if r & (1 << 20) != 0 {
            s.push('-');
        }
        for k in 0..int_len {
            s.push((b'0' + ((r >> (24 + k * 3)) % 10) as u8) as char);
        }
        s.push('.');
        let f = next();
        for k in 0..frac_len {
            s.push((b'0' + ((f >> (k * 4)) % 10) as u8) as char);
        }
        if int_len + frac_len == 0 {
            continue;
        }
        let n = number_at(s.as_bytes(), 0, s.len(), false).unwrap();
        let expected: f64 = s.parse().unwrap();
        assert_eq!(n.value.to_bits(), expected.to_bits(), "{s}");
    }
    for s in [
        "12345678901234567890.5",
        "0.0000000000000000001",
        "-.5",
        "5.",
        "007",
    ] {
        let n = number_at(s.as_bytes(), 0, s.len(), false).unwrap();
        assert_eq!(n.value, s.parse::<f64>().unwrap(), "{s}");
    }
}

#[test]
fn tokens_cover_the_input_and_print_it_back() {
    let src = b"%\r\nO1 (a;b)\nN10 G0X +0. 12 34Y 7 ; c\r/2 G81 X-.5 R.1 Z#1 [1+2]\n\xe9 \x00";
    let t = parse(src, &LexOptions::default());
    assert_eq!(t.print(src), src.to_vec());
    let mut at = 0;
    for tok in &t.tokens {
        assert_eq!(tok.start as usize, at);
        at = tok.end as usize;
    }
    assert_eq!(at, src.len());
    assert!(!t.diagnostics.is_empty());
}
