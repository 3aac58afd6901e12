//! The Monte Carlo reference: full multiple scattering by path tracing in
//! the spherical shell, independent of any table.
//!
//! Paths start at the viewer and go backward against the light:
//! - the **first flight** of a path that would otherwise escape (or end at a
//!   segment's target) is *forced* to collide: delta tracking is repeated
//!   until it collides inside the span, which samples the conditional
//!   distribution exactly, and the weight is multiplied by the collision
//!   probability 1 − T from the converged column densities. Escaping paths
//!   carry nothing, so this removes their zero samples (at 680 nm, 93 % of
//!   a 45° view's paths) without bias; rays whose collision probability is
//!   below 2 % (thin air: a viewer at 40 km looking up) collide instead in
//!   the medium scaled to collide with probability ½, weighted by the ratio
//!   of the true to the sampled collision density (see `trace`);
//! - free flights by **delta tracking** (Woodcock) against piecewise-constant
//!   majorants: the ray is cut into pieces of at most [`MAJORANT_PIECE_M`],
//!   each bounded by the exact maximum extinction over its altitude range,
//!   so collisions are sampled exactly (unbiased) in any density profile;
//! - at each real collision the path weight is multiplied by the
//!   single-scattering albedo σ_s/σ_t (absorption as a weight), a
//!   constituent is chosen with probability σ_s,k/σ_s and its phase function
//!   is importance-sampled exactly, so the weight needs no phase factor;
//! - **next-event estimation** toward the sun at every scattering vertex and
//!   every ground hit, with the sun's transmittance exp(−Σ_k β_k C_k) from
//!   column densities converged to 1e-9 relative (deterministic, so the
//!   estimator adds no variance from it) and zero in the planet's shadow;
//! - **next-event estimation through the planet's shadow** (twilight): on
//!   a flight that crosses the shadow cylinder or lies in it, the sunlight
//!   the next collision would see is estimated by collisions forced into
//!   each sunlit piece of the flight (weight: the transmittance to the
//!   piece times its collision probability), and the walk's own collision
//!   on that flight adds no sunlight. The expectation is the same, but a
//!   walk whose collisions fall in the shadow (nearly all of them with the
//!   sun 6° or more below the horizon) still samples the lit high air
//!   along every flight: at −12° the zenith's standard error falls from
//!   about 75 % to a few per cent at the same paths. Flights wholly in
//!   sunlight take the walk's collision as before;
//! - the ground is Lambertian: cosine-weighted reflection, weight × albedo;
//! - **Russian roulette** from the third interaction on, survival
//!   probability min(weight, 0.95), weight divided by it (unbiased).
//!
//! An *order* is the number of interactions (atmospheric scatterings and
//! ground reflections) on the light's way from the sun to the viewer; order
//! 1 is what [`crate::solvers::single`] integrates.
//!
//! Each wavelength is traced independently; paths are grouped in chunks of
//! [`CHUNK`] with a random stream keyed by (seed, wavelength, chunk), and
//! chunk sums are added in a fixed order, so a result depends only on the
//! seed and the sample count, never on the number of threads.

use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::geometry::{self, direction_about, shell_span};
use crate::physics::ground::lambert_radiance;
use crate::physics::optics;
use crate::physics::phase::Phase;
use crate::solvers::rng::Rng;
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Paths per independent random stream.
pub const CHUNK: u64 = 2048;
/// Longest piece of a ray with one majorant, m.
pub const MAJORANT_PIECE_M: f64 = 20_000.0;
/// Below this collision probability a primary ray's forced collision is
/// sampled in a scaled medium instead of by rejection (which would take
/// more than 1/p tries).
pub const FORCED_COLLISION_MIN_PROBABILITY: f64 = 0.02;
/// Cap on forced-collision tries; failing all of them has probability
/// below (1 − 0.02)^10000 ≈ 1e-88.
pub const FORCED_COLLISION_MAX_TRIES: u32 = 10_000;
/// Share of the scattering directions drawn, in the planet's shadow, from
/// the lobe toward the sunlit air instead of from the phase functions.
pub const LIT_LOBE_SHARE: f64 = 0.5;
/// Asymmetry of that lobe: a Henyey–Greenstein lobe about the local
/// horizontal toward the sun's azimuth (twilight's light arrives from the
/// sunlit high air low over the horizon on the sun's side).
pub const LIT_LOBE_G: f64 = 0.85;
/// Share of the collisions drawn uniformly in distance, in twilight, on
/// flights that meet the planet's shadow (see `Tracer::spread_collision`).
pub const SPREAD_SHARE: f64 = 0.5;
/// Orders reported separately: 1, 2, 3 and "4 or more".
pub const ORDER_BINS: usize = 4;

