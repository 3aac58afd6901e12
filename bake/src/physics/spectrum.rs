//! Measured spectra shipped with the project, wavelength sampling and bins,
//! bin averages, and the spectral → CIE XYZ fold.
//!
//! Data files (copied from `shared/data`, sources in each file's header) are
//! embedded with `include_str!` so the binary needs no data directory:
//! - ASTM G-173-03 extraterrestrial solar irradiance, W m⁻² nm⁻¹, 300–1000 nm;
//! - CIE 1931 2° colour-matching functions, 1 nm, 360–830 nm;
//! - ozone absorption cross section at 233 K, m² per molecule, 10 nm bins,
//!   360–840 nm.
//!
//! A bake's spectrum is *binned*: each sample wavelength λ_i stands for the
//! bin [e_i, e_{i+1}] around it (edges half-way between neighbours), and every
//! spectral quantity is the bin's average. Folding to colour integrates the
//! piecewise-constant binned spectrum against the colour-matching functions,
//! so it is exact for a binned spectrum.

use std::sync::OnceLock;

/// One tabulated curve: strictly increasing abscissae (nm) and values.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Wavelengths, nm, strictly increasing.
    pub x_nm: Vec<f64>,
    /// Values at `x_nm` (unit depends on the curve).
    pub y: Vec<f64>,
}

impl Curve {
    /// Wavelength range covered by the data, nm.
    pub fn range_nm(&self) -> (f64, f64) {
        (self.x_nm[0], *self.x_nm.last().unwrap())
    }

    /// Linear interpolation at `x` nm; clamps to the end values outside.
    pub fn at(&self, x: f64) -> f64 {
        let xs = &self.x_nm;
        if x <= xs[0] {
            return self.y[0];
        }
        if x >= xs[xs.len() - 1] {
            return self.y[xs.len() - 1];
        }
        let i = xs.partition_point(|&v| v <= x) - 1;
        let f = (x - xs[i]) / (xs[i + 1] - xs[i]);
        self.y[i] + f * (self.y[i + 1] - self.y[i])
    }

    /// Exact integral over [a, b] nm of the piecewise-linear interpolant,
    /// restricted to the data range (zero outside it).
    pub fn integral_linear(&self, a: f64, b: f64) -> f64 {
        let (lo, hi) = self.range_nm();
        let (a, b) = (a.max(lo), b.min(hi));
        if b <= a {
            return 0.0;
        }
        let xs = &self.x_nm;
        let mut sum = 0.0;
        let mut x0 = a;
        let mut i = xs.partition_point(|&v| v <= a).saturating_sub(1);
        while x0 < b {
            let x1 = if i + 1 < xs.len() {
                xs[i + 1].min(b)
            } else {
                b
            };
            if x1 > x0 {
                sum += 0.5 * (self.at(x0) + self.at(x1)) * (x1 - x0);
            }
            x0 = x1;
            i += 1;
        }
        sum
    }

    /// Exact integral over [a, b] nm when each row holds the mean over the
    /// bin from its abscissa to the next one (the last row's bin has the
    /// width of the one before it). Zero outside the data.
    pub fn integral_binned(&self, a: f64, b: f64) -> f64 {
        let xs = &self.x_nm;
        let n = xs.len();
        let mut sum = 0.0;
        for i in 0..n {
            let lo = xs[i];
            let hi = if i + 1 < n {
                xs[i + 1]
            } else {
                xs[i] + (xs[i] - xs[i - 1])
            };
            let (l, h) = (lo.max(a), hi.min(b));
            if h > l {
                sum += self.y[i] * (h - l);
            }
        }
        sum
    }

    /// Upper end of a binned curve's data (last bin's right edge), nm.
    pub fn binned_end_nm(&self) -> f64 {
        let n = self.x_nm.len();
        self.x_nm[n - 1] + (self.x_nm[n - 1] - self.x_nm[n - 2])
    }
}

fn parse_csv(text: &str, columns: usize) -> Vec<Vec<f64>> {
    let mut cols = vec![Vec::new(); columns];
    for line in text.lines() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        let Ok(first) = fields[0].trim().parse::<f64>() else {
            continue; // header row
        };
        cols[0].push(first);
        for (c, col) in cols.iter_mut().enumerate().skip(1) {
            col.push(
                fields[c]
                    .trim()
                    .parse()
                    .expect("embedded data is well formed"),
            );
        }
    }
    cols
}

