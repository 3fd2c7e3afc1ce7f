//! Runs every bundled scenario in `/scenarios` with its own seed and checks
//! the outcome against its `[expect]` table: `reached`, `termination` and
//! `max_contacts` are required in every file; the optional entries (path
//! length range, clearance, believed probability, digest) are checked too.

use std::path::PathBuf;

use pnf_sim::{Scenario, run_scenario};

fn scenario_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

// Guards the bundled scenarios: each parses, runs to its expected
// termination, reaches (or not) as expected, stays within its contact
// budget and meets every other entry of its [expect]. Also guards that the set is complete (at least the paper panels,
// both Table 1 files, two 3-D scenes and a ≥ 50-obstacle stress scene).
#[test]
fn every_bundled_scenario_meets_its_expectation() {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scenario_dir())
        .expect("scenarios directory")
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|path| path.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut failures = Vec::new();
    let mut three_d = 0;
    let mut largest = 0;
    for path in &files {
        let scenario = Scenario::from_file(path).unwrap_or_else(|e| panic!("{e}"));
        if scenario.dimension == 3 {
            three_d += 1;
        }
        largest = largest.max(scenario.obstacles.len());
        let expect = &scenario.expect;
        assert!(
            expect.reached.is_some()
                && expect.termination.is_some()
                && expect.max_contacts.is_some(),
            "{}: [expect] needs reached, termination and max_contacts",
            path.display()
        );
        let outcome = run_scenario(&scenario, scenario.seed, None)
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("?")
            .to_string();
        if Some(outcome.reached) != expect.reached {
            failures.push(format!(
                "{name}: reached {} (expected {:?})",
                outcome.reached, expect.reached
            ));
        }
        if Some(outcome.termination) != expect.termination {
            failures.push(format!(
                "{name}: termination {} (expected {:?})",
                outcome.termination, expect.termination
            ));
        }
        if let Some(max) = expect.max_contacts {
            if outcome.contacts > max {
                failures.push(format!(
                    "{name}: {} contacts (expected at most {max})",
                    outcome.contacts
                ));
            }
        }
        for failure in expect.check(&outcome) {
            failures.push(format!("{name}: {failure}"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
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
