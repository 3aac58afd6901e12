//! The sky radiance over sun angle (paper §4 made into a table): single
//! scattering of each scattering constituent *without* its phase function,
//! over (μ_s, r, μ, cos φ), integrated along each node's view ray with the
//! summed shadow table for the sun's attenuation (paper §4.2); the view-side
//! attenuation accumulates along the ray.
//!
//! Frame of a node: viewer at (0, 0, r), sun (√(1−μ_s²), 0, μ_s), view
//! (√(1−μ²) cos φ, √(1−μ²) sin φ, μ); φ is the view azimuth from the sun's.

use super::fold::Fold;
use super::shadow::ShadowTable;
use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::fastmath::exp_neg_f32;
use crate::physics::optics;
use glam::DVec3;
use rayon::prelude::*;
use skytables_formats::layout::{Axis, AxisMapping};
use skytables_formats::mapping;

/// Node counts of a 4-D sky table and the quadrature steps per ray.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct SkySizes {
    /// Sun zenith cosine nodes (slowest axis).
    pub sun: u32,
    /// Radius nodes.
    pub radius: u32,
    /// View zenith cosine nodes (even; half ground, half sky).
    pub view: u32,
    /// cos φ nodes.
    pub azimuth: u32,
    /// Quadrature nodes per view ray.
    pub steps: u32,
}

/// The domain of the sky tables.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SkyDomain {
    /// Planet radius, m.
    pub planet_radius_m: f64,
    /// Top radius, m.
    pub top_radius_m: f64,
    /// Highest viewer radius tabulated, m (≤ top).
    pub max_radius_m: f64,
    /// Lowest sun zenith cosine tabulated.
    pub mu_s_min: f64,
    /// The sun axis' mapping: [`AxisMapping::SunHorizon`] (the sun
    /// measured from each radius's own horizon),
    /// [`AxisMapping::SunCosine`] (the ground's at every radius) or
    /// [`AxisMapping::SunCosineZenith`] (the ground's with nodes added
    /// near the zenith).
    #[serde(skip)]
    pub sun_mapping: AxisMapping,
    /// The view axis' mapping: [`AxisMapping::ViewCosineSplitRoot`] (the
    /// nodes at √ of the distance fraction within each half) or
    /// [`AxisMapping::ViewCosineSplit`] (at the fraction).
    #[serde(skip)]
    pub view_mapping: AxisMapping,
    /// The azimuth axis' core c (the half angle's sine): `None` for an
    /// axis uniform in cos φ from 1 to −1 ([`AxisMapping::Linear`]),
    /// `Some(c)` for one crowded toward the sun's azimuth about a core
    /// quadratic in φ ([`AxisMapping::AzimuthCore`], from c to √(1 + c²)).
    #[serde(skip)]
    pub azimuth_core: Option<f64>,
}

impl SkyDomain {
    /// The four axes, slowest first.
    pub fn axes(&self, s: &SkySizes) -> [Axis; 4] {
        [
            Axis {
                count: s.sun,
                mapping: self.sun_mapping,
                lo: self.mu_s_min,
                hi: 1.0,
            },
            Axis {
                count: s.radius,
                mapping: AxisMapping::Radius,
                lo: self.planet_radius_m,
                hi: self.max_radius_m,
            },
            Axis {
                count: s.view,
                mapping: self.view_mapping,
                lo: self.planet_radius_m,
                hi: self.top_radius_m,
            },
            {
                let (kind, lo, hi) = match self.azimuth_core {
                    Some(c) => (AxisMapping::AzimuthCore, c, mapping::azimuth_core_top(c)),
                    None => (AxisMapping::Linear, 1.0, -1.0),
                };
                Axis {
                    count: s.azimuth,
                    mapping: kind,
                    lo,
                    hi,
                }
            },
        ]
    }

