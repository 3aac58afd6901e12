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

use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::geometry::{self, in_planet_shadow};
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

/// The weights of one step of the exponential integrator (the "short
/// characteristics" of radiative transfer): over a step of optical depth
/// `a` ≥ 0 (dimensionless) whose source function S = J/σ_t (emission over
/// extinction, radiance units) runs linearly in optical depth from S₀ to
/// S₁, ∫₀^a S(τ) e^{−τ} dτ = S₀·A + S₁·B. Returns (A, B), both
/// dimensionless.
///
/// This is the paper's eq. (8), ΔG_k + G_{k−1}·e^{−τ_k}, with ΔG_k
/// integrated in closed form instead of by a quadrature in metres. A + B =
/// 1 − e^{−a} ≤ 1, so a constant S never gains energy however thick the
/// step; as a → 0 both tend to a/2 (the trapezoid). The trapezoid in
/// metres over a step of optical depth 2 overestimates the step's light
/// by 31 % (it treats the convex e^{−τ} as linear): in haze, where a
/// horizontal line's first steps are that thick, every scattering order
/// gained energy (issue 19).
#[inline]
pub fn exponential_step_weights(a: f64) -> (f64, f64) {
    if !(a > 1e-3) {
        // Series (cancellation-free; the next terms are below 1e-14 of
        // the sum): B = a/2 − a²/3 + a³/8 − a⁴/30,
        // A = a/2 − a²/6 + a³/24 − a⁴/120.
        let a = a.max(0.0);
        let b = a * (0.5 - a * (1.0 / 3.0 - a * (0.125 - a * (1.0 / 30.0))));
        let a_w = a * (0.5 - a * (1.0 / 6.0 - a * (1.0 / 24.0 - a * (1.0 / 120.0))));
        return (a_w, b);
    }
    let e = (-a).exp();
    let b = (1.0 - (1.0 + a) * e) / a;
    (1.0 - e - b, b)
}

/// The step weights of [`exponential_step_weights`] divided by the step's
/// optical depth, (A/a, B/a), computed without cancellation as a → 0
/// (where both tend to ½). Times the step's length h (m) they weigh an
/// emission J (per metre) that runs linearly in *distance* over the step:
/// ∫₀^h J(t) e^{−σt} dt = h (J₀ A/a + J₁ B/a) with σ = a/h.
#[inline]
pub fn exponential_step_weights_per_depth(a: f64) -> (f64, f64) {
    if !(a > 1e-3) {
        let a = a.max(0.0);
        // A/a = 1/2 − a/6 + a²/24 − a³/120, B/a = 1/2 − a/3 + a²/8 − a³/30.
        return (
            0.5 - a * (1.0 / 6.0 - a * (1.0 / 24.0 - a * (1.0 / 120.0))),
            0.5 - a * (1.0 / 3.0 - a * (0.125 - a * (1.0 / 30.0))),
        );
    }
    let (wa, wb) = exponential_step_weights(a);
    (wa / a, wb / a)
}

/// Node weights W_n (m) of an emission J (per metre) along a ray sampled at
/// distances `t[n]` (m) from its start, per wavelength, with `depth[n·nw +
/// w]` the optical depth from the start: Σ_n J_n W_n is ∫ J T ds, exact when
/// J runs linearly in distance and the extinction is constant over each
/// step. As the steps thin this is the trapezoid in metres; over a thick
/// step of constant J it gives J (1 − e^{−a})/σ, never more light than the
/// step can hold. Used for single scattering, whose source jumps at the
/// planet's shadow (in twilight the source function of the other form,
/// linear in optical depth across a step half in the shadow, put light in
/// the dense shadowed half: the twilight field came out 20 % too bright).
pub fn emission_weights(t: &[f64], depth: &[f64], nw: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|o| *o = 0.0);
    if nw == 0 {
        return;
    }
    let nodes = depth.len() / nw;
    for n in 0..nodes.saturating_sub(1) {
        let h = t[n + 1] - t[n];
        if !(h > 0.0) {
            continue;
        }
        for w in 0..nw {
            let (t0, t1) = (depth[n * nw + w], depth[(n + 1) * nw + w]);
            let start = (-t0).exp();
            if start == 0.0 {
                continue;
            }
            let (wa, wb) = exponential_step_weights_per_depth((t1 - t0).max(0.0));
            out[n * nw + w] += start * h * wa;
            out[(n + 1) * nw + w] += start * h * wb;
        }
    }
}

