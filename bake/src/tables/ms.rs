//! Multiple scattering with directional transmittance voxels (paper §5,
//! eqs. 5–8), generalised from one picture to every viewpoint and sun angle.
//!
//! **Frame.** For one sun direction the radiance field is axisymmetric about
//! the axis through the planet centre parallel to the sun, so it depends on
//! position only through (r, μ_s) and on direction only through its local
//! zenith cosine and azimuth from the sun's. One field on a 2-D grid of
//! positions therefore serves every sun angle at once.
//!
//! **Sampling ray directions.** M directions D_l in the local frame (x
//! toward the sun's azimuth, y across, z up): the paper's 8 (toward and away
//! from the sun, both ways perpendicular to it in its vertical plane, zenith
//! and nadir, both ways horizontal across the sun plane; duplicates merge
//! when the sun is at the zenith or horizon), the 14 and 26 directions of the
//! cube's faces, corners and edges, or a Fibonacci set for other M. Each
//! direction owns the Voronoi cell of the sphere nearest to it (integrated
//! on 4096 Fibonacci samples).
//!
//! **Lines and eq. (8).** At every grid node and for every direction, the
//! line from the node along D_l to the ground or the top is marched with the
//! cumulative eq. (8), G_k = ΔG_k + G_{k−1} e^{−τ_k}, from its far end (the
//! paper's P_w) toward the node: G_l is the radiance arriving at the node
//! from direction D_l. Lines that begin on the ground start from the
//! Lambert-reflected light there (attenuated sun plus sky of the previous
//! order). Both senses of every line are directions of the set when it is
//! antipodally symmetric (the paper's 8, 14, 26).
//!
//! **Orders.** Order 1 is single scattering (exact phase, sun through the
//! shadow table). The source of order n+1 at a point toward a direction ω is
//! J(ω) = Σ_k σ_s,k Σ_l F̄_k,l(ω) G_l^{(n)} (eq. 6), with F̄_k,l(ω) the phase
//! function integrated over cell l, tabulated over (r, μ_s, μ, cos φ).
//! Orders repeat until the newest adds less than the tolerance of the
//! running total, or a fixed count.

use super::krylov;
use super::shadow::ShadowTable;
use super::sky::ray_nodes;
use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::ground::lambert_radiance;
use crate::physics::optics;
use glam::DVec3;
use rayon::prelude::*;
use skytables_formats::mapping;

/// Which sampling ray directions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DirectionSet {
    /// The paper's 8, relative to the local sun.
    Paper8,
    /// Cube faces and corners (14).
    Cube14,
    /// Cube faces, corners and edges (26).
    Cube26,
    /// A Fibonacci set of this many directions.
    Fibonacci(u32),
}

impl DirectionSet {
    /// For a requested M: 8 → the paper's, 14, 26 → cube sets, else Fibonacci.
    pub fn for_count(m: u32) -> Self {
        match m {
            8 => DirectionSet::Paper8,
            14 => DirectionSet::Cube14,
            26 => DirectionSet::Cube26,
            m => DirectionSet::Fibonacci(m.max(2)),
        }
    }

    /// Number of directions.
    pub fn count(self) -> usize {
        match self {
            DirectionSet::Paper8 => 8,
            DirectionSet::Cube14 => 14,
            DirectionSet::Cube26 => 26,
            DirectionSet::Fibonacci(m) => m as usize,
        }
    }

    /// The directions in the local frame for local sun zenith cosine `mu_s`.
    pub fn directions(self, mu_s: f64) -> Vec<DVec3> {
        match self {
            DirectionSet::Paper8 => {
                let sin_s = (1.0 - mu_s * mu_s).max(0.0).sqrt();
                let s = DVec3::new(sin_s, 0.0, mu_s);
                let perp = DVec3::new(mu_s, 0.0, -sin_s);
                vec![s, -s, perp, -perp, DVec3::Z, -DVec3::Z, DVec3::Y, -DVec3::Y]
            }
            DirectionSet::Cube14 | DirectionSet::Cube26 => {
                let mut v = Vec::new();
                for a in [-1.0, 0.0, 1.0] {
                    for b in [-1.0, 0.0, 1.0] {
                        for c in [-1.0, 0.0, 1.0] {
                            let nz = [a, b, c].iter().filter(|x: &&f64| **x != 0.0).count();
                            let keep = match self {
                                DirectionSet::Cube14 => nz == 1 || nz == 3,
                                _ => nz > 0,
                            };
                            if keep {
                                v.push(DVec3::new(a, b, c).normalize());
                            }
                        }
                    }
                }
                v
            }
            DirectionSet::Fibonacci(m) => fibonacci_sphere(m as usize),
        }
    }
}

/// `n` nearly uniform unit vectors (the spherical Fibonacci lattice).
pub fn fibonacci_sphere(n: usize) -> Vec<DVec3> {
    let golden = std::f64::consts::PI * (3.0 - 5.0f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f64 + 1.0) / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            DVec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

/// Cells of a direction set: for each direction its solid angle, its
/// cosine-weighted solid angle over the upper hemisphere (for horizontal
/// irradiance), and the sample directions it owns.
pub struct Cells {
    /// The directions.
    pub dirs: Vec<DVec3>,
    /// Solid angle of each cell, sr.
    pub solid_angle: Vec<f64>,
    /// ∫_cell max(0, ω_z) dω, sr.
    pub cos_up: Vec<f64>,
    /// Sample directions of the sphere quadrature and their owner.
    samples: Vec<(DVec3, usize)>,
}

/// Sphere samples used to integrate over cells.
pub const CELL_SAMPLES: usize = 4096;

impl Cells {
    /// Voronoi cells of `dirs` (duplicates get empty cells).
    pub fn new(dirs: Vec<DVec3>) -> Self {
        let d_omega = 4.0 * std::f64::consts::PI / CELL_SAMPLES as f64;
        let mut solid_angle = vec![0.0; dirs.len()];
        let mut cos_up = vec![0.0; dirs.len()];
        let samples: Vec<(DVec3, usize)> = fibonacci_sphere(CELL_SAMPLES)
            .into_iter()
            .map(|q| {
                let mut best = 0;
                for (l, d) in dirs.iter().enumerate() {
                    if q.dot(*d) > q.dot(dirs[best]) + 1e-12 {
                        best = l;
                    }
                }
                solid_angle[best] += d_omega;
                cos_up[best] += d_omega * q.z.max(0.0);
                (q, best)
            })
            .collect();
        Cells {
            dirs,
            solid_angle,
            cos_up,
            samples,
        }
    }

    /// F̄_k,l(ω) = ∫_cell l p_k(ω'·ω) dω' for every cell, for phase `phase`
    /// (eq. 6's F̄_l, here with the 1/(4π) inside p).
    pub fn phase_integrals(
        &self,
        phase: &crate::physics::phase::Phase,
        omega: DVec3,
        out: &mut [f64],
    ) {
        let d_omega = 4.0 * std::f64::consts::PI / CELL_SAMPLES as f64;
        out.iter_mut().for_each(|o| *o = 0.0);
        for (q, l) in &self.samples {
            out[*l] += phase.eval(q.dot(omega)) * d_omega;
        }
    }
}

/// Sizes of the multiple-scattering computation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct MsSizes {
    /// Radius nodes of the field.
    pub radius: u32,
    /// Sun-cosine nodes of the field (Bruneton's sun mapping from
    /// `MS_MU_S_MIN` to 1): the nodes the file's field sections carry.
    pub sun: u32,
    /// Sun nodes added inside the top interval of that axis (from its
    /// last node below the zenith, about 42° from it, to the zenith),
    /// as a [`SunCosineZenith`](skytables_formats::layout::AxisMapping::SunCosineZenith)
    /// axis has them ([`mapping::sun_zenith_value`]). The field
    /// is computed on every node and its sources read on every node; the
    /// file's field sections keep Bruneton's ([`MsField::on_file_nodes`]).
    pub zenith_sun: u32,
    /// Whether the field (never the file) halves its sun intervals from
    /// [`TWILIGHT_SPLIT_ELEVATION_DEG`] below the horizon to the horizon
    /// (`FieldSunAxis::with_twilight_split`).
    pub split_twilight_sun: bool,
    /// Radius intervals at the bottom of the field's axis (uniform in ρ =
    /// √(r² − R²)) split at their ρ midpoint: a node added inside each
    /// ([`MsField::on_file_nodes`] drops them before the file's field
    /// sections, which keep `radius` nodes). Haze's 1.2 km scale height
    /// falls between the lowest nodes (0.19, 0.75, 1.7, 3.0 km at 24).
    pub split_radius: u32,
    /// Direction nodes of the source table: zenith cosine.
    pub source_mu: u32,
    /// Direction nodes of the source table: cos φ.
    pub source_azimuth: u32,
    /// Whether those azimuth nodes crowd toward the sun's azimuth (half
    /// the uniform spacing there, 1.5 times it opposite; haze), not
    /// uniform in φ.
    pub sun_dense_source_azimuth: bool,
    /// Steps per line.
    pub steps: u32,
    /// Steps per line from order 3 on (smoother sources), at most `steps`.
    pub late_steps: u32,
    /// Sampling ray directions M.
    pub directions: u32,
    /// Lines marched per direction's cell (1: the paper's single sampling
    /// ray; more: G_l is the mean over lines spread over the cell).
    pub lines_per_direction: u32,
    /// Lines per direction's cell from order 3 on (their radiance is
    /// smoother than the first two orders': the sun's aureole and the
    /// bright horizon are gone), at most `lines_per_direction`.
    pub late_lines_per_direction: u32,
    /// Fewest azimuth sectors of a late-order ring below the zenith cap
    /// (`ring_lines`): 4 in the clear sky, 12 in haze (whose horizon
    /// rings would otherwise have 4 and 7 sectors, 90° and 51° wide).
    pub late_ring_min_sectors: u32,
    /// Whether each line kernel row keeps its phase function's mean cosine
    /// (`tilt_to_mean_cosine`; haze).
    pub first_moment_kernels: bool,
    /// Highest order computed.
    pub max_order: u32,
    /// Whether the lines' march nodes follow their optical depth
    /// ([`crate::tables::sky::DEPTH_SPREAD`] of the way, as the single sky
    /// tables' rays do): in haze the aerosol's 1.2 km scale height falls
    /// between the quadratic nodes of a line from the ground.
    pub depth_spread_lines: bool,
}

/// Degree of the irradiance spherical harmonics (L4: the clamped cosine's
/// next weight, at degree 6, is 3 % of its first).
pub const IRRADIANCE_SH_DEGREE: usize = 4;
/// Their coefficient count, (degree + 1)².
pub const IRRADIANCE_SH_COUNT: usize = (IRRADIANCE_SH_DEGREE + 1) * (IRRADIANCE_SH_DEGREE + 1);

/// Lowest sun zenith cosine of the field grid (the sun 37° below the
/// horizon); the field is taken as 0 further into the night.
pub const MS_MU_S_MIN: f64 = -0.6;

/// How far below the horizon (degrees) the field's sun intervals are
/// halved ([`MsSizes::split_twilight_sun`]). At dusk the light scattered
/// more than once near the ground falls about twice per degree of the
/// sun's depression, and between Bruneton's nodes there (0.7–1.4° apart)
/// a linear chord was too bright midway. Measured (docs/where-methods-fail.md
/// "Fog at dusk: the field's sun nodes", session 28): the fog horizon
/// set's 36 dusk rows 6.42 / 13.3 / +14.5 % → 3.18 / 4.94 / −10.7 %
/// (median / p90 / worst), the sky 6–12° below worst 11.2 → 9.4 %; 9
/// nodes added to the default's 38.
pub const TWILIGHT_SPLIT_ELEVATION_DEG: f64 = 10.0;

/// Below this sun zenith cosine (the sun 8.0° below the horizon) at both
/// sun nodes of an interval, the field's sources are interpolated in the
/// sun's cosine with a log-linear level (`MsField::add_source_in`).
/// Measured (session 14) with a bake to −18° against the twilight set
/// (`docs/data/twilight-reference.jsonl`), luminance median / p90 for the
/// sun 6–12° and 12–18° below: linear 3.7 / 16 % and 38 / 119 %; from
/// −0.1 (5.7°) 5.6 / 18 % and 12 / 30 % (views away from the sun 10–20
/// points darker); from −0.17 2.7 / 11 % and 12 / 30 %; from −0.25 3.7 /
/// 16 % and 34 / 69 %. From 0 the default bake's day p99 moved 2.80 →
/// 2.89 %. Session 15 (the default to −18°, the twilight band's lines:
/// [`TWILIGHT_BAND_EDGES_DEG`], here its finer trial of 13 × 12 sectors),
/// the sun 6–12° below, median / p90 / worst: from −0.17 1.8 / 8.8 /
/// 13.7 % (the ground's zenith 10° below +13 %: the interval from the
/// field's node at −10.0° to −8.5° was a linear chord, and −10° no longer
/// lies on a sky node), from −0.14 1.7 / 6.2 / 9.2 % (that zenith −1 %),
/// from −0.12 2.4 / 6.4 / 8.5 %, from −0.10 4.1 / 6.8 / 8.6 %; the day
/// and 12–18° within 0.4 points of each other.
pub const LOG_LEVEL_SUN_COS: f64 = -0.14;

/// The converged multiple-scattering field and its by-products.
pub struct MsField {
    /// Sizes.
    pub sizes: MsSizes,
    /// Directions per sun node (the local frame), `[sun][l]`.
    pub directions: Vec<Vec<DVec3>>,
    /// Cell solid angles per sun node, `[sun][l]`.
    pub solid_angles: Vec<Vec<f64>>,
    /// Converged radiance G arriving along each direction (all orders),
    /// per wavelength, `[sun][radius][l][w]`, W m⁻² sr⁻¹ nm⁻¹.
    pub g_total: Vec<f64>,
    /// Sky irradiance on a horizontal surface, all orders, `[sun][radius][w]`.
    pub sky_irradiance: Vec<f64>,
    /// Irradiance from below on a horizontal surface facing down (the light
    /// the atmosphere and the ground send up), all orders, from the lines'
    /// quadrature, `[sun][radius][w]`, W m⁻² nm⁻¹. At the top of a
    /// conservative atmosphere over a white ground it returns the sunlight
    /// that came in (the energy test).
    pub upward_irradiance: Vec<f64>,
    /// Irradiance on a surface of any orientation as real spherical
    /// harmonics of the normal (degree ≤ [`IRRADIANCE_SH_DEGREE`], local
    /// frame x toward the sun's azimuth, z up), all orders, from the lines'
    /// radiance convolved with the clamped cosine, `[sun][radius][k][w]`,
    /// W m⁻² nm⁻¹.
    pub irradiance_sh: Vec<f64>,
    /// Scattered radiance of orders ≥ 2 (their sum), S′ = J/σ_s,
    /// `[radius][sun][μ][cos φ][w]`, W m⁻² sr⁻¹ nm⁻¹.
    pub source_ms: Vec<f32>,
    /// Source of the order being marched (same layout).
    source_current: Vec<f32>,
    /// ln of each (radius, sun) node's level in `source_ms` and
    /// `source_current`: the sum of its values over directions and
    /// wavelengths (`[radius][sun]`, −∞ where it is 0). Deep in twilight
    /// the sources are interpolated in the sun's cosine as this level,
    /// log-linearly, times the values over their level, linearly
    /// ([`MsField::add_source_in`]).
    ln_level_ms: Vec<f32>,
    ln_level_current: Vec<f32>,
    /// Sun nodes whose sun zenith cosine is at most [`LOG_LEVEL_SUN_COS`]
    /// (the first ones).
    night_nodes: u32,
    /// The sun axis: Bruneton's nodes (the file's) and those added in its
    /// top interval ([`MsSizes::zenith_sun`]; `sizes.sun` counts both).
    sun_axis: FieldSunAxis,
    /// Each sun node's sun zenith cosine.
    sun_node_mu_s: Vec<f64>,
    /// Each sun node's sun zenith angle, rad.
    sun_node_zenith: Vec<f64>,
    /// The radius axis: uniform in ρ = √(r² − R²) with the lowest
    /// intervals split ([`MsSizes::split_radius`]; `sizes.radius` counts
    /// every node).
    radius_axis: FieldRadiusAxis,
    /// Each radius node's radius, m.
    radius_nodes: Vec<f64>,
    /// Share of each order (1, 2, …) in the total G, by luminance.
    pub order_shares: Vec<f64>,
    /// Share of the orders after the last computed one, added as its
    /// geometric tail ([`Convergence::Extrapolated`]) or as the Krylov
    /// remainder ([`Convergence::Accelerated`]), by luminance; 0 when the
    /// orders were summed to the tolerance.
    pub extrapolated_share: f64,
    /// Seconds spent on each order (its lines and the next order's
    /// source), then on the Krylov remainder's march when there is one.
    pub order_seconds: Vec<f64>,
    /// How the orders ended.
    pub convergence: Convergence,
    /// Planet and top radii.
    pub planet_radius_m: f64,
    /// Top radius, m.
    pub top_radius_m: f64,
    nw: usize,
    /// Stride of the source tables' wavelength rows: `nw` rounded up to
    /// [`SOURCE_LANES`], zero-padded, so every interpolation reads whole
    /// vectors.
    nw_stride: usize,
}

/// Zenith cosine of node `a` of the source table's direction axis
/// (uniform in μ; measured: uniform in the angle, 12° at 16 nodes, was no
/// better in haze).
fn source_mu_value(sizes: &MsSizes, a: u32) -> f64 {
    mapping::linear_value(sizes.source_mu, -1.0, 1.0, a as f64)
}

/// cos φ of node `b` of the source table's azimuth axis, uniform in the
/// azimuth φ from the sun's (0) to the opposite (π). Measured against
/// uniform in cos φ, whose first interval spans 0–30° at 16 nodes: day
/// luminance p99 `earth` 3.04 → 2.81 %, `earth-hazy` 14.4 → 8.2 %,
/// optical depth 1 13.9 → 11.7 %; optical depth 2's median 1.5 → 3.0 %
/// (its p99 13.2 → 14.6 %; docs/accuracy.md).
///
/// With [`MsSizes::sun_dense_source_azimuth`] (haze) the nodes are
/// φ = π (u + u²)/2 for u uniform: half the uniform spacing at the sun's
/// azimuth (6° at 16 nodes), 1.5 times it opposite ([`source_phi_coord`]).
fn source_cos_phi_value(sizes: &MsSizes, b: u32) -> f64 {
    let u = b as f64 / (sizes.source_azimuth - 1) as f64;
    let u = if sizes.sun_dense_source_azimuth {
        0.5 * (u + u * u)
    } else {
        u
    };
    (std::f64::consts::PI * u).cos()
}

/// Direction (local frame: x toward the sun's azimuth, z up) of the source
/// table's node (`a` on the zenith cosine axis, `b` on the azimuth axis).
fn source_direction(sizes: &MsSizes, a: u32, b: u32) -> DVec3 {
    let mu = source_mu_value(sizes, a);
    let sin = (1.0 - mu * mu).max(0.0).sqrt();
    let cos_phi = source_cos_phi_value(sizes, b);
    let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
    DVec3::new(sin * cos_phi, sin * sin_phi, mu)
}

/// Node coordinate of azimuth `phi` (rad, 0..π from the sun's) on the
/// source table's azimuth axis ([`source_cos_phi_value`]'s inverse).
#[inline]
fn source_phi_coord(sizes: &MsSizes, phi: f64) -> f64 {
    let u = (phi * std::f64::consts::FRAC_1_PI).clamp(0.0, 1.0);
    let u = if sizes.sun_dense_source_azimuth {
        0.5 * ((1.0 + 8.0 * u).sqrt() - 1.0)
    } else {
        u
    };
    u * (sizes.source_azimuth - 1) as f64
}

/// How the scattering orders of a field ended.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "outcome")]
pub enum Convergence {
    /// The orders not computed would add less than the tolerance of the
    /// running total in each of CIE X, Y and Z (estimated per wavelength as
    /// a geometric tail from the last two orders), or only single
    /// scattering was asked for.
    Converged,
    /// The order limit was reached first.
    Truncated {
        /// What the orders not computed would still add, as a share of the
        /// total so far, in whichever of CIE X, Y and Z that share is
        /// largest (geometric-tail estimate; infinite when the last order
        /// did not shrink at some wavelength).
        remaining_share: f64,
    },
    /// From order `order` on, the orders fell off as one geometric series
    /// per wavelength (the order before predicted the rest to the
    /// tolerance), so the orders after it were added as its geometric
    /// tail instead of being computed.
    Extrapolated {
        /// The last order computed.
        order: u32,
        /// The tail's share of the total before it was added, in the CIE
        /// channel where it is largest.
        tail_share: f64,
    },
    /// After order `order` the orders' sum was extrapolated in the Krylov
    /// space of the late orders' states ([`Summation::Accelerated`]) and
    /// the remainder marched once more and added.
    Accelerated {
        /// The last order computed as an order.
        order: u32,
        /// The remainder's share of the total before it was added, in the
        /// CIE channel where it is largest.
        tail_share: f64,
    },
    /// Order `order` carried at least as much light as the order before
    /// it: the discretisation gains energy and the field is wrong.
    Growing {
        /// The first order that did not shrink.
        order: u32,
    },
}

impl Convergence {
    /// Whether the field holds all orders to the tolerance (summed or with
    /// the geometric tail added).
    pub fn converged(&self) -> bool {
        matches!(
            self,
            Convergence::Converged
                | Convergence::Extrapolated { .. }
                | Convergence::Accelerated { .. }
        )
    }
}

/// Lanes of the source interpolation (f32).
const SOURCE_LANES: usize = 8;

/// The first order after which the rest may be added as a geometric tail
/// ([`Convergence::Extrapolated`]). Measured (the test
/// `the_extrapolated_tail_stands_in_for_the_orders_not_computed`): from
/// order 4 the clear sky's worst node was off by 1.2 % of its multiple
/// scattering (the light's angular shape still changes there), from 5 by
/// 0.21 %, as the summation of every order to the tolerance (0.17 %).
pub const EXTRAPOLATE_FROM_ORDER: u32 = 5;

/// The largest share of the total (per CIE channel) added as a geometric
/// tail. Measured in `earth-hazy`: a tail of 2.9 % left its worst node
/// 0.79 % off, one of 0.9 % 0.16 % (as summing every order: 0.16 %).
pub const EXTRAPOLATED_SHARE_MAX: f64 = 0.01;

/// Local frame at planet-centred `p` for the sun along +Z: (toward the
/// sun's azimuth, across, up).
#[inline]
fn local_frame(p: DVec3) -> (DVec3, DVec3, DVec3) {
    let up = p.normalize();
    let (e_sun, e_y) = crate::physics::geometry::sun_azimuth_frame(up);
    (e_sun, e_y, up)
}

impl MsField {
    fn mu_s(&self, i: u32) -> f64 {
        self.sun_node_mu_s[i as usize]
    }

    /// Node coordinate of sun zenith cosine `mu_s` on the field's sun axis
    /// (Bruneton's mapping, dense near the horizon where twilight falls off).
    #[inline]
    pub fn sun_coord(&self, mu_s: f64) -> f64 {
        self.sun_axis.coord(mu_s)
    }
    /// Radius of the field's radius node `j`, m ([`FieldRadiusAxis`]).
    #[inline]
    fn radius(&self, j: u32) -> f64 {
        self.radius_nodes[j as usize]
    }
    fn src_index(&self, j: u32, i: u32, a: u32, b: u32) -> usize {
        let s = &self.sizes;
        ((((j * s.sun + i) * s.source_mu + a) * s.source_azimuth + b) as usize) * self.nw_stride
    }

    /// Adds the scattered radiance of orders ≥ 2 (their sum) at `y` toward
    /// look direction `d` (both planet-centred, sun along +Z) to `out`, per
    /// wavelength: S′ = J/σ_s, the light scattered toward −`d` per unit of
    /// scattering (W m⁻² sr⁻¹ nm⁻¹, a radiance: the phase-weighted mean of
    /// the radiance arriving at `y`). The emission per metre is
    /// J = σ_s(y) S′ ([`MsField::add_source`]); the source function of the
    /// marches is S = J/σ_t = ω₀(y) S′, the single-scattering albedo being
    /// folded into the traces' weights (`LineTrace`).
    ///
    /// The table holds S′, not J: J carries the density of the scatterers,
    /// which falls by e between the field's radius nodes near the ground
    /// (the aerosol's 1.2 km scale height), so J interpolated linearly in
    /// the radius gained up to 15 % between nodes. Nor J/σ_t: that carries
    /// ω₀, which the ozone layer's absorption dents between 15 and 35 km
    /// in the Chappuis band. S′ is a smooth mean radiance.
    #[inline]
    pub fn add_source_function(&self, y: DVec3, d: DVec3, out: &mut [f64]) {
        self.add_source_in(&self.source_ms, &self.ln_level_ms, y, d, out);
    }

