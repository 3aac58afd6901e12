//! The stability suite: the places where sky methods are known to fail,
//! each with assertions that can fail — finite, non-negative, continuous
//! between neighbouring queries within a stated slack, monotone where
//! physics is — on small bakes of the default and of stressed atmospheres;
//! and the cases' errors against a stored Monte Carlo reference through
//! the default bake, each within a stated bound
//! (`stability_cases_against_the_reference`, docs/where-methods-fail.md).

mod common;

use glam::Vec3;
use skytables_bake::Atmosphere;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake};
use skytables_bake::tables::fold::Channels;
use skytables_bake::writers::skytab;
use skytables_runtime::Sky;

fn sky() -> Sky<'static> {
    Sky::from_bytes(common::small_bake()).unwrap()
}

/// A small bake of `toml` (an edited preset): (bytes as words, length,
/// order shares).
fn bake_toml(toml: &str) -> (Vec<u32>, usize, Vec<f64>) {
    let atm = Atmosphere::from_toml("stressed", toml).unwrap();
    let settings = BakeSettings {
        scene: Scene::default(),
        resolution: Resolution::small(),
        channels: Channels::Xyz,
        storage: Default::default(),
    };
    let b = bake(&atm, &settings, &mut |_| {});
    let bytes = skytab::encode(&b.sections, &b.description);
    (skytab::aligned_words(&bytes), bytes.len(), b.order_shares)
}

fn earth_toml() -> String {
    skytables_bake::physics::config::preset_toml("earth")
        .unwrap()
        .to_string()
}

fn dir(zenith_deg: f32, azimuth_deg: f32) -> Vec3 {
    let (z, a) = (zenith_deg.to_radians(), azimuth_deg.to_radians());
    Vec3::new(z.sin() * a.cos(), z.sin() * a.sin(), z.cos())
}

fn at(sky: &Sky<'_>, h: f32) -> Vec3 {
    Vec3::new(0.0, 0.0, sky.planet_radius_m() + h)
}

fn ok(v: Vec3) -> bool {
    v.is_finite() && v.cmpge(Vec3::ZERO).all()
}

/// View zenith 89.5°–90.5° in 0.01° steps at 0, 1 and 10 km: finite and
/// non-negative; neighbouring views differ by less than 3 % except across
/// the horizon itself, where sky meets ground (a physical edge; its size
/// is printed).
#[test]
fn horizon_band() {
    let sky = sky();
    let mut worst_smooth = 0f32;
    let mut worst_edge = 0f32;
    for h in [0.0f32, 1000.0, 10_000.0] {
        let p = at(&sky, h);
        let r = sky.planet_radius_m();
        let horizon = 90.0 + (((p.z - r) * (p.z + r)).sqrt() / p.z).asin().to_degrees();
        for sun_zenith in [30.0f32, 80.0] {
            let s = dir(sun_zenith, 0.0);
            let mut prev: Option<(f32, f32)> = None;
            for k in 0..=100 {
                let z = 89.5 + 0.01 * k as f32;
                let l = sky.radiance_xyz(p, dir(z, 60.0), s);
                assert!(ok(l), "h {h} zenith {z}: {l}");
                if let Some((pz, py)) = prev {
                    let jump = (l.y - py).abs() / py.max(l.y).max(1e-9);
                    if (pz - horizon) * (z - horizon) <= 0.0 {
                        worst_edge = worst_edge.max(jump);
                    } else {
                        worst_smooth = worst_smooth.max(jump);
                    }
                }
                prev = Some((z, l.y));
            }
        }
    }
    eprintln!(
        "horizon band: largest step between 0.01° neighbours {:.2} % (at the horizon edge {:.1} %)",
        100.0 * worst_smooth,
        100.0 * worst_edge
    );
    assert!(worst_smooth < 0.03, "{worst_smooth}");
}

/// The sun at and below the horizon, 0.5° up to 18° down in steps of at
/// most 2°, including the planet's shadow: finite, non-negative, and the
/// zenith dims strictly as the sun sinks, down to the tables' lowest sun
/// (−18° since session 15: astronomical twilight's end).
#[test]
fn sun_at_and_below_the_horizon() {
    let sky = sky();
    for h in [0.0f32, 10_000.0] {
        let p = at(&sky, h);
        let mut prev = f32::INFINITY;
        for el in [
            0.5f32, -0.5, -2.0, -3.0, -4.0, -6.0, -8.0, -10.0, -12.0, -14.0, -16.0, -18.0,
        ] {
            let s = dir(90.0 - el, 0.0);
            let zenith = sky.radiance_xyz(p, Vec3::Z, s);
            assert!(ok(zenith));
            assert!(zenith.y < prev, "h {h} sun {el}: {} after {prev}", zenith.y);
            prev = zenith.y;
            for z in [0.0f32, 45.0, 89.0, 91.0, 120.0] {
                for az in [0.0f32, 90.0, 180.0] {
                    assert!(ok(sky.radiance_xyz(p, dir(z, az), s)));
                }
            }
            assert!(ok(sky.sun_irradiance(p, s)));
            if el < -1.0 {
                assert_eq!(sky.sun_irradiance(at(&sky, 0.0), s), Vec3::ZERO);
            }
        }
    }
}

/// Viewers at and above the top looking at the limb: finite; the limb is
/// lit, space above it is dark.
#[test]
fn viewers_at_and_above_the_top() {
    let sky = sky();
    let top = sky.top_radius_m() - sky.planet_radius_m();
    let s = dir(60.0, 0.0);
    for h in [top, top + 1.0, 4.0 * top, 300.0 * top] {
        let p = at(&sky, h);
        let r = p.z;
        // The limb: the ray tangent to 20 km above the ground.
        let tangent = sky.planet_radius_m() + 20_000.0;
        let zen = 180.0 - (tangent / r).asin().to_degrees();
        let limb = sky.radiance_xyz(p, dir(zen, 0.0), s);
        let space = sky.radiance_xyz(p, dir(zen - 20.0, 0.0), s);
        assert!(ok(limb) && ok(space));
        assert!(limb.y > 0.0, "h {h}: limb dark");
        assert!(
            space.y <= 1e-6 * limb.y.max(1e-30) || h <= top + 1.0,
            "h {h}: {space} vs {limb}"
        );
    }
}

