//! Colour folds shared by bake and runtime.
//!
//! Spectral radiance (W m⁻² sr⁻¹ nm⁻¹) folds to CIE 1931 XYZ by integrating
//! against the 2° colour-matching functions (the bake computes per-wavelength
//! weights from its bins); here are the fixed linear maps that follow:
//! XYZ → linear sRGB (Rec. 709 primaries, D65 white) and Y → luminance.

use crate::Real;

/// Maximum luminous efficacy for photopic vision, lm W⁻¹: luminance in
/// cd m⁻² is this times Y when Y is the ȳ-weighted integral of spectral
/// radiance in W m⁻² sr⁻¹ nm⁻¹ over nm.
pub const LUMINOUS_EFFICACY_LM_PER_W: f64 = 683.0;

/// CIE 1931 XYZ → linear sRGB (IEC 61966-2-1, Rec. 709 primaries, D65 white),
/// row-major: `rgb[i] = Σ_j M[i][j] xyz[j]`.
pub const XYZ_TO_LINEAR_SRGB: [[f64; 3]; 3] = [
    [3.240_454_2, -1.537_138_5, -0.498_531_4],
    [-0.969_266_0, 1.876_010_8, 0.041_556_0],
    [0.055_643_4, -0.204_025_9, 1.057_225_2],
];

/// Linear sRGB → CIE 1931 XYZ, the inverse of [`XYZ_TO_LINEAR_SRGB`].
pub const LINEAR_SRGB_TO_XYZ: [[f64; 3]; 3] = [
    [0.412_456_4, 0.357_576_1, 0.180_437_5],
    [0.212_672_9, 0.715_152_2, 0.072_175_0],
    [0.019_333_9, 0.119_192_0, 0.950_304_1],
];

/// Applies a 3×3 row-major matrix to a colour.
#[inline]
pub fn apply<T: Real>(m: &[[f64; 3]; 3], c: [T; 3]) -> [T; 3] {
    let row = |r: &[f64; 3]| {
        T::from_f64(r[0]) * c[0] + T::from_f64(r[1]) * c[1] + T::from_f64(r[2]) * c[2]
    };
    [row(&m[0]), row(&m[1]), row(&m[2])]
}

/// CIE XYZ (same unit as the radiance folded) → linear sRGB (same unit).
#[inline]
pub fn xyz_to_linear_srgb<T: Real>(xyz: [T; 3]) -> [T; 3] {
    apply(&XYZ_TO_LINEAR_SRGB, xyz)
}

/// Luminance in cd m⁻² from CIE Y computed from spectral radiance in
/// W m⁻² sr⁻¹ nm⁻¹.
#[inline]
pub fn luminance_cd_m2<T: Real>(y: T) -> T {
    T::from_f64(LUMINOUS_EFFICACY_LM_PER_W) * y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matrices_are_inverse() {
        for j in 0..3 {
            let mut e = [0.0f64; 3];
            e[j] = 1.0;
            let back = apply(&LINEAR_SRGB_TO_XYZ, xyz_to_linear_srgb(e));
            for i in 0..3 {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((back[i] - want).abs() < 1e-6, "{back:?}");
            }
        }
    }

    #[test]
    fn d65_white_maps_to_equal_rgb() {
        // D65 white point, Y = 1.
        let rgb = xyz_to_linear_srgb([0.950_47f64, 1.0, 1.088_83]);
        for c in rgb {
            assert!((c - 1.0).abs() < 1e-3, "{rgb:?}");
        }
    }
}
