//! What each scene needs (DESIGN.md: "a bake models no more than its scene
//! needs"). For five scenes — on the ground by day and in twilight, in
//! flight (0–15 km), high (30 km) and in space (the limb) — and six
//! features — ozone, orders beyond 2, ground albedo, multiple scattering at
//! all, spectral folding (against 3 wavelengths) and f32 storage (against
//! f16) — the error caused by leaving the feature out: relative luminance
//! and CIEDE2000 of the tone-mapped sRGB pixel, each scene's views metered
//! like a camera that auto-exposes on its sky. The reference is the full
//! default bake, so the numbers isolate the feature (the tables' own error
//! against the Monte Carlo reference is in docs/accuracy.md).
//!
//! A scene keeps a feature unless leaving it out is invisible (ΔE₀₀ p99
//! below 1, about a just-noticeable difference) *and* small against the
//! tables' own error (luminance p99 below [`DROP_MAX_LUMINANCE_P99`]).
//! [`defaults`] holds the decisions the measured table gives; `sky-bake
//! scenes` re-measures and says whether every decision still holds.

use crate::Atmosphere;
use crate::tables::bake::{BakeSettings, Resolution, Scene, Storage, bake};
use crate::tables::fold::Channels;
use crate::tools::render::tone_map_pixel;
use glam::Vec3;
use serde::Serialize;

/// Luminance p99 (relative) below which a feature may be dropped: a third
/// of the default bake's day median error against the reference (0.7 %).
pub const DROP_MAX_LUMINANCE_P99: f64 = 0.0025;
/// ΔE₀₀ p99 below which leaving a feature out is invisible.
pub const DROP_MAX_DELTA_E_P99: f64 = 1.0;

/// A scene: what its bake covers and where it is probed.
#[derive(Debug, Clone)]
pub struct SceneSpec {
    /// Name (`sky-bake --scene NAME`).
    pub name: &'static str,
    /// One line.
    pub description: &'static str,
    /// Highest viewer altitude the scene's bake covers, m.
    pub max_altitude_m: f64,
    /// Lowest sun elevation it covers, degrees.
    pub min_sun_elevation_deg: f64,
    /// Probe viewer altitudes, m.
    pub altitudes_m: &'static [f64],
    /// Probe sun elevations, degrees.
    pub sun_elevations_deg: &'static [f64],
    /// Views around the planet's limb (space) instead of the whole sky.
    pub limb: bool,
}

/// The five scenes.
pub fn specs() -> Vec<SceneSpec> {
    vec![
        SceneSpec {
            name: "ground-day",
            description: "viewers on the ground (0–2 km), sun above the horizon",
            max_altitude_m: 2_000.0,
            min_sun_elevation_deg: 0.0,
            altitudes_m: &[0.0, 500.0],
            sun_elevations_deg: &[3.0, 10.0, 25.0, 45.0, 70.0, 90.0],
            limb: false,
        },
        SceneSpec {
            name: "ground-twilight",
            description: "viewers on the ground (0–2 km), sun from 5° above the horizon through civil, nautical and astronomical twilight to 18° below it",
            max_altitude_m: 2_000.0,
            min_sun_elevation_deg: -18.0,
            altitudes_m: &[0.0, 500.0],
            sun_elevations_deg: &[-18.0, -15.0, -12.0, -9.0, -6.0, -4.0, -2.0, 0.0, 2.0, 5.0],
            limb: false,
        },
        SceneSpec {
            name: "flight",
            description: "aircraft from the ground to 15 km, sun from 6° below the horizon (civil twilight's end) to the zenith; a lower sun reads as at −6° (bake with --min-sun-elevation-deg -18 to fly into the night)",
            max_altitude_m: 15_000.0,
            min_sun_elevation_deg: -6.0,
            altitudes_m: &[1_000.0, 5_000.0, 10_000.0, 15_000.0],
            sun_elevations_deg: &[-6.0, 0.0, 5.0, 20.0, 45.0, 80.0],
            limb: false,
        },
        SceneSpec {
            name: "high",
            description: "a viewer at 30 km (stratospheric balloon, high-altitude aircraft)",
            max_altitude_m: 30_000.0,
            min_sun_elevation_deg: -18.0,
            altitudes_m: &[30_000.0],
            sun_elevations_deg: &[-18.0, -12.0, -6.0, 0.0, 10.0, 40.0, 80.0],
            limb: false,
        },
        SceneSpec {
            name: "space",
            description: "views from the top of the atmosphere and from orbit: the limb and the ground",
            max_altitude_m: 100_000.0,
            min_sun_elevation_deg: -18.0,
            altitudes_m: &[100_000.0, 400_000.0],
            sun_elevations_deg: &[-18.0, -12.0, -6.0, 0.0, 20.0, 60.0],
            limb: true,
        },
    ]
}

