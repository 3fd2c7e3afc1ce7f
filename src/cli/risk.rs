//! `pnf risk SCENARIO [--controller pnf|nf] [--json]`: the predicted
//! path-level collision probability of a scenario's plan, before any run
//! (`pnf_sim::risk`): per obstacle and joint (obstacles independent, and
//! the union bound), the probability that the true start already overlaps
//! an obstacle, the largest per-instant believed probability along the plan
//! beside the nominal threshold, and for `path_risk = ε` the level found.
//!
//! The tube measure is a deterministic quadrature: the JSON has no
//! `path_risk_interval`; `quadrature_error` bounds its error instead.

use anyhow::Result;
use pnf_sim::risk::RiskPrediction;
use pnf_sim::{ControllerKind, Scenario, ScenarioVisitor, TypedScenario};
use serde_json::json;
use std::io::Write;
use std::path::Path;

/// Runs the command: one prediction per controller asked for (default: the
/// scenario's own).
pub fn run(
    path: &Path,
    controller: Option<ControllerKind>,
    json: bool,
    mut out: impl Write,
) -> Result<()> {
    let scenario = Scenario::from_file(path)?;
    let kind = controller.unwrap_or(scenario.controller().kind);
    let prediction = scenario.visit(Predict(kind))?;
    if json {
        let value = prediction_json(&scenario, kind, &prediction);
        serde_json::to_writer_pretty(&mut out, &value)?;
        writeln!(out)?;
        return Ok(());
    }
    for line in describe(&scenario, kind, &prediction) {
        writeln!(out, "{line}")?;
    }
    Ok(())
}

/// The `--json` form of a prediction (also `pnf check --json`'s `risk`).
pub fn prediction_json(
    scenario: &Scenario,
    kind: ControllerKind,
    prediction: &RiskPrediction,
) -> serde_json::Value {
    let nominal = scenario.controller().threshold;
    json!({
        "scenario": scenario.file(),
        "controller": kind.as_str(),
        "k": prediction.k,
        "threshold": { "key": nominal.key(), "value": nominal.value() },
        "level": { "key": prediction.threshold_mode, "value": prediction.threshold_value },
        "obstacle_levels": prediction.obstacle_levels,
        "planning_robot_std": prediction.planning_robot_std,
        "plan": {
            "stop": prediction.plan_stop,
            "length": prediction.plan_length,
            "points": prediction.plan_points,
        },
        "path_risk": prediction.path_risk,
        "union_bound": prediction.union_bound,
        "per_obstacle": prediction.per_obstacle,
        "quadrature_error": prediction.quadrature_error,
        "start_overlap": prediction.start_overlap,
        "max_instant_probability": prediction.max_instant_probability,
    })
}

/// The text report.
pub fn describe(scenario: &Scenario, kind: ControllerKind, p: &RiskPrediction) -> Vec<String> {
    let nominal = scenario.controller().threshold;
    let mut lines = vec![
        format!(
            "{}: {} plan (k = {}, {} = {}), planned with robot STD {:.3}: {}, length {:.3}",
            scenario.file(),
            kind.as_str(),
            p.k,
            p.threshold_mode,
            p.threshold_value,
            p.planning_robot_std,
            p.plan_stop,
            p.plan_length
        ),
        format!(
            "  path risk {:.4} (union bound {:.4}, quadrature error ≤ {:.1e}); the file's {} = {}",
            p.path_risk,
            p.union_bound,
            p.quadrature_error,
            nominal.key(),
            nominal.value()
        ),
    ];
    for (index, risk) in p.per_obstacle.iter().enumerate() {
        match p.obstacle_levels.as_ref().and_then(|l| l.get(index)) {
            Some(level) => lines.push(format!(
                "    obstacles[{index}]: {risk:.4} (its own level {} = {level:.6})",
                p.threshold_mode
            )),
            None => lines.push(format!("    obstacles[{index}]: {risk:.4}")),
        }
    }
    lines.push(format!(
        "  start already overlapping an obstacle: {:.4}",
        p.start_overlap
    ));
    lines.push(format!(
        "  largest per-instant believed probability along the plan: {:.4} (threshold {} = {})",
        p.max_instant_probability, p.threshold_mode, p.threshold_value
    ));
    lines
}

/// The prediction at the scenario's dimension, with its own k and level.
struct Predict(ControllerKind);

impl ScenarioVisitor for Predict {
    type Output = Result<RiskPrediction>;
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let k = pnf_sim::simulation::resolve_k_typed(&scenario)?;
        let levels = scenario.resolve_levels(self.0, k)?;
        Ok(pnf_sim::risk::predict(&scenario, self.0, k, &levels)?)
    }
}
