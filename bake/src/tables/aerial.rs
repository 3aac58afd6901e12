//! Aerial perspective: for a camera at radius r looking along (μ, cos φ)
//! with the sun at μ_s, the light scattered toward the camera from the first
//! d metres of the ray, and their transmittance, for d from 0 to the scene's
//! fog distance.
//!
//! Stored *per metre* — in-scatter / d — so values stay finite and smooth
//! as d → 0 (they tend to the local source): the runtime multiplies by d,
//! and is exact at 1 m as at 100 km. Sections (kind 12, axes μ_s, r, μ,
//! cos φ, distance): tag k < 1000: single scattering of constituent k
//! without its phase function; tag 1000: multiple scattering (orders ≥ 2).
//! (Tag 1001, the optical depth per channel, is no longer written since
//! format 1.5: the fog's transmittance is the segment table's.) Each ray
//! is marched once with samples placed on every distance node.

use super::fold::Fold;
use super::ms::MsField;
use super::shadow::ShadowTable;
use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::fastmath::exp_neg;
use crate::physics::optics;
use glam::DVec3;
use rayon::prelude::*;
use serde::Serialize;
use skytables_formats::layout::{Axis, AxisMapping};
use skytables_formats::mapping;

/// One slab's tables: (single per scatterer, multiple).
type Slab = (Vec<Vec<f32>>, Vec<f32>);

/// The most samples one chord of the aerial tables is marched on (a
/// chord to distance node k takes k · substeps, the samples one ray to
/// the fog distance had on its way there before 1.8, up to this).
/// Measured before session 27, on samples quadratic in the distance, on
/// the default bake (2026-12-25) with the trapezoid in
/// metres, the fog horizon set (240 segments, all orders against its
/// stored Monte Carlo), in-scatter Y median / p90 / worst and Z median;
/// the 90 standard segments' Y median / p90 / worst (1 024-path Monte
/// Carlo); the aerial stage's time:
/// - uncapped (44 for the last node): 1.03 / 8.06 / 20.3, 0.78 %; 2.2 s;
/// - 16: 1.05 / 8.07 / 20.3, 0.79 %; 0.64 / 1.38 / 2.0 %; 1.3–1.6 s;
/// - 8: 1.08 / 8.14 / 20.3, 1.10 %; 0.60 / 1.44 / 1.9 %; 0.74–0.84 s;
/// - the μ axis before 1.8 (one ray per node): 1.61 / 9.68 / 27.7,
///   1.25 %; 0.91 / 2.99 / 7.3 %; 0.63 s.
///
/// Samples uniform in distance instead of quadratic (8): 1.04 / 8.15 /
/// 20.4, 1.00 %. But on 8 samples the trapezoid put +4.9 to +11.4 % into
/// `earth-hazy`'s single scattering from 1 km to the ground 50–100 km
/// away (the first steps are optically thick): the march now weighs
/// each step exactly for an extinction constant over it, and 8 samples
/// give 1.04 / 8.09 / 20.4, 0.95 %; 0.61 / 1.50 / 2.0 % (that hazy
/// single scattering −1.0 to +2.0 %). Haze's aerial tables have three
/// times the clear sky's nodes and each sample reads a field four times
/// as large: there the stage costs seconds.
///
/// Since session 27 the samples follow the integrand
/// ([`RayMarch::place_samples`]) instead of being quadratic in the
/// distance. Against the same chords on 176 samples, `earth-hazy`'s 90
/// standard segments (in-scatter Y median / p90 / worst): quadratic on 8
/// 0.72 / 3.53 / 5.03 %, on 16 0.18 / 0.89 / 1.34 %; placed on 8 0.44 /
/// 1.61 / 1.85 %, on 12 0.19 / 0.72 / 0.83 %. Against a 1 024-path Monte
/// Carlo (its Y standard error 1.7 % by median): 2.86 / 6.11 / 9.2 % →
/// 2.18 / 4.92 / 9.0 % on 8 placed samples (1.81 / 4.78 / 8.9 % on 12).
/// In clear air the fog horizon set went 0.66 / 6.32 / 14.5 → 0.59 /
/// 6.41 / 14.5 % (the 176-sample chords: 0.58 / 6.43 / 14.7 %), the 90
/// standard segments 0.63 / 1.37 / 2.0 → 0.64 / 1.30 / 1.9 %.
const CHORD_STEPS_MAX: u32 = 8;

