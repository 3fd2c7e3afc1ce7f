//! Guards the path-risk budget's two allocations and the controller's line
//! search: an optimized allocation meets the budget, is never longer than
//! the uniform one and is what the run steers by; `risk_allocation` needs
//! `path_risk`; every commanded descent step lowers φ and the mean path of
//! a narrow passage does not zig-zag.

use nalgebra::SVector;
use pnf_core::field::{NavigationField, PnfField};
use pnf_core::threshold::Threshold;
use pnf_sim::belief::{Belief, BodyBelief};
use pnf_sim::controller::{CommandMode, Controller, ControllerConfig, ControllerLevels};
use pnf_sim::risk::{RiskPrediction, levels_and_prediction};
use pnf_sim::{ControllerKind, Scenario, ScenarioVisitor, Simulation, TypedScenario};

fn scenario_file(name: &str) -> Scenario {
    let path = format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::from_file(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// The study's levels and prediction for one controller, and the levels a
/// simulation built with them steers by.
struct Resolve(ControllerKind);

impl ScenarioVisitor for Resolve {
    type Output = (ControllerLevels, RiskPrediction, ControllerLevels);
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let k = pnf_sim::simulation::resolve_k_typed(&scenario).expect("numeric k");
        let (levels, prediction) =
            levels_and_prediction(&scenario, self.0, k).unwrap_or_else(|e| panic!("{e}"));
        let simulation = Simulation::with_levels(&scenario, 1, self.0, k, &levels)
            .unwrap_or_else(|e| panic!("{e}"));
        let used = simulation.controller_config().levels();
        (levels, prediction.expect("a budget always predicts"), used)
    }
}

// Guards the optimized allocation on the Table 1 scene (ε = 0.05): the
// joint path risk meets the budget to within the quadrature error bound,
// the plan is no longer than the uniform allocation's (a non-strict
// comparison: the search starts there and only accepts shorter plans), the
// PNF gets one level per obstacle, and the simulation steers by exactly
// the levels the study found.
#[test]
fn optimized_allocation_meets_budget_and_is_no_longer() {
    let uniform = scenario_file("paper-table1-risk05.toml");
    let optimized = scenario_file("paper-table1-risk05-optimized.toml");
    for kind in [ControllerKind::Pnf, ControllerKind::Nf] {
        let (_, flat, _) = uniform.visit(Resolve(kind));
        let (levels, spread, used) = optimized.visit(Resolve(kind));
        assert!(
            spread.path_risk <= 0.05 + spread.quadrature_error,
            "{kind:?}: {}",
            spread.path_risk
        );
        assert!(
            spread.plan_length <= flat.plan_length,
            "{kind:?}: optimized {} vs uniform {}",
            spread.plan_length,
            flat.plan_length
        );
        assert_eq!(used, levels, "{kind:?}");
        if let Some(per_obstacle) = &levels.obstacle_thresholds {
            assert_eq!(per_obstacle.len(), 2);
            assert_eq!(
                spread.obstacle_levels.as_deref(),
                Some(
                    per_obstacle
                        .iter()
                        .map(Threshold::value)
                        .collect::<Vec<_>>()
                        .as_slice()
                )
            );
        }
    }
    // On this scene the PNF gains from giving obstacle 0 (on the straight
    // line) more of the budget than obstacle 1 (measured: 0.018 vs 0.009,
    // plan 47.43 vs 47.97).
    let (levels, spread, _) = optimized.visit(Resolve(ControllerKind::Pnf));
    let per_obstacle = levels.obstacle_thresholds.expect("PNF levels are spread");
    assert!(per_obstacle[0].value() > per_obstacle[1].value());
    let (_, flat, _) = uniform.visit(Resolve(ControllerKind::Pnf));
    assert!(spread.plan_length < flat.plan_length - 0.1);
}

// Guards the scenario rule: `risk_allocation` only spreads a path-risk
// budget, so with a per-instant threshold it is an error naming the field.
#[test]
fn risk_allocation_needs_path_risk() {
    let text = r#"
dimension = 2
world_radius = 45.0
target = [20.0, 0.0]
[robot]
radius = 3.0
mean = [-20.0, 0.0]
std = 1.0
speed_limit = 8.0
[controller]
k = 4
max_collision_probability = 0.1
risk_allocation = "optimized"
"#;
    let error = Scenario::from_toml_str(text, "case.toml").expect_err("must be refused");
    let message = error.to_string();
    assert!(message.contains("case.toml"), "{message}");
    assert!(message.contains("controller.risk_allocation"), "{message}");
    assert!(message.contains("path_risk"), "{message}");
    let bad_word = text
        .replace("max_collision_probability = 0.1", "path_risk = 0.1")
        .replace("\"optimized\"", "\"greedy\"");
    let message = Scenario::from_toml_str(&bad_word, "case.toml")
        .expect_err("unknown word")
        .to_string();
    assert!(message.contains("greedy"), "{message}");
}

/// A two-obstacle passage: the straight line runs between two beliefs whose
/// Δ-regions leave a gap of about one robot diameter.
fn passage_config() -> ControllerConfig<2> {
    ControllerConfig {
        kind: ControllerKind::Pnf,
        k: 6.0,
        threshold: Threshold::MaxCollisionProbability(0.01),
        obstacle_thresholds: None,
        world_radius: 45.0,
        robot_radius: 1.0,
        obstacle_radii: vec![3.0, 3.0],
        target: SVector::<f64, 2>::new(25.0, 0.0),
        speed_limit: 5.0,
        slow_radius: 2.0,
        time_step: 0.1,
        nf_inflation: pnf_core::field::NfInflation::Combined,
        covariance_model: pnf_sim::scenario::CovarianceModel::Exact,
    }
}

fn passage_belief(robot: SVector<f64, 2>) -> Belief<2> {
    Belief {
        robot: BodyBelief::new(robot, 0.5),
        obstacles: vec![
            BodyBelief::new(SVector::<f64, 2>::new(0.0, 7.2), 1.0),
            BodyBelief::new(SVector::<f64, 2>::new(0.0, -7.2), 1.0),
        ],
    }
}

// Guards the line search on a static belief, integrating the commanded
// velocity exactly (q += v dt, as a kinematic robot with a perfect
// estimate would): every descent step raises L = ln(β/γ^k) (φ falls;
// compared exactly, the accepted rule), and consecutive commands never
// point more than 90° apart. With the line search switched off (the
// fixed-speed law) this test fails: the command reverses at step 55, in
// the gap (checked when the test was written). The start is off-axis so
// the path meets the boundary of obstacle 0 before the gap; the step
// v dt = 0.5 is about the gap's half-width.
#[test]
fn descent_steps_lower_phi_and_do_not_zig_zag() {
    let config = passage_config();
    let field = PnfField::new(&config.scene(&passage_belief(SVector::zeros())))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut controller = Controller::new(config.clone());
    let mut q = SVector::<f64, 2>::new(-25.0, 6.0);
    let mut previous: Option<SVector<f64, 2>> = None;
    let mut descents = 0;
    for step in 0..4000 {
        let (command, sample) = controller
            .command(&passage_belief(q))
            .unwrap_or_else(|e| panic!("{e}"));
        if (q - config.target).norm() < 0.05 {
            break;
        }
        assert_eq!(command.mode, CommandMode::Descent, "step {step} at {q}");
        let next = q + command.velocity * config.time_step;
        let after = field.sample(&next).unwrap_or_else(|e| panic!("{e}"));
        assert!(after.free, "step {step}: left the free set at {next}");
        assert!(
            after.log_ratio > sample.log_ratio,
            "step {step}: L {} -> {}",
            sample.log_ratio,
            after.log_ratio
        );
        if let Some(before) = previous
            && command.velocity.norm() > 0.0
        {
            assert!(
                before.dot(&command.velocity) > 0.0,
                "step {step}: command reversed at {q}"
            );
        }
        previous = Some(command.velocity);
        q = next;
        descents += 1;
    }
    assert!(
        (q - config.target).norm() < 0.05,
        "stopped at {q} after {descents} steps"
    );
}

/// Lateral sign flips of the command and steps slowed by halving (outside
/// the slow-down radius) on a kinematic run through the passage from
/// `(−25, y0)` with control period `dt`, and the path length.
fn passage_run(y0: f64, dt: f64) -> (usize, usize, f64) {
    let mut config = passage_config();
    config.time_step = dt;
    let mut controller = Controller::new(config.clone());
    let mut q = SVector::<f64, 2>::new(-25.0, y0);
    let (mut flips, mut slowed, mut path) = (0, 0, 0.0);
    let mut last_lateral = 0.0_f64;
    for _ in 0..4000 {
        if (q - config.target).norm() < 0.05 {
            break;
        }
        let (command, _) = controller
            .command(&passage_belief(q))
            .unwrap_or_else(|e| panic!("{e}"));
        let lateral = command.velocity.y;
        if lateral * last_lateral < 0.0 {
            flips += 1;
        }
        if lateral != 0.0 {
            last_lateral = lateral;
        }
        if (q - config.target).norm() > config.slow_radius
            && command.velocity.norm() < 0.99 * config.speed_limit
        {
            slowed += 1;
        }
        let next = q + command.velocity * dt;
        path += (next - q).norm();
        q = next;
    }
    assert!((q - config.target).norm() < 0.05, "y0 {y0}: stopped at {q}");
    (flips, slowed, path)
}

// Guards the averaged (Heun) step across a valley of φ: where the full
// step's end turns by more than 60°, the controller tries the mean of the
// directions at both ends before halving. Through the passage above at
// dt = 0.1 from five starts (y0 = 2…10), measured when the test was
// written: halving only, 51 lateral sign flips of the command and 11
// slowed steps in total (paths 50.38, 50.98, 51.79, 52.84, 54.20); with the
// averaged step 33 flips and 3 slowed steps (paths 50.32, 50.95, 51.75,
// 52.79, 54.10). The bounds sit between the two (halving alone fails
// both); each path may not grow by more than 0.1 % over halving's.
#[test]
fn valley_steps_follow_the_valley() {
    let halving_paths = [50.377, 50.977, 51.787, 52.839, 54.199];
    let (mut flips, mut slowed) = (0, 0);
    for (y0, halving) in [2.0, 4.0, 6.0, 8.0, 10.0].into_iter().zip(halving_paths) {
        let (f, s, path) = passage_run(y0, 0.1);
        flips += f;
        slowed += s;
        assert!(path <= halving * 1.001, "y0 {y0}: path {path} vs {halving}");
    }
    assert!(flips <= 42, "{flips} lateral flips (halving only: 51)");
    assert!(slowed <= 7, "{slowed} slowed steps (halving only: 11)");
}
