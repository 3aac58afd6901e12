//! The runtime crate on a real (small) bake: it agrees with the bake's own
//! evaluation, refuses damaged files with typed errors, answers hostile
//! inputs with finite values, and never allocates in a query.

mod common;

use glam::Vec3;
use skytables_bake::Atmosphere;
use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake};
use skytables_bake::tables::fold::Channels;
use skytables_bake::writers::skytab;
use skytables_runtime::{LoadError, Sky};
#[path = "common/counting.rs"]
mod counting;
use counting::allocations;

fn bytes() -> &'static [u8] {
    common::small_bake()
}

#[test]
fn opens_and_verifies() {
    let sky = Sky::from_bytes(bytes()).expect("opens");
    assert_eq!(sky.verify(), Ok(()));
    assert_eq!(sky.planet_radius_m(), 6_360_000.0);
    let mut damaged = bytes().to_vec();
    let n = damaged.len();
    damaged[n - 10] ^= 0x40;
    // Structure is intact, contents are not: open succeeds, verify names it.
    let w = skytab::aligned_words(&damaged);
    let b = skytab::aligned_bytes(&w, n);
    let sky = Sky::from_bytes(b).unwrap();
    assert!(sky.verify().is_err());
}

#[test]
fn damaged_structure_gives_typed_errors_with_clear_messages() {
    let good = bytes();
    let e = Sky::from_bytes(&good[..100]).unwrap_err();
    assert!(
        e.to_string().contains("fewer than the 128-byte header"),
        "{e}"
    );
    let e = Sky::from_bytes(&good[..good.len() - 64]).unwrap_err();
    assert!(matches!(e, LoadError::Layout { .. }), "{e:?}");
    let mut newer = good.to_vec();
    newer[12] = 2;
    newer[14] = 0;
    let w = skytab::aligned_words(&newer);
    let e = Sky::from_bytes(skytab::aligned_bytes(&w, newer.len())).unwrap_err();
    assert_eq!(
        e.to_string(),
        "format 2.0 is newer than this reader (1.x): rebake or update"
    );
    // Misaligned bytes are refused, not read.
    let mut shifted = vec![0u8; good.len() + 1];
    shifted[1..].copy_from_slice(good);
    let e = Sky::from_bytes(&shifted[1..]);
    if let Err(e) = e {
        assert!(matches!(e, LoadError::Misaligned { .. }), "{e:?}");
    }
}

/// End to end for single scattering: a bake with order 1 only holds pure
/// single scattering for rays that do not meet the ground, so the runtime's
/// answer there is the tables' interpolation of eq. (1), compared with its
/// converged quadrature on the probe set's daytime sky rays. The bound is
/// the small bake's measured median (1.41 %) with a margin of 1.5×; a
/// wrong mapping, axis or fold gives tens of per cent.
#[test]
fn single_scattering_through_the_runtime_matches_the_quadrature() {
    let atm = Atmosphere::load("earth").unwrap();
    let mut resolution = Resolution::small();
    resolution.ms.max_order = 1;
    let settings = BakeSettings {
        scene: Scene::default(),
        resolution,
        channels: Channels::Xyz,
        storage: Default::default(),
    };
    let baked = bake(&atm, &settings, &mut |_| {});
    let bytes = skytables_bake::writers::skytab::encode(&baked.sections, &baked.description);
    let w = skytab::aligned_words(&bytes);
    let sky = Sky::from_bytes(skytab::aligned_bytes(&w, bytes.len())).unwrap();
    let fold = skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths);
    let mut errs = Vec::new();
    for g in skytables_bake::tools::accuracy::probe_set()
        .iter()
        .filter(|g| g.sun_zenith_deg < 85.0 && g.view_zenith_deg < 88.0)
    {
        let (x, v, s) = g.vectors(&atm);
        let q = skytables_bake::solvers::single::compute_single_scattering(&atm, x, v, s, None);
        let want = fold.xyz(&q.inscatter)[1];
        let got = sky.radiance_xyz(x.as_vec3(), v.as_vec3(), s.as_vec3()).y as f64;
        errs.push((got - want).abs() / want);
    }
    errs.sort_by(f64::total_cmp);
    let median = errs[errs.len() / 2];
    eprintln!(
        "single scattering through the runtime, {} sky rays: median {:.3}%, worst {:.2}%",
        errs.len(),
        100.0 * median,
        100.0 * errs[errs.len() - 1]
    );
    assert!(median < 0.021, "median {median}");
}

#[test]
fn hostile_inputs_give_finite_results() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    let bad = [
        Vec3::NAN,
        Vec3::INFINITY,
        Vec3::NEG_INFINITY,
        Vec3::ZERO,
        Vec3::splat(f32::MIN_POSITIVE * 0.5),
        Vec3::splat(1e30),
        Vec3::new(0.0, 0.0, r * 0.5),
        Vec3::new(3.0, -4.0, 1e-20),
    ];
    for &p in &bad {
        for &d in &bad {
            for &s in &bad {
                let l = sky.radiance(p, d, s);
                assert!(
                    l.iter().all(|x| x.is_finite() && *x >= 0.0),
                    "{p} {d} {s}: {l:?}"
                );
                let t = sky.transmittance_to_top(p, d);
                assert!(
                    t.is_finite() && t.max_element() <= 1.0 + 1e-6 && t.min_element() >= 0.0,
                    "{t}"
                );
                let (a, b) = sky.irradiance_horizontal(p, s);
                assert!(a.is_finite() && b.is_finite());
                assert!(sky.luminance(p, d, s).is_finite());
            }
        }
    }
    // Transmittance decreases toward the horizon and vanishes below it.
    let p = Vec3::new(0.0, 0.0, r + 1000.0);
    let up = sky.transmittance_to_top(p, Vec3::Z);
    let low = sky.transmittance_to_top(p, Vec3::new(1.0, 0.0, 0.01).normalize());
    assert!(up.y > low.y && low.y > 0.0);
    assert_eq!(sky.transmittance_to_top(p, -Vec3::Z), Vec3::ZERO);
}

