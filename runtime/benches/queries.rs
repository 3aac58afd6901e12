//! Query speed on the default bake, beside the analytic sky a user would
//! otherwise use: Hosek–Wilkie (`hw-skymodel`, RGB). The paper's direct
//! computation and the reference solver's single scattering are timed by
//! the bake's own bench (`cargo bench -p skytables-bake --bench direct`),
//! since the runtime does not depend on the bake.
//!
//! `cargo bench -p skytables-runtime --features std --bench queries`,
//! then `python3 runtime/benches/summary.py` for the medians and ratios
//! (docs/performance.md). The tables: `$SKYTABLES_BENCH_FILE`, else
//! `tables/earth.skytab` (the README's quick start writes it:
//! `cargo run --release --bin sky-bake -- --out tables`).
//!
//! Views: a 1920×1080 pinhole camera (90° horizontal field of view, 10° up)
//! on the ground, in scan-line order (coherent), and the same count of
//! seeded random directions, positions (0–15 km) and suns (random
//! access). Throughput is per query.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use skytables_runtime::{MappedSky, Sky};
use std::hint::black_box;
use std::path::PathBuf;

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;

fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The default tables, memory-mapped (the runtime's `std` feature).
fn default_tables() -> MappedSky {
    let ws = workspace();
    let candidates = [
        std::env::var_os("SKYTABLES_BENCH_FILE").map(PathBuf::from),
        Some(ws.join("tables").join("earth.skytab")),
    ];
    for path in candidates.iter().flatten() {
        if let Ok(mapped) = MappedSky::open(path) {
            eprintln!("bench tables: {}", path.display());
            return mapped;
        }
    }
    panic!(
        "no tables to time: bake the default ones first \
         (cargo run --release --bin sky-bake -- --out tables) \
         or set SKYTABLES_BENCH_FILE to a .skytab file"
    );
}

/// xorshift64*, seeded: uniform in [0, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn direction(&mut self) -> Vec3 {
        let z = 2.0 * self.next() - 1.0;
        let phi = std::f32::consts::TAU * self.next();
        let s = (1.0 - z * z).max(0.0).sqrt();
        Vec3::new(s * phi.cos(), s * phi.sin(), z)
    }
}

/// Scan-line view directions of a 1920×1080 camera looking north, 10° up,
/// 90° horizontal field of view (east-north-up frame = planet frame at the
/// north pole position used here).
fn scanline_views() -> Vec<Vec3> {
    let forward = Vec3::new(0.0, 10f32.to_radians().cos(), 10f32.to_radians().sin());
    let right = Vec3::X;
    let up = right.cross(forward) * -1.0;
    let up = if up.z < 0.0 { -up } else { up };
    let half_w = (45f32).to_radians().tan();
    let half_h = half_w * HEIGHT as f32 / WIDTH as f32;
    let mut v = Vec::with_capacity(WIDTH * HEIGHT);
    for y in 0..HEIGHT {
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / HEIGHT as f32) * half_h;
        for x in 0..WIDTH {
            let sx = (2.0 * (x as f32 + 0.5) / WIDTH as f32 - 1.0) * half_w;
            v.push((forward + right * sx + up * sy).normalize());
        }
    }
    v
}

struct Random {
    positions: Vec<Vec3>,
    views: Vec<Vec3>,
    suns: Vec<Vec3>,
}

fn random_queries(planet: f32, n: usize) -> Random {
    let mut rng = Rng(0x5eed_1234_abcd_ef01);
    let mut r = Random {
        positions: Vec::with_capacity(n),
        views: Vec::with_capacity(n),
        suns: Vec::with_capacity(n),
    };
    for _ in 0..n {
        let h = 15_000.0 * rng.next();
        r.positions.push(rng.direction() * (planet + h));
        r.views.push(rng.direction());
        r.suns.push(rng.direction());
    }
    r
}

