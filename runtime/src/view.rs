//! The sky tables' interpolation in two stages — first over the viewer's
//! (sun, radius) corners, then over the view direction's (view, azimuth)
//! corners — shared by the single query and by [`SkyView`], which does the
//! first stage once per frame for every view node and so answers each
//! pixel with a 2-D lookup, with results identical to [`Sky::radiance`].

use crate::load::{Sky, Table4};
use crate::query::{SkyGeometry, decode, phase_value, phi_x, sun_x, unit, view_coords};
use glam::Vec3;
use skytables_formats::interp::AxisCoord;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it.
#[allow(unused_imports)]
use skytables_formats::Real;

/// The (sun, radius) corners of a 4-D sky table: the four node offsets
/// (floats, to the start of the (view 0, azimuth 0) node) and weights.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SunRadius {
    pub offsets: [usize; 4],
    pub weights: [f32; 4],
}

/// The (view, azimuth) corners: the two view nodes' offsets (with the
/// lower azimuth node), their weights, and the azimuth weight.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ViewPhi {
    pub view_nodes: [u32; 2],
    pub phi_node: u32,
    pub offsets: [usize; 2],
    pub weights: [f32; 2],
    pub last: f32,
}

#[inline]
pub(crate) fn sun_radius(t: &Table4<'_>, g: &SkyGeometry) -> SunRadius {
    let a = &t.axes;
    let n = [a[0].count, a[1].count, a[2].count, a[3].count];
    let cs = sun_x(g.sun_a, t.k.sun_inv_big_a, n[0]);
    let cr = (g.rho * t.k.radius_inv_h).min(1.0) * (n[1] - 1) as f32;
    let (i0, f0) = AxisCoord::full(cs, n[0]).split();
    let (i1, f1) = AxisCoord::full(cr, n[1]).split();
    let s1 = 3 * n[3] as usize * n[2] as usize;
    let s0 = s1 * n[1] as usize;
    let base = i0 as usize * s0 + i1 as usize * s1;
    let g0 = [1.0 - f0, f0];
    let g1 = [1.0 - f1, f1];
    SunRadius {
        offsets: [base, base + s1, base + s0, base + s0 + s1],
        weights: [g0[0] * g1[0], g0[0] * g1[1], g0[1] * g1[0], g0[1] * g1[1]],
    }
}

#[inline]
pub(crate) fn view_phi(t: &Table4<'_>, g: &SkyGeometry) -> ViewPhi {
    let a = &t.axes;
    let (nv, np) = (a[2].count, a[3].count);
    let half = nv / 2;
    let view = if g.ground {
        AxisCoord {
            x: g.view_x * (half - 1) as f32,
            lo: 0,
            hi: half - 1,
        }
    } else {
        AxisCoord {
            x: half as f32 + (1.0 - g.view_x) * (nv - 1 - half) as f32,
            lo: half,
            hi: nv - 1,
        }
    };
    let (i2, f2) = view.split();
    let (i3, f3) = AxisCoord::full(phi_x(g.cos_phi, np), np).split();
    let s2 = 3 * np as usize;
    let o = i2 as usize * s2 + i3 as usize * 3;
    ViewPhi {
        view_nodes: [i2, i2 + 1],
        phi_node: i3,
        offsets: [o, o + s2],
        weights: [1.0 - f2, f2],
        last: f3,
    }
}

/// First stage at one (view, azimuth-pair) offset: Σ over the (sun,
/// radius) corners of weight × the 6 floats (two azimuth nodes × 3).
#[inline]
fn first_stage(data: &[f32], sr: &SunRadius, at: usize) -> [f32; 6] {
    let mut acc = [0f32; 6];
    for q in 0..4 {
        let o = sr.offsets[q] + at;
        if let Some(row) = data.get(o..o + 6) {
            let w = sr.weights[q];
            for k in 0..6 {
                acc[k] += w * row[k];
            }
        }
    }
    acc
}

