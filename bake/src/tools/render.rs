//! Pictures through the runtime crate (what a simulator gets): sky views
//! (fisheye, panorama, pinhole camera) with the sun disk, optionally a
//! synthetic terrain lit and fogged from the tables, tone-mapped to 8-bit
//! sRGB.
//!
//! **Frame.** The viewer stands at altitude `altitude_m` above the point of
//! the planet on the +z axis, so its local east-north-up frame is the
//! planet frame's x, y, z. Azimuths are measured from north (+y) toward
//! east (+x).
//!
//! **Tone mapping.** Linear sRGB radiance (W m⁻² sr⁻¹) times an exposure,
//! then Hable's filmic curve (Uncharted 2; A = 0.15, B = 0.50, C = 0.10,
//! D = 0.20, E = 0.02, F = 0.30, white point 11.2), then the sRGB transfer
//! function. Automatic exposure: 0.4 over the median pixel luminance
//! (the picture's middle brightness maps to about mid-grey).

use glam::Vec3;
use skytables_runtime::colour::xyz_to_linear_srgb;
use skytables_runtime::{FogView, Sky, SkyView, fog_view_len, sky_view_len};

/// How directions map to pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// The upper hemisphere, equidistant: zenith at the centre, the horizon
    /// on the inscribed circle, north up, east right (looking up).
    Fisheye,
    /// All directions, equirectangular: azimuth 0–360° across (north at the
    /// left edge), elevation +90° to −90° down.
    Panorama,
    /// A pinhole camera: horizontal field of view, yaw (azimuth of the
    /// view's centre), pitch (its elevation), all degrees.
    Camera {
        /// Horizontal field of view, degrees.
        fov_deg: f32,
        /// Azimuth of the optical axis, degrees from north toward east.
        yaw_deg: f32,
        /// Elevation of the optical axis, degrees.
        pitch_deg: f32,
    },
}

/// What to render.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scene {
    /// Viewer altitude above the ground (or above the terrain under it), m.
    pub altitude_m: f32,
    /// Sun elevation, degrees.
    pub sun_elevation_deg: f32,
    /// Sun azimuth, degrees from north toward east.
    pub sun_azimuth_deg: f32,
    /// Projection.
    pub projection: Projection,
    /// Image width and height, pixels.
    pub size: (usize, usize),
    /// Draw the synthetic terrain.
    pub terrain: bool,
}

/// Unit vector for an azimuth (from north toward east) and elevation, rad.
pub fn direction(azimuth: f32, elevation: f32) -> Vec3 {
    Vec3::new(
        azimuth.sin() * elevation.cos(),
        azimuth.cos() * elevation.cos(),
        elevation.sin(),
    )
}

/// The view direction of pixel (i, j), or None outside the projection.
pub fn pixel_direction(p: Projection, size: (usize, usize), i: usize, j: usize) -> Option<Vec3> {
    let (w, h) = (size.0 as f32, size.1 as f32);
    let (x, y) = (i as f32 + 0.5, j as f32 + 0.5);
    match p {
        Projection::Fisheye => {
            let r = w.min(h) * 0.5;
            let (dx, dy) = ((x - w * 0.5) / r, (h * 0.5 - y) / r);
            let rho = (dx * dx + dy * dy).sqrt();
            if rho > 1.0 {
                return None;
            }
            let zenith = rho * std::f32::consts::FRAC_PI_2;
            let az = dx.atan2(dy);
            Some(direction(az, std::f32::consts::FRAC_PI_2 - zenith))
        }
        Projection::Panorama => {
            let az = x / w * std::f32::consts::TAU;
            let el = std::f32::consts::FRAC_PI_2 - y / h * std::f32::consts::PI;
            Some(direction(az, el))
        }
        Projection::Camera {
            fov_deg,
            yaw_deg,
            pitch_deg,
        } => {
            let forward = direction(yaw_deg.to_radians(), pitch_deg.to_radians());
            let right = direction(yaw_deg.to_radians() + std::f32::consts::FRAC_PI_2, 0.0);
            let up = right.cross(forward);
            let half_w = (0.5 * fov_deg.to_radians()).tan();
            let half_h = half_w * h / w;
            let sx = (2.0 * x / w - 1.0) * half_w;
            let sy = (1.0 - 2.0 * y / h) * half_h;
            Some((forward + right * sx + up * sy).normalize())
        }
    }
}