    /// Adds the emission of orders ≥ 2 per metre at `y` toward look
    /// direction `d` (sun along +Z), J = σ_s(y) S′, W m⁻³ sr⁻¹ nm⁻¹, to
    /// `out`; `scratch` holds nw values.
    pub fn add_source(
        &self,
        atm: &Atmosphere,
        y: DVec3,
        d: DVec3,
        scratch: &mut [f64],
        out: &mut [f64],
    ) {
        scratch.iter_mut().for_each(|v| *v = 0.0);
        self.add_source_in(&self.source_ms, &self.ln_level_ms, y, d, scratch);
        let rho = optics::densities_at(atm, y);
        for (w, (o, s)) in out.iter_mut().zip(scratch.iter()).enumerate() {
            let sigma: f64 = atm
                .species
                .iter()
                .zip(&rho)
                .map(|(sp, r)| sp.scattering_per_m[w] * r)
                .sum();
            *o += sigma * s;
        }
    }

    /// ln of each (radius, sun) node's level in `table` (see
    /// `ln_level_ms`).
    fn ln_levels(&self, table: &[f32]) -> Vec<f32> {
        let s = &self.sizes;
        let per_node = (s.source_mu * s.source_azimuth) as usize * self.nw_stride;
        table
            .chunks(per_node)
            .map(|node| {
                let sum: f64 = node.iter().map(|&v| v.max(0.0) as f64).sum();
                sum.ln() as f32
            })
            .collect()
    }

    /// The weight each sun slice's corners take at sun coordinate offset
    /// `fs` between sun nodes `js` and `js + 1` at radius node `jr`: the
    /// linear weights (1 − fs, fs), and deep in twilight (both nodes' sun
    /// zenith cosines at most [`LOG_LEVEL_SUN_COS`], both levels positive) the same times
    /// the log-linear level over each node's own level, so a source that
    /// falls by a factor 15 between two nodes 3° apart (deep twilight,
    /// where the zenith dims 2.4 times per degree) is interpolated as the
    /// exponential it is, not as a chord that was 2 times too bright
    /// midway.
    #[inline]
    fn sun_weights(&self, levels: &[f32], jr: u32, js: u32, fs: f64) -> (f64, f64) {
        let linear = (1.0 - fs, fs);
        if levels.is_empty() || js + 1 >= self.night_nodes {
            return linear;
        }
        let at = |i: u32| levels[(jr * self.sizes.sun + i) as usize] as f64;
        let (l0, l1) = (at(js), at(js + 1));
        if !(l0.is_finite() && l1.is_finite()) {
            return linear;
        }
        let level = (1.0 - fs) * l0 + fs * l1;
        ((1.0 - fs) * (level - l0).exp(), fs * (level - l1).exp())
    }

    /// The source-table coordinates (μ, φ) at which sun node `i` is read
    /// for a look direction with local components (`dx` toward the sun's
    /// azimuth, `dy` across it, `mu` up) under a sun of zenith cosine
    /// `mu_s`; `plain` are the coordinates of the direction itself.
    ///
    /// With the sun above the horizon at the query and at the node, the
    /// direction turns with the sun, in the sun's vertical plane, by the
    /// angle from the sun's zenith angle to the node's, so its angle from
    /// the sun is the same at both sun nodes of an interval: the sources'
    /// forward peak (haze's light scattered twice, within 15–20° of the
    /// sun) then interpolates along the sun instead of blurring between
    /// two peaks. The field's sun axis is Bruneton's, dense near the
    /// horizon and coarse above (the last interval spans the sun from 37°
    /// from the zenith to the zenith), so without the turn `earth-hazy`
    /// at 1 km looking 5° from a sun 20° from the zenith had order 2
    /// −45 % against the reference's order-2 tally.
    ///
    /// Every direction turns, not only those near the sun. Until session
    /// 25 the turn faded out between 20° and 40° from the sun, to keep
    /// the horizon's edge in place; measured against that
    /// (`scripts/aerosol-loads.sh`, day median / p99): optical depth 2
    /// 0.73 / 5.58 → 0.76 / 4.75 % (the ground's horizon 38° in azimuth
    /// from a sun 35° up −5.58 → −4.75 %: there the field's orders ≥ 4,
    /// gathered against the reference's tallies, −6.6 → −5.2 %), optical
    /// depth 1 0.82 / 3.24 → 0.82 / 3.24 %, the other loads within 0.02
    /// points; fading out from 40° to 80° or 60° to 120° was between the
    /// two. (The field's lines are read between sun nodes at every point
    /// off a node's sun, and a line hundreds of km long along the horizon
    /// crosses local suns several degrees apart; which of those reads
    /// carried the gain was not isolated.)
    #[inline]
    fn turned_toward_node(
        &self,
        mu_s: f64,
        i: u32,
        dx: f64,
        dy: f64,
        mu: f64,
        plain: (f64, f64),
    ) -> (f64, f64) {
        let s = &self.sizes;
        if mu_s <= 0.0 || self.sun_node_mu_s[i as usize] <= 0.0 {
            return plain;
        }
        let turn = self.sun_node_zenith[i as usize] - mu_s.acos();
        let (sin_t, cos_t) = turn.sin_cos();
        // Rotation in the sun's vertical plane taking the sun's zenith
        // angle θ to θ + turn.
        let x = dx * cos_t + mu * sin_t;
        let z = (mu * cos_t - dx * sin_t).clamp(-1.0, 1.0);
        let phi = dy.abs().atan2(x);
        (
            mapping::linear_coord(s.source_mu, -1.0, 1.0, z),
            source_phi_coord(s, phi),
        )
    }

    #[inline]
    fn add_source_in(&self, table: &[f32], levels: &[f32], y: DVec3, d: DVec3, out: &mut [f64]) {
        let s = &self.sizes;
        let r = y.length();
        let (e_sun, e_y, up) = local_frame(y);
        let mu_s = up.z;
        let mu = d.dot(up);
        let dh = DVec3::new(d.dot(e_sun), d.dot(e_y), 0.0);
        // The azimuth from the sun's, 0..π (0 straight up or down).
        let phi = dh.y.abs().atan2(dh.x);
        let cr = self.radius_axis.coord(r);
        let cs = self.sun_coord(mu_s);
        let cm = mapping::linear_coord(s.source_mu, -1.0, 1.0, mu);
        let cp = source_phi_coord(s, phi);
        // The coordinates are ≥ 0: the saturating cast is floor (and,
        // unlike f64::floor on the baseline x86-64, not a libm call).
        let split = |x: f64, n: u32| {
            let i = (x as u32).min(n.saturating_sub(2));
            (i, x - i as f64)
        };
        let (jr, _) = split(cr, s.radius);
        // Within the interval, linear in the radius, not in ρ: the nodes
        // are uniform in ρ = √(r² − R²), which near the ground goes as
        // √(altitude), so a viewer 50 m up took half the 190 m node's
        // source. At a low sun in haze the source grows fast with the
        // altitude (the sunlight reaching the air): `earth-hazy`, the
        // ground's horizon 6° from a sun 2° up, order 2 +13.5 % → +8.1 %,
        // day p99 5.20 → 4.27 % (docs/accuracy.md, session 19).
        let (r0, r1) = (self.radius(jr), self.radius(jr + 1));
        let fr = ((r - r0) / (r1 - r0)).clamp(0.0, 1.0);
        let (js, fs) = split(cs, s.sun);
        // Each sun corner's (μ, φ) corners: the direction turned with the
        // sun near it ([`MsField::turned_toward_node`]).
        let turned = [0, 1].map(|ds| {
            let (mu_k, phi_k) = self.turned_toward_node(mu_s, js + ds, dh.x, dh.y, mu, (cm, cp));
            (split(mu_k, s.source_mu), split(phi_k, s.source_azimuth))
        });
        // The 16 corners' offsets and weights (zero weights dropped), then
        // one pass per chunk of wavelengths accumulating in f32 (the table
        // is f32; 16 products of it lose nothing a f64 sum would keep).
        let mut offsets = [0usize; 16];
        let mut weights = [0f32; 16];
        let mut n = 0;
        for (dr, wr) in [(0, 1.0 - fr), (1, fr)] {
            let (ws0, ws1) = self.sun_weights(levels, jr + dr, js, fs);
            for (ds, ws) in [(0, ws0), (1, ws1)] {
                let w_rs = wr * ws;
                if w_rs == 0.0 {
                    continue;
                }
                let ((jm, fm), (jp, fp)) = turned[ds as usize];
                for (dm, wm) in [(0, 1.0 - fm), (1, fm)] {
                    for (dp, wp) in [(0, 1.0 - fp), (1, fp)] {
                        let w = w_rs * wm * wp;
                        if w != 0.0 {
                            offsets[n] = self.src_index(jr + dr, js + ds, jm + dm, jp + dp);
                            weights[n] = w as f32;
                            n += 1;
                        }
                    }
                }
            }
        }
        let nw = self.nw;
        for start in (0..nw).step_by(SOURCE_LANES) {
            let mut acc = [0f32; SOURCE_LANES];
            for q in 0..n {
                let at = offsets[q] + start;
                let row: &[f32; SOURCE_LANES] = table[at..at + SOURCE_LANES]
                    .try_into()
                    .expect("rows are padded to whole lanes");
                let w = weights[q];
                for (a, v) in acc.iter_mut().zip(row) {
                    *a += w * v;
                }
            }
            let len = SOURCE_LANES.min(nw - start);
            for (o, a) in out[start..start + len].iter_mut().zip(&acc) {
                *o += *a as f64;
            }
        }
    }

    /// Converged G per wavelength at (r, μ_s) for direction index l
    /// (bilinear), W m⁻² sr⁻¹ nm⁻¹.
    pub fn sky_irradiance_at(&self, r: f64, mu_s: f64, out: &mut [f64]) {
        let s = &self.sizes;
        let cr = self.radius_axis.coord(r);
        let cs = self.sun_coord(mu_s);
        let (jr, fr) = ((cr as u32).min(s.radius - 2), 0.0);
        let fr = cr - jr as f64 + fr;
        let js = (cs as u32).min(s.sun - 2);
        let fs = cs - js as f64;
        out.iter_mut().for_each(|o| *o = 0.0);
        for (di, wi) in [(0, 1.0 - fs), (1, fs)] {
            for (dj, wj) in [(0, 1.0 - fr), (1, fr)] {
                let at = (((js + di) * s.radius + jr + dj) as usize) * self.nw;
                for (o, v) in out.iter_mut().zip(&self.sky_irradiance[at..at + self.nw]) {
                    *o += wi * wj * v;
                }
            }
        }
    }
}

/// Per-wavelength coefficients shared by the marches.
struct Coefficients {
    /// Extinction, `[w][k]`, m⁻¹.
    ext: Vec<[f64; MAX_SPECIES]>,
    scat: Vec<[f64; MAX_SPECIES]>,
    sun: Vec<f64>,
    albedo: Vec<f64>,
}

impl Coefficients {
    fn new(atm: &Atmosphere) -> Self {
        let nw = atm.wavelengths.len();
        let mut ext = vec![[0.0; MAX_SPECIES]; nw];
        let mut scat = vec![[0.0; MAX_SPECIES]; nw];
        for w in 0..nw {
            for (k, s) in atm.species.iter().enumerate() {
                ext[w][k] = s.extinction_per_m(w);
                scat[w][k] = s.scattering_per_m[w];
            }
        }
        Coefficients {
            ext,
            scat,
            sun: atm.sun_irradiance.clone(),
            albedo: atm.ground_albedo.clone(),
        }
    }
}

/// One line's geometry and view-side transmittance, shared by every sun
/// node at its radius: the atmosphere is spherical, so a line from radius
/// r with local zenith cosine μ crosses the same densities whatever the
/// sun (the uniform line sets are fixed in the local frame; only the
/// source along them depends on the sun).
pub(crate) struct LineTrace {
    /// The line meets the ground (it then starts from the lit ground).
    ground: bool,
    /// Length to the ground or the top, m.
    t_end: f64,
    /// March nodes (distance from the node, m; trapezoid weight, m, not
    /// used by the march: see `weights`).
    nodes: Vec<(f64, f64)>,
    /// The exponential integrator's weight of each march node's source
    /// function, per wavelength, `[node][w]` (dimensionless,
    /// [`optics::source_function_weights`]), times the node's
    /// single-scattering albedo ω₀ = σ_s/σ_t: G = Σ_n S′_n W_n + T_end
    /// L_ground with S′ = J/σ_s the tabulated scattered radiance
    /// ([`MsField::add_source_function`]). Empty when the line contributes nothing (its far end is on
    /// the shadow table's night side).
    weights: Vec<f32>,
    /// The same for an emission J per metre ([`optics::emission_weights`],
    /// m): single scattering's, whose source jumps at the planet's shadow.
    emission: Vec<f32>,
    /// Transmittance from the node to the line's far end, per wavelength.
    end_trans: Vec<f32>,
}

/// What a march's source gives at each node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// The emission per metre J (W m⁻³ sr⁻¹ nm⁻¹): single scattering.
    Emission,
    /// The scattered radiance S′ = J/σ_s (the source function divided by
    /// the single-scattering albedo): the tabulated orders.
    Function,
}

impl LineTrace {
    /// The trace of the line from radius `r` along local direction `dl`
    /// (z up); `None` when the line has no length (on the top, looking up).
    fn new(
        atm: &Atmosphere,
        shadow: &ShadowTable,
        ext32: &[Vec<f32>],
        r: f64,
        dl: DVec3,
        (steps, spread): (u32, f64),
    ) -> Option<Self> {
        let x = DVec3::new(0.0, 0.0, r);
        let d = dl.normalize();
        let span =
            crate::physics::geometry::shell_span(x, d, atm.planet_radius_m, atm.top_radius_m)?;
        Some(Self::along(
            atm,
            shadow,
            ext32,
            r,
            d,
            span.t_end,
            span.hits_ground,
            (steps, spread),
        ))
    }

    /// The trace of a ray of known length `t_end` (m) from radius `r` along
    /// unit local direction `d`, ending on the ground or not (a sky table's
    /// view ray: every azimuth and every sun at that radius shares it).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn along(
        atm: &Atmosphere,
        shadow: &ShadowTable,
        ext32: &[Vec<f32>],
        r: f64,
        d: DVec3,
        t_end: f64,
        ground: bool,
        steps: (u32, f64),
    ) -> Self {
        let x = DVec3::new(0.0, 0.0, r);
        Self::from_point(atm, shadow, ext32, x, d.z, d, t_end, ground, steps)
    }

    /// The trace of the line from planet-centred `x` along unit `d` (sun
    /// along +Z), `t_end` m long, ending on the ground or not: one line of
    /// one node (the sun cap's, which turn with the sun).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn at(
        atm: &Atmosphere,
        shadow: &ShadowTable,
        ext32: &[Vec<f32>],
        x: DVec3,
        d: DVec3,
        t_end: f64,
        ground: bool,
        steps: (u32, f64),
    ) -> Self {
        let mu = x.dot(d) / x.length();
        Self::from_point(atm, shadow, ext32, x, mu, d, t_end, ground, steps)
    }

    /// The trace from `x` with zenith cosine `mu` along `d`: the nodes, then
    /// the view-side columns as differences of columns to the top along the
    /// line (the trapezoid over the line's nodes was 2 s faster in the
    /// default bake but raised the twilight median error from 4.5 % to
    /// 5.4 %), then their optical depths and the exponential integrator's
    /// weights.
    #[allow(clippy::too_many_arguments)]
    fn from_point(
        atm: &Atmosphere,
        shadow: &ShadowTable,
        ext32: &[Vec<f32>],
        x: DVec3,
        mu: f64,
        d: DVec3,
        t_end: f64,
        ground: bool,
        (steps, spread): (u32, f64),
    ) -> Self {
        let r = x.length();
        let nw = ext32.first().map_or(0, |e| e.len());
        let k = atm.species.len();
        let mut nodes = Vec::new();
        ray_nodes(r, mu, t_end, steps, &mut nodes);
        if spread > 0.0 {
            super::sky::depth_spread_nodes(atm, ext32, r, mu, spread, &mut nodes);
        }
        let dir = if ground { -d } else { d };
        let mut trace = LineTrace {
            ground,
            t_end,
            nodes,
            weights: Vec::new(),
            emission: Vec::new(),
            end_trans: Vec::new(),
        };
        let Some(c_x) = shadow.columns(x, dir) else {
            return trace;
        };
        let n_nodes = trace.nodes.len();
        let mut depth = vec![0.0f64; n_nodes * nw];
        for (n, &(t, _)) in trace.nodes.iter().enumerate() {
            let c_y = shadow.columns(x + d * t, dir).unwrap_or(c_x);
            let tau = &mut depth[n * nw..(n + 1) * nw];
            for j in 0..k {
                let c = if ground {
                    c_y[j] - c_x[j]
                } else {
                    c_x[j] - c_y[j]
                }
                .max(0.0);
                for (v, e) in tau.iter_mut().zip(&ext32[j]) {
                    *v += *e as f64 * c;
                }
            }
            // The table's columns are interpolated: keep the depth from
            // the node non-decreasing along the line.
            if n > 0 {
                for w in 0..nw {
                    depth[n * nw + w] = depth[n * nw + w].max(depth[(n - 1) * nw + w]);
                }
            }
        }
        let mut weights = vec![0.0f64; n_nodes * nw];
        optics::source_function_weights(&depth, nw, &mut weights);
        // Times ω₀ at each node (the table holds J/σ_s, the weights are
        // for J/σ_t).
        for (n, &(t, _)) in trace.nodes.iter().enumerate() {
            let rho = optics::densities_at(atm, x + d * t);
            for w in 0..nw {
                let (mut scat, mut ext) = (0.0, 0.0);
                for (j, sp) in atm.species.iter().enumerate() {
                    scat += sp.scattering_per_m[w] * rho[j];
                    ext += ext32[j][w] as f64 * rho[j];
                }
                weights[n * nw + w] *= if ext > 0.0 { scat / ext } else { 0.0 };
            }
        }
        trace.weights = weights.iter().map(|&v| v as f32).collect();
        let ts: Vec<f64> = trace.nodes.iter().map(|&(t, _)| t).collect();
        optics::emission_weights(&ts, &depth, nw, &mut weights);
        trace.emission = weights.iter().map(|&v| v as f32).collect();
        trace.end_trans = depth[(n_nodes - 1) * nw..]
            .iter()
            .map(|&t| (-t).exp() as f32)
            .collect();
        trace
    }
}

/// [`march`] along a shared trace from the node `x` along `d` (the trace's
/// line placed at this node): the same sums over the same nodes.
/// `source(y, out)` adds, per wavelength, at `y` toward the node, what
/// `kind` says: the emission J (W m⁻³ sr⁻¹ nm⁻¹) or the source function
/// S = J/σ_t′ (W m⁻² sr⁻¹ nm⁻¹).
#[allow(clippy::too_many_arguments)]
pub(crate) fn march_traced(
    trace: &LineTrace,
    x: DVec3,
    d: DVec3,
    kind: Source,
    source: &dyn Fn(DVec3, &mut [f64]),
    ground_radiance: &dyn Fn(DVec3, &mut [f64]),
    src: &mut [f64],
    out: &mut [f64],
) {
    let nw = out.len();
    out.iter_mut().for_each(|o| *o = 0.0);
    if trace.weights.is_empty() {
        return;
    }
    let weights = match kind {
        Source::Emission => &trace.emission,
        Source::Function => &trace.weights,
    };
    for (n, &(t, _)) in trace.nodes.iter().enumerate() {
        let wn = &weights[n * nw..(n + 1) * nw];
        if wn.iter().all(|&v| v == 0.0) {
            continue;
        }
        src.iter_mut().for_each(|s| *s = 0.0);
        source(x + d * t, src);
        for w in 0..nw {
            out[w] += src[w] * wn[w] as f64;
        }
    }
    if trace.ground {
        ground_radiance(x + d * trace.t_end, src);
        for w in 0..nw {
            out[w] += trace.end_trans[w] as f64 * src[w];
        }
    }
}

/// Marches one line from `x` along look direction `d` (sun along +Z):
/// returns per wavelength ∫ J T ds + T_end · L_ground, where the source
/// function S = J/σ_t is single scattering's or the tabulated order-n one, and
/// `ground_radiance` gives the Lambert-reflected radiance at a ground
/// point (per wavelength): `march_traced` along the line's own trace.
#[allow(clippy::too_many_arguments)]
pub fn march(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    coef_ext: &[[f64; MAX_SPECIES]],
    x: DVec3,
    d: DVec3,
    t_end: f64,
    ground: bool,
    steps: u32,
    kind: Source,
    source: &dyn Fn(DVec3, &mut [f64]),
    ground_radiance: &dyn Fn(DVec3, &mut [f64]),
    out: &mut [f64],
) {
    let nw = out.len();
    let ext32: Vec<Vec<f32>> = (0..atm.species.len())
        .map(|j| (0..nw).map(|w| coef_ext[w][j] as f32).collect())
        .collect();
    let trace = LineTrace::at(atm, shadow, &ext32, x, d, t_end, ground, (steps, 0.0));
    let mut scratch = vec![0.0; nw];
    march_traced(
        &trace,
        x,
        d,
        kind,
        source,
        ground_radiance,
        &mut scratch,
        out,
    );
}

/// Ring edges of the cap about the sun sampled densely by the first two
/// orders' lines, degrees from the sun (the aureole: single-scattered
/// light peaks there, as the aerosol's phase function does, falling by 10×
/// from 0° to 15° at g = 0.8). The rings widen with the distance from the
/// sun, as the aureole flattens.
pub const SUN_CAP_RINGS_DEG: [f64; 11] =
    [0.0, 1.0, 2.0, 3.5, 5.5, 8.0, 11.0, 15.0, 20.0, 26.0, 33.0];
/// Lines per ring of the cap (each ring's sectors of equal solid angle).
pub const SUN_CAP_RING_LINES: [usize; 10] = [1, 3, 4, 6, 6, 8, 8, 8, 10, 10];
/// Half-angle of the cap about the sun, degrees (the last ring's edge).
pub const SUN_CAP_HALF_ANGLE_DEG: f64 = SUN_CAP_RINGS_DEG[SUN_CAP_RINGS_DEG.len() - 1];
/// Lines in the cap.
pub const SUN_CAP_LINES: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < SUN_CAP_RING_LINES.len() {
        n += SUN_CAP_RING_LINES[i];
        i += 1;
    }
    n
};

/// The sectors of the cap about the unit (local) sun direction `s`: per
/// sector (ring, index in the ring), its centre direction (the middle of
/// its cosine and azimuth range) and its solid angle, sr; with a positive
/// `per_sector`, also `per_sector`² stratified sample directions in it. Sectors
/// come ring by ring from the sun outward.
fn sun_cap_sectors(s: DVec3, per_sector: usize) -> Vec<(DVec3, f64, Vec<DVec3>)> {
    let helper = if s.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let e1 = s.cross(helper).normalize();
    let e2 = s.cross(e1);
    let at = |cos_t: f64, phi: f64| {
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        (s * cos_t + e1 * (sin_t * phi.cos()) + e2 * (sin_t * phi.sin())).normalize()
    };
    let mut out = Vec::with_capacity(SUN_CAP_LINES);
    for (ring, &n) in SUN_CAP_RING_LINES.iter().enumerate() {
        let c0 = SUN_CAP_RINGS_DEG[ring].to_radians().cos();
        let c1 = SUN_CAP_RINGS_DEG[ring + 1].to_radians().cos();
        // Stagger alternate rings by half a sector.
        let offset = 0.5 * (ring % 2) as f64;
        let d_phi = 2.0 * std::f64::consts::PI / n as f64;
        for j in 0..n {
            let phi0 = d_phi * (j as f64 + offset);
            let centre = if ring == 0 {
                s
            } else {
                at(0.5 * (c0 + c1), phi0 + 0.5 * d_phi)
            };
            let mut samples = Vec::with_capacity(per_sector * per_sector);
            for a in 0..per_sector {
                let c = c0 + (c1 - c0) * (a as f64 + 0.5) / per_sector as f64;
                for b in 0..per_sector {
                    samples.push(at(c, phi0 + d_phi * (b as f64 + 0.5) / per_sector as f64));
                }
            }
            out.push((
                centre,
                2.0 * std::f64::consts::PI * (c0 - c1) / n as f64,
                samples,
            ));
        }
    }
    out
}