/// Exactly at the zenith, the sun has no azimuth: the sky must not depend
/// on the view's azimuth.
#[test]
fn sun_exactly_at_the_zenith() {
    let sky = sky();
    let p = at(&sky, 500.0);
    let base = sky.radiance_xyz(p, dir(50.0, 0.0), Vec3::Z);
    for az in [30.0f32, 95.0, 180.0, 271.0] {
        let l = sky.radiance_xyz(p, dir(50.0, az), Vec3::Z);
        assert!(
            ((l - base).abs().max_element()) <= 1e-4 * base.max_element(),
            "{l} vs {base}"
        );
    }
}

/// Looking exactly along the sun: finite, and the limit of the views
/// around it (within 2 % at 0.05°); with g = 0.99 (a near-delta forward
/// peak) still finite and positive.
#[test]
fn view_along_the_sun_and_a_sharp_forward_peak() {
    let sky = sky();
    let p = at(&sky, 0.0);
    let s = dir(40.0, 10.0);
    let exact = sky.radiance_xyz(p, s, s);
    let near = sky.radiance_xyz(p, dir(40.05, 10.0), s);
    assert!(ok(exact) && ok(near));
    assert!(
        (exact.y - near.y).abs() < 0.02 * exact.y,
        "{exact} vs {near}"
    );
    let toml = earth_toml().replace(
        "phase = { kind = \"cornette-shanks\", g = 0.8 }",
        "phase = { kind = \"henyey-greenstein\", g = 0.99 }",
    );
    let (w, n, _) = bake_toml(&toml);
    let sharp = Sky::from_bytes(skytab::aligned_bytes(&w, n)).unwrap();
    let l = sharp.radiance_xyz(p, s, s);
    let away = sharp.radiance_xyz(p, dir(60.0, 10.0), s);
    assert!(ok(l) && l.y > 0.0 && l.y > away.y, "{l} vs {away}");
    assert!(ok(sharp.sun_disk_xyz(p, s, s)));
}

/// Aerosol ten times the default (where low orders fail) and snow (ground
/// albedo 0.9): finite, and the orders beyond two carry a share the paper's
/// "second order is enough" misses (printed; in haze well above the clear
/// sky's).
#[test]
fn thick_haze_and_snow() {
    let clear = bake_toml(&earth_toml()).2;
    let hazy_toml =
        earth_toml().replace("scattering_per_m = 3.996e-6", "scattering_per_m = 3.996e-5");
    let (w, n, hazy) = bake_toml(&hazy_toml);
    let high = |s: &[f64]| s.iter().skip(2).sum::<f64>() / s.iter().sum::<f64>();
    eprintln!(
        "share of orders ≥ 3: clear {:.1} %, aerosol ×10 {:.1} %",
        100.0 * high(&clear),
        100.0 * high(&hazy)
    );
    // Measured 4.8 % clear, 7.6 % with aerosol ×10.
    assert!(high(&hazy) > 1.3 * high(&clear) && high(&hazy) > 0.05);
    let sky = Sky::from_bytes(skytab::aligned_bytes(&w, n)).unwrap();
    for z in [0.0f32, 60.0, 89.0, 95.0, 150.0] {
        assert!(ok(sky.radiance_xyz(
            at(&sky, 0.0),
            dir(z, 45.0),
            dir(70.0, 0.0)
        )));
    }
    let snow_toml = earth_toml().replace("ground_albedo = 0.1", "ground_albedo = 0.9");
    let (w, n, _) = bake_toml(&snow_toml);
    let snow = Sky::from_bytes(skytab::aligned_bytes(&w, n)).unwrap();
    let base = sky_of_default();
    let down = dir(150.0, 0.0);
    let (a, b) = (
        snow.radiance_xyz(at(&snow, 1000.0), down, dir(40.0, 0.0)),
        base.radiance_xyz(at(&base, 1000.0), down, dir(40.0, 0.0)),
    );
    assert!(ok(a) && a.y > 3.0 * b.y, "snow {a} vs grass {b}");
    // Brighter ground brightens the sky too (more light scattered back up).
    let up = dir(30.0, 90.0);
    assert!(
        snow.radiance_xyz(at(&snow, 0.0), up, dir(40.0, 0.0)).y
            > base.radiance_xyz(at(&base, 0.0), up, dir(40.0, 0.0)).y
    );
}

fn sky_of_default() -> Sky<'static> {
    sky()
}

/// Fog segments of zero length and of 1 000 km; points below the ground
/// and beyond the baked range.
#[test]
fn fog_extremes_and_out_of_range_points() {
    let sky = sky();
    let p = at(&sky, 1000.0);
    let s = dir(40.0, 0.0);
    assert_eq!(sky.fog(p, p, s), (Vec3::ZERO, Vec3::ONE));
    let v = dir(91.0, 20.0);
    let (i100, t100) = sky.fog(p, p + v * 100_000.0, s);
    let (i1000, t1000) = sky.fog(p, p + v * 1_000_000.0, s);
    assert!(ok(i1000) && ok(t1000) && t1000.cmple(Vec3::ONE).all());
    assert!(t1000.cmple(t100 + 1e-6).all(), "{t1000} vs {t100}");
    assert!(ok(i100));
    // Below the ground reads as on it; beyond the baked altitude range
    // reads as at its edge: finite, and equal to the clamped position.
    let r = sky.planet_radius_m();
    let below = Vec3::new(0.0, 0.0, r - 500.0);
    assert_eq!(
        sky.radiance_xyz(below, Vec3::Z, s),
        sky.radiance_xyz(Vec3::new(0.0, 0.0, r), Vec3::Z, s)
    );
    let far = sky.fog(
        Vec3::new(0.0, 0.0, r + 80_000.0),
        Vec3::new(0.0, 5000.0, r + 79_000.0),
        s,
    );
    assert!(ok(far.0) && ok(far.1));
}

