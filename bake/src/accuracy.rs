//! Accuracy of baked tables against the Monte Carlo reference on a fixed
//! probe set (bake issue: ≥ 500 geometries, altitudes 0, 1, 10, 40 km, sun
//! elevations −6° to 90°, views over the whole sphere and the horizon band).

use crate::Atmosphere;
use crate::mc::{self, McSettings};
use crate::probe::ProbeGeometry;
use crate::rng::Rng;
use crate::spectrum::ColourFold;
use crate::tables::eval::TableSky;
use serde::Serialize;

/// Altitudes of the probe set, m.
pub const ALTITUDES_M: [f64; 4] = [0.0, 1000.0, 10_000.0, 40_000.0];
/// Sun elevations of the probe set, degrees.
pub const SUN_ELEVATIONS_DEG: [f64; 13] = [
    -6.0, -4.0, -2.0, -1.0, 0.5, 2.0, 5.0, 10.0, 20.0, 35.0, 50.0, 70.0, 90.0,
];
/// Views per (altitude, sun elevation).
pub const VIEWS: usize = 10;

/// The fixed probe set (deterministic): per altitude and sun elevation, 5
/// views uniform over the sphere, 3 in the horizon band (zenith 87°–93°),
/// 1 within 10° of the sun and 1 uniform in the upper hemisphere.
pub fn probe_set() -> Vec<ProbeGeometry> {
    let mut rng = Rng::new(20261213, 0, 0);
    let mut out = Vec::new();
    for &alt in &ALTITUDES_M {
        for &elev in &SUN_ELEVATIONS_DEG {
            let sun_zenith = 90.0 - elev;
            for v in 0..VIEWS {
                let (zenith, az) = match v {
                    0..=4 => (
                        (1.0 - 2.0 * rng.uniform()).acos().to_degrees(),
                        180.0 * rng.uniform(),
                    ),
                    5..=7 => (87.0 + 6.0 * rng.uniform(), 180.0 * rng.uniform()),
                    8 => (
                        (sun_zenith + 10.0 * (rng.uniform() - 0.5)).clamp(0.0, 180.0),
                        10.0 * rng.uniform(),
                    ),
                    _ => (rng.uniform().acos().to_degrees(), 180.0 * rng.uniform()),
                };
                out.push(ProbeGeometry {
                    altitude_m: alt,
                    sun_zenith_deg: sun_zenith,
                    view_zenith_deg: zenith,
                    azimuth_deg: az,
                });
            }
        }
    }
    out
}

/// One probe's comparison.
#[derive(Debug, Clone, Serialize)]
pub struct ProbeResult {
    /// Geometry.
    pub geometry: ProbeGeometry,
    /// Reference XYZ.
    pub reference_xyz: [f64; 3],
    /// Reference standard error of XYZ.
    pub reference_xyz_std_error: [f64; 3],
    /// Tables' XYZ.
    pub table_xyz: [f64; 3],
    /// Relative error of each channel.
    pub relative_error: [f64; 3],
}

/// Median and 99th percentile.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Stats {
    /// Number of probes.
    pub count: usize,
    /// Median.
    pub median: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
}

/// Median/p99 of a list (empty → NaN).
pub fn stats(mut v: Vec<f64>) -> Stats {
    v.retain(|x| x.is_finite());
    v.sort_by(f64::total_cmp);
    let pick = |q: f64| {
        if v.is_empty() {
            f64::NAN
        } else {
            v[((v.len() - 1) as f64 * q).round() as usize]
        }
    };
    Stats {
        count: v.len(),
        median: pick(0.5),
        p99: pick(0.99),
        max: pick(1.0),
    }
}

/// The report: per group (day, twilight), luminance (Y) and X, Z.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Sun at or above the horizon.
    pub day: [Stats; 3],
    /// Sun −6° to 0°.
    pub twilight: [Stats; 3],
    /// Median relative standard error of the reference's Y.
    pub reference_median_rel_std_error: f64,
    /// Reference paths per wavelength.
    pub samples: u64,
    /// Per probe.
    pub probes: Vec<ProbeResult>,
    /// Seconds spent in the reference.
    pub reference_seconds: f64,
}

/// Compares the tables with the reference on `probes`.
pub fn evaluate(
    atm: &Atmosphere,
    tables: &TableSky,
    probes: &[ProbeGeometry],
    settings: McSettings,
    progress: &mut dyn FnMut(usize),
) -> Report {
    let fold = ColourFold::new(&atm.wavelengths);
    let mut results = Vec::new();
    let mut seconds = 0.0;
    for (i, g) in probes.iter().enumerate() {
        progress(i);
        let (viewer, view, sun) = g.vectors(atm);
        let e = mc::reference_radiance(atm, viewer, view, sun, settings);
        seconds += e.seconds;
        let xyz = fold.xyz(&e.mean);
        let xyz_err = fold.xyz_std_error(&e.std_error);
        let t = tables.radiance(viewer, view, sun);
        let t = [t[0] as f64, t[1] as f64, t[2] as f64];
        let rel = std::array::from_fn(|c| {
            if xyz[c] > 0.0 {
                (t[c] - xyz[c]).abs() / xyz[c]
            } else {
                f64::NAN
            }
        });
        results.push(ProbeResult {
            geometry: *g,
            reference_xyz: xyz,
            reference_xyz_std_error: xyz_err,
            table_xyz: t,
            relative_error: rel,
        });
    }
    let group = |day: bool| -> [Stats; 3] {
        let sel: Vec<&ProbeResult> = results
            .iter()
            .filter(|r| (r.geometry.sun_zenith_deg <= 90.0) == day)
            .collect();
        // Order: Y (luminance), X, Z.
        [1usize, 0, 2].map(|c| stats(sel.iter().map(|r| r.relative_error[c]).collect()))
    };
    let rel_se = stats(
        results
            .iter()
            .map(|r| r.reference_xyz_std_error[1] / r.reference_xyz[1])
            .collect(),
    )
    .median;
    Report {
        day: group(true),
        twilight: group(false),
        reference_median_rel_std_error: rel_se,
        samples: settings.paths_per_wavelength,
        probes: results,
        reference_seconds: seconds,
    }
}