/// Elevation edges of the twilight band, degrees from the local horizontal
/// (negative below it), finest within 2° of it. A field node with the sun
/// more than [`TWILIGHT_BAND_SUN_DEG`] below its horizon lies in the
/// planet's shadow or near it, and the light it receives comes from the
/// sunlit air far toward the sun, seen within a few degrees of the
/// horizontal: the rays just below it reach the lit air beyond their
/// tangent point, the rays above it leave the atmosphere first, the rays
/// below the horizon's dip (3° at 10 km, 10° at 100 km) end on the dark
/// ground. The uniform lines, 20° apart, hit or miss that band by chance:
/// measured (session 15, the default bake against
/// `docs/data/twilight-reference.jsonl`), the ground's zenith with the sun
/// 18° below, orders ≥ 2, +66 % with 26 × 4 lines, +21 % with 26 × 8,
/// −26 % with 64 × 4; the 10 km horizon away from the sun 8–14° below,
/// order 2, −28 to −85 %. With the band (its lines in the early and the
/// late sets), luminance median / p90 / worst: the sun 6–12° below 2.6 /
/// 12.7 / 38 → 1.7 / 6.0 / 9.2 %, 12–18° below 17.7 / 84 / 111 → 7.6 /
/// 17.7 / 37 %, the day and the sun 0–6° below unchanged. A band of 13 rows
/// 1° apart and 12 sectors: the same within 0.3 points, 60 % more field
/// time; without the band in the late sets: 12–18° p90 20 %.
pub const TWILIGHT_BAND_EDGES_DEG: [f64; 11] = [
    -10.0, -7.0, -5.0, -3.5, -2.5, -1.5, -0.5, 0.5, 1.5, 3.0, 6.0,
];
/// Half-width in azimuth of the twilight band about the sun's azimuth,
/// degrees, and its sectors' count across it (22.5° each).
pub const TWILIGHT_BAND_AZIMUTH_DEG: (f64, usize) = (90.0, 8);
/// Below this elevation of the local sun, degrees, a field node's lines
/// include the twilight band ([`TWILIGHT_BAND_EDGES_DEG`]); above it the
/// sun's cap does (a node with the sun above or below its horizon has one
/// or the other). −4° until session 16,
/// which left nodes with the sun 0–4° below their horizon with the uniform
/// lines alone: the fog with the sun 2° below was 9.3 % off by median
/// (orders ≥ 2 toward the sun near the ground −11 to −13 %), 6.4 % with
/// the band from 0°; the low-sun set's worst 9.7 → 6.1 %, the twilight
/// medians of every aerosol load 0.05–0.4 points lower, the day as it was;
/// the field's stage 14 % longer.
pub const TWILIGHT_BAND_SUN_DEG: f64 = 0.0;
/// Samples per band sector and axis.
const BAND_SAMPLES_PER_SECTOR: usize = 3;

/// Whether a field node whose local sun is `sun` (unit, z up) has the
/// twilight band's lines.
fn has_twilight_band(sun: DVec3) -> bool {
    sun.z < TWILIGHT_BAND_SUN_DEG.to_radians().sin()
}

/// Whether the local direction `q` (x toward the sun's azimuth, z up) lies
/// in the twilight band.
fn in_twilight_band(q: DVec3) -> bool {
    let edges = TWILIGHT_BAND_EDGES_DEG;
    let elevation = q.z.clamp(-1.0, 1.0).asin().to_degrees();
    let azimuth = q.y.atan2(q.x).to_degrees().abs();
    elevation >= edges[0]
        && elevation < edges[edges.len() - 1]
        && azimuth < TWILIGHT_BAND_AZIMUTH_DEG.0
}

/// The twilight band's sectors ([`TWILIGHT_BAND_EDGES_DEG`] by
/// [`TWILIGHT_BAND_AZIMUTH_DEG`]): per sector its centre direction (mid
/// elevation and azimuth, local frame), its solid angle (sr) and
/// `per_sector`² stratified sample directions in it (equal areas: uniform
/// in the sine of the elevation and in azimuth).
fn twilight_band_sectors(per_sector: usize) -> Vec<(DVec3, f64, Vec<DVec3>)> {
    let edges = TWILIGHT_BAND_EDGES_DEG;
    let (half, n_phi) = TWILIGHT_BAND_AZIMUTH_DEG;
    let d_phi = 2.0 * half.to_radians() / n_phi as f64;
    let at = |sin_e: f64, phi: f64| {
        let cos_e = (1.0 - sin_e * sin_e).max(0.0).sqrt();
        DVec3::new(cos_e * phi.cos(), cos_e * phi.sin(), sin_e)
    };
    let mut out = Vec::new();
    for w in edges.windows(2) {
        let (s0, s1) = (w[0].to_radians().sin(), w[1].to_radians().sin());
        let sin_mid = (0.5 * (w[0] + w[1])).to_radians().sin();
        for j in 0..n_phi {
            let phi0 = -half.to_radians() + d_phi * j as f64;
            let n = per_sector as f64;
            let phi_at = |b: usize| phi0 + d_phi * (b as f64 + 0.5) / n;
            let samples = sector_samples((s0, s1), per_sector, phi_at, 1.0);
            out.push((at(sin_mid, phi0 + 0.5 * d_phi), (s1 - s0) * d_phi, samples));
        }
    }
    out
}

/// `n`² equal-area sample directions of a sector of elevation (local
/// frame, z up): rows uniform in the sine of the elevation's magnitude
/// over `sin_range`, column `b` at azimuth `phi_at(b)`; `sign` −1 mirrors
/// the sector below the horizon. Shared by [`ring_lines`] and
/// [`twilight_band_sectors`].
fn sector_samples(
    (s0, s1): (f64, f64),
    n: usize,
    phi_at: impl Fn(usize) -> f64,
    sign: f64,
) -> Vec<DVec3> {
    let mut samples = Vec::with_capacity(n * n);
    for a in 0..n {
        let sin_e = s0 + (s1 - s0) * (a as f64 + 0.5) / n as f64;
        let cos_e = (1.0 - sin_e * sin_e).max(0.0).sqrt();
        for b in 0..n {
            let phi = phi_at(b);
            samples.push(DVec3::new(
                cos_e * phi.cos(),
                cos_e * phi.sin(),
                sign * sin_e,
            ));
        }
    }
    samples
}

/// One uniform line: its direction in the local frame (x toward the sun's
/// azimuth, z up) and the part of the sphere it stands for, as sample
/// directions with their solid angles (sr).
#[derive(Debug, Clone)]
pub(crate) struct UniformLine {
    /// Direction (unit).
    pub dir: DVec3,
    /// Its part of the sphere.
    pub samples: Vec<(DVec3, f64)>,
}

/// The uniform lines: a spherical Fibonacci set of `n` directions, each
/// standing for its Voronoi cell ([`CELL_SAMPLES`] Fibonacci samples). The
/// same in every sun node's local frame (their traces are shared).
/// Measured and not kept: splitting the cells that straddle the horizon
/// into a line above and one below it (each at its part's centroid) made
/// the clear day median 0.49 → 0.96 % (the line above stands at a higher,
/// darker elevation than the part's mean), and bands of lines crowded
/// toward the horizon left the zenith 37° from its nearest line (hazy
/// zenith +11 %).
pub(crate) fn uniform_lines(n: usize) -> Vec<UniformLine> {
    if n == 0 {
        return Vec::new();
    }
    let dirs = fibonacci_sphere(n);
    let d_omega = 4.0 * std::f64::consts::PI / CELL_SAMPLES as f64;
    let mut parts = vec![Vec::new(); n];
    for q in fibonacci_sphere(CELL_SAMPLES) {
        let mut best = 0;
        for (l, d) in dirs.iter().enumerate() {
            if q.dot(*d) > q.dot(dirs[best]) + 1e-12 {
                best = l;
            }
        }
        parts[best].push((q, d_omega));
    }
    dirs.into_iter()
        .zip(parts)
        .map(|(dir, samples)| UniformLine { dir, samples })
        .collect()
}

/// About `n` lines on rings of elevation (local frame, z up) whose edges
/// lie on the horizon and crowd toward it, each line standing for its ring
/// sector, so no line's part straddles the horizontal plane. The upper
/// hemisphere's `rings` edges are at 90° × (i / rings)^[`RING_EDGE_POWER`]
/// of elevation, the top ring a single zenith cap; the lower hemisphere
/// mirrors it. A ring's sectors (evenly spaced in azimuth from the sun's,
/// the first centred on it) number its solid angle over the mean part's,
/// at least `min_sectors`. Each line lies at its sector's centre
/// (mid-elevation, mid-azimuth) and its part is a grid of equal-area
/// samples (`RING_SAMPLES` × `RING_SAMPLES`). (Measured: lines at their
/// parts' centres of area, which integrate |μ| exactly, gave τ 2's day
/// median 2.20 % against 1.91 %, and every hazy load's a little worse.)
pub(crate) fn ring_lines(n: usize, rings: usize, min_sectors: usize) -> Vec<UniformLine> {
    use std::f64::consts::{FRAC_PI_2, PI};
    if n == 0 || rings == 0 {
        return Vec::new();
    }
    let edge = |i: usize| FRAC_PI_2 * (i as f64 / rings as f64).powf(RING_EDGE_POWER);
    let mean_part = 4.0 * PI / n as f64;
    let mut out = Vec::new();
    for sign in [1.0, -1.0] {
        for ring in 0..rings {
            let (e0, e1) = (edge(ring), edge(ring + 1));
            let (s0, s1) = (e0.sin(), e1.sin());
            let ring_omega = 2.0 * PI * (s1 - s0);
            let sectors = if ring + 1 == rings {
                1
            } else {
                ((ring_omega / mean_part).round() as usize).max(min_sectors)
            };
            let d_phi = 2.0 * PI / sectors as f64;
            let at = |sin_e: f64, phi: f64| {
                let cos_e = (1.0 - sin_e * sin_e).max(0.0).sqrt();
                DVec3::new(cos_e * phi.cos(), cos_e * phi.sin(), sign * sin_e)
            };
            let d_omega = ring_omega / (sectors * RING_SAMPLES * RING_SAMPLES) as f64;
            for j in 0..sectors {
                let phi_c = d_phi * j as f64;
                let dir = if sectors == 1 {
                    DVec3::new(0.0, 0.0, sign)
                } else {
                    at((0.5 * (e0 + e1)).sin(), phi_c)
                };
                let n = RING_SAMPLES as f64;
                let phi_at = |b: usize| phi_c + d_phi * ((b as f64 + 0.5) / n - 0.5);
                let samples = sector_samples((s0, s1), RING_SAMPLES, phi_at, sign)
                    .into_iter()
                    .map(|q| (q, d_omega))
                    .collect();
                out.push(UniformLine { dir, samples });
            }
        }
    }
    out
}

/// Rings per hemisphere of the late lines ([`ring_lines`]). Measured
/// (session 10, against the Fibonacci set of the same count): the ground's
/// horizon toward a sun 30° up, aerosol optical depth 1, −6.5 % → −1.1 %
/// (orders ≥ 3 had been 15 % low: a Fibonacci line's part straddling the
/// horizon gave the bright sky's radiance to the dark ground or the
/// reverse); τ 2 there −10 % → −3 %; the day medians of `earth-hazy` 0.95
/// → 0.84 % and τ 1 1.50 → 1.25 %, the clear sky's unchanged. On rings
/// for the first two orders as well, every load's median was worse
/// (`earth` 0.48 → 0.64 %, `earth-hazy` 0.88 → 1.34 %): their sun's cap
/// and aureole want the Fibonacci set's even coverage.
const LATE_RINGS: usize = 8;
/// Edge exponent of [`ring_lines`]: above 1 the rings thin toward the
/// horizon.
const RING_EDGE_POWER: f64 = 1.5;
/// Fewest sectors of a ring below the zenith cap (`ring_lines`) in the
/// clear sky ([`MsSizes::late_ring_min_sectors`]).
pub const RING_MIN_SECTORS: u32 = 4;
/// Samples per sector and axis ([`ring_lines`]).
const RING_SAMPLES: usize = 6;

/// The lines of one sun node and the sphere partitioned among them.
pub(crate) struct LineSet {
    /// Per line: local direction, owning cell, weight in its cell's mean
    /// (the solid angle it stands for, sr), weight in the quadrature of
    /// the irradiance and harmonics (sr; the uniform lines' whole parts, 0
    /// for the cap's lines).
    pub lines: Vec<(DVec3, usize, f64, f64)>,
    /// The partition: sample directions, each with its line and solid
    /// angle (sr); they sum to 4π.
    pub samples: Vec<(DVec3, usize, f64)>,
    /// Per line: the ring of the sun's cap it stands for (its sector), or
    /// `None` (a uniform line, a cell's centre). Single scattering along a
    /// cap line takes the phase function averaged over its ring's cosine
    /// range ([`ring_mean_phase`]), so its radiance is the sector's mean.
    pub cap_ring: Vec<Option<usize>>,
}

/// Lines per sun node. With no uniform lines (one line per direction, the
/// paper's) the directions themselves, each standing for its Voronoi cell.
/// Otherwise the `uniform` lines, and, with `sun_cap` (the local sun per
/// sun node) above the horizon, the cap's ring sectors
/// ([`sun_cap_sectors`]): the part of the sphere
/// within [`SUN_CAP_HALF_ANGLE_DEG`] of the sun belongs to the cap's lines,
/// the rest to the uniform lines (a uniform line whose centre lies in the
/// cap gives its outer part to the nearest uniform line outside). The
/// cap's lines weigh only in the cell means and the sources, not in the
/// irradiance quadrature (measured: with the cap there the horizontal
/// harmonics and the diffuse table drifted apart, 1.7 % → 3.4 %). Cells
/// left without a line get their centre (weights 0: it only keeps the
/// cell's mean defined).
fn line_sets(
    cells: &[Cells],
    m: usize,
    uniform: &[UniformLine],
    sun_local: &[DVec3],
    with_cap: bool,
) -> Vec<LineSet> {
    cells
        .iter()
        .enumerate()
        .map(|(i, c)| {
            if uniform.is_empty() {
                return LineSet::of_cells(c);
            }
            let owner = |q: DVec3| nearest_direction(&c.dirs, q);
            let cos_cap = SUN_CAP_HALF_ANGLE_DEG.to_radians().cos();
            // Only for a sun above the horizon (measured: with the sun below
            // it the cap made twilight worse).
            let sun = Some(sun_local[i]).filter(|s| with_cap && s.z > 0.0);
            let band = has_twilight_band(sun_local[i]);
            let in_cap =
                |q: DVec3| sun.is_some_and(|s| q.dot(s) > cos_cap) || (band && in_twilight_band(q));
            let lines: Vec<(DVec3, usize, f64, f64)> = uniform
                .iter()
                .map(|u| {
                    (
                        u.dir,
                        owner(u.dir),
                        0.0,
                        u.samples.iter().map(|s| s.1).sum(),
                    )
                })
                .collect();
            let outside_index: Vec<usize> = (0..uniform.len())
                .filter(|&q| !in_cap(uniform[q].dir))
                .collect();
            let outside: Vec<DVec3> = outside_index.iter().map(|&q| uniform[q].dir).collect();
            let mut samples = Vec::new();
            for (q, u) in uniform.iter().enumerate() {
                let to = if in_cap(u.dir) { None } else { Some(q) };
                for &(dir, d) in &u.samples {
                    if in_cap(dir) {
                        continue;
                    }
                    let to = to.unwrap_or_else(|| outside_index[nearest_direction(&outside, dir)]);
                    samples.push((dir, to, d));
                }
            }
            let mut set = LineSet {
                cap_ring: vec![None; lines.len()],
                lines,
                samples,
            };
            if let Some(s) = sun {
                let rings: Vec<usize> = SUN_CAP_RING_LINES
                    .iter()
                    .enumerate()
                    .flat_map(|(ring, &n)| std::iter::repeat_n(ring, n))
                    .collect();
                let sectors = sun_cap_sectors(s, CAP_SAMPLES_PER_SECTOR);
                set.push_sectors(sectors, |k| Some(rings[k]), owner);
            }
            if band {
                let sectors = twilight_band_sectors(BAND_SAMPLES_PER_SECTOR);
                set.push_sectors(sectors, |_| None, owner);
            }
            for k in 0..set.samples.len() {
                let (_, q, d) = set.samples[k];
                set.lines[q].2 += d;
            }
            for l in 0..m {
                if c.solid_angle[l] > 0.0
                    && !set.lines.iter().any(|(_, o, w, _)| *o == l && *w > 0.0)
                {
                    set.lines.push((c.dirs[l], l, 0.0, 0.0));
                    set.cap_ring.push(None);
                }
            }
            set
        })
        .collect()
}

/// The index of the direction of `dirs` nearest to `q` (the first of
/// equals).
fn nearest_direction(dirs: &[DVec3], q: DVec3) -> usize {
    let mut best = 0;
    for (l, d) in dirs.iter().enumerate() {
        if q.dot(*d) > q.dot(dirs[best]) + 1e-12 {
            best = l;
        }
    }
    best
}

impl LineSet {
    /// One line per direction of the cells (the paper's sampling rays),
    /// each standing for its Voronoi cell.
    fn of_cells(c: &Cells) -> Self {
        let lines: Vec<(DVec3, usize, f64, f64)> = c
            .dirs
            .iter()
            .copied()
            .enumerate()
            .map(|(l, d)| (d, l, c.solid_angle[l], c.solid_angle[l]))
            .collect();
        let d_omega = 4.0 * std::f64::consts::PI / CELL_SAMPLES as f64;
        LineSet {
            cap_ring: vec![None; lines.len()],
            lines,
            samples: c.samples.iter().map(|&(q, l)| (q, l, d_omega)).collect(),
        }
    }

    /// Appends a line per sector (centre direction, solid angle in sr,
    /// sample directions), each owning its sector's samples (equal shares
    /// of its solid angle): the sun's cap or the twilight band. `ring(k)`
    /// is sector k's cap ring, `owner` the cell of a direction. The lines'
    /// weights are summed from the samples afterwards.
    fn push_sectors(
        &mut self,
        sectors: Vec<(DVec3, f64, Vec<DVec3>)>,
        ring: impl Fn(usize) -> Option<usize>,
        owner: impl Fn(DVec3) -> usize,
    ) {
        for (k, (dir, w, ss)) in sectors.into_iter().enumerate() {
            let q = self.lines.len();
            self.lines.push((dir, owner(dir), 0.0, 0.0));
            self.cap_ring.push(ring(k));
            let d = w / ss.len() as f64;
            self.samples.extend(ss.into_iter().map(|x| (x, q, d)));
        }
    }
}

/// The phase function `phase` (sr⁻¹) averaged over the cosine range of the
/// sun cap's ring `ring` (between [`SUN_CAP_RINGS_DEG`]`[ring]` and
/// `[ring + 1]` from the sun; a sector's solid angle is uniform in the
/// cosine, so this is the mean over any of the ring's sectors): 16 pieces
/// even in the angle, 8 Gauss–Legendre points each. A line at a sector's
/// centre, the sun itself for the innermost ring, would otherwise weigh a
/// forward peak narrower than its sector (g = 0.99: 0.6° wide inside the
/// 1° disc) as if it filled the sector (measured: +10 % sky 8° from the
/// sun from the second order on).
pub(crate) fn ring_mean_phase(phase: &crate::physics::phase::Phase, ring: usize) -> f64 {
    let (t0, t1) = (
        SUN_CAP_RINGS_DEG[ring].to_radians(),
        SUN_CAP_RINGS_DEG[ring + 1].to_radians(),
    );
    let pieces = 16;
    let integral: f64 = (0..pieces)
        .map(|n| {
            let a = t0 + (t1 - t0) * n as f64 / pieces as f64;
            let b = t0 + (t1 - t0) * (n + 1) as f64 / pieces as f64;
            // ∫ p(cos θ) d(cos θ) over the piece, = ∫ p sin θ dθ.
            optics::gauss_legendre_8(|t| phase.eval(t.cos()) * t.sin(), a, b)
        })
        .sum();
    integral / (t0.cos() - t1.cos())
}

/// A phase function tabulated over
/// u = sin(θ/2) = √((1 − cos θ)/2), θ the scattering angle: nodes evenly
/// spaced in the angle near forward, where the aerosol's peak is, and read
/// with one square root (no arccosine). 2048 nodes: the interpolation is
/// within 1e-4 of the function for g = 0.8 (tested).
pub struct PhaseTable {
    values: Vec<f64>,
}

impl PhaseTable {
    const NODES: usize = 2048;

    /// Tabulates `phase`.
    pub fn new(phase: &crate::physics::phase::Phase) -> Self {
        let values = (0..Self::NODES)
            .map(|i| {
                let u = i as f64 / (Self::NODES - 1) as f64;
                phase.eval(1.0 - 2.0 * u * u)
            })
            .collect();
        PhaseTable { values }
    }

    /// Tabulates the mean of `phase` over a cap of solid angle
    /// `solid_angle` (sr) whose centre lies at the scattering angle of each
    /// node: the integral of the phase function over a sample's own piece
    /// of the sphere, divided by the piece, so that a sum over samples
    /// (each standing for its piece) integrates a forward peak narrower
    /// than the samples' spacing (g = 0.99: 0.6° wide, against 1.8° between
    /// the uniform lines' samples) without missing it or hitting it.
    /// Beyond ten cap radii from forward the point value (the peak is
    /// resolved there).
    pub fn cap_mean(phase: &crate::physics::phase::Phase, solid_angle: f64) -> Self {
        let cos_rho = (1.0 - solid_angle / (2.0 * std::f64::consts::PI)).clamp(-1.0, 1.0);
        let rho = cos_rho.acos();
        // Radial: 4 pieces even in the cosine from the centre (area-uniform),
        // 8 Gauss–Legendre points each; around: 16 midpoints over the half
        // circle (the cap is symmetric about the plane through forward).
        const AROUND: usize = 16;
        let values = (0..Self::NODES)
            .map(|i| {
                let u = i as f64 / (Self::NODES - 1) as f64;
                let cos_t = 1.0 - 2.0 * u * u;
                let theta = cos_t.clamp(-1.0, 1.0).acos();
                if theta > 10.0 * rho {
                    return phase.eval(cos_t);
                }
                let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                let ring = |c: f64| {
                    let s = (1.0 - c * c).max(0.0).sqrt();
                    (0..AROUND)
                        .map(|n| {
                            let psi = std::f64::consts::PI * (n as f64 + 0.5) / AROUND as f64;
                            phase.eval((cos_t * c + sin_t * s * psi.cos()).clamp(-1.0, 1.0))
                        })
                        .sum::<f64>()
                        / AROUND as f64
                };
                let pieces = 4;
                let sum: f64 = (0..pieces)
                    .map(|n| {
                        let a = 1.0 - (1.0 - cos_rho) * n as f64 / pieces as f64;
                        let b = 1.0 - (1.0 - cos_rho) * (n + 1) as f64 / pieces as f64;
                        optics::gauss_legendre_8(ring, b, a)
                    })
                    .sum();
                sum / (1.0 - cos_rho)
            })
            .collect();
        PhaseTable { values }
    }

    /// The phase function at scattering cosine `cos_theta`, sr⁻¹.
    #[inline]
    pub fn eval(&self, cos_theta: f64) -> f64 {
        let u = (0.5 * (1.0 - cos_theta)).clamp(0.0, 1.0).sqrt();
        let x = u * (Self::NODES - 1) as f64;
        let i = (x as usize).min(Self::NODES - 2);
        let f = x - i as f64;
        self.values[i] * (1.0 - f) + self.values[i + 1] * f
    }
}

/// Samples per cap sector (this squared) in the lines' quadrature of the
/// sphere ([`line_kernels`]).
const CAP_SAMPLES_PER_SECTOR: usize = 4;

/// Eq. (6)'s F̄ with the lines as the cells: for one sun node's lines,
/// per source direction (μ-major over the source table's (μ, cos φ)
/// nodes), per scattering constituent, per line, the phase function
/// integrated over the line's part of the sphere
/// ([`LineSet::samples`]), `[(a, b)][species][line]`. Each line's own
/// radiance then stands for its part of the sphere, not the mean of its
/// cell: with a peak narrower than a cell, the mean moved light across the
/// cell (the sun's aureole, 8° wide, spread over a cell 40° wide, fed the
/// zenith: `earth-hazy`'s zenith 13 % too bright with cell means).
fn line_kernels(phases: &SampleKernels, sizes: &MsSizes, set: &LineSet) -> Vec<f32> {
    let nl = set.lines.len();
    let classes: Vec<usize> = set.samples.iter().map(|s| phases.class(s.2)).collect();
    let mut t =
        vec![0f32; (sizes.source_mu * sizes.source_azimuth) as usize * phases.tables.len() * nl];
    let mut acc = vec![0.0f64; nl];
    let mut cosines = vec![0.0f64; nl];
    let mut at = 0;
    for a in 0..sizes.source_mu {
        for b in 0..sizes.source_azimuth {
            let omega = source_direction(sizes, a, b);
            if sizes.first_moment_kernels {
                for (c, line) in cosines.iter_mut().zip(&set.lines) {
                    *c = line.0.dot(omega);
                }
            }
            for (tables, &mean_cosine) in phases.tables.iter().zip(&phases.mean_cosines) {
                acc.iter_mut().for_each(|v| *v = 0.0);
                for ((q, l, d), &c) in set.samples.iter().zip(&classes) {
                    acc[*l] += tables[c].eval(q.dot(omega)) * d;
                }
                if sizes.first_moment_kernels {
                    tilt_to_mean_cosine(&mut acc, &cosines, mean_cosine);
                }
                for (o, v) in t[at..at + nl].iter_mut().zip(&acc) {
                    *o = *v as f32;
                }
                at += nl;
            }
        }
    }
    t
}

