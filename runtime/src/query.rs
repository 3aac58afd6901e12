//! Queries. None can fail; see the crate docs for units and frames.

use crate::coords::{SkyGeometry, phase_value, unit, view_coords};
use crate::load::{Sky, Table2, TransmittanceConsts};
use crate::simd::{apply3, positive_finite, xyz};
use crate::view::{Frame, LANES, Rows, radiance_lanes, sky_value, sun_radius, view_phi};
use glam::{Vec3, Vec4};
use skytables_formats::colour;
use skytables_formats::interp::{AxisCoord, apply, stencil};
use skytables_formats::layout::ChannelLayout;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it and the import goes unused.
#[allow(unused_imports)]
use skytables_formats::{Real, mapping};

/// The radius, m, a viewer farther out is brought in to along its own
/// direction from the planet's centre: 157 Earth radii, where the planet
/// spans 0.7° and f32 still resolves a ray's entry into the atmosphere to
/// 0.2 % (r² − R² keeps its digits), so any finite or infinite distance
/// reads as far out in space.
pub const FAR_RADIUS_M: f32 = 1.0e9;

/// A position whose radius is beyond [`FAR_RADIUS_M`], overflows f32 or
/// is not a number: NaN anywhere reads as the ground at the north pole
/// (no direction to keep); otherwise the position moves to
/// [`FAR_RADIUS_M`] along its direction (an infinite component gives the
/// direction alone: +∞ on z is straight above the pole).
#[cold]
fn far_position(p: Vec3, planet_radius_m: f32) -> (Vec3, f32) {
    if p.is_nan() {
        return (Vec3::new(0.0, 0.0, planet_radius_m), planet_radius_m);
    }
    let direction = if p.is_finite() {
        // Scaled first so that the length does not overflow.
        p / p.abs().max_element()
    } else {
        Vec3::from_array(
            p.to_array()
                .map(|x| if x.is_infinite() { x.signum() } else { 0.0 }),
        )
    };
    let unit_direction = direction / direction.length();
    (unit_direction * FAR_RADIUS_M, FAR_RADIUS_M)
}

