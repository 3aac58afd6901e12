//! Untrusted table files never hurt: truncation at every byte, a bit flip
//! at every byte, seeded random mutations and hand-made hostile headers all
//! end in a typed `LoadError` or in a `Sky` whose every query answers with
//! finite values; checksums catch what the structure cannot. Counts are
//! printed (`-- --nocapture`) and reported in docs/robustness.md.

use glam::Vec3;
use skytables_bake::Atmosphere;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake};
use skytables_bake::tables::fold::Channels;
use skytables_bake::writers::skytab;
use skytables_formats::layout::{self, LayoutError};
use skytables_runtime::{LoadError, Sky};
use std::sync::OnceLock;

mod common;

/// A tiny but complete bake (every section, few nodes): about 100 KB, so
/// every byte can be truncated and flipped.
fn tiny() -> &'static (Vec<u32>, usize) {
    static T: OnceLock<(Vec<u32>, usize)> = OnceLock::new();
    T.get_or_init(|| tiny_with(Default::default(), Channels::Xyz))
}

/// The tiny bake with its grid tables in f16.
fn tiny_f16() -> &'static (Vec<u32>, usize) {
    static T: OnceLock<(Vec<u32>, usize)> = OnceLock::new();
    T.get_or_init(|| tiny_with(skytables_bake::tables::bake::Storage::F16, Channels::Xyz))
}

/// The tiny bake as a spectral file of 5 channels (`earth` in 5 bins): two
/// channel groups at open, the second padded.
fn tiny_spectral() -> &'static (Vec<u32>, usize) {
    static T: OnceLock<(Vec<u32>, usize)> = OnceLock::new();
    T.get_or_init(|| tiny_with(Default::default(), Channels::Spectral))
}

fn tiny_with(
    storage: skytables_bake::tables::bake::Storage,
    channels: Channels,
) -> (Vec<u32>, usize) {
    {
        let atm = Atmosphere::load("earth").unwrap();
        let atm = match channels {
            Channels::Spectral => atm.resampled(5),
            _ => atm,
        };
        let mut r = Resolution::small();
        r.shadow = 33;
        r.sky.sun = 4;
        r.sky.radius = 3;
        r.sky.view = 8;
        r.sky.azimuth = 2;
        r.sky.steps = 6;
        r.sky_multiple.sun = 3;
        r.sky_multiple.radius = 2;
        r.sky_multiple.view = 4;
        r.sky_multiple.azimuth = 2;
        r.sky_multiple.steps = 4;
        r.ms.radius = 3;
        r.ms.sun = 4;
        r.ms.source_mu = 4;
        r.ms.source_azimuth = 2;
        r.ms.steps = 4;
        r.ms.lines_per_direction = 2;
        r.ms.max_order = 3;
        r.transmittance = (4, 8);
        r.aerial.sun = 2;
        r.aerial.radius = 2;
        r.aerial.view = 4;
        r.aerial.azimuth = 2;
        r.aerial.distance = 3;
        r.aerial.substeps = 1;
        r.segment.radius = 2;
        r.segment.end = 3;
        r.segment.distance = 3;
        let settings = BakeSettings {
            scene: Scene::default(),
            resolution: r,
            channels,
            storage,
        };
        let baked = bake(&atm, &settings, &mut |_| {});
        let bytes = skytables_bake::tables::bake::encode_baked(&baked);
        (skytab::aligned_words(&bytes), bytes.len())
    }
}

fn tiny_bytes() -> &'static [u8] {
    let (w, n) = tiny();
    skytab::aligned_bytes(w, *n)
}

/// Queries over hostile and ordinary inputs; every output must be finite,
/// transmittances in [0, 1]. Returns a checksum of the outputs so the work
/// cannot be optimised away.
fn exercise(sky: &Sky<'_>) -> f64 {
    let r = sky.planet_radius_m();
    let points = [
        Vec3::new(0.0, 0.0, r + 10.0),
        Vec3::new(0.0, 0.0, r + 30_000.0),
        Vec3::new(3.0 * r, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::new(f32::NAN, 0.0, r),
        Vec3::new(f32::INFINITY, f32::NEG_INFINITY, 1e-45),
        Vec3::splat(f32::MAX),
    ];
    let dirs = [
        Vec3::Z,
        Vec3::new(1.0, 0.0, -0.01),
        -Vec3::Z,
        Vec3::ZERO,
        Vec3::NAN,
        Vec3::new(1e-40, -1e-40, 1e-44),
        Vec3::new(1e30, 1e30, -1e30),
    ];
    let (mut sum, mut channels) = (0.0f64, 0.0f64);
    let mut check = |v: Vec3, what: &str| {
        assert!(v.is_finite(), "{what}: {v}");
        sum += (v.x + v.y + v.z) as f64;
    };
    let mut planes = vec![0f32; skytables_runtime::sky_view_len(sky)];
    let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(sky)];
    let mut lut_buffer = vec![0f32; skytables_runtime::sky_lut_len(sky)];
    let mut lut_out = [Vec3::ZERO; 7];
    for p in points {
        let frame = skytables_runtime::SkyView::new(sky, p, Vec3::new(0.3, 0.0, 0.95), &mut planes);
        for d in dirs {
            check(frame.radiance_xyz(d), "sky view");
        }
        for s in dirs {
            let lut = skytables_runtime::SkyLut::new(sky, p, s, &mut lut_buffer);
            lut.radiance_xyz_batch(&dirs, &mut lut_out);
            for v in lut_out {
                check(v, "sky LUT");
                assert!(v.cmpge(Vec3::ZERO).all(), "{v}");
            }
        }
        for s in dirs {
            let fog = skytables_runtime::FogView::new(sky, p, s, &mut fog_planes);
            for d in dirs {
                let (f, ft) = fog.fog_xyz(p + d * 5000.0);
                check(f, "fog view");
                check(ft, "fog view transmittance");
                assert!(
                    ft.cmple(Vec3::ONE).all() && ft.cmpge(Vec3::ZERO).all(),
                    "{ft}"
                );
                check(fog.fog(d).0, "fog view, target as given");
            }
        }
        // The FogLut with one plain and one hostile sun (its sun handling
        // is the FogView's; the proptest sweep covers any sun).
        for s in [Vec3::new(0.3, 0.0, 0.95), Vec3::NAN] {
            let fog_lut = skytables_runtime::FogLut::new(sky, p, s, &mut fog_planes);
            let targets = dirs.map(|d| p + d * 5000.0);
            let mut out = [(Vec3::ZERO, Vec3::ZERO); 7];
            fog_lut.fog_xyz_batch(&targets, &mut out);
            for (f, ft) in out.into_iter().chain([fog_lut.fog_xyz(dirs[4])]) {
                check(f, "fog LUT");
                check(ft, "fog LUT transmittance");
                assert!(
                    ft.cmple(Vec3::ONE).all()
                        && ft.cmpge(Vec3::ZERO).all()
                        && f.cmpge(Vec3::ZERO).all(),
                    "{f} {ft}"
                );
            }
        }
        for d in dirs {
            for s in [Vec3::new(0.3, 0.0, 0.95), d] {
                check(sky.radiance_xyz(p, d, s), "radiance");
                check(Vec3::from_array(sky.sun_disk(p, d, s)), "sun disk");
                let t = sky.transmittance(p, d);
                check(t, "transmittance");
                assert!(t.cmple(Vec3::ONE).all() && t.cmpge(Vec3::ZERO).all(), "{t}");
                let (f, ft) = sky.fog(p, p + d * 5000.0, s);
                check(f, "fog");
                check(ft, "fog transmittance");
                assert!(
                    ft.cmple(Vec3::ONE).all() && ft.cmpge(Vec3::ZERO).all(),
                    "{ft}"
                );
                let (a, b) = sky.irradiance(p, d, s);
                check(a, "sky irradiance");
                check(b, "sun irradiance");
                check(sky.sky_irradiance_cells(p, d, s), "cells");
                let (h1, h2) = sky.irradiance_horizontal(p, s);
                check(h1, "horizontal direct");
                check(h2, "horizontal diffuse");
                channels += exercise_channels(sky, p, d, s);
            }
        }
    }
    sum + channels
}

