//! Speed against accuracy over bake settings (issue "speed against
//! accuracy"): for each setting, the bake's seconds, the file's bytes, the
//! runtime's nanoseconds per sky query and the error against the stored
//! Monte Carlo reference on the fixed probe set; the Pareto front of error
//! against query time and against bake time.

use crate::Atmosphere;
use crate::accuracy::{self, Reference};
use crate::tables::bake::{BakeSettings, Resolution, Scene, bake};
use crate::tables::fold::Channels;
use glam::Vec3;
use serde::Serialize;

/// One bake setting.
#[derive(Debug, Clone)]
pub struct Setting {
    /// Short name (the chart's label).
    pub name: String,
    /// What is varied.
    pub family: &'static str,
    /// The atmosphere's TOML (the wavelength variants change it).
    pub atmosphere_toml: String,
    /// The resolution.
    pub resolution: Resolution,
    /// Storage precision.
    pub storage: crate::tables::bake::Storage,
}

/// One measured point.
#[derive(Debug, Clone, Serialize)]
pub struct Point {
    /// Setting name.
    pub name: String,
    /// Family.
    pub family: String,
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
/// bins (the default) and the atmosphere's 41 samples folded to colour.
pub fn settings() -> Vec<Setting> {
    let earth = crate::config::preset_toml("earth")
        .unwrap_or_default()
        .to_string();
    let d = Resolution::default();
    let mut v = vec![Setting {
        name: "default".into(),
        family: "default",
        atmosphere_toml: earth.clone(),
        resolution: d,
        storage: Default::default(),
    }];
    for m in [8u32, 14, 64] {
        let mut r = d;
        r.ms.directions = m;
        if m == 8 {
            // The paper's directions with the same number of lines (64).
            r.ms.lines_per_direction = 8;
        }
        v.push(Setting {
            name: if m == 8 {
                "M=8 (paper)".into()
            } else {
                format!("M={m}")
            },
            family: "directions",
            atmosphere_toml: earth.clone(),
            resolution: r,
            storage: Default::default(),
        });
    }
    for o in [1u32, 2, 3] {
        let mut r = d;
        r.ms.max_order = o;
        v.push(Setting {
            name: format!("orders<={o}"),
            family: "orders",
            atmosphere_toml: earth.clone(),
            resolution: r,
            storage: Default::default(),
        });
    }
    for (name, r) in [
        ("small", Resolution::small()),
        ("large", Resolution::large()),
    ] {
        v.push(Setting {
            name: name.into(),
            family: "resolution",
            atmosphere_toml: earth.clone(),
            resolution: r,
            storage: Default::default(),
        });
    }
    // The default bakes 15 bins of 27 nm; the atmosphere's own 41 samples
    // and 3 wavelengths taken as RGB are the alternatives.
    v.push(Setting {
        name: "3 wavelengths".into(),
        family: "wavelengths",
        atmosphere_toml: earth.replace(
            "wavelengths_nm = { start = 380.0, end = 780.0, step = 10.0 }",
            "wavelengths_nm = [440.0, 550.0, 680.0]",
        ),
        resolution: d,
        storage: Default::default(),
    });
    let mut all = d;
    all.spectral_bins = 0;
    v.push(Setting {
        name: "41 wavelengths".into(),
        family: "wavelengths",
        atmosphere_toml: earth.clone(),
        resolution: all,
        storage: Default::default(),
    });
    for (name, columns) in [
        (
            "(r, z) shadow table (paper)",
            crate::tables::bake::SunColumns::ShadowTable,
        ),
        (
            "(r, mu) 256x1024",
            crate::tables::bake::SunColumns::RMu {
                radius: 256,
                mu: 1024,
            },
        ),
    ] {
        let mut r = d;
        r.sun_columns = columns;
        v.push(Setting {
            name: name.into(),
            family: "sun transmittance",
            atmosphere_toml: earth.clone(),
            resolution: r,
            storage: Default::default(),
        });
    }
    v.push(Setting {
        name: "f16".into(),
        family: "storage",
        atmosphere_toml: earth.clone(),
        resolution: d,
        storage: crate::tables::bake::Storage::F16,
    });
    v
}

/// Nanoseconds per sky radiance query: the fastest of 9 runs of 100 000
/// seeded queries from 0–15 km, random directions and suns (the minimum is
/// the least disturbed by the machine's other tenants).
pub fn query_ns(sky: &skytables_runtime::Sky<'_>) -> f64 {
    let rg = sky.planet_radius_m();
    let mut rng = crate::rng::Rng::new(0x9e37_79b9_7f4a_7c15, 0, 0);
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
    /// Computes it for the default atmosphere (about 35 s on 2 cores).
    pub fn compute() -> Result<Self, String> {
        let atm = Atmosphere::load("earth").map_err(|e| e.to_string())?;
        let fold = crate::spectrum::ColourFold::new(&atm.wavelengths);
        let sun_y = fold.xyz(&atm.sun_irradiance)[1];
        let text = include_str!("../../docs/data/fog-segments.csv");
        let settings = crate::mc::McSettings {
            paths_per_wavelength: 1024,
            seed: 1,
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
            let g = crate::probe::FogGeometry {
                camera_altitude_m: f[0],
                distance_m: f[1],
                azimuth_deg: f[2],
                sun_zenith_deg: f[3],
                target_altitude_m: f[4],
            };
            let (r, t) =
                crate::probe::probe_fog(&atm, &g, crate::probe::Method::Reference, settings);
            let weighted: Vec<f64> = (0..t.len()).map(|w| t[w] * atm.sun_irradiance[w]).collect();
            let (c, tg, s) = g.vectors(&atm);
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

/// Bakes and measures one setting against `reference` and `fog`.
pub fn measure(s: &Setting, reference: &Reference, fog: &FogReference) -> Result<Point, String> {
    let atm = Atmosphere::from_toml(&s.name, &s.atmosphere_toml).map_err(|e| e.to_string())?;
    // Errors are against the default atmosphere's physics (41 wavelengths):
    // the reference does not change with the setting.
    let truth = Atmosphere::load("earth").map_err(|e| e.to_string())?;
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
        bytes = crate::skytab::encode_baked(&baked);
        bake_seconds = bake_seconds.min(t.elapsed().as_secs_f64());
    }
    let tables = crate::tables::eval::TableSky::from_bytes(&bytes).map_err(|e| e.to_string())?;
    let report = accuracy::compare(&truth, &tables, reference);
    let mut loaded = crate::skytab::Loaded::new(&bytes);
    let sky = loaded.sky().map_err(|e| e.to_string())?;
    let (fog_inscatter_median, fog_transmittance_median) = fog.errors(&sky);
    Ok(Point {
        name: s.name.clone(),
        family: s.family.to_string(),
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
/// issue's two daytime goals): a point is on a front when no other point has
/// both a lower (or equal) error and a lower (or equal) cost, one strictly,
/// beyond the measurement's resolution (below).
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

/// Escapes text for SVG.
fn xml_escape(t: &str) -> String {
    t.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The CSV of the points.
pub fn csv(points: &[Point]) -> String {
    let mut t = String::from(
        "name,family,bake_seconds,bytes,query_ns,day_median_error,day_p99_error,twilight_median_error,fog_inscatter_median_error,fog_transmittance_median_error,front_query,front_bake,front_query_p99,front_bake_p99\n",
    );
    for p in points {
        t.push_str(&format!(
            "{},{},{:.2},{},{:.1},{:.5},{:.5},{:.5},{:.5},{:.5},{},{},{},{}\n",
            p.name,
            p.family,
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

/// The chart as SVG: day median error (log) against query time (left) and
/// against bake time (right), one labelled point per setting, the Pareto
/// front drawn. Written by hand (a few lines of SVG, no font needed); the
/// PNG copy ([`png`]) is drawn with plotters.
pub fn svg(points: &[Point]) -> String {
    let (w, h, pad) = (1000.0, 460.0, 60.0);
    let panel_w = (w - 3.0 * pad) / 2.0;
    let panel_h = h - 2.0 * pad;
    let err: Vec<f64> = points.iter().map(|p| p.day_median.max(1e-4)).collect();
    let (emin, emax) = (
        err.iter()
            .cloned()
            .fold(f64::INFINITY, f64::min)
            .log10()
            .floor(),
        err.iter().cloned().fold(0.0, f64::max).log10().ceil(),
    );
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    );
    for (k, (label, cost)) in [
        (
            "sky query, ns (this machine)",
            Box::new(|p: &Point| p.query_ns) as Box<dyn Fn(&Point) -> f64>,
        ),
        ("bake, s (2 cores)", Box::new(|p: &Point| p.bake_seconds)),
    ]
    .into_iter()
    .enumerate()
    {
        let x0 = pad + k as f64 * (panel_w + pad);
        let costs: Vec<f64> = points.iter().map(&cost).collect();
        let cmax = costs.iter().cloned().fold(0.0, f64::max) * 1.1;
        let px = |c: f64| x0 + c / cmax * panel_w;
        let py = |e: f64| pad + (emax - e.max(1e-4).log10()) / (emax - emin) * panel_h;
        s.push_str(&format!(
            "<rect x=\"{x0}\" y=\"{pad}\" width=\"{panel_w}\" height=\"{panel_h}\" fill=\"none\" stroke=\"black\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{label}</text>\n",
            x0 + panel_w / 2.0,
            h - pad / 3.0
        ));
        let mut decade = emin;
        while decade <= emax {
            let y = py(10f64.powf(decade));
            s.push_str(&format!(
                "<line x1=\"{x0}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}%</text>\n",
                x0 + panel_w,
                x0 - 4.0,
                y + 4.0,
                100.0 * 10f64.powf(decade)
            ));
            decade += 1.0;
        }
        // The front: sorted by cost, through the non-dominated points.
        let mut front: Vec<&Point> = points
            .iter()
            .filter(|p| if k == 0 { p.front_query } else { p.front_bake })
            .collect();
        front.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
        let path: Vec<String> = front
            .iter()
            .map(|p| format!("{:.1},{:.1}", px(cost(p)), py(p.day_median)))
            .collect();
        s.push_str(&format!(
            "<polyline points=\"{}\" fill=\"none\" stroke=\"#c33\" stroke-width=\"1.5\"/>\n",
            path.join(" ")
        ));
        for p in points {
            let (x, y) = (px(cost(p)), py(p.day_median));
            let fill = if p.name == "default" { "#c33" } else { "#36c" };
            s.push_str(&format!(
                "<circle cx=\"{x:.1}\" cy=\"{y:.1}\" r=\"4\" fill=\"{fill}\"/><text x=\"{:.1}\" y=\"{:.1}\">{}</text>\n",
                x + 6.0,
                y - 4.0,
                xml_escape(&p.name)
            ));
        }
    }
    s.push_str(&format!(
        "<text x=\"{}\" y=\"20\" text-anchor=\"middle\" font-size=\"13\">daytime luminance error (median, log) against query time and bake time; red line: Pareto front</text>\n</svg>\n",
        w / 2.0
    ));
    s
}

/// TrueType fonts tried for the PNG chart's text, in order (the
/// `SKYTABLES_CHART_FONT` variable names another).
pub const CHART_FONTS: [&str; 4] = [
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
];

/// Registers a system TrueType font as plotters' "sans-serif" (once per
/// process); the path used, or why none could be.
fn chart_font() -> Result<&'static str, String> {
    static FONT: std::sync::OnceLock<Result<String, String>> = std::sync::OnceLock::new();
    FONT.get_or_init(|| {
        let env = std::env::var("SKYTABLES_CHART_FONT").ok();
        let candidates: Vec<String> = env
            .into_iter()
            .chain(CHART_FONTS.iter().map(|s| s.to_string()))
            .collect();
        for path in &candidates {
            if let Ok(bytes) = std::fs::read(path) {
                let bytes: &'static [u8] = Box::leak(bytes.into_boxed_slice());
                if plotters::style::register_font(
                    "sans-serif",
                    plotters::style::FontStyle::Normal,
                    bytes,
                )
                .is_ok()
                {
                    return Ok(path.clone());
                }
            }
        }
        Err(format!(
            "no TrueType font for the chart's text (tried {}; set SKYTABLES_CHART_FONT or install fonts-dejavu-core)",
            candidates.join(", ")
        ))
    })
    .as_ref()
    .map(|s| s.as_str())
    .map_err(|e| e.clone())
}

/// The chart as PNG (plotters, 1200 × 520): the same two panels as
/// [`svg`], day median error (log) against query time and against bake
/// time, points labelled, the default in red, the Pareto front drawn.
pub fn png(points: &[Point]) -> Result<Vec<u8>, String> {
    use plotters::prelude::*;
    chart_font()?;
    let (w, h) = (1200u32, 520u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    let err = |e: &dyn std::fmt::Debug| format!("drawing the chart: {e:?}");
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let root = root
            .titled(
                "daytime luminance error (median) against query time and bake time; red line: Pareto front",
                ("sans-serif", 17),
            )
            .map_err(|e| err(&e))?;
        let (left, right) = root.split_horizontally(w / 2);
        let emin = points
            .iter()
            .map(|p| p.day_median)
            .fold(f64::INFINITY, f64::min)
            .max(1e-4);
        let emax = points.iter().map(|p| p.day_median).fold(0.0, f64::max);
        type Cost = Box<dyn Fn(&Point) -> f64>;
        let panels: [(&str, Cost, bool); 2] = [
            (
                "sky query, ns (this machine)",
                Box::new(|p: &Point| p.query_ns),
                true,
            ),
            (
                "bake, s (2 cores)",
                Box::new(|p: &Point| p.bake_seconds),
                false,
            ),
        ];
        for (area, (label, cost, by_query)) in [left, right].into_iter().zip(panels) {
            let cmax = points.iter().map(&cost).fold(0.0, f64::max) * 1.15;
            let mut chart = ChartBuilder::on(&area)
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(0.0..cmax, (emin * 0.8..emax * 1.25).log_scale())
                .map_err(|e| err(&e))?;
            chart
                .configure_mesh()
                .x_desc(label)
                .y_desc("day median error")
                .y_label_formatter(&|v| format!("{:.2} %", 100.0 * v))
                .light_line_style(WHITE)
                .label_style(("sans-serif", 13))
                .draw()
                .map_err(|e| err(&e))?;
            let mut front: Vec<&Point> = points
                .iter()
                .filter(|p| {
                    if by_query {
                        p.front_query
                    } else {
                        p.front_bake
                    }
                })
                .collect();
            front.sort_by(|a, b| cost(a).total_cmp(&cost(b)));
            chart
                .draw_series(LineSeries::new(
                    front.iter().map(|p| (cost(p), p.day_median)),
                    RGBColor(204, 51, 51).stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            for p in points {
                let colour = if p.name == "default" {
                    RGBColor(204, 51, 51)
                } else {
                    RGBColor(51, 102, 204)
                };
                let at = (cost(p), p.day_median);
                chart
                    .draw_series(std::iter::once(Circle::new(at, 5, colour.filled())))
                    .map_err(|e| err(&e))?;
                chart
                    .draw_series(std::iter::once(
                        Text::new(p.name.clone(), at, ("sans-serif", 13)).into_dyn(),
                    ))
                    .map_err(|e| err(&e))?;
            }
        }
        root.present().map_err(|e| err(&e))?;
    }
    let mut out = Vec::new();
    image::ImageEncoder::write_image(
        image::codecs::png::PngEncoder::new(&mut out),
        &rgb,
        w,
        h,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| format!("encoding the chart: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str, err: f64, q: f64, b: f64) -> Point {
        Point {
            name: name.into(),
            family: "t".into(),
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
        let text = csv(&pts);
        assert_eq!(text.lines().count(), 5);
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
        let atm = Atmosphere::from_toml("t", &three.atmosphere_toml).unwrap();
        assert_eq!(atm.wavelengths.len(), 3);
    }
}