/// A feature a bake may leave out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Feature {
    /// Ozone absorption (the Chappuis band: twilight blue, the limb).
    Ozone,
    /// Scattering orders beyond 2 (the paper's "second order is enough").
    OrdersBeyondTwo,
    /// Light reflected by the ground (albedo 0 without it).
    GroundAlbedo,
    /// Multiple scattering at all (single scattering only).
    MultipleScattering,
    /// The spectrum folded to colour (the bake's 15 bins, against 3
    /// wavelengths, 440, 550 and 680 nm, taken as the channels).
    SpectralFolding,
    /// f32 storage (against f16).
    F32Storage,
}

impl Feature {
    /// Every feature, in table order.
    pub const ALL: [Feature; 6] = [
        Feature::Ozone,
        Feature::OrdersBeyondTwo,
        Feature::GroundAlbedo,
        Feature::MultipleScattering,
        Feature::SpectralFolding,
        Feature::F32Storage,
    ];

    /// Position in [`Feature::ALL`] (and in a `keep` array).
    pub fn index(self) -> usize {
        Feature::ALL.iter().position(|x| *x == self).unwrap_or(0)
    }

    /// Column name.
    pub fn name(self) -> &'static str {
        match self {
            Feature::Ozone => "ozone",
            Feature::OrdersBeyondTwo => "orders > 2",
            Feature::GroundAlbedo => "ground albedo",
            Feature::MultipleScattering => "multiple scattering",
            Feature::SpectralFolding => "spectral folding (vs 3 wavelengths)",
            Feature::F32Storage => "f32 (vs f16)",
        }
    }
}

/// What `sky-bake --scene NAME` bakes: the scene's coverage and the
/// features the table in docs/scenes.md justifies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SceneDefaults {
    /// Coverage.
    pub scene: Scene,
    /// Features kept (`true`) per [`Feature::ALL`].
    pub keep: [bool; 6],
}

impl SceneDefaults {
    /// Whether the scene keeps `f`.
    pub fn keeps(&self, f: Feature) -> bool {
        self.keep[f.index()]
    }
}

/// The decisions of docs/scenes.md per scene (`None`: unknown scene).
/// Order of `keep`: ozone, orders > 2, ground albedo, multiple scattering,
/// spectral folding, f32.
pub fn defaults(name: &str) -> Option<SceneDefaults> {
    let spec = specs().into_iter().find(|s| s.name == name)?;
    let keep = match name {
        "ground-day" => [true, true, true, true, true, false],
        // f32: in twilight to −18° the f16 logarithms' steps show (session
        // 15: luminance p99 0.46–0.62 %, over the 0.25 % rule; ΔE₀₀ p99
        // 0.52, still invisible).
        "ground-twilight" => [true, true, true, true, true, true],
        "flight" => [true, true, true, true, true, false],
        "high" => [true, true, true, true, true, true],
        "space" => [true, true, true, true, true, false],
        _ => return None,
    };
    Some(SceneDefaults {
        scene: Scene {
            max_altitude_m: spec.max_altitude_m,
            min_sun_elevation_deg: spec.min_sun_elevation_deg,
            ..Scene::default()
        },
        keep,
    })
}

/// The atmosphere and settings of a bake that keeps the features `keep`
/// (per [`Feature::ALL`]) of `atmosphere_toml` (named `source`), over
/// `scene`.
pub fn configure(
    source: &str,
    atmosphere_toml: &str,
    scene: Scene,
    keep: [bool; 6],
) -> Result<(Atmosphere, BakeSettings), String> {
    let atm = configure_atmosphere(source, atmosphere_toml, keep)?;
    let has = |f: Feature| keep[f.index()];
    let mut resolution = Resolution::default().fitted(&atm, &scene);
    if !has(Feature::MultipleScattering) {
        resolution.ms.max_order = 1;
    } else if !has(Feature::OrdersBeyondTwo) {
        resolution.ms.max_order = 2;
    }
    let storage = if has(Feature::F32Storage) {
        Storage::F32
    } else {
        Storage::F16
    };
    Ok((
        atm,
        BakeSettings {
            scene,
            resolution,
            channels: Channels::Xyz,
            storage,
        },
    ))
}

