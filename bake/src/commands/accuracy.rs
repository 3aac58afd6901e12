//! `sky-bake accuracy`: baked files against the Monte Carlo reference on
//! the probe sets (and `--single-speed`).

use super::{Failure, check_flag, emit};
use clap::Args;
use skytables_bake::Atmosphere;
use skytables_bake::solvers::mc::McSettings;

#[derive(Args)]
pub(crate) struct AccuracyArgs {
    /// The .skytab file(s) (3 channels, XYZ); several are compared against
    /// one reference pass.
    #[arg(long, required_unless_present = "single_speed")]
    pub(crate) tables: Vec<std::path::PathBuf>,
    /// The atmosphere it was baked from.
    #[arg(long, default_value = "earth")]
    pub(crate) atmosphere: String,
    /// Monte Carlo paths per wavelength per probe.
    #[arg(long, default_value_t = 2048)]
    pub(crate) samples: u64,
    /// Seed of the reference.
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Recompute probes whose reference standard error exceeds 1 % of Y
    /// with 16 times the paths.
    #[arg(long)]
    pub(crate) refine: bool,
    /// Recompute the day probes (sun at or above the horizon) whose
    /// reference Y has a relative standard error above this fraction
    /// (e.g. 0.005) with the paths that reach it (at most
    /// --refine-max-samples), computed or read with --reference-csv;
    /// --csv then writes the refined reference.
    #[arg(long, value_name = "REL_SE")]
    pub(crate) refine_to: Option<f64>,
    /// Also refine the twilight probes with --refine-to.
    #[arg(long)]
    pub(crate) refine_twilight: bool,
    /// The most paths per wavelength --refine-to spends on one probe.
    #[arg(long, default_value_t = 1 << 18)]
    pub(crate) refine_max_samples: u64,
    /// Use only every k-th probe (quick checks).
    #[arg(long, default_value_t = 1)]
    pub(crate) stride: usize,
    /// Write the per-probe results as CSV here.
    #[arg(long)]
    pub(crate) csv: Option<std::path::PathBuf>,
    /// Take the reference from an earlier run's CSV (its ref_* columns;
    /// its probes must be this run's, e.g. the same --stride) instead of
    /// computing it: comparing new tables then takes a second.
    /// docs/data/accuracy-probes-default.csv is one (--stride 2, 2048
    /// paths, --refine).
    #[arg(long)]
    pub(crate) reference_csv: Option<std::path::PathBuf>,
    /// Instead: time single scattering through the shadow table against the
    /// same march with direct sun integration (paper §4's speed-up).
    #[arg(long)]
    pub(crate) single_speed: bool,
    /// Only probes with the viewer at or below this altitude, m (each
    /// file's own scene also limits its probes).
    #[arg(long)]
    pub(crate) max_altitude_m: Option<f64>,
    /// Only probes with the sun at or above this elevation, degrees.
    #[arg(long)]
    pub(crate) min_sun_elevation_deg: Option<f64>,
    /// Print the report as JSON.
    #[arg(long)]
    pub(crate) json: bool,
}

/// `accuracy --single-speed`: paper §4's shadow-table single scattering
/// timed and measured against direct integration of the sun's path.
pub(crate) fn run_single_speed(atm: &Atmosphere, json: bool) -> Result<(), Failure> {
    let s = skytables_bake::tools::accuracy::single_speed(atm, 40);
    let v = serde_json::to_value(&s).expect("serialisable");
    if json {
        return emit(&v.to_string());
    }
    emit(&format!(
        "single scattering, {} daytime rays, {} samples each: shadow table {:.1} us/ray (median error {:.3}%, p99 {:.3}%), direct sun integration {:.1} us/ray (median error {:.3}%, p99 {:.3}%): speed-up {:.1}x",
        s.rays,
        s.steps,
        s.table_us_per_ray,
        100.0 * s.table_error.median,
        100.0 * s.table_error.p99,
        s.direct_us_per_ray,
        100.0 * s.direct_error.median,
        100.0 * s.direct_error.p99,
        s.speedup
    ))
}

