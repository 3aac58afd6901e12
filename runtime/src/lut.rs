//! The sky-view lookup table: one camera position and one sun (a frame),
//! the sky tables reduced once to 2-D grids over view directions (the
//! role of Hillaire 2020's sky-view LUT, on this crate's own view
//! parameterisation), so that each pixel costs one cell computation, a
//! bilinear read per table and the phase functions at the exact
//! scattering angle.
//!
//! The grids are the tables' own (view, azimuth) nodes and hold the
//! tables' own encoding (base-2 logarithms where the table is
//! log-encoded), so the bilinear read is the table's own interpolation.
//! What differs from [`Sky::radiance_xyz`] is rounding and the fast
//! 2^x (relative 10⁻⁵): measured by the test
//! `sky_lut_matches_single_calls` and in docs/accuracy.md. Where the
//! single calls' bits are needed, use [`SkyView`].

use crate::coords::SkyGeometry;
use crate::load::{AzimuthConsts, MAX_SCATTERERS, Sky, Table4};
use crate::simd::{exp2_fast4, lower_node, padded, phase4, positive_finite, view_cosines4};
use crate::view::{LANES, SkyView, plane_encoded, sky_view_len, view_phi};
use glam::{Vec3, Vec4, Vec4Swizzles};
use skytables_formats::layout::ChannelLayout;
use skytables_formats::{mapping, wide};

/// Views per block of [`SkyLut::radiance_xyz_batch`]: their cells are
/// computed first, then read.
const BLOCK: usize = 64;

/// One table's (view, azimuth) grid: its view axis' ground-hitting and
/// sky halves (nodes uniform in the table's view coordinate; rows
/// `0..ground` then `ground..ground + sky`) and its azimuth nodes (from
/// cos φ = 1 to −1, uniform in cos φ or in sin(φ/2), as the table's).
#[derive(Debug, Clone, Copy, Default)]
struct Grid {
    ground: usize,
    sky: usize,
    azimuth: usize,
    /// The azimuth axis' constants (uniform in cos φ, or with a core),
    /// its `scale` per node: (√(1 + c²) − c)⁻¹, so the coordinate is the
    /// axis' fraction.
    az: AzimuthConsts,
}

impl Grid {
    /// The grid of `t`'s last two axes, split as [`view_phi`] splits them.
    fn of(t: &Table4<'_>) -> Grid {
        let nv = t.axes[2].count as usize;
        Grid {
            ground: nv / 2,
            sky: nv - nv / 2,
            azimuth: t.axes[3].count as usize,
            az: AzimuthConsts {
                scale: t.k.azimuth.scale / (t.axes[3].count.max(2) - 1) as f32,
                ..t.k.azimuth
            },
        }
    }

    fn nodes(&self) -> usize {
        (self.ground + self.sky) * self.azimuth
    }

    /// cos φ at azimuth node `j`.
    fn node_cos_phi(&self, j: usize) -> f32 {
        let n = self.azimuth.max(2);
        match self.az.cored {
            true => mapping::azimuth_core_value(n as u32, self.az.core as f64, j as f64) as f32,
            false => 1.0 - 2.0 * j as f32 / (n - 1) as f32,
        }
    }

    /// The azimuth's fraction of the axis ([0, 1]) at `x` = (1 − cos φ)/2
    /// = sin²(φ/2): `x` itself on an axis uniform in cos φ, (√(x + c²) −
    /// c)(√(1 + c²) − c)⁻¹ on one with a core
    /// ([`mapping::azimuth_core_coord`] over n − 1).
    #[inline(always)]
    fn azimuth_fraction(&self, x: Vec4) -> Vec4 {
        match self.az.cored {
            true => {
                ((x.max(Vec4::ZERO) + Vec4::splat(self.az.core_sq)).sqrt()
                    - Vec4::splat(self.az.core))
                    * self.az.scale
            }
            false => x,
        }
    }
}

/// The LUT's layout: the multiple-scattering table's grid (one vector of
/// 4 floats per node, the last 0), then the single-scattering tables'
/// shared grid (`singles` vectors per node, before their phase
/// functions), in the file's channels.
#[derive(Debug, Clone, Copy, Default)]
struct Shape {
    multiple: Grid,
    single: Grid,
    singles: usize,
}

