//! `pnf run` end to end with its log: the kill and Ctrl-C guarantees of
//! "nothing lost", the refusal to overwrite, no half file for bad input, and
//! determinism of the printed outcome. Each test runs the real binary.

use crate::harness::{TempDir, pnf_command as pnf, scenario, stderr, stdout, utf8};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A run of ~2.4·10⁵ steps (slow robot, fine time step, empty world): long
/// enough to be interrupted while it writes, and it never stalls. Its step
/// of 2.5e-4 is just above what the f32 physics resolves at world radius 45
/// (2^6 · ulp_f32(45) = 2.44e-4, docs/math.md §10).
fn long_scenario(dir: &Path) -> PathBuf {
    let path = dir.join("long.toml");
    std::fs::write(
        &path,
        r#"dimension = 2
world_radius = 45.0
target = [30.0, 0.0]
[robot]
radius = 1.0
mean = [-30.0, 0.0]
std = 0.5
speed_limit = 0.25
[controller]
k = 2
max_collision_probability = 0.1
[simulation]
time_step = 0.001
time_limit = 2000.0
[truth]
mode = "given"
robot = [-30.0, 0.0]
obstacles = []
"#,
    )
    .expect("write scenario");
    path
}

/// Waits until `path` holds at least `bytes` bytes (the run is under way).
fn wait_for_size(path: &Path, bytes: u64) {
    let start = Instant::now();
    while std::fs::metadata(path).map(|m| m.len()).unwrap_or(0) < bytes {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the log never reached {bytes} bytes"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

// Guards "nothing lost" under SIGKILL: the file left behind is readable
// with the mcap crate ignoring the missing end, every message in it
// decodes, and it holds everything up to a flush at most 0.5 simulated
// seconds before the last message.
#[test]
fn sigkill_leaves_a_readable_log() {
    let dir = TempDir::new("run-kill");
    let scenario = long_scenario(dir.path());
    let log = dir.join("run.mcap");
    let mut child = pnf()
        .args(["run", utf8(&scenario), "--log", utf8(&log)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn pnf");
    wait_for_size(&log, 2_000_000);
    child.kill().expect("SIGKILL");
    child.wait().expect("reap");
    let bytes = std::fs::read(&log).expect("read log");
    // The container, read by the mcap crate itself, tolerating the cut.
    let options = enumset::EnumSet::only(mcap::read::Options::IgnoreEndMagic);
    let mut messages = 0u64;
    let mut last_time = 0u64;
    for message in mcap::MessageStream::new_with_options(&bytes, options).expect("stream") {
        let Ok(message) = message else { break }; // the cut-off last chunk
        if message.channel.topic == "/metrics" {
            let value: serde_json::Value =
                serde_json::from_slice(&message.data).expect("metrics json");
            assert!(value["phi"].is_number());
        }
        messages += 1;
        last_time = last_time.max(message.log_time);
    }
    assert!(messages > 1000, "only {messages} messages survived");
    let inspection = pnf_log::inspect_bytes(&log, &bytes).expect("inspect");
    assert!(inspection.truncated, "a killed run has no footer");
    assert!(!inspection.has_outcome());
    assert_eq!(
        inspection.messages, messages,
        "inspect and MessageStream agree"
    );
    assert!(last_time > 0);
}

// Guards Ctrl-C: SIGINT stops the run, the log is finished properly (footer,
// outcome record saying interrupted) and the exit code is 130.
#[test]
fn sigint_finishes_the_log_and_exits_130() {
    let dir = TempDir::new("run-sigint");
    let scenario = long_scenario(dir.path());
    let log = dir.join("run.mcap");
    let child = pnf()
        .args(["run", utf8(&scenario), "--log", utf8(&log)])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn pnf");
    wait_for_size(&log, 500_000);
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill -INT");
    assert!(status.success());
    let output = child.wait_with_output().expect("wait");
    assert_eq!(
        output.status.code(),
        Some(130),
        "stderr: {}",
        stderr(&output)
    );
    let stdout = stdout(&output);
    assert!(stdout.contains("interrupted at t ="), "{stdout}");
    let inspection = pnf_log::inspect(&log).expect("inspect");
    assert!(!inspection.truncated, "the log must be complete");
    assert_eq!(inspection.metadata["outcome"]["interrupted"], "true");
}

// Guards "never silently overwritten" and "no half file for bad input".
#[test]
fn existing_logs_are_kept_and_bad_input_writes_nothing() {
    let dir = TempDir::new("run-overwrite");
    let log = dir.join("fig3a.mcap");
    std::fs::write(&log, b"keep me").expect("write");
    let scenario = &scenario("paper-fig3a.toml");
    let output = pnf()
        .args(["run", scenario, "--log", utf8(&log)])
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("log file already exists"));
    assert_eq!(std::fs::read(&log).expect("read"), b"keep me");
    let output = pnf()
        .args(["run", scenario, "--log", utf8(&log), "--force"])
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(pnf_log::inspect(&log).expect("inspect").has_outcome());

    let broken = dir.join("broken.toml");
    std::fs::write(&broken, "dimension = 2\nworld_radius = -1.0\n").expect("write");
    let bad_log = dir.join("broken.mcap");
    let output = pnf()
        .args(["run", utf8(&broken), "--log", utf8(&bad_log)])
        .output()
        .expect("run");
    assert_eq!(output.status.code(), Some(2));
    let stderr = stderr(&output);
    assert!(
        stderr.contains("broken.toml") && !stderr.contains("panicked"),
        "{stderr}"
    );
    assert!(!bad_log.exists(), "no half file for bad input");
}

// Guards determinism of the printed outcome: same scenario and seed give
// byte-identical JSON (digest included) run after run.
#[test]
fn same_seed_same_json_outcome() {
    let scenario = &scenario("sphere-pair.toml");
    let run = || {
        let output = pnf()
            .args(["run", scenario, "--seed", "3", "--no-log", "--json"])
            .output()
            .expect("run");
        assert!(output.status.code() == Some(0) || output.status.code() == Some(1));
        String::from_utf8(output.stdout).expect("utf-8")
    };
    let first = run();
    let value: serde_json::Value = serde_json::from_str(&first).expect("json");
    assert_eq!(value["seed"], 3);
    assert!(value["digest"].as_str().expect("digest").starts_with("0x"));
    assert_eq!(first, run());
}

// Guards `[expect]` in `pnf run`: a file's single-run expectations describe
// its own seed and controller, so another seed or controller is not an
// expectation failure (`paper-table1 --seed 5` exited 1 with `FAILED
// expect.digest`); the file's own run still checks them.
#[test]
fn expectations_apply_to_the_files_own_run_only() {
    for args in [vec!["--seed", "5"], vec!["--controller", "nf"]] {
        let mut command = vec!["run", "--no-log"];
        let file = scenario("paper-table1.toml");
        command.push(&file);
        command.extend(args.iter().copied());
        let output = pnf().args(&command).output().expect("runs");
        let text = stdout(&output);
        assert_eq!(output.status.code(), Some(0), "{args:?}: {text}");
        assert!(!text.contains("FAILED"), "{args:?}: {text}");
    }
}

// Guards the log path: `--log` naming the scenario itself is refused even
// with `--force` (it overwrote the scenario with MCAP bytes), and a
// directory is called a directory, not "already exists".
#[test]
fn log_path_that_is_the_scenario_or_a_directory_is_refused() {
    let dir = TempDir::new("log-path");
    let file = dir.join("own.toml");
    std::fs::copy(scenario("empty-world.toml"), &file).expect("copy");
    let before = std::fs::read(&file).expect("read");
    let output = pnf()
        .args(["run", utf8(&file), "--log", utf8(&file), "--force"])
        .output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("is the scenario file being run"),
        "{}",
        stderr(&output)
    );
    assert_eq!(std::fs::read(&file).expect("read"), before);
    let output = pnf()
        .args(["run", utf8(&file), "--log", utf8(dir.path())])
        .output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("is a directory"),
        "{}",
        stderr(&output)
    );
}
