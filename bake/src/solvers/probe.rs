//! Probe geometry (DESIGN.md conventions) and the reports `sky-bake probe`
//! and `probe-fog` print.
//!
//! Frame: the viewer stands above the planet-centred point (0, 0, R); +z is
//! the local zenith there. The sun lies in the x–z plane at zenith angle
//! θ_s: `to_sun = (sin θ_s, 0, cos θ_s)`. A view at zenith θ_v and relative
//! azimuth φ (0 = toward the sun's azimuth) is
//! `(sin θ_v cos φ, sin θ_v sin φ, cos θ_v)`.

use crate::physics::atmosphere::Atmosphere;
use crate::physics::spectrum::ColourFold;
use crate::solvers::mc::{self, McEstimate, McSettings};
use crate::solvers::single::{self, SingleScattering};
use glam::DVec3;
use serde_json::{Value, json};
use skytables_formats::colour;

/// The sun direction for sun zenith angle `sun_zenith_rad` (rad; > π/2 below
/// the horizon), in the probe frame.
pub fn sun_direction(sun_zenith_rad: f64) -> DVec3 {
    DVec3::new(sun_zenith_rad.sin(), 0.0, sun_zenith_rad.cos())
}

/// A direction at zenith `zenith_rad` and azimuth `azimuth_rad` from the
/// sun's azimuth, in the probe frame.
pub fn view_direction(zenith_rad: f64, azimuth_rad: f64) -> DVec3 {
    DVec3::new(
        zenith_rad.sin() * azimuth_rad.cos(),
        zenith_rad.sin() * azimuth_rad.sin(),
        zenith_rad.cos(),
    )
}

/// Geometry of a sky-radiance probe (CLI units: metres and degrees).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ProbeGeometry {
    /// Viewer altitude above the ground, m (negative is clamped to 0).
    pub altitude_m: f64,
    /// Sun zenith angle, degrees (> 90 below the horizon).
    pub sun_zenith_deg: f64,
    /// View zenith angle, degrees (> 90 looking down).
    pub view_zenith_deg: f64,
    /// View azimuth relative to the sun's, degrees.
    pub azimuth_deg: f64,
}

impl ProbeGeometry {
    /// Viewer position, view direction and sun direction, planet-centred.
    pub fn vectors(&self, atm: &Atmosphere) -> (DVec3, DVec3, DVec3) {
        let viewer = DVec3::new(0.0, 0.0, atm.planet_radius_m + self.altitude_m.max(0.0));
        (
            viewer,
            view_direction(
                self.view_zenith_deg.to_radians(),
                self.azimuth_deg.to_radians(),
            ),
            sun_direction(self.sun_zenith_deg.to_radians()),
        )
    }
}

/// Geometry of an aerial-perspective probe: the target stands at
/// `target_altitude_m` above the ground point at great-circle distance
/// `distance_m` (along the ground) from the camera's ground point, in the
/// direction of `azimuth_deg` from the sun's azimuth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FogGeometry {
    /// Camera altitude, m.
    pub camera_altitude_m: f64,
    /// Great-circle ground distance to the target, m.
    pub distance_m: f64,
    /// Azimuth of the target relative to the sun's, degrees.
    pub azimuth_deg: f64,
    /// Sun zenith angle at the camera, degrees.
    pub sun_zenith_deg: f64,
    /// Target altitude, m.
    pub target_altitude_m: f64,
}

impl FogGeometry {
    /// Camera position, target position and sun direction, planet-centred.
    pub fn vectors(&self, atm: &Atmosphere) -> (DVec3, DVec3, DVec3) {
        let r = atm.planet_radius_m;
        let camera = DVec3::new(0.0, 0.0, r + self.camera_altitude_m.max(0.0));
        let angle = self.distance_m.max(0.0) / r;
        let az = self.azimuth_deg.to_radians();
        let up = DVec3::new(angle.sin() * az.cos(), angle.sin() * az.sin(), angle.cos());
        let target = up * (r + self.target_altitude_m.max(0.0));
        (
            camera,
            target,
            sun_direction(self.sun_zenith_deg.to_radians()),
        )
    }
}

/// Which solver a probe uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Quadrature of single scattering (order 1 only).
    Single,
    /// Monte Carlo, all orders.
    Reference,
}

impl Method {
    /// The CLI spelling.
    pub fn name(self) -> &'static str {
        match self {
            Method::Single => "single",
            Method::Reference => "reference",
        }
    }
}

/// A spectral result with its per-order split and uncertainty.
#[derive(Debug, Clone)]
pub struct SpectralResult {
    /// Radiance per wavelength sample.
    pub radiance: Vec<f64>,
    /// Standard error (Monte Carlo) or quadrature error estimate (single).
    pub error: Vec<f64>,
    /// Orders 1, 2, 3, 4+ (for `single`, only order 1).
    pub orders: Vec<(String, Vec<f64>, Vec<f64>)>,
    /// Path statistics for the reference.
    pub mc: Option<McEstimate>,
}

