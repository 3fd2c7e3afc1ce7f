//! Guards the gradient-flow planner (crates/core/src/planner.rs): the
//! paper-like 2-D scene and a 3-D scene are solved with every path point
//! in the free set, the reported statistics are those of the path, and the
//! stop reasons StepLimit / LeftFreeSet and invalid options behave as
//! documented. (CriticalPoint is exercised in tests/convergence.rs, at a
//! spurious minimum the convergence check finds.)

use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::field::{NavigationField, NfField, ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::planner::{Path, PlanError, PlannerOptions, StopReason, plan};
use pnf_core::threshold::Threshold;

fn obstacle<const N: usize>(mean: [f64; N], radius: f64, std: f64) -> ObstacleBelief<N> {
    ObstacleBelief {
        mean: SVector::from(mean),
        radius,
        std,
    }
}

/// The paper's example (section "Some Examples", Fig. a): world radius 45;
/// obstacle radii 4, 4, 2 with position STDs 6, 5, 4; robot radius 3, STD
/// 4; Δ = 0.1; k = 5. The paper gives no positions; ours: A (r 4, STD 6) at
/// (10, 8), B (r 4, STD 5) at (−2, −20), C (r 2, STD 4) at (−14, 6), start
/// (−28, 0), target (28, 0). The Δ-regions have radii 13.17, 12.83 and
/// 9.55 and the free world radius is 36.67 (tests/thresholds.rs), so the
/// regions are disjoint and inside the world, while the straight segment
/// passes 6 units from C and 8 from A, through both regions.
fn paper_scene() -> (Scene<2>, Vector2<f64>) {
    let scene = Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([10.0, 8.0], 4.0, 6.0),
            obstacle([-2.0, -20.0], 4.0, 5.0),
            obstacle([-14.0, 6.0], 2.0, 4.0),
        ],
        target: Vector2::new(28.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    };
    (scene, Vector2::new(-28.0, 0.0))
}

/// The same obstacles lifted to 3-D with out-of-plane offsets; the
/// straight segment still crosses A's region (8 units from its centre).
fn paper_scene_3d() -> (Scene<3>, Vector3<f64>) {
    let scene = Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([10.0, 8.0, 0.0], 4.0, 6.0),
            obstacle([-2.0, -20.0, 5.0], 4.0, 5.0),
            obstacle([-14.0, 6.0, -3.0], 2.0, 4.0),
        ],
        target: Vector3::new(28.0, 0.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    };
    (scene, Vector3::new(-28.0, 0.0, 0.0))
}

/// Checks a reached path: the straight segment was blocked, every point is
/// free (re-sampled), the reported maxima equal the maxima over the points
/// and are below Δ = 0.1 (the free set is p_i < Δ, Q_in < Δ), the length is
/// the sum of the segments (to 1e-9 relative) and at least the straight
/// distance, and the end is within the goal tolerance.
fn check_reached<const N: usize, F: NavigationField<N>>(
    field: &F,
    start: &SVector<f64, N>,
    path: &Path<N>,
    max_length: f64,
) {
    let target = *field.target();
    let blocked = (0..=1000).any(|j| {
        let q = start + (target - start) * (j as f64 / 1000.0);
        !field.sample(&q).expect("valid").free
    });
    assert!(blocked, "the straight segment must cross a Δ-region");
    assert_eq!(path.stop, StopReason::Reached);
    assert_eq!(path.points[0], *start);
    let end = path.points[path.points.len() - 1];
    assert!((end - target).norm() <= 1e-6, "end {:?}", end.as_slice());
    let mut max_p: f64 = 0.0;
    let mut max_exit: f64 = 0.0;
    for q in &path.points {
        let s = field.sample(q).expect("valid");
        assert!(
            s.free,
            "path point {:?} is outside the free set",
            q.as_slice()
        );
        max_p = max_p.max(s.max_collision_probability);
        max_exit = max_exit.max(s.exit_probability);
    }
    assert_eq!(path.max_collision_probability, max_p);
    assert_eq!(path.max_exit_probability, max_exit);
    assert!(max_p < 0.1 && max_exit < 0.1);
    let length: f64 = path.points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    assert!((path.length - length).abs() <= 1e-9 * length);
    let straight = (target - start).norm();
    assert!(
        path.length >= straight && path.length <= max_length,
        "length {} (straight {straight})",
        path.length
    );
}

