//! Validation of the reference solvers (issue 2, "Tests that must hold").
//! Every tolerance is either a closed form's rounding level or derived from
//! the Monte Carlo standard error the solver reports; seeds are fixed.

use glam::DVec3;
use skytables_bake::physics::geometry::direction_about;
use skytables_bake::solvers::mc::{self, McSettings, PathStart};
use skytables_bake::solvers::probe::{ProbeGeometry, sun_direction, view_direction};
use skytables_bake::solvers::rng::Rng;
use skytables_bake::solvers::single::compute_single_scattering;
use skytables_tests::{atmosphere, example};

const R: f64 = 6_360_000.0;

/// A probe geometry: viewer altitude (m), sun zenith, view zenith and
/// view azimuth from the sun's (degrees).
fn probe(
    altitude_m: f64,
    sun_zenith_deg: f64,
    view_zenith_deg: f64,
    azimuth_deg: f64,
) -> ProbeGeometry {
    ProbeGeometry {
        altitude_m,
        sun_zenith_deg,
        view_zenith_deg,
        azimuth_deg,
    }
}

fn one_species(density: &str, phase: &str, scattering: f64, albedo: f64) -> String {
    format!(
        r#"
name = "test"
planet_radius_m = 6360000.0
top_radius_m = 6460000.0
wavelengths_nm = [550.0]
ground_albedo = {albedo}
[sun]
irradiance = 1.0
[[species]]
name = "s"
phase = {phase}
density = {density}
scattering_per_m = {scattering:e}
absorption_per_m = 0.0
"#
    )
}

/// Optically thin limit: L = E σ_s p(θ) ∫ρ ds, with ∫ρ ds in closed form.
#[test]
fn optically_thin_limit_matches_closed_form() {
    let sigma = 1e-12;
    // Constant density: ∫ρ ds is the chord to the top.
    let atm = atmosphere(&one_species(
        r#"{ kind = "constant" }"#,
        r#"{ kind = "rayleigh" }"#,
        sigma,
        0.0,
    ));
    for (alt, vz, sz, az) in [
        (0.0, 45.0, 30.0, 90.0),
        (0.0, 89.0, 60.0, 0.0),
        (5000.0, 10.0, 80.0, 180.0),
        (40_000.0, 70.0, 20.0, 45.0),
    ] {
        let g = probe(alt, sz, vz, az);
        let (viewer, view, sun) = g.vectors(&atm);
        let s = compute_single_scattering(&atm, viewer, view, sun, None);
        let r = R + alt;
        let mu = view.z;
        let chord = skytables_bake::physics::geometry::distance_to_sphere_exit(r, mu, 6_460_000.0);
        let want = sigma * skytables_formats::phase::rayleigh(view.dot(sun)) * chord;
        let rel = (s.inscatter[0] - want).abs() / want;
        eprintln!("thin limit, constant density, {g:?}: relative error {rel:.2e}");
        assert!(
            rel < 1e-3,
            "constant, {g:?}: {} vs {want} ({rel:e})",
            s.inscatter[0]
        );
    }
    // Exponential density, vertical view: ∫ρ ds = H (1 − e^{−Δ/H}).
    let atm = atmosphere(&one_species(
        r#"{ kind = "exponential", scale_height_m = 8000.0 }"#,
        r#"{ kind = "henyey-greenstein", g = 0.7 }"#,
        sigma,
        0.0,
    ));
    let viewer = DVec3::new(0.0, 0.0, R);
    let sun = sun_direction(40f64.to_radians());
    let s = compute_single_scattering(&atm, viewer, DVec3::Z, sun, None);
    let column = 8000.0 * (1.0 - (-100_000.0f64 / 8000.0).exp());
    let want = sigma * skytables_formats::phase::henyey_greenstein(0.7, DVec3::Z.dot(sun)) * column;
    let rel = (s.inscatter[0] - want).abs() / want;
    eprintln!("thin limit, exponential, vertical: relative error {rel:.2e}");
    assert!(
        rel < 1e-3,
        "exponential vertical: {} vs {want} ({rel:e})",
        s.inscatter[0]
    );
}

