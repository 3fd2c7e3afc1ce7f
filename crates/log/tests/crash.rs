//! What a killed recorder leaves on disk: copies of the file's bytes taken
//! after every step of a run, without `finish` and without drop (as SIGKILL
//! leaves the file), read back by the mcap crate's `LinearReader` with its
//! default, strict options (start and end magic, whole records, nothing
//! after the end magic) and chunk CRC validation.

use mcap::records::Record;
use mcap::sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions};
use pnf_log::frame::*;
use pnf_log::{Recorder, RecorderOptions};
use std::path::PathBuf;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnf-log-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn run_info() -> RunInfo {
    RunInfo {
        scenario: "crash".into(),
        scenario_text: "dimension = 2\n".into(),
        seed: 3,
        controller: "pnf".into(),
        dimension: 2,
        version: env!("CARGO_PKG_VERSION").into(),
        world_radius: 45.0,
        robot_radius: 1.0,
        target: [30.0, 0.0, 0.0],
        obstacles: vec![ObstacleInfo {
            radius: 2.0,
            true_position: [10.0, 1.0, 0.0],
        }],
        threshold: "threshold.max_collision_probability = 0.1".into(),
    }
}

fn frame(step: usize) -> StepFrame {
    let time = step as f64 * 0.01;
    StepFrame {
        time,
        robot_true: [time, 0.3 * time, 0.0],
        robot_belief: [time + 0.1, 0.3 * time, 0.0],
        robot_std: 0.5,
        robot_covariance: None,
        velocity: [1.0, 0.3, 0.0],
        descent: [0.957_826_285, 0.287_347_886, 0.0],
        touching: vec![(200..230).contains(&step)],
        obstacles: vec![ObstacleFrame {
            // The belief moves every second: the belief topic changes too.
            belief_mean: [10.0 + (step / 100) as f64 * 0.1, 1.0, 0.0],
            belief_std: 1.0,
            belief_covariance: None,
            delta_region_radius: Some(4.0),
            collision_probability: 0.001 * time,
            level: Some(0.1),
        }],
        threshold: 0.1,
        phi: 0.5,
        gradient_norm: 0.01,
        speed: 1.0,
        distance_to_target: 30.0 - time,
        clearance: 5.0,
        observations: vec![Observation {
            body: Observed::Robot,
            position: [time, 0.29 * time, 0.0],
        }],
        plan: None,
    }
}

/// What the strict reader found in a file.
#[derive(Debug)]
struct Read {
    messages: u64,
    /// The footer's summary start (0: no summary).
    summary_start: u64,
}

/// Reads `bytes` front to back with `LinearReader` (default options, plus
/// chunk CRCs checked and nothing allowed after the end magic); any error
/// — a half record, a placeholder length, a missing end — is returned.
fn read_strictly(bytes: &[u8]) -> Result<Read, mcap::McapError> {
    let options = LinearReaderOptions::default()
        .with_validate_chunk_crcs(true)
        .with_check_finishes_after_end_magic(true);
    let mut reader = LinearReader::new_with_options(options);
    let mut at = 0;
    let mut read = Read {
        messages: 0,
        summary_start: u64::MAX,
    };
    while let Some(event) = reader.next_event() {
        match event? {
            LinearReadEvent::ReadRequest(wanted) => {
                let n = wanted.min(bytes.len() - at);
                reader.insert(n).copy_from_slice(&bytes[at..at + n]);
                reader.notify_read(n);
                at += n;
            }
            LinearReadEvent::Record { opcode, data } => match mcap::parse_record(opcode, data)? {
                Record::Message { .. } => read.messages += 1,
                Record::Footer(footer) => read.summary_start = footer.summary_start,
                _ => {}
            },
        }
    }
    Ok(read)
}

/// Chunks in `bytes`, counted by walking the top-level records (the
/// strict reader above opens chunks instead of yielding them).
fn count_chunks(bytes: &[u8]) -> u64 {
    let options = LinearReaderOptions::default().with_emit_chunks(true);
    let mut reader = LinearReader::new_with_options(options);
    let (mut at, mut chunks) = (0, 0);
    while let Some(event) = reader.next_event() {
        match event.expect("readable") {
            LinearReadEvent::ReadRequest(wanted) => {
                let n = wanted.min(bytes.len() - at);
                reader.insert(n).copy_from_slice(&bytes[at..at + n]);
                reader.notify_read(n);
                at += n;
            }
            LinearReadEvent::Record { opcode, .. } => {
                chunks += u64::from(opcode == mcap::records::op::CHUNK);
            }
        }
    }
    chunks
}

