//! Scenario validation, one error kind per test: each asserts the exact
//! message, which must name the file, the field path and the value.

use pnf_sim::Termination;
use pnf_sim::scenario::{
    ControllerKind, EstimatorKind, KChoice, PhysicsKind, Scenario, ScenarioError, SensorSpec,
    ThresholdSpec, TruthMode,
};

const FILE: &str = "case.toml";

/// A valid 2-D scenario with three obstacles; tests edit it textually.
const VALID: &str = r#"
dimension = 2
world_radius = 45.0
target = [30.0, 0.0]

[robot]
radius = 3.0
mean = [-30.0, 0.0]
std = 4.0
speed_limit = 5.0

[[obstacles]]
radius = 4.0
mean = [0.0, 12.0]
std = 6.0

[[obstacles]]
radius = 4.0
mean = [0.0, -12.0]
std = 5.0

[[obstacles]]
radius = 2.0
mean = [15.0, 20.0]
std = 4.0

[controller]
k = 5
max_collision_probability = 0.1
"#;

fn parse(text: &str) -> Result<Scenario, ScenarioError> {
    Scenario::from_toml_str(text, FILE)
}

/// The error message for `text`, which must be invalid.
fn message(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("expected an error for:\n{text}"),
        Err(error) => error.to_string(),
    }
}

/// `VALID` with the first occurrence of `from` replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert!(VALID.contains(from), "{from:?} not in the base scenario");
    VALID.replacen(from, to, 1)
}

/// `VALID` with the third obstacle's line `from` replaced by `to`.
fn edit_third_obstacle(from: &str, to: &str) -> String {
    let start = VALID.find("radius = 2.0").expect("third obstacle");
    let (head, tail) = VALID.split_at(start);
    format!("{head}{}", tail.replacen(from, to, 1))
}

// Guards the happy path: the base file parses to the expected values and
// the defaults are the documented ones.
#[test]
fn valid_scenario_and_defaults() {
    let scenario = parse(VALID).expect("valid");
    assert_eq!(scenario.dimension().get(), 2);
    assert_eq!(scenario.obstacles().len(), 3);
    assert_eq!(scenario.obstacles()[2].std, 4.0);
    assert_eq!(scenario.target_tolerance(), 0.5);
    assert_eq!(scenario.seed(), 0);
    assert_eq!(scenario.controller().kind, ControllerKind::Pnf);
    assert_eq!(scenario.controller().k, KChoice::Value(5.0));
    assert_eq!(
        scenario.controller().threshold,
        ThresholdSpec::MaxCollisionProbability(0.1)
    );
    assert_eq!(scenario.controller().slow_radius, 2.5);
    assert_eq!(scenario.sensors().robot, SensorSpec::OFF);
    assert_eq!(scenario.simulation().estimator, EstimatorKind::Static);
    assert_eq!(scenario.simulation().physics, PhysicsKind::Kinematic);
    assert_eq!(scenario.simulation().time_step, 0.01);
    assert_eq!(scenario.simulation().time_limit, 60.0);
    assert_eq!(scenario.truth(), TruthMode::Sampled);
    assert_eq!(scenario.expect(), &pnf_sim::Expectation::default());
    assert_eq!(scenario.max_steps(), 6000);
}

// Guards that an empty obstacle list (no [[obstacles]] at all) is valid.
#[test]
fn empty_obstacle_list_is_valid() {
    let text = VALID
        .split("[[obstacles]]")
        .next()
        .expect("head")
        .to_string()
        + "[controller]\nk = 2\nconfidence = 0.9\n";
    let scenario = parse(&text).expect("valid without obstacles");
    assert!(scenario.obstacles().is_empty());
    assert_eq!(
        scenario.controller().threshold,
        ThresholdSpec::Confidence(0.9)
    );
}

