//! Fast parsing of decimal numbers in mocap text.

/// Powers of ten representable exactly in `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Parses a finite decimal number (`-12.5`, `.5`, `3`, `1e-3`), surrounding blanks allowed.
///
/// Short numbers (at most 19 significant digits, exponent within ±22) are computed as an exact
/// integer times a power of ten in `f64` (within one unit in the last place of `f32`, equal
/// to the standard library's result but for rare double-rounding ties); anything else falls
/// back to the standard library. Returns `None` for anything that is not a finite number
/// (including `nan` and `inf`).
#[must_use]
#[inline]
pub fn parse_f32(field: &[u8]) -> Option<f32> {
    let s = field.trim_ascii();
    let (neg, body) = match s.first()? {
        b'-' => (true, &s[1..]),
        b'+' => (false, &s[1..]),
        _ => (false, s),
    };
    let mut mantissa: u64 = 0;
    let mut digits = 0u32;
    let mut frac_digits = 0i32;
    let mut i = 0;
    while i < body.len() && body[i].is_ascii_digit() {
        mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(body[i] - b'0'));
        digits += 1;
        i += 1;
    }
    if i < body.len() && body[i] == b'.' {
        i += 1;
        while i < body.len() && body[i].is_ascii_digit() {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(body[i] - b'0'));
            digits += 1;
            frac_digits += 1;
            i += 1;
        }
    }
    if digits == 0 {
        return None;
    }
    let mut exp = -frac_digits;
    if i < body.len() {
        if body[i] != b'e' && body[i] != b'E' {
            return None;
        }
        return slow(s);
    }
    if digits > 19 {
        return slow(s);
    }
    let m = mantissa as f64;
    let v = if exp >= 0 {
        if exp > 22 {
            return slow(s);
        }
        m * POW10[exp as usize]
    } else {
        exp = -exp;
        if exp > 22 {
            return slow(s);
        }
        m / POW10[exp as usize]
    };
    let v = v as f32;
    v.is_finite().then_some(if neg { -v } else { v })
}

fn slow(s: &[u8]) -> Option<f32> {
    let v: f32 = std::str::from_utf8(s).ok()?.parse().ok()?;
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::parse_f32;

    #[test]
    fn parses_like_the_standard_library() {
        for s in [
            "0", "-0.0000000", "0.3230213", "-0.4831149", "12.5", ".5", "5.", "+3", " 7.25 ", "1e-3",
            "-2.5E+2", "123456789012345678901234", "0.000000000000000000000000123", "3.4e38",
        ] {
            let want: f32 = s.trim().parse().unwrap();
            assert_eq!(parse_f32(s.as_bytes()), Some(want), "{s}");
        }
    }

    #[test]
    fn rejects_non_numbers() {
        for s in ["", "-", ".", "abc", "1.2.3", "1,2", "nan", "inf", "-inf", "1e", "1e400", "0x10", "1 2"] {
            assert_eq!(parse_f32(s.as_bytes()), None, "{s:?}");
        }
    }
}