impl SpectralResult {
    fn from_single(s: &SingleScattering, fog: bool) -> Self {
        let radiance = if fog {
            s.inscatter.clone()
        } else {
            s.radiance()
        };
        SpectralResult {
            orders: vec![("1".into(), radiance.clone(), s.error_estimate.clone())],
            error: s.error_estimate.clone(),
            radiance,
            mc: None,
        }
    }

    fn from_mc(e: McEstimate) -> Self {
        let names = ["1", "2", "3", "4+"];
        SpectralResult {
            radiance: e.mean.clone(),
            error: e.std_error.clone(),
            orders: (0..mc::ORDER_BINS)
                .map(|i| {
                    (
                        names[i].to_string(),
                        e.orders[i].clone(),
                        e.orders_std_error[i].clone(),
                    )
                })
                .collect(),
            mc: Some(e),
        }
    }
}

/// Sky radiance seen in a probe geometry.
pub fn probe_radiance(
    atm: &Atmosphere,
    g: &ProbeGeometry,
    method: Method,
    settings: McSettings,
) -> SpectralResult {
    let (viewer, view, sun) = g.vectors(atm);
    match method {
        Method::Single => SpectralResult::from_single(
            &single::compute_single_scattering(atm, viewer, view, sun, None),
            false,
        ),
        Method::Reference => {
            SpectralResult::from_mc(mc::reference_radiance(atm, viewer, view, sun, settings))
        }
    }
}

/// Aerial perspective in a fog geometry: (in-scatter, transmittance).
pub fn probe_fog(
    atm: &Atmosphere,
    g: &FogGeometry,
    method: Method,
    settings: McSettings,
) -> (SpectralResult, Vec<f64>) {
    let (camera, target, sun) = g.vectors(atm);
    let transmittance = mc::segment_transmittance(atm, camera, target);
    let delta = target - camera;
    let result = match method {
        Method::Single => {
            let dir = delta.try_normalize().unwrap_or(DVec3::Z);
            SpectralResult::from_single(
                &single::compute_single_scattering(atm, camera, dir, sun, Some(delta.length())),
                true,
            )
        }
        Method::Reference => {
            SpectralResult::from_mc(mc::reference_segment(atm, camera, target, sun, settings))
        }
    };
    (result, transmittance)
}

/// Colour folds of a spectrum: (XYZ, linear sRGB, luminance cd m⁻²).
pub fn colours(fold: &ColourFold, spectrum: &[f64]) -> ([f64; 3], [f64; 3], f64) {
    let xyz = fold.xyz(spectrum);
    (
        xyz,
        colour::xyz_to_linear_srgb(xyz),
        colour::luminance_cd_m2(xyz[1]),
    )
}

fn units(atm: &Atmosphere) -> Value {
    let per_unit = atm.unit_sun();
    json!({
        "radiance": "W m^-2 sr^-1 nm^-1",
        "per_unit_solar_irradiance": per_unit,
        "note": if per_unit {
            "the sun's irradiance is 1 W m^-2 nm^-1 at every wavelength, so radiance is also per unit solar irradiance (sr^-1)"
        } else {
            "for the atmosphere's solar spectrum"
        },
        "xyz": "W m^-2 sr^-1 (CIE 1931 2-degree, integrated over the bins)",
        "srgb_linear": "W m^-2 sr^-1 (Rec. 709 primaries, D65 white)",
        "luminance_cd_m2": "cd m^-2 (683 lm/W times Y)",
        "transmittance": "dimensionless",
    })
}

fn error_kind(r: &SpectralResult) -> &'static str {
    if r.mc.is_some() {
        "monte-carlo standard error of the mean"
    } else {
        "estimated quadrature error"
    }
}

fn orders_json(r: &SpectralResult) -> (Value, Value) {
    let mut o = serde_json::Map::new();
    let mut e = serde_json::Map::new();
    for (name, v, err) in &r.orders {
        o.insert(name.clone(), json!(v));
        e.insert(name.clone(), json!(err));
    }
    (Value::Object(o), Value::Object(e))
}

fn common_json(
    atm: &Atmosphere,
    method: Method,
    r: &SpectralResult,
    settings: McSettings,
) -> Value {
    let fold = ColourFold::new(&atm.wavelengths);
    let (xyz, rgb, lum) = colours(&fold, &r.radiance);
    let xyz_err = fold.xyz_std_error(&r.error);
    let (orders, orders_err) = orders_json(r);
    let mut v = json!({
        "atmosphere": atm.name,
        "method": method.name(),
        "wavelengths_nm": atm.wavelengths.centers_nm,
        "std_error": r.error,
        "error_kind": error_kind(r),
        "orders": orders,
        "orders_std_error": orders_err,
        "xyz": xyz,
        "xyz_std_error": xyz_err,
        "srgb_linear": rgb,
        "luminance_cd_m2": lum,
        "luminance_std_error_cd_m2": colour::luminance_cd_m2(xyz_err[1]),
        "units": units(atm),
    });
    if let Some(e) = &r.mc {
        v["samples_per_wavelength"] = json!(settings.paths_per_wavelength);
        v["seed"] = json!(settings.seed);
        v["paths"] = json!(e.paths);
        v["path_vertices"] = json!(e.vertices);
        v["seconds"] = json!(e.seconds);
        v["path_vertices_per_second"] = json!(e.vertices as f64 / e.seconds.max(1e-9));
    }
    v
}

