//! `sky-bake`: bake sky tables from a physical atmosphere, and probe the
//! reference solvers. A thin main: parse → validate → run → exit code.

mod commands;

use clap::{Parser, Subcommand};
use commands::accuracy::{AccuracyArgs, run_accuracy};
use commands::bake::{BakeArgs, run_bake};
use commands::evaluate::{EvaluateArgs, ScenesArgs, run_evaluate, run_scenes};
use commands::inspect::{InspectArgs, run_inspect};
use commands::probes::{FogArgs, ProbeArgs, run_fog, run_probe};
use commands::query::{QueryArgs, QueryFogArgs, run_query, run_query_fog};
use commands::render::{RenderArgs, run_render};
use commands::{EXIT_INVALID_INPUT, EXIT_IO, Failure, check_flag};
use std::process::ExitCode;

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
