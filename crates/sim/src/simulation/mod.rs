//! The closed loop: truth → sensors → estimator → controller → physics →
//! contact monitor → outcome, one [`Simulation::step`] at a time.
//!
//! The true poses live in the private `World` (the physics adapter plus the
//! true obstacle centres). The controller is called with the estimator's
//! [`crate::Belief`] only. An [`Observer`] sees a read-only [`Snapshot`] of every
//! stage after each step and cannot feed anything back.
//!
//! One step of length `dt`, from time `t` to `t + dt`:
//! 1. every sensor that is due takes a noisy observation of the truth at
//!    `t`, and the estimator fuses it;
//! 2. the controller turns the belief into a velocity command;
//! 3. the actuator applies it (velocity, or PD force for a dynamic robot),
//!    rapier advances one step, and the estimator dead-reckons the robot mean
//!    by the command;
//! 4. parry measures the signed distance to every true obstacle; the monitor,
//!    path length, clearance and digest are updated;
//! 5. termination is checked in the order left-the-world, reached, stalled,
//!    timeout.

mod observer;
pub(crate) mod setup;
pub mod stall;

use nalgebra::SVector;
use pnf_core::field::FieldSample;

use crate::belief::Belief;
use crate::controller::{Command, CommandMode, Controller, ControllerConfig, FieldCache};
use crate::error::SimError;
use crate::estimator::Estimator;
use crate::monitor::ContactMonitor;
use crate::outcome::{Outcome, STALL_WINDOW, Termination, TrajectoryDigest};
use crate::physics::{Actuator, BoxedPhysics, PhysicsAdapter, PhysicsSetup};
use crate::rng::{Stream, stream};
use crate::scenario::{ControllerKind, Scenario, ScenarioVisitor, TypedScenario};
use crate::sensor::{Body, Observation, Sensor};
use stall::StallDetector;

pub use observer::{NoObserver, Observer, Snapshot, TruthView};
pub use setup::{PriorScene, prior_scene, resolve_k, resolve_k_typed, search_k_typed};

/// The hidden truth: the physics world and the true obstacle centres.
/// Private to this module; only observers see it, through [`TruthView`].
struct World<const N: usize> {
    physics: BoxedPhysics<N>,
    actuator: Actuator<N>,
    obstacles: Vec<SVector<f64, N>>,
}

/// A running trial of dimension `N` (rapier2d for N = 2, rapier3d for
/// N = 3, chosen by the [`TypedScenario`] it is built from).
pub struct Simulation<const N: usize> {
    scenario_file: String,
    seed: u64,
    world: World<N>,
    robot_sensor: Sensor,
    obstacle_sensors: Vec<Sensor>,
    estimator: Estimator<N>,
    controller: Controller<N>,
    monitor: ContactMonitor,
    distances: Vec<f64>,
    observations: Vec<Observation<N>>,
    command: Command<N>,
    sample: Option<FieldSample<N>>,
    dt: f64,
    steps: u64,
    max_steps: u64,
    world_radius: f64,
    robot_radius: f64,
    target: SVector<f64, N>,
    tolerance: f64,
    path_length: f64,
    digest: TrajectoryDigest,
    max_collision_probability: f64,
    position: SVector<f64, N>,
    stall: StallDetector<N>,
    termination: Option<Termination>,
    start_overlap: bool,
}

/// What every run of one controller in a study shares, computed once:
/// the controller configuration, the prior belief, the verdict of the
/// admissibility gate (an error is returned by every run, as a run would
/// find it) and optionally a [`FieldCache`]. The gate and the prior belief
/// depend only on the scenario, the controller kind, `k` and the levels,
/// never on the seed.
#[derive(Debug, Clone)]
pub(crate) struct Prepared<const N: usize> {
    config: ControllerConfig<N>,
    belief: Belief<N>,
    gate: Result<(), SimError>,
    cache: Option<FieldCache<N>>,
}