/// Second stage: Σ over the two view nodes, then the azimuth lerp.
#[inline]
fn second_stage(rows: [[f32; 6]; 2], vp: &ViewPhi) -> [f32; 3] {
    let mut pair = [0f32; 6];
    for c in 0..2 {
        for k in 0..6 {
            pair[k] += vp.weights[c] * rows[c][k];
        }
    }
    let f = vp.last;
    [
        pair[0] + f * (pair[3] - pair[0]),
        pair[1] + f * (pair[4] - pair[1]),
        pair[2] + f * (pair[5] - pair[2]),
    ]
}

/// A 4-D sky table's value (decoded) at the two stages' corners.
#[inline]
pub(crate) fn sky_value(t: &Table4<'_>, sr: &SunRadius, vp: &ViewPhi) -> [f32; 3] {
    let rows = [
        first_stage(t.data, sr, vp.offsets[0]),
        first_stage(t.data, sr, vp.offsets[1]),
    ];
    decode(second_stage(rows, vp), t.log)
}

/// How many floats [`SkyView::new`] needs for `sky`'s tables (one plane of
/// view × azimuth × 3 per sky table).
pub fn sky_view_len(sky: &Sky<'_>) -> usize {
    let plane = |t: &Table4<'_>| (t.axes[2].count * t.axes[3].count * 3) as usize;
    plane(&sky.multiple)
        + sky
            .single
            .iter()
            .flatten()
            .map(|s| plane(&s.0))
            .sum::<usize>()
}

/// The sky seen from one position with one sun (a frame's camera): the
/// tables' (sun, radius) stage done once for every view node, so each
/// view costs a 2-D lookup. Answers are identical to [`Sky::radiance`]
/// (the same operations in the same order). Holds no allocation: the
/// planes live in a caller's buffer of [`sky_view_len`] floats.
#[derive(Debug)]
pub struct SkyView<'a, 'b> {
    sky: Sky<'a>,
    position: Vec3,
    to_sun: Vec3,
    planes: &'b [f32],
    /// The viewer's frame and radius terms, as a query computes them.
    up: Vec3,
    mu_s: f32,
    r: f32,
    rho2: f32,
    rho: f32,
    sun_a: f32,
    /// Offsets of each single-scattering table's plane after the multiple's.
    plane_m: usize,
    /// The viewer is inside the atmosphere and the buffer was large
    /// enough; otherwise every query goes through [`Sky::radiance`].
    ready: bool,
}

impl<'a, 'b> SkyView<'a, 'b> {
    /// Prepares the view from `position` (planet-centred, m) with the sun
    /// along `to_sun`, writing the planes into `buffer` (at least
    /// [`sky_view_len`] floats; with fewer, or a viewer in space, the view
    /// still answers, through the 4-D lookups). About 3 000 node sums for
    /// the default tables.
    pub fn new(sky: &Sky<'a>, position: Vec3, to_sun: Vec3, buffer: &'b mut [f32]) -> Self {
        let p = sky.position(position);
        let s = unit(to_sun, Vec3::Z);
        let need = sky_view_len(sky);
        let inside = p.length() <= sky.top_radius_m;
        let mut view = SkyView {
            sky: *sky,
            position: p,
            to_sun: s,
            planes: &[],
            ready: false,
            up: Vec3::Z,
            mu_s: 0.0,
            r: 0.0,
            rho2: 0.0,
            rho: 0.0,
            sun_a: 0.0,
            plane_m: 0,
        };
        if !inside || buffer.len() < need {
            view.planes = buffer;
            return view;
        }
        // The (sun, radius) stage depends on r and μ_s only; view_coords
        // with any view gives them exactly as a query will.
        let (r, _, mu_s, _, _) = view_coords(p, Vec3::Z, s);
        let g = sky.sky_geometry(r, 1.0, mu_s, 1.0);
        let mut at = 0;
        let tables =
            core::iter::once(&sky.multiple).chain(sky.single.iter().flatten().map(|s| &s.0));
        for t in tables {
            let sr = sun_radius(t, &g);
            let n = (t.axes[2].count * t.axes[3].count) as usize;
            for node in 0..n {
                let mut acc = [0f32; 3];
                for q in 0..4 {
                    let o = sr.offsets[q] + node * 3;
                    if let Some(v) = t.data.get(o..o + 3) {
                        let w = sr.weights[q];
                        for k in 0..3 {
                            acc[k] += w * v[k];
                        }
                    }
                }
                buffer[at + node * 3..at + node * 3 + 3].copy_from_slice(&acc);
            }
            at += n * 3;
        }
        view.planes = buffer;
        view.ready = true;
        // As view_coords and sky_geometry compute them.
        view.up = p / r;
        view.mu_s = mu_s;
        let (rg, top) = (sky.planet_radius_m, sky.top_radius_m);
        view.r = r.clamp(rg, top);
        view.rho2 = ((view.r - rg) * (view.r + rg)).max(0.0);
        view.rho = view.rho2.sqrt();
        view.sun_a = g.sun_a;
        view.plane_m = (sky.multiple.axes[2].count * sky.multiple.axes[3].count * 3) as usize;
        view
    }