/// The default bake of `earth` (baked once for the tests that use it).
fn default_earth() -> Sky<'static> {
    static BAKE: std::sync::OnceLock<(Vec<u32>, usize)> = std::sync::OnceLock::new();
    let (w, n) = BAKE.get_or_init(|| default_resolution_bake(&Atmosphere::load("earth").unwrap()));
    Sky::from_bytes(skytab::aligned_bytes(w, *n)).unwrap()
}

/// A default-resolution bake of `atm` over the default scene, which must
/// converge: (bytes as words, length).
fn default_resolution_bake(atm: &Atmosphere) -> (Vec<u32>, usize) {
    let (words, len, baked_converged) = bake_default_resolution(atm, None);
    assert!(baked_converged.0, "{}: {}", atm.name, baked_converged.1);
    (words, len)
}

/// The default resolution's bake of `atm`, its orders limited to
/// `max_order` if given: the file's aligned words and length, and whether
/// the orders converged (with the convergence and shares, for messages).
fn bake_default_resolution(
    atm: &Atmosphere,
    max_order: Option<u32>,
) -> (Vec<u32>, usize, (bool, String)) {
    let scene = Scene::default();
    let mut resolution = Resolution::default().fitted(atm, &scene);
    if let Some(m) = max_order {
        resolution.ms.max_order = m;
    }
    let settings = BakeSettings {
        scene,
        resolution,
        channels: Channels::Xyz,
        storage: Default::default(),
    };
    let baked = bake(atm, &settings, &mut |_| {});
    let converged = (
        baked.convergence.converged(),
        format!("{:?}, orders {:?}", baked.convergence, baked.order_shares),
    );
    let bytes = skytables_bake::tables::bake::encode_baked(&baked);
    (skytab::aligned_words(&bytes), bytes.len(), converged)
}

/// One probe CSV row (altitude, sun zenith, view zenith, azimuth): its
/// numbers and its geometry.
fn probe_row(line: &str) -> (Vec<f64>, skytables_bake::solvers::probe::ProbeGeometry) {
    let f: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
    let g = skytables_bake::solvers::probe::ProbeGeometry {
        altitude_m: f[0],
        sun_zenith_deg: f[1],
        view_zenith_deg: f[2],
        azimuth_deg: f[3],
    };
    (f, g)
}

/// A relative error `rel` of case `case` at CSV row `line` within its
/// `bound` plus 3 of the reference's relative standard errors `se_rel`.
fn assert_within(case: &str, line: &str, rel: f64, bound: f64, se_rel: f64) {
    assert!(
        rel.abs() <= bound + 3.0 * se_rel,
        "{case} {line}: {:+.2} % beyond {:.0} % + 3 se",
        100.0 * rel,
        100.0 * bound
    );
}

/// Compares `sky` with a stored Monte Carlo reference: `probes` (CSV:
/// altitude, sun zenith, view zenith, azimuth) and `reference` (one
/// `sky-bake probe --json` line per probe). `bound(geometry)` names the
/// case and states its bound; each luminance error must stay within it
/// plus 3 of the reference's standard errors. Every probe must have a
/// reference line.
fn against_reference(
    sky: &Sky<'_>,
    atm: &Atmosphere,
    probes: &str,
    reference: &str,
    bound: &dyn Fn(&[f64]) -> (String, f64),
) {
    let mut rows = 0;
    for (line, json) in probes.lines().skip(1).zip(reference.lines()) {
        let (f, g) = probe_row(line);
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        let geometry = &v["geometry"];
        assert_eq!(geometry["altitude_m"].as_f64(), Some(f[0]), "{line}");
        assert_eq!(geometry["view_zenith_deg"].as_f64(), Some(f[2]), "{line}");
        let want = v["luminance_cd_m2"].as_f64().unwrap();
        let se = v["luminance_std_error_cd_m2"].as_f64().unwrap();
        let (p, d, s) = g.vectors(atm);
        let got = sky.luminance(p.as_vec3(), d.as_vec3(), s.as_vec3()) as f64;
        let rel = got / want - 1.0;
        let (case, bound) = bound(&f);
        eprintln!(
            "{case:<34} {line}: tables {got:.4e} reference {want:.4e} ± {:.2} %: {:+.2} %",
            100.0 * se / want,
            100.0 * rel
        );
        assert_within(&case, line, rel, bound, se / want);
        rows += 1;
    }
    assert_eq!(
        rows,
        probes.lines().count() - 1,
        "every probe has a reference"
    );
}

/// The stability cases against the Monte Carlo reference, through the
/// default bake: the horizon band at 0, 1 and 10 km, the sun at and below
/// the horizon (−0.5° to −10°), views from 100 and 400 km at the limb, the
/// sun at the zenith, views 0.5° and 2° from the sun. The reference is
/// stored (`docs/data/stability-reference.jsonl`, regenerated by
/// `sky-bake probe --method reference --samples 8192 --json --batch
/// docs/data/stability-probes.csv`, the five probes with the sun 3° or
/// more below the horizon at 65 536 paths); each case's luminance error must stay
/// within its stated bound (docs/where-methods-fail.md) plus 3 of the
/// reference's standard errors.
#[test]
fn stability_cases_against_the_reference() {
    let atm = Atmosphere::load("earth").unwrap();
    let sky = default_earth();
    // Stated bounds per case (measured 2026-12-14 with margin; the sun
    // 10° below had 25 % until session 14, while its reference's standard
    // error was 20 %: now 1.7 %, the tables +3.1 %).
    let bound = |f: &[f64]| {
        let (case, bound) = if f[1] > 90.0 {
            ("sun below the horizon", 0.06)
        } else if f[0] >= 100_000.0 {
            ("from space at the limb", 0.05)
        } else if (89.0..=91.0).contains(&f[2]) {
            ("horizon band", 0.04)
        } else {
            ("sun at the zenith / near the sun", 0.02)
        };
        (case.to_string(), bound)
    };
    against_reference(
        &sky,
        &atm,
        include_str!("../../docs/data/stability-probes.csv"),
        include_str!("../../docs/data/stability-reference.jsonl"),
        &bound,
    );
}