/// Settings of a Monte Carlo estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct McSettings {
    /// Paths per wavelength sample.
    pub paths_per_wavelength: u64,
    /// Seed of the random streams.
    pub seed: u64,
    /// Next-event estimation through the planet's shadow (see the module
    /// doc): on a flight that crosses the shadow, the next order's sunlight
    /// is estimated by a collision forced into each sunlit piece of the
    /// flight instead of at the walk's own collision. On by default; off
    /// only to test that both estimators agree.
    pub shadow_next_event: bool,
}

impl Default for McSettings {
    fn default() -> Self {
        McSettings {
            paths_per_wavelength: 1 << 16,
            seed: 1,
            shadow_next_event: true,
        }
    }
}

/// A Monte Carlo estimate per wavelength sample, with standard errors of the
/// mean. Radiance unit: W m⁻² sr⁻¹ nm⁻¹ (the sun's irradiance unit per sr).
#[derive(Debug, Clone, PartialEq)]
pub struct McEstimate {
    /// Total (all orders).
    pub mean: Vec<f64>,
    /// Standard error of `mean`.
    pub std_error: Vec<f64>,
    /// Orders 1, 2, 3 and 4+.
    pub orders: [Vec<f64>; ORDER_BINS],
    /// Standard errors of `orders`.
    pub orders_std_error: [Vec<f64>; ORDER_BINS],
    /// Paths traced, all wavelengths.
    pub paths: u64,
    /// Interaction vertices (collisions and ground hits), all wavelengths.
    pub vertices: u64,
    /// Tentative (null and real) collisions tested during delta tracking.
    pub tracking_steps: u64,
    /// Wall time, s.
    pub seconds: f64,
}

#[derive(Debug, Clone, Copy, Default)]
struct Tally {
    n: u64,
    sum: [f64; ORDER_BINS + 1],
    sum_sq: [f64; ORDER_BINS + 1],
    vertices: u64,
    steps: u64,
}

impl Tally {
    fn add(&mut self, o: &Tally) {
        self.n += o.n;
        for i in 0..=ORDER_BINS {
            self.sum[i] += o.sum[i];
            self.sum_sq[i] += o.sum_sq[i];
        }
        self.vertices += o.vertices;
        self.steps += o.steps;
    }
    fn mean_and_error(&self, i: usize) -> (f64, f64) {
        let n = self.n as f64;
        let mean = self.sum[i] / n;
        if self.n < 2 {
            return (mean, f64::INFINITY);
        }
        let var = ((self.sum_sq[i] - self.sum[i] * mean) / (n - 1.0)).max(0.0);
        (mean, (var / n).sqrt())
    }
}

/// Where a path starts: position (planet-centred, m), unit direction
/// (pointing away from the viewer), and a weight multiplying its
/// contributions.
pub trait PathStart: Sync {
    /// Draws a start.
    fn start(&self, rng: &mut Rng) -> (DVec3, DVec3, f64);
}

/// A fixed viewer and view direction (radiance in one direction).
pub struct FixedRay {
    /// Viewer position, planet-centred, m.
    pub origin: DVec3,
    /// Unit view direction.
    pub dir: DVec3,
}

impl PathStart for FixedRay {
    fn start(&self, _rng: &mut Rng) -> (DVec3, DVec3, f64) {
        (self.origin, self.dir, 1.0)
    }
}

struct Tracer<'a> {
    atm: &'a Atmosphere,
    to_sun: DVec3,
    scattering: [f64; MAX_SPECIES],
    extinction: [f64; MAX_SPECIES],
    phases: [Phase; MAX_SPECIES],
    k: usize,
    sun: f64,
    albedo: f64,
    shadow_next_event: bool,
}

