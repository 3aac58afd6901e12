//! Renders a synthetic terrain seen from 1 000 m and 4 000 m with the sun at
//! 50° and 2° elevation (the scenes of the paper's Fig. 5), lit and fogged
//! entirely from the baked tables: sky radiance and the sun disk for sky
//! pixels; for terrain, the sun's irradiance (transmittance to the sun,
//! with terrain shadows), the skylight on the tilted surface (irradiance
//! harmonics), and the aerial perspective between camera and terrain.
//!
//! ```sh
//! cargo run --release --bin sky-bake -- --out tables/
//! cargo run --release -p skytables-runtime --example terrain -- tables/earth.skytab out/
//! ```
//! writes `out/terrain-<altitude>m-sun<elevation>.png` (960 × 540).

use glam::Vec3;
use skytables_runtime::{MappedSky, Sky};
use std::path::PathBuf;

const WIDTH: usize = 960;
const HEIGHT: usize = 540;

/// Value noise on a lattice with a fixed hash (deterministic), in [0, 1].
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

/// Terrain height (m) at horizontal position (x, y) in metres: ridged
/// fractal noise, mountains up to about 2 500 m, valleys near sea level.
fn height(x: f32, y: f32) -> f32 {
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

/// The planet-centred point at altitude `h` above local horizontal (x, y):
/// the planet frame has the camera's ground point at the north pole.
fn planet_point(rg: f32, x: f32, y: f32, h: f32) -> Vec3 {
    Vec3::new(x, y, rg).normalize() * (rg + h)
}

/// Marches the ray from `origin` along `dir` until it passes below the
/// terrain; returns the hit's (x, y, altitude) or None (sky).
fn march(rg: f32, origin: Vec3, dir: Vec3, max_t: f32) -> Option<Vec3> {
    let alt = |q: Vec3| q.length() - rg;
    let ground = |q: Vec3| {
        let s = rg / q.length();
        height(q.x * s, q.y * s)
    };
    let mut t = 1.0;
    let mut prev = 0.0;
    while t < max_t {
        let q = origin + dir * t;
        let above = alt(q) - ground(q);
        if above < 0.0 {
            // Refine between prev and t.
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
        // Step with the height above terrain, at least 5 m, growing far away.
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

/// Filmic tone curve (Hable's), then the sRGB transfer, to 8 bits.
fn to_srgb8(rgb: Vec3, exposure: f32) -> [u8; 3] {
    let curve = |x: f32| {
        let (a, b, c, d, e, f) = (0.15, 0.50, 0.10, 0.20, 0.02, 0.30);
        ((x * (a * x + c * b) + d * e) / (x * (a * x + b) + d * f)) - e / f
    };
    let white = curve(11.2);
    rgb.to_array().map(|v| {
        let x = curve((v * exposure).max(0.0)) / white;
        let s = if x <= 0.003_130_8 {
            12.92 * x
        } else {
            1.055 * x.powf(1.0 / 2.4) - 0.055
        };
        (s.clamp(0.0, 1.0) * 255.0 + 0.5) as u8
    })
}

fn render(sky: &Sky<'_>, altitude_m: f32, sun_elevation_deg: f32) -> Vec<u8> {
    let rg = sky.planet_radius_m();
    let camera = Vec3::new(0.0, 0.0, rg + altitude_m + height(0.0, 0.0));
    let (e, az) = (sun_elevation_deg.to_radians(), 35f32.to_radians());
    let to_sun = Vec3::new(e.cos() * az.sin(), e.cos() * az.cos(), e.sin());
    // Looking north (+y), slightly down.
    let pitch = -(4.0f32 + altitude_m / 1000.0).to_radians();
    let forward = Vec3::new(0.0, pitch.cos(), pitch.sin());
    let right = Vec3::X;
    let up = right.cross(forward);
    let half_w = 35f32.to_radians().tan();
    let half_h = half_w * HEIGHT as f32 / WIDTH as f32;
    let albedo_grass = Vec3::new(0.10, 0.14, 0.06);
    let albedo_rock = Vec3::new(0.20, 0.18, 0.16);
    let albedo_snow = Vec3::new(0.8, 0.8, 0.85);
    let mut hdr = vec![Vec3::ZERO; WIDTH * HEIGHT];
    for j in 0..HEIGHT {
        for i in 0..WIDTH {
            let sx = (2.0 * (i as f32 + 0.5) / WIDTH as f32 - 1.0) * half_w;
            let sy = (1.0 - 2.0 * (j as f32 + 0.5) / HEIGHT as f32) * half_h;
            let dir = (forward + right * sx + up * sy).normalize();
            let px = match march(rg, camera, dir, 150_000.0) {
                None => {
                    sky.radiance_srgb(camera, dir, to_sun) + {
                        let d = sky.sun_disk_xyz(camera, dir, to_sun);
                        Vec3::from_array(skytables_runtime::colour::xyz_to_linear_srgb(
                            d.to_array(),
                        ))
                    }
                }
                Some(hit) => {
                    let p = planet_point(rg, hit.x, hit.y, hit.z);
                    // The local normal in the planet frame (the tangent
                    // plane at the hit is close to the camera's).
                    let n_local = normal(hit.x, hit.y);
                    let up_p = p.normalize();
                    let east = Vec3::Z.cross(up_p).normalize_or(Vec3::X);
                    let north = up_p.cross(east);
                    let n = (east * n_local.x + north * n_local.y + up_p * n_local.z).normalize();
                    let slope = n_local.z;
                    let albedo = if hit.z > 1900.0 && slope > 0.7 {
                        albedo_snow
                    } else if slope < 0.75 {
                        albedo_rock
                    } else {
                        albedo_grass
                    };
                    let lit = !shadowed(rg, p + n * 2.0, to_sun);
                    let (e_sky, e_sun) = sky.irradiance(p, n, to_sun);
                    let e = e_sky + if lit { e_sun } else { Vec3::ZERO };
                    let e_rgb = Vec3::from_array(skytables_runtime::colour::xyz_to_linear_srgb(
                        e.to_array(),
                    ));
                    let radiance = albedo * e_rgb / std::f32::consts::PI;
                    let (inscatter, transmittance) = sky.fog_xyz(camera, p, to_sun);
                    let ins = Vec3::from_array(skytables_runtime::colour::xyz_to_linear_srgb(
                        inscatter.to_array(),
                    ));
                    radiance * transmittance + ins
                }
            };
            hdr[j * WIDTH + i] = px;
        }
    }
    // Exposure from the sky's luminance toward the horizon (a camera's
    // metering), so the 2° scene is not rendered as bright as noon.
    let meter = sky
        .luminance(camera, Vec3::new(0.0, 0.99, 0.14).normalize(), to_sun)
        .max(1.0);
    let exposure = 0.18 * 683.0 / meter * 3.0;
    hdr.iter().flat_map(|c| to_srgb8(*c, exposure)).collect()
}

fn main() {
    let mut args = std::env::args().skip(1);
    let tables = args.next().unwrap_or_else(|| "tables/earth.skytab".into());
    let out = PathBuf::from(args.next().unwrap_or_else(|| "out".into()));
    let mapped = match MappedSky::open(&tables) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("{tables}: {e}");
            std::process::exit(1);
        }
    };
    std::fs::create_dir_all(&out).expect("create the output directory");
    let sky = mapped.sky();
    for altitude in [1000.0f32, 4000.0] {
        for elevation in [50.0f32, 2.0] {
            let t = std::time::Instant::now();
            let pixels = render(&sky, altitude, elevation);
            let path = out.join(format!(
                "terrain-{}m-sun{}.png",
                altitude as u32, elevation as u32
            ));
            image::save_buffer(
                &path,
                &pixels,
                WIDTH as u32,
                HEIGHT as u32,
                image::ExtendedColorType::Rgb8,
            )
            .expect("write the PNG");
            println!("{} ({:.1} s)", path.display(), t.elapsed().as_secs_f64());
        }
    }
}