/// The per-channel calls at one geometry: every channel finite and
/// non-negative, transmittances in [0, 1], as many channels as the file
/// has. Returns their sum.
fn exercise_channels(sky: &Sky<'_>, p: Vec3, d: Vec3, s: Vec3) -> f64 {
    let n = sky.channel_count();
    let (mut a, mut b) = ([0f32; 128], [0f32; 128]);
    let mut sum = 0.0f64;
    let mut check = |written: usize, v: &[f32], unit: bool, what: &str| {
        assert_eq!(written, n, "{what}");
        for x in &v[..n] {
            assert!(
                x.is_finite() && *x >= 0.0 && (!unit || *x <= 1.0),
                "{what}: {x}"
            );
            sum += *x as f64;
        }
    };
    check(
        sky.radiance_channels(p, d, s, &mut a),
        &a,
        false,
        "radiance channels",
    );
    check(
        sky.sun_disk_channels(p, d, s, &mut a),
        &a,
        false,
        "sun disk channels",
    );
    check(
        sky.sun_irradiance_channels(p, s, &mut a),
        &a,
        false,
        "sun channels",
    );
    check(
        sky.transmittance_channels(p, d, &mut a),
        &a,
        true,
        "transmittance channels",
    );
    check(
        sky.transmittance_to_top_channels(p, d, &mut a),
        &a,
        true,
        "to-top channels",
    );
    check(
        sky.sky_irradiance_channels(p, d, s, &mut a),
        &a,
        false,
        "sky irradiance channels",
    );
    let written = sky.fog_channels(p, p + d * 5000.0, s, &mut a, &mut b);
    check(written, &a, false, "fog channels");
    check(written, &b, true, "fog transmittance channels");
    sum
}

#[test]
fn the_tiny_bake_is_complete_and_small() {
    let b = tiny_bytes();
    let sky = Sky::from_bytes(b).expect("opens");
    assert_eq!(sky.verify(), Ok(()));
    eprintln!("tiny bake: {} bytes", b.len());
    // A seed for the fuzz target (docs/robustness.md).
    if let Some(path) = std::env::var_os("SKYTABLES_WRITE_TINY") {
        std::fs::write(path, b).unwrap();
    }
    assert!(b.len() < 200_000, "{}", b.len());
    exercise(&sky);
}

#[test]
fn truncation_at_every_byte_is_refused() {
    let b = tiny_bytes();
    for n in 0..b.len() {
        // A prefix of an aligned buffer is aligned.
        let e = Sky::from_bytes(&b[..n]).expect_err("a truncated file must not open");
        let text = e.to_string();
        assert!(!text.is_empty());
        if n >= layout::HEADER_SIZE {
            // The header's file size no longer matches: said with both numbers.
            assert!(matches!(e, LoadError::Layout { .. }), "{n}: {e:?}");
        }
    }
    eprintln!("truncation: {} prefixes, all refused", b.len());
}

#[test]
fn a_bit_flip_at_every_byte_is_refused_or_harmless() {
    let (words, n) = tiny();
    let mut w = words.clone();
    let (mut refused, mut opened, mut caught_by_checksum, mut harmless) = (0, 0, 0, 0);
    for i in 0..*n {
        let bit = (i % 8) as u32;
        let flip = |w: &mut Vec<u32>| w[i / 4] ^= 1 << (8 * (i % 4) as u32 + bit);
        flip(&mut w);
        match Sky::from_bytes(skytab::aligned_bytes(&w, *n)) {
            Err(e) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
            }
            Ok(sky) => {
                opened += 1;
                exercise(&sky);
                if sky.verify().is_err() {
                    caught_by_checksum += 1;
                } else {
                    harmless += 1;
                }
            }
        }
        flip(&mut w);
    }
    eprintln!(
        "bit flips: {n} (refused by the structure check {refused}, opened {opened}: checksum mismatch {caught_by_checksum}, undetected {harmless})"
    );
    // Undetected flips can only be in bytes no checksum covers: the
    // header's reserved tail and the alignment padding between sections.
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    let dir = (
        parsed.header.directory_offset,
        parsed.header.directory_offset + (layout::ENTRY_SIZE * parsed.entries.len()) as u64,
    );
    let covered = |i: u64| {
        i < layout::HEADER_CHECKSUM_AT as u64 + 8
            || (dir.0..dir.1).contains(&i)
            || parsed
                .entries
                .iter()
                .any(|e| (e.offset..e.offset + e.length).contains(&i))
    };
    let uncovered = (0..*n as u64).filter(|&i| !covered(i)).count();
    eprintln!("bytes no checksum covers (reserved, padding): {uncovered}");
    assert!(
        harmless <= uncovered,
        "{harmless} undetected > {uncovered} uncovered"
    );
}

/// The f16 variant: truncation and a bit flip at every byte through the
/// expanding loader, which widens f16 tables into a caller buffer: refused
/// or harmless, never a panic or a non-finite answer.
#[test]
fn f16_files_truncated_or_flipped_are_refused_or_harmless() {
    let (words, n) = tiny_f16();
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    assert!(
        parsed
            .entries
            .iter()
            .any(|e| layout::ElementType::from_code(e.element) == Some(layout::ElementType::F16))
    );
    expanded_file_truncated_or_flipped("f16 tiny bake", words, *n, 1);
}

/// The spectral variant (5 channels, regrouped three by three into the
/// expansion buffer at open): truncation at every byte and a bit flip at
/// every byte of the header, the directory and the constant sections (the
/// spectral channels, the sun, the sun disk, the phases), and at every
/// 8th byte of the grid tables' values (a value flip anywhere in a table
/// is the same kind of damage; every byte took 6× the f16 sweep's time),
/// are refused or harmless, and every query, per channel too, stays
/// finite.
#[test]
fn spectral_files_truncated_or_flipped_are_refused_or_harmless() {
    let (words, n) = tiny_spectral();
    let sky_bytes = skytab::aligned_bytes(words, *n);
    let mut buffer = vec![0f32; Sky::expanded_len(sky_bytes).unwrap()];
    let sky = Sky::from_bytes_expanded(sky_bytes, &mut buffer).unwrap();
    assert_eq!(sky.channel_count(), 5);
    expanded_file_truncated_or_flipped("spectral tiny bake", words, *n, 8);
}

/// Every truncation and a bit flip at every byte of a file that opens
/// through the expansion buffer (inside grid tables' values at every
/// `table_stride`-th byte): refused, or opened and answering every query
/// finitely ([`exercise`]).
fn expanded_file_truncated_or_flipped(name: &str, words: &[u32], n: usize, table_stride: u64) {
    let bytes = skytab::aligned_bytes(words, n);
    let parsed = skytab::parse(bytes).unwrap();
    let in_table_at = |i: u64| {
        parsed.entries.iter().find_map(|e| {
            let grid = layout::SectionKind::from_code(e.kind).is_some_and(|k| {
                skytables_formats::spec::spec_of(k).storage
                    == skytables_formats::spec::Storage::Grid
            });
            (grid && (e.offset..e.offset + e.length).contains(&i)).then_some(i - e.offset)
        })
    };
    let need = Sky::expanded_len(bytes).unwrap();
    assert!(need > 0, "the {name} needs the expansion buffer");
    let mut buffer = vec![0f32; need];
    let (mut refused, mut opened) = (0, 0);
    for len in 0..n {
        match Sky::from_bytes_expanded(&bytes[..len], &mut buffer) {
            Err(e) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
            }
            Ok(_) => panic!("a file truncated to {len} of {n} bytes opened"),
        }
    }
    let mut w = words.to_vec();
    for i in 0..n {
        if in_table_at(i as u64).is_some_and(|k| k % table_stride != 0) {
            continue;
        }
        let flip = |w: &mut Vec<u32>| w[i / 4] ^= 1 << (8 * (i % 4) as u32 + (i % 8) as u32);
        flip(&mut w);
        let b = skytab::aligned_bytes(&w, n);
        // A flip may change the needed length: size the buffer per file.
        let mut buf = vec![0f32; Sky::expanded_len(b).unwrap_or(0)];
        match Sky::from_bytes_expanded(b, &mut buf) {
            Err(e) => {
                assert!(!e.to_string().is_empty());
                refused += 1;
            }
            Ok(sky) => {
                opened += 1;
                exercise(&sky);
            }
        }
        flip(&mut w);
    }
    eprintln!(
        "{name} ({n} bytes, {need} expanded values): truncations and flips refused {refused}, flips opened and answered finitely {opened}"
    );
}

/// xorshift64*, seeded.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

