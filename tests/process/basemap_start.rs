//! A basemap flag in error stops `serve` before it listens: the process exits
//! non-zero and says which flag and which file.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Runs `serve` with `args` on a fresh data dir; returns its exit success and stderr.
/// A server that starts (it should not) is killed after 20 s and fails the test.
fn serve(dir: &Path, args: &[&str]) -> (bool, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_uav-planner"))
        .args(["serve", "--listen", "127.0.0.1:0", "--data-dir"])
        .arg(dir.join("data"))
        .args(args)
        .env_remove("UAV_BASEMAP_MBTILES")
        .env_remove("UAV_BASEMAP_URL")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if t0.elapsed() > Duration::from_secs(20) {
            let _ = child.kill();
            panic!("serve {args:?} started instead of failing");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stderr).to_string())
}

#[test]
fn a_missing_or_malformed_mbtiles_file_stops_the_start_naming_it() {
    let tmp = tempfile::tempdir().unwrap();
    let missing = tmp.path().join("missing.mbtiles");
    let text = tmp.path().join("notes.mbtiles");
    std::fs::write(&text, "these are not tiles\n".repeat(100)).unwrap();
    let no_tiles = tmp.path().join("empty.mbtiles");
    let db = rusqlite::Connection::open(&no_tiles).unwrap();
    db.execute_batch("CREATE TABLE metadata (name TEXT, value TEXT);").unwrap();
    drop(db);
    for (file, why) in [(&missing, "cannot be read"), (&text, "not an SQLite file"), (&no_tiles, "no tiles table")] {
        let (ok, err) = serve(tmp.path(), &["--basemap-mbtiles", file.to_str().unwrap()]);
        assert!(!ok, "{file:?} was accepted");
        let named = format!("--basemap-mbtiles {}: ", file.display());
        assert!(err.contains(&named) && err.contains(why), "{file:?}: {err}");
        assert!(!err.contains("listening"), "{err}");
    }
}

#[test]
fn both_basemaps_or_a_template_without_its_parts_stop_the_start() {
    let tmp = tempfile::tempdir().unwrap();
    let fixture = format!("{}/tests/fixtures/basemap/ridge-utm.mbtiles", env!("CARGO_MANIFEST_DIR"));
    let url = "https://tile.example.org/{z}/{x}/{y}.png";
    let (ok, err) = serve(tmp.path(), &["--basemap-mbtiles", &fixture, "--basemap-url", url]);
    assert!(!ok);
    assert!(err.contains("--basemap-mbtiles") && err.contains("--basemap-url"), "{err}");
    let (ok, err) = serve(tmp.path(), &["--basemap-url", "https://tile.example.org/{z}/{x}.png"]);
    assert!(!ok);
    assert!(err.contains("--basemap-url") && err.contains("{y}"), "{err}");
}
