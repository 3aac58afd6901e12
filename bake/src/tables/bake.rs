//! The bake pipeline: scene → tables → sections, timed per stage.

use super::derived;
use super::fold::{Channels, Fold};
use super::ms::{self, MsSizes};
use super::shadow::ShadowTable;
use super::sky::{self, SkyDomain, SkySizes};
use crate::physics::atmosphere::Atmosphere;
use serde::Serialize;
use serde_json::json;
use skytables_formats::layout::{Axis, AxisMapping, ChannelLayout, SectionKind};
use skytables_formats::mapping;

use crate::physics::spectrum::ColourFold;
pub use crate::writers::skytab::{SectionData, Storage};
use skytables_formats::spec::{AerialTag, PhaseKind, SPECTRAL_CHANNEL_FIELDS};
use std::time::Instant;

/// What the bake must cover (DESIGN.md: "a bake models no more than its
/// scene needs").
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Scene {
    /// Highest viewer altitude tabulated, m (viewers above it, including
    /// space, are handled by moving them to it along their ray).
    pub max_altitude_m: f64,
    /// Lowest sun elevation tabulated, degrees (negative: below the horizon).
    pub min_sun_elevation_deg: f64,
    /// Longest aerial-perspective distance, m.
    pub fog_distance_m: f64,
    /// Stop adding scattering orders when the ones left out would add less
    /// than this fraction of the total in each of CIE X, Y and Z
    /// ([`crate::tables::ms::Convergence`]).
    pub tolerance: f64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            max_altitude_m: 100_000.0,
            // Astronomical twilight's end (session 15, issue 16; was −10°).
            min_sun_elevation_deg: -18.0,
            fog_distance_m: 100_000.0,
            tolerance: 1e-3,
        }
    }
}

/// Highest camera altitude the aerial-perspective tables cover, m.
pub const FOG_MAX_ALTITUDE_M: f64 = 20_000.0;

/// Table resolutions.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Resolution {
    /// Shadow table nodes per axis (odd).
    pub shadow: u32,
    /// Single-scattering sky tables.
    pub sky: SkySizes,
    /// Multiple-scattering sky table.
    pub sky_multiple: SkySizes,
    /// The multiple-scattering field.
    pub ms: MsSizes,
    /// Transmittance table (radius, μ).
    pub transmittance: (u32, u32),
    /// Aerial-perspective tables.
    pub aerial: super::aerial::AerialSizes,
    /// Segment optical-depth table (fog transmittance).
    pub segment: super::aerial::SegmentSizes,
    /// Segment columns (format 1.3: long segments' transmittance, read
    /// once per 100 km piece, so coarser than the segment table).
    pub columns: super::aerial::SegmentSizes,
    /// Where single scattering takes the sun's attenuation from.
    pub sun_columns: SunColumns,
    /// Spectral sampling of the bake: this many equal wavelength bins over
    /// the atmosphere's span ([`Atmosphere::resampled`]); 0 keeps the
    /// atmosphere's own samples.
    pub spectral_bins: u32,
    /// Whether the multiple sky table's sun axis has nodes added near the
    /// zenith ([`AxisMapping::SunCosineZenith`], haze: [`Self::for_aerosol`]),
    /// not Bruneton's alone.
    pub multiple_sun_zenith: bool,
    /// The multiple sky table's azimuth core c, the half angle's sine
    /// where its nodes turn from quadratic to linear in φ
    /// ([`AxisMapping::AzimuthCore`], haze: [`Self::for_aerosol`]); `None`
    /// for nodes uniform in cos φ.
    pub multiple_azimuth_core: Option<f64>,
    /// The aerial tables' azimuth core c ([`AxisMapping::AzimuthCore`],
    /// format 1.8; [`AERIAL_AZIMUTH_CORE_DEG`]); `None` for nodes uniform
    /// in cos φ.
    pub aerial_azimuth_core: Option<f64>,
}

/// The half angle (degrees) whose sine is the core of the aerial tables'
/// azimuth axis ([`AxisMapping::AzimuthCore`], format 1.8): with 4 nodes
/// at 0, 56, 96 and 180° from the sun's azimuth (uniform in cos φ: 0,
/// 71, 109, 180°). At a low sun the fog toward the sun changes fastest
/// with the azimuth. Measured on the default bake (2026-12-25), the fog
/// horizon set (240 segments, in-scatter Y median / p90 / worst) and the
/// 90 standard segments (median / p90 / worst):
/// - uniform in cos φ: 1.04 / 8.09 / 20.4 %; 0.61 / 1.50 / 2.0 %;
/// - core 8° (0, 48, 90, 180°): 0.91 / 7.38 / 16.8 %; 0.67 / 1.50 / 2.0 %;
/// - core 20°: 0.94 / 7.51 / 16.1 %; 0.63 / 1.37 / 2.0 %;
/// - 8 azimuths uniform in cos φ (+9.7 MB, over the 32 MiB budget):
///   0.75 / 6.44 / 16.2 %.
///
/// `earth-hazy`'s 90 segments (day) are unchanged (2.77 → 2.86 % median).
pub const AERIAL_AZIMUTH_CORE_DEG: f64 = 20.0;

/// The half angle (degrees) whose sine is the core of a hazy bake's
/// multiple sky table's azimuth axis ([`AxisMapping::AzimuthCore`],
/// format 1.7; [`Resolution::for_aerosol`]): the nodes turn from
/// quadratic to linear in φ about 16° from the sun's azimuth. At 8 nodes
/// they are at 0, 26, 43, 59, 77, 97, 122 and 180° (uniform in cos φ: 0,
/// 44, 65, 82, 98, 115, 136, 180°).
///
/// Measured (session 22): the light scattered twice about a low sun
/// peaks within 30° of its azimuth. `earth-hazy`'s scan near a sun 0.5°
/// and 2° up (`docs/data/earth-hazy-low-sun-scan.csv`) was +4 to +23 %
/// at 25° from the sun's azimuth (order 2 +19 to +41 %); its median /
/// p90 / worst 2.01 / 14.1 / 23.8 → 1.24 / 2.52 / 3.18 %. Uniform in
/// sin(φ/2) (no core): 5.5 % worst, but the probes within 8° of a low sun
/// 2–3 points lower (the sky goes as a − bφ² there, exact on this axis's
/// first interval). Cores of 3°, 5° and 12°: scan worst 3.41, 3.57 and
/// 4.17 %. Day median / p99 (`scripts/aerosol-loads.sh`): `earth-hazy`
/// 0.68 / 4.62 → 0.67 / 3.84 %, aerosol × 10 0.66 / 2.23 → 0.65 / 2.37,
/// τ 0.5 0.72 / 1.94 → 0.74 / 2.22, τ 1 0.76 / 2.78 → 0.82 / 3.24, τ 2
/// 0.73 / 3.78 → 0.73 / 5.58 %: τ 2's worst probe, the ground's horizon
/// 38° from a sun 35° up, is −5.1 % with 16 azimuths uniform in cos φ
/// as well (the field's orders ≥ 3 there; 8 such azimuths read −2.7 % by
/// interpolating past it).
pub const MULTIPLE_AZIMUTH_CORE_DEG: f64 = 8.0;

/// The source of the sun's column densities in the single-scattering sky
/// tables (issue 5's ablation; everything else uses the shadow table).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum SunColumns {
    /// The paper's summed shadow table over (r_c, z) (§4.2).
    #[default]
    ShadowTable,
    /// A table over the ray's (r, μ) (Bruneton and Neyret 2008) with
    /// these node counts, read bilinearly.
    RMu {
        /// Radius nodes.
        radius: u32,
        /// Zenith cosine nodes.
        mu: u32,
    },
}