impl<const N: usize> Prepared<N> {
    /// Resolve the configuration and judge admissibility for `kind` with
    /// exponent `k` and `levels` (no cache).
    pub(crate) fn new(
        scenario: &TypedScenario<'_, N>,
        kind: ControllerKind,
        k: f64,
        levels: &crate::controller::ControllerLevels,
    ) -> Self {
        let config = scenario.controller_config(kind, k).with_levels(levels);
        // Admissibility is judged on the belief the controller will act on
        // (the planning belief of crate::risk::planning: for a Kalman-
        // localised robot its mid-run variance, not the prior; for static
        // beliefs the prior itself), the same belief risk predictions use.
        let gate_belief = crate::risk::planning::planning_belief(scenario);
        let gate = setup::check_admissible(scenario, &config, &gate_belief);
        Prepared {
            config,
            belief: scenario.prior_belief(),
            gate,
            cache: None,
        }
    }

    /// Share built fields between the runs through `cache`.
    pub(crate) fn with_field_cache(mut self, cache: FieldCache<N>) -> Self {
        self.cache = Some(cache);
        self
    }
}

impl<const N: usize> std::fmt::Debug for Simulation<N> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario_file)
            .field("seed", &self.seed)
            .field("steps", &self.steps)
            .field("termination", &self.termination)
            .finish_non_exhaustive()
    }
}

impl<const N: usize> Simulation<N> {
    /// Set up a run of `scenario` with `seed`; `controller_override`
    /// replaces the scenario's controller kind. Fails if `k = "auto"`
    /// finds no certified `k`, the prior scene is inadmissible (unless
    /// the scenario allows it), or the field cannot be built.
    pub fn new(
        scenario: &TypedScenario<'_, N>,
        seed: u64,
        controller_override: Option<ControllerKind>,
    ) -> Result<Self, SimError> {
        let k = resolve_k_typed(scenario)?;
        Self::with_k(scenario, seed, controller_override, k)
    }

    /// [`Simulation::new`] from an untyped scenario, for callers that know
    /// the dimension they want (tests, examples); fails with
    /// [`SimError::DimensionMismatch`] if the scenario has another one.
    /// Code that works at any dimension uses [`Scenario::visit`] instead.
    pub fn from_scenario(
        scenario: &Scenario,
        seed: u64,
        controller_override: Option<ControllerKind>,
    ) -> Result<Self, SimError> {
        struct Build<const N: usize>(u64, Option<ControllerKind>);
        impl<const N: usize> ScenarioVisitor for Build<N> {
            type Output = Result<Simulation<N>, SimError>;
            fn visit<const M: usize>(self, scenario: TypedScenario<'_, M>) -> Self::Output {
                if M != N {
                    return Err(SimError::DimensionMismatch {
                        file: scenario.file().to_string(),
                        scenario: M,
                        requested: N,
                    });
                }
                let simulation: Box<dyn std::any::Any> =
                    Box::new(Simulation::<M>::new(&scenario, self.0, self.1)?);
                simulation
                    .downcast::<Simulation<N>>()
                    .map(|simulation| *simulation)
                    .map_err(|_| SimError::DimensionMismatch {
                        file: scenario.file().to_string(),
                        scenario: M,
                        requested: N,
                    })
            }
        }
        scenario.visit(Build::<N>(seed, controller_override))
    }

    /// Like [`Simulation::new`] with an already resolved exponent `k` (so
    /// many seeds of an `auto` scenario run the convergence check once).
    pub fn with_k(
        scenario: &TypedScenario<'_, N>,
        seed: u64,
        controller_override: Option<ControllerKind>,
        k: f64,
    ) -> Result<Self, SimError> {
        let kind = controller_override.unwrap_or(scenario.controller().kind);
        let levels = scenario.resolve_levels(kind, k)?;
        Self::with_levels(scenario, seed, kind, k, &levels)
    }

