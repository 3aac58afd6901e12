//! Renders a synthetic terrain seen from 1 000 m and 4 000 m with the sun at
//! 50° and 2° elevation (the scenes of the paper's Fig. 5), lit and fogged
//! entirely from the baked tables through the runtime's public API: sky
//! radiance and the sun disk for sky pixels; for terrain, the sun's
//! irradiance (with terrain shadows), the skylight on the tilted surface
//! (irradiance harmonics) and the aerial perspective between camera and
//! terrain. The renderer is `skytables_bake::tools::render` (bake/src/tools/render.rs,
//! also behind `sky-bake render`), which uses only `skytables_runtime`.
//!
//! ```sh
//! cargo run --release --bin sky-bake -- --out tables/
//! cargo run --release -p skytables-bake --example terrain -- tables/earth.skytab out/
//! ```
//! writes `out/terrain-<altitude>m-sun<elevation>.png` (960 × 540).

use skytables_bake::tools::render::{Projection, Scene, auto_exposure, render, tone_map};
use skytables_runtime::MappedSky;
use std::path::PathBuf;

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
            let scene = Scene {
                altitude_m: altitude,
                sun_elevation_deg: elevation,
                sun_azimuth_deg: 35.0,
                projection: Projection::Camera {
                    fov_deg: 70.0,
                    yaw_deg: 0.0,
                    pitch_deg: -(4.0 + altitude / 1000.0),
                },
                size: (960, 540),
                terrain: true,
            };
            let hdr = render(&sky, &scene);
            let pixels = tone_map(&hdr, auto_exposure(&hdr));
            let path = out.join(format!(
                "terrain-{}m-sun{}.png",
                altitude as u32, elevation as u32
            ));
            image::save_buffer(&path, &pixels, 960, 540, image::ExtendedColorType::Rgb8)
                .expect("write the PNG");
            println!("{} ({:.1} s)", path.display(), t.elapsed().as_secs_f64());
        }
    }
}