/// Twilight to −18° through the default bake against the stored twilight
/// reference (`docs/data/twilight-reference.jsonl`: `sky-bake probe
/// --samples 16384 --seed 1 --json --batch docs/data/twilight-probes.csv`,
/// 34 min; standard errors 0.7 % at −6° and 3.9 % at −18° by median): 80
/// probes, the sun 0 to 18° below the horizon in 2° steps, the ground's
/// zenith and views 60° and 85° from it toward, across and away from the
/// sun, the 10 km horizon toward and away. Each luminance error must stay
/// within its band's stated bound (docs/where-methods-fail.md "Twilight to
/// −18°": the worst measured in session 15, 9.4 %, 9.2 % and 37 %, rounded
/// up) plus 3 reference standard errors.
#[test]
fn twilight_against_the_reference() {
    let atm = Atmosphere::load("earth").unwrap();
    against_reference(
        &default_earth(),
        &atm,
        include_str!("../../docs/data/twilight-probes.csv"),
        include_str!("../../docs/data/twilight-reference.jsonl"),
        &|f: &[f64]| match f[1] - 90.0 {
            d if d < 6.0 => ("twilight, sun 0-6° below".to_string(), 0.10),
            d if d < 12.0 => ("twilight, sun 6-12° below".to_string(), 0.10),
            _ => ("twilight, sun 12-18° below".to_string(), 0.40),
        },
    );
}

/// The low sun from the ground to 100 km (issue 16 item 3) through the
/// default bake against the stored low-sun reference
/// (`docs/data/low-sun-reference.jsonl`: `sky-bake probe --samples 4096
/// --seed 1 --json --batch docs/data/low-sun-probes.csv`, 12 min; standard
/// errors 0.47 % by median, 2.0 % at worst): 195 probes, viewers at 0, 1,
/// 10, 40 and 100 km, the sun 5°, 2° and 0.5° above the horizon and 1° and
/// 2° below, views along the horizontal, 1° below the geometric horizon
/// (3° above the horizontal from the ground) and 30° down, toward, across
/// and away from the sun. Each luminance error must stay within its
/// band's bound (the worst measured in session 16, 4.9 % with the sun up
/// and 9.7 % below, rounded up) plus 3 reference standard errors. The
/// ground's horizon away from a sun 0.5° up was −40 % before the sun axis
/// was measured from the viewer's horizon with a node on it.
#[test]
fn low_sun_against_the_reference() {
    let atm = Atmosphere::load("earth").unwrap();
    against_reference(
        &default_earth(),
        &atm,
        include_str!("../../docs/data/low-sun-probes.csv"),
        include_str!("../../docs/data/low-sun-reference.jsonl"),
        &|f: &[f64]| {
            if f[1] <= 90.0 {
                ("low sun, 0.5-5° up".to_string(), 0.05)
            } else {
                ("low sun, 1-2° below".to_string(), 0.10)
            }
        },
    );
}

/// Thick haze (aerosol × 10), snow (albedo 0.9) and a g = 0.99 forward
/// peak against their Monte Carlo references, through default-resolution
/// bakes of `docs/data/stability-{haze,snow,g099}.toml` (each the earth
/// preset with one change, checked here), references made by
/// `sky-bake probe --method reference --samples 8192 --json --atmosphere
/// docs/data/stability-NAME.toml --batch docs/data/stability-NAME-probes.csv`.
#[test]
fn stressed_atmospheres_against_the_reference() {
    let cases: [(&str, &str, &str, &str, &str, f64); 3] = [
        (
            "haze",
            include_str!("../../docs/data/stability-haze.toml"),
            include_str!("../../docs/data/stability-haze-probes.csv"),
            include_str!("../../docs/data/stability-haze-reference.jsonl"),
            "scattering_per_m = 3.996e-5",
            0.06,
        ),
        (
            "snow",
            include_str!("../../docs/data/stability-snow.toml"),
            include_str!("../../docs/data/stability-snow-probes.csv"),
            include_str!("../../docs/data/stability-snow-reference.jsonl"),
            "ground_albedo = 0.9",
            0.03,
        ),
        (
            "g = 0.99",
            include_str!("../../docs/data/stability-g099.toml"),
            include_str!("../../docs/data/stability-g099-probes.csv"),
            include_str!("../../docs/data/stability-g099-reference.jsonl"),
            "phase = { kind = \"henyey-greenstein\", g = 0.99 }",
            0.05,
        ),
    ];
    for (name, toml, probes, reference, change, bound) in cases {
        // The file is the preset with exactly this change (and its name).
        let body: String = toml
            .lines()
            .skip(2)
            .filter(|l| !l.starts_with("name = "))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(body.contains(change), "{name}");
        let atm = Atmosphere::from_toml(name, toml).unwrap();
        let (w, n) = default_resolution_bake(&atm);
        let sky = Sky::from_bytes(skytab::aligned_bytes(&w, n)).unwrap();
        against_reference(&sky, &atm, probes, reference, &|_| {
            (name.to_string(), bound)
        });
    }
}

