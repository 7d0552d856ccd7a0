//! Fast parsing of decimal numbers in mocap text.
//!
//! Exp-map text is almost all `[-]D.DDDDDDD` (99.8 % of the Human3.6M fields): that shape is
//! recognised with one 8-byte load, and the position of the next field depends only on the
//! sign, so consecutive fields parse in parallel instead of one after another. Other numbers
//! read their digits eight at a time (SWAR: one load, a digit test, three multiplications).
//!
//! Results are exactly the standard library's (correctly rounded). With `m` the digits as an
//! integer and `k` the decimals, `m / 10^k` in `f64` (both exact) rounds once to `f64` and
//! once to `f32`; for `k ≤ 8` and values below `2^24` the `f64` error (`2^-53` relative) is
//! smaller than the distance from `m / 10^k` to any `f32` rounding midpoint it is not equal to
//! (at least `2^-24 / 10^k` relative), so the second rounding lands where a single one
//! would. Short mantissas `m < 2^24` with `k ≤ 10` divide in `f32` directly (both operands
//! exact, so IEEE division is the correct rounding). Anything else, including exponents,
//! goes to the standard library.

/// Powers of ten exact in `f32`.
const POW10_F32: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Powers of ten exact in `f64`.
const POW10: [f64; 9] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8];

/// `2^24 · 10^k`: below it, `m / 10^k < 2^24` and the `f64` route is exact (module docs).
const F64_ROUTE_LIMIT: [u64; 9] = {
    let mut t = [0u64; 9];
    let mut k = 0;
    while k < 9 {
        t[k] = (1u64 << 24) * 10u64.pow(k as u32);
        k += 1;
    }
    t
};

/// Parses a finite decimal number (`-12.5`, `.5`, `3`, `1e-3`), surrounding blanks allowed.
///
/// Returns `None` for anything that is not a finite number (including `nan` and `inf`).
/// The value is the standard library's (see the module documentation).
#[must_use]
#[inline]
pub fn parse_f32(field: &[u8]) -> Option<f32> {
    let s = field.trim_ascii();
    match parse_f32_prefix(s)? {
        (v, n) if n == s.len() => Some(v),
        _ => None,
    }
}

/// Parses the finite decimal number at the start of `s` (no leading blanks) and returns it
/// with the number of bytes it spans; what follows is left to the caller (a separator, a
/// blank, the end). `None` if `s` does not start with a finite number.
#[must_use]
#[inline(always)]
pub fn parse_f32_prefix(s: &[u8]) -> Option<(f32, usize)> {
    match fixed_1_7(s) {
        Some(r) => Some(r),
        None => general(s),
    }
}

/// [`parse_f32_prefix`] for any shape; out of line so that the fast path stays small where
/// it is inlined.
#[inline(never)]
fn general(s: &[u8]) -> Option<(f32, usize)> {
    let neg = s.first() == Some(&b'-');
    let mut i = usize::from(neg || s.first() == Some(&b'+'));
    let mut mantissa = 0u64;
    let int_digits = scan_digits(s, &mut i, &mut mantissa);
    let mut frac_digits = 0;
    if s.get(i) == Some(&b'.') {
        i += 1;
        frac_digits = scan_digits(s, &mut i, &mut mantissa);
    }
    let digits = int_digits + frac_digits;
    if digits == 0 {
        return None;
    }
    if matches!(s.get(i), Some(b'e' | b'E')) || digits > 19 {
        return slow(s);
    }
    let v = if frac_digits <= 8 && mantissa < F64_ROUTE_LIMIT[frac_digits] || frac_digits == 0 && mantissa < 1 << 53 {
        (mantissa as f64 / POW10[frac_digits]) as f32
    } else if mantissa < 1 << 24 && frac_digits <= 10 {
        mantissa as f32 / POW10_F32[frac_digits]
    } else {
        return slow(s);
    };
    Some((if neg { -v } else { v }, i))
}

