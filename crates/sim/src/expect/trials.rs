//! The study check: `[expect.trials]` against a Monte-Carlo study.
//!
//! Rule: the study runs `trials` trials with seed `seed` (default: the
//! scenario's) for each listed controller (default: the scenario's); each
//! bound given is one [`CheckRow`] per controller.

use super::{CheckRow, TrialExpectation};
use crate::error::SimError;
use crate::scenario::Scenario;
use crate::trials::{StudyHooks, StudyOptions, SummariesOnly, TrialsError, stream_study};

/// Runs the study of `expectation` and compares its summary, per
/// controller, with the bounds.
pub fn check_trial_expectation(
    scenario: &Scenario,
    expectation: &TrialExpectation,
) -> Result<Vec<CheckRow>, SimError> {
    let controllers = if expectation.controllers.is_empty() {
        vec![scenario.controller().kind]
    } else {
        expectation.controllers.clone()
    };
    let options = StudyOptions::new(
        expectation.trials,
        expectation.seed.unwrap_or(scenario.seed()),
        controllers,
    );
    let summaries = stream_study(
        scenario,
        &options,
        &StudyHooks::default(),
        &mut SummariesOnly,
    )
    .map_err(into_sim_error)?
    .summaries;
    let mut rows = Vec::new();
    for s in &summaries {
        let name = s.controller.as_str();
        if let Some(max) = expectation.failure_rate_max {
            rows.push(CheckRow {
                check: format!("expect.trials.failure_rate_max[{name}]"),
                expected: format!("<= {max}"),
                measured: format!("{} ({}/{})", s.failure_rate, s.failures, s.trials),
                passed: s.failure_rate <= max,
            });
        }
        if let Some(min) = expectation.reached_rate_min {
            rows.push(CheckRow {
                check: format!("expect.trials.reached_rate_min[{name}]"),
                expected: format!(">= {min}"),
                measured: format!("{} ({}/{})", s.reached_rate, s.reached, s.trials),
                passed: s.reached_rate >= min,
            });
        }
        if let Some(range) = expectation.path_length_mean {
            let mean = s.path_length.map_or(f64::NAN, |p| p.mean);
            rows.push(CheckRow {
                check: format!("expect.trials.path_length_mean[{name}]"),
                expected: range.to_string(),
                measured: mean.to_string(),
                passed: range.contains(mean),
            });
        }
    }
    Ok(rows)
}

/// A study error as a [`SimError`] (the run's own error where there is one).
fn into_sim_error(error: TrialsError) -> SimError {
    match error {
        TrialsError::Trial { source, .. } => *source,
        other => SimError::Study(Box::new(other)),
    }
}
