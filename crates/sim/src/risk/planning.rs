//! The belief a prediction plans on: the one the controller will act on.
//!
//! Rule (decided for the path-risk mode and `pnf risk`, docs/risk.md):
//! obstacle beliefs are the prior ones (obstacle sensors, if any, only make
//! the prediction conservative); the robot's variance is the one its
//! estimator will hold *mid-run*, at `t_mid = |target − start| / (2 v_max)`
//! (half the time of a straight run at the speed limit), computed by
//! replaying the estimator's covariance clock exactly: the Kalman variance
//! does not depend on the measured values, only on the sensor schedule and
//! the process noise. A static estimator keeps the prior variance. For the
//! Table 1 scene (prior STD 4, fixes at 5 Hz with STD 1, process noise 1)
//! this is STD 0.6 — the localised robot, not the prior that would make
//! every small Δ inadmissible.

use nalgebra::SVector;

use crate::belief::Belief;
use crate::estimator::Estimator;
use crate::scenario::{EstimatorKind, TypedScenario};
use crate::sensor::{Body, Observation};

/// The time at which the planning variance is read (see the module doc).
pub fn planning_time<const N: usize>(scenario: &TypedScenario<'_, N>) -> f64 {
    let distance = (scenario.target() - scenario.robot_mean()).norm();
    0.5 * distance / scenario.robot().speed_limit
}

/// The robot variance the estimator holds at `time`, from the prior
/// belief, the sensor schedule and the process noise (zero innovations:
/// the variance does not depend on them). With a full covariance this is
/// its largest eigenvalue ([`robot_belief_at`] has the matrix).
pub fn robot_variance_at<const N: usize>(scenario: &TypedScenario<'_, N>, time: f64) -> f64 {
    robot_belief_at(scenario, time).variance
}

/// The robot belief the estimator holds at `time` (at the start mean):
/// the variance of [`robot_variance_at`] and, for an anisotropic belief
/// or a per-axis sensor fused by the Kalman estimator, the full
/// covariance replayed the same way (the sensor's per-axis noise
/// `diag(σ_j²)` at each fix).
pub fn robot_belief_at<const N: usize>(
    scenario: &TypedScenario<'_, N>,
    time: f64,
) -> crate::belief::BodyBelief<N> {
    let prior = scenario.prior_belief();
    let simulation = scenario.simulation();
    if simulation.estimator == EstimatorKind::Static {
        return prior.robot;
    }
    let sensor = scenario.sensors().robot;
    let axes = crate::sensor::axes_covariance::<N>(scenario.sensors().robot_axes);
    let dt = simulation.time_step;
    let steps = (time / dt).ceil().max(0.0) as u64;
    let mut estimator = Estimator::new(simulation.estimator, simulation.process_noise, prior);
    let mut taken: u64 = 0;
    let zero = SVector::<f64, N>::zeros();
    for step in 0..steps {
        let now = step as f64 * dt;
        // The sensor's own schedule (`sensor.rs`): due when t·rate ≥ taken.
        if sensor.rate > 0.0 && now * sensor.rate + 1e-9 >= taken as f64 {
            taken += 1;
            let mean = estimator.belief().robot.mean;
            estimator.observe(&Observation {
                body: Body::Robot,
                position: mean,
                variance: sensor.std * sensor.std,
                covariance: axes,
                range_bearing: None,
            });
        }
        estimator.predict(&zero, dt);
    }
    estimator.belief().robot
}

/// The largest robot variance over one sensor period after the planning
/// time (the variance just before a fix; the planning variance itself for
/// a static estimator or a silent sensor): the Δ-regions breathe between
/// the two as the filter predicts and updates.
pub fn peak_variance<const N: usize>(scenario: &TypedScenario<'_, N>) -> f64 {
    peak_belief(scenario).variance
}

/// The robot belief at the time of [`peak_variance`] (its full
/// covariance there, for an anisotropic belief: the one whose largest
/// eigenvalue peaks; the first such time on ties).
pub fn peak_belief<const N: usize>(
    scenario: &TypedScenario<'_, N>,
) -> crate::belief::BodyBelief<N> {
    let start = planning_time(scenario);
    let rate = scenario.sensors().robot.rate;
    let dt = scenario.simulation().time_step;
    let mut peak = robot_belief_at(scenario, start);
    if rate > 0.0 && scenario.simulation().estimator != EstimatorKind::Static {
        let steps = ((1.0 / rate) / dt).ceil().clamp(1.0, 1000.0) as u64;
        for step in 1..=steps {
            let candidate = robot_belief_at(scenario, start + step as f64 * dt);
            if candidate.variance > peak.variance {
                peak = candidate;
            }
        }
    }
    peak
}

/// The planning belief: prior obstacle beliefs, the robot at its start
/// mean with the mid-run variance (and covariance, when anisotropic).
pub fn planning_belief<const N: usize>(scenario: &TypedScenario<'_, N>) -> Belief<N> {
    let mut belief = scenario.prior_belief();
    let robot = robot_belief_at(scenario, planning_time(scenario));
    belief.robot.variance = robot.variance;
    belief.robot.covariance = robot.covariance;
    belief
}