/// Tilts a line kernel row (`row[l]` = F̄_l(ω), `cosines[l]` = d_l·ω for
/// the line directions d_l) to the phase function's mean cosine
/// `mean_cosine`, keeping its sum: F̄′_l = F̄_l e^{κ c_l} Σ F̄ / Σ F̄ e^{κ c},
/// κ by Newton's method (the mean is increasing in κ, its derivative the
/// tilted variance of c).
///
/// The light a line's part scatters forward is handed to the line's
/// direction, so the discrete kernel spreads each scattering wider than
/// the phase function (discrete ordinates' angular false scattering):
/// τ 2's aerosol (Cornette–Shanks g = 0.8, mean cosine 0.8436), the late
/// kernel's 104 lines gave 0.825 by mean and 0.762 near the horizontal,
/// and its late orders came out too flat in azimuth (orders ≥ 4 at the
/// ground's horizon −5 % toward and +7 % away from a sun 35° up). Keeping
/// both the scattered energy and the asymmetry factor is the condition of
/// Hunter and Guo's phase-function normalisation for discrete ordinates
/// (Int. J. Heat Mass Transfer 55, 2012, "Conservation of asymmetry
/// factor in phase function discretization"), which reaches it with a
/// correction matrix; the exponential tilt here is a simpler way to the
/// same two conditions that keeps every weight positive. A row with no
/// light, or whose lines cannot reach the mean (all on one side of it),
/// is left as it is.
fn tilt_to_mean_cosine(row: &mut [f64], cosines: &[f64], mean_cosine: f64) {
    let moments = |kappa: f64| {
        let (mut w0, mut w1, mut w2) = (0.0, 0.0, 0.0);
        for (v, c) in row.iter().zip(cosines) {
            let e = v * (kappa * c).exp();
            w0 += e;
            w1 += e * c;
            w2 += e * c * c;
        }
        (w0, w1, w2)
    };
    let (sum, first, _) = moments(0.0);
    let reachable = cosines
        .iter()
        .zip(row.iter())
        .filter(|(_, v)| **v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), (c, _)| {
            (lo.min(*c), hi.max(*c))
        });
    if sum <= 0.0 || !(reachable.0 < mean_cosine && mean_cosine < reachable.1) {
        return;
    }
    if (first / sum - mean_cosine).abs() < 1e-12 {
        return;
    }
    let mut kappa = 0.0f64;
    for _ in 0..50 {
        let (w0, w1, w2) = moments(kappa);
        let mean = w1 / w0;
        let variance = (w2 / w0 - mean * mean).max(1e-12);
        let step = ((mean_cosine - mean) / variance).clamp(-5.0, 5.0);
        kappa = (kappa + step).clamp(-200.0, 200.0);
        if step.abs() < 1e-10 {
            break;
        }
    }
    let (w0, _, _) = moments(kappa);
    let scale = sum / w0;
    for (v, c) in row.iter_mut().zip(cosines) {
        *v *= (kappa * c).exp() * scale;
    }
}

/// The phase tables of the line kernels: per scattering species, one per
/// distinct solid angle of the partition's samples ([`PhaseTable::cap_mean`]).
struct SampleKernels {
    /// Per species, the phase function's mean cosine
    /// ([`crate::physics::phase::Phase::mean_cosine`]).
    mean_cosines: Vec<f64>,
    /// The distinct sample solid angles, sr, increasing.
    solid_angles: Vec<f64>,
    /// [species][class].
    tables: Vec<Vec<PhaseTable>>,
}

impl SampleKernels {
    fn new(phases: &[&crate::physics::phase::Phase], sets: &[&LineSet]) -> Self {
        let mut solid_angles: Vec<f64> = sets
            .iter()
            .flat_map(|s| s.samples.iter().map(|x| x.2))
            .collect();
        solid_angles.sort_by(f64::total_cmp);
        solid_angles.dedup_by(|a, b| (*a - *b).abs() <= 1e-9 * b.abs());
        let tables = phases
            .par_iter()
            .map(|p| {
                solid_angles
                    .iter()
                    .map(|&d| PhaseTable::cap_mean(p, d))
                    .collect()
            })
            .collect();
        SampleKernels {
            mean_cosines: phases.iter().map(|p| p.mean_cosine()).collect(),
            solid_angles,
            tables,
        }
    }

    /// The class of a sample of solid angle `d` (the nearest tabulated).
    fn class(&self, d: f64) -> usize {
        let i = self.solid_angles.partition_point(|&x| x < d);
        match i {
            0 => 0,
            i if i >= self.solid_angles.len() => self.solid_angles.len() - 1,
            i if d - self.solid_angles[i - 1] < self.solid_angles[i] - d => i - 1,
            i => i,
        }
    }
}

/// The line kernels F̄ of a field: each distinct one once
/// ([`line_kernels`]: per source direction, scattering species and line),
/// and per sun node which one its early and its late lines take.
struct LineKernels {
    /// The distinct kernels.
    distinct: Vec<Vec<f32>>,
    /// Per sun node, its early lines' kernel (an index into `distinct`).
    early: Vec<usize>,
    /// Per sun node, its late lines' kernel.
    late: Vec<usize>,
}

impl LineKernels {
    /// Per sun node, the kernel of the early (`late` false) or the late
    /// lines.
    fn per_node(&self, late: bool) -> Vec<&[f32]> {
        let index = if late { &self.late } else { &self.early };
        index.iter().map(|&k| &self.distinct[k][..]).collect()
    }
}

/// The line kernels of a field's early and late line sets. Nodes with the
/// same partition share one: the early sets of the capless nodes (the sun
/// below the horizon), those with and those without the twilight band
/// ([`TWILIGHT_BAND_SUN_DEG`]), and the late sets (no cap) likewise;
/// every capped node has its own. The distinct kernels are computed in
/// parallel.
fn line_kernels_per_sun_node(
    atm: &Atmosphere,
    scat_species: &[usize],
    sizes: &MsSizes,
    line_sets_early: &[LineSet],
    line_sets_late: &[LineSet],
    sun_local: &[DVec3],
    uniform_lines_empty: bool,
) -> LineKernels {
    let phase_tables = {
        let phases: Vec<&crate::physics::phase::Phase> = scat_species
            .iter()
            .map(|&kk| &atm.species[kk].phase)
            .collect();
        let sets: Vec<&LineSet> = line_sets_early.iter().chain(line_sets_late).collect();
        SampleKernels::new(&phases, &sets)
    };
    #[derive(PartialEq, Clone, Copy)]
    enum Key {
        Late { band: bool },
        Capless { band: bool },
        Capped(usize),
    }
    let band = |i: usize| !uniform_lines_empty && has_twilight_band(sun_local[i]);
    let capless = |i: usize| sun_local[i].z <= 0.0 || uniform_lines_empty;
    let early_key = |i: usize| match capless(i) {
        true => Key::Capless { band: band(i) },
        false => Key::Capped(i),
    };
    let late_key = |i: usize| Key::Late { band: band(i) };
    // Each distinct key with the first node that has it.
    let mut jobs: Vec<(Key, usize)> = Vec::new();
    for i in 0..sizes.sun as usize {
        for key in [late_key(i), early_key(i)] {
            if !jobs.iter().any(|(k, _)| *k == key) {
                jobs.push((key, i));
            }
        }
    }
    let distinct: Vec<Vec<f32>> = jobs
        .par_iter()
        .map(|&(key, i)| match key {
            Key::Late { .. } => line_kernels(&phase_tables, sizes, &line_sets_late[i]),
            _ => line_kernels(&phase_tables, sizes, &line_sets_early[i]),
        })
        .collect();
    let index = |key: Key| {
        jobs.iter()
            .position(|(k, _)| *k == key)
            .expect("every node's key has a kernel")
    };
    let nodes = 0..sizes.sun as usize;
    LineKernels {
        distinct,
        early: nodes.clone().map(|i| index(early_key(i))).collect(),
        late: nodes.map(|i| index(late_key(i))).collect(),
    }
}

/// The next order's scattered radiance S′ = J/σ_s on the source table's
/// nodes, one slab per (radius, sun) node ([radius][sun] order, each
/// [μ][cos φ][w] in lanes of `nw_stride`), from this order's line radiances
/// (`results[node][lines_at..]`) and each sun node's line kernels
/// (`kernels[sun node]`): J = Σ_k σ_s,k Σ_l F̄_k,l(ω) G_l (eq. 6) and σ_s the scattering
/// coefficient at the node's radius (S′ is smooth in the radius; J and
/// J/σ_t are not).
fn next_order_source(
    atm: &Atmosphere,
    field: &MsField,
    coef: &Coefficients,
    scat_species: &[usize],
    results: &[Vec<f64>],
    lines_at: usize,
    kernels: &[&[f32]],
) -> Vec<Vec<f32>> {
    let s = field.sizes;
    let (nw, nws, k) = (field.nw, field.nw_stride, atm.species.len());
    let field_ref = field;
    let coef_ref = coef;
    (0..s.radius * s.sun)
        .into_par_iter()
        .map(|ji| {
            let (j, i) = (ji / s.sun, ji % s.sun);
            let r = field_ref.radius(j);
            let h = r - atm.planet_radius_m;
            let node = (i * s.radius + j) as usize;
            let mut slab = vec![0f32; (s.source_mu * s.source_azimuth) as usize * nws];
            let inv_sigma: Vec<f64> = (0..nw)
                .map(|w| {
                    let sigma: f64 = (0..k)
                        .map(|kk| coef_ref.scat[w][kk] * atm.species[kk].density.at(h))
                        .sum();
                    if sigma > 0.0 { 1.0 / sigma } else { 0.0 }
                })
                .collect();
            let kernel = kernels[i as usize];
            let result = &results[node];
            let n_lines = (result.len() - lines_at) / nw;
            // The lines' radiance as f32 rows of whole lanes.
            let mut g32 = vec![0f32; n_lines * nws];
            for q in 0..n_lines {
                for w in 0..nw {
                    g32[q * nws + w] = result[lines_at + q * nw + w] as f32;
                }
            }
            // Per constituent and wavelength: σ_s,k ρ_k / σ_s.
            let coefs: Vec<Vec<f32>> = scat_species
                .iter()
                .map(|&kk| {
                    let rho = atm.species[kk].density.at(h);
                    let mut c = vec![0f32; nws];
                    for w in 0..nw {
                        c[w] = (coef_ref.scat[w][kk] * rho * inv_sigma[w]) as f32;
                    }
                    c
                })
                .collect();
            let per_dir = kernel.len() / (s.source_mu * s.source_azimuth) as usize;
            let directions = (s.source_mu * s.source_azimuth) as usize;
            for (si, c) in coefs.iter().enumerate() {
                if c.iter().all(|&v| v == 0.0) {
                    continue;
                }
                // SOURCE_BLOCK directions at a time: each line's radiance
                // lanes are loaded once for all of them.
                for first in (0..directions).step_by(SOURCE_BLOCK) {
                    let block = SOURCE_BLOCK.min(directions - first);
                    let fbar: [&[f32]; SOURCE_BLOCK] = std::array::from_fn(|b| {
                        let ab = first + b.min(block - 1);
                        &kernel[ab * per_dir + si * n_lines..][..n_lines]
                    });
                    for chunk in 0..nws / SOURCE_LANES {
                        let sums = kernel_block_sums(&fbar, &g32, nws, chunk * SOURCE_LANES);
                        let cv = &c[chunk * SOURCE_LANES..][..SOURCE_LANES];
                        for (b, sum) in sums.iter().enumerate().take(block) {
                            let at = (first + b) * nws + chunk * SOURCE_LANES;
                            for ((o, a), cv) in
                                slab[at..at + SOURCE_LANES].iter_mut().zip(sum).zip(cv)
                            {
                                *o += a * cv;
                            }
                        }
                    }
                }
            }
            slab
        })
        .collect()
}

/// Directions of the source table summed together in
/// [`next_order_source`].
const SOURCE_BLOCK: usize = 4;

/// Σ_q `fbar[b][q]` · `g32[q][lane..lane + SOURCE_LANES]` for each of the
/// block's rows `b` (`g32` rows of `nws` lanes): one load of a line's
/// lanes serves every row, the sums stay in registers.
#[inline]
fn kernel_block_sums(
    fbar: &[&[f32]; SOURCE_BLOCK],
    g32: &[f32],
    nws: usize,
    lane: usize,
) -> [[f32; SOURCE_LANES]; SOURCE_BLOCK] {
    let n = g32.len() / nws;
    let fbar: [&[f32]; SOURCE_BLOCK] = fbar.map(|f| &f[..n]);
    let mut sums = [[0f32; SOURCE_LANES]; SOURCE_BLOCK];
    for q in 0..n {
        let g: &[f32; SOURCE_LANES] = g32[q * nws + lane..][..SOURCE_LANES]
            .try_into()
            .expect("whole lanes");
        for (sum, f) in sums.iter_mut().zip(&fbar) {
            let f = f[q];
            for l in 0..SOURCE_LANES {
                sum[l] += f * g[l];
            }
        }
    }
    sums
}

/// The convergence estimate of the orders: per wavelength the running total
/// of the field's radiance and the last order's sum.
struct ColourTails {
    /// CIE x̄, ȳ, z̄ bin weights per wavelength sample.
    fold: [Vec<f64>; 3],
    running: Vec<f64>,
    last: Vec<f64>,
    /// What the previous order predicted the orders after it would add,
    /// per wavelength (infinite before the second order).
    predicted: Vec<f64>,
}

/// What [`ColourTails::add`] estimates after an order.
struct TailEstimate {
    /// What the orders not computed would add, as a share of the total so
    /// far, in the CIE channel where that share is largest.
    remaining: f64,
    /// How far the previous order's geometric prediction of everything
    /// after it missed this order plus its own prediction, as a share of
    /// the total so far (largest of X, Y, Z): how well a geometric series
    /// describes the orders now.
    misprediction: f64,
    /// Per wavelength, the geometric tail over this order, r/(1 − r) (r:
    /// this order's ratio to the one before; 0 when this order is dark,
    /// infinite when it did not shrink).
    factors: Vec<f64>,
}

impl ColourTails {
    fn new(wavelengths: &crate::physics::spectrum::Wavelengths) -> Self {
        let nw = wavelengths.len();
        ColourTails {
            fold: crate::physics::spectrum::ColourFold::new(wavelengths).weights,
            running: vec![0.0; nw],
            last: vec![0.0; nw],
            predicted: vec![f64::INFINITY; nw],
        }
    }

    /// Adds an order (its radiance, [node][line][w]) and returns what the
    /// orders not computed yet would add as a share of the total so far:
    /// per wavelength a geometric tail (this order's sum times r/(1 − r), r
    /// its ratio to the order before; infinite when it did not shrink),
    /// folded to CIE X, Y and Z, the largest of the three. (Measured:
    /// stopping when the last order's luminance share fell below the
    /// tolerance left 0.8 % of the 396 nm light and 0.2 % of Z out of a
    /// conservative atmosphere over a white ground, where Y had
    /// converged. Per wavelength sample instead of per colour, the
    /// 375–402 nm bin, whose orders shrink by only 0.45 and which weighs
    /// little in Z, kept the default bake 3 orders longer.)
    fn add(&mut self, order: &[f64]) -> TailEstimate {
        let nw = self.running.len();
        let mut tails = vec![0.0f64; nw];
        let mut factors = vec![0.0f64; nw];
        let mut missed = vec![0.0f64; nw];
        for w in 0..nw {
            let this: f64 = order.chunks(nw).map(|g| g[w]).sum();
            self.running[w] += this;
            let ratio = if self.last[w] > 0.0 {
                this / self.last[w]
            } else {
                f64::INFINITY
            };
            self.last[w] = this;
            factors[w] = if this <= 0.0 {
                0.0
            } else if ratio < 1.0 {
                ratio / (1.0 - ratio)
            } else {
                f64::INFINITY
            };
            tails[w] = if this <= 0.0 { 0.0 } else { this * factors[w] };
            missed[w] = if self.predicted[w].is_finite() && tails[w].is_finite() {
                (self.predicted[w] - (this + tails[w])).abs()
            } else {
                f64::INFINITY
            };
            self.predicted[w] = tails[w];
        }
        TailEstimate {
            remaining: self.share(&tails),
            misprediction: self.share(&missed),
            factors,
        }
    }

    /// The light of every order so far, per wavelength.
    fn running(&self) -> &[f64] {
        &self.running
    }

    /// `values` (per wavelength) as a share of the total so far, folded to
    /// CIE X, Y and Z (the colour matching functions' positive lobes): the
    /// largest of the three.
    fn share(&self, values: &[f64]) -> f64 {
        self.fold
            .iter()
            .map(|f| {
                let total: f64 = f.iter().zip(&self.running).map(|(a, b)| a * b).sum();
                let part: f64 = f
                    .iter()
                    .zip(values)
                    .map(|(a, b)| if *a > 0.0 { a * b } else { 0.0 })
                    .sum();
                if total > 0.0 { part / total } else { 0.0 }
            })
            .fold(0.0f64, f64::max)
    }
}

/// What the marches of one order share ([`march_node`]).
struct OrderPass<'a> {
    atm: &'a Atmosphere,
    shadow: &'a ShadowTable,
    field: &'a MsField,
    coef: &'a Coefficients,
    /// Extinction per unit density, [species][w], f32.
    ext32: &'a [Vec<f32>],
    /// The order (1: single scattering as the source).
    order: u32,
    /// From order 3 on: the late line set.
    late: bool,
    /// Steps per line of the lines traced here.
    steps: u32,
    /// Cells (sampling directions) per sun node.
    m: usize,
    /// Lines per sun node: (local direction, cell, cell weight, quadrature weight).
    lines: &'a [Vec<(DVec3, usize, f64, f64)>],
    /// Lines per cell of this set (more than 1: uniform lines).
    lines_per_direction: u32,
    /// The uniform lines' shared traces, [radius][line].
    traces: &'a [Vec<Option<LineTrace>>],
    /// The early set's cap rings per sun node and line.
    cap_rings: &'a [Vec<Option<usize>>],
    /// The phase function averaged over each cap ring, [species][ring].
    ring_phase: &'a [Vec<f64>],
    /// The Lambert-reflected radiance of the previous order at a ground point.
    ground_radiance: &'a (dyn Fn(DVec3, &mut [f64]) + Sync),
}

impl OrderPass<'_> {
    /// Marches one of this order's lines from the node `x` along `d`
    /// (field frame, sun along +Z) along its `trace`, into `g` (per
    /// wavelength): order 1 from the sun's light scattered once toward −d
    /// (its phase averaged over the early set's cap `ring` when the line
    /// has one: only in the first orders' set), later orders from the previous order's tabulated source.
    fn march_line(
        &self,
        trace: &LineTrace,
        (x, d): (DVec3, DVec3),
        ring: Option<usize>,
        src_scratch: &mut [f64],
        g: &mut [f64],
    ) {
        let (atm, field, nw) = (self.atm, self.field, self.field.nw);
        let first = self.order == 1;
        // Order 1: the phase functions depend only on the line (the sun
        // is +Z), so β_s,k p_k E is folded per line; the wavelength loops
        // run in f32 over contiguous arrays. (Built for order 1 only:
        // later orders read the table.)
        let emission = SunEmission {
            atm,
            shadow: self.shadow,
            ext32: self.ext32,
            scat_sun: if first {
                sun_scattering(atm, self.coef, self.ring_phase, ring, d.dot(DVec3::Z))
            } else {
                vec![Vec::new(); atm.species.len()]
            },
            scratch: std::cell::RefCell::new((
                vec![0.0f32; if first { nw } else { 0 }],
                vec![0.0f32; if first { nw } else { 0 }],
            )),
        };
        let single = |y: DVec3, out: &mut [f64]| emission.add(y, out);
        let tabulated = |y: DVec3, out: &mut [f64]| {
            let levels = &field.ln_level_current;
            field.add_source_in(&field.source_current, levels, y, d, out);
        };
        let source: &dyn Fn(DVec3, &mut [f64]) = if first { &single } else { &tabulated };
        let kind = if first {
            Source::Emission
        } else {
            Source::Function
        };
        march_traced(
            trace,
            x,
            d,
            kind,
            source,
            &self.ground_radiance,
            src_scratch,
            g,
        );
    }
}

impl<'a> OrderPass<'a> {
    /// Order `order`'s pass: the first two orders' lines, steps and shared
    /// traces, or from order 3 the late orders' (rings of elevation);
    /// `ground_radiance` the Lambert ground of the previous order.
    fn new(
        (atm, shadow, field, coef): (
            &'a Atmosphere,
            &'a ShadowTable,
            &'a MsField,
            &'a Coefficients,
        ),
        inputs: &'a OrderInputs,
        lines: &'a FieldLines,
        order: u32,
        ground_radiance: &'a (dyn Fn(DVec3, &mut [f64]) + Sync),
    ) -> Self {
        let late = order >= 3;
        let sizes = field.sizes;
        OrderPass {
            atm,
            shadow,
            field,
            coef,
            ext32: &inputs.ext32,
            order,
            late,
            steps: if late { inputs.late_steps } else { sizes.steps },
            m: lines.m,
            lines: if late {
                &lines.lines_late
            } else {
                &lines.lines
            },
            lines_per_direction: if late {
                lines.late_lpd
            } else {
                sizes.lines_per_direction
            },
            traces: if late {
                &inputs.traces_late
            } else {
                &inputs.traces
            },
            cap_rings: &lines.cap_rings,
            ring_phase: &lines.ring_phase,
            ground_radiance,
        }
    }
}

/// Order 1's emission along a line: the sunlight scattered toward −d per
/// metre at a point, J(y) = Σ_k β_s,k ρ_k(y) p_k E_sun T_sun(y) (eq. (1)'s
/// integrand; T_sun from the summed shadow table's columns toward the sun,
/// +Z in the field frame), with `scat_sun` from [`sun_scattering`] for the
/// line's direction; the wavelength loops in f32 over contiguous arrays.
struct SunEmission<'a> {
    atm: &'a Atmosphere,
    shadow: &'a ShadowTable,
    /// Extinction per constituent and wavelength, m⁻¹ (f32).
    ext32: &'a [Vec<f32>],
    /// β_s,k p_k E_sun per constituent and wavelength.
    scat_sun: Vec<Vec<f32>>,
    /// (optical depth, emission) per wavelength, reused per point.
    scratch: std::cell::RefCell<(Vec<f32>, Vec<f32>)>,
}

impl SunEmission<'_> {
    /// Adds J(y) to `out` (per wavelength, W m⁻³ sr⁻¹ nm⁻¹ per unit sun);
    /// nothing in the planet's shadow.
    fn add(&self, y: DVec3, out: &mut [f64]) {
        let Some(c) = self.shadow.columns(y, DVec3::Z) else {
            return;
        };
        let rho = optics::densities_at(self.atm, y);
        let mut guard = self.scratch.borrow_mut();
        let (tr, val) = &mut *guard;
        tr.iter_mut().for_each(|v| *v = 0.0);
        val.iter_mut().for_each(|v| *v = 0.0);
        for j in 0..self.atm.species.len() {
            let (cj, rj) = (c[j] as f32, rho[j] as f32);
            for ((t, v), (e, sc)) in tr
                .iter_mut()
                .zip(val.iter_mut())
                .zip(self.ext32[j].iter().zip(&self.scat_sun[j]))
            {
                *t -= e * cj;
                *v += sc * rj;
            }
        }
        for ((o, t), v) in out.iter_mut().zip(tr.iter()).zip(val.iter()) {
            *o += (v * crate::physics::fastmath::exp_neg_f32(*t)) as f64;
        }
    }
}

/// Order 1's scattering of the sunlight toward a line with scattering
/// cosine `cos` (the sun is +Z in the field frame), per constituent and
/// wavelength: β_s,k p_k(cos) E_sun (W m⁻² nm⁻¹ sr⁻¹ per unit density, in
/// f32 for the march's inner loops), the phase averaged over the line's
/// cap ring when it has one (eq. 1's source; [`ring_mean_phase`]).
fn sun_scattering(
    atm: &Atmosphere,
    coef: &Coefficients,
    ring_phase: &[Vec<f64>],
    ring: Option<usize>,
    cos: f64,
) -> Vec<Vec<f32>> {
    let nw = atm.wavelengths.len();
    atm.species
        .iter()
        .enumerate()
        .map(|(kk, s)| {
            let ph = match ring {
                Some(ring) => ring_phase[kk][ring],
                None => s.phase.eval(cos),
            };
            (0..nw)
                .map(|w| (coef.scat[w][kk] * ph * coef.sun[w]) as f32)
                .collect()
        })
        .collect()
}

/// Turns a node's cell sums into means: weighted by the lines' solid
/// angles, or plain where a cell's only line has weight 0 (cells with no
/// line stay 0). `out`'s first `count.len()` × `nw` values are the cells'.
fn cell_means(out: &mut [f64], plain: &[f64], weight_sum: &[f64], count: &[u32], nw: usize) {
    let m = count.len();
    for l in 0..m {
        let cell = l * nw..(l + 1) * nw;
        if weight_sum[l] > 0.0 {
            let ws = weight_sum[l];
            out[cell].iter_mut().for_each(|v| *v /= ws);
        } else if count[l] > 0 {
            let c = count[l] as f64;
            for (o, p) in out[cell.clone()].iter_mut().zip(&plain[cell]) {
                *o = p / c;
            }
        }
    }
}

/// A node's running sums while its lines are marched ([`march_node`]'s
/// output layout in `out`; the cells' plain sums, weights and counts).
struct NodeSums<'s> {
    out: &'s mut [f64],
    plain: &'s mut [f64],
    weight_sum: &'s mut [f64],
    count: &'s mut [u32],
}

