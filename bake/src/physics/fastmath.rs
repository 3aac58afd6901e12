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
    exp_clamped(if x > 0.0 { 0.0 } else { x })
}

/// e^x for x in [−700, 700] (outside: 0 below, e^700 above), same error.
#[inline(always)]
pub fn exp_fast(x: f64) -> f64 {
    exp_clamped(if x > 700.0 { 700.0 } else { x })
}

#[inline(always)]
fn exp_clamped(x: f64) -> f64 {
    let in_range = x >= -700.0;
    let x = if in_range { x } else { -700.0 };
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Round to nearest by truncating y ∓ 0.5 toward zero through i32.
    let y = x * LOG2E;
    let ni = (if y < 0.0 { y - 0.5 } else { y + 0.5 }) as i32;
    let n = ni as f64;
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
    let bits = ((ni + 1023) as u64) << 52;
    let r = p * f64::from_bits(bits);
    if in_range { r } else { 0.0 }
}

/// e^x − 1 for x ≥ 0 (decoding ln(1 + C)): the series x + x²/2 + x³/6
/// below 1e-4, e^x − 1 above; relative error below 1e-11 (tested).
#[inline(always)]
pub fn exp_m1_pos(x: f64) -> f64 {
    if x < 1e-4 {
        x * (1.0 + x * (0.5 + x * (1.0 / 6.0)))
    } else {
        exp_fast(x) - 1.0
    }
}

/// e^x for x ≤ 0 in f32 (vectorises four lanes wide): the same reduction,
/// a degree-6 polynomial; relative error below 4e-7 over [−87, 0] (tested).
/// Inputs below −87 return 0.
#[inline(always)]
pub fn exp_neg_f32(x: f32) -> f32 {
    let x = if x > 0.0 { 0.0 } else { x };
    let in_range = x >= -87.0;
    let x = if in_range { x } else { -87.0 };
    const LOG2E: f32 = std::f32::consts::LOG2_E;
    const LN2_HI: f32 = 0.693_145_75;
    const LN2_LO: f32 = 1.428_606_8e-6;
    let ni = (x * LOG2E - 0.5) as i32;
    let n = ni as f32;
    let f = x - n * LN2_HI - n * LN2_LO;
    let mut p = 1.0 / 720.0;
    p = p * f + 1.0 / 120.0;
    p = p * f + 1.0 / 24.0;
    p = p * f + 1.0 / 6.0;
    p = p * f + 0.5;
    p = p * f + 1.0;
    p = p * f + 1.0;
    let r = p * f32::from_bits(((ni + 127) as u32) << 23);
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
        let mut worst = 0.0f64;
        let mut x = 0.0;
        while x < 700.0 {
            worst = worst.max(((exp_fast(x) - x.exp()) / x.exp()).abs());
            x += 0.0137;
        }
        assert!(worst < 1e-14, "positive worst {worst:e}");
    }

    #[test]
    fn f32_and_expm1_variants() {
        let mut worst = 0.0f64;
        let mut x = 0.0f32;
        while x > -87.0 {
            let (a, b) = (exp_neg_f32(x) as f64, (x as f64).exp());
            worst = worst.max(((a - b) / b).abs());
            x -= 0.00731;
        }
        assert!(worst < 4e-7, "f32 worst {worst:e}");
        for &x in &[1e-9, 1e-6, 1e-3, 0.5, 5.0, 13.0] {
            let (a, b) = (exp_m1_pos(x), x.exp_m1());
            assert!(((a - b) / b).abs() < 1e-11, "{x}: {a} vs {b}");
        }
    }
}
