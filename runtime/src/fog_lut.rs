//! Aerial perspective per frame, four targets at a time: what
//! [`crate::SkyLut`] is to [`crate::SkyView`], [`FogLut`] is to
//! [`FogView`]. The same per-frame grids (the aerial tables' and the
//! segment table's camera stage, [`crate::fog_view_len`] floats; log
//! tables held as base-2 logarithms), read per target with the
//! geometry four wide and each table's read in the vector unit, without
//! the single call's order of operations. Answers are the single call's
//! to rounding and the fast 2^x (test `fog_lut_matches_single_calls`).

use crate::fog::{
    FogFrame, FromTables, PIECE_SLACK, aerial_block, fill_fog_planes, geometric, root_mean,
};
use crate::load::{MAX_SCATTERERS, Sky};
use crate::simd::{Row6, exp2_fast4, lower_node, padded, phase4, positive_finite, view_cosines4};
use crate::view::LANES;
use crate::{FogView, fog_view_len};
use glam::{Vec3, Vec4, Vec4Swizzles};
use skytables_formats::layout::{AxisMapping, ChannelLayout};
use skytables_formats::{mapping, wide};
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it.
#[allow(unused_imports)]
use skytables_formats::Real;

/// Targets per block of [`FogLut::fog_xyz_batch`]: their geometry is
/// computed first, then their reads.
const BLOCK: usize = 64;

/// Aerial perspective from one camera with one sun, four targets at a
/// time from per-frame grids in a caller's buffer of
/// [`crate::fog_view_len`] floats (about 17 000 for the default tables).
/// Answers differ from [`Sky::fog_xyz`] by rounding and a fast 2^x; use
/// [`FogView`] where the single calls' bits are needed. Too small a
/// buffer: every query through a [`FogView`] on the tables.
#[derive(Debug)]
pub struct FogLut<'a, 'b> {
    sky: Sky<'a>,
    /// The camera and sun as given (the fallback answers as `Sky::fog`).
    given: (Vec3, Vec3),
    frame: FogFrame,
    aerial: &'b [f32],
    segment: &'b [f32],
    /// The aerial tables (the multiple first): log-encoded, phase.
    tables: usize,
    log: [bool; MAX_SCATTERERS + 1],
    phases: [(u32, f32); MAX_SCATTERERS],
    srgb: bool,
    k: Consts,
    ready: bool,
}

/// The frame's constants of the per-target geometry.
#[derive(Debug, Clone, Copy, Default)]
struct Consts {
    /// Aerial tables: view, azimuth and distance node counts, the
    /// distance axis' end (m), the floats of one block.
    aerial_n: [u32; 3],
    aerial_d_max: f32,
    block: usize,
    /// Segment table: end and distance node counts, the distance axis'
    /// end (m).
    segment_n: [u32; 2],
    segment_d_max: f32,
    /// ρ of the camera's altitude (the distance to its horizon), m.
    camera_rho: f32,
    /// Whether the aerial tables' third axis is the segment end (format
    /// 1.8; the view zenith cosine before), and the camera's altitude
    /// within them with its ρ, m.
    aerial_end: bool,
    aerial_h: f32,
    aerial_rho: f32,
    /// Segments longer than this (m) or ending beyond the atmosphere
    /// (target radius² above `top2`, m²) take the single call's pieces.
    long_d: f32,
    top2: f32,
}