#[test]
fn random_mutations_are_refused_or_harmless() {
    let (words, n) = tiny();
    let mut rng = Rng(0x5eed_0000_0000_0006);
    let (mut refused, mut opened) = (0usize, 0usize);
    let cases = 100_000;
    // Mutations aimed where the structure lives (header and directory)
    // two times in three, anywhere otherwise; 1 to 8 bytes each, random
    // values or boundary values.
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    let dir_end =
        parsed.header.directory_offset as usize + layout::ENTRY_SIZE * parsed.entries.len();
    let boundary = [0u8, 0xff, 0x7f, 0x80, 0x01];
    for _ in 0..cases {
        let mut w = words.clone();
        let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut w);
        let count = 1 + (rng.next() % 8) as usize;
        for _ in 0..count {
            let at = if rng.next() % 3 < 2 {
                (rng.next() as usize) % dir_end
            } else {
                (rng.next() as usize) % *n
            };
            bytes[at] = if rng.next() % 2 == 0 {
                rng.next() as u8
            } else {
                boundary[(rng.next() % 5) as usize]
            };
        }
        match Sky::from_bytes(skytab::aligned_bytes(&w, *n)) {
            Err(_) => refused += 1,
            Ok(sky) => {
                opened += 1;
                // Full query sweeps on every tenth opened case keep the
                // test fast; every opened case gets a few queries.
                if opened % 10 == 0 {
                    exercise(&sky);
                } else {
                    let p = Vec3::new(0.0, 0.0, sky.planet_radius_m() + 100.0);
                    assert!(sky.radiance_xyz(p, Vec3::X, Vec3::Z).is_finite());
                    assert!(sky.fog(p, p + Vec3::Y * 9000.0, Vec3::Z).1.is_finite());
                }
            }
        }
    }
    eprintln!(
        "random mutations: {cases} (refused {refused}, opened and answered finitely {opened})"
    );
}

/// Builds a header-level variant of the tiny file with `edit` applied.
fn edited(edit: impl FnOnce(&mut [u8])) -> (Vec<u32>, usize) {
    let (words, n) = tiny();
    let mut w = words.clone();
    edit(&mut bytemuck::cast_slice_mut::<u32, u8>(&mut w)[..*n]);
    (w, *n)
}

/// The tiny file opened after `edit` with the checksums recomputed, as a
/// hand-made hostile file would have them, so that the structure checks
/// behind them are reached: the directory's where the header still
/// locates it, then the header's.
fn open_edited_sealed(edit: impl FnOnce(&mut [u8])) -> Result<(), LoadError> {
    let (w, n) = sealed(edit);
    Sky::from_bytes(skytab::aligned_bytes(&w, n)).map(|_| ())
}

/// Why the file of `n` bytes in words `w` is refused (it must be).
fn refusal(w: &[u32], n: usize) -> String {
    Sky::from_bytes(skytab::aligned_bytes(w, n))
        .map(|_| ())
        .unwrap_err()
        .to_string()
}

/// The tiny file with `edit` applied and its checksums recomputed
/// ([`open_edited_sealed`]).
fn sealed(edit: impl FnOnce(&mut [u8])) -> (Vec<u32>, usize) {
    edited(|b| {
        edit(b);
        seal(b);
    })
}

/// Recomputes file `b`'s directory checksum (where the header still
/// locates the directory) and then its header checksum.
fn seal(b: &mut [u8]) {
    let at = |o: usize| u64::from_le_bytes(b[o..o + 8].try_into().unwrap());
    let (dir, count) = (at(24), u32::from_le_bytes(b[20..24].try_into().unwrap()));
    let end = (count as u64)
        .checked_mul(layout::ENTRY_SIZE as u64)
        .and_then(|e| e.checked_add(dir));
    if let Some(end) = end.filter(|&e| e <= b.len() as u64 && dir <= e) {
        let d = layout::fnv1a64(&b[dir as usize..end as usize]);
        b[layout::DIRECTORY_CHECKSUM_AT..][..8].copy_from_slice(&d.to_le_bytes());
    }
    let h = layout::fnv1a64(&b[..layout::HEADER_CHECKSUM_AT]);
    b[layout::HEADER_CHECKSUM_AT..][..8].copy_from_slice(&h.to_le_bytes());
}

/// Files before format 1.4, whose single-scattering tables' sun axis is on
/// mapping 4 (the ground's at every radius), still open and are read on
/// the mapping they name: with the multiple table emptied (its log values
/// set to −80) so that the sky is the single tables' alone, a 1.4 file
/// relabelled 11 → 4 reads, from the ground straight up, at mapping 4's
/// sun of each node what the file read at mapping 11's sun of that node
/// (the same node's value), and something else at mapping 11's sun.
/// Mapping 11 on the multiple table, which the spec keeps on 4, is refused
/// by name.
#[test]
fn single_tables_are_read_on_the_sun_mapping_they_name() {
    use skytables_formats::mapping;
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let dir = parsed.header.directory_offset as usize;
    let kinds: Vec<u32> = parsed.entries.iter().map(|e| e.kind).collect();
    let mapping_at = |i: usize| dir + i * layout::ENTRY_SIZE + 48 + 4;
    let single = layout::SectionKind::SkySingle as u32;
    let multiple = layout::SectionKind::SkyMultiple as u32;
    let m = parsed.entries.iter().find(|e| e.kind == multiple).unwrap();
    assert_eq!(m.encoding, layout::ValueEncoding::Log as u32);
    let (m_at, m_len) = (m.offset as usize, m.length as usize);
    let relabel = |kind: u32, code: u32| {
        let kinds = kinds.clone();
        move |b: &mut [u8]| {
            for (i, _) in kinds.iter().enumerate().filter(|(_, k)| **k == kind) {
                put_u32(b, mapping_at(i), code);
            }
            for v in b[m_at..m_at + m_len].chunks_exact_mut(4) {
                v.copy_from_slice(&(-80f32).to_le_bytes());
            }
        }
    };
    let axes = parsed
        .entries
        .iter()
        .find(|e| e.kind == single)
        .unwrap()
        .axes;
    let (axis, r_max) = (axes[0], axes[1].hi);
    assert_eq!(axis.mapping, layout::AxisMapping::SunHorizon);
    let (wa, na) = sealed(relabel(single, layout::AxisMapping::SunHorizon as u32));
    let (wb, nb) = sealed(relabel(single, layout::AxisMapping::SunCosine as u32));
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, na)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, nb)).expect("a 1.3-style file opens");
    let (r, top) = (new.planet_radius_m() as f64, 6_460_000.0);
    let ground = Vec3::new(0.0, 0.0, r as f32);
    let sun_of = |mu: f64| Vec3::new((1.0 - mu * mu).max(0.0).sqrt() as f32, 0.0, mu as f32);
    let mut compared = 0;
    for i in 0..axis.count {
        let mu_new =
            mapping::sun_horizon_value(axis.count, (r, top), (axis.lo, r_max), r, i as f64);
        let mu_old = mapping::sun_value(axis.count, r, top, axis.lo, i as f64);
        let a = new.radiance_xyz(ground, Vec3::Z, sun_of(mu_new));
        let b = old.radiance_xyz(ground, Vec3::Z, sun_of(mu_old));
        if a.y > 1e-20 {
            assert!(
                (a - b).abs().max_element() <= 1e-3 * a.abs().max_element(),
                "node {i}: {a} at mu_s {mu_new} (mapping 11), {b} at {mu_old} (mapping 4)"
            );
            compared += 1;
        }
        if (mu_new - mu_old).abs() > 1e-3 && a.y > 1e-20 {
            let c = old.radiance_xyz(ground, Vec3::Z, sun_of(mu_new));
            assert!((c.y / a.y - 1.0).abs() > 1e-3, "node {i}: {c} {a}");
        }
    }
    assert!(compared >= 2, "{compared}");
    let (w, n) = sealed(relabel(multiple, layout::AxisMapping::SunHorizon as u32));
    let refused = refusal(&w, n);
    assert!(
        refused.contains("mapping code 11") && refused.contains("multiple"),
        "{refused}"
    );
}

/// The small hazy file's multiple sky table: the byte offset of its
/// directory entry and its axes.
fn hazy_multiple_entry() -> (usize, [layout::Axis; layout::MAX_AXES]) {
    let (words, n) = common::hazy_words();
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    let multiple = layout::SectionKind::SkyMultiple as u32;
    let i = parsed
        .entries
        .iter()
        .position(|e| e.kind == multiple)
        .unwrap();
    let dir = parsed.header.directory_offset as usize;
    (dir + i * layout::ENTRY_SIZE, parsed.entries[i].axes)
}

