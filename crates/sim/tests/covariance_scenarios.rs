//! Scenarios with anisotropic beliefs (docs/covariance.md, "Beliefs with
//! covariance"): one test per validation error kind with the exact
//! message (file, field path, value), the parsed covariances and the
//! canonical text, the refusals of the isotropic-only settings, and the
//! closed loop (full-covariance prior, Kalman filter, truth draw).

use nalgebra::Matrix2;
use pnf_sim::scenario::{
    KChoice, Scenario, ScenarioError, ScenarioVisitor, ThresholdSpec, TypedScenario,
};
use pnf_sim::{SimError, Termination, run_scenario};

const FILE: &str = "case.toml";

/// A valid 2-D scenario with an anisotropic obstacle; tests edit it.
const VALID: &str = r#"
dimension = 2
world_radius = 30.0
target = [20.0, 0.0]

[robot]
radius = 1.0
mean = [-20.0, 0.0]
std = 0.5
speed_limit = 4.0

[[obstacles]]
radius = 2.0
mean = [0.0, 6.0]
cov = [[4.0, 1.0], [1.0, 1.0]]

[[obstacles]]
radius = 2.0
mean = [0.0, -6.0]
std = 0.8

[controller]
k = 4
max_collision_probability = 0.05
admissibility = "ignore"

[simulation]
time_limit = 20.0
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, FILE)
}

fn message(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(error) => error.to_string(),
    }
}

fn edit(from: &str, to: &str) -> String {
    assert!(VALID.contains(from), "{from:?} not in the base scenario");
    VALID.replacen(from, to, 1)
}

struct Covariances;
impl ScenarioVisitor for Covariances {
    type Output = (Option<Vec<f64>>, Vec<Option<Vec<f64>>>);
    fn visit<const N: usize>(self, s: TypedScenario<'_, N>) -> Self::Output {
        (
            s.robot_covariance().map(|c| c.as_slice().to_vec()),
            s.obstacle_covariances()
                .iter()
                .map(|c| c.map(|c| c.as_slice().to_vec()))
                .collect(),
        )
    }
}

// Guards the happy path: `cov` is kept as given, the spec's std is the
// envelope √λ_max, an isotropic std stays without covariance, and the
// scenario reports itself anisotropic.
#[test]
fn covariance_is_parsed_and_the_std_is_its_envelope() {
    let scenario = parse(VALID).expect("valid");
    assert!(scenario.is_anisotropic());
    let (robot, obstacles) = scenario.visit(Covariances);
    assert_eq!(robot, None);
    assert_eq!(obstacles[0], Some(vec![4.0, 1.0, 1.0, 1.0]));
    assert_eq!(obstacles[1], None);
    let lambda_max = (5.0 + 13.0_f64.sqrt()) / 2.0;
    assert!((scenario.obstacles()[0].std - lambda_max.sqrt()).abs() < 1e-12);
    assert_eq!(scenario.obstacles()[1].std, 0.8);
}

// Guards per-axis std: unequal entries are the diagonal covariance, equal
// ones the scalar std (no covariance: the isotropic path, bit for bit).
#[test]
fn per_axis_std_is_a_diagonal_covariance() {
    let scenario = parse(&edit("std = 0.5", "std = [0.3, 0.6]")).expect("valid");
    let (robot, _) = scenario.visit(Covariances);
    assert_eq!(robot, Some(vec![0.09, 0.0, 0.0, 0.36]));
    assert_eq!(scenario.robot().std, 0.6);
    let equal = parse(&edit("std = 0.5", "std = [0.5, 0.5]")).expect("valid");
    assert_eq!(equal.visit(Covariances).0, None);
    assert_eq!(equal.robot().std, 0.5);
    let isotropic = VALID
        .replace("cov = [[4.0, 1.0], [1.0, 1.0]]", "std = [2.0, 2.0]")
        .replace("admissibility = \"ignore\"\n", "");
    let isotropic = parse(&isotropic).expect("valid");
    assert!(!isotropic.is_anisotropic());
}

