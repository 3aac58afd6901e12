//! A minimal floating-point abstraction so formulas are written once for
//! `f32` (runtime) and `f64` (bake). Maths goes through `libm` because `core`
//! has no `sqrt`/`exp` in `no_std`.

use core::ops::{Add, Div, Mul, Neg, Sub};

/// The operations the shared formulas need, for `f32` and `f64`.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Converts an `f64` constant (rounding to nearest for `f32`).
    fn from_f64(value: f64) -> Self;
    /// Square root; NaN for negative inputs.
    fn sqrt(self) -> Self;
    /// e^self.
    fn exp(self) -> Self;
    /// Cube root.
    fn cbrt(self) -> Self;
    /// Natural logarithm; NaN for negative inputs, −∞ at 0.
    fn ln(self) -> Self;
    /// Truncated toward zero to an `i32`, saturating (0 for NaN): Rust's
    /// `as i32`, which never panics (and is four instructions cheaper than
    /// `as usize` for an `f32`).
    fn to_i32(self) -> i32;
    /// An `i32` as a value (exact below 2²⁴ in magnitude in `f32`).
    fn from_i32(i: i32) -> Self;
}

impl Real for f64 {
    #[inline]
    fn from_f64(value: f64) -> Self {
        value
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::exp(self)
    }
    #[inline]
    fn cbrt(self) -> Self {
        libm::cbrt(self)
    }
    #[inline]
    fn ln(self) -> Self {
        libm::log(self)
    }
    #[inline]
    fn to_i32(self) -> i32 {
        self as i32
    }
    #[inline]
    fn from_i32(i: i32) -> Self {
        i as f64
    }
}

impl Real for f32 {
    #[inline]
    fn from_f64(value: f64) -> Self {
        value as f32
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrtf(self)
    }
    #[inline]
    fn exp(self) -> Self {
        libm::expf(self)
    }
    #[inline]
    fn cbrt(self) -> Self {
        libm::cbrtf(self)
    }
    #[inline]
    fn ln(self) -> Self {
        libm::logf(self)
    }
    #[inline]
    fn to_i32(self) -> i32 {
        self as i32
    }
    #[inline]
    fn from_i32(i: i32) -> Self {
        i as f32
    }
}

/// e^x for the runtime's log-encoded tables: relative error below 4e-6 (the
/// tables' own interpolation error is 10⁻² to 10⁻³)
/// for x in [−87, 88] (clamped outside, NaN gives e^−87), branch-free.
/// Range reduction x = n ln2 + f with |f| ≤ ln2/2 (Cody–Waite) and the
/// degree-5 Taylor polynomial of e^f.
#[inline]
pub fn exp_fast(x: f32) -> f32 {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75; // 0x3f317200: few mantissa bits, n·LN2_HI exact
    const LN2_LO: f32 = 1.428_606_8e-6;
    // NaN fails both comparisons and lands on the low clamp.
    let x = if x > -87.0 { x } else { -87.0 };
    let x = if x < 88.0 { x } else { 88.0 };
    // n = round(x / ln 2) with the 1.5·2^23 trick (|n| < 2^22), then the
    // remainder f = x − n·ln2 in two parts (Cody–Waite), |f| ≤ ln2/2.
    let shifted = x * LOG2E + 12_582_912.0;
    let n = shifted - 12_582_912.0;
    let f = (x - n * LN2_HI) - n * LN2_LO;
    let p = 1.0 + f * (1.0 + f * (0.5 + f * (1.0 / 6.0 + f * (1.0 / 24.0 + f * (1.0 / 120.0)))));
    // n as an integer from the shifted float's low mantissa bits (no
    // saturating float-to-int conversion), then 2^n from its exponent.
    let n_int = (shifted.to_bits() as i32).wrapping_sub(0x4b40_0000);
    let scale = f32::from_bits((n_int.wrapping_add(127) as u32) << 23);
    p * scale
}

#[cfg(test)]
mod exp_tests {
    use super::exp_fast;

    #[test]
    fn exp_fast_is_accurate_over_the_range() {
        let mut worst = 0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let want = (x as f64).exp();
            let got = exp_fast(x) as f64;
            worst = worst.max((got - want).abs() / want);
            x += 0.0137;
        }
        assert!(worst < 4e-6, "{worst}");
        assert!(exp_fast(f32::NAN).is_finite());
        assert!(exp_fast(1e30).is_finite() && exp_fast(-1e30) >= 0.0);
        assert_eq!(exp_fast(0.0), 1.0);
    }
}
