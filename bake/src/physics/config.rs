//! The atmosphere description file (TOML, read with serde) and its
//! validation into an [`Atmosphere`](crate::physics::atmosphere::Atmosphere).
//!
//! Every rejection is one [`ConfigError`] naming the field (a path such as
//! `species[1].density.scale_height_m`) and the reason. Parsing does no I/O
//! beyond reading the file, so a rejected file leaves nothing behind.

use serde::Deserialize;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use std::fmt;

/// A rejected atmosphere description: which field, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Where the description came from (preset name or file path).
    pub source: String,
    /// The field, as a path (`species[0].phase.g`); empty for the whole file.
    pub field: String,
    /// What is wrong with it.
    pub reason: String,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "atmosphere {}: {}", self.source, self.reason)
        } else {
            write!(
                f,
                "atmosphere {}: field `{}`: {}",
                self.source, self.field, self.reason
            )
        }
    }
}

impl std::error::Error for ConfigError {}

/// The atmosphere file as written. See the README and `docs/atmosphere.md`
/// for the meaning of every field.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereConfig {
    /// Name of the atmosphere (defaults to the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Planet (ground) radius, m.
    #[serde(alias = "ground_radius_m")]
    pub planet_radius_m: f64,
    /// Radius of the top of the atmosphere, m.
    #[serde(alias = "atmosphere_radius_m")]
    pub top_radius_m: f64,
    /// Wavelength samples.
    pub wavelengths_nm: WavelengthsConfig,
    /// Lambertian ground albedo (dimensionless, [0, 1]).
    pub ground_albedo: SpectralConfig,
    /// The sun.
    pub sun: SunConfig,
    /// Constituents.
    pub species: Vec<SpeciesConfig>,
    /// What a bake of this atmosphere covers (optional; flags override).
    #[serde(default)]
    pub scene: Option<SceneConfig>,
}

/// The `[scene]` table: what a bake covers. Every field is optional.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneConfig {
    /// Highest viewer altitude tabulated, m.
    pub max_altitude_m: Option<f64>,
    /// Lowest sun elevation tabulated, degrees.
    pub min_sun_elevation_deg: Option<f64>,
    /// Longest aerial-perspective distance, m.
    pub fog_distance_m: Option<f64>,
    /// Stop adding orders when the ones left out would add less than this
    /// fraction of the total in each of CIE X, Y and Z.
    pub tolerance: Option<f64>,
    /// Output channels: "xyz", "srgb" or "spectral".
    pub channels: Option<String>,
    /// Storage precision of the grid tables: "f32" or "f16" (half the
    /// bytes; see data-schema.md for which sections qualify).
    pub precision: Option<String>,
}

/// Wavelength samples: an explicit list or a regular range (both ends
/// included).
#[derive(Debug, Clone, PartialEq)]
pub enum WavelengthsConfig {
    /// Explicit, strictly increasing list, nm.
    List(Vec<f64>),
    /// `{ start, end, step }`, nm.
    Range(RangeConfig),
}

/// A regular wavelength range, nm; `end` included when it falls on the grid.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeConfig {
    /// First wavelength, nm.
    pub start: f64,
    /// Last wavelength, nm.
    pub end: f64,
    /// Spacing, nm (> 0).
    pub step: f64,
}

/// The `[sun]` table.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SunConfig {
    /// Spectral irradiance at the top of the atmosphere on a surface
    /// perpendicular to the rays, W m⁻² nm⁻¹.
    pub irradiance: IrradianceConfig,
    /// Angular radius of the sun disk, degrees (default 0.2666°).
    #[serde(default = "default_sun_radius_deg")]
    pub angular_radius_deg: f64,
}

fn default_sun_radius_deg() -> f64 {
    0.2666
}

/// Solar irradiance: a constant, the name of a shipped spectrum, or a list.
#[derive(Debug, Clone, PartialEq)]
pub enum IrradianceConfig {
    /// The same value at every wavelength, W m⁻² nm⁻¹.
    Constant(f64),
    /// A shipped spectrum: `"astm-g173"`.
    Named(String),
    /// One value per wavelength, W m⁻² nm⁻¹.
    List(Vec<f64>),
}

/// One `[[species]]` entry.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeciesConfig {
    /// Name (unique).
    pub name: String,
    /// Phase function.
    pub phase: PhaseConfig,
    /// Density profile.
    pub density: DensityConfig,
    /// Scattering coefficient at density 1, m⁻¹.
    #[serde(default = "zero_spectral")]
    pub scattering_per_m: SpectralConfig,
    /// Absorption coefficient at density 1, m⁻¹.
    #[serde(default = "zero_spectral")]
    pub absorption_per_m: SpectralConfig,
}

fn zero_spectral() -> SpectralConfig {
    SpectralConfig::Constant(0.0)
}

