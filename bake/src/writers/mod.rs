//! The writers: the `.skytab` file (`skytab`: the writer and the helpers
//! that read a file back) and the EXR copies of the tables (`exr_out`).

pub mod exr_out;
pub mod skytab;
