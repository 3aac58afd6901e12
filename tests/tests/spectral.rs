//! Spectral files through the runtime (issue 15, item 3): they open
//! through the expansion buffer, list their channels, answer every query
//! per channel and in colour (folded with the weights the file stores),
//! allocate nothing, answer the per-frame paths as the single calls, agree
//! in colour with an XYZ bake, and a three-wavelength bake agrees with the
//! Monte Carlo reference at those wavelengths.

mod common;
#[path = "common/counting.rs"]
mod counting;

use counting::allocations;
use glam::Vec3;
use skytables_bake::Atmosphere;
use skytables_bake::physics::spectrum::ColourFold;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake, encode_baked};
use skytables_bake::tables::fold::Channels;
use skytables_bake::writers::skytab;
use skytables_runtime::{LoadError, Sky};
use std::sync::OnceLock;

/// A bake's file as aligned words and its length.
type File = (Vec<u32>, usize);

fn bake_file(atm: &Atmosphere, resolution: Resolution, channels: Channels) -> File {
    let settings = BakeSettings {
        scene: Scene::default(),
        resolution,
        channels,
        storage: Default::default(),
    };
    let bytes = encode_baked(&bake(atm, &settings, &mut |_| {}));
    (skytab::aligned_words(&bytes), bytes.len())
}

/// The small spectral bake of `earth`: its 41 wavelength samples, one
/// channel each.
fn small_spectral() -> &'static File {
    static F: OnceLock<File> = OnceLock::new();
    F.get_or_init(|| {
        let atm = Atmosphere::load("earth").unwrap();
        bake_file(&atm, Resolution::small(), Channels::Spectral)
    })
}

/// `file` opened through an expansion buffer of exactly its
/// `expanded_len` (leaked: the tests' files live as long as the binary).
fn open(file: &'static File) -> Sky<'static> {
    let bytes = skytab::aligned_bytes(&file.0, file.1);
    let need = Sky::expanded_len(bytes).unwrap();
    let buffer: &'static mut [f32] = Box::leak(vec![0f32; need].into_boxed_slice());
    Sky::from_bytes_expanded(bytes, buffer).unwrap()
}

fn spectral() -> Sky<'static> {
    static S: OnceLock<Sky<'static>> = OnceLock::new();
    *S.get_or_init(|| open(small_spectral()))
}

fn dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.cos(), z.sin() * a.sin(), z.cos())
}

/// Viewers, views and suns over the day and twilight, on the ground, at
/// 1 and 10 km and in space, views up, across and down.
fn geometries(sky: &Sky<'_>) -> Vec<(Vec3, Vec3, Vec3)> {
    let rg = sky.planet_radius_m();
    let mut out = Vec::new();
    for h in [0.0, 1000.0, 10_000.0, 200_000.0] {
        for sun_zenith in [10.0, 45.0, 80.0, 89.0, 93.0, 97.0] {
            for (view_zenith, azimuth) in [
                (0.0, 0.0),
                (45.0, 30.0),
                (85.0, 0.0),
                (89.5, 150.0),
                (120.0, 90.0),
            ] {
                out.push((
                    Vec3::new(0.0, 0.0, rg + h),
                    dir(view_zenith, azimuth),
                    dir(sun_zenith, 0.0),
                ));
            }
        }
    }
    out
}

fn relative(got: f32, want: f32) -> f32 {
    (got - want).abs() / want.abs().max(1e-30)
}