/// A viewer far above the atmosphere is in space whatever the input's
/// magnitude (issue 18: `--altitude-m 1e30` and positions of 1e20 or +∞
/// used to read as the ground): looking away from the planet it sees
/// black, looking at it the same lit disc as from `FAR_RADIUS_M` on the
/// same line; a NaN position still reads as the ground.
#[test]
fn far_viewers_are_in_space_whatever_the_magnitude() {
    use skytables_runtime::FAR_RADIUS_M;
    let sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    let sun = Vec3::new(0.6, 0.0, 0.8);
    let ground_up = sky.local_radiance_xyz(0.0, Vec3::Z, sun);
    assert!(ground_up.y > 0.0);
    let far_down = sky.radiance_xyz(Vec3::new(0.0, 0.0, FAR_RADIUS_M), -Vec3::Z, sun);
    assert!(far_down.y > 0.0, "the lit planet below");
    for altitude in [2.0e7, 1.0e9, 1.0e20, 1.0e30, f32::MAX, f32::INFINITY] {
        let up = sky.local_radiance_xyz(altitude, Vec3::Z, sun);
        assert_eq!(up, Vec3::ZERO, "altitude {altitude}: space above");
        let down = sky.local_radiance_xyz(altitude, -Vec3::Z, sun);
        if altitude >= 1.0e9 {
            assert_eq!(down, far_down, "altitude {altitude}");
        } else {
            assert!(down.y > 0.0, "altitude {altitude}: the planet below");
        }
    }
    for p in [
        Vec3::new(0.0, 0.0, 1.0e20),
        Vec3::new(0.0, 0.0, f32::INFINITY),
        Vec3::new(0.0, 0.0, f32::MAX),
    ] {
        assert_eq!(sky.radiance_xyz(p, Vec3::Z, sun), Vec3::ZERO, "{p}: space");
        assert_eq!(sky.radiance_xyz(p, -Vec3::Z, sun), far_down, "{p}");
    }
    // Overflowing components keep their direction: 1e30 on x and y is the
    // diagonal, as 1e9 m along it.
    let diagonal = Vec3::new(1.0, 1.0, 0.0).normalize();
    assert_eq!(
        sky.radiance_xyz(Vec3::new(1e30, 1e30, 0.0), -diagonal, sun),
        sky.radiance_xyz(diagonal * FAR_RADIUS_M, -diagonal, sun)
    );
    // NaN: no direction to keep, the ground at the pole.
    assert_eq!(
        sky.radiance_xyz(Vec3::new(f32::NAN, 0.0, 1e30), Vec3::Z, sun),
        sky.radiance_xyz(Vec3::new(0.0, 0.0, r), Vec3::Z, sun)
    );
}

#[test]
fn queries_never_allocate() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    // Every buffer a caller provides, made before counting.
    let mut sky_planes = vec![0f32; skytables_runtime::sky_view_len(&sky)];
    let mut fog_planes = vec![0f32; skytables_runtime::fog_view_len(&sky)];
    let mut lut_buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let views: Vec<Vec3> = (0..16)
        .map(|i| Vec3::new(1.0, i as f32 * 0.1, 0.2))
        .collect();
    let mut out = vec![Vec3::ZERO; views.len()];
    let mut fog_out = vec![(Vec3::ZERO, Vec3::ZERO); views.len()];
    let before = allocations();
    let mut acc = 0.0f32;
    for i in 0..2000 {
        let a = i as f32 * 0.013;
        let p = Vec3::new(0.0, 0.0, r + (i % 50) as f32 * 400.0);
        let v = Vec3::new(a.cos(), a.sin(), (a * 0.7).sin());
        let s = Vec3::new((a * 0.3).cos(), 0.0, (a * 0.3).sin());
        acc += sky.luminance(p, v, s);
        acc += sky.transmittance_to_top(p, v).y;
        acc += sky.transmittance(p, v).y;
        acc += sky.irradiance_horizontal(p, s).1.y;
        acc += sky.irradiance(p, v, s).0.y;
        acc += sky.sun_disk_xyz(p, s, s).y;
        acc += sky.local_radiance_xyz(500.0, v, s).y;
        acc += sky.fog_xyz(p, p + v * 9000.0, s).0.y;
        if i % 100 == 0 {
            sky.radiance_xyz_batch(p, &views, s, &mut out);
            sky.transmittance_to_top_batch(&views, s, &mut out);
            sky.sun_irradiance_xyz_batch(&views, s, &mut out);
            sky.fog_batch(p, &views, s, &mut fog_out);
            let sv = skytables_runtime::SkyView::new(&sky, p, s, &mut sky_planes);
            sv.radiance_xyz_batch(&views, &mut out);
            let lut = skytables_runtime::SkyLut::new(&sky, p, s, &mut lut_buffer);
            lut.radiance_xyz_batch(&views, &mut out);
            acc += lut.radiance_xyz(v).y;
            let fog_lut = skytables_runtime::FogLut::new(&sky, p, s, &mut fog_planes);
            fog_lut.fog_xyz_batch(&views, &mut fog_out);
            acc += fog_lut.fog_xyz(p + v * 3000.0).0.y;
            let fv = skytables_runtime::FogView::new(&sky, p, s, &mut fog_planes);
            fv.fog_batch(&views, &mut fog_out);
            acc += out[3].y + fog_out[3].0.y + fv.fog_xyz(p + v).0.y;
        }
    }
    let after = allocations();
    assert!(acc.is_finite());
    assert_eq!(after, before, "queries allocated {} times", after - before);
}

#[test]
fn batches_equal_single_calls() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    let p = Vec3::new(0.0, 0.0, r + 1500.0);
    let s = Vec3::new(0.6, 0.0, 0.8);
    let views: Vec<Vec3> = (0..64)
        .map(|i| {
            let a = i as f32 * 0.1;
            Vec3::new(a.cos(), a.sin(), (a * 0.3).sin())
        })
        .collect();
    let mut out = vec![Vec3::ZERO; views.len()];
    sky.radiance_xyz_batch(p, &views, s, &mut out);
    for (v, o) in views.iter().zip(&out) {
        assert_eq!(*o, sky.radiance_xyz(p, *v, s));
    }
    let targets: Vec<Vec3> = views.iter().map(|v| p + *v * 7000.0).collect();
    let mut fog = vec![(Vec3::ZERO, Vec3::ZERO); targets.len()];
    sky.fog_batch(p, &targets, s, &mut fog);
    for (t, f) in targets.iter().zip(&fog) {
        assert_eq!(*f, sky.fog(p, *t, s));
    }
}

/// `transmittance_to_top_batch` (four positions at a time) gives the
/// single calls' bits: 4 000 seeded positions from 1 km below the ground
/// to 200 km (so below-ground and space lanes too), degenerate ones in
/// every lane position, along sun directions above and below the horizon.
#[test]
fn transmittance_batch_equals_single_calls() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let mut next = common::signed(0x0bad_5eed_1234_5678);
    let mut positions: Vec<Vec3> = (0..4000)
        .map(|i| {
            let up = Vec3::new(next(), next(), next()).normalize_or(Vec3::Z);
            // Mostly 0-30 km; every 50th below the ground, in space or
            // within 2 km of the top.
            let h = match i % 50 {
                0 => -1000.0 * (next() + 1.0),
                1 => 100_000.0 * (next() + 1.0),
                2 => 98_000.0 + 1000.0 * (next() + 1.0),
                _ => 15_000.0 * (next() + 1.0),
            };
            up * (rg + h)
        })
        .collect();
    for (j, p) in [
        Vec3::NAN,
        Vec3::ZERO,
        Vec3::INFINITY,
        Vec3::new(0.0, 0.0, rg),
    ]
    .into_iter()
    .enumerate()
    {
        positions.insert(3 + 5 * j, p);
    }
    let mut out = vec![Vec3::ZERO; positions.len()];
    let mut lit = 0;
    for dir in [
        Vec3::new(0.3, 0.2, 0.9),
        Vec3::new(0.99, 0.0, 0.02),
        Vec3::new(0.0, 1.0, -0.05),
        Vec3::ZERO,
    ] {
        sky.transmittance_to_top_batch(&positions, dir, &mut out);
        let mut colour = vec![Vec3::ZERO; positions.len()];
        sky.sun_irradiance_xyz_batch(&positions, dir, &mut colour);
        for ((p, o), c) in positions.iter().zip(&out).zip(&colour) {
            let want = sky.transmittance_to_top(*p, dir);
            assert_eq!(
                o.to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits),
                "p {p} dir {dir}"
            );
            assert_eq!(
                c.to_array().map(f32::to_bits),
                sky.sun_irradiance_xyz(*p, dir).to_array().map(f32::to_bits),
                "sun colour: p {p} dir {dir}"
            );
            lit += (want.y > 0.0) as usize;
        }
    }
    assert!(lit > 8000, "{lit}");
}

