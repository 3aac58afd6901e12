//! Aerial perspective (fog) in two stages, like the sky's ([`crate::view`]):
//! first over the camera's corners, which every target of a frame shares
//! (the aerial tables' (sun, radius) corners and the segment table's
//! radius corners), then over the target's own (view zenith, azimuth,
//! distance) or (segment end, distance) corners. [`Sky::fog`] runs both
//! stages per call; [`FogView`] does the first once per frame into a
//! caller's buffer, so each target costs the second stage alone, with
//! results identical to [`Sky::fog`] (the same operations in the same
//! order).

use crate::coords::{cos_phi_from, phase_value, unit};
use crate::load::{SegmentColumns, Sky, Table3, Table5};
use crate::simd::{Corners, Row6, decode4, first_stage, first_stage_block, xyz};
use glam::{Mat3, Vec3, Vec4, Vec4Swizzles};
use skytables_formats::interp::AxisCoord;
use skytables_formats::layout::AxisMapping;
use skytables_formats::mapping;
use skytables_formats::real::exp_fast;
// `sqrt` through `Real` (libm) in no_std builds; with the `std` feature
// std's inherent float methods shadow it.
#[allow(unused_imports)]
use skytables_formats::Real;

/// The most table reads one fog query makes for a segment longer than
/// the tables' distance axis ([`Sky::fog_beyond`]): 64 pieces, 6 400 km
/// with the default 100 km tables.
pub(crate) const MAX_FOG_PIECES: usize = 64;

/// A long segment's piece that would start this far below the ground (m)
/// ends the segment: it runs through the planet to a hidden target.
const HIDDEN_DEPTH_M: f32 = 1000.0;

/// A segment up to this factor longer than one read of the tables is read
/// as one piece: a target placed at the tables' distance (terrain cut at
/// the fog distance) lands a few ulps beyond it, and a second piece of a
/// few centimetres would cost a second read for nothing (its light and
/// depth are below 10⁻⁶ of the first's).
pub(crate) const PIECE_SLACK: f32 = 1.0 + 1e-6;

/// Two adjacent nodes' corners as (lower node, weights (1 − f, f)) of a
/// split coordinate, and the upper node's weight.
#[inline(always)]
fn pair(c: AxisCoord) -> (usize, [f32; 2]) {
    let (i, f) = c.split();
    (i as usize, [1.0 - f, f])
}

/// Everything of a fog query that depends on the camera and the sun only.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FogFrame {
    /// Camera on or above the ground, planet-centred, m.
    pub camera: Vec3,
    pub to_sun: Vec3,
    pub up: Vec3,
    pub mu_s: f32,
    /// The aerial tables' (sun, radius) corners.
    pub aerial: Corners<4>,
    /// The segment table's radius corners.
    pub segment: Corners<2>,
    /// At dusk (both sun nodes of the aerial tables below the horizon) the
    /// upper sun node's weight, for the multiple table's geometric blend
    /// in the sun axis ([`dusk_value`]); negative otherwise.
    pub dusk_sun_weight: f32,
    /// Below [`SHADOW_BAND_TOP_SUN_COS`](crate::load::SHADOW_BAND_TOP_SUN_COS) (the sun interval's upper node
    /// under it) the upper sun node's weight, for the single tables'
    /// square-root blend in the sun axis ([`shadow_value`]); negative
    /// otherwise.
    pub shadow_sun_weight: f32,
    /// The aerial tables' radius corners at the lower and at the upper sun
    /// node (the multiple table's two slabs at dusk, [`dusk_value`], and
    /// the single tables' in the shadow band, [`shadow_value`]).
    pub dusk: [Corners<2>; 2],
    /// Segment geometry: radius at least the ground's, ρ² = r² − R², the
    /// camera's altitude within the table.
    pub seg_r: f32,
    pub seg_rho2: f32,
    pub seg_h: f32,
    /// The camera's altitude within the aerial tables (m), for their
    /// segment-end axis.
    pub aerial_h: f32,
    /// Whether the aerial tables' segment-end axis sits at the segment
    /// table's fraction (the same camera altitude within both and the
    /// same distance axis' end): the fraction is computed once.
    pub end_shared: bool,
}

/// Where the second stage reads its first-stage rows (a type per source,
/// so each query path is compiled without the other's branch).
pub(crate) trait FogRows: Copy {
    /// Aerial table number `plane` (0 the multiple table, k + 1 single
    /// table k): its row at `at` within a (zenith, azimuth, distance) block.
    fn aerial(
        &self,
        f: &FogFrame,
        table: &Table5<'_>,
        plane: usize,
        block: usize,
        at: usize,
    ) -> Row6;
    /// The segment table's row at `at` within its (end, distance) plane.
    fn segment(&self, f: &FogFrame, table: &Table3<'_>, at: usize) -> Row6;
    /// Aerial table `plane`'s rows at `at` at the lower and the upper sun
    /// node (each interpolated over the radius alone; [`two_slabs`]: the
    /// multiple table at dusk, the single tables in the shadow band).
    fn slab_rows(
        &self,
        f: &FogFrame,
        table: &Table5<'_>,
        plane: usize,
        block: usize,
        at: usize,
    ) -> (Row6, Row6);
}

/// The tables, through the frame's corners.
#[derive(Clone, Copy)]
pub(crate) struct FromTables;

impl FogRows for FromTables {
    #[inline(always)]
    fn slab_rows(
        &self,
        f: &FogFrame,
        table: &Table5<'_>,
        _: usize,
        _: usize,
        at: usize,
    ) -> (Row6, Row6) {
        let [lo, hi] = &f.dusk;
        (
            first_stage(table.data, lo, at),
            first_stage(table.data, hi, at),
        )
    }
    #[inline(always)]
    fn aerial(&self, f: &FogFrame, table: &Table5<'_>, _: usize, _: usize, at: usize) -> Row6 {
        first_stage(table.data, &f.aerial, at)
    }
    #[inline(always)]
    fn segment(&self, f: &FogFrame, table: &Table3<'_>, at: usize) -> Row6 {
        first_stage(table.data, &f.segment, at)
    }
}

/// A [`FogView`]'s planes: the aerial tables' blocks (multiple first, then
/// each single table) and the segment table's plane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct FromPlanes<'p> {
    aerial: &'p [f32],
    /// Each aerial table's upper sun slab, one block each in the order of
    /// `aerial` (the multiple table's at dusk, the single tables' in the
    /// shadow band; there `aerial` holds the lower slabs).
    upper: &'p [f32],
    segment: &'p [f32],
}

