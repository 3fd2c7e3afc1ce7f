//! What observers see: a read-only [`Snapshot`] after every step.

use nalgebra::SVector;
use pnf_core::field::FieldSample;

use crate::belief::Belief;
use crate::controller::Command;
use crate::monitor::{ContactStats, ContactTransition};
use crate::outcome::{Outcome, Termination};
use crate::sensor::Observation;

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
    /// Contact episodes that began or ended in this step.
    pub contact_transitions: &'a [ContactTransition],
    /// Set on the last step.
    pub termination: Option<Termination>,
}