/// The uniform points on which a chord's samples are placed
/// ([`RayMarch::place_samples`]): 16 and 32 place them alike to the
/// figures above (`earth-hazy`'s 90 segments and the fog horizon set).
const CHORD_PLACEMENT_POINTS: usize = 16;

/// Node counts of the aerial-perspective table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct AerialSizes {
    /// Sun cosine nodes.
    pub sun: u32,
    /// Camera radius nodes.
    pub radius: u32,
    /// Segment-end nodes (format 1.8; view zenith cosine nodes before):
    /// where a chord from the camera ends, from the lowest altitude it
    /// can reach at its length to straight up.
    pub view: u32,
    /// cos φ nodes.
    pub azimuth: u32,
    /// Distance nodes (quadratic).
    pub distance: u32,
    /// Samples between two distance nodes.
    pub substeps: u32,
}

/// The tables: per constituent single (no phase), multiple;
/// layout `[μ_s][r][μ][cos φ][d][channel]`, per metre.
pub struct Aerial {
    /// (constituent, data).
    pub single: Vec<(usize, Vec<f32>)>,
    /// Multiple scattering per metre.
    pub multiple: Vec<f32>,
    /// The five axes.
    pub axes: [Axis; 5],
}

/// Builds the aerial-perspective tables.
#[allow(clippy::too_many_arguments)]
pub fn precompute_aerial(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    field: &MsField,
    sizes: AerialSizes,
    azimuth_core: Option<f64>,
    mu_s_min: f64,
    max_radius_m: f64,
    fog_distance_m: f64,
    fold: &Fold,
) -> Aerial {
    let rg = atm.planet_radius_m;
    let nw = atm.wavelengths.len();
    let k = atm.species.len();
    let scatterers: Vec<usize> = (0..k)
        .filter(|&j| atm.species[j].scattering_per_m.iter().any(|&b| b > 0.0))
        .collect();
    let single_fold: Vec<Vec<Vec<f64>>> = scatterers
        .iter()
        .map(|&j| {
            let scale: Vec<f64> = (0..nw)
                .map(|w| atm.species[j].scattering_per_m[w] * atm.sun_irradiance[w])
                .collect();
            fold.scaled(&scale)
        })
        .collect();
    let axes = aerial_axes(
        sizes,
        azimuth_core,
        mu_s_min,
        (rg, max_radius_m),
        fog_distance_m,
    );
    let ext: Vec<Vec<f64>> = (0..k)
        .map(|j| {
            (0..nw)
                .map(|w| atm.species[j].extinction_per_m(w))
                .collect()
        })
        .collect();
    let ctx = RayMarch {
        atm,
        shadow,
        field,
        fold,
        sizes,
        azimuth_core,
        fog_distance_m,
        ext: &ext,
        scatterers: &scatterers,
        single_fold: &single_fold,
    };
    let slabs: Vec<Slab> = (0..sizes.sun * sizes.radius)
        .into_par_iter()
        .map(|ij| ctx.slab(ij / sizes.radius, ij % sizes.radius, mu_s_min, max_radius_m))
        .collect();
    let mut out = Aerial {
        single: scatterers.iter().map(|&q| (q, Vec::new())).collect(),
        multiple: Vec::new(),
        axes,
    };
    for (s, m) in slabs {
        for (si, v) in s.into_iter().enumerate() {
            out.single[si].1.extend_from_slice(&v);
        }
        out.multiple.extend_from_slice(&m);
    }
    out
}

/// A camera radius axis of `count` nodes from the planet (`rg`, m) to
/// `max_radius_m` (m), uniform in ρ = √(r² − R²).
fn radius_axis(count: u32, rg: f64, max_radius_m: f64) -> Axis {
    Axis {
        count,
        mapping: AxisMapping::Radius,
        lo: rg,
        hi: max_radius_m,
    }
}

/// The aerial tables' axes: sun cosine from `mu_s_min`, camera radius
/// (planet radius to `max_radius_m`, m), segment end, azimuth (about
/// `azimuth_core` or uniform in cos φ), distance to `fog_distance_m` (m).
fn aerial_axes(
    sizes: AerialSizes,
    azimuth_core: Option<f64>,
    mu_s_min: f64,
    (rg, max_radius_m): (f64, f64),
    fog_distance_m: f64,
) -> [Axis; 5] {
    [
        Axis {
            count: sizes.sun,
            mapping: AxisMapping::SunCosine,
            lo: mu_s_min,
            hi: 1.0,
        },
        radius_axis(sizes.radius, rg, max_radius_m),
        Axis {
            count: sizes.view,
            mapping: AxisMapping::SegmentEnd,
            lo: 0.0,
            hi: 1.0,
        },
        match azimuth_core {
            Some(c) => Axis {
                count: sizes.azimuth,
                mapping: AxisMapping::AzimuthCore,
                lo: c,
                hi: mapping::azimuth_core_top(c),
            },
            None => Axis {
                count: sizes.azimuth,
                mapping: AxisMapping::Linear,
                lo: 1.0,
                hi: -1.0,
            },
        },
        Axis {
            count: sizes.distance,
            mapping: AxisMapping::DistanceQuadratic,
            lo: 0.0,
            hi: fog_distance_m,
        },
    ]
}