/// The atmosphere of `atmosphere_toml` (named `source` in errors) without
/// the atmosphere features `keep` leaves out: ozone (the constituent named
/// "ozone" removed), ground albedo (set to 0), spectral folding (3
/// wavelengths, 440, 550 and 680 nm).
pub fn configure_atmosphere(
    source: &str,
    atmosphere_toml: &str,
    keep: [bool; 6],
) -> Result<Atmosphere, String> {
    let mut cfg =
        crate::physics::config::parse_toml(source, atmosphere_toml).map_err(|e| e.to_string())?;
    let has = |f: Feature| keep[f.index()];
    if !has(Feature::Ozone) {
        cfg.species.retain(|s| s.name != "ozone");
    }
    if !has(Feature::GroundAlbedo) {
        cfg.ground_albedo = crate::physics::config::SpectralConfig::Constant(0.0);
    }
    if !has(Feature::SpectralFolding) {
        cfg.wavelengths_nm =
            crate::physics::config::WavelengthsConfig::List(vec![440.0, 550.0, 680.0]);
    }
    Atmosphere::from_config(source, &cfg).map_err(|e| e.to_string())
}

/// One probe: viewer altitude (m), sun elevation (deg), view zenith and
/// azimuth from the sun's (deg).
#[derive(Debug, Clone, Copy)]
struct Probe {
    altitude_m: f64,
    sun_elevation_deg: f64,
    view_zenith_deg: f64,
    azimuth_deg: f64,
}

fn probes(spec: &SceneSpec, planet_radius_m: f64, top_radius_m: f64) -> Vec<Probe> {
    let mut v = Vec::new();
    let azimuths = [0.0, 30.0, 60.0, 90.0, 135.0, 180.0];
    for &h in spec.altitudes_m {
        let zeniths: Vec<f64> = if spec.limb {
            // Around the ground's limb and the atmosphere's, and the ground.
            let r = planet_radius_m + h;
            let ground_limb = 180.0 - (planet_radius_m / r).asin().to_degrees();
            let top_limb = 180.0 - (top_radius_m / r).min(1.0).asin().to_degrees();
            let mut z: Vec<f64> = [-3.0, -1.0, -0.3, 0.0, 0.3, 1.0, 3.0, 10.0, 30.0]
                .iter()
                .map(|d| ground_limb + d)
                .chain(
                    [0.5, 0.25]
                        .iter()
                        .map(|f| top_limb + f * (ground_limb - top_limb)),
                )
                .filter(|z| *z <= 180.0)
                .collect();
            z.push(180.0);
            z
        } else {
            vec![
                0.0, 20.0, 40.0, 60.0, 75.0, 85.0, 88.0, 89.5, 90.5, 92.0, 100.0, 120.0, 150.0,
                180.0,
            ]
        };
        for &s in spec.sun_elevations_deg {
            for &z in &zeniths {
                for &a in &azimuths {
                    v.push(Probe {
                        altitude_m: h,
                        sun_elevation_deg: s,
                        view_zenith_deg: z,
                        azimuth_deg: a,
                    });
                }
            }
        }
    }
    v
}

/// Linear sRGB answers of a file's tables at the probes.
fn answers(bytes: &[u8], probes: &[Probe]) -> Result<Vec<[f32; 3]>, String> {
    let mut loaded = crate::writers::skytab::Loaded::new(bytes);
    let sky = loaded.sky().map_err(|e| e.to_string())?;
    let rg = sky.planet_radius_m() as f64;
    Ok(probes
        .iter()
        .map(|p| {
            let pos = Vec3::new(0.0, 0.0, (rg + p.altitude_m) as f32);
            let (z, a) = (p.view_zenith_deg.to_radians(), p.azimuth_deg.to_radians());
            let view = Vec3::new(
                (z.sin() * a.cos()) as f32,
                (z.sin() * a.sin()) as f32,
                z.cos() as f32,
            );
            let e = p.sun_elevation_deg.to_radians();
            let sun = Vec3::new(e.cos() as f32, 0.0, e.sin() as f32);
            sky.radiance_srgb(pos, view, sun).to_array()
        })
        .collect())
}

