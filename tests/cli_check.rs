//! `pnf check`: the convergence check on the command line — exit 0 when
//! guaranteed, 1 when not (with the spurious minimum and the smallest
//! certified k), 2 for bad input; `--json` carries the same verdict.

use std::process::Command;

fn check(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_pnf"))
        .arg("check")
        .args(args)
        .output()
        .expect("run pnf check")
}

fn scenario(name: &str) -> String {
    format!("{}/scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Guards the paper's Fig. 3f situation end to end: two close obstacles at
/// k = 2 leave a spurious minimum, so the answer is "not guaranteed"
/// (exit 1) with a larger certified k; Fig. 3a is guaranteed (exit 0).
#[test]
fn verdicts_and_exit_codes() {
    let output = check(&[&scenario("paper-fig3f.toml")]);
    assert_eq!(output.status.code(), Some(1));
    let text = String::from_utf8_lossy(&output.stdout);
    assert!(text.contains("NOT GUARANTEED"), "{text}");
    assert!(text.contains("spurious minimum at"), "{text}");
    assert!(text.contains("smallest certified k:"), "{text}");

    let output = check(&[&scenario("paper-fig3a.toml"), "--json"]);
    assert_eq!(output.status.code(), Some(0));
    let value: serde_json::Value = serde_json::from_slice(&output.stdout).expect("json");
    assert_eq!(value["verdict"], "guaranteed");
    assert_eq!(value["spurious_minima"].as_array().expect("array").len(), 0);
    assert_eq!(value["region_radii"].as_array().expect("array").len(), 3);
}

/// Guards bad input: a missing file exits 2 and names it.
#[test]
fn missing_scenario_is_exit_2() {
    let output = check(&["no-such-file.toml"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("no-such-file.toml"));
}
