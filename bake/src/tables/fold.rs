//! How a bake's spectral values become a table's channels: CIE XYZ (exact
//! fold of the binned spectrum), linear sRGB (XYZ then the Rec. 709
//! matrix), or one channel per wavelength.

use crate::physics::atmosphere::Atmosphere;
use crate::physics::spectrum::ColourFold;
use skytables_formats::colour::XYZ_TO_LINEAR_SRGB;
use skytables_formats::layout::ChannelLayout;

/// Output channels of the bake.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Channels {
    /// CIE 1931 XYZ.
    Xyz,
    /// Linear sRGB.
    LinearSrgb,
    /// The bake's wavelengths.
    Spectral,
}

impl Channels {
    /// The file's channel layout code.
    pub fn layout(self) -> ChannelLayout {
        match self {
            Channels::Xyz => ChannelLayout::Xyz,
            Channels::LinearSrgb => ChannelLayout::LinearSrgb,
            Channels::Spectral => ChannelLayout::Spectral,
        }
    }

    /// CLI/metadata name.
    pub fn name(self) -> &'static str {
        match self {
            Channels::Xyz => "xyz",
            Channels::LinearSrgb => "srgb",
            Channels::Spectral => "spectral",
        }
    }
}

/// A linear map from per-wavelength values to channels: `channel[c] =
/// Σ_w matrix[c][w] · value[w]`.
#[derive(Debug, Clone)]
pub struct Fold {
    /// Channels.
    pub channels: Channels,
    /// `[channel][wavelength]`.
    pub matrix: Vec<Vec<f64>>,
}

impl Fold {
    /// The fold of spectral radiance (W m⁻² sr⁻¹ nm⁻¹) to the channels.
    pub fn new(atm: &Atmosphere, channels: Channels) -> Self {
        let nw = atm.wavelengths.len();
        let matrix = match channels {
            Channels::Spectral => (0..nw)
                .map(|c| (0..nw).map(|w| if w == c { 1.0 } else { 0.0 }).collect())
                .collect(),
            Channels::Xyz => ColourFold::new(&atm.wavelengths).weights.to_vec(),
            Channels::LinearSrgb => {
                let xyz = ColourFold::new(&atm.wavelengths).weights;
                (0..3)
                    .map(|c| {
                        (0..nw)
                            .map(|w| (0..3).map(|j| XYZ_TO_LINEAR_SRGB[c][j] * xyz[j][w]).sum())
                            .collect()
                    })
                    .collect()
            }
        };
        Fold { channels, matrix }
    }

    /// Number of channels.
    pub fn count(&self) -> usize {
        self.matrix.len()
    }

    /// The same fold with each wavelength's column scaled by `scale[w]`.
    pub fn scaled(&self, scale: &[f64]) -> Vec<Vec<f64>> {
        self.matrix
            .iter()
            .map(|row| row.iter().zip(scale).map(|(m, s)| m * s).collect())
            .collect()
    }

    /// Applies a (possibly scaled) matrix to a spectrum, writing `out`.
    #[inline]
    pub fn apply(matrix: &[Vec<f64>], spectrum: &[f64], out: &mut [f32]) {
        for (o, row) in out.iter_mut().zip(matrix) {
            *o = row.iter().zip(spectrum).map(|(m, v)| m * v).sum::<f64>() as f32;
        }
    }
}