/// What every ray of the aerial tables shares: the atmosphere, its shadow
/// table and voxel field, the fold to channels, the sizes and range, the
/// extinction per constituent and wavelength, the scattering constituents
/// and their folds (single scattering's β_s E per channel).
#[derive(Clone, Copy)]
struct RayMarch<'a> {
    atm: &'a Atmosphere,
    shadow: &'a ShadowTable,
    field: &'a MsField,
    fold: &'a Fold,
    sizes: AerialSizes,
    /// The azimuth axis' core ([`AxisMapping::AzimuthCore`]), or `None`
    /// for nodes uniform in cos φ.
    azimuth_core: Option<f64>,
    fog_distance_m: f64,
    ext: &'a [Vec<f64>],
    scatterers: &'a [usize],
    single_fold: &'a [Vec<Vec<f64>>],
}

/// One ray's rows of the tables (`distance × channels` each; single
/// scattering per scatterer).
struct RayOut<'o, 's> {
    single: &'o mut [&'s mut [f32]],
    multiple: &'o mut [f32],
}

/// Per-wavelength accumulators and scratch of one ray, reused across rays.
struct RayScratch {
    acc_s: Vec<Vec<f64>>,
    acc_m: Vec<f64>,
    src_scratch: Vec<f64>,
    tr: Vec<f64>,
    /// This sample's and the previous sample's integrands (single per
    /// scatterer, multiple).
    f_single: Vec<Vec<f64>>,
    f_ms: Vec<f64>,
    prev_single: Vec<Vec<f64>>,
    prev_ms: Vec<f64>,
    /// This sample's and the previous sample's optical depth from the
    /// camera per wavelength (the transmittance's is `tr`, `prev_tr`).
    tau: Vec<f64>,
    prev_tau: Vec<f64>,
    prev_tr: Vec<f64>,
    /// The chord's sample distances from the camera, m
    /// ([`RayMarch::place_samples`]).
    samples: Vec<f64>,
}

impl RayScratch {
    /// Zeroed scratch for `nw` wavelengths and `scatterers` scatterers.
    fn new(nw: usize, scatterers: usize) -> Self {
        RayScratch {
            acc_s: vec![vec![0.0f64; nw]; scatterers],
            acc_m: vec![0.0f64; nw],
            src_scratch: vec![0.0f64; nw],
            tr: vec![0.0f64; nw],
            f_single: vec![vec![0.0f64; nw]; scatterers],
            f_ms: vec![0.0f64; nw],
            prev_single: vec![vec![0.0f64; nw]; scatterers],
            prev_ms: vec![0.0f64; nw],
            tau: vec![0.0f64; nw],
            prev_tau: vec![0.0f64; nw],
            prev_tr: vec![0.0f64; nw],
            samples: Vec::with_capacity(CHORD_STEPS_MAX as usize + 1),
        }
    }
}

