//! skytables runtime: answers sky, sun and skylight queries from baked
//! `*.skytab` tables, `no_std`, without allocation, without panics.
//!
//! ```text
//! let sky = Sky::from_bytes(&bytes)?;         // validates the structure once
//! let xyz = sky.radiance_xyz(pos, view, sun); // then no query can fail
//! ```
//!
//! **Frames and units.** Positions are planet-centred, in metres (f32);
//! directions are vectors (normalised here) pointing away from the viewer
//! (`view`) or toward the sun (`to_sun`). Radiance is in W m⁻² sr⁻¹ per
//! channel (CIE XYZ as baked, or linear sRGB through the Rec. 709 matrix);
//! luminance in cd m⁻². The `local_*` calls take the viewer's altitude (m)
//! and directions in its east-north-up frame instead.
//!
//! **Inputs are never trusted.** Positions with a NaN component read as
//! the ground at the north pole; positions below the ground as on the
//! ground; positions farther out than [`FAR_RADIUS_M`] (10⁹ m), however
//! far, infinite components included, as at that radius along their own
//! direction: in space, where a viewer sees the planet and its limb from
//! afar (`local_*` altitudes likewise: NaN and negative as the ground,
//! +∞ as far out). Zero, NaN or unnormalised directions are normalised, a
//! zero direction reads as straight up. Every output is finite.
//!
//! **Calls.** Sky radiance ([`Sky::radiance`] and colour variants, batch),
//! the sun disk with limb darkening ([`Sky::sun_disk`]), transmittance to
//! the top or the ground ([`Sky::transmittance`]), sun colour
//! ([`Sky::sun_irradiance`], batch), aerial perspective ([`Sky::fog`], batch),
//! irradiance on horizontal and tilted surfaces. Per frame (one camera,
//! one sun): [`SkyView`] and [`FogView`] do the camera's part of the
//! table lookups once into a caller's buffer, and then answer each pixel
//! with the single calls' bits at a fraction of their cost; [`SkyLut`]
//! and [`FogLut`] keep the same per-frame grids in the tables' own
//! encoding and read them four wide, faster again and within 5·10⁻⁵
//! (sky) and 2·10⁻⁴ (fog) of the single calls instead of bit-identical.
//!
//! **Channels.** Every call above answers colour: the file's channels for
//! an XYZ or sRGB file, CIE XYZ for a spectral file (one channel per
//! wavelength, up to 128), folded in the runtime with the colour-matching
//! weights the file stores. The `*_channels` calls
//! ([`Sky::radiance_channels`], [`Sky::fog_channels`], …) answer each of
//! the file's [`Sky::channel_count`] channels into a caller's slice,
//! [`Sky::channel_wavelength_nm`] names a spectral channel's wavelength. A
//! spectral file opens through [`Sky::from_bytes_expanded`] (or
//! `MappedSky`), which regroups its channels three by three. Feature `std`:
//! `MappedSky` (memory-mapped files). Feature `capi`: the C ABI
//! (`include/skytables.h`).
#![no_std]
// `unsafe` only in the memory mapping (feature `std`), each use with its
// SAFETY argument; without `std` it is forbidden outright.
#![cfg_attr(not(feature = "std"), forbid(unsafe_code))]
#![cfg_attr(feature = "std", deny(unsafe_code))]
#![deny(missing_docs)]

pub use skytables_formats::{colour, phase};

/// The `glam` the API takes and returns (0.34), re-exported so callers
/// need not match its version in their own manifest:
///
/// ```
/// use skytables_runtime::Vec3;
/// let up: Vec3 = skytables_runtime::glam::Vec3::Z;
/// assert_eq!(up, Vec3::new(0.0, 0.0, 1.0));
/// ```
pub use glam;
/// The vector type of every position, direction and colour (`glam::Vec3`).
pub use glam::Vec3;

mod coords;
mod fog;
mod fog_lut;
mod load;
mod lut;
mod query;
mod simd;
mod spectral;
mod view;

pub use fog::{FogView, fog_view_len};
pub use fog_lut::FogLut;
pub use lut::{SkyLut, sky_lut_len};
pub use view::{SkyView, sky_view_len};

pub use load::{LoadError, Sky};
pub use query::FAR_RADIUS_M;

#[cfg(feature = "std")]
mod mapped;
#[cfg(feature = "std")]
pub use mapped::{MappedSky, OpenError};

#[cfg(feature = "capi")]
#[allow(unsafe_code)] // FFI: raw pointers from C, each use with its SAFETY argument.
pub mod capi;