impl FogRows for FromPlanes<'_> {
    #[inline(always)]
    fn slab_rows(
        &self,
        _: &FogFrame,
        _: &Table5<'_>,
        plane: usize,
        block: usize,
        at: usize,
    ) -> (Row6, Row6) {
        let at = plane * block + at;
        (
            Row6::clamped(self.aerial, at),
            Row6::clamped(self.upper, at),
        )
    }
    #[inline(always)]
    fn aerial(&self, _: &FogFrame, _: &Table5<'_>, plane: usize, block: usize, at: usize) -> Row6 {
        Row6::clamped(self.aerial, plane * block + at)
    }
    #[inline(always)]
    fn segment(&self, _: &FogFrame, _: &Table3<'_>, at: usize) -> Row6 {
        Row6::clamped(self.segment, at)
    }
}

impl Sky<'_> {
    /// The fog frame of a camera (position and radius from
    /// [`Sky::position_radius`]) and a unit sun direction.
    #[inline]
    pub(crate) fn fog_frame(&self, (c, r): (Vec3, f32), s: Vec3) -> FogFrame {
        // As view_coords computes them (the view-independent part).
        let up = c / r;
        let mu_s = s.dot(up).clamp(-1.0, 1.0);
        let rg = self.planet_radius_m;
        // The aerial tables' (sun, radius) corners.
        let t = &self.aerial_multiple;
        let a = &t.axes;
        let n = [a[0].count, a[1].count, a[2].count, a[3].count, a[4].count];
        let ra = r.max(rg);
        let rho = ((ra - rg) * (ra + rg)).max(0.0).sqrt();
        let aerial_h = (ra - rg).min(a[1].hi as f32 - rg);
        let cs = mapping::sun_coord_from_fraction(self.sun_a(mu_s), t.k.sun_inv_big_a, n[0]);
        let cr = mapping::radius_coord_from_rho(rho, t.k.radius_inv_h, n[1]);
        let (i0, g0) = pair(AxisCoord::full(cs, n[0]));
        let (i1, g1) = pair(AxisCoord::full(cr, n[1]));
        let s1 = 3 * (n[2] * n[3] * n[4]) as usize;
        let s0 = s1 * n[1] as usize;
        let base = i0 * s0 + i1 * s1;
        let aerial = Corners {
            offsets: [base, base + s1, base + s0, base + s0 + s1],
            weights: [g0[0] * g1[0], g0[0] * g1[1], g0[1] * g1[0], g0[1] * g1[1]],
        };
        let slab = |first: usize| Corners {
            offsets: [first, first + s1],
            weights: g1,
        };
        let dusk = [slab(base), slab(base + s0)];
        let dusk_sun_weight = if !t.log && (i0 + 1) as f32 <= t.k.sun_horizon_x {
            g0[1]
        } else {
            -1.0
        };
        let shadow_sun_weight = if (i0 + 1) as f32 <= t.k.shadow_band_x {
            g0[1]
        } else {
            -1.0
        };
        // The segment table's radius corners.
        let t = &self.segment_depth;
        let a = &t.axes;
        let seg_r = r.max(rg);
        let seg_rho2 = ((seg_r - rg) * (seg_r + rg)).max(0.0);
        let seg_h = (seg_r - rg).min(a[0].hi as f32 - rg);
        let cr = mapping::radius_coord_from_rho(seg_rho2.sqrt(), t.radius_inv_h, a[0].count);
        let (ir, gr) = pair(AxisCoord::full(cr, a[0].count));
        let s0 = 3 * (a[1].count * a[2].count) as usize;
        let segment = Corners {
            offsets: [ir * s0, (ir + 1) * s0],
            weights: gr,
        };
        FogFrame {
            camera: c,
            to_sun: s,
            up,
            mu_s,
            aerial,
            segment,
            dusk_sun_weight,
            shadow_sun_weight,
            dusk,
            seg_r,
            seg_rho2,
            seg_h,
            aerial_h,
            end_shared: aerial_h == seg_h && self.aerial_multiple.axes[4].hi == a[2].hi,
        }
    }

    /// Aerial perspective toward `target` from the frame's camera:
    /// [`Sky::fog`]'s per-target part, reading its first-stage rows from
    /// the tables or a view's planes. The segment ends at the top of the
    /// atmosphere (beyond it there is no air); a segment longer than the
    /// tables' distance axis is answered piece by piece
    /// ([`Sky::fog_beyond`]).
    #[inline(always)]
    pub(crate) fn fog_in_frame<R: FogRows>(
        &self,
        f: &FogFrame,
        rows: R,
        target: Vec3,
    ) -> (Vec3, Vec3) {
        let c = f.camera;
        let t = if target.is_finite() { target } else { c };
        let delta = t - c;
        let d = delta.length();
        if !(d > 0.0) || !d.is_finite() {
            return (Vec3::ZERO, Vec3::ONE);
        }
        let v = delta / d;
        // A target inside the atmosphere: the segment is inside (the shell's
        // outer sphere is convex). Beyond its top: clipped there.
        let top = self.top_radius_m;
        let d = if t.length_squared() <= top * top {
            d
        } else {
            d.min(self.distance_in_air(c, v))
        };
        if d <= self.fog_piece_m() * PIECE_SLACK {
            return self.fog_piece(f, rows, v, d);
        }
        self.fog_long(f, rows, v, d)
    }

    /// [`Sky::fog_in_frame`] for a segment of `d` m longer than one read
    /// of the tables (kept out of line: the common short segment's path
    /// stays small).
    #[inline(never)]
    fn fog_long<R: FogRows>(&self, f: &FogFrame, rows: R, v: Vec3, d: f32) -> (Vec3, Vec3) {
        let c = f.camera;
        let piece = self.fog_piece_m();
        let (near, t_near) = self.fog_piece(f, rows, v, piece);
        let mut attenuation = None;
        let columns = self.columns.map(|cols| {
            let c1 = segment_columns(&cols, f, self.planet_radius_m, v.dot(f.up), piece);
            let first = fold_columns(&cols, &c1);
            let ratio = t_near / first.transmittance.max(Vec3::splat(f32::MIN_POSITIVE));
            attenuation = first.attenuation.map(|a| rows_scaled(a, ratio));
            (cols, c1, first.transmittance)
        });
        let start = Start {
            inscatter: near,
            transmittance: t_near,
            columns,
            attenuation,
        };
        self.fog_beyond(c + v * piece, v, f.to_sun, d - piece, start)
    }

    /// The longest segment one read of the fog tables answers: the shorter
    /// of the aerial tables' and the segment table's distance axes, m.
    #[inline(always)]
    pub(crate) fn fog_piece_m(&self) -> f32 {
        let aerial = self.aerial_multiple.axes[4].hi as f32;
        let segment = self.segment_depth.axes[2].hi as f32;
        aerial.min(segment)
    }

    /// Distance (m) from `c` (planet-centred, m) along the unit `v` to
    /// where the ray leaves the atmosphere; infinite for a point above
    /// its top (a camera in space keeps its whole segment).
    #[inline(always)]
    pub(crate) fn distance_in_air(&self, c: Vec3, v: Vec3) -> f32 {
        let r = c.length();
        let top = self.top_radius_m;
        if !(r <= top) || !(r > 0.0) {
            return f32::INFINITY;
        }
        mapping::distance_to_top(r, (c.dot(v) / r).clamp(-1.0, 1.0), top)
    }

    /// The fog of a segment whose first piece, [`Sky::fog_piece_m`] long,
    /// is `start`, going on for `length` m from `p` (planet-centred, m)
    /// along the unit `v`, the sun along the unit `s`: pieces of the tables'
    /// length read from successive cameras along the segment, each piece's
    /// in-scatter seen through the air before it, S = S₁ + A₁·S₂ +
    /// A₁₂·S₃ + … with A the in-scatter fold's attenuation of the columns before
    /// the piece (format 1.9, [`attenuated`]: the far piece's spectrum
    /// within each channel, reconstructed from its channels, attenuated
    /// bin by bin), else (files before 1.9) the channels' transmittance
    /// T₁, T₁₂, … per channel. The transmittance to the end of piece
    /// k is T₁·F(C₁ + … + C_k)/F(C₁) with the pieces' column densities C
    /// and their fold F (format 1.3: a channel's transmittance is a
    /// sunlight-weighted average over wavelengths, which does not multiply
    /// across pieces as the columns add), else the product of the pieces'
    /// transmittances. A piece that starts above the aerial tables'
    /// highest camera and rises (a long segment climbing out of the air) is
    /// the sky tables' difference ([`Sky::fog_above_tables`]); a piece in
    /// space coming down skips to the top of the atmosphere, and a segment
    /// that runs [`HIDDEN_DEPTH_M`] into the planet (a hidden target) ends
    /// there. At most [`MAX_FOG_PIECES`] pieces; a longer rest is read as
    /// the tables' last distance.
    fn fog_beyond(&self, p: Vec3, v: Vec3, s: Vec3, length: f32, start: Start<'_>) -> (Vec3, Vec3) {
        let piece = self.fog_piece_m();
        let r_top = self.aerial_multiple.axes[1].hi as f32;
        let (mut p, mut rest) = (p, length);
        let (mut inscatter, mut transmittance) = (start.inscatter, start.transmittance);
        let mut columns = start.columns;
        let mut attenuation = start.attenuation;
        for k in 0..MAX_FOG_PIECES {
            // Through the planet (a hidden target): nothing more is seen.
            if !(p.length() >= self.planet_radius_m - HIDDEN_DEPTH_M) {
                break;
            }
            let (q, r) = self.position_radius(p);
            if r > self.top_radius_m && v.dot(q) < 0.0 {
                // Coming down from space: no air until the top.
                let Some(e) = self.enter_atmosphere(q, v) else {
                    break;
                };
                let skip = (e - q).length();
                if !(skip < rest) {
                    break;
                }
                rest -= skip;
                p = e;
                continue;
            }
            if r > r_top && v.dot(q) >= 0.0 {
                let (si, ti) = self.fog_above_tables(q, v, s, rest);
                return (
                    inscatter + attenuated(attenuation, transmittance, si),
                    transmittance * ti,
                );
            }
            let len = if k + 1 == MAX_FOG_PIECES {
                rest
            } else {
                rest.min(piece)
            };
            let f = self.fog_frame((q, r), s);
            let (si, ti) = self.fog_piece(&f, FromTables, v, len);
            inscatter += attenuated(attenuation, transmittance, si);
            transmittance = match columns.as_mut() {
                Some((cols, sum, first)) => {
                    let ck = segment_columns(cols, &f, self.planet_radius_m, v.dot(f.up), len);
                    for (a, b) in sum.iter_mut().zip(ck) {
                        *a += b;
                    }
                    let folded = fold_columns(cols, sum);
                    let first = first.max(Vec3::splat(f32::MIN_POSITIVE));
                    attenuation = folded
                        .attenuation
                        .map(|a| rows_scaled(a, start.transmittance / first));
                    let ratio = folded.transmittance / first;
                    start.transmittance * ratio.clamp(Vec3::ZERO, Vec3::ONE)
                }
                None => transmittance * ti,
            };
            rest -= len;
            if !(rest > 0.0) {
                break;
            }
            p += v * len;
        }
        (inscatter, transmittance)
    }

    /// The sky tables' difference for a rising segment of `length` m from
    /// `q` (planet-centred, m, above the aerial tables' highest camera)
    /// along the unit `v`: S = L(q) − T(q→e)·L(e) with L the sky's
    /// radiance along `v` ([`Sky::radiance`]; a rising ray never meets the
    /// ground) and T(q→e) = T_top(q)/T_top(e) (Bruneton 2017's aerial
    /// perspective). A segment that reaches the top sees L(e) = 0 and
    /// T_top(e) = 1.
    fn fog_above_tables(&self, q: Vec3, v: Vec3, s: Vec3, length: f32) -> (Vec3, Vec3) {
        let sky_q = Vec3::from_array(self.radiance(q, v, s));
        let t_q = self.transmittance_to_top(q, v);
        let e = q + v * length;
        if !(e.length() < self.top_radius_m - 1.0) {
            return (sky_q, t_q);
        }
        let sky_e = Vec3::from_array(self.radiance(e, v, s));
        let t_e = self.transmittance_to_top(e, v);
        let t = (t_q / t_e.max(Vec3::splat(f32::MIN_POSITIVE))).clamp(Vec3::ZERO, Vec3::ONE);
        ((sky_q - t * sky_e).max(Vec3::ZERO), t)
    }

    /// One read of the fog tables: the segment of `d` m from the frame's
    /// camera along the unit `v` (in-scatter per channel, transmittance
    /// per channel). Beyond the tables' distance the in-scatter reads as
    /// at it and the transmittance extrapolates the last per-metre depth.
    #[inline(always)]
    fn fog_piece<R: FogRows>(&self, f: &FogFrame, rows: R, v: Vec3, d: f32) -> (Vec3, Vec3) {
        // The per-view part of view_coords.
        let mu = v.dot(f.up).clamp(-1.0, 1.0);
        let nu = v.dot(f.to_sun).clamp(-1.0, 1.0);
        let sines2 = (1.0 - mu * mu) * (1.0 - f.mu_s * f.mu_s);
        let cos_phi = cos_phi_from(sines2, nu, mu, f.mu_s);
        let full_d = d;
        let rg = self.planet_radius_m;
        let h_end = self.end_altitude(f, mu, full_d);
        // Where the segment ends on the segment table's end axis, and on
        // the aerial tables' (the same fraction when both tables share
        // the camera's altitude and the distance axis' end).
        let seg_d = full_d.min(self.segment_depth.axes[2].hi as f32);
        let seg_u = mapping::segment_end_fraction(rg, f.seg_h, seg_d, h_end);
        let d = d.min(self.aerial_multiple.axes[4].hi as f32);
        let table = &self.aerial_multiple;
        let cv = if table.axes[2].mapping == AxisMapping::SegmentEnd {
            let u = if f.end_shared {
                seg_u
            } else {
                mapping::segment_end_fraction(rg, f.aerial_h, d, h_end)
            };
            u * (table.axes[2].count.max(2) - 1) as f32
        } else {
            mapping::cosine_quadratic_coord(table.axes[2].count, mu)
        };
        let (rows_at, weights, last) = aerial_target(table, cv, cos_phi, d);
        let block = aerial_block(&self.aerial_multiple);
        let target_rows = (rows_at, weights, last);
        let mut per_m = if f.dusk_sun_weight >= 0.0 {
            dusk_value(&self.aerial_multiple, f, rows, (block, &target_rows))
        } else {
            aerial_value(&self.aerial_multiple, f, rows, 0, block, &target_rows)
        };
        if f.shadow_sun_weight >= 0.0 {
            self.singles_in_shadow(f, rows, (block, nu), &target_rows, &mut per_m);
        } else {
            for (k, (table, code, g)) in self.aerial_single.iter().flatten().enumerate() {
                let p = phase_value(*code, *g, nu);
                let v = aerial_value(table, f, rows, k + 1, block, &target_rows);
                for ch in 0..3 {
                    per_m[ch] += p * v[ch];
                }
            }
        }
        let inscatter = Vec3::from_array(per_m.map(|x| {
            let v = x * d;
            if v.is_finite() && v > 0.0 { v } else { 0.0 }
        }));
        (
            inscatter,
            self.segment_transmittance(f, rows, seg_u, full_d),
        )
    }

    /// The single tables' part of [`Sky::fog_piece`] in the shadow band
    /// ([`shadow_value`] per table, times its phase function of `nu`),
    /// added to `per_m`: cold and not inlined, so the day's loop is the
    /// code it was before the band existed.
    #[cold]
    #[inline(never)]
    fn singles_in_shadow<R: FogRows>(
        &self,
        f: &FogFrame,
        rows: R,
        (block, nu): (usize, f32),
        target_rows: &([usize; 4], [f32; 4], f32),
        per_m: &mut [f32; 3],
    ) {
        for (k, (table, code, g)) in self.aerial_single.iter().flatten().enumerate() {
            let p = phase_value(*code, *g, nu);
            let v = shadow_value(table, f, rows, (k + 1, block), target_rows);
            for ch in 0..3 {
                per_m[ch] += p * v[ch];
            }
        }
    }

    /// The end altitude (m) of the segment of `d` m from the frame's
    /// camera along zenith cosine `mu`: from r_q² − R² = ρ² + d(d + 2rμ),
    /// through the conjugate so it keeps its precision near the ground.
    #[inline(always)]
    fn end_altitude(&self, f: &FogFrame, mu: f32, d: f32) -> f32 {
        let rg = self.planet_radius_m;
        let e2 = (f.seg_rho2 + d * (d + 2.0 * f.seg_r * mu)).max(0.0);
        e2 / ((e2 + rg * rg).sqrt() + rg)
    }
    /// Number of aerial tables (multiple and each single one).
    #[inline]
    pub(crate) fn fog_aerial_planes(&self) -> usize {
        1 + self.aerial_single.iter().flatten().count()
    }

    /// Transmittance of the straight segment of length `d` (m) from the
    /// frame's camera that ends at fraction `end_u` of the segment
    /// table's end axis ([`mapping::segment_end_fraction`]), from the
    /// segment optical-depth table (per metre, over camera radius, where
    /// the segment ends and its length; first stage over the radius from
    /// `rows`). Segments longer than the
    /// table's distance extrapolate its last per-metre depth.
    #[inline(always)]
    fn segment_transmittance<R: FogRows>(&self, f: &FogFrame, rows: R, end_u: f32, d: f32) -> Vec3 {
        let t: &Table3<'_> = &self.segment_depth;
        let a = &t.axes;
        let n = [a[0].count, a[1].count, a[2].count];
        let d_max = a[2].hi as f32;
        let dt = d.min(d_max);
        let ce = end_u * (n[1].max(2) - 1) as f32;
        let cd = (dt / d_max).clamp(0.0, 1.0).sqrt() * (n[2] - 1) as f32;
        let (ie, ge) = pair(AxisCoord::full(ce, n[1]));
        let (i, fd) = AxisCoord::full(cd, n[2]).split();
        let mut acc = Row6::ZERO;
        for (k, w) in ge.iter().enumerate() {
            let at = ((ie + k) * n[2] as usize + i as usize) * 3;
            let row = rows.segment(f, t, at);
            acc.add_scaled(*w, row);
        }
        let (lo, hi) = (xyz(acc.lo), xyz(acc.hi.yzww()));
        // Per-metre depth at the two distance nodes around d (radius and
        // end interpolated). Between nodes i ≥ 1 the optical depth τ = x·d
        // itself is interpolated linearly in d, so it grows with d whenever
        // the nodes' depths do (physics: it cannot fall along a ray); in
        // the first interval, from d = 0, the per-metre value is, so 1 m
        // reads the local extinction.
        let node_d = |k: u32| {
            let u = k as f32 / (n[2] - 1) as f32;
            d_max * u * u
        };
        let (d0, d1) = (node_d(i), node_d(i + 1));
        let mut out = [0f32; 3];
        for c in 0..3 {
            let tau = if i == 0 || d > d_max {
                (lo[c] + fd * (hi[c] - lo[c])) * d
            } else {
                let (t0, t1) = (lo[c] * d0, hi[c] * d1);
                t0 + (dt - d0) / (d1 - d0) * (t1 - t0)
            };
            let tau = if tau.is_finite() && tau > 0.0 {
                tau
            } else {
                0.0
            };
            out[c] = exp_fast(-tau);
        }
        Vec3::from_array(out)
    }

    /// Aerial perspective between a camera and a terrain point (both
    /// planet-centred, m), sun along `to_sun`: (in-scattered radiance
    /// W m⁻² sr⁻¹ per channel added in front of the point, transmittance
    /// per channel by which the point's own radiance is multiplied).
    /// Segments of any length: longer than the baked fog distance they
    /// are read in pieces of it (each from its own camera along the
    /// segment), and beyond the top of the atmosphere
    /// there is no air. Cameras above the aerial tables' highest radius
    /// read as at it.
    pub fn fog(&self, camera: Vec3, target: Vec3, to_sun: Vec3) -> (Vec3, Vec3) {
        if let Some(sp) = &self.spectral {
            let (i, t) = self.fold_pair(sp, |s| {
                let (i, t) = s.fog(camera, target, to_sun);
                (i.to_array(), t.to_array())
            });
            return (Vec3::from_array(i), Vec3::from_array(t));
        }
        let f = self.fog_frame(self.position_radius(camera), unit(to_sun, Vec3::Z));
        self.fog_in_frame(&f, FromTables, target)
    }

    /// [`Sky::fog`] for many targets from one camera and sun; identical to
    /// the single calls (the camera's part computed once).
    pub fn fog_batch(
        &self,
        camera: Vec3,
        targets: &[Vec3],
        to_sun: Vec3,
        out: &mut [(Vec3, Vec3)],
    ) {
        if self.spectral.is_some() {
            for (o, t) in out.iter_mut().zip(targets) {
                *o = self.fog(camera, *t, to_sun);
            }
            return;
        }
        let f = self.fog_frame(self.position_radius(camera), unit(to_sun, Vec3::Z));
        for (o, t) in out.iter_mut().zip(targets) {
            *o = self.fog_in_frame(&f, FromTables, *t);
        }
    }
}

