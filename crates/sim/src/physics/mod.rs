//! Physics adapters: the only code that knows rapier and parry.
//!
//! [`PhysicsAdapter`] is implemented once per dimension,
//! [`planar::Planar`] (rapier2d/parry2d, discs) and [`spatial::Spatial`]
//! (rapier3d/parry3d, spheres), both generated from one template
//! (`rapier_adapter!` in `physics/template.rs`) so they cannot drift apart.
//! glam ↔ nalgebra conversion happens only inside them.
//!
//! The world they build: zero gravity; a fixed ball collider at each *true*
//! obstacle position; the robot a ball at its *true* start on a kinematic
//! velocity-based body ([`PhysicsKind::Kinematic`]) or on a dynamic body of
//! unit mass with locked rotations, no friction and no restitution
//! ([`PhysicsKind::Dynamic`]). The robot collider has
//! `ActiveCollisionTypes::KINEMATIC_FIXED` (so a kinematic robot sees the
//! fixed obstacles) and `ActiveEvents::COLLISION_EVENTS`; rapier's collision
//! events are kept ([`PhysicsAdapter::engine_events`]) to cross-check the
//! contact monitor. rapier computes in `f32`. rapier's statistics counters
//! are disabled (nothing reads them; they cost ≈ 6 % of a trial).

#[macro_use]
mod template;
pub mod planar;
pub mod spatial;

use nalgebra::SVector;
use serde::Serialize;

use crate::scenario::PhysicsKind;

/// Gain of the dynamic robot's velocity loop on the velocity error, 1/s.
pub const VELOCITY_GAIN_P: f64 = 20.0;
/// Gain on the change of the velocity error per step (dimensionless:
/// `F_d = m · K_d · Δe / dt`).
pub const VELOCITY_GAIN_D: f64 = 0.1;
/// Mass of the dynamic robot.
pub const ROBOT_MASS: f64 = 1.0;

/// What the adapter needs to build its world (true positions).
#[derive(Debug, Clone, PartialEq)]
pub struct PhysicsSetup<const N: usize> {
    /// Kinematic or dynamic robot.
    pub kind: PhysicsKind,
    /// Step length in seconds.
    pub time_step: f64,
    /// Robot radius.
    pub robot_radius: f64,
    /// True start of the robot.
    pub robot_start: SVector<f64, N>,
    /// True obstacle centres and radii.
    pub obstacles: Vec<(SVector<f64, N>, f64)>,
}

/// A collision event as rapier reported it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct EngineEvent {
    /// The step after which it was reported (1 = the first step).
    pub step: u64,
    /// The obstacle involved.
    pub obstacle: usize,
    /// `true` for `Started`, `false` for `Stopped`.
    pub started: bool,
}

/// A physics world behind a trait object: what a
/// [`crate::Simulation`] holds, so that simulation code is generic over the
/// dimension only.
pub type BoxedPhysics<const N: usize> = Box<dyn PhysicsAdapter<N> + Send>;

/// One physics engine world with the robot and the obstacles.
pub trait PhysicsAdapter<const N: usize> {
    /// Build the world.
    fn new(setup: &PhysicsSetup<N>) -> Self
    where
        Self: Sized;
    /// Set the kinematic robot's velocity for the next step.
    fn set_velocity(&mut self, velocity: &SVector<f64, N>);
    /// Set the force on the dynamic robot for the next step.
    fn set_force(&mut self, force: &SVector<f64, N>);
    /// Advance one time step.
    fn step(&mut self);
    /// The robot's true position.
    fn robot_position(&self) -> SVector<f64, N>;
    /// The robot's true velocity.
    fn robot_velocity(&self) -> SVector<f64, N>;
    /// Signed surface distance from the robot to every obstacle (parry
    /// `query::contact`; negative = penetration depth), written into `out`
    /// (one entry per obstacle).
    fn signed_distances(&self, out: &mut [f64]);
    /// Every collision event rapier has reported so far.
    fn engine_events(&self) -> &[EngineEvent];
}

/// The robot's low-level drive: passes the velocity to a kinematic body, or
/// turns it into a force for a dynamic body with a PD loop on the velocity
/// error `e = v_cmd − v`: `F = m (K_p e + K_d (e − e_prev)/dt)` with
/// [`VELOCITY_GAIN_P`], [`VELOCITY_GAIN_D`], [`ROBOT_MASS`].
///
/// This loop is part of the robot's hardware (think wheel encoders), not of
/// the navigation controller: it reads the body's own velocity, never a
/// position, and the navigation controller never sees it.
#[derive(Debug, Clone)]
pub(crate) struct Actuator<const N: usize> {
    kind: PhysicsKind,
    time_step: f64,
    previous_error: SVector<f64, N>,
}

impl<const N: usize> Actuator<N> {
    pub(crate) fn new(kind: PhysicsKind, time_step: f64) -> Self {
        Actuator {
            kind,
            time_step,
            previous_error: SVector::zeros(),
        }
    }

    /// Apply `velocity` to the robot in `physics`.
    pub(crate) fn drive<P: PhysicsAdapter<N> + ?Sized>(
        &mut self,
        physics: &mut P,
        velocity: &SVector<f64, N>,
    ) {
        match self.kind {
            PhysicsKind::Kinematic => physics.set_velocity(velocity),
            PhysicsKind::Dynamic => {
                let error = velocity - physics.robot_velocity();
                let change = (error - self.previous_error) / self.time_step;
                self.previous_error = error;
                let force = (error * VELOCITY_GAIN_P + change * VELOCITY_GAIN_D) * ROBOT_MASS;
                physics.set_force(&force);
            }
        }
    }
}