impl Shape {
    fn of(sky: &Sky<'_>) -> Shape {
        let first = sky.single.iter().flatten().next();
        Shape {
            multiple: Grid::of(&sky.multiple),
            single: first.map(|s| Grid::of(&s.0)).unwrap_or_default(),
            singles: sky.single.iter().flatten().count(),
        }
    }

    /// Floats of the multiple table's grid (where the singles' start).
    fn multiple_floats(&self) -> usize {
        4 * self.multiple.nodes()
    }

    /// Floats of the whole LUT.
    fn floats(&self) -> usize {
        self.multiple_floats() + 4 * self.singles * self.single.nodes()
    }
}

/// How many floats [`SkyLut::new`] needs for `sky`'s tables: a
/// [`SkyView`]'s planes ([`sky_view_len`]) and the grids: 13 440 for the
/// default tables (53 KiB).
pub fn sky_lut_len(sky: &Sky<'_>) -> usize {
    sky_view_len(sky) + Shape::of(sky).floats()
}

/// The sky seen from one position with one sun, as lookup tables over
/// view directions: for each view, a bilinear read per table at the
/// view's (view cosine, azimuth) cell and the phase functions at the
/// exact scattering angle, so the sun's aureole is as sharp as the single
/// call's. Answers differ from [`Sky::radiance_xyz`] by rounding and a
/// fast 2^x (measured in docs/accuracy.md); use [`SkyView`] where the
/// single calls' bits are needed. Holds no allocation: the LUT lives in a
/// caller's buffer of [`sky_lut_len`] floats.
#[derive(Debug)]
pub struct SkyLut<'a, 'b> {
    view: SkyView<'a, 'b>,
    /// The multiple table's grid and the single tables' (see [`Shape`]).
    multiple: &'b [f32],
    single: &'b [f32],
    shape: Shape,
    /// Each single-scattering table's phase (code, g), in table order.
    phases: [(u32, f32); MAX_SCATTERERS],
    /// Whether the multiple and the single tables are log-encoded.
    multiple_log: bool,
    single_log: [bool; MAX_SCATTERERS],
    /// The file's channels are linear sRGB (converted to XYZ per view).
    srgb: bool,
    /// The LUT was filled; otherwise every query goes through the view.
    ready: bool,
}

impl<'a, 'b> SkyLut<'a, 'b> {
    /// Prepares the LUT for a viewer at `position` (planet-centred, m)
    /// with the sun along `to_sun` (any length), in `buffer` (at least
    /// [`sky_lut_len`] floats). With fewer, or a viewer in space, it still
    /// answers, through [`SkyView`] (and so through the 4-D lookups).
    /// About 3 000 node sums for the default file.
    pub fn new(sky: &Sky<'a>, position: Vec3, to_sun: Vec3, buffer: &'b mut [f32]) -> Self {
        let shape = Shape::of(sky);
        let view_len = sky_view_len(sky).min(buffer.len());
        let (planes, rest) = buffer.split_at_mut(view_len);
        let view = SkyView::new(sky, position, to_sun, planes);
        let mut phases = [(0u32, 0f32); MAX_SCATTERERS];
        let mut single_log = [false; MAX_SCATTERERS];
        for ((p, l), (t, code, g)) in phases
            .iter_mut()
            .zip(single_log.iter_mut())
            .zip(sky.single.iter().flatten())
        {
            *p = (*code, *g);
            *l = t.log;
        }
        let mut lut = SkyLut {
            view,
            multiple: &[],
            single: &[],
            shape,
            phases,
            multiple_log: sky.multiple.log,
            single_log,
            srgb: sky.layout == ChannelLayout::LinearSrgb,
            ready: false,
        };
        let need = shape.floats();
        if !lut.view.ready || rest.len() < need {
            return lut;
        }
        let rest = &mut rest[..need];
        fill(&lut.view, &shape, rest);
        let rest: &'b [f32] = rest;
        (lut.multiple, lut.single) = rest.split_at(shape.multiple_floats().min(rest.len()));
        lut.ready = true;
        lut
    }