/// The order limit of a bake that asks for convergence: enough for an
/// aerosol optical depth of 2 at the default tolerance (issue 19 measured
/// the orders each load needs; docs/accuracy.md).
pub const DEFAULT_MAX_ORDER: u32 = 40;

/// Forward-peaked vertical optical depth above which a bake uses the
/// finer angular resolution of [`Resolution::for_aerosol`]: four times the
/// clear `earth` sky's 0.005 (its aerosol × 10, 0.05, and `earth-hazy`'s
/// 0.44 are above it).
pub const HAZE_OPTICAL_DEPTH: f64 = 0.02;

/// Haze's field lines: twice the lines per direction's cell in both sets,
/// and the kernels that keep the phase function's mean cosine on late
/// rings of at least 12 sectors.
fn haze_lines(ms: &mut MsSizes) {
    ms.lines_per_direction *= 2;
    ms.late_lines_per_direction *= 2;
    // Kernel rows that keep the aerosol's mean cosine, on late
    // rings of at least 12 sectors (session 25, docs/accuracy.md
    // "Session 25"). Day median / p99 (scripts/aerosol-loads.sh):
    // τ 2 0.76 / 4.75 → 0.92 / 3.42 %, τ 1 0.82 / 3.24 → 0.86 /
    // 3.55 %, τ 0.5 0.76 / 2.22 → 0.56 / 2.27 %, aerosol × 10 0.65
    // / 2.37 → 0.61 / 2.36 %, `earth-hazy` 0.67 / 3.83 → 0.57 /
    // 3.82 %; its low-sun scan 1.24 / 2.48 / 3.24 → 1.31 / 2.58 /
    // 3.04 % (median / p90 / worst). The kept mean alone, on the 4
    // and 7 sectors of the lowest rings, took that scan's worst to
    // 6.03 % (25° from a sun 2° up, at the 7-sector ring's edge
    // ±26°); 8 late lines per direction (200) with the mean kept
    // left τ 2 at 4.53 %. The late lines go 104 → 170 per sun
    // node: about 1.2–1.4× the late orders' time.
    ms.first_moment_kernels = true;
    ms.late_ring_min_sectors = 12;
}

/// The vertical scattering optical depth, at the atmosphere's middle
/// wavelength sample, of its constituents whose phase function peaks
/// forward (Henyey–Greenstein or Cornette–Shanks with g ≥ 0.5: aerosol),
/// dimensionless.
pub fn forward_peaked_depth(atm: &Atmosphere) -> f64 {
    peaked_depth(atm, 0.5)
}

/// Vertical scattering optical depth above which a constituent with a
/// sharp forward peak (g ≥ [`SHARP_PEAK_G`]: fog and cloud droplets)
/// doubles the source table's directions ([`Resolution::for_aerosol`]).
pub const SHARP_PEAK_OPTICAL_DEPTH: f64 = 1e-3;

/// Asymmetry from which a forward peak is sharp: 1 − g rad wide, under
/// 6° (a quarter of the default source table's spacing near the sun).
pub const SHARP_PEAK_G: f64 = 0.9;

/// The vertical scattering optical depth (middle wavelength sample) of the
/// constituents whose Henyey–Greenstein or Cornette–Shanks asymmetry is at
/// least `g_min`, dimensionless.
fn peaked_depth(atm: &Atmosphere, g_min: f64) -> f64 {
    use crate::physics::phase::Phase;
    let w = atm.wavelengths.len() / 2;
    let ground = glam::DVec3::new(0.0, 0.0, atm.planet_radius_m);
    let columns = crate::physics::optics::column_densities(
        atm,
        ground,
        glam::DVec3::Z,
        0.0,
        atm.top_radius_m - atm.planet_radius_m,
    );
    atm.species
        .iter()
        .zip(&columns)
        .filter(|(s, _)| {
            matches!(s.phase, Phase::HenyeyGreenstein { g } | Phase::CornetteShanks { g } if g >= g_min)
        })
        .map(|(s, c)| s.scattering_per_m.get(w).copied().unwrap_or(0.0) * c)
        .sum()
}

impl Resolution {
    /// This resolution fitted to a scene: the sky tables' radius nodes
    /// scale with the part of the radius axis the scene uses (uniform in
    /// ρ = √(r² − R²)), so a 0–15 km flight scene keeps the node spacing of
    /// the full bake with 40 % of the nodes; the sun axes (the sky
    /// tables' and the aerial tables') keep the full bake's node spacing
    /// over the scene's suns.
    pub fn fitted(mut self, atm: &Atmosphere, scene: &Scene) -> Self {
        let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
        let r_max = (rg + scene.max_altitude_m).clamp(rg + 1.0, rt);
        let frac = ((r_max * r_max - rg * rg) / (rt * rt - rg * rg)).sqrt();
        let scale = |n: u32, min: u32| ((n as f64 * frac).ceil() as u32).clamp(min.min(n), n);
        self.sky.radius = scale(self.sky.radius, 8);
        self.sky_multiple.radius = scale(self.sky_multiple.radius, 6);
        // The sun axes likewise: the part of the full bake's sun axis (from
        // its lowest sun) that the scene's suns use, in the axis's own
        // coordinate (Bruneton's, dense near the horizon).
        let cos_of = |elevation_deg: f64| (90.0 - elevation_deg).to_radians().cos().min(0.0);
        let full_min = cos_of(Scene::default().min_sun_elevation_deg);
        let scene_min = cos_of(scene.min_sun_elevation_deg);
        if scene_min > full_min {
            let used = 1.0 - mapping::sun_coord(2, rg, rt, full_min, scene_min);
            let scale_sun =
                |n: u32| ((1.0 + (n - 1) as f64 * used).ceil() as u32).clamp(8.min(n), n);
            self.sky.sun = scale_sun(self.sky.sun);
            self.sky_multiple.sun = scale_sun(self.sky_multiple.sun);
            self.aerial.sun = scale_sun(self.aerial.sun);
        }
        self.for_aerosol(atm)
    }