/// The small hazy file with `edit` applied, its single sky tables emptied
/// (their log values set to −80, so that the sky is the multiple table's
/// alone) and its checksums recomputed.
fn hazy_multiple_only(edit: impl FnOnce(&mut [u8])) -> Vec<u32> {
    let (words, n) = common::hazy_words();
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    let single = layout::SectionKind::SkySingle as u32;
    let singles: Vec<(usize, usize)> = parsed
        .entries
        .iter()
        .filter(|e| e.kind == single)
        .map(|e| {
            assert_eq!(e.encoding, layout::ValueEncoding::Log as u32);
            (e.offset as usize, e.length as usize)
        })
        .collect();
    let mut w = words.clone();
    let b = &mut bytemuck::cast_slice_mut::<u32, u8>(&mut w)[..*n];
    edit(b);
    for &(at, len) in &singles {
        for v in b[at..at + len].chunks_exact_mut(4) {
            v.copy_from_slice(&(-80f32).to_le_bytes());
        }
    }
    seal(b);
    w
}

/// A hazy bake's multiple sky table has its sun axis on mapping 13
/// (format 1.6: Bruneton's with nodes added near the zenith), and the
/// runtime reads it on the mapping the file names: with the single tables
/// emptied (their log values set to −80) so that the sky is the multiple
/// table's alone, the file relabelled 13 → 4 reads, from the ground
/// straight up, at mapping 4's sun of each node what the file read at
/// mapping 13's sun of that node, and something else at mapping 13's sun
/// near the zenith. Mapping 13 on an axis of fewer than 7 nodes is refused
/// by name.
#[test]
fn the_multiple_table_is_read_on_the_sun_mapping_it_names() {
    use skytables_formats::mapping;
    let atm = Atmosphere::load("earth-hazy").unwrap();
    let n = common::hazy_words().1;
    let (entry, axes) = hazy_multiple_entry();
    let axis = axes[0];
    assert_eq!(axis.mapping, layout::AxisMapping::SunCosineZenith);
    assert!(axis.count >= mapping::ZENITH_SUN_NODES + 2);
    let variant = |code: u32| hazy_multiple_only(|b| put_u32(b, entry + 48 + 4, code));
    let (wa, wb) = (
        variant(layout::AxisMapping::SunCosineZenith as u32),
        variant(layout::AxisMapping::SunCosine as u32),
    );
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, n)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, n)).expect("mapping 4 opens");
    let (r, top) = (atm.planet_radius_m, atm.top_radius_m);
    let ground = Vec3::new(0.0, 0.0, r as f32);
    let sun_of = |mu: f64| Vec3::new((1.0 - mu * mu).max(0.0).sqrt() as f32, 0.0, mu as f32);
    let extra = mapping::ZENITH_SUN_NODES;
    let mut differ = 0;
    for i in 0..axis.count {
        let mu_new = mapping::sun_zenith_value(axis.count, extra, r, top, axis.lo, i as f64);
        let mu_old = mapping::sun_value(axis.count, r, top, axis.lo, i as f64);
        let a = new.radiance_xyz(ground, Vec3::Z, sun_of(mu_new));
        let b = old.radiance_xyz(ground, Vec3::Z, sun_of(mu_old));
        assert!(a.y > 0.0, "node {i}: {a}");
        assert!(
            (a - b).abs().max_element() <= 2e-3 * a.abs().max_element(),
            "node {i}: {a} at mu_s {mu_new} (mapping 13), {b} at {mu_old} (mapping 4)"
        );
        if (mu_new - mu_old).abs() > 1e-3 {
            let c = old.radiance_xyz(ground, Vec3::Z, sun_of(mu_new));
            assert!((c.y / a.y - 1.0).abs() > 1e-3, "node {i}: {c} {a}");
            differ += 1;
        }
    }
    assert!(differ >= extra, "{differ} nodes moved");
    // The tiny file's multiple table has 3 sun nodes.
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let dir = parsed.header.directory_offset as usize;
    let at = parsed
        .entries
        .iter()
        .position(|e| e.kind == layout::SectionKind::SkyMultiple as u32)
        .unwrap();
    assert!(parsed.entries[at].axes[0].count < 7);
    let code = layout::AxisMapping::SunCosineZenith as u32;
    let refused = open_edited_sealed(|b| put_u32(b, dir + at * layout::ENTRY_SIZE + 48 + 4, code))
        .unwrap_err()
        .to_string();
    assert!(
        refused.contains("mapping 13") && refused.contains("fewer than 7"),
        "{refused}"
    );
}

/// A hazy bake's multiple sky table has its azimuth axis on mapping 14
/// (format 1.7: nodes crowded toward the sun's azimuth about a core
/// quadratic in φ; lo = the core c, hi = √(1 + c²)), and the runtime reads
/// it on the mapping the file names: with the single tables emptied
/// (their log values set to −80) so that the sky is the multiple table's
/// alone, the file relabelled 14 → 1 (lo 1, hi −1: uniform in cos φ)
/// reads, from 1 km toward a view 80° from the zenith with the sun 10°
/// up, at mapping 1's azimuth of each node what the file read at mapping
/// 14's azimuth of that node, and something else at mapping 14's azimuth
/// inside the axis. A core range other than 0 ≤ lo ≤ 1, hi = √(1 + lo²)
/// is refused by name.
#[test]
fn the_multiple_table_is_read_on_the_azimuth_mapping_it_names() {
    use skytables_formats::mapping;
    let n = common::hazy_words().1;
    let (entry, axes) = hazy_multiple_entry();
    let axis = axes[3];
    assert_eq!(axis.mapping, layout::AxisMapping::AzimuthCore);
    assert!(axis.lo > 0.0 && axis.count >= 4, "{axis:?}");
    let axis_at = entry + 48 + 3 * 24;
    let variant = |code: u32, lo: f64, hi: f64| {
        hazy_multiple_only(|b| {
            put_u32(b, axis_at + 4, code);
            put_f64(b, axis_at + 8, lo);
            put_f64(b, axis_at + 16, hi);
        })
    };
    let core = layout::AxisMapping::AzimuthCore as u32;
    let (wa, wb) = (
        variant(core, axis.lo, axis.hi),
        variant(layout::AxisMapping::Linear as u32, 1.0, -1.0),
    );
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, n)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, n)).expect("mapping 1 opens");
    let at = Vec3::new(0.0, 0.0, new.planet_radius_m() + 1000.0);
    let sun = Vec3::new(10f32.to_radians().cos(), 0.0, 10f32.to_radians().sin());
    let (sin_v, cos_v) = (80f32.to_radians().sin(), 80f32.to_radians().cos());
    let view_of = |cos_phi: f64| {
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        Vec3::new(sin_v * cos_phi as f32, sin_v * sin_phi as f32, cos_v)
    };
    let count = axis.count;
    let mut differ = 0;
    for l in 0..count {
        let cos_new = mapping::azimuth_core_value(count, axis.lo, l as f64);
        let cos_old = 1.0 - 2.0 * l as f64 / (count - 1) as f64;
        let a = new.radiance_xyz(at, view_of(cos_new), sun);
        let b = old.radiance_xyz(at, view_of(cos_old), sun);
        assert!(a.y > 0.0, "node {l}: {a}");
        assert!(
            (a - b).abs().max_element() <= 2e-3 * a.abs().max_element(),
            "node {l}: {a} at cos phi {cos_new} (mapping 14), {b} at {cos_old} (mapping 1)"
        );
        if l > 0 && l + 1 < count {
            let c = old.radiance_xyz(at, view_of(cos_new), sun);
            assert!((c.y / a.y - 1.0).abs() > 1e-3, "node {l}: {c} {a}");
            differ += 1;
        }
    }
    assert_eq!(differ, count - 2);
    for (lo, hi) in [(axis.lo, 2.0), (-0.1, 1.005), (1.5, 1.5f64.hypot(1.0))] {
        let w = variant(core, lo, hi);
        let refused = refusal(&w, n);
        assert!(
            refused.contains("axis 3") && refused.contains("azimuth core"),
            "lo {lo} hi {hi}: {refused}"
        );
    }
}