/// Irradiance on tilted surfaces from the harmonics (projected in the bake
/// from the voxel field's lines) against an independent route: the
/// runtime's own sky radiance (the 4-D tables, ground views included)
/// integrated over each surface's hemisphere. Horizontal surfaces also
/// against the diffuse table. Bounds: the small bake's measured worst
/// (printed) with margin; the paper's cell estimate is printed beside it.
#[test]
fn tilted_irradiance_from_the_voxels() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    // ∫ L(ω) max(0, n·ω) dω over a fine grid about n.
    let integrate = |p: Vec3, n: Vec3, sun: Vec3| -> f64 {
        let (t1, t2) = n.any_orthonormal_pair();
        let (n_t, n_p) = (90, 180);
        let mut e = 0.0f64;
        for i in 0..n_t {
            let th = (i as f64 + 0.5) / n_t as f64 * std::f64::consts::FRAC_PI_2;
            for j in 0..n_p {
                let ph = (j as f64 + 0.5) / n_p as f64 * std::f64::consts::TAU;
                let w = (n.as_dvec3() * th.cos()
                    + (t1.as_dvec3() * ph.cos() + t2.as_dvec3() * ph.sin()) * th.sin())
                .as_vec3();
                let l = sky.radiance_xyz(p, w, sun).y as f64;
                e += l
                    * th.cos()
                    * th.sin()
                    * (std::f64::consts::FRAC_PI_2 / n_t as f64)
                    * (std::f64::consts::TAU / n_p as f64);
            }
        }
        e
    };
    let (mut worst_h, mut worst_t, mut worst_cells) = (0.0f64, 0.0f64, 0.0f64);
    for (alt, sun) in [
        (0.0f32, Vec3::new(0.5, 0.0, 0.866)),
        (2000.0, Vec3::new(0.9, 0.0, 0.436)),
        (500.0, Vec3::Z),
        (0.0, Vec3::new(0.995, 0.0, 0.0998)),
    ] {
        let p = Vec3::new(0.0, 0.0, r + alt);
        let (_, table) = sky.irradiance_horizontal(p, sun);
        let h = sky.sky_irradiance(p, Vec3::Z, sun);
        worst_h = worst_h.max((h.y / table.y - 1.0).abs() as f64);
        let cells = sky.sky_irradiance_cells(p, Vec3::Z, sun);
        worst_cells = worst_cells.max((cells.y / table.y - 1.0).abs() as f64);
        for n in [
            Vec3::Z,
            Vec3::X,
            -Vec3::X,
            Vec3::Y,
            Vec3::new(1.0, 0.0, 1.0).normalize(),
            Vec3::new(-1.0, 1.0, 1.0).normalize(),
            Vec3::new(0.3, -0.2, -0.93).normalize(),
        ] {
            let want = integrate(p, n, sun);
            let got = sky.sky_irradiance(p, n, sun).y as f64;
            worst_t = worst_t.max((got - want).abs() / want);
        }
        let toward = sky.sky_irradiance(p, Vec3::X, sun);
        let away = sky.sky_irradiance(p, -Vec3::X, sun);
        if sun.x > 0.1 {
            assert!(toward.y > away.y, "{toward} vs {away}");
        }
    }
    eprintln!(
        "irradiance harmonics: horizontal vs the diffuse table worst {:.2} %, tilted vs the integrated sky worst {:.2} % (the paper's cells: {:.1} % on horizontal)",
        100.0 * worst_h,
        100.0 * worst_t,
        100.0 * worst_cells
    );
    // Measured 1.7 % and 4.8 % (the worst: walls facing a sun 30° from the
    // zenith, where degree 4 rounds off the aureole by about 3 %).
    assert!(worst_h < 0.03, "{worst_h}");
    assert!(worst_t < 0.07, "{worst_t}");
}

/// Sunlight-weighted Y transmittance along a segment by direct integration.
fn reference_y_transmittance(atm: &Atmosphere, p: glam::DVec3, d: glam::DVec3, t: f64) -> f64 {
    let fold = skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths);
    let c = skytables_bake::physics::optics::column_densities(atm, p, d, 0.0, t);
    let attenuated: Vec<f64> = (0..atm.wavelengths.len())
        .map(|w| {
            atm.sun_irradiance[w]
                * (-skytables_bake::physics::optics::optical_depth(atm, &c, w)).exp()
        })
        .collect();
    fold.xyz(&attenuated)[1] / fold.xyz(&atm.sun_irradiance)[1]
}

/// Transmittance along rays to the top and to the ground, against direct
/// integration of the column densities. Bounds: the small bake's measured
/// worst (printed) with margin; a wrong root or ratio is off by factors.
#[test]
fn transmittance_to_the_top_and_to_the_ground() {
    let atm = Atmosphere::load("earth").unwrap();
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = atm.planet_radius_m;
    let mut worst: f64 = 0.0;
    for h in [0.0, 1000.0, 10_000.0, 40_000.0] {
        for zenith_deg in [0.0f64, 30.0, 60.0, 80.0, 88.0, 95.0, 120.0, 180.0] {
            let p = glam::DVec3::new(0.0, 0.0, rg + h);
            let z = zenith_deg.to_radians();
            let d = glam::DVec3::new(z.sin(), 0.0, z.cos());
            let (r, mu) = (rg + h, z.cos());
            let ground = skytables_bake::physics::geometry::ray_hits_sphere(r, mu, rg);
            let t = if ground {
                skytables_bake::physics::geometry::distance_to_sphere_entry(r, mu, rg).unwrap()
            } else {
                skytables_bake::physics::geometry::distance_to_sphere_exit(r, mu, atm.top_radius_m)
            };
            let want = reference_y_transmittance(&atm, p, d, t);
            let got = sky.transmittance(p.as_vec3(), d.as_vec3()).y as f64;
            let to_top = sky.transmittance_to_top(p.as_vec3(), d.as_vec3()).y as f64;
            if ground {
                assert_eq!(to_top, 0.0);
            } else {
                assert_eq!(to_top, got);
            }
            if want > 1e-3 {
                let e = (got - want).abs() / want;
                worst = worst.max(e);
                assert!(e < 0.01, "h {h} zenith {zenith_deg}: {got} vs {want}");
            }
        }
    }
    eprintln!(
        "transmittance to top or ground: worst {:.3} %",
        100.0 * worst
    );
    // From space, a ray that misses the atmosphere is not attenuated.
    let space = Vec3::new(0.0, 0.0, 2.0 * rg as f32);
    assert_eq!(sky.transmittance(space, Vec3::X), Vec3::ONE);
}

