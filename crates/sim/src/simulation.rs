//! The closed loop: truth → sensors → estimator → controller → physics →
//! contact monitor → outcome, one [`Simulation::step`] at a time.
//!
//! The true poses live in the private `World` (the physics adapter plus the
//! true obstacle centres). The controller is called with the estimator's
//! [`Belief`] only. An [`Observer`] sees a read-only [`Snapshot`] of every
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

use nalgebra::SVector;
use pnf_core::convergence::{CheckOptions, Verdict, check_convergence};
use pnf_core::field::FieldSample;
use rand_distr::{Distribution, Normal};

use crate::belief::{Belief, BodyBelief};
use crate::controller::{
    Command, CommandMode, Controller, ControllerConfig, FieldCache, to_vector,
};
use crate::error::SimError;
use crate::estimator::Estimator;
use crate::monitor::{ContactMonitor, ContactStats};
use crate::outcome::{Outcome, STALL_WINDOW, Termination, TrajectoryDigest};
use crate::physics::planar::Planar;
use crate::physics::spatial::Spatial;
use crate::physics::{Actuator, PhysicsAdapter, PhysicsSetup};
use crate::rng::{Stream, stream};
use crate::scenario::{
    AdmissibilityPolicy, ControllerKind, KChoice, Scenario, ScenarioError, TruthSpec,
};
use crate::sensor::{Body, Observation, Sensor};

/// Receives a read-only snapshot after every step (e.g. a log recorder).
pub trait Observer<const N: usize> {
    /// Called after every step.
    fn on_step(&mut self, snapshot: &Snapshot<'_, N>);
    /// Called once when the run ends (default: nothing).
    fn on_finish(&mut self, outcome: &Outcome) {
        let _ = outcome;
    }
}

/// An observer that ignores everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    fn on_step(&mut self, _snapshot: &Snapshot<'_, N>) {}
}

impl<const N: usize, F: FnMut(&Snapshot<'_, N>)> Observer<N> for F {
    fn on_step(&mut self, snapshot: &Snapshot<'_, N>) {
        self(snapshot)
    }
}

/// The true state, as shown to observers.
#[derive(Debug, Clone, Copy)]
pub struct TruthView<'a, const N: usize> {
    /// True robot centre.
    pub robot_position: SVector<f64, N>,
    /// True robot velocity.
    pub robot_velocity: SVector<f64, N>,
    /// True obstacle centres, scenario order.
    pub obstacles: &'a [SVector<f64, N>],
}

/// Everything that happened in one step. `time` is the end of the step;
/// `truth` and `belief` are at that time; `observations`, `command` and
/// `field` are those of the step (the field sampled at the belief mean at
/// its start).
#[derive(Debug, Clone, Copy)]
pub struct Snapshot<'a, const N: usize> {
    /// Steps taken so far (1 after the first step).
    pub step: u64,
    /// Simulation time at the end of the step.
    pub time: f64,
    /// Truth (never given to the controller).
    pub truth: TruthView<'a, N>,
    /// The belief after the step.
    pub belief: &'a Belief<N>,
    /// Observations taken at the start of the step.
    pub observations: &'a [Observation<N>],
    /// The command applied during the step.
    pub command: &'a Command<N>,
    /// The field sample the command came from.
    pub field: &'a FieldSample<N>,
    /// True signed distance to each obstacle after the step.
    pub distances: &'a [f64],
    /// Contact records so far.
    pub contacts: &'a [ContactStats],
    /// Set on the last step.
    pub termination: Option<Termination>,
}

/// The hidden truth: the physics world and the true obstacle centres.
/// Private to this module; only observers see it, through [`TruthView`].
struct World<const N: usize, P> {
    physics: P,
    actuator: Actuator<N>,
    obstacles: Vec<SVector<f64, N>>,
}

