//! Exit codes and error messages of every subcommand (`src/main.rs`: 0 ok,
//! 1 an expectation failed, 2 bad input or usage). Each test names the
//! condition, the code and the text the user sees; nothing is written into
//! the repository (logs and reports go to temp dirs or are disabled).

mod common;
use common::{EMPTY_WORLD, empty_world};
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn pnf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pnf"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .expect("the pnf binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn assert_exit(output: &Output, code: i32, stderr_part: &str) {
    let stderr = text(&output.stderr);
    assert_eq!(
        output.status.code(),
        Some(code),
        "stdout:\n{}\nstderr:\n{stderr}",
        text(&output.stdout)
    );
    assert!(
        stderr.contains(stderr_part),
        "stderr lacks `{stderr_part}`:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

fn tempdir(label: &str) -> PathBuf {
    common::tempdir("cli-errors", label)
}

/// The empty world with its path-length expectation made impossible.
fn failing_scenario(folder: &Path) -> PathBuf {
    let text = EMPTY_WORLD;
    let broken = text.replace("path_length = [58.1, 61.8]", "path_length = [1.0, 2.0]");
    assert_ne!(broken, text);
    let file = folder.join("impossible.toml");
    std::fs::write(&file, broken).expect("write");
    file
}

// Usage errors go through clap: exit 2 with its usage text; --help and
// --version exit 0.
#[test]
fn usage_errors_exit_2_and_help_exits_0() {
    assert_exit(&pnf(&[]), 2, "Usage: pnf <COMMAND>");
    assert_exit(&pnf(&["fly"]), 2, "unrecognized subcommand 'fly'");
    assert_exit(&pnf(&["run"]), 2, "<SCENARIO>");
    assert_exit(
        &pnf(&[
            "run",
            "scenarios/empty-world.toml",
            "--controller",
            "rrt",
            "--no-log",
        ]),
        2,
        "invalid value 'rrt' for '--controller <CONTROLLER>'",
    );
    assert_exit(
        &pnf(&[
            "run",
            "scenarios/empty-world.toml",
            "--log",
            "x.mcap",
            "--no-log",
        ]),
        2,
        "cannot be used with",
    );
    let help = pnf(&["--help"]);
    assert_eq!(help.status.code(), Some(0));
    for command in ["run", "trials", "probability", "inspect", "regress", "plot"] {
        assert!(text(&help.stdout).contains(command), "help lacks {command}");
    }
    let version = pnf(&["--version"]);
    assert_eq!(version.status.code(), Some(0));
    assert_eq!(
        text(&version.stdout).trim(),
        format!("pnf {}", env!("CARGO_PKG_VERSION"))
    );
}

// `pnf run`: a missing file is bad input (2); a failed expectation is 1 and
// the outcome line says which; an existing log is refused without --force.
#[test]
fn run_exit_codes() {
    assert_exit(
        &pnf(&["run", "no/such.toml", "--no-log"]),
        2,
        "error: no/such.toml: cannot read the scenario file: No such file or directory",
    );
    let folder = tempdir("run");
    let file = failing_scenario(&folder);
    let output = pnf(&["run", file.to_str().expect("UTF-8"), "--no-log"]);
    assert_eq!(output.status.code(), Some(1), "{}", text(&output.stderr));
    assert!(
        text(&output.stdout).contains("FAILED expect.path_length: expected in [1, 2], got 59.9"),
        "{}",
        text(&output.stdout)
    );
    let log = folder.join("existing.mcap");
    std::fs::write(&log, b"keep me").expect("write");
    let log_text = log.to_str().expect("UTF-8");
    assert_exit(
        &pnf(&["run", "scenarios/empty-world.toml", "--log", log_text]),
        2,
        "log file already exists (use --force to overwrite, or --log PATH / --no-log)",
    );
    assert_eq!(std::fs::read(&log).expect("still there"), b"keep me");
    let _ = std::fs::remove_dir_all(&folder);
}

// `pnf inspect`: a missing file and a file that is not MCAP are bad input.
#[test]
fn inspect_exit_codes() {
    assert_exit(&pnf(&["inspect", "no/such.mcap"]), 2, "no/such.mcap");
    let folder = tempdir("inspect");
    let file = folder.join("garbage.mcap");
    std::fs::write(&file, b"this is not an MCAP file at all").expect("write");
    let output = pnf(&["inspect", file.to_str().expect("UTF-8"), "--json"]);
    assert!(
        !text(&output.stderr).contains("panicked"),
        "{}",
        text(&output.stderr)
    );
    assert_exit(&output, 2, "garbage.mcap");
    let _ = std::fs::remove_dir_all(&folder);
}

// `pnf probability`: a malformed row is bad input naming the line.
#[test]
fn probability_exit_codes() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_pnf"))
        .arg("probability")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    {
        use std::io::Write;
        let mut stdin = child.stdin.take().expect("stdin");
        stdin
            .write_all(b"dim,distance,radius,variance\n2,1,1,1\n2,x,1,1\n")
            .expect("write");
    }
    let output = child.wait_with_output().expect("wait");
    assert_exit(&output, 2, "line 3");
}

// `pnf regress`: all pass → 0; a failed check → 1 with a FAIL row and a
// JUnit <failure> carrying expected and measured; a broken scenario → a
// failing `parse` row, exit 2; a missing path or an empty folder → 2.
#[test]
fn regress_exit_codes_table_and_junit() {
    let folder = tempdir("regress");
    let good = empty_world(&folder, "good.toml");
    let pass = pnf(&["regress", good.to_str().expect("UTF-8")]);
    assert_eq!(pass.status.code(), Some(0), "{}", text(&pass.stderr));
    assert!(
        text(&pass.stdout).contains("1 scenarios, 5 checks: 5 passed, 0 failed (0 bad input)"),
        "{}",
        text(&pass.stdout)
    );
    let file = failing_scenario(&folder);
    let junit = folder.join("report.xml");
    let output = pnf(&[
        "regress",
        file.to_str().expect("UTF-8"),
        "--junit",
        junit.to_str().expect("UTF-8"),
    ]);
    assert_eq!(output.status.code(), Some(1), "{}", text(&output.stderr));
    let stdout = text(&output.stdout);
    let failing_row = stdout
        .lines()
        .find(|line| line.contains("path_length"))
        .expect("a path_length row");
    assert!(
        failing_row.contains("in [1, 2]") && failing_row.contains("59.9"),
        "{failing_row}"
    );
    assert!(failing_row.ends_with("FAIL"), "{failing_row}");
    assert!(
        stdout.contains("5 checks: 4 passed, 1 failed (0 bad input)"),
        "{stdout}"
    );
    let xml = std::fs::read_to_string(&junit).expect("JUnit report written");
    assert!(
        xml.contains("<testsuite name=\"pnf regress\" tests=\"5\" failures=\"1\" errors=\"0\">"),
        "{xml}"
    );
    assert!(
        xml.contains(
            "name=\"expect.path_length\">\n    <failure message=\"expected in [1, 2], measured 59.9"
        ),
        "{xml}"
    );
    assert_eq!(xml.matches("<testcase ").count(), 5);

    let broken = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/broken/delta-one.toml");
    let output = pnf(&[
        "regress",
        broken.to_str().expect("UTF-8"),
        file.to_str().expect("UTF-8"),
        "--json",
    ]);
    assert_exit(&output, 2, "1 of 2 scenario files are bad input");
    let value: serde_json::Value = serde_json::from_slice(&output.stdout).expect("JSON");
    assert_eq!(value["rows"][0]["check"], "parse");
    assert_eq!(value["rows"][0]["error"], true);
    assert!(value["rows"][0]["measured"]
        .as_str()
        .expect("text")
        .ends_with("delta-one.toml: controller.max_collision_probability: must lie strictly between 0 and 1, got 1"));
    assert_eq!(value["failed"], 2);

    assert_exit(
        &pnf(&["regress", "no/such/folder"]),
        2,
        "error: no/such/folder: no such scenario file or folder",
    );
    let empty = folder.join("empty");
    std::fs::create_dir_all(&empty).expect("mkdir");
    assert_exit(
        &pnf(&["regress", empty.to_str().expect("UTF-8")]),
        2,
        "folder holds no scenario files (*.toml)",
    );
    let _ = std::fs::remove_dir_all(&folder);
}

// `pnf regress --update-golden`: writes the measured digest into [expect]
// (a copy in a temp dir), after which the digest check passes.
#[test]
fn regress_update_golden_writes_the_digest() {
    let folder = tempdir("golden");
    let file = folder.join("golden.toml");
    let original = EMPTY_WORLD;
    std::fs::write(
        &file,
        original.replace("[expect]\n", "[expect]\ndigest = \"0x1\"\n"),
    )
    .expect("write");
    let path = file.to_str().expect("UTF-8");
    let before = pnf(&["regress", path]);
    assert_eq!(before.status.code(), Some(1), "{}", text(&before.stdout));
    assert!(text(&before.stdout).contains("0x0000000000000001"));
    let update = pnf(&["regress", path, "--update-golden"]);
    assert_eq!(update.status.code(), Some(0), "{}", text(&update.stdout));
    let rewritten = std::fs::read_to_string(&file).expect("read");
    let line = rewritten
        .lines()
        .find(|line| line.starts_with("digest = \"0x"))
        .expect("a digest line");
    assert_eq!(line.len(), "digest = \"0x\"".len() + 16, "{line}");
    assert_eq!(
        rewritten.replace(line, "digest = \"0x1\""),
        original.replace("[expect]\n", "[expect]\ndigest = \"0x1\"\n")
    );
    let after = pnf(&["regress", path]);
    assert_eq!(after.status.code(), Some(0), "{}", text(&after.stdout));
    let _ = std::fs::remove_dir_all(&folder);
}

// `pnf plot`: an unsupported extension, a bad resolution and a broken
// scenario are bad input (2); a good SVG plot exits 0 and says where it wrote.
#[test]
fn plot_exit_codes() {
    let folder = tempdir("plot");
    let svg = folder.join("figure.svg");
    let svg_text = svg.to_str().expect("UTF-8");
    assert_exit(
        &pnf(&[
            "plot",
            "scenarios/empty-world.toml",
            "-o",
            folder.join("f.gif").to_str().expect("UTF-8"),
        ]),
        2,
        "f.gif",
    );
    assert_exit(
        &pnf(&[
            "plot",
            "scenarios/empty-world.toml",
            "-o",
            svg_text,
            "--resolution",
            "3",
        ]),
        2,
        "--resolution: must be in 4..=2000, got 3",
    );
    assert_exit(
        &pnf(&["plot", "tests/broken/delta-zero.toml", "-o", svg_text]),
        2,
        "delta-zero.toml: controller.max_collision_probability: must lie strictly between 0 and 1, got 0",
    );
    let output = pnf(&[
        "plot",
        "scenarios/empty-world.toml",
        "-o",
        svg_text,
        "--resolution",
        "20",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    assert!(text(&output.stdout).contains(&format!("wrote {svg_text}")));
    assert!(text(&output.stdout).contains("PNF plan: reached"));
    assert!(
        std::fs::read_to_string(&svg)
            .expect("written")
            .contains("<svg xmlns=\"http://www.w3.org/2000/svg\"")
    );
    let _ = std::fs::remove_dir_all(&folder);
}

// `pnf trials`: zero trials, a malformed shard, a missing merge input and
// a broken scenario are bad input (2); a good study exits 0.
#[test]
fn trials_exit_codes() {
    let folder = tempdir("trials");
    let file = empty_world(&folder, "study.toml");
    let path = file.to_str().expect("UTF-8");
    assert_exit(
        &pnf(&["trials", path, "--trials", "0", "--quiet"]),
        2,
        "--trials: must be at least 1, got 0",
    );
    assert_exit(
        &pnf(&["trials", path, "--trials", "2", "--shard", "5/2", "--quiet"]),
        2,
        "shard: expected I/COUNT with 0 <= I < COUNT, got `5/2`",
    );
    assert_exit(
        &pnf(&["trials", "merge", "no/such.json"]),
        2,
        "no/such.json: cannot read",
    );
    assert_exit(
        &pnf(&[
            "trials",
            "tests/broken/delta-one.toml",
            "--trials",
            "2",
            "--quiet",
        ]),
        2,
        "delta-one.toml: controller.max_collision_probability: must lie strictly between 0 and 1, got 1",
    );
    let output = pnf(&["trials", path, "--trials", "2", "--quiet", "--jobs", "1"]);
    assert_eq!(output.status.code(), Some(0), "{}", text(&output.stderr));
    let _ = std::fs::remove_dir_all(&folder);
}