// Guards the full set of optional tables and their parsed values.
#[test]
fn every_optional_table() {
    let text = format!(
        "{VALID}\n{}",
        r#"
[sensors]
robot = { std = 0.5, rate = 10.0 }
obstacles = { std = 1.0, rate = 2 }

[simulation]
estimator = "kalman"
process_noise = 0.2
physics = "dynamic"
time_step = 0.02
time_limit = 30

[truth]
mode = "given"
robot = [-29.0, 1.0]
obstacles = [[0.0, 11.0], [1.0, -12.0], [15.0, 21.0]]

[expect]
reached = true
termination = "left_world"
max_contacts = 2
path_length = [60.0, 70.5]
min_clearance = -0.5
max_collision_probability = 0.2
digest = "0x00000000DEADBEEF"
"#
    );
    let scenario = parse(&text).expect("valid");
    assert_eq!(
        scenario.sensors().obstacles,
        SensorSpec {
            std: 1.0,
            rate: 2.0
        }
    );
    assert_eq!(scenario.simulation().estimator, EstimatorKind::Kalman);
    assert_eq!(scenario.simulation().physics, PhysicsKind::Dynamic);
    assert_eq!(scenario.simulation().time_limit, 30.0);
    assert_eq!(scenario.truth(), TruthMode::Given);
    /// The given truth as plain vectors, read at the scenario's dimension.
    struct GivenTruth;
    impl pnf_sim::ScenarioVisitor for GivenTruth {
        type Output = Option<(Vec<f64>, Vec<Vec<f64>>)>;
        fn visit<const N: usize>(self, scenario: pnf_sim::TypedScenario<'_, N>) -> Self::Output {
            scenario.given_truth().map(|truth| {
                (
                    truth.robot.as_slice().to_vec(),
                    truth
                        .obstacles
                        .iter()
                        .map(|o| o.as_slice().to_vec())
                        .collect(),
                )
            })
        }
    }
    assert_eq!(
        scenario.visit(GivenTruth),
        Some((
            vec![-29.0, 1.0],
            vec![vec![0.0, 11.0], vec![1.0, -12.0], vec![15.0, 21.0]]
        ))
    );
    let expect = &scenario.expect().run;
    assert_eq!(expect.reached, Some(true));
    assert_eq!(expect.termination, Some(Termination::LeftWorld));
    assert_eq!(expect.max_contacts, Some(2));
    assert_eq!(
        expect.path_length,
        Some(pnf_sim::expect::LengthRange {
            min: 60.0,
            max: 70.5
        })
    );
    assert_eq!(expect.min_clearance, Some(-0.5));
    assert_eq!(expect.max_collision_probability, Some(0.2));
    assert_eq!(
        expect.digest,
        Some(pnf_sim::TrajectoryDigest::from_value(0xdead_beef))
    );
}

// Guards TOML syntax errors: file, line and column of the parser's report.
#[test]
fn syntax_error() {
    assert_eq!(
        message(&edit("world_radius = 45.0", "world_radius 45.0")),
        "case.toml:3:14: TOML syntax error: key with no value, expected `=`, in line `world_radius 45.0`"
    );
}

// Guards unknown keys: the path of the key, its position and the allowed keys.
#[test]
fn unknown_key() {
    assert_eq!(
        message(&edit(
            "speed_limit = 5.0",
            "speed_limit = 5.0\ncolour = \"red\""
        )),
        "case.toml:11:1: robot.colour: unknown key `colour` (allowed here: `radius`, `mean`, `std`, `speed_limit`, `cov`)"
    );
}

// Guards unknown keys inside an array of tables: the index is in the path.
#[test]
fn unknown_key_in_obstacle() {
    assert_eq!(
        message(&edit_third_obstacle("std = 4.0", "std = 4.0\nsigma = 1.0")),
        "case.toml:26:1: obstacles[2].sigma: unknown key `sigma` (allowed here: `radius`, `mean`, `std`, `cov`)"
    );
}

// Guards wrong types: path, position, the value as written and serde's reason.
#[test]
fn wrong_type() {
    assert_eq!(
        message(&edit_third_obstacle("std = 4.0", "std = \"wide\"")),
        "case.toml:25:7: obstacles[2].std: wrong type, value `\"wide\"`: invalid type: string \"wide\", expected f64"
    );
}

// Guards a wrong type inside a vector: the component index is in the path.
#[test]
fn wrong_type_in_vector() {
    assert_eq!(
        message(&edit("mean = [-30.0, 0.0]", "mean = [-30.0, true]")),
        "case.toml:8:16: robot.mean[1]: wrong type, value `true`: invalid type: boolean `true`, expected f64"
    );
}