/// `from_bytes` refuses a spectral file naming the way to open it; the
/// expanding loader opens it into exactly `expanded_len` values (one fewer
/// is refused) without allocating, and it lists its 41 channels with the
/// atmosphere's wavelengths and bins. A colour file has 3 channels and no
/// wavelengths.
#[test]
fn spectral_files_open_and_list_their_channels() {
    let (w, n) = small_spectral();
    let bytes = skytab::aligned_bytes(w, *n);
    let e = Sky::from_bytes(bytes).expect_err("needs a buffer");
    assert!(matches!(e, LoadError::NeedsExpansion { .. }), "{e}");
    assert!(e.to_string().contains("spectral"), "{e}");
    let need = Sky::expanded_len(bytes).unwrap();
    let mut short = vec![0f32; need - 1];
    assert!(matches!(
        Sky::from_bytes_expanded(bytes, &mut short),
        Err(LoadError::NeedsExpansion { needed, .. }) if needed == need
    ));
    let mut buffer = vec![0f32; need];
    let before = allocations();
    let sky = Sky::from_bytes_expanded(bytes, &mut buffer).expect("opens");
    assert_eq!(allocations(), before, "opening allocated");
    assert_eq!(sky.verify(), Ok(()));
    let atm = Atmosphere::load("earth").unwrap();
    let wl = &atm.wavelengths;
    assert_eq!(sky.channel_count(), wl.len());
    for c in 0..wl.len() {
        let (centre, lo, hi) = sky.channel_wavelength_nm(c).unwrap();
        let (want_lo, want_hi) = wl.bin(c);
        assert_eq!(centre, wl.centers_nm[c] as f32);
        assert_eq!((lo, hi), (want_lo as f32, want_hi as f32));
    }
    assert_eq!(sky.channel_wavelength_nm(wl.len()), None);
    let colour = Sky::from_bytes(common::small_bake()).unwrap();
    assert_eq!(colour.channel_count(), 3);
    assert_eq!(colour.channel_wavelength_nm(0), None);
}

/// Every colour answer of a spectral file is the fold of its per-channel
/// answers with the colour-matching functions over the file's bins (the
/// weights the bake folds with, recomputed here): radiances, the sun disk
/// and irradiances Σ_c f̄_c v_c, transmittances sunlight-weighted
/// Σ_c f̄_c E_c T_c / Σ_c f̄_c E_c, to float rounding of 41 terms
/// (2·10⁻⁵ relative, or 10⁻⁷ of the brightest value), for the 41-channel
/// file (regrouped) and the 3-channel one (read in place); and the
/// per-channel calls of a colour file answer its three channels.
#[test]
fn colour_answers_are_the_fold_of_the_channels() {
    let (three_atm, three) = three_wavelengths();
    for (sky, atm) in [
        (spectral(), Atmosphere::load("earth").unwrap()),
        (three, three_atm),
    ] {
        assert_folds(sky, &atm);
    }
    // Fewer outputs than channels: as many as fit.
    let sky = spectral();
    let (p, v, s) = geometries(&sky)[7];
    let mut few = [0f32; 5];
    assert_eq!(sky.radiance_channels(p, v, s, &mut few), 5);
    let mut a = vec![0f32; sky.channel_count()];
    sky.radiance_channels(p, v, s, &mut a);
    assert_eq!(few, a[..5]);
    // A colour file: its three channels.
    let colour = Sky::from_bytes(common::small_bake()).unwrap();
    let mut three = [0f32; 8];
    assert_eq!(colour.radiance_channels(p, v, s, &mut three), 3);
    assert_eq!(three[..3], colour.radiance(p, v, s));
}