/// The sun disk: radiance integrated over the disk gives back the sun's
/// irradiance (at the top exactly, at the ground its attenuated value),
/// limb darkening darkens the edge, more in the blue (Z) than the red (X).
#[test]
fn sun_disk_integrates_to_the_sun_irradiance() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let alpha = sky.sun_angular_radius_rad();
    assert!((alpha - 0.2666f32.to_radians()).abs() < 1e-7);
    let to_sun = Vec3::new(0.5f32.sin(), 0.0, 0.5f32.cos());
    for (position, what) in [
        (Vec3::new(0.0, 0.0, 3.0 * rg), "space"),
        (Vec3::new(0.0, 0.0, rg), "ground"),
    ] {
        // Integrate over the disk in polar coordinates about the sun.
        let (e1, e2) = {
            let a = to_sun.any_orthonormal_vector();
            (a, to_sun.cross(a))
        };
        let (n_r, n_phi) = (400, 32);
        let mut e = Vec3::ZERO;
        for i in 0..n_r {
            let theta = (i as f64 + 0.5) / n_r as f64 * alpha as f64;
            let d_theta = alpha as f64 / n_r as f64;
            for j in 0..n_phi {
                let phi = (j as f64 + 0.5) / n_phi as f64 * std::f64::consts::TAU;
                let v = (to_sun.as_dvec3() * theta.cos()
                    + (e1.as_dvec3() * phi.cos() + e2.as_dvec3() * phi.sin()) * theta.sin())
                .as_vec3();
                let l = Vec3::from_array(sky.sun_disk(position, v, to_sun));
                let w = theta.sin() * theta.cos() * d_theta * std::f64::consts::TAU / n_phi as f64;
                e += l * w as f32;
            }
        }
        let want = sky.sun_irradiance(position, to_sun);
        for c in 0..3 {
            let rel = (e[c] - want[c]).abs() / want[c];
            eprintln!(
                "sun disk from {what}, channel {c}: ∫L dΩ / E = {:.5}",
                e[c] / want[c]
            );
            assert!(rel < 2e-4, "{what} channel {c}: {} vs {}", e[c], want[c]);
        }
    }
    let space = Vec3::new(0.0, 0.0, 3.0 * rg);
    let centre = sky.sun_disk(space, to_sun, to_sun);
    let tilt = glam::Quat::from_rotation_y(0.97 * alpha);
    let edge = sky.sun_disk(space, tilt * to_sun, to_sun);
    let outside = sky.sun_disk(
        space,
        glam::Quat::from_rotation_y(1.01 * alpha) * to_sun,
        to_sun,
    );
    assert_eq!(outside, [0.0; 3]);
    assert!(
        edge[2] / centre[2] < edge[0] / centre[0],
        "{edge:?} {centre:?}"
    );
    assert!(edge[1] < 0.7 * centre[1]);
    // The ground hides a sun below the horizon.
    let below = Vec3::new(1.0, 0.0, -0.1).normalize();
    assert_eq!(
        sky.sun_disk(Vec3::new(0.0, 0.0, rg), below, below),
        [0.0; 3]
    );
}

