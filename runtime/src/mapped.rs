//! Memory-mapped files (the `std` feature): the only `unsafe` in the crate.

extern crate std;

use crate::load::{LoadError, Sky};
use core::fmt;
use std::fs::File;
use std::path::Path;

/// Why a file cannot be opened by [`MappedSky::open`].
#[derive(Debug)]
#[non_exhaustive]
pub enum OpenError {
    /// The file could not be opened or mapped.
    Io(std::io::Error),
    /// The bytes are not a valid table file.
    Load(LoadError),
}

impl fmt::Display for OpenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            OpenError::Io(e) => write!(f, "cannot map the file: {e}"),
            OpenError::Load(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for OpenError {}

/// A table file mapped into memory: opening costs the validation of
/// [`Sky::from_bytes`] only; pages are read on first use.
///
/// The file must not be truncated or rewritten in place while it is mapped
/// (`sky-bake` writes a new file and renames it over the old one, which
/// leaves existing mappings intact).
pub struct MappedSky {
    // Declared before `map` and `expanded`: dropped first, so it never
    // outlives the pages or the buffer it borrows.
    sky: Sky<'static>,
    map: memmap2::Mmap,
    /// The f16 tables widened to f32 (empty for an all-f32 file). A `Vec`
    /// (not a `Box`): moving it does not assert uniqueness of its buffer,
    /// which `sky` borrows.
    expanded: std::vec::Vec<f32>,
}

impl MappedSky {
    /// Maps and validates the file at `path` (structure only; see
    /// [`MappedSky::verify`]).
    pub fn open(path: impl AsRef<Path>) -> Result<Self, OpenError> {
        let file = File::open(path).map_err(OpenError::Io)?;
        // SAFETY: the mapping is read-only and private to this value; the
        // documented contract is that the file is not modified in place
        // while mapped (the bake replaces files by rename).
        #[allow(unsafe_code)]
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(OpenError::Io)?;
        // SAFETY: the mapped pages stay at the same address until `map` is
        // dropped, which happens after `sky` (field order) and never while
        // a `Sky<'_>` handed out by `sky()` (bounded by `&self`) is alive.
        // The 'static lifetime never leaves this struct.
        #[allow(unsafe_code)]
        let bytes: &'static [u8] = unsafe { core::slice::from_raw_parts(map.as_ptr(), map.len()) };
        let n = Sky::expanded_len(bytes).map_err(OpenError::Load)?;
        let mut expanded: std::vec::Vec<f32> = std::vec![0.0f32; n];
        // SAFETY: the vector's heap buffer does not move when the vector
        // moves into the struct (it is never resized), is never written after this point, and is
        // dropped after `sky` (field order); as for `bytes`, the 'static
        // lifetime never leaves this struct.
        #[allow(unsafe_code)]
        let buffer: &'static mut [f32] =
            unsafe { core::slice::from_raw_parts_mut(expanded.as_mut_ptr(), expanded.len()) };
        let sky = Sky::from_bytes_expanded(bytes, buffer).map_err(OpenError::Load)?;
        Ok(MappedSky { sky, map, expanded })
    }

    /// The opened tables, borrowed from the mapping.
    pub fn sky(&self) -> Sky<'_> {
        self.sky
    }

    /// The mapped file's bytes, page-aligned (what [`Sky::from_bytes`]
    /// reads; the benches time opening with them).
    pub fn bytes(&self) -> &[u8] {
        &self.map
    }

    /// The mapped file's size, bytes.
    pub fn len(&self) -> usize {
        self.map.len()
    }

    /// Whether the mapped file is empty (never, once opened).
    pub fn is_empty(&self) -> bool {
        self.map.is_empty()
    }

    /// f32 values held in memory for the file's f16 tables (0 for an f32
    /// file, whose tables are read from the mapping in place).
    pub fn expanded_len(&self) -> usize {
        self.expanded.len()
    }

    /// Checks every section's checksum (reads the whole file).
    pub fn verify(&self) -> Result<(), u32> {
        self.sky.verify()
    }
}
