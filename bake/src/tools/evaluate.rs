//! Speed against accuracy over bake settings (issue "speed against
//! accuracy"): for each setting, the bake's seconds, the file's bytes, the
//! runtime's nanoseconds per sky query and the error against the stored
//! Monte Carlo reference on the fixed probe set; the Pareto front of error
//! against query time and against bake time. Every setting is measured in
//! the clear default atmosphere and in the hazy preset ([`ATMOSPHERES`]),
//! each against its own stored reference.

use crate::Atmosphere;
use crate::tables::bake::{BakeSettings, Resolution, Scene, bake};
use crate::tables::fold::Channels;
use crate::tools::accuracy::{self, Reference};
use glam::Vec3;
use serde::Serialize;

mod chart;
pub use chart::{png, svg};

/// The atmospheres every setting is measured in: the built-in presets'
/// names. `earth` is the default; `earth-hazy` (aerosol optical depth 0.44
/// at 550 nm) is where multiple scattering carries most and the methods
/// fail first (issue 19).
pub const ATMOSPHERES: [&str; 2] = ["earth", "earth-hazy"];

/// The wavelength line every preset in [`ATMOSPHERES`] has, which the
/// wavelength variants replace.
const PRESET_WAVELENGTHS: &str = "wavelengths_nm = { start = 380.0, end = 780.0, step = 10.0 }";

/// One bake setting.
#[derive(Debug, Clone)]
pub struct Setting {
    /// Short name (the chart's label).
    pub name: String,
    /// What is varied.
    pub family: &'static str,
    /// The TOML line that replaces the preset's `wavelengths_nm` line (the
    /// wavelength variants), or `None` to keep the preset's 41 samples.
    pub wavelengths: Option<&'static str>,
    /// The resolution.
    pub resolution: Resolution,
    /// Storage precision.
    pub storage: crate::tables::bake::Storage,
}

impl Setting {
    /// A setting of `resolution` with the preset's wavelengths and the
    /// default storage.
    fn of(name: impl Into<String>, family: &'static str, resolution: Resolution) -> Self {
        Setting {
            name: name.into(),
            family,
            wavelengths: None,
            resolution,
            storage: Default::default(),
        }
    }

    /// The TOML of the built-in preset `preset` with this setting's
    /// changes to the atmosphere.
    pub fn atmosphere_toml(&self, preset: &str) -> Result<String, String> {
        let toml = crate::physics::config::preset_toml(preset)
            .ok_or(format!("no built-in atmosphere `{preset}`"))?;
        match self.wavelengths {
            None => Ok(toml.to_string()),
            Some(line) if toml.contains(PRESET_WAVELENGTHS) => {
                Ok(toml.replace(PRESET_WAVELENGTHS, line))
            }
            Some(_) => Err(format!(
                "setting {}: the preset `{preset}` has no line `{PRESET_WAVELENGTHS}` to replace",
                self.name
            )),
        }
    }
}

/// One measured point: one setting baked for one atmosphere.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// Setting name.
    pub name: String,
    /// Family.
    pub family: String,
    /// The atmosphere (a name from [`ATMOSPHERES`]); errors are against its
    /// own reference.
    pub atmosphere: String,
    /// Wall seconds of the bake (this machine, all cores).
    pub bake_seconds: f64,
    /// File bytes.
    pub bytes: usize,
    /// Fastest of 9 timings of 100 000 sky queries, ns per query.
    pub query_ns: f64,
    /// Day luminance error: median and p99.
    pub day_median: f64,
    /// Day p99.
    pub day_p99: f64,
    /// Twilight luminance median error.
    pub twilight_median: f64,
    /// Fog in-scatter (Y) median error on the 90 fog segments.
    pub fog_inscatter_median: f64,
    /// Fog transmittance (Y) median error on the same segments.
    pub fog_transmittance_median: f64,
    /// On the Pareto front of (day median error, query time).
    pub front_query: bool,
    /// On the Pareto front of (day median error, bake time).
    pub front_bake: bool,
    /// On the Pareto front of (day p99 error, query time).
    pub front_query_p99: bool,
    /// On the Pareto front of (day p99 error, bake time).
    pub front_bake_p99: bool,
}