/// The paper-like 2-D scene: the PNF path reaches the target around the
/// regions of C and A. The length bound 1.5× the straight 56 units is a
/// sanity bound (a detour around two regions of radius ~13 adds far less).
#[test]
fn paper_scene_is_solved_in_2d() {
    let (scene, start) = paper_scene();
    let field = PnfField::new(&scene).expect("valid scene");
    let path = plan(&field, &start, &PlannerOptions::default()).expect("plannable");
    check_reached(&field, &start, &path, 84.0);
    assert!(
        path.max_collision_probability > 0.01,
        "the path passes close to the obstacles"
    );
}

/// The 3-D scene is solved the same way (same bounds and reasons).
#[test]
fn paper_scene_is_solved_in_3d() {
    let (scene, start) = paper_scene_3d();
    let field = PnfField::new(&scene).expect("valid scene");
    let path = plan(&field, &start, &PlannerOptions::default()).expect("plannable");
    check_reached(&field, &start, &path, 84.0);
}

/// The NF baseline drives the same planner (through the trait): in the
/// paper scene with obstacle A alone its inflated ball (radius
/// 7 + 1.645·7.21 = 18.9) blocks the segment, and the NF path reaches the
/// target around it with every point in the NF free set.
#[test]
fn nf_baseline_is_planned_through_the_same_trait() {
    let (mut scene, start) = paper_scene();
    scene.obstacles.truncate(1);
    let nf = NfField::new(&scene).expect("valid scene");
    let path = plan(&nf, &start, &PlannerOptions::default()).expect("plannable");
    check_reached(&nf, &start, &path, 84.0);
}

/// A start inside a Δ-region stops at once with LeftFreeSet and a
/// one-point path; a step limit of 5 gives 6 points and StepLimit.
#[test]
fn start_outside_free_set_and_step_limit_are_reported() {
    let (scene, start) = paper_scene();
    let field = PnfField::new(&scene).expect("valid scene");
    let inside = scene.obstacles[0].mean;
    let path = plan(&field, &inside, &PlannerOptions::default()).expect("plannable");
    assert_eq!(path.stop, StopReason::LeftFreeSet);
    assert_eq!(path.points, vec![inside]);
    assert_eq!(path.length, 0.0);
    let options = PlannerOptions {
        max_steps: 5,
        ..PlannerOptions::default()
    };
    let path = plan(&field, &start, &options).expect("plannable");
    assert_eq!(path.stop, StopReason::StepLimit);
    assert_eq!(path.points.len(), 6);
    // Far from the obstacles every step is accepted at full length 0.1.
    assert!((path.length - 0.5).abs() <= 1e-12, "length {}", path.length);
}

/// Invalid options and starts are errors naming the option, not panics.
#[test]
fn invalid_options_are_errors() {
    let (scene, start) = paper_scene();
    let field = PnfField::new(&scene).expect("valid scene");
    let bad = PlannerOptions {
        step: 0.0,
        ..PlannerOptions::default()
    };
    let error = plan(&field, &start, &bad).expect_err("step = 0");
    assert_eq!(
        error.to_string(),
        "planner option step must be finite and > 0, got 0"
    );
    let bad = PlannerOptions {
        min_step: 1.0,
        ..PlannerOptions::default()
    };
    assert!(matches!(
        plan(&field, &start, &bad),
        Err(PlanError::InvalidOption {
            name: "min_step",
            ..
        })
    ));
    let bad = PlannerOptions {
        goal_tolerance: f64::NAN,
        ..PlannerOptions::default()
    };
    assert!(plan(&field, &start, &bad).is_err());
    assert!(matches!(
        plan(
            &field,
            &Vector2::new(f64::INFINITY, 0.0),
            &PlannerOptions::default()
        ),
        Err(PlanError::Field(_))
    ));
}
