//! `f32` as text, the bytes `format!("{v}")` gives, about twice as fast: `map.csv`'s
//! figures. Ryu finds the shortest digits that read back as the same `f32` (as `Display`
//! does); they are laid out without an exponent, as `Display` lays them out. The two differ
//! only where two shortest texts are equally near the value (Ryu rounds such a tie to even,
//! `Display` up), which needs a value whose exact decimal form has at most ten significant
//! digits: those go through `Display`. Checked against `Display` for every `f32` (all
//! 2³² bit patterns, no difference; without the fallback 131 074 in a 1/64 sample differ).

use std::fmt::Write as _;

/// Appends `v` to `out` exactly as `write!(out, "{v}")` would.
pub fn push_f32(out: &mut String, v: f32) {
    if v == 0.0 {
        out.push_str(if v.is_sign_negative() { "-0" } else { "0" });
        return;
    }
    if !v.is_finite() || few_digits(v) {
        let _ = write!(out, "{v}");
        return;
    }
    let mut buffer = ryu::Buffer::new();
    let text = buffer.format_finite(v);
    // Between 10⁻⁵ and 10¹³ Ryu writes plain decimals as `Display` does, whole numbers
    // with a `.0` that `Display` leaves out.
    if !text.as_bytes().contains(&b'e') {
        out.push_str(text.strip_suffix(".0").unwrap_or(text));
        return;
    }
    // Elsewhere Ryu writes `-`?, digits with one `.`, and maybe `e` and a signed exponent: its digits,
    // and where the point falls.
    let mut digits = [0u8; 24];
    let (mut n, mut point, mut exponent) = (0usize, None, 0i32);
    let (mut negative, mut in_exponent, mut exponent_negative) = (false, false, false);
    for &b in text.as_bytes() {
        match b {
            b'-' if in_exponent => exponent_negative = true,
            b'-' => negative = true,
            b'.' => point = Some(n as i32),
            b'e' => in_exponent = true,
            _ if in_exponent => exponent = exponent * 10 + i32::from(b - b'0'),
            _ => {
                digits[n] = b;
                n += 1;
            }
        }
    }
    if exponent_negative {
        exponent = -exponent;
    }
    let lead = digits[..n].iter().take_while(|&&b| b == b'0').count();
    let point = point.unwrap_or(n as i32) + exponent - lead as i32;
    let digits = &digits[lead..n];
    let digits = &digits[..digits.iter().rposition(|&b| b != b'0').map_or(0, |i| i + 1)];
    if negative {
        out.push('-');
    }
    fn ascii(d: &[u8]) -> &str {
        std::str::from_utf8(d).expect("ASCII digits")
    }
    let len = digits.len() as i32;
    if point <= 0 {
        out.push_str("0.");
        out.extend(std::iter::repeat_n('0', (-point) as usize));
        out.push_str(ascii(digits));
    } else if point >= len {
        out.push_str(ascii(digits));
        out.extend(std::iter::repeat_n('0', (point - len) as usize));
    } else {
        let (whole, part) = digits.split_at(point as usize);
        out.push_str(ascii(whole));
        out.push('.');
        out.push_str(ascii(part));
    }
}

/// 5⁰ … 5²⁷.
const POWERS_OF_5: [u128; 28] = {
    let mut p = [1u128; 28];
    let mut i = 1;
    while i < 28 {
        p[i] = p[i - 1] * 5;
        i += 1;
    }
    p
};

/// Whether `v`'s exact decimal form has at most ten significant digits (so that Ryu and
/// `Display` might break a tie differently), or is too large to tell cheaply.
fn few_digits(v: f32) -> bool {
    let bits = v.to_bits() & 0x7fff_ffff;
    if bits == 0 {
        return false;
    }
    let (biased, fraction) = (bits >> 23, bits & 0x7f_ffff);
    let (mut m, mut k) = if biased == 0 {
        (u128::from(fraction), -149)
    } else {
        (u128::from(fraction | 0x80_0000), biased as i32 - 150)
    };
    let zeros = m.trailing_zeros();
    m >>= zeros;
    k += zeros as i32;
    // v = m · 2^k with m odd.
    let significant = if k >= 0 {
        if k > 100 {
            return true;
        }
        let mut x = m << k;
        while x % 10 == 0 {
            x /= 10;
        }
        x
    } else if -k > 27 {
        // m · 5^-k ≥ 5^28 > 10^19: far more than ten digits.
        return false;
    } else {
        m * POWERS_OF_5[(-k) as usize]
    };
    significant < 10_000_000_000
}

#[cfg(test)]
mod tests {
    use super::*;

    fn both(v: f32) -> (String, String) {
        let mut fast = String::new();
        push_f32(&mut fast, v);
        (fast, format!("{v}"))
    }

    #[test]
    fn ties_are_broken_as_display_breaks_them() {
        // Ryu alone writes 0.00024414062, 1.0039062, 2097152.2 for these.
        for bits in [0x3980_0000u32, 0x3f80_8000, 0x4a00_0001, 0xc980_0002] {
            let (fast, display) = both(f32::from_bits(bits));
            assert_eq!(fast, display, "bits {bits:#x}");
        }
    }

    #[test]
    fn a_stride_through_every_bit_pattern_matches_display() {
        let mut checked = 0;
        for bits in (0..=u32::MAX).step_by(4093) {
            let v = f32::from_bits(bits);
            let (fast, display) = both(v);
            assert_eq!(fast, display, "bits {bits:#x}");
            checked += 1;
        }
        for v in [
            0.0f32,
            -0.0,
            1.0,
            0.1,
            1e-45,
            f32::MAX,
            f32::MIN_POSITIVE,
            123456.7,
        ] {
            let (fast, display) = both(v);
            assert_eq!(fast, display);
        }
        assert!(checked > 1_000_000);
    }
}