/// Each `--tables` file read for the comparison, with the scene it covers
/// (narrowed by `--max-altitude-m` / `--min-sun-elevation-deg`).
pub(crate) fn accuracy_tables(
    a: &AccuracyArgs,
) -> Result<
    Vec<(
        std::path::PathBuf,
        skytables_bake::tables::eval::TableSky,
        skytables_bake::tools::accuracy::Coverage,
    )>,
    Failure,
> {
    use skytables_bake::tools::accuracy;
    let mut all_tables = Vec::new();
    for path in &a.tables {
        let bytes = std::fs::read(path)
            .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?;
        let t = skytables_bake::tables::eval::TableSky::from_bytes(&bytes)
            .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        let file = accuracy::Coverage::of_file(&bytes);
        let coverage = accuracy::Coverage {
            max_altitude_m: file
                .max_altitude_m
                .min(a.max_altitude_m.unwrap_or(f64::INFINITY)),
            min_sun_elevation_deg: file
                .min_sun_elevation_deg
                .max(a.min_sun_elevation_deg.unwrap_or(f64::NEG_INFINITY)),
        };
        all_tables.push((path.clone(), t, coverage));
    }
    Ok(all_tables)
}

/// The per-probe CSV of an accuracy report.
pub(crate) fn write_accuracy_csv(
    csv: &std::path::Path,
    report: &skytables_bake::tools::accuracy::Report,
) -> Result<(), Failure> {
    let mut t = String::from(
        "altitude_m,sun_zenith_deg,view_zenith_deg,azimuth_deg,ref_X,ref_Y,ref_Z,ref_Y_std_error,table_X,table_Y,table_Z,rel_err_X,rel_err_Y,rel_err_Z\n",
    );
    for p in &report.probes {
        let g = &p.geometry;
        t.push_str(&format!(
            "{},{},{:.4},{:.4},{:.6e},{:.6e},{:.6e},{:.3e},{:.6e},{:.6e},{:.6e},{:.4e},{:.4e},{:.4e}\n",
            g.altitude_m, g.sun_zenith_deg, g.view_zenith_deg, g.azimuth_deg,
            p.reference_xyz[0], p.reference_xyz[1], p.reference_xyz[2], p.reference_xyz_std_error[1],
            p.table_xyz[0], p.table_xyz[1], p.table_xyz[2],
            p.relative_error[0], p.relative_error[1], p.relative_error[2]
        ));
    }
    std::fs::write(csv, t)
        .map_err(|e| Failure::Io(format!("cannot write {}: {e}", csv.display())))?;
    Ok(())
}

/// The numeric flags of `accuracy`, each in its range.
fn check_accuracy_flags(a: &AccuracyArgs) -> Result<(), Failure> {
    check_flag("samples", a.samples as f64)?;
    check_flag("stride", a.stride as f64)?;
    if let Some(target) = a.refine_to {
        check_flag("refine-to", target)?;
    }
    check_flag("refine-max-samples", a.refine_max_samples as f64)?;
    if let Some(v) = a.max_altitude_m {
        check_flag("max-altitude-m", v)?;
    }
    if let Some(v) = a.min_sun_elevation_deg {
        check_flag("min-sun-elevation-deg", v)?;
    }
    Ok(())
}

