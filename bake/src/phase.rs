//! Phase functions of the constituents: evaluation (shared formulas from
//! `skytables_formats::phase`, same sign convention: the argument is the
//! cosine of the scattering angle, +1 forward) and importance sampling for
//! the Monte Carlo reference.

use skytables_formats::phase as shared;

/// A constituent's phase function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Phase {
    /// Rayleigh, 3/(16π)(1 + μ²).
    Rayleigh,
    /// Henyey–Greenstein with asymmetry `g` in (−1, 1).
    HenyeyGreenstein {
        /// Asymmetry parameter (mean scattering cosine).
        g: f64,
    },
    /// Cornette–Shanks with parameter `g` in (−1, 1).
    CornetteShanks {
        /// Asymmetry-like parameter of the Cornette–Shanks form.
        g: f64,
    },
    /// Isotropic, 1/(4π).
    Isotropic,
    /// The constituent only absorbs (its scattering coefficient must be 0).
    None,
}

impl Phase {
    /// Phase function value, sr⁻¹, at scattering cosine `cos_theta`
    /// (clamped to [−1, 1]). `None` evaluates to 0.
    #[inline]
    pub fn eval(&self, cos_theta: f64) -> f64 {
        let mu = cos_theta.clamp(-1.0, 1.0);
        match *self {
            Phase::Rayleigh => shared::rayleigh(mu),
            Phase::HenyeyGreenstein { g } => shared::henyey_greenstein(g, mu),
            Phase::CornetteShanks { g } => shared::cornette_shanks(g, mu),
            Phase::Isotropic => shared::isotropic(),
            Phase::None => 0.0,
        }
    }

    /// Samples a scattering cosine with density `eval(μ)·2π` on [−1, 1],
    /// from uniform numbers in [0, 1). `u_reject` supplies further uniforms
    /// for rejection sampling (Cornette–Shanks).
    pub fn sample_cos(&self, u: f64, mut u_reject: impl FnMut() -> f64) -> f64 {
        match *self {
            Phase::Rayleigh => sample_rayleigh(u),
            Phase::HenyeyGreenstein { g } => sample_hg(g, u),
            Phase::CornetteShanks { g } => {
                // CS = HG · 3(1 + μ²) / (2(2 + g²)) ≤ HG · 3/(2+g²): sample HG,
                // accept with probability (1 + μ²)/2 (at least one half).
                let mut uu = u;
                loop {
                    let mu = sample_hg(g, uu);
                    if u_reject() * 2.0 < 1.0 + mu * mu {
                        return mu;
                    }
                    uu = u_reject();
                }
            }
            Phase::Isotropic | Phase::None => 1.0 - 2.0 * u,
        }
    }
}

/// Inverts the Rayleigh CDF (3μ + μ³ + 4)/8 = u in closed form (Cardano):
/// with z = 4u − 2 and A = ∛(z + √(z² + 1)), μ = A − 1/A.
fn sample_rayleigh(u: f64) -> f64 {
    let z = 4.0 * u - 2.0;
    let a = (z + (z * z + 1.0).sqrt()).cbrt();
    (a - 1.0 / a).clamp(-1.0, 1.0)
}

/// Inverts the Henyey–Greenstein CDF.
fn sample_hg(g: f64, u: f64) -> f64 {
    if g.abs() < 1e-4 {
        return 1.0 - 2.0 * u;
    }
    let s = (1.0 - g * g) / (1.0 + g - 2.0 * g * u);
    ((1.0 + g * g - s * s) / (2.0 * g)).clamp(-1.0, 1.0)
}

/// The forward peak of the phase functions cut off for the coarse angular
/// cells of the multiple-scattering field: the delta-M idea (Wiscombe 1977,
/// J. Atmos. Sci. 34, 1408; as DISORT uses it) in Potter's flat-top form
/// (Potter 1970, J. Atmos. Sci. 27, 943). Within `cut_angle` of the forward
/// direction the phase function is replaced by its value at the cut; the
/// cut-off part, a fraction f_k of each constituent's scattering, is
/// treated as not scattered at all (light scattered by less than a cell's
/// width keeps its direction). So the diffuse light travels with the
/// scaled extinction σ_t − f σ_s and scatters with the flat-topped phase
/// function, whose integral is 1 − f.
///
/// Why: the field's source toward ω weights the mean radiance of each cell
/// by the phase function integrated over the cell (eq. 6's F̄_l). A peak
/// narrower than a cell (aerosol, g = 0.8: half its light within 22° of
/// forward) picks the part of a neighbouring cell nearest to ω but
/// multiplies it by that cell's *mean*, so light moved from the bright
/// horizon to the zenith: `earth-hazy`'s zenith was 16 % too bright and
/// the low horizon 18 % too dark with 26 cells (issue 19). With the peak
/// cut, the phase function left is smooth over a cell and the cell means
/// are what it weighs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForwardPeak {
    /// Cosine of the cut angle (1: no cut).
    pub cos_cut: f64,
    /// The cut fraction f_k per constituent (0 where nothing is cut).
    pub fraction: [f64; crate::atmosphere::MAX_SPECIES],
}

