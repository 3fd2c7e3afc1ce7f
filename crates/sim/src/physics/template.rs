//! The rapier/parry adapter, written once and instantiated per dimension by
//! `planar.rs` and `spatial.rs`.
//!
//! The invoking module imports the dimension's rapier prelude, parry's
//! `query`, `shape::Ball` and `math::Pose`, and provides `to_glam` /
//! `from_glam` conversions; the macro body uses those names unqualified.

/// Generate a [`PhysicsAdapter`](crate::physics::PhysicsAdapter)
/// implementation named `$name` for dimension `$dim`.
macro_rules! rapier_adapter {
    ($(#[$meta:meta])* $name:ident, $dim:literal) => {
        $(#[$meta])*
        pub struct $name {
            world: PhysicsWorld,
            kind: $crate::scenario::PhysicsKind,
            robot: RigidBodyHandle,
            robot_ball: Ball,
            obstacle_colliders: Vec<ColliderHandle>,
            obstacle_shapes: Vec<(Pose, Ball)>,
            collector: ChannelEventCollector,
            receiver: std::sync::mpsc::Receiver<CollisionEvent>,
            events: Vec<$crate::physics::EngineEvent>,
            steps: u64,
            prediction: f32,
        }

        impl std::fmt::Debug for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.debug_struct(stringify!($name))
                    .field("kind", &self.kind)
                    .field("robot_position", &self.robot_translation())
                    .field("obstacles", &self.obstacle_shapes.len())
                    .field("steps", &self.steps)
                    .finish()
            }
        }

        impl $name {
            fn robot_translation(&self) -> Vector {
                self.world.bodies[self.robot].translation()
            }

            /// The rapier world (its statistics counters are disabled, see
            /// [`PhysicsAdapter::new`](crate::physics::PhysicsAdapter::new)).
            pub fn world(&self) -> &PhysicsWorld {
                &self.world
            }
        }

        impl $crate::physics::PhysicsAdapter<$dim> for $name {
            fn new(setup: &$crate::physics::PhysicsSetup<$dim>) -> Self {
                let mut world = PhysicsWorld::default();
                world.gravity = Vector::ZERO;
                world.integration_parameters.dt = setup.time_step as f32;
                // rapier's statistics counters (on by default) only count
                // (contacts, constraints) and time; nothing here reads
                // them, and summing the solver contacts every step was
                // ≈ 6 % of a trial (BENCHMARKS.md, "Trial throughput").
                world.physics_pipeline.counters.disable();
                if setup.kind == $crate::scenario::PhysicsKind::Kinematic {
                    // No dynamic body: the solver has nothing to solve, and
                    // the velocity-based kinematic robot is integrated once
                    // per step whatever the substep count, so one substep
                    // gives the same trajectory (every golden digest is
                    // unchanged) for a fraction of the pipeline's set-up
                    // (BENCHMARKS.md, "Trial throughput").
                    world.integration_parameters.num_solver_iterations = 1;
                }

                let mut obstacle_colliders = Vec::with_capacity(setup.obstacles.len());
                let mut obstacle_shapes = Vec::with_capacity(setup.obstacles.len());
                let mut extent = 0.0f64;
                for (centre, radius) in &setup.obstacles {
                    let translation = to_glam(centre);
                    let (_, collider) = world.insert(
                        RigidBodyBuilder::fixed().translation(translation),
                        ColliderBuilder::ball(*radius as f32),
                    );
                    obstacle_colliders.push(collider);
                    obstacle_shapes.push((Pose::from_translation(translation), Ball::new(*radius as f32)));
                    extent = extent.max(centre.norm() + radius);
                }

                let body = match setup.kind {
                    $crate::scenario::PhysicsKind::Kinematic => RigidBodyBuilder::kinematic_velocity_based(),
                    $crate::scenario::PhysicsKind::Dynamic => RigidBodyBuilder::dynamic()
                        .lock_rotations()
                        .linear_damping(0.0)
                        .can_sleep(false)
                        .ccd_enabled(true),
                }
                .translation(to_glam(&setup.robot_start));
                let collider = ColliderBuilder::ball(setup.robot_radius as f32)
                    .mass($crate::physics::ROBOT_MASS as f32)
                    .friction(0.0)
                    .restitution(0.0)
                    .active_collision_types(ActiveCollisionTypes::default() | ActiveCollisionTypes::KINEMATIC_FIXED)
                    .active_events(ActiveEvents::COLLISION_EVENTS);
                let (robot, _) = world.insert(body, collider);

                let (collision_sender, receiver) = std::sync::mpsc::channel();
                let (force_sender, _) = std::sync::mpsc::channel();
                let (tear_sender, _) = std::sync::mpsc::channel();
                let collector = ChannelEventCollector::new(collision_sender, force_sender, tear_sender);
                // A prediction distance beyond any possible separation makes
                // parry report a signed distance for every pair.
                extent = extent.max(setup.robot_start.norm()) + setup.robot_radius;
                let prediction = (4.0 * extent + 1.0) as f32;
                $name {
                    world,
                    kind: setup.kind,
                    robot,
                    robot_ball: Ball::new(setup.robot_radius as f32),
                    obstacle_colliders,
                    obstacle_shapes,
                    collector,
                    receiver,
                    events: Vec::new(),
                    steps: 0,
                    prediction,
                }
            }

            fn set_velocity(&mut self, velocity: &nalgebra::SVector<f64, $dim>) {
                self.world.bodies[self.robot].set_linvel(to_glam(velocity), true);
            }

            fn set_force(&mut self, force: &nalgebra::SVector<f64, $dim>) {
                let body = &mut self.world.bodies[self.robot];
                body.reset_forces(false);
                body.add_force(to_glam(force), true);
            }

            fn step(&mut self) {
                self.world.step_with_events(&(), &self.collector);
                self.steps += 1;
                while let Ok(event) = self.receiver.try_recv() {
                    let (a, b) = (event.collider1(), event.collider2());
                    if let Some(obstacle) = self.obstacle_colliders.iter().position(|&h| h == a || h == b) {
                        self.events.push($crate::physics::EngineEvent {
                            step: self.steps,
                            obstacle,
                            started: event.started(),
                        });
                    }
                }
            }

            fn robot_position(&self) -> nalgebra::SVector<f64, $dim> {
                from_glam(self.robot_translation())
            }

            fn robot_velocity(&self) -> nalgebra::SVector<f64, $dim> {
                from_glam(self.world.bodies[self.robot].linvel())
            }

            fn signed_distances(&self, out: &mut [f64]) {
                let robot = Pose::from_translation(self.robot_translation());
                for ((pose, ball), slot) in self.obstacle_shapes.iter().zip(out.iter_mut()) {
                    *slot = match query::contact(&robot, &self.robot_ball, pose, ball, self.prediction) {
                        Ok(Some(contact)) => f64::from(contact.dist),
                        // Not reachable for two balls within the prediction
                        // distance; report the centre distance minus radii.
                        _ => f64::from((pose.translation - robot.translation).length() - ball.radius - self.robot_ball.radius),
                    };
                }
            }

            fn engine_events(&self) -> &[$crate::physics::EngineEvent] {
                &self.events
            }
        }
    };
}