pub(crate) fn run_accuracy(a: AccuracyArgs) -> Result<(), Failure> {
    use skytables_bake::tools::accuracy;
    check_accuracy_flags(&a)?;
    let atm = Atmosphere::load(&a.atmosphere).map_err(|e| Failure::Input(e.to_string()))?;
    if a.single_speed {
        return run_single_speed(&atm, a.json);
    }
    let all_tables = accuracy_tables(&a)?;
    let probes: Vec<_> = accuracy::probe_set()
        .into_iter()
        .step_by(a.stride.max(1))
        .collect();
    let n = probes.len();
    let settings = McSettings {
        paths_per_wavelength: a.samples.max(2),
        seed: a.seed,
        ..Default::default()
    };
    let mut reference = match &a.reference_csv {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?;
            accuracy::reference_from_csv(&probes, &text, settings.paths_per_wavelength)
                .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?
        }
        None => accuracy::reference(&atm, &probes, settings, a.refine, &mut |i| {
            if i % 20 == 0 {
                eprintln!("sky-bake accuracy: probe {i}/{n}");
            }
        }),
    };
    if let Some(target) = a.refine_to {
        refine_reference(&a, &atm, &mut reference, target, settings);
    }
    let mut summaries = Vec::new();
    let mut text = String::new();
    for (index, (path, tables, coverage)) in all_tables.iter().enumerate() {
        // Only the probes inside the bake's scene (a flight bake's tables
        // do not answer for a 40 km viewer).
        let report = accuracy::compare_within(&atm, tables, &reference, *coverage);
        let skipped = n - report.probes.len();
        if let Some(csv) = &a.csv {
            let csv = if all_tables.len() > 1 {
                csv.with_extension(format!("{index}.csv"))
            } else {
                csv.clone()
            };
            write_accuracy_csv(&csv, &report)?;
        }
        summaries.push(serde_json::json!({
            "tables": path.display().to_string(),
            "probes": report.probes.len(),
            "probes_outside_scene": skipped,
            "samples_per_wavelength": report.samples,
            "refined": a.refine,
            "reference_median_rel_std_error_Y": report.reference_median_rel_std_error,
            "reference_seconds": report.reference_seconds,
            "day": {"luminance": report.day[0], "X": report.day[1], "Z": report.day[2]},
            "twilight": {"luminance": report.twilight[0], "X": report.twilight[1], "Z": report.twilight[2]},
        }));
        let line = |name: &str, s: &[skytables_bake::tools::accuracy::Stats; 3]| {
            format!(
                "  {name:<9} n={:<4} luminance median {:.2}% p99 {:.2}% | X median {:.2}% p99 {:.2}% | Z median {:.2}% p99 {:.2}%\n",
                s[0].count,
                100.0 * s[0].median,
                100.0 * s[0].p99,
                100.0 * s[1].median,
                100.0 * s[1].p99,
                100.0 * s[2].median,
                100.0 * s[2].p99
            )
        };
        if skipped > 0 {
            text.push_str(&format!(
                "{} ({skipped} of {n} probes outside altitude <= {} m and sun >= {} deg left out)\n",
                path.display(),
                coverage.max_altitude_m,
                coverage.min_sun_elevation_deg
            ));
        } else {
            text.push_str(&format!("{}\n", path.display()));
        }
        text.push_str(&line("day", &report.day));
        text.push_str(&line("twilight", &report.twilight));
    }
    text.push_str(&format!(
        "reference: {} paths per wavelength per probe{}, median relative standard error of Y {:.2}%, {:.0} s\n",
        settings.paths_per_wavelength,
        if a.refine { " (16x where noisier than 1 %)" } else { "" },
        100.0 * stats_median_se(&reference), reference.seconds
    ));
    if a.json {
        return emit(&serde_json::Value::Array(summaries).to_string());
    }
    emit(text.trim_end())
}

/// `--refine-to`: the day probes (and with `--refine-twilight` the rest)
/// whose reference Y is noisier than `target` recomputed in place.
fn refine_reference(
    a: &AccuracyArgs,
    atm: &Atmosphere,
    reference: &mut skytables_bake::tools::accuracy::Reference,
    target: f64,
    settings: McSettings,
) {
    let twilight = a.refine_twilight;
    let eligible = move |g: &skytables_bake::solvers::probe::ProbeGeometry| {
        twilight || g.sun_zenith_deg <= 90.0
    };
    let (done, unresolved) = skytables_bake::tools::accuracy::refine_to(
        atm,
        reference,
        target,
        settings,
        a.refine_max_samples.max(settings.paths_per_wavelength),
        &eligible,
        &mut |k, n| eprintln!("sky-bake accuracy: refining probe {}/{n}", k + 1),
    );
    eprintln!(
        "sky-bake accuracy: {done} probes refined to a standard error of {:.2} % of Y ({unresolved} still above it at {} paths)",
        100.0 * target,
        a.refine_max_samples
    );
}

pub(crate) fn stats_median_se(r: &skytables_bake::tools::accuracy::Reference) -> f64 {
    skytables_bake::tools::accuracy::stats(
        r.xyz
            .iter()
            .zip(&r.xyz_std_error)
            .map(|(x, e)| e[1] / x[1])
            .collect(),
    )
    .median
}