    /// This resolution for the atmosphere's aerosol load: where the
    /// forward-peaked constituents' vertical optical depth
    /// ([`forward_peaked_depth`]) exceeds [`HAZE_OPTICAL_DEPTH`], the
    /// multiple scattering's source table gets twice the directions in
    /// each axis and the multiple sky table twice the view nodes. In haze
    /// the light scattered two and more times keeps the forward peak's
    /// sharpness: `earth-hazy`'s day p99 fell from 16 % to 8 % with both
    /// (the multiple table's 24 sky nodes leave one node between the
    /// zenith and 46° from it at the ground; the source table's 16 × 8
    /// directions are 30° apart at the zenith), while the clear sky moves
    /// by 0.1 points and would bake 4 s longer.
    ///
    /// Haze also doubles the field's lines per cell (both sets) and gives
    /// the multiple sky table half again its radius nodes, up to the
    /// field's (session 8; since session 17 the default has the 24 haze
    /// had, and haze gives it back its 8 azimuths;
    /// bisecting `--resolution large` on `earth-hazy`'s probes, day p99:
    /// 14.4 % at the default; 6.8 % with the lines doubled, 8.6 % with only
    /// the late lines doubled, 10.3 % with only the sky table's radius
    /// nodes, 10.2 % with the field's sun nodes 30 → 56, 13.2 % with its
    /// radius nodes 24 → 32, 15 % with twice the steps; 5.6 % with the
    /// lines and the table's radius nodes and the source azimuth uniform
    /// in the angle, the tables as baked. An optical depth of 2 then
    /// bakes in about twice the default's time.)
    ///
    /// Haze also gives the fog tables twice their camera radii (aerial
    /// in-scatter) and four times (segment transmittance): the aerosol's
    /// 1.2 km scale height falls between the ρ-uniform radius nodes
    /// (session 11, docs/where-methods-fail.md "Fog beyond the ground").
    ///
    /// A sharp forward peak (g ≥ [`SHARP_PEAK_G`] above
    /// [`SHARP_PEAK_OPTICAL_DEPTH`]) doubles the source table's directions
    /// even in thin air: the light it scatters a second time stays within
    /// a degree or two of the sun, which 16 × 8 directions cannot hold
    /// (measured on `docs/data/stability-g099.toml`, the sky 8° from the
    /// sun: +5.1 % at 16 × 8, +2.5 % at 32 × 16, +1.4 % at 64 × 32; the
    /// multiple table's view nodes did not matter there).
    pub fn for_aerosol(mut self, atm: &Atmosphere) -> Self {
        let haze = forward_peaked_depth(atm) > HAZE_OPTICAL_DEPTH;
        if haze || peaked_depth(atm, SHARP_PEAK_G) > SHARP_PEAK_OPTICAL_DEPTH {
            self.ms.source_mu *= 2;
            self.ms.source_azimuth *= 2;
        }
        if haze {
            // The light scattered more than once keeps haze's forward peak
            // about the sun, and Bruneton's sun axes (the field's and the
            // multiple table's) span the sun from about 42° from the zenith
            // to the zenith in one interval: both get
            // [`mapping::ZENITH_SUN_NODES`] more inside it. Measured on a
            // ground viewer 63° from the zenith under a sun 20° from it,
            // optical depth 1: −10.6 % toward the sun (azimuth 50°) and
            // +26 % away from it (150°) with neither; either alone moved
            // them by under 3 points; both: +0.2 and +7.4 %
            // (docs/accuracy.md, session 20).
            self.ms.zenith_sun = mapping::ZENITH_SUN_NODES;
            self.sky_multiple.sun += mapping::ZENITH_SUN_NODES;
            self.multiple_sun_zenith = true;
            // The field's lines place their march nodes half by their
            // optical depth (as the single sky tables' rays do): the
            // quadratic nodes of a line from the ground leave the
            // aerosol's 1.2 km scale height to two or three of them. Day
            // median / p99 (scripts/aerosol-loads.sh, session 20): τ 2
            // 1.30 / 9.12 → 1.11 / 6.20 % (the ground's horizon 38° from a
            // sun 35° up −9.1 → −6.2 %, as 24 late steps instead of 12
            // gave, at no cost), τ 1 1.05 → 0.85 % median, `earth-hazy`
            // 0.79 → 0.63 %; its twilight median 1.17 → 1.33 %. Not in the
            // clear sky: `earth`'s twilight median 0.95 → 1.34 %.
            self.ms.depth_spread_lines = true;
            // The field's lowest 4 radius intervals (the ground to 3 km:
            // nodes at 0.19, 0.75, 1.7 and 3.0 km) split at their ρ
            // midpoint, in the field only ([`MsSizes::split_radius`]): the
            // aerosol's 1.2 km scale height fell between its nodes. Day
            // median / p99 (scripts/aerosol-loads.sh, session 21): τ 2
            // 1.11 / 6.20 → 0.76 / 3.48 % (the ground's horizon 38° from a
            // sun 35° up −6.2 → −2.7 %), τ 1 0.85 / 5.51 → 0.73 / 4.18 %,
            // τ 0.5 0.51 / 3.05 → 0.74 / 2.56 %, `earth-hazy` 0.63 / 4.40 →
            // 0.64 / 4.52 %. 2 intervals: τ 2 p99 3.96 %, τ 1 5.52 %; 6: τ 2
            // 3.80 %, τ 1 4.28 %. 32 uniform nodes instead (session 20): τ 2
            // 4.72 %, τ 1 4.83 %, and the file's field axes change.
            self.ms.split_radius = 4;
            // The source table's azimuths crowd toward the sun's: φ = π (u
            // + u²)/2, 6° apart there at 16 nodes, 18° opposite (uniform:
            // 12°). The light scattered twice about a low sun peaks within
            // a few degrees of its azimuth: τ 1, 1 km, 4° from a sun 10°
            // up, the field's order-2 source 0.91–0.95× a direct integral
            // along the view ray, 0.95–0.98× with these nodes (32 uniform
            // nodes: 0.95–0.99×, at twice the source's time). Day median /
            // p99 (scripts/aerosol-loads.sh, session 21): τ 2 0.76 / 3.48
            // → 0.73 / 3.38 %, τ 1 0.73 / 4.18 → 0.72 / 4.01 %, τ 0.5
            // 0.74 / 2.56 → 0.69 / 2.49 %, aerosol × 10 0.65 / 2.39 →
            // 0.64 / 1.99 %, `earth-hazy` 0.64 / 4.52 → 0.64 / 4.60 %.
            // φ = π u² (0.96–0.99×): τ 2 p99 4.05 % (18° apart at 100°).
            self.ms.sun_dense_source_azimuth = true;
            self.sky_multiple.view *= 2;
            // Half again the multiple table's radius nodes (36 for the
            // default's 24), and 8 azimuths (the default's 6 cost
            // `earth-hazy`'s day p99 5.10 → 7.46 %, τ 0.5 5.51 → 8.13 %:
            // the forward peak's light scattered again keeps its azimuth).
            // The radius nodes: τ 1, 1 km, 4° from a sun 10° up, 8.7° above
            // the horizon, was −3.9 % (orders ≥ 2 −9 %) between the nodes
            // at 0.76 and 1.71 km, where the tables were within 1 % (order
            // 2 +0.7 and −2.1 %); 36 nodes −2.6 %, 48 −1.7 %. Day median /
            // p99 with 36 (scripts/aerosol-loads.sh, session 21): τ 1 0.72
            // / 4.01 → 0.76 / 2.78 %, τ 0.5 0.69 / 2.49 → 0.72 / 1.94 %, τ 2
            // 0.73 / 3.38 → 0.73 / 3.78 %, aerosol × 10 0.64 / 1.99 → 0.66 /
            // 2.23 %, `earth-hazy` 0.64 / 4.60 → 0.68 / 4.62 %; +4.3 MiB,
            // half again the gather's time. (Session 17, before the field's
            // fixes since, half again of 24 was worse for τ 2.)
            self.sky_multiple.radius = self.sky_multiple.radius * 3 / 2;
            self.sky_multiple.azimuth = self.sky_multiple.azimuth * 4 / 3;
            // The azimuths crowd toward the sun's about a core
            // (MULTIPLE_AZIMUTH_CORE_DEG has the measurements).
            self.multiple_azimuth_core = Some(MULTIPLE_AZIMUTH_CORE_DEG.to_radians().sin());
            haze_lines(&mut self.ms);
            // The fog's camera radius axis (uniform in ρ: nodes at 0,
            // 0.41, 1.63, 3.67 km with 8) interpolates an in-scatter that
            // falls with the aerosol's 1.2 km scale height: measured on the
            // 90 fog segments of `earth-hazy`, 9.6 % median against the
            // Monte Carlo with 8 nodes, 5.9 % with 16 (+8 MiB, +0.2 s).
            self.aerial.radius *= 2;
            // And half again the fog's azimuths: the light scattered two
            // and more times keeps the aerosol's forward peak (the 90
            // segments of `earth-hazy` against the Monte Carlo, all
            // orders, p90: 10.2 % with 4 azimuths, 8.7 % with 6).
            self.aerial.azimuth = self.aerial.azimuth * 3 / 2;
            // The fog's transmittance (the segment table) has the same
            // radius axis: `earth-hazy`'s 90 segments, Y transmittance
            // median against the direct integration, 0.75 % with 12 radii,
            // 0.37 % with 24, 0.27 % with 36, 0.094 % with 48 (+1 MiB,
            // +0.6 s; the clear sky's 12 give 0.052 %). The worst segments
            // left are transmittances below 10⁻⁵.
            self.segment.radius *= 4;
            self.columns.radius *= 4;
        }
        self
    }

