//! `sky-bake query` and `query-fog`: a baked file through the runtime,
//! with `probe`'s geometry and fields (per channel for spectral files).

use super::{
    FOG_COLUMNS, Failure, PROBE_COLUMNS, apply_fog_row, apply_probe_row, check_flag, emit,
    read_aligned, read_batch,
};
use clap::Args;
use skytables_bake::solvers::probe::{FogGeometry, ProbeGeometry};

#[derive(Args)]
pub(crate) struct QueryArgs {
    /// The .skytab file.
    #[arg(long)]
    pub(crate) tables: std::path::PathBuf,
    /// Viewer altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) altitude_m: f64,
    /// Sun zenith angle, degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub(crate) sun_zenith_deg: f64,
    /// View zenith angle, degrees.
    #[arg(long, default_value_t = 45.0, allow_hyphen_values = true)]
    pub(crate) view_zenith_deg: f64,
    /// View azimuth relative to the sun's, degrees.
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    pub(crate) azimuth_deg: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub(crate) json: bool,
    /// Query every row of a CSV file (same columns as probe's); one JSON
    /// line per row.
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) batch: Option<std::path::PathBuf>,
}

#[derive(Args)]
pub(crate) struct QueryFogArgs {
    /// The .skytab file.
    #[arg(long)]
    pub(crate) tables: std::path::PathBuf,
    /// Camera altitude above the ground, m.
    #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
    pub(crate) camera_altitude_m: f64,
    /// Great-circle distance along the ground to the target's ground point, m.
    #[arg(long, default_value_t = 20000.0, allow_hyphen_values = true)]
    pub(crate) distance_m: f64,
    /// Direction of the target relative to the sun's azimuth, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) azimuth_deg: f64,
    /// Sun zenith angle, degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub(crate) sun_zenith_deg: f64,
    /// Target altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) target_altitude_m: f64,
    /// Print one JSON object.
    #[arg(long)]
    pub(crate) json: bool,
    /// Query every row of a CSV file (probe-fog's columns); one JSON line per row.
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) batch: Option<std::path::PathBuf>,
}

/// A spectral file's channel wavelengths (centres, nm); `None` for a
/// colour file.
pub(crate) fn wavelengths_nm(sky: &skytables_runtime::Sky<'_>) -> Option<Vec<f32>> {
    (0..sky.channel_count())
        .map(|c| sky.channel_wavelength_nm(c).map(|w| w.0))
        .collect()
}

pub(crate) fn run_query(a: QueryArgs) -> Result<(), Failure> {
    let mut loaded = read_aligned(&a.tables)?;
    let sky = loaded
        .sky()
        .map_err(|e| Failure::Input(format!("{}: {e}", a.tables.display())))?;
    let base = ProbeGeometry {
        altitude_m: check_flag("altitude-m", a.altitude_m)?,
        sun_zenith_deg: check_flag("sun-zenith-deg", a.sun_zenith_deg)?,
        view_zenith_deg: check_flag("view-zenith-deg", a.view_zenith_deg)?,
        azimuth_deg: check_flag("azimuth-deg", a.azimuth_deg)?,
    };
    let answer = |g: &ProbeGeometry| {
        let v = skytables_bake::solvers::probe::view_direction(
            g.view_zenith_deg.to_radians(),
            g.azimuth_deg.to_radians(),
        );
        let s = skytables_bake::solvers::probe::sun_direction(g.sun_zenith_deg.to_radians());
        let view = glam::Vec3::new(v.x as f32, v.y as f32, v.z as f32);
        let sun = glam::Vec3::new(s.x as f32, s.y as f32, s.z as f32);
        let xyz = sky.local_radiance_xyz(g.altitude_m as f32, view, sun);
        let rgb = skytables_formats::colour::xyz_to_linear_srgb(xyz.to_array());
        let mut v = serde_json::json!({
            "tables": a.tables.display().to_string(),
            "method": "tables (runtime)",
            "geometry": g,
            "xyz": xyz.to_array(),
            "srgb_linear": rgb,
            "luminance_cd_m2": skytables_formats::colour::luminance_cd_m2(xyz.y),
            "units": {"xyz": "W m^-2 sr^-1 (CIE 1931)", "srgb_linear": "W m^-2 sr^-1", "luminance_cd_m2": "cd m^-2"},
        });
        if let Some(wavelengths) = wavelengths_nm(&sky) {
            // A spectral file: per channel too, as `probe` prints it.
            let position = glam::Vec3::new(0.0, 0.0, sky.planet_radius_m() + g.altitude_m as f32);
            let mut radiance = vec![0f32; sky.channel_count()];
            sky.radiance_channels(position, view, sun, &mut radiance);
            v["wavelengths_nm"] = serde_json::json!(wavelengths);
            v["radiance"] = serde_json::json!(radiance);
            v["units"]["radiance"] = serde_json::json!("W m^-2 sr^-1 nm^-1");
        }
        v
    };
    if let Some(path) = &a.batch {
        let rows = read_batch(path, &PROBE_COLUMNS)?;
        for row in rows {
            let mut g = base;
            apply_probe_row(&mut g, row);
            emit(&answer(&g).to_string())?;
        }
        return Ok(());
    }
    let v = answer(&base);
    if a.json {
        emit(&v.to_string())
    } else {
        emit(&format!(
            "XYZ {}  linear sRGB {}  luminance {:.6e} cd/m^2",
            v["xyz"],
            v["srgb_linear"],
            v["luminance_cd_m2"].as_f64().unwrap_or(f64::NAN)
        ))
    }
}