/// One aerial table's value (decoded, per metre) at a target's rows:
/// the second stage over the (zenith, azimuth) rows of the first stage
/// (from the table through the frame's corners, or from plane `plane` of
/// a view), then the distance lerp.
#[inline(always)]
fn aerial_value<R: FogRows>(
    table: &Table5<'_>,
    f: &FogFrame,
    rows: R,
    plane: usize,
    block: usize,
    (rows_at, weights, last): &([usize; 4], [f32; 4], f32),
) -> [f32; 3] {
    let mut acc = Row6::ZERO;
    for k in 0..4 {
        let row = rows.aerial(f, table, plane, block, rows_at[k]);
        acc.add_scaled(weights[k], row);
    }
    let (lo, hi) = (acc.lo, acc.hi.yzww());
    decode4(lo + Vec4::splat(*last) * (hi - lo), table.log)
}

/// [`aerial_value`] of the multiple table at dusk (both sun nodes below
/// the horizon): each sun node's slab interpolated linearly over the
/// radius and the target's axes, then the two combined geometrically with
/// the upper node's weight. The light scattered more than once falls about
/// twice per degree of depression there, and a linear chord between sun
/// nodes 1.3° apart is 10 % too bright midway (dusk fog was +13 % in order
/// 2 and +17.5 % in orders ≥ 3 by median, session 15). Linear where a slab
/// is not positive. Cold and not inlined: the day's path stays as tight as
/// before it existed (inlined, it cost `FogView` 30 % more instructions per
/// target by day).
#[cold]
#[inline(never)]
fn dusk_value<R: FogRows>(
    table: &Table5<'_>,
    f: &FogFrame,
    rows: R,
    (block, target_rows): (usize, &([usize; 4], [f32; 4], f32)),
) -> [f32; 3] {
    let (a, b) = two_slabs(table, f, rows, (0, block), target_rows);
    geometric(a, b, f.dusk_sun_weight)
}

