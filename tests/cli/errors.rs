//! Exit codes and error messages of every subcommand (`src/main.rs`: 0 ok,
//! 1 an expectation failed, 2 bad input or usage). Each test names the
//! condition, the code and the text the user sees; nothing is written into
//! the repository (logs and reports go to temp dirs or are disabled).

use crate::harness::{
    EMPTY_WORLD, TempDir, assert_exit, empty_world, failing_scenario, json_of, pnf, pnf_with_stdin,
    stderr, stdout, utf8,
};

// Guards the usage errors that go through clap: exit 2 with its usage
// text; --help lists every command and --version prints the package
// version, both exit 0.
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
        assert!(stdout(&help).contains(command), "help lacks {command}");
    }
    let version = pnf(&["--version"]);
    assert_eq!(version.status.code(), Some(0));
    assert_eq!(
        stdout(&version).trim(),
        format!("pnf {}", env!("CARGO_PKG_VERSION"))
    );
}

// Guards `pnf run`'s exit codes: a missing file is bad input (2); a failed
// expectation is 1 and the outcome line says which; an existing log is
// refused without --force and left untouched.
#[test]
fn run_exit_codes() {
    assert_exit(
        &pnf(&["run", "no/such.toml", "--no-log"]),
        2,
        "error: no/such.toml: cannot read the scenario file: No such file or directory",
    );
    let folder = TempDir::new("errors-run");
    let file = failing_scenario(folder.path());
    let output = pnf(&["run", utf8(&file), "--no-log"]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    assert!(
        stdout(&output).contains("FAILED expect.path_length: expected in [1, 2], got 59.9"),
        "{}",
        stdout(&output)
    );
    let log = folder.join("existing.mcap");
    std::fs::write(&log, b"keep me").expect("write");
    assert_exit(
        &pnf(&["run", "scenarios/empty-world.toml", "--log", utf8(&log)]),
        2,
        "log file already exists (use --force to overwrite, or --log PATH / --no-log)",
    );
    assert_eq!(std::fs::read(&log).expect("still there"), b"keep me");
}

// Guards `pnf inspect`'s bad input: a missing file and a file that is not
// MCAP exit 2 naming the file, without a panic.
#[test]
fn inspect_exit_codes() {
    assert_exit(&pnf(&["inspect", "no/such.mcap"]), 2, "no/such.mcap");
    let folder = TempDir::new("errors-inspect");
    let file = folder.join("garbage.mcap");
    std::fs::write(&file, b"this is not an MCAP file at all").expect("write");
    let output = pnf(&["inspect", utf8(&file), "--json"]);
    assert!(!stderr(&output).contains("panicked"), "{}", stderr(&output));
    assert_exit(&output, 2, "garbage.mcap");
}

// Guards `pnf probability`'s bad input: a malformed row exits 2 naming the
// line.
#[test]
fn probability_exit_codes() {
    let output = pnf_with_stdin(
        &["probability"],
        "dim,distance,radius,variance\n2,1,1,1\n2,x,1,1\n",
    );
    assert_exit(&output, 2, "line 3");
}

// Guards `pnf regress`'s exit codes, table and JUnit report: all pass → 0;
// a failed check → 1 with a FAIL row and a JUnit <failure> carrying
// expected and measured; a broken scenario → a failing `parse` row, exit 2;
// a missing path or an empty folder → 2.
#[test]
fn regress_exit_codes_table_and_junit() {
    let folder = TempDir::new("errors-regress");
    let good = empty_world(folder.path(), "good.toml");
    let pass = pnf(&["regress", utf8(&good)]);
    assert_eq!(pass.status.code(), Some(0), "{}", stderr(&pass));
    assert!(
        stdout(&pass).contains("1 scenarios, 5 checks: 5 passed, 0 failed (0 bad input)"),
        "{}",
        stdout(&pass)
    );
    let file = failing_scenario(folder.path());
    let junit = folder.join("report.xml");
    let output = pnf(&["regress", utf8(&file), "--junit", utf8(&junit)]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let stdout = stdout(&output);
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

    let output = pnf(&[
        "regress",
        "tests/broken/delta-one.toml",
        utf8(&file),
        "--json",
    ]);
    assert_exit(&output, 2, "1 of 2 scenario files are bad input");
    let value = json_of(&output);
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
        &pnf(&["regress", utf8(&empty)]),
        2,
        "folder holds no scenario files (*.toml)",
    );
}

// Guards `pnf regress --update-golden`: it writes the measured digest into
// [expect] (of a copy in a temp dir), touching only the digest line, after
// which the digest check passes.
#[test]
fn regress_update_golden_writes_the_digest() {
    let folder = TempDir::new("errors-golden");
    let file = folder.join("golden.toml");
    let original = EMPTY_WORLD;
    std::fs::write(
        &file,
        original.replace("[expect]\n", "[expect]\ndigest = \"0x1\"\n"),
    )
    .expect("write");
    let path = utf8(&file);
    let before = pnf(&["regress", path]);
    assert_eq!(before.status.code(), Some(1), "{}", stdout(&before));
    assert!(stdout(&before).contains("0x0000000000000001"));
    let update = pnf(&["regress", path, "--update-golden"]);
    assert_eq!(update.status.code(), Some(0), "{}", stdout(&update));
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
    assert_eq!(after.status.code(), Some(0), "{}", stdout(&after));
}

// Guards `pnf plot`'s exit codes: an unsupported extension, a bad
// resolution and a broken scenario are bad input (2); a good SVG plot
// exits 0 and says where it wrote.
#[test]
fn plot_exit_codes() {
    let folder = TempDir::new("errors-plot");
    let svg = folder.join("figure.svg");
    let svg_text = utf8(&svg);
    assert_exit(
        &pnf(&[
            "plot",
            "scenarios/empty-world.toml",
            "-o",
            utf8(&folder.join("f.gif")),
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
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert!(stdout(&output).contains(&format!("wrote {svg_text}")));
    assert!(stdout(&output).contains("PNF plan: reached"));
    assert!(
        std::fs::read_to_string(&svg)
            .expect("written")
            .contains("<svg xmlns=\"http://www.w3.org/2000/svg\"")
    );
}

// Guards `pnf trials`'s exit codes: zero trials, a malformed shard, a
// missing merge input and a broken scenario are bad input (2); a good
// study exits 0.
#[test]
fn trials_exit_codes() {
    let folder = TempDir::new("errors-trials");
    let file = empty_world(folder.path(), "study.toml");
    let path = utf8(&file);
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
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
}

// Guards "validate outputs before work starts": an output in a folder that
// does not exist (or that is a folder) is refused at once with exit 2 and
// a message naming it — before, `--plot /missing/x.svg` failed only after
// the whole study had run.
#[test]
fn unwritable_outputs_are_refused_before_any_work() {
    let table1 = crate::harness::scenario("paper-table1.toml");
    let dir = crate::harness::TempDir::new("outputs");
    let folder = crate::harness::utf8(dir.path()).to_string();
    for (args, part) in [
        (
            vec![
                "trials",
                &table1,
                "--trials",
                "100000",
                "--plot",
                "/missing/x.svg",
            ],
            "the folder /missing does not exist",
        ),
        (
            vec![
                "trials",
                &table1,
                "--trials",
                "100000",
                "--csv",
                "/missing/x.csv",
            ],
            "the folder /missing does not exist",
        ),
        (
            vec!["trials", &table1, "--trials", "100000", "--csv", &folder],
            "it is a directory",
        ),
        (
            vec![
                "frontier",
                &table1,
                "--levels",
                "0.1",
                "--trials",
                "100000",
                "--plot",
                "/missing/f.png",
            ],
            "the folder /missing does not exist",
        ),
        (
            vec!["regress", &table1, "--junit", "/missing/j.xml"],
            "the folder /missing does not exist",
        ),
    ] {
        let started = std::time::Instant::now();
        let output = crate::harness::pnf(&args);
        assert_eq!(output.status.code(), Some(2), "{args:?}");
        assert!(
            crate::harness::stderr(&output).contains(part),
            "{args:?}: {}",
            crate::harness::stderr(&output)
        );
        // 10⁵ trials take minutes; a refusal before work takes well under
        // the 30 s allowed here even on a loaded machine.
        assert!(
            started.elapsed().as_secs() < 30,
            "{args:?} ran before refusing"
        );
    }
}

/// A no-obstacle scene at `world_radius` with speed `speed` and step `dt`,
/// start and target at ±0.4 world radii.
fn large_world(folder: &TempDir, world_radius: f64, speed: f64, dt: f64, limit: f64) -> String {
    let reach = 0.4 * world_radius;
    let text = format!(
        r#"dimension = 2
world_radius = {world_radius:?}
target = [{reach:?}, 0.0]
target_tolerance = 0.5
[robot]
radius = 3.0
mean = [-{reach:?}, 0.0]
std = 1.0
speed_limit = {speed:?}
[controller]
k = 5
max_collision_probability = 0.1
[simulation]
time_step = {dt:?}
time_limit = {limit:?}
"#
    );
    let file = folder.join(format!("world-{world_radius}-{speed}.toml"));
    std::fs::write(&file, text).expect("writable temp dir");
    utf8(&file).to_string()
}

// Guards the f32 resolution bound (docs/math.md §10): the issue's scales,
// world_radius 1e6 at speed 5 (stalled at 2 s), 1e5 at speed 1 (never
// moved) and 1e5 at speed 5 (arrived faster than its speed limit), have
// per-step displacements 0.1 or 0.02 below 2^6·ulp_f32(ρ_0) (4 and 0.5):
// exit 2 with file, field, value and both quantities named. Before, all
// three ran (exit 0 or 1).
#[test]
fn steps_below_f32_resolution_at_the_world_scale_exit_2() {
    let dir = TempDir::new("f32-scale");
    for (world, speed, needed) in [(1e6, 5.0, "4"), (1e5, 1.0, "0.5"), (1e5, 5.0, "0.5")] {
        let file = large_world(&dir, world, speed, 0.02, 60.0);
        let output = pnf(&["run", &file, "--no-log"]);
        assert_exit(&output, 2, &format!("{file}: robot.speed_limit: "));
        let message = stderr(&output);
        for part in [
            "robot.speed_limit × simulation.time_step".to_string(),
            format!("= {} ", speed * 0.02),
            format!("world_radius = {world}"),
            format!("= {needed})"),
            format!("got {speed}"),
        ] {
            assert!(message.contains(&part), "{part:?} not in {message}");
        }
    }
}

// Guards the other side of the bound: 1e5 at speed 25 and dt 0.02 is a
// step of 0.5, exactly 2^6·ulp_f32(1e5): the run validates, reaches, and
// its mean speed path_length/time is at most the speed limit times
// 1 + 2^-7 (the bound's relative rounding) and at least 99 % of it (the
// run is at full speed but for the last approach).
#[test]
fn steps_just_resolved_at_a_large_scale_reach_within_the_speed_limit() {
    let dir = TempDir::new("f32-scale-ok");
    let file = large_world(&dir, 1e5, 25.0, 0.02, 3300.0);
    let output = pnf(&["run", &file, "--no-log", "--json"]);
    assert_exit(&output, 0, "");
    let outcome = json_of(&output);
    assert_eq!(outcome["termination"], "reached");
    let length = outcome["path_length"].as_f64().expect("number");
    let time = outcome["time"].as_f64().expect("number");
    let speed = length / time;
    assert!(speed <= 25.0 * (1.0 + 1.0 / 128.0), "mean speed {speed}");
    assert!(speed >= 25.0 * 0.99, "mean speed {speed}");
    assert!((length - 8e4).abs() < 0.02 * 8e4, "path length {length}");
}