/// [`colour_answers_are_the_fold_of_the_channels`] for one spectral file
/// of `atm`'s wavelengths.
fn assert_folds(sky: Sky<'_>, atm: &Atmosphere) {
    let fold = ColourFold::new(&atm.wavelengths);
    let sun: Vec<f64> = atm.sun_irradiance.clone();
    let n = sky.channel_count();
    let fold_plain = |v: &[f32]| -> Vec3 {
        let x: Vec<f64> = v.iter().map(|&x| x as f64).collect();
        let f = fold.xyz(&x);
        Vec3::new(f[0] as f32, f[1] as f32, f[2] as f32)
    };
    let fold_sunlit = |v: &[f32]| -> Vec3 {
        let et: Vec<f64> = v.iter().zip(&sun).map(|(&t, e)| t as f64 * e).collect();
        let (num, den) = (fold.xyz(&et), fold.xyz(&sun));
        Vec3::new(
            (num[0] / den[0]) as f32,
            (num[1] / den[1]) as f32,
            (num[2] / den[2]) as f32,
        )
    };
    let close = |got: Vec3, want: Vec3, what: &str| {
        let scale = want.abs().max_element().max(1e-30);
        for k in 0..3 {
            let ok = relative(got[k], want[k]) < 2e-5 || (got[k] - want[k]).abs() < 1e-7 * scale;
            assert!(ok, "{what}: colour call {got}, fold of the channels {want}");
        }
    };
    let (mut a, mut b) = (vec![0f32; n], vec![0f32; n]);
    for (p, v, s) in geometries(&sky) {
        assert_eq!(sky.radiance_channels(p, v, s, &mut a), n);
        close(sky.radiance_xyz(p, v, s), fold_plain(&a), "radiance");
        assert!(a.iter().all(|x| x.is_finite() && *x >= 0.0), "{a:?}");
        sky.transmittance_channels(p, v, &mut a);
        close(sky.transmittance(p, v), fold_sunlit(&a), "transmittance");
        sky.transmittance_to_top_channels(p, s, &mut a);
        close(
            sky.transmittance_to_top(p, s),
            fold_sunlit(&a),
            "transmittance to the top",
        );
        sky.sun_irradiance_channels(p, s, &mut a);
        close(
            sky.sun_irradiance_xyz(p, s),
            fold_plain(&a),
            "sun irradiance",
        );
        sky.sun_disk_channels(p, s, s, &mut a);
        close(sky.sun_disk_xyz(p, s, s), fold_plain(&a), "sun disk");
        sky.sky_irradiance_channels(p, v, s, &mut a);
        close(
            sky.sky_irradiance(p, v, s),
            fold_plain(&a),
            "sky irradiance",
        );
        let target = p + v * 30_000.0;
        assert_eq!(sky.fog_channels(p, target, s, &mut a, &mut b), n);
        let (i, t) = sky.fog_xyz(p, target, s);
        close(i, fold_plain(&a), "fog in-scatter");
        close(t, fold_sunlit(&b), "fog transmittance");
    }
}

/// The views, LUTs and batches of a spectral file answer through the
/// single calls: the same bits.
#[test]
fn views_luts_and_batches_answer_as_the_single_calls() {
    let sky = spectral();
    let rg = sky.planet_radius_m();
    let views: Vec<Vec3> = (0..19)
        .map(|i| dir(i as f32 * 9.5, i as f32 * 37.0))
        .collect();
    let mut out = vec![Vec3::ZERO; views.len()];
    let mut fog_out = vec![(Vec3::ZERO, Vec3::ZERO); views.len()];
    let mut planes = vec![0f32; skytables_runtime::sky_view_len(&sky)];
    let mut lut = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    for (h, sun_zenith) in [(0.0, 30.0), (3000.0, 88.0), (12_000.0, 95.0)] {
        let p = Vec3::new(0.0, 0.0, rg + h);
        let s = dir(sun_zenith, 0.0);
        let single: Vec<Vec3> = views.iter().map(|v| sky.radiance_xyz(p, *v, s)).collect();
        sky.radiance_xyz_batch(p, &views, s, &mut out);
        assert_eq!(out, single, "radiance batch");
        skytables_runtime::SkyView::new(&sky, p, s, &mut planes)
            .radiance_xyz_batch(&views, &mut out);
        assert_eq!(out, single, "SkyView");
        skytables_runtime::SkyLut::new(&sky, p, s, &mut lut).radiance_xyz_batch(&views, &mut out);
        assert_eq!(out, single, "SkyLut");
        let targets: Vec<Vec3> = views.iter().map(|v| p + *v * 25_000.0).collect();
        let fog: Vec<(Vec3, Vec3)> = targets.iter().map(|t| sky.fog(p, *t, s)).collect();
        sky.fog_batch(p, &targets, s, &mut fog_out);
        assert_eq!(fog_out, fog, "fog batch");
        skytables_runtime::FogView::new(&sky, p, s, &mut fog_planes)
            .fog_batch(&targets, &mut fog_out);
        assert_eq!(fog_out, fog, "FogView");
        let fog_xyz: Vec<(Vec3, Vec3)> = targets.iter().map(|t| sky.fog_xyz(p, *t, s)).collect();
        skytables_runtime::FogLut::new(&sky, p, s, &mut fog_planes)
            .fog_xyz_batch(&targets, &mut fog_out);
        assert_eq!(fog_out, fog_xyz, "FogLut");
        let single_t: Vec<Vec3> = targets
            .iter()
            .map(|t| sky.transmittance_to_top(*t, s))
            .collect();
        sky.transmittance_to_top_batch(&targets, s, &mut out);
        assert_eq!(out, single_t, "transmittance batch");
        let single_e: Vec<Vec3> = targets
            .iter()
            .map(|t| sky.sun_irradiance_xyz(*t, s))
            .collect();
        sky.sun_irradiance_xyz_batch(&targets, s, &mut out);
        assert_eq!(out, single_e, "sun irradiance batch");
    }
}

