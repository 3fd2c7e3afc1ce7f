//! The 3-D adapter: rapier3d and parry3d, spheres.

use nalgebra::SVector;
use parry3d::math::Pose;
use parry3d::query;
use parry3d::shape::Ball;
use rapier3d::prelude::{
    ActiveCollisionTypes, ActiveEvents, ChannelEventCollector, ColliderBuilder, ColliderHandle,
    CollisionEvent, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle, Vector,
};

/// nalgebra → glam (f64 → f32).
fn to_glam(v: &SVector<f64, 3>) -> Vector {
    Vector::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

/// glam → nalgebra (f32 → f64, exact).
fn from_glam(v: Vector) -> SVector<f64, 3> {
    SVector::<f64, 3>::new(f64::from(v.x), f64::from(v.y), f64::from(v.z))
}

rapier_adapter!(
    /// The spatial world (rapier3d, parry3d): spheres in space.
    Spatial,
    3
);

/// Builds a boxed [`Spatial`] world (the physics builder of
/// [`crate::scenario::TypedScenario`] at dimension 3).
pub(crate) fn build(setup: &crate::physics::PhysicsSetup<3>) -> crate::physics::BoxedPhysics<3> {
    Box::new(<Spatial as crate::physics::PhysicsAdapter<3>>::new(setup))
}