impl RayMarch<'_> {
    /// The rays of one (sun node `i`, camera radius node `j`) slab, the
    /// sun axis from `mu_s_min` and the radius axis up to `max_radius_m`:
    /// (single per scatterer, multiple), `[μ][cos φ][d][c]`.
    fn slab(&self, i: u32, j: u32, mu_s_min: f64, max_radius_m: f64) -> Slab {
        let (atm, sizes, fold) = (self.atm, self.sizes, self.fold);
        let scatterers = self.scatterers;
        let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
        let (nw, nc) = (atm.wavelengths.len(), fold.count());
        let per_ray = sizes.distance as usize * nc;
        let rays_per_slab = (sizes.view * sizes.azimuth) as usize;
        let ctx = self;
        let mu_s = mapping::sun_value(sizes.sun, rg, rt, mu_s_min, i as f64);
        let r = mapping::radius_value(sizes.radius, rg, max_radius_m, j as f64);
        // Field frame: sun along +Z.
        let x = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
        let up = x / r;
        let (e_sun, e_y) = crate::physics::geometry::sun_azimuth_frame(up);
        let mut single = vec![vec![0f32; rays_per_slab * per_ray]; scatterers.len()];
        let mut multiple = vec![0f32; rays_per_slab * per_ray];
        let mut scratch = RayScratch::new(nw, scatterers.len());
        let h = r - rg;
        let nd = sizes.distance as usize;
        // One chord per (end, azimuth, distance) node, marched to that
        // distance on the samples the node's distance has along one long
        // ray (its first k · substeps, quadratic in the distance).
        let mut node_single = vec![vec![0f32; 2 * nc]; scatterers.len()];
        let mut node_multiple = vec![0f32; 2 * nc];
        for a in 0..sizes.view {
            for b in 0..sizes.azimuth {
                let cos_phi = match self.azimuth_core {
                    Some(c) => mapping::azimuth_core_value(sizes.azimuth, c, b as f64),
                    None => mapping::linear_value(sizes.azimuth, 1.0, -1.0, b as f64),
                };
                let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
                let ray = (a * sizes.azimuth + b) as usize;
                let at = ray * per_ray;
                for k in 1..nd {
                    let u = k as f64 / (nd - 1) as f64;
                    let d = self.fog_distance_m * u * u;
                    let h_end = mapping::segment_end_value(sizes.view, rg, h, d, a as f64).max(0.0);
                    let mu = mapping::segment_mu(rg, h, d, h_end);
                    let sin_v = (1.0 - mu * mu).max(0.0).sqrt();
                    let v =
                        (e_sun * (sin_v * cos_phi) + e_y * (sin_v * sin_phi) + up * mu).normalize();
                    let chord = RayMarch {
                        sizes: AerialSizes {
                            distance: 2,
                            substeps: (k as u32 * sizes.substeps).min(CHORD_STEPS_MAX),
                            ..sizes
                        },
                        fog_distance_m: d,
                        ..*ctx
                    };
                    let mut out_single: Vec<&mut [f32]> =
                        node_single.iter_mut().map(|s| &mut s[..]).collect();
                    chord.march_ray(
                        x,
                        v,
                        RayOut {
                            single: &mut out_single,
                            multiple: &mut node_multiple,
                        },
                        &mut scratch,
                    );
                    // The chord's far end is node k; its start, the local
                    // source, is node 0's (in the first chord's direction,
                    // so the first distance interval joins one direction).
                    let first = if k == 1 { 0 } else { 1 };
                    for node in first..2 {
                        let to = at + (if node == 0 { 0 } else { k }) * nc;
                        let from = node * nc..(node + 1) * nc;
                        for (si, s) in single.iter_mut().enumerate() {
                            s[to..to + nc].copy_from_slice(&node_single[si][from.clone()]);
                        }
                        multiple[to..to + nc].copy_from_slice(&node_multiple[from]);
                    }
                }
            }
        }
        (single, multiple)
    }

    /// Writes one distance node's row (`at`: its first channel in the
    /// ray's rows) at distance `t` (m): the in-scatter accumulated so far
    /// per metre (`acc`: single per scatterer, multiple; at d = 0 the local
    /// integrands `local`).
    fn write_node(
        &self,
        t: f64,
        at: usize,
        (acc_s, acc_m): (&[Vec<f64>], &[f64]),
        (ps, pm): (&[Vec<f64>], &[f64]),
        out: &mut RayOut<'_, '_>,
    ) {
        let nc = self.fold.count();
        // Per metre; at d = 0 the local source itself.
        let per_m = |acc: &[f64], local: &[f64]| -> Vec<f64> {
            if t > 0.0 {
                acc.iter().map(|a| a / t).collect()
            } else {
                local.to_vec()
            }
        };
        {
            for si in 0..self.scatterers.len() {
                let v = per_m(&acc_s[si], &ps[si]);
                Fold::apply(&self.single_fold[si], &v, &mut out.single[si][at..at + nc]);
            }
            let v = per_m(acc_m, pm);
            Fold::apply(&self.fold.matrix, &v, &mut out.multiple[at..at + nc]);
        }
    }

    /// Marches the chord from the camera at `x` (field frame, m) along
    /// unit `v` to the fog distance on `substeps` samples
    /// ([`RayMarch::place_samples`]), each step weighed exactly for an
    /// extinction constant over it: at its two ends (the march's two
    /// distance nodes) the in-scatter per metre (single per scatterer
    /// without its phase, eq. 1's integrand; the field's orders ≥ 2, eq.
    /// 6's source), folded to channels.
    fn march_ray(&self, x: DVec3, v: DVec3, mut out: RayOut<'_, '_>, scratch: &mut RayScratch) {
        let (atm, sizes) = (self.atm, self.sizes);
        let (rg, k, nc) = (atm.planet_radius_m, atm.species.len(), self.fold.count());
        let nd = sizes.distance as usize;
        scratch
            .acc_s
            .iter_mut()
            .for_each(|s| s.iter_mut().for_each(|x| *x = 0.0));
        scratch.acc_m.iter_mut().for_each(|x| *x = 0.0);
        let mut cv = [0.0f64; MAX_SPECIES];
        // The previous sample's distance and densities (its integrands in
        // `prev_single`, `prev_ms`).
        let mut prev: Option<(f64, [f64; MAX_SPECIES])> = None;
        debug_assert_eq!(nd, 2, "a chord has two distance nodes");
        let n_steps = (nd - 1) * sizes.substeps as usize;
        self.place_samples(x, v, n_steps, &mut scratch.samples);
        for step in 0..=n_steps {
            let t = scratch.samples[step];
            // Beyond the ground (no terrain lies there; a chord to a
            // node never goes there, a ray of files before 1.8 did) the
            // ray goes on through the air at the ground: the point is
            // taken onto the ground sphere (session 11: a ray held per
            // metre beyond the ground grew linearly with d, +100 % at
            // 100 km from 1 km in earth-hazy's single scattering).
            let y = x + v * t;
            let ry = y.length();
            let y = if ry < rg { y * (rg / ry) } else { y };
            let rho = optics::densities_at(atm, y);
            if let Some((tp, rp)) = &prev {
                for q in 0..k {
                    cv[q] += 0.5 * (rp[q] + rho[q]) * (t - tp);
                }
            }
            for w in 0..atm.wavelengths.len() {
                let depth: f64 = (0..k).map(|q| self.ext[q][w] * cv[q]).sum();
                scratch.tau[w] = depth;
                scratch.tr[w] = exp_neg(-depth);
            }
            self.emissions(y, v, &rho, scratch);
            if let Some((tp, _)) = &prev {
                self.add_step(t - tp, scratch);
            }
            prev = Some((t, rho));
            let sc = &mut *scratch;
            std::mem::swap(&mut sc.f_single, &mut sc.prev_single);
            std::mem::swap(&mut sc.f_ms, &mut sc.prev_ms);
            std::mem::swap(&mut sc.tau, &mut sc.prev_tau);
            sc.prev_tr.copy_from_slice(&sc.tr);
            if step % sizes.substeps as usize == 0 {
                let at = step / sizes.substeps as usize * nc;
                let sc = &*scratch;
                self.write_node(
                    t,
                    at,
                    (&sc.acc_s, &sc.acc_m),
                    (&sc.prev_single, &sc.prev_ms),
                    &mut out,
                );
            }
        }
    }

    /// The distances (m from the camera at `x`, field frame, along unit
    /// `v`) of a chord's `n + 1` samples to the fog distance, into `out`:
    /// at equal steps of the integrand's main factors, the extinction
    /// coefficient times the transmittance from the camera (at the middle
    /// wavelength), plus a floor of their mean so no step grows past about
    /// twice the uniform one; found on [`CHORD_PLACEMENT_POINTS`] uniform
    /// points (densities only, no field reads). A chord down into haze
    /// crowds its samples where the aerosol is dense and still lit by the
    /// camera's view; a long grazing chord where its transmittance is
    /// still high.
    fn place_samples(&self, x: DVec3, v: DVec3, n: usize, out: &mut Vec<f64>) {
        const FINE: usize = CHORD_PLACEMENT_POINTS;
        out.clear();
        let d = self.fog_distance_m;
        let (atm, rg) = (self.atm, self.atm.planet_radius_m);
        let (k, middle) = (atm.species.len(), atm.wavelengths.len() / 2);
        let extinction = |t: f64| {
            let y = x + v * t;
            let ry = y.length();
            let y = if ry < rg { y * (rg / ry) } else { y };
            let rho = optics::densities_at(atm, y);
            (0..k).map(|q| self.ext[q][middle] * rho[q]).sum::<f64>()
        };
        let step = d / FINE as f64;
        let beta: [f64; FINE + 1] = core::array::from_fn(|i| extinction(step * i as f64));
        let mut weight = beta;
        let mut depth = 0.0;
        for i in 1..=FINE {
            depth += 0.5 * (beta[i - 1] + beta[i]) * step;
            weight[i] = beta[i] * (-depth).exp();
        }
        let floor = weight.iter().sum::<f64>() / (FINE + 1) as f64;
        let mut cumulative = [0f64; FINE + 1];
        for i in 1..=FINE {
            cumulative[i] = cumulative[i - 1] + 0.5 * (weight[i - 1] + weight[i]) + floor;
        }
        let total = cumulative[FINE];
        let mut j = 0;
        out.push(0.0);
        for i in 1..n {
            let want = total * i as f64 / n as f64;
            while j + 1 < FINE && cumulative[j + 1] < want {
                j += 1;
            }
            let span = cumulative[j + 1] - cumulative[j];
            let f = if span > 0.0 {
                ((want - cumulative[j]) / span).clamp(0.0, 1.0)
            } else {
                0.0
            };
            out.push(step * (j as f64 + f));
        }
        out.push(d);
    }

    /// The emissions J at `y` (field frame, m) toward the camera along
    /// `-v`, per metre and wavelength, the camera's transmittance not
    /// applied, into `scratch.f_single` (per scatterer: ρ·T_sun, β_s and
    /// the phase function left to the fold and the runtime) and
    /// `scratch.f_ms` (the field's source of orders ≥ 2); `rho`: the
    /// constituents' relative densities at `y`.
    fn emissions(&self, y: DVec3, v: DVec3, rho: &[f64; MAX_SPECIES], scratch: &mut RayScratch) {
        let (atm, k) = (self.atm, self.atm.species.len());
        scratch
            .f_single
            .iter_mut()
            .for_each(|s| s.iter_mut().for_each(|x| *x = 0.0));
        if let Some(c) = self.shadow.columns(y, DVec3::Z) {
            for w in 0..atm.wavelengths.len() {
                let depth: f64 = (0..k).map(|q| self.ext[q][w] * c[q]).sum();
                let ts = exp_neg(-depth);
                for (si, &q) in self.scatterers.iter().enumerate() {
                    scratch.f_single[si][w] = rho[q] * ts;
                }
            }
        }
        scratch.f_ms.iter_mut().for_each(|s| *s = 0.0);
        self.field
            .add_source(atm, y, v, &mut scratch.src_scratch, &mut scratch.f_ms);
    }

    /// Adds one step of `h` m to the accumulated in-scatter: ∫ J T dt
    /// with J linear in distance and the extinction constant over the
    /// step ([`optics::emission_weights`]), from the previous sample's
    /// emissions and transmittance to this one's. A chord's first steps
    /// in haze are optically thick: from 1 km to the ground 100 km away
    /// in `earth-hazy` the trapezoid on 8 samples put +5 to +11 % into
    /// single scattering.
    fn add_step(&self, h: f64, scratch: &mut RayScratch) {
        let sc = scratch;
        for w in 0..self.atm.wavelengths.len() {
            let a = (sc.tau[w] - sc.prev_tau[w]).max(0.0);
            let (wa, wb) = optics::exponential_step_weights_per_depth(a);
            let g = h * sc.prev_tr[w];
            sc.acc_m[w] += g * (wa * sc.prev_ms[w] + wb * sc.f_ms[w]);
            for si in 0..self.scatterers.len() {
                sc.acc_s[si][w] += g * (wa * sc.prev_single[si][w] + wb * sc.f_single[si][w]);
            }
        }
    }
}