/// Errors of one ablation in one scene.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// Scene name.
    pub scene: String,
    /// Feature left out.
    pub feature: Feature,
    /// Relative luminance error: median.
    pub luminance_median: f64,
    /// p99.
    pub luminance_p99: f64,
    /// ΔE₀₀ of the tone-mapped pixel: median.
    pub delta_e_median: f64,
    /// p99.
    pub delta_e_p99: f64,
    /// Whether the measurement says keep it.
    pub keep: bool,
    /// Whether [`defaults`] keeps it.
    pub default_keeps: bool,
}

/// One scene's own bake (its coverage and defaults) against the full
/// default bake at the scene's probes.
#[derive(Debug, Clone, Serialize)]
pub struct SceneBake {
    /// Scene name.
    pub scene: String,
    /// Bake seconds.
    pub bake_seconds: f64,
    /// File bytes.
    pub bytes: usize,
    /// Luminance error against the full bake: median, p99.
    pub luminance_median: f64,
    /// p99.
    pub luminance_p99: f64,
    /// ΔE₀₀: median, p99.
    pub delta_e_median: f64,
    /// p99.
    pub delta_e_p99: f64,
}

/// The whole measurement in one atmosphere.
#[derive(Debug, Clone, Serialize)]
pub struct Table {
    /// The built-in atmosphere measured (its full default bake is the
    /// reference).
    pub atmosphere: String,
    /// Per scene and feature.
    pub cells: Vec<Cell>,
    /// Per scene, its `--scene` bake.
    pub scene_bakes: Vec<SceneBake>,
    /// Probes per scene.
    pub probes: Vec<(String, usize)>,
}

fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// (luminance median, p99, ΔE median, p99) of `got` against `want` over
/// `probes`, exposure per (altitude, sun) group: 0.4 over the median
/// luminance of `want`'s pixels brighter than 10⁻⁴ of the group's
/// brightest (the render's auto exposure). Relative luminance only where
/// `want` is brighter than 10⁻³ of the group's median (black space is
/// compared by ΔE alone).
fn compare(probes: &[Probe], want: &[[f32; 3]], got: &[[f32; 3]]) -> (f64, f64, f64, f64) {
    let lum = |c: &[f32; 3]| 0.2126 * c[0] as f64 + 0.7152 * c[1] as f64 + 0.0722 * c[2] as f64;
    let mut rel = Vec::new();
    let mut de = Vec::new();
    let mut i = 0;
    while i < probes.len() {
        let key = (probes[i].altitude_m, probes[i].sun_elevation_deg);
        let mut j = i;
        while j < probes.len() && (probes[j].altitude_m, probes[j].sun_elevation_deg) == key {
            j += 1;
        }
        let brightest = want[i..j].iter().map(lum).fold(0.0, f64::max);
        let mut lit: Vec<f64> = want[i..j]
            .iter()
            .map(lum)
            .filter(|&y| y > 1e-4 * brightest)
            .collect();
        let median = percentile(&mut lit, 0.5);
        let exposure = if median > 0.0 { 0.4 / median } else { 1.0 };
        for k in i..j {
            let (yw, yg) = (lum(&want[k]), lum(&got[k]));
            if yw > 1e-3 * median && median > 0.0 {
                rel.push((yg / yw - 1.0).abs());
            }
            let a = tone_map_pixel(want[k], exposure as f32);
            let b = tone_map_pixel(got[k], exposure as f32);
            de.push(crate::tools::delta_e::delta_e_srgb(a, b));
        }
        i = j;
    }
    let (lm, l99) = (percentile(&mut rel, 0.5), percentile(&mut rel, 0.99));
    let (dm, d99) = (percentile(&mut de, 0.5), percentile(&mut de, 0.99));
    (lm, l99, dm, d99)
}

/// The built-in atmospheres `sky-bake scenes` measures: the default and
/// the hazy preset (aerosol optical depth 0.44), where multiple scattering
/// and its higher orders carry most.
pub const ATMOSPHERES: [&str; 2] = ["earth", "earth-hazy"];