/// Renders linear sRGB radiance per pixel (row-major, top row first).
pub fn render(sky: &Sky<'_>, scene: &Scene) -> Vec<Vec3> {
    let rg = sky.planet_radius_m();
    let ground_h = if scene.terrain {
        terrain::height(0.0, 0.0)
    } else {
        0.0
    };
    let camera = Vec3::new(0.0, 0.0, rg + ground_h + scene.altitude_m.max(0.0));
    let to_sun = direction(
        scene.sun_azimuth_deg.to_radians(),
        scene.sun_elevation_deg.to_radians(),
    );
    let srgb = |v: Vec3| Vec3::from_array(xyz_to_linear_srgb(v.to_array()));
    let (w, h) = scene.size;
    let mut out = vec![Vec3::ZERO; w * h];
    // One camera and sun per frame: the tables' camera stage once, as a
    // renderer would (the views answer exactly as the single calls).
    let mut sky_planes = vec![0f32; sky_view_len(sky)];
    let sky_view = SkyView::new(sky, camera, to_sun, &mut sky_planes);
    let mut fog_planes = vec![0f32; fog_view_len(sky)];
    let fog_view = FogView::new(sky, camera, to_sun, &mut fog_planes);
    for j in 0..h {
        for i in 0..w {
            let Some(dir) = pixel_direction(scene.projection, scene.size, i, j) else {
                continue;
            };
            let hit = if scene.terrain {
                terrain::march(rg, camera, dir, 150_000.0)
            } else {
                None
            };
            out[j * w + i] = match hit {
                None => srgb(sky_view.radiance_xyz(dir) + sky.sun_disk_xyz(camera, dir, to_sun)),
                Some(hit) => terrain::shade(sky, &fog_view, hit, to_sun),
            };
        }
    }
    out
}

/// Automatic exposure (see the module docs): 0.4 over the median
/// luminance (Y of linear sRGB) of the picture's lit pixels, those
/// brighter than 10⁻⁴ of its 99th-percentile pixel ("black" below: space,
/// the night side), so every view from the ground to space and day to
/// night is metered on what it shows. The percentile, not the brightest
/// pixel, sets the black level: the sun disk is about 10⁶ times the sky,
/// and a few pixels on it would otherwise leave only themselves lit and
/// meter the picture black (issue 18). Non-finite pixels are ignored.
pub fn auto_exposure(hdr: &[Vec3]) -> f32 {
    let lum = |c: &Vec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
    let mut y: Vec<f32> = hdr
        .iter()
        .map(lum)
        .filter(|v| v.is_finite() && *v > 0.0)
        .collect();
    if y.is_empty() {
        return 1.0;
    }
    let at = (y.len() - 1) * 99 / 100;
    let (_, &mut p99, _) = y.select_nth_unstable_by(at, f32::total_cmp);
    y.retain(|&v| v > 1e-4 * p99);
    let mid = y.len() / 2;
    let (_, m, _) = y.select_nth_unstable_by(mid, f32::total_cmp);
    0.4 / m.max(1e-6)
}

/// Hable's filmic curve and the sRGB transfer, to 8-bit RGB.
pub fn tone_map(hdr: &[Vec3], exposure: f32) -> Vec<u8> {
    hdr.iter()
        .flat_map(|rgb| tone_map_pixel(rgb.to_array(), exposure).map(|s| (s * 255.0 + 0.5) as u8))
        .collect()
}

