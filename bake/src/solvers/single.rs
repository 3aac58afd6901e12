//! Single scattering by direct numerical integration of the paper's eq. (1),
//! independent of any table:
//!
//! I_v(λ) = ∫ I_s(λ) Σ_k β_s,k(λ) ρ_k(s) F_k(θ) exp(−t(s, λ) − t(s', λ)) ds
//!
//! along the view ray from the viewer to the ground, the top of the
//! atmosphere or the end of a segment, with F_k the phase functions (sr⁻¹),
//! t(s, λ) the optical depth from the viewer to the sample and t(s', λ) the
//! optical depth from the sample to the top toward the sun (infinite in the
//! planet's shadow). For rays that end on the ground (and are not cut short
//! as segments) the direct sunlight reflected by the Lambertian ground,
//! attenuated on its way to the viewer, is added: it is the other
//! once-scattered path, and the Monte Carlo reference counts it as order 1.
//!
//! The integral is split at the ray's closest approach to the centre, at
//! profile kinks and where the ray crosses the shadow boundary, then refined
//! by adaptive 8-point Gauss–Legendre until each wavelength's estimate
//! changes by less than 1e-6 of its total (the requirement is 1e-4).

use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::geometry::{shadow_crossings, shell_span};
use crate::physics::ground::lambert_radiance;
use crate::physics::optics::{self, Columns, GL8_W, GL8_X};
use glam::DVec3;

/// Result of [`compute_single_scattering`]; per wavelength sample, spectral
/// radiance in W m⁻² sr⁻¹ nm⁻¹ (the unit of the sun's irradiance per sr).
#[derive(Debug, Clone, PartialEq)]
pub struct SingleScattering {
    /// Light scattered once by the atmosphere toward the viewer.
    pub inscatter: Vec<f64>,
    /// Direct sunlight reflected once by the ground toward the viewer (zero
    /// unless the ray ends on the ground).
    pub ground: Vec<f64>,
    /// Transmittance from the viewer to the end of the integrated span.
    pub transmittance: Vec<f64>,
    /// Estimated absolute quadrature error of `inscatter`.
    pub error_estimate: Vec<f64>,
    /// True when the ray ends on the ground.
    pub hits_ground: bool,
}

impl SingleScattering {
    /// Total once-scattered radiance: atmosphere plus ground.
    pub fn radiance(&self) -> Vec<f64> {
        self.inscatter
            .iter()
            .zip(&self.ground)
            .map(|(a, b)| a + b)
            .collect()
    }
}

struct Integrand<'a> {
    atm: &'a Atmosphere,
    origin: DVec3,
    dir: DVec3,
    to_sun: DVec3,
    /// σ_s,k(λ) · F_k(θ) · I_s(λ), per species and wavelength.
    weight: Vec<[f64; MAX_SPECIES]>,
}

impl Integrand<'_> {
    fn nw(&self) -> usize {
        self.weight.len()
    }

    /// Adds `scale · f(t)` to `acc` for every wavelength, with view-side
    /// columns `cv` at t.
    fn add(&self, t: f64, cv: &Columns, scale: f64, acc: &mut [f64]) {
        let p = self.origin + self.dir * t;
        let Some(cs) = optics::sun_columns(self.atm, p, self.to_sun) else {
            return;
        };
        let rho = optics::densities_at(self.atm, p);
        let k = self.atm.species.len();
        let mut total = [0.0; MAX_SPECIES];
        for j in 0..k {
            total[j] = cv[j] + cs[j];
        }
        for (w, a) in acc.iter_mut().enumerate() {
            let tau = optics::optical_depth(self.atm, &total, w);
            let src: f64 = (0..k).map(|j| self.weight[w][j] * rho[j]).sum();
            *a += scale * src * (-tau).exp();
        }
    }

    /// 8-point Gauss–Legendre estimate on [a, b] given the view-side columns
    /// at a; returns the estimate and the columns at b.
    fn gl(&self, a: f64, b: f64, cv_a: &Columns) -> (Vec<f64>, Columns) {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (a + b);
        let k = self.atm.species.len();
        let mut acc = vec![0.0; self.nw()];
        for i in 0..4 {
            for sgn in [-1.0, 1.0] {
                let t = mid + sgn * half * GL8_X[i];
                let inc = optics::columns_gl8(self.atm, self.origin, self.dir, a, t);
                let mut cv = *cv_a;
                for j in 0..k {
                    cv[j] += inc[j];
                }
                self.add(t, &cv, half * GL8_W[i], &mut acc);
            }
        }
        let inc = optics::columns_gl8(self.atm, self.origin, self.dir, a, b);
        let mut cv_b = *cv_a;
        for j in 0..k {
            cv_b[j] += inc[j];
        }
        (acc, cv_b)
    }

    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        a: f64,
        b: f64,
        cv_a: &Columns,
        whole: &[f64],
        tol_per_m: &[f64],
        depth: u32,
        out: &mut [f64],
        err: &mut [f64],
    ) {
        let m = 0.5 * (a + b);
        let (left, cv_m) = self.gl(a, m, cv_a);
        let (right, _) = self.gl(m, b, &cv_m);
        let mut ok = true;
        for w in 0..self.nw() {
            let e = (left[w] + right[w] - whole[w]).abs();
            if e > tol_per_m[w] * (b - a) {
                ok = false;
            }
        }
        if ok || depth >= 40 {
            for w in 0..self.nw() {
                out[w] += left[w] + right[w];
                err[w] += (left[w] + right[w] - whole[w]).abs();
            }
        } else {
            self.refine(a, m, cv_a, &left, tol_per_m, depth + 1, out, err);
            self.refine(m, b, &cv_m, &right, tol_per_m, depth + 1, out, err);
        }
    }
}