/// No query on a spectral file allocates, per channel or in colour.
#[test]
fn queries_on_spectral_files_never_allocate() {
    let sky = spectral();
    let n = sky.channel_count();
    let (mut a, mut b) = (vec![0f32; n], vec![0f32; n]);
    let mut planes = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let views: Vec<Vec3> = (0..8)
        .map(|i| dir(i as f32 * 20.0, i as f32 * 45.0))
        .collect();
    let mut out = vec![Vec3::ZERO; views.len()];
    let mut fog_out = vec![(Vec3::ZERO, Vec3::ZERO); views.len()];
    let cases = geometries(&sky);
    let before = allocations();
    let mut acc = 0.0f32;
    for (p, v, s) in &cases {
        let (p, v, s) = (*p, *v, *s);
        acc += sky.radiance_channels(p, v, s, &mut a) as f32 + a[n - 1];
        acc += sky.transmittance_channels(p, v, &mut a) as f32 + a[0];
        acc += sky.transmittance_to_top_channels(p, v, &mut a) as f32;
        acc += sky.sun_irradiance_channels(p, s, &mut a) as f32;
        acc += sky.sun_disk_channels(p, s, s, &mut a) as f32;
        acc += sky.sky_irradiance_channels(p, v, s, &mut a) as f32;
        acc += sky.fog_channels(p, p + v * 9000.0, s, &mut a, &mut b) as f32 + b[3];
        acc += sky.luminance(p, v, s) + sky.irradiance(p, v, s).0.y + sky.fog_xyz(p, p + v, s).0.y;
        acc += sky.irradiance_horizontal(p, s).1.y + sky.sky_irradiance_cells(p, v, s).y;
        sky.radiance_xyz_batch(p, &views, s, &mut out);
        let lut = skytables_runtime::SkyLut::new(&sky, p, s, &mut planes);
        lut.radiance_xyz_batch(&views, &mut out);
        let fog = skytables_runtime::FogLut::new(&sky, p, s, &mut fog_planes);
        fog.fog_xyz_batch(&views, &mut fog_out);
        acc += out[2].y + fog_out[2].0.y;
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(after, before, "queries allocated {} times", after - before);
}

/// The colour of a spectral bake against an XYZ bake of the same
/// resolution, over the geometries above (day and twilight, 0 to 200 km,
/// up, across and down), luminance:
/// - on the same 41 samples, the files differ only in where the fold
///   happens (an XYZ file folds every node, then interpolates; a spectral
///   file interpolates each channel, in log space, then folds): measured
///   median 0.015 %, worst 1.0 % (twilight); bounds 0.1 % and 2 %, the
///   size of the tables' own interpolation error (docs/accuracy.md: day
///   median 0.56 %, twilight 1.55 %);
/// - against the XYZ bake's default 15 bins, they differ as 41 samples
///   and 15 bins do: docs/accuracy.md states both against the reference
///   (day median 0.56 % and 0.63 %, p99 2.82 % and 2.67 %), so their
///   difference is bounded by the sums, 1.19 % and 5.49 % (measured by
///   day over 60 geometries: median 0.12 %, worst 0.43 %).
#[test]
fn spectral_colour_agrees_with_the_xyz_bake() {
    let sky = spectral();
    let same = Sky::from_bytes(common::small_bake()).unwrap();
    static BINS: OnceLock<File> = OnceLock::new();
    let bins = BINS.get_or_init(|| {
        let atm = Atmosphere::load("earth").unwrap();
        let mut r = Resolution::small();
        r.spectral_bins = 15;
        bake_file(&atm, r, Channels::Xyz)
    });
    let bins = Sky::from_bytes(skytab::aligned_bytes(&bins.0, bins.1)).unwrap();
    for (other, what, median_bound, worst_bound, day_only) in [
        (same, "41 samples in XYZ", 1e-3, 2e-2, false),
        (bins, "15 bins in XYZ", 0.0119, 0.0549, true),
    ] {
        let mut errs: Vec<f32> = geometries(&sky)
            .into_iter()
            .filter(|(p, _, s)| !day_only || s.dot(p.normalize()) > 0.05)
            .map(|(p, v, s)| relative(sky.luminance(p, v, s), other.luminance(p, v, s)))
            .collect();
        errs.sort_by(f32::total_cmp);
        let (median, worst) = (errs[errs.len() / 2], errs[errs.len() - 1]);
        eprintln!(
            "spectral (41 channels) against {what}: luminance median {:.3} %, worst {:.3} % over {} geometries",
            100.0 * median,
            100.0 * worst,
            errs.len()
        );
        assert!(
            median <= median_bound && worst <= worst_bound,
            "{what}: {median} {worst}"
        );
    }
}

/// The default-resolution spectral bake of `earth` at three wavelengths
/// (`docs/data/earth-three-wavelengths.toml`: 440, 550 and 680 nm), whose
/// 3 channels are read in place (no regrouping).
fn three_wavelengths() -> (Atmosphere, Sky<'static>) {
    static F: OnceLock<File> = OnceLock::new();
    let toml = include_str!("../../docs/data/earth-three-wavelengths.toml");
    let atm = Atmosphere::from_toml("earth-three-wavelengths", toml).unwrap();
    let file = F.get_or_init(|| {
        let scene = Scene::default();
        bake_file(
            &atm,
            Resolution::default().fitted(&atm, &scene),
            Channels::Spectral,
        )
    });
    let bytes = skytab::aligned_bytes(&file.0, file.1);
    assert_eq!(
        Sky::expanded_len(bytes).unwrap(),
        0,
        "3 channels are read in place"
    );
    (atm, Sky::from_bytes(bytes).unwrap())
}

/// A three-wavelength spectral bake, channel by channel, against the
/// Monte Carlo reference at those wavelengths (`sky-bake probe --method
/// reference --samples 262144 --json --atmosphere
/// docs/data/earth-three-wavelengths.toml --batch
/// docs/data/spectral-three-probes.csv`, stored): the day sky on the
/// ground (measured within 0.35 %; bound 1 %), twilight with the sun 2°
/// and 4° below the horizon (2.4 %; bound 4 %), views across from 10 km
/// (1.3 %; bound 2.5 %) and down from 10 km (1.2 %; bound 2.5 %), each
/// plus 3 of the reference's standard errors at that wavelength; and
/// the fog from 1 and 4 km to the ground 10–50 km away (`sky-bake
/// probe-fog ... --samples 65536 --batch docs/data/spectral-three-fog.csv`):
/// in-scatter (measured −1.0 to −3.8 %; bound 5 %, the clear fog's
/// median against the Monte Carlo being 1.7 % and its worst 12 % on long
/// grazing segments, docs/accuracy.md) and transmittance against the
/// reference's quadrature (measured 0.33 % at worst, at 440 nm over 50 km;
/// bound 0.5 %).
#[test]
fn a_three_wavelength_bake_against_the_reference_per_channel() {
    let (atm, sky) = three_wavelengths();
    assert_eq!(sky.channel_count(), 3);
    for (c, w) in [440.0, 550.0, 680.0].into_iter().enumerate() {
        assert_eq!(sky.channel_wavelength_nm(c).unwrap().0, w);
    }
    let probes = include_str!("../../docs/data/spectral-three-probes.csv");
    let reference = include_str!("../../docs/data/spectral-three-reference.jsonl");
    let mut rows = 0;
    for (line, json) in probes.lines().skip(1).zip(reference.lines()) {
        let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let g = skytables_bake::solvers::probe::ProbeGeometry {
            altitude_m: f[0],
            sun_zenith_deg: f[1],
            view_zenith_deg: f[2],
            azimuth_deg: f[3],
        };
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(
            v["geometry"]["sun_zenith_deg"].as_f64(),
            Some(f[1]),
            "{line}"
        );
        assert_eq!(
            v["geometry"]["view_zenith_deg"].as_f64(),
            Some(f[2]),
            "{line}"
        );
        let (case, bound) = match (f[0], f[1], f[2]) {
            (_, z, _) if z > 90.0 => ("twilight", 0.04),
            (h, _, _) if h < 1.0 => ("day, ground", 0.01),
            (_, _, view) if view > 90.0 => ("down from 10 km", 0.025),
            _ => ("across from 10 km", 0.025),
        };
        let (p, d, s) = g.vectors(&atm);
        let mut got = [0f32; 3];
        sky.radiance_channels(p.as_vec3(), d.as_vec3(), s.as_vec3(), &mut got);
        check_channels(&v, "radiance", &got, case, line, bound);
        rows += 1;
    }
    assert_eq!(
        rows,
        probes.lines().count() - 1,
        "every probe has a reference"
    );
    let segments = include_str!("../../docs/data/spectral-three-fog.csv");
    let reference = include_str!("../../docs/data/spectral-three-fog-reference.jsonl");
    let mut rows = 0;
    for (line, json) in segments.lines().skip(1).zip(reference.lines()) {
        let (f, g) = common::fog_row(line);
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(v["geometry"]["distance_m"].as_f64(), Some(f[1]), "{line}");
        let (camera, target, s) = g.vectors(&atm);
        let (mut inscatter, mut transmittance) = ([0f32; 3], [0f32; 3]);
        sky.fog_channels(
            camera.as_vec3(),
            target.as_vec3(),
            s.as_vec3(),
            &mut inscatter,
            &mut transmittance,
        );
        check_channels(&v, "inscatter", &inscatter, "fog in-scatter", line, 0.05);
        for (c, got) in transmittance.iter().enumerate() {
            let want = v["transmittance"][c].as_f64().unwrap();
            let rel = *got as f64 / want - 1.0;
            eprintln!(
                "fog transmittance {line} channel {c}: {got:.5} reference {want:.5}: {:+.3} %",
                100.0 * rel
            );
            assert!(
                rel.abs() <= 0.005,
                "fog transmittance {line} channel {c}: {:+.3} %",
                100.0 * rel
            );
        }
        rows += 1;
    }
    assert_eq!(
        rows,
        segments.lines().count() - 1,
        "every segment has a reference"
    );
}

/// Each channel of `got` against the reference's `field` at that
/// wavelength: within `bound` plus 3 of its standard errors.
fn check_channels(
    v: &serde_json::Value,
    field: &str,
    got: &[f32; 3],
    case: &str,
    line: &str,
    bound: f64,
) {
    for (c, got) in got.iter().enumerate() {
        let want = v[field][c].as_f64().unwrap();
        let se = v["std_error"][c].as_f64().unwrap() / want;
        let rel = *got as f64 / want - 1.0;
        eprintln!(
            "{case:<18} {line} {:.0} nm: tables {got:.5e} reference {want:.5e} ± {:.2} %: {:+.2} %",
            v["wavelengths_nm"][c].as_f64().unwrap(),
            100.0 * se,
            100.0 * rel
        );
        assert!(
            rel.abs() <= bound + 3.0 * se,
            "{case} {line} channel {c}: {:+.2} % beyond {:.1} % + 3 se",
            100.0 * rel,
            100.0 * bound
        );
    }
}