// Guards "a killed run's log opens in strict readers and loses nothing
// flushed": after every one of 601 steps (6 simulated seconds, a flush
// every 0.5 s, chunks of 4 KiB closed by size in between), the bytes on
// disk are a complete MCAP file for the default-options LinearReader (no
// error, no placeholder chunk, a footer with no summary) holding exactly
// the messages written up to the last flush — counted exactly, no
// tolerance — and they change only when the recorder flushes. At the end,
// `finish` replaces the provisional end with the summary and every message
// written is read.
#[test]
fn every_mid_run_copy_is_a_complete_file_up_to_the_last_flush() {
    let dir = temp_dir("crash");
    let path = dir.join("run.mcap");
    let options = RecorderOptions {
        flush_interval: 0.5,
        chunk_size: 4096,
        ..RecorderOptions::default()
    };
    let mut recorder = Recorder::create(&path, run_info(), options).expect("create");
    // `create` flushes: metadata, scenario and the static scene are on disk.
    let mut on_disk = std::fs::read(&path).expect("read");
    let mut flushed = recorder.message_count();
    assert_eq!(flushed, 1, "the static scene");
    let mut commits = 0;
    // The recorder's documented flush rule, to know when the disk may change.
    let mut last_flush = 0.0;
    for step in 0..=600 {
        let time = frame(step).time;
        recorder.record_step(&frame(step)).expect("step");
        let flush_due = time - last_flush >= 0.5;
        if flush_due {
            last_flush = time;
        }
        let contact = step == 200 || step == 230;
        if contact {
            let event = ContactEvent {
                time,
                obstacle: 0,
                phase: if step == 200 {
                    ContactPhase::Began
                } else {
                    ContactPhase::Ended
                },
                depth: 0.01,
                episode: 1,
                start_time: 2.0,
                at_finish: false,
            };
            recorder.record_contact(&event).expect("contact");
        }
        let copy = std::fs::read(&path).expect("read");
        assert_eq!(
            copy != on_disk,
            flush_due,
            "the file changes exactly at flushes (step {step})"
        );
        if !flush_due {
            continue;
        }
        commits += 1;
        let read = read_strictly(&copy)
            .unwrap_or_else(|error| panic!("copy after step {step} is not whole: {error}"));
        assert_eq!(read.summary_start, 0, "provisional end: no summary");
        // The flush ends record_step; a contact's two messages follow it.
        let expected = recorder.message_count() - if contact { 2 } else { 0 };
        assert_eq!(read.messages, expected, "after step {step}");
        assert!(read.messages > flushed);
        let inspection = pnf_log::inspect_bytes(&path, &copy).expect("inspect");
        assert_eq!(inspection.messages, read.messages);
        assert!(!inspection.truncated && !inspection.summary);
        assert!(inspection.metadata.contains_key("run") && !inspection.has_outcome());
        flushed = read.messages;
        on_disk = copy;
    }
    // One flush per 0.5 simulated seconds of the 6 s run: t = 0.5 … 6.0
    // (the first at step 50; step 0 is 0 s after the create flush).
    assert_eq!(commits, 12, "one commit per flush");
    // Chunks closed by size between flushes reached the disk too.
    assert!(
        count_chunks(&on_disk) > 2 * commits,
        "{} chunks",
        count_chunks(&on_disk)
    );
    let written = recorder.message_count();
    recorder
        .finish(Some(&frame(600)), &serde_json::json!({"reached": false}))
        .expect("finish");
    let finished = std::fs::read(&path).expect("read");
    let read = read_strictly(&finished).expect("finished file");
    assert!(read.summary_start > 0, "a finished file has a summary");
    // finish adds the forced final scene: robot, beliefs, path, contacts,
    // plan and observations.
    assert_eq!(read.messages, written + 6);
    let summary = mcap::Summary::read(&finished)
        .expect("summary")
        .expect("present");
    let stats = summary.stats.expect("statistics");
    assert_eq!(stats.message_count, read.messages);
    assert_eq!(u64::from(stats.chunk_count), count_chunks(&finished));
    let inspection = pnf_log::inspect(&path).expect("inspect");
    assert!(!inspection.truncated && inspection.summary && inspection.has_outcome());
    std::fs::remove_dir_all(&dir).expect("cleanup");
}

// Guards "dropping finalises": a recorder dropped without finish (an error
// path unwinding) still leaves a finished file with a summary, readable by
// the strict reader, holding every message written.
#[test]
fn a_dropped_recorder_leaves_a_finished_file() {
    let dir = temp_dir("crash-drop");
    let path = dir.join("run.mcap");
    let mut recorder =
        Recorder::create(&path, run_info(), RecorderOptions::default()).expect("create");
    for step in 0..120 {
        recorder.record_step(&frame(step)).expect("step");
    }
    let written = recorder.message_count();
    drop(recorder);
    let read = read_strictly(&std::fs::read(&path).expect("read")).expect("dropped file");
    assert!(read.summary_start > 0);
    assert_eq!(read.messages, written);
    std::fs::remove_dir_all(&dir).expect("cleanup");
}