/// Not thin: sun at the zenith, view straight down from the top. With
/// u = e^{−h/H}, L = E σ_s p(−1) H (1 − e^{−2βH(1−u_top)}) / (2βH).
#[test]
fn thick_backscatter_matches_closed_form() {
    let beta = 2e-5;
    let h = 8000.0;
    let atm = atmosphere(&one_species(
        r#"{ kind = "exponential", scale_height_m = 8000.0 }"#,
        r#"{ kind = "rayleigh" }"#,
        beta,
        0.0,
    ));
    let top = DVec3::new(0.0, 0.0, 6_460_000.0);
    let s = compute_single_scattering(&atm, top, -DVec3::Z, DVec3::Z, None);
    let u_top = (-100_000.0f64 / h).exp();
    let x = 2.0 * beta * h * (1.0 - u_top);
    let want =
        beta * skytables_formats::phase::rayleigh(-1.0) * h * (1.0 - (-x).exp()) / (2.0 * beta * h);
    let rel = (s.inscatter[0] - want).abs() / want;
    eprintln!("thick backscatter from the top: relative error {rel:.2e}");
    assert!(rel < 1e-4, "{} vs {want} ({rel:e})", s.inscatter[0]);
    // And the view straight up from the ground with the sun overhead:
    // the total optical depth is the same for every sample point.
    let s = compute_single_scattering(&atm, DVec3::new(0.0, 0.0, R), DVec3::Z, DVec3::Z, None);
    let tau = beta * h * (1.0 - u_top);
    let want = beta * skytables_formats::phase::rayleigh(1.0) * (-tau).exp() * h * (1.0 - u_top);
    let rel = (s.inscatter[0] - want).abs() / want;
    eprintln!("thick zenith view, sun overhead: relative error {rel:.2e}");
    assert!(rel < 1e-4, "{} vs {want} ({rel:e})", s.inscatter[0]);
}

fn geometries() -> Vec<ProbeGeometry> {
    let mut v = Vec::new();
    for &(alt, sz, vz, az) in &[
        (0.0, 30.0, 45.0, 90.0),
        (0.0, 30.0, 0.0, 0.0),
        (0.0, 30.0, 30.0, 0.0), // at the sun (aureole)
        (0.0, 60.0, 89.5, 0.0), // horizon, toward the sun
        (0.0, 60.0, 90.0, 180.0),
        (0.0, 60.0, 90.5, 90.0), // just below the horizon
        (0.0, 0.0, 120.0, 0.0),  // ground-hitting (sun at zenith)
        (0.0, 85.0, 80.0, 30.0),
        (0.0, 89.5, 88.0, 0.0),   // sunset
        (0.0, 93.0, 80.0, 0.0),   // twilight
        (0.0, 96.0, 60.0, 0.0),   // civil twilight end
        (0.0, 92.0, 89.0, 180.0), // twilight, away from the sun
        (1000.0, 45.0, 91.0, 45.0),
        (1000.0, 70.0, 150.0, 120.0),
        (10_000.0, 30.0, 60.0, 150.0),
        (10_000.0, 94.0, 92.0, 0.0), // twilight from 10 km, below horizon
        (40_000.0, 50.0, 95.0, 0.0),
        (40_000.0, 97.0, 96.0, 10.0),
        (40_000.0, 30.0, 10.0, 20.0), // looking up from 40 km: a thin ray (forced collision in a scaled medium)
        (100_000.0, 40.0, 100.0, 60.0), // at the top looking down
        (300_000.0, 60.0, 107.0, 0.0), // from space at the limb
        (0.0, 10.0, 170.0, 20.0),     // looking down from the ground
        (5000.0, 80.0, 85.0, 5.0),
    ] {
        v.push(probe(alt, sz, vz, az));
    }
    v
}

/// Monte Carlo order 1 equals the quadrature within 3 standard errors.
#[test]
fn monte_carlo_order_one_matches_quadrature() {
    let atm = example();
    let settings = McSettings {
        paths_per_wavelength: 1 << 15,
        seed: 20261213,
        ..Default::default()
    };
    let mut worst = 0.0f64;
    let mut compared = 0;
    for g in geometries() {
        let (viewer, view, sun) = g.vectors(&atm);
        let q = compute_single_scattering(&atm, viewer, view, sun, None).radiance();
        let e = mc::reference_radiance(&atm, viewer, view, sun, settings);
        for w in 0..atm.wavelengths.len() {
            let (m, se) = (e.orders[0][w], e.orders_std_error[0][w]);
            if q[w] == 0.0 {
                assert_eq!(m, 0.0, "{g:?}: quadrature 0 but MC {m}");
                continue;
            }
            if se == 0.0 {
                // Every path took the same order-1 route (a viewer on the
                // ground looking down: reflection at distance 0).
                assert!(
                    (m - q[w]).abs() <= 1e-6 * q[w],
                    "{g:?} λ{w}: {m} vs {}",
                    q[w]
                );
                continue;
            }
            assert!(se < 0.2 * q[w], "{g:?} λ{w}: weak estimate {m} ± {se}");
            let z = (m - q[w]) / se;
            worst = worst.max(z.abs());
            compared += 1;
            assert!(
                z.abs() < 3.0,
                "{g:?} λ{w}: MC {m} ± {se} vs quadrature {} (z = {z:.2})",
                q[w]
            );
        }
    }
    let geometries = geometries().len();
    assert!(
        geometries >= 20 && compared >= 55,
        "{geometries} geometries, {compared} z-tests"
    );
    eprintln!("order 1: {compared} comparisons, worst |z| = {worst:.2}");
}

