//! `[controller]`: kind, exponent, threshold, slow-down and admissibility.

use super::super::error::ScenarioError;
use super::super::raw::{RawController, RawK};
use super::super::{
    AdmissibilityPolicy, ControllerKind, ControllerSpec, CovarianceModel, KChoice, RiskAllocation,
    ThresholdSpec,
};
use super::check::Check;
use pnf_core::field::NfInflation;

/// The `[controller]` table; `slow_radius` defaults to 5 × `target_tolerance`.
pub(super) fn controller(
    check: &Check<'_>,
    raw: &RawController,
    target_tolerance: f64,
) -> Result<ControllerSpec, ScenarioError> {
    let kind = match &raw.kind {
        None => ControllerKind::Pnf,
        Some(word) => check.choice(
            "controller.kind",
            word,
            &[("pnf", ControllerKind::Pnf), ("nf", ControllerKind::Nf)],
        )?,
    };
    let k = match &raw.k {
        RawK::Number(value) => KChoice::Value(k_value(check, *value)?),
        RawK::Word(word) if word == "auto" => KChoice::Auto,
        RawK::Word(word) => {
            return Err(check.invalid(
                "controller.k",
                format!("\"{word}\""),
                "must be a number >= 1 or \"auto\"",
            ));
        }
    };
    let given: Vec<(&str, f64)> = [
        ("max_collision_probability", raw.max_collision_probability),
        ("confidence", raw.confidence),
        ("path_risk", raw.path_risk),
    ]
    .into_iter()
    .filter_map(|(key, value)| value.map(|v| (key, v)))
    .collect();
    let one_of = "give exactly one of `max_collision_probability`, `confidence` and `path_risk`";
    let threshold = match given.as_slice() {
        [("max_collision_probability", delta)] => ThresholdSpec::MaxCollisionProbability(
            check.open_unit("controller.max_collision_probability", *delta)?,
        ),
        [("confidence", c)] => {
            ThresholdSpec::Confidence(check.open_unit("controller.confidence", *c)?)
        }
        [(_, epsilon)] => {
            let epsilon = check.open_unit("controller.path_risk", *epsilon)?;
            if k == KChoice::Auto {
                return Err(check.invalid(
                    "controller.k",
                    "\"auto\"",
                    "cannot be combined with path_risk (the level search needs a fixed k; run `pnf check` to find one)",
                ));
            }
            let allocation = match &raw.risk_allocation {
                None => RiskAllocation::Uniform,
                Some(word) => check.choice(
                    "controller.risk_allocation",
                    word,
                    &[
                        ("uniform", RiskAllocation::Uniform),
                        ("optimized", RiskAllocation::Optimized),
                    ],
                )?,
            };
            ThresholdSpec::PathRisk {
                budget: epsilon,
                allocation,
            }
        }
        [] => return Err(check.invalid("controller", "neither", one_of)),
        several => {
            let listed: Vec<String> = several
                .iter()
                .map(|(key, v)| format!("{key} = {v}"))
                .collect();
            return Err(check.invalid("controller", listed.join(" and "), one_of));
        }
    };
    if let (Some(word), false) = (
        &raw.risk_allocation,
        matches!(threshold, ThresholdSpec::PathRisk { .. }),
    ) {
        return Err(check.invalid(
            "controller.risk_allocation",
            format!("{word:?}"),
            "applies only with `path_risk` (it spreads a path-risk budget over the obstacles)",
        ));
    }
    let slow_radius = match raw.slow_radius {
        Some(value) => check.positive("controller.slow_radius", value)?,
        None => 5.0 * target_tolerance,
    };
    let admissibility = match &raw.admissibility {
        None => AdmissibilityPolicy::Require,
        Some(word) => check.choice(
            "controller.admissibility",
            word,
            &[
                ("require", AdmissibilityPolicy::Require),
                ("ignore", AdmissibilityPolicy::Ignore),
            ],
        )?,
    };
    let nf_inflation = match &raw.nf_inflation {
        None => NfInflation::Combined,
        Some(word) => check.choice(
            "controller.nf_inflation",
            word,
            &[
                ("combined", NfInflation::Combined),
                ("obstacle", NfInflation::Obstacle),
                ("uniform", NfInflation::Uniform),
            ],
        )?,
    };
    let covariance_model = match &raw.covariance_model {
        None => CovarianceModel::Exact,
        Some(word) => check.choice(
            "controller.covariance_model",
            word,
            &[
                ("exact", CovarianceModel::Exact),
                ("largest_eigenvalue", CovarianceModel::LargestEigenvalue),
            ],
        )?,
    };
    Ok(ControllerSpec {
        kind,
        k,
        threshold,
        slow_radius,
        admissibility,
        nf_inflation,
        covariance_model,
    })
}

/// `controller.k` as a number: finite and >= 1.
pub(super) fn k_value(check: &Check<'_>, value: f64) -> Result<f64, ScenarioError> {
    let value = check.finite("controller.k", value)?;
    if value < 1.0 {
        return Err(check.invalid("controller.k", value, "must be a number >= 1 or \"auto\""));
    }
    Ok(value)
}
