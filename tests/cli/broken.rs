//! Bad input as a new user writes it: every `tests/broken/NAME.toml` must
//! make `pnf run tests/broken/NAME.toml --no-log` exit with code 2, write
//! nothing to stdout, never panic, and print on stderr exactly the message
//! of its insta snapshot `snapshots/cli__broken__NAME.snap` (the file name,
//! the field path, the value and what was expected, as the user sees them).
//! `build.rs` generates one test per file (`delta-one.toml` becomes
//! `broken::delta_one`), so adding a broken file adds a test.
//!
//! Snapshots (insta's default `INSTA_UPDATE=auto`): under CI (`CI` set to
//! anything but `false`, `0` or empty) a missing or different snapshot
//! fails the test and nothing is written; elsewhere it fails too and insta
//! writes the message as `snapshots/cli__broken__NAME.snap.new` next to it.
//! To accept new or changed messages, review the diff and rename the
//! `.snap.new` files, or run `cargo insta review` (cargo-insta), or
//! `INSTA_UPDATE=always cargo test --test cli broken::` (writes them in
//! place); then commit the `.snap` files.
//!
//! Also: a 10 MB file is rejected quickly, an empty obstacle list
//! is a valid scene that runs, and the admissibility conditions (overlapping
//! Δ-regions, a start inside a Δ-region) that `pnf-sim` rejects through
//! `pnf_core::convergence` are checked there too.