/// Files before format 1.5, whose sky tables' view axis is on mapping 3
/// (the distance fraction itself within each half), still open and are
/// read on the mapping they name: with the single tables emptied (their
/// log values set to −80) so that the sky is the multiple table's alone,
/// a 1.5 file relabelled 12 → 3 on every sky table reads, from 1 km, at
/// mapping 3's view of each view coordinate what the file read at mapping
/// 12's view of that coordinate, and something else at mapping 12's
/// view. A file whose single and multiple tables name different view
/// mappings is refused by name.
#[test]
fn sky_tables_are_read_on_the_view_mapping_they_name() {
    use skytables_formats::mapping;
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let dir = parsed.header.directory_offset as usize;
    let entries: Vec<(u32, usize, usize)> = parsed
        .entries
        .iter()
        .map(|e| (e.kind, e.offset as usize, e.length as usize))
        .collect();
    let view_mapping_at = |i: usize| dir + i * layout::ENTRY_SIZE + 48 + 2 * 24 + 4;
    let single = layout::SectionKind::SkySingle as u32;
    let multiple = layout::SectionKind::SkyMultiple as u32;
    let relabel = |which: &'static [u32], code: u32| {
        let entries = entries.clone();
        move |b: &mut [u8]| {
            for (i, &(kind, at, len)) in entries.iter().enumerate() {
                if which.contains(&kind) {
                    put_u32(b, view_mapping_at(i), code);
                }
                if kind == single {
                    for v in b[at..at + len].chunks_exact_mut(4) {
                        v.copy_from_slice(&(-80f32).to_le_bytes());
                    }
                }
            }
        }
    };
    let axis = parsed
        .entries
        .iter()
        .find(|e| e.kind == multiple)
        .unwrap()
        .axes[2];
    assert_eq!(axis.mapping, layout::AxisMapping::ViewCosineSplitRoot);
    const BOTH: &[u32] = &[
        layout::SectionKind::SkySingle as u32,
        layout::SectionKind::SkyMultiple as u32,
    ];
    let (wa, na) = sealed(relabel(
        BOTH,
        layout::AxisMapping::ViewCosineSplitRoot as u32,
    ));
    let (wb, nb) = sealed(relabel(BOTH, layout::AxisMapping::ViewCosineSplit as u32));
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, na)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, nb)).expect("a 1.4-style file opens");
    let (planet, top) = (new.planet_radius_m() as f64, 6_460_000.0);
    let r = planet + 1000.0;
    let at = Vec3::new(0.0, 0.0, r as f32);
    let to_sun = Vec3::new(0.8, 0.0, 0.6);
    let view_of = |mu: f64| Vec3::new(0.0, (1.0 - mu * mu).max(0.0).sqrt() as f32, mu as f32);
    let (n, mut compared) = (axis.count, 0);
    // Coordinates within each half, off the grazing pair (whose cosines
    // the halves share): the same coordinate on either mapping reads the
    // same nodes with the same weights.
    let half = (n / 2) as f64;
    let within = (1..8).map(|k| k as f64 / 8.0);
    let coords: Vec<f64> = within
        .clone()
        .map(|u| u * (half - 1.0))
        .chain(within.map(|u| half + u * (n as f64 - 1.0 - half)))
        .collect();
    for &j in &coords {
        let split = |m| mapping::view_split_value(n, m, planet, top, r, j);
        let mu_new = split(layout::AxisMapping::ViewCosineSplitRoot);
        let mu_old = split(layout::AxisMapping::ViewCosineSplit);
        let a = new.radiance_xyz(at, view_of(mu_new), to_sun);
        let b = old.radiance_xyz(at, view_of(mu_old), to_sun);
        assert!(a.y > 1e-12, "coordinate {j}: {a}");
        assert!(
            (a - b).abs().max_element() <= 1e-3 * a.abs().max_element(),
            "coordinate {j}: {a} at mu {mu_new} (mapping 12), {b} at {mu_old} (mapping 3)"
        );
        let c = old.radiance_xyz(at, view_of(mu_new), to_sun);
        if (c.y / a.y - 1.0).abs() > 1e-3 {
            compared += 1;
        }
    }
    assert!(
        compared >= coords.len() / 2,
        "{compared} of {} read differently",
        coords.len()
    );
    const SINGLE: &[u32] = &[layout::SectionKind::SkySingle as u32];
    let (w, n) = sealed(relabel(SINGLE, layout::AxisMapping::ViewCosineSplit as u32));
    let refused = refusal(&w, n);
    assert!(refused.contains("view axis"), "{refused}");
}

/// A parsed file's directory offset and its aerial sections: (entry
/// index, byte offset, byte length, whether it is the multiple table).
fn aerial_sections(parsed: &skytab::Parsed) -> (usize, Vec<(usize, usize, usize, bool)>) {
    let aerial = layout::SectionKind::AerialPerspective as u32;
    let sections = parsed
        .entries
        .iter()
        .enumerate()
        .filter(|(_, e)| e.kind == aerial)
        .map(|(i, e)| {
            let multiple = e.tag == skytables_formats::spec::AerialTag::MULTIPLE;
            (i, e.offset as usize, e.length as usize, multiple)
        })
        .collect();
    (parsed.header.directory_offset as usize, sections)
}

/// Files before format 1.8, whose aerial tables' third axis is the view
/// zenith cosine (mapping 10), still open and are read on the mapping
/// they name. With the single aerial tables emptied (zeros: they are
/// linear) so that the fog's in-scatter is the multiple table's alone,
/// the tiny file relabelled 15 → 10 reads, from a camera on a radius node
/// toward the sun on a sun node, at distance node k along mapping 10's
/// view of end node e, what the file read along the chord to end node e
/// at that distance (the same node's value), and something else along
/// mapping 10's view of the chord's own direction; `FogLut` reads the
/// relabelled file as its single calls do. Mapping 1 there is refused
/// by name.
#[test]
fn aerial_tables_are_read_on_the_end_mapping_they_name() {
    use skytables_formats::mapping;
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let (dir, sections) = aerial_sections(&parsed);
    assert!(sections.len() >= 2, "{sections:?}");
    let axes = parsed.entries[sections[0].0].axes;
    assert_eq!(axes[2].mapping, layout::AxisMapping::SegmentEnd);
    let variant = |code: u32| {
        sealed(|b| {
            for &(i, at, len, multiple) in &sections {
                put_u32(b, dir + i * layout::ENTRY_SIZE + 48 + 2 * 24 + 4, code);
                if !multiple {
                    b[at..at + len].fill(0);
                }
            }
        })
    };
    let (wa, na) = variant(layout::AxisMapping::SegmentEnd as u32);
    let (wb, nb) = variant(layout::AxisMapping::CosineQuadratic as u32);
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, na)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, nb)).expect("mapping 10 opens");
    let (rg, rt) = (new.planet_radius_m() as f64, new.top_radius_m() as f64);
    let (n_end, nd) = (axes[2].count, axes[4].count);
    let r = mapping::radius_value(axes[1].count, rg, axes[1].hi, 1.0);
    let mu_s = mapping::sun_value(
        axes[0].count,
        rg,
        rt,
        axes[0].lo,
        axes[0].count as f64 - 1.0,
    );
    assert!(mu_s > 0.99, "{mu_s}");
    let sun = Vec3::new((1.0 - mu_s * mu_s).sqrt() as f32, 0.0, mu_s as f32);
    let camera = Vec3::new(0.0, 0.0, r as f32);
    let h = r - rg;
    let target = |mu: f64, d: f64| {
        let v = Vec3::new((1.0 - mu * mu).max(0.0).sqrt() as f32, 0.0, mu as f32);
        camera + v * d as f32
    };
    let (mut compared, mut differ) = (0, 0);
    for k in [nd / 2, nd - 2] {
        let u = k as f64 / (nd - 1) as f64;
        let d = axes[4].hi * u * u;
        for e in 1..n_end - 1 {
            let h_end = mapping::segment_end_value(n_end, rg, h, d, e as f64);
            let mu_chord = mapping::segment_mu(rg, h, d, h_end);
            let mu_node = mapping::cosine_quadratic_value(n_end, e as f64);
            let a = new.fog(camera, target(mu_chord, d), sun).0;
            let b = old.fog(camera, target(mu_node, d), sun).0;
            assert!(a.max_element() > 0.0, "k {k} e {e}: {a}");
            assert!(
                (a - b).abs().max_element() <= 2e-3 * a.abs().max_element(),
                "k {k} e {e}: {a} along the chord (mapping 15), {b} at the node's cosine (mapping 10)"
            );
            compared += 1;
            let c = old.fog(camera, target(mu_chord, d), sun).0;
            if (c - a).abs().max_element() > 1e-2 * a.abs().max_element() {
                differ += 1;
            }
        }
    }
    assert!(
        compared >= 4 && differ * 2 >= compared,
        "{differ} of {compared} differ"
    );
    let mut buffer = vec![0f32; skytables_runtime::fog_view_len(&old)];
    let lut = skytables_runtime::FogLut::new(&old, camera, sun, &mut buffer);
    let view = skytables_runtime::FogView::new(&old, camera, sun, &mut []);
    for i in 0..64 {
        let mu = -0.3 + 0.6 * i as f64 / 63.0;
        let t = target(mu, 1000.0 + 900.0 * i as f64);
        let (a, b) = (lut.fog_xyz(t).0, view.fog_xyz(t).0);
        assert!(
            (a - b).abs().max_element() <= 1e-3 * b.abs().max_element() + 1e-12,
            "target {i}: FogLut {a}, FogView {b}"
        );
    }
    let (w, n) = variant(layout::AxisMapping::Linear as u32);
    let refused = refusal(&w, n);
    assert!(
        refused.contains("axis 2") && refused.contains("segment end"),
        "{refused}"
    );
}