/// Rejects a scene whose prior belief violates the paper's admissibility
/// conditions (`pnf_core::convergence::admissibility` on the PNF of the
/// prior), with a message naming the fields and values involved.
fn check_admissible<const N: usize>(
    scenario: &Scenario,
    config: &ControllerConfig<N>,
    belief: &Belief<N>,
) -> Result<(), SimError> {
    use pnf_core::convergence::AdmissibilityIssue as Issue;
    let field = pnf_core::field::PnfField::new(&config.scene(belief))?;
    let report = pnf_core::convergence::admissibility(&field, &belief.robot.mean)?;
    if report.issues.is_empty() {
        return Ok(());
    }
    let mean = |i: usize| format!("{:?}", scenario.obstacles[i].mean);
    let region = |i: usize| match report.region_radii.get(i).copied().flatten() {
        Some(r) => format!("Δ-region radius {r:.3}"),
        None => "no Δ-region".to_string(),
    };
    let free = report
        .free_world_radius
        .map_or("empty".to_string(), |r| format!("{r:.3}"));
    let issues: Vec<String> = report
        .issues
        .iter()
        .map(|issue| match *issue {
            Issue::EmptyFreeWorld => format!("world_radius: the free world is empty at world_radius = {}", scenario.world_radius),
            Issue::StartInRegion { obstacle } => format!(
                "robot.mean: the start {:?} is inside obstacles[{obstacle}]'s Δ-region ({}, around mean {})",
                scenario.robot.mean, region(obstacle), mean(obstacle)
            ),
            Issue::TargetInRegion { obstacle } => format!(
                "target: {:?} is inside obstacles[{obstacle}]'s Δ-region ({}, around mean {})",
                scenario.target, region(obstacle), mean(obstacle)
            ),
            Issue::StartOutsideWorld => format!("robot.mean: the start {:?} is outside the free world (radius {free})", scenario.robot.mean),
            Issue::TargetOutsideWorld => format!("target: {:?} is outside the free world (radius {free})", scenario.target),
            Issue::RegionsOverlap { first, second } => format!(
                "obstacles[{first}] and obstacles[{second}]: their Δ-regions overlap ({} around {}, {} around {})",
                region(first), mean(first), region(second), mean(second)
            ),
            Issue::RegionTouchesBoundary { obstacle } => format!(
                "obstacles[{obstacle}]: its Δ-region ({}, around mean {}) reaches the workspace boundary (free world radius {free})",
                region(obstacle), mean(obstacle)
            ),
        })
        .collect();
    Err(SimError::Inadmissible {
        file: scenario.file.clone(),
        issues: issues.join("; "),
    })
}

/// A running trial of dimension `N` on physics adapter `P`.
pub struct Simulation<const N: usize, P: PhysicsAdapter<N>> {
    scenario_file: String,
    seed: u64,
    world: World<N, P>,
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
    stall_ring: Vec<SVector<f64, N>>,
    stall_window: u64,
    stall_distance: f64,
    termination: Option<Termination>,
}

/// The 2-D simulation (rapier2d).
pub type PlanarSimulation = Simulation<2, Planar>;
/// The 3-D simulation (rapier3d).
pub type SpatialSimulation = Simulation<3, Spatial>;

impl<const N: usize, P: PhysicsAdapter<N>> std::fmt::Debug for Simulation<N, P> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("scenario", &self.scenario_file)
            .field("seed", &self.seed)
            .field("steps", &self.steps)
            .field("termination", &self.termination)
            .finish_non_exhaustive()
    }
}

/// The prior belief of a scenario.
fn prior<const N: usize>(scenario: &Scenario) -> Result<Belief<N>, SimError> {
    let d = scenario.dimension;
    Ok(Belief {
        robot: BodyBelief::new(to_vector(&scenario.robot.mean, d)?, scenario.robot.std),
        obstacles: scenario
            .obstacles
            .iter()
            .map(|o| Ok(BodyBelief::new(to_vector(&o.mean, d)?, o.std)))
            .collect::<Result<_, SimError>>()?,
    })
}

