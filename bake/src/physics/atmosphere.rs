//! The validated, resolved atmosphere: every spectral quantity evaluated at
//! the bake's wavelength samples, SI units throughout.

use crate::physics::config::{
    self, AtmosphereConfig, ConfigError, DensityConfig, IrradianceConfig, PhaseConfig,
    SpectralConfig, SpectralModel, WavelengthsConfig,
};
use crate::physics::density::DensityProfile;
use crate::physics::phase::Phase;
use crate::physics::spectrum::{self, Wavelengths};
use std::path::Path;

/// Most constituents an atmosphere may have (fixed-size arrays in the solvers).
pub const MAX_SPECIES: usize = 8;
/// Most wavelength samples an atmosphere may have.
pub const MAX_WAVELENGTHS: usize = 2000;

/// One constituent, coefficients at the wavelength samples.
#[derive(Debug, Clone, PartialEq)]
pub struct Species {
    /// Name, unique within the atmosphere.
    pub name: String,
    /// Phase function.
    pub phase: Phase,
    /// Density profile (dimensionless, 1 at the reference density).
    pub density: DensityProfile,
    /// Scattering coefficient at density 1, m⁻¹, per wavelength sample.
    pub scattering_per_m: Vec<f64>,
    /// Absorption coefficient at density 1, m⁻¹, per wavelength sample.
    pub absorption_per_m: Vec<f64>,
}

impl Species {
    /// Extinction (scattering + absorption) at density 1, m⁻¹, sample `w`.
    #[inline]
    pub fn extinction_per_m(&self, w: usize) -> f64 {
        self.scattering_per_m[w] + self.absorption_per_m[w]
    }
}

/// A validated atmosphere in a spherical shell.
#[derive(Debug, Clone, PartialEq)]
pub struct Atmosphere {
    /// Name.
    pub name: String,
    /// Radius of the ground sphere, m.
    pub planet_radius_m: f64,
    /// Radius of the top of the atmosphere, m (> planet radius).
    pub top_radius_m: f64,
    /// Wavelength samples and their bins.
    pub wavelengths: Wavelengths,
    /// Lambertian ground albedo per sample, [0, 1].
    pub ground_albedo: Vec<f64>,
    /// Top-of-atmosphere solar spectral irradiance per sample on a surface
    /// perpendicular to the rays, W m⁻² nm⁻¹ (bin averages for shipped data).
    pub sun_irradiance: Vec<f64>,
    /// Angular radius of the sun disk, rad.
    pub sun_angular_radius_rad: f64,
    /// Constituents (1 to [`MAX_SPECIES`]).
    pub species: Vec<Species>,
    /// The file's `[scene]` table, validated (empty when absent).
    pub scene: config::SceneConfig,
}

