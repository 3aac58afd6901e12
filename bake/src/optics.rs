//! Column densities and optical depth along rays in the shell.
//!
//! The wavelength-independent quantity is the *column density* of each
//! constituent, C_k = ∫ρ_k ds (m; density is dimensionless), as in the
//! paper's eq. (2): optical depth t(λ) = Σ_k β_k(λ) C_k with β_k the
//! constituent's extinction at density 1 (m⁻¹). One integral serves every
//! wavelength.
//!
//! Integrals use adaptive 8-point Gauss–Legendre on pieces split where the
//! integrand is not smooth: the ray's closest approach to the planet centre
//! and the altitudes where a profile has a kink.

use crate::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::geometry::{self, in_planet_shadow};
use glam::DVec3;

/// Column densities per constituent, m (unused entries 0).
pub type Columns = [f64; MAX_SPECIES];

/// Gauss–Legendre 8-point nodes on [−1, 1] (positive half) and weights.
pub(crate) const GL8_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
/// Weights matching [`GL8_X`].
pub(crate) const GL8_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// 8-point Gauss–Legendre estimate of ∫ f over [a, b] (exact for
/// polynomials of degree ≤ 15).
pub fn gauss_legendre_8(f: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
    let mut sum = 0.0;
    for i in 0..4 {
        sum += GL8_W[i] * (f(mid - half * GL8_X[i]) + f(mid + half * GL8_X[i]));
    }
    sum * half
}

/// Densities of every constituent at planet-centred position `p` (m).
#[inline]
pub fn densities_at(atm: &Atmosphere, p: DVec3) -> Columns {
    densities_at_radius(atm, p.length())
}

/// Densities of every constituent at distance `radius_m` (m) from the
/// planet's centre.
#[inline]
pub fn densities_at_radius(atm: &Atmosphere, radius_m: f64) -> Columns {
    let h = radius_m - atm.planet_radius_m;
    let mut out = [0.0; MAX_SPECIES];
    for (o, s) in out.iter_mut().zip(&atm.species) {
        *o = s.density.at(h);
    }
    out
}

/// Optical depth (dimensionless) of column densities at sample `w`.
#[inline]
pub fn optical_depth(atm: &Atmosphere, columns: &Columns, w: usize) -> f64 {
    atm.species
        .iter()
        .zip(columns)
        .map(|(s, c)| s.extinction_per_m(w) * c)
        .sum()
}

/// Non-adaptive 8-point Gauss–Legendre column densities on [a, b].
#[inline]
pub fn columns_gl8(atm: &Atmosphere, origin: DVec3, dir: DVec3, a: f64, b: f64) -> Columns {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut out = [0.0; MAX_SPECIES];
    let k = atm.species.len();
    for i in 0..4 {
        for sgn in [-1.0, 1.0] {
            let t = mid + sgn * half * GL8_X[i];
            let d = densities_at(atm, origin + dir * t);
            for j in 0..k {
                out[j] += GL8_W[i] * d[j];
            }
        }
    }
    for o in out.iter_mut().take(k) {
        *o *= half;
    }
    out
}

/// Relative tolerance of [`column_densities`] per piece.
const REL_TOL: f64 = 1e-9;
/// Absolute tolerance of [`column_densities`] per piece, m of column.
const ABS_TOL_M: f64 = 1e-7;

#[allow(clippy::too_many_arguments)]
fn adaptive(
    atm: &Atmosphere,
    origin: DVec3,
    dir: DVec3,
    a: f64,
    b: f64,
    whole: Columns,
    depth: u32,
    out: &mut Columns,
) {
    let m = 0.5 * (a + b);
    let left = columns_gl8(atm, origin, dir, a, m);
    let right = columns_gl8(atm, origin, dir, m, b);
    let k = atm.species.len();
    let mut ok = true;
    for j in 0..k {
        let two = left[j] + right[j];
        if (two - whole[j]).abs() > REL_TOL * two.abs() + ABS_TOL_M {
            ok = false;
        }
    }
    if ok || depth > 40 {
        for j in 0..k {
            out[j] += left[j] + right[j];
        }
    } else {
        adaptive(atm, origin, dir, a, m, left, depth + 1, out);
        adaptive(atm, origin, dir, m, b, right, depth + 1, out);
    }
}

/// Split points in (t0, t1) where density along the ray is not smooth.
pub fn smooth_pieces(atm: &Atmosphere, origin: DVec3, dir: DVec3, t0: f64, t1: f64) -> Vec<f64> {
    let mut cuts = vec![t0, t1];
    let closest = -origin.dot(dir);
    if closest > t0 && closest < t1 {
        cuts.push(closest);
    }
    for s in &atm.species {
        for h in s.density.kinks_m() {
            for t in geometry::sphere_crossings(origin, dir, atm.planet_radius_m + h, t0, t1)
                .into_iter()
                .flatten()
            {
                cuts.push(t);
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts
}

/// Column densities of every constituent along `origin + t·dir` for
/// t ∈ [t0, t1] (planet-centred metres, unit `dir`), converged to a relative
/// 1e-9 per piece.
pub fn column_densities(atm: &Atmosphere, origin: DVec3, dir: DVec3, t0: f64, t1: f64) -> Columns {
    let mut out = [0.0; MAX_SPECIES];
    if !(t1 > t0) {
        return out;
    }
    let cuts = smooth_pieces(atm, origin, dir, t0, t1);
    for w in cuts.windows(2) {
        let whole = columns_gl8(atm, origin, dir, w[0], w[1]);
        adaptive(atm, origin, dir, w[0], w[1], whole, 0, &mut out);
    }
    out
}

/// Column densities from `p` toward the sun (unit `to_sun`) to the top of
/// the atmosphere, or `None` when the planet hides the sun from `p`.
pub fn sun_columns(atm: &Atmosphere, p: DVec3, to_sun: DVec3) -> Option<Columns> {
    if in_planet_shadow(p, to_sun, atm.planet_radius_m) {
        return None;
    }
    let r = p.length().max(atm.planet_radius_m);
    if r >= atm.top_radius_m {
        return Some([0.0; MAX_SPECIES]);
    }
    let mu = p.dot(to_sun) / p.length().max(1.0);
    let t = geometry::distance_to_sphere_exit(r, mu, atm.top_radius_m);
    Some(column_densities(atm, p, to_sun, 0.0, t))
}

/// Transmittance toward the sun from `p` at every wavelength sample (0 in
/// the planet's shadow).
pub fn sun_transmittance(atm: &Atmosphere, p: DVec3, to_sun: DVec3) -> Vec<f64> {
    match sun_columns(atm, p, to_sun) {
        None => vec![0.0; atm.wavelengths.len()],
        Some(c) => (0..atm.wavelengths.len())
            .map(|w| (-optical_depth(atm, &c, w)).exp())
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_8_is_exact_to_degree_15() {
        for degree in 0..=15 {
            let got = gauss_legendre_8(|x| x.powi(degree), -1.0, 1.0);
            let want = if degree % 2 == 1 {
                0.0
            } else {
                2.0 / (degree as f64 + 1.0)
            };
            assert!(
                (got - want).abs() < 1e-14,
                "degree {degree}: {got} vs {want}"
            );
        }
    }
}
