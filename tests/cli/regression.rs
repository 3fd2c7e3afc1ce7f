//! The regression suite under `cargo test`: `build.rs` generates one test
//! per `scenarios/*.toml` file (named after the file: `paper-fig3a.toml`
//! becomes `regression::paper_fig3a`), so adding a scenario file adds a test
//! with no code change. Each runs `pnf regress FILE --json` (the same check
//! as the command) and fails with the expected/measured diff of every
//! failing check.

use crate::harness::{ROOT, pnf, stderr, stdout};
use std::path::{Path, PathBuf};

/// The single-run expectations every bundled scenario must state.
const REQUIRED_CHECKS: [&str; 3] = [
    "expect.reached",
    "expect.termination",
    "expect.max_contacts",
];

/// Runs `pnf regress` on one scenario file and panics with a readable diff
/// when a check fails, the file is bad input, or its `[expect]` lacks one
/// of [`REQUIRED_CHECKS`].
fn check_scenario(file: &str) {
    let output = pnf(&["regress", file, "--json"]);
    let stdout = stdout(&output);
    let stderr = stderr(&output);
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
    for required in REQUIRED_CHECKS {
        assert!(
            rows.iter().any(|row| row["check"] == required),
            "{file}: [expect] needs reached, termination and max_contacts (no {required} row)"
        );
    }
}

include!(concat!(env!("OUT_DIR"), "/regression_tests.rs"));

// Guards that the bundled set is complete: at least the paper's Fig. 3
// panels, both Table 1 files, two 3-D scenes and a ≥ 50-obstacle stress
// scene.
#[test]
fn bundled_set_is_complete() {
    let folder = Path::new(ROOT).join("scenarios");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&folder)
        .expect("scenarios directory")
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut three_d = 0;
    let mut largest = 0;
    for path in &files {
        let scenario = pnf_sim::Scenario::from_file(path).unwrap_or_else(|e| panic!("{e}"));
        if scenario.dimension() == pnf_sim::Dimension::Three {
            three_d += 1;
        }
        largest = largest.max(scenario.obstacles().len());
    }
    let names: Vec<String> = files
        .iter()
        .filter_map(|p| p.file_name().and_then(|n| n.to_str()).map(str::to_string))
        .collect();
    for required in [
        "paper-fig3a.toml",
        "paper-fig3b.toml",
        "paper-fig3c.toml",
        "paper-fig3d.toml",
        "paper-fig3e.toml",
        "paper-fig3f.toml",
        "paper-table1.toml",
        "paper-table1-c067.toml",
    ] {
        assert!(names.iter().any(|n| n == required), "missing {required}");
    }
    assert!(three_d >= 2, "only {three_d} 3-D scenarios");
    assert!(largest >= 50, "largest scene has {largest} obstacles");
}