/// The settings: sampling directions M = 8, 14, 26, 64; orders 1, 2, 3 and
/// converged; small, default and large tables; 3 wavelengths (as RGB), 15
/// bins (the default) and the atmosphere's 41 samples folded to colour; the
/// sun's columns from the paper's shadow table or a finer (r, μ) table;
/// f16 storage.
pub fn settings() -> Vec<Setting> {
    let d = Resolution::default();
    let mut v = vec![Setting::of("default", "default", d)];
    v.extend(direction_settings(d));
    for o in [1u32, 2, 3] {
        let mut r = d;
        r.ms.max_order = o;
        v.push(Setting::of(format!("orders<={o}"), "orders", r));
    }
    v.push(Setting::of("small", "resolution", Resolution::small()));
    v.push(Setting::of("large", "resolution", Resolution::large()));
    // The default bakes 15 bins of 27 nm; the atmosphere's own 41 samples
    // and 3 wavelengths taken as RGB are the alternatives.
    v.push(Setting {
        wavelengths: Some("wavelengths_nm = [440.0, 550.0, 680.0]"),
        ..Setting::of("3 wavelengths", "wavelengths", d)
    });
    let mut all = d;
    all.spectral_bins = 0;
    v.push(Setting::of("41 wavelengths", "wavelengths", all));
    v.extend(sun_column_settings(d));
    v.push(Setting {
        storage: crate::tables::bake::Storage::F16,
        ..Setting::of("f16", "storage", d)
    });
    v
}

/// The sampling-direction settings from `d`: M = 8 (the paper's, with 8
/// lines per cell: the same 64 lines), 14 and 64.
fn direction_settings(d: Resolution) -> Vec<Setting> {
    [8u32, 14, 64]
        .into_iter()
        .map(|m| {
            let mut r = d;
            r.ms.directions = m;
            if m == 8 {
                // The paper's directions with the same number of lines (64).
                r.ms.lines_per_direction = 8;
                Setting::of("M=8 (paper)", "directions", r)
            } else {
                Setting::of(format!("M={m}"), "directions", r)
            }
        })
        .collect()
}

/// The sun-column settings from `d`: the paper's (r, z) summed shadow
/// table and a (r, μ) table of 256 × 1024.
fn sun_column_settings(d: Resolution) -> Vec<Setting> {
    use crate::tables::bake::SunColumns;
    [
        ("(r, z) shadow table (paper)", SunColumns::ShadowTable),
        (
            "(r, mu) 256x1024",
            SunColumns::RMu {
                radius: 256,
                mu: 1024,
            },
        ),
    ]
    .into_iter()
    .map(|(name, columns)| {
        let mut r = d;
        r.sun_columns = columns;
        Setting::of(name, "sun transmittance", r)
    })
    .collect()
}

