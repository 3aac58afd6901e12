//! The atmosphere description: the example means exactly what it
//! says, the presets load, and every bad file is refused with an error that
//! names the field and the reason.

use skytables_bake::Atmosphere;
use skytables_bake::physics::density::DensityProfile;
use skytables_bake::physics::phase::Phase;

const EXAMPLE: &str = include_str!("../../docs/examples/example.toml");

#[test]
fn example_means_what_it_says() {
    let a = Atmosphere::from_toml("example", EXAMPLE).unwrap();
    assert_eq!(a.name, "example");
    assert_eq!(a.planet_radius_m, 6_360_000.0);
    assert_eq!(a.top_radius_m, 6_460_000.0);
    assert_eq!(a.wavelengths.centers_nm, vec![440.0, 550.0, 680.0]);
    assert_eq!(a.ground_albedo, vec![0.1; 3]);
    assert_eq!(a.sun_irradiance, vec![1.0; 3]);
    assert!((a.sun_angular_radius_rad - 0.2666f64.to_radians()).abs() < 1e-15);
    assert_eq!(a.species.len(), 3);
    let air = &a.species[0];
    assert_eq!(air.name, "air");
    assert_eq!(air.phase, Phase::Rayleigh);
    assert_eq!(
        air.density,
        DensityProfile::Exponential {
            scale_height_m: 8000.0
        }
    );
    for (i, l) in [440.0f64, 550.0, 680.0].iter().enumerate() {
        let want = 1.24062e-6 * (l / 1000.0).powi(-4);
        assert!((air.scattering_per_m[i] - want).abs() < 1e-18);
        assert_eq!(air.absorption_per_m[i], 0.0);
    }
    let aerosol = &a.species[1];
    assert_eq!(aerosol.phase, Phase::HenyeyGreenstein { g: 0.8 });
    assert_eq!(
        aerosol.density,
        DensityProfile::Exponential {
            scale_height_m: 1200.0
        }
    );
    assert_eq!(aerosol.scattering_per_m, vec![3.996e-6; 3]);
    assert_eq!(aerosol.absorption_per_m, vec![0.444e-6; 3]);
    let ozone = &a.species[2];
    assert_eq!(ozone.phase, Phase::None);
    assert_eq!(
        ozone.density,
        DensityProfile::Tent {
            bottom_m: 10_000.0,
            peak_m: 25_000.0,
            top_m: 40_000.0
        }
    );
    assert_eq!(ozone.scattering_per_m, vec![0.0; 3]);
    assert_eq!(ozone.absorption_per_m, vec![0.085e-6, 1.881e-6, 0.650e-6]);
}

#[test]
fn presets_load_with_their_documented_values() {
    let earth = Atmosphere::load("earth").unwrap();
    assert_eq!(earth.wavelengths.len(), 41);
    assert_eq!(earth.wavelengths.centers_nm[0], 380.0);
    assert_eq!(earth.wavelengths.centers_nm[40], 780.0);
    let aerosol = &earth.species[1];
    assert_eq!(aerosol.phase, Phase::CornetteShanks { g: 0.8 });
    let ext = aerosol.extinction_per_m(0);
    assert!(
        (ext - 4.44e-6).abs() < 1e-15 && (aerosol.scattering_per_m[0] / ext - 0.9).abs() < 1e-12
    );
    // 300 DU spread over the tent: ∫ρ dh = 15 km, so the peak holds
    // 300 · 2.687e20 / 15000 molecules per m³.
    let ozone = &earth.species[2];
    let peak = 300.0 * 2.687e20 / 15_000.0;
    let i550 = 17; // 550 nm; its bin 545–555 nm averages two 10 nm rows
    let sigma = 0.5 * (3.091e-25 + 3.5e-25);
    assert!((ozone.absorption_per_m[i550] / (peak * sigma) - 1.0).abs() < 1e-12);
    // Sun: ASTM G-173 bin averages (≈1.8–2.1 W m⁻² nm⁻¹ in the visible).
    assert!(earth.sun_irradiance.iter().all(|&e| e > 0.5 && e < 2.5));
    let hazy = Atmosphere::load("earth-hazy").unwrap();
    let aod_550: f64 = hazy.species[1].extinction_per_m(17) * 1200.0;
    assert!(
        (aod_550 - 0.2 * 0.55f64.powf(-1.3)).abs() < 1e-3,
        "{aod_550}"
    );
    let r = Atmosphere::load("rayleigh").unwrap();
    assert_eq!(r.species.len(), 1);
}