/// Measures every scene and feature in the built-in atmosphere `preset`
/// (7 default-resolution bakes), then each scene's `--scene` bake.
/// `progress` gets a line per bake.
pub fn measure(preset: &str, progress: &mut dyn FnMut(&str)) -> Result<Table, String> {
    let earth = crate::physics::config::preset_toml(preset)
        .ok_or(format!("no built-in atmosphere `{preset}`"))?;
    let all = [true; 6];
    let full_scene = Scene::default();
    let (atm, settings) = configure(preset, earth, full_scene, all)?;
    let specs = specs();
    let scene_probes: Vec<Vec<Probe>> = specs
        .iter()
        .map(|s| probes(s, atm.planet_radius_m, atm.top_radius_m))
        .collect();
    progress("full default bake (the reference)");
    let full = crate::tables::bake::encode_baked(&bake(&atm, &settings, &mut |_| {}));
    let full_answers: Vec<Vec<[f32; 3]>> = scene_probes
        .iter()
        .map(|p| answers(&full, p))
        .collect::<Result<_, _>>()?;
    let mut cells = Vec::new();
    for (fi, feature) in Feature::ALL.iter().enumerate() {
        progress(&format!("without {}", feature.name()));
        let mut keep = all;
        keep[fi] = false;
        let (atm, settings) = configure(preset, earth, full_scene, keep)?;
        let bytes = crate::tables::bake::encode_baked(&bake(&atm, &settings, &mut |_| {}));
        for (si, spec) in specs.iter().enumerate() {
            let got = answers(&bytes, &scene_probes[si])?;
            let (lm, l99, dm, d99) = compare(&scene_probes[si], &full_answers[si], &got);
            let keep = !(d99 < DROP_MAX_DELTA_E_P99 && l99 < DROP_MAX_LUMINANCE_P99);
            let default_keeps = defaults(spec.name).map(|d| d.keep[fi]).unwrap_or(true);
            cells.push(Cell {
                scene: spec.name.into(),
                feature: *feature,
                luminance_median: lm,
                luminance_p99: l99,
                delta_e_median: dm,
                delta_e_p99: d99,
                keep,
                default_keeps,
            });
        }
    }
    let mut scene_bakes = Vec::new();
    for (si, spec) in specs.iter().enumerate() {
        progress(&format!("--scene {}", spec.name));
        let d = defaults(spec.name).ok_or("scene without defaults")?;
        let (atm, settings) = configure(preset, earth, d.scene, d.keep)?;
        let t = std::time::Instant::now();
        let bytes = crate::tables::bake::encode_baked(&bake(&atm, &settings, &mut |_| {}));
        let bake_seconds = t.elapsed().as_secs_f64();
        let got = answers(&bytes, &scene_probes[si])?;
        let (lm, l99, dm, d99) = compare(&scene_probes[si], &full_answers[si], &got);
        scene_bakes.push(SceneBake {
            scene: spec.name.into(),
            bake_seconds,
            bytes: bytes.len(),
            luminance_median: lm,
            luminance_p99: l99,
            delta_e_median: dm,
            delta_e_p99: d99,
        });
    }
    Ok(Table {
        atmosphere: preset.to_string(),
        cells,
        scene_bakes,
        probes: specs
            .iter()
            .zip(&scene_probes)
            .map(|(s, p)| (s.name.to_string(), p.len()))
            .collect(),
    })
}

/// The tables as CSV (one row per atmosphere, scene and feature).
pub fn csv(tables: &[Table]) -> String {
    let mut s = String::from(
        "atmosphere,scene,feature_left_out,luminance_median,luminance_p99,delta_e_median,delta_e_p99,measured_keep,default_keeps\n",
    );
    for (t, c) in tables
        .iter()
        .flat_map(|t| t.cells.iter().map(move |c| (t, c)))
    {
        s.push_str(&format!(
            "{},{},{},{:.5},{:.5},{:.3},{:.3},{},{}\n",
            t.atmosphere,
            c.scene,
            c.feature.name(),
            c.luminance_median,
            c.luminance_p99,
            c.delta_e_median,
            c.delta_e_p99,
            c.keep,
            c.default_keeps
        ));
    }
    s
}

