//! The sky tables' interpolation in two stages — first over the viewer's
//! (sun, radius) corners, then over the view direction's (view, azimuth)
//! corners — shared by the single query and by [`SkyView`], which does the
//! first stage once per frame for every view node and so answers each
//! pixel with a 2-D lookup, with results identical to [`Sky::radiance`].

use crate::coords::{SkyGeometry, cos_phi_from, phase_value, unit};
use crate::load::{Sky, Table4};
use skytables_formats::mapping;

/// Views per [`SkyView::radiance_lanes`] call.
pub(crate) const LANES: usize = 4;
use crate::simd::{Corners, Row6, decode4v, first_stage, first_stage_block, positive_finite, xyz};
use glam::{Vec3, Vec4, Vec4Swizzles};
use skytables_formats::interp::AxisCoord;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it.
#[allow(unused_imports)]
use skytables_formats::Real;

/// The (sun, radius) corners of a 4-D sky table: the four node offsets
/// (floats, to the start of the (view 0, azimuth 0) node) and weights.
pub(crate) type SunRadius = Corners<4>;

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

#[inline(always)]
pub(crate) fn sun_radius(sky: &Sky<'_>, t: &Table4<'_>, g: &SkyGeometry) -> SunRadius {
    let a = &t.axes;
    let n = [a[0].count, a[1].count, a[2].count, a[3].count];
    let cs = if t.k.sun_horizon {
        // Mapping 11: Bruneton's a carried onto the ground's scale at this
        // radius, then the ground's horizon moved onto a node.
        let h = &sky.single_sun_horizon;
        let x_b = h.knots.ground_u(g.rho, g.sun_a) * (n[0] - 1) as f32;
        mapping::sun_horizon_rescale(x_b, &h.nodes)
    } else {
        // Mapping 13 (its nodes added near the zenith) or 4 (extra 0).
        mapping::sun_zenith_coord_from_fraction(
            g.sun_a,
            t.k.sun_inv_big_a,
            t.k.sun_top_a,
            n[0],
            t.k.sun_zenith_extra,
        )
    };
    let cr = mapping::radius_coord_from_rho(g.rho, t.k.radius_inv_h, n[1]);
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

/// Node coordinate of `cos_phi` on `t`'s azimuth axis of `np` nodes (its
/// mapping: uniform in cos φ, or with a core).
#[inline(always)]
fn azimuth_coord(t: &Table4<'_>, cos_phi: f32, np: u32) -> f32 {
    t.k.azimuth.coord(cos_phi, np)
}

#[inline(always)]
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
    let (i3, f3) = AxisCoord::full(azimuth_coord(t, g.cos_phi, np), np).split();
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

/// [`view_phi`] for each lane, written out lane by lane (the same
/// operations, selects for its branches, so the same bits). Only the
/// fields the planes read: view nodes, azimuth node, weights.
#[inline(always)]
fn view_phi_lanes(t: &Table4<'_>, g: &[SkyGeometry; LANES]) -> [ViewPhi; LANES] {
    let a = &t.axes;
    let (nv, np) = (a[2].count, a[3].count);
    let half = nv / 2;
    let mut x2 = [0f32; LANES];
    let (mut lo2, mut hi2) = ([0u32; LANES], [0u32; LANES]);
    for l in 0..LANES {
        let ground_x = g[l].view_x * (half - 1) as f32;
        let sky_x = half as f32 + (1.0 - g[l].view_x) * (nv - 1 - half) as f32;
        (x2[l], lo2[l], hi2[l]) = if g[l].ground {
            (ground_x, 0, half - 1)
        } else {
            (sky_x, half, nv - 1)
        };
    }
    let mut x3 = [0f32; LANES];
    for l in 0..LANES {
        x3[l] = azimuth_coord(t, g[l].cos_phi, np);
    }
    let (i2, f2) = split_lanes(x2, lo2, hi2);
    let (i3, f3) = split_lanes(x3, [0; LANES], [np.saturating_sub(1); LANES]);
    let s2 = 3 * np as usize;
    let mut out = [ViewPhi {
        view_nodes: [0; 2],
        phi_node: 0,
        offsets: [0; 2],
        weights: [0.0; 2],
        last: 0.0,
    }; LANES];
    for l in 0..LANES {
        let o = i2[l] as usize * s2 + i3[l] as usize * 3;
        out[l] = ViewPhi {
            view_nodes: [i2[l], i2[l] + 1],
            phi_node: i3[l],
            offsets: [o, o + s2],
            weights: [1.0 - f2[l], f2[l]],
            last: f3[l],
        };
    }
    out
}

/// [`AxisCoord::split`] lane by lane, with selects: the lower node and the
/// upper node's weight of `x` within [lo, hi].
#[inline(always)]
fn split_lanes(
    x: [f32; LANES],
    lo: [u32; LANES],
    hi: [u32; LANES],
) -> ([u32; LANES], [f32; LANES]) {
    let (mut i, mut f) = ([0u32; LANES], [0f32; LANES]);
    for l in 0..LANES {
        let (lo_f, hi_f) = (lo[l] as f32, hi[l] as f32);
        let mut v = x[l];
        if !(v > lo_f) {
            v = lo_f;
        }
        if v > hi_f {
            v = hi_f;
        }
        // v is finite and in [lo, hi] (≥ 0, far below 2^31): the signed
        // conversion is the unsigned one.
        let mut n = v as i32 as u32;
        if n >= hi[l] {
            n = hi[l].wrapping_sub(1);
        }
        let flat = hi[l] == lo[l];
        i[l] = if flat { lo[l] } else { n };
        f[l] = if flat { 0.0 } else { v - n as f32 };
    }
    (i, f)
}

/// Second stage: Σ over the two view nodes (from zero, in node order),
/// then the azimuth lerp; the three channels in lanes 0–2.
#[inline(always)]
fn second_stage(rows: [Row6; 2], vp: &ViewPhi) -> Vec4 {
    let mut acc = Row6::ZERO;
    acc.add_scaled(vp.weights[0], rows[0]);
    acc.add_scaled(vp.weights[1], rows[1]);
    // The upper azimuth node's channels are floats 3–5: lanes 1–3 of hi.
    let upper = acc.hi.yzww();
    acc.lo + Vec4::splat(vp.last) * (upper - acc.lo)
}

/// A 4-D sky table's value (decoded, channels in lanes 0–2) at the two
/// stages' corners.
#[inline(always)]
pub(crate) fn sky_value(t: &Table4<'_>, sr: &SunRadius, vp: &ViewPhi) -> Vec4 {
    let rows = [
        first_stage(t.data, sr, vp.offsets[0]),
        first_stage(t.data, sr, vp.offsets[1]),
    ];
    decode4v(second_stage(rows, vp), t.log)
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
    pub(crate) sky: Sky<'a>,
    /// The position and sun as given (the fallback answers as
    /// `Sky::radiance` does: normalising the sun twice can move its last
    /// bit).
    position: Vec3,
    to_sun: Vec3,
    pub(crate) planes: &'b [f32],
    /// The viewer's frame and radius terms, as a query computes them.
    pub(crate) frame: Frame,
    /// Offsets of each single-scattering table's plane after the multiple's.
    pub(crate) plane_m: usize,
    /// The viewer is inside the atmosphere and the buffer was large
    /// enough; otherwise every query goes through [`Sky::radiance`].
    pub(crate) ready: bool,
}

impl<'a, 'b> SkyView<'a, 'b> {
    /// Prepares the view from `position` (planet-centred, m) with the sun
    /// along `to_sun`, writing the planes into `buffer` (at least
    /// [`sky_view_len`] floats; with fewer, or a viewer in space, the view
    /// still answers, through the 4-D lookups). About 3 000 node sums for
    /// the default tables.
    pub fn new(sky: &Sky<'a>, position: Vec3, to_sun: Vec3, buffer: &'b mut [f32]) -> Self {
        let (p, r) = sky.position_radius(position);
        let s = unit(to_sun, Vec3::Z);
        let need = sky_view_len(sky);
        let inside = r <= sky.top_radius_m;
        let mut view = SkyView {
            sky: *sky,
            position,
            to_sun,
            planes: &[],
            ready: false,
            frame: Frame {
                up: Vec3::Z,
                to_sun: s,
                mu_s: 0.0,
                r: 0.0,
                rho2: 0.0,
                rho: 0.0,
                sun_a: 0.0,
            },
            plane_m: 0,
        };
        // A spectral file answers through the single calls, each channel
        // group's tables in turn (`spectral.rs`).
        if !inside || buffer.len() < need || sky.spectral.is_some() {
            view.planes = buffer;
            return view;
        }
        let (frame, g) = sky.frame(p, r, s);
        let mut at = 0;
        let tables =
            core::iter::once(&sky.multiple).chain(sky.single.iter().flatten().map(|s| &s.0));
        for t in tables {
            let sr = sun_radius(sky, t, &g);
            let n = 3 * (t.axes[2].count * t.axes[3].count) as usize;
            first_stage_block(t.data, &sr, n, &mut buffer[at..at + n]);
            at += n;
        }
        view.planes = buffer;
        view.ready = true;
        view.frame = frame;
        view.plane_m = (sky.multiple.axes[2].count * sky.multiple.axes[3].count * 3) as usize;
        view
    }

    /// [`Sky::radiance_xyz`] from this view's position and sun along `view`.
    #[inline]
    pub fn radiance_xyz(&self, view: Vec3) -> Vec3 {
        self.sky.channels_to_xyz(self.radiance(view))
    }

    /// [`Sky::radiance_xyz`] for many views; `out[i]` for `views[i]`,
    /// bit-identical to [`SkyView::radiance_xyz`] (and so to the single
    /// calls). Views go four at a time through `SkyView::radiance_lanes`.
    pub fn radiance_xyz_batch(&self, views: &[Vec3], out: &mut [Vec3]) {
        let n = views.len().min(out.len());
        let mut i = 0;
        if self.ready {
            while i + LANES <= n {
                let mut v = [Vec3::ZERO; LANES];
                v.copy_from_slice(&views[i..i + LANES]);
                let r = self.radiance_lanes(&v);
                for (l, r) in r.iter().enumerate() {
                    out[i + l] = self.sky.channels_to_xyz(*r);
                }
                i += LANES;
            }
        }
        for k in i..n {
            out[k] = self.radiance_xyz(views[k]);
        }
    }

    /// [`SkyView::radiance`] of four views at once (needs `self.ready`).
    fn radiance_lanes(&self, views: &[Vec3; LANES]) -> [[f32; 3]; LANES] {
        let rows = Rows::Planes {
            planes: self.planes,
            plane_m: self.plane_m,
        };
        radiance_lanes(&self.sky, &self.frame, &rows, views)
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
        let f = &self.frame;
        let mu = v.dot(f.up).clamp(-1.0, 1.0);
        let mu_s = f.mu_s;
        let nu = v.dot(f.to_sun).clamp(-1.0, 1.0);
        let sines2 = (1.0 - mu * mu) * (1.0 - mu_s * mu_s);
        let cos_phi = cos_phi_from(sines2, nu, mu, mu_s);
        let (ground, view_x) = sky.view_split(f.r, f.rho2, f.rho, mu);
        let g = SkyGeometry {
            sun_a: f.sun_a,
            rho: f.rho,
            ground,
            view_x,
            cos_phi,
        };
        let m = &sky.multiple;
        let mut out = plane_value(self.planes, m, &view_phi(m, &g), 0);
        if let Some((first, _, _)) = &sky.single[0] {
            let vp = view_phi(first, &g);
            let plane = (first.axes[2].count * first.axes[3].count * 3) as usize;
            let mut at = self.plane_m;
            for (table, code, gp) in sky.single.iter().flatten() {
                let p = phase_value(*code, *gp, nu);
                out += Vec4::splat(p) * plane_value(self.planes, table, &vp, at);
                at += plane;
            }
        }
        xyz(positive_finite(out))
    }
}

/// A table's value (decoded, channels in lanes 0–2) from its plane at
/// float `at` of a [`SkyView`]'s buffer: the second stage alone.
#[inline(always)]
pub(crate) fn plane_value(planes: &[f32], t: &Table4<'_>, vp: &ViewPhi, at: usize) -> Vec4 {
    decode4v(plane_encoded(planes, t, vp, at), t.log)
}

/// [`plane_value`] before the decoding: the table's own encoding (its
/// logarithm if log-encoded).
#[inline(always)]
pub(crate) fn plane_encoded(planes: &[f32], t: &Table4<'_>, vp: &ViewPhi, at: usize) -> Vec4 {
    let np = t.axes[3].count as usize;
    let mut rows = [Row6::ZERO; 2];
    for c in 0..2 {
        let o = at + (vp.view_nodes[c] as usize * np + vp.phi_node as usize) * 3;
        rows[c] = Row6::clamped(planes, o);
    }
    second_stage(rows, vp)
}

/// The viewer's frame and radius terms, as a query computes them (one
/// position and sun for many views).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frame {
    pub up: Vec3,
    pub to_sun: Vec3,
    pub mu_s: f32,
    /// Radius clamped to the atmosphere, m; ρ² = r² − R², ρ.
    pub r: f32,
    pub rho2: f32,
    pub rho: f32,
    pub sun_a: f32,
}

