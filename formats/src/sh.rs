//! Real spherical harmonics up to degree 4 (orthonormal over the sphere),
//! and the clamped-cosine convolution weights that turn a radiance
//! expansion into an irradiance one (Ramamoorthi & Hanrahan 2001).
//!
//! Index k = l(l + 1) + m for degree l and order m ∈ [−l, l]; directions
//! are unit vectors (x, y, z).

/// Coefficients for degree ≤ 4.
pub const MAX_COEFFICIENTS: usize = 25;

/// The basis functions Y_k at unit direction (x, y, z), k < 25.
#[inline]
pub fn basis(x: f32, y: f32, z: f32) -> [f32; MAX_COEFFICIENTS] {
    let (x2, y2, z2) = (x * x, y * y, z * z);
    [
        0.282_094_8,
        0.488_602_5 * y,
        0.488_602_5 * z,
        0.488_602_5 * x,
        1.092_548_4 * x * y,
        1.092_548_4 * y * z,
        0.315_391_57 * (3.0 * z2 - 1.0),
        1.092_548_4 * x * z,
        0.546_274_2 * (x2 - y2),
        0.590_043_6 * y * (3.0 * x2 - y2),
        2.890_611_4 * x * y * z,
        0.457_045_8 * y * (5.0 * z2 - 1.0),
        0.373_176_33 * z * (5.0 * z2 - 3.0),
        0.457_045_8 * x * (5.0 * z2 - 1.0),
        1.445_305_7 * z * (x2 - y2),
        0.590_043_6 * x * (x2 - 3.0 * y2),
        2.503_343 * x * y * (x2 - y2),
        1.770_130_8 * y * z * (3.0 * x2 - y2),
        0.946_174_7 * x * y * (7.0 * z2 - 1.0),
        0.669_046_5 * y * z * (7.0 * z2 - 3.0),
        0.105_785_55 * (35.0 * z2 * z2 - 30.0 * z2 + 3.0),
        0.669_046_5 * x * z * (7.0 * z2 - 3.0),
        0.473_087_34 * (x2 - y2) * (7.0 * z2 - 1.0),
        1.770_130_8 * x * z * (x2 - 3.0 * y2),
        0.625_835_7 * (x2 * (x2 - 3.0 * y2) - y2 * (3.0 * x2 - y2)),
    ]
}

/// The clamped-cosine kernel's weight for degree `l`: irradiance
/// coefficients are radiance coefficients times this (π, 2π/3, π/4, 0,
/// −π/24 for l = 0…4).
pub fn cosine_lobe_weight(l: u32) -> f64 {
    use core::f64::consts::PI;
    match l {
        0 => PI,
        1 => 2.0 * PI / 3.0,
        2 => PI / 4.0,
        3 => 0.0,
        4 => -PI / 24.0,
        _ => 0.0,
    }
}

/// Degree of coefficient index `k`.
pub fn degree(k: usize) -> u32 {
    let mut l = 0;
    while (l + 1) * (l + 1) <= k {
        l += 1;
    }
    l as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthonormal_and_the_cosine_lobe_reproduces_irradiance() {
        // Fibonacci points as a quadrature of the sphere.
        let n = 20_000;
        let golden = core::f64::consts::PI * (3.0 - 5f64.sqrt());
        let mut gram = [[0f64; 25]; 25];
        // A test radiance: 1 + 2 z + x² (smooth), its irradiance on the up
        // normal: ∫ L max(0, z) dω = π + 4π/3 + π/4 (∫x² z over the upper
        // hemisphere = π/4).
        let mut c = [0f64; 25];
        for i in 0..n {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let s = (1.0 - z * z).sqrt();
            let phi = golden * i as f64;
            let (x, y) = (s * phi.cos(), s * phi.sin());
            let b = basis(x as f32, y as f32, z as f32);
            let w = 4.0 * core::f64::consts::PI / n as f64;
            for a in 0..25 {
                for bb in 0..25 {
                    gram[a][bb] += b[a] as f64 * b[bb] as f64 * w;
                }
                c[a] += (1.0 + 2.0 * z + x * x) * b[a] as f64 * w;
            }
        }
        for a in 0..25 {
            for bb in 0..25 {
                let want = if a == bb { 1.0 } else { 0.0 };
                assert!(
                    (gram[a][bb] - want).abs() < 2e-3,
                    "{a} {bb}: {}",
                    gram[a][bb]
                );
            }
        }
        let up = basis(0.0, 0.0, 1.0);
        let e: f64 = (0..25)
            .map(|k| cosine_lobe_weight(degree(k)) * c[k] * up[k] as f64)
            .sum();
        let want = core::f64::consts::PI * (1.0 + 4.0 / 3.0 + 0.25);
        assert!((e - want).abs() < 1e-3 * want, "{e} vs {want}");
        assert_eq!(
            (
                degree(0),
                degree(3),
                degree(4),
                degree(8),
                degree(9),
                degree(24)
            ),
            (0, 1, 2, 2, 3, 4)
        );
    }
}