/// Aerial table `plane`'s value (still encoded, per metre) at a target's
/// rows at the lower and at the upper sun node: each slab interpolated
/// linearly over the radius and the target's axes ([`dusk_value`],
/// [`shadow_value`]).
#[inline(always)]
fn two_slabs<R: FogRows>(
    table: &Table5<'_>,
    f: &FogFrame,
    rows: R,
    (plane, block): (usize, usize),
    (rows_at, weights, last): &([usize; 4], [f32; 4], f32),
) -> (Vec4, Vec4) {
    let (mut lo, mut hi) = (Row6::ZERO, Row6::ZERO);
    for k in 0..4 {
        let (a, b) = rows.slab_rows(f, table, plane, block, rows_at[k]);
        lo.add_scaled(weights[k], a);
        hi.add_scaled(weights[k], b);
    }
    let at = |r: Row6| r.lo + Vec4::splat(*last) * (r.hi.yzww() - r.lo);
    (at(lo), at(hi))
}

/// [`aerial_value`] of a single table in the shadow band (the sun
/// interval below [`SHADOW_BAND_TOP_SUN_COS`](crate::load::SHADOW_BAND_TOP_SUN_COS)): each sun node's slab
/// interpolated linearly over the radius and the target's axes, then the
/// two combined by their square roots with the upper node's weight
/// ([`root_mean`]). Read from the cold [`Sky::singles_in_shadow`].
#[inline(always)]
fn shadow_value<R: FogRows>(
    table: &Table5<'_>,
    f: &FogFrame,
    rows: R,
    slab: (usize, usize),
    target_rows: &([usize; 4], [f32; 4], f32),
) -> [f32; 3] {
    let (a, b) = two_slabs(table, f, rows, slab, target_rows);
    xyz(root_mean(a, b, f.shadow_sun_weight))
}

