//! The `sky-bake` binary, run for real in temporary folders.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_sky-bake"))
}

fn example() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/examples/example.toml").to_string()
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skytables-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("binary runs")
}

fn json(out: &Output) -> Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is one JSON object")
}

#[test]
fn probe_json_has_the_documented_fields() {
    let ex = example();
    let v = json(&run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--json",
    ]));
    for key in [
        "wavelengths_nm",
        "radiance",
        "std_error",
        "orders",
        "xyz",
        "srgb_linear",
        "luminance_cd_m2",
        "units",
    ] {
        assert!(v.get(key).is_some(), "missing {key}: {v}");
    }
    assert_eq!(v["wavelengths_nm"].as_array().unwrap().len(), 3);
    assert!(v["radiance"][0].as_f64().unwrap() > 0.0);
    assert_eq!(v["units"]["per_unit_solar_irradiance"], Value::Bool(true));

    let v = json(&run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--json",
        "--samples",
        "4096",
        "--seed",
        "5",
    ]));
    let orders = v["orders"].as_object().unwrap();
    assert_eq!(
        orders.keys().cloned().collect::<Vec<_>>(),
        ["1", "2", "3", "4+"]
    );
    let total: f64 = orders.values().map(|o| o[0].as_f64().unwrap()).sum();
    assert!((total - v["radiance"][0].as_f64().unwrap()).abs() < 1e-12 * total);
    assert!(v["std_error"][0].as_f64().unwrap() > 0.0);
}

#[test]
fn probe_below_the_horizon_sun_works() {
    let ex = example();
    let v = json(&run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--json",
        "--sun-zenith-deg",
        "95",
        "--view-zenith-deg",
        "80",
        "--azimuth-deg",
        "0",
    ]));
    let r = v["radiance"][2].as_f64().unwrap();
    assert!(r > 0.0 && r < 1e-3, "twilight radiance {r}");
}

#[test]
fn probe_fog_json_has_inscatter_and_transmittance() {
    let ex = example();
    let v = json(&run(&[
        "probe-fog",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--json",
        "--camera-altitude-m",
        "1000",
        "--distance-m",
        "20000",
    ]));
    let t = v["transmittance"].as_array().unwrap();
    let i = v["inscatter"].as_array().unwrap();
    assert_eq!(t.len(), 3);
    assert!(t.iter().all(|x| (0.0..1.0).contains(&x.as_f64().unwrap())));
    assert!(i.iter().all(|x| x.as_f64().unwrap() > 0.0));
    // Blue is scattered more: less blue transmittance than red.
    assert!(t[0].as_f64().unwrap() < t[2].as_f64().unwrap());
}

