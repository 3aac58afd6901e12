//! The C ABI from C: builds the runtime as a static library with the
//! `capi` feature, compiles `tests/c/capi_check.c` against
//! `runtime/include/skytables.h` with the system C compiler, runs it on a
//! small bake and checks every answer equals the Rust call's, bit for bit.

mod common;

use glam::Vec3;
use skytables_runtime::Sky;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// Builds `libskytables_runtime.a` (its own target directory, so the
/// outer cargo's lock is not contended) and returns its path.
fn static_library() -> PathBuf {
    let ws = workspace();
    let target = ws.join("target").join("capi");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = Command::new(cargo)
        .args(["rustc", "--release", "--quiet", "--features", "capi"])
        .args(["--crate-type", "staticlib", "--manifest-path"])
        .arg(ws.join("runtime").join("Cargo.toml"))
        .arg("--target-dir")
        .arg(&target)
        .output()
        .expect("run cargo");
    assert!(
        out.status.success(),
        "building the C library failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    target.join("release").join("libskytables_runtime.a")
}

fn fmt3(tag: &str, v: Vec3) -> String {
    // Rust's shortest round-trip form and C's %.9g parse to the same float;
    // compare parsed values, not text.
    format!("{tag} {} {} {}", v.x, v.y, v.z)
}

fn parse(line: &str) -> (String, Vec<f32>) {
    let mut it = line.split_whitespace();
    let tag = it.next().unwrap().to_string();
    (tag, it.map(|x| x.parse().unwrap()).collect())
}

#[test]
fn c_program_gets_the_rust_answers() {
    let dir = std::env::temp_dir().join(format!("skytables-capi-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let tables = dir.join("small.skytab");
    std::fs::write(&tables, common::small_bake()).unwrap();
    let lib = static_library();
    let exe = dir.join("capi_check");
    let ws = workspace();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(ws.join("runtime").join("include"))
        .arg(ws.join("tests").join("c").join("capi_check.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .unwrap_or_else(|e| panic!("the C compiler `{cc}` is needed for this test: {e}"));
    assert!(
        out.status.success(),
        "compiling the C test failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );

    // Queries: seeded positions, directions and suns, plus hostile ones.
    let sky = Sky::from_bytes(common::small_bake()).unwrap();
    let rg = sky.planet_radius_m();
    let mut next = common::signed(0x9e37_79b9_7f4a_7c15);
    let mut input = String::new();
    let mut want = vec![format!("radii {} {}", rg, sky.top_radius_m())];
    let mut batch = Vec::new();
    let mut fog_batch = Vec::new();
    let mut t_batch = Vec::new();
    let mut first_sun: Option<Vec3> = None;
    let mut first_radiance: Option<(Vec3, Vec3)> = None;
    let mut first_fog: Option<(Vec3, Vec3)> = None;
    // 2 100 lines: about 300 radiance and 300 fog lines, so the C batches
    // (all views from the first line's viewer) take their per-call
    // SkyView / FogView path (skytables_runtime::capi::VIEW_BATCH = 256).
    for i in 0..2100 {
        let p = Vec3::new(0.0, 0.0, rg + 6000.0 * (next() + 1.0));
        let a = Vec3::new(next(), next(), next());
        let b = Vec3::new(next(), next(), next() + 0.5);
        let (p, a) = match i {
            0..=9 => (p, a),
            // Hostile: NaN, zero, below ground, infinite.
            10 => (Vec3::NAN, a),
            11 => (p, Vec3::ZERO),
            12 => (Vec3::new(0.0, 0.0, 10.0), a),
            13 => (p, Vec3::INFINITY),
            _ => (p, a),
        };
        let op = ["radiance", "srgb", "disk", "sun", "trans", "fog", "irr"][i % 7];
        let target = p + a * 20_000.0;
        let a_in = if op == "fog" { target } else { a };
        input.push_str(&format!(
            "{op} {} {} {} {} {} {} {} {} {}\n",
            p.x, p.y, p.z, a_in.x, a_in.y, a_in.z, b.x, b.y, b.z
        ));
        match op {
            "radiance" => {
                want.push(fmt3("radiance", sky.radiance_xyz(p, a, b)));
                let (p0, s0) = *first_radiance.get_or_insert((p, b));
                batch.push(fmt3("batch", sky.radiance_xyz(p0, a, s0)));
            }
            "srgb" => want.push(fmt3("srgb", sky.radiance_srgb(p, a, b))),
            "disk" => want.push(fmt3("disk", sky.sun_disk_xyz(p, a, b))),
            "sun" => {
                want.push(fmt3("sun", sky.sun_irradiance_xyz(p, b)));
                let s0 = *first_sun.get_or_insert(b);
                t_batch.push(fmt3("tbatch", sky.transmittance_to_top(p, s0)));
            }
            "trans" => want.push(fmt3("trans", sky.transmittance(p, a))),
            "fog" => {
                let (f, t) = sky.fog_xyz(p, target, b);
                want.push(fmt3("fog", f));
                want.push(fmt3("fogt", t));
                let (c0, s0) = *first_fog.get_or_insert((p, b));
                let (f, t) = sky.fog_xyz(c0, target, s0);
                fog_batch.push(fmt3("fogbatch", f));
                fog_batch.push(fmt3("fogbatcht", t));
            }
            _ => {
                let (s, d) = sky.irradiance(p, a, b);
                want.push(fmt3("irr", s));
                want.push(fmt3("irrsun", d));
            }
        }
    }
    want.extend(batch);
    let (mut frame_sky, mut frame_fog) = (Vec::new(), Vec::new());
    // The LUT batch: the Rust SkyLut's answers from the same viewer, to
    // the bit (the same code on the same inputs).
    if let Some((p0, s0)) = first_radiance {
        let views: Vec<Vec3> = input
            .lines()
            .filter(|l| l.starts_with("radiance "))
            .map(|l| {
                let v = parse(l).1;
                Vec3::new(v[3], v[4], v[5])
            })
            .collect();
        let mut buffer = vec![0f32; skytables_runtime::sky_lut_len(&sky)];
        let lut = skytables_runtime::SkyLut::new(&sky, p0, s0, &mut buffer);
        let mut out = vec![Vec3::ZERO; views.len()];
        lut.radiance_xyz_batch(&views, &mut out);
        want.extend(out.iter().map(|o| fmt3("lutbatch", *o)));
        frame_sky.extend(out.iter().map(|o| fmt3("framesky", *o)));
        // The same frame's sun colour at every sun line's position.
        let positions: Vec<Vec3> = input
            .lines()
            .filter(|l| l.starts_with("sun "))
            .map(|l| {
                let v = parse(l).1;
                Vec3::new(v[0], v[1], v[2])
            })
            .collect();
        frame_sky.extend(
            positions
                .iter()
                .map(|q| fmt3("framesun", sky.sun_irradiance_xyz(*q, s0))),
        );
    }
    want.extend(t_batch);
    want.extend(fog_batch);
    // The fog LUT batch: the Rust FogLut's answers from the same camera.
    if let Some((c0, s0)) = first_fog {
        let targets: Vec<Vec3> = input
            .lines()
            .filter(|l| l.starts_with("fog "))
            .map(|l| {
                let v = parse(l).1;
                Vec3::new(v[3], v[4], v[5])
            })
            .collect();
        let mut buffer = vec![0f32; skytables_runtime::fog_view_len(&sky)];
        let lut = skytables_runtime::FogLut::new(&sky, c0, s0, &mut buffer);
        let mut out = vec![(Vec3::ZERO, Vec3::ZERO); targets.len()];
        lut.fog_xyz_batch(&targets, &mut out);
        for (f, t) in out {
            want.push(fmt3("foglutbatch", f));
            want.push(fmt3("foglutbatcht", t));
            frame_fog.push(fmt3("framefog", f));
            frame_fog.push(fmt3("framefogt", t));
        }
    }
    // The per-frame handles: the same LUTs, in two batches each.
    want.extend(frame_sky);
    want.extend(frame_fog);
    // The inputs pass through text: feed Rust the same parsed floats. f32
    // Display round-trips, so the C side reads exactly these values.
    let mut child = Command::new(&exe)
        .arg(&tables)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "capi_check exited with {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(got.len(), want.len(), "line count");
    let mut nonzero = 0;
    for (g, w) in got.iter().zip(&want) {
        let (gt, gv) = parse(g);
        let (wt, wv) = parse(w);
        assert_eq!((gt, gv.len()), (wt, wv.len()));
        for c in 0..gv.len() {
            assert!(
                gv[c].to_bits() == wv[c].to_bits() || (gv[c] == 0.0 && wv[c] == 0.0),
                "C `{g}` vs Rust `{w}`"
            );
        }
        nonzero += gv.iter().any(|x| *x != 0.0) as usize;
    }
    // The comparison is not vacuous: most answers are non-zero.
    assert!(nonzero > want.len() / 2, "{nonzero} of {}", want.len());

    // The shipped C example builds warning-free and agrees with Rust.
    let example = dir.join("query");
    let out = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-I"])
        .arg(ws.join("runtime").join("include"))
        .arg(ws.join("runtime").join("examples").join("query.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&example)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    example_agrees_with_rust(Command::new(&example).arg(&tables), &sky, "static");
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `runtime/examples/query.c`'s build (`command`, its tables given)
/// and checks the luminance it prints against the Rust call's for the
/// same view (ground, 45° from the zenith, sun 30° from it).
fn example_agrees_with_rust(command: &mut Command, sky: &Sky<'_>, build: &str) {
    let out = command.output().unwrap();
    assert!(
        out.status.success(),
        "{build}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let luminance: f64 = text
        .lines()
        .find_map(|l| l.strip_prefix("luminance"))
        .and_then(|l| l.split_whitespace().next())
        .unwrap()
        .parse()
        .unwrap();
    let rg = sky.planet_radius_m();
    let (d, z) = (std::f64::consts::PI / 180.0, Vec3::new(0.0, 0.0, rg));
    let v = glam::DVec3::new(0.0, (45.0 * d).sin(), (45.0 * d).cos()).as_vec3();
    let s = glam::DVec3::new((30.0 * d).sin(), 0.0, (30.0 * d).cos()).as_vec3();
    let want = sky.luminance(z, v, s) as f64;
    assert!(
        (luminance - want).abs() < 1e-4 * want,
        "{build}: {luminance} vs {want}"
    );
}

/// The library as C and C++ projects find it: `scripts/install-c-library.sh
/// PREFIX` installs the header, the static and the shared library and two
/// pkg-config files; `runtime/examples/query.c` built with
/// `pkg-config --cflags --libs skytables` (shared) and `skytables-static`
/// runs and answers as the Rust call does.
#[test]
fn the_installed_library_is_found_through_pkg_config() {
    let ws = workspace();
    let dir = std::env::temp_dir().join(format!("skytables-install-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let prefix = dir.join("prefix");
    std::fs::create_dir_all(&dir).unwrap();
    let tables = dir.join("small.skytab");
    std::fs::write(&tables, common::small_bake()).unwrap();
    let out = Command::new("sh")
        .arg(ws.join("scripts").join("install-c-library.sh"))
        .arg(&prefix)
        .env("CARGO_TARGET_DIR", ws.join("target"))
        .output()
        .expect("run sh");
    assert!(
        out.status.success(),
        "the install script failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in [
        "include/skytables.h",
        "lib/libskytables.a",
        "lib/libskytables.so",
        "lib/libskytables.so.0",
        "lib/pkgconfig/skytables.pc",
        "lib/pkgconfig/skytables-static.pc",
    ] {
        assert!(prefix.join(f).exists(), "{f} not installed");
    }
    let pkg_config = |package: &str| -> Vec<String> {
        let out = Command::new("pkg-config")
            .args(["--cflags", "--libs", package])
            .env("PKG_CONFIG_PATH", prefix.join("lib").join("pkgconfig"))
            .output()
            .unwrap_or_else(|e| panic!("pkg-config is needed for this test: {e}"));
        assert!(
            out.status.success(),
            "pkg-config {package}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout)
            .unwrap()
            .split_whitespace()
            .map(str::to_string)
            .collect()
    };
    let sky = Sky::from_bytes(common::small_bake()).unwrap();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    for package in ["skytables", "skytables-static"] {
        let exe = dir.join(format!("query-{package}"));
        let out = Command::new(&cc)
            .args(["-std=c99", "-Wall", "-Wextra", "-Werror"])
            .arg(ws.join("runtime").join("examples").join("query.c"))
            .args(pkg_config(package))
            // query.c's own sin and cos.
            .arg("-lm")
            .arg("-o")
            .arg(&exe)
            .output()
            .unwrap_or_else(|e| panic!("the C compiler `{cc}` is needed for this test: {e}"));
        assert!(
            out.status.success(),
            "{package}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        // The shared build finds the library at run time through the
        // loader's path, as an installed library under a custom prefix is.
        example_agrees_with_rust(
            Command::new(&exe)
                .arg(&tables)
                .env("LD_LIBRARY_PATH", prefix.join("lib")),
            &sky,
            package,
        );
    }
    // The shared build really is dynamic: it fails without the library.
    let out = Command::new(dir.join("query-skytables"))
        .arg(&tables)
        .env_remove("LD_LIBRARY_PATH")
        .output()
        .unwrap();
    assert!(
        !out.status.success(),
        "the shared build ran without its library"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// A spectral file from C (`tests/c/spectral_check.c`): its channel count
/// and wavelengths, every per-channel call (radiance, the sun disk, the
/// sun's irradiance, transmittance, sky irradiance, fog) and the colour
/// calls on it equal the Rust calls bit for bit; the error paths (NULL
/// arguments, a colour file's wavelengths, a channel past the count) are
/// refused. Two files: 41 channels (the small bake of `earth`, its 41
/// samples: fourteen groups at open, the last holding two channels) and 3
/// channels (3 bins, read in place).
#[test]
fn spectral_files_answer_per_channel_from_c() {
    for bins in [41, 3] {
        spectral_file_from_c(bins);
    }
}

fn spectral_file_from_c(bins: usize) {
    use skytables_bake::tables::bake::{BakeSettings, Resolution, Scene, bake, encode_baked};
    let dir = std::env::temp_dir().join(format!(
        "skytables-capi-spectral-{bins}-{}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let atm = skytables_bake::Atmosphere::load("earth")
        .unwrap()
        .resampled(bins);
    let settings = BakeSettings {
        scene: Scene::default(),
        resolution: Resolution::small(),
        channels: skytables_bake::tables::fold::Channels::Spectral,
        storage: Default::default(),
    };
    let bytes = encode_baked(&bake(&atm, &settings, &mut |_| {}));
    let (spectral, colour) = (dir.join("spectral.skytab"), dir.join("colour.skytab"));
    std::fs::write(&spectral, &bytes).unwrap();
    std::fs::write(&colour, common::small_bake()).unwrap();
    let lib = static_library();
    let exe = dir.join("spectral_check");
    let ws = workspace();
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I"])
        .arg(ws.join("runtime").join("include"))
        .arg(ws.join("tests").join("c").join("spectral_check.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .unwrap_or_else(|e| panic!("the C compiler `{cc}` is needed for this test: {e}"));
    assert!(
        out.status.success(),
        "compiling the C test failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let mapped = skytables_runtime::MappedSky::open(&spectral).unwrap();
    let sky = mapped.sky();
    let n = sky.channel_count();
    assert_eq!(n, bins);
    let rg = sky.planet_radius_m();
    let mut next = common::signed(0x5eed_0fc0_1005);
    let mut input = String::new();
    let mut want = vec![format!("channels {n}")];
    for c in 0..n {
        let (centre, lo, hi) = sky.channel_wavelength_nm(c).unwrap();
        want.push(format!("wavelength {c} {centre} {lo} {hi}"));
    }
    let line = |tag: &str, v: &[f32]| {
        let values: Vec<String> = v.iter().map(|x| x.to_string()).collect();
        format!("{tag} {}", values.join(" "))
    };
    let (mut a, mut b) = (vec![0f32; n], vec![0f32; n]);
    for i in 0..120 {
        let p = Vec3::new(0.0, 0.0, rg + 6000.0 * (next() + 1.0));
        let d = Vec3::new(next(), next(), next());
        let s = Vec3::new(next(), next(), next() + 0.5);
        let op = ["radiance", "disk", "sun", "trans", "irr", "fog"][i % 6];
        let (d, s) = if op == "disk" { (s, s) } else { (d, s) };
        let d_in = if op == "fog" { p + d * 20_000.0 } else { d };
        input.push_str(&format!(
            "{op} {} {} {} {} {} {} {} {} {}\n",
            p.x, p.y, p.z, d_in.x, d_in.y, d_in.z, s.x, s.y, s.z
        ));
        match op {
            "radiance" => {
                sky.radiance_channels(p, d, s, &mut a);
                want.push(line(op, &a));
                want.push(fmt3("xyz", sky.radiance_xyz(p, d, s)));
            }
            "disk" => {
                sky.sun_disk_channels(p, d, s, &mut a);
                want.push(line(op, &a));
            }
            "sun" => {
                sky.sun_irradiance_channels(p, s, &mut a);
                want.push(line(op, &a));
            }
            "trans" => {
                sky.transmittance_channels(p, d, &mut a);
                want.push(line(op, &a));
            }
            "irr" => {
                sky.sky_irradiance_channels(p, d, s, &mut a);
                want.push(line(op, &a));
            }
            _ => {
                sky.fog_channels(p, d_in, s, &mut a, &mut b);
                want.push(line("fog", &a));
                want.push(line("fogt", &b));
                want.push(fmt3("fogxyz", sky.fog_xyz(p, d_in, s).0));
            }
        }
    }
    let mut child = Command::new(&exe)
        .arg(&spectral)
        .arg(&colour)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "spectral_check exited with {:?}: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    let got: Vec<String> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(got.len(), want.len(), "line count");
    let mut nonzero = 0;
    for (g, w) in got.iter().zip(&want) {
        let (gt, gv) = parse(g);
        let (wt, wv) = parse(w);
        assert_eq!((&gt, gv.len()), (&wt, wv.len()), "C `{g}` vs Rust `{w}`");
        for c in 0..gv.len() {
            assert!(
                gv[c].to_bits() == wv[c].to_bits() || (gv[c] == 0.0 && wv[c] == 0.0),
                "C `{g}` vs Rust `{w}`"
            );
        }
        nonzero += gv.iter().any(|x| *x != 0.0) as usize;
    }
    assert!(nonzero > want.len() / 2, "{nonzero} of {}", want.len());
    std::fs::remove_dir_all(&dir).ok();
}
