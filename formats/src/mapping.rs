//! Table parameterisations: each maps a physical coordinate to a continuous
//! node coordinate in [0, n − 1] and back. Written once here for the bake
//! (f64) and the runtime (f32); every inverse is exact and tested.
//!
//! Units: radii and distances in metres, cosines dimensionless. `r` is the
//! distance from the planet centre, `planet`/`top` the ground and top radii.
//! All functions clamp out-of-range inputs to the table's domain and map
//! NaN to the first node (NaN-safe comparisons `!(x > lo)`).

use crate::Real;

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

/// Where a view ray falls on a [`ViewCosineSplit`](crate::layout::AxisMapping::ViewCosineSplit)
/// axis with `n` nodes (even, ≥ 4): nodes `0..n/2` are rays that hit the
/// ground (node 0 straight down, node n/2 − 1 grazing the horizon), nodes
/// `n/2..n` rays that do not (node n/2 grazing, node n − 1 straight up).
/// Returns the node coordinate and whether the ray hits the ground; the
/// caller interpolates within that half only.
#[inline]
pub fn view_split_coord<T: Real>(n: u32, planet: T, top: T, r: T, mu: T) -> (T, bool) {
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let r = clamp(r, planet, top);
    let mu = clamp(mu, -one, one);
    let half = n / 2;
    let h = (top * top - planet * planet).sqrt();
    let rho = max0(r * r - planet * planet).sqrt();
    let r_mu = r * mu;
    let disc = r_mu * r_mu - r * r + planet * planet;
    if mu < zero && disc > zero {
        let d = -r_mu - max0(disc).sqrt();
        let d_min = r - planet;
        let d_max = rho;
        let x = if d_max > d_min {
            clamp((d - d_min) / (d_max - d_min), zero, one)
        } else {
            zero
        };
        (x * T::from_f64((half - 1) as f64), true)
    } else {
        let d = -r_mu + max0(disc + h * h).sqrt();
        let d_min = top - r;
        let d_max = rho + h;
        let x = clamp((d - d_min) / (d_max - d_min), zero, one);
        (
            T::from_f64(half as f64) + (one - x) * T::from_f64((n - 1 - half) as f64),
            false,
        )
    }
}

/// View zenith cosine at node `j` of a horizon-split axis at radius `r`.
/// Ground nodes give rays that hit the ground, sky nodes rays that do not
/// (the grazing nodes give the horizon cosine, on the side their half
/// belongs to).
pub fn view_split_value(n: u32, planet: f64, top: f64, r: f64, j: f64) -> f64 {
    let half = (n / 2) as f64;
    let h = (top * top - planet * planet).sqrt();
    let r = r.clamp(planet, top);
    let rho = (r * r - planet * planet).max(0.0).sqrt();
    if j < half {
        let x = j / (half - 1.0);
        let (d_min, d_max) = (r - planet, rho);
        let d = d_min + x * (d_max - d_min);
        if d == 0.0 {
            -1.0
        } else {
            (-(rho * rho + d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
        }
    } else {
        let x = 1.0 - (j - half) / (n as f64 - 1.0 - half);
        let (d_min, d_max) = (top - r, rho + h);
        let d = d_min + x * (d_max - d_min);
        if d == 0.0 {
            1.0
        } else {
            ((h * h - rho * rho - d * d) / (2.0 * r * d)).clamp(-1.0, 1.0)
        }
    }
}

/// The ray at node `j` of a horizon-split axis at radius `r`: its zenith
/// cosine, its length to where it ends (m) and whether it ends on the
/// ground. Ground nodes end on the ground even at the grazing node (where
/// the length is the tangent distance).
pub fn view_split_ray(n: u32, planet: f64, top: f64, r: f64, j: u32) -> (f64, f64, bool) {
    let half = n / 2;
    let h = (top * top - planet * planet).sqrt();
    let r = r.clamp(planet, top);
    let rho = (r * r - planet * planet).max(0.0).sqrt();
    let mu = view_split_value(n, planet, top, r, j as f64);
    if j < half {
        let x = j as f64 / (half - 1) as f64;
        (mu, (r - planet) + x * (rho - (r - planet)), true)
    } else {
        let x = 1.0 - (j - half) as f64 / (n - 1 - half) as f64;
        (mu, (top - r) + x * (rho + h - (top - r)), false)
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
    let one = T::from_f64(1.0);
    let mu_s = clamp(mu_s, mu_s_min, one);
    let h = (top * top - planet * planet).sqrt();
    let d_min = top - planet;
    let d_max = h;
    let d = distance_to_top(planet, mu_s, top);
    let a = (d - d_min) / (d_max - d_min);
    let big_d = distance_to_top(planet, mu_s_min, top);
    let big_a = (big_d - d_min) / (d_max - d_min);
    let u = max0(one - a / big_a) / (one + a);
    clamp(u, T::from_f64(0.0), one) * T::from_f64((n - 1) as f64)
}

/// Sun zenith cosine at node coordinate `x` of a sun axis.
pub fn sun_value(n: u32, planet: f64, top: f64, mu_s_min: f64, x: f64) -> f64 {
    let u = x / (n - 1) as f64;
    let h = (top * top - planet * planet).sqrt();
    let d_min = top - planet;
    let d_max = h;
    let big_d = distance_to_top(planet, mu_s_min, top);
    let big_a = (big_d - d_min) / (d_max - d_min);
    let a = (big_a - u * big_a) / (1.0 + u * big_a);
    let d = d_min + a.min(big_a) * (d_max - d_min);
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
        for &r in &[R, R + 1.0, R + 1000.0, R + 30_000.0, T] {
            for j in 0..n {
                let mu = view_split_value(n, R, T, r, j as f64);
                let (x, ground) = view_split_coord(n, R, T, r, mu);
                let want_ground = j < n / 2;
                if r == R && want_ground {
                    // On the ground every downward ray has length 0.
                    assert!(ground && x == 0.0);
                    continue;
                }
                if j == n / 2 - 1 || j == n / 2 {
                    // Both grazing nodes hold the horizon cosine; the exact
                    // tangent counts as not hitting (as in `geometry`).
                    assert!(x >= (n / 2 - 1) as f64 - 1e-6 && x <= (n / 2) as f64 + 1e-6);
                    continue;
                }
                assert_eq!(ground, want_ground, "r {r} j {j} mu {mu}");
                assert!((x - j as f64).abs() < 1e-6, "r {r} j {j}: {x}");
            }
        }
        // Straight up and down are the end nodes.
        assert!((view_split_coord(n, R, T, R + 5000.0, 1.0).0 - 127.0).abs() < 1e-9);
        assert!(view_split_coord(n, R, T, R + 5000.0, -1.0).0.abs() < 1e-9);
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
        let (a, ga) = view_split_coord(128u32, R as f32, T as f32, (R + 1500.0) as f32, 0.1f32);
        let (b, gb) = view_split_coord(128u32, R, T, R + 1500.0, 0.1);
        assert_eq!(ga, gb);
        assert!((a as f64 - b).abs() < 1e-2);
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
    let zero = T::from_f64(0.0);
    let one = T::from_f64(1.0);
    let (lo, hi) = segment_end_bounds(planet, h, d);
    let u2 = if hi > lo {
        clamp((h_end - lo) / (hi - lo), zero, one)
    } else {
        zero
    };
    u2.sqrt() * T::from_f64((n.max(2) - 1) as f64)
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
