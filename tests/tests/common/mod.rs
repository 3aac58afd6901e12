//! Shared by the integration tests: the small default bake, once per test
//! binary, in a 4-byte-aligned buffer.

use skytables_bake::Atmosphere;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake};
use skytables_bake::tables::fold::Channels;
use skytables_bake::writers::skytab;
use std::sync::OnceLock;

/// The small bake's bytes as u32 words, and the byte length.
#[allow(dead_code)] // not every test binary reads the small bake
fn words() -> &'static (Vec<u32>, usize) {
    static W: OnceLock<(Vec<u32>, usize)> = OnceLock::new();
    W.get_or_init(|| {
        let atm = Atmosphere::load("earth").unwrap();
        let settings = BakeSettings {
            scene: Scene::default(),
            resolution: Resolution::small(),
            channels: Channels::Xyz,
            storage: Default::default(),
        };
        let baked = bake(&atm, &settings, &mut |_| {});
        let bytes = skytab::encode(&baked.sections, &baked.description);
        (skytab::aligned_words(&bytes), bytes.len())
    })
}

/// The small bake's bytes (4-byte aligned).
#[allow(dead_code)] // not every test binary reads the small bake
pub fn small_bake() -> &'static [u8] {
    let (w, n) = words();
    skytab::aligned_bytes(w, *n)
}

/// A small hazy bake (`earth-hazy` at 5 wavelengths, the haze's
/// resolution over the small one), once per test binary: its bytes as
/// 4-byte words and their length.
#[allow(dead_code)] // not every test binary reads a hazy file
pub fn hazy_words() -> &'static (Vec<u32>, usize) {
    static W: OnceLock<(Vec<u32>, usize)> = OnceLock::new();
    W.get_or_init(|| {
        let atm = Atmosphere::load("earth-hazy").unwrap().resampled(5);
        let mut r = Resolution::small().for_aerosol(&atm);
        r.shadow = 65;
        let settings = BakeSettings {
            scene: Scene::default(),
            resolution: r,
            channels: Channels::Xyz,
            storage: Default::default(),
        };
        let baked = bake(&atm, &settings, &mut |_| {});
        let bytes = skytables_bake::tables::bake::encode_baked(&baked);
        (skytab::aligned_words(&bytes), bytes.len())
    })
}

/// The tests' seeded generator (the bake's xoshiro256++, one stream; the
/// top 24 bits, so exactly representable in f32): uniform in [0, 1).
#[allow(dead_code)] // not every test binary draws seeded numbers
pub fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut rng = skytables_bake::solvers::rng::Rng::new(seed, 0, 0);
    move || (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32
}

/// [`uniform`] mapped to [−1, 1) (u · 2 − 1).
#[allow(dead_code)] // not every test binary draws seeded numbers
pub fn signed(seed: u64) -> impl FnMut() -> f32 {
    let mut u = uniform(seed);
    move || u() * 2.0 - 1.0
}

/// A fog-segment CSV row (`camera_altitude_m, distance_m, azimuth_deg,
/// sun_zenith_deg, target_altitude_m`, as `sky-bake probe-fog --batch`
/// reads it): its numbers and its geometry.
#[allow(dead_code)] // not every test binary reads fog segments
pub fn fog_row(line: &str) -> (Vec<f64>, skytables_bake::solvers::probe::FogGeometry) {
    let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
    let g = skytables_bake::solvers::probe::FogGeometry {
        camera_altitude_m: f[0],
        distance_m: f[1],
        azimuth_deg: f[2],
        sun_zenith_deg: f[3],
        target_altitude_m: f[4],
    };
    (f, g)
}
