//! Scenarios with anisotropic beliefs (docs/covariance.md, "Beliefs with
//! covariance"): `pnf check` and `pnf risk` on them, and a run's log draws
//! the covariance ellipses.

use crate::harness::{TempDir, assert_exit, pnf, scenario, stderr, utf8};
use pnf_log::viewer::SceneTimeline;

// Guards `pnf check` on an anisotropic scenario: the Δ-regions are
// reported as the non-balls they are (smallest and largest extent), the
// paper bound as not applying, and the corridor's prior regions overlap
// (INADMISSIBLE, exit 1: a verdict, not an input error). `pnf risk`
// predicts with the full covariances (the corridor's plan: 0.0087).
#[test]
fn check_reports_star_shaped_regions_and_risk_predicts() {
    let file = scenario("anisotropic-corridor.toml");
    let output = pnf(&["check", file.as_str()]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout).to_string();
    assert!(text.contains("INADMISSIBLE"), "{text}");
    assert!(
        text.contains("Δ-region (not a ball: anisotropic belief) extends"),
        "{text}"
    );
    let output = pnf(&["risk", file.as_str()]);
    assert!(output.status.success(), "{}", stderr(&output));
    let text = String::from_utf8_lossy(&output.stdout).to_string();
    assert!(text.contains("path risk 0.0"), "{text}");
}

// Guards the log: the belief scene of an anisotropic obstacle holds three
// ellipses (1σ, 2σ, 3σ) whose points are not on a circle — obstacle 0's
// belief is N(μ, diag(9, 0.25)), so its 1σ ellipse spans 3 along x and
// 0.5 along y — and the scene stays seek-proof.
#[test]
fn the_log_draws_covariance_ellipses() {
    let dir = TempDir::new("covariance-log");
    let log = dir.join("corridor.mcap");
    let output = pnf(&[
        "run",
        &scenario("anisotropic-corridor.toml"),
        "--log",
        utf8(&log),
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let bytes = std::fs::read(&log).expect("log");
    let timeline = SceneTimeline::from_mcap(&log, &bytes).expect("scene decodes");
    let first = timeline.times_of(pnf_log::topics::SCENE_BELIEFS)[0];
    let start = timeline.after_seek(first);
    assert_eq!(start, timeline.forward(first));
    let belief = start
        .iter()
        .find(|((_, id), _)| id == "obstacle-0-belief")
        .map(|(_, entity)| entity)
        .expect("obstacle 0's belief");
    assert_eq!(belief.lines.len(), 3, "1σ, 2σ, 3σ");
    let one_sigma = &belief.lines[0];
    let extent = |f: &dyn Fn(f64, f64) -> f64| {
        one_sigma
            .points
            .iter()
            .map(|p| f(p.x, p.y).abs())
            .fold(0.0, f64::max)
    };
    let (x, y) = (extent(&|x, _| x), extent(&|_, y| y - 5.5));
    assert!((x - 3.0).abs() < 1e-9, "x semi-axis {x}");
    assert!((y - 0.5).abs() < 1e-9, "y semi-axis {y}");
    let end = timeline.end_time();
    assert_eq!(timeline.after_seek(end), timeline.forward(end));
}

// Guards `pnf trials` on an anisotropic scenario: it runs both
// controllers and reports the path-risk prediction made with the full
// covariances (the tube measure of N(μ_i, Σ_i + Σ_e)): for the PNF the
// corridor plan's 0.0087 (`pnf risk`; 1000 trials realise 1.1 %
// [0.55, 1.96], docs/covariance.md), within 1e-3 relative (the
// prediction's quadrature tolerance), and a probability for every level.
#[test]
fn trials_run_and_report_the_prediction() {
    let output = pnf(&[
        "trials",
        &scenario("anisotropic-corridor.toml"),
        "--trials",
        "2",
        "--json",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let json = crate::harness::json_of(&output);
    for level in json["levels"].as_array().expect("levels") {
        let p = level["predicted_path_risk"].as_f64().expect("predicted");
        assert!((0.0..=1.0).contains(&p), "{level}");
        if level["controller"] == "pnf" {
            assert!((p / 0.008737 - 1.0).abs() < 1e-3, "{level}");
        }
    }
    let summary = json["summary"].as_array().expect("summary");
    assert_eq!(summary.len(), 2);
    assert_eq!(summary[0]["reached"], 2, "{}", summary[0]);
}

// Guards `pnf plot` on an anisotropic scenario: it draws (exit 0) and the
// Δ-boundaries of the anisotropic obstacles are traced level sets (SVG
// paths of class "traced"), not circles of an isotropic radius.
#[test]
fn plot_traces_anisotropic_delta_boundaries() {
    let file = scenario("anisotropic-corridor.toml");
    let dir = TempDir::new("covariance-plot");
    let figure = dir.join("plot.svg");
    let output = pnf(&["plot", file.as_str(), "-o", utf8(&figure)]);
    assert_exit(&output, 0, "");
    let svg = std::fs::read_to_string(&figure).expect("figure written");
    assert!(
        svg.contains("class=\"delta-boundary traced\""),
        "no traced boundary"
    );
    assert!(
        !svg.contains("id=\"delta-boundary-0\""),
        "drawn as a circle"
    );
    // The robot's belief is anisotropic too (std = [0.3, 0.5]): the free
    // world is traced, as one closed boundary (a spurious second one along
    // the world's edge appeared while nodes outside the world were NaN).
    assert!(
        svg.contains("id=\"world-free-boundary-0\""),
        "free world not traced"
    );
    assert!(
        !svg.contains("id=\"world-free-boundary-1\""),
        "a second free-world boundary"
    );
}