impl Atmosphere {
    /// Loads a built-in preset by name (`earth`, `earth-hazy`, `rayleigh`)
    /// or a TOML file by path.
    pub fn load(name_or_path: &str) -> Result<Self, ConfigError> {
        if let Some(text) = config::preset_toml(name_or_path) {
            return Self::from_toml(name_or_path, text);
        }
        let path = Path::new(name_or_path);
        let text = std::fs::read_to_string(path).map_err(|e| ConfigError {
            source: name_or_path.to_string(),
            field: String::new(),
            reason: format!(
                "not a built-in atmosphere ({}) and the file cannot be read: {e}",
                config::PRESETS.join(", ")
            ),
        })?;
        let mut atm = Self::from_toml(name_or_path, &text)?;
        if atm.name.is_empty() {
            atm.name = path
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "atmosphere".into());
        }
        Ok(atm)
    }

    /// Parses and validates TOML text; `source` names it in errors.
    pub fn from_toml(source: &str, text: &str) -> Result<Self, ConfigError> {
        let cfg = config::parse_toml(source, text)?;
        Self::from_config(source, &cfg)
    }

    /// Validates a parsed description and resolves it at its wavelengths.
    pub fn from_config(source: &str, cfg: &AtmosphereConfig) -> Result<Self, ConfigError> {
        let v = Validator { source };
        v.positive("planet_radius_m", cfg.planet_radius_m)?;
        v.finite("top_radius_m", cfg.top_radius_m)?;
        if cfg.top_radius_m <= cfg.planet_radius_m {
            return Err(v.err(
                "top_radius_m",
                format!(
                    "the top of the atmosphere ({} m) must be above the planet radius ({} m)",
                    cfg.top_radius_m, cfg.planet_radius_m
                ),
            ));
        }
        let centers = v.wavelengths(&cfg.wavelengths_nm)?;
        let wavelengths = Wavelengths::from_centers(centers);

        let ground_albedo = v.ground_albedo(&cfg.ground_albedo, &wavelengths)?;
        let (sun_irradiance, radius_deg) = v.sun(cfg, &wavelengths)?;
        let species = v.species(cfg, &wavelengths)?;
        let scene = v.scene(cfg)?;
        Ok(Atmosphere {
            scene,
            name: cfg.name.clone().unwrap_or_default(),
            planet_radius_m: cfg.planet_radius_m,
            top_radius_m: cfg.top_radius_m,
            wavelengths,
            ground_albedo,
            sun_irradiance,
            sun_angular_radius_rad: radius_deg.to_radians(),
            species,
        })
    }

    /// Thickness of the shell, m.
    pub fn thickness_m(&self) -> f64 {
        self.top_radius_m - self.planet_radius_m
    }

    /// Total extinction coefficient at altitude `altitude_m`, m⁻¹, sample `w`.
    pub fn extinction_at(&self, altitude_m: f64, w: usize) -> f64 {
        self.species
            .iter()
            .map(|s| s.extinction_per_m(w) * s.density.at(altitude_m))
            .sum()
    }

    /// A copy with every extinction and scattering coefficient multiplied by
    /// `factor` (tests of the optically thin limit).
    pub fn scaled(&self, factor: f64) -> Self {
        let mut a = self.clone();
        for s in &mut a.species {
            s.scattering_per_m.iter_mut().for_each(|x| *x *= factor);
            s.absorption_per_m.iter_mut().for_each(|x| *x *= factor);
        }
        a
    }

    /// This atmosphere sampled in `bins` equal wavelength bins over the same
    /// span (the first bin's lower edge to the last one's upper edge, nm):
    /// every spectral quantity (coefficients, solar irradiance, albedo) is
    /// the average of the original bins' values weighted by their overlap,
    /// so the sun's energy in any span of whole bins is kept exactly. The
    /// bake's spectral sampling (`Resolution::spectral_bins`); with `bins`
    /// 0 or at least the original count, an unchanged copy.
    pub fn resampled(&self, bins: usize) -> Self {
        let old = &self.wavelengths;
        if bins == 0 || bins >= old.len() {
            return self.clone();
        }
        let (lo, hi) = (old.edges_nm[0], old.edges_nm[old.len()]);
        let width = (hi - lo) / bins as f64;
        let edges: Vec<f64> = (0..=bins).map(|i| lo + width * i as f64).collect();
        let centers: Vec<f64> = edges.windows(2).map(|e| 0.5 * (e[0] + e[1])).collect();
        let average = |v: &[f64]| -> Vec<f64> {
            edges
                .windows(2)
                .map(|e| {
                    let mut sum = 0.0;
                    for i in 0..old.len() {
                        let (a, b) = old.bin(i);
                        let overlap = (b.min(e[1]) - a.max(e[0])).max(0.0);
                        sum += v[i] * overlap;
                    }
                    sum / (e[1] - e[0])
                })
                .collect()
        };
        let mut a = self.clone();
        a.ground_albedo = average(&self.ground_albedo);
        a.sun_irradiance = average(&self.sun_irradiance);
        for (s, o) in a.species.iter_mut().zip(&self.species) {
            s.scattering_per_m = average(&o.scattering_per_m);
            s.absorption_per_m = average(&o.absorption_per_m);
        }
        a.wavelengths = Wavelengths {
            centers_nm: centers,
            edges_nm: edges,
        };
        a
    }

    /// True when the sun irradiance is 1 at every sample (results are then
    /// per unit solar irradiance).
    pub fn unit_sun(&self) -> bool {
        self.sun_irradiance.iter().all(|&e| e == 1.0)
    }
}