    /// Small tables: previews and tests (about a second to bake).
    pub fn small() -> Self {
        Resolution {
            shadow: 257,
            sky: SkySizes {
                sun: 16,
                radius: 16,
                view: 48,
                azimuth: 6,
                steps: 24,
            },
            sky_multiple: SkySizes {
                sun: 8,
                radius: 8,
                view: 24,
                azimuth: 4,
                steps: 16,
            },
            ms: MsSizes {
                radius: 12,
                sun: 20,
                zenith_sun: 0,
                split_twilight_sun: false,
                split_radius: 0,
                source_mu: 8,
                source_azimuth: 4,
                sun_dense_source_azimuth: false,
                late_ring_min_sectors: crate::tables::ms::RING_MIN_SECTORS,
                first_moment_kernels: false,
                steps: 16,
                late_steps: 8,
                directions: 8,
                lines_per_direction: 4,
                late_lines_per_direction: 2,
                max_order: DEFAULT_MAX_ORDER,
                depth_spread_lines: false,
            },
            transmittance: (32, 128),
            aerial: super::aerial::AerialSizes {
                sun: 16,
                radius: 4,
                view: 16,
                azimuth: 4,
                distance: 8,
                substeps: 2,
            },
            segment: super::aerial::SegmentSizes {
                radius: 8,
                end: 16,
                distance: 16,
            },
            columns: super::aerial::SegmentSizes {
                radius: 8,
                end: 12,
                distance: 8,
            },
            sun_columns: SunColumns::ShadowTable,
            spectral_bins: 0,
            multiple_sun_zenith: false,
            multiple_azimuth_core: None,
            aerial_azimuth_core: Some(AERIAL_AZIMUTH_CORE_DEG.to_radians().sin()),
        }
    }

    /// Large tables: more nodes everywhere (slower, bigger, more accurate).
    pub fn large() -> Self {
        let mut r = Resolution::default();
        r.sky.sun = 48;
        r.sky.radius = 48;
        r.sky.view = 128;
        r.sky.steps = 56;
        r.sky_multiple.sun = 24;
        r.sky_multiple.radius = 24;
        r.sky_multiple.view = 64;
        r.ms.radius = 32;
        r.ms.sun = 56;
        r.ms.lines_per_direction = 8;
        r.ms.late_lines_per_direction = 4;
        r.ms.late_steps = 24;
        r.spectral_bins = 0;
        r
    }
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution {
            // 449² (was 513²; day, twilight, fog-horizon sets within 0.05
            // points, session 15), 440² (session 17), 400² (session 18;
            // the fog sets and the day unchanged): room for the sun axes,
            // the multiple table's radii and the single tables' 7th azimuth.
            shadow: 400,
            // The sun axes reach 18° below the horizon (session 15): 39
            // nodes keep the 0.8–0.9° spacing near the horizon. 7 azimuths
            // (session 18; 6 since session 15, 8 before): a node across
            // the sun, where 6 left the 100 km limb −5.2 % and single
            // scattering across a sun 8° below −63 % (docs/where-methods-
            // fail.md "The low sun from altitude"); 8 do not fit in 32 MiB.
            sky: SkySizes {
                sun: 39,
                radius: 32,
                view: 96,
                azimuth: 7,
                steps: 32,
            },
            // 24 × 6 (was 16 × 8): day p99 2.28 % (docs/accuracy.md, s. 17).
            sky_multiple: SkySizes {
                sun: 36,
                radius: 24,
                view: 48,
                azimuth: 6,
                steps: 24,
            },
            ms: default_field_sizes(),
            transmittance: (64, 256),
            aerial: super::aerial::AerialSizes {
                // Measured (docs/where-methods-fail.md "Fog at sunset"):
                // single scattering on the 100 horizon-set segments within
                // 100 km against the quadrature, linear tables, p90 / worst:
                // 12 sun nodes 20 % / +1020 % (a node each side of the
                // shadow's edge), 24 nodes 5.6 % / +229 %, 27 nodes 5.7 % /
                // +79 %, 32 nodes 5.5 % / +49 %. 27 nodes with 4 azimuths
                // keep the file within 32 MiB; 4 azimuths instead of 6 left
                // the clear sky's fog unchanged (the 90 segments against
                // the Monte Carlo, all orders: median 0.95 → 0.88 %, worst
                // 7.3 %). Haze keeps 6 ([`Resolution::for_aerosol`]).
                // 33 to −18° (session 15; was 27 to −10°): the same
                // 1.0° near the horizon. The fog horizon set's in-scatter Y
                // median / p90 1.54 / 12.5 → 1.28 / 11.2 %, the sun 85–92°
                // 2.65 → 1.88 % by median; 31 nodes: 1.62 / 15.4 %.
                sun: 33,
                radius: 8,
                view: 16,
                azimuth: 4,
                distance: 12,
                substeps: 4,
            },
            segment: super::aerial::SegmentSizes {
                radius: 12,
                end: 48,
                distance: 48,
            },
            // Measured (docs/where-methods-fail.md "Fog at sunset and to
            // the horizon"): the horizon set's transmittance beyond 100 km.
            columns: super::aerial::SegmentSizes {
                radius: 12,
                end: 24,
                distance: 16,
            },
            // Measured (docs/evaluation.md): as accurate as the paper's
            // shadow table for single scattering, 10 % faster to bake.
            sun_columns: SunColumns::RMu {
                radius: 64,
                mu: 256,
            },
            // Measured (docs/evaluation.md): 15 bins of 27 nm are as
            // accurate against the 41-wavelength reference as the 41
            // samples themselves, and bake in two thirds of the time.
            spectral_bins: 15,
            multiple_sun_zenith: false,
            multiple_azimuth_core: None,
            aerial_azimuth_core: Some(AERIAL_AZIMUTH_CORE_DEG.to_radians().sin()),
        }
    }
}