/// The scale of the medium a forced collision on a span of optical depth
/// `tau` (> 0) is drawn in: 1 (the medium as it is) when the span collides
/// with probability at least [`FORCED_COLLISION_MIN_PROBABILITY`], else
/// ln 2 / τ, so that it collides with probability ½.
fn forced_medium_scale(tau: f64) -> f64 {
    if -(-tau).exp_m1() >= FORCED_COLLISION_MIN_PROBABILITY {
        1.0
    } else {
        std::f64::consts::LN_2 / tau
    }
}

impl<'a> Tracer<'a> {
    fn new(atm: &'a Atmosphere, w: usize, to_sun: DVec3, shadow_next_event: bool) -> Self {
        let mut t = Tracer {
            atm,
            to_sun,
            scattering: [0.0; MAX_SPECIES],
            extinction: [0.0; MAX_SPECIES],
            phases: [Phase::None; MAX_SPECIES],
            k: atm.species.len(),
            sun: atm.sun_irradiance[w],
            albedo: atm.ground_albedo[w],
            shadow_next_event,
        };
        for (j, s) in atm.species.iter().enumerate() {
            t.scattering[j] = s.scattering_per_m[w];
            t.extinction[j] = s.extinction_per_m(w);
            t.phases[j] = s.phase;
        }
        t
    }

    #[inline]
    fn sigma_t(&self, p: DVec3) -> f64 {
        let h = p.length() - self.atm.planet_radius_m;
        let mut s = 0.0;
        for j in 0..self.k {
            s += self.extinction[j] * self.atm.species[j].density.at(h);
        }
        s
    }

    /// Exact upper bound of the extinction on [a, b] along the ray.
    fn majorant(&self, o: DVec3, d: DVec3, a: f64, b: f64) -> f64 {
        let r_at = |t: f64| (o + d * t).length();
        let (ra, rb) = (r_at(a), r_at(b));
        let closest = -o.dot(d);
        let r_min = if closest > a && closest < b {
            (o.length_squared() - closest * closest).max(0.0).sqrt()
        } else {
            ra.min(rb)
        };
        let (lo, hi) = (
            r_min - self.atm.planet_radius_m,
            ra.max(rb) - self.atm.planet_radius_m,
        );
        let mut m = 0.0;
        for j in 0..self.k {
            m += self.extinction[j] * self.atm.species[j].density.max_in(lo, hi);
        }
        m * (1.0 + 1e-12)
    }

    /// Delta tracking on (t0, t1): the distance of the first real collision.
    #[allow(clippy::too_many_arguments)]
    fn free_flight(
        &self,
        o: DVec3,
        d: DVec3,
        t0: f64,
        t1: f64,
        scale: f64,
        rng: &mut Rng,
        steps: &mut u64,
    ) -> Option<f64> {
        let mut a = t0;
        while a < t1 {
            let b = (a + MAJORANT_PIECE_M).min(t1);
            let maj = self.majorant(o, d, a, b) * scale;
            if maj > 0.0 {
                let mut t = a;
                loop {
                    t -= (1.0 - rng.uniform()).ln() / maj;
                    if t >= b {
                        break;
                    }
                    *steps += 1;
                    if rng.uniform() * maj < self.sigma_t(o + d * t) * scale {
                        return Some(t);
                    }
                }
            }
            a = b;
        }
        None
    }

    #[inline]
    fn sun_transmittance(&self, p: DVec3) -> f64 {
        match optics::sun_columns(self.atm, p, self.to_sun) {
            None => 0.0,
            Some(c) => {
                let tau: f64 = (0..self.k).map(|j| self.extinction[j] * c[j]).sum();
                (-tau).exp()
            }
        }
    }