/// `[-]D.DDDDDDD` followed by a byte that is not a digit (a separator): the shape of exp-map
/// text. `None` for anything else.
#[inline(always)]
fn fixed_1_7(s: &[u8]) -> Option<(f32, usize)> {
    let neg = *s.first()? == b'-';
    let q = usize::from(neg);
    let head = s.get(q..q + 10)?;
    let d0 = head[0].wrapping_sub(b'0');
    let w = u64::from_le_bytes(head[2..10].try_into().expect("8 bytes"));
    // Seven digits, then a non-digit in the top byte (no borrow or carry crosses digits).
    let seven_then_end = non_digits(w) == 0x8000_0000_0000_0000;
    // An exponent after the seven digits (`4.5431937e-07`, CMU files) takes the general path.
    if d0 >= 10 || head[1] != b'.' || !seven_then_end || matches!(head[9], b'e' | b'E') {
        return None;
    }
    let m = u32::from(d0) * 10_000_000 + eight_digits((w << 8) | 0x30) as u32;
    // Multiplying by the rounded 1e-7 errs by less than 2^-51 of the value's binade, below
    // the 2^-47.25 from m / 1e7 to any f32 rounding midpoint, and m / 1e7 is never a
    // midpoint itself (its denominator has at most seven factors of 2): exact in f32.
    let v = (f64::from(m) * 1e-7) as f32;
    Some((if neg { -v } else { v }, q + 9))
}

/// The high bit of each byte of `v` that is not an ASCII digit, exact up to the first such
/// byte (a borrow or carry only disturbs the bytes after it).
#[inline(always)]
fn non_digits(v: u64) -> u64 {
    (v.wrapping_sub(0x3030_3030_3030_3030) | v.wrapping_add(0x4646_4646_4646_4646)) & 0x8080_8080_8080_8080
}

/// Appends the decimal digits at `s[*i..]` to `mantissa` (wrapping past 19 digits; callers
/// check the count), advances `*i` past them and returns how many there were.
#[inline(always)]
fn scan_digits(s: &[u8], i: &mut usize, mantissa: &mut u64) -> usize {
    let start = *i;
    while let Some(chunk) = s.get(*i..*i + 8) {
        let v = u64::from_le_bytes(chunk.try_into().expect("8 bytes"));
        let k = (non_digits(v).trailing_zeros() / 8) as usize;
        if k == 0 {
            break;
        }
        // Keep the k digits as the last k of eight, padding the front with '0'.
        let shifted = if k == 8 { v } else { (v << (8 * (8 - k))) | (0x3030_3030_3030_3030 >> (8 * k)) };
        *mantissa = mantissa.wrapping_mul(POW10_U64[k]).wrapping_add(eight_digits(shifted));
        *i += k;
        if k < 8 {
            return *i - start;
        }
    }
    while let Some(&b) = s.get(*i) {
        let d = b.wrapping_sub(b'0');
        if d >= 10 {
            break;
        }
        *mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(d));
        *i += 1;
    }
    *i - start
}

const POW10_U64: [u64; 9] = [1, 10, 100, 1_000, 10_000, 100_000, 1_000_000, 10_000_000, 100_000_000];