fn bench(c: &mut Criterion) {
    let mapped = default_tables();
    let sky = mapped.sky();
    let bytes = mapped.bytes();
    let planet = sky.planet_radius_m();
    let ground = Vec3::new(0.0, 0.0, planet + 2.0);
    let sun = Vec3::new(0.0, 40f32.to_radians().sin(), 40f32.to_radians().cos()).normalize();
    let views = scanline_views();
    let random = random_queries(planet, views.len());
    let n = views.len() as u64;

    let mut g = c.benchmark_group("open");
    g.bench_function("from_bytes_default_file", |b| {
        b.iter(|| black_box(Sky::from_bytes(black_box(bytes)).is_ok()))
    });
    g.finish();

    let mut g = c.benchmark_group("sky");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n));
    g.bench_function("radiance_scanline", |b| {
        b.iter(|| {
            for v in &views {
                black_box(sky.radiance_xyz(ground, *v, sun));
            }
        })
    });
    g.bench_function("radiance_random", |b| {
        b.iter(|| {
            for i in 0..random.views.len() {
                black_box(sky.radiance_xyz(random.positions[i], random.views[i], random.suns[i]));
            }
        })
    });
    let mut out = vec![Vec3::ZERO; WIDTH];
    g.bench_function("radiance_batch_scanline", |b| {
        b.iter(|| {
            for row in views.chunks(WIDTH) {
                sky.radiance_xyz_batch(ground, row, sun, &mut out);
                black_box(&out);
            }
        })
    });
    let mut planes = vec![0f32; skytables_runtime::sky_view_len(&sky)];
    let frame = skytables_runtime::SkyView::new(&sky, ground, sun, &mut planes);
    g.bench_function("sky_view_scanline", |b| {
        b.iter(|| {
            for row in views.chunks(WIDTH) {
                frame.radiance_xyz_batch(row, &mut out);
                black_box(&out);
            }
        })
    });
    let mut lut_buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let lut = skytables_runtime::SkyLut::new(&sky, ground, sun, &mut lut_buffer);
    g.bench_function("sky_lut_scanline", |b| {
        b.iter(|| {
            for row in views.chunks(WIDTH) {
                lut.radiance_xyz_batch(row, &mut out);
                black_box(&out);
            }
        })
    });
    // Hosek–Wilkie, RGB: three channel calls per query, the state built
    // once per sun (its per-sun cost is measured separately below).
    let hw = hw_skymodel::rgb::SkyState::new(&hw_skymodel::rgb::SkyParams {
        elevation: 50f32.to_radians(),
        turbidity: 3.0,
        albedo: [0.1; 3],
    })
    .unwrap();
    let sun_hw = sun;
    g.bench_function("hosek_wilkie_rgb_scanline", |b| {
        b.iter(|| {
            for v in &views {
                // Below the horizon the model is undefined: clamp like a
                // renderer would.
                let theta = v.z.clamp(0.0, 1.0).acos();
                let gamma = v.dot(sun_hw).clamp(-1.0, 1.0).acos();
                black_box([
                    hw.radiance(theta, gamma, hw_skymodel::rgb::Channel::R),
                    hw.radiance(theta, gamma, hw_skymodel::rgb::Channel::G),
                    hw.radiance(theta, gamma, hw_skymodel::rgb::Channel::B),
                ]);
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("sky_view");
    g.bench_function("prepare_per_frame", |b| {
        let mut planes = vec![0f32; skytables_runtime::sky_view_len(&sky)];
        b.iter(|| {
            let v = skytables_runtime::SkyView::new(&sky, black_box(ground), sun, &mut planes);
            black_box(v.radiance_xyz(Vec3::Z));
        })
    });
    g.bench_function("sky_lut_prepare_per_frame", |b| {
        let mut buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
        b.iter(|| {
            let v = skytables_runtime::SkyLut::new(&sky, black_box(ground), sun, &mut buffer);
            black_box(v.radiance_xyz(Vec3::Z));
        })
    });
    g.finish();

    let mut g = c.benchmark_group("hosek_wilkie");
    g.bench_function("state_per_sun", |b| {
        b.iter(|| {
            black_box(
                hw_skymodel::rgb::SkyState::new(&hw_skymodel::rgb::SkyParams {
                    elevation: black_box(0.7),
                    turbidity: 3.0,
                    albedo: [0.1; 3],
                })
                .is_ok(),
            )
        })
    });
    g.finish();

    // Fog: terrain points of the scan-line views that look down, 1 km up.
    let camera = Vec3::new(0.0, 0.0, planet + 1000.0);
    let targets: Vec<Vec3> = views
        .iter()
        .map(|v| {
            let d = Vec3::new(v.x, v.y, v.z - 0.35).normalize();
            camera + d * (1000.0 / (-d.z).max(0.01)).min(100_000.0)
        })
        .collect();
    let mut g = c.benchmark_group("fog");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n));
    g.bench_function("fog_scanline", |b| {
        b.iter(|| {
            for t in &targets {
                black_box(sky.fog(camera, *t, sun));
            }
        })
    });
    g.bench_function("fog_random", |b| {
        b.iter(|| {
            for i in 0..random.views.len() {
                let p = random.positions[i];
                black_box(sky.fog(p, p + random.views[i] * 30_000.0, random.suns[i]));
            }
        })
    });
    let mut fog_out = vec![(Vec3::ZERO, Vec3::ONE); WIDTH];
    g.bench_function("fog_batch_scanline", |b| {
        b.iter(|| {
            for row in targets.chunks(WIDTH) {
                sky.fog_batch(camera, row, sun, &mut fog_out);
                black_box(&fog_out);
            }
        })
    });
    let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let fog_frame = skytables_runtime::FogView::new(&sky, camera, sun, &mut fog_planes);
    g.bench_function("fog_view_scanline", |b| {
        b.iter(|| {
            for row in targets.chunks(WIDTH) {
                fog_frame.fog_batch(row, &mut fog_out);
                black_box(&fog_out);
            }
        })
    });
    let mut fog_lut_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let fog_lut = skytables_runtime::FogLut::new(&sky, camera, sun, &mut fog_lut_planes);
    g.bench_function("fog_lut_scanline", |b| {
        b.iter(|| {
            for row in targets.chunks(WIDTH) {
                fog_lut.fog_xyz_batch(row, &mut fog_out);
                black_box(&fog_out);
            }
        })
    });
    g.finish();

    // Fog to the horizon: from 10 km to the ground 120-600 km away (read
    // in pieces of the tables' 100 km), 1 024 segments per iteration.
    let high = Vec3::new(0.0, 0.0, planet + 10_000.0);
    let far: Vec<Vec3> = (0..1024)
        .map(|i| {
            let angle = (120_000.0 + 470_000.0 * (i as f32 / 1023.0)) / planet;
            let azimuth = i as f32 * 2.399;
            Vec3::new(
                angle.sin() * azimuth.cos(),
                angle.sin() * azimuth.sin(),
                angle.cos(),
            ) * planet
        })
        .collect();
    let mut g = c.benchmark_group("fog_horizon");
    g.sample_size(20);
    g.throughput(Throughput::Elements(far.len() as u64));
    g.bench_function("fog_120_to_590_km", |b| {
        b.iter(|| {
            for t in &far {
                black_box(sky.fog(high, *t, sun));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("fog_view");
    g.bench_function("prepare_per_frame", |b| {
        let mut planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
        b.iter(|| {
            let v = skytables_runtime::FogView::new(&sky, black_box(camera), sun, &mut planes);
            black_box(v.fog(camera + Vec3::X * 1000.0));
        })
    });
    g.bench_function("fog_lut_prepare_per_frame", |b| {
        let mut planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
        b.iter(|| {
            let v = skytables_runtime::FogLut::new(&sky, black_box(camera), sun, &mut planes);
            black_box(v.fog_xyz(camera + Vec3::X * 1000.0));
        })
    });
    g.finish();

    let mut g = c.benchmark_group("transmittance");
    g.sample_size(20);
    g.throughput(Throughput::Elements(n));
    g.bench_function("transmittance_random", |b| {
        b.iter(|| {
            for i in 0..random.views.len() {
                black_box(sky.transmittance_to_top(random.positions[i], random.suns[i]));
            }
        })
    });
    g.bench_function("to_top_scanline_positions", |b| {
        b.iter(|| {
            for t in &targets {
                black_box(sky.transmittance_to_top(*t, sun));
            }
        })
    });
    let mut t_out = vec![Vec3::ZERO; WIDTH];
    g.bench_function("to_top_batch_scanline_positions", |b| {
        b.iter(|| {
            for row in targets.chunks(WIDTH) {
                sky.transmittance_to_top_batch(row, sun, &mut t_out);
                black_box(&t_out);
            }
        })
    });
    g.bench_function("sun_irradiance_scanline_positions", |b| {
        b.iter(|| {
            for t in &targets {
                black_box(sky.sun_irradiance(*t, sun));
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("irradiance");
    g.throughput(Throughput::Elements(4096));
    g.bench_function("tilted_random", |b| {
        b.iter(|| {
            for i in 0..4096 {
                black_box(sky.irradiance(random.positions[i], random.views[i], random.suns[i]));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
