//! The regression suite under `cargo test`: `build.rs` generates one test per
//! `scenarios/*.toml` file; each runs `pnf regress FILE --json` (the same
//! check as the command) and fails with the expected/measured diff of every
//! failing check.

use std::process::Command;

/// Runs `pnf regress` on one scenario file and panics with a readable diff
/// when a check fails or the file is bad input.
fn check_scenario(file: &str) {
    let output = Command::new(env!("CARGO_BIN_EXE_pnf"))
        .args(["regress", file, "--json"])
        .output()
        .expect("the pnf binary runs");
    let stdout = String::from_utf8_lossy(&output.stdout);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let report: serde_json::Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|error| panic!("{file}: no JSON report ({error}); stderr:\n{stderr}"));
    let rows = report["rows"].as_array().cloned().unwrap_or_default();
    let failing: Vec<String> = rows
        .iter()
        .filter(|row| row["passed"] != true)
        .map(|row| {
            format!(
                "  {}:\n    expected: {}\n    measured: {}",
                row["check"].as_str().unwrap_or("?"),
                row["expected"].as_str().unwrap_or("?"),
                row["measured"].as_str().unwrap_or("?"),
            )
        })
        .collect();
    assert!(
        failing.is_empty() && output.status.success() && !rows.is_empty(),
        "{file}: {} of {} checks failed (exit {:?}):\n{}\n{stderr}",
        failing.len(),
        rows.len(),
        output.status.code(),
        failing.join("\n")
    );
}

include!(concat!(env!("OUT_DIR"), "/regression_tests.rs"));