/// Mapping a baked file gives the same answers as reading its bytes.
#[test]
fn mapped_file_answers_like_the_bytes() {
    let dir = std::env::temp_dir().join(format!("skytables-mapped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("small.skytab");
    std::fs::write(&path, bytes()).unwrap();
    let mapped = skytables_runtime::MappedSky::open(&path).expect("maps");
    assert_eq!(mapped.verify(), Ok(()));
    assert_eq!(mapped.len(), bytes().len());
    let sky = Sky::from_bytes(bytes()).unwrap();
    let p = Vec3::new(0.0, 0.0, sky.planet_radius_m() + 500.0);
    let (v, s) = (Vec3::new(0.3, 0.2, 0.5), Vec3::new(0.0, 0.6, 0.8));
    assert_eq!(mapped.sky().radiance(p, v, s), sky.radiance(p, v, s));
    let missing = skytables_runtime::MappedSky::open(dir.join("absent.skytab"));
    assert!(matches!(missing, Err(skytables_runtime::OpenError::Io(_))));
    std::fs::write(&path, b"not a table").unwrap();
    let e = skytables_runtime::MappedSky::open(&path).err().unwrap();
    assert!(e.to_string().contains("header"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// Fog transmittance against direct integration on the fog segment set
/// (docs/data/fog-segments.csv: cameras at 1 and 4 km, ground targets 5 to
/// 100 km away), the sunlight-weighted Y transmittance. The bound is the
/// small bake's measured median with margin (printed); the default bake's
/// figures are in docs/accuracy.md.
#[test]
fn fog_transmittance_matches_direct_integration() {
    let atm = Atmosphere::load("earth").unwrap();
    let sky = Sky::from_bytes(bytes()).unwrap();
    let fold = skytables_bake::physics::spectrum::ColourFold::new(&atm.wavelengths);
    let csv = include_str!("../../docs/data/fog-segments.csv");
    let mut errs = Vec::new();
    for line in csv.lines().skip(1) {
        let (_, g) = common::fog_row(line);
        let (camera, target, sun) = g.vectors(&atm);
        let t = skytables_bake::solvers::mc::segment_transmittance(&atm, camera, target);
        let weighted: Vec<f64> = (0..t.len()).map(|w| t[w] * atm.sun_irradiance[w]).collect();
        let want = fold.xyz(&weighted)[1] / fold.xyz(&atm.sun_irradiance)[1];
        let got = sky
            .fog(camera.as_vec3(), target.as_vec3(), sun.as_vec3())
            .1
            .y as f64;
        errs.push((got - want).abs() / want);
    }
    let s = skytables_bake::tools::accuracy::stats(errs);
    eprintln!(
        "fog transmittance (Y), {} segments: median {:.3} %, p99 {:.3} %, worst {:.3} %",
        s.count,
        100.0 * s.median,
        100.0 * s.p99,
        100.0 * s.max
    );
    assert!(
        s.median < 0.002 && s.max < 0.03,
        "median {} worst {}",
        s.median,
        s.max
    );
}

/// The segment transmittance switches formula at the horizontal (rays
/// that stay above the ground against rays that go on to meet it): the
/// jump across the switch, for cameras at 1 and 4 km and segments of 5 to
/// 100 km, stays below 1 % in transmittance and in in-scatter (printed; a
/// seam of the kind the table-difference trick is known for would show
/// here). The real change over the step is 4 m of end altitude at 100 km.
#[test]
fn fog_has_no_seam_at_the_horizon() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let sun = Vec3::new(0.5, 0.0, 0.8).normalize();
    let mut worst = (0f32, 0f32);
    for h in [1000.0f32, 4000.0] {
        let r = rg + h;
        // The horizon's zenith cosine from this altitude.
        let mu_h = -((r - rg) * (r + rg)).sqrt() / r;
        for d in [5_000.0f32, 20_000.0, 50_000.0, 100_000.0] {
            let at = |mu: f32| {
                let v = Vec3::new((1.0 - mu * mu).sqrt(), 0.0, mu);
                let c = Vec3::new(0.0, 0.0, r);
                sky.fog(c, c + v * d, sun)
            };
            let (above, below) = (at(mu_h + 2e-5), at(mu_h - 2e-5));
            let jump_t = ((above.1.y - below.1.y) / above.1.y).abs();
            let jump_i = ((above.0.y - below.0.y) / above.0.y.max(1e-30)).abs();
            worst = (worst.0.max(jump_t), worst.1.max(jump_i));
        }
    }
    eprintln!(
        "fog across the horizon: transmittance jump {:.3} %, in-scatter jump {:.3} %",
        100.0 * worst.0,
        100.0 * worst.1
    );
    assert!(worst.0 < 0.01, "transmittance seam {}", worst.0);
    // The in-scatter too (0.02 % measured): an aerial view axis split at
    // the horizon made a 30 % jump here (session 5, docs/accuracy.md).
    assert!(worst.1 < 0.01, "in-scatter seam {}", worst.1);
}

/// Views a four-wide path must treat as the single call does, for a
/// viewer whose zenith is `up`: degenerate, non-finite, unnormalised,
/// along the axes, the sun and the horizon.
fn special_views(up: Vec3, sun: Vec3) -> [Vec3; 11] {
    let horizontal = up.cross(Vec3::X).normalize();
    [
        Vec3::ZERO,
        Vec3::NAN,
        Vec3::new(f32::INFINITY, 0.0, 1.0),
        Vec3::new(1e-35, 0.0, 0.0),
        up,
        -up,
        up * 1e6,
        horizontal,
        horizontal - up * 1e-4,
        sun,
        -sun,
    ]
}

/// A SkyView (the per-frame first stage) and the Sky's batch answer
/// exactly (bit for bit) as the single calls, for viewers on the ground,
/// in the air, above the tables and in space, and with a buffer too small
/// (then the view falls back).
#[test]
fn sky_view_equals_single_calls() {
    sky_view_equals_single_calls_of(bytes());
    // A hazy file: its multiple table's azimuth axis has a core.
    let (w, n) = common::hazy_words();
    sky_view_equals_single_calls_of(skytables_bake::writers::skytab::aligned_bytes(w, *n));
}

fn sky_view_equals_single_calls_of(bytes: &[u8]) {
    let sky = Sky::from_bytes(bytes).unwrap();
    let rg = sky.planet_radius_m();
    let need = skytables_runtime::sky_view_len(&sky);
    let mut buffer = vec![0f32; need];
    let mut small = vec![0f32; need / 2];
    let mut next = common::signed(0x2545_f491_4f6c_dd1d);
    let mut compared = 0;
    for (h, sun) in [
        (0.0f32, Vec3::new(0.3, 0.1, 0.9)),
        (1500.0, Vec3::new(0.99, 0.0, -0.05)),
        (30_000.0, Vec3::new(-0.2, 0.6, 0.5)),
        (5.0e6, Vec3::new(0.0, 0.0, 1.0)),
    ] {
        let p = Vec3::new(0.0, 0.3, 1.0).normalize() * (rg + h);
        let view = skytables_runtime::SkyView::new(&sky, p, sun, &mut buffer);
        let mut views: Vec<Vec3> = (0..500)
            .map(|_| Vec3::new(next(), next(), next()))
            .collect();
        // Inputs the four-wide batch path must treat exactly as the single
        // call: degenerate, non-finite, unnormalised, along the axes, the
        // sun and the horizon (in every lane position).
        let up = p.normalize();
        for special in special_views(up, sun) {
            views.push(special);
            views.insert(views.len() / 2, special);
        }
        views.extend([Vec3::X, Vec3::Y, Vec3::Z]);
        let mut out = vec![Vec3::ZERO; views.len()];
        view.radiance_xyz_batch(&views, &mut out);
        // The Sky's own batch (four views at a time through the 4-D
        // tables) too.
        let mut direct = vec![Vec3::ZERO; views.len()];
        sky.radiance_xyz_batch(p, &views, sun, &mut direct);
        for ((v, o), d) in views.iter().zip(&out).zip(&direct) {
            let want = sky.radiance_xyz(p, *v, sun);
            assert_eq!(
                o.to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits),
                "h {h} v {v}"
            );
            assert_eq!(
                d.to_array().map(f32::to_bits),
                want.to_array().map(f32::to_bits),
                "batch: h {h} v {v}"
            );
            compared += (want.y > 0.0) as usize;
        }
        let fallback = skytables_runtime::SkyView::new(&sky, p, sun, &mut small);
        assert_eq!(
            fallback.radiance_xyz(views[0]),
            sky.radiance_xyz(p, views[0], sun)
        );
    }
    assert!(compared > 1000, "{compared}");
}

/// The fog tests' cameras: altitude (m) and sun, from the ground to space.
const FOG_CAMERAS: [(f32, Vec3); 7] = [
    (0.0, Vec3::new(0.3, 0.1, 0.9)),
    (1000.0, Vec3::new(0.99, 0.0, -0.05)),
    (4000.0, Vec3::new(-0.2, 0.6, 0.5)),
    (30_000.0, Vec3::new(0.0, 0.0, 1.0)),
    (5.0e6, Vec3::new(0.5, 0.5, 0.2)),
    // Dusk: the sun 10° and 14° below the cameras' horizon (their up is
    // (0, 0.3, 1) normalised), where the multiple table's two sun slabs
    // are combined geometrically.
    (2000.0, Vec3::new(0.98481, -0.0499, -0.16632)),
    (8000.0, Vec3::new(0.58218, -0.81302, -0.00867)),
];

/// 600 seeded targets around camera `c` at distances from 1 m to 150 km
/// (log-uniform over 1 m to 1000 km, clamped), with degenerate targets at
/// the end and inside (every lane position of the four-wide batches).
fn fog_targets(c: Vec3, rg: f32, next: &mut impl FnMut() -> f32) -> Vec<Vec3> {
    let mut targets: Vec<Vec3> = (0..600)
        .map(|_| {
            let dir = Vec3::new(next(), next(), next());
            let d = 10f32.powf(3.0 * (next() + 1.0));
            c + dir.normalize_or_zero() * d.min(150_000.0)
        })
        .collect();
    let specials = [
        c,
        c + Vec3::X,
        Vec3::NAN,
        Vec3::new(f32::INFINITY, 0.0, 0.0),
        Vec3::ZERO,
        c.normalize() * rg,
    ];
    for (j, t) in specials.iter().enumerate() {
        targets.insert(5 + 9 * j, *t);
    }
    targets.extend(specials);
    targets
}

/// A [`FogView`] (the camera's stage once per frame) and `Sky::fog_batch`
/// give the single fog call's bits: 600 seeded targets per camera from the
/// ground to space, near (1 m), far (beyond the baked fog distance), above
/// and below the camera, plus degenerate ones (the camera itself, NaN,
/// infinite); a buffer too small falls back to the single calls.
#[test]
fn fog_view_equals_single_calls() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let need = skytables_runtime::fog_view_len(&sky);
    let mut buffer = vec![0f32; need];
    let mut small = vec![0f32; need - 1];
    let mut next = common::signed(0x9e37_79b9_7f4a_7c15);
    let mut lit = 0;
    for (h, sun) in FOG_CAMERAS {
        let c = Vec3::new(0.0, 0.3, 1.0).normalize() * (rg + h);
        let view = skytables_runtime::FogView::new(&sky, c, sun, &mut buffer);
        let targets = fog_targets(c, rg, &mut next);
        let mut out = vec![(Vec3::ZERO, Vec3::ZERO); targets.len()];
        view.fog_batch(&targets, &mut out);
        let mut batch = vec![(Vec3::ZERO, Vec3::ZERO); targets.len()];
        sky.fog_batch(c, &targets, sun, &mut batch);
        let bits = |(a, b): (Vec3, Vec3)| {
            (
                a.to_array().map(f32::to_bits),
                b.to_array().map(f32::to_bits),
            )
        };
        for ((t, o), b) in targets.iter().zip(&out).zip(&batch) {
            let want = sky.fog(c, *t, sun);
            assert_eq!(bits(*o), bits(want), "view: h {h} target {t}");
            assert_eq!(bits(*b), bits(want), "batch: h {h} target {t}");
            assert_eq!(
                bits(view.fog_xyz(*t)),
                bits(sky.fog_xyz(c, *t, sun)),
                "xyz: h {h} target {t}"
            );
            lit += (want.0.y > 0.0) as usize;
        }
        let fallback = skytables_runtime::FogView::new(&sky, c, sun, &mut small);
        for t in &targets[..20] {
            assert_eq!(bits(fallback.fog(*t)), bits(sky.fog(c, *t, sun)));
        }
    }
    assert!(lit > 2000, "{lit}");
}

/// Along one ray the fog transmittance does not increase with distance
/// (the optical depth only grows), on 20 000 seeded rays from 0–20 km,
/// to the bound printed (interpolation across the segment-end axis can
/// let a channel rise slightly where the end altitude moves between
/// nodes).
#[test]
fn fog_transmittance_falls_with_distance() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let mut next = common::uniform(0x1357_9bdf_2468_ace0);
    let mut worst = 0f32;
    for _ in 0..20_000 {
        let p = Vec3::new(0.0, 0.0, rg + 20_000.0 * next());
        let v = Vec3::new(next() - 0.5, next() - 0.5, next() - 0.5).normalize_or(Vec3::X);
        let d1 = 1.0 + 99_000.0 * next();
        let d2 = d1 * (1.0 + next());
        let s = Vec3::Z;
        let (near, far) = (sky.fog(p, p + v * d1, s).1, sky.fog(p, p + v * d2, s).1);
        let rise = (far - near).max_element() / near.max_element().max(1e-6);
        worst = worst.max(rise);
    }
    eprintln!(
        "fog transmittance along a ray: largest relative rise {:.4} %",
        100.0 * worst
    );
    // Measured 0.48 % on this small bake (16 end nodes; 0.52 % with the
    // earlier xorshift draws), within the segment table's own accuracy.
    assert!(worst < 0.01, "{worst}");
}

/// The small bake with its grid tables in f16.
fn small_f16() -> &'static (Vec<u32>, usize) {
    static W: std::sync::OnceLock<(Vec<u32>, usize)> = std::sync::OnceLock::new();
    W.get_or_init(|| {
        let atm = Atmosphere::load("earth").unwrap();
        let settings = BakeSettings {
            scene: Scene::default(),
            resolution: Resolution::small(),
            channels: Channels::Xyz,
            storage: skytables_bake::tables::bake::Storage::F16,
        };
        let bytes = skytables_bake::tables::bake::encode_baked(&bake(&atm, &settings, &mut |_| {}));
        (skytab::aligned_words(&bytes), bytes.len())
    })
}

