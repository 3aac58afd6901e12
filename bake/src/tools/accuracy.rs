//! Accuracy of baked tables against the Monte Carlo reference on a fixed
//! probe set (bake issue: ≥ 500 geometries, altitudes 0, 1, 10, 40 km, sun
//! elevations −6° to 90°, views over the whole sphere and the horizon band).

use crate::Atmosphere;
use crate::physics::spectrum::ColourFold;
use crate::solvers::mc::{self, McSettings};
use crate::solvers::probe::ProbeGeometry;
use crate::solvers::rng::Rng;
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

/// The reference on a probe set: XYZ and its standard error per probe.
pub struct Reference {
    /// Probes.
    pub probes: Vec<ProbeGeometry>,
    /// XYZ per probe.
    pub xyz: Vec<[f64; 3]>,
    /// Standard error of XYZ per probe.
    pub xyz_std_error: Vec<[f64; 3]>,
    /// Paths per wavelength of the first pass.
    pub samples: u64,
    /// Seconds spent.
    pub seconds: f64,
}

/// Computes the reference on `probes`. With `refine`, probes whose Y is
/// noisier than 1 % (high altitudes, deep twilight) are recomputed with 16
/// times the paths, so comparisons measure the tables, not the reference.
pub fn reference(
    atm: &Atmosphere,
    probes: &[ProbeGeometry],
    settings: McSettings,
    refine: bool,
    progress: &mut dyn FnMut(usize),
) -> Reference {
    let fold = ColourFold::new(&atm.wavelengths);
    let mut r = Reference {
        probes: probes.to_vec(),
        xyz: Vec::new(),
        xyz_std_error: Vec::new(),
        samples: settings.paths_per_wavelength,
        seconds: 0.0,
    };
    for (i, g) in probes.iter().enumerate() {
        progress(i);
        let (viewer, view, sun) = g.vectors(atm);
        let mut e = mc::reference_radiance(atm, viewer, view, sun, settings);
        r.seconds += e.seconds;
        let y = fold.xyz(&e.mean)[1];
        if refine && y > 0.0 && fold.xyz_std_error(&e.std_error)[1] > 0.01 * y {
            let more = McSettings {
                paths_per_wavelength: settings.paths_per_wavelength * 16,
                seed: settings.seed ^ 0x5151,
                ..settings
            };
            e = mc::reference_radiance(atm, viewer, view, sun, more);
            r.seconds += e.seconds;
        }
        r.xyz.push(fold.xyz(&e.mean));
        r.xyz_std_error.push(fold.xyz_std_error(&e.std_error));
    }
    r
}

/// Pools two independent Monte Carlo estimates of the same radiance by
/// their path counts (unbiased; the variance of the pooled mean follows),
/// per wavelength sample. Radiance unit as [`mc::McEstimate`].
fn pool(a: &mc::McEstimate, b: &mc::McEstimate) -> (Vec<f64>, Vec<f64>) {
    let (na, nb) = (a.paths as f64, b.paths as f64);
    let (wa, wb) = (na / (na + nb), nb / (na + nb));
    let mean = a
        .mean
        .iter()
        .zip(&b.mean)
        .map(|(x, y)| wa * x + wb * y)
        .collect();
    let se = a
        .std_error
        .iter()
        .zip(&b.std_error)
        .map(|(x, y)| ((wa * x).powi(2) + (wb * y).powi(2)).sqrt())
        .collect();
    (mean, se)
}