/// ((1 − w)·√a + w·√b)² per lane, negative values read as 0: between a
/// lit sun node and a darker one, a blend between the linear chord (too
/// bright where the light falls off steeply) and the geometric one (0 at
/// a dark node).
#[inline(always)]
pub(crate) fn root_mean(a: Vec4, b: Vec4, w: f32) -> Vec4 {
    let r = a.max(Vec4::ZERO).sqrt() * (1.0 - w) + b.max(Vec4::ZERO).sqrt() * w;
    r * r
}

/// a^(1 − w) b^w per channel (lanes 0–2), linear where either is not
/// positive.
#[inline(always)]
pub(crate) fn geometric(a: Vec4, b: Vec4, w: f32) -> [f32; 3] {
    let mut out = [0f32; 3];
    for ch in 0..3 {
        let (x, y) = (a[ch], b[ch]);
        out[ch] = if x > 0.0 && y > 0.0 {
            (x.ln() * (1.0 - w) + y.ln() * w).exp()
        } else {
            x + w * (y - x)
        };
    }
    out
}

/// Floats in one aerial table's (view, azimuth, distance) block.
#[inline]
pub(crate) fn aerial_block(t: &Table5<'_>) -> usize {
    let a = &t.axes;
    3 * (a[2].count * a[3].count * a[4].count) as usize
}