impl Validator<'_> {
    /// The ground's albedo per wavelength, each in [0, 1].
    fn ground_albedo(
        &self,
        cfg: &SpectralConfig,
        wavelengths: &Wavelengths,
    ) -> Result<Vec<f64>, ConfigError> {
        let v = self;
        let ground_albedo = v.spectral("ground_albedo", cfg, wavelengths, None)?;
        for (i, a) in ground_albedo.iter().enumerate() {
            if !(0.0..=1.0).contains(a) {
                return Err(v.err(
                    "ground_albedo",
                    format!(
                        "albedo {a} at {} nm is outside [0, 1]",
                        wavelengths.centers_nm[i]
                    ),
                ));
            }
        }
        Ok(ground_albedo)
    }

    /// The sun: its irradiance at the top per wavelength (W m⁻² nm⁻¹) and
    /// its angular radius (degrees, in (0°, 10°]).
    fn sun(
        &self,
        cfg: &AtmosphereConfig,
        wavelengths: &Wavelengths,
    ) -> Result<(Vec<f64>, f64), ConfigError> {
        let v = self;
        let n = wavelengths.len();
        let sun_irradiance = match &cfg.sun.irradiance {
            IrradianceConfig::Constant(c) => {
                v.non_negative("sun.irradiance", *c)?;
                vec![*c; n]
            }
            IrradianceConfig::List(list) => {
                v.list_len("sun.irradiance", list.len(), n)?;
                for x in list {
                    v.non_negative("sun.irradiance", *x)?;
                }
                list.clone()
            }
            IrradianceConfig::Named(name) => match name.as_str() {
                "astm-g173" | "astm-g173-etr" => {
                    let data = spectrum::solar_astm_g173();
                    v.inside_data("sun.irradiance", wavelengths, data.range_nm(), "ASTM G-173")?;
                    wavelengths.bin_average_linear(data)
                }
                other => {
                    return Err(v.err(
                        "sun.irradiance",
                        format!(
                            "unknown spectrum \"{other}\": expected a number, a list, or \"astm-g173\""
                        ),
                    ));
                }
            },
        };
        let radius_deg = cfg.sun.angular_radius_deg;
        if !(radius_deg.is_finite() && radius_deg > 0.0 && radius_deg <= 10.0) {
            return Err(v.err(
                "sun.angular_radius_deg",
                format!("must be in (0°, 10°], got {radius_deg}"),
            ));
        }
        Ok((sun_irradiance, radius_deg))
    }

    /// The constituents: 1 to [`MAX_SPECIES`], named once each, their phase
    /// functions, density profiles and coefficients (m⁻¹, ≥ 0).
    fn species(
        &self,
        cfg: &AtmosphereConfig,
        wavelengths: &Wavelengths,
    ) -> Result<Vec<Species>, ConfigError> {
        let v = self;
        if cfg.species.is_empty() {
            return Err(v.err("species", "at least one species is required".into()));
        }
        if cfg.species.len() > MAX_SPECIES {
            return Err(v.err(
                "species",
                format!(
                    "{} species given; at most {MAX_SPECIES} are supported",
                    cfg.species.len()
                ),
            ));
        }
        let mut species = Vec::new();
        for (k, s) in cfg.species.iter().enumerate() {
            let p = |f: &str| format!("species[{k}].{f}");
            if s.name.trim().is_empty() {
                return Err(v.err(&p("name"), "must not be empty".into()));
            }
            if cfg.species[..k].iter().any(|o| o.name == s.name) {
                return Err(v.err(
                    &p("name"),
                    format!("species name \"{}\" is used twice", s.name),
                ));
            }
            let phase = match &s.phase {
                PhaseConfig::Rayleigh => Phase::Rayleigh,
                PhaseConfig::Isotropic => Phase::Isotropic,
                PhaseConfig::None => Phase::None,
                PhaseConfig::HenyeyGreenstein { g } => {
                    v.asymmetry(&p("phase.g"), *g)?;
                    Phase::HenyeyGreenstein { g: *g }
                }
                PhaseConfig::CornetteShanks { g } => {
                    v.asymmetry(&p("phase.g"), *g)?;
                    Phase::CornetteShanks { g: *g }
                }
            };
            let density = v.density(&p("density"), &s.density)?;
            let top_altitude = cfg.top_radius_m - cfg.planet_radius_m;
            let column_m = density.vertical_column_m(0.0, top_altitude);
            let scattering = v.spectral(
                &p("scattering_per_m"),
                &s.scattering_per_m,
                wavelengths,
                Some(column_m),
            )?;
            let absorption = v.spectral(
                &p("absorption_per_m"),
                &s.absorption_per_m,
                wavelengths,
                Some(column_m),
            )?;
            for (f, vals) in [
                ("scattering_per_m", &scattering),
                ("absorption_per_m", &absorption),
            ] {
                if let Some(x) = vals.iter().find(|x| !(**x >= 0.0)) {
                    return Err(v.err(&p(f), format!("coefficients must be ≥ 0, got {x}")));
                }
            }
            if phase == Phase::None && scattering.iter().any(|&x| x > 0.0) {
                return Err(v.err(
                    &p("scattering_per_m"),
                    "a species with phase kind \"none\" absorbs only: its scattering must be 0"
                        .into(),
                ));
            }
            species.push(Species {
                name: s.name.clone(),
                phase,
                density,
                scattering_per_m: scattering,
                absorption_per_m: absorption,
            });
        }
        Ok(species)
    }

    /// The file's `[scene]`: every value given in range.
    fn scene(
        &self,
        cfg: &AtmosphereConfig,
    ) -> Result<crate::physics::config::SceneConfig, ConfigError> {
        let v = self;
        let scene = cfg.scene.clone().unwrap_or_default();
        if let Some(h) = scene.max_altitude_m {
            v.positive("scene.max_altitude_m", h)?;
        }
        if let Some(e) = scene.min_sun_elevation_deg {
            v.finite("scene.min_sun_elevation_deg", e)?;
            if !(-90.0..90.0).contains(&e) {
                return Err(v.err(
                    "scene.min_sun_elevation_deg",
                    format!("must be in [-90, 90), got {e}"),
                ));
            }
        }
        if let Some(d) = scene.fog_distance_m {
            v.positive("scene.fog_distance_m", d)?;
        }
        if let Some(t) = scene.tolerance {
            v.positive("scene.tolerance", t)?;
        }
        if let Some(c) = &scene.channels {
            if !["xyz", "srgb", "spectral"].contains(&c.as_str()) {
                return Err(v.err(
                    "scene.channels",
                    format!("unknown channels \"{c}\": expected \"xyz\", \"srgb\" or \"spectral\""),
                ));
            }
        }
        if let Some(p) = &scene.precision {
            match p.as_str() {
                "f32" | "f16" => {}
                other => {
                    return Err(v.err(
                        "scene.precision",
                        format!("unknown precision \"{other}\": expected \"f32\" or \"f16\""),
                    ));
                }
            }
        }
        Ok(scene)
    }
}

