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
#[command(args_conflicts_with_subcommands = true)]
struct Cli {
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    threads: Option<usize>,
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    bake: BakeArgs,
}

/// The main job: bake tables (used when no subcommand is given).
#[derive(Args)]
struct BakeArgs {
    /// Output folder: writes NAME.skytab and one EXR per table there.
    #[arg(long, value_name = "DIR", default_value = "tables")]
    out: std::path::PathBuf,
    /// Atmosphere: a built-in name (earth, earth-hazy, rayleigh) or a TOML file.
    #[arg(long, default_value = "earth")]
    atmosphere: String,
    /// Highest viewer altitude the tables cover, m (viewers above it, in
    /// space too, are moved to it along their ray) [default: the file's
    /// [scene] value, else 100000].
    #[arg(long)]
    max_altitude_m: Option<f64>,
    /// Lowest sun elevation the tables cover, degrees [default: [scene], else -10].
    #[arg(long, allow_hyphen_values = true)]
    min_sun_elevation_deg: Option<f64>,
    /// Longest aerial-perspective distance, m [default: [scene], else 100000].
    #[arg(long)]
    fog_distance_m: Option<f64>,
    /// Stop adding scattering orders when the ones left out would add less
    /// than this fraction of the running total in each of CIE X, Y and Z
    /// (estimated per wavelength as a geometric tail of the last two
    /// orders) [default: [scene], else 0.001].
    #[arg(long)]
    tolerance: Option<f64>,
    /// Highest scattering order computed (at least 1) [default: as many as
    /// converge to --tolerance, up to 40; or what --scene keeps]. A bake
    /// whose orders do not converge within the default limit, or whose
    /// orders stop shrinking, fails and writes nothing.
    #[arg(long)]
    max_order: Option<u32>,
    /// Bake for a scene (ground-day, ground-twilight, flight, high, space):
    /// its altitude and sun range and the features docs/scenes.md shows it
    /// needs (flags still override the coverage, --max-order and
    /// --precision).
    #[arg(long)]
    scene: Option<String>,
    /// Sampling ray directions M (8: the paper's; 14, 26: cube sets; other:
    /// Fibonacci) [default: the resolution's: 26 (default, large), 8 (small)].
    #[arg(long)]
    directions: Option<u32>,
    /// Lines marched per direction's cell (1: the paper's single sampling
    /// ray; default: the resolution's).
    #[arg(long)]
    lines_per_direction: Option<u32>,
    /// Lines per direction's cell from scattering order 3 on (smoother
    /// light; at most --lines-per-direction) [default: the resolution's].
    #[arg(long)]
    late_lines_per_direction: Option<u32>,
    /// Table resolution.
    #[arg(long, value_enum, default_value = "default")]
    resolution: ResolutionArg,
    /// Where single scattering takes the sun's attenuation from: the
    /// paper's summed shadow table, or an (r, mu) column table of 64 x 256
    /// [default: the resolution's: r-mu for default and large (as accurate,
    /// 10 % faster), shadow-table for small].
    #[arg(long, value_enum)]
    sun_columns: Option<SunColumnsArg>,
    /// Spectral sampling: the bake works in this many equal wavelength
    /// bins over the atmosphere's span (0: the atmosphere's own samples)
    /// [default: the resolution's: 15 (default), the atmosphere's (small,
    /// large, and spectral channels)].
    #[arg(long)]
    spectral_bins: Option<u32>,
    /// Output channels [default: [scene], else xyz].
    #[arg(long, value_enum)]
    channels: Option<ChannelsArg>,
    /// Keep the bake's wavelengths as the tables' channels (same as
    /// --channels spectral).
    #[arg(long)]
    spectral: bool,
    /// Storage precision of the grid tables: f16 halves the file (values
    /// rounded to 11 significant bits; see data-schema.md) [default:
    /// [scene] precision, else f32].
    #[arg(long, value_enum)]
    precision: Option<PrecisionArg>,
    /// Do not write the EXR copies.
    #[arg(long)]
    no_exr: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    json: bool,
    /// No progress bars and no summary.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum ResolutionArg {
    /// Small tables (previews, tests): about a second.
    Small,
    /// The default tables.
    Default,
    /// Larger tables: slower and bigger.
    Large,
}

#[derive(Clone, Copy, ValueEnum)]
enum SunColumnsArg {
    /// The paper's summed shadow table over (r_c, z).
    ShadowTable,
    /// A 64 x 256 table over the ray's (r, mu), bilinear.
    RMu,
}

#[derive(Clone, Copy, ValueEnum)]
enum PrecisionArg {
    /// Every table in f32.
    F32,
    /// Grid tables in f16 where their values fit its normal range.
    F16,
}

#[derive(Clone, Copy, ValueEnum)]
enum ChannelsArg {
    /// CIE 1931 XYZ.
    Xyz,
    /// Linear sRGB (Rec. 709 primaries, D65).
    Srgb,
    /// The bake's wavelengths.
    Spectral,
}