/// The multiple-scattering field's default sizes ([`Resolution::default`]).
fn default_field_sizes() -> MsSizes {
    MsSizes {
        radius: 24,
        // Bruneton's sun mapping: at 30 nodes the last interval
        // spanned the sun from 41° from the zenith to the zenith,
        // which blurred the hazy aureole of S′ (τ 2, 32° from the
        // sun 40° up: −11 %); 38 nodes take that probe to −2 % and
        // the twilight medians of `earth` 2.10 → 1.45 % and
        // `earth-hazy` 3.18 → 1.57 %, for 14 % more field time
        // (docs/accuracy.md, sessions 9 and 10).
        sun: 38,
        zenith_sun: 0,
        // Measured: see [`crate::tables::ms::TWILIGHT_SPLIT_ELEVATION_DEG`].
        split_twilight_sun: true,
        split_radius: 0,
        source_mu: 16,
        source_azimuth: 8,
        sun_dense_source_azimuth: false,
        late_ring_min_sectors: crate::tables::ms::RING_MIN_SECTORS,
        first_moment_kernels: false,
        // Measured: 12 steps from order 3 on keep the day median
        // (0.63 % against 0.61 %), p99 (2.67 %) and twilight
        // (1.55 %) of 24, 30 % faster per order.
        steps: 24,
        late_steps: 12,
        directions: 26,
        lines_per_direction: 4,
        late_lines_per_direction: 2,
        max_order: DEFAULT_MAX_ORDER,
        depth_spread_lines: false,
    }
}

/// All bake settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BakeSettings {
    /// The scene.
    pub scene: Scene,
    /// Resolutions.
    pub resolution: Resolution,
    /// Output channels.
    #[serde(serialize_with = "channels_name")]
    pub channels: Channels,
    /// Storage precision of the grid tables.
    pub storage: Storage,
}

fn channels_name<S: serde::Serializer>(c: &Channels, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(c.name())
}

/// Serialises a finished bake with the storage precision it asked for.
pub fn encode_baked(baked: &Baked) -> Vec<u8> {
    crate::writers::skytab::encode_with(&baked.sections, &baked.description, baked.storage)
}

/// A finished bake.
pub struct Baked {
    /// Sections in file order (metadata first).
    pub sections: Vec<SectionData>,
    /// (stage, seconds).
    pub stage_seconds: Vec<(String, f64)>,
    /// Share of each scattering order in the voxels' radiance, by luminance.
    pub order_shares: Vec<f64>,
    /// Seconds spent on each order of the voxel field (not in the file).
    pub order_seconds: Vec<f64>,
    /// How the scattering orders ended (a caller must not ship a field
    /// whose orders grew; [`ms::Convergence`]).
    pub convergence: ms::Convergence,
    /// The canonical description (the metadata JSON).
    pub description: String,
    /// Storage precision requested.
    pub storage: Storage,
}

/// The canonical, deterministic description of an atmosphere (its resolved
/// values at the bake's wavelengths).
pub fn describe_atmosphere(atm: &Atmosphere) -> serde_json::Value {
    json!({
        "name": atm.name,
        "planet_radius_m": atm.planet_radius_m,
        "top_radius_m": atm.top_radius_m,
        "wavelengths_nm": atm.wavelengths.centers_nm,
        "wavelength_bin_edges_nm": atm.wavelengths.edges_nm,
        "ground_albedo": atm.ground_albedo,
        "sun_irradiance_w_m2_nm": atm.sun_irradiance,
        "sun_angular_radius_rad": atm.sun_angular_radius_rad,
        "species": atm.species.iter().map(|s| json!({
            "name": s.name,
            "phase": s.phase,
            "density": &s.density,
            "scattering_per_m": s.scattering_per_m,
            "absorption_per_m": s.absorption_per_m,
        })).collect::<Vec<_>>(),
    })
}

/// The phases section's fields of a phase function: its kind
/// ([`PhaseKind`], stored as f32) and its asymmetry g.
pub fn phase_code(p: &crate::physics::phase::Phase) -> (f32, f32) {
    use crate::physics::phase::Phase;
    let (kind, g) = match *p {
        Phase::Rayleigh => (PhaseKind::Rayleigh, 0.0),
        Phase::HenyeyGreenstein { g } => (PhaseKind::HenyeyGreenstein, g as f32),
        Phase::CornetteShanks { g } => (PhaseKind::CornetteShanks, g as f32),
        Phase::Isotropic => (PhaseKind::Isotropic, 0.0),
        Phase::None => (PhaseKind::None, 0.0),
    };
    (kind as u32 as f32, g)
}

fn index_axis(count: u32) -> Axis {
    Axis {
        count,
        mapping: AxisMapping::Index,
        lo: 0.0,
        hi: (count.max(1) - 1) as f64,
    }
}

/// The bake's stages in order, each timed into `laps`: the summed shadow
/// table (paper §4.2), single scattering (eq. 1–3), the voxel field of
/// all orders (§5, eqs. 6–8), the multiple sky table's gather, the
/// transmittance, irradiance and voxel tables, the fog tables.
fn compute(
    atm: &Atmosphere,
    settings: &BakeSettings,
    domain: &SkyDomain,
    fold: &Fold,
    progress: &mut dyn FnMut(&str),
    laps: &mut Laps,
) -> (Tables, ms::MsField) {
    let res = settings.resolution;
    let (rg, max_r, mu_s_min) = (atm.planet_radius_m, domain.max_radius_m, domain.mu_s_min);
    let (stages, timer) = (&mut laps.stages, &mut laps.timer);
    let lap = |name: &str, stages: &mut Vec<(String, f64)>, timer: &mut Instant| {
        stages.push((name.to_string(), timer.elapsed().as_secs_f64()));
        *timer = Instant::now();
    };
    progress("summed shadow table");
    let shadow = ShadowTable::build(atm, res.shadow, res.shadow);
    lap("summed shadow table", stages, timer);

    let single = match res.sun_columns {
        SunColumns::ShadowTable => {
            progress("single scattering");
            sky::precompute_single(atm, &shadow, domain, &res.sky, fold)
        }
        SunColumns::RMu { radius, mu } => {
            progress("(r, mu) column table");
            let t = super::rmu::RMuColumns::build(atm, radius.max(2), mu.max(2));
            lap("(r, mu) column table", stages, timer);
            progress("single scattering");
            sky::precompute_single_with(atm, &|y, s| t.columns(y, s), domain, &res.sky, fold)
        }
    };
    lap("single scattering (sky table)", stages, timer);

    progress("multiple scattering");
    let field = ms::precompute_multiple(atm, &shadow, res.ms, settings.scene.tolerance);
    lap("multiple scattering (voxels, all orders)", stages, timer);

    progress("multiple-scattering sky table");
    let sky_ms = derived::precompute_sky_multiple(
        atm,
        &shadow,
        &field,
        &multiple_domain(domain, &res),
        &res.sky_multiple,
        fold,
    );
    lap("multiple scattering (sky table gather)", stages, timer);

    progress("aerial perspective");
    // Fog is for cameras looking at terrain: the aerial tables cover camera
    // altitudes up to 20 km (or the scene's maximum if lower).
    let fog_max_r = max_r.min(rg + FOG_MAX_ALTITUDE_M);
    let aerial = super::aerial::precompute_aerial(
        atm,
        &shadow,
        &field,
        res.aerial,
        res.aerial_azimuth_core,
        mu_s_min,
        fog_max_r,
        settings.scene.fog_distance_m.max(1.0),
        fold,
    );
    let fog_distance_m = settings.scene.fog_distance_m.max(1.0);
    let (segment_depth, segment_axes) =
        super::aerial::precompute_segment_depth(atm, res.segment, fog_max_r, fog_distance_m, fold);
    let (segment_columns, columns_axes) =
        super::aerial::precompute_segment_columns(atm, res.columns, fog_max_r, fog_distance_m);
    lap("aerial perspective", stages, timer);

    // The gather and the fog have read the field's sources on every sun
    // node; the file's field sections take Bruneton's.
    let field = field.on_file_nodes();
    progress("transmittance and irradiance");
    let (tr_r, tr_mu) = res.transmittance;
    let transmittance = derived::precompute_transmittance(atm, &shadow, tr_r, tr_mu, fold);
    let (direct, diffuse) = derived::precompute_irradiance(atm, &shadow, &field, fold);
    let (voxels, voxel_dirs) = derived::voxel_tables(atm, &field, fold);
    lap("transmittance, irradiance, voxels", stages, timer);

    let tables = Tables {
        shadow,
        single,
        sky_ms,
        transmittance,
        direct,
        diffuse,
        voxels,
        voxel_dirs,
        aerial,
        segment_depth,
        segment_columns,
        segment_axes,
        columns_axes,
    };
    (tables, field)
}

