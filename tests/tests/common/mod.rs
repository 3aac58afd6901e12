//! Shared by the integration tests: the small default bake, once per test
//! binary, in a 4-byte-aligned buffer.

use skytables_bake::Atmosphere;
use skytables_bake::skytab;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake};
use skytables_bake::tables::fold::Channels;
use std::sync::OnceLock;

/// The small bake's bytes as u32 words, and the byte length.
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
pub fn small_bake() -> &'static [u8] {
    let (w, n) = words();
    skytab::aligned_bytes(w, *n)
}
