//! The viewer-relative coordinates every query computes first, and the
//! phase functions applied at query time: shared by the single calls
//! (`query.rs`), the views (`view.rs`, `fog.rs`) and the per-frame tables
//! (`lut.rs`, `fog_lut.rs`), which import them from here and not from each
//! other.

use glam::Vec3;
use skytables_formats::phase;
use skytables_formats::spec::PhaseKind;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it and the import goes unused.
#[allow(unused_imports)]
use skytables_formats::Real;

/// A finite unit vector from any input (zero or non-finite: straight up
/// `fallback`).
#[inline]
pub(crate) fn unit(v: Vec3, fallback: Vec3) -> Vec3 {
    let l = v.length();
    // A division, not a multiplication by 1/l: an axis stays exactly unit
    // (the below-ground clamp relies on it). Computed before the test so
    // that it is a select (the batch lanes do the same).
    let scaled = v / l;
    if l.is_finite() && l > 1e-30 {
        scaled
    } else {
        fallback
    }
}

/// The viewer-relative coordinates every table uses: radius, view zenith
/// cosine, sun zenith cosine, cosine of the view azimuth from the sun's,
/// and the scattering cosine ν = view · sun; `r` = |p| as
/// [`Sky::position_radius`] gives it (exactly R for positions moved to the
/// ground, the top's radius for viewers moved to where their ray enters).
#[inline(always)]
pub(crate) fn view_coords(p: Vec3, r: f32, v: Vec3, s: Vec3) -> (f32, f32, f32, f32, f32) {
    let up = p / r;
    let mu = v.dot(up).clamp(-1.0, 1.0);
    let mu_s = s.dot(up).clamp(-1.0, 1.0);
    let nu = v.dot(s).clamp(-1.0, 1.0);
    // cos φ of the horizontal projections, from the unit vectors' dot
    // products: (ν − μ μ_s)/√((1 − μ²)(1 − μ_s²)).
    let sines2 = (1.0 - mu * mu) * (1.0 - mu_s * mu_s);
    (r, mu, mu_s, cos_phi_from(sines2, nu, mu, mu_s), nu)
}

/// cos φ from the product of the two sines squared, `sines2` =
/// (1 − μ²)(1 − μ_s²): (ν − μ μ_s)/√sines2, clamped; 1 where the azimuth is
/// undefined (a view or the sun at the zenith). Written as a select (both
/// sides computed) so that four views run four wide.
#[inline]
pub(crate) fn cos_phi_from(sines2: f32, nu: f32, mu: f32, mu_s: f32) -> f32 {
    let c = ((nu - mu * mu_s) / sines2.sqrt()).clamp(-1.0, 1.0);
    if sines2 > 1e-12 { c } else { 1.0 }
}

/// A constituent's phase function (its [`PhaseKind`] code as stored in
/// the phases section) at scattering cosine `nu`, sr⁻¹.
#[inline(always)]
pub(crate) fn phase_value(code: u32, g: f32, nu: f32) -> f32 {
    const RAYLEIGH: u32 = PhaseKind::Rayleigh as u32;
    const HENYEY_GREENSTEIN: u32 = PhaseKind::HenyeyGreenstein as u32;
    const CORNETTE_SHANKS: u32 = PhaseKind::CornetteShanks as u32;
    const ISOTROPIC: u32 = PhaseKind::Isotropic as u32;
    match code {
        RAYLEIGH => phase::rayleigh(nu),
        HENYEY_GREENSTEIN => phase::henyey_greenstein(g, nu),
        CORNETTE_SHANKS => phase::cornette_shanks(g, nu),
        ISOTROPIC => phase::isotropic(),
        _ => 0.0,
    }
}

/// The per-query part of the sky tables' coordinates, shared by all of
/// them (cancellation-free in f32: r² − R² as (r − R)(r + R), the near
/// roots through their conjugates).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SkyGeometry {
    /// Bruneton's a(μ_s) on the sun axis, before the table's 1/A.
    pub(crate) sun_a: f32,
    /// ρ = √(r² − R²), m.
    pub(crate) rho: f32,
    /// Whether the view ray meets the ground.
    pub(crate) ground: bool,
    /// Position within the ray's half of the view axis, [0, 1].
    pub(crate) view_x: f32,
    pub(crate) cos_phi: f32,
}