/// f16 files: `from_bytes` refuses them naming the way to open them; the
/// expanding loader opens them without allocating, into a buffer of
/// exactly `expanded_len` values (one fewer is refused), and answers
/// bit for bit like the same file widened to f32; against the f32 bake
/// the answers differ by the f16 rounding only; `MappedSky` opens them.
#[test]
fn f16_files_open_through_the_expansion_buffer() {
    let (w, n) = small_f16();
    let f16_bytes = skytab::aligned_bytes(w, *n);
    assert!(
        f16_bytes.len() < bytes().len() * 3 / 4,
        "f16 file is smaller"
    );
    let e = Sky::from_bytes(f16_bytes).expect_err("needs a buffer");
    assert!(matches!(e, LoadError::NeedsExpansion { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("f16") && msg.contains("from_bytes_expanded"),
        "{msg}"
    );
    let need = Sky::expanded_len(f16_bytes).unwrap();
    assert_eq!(Sky::expanded_len(bytes()).unwrap(), 0);
    let mut short = vec![0f32; need - 1];
    assert!(matches!(
        Sky::from_bytes_expanded(f16_bytes, &mut short),
        Err(LoadError::NeedsExpansion { needed, available, .. }) if needed == need && available == need - 1
    ));
    let mut buffer = vec![0f32; need];
    let before = allocations();
    let sky = Sky::from_bytes_expanded(f16_bytes, &mut buffer).expect("opens");
    assert_eq!(allocations(), before, "opening allocated");
    assert_eq!(sky.verify(), Ok(()));
    let widened = skytab::widen_f16(f16_bytes).unwrap();
    let ww = skytab::aligned_words(&widened);
    let wide = Sky::from_bytes(skytab::aligned_bytes(&ww, widened.len())).unwrap();
    assert_eq!(wide.verify(), Ok(()));
    let f32_sky = Sky::from_bytes(bytes()).unwrap();
    let r = sky.planet_radius_m();
    let mut errs = Vec::new();
    for i in 0..400 {
        let a = i as f32 * 0.37;
        let p = Vec3::new(0.0, 0.0, r + (i % 20) as f32 * 500.0);
        let v = Vec3::new(a.cos(), a.sin(), 0.1 + 0.9 * (a * 0.7).sin().abs());
        let s = Vec3::new((a * 0.3).cos(), 0.0, 0.2 + (a * 0.3).sin().abs());
        let got = sky.radiance_xyz(p, v, s);
        assert_eq!(got, wide.radiance_xyz(p, v, s));
        let (fog, ft) = sky.fog(p, p + v * 20_000.0, s);
        assert_eq!((fog, ft), wide.fog(p, p + v * 20_000.0, s));
        let want = f32_sky.radiance_xyz(p, v, s);
        errs.push(((got.y - want.y) / want.y).abs());
    }
    errs.sort_by(f32::total_cmp);
    let (median, worst) = (errs[errs.len() / 2], errs[errs.len() - 1]);
    eprintln!("f16 against f32, day sky Y: median {median:.2e}, worst {worst:.2e}");
    // Logs of day radiances (|ln L| < 8) round to 2^-9 at worst: 0.2 %.
    assert!(worst < 2e-3 && median < 5e-4, "{median} {worst}");

    let dir = std::env::temp_dir().join(format!("skytables-f16-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("small-f16.skytab");
    std::fs::write(&path, f16_bytes).unwrap();
    let mapped = skytables_runtime::MappedSky::open(&path).expect("maps an f16 file");
    assert_eq!(mapped.expanded_len(), need);
    let p = Vec3::new(0.0, 0.0, r + 500.0);
    let (v, s) = (Vec3::new(0.3, 0.2, 0.5), Vec3::new(0.0, 0.6, 0.8));
    assert_eq!(mapped.sky().radiance(p, v, s), sky.radiance(p, v, s));
    std::fs::remove_dir_all(&dir).ok();
}

/// A SkyLut (the per-frame lookup tables) reproduces the single calls: the
/// tables' own interpolation on their own nodes, so what differs is float
/// rounding and the fast 2^x (relative error below 10⁻⁵, asserted in the
/// runtime's unit tests). The bound: 2·10⁻⁴ of each channel plus 10⁻⁶ of
/// the frame's brightest value, for viewers from the ground to the top,
/// suns from high to below the horizon, random views and the special ones
/// (degenerate, non-finite, horizon, sun) in every lane position; in space
/// and with too small a buffer it answers as the SkyView (the single
/// calls' bits).
#[test]
fn sky_lut_matches_single_calls() {
    sky_lut_matches_single_calls_of(bytes());
}

/// The same on a small hazy file, whose multiple table's azimuth axis
/// has a core (mapping 14, format 1.7): the LUT's azimuth nodes and
/// fractions follow the table's.
#[test]
fn sky_lut_matches_single_calls_on_a_hazy_file() {
    let (w, n) = common::hazy_words();
    let bytes = skytables_bake::writers::skytab::aligned_bytes(w, *n);
    let parsed = skytables_bake::writers::skytab::parse(bytes).unwrap();
    let multiple = skytables_formats::layout::SectionKind::SkyMultiple as u32;
    let axis = parsed
        .entries
        .iter()
        .find(|e| e.kind == multiple)
        .unwrap()
        .axes[3];
    assert_eq!(
        axis.mapping,
        skytables_formats::layout::AxisMapping::AzimuthCore
    );
    sky_lut_matches_single_calls_of(bytes);
}

fn sky_lut_matches_single_calls_of(bytes: &[u8]) {
    let sky = Sky::from_bytes(bytes).unwrap();
    let rg = sky.planet_radius_m();
    let mut buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
    let mut small = vec![0f32; skytables_runtime::sky_lut_len(&sky) - 1];
    let mut next = common::signed(0x6a09_e667_f3bc_c908);
    let (mut worst, mut compared) = (0f32, 0usize);
    for (h, sun) in [
        (0.0f32, Vec3::new(0.3, 0.1, 0.9)),
        (2.0, Vec3::new(0.0, 1.0, 0.02)),
        (1500.0, Vec3::new(0.99, 0.0, -0.05)),
        (4000.0, Vec3::new(0.0, -0.9, -0.14)),
        (30_000.0, Vec3::new(-0.2, 0.6, 0.5)),
        (99_000.0, Vec3::new(0.5, 0.5, 0.1)),
    ] {
        let p = Vec3::new(0.0, 0.3, 1.0).normalize() * (rg + h);
        let lut = skytables_runtime::SkyLut::new(&sky, p, sun, &mut buffer);
        let up = p.normalize();
        let mut views: Vec<Vec3> = (0..2000)
            .map(|_| Vec3::new(next(), next(), next()))
            .collect();
        for special in special_views(up, sun) {
            views.push(special);
            views.insert(views.len() / 2 + 1, special);
        }
        // An odd count: the last group is short.
        views.push(Vec3::X);
        let mut out = vec![Vec3::ZERO; views.len()];
        lut.radiance_xyz_batch(&views, &mut out);
        let want: Vec<Vec3> = views.iter().map(|v| sky.radiance_xyz(p, *v, sun)).collect();
        let peak = want.iter().map(|w| w.max_element()).fold(0.0, f32::max);
        for ((v, o), w) in views.iter().zip(&out).zip(&want) {
            assert!(o.is_finite() && o.cmpge(Vec3::ZERO).all(), "{o}");
            let err = ((*o - *w).abs() / (w.abs() * 2e-4 + Vec3::splat(peak * 1e-6))).max_element();
            assert!(err <= 1.0, "h {h} v {v}: lut {o}, single {w}");
            worst = worst.max(((*o - *w).abs() / w.max(Vec3::splat(1e-30))).max_element());
            compared += (w.y > peak * 1e-6) as usize;
        }
        assert_eq!(lut.radiance_xyz(views[0]), out[0]);
        // A buffer one float short: the SkyView's answers, the single
        // calls' bits.
        let fallback = skytables_runtime::SkyLut::new(&sky, p, sun, &mut small);
        let mut fb = vec![Vec3::ZERO; 9];
        fallback.radiance_xyz_batch(&views[..9], &mut fb);
        for (v, f) in views.iter().zip(&fb) {
            assert_eq!(*f, sky.radiance_xyz(p, *v, sun));
        }
    }
    // In space: the SkyView's fallback, the single calls.
    let p = Vec3::new(0.0, 0.0, rg + 5.0e6);
    let sun = Vec3::new(0.0, 0.6, 0.8);
    let lut = skytables_runtime::SkyLut::new(&sky, p, sun, &mut buffer);
    for v in [-Vec3::Z, Vec3::new(0.0, 0.2, -1.0), Vec3::X] {
        assert_eq!(lut.radiance_xyz(v), sky.radiance_xyz(p, v, sun));
    }
    println!("sky LUT: {compared} lit views, largest relative difference {worst:.2e}");
    assert!(compared > 8000, "{compared}");
}

/// A FogLut (the FogView's grids read four wide) gives the single fog
/// call's answers to rounding and the fast 2^x (relative error below
/// 10⁻⁵): in-scatter within 2·10⁻⁴ of each channel plus 10⁻⁶ of the
/// camera's brightest, transmittance within 2·10⁻⁴ absolute, for cameras
/// from the ground to space, 600 seeded targets each from 1 m to beyond
/// the baked distance, above and below the camera, and degenerate targets
/// in every lane position; too small a buffer goes through the tables.
#[test]
fn fog_lut_matches_single_calls() {
    let sky = Sky::from_bytes(bytes()).unwrap();
    let rg = sky.planet_radius_m();
    let need = skytables_runtime::fog_view_len(&sky);
    let mut buffer = vec![0f32; need];
    let mut small = vec![0f32; need - 1];
    let mut next = common::signed(0x3c6e_f372_fe94_f82b);
    let (mut lit, mut worst_in, mut worst_t) = (0, 0f32, 0f32);
    for (h, sun) in FOG_CAMERAS {
        let c = Vec3::new(0.0, 0.3, 1.0).normalize() * (rg + h);
        let lut = skytables_runtime::FogLut::new(&sky, c, sun, &mut buffer);
        let targets = fog_targets(c, rg, &mut next);
        let mut out = vec![(Vec3::ZERO, Vec3::ZERO); targets.len()];
        lut.fog_xyz_batch(&targets, &mut out);
        let want: Vec<(Vec3, Vec3)> = targets.iter().map(|t| sky.fog_xyz(c, *t, sun)).collect();
        let peak = want.iter().map(|w| w.0.max_element()).fold(0.0, f32::max);
        for ((t, o), w) in targets.iter().zip(&out).zip(&want) {
            let within = (o.0 - w.0)
                .abs()
                .cmple(w.0 * 2e-4 + Vec3::splat(peak * 1e-6))
                .all();
            assert!(
                within,
                "in-scatter: h {h} target {t}: lut {:?}, single {:?}",
                o, w
            );
            assert!(
                (o.1 - w.1).abs().max_element() <= 2e-4,
                "transmittance: h {h} target {t}: lut {:?}, single {:?}",
                o,
                w
            );
            worst_in =
                worst_in.max(((o.0 - w.0).abs() / w.0.max(Vec3::splat(1e-30))).max_element());
            worst_t = worst_t.max((o.1 - w.1).abs().max_element());
            lit += (w.0.y > peak * 1e-6) as usize;
        }
        assert_eq!(lut.fog_xyz(targets[7]), out[7]);
        let fallback = skytables_runtime::FogLut::new(&sky, c, sun, &mut small);
        for t in &targets[..20] {
            assert_eq!(fallback.fog_xyz(*t), sky.fog_xyz(c, *t, sun));
        }
    }
    println!(
        "fog LUT: {lit} lit targets, largest in-scatter difference {worst_in:.2e} (relative), transmittance {worst_t:.2e}"
    );
    assert!(lit > 2000, "{lit}");
}

/// The in-scatter fold (format 1.9) against the quadrature's pieces composed
/// wavelength by wavelength. A long segment is read in pieces of the
/// tables' 100 km; each far piece's in-scatter is seen through the air
/// before it. Per channel (the sunlight-weighted channel transmittance
/// times the piece's channel) that under-reads reddened light: a far
/// piece lit by a low sun is red within each colour channel, where the near
/// air lets more through than the sunlight-weighted average says. The
/// fold reconstructs the far piece's spectrum from its three channels on
/// a basis of reddened sunlight (`aerial::INSCATTER_FOLD_REDDENINGS`) and
/// attenuates it bin by bin. Checked on the bake's 15 bins of `earth`:
/// - where the near air is empty (t = 1) the kernel sums to the identity;
/// - a spectrum in the basis's span is attenuated exactly;
/// - the fog horizon set's far segments toward and across a sun 2° up to
///   4° below (single scattering from the quadrature, `compute_single_scattering`,
///   in 100 km pieces): composed with the fold, Y within 1 %, X within
///   2 % and Z within 3 % (where Z is at least 5 % of Y) of the pieces
///   composed per wavelength; composed per channel, Y is 4.8 to 53 % dark
///   (measured 2026-12-25: the fold's worst |Y| 0.40 %, |X| 1.77 %, |Z|
///   1.18 %; where Z is below 1 % of Y it is up to 14 % off).
#[test]
fn far_in_scatter_is_attenuated_bin_by_bin() {
    use skytables_bake::solvers::{mc, probe::FogGeometry, single};
    use skytables_bake::tables::{aerial, fold::Fold};
    let atm = Atmosphere::load("earth").unwrap().resampled(15);
    let fold = Fold::new(&atm, Channels::Xyz);
    let kernel = aerial::inscatter_fold(&atm, &fold).expect("three channels determined");
    let nw = atm.wavelengths.len();
    assert_eq!(kernel.len(), 9 * nw);
    // A = Σ_b K_b t_b, then A·s per channel.
    let attenuate = |t: &[f64], s: [f64; 3]| -> [f64; 3] {
        core::array::from_fn(|c| {
            (0..3)
                .map(|j| {
                    (0..nw)
                        .map(|b| kernel[9 * b + 3 * c + j] as f64 * t[b])
                        .sum::<f64>()
                        * s[j]
                })
                .sum()
        })
    };
    let channels = |spectrum: &[f64]| -> [f64; 3] {
        core::array::from_fn(|c| (0..nw).map(|b| fold.matrix[c][b] * spectrum[b]).sum())
    };
    let identity = attenuate(&vec![1.0; nw], [1.0, 0.0, 0.0]);
    for (c, x) in identity.iter().enumerate() {
        assert!((x - (c == 0) as u8 as f64).abs() < 1e-5, "{identity:?}");
    }
    let ratio_tau =
        |b: usize| (aerial::INSCATTER_FOLD_REFERENCE_NM / atm.wavelengths.centers_nm[b]).powi(4);
    let reddened: Vec<f64> = (0..nw)
        .map(|b| {
            atm.sun_irradiance[b]
                * (0.3 * (-1.5 * ratio_tau(b)).exp() + (-6.0 * ratio_tau(b)).exp())
        })
        .collect();
    let t: Vec<f64> = (0..nw).map(|b| (-2.0 * ratio_tau(b)).exp()).collect();
    let exact = channels(
        &reddened
            .iter()
            .zip(&t)
            .map(|(s, t)| s * t)
            .collect::<Vec<_>>(),
    );
    let got = attenuate(&t, channels(&reddened));
    for c in 0..3 {
        assert!((got[c] / exact[c] - 1.0).abs() < 1e-4, "{got:?} {exact:?}");
    }
    let sun_weight: Vec<Vec<f64>> = fold.scaled(&atm.sun_irradiance);
    let (mut worst, mut worst_per_channel) = ([0f64; 3], 1f64);
    for (camera_altitude_m, distance_m, azimuth_deg, sun_zenith_deg, target_altitude_m) in [
        (15_000.0, 412_855.0, 0.0, 92.0, 0.0),
        (3_000.0, 370_483.0, 0.0, 92.0, 4_000.0),
        (300.0, 281_534.0, 0.0, 92.0, 4_000.0),
        (3_000.0, 264_698.0, 0.0, 90.0, 1_000.0),
        (15_000.0, 457_760.0, 0.0, 88.0, 1_000.0),
        (1_000.0, 331_517.0, 45.0, 94.0, 4_000.0),
        (10_000.0, 570_286.0, 45.0, 94.0, 4_000.0),
    ] {
        let g = FogGeometry {
            camera_altitude_m,
            distance_m,
            azimuth_deg,
            sun_zenith_deg,
            target_altitude_m,
        };
        let (camera, target, sun) = g.vectors(&atm);
        let (dir, length) = ((target - camera).normalize(), (target - camera).length());
        let whole = channels(
            &single::compute_single_scattering(&atm, camera, dir, sun, Some(length)).inscatter,
        );
        let (mut folded, mut per_channel) = ([0f64; 3], [0f64; 3]);
        let mut near = vec![1.0; nw];
        let mut start = 0.0;
        while start < length - 1.0 {
            let piece = (length - start).min(100_000.0);
            let p = camera + dir * start;
            let s = single::compute_single_scattering(&atm, p, dir, sun, Some(piece));
            let sc = channels(&s.inscatter);
            let a = attenuate(&near, sc);
            for c in 0..3 {
                folded[c] += a[c];
                let t: f64 = (0..nw).map(|b| sun_weight[c][b] * near[b]).sum::<f64>()
                    / sun_weight[c].iter().sum::<f64>();
                per_channel[c] += t * sc[c];
            }
            let tp = mc::segment_transmittance(&atm, p, p + dir * piece);
            near.iter_mut().zip(&tp).for_each(|(n, t)| *n *= t);
            start += piece;
        }
        let e: [f64; 3] = core::array::from_fn(|c| folded[c] / whole[c] - 1.0);
        let ey = per_channel[1] / whole[1] - 1.0;
        eprintln!(
            "{g:?}: folded X {:+.2} Y {:+.2} Z {:+.2} % (Z/Y {:.3}); per channel Y {:+.1} %",
            100.0 * e[0],
            100.0 * e[1],
            100.0 * e[2],
            whole[2] / whole[1],
            100.0 * ey
        );
        worst[0] = worst[0].max(e[0].abs());
        worst[1] = worst[1].max(e[1].abs());
        if whole[2] >= 0.05 * whole[1] {
            worst[2] = worst[2].max(e[2].abs());
        }
        worst_per_channel = worst_per_channel.min(ey.abs());
    }
    assert!(
        worst[0] < 0.02 && worst[1] < 0.01 && worst[2] < 0.03,
        "{worst:?}"
    );
    assert!(
        worst_per_channel > 0.04,
        "per channel, the least error {worst_per_channel}"
    );
}
