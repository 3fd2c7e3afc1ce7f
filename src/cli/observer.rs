//! The bridge from the simulator's read-only snapshots to the log's plain
//! frames: the one place where `pnf-sim` and `pnf-log` types meet.

use nalgebra::SVector;
use pnf_log::frame::{
    ContactEvent, ContactPhase, Observation, Observed, ObstacleFrame, ObstacleInfo, Point, RunInfo,
    StepFrame,
};
use pnf_log::{LogError, Recorder};
use pnf_sim::controller::DeltaRegions;
use pnf_sim::sensor::Body;
use pnf_sim::{
    ContactPhase as SimPhase, ContactTransition, ControllerConfig, Observer, Outcome, Scenario,
    Simulation, Snapshot,
};
use std::path::{Path, PathBuf};

fn point<const N: usize>(v: &SVector<f64, N>) -> Point {
    let mut p = [0.0; 3];
    for (slot, value) in p.iter_mut().zip(v.iter()) {
        *slot = *value;
    }
    p
}

fn point_from_slice(v: &[f64]) -> Point {
    let mut p = [0.0; 3];
    for (slot, value) in p.iter_mut().zip(v) {
        *slot = *value;
    }
    p
}

/// The run's fixed facts for the log header.
pub fn run_info<const N: usize>(
    scenario: &Scenario,
    path: &Path,
    text: &str,
    seed: u64,
    simulation: &Simulation<N>,
) -> RunInfo {
    let threshold = simulation.controller_config().threshold;
    RunInfo {
        scenario: super::run::scenario_stem(path),
        scenario_text: text.to_string(),
        seed,
        controller: simulation.controller_config().kind.as_str().to_string(),
        dimension: N as u32,
        version: env!("CARGO_PKG_VERSION").to_string(),
        world_radius: scenario.world_radius(),
        robot_radius: scenario.robot().radius,
        target: point_from_slice(scenario.target_components()),
        obstacles: scenario
            .obstacles()
            .iter()
            .zip(simulation.true_obstacles())
            .map(|(spec, truth)| ObstacleInfo {
                radius: spec.radius,
                true_position: point(truth),
            })
            .collect(),
        threshold: format!("{} = {}", threshold.field_name(), threshold.value()),
    }
}

/// Simulated seconds between recomputations of the Δ-region radii (a root
/// solve per obstacle; beliefs change slowly).
const REGION_INTERVAL: f64 = 0.05;

/// Simulated seconds between recomputations of the drawn plan (a planner
/// run on the current belief).
const PLAN_INTERVAL: f64 = 0.5;
/// Most planner steps for the drawn plan.
const PLAN_MAX_STEPS: usize = 20_000;
/// Most points of the drawn plan (evenly thinned).
const PLAN_MAX_POINTS: usize = 200;

/// Records every step into an optional [`Recorder`]; remembers the first
/// recording error instead of stopping the simulation.
pub struct LogObserver<const N: usize> {
    recorder: Option<Recorder>,
    error: Option<LogError>,
    target: SVector<f64, N>,
    config: ControllerConfig<N>,
    regions: DeltaRegions,
    regions_time: Option<f64>,
    last_frame: Option<StepFrame>,
    /// When the open (or last) contact episode of each obstacle began.
    episode_starts: Vec<f64>,
    /// When the drawn plan was last computed.
    plan_time: Option<f64>,
}

impl<const N: usize> LogObserver<N> {
    /// An observer feeding `recorder` (or doing nothing without one).
    pub fn new(recorder: Option<Recorder>, simulation: &Simulation<N>) -> Self {
        let config = simulation.controller_config().clone();
        Self {
            recorder,
            error: None,
            target: config.target,
            config,
            regions: DeltaRegions::new(),
            regions_time: None,
            last_frame: None,
            episode_starts: Vec::new(),
            plan_time: None,
        }
    }

    /// Records episodes still open at the end of the run (their `ended`
    /// record at the last time, with the episode's own largest depth).
    pub fn close_episodes(&mut self, transitions: &[ContactTransition]) {
        if self.error.is_some() {
            return;
        }
        if let Err(error) = self.record_transitions(transitions) {
            self.error = Some(error);
        }
    }

    fn record_transitions(&mut self, transitions: &[ContactTransition]) -> Result<(), LogError> {
        let Some(recorder) = self.recorder.as_mut() else {
            return Ok(());
        };
        for transition in transitions {
            let index = transition.obstacle;
            if self.episode_starts.len() <= index {
                self.episode_starts.resize(index + 1, 0.0);
            }
            if transition.phase == SimPhase::Began {
                self.episode_starts[index] = transition.time;
            }
            recorder.record_contact(&ContactEvent {
                time: transition.time,
                obstacle: i64::try_from(index).unwrap_or(i64::MAX),
                phase: match transition.phase {
                    SimPhase::Began => ContactPhase::Began,
                    SimPhase::Ended | SimPhase::EndedAtFinish => ContactPhase::Ended,
                },
                depth: transition.depth,
                episode: transition.episode as usize,
                start_time: self.episode_starts[index],
                at_finish: transition.phase == SimPhase::EndedAtFinish,
            })?;
        }
        Ok(())
    }