/// The value of eight ASCII digits loaded little-endian (first digit in the lowest byte).
#[inline(always)]
fn eight_digits(v: u64) -> u64 {
    let v = v.wrapping_sub(0x3030_3030_3030_3030);
    // Pairs, then quadruples, then the whole: d0·10 + d1 in each 16-bit lane, and so on.
    let v = v.wrapping_mul(10).wrapping_add(v >> 8);
    let v = ((v & 0x0000_00FF_0000_00FF)
        .wrapping_mul(0x000F_4240_0000_0064)
        .wrapping_add(((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(0x0000_2710_0000_0001)))
        >> 32;
    v & 0xFFFF_FFFF
}

/// The standard library's parse of the number at the start of `s`.
#[cold]
fn slow(s: &[u8]) -> Option<(f32, usize)> {
    let n = s.iter().position(|b| !matches!(b, b'0'..=b'9' | b'.' | b'e' | b'E' | b'+' | b'-')).unwrap_or(s.len());
    let v: f32 = std::str::from_utf8(&s[..n]).ok()?.parse().ok()?;
    v.is_finite().then_some((v, n))
}

#[cfg(test)]
mod tests {
    use super::{parse_f32, parse_f32_prefix};
    use proptest::prelude::*;

    #[test]
    fn seven_decimals_with_an_exponent() {
        for s in ["4.5431937e-07", "-4.5431937E+02", "1.0000000e0"] {
            assert_eq!(parse_f32(s.as_bytes()), Some(s.parse::<f32>().unwrap()), "{s}");
        }
        assert_eq!(parse_f32_prefix(b"4.5431937e-07,1"), Some(("4.5431937e-07".parse().unwrap(), 13)));
    }

    #[test]
    fn parses_like_the_standard_library() {
        for s in [
            "0",
            "-0.0000000",
            "0.3230213",
            "-0.4831149",
            "12.5",
            ".5",
            "5.",
            "+3",
            " 7.25 ",
            "1e-3",
            "-2.5E+2",
            "123456789012345678901234",
            "0.000000000000000000000000123",
            "3.4e38",
            "3.1415927",
            "-16.7772161",
            "99999999.99999999",
            "0.12345678901",
            "1234567890123456789",
        ] {
            let want: f32 = s.trim().parse().unwrap();
            assert_eq!(parse_f32(s.as_bytes()), Some(want), "{s}");
        }
        assert!(parse_f32(b"-0.0000000").unwrap().is_sign_negative());
    }

    #[test]
    fn rejects_non_numbers() {
        for s in ["", "-", ".", "abc", "1.2.3", "1,2", "nan", "inf", "-inf", "1e", "1e400", "0x10", "1 2", "-.", "+-1"]
        {
            assert_eq!(parse_f32(s.as_bytes()), None, "{s:?}");
        }
    }

    #[test]
    fn prefix_stops_at_the_separator() {
        assert_eq!(parse_f32_prefix(b"-0.3978439,0.1"), Some((-0.397_843_9, 10)));
        assert_eq!(parse_f32_prefix(b"12345678901,"), Some((12_345_678_901.0, 11)));
        assert_eq!(parse_f32_prefix(b"7 "), Some((7.0, 1)));
        assert_eq!(parse_f32_prefix(b"1.5e2,"), Some((150.0, 5)));
        assert_eq!(parse_f32_prefix(b",1"), None);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 50_000, failure_persistence: None, ..ProptestConfig::default() })]

        /// Fixed-point text as mocap files write it parses exactly as the standard library.
        #[test]
        fn fixed_point_matches_std(int in 0u32..100_000, frac in 0u64..10_000_000_000, decimals in 0usize..11, neg: bool) {
            let frac = frac % 10u64.pow(decimals as u32);
            let s = if decimals == 0 { format!("{}{int}", if neg { "-" } else { "" }) }
                else { format!("{}{int}.{frac:0decimals$}", if neg { "-" } else { "" }) };
            let want: f32 = s.parse().unwrap();
            prop_assert_eq!(parse_f32(s.as_bytes()), Some(want), "{}", s);
        }

        /// The exp-map shape `[-]D.DDDDDDD` (the fast path) parses exactly as the standard library.
        #[test]
        fn exp_map_shape_matches_std(m in 0u32..100_000_000, neg: bool, sep in prop::sample::select(vec![",", "\n", "\r\n", " "])) {
            let s = format!("{}{}.{:07}{sep}", if neg { "-" } else { "" }, m / 10_000_000, m % 10_000_000);
            let number = &s[..s.len() - sep.len()];
            let want: f32 = number.parse().unwrap();
            let (v, n) = parse_f32_prefix(s.as_bytes()).unwrap();
            prop_assert_eq!(v.to_bits(), want.to_bits(), "{}", s);
            prop_assert_eq!(n, number.len());
        }

        /// Any float printed by Rust (shortest round trip) reads back as itself.
        #[test]
        fn round_trips_printed_floats(bits: u32) {
            let x = f32::from_bits(bits);
            prop_assume!(x.is_finite());
            let s = format!("{x}");
            prop_assert_eq!(parse_f32(s.as_bytes()), Some(x), "{}", s);
        }
    }
}