/// The table as Markdown: a heading naming the atmosphere, scenes ×
/// features, "luminance p99 · ΔE₀₀ p99", and the decision; then each
/// scene's own bake.
pub fn markdown(t: &Table) -> String {
    let mut s = format!("### {}\n\n", t.atmosphere);
    s.push_str("| scene (probes) |");
    for f in Feature::ALL {
        s.push_str(&format!(" {} |", f.name()));
    }
    s.push_str("\n|---|");
    for _ in Feature::ALL {
        s.push_str("---|");
    }
    s.push('\n');
    for (name, n) in &t.probes {
        s.push_str(&format!("| {name} ({n}) |"));
        for f in Feature::ALL {
            if let Some(c) = t.cells.iter().find(|c| &c.scene == name && c.feature == f) {
                s.push_str(&format!(
                    " {:.2} % · {:.2} → **{}**{} |",
                    100.0 * c.luminance_p99,
                    c.delta_e_p99,
                    if c.keep { "keep" } else { "drop" },
                    if c.keep == c.default_keeps {
                        ""
                    } else {
                        " (default differs!)"
                    }
                ));
            }
        }
        s.push('\n');
    }
    s.push_str(
        "\n| `--scene` | bake s | MiB | luminance median | p99 | ΔE₀₀ median | p99 |\n|---|---:|---:|---:|---:|---:|---:|\n",
    );
    for b in &t.scene_bakes {
        s.push_str(&format!(
            "| {} | {:.1} | {:.1} | {:.2} % | {:.2} % | {:.2} | {:.2} |\n",
            b.scene,
            b.bake_seconds,
            b.bytes as f64 / (1 << 20) as f64,
            100.0 * b.luminance_median,
            100.0 * b.luminance_p99,
            b.delta_e_median,
            b.delta_e_p99
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_scene_has_defaults_and_probes() {
        for s in specs() {
            let d = defaults(s.name).expect("defaults");
            assert_eq!(d.scene.max_altitude_m, s.max_altitude_m);
            assert_eq!(d.scene.min_sun_elevation_deg, s.min_sun_elevation_deg);
            let p = probes(&s, 6_360_000.0, 6_460_000.0);
            assert!(p.len() >= 400, "{}: {} probes", s.name, p.len());
            assert!(p.iter().all(|p| (0.0..=180.0).contains(&p.view_zenith_deg)));
        }
        assert!(defaults("nowhere").is_none());
    }

    #[test]
    fn leaving_features_out_changes_the_atmosphere() {
        let earth = crate::physics::config::preset_toml("earth").unwrap();
        let full = configure_atmosphere("earth", earth, [true; 6]).unwrap();
        assert!(full.species.iter().any(|s| s.name == "ozone"));
        let mut keep = [true; 6];
        keep[0] = false; // ozone
        keep[2] = false; // ground albedo
        keep[4] = false; // spectral folding
        let a = configure_atmosphere("earth", earth, keep).unwrap();
        assert!(!a.species.iter().any(|s| s.name == "ozone"));
        assert!(a.ground_albedo.iter().all(|&x| x == 0.0));
        assert_eq!(a.wavelengths.centers_nm, vec![440.0, 550.0, 680.0]);
        let (_, s) = configure(
            "earth",
            earth,
            Scene::default(),
            [true, false, true, true, true, false],
        )
        .unwrap();
        assert_eq!(s.resolution.ms.max_order, 2);
        assert_eq!(s.storage, Storage::F16);
        let (_, s) = configure(
            "earth",
            earth,
            Scene::default(),
            [true, true, true, false, true, true],
        )
        .unwrap();
        assert_eq!(s.resolution.ms.max_order, 1);
    }

    /// Identical colours give ΔE 0 and luminance error 0 whatever the
    /// exposure grouping; a 10 % darker answer gives 10 %.
    #[test]
    fn compare_measures_what_it_says() {
        let spec = &specs()[0];
        let p = probes(spec, 6_360_000.0, 6_460_000.0);
        let want: Vec<[f32; 3]> = (0..p.len())
            .map(|i| [0.1 + (i % 7) as f32 * 0.01, 0.2, 0.3])
            .collect();
        let (lm, l99, dm, d99) = compare(&p, &want, &want);
        assert_eq!((lm, l99, dm, d99), (0.0, 0.0, 0.0, 0.0));
        let darker: Vec<[f32; 3]> = want.iter().map(|c| c.map(|v| v * 0.9)).collect();
        let (lm, l99, dm, _) = compare(&p, &want, &darker);
        assert!(
            (lm - 0.1).abs() < 1e-5 && (l99 - 0.1).abs() < 1e-5,
            "{lm} {l99}"
        );
        assert!(dm > 1.0, "a 10 % exposure change is visible: {dm}");
    }
}