#[test]
fn tables_power_laws_and_ozone_columns_evaluate() {
    let text = EXAMPLE
        .replace(
            "absorption_per_m = [0.085e-6, 1.881e-6, 0.650e-6]",
            "absorption_per_m = { kind = \"ozone-column\", dobson_units = 300.0 }",
        )
        .replace(
            "scattering_per_m = 3.996e-6",
            "scattering_per_m = { kind = \"table\", wavelengths_nm = [400.0, 700.0], values = [4e-6, 1e-6] }",
        );
    let a = Atmosphere::from_toml("t", &text).unwrap();
    assert!((a.species[1].scattering_per_m[1] - 2.5e-6).abs() < 1e-18);
    assert!(a.species[2].absorption_per_m[1] > 1.5e-6);
}

/// Replaces `from` (which must occur) in the example and expects an error
/// naming `field` whose reason contains `reason`.
fn rejects(from: &str, to: &str, field: &str, reason: &str) {
    assert!(
        EXAMPLE.contains(from),
        "test setup: {from:?} not in the example"
    );
    let text = EXAMPLE.replacen(from, to, 1);
    let e = Atmosphere::from_toml("bad.toml", &text).expect_err("must be rejected");
    assert_eq!(e.field, field, "{e}");
    assert!(
        e.reason.contains(reason),
        "reason {:?} lacks {reason:?}",
        e.reason
    );
    assert!(
        e.to_string().contains(field) && e.to_string().contains("bad.toml"),
        "{e}"
    );
}

#[test]
fn unknown_field() {
    rejects(
        "ground_albedo = 0.1",
        "ground_albedo = 0.1\nground_colour = 3",
        "ground_colour",
        "unknown field",
    );
    rejects(
        "phase = { kind = \"rayleigh\" }",
        "phase = { kind = \"rayleigh\" }\ncolour = 1",
        "species[0].colour",
        "unknown field",
    );
    rejects(
        "scale_height_m = 1200.0",
        "scale_height_m = 1200.0, height = 3",
        "species[1].density",
        "unknown field",
    );
}

#[test]
fn wrong_type() {
    rejects(
        "ground_albedo = 0.1",
        "ground_albedo = \"white\"",
        "ground_albedo",
        "invalid type",
    );
    rejects(
        "planet_radius_m = 6360000.0",
        "planet_radius_m = \"big\"",
        "planet_radius_m",
        "invalid type",
    );
    rejects(
        "name = \"air\"",
        "name = 3",
        "species[0].name",
        "invalid type",
    );
    rejects(
        "kind = \"rayleigh\"",
        "kind = \"raleigh\"",
        "species[0].phase.kind",
        "unknown variant",
    );
}

#[test]
fn negative_scale_height() {
    rejects(
        "scale_height_m = 8000.0",
        "scale_height_m = -8000.0",
        "species[0].density.scale_height_m",
        "positive",
    );
}

#[test]
fn top_not_above_planet() {
    rejects(
        "top_radius_m = 6460000.0",
        "top_radius_m = 6360000.0",
        "top_radius_m",
        "above the planet",
    );
}

#[test]
fn wavelength_outside_the_data() {
    let text = EXAMPLE.replace("irradiance = 1.0 ", "irradiance = \"astm-g173\" ");
    assert!(Atmosphere::from_toml("ok", &text).is_ok());
    let text = text.replace("[440.0, 550.0, 680.0]", "[250.0, 550.0, 680.0]");
    let e = Atmosphere::from_toml("bad.toml", &text).unwrap_err();
    assert_eq!(e.field, "sun.irradiance", "{e}");
    assert!(e.reason.contains("250 nm is outside"), "{e}");
    rejects(
        "absorption_per_m = [0.085e-6, 1.881e-6, 0.650e-6]",
        "absorption_per_m = { kind = \"table\", wavelengths_nm = [500.0, 700.0], values = [1e-7, 2e-7] }",
        "species[2].absorption_per_m",
        "440 nm is outside",
    );
}