/// Adds line `q` of cell `l` (local direction `dl`, its cell weight and its
/// quadrature weight) with radiance `g` (per wavelength) to a node's sums:
/// its cell's weighted and plain means, the horizontal irradiance from
/// above (uniform lines) and from below, the spherical-harmonic projection
/// and the line's own radiance. `layout`: (cells, wavelengths, the
/// projection's and the lines' offsets in `out`, whether the lines are a
/// uniform set).
fn add_line(
    sums: &mut NodeSums<'_>,
    (m, nw, sh_at, lines_at, uniform_lines): (usize, usize, usize, usize, bool),
    (q, l, dl, line_weight, quad_weight): (usize, usize, DVec3, f64, f64),
    g: &[f64],
) {
    for w in 0..nw {
        sums.out[l * nw + w] += g[w] * line_weight;
        sums.plain[l * nw + w] += g[w];
    }
    sums.out[lines_at + q * nw..lines_at + (q + 1) * nw].copy_from_slice(g);
    sums.weight_sum[l] += line_weight;
    sums.count[l] += 1;
    if uniform_lines && dl.z > 0.0 {
        for w in 0..nw {
            sums.out[m * nw + w] += g[w] * dl.z * quad_weight;
        }
    }
    if dl.z < 0.0 {
        for w in 0..nw {
            sums.out[(m + 1) * nw + w] -= g[w] * dl.z * quad_weight;
        }
    }
    // The projection: the uniform lines as a quadrature of
    // the sphere (the cap's lines only refine the cell
    // means), or (one line per cell, the paper's) the cells'
    // solid angles.
    let weight = quad_weight;
    if weight > 0.0 {
        let y = skytables_formats::sh::basis(dl.x as f32, dl.y as f32, dl.z as f32);
        for kq in 0..IRRADIANCE_SH_COUNT {
            let f = y[kq] as f64 * weight;
            for w in 0..nw {
                sums.out[sh_at + kq * nw + w] += g[w] * f;
            }
        }
    }
}

/// Marches every line of field node `node` ([sun][radius] order) for one
/// order. Returns the node's cell means of G (m × nw), the horizontal
/// irradiance from above and from below (nw each), the radiance's
/// spherical-harmonic projection (IRRADIANCE_SH_COUNT × nw) and each
/// line's own radiance (lines × nw). `own` holds the traces of the node's
/// own lines (the cap's, the cells' centres'), made on first use.
fn march_node(ctx: &OrderPass<'_>, node: usize, own: &mut Vec<LineTrace>) -> Vec<f64> {
    let (atm, shadow, field_ref, ext32) = (ctx.atm, ctx.shadow, ctx.field, ctx.ext32);
    let (steps, m) = (ctx.steps, ctx.m);
    let (order_lines, order_traces, cap_rings) = (ctx.lines, ctx.traces, ctx.cap_rings);
    let sizes = field_ref.sizes;
    let nw = field_ref.nw;
    let order_lpd = ctx.lines_per_direction;
    let mut own_line = 0;
    let (i, j) = ((node as u32) / sizes.radius, (node as u32) % sizes.radius);
    let mu_s = field_ref.mu_s(i);
    let r = field_ref.radius(j);
    let x = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
    let (e_sun, e_y, up) = local_frame(x);
    // Cell means of G (m × nw), then the line-based horizontal
    // irradiance (nw) when the lines are a uniform set.
    // Then the radiance's spherical-harmonic projection
    // (IRRADIANCE_SH_COUNT × nw).
    // Then each line's own radiance (lines × nw), which the
    // next order's source reads ([`line_kernels`]).
    // (After the horizontal irradiance from above, the one from
    // below, nw.)
    let sh_at = (m + 2) * nw;
    let lines_at = (m + 2 + IRRADIANCE_SH_COUNT) * nw;
    let n_lines = order_lines[i as usize].len();
    let mut out = vec![0.0; lines_at + n_lines * nw];
    let mut count = vec![0u32; m];
    // Weighted cell means (weights: the lines' solid angles), with
    // the plain mean as the fallback for cells whose only line
    // has weight 0.
    let mut weight_sum = vec![0.0f64; m];
    let mut plain = vec![0.0f64; m * nw];
    let mut g = vec![0.0; nw];
    let uniform_lines = order_lpd > 1;
    let node_traces = &order_traces[j as usize];
    let mut src_scratch = vec![0.0; nw];
    for (q, &(dl, l, line_weight, quad_weight)) in order_lines[i as usize].iter().enumerate() {
        let d = (e_sun * dl.x + e_y * dl.y + up * dl.z).normalize();
        // The line's trace: the radius's shared one, or the node's own
        // (the cap's and cell centres' lines turn with the sun), made the
        // first time an order marches it; none if the line leaves at once.
        let trace = match node_traces.get(q) {
            Some(Some(t)) => t,
            Some(None) => continue,
            None => {
                let shell = (atm.planet_radius_m, atm.top_radius_m);
                let Some(span) = crate::physics::geometry::shell_span(x, d, shell.0, shell.1)
                else {
                    continue;
                };
                if own.len() == own_line {
                    let ends = (span.t_end, span.hits_ground);
                    let spread = line_spread(&sizes);
                    own.push(LineTrace::at(
                        atm,
                        shadow,
                        ext32,
                        x,
                        d,
                        ends.0,
                        ends.1,
                        (steps, spread),
                    ));
                }
                own_line += 1;
                &own[own_line - 1]
            }
        };
        let early_cap = ctx.order == 1 && !ctx.late;
        let ring = if early_cap {
            cap_rings[i as usize][q]
        } else {
            None
        };
        ctx.march_line(trace, (x, d), ring, &mut src_scratch, &mut g);
        add_line(
            &mut NodeSums {
                out: &mut out,
                plain: &mut plain,
                weight_sum: &mut weight_sum,
                count: &mut count,
            },
            (m, nw, sh_at, lines_at, uniform_lines),
            (q, l, dl, line_weight, quad_weight),
            &g,
        );
    }
    cell_means(&mut out, &plain, &weight_sum, &count, nw);
    out
}

/// Computes the field, order by order, up to `sizes.max_order`. `tolerance`:
/// stop when the orders left out would add less than this fraction of the
/// running total in each of CIE X, Y and Z (`ColourTails`), the orders
/// left out added as a geometric tail or a Krylov remainder
/// ([`Summation::Accelerated`]); the outcome is `MsField::convergence`.
pub fn precompute_multiple(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    sizes: MsSizes,
    tolerance: f64,
) -> MsField {
    precompute_multiple_summed(atm, shadow, sizes, tolerance, Summation::Accelerated)
}

/// How [`precompute_multiple_summed`] ends the series of orders.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Summation {
    /// Compute orders until the rest would add less than the tolerance.
    EveryOrder,
    /// As `EveryOrder`, but once the orders fall off as one geometric
    /// series to the tolerance (from order [`EXTRAPOLATE_FROM_ORDER`] on,
    /// and the rest at most [`EXTRAPOLATED_SHARE_MAX`]), add the rest as
    /// the last order's geometric tail ([`Convergence::Extrapolated`]).
    /// Measured: the default bake stops at 5 orders instead of 7 and
    /// `earth-hazy` at 8 instead of 12 (docs/performance.md).
    ExtrapolateTail,
    /// As `ExtrapolateTail` where the geometric tail qualifies first;
    /// else, from order 3 on, the orders' sum extrapolated in the Krylov
    /// space of their states ([`crate::tables::krylov`]): once two
    /// successive fits agree on the total to the tolerance and what the
    /// orders marched leave out is at most
    /// [`krylov::REMAINDER_SHARE_MAX`], that remainder is marched once more
    /// and added ([`Convergence::Accelerated`]). Measured: aerosol optical
    /// depth 2 stops after 10 orders instead of 16 (docs/performance.md
    /// "Session 28"); the default bake is unchanged (the tail after 5).
    Accelerated,
}

/// The slabs `keep` of `v` along an axis of `total` nodes, `v` laid out
/// `[outer][axis][inner]` ([`MsField::on_file_nodes`]).
fn kept_slabs<T: Copy>(v: &[T], outer: usize, total: usize, keep: &[usize]) -> Vec<T> {
    let inner = v.len() / (outer * total);
    (0..outer)
        .flat_map(|o| keep.iter().map(move |&i| (o * total + i) * inner))
        .flat_map(|at| v[at..at + inner].iter().copied())
        .collect()
}

/// A field's radius axis: `file` nodes uniform in ρ = √(r² − R²) from the
/// ground to the top (the file's field sections'), with the lowest `split`
/// intervals each halved at its ρ midpoint.
#[derive(Debug, Clone, Copy)]
struct FieldRadiusAxis {
    file: u32,
    split: u32,
    /// Planet and top radii, m.
    radii: (f64, f64),
    /// 1/√(top² − R²), computed once ([`mapping::radius_coord_from_rho`]).
    inv_rho_max: f64,
}

impl FieldRadiusAxis {
    fn new(file: u32, split: u32, radii: (f64, f64)) -> Self {
        let rho_max = ((radii.1 - radii.0) * (radii.1 + radii.0)).max(0.0).sqrt();
        FieldRadiusAxis {
            file,
            split,
            radii,
            inv_rho_max: if rho_max > 0.0 { 1.0 / rho_max } else { 0.0 },
        }
    }

    /// Radius of node `j`, m.
    fn value(&self, j: u32) -> f64 {
        let x = if j < 2 * self.split {
            j as f64 / 2.0
        } else {
            (j - self.split) as f64
        };
        mapping::radius_value(self.file, self.radii.0, self.radii.1, x)
    }

    /// Node coordinate of radius `r` (m): the file axis's, twice it in the
    /// split intervals.
    #[inline]
    fn coord(&self, r: f64) -> f64 {
        let planet = self.radii.0;
        let rho = ((r - planet) * (r + planet)).max(0.0).sqrt();
        let x = mapping::radius_coord_from_rho(rho, self.inv_rho_max, self.file);
        let split = self.split as f64;
        if x < split { 2.0 * x } else { x + split }
    }
}

/// A field's sun axis: Bruneton's mapping with `file` nodes from
/// [`MS_MU_S_MIN`] to 1 and `extra` nodes inserted into its top interval
/// as a [`SunCosineZenith`](skytables_formats::layout::AxisMapping::SunCosineZenith)
/// axis has them; its constants computed once, so that a source lookup
/// or a ground hit only maps its own sun.
#[derive(Debug, Clone, Copy)]
struct FieldSunAxis {
    /// Bruneton's nodes (the file's field sections').
    file: u32,
    /// Nodes added in its top interval.
    extra: u32,
    /// Planet and top radii, m.
    radii: (f64, f64),
    shell: mapping::Shell<f64>,
    /// 1/A of Bruneton's axis ([`mapping::sun_inverse_span`]).
    inv_big_a: f64,
    /// Bruneton's fraction where its top interval begins
    /// ([`mapping::sun_top_fraction`]).
    a_top: f64,
    /// The intervals `split.0..split.1` of the axis above (Bruneton's with
    /// the nodes added at the top) are each halved at their coordinate's
    /// midpoint ([`MsSizes::split_twilight_sun`]).
    split: (u32, u32),
}

impl FieldSunAxis {
    fn new(file: u32, extra: u32, radii: (f64, f64)) -> Self {
        let shell = mapping::Shell::<f64>::of(radii.0, radii.1);
        let big_a = mapping::sun_fraction(&shell, radii.0, MS_MU_S_MIN);
        let inv_big_a = if big_a > 0.0 { 1.0 / big_a } else { 0.0 };
        FieldSunAxis {
            file,
            extra,
            radii,
            shell,
            inv_big_a,
            a_top: mapping::sun_top_fraction(inv_big_a, file),
            split: (0, 0),
        }
    }

    /// The same axis with its intervals between the sun
    /// [`TWILIGHT_SPLIT_ELEVATION_DEG`] below the horizon and the horizon
    /// halved.
    fn with_twilight_split(self) -> Self {
        let low = -TWILIGHT_SPLIT_ELEVATION_DEG.to_radians().sin();
        let n = self.file + self.extra;
        let first = (0..n).find(|&p| self.unsplit_value(p as f64) >= low);
        let last = (0..n).rev().find(|&p| self.unsplit_value(p as f64) <= 0.0);
        match (first, last) {
            (Some(a), Some(b)) if b > a => FieldSunAxis {
                split: (a, b),
                ..self
            },
            _ => self,
        }
    }

    /// Nodes the split adds.
    fn added(&self) -> u32 {
        self.split.1 - self.split.0
    }

    /// Every node: the file's, those added at the top and in twilight.
    fn count(&self) -> u32 {
        self.file + self.extra + self.added()
    }

    /// The nodes that are Bruneton's (the file's field sections'), in
    /// order: all but those added in twilight and at the top, then the
    /// zenith.
    fn file_nodes(&self) -> Vec<usize> {
        let (a, b) = self.split;
        let of = |p: u32| {
            (if p < a {
                p
            } else if p <= b {
                a + 2 * (p - a)
            } else {
                p + (b - a)
            }) as usize
        };
        (0..self.file - 1)
            .map(of)
            .chain([self.count() as usize - 1])
            .collect()
    }

    /// Sun zenith cosine at coordinate `x` of the axis before the split.
    fn unsplit_value(&self, x: f64) -> f64 {
        let (planet, top) = self.radii;
        let n = self.file + self.extra;
        mapping::sun_zenith_value(n, self.extra, planet, top, MS_MU_S_MIN, x)
    }

    /// Sun zenith cosine of node `i` ([`mapping::sun_zenith_value`], the
    /// split intervals' midpoints in its coordinate).
    fn value(&self, i: u32) -> f64 {
        let (a, b) = self.split;
        let i = i as f64;
        let (a, b) = (a as f64, b as f64);
        let x = if i < a {
            i
        } else if i <= a + 2.0 * (b - a) {
            a + 0.5 * (i - a)
        } else {
            i - (b - a)
        };
        self.unsplit_value(x)
    }

    /// Node coordinate of sun zenith cosine `mu_s`
    /// ([`mapping::sun_zenith_coord_from_fraction`]; with no added nodes
    /// [`mapping::sun_coord`]'s).
    fn coord(&self, mu_s: f64) -> f64 {
        let a = mapping::sun_fraction(&self.shell, self.radii.0, mu_s);
        let n = self.file + self.extra;
        let x =
            mapping::sun_zenith_coord_from_fraction(a, self.inv_big_a, self.a_top, n, self.extra);
        let (a, b) = (self.split.0 as f64, self.split.1 as f64);
        if x < a {
            x
        } else if x < b {
            a + 2.0 * (x - a)
        } else {
            x + (b - a)
        }
    }
}

/// The Lambert-reflected radiance at ground point `g` (planet-centred,
/// m) that lines starting on the ground carry into the next order (the
/// paper's §5 ground term, the initial value of eq. (8)): albedo/π times
/// the previous order's ground irradiance, interpolated in μ_s over the
/// nodes of the field's `sun_axis` (`prev[sun][w]`, W m⁻² nm⁻¹), into `out[w]`
/// (W m⁻² sr⁻¹ nm⁻¹).
fn lambert_ground(
    atm: &Atmosphere,
    coef: &Coefficients,
    sun_axis: &FieldSunAxis,
    prev: &[Vec<f64>],
    g: DVec3,
    out: &mut [f64],
) {
    let mu_s = g.z / g.length();
    let cs = sun_axis.coord(mu_s);
    let sun_nodes = sun_axis.count();
    let i = (cs as usize).min(sun_nodes as usize - 2);
    let f = cs - i as f64;
    for (w, o) in out.iter_mut().enumerate().take(atm.wavelengths.len()) {
        *o = lambert_radiance(coef.albedo[w], (1.0 - f) * prev[i][w] + f * prev[i + 1][w]);
    }
}

/// Whether the orders not computed are added as this order's geometric
/// tail: once the orders fall off as one geometric series (the previous
/// order's prediction of the rest holds to the tolerance, from order
/// [`EXTRAPOLATE_FROM_ORDER`]) and the rest is a small share (at most
/// [`EXTRAPOLATED_SHARE_MAX`]), they are added as this order times its
/// per-wavelength r/(1 − r): every accumulated quantity of this order
/// counts (1 + r/(1 − r)) times.
fn extrapolates(summation: Summation, order: u32, tolerance: f64, estimate: &TailEstimate) -> bool {
    let remaining = estimate.remaining;
    summation == Summation::ExtrapolateTail
        && order >= EXTRAPOLATE_FROM_ORDER
        && remaining >= tolerance
        && remaining <= EXTRAPOLATED_SHARE_MAX
        && estimate.misprediction < tolerance
}

/// Whether the series of orders ends after `order` (of at most
/// `max_order`), and how: extrapolated (`extrapolate`: the rest added as
/// the geometric tail of this order), grown (an order from the third on
/// carries as much light as the one before it, `shares` by luminance: the
/// method gains energy, the bake is refused), converged (the rest,
/// `remaining`, is under `tolerance`), truncated at `max_order`; `None`:
/// go on.
fn series_end(
    shares: &[f64],
    order: u32,
    max_order: u32,
    remaining: f64,
    tolerance: f64,
    extrapolate: bool,
) -> Option<Convergence> {
    let n = shares.len();
    let grows = n >= 3 && shares[n - 1] >= shares[n - 2];
    let converged = order > 1 && remaining < tolerance;
    if extrapolate && !grows {
        return Some(Convergence::Extrapolated {
            order,
            tail_share: remaining,
        });
    }
    if grows {
        return Some(Convergence::Growing { order });
    }
    if converged || order == 1 && order == max_order {
        return Some(Convergence::Converged);
    }
    (order == max_order).then_some(Convergence::Truncated {
        remaining_share: remaining,
    })
}

/// What every order of the field reads and none changes.
struct OrderInputs {
    /// The constituents that scatter.
    scat_species: Vec<usize>,
    /// The line kernels F̄ (eq. 6) of every sun node's early (first two
    /// orders) and late lines.
    kernels: LineKernels,
    /// Extinction per constituent and wavelength, m⁻¹ (f32).
    ext32: Vec<Vec<f32>>,
    /// March steps of the late orders' lines.
    late_steps: u32,
    /// The shared lines' traces per radius, first two orders.
    traces: Vec<Vec<Option<LineTrace>>>,
    /// The same for the late orders.
    traces_late: Vec<Vec<Option<LineTrace>>>,
}

/// [`OrderInputs`] of a field: F̄_k,l(ω) at every source direction per
/// sun node (it does not depend on the radius: [sun][(a, b)][species][l],
/// [`line_kernels_per_sun_node`]) and the lines' traces per radius
/// ([`line_traces`]: the densities a line crosses do not depend on the
/// sun).
fn order_inputs(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    coef: &Coefficients,
    field: &MsField,
    lines: &FieldLines,
) -> OrderInputs {
    let (nw, k, sizes) = (atm.wavelengths.len(), atm.species.len(), field.sizes);
    let scat_species: Vec<usize> = (0..k)
        .filter(|&kk| atm.species[kk].scattering_per_m.iter().any(|&b| b > 0.0))
        .collect();
    let kernels = line_kernels_per_sun_node(
        atm,
        &scat_species,
        &sizes,
        &lines.line_sets_early,
        &lines.line_sets_late,
        &lines.sun_local,
        lines.uniform_early.is_empty(),
    );
    let ext32: Vec<Vec<f32>> = (0..k)
        .map(|j| (0..nw).map(|w| coef.ext[w][j] as f32).collect())
        .collect();
    let late_steps = sizes.late_steps.clamp(1, sizes.steps.max(1));
    let traces = line_traces(
        atm,
        shadow,
        field,
        &ext32,
        &lines.uniform_early,
        sizes.steps,
    );
    let traces_late = line_traces(atm, shadow, field, &ext32, &lines.uniform_late, late_steps);
    OrderInputs {
        scat_species,
        kernels,
        ext32,
        late_steps,
        traces,
        traces_late,
    }
}

/// Each node's result of an order's march ([`march_node`]: its cell means
/// of G, m × nw, then its line-based horizontal irradiance, nw) into the
/// order's G, `[node][l][w]`, and horizontal irradiance, `[node][w]`.
fn split_node_results(
    results: &[Vec<f64>],
    m: usize,
    nw: usize,
    g_order: &mut [f64],
    line_irradiance: &mut [f64],
) {
    for (node, r) in results.iter().enumerate() {
        g_order[node * m * nw..(node + 1) * m * nw].copy_from_slice(&r[..m * nw]);
        line_irradiance[node * nw..(node + 1) * nw].copy_from_slice(&r[m * nw..(m + 1) * nw]);
    }
}

/// The luminance (ȳ-weighted, `y_fold[w]`) of radiances `[…][w]`,
/// summed: an order's share before normalisation.
fn luminance_sum(g: &[f64], y_fold: &[f64]) -> f64 {
    g.chunks(y_fold.len())
        .map(|g| g.iter().zip(y_fold).map(|(a, b)| a * b).sum::<f64>())
        .sum()
}

/// [`precompute_multiple`] with the series ended as `summation` says.
pub fn precompute_multiple_summed(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    sizes: MsSizes,
    tolerance: f64,
    summation: Summation,
) -> MsField {
    let coef = Coefficients::new(atm);
    let mut field = MsField::empty(atm, sizes);
    let (sizes, sun_axis) = (field.sizes, field.sun_axis);
    let field_lines = field_lines(atm, &field);
    let inputs = order_inputs(atm, shadow, &coef, &field, &field_lines);
    field.set_cells(&field_lines);
    let (cells, m) = (&field_lines.cells, field_lines.m);
    let n_nodes = (sizes.sun * sizes.radius) as usize;
    let mut series = Series::new(atm, n_nodes, m);

    // Ground irradiance of the previous order, per sun node at r = R
    // (order 0: the direct sun).
    let mut prev_ground_irradiance = direct_ground_irradiance(atm, shadow, &coef, &field);
    let early = (&sun_axis, sizes.lines_per_direction);
    let mut marcher = Marcher::new((atm, shadow), &inputs, &field_lines, &coef, early);
    // Accelerated: the geometric tail where it qualifies, else the Krylov
    // remainder where that does.
    let krylov_on = summation == Summation::Accelerated;
    let geometric = if krylov_on {
        Summation::ExtrapolateTail
    } else {
        summation
    };
    let per_node = (sizes.source_mu * sizes.source_azimuth) as usize * field.nw_stride;
    let mut late = krylov::LateSeries::new(per_node);
    for order in 1..=sizes.max_order.max(1) {
        let t_order = std::time::Instant::now();
        if krylov_on && order == LATE_FIRST_ORDER {
            late.push_state(&field.source_current, &prev_ground_irradiance);
        }
        let results = marcher.order(&field, order, &prev_ground_irradiance);
        let uniform_lines = marcher.lines_per_direction(order) > 1;
        let ending = (geometric, order, tolerance);
        let taken = series.take(&mut field, cells, &results, ending, uniform_lines);
        prev_ground_irradiance = taken.ground_irradiance;
        if krylov_on && order >= LATE_FIRST_ORDER {
            late.push_light(series.order_light());
        }
        let end = series_end(
            &field.order_shares,
            order,
            sizes.max_order.max(1),
            taken.remaining,
            tolerance,
            taken.extrapolate,
        );
        if let Some(convergence) = end {
            if matches!(convergence, Convergence::Extrapolated { .. }) {
                add_source_tail(&mut field, &sizes, &taken.scale);
                field.extrapolated_share =
                    scale_luminance(&taken.scale, &series.g_order, &series.y_fold, m) - taken.lum;
                series.running += field.extrapolated_share;
            }
            field.convergence = convergence;
            field.order_seconds.push(t_order.elapsed().as_secs_f64());
            break;
        }
        let order_kernels = inputs.kernels.per_node(order >= LATE_FIRST_ORDER);
        set_next_source(
            &mut field,
            atm,
            &coef,
            &inputs.scat_species,
            &results,
            &order_kernels,
        );
        field.order_seconds.push(t_order.elapsed().as_secs_f64());
        if krylov_on && order >= LATE_FIRST_ORDER {
            late.push_state(&field.source_current, &prev_ground_irradiance);
            let share = |v: &[f64]| series.tails.share(v);
            let ends = (tolerance, krylov::REMAINDER_SHARE_MAX);
            if let Some((rest, tail_share)) =
                late.remainder_if_converged(series.tails.running(), share, ends)
            {
                let t_rest = std::time::Instant::now();
                add_remainder(&mut field, &mut series, &mut marcher, rest, order + 1);
                field.convergence = Convergence::Accelerated { order, tail_share };
                field.order_seconds.push(t_rest.elapsed().as_secs_f64());
                break;
            }
        }
    }
    field.ln_level_ms = field.ln_levels(&field.source_ms);
    let total = series.running.max(1e-300);
    field.order_shares.iter_mut().for_each(|s| *s /= total);
    field.extrapolated_share /= total;
    field
}

/// The first order of the late lines ([`OrderPass::new`]): from it on the
/// orders follow one linear map ([`krylov`]).
const LATE_FIRST_ORDER: u32 = 3;

