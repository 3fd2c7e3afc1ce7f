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

// Guards `k = "auto"` in `pnf check` (it once checked k = 2 while runs used
// the certified k = 9 and reported NOT GUARANTEED): the same search as a
// run, reported at the k it certified, with the k values it tried.
#[test]
fn auto_k_is_reported_at_the_certified_k() {
    let output = pnf(&["check", &scenario("paper-fig3f-auto.toml")]);
    let text = stdout(&output);
    assert_eq!(output.status.code(), Some(0), "{text}");
    assert!(
        text.contains("convergence at k = 9 (k = \"auto\"): GUARANTEED"),
        "{text}"
    );
    assert!(text.contains("k search tried: 1, 2, 4, 8, 16"), "{text}");
    let value = json_of(&pnf(&[
        "check",
        &scenario("paper-fig3f-auto.toml"),
        "--json",
    ]));
    assert_eq!(value["k"], 9.0);
    assert_eq!(value["k_auto"], true);
}

// Guards the INADMISSIBLE verdict: an inadmissible scene with the default
// `admissibility = "require"` is the check's answer (exit 1, the issue
// named), not an input error (it used to exit 2 before printing a report).
#[test]
fn inadmissible_scene_is_a_verdict() {
    let file = format!(
        "{}/tests/broken/start-in-delta-region.toml",
        crate::harness::ROOT
    );
    let output = pnf(&["check", &file]);
    let text = stdout(&output);
    assert_eq!(output.status.code(), Some(1), "{text}\n{}", stderr(&output));
    assert!(text.contains(": INADMISSIBLE"), "{text}");
    assert!(
        text.contains("inadmissible: the start is inside obstacles[0]'s Δ-region"),
        "{text}"
    );
    let value = json_of(&pnf(&["check", &file, "--json"]));
    assert_eq!(value["verdict"], "inadmissible");
    assert_eq!(value["issues"].as_array().map(Vec::len), Some(1));
}

// Guards the check of a path-risk budget: it judges the levels the run
// uses (the budget search's per-obstacle levels on the planning belief),
// not ε as if it were a per-instant Δ on the prior — judged that way the
// Table 1 scene was INADMISSIBLE (Δ-regions 14.65 and 10.92 at centre
// distance 25.55) although every run is admitted — and it reports the
// plan's predicted path risk beside the verdict (within the budget plus
// the quadrature error bound).
#[test]
fn path_risk_budget_is_checked_at_its_levels() {
    let output = pnf(&[
        "check",
        &scenario("paper-table1-risk05-optimized.toml"),
        "--json",
    ]);
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let value = json_of(&output);
    assert_eq!(value["verdict"], "guaranteed");
    let risk = &value["risk"];
    let path_risk = risk["path_risk"].as_f64().expect("path_risk");
    let error = risk["quadrature_error"].as_f64().expect("error bound");
    assert!(path_risk <= 0.05 + error, "{risk}");
    assert_eq!(
        risk["obstacle_levels"].as_array().map(Vec::len),
        Some(2),
        "{risk}"
    );
    let text = stdout(&pnf(&["check", &scenario("paper-table1-risk05.toml")]));
    assert!(text.contains("GUARANTEED"), "{text}");
    assert!(text.contains("path risk 0.04"), "{text}");
}

// Guards the honesty of the paper-bound line (docs/math.md §4.1, §6.2):
// Fig. 3a with every STD 0 printed "k ≥ inf" next to a verdict; now the
// bound is finite, the thin beliefs are named with the floored width the
// lemma uses, and the verdict is GUARANTEED (exit 0). At k = 10⁶ the bound
// holds and the verdict rests on it although the certificate cannot pass
// there (before: NOT GUARANTEED with 0 critical points, exit 1).
#[test]
fn paper_bound_line_is_finite_for_zero_std_and_decides_at_huge_k() {
    let dir = crate::harness::TempDir::new("check-thin");
    let fig3a = std::fs::read_to_string(scenario("paper-fig3a.toml")).expect("bundled");
    let zero: String = fig3a
        .lines()
        .map(|line| {
            if line.starts_with("std = ") {
                "std = 0.0".to_string()
            } else {
                line.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let file = dir.join("zero.toml");
    std::fs::write(&file, &zero).expect("writable temp dir");
    let output = pnf(&["check", crate::harness::utf8(&file)]);
    let text = stdout(&output);
    assert_eq!(output.status.code(), Some(0), "{text}{}", stderr(&output));
    assert!(text.contains("GUARANTEED"), "{text}");
    assert!(!text.contains("k ≥ inf"), "{text}");
    assert!(
        text.contains("thin beliefs (the world boundary, obstacle 0, obstacle 1, obstacle 2)"),
        "{text}"
    );
    let huge = fig3a.replace("k = 5\n", "k = 1000000\n");
    assert_ne!(huge, fig3a);
    let file = dir.join("huge.toml");
    std::fs::write(&file, &huge).expect("writable temp dir");
    let output = pnf(&["check", crate::harness::utf8(&file)]);
    let text = stdout(&output);
    assert_eq!(output.status.code(), Some(0), "{text}{}", stderr(&output));
    assert!(
        text.contains("convergence at k = 1000000: GUARANTEED"),
        "{text}"
    );
    assert!(text.contains("holds at k = 1000000"), "{text}");
    assert!(
        text.contains("the verdict rests on the paper bound"),
        "{text}"
    );
}
