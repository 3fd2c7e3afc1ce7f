//! Closed-loop behaviour: determinism, truth isolation, the observer hook,
//! estimators, terminations, the contact monitor against rapier's own
//! collision events, dynamic physics, JSON output and expectations.

use nalgebra::SVector;
use pnf_sim::expect::LengthRange;
use pnf_sim::physics::{EngineEvent, PhysicsAdapter};
use pnf_sim::scenario::EstimatorKind;
use pnf_sim::{
    ControllerKind, Observer, Outcome, Scenario, SimError, Simulation, Snapshot, Termination,
    TrajectoryDigest, run_scenario,
};

/// A 2-D scenario: three obstacles, optional extra tables appended.
fn planar(extra: &str) -> Scenario {
    let text = format!(
        r#"
dimension = 2
world_radius = 45.0
target = [30.0, 4.0]
[robot]
radius = 3.0
mean = [-30.0, -4.0]
std = 2.0
speed_limit = 5.0
[[obstacles]]
radius = 4.0
mean = [0.0, 10.0]
std = 2.0
[[obstacles]]
radius = 3.0
mean = [4.0, -17.0]
std = 1.5
[[obstacles]]
radius = 2.0
mean = [15.0, 14.0]
std = 1.0
[controller]
k = 8
max_collision_probability = 0.05
# The fixture's Δ-regions overlap; it tests the loop, not admissibility.
admissibility = "ignore"
{extra}
"#
    );
    Scenario::from_toml_str(&text, "planar.toml").unwrap_or_else(|e| panic!("{e}"))
}

const NOISY: &str = r#"
[sensors]
robot = { std = 0.5, rate = 10.0 }
obstacles = { std = 1.0, rate = 5.0 }
[simulation]
estimator = "kalman"
process_noise = 0.5
time_step = 0.02
"#;