impl<'a, 'b> FogLut<'a, 'b> {
    /// Prepares the grids for a camera at `camera` (planet-centred, m)
    /// with the sun along `to_sun` (any length), in `buffer` (at least
    /// [`crate::fog_view_len`] floats).
    pub fn new(sky: &Sky<'a>, camera: Vec3, to_sun: Vec3, buffer: &'b mut [f32]) -> Self {
        let frame = sky.fog_frame(
            sky.position_radius(camera),
            crate::coords::unit(to_sun, Vec3::Z),
        );
        let mut log = [false; MAX_SCATTERERS + 1];
        let mut phases = [(0u32, 0f32); MAX_SCATTERERS];
        log[0] = sky.aerial_multiple.log;
        let mut tables = 1;
        for (k, (t, code, g)) in sky.aerial_single.iter().flatten().enumerate() {
            log[k + 1] = t.log;
            phases[k] = (*code, *g);
            tables += 1;
        }
        let mut lut = FogLut {
            sky: *sky,
            given: (camera, to_sun),
            frame,
            aerial: &[],
            segment: &[],
            tables,
            log,
            phases,
            srgb: sky.layout == ChannelLayout::LinearSrgb,
            k: Consts::default(),
            ready: false,
        };
        let need = fog_view_len(sky);
        // A spectral file answers through the single calls (FogView).
        if buffer.len() < need || sky.spectral.is_some() {
            return lut;
        }
        let block = aerial_block(&sky.aerial_multiple);
        fill_fog_planes(sky, &frame, &mut buffer[..need]);
        // The aerial blocks, then the multiple table's second sun slab
        // (dusk), the single tables' second sun slabs (the shadow band),
        // then the segment plane.
        let (aerial, segment) = buffer[..need].split_at_mut(block * 2 * tables);
        // Log tables as base-2 logarithms (the reads' 2^x).
        for (log, plane) in log.iter().zip(aerial.chunks_exact_mut(block)) {
            if *log {
                for x in plane.iter_mut() {
                    *x *= core::f32::consts::LOG2_E;
                }
            }
        }
        let a = &sky.aerial_multiple.axes;
        let s = &sky.segment_depth.axes;
        let h = frame.seg_h.max(0.0);
        lut.k = Consts {
            aerial_n: [a[2].count, a[3].count, a[4].count],
            aerial_d_max: a[4].hi as f32,
            block,
            segment_n: [s[1].count, s[2].count],
            segment_d_max: s[2].hi as f32,
            camera_rho: (h * (2.0 * sky.planet_radius_m + h)).sqrt(),
            aerial_end: a[2].mapping == AxisMapping::SegmentEnd,
            aerial_h: frame.aerial_h.max(0.0),
            aerial_rho: {
                let ha = frame.aerial_h.max(0.0);
                (ha * (2.0 * sky.planet_radius_m + ha)).sqrt()
            },
            long_d: sky.fog_piece_m() * PIECE_SLACK,
            top2: sky.top_radius_m * sky.top_radius_m,
        };
        lut.aerial = aerial;
        lut.segment = segment;
        lut.ready = true;
        lut
    }

    /// [`Sky::fog_xyz`] from this camera and sun toward `target`
    /// (planet-centred, m): (in-scattered radiance, CIE XYZ W m⁻² sr⁻¹;
    /// transmittance per channel). Four targets' work: use the batch for
    /// many.
    pub fn fog_xyz(&self, target: Vec3) -> (Vec3, Vec3) {
        let mut out = [(Vec3::ZERO, Vec3::ONE)];
        self.fog_xyz_batch(&[target], &mut out);
        out[0]
    }

    /// [`FogLut::fog_xyz`] for many targets: `out[i]` for `targets[i]`
    /// (up to the shorter slice), in blocks of 64 (every target's
    /// geometry first, then every target's reads).
    pub fn fog_xyz_batch(&self, targets: &[Vec3], out: &mut [(Vec3, Vec3)]) {
        let n = targets.len().min(out.len());
        let (targets, out) = (&targets[..n], &mut out[..n]);
        if !self.ready {
            // The tables through a view on an empty buffer.
            let view = FogView::new(&self.sky, self.given.0, self.given.1, &mut []);
            for (o, t) in out.iter_mut().zip(targets) {
                *o = view.fog_xyz(*t);
            }
            return;
        }
        const GROUPS: usize = BLOCK / LANES;
        for (t, o) in targets.chunks(BLOCK).zip(out.chunks_mut(BLOCK)) {
            let cells: [Cells; GROUPS] = core::array::from_fn(|g| {
                let group = t.get(g * LANES..).unwrap_or(&[]);
                self.cells(&padded(&group[..group.len().min(LANES)]))
            });
            for (g, (cell, group)) in cells.iter().zip(o.chunks_mut(LANES)).enumerate() {
                let r = self.read(cell);
                for (o, r) in group.iter_mut().zip(r) {
                    *o = r;
                }
                // Segments longer than one read of the tables, or ending
                // above the atmosphere: the single call's pieces
                // (`Sky::fog_beyond`).
                if cell.long != 0 {
                    for (l, o) in group.iter_mut().enumerate() {
                        if cell.long & (1 << l) != 0 {
                            let target = t[g * LANES + l];
                            let (i, tr) = self.sky.fog_in_frame(&self.frame, FromTables, target);
                            *o = (self.sky.channels_to_xyz(i.to_array()), tr);
                        }
                    }
                }
            }
        }
    }

