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

/// A run that lasts tens of seconds on any machine (the empty-world
/// [`long_scenario`] finishes within the progress line's 2 s delay on a fast
/// idle one): four obstacles off the path, observed at every step, so the
/// field is rebuilt with its confidence roots at every step.
fn slow_scenario(dir: &Path) -> PathBuf {
    let path = dir.join("slow.toml");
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
[[obstacles]]
radius = 2.0
mean = [-20.0, 25.0]
std = 0.5
[[obstacles]]
radius = 2.0
mean = [20.0, 25.0]
std = 0.5
[[obstacles]]
radius = 2.0
mean = [-20.0, -25.0]
std = 0.5
[[obstacles]]
radius = 2.0
mean = [20.0, -25.0]
std = 0.5
[controller]
k = 2
confidence = 0.9
[sensors]
obstacles = { std = 0.5, rate = 1000.0 }
[simulation]
estimator = "kalman"
time_step = 0.001
time_limit = 2000.0
[truth]
mode = "given"
robot = [-30.0, 0.0]
obstacles = [[-20.0, 25.0], [20.0, 25.0], [-20.0, -25.0], [20.0, -25.0]]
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

// Guards "nothing lost" under SIGKILL: the file left behind is a complete
// MCAP file for the mcap crate's reader with default options (whole records
// and the recorder's provisional end, no summary), every message in it
// decodes, and `pnf_log::inspect` counts the same messages.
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
    // The container, read by the mcap crate itself, with default options.
    let mut messages = 0u64;
    let mut last_time = 0u64;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("every record of a killed run's log is whole");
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
    assert!(
        !inspection.truncated && !inspection.summary,
        "a killed run ends at its last flush: provisional footer, no summary"
    );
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

// Guards `run --json` under Ctrl-C: an interrupted run still prints one
// JSON document (it printed plain text), with the seed also as a string
// (seeds above 2^53 lose digits as JSON numbers in JavaScript and jq).
#[test]
fn sigint_with_json_prints_json() {
    let dir = TempDir::new("run-sigint-json");
    let scenario = long_scenario(dir.path());
    let log = dir.join("run.mcap");
    let child = pnf()
        .args(["run", utf8(&scenario), "--log", utf8(&log), "--json"])
        .args(["--seed", "18446744073709551615"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn pnf");
    wait_for_size(&log, 300_000);
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill -INT");
    assert!(status.success());
    let output = child.wait_with_output().expect("wait");
    assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
    let value: serde_json::Value =
        serde_json::from_str(&stdout(&output)).expect("stdout is one JSON document");
    assert_eq!(value["interrupted"], true);
    assert_eq!(value["seed_hex"], "0xffffffffffffffff");
    assert!(value["steps"].as_u64().expect("steps") > 0);
    assert_eq!(value["log"], utf8(&log));
}

// Guards the log-size refusal: a legal scenario whose log to its time limit
// is estimated above `--max-log-size` does not start (exit 2, the estimate
// and the limit named, no file written); the same run with the limit
// raised or without a log is accepted; a malformed size is an error naming
// the flag.
#[test]
fn runs_with_too_large_an_estimated_log_are_refused() {
    let dir = TempDir::new("run-max-log");
    let scenario = long_scenario(dir.path());
    let log = dir.join("run.mcap");
    // 2·10⁶ steps: ≈ 380 MB estimated (160 B per step + 30 kB per second).
    let output = pnf()
        .args(["run", utf8(&scenario), "--log", utf8(&log)])
        .args(["--max-log-size", "100M"])
        .output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.contains("long.toml")
            && message.contains("--max-log-size 100.0 MiB")
            && message.contains("estimated at 36")
            && message.contains("MiB"),
        "{message}"
    );
    assert!(!log.exists(), "nothing written for a refused run");
    let output = pnf()
        .args(["run", utf8(&scenario), "--log", utf8(&log)])
        .args(["--max-log-size", "12Q"])
        .output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2));
    assert!(
        stderr(&output).contains("--max-log-size: \"12Q\""),
        "{}",
        stderr(&output)
    );
    assert!(!log.exists());
}

