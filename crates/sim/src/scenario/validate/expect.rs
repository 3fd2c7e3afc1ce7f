//! `[expect]` and `[expect.trials]`: the regression expectations.

use super::super::ControllerKind;
use super::super::error::ScenarioError;
use super::super::raw::{RawExpect, RawExpectTrials};
use super::check::{Check, format_vector};
use crate::expect::{
    Expectation, LengthRange, MAX_EXPECTED_TRIALS, RunExpectation, TrialExpectation,
};
use crate::outcome::{Termination, TrajectoryDigest};

/// The `[expect]` table (empty when absent).
pub(super) fn expectation(
    check: &Check<'_>,
    raw: Option<&RawExpect>,
) -> Result<Expectation, ScenarioError> {
    let Some(raw) = raw else {
        return Ok(Expectation::default());
    };
    let termination = match raw.termination.as_deref() {
        None => None,
        Some(word) => Some(check.choice(
            "expect.termination",
            word,
            &[
                ("reached", Termination::Reached),
                ("timeout", Termination::Timeout),
                ("stalled", Termination::Stalled),
                ("left_world", Termination::LeftWorld),
            ],
        )?),
    };
    let path_length = raw
        .path_length
        .as_deref()
        .map(|range| length_range(check, "expect.path_length", range))
        .transpose()?;
    let min_clearance = raw
        .min_clearance
        .map(|v| check.finite("expect.min_clearance", v))
        .transpose()?;
    let max_collision_probability = match raw.max_collision_probability {
        None => None,
        Some(value) => {
            let value = check.finite("expect.max_collision_probability", value)?;
            if !(0.0..=1.0).contains(&value) {
                return Err(check.invalid(
                    "expect.max_collision_probability",
                    value,
                    "must lie in [0, 1]",
                ));
            }
            Some(value)
        }
    };
    let digest = match &raw.digest {
        None => None,
        Some(text) => Some(TrajectoryDigest::parse(text).ok_or_else(|| {
            check.invalid(
                "expect.digest",
                format!("\"{text}\""),
                "must be \"0x\" followed by 1 to 16 hex digits",
            )
        })?),
    };
    let trials = raw
        .trials
        .as_ref()
        .map(|t| validate_trials(check, t))
        .transpose()?;
    Ok(Expectation {
        run: RunExpectation {
            reached: raw.reached,
            termination,
            max_contacts: raw.max_contacts,
            path_length,
            min_clearance,
            max_collision_probability,
            digest,
        },
        trials,
    })
}

/// `[min, max]` with `0 <= min <= max`, both finite.
fn length_range(
    check: &Check<'_>,
    path: &str,
    range: &[f64],
) -> Result<LengthRange, ScenarioError> {
    let message = "must be [min, max] with 0 <= min <= max";
    if range.len() != 2 {
        return Err(check.invalid(path, format_vector(range), message));
    }
    let low = check.finite(&format!("{path}[0]"), range[0])?;
    let high = check.finite(&format!("{path}[1]"), range[1])?;
    if !(0.0 <= low && low <= high) {
        return Err(check.invalid(path, format_vector(range), message));
    }
    Ok(LengthRange {
        min: low,
        max: high,
    })
}

fn validate_trials(
    check: &Check<'_>,
    raw: &RawExpectTrials,
) -> Result<TrialExpectation, ScenarioError> {
    if !(1..=MAX_EXPECTED_TRIALS as i64).contains(&raw.trials) {
        return Err(check.invalid(
            "expect.trials.trials",
            raw.trials,
            &format!("must be between 1 and {MAX_EXPECTED_TRIALS}"),
        ));
    }
    let kinds = [("pnf", ControllerKind::Pnf), ("nf", ControllerKind::Nf)];
    let controllers = match (&raw.controller, &raw.controllers) {
        (Some(_), Some(_)) => {
            return Err(check.invalid(
                "expect.trials.controllers",
                "both `controller` and `controllers`",
                "give exactly one of them",
            ));
        }
        (Some(word), None) => vec![check.choice("expect.trials.controller", word, &kinds)?],
        (None, Some(words)) => {
            let mut list = Vec::with_capacity(words.len());
            for (index, word) in words.iter().enumerate() {
                let kind =
                    check.choice(&format!("expect.trials.controllers[{index}]"), word, &kinds)?;
                if list.contains(&kind) {
                    return Err(check.invalid(
                        &format!("expect.trials.controllers[{index}]"),
                        format!("\"{word}\""),
                        "is listed twice",
                    ));
                }
                list.push(kind);
            }
            if list.is_empty() {
                return Err(check.invalid("expect.trials.controllers", "[]", "must not be empty"));
            }
            list
        }
        (None, None) => Vec::new(),
    };
    let rate = |path: &str, value: Option<f64>| -> Result<Option<f64>, ScenarioError> {
        match value {
            None => Ok(None),
            Some(v) => {
                let v = check.finite(path, v)?;
                if (0.0..=1.0).contains(&v) {
                    Ok(Some(v))
                } else {
                    Err(check.invalid(path, v, "must lie in [0, 1]"))
                }
            }
        }
    };
    Ok(TrialExpectation {
        trials: raw.trials as u64,
        seed: raw.seed,
        controllers,
        failure_rate_max: rate("expect.trials.failure_rate_max", raw.failure_rate_max)?,
        reached_rate_min: rate("expect.trials.reached_rate_min", raw.reached_rate_min)?,
        path_length_mean: raw
            .path_length_mean
            .as_deref()
            .map(|range| length_range(check, "expect.trials.path_length_mean", range))
            .transpose()?,
    })
}
