//! The command line's feedback on long work: `plan`'s progress bar is drawn on a
//! terminal and nowhere else, and Ctrl-C (SIGINT) cancels a plan with exit 130.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_uav-planner"))
}

/// The paper mission with `runs` ABC runs of `iterations` iterations, written to `dir`.
fn mission(dir: &Path, runs: u64, iterations: u64) -> std::path::PathBuf {
    let path = format!("{}/examples/paper-mission.json", env!("CARGO_MANIFEST_DIR"));
    let mut m: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
    m["planner"]["runs"] = runs.into();
    m["planner"]["iterations"] = iterations.into();
    let file = dir.join(format!("mission-{runs}-{iterations}.json"));
    std::fs::write(&file, m.to_string()).unwrap();
    file
}

#[test]
fn plan_draws_no_bar_when_stderr_is_not_a_terminal() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    let m = mission(dir.path(), 4, 30);
    let run = bin()
        .args(["plan", "--terrain", "paper", "--mission"])
        .arg(&m)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    assert_eq!(String::from_utf8_lossy(&run.stderr), "", "a plan that succeeds says nothing on a piped stderr");
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(&out).unwrap()).unwrap();
    assert_eq!(v["tracks"].as_array().unwrap().len(), 1);
}

#[test]
fn sigint_cancels_a_long_plan_with_exit_130_and_no_result() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    // Hundreds of times the example's ABC work: minutes, not seconds.
    let m = mission(dir.path(), 400, 1000);
    let mut child = bin()
        .args(["plan", "--terrain", "paper", "--threads", "1", "--mission"])
        .arg(&m)
        .arg("--out")
        .arg(&out)
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Well into the plan (the handler is set before the terrain is even built).
    std::thread::sleep(Duration::from_secs(3));
    assert!(child.try_wait().unwrap().is_none(), "the plan ended before it was interrupted");
    let pid = libc::pid_t::try_from(child.id()).unwrap();
    // SAFETY: kill(2) on our own child's pid, which it has not been reaped yet.
    assert_eq!(unsafe { libc::kill(pid, libc::SIGINT) }, 0);
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        assert!(t0.elapsed() < Duration::from_secs(10), "still planning 10 s after SIGINT");
        std::thread::sleep(Duration::from_millis(20));
    };
    let mut stderr = String::new();
    std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut stderr).unwrap();
    assert_eq!(status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("plan cancelled (Ctrl-C)"), "{stderr}");
    assert!(!out.exists(), "no result file is written");
}

/// Under a pseudo-terminal (util-linux `script`) the bar is drawn: the phase, the
/// percentage and the bar's fill. Skipped where `script` is missing.
#[test]
fn plan_draws_its_bar_on_a_terminal() {
    if Command::new("script").arg("--version").output().is_err() {
        eprintln!("skipped: no `script` (util-linux) to give the plan a terminal");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("result.json");
    let m = mission(dir.path(), 20, 100);
    let cmd = format!(
        "{} plan --terrain paper --threads 1 --mission {} --out {}",
        env!("CARGO_BIN_EXE_uav-planner"),
        m.display(),
        out.display()
    );
    let run = Command::new("script")
        .args(["-qfec", &cmd, "/dev/null"])
        .env("TERM", "xterm")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let screen = String::from_utf8_lossy(&run.stdout);
    assert!(run.status.success(), "{screen}");
    assert!(screen.contains("planning"), "the phase is shown: {screen:?}");
    assert!(screen.contains('%') && screen.contains("=>"), "the bar is drawn: {screen:?}");
    assert!(out.exists(), "the result is written");
}