    /// Like [`Simulation::with_k`] with already resolved per-instant
    /// levels (a `path_risk` budget's levels are searched once per study).
    pub fn with_levels(
        scenario: &TypedScenario<'_, N>,
        seed: u64,
        kind: ControllerKind,
        k: f64,
        levels: &crate::controller::ControllerLevels,
    ) -> Result<Self, SimError> {
        Self::prepared(scenario, seed, &Prepared::new(scenario, kind, k, levels))
    }

    /// A run of `scenario` with `seed` from what [`Prepared`] computed once
    /// for every run of one controller: the same run as
    /// [`Simulation::with_levels`] (and, with a cache, as
    /// [`Simulation::with_field_cache`] on it), without repeating the
    /// admissibility gate or the prior field build.
    pub(crate) fn prepared(
        scenario: &TypedScenario<'_, N>,
        seed: u64,
        prepared: &Prepared<N>,
    ) -> Result<Self, SimError> {
        prepared.gate.clone()?;
        let belief = prepared.belief.clone();
        let mut controller = Controller::new(prepared.config.clone());
        if let Some(cache) = &prepared.cache {
            controller = controller.with_cache(cache.clone());
        }
        let (_, sample) = controller.command(&belief)?;
        let (true_start, true_obstacles) = setup::draw_truth(scenario, &belief, seed);
        let dt = scenario.simulation().time_step;
        let setup = PhysicsSetup {
            kind: scenario.simulation().physics,
            time_step: dt,
            robot_radius: scenario.robot().radius,
            robot_start: true_start,
            obstacles: true_obstacles
                .iter()
                .zip(scenario.obstacles())
                .map(|(c, o)| (*c, o.radius))
                .collect(),
        };
        let physics = scenario.build_physics(&setup);
        let mut start_distances = vec![f64::INFINITY; scenario.obstacles().len()];
        physics.signed_distances(&mut start_distances);
        let start_overlap = start_distances.iter().any(|d| *d < 0.0);
        let position = physics.robot_position();
        let mut digest = TrajectoryDigest::new();
        digest.push(position.as_slice());
        // Bounded memory even for a programmatically tiny time step.
        let stall = StallDetector::new(
            StallDetector::<N>::window_steps(dt),
            (0.02 * scenario.robot().speed_limit * STALL_WINDOW)
                .min(0.25 * scenario.target_tolerance()),
            position,
        );
        let count = scenario.obstacles().len();
        let sensors = *scenario.sensors();
        Ok(Simulation {
            scenario_file: scenario.file().to_string(),
            seed,
            world: World {
                physics,
                actuator: Actuator::new(scenario.simulation().physics, dt),
                obstacles: true_obstacles,
            },
            robot_sensor: Sensor::with_axes(
                sensors.robot,
                sensors.robot_axes,
                stream(seed, Stream::RobotSensor),
            ),
            obstacle_sensors: (0..count)
                .map(|i| {
                    let rng = stream(seed, Stream::ObstacleSensor(i));
                    match sensors.obstacle_range_bearing {
                        Some(range_bearing) => {
                            Sensor::with_range_bearing(sensors.obstacles, range_bearing, rng)
                        }
                        None => Sensor::with_axes(sensors.obstacles, sensors.obstacle_axes, rng),
                    }
                })
                .collect(),
            estimator: Estimator::new(
                scenario.simulation().estimator,
                scenario.simulation().process_noise,
                belief,
            ),
            controller,
            monitor: ContactMonitor::new(count),
            distances: vec![f64::INFINITY; count],
            observations: Vec::with_capacity(count + 1),
            command: Command::stop(CommandMode::Critical),
            sample: Some(sample),
            dt,
            steps: 0,
            max_steps: scenario.max_steps(),
            world_radius: scenario.world_radius(),
            robot_radius: scenario.robot().radius,
            target: scenario.target(),
            tolerance: scenario.target_tolerance(),
            path_length: 0.0,
            digest,
            max_collision_probability: 0.0,
            position,
            stall,
            termination: None,
            start_overlap,
        })
    }