    /// Sky radiance (CIE XYZ, W m⁻² sr⁻¹ per channel) from this LUT's
    /// position and sun along `view` (any length; the single call's input
    /// rules). Four views' work: use the batch for many.
    pub fn radiance_xyz(&self, view: Vec3) -> Vec3 {
        let mut out = [Vec3::ZERO];
        self.radiance_xyz_batch(&[view], &mut out);
        out[0]
    }

    /// [`SkyLut::radiance_xyz`] for many views: `out[i]` for `views[i]`
    /// (up to the shorter slice). Views go in blocks of 64: first every
    /// view's cells (the geometry, four wide), then every view's reads, so
    /// that the geometry's square-root and division chains of many views
    /// overlap.
    pub fn radiance_xyz_batch(&self, views: &[Vec3], out: &mut [Vec3]) {
        let n = views.len().min(out.len());
        let (views, out) = (&views[..n], &mut out[..n]);
        if !self.ready {
            self.view.radiance_xyz_batch(views, out);
            return;
        }
        match self.shape.singles {
            0 => self.batch::<0>(views, out),
            1 => self.batch::<1>(views, out),
            2 => self.batch::<2>(views, out),
            3 => self.batch::<3>(views, out),
            4 => self.batch::<4>(views, out),
            5 => self.batch::<5>(views, out),
            6 => self.batch::<6>(views, out),
            7 => self.batch::<7>(views, out),
            _ => self.batch::<MAX_SCATTERERS>(views, out),
        }
    }

    /// [`SkyLut::radiance_xyz_batch`] with the count of single tables `S`
    /// as a constant (each cell row a fixed-size array).
    fn batch<const S: usize>(&self, views: &[Vec3], out: &mut [Vec3]) {
        const GROUPS: usize = BLOCK / LANES;
        for (v, o) in views.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            // Every group's cells (past the views, for a short last
            // block, those of straight up, unused).
            let cells: [Cells<S>; GROUPS] = core::array::from_fn(|g| {
                let group = v.get(g * LANES..).unwrap_or(&[]);
                self.cells(&padded(&group[..group.len().min(LANES)]))
            });
            for (cell, group) in cells.iter().zip(o.chunks_mut(LANES)) {
                let r = self.read(cell);
                if let Ok(whole) = <&mut [Vec3; LANES]>::try_from(&mut *group) {
                    *whole = r;
                } else {
                    for (o, r) in group.iter_mut().zip(r) {
                        *o = r;
                    }
                }
            }
        }
    }

    /// Four views' radiance from their cells: each view's bilinear read of
    /// every table, decoded, the single tables weighted by their phases.
    #[inline(always)]
    fn read<const S: usize>(&self, cells: &Cells<S>) -> [Vec3; LANES] {
        let sh = &self.shape;
        let (multiple, single) = (self.multiple, self.single);
        let down_m = 4 * sh.multiple.azimuth;
        let down_s = 4 * S * sh.single.azimuth;
        let mut out = [Vec3::ZERO; LANES];
        for l in 0..LANES {
            let m = &cells.multiple;
            let (top, bottom) = (
                row::<1>(multiple, m.base[l]),
                row::<1>(multiple, m.base[l] + down_m),
            );
            let v = bilinear(top, bottom, m, l, 0);
            let mut acc = if self.multiple_log { exp2_fast4(v) } else { v };
            if S > 0 {
                let s = &cells.single;
                let (top, bottom) = (
                    row::<S>(single, s.base[l]),
                    row::<S>(single, s.base[l] + down_s),
                );
                for c in 0..S {
                    let v = bilinear(top, bottom, s, l, c);
                    let v = if self.single_log[c] { exp2_fast4(v) } else { v };
                    acc += v * cells.phase[c][l];
                }
            }
            let v = positive_finite(acc).xyz();
            out[l] = if self.srgb {
                self.view.sky.channels_to_xyz(v.to_array())
            } else {
                v
            };
        }
        out
    }

    /// The four views' cells in both grids and each single table's phase.
    #[inline(always)]
    fn cells<const S: usize>(&self, views: &[Vec3; LANES]) -> Cells<S> {
        let f = &self.view.frame;
        let x = Vec4::new(views[0].x, views[1].x, views[2].x, views[3].x);
        let y = Vec4::new(views[0].y, views[1].y, views[2].y, views[3].y);
        let z = Vec4::new(views[0].z, views[1].z, views[2].z, views[3].z);
        // Unit views; zero, NaN and infinite ones read as straight up.
        let len = (x * x + y * y + z * z).sqrt();
        let ok = len.is_finite_mask() & len.cmpgt(Vec4::splat(1e-30));
        let x = Vec4::select(ok, x / len, Vec4::ZERO);
        let y = Vec4::select(ok, y / len, Vec4::ZERO);
        let z = Vec4::select(ok, z / len, Vec4::ONE);
        let (mu, nu, cos_phi) = view_cosines4((x, y, z), f.up, f.to_sun, f.mu_s);
        // Sky::view_split's lane form: where each view falls within its
        // half of the view axis (the same bits as the single call).
        let sky = self.view.sky;
        let (g4, x4) = mapping::x4::view_split_fraction(
            &sky.geo,
            sky.planet_radius_m,
            sky.top_radius_m,
            f.r,
            f.rho2,
            f.rho,
            wide::f32x4::new(mu.to_array()),
        );
        let x4 = mapping::x4::split_position(sky.view_root, x4);
        let g4 = g4.to_array();
        let ground = glam::BVec4A::new(
            g4[0].to_bits() != 0,
            g4[1].to_bits() != 0,
            g4[2].to_bits() != 0,
            g4[3].to_bits() != 0,
        );
        let view_x = Vec4::from_array(x4.to_array());
        let azimuth_x = Vec4::from_array(
            mapping::x4::cos_phi_coord(wide::f32x4::new(cos_phi.to_array()), 2).to_array(),
        );
        let mut phase = [[0f32; LANES]; S];
        for (p, (code, g)) in phase.iter_mut().zip(&self.phases) {
            *p = phase4(*code, *g, nu).to_array();
        }
        let sh = &self.shape;
        let (multiple_x, single_x) = (
            sh.multiple.azimuth_fraction(azimuth_x),
            sh.single.azimuth_fraction(azimuth_x),
        );
        Cells {
            multiple: Cell::at(&sh.multiple, 4, ground, view_x, multiple_x),
            single: Cell::at(&sh.single, 4 * S, ground, view_x, single_x),
            phase,
        }
    }
}

