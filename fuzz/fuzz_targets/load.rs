//! Any bytes: `Sky::from_bytes` returns a typed error or a `Sky` whose
//! queries (single calls and the per-frame LUTs) are finite; `verify`
//! never panics.
#![no_main]

use glam::Vec3;
use libfuzzer_sys::fuzz_target;
use skytables_runtime::Sky;

fuzz_target!(|data: &[u8]| {
    // Copy into a 4-byte-aligned buffer, as a mapped file would be.
    let mut words = vec![0u32; data.len().div_ceil(4)];
    for (i, b) in data.iter().enumerate() {
        words[i / 4] |= (*b as u32) << (8 * (i % 4));
    }
    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
    let aligned = &bytes[..data.len()];
    if let Ok(sky) = Sky::from_bytes(aligned) {
        let _ = sky.verify();
        let p = Vec3::new(0.0, 0.0, sky.planet_radius_m() + 500.0);
        for v in [Vec3::Z, Vec3::X, -Vec3::Z, Vec3::new(1.0, 0.0, -0.02)] {
            assert!(sky.radiance_xyz(p, v, Vec3::new(0.3, 0.0, 0.9)).is_finite());
            assert!(sky.fog(p, p + v * 20_000.0, Vec3::Z).1.is_finite());
            assert!(sky.transmittance(p, v).is_finite());
            assert!(sky.irradiance(p, v, Vec3::Z).0.is_finite());
        }
        // The per-frame paths on the same file.
        let sun = Vec3::new(0.3, 0.0, 0.9);
        let mut planes = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
        let lut = skytables_runtime::SkyLut::new(&sky, p, sun, &mut planes);
        let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
        let fog = skytables_runtime::FogLut::new(&sky, p, sun, &mut fog_planes);
        for v in [Vec3::Z, Vec3::X, -Vec3::Z, Vec3::new(1.0, 0.0, -0.02)] {
            assert!(lut.radiance_xyz(v).is_finite());
            let (i, t) = fog.fog_xyz(p + v * 20_000.0);
            assert!(i.is_finite() && t.is_finite());
        }
    }
});