// Guards the canonical text: covariance and per-axis sensor lines appear
// only where given (isotropic texts are unchanged), exactly.
#[test]
fn canonical_text_carries_the_covariance() {
    let text = parse(VALID).expect("valid").canonical_text();
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    let line = format!(
        "obstacles[0].cov = [{},{},{},{}]",
        bits(4.0),
        bits(1.0),
        bits(1.0),
        bits(1.0)
    );
    assert!(text.contains(&line), "{text}");
    assert!(!text.contains("robot.cov"));
    assert!(!text.contains(".axes"));
    let sensed = parse(&VALID.replace(
        "[simulation]\n",
        "[sensors]\nrobot = { std = [0.2, 0.4], rate = 5.0 }\n\n[simulation]\nestimator = \"kalman\"\n",
    ))
    .expect("valid")
    .canonical_text();
    assert!(
        sensed.contains(&format!(
            "sensors.robot.axes = [{},{}]",
            bits(0.2),
            bits(0.4)
        )),
        "{sensed}"
    );
    // The same belief written as cov or as per-axis std has one text.
    let a = parse(&edit("std = 0.5", "std = [0.5, 1.0]")).expect("valid");
    let b = parse(&edit("std = 0.5", "cov = [[0.25, 0.0], [0.0, 1.0]]")).expect("valid");
    assert_eq!(a.canonical_text(), b.canonical_text());
}

// Guards giving both std and cov.
#[test]
fn std_and_cov_together() {
    assert_eq!(
        message(&edit(
            "std = 0.5",
            "std = 0.5\ncov = [[1.0, 0.0], [0.0, 1.0]]"
        )),
        "case.toml: robot.cov: give either std or cov, not both, got [[1, 0], [0, 1]]"
    );
}

// Guards giving neither.
#[test]
fn neither_std_nor_cov() {
    assert_eq!(
        message(&edit("std = 0.8\n", "")),
        "case.toml: obstacles[1].std: missing required key"
    );
}

// Guards the matrix shape: rows, then entries per row.
#[test]
fn covariance_of_the_wrong_shape() {
    assert_eq!(
        message(&edit("[[4.0, 1.0], [1.0, 1.0]]", "[[4.0, 1.0]]")),
        "case.toml: obstacles[0].cov: expected 2 components (the dimension), got 1: [[4, 1]]"
    );
    assert_eq!(
        message(&edit("[[4.0, 1.0], [1.0, 1.0]]", "[[4.0, 1.0], [1.0]]")),
        "case.toml: obstacles[0].cov[1]: expected 2 components (the dimension), got 1: [1]"
    );
}

// Guards a non-finite entry.
#[test]
fn covariance_entry_not_finite() {
    assert_eq!(
        message(&edit(
            "[[4.0, 1.0], [1.0, 1.0]]",
            "[[4.0, 1.0], [1.0, nan]]"
        )),
        "case.toml: obstacles[0].cov[1][1]: must be a finite number, got NaN"
    );
}

// Guards symmetry: the lower entry is named, with the upper one.
#[test]
fn covariance_not_symmetric() {
    assert_eq!(
        message(&edit(
            "[[4.0, 1.0], [1.0, 1.0]]",
            "[[4.0, 1.0], [0.5, 1.0]]"
        )),
        "case.toml: obstacles[0].cov[1][0]: the covariance must be symmetric, but obstacles[0].cov[0][1] = 1, got 0.5"
    );
}

// Guards positive semi-definiteness.
#[test]
fn covariance_not_positive_semi_definite() {
    assert_eq!(
        message(&edit(
            "[[4.0, 1.0], [1.0, 1.0]]",
            "[[1.0, 2.0], [2.0, 1.0]]"
        )),
        "case.toml: obstacles[0].cov: the covariance must be positive semi-definite, but it has the eigenvalue -1, got [[1, 2], [2, 1]]"
    );
}