/// Cosine-weighted views down from the top of a (nearly flat) atmosphere:
/// π·L averages to the upward flux.
struct TopFlux {
    top: DVec3,
}

impl PathStart for TopFlux {
    fn start(&self, rng: &mut Rng) -> (DVec3, DVec3, f64) {
        let u = rng.uniform();
        let phi = std::f64::consts::TAU * rng.uniform();
        (
            self.top,
            direction_about(-DVec3::Z, u.sqrt(), phi),
            std::f64::consts::PI,
        )
    }
}

fn flat_conservative(albedo: f64) -> skytables_bake::Atmosphere {
    // 1000 × Earth's radius: the sun's zenith angle changes by < 1e-4 over
    // the few hundred km light spreads sideways.
    atmosphere(&format!(
        r#"
planet_radius_m = 6.36e9
top_radius_m = 6.3601e9
wavelengths_nm = [440.0, 680.0]
ground_albedo = {albedo}
[sun]
irradiance = 1.0
[[species]]
name = "air"
phase = {{ kind = "rayleigh" }}
density = {{ kind = "exponential", scale_height_m = 8000.0 }}
scattering_per_m = {{ kind = "power-law", at_1000nm = 1.24062e-6, exponent = 4.0 }}
[[species]]
name = "aerosol"
phase = {{ kind = "cornette-shanks", g = 0.8 }}
density = {{ kind = "exponential", scale_height_m = 1200.0 }}
scattering_per_m = 2e-5
"#
    ))
}

/// Energy: no absorption, ground albedo 1: upward flux at the top equals
/// μ_s·E0 within Monte Carlo error; with albedo 0.5 it must not.
#[test]
fn energy_is_conserved_without_absorption() {
    let settings = McSettings {
        paths_per_wavelength: 1 << 16,
        seed: 7,
        ..Default::default()
    };
    for sun_zenith_deg in [30.0f64, 60.0] {
        let atm = flat_conservative(1.0);
        let top = DVec3::new(0.0, 0.0, atm.top_radius_m);
        let sun = sun_direction(sun_zenith_deg.to_radians());
        let e = mc::estimate(&atm, sun, &TopFlux { top }, None, settings);
        let want = sun.z;
        for w in 0..2 {
            let z = (e.mean[w] - want) / e.std_error[w];
            eprintln!(
                "energy θs {sun_zenith_deg}° λ{w}: flux/μsE0 = {:.5} ± {:.5} (z = {z:.2})",
                e.mean[w] / want,
                e.std_error[w] / want
            );
            assert!(
                z.abs() < 3.0,
                "θs {sun_zenith_deg}: flux {} ± {} vs μs E0 = {want} (z = {z:.2})",
                e.mean[w],
                e.std_error[w]
            );
            assert!(
                e.std_error[w] < 0.01 * want,
                "too noisy: {}",
                e.std_error[w]
            );
        }
    }
    // The test has power: half the energy reaching the ground is lost.
    let atm = flat_conservative(0.5);
    let sun = sun_direction(30f64.to_radians());
    let top = DVec3::new(0.0, 0.0, atm.top_radius_m);
    let e = mc::estimate(&atm, sun, &TopFlux { top }, None, settings);
    let z = (e.mean[1] - sun.z) / e.std_error[1];
    eprintln!(
        "energy with albedo 0.5: flux/μsE0 = {:.4} (z = {z:.1})",
        e.mean[1] / sun.z
    );
    assert!(z < -10.0, "albedo 0.5 should lose energy: z = {z}");
}