struct Validator<'a> {
    source: &'a str,
}

impl Validator<'_> {
    fn err(&self, field: &str, reason: String) -> ConfigError {
        ConfigError {
            source: self.source.to_string(),
            field: field.to_string(),
            reason,
        }
    }

    fn finite(&self, field: &str, x: f64) -> Result<f64, ConfigError> {
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be a finite number, got {x}")))
        }
    }

    fn positive(&self, field: &str, x: f64) -> Result<f64, ConfigError> {
        self.finite(field, x)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be positive, got {x}")))
        }
    }

    fn non_negative(&self, field: &str, x: f64) -> Result<f64, ConfigError> {
        self.finite(field, x)?;
        if x >= 0.0 {
            Ok(x)
        } else {
            Err(self.err(field, format!("must be ≥ 0, got {x}")))
        }
    }

    fn asymmetry(&self, field: &str, g: f64) -> Result<(), ConfigError> {
        self.finite(field, g)?;
        if g > -1.0 && g < 1.0 {
            Ok(())
        } else {
            Err(self.err(field, format!("must be in (-1, 1), got {g}")))
        }
    }

    fn list_len(&self, field: &str, got: usize, want: usize) -> Result<(), ConfigError> {
        if got == want {
            Ok(())
        } else {
            Err(self.err(
                field,
                format!("has {got} values but there are {want} wavelengths"),
            ))
        }
    }

    fn increasing(&self, field: &str, xs: &[f64]) -> Result<(), ConfigError> {
        for x in xs {
            self.finite(field, *x)?;
        }
        if let Some(w) = xs.windows(2).find(|w| !(w[1] > w[0])) {
            return Err(self.err(
                field,
                format!(
                    "must be strictly increasing, but {} is followed by {}",
                    w[0], w[1]
                ),
            ));
        }
        Ok(())
    }

    fn inside_data(
        &self,
        field: &str,
        wl: &Wavelengths,
        (lo, hi): (f64, f64),
        what: &str,
    ) -> Result<(), ConfigError> {
        if let Some(x) = wl.centers_nm.iter().find(|&&x| x < lo || x > hi) {
            return Err(self.err(
                field,
                format!("wavelength {x} nm is outside the {what} data ({lo}–{hi} nm)"),
            ));
        }
        Ok(())
    }

    fn wavelengths(&self, cfg: &WavelengthsConfig) -> Result<Vec<f64>, ConfigError> {
        let field = "wavelengths_nm";
        let list = match cfg {
            WavelengthsConfig::List(l) => l.clone(),
            WavelengthsConfig::Range(r) => {
                self.positive("wavelengths_nm.start", r.start)?;
                self.positive("wavelengths_nm.end", r.end)?;
                self.positive("wavelengths_nm.step", r.step)?;
                if r.end < r.start {
                    return Err(self.err(
                        "wavelengths_nm.end",
                        format!("end ({}) is below start ({})", r.end, r.start),
                    ));
                }
                let count = ((r.end - r.start) / r.step + 1e-9).floor() + 1.0;
                if count > MAX_WAVELENGTHS as f64 {
                    return Err(self.err(
                        field,
                        format!("{count} wavelengths; at most {MAX_WAVELENGTHS} are supported"),
                    ));
                }
                (0..count as usize)
                    .map(|i| r.start + r.step * i as f64)
                    .collect()
            }
        };
        if list.is_empty() {
            return Err(self.err(field, "at least one wavelength is required".into()));
        }
        if list.len() > MAX_WAVELENGTHS {
            return Err(self.err(
                field,
                format!(
                    "{} wavelengths; at most {MAX_WAVELENGTHS} are supported",
                    list.len()
                ),
            ));
        }
        for x in &list {
            self.positive(field, *x)?;
        }
        self.increasing(field, &list)?;
        Ok(list)
    }

    fn density(&self, field: &str, cfg: &DensityConfig) -> Result<DensityProfile, ConfigError> {
        Ok(match cfg {
            DensityConfig::Exponential { scale_height_m } => {
                self.positive(&format!("{field}.scale_height_m"), *scale_height_m)?;
                DensityProfile::Exponential {
                    scale_height_m: *scale_height_m,
                }
            }
            DensityConfig::Tent {
                bottom_m,
                peak_m,
                top_m,
            } => {
                self.finite(&format!("{field}.bottom_m"), *bottom_m)?;
                self.finite(&format!("{field}.peak_m"), *peak_m)?;
                self.finite(&format!("{field}.top_m"), *top_m)?;
                if !(bottom_m < peak_m && peak_m < top_m) {
                    return Err(self.err(
                        field,
                        format!(
                            "a tent needs bottom_m < peak_m < top_m, got {bottom_m}, {peak_m}, {top_m}"
                        ),
                    ));
                }
                DensityProfile::Tent {
                    bottom_m: *bottom_m,
                    peak_m: *peak_m,
                    top_m: *top_m,
                }
            }
            DensityConfig::Constant => DensityProfile::Constant,
            DensityConfig::PiecewiseLinear {
                altitudes_m,
                values,
            } => {
                if altitudes_m.len() < 2 {
                    return Err(self.err(
                        &format!("{field}.altitudes_m"),
                        "needs at least two altitudes".into(),
                    ));
                }
                self.increasing(&format!("{field}.altitudes_m"), altitudes_m)?;
                if values.len() != altitudes_m.len() {
                    return Err(self.err(
                        &format!("{field}.values"),
                        format!(
                            "has {} values for {} altitudes",
                            values.len(),
                            altitudes_m.len()
                        ),
                    ));
                }
                for x in values {
                    self.non_negative(&format!("{field}.values"), *x)?;
                }
                DensityProfile::PiecewiseLinear {
                    altitudes_m: altitudes_m.clone(),
                    values: values.clone(),
                }
            }
        })
    }

    /// Evaluates a spectral quantity at the samples. `column_m` is the
    /// species' vertical column ∫ρ dh (for ozone-column), `None` where that
    /// model makes no sense.
    fn spectral(
        &self,
        field: &str,
        cfg: &SpectralConfig,
        wl: &Wavelengths,
        column_m: Option<f64>,
    ) -> Result<Vec<f64>, ConfigError> {
        let n = wl.len();
        let values = match cfg {
            SpectralConfig::Constant(c) => vec![self.finite(field, *c)?; n],
            SpectralConfig::List(list) => {
                self.list_len(field, list.len(), n)?;
                for x in list {
                    self.finite(field, *x)?;
                }
                list.clone()
            }
            SpectralConfig::Model(SpectralModel::PowerLaw {
                at_1000nm,
                exponent,
            }) => {
                self.finite(&format!("{field}.at_1000nm"), *at_1000nm)?;
                self.finite(&format!("{field}.exponent"), *exponent)?;
                wl.centers_nm
                    .iter()
                    .map(|l| at_1000nm * (l / 1000.0).powf(-exponent))
                    .collect()
            }
            SpectralConfig::Model(SpectralModel::Table {
                wavelengths_nm,
                values,
            }) => {
                let wf = format!("{field}.wavelengths_nm");
                if wavelengths_nm.len() < 2 {
                    return Err(self.err(&wf, "a table needs at least two wavelengths".into()));
                }
                self.increasing(&wf, wavelengths_nm)?;
                if values.len() != wavelengths_nm.len() {
                    return Err(self.err(
                        &format!("{field}.values"),
                        format!(
                            "has {} values for {} wavelengths",
                            values.len(),
                            wavelengths_nm.len()
                        ),
                    ));
                }
                for x in values {
                    self.finite(&format!("{field}.values"), *x)?;
                }
                let curve = spectrum::Curve {
                    x_nm: wavelengths_nm.clone(),
                    y: values.clone(),
                };
                self.inside_data(field, wl, curve.range_nm(), "table's")?;
                wl.centers_nm.iter().map(|&l| curve.at(l)).collect()
            }
            SpectralConfig::Model(SpectralModel::OzoneColumn { dobson_units }) => {
                self.non_negative(&format!("{field}.dobson_units"), *dobson_units)?;
                let Some(column_m) = column_m else {
                    return Err(self.err(
                        field,
                        "ozone-column only applies to a species' absorption".into(),
                    ));
                };
                if !(column_m > 0.0) {
                    return Err(self.err(
                        field,
                        "the species' density profile is zero inside the atmosphere, so a column \
                         amount cannot be spread over it"
                            .into(),
                    ));
                }
                let xs = spectrum::ozone_cross_section();
                let (lo, hi) = (xs.x_nm[0], xs.binned_end_nm());
                self.inside_data(field, wl, (lo, hi), "ozone cross-section")?;
                let peak_number_density =
                    dobson_units * spectrum::MOLECULES_PER_M2_PER_DOBSON / column_m;
                wl.bin_average_binned(xs)
                    .into_iter()
                    .map(|sigma| sigma * peak_number_density)
                    .collect()
            }
        };
        Ok(values)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Resampling into wider bins keeps the span, the sun's energy in it
    /// and every spectrum's mean; 0 or more bins than samples is a copy.
    #[test]
    fn resampling_keeps_the_energy_and_the_span() {
        let atm = Atmosphere::load("earth").unwrap();
        let energy = |a: &Atmosphere| -> f64 {
            (0..a.wavelengths.len())
                .map(|i| {
                    let (lo, hi) = a.wavelengths.bin(i);
                    a.sun_irradiance[i] * (hi - lo)
                })
                .sum()
        };
        let r = atm.resampled(15);
        assert_eq!(r.wavelengths.len(), 15);
        assert_eq!(r.wavelengths.edges_nm[0], atm.wavelengths.edges_nm[0]);
        assert!((r.wavelengths.edges_nm[15] - atm.wavelengths.edges_nm[41]).abs() < 1e-9);
        assert!((energy(&r) / energy(&atm) - 1.0).abs() < 1e-12);
        // Rayleigh's λ^-4 averaged over a bin lies between its ends' values.
        let air = &r.species[0].scattering_per_m;
        assert!(air.windows(2).all(|w| w[0] > w[1]));
        assert_eq!(atm.resampled(0).wavelengths.len(), 41);
        assert_eq!(atm.resampled(41).wavelengths.len(), 41);
        assert_eq!(r.species.len(), atm.species.len());
    }
}