/// One linear sRGB pixel through exposure, Hable's filmic curve (white at
/// 11.2) and the sRGB transfer: display values in [0, 1], unquantised.
pub fn tone_map_pixel(rgb: [f32; 3], exposure: f32) -> [f32; 3] {
    let curve = |x: f32| {
        let (a, b, c, d, e, f) = (0.15, 0.50, 0.10, 0.20, 0.02, 0.30);
        ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f
    };
    let white = curve(11.2);
    rgb.map(|v| {
        let x = (curve((v * exposure).max(0.0)) / white).clamp(0.0, 1.0);
        let s = if x <= 0.003_130_8 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        s.clamp(0.0, 1.0)
    })
}

/// A synthetic terrain: ridged value noise, deterministic.
pub mod terrain {
    use glam::Vec3;
    use skytables_runtime::colour::xyz_to_linear_srgb;
    use skytables_runtime::{FogView, Sky};

    fn lattice(ix: i64, iy: i64) -> f32 {
        let mut h = (ix as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15)
            ^ (iy as u64).wrapping_mul(0xc2b2_ae3d_27d4_eb4f);
        h ^= h >> 31;
        h = h.wrapping_mul(0xbf58_476d_1ce4_e5b9);
        h ^= h >> 29;
        (h >> 40) as f32 / (1u64 << 24) as f32
    }

    fn value_noise(x: f32, y: f32) -> f32 {
        let (xf, yf) = (x.floor(), y.floor());
        let (fx, fy) = (x - xf, y - yf);
        let (sx, sy) = (fx * fx * (3.0 - 2.0 * fx), fy * fy * (3.0 - 2.0 * fy));
        let (ix, iy) = (xf as i64, yf as i64);
        let a = lattice(ix, iy) + sx * (lattice(ix + 1, iy) - lattice(ix, iy));
        let b = lattice(ix, iy + 1) + sx * (lattice(ix + 1, iy + 1) - lattice(ix, iy + 1));
        a + sy * (b - a)
    }

    /// Terrain height (m) at horizontal (x, y) in metres: mountains up to
    /// about 2 500 m, valleys at 0.
    pub fn height(x: f32, y: f32) -> f32 {
        let mut h = 0.0;
        let mut amp = 1.0;
        let mut freq = 1.0 / 9000.0;
        for _ in 0..7 {
            let n = 1.0 - (2.0 * value_noise(x * freq, y * freq) - 1.0).abs();
            h += amp * n * n;
            amp *= 0.5;
            freq *= 2.03;
        }
        (h - 0.55).max(0.0) * 2200.0
    }

    fn normal(x: f32, y: f32) -> Vec3 {
        let e = 15.0;
        let dx = height(x + e, y) - height(x - e, y);
        let dy = height(x, y + e) - height(x, y - e);
        Vec3::new(-dx, -dy, 2.0 * e).normalize()
    }

    /// Marches from `origin` along `dir` until below the terrain: the hit's
    /// (x, y, altitude), or None.
    pub fn march(rg: f32, origin: Vec3, dir: Vec3, max_t: f32) -> Option<Vec3> {
        let alt = |q: Vec3| q.length() - rg;
        let ground = |q: Vec3| {
            let s = rg / q.length();
            height(q.x * s, q.y * s)
        };
        let (mut t, mut prev) = (1.0f32, 0.0f32);
        while t < max_t {
            let q = origin + dir * t;
            let above = alt(q) - ground(q);
            if above < 0.0 {
                let (mut a, mut b) = (prev, t);
                for _ in 0..12 {
                    let m = 0.5 * (a + b);
                    let qm = origin + dir * m;
                    if alt(qm) - ground(qm) < 0.0 {
                        b = m;
                    } else {
                        a = m;
                    }
                }
                let q = origin + dir * b;
                let s = rg / q.length();
                return Some(Vec3::new(q.x * s, q.y * s, alt(q)));
            }
            prev = t;
            t += (0.4 * above).max(5.0).max(t * 0.002);
            if alt(q) > 6000.0 && dir.z > 0.0 {
                return None;
            }
        }
        None
    }