// Guards per-axis std values: the length and each entry.
#[test]
fn per_axis_std_errors() {
    assert_eq!(
        message(&edit("std = 0.5", "std = [0.5, 0.5, 0.5]")),
        "case.toml: robot.std: expected 2 components (the dimension), got 3: [0.5, 0.5, 0.5]"
    );
    assert_eq!(
        message(&edit("std = 0.5", "std = [0.5, -0.5]")),
        "case.toml: robot.std[1]: must be >= 0, got -0.5"
    );
    assert_eq!(
        message(&edit(
            "[simulation]\n",
            "[sensors]\nobstacles = { std = [1.0], rate = 1.0 }\n\n[simulation]\n"
        )),
        "case.toml: sensors.obstacles.std: expected 2 components (the dimension), got 1: [1]"
    );
}

// Guards the settings that assume isotropic beliefs: each is refused by
// name, with the reason; those that work on star-shaped Δ-regions are not.
#[test]
fn isotropic_only_settings_are_refused() {
    assert_eq!(
        message(&edit(
            "max_collision_probability = 0.05",
            "confidence = 0.9"
        )),
        "case.toml: controller.confidence: is not supported: the scenario has anisotropic beliefs (cov, or std per axis); the paper's R_Δ assumes an isotropic belief (use max_collision_probability), got 0.9"
    );
    // A path-risk budget runs on the tube measure under Σ: accepted.
    assert!(
        parse(&edit(
            "max_collision_probability = 0.05",
            "path_risk = 0.05"
        ))
        .is_ok()
    );
    // `k = "auto"` and the admissibility gate work on the star-shaped
    // Δ-regions (pnf_core::convergence): accepted.
    assert!(parse(&edit("k = 4", "k = \"auto\"")).is_ok());
    assert!(parse(&edit("admissibility = \"ignore\"\n", "")).is_ok());
    // A per-axis sensor makes Kalman beliefs anisotropic: the same rules.
    let sensed = VALID
        .replace("cov = [[4.0, 1.0], [1.0, 1.0]]", "std = 2.0")
        .replace(
            "[simulation]\n",
            "[sensors]\nrobot = { std = [0.2, 0.4], rate = 5.0 }\n\n[simulation]\nestimator = \"kalman\"\n",
        )
        .replace("max_collision_probability = 0.05", "confidence = 0.9");
    assert!(message(&sensed).starts_with("case.toml: controller.confidence: is not supported"));
    // The checked edits apply them too.
    let scenario = parse(VALID).expect("valid");
    assert!(scenario.clone().with_k(KChoice::Auto).is_ok());
    assert!(
        scenario
            .with_threshold(ThresholdSpec::Confidence(0.9))
            .is_err()
    );
}

// Guards the closed loop on anisotropic beliefs: the prior scene carries
// the covariance, the run reaches the target between the two beliefs,
// and two runs with the same seed give the same digest.
#[test]
fn anisotropic_scenario_runs_deterministically() {
    let scenario = parse(VALID).expect("valid");
    match pnf_sim::prior_scene(&scenario, pnf_sim::scenario::ControllerKind::Pnf, 4.0) {
        pnf_sim::PriorScene::Two(scene, _) => {
            assert!(!scene.is_isotropic());
            let covariances = scene.covariances.expect("anisotropic scene");
            assert_eq!(
                covariances.obstacles[0],
                Some(Matrix2::new(4.0, 1.0, 1.0, 1.0))
            );
        }
        pnf_sim::PriorScene::Three(..) => panic!("2-D"),
    }
    let first = run_scenario(&scenario, 1, None).expect("runs");
    assert_eq!(first.termination, Termination::Reached, "{first:?}");
    let second = run_scenario(&scenario, 1, None).expect("runs");
    assert_eq!(first.digest, second.digest);
    let nf = run_scenario(&scenario, 1, Some(pnf_sim::scenario::ControllerKind::Nf)).expect("runs");
    assert!(nf.path_length > 0.0);
}