    /// Share built fields with other runs of the same scenario and
    /// controller through `cache` (see [`FieldCache`]); the outcome is the
    /// same with or without it.
    pub fn with_field_cache(mut self, cache: FieldCache<N>) -> Self {
        self.controller = self.controller.with_cache(cache);
        self
    }

    /// Advance one step without an observer. Returns the termination once
    /// the run has ended (further calls do nothing and return it again).
    pub fn step(&mut self) -> Result<Option<Termination>, SimError> {
        self.step_observed(&mut NoObserver)
    }

    /// Advance one step and show `observer` the snapshot.
    pub fn step_observed(
        &mut self,
        observer: &mut dyn Observer<N>,
    ) -> Result<Option<Termination>, SimError> {
        if self.termination.is_some() {
            return Ok(self.termination);
        }
        let time = self.steps as f64 * self.dt;

        // 1. Sense the truth at `time` and fuse.
        self.observations.clear();
        if let Some((position, variance)) = self.robot_sensor.poll(time, &self.position) {
            self.observations.push(Observation {
                body: Body::Robot,
                position,
                variance,
                covariance: self.robot_sensor.covariance(),
                range_bearing: None,
            });
        }
        let believed_robot = self.estimator.belief().robot.mean;
        for (index, (sensor, truth)) in self
            .obstacle_sensors
            .iter_mut()
            .zip(&self.world.obstacles)
            .enumerate()
        {
            if sensor.is_range_bearing() {
                // Measured from the robot's true centre; the position shown
                // is the implied centre at the believed robot position.
                if let Some(measured) = sensor.poll_range_bearing(time, &self.position, truth) {
                    let mut position = believed_robot;
                    let planar = measured.range * measured.elevation.cos();
                    position[0] += planar * measured.bearing.cos();
                    if N > 1 {
                        position[1] += planar * measured.bearing.sin();
                    }
                    if N > 2 {
                        position[2] += measured.range * measured.elevation.sin();
                    }
                    self.observations.push(Observation {
                        body: Body::Obstacle(index),
                        position,
                        variance: measured.range_variance,
                        covariance: None,
                        range_bearing: Some(measured),
                    });
                }
                continue;
            }
            if let Some((position, variance)) = sensor.poll(time, truth) {
                self.observations.push(Observation {
                    body: Body::Obstacle(index),
                    position,
                    variance,
                    covariance: sensor.covariance(),
                    range_bearing: None,
                });
            }
        }
        for observation in &self.observations {
            self.estimator.observe(observation);
        }

        // 2. Control on the belief only.
        let (command, sample) = self.controller.command(self.estimator.belief())?;
        self.max_collision_probability = self
            .max_collision_probability
            .max(sample.max_collision_probability);
        self.command = command;
        self.sample = Some(sample);

        // 3. Act.
        self.world
            .actuator
            .drive(self.world.physics.as_mut(), &command.velocity);
        self.world.physics.step();
        self.estimator.predict(&command.velocity, self.dt);
        self.steps += 1;
        let time = self.steps as f64 * self.dt;

        // 4. Measure.
        let position = self.world.physics.robot_position();
        if !position.iter().all(|x| x.is_finite()) {
            return Err(SimError::NonFiniteState { step: self.steps });
        }
        self.world.physics.signed_distances(&mut self.distances);
        let boundary_clearance = self.world_radius - self.robot_radius - position.norm();
        self.monitor
            .record(time, self.dt, &self.distances, boundary_clearance);
        self.path_length += (position - self.position).norm();
        self.position = position;
        self.digest.push(position.as_slice());

        // 5. Terminate?
        let stalled = self.stall.push(self.steps, position, self.path_length);
        self.termination = if boundary_clearance < 0.0 {
            Some(Termination::LeftWorld)
        } else if (position - self.target).norm() <= self.tolerance {
            Some(Termination::Reached)
        } else if stalled {
            Some(Termination::Stalled)
        } else if self.steps >= self.max_steps {
            Some(Termination::Timeout)
        } else {
            None
        };

        if let Some(field) = &self.sample {
            let snapshot = Snapshot {
                step: self.steps,
                time,
                truth: TruthView {
                    robot_position: position,
                    robot_velocity: self.world.physics.robot_velocity(),
                    obstacles: &self.world.obstacles,
                },
                belief: self.estimator.belief(),
                observations: &self.observations,
                command: &self.command,
                field,
                distances: &self.distances,
                contacts: self.monitor.obstacles(),
                contact_transitions: self.monitor.transitions(),
                termination: self.termination,
            };
            observer.on_step(&snapshot);
        }
        Ok(self.termination)
    }