/// Marches the Krylov remainder `rest` ([`krylov::LateSeries`]) once, as
/// order `order`'s pass, and adds what it gives to the field: its source
/// stands in for the newest order's in the field's sum of orders ≥ 2 (that
/// source is one of the states it combines), and its march's radiance,
/// irradiance and luminance join the sums; its luminance is
/// `field.extrapolated_share`, not an order's share.
fn add_remainder(
    field: &mut MsField,
    series: &mut Series,
    marcher: &mut Marcher<'_>,
    rest: krylov::Remainder,
    order: u32,
) {
    for ((t, r), c) in field
        .source_ms
        .iter_mut()
        .zip(&rest.source)
        .zip(&field.source_current)
    {
        *t += r - c;
    }
    field.ln_level_current = field.ln_levels(&rest.source);
    field.source_current = rest.source;
    let results = marcher.order(field, order, &rest.ground);
    let uniform_lines = marcher.lines_per_direction(order) > 1;
    let before = series.running;
    let cells = &marcher.field_lines.cells;
    let ending = (Summation::EveryOrder, order, 0.0);
    series.take(field, cells, &results, ending, uniform_lines);
    field.order_shares.pop();
    field.extrapolated_share = series.running - before;
}

/// An order's march: what every order reads besides the field and the
/// previous order's ground, and each node's own lines' traces (the cap's
/// and the cell centres': they turn with the sun), made in the first order
/// that marches them and read by the later ones.
struct Marcher<'a> {
    atm: &'a Atmosphere,
    shadow: &'a ShadowTable,
    inputs: &'a OrderInputs,
    field_lines: &'a FieldLines,
    coef: &'a Coefficients,
    sun_axis: &'a FieldSunAxis,
    /// Lines per cell of the first two orders' set.
    early_lpd: u32,
    own_traces: Vec<Vec<LineTrace>>,
    own_traces_late: Vec<Vec<LineTrace>>,
}

impl<'a> Marcher<'a> {
    fn new(
        (atm, shadow): (&'a Atmosphere, &'a ShadowTable),
        inputs: &'a OrderInputs,
        field_lines: &'a FieldLines,
        coef: &'a Coefficients,
        (sun_axis, early_lpd): (&'a FieldSunAxis, u32),
    ) -> Self {
        Marcher {
            atm,
            shadow,
            inputs,
            field_lines,
            coef,
            sun_axis,
            early_lpd,
            own_traces: Vec::new(),
            own_traces_late: Vec::new(),
        }
    }

    /// Lines per cell in order `order`'s set (more than 1: uniform lines).
    fn lines_per_direction(&self, order: u32) -> u32 {
        if order >= LATE_FIRST_ORDER {
            self.field_lines.late_lpd
        } else {
            self.early_lpd
        }
    }

    /// Marches every node's lines for order `order` from the field's
    /// current source and the Lambert ground lit by `ground_irradiance`
    /// (`[sun][w]`, W m⁻² nm⁻¹ per unit sun). Returns [`march_node`]'s
    /// results per node.
    fn order(
        &mut self,
        field: &MsField,
        order: u32,
        ground_irradiance: &[Vec<f64>],
    ) -> Vec<Vec<f64>> {
        let (atm, coef, sun_axis) = (self.atm, self.coef, self.sun_axis);
        let ground_radiance = |g: DVec3, out: &mut [f64]| {
            lambert_ground(atm, coef, sun_axis, ground_irradiance, g, out)
        };
        let pass = OrderPass::new(
            (atm, self.shadow, field, coef),
            self.inputs,
            self.field_lines,
            order,
            &ground_radiance,
        );
        let n_nodes = (field.sizes.sun * field.sizes.radius) as usize;
        let caches = if pass.late {
            &mut self.own_traces_late
        } else {
            &mut self.own_traces
        };
        if caches.len() != n_nodes {
            *caches = (0..n_nodes).map(|_| Vec::new()).collect();
        }
        caches
            .par_iter_mut()
            .enumerate()
            .map(|(node, own)| march_node(&pass, node, own))
            .collect()
    }
}

/// The series' running sums across orders: the colour tails that judge
/// convergence, the newest order's line radiances (`[node][line][w]`),
/// the previous order's per-node sums, and the luminance so far.
struct Series {
    tails: ColourTails,
    g_order: Vec<f64>,
    prev_node_sums: Vec<f64>,
    /// ȳ per wavelength.
    y_fold: Vec<f64>,
    running: f64,
}

/// What [`Series::take`] found in one order.
struct OrderTaken {
    /// Each node's tail scale per wavelength (1 unless the series is
    /// extrapolated from this order: `[node][w]`).
    scale: Vec<f64>,
    /// The order's luminance, before normalisation.
    lum: f64,
    /// The tails' estimate of what the orders not computed would add.
    remaining: f64,
    /// Whether the orders after this one are added as its geometric tail.
    extrapolate: bool,
    /// The ground irradiance this order gives the next (`[sun][w]`).
    ground_irradiance: Vec<Vec<f64>>,
}

impl Series {
    /// Empty sums for `n_nodes` field nodes of `m` directions each.
    fn new(atm: &Atmosphere, n_nodes: usize, m: usize) -> Self {
        let nw = atm.wavelengths.len();
        Series {
            tails: ColourTails::new(&atm.wavelengths),
            g_order: vec![0.0; n_nodes * m * nw],
            prev_node_sums: vec![0.0; n_nodes * nw],
            y_fold: crate::physics::spectrum::ColourFold::new(&atm.wavelengths).weights[1].clone(),
            running: 0.0,
        }
    }

    /// The newest order's light per wavelength: its line radiances summed
    /// over nodes and lines.
    fn order_light(&self) -> Vec<f64> {
        let nw = self.y_fold.len();
        (0..nw)
            .map(|w| self.g_order.chunks(nw).map(|g| g[w]).sum())
            .collect()
    }

    /// Takes one order's node results (`results`, [`march_node`]'s) into
    /// the field and the sums: its radiance, irradiance and luminance share,
    /// each node's values times the tail scale when the series is
    /// extrapolated from here (`ending`: how the series ends, this order,
    /// the tolerance).
    fn take(
        &mut self,
        field: &mut MsField,
        cells: &[Cells],
        results: &[Vec<f64>],
        (summation, order, tolerance): (Summation, u32, f64),
        uniform_lines: bool,
    ) -> OrderTaken {
        let (nw, m) = (field.nw, cells[0].dirs.len());
        let n_nodes = results.len();
        let mut line_irradiance = vec![0.0; n_nodes * nw];
        split_node_results(results, m, nw, &mut self.g_order, &mut line_irradiance);
        let estimate = self.tails.add(&self.g_order);
        let extrapolate = extrapolates(summation, order, tolerance, &estimate);
        let node_sums = node_sums(&self.g_order, m, nw);
        let scale: Vec<f64> = if extrapolate {
            tail_scale(&node_sums, &self.prev_node_sums, &estimate.factors)
        } else {
            vec![1.0; n_nodes * nw]
        };
        self.prev_node_sums = node_sums;
        for (v, sc) in line_irradiance.iter_mut().zip(&scale) {
            *v *= sc;
        }
        add_order_irradiance_lines(field, results, &scale, m);
        // Luminance share of this order.
        let lum = luminance_sum(&self.g_order, &self.y_fold);
        self.running += lum;
        field.order_shares.push(lum);
        let ground_irradiance = add_order_radiance(
            field,
            cells,
            &self.g_order,
            &line_irradiance,
            &scale,
            uniform_lines,
        );
        OrderTaken {
            scale,
            lum,
            remaining: estimate.remaining,
            extrapolate,
            ground_irradiance,
        }
    }
}

/// Adds one order's line-based irradiance from below (`results`' upward
/// part) and its spherical-harmonic projection, convolved with the clamped
/// cosine, to the field, each node's values times its tail `scale`.
fn add_order_irradiance_lines(field: &mut MsField, results: &[Vec<f64>], scale: &[f64], m: usize) {
    let nw = field.nw;
    let n_sh = IRRADIANCE_SH_COUNT * nw;
    for (node, r) in results.iter().enumerate() {
        let scale = &scale[node * nw..(node + 1) * nw];
        for ((u, v), sc) in field.upward_irradiance[node * nw..(node + 1) * nw]
            .iter_mut()
            .zip(&r[(m + 1) * nw..(m + 2) * nw])
            .zip(scale)
        {
            *u += v * sc;
        }
        // Radiance coefficients times the clamped-cosine weights.
        for kq in 0..IRRADIANCE_SH_COUNT {
            let a = skytables_formats::sh::cosine_lobe_weight(skytables_formats::sh::degree(kq));
            for w in 0..nw {
                field.irradiance_sh[node * n_sh + kq * nw + w] +=
                    a * r[(m + 2) * nw + kq * nw + w] * scale[w];
            }
        }
    }
}

/// Adds one order's cell radiances (`g_order`, each node's times its tail
/// `scale`) to the field's total, and its irradiance on horizontal
/// surfaces: from the uniform lines (`line_irradiance`) when they are a
/// uniform set, else from the cells (the paper's). Returns the irradiance
/// at the ground per sun node, which the next order reflects.
fn add_order_radiance(
    field: &mut MsField,
    cells: &[Cells],
    g_order: &[f64],
    line_irradiance: &[f64],
    scale: &[f64],
    uniform_lines: bool,
) -> Vec<Vec<f64>> {
    let (nw, sizes) = (field.nw, field.sizes);
    let m = cells[0].dirs.len();
    for (t, (sc, o)) in field
        .g_total
        .chunks_mut(nw)
        .zip(g_order.chunks(nw).enumerate())
    {
        let node = sc / m;
        for ((t, o), k) in t.iter_mut().zip(o).zip(&scale[node * nw..(node + 1) * nw]) {
            *t += o * k;
        }
    }
    // Irradiance of this order on horizontal surfaces (and at the ground
    // for the next order's reflection).
    let mut ground_irr = vec![vec![0.0; nw]; sizes.sun as usize];
    for i in 0..sizes.sun as usize {
        for j in 0..sizes.radius as usize {
            let node = i * sizes.radius as usize + j;
            for w in 0..nw {
                // With a uniform set of lines the irradiance comes from
                // the lines themselves (the bright horizon and aureole
                // of a low sun are too sharp for cell means); with one
                // line per direction (the paper), from the cells.
                let e = if uniform_lines {
                    line_irradiance[node * nw + w]
                } else {
                    (0..m)
                        .map(|l| cells[i].cos_up[l] * g_order[(node * m + l) * nw + w])
                        .sum::<f64>()
                        * scale[node * nw + w]
                };
                field.sky_irradiance[node * nw + w] += e;
                if j == 0 {
                    ground_irr[i][w] += e;
                }
            }
        }
    }
    ground_irr
}

/// Sets the field's next-order source from this order's line radiances
/// (`results`) and each sun node's line kernels: the scattered radiance
/// S′ = J/σ_s with J = Σ_k σ_s,k Σ_l F̄_k,l(ω) G_l (eq. 6) and σ_s the
/// scattering coefficient at the node's radius (S′ is smooth in the
/// radius; J and J/σ_t are not), and adds it to the sum of all orders ≥ 2
/// that the sky gather reads.
fn set_next_source(
    field: &mut MsField,
    atm: &Atmosphere,
    coef: &Coefficients,
    scat_species: &[usize],
    results: &[Vec<f64>],
    order_kernels: &[&[f32]],
) {
    let (nw, nws, s) = (field.nw, field.nw_stride, field.sizes);
    let m = field.directions[0].len();
    let lines_at = (m + 2 + IRRADIANCE_SH_COUNT) * nw;
    let slabs = next_order_source(
        atm,
        field,
        coef,
        scat_species,
        results,
        lines_at,
        order_kernels,
    );
    // Marches of the next order read only its own source; the sky
    // gather reads the sum of all orders ≥ 2.
    let per = (s.source_mu * s.source_azimuth) as usize * nws;
    let mut current = vec![0f32; field.source_ms.len()];
    for (ji, slab) in slabs.iter().enumerate() {
        current[ji * per..(ji + 1) * per].copy_from_slice(slab);
    }
    for (t, c) in field.source_ms.iter_mut().zip(&current) {
        *t += c;
    }
    field.ln_level_current = field.ln_levels(&current);
    field.source_current = current;
}

impl MsField {
    /// The directions of `field_lines`' cells and their solid angles, and
    /// the radiance and harmonics totals zeroed for them.
    fn set_cells(&mut self, field_lines: &FieldLines) {
        let cells = &field_lines.cells;
        self.directions = cells.iter().map(|c| c.dirs.clone()).collect();
        self.solid_angles = cells.iter().map(|c| c.solid_angle.clone()).collect();
        let n_nodes = (self.sizes.sun * self.sizes.radius) as usize;
        self.g_total = vec![0.0; n_nodes * field_lines.m * self.nw];
        self.irradiance_sh = vec![0.0; n_nodes * IRRADIANCE_SH_COUNT * self.nw];
    }

    /// This field on the file's nodes: Bruneton's sun nodes
    /// ([`MsSizes::sun`]) and the radius nodes uniform in ρ
    /// ([`MsSizes::radius`]). The sun nodes added in the top interval
    /// ([`MsSizes::zenith_sun`]) and the radius nodes added in the lowest
    /// intervals ([`MsSizes::split_radius`]) are dropped from every
    /// per-node array, so the file's field sections (irradiance,
    /// harmonics, voxels) keep their axes. A field without added nodes is
    /// returned as it is.
    pub fn on_file_nodes(self) -> Self {
        self.on_file_sun_nodes().on_file_radius_nodes()
    }

    fn on_file_sun_nodes(mut self) -> Self {
        let total = self.sizes.sun as usize;
        // The nodes kept: Bruneton's (all but those added at the top and
        // in twilight).
        let keep = self.sun_axis.file_nodes();
        if keep.len() == total {
            return self;
        }
        let pick = |v: &[f32], outer: usize| kept_slabs(v, outer, total, &keep);
        let pick64 = |v: &[f64], outer: usize| kept_slabs(v, outer, total, &keep);
        let radius = self.sizes.radius as usize;
        self.g_total = pick64(&self.g_total, 1);
        self.sky_irradiance = pick64(&self.sky_irradiance, 1);
        self.upward_irradiance = pick64(&self.upward_irradiance, 1);
        self.irradiance_sh = pick64(&self.irradiance_sh, 1);
        self.source_ms = pick(&self.source_ms, radius);
        self.ln_level_ms = pick(&self.ln_level_ms, radius);
        self.source_current = Vec::new();
        self.ln_level_current = Vec::new();
        // The cells are set once the field is computed (`set_cells`).
        if !self.directions.is_empty() {
            self.directions = keep.iter().map(|&i| self.directions[i].clone()).collect();
            self.solid_angles = keep.iter().map(|&i| self.solid_angles[i].clone()).collect();
        }
        self.sun_node_mu_s = keep.iter().map(|&i| self.sun_node_mu_s[i]).collect();
        self.sun_node_zenith = keep.iter().map(|&i| self.sun_node_zenith[i]).collect();
        self.sizes.sun = self.sun_axis.file;
        self.sun_axis = FieldSunAxis::new(self.sun_axis.file, 0, self.sun_axis.radii);
        self.sizes.zenith_sun = 0;
        self
    }

    fn on_file_radius_nodes(mut self) -> Self {
        let total = self.sizes.radius as usize;
        let axis = self.radius_axis;
        if axis.split == 0 {
            return self;
        }
        // The nodes kept: every other one in the split intervals, then all.
        let split = axis.split as usize;
        let keep: Vec<usize> = (0..split).map(|j| 2 * j).chain(2 * split..total).collect();
        let sun = self.sizes.sun as usize;
        let pick64 = |v: &[f64]| kept_slabs(v, sun, total, &keep);
        self.g_total = pick64(&self.g_total);
        self.sky_irradiance = pick64(&self.sky_irradiance);
        self.upward_irradiance = pick64(&self.upward_irradiance);
        self.irradiance_sh = pick64(&self.irradiance_sh);
        self.source_ms = kept_slabs(&self.source_ms, 1, total, &keep);
        self.ln_level_ms = kept_slabs(&self.ln_level_ms, 1, total, &keep);
        self.source_current = Vec::new();
        self.ln_level_current = Vec::new();
        self.radius_nodes = keep.iter().map(|&j| self.radius_nodes[j]).collect();
        self.radius_axis = FieldRadiusAxis { split: 0, ..axis };
        self.sizes.radius = axis.file;
        self.sizes.split_radius = 0;
        self
    }

    /// A field with no orders yet: its sizes, the atmosphere's radii and
    /// wavelengths, zeroed sums and source tables.
    fn empty(atm: &Atmosphere, sizes: MsSizes) -> Self {
        let nw = atm.wavelengths.len();
        let sun_axis = FieldSunAxis::new(
            sizes.sun,
            sizes.zenith_sun,
            (atm.planet_radius_m, atm.top_radius_m),
        );
        let sun_axis = if sizes.split_twilight_sun {
            sun_axis.with_twilight_split()
        } else {
            sun_axis
        };
        let radius_axis = FieldRadiusAxis::new(
            sizes.radius,
            sizes.split_radius.min(sizes.radius.saturating_sub(1)),
            (atm.planet_radius_m, atm.top_radius_m),
        );
        let sizes = MsSizes {
            sun: sun_axis.count(),
            radius: sizes.radius + radius_axis.split,
            ..sizes
        };
        let sun_node_mu_s: Vec<f64> = (0..sizes.sun).map(|i| sun_axis.value(i)).collect();
        MsField {
            sizes,
            directions: Vec::new(),
            solid_angles: Vec::new(),
            g_total: Vec::new(),
            sky_irradiance: vec![0.0; (sizes.sun * sizes.radius) as usize * nw],
            upward_irradiance: vec![0.0; (sizes.sun * sizes.radius) as usize * nw],
            irradiance_sh: Vec::new(),
            source_ms: vec![
                0.0;
                (sizes.radius * sizes.sun * sizes.source_mu * sizes.source_azimuth)
                    as usize
                    * nw.div_ceil(SOURCE_LANES)
                    * SOURCE_LANES
            ],
            source_current: Vec::new(),
            ln_level_ms: Vec::new(),
            ln_level_current: Vec::new(),
            night_nodes: sun_node_mu_s
                .iter()
                .take_while(|&&mu_s| mu_s <= LOG_LEVEL_SUN_COS)
                .count() as u32,
            sun_node_zenith: sun_node_mu_s.iter().map(|m| m.acos()).collect(),
            sun_node_mu_s,
            sun_axis,
            radius_nodes: (0..sizes.radius).map(|j| radius_axis.value(j)).collect(),
            radius_axis,
            order_shares: Vec::new(),
            extrapolated_share: 0.0,
            order_seconds: Vec::new(),
            convergence: Convergence::Converged,
            planet_radius_m: atm.planet_radius_m,
            top_radius_m: atm.top_radius_m,
            nw,
            nw_stride: nw.div_ceil(SOURCE_LANES) * SOURCE_LANES,
        }
    }
}

/// The direct sun's irradiance on the ground per field sun node and
/// wavelength (W m⁻² nm⁻¹): E μ_s T_sun where the sun is up, the first
/// order's ground light (order 0 of the ground's reflection).
fn direct_ground_irradiance(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    coef: &Coefficients,
    field: &MsField,
) -> Vec<Vec<f64>> {
    let (nw, k) = (atm.wavelengths.len(), atm.species.len());
    (0..field.sizes.sun)
        .map(|i| {
            let mu_s = field.mu_s(i);
            let p =
                DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * atm.planet_radius_m;
            match shadow.columns(p, DVec3::Z) {
                Some(c) if mu_s > 0.0 => (0..nw)
                    .map(|w| {
                        let tau: f64 = (0..k).map(|j| coef.ext[w][j] * c[j]).sum();
                        coef.sun[w] * mu_s * (-tau).exp()
                    })
                    .collect(),
                _ => vec![0.0; nw],
            }
        })
        .collect()
}

/// The lines of the voxel field's marches, per sun node: the cells
/// (sampling directions), the first two orders' lines (a Fibonacci set
/// with the sun's cap) and the later orders' (rings bounded by the
/// horizon), each line's cap ring, the phase averaged over each ring per
/// constituent, the later orders' lines per cell, the uniform sets
/// themselves (their traces are shared by every sun node) and the line
/// sets they came from (the kernels' partitions).
struct FieldLines {
    cells: Vec<Cells>,
    m: usize,
    lines: Vec<Vec<(DVec3, usize, f64, f64)>>,
    lines_late: Vec<Vec<(DVec3, usize, f64, f64)>>,
    cap_rings: Vec<Vec<Option<usize>>>,
    ring_phase: Vec<Vec<f64>>,
    late_lpd: u32,
    uniform_early: Vec<UniformLine>,
    uniform_late: Vec<UniformLine>,
    line_sets_early: Vec<LineSet>,
    line_sets_late: Vec<LineSet>,
    /// The sun's direction in each sun node's local frame.
    sun_local: Vec<DVec3>,
}

/// [`FieldLines`] for `field`'s sizes and sun nodes.
fn field_lines(atm: &Atmosphere, field: &MsField) -> FieldLines {
    let sizes = field.sizes;
    let set = DirectionSet::for_count(sizes.directions);
    let cells: Vec<Cells> = (0..sizes.sun)
        .map(|i| Cells::new(set.directions(field.mu_s(i))))
        .collect();
    let m = cells[0].dirs.len();
    // Lines per sun node: (local direction, owning cell), for the first
    // two orders and (fewer) for the later ones.
    let sun_local: Vec<DVec3> = (0..sizes.sun)
        .map(|i| {
            let mu_s = field.mu_s(i);
            DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s)
        })
        .collect();
    let late_lpd = sizes
        .late_lines_per_direction
        .clamp(1, sizes.lines_per_direction.max(1));
    // The uniform lines: the cells' count times the lines per cell (none
    // with one line per cell: the cells' own directions).
    let uniform_count = |lpd: u32| if lpd > 1 { m * lpd as usize } else { 0 };
    // The first two orders' uniform lines are a Fibonacci set (with the
    // sun's cap); the later orders' lie on rings of elevation bounded by
    // the horizon ([`ring_lines`]).
    let uniform_early = uniform_lines(uniform_count(sizes.lines_per_direction));
    let uniform_late = ring_lines(
        uniform_count(late_lpd),
        LATE_RINGS,
        sizes.late_ring_min_sectors as usize,
    );
    let line_sets_early = line_sets(&cells, m, &uniform_early, &sun_local, true);
    let line_sets_late = line_sets(&cells, m, &uniform_late, &sun_local, false);
    let lines: Vec<Vec<(DVec3, usize, f64, f64)>> =
        line_sets_early.iter().map(|l| l.lines.clone()).collect();
    let cap_rings: Vec<Vec<Option<usize>>> =
        line_sets_early.iter().map(|l| l.cap_ring.clone()).collect();
    let ring_phase: Vec<Vec<f64>> = atm
        .species
        .iter()
        .map(|s| {
            (0..SUN_CAP_RING_LINES.len())
                .map(|ring| ring_mean_phase(&s.phase, ring))
                .collect()
        })
        .collect();
    let lines_late: Vec<Vec<(DVec3, usize, f64, f64)>> =
        line_sets_late.iter().map(|l| l.lines.clone()).collect();
    FieldLines {
        cells,
        m,
        lines,
        lines_late,
        cap_rings,
        ring_phase,
        late_lpd,
        uniform_early,
        uniform_late,
        line_sets_early,
        line_sets_late,
        sun_local,
    }
}

/// The share of a field line's march nodes that follow its optical depth
/// ([`MsSizes::depth_spread_lines`]).
fn line_spread(sizes: &MsSizes) -> f64 {
    match sizes.depth_spread_lines {
        true => super::sky::DEPTH_SPREAD,
        false => 0.0,
    }
}

/// Each uniform line's trace from every radius node of `field` (the
/// view-side columns and weights, shared by the sun nodes), `steps` per
/// line: `[radius][line]`.
fn line_traces(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    field: &MsField,
    ext32: &[Vec<f32>],
    uniform: &[UniformLine],
    steps: u32,
) -> Vec<Vec<Option<LineTrace>>> {
    let dirs: Vec<DVec3> = uniform.iter().map(|u| u.dir).collect();
    (0..field.sizes.radius)
        .into_par_iter()
        .map(|j| {
            let r = field.radius(j);
            let spread = line_spread(&field.sizes);
            dirs.iter()
                .map(|&dl| LineTrace::new(atm, shadow, ext32, r, dl, (steps, spread)))
                .collect()
        })
        .collect()
}

/// Each node's sum over its `lines` lines of `order` (`[node][line][w]`),
/// per wavelength: `[node][w]`.
fn node_sums(order: &[f64], lines: usize, nw: usize) -> Vec<f64> {
    order
        .chunks(lines * nw)
        .flat_map(|g| (0..nw).map(move |w| g.chunks(nw).map(|l| l[w]).sum::<f64>()))
        .collect()
}

/// The geometric tail's factor per node and wavelength (`[node][w]`):
/// 1/(1 − r), r the node's own ratio of this order's light (`this`) to
/// the order before's (`before`); where the node's light did not shrink,
/// 1 + the whole order's factor r/(1 − r) (`factors`, per wavelength);
/// 1 where it is dark.
fn tail_scale(this: &[f64], before: &[f64], factors: &[f64]) -> Vec<f64> {
    let nw = factors.len();
    this.iter()
        .zip(before)
        .enumerate()
        .map(|(q, (this, before))| {
            let ratio = this / before;
            if *this <= 0.0 {
                1.0
            } else if *before > 0.0 && ratio < 1.0 {
                1.0 / (1.0 - ratio)
            } else {
                1.0 + factors[q % nw]
            }
        })
        .collect()
}