/// Recomputes the probes of `r` chosen by `eligible` whose luminance (Y)
/// has a relative standard error above `target_rel_se`, so that the
/// reference resolves them: a pass with `settings`' paths measures the
/// noise per path there, a second pass (another seed) takes the paths
/// that noise needs to reach the target, `(se / target)²` times as many,
/// at most `max_paths` per wavelength, and the two passes pool by their
/// path counts. Each probe's estimate replaces the stored one (whose path
/// count a CSV does not keep). Returns the probes recomputed and, of
/// those, the ones still above the target at `max_paths`.
pub fn refine_to(
    atm: &Atmosphere,
    r: &mut Reference,
    target_rel_se: f64,
    settings: McSettings,
    max_paths: u64,
    eligible: &dyn Fn(&ProbeGeometry) -> bool,
    progress: &mut dyn FnMut(usize, usize),
) -> (usize, usize) {
    let fold = ColourFold::new(&atm.wavelengths);
    let noisy: Vec<usize> = (0..r.probes.len())
        .filter(|&i| {
            let (y, se) = (r.xyz[i][1], r.xyz_std_error[i][1]);
            eligible(&r.probes[i]) && y > 0.0 && se > target_rel_se * y
        })
        .collect();
    let mut unresolved = 0;
    for (k, &i) in noisy.iter().enumerate() {
        progress(k, noisy.len());
        let (viewer, view, sun) = r.probes[i].vectors(atm);
        let first = mc::reference_radiance(atm, viewer, view, sun, settings);
        r.seconds += first.seconds;
        let y = fold.xyz(&first.mean)[1];
        let se = fold.xyz_std_error(&first.std_error)[1];
        let (mut mean, mut std_error) = (first.mean.clone(), first.std_error.clone());
        if y > 0.0 && se > target_rel_se * y {
            let want = settings.paths_per_wavelength as f64 * (se / (target_rel_se * y)).powi(2);
            let more = McSettings {
                paths_per_wavelength: (want.ceil() as u64).clamp(2, max_paths),
                seed: settings.seed ^ 0xa5a5_0001,
                ..settings
            };
            let second = mc::reference_radiance(atm, viewer, view, sun, more);
            r.seconds += second.seconds;
            (mean, std_error) = pool(&first, &second);
        }
        r.xyz[i] = fold.xyz(&mean);
        r.xyz_std_error[i] = fold.xyz_std_error(&std_error);
        if r.xyz_std_error[i][1] > target_rel_se * r.xyz[i][1] {
            unresolved += 1;
        }
    }
    (noisy.len(), unresolved)
}

/// A reference read back from an earlier run's per-probe CSV (columns
/// altitude_m, sun_zenith_deg, view_zenith_deg, azimuth_deg, ref_X, ref_Y,
/// ref_Z, ref_Y_std_error, …), checked row by row against `probes` (the
/// geometry to the CSV's printed precision). X and Z standard errors take
/// Y's relative one.
pub fn reference_from_csv(
    probes: &[ProbeGeometry],
    text: &str,
    samples: u64,
) -> Result<Reference, String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty file")?.split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("no `{name}` column"))
    };
    let cols = [
        col("altitude_m")?,
        col("sun_zenith_deg")?,
        col("view_zenith_deg")?,
        col("azimuth_deg")?,
        col("ref_X")?,
        col("ref_Y")?,
        col("ref_Z")?,
        col("ref_Y_std_error")?,
    ];
    let mut r = Reference {
        probes: probes.to_vec(),
        xyz: Vec::new(),
        xyz_std_error: Vec::new(),
        samples,
        seconds: 0.0,
    };
    let rows: Vec<&str> = lines.filter(|l| !l.trim().is_empty()).collect();
    if rows.len() != probes.len() {
        return Err(format!(
            "{} rows for {} probes (use the run's --stride)",
            rows.len(),
            probes.len()
        ));
    }
    for (i, (line, g)) in rows.iter().zip(probes).enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        let num = |c: usize| -> Result<f64, String> {
            f.get(cols[c])
                .and_then(|v| v.parse::<f64>().ok())
                .ok_or(format!(
                    "row {}: column {} is not a number",
                    i + 2,
                    header[cols[c]]
                ))
        };
        let geometry = [
            g.altitude_m,
            g.sun_zenith_deg,
            g.view_zenith_deg,
            g.azimuth_deg,
        ];
        for (k, want) in geometry.iter().enumerate() {
            if (num(k)? - want).abs() > 1e-3 {
                return Err(format!(
                    "row {}: {} is {}, the probe set has {want}",
                    i + 2,
                    header[cols[k]],
                    num(k)?
                ));
            }
        }
        let xyz = [num(4)?, num(5)?, num(6)?];
        let rel = if xyz[1] > 0.0 { num(7)? / xyz[1] } else { 0.0 };
        r.xyz.push(xyz);
        r.xyz_std_error.push(xyz.map(|v| v * rel));
    }
    Ok(r)
}

/// The viewers and suns a bake covers (its scene): probes outside are not
/// the tables' to answer (a flight bake reads a 40 km viewer as at 15 km).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coverage {
    /// Highest viewer altitude, m.
    pub max_altitude_m: f64,
    /// Lowest sun elevation, degrees.
    pub min_sun_elevation_deg: f64,
}

impl Coverage {
    /// Every probe.
    pub const ALL: Coverage = Coverage {
        max_altitude_m: f64::INFINITY,
        min_sun_elevation_deg: f64::NEG_INFINITY,
    };