    /// Four targets' geometry: their aerial cells (the rows' offsets, the
    /// (zenith, azimuth) weights, the distance weight), the phases, their
    /// segment cells, and the distances.
    #[inline(always)]
    fn cells(&self, targets: &[Vec3; LANES]) -> Cells {
        let f = &self.frame;
        let k = &self.k;
        let c = f.camera;
        let one = Vec4::ONE;
        let zero = Vec4::ZERO;
        let t = targets;
        let tx = Vec4::new(t[0].x, t[1].x, t[2].x, t[3].x);
        let ty = Vec4::new(t[0].y, t[1].y, t[2].y, t[3].y);
        let tz = Vec4::new(t[0].z, t[1].z, t[2].z, t[3].z);
        // Non-finite targets read as the camera (no fog).
        let finite = tx.is_finite_mask() & ty.is_finite_mask() & tz.is_finite_mask();
        let dx = Vec4::select(finite, tx - c.x, zero);
        let dy = Vec4::select(finite, ty - c.y, zero);
        let dz = Vec4::select(finite, tz - c.z, zero);
        let d = (dx * dx + dy * dy + dz * dz).sqrt();
        let valid = d.cmpgt(zero) & d.is_finite_mask();
        let safe_d = Vec4::select(valid, d, one);
        let (vx, vy, vz) = (dx / safe_d, dy / safe_d, dz / safe_d);
        let (mu, nu, cos_phi) = view_cosines4((vx, vy, vz), f.up, f.to_sun, f.mu_s);
        // The aerial cell: zenith (quadratic about the horizontal),
        // azimuth (linear in cos φ), distance (quadratic from 0).
        let [nm, np, nd] = k.aerial_n.map(|n| n as f32);
        let da = d.min(Vec4::splat(k.aerial_d_max));
        let rg = self.sky.planet_radius_m;
        let e2 = (Vec4::splat(f.seg_rho2) + d * (d + mu * (2.0 * f.seg_r))).max(zero);
        let h_end = e2 / ((e2 + Vec4::splat(rg * rg)).sqrt() + rg);
        // Where each segment ends on the segment table's end axis, and on
        // the aerial tables' (the same fraction when both tables share the
        // camera's altitude and the distance axis' end).
        let seg_dt = d.min(Vec4::splat(k.segment_d_max));
        let seg_u = end_fraction4(h_end, seg_dt, (f.seg_h.max(0.0), k.camera_rho), rg);
        let [xm, xp, xd] = self.aerial_coords(mu, cos_phi, da, (h_end, seg_u));
        let (im, ip, id) = (
            lower_node(xm, Vec4::splat(nm - 1.0)),
            lower_node(xp, Vec4::splat(np - 1.0)),
            lower_node(xd, Vec4::splat(nd - 1.0)),
        );
        let (fm, fp, fd) = (xm - im, xp - ip, xd - id);
        let (sp, sm) = (3.0 * nd, 3.0 * nd * np);
        let aerial = im * sm + ip * sp + id * 3.0;
        let seg = self.segment_cell(d, seg_u);
        let mut phase = [[0f32; LANES]; MAX_SCATTERERS];
        for (p, (code, g)) in phase.iter_mut().zip(&self.phases).take(self.tables - 1) {
            *p = phase4(*code, *g, nu).to_array();
        }
        Cells {
            aerial: index(aerial),
            zenith_azimuth: [
                ((one - fm) * (one - fp)).to_array(),
                ((one - fm) * fp).to_array(),
                (fm * (one - fp)).to_array(),
                (fm * fp).to_array(),
            ],
            distance: fd.to_array(),
            steps: [sp as usize, sm as usize],
            phase,
            segment: index(seg.offset),
            end: [(one - seg.end).to_array(), seg.end.to_array()],
            length: seg.length.to_array(),
            valid: valid.bitmask(),
            long: ((d.cmpgt(Vec4::splat(k.long_d))
                | (tx * tx + ty * ty + tz * tz).cmpgt(Vec4::splat(k.top2)))
                & valid)
                .bitmask(),
            d: [
                d.to_array(),
                da.to_array(),
                seg.dt.to_array(),
                seg.d0.to_array(),
                seg.d1.to_array(),
            ],
            per_metre: seg.per_metre,
        }
    }