    /// Step until the run ends, showing `observer` every step, and return
    /// the outcome.
    pub fn run(&mut self, observer: &mut dyn Observer<N>) -> Result<Outcome, SimError> {
        loop {
            if self.step_observed(observer)?.is_some() {
                break;
            }
        }
        let outcome = self
            .outcome()
            .ok_or(SimError::NonFiniteState { step: self.steps })?;
        observer.on_finish(&outcome);
        Ok(outcome)
    }

    /// The outcome, once the run has ended (`None` while it is running).
    pub fn outcome(&self) -> Option<Outcome> {
        let termination = self.termination?;
        let contacts = self.monitor.obstacles();
        let config = self.controller.config();
        Some(Outcome {
            scenario: self.scenario_file.clone(),
            seed: self.seed,
            dimension: N,
            controller: config.kind,
            k: config.k,
            reached: termination == Termination::Reached,
            termination,
            time: self.steps as f64 * self.dt,
            steps: self.steps,
            path_length: self.path_length,
            min_clearance: self.monitor.min_clearance(),
            min_boundary_clearance: self.monitor.min_boundary_clearance(),
            start_overlap: self.start_overlap,
            contacts: self.monitor.total_episodes(),
            contact_time: contacts.iter().map(|c| c.time_in_contact).sum(),
            max_penetration: contacts
                .iter()
                .map(|c| c.max_penetration)
                .fold(0.0, f64::max),
            obstacle_contacts: contacts.to_vec(),
            max_collision_probability: self.max_collision_probability,
            final_position: self.position.as_slice().to_vec(),
            final_distance: (self.position - self.target).norm(),
            digest: self.digest,
        })
    }

    /// Simulated time.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Why the run ended (`None` while running).
    pub fn termination(&self) -> Option<Termination> {
        self.termination
    }

    /// The current belief.
    pub fn belief(&self) -> &Belief<N> {
        self.estimator.belief()
    }

    /// The controller's configuration (what it knows besides the belief).
    pub fn controller_config(&self) -> &ControllerConfig<N> {
        self.controller.config()
    }

    /// The contact monitor.
    pub fn contacts(&self) -> &ContactMonitor {
        &self.monitor
    }

    /// The physics world, i.e. the truth: for tests and recorders. The
    /// controller never sees it.
    pub fn physics(&self) -> &dyn PhysicsAdapter<N> {
        self.world.physics.as_ref()
    }

    /// The true obstacle centres (truth; for tests and recorders).
    pub fn true_obstacles(&self) -> &[SVector<f64, N>] {
        &self.world.obstacles
    }
}

/// Run `scenario` to the end with `seed`, optionally replacing its
/// controller kind, and return the outcome (at the scenario's dimension).
pub fn run_scenario(
    scenario: &Scenario,
    seed: u64,
    controller_override: Option<ControllerKind>,
) -> Result<Outcome, SimError> {
    struct Run(u64, Option<ControllerKind>);
    impl ScenarioVisitor for Run {
        type Output = Result<Outcome, SimError>;
        fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
            Simulation::new(&scenario, self.0, self.1)?.run(&mut NoObserver)
        }
    }
    scenario.visit(Run(seed, controller_override))
}