    /// Sun zenith cosine at sun node i for a viewer at radius `r` (m).
    pub fn mu_s(&self, s: &SkySizes, i: u32, r: f64) -> f64 {
        let (planet, top) = (self.planet_radius_m, self.top_radius_m);
        match self.sun_mapping {
            AxisMapping::SunHorizon => {
                let ranges = (self.mu_s_min, self.max_radius_m);
                mapping::sun_horizon_value(s.sun, (planet, top), ranges, r, i as f64)
            }
            AxisMapping::SunCosineZenith => mapping::sun_zenith_value(
                s.sun,
                mapping::ZENITH_SUN_NODES,
                planet,
                top,
                self.mu_s_min,
                i as f64,
            ),
            _ => mapping::sun_value(s.sun, planet, top, self.mu_s_min, i as f64),
        }
    }

    /// Radius at radius node j.
    pub fn radius(&self, s: &SkySizes, j: u32) -> f64 {
        mapping::radius_value(s.radius, self.planet_radius_m, self.max_radius_m, j as f64)
    }

    /// cos φ at azimuth node l.
    pub fn cos_phi(&self, s: &SkySizes, l: u32) -> f64 {
        match self.azimuth_core {
            Some(core) => mapping::azimuth_core_value(s.azimuth, core, l as f64),
            None => mapping::linear_value(s.azimuth, 1.0, -1.0, l as f64),
        }
    }
}

/// One view ray of a (μ_s, r) slab of a sky table.
#[derive(Debug, Clone, Copy)]
pub struct SlabRay {
    /// Index of the node within the slab (μ node × azimuth count + φ node).
    pub index: usize,
    /// Direction in the viewer's local frame (x toward the sun's azimuth,
    /// y across, z up).
    pub local: DVec3,
    /// Length to where the ray ends, m.
    pub length_m: f64,
    /// True when it ends on the ground.
    pub ground: bool,
}

/// The view rays of the slab at radius `r` (m), in table order.
pub fn slab_rays(domain: &SkyDomain, sizes: &SkySizes, r: f64) -> Vec<SlabRay> {
    let mut out = Vec::with_capacity((sizes.view * sizes.azimuth) as usize);
    for m in 0..sizes.view {
        let (mu, length_m, ground) = mapping::view_split_ray(
            sizes.view,
            domain.view_mapping,
            domain.planet_radius_m,
            domain.top_radius_m,
            r,
            m,
        );
        let sin_v = (1.0 - mu * mu).max(0.0).sqrt();
        for l in 0..sizes.azimuth {
            let cos_phi = domain.cos_phi(sizes, l);
            let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
            out.push(SlabRay {
                index: (m * sizes.azimuth + l) as usize,
                local: DVec3::new(sin_v * cos_phi, sin_v * sin_phi, mu),
                length_m,
                ground,
            });
        }
    }
    out
}

/// Quadrature nodes on [0, t_end] for a ray from radius `r` with zenith
/// cosine `mu`: crowded (quadratically) toward the ray's lowest point,
/// where density is highest. Returns (t, trapezoid weight) pairs.
pub fn ray_nodes(r: f64, mu: f64, t_end: f64, n: u32, out: &mut Vec<(f64, f64)>) {
    out.clear();
    if !(t_end > 0.0) {
        out.push((0.0, 0.0));
        return;
    }
    // At least 6 nodes: 3 on each side of the lowest point.
    let n = n.max(6) as usize;
    let t_low = (-r * mu).clamp(0.0, t_end);
    let mut ts: Vec<f64> = Vec::with_capacity(n + 1);
    let n_a = if t_low > 0.0 {
        ((n as f64 * t_low / t_end).round() as usize).clamp(3, n - 3)
    } else {
        0
    };
    for i in 0..n_a {
        let u = i as f64 / n_a as f64;
        ts.push(t_low * (1.0 - (1.0 - u) * (1.0 - u)));
    }
    let n_b = n - n_a;
    for i in 0..=n_b {
        let u = i as f64 / n_b as f64;
        ts.push(t_low + (t_end - t_low) * u * u);
    }
    for i in 0..ts.len() {
        let left = if i > 0 { ts[i] - ts[i - 1] } else { 0.0 };
        let right = if i + 1 < ts.len() {
            ts[i + 1] - ts[i]
        } else {
            0.0
        };
        out.push((ts[i], 0.5 * (left + right)));
    }
}

