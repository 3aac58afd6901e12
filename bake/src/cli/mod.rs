//! The `sky-bake` command line's shared parts: every numeric flag's
//! accepted range (`flags`).

pub mod flags;
