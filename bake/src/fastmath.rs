//! A branch-free e^x for x ≤ 0 that the compiler vectorises over the bake's
//! wavelength loops (libm's `exp` is a call per element).
//!
//! Cody–Waite reduction x = n·ln2 + f, |f| ≤ ln2/2, a degree-11 Taylor
//! polynomial for e^f (truncation < 2e-16 relative), and 2^n built from its
//! exponent bits. Maximum relative error against `f64::exp` over
//! [−700, 0]: below 1e-14 (tested). Inputs below −700 return 0, NaN returns
//! NaN's comparison-safe fallback 0.

/// e^x for x ≤ 0 (positive inputs are clamped to 0, giving 1).
#[inline(always)]
pub fn exp_neg(x: f64) -> f64 {
    let x = if x > 0.0 { 0.0 } else { x };
    let in_range = x >= -700.0;
    let x = if in_range { x } else { -700.0 };
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    let n = (x * LOG2E).round();
    let f = x - n * LN2_HI - n * LN2_LO;
    // Horner, degree 11.
    let mut p = 1.0 / 39_916_800.0;
    p = p * f + 1.0 / 3_628_800.0;
    p = p * f + 1.0 / 362_880.0;
    p = p * f + 1.0 / 40_320.0;
    p = p * f + 1.0 / 5_040.0;
    p = p * f + 1.0 / 720.0;
    p = p * f + 1.0 / 120.0;
    p = p * f + 1.0 / 24.0;
    p = p * f + 1.0 / 6.0;
    p = p * f + 0.5;
    p = p * f + 1.0;
    p = p * f + 1.0;
    let bits = ((n as i64 + 1023) as u64) << 52;
    let r = p * f64::from_bits(bits);
    if in_range { r } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_std_exp() {
        let mut worst = 0.0f64;
        let mut x = 0.0;
        while x > -700.0 {
            let (a, b) = (exp_neg(x), x.exp());
            worst = worst.max(((a - b) / b).abs());
            x -= 0.0137;
        }
        assert!(worst < 1e-14, "worst relative error {worst:e}");
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(-800.0), 0.0);
        assert_eq!(exp_neg(5.0), 1.0);
    }
}