/// The aerial tables' azimuth axis is read on the mapping it names:
/// about a core (mapping 14) since 1.8, uniform in cos φ (mapping 1)
/// before. With the single aerial tables emptied, the small hazy file
/// (3 azimuths) relabelled 14 → 1 (range 1 to −1) reads, at azimuth node l of a chord
/// on an end and distance node from a camera on a radius node under a sun
/// on a sun node, what the file read at the core's azimuth of node l, and
/// something else at the core's azimuth. `FogLut` reads the cored file
/// as its single calls do (`fog_lut_matches_single_calls` on every
/// default file); a core range other than 0 ≤ lo ≤ 1, hi = √(1 + lo²) is
/// refused.
#[test]
fn aerial_tables_are_read_on_the_azimuth_mapping_they_name() {
    use skytables_formats::mapping;
    let (words, n) = common::hazy_words();
    let parsed = skytab::parse(skytab::aligned_bytes(words, *n)).unwrap();
    let (dir, sections) = aerial_sections(&parsed);
    let axes = parsed.entries[sections[0].0].axes;
    let axis = axes[3];
    assert_eq!(axis.mapping, layout::AxisMapping::AzimuthCore);
    assert!(axis.lo > 0.0 && axis.count >= 3, "{axis:?}");
    let variant = |code: u32, lo: f64, hi: f64| {
        let mut w = words.clone();
        let b = &mut bytemuck::cast_slice_mut::<u32, u8>(&mut w)[..*n];
        for &(i, at, len, multiple) in &sections {
            let axis_at = dir + i * layout::ENTRY_SIZE + 48 + 3 * 24;
            put_u32(b, axis_at + 4, code);
            put_f64(b, axis_at + 8, lo);
            put_f64(b, axis_at + 16, hi);
            if !multiple {
                b[at..at + len].fill(0);
            }
        }
        seal(b);
        (w, *n)
    };
    let core = layout::AxisMapping::AzimuthCore as u32;
    let (wa, na) = variant(core, axis.lo, axis.hi);
    let (wb, nb) = variant(layout::AxisMapping::Linear as u32, 1.0, -1.0);
    let new = Sky::from_bytes(skytab::aligned_bytes(&wa, na)).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&wb, nb)).expect("mapping 1 opens");
    let (rg, rt) = (new.planet_radius_m() as f64, new.top_radius_m() as f64);
    let r = mapping::radius_value(axes[1].count, rg, axes[1].hi, 1.0);
    let mu_s = (0..axes[0].count)
        .map(|i| mapping::sun_value(axes[0].count, rg, rt, axes[0].lo, i as f64))
        .find(|m| (0.2..0.95).contains(m))
        .expect("a sun node between 18° and 78° up");
    let sun = Vec3::new((1.0 - mu_s * mu_s).sqrt() as f32, 0.0, mu_s as f32);
    let camera = Vec3::new(0.0, 0.0, r as f32);
    let (n_end, nd) = (axes[2].count, axes[4].count);
    let k = nd - 2;
    let u = k as f64 / (nd - 1) as f64;
    let d = axes[4].hi * u * u;
    let h = r - rg;
    let h_end = mapping::segment_end_value(n_end, rg, h, d, (n_end / 2) as f64);
    let mu = mapping::segment_mu(rg, h, d, h_end);
    let sin_v = (1.0 - mu * mu).max(0.0).sqrt();
    let target = |cos_phi: f64| {
        let sin_phi = (1.0 - cos_phi * cos_phi).max(0.0).sqrt();
        let v = Vec3::new(
            (sin_v * cos_phi) as f32,
            (sin_v * sin_phi) as f32,
            mu as f32,
        );
        camera + v * d as f32
    };
    let count = axis.count;
    let mut differ = 0;
    for l in 0..count {
        let cos_new = mapping::azimuth_core_value(count, axis.lo, l as f64);
        let cos_old = 1.0 - 2.0 * l as f64 / (count - 1) as f64;
        let a = new.fog(camera, target(cos_new), sun).0;
        let b = old.fog(camera, target(cos_old), sun).0;
        assert!(a.max_element() > 0.0, "node {l}: {a}");
        assert!(
            (a - b).abs().max_element() <= 2e-3 * a.abs().max_element(),
            "node {l}: {a} at cos phi {cos_new} (mapping 14), {b} at {cos_old} (mapping 1)"
        );
        if l > 0 && l + 1 < count {
            let c = old.fog(camera, target(cos_new), sun).0;
            assert!((c.y / a.y - 1.0).abs() > 1e-3, "node {l}: {c} {a}");
            differ += 1;
        }
    }
    assert_eq!(differ, count - 2);
    for (lo, hi) in [(axis.lo, 2.0), (-0.1, 1.005)] {
        let (w, n) = variant(core, lo, hi);
        let refused = refusal(&w, n);
        assert!(
            refused.contains("axis 3") && refused.contains("azimuth core"),
            "lo {lo} hi {hi}: {refused}"
        );
    }
}

fn put_u32(b: &mut [u8], at: usize, v: u32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}
fn put_u64(b: &mut [u8], at: usize, v: u64) {
    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
}
fn put_f64(b: &mut [u8], at: usize, v: f64) {
    b[at..at + 8].copy_from_slice(&v.to_le_bytes());
}

/// A truncated file says it is truncated (the header's promise and the
/// file's length), a file with bytes appended says so, and a flipped bit
/// in the header or the directory says which is damaged, instead of
/// naming whatever field the damage garbled (issue 18: `file_size has the
/// invalid value …`, a flipped `section_count` as "rebake with this
/// version").
#[test]
fn truncated_and_damaged_files_say_so() {
    let (words, n) = tiny();
    let full = skytab::aligned_bytes(words, *n);
    let text = |r: Result<Sky<'_>, LoadError>| r.map(|_| ()).expect_err("refused").to_string();
    let cut = text(Sky::from_bytes(&full[..n - 100]));
    assert!(
        cut.contains("truncated")
            && cut.contains(&n.to_string())
            && cut.contains(&(n - 100).to_string()),
        "{cut}"
    );
    let mut longer = words.clone();
    longer.extend([0u32; 16]);
    let long = text(Sky::from_bytes(skytab::aligned_bytes(&longer, n + 64)));
    assert!(long.contains("64 more"), "{long}");
    // A flipped bit in section_count, in the file size, in the directory.
    let dir = skytab::parse(full).unwrap().header.directory_offset as usize;
    for (at, part) in [(20, "header"), (33, "header"), (dir + 3, "directory")] {
        let (w, m) = edited(|b| b[at] ^= 1);
        let e = text(Sky::from_bytes(skytab::aligned_bytes(&w, m)));
        assert!(e.contains(&format!("{part} is damaged")), "byte {at}: {e}");
    }
}