    /// The first flight's collision, forced (escaping gives nothing): the
    /// collision sampled on [t0, t_end] conditioned on happening, and the
    /// path weight `beta` multiplied by its probability 1 − T; for thin rays
    /// (collision probability under
    /// [`FORCED_COLLISION_MIN_PROBABILITY`]) in a medium scaled to collide
    /// with probability 1/2, weighted by the true over the sampled
    /// collision density. `None` if no collision was drawn.
    fn forced_collision(
        &self,
        o: DVec3,
        d: DVec3,
        (t0, t_end): (f64, f64),
        beta: &mut f64,
        rng: &mut Rng,
        tally: &mut Tally,
    ) -> Option<f64> {
        let tau = self.optical_depth(o, d, t0, t_end);
        if !(tau > 0.0) {
            return None;
        }
        // Thin rays (a viewer high up looking up) collide in a medium
        // scaled by k so that it collides with probability 1/2,
        // conditioned on colliding, and are weighted by the ratio of the
        // true collision density σ(t) e^{−τ(t)} to the sampled one
        // kσ(t) e^{−kτ(t)} / (1 − e^{−kτ}): unbiased, and the weight stays
        // within a factor 2 of its mean. Others collide as they are,
        // weighted by their collision probability.
        let k = forced_medium_scale(tau);
        let hit = self.collide_within(o, d, (t0, t_end), k, rng, tally);
        if k == 1.0 {
            *beta *= -(-tau).exp_m1();
        } else if let Some(t) = hit {
            let tau_t = self.optical_depth(o, d, t0, t);
            *beta *= (-tau_t * (1.0 - k)).exp() * 0.5 / k;
        }
        hit
    }

    /// Delta tracking on (t0, t_end) in the medium scaled by `scale`,
    /// repeated until it collides (which samples the collision conditioned
    /// on happening there exactly), at most [`FORCED_COLLISION_MAX_TRIES`]
    /// times.
    fn collide_within(
        &self,
        o: DVec3,
        d: DVec3,
        (t0, t_end): (f64, f64),
        scale: f64,
        rng: &mut Rng,
        tally: &mut Tally,
    ) -> Option<f64> {
        for _ in 0..FORCED_COLLISION_MAX_TRIES {
            let hit = self.free_flight(o, d, t0, t_end, scale, rng, &mut tally.steps);
            if hit.is_some() {
                return hit;
            }
        }
        None
    }

