//! Shared helpers for the end-to-end and reference-validation tests.

use skytables_bake::Atmosphere;

/// The example atmosphere (also `docs/examples/example.toml`).
pub const EXAMPLE_TOML: &str = include_str!("../../docs/examples/example.toml");

/// The example atmosphere, validated.
pub fn example() -> Atmosphere {
    Atmosphere::from_toml("example", EXAMPLE_TOML).expect("example atmosphere parses")
}

/// An atmosphere built from TOML text, panicking with the error if invalid.
pub fn atmosphere(text: &str) -> Atmosphere {
    Atmosphere::from_toml("test", text).unwrap_or_else(|e| panic!("{e}"))
}
