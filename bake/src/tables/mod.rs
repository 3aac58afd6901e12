//! The bake: tables built from an atmosphere (see DESIGN.md, "The tables we
//! emit"), each with `precompute_*` (fill) and `lookup_*` (read back the
//! way the runtime will) parts.

pub mod aerial;
pub mod bake;
pub mod derived;
pub mod eval;
pub mod fold;
pub mod krylov;
pub mod ms;
pub mod rmu;
pub mod shadow;
pub mod sky;
