//! A fixed query loop for instruction counting:
//! `valgrind --tool=callgrind target/release/examples/profile_queries FILE`.
//! Runs 200 000 sky radiance queries (then fog, if asked with `fog`) over
//! seeded directions from the ground.

use glam::Vec3;
use skytables_runtime::MappedSky;
use std::hint::black_box;

fn main() {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .expect("usage: profile_queries FILE [sky|view|viewbatch|lutbatch|nonebatch|fog|foghorizon|fogview|fogviewbatch|foglutbatch|tbatch|transmittance|none]");
    let what = args.next().unwrap_or_else(|| "sky".into());
    let mapped = MappedSky::open(&path).expect("open the file");
    let sky = mapped.sky();
    let p = Vec3::new(0.0, 0.0, sky.planet_radius_m() + 2.0);
    // PROFILE_SUN_DEG: the sun's elevation, degrees (default about 50°).
    let sun = match std::env::var("PROFILE_SUN_DEG")
        .ok()
        .and_then(|v| v.parse::<f32>().ok())
    {
        Some(e) => Vec3::new(0.0, e.to_radians().cos(), e.to_radians().sin()),
        None => Vec3::new(0.0, 0.64, 0.77).normalize(),
    };
    let mut state = 0x1234_5678_9abc_def1u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    };
    let mut buffer = vec![0f32; skytables_runtime::sky_view_len(&sky)];
    let view = skytables_runtime::SkyView::new(&sky, p, sun, &mut buffer);
    let mut fog_buffer = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let fog_view = skytables_runtime::FogView::new(&sky, p, sun, &mut fog_buffer);
    let mut fog_lut_buffer = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let fog_lut = skytables_runtime::FogLut::new(&sky, p, sun, &mut fog_lut_buffer);
    let mut acc = Vec3::ZERO;
    let n: usize = std::env::var("PROFILE_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200_000);
    let t0 = std::time::Instant::now();
    let mut lut_buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let lut = skytables_runtime::SkyLut::new(&sky, p, sun, &mut lut_buffer);
    if ["viewbatch", "lutbatch", "tbatch", "nonebatch"].contains(&what.as_str()) {
        // SkyView / SkyLut radiance_xyz_batch over rows of 1024 views
        // (nonebatch: the input generator and the sum alone).
        let mut views = vec![Vec3::ZERO; 1024];
        let mut out = vec![Vec3::ZERO; 1024];
        for _ in 0..n / 1024 {
            for v in views.iter_mut() {
                *v = Vec3::new(next(), next(), next());
            }
            match what.as_str() {
                "lutbatch" => lut.radiance_xyz_batch(&views, &mut out),
                "viewbatch" => view.radiance_xyz_batch(&views, &mut out),
                // Toward the sun from positions up to 20 km away.
                "tbatch" => {
                    for v in views.iter_mut() {
                        *v = p + Vec3::new(v.x, v.y, v.z.abs()) * 20_000.0;
                    }
                    sky.transmittance_to_top_batch(&views, sun, &mut out)
                }
                _ => out.copy_from_slice(black_box(&views)),
            }
            acc += out.iter().copied().sum::<Vec3>();
        }
        let ns = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
        println!(
            "{} ({what}: {ns:.1} ns per query including the input generator)",
            black_box(acc)
        );
        return;
    }
    if what == "fogviewbatch" || what == "foglutbatch" {
        // FogView::fog_batch over rows of 1024 targets 20 km away.
        let mut targets = vec![Vec3::ZERO; 1024];
        let mut out = vec![(Vec3::ZERO, Vec3::ZERO); 1024];
        for _ in 0..n / 1024 {
            for t in targets.iter_mut() {
                *t = p + Vec3::new(next(), next(), next()) * 20_000.0;
            }
            if what == "foglutbatch" {
                fog_lut.fog_xyz_batch(&targets, &mut out);
            } else {
                fog_view.fog_batch(&targets, &mut out);
            }
            acc += out.iter().map(|o| o.0).sum::<Vec3>();
        }
        let ns = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
        println!(
            "{} ({what}: {ns:.1} ns per query including the input generator)",
            black_box(acc)
        );
        return;
    }
    // foghorizon: from 10 km to the ground 120-590 km away (read in pieces
    // of the tables' 100 km), as the `fog_horizon` bench.
    let planet = sky.planet_radius_m();
    let high = Vec3::new(0.0, 0.0, planet + 10_000.0);
    let far = |v: Vec3| {
        let angle = (120_000.0 + 470_000.0 * (0.5 + 0.5 * v.x)) / planet;
        let azimuth = v.y * std::f32::consts::PI;
        Vec3::new(
            angle.sin() * azimuth.cos(),
            angle.sin() * azimuth.sin(),
            angle.cos(),
        ) * planet
    };
    for _ in 0..n {
        let v = Vec3::new(next(), next(), next());
        acc += match what.as_str() {
            "fog" => sky.fog(p, p + v * 20_000.0, sun).0,
            "foghorizon" => sky.fog(high, far(v), sun).0,
            "fogview" => fog_view.fog(p + v * 20_000.0).0,
            "transmittance" => sky.transmittance_to_top(p, v),
            "view" => view.radiance_xyz(v),
            "none" => v,
            _ => sky.radiance_xyz(p, v, sun),
        };
    }
    let ns = t0.elapsed().as_secs_f64() * 1e9 / n as f64;
    println!(
        "{} ({what}: {ns:.1} ns per query including the input generator)",
        black_box(acc)
    );
}