/// The target's (segment end or view zenith, azimuth) rows within an
/// aerial block (offsets of each row's lower distance node, the third
/// axis the higher bit), their weights, and the upper distance node's
/// weight; `cm`: the coordinate on the third axis.
#[inline(always)]
fn aerial_target(t: &Table5<'_>, cm: f32, cos_phi: f32, d: f32) -> ([usize; 4], [f32; 4], f32) {
    let a = &t.axes;
    let n = [a[2].count, a[3].count, a[4].count];
    let cp = t.k.azimuth.coord(cos_phi, n[1]);
    let cd = mapping::distance_quadratic_coord(d, a[4].hi as f32, n[2]);
    let (im, gm) = pair(AxisCoord::full(cm, n[0]));
    let (ip, gp) = pair(AxisCoord::full(cp, n[1]));
    let (id, fd) = AxisCoord::full(cd, n[2]).split();
    let (sp, sm) = (3 * n[2] as usize, 3 * (n[2] * n[1]) as usize);
    let o = im * sm + ip * sp + id as usize * 3;
    (
        [o, o + sp, o + sm, o + sm + sp],
        [gm[0] * gp[0], gm[0] * gp[1], gm[1] * gp[0], gm[1] * gp[1]],
        fd,
    )
}

/// The fog's camera stage into `planes` ([`fog_view_len`] floats): each
/// aerial table's (view, azimuth, distance) block, the multiple table's
/// first, then the segment table's (end, distance) plane. Shared by
/// [`FogView`] and [`crate::FogLut`].
pub(crate) fn fill_fog_planes(sky: &Sky<'_>, frame: &FogFrame, planes: &mut [f32]) {
    let block = aerial_block(&sky.aerial_multiple);
    let tables = core::iter::once(&sky.aerial_multiple)
        .chain(sky.aerial_single.iter().flatten().map(|s| &s.0));
    let n = sky.fog_aerial_planes();
    let (aerial, rest) = planes.split_at_mut((n * block).min(planes.len()));
    let (upper, segment) = rest.split_at_mut((n * block).min(rest.len()));
    let [lo, hi] = &frame.dusk;
    let slabs = tables.zip(aerial.chunks_mut(block).zip(upper.chunks_mut(block)));
    for (i, (t, (plane, upper))) in slabs.enumerate() {
        // Two sun slabs for the multiple table at dusk and the single
        // tables in the shadow band (`two_slabs`).
        let two = if i == 0 {
            frame.dusk_sun_weight >= 0.0
        } else {
            frame.shadow_sun_weight >= 0.0
        };
        if two {
            first_stage_block(t.data, lo, block, plane);
            first_stage_block(t.data, hi, block, upper);
        } else {
            first_stage_block(t.data, &frame.aerial, block, plane);
            upper.fill(0.0);
        }
    }
    let seg = segment.len();
    first_stage_block(sky.segment_depth.data, &frame.segment, seg, segment);
}

