//! skytables runtime: answers sky, sun, fog and skylight queries from baked
//! `*.skytab` tables, `no_std`, without allocation.
//!
//! Status: the query API arrives with the runtime issue, after the file
//! format (bake issue). Until then this crate only re-exports the shared
//! formulas it will apply at query time, so the workspace already checks that
//! they build for `no_std`.
#![no_std]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub use skytables_formats::{colour, phase};
