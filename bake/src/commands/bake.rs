//! The main job: bake an atmosphere for a scene into a `.skytab` file (and
//! its EXR copies), with the bake's summary and the convergence check.

use super::{Failure, check_count, check_flag, emit};
use clap::{Args, ValueEnum};
use skytables_bake::Atmosphere;

/// The main job: bake tables (used when no subcommand is given).
#[derive(Args)]
pub(crate) struct BakeArgs {
    /// Output folder: writes NAME.skytab and one EXR per table there.
    #[arg(long, value_name = "DIR", default_value = "tables")]
    pub(crate) out: std::path::PathBuf,
    /// Atmosphere: a built-in name (earth, earth-hazy, rayleigh) or a TOML file.
    #[arg(long, default_value = "earth")]
    pub(crate) atmosphere: String,
    /// Highest viewer altitude the tables cover, m (viewers above it, in
    /// space too, are moved to it along their ray) [default: the file's
    /// [scene] value, else 100000].
    #[arg(long)]
    pub(crate) max_altitude_m: Option<f64>,
    /// Lowest sun elevation the tables cover, degrees [default: [scene], else -10].
    #[arg(long, allow_hyphen_values = true)]
    pub(crate) min_sun_elevation_deg: Option<f64>,
    /// Longest aerial-perspective distance, m [default: [scene], else 100000].
    #[arg(long)]
    pub(crate) fog_distance_m: Option<f64>,
    /// Stop adding scattering orders when the ones left out would add less
    /// than this fraction of the running total in each of CIE X, Y and Z
    /// (estimated per wavelength as a geometric tail of the last two
    /// orders) [default: [scene], else 0.001].
    #[arg(long)]
    pub(crate) tolerance: Option<f64>,
    /// Highest scattering order computed (at least 1) [default: as many as
    /// converge to --tolerance, up to 40; or what --scene keeps]. A bake
    /// whose orders do not converge within the default limit, or whose
    /// orders stop shrinking, fails and writes nothing.
    #[arg(long)]
    pub(crate) max_order: Option<u32>,
    /// Bake for a scene (ground-day, ground-twilight, flight, high, space):
    /// its altitude and sun range and the features docs/scenes.md shows it
    /// needs (flags still override the coverage, --max-order and
    /// --precision).
    #[arg(long)]
    pub(crate) scene: Option<String>,
    /// Sampling ray directions M (8: the paper's; 14, 26: cube sets; other:
    /// Fibonacci) [default: the resolution's: 26 (default, large), 8 (small)].
    #[arg(long)]
    pub(crate) directions: Option<u32>,
    /// Lines marched per direction's cell (1: the paper's single sampling
    /// ray; default: the resolution's).
    #[arg(long)]
    pub(crate) lines_per_direction: Option<u32>,
    /// Lines per direction's cell from scattering order 3 on (smoother
    /// light; at most --lines-per-direction) [default: the resolution's].
    #[arg(long)]
    pub(crate) late_lines_per_direction: Option<u32>,
    /// Table resolution.
    #[arg(long, value_enum, default_value = "default")]
    pub(crate) resolution: ResolutionArg,
    /// Where single scattering takes the sun's attenuation from: the
    /// paper's summed shadow table, or an (r, mu) column table of 64 x 256
    /// [default: the resolution's: r-mu for default and large (as accurate,
    /// 10 % faster), shadow-table for small].
    #[arg(long, value_enum)]
    pub(crate) sun_columns: Option<SunColumnsArg>,
    /// Spectral sampling: the bake works in this many equal wavelength
    /// bins over the atmosphere's span (0: the atmosphere's own samples)
    /// [default: the resolution's: 15 (default), the atmosphere's (small,
    /// large, and spectral channels)].
    #[arg(long)]
    pub(crate) spectral_bins: Option<u32>,
    /// Output channels [default: [scene], else xyz].
    #[arg(long, value_enum)]
    pub(crate) channels: Option<ChannelsArg>,
    /// Keep the bake's wavelengths as the tables' channels (same as
    /// --channels spectral).
    #[arg(long)]
    pub(crate) spectral: bool,
    /// Storage precision of the grid tables: f16 halves the file (values
    /// rounded to 11 significant bits; see data-schema.md) [default:
    /// [scene] precision, else f32].
    #[arg(long, value_enum)]
    pub(crate) precision: Option<PrecisionArg>,
    /// Do not write the EXR copies.
    #[arg(long)]
    pub(crate) no_exr: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub(crate) json: bool,
    /// No progress bars and no summary.
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ResolutionArg {
    /// Small tables (previews, tests): about a second.
    Small,
    /// The default tables.
    Default,
    /// Larger tables: slower and bigger.
    Large,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum SunColumnsArg {
    /// The paper's summed shadow table over (r_c, z).
    ShadowTable,
    /// A 64 x 256 table over the ray's (r, mu), bilinear.
    RMu,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum PrecisionArg {
    /// Every table in f32.
    F32,
    /// Grid tables in f16 where their values fit its normal range.
    F16,
}

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ChannelsArg {
    /// CIE 1931 XYZ.
    Xyz,
    /// Linear sRGB (Rec. 709 primaries, D65).
    Srgb,
    /// The bake's wavelengths.
    Spectral,
}

pub(crate) fn run_bake(a: BakeArgs) -> Result<(), Failure> {
    use skytables_bake::tables::bake;
    let scene_defaults = bake_scene_defaults(&a)?;
    let atm = bake_atmosphere(&a, scene_defaults.as_ref())?;
    let scene = bake_scene(&a, &atm, scene_defaults.as_ref())?;
    let (settings, truncation_asked) = bake_settings(&a, &atm, scene, scene_defaults.as_ref())?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::Io(format!("cannot create {}: {e}", a.out.display())))?;
    let bar = if a.quiet {
        indicatif::ProgressBar::hidden()
    } else {
        let b = indicatif::ProgressBar::new_spinner();
        b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        b.enable_steady_tick(std::time::Duration::from_millis(120));
        b
    };
    let start = std::time::Instant::now();
    let baked = bake::bake(&atm, &settings, &mut |stage| {
        bar.set_message(stage.to_string())
    });
    let name = if atm.name.is_empty() {
        "atmosphere".to_string()
    } else {
        atm.name.clone()
    };
    let truncated_note = check_convergence(&name, &baked, &settings, truncation_asked)?;
    let bytes = skytables_bake::tables::bake::encode_baked(&baked);
    let path = a.out.join(format!("{name}.skytab"));
    bar.set_message("writing");
    skytables_bake::writers::skytab::write_atomic(&path, &bytes)
        .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
    let mut exr_files = Vec::new();
    if !a.no_exr {
        let species: Vec<String> = atm.species.iter().map(|s| s.name.clone()).collect();
        for s in baked.sections.iter().filter(|s| !s.values.is_empty()) {
            let file = a.out.join(format!("{name}.{}.exr", s.name));
            let names = skytables_bake::writers::exr_out::channel_names(
                s,
                &atm.wavelengths.centers_nm,
                &species,
            );
            skytables_bake::writers::exr_out::write_section(&file, s, &names)
                .map_err(|e| Failure::Io(format!("cannot write {}: {e}", file.display())))?;
            exr_files.push(file.display().to_string());
        }
    }
    bar.finish_and_clear();
    let total = start.elapsed().as_secs_f64();
    if a.quiet {
        return Ok(());
    }
    bake_summary(&a, &path, &bytes, &exr_files, total, &baked, truncated_note)
}

/// The defaults of `--scene NAME` (`None` without the flag).
pub(crate) fn bake_scene_defaults(
    a: &BakeArgs,
) -> Result<Option<skytables_bake::tools::scenes::SceneDefaults>, Failure> {
    use skytables_bake::tools::scenes;
    Ok(match &a.scene {
        None => None,
        Some(name) => Some(scenes::defaults(name).ok_or_else(|| {
            Failure::Input(format!(
                "--scene: unknown scene \"{name}\" (scenes: {})",
                scenes::specs()
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?),
    })
}

/// The atmosphere to bake: `--atmosphere` (a preset or a TOML file), with
/// the features a `--scene` leaves out removed.
pub(crate) fn bake_atmosphere(
    a: &BakeArgs,
    scene_defaults: Option<&skytables_bake::tools::scenes::SceneDefaults>,
) -> Result<Atmosphere, Failure> {
    use skytables_bake::tools::scenes;
    Ok(match scene_defaults {
        None => Atmosphere::load(&a.atmosphere).map_err(|e| Failure::Input(e.to_string()))?,
        Some(sd) => {
            let text = match skytables_bake::physics::config::preset_toml(&a.atmosphere) {
                Some(t) => t.to_string(),
                None => std::fs::read_to_string(&a.atmosphere)
                    .map_err(|e| Failure::Input(format!("cannot read {}: {e}", a.atmosphere)))?,
            };
            let mut atm = scenes::configure_atmosphere(&a.atmosphere, &text, sd.keep)
                .map_err(Failure::Input)?;
            if atm.name.is_empty() {
                atm.name = "atmosphere".into();
            }
            atm
        }
    })
}

/// The scene (altitudes, suns, fog distance, tolerance): each from its
/// flag, else the atmosphere file's `[scene]` (without `--scene`), else
/// the scene's defaults.
pub(crate) fn bake_scene(
    a: &BakeArgs,
    atm: &Atmosphere,
    scene_defaults: Option<&skytables_bake::tools::scenes::SceneDefaults>,
) -> Result<skytables_bake::tables::bake::Scene, Failure> {
    use skytables_bake::tables::bake::Scene;
    let file = &atm.scene;
    let d = scene_defaults.map(|s| s.scene).unwrap_or_default();
    Ok(Scene {
        max_altitude_m: check_flag(
            "max-altitude-m",
            a.max_altitude_m
                .or(file.max_altitude_m.filter(|_| scene_defaults.is_none()))
                .unwrap_or(d.max_altitude_m),
        )?,
        min_sun_elevation_deg: check_flag(
            "min-sun-elevation-deg",
            a.min_sun_elevation_deg
                .or(file
                    .min_sun_elevation_deg
                    .filter(|_| scene_defaults.is_none()))
                .unwrap_or(d.min_sun_elevation_deg),
        )?,
        fog_distance_m: check_flag(
            "fog-distance-m",
            a.fog_distance_m
                .or(file.fog_distance_m)
                .unwrap_or(d.fog_distance_m),
        )?,
        tolerance: check_flag(
            "tolerance",
            a.tolerance.or(file.tolerance).unwrap_or(d.tolerance),
        )?,
    })
}

/// The bake settings from the flags, the atmosphere file and the scene's
/// defaults: the resolution fitted to the atmosphere and scene, the
/// channels, the storage; and the order truncation asked for (by
/// `--max-order` or the scene), if any.
pub(crate) fn bake_settings(
    a: &BakeArgs,
    atm: &Atmosphere,
    scene: skytables_bake::tables::bake::Scene,
    scene_defaults: Option<&skytables_bake::tools::scenes::SceneDefaults>,
) -> Result<(skytables_bake::tables::bake::BakeSettings, Option<u32>), Failure> {
    use skytables_bake::tables::bake::{self, BakeSettings, Resolution};
    use skytables_bake::tables::fold::Channels;
    use skytables_bake::tools::scenes::Feature;
    let file = &atm.scene;
    check_count("directions", a.directions)?;
    check_count("lines-per-direction", a.lines_per_direction)?;
    check_count("late-lines-per-direction", a.late_lines_per_direction)?;
    check_count("max-order", a.max_order)?;
    check_count("spectral-bins", a.spectral_bins)?;
    if let Some(n) = a.spectral_bins
        && n as usize > atm.wavelengths.len()
    {
        return Err(Failure::Input(format!(
            "--spectral-bins must be at most the atmosphere's {} wavelength samples (or 0: the samples themselves), got {n}",
            atm.wavelengths.len()
        )));
    }
    let resolution = match a.resolution {
        ResolutionArg::Small => Resolution::small(),
        ResolutionArg::Default => Resolution::default(),
        ResolutionArg::Large => Resolution::large(),
    };
    let resolution_full = resolution;
    let mut resolution = resolution_full.fitted(atm, &scene);
    if let Some(m) = a.directions {
        resolution.ms.directions = m;
    }
    if let Some(l) = a.lines_per_direction {
        resolution.ms.lines_per_direction = l;
    }
    match a.sun_columns {
        Some(SunColumnsArg::ShadowTable) => resolution.sun_columns = bake::SunColumns::ShadowTable,
        Some(SunColumnsArg::RMu) => {
            resolution.sun_columns = bake::SunColumns::RMu {
                radius: 64,
                mu: 256,
            }
        }
        None => {}
    }
    if let Some(l) = a.late_lines_per_direction {
        resolution.ms.late_lines_per_direction = l;
    }
    // A scene that leaves out orders truncates them on purpose; so does an
    // explicit --max-order. Otherwise the orders must converge.
    let scene_order = scene_defaults.and_then(|sd| {
        if !sd.keeps(Feature::MultipleScattering) {
            Some(1)
        } else if !sd.keeps(Feature::OrdersBeyondTwo) {
            Some(2)
        } else {
            None
        }
    });
    let truncation_asked = a.max_order.or(scene_order);
    resolution.ms.max_order = truncation_asked.unwrap_or(bake::DEFAULT_MAX_ORDER);
    let from_file = match file.channels.as_deref() {
        Some("srgb") => ChannelsArg::Srgb,
        Some("spectral") => ChannelsArg::Spectral,
        _ => ChannelsArg::Xyz,
    };
    let channels = if a.spectral {
        Channels::Spectral
    } else {
        match a.channels.unwrap_or(from_file) {
            ChannelsArg::Xyz => Channels::Xyz,
            ChannelsArg::Srgb => Channels::LinearSrgb,
            ChannelsArg::Spectral => Channels::Spectral,
        }
    };
    // Spectral tables keep the atmosphere's own wavelengths unless asked:
    // their channels are the samples.
    resolution.spectral_bins = match (a.spectral_bins, channels) {
        (Some(n), _) => n,
        (None, Channels::Spectral) => 0,
        (None, _) => resolution.spectral_bins,
    };
    let storage = match a.precision {
        Some(PrecisionArg::F16) => bake::Storage::F16,
        Some(PrecisionArg::F32) => bake::Storage::F32,
        None if file.precision.as_deref() == Some("f16") => bake::Storage::F16,
        None if scene_defaults.is_some_and(|sd| !sd.keeps(Feature::F32Storage)) => {
            bake::Storage::F16
        }
        None => bake::Storage::F32,
    };
    let settings = BakeSettings {
        scene,
        resolution,
        channels,
        storage,
    };
    Ok((settings, truncation_asked))
}

/// Prints the bake's summary (JSON with `--json`): the file, its bytes,
/// the stages' seconds, the orders' shares and seconds, the note on the
/// orders' tail or truncation, the EXR files.
pub(crate) fn bake_summary(
    a: &BakeArgs,
    path: &std::path::Path,
    bytes: &[u8],
    exr_files: &[String],
    total: f64,
    baked: &skytables_bake::tables::bake::Baked,
    truncated_note: Option<String>,
) -> Result<(), Failure> {
    let summary = serde_json::json!({
        "file": path.display().to_string(),
        "bytes": bytes.len(),
        "exr_files": exr_files,
        "seconds_total": total,
        "stages": baked.stage_seconds.iter().map(|(n, s)| serde_json::json!({"stage": n, "seconds": s})).collect::<Vec<_>>(),
        "orders_used": baked.order_shares.len(),
        "order_shares": baked.order_shares,
        "order_seconds": baked.order_seconds,
        "convergence": baked.convergence,
        "description_hash": format!("{:016x}", skytables_formats::layout::fnv1a64(baked.description.as_bytes())),
    });
    if a.json {
        return emit(&summary.to_string());
    }
    let mut text = format!(
        "wrote {} ({} bytes, {:.2} MiB) in {total:.2} s\n",
        path.display(),
        bytes.len(),
        bytes.len() as f64 / 1048576.0
    );
    for (n, s) in &baked.stage_seconds {
        text.push_str(&format!("  {s:>7.3} s  {n}\n"));
    }
    text.push_str(&format!(
        "orders used: {}; share by order:",
        baked.order_shares.len()
    ));
    for (i, s) in baked.order_shares.iter().enumerate() {
        text.push_str(&format!(" {}: {:.2}%", i + 1, 100.0 * s));
    }
    text.push_str("; seconds by order:");
    for (i, s) in baked.order_seconds.iter().enumerate() {
        // One entry more than the orders: the Krylov remainder's march.
        if i == baked.order_shares.len() {
            text.push_str(&format!(" remainder: {s:.3}"));
        } else {
            text.push_str(&format!(" {}: {s:.3}", i + 1));
        }
    }
    if let Some(note) = truncated_note {
        text.push_str(&format!("\n{note}"));
    }
    text.push_str(&format!("\n{} EXR files beside it\n", exr_files.len()));
    emit(text.trim_end())
}

/// The orders' shares by luminance as text ("1: 44.9 %, 2: 22.7 %, …").
pub(crate) fn shares_text(shares: &[f64]) -> String {
    shares
        .iter()
        .enumerate()
        .map(|(i, s)| format!("{}: {:.2} %", i + 1, 100.0 * s))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Refuses a field whose scattering orders grew (the method gained
/// energy) or did not converge within the default order limit; a
/// truncation the user or the scene asked for passes with a note for the
/// summary.
pub(crate) fn check_convergence(
    name: &str,
    baked: &skytables_bake::tables::bake::Baked,
    settings: &skytables_bake::tables::bake::BakeSettings,
    truncation_asked: Option<u32>,
) -> Result<Option<String>, Failure> {
    use skytables_bake::tables::ms::Convergence;
    let shares = shares_text(&baked.order_shares);
    match (baked.convergence, truncation_asked) {
        (Convergence::Converged, _) => Ok(None),
        (Convergence::Extrapolated { order, tail_share }, _) => Ok(Some(format!(
            "orders after {order} added as their geometric tail ({:.3} % of the total in its \
             largest colour channel; the orders before predicted it to the tolerance {} %)",
            100.0 * tail_share,
            100.0 * settings.scene.tolerance
        ))),
        (Convergence::Accelerated { order, tail_share }, _) => Ok(Some(format!(
            "orders after {order} summed in the Krylov space of orders 3 to {order} and marched \
             once more ({:.3} % of the total in its largest colour channel; two fits agreed on \
             the total to the tolerance {} %)",
            100.0 * tail_share,
            100.0 * settings.scene.tolerance
        ))),
        (Convergence::Growing { order }, _) => Err(Failure::Input(format!(
            "atmosphere {name}: scattering order {order} carries as much light as order {} \
             (shares by luminance: {shares}): the multiple-scattering field gains energy in \
             this atmosphere, so the tables would be wrong; no file written",
            order - 1
        ))),
        (Convergence::Truncated { remaining_share }, None) => Err(Failure::Input(format!(
            "atmosphere {name}: the scattering orders did not converge within {} orders \
             (the orders left out would add an estimated {:.3} % of the total in its \
             slowest colour channel, the tolerance is {} %; shares by luminance: {shares}); \
             pass a larger --max-order or --tolerance; no file written",
            settings.resolution.ms.max_order,
            100.0 * remaining_share,
            100.0 * settings.scene.tolerance
        ))),
        (Convergence::Truncated { remaining_share }, Some(n)) => Ok(Some(format!(
            "orders truncated at {n} as asked: the orders left out would add an estimated \
             {:.3} % of the total in its slowest colour channel (tolerance {} %)",
            100.0 * remaining_share,
            100.0 * settings.scene.tolerance
        ))),
    }
}