/// The multiple sky table's domain: the single tables' with the ground's
/// sun axis. The single tables' sun axis is measured from each viewer's
/// horizon because single scattering near the viewer switches off where
/// the sun sets for that altitude; the light scattered more than once has
/// no such edge, and the horizon axis measured no better for it (session
/// 16, twilight medians: `earth` 1.41 → 1.38 %, `earth-hazy` 1.91 → 1.89,
/// aerosol × 10 2.81 → 2.41, but τ 1 1.42 → 1.60 and τ 2 2.76 → 2.96 %).
fn multiple_domain(d: &SkyDomain, res: &Resolution) -> SkyDomain {
    SkyDomain {
        sun_mapping: match res.multiple_sun_zenith {
            true => AxisMapping::SunCosineZenith,
            false => AxisMapping::SunCosine,
        },
        azimuth_core: res.multiple_azimuth_core,
        ..*d
    }
}

/// Stage timings: (stage, seconds) so far, and the clock since the last.
struct Laps {
    stages: Vec<(String, f64)>,
    timer: Instant,
}

/// Runs the bake. `progress(stage)` is called as each stage starts.
pub fn bake(atm: &Atmosphere, settings: &BakeSettings, progress: &mut dyn FnMut(&str)) -> Baked {
    let lap = |name: &str, stages: &mut Vec<(String, f64)>, timer: &mut Instant| {
        stages.push((name.to_string(), timer.elapsed().as_secs_f64()));
        *timer = Instant::now();
    };
    let res = settings.resolution;
    let resampled = atm.resampled(res.spectral_bins as usize);
    let atm = &resampled;
    let fold = Fold::new(atm, settings.channels);
    let nc = fold.count() as u32;
    let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
    let max_r = (rg + settings.scene.max_altitude_m).clamp(rg + 1.0, rt);
    let mu_s_min = (90.0 - settings.scene.min_sun_elevation_deg)
        .to_radians()
        .cos()
        .min(0.0);
    let domain = SkyDomain {
        planet_radius_m: rg,
        top_radius_m: rt,
        max_radius_m: max_r,
        mu_s_min,
        sun_mapping: AxisMapping::SunHorizon,
        view_mapping: AxisMapping::ViewCosineSplitRoot,
        azimuth_core: None,
    };

    let mut laps = Laps {
        stages: Vec::new(),
        timer: Instant::now(),
    };
    let (mut tables, field) = compute(atm, settings, &domain, &fold, progress, &mut laps);
    let (mut stages, mut timer) = (laps.stages, laps.timer);

    let order_shares = field.order_shares.clone();
    let convergence = field.convergence;
    let order_seconds = field.order_seconds.clone();
    let description = serde_json::to_string(&json!({
        "format": "skytab",
        "bake_tool": concat!("sky-bake ", env!("CARGO_PKG_VERSION")),
        "atmosphere": describe_atmosphere(atm),
        "settings": settings,
        "channels": settings.channels.name(),
        "orders_used": order_shares.len(),
        "order_shares": order_shares,
        "convergence": convergence,
        "species_sections": tables.single.iter().map(|(k, _)| atm.species[*k].name.clone()).collect::<Vec<_>>(),
    }))
    .expect("serialisable");

    let shape = Shape {
        atm,
        fold: &fold,
        res,
        domain: &domain,
        layout: settings.channels.layout(),
        nc,
        // Sky tables interpolate in log space (measured: twilight median
        // error 10.9 % linear, 4.5 % log); sRGB channels can be negative,
        // so they stay linear.
        log_sky: settings.channels != Channels::LinearSrgb,
        log_aerial: settings.storage == Storage::F16 && settings.channels != Channels::LinearSrgb,
    };
    let mut sections = vec![metadata_section(&description)];
    sections.extend(constant_sections(&shape));
    sections.extend(sky_sections(&shape, &mut tables));
    sections.extend(field_sections(&shape, &field, &mut tables));
    sections.extend(fog_sections(&shape, tables));
    // Irradiance harmonics from the sky tables themselves (the voxel
    // field's 64 lines undersample the aureole: measured 13 % off on
    // sun-facing walls), for colour bakes the runtime can open; spectral
    // bakes keep the line projection.
    if nc == 3 {
        progress("irradiance harmonics");
        let bytes = crate::writers::skytab::encode(&sections, &description);
        let field_axes = shape.field_axes(None);
        let (sun_axis, radius_axis) = (field_axes[0], field_axes[1]);
        if let Some(v) = derived::irradiance_harmonics_from_tables(&bytes, sun_axis, radius_axis) {
            if let Some(s) = sections
                .iter_mut()
                .find(|s| s.kind == SectionKind::IrradianceSh)
            {
                s.values = v;
            }
        }
        lap("irradiance harmonics", &mut stages, &mut timer);
    }
    lap("assemble", &mut stages, &mut timer);
    Baked {
        sections,
        stage_seconds: stages,
        order_shares,
        order_seconds,
        convergence,
        description,
        storage: settings.storage,
    }
}

/// The metadata section: the bake's description (UTF-8 JSON).
fn metadata_section(description: &str) -> SectionData {
    SectionData {
        kind: SectionKind::Metadata,
        layout: ChannelLayout::None,
        channels: 1,
        tag: 0,
        log: false,
        axes: Vec::new(),
        values: Vec::new(),
        bytes: description.as_bytes().to_vec(),
        name: "metadata".into(),
    }
}

/// What the bake's stages computed, before it becomes sections.
struct Tables {
    shadow: ShadowTable,
    single: Vec<(usize, Vec<f32>)>,
    sky_ms: Vec<f32>,
    transmittance: Vec<f32>,
    direct: Vec<f32>,
    diffuse: Vec<f32>,
    voxels: Vec<f32>,
    voxel_dirs: Vec<f32>,
    aerial: super::aerial::Aerial,
    segment_depth: Vec<f32>,
    segment_columns: Vec<f32>,
    segment_axes: [Axis; 3],
    columns_axes: [Axis; 3],
}

/// What every section of one bake shares: the (resampled) atmosphere, the
/// fold to channels, the resolution and the sky tables' domain, the
/// channel layout and count, whether the in-scatter tables are
/// log-encoded.
struct Shape<'a> {
    atm: &'a Atmosphere,
    fold: &'a Fold,
    res: Resolution,
    domain: &'a SkyDomain,
    layout: ChannelLayout,
    nc: u32,
    log_sky: bool,
    /// The aerial in-scatter is linear ([`fog_sections`] says why), except
    /// in f16 files: its per-metre values (about 10⁻⁷–10⁻⁵ W m⁻² sr⁻¹ m⁻¹)
    /// lie below binary16's normal range, where a linear f16 keeps a few
    /// bits, so f16 files keep the logarithms (and their error at sunset)
    /// and half the aerial bytes.
    log_aerial: bool,
}