/// The true start and obstacle centres for `seed`.
fn draw_truth<const N: usize>(
    scenario: &Scenario,
    belief: &Belief<N>,
    seed: u64,
) -> Result<(SVector<f64, N>, Vec<SVector<f64, N>>), SimError> {
    let d = scenario.dimension;
    match &scenario.truth {
        TruthSpec::Given { robot, obstacles } => Ok((
            to_vector(robot, d)?,
            obstacles
                .iter()
                .map(|o| to_vector(o, d))
                .collect::<Result<_, _>>()?,
        )),
        TruthSpec::Sampled => {
            let mut rng = stream(seed, Stream::Truth);
            let mut draw = |b: &BodyBelief<N>| match Normal::new(0.0, b.std()) {
                Ok(normal) => b.mean + SVector::<f64, N>::from_fn(|_, _| normal.sample(&mut rng)),
                Err(_) => b.mean,
            };
            let robot = draw(&belief.robot);
            let obstacles = belief.obstacles.iter().map(&mut draw).collect();
            Ok((robot, obstacles))
        }
    }
}

/// The exponent for `scenario` (`k = "auto"` runs the convergence check on
/// the prior PNF scene and takes the smallest certified integer `k`).
pub fn resolve_k(scenario: &Scenario) -> Result<f64, SimError> {
    match scenario.controller.k {
        KChoice::Value(k) => Ok(k),
        KChoice::Auto => match scenario.dimension {
            2 => auto_k::<2>(scenario),
            3 => auto_k::<3>(scenario),
            other => Err(SimError::DimensionMismatch {
                scenario: other,
                simulation: 2,
            }),
        },
    }
}

fn auto_k<const N: usize>(scenario: &Scenario) -> Result<f64, SimError> {
    let belief = prior::<N>(scenario)?;
    let config = ControllerConfig::<N>::from_scenario(scenario, ControllerKind::Pnf, 1.0)?;
    let scene = config.scene(&belief);
    let report = check_convergence(&scene, &belief.robot.mean, &CheckOptions::default())?;
    match report.verdict {
        Verdict::Guaranteed => Ok(scene.k),
        Verdict::NotGuaranteed => report.smallest_certified_k.ok_or_else(|| {
            SimError::NoCertifiedK(format!(
                "no k up to {} removes the spurious minima",
                CheckOptions::default().max_k
            ))
        }),
        Verdict::Inadmissible => Err(SimError::NoCertifiedK(format!(
            "the scene is not admissible: {:?}",
            report.admissibility.issues
        ))),
    }
}

impl<const N: usize, P: PhysicsAdapter<N>> Simulation<N, P> {
    /// Set up a run of `scenario` with `seed`; `controller_override`
    /// replaces the scenario's controller kind. Fails if the scenario's
    /// dimension is not `N`, `k = "auto"` finds no certified `k`, or the
    /// field cannot be built.
    pub fn new(
        scenario: &Scenario,
        seed: u64,
        controller_override: Option<ControllerKind>,
    ) -> Result<Self, SimError> {
        if scenario.dimension != N {
            return Err(SimError::DimensionMismatch {
                scenario: scenario.dimension,
                simulation: N,
            });
        }
        let k = resolve_k(scenario)?;
        Self::with_k(scenario, seed, controller_override, k)
    }