    /// Four targets' coordinates on the aerial tables' zenith (or segment
    /// end), azimuth and distance axes, from the view's zenith cosine
    /// `mu`, its cosine of azimuth from the sun's, the distance read `da`
    /// (m, capped at the table's), and where each segment ends (`h_end`, m
    /// above the ground, and `seg_u`, the segment table's end fraction).
    #[inline(always)]
    fn aerial_coords(
        &self,
        mu: Vec4,
        cos_phi: Vec4,
        da: Vec4,
        (h_end, seg_u): (Vec4, Vec4),
    ) -> [Vec4; 3] {
        let (f, k) = (&self.frame, &self.k);
        let (one, zero) = (Vec4::ONE, Vec4::ZERO);
        let lanes = |v: Vec4| wide::f32x4::new(v.to_array());
        let vec4 = |v: wide::f32x4| Vec4::from_array(v.to_array());
        let rg = self.sky.planet_radius_m;
        let xm = if k.aerial_end {
            let u = if f.end_shared {
                seg_u
            } else {
                end_fraction4(h_end, da, (k.aerial_h, k.aerial_rho), rg)
            };
            end_node4(u, k.aerial_n[0])
        } else {
            vec4(mapping::x4::cosine_quadratic_coord(
                k.aerial_n[0],
                lanes(mu),
            ))
        };
        // The azimuth: uniform in cos φ, or about a core
        // ([`mapping::azimuth_core_coord`], four wide).
        let az = &self.sky.aerial_multiple.k.azimuth;
        let xp = if az.cored {
            let s2 = ((one - cos_phi) * 0.5).clamp(zero, one);
            ((s2 + Vec4::splat(az.core_sq)).sqrt() - Vec4::splat(az.core)) * az.scale
        } else {
            vec4(mapping::x4::cos_phi_coord(lanes(cos_phi), k.aerial_n[1]))
        };
        let xd = vec4(mapping::x4::distance_quadratic_coord(
            lanes(da),
            k.aerial_d_max,
            k.aerial_n[2],
        ));
        [xm, xp, xd]
    }

    /// Four segments' cells in the segment table (lengths `d`, m, ending
    /// at fractions `end_u` of the table's end axis for this camera and
    /// length, [`end_fraction4`]): where each ends and its length.
    #[inline(always)]
    fn segment_cell(&self, d: Vec4, end_u: Vec4) -> SegmentCell {
        let k = &self.k;
        let (one, zero) = (Vec4::ONE, Vec4::ZERO);
        let dt = d.min(Vec4::splat(k.segment_d_max));
        let [ne, nsd] = k.segment_n.map(|n| n as f32);
        let xe = end_node4(end_u, k.segment_n[0]);
        let xs = (dt / k.segment_d_max).clamp(zero, one).sqrt() * (nsd - 1.0).max(0.0);
        let ie = lower_node(xe, Vec4::splat(ne - 1.0));
        let is = lower_node(xs, Vec4::splat(nsd - 1.0));
        let (fe, fs) = (xe - ie, xs - is);
        let segment = (ie * nsd + is) * 3.0;
        // The distance nodes around the segment's length (quadratic axis).
        let u0 = is / (nsd - 1.0).max(1.0);
        let u1 = (is + one) / (nsd - 1.0).max(1.0);
        let (d0, d1) = (u0 * u0 * k.segment_d_max, u1 * u1 * k.segment_d_max);
        let per_metre = is.cmplt(Vec4::splat(0.5)) | d.cmpgt(Vec4::splat(k.segment_d_max));
        SegmentCell {
            offset: segment,
            end: fe,
            length: fs,
            dt,
            d0,
            d1,
            per_metre: per_metre.bitmask(),
        }
    }

