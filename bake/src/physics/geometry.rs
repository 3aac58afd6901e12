//! Ray geometry in the spherical shell, planet-centred frame, metres.
//!
//! All formulas avoid the cancellations of the textbook quadratic: the
//! product of the roots `c = r² − R²` is computed as `(r − R)(r + R)` and the
//! smaller root as `c / (larger root)`, so rays from a viewer exactly on the
//! ground or at the top, and grazing rays, give exact zeros and no spurious
//! negative distances.

use glam::DVec3;

/// Distance from a point at radius `r` (m, `r ≤ radius`) along a direction
/// whose cosine with the local zenith is `mu` to where the ray leaves the
/// sphere of radius `radius` (m). Always ≥ 0.
#[inline]
pub fn distance_to_sphere_exit(r: f64, mu: f64, radius: f64) -> f64 {
    let inside = ((radius - r) * (radius + r)).max(0.0); // R² − r² ≥ 0
    let disc = (r * mu) * (r * mu) + inside;
    let root = disc.sqrt();
    if mu <= 0.0 {
        -r * mu + root
    } else {
        inside / (r * mu + root)
    }
}

/// Distance from a point at radius `r` (m, `r ≥ radius`) along a direction
/// with zenith cosine `mu` to where the ray first meets the sphere of radius
/// `radius` (m), or `None` if it misses (or only grazes) it. A ray leaving a
/// point exactly on the sphere hits it at distance 0 only if it points
/// strictly inward (`mu < 0`).
#[inline]
pub fn distance_to_sphere_entry(r: f64, mu: f64, radius: f64) -> Option<f64> {
    if mu >= 0.0 {
        return None;
    }
    let outside = ((r - radius) * (r + radius)).max(0.0); // r² − R² ≥ 0
    let disc = (r * mu) * (r * mu) - outside;
    if disc <= 0.0 {
        return None;
    }
    Some(outside / (-r * mu + disc.sqrt()))
}

/// True when a ray from radius `r` with zenith cosine `mu` hits the sphere
/// of radius `radius` ≤ r (below the geometric horizon).
#[inline]
pub fn ray_hits_sphere(r: f64, mu: f64, radius: f64) -> bool {
    distance_to_sphere_entry(r, mu, radius).is_some()
}

/// The part of a ray inside the atmosphere.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShellSpan {
    /// Distance at which the ray enters the shell (0 for viewers inside), m.
    pub t_start: f64,
    /// Distance at which it hits the ground or leaves the top, m.
    pub t_end: f64,
    /// True when the span ends on the ground.
    pub hits_ground: bool,
}

/// Where the ray `origin + t·dir` (unit `dir`, planet-centred metres) runs
/// inside the shell between `ground_radius` and `top_radius`. Origins below
/// the ground are treated as on the ground, directly above. `None` when a
/// ray from space misses the atmosphere.
pub fn shell_span(
    origin: DVec3,
    dir: DVec3,
    ground_radius: f64,
    top_radius: f64,
) -> Option<ShellSpan> {
    let r0 = origin.length();
    let (r0, origin) = if r0 < ground_radius {
        let up = if r0 > 0.0 { origin / r0 } else { DVec3::Z };
        (ground_radius, up * ground_radius)
    } else {
        (r0, origin)
    };
    let mu0 = origin.dot(dir) / r0;
    let (t_start, r, mu) = if r0 > top_radius {
        let t = distance_to_sphere_entry(r0, mu0, top_radius)?;
        let p = origin + dir * t;
        let r = top_radius;
        (t, r, (p.dot(dir) / r).clamp(-1.0, 1.0))
    } else {
        (0.0, r0, mu0)
    };
    if let Some(tg) = distance_to_sphere_entry(r, mu, ground_radius) {
        return Some(ShellSpan {
            t_start,
            t_end: t_start + tg,
            hits_ground: true,
        });
    }
    Some(ShellSpan {
        t_start,
        t_end: t_start + distance_to_sphere_exit(r, mu, top_radius),
        hits_ground: false,
    })
}

