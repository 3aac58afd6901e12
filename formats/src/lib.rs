//! What the bake and the runtime of skytables must compute identically.
//!
//! Everything here is written once and used by both sides (see DESIGN.md,
//! "Rules of the house"): the phase functions the runtime applies at query
//! time, the colour folds (CIE 1931 XYZ → linear sRGB, luminance), and, with
//! the bake issue, the file layout and the table parameterisations.
//!
//! `no_std`, no allocation, `forbid(unsafe_code)`. Functions are generic over
//! [`Real`] (implemented for `f32` and `f64`) so the bake can work in `f64`
//! and the runtime in `f32` with the same formulas.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod colour;
pub mod phase;
pub mod real;

pub use real::Real;