impl ForwardPeak {
    /// No cut: every phase function whole.
    pub fn none() -> Self {
        ForwardPeak {
            cos_cut: 1.0,
            fraction: [0.0; crate::atmosphere::MAX_SPECIES],
        }
    }

    /// The cut at `cut_angle_rad` for the constituents' `phases` (0 or
    /// less: no cut).
    pub fn new(phases: &[Phase], cut_angle_rad: f64) -> Self {
        let mut peak = ForwardPeak::none();
        if !(cut_angle_rad > 0.0) {
            return peak;
        }
        peak.cos_cut = cut_angle_rad.min(std::f64::consts::PI).cos();
        for (f, p) in peak.fraction.iter_mut().zip(phases) {
            *f = p.peak_fraction(peak.cos_cut);
        }
        peak
    }

    /// Constituent `k`'s flat-topped phase function at scattering cosine
    /// `cos_theta`, sr⁻¹ (its integral over the sphere is 1 − f_k).
    #[inline]
    pub fn eval(&self, phase: &Phase, cos_theta: f64) -> f64 {
        phase.eval_truncated(cos_theta, self.cos_cut)
    }

    /// Whether anything is cut.
    pub fn is_cut(&self) -> bool {
        self.fraction.iter().any(|&f| f > 0.0)
    }
}

impl Phase {
    /// The phase function with its forward peak flattened: for a
    /// scattering cosine above `cos_cut`, min(p(μ), p(cos_cut)); below it,
    /// p(μ). sr⁻¹.
    #[inline]
    pub fn eval_truncated(&self, cos_theta: f64, cos_cut: f64) -> f64 {
        let p = self.eval(cos_theta);
        if cos_theta > cos_cut {
            p.min(self.eval(cos_cut))
        } else {
            p
        }
    }

    /// The fraction of scattering in the flattened peak,
    /// ∫ (p − p_truncated) dω over the cap within the cut (dimensionless,
    /// 0 for `cos_cut` ≥ 1), by 8-point Gauss–Legendre on 32 pieces of the
    /// scattering angle (the peak of g = 0.99 is resolved to 1e-9).
    pub fn peak_fraction(&self, cos_cut: f64) -> f64 {
        if !(cos_cut < 1.0) {
            return 0.0;
        }
        let theta_cut = cos_cut.clamp(-1.0, 1.0).acos();
        let pieces = 32;
        let f = |theta: f64| {
            let mu = theta.cos();
            (self.eval(mu) - self.eval_truncated(mu, cos_cut)) * 2.0 * std::f64::consts::PI * theta.sin()
        };
        // Pieces crowded toward the forward direction, where the peak is.
        (0..pieces)
            .map(|i| {
                let a = theta_cut * (i as f64 / pieces as f64).powi(2);
                let b = theta_cut * ((i + 1) as f64 / pieces as f64).powi(2);
                crate::optics::gauss_legendre_8(f, a, b)
            })
            .sum()
    }
}

#[cfg(test)]
mod peak_tests {
    use super::*;

    /// The flat-topped phase functions integrate to 1 − f over the sphere
    /// (the cut fraction is the part removed), for every kind, and a cut of
    /// an isotropic or a backward phase function removes nothing.
    #[test]
    fn truncated_phases_integrate_to_one_minus_the_cut() {
        let phases = [
            Phase::Rayleigh,
            Phase::HenyeyGreenstein { g: 0.8 },
            Phase::HenyeyGreenstein { g: 0.99 },
            Phase::HenyeyGreenstein { g: -0.5 },
            Phase::CornetteShanks { g: 0.8 },
            Phase::Isotropic,
        ];
        for cut_deg in [5.0f64, 20.0, 40.0] {
            let peak = ForwardPeak::new(&phases, cut_deg.to_radians());
            for (k, p) in phases.iter().enumerate() {
                let f = peak.fraction[k];
                assert!((0.0..1.0).contains(&f), "{p:?} {cut_deg}: {f}");
                // ∫ p_truncated dω over θ, crowded toward forward.
                let n = 400;
                let total: f64 = (0..n)
                    .map(|i| {
                        let a = std::f64::consts::PI * (i as f64 / n as f64).powi(2);
                        let b = std::f64::consts::PI * ((i + 1) as f64 / n as f64).powi(2);
                        crate::optics::gauss_legendre_8(
                            |t| peak.eval(p, t.cos()) * 2.0 * std::f64::consts::PI * t.sin(),
                            a,
                            b,
                        )
                    })
                    .sum();
                assert!((total - (1.0 - f)).abs() < 1e-7, "{p:?} {cut_deg}: {total} + {f}");
            }
            assert_eq!(peak.fraction[5], 0.0);
            assert_eq!(peak.fraction[3], 0.0);
        }
        // The aerosol's g = 0.8 peak: over half of its light within 20°.
        let cs = ForwardPeak::new(&[Phase::CornetteShanks { g: 0.8 }], 20f64.to_radians());
        assert!(cs.fraction[0] > 0.4, "{}", cs.fraction[0]);
        assert!(!ForwardPeak::none().is_cut());
    }
}