impl Shape<'_> {
    /// The voxel field's (sun cosine, radius) axes, after `extra` if given.
    fn field_axes(&self, extra: Option<Axis>) -> Vec<Axis> {
        let mut v = Vec::new();
        if let Some(e) = extra {
            v.push(e);
        }
        v.push(Axis {
            count: self.res.ms.sun,
            mapping: AxisMapping::SunCosine,
            lo: ms::MS_MU_S_MIN,
            hi: 1.0,
        });
        v.push(Axis {
            count: self.res.ms.radius,
            mapping: AxisMapping::Radius,
            lo: self.atm.planet_radius_m,
            hi: self.atm.top_radius_m,
        });
        v
    }
}

/// The sun, its disk and the phase functions.
fn constant_sections(c: &Shape<'_>) -> Vec<SectionData> {
    let (atm, fold, layout, nc) = (c.atm, c.fold, c.layout, c.nc);
    let mut sections = Vec::new();
    let sun: Vec<f32> = {
        let mut out = vec![0f32; nc as usize];
        Fold::apply(&fold.matrix, &atm.sun_irradiance, &mut out);
        out
    };
    sections.push(SectionData::table(
        SectionKind::Sun,
        layout,
        nc,
        0,
        false,
        Vec::new(),
        sun,
        "sun",
    ));
    sections.push(sun_disk_section(atm, fold, layout, nc));
    let mut phases = Vec::new();
    for s in &atm.species {
        let (code, g) = phase_code(&s.phase);
        phases.extend_from_slice(&[code, g]);
    }
    sections.push(SectionData::table(
        SectionKind::Phases,
        ChannelLayout::Fields,
        2,
        0,
        false,
        vec![index_axis(atm.species.len() as u32)],
        phases,
        "phases",
    ));
    if layout == ChannelLayout::Spectral {
        sections.push(spectral_channels_section(atm));
    }
    sections
}

/// A spectral file's channels (section kind 16): per wavelength sample its
/// centre and bin edges (nm) and x̄, ȳ, z̄ integrated over its bin (nm),
/// the weights [`ColourFold`] folds a binned spectrum to XYZ with.
fn spectral_channels_section(atm: &Atmosphere) -> SectionData {
    let w = &atm.wavelengths;
    let cmf = ColourFold::new(w);
    let mut fields = Vec::with_capacity(w.len() * SPECTRAL_CHANNEL_FIELDS as usize);
    for i in 0..w.len() {
        let (lo, hi) = w.bin(i);
        fields.extend(
            [
                w.centers_nm[i],
                lo,
                hi,
                cmf.weights[0][i],
                cmf.weights[1][i],
                cmf.weights[2][i],
            ]
            .map(|x| x as f32),
        );
    }
    SectionData::table(
        SectionKind::SpectralChannels,
        ChannelLayout::Fields,
        SPECTRAL_CHANNEL_FIELDS,
        0,
        false,
        vec![index_axis(w.len() as u32)],
        fields,
        "spectral_channels",
    )
}

/// The summed shadow table, the transmittance and the sky tables (single
/// scattering per constituent, multiple scattering).
fn sky_sections(c: &Shape<'_>, t: &mut Tables) -> Vec<SectionData> {
    let (atm, layout, nc, res, domain, log_sky) =
        (c.atm, c.layout, c.nc, c.res, c.domain, c.log_sky);
    let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
    let (tr_r, tr_mu) = res.transmittance;
    let mut sections = Vec::new();
    sections.push(SectionData::table(
        SectionKind::ShadowTable,
        ChannelLayout::LogColumnDensity,
        atm.species.len() as u32,
        0,
        false,
        t.shadow.axes().to_vec(),
        t.shadow.data.clone(),
        "shadow",
    ));
    sections.push(SectionData::table(
        SectionKind::Transmittance,
        layout,
        nc,
        0,
        false,
        vec![
            Axis {
                count: tr_r,
                mapping: AxisMapping::Radius,
                lo: rg,
                hi: rt,
            },
            Axis {
                count: tr_mu,
                mapping: AxisMapping::TransmittanceCosine,
                lo: rg,
                hi: rt,
            },
        ],
        std::mem::take(&mut t.transmittance),
        "transmittance",
    ));
    for (k, data) in std::mem::take(&mut t.single) {
        sections.push(SectionData::table(
            SectionKind::SkySingle,
            layout,
            nc,
            k as u32,
            log_sky,
            domain.axes(&res.sky).to_vec(),
            data,
            format!("sky_single_{}", atm.species[k].name),
        ));
    }
    sections.push(SectionData::table(
        SectionKind::SkyMultiple,
        layout,
        nc,
        0,
        log_sky,
        multiple_domain(domain, &res)
            .axes(&res.sky_multiple)
            .to_vec(),
        std::mem::take(&mut t.sky_ms),
        "sky_multiple",
    ));
    sections
}

/// The voxel field's tables: irradiance (direct, diffuse, harmonics), the
/// voxels and their directions.
fn field_sections(c: &Shape<'_>, field: &ms::MsField, t: &mut Tables) -> Vec<SectionData> {
    let (atm, fold, layout, nc, res) = (c.atm, c.fold, c.layout, c.nc, c.res);
    let ms_field_axes = |extra: Option<Axis>| c.field_axes(extra);
    let mut sections = Vec::new();
    sections.push(SectionData::table(
        SectionKind::IrradianceDirect,
        layout,
        nc,
        0,
        false,
        ms_field_axes(None),
        std::mem::take(&mut t.direct),
        "irradiance_direct",
    ));
    sections.push(SectionData::table(
        SectionKind::IrradianceDiffuse,
        layout,
        nc,
        0,
        false,
        ms_field_axes(None),
        std::mem::take(&mut t.diffuse),
        "irradiance_diffuse",
    ));
    // Irradiance harmonics: [μ_s][r][k][channel], folded per coefficient.
    let n_sh = ms::IRRADIANCE_SH_COUNT;
    let nw = atm.wavelengths.len();
    let mut sh_values = vec![0f32; field.irradiance_sh.len() / nw * nc as usize];
    for (q, chunk) in field.irradiance_sh.chunks(nw).enumerate() {
        let at = q * nc as usize;
        Fold::apply(&fold.matrix, chunk, &mut sh_values[at..at + nc as usize]);
    }
    let mut sh_axes = ms_field_axes(None);
    sh_axes.push(index_axis(n_sh as u32));
    sections.push(SectionData::table(
        SectionKind::IrradianceSh,
        layout,
        nc,
        0,
        false,
        sh_axes,
        sh_values,
        "irradiance_harmonics",
    ));
    let m = field.directions[0].len() as u32;
    sections.push(SectionData::table(
        SectionKind::Voxels,
        layout,
        nc,
        0,
        false,
        ms_field_axes(Some(index_axis(m))),
        std::mem::take(&mut t.voxels),
        "voxels",
    ));
    sections.push(SectionData::table(
        SectionKind::VoxelDirections,
        ChannelLayout::Fields,
        4,
        0,
        false,
        vec![
            Axis {
                count: res.ms.sun,
                mapping: AxisMapping::SunCosine,
                lo: ms::MS_MU_S_MIN,
                hi: 1.0,
            },
            index_axis(m),
        ],
        std::mem::take(&mut t.voxel_dirs),
        "voxel_directions",
    ));
    sections
}

