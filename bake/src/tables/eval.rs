//! Reading a baked file back and evaluating it the way the runtime will
//! (f32, the shared mappings and multilinear lookup from
//! `skytables_formats`): what the accuracy report measures.

use crate::skytab;
use glam::DVec3;
use skytables_formats::interp::{AxisCoord, lookup};
use skytables_formats::layout::{Axis, SectionEntry, SectionKind, ValueEncoding};
use skytables_formats::{mapping, phase};

/// One 4-D sky table.
struct Sky4 {
    axes: [Axis; 4],
    data: Vec<f32>,
    log: bool,
}

impl Sky4 {
    fn lookup(&self, mu_s: f32, r: f32, mu: f32, cos_phi: f32) -> [f32; 3] {
        let a = &self.axes;
        let (planet, top) = (a[2].lo as f32, a[2].hi as f32);
        let cs = mapping::sun_coord(a[0].count, planet, top, a[0].lo as f32, mu_s);
        let cr = mapping::radius_coord(a[1].count, a[1].lo as f32, a[1].hi as f32, r);
        let (cm, ground) = mapping::view_split_coord(a[2].count, planet, top, r, mu);
        let half = a[2].count / 2;
        let view = if ground {
            AxisCoord {
                x: cm,
                lo: 0,
                hi: half - 1,
            }
        } else {
            AxisCoord {
                x: cm,
                lo: half,
                hi: a[2].count - 1,
            }
        };
        let cp = mapping::linear_coord(a[3].count, 1.0f32, -1.0, cos_phi);
        let v = lookup::<4, 3>(
            &self.data,
            &[a[0].count, a[1].count, a[2].count, a[3].count],
            &[
                AxisCoord::full(cs, a[0].count),
                AxisCoord::full(cr, a[1].count),
                view,
                AxisCoord::full(cp, a[3].count),
            ],
        );
        if self.log { v.map(f32::exp) } else { v }
    }
}

/// Sky radiance from a baked file (3-channel bakes).
pub struct TableSky {
    single: Vec<(u32, Sky4)>,
    multiple: Sky4,
    phases: Vec<(f32, f32)>,
    planet_radius_m: f64,
    top_radius_m: f64,
}

fn axes4(e: &SectionEntry) -> [Axis; 4] {
    [e.axes[0], e.axes[1], e.axes[2], e.axes[3]]
}

impl TableSky {
    /// Reads the sky sections of a file.
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, String> {
        let parsed = skytab::parse(bytes).map_err(|e| e.to_string())?;
        let mut single = Vec::new();
        let mut multiple = None;
        let mut phases = Vec::new();
        for e in &parsed.entries {
            match SectionKind::from_code(e.kind) {
                Some(SectionKind::SkySingle) => {
                    if e.channel_count != 3 {
                        return Err("only 3-channel bakes can be evaluated".into());
                    }
                    single.push((
                        e.tag,
                        Sky4 {
                            axes: axes4(e),
                            data: skytab::section_f32(bytes, e),
                            log: e.encoding == ValueEncoding::Log as u32,
                        },
                    ))
                }
                Some(SectionKind::SkyMultiple) => {
                    multiple = Some(Sky4 {
                        axes: axes4(e),
                        data: skytab::section_f32(bytes, e),
                        log: e.encoding == ValueEncoding::Log as u32,
                    })
                }
                Some(SectionKind::Phases) => {
                    let v = skytab::section_f32(bytes, e);
                    phases = v.chunks(2).map(|c| (c[0], c[1])).collect();
                }
                _ => {}
            }
        }
        let multiple = multiple.ok_or("no multiple-scattering section")?;
        let (planet_radius_m, top_radius_m) = (multiple.axes[2].lo, multiple.axes[2].hi);
        Ok(TableSky {
            single,
            multiple,
            phases,
            planet_radius_m,
            top_radius_m,
        })
    }

    /// Radiance (the bake's 3 channels) seen from `viewer` (planet-centred,
    /// m) along unit `view` with the sun along unit `to_sun`. Viewers above
    /// the top move along their ray to where it enters the atmosphere (a ray
    /// that misses it sees nothing).
    pub fn radiance(&self, viewer: DVec3, view: DVec3, to_sun: DVec3) -> [f32; 3] {
        let mut p = viewer;
        let r0 = p.length();
        if r0 > self.top_radius_m {
            match crate::geometry::shell_span(p, view, self.planet_radius_m, self.top_radius_m) {
                Some(span) => p += view * span.t_start,
                None => return [0.0; 3],
            }
        }
        let r = p.length().max(self.planet_radius_m);
        let up = p / p.length().max(1.0);
        let mu = view.dot(up);
        let mu_s = to_sun.dot(up);
        let vh = view - up * mu;
        let sh = to_sun - up * mu_s;
        let denom = (vh.length() * sh.length()).max(1e-12);
        let cos_phi = if vh.length() < 1e-9 || sh.length() < 1e-9 {
            1.0
        } else {
            vh.dot(sh) / denom
        };
        let nu = view.dot(to_sun) as f32;
        let (mu_s, r, mu, cos_phi) = (mu_s as f32, r as f32, mu as f32, cos_phi as f32);
        let mut out = self.multiple.lookup(mu_s, r, mu, cos_phi);
        for (tag, table) in &self.single {
            let (code, g) = self
                .phases
                .get(*tag as usize)
                .copied()
                .unwrap_or((0.0, 0.0));
            let p = match code as u32 {
                1 => phase::rayleigh(nu),
                2 => phase::henyey_greenstein(g, nu),
                3 => phase::cornette_shanks(g, nu),
                4 => phase::isotropic(),
                _ => 0.0,
            };
            let v = table.lookup(mu_s, r, mu, cos_phi);
            for c in 0..3 {
                out[c] += p * v[c];
            }
        }
        out
    }
}