/// Where the lanes read a sky table's rows already interpolated over the
/// viewer's (sun, radius) corners.
pub(crate) enum Rows<'p> {
    /// A [`SkyView`]'s planes (that stage done once per frame).
    Planes { planes: &'p [f32], plane_m: usize },
    /// The 4-D tables, that stage done per view ([`first_stage`]) with
    /// these corners: the multiple table's, the single tables' (shared).
    Tables {
        multiple: SunRadius,
        single: SunRadius,
    },
}

/// The sky radiance of four views from one frame, in the file's channels:
/// the operations of [`Sky::radiance`] (through the tables) or of
/// [`SkyView::radiance`] (through the planes) in the same order per view,
/// so the same bits, arranged lane by lane so that the arithmetic runs
/// four wide; only the table reads are per view.
pub(crate) fn radiance_lanes(
    sky: &Sky<'_>,
    frame: &Frame,
    rows: &Rows<'_>,
    views: &[Vec3; LANES],
) -> [[f32; 3]; LANES] {
    let mu_s = frame.mu_s;
    let mut mu = [0f32; LANES];
    let mut nu = [0f32; LANES];
    let mut geo = [SkyGeometry {
        sun_a: frame.sun_a,
        rho: frame.rho,
        ground: false,
        view_x: 0.0,
        cos_phi: 1.0,
    }; LANES];
    // unit() and the two dot products, lane by lane (glam's order:
    // x·x + y·y + z·z).
    let (mut x, mut y, mut z) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
    for l in 0..LANES {
        (x[l], y[l], z[l]) = (views[l].x, views[l].y, views[l].z);
    }
    for l in 0..LANES {
        let len = (x[l] * x[l] + y[l] * y[l] + z[l] * z[l]).sqrt();
        let ok = len.is_finite() && len > 1e-30;
        let (ux, uy, uz) = (x[l] / len, y[l] / len, z[l] / len);
        (x[l], y[l], z[l]) = if ok { (ux, uy, uz) } else { (0.0, 0.0, 1.0) };
    }
    let (up, s) = (frame.up, frame.to_sun);
    for l in 0..LANES {
        mu[l] = (x[l] * up.x + y[l] * up.y + z[l] * up.z).clamp(-1.0, 1.0);
        nu[l] = (x[l] * s.x + y[l] * s.y + z[l] * s.z).clamp(-1.0, 1.0);
    }
    for l in 0..LANES {
        let sines2 = (1.0 - mu[l] * mu[l]) * (1.0 - mu_s * mu_s);
        geo[l].cos_phi = cos_phi_from(sines2, nu[l], mu[l], mu_s);
    }
    for l in 0..LANES {
        let (ground, view_x) = sky.view_split(frame.r, frame.rho2, frame.rho, mu[l]);
        geo[l].ground = ground;
        geo[l].view_x = view_x;
    }
    let m = &sky.multiple;
    let vp = view_phi_lanes(m, &geo);
    let first_rows = match rows {
        Rows::Planes { planes, .. } => plane_rows(planes, m, &vp, 0),
        Rows::Tables { multiple, .. } => table_rows(m, multiple, &vp),
    };
    let mut out = values_lanes(&first_rows, &vp, m.log);
    if let Some((first, _, _)) = &sky.single[0] {
        let vp = view_phi_lanes(first, &geo);
        let plane = (first.axes[2].count * first.axes[3].count * 3) as usize;
        let mut at = match rows {
            Rows::Planes { plane_m, .. } => *plane_m,
            Rows::Tables { .. } => 0,
        };
        for (table, code, gp) in sky.single.iter().flatten() {
            let r = match rows {
                Rows::Planes { planes, .. } => plane_rows(planes, table, &vp, at),
                Rows::Tables { single, .. } => table_rows(table, single, &vp),
            };
            let t = values_lanes(&r, &vp, table.log);
            at += plane;
            let mut p = [0f32; LANES];
            for l in 0..LANES {
                p[l] = phase_value(*code, *gp, nu[l]);
            }
            for l in 0..LANES {
                for c in 0..3 {
                    out[l][c] += p[l] * t[l][c];
                }
            }
        }
    }
    out.map(|o| o.map(|x| if x.is_finite() && x > 0.0 { x } else { 0.0 }))
}

