//! `sky-bake probe` and `probe-fog`: the reference solvers in one
//! direction or along one segment.

use super::{
    FOG_COLUMNS, Failure, PROBE_COLUMNS, apply_fog_row, apply_probe_row, check_flag, emit,
    read_batch,
};
use clap::{Args, ValueEnum};
use skytables_bake::Atmosphere;
use skytables_bake::solvers::mc::McSettings;
use skytables_bake::solvers::probe::{self, FogGeometry, Method, ProbeGeometry};

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum MethodArg {
    /// Quadrature of single scattering, paper eq. (1), converged to 1e-6.
    Single,
    /// Monte Carlo path tracing, all orders, with standard errors.
    Reference,
}

#[derive(Args)]
pub(crate) struct Common {
    /// Atmosphere: a built-in name (earth, earth-hazy, rayleigh) or a TOML file.
    #[arg(long, default_value = "earth")]
    pub(crate) atmosphere: String,
    /// Solver.
    #[arg(long, value_enum, default_value = "reference")]
    pub(crate) method: MethodArg,
    /// Monte Carlo paths per wavelength (reference only).
    #[arg(long, default_value_t = 1 << 16)]
    pub(crate) samples: u64,
    /// Seed of the Monte Carlo streams (same seed, same result).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    pub(crate) json: bool,
    /// Probe every row of a CSV file (header row names the geometry columns
    /// as the flags, with underscores; missing columns take the flag values);
    /// writes one JSON line per row, in row order.
    #[arg(long, value_name = "FILE.csv")]
    pub(crate) batch: Option<std::path::PathBuf>,
}

#[derive(Args)]
pub(crate) struct ProbeArgs {
    #[command(flatten)]
    pub(crate) common: Common,
    /// Viewer altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub(crate) altitude_m: f64,
    /// Sun zenith angle, degrees (above 90: sun below the horizon).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    pub(crate) sun_zenith_deg: f64,
    /// View zenith angle, degrees (0 up, 90 horizon, 180 down).
    #[arg(long, default_value_t = 45.0, allow_hyphen_values = true)]
    pub(crate) view_zenith_deg: f64,
    /// View azimuth relative to the sun's azimuth, degrees (0 toward the sun).
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    pub(crate) azimuth_deg: f64,
}

#[derive(Args)]
pub(crate) struct FogArgs {
    #[command(flatten)]
    pub(crate) common: Common,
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
}

pub(crate) fn settings(c: &Common) -> McSettings {
    McSettings {
        paths_per_wavelength: c.samples.max(2),
        seed: c.seed,
        ..Default::default()
    }
}

pub(crate) fn method(c: &Common) -> Method {
    match c.method {
        MethodArg::Single => Method::Single,
        MethodArg::Reference => Method::Reference,
    }
}

pub(crate) fn load(c: &Common) -> Result<Atmosphere, Failure> {
    Atmosphere::load(&c.atmosphere).map_err(|e| Failure::Input(e.to_string()))
}

pub(crate) fn run_probe(a: ProbeArgs) -> Result<(), Failure> {
    check_flag("samples", a.common.samples as f64)?;
    let atm = load(&a.common)?;
    let base = ProbeGeometry {
        altitude_m: check_flag("altitude-m", a.altitude_m)?,
        sun_zenith_deg: check_flag("sun-zenith-deg", a.sun_zenith_deg)?,
        view_zenith_deg: check_flag("view-zenith-deg", a.view_zenith_deg)?,
        azimuth_deg: check_flag("azimuth-deg", a.azimuth_deg)?,
    };
    let (m, s) = (method(&a.common), settings(&a.common));
    if let Some(path) = &a.common.batch {
        let rows = read_batch(path, &PROBE_COLUMNS)?;
        for row in rows {
            let mut g = base;
            apply_probe_row(&mut g, row);
            let r = probe::probe_radiance(&atm, &g, m, s);
            emit(&probe::radiance_json(&atm, &g, m, &r, s).to_string())?;
        }
        return Ok(());
    }
    let r = probe::probe_radiance(&atm, &base, m, s);
    let v = probe::radiance_json(&atm, &base, m, &r, s);
    if a.common.json {
        emit(&v.to_string())
    } else {
        emit(probe::text_report(&v).trim_end())
    }
}

pub(crate) fn run_fog(a: FogArgs) -> Result<(), Failure> {
    check_flag("samples", a.common.samples as f64)?;
    let atm = load(&a.common)?;
    let base = FogGeometry {
        camera_altitude_m: check_flag("camera-altitude-m", a.camera_altitude_m)?,
        distance_m: check_flag("distance-m", a.distance_m)?,
        azimuth_deg: check_flag("azimuth-deg", a.azimuth_deg)?,
        sun_zenith_deg: check_flag("sun-zenith-deg", a.sun_zenith_deg)?,
        target_altitude_m: check_flag("target-altitude-m", a.target_altitude_m)?,
    };
    let (m, s) = (method(&a.common), settings(&a.common));
    if let Some(path) = &a.common.batch {
        let rows = read_batch(path, &FOG_COLUMNS)?;
        for row in rows {
            let mut g = base;
            apply_fog_row(&mut g, row);
            let (r, t) = probe::probe_fog(&atm, &g, m, s);
            emit(&probe::fog_json(&atm, &g, m, &r, &t, s).to_string())?;
        }
        return Ok(());
    }
    let (r, t) = probe::probe_fog(&atm, &base, m, s);
    let v = probe::fog_json(&atm, &base, m, &r, &t, s);
    if a.common.json {
        emit(&v.to_string())
    } else {
        emit(probe::text_report(&v).trim_end())
    }
}
