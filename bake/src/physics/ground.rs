//! The ground: a Lambertian reflector of the atmosphere's albedo (the
//! paper's §5 ground term, the initial value of eq. (8) for sampling rays
//! that meet the ground). Every table and solver reflects light off the
//! ground through [`lambert_radiance`].

/// Radiance (W m⁻² sr⁻¹ nm⁻¹, the same in every direction) that a
/// Lambertian ground of albedo `albedo` (dimensionless, in [0, 1]) sends
/// up under the irradiance `irradiance` (W m⁻² nm⁻¹, on the ground's
/// horizontal plane): ρ/π · E.
#[inline]
pub fn lambert_radiance(albedo: f64, irradiance: f64) -> f64 {
    albedo / std::f64::consts::PI * irradiance
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reflected radiance integrated over the upper hemisphere with
    /// the cosine gives back albedo × irradiance (π · L = ρ E).
    #[test]
    fn the_reflected_flux_is_albedo_times_the_irradiance() {
        let (albedo, irradiance) = (0.3, 1.7);
        let l = lambert_radiance(albedo, irradiance);
        // ∫ L cos θ dω over the hemisphere = π L.
        let n = 2000;
        let flux: f64 = (0..n)
            .map(|i| {
                let mu = (i as f64 + 0.5) / n as f64;
                l * mu * 2.0 * std::f64::consts::PI / n as f64
            })
            .sum();
        assert!((flux - albedo * irradiance).abs() < 1e-9, "{flux}");
    }
}