/// How far the single-scattering rays' nodes follow the optical depth
/// (`depth_spread_nodes`). Measured (session 10, the six aerosol loads'
/// references): at 0.5 the day medians of `earth` 0.48 → 0.44 %, aerosol
/// × 10 0.72 → 0.65 %, τ 1 1.24 → 1.05 %, the twilight medians 0.1–0.3
/// points lower, the bake's time unchanged; single scattering at
/// `earth-hazy`'s low-sun horizon (1 km, sun 0.5° up) +10.4 → +6.9 % (as
/// 56 steps instead of 32 do). 0.7 moved the hazy p99 6.0 → 6.3 %.
pub const DEPTH_SPREAD: f64 = 0.5;

/// Moves a ray's quadrature nodes (from [`ray_nodes`]) so they are
/// uniform in (1 − `alpha`) × their index plus `alpha` × the fraction of
/// the ray's extinction optical depth (at the middle wavelength sample of
/// `ext`, the extinction per species and wavelength at density 1)
/// reached: the steps through thick air (the haze along a grazing ray,
/// where the sun's attenuation changes fastest) get more of the nodes. The
/// depth is integrated on 8 pieces per original step; the first and last
/// nodes stay. Weights are trapezoid weights (m), as [`ray_nodes`]'s.
pub(crate) fn depth_spread_nodes(
    atm: &Atmosphere,
    ext: &[Vec<f32>],
    r: f64,
    mu: f64,
    alpha: f64,
    nodes: &mut [(f64, f64)],
) {
    let n = nodes.len();
    if n < 3 {
        return;
    }
    let w = atm.wavelengths.len() / 2;
    let sigma = |t: f64| {
        let radius = (r * r + t * (2.0 * r * mu + t)).max(0.0).sqrt();
        let rho = optics::densities_at_radius(atm, radius);
        (0..atm.species.len())
            .map(|j| ext[j][w] as f64 * rho[j])
            .sum::<f64>()
    };
    // The optical depth at a fine grid: 8 pieces per step, trapezoid.
    let fine = 8;
    let mut ts = Vec::with_capacity((n - 1) * fine + 1);
    for i in 0..n - 1 {
        for q in 0..fine {
            let f = q as f64 / fine as f64;
            ts.push(nodes[i].0 + f * (nodes[i + 1].0 - nodes[i].0));
        }
    }
    ts.push(nodes[n - 1].0);
    let mut tau = vec![0.0; ts.len()];
    let mut prev = sigma(ts[0]);
    for q in 1..ts.len() {
        let here = sigma(ts[q]);
        tau[q] = tau[q - 1] + 0.5 * (prev + here) * (ts[q] - ts[q - 1]);
        prev = here;
    }
    let total = tau[ts.len() - 1];
    if !(total > 0.0) {
        return;
    }
    let coord: Vec<f64> = (0..ts.len())
        .map(|q| (1.0 - alpha) * q as f64 / (ts.len() - 1) as f64 + alpha * tau[q] / total)
        .collect();
    let mut out: Vec<f64> = Vec::with_capacity(n);
    let mut q = 0;
    for k in 0..n {
        let c = k as f64 / (n - 1) as f64;
        while q + 1 < ts.len() - 1 && coord[q + 1] < c {
            q += 1;
        }
        let (c0, c1) = (coord[q], coord[q + 1]);
        let f = if c1 > c0 {
            ((c - c0) / (c1 - c0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        out.push(ts[q] + f * (ts[q + 1] - ts[q]));
    }
    out[0] = nodes[0].0;
    out[n - 1] = nodes[n - 1].0;
    for (i, node) in nodes.iter_mut().enumerate() {
        let left = if i > 0 { out[i] - out[i - 1] } else { 0.0 };
        let right = if i + 1 < n { out[i + 1] - out[i] } else { 0.0 };
        *node = (out[i], 0.5 * (left + right));
    }
}

/// Per-wavelength integrals along one view ray: for each scattering
/// constituent k, ∫ ρ_k T_view T_sun ds (m), and the view ray's columns.
pub struct RayIntegrals {
    /// `[species][wavelength]`.
    pub per_species: Vec<Vec<f64>>,
}

/// Integrates single scattering (without phase, sun irradiance and β_s)
/// along the ray from `x` in direction `v` of length `t_end` (m), whether
/// it ends on the ground or at the top: the light the ground reflects is
/// not single scattering (the multiple-scattering table holds it).
#[allow(clippy::too_many_arguments)]
pub fn integrate_single(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    x: DVec3,
    v: DVec3,
    to_sun: DVec3,
    t_end: f64,
    steps: u32,
    nodes: &mut Vec<(f64, f64)>,
    acc: &mut [Vec<f64>],
) {
    integrate_single_with(
        atm,
        &|y| shadow.columns(y, to_sun),
        x,
        v,
        t_end,
        steps,
        nodes,
        acc,
    )
}

/// [`integrate_single`] with the sun's column densities from any source
/// (the shadow table, or direct integration for comparison).
#[allow(clippy::too_many_arguments)]
pub fn integrate_single_with(
    atm: &Atmosphere,
    sun_columns: &dyn Fn(DVec3) -> Option<crate::physics::optics::Columns>,
    x: DVec3,
    v: DVec3,
    t_end: f64,
    steps: u32,
    nodes: &mut Vec<(f64, f64)>,
    acc: &mut [Vec<f64>],
) {
    let mut ray = ViewRay::default();
    let r = x.length();
    let ext = SpeciesExtinction::new(atm);
    ray.prepare(atm, &ext, r, x.dot(v) / r, t_end, steps);
    nodes.clear();
    nodes.extend_from_slice(&ray.nodes);
    ray.accumulate(
        &mut RayScratch::default(),
        atm,
        &ext,
        sun_columns,
        x,
        v,
        acc,
    );
}

/// Lanes of the wavelength loops (f32): rows are padded to whole lanes.
const LANES: usize = 8;

/// Extinction per species, contiguous over wavelengths, in f32 (the
/// wavelength loops vectorise over it), m⁻¹ at density 1; each row
/// zero-padded to whole `LANES`.
pub struct SpeciesExtinction(Vec<Vec<f32>>);

impl SpeciesExtinction {
    /// From the atmosphere's coefficients.
    pub fn new(atm: &Atmosphere) -> Self {
        let nw = atm.wavelengths.len();
        let padded = nw.div_ceil(LANES) * LANES;
        SpeciesExtinction(
            atm.species
                .iter()
                .map(|s| {
                    (0..padded)
                        .map(|w| {
                            if w < nw {
                                s.extinction_per_m(w) as f32
                            } else {
                                0.0
                            }
                        })
                        .collect()
                })
                .collect(),
        )
    }
}

/// What the rays of one (r, μ) share whatever their azimuth: quadrature
/// nodes, densities and the view-side weights (all depend on the altitude
/// along the ray only, which does not depend on azimuth).
#[derive(Default)]
pub struct ViewRay {
    /// (t, trapezoid weight) pairs, m (the weights are not used here: see
    /// `weights`).
    pub nodes: Vec<(f64, f64)>,
    /// Densities at each node.
    rho: Vec<[f64; MAX_SPECIES]>,
    /// Per node and wavelength (rows padded to [`LANES`]): the exponential
    /// integrator's weight of the node's emission
    /// ([`optics::emission_weights`] over the view-side optical depth), m.
    /// Then ∫ ρ_k T_view T_sun ds = Σ_n ρ_k,n T_sun,n W_n (the trapezoid
    /// in metres, which treated e^{−τ} as linear, gained 11 % at the
    /// horizon in haze).
    weights: Vec<f32>,
}

/// Scratch of [`ViewRay::accumulate`] (one per thread).
#[derive(Default)]
pub struct RayScratch {
    /// Per-wavelength sun transmittance times weight.
    tr: Vec<f32>,
    /// Per-species sums over wavelengths.
    sums: Vec<Vec<f32>>,
}

impl ViewRay {
    /// Prepares the ray from radius `r` (m) with zenith cosine `mu`, length
    /// `t_end` (m), with about `steps` nodes: the nodes, the densities
    /// there, the view-side column densities between nodes (8-point
    /// Gauss–Legendre per step), and the weights.
    pub fn prepare(
        &mut self,
        atm: &Atmosphere,
        ext: &SpeciesExtinction,
        r: f64,
        mu: f64,
        t_end: f64,
        steps: u32,
    ) {
        let k = atm.species.len();
        let nw = atm.wavelengths.len();
        ray_nodes(r, mu, t_end, steps, &mut self.nodes);
        depth_spread_nodes(atm, &ext.0, r, mu, DEPTH_SPREAD, &mut self.nodes);
        self.rho.clear();
        let origin = DVec3::new(0.0, 0.0, r);
        let dir = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
        let n_nodes = self.nodes.len();
        let mut cv = [0.0f64; MAX_SPECIES];
        let mut depth = vec![0.0f64; n_nodes * nw];
        let mut sigma = vec![0.0f64; n_nodes * nw];
        for (q, &(t, _)) in self.nodes.iter().enumerate() {
            // |x + v t| from (r, μ, t): the same for every azimuth.
            let radius = (r * r + t * (2.0 * r * mu + t)).max(0.0).sqrt();
            let rho_here = optics::densities_at_radius(atm, radius);
            if q > 0 {
                let tp = self.nodes[q - 1].0;
                let c = optics::columns_gl8(atm, origin, dir, tp, t);
                for j in 0..k {
                    cv[j] += c[j];
                }
            }
            for w in 0..nw {
                let (mut tau, mut sig) = (0.0, 0.0);
                for j in 0..k {
                    let e = ext.0[j][w] as f64;
                    tau += e * cv[j];
                    sig += e * rho_here[j];
                }
                depth[q * nw + w] = tau;
                sigma[q * nw + w] = sig;
            }
            self.rho.push(rho_here);
        }
        let ts: Vec<f64> = self.nodes.iter().map(|&(t, _)| t).collect();
        let mut weights = vec![0.0f64; n_nodes * nw];
        optics::emission_weights(&ts, &depth, nw, &mut weights);
        let padded = nw.div_ceil(LANES) * LANES;
        self.weights.clear();
        self.weights.resize(n_nodes * padded, 0.0);
        for q in 0..n_nodes {
            for w in 0..nw {
                self.weights[q * padded + w] = weights[q * nw + w] as f32;
            }
        }
    }

    /// Per-species integrals ∫ ρ_k T_view T_sun ds (m) along this ray from
    /// `x` in direction `v`, into `acc[species][wavelength]`.
    #[allow(clippy::too_many_arguments)]
    pub fn accumulate(
        &self,
        scratch: &mut RayScratch,
        atm: &Atmosphere,
        ext: &SpeciesExtinction,
        sun_columns: &dyn Fn(DVec3) -> Option<crate::physics::optics::Columns>,
        x: DVec3,
        v: DVec3,
        acc: &mut [Vec<f64>],
    ) {
        let nw = atm.wavelengths.len();
        let padded = nw.div_ceil(LANES) * LANES;
        let k = atm.species.len();
        scratch.tr.resize(padded, 0.0);
        scratch.sums.resize(k, Vec::new());
        for s in scratch.sums.iter_mut() {
            s.clear();
            s.resize(padded, 0.0);
        }
        let (tr, sums) = (&mut scratch.tr, &mut scratch.sums);
        for (q, &(t, _)) in self.nodes.iter().enumerate() {
            let wq = &self.weights[q * padded..(q + 1) * padded];
            if wq.iter().all(|&w| w == 0.0) {
                continue;
            }
            let y = x + v * t;
            let Some(c_sun) = sun_columns(y) else {
                continue;
            };
            let rho = &self.rho[q];
            // Whole lanes at a time (the padding's extinction is 0).
            for (lane, t) in tr.chunks_exact_mut(LANES).enumerate() {
                let t: &mut [f32; LANES] = t.try_into().expect("whole lanes");
                *t = [0.0; LANES];
                for j in 0..k {
                    let cj = c_sun[j] as f32;
                    let e = &ext.0[j][lane * LANES..(lane + 1) * LANES];
                    for (t, e) in t.iter_mut().zip(e) {
                        *t -= e * cj;
                    }
                }
                let wl: &[f32; LANES] = wq[lane * LANES..(lane + 1) * LANES]
                    .try_into()
                    .expect("whole lanes");
                for t in t.iter_mut() {
                    *t = exp_neg_f32(*t);
                }
                for (t, w) in t.iter_mut().zip(wl.iter()) {
                    *t *= w;
                }
                for (j, a) in sums.iter_mut().enumerate() {
                    let r = rho[j] as f32;
                    if r == 0.0 {
                        continue;
                    }
                    let a = &mut a[lane * LANES..(lane + 1) * LANES];
                    for (a, t) in a.iter_mut().zip(t.iter()) {
                        *a += r * t;
                    }
                }
            }
        }
        for (a, s) in acc.iter_mut().zip(sums.iter()) {
            for (a, s) in a.iter_mut().zip(s) {
                *a = *s as f64;
            }
        }
    }
}

/// Fills the single-scattering tables: one per scattering constituent,
/// values Σ_w `fold[c][w]` · β_s,k(λ_w) · E(λ_w) · ∫ρ_k T T_sun ds, layout
/// `[μ_s][r][μ][cos φ][channel]`. Returns (constituent index, data) pairs.
pub fn precompute_single(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    domain: &SkyDomain,
    sizes: &SkySizes,
    fold: &Fold,
) -> Vec<(usize, Vec<f32>)> {
    precompute_single_with(atm, &|y, s| shadow.columns(y, s), domain, sizes, fold)
}

/// [`precompute_single`] with the sun's column densities at a point
/// (planet-centred, m) toward the sun (unit) from any source: the summed
/// shadow table (the paper's) or the (r, μ) table of the ablation.
pub fn precompute_single_with(
    atm: &Atmosphere,
    sun_columns_at: &(dyn Fn(DVec3, DVec3) -> Option<crate::physics::optics::Columns> + Sync),
    domain: &SkyDomain,
    sizes: &SkySizes,
    fold: &Fold,
) -> Vec<(usize, Vec<f32>)> {
    let scatterers: Vec<usize> = (0..atm.species.len())
        .filter(|&k| atm.species[k].scattering_per_m.iter().any(|&b| b > 0.0))
        .collect();
    let matrices: Vec<Vec<Vec<f64>>> = scatterers
        .iter()
        .map(|&k| {
            let scale: Vec<f64> = (0..atm.wavelengths.len())
                .map(|w| atm.species[k].scattering_per_m[w] * atm.sun_irradiance[w])
                .collect();
            fold.scaled(&scale)
        })
        .collect();
    let nc = fold.count();
    let per_slab = (sizes.view * sizes.azimuth) as usize * nc;
    // The view rays' shared part depends on (r, μ) only: prepared once per
    // radius and view node, read by every sun and azimuth.
    let ext_view = SpeciesExtinction::new(atm);
    let view_rays: Vec<Vec<ViewRay>> = (0..sizes.radius)
        .into_par_iter()
        .map(|j| {
            let r = domain.radius(sizes, j);
            slab_rays(domain, sizes, r)
                .iter()
                .step_by(sizes.azimuth.max(1) as usize)
                .map(|ray| {
                    let mut v = ViewRay::default();
                    v.prepare(atm, &ext_view, r, ray.local.z, ray.length_m, sizes.steps);
                    v
                })
                .collect()
        })
        .collect();
    let slabs: Vec<Vec<Vec<f32>>> = (0..sizes.sun * sizes.radius)
        .into_par_iter()
        .map(|ij| {
            let (i, j) = (ij / sizes.radius, ij % sizes.radius);
            let r = domain.radius(sizes, j);
            let mu_s = domain.mu_s(sizes, i, r);
            let x = DVec3::new(0.0, 0.0, r);
            let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s);
            let nw = atm.wavelengths.len();
            let mut acc = vec![vec![0.0; nw]; atm.species.len()];
            let mut out: Vec<Vec<f32>> = vec![vec![0.0; per_slab]; scatterers.len()];
            let ext = SpeciesExtinction::new(atm);
            let mut scratch = RayScratch::default();
            let sun_columns = |y: DVec3| sun_columns_at(y, sun);
            for (q, ray) in slab_rays(domain, sizes, r).into_iter().enumerate() {
                // Rays come μ-major, `azimuth` per μ.
                let view_ray = &view_rays[j as usize][q / sizes.azimuth.max(1) as usize];
                view_ray.accumulate(
                    &mut scratch,
                    atm,
                    &ext,
                    &sun_columns,
                    x,
                    ray.local,
                    &mut acc,
                );
                let at = ray.index * nc;
                for (s, &k) in scatterers.iter().enumerate() {
                    Fold::apply(&matrices[s], &acc[k], &mut out[s][at..at + nc]);
                }
            }
            out
        })
        .collect();
    scatterers
        .iter()
        .enumerate()
        .map(|(s, &k)| {
            let mut data = Vec::with_capacity(slabs.len() * per_slab);
            for slab in &slabs {
                data.extend_from_slice(&slab[s]);
            }
            (k, data)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solvers::single::compute_single_scattering;

    /// The ray integral through the shadow table against the converged
    /// quadrature of eq. (1), at table nodes (no interpolation).
    #[test]
    fn node_values_match_quadrature() {
        let atm = Atmosphere::load("earth").unwrap();
        let shadow = ShadowTable::build(&atm, 513, 513);
        let nw = atm.wavelengths.len();
        let mut acc = vec![vec![0.0; nw]; atm.species.len()];
        let mut nodes = Vec::new();
        let mut worst = 0.0f64;
        let mut errs = Vec::new();
        let split = AxisMapping::ViewCosineSplitRoot;
        for &(h, mu_s, n_view, j, cos_phi) in &[
            (0.0, 0.5, 128u32, 100u32, 0.0),
            (0.0, 0.5, 128, 64, 1.0),
            (0.0, 0.05, 128, 66, 1.0),
            (0.0, 0.05, 128, 70, -1.0),
            (1000.0, 0.8, 128, 30, 0.5),
            (1000.0, -0.05, 128, 80, 1.0),
            (10_000.0, 0.3, 128, 63, 0.7),
            (10_000.0, 0.3, 128, 20, -0.3),
            (40_000.0, 0.1, 128, 60, 1.0),
            (40_000.0, 0.9, 128, 127, 0.0),
        ] {
            let r = atm.planet_radius_m + h;
            let (mu, t_end, _) =
                mapping::view_split_ray(n_view, split, atm.planet_radius_m, atm.top_radius_m, r, j);
            let x = DVec3::new(0.0, 0.0, r);
            let sin_v = (1.0 - mu * mu).sqrt();
            let sin_phi = (1.0f64 - cos_phi * cos_phi).sqrt();
            let v = DVec3::new(sin_v * cos_phi, sin_v * sin_phi, mu);
            let sun = DVec3::new((1.0f64 - mu_s * mu_s).sqrt(), 0.0, mu_s);
            integrate_single(&atm, &shadow, x, v, sun, t_end, 48, &mut nodes, &mut acc);
            let q = compute_single_scattering(&atm, x, v, sun, Some(t_end * (1.0 - 1e-12)));
            for w in [0usize, 17, 40] {
                let table: f64 = (0..atm.species.len())
                    .map(|k| {
                        acc[k][w]
                            * atm.species[k].scattering_per_m[w]
                            * atm.species[k].phase.eval(v.dot(sun))
                            * atm.sun_irradiance[w]
                    })
                    .sum();
                let rel = (table / q.inscatter[w] - 1.0).abs();
                errs.push(rel);
                worst = worst.max(rel);
                assert!(
                    rel < 0.02,
                    "h {h} mu_s {mu_s} j {j}: {table} vs {} ({rel:e})",
                    q.inscatter[w]
                );
            }
        }
        errs.sort_by(f64::total_cmp);
        eprintln!(
            "sky single node values vs quadrature: median {:.2e}, worst {worst:.2e}",
            errs[errs.len() / 2]
        );
    }
}