    /// The scene stored in a file's bake description (`settings.scene`);
    /// [`Coverage::ALL`] when it has none.
    pub fn of_file(bytes: &[u8]) -> Coverage {
        let scene = crate::writers::skytab::description(bytes)
            .map(|d| d["settings"]["scene"].clone())
            .unwrap_or_default();
        Coverage {
            max_altitude_m: scene["max_altitude_m"].as_f64().unwrap_or(f64::INFINITY),
            min_sun_elevation_deg: scene["min_sun_elevation_deg"]
                .as_f64()
                .unwrap_or(f64::NEG_INFINITY),
        }
    }

    /// Whether the probe's viewer and sun are inside.
    pub fn contains(&self, g: &ProbeGeometry) -> bool {
        g.altitude_m <= self.max_altitude_m && 90.0 - g.sun_zenith_deg >= self.min_sun_elevation_deg
    }
}

/// Compares tables with a computed reference on every probe.
pub fn compare(atm: &Atmosphere, tables: &TableSky, reference: &Reference) -> Report {
    compare_within(atm, tables, reference, Coverage::ALL)
}

/// Compares tables with a computed reference on the probes inside
/// `coverage` (the others are left out of the report).
pub fn compare_within(
    atm: &Atmosphere,
    tables: &TableSky,
    reference: &Reference,
    coverage: Coverage,
) -> Report {
    let mut results = Vec::new();
    for (i, g) in reference.probes.iter().enumerate() {
        if !coverage.contains(g) {
            continue;
        }
        let (viewer, view, sun) = g.vectors(atm);
        let xyz = reference.xyz[i];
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
            reference_xyz_std_error: reference.xyz_std_error[i],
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
        samples: reference.samples,
        probes: results,
        reference_seconds: reference.seconds,
    }
}

/// Compares the tables with the reference on `probes`.
pub fn evaluate(
    atm: &Atmosphere,
    tables: &TableSky,
    probes: &[ProbeGeometry],
    settings: McSettings,
    refine: bool,
    progress: &mut dyn FnMut(usize),
) -> Report {
    compare(
        atm,
        tables,
        &reference(atm, probes, settings, refine, progress),
    )
}

/// Speed and accuracy of single scattering through the summed shadow table
/// (paper §4) against the same ray march with the sun's attenuation
/// integrated directly at every sample (the "previous method"), both
/// against the converged quadrature of eq. (1).
#[derive(Debug, Clone, Serialize)]
pub struct SingleSpeed {
    /// Rays timed.
    pub rays: usize,
    /// Samples per ray.
    pub steps: u32,
    /// Microseconds per ray through the shadow table.
    pub table_us_per_ray: f64,
    /// Microseconds per ray with direct sun integration.
    pub direct_us_per_ray: f64,
    /// Speed-up (direct / table).
    pub speedup: f64,
    /// Median and 99th percentile relative error (luminance) vs quadrature.
    pub table_error: Stats,
    /// The same for the direct march.
    pub direct_error: Stats,
}