/// Four views' cell in one grid: the float offset of each view's first
/// node and the four corner weights.
#[derive(Clone, Copy)]
struct Cell {
    base: [usize; LANES],
    weights: [[f32; LANES]; 4],
}

impl Cell {
    /// The cell of views at `view_x` (within their half, [0, 1]; `ground`
    /// the ground-hitting half) and `azimuth_x` (the azimuth's fraction of
    /// the axis: (1 − cos φ)/2 on a grid uniform in cos φ, [`Grid::azimuth_fraction`] on one with a core) in `grid`,
    /// whose nodes are `stride` floats.
    #[inline(always)]
    fn at(grid: &Grid, stride: usize, ground: glam::BVec4A, view_x: Vec4, azimuth_x: Vec4) -> Cell {
        let one = Vec4::ONE;
        let (g, s) = (grid.ground as f32, grid.sky as f32);
        let last_view = Vec4::select(ground, Vec4::splat(g - 1.0), Vec4::splat(s - 1.0));
        let last_azimuth = Vec4::splat(grid.azimuth as f32 - 1.0);
        let xv = view_x * last_view;
        let xa = azimuth_x * last_azimuth;
        let iv = lower_node(xv, last_view);
        let ia = lower_node(xa, last_azimuth);
        let (fv, fa) = (xv - iv, xa - ia);
        let row = Vec4::select(ground, Vec4::ZERO, Vec4::splat(g)) + iv;
        // The first node's float offset, an integer below 2^23 held
        // exactly: + 2^23 puts it in the mantissa's low bits.
        let offset = (row * grid.azimuth as f32 + ia) * stride as f32 + 8_388_608.0;
        Cell {
            base: offset
                .to_array()
                .map(|o| (o.to_bits() & 0x7f_ffff) as usize),
            weights: [
                ((one - fv) * (one - fa)).to_array(),
                ((one - fv) * fa).to_array(),
                (fv * (one - fa)).to_array(),
                (fv * fa).to_array(),
            ],
        }
    }
}

