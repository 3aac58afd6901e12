//! The (r, μ) alternative to the paper's summed shadow table, for the
//! ablation of issue 5: column densities per constituent from a point at
//! radius r along a ray of zenith cosine μ to the top of the atmosphere,
//! tabulated over (r, μ) as in Bruneton and Neyret (2008) — r uniform in
//! ρ = √(r² − R²), μ uniform in the distance to the top from straight up to
//! the horizon — and read bilinearly on ln(1 + C). Rays below the horizon
//! meet the ground: the sun is behind the planet and there is no column.
//!
//! The paper's table is indexed by the point's position in the sun-aligned
//! cylinder (r_c, z) and serves any direction; this one is indexed by the
//! ray's own (r, μ). Both give the sun's attenuation at a point, which is
//! what single scattering needs at every sample of every view ray.

use crate::physics::atmosphere::{Atmosphere, MAX_SPECIES};
use crate::physics::optics::{self, Columns};
use glam::DVec3;
use rayon::prelude::*;
use skytables_formats::mapping;

/// Column densities over (r, μ): ln(1 + C_k/1 m), layout `[r][μ][k]`.
pub struct RMuColumns {
    n_radius: u32,
    n_mu: u32,
    species: usize,
    planet_radius_m: f64,
    top_radius_m: f64,
    /// √(top² − R²), m.
    h: f64,
    data: Vec<f64>,
}

impl RMuColumns {
    /// Integrates every node's ray to the top (adaptive quadrature, the
    /// same as the shadow table's columns).
    pub fn build(atm: &Atmosphere, n_radius: u32, n_mu: u32) -> Self {
        let (rg, rt) = (atm.planet_radius_m, atm.top_radius_m);
        let k = atm.species.len();
        let rows: Vec<Vec<f64>> = (0..n_radius)
            .into_par_iter()
            .map(|j| {
                let r = mapping::radius_value(n_radius, rg, rt, j as f64);
                let mut row = Vec::with_capacity((n_mu as usize) * k);
                for m in 0..n_mu {
                    let mu = mapping::transmittance_mu_value(n_mu, rg, rt, r, m as f64);
                    let p = DVec3::new(0.0, 0.0, r);
                    let d = DVec3::new((1.0 - mu * mu).max(0.0).sqrt(), 0.0, mu);
                    let t_top = mapping::distance_to_top(r, mu, rt);
                    let c = optics::column_densities(atm, p, d, 0.0, t_top);
                    row.extend((0..k).map(|s| c[s].max(0.0).ln_1p()));
                }
                row
            })
            .collect();
        RMuColumns {
            n_radius,
            n_mu,
            species: k,
            planet_radius_m: rg,
            top_radius_m: rt,
            h: (rt * rt - rg * rg).sqrt(),
            data: rows.concat(),
        }
    }

    /// Columns from `p` (planet-centred, m) along unit `dir` to the top, or
    /// `None` when the ray meets the ground.
    pub fn columns(&self, p: DVec3, dir: DVec3) -> Option<Columns> {
        let (rg, rt) = (self.planet_radius_m, self.top_radius_m);
        // The axes' mappings (mapping::radius_coord, transmittance_mu_coord)
        // written out with their constants hoisted: three square roots.
        let length = p.length();
        let r = length.clamp(rg, rt);
        let mu = (p.dot(dir) / length).clamp(-1.0, 1.0);
        let rho = ((r - rg) * (r + rg)).max(0.0).sqrt();
        // Below the horizon (the ray meets the ground): μ < −ρ/r.
        if mu * r < -rho {
            return None;
        }
        let h = self.h;
        let x = (rho / h).clamp(0.0, 1.0) * (self.n_radius - 1) as f64;
        let d = mapping::distance_to_top(r, mu, rt);
        let d_min = rt - r;
        let d_max = rho + h;
        let y = ((d - d_min) / (d_max - d_min)).clamp(0.0, 1.0) * (self.n_mu - 1) as f64;
        let split = |v: f64, n: u32| {
            let i = (v as u32).min(n - 2);
            (i as usize, (v - i as f64).clamp(0.0, 1.0))
        };
        let (i, fx) = split(x, self.n_radius);
        let (m, fy) = split(y, self.n_mu);
        let k = self.species;
        let at = |i: usize, m: usize| (i * self.n_mu as usize + m) * k;
        let mut out = [0.0; MAX_SPECIES];
        for (s, o) in out.iter_mut().enumerate().take(k) {
            let v = (1.0 - fx)
                * ((1.0 - fy) * self.data[at(i, m) + s] + fy * self.data[at(i, m + 1) + s])
                + fx * ((1.0 - fy) * self.data[at(i + 1, m) + s]
                    + fy * self.data[at(i + 1, m + 1) + s]);
            *o = crate::physics::fastmath::exp_m1_pos(v.max(0.0));
        }
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Node rays read back their own columns; below the horizon there are
    /// none; between nodes the interpolation stays within a few percent of
    /// direct integration in optical depth for rays well above the horizon.
    #[test]
    fn reads_back_direct_integration() {
        let atm = Atmosphere::load("earth").unwrap();
        let t = RMuColumns::build(&atm, 64, 256);
        let r = atm.planet_radius_m + 1500.0;
        let p = DVec3::new(0.0, 0.0, r);
        assert!(
            t.columns(p, DVec3::new(1.0, 0.0, -0.2).normalize())
                .is_none()
        );
        for mu in [1.0f64, 0.5, 0.1, 0.02] {
            let d = DVec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
            let want = crate::physics::optics::column_densities(
                &atm,
                p,
                d,
                0.0,
                mapping::distance_to_top(r, mu, atm.top_radius_m),
            );
            let got = t.columns(p, d).unwrap();
            let rel = (got[0] / want[0] - 1.0).abs();
            assert!(rel < 0.02, "mu {mu}: {} vs {} ({rel})", got[0], want[0]);
        }
    }
}