    fn shadowed(rg: f32, p: Vec3, to_sun: Vec3) -> bool {
        let mut t = 20.0;
        while t < 40_000.0 {
            let q = p + to_sun * t;
            let s = rg / q.length();
            if q.length() - rg < height(q.x * s, q.y * s) {
                return true;
            }
            if q.length() - rg > 3000.0 {
                return false;
            }
            t *= 1.15;
        }
        false
    }

    /// Radiance (linear sRGB) reaching the camera of `fog` (the frame's
    /// [`FogView`]) from the terrain point
    /// `hit`: its Lambertian reflection (grass, rock or snow albedo, sRGB)
    /// of the sun (with terrain shadows) and of the sky on its tilted
    /// surface, attenuated and fogged from the tables.
    pub fn shade(sky: &Sky<'_>, fog: &FogView<'_, '_>, hit: Vec3, to_sun: Vec3) -> Vec3 {
        let rg = sky.planet_radius_m();
        let p = Vec3::new(hit.x, hit.y, rg).normalize() * (rg + hit.z);
        let n_local = normal(hit.x, hit.y);
        let up = p.normalize();
        let east = Vec3::Z.cross(up).normalize_or(Vec3::X);
        let north = up.cross(east);
        let n = (east * n_local.x + north * n_local.y + up * n_local.z).normalize();
        let albedo = if hit.z > 1900.0 && n_local.z > 0.7 {
            Vec3::new(0.80, 0.80, 0.85)
        } else if n_local.z < 0.75 {
            Vec3::new(0.20, 0.18, 0.16)
        } else {
            Vec3::new(0.10, 0.14, 0.06)
        };
        let srgb = |v: Vec3| Vec3::from_array(xyz_to_linear_srgb(v.to_array()));
        let (e_sky, e_sun) = sky.irradiance(p, n, to_sun);
        let lit = !shadowed(rg, p + n * 2.0, to_sun);
        let e = e_sky + if lit { e_sun } else { Vec3::ZERO };
        let (inscatter, transmittance) = fog.fog_xyz(p);
        srgb(e) * albedo / std::f32::consts::PI * transmittance + srgb(inscatter)
    }
}

/// The reference solver's picture of a sky-only scene (no terrain, no sun
/// disk; Monte Carlo, `samples` paths per wavelength per pixel, seeded):
/// linear sRGB per pixel, black outside the projection.
pub fn reference_picture(
    atm: &crate::Atmosphere,
    scene: &Scene,
    samples: u64,
    seed: u64,
) -> Vec<Vec3> {
    use rayon::prelude::*;
    let fold = crate::physics::spectrum::ColourFold::new(&atm.wavelengths);
    let rg = atm.planet_radius_m;
    let viewer = glam::DVec3::new(0.0, 0.0, rg + scene.altitude_m.max(0.0) as f64);
    let to_sun = direction(
        scene.sun_azimuth_deg.to_radians(),
        scene.sun_elevation_deg.to_radians(),
    )
    .as_dvec3()
    .normalize();
    let (w, h) = scene.size;
    (0..w * h)
        .into_par_iter()
        .map(|k| {
            let Some(dir) = pixel_direction(scene.projection, scene.size, k % w, k / w) else {
                return Vec3::ZERO;
            };
            let settings = crate::solvers::mc::McSettings {
                paths_per_wavelength: samples,
                seed: seed ^ (k as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15),
                ..Default::default()
            };
            let e = crate::solvers::mc::reference_radiance(
                atm,
                viewer,
                dir.as_dvec3().normalize(),
                to_sun,
                settings,
            );
            let xyz = fold.xyz(&e.mean).map(|v| v as f32);
            Vec3::from_array(xyz_to_linear_srgb(xyz))
        })
        .collect()
}

