//! `pnf risk`: the predicted path-level collision probability on the
//! command line (the numbers themselves are tested against Monte Carlo in
//! `crates/core/tests/path_risk.rs` and against closed-loop trials in
//! `docs/risk.md`).

use crate::harness::{json_of, pnf, scenario, stdout};

// Guards the JSON contract of `pnf risk --json` on the Table 1 scene: the
// fields the issue names, probabilities in [0, 1], the joint risk between
// the largest per-obstacle risk and the union bound, no interval for the
// deterministic quadrature, and the planning belief is the localised robot
// (STD ≈ 0.6, not the prior 4).
#[test]
fn json_fields_are_consistent() {
    for controller in ["pnf", "nf"] {
        let output = pnf(&[
            "risk",
            &scenario("paper-table1.toml"),
            "--controller",
            controller,
            "--json",
        ]);
        assert_eq!(output.status.code(), Some(0), "{}", stdout(&output));
        let value = json_of(&output);
        let risk = value["path_risk"].as_f64().expect("path_risk");
        let union = value["union_bound"].as_f64().expect("union_bound");
        let per: Vec<f64> = value["per_obstacle"]
            .as_array()
            .expect("per_obstacle")
            .iter()
            .map(|v| v.as_f64().expect("number"))
            .collect();
        assert_eq!(per.len(), 2);
        let largest = per.iter().copied().fold(0.0, f64::max);
        assert!((0.0..=1.0).contains(&risk), "{risk}");
        assert!(largest <= risk + 1e-12 && risk <= union + 1e-12, "{value}");
        assert!(value.get("path_risk_interval").is_none());
        let overlap = value["start_overlap"].as_f64().expect("start_overlap");
        assert!(overlap > 0.005 && overlap < 0.02, "{overlap}");
        assert!(value["max_instant_probability"].as_f64().expect("p") > 0.0);
        assert_eq!(value["threshold"]["key"], "confidence");
        let std = value["planning_robot_std"].as_f64().expect("std");
        assert!((std - 0.6).abs() < 0.05, "{std}");
        assert_eq!(value["plan"]["stop"], "reached");
    }
}

// Guards `pnf frontier`: one row per level and controller with the
// realised failure rate inside its own interval and the predicted risk
// beside it, an inadmissible level reported as skipped (not an error),
// a CSV with the same rows, and an SVG figure (20 trials keep it quick).
#[test]
fn frontier_rows_csv_and_figure() {
    let dir = crate::harness::TempDir::new("frontier");
    let csv = dir.join("frontier.csv");
    let svg = dir.join("frontier.svg");
    let output = pnf(&[
        "frontier",
        &scenario("paper-table1.toml"),
        "--levels",
        "0.001,0.05,0.2",
        "--trials",
        "20",
        "--json",
        "--csv",
        crate::harness::utf8(&csv),
        "--plot",
        crate::harness::utf8(&svg),
    ]);
    assert_eq!(
        output.status.code(),
        Some(0),
        "{}",
        crate::harness::stderr(&output)
    );
    let value = json_of(&output);
    let rows = value["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 4, "{value}");
    for row in rows {
        let rate = row["failure_rate"].as_f64().expect("rate");
        let lower = row["failure_ci_lower"].as_f64().expect("lower");
        let upper = row["failure_ci_upper"].as_f64().expect("upper");
        assert!(lower <= rate && rate <= upper, "{row}");
        assert_eq!(row["trials"], 20);
        assert!(row["predicted_path_risk"].as_f64().is_some(), "{row}");
    }
    let skipped = value["skipped"].as_array().expect("skipped");
    assert_eq!(skipped.len(), 1);
    assert_eq!(skipped[0]["level"], 0.001);
    let text = std::fs::read_to_string(&csv).expect("csv written");
    assert_eq!(text.lines().count(), 5, "{text}");
    let figure = std::fs::read_to_string(&svg).expect("svg written");
    assert_eq!(figure.matches("class=\"frontier-point\"").count(), 4);
}