/// Symmetry: radiance at azimuth φ equals radiance at −φ.
#[test]
fn radiance_is_symmetric_in_azimuth() {
    let atm = example();
    let settings_a = McSettings {
        paths_per_wavelength: 1 << 15,
        seed: 11,
        ..Default::default()
    };
    let settings_b = McSettings {
        paths_per_wavelength: 1 << 15,
        seed: 12,
        ..Default::default()
    };
    for (alt, sz, vz, az) in [
        (0.0, 30.0, 60.0, 40.0),
        (1000.0, 92.0, 85.0, 150.0),
        (10_000.0, 60.0, 100.0, 75.0),
    ] {
        let g = |a: f64| probe(alt, sz, vz, a);
        let (v1, d1, s1) = g(az).vectors(&atm);
        let (v2, d2, s2) = g(-az).vectors(&atm);
        let q1 = compute_single_scattering(&atm, v1, d1, s1, None).radiance();
        let q2 = compute_single_scattering(&atm, v2, d2, s2, None).radiance();
        for w in 0..3 {
            assert!(
                (q1[w] - q2[w]).abs() <= 1e-9 * q1[w].abs().max(1e-300),
                "single: {} vs {}",
                q1[w],
                q2[w]
            );
        }
        let m1 = mc::reference_radiance(&atm, v1, d1, s1, settings_a);
        let m2 = mc::reference_radiance(&atm, v2, d2, s2, settings_b);
        for w in 0..3 {
            let se = (m1.std_error[w].powi(2) + m2.std_error[w].powi(2)).sqrt();
            let z = (m1.mean[w] - m2.mean[w]) / se;
            assert!(
                z.abs() < 3.0,
                "MC: {} vs {} (z = {z:.2})",
                m1.mean[w],
                m2.mean[w]
            );
        }
    }
}

/// The same seed gives the same estimate, whatever the thread count.
#[test]
fn monte_carlo_is_deterministic_across_thread_counts() {
    let atm = example();
    let (viewer, view, sun) = probe(0.0, 30.0, 45.0, 90.0).vectors(&atm);
    let s = McSettings {
        paths_per_wavelength: 10_000,
        seed: 3,
        ..Default::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| mc::reference_radiance(&atm, viewer, view, sun, s))
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.mean, b.mean);
    assert_eq!(a.orders, b.orders);
}

/// Views from space that miss the atmosphere see nothing; a view from space
/// into the limb sees the same sky as the reference from the top.
#[test]
fn views_from_space() {
    let atm = example();
    let viewer = DVec3::new(0.0, 0.0, 2.0 * R);
    let sun = sun_direction(0.5);
    let miss = compute_single_scattering(&atm, viewer, DVec3::X, sun, None);
    assert!(miss.inscatter.iter().all(|&x| x == 0.0));
    let view = view_direction(3.0, 0.0);
    let far = compute_single_scattering(&atm, viewer, view, sun, None).radiance();
    let span = skytables_bake::physics::geometry::shell_span(viewer, view, R, 6_460_000.0).unwrap();
    let entry = viewer + view * span.t_start;
    let near = compute_single_scattering(&atm, entry, view, sun, None).radiance();
    for w in 0..3 {
        assert!(
            (far[w] - near[w]).abs() <= 1e-6 * near[w],
            "{} vs {}",
            far[w],
            near[w]
        );
    }
}

