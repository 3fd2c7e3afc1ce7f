//! Trials figures: every controller drawn (error bar, rate, box where
//! there is data), the error bars proportional to the Clopper–Pearson
//! intervals, deterministic text, and spec errors that name the field.

use crate::common::{attribute, count_prefix, ids, trials_spec};
use pnf_core::stats::clopper_pearson;
use pnf_plot::resvg::tiny_skia;
use pnf_plot::{TrialsFigure, colour, render_png, trials_figure};

#[test]
fn svg_parses_and_draws_every_controller() {
    let spec = trials_spec();
    let svg = trials_figure(&spec).expect("valid input");
    let found = ids(&svg);
    assert_eq!(count_prefix(&found, "failure-ci-"), 3);
    assert_eq!(count_prefix(&found, "failure-rate-"), 3);
    assert_eq!(
        count_prefix(&found, "length-box-"),
        2,
        "no box without data"
    );
    assert!(svg.contains(">3/200</text>") && svg.contains(">21/200</text>"));
    assert!(svg.contains("no data"));
    assert!(svg.contains("95 % Clopper–Pearson"));
    assert_eq!(svg.matches("class=\"length-outlier\"").count(), 1);
    // Each category in its colour.
    for c in [colour::PNF, colour::NF] {
        assert!(svg.contains(&format!("class=\"failure-rate\" fill=\"{c}\"")));
    }

    // The error bar spans the Clopper–Pearson interval: its pixel length
    // is proportional to the interval width (same axis for all).
    let bar = |i: usize| -> f64 {
        let id = format!("failure-ci-{i}");
        attribute(&svg, &id, "y1") - attribute(&svg, &id, "y2")
    };
    let width = |k: u64, n: u64| clopper_pearson(k, n, 0.95).expect("valid input").width();
    let ratio_px = bar(0) / bar(1);
    let ratio = width(3, 200) / width(21, 200);
    assert!((ratio_px - ratio).abs() < 0.01, "{ratio_px} vs {ratio}");

    let png = render_png(&svg, 1.0).expect("valid input");
    let pixmap = tiny_skia::Pixmap::decode_png(&png).expect("valid input");
    assert_eq!((pixmap.width(), pixmap.height()), (920, 470));
}

#[test]
fn svg_text_is_deterministic() {
    let trials = trials_spec();
    assert_eq!(
        trials_figure(&trials).expect("valid input").as_bytes(),
        trials_figure(&trials).expect("valid input").as_bytes()
    );
}

#[test]
fn bad_specs_are_errors_naming_the_field() {
    let mut trials = trials_spec();
    trials.controllers[1].failures = 500;
    assert_eq!(
        trials_figure(&trials).expect_err("must fail").to_string(),
        "controllers[1].failures: must be <= trials (200), got 500"
    );
    let mut trials = trials_spec();
    trials.controllers[0].path_lengths[4] = f64::INFINITY;
    assert!(trials_figure(&trials).is_err());
    let mut trials = trials_spec();
    trials.confidence = 1.0;
    assert!(trials_figure(&trials).is_err());
    assert!(trials_figure(&TrialsFigure::new("empty")).is_err());
}
