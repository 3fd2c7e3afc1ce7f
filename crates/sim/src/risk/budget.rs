//! A path-risk budget: `[controller] path_risk = ε` chooses the per-instant
//! level so that the predicted path risk of the plan is at most ε.
//!
//! Rule: the level is a `max_collision_probability` Δ for both fields (the
//! PNF's free-set boundary `p_i = Δ`; the NF's inflation
//! `z = Φ⁻¹(1 − Δ/2)`, so one number orders both). The predicted risk
//! ([`super::predict`]) grows with Δ, but small levels can make the scene
//! inadmissible (the start inside a Δ-region) or the plan fail, so the
//! search first scans a logarithmic grid of [`GRID`] levels from 0.5 down
//! to 1e-6, takes the largest level whose plan reaches the target within
//! the budget, and then bisects (in log Δ, [`BISECTIONS`] steps) between it
//! and the next larger grid level. The result is the largest level found
//! that meets the budget; the error names the smallest risk reached when
//! no level does.
//!
//! **What is guaranteed.** The budget bounds the *predicted* risk of the
//! *plan on the predicted belief*. The run then steers on the belief it
//! actually has: with static beliefs that is the plan (up to the
//! controller's step); with a Kalman-localised robot the early, still
//! uncertain part of the run differs, and obstacle sensors change the
//! field during the run (the prediction ignores them, which is
//! conservative). The calibration in docs/risk.md shows how close the
//! realised failure rate comes on the bundled scenes.

use pnf_core::threshold::Threshold;

use super::{RiskPrediction, predict};
use crate::controller::ControllerLevels;
use crate::error::SimError;
use crate::scenario::{ControllerKind, RiskAllocation, TypedScenario};

/// Levels of the initial scan.
pub const GRID: usize = 14;
/// Bisection steps after the scan.
pub const BISECTIONS: usize = 12;

/// The levels for a path-risk `budget` spread by `allocation`, and the
/// prediction at them: [`level_for_budget`] (uniform) or
/// [`super::allocation::allocate`] (optimized).
pub fn levels_for_budget<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    budget: f64,
    allocation: RiskAllocation,
) -> Result<RiskPrediction, SimError> {
    match allocation {
        RiskAllocation::Uniform => level_for_budget(scenario, kind, k, budget),
        RiskAllocation::Optimized => super::allocation::allocate(scenario, kind, k, budget),
    }
}

/// The largest level Δ whose prediction's joint path risk meets `budget`,
/// and that prediction.
pub fn level_for_budget<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    budget: f64,
) -> Result<RiskPrediction, SimError> {
    uniform_level(scenario, kind, k, budget, |p| p.path_risk)
}

/// The largest level Δ whose prediction has `risk(prediction) ≤ budget`.
fn uniform_level<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    budget: f64,
    risk: fn(&RiskPrediction) -> f64,
) -> Result<RiskPrediction, SimError> {
    let meets = |delta: f64| -> Option<RiskPrediction> {
        let prediction = predict(
            scenario,
            kind,
            k,
            &ControllerLevels::uniform(Threshold::MaxCollisionProbability(delta)),
        )
        .ok()?;
        (prediction.plan_stop == "reached" && risk(&prediction) <= budget).then_some(prediction)
    };
    let (high, low) = (0.5f64.ln(), 1e-6f64.ln());
    let level = |i: usize| (high + (low - high) * i as f64 / (GRID - 1) as f64).exp();
    let mut best: Option<(usize, RiskPrediction)> = None;
    let mut smallest_risk: Option<f64> = None;
    let mut smallest_reaching: Option<usize> = None;
    let reaching = |delta: f64| -> Option<RiskPrediction> {
        predict(
            scenario,
            kind,
            k,
            &ControllerLevels::uniform(Threshold::MaxCollisionProbability(delta)),
        )
        .ok()
        .filter(|p| p.plan_stop == "reached")
    };
    for i in 0..GRID {
        let Some(prediction) = reaching(level(i)) else {
            continue;
        };
        smallest_reaching = Some(i);
        smallest_risk = Some(smallest_risk.map_or(risk(&prediction), |r| r.min(risk(&prediction))));
        if risk(&prediction) <= budget {
            best = Some((i, prediction));
            break;
        }
    }
    // No grid level meets the budget: the smallest reaching level may lie
    // between the last grid level whose plan reaches and the next one
    // (where the start or target falls into a Δ-region); bisect there.
    if best.is_none()
        && let Some(i) = smallest_reaching
        && i + 1 < GRID
    {
        let (mut ok, mut bad) = (level(i).ln(), level(i + 1).ln());
        for _ in 0..BISECTIONS {
            let middle = 0.5 * (ok + bad);
            match reaching(middle.exp()) {
                Some(prediction) => {
                    ok = middle;
                    smallest_risk =
                        Some(smallest_risk.map_or(risk(&prediction), |r| r.min(risk(&prediction))));
                    if risk(&prediction) <= budget {
                        return Ok(prediction);
                    }
                }
                None => bad = middle,
            }
        }
    }
    let Some((index, mut found)) = best else {
        return Err(SimError::NoLevelMeetsBudget {
            file: scenario.file().to_string(),
            controller: kind,
            budget,
            smallest_risk,
        });
    };
    if index > 0 {
        let (mut ok, mut bad) = (level(index).ln(), level(index - 1).ln());
        for _ in 0..BISECTIONS {
            let middle = 0.5 * (ok + bad);
            match meets(middle.exp()) {
                Some(prediction) => {
                    ok = middle;
                    found = prediction;
                }
                None => bad = middle,
            }
        }
    }
    Ok(found)
}