/// Aerosol loads (issue 19): the hazy preset (τ₅₅₀ ≈ 0.44) and the hazy
/// aerosol scaled to τ₅₅₀ = 1 and 2 (`docs/data/aerosol-od{1,2}.toml`)
/// against their Monte Carlo references on eight hard geometries
/// (`docs/data/stability-aerosol-probes.csv`: the zenith, the horizon band
/// and views across the sky with the sun 30°–85° from the zenith, a view
/// below the horizon from 1 km, one from 10 km, the sun 6° below the
/// horizon), through default-resolution bakes, which must also converge.
/// References made by `sky-bake probe --threads 1 --samples 8192
/// --atmosphere NAME --batch docs/data/stability-aerosol-probes.csv`.
/// Stated bounds, per load by day (measured 2026-12-17, worst: earth-hazy
/// +5.6 %, τ 1 +3.8 %, τ 2 +8.8 % at the sun 5° up) and 10 % in twilight,
/// where the reference's own standard error is 11–14 % (measured +6, +16,
/// +33 %: the reference does not resolve them; docs/where-methods-fail.md).
/// Before issue 19 the hazy preset's day sky was 6.5 % off in the median.
#[test]
fn aerosol_loads_against_the_reference() {
    let probes = include_str!("../../docs/data/stability-aerosol-probes.csv");
    let od1 = include_str!("../../docs/data/aerosol-od1.toml");
    let od2 = include_str!("../../docs/data/aerosol-od2.toml");
    let cases: [(&str, Atmosphere, &str, f64); 3] = [
        (
            "earth-hazy",
            Atmosphere::load("earth-hazy").unwrap(),
            include_str!("../../docs/data/stability-earth-hazy-reference.jsonl"),
            0.07,
        ),
        (
            "aerosol τ 1",
            Atmosphere::from_toml("aerosol-od1", od1).unwrap(),
            include_str!("../../docs/data/stability-aerosol-od1-reference.jsonl"),
            0.05,
        ),
        (
            "aerosol τ 2",
            Atmosphere::from_toml("aerosol-od2", od2).unwrap(),
            include_str!("../../docs/data/stability-aerosol-od2-reference.jsonl"),
            0.11,
        ),
    ];
    for (name, atm, reference, day) in cases {
        let (w, n) = default_resolution_bake(&atm);
        let sky = Sky::from_bytes(skytab::aligned_bytes(&w, n)).unwrap();
        against_reference(&sky, &atm, probes, reference, &|f| {
            if f[1] > 90.0 {
                (format!("{name}, twilight"), 0.10)
            } else {
                (name.to_string(), day)
            }
        });
        if name == "earth-hazy" {
            hazy_fog_against_the_reference(&sky, &atm);
        }
    }
}

/// `earth-hazy`'s fog on the 90 standard segments
/// (`docs/data/fog-segments.csv`: cameras at 1 and 4 km, ground targets
/// 5–100 km away toward, across and away from a sun 30°, 60° and 80° from
/// the zenith) against `docs/data/fog-segments-earth-hazy-reference.jsonl`
/// (`sky-bake probe-fog --atmosphere earth-hazy --batch
/// docs/data/fog-segments.csv --samples 8192 --seed 1 --json`, 6 min on 2
/// cores; its Y standard error 0.64 % by median, 1.7 % at worst: the
/// 1 024-path reference's 1.7 % median could not judge a 2 % error).
/// Measured 2026-12-25 (session 27, the chords' samples placed along the
/// integrand), in-scatter Y median / p90 / worst 2.42 / 4.19 / −6.7 %, the
/// largest |error| − 3 se 5.3 % (1 km to the ground 5 km away toward a sun
/// 10° up); quadratic chord samples were 3.10 / 5.90 / −7.7 %. Bounds: each
/// row within 6.5 % + 3 se, the median within 3 %.
fn hazy_fog_against_the_reference(sky: &Sky<'_>, atm: &Atmosphere) {
    let segments = include_str!("../../docs/data/fog-segments.csv");
    let reference = include_str!("../../docs/data/fog-segments-earth-hazy-reference.jsonl");
    let mut errors = Vec::new();
    for (line, json) in segments.lines().skip(1).zip(reference.lines()) {
        let (f, g) = common::fog_row(line);
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(v["geometry"]["distance_m"].as_f64(), Some(f[1]), "{line}");
        assert_eq!(v["geometry"]["azimuth_deg"].as_f64(), Some(f[2]), "{line}");
        let (c, t, s) = g.vectors(atm);
        let (inscatter, transmittance) = sky.fog_xyz(c.as_vec3(), t.as_vec3(), s.as_vec3());
        assert!(ok(inscatter) && ok(transmittance), "{line}");
        let want = v["xyz"][1].as_f64().unwrap();
        let se = v["xyz_std_error"][1].as_f64().unwrap() / want;
        let e = inscatter.y as f64 / want - 1.0;
        eprintln!(
            "earth-hazy fog {line}: in-scatter {:+.2} % (reference ± {:.2} %)",
            100.0 * e,
            100.0 * se
        );
        assert_within("earth-hazy fog", line, e, 0.065, se);
        errors.push(e.abs());
    }
    assert_eq!(
        errors.len(),
        segments.lines().count() - 1,
        "every segment has a reference"
    );
    let s = skytables_bake::tools::accuracy::stats(errors);
    eprintln!(
        "earth-hazy fog: median {:.2} %, p99 {:.2} %, worst {:.2} %",
        100.0 * s.median,
        100.0 * s.p99,
        100.0 * s.max
    );
    assert!(
        s.median <= 0.03,
        "earth-hazy fog: median {:.2} %",
        100.0 * s.median
    );
}