#[derive(Subcommand)]
enum Command {
    /// Print a table file's header, sections, axes, checksums and bake description.
    Inspect(InspectArgs),
    /// Measure a baked file against the Monte Carlo reference on the fixed
    /// probe set (520 geometries; median and 99th percentile errors).
    Accuracy(AccuracyArgs),
    /// Sky radiance in one direction from baked tables, through the runtime
    /// crate (what a simulator gets); same geometry and JSON as `probe`.
    Query(QueryArgs),
    /// Aerial perspective from baked tables through the runtime crate; same
    /// geometry and JSON fields as `probe-fog`.
    QueryFog(QueryFogArgs),
    /// Sky radiance in one direction from the reference solvers (no tables).
    Probe(ProbeArgs),
    /// Aerial perspective (in-scatter and transmittance) between a camera and
    /// a terrain point, from the reference solvers.
    ProbeFog(FogArgs),
    /// Speed against accuracy over bake settings (directions, orders,
    /// resolutions, wavelengths): bake seconds, bytes, query ns and error
    /// against the stored reference; CSV and SVG chart with the Pareto front.
    Evaluate(EvaluateArgs),
    /// What each scene needs: for the scenes ground-day, ground-twilight,
    /// flight, high and space, the error of leaving out each feature
    /// (ozone, orders > 2, ground albedo, multiple scattering, spectral
    /// folding, f32 storage): relative luminance and CIEDE2000 of the
    /// tone-mapped pixel; writes scenes.csv and scenes.md.
    Scenes(ScenesArgs),
    /// Render the sky (and optionally a synthetic terrain) to a PNG through
    /// the runtime crate: fisheye, panorama or camera view, sun disk, Hable
    /// filmic tone mapping.
    Render(RenderArgs),
}

#[derive(Args)]
struct EvaluateArgs {
    /// The clear (`earth`) reference: an accuracy run's per-probe CSV (its
    /// probes are the probe set taken with --stride) [default: the copy of
    /// docs/data/accuracy-probes-default.csv built into the binary, so an
    /// installed sky-bake evaluates anywhere; `earth-hazy`'s is always the
    /// built-in docs/data/accuracy-probes-earth-hazy.csv].
    #[arg(long)]
    reference_csv: Option<std::path::PathBuf>,
    /// The atmospheres to measure every setting in, comma-separated, from
    /// the built-in `earth` and `earth-hazy` [default: both].
    #[arg(long, value_delimiter = ',', default_values_t = ["earth".to_string(), "earth-hazy".to_string()])]
    atmospheres: Vec<String>,
    /// The stride of the reference CSV's probes.
    #[arg(long, default_value_t = 2)]
    stride: usize,
    /// Folder for evaluation.csv, evaluation.svg and evaluation.png.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Only the first N settings (quick checks).
    #[arg(long)]
    limit: Option<usize>,
    /// Redraw evaluation.svg and evaluation.png in --out from this
    /// evaluation.csv instead of measuring (nothing is baked).
    #[arg(long)]
    chart_from: Option<std::path::PathBuf>,
}

#[derive(Args)]
struct ScenesArgs {
    /// Folder for scenes.csv and scenes.md.
    #[arg(long)]
    out: std::path::PathBuf,
}

#[derive(Clone, Copy, ValueEnum)]
enum ViewArg {
    /// The upper hemisphere, zenith at the centre, north up.
    Fisheye,
    /// All directions, equirectangular (azimuth across, elevation down).
    Panorama,
    /// A pinhole camera (--fov-deg, --yaw-deg, --pitch-deg).
    Camera,
}

#[derive(Args)]
struct RenderArgs {
    /// The .skytab file (colour channels).
    #[arg(long)]
    tables: std::path::PathBuf,
    /// Viewer altitude above the ground (or the terrain under it), m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    altitude_m: f64,
    /// Sun elevation above the horizon, degrees (negative: below).
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    sun_elevation_deg: f64,
    /// Sun azimuth, degrees from north toward east.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    sun_azimuth_deg: f64,
    /// Projection.
    #[arg(long, value_enum, default_value_t = ViewArg::Fisheye)]
    view: ViewArg,
    /// Camera: horizontal field of view, degrees.
    #[arg(long, default_value_t = 60.0)]
    fov_deg: f64,
    /// Camera: azimuth of the view's centre, degrees from north.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    yaw_deg: f64,
    /// Camera: elevation of the view's centre, degrees.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pitch_deg: f64,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1024x512")]
    size: String,
    /// Exposure multiplier applied to linear radiance (W m⁻² sr⁻¹) before
    /// the tone curve; default: automatic (0.4 over the median pixel
    /// luminance).
    #[arg(long)]
    exposure: Option<f64>,
    /// Draw the synthetic terrain (ridged noise, lit and fogged from the
    /// tables).
    #[arg(long)]
    terrain: bool,
    /// The PNG to write.
    #[arg(long)]
    out: std::path::PathBuf,
    /// Also write the linear sRGB radiance (before exposure) as OpenEXR.
    #[arg(long)]
    exr: Option<std::path::PathBuf>,
    /// Also render the same view with the Monte Carlo reference (sky only,
    /// no sun disk, no terrain) to this PNG, at the same exposure.
    #[arg(long)]
    reference_out: Option<std::path::PathBuf>,
    /// With --reference-out: the false-colour relative error of the tables'
    /// luminance against the reference (blue −10 %, white 0, red +10 %; a
    /// legend strip at the bottom) to this PNG.
    #[arg(long)]
    error_out: Option<std::path::PathBuf>,
    /// The atmosphere the tables were baked from (for the reference).
    #[arg(long, default_value = "earth")]
    atmosphere: String,
    /// Reference paths per wavelength per pixel.
    #[arg(long, default_value_t = 1024)]
    samples: u64,
}