/// The JSON report of a sky-radiance probe.
pub fn radiance_json(
    atm: &Atmosphere,
    g: &ProbeGeometry,
    method: Method,
    r: &SpectralResult,
    settings: McSettings,
) -> Value {
    let mut v = common_json(atm, method, r, settings);
    v["geometry"] = json!(g);
    v["radiance"] = json!(r.radiance);
    let (viewer, view, _) = g.vectors(atm);
    v["view_hits_ground"] = json!(
        crate::physics::geometry::shell_span(viewer, view, atm.planet_radius_m, atm.top_radius_m)
            .is_some_and(|s| s.hits_ground)
    );
    v
}

/// The JSON report of an aerial-perspective probe.
pub fn fog_json(
    atm: &Atmosphere,
    g: &FogGeometry,
    method: Method,
    r: &SpectralResult,
    transmittance: &[f64],
    settings: McSettings,
) -> Value {
    let mut v = common_json(atm, method, r, settings);
    v["geometry"] = json!(g);
    v["inscatter"] = json!(r.radiance);
    v["transmittance"] = json!(transmittance);
    // The same folded the way the tables store it: per XYZ channel,
    // weighted by the solar spectrum.
    let fold = ColourFold::new(&atm.wavelengths);
    let et: Vec<f64> = transmittance
        .iter()
        .zip(&atm.sun_irradiance)
        .map(|(t, e)| t * e)
        .collect();
    let (num, den) = (fold.xyz(&et), fold.xyz(&atm.sun_irradiance));
    v["transmittance_xyz"] = json!([num[0] / den[0], num[1] / den[1], num[2] / den[2]]);
    let (camera, target, _) = g.vectors(atm);
    v["segment_length_m"] = json!((target - camera).length());
    let dir = (target - camera).try_normalize().unwrap_or(DVec3::Z);
    v["target_hidden_by_ground"] = json!(
        crate::physics::geometry::shell_span(camera, dir, atm.planet_radius_m, atm.top_radius_m)
            .is_some_and(|s| s.hits_ground && s.t_end < (target - camera).length() - 1.0)
    );
    v
}

/// A human-readable report (the non-JSON output).
pub fn text_report(v: &Value) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let main = if v.get("radiance").is_some() {
        "radiance"
    } else {
        "inscatter"
    };
    let _ = writeln!(
        s,
        "atmosphere {}  method {}  geometry {}",
        v["atmosphere"].as_str().unwrap_or(""),
        v["method"].as_str().unwrap_or(""),
        v["geometry"]
    );
    let wl = v["wavelengths_nm"].as_array().cloned().unwrap_or_default();
    let rad = v[main].as_array().cloned().unwrap_or_default();
    let err = v["std_error"].as_array().cloned().unwrap_or_default();
    let tr = v.get("transmittance").and_then(|t| t.as_array().cloned());
    let orders = v["orders"].as_object().cloned().unwrap_or_default();
    let _ = write!(s, "{:>8} {:>13} {:>11}", "nm", main, "error");
    for k in orders.keys() {
        let _ = write!(s, " {:>11}", format!("order {k}"));
    }
    if tr.is_some() {
        let _ = write!(s, " {:>13}", "transmittance");
    }
    s.push('\n');
    for i in 0..wl.len() {
        let f = |x: &Value| x.as_f64().unwrap_or(f64::NAN);
        let _ = write!(
            s,
            "{:>8.1} {:>13.6e} {:>11.3e}",
            f(&wl[i]),
            f(&rad[i]),
            f(&err[i])
        );
        for o in orders.values() {
            let _ = write!(s, " {:>11.4e}", f(&o[i]));
        }
        if let Some(t) = &tr {
            let _ = write!(s, " {:>13.6}", f(&t[i]));
        }
        s.push('\n');
    }
    let _ = writeln!(
        s,
        "XYZ {}  linear sRGB {}  luminance {:.6e} cd/m^2 (± {:.2e})",
        v["xyz"],
        v["srgb_linear"],
        v["luminance_cd_m2"].as_f64().unwrap_or(f64::NAN),
        v["luminance_std_error_cd_m2"].as_f64().unwrap_or(f64::NAN)
    );
    if let Some(p) = v.get("path_vertices_per_second") {
        let _ = writeln!(
            s,
            "{} paths, {} vertices in {:.2} s ({:.3e} vertices/s)",
            v["paths"],
            v["path_vertices"],
            v["seconds"].as_f64().unwrap_or(0.0),
            p.as_f64().unwrap_or(0.0)
        );
    }
    let _ = writeln!(
        s,
        "units: {}",
        v["units"]["radiance"].as_str().unwrap_or("")
    );
    s
}