/// Node counts of the segment optical-depth table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct SegmentSizes {
    /// Camera radius nodes (up to the aerial tables' highest camera).
    pub radius: u32,
    /// Segment-end nodes (end altitude, quadratic from the lowest
    /// reachable point to straight up).
    pub end: u32,
    /// Distance nodes (quadratic up to the fog distance).
    pub distance: u32,
}

/// The optical depth of straight segments, per metre and per channel,
/// over (camera radius, segment end, distance): −ln(T_c)/d with T_c the
/// sunlight-weighted transmittance of the segment (column densities by
/// adaptive quadrature), the local extinction at d = 0. Parameterised by
/// where the segment ends rather than by its direction, so terrain targets
/// (end altitudes near the ground) fall on nodes, and the grazing rays that
/// a view-cosine axis crowds into one cell spread over the whole axis.
pub fn precompute_segment_depth(
    atm: &Atmosphere,
    sizes: SegmentSizes,
    max_radius_m: f64,
    fog_distance_m: f64,
    fold: &Fold,
) -> (Vec<f32>, [Axis; 3]) {
    let nw = atm.wavelengths.len();
    let nc = fold.count();
    let sun_fold = fold.scaled(&atm.sun_irradiance);
    let sun_norm: Vec<f64> = sun_fold.iter().map(|r| r.iter().sum()).collect();
    segment_nodes(atm, sizes, max_radius_m, fog_distance_m, nc, |c, d, out| {
        let tau: Vec<f64> = (0..nw).map(|w| optics::optical_depth(atm, c, w)).collect();
        for (ch, o) in out.iter_mut().enumerate() {
            *o = if d > 0.0 {
                let tc: f64 = sun_fold[ch]
                    .iter()
                    .zip(&tau)
                    .map(|(f, t)| f * exp_neg(-t))
                    .sum::<f64>()
                    / sun_norm[ch].max(1e-300);
                (-tc.max(1e-300).ln() / d) as f32
            } else {
                // Local extinction, sunlight-weighted.
                (sun_fold[ch]
                    .iter()
                    .zip(&tau)
                    .map(|(f, t)| f * t)
                    .sum::<f64>()
                    / sun_norm[ch].max(1e-300)) as f32
            };
        }
    })
}