/// Relative convergence target of the adaptive quadrature.
pub const RELATIVE_TOLERANCE: f64 = 1e-6;

/// Single scattering (paper eq. 1) seen from `viewer` (planet-centred, m)
/// looking along unit `view`, sun in unit direction `to_sun`. With
/// `max_distance_m` the integral stops there (an aerial-perspective
/// segment): no ground term is added then, even if the ray reaches the
/// ground. Viewers in space are handled (the ray is followed into the
/// shell); viewers below the ground are placed on it.
pub fn compute_single_scattering(
    atm: &Atmosphere,
    viewer: DVec3,
    view: DVec3,
    to_sun: DVec3,
    max_distance_m: Option<f64>,
) -> SingleScattering {
    let nw = atm.wavelengths.len();
    let mut result = SingleScattering {
        inscatter: vec![0.0; nw],
        ground: vec![0.0; nw],
        transmittance: vec![1.0; nw],
        error_estimate: vec![0.0; nw],
        hits_ground: false,
    };
    let Some(span) = shell_span(viewer, view, atm.planet_radius_m, atm.top_radius_m) else {
        return result;
    };
    let origin = if viewer.length() < atm.planet_radius_m {
        let up = viewer.try_normalize().unwrap_or(DVec3::Z);
        up * atm.planet_radius_m
    } else {
        viewer
    };
    let (t0, mut t1, mut ground) = (span.t_start, span.t_end, span.hits_ground);
    if let Some(m) = max_distance_m {
        if m < t1 {
            t1 = m.max(t0);
            ground = false;
        } else {
            ground = false;
        }
    }
    if ground {
        result.hits_ground = true;
    }
    if t1 > t0 {
        integrate_span(atm, origin, view, to_sun, t0, t1, &mut result);
    }
    if ground {
        let p = origin + view * t1;
        let n = p.normalize();
        let p = n * atm.planet_radius_m;
        let cos_sun = n.dot(to_sun);
        if cos_sun > 0.0 {
            let t_sun = optics::sun_transmittance(atm, p, to_sun);
            for w in 0..nw {
                let irradiance = atm.sun_irradiance[w] * cos_sun * t_sun[w];
                result.ground[w] =
                    lambert_radiance(atm.ground_albedo[w], irradiance) * result.transmittance[w];
            }
        }
    }
    result
}

/// Integrates eq. (1) over [t0, t1] into `result` (in-scatter, error
/// estimate, transmittance).
fn integrate_span(
    atm: &Atmosphere,
    origin: DVec3,
    view: DVec3,
    to_sun: DVec3,
    t0: f64,
    t1: f64,
    result: &mut SingleScattering,
) {
    let nw = atm.wavelengths.len();
    let cos_theta = view.dot(to_sun);
    let weight = (0..nw)
        .map(|w| {
            let mut row = [0.0; MAX_SPECIES];
            for (j, s) in atm.species.iter().enumerate() {
                row[j] = s.scattering_per_m[w] * s.phase.eval(cos_theta) * atm.sun_irradiance[w];
            }
            row
        })
        .collect();
    let f = Integrand {
        atm,
        origin,
        dir: view,
        to_sun,
        weight,
    };

    let mut cuts = optics::smooth_pieces(atm, origin, view, t0, t1);
    cuts.extend(shadow_crossings(
        origin,
        view,
        to_sun,
        atm.planet_radius_m,
        t0,
        t1,
    ));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();

    // Coarse pass: four sub-intervals per piece, to set the tolerance.
    let mut coarse = vec![0.0; nw];
    let mut cv = [0.0; MAX_SPECIES];
    for piece in cuts.windows(2) {
        let h = (piece[1] - piece[0]) / 4.0;
        for i in 0..4 {
            let a = piece[0] + h * i as f64;
            let (est, cv_b) = f.gl(a, a + h, &cv);
            cv = cv_b;
            for w in 0..nw {
                coarse[w] += est[w];
            }
        }
    }
    let length = t1 - t0;
    let tol_per_m: Vec<f64> = coarse
        .iter()
        .map(|c| (RELATIVE_TOLERANCE * c.abs()).max(1e-300) / length)
        .collect();

    let mut cv = [0.0; MAX_SPECIES];
    for piece in cuts.windows(2) {
        let (whole, _) = f.gl(piece[0], piece[1], &cv);
        f.refine(
            piece[0],
            piece[1],
            &cv,
            &whole,
            &tol_per_m,
            0,
            &mut result.inscatter,
            &mut result.error_estimate,
        );
        let inc = optics::column_densities(atm, origin, view, piece[0], piece[1]);
        for j in 0..atm.species.len() {
            cv[j] += inc[j];
        }
    }
    for w in 0..nw {
        result.transmittance[w] = (-optics::optical_depth(atm, &cv, w)).exp();
    }
}
