//! `sky-bake evaluate` and `scenes`: speed against accuracy over bake
//! settings, and what each scene needs.

use super::{Failure, check_count, check_flag, emit};
use clap::Args;

#[derive(Args)]
pub(crate) struct EvaluateArgs {
    /// The clear (`earth`) reference: an accuracy run's per-probe CSV (its
    /// probes are the probe set taken with --stride) [default: the copy of
    /// docs/data/accuracy-probes-default.csv built into the binary, so an
    /// installed sky-bake evaluates anywhere; `earth-hazy`'s is always the
    /// built-in docs/data/accuracy-probes-earth-hazy.csv].
    #[arg(long)]
    pub(crate) reference_csv: Option<std::path::PathBuf>,
    /// The atmospheres to measure every setting in, comma-separated, from
    /// the built-in `earth` and `earth-hazy` [default: both].
    #[arg(long, value_delimiter = ',', default_values_t = ["earth".to_string(), "earth-hazy".to_string()])]
    pub(crate) atmospheres: Vec<String>,
    /// The stride of the reference CSV's probes.
    #[arg(long, default_value_t = 2)]
    pub(crate) stride: usize,
    /// Folder for evaluation.csv, evaluation.svg and evaluation.png.
    #[arg(long)]
    pub(crate) out: std::path::PathBuf,
    /// Only the first N settings (quick checks).
    #[arg(long)]
    pub(crate) limit: Option<usize>,
    /// Redraw evaluation.svg and evaluation.png in --out from this
    /// evaluation.csv instead of measuring (nothing is baked).
    #[arg(long)]
    pub(crate) chart_from: Option<std::path::PathBuf>,
}

#[derive(Args)]
pub(crate) struct ScenesArgs {
    /// Folder for scenes.csv and scenes.md.
    #[arg(long)]
    pub(crate) out: std::path::PathBuf,
}

pub(crate) fn run_scenes(a: ScenesArgs) -> Result<(), Failure> {
    use skytables_bake::tools::scenes;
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
            "the --scene defaults (skytables_bake::tools::scenes::defaults) differ from this measurement for: {}",
            differs.join(", ")
        );
    }
    Ok(())
}

/// Writes the evaluation chart (SVG, and PNG when a font is found) to `out`.
pub(crate) fn write_evaluation_charts(
    out: &std::path::Path,
    points: &[skytables_bake::tools::evaluate::Point],
) -> Result<(), Failure> {
    use skytables_bake::tools::evaluate;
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
pub(crate) fn evaluation_truths(
    a: &EvaluateArgs,
    probes: &[skytables_bake::solvers::probe::ProbeGeometry],
) -> Result<Vec<skytables_bake::tools::evaluate::Truth>, Failure> {
    use skytables_bake::tools::{accuracy, evaluate};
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

pub(crate) fn run_evaluate(a: EvaluateArgs) -> Result<(), Failure> {
    use skytables_bake::tools::{accuracy, evaluate};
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