use crate::harness::{ROOT, TempDir, pnf, stderr, stdout, utf8};
use nalgebra::Vector2;
use pnf_core::convergence::{AdmissibilityIssue, admissibility};
use pnf_core::field::{ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::threshold::Threshold;
use std::path::Path;
use std::process::Output;

fn pnf_run(file: &str) -> Output {
    pnf(&["run", file, "--no-log"])
}

/// Runs `pnf run tests/broken/NAME.toml --no-log` (from the repository
/// root, so the message names the file by that relative path) and checks
/// exit 2, no panic, nothing on stdout, and stderr against the snapshot
/// `NAME`.
fn check_broken(name: &str) {
    let file = format!("tests/broken/{name}.toml");
    let output = pnf_run(&file);
    let stderr = stderr(&output);
    assert_eq!(
        output.status.code(),
        Some(2),
        "{file}: exit, stderr:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{file}: panicked:\n{stderr}");
    assert!(
        output.stdout.is_empty(),
        "{file}: wrote to stdout on bad input:\n{}",
        stdout(&output)
    );
    assert!(
        stderr.contains(&file),
        "{file}: stderr does not name the file:\n{stderr}"
    );
    insta::assert_snapshot!(name, stderr);
}

include!(concat!(env!("OUT_DIR"), "/broken_tests.rs"));

/// The `NAME`s of `folder/NAME.EXT`, sorted.
fn stems(folder: &Path, ext: &str) -> Vec<String> {
    let mut stems: Vec<String> = std::fs::read_dir(folder)
        .unwrap_or_else(|error| panic!("{}: {error}", folder.display()))
        .map(|entry| entry.expect("readable entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == ext))
        .filter_map(|path| Some(path.file_stem()?.to_str()?.to_string()))
        .collect();
    stems.sort();
    stems
}

// Guards the corpus itself: at least 30 broken files, and every snapshot
// of this module belongs to a broken file that still exists (deleting or
// renaming a file must take its snapshot along, or it would rot unseen).
#[test]
fn every_snapshot_has_its_broken_file() {
    let root = Path::new(ROOT);
    let files = stems(&root.join("tests/broken"), "toml");
    assert!(files.len() >= 30, "only {} broken scenarios", files.len());
    let orphans: Vec<String> = stems(&root.join("tests/cli/snapshots"), "snap")
        .into_iter()
        .filter_map(|stem| Some(stem.strip_prefix("cli__broken__")?.to_string()))
        .filter(|name| !files.contains(name))
        .collect();
    assert!(
        orphans.is_empty(),
        "snapshots without a tests/broken file: {orphans:?}"
    );
}

fn valid_scenario(obstacles: &str) -> String {
    format!(
        "dimension = 2\nworld_radius = 45.0\ntarget = [20.0, 0.0]\n{obstacles}\n\
         [robot]\nradius = 3.0\nmean = [-20.0, 0.0]\nstd = 1.0\nspeed_limit = 8.0\n\
         [controller]\nk = 4\nmax_collision_probability = 0.1\n"
    )
}

// Guards the size path: a 10 MB file whose last line is an unterminated
// 10 MB string is rejected with exit 2 in well under the test timeout,
// with the line number. (The message currently echoes the whole 10 MB
// line back; bounding that is the validator's job: reported, not asserted.)
#[test]
fn ten_megabyte_file_is_rejected_quickly() {
    let folder = TempDir::new("broken-ten-mb");
    let file = folder.join("huge.toml");
    let mut text = valid_scenario("");
    text.push_str("description = \"");
    text.push_str(&"x".repeat(10 * 1024 * 1024));
    std::fs::write(&file, &text).expect("writable temp dir");
    let started = std::time::Instant::now();
    let output = pnf_run(utf8(&file));
    let stderr = stderr(&output);
    let head: String = stderr.chars().take(300).collect();
    assert_eq!(output.status.code(), Some(2), "{head}");
    assert!(
        started.elapsed().as_secs() < 30,
        "took {:?}",
        started.elapsed()
    );
    assert!(
        stderr.contains("huge.toml:13:10485776: TOML syntax error"),
        "{head}"
    );
    assert!(!stderr.contains("panicked"));
}

// Guards that "no obstacles" is a scene, not an error: `obstacles = []`
// runs to the target with exit 0 and no clearance to report.
#[test]
fn empty_obstacle_list_is_a_valid_scene_that_runs() {
    let folder = TempDir::new("broken-empty-obstacles");
    let file = folder.join("empty.toml");
    std::fs::write(&file, valid_scenario("obstacles = []")).expect("writable temp dir");
    let output = pnf_run(utf8(&file));
    let stdout = stdout(&output);
    assert_eq!(output.status.code(), Some(0), "{stdout}{}", stderr(&output));
    assert!(
        stdout.contains("empty: reached the target with pnf (seed 0, k = 4)"),
        "{stdout}"
    );
    assert!(stdout.contains("contacts 0, min clearance n/a"), "{stdout}");
}

fn scene(obstacles: &[([f64; 2], f64)]) -> Scene<2> {
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 1.0,
        },
        obstacles: obstacles
            .iter()
            .map(|&(mean, radius)| ObstacleBelief {
                mean: Vector2::from(mean),
                radius,
                std: 1.0,
            })
            .collect(),
        target: Vector2::new(20.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 4.0,
    }
}

// Guards the core check behind the simulator's admissibility rejection
// (tests/broken/overlapping-delta-regions.toml and start-in-delta-region.toml
// exercise it end to end): two obstacles 3.6 apart with radius 4 have
// overlapping Δ-regions, and a start at [-2, 8] lies in obstacle 0's
// Δ-region. pnf_core reports each.
#[test]
fn core_admissibility_catches_what_the_validator_lets_through() {
    let overlapping =
        PnfField::new(&scene(&[([0.0, 10.0], 4.0), ([3.0, 12.0], 4.0)])).expect("the field builds");
    let report =
        admissibility(&overlapping, &Vector2::new(-20.0, 0.0)).expect("admissibility runs");
    assert!(
        report.issues.contains(&AdmissibilityIssue::RegionsOverlap {
            first: 0,
            second: 1
        }),
        "{:?}",
        report.issues
    );

    let single = PnfField::new(&scene(&[([0.0, 10.0], 4.0)])).expect("the field builds");
    let report = admissibility(&single, &Vector2::new(-2.0, 8.0)).expect("admissibility runs");
    assert_eq!(
        report.issues,
        vec![AdmissibilityIssue::StartInRegion { obstacle: 0 }]
    );
    let report = admissibility(&single, &Vector2::new(-20.0, 0.0)).expect("admissibility runs");
    assert!(report.is_admissible(), "{:?}", report.issues);
}