/// Node weights W_n (dimensionless) of the source function along a ray
/// sampled at `nodes` points, per wavelength: with `depth[n·nw + w]` the
/// optical depth from the ray's start to node n at wavelength w (non-
/// decreasing in n), Σ_n S_n W_n is ∫ S(τ) e^{−τ} dτ from the start to the
/// last node, exact when S is linear in τ between nodes
/// ([`exponential_step_weights`]). W_n = T_n A(a_n) + T_{n−1} B(a_{n−1}),
/// T_n = e^{−τ_n}, a_n = τ_{n+1} − τ_n. The weights sum to 1 − T_last.
/// Writes `out[n·nw + w]`.
pub fn source_function_weights(depth: &[f64], nw: usize, out: &mut [f64]) {
    out.iter_mut().for_each(|o| *o = 0.0);
    if nw == 0 {
        return;
    }
    let nodes = depth.len() / nw;
    for n in 0..nodes.saturating_sub(1) {
        for w in 0..nw {
            let (t0, t1) = (depth[n * nw + w], depth[(n + 1) * nw + w]);
            let a = (t1 - t0).max(0.0);
            let start = (-t0).exp();
            if start == 0.0 {
                continue;
            }
            let (wa, wb) = exponential_step_weights(a);
            out[n * nw + w] += start * wa;
            out[(n + 1) * nw + w] += start * wb;
        }
    }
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

    /// The step weights integrate S linear in τ against e^{−τ} exactly
    /// (checked against a fine quadrature), the series and the closed form
    /// meet at the switch, and a constant S never gains energy.
    #[test]
    fn exponential_step_weights_are_exact_for_linear_sources() {
        for a in [
            0.0, 1e-6, 5e-4, 1e-3, 1.0001e-3, 0.01, 0.3, 1.0, 2.0, 7.5, 40.0,
        ] {
            let (wa, wb) = exponential_step_weights(a);
            assert!(wa >= 0.0 && wb >= 0.0, "{a}");
            let sum = wa + wb;
            let want = -(-a).exp_m1();
            assert!(
                (sum - want).abs() <= 1e-12 * want.max(1e-300) + 1e-15,
                "{a}: {sum} vs {want}"
            );
            // S = 2 + 3 τ/a over the step, by 8-point Gauss–Legendre on 64 pieces.
            if a > 0.0 {
                let f = |t: f64| (2.0 + 3.0 * t / a) * (-t).exp();
                let n = 64;
                let exact: f64 = (0..n)
                    .map(|i| {
                        gauss_legendre_8(f, a * i as f64 / n as f64, a * (i + 1) as f64 / n as f64)
                    })
                    .sum();
                let got = 2.0 * wa + 5.0 * wb;
                assert!((got / exact - 1.0).abs() < 1e-9, "{a}: {got} vs {exact}");
            }
        }
        // At the switch the series agrees with the closed form to the
        // closed form's own cancellation (≈ 1e-16 / a).
        let a = 1e-3f64;
        let e = (-a).exp();
        let b = (1.0 - (1.0 + a) * e) / a;
        let (sa, sb) = exponential_step_weights(a);
        assert!((sb - b).abs() < 1e-12 && (sa - (1.0 - e - b)).abs() < 1e-12);
    }

    /// The emission weights are the trapezoid on thin steps and hold a
    /// constant emission in a thick uniform medium to J (1 − T)/σ.
    #[test]
    fn emission_weights_saturate_in_thick_media() {
        let t = [0.0, 10.0, 30.0, 1000.0];
        // σ = 1e-6 per m (thin) and 0.1 per m (thick) at two wavelengths.
        let depth: Vec<f64> = t.iter().flat_map(|&x| [1e-6 * x, 0.1 * x]).collect();
        let mut out = [0.0; 8];
        emission_weights(&t, &depth, 2, &mut out);
        // Thin: ∫₀¹⁰⁰⁰ e^{−σt} dt = (1 − e^{−10⁻³})/10⁻⁶ m, and the first
        // step's node weighs half its 10 m (the trapezoid).
        let thin: f64 = (0..4).map(|n| out[n * 2]).sum();
        let want = -(-1e-3f64).exp_m1() / 1e-6;
        assert!((thin - want).abs() < 1e-6 * want, "{thin} vs {want}");
        assert!((out[0] - 5.0).abs() < 1e-4);
        let thick: f64 = (0..4).map(|n| out[n * 2 + 1]).sum();
        assert!((thick - 10.0).abs() < 1e-9, "{thick}");
        let (a, b) = exponential_step_weights_per_depth(1e-3);
        let (c, d) = exponential_step_weights_per_depth(1.000_001e-3);
        assert!((a - c).abs() < 1e-9 && (b - d).abs() < 1e-9);
    }

    /// Node weights over any sampling sum to 1 − T_last, per wavelength.
    #[test]
    fn source_function_weights_sum_to_the_absorbed_fraction() {
        let depth = [0.0, 0.0, 0.5, 0.01, 2.5, 0.02, 2.5, 0.2, 30.0, 0.21];
        let mut out = [0.0; 10];
        source_function_weights(&depth, 2, &mut out);
        for w in 0..2 {
            let sum: f64 = (0..5).map(|n| out[n * 2 + w]).sum();
            let want = 1.0 - (-depth[8 + w]).exp();
            assert!((sum - want).abs() < 1e-12, "{w}: {sum} vs {want}");
        }
    }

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
