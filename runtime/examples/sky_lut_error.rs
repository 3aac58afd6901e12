//! How far a [`SkyLut`] answer is from the single call's, on a table file:
//! `cargo run --release -p skytables-runtime --features std --example sky_lut_error -- FILE`.
//! Viewers from 2 m to 99 km, suns from 60° to −8° elevation; per viewer
//! and sun 20 000 seeded directions over the sphere, 4 000 within 2° of
//! the horizon and 4 000 within 5° of the sun. Prints the median, 99th
//! percentile and largest relative difference of Y (luminance), and of
//! the largest XYZ channel, over pixels whose single-call Y is above
//! 10⁻⁶ of the frame's brightest.

use glam::Vec3;
use skytables_runtime::{MappedSky, SkyLut, sky_lut_len};

fn main() {
    let path = std::env::args().nth(1).expect("usage: sky_lut_error FILE");
    let mapped = MappedSky::open(&path).expect("open the file");
    let sky = mapped.sky();
    let rg = sky.planet_radius_m();
    let mut state = 0x1234_5678_9abc_def1u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32
    };
    let mut buffer = vec![0f32; sky_lut_len(&sky)];
    println!(
        "SkyLut buffer: {} floats ({} of them the SkyView's planes)",
        buffer.len(),
        skytables_runtime::sky_view_len(&sky)
    );
    let (mut y_err, mut c_err) = (Vec::new(), Vec::new());
    let mut worst = (0f32, String::new());
    for h in [2.0f32, 1000.0, 4000.0, 15_000.0, 50_000.0, 99_000.0] {
        for elevation in [60f32, 30.0, 10.0, 2.0, -3.0, -8.0] {
            let p = Vec3::new(0.0, 0.0, rg + h);
            let e = elevation.to_radians();
            let sun = Vec3::new(0.0, e.cos(), e.sin());
            let lut = SkyLut::new(&sky, p, sun, &mut buffer);
            let mut views = Vec::new();
            let direction = |z: f32, u: f32| {
                let phi = std::f32::consts::TAU * u;
                let s = (1.0 - z * z).max(0.0).sqrt();
                Vec3::new(s * phi.cos(), s * phi.sin(), z)
            };
            for _ in 0..20_000 {
                let z = 2.0 * next() - 1.0;
                views.push(direction(z, next()));
            }
            let horizon = -(1.0 - (rg / (rg + h)).powi(2)).sqrt();
            for _ in 0..4000 {
                let z = horizon + (next() * 4.0 - 2.0).to_radians().sin();
                views.push(direction(z.clamp(-1.0, 1.0), next()));
            }
            let (a, b) = (sun.any_orthonormal_pair().0, sun.any_orthonormal_pair().1);
            for _ in 0..4000 {
                let t = (5.0 * next()).to_radians();
                let phi = std::f32::consts::TAU * next();
                views.push(sun * t.cos() + (a * phi.cos() + b * phi.sin()) * t.sin());
            }
            let mut got = vec![Vec3::ZERO; views.len()];
            lut.radiance_xyz_batch(&views, &mut got);
            let want: Vec<Vec3> = views.iter().map(|v| sky.radiance_xyz(p, *v, sun)).collect();
            let peak = want.iter().map(|w| w.y).fold(0.0, f32::max);
            let mut local: [Vec<f32>; 3] = Default::default();
            for ((v, g), w) in views.iter().zip(&got).zip(&want) {
                if !(w.y > 1e-6 * peak) {
                    continue;
                }
                let ey = (g.y - w.y).abs() / w.y;
                let ec = ((*g - *w).abs() / w.max(Vec3::splat(1e-6 * peak))).max_element();
                y_err.push(ey);
                let region = if (v.z - horizon).abs() < 0.035 {
                    1
                } else if v.dot(sun) > 0.996 {
                    2
                } else {
                    0
                };
                local[region].push(ey);
                c_err.push(ec);
                if ey > worst.0 {
                    worst = (
                        ey,
                        format!("h {h} m, sun {elevation}°, view {v}, got {g}, single {w}"),
                    );
                }
            }
            let mut line = format!("h {h:>6} sun {elevation:>4}:");
            for (name, e) in ["other", "horizon", "sun"].iter().zip(local.iter_mut()) {
                e.sort_by(f32::total_cmp);
                if e.is_empty() {
                    continue;
                }
                let q = |f: f64| e[((e.len() - 1) as f64 * f) as usize] * 100.0;
                line += &format!(
                    "  {name} med {:.3} p99 {:.3} max {:.2}",
                    q(0.5),
                    q(0.99),
                    q(1.0)
                );
            }
            if std::env::var_os("LUT_DETAIL").is_some() {
                println!("{line}");
            }
        }
    }
    for (name, e) in [("Y", &mut y_err), ("max channel", &mut c_err)] {
        e.sort_by(f32::total_cmp);
        let q = |f: f64| e[((e.len() - 1) as f64 * f) as usize] * 100.0;
        println!(
            "{name}: {} pixels, median {:.4} %, p99 {:.4} %, p99.9 {:.4} %, max {:.4} %",
            e.len(),
            q(0.5),
            q(0.99),
            q(0.999),
            q(1.0)
        );
    }
    println!("worst Y: {:.3} % at {}", worst.0 * 100.0, worst.1);
}