/// `earth-hazy`'s tables order by order against the reference's per-order
/// tallies (issue 19's third energy test): at the stability suite's
/// aerosol probes, order 1 is a bake limited to single scattering, order 2
/// the difference of bakes limited to two orders and one, orders ≥ 3 the
/// converged bake less the two-order one; the reference's tallies (orders
/// 1, 2, 3 and 4+ per wavelength, `docs/data/stability-earth-hazy-reference.jsonl`)
/// are folded to luminance with the bake's own ȳ weights. Totals can
/// agree while orders err in opposite directions; this holds each order.
/// The bounds are what the tables achieve (session 10, measured: day
/// orders 1, 2 and ≥ 3 within 6.3, 6.0 and 6.6 %; twilight 6, 3, 13 %
/// against standard errors near 11 %) plus 3 of each order's standard
/// errors (the per-wavelength ones in quadrature: each wavelength's paths
/// are drawn on their own; orders 3 and 4+ added, as they share paths).
#[test]
fn earth_hazy_orders_against_the_reference_tallies() {
    let atm = Atmosphere::load("earth-hazy").unwrap();
    let probes = include_str!("../../docs/data/stability-aerosol-probes.csv");
    let reference = include_str!("../../docs/data/stability-earth-hazy-reference.jsonl");
    let bake_orders = |max_order: u32| {
        let (words, len, _) = bake_default_resolution(&atm, Some(max_order));
        (words, len)
    };
    let (w1, n1) = bake_orders(1);
    let (w2, n2) = bake_orders(2);
    let (wf, nf) = default_resolution_bake(&atm);
    let skies = [
        Sky::from_bytes(skytab::aligned_bytes(&w1, n1)).unwrap(),
        Sky::from_bytes(skytab::aligned_bytes(&w2, n2)).unwrap(),
        Sky::from_bytes(skytab::aligned_bytes(&wf, nf)).unwrap(),
    ];
    let y = &skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths).weights[1];
    let fold = |v: &serde_json::Value| -> Vec<f64> {
        let a = v.as_array().unwrap();
        assert_eq!(a.len(), y.len());
        a.iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let dot = |a: &[f64]| a.iter().zip(y).map(|(a, y)| a * y).sum::<f64>();
    let mut rows = 0;
    for (line, json) in probes.lines().skip(1).zip(reference.lines()) {
        let (f, g) = probe_row(line);
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(
            v["geometry"]["view_zenith_deg"].as_f64(),
            Some(f[2]),
            "{line}"
        );
        // The reference's orders as luminance, by their share of its total.
        let total = dot(&fold(&v["radiance"]));
        let luminance = v["luminance_cd_m2"].as_f64().unwrap();
        let to_cd = luminance / total;
        let order = |k: &str| dot(&fold(&v["orders"][k])) * to_cd;
        // Each wavelength's paths are drawn on their own: its errors add
        // in quadrature.
        let order_se = |k: &str| {
            fold(&v["orders_std_error"][k])
                .iter()
                .zip(y)
                .map(|(s, y)| (s * y).powi(2))
                .sum::<f64>()
                .sqrt()
                * to_cd
        };
        let want = [order("1"), order("2"), order("3") + order("4+")];
        let se = [order_se("1"), order_se("2"), order_se("3") + order_se("4+")];
        let (p, d, s) = g.vectors(&atm);
        let l: Vec<f64> = skies
            .iter()
            .map(|sky| sky.luminance(p.as_vec3(), d.as_vec3(), s.as_vec3()) as f64)
            .collect();
        let got = [l[0], l[1] - l[0], l[2] - l[1]];
        let twilight = f[1] > 90.0;
        let bounds = if twilight {
            [0.10, 0.10, 0.20]
        } else {
            [0.07, 0.07, 0.08]
        };
        for (k, name) in ["order 1", "order 2", "orders ≥ 3"].iter().enumerate() {
            let rel = got[k] / want[k] - 1.0;
            eprintln!(
                "earth-hazy {line} {name:<10}: tables {:.4e} reference {:.4e} ± {:.2} %: {:+.2} %",
                got[k],
                want[k],
                100.0 * se[k] / want[k],
                100.0 * rel
            );
            assert!(
                rel.abs() <= bounds[k] + 3.0 * se[k] / want[k],
                "earth-hazy {line} {name}: {:+.2} % beyond {:.0} % + 3 se",
                100.0 * rel,
                100.0 * bounds[k]
            );
        }
        rows += 1;
    }
    assert_eq!(
        rows,
        probes.lines().count() - 1,
        "every probe has a reference"
    );
}

/// Single-scattering fog over long grazing segments, the tables against the
/// converged quadrature (`probe-fog --method single`, error 1e-6): from a
/// camera at 1 km to the ground 50 and 100 km away, the sun 30° and 60°
/// from the zenith, toward, across and away from it, in the clear and the
/// hazy preset. Before session 11 the aerial tables held the per-metre
/// in-scatter of a ray beyond the ground where it met it, so a segment
/// between a node ray that hits the ground and one that does not grew
/// linearly with its length: at 100 km +17 to +28 % (clear) and +100 to
/// +108 % (`earth-hazy`). With the ray carried on through the air at the
/// ground (and `earth-hazy`'s fog radius axis doubled): −1.5 to −5.9 %
/// (clear), −0.4 to −1.8 % (hazy). Since format 1.8 (session 26) each
/// node is its own chord to its end altitude, integrated with the
/// exponential step weights: −0.3 to −0.9 % (clear), −1.0 to +2.0 %
/// (hazy; the trapezoid on the chords' 8 samples gave +4.9 to +11.4 %).
/// The bound, 4 %, is twice the worst error now.
#[test]
fn long_grazing_fog_segments_against_the_quadrature() {
    for name in ["earth", "earth-hazy"] {
        let atm = Atmosphere::load(name).unwrap();
        let (words, len, _) = bake_default_resolution(&atm, Some(1));
        let sky = Sky::from_bytes(skytab::aligned_bytes(&words, len)).unwrap();
        let fold = skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths);
        let mut worst = 0.0f64;
        for distance_m in [50_000.0, 100_000.0] {
            for sun_zenith_deg in [30.0, 60.0] {
                for azimuth_deg in [0.0, 90.0, 180.0] {
                    let g = skytables_bake::solvers::probe::FogGeometry {
                        camera_altitude_m: 1000.0,
                        distance_m,
                        azimuth_deg,
                        sun_zenith_deg,
                        target_altitude_m: 0.0,
                    };
                    let (want, _) = skytables_bake::solvers::probe::probe_fog(
                        &atm,
                        &g,
                        skytables_bake::solvers::probe::Method::Single,
                        Default::default(),
                    );
                    let want = fold.xyz(&want.radiance)[1];
                    let (c, t, s) = g.vectors(&atm);
                    let (got, _) = sky.fog_xyz(c.as_vec3(), t.as_vec3(), s.as_vec3());
                    let e = got.y as f64 / want - 1.0;
                    eprintln!(
                        "{name}: {distance_m} m, sun zenith {sun_zenith_deg}°, azimuth {azimuth_deg}°: {:+.2} %",
                        100.0 * e
                    );
                    worst = worst.max(e.abs());
                }
            }
        }
        assert!(worst < 0.04, "{name}: worst {:.1} %", 100.0 * worst);
    }
}