/// The segment columns (`SegmentColumns`, format 1.3) over the same kind of
/// axes as [`precompute_segment_depth`]: per node, C_k/d per constituent k,
/// the segment's mean relative density (the local density at d = 0).
/// Columns add along a segment, where channel transmittances do not
/// multiply.
pub fn precompute_segment_columns(
    atm: &Atmosphere,
    sizes: SegmentSizes,
    max_radius_m: f64,
    fog_distance_m: f64,
) -> (Vec<f32>, [Axis; 3]) {
    let nk = atm.species.len();
    segment_nodes(atm, sizes, max_radius_m, fog_distance_m, nk, |c, d, out| {
        for (o, ck) in out.iter_mut().zip(c) {
            *o = (if d > 0.0 { ck / d } else { *ck }) as f32;
        }
    })
}

/// The nodes of a segment table over (camera radius, segment end,
/// distance): for each node's straight segment (from a camera at the
/// node's radius, `d` m long, ending at the node's end altitude) its column
/// densities by adaptive quadrature (at d = 0 the local densities), which
/// `node` turns into the node's `width` values; with the axes.
fn segment_nodes(
    atm: &Atmosphere,
    sizes: SegmentSizes,
    max_radius_m: f64,
    fog_distance_m: f64,
    width: usize,
    node: impl Fn(&optics::Columns, f64, &mut [f32]) + Sync,
) -> (Vec<f32>, [Axis; 3]) {
    let rg = atm.planet_radius_m;
    let axes = [
        radius_axis(sizes.radius, rg, max_radius_m),
        Axis {
            count: sizes.end,
            mapping: AxisMapping::Linear,
            lo: 0.0,
            hi: 1.0,
        },
        Axis {
            count: sizes.distance,
            mapping: AxisMapping::DistanceQuadratic,
            lo: 0.0,
            hi: fog_distance_m,
        },
    ];
    let nd = sizes.distance as usize;
    let ne = sizes.end as usize;
    let rows: Vec<Vec<f32>> = (0..sizes.radius)
        .into_par_iter()
        .map(|i| {
            let r = mapping::radius_value(sizes.radius, rg, max_radius_m, i as f64);
            let h = r - rg;
            let x = DVec3::new(0.0, 0.0, r);
            let mut out = vec![0f32; ne * nd * width];
            let rho = optics::densities_at(atm, x);
            for e in 0..ne {
                for k in 0..nd {
                    let u = k as f64 / (nd - 1).max(1) as f64;
                    let d = fog_distance_m * u * u;
                    let c = if d > 0.0 {
                        let h_end =
                            mapping::segment_end_value(sizes.end, rg, h, d, e as f64).max(0.0);
                        let mu = mapping::segment_mu(rg, h, d, h_end);
                        let v = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                        optics::column_densities(atm, x, v, 0.0, d)
                    } else {
                        rho
                    };
                    let at = (e * nd + k) * width;
                    node(&c, d, &mut out[at..at + width]);
                }
            }
            out
        })
        .collect();
    (rows.concat(), axes)
}