/// ASTM G-173-03 extraterrestrial spectral irradiance, W m⁻² nm⁻¹ on a
/// surface perpendicular to the sun's rays at 1 AU; 300–1000 nm.
pub fn solar_astm_g173() -> &'static Curve {
    static DATA: OnceLock<Curve> = OnceLock::new();
    DATA.get_or_init(|| {
        let c = parse_csv(
            include_str!("../../data/solar_irradiance_astm_g173_etr.csv"),
            2,
        );
        Curve {
            x_nm: c[0].clone(),
            y: c[1].clone(),
        }
    })
}

/// CIE 1931 2° colour-matching functions x̄, ȳ, z̄ (dimensionless), 1 nm
/// steps, 360–830 nm.
pub fn cie_1931() -> &'static [Curve; 3] {
    static DATA: OnceLock<[Curve; 3]> = OnceLock::new();
    DATA.get_or_init(|| {
        let c = parse_csv(include_str!("../../data/cie1931_2deg_cmf.csv"), 4);
        let mk = |i: usize| Curve {
            x_nm: c[0].clone(),
            y: c[i].clone(),
        };
        [mk(1), mk(2), mk(3)]
    })
}

/// Ozone absorption cross section at 233 K, m² per molecule, each row the
/// mean over a 10 nm bin starting at its wavelength (360–840 nm).
pub fn ozone_cross_section() -> &'static Curve {
    static DATA: OnceLock<Curve> = OnceLock::new();
    DATA.get_or_init(|| {
        let c = parse_csv(include_str!("../../data/ozone_cross_section_233k.csv"), 2);
        Curve {
            x_nm: c[0].clone(),
            y: c[1].clone(),
        }
    })
}

/// CIE D65 relative spectral power (100 at 560 nm), 5 nm steps, 300–780 nm.
pub fn cie_d65() -> &'static Curve {
    static DATA: OnceLock<Curve> = OnceLock::new();
    DATA.get_or_init(|| {
        let c = parse_csv(include_str!("../../data/cie_d65.csv"), 2);
        Curve {
            x_nm: c[0].clone(),
            y: c[1].clone(),
        }
    })
}

/// Molecules per m² in one Dobson unit.
pub const MOLECULES_PER_M2_PER_DOBSON: f64 = 2.687e20;

/// The bake's wavelength samples and the bins they stand for.
#[derive(Debug, Clone, PartialEq)]
pub struct Wavelengths {
    /// Sample wavelengths, nm, strictly increasing.
    pub centers_nm: Vec<f64>,
    /// Bin edges, nm, `centers_nm.len() + 1` values: sample i stands for
    /// `[edges[i], edges[i+1]]`.
    pub edges_nm: Vec<f64>,
}

impl Wavelengths {
    /// Bins from sample wavelengths: edges half-way between neighbours; the
    /// outer edges mirror the neighbouring half-width (a single sample gets
    /// a 10 nm bin).
    pub fn from_centers(centers_nm: Vec<f64>) -> Self {
        let n = centers_nm.len();
        let mut edges = Vec::with_capacity(n + 1);
        if n == 1 {
            edges.push(centers_nm[0] - 5.0);
            edges.push(centers_nm[0] + 5.0);
        } else {
            edges.push(centers_nm[0] - 0.5 * (centers_nm[1] - centers_nm[0]));
            for i in 0..n - 1 {
                edges.push(0.5 * (centers_nm[i] + centers_nm[i + 1]));
            }
            edges.push(centers_nm[n - 1] + 0.5 * (centers_nm[n - 1] - centers_nm[n - 2]));
        }
        Wavelengths {
            centers_nm,
            edges_nm: edges,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.centers_nm.len()
    }

    /// True when there are no samples (never for a validated atmosphere).
    pub fn is_empty(&self) -> bool {
        self.centers_nm.is_empty()
    }

    /// Bin of sample `i`, nm.
    pub fn bin(&self, i: usize) -> (f64, f64) {
        (self.edges_nm[i], self.edges_nm[i + 1])
    }

    /// Average of a piecewise-linear curve over each bin (the part of the bin
    /// inside the data; the caller checks the centres lie inside).
    pub fn bin_average_linear(&self, curve: &Curve) -> Vec<f64> {
        let (lo, hi) = curve.range_nm();
        (0..self.len())
            .map(|i| {
                let (a, b) = self.bin(i);
                let (a, b) = (a.max(lo), b.min(hi));
                if b > a {
                    curve.integral_linear(a, b) / (b - a)
                } else {
                    curve.at(self.centers_nm[i])
                }
            })
            .collect()
    }

    /// Average of a binned curve (rows are means over their own bins) over
    /// each sample's bin, clipped to the data.
    pub fn bin_average_binned(&self, curve: &Curve) -> Vec<f64> {
        let (lo, hi) = (curve.x_nm[0], curve.binned_end_nm());
        (0..self.len())
            .map(|i| {
                let (a, b) = self.bin(i);
                let (a, b) = (a.max(lo), b.min(hi));
                curve.integral_binned(a, b) / (b - a)
            })
            .collect()
    }
}

/// Weights that fold a binned spectrum to CIE 1931 XYZ:
/// `X = Σ_i weights[0][i] · L_i`, likewise Y and Z, with `weights[c][i]` the
/// integral of the colour-matching function c over bin i (nm). With L in
/// W m⁻² sr⁻¹ nm⁻¹ the result is in W m⁻² sr⁻¹ (×683 lm/W for Y gives cd m⁻²).
#[derive(Debug, Clone)]
pub struct ColourFold {
    /// `[x̄, ȳ, z̄]` bin integrals, nm, one per sample.
    pub weights: [Vec<f64>; 3],
}

impl ColourFold {
    /// The fold for these bins.
    pub fn new(wavelengths: &Wavelengths) -> Self {
        let cmf = cie_1931();
        let w = |c: usize| {
            (0..wavelengths.len())
                .map(|i| {
                    let (a, b) = wavelengths.bin(i);
                    cmf[c].integral_linear(a, b)
                })
                .collect::<Vec<_>>()
        };
        ColourFold {
            weights: [w(0), w(1), w(2)],
        }
    }