/// Fog to the horizon through the default bake against the stored Monte
/// Carlo reference: the 240 long segments of
/// `docs/data/fog-horizon-segments.csv` (cameras 0.3–15 km, ground targets
/// at 0–4 km from 20 km to the geometric horizon, 648 km at most; the sun
/// from 90° to −6° elevation, toward, across and away from it), reference
/// `sky-bake probe-fog --samples 8192 --seed 1 --json --batch
/// docs/data/fog-horizon-segments.csv >
/// docs/data/fog-horizon-reference.jsonl` (15 min on 2 cores; its 36
/// dusk rows made again in session 15 with the twilight estimator; its Y
/// standard error median 0.17 %, p90 1.3 %, worst 2.4 %). Segments longer than the
/// tables' 100 km are read in pieces (`Sky::fog_beyond`). Each in-scatter
/// error must stay within its case's bound plus 3 of the reference's
/// standard errors; the bounds are the worst errors measured on
/// 2026-12-22 (session 13, docs/where-methods-fail.md "Fog at sunset and
/// to the horizon") with a margin, as the largest |error| − 3 se: the clear day
/// within 100 km 3.3 %, beyond it 11.3 %; the sun 5° up to 2° down 23 %;
/// dusk (4°–6° down) 41 % (session 15, the default to −18° against the
/// regenerated dusk rows: 32 %, so its bound went 45 → 35 %; session 16,
/// the multiple table's sun slabs combined geometrically at dusk: 27 %,
/// bound 30 %). Session 26, the aerial tables on the segment-end axis
/// (format 1.8) and their azimuths about a core of 20°: 1.4 %, 3.0 %,
/// 11.8 % and 13.1 %, bounds 2.5, 4.5, 15 and 17 % (were 4, 12, 25 and
/// 30 %). Session 27, the far pieces' in-scatter attenuated bin by bin
/// (format 1.9, the in-scatter fold): 1.4 %, 1.7 %, 7.3 % and 10.8 %,
/// bounds 2.5, 3, 10 and 14 %; then the chords' samples placed along the
/// integrand and the single tables' sun nodes blended by their square
/// roots across the shadow edge: 1.4 %, 1.7 %, 3.1 % and 10.9 %, the low
/// sun's bound 10 → 5 %.
/// The transmittance against the reference's direct integration: within
/// 100 km 1.1 % at worst; beyond, from the pieces' column densities folded
/// per spectral bin (format 1.3; the product of the pieces' channel
/// transmittances was 3.3 % off at worst for T ≥ 0.3, 12 % for T ≥ 0.1
/// and 55 % below, since a colour channel spans wavelengths whose depths
/// differ): 0.48 % for T ≥ 0.3, 1.5 % for T ≥ 0.1 and 3.5 % below.
#[test]
fn fog_to_the_horizon_against_the_reference() {
    let atm = Atmosphere::load("earth").unwrap();
    let sky = default_earth();
    let segments = include_str!("../../docs/data/fog-horizon-segments.csv");
    let reference = include_str!("../../docs/data/fog-horizon-reference.jsonl");
    let (mut rows, mut dark) = (0, 0);
    let mut errors = Vec::new();
    for (line, json) in segments.lines().skip(1).zip(reference.lines()) {
        let (f, g) = common::fog_row(line);
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        assert_eq!(
            v["geometry"]["camera_altitude_m"].as_f64(),
            Some(f[0]),
            "{line}"
        );
        assert_eq!(v["geometry"]["distance_m"].as_f64(), Some(f[1]), "{line}");
        assert_eq!(
            v["geometry"]["sun_zenith_deg"].as_f64(),
            Some(f[3]),
            "{line}"
        );
        let (c, t, s) = g.vectors(&atm);
        let (inscatter, transmittance) = sky.fog_xyz(c.as_vec3(), t.as_vec3(), s.as_vec3());
        assert!(ok(inscatter) && ok(transmittance), "{line}");
        rows += 1;
        let want_t = v["transmittance_xyz"][1].as_f64().unwrap();
        let et = transmittance.y as f64 / want_t - 1.0;
        let far = f[1] > 100_000.0;
        let bound_t = match (far, want_t) {
            (false, _) => 0.015,
            (true, x) if x >= 0.3 => 0.007,
            (true, x) if x >= 0.1 => 0.02,
            _ => 0.05,
        };
        assert!(
            et.abs() <= bound_t,
            "{line}: transmittance {:+.2} % beyond {:.1} %",
            100.0 * et,
            100.0 * bound_t
        );
        let want = v["xyz"][1].as_f64().unwrap();
        let se = v["xyz_std_error"][1].as_f64().unwrap();
        if !(want > 0.0) {
            dark += 1;
            continue;
        }
        let e = inscatter.y as f64 / want - 1.0;
        let (case, bound) = match (f[3], far) {
            (z, false) if z <= 80.0 => ("clear day, to 100 km", 0.025),
            (z, true) if z <= 80.0 => ("clear day, beyond 100 km", 0.03),
            (z, _) if z <= 92.0 => ("sun 5° up to 2° down", 0.05),
            _ => ("dusk, sun 4°-6° down", 0.14),
        };
        eprintln!(
            "{case:<26} {line}: in-scatter {:+.2} % (reference ± {:.2} %), transmittance {:+.2} %",
            100.0 * e,
            100.0 * se / want,
            100.0 * et
        );
        assert_within(case, line, e, bound, se / want);
        errors.push(e.abs());
    }
    assert_eq!(
        rows,
        segments.lines().count() - 1,
        "every segment has a reference"
    );
    let s = skytables_bake::tools::accuracy::stats(errors);
    eprintln!(
        "fog to the horizon: {} segments lit, {dark} dark in the reference: in-scatter median {:.2} %, p99 {:.2} %, worst {:.2} %",
        s.count,
        100.0 * s.median,
        100.0 * s.p99,
        100.0 * s.max
    );
}

