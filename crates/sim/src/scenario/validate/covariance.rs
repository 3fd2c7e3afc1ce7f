//! What a scenario with anisotropic beliefs (a `cov`, a per-axis `std` of
//! a body, or a per-axis sensor with the Kalman estimator) may ask for:
//! only what handles a full covariance. The confidence threshold (the
//! paper's `R_Δ`, an isotropic construction) is refused here rather than
//! computed on isotropic numbers; `k = "auto"` and the admissibility gate
//! work on the star-shaped Δ-regions (`pnf_core::convergence`), a
//! path-risk budget on the tube measure under Σ (`pnf_core::risk`).

use super::super::error::ScenarioError;
use super::super::{ControllerSpec, ThresholdSpec};
use super::check::Check;

/// Why an anisotropic scenario cannot use a key.
const REASON: &str = "the scenario has anisotropic beliefs (cov, or std per axis)";

/// Refuses the controller settings that assume isotropic beliefs.
pub(super) fn supported(
    check: &Check<'_>,
    controller: &ControllerSpec,
) -> Result<(), ScenarioError> {
    threshold(check, controller.threshold)?;
    Ok(())
}

/// Only `max_collision_probability` is defined for anisotropic beliefs.
pub(crate) fn threshold(check: &Check<'_>, threshold: ThresholdSpec) -> Result<(), ScenarioError> {
    match threshold {
        ThresholdSpec::MaxCollisionProbability(_) => Ok(()),
        ThresholdSpec::Confidence(c) => Err(check.invalid(
            "controller.confidence",
            c,
            &format!("is not supported: {REASON}; the paper's R_Δ assumes an isotropic belief (use max_collision_probability)"),
        )),
        ThresholdSpec::PathRisk { .. } => Ok(()),
    }
}
