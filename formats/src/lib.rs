//! What the bake and the runtime of skytables must compute identically.
//!
//! Everything here is written once and used by both sides (see DESIGN.md,
//! "Rules of the house"): the `*.skytab` file layout ([`layout`]), the table
//! parameterisations with their inverses ([`mapping`]), the interpolation
//! the runtime applies ([`interp`]), the phase functions applied at query
//! time ([`phase`]), the colour folds ([`colour`]) and each section kind's
//! shape, the file contract the bake writes and the runtime checks
//! ([`spec`]).
//!
//! `no_std`, no allocation, `forbid(unsafe_code)`. Functions are generic over
//! [`Real`] (implemented for `f32` and `f64`) so the bake can work in `f64`
//! and the runtime in `f32` with the same formulas.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod colour;
pub mod half;
pub mod interp;
pub mod layout;
pub mod mapping;
pub mod phase;
pub mod real;
pub mod sh;
pub mod spec;

pub use real::Real;
/// The lane types of the mappings' lane forms ([`mapping::x4`],
/// [`mapping::x8`]), re-exported so callers use the same `wide`.
pub use wide;
