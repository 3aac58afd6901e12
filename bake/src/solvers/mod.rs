//! The reference solvers, independent of the tables: the quadrature of
//! single scattering (`single`, the paper's eq. 1), the spherical Monte
//! Carlo with per-order tallies (`mc`), its random streams (`rng`), and
//! the probe geometry and reports of `sky-bake probe` (`probe`).

pub mod mc;
pub mod probe;
pub mod rng;
pub mod single;
