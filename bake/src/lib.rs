//! skytables bake: the atmosphere model, the reference solvers and (with the
//! bake issue) the table builders behind the `sky-bake` command.
//!
//! Reading order (Bruneton's, as DESIGN.md recommends): [`config`] →
//! [`atmosphere`] (validated model) → [`density`], [`phase`], [`spectrum`]
//! → [`geometry`] → [`optics`] (column densities, transmittance) →
//! [`single`] (quadrature of the paper's eq. 1) → [`mc`] (Monte Carlo
//! multiple scattering) → [`probe`] (the CLI's geometry and reports).
//!
//! Conventions: SI units, planet-centred frame in metres; directions are
//! unit vectors pointing away from the viewer (views) or toward the sun
//! (`to_sun`); spectral radiance in W m⁻² sr⁻¹ nm⁻¹ (per unit solar
//! irradiance when the sun's irradiance is 1).

pub mod accuracy;
pub mod atmosphere;
pub mod config;
pub mod delta_e;
pub mod density;
pub mod evaluate;
pub mod exr_out;
pub mod fastmath;
pub mod flags;
pub mod geometry;
pub mod mc;
pub mod optics;
pub mod phase;
pub mod probe;
pub mod render;
pub mod rng;
pub mod scenes;
pub mod single;
pub mod skytab;
pub mod spectrum;
pub mod sun;
pub mod tables;

pub use atmosphere::Atmosphere;
