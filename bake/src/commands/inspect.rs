//! `sky-bake inspect`: a file's header, sections, axes, checksums and
//! bake description.

use super::{Failure, emit};
use clap::Args;

#[derive(Args)]
pub(crate) struct InspectArgs {
    /// The .skytab file.
    pub(crate) file: std::path::PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    pub(crate) json: bool,
    /// Also verify every section's checksum.
    #[arg(long)]
    pub(crate) verify: bool,
}

/// One axis as `inspect` prints it: its node count and what it spans, in
/// its own quantity and units (cosines with their angles, radii as
/// altitudes), not the raw `lo`/`hi` parameters (radii on cosine axes).
/// `planet_top`: the file's planet and top radii, m.
pub(crate) fn axis_range_text(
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
        AzimuthCore => format!(
            "azimuth from the sun's, uniform in sqrt(sin²(φ/2) + c²) from c = {lo} to {hi} (turning from quadratic to linear in φ about {:.1}° from the sun's azimuth)",
            (2.0 * lo.clamp(0.0, 1.0).asin()).to_degrees()
        ),
        Radius => format!(
            "altitude {} to {} (uniform in sqrt(r² − R²))",
            km(0.0),
            km(hi - lo)
        ),
        ViewCosineSplit => "view zenith cosine −1 to 1, half the nodes rays that meet the ground, half rays that do not (split at the horizon)".to_string(),
        ViewCosineSplitRoot => "view zenith cosine −1 to 1, half the nodes rays that meet the ground, half rays that do not (split at the horizon), each half at the square root of its distance fraction".to_string(),
        SunCosine => format!(
            "sun zenith cosine {lo:.4} to {hi} (sun elevation {:.1}° to 90°; Bruneton's, dense near the horizon)",
            elevation(lo)
        ),
        SunCosineZenith => format!(
            "sun zenith cosine {lo:.4} to {hi} (sun elevation {:.1}° to 90°; Bruneton's, dense near the horizon, with {} nodes added between about 42° from the zenith and the zenith)",
            elevation(lo),
            skytables_formats::mapping::ZENITH_SUN_NODES
        ),
        SunHorizon => format!(
            "sun zenith cosine {lo:.4} to {hi} (sun elevation {:.1}° to 90°), measured from the viewer's horizon (each altitude's shadow edge on one coordinate, dense about it)",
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
        SegmentEnd => "where a segment ends, 0 the lowest altitude the camera sees at its length, 1 straight up (h_end = h_lo + (h_hi − h_lo) u²)".to_string(),
    };
    format!("{count} × {what}")
}

/// `inspect`'s text report from its JSON report `v`: the header line, each
/// section with its axes, the description.
pub(crate) fn inspect_text(v: &serde_json::Value) -> String {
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

pub(crate) fn run_inspect(a: InspectArgs) -> Result<(), Failure> {
    use skytables_formats::layout::{AxisMapping, ChannelLayout, ElementType, SectionKind};
    let bytes = std::fs::read(&a.file)
        .map_err(|e| Failure::Io(format!("cannot read {}: {e}", a.file.display())))?;
    let parsed = skytables_bake::writers::skytab::parse(&bytes)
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
            .find(|ax| {
                matches!(
                    ax.mapping,
                    AxisMapping::ViewCosineSplit | AxisMapping::ViewCosineSplitRoot
                )
            })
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