// Guards missing keys: the full path of the absent key.
#[test]
fn missing_key() {
    assert_eq!(
        message(&edit_third_obstacle("std = 4.0\n", "")),
        "case.toml: obstacles[2].std: missing required key"
    );
    assert_eq!(
        message(&edit("dimension = 2\n", "")),
        "case.toml: dimension: missing required key"
    );
}

// Guards non-finite numbers (TOML's inf and nan).
#[test]
fn non_finite_number() {
    assert_eq!(
        message(&edit_third_obstacle("radius = 2.0", "radius = inf")),
        "case.toml: obstacles[2].radius: must be a finite number, got inf"
    );
    assert_eq!(
        message(&edit("mean = [-30.0, 0.0]", "mean = [-30.0, nan]")),
        "case.toml: robot.mean[1]: must be a finite number, got NaN"
    );
}

// Guards radius <= 0 (and the other strictly positive quantities).
#[test]
fn radius_not_positive() {
    assert_eq!(
        message(&edit_third_obstacle("radius = 2.0", "radius = 0.0")),
        "case.toml: obstacles[2].radius: must be > 0, got 0"
    );
    assert_eq!(
        message(&edit("speed_limit = 5.0", "speed_limit = -1")),
        "case.toml: robot.speed_limit: must be > 0, got -1"
    );
}

// Guards std < 0.
#[test]
fn std_negative() {
    assert_eq!(
        message(&edit_third_obstacle("std = 4.0", "std = -0.5")),
        "case.toml: obstacles[2].std: must be >= 0, got -0.5"
    );
}

// Guards Δ outside (0, 1).
#[test]
fn delta_outside_unit_interval() {
    assert_eq!(
        message(&edit(
            "max_collision_probability = 0.1",
            "max_collision_probability = 1.0"
        )),
        "case.toml: controller.max_collision_probability: must lie strictly between 0 and 1, got 1"
    );
}

// Guards c outside (0, 1).
#[test]
fn confidence_outside_unit_interval() {
    assert_eq!(
        message(&edit("max_collision_probability = 0.1", "confidence = 0")),
        "case.toml: controller.confidence: must lie strictly between 0 and 1, got 0"
    );
}

// Guards the threshold choice: exactly one of the three keys, and a
// path-risk budget needs a fixed k.
#[test]
fn threshold_both_or_neither() {
    assert_eq!(
        message(&edit(
            "max_collision_probability = 0.1",
            "max_collision_probability = 0.1\nconfidence = 0.9"
        )),
        "case.toml: controller: give exactly one of `max_collision_probability`, `confidence` and `path_risk`, got max_collision_probability = 0.1 and confidence = 0.9"
    );
    assert_eq!(
        message(&edit("max_collision_probability = 0.1", "")),
        "case.toml: controller: give exactly one of `max_collision_probability`, `confidence` and `path_risk`, got neither"
    );
    assert_eq!(
        message(&edit("max_collision_probability = 0.1", "path_risk = 1.5")),
        "case.toml: controller.path_risk: must lie strictly between 0 and 1, got 1.5"
    );
    let auto = edit("max_collision_probability = 0.1", "path_risk = 0.05");
    let auto = auto.replace("k = 5", "k = \"auto\"");
    assert!(auto.contains("k = \"auto\""), "{auto}");
    assert_eq!(
        message(&auto),
        "case.toml: controller.k: cannot be combined with path_risk (the level search needs a fixed k; run `pnf check` to find one), got \"auto\""
    );
}

// Guards dimension other than 2 or 3.
#[test]
fn dimension_not_two_or_three() {
    assert_eq!(
        message(&edit("dimension = 2", "dimension = 4")),
        "case.toml: dimension: must be 2 or 3, got 4"
    );
}

// Guards vector length != dimension.
#[test]
fn vector_length() {
    assert_eq!(
        message(&edit_third_obstacle(
            "mean = [15.0, 20.0]",
            "mean = [15.0, 20.0, 1.0]"
        )),
        "case.toml: obstacles[2].mean: expected 2 components (the dimension), got 3: [15, 20, 1]"
    );
}

// Guards a start outside the world (the robot ball must fit inside).
#[test]
fn start_outside_world() {
    assert_eq!(
        message(&edit("mean = [-30.0, 0.0]", "mean = [-43.0, 0.0]")),
        "case.toml: robot.mean: [-43, 0] is outside the world: a ball of radius 3 needs |position| + 3 < 45, here |position| = 43"
    );
}