/// Adds the orders after the last one computed to the field's source of
/// orders ≥ 2: that order's S′ (`source_current`, the one its marches
/// read) times each node's `scale` − 1 ([`tail_scale`]); the source's
/// rows are `[radius][sun][μ][φ][w]`, the scale's `[sun][radius][w]`.
fn add_source_tail(field: &mut MsField, sizes: &MsSizes, scale: &[f64]) {
    let nw = field.nw;
    let per_node = (sizes.source_mu * sizes.source_azimuth) as usize;
    for (row, (total, last)) in field
        .source_ms
        .chunks_mut(field.nw_stride)
        .zip(field.source_current.chunks(field.nw_stride))
        .enumerate()
    {
        let ji = row / per_node;
        let (j, i) = (ji / sizes.sun as usize, ji % sizes.sun as usize);
        let node = i * sizes.radius as usize + j;
        for ((t, c), k) in total
            .iter_mut()
            .zip(last)
            .zip(&scale[node * nw..(node + 1) * nw])
        {
            *t += (*c as f64 * (k - 1.0)) as f32;
        }
    }
}

/// The luminance of `order` ([node][line][w], `lines` per node) with each
/// node's wavelengths scaled by `scale` ([node][w]); `y_fold`: ȳ per
/// wavelength.
fn scale_luminance(scale: &[f64], order: &[f64], y_fold: &[f64], lines: usize) -> f64 {
    let nw = y_fold.len();
    order
        .chunks(nw)
        .enumerate()
        .map(|(q, g)| {
            let node = q / lines;
            (0..nw)
                .map(|w| g[w] * y_fold[w] * scale[node * nw + w])
                .sum::<f64>()
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The order-2 source in haze, with the sun about 20° from the zenith
    /// (inside Bruneton's top sun interval, 42° to 0°; between two of the
    /// nodes added there), against a direct integral
    /// over the sphere of the phase function times single scattering from
    /// the quadrature, in `earth-hazy`:
    /// - 2–20° beyond the sun, 760 m up (the sun's forward peak scattered
    ///   twice, which the field once read 0.52× by blurring it between
    ///   the sun nodes: the turn, [`MsField::turned_toward_node`]);
    /// - on the ground 63° from the zenith toward and away from the sun,
    ///   and 80° from it opposite (without the nodes added near the zenith,
    ///   [`MsSizes::zenith_sun`], 0.86×, 1.44× and 1.28×: the source
    ///   mixed the sun at 42° and at the zenith);
    /// - at 1 km near a sun 10° up, across its azimuth (below).
    #[test]
    fn order_two_source_in_haze_matches_a_direct_integral() {
        let atm = Atmosphere::load("earth-hazy").unwrap().resampled(5);
        let shadow = ShadowTable::build(&atm, 257, 257);
        let mut sizes = crate::tables::bake::Resolution::default()
            .for_aerosol(&atm)
            .ms;
        sizes.max_order = 2;
        sizes.lines_per_direction = 4;
        assert!(sizes.zenith_sun > 0, "haze adds sun nodes near the zenith");
        let f = precompute_multiple_summed(&atm, &shadow, sizes, 1e-9, Summation::EveryOrder);
        let nw = atm.wavelengths.len();
        let fold = crate::physics::spectrum::ColourFold::new(&atm.wavelengths);
        // The sun midway (in angle) between the two nodes about 20° from
        // the zenith.
        let z = &f.sun_node_zenith;
        let i = (0..z.len() - 1)
            .find(|&i| z[i] >= 20f64.to_radians() && z[i + 1] < 20f64.to_radians())
            .expect("a sun interval holds 20°");
        let mu_s = (0.5 * (z[i] + z[i + 1])).cos();
        assert!(z[i] - z[i + 1] > 4f64.to_radians() && z[i] - z[i + 1] < 10f64.to_radians());
        // field / direct, luminance, at planet-centred x toward look
        // direction d.
        let ratio = |x: DVec3, d: DVec3| {
            let mut table = vec![0.0; nw];
            f.add_source_function(x, d, &mut table);
            let rho = optics::densities_at(&atm, x);
            // Rings about d, quadratic in the angle (fine near d), and
            // sectors around it.
            let (rings, around) = (48, 24);
            let helper = if d.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
            let (b1, b2) = (
                d.cross(helper).normalize(),
                d.cross(d.cross(helper).normalize()),
            );
            let mut direct = vec![0.0; nw];
            for a in 0..rings {
                let edge = |k: usize| std::f64::consts::PI * (k as f64 / rings as f64).powi(2);
                let (c0, c1) = (edge(a).cos(), edge(a + 1).cos());
                let t = (0.5 * (c0 + c1)).acos();
                let dw = 2.0 * std::f64::consts::PI * (c0 - c1) / around as f64;
                for b in 0..around {
                    let psi = 2.0 * std::f64::consts::PI * (b as f64 + 0.5) / around as f64;
                    let w = (d * t.cos() + (b1 * psi.cos() + b2 * psi.sin()) * t.sin()).normalize();
                    let l1 = crate::solvers::single::compute_single_scattering(
                        &atm,
                        x,
                        w,
                        DVec3::Z,
                        None,
                    )
                    .radiance();
                    for (k, o) in direct.iter_mut().enumerate() {
                        let (mut num, mut den) = (0.0, 0.0);
                        for (sp, r) in atm.species.iter().zip(&rho) {
                            num += sp.scattering_per_m[k] * r * sp.phase.eval(w.dot(d));
                            den += sp.scattering_per_m[k] * r;
                        }
                        *o += num / den * l1[k] * dw;
                    }
                }
            }
            fold.xyz(&table)[1] / fold.xyz(&direct)[1]
        };
        let sun_at = DVec3::new((1.0 - mu_s * mu_s).sqrt(), 0.0, mu_s);
        let x = sun_at * f.radius(2);
        let (e_sun, e_y, up) = local_frame(x);
        for off_deg in [2.0f64, 5.0, 10.0, 20.0] {
            let zenith = mu_s.acos() + off_deg.to_radians();
            let d = (up * zenith.cos() + e_sun * zenith.sin()).normalize();
            let q = ratio(x, d);
            assert!(
                (q - 1.0).abs() < 0.1,
                "{off_deg}° beyond the sun: field / direct {q:.3}"
            );
        }
        let ground = sun_at * (f.radius(0) + 5.0);
        let (e_sun, e_y2, up) = local_frame(ground);
        assert!((e_y2 - e_y).length() < 1e-9);
        for (zenith_deg, azimuth_deg) in [(62.9f64, 50.0f64), (62.9, 150.0), (80.0, 180.0)] {
            let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
            let d = up * z.cos() + e_sun * (z.sin() * a.cos()) + e_y * (z.sin() * a.sin());
            let q = ratio(ground, d);
            assert!(
                (q - 1.0).abs() < 0.1,
                "the ground, {zenith_deg}° from the zenith, {azimuth_deg}° from the sun: field / direct {q:.3}"
            );
        }
        // A low sun (10° up) seen from 1 km, 8.7° above the horizon: 4.3°
        // and 10° in azimuth from the sun's against its own azimuth (the
        // lines' common bias divided out). With the source table's
        // azimuths uniform in φ (12° apart) they read 0.944 and 0.967 of
        // it, the peak cut between two nodes; crowded toward the sun's
        // azimuth ([`MsSizes::sun_dense_source_azimuth`]) 0.979 and 0.984.
        assert!(sizes.sun_dense_source_azimuth);
        let mu_s = 80f64.to_radians().cos();
        let viewer = DVec3::new((1.0 - mu_s * mu_s).sqrt(), 0.0, mu_s) * (f.radius(0) + 1000.0);
        let (e_sun, e_y, up) = local_frame(viewer);
        let at_azimuth = |azimuth_deg: f64| {
            let (z, a) = (81.3f64.to_radians(), azimuth_deg.to_radians());
            ratio(
                viewer,
                up * z.cos() + e_sun * (z.sin() * a.cos()) + e_y * (z.sin() * a.sin()),
            )
        };
        let toward = at_azimuth(0.0);
        for azimuth_deg in [4.3, 10.0] {
            let q = at_azimuth(azimuth_deg) / toward;
            assert!(
                (q - 1.0).abs() < 0.03,
                "1 km, a sun 10° up, {azimuth_deg}° from its azimuth: {q:.3} of the source toward it"
            );
        }
    }

    /// In haze every line kernel row keeps its phase function's mean
    /// cosine against the line directions (and its sum), where without the
    /// tilt the late rows of τ 2's aerosol fall short of it (by up to
    /// 0.016 of 0.8436 on the haze's 170 late lines; 0.08 on 104).
    #[test]
    fn haze_kernel_rows_keep_the_mean_cosine() {
        let atm = Atmosphere::load("../docs/data/aerosol-od2.toml").unwrap();
        let sizes = crate::tables::bake::Resolution::default()
            .for_aerosol(&atm)
            .ms;
        assert!(sizes.first_moment_kernels);
        let field = MsField::empty(&atm, sizes);
        let lines = field_lines(&atm, &field);
        let z = &field.sun_node_zenith;
        let node = (0..z.len())
            .min_by(|&a, &b| (z[a] - 0.96).abs().total_cmp(&(z[b] - 0.96).abs()))
            .unwrap();
        let phases: Vec<&crate::physics::phase::Phase> = atm
            .species
            .iter()
            .filter(|s| !matches!(s.phase, crate::physics::phase::Phase::None))
            .map(|s| &s.phase)
            .collect();
        for set in [&lines.line_sets_early[node], &lines.line_sets_late[node]] {
            let kernels = SampleKernels::new(&phases, &[set]);
            let plain_sizes = MsSizes {
                first_moment_kernels: false,
                ..sizes
            };
            let tilted = line_kernels(&kernels, &sizes, set);
            let plain = line_kernels(&kernels, &plain_sizes, set);
            let nl = set.lines.len();
            let mut shortfall: f64 = 0.0;
            let mut row = 0;
            for a in 0..sizes.source_mu {
                for b in 0..sizes.source_azimuth {
                    let omega = source_direction(&sizes, a, b);
                    for phase in &phases {
                        let at = row * nl;
                        let moments = |k: &[f32]| {
                            let k = &k[at..at + nl];
                            let sum: f64 = k.iter().map(|&v| v as f64).sum();
                            let first: f64 = k
                                .iter()
                                .zip(&set.lines)
                                .map(|(&v, l)| v as f64 * l.0.dot(omega))
                                .sum();
                            (sum, first / sum)
                        };
                        let ((sum, mean), (plain_sum, plain_mean)) =
                            (moments(&tilted), moments(&plain));
                        let g = phase.mean_cosine();
                        assert!(
                            (mean - g).abs() < 1e-4,
                            "{nl} lines, source node ({a}, {b}) at {omega}: mean cosine {mean:.5} against {g:.5}"
                        );
                        assert!(
                            (sum / plain_sum - 1.0).abs() < 1e-5,
                            "row sum {sum} against {plain_sum}"
                        );
                        shortfall = shortfall.max(g - plain_mean);
                        row += 1;
                    }
                }
            }
            if nl < 200 {
                assert!(
                    shortfall > 0.01,
                    "{nl} late lines: the plain rows fall short by {shortfall:.4} at most"
                );
            }
        }
    }

    /// A look direction turns with the sun to each sun node: the sun's own
    /// direction reads each node's sun direction, a direction 10° beyond
    /// the sun reads 10° beyond the node's sun, one 60° from it and off
    /// the sun's vertical plane keeps its angle from the sun and its
    /// azimuth side, and with the sun below the horizon nothing turns.
    #[test]
    fn directions_near_the_sun_turn_with_it_between_sun_nodes() {
        let atm = Atmosphere::load("earth").unwrap();
        let sizes = crate::tables::bake::Resolution::default().ms;
        let field = MsField::empty(&atm, sizes);
        let top = sizes.sun - 1;
        let node_zenith = field.sun_node_mu_s[top as usize - 1].acos();
        let sun_zenith = 0.5 * node_zenith;
        let mu_s = sun_zenith.cos();
        let coords = |zenith: f64, azimuth: f64| {
            let (dx, dy, mu) = (
                zenith.sin() * azimuth.cos(),
                zenith.sin() * azimuth.sin(),
                zenith.cos(),
            );
            let plain = (
                mapping::linear_coord(sizes.source_mu, -1.0, 1.0, mu),
                mapping::linear_coord(
                    sizes.source_azimuth,
                    0.0,
                    std::f64::consts::PI,
                    dy.abs().atan2(dx),
                ),
            );
            (
                field.turned_toward_node(mu_s, top - 1, dx, dy, mu, plain),
                plain,
            )
        };
        let want = |zenith: f64| mapping::linear_coord(sizes.source_mu, -1.0, 1.0, zenith.cos());
        let ten = 10f64.to_radians();
        for (zenith, expect) in [
            (sun_zenith, node_zenith),
            (sun_zenith + ten, node_zenith + ten),
        ] {
            let ((cm, cp), _) = coords(zenith, 0.0);
            assert!(
                (cm - want(expect)).abs() < 1e-9 && cp.abs() < 1e-9,
                "{cm} {cp}"
            );
        }
        // Far from the sun and off its plane: the turned coordinates,
        // decoded, keep the direction's angle from the sun.
        let (zenith, azimuth) = (sun_zenith + 60f64.to_radians(), 0.3);
        let ((cm, cp), plain) = coords(zenith, azimuth);
        assert_ne!((cm, cp), plain);
        let mu_turned = -1.0 + 2.0 * cm / (sizes.source_mu - 1) as f64;
        let phi_turned = std::f64::consts::PI * cp / (sizes.source_azimuth - 1) as f64;
        let cos_from = |zenith_cos: f64, phi: f64, sun_zenith: f64| {
            let sin = (1.0 - zenith_cos * zenith_cos).sqrt();
            sin * phi.cos() * sun_zenith.sin() + zenith_cos * sun_zenith.cos()
        };
        let before = cos_from(zenith.cos(), azimuth, sun_zenith);
        let after = cos_from(mu_turned, phi_turned, node_zenith);
        assert!((before - after).abs() < 1e-9, "{before} {after}");
        assert!(phi_turned > 0.0 && phi_turned < std::f64::consts::FRAC_PI_2);
        let low = field.sun_node_mu_s.iter().position(|&m| m > 0.0).unwrap() as u32;
        let (dx, mu) = (0.1f64, 0.0f64);
        let plain = (1.0, 2.0);
        assert_eq!(
            field.turned_toward_node(-0.01, low, dx, 0.0, mu, plain),
            plain
        );
        assert_eq!(
            field.turned_toward_node(0.01, low - 1, dx, 0.0, mu, plain),
            plain
        );
        assert!(
            node_zenith > 0.5,
            "the top interval is wide: {node_zenith} rad"
        );
    }

    /// The field's source is interpolated linearly in the radius between
    /// its radius nodes (which are uniform in ρ): a source equal to the
    /// altitude everywhere reads back as the altitude between the nodes,
    /// near the ground too (interpolated in ρ, 50 m above the ground read
    /// as 98 m with the default's 24 nodes). The same with the lowest
    /// intervals split ([`MsSizes::split_radius`]) and, once those nodes
    /// are dropped ([`MsField::on_file_nodes`]), on the file's nodes.
    #[test]
    fn source_is_linear_in_the_radius_between_nodes() {
        let atm = Atmosphere::load("earth").unwrap();
        let nw = atm.wavelengths.len();
        let reads_altitude = |field: &MsField| {
            for altitude in [0.0, 20.0, 50.0, 120.0, 190.0, 1000.0, 3500.0, 30e3, 99e3] {
                let y = DVec3::new(0.3, 0.0, 1.0).normalize() * (atm.planet_radius_m + altitude);
                let mut out = vec![0.0; nw];
                field.add_source_function(y, DVec3::new(0.1, 0.7, 0.2).normalize(), &mut out);
                for v in &out {
                    assert!(
                        (v - altitude).abs() <= 1e-5 * altitude.max(1.0) + 1e-3,
                        "{altitude} m read as {v} m ({} radius nodes)",
                        field.sizes.radius
                    );
                }
            }
        };
        for split_radius in [0, 4] {
            // The sun axis as the file's (its twilight split is the
            // twilight test's).
            let sizes = MsSizes {
                split_radius,
                split_twilight_sun: false,
                ..crate::tables::bake::Resolution::default().ms
            };
            let mut field = MsField::empty(&atm, sizes);
            assert_eq!(field.sizes.radius, sizes.radius + split_radius);
            let per_radius = field.source_ms.len() / field.sizes.radius as usize;
            let mut previous = atm.planet_radius_m - 1.0;
            for j in 0..field.sizes.radius {
                assert!(field.radius(j) > previous, "radius nodes increase");
                previous = field.radius(j);
                let altitude = field.radius(j) - atm.planet_radius_m;
                field.source_ms[j as usize * per_radius..(j as usize + 1) * per_radius]
                    .iter_mut()
                    .for_each(|v| *v = altitude as f32);
            }
            reads_altitude(&field);
            // Between the split nodes: the coordinate lands on them.
            for j in 0..field.sizes.radius {
                let x = field.radius_axis.coord(field.radius(j));
                assert!((x - j as f64).abs() < 1e-9, "node {j} at coordinate {x}");
            }
            let field = field.on_file_nodes();
            assert_eq!(field.sizes.radius, sizes.radius);
            assert_eq!(field.source_ms.len(), per_radius * sizes.radius as usize);
            for j in 0..sizes.radius {
                let file = mapping::radius_value(
                    sizes.radius,
                    atm.planet_radius_m,
                    atm.top_radius_m,
                    j as f64,
                );
                assert!((field.radius(j) - file).abs() < 1e-6, "file node {j}");
            }
            reads_altitude(&field);
        }
    }

    /// A shared trace placed at any sun node's position marches the same
    /// sums as the line marched there on its own (single scattering as the
    /// source, lines that meet the ground and lines that do not, the sun
    /// at the zenith, at 60° and below the horizon).
    #[test]
    fn traced_lines_equal_marched_lines() {
        let atm = Atmosphere::load("earth").unwrap();
        let shadow = ShadowTable::build(&atm, 257, 257);
        let nw = atm.wavelengths.len();
        let k = atm.species.len();
        let ext = Coefficients::new(&atm).ext;
        let ext32: Vec<Vec<f32>> = (0..k)
            .map(|j| (0..nw).map(|w| ext[w][j] as f32).collect())
            .collect();
        // Any smooth source of position (the sun's column to the point)
        // and a ground that reflects its position's height.
        let source = |y: DVec3, out: &mut [f64]| {
            if let Some(c) = shadow.columns(y, DVec3::Z) {
                for (w, o) in out.iter_mut().enumerate() {
                    *o += (-(ext[w][0] * c[0] + ext[w][1] * c[1])).exp();
                }
            }
        };
        let ground = |g: DVec3, out: &mut [f64]| {
            out.iter_mut()
                .for_each(|o| *o = 0.1 * (g.z / g.length()).max(0.0));
        };
        let mut worst = 0.0f64;
        let mut grounds = 0;
        for mu_s in [1.0, 0.5, -0.1] {
            for h in [0.0, 3000.0, 40_000.0] {
                let r = atm.planet_radius_m + h;
                let x = DVec3::new((1.0f64 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
                let (e_sun, e_y, up) = local_frame(x);
                for dl in fibonacci_sphere(24) {
                    let d = (e_sun * dl.x + e_y * dl.y + up * dl.z).normalize();
                    let Some(trace) = LineTrace::new(&atm, &shadow, &ext32, r, dl, (24, 0.0))
                    else {
                        continue;
                    };
                    let span = crate::physics::geometry::shell_span(
                        x,
                        d,
                        atm.planet_radius_m,
                        atm.top_radius_m,
                    )
                    .unwrap();
                    assert_eq!(span.hits_ground, trace.ground);
                    grounds += trace.ground as usize;
                    let (mut a, mut b, mut scratch) = (vec![0.0; nw], vec![0.0; nw], vec![0.0; nw]);
                    march_traced(
                        &trace,
                        x,
                        d,
                        Source::Emission,
                        &source,
                        &ground,
                        &mut scratch,
                        &mut a,
                    );
                    march(
                        &atm,
                        &shadow,
                        &ext,
                        x,
                        d,
                        span.t_end,
                        span.hits_ground,
                        24,
                        Source::Emission,
                        &source,
                        &ground,
                        &mut b,
                    );
                    for w in 0..nw {
                        let rel = (a[w] - b[w]).abs() / b[w].abs().max(1e-30);
                        worst = worst.max(if b[w] == 0.0 { a[w].abs() } else { rel });
                    }
                }
            }
        }
        assert!(grounds > 10, "lines meeting the ground: {grounds}");
        assert!(worst < 1e-6, "traced against marched: {worst:e}");
    }

    /// With the sun at the zenith the local frame is still orthonormal
    /// (a rounding residue of the horizontal part used to become the sun
    /// axis, along up).
    /// The twilight split halves each sun interval from 10° below the
    /// horizon to the horizon (in the axis' coordinate), keeps every node
    /// of the axis before it, and maps a sun to its node coordinate and
    /// back; the file's nodes are the axis' before the split.
    #[test]
    fn the_twilight_split_halves_the_sun_intervals_below_the_horizon() {
        let radii = (6_360e3, 6_420e3);
        let plain = FieldSunAxis::new(38, 5, radii);
        let split = plain.with_twilight_split();
        let added = split.added();
        let elevation = |mu: f64| mu.asin().to_degrees();
        assert!(added >= 4, "{added} nodes added");
        let (a, b) = split.split;
        assert!(elevation(plain.value(a)) >= -TWILIGHT_SPLIT_ELEVATION_DEG);
        assert!(elevation(plain.value(a - 1)) < -TWILIGHT_SPLIT_ELEVATION_DEG);
        assert!(plain.value(b) <= 0.0 && plain.value(b + 1) > 0.0);
        assert_eq!(split.count(), 38 + 5 + added);
        // Every node of the axis before the split is one of the split's,
        // and the added ones sit at their interval's coordinate midpoint.
        for p in 0..plain.count() {
            let i = if p < a {
                p
            } else if p <= b {
                a + 2 * (p - a)
            } else {
                p + added
            };
            assert_eq!(split.value(i), plain.value(p), "node {p}");
        }
        for k in a..b {
            let mid = plain.unsplit_value(k as f64 + 0.5);
            assert_eq!(split.value(a + 2 * (k - a) + 1), mid);
        }
        for i in 0..split.count() {
            let back = split.coord(split.value(i));
            assert!((back - i as f64).abs() < 1e-6, "node {i}: {back}");
        }
        let file = split.file_nodes();
        let file_values: Vec<f64> = file.iter().map(|&i| split.value(i as u32)).collect();
        let brunetons: Vec<usize> = plain.file_nodes();
        let expected: Vec<f64> = brunetons.iter().map(|&i| plain.value(i as u32)).collect();
        assert_eq!(file_values, expected);
        assert_eq!(file.len(), 38);
    }

    #[test]
    fn the_local_frame_holds_at_the_zenith_sun() {
        for r in [6_360_000.0, 6_408_588.046999406, 6_460_000.0] {
            let (e_sun, e_y, up) = local_frame(DVec3::new(0.0, 0.0, r));
            assert!(e_sun.dot(up).abs() < 1e-12 && e_y.length() > 0.999_999);
            assert!(e_sun.cross(e_y).dot(up) > 0.999_999);
        }
    }

    /// Order 1 of the voxels is single scattering: G for a direction equals
    /// the converged quadrature of eq. (1) along that line.
    #[test]
    fn order_one_voxels_match_quadrature() {
        let atm = Atmosphere::load("earth").unwrap();
        let shadow = ShadowTable::build(&atm, 513, 513);
        let sizes = MsSizes {
            radius: 8,
            sun: 9,
            zenith_sun: 0,
            split_twilight_sun: false,
            split_radius: 0,
            source_mu: 8,
            source_azimuth: 4,
            sun_dense_source_azimuth: false,
            late_ring_min_sectors: RING_MIN_SECTORS,
            first_moment_kernels: false,
            steps: 32,
            late_steps: 32,
            directions: 14,
            lines_per_direction: 1,
            late_lines_per_direction: 1,
            max_order: 1,
            depth_spread_lines: false,
        };
        let f = precompute_multiple(&atm, &shadow, sizes, 1e-3);
        let nw = atm.wavelengths.len();
        let fold = crate::physics::spectrum::ColourFold::new(&atm.wavelengths);
        let m = f.directions[0].len();
        let mut worst = 0.0f64;
        for i in [2u32, 5, 8] {
            for j in [0u32, 3] {
                let mu_s = f.mu_s(i);
                let r = f.radius(j);
                let x = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
                let (e_sun, e_y, up) = local_frame(x);
                for l in 0..m {
                    let dl = f.directions[i as usize][l];
                    let d = (e_sun * dl.x + e_y * dl.y + up * dl.z).normalize();
                    let q = crate::solvers::single::compute_single_scattering(
                        &atm,
                        x,
                        d,
                        DVec3::Z,
                        None,
                    );
                    let node = (i * sizes.radius + j) as usize;
                    let g = &f.g_total[(node * m + l) * nw..(node * m + l + 1) * nw];
                    let (gy, qy) = (fold.xyz(g)[1], fold.xyz(&q.radiance())[1]);
                    if qy > 1e-3 {
                        let rel = (gy / qy - 1.0).abs();
                        worst = worst.max(rel);
                        if rel > 0.05 {
                            eprintln!(
                                "mu_s {mu_s:.2} r-R {:.0} dir {dl:?}: G {gy:.4e} quadrature {qy:.4e}",
                                r - atm.planet_radius_m
                            );
                        }
                    }
                }
            }
        }
        eprintln!("order-1 voxels: worst relative error {worst:.3e}");
        assert!(worst < 0.03, "{worst}");
    }
}

#[cfg(test)]
mod energy {
    use super::*;

    /// The default bake's field sizes (the tests change only what they say).
    fn sizes() -> MsSizes {
        crate::tables::bake::Resolution::default().ms
    }

    /// A pure-Rayleigh atmosphere with its absorption set to `absorption`
    /// times its scattering (single-scattering albedo 1 / (1 + absorption))
    /// over a ground of albedo `ground`, in `bins` spectral bins.
    fn rayleigh(absorption: f64, ground: f64, bins: usize) -> Atmosphere {
        let mut atm = Atmosphere::load("rayleigh").unwrap().resampled(bins);
        for s in &mut atm.species {
            s.absorption_per_m = s.scattering_per_m.iter().map(|b| b * absorption).collect();
        }
        atm.ground_albedo.iter_mut().for_each(|a| *a = ground);
        atm
    }

    /// `earth-hazy` in `bins` spectral bins with no absorption (aerosol and
    /// ozone) over a white ground.
    fn conservative_hazy(bins: usize) -> Atmosphere {
        let mut hazy = Atmosphere::load("earth-hazy").unwrap().resampled(bins);
        for s in &mut hazy.species {
            s.absorption_per_m.iter_mut().for_each(|a| *a = 0.0);
        }
        hazy.ground_albedo.iter_mut().for_each(|a| *a = 1.0);
        hazy
    }

    /// |μ| integrated over one hemisphere (`down`: the lower) by the uniform
    /// lines' quadrature, relative to its exact value π: the quadrature's
    /// own error for a smooth radiance.
    fn hemisphere_quadrature_error(lines: &[UniformLine], down: bool) -> f64 {
        let sum: f64 = lines
            .iter()
            .filter(|u| (u.dir.z < 0.0) == down)
            .map(|u| u.dir.z.abs() * u.samples.iter().map(|s| s.1).sum::<f64>())
            .sum();
        (sum / std::f64::consts::PI - 1.0).abs()
    }

    /// The twilight band's lines (a node with the sun 10° below its
    /// horizon; none at 2° below): the partition sums to 4π within 5 of the
    /// uniform lines' samples (the band takes the samples that fall in it
    /// and gives its exact solid angle, as the sun's cap does: measured
    /// 0.05 % short with the early set, 0.18 % with the late rings); every
    /// sample inside the band belongs to a band line and none outside it
    /// does; the band's lines weigh their sectors' solid angles, which sum
    /// to the band's, (sin 6° + sin 10°) · π; the band is mirror-symmetric
    /// across the sun's vertical plane; in the early set and the late one.
    #[test]
    fn twilight_band_partitions_its_nodes() {
        use std::f64::consts::PI;
        let cells = || Cells::new(DirectionSet::Cube26.directions(0.0));
        let sun = |deg: f64| {
            let e = deg.to_radians();
            DVec3::new(e.cos(), 0.0, e.sin())
        };
        // Banded below the horizon; the sun exactly on it has neither the
        // band nor the cap.
        let suns = [sun(-10.0), sun(0.0)];
        let both = [cells(), cells()];
        for (uniform, with_cap) in [
            (uniform_lines(104), true),
            (ring_lines(52, LATE_RINGS, RING_MIN_SECTORS as usize), false),
        ] {
            let sets = line_sets(&both, 26, &uniform, &suns, with_cap);
            for (set, banded) in sets.iter().zip([true, false]) {
                let total: f64 = set.samples.iter().map(|x| x.2).sum();
                let sample = uniform
                    .iter()
                    .flat_map(|u| &u.samples)
                    .map(|x| x.1)
                    .fold(0.0, f64::max);
                assert!((total - 4.0 * PI).abs() < 5.0 * sample, "{total}");
                let first_band = uniform.len();
                for &(q, l, _) in &set.samples {
                    let in_band_line = l >= first_band && set.lines[l].3 == 0.0;
                    assert_eq!(
                        in_band_line,
                        banded && in_twilight_band(q),
                        "{q:?} line {l}"
                    );
                }
                let band: Vec<_> = set.lines[first_band..]
                    .iter()
                    .filter(|l| l.2 > 0.0)
                    .collect();
                if !banded {
                    assert!(band.is_empty());
                    continue;
                }
                let (half, n_phi) = TWILIGHT_BAND_AZIMUTH_DEG;
                assert_eq!(band.len(), (TWILIGHT_BAND_EDGES_DEG.len() - 1) * n_phi);
                let weight: f64 = band.iter().map(|l| l.2).sum();
                let edges = TWILIGHT_BAND_EDGES_DEG;
                let want = (edges[edges.len() - 1].to_radians().sin()
                    - edges[0].to_radians().sin())
                    * 2.0
                    * half.to_radians();
                assert!((weight / want - 1.0).abs() < 1e-9, "{weight} {want}");
                for l in &band {
                    assert!(in_twilight_band(l.0), "{:?}", l.0);
                    let mirror = DVec3::new(l.0.x, -l.0.y, l.0.z);
                    assert!(band.iter().any(|o| (o.0 - mirror).length() < 1e-9));
                }
            }
        }
    }

    /// The late lines' rings partition the sphere: their samples' solid
    /// angles sum to 4π, no part crosses the horizontal plane (each sample
    /// lies on its line's side of it, so no line's radiance stands for the
    /// ground and the sky at once), each line lies inside its part's
    /// elevation range, the set is mirror-symmetric across the sun's
    /// vertical plane (as the field is), and it integrates |μ| over each
    /// hemisphere to within 1 % of π (0.75 % measured: the lines stand at
    /// mid-elevation, not at their parts' centres of area; the energy test
    /// takes this error into its bound).
    #[test]
    fn ring_lines_partition_the_sphere_at_the_horizon() {
        for n in [52, 104, 208] {
            let lines = ring_lines(n, LATE_RINGS, RING_MIN_SECTORS as usize);
            assert!(
                lines.len() as f64 > 0.8 * n as f64 && (lines.len() as f64) < 1.3 * n as f64,
                "{n} asked, {} made",
                lines.len()
            );
            let total: f64 = lines
                .iter()
                .flat_map(|l| l.samples.iter().map(|s| s.1))
                .sum();
            assert!(
                (total / (4.0 * std::f64::consts::PI) - 1.0).abs() < 1e-12,
                "{total}"
            );
            for l in &lines {
                let (lo, hi) = l.samples.iter().fold((1.0f64, -1.0f64), |(lo, hi), s| {
                    assert!(
                        s.0.z * l.dir.z > 0.0,
                        "{:?} in the part of {:?}",
                        s.0,
                        l.dir
                    );
                    (lo.min(s.0.z), hi.max(s.0.z))
                });
                assert!(l.dir.z >= lo - 1e-12 && l.dir.z <= hi + 1e-12 || l.dir.z.abs() == 1.0);
                let mirror = DVec3::new(l.dir.x, -l.dir.y, l.dir.z);
                assert!(
                    lines.iter().any(|o| (o.dir - mirror).length() < 1e-9),
                    "{:?} has no mirror",
                    l.dir
                );
            }
            for down in [false, true] {
                let e = hemisphere_quadrature_error(&lines, down);
                eprintln!(
                    "{n} asked, {} lines: |μ| quadrature error {e:.2e}",
                    lines.len()
                );
                assert!(e < 0.01, "{e}");
            }
        }
    }

    /// A conservative atmosphere (no absorption) over a white ground keeps
    /// every photon: with the sun at the zenith, all the sunlight that
    /// comes in through the top (μ_s E) leaves through it again, as the
    /// irradiance from below at the top node, summed over all orders.
    /// The tolerance is the lines' own quadrature error of ∫|μ| dω over the
    /// two hemispheres (the upward one integrates the ground's irradiance
    /// every bounce), times the bounces the light makes (the orders' sum
    /// over the first order), plus the convergence tolerance (the share
    /// the orders not computed may still hold in X, Y and Z; the test's
    /// five wide bins each weigh in at least one of them).
    ///
    /// On a planet of the Earth's radius the balance does not hold at one
    /// point: from the top, the lines within the horizon's dip (10°) below
    /// the horizontal see the limb, not the ground, and the light that
    /// leaves there came from ground lit by a lower sun. The test's planet
    /// is a thousand times larger (dip 0.3°: the plane-parallel limit the
    /// balance holds in), with the same 100 km of air.
    #[test]
    fn a_conservative_atmosphere_over_a_white_ground_returns_the_sunlight() {
        let rayleigh = rayleigh(0.0, 1.0, 5);
        let sizes = MsSizes {
            radius: 12,
            sun: 12,
            zenith_sun: 0,
            ..sizes()
        };
        assert_returns_the_sunlight(rayleigh, sizes);
    }

    /// The same balance with `earth-hazy`'s aerosol (optical depth 0.44,
    /// a forward peak the line kernels integrate over each line's part)
    /// made conservative: its absorption, and the ozone's, set to zero,
    /// over a white ground, at the resolution the bake fits to that
    /// aerosol. Measured (session 21): +0.07 % at 744 nm to +0.86 % at
    /// 416 nm sent up, +0.75 to +2.70 % before the lowest radius intervals
    /// were split ([`MsSizes::split_radius`]; the bound, 4.6 %, is the
    /// rings' quadrature error times the 3 bounces light makes in this
    /// haze).
    #[test]
    fn a_conservative_hazy_atmosphere_over_a_white_ground_returns_the_sunlight() {
        let hazy = conservative_hazy(5);
        let sizes = MsSizes {
            radius: 12,
            sun: 12,
            zenith_sun: 0,
            ..crate::tables::bake::Resolution::default()
                .for_aerosol(&hazy)
                .ms
        };
        assert_returns_the_sunlight(hazy, sizes);
    }

    /// Bakes `atm` on a planet a thousand times the Earth's radius (the
    /// same air above it) and holds the irradiance sent up through the top
    /// with the sun at the zenith to the sunlight that came in, within the
    /// bound the doc comment above derives.
    fn assert_returns_the_sunlight(mut atm: Atmosphere, sizes: MsSizes) {
        let thickness = atm.top_radius_m - atm.planet_radius_m;
        atm.planet_radius_m *= 1000.0;
        atm.top_radius_m = atm.planet_radius_m + thickness;
        let shadow = ShadowTable::build(&atm, 257, 257);
        let tolerance = 1e-4;
        let f = precompute_multiple(&atm, &shadow, sizes, tolerance);
        assert!(f.convergence.converged(), "{:?}", f.convergence);
        // The field's own node counts (haze adds radius nodes).
        let sizes = f.sizes;
        let nw = atm.wavelengths.len();
        let node = ((sizes.sun - 1) * sizes.radius + sizes.radius - 1) as usize;
        assert!((f.mu_s(sizes.sun - 1) - 1.0).abs() < 1e-12);
        assert!((f.radius(sizes.radius - 1) - atm.top_radius_m).abs() < 1e-6);
        // The first two orders' lines and the later orders' rings: the
        // larger of their quadrature errors.
        let m = sizes.directions as usize;
        let quadrature = [
            uniform_lines(m * sizes.lines_per_direction as usize),
            ring_lines(
                m * sizes.late_lines_per_direction as usize,
                LATE_RINGS,
                sizes.late_ring_min_sectors as usize,
            ),
        ]
        .iter()
        .map(|l| hemisphere_quadrature_error(l, true) + hemisphere_quadrature_error(l, false))
        .fold(0.0, f64::max);
        let bounces = 1.0 / f.order_shares[0];
        let bound = quadrature * bounces + tolerance;
        let mut worst = 0.0f64;
        for w in 0..nw {
            let sent = f.upward_irradiance[node * nw + w];
            let came = atm.sun_irradiance[w];
            let rel = sent / came - 1.0;
            eprintln!(
                "{:.0} nm: sent up {sent:.5e}, came in {came:.5e}, {:+.3} %",
                atm.wavelengths.centers_nm[w],
                rel * 100.0
            );
            worst = worst.max(rel.abs());
        }
        eprintln!(
            "orders {} ({:?}), quadrature {quadrature:.2e} × bounces {bounces:.2} + tolerance {tolerance:.0e} = bound {bound:.2e}; worst {worst:.2e}",
            f.order_shares.len(),
            f.convergence
        );
        assert!(worst < bound, "energy off by {worst:.3e} > {bound:.3e}");
    }

    /// A small field's inputs for the series tests: the atmosphere
    /// `name` at 5 wavelengths, its shadow table, and 8 radii × 10 suns
    /// with the rest of the sizes fitted to its aerosol.
    fn series_inputs(name: &str) -> (Atmosphere, ShadowTable, MsSizes) {
        let atm = Atmosphere::load(name).unwrap().resampled(5);
        let shadow = ShadowTable::build(&atm, 257, 257);
        let sizes = MsSizes {
            radius: 8,
            sun: 10,
            zenith_sun: 0,
            ..crate::tables::bake::Resolution::default()
                .for_aerosol(&atm)
                .ms
        };
        (atm, shadow, sizes)
    }

    /// The worst node's |f / all − 1| in the luminance (ȳ per wavelength:
    /// `y`) of its orders ≥ 2 (its radiance less `first`'s, order 1, which
    /// neither a tail nor a remainder touches), at the nodes with the sun
    /// above the tables' lowest default sun (10° below the horizon; the
    /// field reaches 37° below for far points along high viewers' rays,
    /// where the light is 1e-10 of the day's). The fields share their
    /// sizes, which count the nodes the field adds.
    fn worst_multiple_deviation(f: &MsField, all: &MsField, first: &MsField, y: &[f64]) -> f64 {
        let (nw, m, s) = (f.nw, f.directions[0].len(), f.sizes);
        let multiple_luminance = |g: &MsField, node: usize| -> f64 {
            let range = node * m * nw..(node + 1) * m * nw;
            g.g_total[range.clone()]
                .chunks(nw)
                .zip(first.g_total[range].chunks(nw))
                .map(|(g, o)| (0..nw).map(|w| (g[w] - o[w]) * y[w]).sum::<f64>())
                .sum()
        };
        let lowest_sun = -(10f64.to_radians().sin());
        let mut worst = 0.0f64;
        for i in (0..s.sun).filter(|&i| f.mu_s(i) >= lowest_sun) {
            for j in 0..s.radius {
                let node = (i * s.radius + j) as usize;
                let (a, b) = (multiple_luminance(f, node), multiple_luminance(all, node));
                worst = worst.max((a / b - 1.0).abs());
            }
        }
        worst
    }

    /// The geometric tail added for the orders not computed stands in for
    /// them, node by node: against the same field summed to a tolerance a
    /// thousand times finer, the luminance of each node's orders ≥ 2 is
    /// off by much less than without the tail (measured in session 28,
    /// every node counted: 0.054 and 0.015 of it) and by no more than when
    /// every order is summed to the tolerance, the rule before the tail
    /// (0.54 and 0.29 times it), in a clear and a hazy atmosphere.
    #[test]
    fn the_extrapolated_tail_stands_in_for_the_orders_not_computed() {
        for name in ["earth", "earth-hazy"] {
            let (atm, shadow, sizes) = series_inputs(name);
            let tolerance = 1e-3;
            let tail = precompute_multiple(&atm, &shadow, sizes, tolerance);
            let Convergence::Extrapolated { order, tail_share } = tail.convergence else {
                panic!("{name}: no tail was added: {:?}", tail.convergence);
            };
            let every = |max_order: u32, tolerance: f64| {
                precompute_multiple_summed(
                    &atm,
                    &shadow,
                    MsSizes { max_order, ..sizes },
                    tolerance,
                    Summation::EveryOrder,
                )
            };
            let truncated = every(order, 0.0);
            let all = every(sizes.max_order, tolerance * 1e-3);
            assert!(matches!(all.convergence, Convergence::Converged));
            let first = every(1, 0.0);
            let y = crate::physics::spectrum::ColourFold::new(&atm.wavelengths).weights[1].clone();
            let deviation = |f: &MsField| worst_multiple_deviation(f, &all, &first, &y);
            let (with_tail, without) = (deviation(&tail), deviation(&truncated));
            let summed = every(sizes.max_order, tolerance);
            let summed_off = deviation(&summed);
            eprintln!(
                "{name}: {order} orders + tail {:.3} % against all {} orders: the multiple \
                 part's luminance at a node off by {:.4} % at worst with the tail, {:.4} % \
                 without it, {:.4} % with every order to the tolerance ({} orders)",
                100.0 * tail_share,
                all.order_shares.len(),
                100.0 * with_tail,
                100.0 * without,
                100.0 * summed_off,
                summed.order_shares.len()
            );
            assert!(
                with_tail < 0.2 * without,
                "{name}: the tail recovers too little of the orders left out"
            );
            assert!(
                with_tail < 1.5 * summed_off,
                "{name}: the tail ({with_tail:.3e}) is further off than summing every order \
                 to the tolerance ({summed_off:.3e})"
            );
        }
    }

    /// The Krylov remainder stands in for the orders it leaves out, node
    /// by node, in the atmosphere whose orders shrink slowest (aerosol
    /// optical depth 2, each late order about 0.7 of the one before): it
    /// stops well before the geometric tail may be added, and against the
    /// same field summed to 1e-6 each node's luminance of orders ≥ 2 is
    /// closer than summing every order to the tolerance puts it (measured:
    /// 10 orders against 15 with the tail and 23 summed; worst node 0.11 %
    /// against 0.14 % summed, 9.8 % for the 10 orders alone).
    #[test]
    fn the_krylov_remainder_stands_in_for_the_orders_not_computed() {
        let (atm, shadow, sizes) = series_inputs("../docs/data/aerosol-od2.toml");
        let tolerance = 1e-3;
        let run = |summation: Summation, max_order: u32, tolerance: f64| {
            let sizes = MsSizes { max_order, ..sizes };
            precompute_multiple_summed(&atm, &shadow, sizes, tolerance, summation)
        };
        let krylov = run(Summation::Accelerated, 40, tolerance);
        let Convergence::Accelerated { order, .. } = krylov.convergence else {
            panic!("no Krylov remainder: {:?}", krylov.convergence);
        };
        let tail = run(Summation::ExtrapolateTail, 40, tolerance);
        assert!(
            (order as usize) + 1 < tail.order_shares.len(),
            "the remainder after {order} orders saves nothing against the tail after {}",
            tail.order_shares.len()
        );
        let all = run(Summation::EveryOrder, 40, 1e-6);
        let summed = run(Summation::EveryOrder, 40, tolerance);
        let truncated = run(Summation::EveryOrder, order, 0.0);
        let first = run(Summation::EveryOrder, 1, 0.0);
        let y = crate::physics::spectrum::ColourFold::new(&atm.wavelengths).weights[1].clone();
        let worst = |f: &MsField| worst_multiple_deviation(f, &all, &first, &y);
        let (with_rest, without, summed_off) = (worst(&krylov), worst(&truncated), worst(&summed));
        eprintln!(
            "{order} orders + remainder against all {}: a node's multiple part off by \
             {:.3} % at worst, {:.3} % without the remainder, {:.3} % with every order to \
             the tolerance ({} orders); the tail stops after {}",
            all.order_shares.len(),
            100.0 * with_rest,
            100.0 * without,
            100.0 * summed_off,
            summed.order_shares.len(),
            tail.order_shares.len()
        );
        assert!(
            with_rest < 0.1 * without,
            "the remainder recovers too little"
        );
        assert!(
            with_rest < summed_off,
            "the remainder ({with_rest:.3e}) is further off than summing every order to the \
             tolerance ({summed_off:.3e})"
        );
    }

    /// Every order carries less light than the one before it (from order 2
    /// on; the first is single scattering, which differs in kind), and in an
    /// atmosphere that absorbs a fifth of what it meets (ω₀ = 0.8) over a
    /// black ground, each order keeps at most ω₀ of the one before: a
    /// scattering event keeps ω₀ of the light, and some escapes. The same
    /// holds in a conservative `earth-hazy` over a white ground (ratio 1),
    /// at the resolution the bake fits to its aerosol: the atmosphere whose
    /// orders grew before session 7.
    #[test]
    fn orders_shrink_by_at_least_the_single_scattering_albedo() {
        let hazy = conservative_hazy(3);
        let hazy_sizes = crate::tables::bake::Resolution::default()
            .for_aerosol(&hazy)
            .ms;
        for (name, atm, base, ratio) in [
            (
                "rayleigh, white ground",
                rayleigh(0.0, 1.0, 3),
                sizes(),
                1.0,
            ),
            (
                "rayleigh, ω₀ 0.8, black ground",
                rayleigh(0.25, 0.0, 3),
                sizes(),
                0.8,
            ),
            (
                "conservative earth-hazy, white ground",
                hazy,
                hazy_sizes,
                1.0,
            ),
        ] {
            let shadow = ShadowTable::build(&atm, 257, 257);
            let sizes = MsSizes {
                radius: 8,
                sun: 10,
                zenith_sun: 0,
                max_order: 8,
                depth_spread_lines: false,
                ..base
            };
            let f = precompute_multiple(&atm, &shadow, sizes, 0.0);
            let s = &f.order_shares;
            eprintln!("{name}: shares {s:?}");
            assert_eq!(s.len(), 8);
            for n in 2..s.len() {
                assert!(
                    s[n] < ratio * s[n - 1],
                    "order {} carries {:.3e}, order {} {:.3e}",
                    n + 1,
                    s[n],
                    n,
                    s[n - 1]
                );
            }
        }
    }
}

#[cfg(test)]
mod consistency {
    use super::*;

    #[test]
    fn gathered_sky_equals_voxels_minus_order_one() {
        let atm = Atmosphere::load("earth").unwrap();
        let shadow = ShadowTable::build(&atm, 513, 513);
        let sizes = MsSizes {
            radius: 8,
            sun: 9,
            zenith_sun: 0,
            split_twilight_sun: false,
            split_radius: 0,
            source_mu: 8,
            source_azimuth: 4,
            sun_dense_source_azimuth: false,
            late_ring_min_sectors: RING_MIN_SECTORS,
            first_moment_kernels: false,
            steps: 32,
            late_steps: 32,
            directions: 14,
            lines_per_direction: 1,
            late_lines_per_direction: 1,
            max_order: 4,
            depth_spread_lines: false,
        };
        let one = precompute_multiple(
            &atm,
            &shadow,
            MsSizes {
                max_order: 1,
                depth_spread_lines: false,
                ..sizes
            },
            0.0,
        );
        let all = precompute_multiple(&atm, &shadow, sizes, 0.0);
        let nw = atm.wavelengths.len();
        let fold = crate::physics::spectrum::ColourFold::new(&atm.wavelengths);
        let ext = Coefficients::new(&atm).ext;
        let m = all.directions[0].len();
        for (i, j) in [(8u32, 0u32), (6, 0), (6, 3)] {
            let mu_s = all.mu_s(i);
            let r = all.radius(j);
            let x = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
            let (e_sun, e_y, up) = local_frame(x);
            for l in 0..m {
                let dl = all.directions[i as usize][l];
                if dl.z < 0.3 {
                    continue;
                }
                let d = (e_sun * dl.x + e_y * dl.y + up * dl.z).normalize();
                let span = crate::physics::geometry::shell_span(
                    x,
                    d,
                    atm.planet_radius_m,
                    atm.top_radius_m,
                )
                .unwrap();
                let mut g = vec![0.0; nw];
                let src = |y: DVec3, o: &mut [f64]| all.add_source_function(y, d, o);
                let none = |_: DVec3, o: &mut [f64]| o.iter_mut().for_each(|v| *v = 0.0);
                march(
                    &atm,
                    &shadow,
                    &ext,
                    x,
                    d,
                    span.t_end,
                    false,
                    32,
                    Source::Function,
                    &src,
                    &none,
                    &mut g,
                );
                let node = (i * sizes.radius + j) as usize;
                let gt = &all.g_total[(node * m + l) * nw..(node * m + l + 1) * nw];
                let g1 = &one.g_total[(node * m + l) * nw..(node * m + l + 1) * nw];
                let diff: Vec<f64> = gt.iter().zip(g1).map(|(a, b)| a - b).collect();
                eprintln!(
                    "mu_s {mu_s:.2} r-R {:.0} dir {dl:.2?}: gathered {:.4e} voxels-minus-1 {:.4e}",
                    r - atm.planet_radius_m,
                    fold.xyz(&g)[1],
                    fold.xyz(&diff)[1]
                );
            }
        }
    }
}
