//! The `uav-planner` command line: `plan` and `coordinate` print JSON on stdout,
//! errors go to stderr with a non-zero exit code.

use std::io::Write;
use std::process::{Command, Stdio};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uav-planner"))
}

fn root(path: &str) -> String {
    format!("{}/{path}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn plan_prints_a_result_for_a_dem_file() {
    let mission = r#"{"target":{"x":405800,"y":4064300},"uavs":[{"id":"a","start":{"x":400200,"y":4060200},
        "speed_mps":{"min":25,"max":35}}],"threats":[{"center":{"x":403000,"y":4062000},"radius_m":1500}],"planner":{"algorithm":"optimal"}}"#;
    let mut child = bin()
        .args(["plan", "--terrain", &root("tests/fixtures/dem/ridge-utm.tif"), "--mission", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(mission.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["tracks"][0]["algorithm"], "optimal");
    assert_eq!(v["tracks"][0]["constraints"]["ok"], true);
    assert_eq!(v["coordination"]["state"], "simultaneous");
}

#[test]
fn coordinate_prints_the_coordination() {
    let dir = std::env::temp_dir().join(format!("uav-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let req = dir.join("req.json");
    std::fs::write(
        &req,
        r#"{"uavs":[{"id":"a","track_length_m":15000},{"id":"b","track_length_m":30000}],"interval_s":{"min":10,"max":600}}"#,
    )
    .unwrap();
    let out = bin().arg("coordinate").arg(&req).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["state"], "sequential");
    assert!(v["interval_s"].as_f64().unwrap() >= 10.0);
}

#[test]
fn errors_go_to_stderr_with_a_failure_code() {
    let out = bin().args(["plan", "--terrain", "paper", "--mission", &root("Cargo.toml")]).output().unwrap();
    assert!(!out.status.success());
    assert!(out.stdout.is_empty());
    assert!(String::from_utf8_lossy(&out.stderr).contains("mission"));
    let out = bin().args(["plan", "--terrain", &root("Cargo.toml"), "--mission", "-"]).output().unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("terrain"), "{}", String::from_utf8_lossy(&out.stderr));
}

/// The command line reads requests as strictly as the service: an array for an
/// object, data after the document and a bad id are refused, naming the field.
#[test]
fn requests_are_read_as_strictly_as_the_service() {
    let run = |args: &[&str], body: &str| {
        let mut child = bin().args(args).stdin(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        child.stdin.take().unwrap().write_all(body.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(!out.status.success(), "{body} was accepted");
        String::from_utf8_lossy(&out.stderr).to_string()
    };
    let err = run(&["coordinate", "-"], r#"{"uavs":[{"id":"a","track_length_m":9,"speed_mps":[100,150]}]}"#);
    assert!(err.contains("uavs[0].speed_mps"), "{err}");
    let err = run(&["coordinate", "-"], r#"{"uavs":[{"id":"a","track_length_m":9}]} []"#);
    assert!(err.contains("trailing"), "{err}");
    let err = run(&["coordinate", "-"], r#"{"uavs":[{"id":"../a","track_length_m":9}]}"#);
    assert!(err.contains("uavs[0].id"), "{err}");
    let mission = r#"{"target":[600,600],"uavs":[{"id":"a","start":{"x":100,"y":100}}]}"#;
    let err = run(&["plan", "--terrain", "paper", "--mission", "-"], mission);
    assert!(err.contains("target"), "{err}");
}

/// Runs the binary with `args`, `stdin` piped in; returns (success, stdout, stderr).
fn run(args: &[&str], stdin: &str) -> (bool, String, String) {
    let mut child =
        bin().args(args).stdin(Stdio::piped()).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(stdin.as_bytes()).unwrap();
    let out = child.wait_with_output().unwrap();
    let text = |b: &[u8]| String::from_utf8_lossy(b).into_owned();
    (out.status.success(), text(&out.stdout), text(&out.stderr))
}

/// `plan` and `coordinate` take the same output flags: compact JSON by default,
/// `--pretty` indents the same value, `--out FILE` writes it there instead of stdout.
#[test]
fn plan_and_coordinate_take_the_same_output_flags() {
    let mission = std::fs::read_to_string(root("examples/paper-mission.json")).unwrap();
    let mission = mission.replace("\"runs\": 10", "\"runs\": 1").replace("\"iterations\": 60", "\"iterations\": 5");
    let request = r#"{"uavs":[{"id":"a","track_length_m":15000},{"id":"b","track_length_m":30000}]}"#;
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 2] =
        [(&["plan", "--terrain", "paper", "--mission", "-"], &mission), (&["coordinate", "-"], request)];
    for (args, stdin) in cases {
        let name = args[0];
        let (ok, compact, err) = run(args, stdin);
        assert!(ok, "{name}: {err}");
        assert_eq!(compact.lines().count(), 1, "{name}: compact by default");
        let (ok, pretty, err) = run(&[args, &["--pretty"]].concat(), stdin);
        assert!(ok, "{name} --pretty: {err}");
        assert!(pretty.lines().count() > 5 && pretty.contains("\n  \""), "{name} --pretty indents");
        let value = |t: &str| serde_json::from_str::<serde_json::Value>(t).unwrap();
        assert_eq!(value(&pretty), value(&compact), "{name}: the same value");
        let file = dir.path().join(format!("{name}.json"));
        let (ok, stdout, err) = run(&[args, &["--pretty", "--out", file.to_str().unwrap()]].concat(), stdin);
        assert!(ok, "{name} --out: {err}");
        assert!(stdout.is_empty(), "{name} --out: nothing on stdout");
        assert_eq!(std::fs::read_to_string(&file).unwrap(), pretty, "{name} --out writes what stdout would");
    }
}

#[test]
fn plan_refuses_a_terrain_with_degenerate_cells_as_the_service_does() {
    let dir = tempfile::tempdir().unwrap();
    let dem = dir.path().join("thin.grd");
    std::fs::write(&dem, b"DSAA\n3 3\n0 1000\n0 0.000000001\n0 10\n1 2 3\n4 5 6\n7 8 9\n").unwrap();
    let mission = dir.path().join("m.json");
    std::fs::write(&mission, r#"{"target":{"x":900,"y":0},"uavs":[{"id":"a","start":{"x":100,"y":0}}]}"#).unwrap();
    let mut child = bin()
        .args(["plan", "--terrain", dem.to_str().unwrap(), "--mission", mission.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // planning on such a grid never ended: bound the wait instead of hanging
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if std::time::Instant::now() > deadline {
            child.kill().unwrap();
            panic!("plan on a 5e-10 m-celled terrain still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    assert!(!status.success());
    let mut err = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
    assert!(err.contains("min_cell_m"), "{err}");
}
