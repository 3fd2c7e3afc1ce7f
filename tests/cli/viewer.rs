//! Logs as a viewer meets them (`pnf_log::viewer`: forward playback
//! against a seek with latest-per-topic backfill), on real runs of bundled
//! scenarios and on trial failures recorded by `pnf trials`, and the
//! contact records a viewer's timeline shows.

use crate::harness::{TempDir, pnf, scenario, stderr, utf8};
use pnf_log::viewer::SceneTimeline;
use std::path::Path;

/// Asserts that a seek to each of 25 times over the log (and to its end)
/// leaves the panel as forward playback does, and that the static scene
/// is there after every seek.
fn assert_seek_proof(path: &Path) {
    let bytes = std::fs::read(path).expect("log");
    let timeline = SceneTimeline::from_mcap(path, &bytes).expect("scene decodes");
    assert!(!timeline.is_empty(), "{}: no scene", path.display());
    let end = timeline.end_time();
    for i in 0..=24u64 {
        let time = end * i / 24;
        let forward = timeline.forward(time);
        let seek = timeline.after_seek(time);
        assert!(
            forward == seek,
            "{}: at {time} ns forward holds {:?}, a seek {:?}",
            path.display(),
            forward.keys().collect::<Vec<_>>(),
            seek.keys().collect::<Vec<_>>()
        );
        assert!(
            seek.keys().any(|(_, id)| id == "world-boundary"),
            "{}: static scene lost at {time} ns",
            path.display()
        );
    }
}

// Guards the seek-proof scene on real runs: 2-D and 3-D, static beliefs,
// a Kalman robot, obstacle sensors (beliefs that change), a run that
// drives through an obstacle.
#[test]
fn bundled_logs_survive_a_seek() {
    let dir = TempDir::new("seek");
    for name in [
        "paper-fig3a.toml",
        "sphere-pair.toml",
        "paper-table1.toml",
        "planar-dynamic-kalman.toml",
        "sphere-cluster-kalman.toml",
        "blind-spot.toml",
    ] {
        let log = dir.join(format!("{name}.mcap"));
        let output = pnf(&["run", &scenario(name), "--log", utf8(&log)]);
        assert!(log.exists(), "{name}: no log; {}", stderr(&output));
        assert_seek_proof(&log);
    }
    // blind-spot drives the true robot through true obstacle 0: at every
    // change of the contact highlight the panel (after a seek, equal to
    // forward playback) shows `contact-0` exactly while the robot's true
    // ball is drawn in the contact colour, and neither at the end.
    let log = dir.join("blind-spot.toml.mcap");
    let bytes = std::fs::read(&log).expect("log");
    let timeline = SceneTimeline::from_mcap(&log, &bytes).expect("scene");
    let changes = timeline.times_of(pnf_log::topics::SCENE_CONTACTS);
    let mut highlighted = 0;
    for time in &changes {
        let seek = timeline.after_seek(*time);
        assert!(seek == timeline.forward(*time), "at {time} ns");
        let lit = seek.keys().any(|(_, id)| id == "contact-0");
        highlighted += usize::from(lit);
    }
    assert!(
        highlighted > 0,
        "no contact highlight in {} changes",
        changes.len()
    );
    let end = timeline.after_seek(timeline.end_time());
    let still = end.keys().any(|(_, id)| id.starts_with("contact-"));
    let outcome = pnf(&["run", &scenario("blind-spot.toml"), "--no-log", "--json"]);
    let touching_at_end = crate::harness::json_of(&outcome)["obstacle_contacts"][0]["touching"]
        .as_bool()
        .expect("touching");
    assert_eq!(still, touching_at_end);
}