/// Rows of lane values: `[view node][float k (two azimuth nodes × 3)][lane]`.
type LaneRows = [[[f32; LANES]; 6]; 2];

/// A plane's rows (at float `at` of the buffer) at four views' corners.
#[inline(always)]
fn plane_rows(planes: &[f32], t: &Table4<'_>, vp: &[ViewPhi; LANES], at: usize) -> LaneRows {
    let np = t.axes[3].count as usize;
    let mut rows = [[[0f32; LANES]; 6]; 2];
    for l in 0..LANES {
        for (c, row_c) in rows.iter_mut().enumerate() {
            let o = at + (vp[l].view_nodes[c] as usize * np + vp[l].phi_node as usize) * 3;
            if let Some(row) = planes.get(o..o + 6) {
                for k in 0..6 {
                    row_c[k][l] = row[k];
                }
            }
        }
    }
    rows
}

/// A 4-D table's rows at four views' corners: [`first_stage`] per view.
#[inline(always)]
fn table_rows(t: &Table4<'_>, sr: &SunRadius, vp: &[ViewPhi; LANES]) -> LaneRows {
    let mut rows = [[[0f32; LANES]; 6]; 2];
    for l in 0..LANES {
        for (c, row_c) in rows.iter_mut().enumerate() {
            let row = first_stage(t.data, sr, vp[l].offsets[c]).to_array();
            for k in 0..6 {
                row_c[k][l] = row[k];
            }
        }
    }
    rows
}

