//! The 2-D adapter: rapier2d and parry2d, discs.

use nalgebra::SVector;
use parry2d::math::Pose;
use parry2d::query;
use parry2d::shape::Ball;
use rapier2d::prelude::{
    ActiveCollisionTypes, ActiveEvents, ChannelEventCollector, ColliderBuilder, ColliderHandle,
    CollisionEvent, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, Vector,
};

/// nalgebra → glam (f64 → f32).
fn to_glam(v: &SVector<f64, 2>) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32)
}

/// glam → nalgebra (f32 → f64, exact).
fn from_glam(v: Vector) -> SVector<f64, 2> {
    SVector::<f64, 2>::new(f64::from(v.x), f64::from(v.y))
}

rapier_adapter!(
    /// The planar world (rapier2d, parry2d): discs in the plane.
    Planar,
    2
);

/// Builds a boxed [`Planar`] world (the physics builder of
/// [`crate::scenario::TypedScenario`] at dimension 2).
pub(crate) fn build(setup: &crate::physics::PhysicsSetup<2>) -> crate::physics::BoxedPhysics<2> {
    Box::new(<Planar as crate::physics::PhysicsAdapter<2>>::new(setup))
}
