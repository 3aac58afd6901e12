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
    let mut image = Image::from_channels((w, h), AnyChannels::sort(list.into()));
    let attributes = &mut image.layer_data.attributes.other;
    for (name, value) in axis_attributes(s, &counts) {
        attributes.insert(Text::from(name.as_str()), value);
    }
    // Blocks in increasing order: the parallel compressor's completion
    // order otherwise reorders the file's blocks from run to run.
    image.layer_data.encoding.line_order = LineOrder::Increasing;
    image.write().to_file(path).map_err(|e| e.to_string())
}

/// The header attributes that say what a section's image holds, for a
/// reader that wants the table back as a texture (`skytables:` names; read
/// back by the independent OpenEXR reader in the tests):
/// `skytables:section` (its name), `skytables:kind` and `skytables:tag`
/// (the file's section kind and tag), `skytables:file_encoding` (`ln` when
/// the `.skytab` stores the natural log of the values, `linear` otherwise;
/// the image always holds the values themselves),
/// `skytables:axes` (the axis count), and per axis `n` (slowest first)
/// `skytables:axisN:count`, `:mapping` (data-schema.md's mapping name),
/// `:lo`, `:hi` (its range parameters as stored) and `:pixel` (`x` or `y`
/// and the axis's stride in pixels along it: the tiling of this module's
/// doc, the two fastest axes one tile, the third repeating tiles across,
/// the fourth down, a fifth across again).
pub fn axis_attributes(s: &SectionData, counts: &[u32]) -> Vec<(String, AttributeValue)> {
    let mut out = vec![
        (
            "skytables:section".to_string(),
            AttributeValue::Text(Text::from(s.name.as_str())),
        ),
        (
            "skytables:kind".to_string(),
            AttributeValue::I32(s.kind as i32),
        ),
        (
            "skytables:tag".to_string(),
            AttributeValue::I32(s.tag as i32),
        ),
        (
            "skytables:file_encoding".to_string(),
            AttributeValue::Text(Text::from(if s.log { "ln" } else { "linear" })),
        ),
        (
            "skytables:axes".to_string(),
            AttributeValue::I32(s.axes.len() as i32),
        ),
    ];
    let n = counts.len();
    let (mut sx, mut sy) = (1usize, 1usize);
    let mut strides = vec![(' ', 0usize); n];
    for a in (0..n).rev() {
        if (n - 1 - a) % 2 == 0 {
            strides[a] = ('x', sx);
            sx *= counts[a] as usize;
        } else {
            strides[a] = ('y', sy);
            sy *= counts[a] as usize;
        }
    }
    for (i, ax) in s.axes.iter().enumerate() {
        let key = |f: &str| format!("skytables:axis{i}:{f}");
        out.push((key("count"), AttributeValue::I32(ax.count as i32)));
        out.push((
            key("mapping"),
            AttributeValue::Text(Text::from(ax.mapping.name())),
        ));
        out.push((key("lo"), AttributeValue::F64(ax.lo)));
        out.push((key("hi"), AttributeValue::F64(ax.hi)));
        let (along, stride) = strides[i];
        out.push((
            key("pixel"),
            AttributeValue::Text(Text::from(format!("{along} stride {stride}").as_str())),
        ));
    }
    out
}

/// Writes linear RGB pixels (row-major, top row first) as an f32 OpenEXR
/// image with channels R, G, B (losslessly compressed, its blocks in
/// increasing order so the same pixels give the same bytes).
pub fn write_rgb(
    path: &Path,
    width: usize,
    height: usize,
    pixels: &[glam::Vec3],
) -> std::result::Result<(), String> {
    let channels = SpecificChannels::rgb(|at: Vec2<usize>| {
        let p = pixels[at.y() * width + at.x()];
        (p.x, p.y, p.z)
    });
    let mut image = Image::from_channels((width, height), channels);
    image.layer_data.encoding.line_order = LineOrder::Increasing;
    image.write().to_file(path).map_err(|e| e.to_string())
}
