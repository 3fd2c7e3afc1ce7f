//! Recording → reading back, with readers that share no code with the
//! writer: `mcap::MessageStream` for the container and the `foxglove`
//! crate's own decoders (or serde_json) for every message.

use foxglove::Decode;
use foxglove::messages::{FrameTransforms, Log, PoseInFrame, PosesInFrame, SceneUpdate};
use pnf_log::frame::*;
use pnf_log::{Recorder, RecorderOptions, topics};
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnf-log-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn run_info() -> RunInfo {
    RunInfo {
        scenario: "synthetic".into(),
        scenario_text: "dimension = 2\n".into(),
        seed: 7,
        controller: "pnf".into(),
        dimension: 2,
        version: env!("CARGO_PKG_VERSION").into(),
        world_radius: 45.0,
        robot_radius: 3.0,
        target: [30.0, 0.0, 0.0],
        obstacles: vec![
            ObstacleInfo {
                radius: 4.0,
                true_position: [10.0, 1.0, 0.0],
            },
            ObstacleInfo {
                radius: 2.0,
                true_position: [20.0, -3.0, 0.0],
            },
        ],
        threshold: "max_collision_probability = 0.1".into(),
    }
}

fn frame(step: usize) -> StepFrame {
    let time = step as f64 * 0.01;
    StepFrame {
        time,
        robot_true: [time, 0.5 * time, 0.0],
        robot_belief: [time + 0.1, 0.5 * time, 0.0],
        robot_std: 4.0,
        robot_covariance: None,
        velocity: [1.0, 0.5, 0.0],
        descent: [0.894_427_191, 0.447_213_595, 0.0],
        // Touching obstacle 0 between steps 300 and 320 (the contact
        // events below).
        touching: vec![(300..320).contains(&step), false],
        obstacles: vec![
            ObstacleFrame {
                // The belief moves once (a fix at step 500), so the belief
                // topic has more than one state.
                belief_mean: [if step >= 500 { 11.5 } else { 10.5 }, 1.0, 0.0],
                belief_std: 6.0,
                belief_covariance: None,
                delta_region_radius: Some(9.0),
                collision_probability: 0.01 * time,
                level: Some(0.1),
            },
            ObstacleFrame {
                belief_mean: [19.0, -3.0, 0.0],
                belief_std: 4.0,
                belief_covariance: None,
                delta_region_radius: None,
                collision_probability: 0.001,
                level: None,
            },
        ],
        threshold: 0.1,
        phi: 0.5,
        gradient_norm: 0.01,
        speed: 1.0,
        distance_to_target: 30.0 - time,
        clearance: 5.0,
        observations: if step % 10 == 0 {
            vec![
                Observation {
                    body: Observed::Robot,
                    position: [time, 0.4 * time, 0.0],
                },
                Observation {
                    body: Observed::Obstacle(1),
                    position: [20.2, -2.9, 0.0],
                },
            ]
        } else {
            Vec::new()
        },
        // A plan every 50 steps, from the believed robot to the target.
        plan: (step % 50 == 0).then(|| vec![[time + 0.1, 0.5 * time, 0.0], [30.0, 0.0, 0.0]]),
    }
}

const STEPS: usize = 1000;

fn write_synthetic(path: &std::path::Path, options: RecorderOptions) -> usize {
    let mut recorder = Recorder::create(path, run_info(), options).expect("create");
    for step in 0..STEPS {
        recorder.record_step(&frame(step)).expect("step");
        if step == 300 {
            let event = ContactEvent {
                time: 3.0,
                obstacle: 0,
                phase: ContactPhase::Began,
                depth: 0.01,
                episode: 1,
                start_time: 3.0,
                at_finish: false,
            };
            recorder.record_contact(&event).expect("contact");
        }
        if step == 320 {
            let event = ContactEvent {
                time: 3.2,
                obstacle: 0,
                phase: ContactPhase::Ended,
                depth: 0.2,
                episode: 1,
                start_time: 3.0,
                at_finish: false,
            };
            recorder.record_contact(&event).expect("contact");
        }
    }
    // + the final scene: robot, beliefs, path, contacts, plan and
    // observations, each its topic's state.
    let written = recorder.message_count() as usize + 6;
    recorder
        .finish(
            Some(&frame(STEPS - 1)),
            &serde_json::json!({"reached": true, "contacts": 1}),
        )
        .expect("finish");
    written
}

