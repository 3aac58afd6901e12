//! The `sky-bake` subcommands, one module each, and what they share: the
//! failure kinds and exit codes, stdout, batch CSV files, flag checks.

pub(crate) mod accuracy;
pub(crate) mod bake;
pub(crate) mod evaluate;
pub(crate) mod inspect;
pub(crate) mod probes;
pub(crate) mod query;
pub(crate) mod render;

use skytables_bake::solvers::probe::{FogGeometry, ProbeGeometry};
use std::io::Write;

/// Exit code for invalid input files (atmosphere description, batch CSV).
pub(crate) const EXIT_INVALID_INPUT: u8 = 1;

/// Exit code for I/O failures (writing output).
pub(crate) const EXIT_IO: u8 = 3;

pub(crate) enum Failure {
    Input(String),
    Io(String),
}

pub(crate) fn emit(line: &str) -> Result<(), Failure> {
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
pub(crate) fn read_batch(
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
            let v = skytables_bake::cli::flags::check(&c.replace('_', "-"), &source, v)
                .map_err(Failure::Input)?;
            row.push((c.clone(), v));
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Batch columns of `probe` and `query`.
pub(crate) const PROBE_COLUMNS: [&str; 4] = [
    "altitude_m",
    "sun_zenith_deg",
    "view_zenith_deg",
    "azimuth_deg",
];

/// Batch columns of `probe-fog` and `query-fog`.
pub(crate) const FOG_COLUMNS: [&str; 5] = [
    "camera_altitude_m",
    "distance_m",
    "azimuth_deg",
    "sun_zenith_deg",
    "target_altitude_m",
];

/// Overrides a probe geometry with a batch row's columns.
pub(crate) fn apply_probe_row(g: &mut ProbeGeometry, row: Vec<(String, f64)>) {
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
pub(crate) fn apply_fog_row(g: &mut FogGeometry, row: Vec<(String, f64)>) {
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

/// `v` if it lies in flag `name`'s range ([`skytables_bake::cli::flags`]), else
/// an input failure naming the flag, the value and the range.
pub(crate) fn check_flag(name: &str, v: f64) -> Result<f64, Failure> {
    skytables_bake::cli::flags::check(name, &format!("--{name}"), v).map_err(Failure::Input)
}

/// As [`check_flag`] for a count flag given (or not).
pub(crate) fn check_count(name: &str, v: Option<impl Into<f64> + Copy>) -> Result<(), Failure> {
    if let Some(v) = v {
        check_flag(name, v.into())?;
    }
    Ok(())
}

/// Reads a table file for the runtime: a 4-byte-aligned copy (the runtime
/// casts f32 sections in place) and the buffer f16 tables widen into.
pub(crate) fn read_aligned(
    path: &std::path::Path,
) -> Result<skytables_bake::writers::skytab::Loaded, Failure> {
    let bytes = std::fs::read(path)
        .map_err(|e| Failure::Io(format!("cannot read {}: {e}", path.display())))?;
    Ok(skytables_bake::writers::skytab::Loaded::new(&bytes))
}

/// The I/O failure of an output that could not be written, named by its
/// final path (not the staged one).
pub(crate) fn cannot_write(path: &std::path::Path) -> impl Fn(String) -> Failure + '_ {
    move |e| Failure::Io(format!("cannot write {}: {e}", path.display()))
}