/// The tables' picture of the same scene without the sun disk (what the
/// reference computes), linear sRGB.
pub fn tables_picture(sky: &Sky<'_>, scene: &Scene) -> Vec<Vec3> {
    let rg = sky.planet_radius_m();
    let camera = Vec3::new(0.0, 0.0, rg + scene.altitude_m.max(0.0));
    let to_sun = direction(
        scene.sun_azimuth_deg.to_radians(),
        scene.sun_elevation_deg.to_radians(),
    );
    let (w, h) = scene.size;
    (0..w * h)
        .map(
            |k| match pixel_direction(scene.projection, scene.size, k % w, k / w) {
                None => Vec3::ZERO,
                Some(dir) => Vec3::from_array(xyz_to_linear_srgb(
                    sky.radiance_xyz(camera, dir, to_sun).to_array(),
                )),
            },
        )
        .collect()
}

/// False colour of the relative luminance error (tables − reference) /
/// reference: blue at −`range`, white at 0, red at +`range` (clamped),
/// grey outside the projection; a legend strip of 6 rows at the bottom
/// runs from −range (left) to +range (right). Returns 8-bit RGB with
/// `height + 6` rows, and the median and 99th-percentile absolute error.
pub fn error_picture(
    tables: &[Vec3],
    reference: &[Vec3],
    size: (usize, usize),
    range: f32,
) -> (Vec<u8>, f32, f32) {
    let lum = |c: &Vec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
    let colour = |e: f32| -> [u8; 3] {
        let t = (e / range).clamp(-1.0, 1.0);
        let (r, g, b) = if t < 0.0 {
            (1.0 + t, 1.0 + t, 1.0)
        } else {
            (1.0, 1.0 - t, 1.0 - t)
        };
        [(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8]
    };
    let (w, h) = size;
    let mut out = Vec::with_capacity(w * (h + 6) * 3);
    let mut errs = Vec::new();
    for k in 0..w * h {
        let (t, r) = (lum(&tables[k]), lum(&reference[k]));
        if r > 0.0 && t.is_finite() {
            let e = (t - r) / r;
            errs.push(e.abs());
            out.extend_from_slice(&colour(e));
        } else {
            out.extend_from_slice(&[128, 128, 128]);
        }
    }
    for _ in 0..6 {
        for i in 0..w {
            out.extend_from_slice(&colour(range * (2.0 * (i as f32 + 0.5) / w as f32 - 1.0)));
        }
    }
    errs.sort_by(f32::total_cmp);
    let pick = |q: f32| {
        errs.get(((errs.len() as f32 - 1.0) * q) as usize)
            .copied()
            .unwrap_or(f32::NAN)
    };
    (out, pick(0.5), pick(0.99))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sky of luminance 1–2 (median 1.5 by construction) with a few sun
    /// pixels a million times brighter, and a night-side half at 10⁻⁹.
    fn sky_with(sun_pixels: usize, black_pixels: usize) -> Vec<Vec3> {
        let sky = (0..1000).map(|i| Vec3::splat(1.0 + i as f32 / 999.0));
        let sun = std::iter::repeat_n(Vec3::splat(1e6), sun_pixels);
        let black = std::iter::repeat_n(Vec3::splat(1e-9), black_pixels);
        sky.chain(sun).chain(black).collect()
    }

    #[test]
    fn the_sun_disk_does_not_move_the_exposure() {
        let alone = auto_exposure(&sky_with(0, 0));
        assert!((alone * 1.5 / 0.4 - 1.0).abs() < 1e-3, "{alone}");
        // Up to 1 % of the pixels on the sun: the median moves by at most
        // that share of the sky's spread.
        for sun in [1, 3, 10] {
            let e = auto_exposure(&sky_with(sun, 0));
            assert!(
                (e / alone - 1.0).abs() < 0.01,
                "{sun} sun pixels: {e} vs {alone}"
            );
        }
    }

    #[test]
    fn black_pixels_are_left_out_and_a_black_picture_keeps_unit_exposure() {
        let alone = auto_exposure(&sky_with(0, 0));
        let e = auto_exposure(&sky_with(3, 900));
        assert!((e / alone - 1.0).abs() < 0.01, "{e} vs {alone}");
        assert_eq!(auto_exposure(&[Vec3::ZERO; 16]), 1.0);
        assert_eq!(auto_exposure(&[Vec3::splat(f32::NAN); 4]), 1.0);
    }
}