/// The local frame's horizontal axes at a point with unit `up`
/// (planet-centred) for the sun along +Z: (toward the sun's azimuth,
/// across it, so that (e_sun, e_y, up) is right-handed). With the sun
/// within 1e-6 rad of the zenith the azimuth is undefined (the field is
/// symmetric there) and e_sun is the horizontal part of +X: a rounding
/// residue of Z − up (up · Z) must not be normalised into a "horizontal"
/// axis along up (it was, at the sun-at-zenith nodes of the voxel field,
/// and collapsed every line of those nodes onto the vertical).
#[inline]
pub fn sun_azimuth_frame(up: DVec3) -> (DVec3, DVec3) {
    let s_h = DVec3::Z - up * up.z;
    let e_sun = if s_h.length() > 1e-6 {
        s_h.normalize()
    } else {
        (DVec3::X - up * up.x).normalize()
    };
    (e_sun, up.cross(e_sun))
}

/// True when the planet (radius `ground_radius`, m) hides the sun (unit
/// vector `to_sun`) from the point `p` (planet-centred, m, outside the planet).
#[inline]
pub fn in_planet_shadow(p: DVec3, to_sun: DVec3, ground_radius: f64) -> bool {
    let along = p.dot(to_sun);
    along < 0.0 && p.length_squared() - along * along < ground_radius * ground_radius
}

/// Distances in (t0, t1) at which the ray `origin + t·dir` crosses the
/// boundary of the planet's shadow cylinder (the cylinder of radius
/// `ground_radius` about the axis through the centre parallel to `to_sun`,
/// on the night side). Sorted.
pub fn shadow_crossings(
    origin: DVec3,
    dir: DVec3,
    to_sun: DVec3,
    ground_radius: f64,
    t0: f64,
    t1: f64,
) -> Vec<f64> {
    let p = origin - to_sun * origin.dot(to_sun);
    let q = dir - to_sun * dir.dot(to_sun);
    let a = q.length_squared();
    let mut out = Vec::new();
    if a < 1e-300 {
        return out;
    }
    let b = p.dot(q);
    let c = (p.length() - ground_radius) * (p.length() + ground_radius);
    let disc = b * b - a * c;
    if disc <= 0.0 {
        return out;
    }
    let root = disc.sqrt();
    let big = if b >= 0.0 { -b - root } else { -b + root };
    let mut roots = [big / a, if big != 0.0 { c / big } else { 0.0 }];
    roots.sort_by(f64::total_cmp);
    for t in roots {
        if t > t0 && t < t1 && (origin + dir * t).dot(to_sun) < 0.0 {
            out.push(t);
        }
    }
    out
}

/// Distances in (t0, t1) at which the ray crosses the sphere of radius
/// `radius` (m), sorted.
pub fn sphere_crossings(
    origin: DVec3,
    dir: DVec3,
    radius: f64,
    t0: f64,
    t1: f64,
) -> [Option<f64>; 2] {
    let b = origin.dot(dir);
    let r = origin.length();
    let c = (r - radius) * (r + radius);
    let disc = b * b - c;
    if disc <= 0.0 {
        return [None, None];
    }
    let root = disc.sqrt();
    let big = if b >= 0.0 { -b - root } else { -b + root };
    let mut roots = [big, if big != 0.0 { c / big } else { 0.0 }];
    roots.sort_by(f64::total_cmp);
    let keep = |t: f64| (t > t0 && t < t1).then_some(t);
    [keep(roots[0]), keep(roots[1])]
}

