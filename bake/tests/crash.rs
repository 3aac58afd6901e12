//! Crash safety of `sky-bake --out`: a bake killed mid-write never leaves a
//! file at the target path that loads, a previous file there survives
//! intact, and a full disk gives a clear error and no file. Linux-only
//! (SIGKILL timing through `/proc`, `ulimit -f` for the full disk).
#![cfg(target_os = "linux")]

use skytables_runtime::Sky;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("skytables-crash-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn bake_args(dir: &Path, order: &str) -> Vec<String> {
    [
        "--out",
        dir.to_str().unwrap(),
        "--resolution",
        "small",
        "--no-exr",
        "--quiet",
        "--max-order",
        order,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

/// Whether `bytes` open as tables and pass every checksum.
fn loads(bytes: &[u8]) -> bool {
    let words = skytables_bake::writers::skytab::aligned_words(bytes);
    match Sky::from_bytes(skytables_bake::writers::skytab::aligned_bytes(
        &words,
        bytes.len(),
    )) {
        Ok(sky) => sky.verify().is_ok(),
        Err(_) => false,
    }
}

fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().contains(".tmp"))
        .collect()
}

#[test]
fn a_bake_killed_mid_write_leaves_the_previous_file_intact() {
    let dir = tmpdir("kill");
    let target = dir.join("earth.skytab");
    // The previous file: an order-1 bake.
    let ok = Command::new(env!("CARGO_BIN_EXE_sky-bake"))
        .args(bake_args(&dir, "1"))
        .status()
        .unwrap();
    assert!(ok.success());
    let previous = std::fs::read(&target).unwrap();
    assert!(loads(&previous));
    let mut killed_mid_write = 0;
    for round in 0..6 {
        // A different bake (order 2), writing slowly; killed as soon as its
        // temporary file has some bytes (mid-write), or at a spread of
        // times in the first rounds.
        let mut child = Command::new(env!("CARGO_BIN_EXE_sky-bake"))
            .args(bake_args(&dir, "2"))
            .env("SKYTABLES_TEST_SLOW_WRITE", "1")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let start = Instant::now();
        let mut mid_write = false;
        while start.elapsed() < Duration::from_secs(60) {
            if round == 0 && start.elapsed() > Duration::from_millis(150) {
                break; // killed while computing
            }
            let partial = temporaries(&dir).iter().any(|p| {
                std::fs::metadata(p)
                    .map(|m| m.len() > 100_000)
                    .unwrap_or(false)
            });
            if partial {
                mid_write = true;
                break;
            }
            if child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        let _ = child.kill();
        let _ = child.wait();
        killed_mid_write += mid_write as usize;
        // Whatever is at the target loads: the previous file, intact (a
        // kill before the rename) or a complete new one (after it).
        let now = std::fs::read(&target).expect("the target path still holds a file");
        assert!(
            loads(&now),
            "round {round}: the file at the target does not load"
        );
        if mid_write {
            assert!(
                now == previous,
                "round {round}: killed mid-write, yet the target changed"
            );
        }
    }
    assert!(
        killed_mid_write >= 4,
        "only {killed_mid_write} kills landed mid-write"
    );
    // A later bake removes the killed bakes' temporaries.
    let ok = Command::new(env!("CARGO_BIN_EXE_sky-bake"))
        .args(bake_args(&dir, "1"))
        .status()
        .unwrap();
    assert!(ok.success());
    assert!(temporaries(&dir).is_empty(), "{:?}", temporaries(&dir));
    eprintln!("kill test: 6 rounds, {killed_mid_write} killed mid-write; the target always loaded");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_full_disk_gives_a_clear_error_and_no_file() {
    let dir = tmpdir("full");
    let target = dir.join("earth.skytab");
    // `ulimit -f` makes writes past 512 KiB fail with EFBIG, as a full disk
    // would; SIGXFSZ is ignored so the write returns the error.
    let mut args = bake_args(&dir, "1");
    args.insert(0, env!("CARGO_BIN_EXE_sky-bake").to_string());
    let script = "trap '' XFSZ; ulimit -f 512; exec \"$@\"";
    let out = Command::new("sh")
        .arg("-c")
        .arg(script)
        .arg("sh")
        .args(&args)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(3), "{err}");
    assert!(
        err.contains("earth.skytab") && (err.contains("too large") || err.contains("space")),
        "the error should name the file and the cause: {err}"
    );
    assert!(!target.exists(), "no file at the target");
    assert!(
        temporaries(&dir).is_empty(),
        "no temporary left: {:?}",
        temporaries(&dir)
    );
    eprintln!("full disk: exit 3, `{}`", err.trim());
    std::fs::remove_dir_all(&dir).ok();
}
