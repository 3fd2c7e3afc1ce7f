//! Property tests (proptest) over the core math, on random inputs rather
//! than the hand-picked points of the other suites. They guard:
//! * the collision probability `F_n(d; R, s²)`: `0 ≤ F ≤ 1`, `F + Q = 1`
//!   to a few ulps (Q = 1 − F is computed separately), `∂F/∂d ≤ 0`, and `F`
//!   non-increasing in the distance `d`;
//! * the PNF field on random 2-D scenes: `0 ≤ φ < 1` wherever the point is
//!   free, `φ = 1` outside, and a small step along `−∇φ` (the sample's
//!   descent direction) stays free and lowers φ, compared through
//!   `L = ln(β/γ^k)` (φ decreases in L, and φ itself rounds to 1 in big
//!   worlds, so L must rise). Every case asserts: the field of every drawn
//!   scene builds, and the descent step is checked from every free point
//!   other than the target.
//!
//! Case counts are modest (64 per property) to keep `cargo test` fast.

use nalgebra::Vector2;
use pnf_core::field::{NavigationField, ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::probability::collision_probability;
use pnf_core::threshold::Threshold;
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 64,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    // 0 ≤ F ≤ 1 and F + Q = 1 to a few ulps of 1, and ∂F/∂d ≤ 0, over
    // dimensions 1..=6 and scales from well inside to far outside the ball.
    #[test]
    fn probability_and_complement_sum_to_one(
        dimension in 1u32..=6,
        distance in 0.0f64..200.0,
        radius in 0.0f64..50.0,
        std in 0.01f64..30.0,
    ) {
        let value = collision_probability(dimension, distance, radius, std * std).expect("valid inputs evaluate");
        prop_assert!((0.0..=1.0).contains(&value.probability), "F = {}", value.probability);
        prop_assert!((0.0..=1.0).contains(&value.complement), "Q = {}", value.complement);
        let sum = value.probability + value.complement;
        prop_assert!((sum - 1.0).abs() <= 4.0 * f64::EPSILON, "F + Q - 1 = {:e}", sum - 1.0);
        prop_assert!(value.derivative <= 0.0, "dF/dd = {}", value.derivative);
        prop_assert!(value.derivative.is_finite());
    }

    // F is non-increasing in d: moving the obstacle away never raises the
    // collision probability (up to 1e-15 absolute round-off).
    #[test]
    fn probability_is_non_increasing_in_distance(
        dimension in 1u32..=4,
        near in 0.0f64..100.0,
        gap in 0.0f64..20.0,
        radius in 0.1f64..20.0,
        std in 0.05f64..10.0,
    ) {
        let variance = std * std;
        let a = collision_probability(dimension, near, radius, variance).expect("valid inputs evaluate");
        let b = collision_probability(dimension, near + gap, radius, variance).expect("valid inputs evaluate");
        prop_assert!(
            b.probability <= a.probability + 1e-15,
            "F({}) = {} < F({}) = {}", near, a.probability, near + gap, b.probability
        );
    }

    // φ ∈ [0, 1) in the free set (φ = 1 outside), and a small step along the
    // descent direction raises L (lowers φ) from any free, non-target point.
    #[test]
    fn pnf_is_below_one_when_free_and_descends(
        world in 30.0f64..60.0,
        obstacle_angle in 0.0f64..std::f64::consts::TAU,
        obstacle_distance in 0.0f64..0.6,
        obstacle_radius in 1.0f64..5.0,
        obstacle_std in 0.2f64..3.0,
        robot_std in 0.0f64..2.0,
        query_angle in 0.0f64..std::f64::consts::TAU,
        query_distance in 0.0f64..0.9,
        k in 1.0f64..6.0,
        delta in 0.01f64..0.5,
    ) {
        let obstacle = Vector2::new(obstacle_angle.cos(), obstacle_angle.sin())
            * (obstacle_distance * world);
        let target = -obstacle * 0.5 + Vector2::new(0.0, 0.1 * world);
        let scene = Scene {
            world_radius: world,
            robot: Robot { radius: 1.0, std: robot_std },
            obstacles: vec![ObstacleBelief { mean: obstacle, radius: obstacle_radius, std: obstacle_std }],
            target,
            threshold: Threshold::MaxCollisionProbability(delta),
            obstacle_thresholds: None,
            covariances: None,
            k,
        };
        // Every scene drawn here is valid (radii and STDs in range, Δ in
        // (0, 1), k ≥ 1), so the field always builds; whether the target
        // or the query point is free is not checked by `PnfField::new`
        // and is handled below.
        let field = PnfField::new(&scene).expect("a valid scene builds");
        let q = Vector2::new(query_angle.cos(), query_angle.sin()) * (query_distance * world);
        let sample = field.sample(&q).expect("valid inputs evaluate");
        prop_assert!((0.0..=1.0).contains(&sample.value), "φ = {}", sample.value);
        if !sample.free {
            prop_assert_eq!(sample.value, 1.0);
            return Ok(());
        }
        prop_assert!(sample.value < 1.0 || sample.log_ratio.is_finite(), "φ = {}", sample.value);
        prop_assert!(sample.value < 1.0 || sample.log_ratio < -30.0,
            "φ rounds to 1 only for very negative L, got L = {}", sample.log_ratio);
        let direction = sample.descent_direction();
        if (q - target).norm() < 1e-6 || direction.norm() == 0.0 {
            return Ok(());
        }
        // Step small against the scale on which L changes: L moves by about
        // 1e-4, so a free point stays free (reaching the boundary would take
        // L to −∞) and the first-order rise of L dominates.
        let step = 1e-4 / sample.log_ratio_gradient.norm().max(1.0);
        let next = field.sample(&(q + direction * step)).expect("valid inputs evaluate");
        prop_assert!(next.free, "a descent step of {:e} left the free set", step);
        prop_assert!(
            next.log_ratio >= sample.log_ratio,
            "L fell from {} to {} along the descent direction", sample.log_ratio, next.log_ratio
        );
        prop_assert!(next.value <= sample.value, "φ rose from {} to {}", sample.value, next.value);
    }
}

// The free set includes the target: φ(q_d) = 0 exactly on random scenes.
proptest! {
    #![proptest_config(config())]
    #[test]
    fn pnf_is_zero_at_the_target(
        tx in -10.0f64..10.0,
        ty in -10.0f64..10.0,
        k in 1.0f64..8.0,
    ) {
        let scene = Scene {
            world_radius: 45.0,
            robot: Robot { radius: 3.0, std: 1.0 },
            obstacles: vec![ObstacleBelief { mean: Vector2::new(25.0, 25.0), radius: 4.0, std: 1.0 }],
            target: Vector2::new(tx, ty),
            threshold: Threshold::MaxCollisionProbability(0.1),
            obstacle_thresholds: None,
            covariances: None,
            k,
        };
        let field = PnfField::new(&scene).expect("an admissible scene builds");
        let sample = field.sample(&scene.target).expect("valid inputs evaluate");
        prop_assert_eq!(sample.value, 0.0);
        prop_assert!(sample.free);
    }
}