    /// Optical depth of `o + t·d` for t ∈ [t0, t1] (converged columns).
    fn optical_depth(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> f64 {
        let c = optics::column_densities(self.atm, o, d, t0, t1);
        (0..self.k).map(|j| self.extinction[j] * c[j]).sum()
    }

    /// A collision forced into [t0, t_end] of `o + t·d` (optical depth
    /// `tau`), drawn from the defensive mixture of the forced collision's
    /// own density (share 1 − [`SPREAD_SHARE`]) and a uniform density in
    /// distance (share [`SPREAD_SHARE`]); `beta` is multiplied by
    /// σ_t(t)·e^{−τ(t0,t)} over the mixture's density, so the expectation
    /// is that of [`Self::forced_collision`], but collisions also reach
    /// the thin high air, where twilight's light is scattered, in
    /// proportion to its length rather than its density. The weight is at
    /// most 1/(1 − [`SPREAD_SHARE`]) times the forced collision's.
    #[allow(clippy::too_many_arguments)]
    fn spread_collision(
        &self,
        o: DVec3,
        d: DVec3,
        (t0, t_end): (f64, f64),
        tau: f64,
        beta: &mut f64,
        rng: &mut Rng,
        tally: &mut Tally,
    ) -> Option<f64> {
        if !(tau > 0.0) || !(t_end > t0) {
            return None;
        }
        let k = forced_medium_scale(tau);
        let t = if rng.uniform() < SPREAD_SHARE {
            t0 + (t_end - t0) * rng.uniform()
        } else {
            self.collide_within(o, d, (t0, t_end), k, rng, tally)?
        };
        let tau_t = self.optical_depth(o, d, t0, t);
        let sigma = self.sigma_t(o + d * t);
        let natural = sigma * (-tau_t).exp();
        let forced = k * sigma * (-k * tau_t).exp() / -(-k * tau).exp_m1();
        let mixture = (1.0 - SPREAD_SHARE) * forced + SPREAD_SHARE / (t_end - t0);
        *beta *= natural / mixture;
        Some(t)
    }

    /// A scattering event at `p` for a path arriving along `d`: the path
    /// weight times the single-scattering albedo, the sun's light
    /// scattered toward the viewer added to this order's tally (next-event
    /// estimation: the constituents' phase functions at the sun, times the
    /// sun's transmittance to `p`), then a constituent drawn by its
    /// scattering share and a new direction from its phase function.
    /// `None` where nothing scatters. Without `sun_light` the sunlight is
    /// not added (it was estimated along the flight: [`Self::lit_pieces`]).
    #[allow(clippy::too_many_arguments)]
    fn scatter(
        &self,
        p: DVec3,
        d: DVec3,
        sun_light: bool,
        beta: &mut f64,
        order: &mut usize,
        rng: &mut Rng,
        out: &mut [f64; ORDER_BINS],
        tally: &mut Tally,
    ) -> Option<(DVec3, DVec3)> {
        *order += 1;
        tally.vertices += 1;
        let (sigma_s, ss, st) = self.coefficients_at(p);
        if !(ss > 0.0) {
            return None;
        }
        *beta *= ss / st;
        if sun_light {
            let phase = self.phase_mix(&sigma_s, ss, d.dot(self.to_sun));
            let t_sun = self.sun_transmittance(p);
            out[(*order).min(ORDER_BINS) - 1] += *beta * phase * t_sun * self.sun;
        }
        // In the planet's shadow, half the directions from a lobe toward
        // the lit air (see `LIT_LOBE_G`), weighted by the one-sample
        // mixture's density.
        let lobe = if self.shadow_next_event {
            self.toward_lit_air(p)
        } else {
            None
        };
        if let Some(axis) = lobe
            && rng.uniform() < LIT_LOBE_SHARE
        {
            let lobe_phase = Phase::HenyeyGreenstein { g: LIT_LOBE_G };
            let mu = lobe_phase.sample_cos(rng.uniform(), || rng.uniform());
            let next = direction_about(axis, mu, std::f64::consts::TAU * rng.uniform());
            *beta *= self.lobe_weight(&sigma_s, ss, d, next, axis);
            return Some((p, next));
        }
        // Choose the scatterer, then sample its phase function.
        let mut u = rng.uniform() * ss;
        let mut pick = self.k - 1;
        for (j, s) in sigma_s.iter().enumerate().take(self.k) {
            if u < *s {
                pick = j;
                break;
            }
            u -= s;
        }
        let u1 = rng.uniform();
        let mu = self.phases[pick].sample_cos(u1, || rng.uniform());
        let phi = std::f64::consts::TAU * rng.uniform();
        let next = direction_about(d, mu, phi);
        if let Some(axis) = lobe {
            *beta *= self.lobe_weight(&sigma_s, ss, d, next, axis);
        }
        Some((p, next))
    }

    /// The direction toward the sunlit air from `p` when `p` lies in the
    /// planet's shadow: the local horizontal toward the sun's azimuth
    /// (unit, planet-centred frame), or `None` (sunlit, or the sun at the
    /// nadir).
    fn toward_lit_air(&self, p: DVec3) -> Option<DVec3> {
        if !geometry::in_planet_shadow(p, self.to_sun, self.atm.planet_radius_m) {
            return None;
        }
        let up = p.try_normalize()?;
        (self.to_sun - up * up.dot(self.to_sun)).try_normalize()
    }

    /// The weight of a direction `next` drawn from the one-sample mixture
    /// of the phase functions (share 1 − [`LIT_LOBE_SHARE`]) and the lobe
    /// about `axis` (share [`LIT_LOBE_SHARE`]) for a path arriving along
    /// `d`: the phase mix over the mixture's density (dimensionless).
    fn lobe_weight(
        &self,
        sigma_s: &[f64; MAX_SPECIES],
        ss: f64,
        d: DVec3,
        next: DVec3,
        axis: DVec3,
    ) -> f64 {
        let phase = self.phase_mix(sigma_s, ss, d.dot(next));
        let lobe = Phase::HenyeyGreenstein { g: LIT_LOBE_G }.eval(axis.dot(next));
        phase / ((1.0 - LIT_LOBE_SHARE) * phase + LIT_LOBE_SHARE * lobe)
    }

    /// The constituents' phase functions at scattering cosine `cos`,
    /// weighted by their scattering coefficients `sigma_s` (sum `ss`),
    /// sr⁻¹.
    fn phase_mix(&self, sigma_s: &[f64; MAX_SPECIES], ss: f64, cos: f64) -> f64 {
        let mut phase = 0.0;
        for j in 0..self.k {
            phase += sigma_s[j] * self.phases[j].eval(cos);
        }
        phase / ss
    }

    /// The scattering coefficient of each constituent at `p` (m⁻¹), their
    /// sum σ_s and the total extinction σ_t (m⁻¹).
    fn coefficients_at(&self, p: DVec3) -> ([f64; MAX_SPECIES], f64, f64) {
        let h = p.length() - self.atm.planet_radius_m;
        let mut sigma_s = [0.0; MAX_SPECIES];
        let (mut ss, mut st) = (0.0, 0.0);
        for j in 0..self.k {
            let rho = self.atm.species[j].density.at(h);
            sigma_s[j] = self.scattering[j] * rho;
            ss += sigma_s[j];
            st += self.extinction[j] * rho;
        }
        (sigma_s, ss, st)
    }

    /// Where the flight `o + t·d`, t ∈ (t0, t1), crosses the planet's
    /// shadow (sorted, possibly none), when it crosses it or lies in it:
    /// its sunlight is then estimated piece by piece ([`Self::lit_pieces`]).
    /// `None` for a flight wholly in sunlight.
    fn shadow_cuts(&self, o: DVec3, d: DVec3, t0: f64, t1: f64) -> Option<Vec<f64>> {
        let rg = self.atm.planet_radius_m;
        let cuts = geometry::shadow_crossings(o, d, self.to_sun, rg, t0, t1);
        let meets = !cuts.is_empty()
            || geometry::in_planet_shadow(o + d * (0.5 * (t0 + t1)), self.to_sun, rg);
        meets.then_some(cuts)
    }

    /// Next-event estimation through the planet's shadow for the flight
    /// `o + t·d`, t ∈ (t0, t1) (planet-centred m, unit `d`), carrying weight
    /// `beta`: the sunlight its first collision would scatter back along
    /// it, added to order `order`'s tally. Each sunlit piece of the flight
    /// (between the shadow's crossings `cuts`, [`Self::shadow_cuts`]) gets
    /// one collision forced into it ([`Self::spread_collision`]), weighted
    /// by the transmittance from t0 to the piece, so the estimate's
    /// expectation is the walk's own next-event estimate on this flight,
    /// which then adds none.
    #[allow(clippy::too_many_arguments)]
    fn lit_pieces(
        &self,
        o: DVec3,
        d: DVec3,
        (t0, t1): (f64, f64),
        cuts: &[f64],
        beta: f64,
        order: usize,
        rng: &mut Rng,
        out: &mut [f64; ORDER_BINS],
        tally: &mut Tally,
    ) {
        let rg = self.atm.planet_radius_m;
        let mut tau_before = 0.0f64;
        let mut a = t0;
        let ends: &[f64] = &[t1];
        let pieces = cuts.iter().chain(ends).copied();
        for (i, b) in pieces.enumerate() {
            if b <= a {
                continue;
            }
            let lit = !geometry::in_planet_shadow(o + d * (0.5 * (a + b)), self.to_sun, rg);
            if !lit && i == cuts.len() {
                // A last piece in the shadow: nothing after it to weigh.
                break;
            }
            let tau = self.optical_depth(o, d, a, b);
            if lit && tau > 0.0 {
                let mut weight = beta * (-tau_before).exp();
                if let Some(t) = self.spread_collision(o, d, (a, b), tau, &mut weight, rng, tally) {
                    out[order.min(ORDER_BINS) - 1] += weight * self.sunlight_at(o + d * t, d);
                }
            }
            tau_before += tau;
            a = b;
        }
    }

    /// What a unit weight colliding at `p` (arriving along `d`) scatters
    /// back from the sun: single-scattering albedo × the phase mix × the
    /// sun's transmittance × its irradiance (radiance units per unit weight).
    fn sunlight_at(&self, p: DVec3, d: DVec3) -> f64 {
        let (sigma_s, ss, st) = self.coefficients_at(p);
        if !(ss > 0.0) {
            return 0.0;
        }
        let phase = self.phase_mix(&sigma_s, ss, d.dot(self.to_sun));
        (ss / st) * phase * self.sun_transmittance(p) * self.sun
    }

    /// The path meets the Lambertian ground where its flight from `o`
    /// along `d` ends (`t_end`): the sunlit ground's light added to this
    /// order's tally ([`lambert_radiance`]), the weight times the albedo,
    /// and a cosine-weighted direction about the normal. `None` when the
    /// weight is gone (a black ground).
    #[allow(clippy::too_many_arguments)]
    fn reflect(
        &self,
        o: DVec3,
        d: DVec3,
        t_end: f64,
        beta: &mut f64,
        order: &mut usize,
        rng: &mut Rng,
        out: &mut [f64; ORDER_BINS],
        tally: &mut Tally,
    ) -> Option<(DVec3, DVec3)> {
        let rg = self.atm.planet_radius_m;
        let n = (o + d * t_end).normalize();
        let p = n * rg;
        *order += 1;
        tally.vertices += 1;
        let cos_sun = n.dot(self.to_sun);
        if cos_sun > 0.0 {
            let t_sun = self.sun_transmittance(p);
            out[(*order).min(ORDER_BINS) - 1] +=
                *beta * lambert_radiance(self.albedo, cos_sun * t_sun * self.sun);
        }
        *beta *= self.albedo;
        if !(*beta > 0.0) {
            return None;
        }
        // Cosine-weighted hemisphere about the normal.
        let u1 = rng.uniform();
        let phi = std::f64::consts::TAU * rng.uniform();
        Some((p, direction_about(n, u1.sqrt(), phi)))
    }

    /// One path; adds its per-order contributions to `out`.
    #[allow(clippy::too_many_arguments)]
    fn trace(
        &self,
        origin: DVec3,
        dir: DVec3,
        weight: f64,
        max_first_m: Option<f64>,
        rng: &mut Rng,
        out: &mut [f64; ORDER_BINS],
        tally: &mut Tally,
    ) {
        let (rg, rt) = (self.atm.planet_radius_m, self.atm.top_radius_m);
        let mut o = origin;
        let mut d = dir;
        let mut beta = weight;
        let mut order = 0usize;
        let mut first = true;
        while let Some(span) = shell_span(o, d, rg, rt) {
            if span.t_start == 0.0 && o.length() < rg {
                o = o.try_normalize().unwrap_or(DVec3::Z) * rg;
            }
            let (mut t_end, mut ground) = (span.t_end, span.hits_ground);
            if first && let Some(m) = max_first_m {
                if m < t_end {
                    t_end = m;
                }
                // A segment's far end is the target, not lit ground.
                ground = false;
            }
            let forced = first && !ground && t_end > span.t_start;
            first = false;
            let flight = (span.t_start, t_end);
            // Twilight: the next order's sunlight from the flight's lit
            // pieces, not from the walk's collision.
            let cuts = if self.shadow_next_event && t_end > span.t_start {
                self.shadow_cuts(o, d, span.t_start, t_end)
            } else {
                None
            };
            let by_pieces = cuts.is_some();
            if let Some(cuts) = &cuts {
                self.lit_pieces(o, d, flight, cuts, beta, order + 1, rng, out, tally);
            }
            let hit = if by_pieces && !ground {
                // Twilight: every flight that escapes would carry nothing
                // more, so it is forced to collide, spread toward the
                // thin lit air.
                let tau = self.optical_depth(o, d, span.t_start, t_end);
                self.spread_collision(o, d, flight, tau, &mut beta, rng, tally)
            } else if forced {
                self.forced_collision(o, d, flight, &mut beta, rng, tally)
            } else if t_end > span.t_start {
                self.free_flight(o, d, span.t_start, t_end, 1.0, rng, &mut tally.steps)
            } else {
                None
            };
            let next = match hit {
                Some(t) => {
                    let p = o + d * t;
                    self.scatter(p, d, !by_pieces, &mut beta, &mut order, rng, out, tally)
                }
                None if ground => self.reflect(o, d, t_end, &mut beta, &mut order, rng, out, tally),
                None => None,
            };
            let Some((p, next_dir)) = next else {
                break;
            };
            (o, d) = (p, next_dir);
            if order >= 3 {
                let q = beta.min(0.95);
                if !(q > 0.0) || rng.uniform() >= q {
                    break;
                }
                beta /= q;
            }
        }
    }
}

/// Monte Carlo estimate of the light reaching the path starts drawn from
/// `starts`, sun in unit direction `to_sun` (planet-centred). With
/// `max_first_m`, the first flight of every path stops at that distance and
/// never reflects off the ground there (aerial-perspective segments).
pub fn estimate(
    atm: &Atmosphere,
    to_sun: DVec3,
    starts: &dyn PathStart,
    max_first_m: Option<f64>,
    settings: McSettings,
) -> McEstimate {
    let timer = Instant::now();
    let nw = atm.wavelengths.len();
    let n = settings.paths_per_wavelength.max(2);
    let chunks = n.div_ceil(CHUNK);
    let jobs: Vec<(usize, u64)> = (0..nw)
        .flat_map(|w| (0..chunks).map(move |c| (w, c)))
        .collect();
    let tallies: Vec<Tally> = jobs
        .par_iter()
        .map(|&(w, c)| {
            let tracer = Tracer::new(atm, w, to_sun, settings.shadow_next_event);
            let mut rng = Rng::new(settings.seed, w as u64, c);
            let mut tally = Tally::default();
            let count = CHUNK.min(n - c * CHUNK);
            for _ in 0..count {
                let (o, d, weight) = starts.start(&mut rng);
                let mut out = [0.0; ORDER_BINS];
                tracer.trace(o, d, weight, max_first_m, &mut rng, &mut out, &mut tally);
                let total: f64 = out.iter().sum();
                for i in 0..ORDER_BINS {
                    tally.sum[i] += out[i];
                    tally.sum_sq[i] += out[i] * out[i];
                }
                tally.sum[ORDER_BINS] += total;
                tally.sum_sq[ORDER_BINS] += total * total;
                tally.n += 1;
            }
            tally
        })
        .collect();
    let mut est = McEstimate {
        mean: vec![0.0; nw],
        std_error: vec![0.0; nw],
        orders: std::array::from_fn(|_| vec![0.0; nw]),
        orders_std_error: std::array::from_fn(|_| vec![0.0; nw]),
        paths: 0,
        vertices: 0,
        tracking_steps: 0,
        seconds: 0.0,
    };
    for w in 0..nw {
        let mut t = Tally::default();
        for c in 0..chunks as usize {
            t.add(&tallies[w * chunks as usize + c]);
        }
        (est.mean[w], est.std_error[w]) = t.mean_and_error(ORDER_BINS);
        for i in 0..ORDER_BINS {
            (est.orders[i][w], est.orders_std_error[i][w]) = t.mean_and_error(i);
        }
        est.paths += t.n;
        est.vertices += t.vertices;
        est.tracking_steps += t.steps;
    }
    est.seconds = timer.elapsed().as_secs_f64();
    est
}

/// Reference radiance (all orders) seen from `viewer` (planet-centred, m)
/// along unit `view`, sun along unit `to_sun`.
pub fn reference_radiance(
    atm: &Atmosphere,
    viewer: DVec3,
    view: DVec3,
    to_sun: DVec3,
    settings: McSettings,
) -> McEstimate {
    estimate(
        atm,
        to_sun,
        &FixedRay {
            origin: viewer,
            dir: view,
        },
        None,
        settings,
    )
}

/// Reference aerial perspective: light scattered toward `camera` from the
/// points of the segment camera → `target` (planet-centred, m), with full
/// multiple scattering around it. The segment's transmittance is
/// deterministic: see [`segment_transmittance`].
pub fn reference_segment(
    atm: &Atmosphere,
    camera: DVec3,
    target: DVec3,
    to_sun: DVec3,
    settings: McSettings,
) -> McEstimate {
    let delta = target - camera;
    let length = delta.length();
    let dir = delta.try_normalize().unwrap_or(DVec3::Z);
    estimate(
        atm,
        to_sun,
        &FixedRay {
            origin: camera,
            dir,
        },
        Some(length),
        settings,
    )
}

/// Transmittance of the straight segment camera → target (planet-centred,
/// m) per wavelength sample, by converged quadrature of the column
/// densities (inside the shell only).
pub fn segment_transmittance(atm: &Atmosphere, camera: DVec3, target: DVec3) -> Vec<f64> {
    let delta = target - camera;
    let length = delta.length();
    let nw = atm.wavelengths.len();
    let Some(dir) = delta.try_normalize() else {
        return vec![1.0; nw];
    };
    let Some(span) = geometry::shell_span(camera, dir, atm.planet_radius_m, atm.top_radius_m)
    else {
        return vec![1.0; nw];
    };
    let t1 = length.min(span.t_end);
    let c = optics::column_densities(atm, camera, dir, span.t_start.min(t1), t1);
    (0..nw)
        .map(|w| (-optics::optical_depth(atm, &c, w)).exp())
        .collect()
}