// Guards the full-covariance Kalman filter in the loop: a per-axis robot
// sensor (x precise, y coarse) under "kalman" runs, and the risk
// prediction uses the full covariances (the tube measure of
// N(μ_i, Σ_i + Σ_e)): a probability, with the planning robot's replayed
// covariance, no larger than the union bound.
#[test]
fn per_axis_sensor_with_kalman_runs_and_prediction_uses_covariances() {
    let text = VALID.replace(
        "[simulation]\n",
        "[sensors]\nrobot = { std = [0.1, 0.6], rate = 5.0 }\nobstacles = { std = [0.5, 0.2], rate = 2.0 }\n\n[simulation]\nestimator = \"kalman\"\nprocess_noise = 0.2\n",
    );
    let scenario = parse(&text).expect("valid");
    let outcome = run_scenario(&scenario, 2, None).expect("runs");
    assert_eq!(outcome.termination, Termination::Reached, "{outcome:?}");
    struct Predict;
    impl ScenarioVisitor for Predict {
        type Output = Result<pnf_sim::risk::RiskPrediction, SimError>;
        fn visit<const N: usize>(self, s: TypedScenario<'_, N>) -> Self::Output {
            let levels = s.resolve_levels(pnf_sim::scenario::ControllerKind::Pnf, 4.0)?;
            pnf_sim::risk::predict(&s, pnf_sim::scenario::ControllerKind::Pnf, 4.0, &levels)
        }
    }
    let prediction = scenario.visit(Predict).expect("predicted");
    assert!(
        prediction.path_risk > 0.0 && prediction.path_risk <= prediction.union_bound,
        "{prediction:?}"
    );
    assert!(prediction.quadrature_error < 1e-3 * prediction.path_risk.max(1e-12));
}

/// `VALID` with a range–bearing obstacle sensor and the Kalman estimator.
fn range_bearing(sensor: &str) -> String {
    VALID.replace(
        "[simulation]\n",
        &format!("[sensors]\nobstacles = {sensor}\n\n[simulation]\nestimator = \"kalman\"\n"),
    )
}

// Guards the range–bearing sensor's keys: both STDs, obstacles only, not
// with std; and the canonical text names it.
#[test]
fn range_bearing_sensor_keys() {
    let scenario = parse(&range_bearing(
        "{ range_std = 0.2, bearing_std = 0.05, rate = 2.0 }",
    ))
    .expect("valid");
    assert_eq!(scenario.sensors().obstacle_range_bearing, Some([0.2, 0.05]));
    assert_eq!(scenario.sensors().obstacles.std, 0.2);
    let bits = |v: f64| format!("{:016x}", v.to_bits());
    assert!(scenario.canonical_text().contains(&format!(
        "sensors.obstacles.range_bearing = [{},{}]",
        bits(0.2),
        bits(0.05)
    )));
    assert_eq!(
        message(&range_bearing("{ range_std = 0.2, rate = 2.0 }")),
        "case.toml: sensors.obstacles.range_std: needs bearing_std as well (a range-bearing sensor), got 0.2"
    );
    assert_eq!(
        message(&range_bearing(
            "{ std = 1.0, range_std = 0.2, bearing_std = 0.05, rate = 2.0 }"
        )),
        "case.toml: sensors.obstacles.std: give either std or range_std and bearing_std, not both, got 1"
    );
    assert_eq!(
        message(&range_bearing(
            "{ range_std = 0.2, bearing_std = 0.0, rate = 2.0 }"
        )),
        "case.toml: sensors.obstacles.bearing_std: must be > 0, got 0"
    );
    assert_eq!(
        message(&VALID.replace(
            "[simulation]\n",
            "[sensors]\nrobot = { range_std = 0.2, bearing_std = 0.05, rate = 2.0 }\n\n[simulation]\n"
        )),
        "case.toml: sensors.robot.range_std: a range-bearing sensor exists for the obstacles only (observed from the robot), got 0.2"
    );
    assert_eq!(
        message(&range_bearing("{ rate = 2.0 }")),
        "case.toml: sensors.obstacles.std: missing required key"
    );
}

