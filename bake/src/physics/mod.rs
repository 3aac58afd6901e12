//! Physics: the atmosphere as described (`config`, the TOML) and as
//! resolved (`atmosphere`), its density profiles, phase functions and
//! spectra, the sun's limb darkening, rays in the spherical shell
//! (`geometry`) and optical depths with the exponential integrators
//! (`optics`).

pub mod atmosphere;
pub mod config;
pub mod density;
pub mod fastmath;
pub mod geometry;
pub mod ground;
pub mod optics;
pub mod phase;
pub mod spectrum;
pub mod sun;
