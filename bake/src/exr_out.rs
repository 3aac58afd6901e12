//! OpenEXR copies of the tables for inspection in ordinary HDR tools.
//!
//! Tiling (documented in data-schema.md): a 2-D table is an image with the
//! slower axis as rows; a 3-D table (a, b, c) is b×c tiles side by side…
//! concretely, node (i0, …, i_{n−1}) of axes with counts (n0, …) maps to
//! pixel x = i_{n−1} + n_{n−1}·i_{n−3} + …, y = i_{n−2} + n_{n−2}·i_{n−4} + …:
//! the two fastest axes make one tile, the third-fastest repeats tiles
//! horizontally, the fourth vertically, a fifth horizontally again.

use crate::tables::bake::SectionData;
use exr::prelude::*;
use std::path::Path;

/// Channel names for a section.
pub fn channel_names(s: &SectionData, wavelengths_nm: &[f64], species: &[String]) -> Vec<String> {
    use skytables_formats::layout::ChannelLayout::*;
    match s.layout {
        Xyz => vec!["X".into(), "Y".into(), "Z".into()],
        LinearSrgb => vec!["R".into(), "G".into(), "B".into()],
        Spectral => wavelengths_nm
            .iter()
            .map(|l| format!("L{l:.1}nm"))
            .collect(),
        LogColumnDensity => species.iter().map(|n| format!("ln1p_column_{n}")).collect(),
        Fields | None => (0..s.channels).map(|c| format!("field{c}")).collect(),
    }
}

/// Image size and pixel of a node for the atlas tiling.
pub fn atlas_layout(counts: &[u32]) -> (usize, usize) {
    let n = counts.len();
    let mut w = 1usize;
    let mut h = 1usize;
    for (a, &c) in counts.iter().enumerate() {
        let from_end = n - 1 - a;
        if from_end % 2 == 0 {
            w *= c as usize;
        } else {
            h *= c as usize;
        }
    }
    (w, h)
}

fn node_pixel(counts: &[u32], index: &[usize]) -> (usize, usize) {
    let n = counts.len();
    let (mut x, mut y, mut sx, mut sy) = (0, 0, 1, 1);
    for a in (0..n).rev() {
        let from_end = n - 1 - a;
        if from_end % 2 == 0 {
            x += index[a] * sx;
            sx *= counts[a] as usize;
        } else {
            y += index[a] * sy;
            sy *= counts[a] as usize;
        }
    }
    (x, y)
}

/// Writes one section as an EXR atlas (f32 samples).
pub fn write_section(
    path: &Path,
    s: &SectionData,
    names: &[String],
) -> std::result::Result<(), String> {
    let counts: Vec<u32> = if s.axes.is_empty() {
        vec![1]
    } else {
        s.axes.iter().map(|a| a.count).collect()
    };
    let (w, h) = atlas_layout(&counts);
    let nc = s.channels as usize;
    let mut planes = vec![vec![0f32; w * h]; nc];
    let total: usize = counts.iter().map(|&c| c as usize).product();
    let mut index = vec![0usize; counts.len()];
    for node in 0..total {
        let mut rem = node;
        for a in (0..counts.len()).rev() {
            index[a] = rem % counts[a] as usize;
            rem /= counts[a] as usize;
        }
        let (x, y) = node_pixel(&counts, &index);
        for c in 0..nc {
            planes[c][y * w + x] = s.values[node * nc + c];
        }
    }
    let list: Vec<AnyChannel<FlatSamples>> = names
        .iter()
        .zip(planes)
        .map(|(n, p)| AnyChannel::new(n.as_str(), FlatSamples::F32(p)))
        .collect();
    let image = Image::from_channels((w, h), AnyChannels::sort(list.into()));
    image.write().to_file(path).map_err(|e| e.to_string())
}

/// Writes linear RGB pixels (row-major, top row first) as an uncompressed
/// f32 OpenEXR image with channels R, G, B.
pub fn write_rgb(
    path: &Path,
    width: usize,
    height: usize,
    pixels: &[glam::Vec3],
) -> std::result::Result<(), String> {
    write_rgb_file(path, width, height, |x, y| {
        let p = pixels[y * width + x];
        (p.x, p.y, p.z)
    })
    .map_err(|e| e.to_string())
}