// Guards the EKF in the loop: an isotropic prior (std 0.8) observed by a
// precise range and a coarse bearing becomes anisotropic, tighter along
// the line of sight from the robot than across it (the robot's own
// uncertainty entering as measurement noise), and the run reaches the
// target.
#[test]
fn range_bearing_beliefs_become_anisotropic() {
    let text = range_bearing("{ range_std = 0.05, bearing_std = 0.1, rate = 2.0 }");
    let scenario = parse(&text).expect("valid");
    let mut simulation =
        pnf_sim::Simulation::<2>::from_scenario(&scenario, 4, None).expect("builds");
    simulation.step().expect("step");
    let belief = simulation.belief().obstacles[1];
    let sigma = belief
        .covariance
        .expect("anisotropic after one measurement");
    let robot = simulation.belief().robot.mean;
    let sight = (belief.mean - robot).normalize();
    let across = nalgebra::Vector2::new(-sight.y, sight.x);
    let along_variance = (sight.transpose() * sigma * sight)[0];
    let across_variance = (across.transpose() * sigma * across)[0];
    // Along the line of sight the range (0.05²) plus the robot's own
    // variance (0.5²) is fused with the prior 0.8²: 0.64·0.2525/0.8925 =
    // 0.1811; across it the bearing at ~13 m is far coarser.
    assert!(
        (along_variance - 0.1811).abs() < 0.005 && across_variance > 2.5 * along_variance,
        "along {along_variance}, across {across_variance}"
    );
    let outcome = run_scenario(&scenario, 4, None).expect("runs");
    assert_eq!(outcome.termination, Termination::Reached, "{outcome:?}");
}

// Guards `[controller] covariance_model`: an unknown word is an error
// naming the field and the value; "largest_eigenvalue" is in the canonical
// text (and "exact", the default, is not, so existing fingerprints stay).
#[test]
fn covariance_model_is_validated_and_canonical() {
    let bad = message(&edit(
        "admissibility = \"ignore\"",
        "admissibility = \"ignore\"\ncovariance_model = \"trace\"",
    ));
    assert!(
        bad.contains("case.toml")
            && bad.contains("controller.covariance_model")
            && bad.contains("trace"),
        "{bad}"
    );
    let substitute = parse(&edit(
        "admissibility = \"ignore\"",
        "admissibility = \"ignore\"\ncovariance_model = \"largest_eigenvalue\"",
    ))
    .expect("valid")
    .canonical_text();
    assert!(
        substitute.contains("controller.covariance_model = largest_eigenvalue"),
        "{substitute}"
    );
    let exact = parse(&edit(
        "admissibility = \"ignore\"",
        "admissibility = \"ignore\"\ncovariance_model = \"exact\"",
    ))
    .expect("valid")
    .canonical_text();
    assert_eq!(exact, parse(VALID).expect("valid").canonical_text());
}

// Guards the λ_max I substitute: with `covariance_model =
// "largest_eigenvalue"` an obstacle believed N(μ, diag(4, 1)) steers the
// robot exactly as the isotropic belief of std 2 = √λ_max does (the same
// given truth, so the trajectories and digests are identical bit for
// bit), while the exact model steers differently (its digest differs).
#[test]
fn largest_eigenvalue_model_is_the_isotropic_substitute() {
    let given =
        "[truth]\nmode = \"given\"\nrobot = [-20.0, 0.0]\nobstacles = [[0.0, 6.0], [0.0, -6.0]]\n";
    let with = |obstacle: &str, model: &str| {
        let text = format!(
            "{}{given}",
            edit("cov = [[4.0, 1.0], [1.0, 1.0]]", obstacle).replace(
                "admissibility = \"ignore\"",
                &format!("admissibility = \"ignore\"\ncovariance_model = \"{model}\""),
            )
        );
        let scenario = parse(&text).unwrap_or_else(|e| panic!("{e}"));
        run_scenario(&scenario, 1, None).unwrap_or_else(|e| panic!("{e}"))
    };
    let substitute = with("cov = [[4.0, 0.0], [0.0, 1.0]]", "largest_eigenvalue");
    let isotropic = with("std = 2.0", "exact");
    let exact = with("cov = [[4.0, 0.0], [0.0, 1.0]]", "exact");
    assert_eq!(
        substitute.digest, isotropic.digest,
        "{substitute:?}\n{isotropic:?}"
    );
    assert_eq!(substitute.path_length, isotropic.path_length);
    assert_ne!(exact.digest, isotropic.digest, "{exact:?}");
}
