//! `--json` outputs of every subcommand that has one (`run`, `inspect`,
//! `regress`, `trials`): they parse as JSON and carry the documented keys with the
//! documented types. `plot` and `probability` have no JSON mode (plot's
//! text summary and probability's CSV are covered in `errors.rs`, `plot.rs`
//! and `probability.rs`). Logs go to temp dirs, never `logs/`.

use crate::harness::{TempDir, empty_world, json_of, pnf, stderr, utf8};
use serde_json::Value;

fn is_digest(value: &Value) -> bool {
    value.as_str().is_some_and(|text| {
        text.len() == 18
            && text.starts_with("0x")
            && text[2..].chars().all(|c| c.is_ascii_hexdigit())
    })
}

// Guards `pnf run --json`: the Outcome keys plus `log` and
// `expectation_failures`, with the values of the empty-world run.
#[test]
fn run_json_has_the_outcome_keys() {
    let folder = TempDir::new("json-run");
    let file = empty_world(folder.path(), "empty.toml");
    let output = pnf(&["run", utf8(&file), "--json", "--no-log"]);
    assert_eq!(output.status.code(), Some(0));
    let value = json_of(&output);
    for key in [
        "scenario",
        "seed",
        "dimension",
        "controller",
        "k",
        "reached",
        "termination",
        "time",
        "steps",
        "path_length",
        "min_clearance",
        "min_boundary_clearance",
        "contacts",
        "contact_time",
        "max_penetration",
        "obstacle_contacts",
        "max_collision_probability",
        "final_position",
        "final_distance",
        "digest",
        "log",
        "expectation_failures",
    ] {
        assert!(value.get(key).is_some(), "missing key {key} in {value}");
    }
    assert_eq!(value["dimension"], 2);
    assert_eq!(value["controller"], "pnf");
    assert_eq!(value["k"], 2.0);
    assert_eq!(value["reached"], true);
    assert_eq!(value["termination"], "reached");
    assert_eq!(value["contacts"], 0);
    assert_eq!(value["min_clearance"], Value::Null);
    assert_eq!(value["log"], Value::Null);
    assert_eq!(value["expectation_failures"], serde_json::json!([]));
    assert_eq!(value["final_position"].as_array().map(Vec::len), Some(2));
    let path_length = value["path_length"].as_f64().expect("a number");
    assert!((58.1..=61.8).contains(&path_length), "{path_length}");
    assert!(is_digest(&value["digest"]), "{}", value["digest"]);
}