#[test]
fn batch_writes_one_line_per_row_in_order_equal_to_single_calls() {
    let ex = example();
    let dir = tmpdir("batch");
    let csv = dir.join("probes.csv");
    std::fs::write(
        &csv,
        "altitude_m,sun_zenith_deg,view_zenith_deg,azimuth_deg\n0,30,45,90\n1000,60,89.5,0\n10000,95,80,180\n",
    )
    .unwrap();
    let out = run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--batch",
        csv.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lines: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[1]["geometry"]["altitude_m"], 1000.0);
    let single = json(&run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--json",
        "--altitude-m",
        "1000",
        "--sun-zenith-deg",
        "60",
        "--view-zenith-deg",
        "89.5",
        "--azimuth-deg",
        "0",
    ]));
    assert_eq!(lines[1]["radiance"], single["radiance"]);

    let fog = dir.join("fog.csv");
    std::fs::write(&fog, "camera_altitude_m,distance_m,azimuth_deg,sun_zenith_deg,target_altitude_m\n1000,5000,0,30,0\n4000,100000,90,60,500\n").unwrap();
    let out = run(&[
        "probe-fog",
        "--atmosphere",
        &ex,
        "--method",
        "single",
        "--batch",
        fog.to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert_eq!(String::from_utf8(out.stdout).unwrap().lines().count(), 2);
}

#[test]
fn bad_batch_column_is_named() {
    let ex = example();
    let dir = tmpdir("badbatch");
    let csv = dir.join("p.csv");
    std::fs::write(&csv, "altitude,sun_zenith_deg\n0,30\n").unwrap();
    let out = run(&[
        "probe",
        "--atmosphere",
        &ex,
        "--batch",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown column `altitude`"));
}

#[test]
fn bad_atmosphere_exits_nonzero_naming_the_field_and_writes_nothing() {
    let dir = tmpdir("badatm");
    let text = std::fs::read_to_string(example())
        .unwrap()
        .replace("scale_height_m = 8000.0", "scale_height_m = -1.0");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, text).unwrap();
    let out = bin()
        .current_dir(&dir)
        .args(["probe", "--atmosphere", bad.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(out.stdout.is_empty(), "nothing on stdout");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("species[0].density.scale_height_m") && err.contains("positive"),
        "{err}"
    );
    let files: Vec<_> = std::fs::read_dir(&dir).unwrap().collect();
    assert_eq!(files.len(), 1, "only the input file is there");
}

#[test]
fn help_lists_every_flag() {
    let out = run(&["probe", "--help"]);
    let h = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--atmosphere",
        "--altitude-m",
        "--sun-zenith-deg",
        "--view-zenith-deg",
        "--azimuth-deg",
        "--method",
        "--samples",
        "--seed",
        "--json",
        "--batch",
        "--threads",
    ] {
        assert!(h.contains(flag), "probe --help lacks {flag}");
    }
    let out = run(&["probe-fog", "--help"]);
    let h = String::from_utf8_lossy(&out.stdout);
    for flag in [
        "--camera-altitude-m",
        "--distance-m",
        "--target-altitude-m",
        "--batch",
    ] {
        assert!(h.contains(flag), "probe-fog --help lacks {flag}");
    }
    let out = run(&["--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("Exit codes"));
}

/// A bake whose orders cannot reach the tolerance within the order limit
/// refuses: exit 1, a message naming the atmosphere, the estimate and the
/// orders' shares, and no file. The same bake with the limit asked for
/// (`--max-order`) writes its file and says it truncated.
#[test]
fn a_bake_that_does_not_converge_exits_1_and_writes_nothing() {
    let dir = tmpdir("noconverge");
    let bake = |extra: &[&str]| {
        bin()
            .current_dir(&dir)
            .args(["--resolution", "small", "--no-exr", "--tolerance", "1e-300"])
            .args(extra)
            .args(["--out", "tables"])
            .output()
            .unwrap()
    };
    let out = bake(&[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("atmosphere earth")
            && err.contains("did not converge within 40 orders")
            && err.contains("shares by luminance: 1: ")
            && err.contains("no file written"),
        "{err}"
    );
    let written: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .flat_map(|e| std::fs::read_dir(e.unwrap().path()).into_iter().flatten())
        .collect();
    assert!(written.is_empty(), "no file in tables/: {written:?}");
    let out = bake(&["--max-order", "3"]);
    let text =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{text}");
    assert!(text.contains("orders truncated at 3 as asked"), "{text}");
    assert!(dir.join("tables/earth.skytab").is_file());
}

/// A file that cannot be read is an I/O failure, exit 3 as the README's
/// table says (it used to exit 1, the code for invalid contents), and the
/// message names the file; invalid contents stay exit 1.
#[test]
fn unreadable_files_exit_3_naming_them() {
    let dir = tmpdir("unreadable");
    let absent = dir.join("absent.skytab");
    let absent_csv = dir.join("absent.csv");
    let (t, c) = (absent.to_str().unwrap(), absent_csv.to_str().unwrap());
    for args in [
        vec!["query", "--tables", t],
        vec!["query-fog", "--tables", t],
        vec!["inspect", t],
        vec!["render", "--tables", t, "--out", "x.png"],
        vec!["probe", "--batch", c],
        vec!["accuracy", "--tables", t],
    ] {
        let out = run(&args);
        assert_eq!(
            out.status.code(),
            Some(3),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("cannot read") && err.contains("absent."),
            "{args:?}: {err}"
        );
    }
    // Contents that are not a table file: invalid input, exit 1.
    let junk = dir.join("junk.skytab");
    std::fs::write(&junk, b"not a table").unwrap();
    let out = run(&["query", "--tables", junk.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    std::fs::remove_dir_all(&dir).ok();
}

/// Every numeric flag's range (`skytables_bake::cli::flags::FLAG_RANGES`, the
/// README's table): a value just past either end is refused with exit 1,
/// a message naming the flag, the value and the range, and nothing
/// written; the examples among them (`--altitude-m 1e30`,
/// `--max-order 0`, `--spectral-bins 100000`, `--fog-distance-m 1e30`).
#[test]
fn flags_outside_their_ranges_are_refused_naming_flag_value_and_range() {
    use skytables_bake::cli::flags::FLAG_RANGES;
    let dir = tmpdir("ranges");
    let out_dir = dir.join("out");
    let out = out_dir.to_str().unwrap().to_string();
    let png = dir.join("x.png").to_str().unwrap().to_string();
    let tables = dir.join("absent.skytab").to_str().unwrap().to_string();
    // The command line that carries `flag` with `value`.
    let command = |flag: &str, value: &str| -> Vec<String> {
        let f = format!("--{flag}");
        let v = value.to_string();
        let s = |x: &[&str]| x.iter().map(|a| a.to_string()).collect::<Vec<_>>();
        match flag {
            "altitude-m" | "sun-zenith-deg" | "view-zenith-deg" | "azimuth-deg" | "samples" => {
                s(&["probe", "--method", "single", &f, &v])
            }
            "camera-altitude-m" | "target-altitude-m" | "distance-m" => {
                s(&["probe-fog", "--method", "single", &f, &v])
            }
            "stride" | "refine-to" | "refine-max-samples" => {
                s(&["accuracy", "--tables", &tables, &f, &v])
            }
            "limit" => s(&["evaluate", "--out", &out, &f, &v]),
            "sun-elevation-deg" | "sun-azimuth-deg" | "fov-deg" | "yaw-deg" | "pitch-deg"
            | "exposure" => s(&["render", "--tables", &tables, "--out", &png, &f, &v]),
            "width" | "height" => {
                let size = if flag == "width" {
                    format!("{v}x16")
                } else {
                    format!("16x{v}")
                };
                s(&[
                    "render", "--tables", &tables, "--out", &png, "--size", &size,
                ])
            }
            _ => s(&["--resolution", "small", "--no-exr", "--out", &out, &f, &v]),
        }
    };
    let mut cases: Vec<(String, String)> = Vec::new();
    for r in FLAG_RANGES {
        let below = if r.lo_open { r.lo } else { r.lo - 1.0 };
        let above = if r.hi_open { r.hi } else { r.hi * 2.0 + 1.0 };
        for v in [below, above] {
            let counts = [
                "max-order",
                "directions",
                "lines-per-direction",
                "late-lines-per-direction",
                "spectral-bins",
                "threads",
                "samples",
                "stride",
                "refine-max-samples",
                "limit",
                "width",
                "height",
            ];
            // Unsigned counts cannot be written below 0: clap refuses them (exit 2).
            if counts.contains(&r.flag) && v < 0.0 {
                continue;
            }
            cases.push((r.flag.to_string(), format!("{v}")));
        }
    }
    for extra in [
        ("altitude-m", "1e30"),
        ("view-zenith-deg", "1e30"),
        ("max-order", "0"),
        ("spectral-bins", "100000"),
        ("fog-distance-m", "1e30"),
    ] {
        cases.push((extra.0.to_string(), extra.1.to_string()));
    }
    for (flag, value) in cases {
        let args = command(&flag, &value);
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {err}");
        let range = skytables_bake::cli::flags::range_of(&flag)
            .unwrap()
            .interval();
        let named = match flag.as_str() {
            "width" | "height" => format!("--size's {flag}"),
            f => format!("--{f}"),
        };
        assert!(
            err.contains(&named) && err.contains(&range) && err.contains("got "),
            "{args:?}: {err}"
        );
        assert!(
            !out_dir.exists() && !dir.join("x.png").exists(),
            "{args:?} wrote an output"
        );
    }
    // Within the atmosphere: more bins than its 41 samples.
    let o = run(&[
        "--resolution",
        "small",
        "--no-exr",
        "--out",
        &out,
        "--spectral-bins",
        "42",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("41 wavelength samples") && err.contains("got 42"),
        "{err}"
    );
    // A batch row outside a range names the file, the line and the column.
    let csv = dir.join("rows.csv");
    std::fs::write(&csv, "altitude_m,view_zenith_deg\n0,45\n0,400\n").unwrap();
    let o = run(&[
        "probe",
        "--method",
        "single",
        "--batch",
        csv.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("line 3") && err.contains("view_zenith_deg") && err.contains("[0, 180]"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "no row answered before the refusal");
    std::fs::remove_dir_all(&dir).ok();
}

/// `evaluate` outside the repository (as an installed `sky-bake` runs)
/// takes its built-in reference: from an empty folder it gets past the
/// reference to the output folder (here one that cannot be made, so the
/// test stops there, exit 3 naming it) instead of failing to read
/// `docs/data/…`.
#[test]
fn evaluate_runs_outside_the_repository() {
    let dir = tmpdir("evaluate-anywhere");
    let blocker = dir.join("file");
    std::fs::write(&blocker, b"").unwrap();
    let out_dir = blocker.join("out");
    let o = bin()
        .current_dir(&dir)
        .args([
            "evaluate",
            "--limit",
            "1",
            "--out",
            out_dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "{err}");
    assert!(
        err.contains("cannot create") && !err.contains("cannot read"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