/// [`second_stage`] and [`decode`] written out lane by lane (the same
/// operations in the same order).
#[inline(always)]
fn values_lanes(rows: &LaneRows, vp: &[ViewPhi; LANES], log: bool) -> [[f32; 3]; LANES] {
    let (mut w0, mut w1, mut f) = ([0f32; LANES], [0f32; LANES], [0f32; LANES]);
    for l in 0..LANES {
        (w0[l], w1[l], f[l]) = (vp[l].weights[0], vp[l].weights[1], vp[l].last);
    }
    let mut pair = [[0f32; LANES]; 6];
    for k in 0..6 {
        for l in 0..LANES {
            pair[k][l] += w0[l] * rows[0][k][l];
            pair[k][l] += w1[l] * rows[1][k][l];
        }
    }
    let mut v = [[0f32; LANES]; 3];
    for c in 0..3 {
        for l in 0..LANES {
            v[c][l] = pair[c][l] + f[l] * (pair[c + 3][l] - pair[c][l]);
        }
    }
    if log {
        for vc in v.iter_mut() {
            for x in vc.iter_mut() {
                *x = skytables_formats::real::exp_fast(*x);
            }
        }
    }
    let mut out = [[0f32; 3]; LANES];
    for (l, o) in out.iter_mut().enumerate() {
        *o = [v[0][l], v[1][l], v[2][l]];
    }
    out
}