#[test]
fn hand_made_hostile_headers_give_typed_errors() {
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let dir = parsed.header.directory_offset as usize;
    let entry = move |i: usize| dir + i * layout::ENTRY_SIZE;
    // A sky table's entry (its axes matter to the runtime).
    let sky_i = parsed
        .entries
        .iter()
        .position(|e| e.kind == layout::SectionKind::SkySingle as u32)
        .unwrap();
    let second = entry(sky_i);
    let n = tiny().1;
    type Case = (&'static str, Box<dyn Fn(&mut [u8])>, &'static str);
    let cases: Vec<Case> = vec![
        ("bad magic", Box::new(|b: &mut [u8]| b[0] ^= 1), "magic"),
        (
            "wrong endianness marker",
            Box::new(|b: &mut [u8]| b[8..12].reverse()),
            "endian",
        ),
        (
            "future major version",
            Box::new(|b: &mut [u8]| b[12] = 9),
            "newer",
        ),
        (
            "major version 0",
            Box::new(|b: &mut [u8]| {
                b[12] = 0;
                b[13] = 0
            }),
            "format_major",
        ),
        (
            "header size",
            Box::new(|b: &mut [u8]| put_u32(b, 16, 64)),
            "header_size",
        ),
        (
            "huge section count",
            Box::new(|b: &mut [u8]| put_u32(b, 20, u32::MAX)),
            "section_count",
        ),
        (
            "directory past the end",
            Box::new(|b: &mut [u8]| put_u64(b, 24, u64::MAX - 8)),
            "directory",
        ),
        (
            "directory inside the header",
            Box::new(|b: &mut [u8]| put_u64(b, 24, 8)),
            "directory",
        ),
        (
            "file size",
            Box::new(move |b: &mut [u8]| put_u64(b, 32, n as u64 + 64)),
            "file_size",
        ),
        (
            "unknown flags",
            Box::new(|b: &mut [u8]| put_u64(b, 40, 1 << 63)),
            "flag",
        ),
        (
            "section offset out of range",
            Box::new(move |b: &mut [u8]| put_u64(b, second + 24, (u64::MAX / 2) & !63)),
            "section",
        ),
        (
            "misaligned section offset",
            Box::new(move |b: &mut [u8]| {
                let o = u64::from_le_bytes(b[second + 24..second + 32].try_into().unwrap());
                put_u64(b, second + 24, o + 4)
            }),
            "section",
        ),
        (
            "overlapping sections",
            Box::new(move |b: &mut [u8]| {
                let prev = entry(sky_i - 1);
                let o = b[prev + 24..prev + 32].to_vec();
                b[second + 24..second + 32].copy_from_slice(&o);
            }),
            "section",
        ),
        (
            "zero-sized axis",
            Box::new(move |b: &mut [u8]| put_u32(b, second + 48, 0)),
            "axis",
        ),
        (
            "axis counts whose product overflows",
            Box::new(move |b: &mut [u8]| {
                for a in 0..4 {
                    put_u32(b, second + 48 + 24 * a, 65_536);
                }
            }),
            "axis",
        ),
        (
            "NaN axis range",
            Box::new(move |b: &mut [u8]| put_f64(b, second + 48 + 24 + 8, f64::NAN)),
            "axis",
        ),
        (
            "reversed axis range",
            Box::new(move |b: &mut [u8]| {
                let (lo, hi) = (second + 48 + 24 + 8, second + 48 + 24 + 16);
                let (a, c) = (b[lo..lo + 8].to_vec(), b[hi..hi + 8].to_vec());
                b[lo..lo + 8].copy_from_slice(&c);
                b[hi..hi + 8].copy_from_slice(&a);
            }),
            "axis",
        ),
        (
            "unknown mapping kind",
            Box::new(move |b: &mut [u8]| put_u32(b, second + 52, 999)),
            "mapping",
        ),
        (
            "unknown element type",
            Box::new(move |b: &mut [u8]| {
                b[second + 4] = 77;
                b[second + 5] = 0
            }),
            "element",
        ),
        // The file contract (formats::spec): each names the field, the
        // value found and what the spec wants.
        (
            "a sky table's view axis with another known mapping",
            Box::new(move |b: &mut [u8]| put_u32(b, second + 48 + 2 * 24 + 4, 5)),
            "axis 2 (split view cosine) has mapping code 5, the spec wants 12 (view cosine, horizon split, square root) or 3",
        ),
        (
            "a sky table whose channels are fields",
            Box::new(move |b: &mut [u8]| {
                b[second + 6] = 5;
                b[second + 7] = 0
            }),
            "channel_layout is 5, the spec wants 1 (xyz), 2 (linear srgb) or 3 (spectral)",
        ),
        (
            "a sky table's tag past the constituents",
            Box::new(move |b: &mut [u8]| put_u32(b, second + 16, 4000)),
            "tag is 4000, the spec wants a constituent index below 8",
        ),
        (
            "a sky table's value encoding unknown",
            Box::new(move |b: &mut [u8]| put_u32(b, second + 20, 7)),
            "value_encoding",
        ),
        (
            "f16 tables (not read by this runtime)",
            Box::new(move |b: &mut [u8]| {
                b[second + 4] = 2;
                b[second + 5] = 0
            }),
            "",
        ),
    ];
    let mut count = 0;
    for (name, edit, needle) in &cases {
        let e = open_edited_sealed(|b| edit(b)).expect_err(name);
        let text = e.to_string().to_lowercase();
        assert!(
            text.contains(needle),
            "{name}: `{text}` does not say `{needle}`"
        );
        count += 1;
    }
    // An unknown section kind is skipped (newer minor versions add kinds).
    let unknown = open_edited_sealed(|b| put_u32(b, entry(0), 200));
    assert!(unknown.is_ok(), "{unknown:?}");
    // The layout errors name the section and the byte offsets.
    match open_edited_sealed(|b| put_u64(b, second + 24, (u64::MAX / 2) & !63)) {
        Err(LoadError::Layout {
            error: LayoutError::SectionOutOfRange { section, .. },
            ..
        }) => {
            assert_eq!(section as usize, sky_i)
        }
        other => panic!("{other:?}"),
    }
    eprintln!(
        "hostile headers: {count} cases, all typed errors naming the cause; unknown kinds skipped"
    );
}

mod hostile_floats {
    use super::*;
    use proptest::prelude::*;

    /// Any f32 bit pattern: NaN, ±∞, subnormals, huge and tiny magnitudes.
    fn any_f32() -> impl Strategy<Value = f32> {
        any::<u32>().prop_map(f32::from_bits)
    }

    fn any_vec3() -> impl Strategy<Value = Vec3> {
        (any_f32(), any_f32(), any_f32()).prop_map(|(x, y, z)| Vec3::new(x, y, z))
    }

    /// Ordinary geometry near the planet: positions within 50 km of the
    /// ground (some inside it), arbitrary directions.
    fn near_planet() -> impl Strategy<Value = (Vec3, Vec3, Vec3)> {
        (
            -1.0f32..1.0,
            -1.0f32..1.0,
            -1.0f32..1.0,
            -2000.0f32..50_000.0,
            any_vec3(),
            any_vec3(),
        )
            .prop_map(|(x, y, z, h, v, s)| {
                let n = Vec3::new(x, y, z).normalize_or(Vec3::Z);
                (n * (6_360_000.0 + h), v, s)
            })
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 4000, ..ProptestConfig::default() })]

        #[test]
        fn every_query_is_finite_for_any_floats(p in any_vec3(), v in any_vec3(), s in any_vec3()) {
            let sky = Sky::from_bytes(tiny_bytes()).unwrap();
            check_all(&sky, p, v, s);
        }

        #[test]
        fn every_query_is_finite_near_the_planet((p, v, s) in near_planet()) {
            let sky = Sky::from_bytes(tiny_bytes()).unwrap();
            check_all(&sky, p, v, s);
        }

        #[test]
        fn every_query_on_a_spectral_file_is_finite_for_any_floats(p in any_vec3(), v in any_vec3(), s in any_vec3()) {
            let (w, n) = tiny_spectral();
            let bytes = skytab::aligned_bytes(w, *n);
            let mut buffer = vec![0f32; Sky::expanded_len(bytes).unwrap()];
            let sky = Sky::from_bytes_expanded(bytes, &mut buffer).unwrap();
            check_all(&sky, p, v, s);
            exercise_channels(&sky, p, v, s);
        }

    }

    fn check_all(sky: &Sky<'_>, p: Vec3, v: Vec3, s: Vec3) {
        let finite = |x: Vec3| x.is_finite() && x.cmpge(Vec3::ZERO).all();
        assert!(finite(sky.radiance_xyz(p, v, s)));
        assert!(sky.radiance_srgb(p, v, s).is_finite());
        assert!(sky.luminance(p, v, s).is_finite());
        assert!(finite(sky.sun_disk_xyz(p, v, s)));
        for t in [sky.transmittance(p, v), sky.transmittance_to_top(p, v)] {
            assert!(finite(t) && t.cmple(Vec3::ONE).all(), "{t}");
        }
        let (f, t) = sky.fog(p, v, s);
        assert!(finite(f) && finite(t) && t.cmple(Vec3::ONE).all());
        let (a, b) = sky.irradiance(p, v, s);
        assert!(finite(a) && finite(b));
        assert!(finite(sky.sun_irradiance(p, s)));
        assert!(finite(sky.local_radiance_xyz(p.x, v, s)));
        let mut buffer = vec![0f32; skytables_runtime::sky_lut_len(sky)];
        let lut = skytables_runtime::SkyLut::new(sky, p, s, &mut buffer);
        assert!(finite(lut.radiance_xyz(v)));
        let mut fog_buffer = vec![0f32; skytables_runtime::fog_view_len(sky)];
        let fog_lut = skytables_runtime::FogLut::new(sky, p, s, &mut fog_buffer);
        let (f, t) = fog_lut.fog_xyz(v);
        assert!(finite(f) && finite(t) && t.cmple(Vec3::ONE).all());
    }
}

