//! `sky-bake render`: pictures through the runtime, written atomically.

use super::{Failure, cannot_write, check_flag, read_aligned};
use clap::{Args, ValueEnum};

#[derive(Clone, Copy, ValueEnum)]
pub(crate) enum ViewArg {
    /// The upper hemisphere, zenith at the centre, north up.
    Fisheye,
    /// All directions, equirectangular (azimuth across, elevation down).
    Panorama,
    /// A pinhole camera (--fov-deg, --yaw-deg, --pitch-deg).
    Camera,
}

#[derive(Args)]
pub(crate) struct RenderArgs {
    /// The .skytab file (colour channels).
    #[arg(long)]
    pub(crate) tables: std::path::PathBuf,
    /// Viewer altitude above the ground (or the terrain under it), m.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) altitude_m: f64,
    /// Sun elevation above the horizon, degrees (negative: below).
    #[arg(long, default_value_t = 50.0, allow_negative_numbers = true)]
    pub(crate) sun_elevation_deg: f64,
    /// Sun azimuth, degrees from north toward east.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) sun_azimuth_deg: f64,
    /// Projection.
    #[arg(long, value_enum, default_value_t = ViewArg::Fisheye)]
    pub(crate) view: ViewArg,
    /// Camera: horizontal field of view, degrees.
    #[arg(long, default_value_t = 60.0)]
    pub(crate) fov_deg: f64,
    /// Camera: azimuth of the view's centre, degrees from north.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub(crate) yaw_deg: f64,
    /// Camera: elevation of the view's centre, degrees.
    #[arg(long, default_value_t = 10.0, allow_negative_numbers = true)]
    pub(crate) pitch_deg: f64,
    /// Image size, WIDTHxHEIGHT pixels.
    #[arg(long, default_value = "1024x512")]
    pub(crate) size: String,
    /// Exposure multiplier applied to linear radiance (W m⁻² sr⁻¹) before
    /// the tone curve; default: automatic (0.4 over the median pixel
    /// luminance).
    #[arg(long)]
    pub(crate) exposure: Option<f64>,
    /// Draw the synthetic terrain (ridged noise, lit and fogged from the
    /// tables).
    #[arg(long)]
    pub(crate) terrain: bool,
    /// The PNG to write.
    #[arg(long)]
    pub(crate) out: std::path::PathBuf,
    /// Also write the linear sRGB radiance (before exposure) as OpenEXR.
    #[arg(long)]
    pub(crate) exr: Option<std::path::PathBuf>,
    /// Also render the same view with the Monte Carlo reference (sky only,
    /// no sun disk, no terrain) to this PNG, at the same exposure.
    #[arg(long)]
    pub(crate) reference_out: Option<std::path::PathBuf>,
    /// With --reference-out: the false-colour relative error of the tables'
    /// luminance against the reference (blue −10 %, white 0, red +10 %; a
    /// legend strip at the bottom) to this PNG.
    #[arg(long)]
    pub(crate) error_out: Option<std::path::PathBuf>,
    /// The atmosphere the tables were baked from (for the reference).
    #[arg(long, default_value = "earth")]
    pub(crate) atmosphere: String,
    /// Reference paths per wavelength per pixel.
    #[arg(long, default_value_t = 1024)]
    pub(crate) samples: u64,
}

/// Writes 8-bit RGB pixels (row-major) as a PNG.
pub(crate) fn save_png(
    path: &std::path::Path,
    rgb: &[u8],
    width: usize,
    height: usize,
) -> Result<(), String> {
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
pub(crate) struct StagedOutputs {
    /// (temporary, final) paths, in the order staged.
    pub(crate) moves: Vec<(std::path::PathBuf, std::path::PathBuf)>,
}

impl StagedOutputs {
    /// A temporary path beside `path` with the same extension (the image
    /// writers choose the format by it).
    pub(crate) fn stage(&mut self, path: &std::path::Path) -> std::path::PathBuf {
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
    pub(crate) fn commit(mut self) -> Result<(), Failure> {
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
pub(crate) fn render_size(a: &RenderArgs) -> Result<(usize, usize), Failure> {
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
        skytables_bake::cli::flags::check(name, &format!("--size's {name}"), v as f64)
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

pub(crate) fn run_render(a: RenderArgs) -> Result<(), Failure> {
    use skytables_bake::tools::render::{self, Projection, Scene};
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
        skytables_bake::writers::exr_out::write_rgb(&outputs.stage(path), size.0, size.1, &hdr)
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