    /// CIE XYZ of a binned spectrum.
    pub fn xyz(&self, spectrum: &[f64]) -> [f64; 3] {
        let f = |c: usize| {
            self.weights[c]
                .iter()
                .zip(spectrum)
                .map(|(w, l)| w * l)
                .sum()
        };
        [f(0), f(1), f(2)]
    }

    /// Standard error of each XYZ component from independent per-sample
    /// standard errors.
    pub fn xyz_std_error(&self, std_error: &[f64]) -> [f64; 3] {
        let f = |c: usize| {
            self.weights[c]
                .iter()
                .zip(std_error)
                .map(|(w, e)| (w * e) * (w * e))
                .sum::<f64>()
                .sqrt()
        };
        [f(0), f(1), f(2)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn data_loads_with_expected_ranges() {
        assert_eq!(solar_astm_g173().range_nm(), (300.0, 1000.0));
        assert_eq!(cie_1931()[1].range_nm(), (360.0, 830.0));
        assert_eq!(ozone_cross_section().range_nm(), (360.0, 830.0));
        assert_eq!(ozone_cross_section().binned_end_nm(), 840.0);
        // ȳ peaks at 1 near 555 nm.
        assert!((cie_1931()[1].at(555.0) - 1.0).abs() < 1e-3);
    }

    #[test]
    fn linear_integral_is_exact_for_data_segments() {
        let c = Curve {
            x_nm: vec![0.0, 1.0, 3.0],
            y: vec![0.0, 2.0, 2.0],
        };
        assert!((c.integral_linear(0.0, 3.0) - 5.0).abs() < 1e-12);
        assert!((c.integral_linear(0.5, 2.0) - (0.75 + 2.0)).abs() < 1e-12);
        assert_eq!(c.integral_linear(-5.0, -1.0), 0.0);
    }

    #[test]
    fn bins_of_a_regular_grid() {
        let w = Wavelengths::from_centers(vec![400.0, 410.0, 420.0]);
        assert_eq!(w.edges_nm, vec![395.0, 405.0, 415.0, 425.0]);
    }

    #[test]
    fn equal_energy_white_folds_to_equal_xyz() {
        // A flat spectrum over the CMF range: X, Y, Z integrals are equal
        // for CIE 1931 (illuminant E is the white point by construction).
        let centers: Vec<f64> = (0..=47).map(|i| 360.0 + 10.0 * i as f64).collect();
        let w = Wavelengths::from_centers(centers);
        let fold = ColourFold::new(&w);
        let xyz = fold.xyz(&vec![1.0; w.len()]);
        assert!((xyz[0] / xyz[1] - 1.0).abs() < 2e-3, "{xyz:?}");
        assert!((xyz[2] / xyz[1] - 1.0).abs() < 2e-3, "{xyz:?}");
        // ∫ȳ dλ = 106.857 nm for the 1 nm table.
        assert!((xyz[1] - 106.857).abs() < 0.05, "{xyz:?}");
    }

    #[test]
    fn solar_bin_average_is_bin_mean() {
        let w = Wavelengths::from_centers(vec![500.0, 510.0]);
        let avg = w.bin_average_linear(solar_astm_g173());
        let direct = solar_astm_g173().integral_linear(495.0, 505.0) / 10.0;
        assert!((avg[0] - direct).abs() < 1e-12);
        assert!(avg[0] > 1.8 && avg[0] < 2.1, "{avg:?}");
    }
}