/// Fog along rays to the horizon and beyond, read in pieces of the
/// tables' distance (`Sky::fog_beyond`), through the small bake: from
/// cameras at 0.3 to 15 km, along views 0.05° and 1° below each camera's
/// horizon and 2° above it, for the sun from the zenith to 18° below the
/// horizon (in 2° steps from 2° above it), targets every 2 km out to the ground (or 1 200 km): finite,
/// non-negative, the transmittance non-increasing with distance (physics:
/// a longer segment holds more air; to 10⁻⁴ relative), and continuous across every piece
/// boundary (the in-scatter and the transmittance 1 m either side differ
/// by less than 0.1 %). A target above the atmosphere is seen through the
/// whole air column: its transmittance is the ray's transmittance to the
/// top within 4 % (it was 0 when a long segment extrapolated the table's
/// last per-metre depth; 2.7 % measured in Z at 85° from the zenith, where
/// the two pieces' channel transmittances multiply: a channel's
/// sunlight-weighted transmittance is not the product of its pieces',
/// docs/where-methods-fail.md "Fog at sunset and to the horizon").
#[test]
fn fog_to_the_horizon_is_finite_monotone_and_continuous() {
    let sky = sky();
    let rg = sky.planet_radius_m();
    let piece = Scene::default().fog_distance_m as f32;
    let (mut worst_jump, mut checked) = (0f32, 0);
    for h in [300.0f32, 1000.0, 3000.0, 10_000.0, 15_000.0] {
        let c = Vec3::new(0.0, 0.0, rg + h);
        let horizon_deg = 90.0 + (rg / (rg + h)).acos().to_degrees();
        for view_zenith in [horizon_deg + 0.05, horizon_deg + 1.0, 88.0] {
            for sun_zenith in [
                0.0f32, 60.0, 88.0, 90.0, 92.0, 94.0, 96.0, 98.0, 100.0, 102.0, 104.0, 106.0, 108.0,
            ] {
                let v = dir(view_zenith, 30.0);
                let s = dir(sun_zenith, 0.0);
                let ground = {
                    let b = c.dot(v);
                    let disc = b * b - (c.length_squared() - rg * rg);
                    if disc > 0.0 && b < 0.0 {
                        -b - disc.sqrt()
                    } else {
                        1.2e6
                    }
                };
                let mut last_t = Vec3::ONE;
                let mut d = 2000.0f32;
                while d <= ground.min(1.2e6) {
                    let (i, t) = sky.fog(c, c + v * d, s);
                    assert!(
                        ok(i) && ok(t) && t.cmple(Vec3::ONE).all(),
                        "{h} m {view_zenith}° {d} m: {i} {t}"
                    );
                    assert!(
                        // Rounding slack: above the aerial tables a rising
                        // piece's T(q→e) = T_top(q)/T_top(e) reads two
                        // transmittance-table nodes whose f32 interpolation
                        // moves by 10⁻⁵ relative (8·10⁻⁶ measured).
                        t.cmple(last_t * (1.0 + 1e-4) + 1e-7).all(),
                        "{h} m, view {view_zenith}°, sun {sun_zenith}°: transmittance rises at {d} m: {t} after {last_t}"
                    );
                    last_t = t;
                    d += 2000.0;
                    checked += 1;
                }
                let mut edge = piece;
                while edge < ground.min(1.2e6) - 1.0 {
                    let (i0, t0) = sky.fog(c, c + v * (edge - 1.0), s);
                    let (i1, t1) = sky.fog(c, c + v * (edge + 1.0), s);
                    let jump_i = ((i1 - i0).abs() / i0.max(Vec3::splat(1e-12))).max_element();
                    let jump_t = ((t1 - t0).abs() / t0.max(Vec3::splat(1e-12))).max_element();
                    if i0.max_element() > 1e-9 {
                        worst_jump = worst_jump.max(jump_i);
                        assert!(
                            jump_i < 1e-3,
                            "{h} m, view {view_zenith}°, sun {sun_zenith}°: in-scatter jumps {jump_i} at {edge} m"
                        );
                    }
                    assert!(
                        jump_t < 1e-3,
                        "{h} m, view {view_zenith}°: transmittance jumps {jump_t} at {edge} m"
                    );
                    edge += piece;
                }
            }
        }
    }
    eprintln!(
        "fog to the horizon: {checked} segments, worst jump across a piece boundary {:.4} %",
        100.0 * worst_jump
    );
    // A target above the atmosphere: the whole column, not 0.
    let c = Vec3::new(0.0, 0.0, rg + 1000.0);
    for zenith in [0.0f32, 60.0, 85.0] {
        let v = dir(zenith, 0.0);
        let (_, t) = sky.fog(c, c + v * 1.0e7, dir(30.0, 0.0));
        let want = sky.transmittance_to_top(c, v);
        let e = (t / want - Vec3::ONE).abs().max_element();
        eprintln!(
            "target in space, view zenith {zenith}°: {t} against {want}: {:.2} %",
            100.0 * e
        );
        assert!(e < 0.04, "view zenith {zenith}°: {t} against {want}");
    }
}