    /// Like [`Simulation::new`] with an already resolved exponent `k` (so
    /// many seeds of an `auto` scenario run the convergence check once).
    pub fn with_k(
        scenario: &Scenario,
        seed: u64,
        controller_override: Option<ControllerKind>,
        k: f64,
    ) -> Result<Self, SimError> {
        if scenario.dimension != N {
            return Err(SimError::DimensionMismatch {
                scenario: scenario.dimension,
                simulation: N,
            });
        }
        let kind = controller_override.unwrap_or(scenario.controller.kind);
        let config = ControllerConfig::<N>::from_scenario(scenario, kind, k)?;
        let belief = prior::<N>(scenario)?;
        if scenario.controller.admissibility == AdmissibilityPolicy::Require {
            check_admissible(scenario, &config, &belief)?;
        }
        // Build the field first: it validates every radius and deviation of
        // a programmatically edited scenario before rapier sees them.
        let mut controller = Controller::new(config);
        let (_, sample) = controller.command(&belief)?;
        let (true_start, true_obstacles) = draw_truth(scenario, &belief, seed)?;
        let dt = scenario.simulation.time_step;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(SimError::Scenario(ScenarioError::NotPositive {
                file: scenario.file.clone(),
                path: "simulation.time_step".to_string(),
                value: dt,
            }));
        }
        let setup = PhysicsSetup {
            kind: scenario.simulation.physics,
            time_step: dt,
            robot_radius: scenario.robot.radius,
            robot_start: true_start,
            obstacles: true_obstacles
                .iter()
                .zip(&scenario.obstacles)
                .map(|(c, o)| (*c, o.radius))
                .collect(),
        };
        let physics = P::new(&setup);
        let position = physics.robot_position();
        let mut digest = TrajectoryDigest::new();
        digest.push(position.as_slice());
        // Bounded memory even for a programmatically tiny time step.
        let stall_window = ((STALL_WINDOW / dt).ceil() as u64).clamp(1, 10_000_000);
        let stall_ring = vec![position; stall_window as usize + 1];
        let count = scenario.obstacles.len();
        let sensors = scenario.sensors;
        Ok(Simulation {
            scenario_file: scenario.file.clone(),
            seed,
            world: World {
                physics,
                actuator: Actuator::new(scenario.simulation.physics, dt),
                obstacles: true_obstacles,
            },
            robot_sensor: Sensor::new(sensors.robot, stream(seed, Stream::RobotSensor)),
            obstacle_sensors: (0..count)
                .map(|i| Sensor::new(sensors.obstacles, stream(seed, Stream::ObstacleSensor(i))))
                .collect(),
            estimator: Estimator::new(
                scenario.simulation.estimator,
                scenario.simulation.process_noise,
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
            world_radius: scenario.world_radius,
            robot_radius: scenario.robot.radius,
            target: to_vector(&scenario.target, scenario.dimension)?,
            tolerance: scenario.target_tolerance,
            path_length: 0.0,
            digest,
            max_collision_probability: 0.0,
            position,
            stall_ring,
            stall_window,
            stall_distance: (0.02 * scenario.robot.speed_limit * STALL_WINDOW)
                .min(0.25 * scenario.target_tolerance),
            termination: None,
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
            });
        }
        for (index, (sensor, truth)) in self
            .obstacle_sensors
            .iter_mut()
            .zip(&self.world.obstacles)
            .enumerate()
        {
            if let Some((position, variance)) = sensor.poll(time, truth) {
                self.observations.push(Observation {
                    body: Body::Obstacle(index),
                    position,
                    variance,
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
            .drive(&mut self.world.physics, &command.velocity);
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
        let slot = |step: u64, window: u64| (step % (window + 1)) as usize;
        let earlier = self.stall_ring[slot(self.steps, self.stall_window)];
        let stalled =
            self.steps >= self.stall_window && (position - earlier).norm() < self.stall_distance;
        self.stall_ring[slot(self.steps, self.stall_window)] = position;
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
            digest: self.digest.value(),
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
    pub fn physics(&self) -> &P {
        &self.world.physics
    }

    /// The true obstacle centres (truth; for tests and recorders).
    pub fn true_obstacles(&self) -> &[SVector<f64, N>] {
        &self.world.obstacles
    }
}

/// Run `scenario` to the end with `seed`, optionally replacing its
/// controller kind, and return the outcome. Dispatches on the scenario's
/// dimension ([`PlanarSimulation`] or [`SpatialSimulation`]).
pub fn run_scenario(
    scenario: &Scenario,
    seed: u64,
    controller_override: Option<ControllerKind>,
) -> Result<Outcome, SimError> {
    match scenario.dimension {
        2 => PlanarSimulation::new(scenario, seed, controller_override)?.run(&mut NoObserver),
        3 => SpatialSimulation::new(scenario, seed, controller_override)?.run(&mut NoObserver),
        other => Err(SimError::DimensionMismatch {
            scenario: other,
            simulation: 2,
        }),
    }
}
