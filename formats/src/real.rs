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
}