    /// Four targets' fog from their cells.
    #[inline(always)]
    fn read(&self, c: &Cells) -> [(Vec3, Vec3); LANES] {
        let mut out = [(Vec3::ZERO, Vec3::ONE); LANES];
        let (Some(last_a), Some(last_s)) = (
            self.aerial.len().checked_sub(6),
            self.segment.len().checked_sub(6),
        ) else {
            return out;
        };
        let [sp, sm] = c.steps;
        let nd = self.k.segment_n[1] as usize;
        let dusk = self.frame.dusk_sun_weight >= 0.0;
        let shadow = self.frame.shadow_sun_weight >= 0.0;
        for (l, o) in out.iter_mut().enumerate() {
            if c.valid & (1 << l) == 0 {
                continue;
            }
            let w = c.zenith_azimuth.map(|w| w[l]);
            let at = c.aerial[l];
            let rows = [at, at + sp, at + sm, at + sm + sp];
            let mut per_metre = Vec4::ZERO;
            // In the shadow band the single tables are read in
            // `shadow_correction` instead.
            let tables = if shadow { 1 } else { self.tables };
            for t in 0..tables {
                let v = self.plane(&rows, w, t * self.k.block, c.distance[l], last_a);
                let v = if self.log[t] { exp2_fast4(v) } else { v };
                let p = if t == 0 { 1.0 } else { c.phase[t - 1][l] };
                per_metre += v * p;
            }
            if dusk {
                per_metre += self.dusk_correction(&rows, w, c.distance[l], last_a);
            }
            if shadow {
                per_metre += self.shadow_correction(&rows, w, c, l, last_a);
            }
            let [d, da, dt, d0, d1] = c.d.map(|x| x[l]);
            let inscatter = positive_finite(per_metre * da).xyz();
            // The segment's optical depth: per metre at its two length
            // nodes (end interpolated); in the first interval and past the
            // table the per-metre value, elsewhere the depth itself
            // interpolated in length.
            let mut acc = Row6::ZERO;
            for (k, w) in [c.end[0][l], c.end[1][l]].iter().enumerate() {
                let at = c.segment[l] + k * nd * 3;
                acc.add_scaled(*w, Row6::clamped_to(self.segment, at, last_s));
            }
            let (lo, hi) = (acc.lo, acc.hi.yzww());
            let tau = if c.per_metre & (1 << l) != 0 {
                (lo + Vec4::splat(c.length[l]) * (hi - lo)) * d
            } else {
                let (t0, t1) = (lo * d0, hi * d1);
                t0 + (t1 - t0) * ((dt - d0) / (d1 - d0))
            };
            let tau = positive_finite(tau);
            let transmittance = exp2_fast4(tau * -core::f32::consts::LOG2_E).xyz();
            let inscatter = if self.srgb {
                self.sky.channels_to_xyz(inscatter.to_array())
            } else {
                inscatter
            };
            *o = (inscatter, transmittance.min(Vec3::ONE));
        }
        out
    }

    /// One aerial plane (at float offset `base`) at a target: its four
    /// (zenith, azimuth) rows weighted by `w`, then linear in distance
    /// (`distance` the upper node's weight), still encoded.
    #[inline(always)]
    fn plane(
        &self,
        rows: &[usize; 4],
        w: [f32; 4],
        base: usize,
        distance: f32,
        last: usize,
    ) -> Vec4 {
        let mut acc = Row6::ZERO;
        for (r, w) in rows.iter().zip(w) {
            acc.add_scaled(w, Row6::clamped_to(self.aerial, base + r, last));
        }
        acc.lo + Vec4::splat(distance) * (acc.hi.yzww() - acc.lo)
    }

    /// Aerial plane `t`'s lower and upper sun slabs at a target (the upper
    /// slabs follow the planes, one block each: `fill_fog_planes`).
    #[inline(always)]
    fn slabs(
        &self,
        rows: &[usize; 4],
        w: [f32; 4],
        t: usize,
        distance: f32,
        last: usize,
    ) -> (Vec4, Vec4) {
        let block = self.k.block;
        (
            self.plane(rows, w, t * block, distance, last),
            self.plane(rows, w, (self.tables + t) * block, distance, last),
        )
    }

    /// At dusk, what the multiple table's two sun slabs combined
    /// geometrically (as `Sky::fog` does) add to the lower slab, which
    /// [`FogLut::read`]'s loop read as plane 0: a cold path, so that the
    /// day's loop is the same code as before it existed.
    #[cold]
    #[inline(never)]
    fn dusk_correction(&self, rows: &[usize; 4], w: [f32; 4], distance: f32, last: usize) -> Vec4 {
        let (lo, hi) = self.slabs(rows, w, 0, distance, last);
        let both = Vec3::from_array(geometric(lo, hi, self.frame.dusk_sun_weight)).extend(0.0);
        both - Vec4::new(lo.x, lo.y, lo.z, 0.0)
    }