impl Sky<'_> {
    /// A finite position on or above the ground (see the crate docs).
    #[inline]
    pub(crate) fn position(&self, p: Vec3) -> Vec3 {
        self.position_radius(p).0
    }

    /// [`Sky::position`] and its radius, m (one square root).
    #[inline]
    pub(crate) fn position_radius(&self, p: Vec3) -> (Vec3, f32) {
        let rg = self.planet_radius_m;
        let r = p.length();
        if !(r.is_finite() && r <= FAR_RADIUS_M) {
            return far_position(p, rg);
        }
        if r < rg {
            // On the ground below: exactly at the ground's radius along an
            // axis (the radius mapping is steep there: a rounding of 0.5 m
            // would move the sky by 0.25 %).
            return (unit(p, Vec3::Z) * rg, rg);
        }
        (p, r)
    }

    /// Moves a viewer above the top to where its ray enters the atmosphere;
    /// `None` if the ray misses it.
    #[inline]
    pub(crate) fn enter_atmosphere(&self, p: Vec3, v: Vec3) -> Option<Vec3> {
        let r = p.length();
        if r <= self.top_radius_m {
            return Some(p);
        }
        let b = p.dot(v);
        if b >= 0.0 {
            return None;
        }
        let top = self.top_radius_m;
        let c = (r - top) * (r + top);
        let disc = b * b - c;
        if !(disc > 0.0) {
            return None;
        }
        let t = c / (-b + disc.sqrt());
        let q = p + v * t;
        // Land exactly on the top sphere.
        Some(unit(q, Vec3::Z) * top)
    }

    /// Radiance (W m⁻² sr⁻¹) seen from `position` (planet-centred, m) along
    /// `view` with the sun along `to_sun`, in the file's channels (CIE XYZ
    /// unless baked as linear sRGB): the sky, and for views that hit the
    /// ground the lit Lambertian ground, never the sun disk. Viewers above
    /// the tables' highest radius read as at it; viewers in space see the
    /// atmosphere from where their ray enters it (0 if it misses).
    pub fn radiance(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> [f32; 3] {
        if let Some(sp) = &self.spectral {
            return self.fold_xyz(sp, |s| s.radiance(position, view, to_sun));
        }
        let (p, r) = self.position_radius(position);
        let v = unit(view, Vec3::Z);
        let s = unit(to_sun, Vec3::Z);
        let (p, r) = if r <= self.top_radius_m {
            (p, r)
        } else {
            match self.enter_atmosphere(p, v) {
                Some(q) => (q, self.top_radius_m),
                None => return [0.0; 3],
            }
        };
        let (r, mu, mu_s, cos_phi, nu) = view_coords(p, r, v, s);
        let g = self.sky_geometry(r, mu, mu_s, cos_phi);
        let m = &self.multiple;
        // Every table's corners before any table read (the single-scattering
        // tables share theirs), so that all the reads can be in flight
        // together.
        let (sr_m, vp_m) = (sun_radius(self, m, &g), view_phi(m, &g));
        let single = self.single[0]
            .as_ref()
            .map(|(first, _, _)| (sun_radius(self, first, &g), view_phi(first, &g)));
        let mut out = sky_value(m, &sr_m, &vp_m);
        if let Some((sr, vp)) = &single {
            for (table, code, gp) in self.single.iter().flatten() {
                let p = phase_value(*code, *gp, nu);
                out += Vec4::splat(p) * sky_value(table, sr, vp);
            }
        }
        xyz(positive_finite(out))
    }

    /// [`Sky::radiance`] as CIE XYZ.
    pub fn radiance_xyz(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> Vec3 {
        self.channels_to_xyz(self.radiance(position, view, to_sun))
    }

    /// [`Sky::radiance`] as linear sRGB (Rec. 709 primaries, D65).
    pub fn radiance_srgb(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> Vec3 {
        let xyz = self.radiance_xyz(position, view, to_sun);
        Vec3::from_array(colour::xyz_to_linear_srgb(xyz.to_array()))
    }

    /// Luminance of [`Sky::radiance`], cd m⁻².
    pub fn luminance(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> f32 {
        colour::luminance_cd_m2(self.radiance_xyz(position, view, to_sun).y)
    }

    /// [`Sky::radiance_xyz`] for a viewer at `altitude_m` above the ground,
    /// with `view` and `to_sun` in the viewer's east-north-up frame.
    pub fn local_radiance_xyz(&self, altitude_m: f32, view: Vec3, to_sun: Vec3) -> Vec3 {
        // NaN and negative altitudes read as the ground; +∞ (and anything
        // past FAR_RADIUS_M) as far out in space (`position_radius`).
        let h = if altitude_m.is_nan() {
            0.0
        } else {
            altitude_m.max(0.0)
        };
        self.radiance_xyz(Vec3::new(0.0, 0.0, self.planet_radius_m + h), view, to_sun)
    }

    pub(crate) fn channels_to_xyz(&self, c: [f32; 3]) -> Vec3 {
        let v = match self.layout {
            ChannelLayout::LinearSrgb => colour::apply(&colour::LINEAR_SRGB_TO_XYZ, c),
            _ => c,
        };
        // Finite whatever a damaged table holds.
        Vec3::from_array(v.map(|x| if x.is_finite() { x } else { 0.0 }))
    }

    /// Transmittance (per channel, sunlight-weighted) from `position`
    /// (planet-centred, m) along `dir` to the top of the atmosphere; 0 if
    /// the ray meets the ground. Viewers in space: from where the ray
    /// enters the atmosphere (1 if it misses it).
    pub fn transmittance_to_top(&self, position: Vec3, dir: Vec3) -> Vec3 {
        if let Some(sp) = &self.spectral {
            let t = self.fold_sunlit(sp, |s| s.transmittance_to_top(position, dir).to_array());
            return Vec3::from_array(t);
        }
        let d = unit(dir, Vec3::Z);
        let (p, r) = self.position_radius(position);
        if r > self.top_radius_m {
            // In space (rare): from where the ray enters.
            let Some(q) = self.enter_atmosphere(p, d) else {
                return Vec3::ONE;
            };
            return self.transmittance_inside(q, self.top_radius_m, d);
        }
        self.transmittance_inside(p, r, d)
    }

    /// [`Sky::transmittance_to_top`] for many positions along one
    /// direction `dir` (the sun's colour at many objects or terrain
    /// points): `out[i]` for `positions[i]`, identical to the single calls;
    /// writes `min(positions.len(), out.len())` results. Four positions at
    /// a time, their arithmetic lane by lane.
    pub fn transmittance_to_top_batch(&self, positions: &[Vec3], dir: Vec3, out: &mut [Vec3]) {
        let n = positions.len().min(out.len());
        let d = unit(dir, Vec3::Z);
        let mut i = 0;
        if self.spectral.is_some() {
            // Each group's tables through the single calls.
            i = n;
            for k in 0..n {
                out[k] = self.transmittance_to_top(positions[k], dir);
            }
        }
        while i + LANES <= n {
            let mut p = [Vec3::ZERO; LANES];
            p.copy_from_slice(&positions[i..i + LANES]);
            match self.transmittance_lanes(&p, d) {
                Some(t) => out[i..i + LANES].copy_from_slice(&t),
                // A lane off the plain case (non-finite, below the ground,
                // in space): the single calls.
                None => {
                    for k in 0..LANES {
                        out[i + k] = self.transmittance_to_top(p[k], dir);
                    }
                }
            }
            i += LANES;
        }
        for k in i..n {
            out[k] = self.transmittance_to_top(positions[k], dir);
        }
    }

    /// [`Sky::transmittance_inside`] for four positions inside the
    /// atmosphere along unit `d`: each step of the single call on each
    /// lane in turn (the same operations, so the same bits), `None` if a
    /// position is not finite, below the ground or above the top.
    #[inline(always)]
    fn transmittance_lanes(&self, p: &[Vec3; LANES], d: Vec3) -> Option<[Vec3; LANES]> {
        let (rg, top) = (self.planet_radius_m, self.top_radius_m);
        let mut r = [0f32; LANES];
        let mut plain = true;
        for l in 0..LANES {
            r[l] = p[l].length();
            plain &= r[l].is_finite() && r[l] >= rg && r[l] <= top;
        }
        if !plain {
            return None;
        }
        // transmittance_inside's steps, each over the four lanes before
        // the next (the table reads last), so that the lanes' chains of
        // square roots and divisions overlap.
        let t = &self.transmittance;
        let k = &self.transmittance_k;
        let mut ray = [(0f32, 0f32, 0f32, 0f32); LANES];
        for l in 0..LANES {
            ray[l] = self.transmittance_ray(p[l], r[l], d);
        }
        let mut coords = [(0f32, 0f32); LANES];
        for l in 0..LANES {
            let (r, rho2, rho, r_mu) = ray[l];
            coords[l] = transmittance_coords(t, k, r, r_mu, rho2, rho);
        }
        let mut out = [Vec3::ZERO; LANES];
        for l in 0..LANES {
            let (_, _, rho, r_mu) = ray[l];
            // Below the horizon the ray meets the ground.
            if r_mu < -rho {
                continue;
            }
            out[l] = in_unit_interval(transmittance_at(t, coords[l]));
        }
        Some(out)
    }

    /// [`Sky::transmittance_to_top`] from `p` at radius `r` (inside the
    /// atmosphere) along unit `d`, with r μ = p · d: no division until the
    /// table's own mapping.
    #[inline]
    fn transmittance_inside(&self, p: Vec3, r: f32, d: Vec3) -> Vec3 {
        let (r, rho2, rho, r_mu) = self.transmittance_ray(p, r, d);
        // Below the horizon, μ < −ρ/r: the ray meets the ground.
        if r_mu < -rho {
            return Vec3::ZERO;
        }
        in_unit_interval(lookup_transmittance_rmu(
            &self.transmittance,
            &self.transmittance_k,
            r,
            r_mu,
            rho2,
            rho,
        ))
    }

    /// The ray terms of [`Sky::transmittance_inside`]: r clamped to the
    /// table, ρ² = r² − R², ρ, and r μ = p · d clamped to [−r, r].
    #[inline(always)]
    fn transmittance_ray(&self, p: Vec3, r: f32, d: Vec3) -> (f32, f32, f32, f32) {
        let t = &self.transmittance;
        let (rg, top) = (t.axes[1].lo as f32, t.axes[1].hi as f32);
        let r = r.clamp(rg, top);
        let rho2 = ((r - rg) * (r + rg)).max(0.0);
        let rho = rho2.sqrt();
        (r, rho2, rho, p.dot(d).clamp(-r, r))
    }

    /// Transmittance (per channel) from `position` along `dir` to where
    /// the ray ends: the ground if it meets it, else the top of the
    /// atmosphere. For a ray to the ground, the ratio of the two upward
    /// rays' transmittances, T(ground → top)/T(position → top) along the
    /// reversed direction.
    pub fn transmittance(&self, position: Vec3, dir: Vec3) -> Vec3 {
        if let Some(sp) = &self.spectral {
            let t = self.fold_sunlit(sp, |s| s.transmittance(position, dir).to_array());
            return Vec3::from_array(t);
        }
        let d = unit(dir, Vec3::Z);
        let Some(p) = self.enter_atmosphere(self.position(position), d) else {
            return Vec3::ONE;
        };
        let r = p.length().min(self.top_radius_m);
        let up = p / p.length();
        let mu = d.dot(up);
        if !self.hits_ground(r, mu) {
            return in_unit_interval(lookup_transmittance(
                &self.transmittance,
                &self.transmittance_k,
                r,
                mu,
            ));
        }
        // Distance to the ground along d (the near root), then the
        // ground point's zenith cosine of the reversed ray.
        let rg = self.planet_radius_m;
        let b = r * mu;
        let c = (r - rg) * (r + rg);
        let disc = (b * b - c).max(0.0);
        let t = if b < 0.0 { c / (-b + disc.sqrt()) } else { 0.0 };
        let mu_ground = (-(r * mu + t) / rg).clamp(0.0, 1.0);
        let from_ground =
            lookup_transmittance(&self.transmittance, &self.transmittance_k, rg, mu_ground);
        let from_here = lookup_transmittance(
            &self.transmittance,
            &self.transmittance_k,
            r,
            (-mu).clamp(-1.0, 1.0),
        );
        Vec3::from_array(core::array::from_fn(|k| {
            let x = from_ground[k] / from_here[k];
            if x.is_finite() {
                x.clamp(0.0, 1.0)
            } else {
                0.0
            }
        }))
    }

    /// Whether a ray at radius `r` with zenith cosine `mu` meets the ground.
    #[inline]
    fn hits_ground(&self, r: f32, mu: f32) -> bool {
        let rg = self.planet_radius_m;
        let horizon = -((r - rg) * (r + rg)).max(0.0).sqrt() / r;
        mu < horizon
    }

    /// Radiance of the sun disk (W m⁻² sr⁻¹ per channel, the file's
    /// channels) seen from `position` along `view`, sun along `to_sun`:
    /// the top-of-atmosphere disk radiance with limb darkening (Neckel
    /// 2005, baked per channel) times the transmittance along `view`; 0
    /// outside the disk or when the ground hides it. Add it to
    /// [`Sky::radiance`] for pixels that see the sun. Integrated over the
    /// disk it gives [`Sky::sun_irradiance`] (to 1e-4 at the top).
    pub fn sun_disk(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> [f32; 3] {
        if let Some(sp) = &self.spectral {
            return self.fold_xyz(sp, |s| s.sun_disk(position, view, to_sun));
        }
        let v = unit(view, Vec3::Z);
        let s = unit(to_sun, Vec3::Z);
        let disk = &self.sun_disk;
        if !(v.dot(s) >= disk.cos_radius) {
            return [0.0; 3];
        }
        // The point's fractional radius on the disk: sin θ / sin α (θ from
        // the cross product, accurate for tiny angles).
        let rho = (v.cross(s).length() / disk.sin_radius).min(1.0);
        let surface_cos = (1.0 - rho * rho).max(0.0).sqrt();
        let t = self.transmittance_to_top(position, v);
        let mut out = [0f32; 3];
        for c in 0..3 {
            let mut l = 0.0;
            for k in (0..6).rev() {
                l = l * surface_cos + disk.coefficients[k][c];
            }
            let x = l.max(0.0) * t[c];
            out[c] = if x.is_finite() { x } else { 0.0 };
        }
        out
    }

    /// [`Sky::sun_disk`] as CIE XYZ.
    pub fn sun_disk_xyz(&self, position: Vec3, view: Vec3, to_sun: Vec3) -> Vec3 {
        self.channels_to_xyz(self.sun_disk(position, view, to_sun))
    }

    /// The sun's angular radius, rad.
    pub fn sun_angular_radius_rad(&self) -> f32 {
        libm::atan2f(self.sun_disk.sin_radius, self.sun_disk.cos_radius)
    }

    /// Solar irradiance at `position` on a surface facing the sun (W m⁻²
    /// per channel, XYZ unless baked sRGB): the sun's colour there.
    pub fn sun_irradiance(&self, position: Vec3, to_sun: Vec3) -> Vec3 {
        if let Some(sp) = &self.spectral {
            let e = self.fold_xyz(sp, |s| s.sun_irradiance(position, to_sun).to_array());
            return Vec3::from_array(e);
        }
        Vec3::from_array(self.sun) * self.transmittance_to_top(position, to_sun)
    }

    /// [`Sky::sun_irradiance`] as CIE XYZ.
    pub fn sun_irradiance_xyz(&self, position: Vec3, to_sun: Vec3) -> Vec3 {
        self.channels_to_xyz(self.sun_irradiance(position, to_sun).to_array())
    }

    /// [`Sky::sun_irradiance_xyz`] at many positions with one sun (the
    /// sun's colour at a frame's objects or terrain points): `out[i]` for
    /// `positions[i]`, up to the shorter slice, identical to the single
    /// calls (through [`Sky::transmittance_to_top_batch`]).
    pub fn sun_irradiance_xyz_batch(&self, positions: &[Vec3], to_sun: Vec3, out: &mut [Vec3]) {
        if self.spectral.is_some() {
            for (o, p) in out.iter_mut().zip(positions) {
                *o = self.sun_irradiance_xyz(*p, to_sun);
            }
            return;
        }
        self.transmittance_to_top_batch(positions, to_sun, out);
        let sun = Vec3::from_array(self.sun);
        for o in out.iter_mut().take(positions.len()) {
            *o = self.channels_to_xyz((sun * *o).to_array());
        }
    }

    /// Irradiance (CIE XYZ, W m⁻²) on a surface at `position` with unit
    /// `normal` (planet-centred), sun along `to_sun`: (sky, from the
    /// voxels as [`Sky::sky_irradiance`]; direct sun, the sun's irradiance
    /// times max(0, normal · to_sun)).
    pub fn irradiance(&self, position: Vec3, normal: Vec3, to_sun: Vec3) -> (Vec3, Vec3) {
        let s = unit(to_sun, Vec3::Z);
        let p = self.position(position);
        let n = unit(normal, p / p.length());
        let direct = self.sun_irradiance_xyz(p, s) * n.dot(s).max(0.0);
        (self.sky_irradiance(p, n, s), direct)
    }

    /// [`Sky::fog`] with the in-scattered radiance as CIE XYZ (the
    /// transmittance stays per channel).
    pub fn fog_xyz(&self, camera: Vec3, target: Vec3, to_sun: Vec3) -> (Vec3, Vec3) {
        let (i, t) = self.fog(camera, target, to_sun);
        (self.channels_to_xyz(i.to_array()), t)
    }

    /// Sky irradiance (W m⁻² per channel) on a surface at `position` with
    /// unit normal `normal` (planet-centred), sun along `to_sun`: the light
    /// of the sky and of the ground below the horizon (all scattering
    /// orders, not the direct sun, see [`Sky::sun_irradiance`]), from the
    /// irradiance harmonics the bake projects from the voxel field's lines
    /// (degree 4 in the normal, interpolated over μ_s and r). For a
    /// horizontal surface it agrees with [`Sky::irradiance_horizontal`]
    /// (measured in the tests).
    pub fn sky_irradiance(&self, position: Vec3, normal: Vec3, to_sun: Vec3) -> Vec3 {
        if let Some(sp) = &self.spectral {
            let e = self.fold_xyz(sp, |s| {
                s.sky_irradiance(position, normal, to_sun).to_array()
            });
            return Vec3::from_array(e);
        }
        let p = self.position(position);
        let s = unit(to_sun, Vec3::Z);
        let r = p.length();
        let up = p / r;
        let n = unit(normal, up);
        let mu_s = s.dot(up).clamp(-1.0, 1.0);
        let (e_sun, e_y) = sun_frame(up, s, mu_s);
        let nl = Vec3::new(n.dot(e_sun), n.dot(e_y), n.dot(up));
        let (t, count) = &self.irradiance_sh;
        let a = &t.axes;
        let planet = self.planet_radius_m;
        let nn = [a[0].count, a[1].count];
        let cs =
            mapping::sun_coord_from_fraction(self.sun_a(mu_s), self.irradiance_sh_inv_big_a, nn[0]);
        let cr = mapping::radius_coord(nn[1], planet, a[1].hi as f32, r);
        let coords = [AxisCoord::full(cs, nn[0]), AxisCoord::full(cr, nn[1])];
        let y = skytables_formats::sh::basis(nl.x, nl.y, nl.z);
        let e = if *count == 25 {
            let st = stencil::<2, 2>(&nn, &coords, 75);
            sh_eval(&apply::<75, 2>(&st, t.data), &y)
        } else {
            let st = stencil::<2, 2>(&nn, &coords, 27);
            sh_eval(&apply::<27, 2>(&st, t.data), &y)
        };
        let e = self.channels_to_xyz(e);
        if e.is_finite() {
            e.max(Vec3::ZERO)
        } else {
            Vec3::ZERO
        }
    }

    /// The paper's estimate of [`Sky::sky_irradiance`] straight from the
    /// directional transmittance voxels: Σ_l G_l Ω_l max(0, n·D_l) over
    /// the sampling directions, each cell's radiance placed at its
    /// direction. Coarse with the paper's 8 cells (up to 45 % off on
    /// horizontal surfaces, measured); kept for comparison.
    pub fn sky_irradiance_cells(&self, position: Vec3, normal: Vec3, to_sun: Vec3) -> Vec3 {
        if let Some(sp) = &self.spectral {
            let e = self.fold_xyz(sp, |s| {
                s.sky_irradiance_cells(position, normal, to_sun).to_array()
            });
            return Vec3::from_array(e);
        }
        let p = self.position(position);
        let s = unit(to_sun, Vec3::Z);
        let r = p.length();
        let up = p / r;
        let n = unit(normal, up);
        let mu_s = s.dot(up);
        // The local frame of the voxels: x toward the sun's azimuth.
        let sh = s - up * mu_s;
        let e_sun = if sh.length() > 1e-6 {
            sh.normalize()
        } else {
            unit(up.any_orthonormal_vector(), Vec3::X)
        };
        let e_y = up.cross(e_sun);
        let nl = Vec3::new(n.dot(e_sun), n.dot(e_y), n.dot(up));
        let v = &self.voxels;
        let (planet, top) = (self.planet_radius_m, self.top_radius_m);
        let cs = mapping::sun_coord(v.sun_axis.count, planet, top, v.sun_axis.lo as f32, mu_s);
        let cr = mapping::radius_coord(v.radius_axis.count, planet, v.radius_axis.hi as f32, r);
        let (ns, nr) = (v.sun_axis.count, v.radius_axis.count);
        let (is, fs) = AxisCoord::full(cs, ns).split();
        let (ir, fr) = AxisCoord::full(cr, nr).split();
        let mut e = Vec3::ZERO;
        for (di, wi) in [(0u32, 1.0 - fs), (1, fs)] {
            if wi == 0.0 {
                continue;
            }
            let sun_node = (is + di).min(ns - 1) as usize;
            for l in 0..v.m as usize {
                let at = (sun_node * v.m as usize + l) * 4;
                let Some(d) = v.dirs.get(at..at + 4) else {
                    continue;
                };
                let w = Vec3::new(d[0], d[1], d[2]).dot(nl).max(0.0) * d[3];
                if !(w > 0.0) {
                    continue;
                }
                for (dj, wj) in [(0u32, 1.0 - fr), (1, fr)] {
                    let rad_node = (ir + dj).min(nr - 1) as usize;
                    let g = ((l * ns as usize + sun_node) * nr as usize + rad_node) * 3;
                    if let Some(c) = v.data.get(g..g + 3) {
                        e += Vec3::new(c[0], c[1], c[2]) * (w * wi * wj);
                    }
                }
            }
        }
        let e = self.channels_to_xyz(e.to_array());
        if e.is_finite() {
            e.max(Vec3::ZERO)
        } else {
            Vec3::ZERO
        }
    }

    /// [`Sky::radiance_xyz`] for many views from one position and sun:
    /// `out[i]` for `views[i]`; identical to the single calls. Writes
    /// `min(views.len(), out.len())` results.
    pub fn radiance_xyz_batch(
        &self,
        position: Vec3,
        views: &[Vec3],
        to_sun: Vec3,
        out: &mut [Vec3],
    ) {
        let n = views.len().min(out.len());
        let (p, r) = self.position_radius(position);
        let mut i = 0;
        // Inside the atmosphere every view starts from the same frame: four
        // views at a time (a viewer in space enters it at a different point
        // per view, so takes the single calls, as a spectral file does).
        if r <= self.top_radius_m && self.spectral.is_none() {
            let (frame, g) = self.frame(p, r, unit(to_sun, Vec3::Z));
            let single = match &self.single[0] {
                Some((first, _, _)) => sun_radius(self, first, &g),
                None => sun_radius(self, &self.multiple, &g),
            };
            let rows = Rows::Tables {
                multiple: sun_radius(self, &self.multiple, &g),
                single,
            };
            while i + LANES <= n {
                let mut v = [Vec3::ZERO; LANES];
                v.copy_from_slice(&views[i..i + LANES]);
                let r = radiance_lanes(self, &frame, &rows, &v);
                for (l, r) in r.iter().enumerate() {
                    out[i + l] = self.channels_to_xyz(*r);
                }
                i += LANES;
            }
        }
        for k in i..n {
            out[k] = self.radiance_xyz(position, views[k], to_sun);
        }
    }

    /// Horizontal irradiance at `position` (W m⁻² per channel): (direct sun,
    /// sky). Read from the irradiance tables.
    pub fn irradiance_horizontal(&self, position: Vec3, to_sun: Vec3) -> (Vec3, Vec3) {
        if let Some(sp) = &self.spectral {
            let (direct, sky) = (
                self.fold_xyz(sp, |s| {
                    s.irradiance_horizontal(position, to_sun).0.to_array()
                }),
                self.fold_xyz(sp, |s| {
                    s.irradiance_horizontal(position, to_sun).1.to_array()
                }),
            );
            return (Vec3::from_array(direct), Vec3::from_array(sky));
        }
        let p = self.position(position);
        let s = unit(to_sun, Vec3::Z);
        let r = p.length();
        let mu_s = s.dot(p / r);
        let clean = |v: [f32; 3]| {
            Vec3::from_array(v.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 }))
        };
        (
            clean(lookup_sun_radius(&self.irradiance_direct, mu_s, r)),
            clean(lookup_sun_radius(&self.irradiance_diffuse, mu_s, r)),
        )
    }
}

impl Sky<'_> {
    /// The frame of a viewer at `p`, radius `r` (from
    /// [`Sky::position_radius`]: on or above the ground, inside the
    /// atmosphere) with the sun along unit `s`, with everything of the
    /// query's geometry that does not depend on the view, computed as
    /// [`view_coords`] and [`Sky::sky_geometry`] compute it (so the batch
    /// paths give the single call's bits); and that geometry for a view
    /// straight up (its sun and radius terms are every view's).
    #[inline]
    pub(crate) fn frame(&self, p: Vec3, r: f32, s: Vec3) -> (Frame, SkyGeometry) {
        let (r, _, mu_s, _, _) = view_coords(p, r, Vec3::Z, s);
        let g = self.sky_geometry(r, 1.0, mu_s, 1.0);
        let (rg, top) = (self.planet_radius_m, self.top_radius_m);
        let rc = r.clamp(rg, top);
        let rho2 = ((rc - rg) * (rc + rg)).max(0.0);
        let frame = Frame {
            up: p / r,
            to_sun: s,
            mu_s,
            r: rc,
            rho2,
            rho: rho2.sqrt(),
            sun_a: g.sun_a,
        };
        (frame, g)
    }

    /// Bruneton's a(μ_s) = (d − d_min)/(d_max − d_min) of the ground
    /// point's distance d to the top toward the sun
    /// ([`mapping::sun_fraction`]).
    #[inline(always)]
    pub(crate) fn sun_a(&self, mu_s: f32) -> f32 {
        mapping::sun_fraction(&self.geo, self.planet_radius_m, mu_s)
    }

    #[inline(always)]
    pub(crate) fn sky_geometry(&self, r: f32, mu: f32, mu_s: f32, cos_phi: f32) -> SkyGeometry {
        let (rg, top) = (self.planet_radius_m, self.top_radius_m);
        let r = r.clamp(rg, top);
        let rho2 = ((r - rg) * (r + rg)).max(0.0);
        let rho = rho2.sqrt();
        let (ground, view_x) = self.view_split(r, rho2, rho, mu);
        SkyGeometry {
            sun_a: self.sun_a(mu_s),
            rho,
            ground,
            view_x,
            cos_phi,
        }
    }

    /// Where a view ray of zenith cosine `mu` from radius `r` (clamped to
    /// the atmosphere; ρ² = r² − R², ρ) falls on the split view axis:
    /// (meets the ground, position within its half in [0, 1])
    /// ([`mapping::view_split_fraction`], then [`mapping::split_position`]
    /// on the file's view mapping).
    #[inline(always)]
    pub(crate) fn view_split(&self, r: f32, rho2: f32, rho: f32, mu: f32) -> (bool, f32) {
        let (ground, x) = mapping::view_split_fraction(
            &self.geo,
            self.planet_radius_m,
            self.top_radius_m,
            r,
            rho2,
            rho,
            mu,
        );
        (ground, mapping::split_position(self.view_root, x))
    }
}

/// The transmittance table (radius, Bruneton's transmittance cosine) at
/// `r`, `mu`: distances in cancellation-free f32 forms; `k` its constants
/// (computed once at open).
#[inline]
fn lookup_transmittance(t: &Table2<'_>, k: &TransmittanceConsts, r: f32, mu: f32) -> [f32; 3] {
    let a = &t.axes;
    let (planet, top) = (a[1].lo as f32, a[1].hi as f32);
    let r = r.clamp(planet, top);
    let mu = mu.clamp(-1.0, 1.0);
    let rho2 = ((r - planet) * (r + planet)).max(0.0);
    lookup_transmittance_rmu(t, k, r, r * mu, rho2, rho2.sqrt())
}

/// [`lookup_transmittance`] from r (clamped to the table), r μ, ρ² = r² − R²
/// and ρ: three square roots fewer for callers that have them.
#[inline]
fn lookup_transmittance_rmu(
    t: &Table2<'_>,
    k: &TransmittanceConsts,
    r: f32,
    r_mu: f32,
    rho2: f32,
    rho: f32,
) -> [f32; 3] {
    transmittance_at(t, transmittance_coords(t, k, r, r_mu, rho2, rho))
}

/// The transmittance table at node coordinates (radius, transmittance
/// cosine).
#[inline(always)]
fn transmittance_at(t: &Table2<'_>, (cr, cm): (f32, f32)) -> [f32; 3] {
    let n = [t.axes[0].count, t.axes[1].count];
    let st = stencil::<2, 2>(
        &n,
        &[AxisCoord::full(cr, n[0]), AxisCoord::full(cm, n[1])],
        3,
    );
    xyz(apply3(&st, t.data))
}

/// The transmittance table's node coordinates (radius, transmittance
/// cosine) from r (clamped to the table), r μ, ρ² and ρ.
#[inline(always)]
fn transmittance_coords(
    t: &Table2<'_>,
    k: &TransmittanceConsts,
    r: f32,
    r_mu: f32,
    rho2: f32,
    rho: f32,
) -> (f32, f32) {
    let a = &t.axes;
    let top = a[1].hi as f32;
    let cr = mapping::radius_coord_from_rho(rho, k.inv_h_r, a[0].count);
    let cm = mapping::transmittance_cosine_coord(&k.shell, top, r, r_mu, rho2, rho, a[1].count);
    (cr, cm)
}

/// A (sun cosine, radius) irradiance table at `mu_s`, `r`.
#[inline]
fn lookup_sun_radius(t: &Table2<'_>, mu_s: f32, r: f32) -> [f32; 3] {
    let a = &t.axes;
    let (planet, top) = (a[1].lo as f32, a[1].hi as f32);
    let n = [a[0].count, a[1].count];
    let cs = mapping::sun_coord(n[0], planet, top, a[0].lo as f32, mu_s);
    let cr = mapping::radius_coord(n[1], planet, top, r);
    let st = stencil::<2, 2>(
        &n,
        &[AxisCoord::full(cs, n[0]), AxisCoord::full(cr, n[1])],
        3,
    );
    xyz(apply3(&st, t.data))
}

/// The local frame of the voxels and harmonics: (toward the sun's azimuth,
/// across), with `up` the third axis.
#[inline]
fn sun_frame(up: Vec3, s: Vec3, mu_s: f32) -> (Vec3, Vec3) {
    let sh = s - up * mu_s;
    let e_sun = if sh.length() > 1e-6 {
        sh.normalize()
    } else {
        unit(up.any_orthonormal_vector(), Vec3::X)
    };
    (e_sun, up.cross(e_sun))
}

/// Σ_k c[k][channel] Y_k.
#[inline]
fn sh_eval<const C: usize>(c: &[f32; C], y: &[f32; 25]) -> [f32; 3] {
    let mut e = [0f32; 3];
    for k in 0..C / 3 {
        for ch in 0..3 {
            e[ch] += c[3 * k + ch] * y[k];
        }
    }
    e
}

/// A transmittance from table values: in [0, 1], 0 for non-finite values
/// (a damaged table still answers physically possible values).
#[inline]
fn in_unit_interval(v: [f32; 3]) -> Vec3 {
    Vec3::from_array(v.map(|x| {
        if x.is_finite() {
            x.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }))
}
