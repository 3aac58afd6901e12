//! `sky-bake`: bake sky tables from a physical atmosphere, and probe the
//! reference solvers. A thin main: parse → validate → run → exit code.

use clap::{Args, Parser, Subcommand, ValueEnum};
use skytables_bake::Atmosphere;
use skytables_bake::mc::McSettings;
use skytables_bake::probe::{self, FogGeometry, Method, ProbeGeometry};
use std::io::Write;
use std::process::ExitCode;

/// Exit code for invalid input files (atmosphere description, batch CSV).
const EXIT_INVALID_INPUT: u8 = 1;
/// Exit code for I/O failures (writing output).
const EXIT_IO: u8 = 3;

#[derive(Parser)]
#[command(
    name = "sky-bake",
    version,
    about = "Bake physically based sky tables and probe the reference solvers",
    long_about = "Bake physically based sky tables (Nishita et al. 1996, extended) and probe the \
                  reference solvers.\n\nExit codes: 0 success; 1 invalid input (atmosphere file, \
                  batch CSV); 2 command-line usage error; 3 I/O failure. Data goes to stdout, \
                  diagnostics to stderr."
)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Sky radiance in one direction from the reference solvers (no tables).
    Probe(ProbeArgs),
    /// Aerial perspective (in-scatter and transmittance) between a camera and
    /// a terrain point, from the reference solvers.
    ProbeFog(FogArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Quadrature of single scattering, paper eq. (1), converged to 1e-6.
    Single,
    /// Monte Carlo path tracing, all orders, with standard errors.
    Reference,
}

#[derive(Args)]
struct Common {
    /// Atmosphere: a built-in name (earth, earth-hazy, rayleigh) or a TOML file.
    #[arg(long, default_value = "earth")]
    atmosphere: String,
    /// Solver.
    #[arg(long, value_enum, default_value = "reference")]
    method: MethodArg,
    /// Monte Carlo paths per wavelength (reference only).
    #[arg(long, default_value_t = 1 << 16)]
    samples: u64,
    /// Seed of the Monte Carlo streams (same seed, same result).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print one JSON object on stdout instead of a table.
    #[arg(long)]
    json: bool,
    /// Probe every row of a CSV file (header row names the geometry columns
    /// as the flags, with underscores; missing columns take the flag values);
    /// writes one JSON line per row, in row order.
    #[arg(long, value_name = "FILE.csv")]
    batch: Option<std::path::PathBuf>,
}

#[derive(Args)]
struct ProbeArgs {
    #[command(flatten)]
    common: Common,
    /// Viewer altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    altitude_m: f64,
    /// Sun zenith angle, degrees (above 90: sun below the horizon).
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    sun_zenith_deg: f64,
    /// View zenith angle, degrees (0 up, 90 horizon, 180 down).
    #[arg(long, default_value_t = 45.0, allow_hyphen_values = true)]
    view_zenith_deg: f64,
    /// View azimuth relative to the sun's azimuth, degrees (0 toward the sun).
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    azimuth_deg: f64,
}

#[derive(Args)]
struct FogArgs {
    #[command(flatten)]
    common: Common,
    /// Camera altitude above the ground, m.
    #[arg(long, default_value_t = 1000.0, allow_hyphen_values = true)]
    camera_altitude_m: f64,
    /// Great-circle distance along the ground to the target's ground point, m.
    #[arg(long, default_value_t = 20000.0, allow_hyphen_values = true)]
    distance_m: f64,
    /// Direction of the target relative to the sun's azimuth, degrees.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    azimuth_deg: f64,
    /// Sun zenith angle, degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    sun_zenith_deg: f64,
    /// Target altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    target_altitude_m: f64,
}