/// Nanoseconds per sky radiance query: the fastest of 9 runs of 100 000
/// seeded queries from 0–15 km, random directions and suns (the minimum is
/// the least disturbed by the machine's other tenants).
pub fn query_ns(sky: &skytables_runtime::Sky<'_>) -> f64 {
    let rg = sky.planet_radius_m();
    let mut rng = crate::solvers::rng::Rng::new(0x9e37_79b9_7f4a_7c15, 0, 0);
    let mut next = move || (rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0;
    let n = 100_000;
    let q: Vec<(Vec3, Vec3, Vec3)> = (0..n)
        .map(|_| {
            let p = Vec3::new(0.0, 0.0, rg + 7500.0 * (next() + 1.0));
            let v = Vec3::new(next(), next(), next());
            let s = Vec3::new(next(), next(), next() + 0.3);
            (p, v, s)
        })
        .collect();
    let mut times: Vec<f64> = (0..9)
        .map(|_| {
            let t = std::time::Instant::now();
            let mut acc = 0.0f32;
            for (p, v, s) in &q {
                acc += sky.radiance_xyz(*p, *v, *s).y;
            }
            std::hint::black_box(acc);
            t.elapsed().as_secs_f64() * 1e9 / n as f64
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[0]
}

/// The fog reference: the 90 segments of `docs/data/fog-segments.csv`
/// (cameras at 1 and 4 km, ground targets 5 to 100 km away) with their
/// Monte Carlo in-scatter (Y, 1024 paths per wavelength, seed 1) and
/// directly integrated sunlight-weighted transmittance (Y).
pub struct FogReference {
    /// (camera, target, to_sun), planet-centred, m.
    pub segments: Vec<(Vec3, Vec3, Vec3)>,
    /// In-scattered Y, W m⁻² sr⁻¹.
    pub inscatter_y: Vec<f64>,
    /// Transmittance, Y-weighted by the solar spectrum.
    pub transmittance_y: Vec<f64>,
}

impl FogReference {
    /// Computes it for the atmosphere `atm` (about 35 s on 2 cores for
    /// the default one).
    pub fn compute(atm: &Atmosphere) -> Result<Self, String> {
        let fold = crate::physics::spectrum::ColourFold::new(&atm.wavelengths);
        let sun_y = fold.xyz(&atm.sun_irradiance)[1];
        let text = include_str!("../../../docs/data/fog-segments.csv");
        let settings = crate::solvers::mc::McSettings {
            paths_per_wavelength: 1024,
            seed: 1,
            ..Default::default()
        };
        let mut out = FogReference {
            segments: Vec::new(),
            inscatter_y: Vec::new(),
            transmittance_y: Vec::new(),
        };
        for line in text.lines().skip(1) {
            let f: Vec<f64> = line
                .split(',')
                .map(|x| {
                    x.trim()
                        .parse::<f64>()
                        .map_err(|e| format!("fog-segments.csv: {e}"))
                })
                .collect::<Result<_, _>>()?;
            let g = crate::solvers::probe::FogGeometry {
                camera_altitude_m: f[0],
                distance_m: f[1],
                azimuth_deg: f[2],
                sun_zenith_deg: f[3],
                target_altitude_m: f[4],
            };
            let (r, t) = crate::solvers::probe::probe_fog(
                atm,
                &g,
                crate::solvers::probe::Method::Reference,
                settings,
            );
            let weighted: Vec<f64> = (0..t.len()).map(|w| t[w] * atm.sun_irradiance[w]).collect();
            let (c, tg, s) = g.vectors(atm);
            out.segments.push((c.as_vec3(), tg.as_vec3(), s.as_vec3()));
            out.inscatter_y.push(fold.xyz(&r.radiance)[1]);
            out.transmittance_y.push(fold.xyz(&weighted)[1] / sun_y);
        }
        Ok(out)
    }

    /// (in-scatter median, transmittance median) relative errors of `sky`.
    pub fn errors(&self, sky: &skytables_runtime::Sky<'_>) -> (f64, f64) {
        let mut ei = Vec::new();
        let mut et = Vec::new();
        for (k, &(c, t, s)) in self.segments.iter().enumerate() {
            let (i, tr) = sky.fog_xyz(c, t, s);
            ei.push((i.y as f64 / self.inscatter_y[k] - 1.0).abs());
            et.push((tr.y as f64 / self.transmittance_y[k] - 1.0).abs());
        }
        (accuracy::stats(ei).median, accuracy::stats(et).median)
    }
}

/// One atmosphere's truth: its physics (the preset's 41 wavelengths), the
/// stored Monte Carlo reference on the probe set, and the fog reference.
pub struct Truth {
    /// The preset's name (one of [`ATMOSPHERES`]).
    pub name: &'static str,
    /// The preset as built in.
    pub atmosphere: Atmosphere,
    /// The sky reference on the probe set.
    pub reference: Reference,
    /// The fog reference on the 90 segments.
    pub fog: FogReference,
}

/// The stored sky reference of each of [`ATMOSPHERES`] (260 probes: the
/// probe set at stride 2), built into the binary.
pub fn builtin_reference_csv(atmosphere: &str) -> Option<&'static str> {
    match atmosphere {
        "earth" => Some(include_str!(
            "../../../docs/data/accuracy-probes-default.csv"
        )),
        "earth-hazy" => Some(include_str!(
            "../../../docs/data/accuracy-probes-earth-hazy.csv"
        )),
        _ => None,
    }
}

/// Bakes and measures one setting in `truth`'s atmosphere (with the
/// setting's changes) against its references.
pub fn measure(s: &Setting, truth: &Truth) -> Result<Point, String> {
    let toml = s.atmosphere_toml(truth.name)?;
    let atm = Atmosphere::from_toml(truth.name, &toml).map_err(|e| e.to_string())?;
    // Errors are against the preset's own physics (41 wavelengths): the
    // reference does not change with the setting.
    let (reference, fog) = (&truth.reference, &truth.fog);
    let settings = BakeSettings {
        scene: Scene::default(),
        resolution: s.resolution.fitted(&atm, &Scene::default()),
        channels: Channels::Xyz,
        storage: s.storage,
    };
    // Bake seconds: the fastest of 2 bakes (the machine is shared; the
    // bytes are identical, so the second is only a timing).
    let mut bake_seconds = f64::INFINITY;
    let mut bytes = Vec::new();
    for _ in 0..2 {
        let t = std::time::Instant::now();
        let baked = bake(&atm, &settings, &mut |_| {});
        if let crate::tables::ms::Convergence::Growing { order } = baked.convergence {
            return Err(format!(
                "setting {} in {}: scattering order {order} carries as much light as the one before",
                s.name, truth.name
            ));
        }
        bytes = crate::tables::bake::encode_baked(&baked);
        bake_seconds = bake_seconds.min(t.elapsed().as_secs_f64());
    }
    let tables = crate::tables::eval::TableSky::from_bytes(&bytes).map_err(|e| e.to_string())?;
    let report = accuracy::compare(&truth.atmosphere, &tables, reference);
    let mut loaded = crate::writers::skytab::Loaded::new(&bytes);
    let sky = loaded.sky().map_err(|e| e.to_string())?;
    let (fog_inscatter_median, fog_transmittance_median) = fog.errors(&sky);
    Ok(Point {
        name: s.name.clone(),
        family: s.family.to_string(),
        atmosphere: truth.name.to_string(),
        bake_seconds,
        bytes: bytes.len(),
        query_ns: query_ns(&sky),
        day_median: report.day[0].median,
        day_p99: report.day[0].p99,
        twilight_median: report.twilight[0].median,
        fog_inscatter_median,
        fog_transmittance_median,
        front_query: false,
        front_bake: false,
        front_query_p99: false,
        front_bake_p99: false,
    })
}

/// Marks the Pareto fronts, by day median and by day p99 error (the bake
/// issue's two daytime goals), within each atmosphere: a point is on a
/// front when no other point of its atmosphere has both a lower (or equal)
/// error and a lower (or equal) cost, one strictly, beyond the
/// measurement's resolution (below).
pub fn mark_fronts(points: &mut [Point]) {
    let n = points.len();
    for i in 0..n {
        // Differences within the measurement's resolution are ties: errors
        // within 3 % of each other (the same reference, so paired), query
        // times within 5 % (fastest of 9 runs), bake times within 10 %
        // (fastest of 2 bakes on a shared machine).
        let dominated =
            |error: &dyn Fn(&Point) -> f64, cost: &dyn Fn(&Point) -> f64, slack: f64| {
                let (ei, ci) = (error(&points[i]), cost(&points[i]));
                (0..n).any(|j| {
                    let (ej, cj) = (error(&points[j]), cost(&points[j]));
                    j != i
                        && points[j].atmosphere == points[i].atmosphere
                        && ej <= ei * 1.03
                        && cj <= ci * (1.0 + slack)
                        && (ej < ei / 1.03 || cj < ci / (1.0 + slack))
                })
            };
        let median = |p: &Point| p.day_median;
        let p99 = |p: &Point| p.day_p99;
        let query = |p: &Point| p.query_ns;
        let bake = |p: &Point| p.bake_seconds;
        let fronts = [
            !dominated(&median, &query, 0.05),
            !dominated(&median, &bake, 0.10),
            !dominated(&p99, &query, 0.05),
            !dominated(&p99, &bake, 0.10),
        ];
        let p = &mut points[i];
        [
            p.front_query,
            p.front_bake,
            p.front_query_p99,
            p.front_bake_p99,
        ] = fronts;
    }
}

/// The CSV of the points.
pub fn csv(points: &[Point]) -> String {
    let mut t = String::from(
        "name,family,atmosphere,bake_seconds,bytes,query_ns,day_median_error,day_p99_error,twilight_median_error,fog_inscatter_median_error,fog_transmittance_median_error,front_query,front_bake,front_query_p99,front_bake_p99\n",
    );
    for p in points {
        t.push_str(&format!(
            "{},{},{},{:.2},{},{:.1},{:.5},{:.5},{:.5},{:.5},{:.5},{},{},{},{}\n",
            csv_field(&p.name),
            p.family,
            p.atmosphere,
            p.bake_seconds,
            p.bytes,
            p.query_ns,
            p.day_median,
            p.day_p99,
            p.twilight_median,
            p.fog_inscatter_median,
            p.fog_transmittance_median,
            p.front_query,
            p.front_bake,
            p.front_query_p99,
            p.front_bake_p99
        ));
    }
    t
}

/// A CSV field, quoted when it holds a comma or a quote (RFC 4180).
fn csv_field(t: &str) -> String {
    if t.contains(',') || t.contains('"') {
        format!("\"{}\"", t.replace('"', "\"\""))
    } else {
        t.to_string()
    }
}

/// The fields of one CSV line, RFC 4180 quotes undone.
fn csv_fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// The points of an `evaluation.csv` ([`csv`]'s output), to redraw the
/// chart without measuring again (`sky-bake evaluate --chart-from`).
pub fn points_from_csv(text: &str) -> Result<Vec<Point>, String> {
    let mut lines = text.lines();
    let header = csv_fields(lines.next().ok_or("empty CSV")?);
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or(format!("no `{name}` column"))
    };
    let names = [
        "name",
        "family",
        "atmosphere",
        "bake_seconds",
        "bytes",
        "query_ns",
        "day_median_error",
        "day_p99_error",
        "twilight_median_error",
        "fog_inscatter_median_error",
        "fog_transmittance_median_error",
    ];
    let cols: Vec<usize> = names.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    let mut points = Vec::new();
    for (i, line) in lines.enumerate().filter(|(_, l)| !l.trim().is_empty()) {
        let f = csv_fields(line);
        let text = |k: usize| f.get(cols[k]).cloned().unwrap_or_default();
        let num = |k: usize| {
            text(k)
                .parse::<f64>()
                .map_err(|e| format!("row {}: {}: {e}", i + 2, names[k]))
        };
        points.push(Point {
            name: text(0),
            family: text(1),
            atmosphere: text(2),
            bake_seconds: num(3)?,
            bytes: num(4)? as usize,
            query_ns: num(5)?,
            day_median: num(6)?,
            day_p99: num(7)?,
            twilight_median: num(8)?,
            fog_inscatter_median: num(9)?,
            fog_transmittance_median: num(10)?,
            front_query: false,
            front_bake: false,
            front_query_p99: false,
            front_bake_p99: false,
        });
    }
    mark_fronts(&mut points);
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str, err: f64, q: f64, b: f64) -> Point {
        Point {
            name: name.into(),
            family: "t".into(),
            atmosphere: "earth".into(),
            bake_seconds: b,
            bytes: 1,
            query_ns: q,
            day_median: err,
            day_p99: err,
            twilight_median: err,
            fog_inscatter_median: err,
            fog_transmittance_median: err,
            front_query: false,
            front_bake: false,
            front_query_p99: false,
            front_bake_p99: false,
        }
    }

    #[test]
    fn pareto_fronts_keep_exactly_the_non_dominated_points() {
        let mut pts = vec![
            p("fast-rough", 0.10, 10.0, 1.0),
            p("slow-exact", 0.01, 100.0, 50.0),
            p("dominated", 0.10, 100.0, 50.0),
            p("middle", 0.05, 50.0, 60.0),
        ];
        mark_fronts(&mut pts);
        let q: Vec<bool> = pts.iter().map(|p| p.front_query).collect();
        let b: Vec<bool> = pts.iter().map(|p| p.front_bake).collect();
        assert_eq!(q, [true, true, false, true]);
        // "middle" bakes slower than "slow-exact" and is less exact.
        assert_eq!(b, [true, true, false, false]);
        // A point of another atmosphere is on its own fronts and moves
        // no other point off theirs.
        let mut other = p("hazy-best", 0.001, 1.0, 0.1);
        other.atmosphere = "earth-hazy".into();
        pts.push(other);
        mark_fronts(&mut pts);
        let q: Vec<bool> = pts.iter().map(|p| p.front_query).collect();
        assert_eq!(q, [true, true, false, true, true]);
        pts.pop();
        pts[1].name = "a, \"quoted\" name".into();
        let text = csv(&pts);
        assert_eq!(text.lines().count(), 5);
        // The CSV reads back to the same points and fronts.
        let back = points_from_csv(&text).unwrap();
        assert_eq!(back.len(), pts.len());
        for (a, b) in back.iter().zip(&pts) {
            assert_eq!(
                (&a.name, &a.atmosphere, a.front_query, a.front_bake),
                (&b.name, &b.atmosphere, b.front_query, b.front_bake)
            );
            assert!((a.day_median - b.day_median).abs() < 1e-5);
        }
        pts[1].name = "slow-exact".into();
        assert!(svg(&pts).contains("<polyline"));
        // The PNG needs a system font (like the EXR test needs its reader).
        match png(&pts) {
            Ok(bytes) => assert_eq!(&bytes[1..4], b"PNG"),
            Err(e) => eprintln!("PNG chart not tested: {e}"),
        }
        pts[0].name = "orders<=1".into();
        assert!(svg(&pts).contains("orders&lt;=1") && !svg(&pts).contains("orders<=1"));
    }

    #[test]
    fn the_settings_cover_the_families() {
        let s = settings();
        for fam in [
            "default",
            "directions",
            "orders",
            "resolution",
            "wavelengths",
            "storage",
            "sun transmittance",
        ] {
            assert!(s.iter().any(|x| x.family == fam), "{fam}");
        }
        // The wavelength variants really change the atmosphere.
        let three = s.iter().find(|x| x.name == "3 wavelengths").unwrap();
        for preset in ATMOSPHERES {
            let atm = Atmosphere::from_toml("t", &three.atmosphere_toml(preset).unwrap()).unwrap();
            assert_eq!(atm.wavelengths.len(), 3, "{preset}");
            assert!(builtin_reference_csv(preset).is_some(), "{preset}");
        }
    }
}
