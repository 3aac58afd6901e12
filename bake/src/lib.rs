//! skytables bake: the atmosphere model, the reference solvers, the table
//! builders and the tools behind the `sky-bake` command, in rooms:
//!
//! - [`physics`]: the atmosphere as described ([`physics::config`]) and
//!   resolved ([`physics::atmosphere`]), densities, phase functions,
//!   spectra, the sun, shell geometry, optical depths.
//! - [`solvers`]: the reference solvers, independent of the tables (the
//!   eq. 1 quadrature [`solvers::single`], the Monte Carlo
//!   [`solvers::mc`]) and the probe reports.
//! - [`tables`]: one module per table and the bake pipeline
//!   ([`tables::bake`]).
//! - [`writers`]: the `.skytab` file and its EXR copies.
//! - [`tools`]: accuracy, evaluate, scenes, render.
//! - [`cli`]: the command line's flag ranges (the subcommands are in
//!   `main.rs`).
//!
//! Reading order (Bruneton's, as DESIGN.md recommends): config →
//! atmosphere (validated model) → density, phase, spectrum → geometry →
//! optics (column densities, transmittance) → single (quadrature of the
//! paper's eq. 1) → mc (Monte Carlo multiple scattering) → probe (the
//! CLI's geometry and reports) → the tables.
//!
//! Conventions: SI units, planet-centred frame in metres; directions are
//! unit vectors pointing away from the viewer (views) or toward the sun
//! (`to_sun`); spectral radiance in W m⁻² sr⁻¹ nm⁻¹ (per unit solar
//! irradiance when the sun's irradiance is 1).

pub mod cli;
pub mod physics;
pub mod solvers;
pub mod tables;
pub mod tools;
pub mod writers;

pub use physics::atmosphere::Atmosphere;