/// The fog's tables: aerial perspective (single per constituent, multiple,
/// the 1.0 readers' optical depth) and the segment optical depth.
fn fog_sections(c: &Shape<'_>, t: Tables) -> Vec<SectionData> {
    let (atm, layout, nc, log_aerial) = (c.atm, c.layout, c.nc, c.log_aerial);
    // The aerial in-scatter is stored linearly (but in f16 files, see
    // [`Shape`]), not as logarithms as the sky tables are: at a low sun the
    // near-ground air goes into the planet's shadow between two sun
    // nodes, and a log interpolation between a lit node and a dark one
    // takes their geometric mean. Measured (docs/where-methods-fail.md
    // "Fog at sunset and to the horizon"): single scattering from
    // 0.3–3 km, sun 1° above the horizon, −29 to −99 % with logarithms,
    // +2 to +5 % linear; on the 90 fog segments against the Monte Carlo,
    // median 1.75 → 0.92 % (`earth`), 6.1 → 3.3 % (`earth-hazy`).
    let (aerial, segment_depth, segment_axes) = (t.aerial, t.segment_depth, t.segment_axes);
    let (segment_columns, columns_axes) = (t.segment_columns, t.columns_axes);
    let mut sections = Vec::new();
    for (k, data) in aerial.single {
        sections.push(SectionData::table(
            SectionKind::AerialPerspective,
            layout,
            nc,
            k as u32,
            log_aerial,
            aerial.axes.to_vec(),
            data,
            format!("aerial_single_{}", atm.species[k].name),
        ));
    }
    sections.push(SectionData::table(
        SectionKind::AerialPerspective,
        layout,
        nc,
        AerialTag::Multiple.code(),
        log_aerial,
        aerial.axes.to_vec(),
        aerial.multiple,
        "aerial_multiple",
    ));
    // The aerial optical depth (tag 1001) is no longer written (format
    // 1.5): it was kept for 1.0 readers, which cannot open a 1.4 file
    // anyway (its axis mapping 11); since 1.1 the runtime takes the fog's
    // transmittance from the segment table below. 2.3 MiB of the default
    // file.
    sections.push(SectionData::table(
        SectionKind::SegmentDepth,
        layout,
        nc,
        0,
        false,
        segment_axes.to_vec(),
        segment_depth,
        "segment_optical_depth",
    ));
    // Format 1.3: the columns and their fold, from which the runtime gives
    // a segment longer than the tables its transmittance (the channels'
    // transmittances of its pieces do not multiply: docs/where-methods-fail.md
    // "Fog at sunset and to the horizon"). A spectral file's channels are
    // its bins, whose transmittances do multiply.
    if layout != ChannelLayout::Spectral {
        sections.push(SectionData::table(
            SectionKind::SegmentColumns,
            ChannelLayout::Fields,
            atm.species.len() as u32,
            0,
            false,
            columns_axes.to_vec(),
            segment_columns,
            "segment_columns",
        ));
        sections.extend(fold_sections(atm, c.fold));
    }
    sections
}

/// A colour file's column fold and in-scatter fold (formats 1.3 and 1.9),
/// one node per bake wavelength bin: how the segment columns fold to the
/// channels' transmittance, and how they attenuate a far piece's
/// in-scatter bin by bin (a far piece's light is sunlight reddened on its
/// way there, which the near air lets through better than the
/// sunlight-weighted channel transmittance says).
fn fold_sections(atm: &Atmosphere, fold: &Fold) -> Vec<SectionData> {
    let fold_axis = Axis {
        count: atm.wavelengths.len() as u32,
        mapping: AxisMapping::Index,
        lo: 0.0,
        hi: (atm.wavelengths.len() - 1) as f64,
    };
    let mut sections = vec![SectionData::table(
        SectionKind::ColumnFold,
        ChannelLayout::Fields,
        skytables_formats::spec::COLUMN_FOLD_FIELDS,
        0,
        false,
        vec![fold_axis],
        super::aerial::column_fold(atm, fold),
        "column_fold",
    )];
    if let Some(values) = super::aerial::inscatter_fold(atm, fold) {
        sections.push(SectionData::table(
            SectionKind::InscatterFold,
            ChannelLayout::Fields,
            skytables_formats::spec::INSCATTER_FOLD_FIELDS,
            0,
            false,
            vec![fold_axis],
            values,
            "inscatter_fold",
        ));
    }
    sections
}

/// The sun disk section: the angular radius, then the disk radiance
/// polynomial per channel (Neckel 2005 limb darkening, folded exactly:
/// each wavelength's centre radiance E_λ/(Ω·mean_λ) times its coefficients).
fn sun_disk_section(atm: &Atmosphere, fold: &Fold, layout: ChannelLayout, nc: u32) -> SectionData {
    let alpha = atm.sun_angular_radius_rad;
    let nw = atm.wavelengths.len();
    let mut per_power = vec![vec![0f64; nw]; 6];
    for w in 0..nw {
        let a = crate::physics::sun::limb_darkening_coefficients(atm.wavelengths.centers_nm[w]);
        let centre =
            atm.sun_irradiance[w] * crate::physics::sun::centre_radiance_per_irradiance(&a, alpha);
        for k in 0..6 {
            per_power[k][w] = centre * a[k];
        }
    }
    let mut values = vec![alpha as f32; nc as usize];
    for spectrum in &per_power {
        let mut out = vec![0f32; nc as usize];
        Fold::apply(&fold.matrix, spectrum, &mut out);
        values.extend_from_slice(&out);
    }
    SectionData::table(
        SectionKind::SunDisk,
        layout,
        nc,
        0,
        false,
        vec![index_axis(7)],
        values,
        "sun_disk",
    )
}

#[cfg(test)]
mod contract {
    use super::*;
    use skytables_formats::layout;

    /// Every section a bake writes meets its kind's spec in `formats`
    /// (the contract the runtime's loader checks), for colour and
    /// spectral channels, f32 and f16.
    #[test]
    fn every_section_meets_its_spec() {
        let atm = Atmosphere::load("earth").unwrap().resampled(5);
        for (channels, storage) in [
            (Channels::Xyz, Storage::F32),
            (Channels::Spectral, Storage::F16),
        ] {
            let settings = BakeSettings {
                scene: Scene::default(),
                resolution: Resolution::small(),
                channels,
                storage,
            };
            let baked = bake(&atm, &settings, &mut |_| {});
            let bytes = encode_baked(&baked);
            let header = layout::parse_header(&bytes).unwrap();
            let mut seen = Vec::new();
            for i in 0..header.section_count {
                let e = layout::parse_entry(&bytes, &header, i).unwrap();
                let kind = SectionKind::from_code(e.kind).unwrap();
                if let Err(m) = skytables_formats::spec::check(kind, &e) {
                    panic!("{channels:?}: section {i} ({}): {m}", kind.name());
                }
                if skytables_formats::spec::spec_of(kind).channels
                    == skytables_formats::spec::Channels::Colour
                {
                    let want = match channels {
                        Channels::Spectral => atm.wavelengths.len() as u32,
                        _ => 3,
                    };
                    assert_eq!(e.channel_count, want, "{}", kind.name());
                }
                seen.push(kind);
            }
            for s in skytables_formats::spec::SPECS.iter().filter(|s| s.required) {
                assert!(seen.contains(&s.kind), "{channels:?}: no {}", s.kind.name());
            }
        }
    }
}