/// Four views' cells ([`SkyLut::cells`]) for `S` single tables.
#[derive(Clone, Copy)]
struct Cells<const S: usize> {
    multiple: Cell,
    single: Cell,
    phase: [[f32; LANES]; S],
}

/// Component `c` of lane `l` bilinearly from the cell's rows.
#[inline(always)]
fn bilinear<const N: usize>(
    top: ([Vec4; N], [Vec4; N]),
    bottom: ([Vec4; N], [Vec4; N]),
    cell: &Cell,
    l: usize,
    c: usize,
) -> Vec4 {
    let w = &cell.weights;
    top.0[c] * w[0][l] + top.1[c] * w[1][l] + bottom.0[c] * w[2][l] + bottom.1[c] * w[3][l]
}

/// The two nodes of `N` vectors at float `at` of `data`, the offset
/// clamped into it (a cell's offset is inside: the clamp lets the reads
/// go unchecked); zeros if `data` is shorter than two nodes.
#[inline(always)]
fn row<const N: usize>(data: &[f32], at: usize) -> ([Vec4; N], [Vec4; N]) {
    let Some(last) = data.len().checked_sub(8 * N) else {
        return ([Vec4::ZERO; N], [Vec4::ZERO; N]);
    };
    let o = at.min(last);
    let floats = &data[o..o + 8 * N];
    (
        core::array::from_fn(|c| Vec4::from_slice(&floats[4 * c..4 * c + 4])),
        core::array::from_fn(|c| Vec4::from_slice(&floats[4 * (N + c)..4 * (N + c) + 4])),
    )
}

/// The LUT's nodes from the view's planes: each table at each of its
/// grid's nodes through [`plane_encoded`] (the table's own interpolation
/// at its own node: the node's plane value), in its encoding with
/// logarithms in base 2; non-finite values as 2⁻¹²⁶ (log) or 0.
fn fill(view: &SkyView<'_, '_>, shape: &Shape, out: &mut [f32]) {
    let sky = &view.sky;
    let (multiple, single) = out.split_at_mut(shape.multiple_floats().min(out.len()));
    fill_grid(view, &shape.multiple, multiple, &mut |g, node| {
        let m = &sky.multiple;
        put(
            node,
            plane_encoded(view.planes, m, &view_phi(m, g), 0),
            m.log,
        );
    });
    let Some((first, _, _)) = sky.single.iter().flatten().next() else {
        return;
    };
    let plane = (first.axes[2].count * first.axes[3].count * 3) as usize;
    fill_grid(view, &shape.single, single, &mut |g, node| {
        let vp = view_phi(first, g);
        let mut at = view.plane_m;
        for ((table, _, _), v) in sky.single.iter().flatten().zip(node.chunks_exact_mut(4)) {
            put(v, plane_encoded(view.planes, table, &vp, at), table.log);
            at += plane;
        }
    });
}

/// Calls `node` with each node's geometry and floats, in the grid's order.
fn fill_grid(
    view: &SkyView<'_, '_>,
    grid: &Grid,
    out: &mut [f32],
    node: &mut dyn FnMut(&SkyGeometry, &mut [f32]),
) {
    let f = &view.frame;
    let stride = out.len() / grid.nodes().max(1);
    if stride == 0 {
        return;
    }
    let mut nodes = out.chunks_exact_mut(stride);
    for (ground, count) in [(true, grid.ground), (false, grid.sky)] {
        for i in 0..count {
            for j in 0..grid.azimuth {
                let Some(floats) = nodes.next() else {
                    return;
                };
                let g = SkyGeometry {
                    sun_a: f.sun_a,
                    rho: f.rho,
                    ground,
                    view_x: i as f32 / (count.max(2) - 1) as f32,
                    cos_phi: grid.node_cos_phi(j),
                };
                node(&g, floats);
            }
        }
    }
}

/// One node's vector: `v`'s channels, as base-2 logarithms if `log`.
fn put(node: &mut [f32], v: Vec4, log: bool) {
    let (scale, zero) = if log {
        (core::f32::consts::LOG2_E, -126.0)
    } else {
        (1.0, 0.0)
    };
    let v = v
        .to_array()
        .map(|x| if x.is_finite() { x * scale } else { zero });
    if let Some(n) = node.get_mut(..4) {
        n.copy_from_slice(&[v[0], v[1], v[2], 0.0]);
    }
}