/// Guards interop: every message decodes with the foxglove types (or as
/// JSON for the pnf channels), the channel list and schema names are the
/// documented ones, log times are simulation times, and nothing is lost.
#[test]
fn every_message_decodes_with_independent_readers() {
    let dir = temp_dir("roundtrip");
    let path = dir.join("run.mcap");
    let written = write_synthetic(&path, RecorderOptions::default());
    let bytes = std::fs::read(&path).expect("read");
    let mut per_topic = std::collections::BTreeMap::<String, usize>::new();
    let mut max_time = 0u64;
    for message in mcap::MessageStream::new(&bytes).expect("stream") {
        let message = message.expect("message");
        let schema = message
            .channel
            .schema
            .as_ref()
            .expect("schema")
            .name
            .clone();
        let data: &[u8] = &message.data;
        match schema.as_str() {
            "foxglove.SceneUpdate" => {
                let update = SceneUpdate::decode(data).expect("scene");
                // Every scene message carries its topic's state; only the
                // contact highlight may be empty (no contact now), and
                // then it says so by deleting the topic's entities.
                if message.channel.topic == topics::SCENE_CONTACTS {
                    assert_eq!(update.deletions.len(), 1);
                } else {
                    assert!(!update.entities.is_empty(), "{}", message.channel.topic);
                }
            }
            "foxglove.FrameTransforms" => {
                assert_eq!(
                    FrameTransforms::decode(data).expect("tf").transforms.len(),
                    2
                );
            }
            "foxglove.Log" => {
                assert!(
                    Log::decode(data)
                        .expect("log")
                        .message
                        .contains("contact episode 1")
                );
            }
            "foxglove.PosesInFrame" => {
                assert!(!PosesInFrame::decode(data).expect("poses").poses.is_empty());
            }
            "foxglove.PoseInFrame" => {
                assert!(PoseInFrame::decode(data).expect("pose").pose.is_some());
            }
            "pnf.StepMetrics" | "pnf.ContactEvent" => {
                let value: serde_json::Value = serde_json::from_slice(data).expect("json");
                assert!(value.get("time").is_some());
            }
            other => panic!("unexpected schema {other}"),
        }
        max_time = max_time.max(message.log_time);
        *per_topic.entry(message.channel.topic.clone()).or_default() += 1;
    }
    let total: usize = per_topic.values().sum();
    assert_eq!(total, written, "every message written is read back");
    assert_eq!(per_topic[topics::METRICS], STEPS);
    assert_eq!(per_topic[topics::CONTACTS], 2);
    assert_eq!(per_topic[topics::LOG], 2);
    assert_eq!(per_topic[topics::OBSERVATIONS_ROBOT], STEPS / 10);
    // One observation scene per step with observations, one plan per
    // recomputed plan, each + the final one.
    assert_eq!(per_topic[topics::SCENE_OBSERVATIONS], STEPS / 10 + 1);
    assert_eq!(per_topic[topics::SCENE_PLAN], STEPS / 50 + 1);
    // Log time is simulation time: the last step is at 9.99 s.
    assert_eq!(max_time, 9_990_000_000);

    let inspection = pnf_log::inspect(&path).expect("inspect");
    assert!(!inspection.truncated);
    let listed: Vec<(String, String)> = inspection
        .channels
        .iter()
        .map(|c| (c.topic.clone(), c.schema.clone()))
        .collect();
    let expected: Vec<(String, String)> = topics::ALL
        .iter()
        .map(|(t, s)| (t.to_string(), s.to_string()))
        .collect();
    assert_eq!(listed, expected);
    assert_eq!(inspection.metadata["run"]["seed"], "7");
    assert_eq!(inspection.metadata["outcome"]["reached"], "true");
    assert_eq!(inspection.attachments, vec!["synthetic.toml".to_string()]);
    assert_eq!(inspection.contacts.len(), 2);
    assert!((inspection.duration() - 9.99).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

/// Guards "nothing lost": the file a killed process leaves (the bytes on
/// disk, without finish) is complete up to its last flush and reported as
/// such (footer, no summary); a copy cut short inside a chunk is reported
/// as truncated, and every chunk before the cut is still read.
#[test]
fn truncated_file_keeps_flushed_chunks() {
    let dir = temp_dir("truncated");
    let path = dir.join("run.mcap");
    let options = RecorderOptions {
        flush_interval: 0.5,
        ..RecorderOptions::default()
    };
    let mut recorder = Recorder::create(&path, run_info(), options).expect("create");
    for step in 0..=500 {
        recorder.record_step(&frame(step)).expect("step");
    }
    // t = 5.00 s was just flushed (steps 0..=500). Abandon the recorder
    // without finishing, as a SIGKILL would, and look at the bytes on disk.
    let on_disk = std::fs::read(&path).expect("read");
    std::mem::forget(recorder); // no Drop: nothing more is written
    let inspection = pnf_log::inspect_bytes(&path, &on_disk).expect("inspect");
    assert!(!inspection.truncated, "the provisional end is a footer");
    assert!(!inspection.summary && inspection.read_error.is_none());
    assert!(!inspection.has_outcome());
    let metrics = inspection
        .channels
        .iter()
        .find(|c| c.topic == topics::METRICS)
        .expect("metrics")
        .messages;
    assert_eq!(metrics, 501, "every flushed step is readable");
    assert!((inspection.end_time - 5.0).abs() < 1e-9);

    // Cutting the file at three quarters (inside some chunk) loses that
    // chunk and what follows, but nothing before it: the bytes grow about
    // linearly with time, so at least 3/4 of the 501 steps minus one chunk
    // (0.5 s = 50 steps) and a margin of one more must remain.
    let cut = &on_disk[..on_disk.len() * 3 / 4];
    let partial = pnf_log::inspect_bytes(&path, cut).expect("inspect cut");
    assert!(partial.truncated && partial.read_error.is_some());
    let metrics_cut = partial
        .channels
        .iter()
        .find(|c| c.topic == topics::METRICS)
        .expect("metrics")
        .messages;
    assert!(
        (275..501).contains(&metrics_cut),
        "kept all complete chunks: {metrics_cut}"
    );
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

/// Guards "never silently overwritten": creating over an existing file is
/// an error naming it, unless overwrite is asked for.
#[test]
fn existing_file_is_not_overwritten() {
    let dir = temp_dir("exists");
    let path = dir.join("run.mcap");
    std::fs::write(&path, b"precious").expect("write");
    let error =
        Recorder::create(&path, run_info(), RecorderOptions::default()).expect_err("must refuse");
    assert!(error.to_string().contains("already exists"), "{error}");
    assert_eq!(std::fs::read(&path).expect("read"), b"precious");
    let recorder = Recorder::create(
        &path,
        run_info(),
        RecorderOptions {
            overwrite: true,
            ..Default::default()
        },
    );
    recorder
        .expect("overwrite")
        .finish(None, &serde_json::json!({}))
        .expect("finish");
    assert!(pnf_log::inspect(&path).expect("inspect").has_outcome());
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

/// Guards the seek-proof scene (the viewer model of `pnf_log::viewer`):
/// after a seek to any of 41 times spread over the run (and to the end)
/// the panel holds exactly the entities forward playback holds — the same
/// ids on the same topics with the same content — and that includes the
/// static entities sent once at t = 0, the moved belief and the whole path.
#[test]
fn scene_survives_a_seek() {
    let dir = temp_dir("seek");
    let path = dir.join("run.mcap");
    write_synthetic(&path, RecorderOptions::default());
    let bytes = std::fs::read(&path).expect("read");
    let timeline = pnf_log::viewer::SceneTimeline::from_mcap(&path, &bytes).expect("scene");
    let end = timeline.end_time();
    for i in 0..=40u64 {
        let time = end * i / 40;
        let forward = timeline.forward(time);
        let seek = timeline.after_seek(time);
        assert_eq!(
            forward.keys().collect::<Vec<_>>(),
            seek.keys().collect::<Vec<_>>(),
            "entities at {time} ns"
        );
        assert!(forward == seek, "entity content differs at {time} ns");
    }
    let last = timeline.after_seek(end);
    let ids: Vec<&str> = last.keys().map(|(_, id)| id.as_str()).collect();
    for id in [
        "world-boundary",
        "target",
        "obstacle-0-true",
        "obstacle-1-true",
        "obstacle-0-belief",
        "obstacle-1-belief",
        "robot-true",
        "robot-belief",
        "path",
    ] {
        assert!(
            ids.contains(&id),
            "{id} missing after a seek to the end: {ids:?}"
        );
    }
    // The whole path: its last point is the final true position (to f64
    // rounding of the protobuf double), its first the start.
    let path_entity = &last[&(topics::SCENE_PATH.to_string(), "path".to_string())];
    let points = &path_entity.lines[0].points;
    let final_time = (STEPS - 1) as f64 * 0.01;
    let tail = points.last().expect("points");
    assert!((tail.x - final_time).abs() < 1e-12 && (tail.y - 0.5 * final_time).abs() < 1e-12);
    assert_eq!((points[0].x, points[0].y), (0.0, 0.0));
    assert!(points.len() <= pnf_log::recorder_limits::PATH_MAX_POINTS + 1);
}

/// Guards the JSON channels against the viewers' JSON-schema parsers
/// (Lichtblick's and the last open-source Foxglove Studio's reject a
/// `type` array with "Unsupported type"): every schema node uses only
/// `title`, `type` (one string of object/array/number/integer/string/
/// boolean), `properties`, `items`, `required`, `enum` and `description`.
#[test]
fn json_schemas_use_only_constructs_viewers_parse() {
    fn walk(node: &serde_json::Value, at: &str) {
        let object = node
            .as_object()
            .unwrap_or_else(|| panic!("{at}: not an object"));
        for (key, value) in object {
            match key.as_str() {
                "title" | "description" => assert!(value.is_string(), "{at}.{key}"),
                "type" => {
                    let word = value
                        .as_str()
                        .unwrap_or_else(|| panic!("{at}.type must be one string, got {value}"));
                    assert!(
                        ["object", "array", "number", "integer", "string", "boolean"]
                            .contains(&word),
                        "{at}.type = {word}"
                    );
                }
                "properties" => {
                    for (name, child) in value.as_object().expect("properties") {
                        walk(child, &format!("{at}.{name}"));
                    }
                }
                "items" => walk(value, &format!("{at}[]")),
                "required" | "enum" => assert!(value.is_array(), "{at}.{key}"),
                other => panic!("{at}: construct `{other}` is not accepted"),
            }
        }
    }
    for (name, text) in [
        (topics::METRICS_SCHEMA, topics::METRICS_JSON_SCHEMA),
        (topics::CONTACTS_SCHEMA, topics::CONTACTS_JSON_SCHEMA),
    ] {
        let schema: serde_json::Value = serde_json::from_str(text).expect("schema parses");
        walk(&schema, name);
    }
}
