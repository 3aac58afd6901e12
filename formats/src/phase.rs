//! Phase functions, normalised to 1 over the sphere (unit: sr⁻¹).
//!
//! **Sign convention** (Bruneton's): the argument `cos_theta` is the cosine of
//! the *scattering angle*, the angle between the direction light travels before
//! and after scattering. For a viewer looking along the unit vector `view`
//! (pointing away from the eye) at light from the sun (unit vector `to_sun`,
//! pointing toward the sun), `cos_theta = view · to_sun`: `+1` looking straight
//! at the sun (forward scattering), `−1` with the sun behind the viewer.
//! Henyey–Greenstein and Cornette–Shanks peak forward for `g > 0`.
//!
//! The paper writes phase functions normalised to 4π (its F_r(θ) = ¾(1+cos²θ)
//! and the 1/(4π) factors of eqs. 5–7); here the 1/(4π) is folded in, so
//! `rayleigh(μ) = F_r(θ)/(4π)`.
//!
//! Inputs are not clamped: pass `cos_theta` in [−1, 1] and `g` in (−1, 1).
//! Callers that take user input clamp first.

use crate::Real;

const INV_4PI: f64 = 1.0 / (4.0 * core::f64::consts::PI);

/// Rayleigh phase function 3/(16π)·(1 + cos²θ), sr⁻¹ (paper eq. 1's F_r/(4π)).
#[inline]
pub fn rayleigh<T: Real>(cos_theta: T) -> T {
    T::from_f64(3.0 * INV_4PI / 4.0) * (T::from_f64(1.0) + cos_theta * cos_theta)
}

/// Henyey–Greenstein phase function (1 − g²) / (4π (1 + g² − 2g cosθ)^{3/2}),
/// sr⁻¹, asymmetry parameter `g` in (−1, 1).
#[inline]
pub fn henyey_greenstein<T: Real>(g: T, cos_theta: T) -> T {
    let one = T::from_f64(1.0);
    let denom = one + g * g - T::from_f64(2.0) * g * cos_theta;
    T::from_f64(INV_4PI) * (one - g * g) / (denom * denom.sqrt())
}

/// Cornette–Shanks phase function (Cornette & Shanks 1992, Appl. Opt. 31,
/// eq. 9; the paper's reference \[6\]):
/// 3(1 − g²)(1 + cos²θ) / (8π (2 + g²)(1 + g² − 2g cosθ)^{3/2}), sr⁻¹.
#[inline]
pub fn cornette_shanks<T: Real>(g: T, cos_theta: T) -> T {
    let one = T::from_f64(1.0);
    let denom = one + g * g - T::from_f64(2.0) * g * cos_theta;
    T::from_f64(1.5 * INV_4PI) * (one - g * g) * (one + cos_theta * cos_theta)
        / ((T::from_f64(2.0) + g * g) * denom * denom.sqrt())
}

/// The isotropic phase function 1/(4π), sr⁻¹.
#[inline]
pub fn isotropic<T: Real>() -> T {
    T::from_f64(INV_4PI)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_matches_paper_form() {
        // Paper: F_r = 3/4 (1 + cos²θ), normalised to 4π.
        for &mu in &[-1.0f64, -0.3, 0.0, 0.5, 1.0] {
            let paper = 0.75 * (1.0 + mu * mu);
            assert!((rayleigh(mu) * 4.0 * core::f64::consts::PI - paper).abs() < 1e-12);
        }
    }

    #[test]
    fn zero_asymmetry_is_isotropic_for_hg() {
        assert!((henyey_greenstein(0.0f64, 0.3) - isotropic::<f64>()).abs() < 1e-15);
    }

    #[test]
    fn f32_and_f64_agree() {
        let a = cornette_shanks(0.8f32, 0.9f32) as f64;
        let b = cornette_shanks(0.8f64, 0.9f64);
        assert!((a - b).abs() / b < 1e-5);
    }
}