// Guards a target outside the world.
#[test]
fn target_outside_world() {
    assert_eq!(
        message(&edit("target = [30.0, 0.0]", "target = [0.0, 50.0]")),
        "case.toml: target: [0, 50] is outside the world: a ball of radius 3 needs |position| + 3 < 45, here |position| = 50"
    );
}

// Guards a target inside an obstacle grown by the robot radius.
#[test]
fn target_inside_obstacle() {
    assert_eq!(
        message(&edit("target = [30.0, 0.0]", "target = [15.0, 17.0]")),
        "case.toml: target: [15, 17] is inside obstacles[2] (centre [15, 20], robot + obstacle radius 5, distance 3)"
    );
}

// Guards words that are not one of the allowed choices.
#[test]
fn invalid_choice() {
    assert_eq!(
        message(&edit("[controller]", "[controller]\nkind = \"pid\"")),
        "case.toml: controller.kind: unknown value \"pid\", expected one of \"pnf\", \"nf\""
    );
    assert_eq!(
        message(&format!("{VALID}\n[simulation]\nphysics = \"soft\"\n")),
        "case.toml: simulation.physics: unknown value \"soft\", expected one of \"kinematic\", \"dynamic\""
    );
}

// Guards k: a number >= 1 or the word "auto".
#[test]
fn invalid_k() {
    assert_eq!(
        message(&edit("k = 5", "k = 0.5")),
        "case.toml: controller.k: must be a number >= 1 or \"auto\", got 0.5"
    );
    assert_eq!(
        message(&edit("k = 5", "k = \"fast\"")),
        "case.toml: controller.k: must be a number >= 1 or \"auto\", got \"fast\""
    );
    assert_eq!(
        parse(&edit("k = 5", "k = \"auto\""))
            .expect("auto is valid")
            .controller()
            .k,
        KChoice::Auto
    );
}

// Guards given truth: one position per obstacle.
#[test]
fn truth_count_mismatch() {
    let text = format!(
        "{VALID}\n[truth]\nmode = \"given\"\nrobot = [-30.0, 0.0]\nobstacles = [[0.0, 12.0]]\n"
    );
    assert_eq!(
        message(&text),
        "case.toml: truth.obstacles: must give one position per obstacle (3), got 1 positions"
    );
}

// Guards the digest format of [expect].
#[test]
fn invalid_digest() {
    let text = format!("{VALID}\n[expect]\ndigest = \"0xZZ\"\n");
    assert_eq!(
        message(&text),
        "case.toml: expect.digest: must be \"0x\" followed by 1 to 16 hex digits, got \"0xZZ\""
    );
}

// Guards an unreadable file: the error names the path.
#[test]
fn missing_file() {
    let error = Scenario::from_file("/nonexistent/dir/none.toml").expect_err("no such file");
    assert!(
        error
            .to_string()
            .starts_with("/nonexistent/dir/none.toml: cannot read the scenario file: "),
        "{error}"
    );
}

// Guards "never panic on any input": every truncation of the base file and
// every single-byte corruption at 200 positions parses or errors cleanly.
#[test]
fn no_input_panics() {
    let bytes = VALID.as_bytes();
    for end in 0..bytes.len() {
        if let Ok(text) = std::str::from_utf8(&bytes[..end]) {
            let _ = parse(text);
        }
    }
    let replacements = [b'"', b'[', b']', b'=', b'-', b'9', b'\n', b'x', b'.', b'{'];
    for (n, position) in (0..bytes.len())
        .step_by((bytes.len() / 200).max(1))
        .enumerate()
    {
        let mut corrupted = bytes.to_vec();
        corrupted[position] = replacements[n % replacements.len()];
        if let Ok(text) = std::str::from_utf8(&corrupted) {
            let _ = parse(text);
        }
    }
}

// Guards the f32 range of the physics engine: magnitudes above 1e6 are
// rejected with the field path and value.
#[test]
fn magnitude_too_large() {
    assert_eq!(
        message(&edit("world_radius = 45.0", "world_radius = 2e6")),
        "case.toml: world_radius: must have magnitude at most 1000000 (the physics engine computes in f32), got 2000000"
    );
}