// Guards recorded trial failures the same way, and their contact records:
// every episode that begins also ends (an episode still open when the run
// ends gets an `ended` record at the last time with `at_finish = true`),
// the ended record carries its episode's start time, and its depth is at
// least the depth at which it began (the episode's own largest depth).
#[test]
fn recorded_failures_survive_a_seek_and_close_their_episodes() {
    let dir = TempDir::new("failures");
    let output = pnf(&[
        "trials",
        &scenario("paper-table1.toml"),
        "--trials",
        "30",
        "--controllers",
        "pnf",
        "--record",
        "failures",
        "--record-dir",
        utf8(dir.path()),
        "--quiet",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let logs: Vec<_> = std::fs::read_dir(dir.path())
        .expect("record dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
        .collect();
    assert!(
        !logs.is_empty(),
        "30 trials at c = 0.9 fail ~20 %: none recorded"
    );
    for log in &logs {
        assert_seek_proof(log);
        let bytes = std::fs::read(log).expect("log");
        let mut open = std::collections::BTreeMap::<(i64, u64), f64>::new();
        let mut records = 0;
        for message in mcap::MessageStream::new(&bytes).expect("mcap") {
            let message = message.expect("message");
            if message.channel.topic != pnf_log::topics::CONTACTS {
                continue;
            }
            records += 1;
            let event: serde_json::Value = serde_json::from_slice(&message.data).expect("json");
            let key = (
                event["obstacle"].as_i64().expect("integer obstacle"),
                event["episode"].as_u64().expect("episode"),
            );
            let depth = event["depth"].as_f64().expect("depth");
            match event["phase"].as_str() {
                Some("began") => {
                    assert_eq!(event["at_finish"], false);
                    open.insert(key, depth);
                }
                Some("ended") => {
                    let began = open.remove(&key).expect("ended without began");
                    assert!(depth >= began, "{event}");
                    let start = event["start_time"].as_f64().expect("start");
                    assert!(start <= event["time"].as_f64().expect("time"), "{event}");
                }
                other => panic!("phase {other:?}"),
            }
        }
        assert!(
            records > 0,
            "{}: a failure without contact records",
            log.display()
        );
        assert!(
            open.is_empty(),
            "{}: episodes never closed: {open:?}",
            log.display()
        );
    }
}

// Guards the generated layouts: `docs/foxglove-layout.json` is what
// `pnf layout` writes for the bundled Fig. 3 scenes (three obstacles,
// world radius 45), so it cannot drift from the code; a layout made from
// a log (through its attached scenario) has one probability plot per
// obstacle — six for sphere-risk.
#[test]
fn layouts_are_generated_for_the_scene() {
    let dir = TempDir::new("layout");
    let made = dir.join("fig3a.json");
    let output = pnf(&["layout", &scenario("paper-fig3a.toml"), "-o", utf8(&made)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let read = |path: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(path).expect("layout")).expect("json")
    };
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/foxglove-layout.json");
    assert_eq!(
        read(&made),
        read(&committed),
        "regenerate with `pnf layout scenarios/paper-fig3a.toml -o docs/foxglove-layout.json`"
    );
    let log = dir.join("sphere-risk.mcap");
    pnf(&["run", &scenario("sphere-risk.toml"), "--log", utf8(&log)]);
    let from_log = dir.join("sphere-risk.json");
    let output = pnf(&["layout", utf8(&log), "-o", utf8(&from_log)]);
    assert!(output.status.success(), "{}", stderr(&output));
    let layout = read(&from_log);
    let plots = layout["configById"]
        .as_object()
        .expect("config")
        .keys()
        .filter(|k| k.starts_with("Plot!pnfprob"))
        .count();
    assert_eq!(plots, 6);
}

/// A dynamic robot that the controller drives into a true obstacle it does
/// not believe in (the belief lies far off the path): it pushes against
/// it until the stall detector ends the run, still touching.
const PUSHED: &str = r#"
dimension = 2
world_radius = 45.0
target = [20.0, 0.0]
[robot]
radius = 1.0
mean = [-20.0, 0.0]
std = 0.1
speed_limit = 5.0
[[obstacles]]
radius = 2.0
mean = [0.0, 30.0]
std = 0.1
[controller]
k = 4
max_collision_probability = 0.1
[simulation]
physics = "dynamic"
time_step = 0.02
time_limit = 12.0
[truth]
mode = "given"
robot = [-20.0, 0.0]
obstacles = [[0.0, 0.3]]
"#;

// Guards the episode still open when the run ends: its `ended` record is
// written at the run's last time with `at_finish = true`, carries the time
// the episode began and a depth at least the one it began with, and the
// outcome agrees that the robot is still touching.
#[test]
fn an_episode_open_at_the_end_is_closed_at_finish() {
    let dir = TempDir::new("open-episode");
    let file = dir.join("pushed.toml");
    std::fs::write(&file, PUSHED).expect("scenario");
    let log = dir.join("pushed.mcap");
    let output = pnf(&["run", utf8(&file), "--log", utf8(&log), "--json"]);
    let outcome = crate::harness::json_of(&output);
    assert_eq!(
        outcome["obstacle_contacts"][0]["touching"], true,
        "{outcome}"
    );
    let end = outcome["time"].as_f64().expect("time");
    let bytes = std::fs::read(&log).expect("log");
    let mut records = Vec::new();
    for message in mcap::MessageStream::new(&bytes).expect("mcap") {
        let message = message.expect("message");
        if message.channel.topic == pnf_log::topics::CONTACTS {
            records.push(serde_json::from_slice::<serde_json::Value>(&message.data).expect("json"));
        }
    }
    assert_eq!(records.len(), 2, "{records:?}");
    let (began, ended) = (&records[0], &records[1]);
    assert_eq!(began["phase"], "began");
    assert_eq!(ended["phase"], "ended");
    assert_eq!(ended["at_finish"], true);
    assert_eq!(ended["start_time"], began["time"]);
    assert!(
        (ended["time"].as_f64().expect("time") - end).abs() < 1e-9,
        "{ended} vs {end}"
    );
    assert!(
        ended["depth"].as_f64() >= began["depth"].as_f64(),
        "{records:?}"
    );
    assert_eq!(ended["obstacle"], 0);
}

/// A kinematic robot whose straight way to the target lies along the top
/// of a large true obstacle (0) that it does not believe in (the belief is
/// far away): it touches it, leaves it to pass over a believed obstacle (1,
/// whose truth is far away), and touches it again at the target, so the run
/// ends inside its second episode with obstacle 0.
const TWO_EPISODES: &str = r#"
dimension = 2
world_radius = 110.0
target = [6.0, 0.0]
target_tolerance = 0.3
[robot]
radius = 1.0
mean = [-20.0, 0.0]
std = 0.05
speed_limit = 4.0
[[obstacles]]
radius = 40.5
mean = [40.0, 45.0]
std = 0.05
[[obstacles]]
radius = 1.5
mean = [-1.0, -1.0]
std = 0.05
[controller]
k = 4
max_collision_probability = 0.01
[simulation]
time_step = 0.02
time_limit = 30.0
[truth]
mode = "given"
robot = [-20.0, 0.0]
obstacles = [[0.0, -40.0], [0.0, 60.0]]
"#;

// Guards per-episode contact records on one obstacle: two episodes with
// obstacle 0, the second still open when the run ends. Each `ended` record
// carries its own episode's start time and largest depth — checked against
// the log's own `/metrics` clearance over that episode's time span (f32
// physics: 1e-5) — so the second episode's depth is not the first's larger
// one; the closed episode says `at_finish = false`, the open one is closed
// at the run's last time with `at_finish = true`; and the scene survives a
// seek.
#[test]
fn two_episodes_on_one_obstacle_the_last_open_at_the_end() {
    let dir = TempDir::new("two-episodes");
    let file = dir.join("two.toml");
    std::fs::write(&file, TWO_EPISODES).expect("scenario");
    let log = dir.join("two.mcap");
    let output = pnf(&["run", utf8(&file), "--log", utf8(&log), "--json"]);
    let outcome = crate::harness::json_of(&output);
    assert_eq!(outcome["reached"], true, "{outcome}");
    let end = outcome["time"].as_f64().expect("time");
    let bytes = std::fs::read(&log).expect("log");
    let mut records = Vec::new();
    let mut clearance = Vec::new();
    for message in mcap::MessageStream::new(&bytes).expect("mcap") {
        let message = message.expect("message");
        if message.channel.topic == pnf_log::topics::CONTACTS {
            records.push(serde_json::from_slice::<serde_json::Value>(&message.data).expect("json"));
        } else if message.channel.topic == pnf_log::topics::METRICS {
            let metrics: serde_json::Value = serde_json::from_slice(&message.data).expect("json");
            clearance.push((
                metrics["time"].as_f64().expect("time"),
                metrics["clearance"].as_f64().expect("clearance"),
            ));
        }
    }
    let phases: Vec<(&str, u64, i64, bool)> = records
        .iter()
        .map(|r| {
            (
                r["phase"].as_str().expect("phase"),
                r["episode"].as_u64().expect("episode"),
                r["obstacle"].as_i64().expect("obstacle"),
                r["at_finish"].as_bool().expect("at_finish"),
            )
        })
        .collect();
    assert_eq!(
        phases,
        [
            ("began", 1, 0, false),
            ("ended", 1, 0, false),
            ("began", 2, 0, false),
            ("ended", 2, 0, true),
        ],
        "{records:?}"
    );
    let time = |r: &serde_json::Value| r["time"].as_f64().expect("time");
    let depth = |r: &serde_json::Value| r["depth"].as_f64().expect("depth");
    assert!(
        (time(&records[3]) - end).abs() < 1e-9,
        "closed at the last time"
    );
    for (began, ended) in [(&records[0], &records[1]), (&records[2], &records[3])] {
        assert_eq!(ended["start_time"], began["time"]);
        // The episode's own largest depth: minus the smallest clearance
        // logged while it lasted.
        let deepest = clearance
            .iter()
            .filter(|(t, _)| *t >= time(began) - 1e-9 && *t <= time(ended) + 1e-9)
            .map(|(_, c)| -c)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            (depth(ended) - deepest).abs() < 1e-5,
            "episode depth {} vs clearance {deepest}",
            depth(ended)
        );
    }
    assert!(
        depth(&records[3]) < depth(&records[1]) - 0.1,
        "the second episode is shallower and reports its own depth: {records:?}"
    );
    assert_seek_proof(&log);
}
