//! The methods a user would compute without tables, timed per query on the
//! same views as the runtime's `sky/radiance_scanline`
//! (runtime/benches/queries.rs): the paper's direct method (single
//! scattering ray-marched through the summed shadow table, paper §4.2, 40
//! samples per ray) and the reference solver's single scattering
//! (adaptive quadrature of eq. (1)). 64 of the 1920 × 1080 scan-line views
//! (every 32 400th) from 2 m above the ground, the sun 40° from the zenith.
//!
//! `cargo bench -p skytables-bake --bench direct`; with the runtime's
//! bench run too, `python3 runtime/benches/summary.py` prints their ratios
//! to the table lookups (docs/performance.md).

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use glam::{DVec3, Vec3};
use std::hint::black_box;

const WIDTH: usize = 1920;
const HEIGHT: usize = 1080;

/// The runtime bench's camera (runtime/benches/queries.rs, the same f32
/// arithmetic): 90° horizontal field of view, 10° up, scan lines top to
/// bottom.
fn scanline_views() -> Vec<Vec3> {
    let forward = Vec3::new(0.0, 10f32.to_radians().cos(), 10f32.to_radians().sin());
    let right = Vec3::X;
    let up = right.cross(forward) * -1.0;
    let up = if up.z < 0.0 { -up } else { up };
    let half_w = (45f32).to_radians().tan();
    let half_h = half_w * HEIGHT as f32 / WIDTH as f32;
    let mut v = Vec::with_capacity(WIDTH * HEIGHT);
    for y in 0..HEIGHT {
        let sy = (1.0 - 2.0 * (y as f32 + 0.5) / HEIGHT as f32) * half_h;
        for x in 0..WIDTH {
            let sx = (2.0 * (x as f32 + 0.5) / WIDTH as f32 - 1.0) * half_w;
            v.push((forward + right * sx + up * sy).normalize());
        }
    }
    v
}

fn bench(c: &mut Criterion) {
    let atm = skytables_bake::Atmosphere::load("earth").unwrap();
    let shadow = skytables_bake::tables::shadow::ShadowTable::build(&atm, 513, 513);
    let fold = skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths);
    let views = scanline_views();
    let few: Vec<DVec3> = views
        .iter()
        .step_by(views.len() / 64)
        .map(|v| v.as_dvec3())
        .collect();
    let x = DVec3::new(0.0, 0.0, atm.planet_radius_m + 2.0);
    let s = Vec3::new(0.0, 40f32.to_radians().sin(), 40f32.to_radians().cos())
        .normalize()
        .as_dvec3();
    let mut g = c.benchmark_group("direct");
    g.sample_size(10);
    g.throughput(Throughput::Elements(few.len() as u64));
    let nw = atm.wavelengths.len();
    g.bench_function("paper_single_through_shadow_table", |b| {
        b.iter_batched_ref(
            || (Vec::new(), vec![vec![0.0; nw]; atm.species.len()]),
            |(nodes, acc)| {
                for v in &few {
                    let span = skytables_bake::physics::geometry::shell_span(
                        x,
                        *v,
                        atm.planet_radius_m,
                        atm.top_radius_m,
                    )
                    .unwrap();
                    skytables_bake::tables::sky::integrate_single_with(
                        &atm,
                        &|y| shadow.columns(y, s),
                        x,
                        *v,
                        span.t_end,
                        40,
                        nodes,
                        acc,
                    );
                    // Phase and fold, as a renderer would need.
                    let nu = v.dot(s);
                    let spec: Vec<f64> = (0..nw)
                        .map(|w| {
                            atm.species
                                .iter()
                                .enumerate()
                                .map(|(k, sp)| {
                                    acc[k][w]
                                        * sp.scattering_per_m[w]
                                        * sp.phase.eval(nu)
                                        * atm.sun_irradiance[w]
                                })
                                .sum()
                        })
                        .collect();
                    black_box(fold.xyz(&spec));
                }
            },
            BatchSize::SmallInput,
        )
    });
    g.bench_function("reference_single_quadrature", |b| {
        b.iter(|| {
            for v in &few {
                let q = skytables_bake::solvers::single::compute_single_scattering(
                    &atm, x, *v, s, None,
                );
                black_box(fold.xyz(&q.inscatter));
            }
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
