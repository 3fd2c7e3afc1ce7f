//! An optimized risk allocation: `[controller] path_risk = ε` with
//! `risk_allocation = "optimized"` gives each obstacle its own per-instant
//! level Δ_i so that the plan's path risk `1 − Π(1 − P_i) ≤ ε` while the
//! plan gets as short as the search can make it.
//!
//! **Which sum is budgeted.** Iterative risk allocation usually budgets
//! the union bound `Σ_i P_i ≤ ε` (Boole), because its risks are not known
//! to be independent. Here the obstacles' positions are independent by
//! construction, so the joint risk is exact, and it is the number the
//! uniform budget, `pnf risk` and the trials report. Budgeting the union
//! instead would start the search from a stricter uniform level than
//! `risk_allocation = "uniform"` and could end with a longer plan when no
//! exchange helps (on the Table 1 NF it did, by 0.1 %). The union bound is
//! reported beside the joint risk; it exceeds it by `O(Σ P_i P_j)`.
//!
//! Rule (iterative risk allocation in the sense of Ono & Williams 2008 and
//! Blackmore et al. 2011, adapted to levels that shape a path): the knobs
//! are the levels `x_i = ln Δ_i` (each within `[ln 1e-6, ln 0.5]`); the
//! constraint is on the plan they produce, `J(x) = 1 − Π_i (1 −
//! P_i(plan(x))) ≤ ε`, with the plan reaching the target, the scene
//! admissible at `x` (when the file requires admissibility), and the plan
//! still reaching when the robot variance is at the peak of its filter
//! cycle ([`super::planning::peak_variance`]: a passage that closes
//! between two fixes stalls the closed loop). The search
//!
//! 1. starts from the uniform allocation of [`super::budget`];
//! 2. proposes, for every obstacle `i` and both directions, to move risk
//!    to or from it: `x_i ± h`, then shifts *all* levels by a common `t`
//!    (bisection, [`SHIFT_BISECTIONS`] steps, between a shift known to
//!    meet the budget and one that may not) so that the budget is used
//!    again — raising one obstacle's level pays for it with everyone
//!    else's, lowering it lends its share to everyone else;
//! 3. accepts the proposal whose plan is shortest if it is shorter than
//!    the current one by more than [`MIN_GAIN`] (relative), otherwise
//!    halves `h` (from `ln 4` down to `ln 1.1`, at most [`ROUNDS`] rounds).
//!
//! Every accepted allocation meets the budget, and the first one is the
//! uniform allocation, so the plan is never longer than the uniform one. It is a local search: it finds the exchange of risk between
//! obstacles that shortens the plan (Ono & Williams' "move risk from
//! inactive to active constraints"), not a global optimum. The world
//! boundary keeps the uniform start's level.
//!
//! **What is guaranteed.** As for the uniform budget ([`super::budget`]):
//! `1 − Π(1 − P_i) ≤ ε` holds for the *plan on the planning belief*
//! ([`super::planning`]). A
//! Kalman-localised robot and obstacle sensors change the belief during the
//! run; the realised failure rate is checked against the prediction in
//! docs/risk.md.

use pnf_core::threshold::Threshold;

use super::{RiskPrediction, predict_on};
use crate::controller::ControllerLevels;
use crate::error::SimError;
use crate::scenario::{ControllerKind, TypedScenario};

/// Rounds of proposals at most.
pub const ROUNDS: usize = 12;
/// Bisection steps of the common shift per proposal.
pub const SHIFT_BISECTIONS: usize = 7;
/// A proposal is accepted if it shortens the plan by more than this
/// fraction of its length.
pub const MIN_GAIN: f64 = 1e-3;

/// The largest and smallest level the search uses.
const LEVEL_RANGE: (f64, f64) = (1e-6, 0.5);

