//! The summed shadow table (paper §4.2): for every constituent, the column
//! density C_k (m; ∫ρ_k dl) from a point to the top of the atmosphere toward
//! the sun, over the sun-aligned cylinder coordinates (r_c, z) — r_c the
//! distance from the axis through the planet centre parallel to the sun, z
//! the position along it (positive toward the sun).
//!
//! Built with the paper's cumulative eq. (3), T(r_i, z_j) = T(r_i, z_{j−1})
//! plus ∫ρ dz, down each column from the top, each step integrated
//! adaptively (`optics::column_densities`). Nodes are adaptive in height (quadratic in
//! altitude along each chord from its lowest point) and crowd toward the
//! planet's limb r_c = R, which is a node, so lit cells never blend with
//! the shadow (r_c < R, z < 0, where the column is infinite and the table
//! stores [`SHADOW_LOG_COLUMN`]).
//!
//! Values are stored as ln(1 + C/1 m) and interpolated bilinearly in that
//! form: columns fall off nearly exponentially with height, so the log is
//! close to linear between nodes.
//!
//! Because the column toward *any* direction depends on the same (r_c, z)
//! about that direction, the same table gives view-side columns too:
//! C(x→y) = S(x; v) − S(y; v) along a ray v that stays above the ground.

use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::optics::{self, Columns};
use glam::DVec3;
use rayon::prelude::*;
use skytables_formats::layout::{Axis, AxisMapping};
use skytables_formats::mapping;

/// Stored for nodes in the planet's shadow: ln(1 + C) of an infinite column.
pub const SHADOW_LOG_COLUMN: f32 = 1.0e4;

/// The table.
#[derive(Debug, Clone)]
pub struct ShadowTable {
    /// Nodes along r_c (odd).
    pub n_radius: u32,
    /// Nodes along z (odd).
    pub n_height: u32,
    /// Constituents (channels).
    pub species: usize,
    /// Planet radius, m.
    pub planet_radius_m: f64,
    /// Top radius, m.
    pub top_radius_m: f64,
    /// ln(1 + C_k/m), row-major `[r_c][z][k]`, `MAX_SPECIES` channels padded
    /// only up to `species`.
    pub data: Vec<f32>,
}

impl ShadowTable {
    /// Builds the table with `n_radius × n_height` nodes (made odd).
    pub fn build(atm: &Atmosphere, n_radius: u32, n_height: u32) -> Self {
        let n_radius = n_radius | 1;
        let n_height = n_height | 1;
        let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
        let k = atm.species.len();
        let rows: Vec<Vec<f32>> = (0..n_radius)
            .into_par_iter()
            .map(|i| {
                let rc = mapping::shadow_radius_value(n_radius, rg, rt, i as f64);
                let mut row = vec![0f32; n_height as usize * k];
                let mut acc = [0.0f64; MAX_SPECIES];
                let mut z_prev: Option<f64> = None;
                for j in (0..n_height).rev() {
                    let cell = &mut row[j as usize * k..(j as usize + 1) * k];
                    match mapping::shadow_height_value(n_height, rg, rt, rc, j as f64) {
                        None => cell.iter_mut().for_each(|c| *c = SHADOW_LOG_COLUMN),
                        Some(z) => {
                            if let Some(zp) = z_prev {
                                // Integrate from z up to zp along +sun (here +Z).
                                let origin = DVec3::new(rc, 0.0, z);
                                let c =
                                    optics::column_densities(atm, origin, DVec3::Z, 0.0, zp - z);
                                for s in 0..k {
                                    acc[s] += c[s];
                                }
                            }
                            z_prev = Some(z);
                            for s in 0..k {
                                cell[s] = acc[s].ln_1p() as f32;
                            }
                        }
                    }
                }
                row
            })
            .collect();
        ShadowTable {
            n_radius,
            n_height,
            species: k,
            planet_radius_m: rg,
            top_radius_m: rt,
            data: rows.concat(),
        }
    }

    /// The table's axes as stored in the file.
    pub fn axes(&self) -> [Axis; 2] {
        [
            Axis {
                count: self.n_radius,
                mapping: AxisMapping::ShadowRadius,
                lo: self.planet_radius_m,
                hi: self.top_radius_m,
            },
            Axis {
                count: self.n_height,
                mapping: AxisMapping::ShadowHeight,
                lo: self.planet_radius_m,
                hi: self.top_radius_m,
            },
        ]
    }

