//! Tables derived from the shadow table and the multiple-scattering field:
//! the sky's multiple-scattering part over (μ_s, r, μ, cos φ), the
//! transmittance over (r, μ), horizontal irradiance (direct, diffuse) over
//! (μ_s, r), and the directional transmittance voxels over (direction, μ_s,
//! r). All folded to the bake's channels.

use super::fold::Fold;
use super::ms::{LineTrace, MS_MU_S_MIN, MsField, Source, march_traced};
use super::shadow::ShadowTable;
use super::sky::{SkyDomain, SkySizes};
use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::ground::lambert_radiance;
use glam::DVec3;
use rayon::prelude::*;
use skytables_formats::mapping;

fn extinction(atm: &Atmosphere) -> Vec<[f64; MAX_SPECIES]> {
    (0..atm.wavelengths.len())
        .map(|w| {
            let mut e = [0.0; MAX_SPECIES];
            for (k, s) in atm.species.iter().enumerate() {
                e[k] = s.extinction_per_m(w);
            }
            e
        })
        .collect()
}

/// Direct solar irradiance per wavelength on a surface facing the sun at
/// `p` (planet-centred, sun along `to_sun`), W m⁻² nm⁻¹.
pub fn sun_irradiance_at(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    p: DVec3,
    to_sun: DVec3,
    out: &mut [f64],
) {
    match shadow.columns(p, to_sun) {
        None => out.iter_mut().for_each(|o| *o = 0.0),
        Some(c) => {
            for (w, o) in out.iter_mut().enumerate() {
                let tau: f64 = atm
                    .species
                    .iter()
                    .enumerate()
                    .map(|(k, s)| s.extinction_per_m(w) * c[k])
                    .sum();
                *o = atm.sun_irradiance[w] * (-tau).exp();
            }
        }
    }
}

/// The sky's multiple-scattering part: the gather of the order ≥ 2 source
/// along each node's view ray, plus, for rays that end on the ground, the
/// light the ground reflects (direct sun and sky), attenuated. Layout
/// `[μ_s][r][μ][cos φ][channel]`.
pub fn precompute_sky_multiple(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    field: &MsField,
    domain: &SkyDomain,
    sizes: &SkySizes,
    fold: &Fold,
) -> Vec<f32> {
    let nw = atm.wavelengths.len();
    let nc = fold.count();
    let per_slab = (sizes.view * sizes.azimuth) as usize * nc;
    // A view ray's nodes and view-side transmittance depend on (r, μ) only:
    // traced once per radius and view node, shared by every azimuth and
    // every sun.
    let ext = extinction(atm);
    let ext32: Vec<Vec<f32>> = (0..atm.species.len())
        .map(|k| (0..nw).map(|w| ext[w][k] as f32).collect())
        .collect();
    let traces: Vec<Vec<LineTrace>> = (0..sizes.radius)
        .into_par_iter()
        .map(|j| {
            let r = domain.radius(sizes, j);
            let rays = super::sky::slab_rays(domain, sizes, r);
            rays.iter()
                .step_by(sizes.azimuth.max(1) as usize)
                .map(|ray| {
                    let mu = ray.local.z;
                    let d = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                    LineTrace::along(
                        atm,
                        shadow,
                        &ext32,
                        r,
                        d,
                        ray.length_m,
                        ray.ground,
                        (sizes.steps, 0.0),
                    )
                })
                .collect()
        })
        .collect();
    let slabs: Vec<Vec<f32>> = (0..sizes.sun * sizes.radius)
        .into_par_iter()
        .map(|ij| {
            let (i, j) = (ij / sizes.radius, ij % sizes.radius);
            let r = domain.radius(sizes, j);
            let mu_s = domain.mu_s(sizes, i, r);
            // Field frame: the sun along +Z, the viewer in the x–z plane.
            let x = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s) * r;
            let up = x / r;
            let (e_sun, e_y) = crate::physics::geometry::sun_azimuth_frame(up);
            let mut slab = vec![0f32; per_slab];
            let mut g = vec![0.0; nw];
            let mut scratch = vec![0.0; nw];
            let ground = |p: DVec3, out: &mut [f64]| {
                let n = p.normalize();
                let mut sky = vec![0.0; nw];
                field.sky_irradiance_at(atm.planet_radius_m, n.z, &mut sky);
                let mut sun = vec![0.0; nw];
                if n.z > 0.0 {
                    sun_irradiance_at(atm, shadow, n * atm.planet_radius_m, DVec3::Z, &mut sun);
                }
                for w in 0..nw {
                    out[w] = lambert_radiance(atm.ground_albedo[w], sun[w] * n.z.max(0.0) + sky[w]);
                }
            };
            for ray in super::sky::slab_rays(domain, sizes, r) {
                let d = ray.local;
                let v = (e_sun * d.x + e_y * d.y + up * d.z).normalize();
                let src = |y: DVec3, out: &mut [f64]| field.add_source_function(y, v, out);
                let trace = &traces[j as usize][ray.index / sizes.azimuth.max(1) as usize];
                march_traced(
                    trace,
                    x,
                    v,
                    Source::Function,
                    &src,
                    &ground,
                    &mut scratch,
                    &mut g,
                );
                let at = ray.index * nc;
                Fold::apply(&fold.matrix, &g, &mut slab[at..at + nc]);
            }
            slab
        })
        .collect();
    slabs.concat()
}