/// Twilight's variance reduction (next-event estimation through the
/// planet's shadow, the lobe toward the lit air, collisions spread toward
/// the thin high air) changes the estimator, not what it estimates: with
/// the sun 3–7° below the horizon, where the plain path tracer still
/// converges, both agree per wavelength and per order within 4 combined
/// standard errors wherever the plain one resolves them, and the new one
/// is the more precise.
#[test]
fn twilight_estimators_agree() {
    let atm = example();
    let plain = McSettings {
        paths_per_wavelength: 1 << 18,
        seed: 41,
        shadow_next_event: false,
    };
    let reduced = McSettings {
        paths_per_wavelength: 1 << 14,
        seed: 42,
        shadow_next_event: true,
    };
    let (mut compared, mut worst, mut gain) = (0, 0.0f64, Vec::new());
    for (alt, sz, vz, az) in [
        (0.0, 94.0, 60.0, 0.0),
        (0.0, 96.0, 85.0, 180.0),
        (0.0, 97.0, 0.0, 0.0),
        (10_000.0, 95.0, 93.0, 0.0),
        (40_000.0, 97.0, 120.0, 90.0),
    ] {
        let g = probe(alt, sz, vz, az);
        let (viewer, view, sun) = g.vectors(&atm);
        let a = mc::reference_radiance(&atm, viewer, view, sun, plain);
        let b = mc::reference_radiance(&atm, viewer, view, sun, reduced);
        for w in 0..atm.wavelengths.len() {
            let pairs = std::iter::once((a.mean[w], a.std_error[w], b.mean[w], b.std_error[w]))
                .chain((0..mc::ORDER_BINS).map(|i| {
                    (
                        a.orders[i][w],
                        a.orders_std_error[i][w],
                        b.orders[i][w],
                        b.orders_std_error[i][w],
                    )
                }));
            for (ma, sa, mb, sb) in pairs {
                // Where the plain tracer has not resolved a bin (over 10 %
                // relative error: it samples the lit air too rarely for its
                // own error estimate to hold; 10 km, 95°, 440 nm, order 1:
                // plain 6.7e-10 ± 69 %, reduced 3.70e-8 ± 1.5 %, the
                // quadrature 3.709e-8), there is nothing to compare.
                if !(sa < 0.1 * ma.abs()) {
                    continue;
                }
                let z = (ma - mb) / (sa * sa + sb * sb).sqrt();
                worst = worst.max(z.abs());
                compared += 1;
                assert!(
                    z.abs() < 4.0,
                    "{g:?} λ{w}: plain {ma} ± {sa}, reduced {mb} ± {sb} (z = {z:.2})"
                );
            }
            // Variance × paths, plain over reduced (16 times the paths).
            gain.push((a.std_error[w] / b.std_error[w]).powi(2) * 16.0);
            eprintln!(
                "{g:?} λ{w}: plain {:.4e} ± {:.2} %, reduced {:.4e} ± {:.2} %",
                a.mean[w],
                100.0 * a.std_error[w] / a.mean[w],
                b.mean[w],
                100.0 * b.std_error[w] / b.mean[w]
            );
        }
    }
    gain.sort_by(f64::total_cmp);
    eprintln!(
        "twilight estimators: {compared} comparisons, worst |z| = {worst:.2}; \
         variance per path, plain / reduced: {:.1} to {:.1}",
        gain[0],
        gain[gain.len() - 1]
    );
    assert!(compared >= 30, "{compared} comparisons");
    assert!(
        gain[gain.len() / 2] > 1.0,
        "the reduced estimator is no more precise per path: {gain:?}"
    );
}

/// Deep twilight, order 1 against the quadrature (the second method): views
/// that reach the sunlit air with the sun 9–18° below the horizon, where
/// nearly every collision of a plain path tracer falls in the shadow.
#[test]
fn deep_twilight_order_one_matches_quadrature() {
    let atm = example();
    let settings = McSettings {
        paths_per_wavelength: 1 << 14,
        seed: 43,
        ..Default::default()
    };
    let mut compared = 0;
    for (alt, sz, vz, az) in [
        (0.0, 99.0, 88.0, 0.0),
        (10_000.0, 102.0, 90.0, 0.0),
        (40_000.0, 102.0, 92.0, 0.0),
        (40_000.0, 108.0, 94.0, 0.0),
        (80_000.0, 108.0, 93.0, 20.0),
    ] {
        let g = probe(alt, sz, vz, az);
        let (viewer, view, sun) = g.vectors(&atm);
        let q = compute_single_scattering(&atm, viewer, view, sun, None).radiance();
        let e = mc::reference_radiance(&atm, viewer, view, sun, settings);
        for w in 0..atm.wavelengths.len() {
            let (m, se) = (e.orders[0][w], e.orders_std_error[0][w]);
            assert!(q[w] > 0.0, "{g:?} λ{w}: the view must reach sunlit air");
            assert!(se < 0.05 * q[w], "{g:?} λ{w}: weak estimate {m} ± {se}");
            let z = (m - q[w]) / se;
            eprintln!(
                "deep twilight {g:?} λ{w}: order 1 {m:.4e} ± {:.2} %, quadrature {:.4e} (z = {z:.2})",
                100.0 * se / m,
                q[w]
            );
            assert!(
                z.abs() < 3.0,
                "{g:?} λ{w}: MC {m} ± {se} vs {} (z = {z:.2})",
                q[w]
            );
            compared += 1;
        }
    }
    assert_eq!(compared, 15);
}