/// The reddenings of the in-scatter fold's basis ([`inscatter_fold`]):
/// sunlight through a Rayleigh-like optical depth of k at
/// [`INSCATTER_FOLD_REFERENCE_NM`], E(λ)·exp(−k·(λ_ref/λ)⁴). Chosen on the
/// fog horizon set's segments beyond 100 km composed from the quadrature's
/// pieces (`earth` and `earth-hazy`, docs/where-methods-fail.md "The far
/// pieces' spectrum"): 0, 1.5 and 6 span the day's sunlight to the deep
/// red light of a sun just below the horizon.
pub const INSCATTER_FOLD_REDDENINGS: [f64; 3] = [0.0, 1.5, 6.0];

/// The reference wavelength of [`INSCATTER_FOLD_REDDENINGS`], nm.
pub const INSCATTER_FOLD_REFERENCE_NM: f64 = 550.0;

/// The in-scatter fold's values (`InscatterFold`, format 1.9): per
/// wavelength bin b the 3 × 3 kernel K_c,j,b (row c, the channel
/// attenuated; column j, the channel of the far piece's in-scatter),
/// K_c,j,b = f_c,b Σ_i B_i,b (M⁻¹)_i,j with f the fold's plain weights
/// (colour matching integrated over the bin, nm), B_i the basis spectra
/// E(λ)·exp(−k_i·(λ_ref/λ)⁴) ([`INSCATTER_FOLD_REDDENINGS`]; E the
/// sun's top-of-atmosphere irradiance) and M_c,i = Σ_b f_c,b B_i,b. A far
/// piece's channels S_j are reconstructed as the spectrum Σ_i a_i B_i
/// whose channels they are, attenuated by the near air's transmittance t_b
/// per bin and folded again: S'_c = Σ_j (Σ_b K_c,j,b t_b) S_j. Where t = 1
/// the kernel sums to the identity, so the composition is unchanged.
/// `None` when the basis does not determine three channels (M singular).
pub fn inscatter_fold(atm: &Atmosphere, fold: &Fold) -> Option<Vec<f32>> {
    let nw = atm.wavelengths.len();
    let basis: Vec<[f64; 3]> = (0..nw)
        .map(|w| {
            let x = (INSCATTER_FOLD_REFERENCE_NM / atm.wavelengths.centers_nm[w]).powi(4);
            INSCATTER_FOLD_REDDENINGS.map(|k| atm.sun_irradiance[w] * (-k * x).exp())
        })
        .collect();
    let weight = |c: usize, w: usize| fold.matrix.get(c).map_or(0.0, |row| row[w]);
    // M[c][i] = Σ_b f_c,b B_i,b, column-major for glam.
    let m = glam::DMat3::from_cols_array_2d(&core::array::from_fn(|i| {
        core::array::from_fn(|c| (0..nw).map(|w| weight(c, w) * basis[w][i]).sum())
    }));
    let det = m.determinant();
    let scale = m.to_cols_array().iter().fold(0f64, |a, x| a.max(x.abs()));
    if !(det.abs() > 1e-12 * scale.powi(3)) {
        return None;
    }
    let inv = m.inverse();
    let fields = skytables_formats::spec::INSCATTER_FOLD_FIELDS as usize;
    let mut v = vec![0f32; nw * fields];
    for w in 0..nw {
        // Σ_i B_i,b (M⁻¹)_i,j: row vector b · M⁻¹.
        let spectrum = inv.transpose() * glam::DVec3::from_array(basis[w]);
        for c in 0..3 {
            for j in 0..3 {
                v[w * fields + 3 * c + j] = (weight(c, w) * spectrum[j]) as f32;
            }
        }
    }
    Some(v)
}

