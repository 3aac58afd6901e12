//! Reading a baked file back through the runtime crate, as a simulator
//! will: what the accuracy report measures.

use glam::DVec3;
use skytables_runtime::Sky;

/// A baked file held in a 4-byte-aligned buffer, evaluated by the runtime.
pub struct TableSky {
    words: Vec<u32>,
    len: usize,
}

impl TableSky {
    /// Copies and validates the bytes of a file (f16 tables widened to
    /// f32 once, exactly: the runtime does the same at open).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let bytes = crate::writers::skytab::widen_f16(bytes).map_err(|e| e.to_string())?;
        let t = TableSky {
            words: crate::writers::skytab::aligned_words(&bytes),
            len: bytes.len(),
        };
        t.sky().map_err(|e| e.to_string())?;
        Ok(t)
    }

    fn sky(&self) -> Result<Sky<'_>, skytables_runtime::LoadError> {
        Sky::from_bytes(crate::writers::skytab::aligned_bytes(&self.words, self.len))
    }

    /// Radiance in the file's channels seen from `viewer` (planet-centred,
    /// m) along unit `view`, sun along unit `to_sun` (see
    /// `skytables_runtime::Sky::radiance`).
    pub fn radiance(&self, viewer: DVec3, view: DVec3, to_sun: DVec3) -> [f32; 3] {
        match self.sky() {
            Ok(sky) => sky.radiance(viewer.as_vec3(), view.as_vec3(), to_sun.as_vec3()),
            Err(_) => [0.0; 3],
        }
    }
}