    /// Column densities (m) from `p` (planet-centred, m) to the top along
    /// unit direction `dir`, or `None` when the planet blocks that ray.
    /// Bicubic (Catmull–Rom) interpolation of ln(1 + C), with the stencil
    /// kept on the lit side of the limb node.
    pub fn columns(&self, p: DVec3, dir: DVec3) -> Option<Columns> {
        let z = p.dot(dir);
        let rc = (p.length_squared() - z * z).max(0.0).sqrt();
        // A ray tangent to the ground (the sky tables' grazing view node)
        // has rc = R up to rounding: within 1e-9 R (6 mm) it is the limb,
        // not the shadow (measured: without this the multiple-scattering
        // gather of a grazing node came out 0 at some radii, 37 % low
        // just above the horizon at 500 m in a 0-2 km bake).
        let rc = if rc < self.planet_radius_m && rc > self.planet_radius_m * (1.0 - 1e-9) {
            self.planet_radius_m
        } else {
            rc
        };
        if z < 0.0 && rc < self.planet_radius_m {
            return None;
        }
        let (rg, rt) = (self.planet_radius_m, self.top_radius_m);
        let x = mapping::shadow_radius_coord(self.n_radius, rg, rt, rc);
        let y = mapping::shadow_height_coord(self.n_height, rg, rt, rc, z);
        let mid_r = (self.n_radius / 2) as i64;
        let mid_z = (self.n_height / 2) as i64;
        // The mapping has a kink at the limb node (cubic inside, linear
        // outside), so the stencil stays on the point's side of it; on the
        // day side (rc < R) it also stays on the lit half, v ≥ 0.
        let (r_lo, r_hi) = if rc >= rg {
            (mid_r, self.n_radius as i64 - 1)
        } else {
            (0, mid_r)
        };
        let z_lo = if rc < rg { mid_z } else { 0 };
        let k = self.species;
        let nz = self.n_height as usize;
        let mut out = [0.0; MAX_SPECIES];
        let (ix, wx) = catmull_rom(x, r_lo, r_hi);
        let (iz, wz) = catmull_rom(y, z_lo, nz as i64 - 1);
        // The four z nodes are consecutive except where clamped: read each
        // row's span once.
        for a in 0..4 {
            if wx[a] == 0.0 {
                continue;
            }
            let row = &self.data[ix[a] as usize * nz * k..(ix[a] as usize + 1) * nz * k];
            let mut acc = [0.0f64; MAX_SPECIES];
            for b in 0..4 {
                let cell = &row[iz[b] as usize * k..iz[b] as usize * k + k];
                let w = wz[b];
                for s in 0..k {
                    acc[s] += w * cell[s] as f64;
                }
            }
            for s in 0..k {
                out[s] += wx[a] * acc[s];
            }
        }
        if out[..k].iter().any(|&l| l > 0.5 * SHADOW_LOG_COLUMN as f64) {
            return None;
        }
        for o in out.iter_mut().take(k) {
            *o = crate::physics::fastmath::exp_m1_pos(o.max(0.0));
        }
        Some(out)
    }
}

/// Catmull–Rom stencil at continuous coordinate `x` over nodes [lo, hi]:
/// four node indices and weights summing to 1. Past an end of the range the
/// missing node is a linear extrapolation of the two nearest (a ghost node
/// 2f₀ − f₁), so the end tangent stays the one-sided difference.
#[inline]
fn catmull_rom(x: f64, lo: i64, hi: i64) -> ([i64; 4], [f64; 4]) {
    let x = x.clamp(lo as f64, hi as f64);
    if hi <= lo {
        return ([lo; 4], [1.0, 0.0, 0.0, 0.0]);
    }
    let i = (x.floor() as i64).min(hi - 1);
    let t = x - i as f64;
    let (t2, t3) = (t * t, t * t * t);
    let mut w = [
        -0.5 * t3 + t2 - 0.5 * t,
        1.5 * t3 - 2.5 * t2 + 1.0,
        -1.5 * t3 + 2.0 * t2 + 0.5 * t,
        0.5 * t3 - 0.5 * t2,
    ];
    let mut idx = [i - 1, i, i + 1, i + 2];
    if idx[0] < lo {
        // ghost f_{i−1} = 2 f_i − f_{i+1}
        w[1] += 2.0 * w[0];
        w[2] -= w[0];
        w[0] = 0.0;
        idx[0] = lo;
    }
    if idx[3] > hi {
        // ghost f_{i+2} = 2 f_{i+1} − f_i
        w[2] += 2.0 * w[3];
        w[1] -= w[3];
        w[3] = 0.0;
        idx[3] = hi;
    }
    (idx, w)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::geometry::in_planet_shadow;

    /// Table transmittance against direct integration over a dense grid of
    /// points (radii from the ground to the top, sun angles including
    /// grazing rays and the edge of the shadow).
    #[test]
    fn transmittance_matches_direct_integration() {
        let atm = Atmosphere::load("earth").unwrap();
        let table = ShadowTable::build(&atm, 513, 513);
        let rg = atm.planet_radius_m;
        let mut worst = 0.0f64;
        let mut worst_at = (0.0, 0.0);
        let mut count = 0;
        // Sun along +x; points in the x–z plane at altitude h and angle a
        // from the subsolar point.
        let alts = [
            0.0, 10.0, 250.0, 1000.0, 3000.0, 9000.0, 17_000.0, 25_000.0, 39_000.0, 60_000.0,
            99_000.0,
        ];
        for &h in &alts {
            for step in 0..=960 {
                let a = (step as f64) * 0.1f64.to_radians() + 1e-4; // 0°..96°
                let p = DVec3::new(a.cos(), 0.0, a.sin()) * (rg + h);
                let sun = DVec3::X;
                if in_planet_shadow(p, sun, rg) {
                    assert!(table.columns(p, sun).is_none(), "shadow at h {h} a {a}");
                    continue;
                }
                let direct = optics::sun_columns(&atm, p, sun).unwrap();
                let Some(tab) = table.columns(p, sun) else {
                    panic!("table says shadow at h {h}, angle {}", a.to_degrees());
                };
                for w in [0usize, 6, 17, 40] {
                    let t_direct = (-optics::optical_depth(&atm, &direct, w)).exp();
                    let t_table = (-optics::optical_depth(&atm, &tab, w)).exp();
                    if t_direct < 1e-12 {
                        continue;
                    }
                    let rel = (t_table / t_direct - 1.0).abs();
                    if rel > worst {
                        worst = rel;
                        worst_at = (h, a.to_degrees());
                    }
                    count += 1;
                }
            }
        }
        eprintln!(
            "shadow table: {count} comparisons, worst relative transmittance error {worst:.2e} at altitude {} m, {:.2}° from the subsolar point",
            worst_at.0, worst_at.1
        );
        assert!(worst <= 1e-3, "worst {worst:e} at {worst_at:?}");
    }
}