/// The column-fold section's values (`ColumnFold`, format 1.3): per
/// wavelength bin b, the channels' sunlight weights w_c,b (each channel's
/// summing to 1; the fold of [`precompute_segment_depth`]'s T_c) and each
/// constituent's extinction coefficient at relative density 1, m⁻¹ (0 past
/// the atmosphere's constituents), so that T_c = Σ_b w_c,b exp(−Σ_k σ_k,b C_k).
pub fn column_fold(atm: &Atmosphere, fold: &Fold) -> Vec<f32> {
    let sun_fold = fold.scaled(&atm.sun_irradiance);
    let sun_norm: Vec<f64> = sun_fold.iter().map(|r| r.iter().sum()).collect();
    let fields = skytables_formats::spec::COLUMN_FOLD_FIELDS as usize;
    let nw = atm.wavelengths.len();
    let mut v = vec![0f32; nw * fields];
    for w in 0..nw {
        let row = &mut v[w * fields..(w + 1) * fields];
        for c in 0..3.min(sun_fold.len()) {
            row[c] = (sun_fold[c][w] / sun_norm[c].max(1e-300)) as f32;
        }
        for (k, s) in atm.species.iter().enumerate() {
            row[3 + k] = s.extinction_per_m(w) as f32;
        }
    }
    v
}