/// A 3-D scenario with sampled truth and Kalman filters.
fn spatial() -> Scenario {
    let text = r#"
dimension = 3
world_radius = 30.0
target = [18.0, 2.0, 1.0]
[robot]
radius = 1.5
mean = [-18.0, -2.0, -1.0]
std = 1.0
speed_limit = 4.0
[[obstacles]]
radius = 3.0
mean = [0.0, 1.0, 0.0]
std = 1.0
[[obstacles]]
radius = 2.0
mean = [8.0, -5.0, 3.0]
std = 1.0
[controller]
k = 4
max_collision_probability = 0.05
admissibility = "ignore"
[sensors]
robot = { std = 0.3, rate = 10.0 }
obstacles = { std = 0.5, rate = 5.0 }
[simulation]
estimator = "kalman"
process_noise = 0.5
time_step = 0.02
"#;
    Scenario::from_toml_str(text, "spatial.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Collects every snapshot's essentials.
#[derive(Default)]
struct Recorder<const N: usize> {
    steps: Vec<u64>,
    times: Vec<f64>,
    truth: Vec<SVector<f64, N>>,
    belief: Vec<SVector<f64, N>>,
    commands: Vec<SVector<f64, N>>,
    robot_variance: Vec<f64>,
    obstacle_variance: Vec<f64>,
    observations: usize,
    distances: Vec<Vec<f64>>,
    speeds: Vec<f64>,
    last_termination: Option<Termination>,
    finished: Option<Outcome>,
}

impl<const N: usize> Observer<N> for Recorder<N> {
    fn on_step(&mut self, s: &Snapshot<'_, N>) {
        self.steps.push(s.step);
        self.times.push(s.time);
        self.truth.push(s.truth.robot_position);
        self.belief.push(s.belief.robot.mean);
        self.commands.push(s.command.velocity);
        self.robot_variance.push(s.belief.robot.variance);
        self.obstacle_variance
            .push(s.belief.obstacles.first().map_or(0.0, |o| o.variance));
        self.observations += s.observations.len();
        self.distances.push(s.distances.to_vec());
        self.speeds.push(s.truth.robot_velocity.norm());
        self.last_termination = s.termination;
    }

    fn on_finish(&mut self, outcome: &Outcome) {
        self.finished = Some(outcome.clone());
    }
}

// Guards determinism: the same scenario and seed give identical outcomes
// (every field, digest included) in 2-D and 3-D with noisy sensors, Kalman
// filters and sampled truth; another seed gives another digest.
#[test]
fn same_seed_same_outcome() {
    let scenario = planar(NOISY);
    let first = run_scenario(&scenario, 7, None).expect("runs");
    let second = run_scenario(&scenario, 7, None).expect("runs");
    assert_eq!(first, second);
    let other = run_scenario(&scenario, 8, None).expect("runs");
    assert_ne!(first.digest, other.digest);

    let scenario = spatial();
    let first = run_scenario(&scenario, 3, None).expect("runs");
    assert_eq!(first, run_scenario(&scenario, 3, None).expect("runs"));
    assert_eq!(first.dimension, 3);
    assert_ne!(
        first.digest,
        run_scenario(&scenario, 4, None).expect("runs").digest
    );
}

// Guards that truth cannot reach the controller: with a static estimator and
// no sensors, two runs whose true poses differ (given truth) produce the
// same command at every step, bit for bit, while their true paths differ.
#[test]
fn commands_depend_on_belief_only() {
    let truth_a = "[truth]\nmode = \"given\"\nrobot = [-30.0, -4.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n";
    let truth_b = "[truth]\nmode = \"given\"\nrobot = [-28.0, -1.0]\nobstacles = [[1.0, 8.0], [2.0, -15.0], [17.0, 12.0]]\n";
    let mut a = Recorder::<2>::default();
    let mut b = Recorder::<2>::default();
    Simulation::<2>::from_scenario(&planar(truth_a), 1, None)
        .expect("builds")
        .run(&mut a)
        .expect("runs");
    Simulation::<2>::from_scenario(&planar(truth_b), 2, None)
        .expect("builds")
        .run(&mut b)
        .expect("runs");
    let n = a.commands.len().min(b.commands.len());
    assert!(n > 100);
    assert_eq!(a.commands[..n], b.commands[..n]);
    assert!((a.truth[n - 1] - b.truth[n - 1]).norm() > 1.0);
}

// Guards the observer hook: called once per step with increasing step
// numbers and times, the last snapshot carries the termination, on_finish
// receives the returned outcome.
#[test]
fn observer_sees_every_step() {
    let mut recorder = Recorder::<2>::default();
    let mut simulation = Simulation::<2>::from_scenario(&planar(NOISY), 5, None).expect("builds");
    let outcome = simulation.run(&mut recorder).expect("runs");
    assert_eq!(recorder.steps.len() as u64, outcome.steps);
    assert!(
        recorder
            .steps
            .iter()
            .enumerate()
            .all(|(i, &s)| s == i as u64 + 1)
    );
    assert!(recorder.times.windows(2).all(|w| w[1] > w[0]));
    assert_eq!(recorder.last_termination, Some(outcome.termination));
    assert_eq!(recorder.finished.as_ref(), Some(&outcome));
    // Robot at 10 Hz and 3 obstacles at 5 Hz over the run (±1 observation each).
    let expected = outcome.time * 10.0 + 3.0 * outcome.time * 5.0;
    assert!(
        (recorder.observations as f64 - expected).abs() <= 4.0 + 1e-9,
        "{} vs {expected}",
        recorder.observations
    );
    // Stepping a finished run changes nothing.
    assert_eq!(simulation.step().expect("no-op"), Some(outcome.termination));
    assert_eq!(simulation.steps(), outcome.steps);
}

// Guards the static estimator: the true offset from the belief stays the
// initial one (kinematic robot; f32 physics: 1e-3), variances never change.
#[test]
fn static_belief_dead_reckons() {
    let scenario = planar(
        "[truth]\nmode = \"given\"\nrobot = [-29.0, -5.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n",
    );
    assert_eq!(scenario.simulation().estimator, EstimatorKind::Static);
    let mut recorder = Recorder::<2>::default();
    let outcome = Simulation::<2>::from_scenario(&scenario, 0, None)
        .expect("builds")
        .run(&mut recorder)
        .expect("runs");
    let offset = SVector::<f64, 2>::new(1.0, -1.0);
    for (truth, belief) in recorder.truth.iter().zip(&recorder.belief) {
        assert!(
            (truth - belief - offset).norm() < 1e-3,
            "{truth} vs {belief}"
        );
    }
    assert!(recorder.robot_variance.iter().all(|&v| v == 4.0));
    assert!(recorder.obstacle_variance.iter().all(|&v| v == 4.0));
    // The belief arrives, the offset truth does not: the run stalls.
    assert_eq!(outcome.termination, Termination::Stalled);
    assert!(
        (outcome.final_distance - 2f64.sqrt()).abs() < 0.05,
        "{}",
        outcome.final_distance
    );
}

// Guards the Kalman estimator: the obstacle variance shrinks as observations
// accumulate (≈ 1/(1/4 + n/1) after n observations, within 5 %), the robot
// variance settles below its prior, and the true robot reaches the target.
#[test]
fn kalman_beliefs_converge() {
    let mut recorder = Recorder::<2>::default();
    let outcome = Simulation::<2>::from_scenario(&planar(NOISY), 11, None)
        .expect("builds")
        .run(&mut recorder)
        .expect("runs");
    assert_eq!(outcome.termination, Termination::Reached);
    // After step s (time 0.02 s), observations at 5 Hz so far: floor(0.1 s) + 1.
    let s = 250; // t = 5 s: 25 observations
    let n = 25.0;
    let expected = 1.0 / (1.0 / 4.0 + n / 1.0);
    assert!((recorder.obstacle_variance[s - 1] / expected - 1.0).abs() < 0.05);
    assert!(recorder.obstacle_variance.windows(2).all(|w| w[1] <= w[0]));
    let settled = recorder.robot_variance[recorder.robot_variance.len() - 1];
    assert!(settled < 0.25 && settled > 0.0, "{settled}");
}

// Guards the contact monitor against rapier: the belief puts two obstacles
// far off the path, the truth puts them on it, the kinematic robot drives
// through both. Per obstacle: one episode and exactly one Started and one
// Stopped rapier event; first contact within one step of rapier's Started
// (rapier starts a pair at its prediction distance), time in contact within
// two steps of rapier's; the depth is R − lateral offset (±0.02).
#[test]
fn monitor_matches_rapier_events() {
    let text = r#"
dimension = 2
world_radius = 45.0
target = [30.0, 0.0]
[robot]
radius = 2.0
mean = [-30.0, 0.0]
std = 0.2
speed_limit = 5.0
[[obstacles]]
radius = 3.0
mean = [-10.0, 30.0]
std = 0.2
[[obstacles]]
radius = 2.0
mean = [10.0, -30.0]
std = 0.2
[controller]
k = 3
max_collision_probability = 0.01
[simulation]
time_step = 0.02
[truth]
mode = "given"
robot = [-30.0, 0.0]
obstacles = [[-10.0, 1.0], [10.0, -0.5]]
"#;
    let scenario = Scenario::from_toml_str(text, "through.toml").expect("valid");
    let mut recorder = Recorder::<2>::default();
    let mut simulation = Simulation::<2>::from_scenario(&scenario, 0, None).expect("builds");
    let outcome = simulation.run(&mut recorder).expect("runs");
    assert_eq!(outcome.termination, Termination::Reached);
    assert_eq!(outcome.contacts, 2);
    let events: &[EngineEvent] = simulation.physics().engine_events();
    let dt = scenario.simulation().time_step;
    for (index, offset) in [(0usize, 1.0), (1, 0.5)] {
        let stats = outcome.obstacle_contacts[index];
        let started: Vec<_> = events
            .iter()
            .filter(|e| e.obstacle == index && e.started)
            .collect();
        let stopped: Vec<_> = events
            .iter()
            .filter(|e| e.obstacle == index && !e.started)
            .collect();
        assert_eq!(stats.episodes, 1);
        assert_eq!((started.len(), stopped.len()), (1, 1), "{events:?}");
        let rapier_start = started[0].step as f64 * dt;
        let first = stats.first_contact.expect("touched");
        assert!(
            (first - rapier_start).abs() <= dt + 1e-9,
            "{first} vs {rapier_start}"
        );
        let rapier_duration = (stopped[0].step - started[0].step) as f64 * dt;
        assert!((stats.time_in_contact - rapier_duration).abs() <= 2.0 * dt + 1e-9);
        let combined = 2.0 + [3.0, 2.0][index];
        // The path is nearly straight along y ≈ 0 (the believed obstacles
        // are 30 units away): depth ≈ R − |y_obstacle|.
        assert!(
            (stats.max_penetration - (combined - offset)).abs() < 0.02,
            "{}",
            stats.max_penetration
        );
        // The monitor's depth is the deepest per-step parry distance.
        let deepest = recorder
            .distances
            .iter()
            .map(|d| -d[index])
            .fold(f64::MIN, f64::max);
        assert_eq!(stats.max_penetration, deepest);
    }
}

// Guards the quiet case: a contact-free run has no rapier collision events.
#[test]
fn no_contact_no_rapier_events() {
    let scenario = planar(
        "[truth]\nmode = \"given\"\nrobot = [-30.0, -4.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n",
    );
    let mut simulation = Simulation::<2>::from_scenario(&scenario, 0, None).expect("builds");
    let outcome = simulation.run(&mut pnf_sim::NoObserver).expect("runs");
    assert_eq!(outcome.termination, Termination::Reached);
    assert_eq!(outcome.contacts, 0);
    assert!(outcome.min_clearance.expect("obstacles") > 0.0);
    assert!(simulation.physics().engine_events().is_empty());
}

// Guards "left the world": the truth starts 4 right and 3 above the belief,
// so before the belief reaches its target at x = 38 the true ball crosses
// ρ_0 = 45 (at x = √(42² − 3²) = 41.89) without passing within tolerance of
// the target.
#[test]
fn leaving_the_world_terminates() {
    let text = r#"
dimension = 2
world_radius = 45.0
target = [38.0, 0.0]
[robot]
radius = 3.0
mean = [0.0, 0.0]
std = 0.5
speed_limit = 5.0
[controller]
k = 2
max_collision_probability = 0.1
[truth]
mode = "given"
robot = [4.0, 3.0]
obstacles = []
"#;
    let scenario = Scenario::from_toml_str(text, "edge.toml").expect("valid");
    let outcome = run_scenario(&scenario, 0, None).expect("runs");
    assert_eq!(outcome.termination, Termination::LeftWorld);
    assert!(!outcome.reached);
    assert!(outcome.min_boundary_clearance < 0.0);
    assert!(
        (outcome.final_position[0] - 41.89).abs() < 0.1,
        "{:?}",
        outcome.final_position
    );
    assert_eq!(outcome.min_clearance, None);
}

// Guards the timeout: a time limit shorter than the trip ends the run at
// exactly time_limit / time_step steps.
#[test]
fn timeout_terminates() {
    let scenario = planar("[simulation]\ntime_limit = 2.0\ntime_step = 0.02\n");
    let outcome = run_scenario(&scenario, 0, None).expect("runs");
    assert_eq!(outcome.termination, Termination::Timeout);
    assert_eq!(outcome.steps, 100);
    assert!((outcome.time - 2.0).abs() < 1e-12);
    // Full speed the whole time: path length 5 · 2 within 1e-3.
    assert!(
        (outcome.path_length - 10.0).abs() < 1e-3,
        "{}",
        outcome.path_length
    );
}

// Guards the dynamic robot: the PD force loop tracks the commanded velocity
// (after 0.5 s the true speed is within 2 % of the commanded 5 units/s) and
// the run still reaches the target without contact.
#[test]
fn dynamic_robot_tracks_command() {
    let scenario = planar(
        "[simulation]\nphysics = \"dynamic\"\n[truth]\nmode = \"given\"\nrobot = [-30.0, -4.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n",
    );
    let mut recorder = Recorder::<2>::default();
    let outcome = Simulation::<2>::from_scenario(&scenario, 0, None)
        .expect("builds")
        .run(&mut recorder)
        .expect("runs");
    assert_eq!(outcome.termination, Termination::Reached);
    assert_eq!(outcome.contacts, 0);
    for step in 50..150 {
        let commanded = recorder.commands[step].norm();
        assert!(
            (recorder.speeds[step] / commanded - 1.0).abs() < 0.02,
            "step {step}: {} vs {commanded}",
            recorder.speeds[step]
        );
    }
}

// Guards the controller override and the NF baseline: the outcome records
// the field used, and both fields reach the target in this scene.
#[test]
fn controller_override() {
    let scenario = planar(
        "[truth]\nmode = \"given\"\nrobot = [-30.0, -4.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n",
    );
    let pnf = run_scenario(&scenario, 0, None).expect("runs");
    let nf = run_scenario(&scenario, 0, Some(ControllerKind::Nf)).expect("runs");
    assert_eq!(pnf.controller, ControllerKind::Pnf);
    assert_eq!(nf.controller, ControllerKind::Nf);
    assert_eq!(nf.termination, Termination::Reached);
    assert_ne!(pnf.digest, nf.digest);
}

// Guards dimension checks of the typed API: a 2-D scenario cannot drive a
// 3-D simulation and vice versa.
#[test]
fn dimension_mismatch_is_an_error() {
    let error = Simulation::<3>::from_scenario(&planar(""), 0, None).expect_err("2-D scenario");
    assert_eq!(
        error,
        SimError::DimensionMismatch {
            file: "planar.toml".to_string(),
            scenario: 2,
            requested: 3
        }
    );
    assert_eq!(
        error.to_string(),
        "planar.toml: dimension: the scenario is 2-D, a 3-D simulation was requested"
    );
    assert!(Simulation::<2>::from_scenario(&spatial(), 0, None).is_err());
}

// Guards the JSON form of an outcome: snake_case termination, hex digest.
#[test]
fn outcome_serialises_to_json() {
    let outcome = run_scenario(&planar(""), 0, None).expect("runs");
    let json = serde_json::to_value(&outcome).expect("serialises");
    assert_eq!(json["termination"], outcome.termination.as_str());
    assert_eq!(json["controller"], "pnf");
    let digest = json["digest"].as_str().expect("string");
    assert_eq!(digest, outcome.digest.to_string());
    assert_eq!(json["obstacle_contacts"].as_array().map(Vec::len), Some(3));
}

// Guards Expectation::check: met expectations give no failure, unmet ones
// give one failure each with a readable message.
#[test]
fn expectation_check() {
    let scenario = planar(
        "[truth]\nmode = \"given\"\nrobot = [-30.0, -4.0]\nobstacles = [[0.0, 10.0], [4.0, -17.0], [15.0, 14.0]]\n",
    );
    let outcome = run_scenario(&scenario, 0, None).expect("runs");
    let mut expect = scenario.expect().run.clone();
    expect.reached = Some(true);
    expect.termination = Some(Termination::Reached);
    expect.max_contacts = Some(0);
    expect.path_length = Some(LengthRange {
        min: outcome.path_length - 1.0,
        max: outcome.path_length + 1.0,
    });
    expect.digest = Some(outcome.digest);
    assert!(expect.check(&outcome).is_empty());
    expect.termination = Some(Termination::Stalled);
    expect.path_length = Some(LengthRange { min: 0.0, max: 1.0 });
    expect.digest = Some(TrajectoryDigest::from_value(1));
    let failures = expect.check(&outcome);
    assert_eq!(failures.len(), 3);
    assert_eq!(
        failures[0].to_string(),
        "expect.termination: expected stalled, got reached"
    );
    assert_eq!(
        failures[2].to_string(),
        format!(
            "expect.digest: expected 0x0000000000000001, got {}",
            outcome.digest
        )
    );
}

// Guards that the physics adapters can be used directly (trait API).
#[test]
fn adapter_moves_kinematic_robot() {
    use pnf_sim::physics::PhysicsSetup;
    use pnf_sim::scenario::PhysicsKind;
    let setup = PhysicsSetup {
        kind: PhysicsKind::Kinematic,
        time_step: 0.1,
        robot_radius: 1.0,
        robot_start: SVector::<f64, 3>::new(0.0, 0.0, 0.0),
        obstacles: vec![(SVector::<f64, 3>::new(5.0, 0.0, 0.0), 1.0)],
    };
    let mut physics = pnf_sim::physics::spatial::Spatial::new(&setup);
    physics.set_velocity(&SVector::<f64, 3>::new(1.0, 0.0, 0.0));
    for _ in 0..10 {
        physics.step();
    }
    assert!((physics.robot_position() - SVector::<f64, 3>::new(1.0, 0.0, 0.0)).norm() < 1e-5);
    let mut distances = [0.0];
    physics.signed_distances(&mut distances);
    assert!((distances[0] - 2.0_f64).abs() < 1e-5);
}

// Guards the closure form of the observer hook: a closure counts the steps.
#[test]
fn closure_observer() {
    let mut count = 0u64;
    let mut max_speed = 0.0f64;
    let outcome = Simulation::<2>::from_scenario(&planar(""), 0, None)
        .expect("builds")
        .run(&mut |s: &Snapshot<'_, 2>| {
            count += 1;
            max_speed = max_speed.max(s.command.velocity.norm());
        })
        .expect("runs");
    assert_eq!(count, outcome.steps);
    assert!((max_speed - 5.0).abs() < 1e-9, "{max_speed}");
}

// Guards the zero-variance limit in the loop (docs/math.md §4.1): a known
// obstacle (std = 0, robot std = 0 too) on the straight path must be
// avoided by the PNF like by a deterministic NF, in both threshold modes.
// Before the barrier floor the robot drove into it and stalled there
// (1 contact, min clearance −3e-5, stalled at t ≈ 6.6 s).
#[test]
fn zero_variance_obstacle_on_the_path_is_avoided() {
    for threshold in [
        "max_collision_probability = 0.1",
        "confidence = 0.1",
        "confidence = 0.9",
    ] {
        let text = format!(
            r#"
dimension = 2
world_radius = 45.0
target = [30.0, 0.0]
[robot]
radius = 3.0
mean = [-30.0, 0.0]
std = 0.0
speed_limit = 5.0
[[obstacles]]
radius = 4.0
mean = [0.0, 0.5]
std = 0.0
[controller]
k = 5
{threshold}
[simulation]
time_step = 0.02
time_limit = 60.0
[truth]
mode = "given"
robot = [-30.0, 0.0]
obstacles = [[0.0, 0.5]]
"#
        );
        let scenario = Scenario::from_toml_str(&text, "known.toml").expect("valid");
        let outcome = run_scenario(&scenario, 0, None).expect("runs");
        assert_eq!(outcome.termination, Termination::Reached, "{threshold}");
        assert_eq!(outcome.contacts, 0, "{threshold}");
        let clearance = outcome.min_clearance.expect("one obstacle");
        assert!(clearance > 0.25, "{threshold}: min clearance {clearance}");
        assert_eq!(outcome.max_collision_probability, 0.0, "{threshold}");
    }
}