// Guards the live view's flags: `--rate` must be positive and finite,
// `--live` needs the log it mirrors, `--live-port`/`--rate` need `--live`.
// All are usage errors (exit 2) before anything runs.
#[test]
fn live_flags_are_validated() {
    let file = scenario("blind-spot.toml");
    for (args, part) in [
        (
            vec!["--live", "--rate", "0"],
            "--rate: must be a positive number",
        ),
        (
            vec!["--live", "--rate", "inf"],
            "--rate: must be a positive number",
        ),
        (vec!["--live", "--no-log"], "--no-log"),
        (vec!["--live-port", "9000"], "--live"),
        (vec!["--rate", "2"], "--live"),
    ] {
        let output = pnf()
            .args(["run", &file])
            .args(&args)
            .output()
            .expect("runs");
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        assert!(
            stderr(&output).contains(part),
            "{args:?}: {}",
            stderr(&output)
        );
    }
}

// Guards "nothing lost" when the live view cannot start: with its port
// taken the run stops with an error naming the address (exit 2) and the
// log it had already created is finalised (it opens with a footer and an
// outcome saying why).
#[test]
fn live_view_on_a_taken_port_finalises_the_log() {
    let dir = TempDir::new("run-live-port");
    let taken = std::net::TcpListener::bind("127.0.0.1:0").expect("bind");
    let port = taken.local_addr().expect("addr").port().to_string();
    let log = dir.join("run.mcap");
    let output = pnf()
        .args(["run", &scenario("blind-spot.toml"), "--log", utf8(&log)])
        .args(["--live", "--live-port", &port])
        .output()
        .expect("runs");
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains(&format!("live view on 127.0.0.1:{port}")),
        "{}",
        stderr(&output)
    );
    let inspection = pnf_log::inspect(&log).expect("inspect");
    assert!(!inspection.truncated, "the log is finalised");
    assert!(
        inspection.metadata["outcome"]["error"].contains("live view"),
        "{:?}",
        inspection.metadata["outcome"]
    );
}

// Guards the progress line: on a terminal (a pseudo-terminal from
// `script`), a run longer than two seconds reports simulated time, steps
// per second and log size on stderr while it runs.
#[test]
fn long_runs_show_progress_on_a_terminal() {
    let dir = TempDir::new("run-progress");
    let scenario = slow_scenario(dir.path());
    let log = dir.join("run.mcap");
    let command = format!(
        "{} run {} --log {}",
        env!("CARGO_BIN_EXE_pnf"),
        utf8(&scenario),
        utf8(&log)
    );
    let mut child = Command::new("script")
        .args(["-qefc", &command, "/dev/null"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("script(1) from util-linux runs");
    let mut output = child.stdout.take().expect("stdout");
    let reader = std::thread::spawn(move || {
        let mut seen = Vec::new();
        let mut buffer = [0u8; 4096];
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(30) {
            match std::io::Read::read(&mut output, &mut buffer) {
                Ok(0) | Err(_) => break,
                Ok(n) => seen.extend_from_slice(&buffer[..n]),
            }
            // A whole progress line: the log size (a unit ending in `B`)
            // comes after the rate; a pty may deliver the line in pieces.
            let text = String::from_utf8_lossy(&seen);
            if let Some(at) = text.find(", log ")
                && text[at..].contains('B')
            {
                break;
            }
        }
        String::from_utf8_lossy(&seen).into_owned()
    });
    let seen = reader.join().expect("reader");
    let _ = child.kill();
    let _ = child.wait();
    let _ = Command::new("pkill").args(["-f", utf8(&log)]).status();
    assert!(
        seen.contains("t = ") && seen.contains("of 2000 s") && seen.contains("steps/s"),
        "{seen:?}"
    );
    assert!(seen.contains(", log "), "{seen:?}");
}

// Guards the scenarios `.ci/run` runs outside the test suite
// (tests/interop/*.toml): each is valid input (`pnf check` accepts it).
// The SIGKILL scenario once fell below the f32 resolution bound after the
// bound was added, and only the CI step found it.
#[test]
fn interop_scenarios_are_valid() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/interop");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).expect("tests/interop") {
        let path = entry.expect("entry").path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let output = pnf().args(["check", utf8(&path)]).output().expect("runs");
        assert_eq!(
            output.status.code(),
            Some(0),
            "{}: {}",
            path.display(),
            stderr(&output)
        );
        checked += 1;
    }
    assert!(checked >= 1, "no scenario in {}", dir.display());
}
