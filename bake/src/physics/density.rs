//! Density profiles of a constituent: dimensionless density relative to the
//! profile's reference (1 at the ground for exponential profiles, 1 at the
//! peak of a tent), as a function of altitude above the ground in metres.
//!
//! Below the ground (altitude < 0, only reached through rounding or clamped
//! user input) every profile reads as at altitude 0.

/// A density profile ρ(h), dimensionless, h in metres above the ground.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
/// Serialised as the atmosphere file writes it: `{"kind": "kebab-name", fields…}`.
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum DensityProfile {
    /// ρ = exp(−h / H) (paper §4.1: ρ = ρ₀ exp(−h/H)).
    Exponential {
        /// Scale height H, m (> 0).
        scale_height_m: f64,
    },
    /// 0 below `bottom_m`, rising linearly to 1 at `peak_m`, falling linearly
    /// to 0 at `top_m`, 0 above (the usual ozone layer).
    Tent {
        /// Altitude where the density starts, m.
        bottom_m: f64,
        /// Altitude of density 1, m.
        peak_m: f64,
        /// Altitude where the density ends, m.
        top_m: f64,
    },
    /// ρ = 1 everywhere in the shell.
    Constant,
    /// Linear interpolation of `values` at `altitudes_m` (strictly
    /// increasing); the end values hold beyond the ends.
    PiecewiseLinear {
        /// Knot altitudes, m, strictly increasing.
        altitudes_m: Vec<f64>,
        /// Densities at the knots (≥ 0).
        values: Vec<f64>,
    },
}

impl DensityProfile {
    /// Density at altitude `altitude_m` (m above the ground).
    #[inline]
    pub fn at(&self, altitude_m: f64) -> f64 {
        let h = if altitude_m > 0.0 { altitude_m } else { 0.0 };
        match self {
            DensityProfile::Exponential { scale_height_m } => {
                crate::physics::fastmath::exp_neg(-h / scale_height_m)
            }
            DensityProfile::Tent {
                bottom_m,
                peak_m,
                top_m,
            } => {
                if h <= *bottom_m || h >= *top_m {
                    0.0
                } else if h <= *peak_m {
                    (h - bottom_m) / (peak_m - bottom_m)
                } else {
                    (top_m - h) / (top_m - peak_m)
                }
            }
            DensityProfile::Constant => 1.0,
            DensityProfile::PiecewiseLinear {
                altitudes_m,
                values,
            } => {
                let n = altitudes_m.len();
                if h <= altitudes_m[0] {
                    return values[0];
                }
                if h >= altitudes_m[n - 1] {
                    return values[n - 1];
                }
                let i = altitudes_m.partition_point(|&a| a <= h) - 1;
                let f = (h - altitudes_m[i]) / (altitudes_m[i + 1] - altitudes_m[i]);
                values[i] + f * (values[i + 1] - values[i])
            }
        }
    }

    /// The largest density over altitudes in [lo_m, hi_m] (exact, used as a
    /// majorant for free-flight sampling).
    pub fn max_in(&self, lo_m: f64, hi_m: f64) -> f64 {
        let lo = lo_m.max(0.0);
        let hi = hi_m.max(lo);
        match self {
            DensityProfile::Exponential { .. } => self.at(lo),
            DensityProfile::Tent { peak_m, .. } => {
                if lo <= *peak_m && *peak_m <= hi {
                    1.0
                } else {
                    self.at(lo).max(self.at(hi))
                }
            }
            DensityProfile::Constant => 1.0,
            DensityProfile::PiecewiseLinear {
                altitudes_m,
                values,
            } => {
                let mut m = self.at(lo).max(self.at(hi));
                for (a, v) in altitudes_m.iter().zip(values) {
                    if *a > lo && *a < hi {
                        m = m.max(*v);
                    }
                }
                m
            }
        }
    }

    /// Altitudes (m) where the profile has a kink: integrals split there.
    pub fn kinks_m(&self) -> Vec<f64> {
        match self {
            DensityProfile::Tent {
                bottom_m,
                peak_m,
                top_m,
            } => vec![*bottom_m, *peak_m, *top_m],
            DensityProfile::PiecewiseLinear { altitudes_m, .. } => altitudes_m.clone(),
            _ => Vec::new(),
        }
    }

    /// ∫ρ(h) dh over altitudes [lo_m, hi_m], m (the vertical column).
    pub fn vertical_column_m(&self, lo_m: f64, hi_m: f64) -> f64 {
        match self {
            DensityProfile::Exponential { scale_height_m } => {
                let h = *scale_height_m;
                h * ((-lo_m.max(0.0) / h).exp() - (-hi_m.max(0.0) / h).exp())
            }
            DensityProfile::Constant => hi_m - lo_m,
            _ => {
                // Piecewise linear between kinks and the ends: trapezoids are exact.
                let mut knots: Vec<f64> = self
                    .kinks_m()
                    .into_iter()
                    .filter(|&k| k > lo_m && k < hi_m)
                    .collect();
                knots.insert(0, lo_m);
                knots.push(hi_m);
                knots
                    .windows(2)
                    .map(|w| 0.5 * (self.at(w[0]) + self.at(w[1])) * (w[1] - w[0]))
                    .sum()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tent_shape() {
        let t = DensityProfile::Tent {
            bottom_m: 10e3,
            peak_m: 25e3,
            top_m: 40e3,
        };
        assert_eq!(t.at(5e3), 0.0);
        assert!((t.at(17.5e3) - 0.5).abs() < 1e-12);
        assert_eq!(t.at(25e3), 1.0);
        assert!((t.at(32.5e3) - 0.5).abs() < 1e-12);
        assert_eq!(t.at(45e3), 0.0);
        assert!((t.vertical_column_m(0.0, 100e3) - 15e3).abs() < 1e-9);
        assert_eq!(t.max_in(0.0, 5e3), 0.0);
        assert_eq!(t.max_in(20e3, 30e3), 1.0);
    }

    #[test]
    fn exponential_column_matches_closed_form() {
        let e = DensityProfile::Exponential {
            scale_height_m: 8000.0,
        };
        let want = 8000.0 * (1.0 - (-100e3f64 / 8000.0).exp());
        assert!((e.vertical_column_m(0.0, 100e3) - want).abs() < 1e-9);
        assert_eq!(e.max_in(1000.0, 5000.0), e.at(1000.0));
    }

    #[test]
    fn piecewise_linear_interpolates_and_clamps() {
        let p = DensityProfile::PiecewiseLinear {
            altitudes_m: vec![0.0, 1000.0, 3000.0],
            values: vec![1.0, 0.5, 0.0],
        };
        assert!((p.at(500.0) - 0.75).abs() < 1e-12);
        assert_eq!(p.at(5000.0), 0.0);
        assert!((p.vertical_column_m(0.0, 3000.0) - 1250.0).abs() < 1e-9);
        assert_eq!(p.max_in(500.0, 2000.0), 0.75);
    }
}
