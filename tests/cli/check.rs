//! `pnf check`: the convergence check on the command line — exit 0 when
//! guaranteed, 1 when not (with the spurious minimum and the smallest
//! certified k), 2 for bad input; `--json` carries the same verdict.

use crate::harness::{json_of, pnf, scenario, stderr, stdout};

// Guards the paper's Fig. 3f situation end to end: two close obstacles at
// k = 2 leave a spurious minimum, so the answer is "not guaranteed"
// (exit 1) with a larger certified k; Fig. 3a is guaranteed (exit 0).
#[test]
fn verdicts_and_exit_codes() {
    let output = pnf(&["check", &scenario("paper-fig3f.toml")]);
    assert_eq!(output.status.code(), Some(1));
    let text = stdout(&output);
    assert!(text.contains("NOT GUARANTEED"), "{text}");
    assert!(text.contains("spurious minimum at"), "{text}");
    assert!(text.contains("smallest certified k:"), "{text}");

    let output = pnf(&["check", &scenario("paper-fig3a.toml"), "--json"]);
    assert_eq!(output.status.code(), Some(0));
    let value = json_of(&output);
    assert_eq!(value["verdict"], "guaranteed");
    assert_eq!(value["spurious_minima"].as_array().expect("array").len(), 0);
    assert_eq!(value["region_radii"].as_array().expect("array").len(), 3);
}

// Guards bad input: a missing file exits 2 and names it.
#[test]
fn missing_scenario_is_exit_2() {
    let output = pnf(&["check", "no-such-file.toml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("no-such-file.toml"));
}