/// An orthonormal basis (t, b) completing the unit vector `n`
/// (Duff et al. 2017, "Building an orthonormal basis, revisited").
#[inline]
pub fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1.0f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// The unit vector at angle acos(`cos_theta`) from the unit vector `axis`,
/// rotated by `phi` (rad) about it.
#[inline]
pub fn direction_about(axis: DVec3, cos_theta: f64, phi: f64) -> DVec3 {
    let (t, b) = orthonormal_basis(axis);
    let sin_theta = (1.0 - cos_theta * cos_theta).max(0.0).sqrt();
    (axis * cos_theta + (t * phi.cos() + b * phi.sin()) * sin_theta).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    const R: f64 = 6_360_000.0;
    const RT: f64 = 6_460_000.0;

    #[test]
    fn viewer_on_ground_exact_cases() {
        // Straight up: exactly the shell thickness.
        assert_eq!(distance_to_sphere_exit(R, 1.0, RT), RT - R);
        // Horizontal from the ground does not hit the ground.
        assert!(distance_to_sphere_entry(R, 0.0, R).is_none());
        // Any downward ray from the ground hits it at distance 0.
        assert_eq!(distance_to_sphere_entry(R, -1e-9, R), Some(0.0));
        // Horizontal exit distance: sqrt(RT² − R²).
        let want = (RT * RT - R * R).sqrt();
        assert!((distance_to_sphere_exit(R, 0.0, RT) - want).abs() < 1e-6);
    }

    #[test]
    fn grazing_rays_are_continuous() {
        // From 1 km, the horizon dips: mu_h = -sqrt(1 - (R/r)^2).
        let r = R + 1000.0;
        let mu_h = -(1.0 - (R / r) * (R / r)).sqrt();
        assert!(distance_to_sphere_entry(r, mu_h + 1e-9, R).is_none());
        let t = distance_to_sphere_entry(r, mu_h - 1e-9, R).unwrap();
        let tangent = (r * r - R * R).sqrt();
        assert!((t - tangent).abs() / tangent < 1e-3, "{t} vs {tangent}");
    }

    #[test]
    fn viewer_at_top_and_in_space() {
        let top = DVec3::new(0.0, 0.0, RT);
        let up = shell_span(top, DVec3::Z, R, RT).unwrap();
        assert_eq!(up.t_end, 0.0);
        let down = shell_span(top, -DVec3::Z, R, RT).unwrap();
        assert!(down.hits_ground && (down.t_end - (RT - R)).abs() < 1e-6);
        let space = DVec3::new(0.0, 0.0, 2.0 * RT);
        let s = shell_span(space, -DVec3::Z, R, RT).unwrap();
        assert!((s.t_start - RT).abs() < 1e-6 && (s.t_end - (2.0 * RT - R)).abs() < 1e-6);
        assert!(shell_span(space, DVec3::X, R, RT).is_none());
    }

    #[test]
    fn shadow_cylinder() {
        let sun = DVec3::X;
        assert!(in_planet_shadow(DVec3::new(-R - 1.0, 0.0, 0.0), sun, R));
        assert!(!in_planet_shadow(DVec3::new(R + 1.0, 0.0, 0.0), sun, R));
        assert!(!in_planet_shadow(DVec3::new(-R, R + 1.0, 0.0), sun, R));
        // A ray along +y at x = -2R crosses the cylinder at y = ±R.
        let o = DVec3::new(-2.0 * R, -3.0 * R, 0.0);
        let c = shadow_crossings(o, DVec3::Y, sun, R, 0.0, 10.0 * R);
        assert_eq!(c.len(), 2);
        assert!((c[0] - 2.0 * R).abs() < 1e-3 && (c[1] - 4.0 * R).abs() < 1e-3);
    }

    #[test]
    fn basis_is_orthonormal() {
        for n in [DVec3::Z, -DVec3::Z, DVec3::new(0.3, -0.4, 0.5).normalize()] {
            let (t, b) = orthonormal_basis(n);
            assert!(t.dot(n).abs() < 1e-12 && b.dot(n).abs() < 1e-12 && t.dot(b).abs() < 1e-12);
            assert!((t.length() - 1.0).abs() < 1e-12 && (b.length() - 1.0).abs() < 1e-12);
        }
    }
}