#[derive(Args)]
struct InspectArgs {
    /// The .skytab file.
    file: std::path::PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Also verify every section's checksum.
    #[arg(long)]
    verify: bool,
}

#[derive(Args)]
struct AccuracyArgs {
    /// The .skytab file(s) (3 channels, XYZ); several are compared against
    /// one reference pass.
    #[arg(long, required_unless_present = "single_speed")]
    tables: Vec<std::path::PathBuf>,
    /// The atmosphere it was baked from.
    #[arg(long, default_value = "earth")]
    atmosphere: String,
    /// Monte Carlo paths per wavelength per probe.
    #[arg(long, default_value_t = 2048)]
    samples: u64,
    /// Seed of the reference.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Recompute probes whose reference standard error exceeds 1 % of Y
    /// with 16 times the paths.
    #[arg(long)]
    refine: bool,
    /// Use only every k-th probe (quick checks).
    #[arg(long, default_value_t = 1)]
    stride: usize,
    /// Write the per-probe results as CSV here.
    #[arg(long)]
    csv: Option<std::path::PathBuf>,
    /// Take the reference from an earlier run's CSV (its ref_* columns;
    /// its probes must be this run's, e.g. the same --stride) instead of
    /// computing it: comparing new tables then takes a second.
    /// docs/data/accuracy-probes-default.csv is one (--stride 2, 2048
    /// paths, --refine).
    #[arg(long)]
    reference_csv: Option<std::path::PathBuf>,
    /// Instead: time single scattering through the shadow table against the
    /// same march with direct sun integration (paper §4's speed-up).
    #[arg(long)]
    single_speed: bool,
    /// Only probes with the viewer at or below this altitude, m (each
    /// file's own scene also limits its probes).
    #[arg(long)]
    max_altitude_m: Option<f64>,
    /// Only probes with the sun at or above this elevation, degrees.
    #[arg(long)]
    min_sun_elevation_deg: Option<f64>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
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
struct QueryArgs {
    /// The .skytab file.
    #[arg(long)]
    tables: std::path::PathBuf,
    /// Viewer altitude above the ground, m.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    altitude_m: f64,
    /// Sun zenith angle, degrees.
    #[arg(long, default_value_t = 30.0, allow_hyphen_values = true)]
    sun_zenith_deg: f64,
    /// View zenith angle, degrees.
    #[arg(long, default_value_t = 45.0, allow_hyphen_values = true)]
    view_zenith_deg: f64,
    /// View azimuth relative to the sun's, degrees.
    #[arg(long, default_value_t = 90.0, allow_hyphen_values = true)]
    azimuth_deg: f64,
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Query every row of a CSV file (same columns as probe's); one JSON
    /// line per row.
    #[arg(long, value_name = "FILE.csv")]
    batch: Option<std::path::PathBuf>,
}

#[derive(Args)]
struct QueryFogArgs {
    /// The .skytab file.
    #[arg(long)]
    tables: std::path::PathBuf,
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
    /// Print one JSON object.
    #[arg(long)]
    json: bool,
    /// Query every row of a CSV file (probe-fog's columns); one JSON line per row.
    #[arg(long, value_name = "FILE.csv")]
    batch: Option<std::path::PathBuf>,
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
        if let Err(Failure::Input(msg)) = check_flag("threads", n as f64) {
            eprintln!("sky-bake: {msg}");
            return ExitCode::from(EXIT_INVALID_INPUT);
        }
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global();
    }
    let result = match cli.command {
        None => run_bake(cli.bake),
        Some(Command::Inspect(a)) => run_inspect(a),
        Some(Command::Accuracy(a)) => run_accuracy(a),
        Some(Command::Query(a)) => run_query(a),
        Some(Command::QueryFog(a)) => run_query_fog(a),
        Some(Command::Probe(a)) => run_probe(a),
        Some(Command::ProbeFog(a)) => run_fog(a),
        Some(Command::Render(a)) => run_render(a),
        Some(Command::Evaluate(a)) => run_evaluate(a),
        Some(Command::Scenes(a)) => run_scenes(a),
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
    match writeln!(out, "{line}").and_then(|_| out.flush()) {
        Ok(()) => Ok(()),
        // The reader closed the pipe (`sky-bake … | head`): its choice,
        // not an error; stop quietly.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => std::process::exit(0),
        Err(e) => Err(Failure::Io(format!("cannot write to stdout: {e}"))),
    }
}

/// Reads a batch CSV: the header names columns; returns rows as maps from
/// column to value. Unknown columns are refused.
fn read_batch(
    path: &std::path::Path,
    allowed: &[&str],
) -> Result<Vec<Vec<(String, f64)>>, Failure> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Failure::Io(format!("cannot read batch file {}: {e}", path.display())))?;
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
            let source = format!("batch file {} line {}: column `{c}`", path.display(), i + 1);
            let v = skytables_bake::flags::check(&c.replace('_', "-"), &source, v)
                .map_err(Failure::Input)?;
            row.push((c.clone(), v));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Batch columns of `probe` and `query`.
const PROBE_COLUMNS: [&str; 4] = [
    "altitude_m",
    "sun_zenith_deg",
    "view_zenith_deg",
    "azimuth_deg",
];
/// Batch columns of `probe-fog` and `query-fog`.
const FOG_COLUMNS: [&str; 5] = [
    "camera_altitude_m",
    "distance_m",
    "azimuth_deg",
    "sun_zenith_deg",
    "target_altitude_m",
];

/// Overrides a probe geometry with a batch row's columns.
fn apply_probe_row(g: &mut ProbeGeometry, row: Vec<(String, f64)>) {
    for (c, v) in row {
        match c.as_str() {
            "altitude_m" => g.altitude_m = v,
            "sun_zenith_deg" => g.sun_zenith_deg = v,
            "view_zenith_deg" => g.view_zenith_deg = v,
            _ => g.azimuth_deg = v,
        }
    }
}

/// Overrides a fog geometry with a batch row's columns.
fn apply_fog_row(g: &mut FogGeometry, row: Vec<(String, f64)>) {
    for (c, v) in row {
        match c.as_str() {
            "camera_altitude_m" => g.camera_altitude_m = v,
            "distance_m" => g.distance_m = v,
            "azimuth_deg" => g.azimuth_deg = v,
            "sun_zenith_deg" => g.sun_zenith_deg = v,
            _ => g.target_altitude_m = v,
        }
    }
}

/// `v` if it lies in flag `name`'s range ([`skytables_bake::flags`]), else
/// an input failure naming the flag, the value and the range.
fn check_flag(name: &str, v: f64) -> Result<f64, Failure> {
    skytables_bake::flags::check(name, &format!("--{name}"), v).map_err(Failure::Input)
}

/// As [`check_flag`] for a count flag given (or not).
fn check_count(name: &str, v: Option<impl Into<f64> + Copy>) -> Result<(), Failure> {
    if let Some(v) = v {
        check_flag(name, v.into())?;
    }
    Ok(())
}

fn run_probe(a: ProbeArgs) -> Result<(), Failure> {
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

fn run_fog(a: FogArgs) -> Result<(), Failure> {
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

fn run_bake(a: BakeArgs) -> Result<(), Failure> {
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
    skytables_bake::skytab::write_atomic(&path, &bytes)
        .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
    let mut exr_files = Vec::new();
    if !a.no_exr {
        let species: Vec<String> = atm.species.iter().map(|s| s.name.clone()).collect();
        for s in baked.sections.iter().filter(|s| !s.values.is_empty()) {
            let file = a.out.join(format!("{name}.{}.exr", s.name));
            let names =
                skytables_bake::exr_out::channel_names(s, &atm.wavelengths.centers_nm, &species);
            skytables_bake::exr_out::write_section(&file, s, &names)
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
fn bake_scene_defaults(
    a: &BakeArgs,
) -> Result<Option<skytables_bake::scenes::SceneDefaults>, Failure> {
    use skytables_bake::scenes;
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
fn bake_atmosphere(
    a: &BakeArgs,
    scene_defaults: Option<&skytables_bake::scenes::SceneDefaults>,
) -> Result<Atmosphere, Failure> {
    use skytables_bake::scenes;
    Ok(match scene_defaults {
        None => Atmosphere::load(&a.atmosphere).map_err(|e| Failure::Input(e.to_string()))?,
        Some(sd) => {
            let text = match skytables_bake::config::preset_toml(&a.atmosphere) {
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
fn bake_scene(
    a: &BakeArgs,
    atm: &Atmosphere,
    scene_defaults: Option<&skytables_bake::scenes::SceneDefaults>,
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
fn bake_settings(
    a: &BakeArgs,
    atm: &Atmosphere,
    scene: skytables_bake::tables::bake::Scene,
    scene_defaults: Option<&skytables_bake::scenes::SceneDefaults>,
) -> Result<(skytables_bake::tables::bake::BakeSettings, Option<u32>), Failure> {
    use skytables_bake::scenes::Feature;
    use skytables_bake::tables::bake::{self, BakeSettings, Resolution};
    use skytables_bake::tables::fold::Channels;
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
fn bake_summary(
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
        text.push_str(&format!(" {}: {s:.3}", i + 1));
    }
    if let Some(note) = truncated_note {
        text.push_str(&format!("\n{note}"));
    }
    text.push_str(&format!("\n{} EXR files beside it\n", exr_files.len()));
    emit(text.trim_end())
}

/// The orders' shares by luminance as text ("1: 44.9 %, 2: 22.7 %, …").
fn shares_text(shares: &[f64]) -> String {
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
fn check_convergence(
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

/// One axis as `inspect` prints it: its node count and what it spans, in
/// its own quantity and units (cosines with their angles, radii as
/// altitudes), not the raw `lo`/`hi` parameters (radii on cosine axes).
/// `planet_top`: the file's planet and top radii, m.
fn axis_range_text(
    count: u32,
    mapping: skytables_formats::layout::AxisMapping,
    lo: f64,
    hi: f64,
    planet_top: Option<(f64, f64)>,
) -> String {
    use skytables_formats::layout::AxisMapping::*;
    let km = |m: f64| format!("{:.3} km", m / 1000.0);
    let altitude = |r: f64| match planet_top {
        Some((planet, _)) => km(r - planet),
        None => format!("r = {r} m"),
    };
    let elevation = |mu: f64| 90.0 - mu.clamp(-1.0, 1.0).acos().to_degrees();
    let what = match mapping {
        Linear => format!("linear from {lo} to {hi}"),
        Radius => format!(
            "altitude {} to {} (uniform in sqrt(r² − R²))",
            km(0.0),
            km(hi - lo)
        ),
        ViewCosineSplit => "view zenith cosine −1 to 1, half the nodes rays that meet the ground, half rays that do not (split at the horizon)".to_string(),
        SunCosine => format!(
            "sun zenith cosine {lo:.4} to {hi} (sun elevation {:.1}° to 90°; Bruneton's, dense near the horizon)",
            elevation(lo)
        ),
        TransmittanceCosine => {
            "zenith cosine from the horizon to straight up, uniform in the distance to the top"
                .to_string()
        }
        ShadowRadius => format!(
            "distance from the sun axis {} to {} (quadratic about the planet radius)",
            km(0.0),
            km(hi)
        ),
        ShadowHeight => format!(
            "position along the sun axis, quadratic in altitude from the chord's lowest point up to {}",
            altitude(hi)
        ),
        Index => format!("index 0 to {}", count.saturating_sub(1)),
        DistanceQuadratic => format!("distance 0 to {} (quadratic)", km(hi)),
        CosineQuadratic => "view zenith cosine −1 to 1, crowded toward the horizontal (μ = sign(u) u²)".to_string(),
    };
    format!("{count} × {what}")
}

/// `inspect`'s text report from its JSON report `v`: the header line, each
/// section with its axes, the description.
fn inspect_text(v: &serde_json::Value) -> String {
    let mut t = format!(
        "{}: skytab {} , {} bytes, {} sections, made by {}, description hash {}\n",
        v["file"].as_str().unwrap_or(""),
        v["format_version"].as_str().unwrap_or(""),
        v["bytes"],
        v["section_count"],
        v["bake_tool_version"].as_str().unwrap_or(""),
        v["description_hash"].as_str().unwrap_or("")
    );
    for s in v["sections"].as_array().unwrap() {
        let axes: Vec<String> = s["axes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|ax| ax["range"].as_str().unwrap_or("").to_string())
            .collect();
        t.push_str(&format!(
            "  [{}] {} (tag {}) {} x {} ({}) at {} len {} checksum {}{}\n      axes: {}\n",
            s["index"],
            s["kind"].as_str().unwrap_or(""),
            s["tag"],
            s["element"].as_str().unwrap_or(""),
            s["channels"],
            s["channel_layout"].as_str().unwrap_or(""),
            s["offset"],
            s["length"],
            s["checksum"].as_str().unwrap_or(""),
            match s["checksum_ok"].as_bool() {
                Some(true) => " ok",
                Some(false) => " MISMATCH",
                None => "",
            },
            if axes.is_empty() {
                "none".to_string()
            } else {
                axes.join("; ")
            }
        ));
    }
    t.push_str(&format!("description: {}\n", v["description"]));
    t
}

fn run_inspect(a: InspectArgs) -> Result<(), Failure> {
    use skytables_formats::layout::{AxisMapping, ChannelLayout, ElementType, SectionKind};
    let bytes = std::fs::read(&a.file)
        .map_err(|e| Failure::Io(format!("cannot read {}: {e}", a.file.display())))?;
    let parsed = skytables_bake::skytab::parse(&bytes)
        .map_err(|e| Failure::Input(format!("{}: {e}", a.file.display())))?;
    let h = &parsed.header;
    let version = String::from_utf8_lossy(&h.bake_tool_version)
        .trim_end_matches('\0')
        .to_string();
    let seal_ok = skytables_formats::layout::check_seal(&bytes, h);
    if a.verify {
        if let Err(what) = seal_ok {
            return Err(Failure::Input(format!(
                "{}: the {what} checksum does not match",
                a.file.display()
            )));
        }
    }
    let mut sections = Vec::new();
    let mut description = serde_json::Value::Null;
    // The planet and top radii (every sky section's view axis carries them).
    let planet_top = parsed.entries.iter().find_map(|e| {
        e.axes[..e.axis_count as usize]
            .iter()
            .find(|ax| ax.mapping == AxisMapping::ViewCosineSplit)
            .map(|ax| (ax.lo, ax.hi))
    });
    for (i, e) in parsed.entries.iter().enumerate() {
        let kind = SectionKind::from_code(e.kind);
        let data = &bytes[e.offset as usize..(e.offset + e.length) as usize];
        let ok = skytables_formats::layout::fnv1a64(data) == e.checksum;
        if a.verify && !ok {
            return Err(Failure::Input(format!("section {i}: checksum mismatch")));
        }
        if kind == Some(SectionKind::Metadata) {
            description = serde_json::from_slice(data).unwrap_or(serde_json::Value::Null);
        }
        sections.push(serde_json::json!({
            "index": i,
            "kind": kind.map(|k| k.name()).unwrap_or("unknown"),
            "kind_code": e.kind,
            "tag": e.tag,
            "element": ElementType::from_code(e.element).map(|t| format!("{t:?}")),
            "channels": e.channel_count,
            "channel_layout": ChannelLayout::from_code(e.channels_layout).map(|l| l.name()),
            "axes": e.axes[..e.axis_count as usize].iter().map(|ax| serde_json::json!({
                "count": ax.count,
                "mapping": AxisMapping::name(ax.mapping),
                "lo": ax.lo,
                "hi": ax.hi,
                "range": axis_range_text(ax.count, ax.mapping, ax.lo, ax.hi, planet_top),
            })).collect::<Vec<_>>(),
            "offset": e.offset,
            "length": e.length,
            "checksum": format!("{:016x}", e.checksum),
            "checksum_ok": if a.verify { Some(ok) } else { None },
        }));
    }
    let v = serde_json::json!({
        "file": a.file.display().to_string(),
        "format_version": format!("{}.{}", h.major, h.minor),
        "bytes": bytes.len(),
        "section_count": h.section_count,
        "flags": h.flags,
        "bake_tool_version": version,
        "description_hash": format!("{:016x}", h.description_hash),
        "header_checksums_ok": if a.verify { Some(seal_ok.is_ok()) } else { None },
        "sections": sections,
        "description": description,
    });
    if a.json {
        return emit(&v.to_string());
    }
    emit(inspect_text(&v).trim_end())
}

/// `accuracy --single-speed`: paper §4's shadow-table single scattering
/// timed and measured against direct integration of the sun's path.
fn run_single_speed(atm: &Atmosphere, json: bool) -> Result<(), Failure> {
    let s = skytables_bake::accuracy::single_speed(atm, 40);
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
fn accuracy_tables(
    a: &AccuracyArgs,
) -> Result<
    Vec<(
        std::path::PathBuf,
        skytables_bake::tables::eval::TableSky,
        skytables_bake::accuracy::Coverage,
    )>,
    Failure,
> {
    use skytables_bake::accuracy;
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
fn write_accuracy_csv(
    csv: &std::path::Path,
    report: &skytables_bake::accuracy::Report,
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

fn run_accuracy(a: AccuracyArgs) -> Result<(), Failure> {
    use skytables_bake::accuracy;
    check_flag("samples", a.samples as f64)?;
    check_flag("stride", a.stride as f64)?;
    if let Some(v) = a.max_altitude_m {
        check_flag("max-altitude-m", v)?;
    }
    if let Some(v) = a.min_sun_elevation_deg {
        check_flag("min-sun-elevation-deg", v)?;
    }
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
    };
    let reference = match &a.reference_csv {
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
        let line = |name: &str, s: &[skytables_bake::accuracy::Stats; 3]| {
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

fn stats_median_se(r: &skytables_bake::accuracy::Reference) -> f64 {
    skytables_bake::accuracy::stats(
        r.xyz
            .iter()
            .zip(&r.xyz_std_error)
            .map(|(x, e)| e[1] / x[1])
            .collect(),
    )
    .median
}

/// Reads a table file for the runtime: a 4-byte-aligned copy (the runtime
/// casts f32 sections in place) and the buffer f16 tables widen into.
fn read_aligned(path: &std::path::Path) -> Result<skytables_bake::skytab::Loaded, Failure> {
    let bytes = std::fs::read(path)
        .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?;
    Ok(skytables_bake::skytab::Loaded::new(&bytes))
}

/// A spectral file's channel wavelengths (centres, nm); `None` for a
/// colour file.
fn wavelengths_nm(sky: &skytables_runtime::Sky<'_>) -> Option<Vec<f32>> {
    (0..sky.channel_count())
        .map(|c| sky.channel_wavelength_nm(c).map(|w| w.0))
        .collect()
}

fn run_query(a: QueryArgs) -> Result<(), Failure> {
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
        let v = skytables_bake::probe::view_direction(
            g.view_zenith_deg.to_radians(),
            g.azimuth_deg.to_radians(),
        );
        let s = skytables_bake::probe::sun_direction(g.sun_zenith_deg.to_radians());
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

fn run_query_fog(a: QueryFogArgs) -> Result<(), Failure> {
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
        let sun = skytables_bake::probe::sun_direction(g.sun_zenith_deg.to_radians());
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

/// Writes 8-bit RGB pixels (row-major) as a PNG.
/// The I/O failure of an output that could not be written, named by its
/// final path (not the staged one).
fn cannot_write(path: &std::path::Path) -> impl Fn(String) -> Failure + '_ {
    move |e| Failure::Io(format!("cannot write {}: {e}", path.display()))
}

fn save_png(path: &std::path::Path, rgb: &[u8], width: usize, height: usize) -> Result<(), String> {
    image::save_buffer(
        path,
        rgb,
        width as u32,
        height as u32,
        image::ExtendedColorType::Rgb8,
    )
    .map_err(|e| e.to_string())
}

/// Outputs written beside their final names and moved into place only once
/// every one of them is written: a command that fails part way leaves none
/// of its outputs (the temporary files are removed when this is dropped).
#[derive(Default)]
struct StagedOutputs {
    /// (temporary, final) paths, in the order staged.
    moves: Vec<(std::path::PathBuf, std::path::PathBuf)>,
}

impl StagedOutputs {
    /// A temporary path beside `path` with the same extension (the image
    /// writers choose the format by it).
    fn stage(&mut self, path: &std::path::Path) -> std::path::PathBuf {
        let stem = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let ext = path
            .extension()
            .map(|e| format!(".{}", e.to_string_lossy()))
            .unwrap_or_default();
        let temp = path.with_file_name(format!(".{stem}.partial-{}{ext}", std::process::id()));
        self.moves.push((temp.clone(), path.to_path_buf()));
        temp
    }

    /// Moves every staged output to its final name.
    fn commit(mut self) -> Result<(), Failure> {
        for (temp, path) in std::mem::take(&mut self.moves) {
            std::fs::rename(&temp, &path).map_err(|e| {
                let _ = std::fs::remove_file(&temp);
                Failure::Io(format!("cannot write {}: {e}", path.display()))
            })?;
        }
        Ok(())
    }
}

impl Drop for StagedOutputs {
    fn drop(&mut self) {
        for (temp, _) in &self.moves {
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// `render`'s picture size from `--size` and the check of every numeric
/// flag against its range, before any table is read.
fn render_size(a: &RenderArgs) -> Result<(usize, usize), Failure> {
    let size = a
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse::<usize>().ok()?, h.parse::<usize>().ok()?)))
        .ok_or_else(|| {
            Failure::Input(format!(
                "--size must be WIDTHxHEIGHT in pixels (e.g. 1024x512), got `{}`",
                a.size
            ))
        })?;
    for (name, v) in [("width", size.0), ("height", size.1)] {
        skytables_bake::flags::check(name, &format!("--size's {name}"), v as f64)
            .map_err(Failure::Input)?;
    }
    for (name, v) in [
        ("altitude-m", a.altitude_m),
        ("sun-elevation-deg", a.sun_elevation_deg),
        ("sun-azimuth-deg", a.sun_azimuth_deg),
        ("fov-deg", a.fov_deg),
        ("yaw-deg", a.yaw_deg),
        ("pitch-deg", a.pitch_deg),
        ("samples", a.samples as f64),
    ] {
        check_flag(name, v)?;
    }
    if let Some(e) = a.exposure {
        check_flag("exposure", e)?;
    }
    Ok(size)
}

fn run_render(a: RenderArgs) -> Result<(), Failure> {
    use skytables_bake::render::{self, Projection, Scene};
    let size = render_size(&a)?;
    let mut loaded = read_aligned(&a.tables)?;
    let sky = loaded
        .sky()
        .map_err(|e| Failure::Input(format!("{}: {e}", a.tables.display())))?;
    let projection = match a.view {
        ViewArg::Fisheye => Projection::Fisheye,
        ViewArg::Panorama => Projection::Panorama,
        ViewArg::Camera => Projection::Camera {
            fov_deg: a.fov_deg as f32,
            yaw_deg: a.yaw_deg as f32,
            pitch_deg: a.pitch_deg as f32,
        },
    };
    let scene = Scene {
        altitude_m: a.altitude_m as f32,
        sun_elevation_deg: a.sun_elevation_deg as f32,
        sun_azimuth_deg: a.sun_azimuth_deg as f32,
        projection,
        size,
        terrain: a.terrain,
    };
    let hdr = render::render(&sky, &scene);
    let exposure = match a.exposure {
        Some(e) => e as f32,
        None => render::auto_exposure(&hdr),
    };
    let pixels = render::tone_map(&hdr, exposure);
    let mut outputs = StagedOutputs::default();
    save_png(&outputs.stage(&a.out), &pixels, size.0, size.1).map_err(cannot_write(&a.out))?;
    if let Some(path) = &a.exr {
        skytables_bake::exr_out::write_rgb(&outputs.stage(path), size.0, size.1, &hdr)
            .map_err(cannot_write(path))?;
    }
    if let Some(ref_path) = &a.reference_out {
        let atm = skytables_bake::Atmosphere::load(&a.atmosphere)
            .map_err(|e| Failure::Input(e.to_string()))?;
        let sky_only = Scene {
            terrain: false,
            ..scene
        };
        let reference = render::reference_picture(&atm, &sky_only, a.samples.max(1), 1);
        let tables = render::tables_picture(&sky, &sky_only);
        save_png(
            &outputs.stage(ref_path),
            &render::tone_map(&reference, exposure),
            size.0,
            size.1,
        )
        .map_err(cannot_write(ref_path))?;
        if let Some(err_path) = &a.error_out {
            let (pixels, median, p99) = render::error_picture(&tables, &reference, size, 0.10);
            save_png(&outputs.stage(err_path), &pixels, size.0, size.1 + 6)
                .map_err(cannot_write(err_path))?;
            eprintln!(
                "sky-bake render: tables against the reference ({} paths per wavelength per pixel): luminance error median {:.2} %, p99 {:.2} %",
                a.samples,
                100.0 * median,
                100.0 * p99
            );
        }
    }
    outputs.commit()?;
    eprintln!(
        "sky-bake render: wrote {} ({}x{}, exposure {:.4})",
        a.out.display(),
        size.0,
        size.1,
        exposure
    );
    Ok(())
}

fn run_scenes(a: ScenesArgs) -> Result<(), Failure> {
    use skytables_bake::scenes;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::Io(format!("cannot create {}: {e}", a.out.display())))?;
    let start = std::time::Instant::now();
    let mut tables = Vec::new();
    for preset in scenes::ATMOSPHERES {
        tables.push(
            scenes::measure(preset, &mut |stage| {
                eprintln!(
                    "sky-bake scenes: {preset}: {stage} ({:.0} s)",
                    start.elapsed().as_secs_f64()
                )
            })
            .map_err(Failure::Input)?,
        );
    }
    let write = |name: &str, body: String| {
        let path = a.out.join(name);
        std::fs::write(&path, body)
            .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))
    };
    write("scenes.csv", scenes::csv(&tables))?;
    let md: Vec<String> = tables.iter().map(scenes::markdown).collect();
    let md = md.join("\n");
    write("scenes.md", md.clone())?;
    println!("{md}");
    let differs: Vec<String> = tables
        .iter()
        .flat_map(|t| t.cells.iter().map(move |c| (t, c)))
        .filter(|(_, c)| c.keep != c.default_keeps)
        .map(|(t, c)| format!("{}: {} / {}", t.atmosphere, c.scene, c.feature.name()))
        .collect();
    if differs.is_empty() {
        println!(
            "every --scene default agrees with this measurement ({:.0} s)",
            start.elapsed().as_secs_f64()
        );
    } else {
        println!(
            "the --scene defaults (skytables_bake::scenes::defaults) differ from this measurement for: {}",
            differs.join(", ")
        );
    }
    Ok(())
}

/// Writes the evaluation chart (SVG, and PNG when a font is found) to `out`.
fn write_evaluation_charts(
    out: &std::path::Path,
    points: &[skytables_bake::evaluate::Point],
) -> Result<(), Failure> {
    use skytables_bake::evaluate;
    let path = out.join("evaluation.svg");
    std::fs::write(&path, evaluate::svg(points))
        .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
    match evaluate::png(points) {
        Ok(png) => {
            let path = out.join("evaluation.png");
            std::fs::write(&path, png)
                .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))?;
        }
        Err(e) => eprintln!("sky-bake evaluate: evaluation.png not written: {e}"),
    }
    Ok(())
}

/// Each `--atmospheres` preset's truth for `evaluate`: its physics, its
/// stored sky reference on `probes` (`--reference-csv` for `earth`) and
/// its fog reference, computed here.
fn evaluation_truths(
    a: &EvaluateArgs,
    probes: &[skytables_bake::probe::ProbeGeometry],
) -> Result<Vec<skytables_bake::evaluate::Truth>, Failure> {
    use skytables_bake::{accuracy, evaluate};
    let mut truths = Vec::new();
    for atm_name in &a.atmospheres {
        let Some(&name) = evaluate::ATMOSPHERES
            .iter()
            .find(|n| **n == atm_name.as_str())
        else {
            return Err(Failure::Input(format!(
                "--atmospheres: `{atm_name}` is not one of {}",
                evaluate::ATMOSPHERES.join(", ")
            )));
        };
        let (text, source) = match (&a.reference_csv, name) {
            (Some(path), "earth") => (
                std::fs::read_to_string(path)
                    .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?,
                path.display().to_string(),
            ),
            _ => (
                evaluate::builtin_reference_csv(name)
                    .unwrap_or_default()
                    .to_string(),
                format!("the built-in reference of {name}"),
            ),
        };
        let reference = accuracy::reference_from_csv(probes, &text, 0)
            .map_err(|e| Failure::Input(format!("{source}: {e}")))?;
        let atmosphere =
            skytables_bake::Atmosphere::load(name).map_err(|e| Failure::Input(e.to_string()))?;
        eprintln!("sky-bake evaluate: the fog reference of {name} (90 segments, Monte Carlo)");
        let fog = evaluate::FogReference::compute(&atmosphere).map_err(Failure::Input)?;
        truths.push(evaluate::Truth {
            name,
            atmosphere,
            reference,
            fog,
        });
    }
    Ok(truths)
}

fn run_evaluate(a: EvaluateArgs) -> Result<(), Failure> {
    use skytables_bake::{accuracy, evaluate};
    check_flag("stride", a.stride as f64)?;
    check_count("limit", a.limit.map(|n| n as f64))?;
    let probes: Vec<_> = accuracy::probe_set()
        .into_iter()
        .step_by(a.stride.max(1))
        .collect();
    std::fs::create_dir_all(&a.out)
        .map_err(|e| Failure::Io(format!("cannot create {}: {e}", a.out.display())))?;
    if let Some(path) = &a.chart_from {
        let text = std::fs::read_to_string(path)
            .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?;
        let points = evaluate::points_from_csv(&text)
            .map_err(|e| Failure::Input(format!("{}: {e}", path.display())))?;
        return write_evaluation_charts(&a.out, &points);
    }
    let mut settings = evaluate::settings();
    if let Some(n) = a.limit {
        settings.truncate(n);
    }
    let truths = evaluation_truths(&a, &probes)?;
    let mut points = Vec::new();
    for truth in &truths {
        for (i, s) in settings.iter().enumerate() {
            eprintln!(
                "sky-bake evaluate: {}: {}/{}: {}",
                truth.name,
                i + 1,
                settings.len(),
                s.name
            );
            points.push(evaluate::measure(s, truth).map_err(Failure::Input)?);
        }
    }
    evaluate::mark_fronts(&mut points);
    let write = |name: &str, body: String| {
        let path = a.out.join(name);
        std::fs::write(&path, body)
            .map_err(|e| Failure::Io(format!("cannot write {}: {e}", path.display())))
    };
    write("evaluation.csv", evaluate::csv(&points))?;
    write_evaluation_charts(&a.out, &points)?;
    let mut t = String::from(
        "atmosphere  setting            bake s    MiB  query ns  day median  day p99  twilight median  fog in-scatter  fog transmittance  front(query, bake)\n",
    );
    for p in &points {
        t.push_str(&format!(
            "{:<11} {:<18} {:>6.1} {:>6.1} {:>9.0} {:>10.2}% {:>7.2}% {:>15.2}% {:>14.2}% {:>17.3}%  {} {}\n",
            p.atmosphere,
            p.name,
            p.bake_seconds,
            p.bytes as f64 / 1048576.0,
            p.query_ns,
            100.0 * p.day_median,
            100.0 * p.day_p99,
            100.0 * p.twilight_median,
            100.0 * p.fog_inscatter_median,
            100.0 * p.fog_transmittance_median,
            if p.front_query { "yes" } else { "no" },
            if p.front_bake { "yes" } else { "no" }
        ));
    }
    emit(&t)
}