enum Failure {
    Input(String),
    Io(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if let Some(n) = cli.threads {
        if n == 0 {
            eprintln!("sky-bake: --threads must be at least 1");
            return ExitCode::from(2);
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let result = match cli.command {
        Command::Probe(a) => run_probe(a),
        Command::ProbeFog(a) => run_fog(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("sky-bake: {msg}");
            ExitCode::from(EXIT_INVALID_INPUT)
        }
        Err(Failure::Io(msg)) => {
            eprintln!("sky-bake: {msg}");
            ExitCode::from(EXIT_IO)
        }
    }
}

fn settings(c: &Common) -> McSettings {
    McSettings {
        paths_per_wavelength: c.samples.max(2),
        seed: c.seed,
    }
}

fn method(c: &Common) -> Method {
    match c.method {
        MethodArg::Single => Method::Single,
        MethodArg::Reference => Method::Reference,
    }
}

fn load(c: &Common) -> Result<Atmosphere, Failure> {
    Atmosphere::load(&c.atmosphere).map_err(|e| Failure::Input(e.to_string()))
}

fn emit(line: &str) -> Result<(), Failure> {
    let mut out = std::io::stdout().lock();
    writeln!(out, "{line}")
        .and_then(|_| out.flush())
        .map_err(|e| Failure::Io(format!("cannot write to stdout: {e}")))
}

/// Reads a batch CSV: the header names columns; returns rows as maps from
/// column to value. Unknown columns are refused.
fn read_batch(
    path: &std::path::Path,
    allowed: &[&str],
) -> Result<Vec<Vec<(String, f64)>>, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Input(format!("batch file {}: {e}", path.display())))?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let Some((_, header)) = lines.next() else {
        return Err(Failure::Input(format!(
            "batch file {}: empty (expected a header row naming columns {})",
            path.display(),
            allowed.join(", ")
        )));
    };
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    for c in &cols {
        if !allowed.contains(&c.as_str()) {
            return Err(Failure::Input(format!(
                "batch file {}: unknown column `{c}` (expected some of {})",
                path.display(),
                allowed.join(", ")
            )));
        }
    }
    let mut rows = Vec::new();
    for (i, line) in lines {
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        if fields.len() != cols.len() {
            return Err(Failure::Input(format!(
                "batch file {} line {}: {} fields for {} columns",
                path.display(),
                i + 1,
                fields.len(),
                cols.len()
            )));
        }
        let mut row = Vec::new();
        for (c, f) in cols.iter().zip(fields) {
            let v: f64 = f
                .parse()
                .ok()
                .filter(|v: &f64| v.is_finite())
                .ok_or_else(|| {
                    Failure::Input(format!(
                        "batch file {} line {}: column `{c}`: `{f}` is not a finite number",
                        path.display(),
                        i + 1
                    ))
                })?;
            row.push((c.clone(), v));
        }
        rows.push(row);
    }
    Ok(rows)
}

fn check_finite(name: &str, v: f64) -> Result<f64, Failure> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Failure::Input(format!(
            "--{name} must be a finite number, got {v}"
        )))
    }
}

fn run_probe(a: ProbeArgs) -> Result<(), Failure> {
    let atm = load(&a.common)?;
    let base = ProbeGeometry {
        altitude_m: check_finite("altitude-m", a.altitude_m)?,
        sun_zenith_deg: check_finite("sun-zenith-deg", a.sun_zenith_deg)?,
        view_zenith_deg: check_finite("view-zenith-deg", a.view_zenith_deg)?,
        azimuth_deg: check_finite("azimuth-deg", a.azimuth_deg)?,
    };
    let (m, s) = (method(&a.common), settings(&a.common));
    if let Some(path) = &a.common.batch {
        let rows = read_batch(
            path,
            &[
                "altitude_m",
                "sun_zenith_deg",
                "view_zenith_deg",
                "azimuth_deg",
            ],
        )?;
        for row in rows {
            let mut g = base;
            for (c, v) in row {
                match c.as_str() {
                    "altitude_m" => g.altitude_m = v,
                    "sun_zenith_deg" => g.sun_zenith_deg = v,
                    "view_zenith_deg" => g.view_zenith_deg = v,
                    _ => g.azimuth_deg = v,
                }
            }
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

fn run_fog(a: FogArgs) -> Result<(), Failure> {
    let atm = load(&a.common)?;
    let base = FogGeometry {
        camera_altitude_m: check_finite("camera-altitude-m", a.camera_altitude_m)?,
        distance_m: check_finite("distance-m", a.distance_m)?,
        azimuth_deg: check_finite("azimuth-deg", a.azimuth_deg)?,
        sun_zenith_deg: check_finite("sun-zenith-deg", a.sun_zenith_deg)?,
        target_altitude_m: check_finite("target-altitude-m", a.target_altitude_m)?,
    };
    let (m, s) = (method(&a.common), settings(&a.common));
    if let Some(path) = &a.common.batch {
        let rows = read_batch(
            path,
            &[
                "camera_altitude_m",
                "distance_m",
                "azimuth_deg",
                "sun_zenith_deg",
                "target_altitude_m",
            ],
        )?;
        for row in rows {
            let mut g = base;
            for (c, v) in row {
                match c.as_str() {
                    "camera_altitude_m" => g.camera_altitude_m = v,
                    "distance_m" => g.distance_m = v,
                    "azimuth_deg" => g.azimuth_deg = v,
                    "sun_zenith_deg" => g.sun_zenith_deg = v,
                    _ => g.target_altitude_m = v,
                }
            }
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