/// The optimized allocation of `budget` for `kind` with exponent `k` and
/// the prediction at it; fails like [`super::budget::level_for_budget`]
/// when not even a uniform level meets the budget.
pub fn allocate<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    kind: ControllerKind,
    k: f64,
    budget: f64,
) -> Result<RiskPrediction, SimError> {
    let start = super::budget::level_for_budget(scenario, kind, k, budget)?;
    let count = scenario.obstacles().len();
    if count < 2 {
        // One obstacle (or none): one level is all there is to allocate.
        return Ok(start);
    }
    let world = start.levels.threshold;
    let belief = super::planning::planning_belief(scenario);
    let mut peak = belief.clone();
    peak.robot = super::planning::peak_belief(scenario);
    let (low, high) = (LEVEL_RANGE.0.ln(), LEVEL_RANGE.1.ln());
    let evaluate = |x: &[f64]| -> Option<RiskPrediction> {
        let levels = ControllerLevels {
            threshold: world,
            obstacle_thresholds: Some(
                x.iter()
                    .map(|&v| Threshold::MaxCollisionProbability(v.clamp(low, high).exp()))
                    .collect(),
            ),
        };
        let prediction = predict_on(scenario, kind, k, &levels, &belief).ok()?;
        let admissible = crate::simulation::setup::check_admissible(
            scenario,
            &scenario.controller_config(kind, k).with_levels(&levels),
            &belief,
        )
        .is_ok();
        if !admissible || prediction.plan_stop != "reached" {
            return None;
        }
        // The passage the plan takes must stay open when the Δ-regions
        // are at their widest (the variance just before a fix).
        if peak.robot.variance > belief.robot.variance {
            let wide = predict_on(scenario, kind, k, &levels, &peak).ok()?;
            if wide.plan_stop != "reached" {
                return None;
            }
        }
        Some(prediction)
    };
    let meets = |p: &RiskPrediction| p.path_risk <= budget;
    let shifted =
        |x: &[f64], t: f64| -> Vec<f64> { x.iter().map(|v| (v + t).clamp(low, high)).collect() };
    let mut x = vec![world.value().ln(); count];
    let mut best = match evaluate(&x) {
        Some(p) if meets(&p) => p,
        // The uniform start is the same plan without per-obstacle levels;
        // if the per-obstacle form disagrees, keep the uniform one.
        _ => return Ok(start),
    };
    let mut step = 4f64.ln();
    for _ in 0..ROUNDS {
        let mut proposal: Option<(Vec<f64>, RiskPrediction)> = None;
        for i in 0..count {
            for direction in [1.0, -1.0] {
                let mut moved = x.clone();
                moved[i] = (moved[i] + direction * step).clamp(low, high);
                if moved[i] == x[i] {
                    continue;
                }
                // Raising x_i: t = −step is at or below the current levels
                // everywhere (meets the budget unless a plan fails), t = 0
                // may not. Lowering x_i: t = 0 meets, t = +step may not.
                let (mut ok, mut bad) = if direction > 0.0 {
                    (-step, 0.0)
                } else {
                    (0.0, step)
                };
                let mut found = evaluate(&shifted(&moved, ok)).filter(meets);
                if found.is_none() {
                    continue;
                }
                if let Some(p) = evaluate(&shifted(&moved, bad)).filter(meets) {
                    ok = bad;
                    found = Some(p);
                } else {
                    for _ in 0..SHIFT_BISECTIONS {
                        let middle = 0.5 * (ok + bad);
                        match evaluate(&shifted(&moved, middle)).filter(meets) {
                            Some(p) => {
                                ok = middle;
                                found = Some(p);
                            }
                            None => bad = middle,
                        }
                    }
                }
                let Some(prediction) = found else { continue };
                let better = proposal
                    .as_ref()
                    .map_or(best.plan_length, |(_, p)| p.plan_length);
                if prediction.plan_length < better {
                    proposal = Some((shifted(&moved, ok), prediction));
                }
            }
        }
        match proposal {
            Some((next, prediction))
                if prediction.plan_length < best.plan_length * (1.0 - MIN_GAIN) =>
            {
                x = next;
                best = prediction;
            }
            _ => {
                step *= 0.5;
                if step < 1.1f64.ln() {
                    break;
                }
            }
        }
    }
    if best.plan_length < start.plan_length {
        Ok(best)
    } else {
        Ok(start)
    }
}