    /// The first recording error, if any.
    pub fn take_error(&mut self) -> Option<LogError> {
        self.error.take()
    }

    /// Finishes the log (if any) with `outcome`; returns its path.
    pub fn finish(mut self, outcome: &serde_json::Value) -> Result<Option<PathBuf>, LogError> {
        match self.recorder.take() {
            Some(recorder) => recorder.finish(self.last_frame.as_ref(), outcome).map(Some),
            None => Ok(None),
        }
    }

    fn update_regions(&mut self, snapshot: &Snapshot<'_, N>) {
        let due = self
            .regions_time
            .is_none_or(|t| snapshot.time - t >= REGION_INTERVAL);
        if due {
            self.regions_time = Some(snapshot.time);
            self.regions.update(&self.config, snapshot.belief);
        }
    }

    /// The plan on the current belief when one is due (first step, then
    /// every [`PLAN_INTERVAL`]), thinned to [`PLAN_MAX_POINTS`]; an empty
    /// plan where the planner cannot start (the belief outside the free
    /// set).
    fn plan_if_due(&mut self, snapshot: &Snapshot<'_, N>) -> Option<Vec<Point>> {
        let due = self
            .plan_time
            .is_none_or(|t| snapshot.time - t >= PLAN_INTERVAL);
        if !due {
            return None;
        }
        self.plan_time = Some(snapshot.time);
        let points =
            match pnf_sim::risk::plan_on_belief(&self.config, snapshot.belief, PLAN_MAX_STEPS) {
                Ok(path) => path.points,
                Err(_) => Vec::new(),
            };
        let stride = points.len().div_ceil(PLAN_MAX_POINTS).max(1);
        let mut drawn: Vec<Point> = points.iter().step_by(stride).map(point).collect();
        if let Some(last) = points.last()
            && (points.len() - 1) % stride != 0
        {
            drawn.push(point(last));
        }
        Some(drawn)
    }

    fn record(&mut self, snapshot: &Snapshot<'_, N>) -> Result<(), LogError> {
        self.update_regions(snapshot);
        if self.recorder.is_none() {
            return Ok(());
        }
        let plan = self.plan_if_due(snapshot);
        let Some(recorder) = self.recorder.as_mut() else {
            return Ok(());
        };
        let truth = &snapshot.truth;
        let clearance = snapshot
            .distances
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let frame = StepFrame {
            time: snapshot.time,
            robot_true: point(&truth.robot_position),
            robot_belief: point(&snapshot.belief.robot.mean),
            robot_std: snapshot.belief.robot.variance.sqrt(),
            robot_covariance: snapshot.belief.robot.covariance.as_ref().map(covariance),
            velocity: point(&snapshot.command.velocity),
            descent: point(&snapshot.field.descent_direction()),
            touching: snapshot.contacts.iter().map(|c| c.touching).collect(),
            obstacles: snapshot
                .belief
                .obstacles
                .iter()
                .enumerate()
                .map(|(index, belief)| ObstacleFrame {
                    belief_mean: point(&belief.mean),
                    belief_std: belief.variance.sqrt(),
                    belief_covariance: belief.covariance.as_ref().map(covariance),
                    delta_region_radius: self.regions.radii().get(index).copied().flatten(),
                    level: self.regions.levels().get(index).copied().flatten(),
                    collision_probability: snapshot
                        .field
                        .collision_probabilities
                        .get(index)
                        .copied()
                        .unwrap_or(0.0),
                })
                .collect(),
            threshold: self.config.threshold.value(),
            phi: snapshot.field.value,
            gradient_norm: snapshot.field.gradient.norm(),
            speed: snapshot.command.velocity.norm(),
            distance_to_target: (truth.robot_position - self.target).norm(),
            clearance: if clearance.is_finite() {
                clearance
            } else {
                f64::MAX
            },
            observations: snapshot
                .observations
                .iter()
                .map(|o| Observation {
                    body: match o.body {
                        Body::Robot => Observed::Robot,
                        Body::Obstacle(i) => Observed::Obstacle(i),
                    },
                    position: point(&o.position),
                })
                .collect(),
            plan,
        };
        recorder.record_step(&frame)?;
        self.record_transitions(snapshot.contact_transitions)?;
        self.last_frame = Some(frame);
        Ok(())
    }
}

impl<const N: usize> Observer<N> for LogObserver<N> {
    fn on_step(&mut self, snapshot: &Snapshot<'_, N>) {
        if self.error.is_some() {
            return;
        }
        if let Err(error) = self.record(snapshot) {
            self.error = Some(error);
        }
    }

    fn on_finish(&mut self, _outcome: &Outcome) {}
}

/// A covariance of dimension `N` as the log's 3 × 3 (zeros beyond `N`).
fn covariance<const N: usize>(matrix: &nalgebra::SMatrix<f64, N, N>) -> pnf_log::frame::Covariance {
    let mut out = [[0.0; 3]; 3];
    for (i, row) in out.iter_mut().enumerate().take(N.min(3)) {
        for (j, entry) in row.iter_mut().enumerate().take(N.min(3)) {
            *entry = matrix[(i, j)];
        }
    }
    out
}
