//! Gradient-flow path planning on a [`NavigationField`] (docs/math.md §4,
//! "Following the field"; the paper's summary: "following its gradient
//! produces a path that decreases the probability for collision with the
//! obstacles and converges to the target point").
//!
//! The path is the arc-length discretisation of the normalised flow
//! `q̇ = −∇φ/|∇φ|`:
//!
//! ```text
//! q_{j+1} = q_j + h_j · d_j,   d_j = FieldSample::descent_direction(q_j) = −∇L/|∇L|,
//! ```
//!
//! **Step rule.** The trial length is `min(h, |q_j − q_d|)` (never past the
//! target; near `q_d` the direction points at `q_d`, so the distance shrinks
//! geometrically). A trial point is accepted only if it is in the free set
//! and `φ` strictly decreases there, tested as a strict *increase* of
//! `L = ln(β/γ^k)` (`φ` is a decreasing function of `L`, and `L` stays
//! resolvable where `φ` rounds to 1 in large worlds). Otherwise `h` is
//! halved and the step retried; after an accepted step `h` doubles again, up
//! to [`PlannerOptions::step`]. The run stops with
//!
//! * [`StopReason::Reached`]: `|q − q_d| ≤ goal_tolerance`;
//! * [`StopReason::CriticalPoint`]: no descent step of length `≥ min_step`
//!   exists, or the direction is zero (a local minimum or saddle of `φ`);
//! * [`StopReason::LeftFreeSet`]: the start is outside the free set (an
//!   accepted step never leaves it);
//! * [`StopReason::StepLimit`]: `max_steps` steps were accepted.
//!
//! Because every accepted point is free, the per-instant collision
//! probabilities at the path points are below the threshold levels (`p_i < Δ`
//! in max-collision-probability mode); [`Path::max_collision_probability`]
//! reports the largest one met.

use crate::field::{FieldError, NavigationField};
use nalgebra::SVector;
use thiserror::Error;

/// Step-size control of [`plan`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerOptions {
    /// Largest step length (scene units), `> 0`.
    pub step: f64,
    /// Smallest step length tried before declaring a critical point, in `(0, step]`.
    pub min_step: f64,
    /// Distance to the target at which the run counts as reached, `> 0`.
    pub goal_tolerance: f64,
    /// Largest number of accepted steps.
    pub max_steps: usize,
}

impl Default for PlannerOptions {
    /// `step = 0.1`, `min_step = 1e-9`, `goal_tolerance = 1e-6`,
    /// `max_steps = 100 000` (sized for worlds of tens of units).
    fn default() -> Self {
        PlannerOptions {
            step: 0.1,
            min_step: 1e-9,
            goal_tolerance: 1e-6,
            max_steps: 100_000,
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StopReason {
    /// The target was reached within the goal tolerance.
    Reached,
    /// No descent step was possible: a critical point other than the target.
    CriticalPoint,
    /// The start point is outside the free set.
    LeftFreeSet,
    /// The step limit was hit.
    StepLimit,
}

/// A planned path.
#[derive(Debug, Clone, PartialEq)]
pub struct Path<const N: usize> {
    /// Accepted points, starting with the start point.
    pub points: Vec<SVector<f64, N>>,
    /// Sum of the segment lengths.
    pub length: f64,
    /// The largest per-instant collision probability met: the maximum over
    /// path points and obstacles of `p_i`.
    pub max_collision_probability: f64,
    /// The largest probability of being outside the world met along the path.
    pub max_exit_probability: f64,
    /// Why the run ended.
    pub stop: StopReason,
    /// Number of field samples taken.
    pub evaluations: usize,
}

/// Why a path could not be planned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlanError {
    /// An option is out of its domain.
    #[error("planner option {name} must be {requirement}, got {value}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
        /// The value received.
        value: f64,
    },
    /// The field could not be sampled.
    #[error(transparent)]
    Field(#[from] FieldError),
}

impl PlannerOptions {
    /// Checks the options (finite, positive, `min_step <= step`).
    pub fn validate(&self) -> Result<(), PlanError> {
        let positive = |name, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(PlanError::InvalidOption {
                    name,
                    requirement: "finite and > 0",
                    value,
                })
            }
        };
        positive("step", self.step)?;
        positive("min_step", self.min_step)?;
        positive("goal_tolerance", self.goal_tolerance)?;
        if self.min_step > self.step {
            return Err(PlanError::InvalidOption {
                name: "min_step",
                requirement: "<= step",
                value: self.min_step,
            });
        }
        Ok(())
    }
}

/// Follows the normalised negative gradient of `field` from `start` (module
/// docs for the step rule). Fails on invalid options or if the field cannot
/// be sampled (non-finite start).
pub fn plan<const N: usize, F: NavigationField<N> + ?Sized>(
    field: &F,
    start: &SVector<f64, N>,
    options: &PlannerOptions,
) -> Result<Path<N>, PlanError> {
    options.validate()?;
    let target = *field.target();
    let mut q = *start;
    let mut current = field.sample(&q)?;
    let mut path = Path {
        points: vec![q],
        length: 0.0,
        max_collision_probability: current.max_collision_probability,
        max_exit_probability: current.exit_probability,
        stop: StopReason::StepLimit,
        evaluations: 1,
    };
    if !current.free {
        path.stop = StopReason::LeftFreeSet;
        return Ok(path);
    }
    let mut h = options.step;
    for _ in 0..options.max_steps {
        let distance = (q - target).norm();
        if distance <= options.goal_tolerance {
            path.stop = StopReason::Reached;
            return Ok(path);
        }
        let direction = current.descent_direction();
        if direction == SVector::<f64, N>::zeros() {
            path.stop = StopReason::CriticalPoint;
            return Ok(path);
        }
        loop {
            let trial_length = h.min(distance);
            let trial = q + direction * trial_length;
            let sample = field.sample(&trial)?;
            path.evaluations += 1;
            if sample.free && sample.log_ratio > current.log_ratio {
                path.length += (trial - q).norm();
                q = trial;
                path.max_collision_probability = path
                    .max_collision_probability
                    .max(sample.max_collision_probability);
                path.max_exit_probability = path.max_exit_probability.max(sample.exit_probability);
                current = sample;
                path.points.push(q);
                h = (2.0 * trial_length).min(options.step);
                break;
            }
            h = 0.5 * trial_length;
            if h < options.min_step {
                path.stop = StopReason::CriticalPoint;
                return Ok(path);
            }
        }
    }
    if (q - target).norm() <= options.goal_tolerance {
        path.stop = StopReason::Reached;
    }
    Ok(path)
}