/// Transmittance to the top along (r, μ) for rays that do not hit the
/// ground, weighted by the solar spectrum per channel:
/// T_c = Σ_w `fold[c][w]` E_w T_w / Σ_w `fold[c][w]` E_w. Layout `[r][μ][channel]`.
pub fn precompute_transmittance(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    n_radius: u32,
    n_mu: u32,
    fold: &Fold,
) -> Vec<f32> {
    let nw = atm.wavelengths.len();
    let nc = fold.count();
    let weights = fold.scaled(&atm.sun_irradiance);
    let norms: Vec<f64> = weights.iter().map(|row| row.iter().sum::<f64>()).collect();
    let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
    let mut data = vec![0f32; (n_radius * n_mu) as usize * nc];
    let mut t = vec![0.0; nw];
    for j in 0..n_radius {
        let r = mapping::radius_value(n_radius, rg, rt, j as f64);
        for m in 0..n_mu {
            let mu = mapping::transmittance_mu_value(n_mu, rg, rt, r, m as f64);
            let p = DVec3::new(0.0, 0.0, r);
            let d = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
            // The horizon node grazes the ground: nudge it up to stay lit.
            let d = if shadow.columns(p, d).is_none() {
                DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu + 1e-9).normalize()
            } else {
                d
            };
            sun_irradiance_at(atm, shadow, p, d, &mut t);
            for w in 0..nw {
                t[w] /= atm.sun_irradiance[w].max(1e-300);
            }
            let at = ((j * n_mu + m) as usize) * nc;
            for c in 0..nc {
                let v: f64 = weights[c].iter().zip(&t).map(|(a, b)| a * b).sum();
                data[at + c] = if norms[c] != 0.0 {
                    (v / norms[c]) as f32
                } else {
                    0.0
                };
            }
        }
    }
    data
}

/// Horizontal irradiance over (μ_s, r) on the field's grid: direct sun
/// (E μ_s T) and sky (from the voxels), folded. Layout `[μ_s][r][channel]`.
pub fn precompute_irradiance(
    atm: &Atmosphere,
    shadow: &ShadowTable,
    field: &MsField,
    fold: &Fold,
) -> (Vec<f32>, Vec<f32>) {
    let s = field.sizes;
    let nw = atm.wavelengths.len();
    let nc = fold.count();
    let mut direct = vec![0f32; (s.sun * s.radius) as usize * nc];
    let mut diffuse = vec![0f32; (s.sun * s.radius) as usize * nc];
    let mut e = vec![0.0; nw];
    for i in 0..s.sun {
        let mu_s = mapping::sun_value(
            s.sun,
            atm.planet_radius_m,
            atm.top_radius_m,
            MS_MU_S_MIN,
            i as f64,
        );
        for j in 0..s.radius {
            let r =
                mapping::radius_value(s.radius, atm.planet_radius_m, atm.top_radius_m, j as f64);
            let node = (i * s.radius + j) as usize;
            let p = DVec3::new(0.0, 0.0, r);
            let sun = DVec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt(), 0.0, mu_s);
            sun_irradiance_at(atm, shadow, p, sun, &mut e);
            e.iter_mut().for_each(|x| *x *= mu_s.max(0.0));
            Fold::apply(&fold.matrix, &e, &mut direct[node * nc..(node + 1) * nc]);
            Fold::apply(
                &fold.matrix,
                &field.sky_irradiance[node * nw..(node + 1) * nw],
                &mut diffuse[node * nc..(node + 1) * nc],
            );
        }
    }
    (direct, diffuse)
}

/// Directional transmittance voxels, layout `[direction][μ_s][r][channel]`,
/// and their directions, layout `[μ_s][direction][x, y, z, solid angle]`.
pub fn voxel_tables(atm: &Atmosphere, field: &MsField, fold: &Fold) -> (Vec<f32>, Vec<f32>) {
    let s = field.sizes;
    let nw = atm.wavelengths.len();
    let nc = fold.count();
    let m = field.directions[0].len();
    let mut g = vec![0f32; m * (s.sun * s.radius) as usize * nc];
    for l in 0..m {
        for node in 0..(s.sun * s.radius) as usize {
            let src = &field.g_total[(node * m + l) * nw..(node * m + l + 1) * nw];
            let at = (l * (s.sun * s.radius) as usize + node) * nc;
            Fold::apply(&fold.matrix, src, &mut g[at..at + nc]);
        }
    }
    let mut dirs = Vec::with_capacity(s.sun as usize * m * 4);
    for i in 0..s.sun as usize {
        for l in 0..m {
            let d = field.directions[i][l];
            dirs.extend_from_slice(&[
                d.x as f32,
                d.y as f32,
                d.z as f32,
                field.solid_angles[i][l] as f32,
            ]);
        }
    }
    (g, dirs)
}

