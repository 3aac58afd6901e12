//! The sun disk: its radiance profile (limb darkening) folded to the bake's
//! channels.
//!
//! Limb darkening follows Neckel (2005, Solar Physics 229, 13–33), the
//! analytic fit to the Neckel & Labs (1994) disk-centre-to-limb
//! measurements: I(μ)/I(1) = Σ_k a_k(λ) μ^k (k = 0..5), with μ the cosine
//! of the angle between the line of sight and the sun's surface normal
//! (μ = 1 at the disk centre, 0 at the limb), in three wavelength ranges.

/// Neckel (2005) fit coefficients per range: upper bound (nm), then
/// a00, a01, a20, a30, a40, a50, a25, a35, a45, a55 (Neckel's Table II).
const NECKEL_2005: [(f64, [f64; 10]); 3] = [
    (
        372.98,
        [
            0.35601, -0.085217, -0.67237, 0.18696, 0.00038, 0.01373, 0.003589, -0.002415, 0.000897,
            -0.000200,
        ],
    ),
    (
        422.57,
        [
            0.09900, 0.010643, -2.80511, 3.32780, -2.17878, 0.58825, 0.024873, -0.029317, 0.018273,
            -0.004663,
        ],
    ),
    (
        f64::INFINITY,
        [
            0.75267, -0.265577, -1.89287, 2.42234, -1.71150, 0.49062, 0.012582, -0.017117,
            0.011977, 0.003347,
        ],
    ),
];

/// Limb-darkening polynomial at wavelength `lambda_nm` (clamped to the
/// fit's 300–1100 nm): `a[k]` multiplies μ^k; Σ a = 1 (unity at the
/// disk centre).
pub fn limb_darkening_coefficients(lambda_nm: f64) -> [f64; 6] {
    let l = lambda_nm.clamp(300.0, 1100.0);
    let c = NECKEL_2005
        .iter()
        .find(|(upper, _)| l < *upper)
        .map(|(_, c)| c)
        .unwrap_or(&NECKEL_2005[2].1);
    let [a00, a01, a20, a30, a40, a50, a25, a35, a45, a55] = *c;
    let inv1 = 1000.0 / l; // 1/λ with λ in µm
    let inv5 = inv1.powi(5);
    let a10 = 1.0 - (a00 + a20 + a30 + a40 + a50);
    let a11 = -a01;
    let a15 = -(a25 + a35 + a45 + a55);
    let a = [
        a00 + a01 * inv1,
        a10 + a11 * inv1 + a15 * inv5,
        a20 + a25 * inv5,
        a30 + a35 * inv5,
        a40 + a45 * inv5,
        a50 + a55 * inv5,
    ];
    let sum: f64 = a.iter().sum();
    a.map(|x| x / sum)
}

/// The mean of I(μ)/I(1) over the disk's area: 2 ∫₀¹ f(μ) μ dμ (the disk
/// point at fractional radius ρ has μ = √(1 − ρ²), so ρ dρ = −μ dμ).
pub fn disk_mean(a: &[f64; 6]) -> f64 {
    (0..6).map(|k| 2.0 * a[k] / (k as f64 + 2.0)).sum()
}

/// Disk-centre radiance per unit irradiance, sr⁻¹, for a sun of angular
/// radius `angular_radius_rad` with profile `a`: the irradiance E becomes
/// E / (Ω · mean) at the centre, Ω = 2π(1 − cos α) the disk's solid angle.
pub fn centre_radiance_per_irradiance(a: &[f64; 6], angular_radius_rad: f64) -> f64 {
    let omega = 2.0 * core::f64::consts::PI * (1.0 - angular_radius_rad.cos());
    1.0 / (omega * disk_mean(a))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unity_at_centre_and_darker_at_the_limb_in_the_blue() {
        for l in [350.0, 400.0, 450.0, 550.0, 700.0, 1000.0] {
            let a = limb_darkening_coefficients(l);
            assert!((a.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let limb = a[0]; // μ = 0
            assert!(limb > 0.0 && limb < 1.0, "{l} nm: limb {limb}");
            // Monotone from limb to centre.
            let f = |m: f64| (0..6).map(|k| a[k] * m.powi(k as i32)).sum::<f64>();
            for i in 0..100 {
                assert!(f((i + 1) as f64 / 100.0) >= f(i as f64 / 100.0) - 1e-9);
            }
        }
        // Stronger limb darkening in the blue than in the red (Neckel &
        // Labs: about 0.2 at 450 nm, 0.35 at 670 nm at μ = 0).
        let blue = limb_darkening_coefficients(450.0)[0];
        let red = limb_darkening_coefficients(670.0)[0];
        assert!(blue < red, "{blue} vs {red}");
        assert!((0.1..0.3).contains(&blue) && (0.25..0.45).contains(&red));
    }

    #[test]
    fn disk_integral_gives_back_the_irradiance() {
        // Numerically integrate the radiance over the disk.
        let alpha = 0.2666f64.to_radians();
        let a = limb_darkening_coefficients(550.0);
        let l0 = centre_radiance_per_irradiance(&a, alpha);
        let n = 20000;
        let mut e = 0.0;
        for i in 0..n {
            let theta = (i as f64 + 0.5) / n as f64 * alpha;
            let rho = theta.sin() / alpha.sin();
            let mu = (1.0 - rho * rho).max(0.0).sqrt();
            let f: f64 = (0..6).map(|k| a[k] * mu.powi(k as i32)).sum();
            e +=
                l0 * f * 2.0 * core::f64::consts::PI * theta.sin() * theta.cos() * alpha / n as f64;
        }
        assert!((e - 1.0).abs() < 2e-4, "{e}");
    }
}