    /// [`Sky::radiance_xyz`] from this view's position and sun along `view`.
    #[inline]
    pub fn radiance_xyz(&self, view: Vec3) -> Vec3 {
        self.sky.channels_to_xyz(self.radiance(view))
    }

    /// [`Sky::radiance_xyz`] for many views; `out[i]` for `views[i]`.
    pub fn radiance_xyz_batch(&self, views: &[Vec3], out: &mut [Vec3]) {
        for (o, v) in out.iter_mut().zip(views) {
            *o = self.radiance_xyz(*v);
        }
    }

    /// [`Sky::radiance`] from this view's position and sun along `view`.
    #[inline]
    pub fn radiance(&self, view: Vec3) -> [f32; 3] {
        if !self.ready {
            return self.sky.radiance(self.position, view, self.to_sun);
        }
        let sky = &self.sky;
        let v = unit(view, Vec3::Z);
        // The per-view part of view_coords and sky_geometry, the same
        // operations on the same inputs.
        let mu = v.dot(self.up).clamp(-1.0, 1.0);
        let mu_s = self.mu_s;
        let nu = v.dot(self.to_sun).clamp(-1.0, 1.0);
        let sines2 = (1.0 - mu * mu) * (1.0 - mu_s * mu_s);
        let cos_phi = if sines2 > 1e-12 {
            ((nu - mu * mu_s) / sines2.sqrt()).clamp(-1.0, 1.0)
        } else {
            1.0
        };
        let (ground, view_x) = sky.view_split(self.r, self.rho2, self.rho, mu);
        let g = SkyGeometry {
            sun_a: self.sun_a,
            rho: self.rho,
            ground,
            view_x,
            cos_phi,
        };
        let plane_value = |t: &Table4<'_>, vp: &ViewPhi, at: usize| -> [f32; 3] {
            let np = t.axes[3].count as usize;
            let mut rows = [[0f32; 6]; 2];
            for c in 0..2 {
                let o = at + (vp.view_nodes[c] as usize * np + vp.phi_node as usize) * 3;
                if let Some(row) = self.planes.get(o..o + 6) {
                    rows[c].copy_from_slice(row);
                }
            }
            decode(second_stage(rows, vp), t.log)
        };
        let m = &sky.multiple;
        let mut out = plane_value(m, &view_phi(m, &g), 0);
        if let Some((first, _, _)) = &sky.single[0] {
            let vp = view_phi(first, &g);
            let plane = (first.axes[2].count * first.axes[3].count * 3) as usize;
            let mut at = self.plane_m;
            for (table, code, gp) in sky.single.iter().flatten() {
                let p = phase_value(*code, *gp, nu);
                let t = plane_value(table, &vp, at);
                at += plane;
                for c in 0..3 {
                    out[c] += p * t[c];
                }
            }
        }
        out.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 })
    }
}
