//! The main job end to end: `sky-bake --out DIR` writes the file and the
//! EXRs, `inspect` reads them back, the bytes do not depend on the thread
//! count, an independent EXR reader opens the atlases, and the tables stay
//! close to the reference.

use serde_json::Value;
use skytables_bake::writers::skytab;
use std::path::{Path, PathBuf};
use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sky-bake"))
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skytables-bake-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bake_small(dir: &Path, threads: usize, extra: &[&str]) -> Vec<u8> {
    let out = bin()
        .args([
            "--threads",
            &threads.to_string(),
            "--out",
            dir.to_str().unwrap(),
            "--resolution",
            "small",
            "--json",
        ])
        .args(extra)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let summary: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(summary["bytes"].as_u64().unwrap() > 1000);
    assert!(summary["orders_used"].as_u64().unwrap() >= 2);
    let name = if extra.iter().any(|a| a.ends_with("example.toml")) {
        "example"
    } else {
        "earth"
    };
    std::fs::read(dir.join(format!("{name}.skytab"))).unwrap()
}

#[test]
fn main_job_writes_a_file_that_inspect_reads_back() {
    let dir = tmpdir("main");
    let bytes = bake_small(&dir, 2, &[]);
    let parsed = skytab::parse(&bytes).expect("valid structure");
    let kinds: Vec<u32> = parsed.entries.iter().map(|e| e.kind).collect();
    use skytables_formats::layout::SectionKind as K;
    for k in [
        K::Metadata,
        K::ShadowTable,
        K::Transmittance,
        K::SkySingle,
        K::SkyMultiple,
        K::IrradianceDirect,
        K::IrradianceDiffuse,
        K::Voxels,
        K::VoxelDirections,
        K::Sun,
        K::Phases,
    ] {
        assert!(kinds.contains(&(k as u32)), "missing {k:?}");
    }
    assert_eq!(
        kinds.iter().filter(|&&k| k == K::SkySingle as u32).count(),
        2,
        "air and aerosol"
    );
    for e in &parsed.entries {
        assert_eq!(e.offset % 64, 0);
        let data = &bytes[e.offset as usize..(e.offset + e.length) as usize];
        assert_eq!(skytables_formats::layout::fnv1a64(data), e.checksum);
    }
    // The header's hash is the metadata's.
    let meta = &parsed.entries[0];
    let json = &bytes[meta.offset as usize..(meta.offset + meta.length) as usize];
    assert_eq!(
        parsed.header.description_hash,
        skytables_formats::layout::fnv1a64(json)
    );
    let desc: Value = serde_json::from_slice(json).unwrap();
    assert_eq!(desc["atmosphere"]["name"], "earth");

    let out = bin()
        .args([
            "inspect",
            dir.join("earth.skytab").to_str().unwrap(),
            "--json",
            "--verify",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    use skytables_formats::layout::{FORMAT_MAJOR, FORMAT_MINOR};
    assert_eq!(
        v["format_version"],
        format!("{FORMAT_MAJOR}.{FORMAT_MINOR}")
    );
    assert_eq!(
        v["sections"].as_array().unwrap().len(),
        parsed.entries.len()
    );
    assert!(
        v["sections"]
            .as_array()
            .unwrap()
            .iter()
            .all(|s| s["checksum_ok"] == true)
    );
    // The atmosphere is described as data, in the atmosphere file's own
    // words: phase and density are `{"kind": …, fields}`, not debug text.
    let species = &v["description"]["atmosphere"]["species"];
    assert_eq!(species[0]["phase"], serde_json::json!({"kind": "rayleigh"}));
    assert_eq!(
        species[0]["density"],
        serde_json::json!({"kind": "exponential", "scale_height_m": 8000.0})
    );
    assert_eq!(species[1]["phase"]["kind"], "cornette-shanks");
    assert_eq!(species[2]["density"]["kind"], "tent");
    let text = bin()
        .args(["inspect", dir.join("earth.skytab").to_str().unwrap()])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(text.contains("summed shadow table"));
    // Each axis in its own quantity and units: no radii on cosine axes.
    assert!(
        text.contains("sun zenith cosine -0.3090 to 1 (sun elevation -18.0° to 90°")
            && text.contains("altitude 0.000 km to 100.000 km")
            && text.contains("view zenith cosine −1 to 1")
            && !text
                .lines()
                .filter(|l| l.trim_start().starts_with("axes:"))
                .any(|l| l.contains("6360000")),
        "{text}"
    );
    // One EXR per table.
    let exrs = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .path()
                .extension()
                .is_some_and(|x| x == "exr")
        })
        .count();
    assert_eq!(
        exrs,
        parsed.entries.len() - 1,
        "every table but the metadata"
    );
}

