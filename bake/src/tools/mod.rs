//! The measurement tools: the tables against the reference on the probe
//! sets (`accuracy`), speed against accuracy over bake settings
//! (`evaluate`), what each scene needs (`scenes`), pictures through the
//! runtime (`render`) and CIEDE2000 (`delta_e`).

pub mod accuracy;
pub mod delta_e;
pub mod evaluate;
pub mod render;
pub mod scenes;