pub(crate) fn run_query_fog(a: QueryFogArgs) -> Result<(), Failure> {
    let mut loaded = read_aligned(&a.tables)?;
    let sky = loaded
        .sky()
        .map_err(|e| Failure::Input(format!("{}: {e}", a.tables.display())))?;
    let atm_radius = sky.planet_radius_m() as f64;
    let base = FogGeometry {
        camera_altitude_m: check_flag("camera-altitude-m", a.camera_altitude_m)?,
        distance_m: check_flag("distance-m", a.distance_m)?,
        azimuth_deg: check_flag("azimuth-deg", a.azimuth_deg)?,
        sun_zenith_deg: check_flag("sun-zenith-deg", a.sun_zenith_deg)?,
        target_altitude_m: check_flag("target-altitude-m", a.target_altitude_m)?,
    };
    let answer = |g: &FogGeometry| {
        // The same geometry as probe-fog, on this file's planet.
        let r = atm_radius;
        let camera = glam::DVec3::new(0.0, 0.0, r + g.camera_altitude_m.max(0.0));
        let angle = g.distance_m.max(0.0) / r;
        let az = g.azimuth_deg.to_radians();
        let target = glam::DVec3::new(angle.sin() * az.cos(), angle.sin() * az.sin(), angle.cos())
            * (r + g.target_altitude_m.max(0.0));
        let sun = skytables_bake::solvers::probe::sun_direction(g.sun_zenith_deg.to_radians());
        // In-scatter as XYZ whatever the file's channels (an sRGB bake's
        // are converted, as `query` does; issue 18).
        let (camera, target, sun) = (camera.as_vec3(), target.as_vec3(), sun.as_vec3());
        let (l, t) = sky.fog_xyz(camera, target, sun);
        let rgb = skytables_formats::colour::xyz_to_linear_srgb(l.to_array());
        let mut v = serde_json::json!({
            "tables": a.tables.display().to_string(),
            "method": "tables (runtime)",
            "geometry": g,
            "segment_length_m": (target - camera).length(),
            "inscatter_xyz": l.to_array(),
            "xyz": l.to_array(),
            "srgb_linear": rgb,
            "luminance_cd_m2": skytables_formats::colour::luminance_cd_m2(l.y),
            "transmittance": t.to_array(),
            "transmittance_xyz": t.to_array(),
            "units": {"xyz": "W m^-2 sr^-1 (CIE 1931)", "transmittance": "per channel, sunlight-weighted"},
        });
        if let Some(wavelengths) = wavelengths_nm(&sky) {
            // A spectral file: per channel, as `probe-fog` prints it; the
            // XYZ transmittance stays sunlight-weighted.
            let n = sky.channel_count();
            let (mut inscatter, mut transmittance) = (vec![0f32; n], vec![0f32; n]);
            sky.fog_channels(camera, target, sun, &mut inscatter, &mut transmittance);
            v["wavelengths_nm"] = serde_json::json!(wavelengths);
            v["inscatter"] = serde_json::json!(inscatter);
            v["transmittance"] = serde_json::json!(transmittance);
            v["units"]["inscatter"] = serde_json::json!("W m^-2 sr^-1 nm^-1");
            v["units"]["transmittance"] = serde_json::json!("per channel, at its wavelength");
            v["units"]["transmittance_xyz"] =
                serde_json::json!("per XYZ channel, sunlight-weighted");
        }
        v
    };
    if let Some(path) = &a.batch {
        let rows = read_batch(path, &FOG_COLUMNS)?;
        for row in rows {
            let mut g = base;
            apply_fog_row(&mut g, row);
            emit(&answer(&g).to_string())?;
        }
        return Ok(());
    }
    let v = answer(&base);
    if a.json {
        emit(&v.to_string())
    } else {
        emit(&format!(
            "in-scatter XYZ {}  linear sRGB {}  luminance {:.6e} cd/m^2  transmittance {}",
            v["xyz"],
            v["srgb_linear"],
            v["luminance_cd_m2"].as_f64().unwrap_or(f64::NAN),
            v["transmittance"]
        ))
    }
}