#[test]
fn same_inputs_give_identical_bytes_whatever_the_thread_count() {
    let (a, b) = (tmpdir("t1"), tmpdir("t2"));
    let one = bake_small(&a, 1, &["--no-exr"]);
    let two = bake_small(&b, 2, &["--no-exr"]);
    assert!(
        one == two,
        "bytes differ between --threads 1 and --threads 2"
    );
}

#[test]
fn exr_atlases_open_in_an_independent_reader() {
    let python_has_openexr = Command::new("python3")
        .args(["-c", "import OpenEXR"])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !python_has_openexr {
        // Under CI (CI=true, which .ci/run sets) the check must run.
        let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
        assert!(
            !ci,
            "CI is set and python3 with the OpenEXR package is not installed: the \
             independent EXR check cannot run (.ci/run installs it)"
        );
        eprintln!(
            "SKIPPED: python3 with the OpenEXR package is not installed (.ci/run installs it; \
             under CI=true this fails)"
        );
        return;
    }
    let dir = tmpdir("exr");
    let bytes = bake_small(&dir, 2, &[]);
    let parsed = skytab::parse(&bytes).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/scripts/read_exr.py");
    // The transmittance table: 2-D (r, μ), XYZ; pixel (x = μ index, y = r index).
    let e = parsed.entries.iter().find(|e| e.kind == 3).unwrap();
    let values = skytab::section_f32(&bytes, e);
    let (nr, nmu) = (e.axes[0].count as usize, e.axes[1].count as usize);
    let (ix, iy) = (nmu / 3, nr / 2);
    // The independent reader's view of one EXR: size, channels, the pixel
    // at (x, y) and the `skytables:` attributes.
    let read = |file: &str, x: usize, y: usize| -> Value {
        let out = Command::new("python3")
            .args([
                script,
                dir.join(file).to_str().unwrap(),
                &x.to_string(),
                &y.to_string(),
            ])
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let v = read("earth.transmittance.exr", ix, iy);
    assert_eq!(v["width"], nmu);
    assert_eq!(v["height"], nr);
    assert_eq!(v["channels"], serde_json::json!(["X", "Y", "Z"]));
    let at = (iy * nmu + ix) * 3;
    for (c, name) in ["X", "Y", "Z"].iter().enumerate() {
        let got = v["pixel"][name].as_f64().unwrap();
        assert!(
            (got - values[at + c] as f64).abs() < 1e-6,
            "{name}: {got} vs {}",
            values[at + c]
        );
    }
    // A 4-D sky table opens too (tiled atlas), and its header says what
    // each axis is and where its nodes lie: a reader that knows only the
    // attributes finds node (i0, i1, i2, i3) at x = Σ i·stride over the x
    // axes, y likewise, and reads the file's value there.
    let e = parsed.entries.iter().find(|e| e.kind == 5).unwrap();
    let values = skytab::section_f32(&bytes, e);
    let counts: Vec<usize> = (0..e.axis_count as usize)
        .map(|a| e.axes[a].count as usize)
        .collect();
    let header = read("earth.sky_multiple.exr", 0, 0)["attributes"].clone();
    assert_eq!(header["skytables:section"], "sky_multiple");
    assert_eq!(header["skytables:kind"], 5);
    // The file stores the natural log; the image the values themselves.
    assert_eq!(header["skytables:file_encoding"], "ln");
    assert_eq!(header["skytables:axes"], 4);
    let node = [counts[0] / 2, counts[1] / 3, counts[2] - 2, 1];
    let (mut x, mut y) = (0usize, 0usize);
    for (a, &i) in node.iter().enumerate() {
        let key = |f: &str| format!("skytables:axis{a}:{f}");
        assert_eq!(header[key("count")], counts[a], "{header}");
        assert_eq!(header[key("lo")].as_f64(), Some(e.axes[a].lo), "{header}");
        assert_eq!(header[key("hi")].as_f64(), Some(e.axes[a].hi), "{header}");
        let mapping = e.axes[a].mapping.name();
        assert_eq!(header[key("mapping")], mapping);
        let pixel = header[key("pixel")].as_str().unwrap().to_string();
        let (along, stride) = pixel.split_once(" stride ").unwrap();
        let stride: usize = stride.parse().unwrap();
        match along {
            "x" => x += i * stride,
            _ => y += i * stride,
        }
    }
    let v = read("earth.sky_multiple.exr", x, y);
    let flat = ((node[0] * counts[1] + node[1]) * counts[2] + node[2]) * counts[3] + node[3];
    for (c, name) in ["X", "Y", "Z"].iter().enumerate() {
        let got = v["pixel"][name].as_f64().unwrap();
        let want = (values[flat * 3 + c] as f64).exp();
        assert!(
            (got - want).abs() <= 1e-6 * want.abs().max(1e-30),
            "{name}: {got} vs {want}"
        );
    }
}

#[test]
fn newer_major_version_and_damage_are_refused() {
    let dir = tmpdir("refuse");
    let mut bytes = bake_small(&dir, 2, &["--no-exr"]);
    let truncated = &bytes[..bytes.len() - 1];
    let e = skytab::parse(truncated)
        .err()
        .expect("truncated file refused");
    assert!(
        e.to_string().contains("file_size") || e.to_string().contains("bytes"),
        "{e}"
    );
    bytes[12] = 2; // major version 2
    bytes[14] = 0;
    let e = skytab::parse(&bytes).err().expect("newer major refused");
    assert_eq!(
        e.to_string(),
        "format 2.0 is newer than this reader (1.x): rebake or update"
    );
}

#[test]
fn atomic_write_replaces_or_leaves_the_target_alone() {
    let dir = tmpdir("atomic");
    let target = dir.join("t.skytab");
    std::fs::write(&target, b"old").unwrap();
    skytab::write_atomic(&target, b"new contents").unwrap();
    assert_eq!(std::fs::read(&target).unwrap(), b"new contents");
    let missing = dir.join("no-such-dir").join("t.skytab");
    assert!(skytab::write_atomic(&missing, b"x").is_err());
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(leftovers.len(), 1, "{leftovers:?}");
}

/// A regression guard on the whole pipeline: the small bake, read back the
/// runtime's way, against the Monte Carlo reference on every 13th probe of
/// the fixed set with the sun above the horizon. The bound (median 4 %) is
/// the small bake's measured median (1.7 %) plus twice the reference's
/// 1-σ noise on the median at this sample count; the bug where multiple
/// scattering came out 3× too high gave 23 %.
#[test]
fn small_bake_stays_close_to_the_reference() {
    let dir = tmpdir("acc");
    let bytes = bake_small(&dir, 2, &["--no-exr"]);
    let atm = skytables_bake::Atmosphere::load("earth").unwrap();
    let tables = skytables_bake::tables::eval::TableSky::from_bytes(&bytes).unwrap();
    let probes: Vec<_> = skytables_bake::tools::accuracy::probe_set()
        .into_iter()
        .filter(|g| g.sun_zenith_deg <= 85.0)
        .step_by(13)
        .collect();
    let settings = skytables_bake::solvers::mc::McSettings {
        paths_per_wavelength: 512,
        seed: 9,
        ..Default::default()
    };
    let report = skytables_bake::tools::accuracy::evaluate(
        &atm,
        &tables,
        &probes,
        settings,
        false,
        &mut |_| {},
    );
    let day = report.day[0];
    eprintln!(
        "small bake, {} day probes: luminance median {:.2}% p99 {:.2}%, reference median σ {:.2}%",
        day.count,
        100.0 * day.median,
        100.0 * day.p99,
        100.0 * report.reference_median_rel_std_error
    );
    assert!(day.count >= 20);
    assert!(day.median < 0.04, "median {}", day.median);
}

#[test]
fn spectral_and_srgb_bakes_carry_their_channels() {
    let dir = tmpdir("spectral");
    let ex = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/example.toml");
    let bytes = bake_small(&dir, 2, &["--no-exr", "--atmosphere", ex, "--spectral"]);
    let parsed = skytab::parse(&bytes).unwrap();
    let sky = parsed.entries.iter().find(|e| e.kind == 4).unwrap();
    assert_eq!(sky.channel_count, 3, "the example's three wavelengths");
    assert_eq!(
        sky.channels_layout,
        skytables_formats::layout::ChannelLayout::Spectral as u16
    );
    let dir = tmpdir("srgb");
    let bytes = bake_small(&dir, 2, &["--no-exr", "--channels", "srgb"]);
    let parsed = skytab::parse(&bytes).unwrap();
    let sky = parsed.entries.iter().find(|e| e.kind == 4).unwrap();
    assert_eq!(
        sky.channels_layout,
        skytables_formats::layout::ChannelLayout::LinearSrgb as u16
    );
    assert_eq!(
        sky.encoding,
        skytables_formats::layout::ValueEncoding::Linear as u32,
        "sRGB can be negative: linear"
    );
}

/// `query` and `query-fog` give the same colour from an XYZ and an sRGB
/// bake of the same atmosphere: the XYZ line is XYZ and the sRGB line is
/// sRGB whatever the file holds (an sRGB bake's fog used to print its
/// sRGB on the XYZ line and convert it again: R = −1.9 here, X off by
/// 33 %). The two files differ in their encoding (XYZ is stored as
/// logarithms, sRGB linearly, since it can be negative), so between nodes
/// they interpolate differently: measured at these small tables 0.6 % for
/// the sky and 3.1 % (4.1 % in sRGB's R) for the fog, whose distance axis
/// has 8 nodes; bound 6 %, five times under the bug's smallest error. A
/// spectral bake (its 41 channels folded to colour in the runtime) agrees
/// as closely, and prints each channel with its wavelength; so does a
/// three-wavelength one.
#[test]
fn query_and_query_fog_agree_across_channel_kinds() {
    let dir = tmpdir("channels-colour");
    let xyz_dir = dir.join("xyz");
    let srgb_dir = dir.join("srgb");
    bake_small(&xyz_dir, 2, &["--no-exr"]);
    bake_small(&srgb_dir, 2, &["--no-exr", "--channels", "srgb"]);
    let run = |tables: &Path, what: &str, geometry: &[&str]| -> Value {
        let out = bin()
            .args([what, "--tables", tables.to_str().unwrap(), "--json"])
            .args(geometry)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let triple = |v: &Value, key: &str| -> [f64; 3] {
        let a = v[key].as_array().unwrap_or_else(|| panic!("{key} in {v}"));
        [0, 1, 2].map(|i| a[i].as_f64().unwrap())
    };
    let cases: [(&str, Vec<&str>); 2] = [
        (
            "query",
            vec![
                "--altitude-m",
                "1000",
                "--sun-zenith-deg",
                "60",
                "--view-zenith-deg",
                "75",
                "--azimuth-deg",
                "40",
            ],
        ),
        (
            "query-fog",
            vec![
                "--camera-altitude-m",
                "1000",
                "--sun-zenith-deg",
                "60",
                "--distance-m",
                "20000",
                "--azimuth-deg",
                "40",
            ],
        ),
    ];
    let mut worst = 0.0f64;
    let spectral_dir = dir.join("spectral");
    bake_small(&spectral_dir, 2, &["--no-exr", "--channels", "spectral"]);
    let example_dir = dir.join("example");
    let ex = concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/example.toml");
    bake_small(
        &example_dir,
        2,
        &["--no-exr", "--atmosphere", ex, "--spectral"],
    );
    let others = [&srgb_dir, &spectral_dir];
    for ((what, geometry), b) in cases.iter().flat_map(|c| others.map(|o| (c, o))) {
        let a = run(&xyz_dir.join("earth.skytab"), what, geometry);
        let b = run(&b.join("earth.skytab"), what, geometry);
        // A spectral file also answers per channel, with its wavelengths,
        // as `probe` and `probe-fog` print them.
        if let Some(wavelengths) = b["wavelengths_nm"].as_array() {
            assert_eq!(wavelengths.len(), 41);
            let per_channel: &[&str] = match *what {
                "query" => &["radiance"],
                _ => &["inscatter", "transmittance"],
            };
            for key in per_channel {
                let v = b[*key].as_array().unwrap_or_else(|| panic!("{key} in {b}"));
                assert_eq!(v.len(), 41, "{what} {key}");
                assert!(
                    v.iter().all(|x| x.as_f64().unwrap() > 0.0),
                    "{what} {key}: {b}"
                );
            }
            let example = run(&example_dir.join("example.skytab"), what, geometry);
            let three = example["wavelengths_nm"].as_array().unwrap();
            assert_eq!(three.len(), 3, "the example's three wavelengths: {example}");
        }
        for key in ["xyz", "srgb_linear"] {
            let (x, y) = (triple(&a, key), triple(&b, key));
            for c in 0..3 {
                assert!(
                    x[c] > 0.0 && y[c] > 0.0,
                    "{what} {key}: {x:?} against {y:?}"
                );
                worst = worst.max((y[c] / x[c] - 1.0).abs());
            }
        }
        let (la, lb) = (
            a["luminance_cd_m2"].as_f64().unwrap(),
            b["luminance_cd_m2"].as_f64().unwrap(),
        );
        worst = worst.max((lb / la - 1.0).abs());
    }
    eprintln!(
        "XYZ against sRGB and spectral bakes: worst {:.3} %",
        100.0 * worst
    );
    assert!(
        worst < 0.06,
        "the channel kinds disagree by {:.2} %",
        100.0 * worst
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `sky-bake render --tables TABLES --out PNG ARGS` in `dir` and
/// asserts it succeeded.
fn render_png(dir: &Path, tables: &Path, png: &Path, args: &[&str]) {
    let out = bin()
        .current_dir(dir)
        .args(["render", "--tables", tables.to_str().unwrap()])
        .args(["--out", png.to_str().unwrap()])
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The README's picture command (`sky-bake render --tables … --out
/// sky.png`, its default 1024 × 512 panorama, where the sun disk lands
/// on pixels) and other sizes and views give lit pictures: automatic
/// exposure maps the median lit pixel to 0.4 before the filmic curve
/// (about 115 of 255), so a picture metered on the sun disk (median 0)
/// fails here.
#[test]
fn the_readme_render_and_other_sizes_are_lit() {
    let dir = tmpdir("render-lit");
    bake_small(&dir, 2, &["--no-exr"]);
    let tables = dir.join("earth.skytab");
    for (i, extra) in [
        vec![],
        vec!["--size", "256x128"],
        vec!["--size", "64x64", "--view", "fisheye"],
        vec![
            "--view",
            "camera",
            "--size",
            "96x64",
            "--pitch-deg",
            "20",
            "--yaw-deg",
            "180",
        ],
    ]
    .into_iter()
    .enumerate()
    {
        let png = dir.join(format!("sky{i}.png"));
        render_png(&dir, &tables, &png, &extra);
        let img = image::open(&png).unwrap().to_rgb8();
        // The fisheye's disc fills π/4 of a square frame and π/8 of the
        // README's 2:1 one; outside it the pixels are exactly black.
        let mut lit: Vec<u32> = img
            .pixels()
            .map(|p| p.0.iter().map(|&c| c as u32).sum::<u32>() / 3)
            .filter(|&g| g > 0)
            .collect();
        let share = lit.len() as f64 / (img.width() * img.height()) as f64;
        assert!(
            share > 0.35,
            "{extra:?}: only {:.1} % of the pixels lit",
            100.0 * share
        );
        lit.sort_unstable();
        let median = lit[lit.len() / 2];
        assert!(
            median > 64,
            "{extra:?}: median lit pixel {median} of 255: the picture is dark"
        );
    }
    // A render whose EXR cannot be written fails with exit 3 naming it and
    // leaves no PNG behind (nor any staged file).
    let png = dir.join("failed.png");
    let exr = dir.join("no-such-folder").join("sky.exr");
    let out = bin()
        .current_dir(&dir)
        .args([
            "render",
            "--tables",
            tables.to_str().unwrap(),
            "--size",
            "32x16",
        ])
        .args([
            "--out",
            png.to_str().unwrap(),
            "--exr",
            exr.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("cannot write") && err.contains("sky.exr"),
        "{err}"
    );
    assert!(!png.exists(), "the PNG of a failed render was left behind");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("partial"))
        .collect();
    assert!(left.is_empty(), "staged files left: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

/// `sky-bake render` writes PNGs of the asked size for every projection
/// (and the terrain), an EXR beside on request, and refuses bad sizes
/// naming the flag.
#[test]
fn render_writes_pictures_and_refuses_bad_sizes() {
    let dir = tmpdir("render");
    bake_small(&dir, 2, &["--no-exr"]);
    let tables = dir.join("earth.skytab");
    let png_size = |p: &Path| {
        let b = std::fs::read(p).unwrap();
        assert_eq!(&b[1..4], b"PNG");
        let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
        (w, h)
    };
    for (view, extra) in [
        ("fisheye", vec![]),
        ("panorama", vec!["--exr", "sky.exr"]),
        (
            "camera",
            vec!["--terrain", "--altitude-m", "1000", "--pitch-deg", "-5"],
        ),
    ] {
        let png = dir.join(format!("{view}.png"));
        let args = [&["--view", view, "--size", "48x24"][..], &extra[..]].concat();
        render_png(&dir, &tables, &png, &args);
        assert_eq!(png_size(&png), (48, 24));
        // Not a blank picture.
        let img = std::fs::read(&png).unwrap();
        assert!(img.len() > 200);
    }
    assert!(dir.join("sky.exr").exists());
    let out = bin()
        .args([
            "render",
            "--tables",
            tables.to_str().unwrap(),
            "--size",
            "48by24",
            "--out",
            "x.png",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--size"));
    std::fs::remove_dir_all(&dir).ok();
}