/// How many floats [`FogView::new`] needs for `sky`'s tables: one
/// (view, azimuth, distance) block per aerial table, one more for the
/// multiple table's second sun node at dusk and one more per single table
/// for its second sun node in the shadow band (the sun below 6° above
/// the horizon),
/// and one (end, distance) plane of the segment table.
pub fn fog_view_len(sky: &Sky<'_>) -> usize {
    let a = &sky.segment_depth.axes;
    (2 * sky.fog_aerial_planes()) * aerial_block(&sky.aerial_multiple)
        + 3 * (a[1].count * a[2].count) as usize
}

/// Aerial perspective from one camera with one sun (a frame's): the
/// tables' camera stage done once, so each terrain point costs the
/// second stage only. Answers are identical to [`Sky::fog`]. Holds no
/// allocation: the planes live in a caller's buffer of [`fog_view_len`]
/// floats (20 736 for the default tables).
#[derive(Debug)]
pub struct FogView<'a, 'b> {
    sky: Sky<'a>,
    /// The camera and sun as given (a spectral file answers through
    /// [`Sky::fog`]).
    given: (Vec3, Vec3),
    frame: FogFrame,
    /// The planes, split once (`None` if the buffer was too small: every
    /// query then reads the tables, as [`Sky::fog`]).
    rows: Option<FromPlanes<'b>>,
}

impl<'a, 'b> FogView<'a, 'b> {
    /// Prepares the view from `camera` (planet-centred, m) with the sun
    /// along `to_sun`, writing the planes into `buffer` (at least
    /// [`fog_view_len`] floats; with fewer the view still answers, through
    /// the tables).
    pub fn new(sky: &Sky<'a>, camera: Vec3, to_sun: Vec3, buffer: &'b mut [f32]) -> Self {
        let frame = sky.fog_frame(sky.position_radius(camera), unit(to_sun, Vec3::Z));
        let need = fog_view_len(sky);
        let mut view = FogView {
            sky: *sky,
            given: (camera, to_sun),
            frame,
            rows: None,
        };
        if buffer.len() < need || sky.spectral.is_some() {
            return view;
        }
        fill_fog_planes(sky, &frame, &mut buffer[..need]);
        let planes: &'b [f32] = buffer;
        let block = aerial_block(&sky.aerial_multiple);
        let at = sky.fog_aerial_planes() * block;
        view.rows = planes.split_at_checked(at).and_then(|(aerial, rest)| {
            let (upper, segment) = rest.split_at_checked(at)?;
            Some(FromPlanes {
                aerial,
                upper,
                segment,
            })
        });
        view
    }

    /// [`Sky::fog`] from this view's camera and sun toward `target`
    /// (planet-centred, m): (in-scattered radiance W m⁻² sr⁻¹ per channel,
    /// transmittance per channel).
    #[inline]
    pub fn fog(&self, target: Vec3) -> (Vec3, Vec3) {
        if self.sky.spectral.is_some() {
            return self.sky.fog(self.given.0, target, self.given.1);
        }
        match self.rows {
            Some(rows) => self.sky.fog_in_frame(&self.frame, rows, target),
            None => self.sky.fog_in_frame(&self.frame, FromTables, target),
        }
    }

    /// [`FogView::fog`] with the in-scattered radiance as CIE XYZ.
    #[inline]
    pub fn fog_xyz(&self, target: Vec3) -> (Vec3, Vec3) {
        let (i, t) = self.fog(target);
        (self.sky.channels_to_xyz(i.to_array()), t)
    }

    /// [`FogView::fog`] for many targets: `out[i]` for `targets[i]`,
    /// identical to the single calls; writes `min(targets.len(),
    /// out.len())` results.
    pub fn fog_batch(&self, targets: &[Vec3], out: &mut [(Vec3, Vec3)]) {
        if self.sky.spectral.is_some() {
            return self.sky.fog_batch(self.given.0, targets, self.given.1, out);
        }
        match self.rows {
            Some(rows) => {
                for (o, t) in out.iter_mut().zip(targets) {
                    *o = self.sky.fog_in_frame(&self.frame, rows, *t);
                }
            }
            None => {
                for (o, t) in out.iter_mut().zip(targets) {
                    *o = self.sky.fog_in_frame(&self.frame, FromTables, *t);
                }
            }
        }
    }
}

/// A long segment's first piece ([`Sky::fog_beyond`]): its in-scatter and
/// transmittance, and with the file's segment columns, their table, the
/// piece's columns and their fold.
#[derive(Clone, Copy)]
struct Start<'a> {
    inscatter: Vec3,
    transmittance: Vec3,
    columns: Option<(SegmentColumns<'a>, [f32; MAX_CONSTITUENTS], Vec3)>,
    /// With an in-scatter fold (format 1.9): the first piece's
    /// attenuation of the next piece's in-scatter ([`attenuated`]).
    attenuation: Option<Mat3>,
}

/// The most constituents of a file (the segment columns' channels).
const MAX_CONSTITUENTS: usize = skytables_formats::spec::MAX_CONSTITUENTS as usize;