    /// In the shadow band, the single tables' part (phase applied): each
    /// one's two sun slabs combined by their square roots, as `Sky::fog`
    /// does ([`FogLut::read`]'s loop reads the multiple table alone
    /// there): a cold path, as [`FogLut::dusk_correction`].
    #[cold]
    #[inline(never)]
    fn shadow_correction(
        &self,
        rows: &[usize; 4],
        w: [f32; 4],
        c: &Cells,
        l: usize,
        last: usize,
    ) -> Vec4 {
        let mut sum = Vec4::ZERO;
        for t in 1..self.tables {
            let (lo, hi) = self.slabs(rows, w, t, c.distance[l], last);
            sum += root_mean(lo, hi, self.frame.shadow_sun_weight) * c.phase[t - 1][l];
        }
        Vec4::new(sum.x, sum.y, sum.z, 0.0)
    }
}

/// Four exactly held non-negative integers (float offsets below 2^23) as
/// indices: + 2^23 puts them in the mantissa's low bits.
#[inline(always)]
fn index(v: Vec4) -> [usize; LANES] {
    (v + Vec4::splat(8_388_608.0))
        .to_array()
        .map(|o| (o.to_bits() & 0x7f_ffff) as usize)
}

/// Four segments' cells in the segment table ([`FogLut::segment_cell`]).
#[derive(Clone, Copy)]
struct SegmentCell {
    /// Float offset of the first row; the upper end row's and the upper
    /// length node's weights.
    offset: Vec4,
    end: Vec4,
    length: Vec4,
    /// The length clamped to the table and the two length nodes (m).
    dt: Vec4,
    d0: Vec4,
    d1: Vec4,
    /// Lanes whose depth is per metre × length (bit per lane).
    per_metre: u32,
}

/// Four targets' cells ([`FogLut::cells`]).
#[derive(Clone, Copy)]
struct Cells {
    /// Float offset of each target's first aerial row within a block.
    aerial: [usize; LANES],
    /// The four (zenith, azimuth) rows' weights, zenith the higher bit.
    zenith_azimuth: [[f32; LANES]; 4],
    /// The upper distance node's weight.
    distance: [f32; LANES],
    /// Floats between azimuth rows and between zenith rows.
    steps: [usize; 2],
    phase: [[f32; LANES]; MAX_SCATTERERS],
    /// Float offset of each target's first segment row; the two end rows'
    /// weights; the upper length node's weight.
    segment: [usize; LANES],
    end: [[f32; LANES]; 2],
    length: [f32; LANES],
    /// Lanes with a target away from the camera (bit per lane).
    valid: u32,
    /// Lanes whose segment is longer than one read of the tables or ends
    /// beyond the atmosphere (bit per lane).
    long: u32,
    /// Length, aerial length (clamped to its table), segment length
    /// (clamped to its table), the two length nodes (m).
    d: [[f32; LANES]; 5],
    /// Lanes whose depth is per metre × length (bit per lane).
    per_metre: u32,
}

/// Fractions of a segment-end axis' span ([`mapping::segment_end_fraction`],
/// four wide) of segments `dt` m long ending at altitudes `h_end` (m), from
/// a camera at altitude `h` whose horizon is `camera_rho` m away, on a
/// planet of radius `rg` (m).
#[inline(always)]
fn end_fraction4(h_end: Vec4, dt: Vec4, (h, camera_rho): (f32, f32), rg: f32) -> Vec4 {
    let (one, zero) = (Vec4::ONE, Vec4::ZERO);
    let e = (dt - Vec4::splat(camera_rho)).max(zero);
    let lo = Vec4::select(
        dt.cmpgt(Vec4::splat(camera_rho)),
        e * e / ((Vec4::splat(rg * rg) + e * e).sqrt() + rg),
        zero,
    );
    let hi = dt + h;
    let span = hi - lo;
    let u2 = Vec4::select(
        span.cmpgt(zero),
        ((h_end - lo) / Vec4::select(span.cmpgt(zero), span, one)).clamp(zero, one),
        zero,
    );
    u2.sqrt()
}

/// Node coordinates on a segment-end axis of `n` nodes at fractions `u`
/// ([`end_fraction4`]): the axis' spacing as the mapping takes it (at
/// least 2 nodes).
#[inline(always)]
fn end_node4(u: Vec4, n: u32) -> Vec4 {
    let ne = n as f32;
    (u * (ne.max(2.0) - 1.0)).min(Vec4::splat((ne - 1.0).max(0.0)))
}