// Guards `pnf run --log` + `pnf inspect --json`: the log lands where asked
// (the JSON names it) and its inspection has the documented keys, is
// complete and holds the messages the run wrote.
#[test]
fn run_log_then_inspect_json() {
    let folder = TempDir::new("json-inspect");
    let log = folder.join("run.mcap");
    let log_text = utf8(&log);
    let file = empty_world(folder.path(), "empty.toml");
    let output = pnf(&["run", utf8(&file), "--json", "--log", log_text]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(json_of(&output)["log"], log_text);
    assert!(log.exists());

    let output = pnf(&["inspect", log_text, "--json"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let value = json_of(&output);
    for key in [
        "channels",
        "messages",
        "start_time",
        "end_time",
        "metadata",
        "attachments",
        "contacts",
        "truncated",
        "summary",
        "read_error",
    ] {
        assert!(
            value.get(key).is_some(),
            "missing key {key} in inspect JSON"
        );
    }
    assert_eq!(value["truncated"], false);
    assert_eq!(value["summary"], true);
    assert_eq!(value["read_error"], Value::Null);
    assert!(value["messages"].as_u64().expect("a count") > 100);
    let channels = value["channels"].as_array().expect("an array");
    assert!(!channels.is_empty());
    for channel in channels {
        for key in ["topic", "schema", "encoding", "messages"] {
            assert!(channel.get(key).is_some(), "channel lacks {key}: {channel}");
        }
    }
    assert_eq!(value["contacts"], serde_json::json!([]));
}

// Guards `pnf regress --json`: the summary counts and one row per check,
// each with scenario/check/expected/measured/passed/error.
#[test]
fn regress_json_has_rows_and_counts() {
    let folder = TempDir::new("json-regress");
    let file = empty_world(folder.path(), "empty.toml");
    let name = utf8(&file);
    let output = pnf(&["regress", name, "--json"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let value = json_of(&output);
    assert_eq!(value["scenarios"], 1);
    assert_eq!(value["checks"], 5);
    assert_eq!(value["passed"], 5);
    assert_eq!(value["failed"], 0);
    assert_eq!(value["errors"], 0);
    let rows = value["rows"].as_array().expect("an array");
    let checks: Vec<&str> = rows
        .iter()
        .filter_map(|row| row["check"].as_str())
        .collect();
    assert_eq!(
        checks,
        [
            "expect.reached",
            "expect.termination",
            "expect.max_contacts",
            "expect.path_length",
            "expect.max_collision_probability"
        ]
    );
    assert_eq!(rows[3]["expected"], "in [58.1, 61.8]");
    for row in rows {
        assert_eq!(row["scenario"], name);
        assert_eq!(row["passed"], true);
        assert_eq!(row["error"], false);
        assert!(row["measured"].is_string());
    }
}

// Guards the folder walk: a folder argument runs every *.toml in it in
// sorted order (here two copies of the empty world, one in a subfolder).
#[test]
fn regress_json_walks_folders_in_sorted_order() {
    let folder = TempDir::new("json-walk");
    std::fs::create_dir_all(folder.join("b")).expect("subfolder");
    empty_world(folder.path(), "b/one.toml");
    empty_world(folder.path(), "a.toml");
    std::fs::write(folder.join("notes.txt"), "not a scenario").expect("write");
    let output = pnf(&["regress", utf8(folder.path()), "--json"]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let value = json_of(&output);
    assert_eq!(value["scenarios"], 2);
    let rows = value["rows"].as_array().expect("an array");
    assert!(
        rows[0]["scenario"]
            .as_str()
            .expect("text")
            .ends_with("a.toml")
    );
    assert!(
        rows[5]["scenario"]
            .as_str()
            .expect("text")
            .ends_with("b/one.toml")
    );
}

// Guards `pnf trials --json`: exactly the study keys (no wall time unless
// `--timings`, which puts it under `timings`; `wall_seconds` used to sit
// at the top), one row per trial × controller with the documented
// columns, and one summary per controller.
#[test]
fn trials_json_has_summary_and_rows() {
    let folder = TempDir::new("json-trials");
    let file = empty_world(folder.path(), "study.toml");
    let args = [
        "trials",
        utf8(&file),
        "--trials",
        "3",
        "--json",
        "--quiet",
        "--jobs",
        "1",
    ];
    let output = pnf(&args);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let value = json_of(&output);
    let keys: Vec<&str> = value
        .as_object()
        .expect("an object")
        .keys()
        .map(String::as_str)
        .collect();
    assert_eq!(
        keys,
        [
            "complete",
            "controllers",
            "fingerprint",
            "k",
            "levels",
            "recorded",
            "rows",
            "scenario",
            "seed",
            "seed_hex",
            "shard",
            "summary",
            "threshold",
            "trials",
        ]
    );
    let timed = json_of(&pnf(&[&args[..], &["--timings"]].concat()));
    assert!(timed["timings"]["wall_seconds"].as_f64().expect("seconds") > 0.0);
    assert!(timed.get("wall_seconds").is_none());
    assert_eq!(value["complete"], true);
    assert_eq!(value["trials"], 3);
    assert_eq!(value["controllers"], serde_json::json!(["pnf", "nf"]));
    assert!(is_digest(&value["fingerprint"]), "{}", value["fingerprint"]);
    let rows = value["rows"].as_array().expect("an array");
    assert_eq!(rows.len(), 6);
    for key in [
        "index",
        "seed",
        "controller",
        "reached",
        "termination",
        "path_length",
        "contacts",
        "min_clearance",
        "digest",
    ] {
        assert!(rows[0].get(key).is_some(), "trial row lacks {key}");
    }
    // Every numeric seed has its exact hex string beside it.
    for row in rows {
        let seed = row["seed"].as_u64().expect("a seed");
        assert_eq!(row["seed_hex"], format!("0x{seed:016x}"));
    }
    assert_eq!(value["seed_hex"], "0x0000000000000000");
    let summary = value["summary"].as_array().expect("an array");
    assert_eq!(summary.len(), 2);
    for entry in summary {
        for key in [
            "controller",
            "trials",
            "failures",
            "failure_rate",
            "failure_ci_lower",
            "failure_ci_upper",
            "reached_rate",
            "path_length",
        ] {
            assert!(entry.get(key).is_some(), "summary lacks {key}");
        }
        assert_eq!(entry["trials"], 3);
        assert_eq!(entry["failures"], 0);
    }
}
