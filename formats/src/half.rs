//! IEEE 754 binary16 ("half", f16) conversion: the storage of `f16`
//! sections (element type 2). The bake rounds f32 to the nearest f16 (ties
//! to even, overflow to infinity, NaN kept as a quiet NaN); the runtime
//! widens f16 to f32, which is exact.
//!
//! binary16: 1 sign bit, 5 exponent bits (bias 15), 10 fraction bits;
//! largest finite 65504, smallest normal 2⁻¹⁴ ≈ 6.1e-5, smallest
//! subnormal 2⁻²⁴ ≈ 6.0e-8; relative spacing 2⁻¹⁰ ≈ 0.1 % (rounding error
//! at most half of it).

/// Widens binary16 bits to the f32 of the same value (exact, including
/// subnormals, infinities and NaN).
#[inline]
pub fn f16_to_f32(h: u16) -> f32 {
    let sign = ((h as u32) & 0x8000) << 16;
    let exponent = ((h >> 10) & 0x1f) as u32;
    let fraction = (h & 0x3ff) as u32;
    let bits = if exponent == 0x1f {
        // Infinity or NaN (NaN payload kept, made quiet).
        sign | 0x7f80_0000 | (fraction << 13) | if fraction != 0 { 0x0040_0000 } else { 0 }
    } else if exponent != 0 {
        sign | ((exponent + 112) << 23) | (fraction << 13)
    } else if fraction == 0 {
        sign
    } else {
        // Subnormal: value = fraction × 2⁻²⁴, exact in f32.
        let v = fraction as f32 * (1.0 / 16_777_216.0);
        return if sign != 0 { -v } else { v };
    };
    f32::from_bits(bits)
}

/// Rounds an f32 to the nearest binary16 (ties to even); values beyond the
/// largest finite f16 become infinity, NaN becomes a quiet NaN.
#[inline]
pub fn f32_to_f16(x: f32) -> u16 {
    let bits = x.to_bits();
    let sign = ((bits >> 16) & 0x8000) as u16;
    let exponent = ((bits >> 23) & 0xff) as i32;
    let fraction = bits & 0x007f_ffff;
    if exponent == 0xff {
        return sign | 0x7c00 | if fraction != 0 { 0x0200 } else { 0 };
    }
    // Unbiased exponent; f16 normal range is −14..=15.
    let e = exponent - 127;
    if e > 15 {
        return sign | 0x7c00;
    }
    if e >= -14 {
        // Normal: keep 10 of the 23 fraction bits, round to nearest even.
        let mut h = (((e + 15) as u32) << 10) | (fraction >> 13);
        let rest = fraction & 0x1fff;
        if rest > 0x1000 || (rest == 0x1000 && (h & 1) == 1) {
            h += 1; // may carry into the exponent (and up to infinity): correct
        }
        return sign | h as u16;
    }
    if e < -25 {
        // Below half the smallest subnormal: rounds to zero.
        return sign;
    }
    // Subnormal: the significand with its implicit bit, shifted.
    let significand = fraction | 0x0080_0000;
    let shift = (-e - 14 + 13) as u32; // 14..=24
    let mut h = significand >> shift;
    let rest = significand & ((1u32 << shift) - 1);
    let halfway = 1u32 << (shift - 1);
    if rest > halfway || (rest == halfway && (h & 1) == 1) {
        h += 1;
    }
    sign | h as u16
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every f16 widens to an f32 that rounds back to the same bits (NaNs
    /// stay NaN).
    #[test]
    fn every_half_round_trips() {
        for h in 0..=u16::MAX {
            let x = f16_to_f32(h);
            if x.is_nan() {
                assert!(f16_to_f32(f32_to_f16(x)).is_nan(), "{h:#06x}");
                continue;
            }
            assert_eq!(f32_to_f16(x), h, "{h:#06x} -> {x:e}");
        }
    }

    /// Known values, and rounding to nearest (ties to even) between every
    /// pair of neighbouring finite positive halves.
    #[test]
    fn rounding_is_to_nearest_even() {
        assert_eq!(f16_to_f32(0x3c00), 1.0);
        assert_eq!(f16_to_f32(0x7bff), 65504.0);
        assert_eq!(f16_to_f32(0x0001), 1.0 / 16_777_216.0);
        assert_eq!(f16_to_f32(0x0400), 1.0 / 16_384.0);
        assert_eq!(f32_to_f16(65520.0), 0x7c00);
        assert_eq!(f32_to_f16(65519.0), 0x7bff);
        assert_eq!(f32_to_f16(1.0 / 33_554_432.0f32), 0x0000);
        assert_eq!(f32_to_f16((1.0 / 33_554_432.0f32) * 1.01), 0x0001);
        assert_eq!(f32_to_f16(-0.0), 0x8000);
        for h in 0u16..0x7bff {
            let (a, b) = (f16_to_f32(h) as f64, f16_to_f32(h + 1) as f64);
            let mid = 0.5 * (a + b);
            let even = if h & 1 == 0 { h } else { h + 1 };
            assert_eq!(f32_to_f16(mid as f32), even, "tie at {h:#06x}");
            let below = (mid - (b - a) * 0.25) as f32;
            let above = (mid + (b - a) * 0.25) as f32;
            assert_eq!(f32_to_f16(below), h, "below mid {h:#06x}");
            assert_eq!(f32_to_f16(above), h + 1, "above mid {h:#06x}");
        }
    }
}