/// `phase = { kind = ... }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum PhaseConfig {
    /// Rayleigh.
    Rayleigh,
    /// Henyey–Greenstein.
    #[serde(alias = "hg")]
    HenyeyGreenstein {
        /// Asymmetry parameter, (−1, 1).
        g: f64,
    },
    /// Cornette–Shanks.
    #[serde(alias = "cs")]
    CornetteShanks {
        /// Parameter g, (−1, 1).
        g: f64,
    },
    /// Isotropic.
    Isotropic,
    /// Absorbs only.
    None,
}

/// `density = { kind = ... }`; altitudes in metres above the ground.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum DensityConfig {
    /// exp(−h/H).
    Exponential {
        /// H, m.
        scale_height_m: f64,
    },
    /// Linear up from `bottom_m` to 1 at `peak_m`, down to 0 at `top_m`.
    Tent {
        /// m.
        bottom_m: f64,
        /// m.
        peak_m: f64,
        /// m.
        top_m: f64,
    },
    /// 1 everywhere.
    Constant,
    /// Interpolated table.
    #[serde(alias = "piecewise")]
    PiecewiseLinear {
        /// Knot altitudes, m, strictly increasing.
        altitudes_m: Vec<f64>,
        /// Densities at the knots.
        values: Vec<f64>,
    },
}

/// A spectral quantity: a number, one value per wavelength, or a model.
#[derive(Debug, Clone, PartialEq)]
pub enum SpectralConfig {
    /// Same at every wavelength.
    Constant(f64),
    /// One value per wavelength sample.
    List(Vec<f64>),
    /// A model evaluated at the samples.
    Model(SpectralModel),
}

/// Spectral models, `{ kind = ... }`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum SpectralModel {
    /// value = at_1000nm · (λ / 1000 nm)^(−exponent).
    PowerLaw {
        /// Value at 1000 nm.
        at_1000nm: f64,
        /// Exponent (4 for Rayleigh, the Ångström α for aerosols).
        exponent: f64,
    },
    /// Linear interpolation of a table (no extrapolation).
    Table {
        /// nm, strictly increasing.
        wavelengths_nm: Vec<f64>,
        /// Values at those wavelengths.
        values: Vec<f64>,
    },
    /// Ozone absorption from a total column in Dobson units and the shipped
    /// 233 K cross sections; the species' density profile shapes it.
    OzoneColumn {
        /// Column amount, DU (1 DU = 2.687e20 molecules m⁻²).
        dobson_units: f64,
    },
}

// ---- the "number, list or table" forms, with useful messages ----

impl<'de> Deserialize<'de> for WavelengthsConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = WavelengthsConfig;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a list of wavelengths in nm or a table { start, end, step }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<f64>::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(WavelengthsConfig::List)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                RangeConfig::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(WavelengthsConfig::Range)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for IrradianceConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = IrradianceConfig;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a number (W m^-2 nm^-1), \"astm-g173\", or a list with one value per wavelength",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(IrradianceConfig::Constant(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(IrradianceConfig::Constant(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(IrradianceConfig::Constant(v as f64))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Self::Value, E> {
                Ok(IrradianceConfig::Named(v.to_string()))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<f64>::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(IrradianceConfig::List)
            }
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for SpectralConfig {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = SpectralConfig;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a number, a list with one value per wavelength, or a table with kind = \
                     \"power-law\", \"table\" or \"ozone-column\"",
                )
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Self::Value, E> {
                Ok(SpectralConfig::Constant(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Self::Value, E> {
                Ok(SpectralConfig::Constant(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Self::Value, E> {
                Ok(SpectralConfig::Constant(v as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, seq: A) -> Result<Self::Value, A::Error> {
                Vec::<f64>::deserialize(de::value::SeqAccessDeserializer::new(seq))
                    .map(SpectralConfig::List)
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
                SpectralModel::deserialize(de::value::MapAccessDeserializer::new(map))
                    .map(SpectralConfig::Model)
            }
        }
        d.deserialize_any(V)
    }
}

/// Parses TOML text into the raw description; errors name the field path.
pub fn parse_toml(source: &str, text: &str) -> Result<AtmosphereConfig, ConfigError> {
    let err = |field: String, reason: String| ConfigError {
        source: source.to_string(),
        field,
        reason,
    };
    let de = toml::Deserializer::parse(text).map_err(|e| err(String::new(), e.to_string()))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        err(path, e.into_inner().to_string().trim_end().to_string())
    })
}

/// Names of the built-in atmospheres.
pub const PRESETS: [&str; 3] = ["earth", "earth-hazy", "rayleigh"];

/// The TOML text of a built-in atmosphere.
pub fn preset_toml(name: &str) -> Option<&'static str> {
    match name {
        "earth" => Some(include_str!("../../presets/earth.toml")),
        "earth-hazy" => Some(include_str!("../../presets/earth-hazy.toml")),
        "rayleigh" => Some(include_str!("../../presets/rayleigh.toml")),
        _ => None,
    }
}