/// The same inputs give the same bytes (two bakes in one process); the
/// header tells two bakes apart (description hash) and names the tool.
#[test]
fn bakes_are_reproducible_and_distinguishable() {
    let make = |name: &str| {
        let atm = Atmosphere::load(name).unwrap();
        let settings = BakeSettings {
            scene: Scene::default(),
            resolution: {
                let mut r = Resolution::small();
                r.ms.max_order = 2;
                r
            },
            channels: Channels::Xyz,
            storage: Default::default(),
        };
        let b = bake(&atm, &settings, &mut |_| {});
        skytab::encode(&b.sections, &b.description)
    };
    let (a, b, hazy) = (make("earth"), make("earth"), make("earth-hazy"));
    assert!(a == b, "two bakes of the same inputs differ");
    let (wa, wh) = (skytab::aligned_words(&a), skytab::aligned_words(&hazy));
    let sa = Sky::from_bytes(skytab::aligned_bytes(&wa, a.len())).unwrap();
    let sh = Sky::from_bytes(skytab::aligned_bytes(&wh, hazy.len())).unwrap();
    assert_ne!(sa.description_hash(), sh.description_hash());
    let header = layout::parse_header(&a).unwrap();
    let tool = String::from_utf8_lossy(&header.bake_tool_version);
    assert!(tool.starts_with("sky-bake 0."), "{tool}");
    eprintln!(
        "reproducible: {} bytes twice identical; hashes earth {:016x}, earth-hazy {:016x}",
        a.len(),
        sa.description_hash(),
        sh.description_hash()
    );
}

/// Random and mutated atmosphere descriptions never panic the loader, and
/// every rejection names the field (or the TOML line) and the reason.
#[test]
fn mutated_configs_never_panic_and_name_the_field() {
    let base = include_str!("../../docs/examples/example.toml");
    let mut rng = Rng(0x000c_0f16_0000_0003);
    let replacements = [
        "nan",
        "inf",
        "-inf",
        "-1.0",
        "0",
        "1e308",
        "-1e308",
        "1e-320",
        "\"x\"",
        "[]",
        "{}",
        "999999999999999999999",
        "true",
        "[1.0, \"a\"]",
        "",
    ];
    let (mut rejected, mut accepted) = (0usize, 0usize);
    let cases = 3000;
    for _ in 0..cases {
        let mut text = base.to_string();
        for _ in 0..1 + rng.next() % 3 {
            let bytes = text.as_bytes();
            let at = (rng.next() as usize) % bytes.len();
            match rng.next() % 4 {
                // Replace the value after a random '=' on its line.
                0 | 1 => {
                    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
                    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i);
                    if let Some(eq) = text[line_start..line_end].find('=') {
                        let r = replacements[(rng.next() as usize) % replacements.len()];
                        text.replace_range(line_start + eq + 1..line_end, &format!(" {r}"));
                    }
                }
                // Delete a line.
                2 => {
                    let line_start = text[..at].rfind('\n').map_or(0, |i| i + 1);
                    let line_end = text[at..].find('\n').map_or(text.len(), |i| at + i + 1);
                    text.replace_range(line_start..line_end, "");
                }
                // Insert a random printable byte.
                _ => {
                    let c = (b' ' + (rng.next() % 95) as u8) as char;
                    if text.is_char_boundary(at) {
                        text.insert(at, c);
                    }
                }
            }
        }
        let result = std::panic::catch_unwind(|| Atmosphere::from_toml("mutated.toml", &text));
        match result {
            Err(_) => panic!("the loader panicked on:\n{text}"),
            Ok(Ok(_)) => accepted += 1,
            Ok(Err(e)) => {
                rejected += 1;
                let msg = e.to_string();
                assert!(!e.reason.is_empty(), "no reason: {msg}");
                assert!(
                    !e.field.is_empty() || msg.contains("line") || msg.contains("TOML"),
                    "neither a field nor a line: {msg}\n{text}"
                );
            }
        }
    }
    eprintln!(
        "mutated configs: {cases} (rejected with field and reason {rejected}, still valid {accepted})"
    );
}

/// The in-scatter fold (format 1.9, kind 19) is read only beside its
/// column fold and on its bins. The tiny file with kind 19 relabelled to a
/// code this reader does not know (a 1.8 file, as far as the fold goes)
/// opens and composes a long segment's pieces per channel: a segment
/// within one piece answers bit for bit as the 1.9 file does, and
/// segments of two and three pieces toward a sun 1° below the horizon
/// differ (the fold is read) by at most the far pieces' share. With its
/// column fold relabelled, or its bins cut by one, the file is refused by
/// name.
#[test]
fn inscatter_fold_is_read_with_its_column_fold() {
    let parsed = skytab::parse(tiny_bytes()).unwrap();
    let dir = parsed.header.directory_offset as usize;
    let index = |kind: layout::SectionKind| {
        parsed
            .entries
            .iter()
            .position(|e| e.kind == kind as u32)
            .expect("the tiny file has the kind")
    };
    let (fold, column_fold) = (
        index(layout::SectionKind::InscatterFold),
        index(layout::SectionKind::ColumnFold),
    );
    let relabel = |i: usize| sealed(|b| put_u32(b, dir + i * layout::ENTRY_SIZE, 200));
    let (w, n) = relabel(fold);
    let new = Sky::from_bytes(tiny_bytes()).unwrap();
    let old = Sky::from_bytes(skytab::aligned_bytes(&w, n)).expect("a file without the fold opens");
    let aerial = &parsed.entries[aerial_sections(&parsed).1[0].0];
    let piece = aerial.axes[4].hi as f32;
    let rg = new.planet_radius_m();
    let camera = Vec3::new(0.0, 0.0, rg + 2000.0);
    let sun = Vec3::new(1.0, 0.0, -0.0175).normalize();
    let view = Vec3::new(1.0, 0.0, -0.004).normalize();
    let (a, b) = (
        new.fog(camera, camera + view * 0.8 * piece, sun),
        old.fog(camera, camera + view * 0.8 * piece, sun),
    );
    assert_eq!(a, b, "within one piece");
    for pieces in [1.9f32, 2.7] {
        let t = camera + view * pieces * piece;
        let ((a, ta), (b, tb)) = (new.fog(camera, t, sun), old.fog(camera, t, sun));
        let near = new.fog(camera, camera + view * piece, sun).0;
        assert_eq!(
            ta, tb,
            "{pieces} pieces: the transmittance is the columns' either way"
        );
        assert!(
            (a - b).abs().max_element() > 1e-4 * a.max_element(),
            "{pieces} pieces: the fold is not read ({a} with it, {b} without)"
        );
        assert!(
            ((a - b).abs() - (a - near).abs().max(b - near)).max_element()
                <= 1e-6 * a.max_element(),
            "{pieces} pieces: {a} with the fold, {b} without, {near} the first piece"
        );
    }
    let (w, n) = relabel(column_fold);
    let refused = refusal(&w, n);
    assert!(
        refused.contains("in-scatter fold") && refused.contains("without a column fold"),
        "{refused}"
    );
    let e = &parsed.entries[fold];
    let (w, n) = sealed(|b| {
        let at = dir + fold * layout::ENTRY_SIZE;
        put_u32(b, at + 48, e.axes[0].count - 1);
        put_u64(
            b,
            at + 32,
            e.length - 4 * skytables_formats::spec::INSCATTER_FOLD_FIELDS as u64,
        );
    });
    let refused = refusal(&w, n);
    assert!(
        refused.contains("in-scatter fold") && refused.contains("spectral bins"),
        "{refused}"
    );
}
