//! Table parameterisations: each maps a physical coordinate to a continuous
//! node coordinate in [0, n − 1] and back. Written once here for the bake
//! (f64) and the runtime (f32); every inverse is exact and tested.
//!
//! Units: radii and distances in metres, cosines dimensionless. `r` is the
//! distance from the planet centre, `planet`/`top` the ground and top radii.
//! All functions clamp out-of-range inputs to the table's domain and map
//! NaN to the first node (NaN-safe comparisons `!(x > lo)`).

use crate::Real;
use crate::layout::AxisMapping;

#[inline]
fn clamp<T: Real>(x: T, lo: T, hi: T) -> T {
    if !(x > lo) {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

#[inline]
fn max0<T: Real>(x: T) -> T {
    let z = T::from_f64(0.0);
    if x > z { x } else { z }
}

/// Node coordinate of `value` on a uniform axis from `lo` to `hi` with `n`
/// nodes.
#[inline]
pub fn linear_coord<T: Real>(n: u32, lo: T, hi: T, value: T) -> T {
    if n < 2 {
        return T::from_f64(0.0);
    }
    let last = T::from_f64((n - 1) as f64);
    clamp((value - lo) / (hi - lo) * last, T::from_f64(0.0), last)
}

/// Value at node coordinate `x` of a uniform axis.
#[inline]
pub fn linear_value(n: u32, lo: f64, hi: f64, x: f64) -> f64 {
    if n < 2 {
        return lo;
    }
    lo + (hi - lo) * x / (n - 1) as f64
}

/// Node coordinate of cosine `mu` on a [`CosineQuadratic`](crate::layout::AxisMapping::CosineQuadratic)
/// axis: μ = sign(u)·u² with u uniform on [−1, 1].
#[inline]
pub fn cosine_quadratic_coord<T: Real>(n: u32, mu: T) -> T {
    let one = T::from_f64(1.0);
    let zero = T::from_f64(0.0);
    let mu = clamp(mu, -one, one);
    let u = if mu < zero { -(-mu).sqrt() } else { mu.sqrt() };
    clamp(
        (u + one) * T::from_f64(0.5 * (n - 1) as f64),
        zero,
        T::from_f64((n - 1) as f64),
    )
}

/// Cosine at node coordinate `x` of a cosine-quadratic axis.
pub fn cosine_quadratic_value(n: u32, x: f64) -> f64 {
    let u = -1.0 + 2.0 * x / (n - 1) as f64;
    u * u.abs()
}

/// Node coordinate of radius `r` on a [`Radius`](crate::layout::AxisMapping::Radius)
/// axis: uniform in ρ = √(r² − R²) from 0 to H = √(top² − R²).
#[inline]
pub fn radius_coord<T: Real>(n: u32, planet: T, top: T, r: T) -> T {
    let r = clamp(r, planet, top);
    let h = (top * top - planet * planet).sqrt();
    let rho = max0(r * r - planet * planet).sqrt();
    linear_coord(n, T::from_f64(0.0), h, rho)
}

/// Radius at node coordinate `x` of a radius axis.
#[inline]
pub fn radius_value(n: u32, planet: f64, top: f64, x: f64) -> f64 {
    let h = (top * top - planet * planet).sqrt();
    let rho = linear_value(n, 0.0, h, x);
    (rho * rho + planet * planet).sqrt()
}

/// Where a view ray falls on a horizon-split axis with `n` nodes (even,
/// ≥ 4) of mapping `mapping` ([`ViewCosineSplit`](AxisMapping::ViewCosineSplit)
/// or [`ViewCosineSplitRoot`](AxisMapping::ViewCosineSplitRoot)): nodes
/// `0..n/2` are rays that hit the ground (node 0 straight down, node
/// n/2 − 1 grazing the horizon), nodes `n/2..n` rays that do not (node n/2
/// grazing, node n − 1 straight up). Returns the node coordinate and
/// whether the ray hits the ground; the caller interpolates within that
/// half only.
#[inline]
pub fn view_split_coord<T: Real>(
    n: u32,
    mapping: AxisMapping,
    planet: T,
    top: T,
    r: T,
    mu: T,
) -> (T, bool) {
    let r = clamp(r, planet, top);
    let rho2 = max0((r - planet) * (r + planet));
    let (ground, x) = view_split_fraction(
        &Shell::of(planet, top),
        planet,
        top,
        r,
        rho2,
        rho2.sqrt(),
        mu,
    );
    let u = split_position(is_root_split(mapping), x);
    (split_half_coord(n, ground, u), ground)
}

/// Whether a horizon-split view axis of mapping `mapping` places its nodes
/// at √ of the distance fraction ([`ViewCosineSplitRoot`](AxisMapping::ViewCosineSplitRoot)).
#[inline]
pub fn is_root_split(mapping: AxisMapping) -> bool {
    mapping == AxisMapping::ViewCosineSplitRoot
}

/// The position within its half of a split view axis of a ray at distance
/// fraction `x` ([`view_split_fraction`], in [0, 1]; 0 straight down or
/// up, 1 grazing): √x where the axis is
/// [`ViewCosineSplitRoot`](AxisMapping::ViewCosineSplitRoot) (`root`), x
/// itself on a [`ViewCosineSplit`](AxisMapping::ViewCosineSplit) axis.
/// The distance d − d_min grows as the square of the angle from the zenith
/// or the nadir, so √x spaces the nodes about evenly in angle there; at
/// the horizon it grows linearly in the angle, and √x halves x's density.
#[inline(always)]
pub fn split_position<T: Real>(root: bool, x: T) -> T {
    if root { max0(x).sqrt() } else { x }
}

/// The distance fraction at position `u` within a half of a split view
/// axis (the inverse of [`split_position`]).
#[inline]
pub fn split_fraction(root: bool, u: f64) -> f64 {
    if root { u * u } else { u }
}

/// View zenith cosine at node `j` of a horizon-split axis of mapping
/// `mapping` at radius `r`. Ground nodes give rays that hit the ground,
/// sky nodes rays that do not (the grazing nodes give the horizon cosine,
/// on the side their half belongs to).
pub fn view_split_value(
    n: u32,
    mapping: AxisMapping,
    planet: f64,
    top: f64,
    r: f64,
    j: f64,
) -> f64 {
    split_node(n, mapping, planet, top, r, j).0
}

/// The ray at node `j` of a horizon-split axis of mapping `mapping` at
/// radius `r`: its zenith cosine, its length to where it ends (m) and
/// whether it ends on the ground. Ground nodes end on the ground even at
/// the grazing node (where the length is the tangent distance).
pub fn view_split_ray(
    n: u32,
    mapping: AxisMapping,
    planet: f64,
    top: f64,
    r: f64,
    j: u32,
) -> (f64, f64, bool) {
    split_node(n, mapping, planet, top, r, j as f64)
}

/// (zenith cosine, distance to where the ray ends (m), ends on the ground)
/// at node coordinate `j` of a horizon-split axis: [`view_split_value`]
/// and [`view_split_ray`].
fn split_node(
    n: u32,
    mapping: AxisMapping,
    planet: f64,
    top: f64,
    r: f64,
    j: f64,
) -> (f64, f64, bool) {
    let root = is_root_split(mapping);
    let half = (n / 2) as f64;
    let h = (top * top - planet * planet).sqrt();
    let r = r.clamp(planet, top);
    let rho = (r * r - planet * planet).max(0.0).sqrt();
    if j < half {
        let x = split_fraction(root, j / (half - 1.0));
        let (d_min, d_max) = (r - planet, rho);
        let d = d_min + x * (d_max - d_min);
        let mu = if d == 0.0 {
            -1.0
        } else {
            (-(rho * rho + d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
        };
        (mu, d, true)
    } else {
        let x = split_fraction(root, 1.0 - (j - half) / (n as f64 - 1.0 - half));
        let (d_min, d_max) = (top - r, rho + h);
        let d = d_min + x * (d_max - d_min);
        let mu = if d == 0.0 {
            1.0
        } else {
            ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
        };
        (mu, d, false)
    }
}

/// Distance from radius `r` along zenith cosine `mu` to the top sphere
/// (m); `r ≤ top`.
#[inline]
pub fn distance_to_top<T: Real>(r: T, mu: T, top: T) -> T {
    let disc = r * r * (mu * mu - T::from_f64(1.0)) + top * top;
    max0(-r * mu + max0(disc).sqrt())
}

/// Node coordinate of sun zenith cosine `mu_s` on a [`SunCosine`](crate::layout::AxisMapping::SunCosine)
/// axis (Bruneton 2017): dense near the horizon, down to `mu_s_min`.
#[inline]
pub fn sun_coord<T: Real>(n: u32, planet: T, top: T, mu_s_min: T, mu_s: T) -> T {
    let shell = Shell::of(planet, top);
    let big_a = sun_fraction(&shell, planet, mu_s_min);
    let inv_big_a = if big_a > T::from_f64(0.0) {
        T::from_f64(1.0) / big_a
    } else {
        T::from_f64(0.0)
    };
    sun_coord_from_fraction(sun_fraction(&shell, planet, mu_s), inv_big_a, n)
}

/// Sun zenith cosine at node coordinate `x` of a sun axis.
pub fn sun_value(n: u32, planet: f64, top: f64, mu_s_min: f64, x: f64) -> f64 {
    let u = x / (n - 1) as f64;
    let d_min = top - planet;
    let d_max = (top * top - planet * planet).sqrt();
    let big_a = (distance_to_top(planet, mu_s_min, top) - d_min) / (d_max - d_min);
    let a = (big_a - u * big_a) / (1.0 + u * big_a);
    sun_cosine_from_fraction(planet, top, a.min(big_a))
}

/// The inverse of [`sun_fraction`]: the sun zenith cosine whose distance
/// from the ground to the top is d_min + a (d_max − d_min) (planet and top
/// radii m).
pub fn sun_cosine_from_fraction(planet: f64, top: f64, a: f64) -> f64 {
    let h = (top * top - planet * planet).sqrt();
    let d_min = top - planet;
    let d = d_min + a * (h - d_min);
    if d == 0.0 {
        1.0
    } else {
        ((h * h - d * d) / (2.0 * planet * d)).clamp(-1.0, 1.0)
    }
}

/// Node coordinate of a ray (r, μ) that does not hit the ground on a
/// [`TransmittanceCosine`](crate::layout::AxisMapping::TransmittanceCosine)
/// axis: uniform in the distance to the top between its minimum (straight
/// up) and maximum (the horizon). Rays below the horizon clamp to it.
#[inline]
pub fn transmittance_mu_coord<T: Real>(n: u32, planet: T, top: T, r: T, mu: T) -> T {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let r = clamp(r, planet, top);
    let h = (top * top - planet * planet).sqrt();
    let rho = max0(r * r - planet * planet).sqrt();
    let d = distance_to_top(r, clamp(mu, -one, one), top);
    let d_min = top - r;
    let d_max = rho + h;
    clamp((d - d_min) / (d_max - d_min), zero, one) * T::from_f64((n - 1) as f64)
}

/// Zenith cosine at node coordinate `x` of a transmittance axis at radius r.
pub fn transmittance_mu_value(n: u32, planet: f64, top: f64, r: f64, x: f64) -> f64 {
    let h = (top * top - planet * planet).sqrt();
    let rho = (r * r - planet * planet).max(0.0).sqrt();
    let (d_min, d_max) = (top - r, rho + h);
    let d = d_min + x / (n - 1) as f64 * (d_max - d_min);
    if d == 0.0 {
        1.0
    } else {
        ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
    }
}

/// Node coordinate of the cylinder radius `rc` (distance from the axis
/// through the planet centre parallel to the sun, m) on a
/// [`ShadowRadius`](crate::layout::AxisMapping::ShadowRadius) axis with an
/// odd node count: w ∈ [−1, 1] with rc = R(1 − |w|³) for w ≤ 0 (the day
/// side: |w|^{3/2} is nearly proportional to the sun's elevation at the
/// column's ground point, so nodes crowd toward the terminator where grazing
/// columns change fastest) and rc = R + (top − R) w^{3/2} for w > 0 (chords
/// passing above the planet, whose log-column is nearly linear in their
/// lowest altitude). The planet's limb rc = R is the middle node.
#[inline]
pub fn shadow_radius_coord<T: Real>(n: u32, planet: T, top: T, rc: T) -> T {
    let one = T::from_f64(1.0);
    let rc = clamp(rc, T::from_f64(0.0), top);
    let w = if rc <= planet {
        -max0(one - rc / planet).cbrt()
    } else {
        max0((rc - planet) / (top - planet))
    };
    clamp(
        (w + one) * T::from_f64(0.5 * (n - 1) as f64),
        T::from_f64(0.0),
        T::from_f64((n - 1) as f64),
    )
}

/// Cylinder radius at node coordinate `x` of a shadow-radius axis.
pub fn shadow_radius_value(n: u32, planet: f64, top: f64, x: f64) -> f64 {
    let w = -1.0 + 2.0 * x / (n - 1) as f64;
    if w <= 0.0 {
        planet * (1.0 - (-w) * (-w) * (-w))
    } else {
        planet + (top - planet) * w
    }
}

/// Node coordinate of position `z` along the sun axis (m, positive toward
/// the sun) at cylinder radius `rc` on a [`ShadowHeight`](crate::layout::AxisMapping::ShadowHeight)
/// axis: v ∈ [−1, 1] with altitude h = h_min + (top − R − h_min) v² along
/// the chord (h_min its lowest altitude in the shell) and z of the sign of
/// v. Points on the night side of a chord that crosses the planet
/// (rc < R, z < 0) are in the planet's shadow and map to v = −1; callers
/// test the shadow exactly before looking up.
#[inline]
pub fn shadow_height_coord<T: Real>(n: u32, planet: T, top: T, rc: T, z: T) -> T {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let half = T::from_f64(0.5 * (n - 1) as f64);
    let h_top = top - planet;
    let r = (rc * rc + z * z).sqrt();
    // Height above the chord's lowest point, without cancellation:
    // r − rc = z²/(r + rc); r − R = (z² − (R − rc)(R + rc))/(r + R).
    let (h_min, dh) = if rc >= planet {
        (rc - planet, z * z / (r + rc))
    } else {
        (zero, (z * z - (planet - rc) * (planet + rc)) / (r + planet))
    };
    let span = h_top - h_min;
    let v = if span > zero {
        clamp(dh / span, zero, one).sqrt()
    } else {
        zero
    };
    let v = if z < zero {
        if rc < planet { -one } else { -v }
    } else {
        v
    };
    clamp((v + one) * half, zero, T::from_f64((n - 1) as f64))
}

/// Position along the sun axis at node coordinate `x` of a shadow-height
/// axis for cylinder radius `rc`, or `None` in the shadow (rc < R, v < 0).
pub fn shadow_height_value(n: u32, planet: f64, top: f64, rc: f64, x: f64) -> Option<f64> {
    let v = -1.0 + 2.0 * x / (n - 1) as f64;
    if v < 0.0 && rc < planet {
        return None;
    }
    let h_min = (rc - planet).max(0.0);
    let h = h_min + (top - planet - h_min) * v * v;
    let z = ((planet + h) * (planet + h) - rc * rc).max(0.0).sqrt();
    Some(if v < 0.0 { -z } else { z })
}

/// Query forms of the mappings: the same axes as the functions above,
/// written for callers that compute a ray's ρ = √(r² − R²), ρ² and r μ
/// once and read several tables with them (the runtime's single calls,
/// views and LUTs). Distances are taken in cancellation-free forms (the
/// near root of a quadratic through its conjugate), so grazing rays keep
/// their precision in f32. The value forms above ([`sun_coord`],
/// [`view_split_coord`], [`radius_coord`], [`transmittance_mu_coord`]) are
/// these with the constants computed on the spot.
///
/// Constants of a planet and its atmosphere for the query forms, in the
/// caller's precision, computed once from the f64 radii (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Shell<T> {
    /// H = √(top² − R²), m: the distance from the ground to the top along
    /// the horizon.
    pub h: T,
    /// H², m².
    pub h2: T,
    /// top − R, m.
    pub thickness: T,
    /// 1/(H − (top − R)), m⁻¹: the sun axis' distance span.
    pub inv_sun_span: T,
}

impl<T: Real> Shell<T> {
    /// [`Shell::new`] computed in the caller's precision (the value forms
    /// of the mappings, which take the radii as `T`).
    #[inline]
    pub fn of(planet: T, top: T) -> Self {
        let h2 = (top - planet) * (top + planet);
        let h = h2.sqrt();
        let thickness = top - planet;
        Shell {
            h,
            h2,
            thickness,
            inv_sun_span: T::from_f64(1.0) / (h - thickness),
        }
    }

    /// The constants of a planet of radius `planet` under an atmosphere
    /// whose top is at radius `top` (m, top > planet).
    pub fn new(planet: f64, top: f64) -> Self {
        let h2 = (top - planet) * (top + planet);
        let h = libm::sqrt(h2);
        Shell {
            h: T::from_f64(h),
            h2: T::from_f64(h2),
            thickness: T::from_f64(top - planet),
            inv_sun_span: T::from_f64(1.0 / (h - (top - planet))),
        }
    }
}

/// Distance (m) from radius r to the top sphere along a ray that does not
/// meet the ground, from r μ and ρ² = r² − R² (`shell` the planet's
/// constants): √((rμ)² + H² − ρ²) − rμ, through its conjugate
/// (H² − ρ²)/(rμ + √…) when the ray rises.
#[inline(always)]
pub fn distance_to_top_rmu<T: Real>(shell: &Shell<T>, r_mu: T, rho2: T) -> T {
    let zero = T::from_f64(0.0);
    let root = max0(r_mu * r_mu + shell.h2 - rho2).sqrt();
    if r_mu > zero {
        max0(shell.h2 - rho2) / (r_mu + root)
    } else {
        root - r_mu
    }
}

/// Bruneton's a(μ_s) of a sun axis: the distance from the ground to the
/// top toward a sun of zenith cosine `mu_s`, as a fraction of its span
/// from straight up (0) to the horizon (1); above 1 for a sun below the
/// horizon.
#[inline(always)]
pub fn sun_fraction<T: Real>(shell: &Shell<T>, planet: T, mu_s: T) -> T {
    let one = T::from_f64(1.0);
    let mu_s = clamp(mu_s, -one, one);
    let r_mu = planet * mu_s;
    let root = (r_mu * r_mu + shell.h2).sqrt();
    let d = if mu_s > T::from_f64(0.0) {
        shell.h2 / (r_mu + root)
    } else {
        root - r_mu
    };
    (d - shell.thickness) * shell.inv_sun_span
}

/// 1/A of a sun axis running down to `mu_s_min` (A = a(μ_s,min),
/// [`sun_fraction`]), computed once in f64; 0 for an axis that does not
/// reach below the zenith.
pub fn sun_inverse_span(planet: f64, top: f64, mu_s_min: f64) -> f64 {
    let big_a = sun_fraction(&Shell::<f64>::new(planet, top), planet, mu_s_min);
    if big_a > 0.0 { 1.0 / big_a } else { 0.0 }
}

/// Node coordinate on a sun axis of `n` nodes from a = [`sun_fraction`]
/// and 1/A ([`sun_inverse_span`]): u = max(1 − a/A, 0)/(1 + a) (Bruneton
/// 2017), node 0 at μ_s,min and node n − 1 at the zenith.
#[inline(always)]
pub fn sun_coord_from_fraction<T: Real>(a: T, inv_big_a: T, n: u32) -> T {
    let one = T::from_f64(1.0);
    let u = max0(one - a * inv_big_a) / (one + a);
    clamp(u, T::from_f64(0.0), one) * T::from_f64(n.saturating_sub(1) as f64)
}

/// Nodes that a [`SunCosineZenith`](crate::layout::AxisMapping::SunCosineZenith)
/// axis adds inside the top interval of Bruneton's axis of the other
/// nodes. Bruneton's mapping is uniform in the sun's cosine near the
/// zenith, so its last interval spans the sun from about 42° from the
/// zenith to the zenith (36 nodes down to 18° below the horizon); in haze
/// the light scattered two and more times keeps the forward peak's shape
/// about the sun, and interpolating it over 42° of the sun's travel left
/// a ground viewer's sky −11 % toward and +26 % away from a sun 20° from
/// the zenith (optical depth 1). Five nodes make that interval six of
/// about 7°.
pub const ZENITH_SUN_NODES: u32 = 5;

/// Bruneton's fraction a ([`sun_fraction`]) at node n − 2 of a
/// [`SunCosine`](crate::layout::AxisMapping::SunCosine) axis of `n`
/// nodes with 1/A = `inv_big_a` ([`sun_inverse_span`]): the top interval
/// runs from it to a = 0 (the zenith).
pub fn sun_top_fraction(inv_big_a: f64, n: u32) -> f64 {
    if n < 2 {
        return 0.0;
    }
    let u = (n as f64 - 2.0) / (n as f64 - 1.0);
    (1.0 - u) / (u + inv_big_a)
}

/// Node coordinate on a sun axis of `n` nodes from Bruneton's fraction
/// `a` ([`sun_fraction`]), 1/A = `inv_big_a`: Bruneton's axis
/// ([`sun_coord_from_fraction`]) of n − `extra` nodes, whose top interval
/// (a from `a_top` = [`sun_top_fraction`] of it to 0) holds `extra` more
/// nodes, uniform in √a (near the zenith a grows as 1 − μ_s, so √a as
/// the sun's zenith angle). `extra` = 0 is Bruneton's axis.
#[inline(always)]
pub fn sun_zenith_coord_from_fraction<T: Real>(
    a: T,
    inv_big_a: T,
    a_top: T,
    n: u32,
    extra: u32,
) -> T {
    let file = n.saturating_sub(extra);
    if extra == 0 || !(a < a_top) {
        return sun_coord_from_fraction(a, inv_big_a, file);
    }
    let within = T::from_f64(1.0) - (max0(a) / a_top).sqrt();
    T::from_f64(file as f64 - 2.0) + within * T::from_f64(extra as f64 + 1.0)
}

/// Sun zenith cosine at node coordinate `x` of the axis of
/// [`sun_zenith_coord_from_fraction`] (`n` nodes, `extra` of them in
/// Bruneton's top interval; planet and top radii, m; μ_s,min).
pub fn sun_zenith_value(n: u32, extra: u32, planet: f64, top: f64, mu_s_min: f64, x: f64) -> f64 {
    let file = n.saturating_sub(extra);
    let top_node = file as f64 - 2.0;
    if extra == 0 || x <= top_node {
        return sun_value(file, planet, top, mu_s_min, x);
    }
    let inv_big_a = sun_inverse_span(planet, top, mu_s_min);
    let a_top = sun_top_fraction(inv_big_a, file);
    let root = (1.0 - (x - top_node) / (extra as f64 + 1.0)).max(0.0);
    sun_cosine_from_fraction(planet, top, a_top * root * root).min(1.0)
}

/// The knot of a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon)
/// axis at radius r (ρ = √(r² − R²), both m): the sun zenith cosine that
/// the axis puts where the ground's horizon is on a
/// [`SunCosine`](crate::layout::AxisMapping::SunCosine) axis, on one node
/// ([`HorizonNodes`]). It is the viewer's horizon μ_h = −ρ/r (the sun
/// there grazes the planet: below it the viewer is in the planet's
/// shadow), held at or above ¾ μ_s,min so that the axis keeps a part below
/// the knot at every radius, plus [`HORIZON_MARGIN_COS`]; 0 for an axis
/// that does not go below the horizon (μ_s,min ≥ 0: the mapping is then
/// the ground's at every radius).
pub fn horizon_knot(rho: f64, r: f64, mu_s_min: f64) -> f64 {
    if !(mu_s_min < 0.0) {
        return 0.0;
    }
    (-(rho / r)).max(0.75 * mu_s_min) + HORIZON_MARGIN_COS
}

/// How far above the viewer's horizon (in sun zenith cosine, about 0.03°)
/// a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon) axis puts its
/// knot node: on the lit side of the edge, where the single scattering
/// along the horizon has its limit from above (91 cd/m² on the ground's
/// horizon away from the sun). Exactly on the edge every sun ray of the
/// horizontal view grazes the planet, and the node's value hangs on the
/// last metre of the limb (measured, session 16: 34 cd/m² on the edge,
/// and the low-sun set's worst probe 14 % with the knot on it against
/// 7 % with this margin; 2·10⁻³ was too far, 44 %).
pub const HORIZON_MARGIN_COS: f64 = 5e-4;

/// Segments of a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon)
/// axis' knot table ([`HorizonKnots`]). Linear between 33 samples, the
/// knot stays within 3.1·10⁻⁵ in μ_s of [`horizon_knot`] for a radius axis
/// up to 100 km on the Earth (1.2·10⁻⁴ at 16 segments; the margin it must
/// respect is 5·10⁻⁴).
pub const HORIZON_KNOT_SEGMENTS: usize = 32;

/// The knot of a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon)
/// axis as a function of the viewer's ρ = √(r² − R²) (m). With a_k =
/// a([`horizon_knot`]) (Bruneton's fraction, [`sun_fraction`]: 0 at the
/// zenith, 1 on the ground's horizon, A at μ_s,min) and u = U(a) = (1 −
/// a/A)/(1 + a) Bruneton's coordinate over n − 1, a sun seen from ρ is
/// carried onto the ground's scale as U(a/a_k) from the zenith (kept) to
/// the knot (carried to the ground's horizon, u₀ = U(1)), and as
/// U(a) u₀/U(a_k) from the knot down to μ_s,min (kept): linear in a above
/// the knot, where the single scattering has its nodes crowd toward the
/// edge, linear in u below it, where they spread into the planet's shadow
/// (in a below the knot too, hazy twilight read 0.4 point worse by median).
/// The two factors 1/a_k and u₀/U(a_k) are tabulated at
/// [`HORIZON_KNOT_SEGMENTS`] + 1 evenly spaced ρ from 0 to the radius
/// axis' ρ_max and are linear in ρ between them (held at the last beyond
/// ρ_max); the sun the mapping carries onto the ground's horizon is then
/// within 3.1·10⁻⁵ in μ_s of the knot. A query so needs no square root and
/// no division for it: it carries the a(μ_s) that every sky table reads,
/// and U's one division is the coordinate's own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HorizonKnots<T> {
    /// (1/a_k, u₀/U(a_k)) at ρ = j ρ_max / [`HORIZON_KNOT_SEGMENTS`].
    pub factors: [[T; 2]; HORIZON_KNOT_SEGMENTS + 1],
    /// [`HORIZON_KNOT_SEGMENTS`] / ρ_max, m⁻¹ (0 for a radius axis at
    /// the ground alone).
    pub scale: T,
    /// 1/A.
    pub inv_big_a: T,
}

impl HorizonKnots<f64> {
    /// The knots of a sun axis from `mu_s_min` (< 0) with a radius axis up
    /// to `r_max` on a planet of radius `planet` under a top at `top` (m).
    pub fn new(planet: f64, top: f64, mu_s_min: f64, r_max: f64) -> Self {
        let shell = Shell::<f64>::new(planet, top);
        let inv_big_a = sun_inverse_span(planet, top, mu_s_min);
        let u_of = |a: f64| sun_coord_from_fraction(a, inv_big_a, 2);
        let rho_max = max0((r_max - planet) * (r_max + planet)).sqrt();
        let segments = HORIZON_KNOT_SEGMENTS as f64;
        let factors = core::array::from_fn(|j| {
            let rho = rho_max * j as f64 / segments;
            let r = (rho * rho + planet * planet).sqrt();
            let k = sun_fraction(&shell, planet, horizon_knot(rho, r, mu_s_min));
            [1.0 / k, u_of(1.0) / u_of(k)]
        });
        HorizonKnots {
            factors,
            scale: if rho_max > 0.0 {
                segments / rho_max
            } else {
                0.0
            },
            inv_big_a,
        }
    }

    /// The knots in f32 (the runtime's, computed once at open).
    pub fn to_f32(&self) -> HorizonKnots<f32> {
        HorizonKnots {
            factors: self.factors.map(|row| row.map(|v| v as f32)),
            scale: self.scale as f32,
            inv_big_a: self.inv_big_a as f32,
        }
    }

    /// The inverse of [`HorizonKnots::ground_u`]: a from Bruneton's
    /// coordinate `u_ground` (over n − 1) on the ground's scale at ρ (m).
    pub fn ground_u_inverse(&self, rho: f64, u_ground: f64) -> f64 {
        let [above, below] = self.factors_at(rho);
        let big_a = 1.0 / self.inv_big_a;
        // U⁻¹(u) = A (1 − u)/(1 + u A).
        let fraction = |u: f64| big_a * (1.0 - u) / (1.0 + u * big_a);
        let u0 = 0.5 * (1.0 - self.inv_big_a);
        if u_ground >= u0 {
            fraction(u_ground) / above
        } else {
            fraction(u_ground / below)
        }
    }

    /// The a that the mapping carries onto the ground's horizon at ρ (m):
    /// the knot as the mapping has it (a_k at the samples).
    pub fn knot_a(&self, rho: f64) -> f64 {
        1.0 / self.factors_at(rho)[0]
    }
}

impl<T: Real> HorizonKnots<T> {
    /// (1/a_k, u₀/U(a_k)) at ρ (m): linear between the samples.
    #[inline(always)]
    pub fn factors_at(&self, rho: T) -> [T; 2] {
        let last = HORIZON_KNOT_SEGMENTS - 1;
        let s = clamp(
            rho * self.scale,
            T::from_f64(0.0),
            T::from_f64(HORIZON_KNOT_SEGMENTS as f64),
        );
        let j = s.to_i32().clamp(0, last as i32);
        let t = s - T::from_i32(j);
        // `& last` (a power of two less one) keeps the index in bounds
        // with no check; it is already at most `last`.
        let j = j as usize & last;
        let (lo, hi) = (self.factors[j], self.factors[j + 1]);
        [lo[0] + t * (hi[0] - lo[0]), lo[1] + t * (hi[1] - lo[1])]
    }

    /// Bruneton's coordinate over n − 1 of a sun of fraction `a`
    /// ([`sun_fraction`]) seen from ρ (m), carried onto the ground's
    /// scale: U(a/a_k) where a/a_k ≤ 1 (the sun above the knot), U(a)
    /// u₀/U(a_k) below, with the factors of [`HorizonKnots::factors_at`];
    /// in [0, 1], increasing as the sun rises; 0 at μ_s,min and 1 at the
    /// zenith exactly.
    #[inline(always)]
    pub fn ground_u(&self, rho: T, a: T) -> T {
        let one = T::from_f64(1.0);
        let [above, below] = self.factors_at(rho);
        let carried = a * above;
        let lit = carried <= one;
        let u = sun_coord_from_fraction(if lit { carried } else { a }, self.inv_big_a, 2);
        if lit { u } else { u * below }
    }
}

/// Nodes of the ground axis' coordinate on either side of the knot (at 39
/// nodes: about 3.2° of sun elevation each way) that a
/// [`SunHorizon`](crate::layout::AxisMapping::SunHorizon) axis resolves
/// [`HORIZON_BAND_DENSITY`] times as finely, scaled with the node count.
/// Measured (session 16, the default bake; low-sun set worst, twilight
/// 0–6° below worst, 6–12° below worst, day p99): ±3 × 2: 11.0, 4.2, 16.2,
/// 2.93 %; ±2 × 2: 11.0, 8.4, 9.4, 2.84 %; ±1.5 × 2: 11.0, 4.0, 9.7, 2.79 %;
/// ±3 × 1.5: 10.2, 4.0, 8.9, 2.80 %; ±4 × 1.5 (this): 9.7, 4.0, 9.2, 2.79 %.
pub const HORIZON_BAND_NODES: f64 = 4.0;

/// How much finer the band about the knot is than the ground axis there.
pub const HORIZON_BAND_DENSITY: f64 = 1.5;

/// The breakpoints of a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon)
/// axis' coordinate: the ground axis' coordinate x_b (the
/// [`SunCosine`](crate::layout::AxisMapping::SunCosine) axis of the same
/// range and count) at `from` maps to node coordinate `to`, linearly
/// between: the ground's horizon x₀ = u₀(n − 1) (u₀ = (1 − 1/A)/2,
/// Bruneton's u at μ_s = 0) moves onto a node k, and the band of
/// ±[`HORIZON_BAND_NODES`] about it gets [`HORIZON_BAND_DENSITY`] times the
/// nodes (whole nodes at its edges), taken from the rest of the axis.
/// An axis that does not go below the horizon has the identity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HorizonNodes<T> {
    /// Ground-axis coordinates of the breakpoints, increasing.
    pub from: [T; 5],
    /// Their node coordinates, increasing.
    pub to: [T; 5],
    /// Each piece's slope (0 for a piece of zero width).
    pub slope: [T; 4],
}

impl HorizonNodes<f64> {
    /// The breakpoints of an axis of `n` nodes from `mu_s_min` on a planet
    /// of radius `planet` under a top at `top` (m).
    pub fn new(n: u32, planet: f64, top: f64, mu_s_min: f64) -> Self {
        let (from, to) = Self::breakpoints(n, planet, top, mu_s_min);
        let mut slope = [0.0; 4];
        for i in 0..4 {
            let w = from[i + 1] - from[i];
            if w > 0.0 {
                slope[i] = (to[i + 1] - to[i]) / w;
            }
        }
        HorizonNodes { from, to, slope }
    }

    fn breakpoints(n: u32, planet: f64, top: f64, mu_s_min: f64) -> ([f64; 5], [f64; 5]) {
        let last = n.saturating_sub(1) as f64;
        let identity = ([0.0, 0.0, 0.0, 0.0, last], [0.0, 0.0, 0.0, 0.0, last]);
        let inv_big_a = sun_inverse_span(planet, top, mu_s_min);
        if !(inv_big_a > 0.0 && inv_big_a < 1.0) || last < 4.0 {
            return identity;
        }
        let x0 = 0.5 * (1.0 - inv_big_a) * last;
        let width = HORIZON_BAND_NODES * last / 38.0;
        let k = libm::round(x0).clamp(1.0, last - 1.0);
        let wide = libm::round(width * HORIZON_BAND_DENSITY);
        let (lo, hi) = (k - wide, k + wide);
        if x0 - width <= 0.0 || x0 + width >= last || lo < 1.0 || hi > last - 1.0 {
            return ([0.0, 0.0, x0, x0, last], [0.0, 0.0, k, k, last]);
        }
        (
            [0.0, x0 - width, x0, x0 + width, last],
            [0.0, lo, k, hi, last],
        )
    }

    /// The breakpoints in f32 (the runtime's, computed once at open).
    pub fn to_f32(&self) -> HorizonNodes<f32> {
        HorizonNodes {
            from: self.from.map(|v| v as f32),
            to: self.to.map(|v| v as f32),
            slope: self.slope.map(|v| v as f32),
        }
    }
}

/// Piecewise-linear from `from` to `to` (increasing breakpoints; pieces of
/// zero width are skipped), clamped to the ends: the inverse of
/// [`sun_horizon_rescale`] for the bake's node values.
fn piecewise(x: f64, from: &[f64; 5], to: &[f64; 5]) -> f64 {
    let mut out = to[0];
    for i in 0..4 {
        let w = from[i + 1] - from[i];
        if x > from[i] && w > 0.0 {
            let t = x - from[i];
            let t = if t < w { t } else { w };
            out = to[i] + t * ((to[i + 1] - to[i]) / w);
        }
    }
    out
}

/// The node coordinate on a [`SunHorizon`](crate::layout::AxisMapping::SunHorizon)
/// axis from the ground axis' coordinate `x_b` in [0, n − 1]
/// ([`HorizonNodes`]): the piece by three comparisons, then one
/// multiply-add (pieces of zero width are passed over: x_b beyond their
/// end counts them).
#[inline(always)]
pub fn sun_horizon_rescale<T: Real>(x_b: T, nodes: &HorizonNodes<T>) -> T {
    let f = &nodes.from;
    let i = (x_b > f[1]) as usize + (x_b > f[2]) as usize + (x_b > f[3]) as usize;
    nodes.to[i] + (x_b - f[i]) * nodes.slope[i]
}

/// Sun zenith cosine at node coordinate `x` of a
/// [`SunHorizon`](crate::layout::AxisMapping::SunHorizon) axis of `n`
/// nodes with a radius axis up to `r_max`, for a viewer at radius `r` (m;
/// planet and top radii m). An axis that stays above the horizon
/// (μ_s,min ≥ 0) is the ground's at every radius.
pub fn sun_horizon_value(
    n: u32,
    (planet, top): (f64, f64),
    (mu_s_min, r_max): (f64, f64),
    r: f64,
    x: f64,
) -> f64 {
    if !(mu_s_min < 0.0) {
        return sun_value(n, planet, top, mu_s_min, x);
    }
    let rho = max0((r - planet) * (r + planet)).sqrt();
    let nodes = HorizonNodes::new(n, planet, top, mu_s_min);
    let last = n.saturating_sub(1) as f64;
    let u = piecewise(x, &nodes.to, &nodes.from) / last;
    let knots = HorizonKnots::new(planet, top, mu_s_min, r_max);
    let a = knots.ground_u_inverse(rho, u);
    sun_cosine_from_fraction(planet, top, a)
}

/// Node coordinate of sun zenith cosine `mu_s` seen from radius `r` on a
/// [`SunHorizon`](crate::layout::AxisMapping::SunHorizon) axis of `n`
/// nodes with a radius axis up to `r_max` (the reference form, in f64;
/// queries compose [`HorizonKnots::ground_u`]
/// and [`sun_horizon_rescale`] with the knots and nodes made once).
pub fn sun_horizon_coord(
    n: u32,
    (planet, top): (f64, f64),
    (mu_s_min, r_max): (f64, f64),
    r: f64,
    mu_s: f64,
) -> f64 {
    if !(mu_s_min < 0.0) {
        return sun_coord(n, planet, top, mu_s_min, mu_s);
    }
    let rho = max0((r - planet) * (r + planet)).sqrt();
    let shell = Shell::<f64>::new(planet, top);
    let knots = HorizonKnots::new(planet, top, mu_s_min, r_max);
    let last = n.saturating_sub(1) as f64;
    let x_b = knots.ground_u(rho, sun_fraction(&shell, planet, mu_s)) * last;
    sun_horizon_rescale(x_b, &HorizonNodes::new(n, planet, top, mu_s_min))
}

/// Node coordinate on a radius axis of `n` nodes running up to r_max, from
/// ρ = √(r² − R²) and 1/√(r_max² − R²).
#[inline(always)]
pub fn radius_coord_from_rho<T: Real>(rho: T, inv_rho_max: T, n: u32) -> T {
    let one = T::from_f64(1.0);
    let x = rho * inv_rho_max;
    (if x < one { x } else { one }) * T::from_f64(n.saturating_sub(1) as f64)
}

/// Node coordinate on a linear cos φ axis of `n` nodes running from
/// cos φ = 1 (node 0, toward the sun's azimuth) to −1.
#[inline(always)]
pub fn cos_phi_coord<T: Real>(cos_phi: T, n: u32) -> T {
    let one = T::from_f64(1.0);
    clamp((one - cos_phi) * T::from_f64(0.5), T::from_f64(0.0), one)
        * T::from_f64(n.saturating_sub(1) as f64)
}

/// The node-coordinate scale of an [`AzimuthCore`](crate::layout::AxisMapping::AzimuthCore)
/// axis of `n` nodes whose core is `core` (its `lo`, the half angle's sine
/// c where the nodes turn from quadratic to linear in φ):
/// (n − 1)/(√(1 + c²) − c).
pub fn azimuth_core_scale(n: u32, core: f64) -> f64 {
    let core = core.clamp(0.0, 1.0);
    n.saturating_sub(1) as f64 / ((1.0 + core * core).sqrt() - core)
}

/// The `hi` of an [`AzimuthCore`](crate::layout::AxisMapping::AzimuthCore)
/// axis whose core (`lo`) is `core`: √(1 + c²), the coordinate w at φ = π.
pub fn azimuth_core_top(core: f64) -> f64 {
    (1.0 + core * core).sqrt()
}

/// Node coordinate of the view azimuth φ from the sun's (given as
/// `cos_phi`) on an [`AzimuthCore`](crate::layout::AxisMapping::AzimuthCore)
/// axis: (√(sin²(φ/2) + c²) − c) · `scale`, with sin²(φ/2) = (1 − cos φ)/2,
/// c = `core` and `core_sq` = c², `scale` from [`azimuth_core_scale`]. For
/// φ ≪ 2c it is (n − 1)(1 − cos φ)/(4c(√(1 + c²) − c)): quadratic in φ,
/// as the sky is about the sun's azimuth; for φ ≫ 2c it is linear in
/// sin(φ/2). One square root.
#[inline(always)]
pub fn azimuth_core_coord<T: Real>(cos_phi: T, core: T, core_sq: T, scale: T) -> T {
    let one = T::from_f64(1.0);
    let s2 = clamp((one - cos_phi) * T::from_f64(0.5), T::from_f64(0.0), one);
    ((s2 + core_sq).sqrt() - core) * scale
}

/// cos φ at node coordinate `x` of an [`AzimuthCore`](crate::layout::AxisMapping::AzimuthCore)
/// axis of `n` nodes with core `core` (the inverse of
/// [`azimuth_core_coord`]): w = c + x/scale, sin²(φ/2) = w² − c².
pub fn azimuth_core_value(n: u32, core: f64, x: f64) -> f64 {
    let core = core.clamp(0.0, 1.0);
    let w = core + x / azimuth_core_scale(n.max(2), core);
    1.0 - 2.0 * (w * w - core * core).clamp(0.0, 1.0)
}

/// Where a view ray of zenith cosine `mu` from radius `r` (in the shell;
/// ρ² = r² − R² and ρ given) falls on a horizon-split view axis: whether it
/// meets the ground, and its position within its half in [0, 1] (ground
/// half: 0 straight down, 1 grazing; sky half: 0 straight up, 1 grazing;
/// both uniform in the distance to where the ray ends). [`split_half_coord`]
/// turns it into a node coordinate.
#[inline(always)]
pub fn view_split_fraction<T: Real>(
    shell: &Shell<T>,
    planet: T,
    top: T,
    r: T,
    rho2: T,
    rho: T,
    mu: T,
) -> (bool, T) {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let mu = clamp(mu, -one, one);
    let r_mu = r * mu;
    let disc = r_mu * r_mu - rho2;
    if mu < zero && disc > zero {
        // Near root of the ground sphere, through its conjugate.
        let d = rho2 / (-r_mu + disc.sqrt());
        let (d_min, d_max) = (r - planet, rho);
        let x = if d_max > d_min {
            clamp((d - d_min) / (d_max - d_min), zero, one)
        } else {
            zero
        };
        (true, x)
    } else {
        let root = max0(disc + shell.h2).sqrt();
        let d = if mu > zero {
            max0(shell.h2 - rho2) / (r_mu + root)
        } else {
            root - r_mu
        };
        let (d_min, d_max) = (top - r, rho + shell.h);
        (false, clamp((d - d_min) / (d_max - d_min), zero, one))
    }
}

/// The node coordinate on a horizon-split axis of `n` nodes (even, ≥ 4)
/// of a position `x` within a half ([`view_split_fraction`]): ground rays
/// on nodes 0 to n/2 − 1, sky rays on n/2 to n − 1 (the sky half runs
/// from grazing at n/2 to straight up at n − 1).
#[inline(always)]
pub fn split_half_coord<T: Real>(n: u32, ground: bool, x: T) -> T {
    let half = n / 2;
    if ground {
        x * T::from_f64(half.saturating_sub(1) as f64)
    } else {
        T::from_f64(half as f64)
            + (T::from_f64(1.0) - x) * T::from_f64(n.saturating_sub(1 + half) as f64)
    }
}

/// The transmittance table's node coordinate on its
/// [`TransmittanceCosine`](crate::layout::AxisMapping::TransmittanceCosine)
/// axis of `n` nodes, for a ray from radius r (in the shell; r μ, ρ², ρ
/// given) that does not meet the ground: uniform in the distance to the
/// top between straight up and the horizon.
#[inline(always)]
pub fn transmittance_cosine_coord<T: Real>(
    shell: &Shell<T>,
    top: T,
    r: T,
    r_mu: T,
    rho2: T,
    rho: T,
    n: u32,
) -> T {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let d = distance_to_top_rmu(shell, r_mu, rho2);
    let (d_min, d_max) = (top - r, rho + shell.h);
    clamp((d - d_min) / (d_max - d_min), zero, one) * T::from_f64(n.saturating_sub(1) as f64)
}

/// Node coordinate on a [`DistanceQuadratic`](crate::layout::AxisMapping::DistanceQuadratic)
/// axis of `n` nodes from 0 to `d_max` (m): d = d_max u², so the coordinate
/// is √(d/d_max)(n − 1).
#[inline(always)]
pub fn distance_quadratic_coord<T: Real>(d: T, d_max: T, n: u32) -> T {
    clamp(d / d_max, T::from_f64(0.0), T::from_f64(1.0)).sqrt()
        * T::from_f64(n.saturating_sub(1) as f64)
}

/// The lane forms of the query forms, four ([`x4`]) and eight ([`x8`])
/// lanes wide through the `wide` crate (safe, no_std; one instruction per
/// square root where the target has it). Each lane computes exactly what
/// the scalar form computes for it: the same IEEE operations in the same
/// order, both branches evaluated and blended, NaN clamped to the low end
/// as in the scalar `clamp` (the test
/// `lane_forms_equal_the_scalar_forms_lane_by_lane` holds them to the
/// bit).
macro_rules! lane_forms {
    ($name:ident, $lanes:ty, $doc:literal) => {
        #[doc = $doc]
        pub mod $name {
            use super::Shell;
            use wide::{CmpGt, CmpLt};

            /// The lane type.
            pub type Lanes = $lanes;

            #[inline(always)]
            fn clamp(x: Lanes, lo: Lanes, hi: Lanes) -> Lanes {
                let high = x.cmp_gt(hi).blend(hi, x);
                x.cmp_gt(lo).blend(high, lo)
            }

            #[inline(always)]
            fn max0(x: Lanes) -> Lanes {
                let zero = Lanes::splat(0.0);
                x.cmp_gt(zero).blend(x, zero)
            }

            /// [`super::view_split_fraction`] per lane: the mask of the
            /// lanes whose rays meet the ground (all bits set) and each
            /// lane's position within its half.
            #[inline(always)]
            pub fn view_split_fraction(
                shell: &Shell<f32>,
                planet: f32,
                top: f32,
                r: f32,
                rho2: f32,
                rho: f32,
                mu: Lanes,
            ) -> (Lanes, Lanes) {
                let zero = Lanes::splat(0.0);
                let one = Lanes::splat(1.0);
                let mu = clamp(mu, -one, one);
                let (r, rho2, rho) = (Lanes::splat(r), Lanes::splat(rho2), Lanes::splat(rho));
                let r_mu = r * mu;
                let disc = r_mu * r_mu - rho2;
                let ground = mu.cmp_lt(zero) & disc.cmp_gt(zero);
                // The ground branch (its lanes only are kept).
                let d = rho2 / (-r_mu + disc.sqrt());
                let (d_min, d_max) = (r - Lanes::splat(planet), rho);
                let x_ground = d_max
                    .cmp_gt(d_min)
                    .blend(clamp((d - d_min) / (d_max - d_min), zero, one), zero);
                // The sky branch.
                let h2 = Lanes::splat(shell.h2);
                let root = max0(disc + h2).sqrt();
                let d = mu
                    .cmp_gt(zero)
                    .blend(max0(h2 - rho2) / (r_mu + root), root - r_mu);
                let (d_min, d_max) = (Lanes::splat(top) - r, rho + Lanes::splat(shell.h));
                let x_sky = clamp((d - d_min) / (d_max - d_min), zero, one);
                (ground, ground.blend(x_ground, x_sky))
            }

            /// [`super::split_position`] per lane.
            #[inline(always)]
            pub fn split_position(root: bool, x: Lanes) -> Lanes {
                if root { max0(x).sqrt() } else { x }
            }

            /// [`super::cos_phi_coord`] per lane.
            #[inline(always)]
            pub fn cos_phi_coord(cos_phi: Lanes, n: u32) -> Lanes {
                let one = Lanes::splat(1.0);
                clamp((one - cos_phi) * Lanes::splat(0.5), Lanes::splat(0.0), one)
                    * Lanes::splat(n.saturating_sub(1) as f32)
            }

            /// [`super::cosine_quadratic_coord`] per lane.
            #[inline(always)]
            pub fn cosine_quadratic_coord(n: u32, mu: Lanes) -> Lanes {
                let zero = Lanes::splat(0.0);
                let one = Lanes::splat(1.0);
                let mu = clamp(mu, -one, one);
                let u = mu.cmp_lt(zero).blend(-(-mu).sqrt(), mu.sqrt());
                clamp(
                    (u + one) * Lanes::splat((0.5 * n.saturating_sub(1) as f64) as f32),
                    zero,
                    Lanes::splat(n.saturating_sub(1) as f32),
                )
            }

            /// [`super::sun_fraction`] per lane (sun zenith cosines
            /// `mu_s`).
            #[inline(always)]
            pub fn sun_fraction(shell: &Shell<f32>, planet: f32, mu_s: Lanes) -> Lanes {
                let one = Lanes::splat(1.0);
                let mu_s = clamp(mu_s, -one, one);
                let r_mu = Lanes::splat(planet) * mu_s;
                let h2 = Lanes::splat(shell.h2);
                let root = (r_mu * r_mu + h2).sqrt();
                let d = mu_s
                    .cmp_gt(Lanes::splat(0.0))
                    .blend(h2 / (r_mu + root), root - r_mu);
                (d - Lanes::splat(shell.thickness)) * Lanes::splat(shell.inv_sun_span)
            }

            /// [`super::sun_coord_from_fraction`] per lane.
            #[inline(always)]
            pub fn sun_coord_from_fraction(a: Lanes, inv_big_a: f32, n: u32) -> Lanes {
                let one = Lanes::splat(1.0);
                let u = max0(one - a * Lanes::splat(inv_big_a)) / (one + a);
                clamp(u, Lanes::splat(0.0), one) * Lanes::splat(n.saturating_sub(1) as f32)
            }

            /// [`super::radius_coord_from_rho`] per lane.
            #[inline(always)]
            pub fn radius_coord_from_rho(rho: Lanes, inv_rho_max: f32, n: u32) -> Lanes {
                let one = Lanes::splat(1.0);
                let x = rho * Lanes::splat(inv_rho_max);
                x.cmp_lt(one).blend(x, one) * Lanes::splat(n.saturating_sub(1) as f32)
            }

            /// [`super::distance_to_top_rmu`] per lane.
            #[inline(always)]
            pub fn distance_to_top_rmu(shell: &Shell<f32>, r_mu: Lanes, rho2: Lanes) -> Lanes {
                let h2 = Lanes::splat(shell.h2);
                let root = max0(r_mu * r_mu + h2 - rho2).sqrt();
                r_mu.cmp_gt(Lanes::splat(0.0))
                    .blend(max0(h2 - rho2) / (r_mu + root), root - r_mu)
            }

            /// [`super::transmittance_cosine_coord`] per lane (each lane
            /// its own radius and ray).
            #[inline(always)]
            pub fn transmittance_cosine_coord(
                shell: &Shell<f32>,
                top: f32,
                (r, r_mu, rho2, rho): (Lanes, Lanes, Lanes, Lanes),
                n: u32,
            ) -> Lanes {
                let (zero, one) = (Lanes::splat(0.0), Lanes::splat(1.0));
                let d = distance_to_top_rmu(shell, r_mu, rho2);
                let (d_min, d_max) = (Lanes::splat(top) - r, rho + Lanes::splat(shell.h));
                clamp((d - d_min) / (d_max - d_min), zero, one)
                    * Lanes::splat(n.saturating_sub(1) as f32)
            }

            /// [`super::distance_quadratic_coord`] per lane.
            #[inline(always)]
            pub fn distance_quadratic_coord(d: Lanes, d_max: f32, n: u32) -> Lanes {
                clamp(
                    d / Lanes::splat(d_max),
                    Lanes::splat(0.0),
                    Lanes::splat(1.0),
                )
                .sqrt()
                    * Lanes::splat(n.saturating_sub(1) as f32)
            }
        }
    };
}

lane_forms!(x4, wide::f32x4, "Four-lane forms (`wide::f32x4`).");
lane_forms!(x8, wide::f32x8, "Eight-lane forms (`wide::f32x8`).");

#[cfg(test)]
mod tests {
    use super::*;
    const R: f64 = 6_360_000.0;
    const T: f64 = 6_460_000.0;

    #[test]
    fn radius_round_trip_and_ends() {
        for i in 0..32 {
            let r = radius_value(32, R, T, i as f64);
            assert!((radius_coord(32, R, T, r) - i as f64).abs() < 1e-9);
        }
        assert_eq!(radius_value(32, R, T, 0.0), R);
        assert!((radius_value(32, R, T, 31.0) - T).abs() < 1e-6);
        assert_eq!(radius_coord(32, R, T, f64::NAN), 0.0);
    }

    #[test]
    fn view_split_round_trip_keeps_halves() {
        let n = 128;
        for mapping in [
            AxisMapping::ViewCosineSplit,
            AxisMapping::ViewCosineSplitRoot,
        ] {
            for &r in &[R, R + 1.0, R + 1000.0, R + 30_000.0, T] {
                for j in 0..n {
                    let mu = view_split_value(n, mapping, R, T, r, j as f64);
                    let (x, ground) = view_split_coord(n, mapping, R, T, r, mu);
                    let want_ground = j < n / 2;
                    if r == R && want_ground {
                        // On the ground every downward ray has length 0.
                        assert!(ground && x == 0.0);
                        continue;
                    }
                    if j == n / 2 - 1 || j == n / 2 {
                        // Both grazing nodes hold the horizon cosine, and
                        // the tangent may land in either half. There the
                        // distance is √-singular in the discriminant: μ's
                        // last bit (10⁻¹⁹ at 1 m) moves (rμ)² by 10⁻⁹ m²
                        // and the distance by its root, 10⁻⁴·⁵ m: 10⁻⁶–10⁻⁵
                        // of a node.
                        assert!(
                            x >= (n / 2 - 1) as f64 - 1e-4 && x <= (n / 2) as f64 + 1e-4,
                            "r {r} j {j} mu {mu} x {x} ground {ground}"
                        );
                        continue;
                    }
                    assert_eq!(ground, want_ground, "r {r} j {j} mu {mu}");
                    assert!((x - j as f64).abs() < 1e-6, "{mapping:?} r {r} j {j}: {x}");
                }
            }
            // Straight up and down are the end nodes.
            let up = view_split_coord(n, mapping, R, T, R + 5000.0, 1.0).0;
            assert!((up - 127.0).abs() < 1e-9);
            assert!(view_split_coord(n, mapping, R, T, R + 5000.0, -1.0).0.abs() < 1e-9);
        }
    }

    /// What the square root is for: on a 48-node axis (24 per half) the
    /// widest interval of view angle, for viewers from the ground to 40 km
    /// looking up and from 10 to 100 km looking down, is under 21°, where
    /// the distance fraction itself left 47–65° (about the zenith) and
    /// 46–66° (above the nadir) in one interval; from 100 m and 1 km down it
    /// is under 2/3 of the fraction's (53° and 34° against 87° and 80°).
    /// The horizon's intervals stay under 1° (Bruneton's: 0.45°).
    #[test]
    fn root_split_spaces_nodes_in_angle() {
        let n = 48;
        // (The widest interval of a half, the one at the horizon.)
        let widest = |mapping, r: f64, ground: bool| {
            let angle = |j: u32| {
                view_split_value(n, mapping, R, T, r, j as f64)
                    .acos()
                    .to_degrees()
            };
            let first = if ground { 0 } else { n / 2 };
            let (mut most, mut horizon) = (0.0f64, 0.0);
            for j in first..first + n / 2 - 1 {
                let gap = (angle(j + 1) - angle(j)).abs();
                most = most.max(gap);
                if j + 1 == n / 2 - 1 || j == n / 2 {
                    horizon = gap;
                }
            }
            (most, horizon)
        };
        for (h, ground) in [
            (0.0, false),
            (1000.0, false),
            (10_000.0, false),
            (40_000.0, false),
            (100.0, true),
            (1000.0, true),
            (10_000.0, true),
            (40_000.0, true),
            (100_000.0, true),
        ] {
            let r = R + h;
            let (root, root_horizon) = widest(AxisMapping::ViewCosineSplitRoot, r, ground);
            let (linear, _) = widest(AxisMapping::ViewCosineSplit, r, ground);
            let bound = if !ground || h >= 10_000.0 {
                21.0
            } else {
                linear * 2.0 / 3.0
            };
            assert!(
                root < bound,
                "h {h} ground {ground}: {root}° ({linear}° linear)"
            );
            assert!(linear > 45.0, "h {h} ground {ground}: {linear}°");
            assert!(
                root_horizon < 1.0,
                "h {h} ground {ground}: {root_horizon}° at the horizon"
            );
        }
    }

    /// Mapping 13: its nodes below Bruneton's top interval are Bruneton's
    /// (an axis of n − 5 nodes), the zenith is the last node, the five
    /// added nodes lie inside that interval about evenly in the zenith
    /// angle, every node's cosine maps back onto it (f64 and the
    /// runtime's f32), and 0 added nodes is Bruneton's axis bit for bit.
    #[test]
    fn sun_zenith_axis_adds_nodes_inside_the_top_interval() {
        let (n, extra, mu_min) = (41u32, ZENITH_SUN_NODES, -0.309);
        let file = n - extra;
        let inv = sun_inverse_span(R, T, mu_min);
        let a_top = sun_top_fraction(inv, file);
        let shell = Shell::<f64>::new(R, T);
        let coord = |mu: f64| {
            let a = sun_fraction(&shell, R, mu);
            sun_zenith_coord_from_fraction(a, inv, a_top, n, extra)
        };
        let shell32 = Shell::<f32>::new(R, T);
        let coord32 = |mu: f64| {
            let a = sun_fraction(&shell32, R as f32, mu as f32);
            sun_zenith_coord_from_fraction(a, inv as f32, a_top as f32, n, extra)
        };
        for i in 0..file - 1 {
            let mu = sun_zenith_value(n, extra, R, T, mu_min, i as f64);
            assert_eq!(mu, sun_value(file, R, T, mu_min, i as f64), "node {i}");
        }
        assert_eq!(
            sun_zenith_value(n, extra, R, T, mu_min, (n - 1) as f64),
            1.0
        );
        let zenith = |i: u32| sun_zenith_value(n, extra, R, T, mu_min, i as f64).acos();
        let top = zenith(file - 2);
        assert!(top.to_degrees() > 35.0 && top.to_degrees() < 50.0, "{top}");
        for i in file - 2..n - 1 {
            let step = (zenith(i) - zenith(i + 1)).to_degrees();
            let even = top.to_degrees() / (extra + 1) as f64;
            assert!(
                (step - even).abs() < 0.25 * even,
                "interval {i}: {step:.2}°"
            );
        }
        for i in 0..n {
            let mu = sun_zenith_value(n, extra, R, T, mu_min, i as f64);
            assert!(
                (coord(mu) - i as f64).abs() < 1e-6,
                "node {i}: {}",
                coord(mu)
            );
            assert!(
                (coord32(mu) - i as f32).abs() < 2e-3,
                "node {i} in f32: {}",
                coord32(mu)
            );
        }
        // Monotone, and Bruneton's for no added nodes.
        let mut last = -1.0;
        for k in 0..=2000 {
            let mu = mu_min + (1.0 - mu_min) * k as f64 / 2000.0;
            let x = coord(mu);
            assert!(x >= last, "{mu}: {x} < {last}");
            last = x;
            let a = sun_fraction(&shell, R, mu);
            assert_eq!(
                sun_zenith_coord_from_fraction(a, inv, sun_top_fraction(inv, n), n, 0),
                sun_coord_from_fraction(a, inv, n)
            );
        }
    }

    #[test]
    fn sun_round_trip_and_ends() {
        let mu_min = -0.2;
        for i in 0..32 {
            let mu = sun_value(32, R, T, mu_min, i as f64);
            assert!(
                (sun_coord(32, R, T, mu_min, mu) - i as f64).abs() < 1e-6,
                "{i} {mu}"
            );
        }
        assert!((sun_value(32, R, T, mu_min, 0.0) - mu_min).abs() < 1e-9);
        assert!((sun_value(32, R, T, mu_min, 31.0) - 1.0).abs() < 1e-9);
    }

    /// The horizon-relative sun axis: its nodes round-trip at every
    /// radius, its ends stay at μ_s,min and the zenith, it increases, and
    /// each radius's own horizon (the sun grazing the planet) is one node,
    /// the one nearest the ground horizon's coordinate on the ground's
    /// axis.
    #[test]
    fn sun_horizon_round_trips_and_follows_each_horizon() {
        let mu_min = -0.309;
        let n = 39;
        let ranges = (mu_min, T);
        let knots = HorizonKnots::new(R, T, mu_min, T);
        let rho_max = ((T - R) * (T + R)).sqrt();
        // The knot samples are the horizon's; between them within the
        // doc's 3.1·10⁻⁵ in μ_s.
        for h in (0..=1000).map(|i| i as f64 * 100.0) {
            let r = R + h;
            let rho = ((r - R) * (r + R)).sqrt();
            let horizon = -(rho / r) + HORIZON_MARGIN_COS;
            let at_sample = (rho / rho_max * HORIZON_KNOT_SEGMENTS as f64).fract() == 0.0;
            let mu_k = sun_cosine_from_fraction(R, T, knots.knot_a(rho));
            let slack = if at_sample { 1e-12 } else { 3.1e-5 };
            assert!((mu_k - horizon).abs() < slack, "{h}: {mu_k} {horizon}");
        }
        for h in [0.0, 1_000.0, 10_000.0, 40_000.0, 99_000.0] {
            let r = R + h;
            for i in 0..n {
                let mu = sun_horizon_value(n, (R, T), ranges, r, i as f64);
                let x = sun_horizon_coord(n, (R, T), ranges, r, mu);
                assert!((x - i as f64).abs() < 1e-6, "{h} {i} {mu} {x}");
            }
            let ends = [0.0, (n - 1) as f64].map(|x| sun_horizon_value(n, (R, T), ranges, r, x));
            assert!((ends[0] - mu_min).abs() < 1e-9 && (ends[1] - 1.0).abs() < 1e-9);
            let rho = ((r - R) * (r + R)).sqrt();
            let knot = sun_cosine_from_fraction(R, T, knots.knot_a(rho));
            let at_ground = sun_coord(n, R, T, mu_min, 0.0);
            let here = sun_horizon_coord(n, (R, T), ranges, r, knot);
            let nodes = HorizonNodes::new(n, R, T, mu_min);
            let (x0, k) = (nodes.from[2], nodes.to[2]);
            assert!((x0 - at_ground).abs() < 1e-9 && (k - x0).abs() <= 0.5);
            assert!(nodes.to.iter().all(|t| t.fract() == 0.0), "{nodes:?}");
            assert!(
                (here - k).abs() < 1e-6,
                "{h}: the knot at {here}, not node {k}"
            );
            // Increasing in μ_s across the knot.
            let mut last = -1.0;
            for k in 0..=400 {
                let mu = mu_min + (1.0 - mu_min) * k as f64 / 400.0;
                let x = sun_horizon_coord(n, (R, T), ranges, r, mu);
                assert!(x > last, "{h} {mu}");
                last = x;
            }
        }
        // An axis that stays above the horizon is the ground's everywhere.
        let r = R + 20_000.0;
        for mu in [0.0, 0.1, 0.5, 1.0] {
            let a = sun_horizon_coord(n, (R, T), (0.0, T), r, mu);
            assert!((a - sun_coord(n, R, T, 0.0, mu)).abs() < 1e-9);
        }
        // The query form in f32 (as the runtime composes it) agrees.
        let nodes = HorizonNodes::new(n, R, T, mu_min).to_f32();
        let knots = knots.to_f32();
        let shell = Shell::<f32>::new(R, T);
        for (h, mu) in [
            (0.0, -0.2),
            (10_000.0, -0.05),
            (40_000.0, 0.01),
            (5_000.0, 0.7),
            (99_000.0, -0.17),
        ] {
            let r = R + h;
            let rho = ((r - R) * (r + R)).sqrt() as f32;
            let u = knots.ground_u(rho, sun_fraction(&shell, R as f32, mu as f32));
            let x_b = u * (n - 1) as f32;
            let x = sun_horizon_rescale(x_b, &nodes);
            let want = sun_horizon_coord(n, (R, T), ranges, r, mu);
            assert!((x as f64 - want).abs() < 2e-3, "{h} {mu}: {x} {want}");
        }
    }

    #[test]
    fn transmittance_round_trip() {
        for &r in &[R, R + 2000.0, T - 1.0] {
            for i in 0..64 {
                let mu = transmittance_mu_value(64, R, T, r, i as f64);
                assert!((transmittance_mu_coord(64, R, T, r, mu) - i as f64).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn shadow_round_trips() {
        let n = 129;
        assert_eq!(shadow_radius_value(n, R, T, 64.0), R);
        for i in 0..n {
            let rc = shadow_radius_value(n, R, T, i as f64);
            assert!((shadow_radius_coord(n, R, T, rc) - i as f64).abs() < 1e-6);
            if i == n - 1 {
                continue; // rc = top: the chord is a single point
            }
            for j in 0..n {
                match shadow_height_value(n, R, T, rc, j as f64) {
                    None => assert!(rc < R && j < 64),
                    Some(z) => {
                        let x = shadow_height_coord(n, R, T, rc, z);
                        // v = 0 (the chord's lowest point, or the ground) is
                        // approached from both signs.
                        assert!((x - j as f64).abs() < 1e-5 || (j == 64), "i {i} j {j}: {x}");
                    }
                }
            }
        }
    }

    #[test]
    fn cosine_quadratic_round_trip() {
        for i in 0..17 {
            let mu = cosine_quadratic_value(17, i as f64);
            assert!((cosine_quadratic_coord(17, mu) - i as f64).abs() < 1e-9);
        }
        assert_eq!(cosine_quadratic_value(17, 8.0), 0.0);
    }

    #[test]
    fn f32_matches_f64() {
        for mapping in [
            AxisMapping::ViewCosineSplit,
            AxisMapping::ViewCosineSplitRoot,
        ] {
            for mu in [0.1, 0.99, -0.5, -0.999] {
                let (rf, tf) = (R as f32, T as f32);
                let (a, ga) =
                    view_split_coord(128u32, mapping, rf, tf, (R + 1500.0) as f32, mu as f32);
                let (b, gb) = view_split_coord(128u32, mapping, R, T, R + 1500.0, mu);
                assert_eq!(ga, gb);
                assert!((a as f64 - b).abs() < 1e-2, "{mapping:?} μ {mu}: {a} {b}");
            }
        }
    }

    /// The lane forms give, lane by lane, the scalar forms' bits (the split
    /// view axis, cos φ, the cosine- and distance-quadratic axes, the sun
    /// axis's fraction and coordinate, the radius axis, the transmittance
    /// cosine): over radii from the ground to the top, cosines across the sphere
    /// crowded at each radius' horizon (where the split view axis changes
    /// half), the ends, ±0, NaN and values outside [−1, 1], four and eight
    /// lanes wide.
    #[test]
    fn lane_forms_equal_the_scalar_forms_lane_by_lane() {
        let shell = Shell::<f32>::new(R, T);
        let (rg, top) = (R as f32, T as f32);
        // A sun axis down to 10° below the horizon, a radius axis to 20 km.
        let inv_a = sun_inverse_span(R, T, -(10f64.to_radians().sin())) as f32;
        let inv_rho = (1.0 / (((R + 20_000.0) * (R + 20_000.0)) - R * R).sqrt()) as f32;
        for &r in &[R, R + 0.5, R + 1.0, R + 1000.0, R + 30_000.0, T - 1.0, T] {
            let r = r as f32;
            let rho2 = ((r - rg) * (r + rg)).max(0.0);
            let rho = rho2.sqrt();
            let horizon = -rho / r;
            // 401 across the sphere and beyond, 7 special values, 41 about
            // the horizon, padded to whole eights (no_std: a fixed array).
            let mut all = [0.5f32; 456];
            for (k, v) in all.iter_mut().take(401).enumerate() {
                *v = -1.2 + 2.4 * k as f32 / 400.0;
            }
            let special = [
                0.0,
                -0.0,
                1.0,
                -1.0,
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
            ];
            all[401..408].copy_from_slice(&special);
            for k in 0..41 {
                all[408 + k] = horizon + (k as f32 - 20.0) * 1e-7 * horizon.abs().max(1e-3);
            }
            for chunk in all.chunks_exact(8) {
                let mu8 = wide::f32x8::new(chunk.try_into().unwrap());
                let (g8, x8v) = x8::view_split_fraction(&shell, rg, top, r, rho2, rho, mu8);
                let (g8, x8v) = (g8.to_array(), x8v.to_array());
                let cp8 = x8::cos_phi_coord(mu8, 8).to_array();
                let cq8 = x8::cosine_quadratic_coord(16, mu8).to_array();
                let dq8 =
                    x8::distance_quadratic_coord(mu8 * wide::f32x8::splat(1e5), 1e5, 12).to_array();
                let sf8v = x8::sun_fraction(&shell, rg, mu8);
                let sf8 = sf8v.to_array();
                let sc8 = x8::sun_coord_from_fraction(sf8v, inv_a, 24).to_array();
                let rho8 = (mu8 + wide::f32x8::splat(1.2)) * wide::f32x8::splat(6e5);
                let rc8 = x8::radius_coord_from_rho(rho8, inv_rho, 16).to_array();
                let s8 = wide::f32x8::splat;
                let ray8 = (s8(r), s8(r) * mu8, s8(rho2), s8(rho));
                let tc8 = x8::transmittance_cosine_coord(&shell, top, ray8, 32).to_array();
                for half in 0..2 {
                    let four: [f32; 4] = chunk[4 * half..4 * half + 4].try_into().unwrap();
                    let mu4 = wide::f32x4::new(four);
                    let (g4, x4v) = x4::view_split_fraction(&shell, rg, top, r, rho2, rho, mu4);
                    let (g4, x4v) = (g4.to_array(), x4v.to_array());
                    let cp4 = x4::cos_phi_coord(mu4, 8).to_array();
                    let cq4 = x4::cosine_quadratic_coord(16, mu4).to_array();
                    let sf4v = x4::sun_fraction(&shell, rg, mu4);
                    let sf4 = sf4v.to_array();
                    let sc4 = x4::sun_coord_from_fraction(sf4v, inv_a, 24).to_array();
                    let rho4 = (mu4 + wide::f32x4::splat(1.2)) * wide::f32x4::splat(6e5);
                    let rc4 = x4::radius_coord_from_rho(rho4, inv_rho, 16).to_array();
                    let s4 = wide::f32x4::splat;
                    let ray4 = (s4(r), s4(r) * mu4, s4(rho2), s4(rho));
                    let tc4 = x4::transmittance_cosine_coord(&shell, top, ray4, 32).to_array();
                    for l in 0..4 {
                        let mu = four[l];
                        let (ground, x) = view_split_fraction(&shell, rg, top, r, rho2, rho, mu);
                        let k = 4 * half + l;
                        let lane_ground = g4[l].to_bits() != 0;
                        assert_eq!(lane_ground, ground, "r {r} μ {mu}");
                        assert_eq!(g8[k].to_bits() != 0, ground, "r {r} μ {mu} (8 lanes)");
                        assert_eq!(
                            x4v[l].to_bits(),
                            x.to_bits(),
                            "r {r} μ {mu}: {} vs {x}",
                            x4v[l]
                        );
                        assert_eq!(x8v[k].to_bits(), x.to_bits(), "r {r} μ {mu} (8 lanes)");
                        let cp = cos_phi_coord(mu, 8);
                        assert_eq!(cp4[l].to_bits(), cp.to_bits(), "cos φ {mu}");
                        assert_eq!(cp8[k].to_bits(), cp.to_bits(), "cos φ {mu} (8 lanes)");
                        let cq = cosine_quadratic_coord(16, mu);
                        assert_eq!(cq4[l].to_bits(), cq.to_bits(), "cosine quadratic {mu}");
                        assert_eq!(cq8[k].to_bits(), cq.to_bits(), "cosine quadratic {mu} (8)");
                        let dq = distance_quadratic_coord(mu * 1e5, 1e5, 12);
                        assert_eq!(dq8[k].to_bits(), dq.to_bits(), "distance {mu}");
                        // The sun axis at μ_s = μ, the radius axis at
                        // ρ = (μ + 1.2) · 600 km, the transmittance
                        // cosine of this ray.
                        let sf = sun_fraction(&shell, rg, mu);
                        assert_eq!(sf4[l].to_bits(), sf.to_bits(), "sun fraction {mu}");
                        assert_eq!(sf8[k].to_bits(), sf.to_bits(), "sun fraction {mu} (8)");
                        let sc = sun_coord_from_fraction(sf, inv_a, 24);
                        assert_eq!(sc4[l].to_bits(), sc.to_bits(), "sun coordinate {mu}");
                        assert_eq!(sc8[k].to_bits(), sc.to_bits(), "sun coordinate {mu} (8)");
                        let rc = radius_coord_from_rho((mu + 1.2) * 6e5, inv_rho, 16);
                        assert_eq!(rc4[l].to_bits(), rc.to_bits(), "radius {mu}");
                        assert_eq!(rc8[k].to_bits(), rc.to_bits(), "radius {mu} (8)");
                        let tc = transmittance_cosine_coord(&shell, top, r, r * mu, rho2, rho, 32);
                        assert_eq!(tc4[l].to_bits(), tc.to_bits(), "transmittance {mu}");
                        assert_eq!(tc8[k].to_bits(), tc.to_bits(), "transmittance {mu} (8)");
                    }
                }
            }
        }
    }

    /// The query forms (what the runtime calls, with the shell's constants
    /// computed once) hit every node of the value forms' inverses, are
    /// monotone along each axis (the split view axis within each half),
    /// and in f32 (constants from f64, as the
    /// runtime opens a file) stay within a small fraction of a node of f64.
    #[test]
    fn query_forms_round_trip_are_monotone_and_hold_in_f32() {
        let shell = Shell::<f64>::new(R, T);
        let shell32 = Shell::<f32>::new(R, T);
        // Sun axis, down to 10° below the horizon.
        let (n, mu_min) = (32, -(10f64.to_radians().sin()));
        let inv = sun_inverse_span(R, T, mu_min);
        let mut last = -1.0;
        for i in 0..n {
            let mu_s = sun_value(n, R, T, mu_min, i as f64);
            let x = sun_coord_from_fraction(sun_fraction(&shell, R, mu_s), inv, n);
            assert!((x - i as f64).abs() < 1e-9, "sun node {i}: {x}");
            let x32 = sun_coord_from_fraction(
                sun_fraction(&shell32, R as f32, mu_s as f32),
                inv as f32,
                n,
            );
            assert!((x32 as f64 - x).abs() < 2e-3, "sun node {i} in f32: {x32}");
            assert!(x > last);
            last = x;
        }
        // Radius and azimuth axes.
        let inv_h = 1.0 / shell.h;
        for i in 0..24 {
            let r = radius_value(24, R, T, i as f64);
            let rho = ((r - R) * (r + R)).max(0.0).sqrt();
            assert!((radius_coord_from_rho(rho, inv_h, 24) - i as f64).abs() < 1e-9);
            let cos_phi = 1.0 - 2.0 * i as f64 / 23.0;
            assert!((cos_phi_coord(cos_phi, 24) - i as f64).abs() < 1e-9);
            let core = (5f64).to_radians().sin();
            let (c32, scale) = (core as f32, azimuth_core_scale(8, core));
            let half = azimuth_core_value(8, core, i as f64 / 23.0 * 7.0);
            let x = azimuth_core_coord(half, core, core * core, scale);
            assert!((x - i as f64 / 23.0 * 7.0).abs() < 1e-9, "azimuth {i}: {x}");
            let x32 = azimuth_core_coord(half as f32, c32, c32 * c32, scale as f32);
            assert!((x32 as f64 - x).abs() < 1e-5, "azimuth {i} in f32: {x32}");
        }
        // The azimuth's core axis, c = sin 5°: node 1 of 8 is 23.1° from
        // the sun's azimuth, the last interval from 120.6° to 180°; within
        // the first interval the coordinate is quadratic in φ (the
        // interpolation exact for a sky a − bφ²) near φ = 0. With c = 0 it
        // is uniform in sin(φ/2).
        let core = (5f64).to_radians().sin();
        let degrees = |c: f64, x: f64| azimuth_core_value(8, c, x).acos().to_degrees();
        assert!(
            (degrees(core, 1.0) - 23.07).abs() < 0.01,
            "{}",
            degrees(core, 1.0)
        );
        assert!(
            (degrees(core, 6.0) - 120.57).abs() < 0.01,
            "{}",
            degrees(core, 6.0)
        );
        assert!((degrees(core, 7.0) - 180.0).abs() < 1e-3);
        assert!(
            (degrees(0.0, 1.0) - 16.43).abs() < 0.01,
            "{}",
            degrees(0.0, 1.0)
        );
        let scale = azimuth_core_scale(8, core);
        let x_at = |deg: f64| azimuth_core_coord(deg.to_radians().cos(), core, core * core, scale);
        let ratio = x_at(1.0) / x_at(0.5);
        assert!(
            (ratio - 4.0).abs() < 0.01,
            "quadratic near the sun's azimuth: {ratio}"
        );
        assert!((azimuth_core_top(core) - (1.0 + core * core).sqrt()).abs() < 1e-15);
        // The split view axis and the transmittance axis at several radii:
        // nodes round trip, coordinates grow with μ within each half.
        for &r in &[R + 1.0, R + 1000.0, R + 30_000.0, T - 1.0] {
            let rho2 = (r - R) * (r + R);
            let rho = rho2.sqrt();
            let nv = 96;
            for j in (1..nv / 2 - 1).chain(nv / 2 + 1..nv) {
                let mu = view_split_value(nv, AxisMapping::ViewCosineSplit, R, T, r, j as f64);
                let (ground, x) = view_split_fraction(&shell, R, T, r, rho2, rho, mu);
                assert_eq!(ground, j < nv / 2, "r {r} node {j}");
                let c = split_half_coord(nv, ground, x);
                assert!((c - j as f64).abs() < 1e-6, "r {r} node {j}: {c}");
                let (g32, x32) = view_split_fraction(
                    &shell32,
                    R as f32,
                    T as f32,
                    r as f32,
                    rho2 as f32,
                    rho as f32,
                    mu as f32,
                );
                if g32 == ground {
                    let c32 = split_half_coord(nv, g32, x32) as f64;
                    assert!((c32 - c).abs() < 0.05, "r {r} node {j} in f32: {c32}");
                }
            }
            let nt = 64;
            for j in 0..nt {
                let mu = transmittance_mu_value(nt, R, T, r, j as f64);
                let c = transmittance_cosine_coord(&shell, T, r, r * mu, rho2, rho, nt);
                assert!(
                    (c - j as f64).abs() < 1e-6,
                    "r {r} transmittance node {j}: {c}"
                );
            }
            let (mut last_ground, mut last_sky) = (-1.0, -1.0);
            for k in 0..=2000 {
                let mu = -1.0 + k as f64 / 1000.0;
                let (ground, x) = view_split_fraction(&shell, R, T, r, rho2, rho, mu);
                let c = split_half_coord(nv, ground, x);
                let last = if ground {
                    &mut last_ground
                } else {
                    &mut last_sky
                };
                assert!(c >= *last, "r {r} μ {mu}: {c} after {last}");
                *last = c;
            }
        }
    }
}

/// The end-altitude bounds (h_lo, h_hi), m, of a
/// segment-end axis (of a
/// [`SegmentDepth`](crate::layout::SectionKind::SegmentDepth) section) for a camera
/// at altitude `h` (m) above a planet of radius `planet` and a segment of
/// length `d` (m). Altitude differences only: exact enough in f32.
#[inline]
pub fn segment_end_bounds<T: Real>(planet: T, h: T, d: T) -> (T, T) {
    let zero = T::from_f64(0.0);
    let h = max0(h);
    let d = max0(d);
    // ρ = √(r² − R²) = √(h (2R + h)): the distance to the horizon.
    let rho = (h * (T::from_f64(2.0) * planet + h)).sqrt();
    let lo = if d > rho {
        let e = d - rho;
        // √(R² + e²) − R through its conjugate.
        e * e / ((planet * planet + e * e).sqrt() + planet)
    } else {
        zero
    };
    (lo, h + d)
}

/// Node coordinate of a segment's end altitude `h_end` (m) on a
/// segment-end axis (of a
/// [`SegmentDepth`](crate::layout::SectionKind::SegmentDepth) section) with `n`
/// nodes, camera altitude `h`, length `d`.
#[inline]
pub fn segment_end_coord<T: Real>(n: u32, planet: T, h: T, d: T, h_end: T) -> T {
    segment_end_fraction(planet, h, d, h_end) * T::from_f64((n.max(2) - 1) as f64)
}

/// Where the end altitude `h_end` (m) lies on a segment-end axis as a
/// fraction u in [0, 1] of its nodes' span ([`segment_end_coord`] is u
/// times the node count less one): camera altitude `h`, length `d`. Two
/// tables on the same camera altitude and length share it.
#[inline]
pub fn segment_end_fraction<T: Real>(planet: T, h: T, d: T, h_end: T) -> T {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let (lo, hi) = segment_end_bounds(planet, h, d);
    let u2 = if hi > lo {
        clamp((h_end - lo) / (hi - lo), zero, one)
    } else {
        zero
    };
    u2.sqrt()
}

/// End altitude (m) at node coordinate `x` of a segment-end axis.
pub fn segment_end_value(n: u32, planet: f64, h: f64, d: f64, x: f64) -> f64 {
    let (lo, hi) = segment_end_bounds(planet, h, d);
    let u = x / (n.max(2) - 1) as f64;
    lo + (hi - lo) * u * u
}

/// The zenith cosine at the camera (altitude `h`) of the segment of length
/// `d` > 0 that ends at altitude `h_end`: from r_q² = r² + d² + 2 r d μ.
pub fn segment_mu(planet: f64, h: f64, d: f64, h_end: f64) -> f64 {
    let r = planet + h;
    // r_q² − r² = (h_end − h)(2R + h_end + h).
    let dr2 = (h_end - h) * (2.0 * planet + h_end + h);
    ((dr2 - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
}

#[cfg(test)]
mod segment_tests {
    use super::*;

    #[test]
    fn segment_end_axis_round_trips_and_reaches_the_ground() {
        let planet = 6_360_000.0f64;
        for &(h, d) in &[
            (1000.0, 5000.0),
            (1000.0, 200_000.0),
            (4000.0, 60_000.0),
            (10.0, 1.0),
        ] {
            for i in 0..16 {
                let x = i as f64;
                let he = segment_end_value(16, planet, h, d, x);
                let back = segment_end_coord(16, planet, h, d, he);
                assert!((back - x).abs() < 1e-6, "{h} {d} {x}: {back}");
                // The end altitude is what the segment's direction gives.
                let mu = segment_mu(planet, h, d, he);
                let r = planet + h;
                let rq = (r * r + d * d + 2.0 * r * d * mu).sqrt();
                if mu > -1.0 && mu < 1.0 {
                    assert!((rq - planet - he).abs() < 1e-3 * (1.0 + he), "{rq} {he}");
                }
            }
            let (lo, _) = segment_end_bounds(planet, h, d);
            let rho = (h * (2.0 * planet + h)).sqrt();
            assert_eq!(lo == 0.0, d <= rho);
        }
    }
}