/// Irradiance harmonics (degree 4 in the surface normal, three channels)
/// from the sky tables of an encoded file: at every (μ_s, r) node of the
/// sun and radius axes, the runtime's sky radiance (single scattering with
/// its aureole, multiple scattering, the lit ground below the horizon) is
/// projected on the real spherical harmonics with a quadrature split at
/// the horizon (Gauss–Legendre in μ on each side, uniform in azimuth), and
/// convolved with the clamped cosine. `None` if the bytes do not open (a
/// spectral bake: the runtime reads colour tables only).
/// Layout `[μ_s][r][k][channel]`, W m⁻² per channel.
pub fn irradiance_harmonics_from_tables(
    bytes: &[u8],
    sun_axis: skytables_formats::layout::Axis,
    radius_axis: skytables_formats::layout::Axis,
) -> Option<Vec<f32>> {
    use skytables_formats::sh;
    let words = crate::writers::skytab::aligned_words(bytes);
    let sky = skytables_runtime::Sky::from_bytes(crate::writers::skytab::aligned_bytes(
        &words,
        bytes.len(),
    ))
    .ok()?;
    let (planet, top) = (sky.planet_radius_m() as f64, sky.top_radius_m() as f64);
    let n_sh = super::ms::IRRADIANCE_SH_COUNT;
    let weights: Vec<f64> = (0..n_sh)
        .map(|k| sh::cosine_lobe_weight(sh::degree(k)))
        .collect();
    // Gauss–Legendre nodes on [−1, 1] (16), mapped to each side.
    let gl = gauss_legendre_16();
    let n_az = 64;
    let nodes: Vec<(u32, u32)> = (0..sun_axis.count)
        .flat_map(|i| (0..radius_axis.count).map(move |j| (i, j)))
        .collect();
    let per_node: Vec<Vec<f32>> = nodes
        .par_iter()
        .map(|&(i, j)| {
            let mu_s = mapping::sun_value(sun_axis.count, planet, top, sun_axis.lo, i as f64);
            let r = mapping::radius_value(radius_axis.count, planet, radius_axis.hi, j as f64);
            let p = glam::Vec3::new(0.0, 0.0, r as f32);
            let sun = glam::Vec3::new((1.0 - mu_s * mu_s).max(0.0).sqrt() as f32, 0.0, mu_s as f32);
            let mu_h = -((r - planet) * (r + planet)).max(0.0).sqrt() / r;
            let mut c = vec![[0f64; 3]; n_sh];
            for (lo, hi) in [(-1.0, mu_h), (mu_h, 1.0)] {
                let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                for &(x, w) in &gl {
                    let mu = mid + half * x;
                    let s = (1.0 - mu * mu).max(0.0).sqrt();
                    // The sky is symmetric about the sun's vertical plane
                    // (y → −y): azimuths φ and 2π − φ share one query.
                    for a in 0..n_az / 2 {
                        let phi = (a as f64 + 0.5) / n_az as f64 * std::f64::consts::TAU;
                        let dir = glam::DVec3::new(s * phi.cos(), s * phi.sin(), mu);
                        let l = sky.radiance(p, dir.as_vec3(), sun);
                        let y = sh::basis(dir.x as f32, dir.y as f32, dir.z as f32);
                        let y_mirror = sh::basis(dir.x as f32, -dir.y as f32, dir.z as f32);
                        let dw = w * half * std::f64::consts::TAU / n_az as f64;
                        for k in 0..n_sh {
                            let yk = (y[k] + y_mirror[k]) as f64 * dw;
                            for ch in 0..3 {
                                c[k][ch] += l[ch] as f64 * yk;
                            }
                        }
                    }
                }
            }
            c.iter()
                .enumerate()
                .flat_map(|(k, v)| v.map(|x| (weights[k] * x) as f32))
                .collect()
        })
        .collect();
    Some(per_node.concat())
}

/// 16-point Gauss–Legendre nodes and weights on [−1, 1].
fn gauss_legendre_16() -> Vec<(f64, f64)> {
    // Newton iteration on P_16 from the Chebyshev guesses.
    let n = 16;
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-15 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn gauss_legendre_16_is_exact_to_degree_31() {
        let gl = super::gauss_legendre_16();
        for degree in 0..=31 {
            let got: f64 = gl.iter().map(|(x, w)| w * x.powi(degree)).sum();
            let want = if degree % 2 == 1 {
                0.0
            } else {
                2.0 / (degree as f64 + 1.0)
            };
            assert!(
                (got - want).abs() < 1e-13,
                "degree {degree}: {got} vs {want}"
            );
        }
    }
}