/// Column densities C_k = ∫ρ_k ds (relative density × m) of the segment of
/// `d` m from the frame's camera along zenith cosine `mu`, per
/// constituent, from the segment columns (kind 17: C_k/d over camera
/// radius, segment end and distance, read as the segment table is, the
/// column C = x·d interpolated in d between nodes so it grows with d).
/// Non-finite or negative values read as 0.
fn segment_columns(
    cols: &SegmentColumns<'_>,
    f: &FogFrame,
    planet: f32,
    mu: f32,
    d: f32,
) -> [f32; MAX_CONSTITUENTS] {
    let t = &cols.table;
    let a = &t.axes;
    let nk = cols.constituents.min(MAX_CONSTITUENTS);
    let n = [a[0].count, a[1].count, a[2].count];
    let (r, rho2) = (f.seg_r, f.seg_rho2);
    let h = (r - planet).min(a[0].hi as f32 - planet);
    let e2 = (rho2 + d * (d + 2.0 * r * mu)).max(0.0);
    let h_end = e2 / ((e2 + planet * planet).sqrt() + planet);
    let d_max = a[2].hi as f32;
    let dt = d.min(d_max);
    let cr = mapping::radius_coord_from_rho(rho2.sqrt(), t.radius_inv_h, n[0]);
    let ce = mapping::segment_end_coord(n[1], planet, h, dt, h_end);
    let cd = (dt / d_max).clamp(0.0, 1.0).sqrt() * (n[2] - 1) as f32;
    let (ir, gr) = pair(AxisCoord::full(cr, n[0]));
    let (ie, ge) = pair(AxisCoord::full(ce, n[1]));
    let (i, fd) = AxisCoord::full(cd, n[2]).split();
    let node_d = |k: u32| {
        let u = k as f32 / (n[2] - 1).max(1) as f32;
        d_max * u * u
    };
    let (d0, d1) = (node_d(i), node_d(i + 1));
    let mut out = [0f32; MAX_CONSTITUENTS];
    for (k, o) in out.iter_mut().enumerate().take(nk) {
        let (mut lo, mut hi) = (0f32, 0f32);
        for (jr, wr) in gr.iter().enumerate() {
            for (je, we) in ge.iter().enumerate() {
                let row = ((ir + jr) * n[1] as usize + ie + je) * n[2] as usize + i as usize;
                let at = |node: usize| {
                    let x = t.data.get(node * nk + k).copied().unwrap_or(0.0);
                    if x.is_finite() && x > 0.0 { x } else { 0.0 }
                };
                lo += wr * we * at(row);
                hi += wr * we * at(row + 1);
            }
        }
        let c = if i == 0 || d > d_max {
            (lo + fd * (hi - lo)) * d
        } else {
            let (c0, c1) = (lo * d0, hi * d1);
            c0 + (dt - d0) / (d1 - d0) * (c1 - c0)
        };
        *o = if c.is_finite() && c > 0.0 { c } else { 0.0 };
    }
    out
}

/// Column densities folded to the channels ([`fold_columns`]).
struct FoldedColumns {
    /// The channels' sunlight-weighted transmittance, in [0, 1].
    transmittance: Vec3,
    /// With an in-scatter fold (format 1.9), A_c,j = Σ_bins K_c,j t_b:
    /// how the columns attenuate a far piece's in-scatter, channel j of
    /// the piece into channel c (column j of the matrix).
    attenuation: Option<Mat3>,
}

/// The channels' sunlight-weighted transmittance of column densities
/// `c` (relative density × m per constituent), from the column fold
/// (kind 18): T_ch = Σ_bins w_ch t_b with t_b = exp(−Σ_k σ_k C_k), in
/// [0, 1]; and with the in-scatter fold (kind 19) the attenuation matrix
/// Σ_bins K t_b.
fn fold_columns(cols: &SegmentColumns<'_>, c: &[f32; MAX_CONSTITUENTS]) -> FoldedColumns {
    let fields = skytables_formats::spec::COLUMN_FOLD_FIELDS as usize;
    let kernel_fields = skytables_formats::spec::INSCATTER_FOLD_FIELDS as usize;
    let nk = cols.constituents.min(MAX_CONSTITUENTS);
    let mut t = [0f32; 3];
    let mut a = [0f32; 9];
    let mut kernels = cols.inscatter.chunks_exact(kernel_fields);
    for row in cols.fold.chunks_exact(fields) {
        let mut tau = 0f32;
        for k in 0..nk {
            let sigma = row[3 + k];
            if sigma.is_finite() && sigma > 0.0 {
                tau += sigma * c[k];
            }
        }
        let e = if tau.is_finite() {
            exp_fast(-tau.min(80.0))
        } else {
            0.0
        };
        for (ch, tc) in t.iter_mut().enumerate() {
            let w = row[ch];
            if w.is_finite() {
                *tc += w * e;
            }
        }
        // A non-finite kernel value makes the sum non-finite, which
        // `attenuated` answers per channel instead.
        if let Some(Ok(kernel)) = kernels.next().map(<&[f32; 9]>::try_from) {
            for (acc, k) in a.iter_mut().zip(kernel) {
                *acc += k * e;
            }
        }
    }
    let transmittance = Vec3::from_array(t.map(|x| {
        if x.is_finite() {
            x.clamp(0.0, 1.0)
        } else {
            0.0
        }
    }));
    // Row-major A_c,j into glam's columns: column j is (A_0,j, A_1,j, A_2,j).
    let attenuation = (!cols.inscatter.is_empty()).then(|| Mat3::from_cols_array(&a).transpose());
    FoldedColumns {
        transmittance,
        attenuation,
    }
}

/// `a` with row c scaled by `ratio[c]` (the first piece's correction of
/// its columns' transmittance, carried to the attenuation).
fn rows_scaled(a: Mat3, ratio: Vec3) -> Mat3 {
    Mat3::from_diagonal(ratio) * a
}

/// A far piece's in-scatter `s` seen through the air before it: with an
/// attenuation matrix ([`FoldedColumns::attenuation`]) A·s, each channel
/// kept between 0 and its own unattenuated value (the near air can only
/// dim it and never changes its sign); else, or where that is not
/// finite, the channels' transmittance `t` times `s`.
fn attenuated(attenuation: Option<Mat3>, t: Vec3, s: Vec3) -> Vec3 {
    let Some(a) = attenuation else {
        return t * s;
    };
    let r = a * s;
    Vec3::from_array(core::array::from_fn(|c| {
        let (x, sc) = (r[c], s[c]);
        if x.is_finite() {
            x.max(sc.min(0.0)).min(sc.max(0.0))
        } else {
            t[c] * sc
        }
    }))
}