#[test]
fn list_length_not_equal_to_wavelength_count() {
    rejects(
        "ground_albedo = 0.1",
        "ground_albedo = [0.1, 0.2]",
        "ground_albedo",
        "2 values but there are 3 wavelengths",
    );
    rejects(
        "[0.085e-6, 1.881e-6, 0.650e-6]",
        "[0.085e-6, 1.881e-6]",
        "species[2].absorption_per_m",
        "2 values but there are 3",
    );
}

#[test]
fn nan_or_infinity() {
    rejects(
        "ground_albedo = 0.1",
        "ground_albedo = nan",
        "ground_albedo",
        "finite",
    );
    rejects(
        "planet_radius_m = 6360000.0",
        "planet_radius_m = inf",
        "planet_radius_m",
        "finite",
    );
    rejects(
        "scattering_per_m = 3.996e-6",
        "scattering_per_m = -inf",
        "species[1].scattering_per_m",
        "finite",
    );
    rejects("g = 0.8", "g = nan", "species[1].phase.g", "finite");
}

#[test]
fn no_species() {
    let cut = EXAMPLE.find("[[species]]").unwrap();
    let text = format!("species = []\n{}", &EXAMPLE[..cut]);
    let e = Atmosphere::from_toml("bad.toml", &text).unwrap_err();
    assert_eq!(e.field, "species");
    assert!(e.reason.contains("at least one species"), "{e}");
    let e = Atmosphere::from_toml("bad.toml", &EXAMPLE[..cut]).unwrap_err();
    assert!(e.reason.contains("missing field `species`"), "{e}");
}

#[test]
fn other_physical_nonsense() {
    rejects("g = 0.8", "g = 1.0", "species[1].phase.g", "(-1, 1)");
    rejects(
        "ground_albedo = 0.1",
        "ground_albedo = 1.5",
        "ground_albedo",
        "outside [0, 1]",
    );
    rejects(
        "bottom_m = 10000.0",
        "bottom_m = 30000.0",
        "species[2].density",
        "bottom_m < peak_m < top_m",
    );
    rejects(
        "[440.0, 550.0, 680.0]",
        "[550.0, 440.0, 680.0]",
        "wavelengths_nm",
        "strictly increasing",
    );
    rejects(
        "absorption_per_m = 0.444e-6",
        "absorption_per_m = -0.444e-6",
        "species[1].absorption_per_m",
        "≥ 0",
    );
    rejects(
        "name = \"aerosol\"",
        "name = \"air\"",
        "species[1].name",
        "used twice",
    );
    rejects(
        "scattering_per_m = 0.0",
        "scattering_per_m = 1e-6",
        "species[2].scattering_per_m",
        "absorbs only",
    );
}

#[test]
fn syntax_error_reports_the_line() {
    let e = Atmosphere::from_toml("bad.toml", "name = \n").unwrap_err();
    assert!(e.reason.contains("line 1"), "{e}");
}

#[test]
fn unknown_preset_or_missing_file() {
    let e = Atmosphere::load("mars-but-not-a-file").unwrap_err();
    assert!(e.reason.contains("earth, earth-hazy, rayleigh"), "{e}");
}

#[test]
fn scene_table_parses_and_is_validated() {
    let text = format!(
        "{EXAMPLE}\n[scene]\nmax_altitude_m = 15000.0\nmin_sun_elevation_deg = -6.0\nchannels = \"srgb\"\n"
    );
    let a = Atmosphere::from_toml("s", &text).unwrap();
    assert_eq!(a.scene.max_altitude_m, Some(15000.0));
    assert_eq!(a.scene.channels.as_deref(), Some("srgb"));
    let e = Atmosphere::from_toml("s", &format!("{EXAMPLE}\n[scene]\naltitude = 1\n")).unwrap_err();
    assert_eq!(e.field, "scene.altitude", "{e}");
    let a =
        Atmosphere::from_toml("s", &format!("{EXAMPLE}\n[scene]\nprecision = \"f16\"\n")).unwrap();
    assert_eq!(a.scene.precision.as_deref(), Some("f16"));
    let e = Atmosphere::from_toml("s", &format!("{EXAMPLE}\n[scene]\nprecision = \"f8\"\n"))
        .unwrap_err();
    assert_eq!(e.field, "scene.precision");
    assert!(e.reason.contains("\"f8\""), "{e}");
    let e = Atmosphere::from_toml("s", &format!("{EXAMPLE}\n[scene]\nmax_altitude_m = -5.0\n"))
        .unwrap_err();
    assert_eq!(e.field, "scene.max_altitude_m");
}