/// Measures [`SingleSpeed`] on the probe set's daytime geometries.
pub fn single_speed(atm: &Atmosphere, steps: u32) -> SingleSpeed {
    use crate::tables::shadow::ShadowTable;
    use crate::tables::sky::integrate_single_with;
    use std::time::Instant;
    let shadow = ShadowTable::build(atm, 513, 513);
    let fold = ColourFold::new(&atm.wavelengths);
    let probes: Vec<ProbeGeometry> = probe_set()
        .into_iter()
        .filter(|g| g.sun_zenith_deg < 90.0)
        .collect();
    let nw = atm.wavelengths.len();
    let mut acc = vec![vec![0.0; nw]; atm.species.len()];
    let mut nodes = Vec::new();
    let radiance = |acc: &[Vec<f64>], nu: f64| -> f64 {
        let spec: Vec<f64> = (0..nw)
            .map(|w| {
                atm.species
                    .iter()
                    .enumerate()
                    .map(|(k, s)| {
                        acc[k][w] * s.scattering_per_m[w] * s.phase.eval(nu) * atm.sun_irradiance[w]
                    })
                    .sum()
            })
            .collect();
        fold.xyz(&spec)[1]
    };
    let mut errs = (Vec::new(), Vec::new());
    let mut times = (0.0, 0.0);
    for g in &probes {
        let (x, v, s) = g.vectors(atm);
        let Some(span) =
            crate::physics::geometry::shell_span(x, v, atm.planet_radius_m, atm.top_radius_m)
        else {
            continue;
        };
        let q = crate::solvers::single::compute_single_scattering(
            atm,
            x,
            v,
            s,
            Some(span.t_end * (1.0 - 1e-12)),
        );
        let qy = fold.xyz(&q.inscatter)[1];
        let t0 = Instant::now();
        integrate_single_with(
            atm,
            &|y| shadow.columns(y, s),
            x,
            v,
            span.t_end,
            steps,
            &mut nodes,
            &mut acc,
        );
        times.0 += t0.elapsed().as_secs_f64();
        let ty = radiance(&acc, v.dot(s));
        let t1 = Instant::now();
        integrate_single_with(
            atm,
            &|y| crate::physics::optics::sun_columns(atm, y, s),
            x,
            v,
            span.t_end,
            steps,
            &mut nodes,
            &mut acc,
        );
        times.1 += t1.elapsed().as_secs_f64();
        let dy = radiance(&acc, v.dot(s));
        if qy > 0.0 {
            errs.0.push((ty - qy).abs() / qy);
            errs.1.push((dy - qy).abs() / qy);
        }
    }
    let n = probes.len();
    SingleSpeed {
        rays: n,
        steps,
        table_us_per_ray: 1e6 * times.0 / n as f64,
        direct_us_per_ray: 1e6 * times.1 / n as f64,
        speedup: times.1 / times.0,
        table_error: stats(errs.0),
        direct_error: stats(errs.1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn estimate(mean: f64, se: f64, paths: u64) -> mc::McEstimate {
        mc::McEstimate {
            mean: vec![mean],
            std_error: vec![se],
            orders: Default::default(),
            orders_std_error: Default::default(),
            paths,
            vertices: 0,
            tracking_steps: 0,
            seconds: 0.0,
        }
    }

    #[test]
    fn pooling_weights_by_paths() {
        // 1 000 paths at 2.0 ± 0.3 and 3 000 at 1.0 ± 0.1: the mean of all
        // 4 000 paths, and the standard error of that mean.
        let (mean, se) = pool(&estimate(2.0, 0.3, 1000), &estimate(1.0, 0.1, 3000));
        assert!((mean[0] - 1.25).abs() < 1e-12, "{mean:?}");
        let want = ((0.25f64 * 0.3).powi(2) + (0.75f64 * 0.1).powi(2)).sqrt();
        assert!((se[0] - want).abs() < 1e-12, "{se:?}");
    }

    /// A probe noisier than the target is recomputed until it meets it;
    /// one already within it, and one the filter leaves out, keep their
    /// stored values.
    #[test]
    fn refinement_reaches_its_target_where_it_may() {
        let atm = Atmosphere::load("earth").unwrap();
        let g = |sun_zenith_deg: f64| ProbeGeometry {
            altitude_m: 0.0,
            sun_zenith_deg,
            view_zenith_deg: 30.0,
            azimuth_deg: 90.0,
        };
        let probes = vec![g(40.0), g(50.0), g(93.0)];
        let mut r = Reference {
            probes: probes.clone(),
            // Stored values: the first two far too noisy, the second
            // already precise, the third noisy but in twilight.
            xyz: vec![[1.0; 3], [1.0; 3], [1.0; 3]],
            xyz_std_error: vec![[0.5; 3], [0.001; 3], [0.5; 3]],
            samples: 0,
            seconds: 0.0,
        };
        let settings = McSettings {
            paths_per_wavelength: 64,
            seed: 7,
            ..Default::default()
        };
        let day = |p: &ProbeGeometry| p.sun_zenith_deg <= 90.0;
        let target = 0.03;
        let (done, unresolved) = refine_to(
            &atm,
            &mut r,
            target,
            settings,
            1 << 13,
            &day,
            &mut |_, _| {},
        );
        assert_eq!((done, unresolved), (1, 0));
        let (y, se) = (r.xyz[0][1], r.xyz_std_error[0][1]);
        assert!(y > 0.0 && se <= target * y, "Y {y} ± {se}");
        assert_eq!((r.xyz[1], r.xyz_std_error[1]), ([1.0; 3], [0.001; 3]));
        assert_eq!((r.xyz[2], r.xyz_std_error[2]), ([1.0; 3], [0.5; 3]));
        // The refined value is the radiance there: the same probe from an
        // independent run of more paths agrees within 4 standard errors.
        let (viewer, view, sun) = probes[0].vectors(&atm);
        let more = McSettings {
            paths_per_wavelength: 1 << 13,
            seed: 99,
            ..settings
        };
        let e = mc::reference_radiance(&atm, viewer, view, sun, more);
        let fold = ColourFold::new(&atm.wavelengths);
        let (y2, se2) = (fold.xyz(&e.mean)[1], fold.xyz_std_error(&e.std_error)[1]);
        assert!(
            (y - y2).abs() <= 4.0 * (se * se + se2 * se2).sqrt(),
            "{y} ± {se} against {y2} ± {se2}"
        );
    }
}
