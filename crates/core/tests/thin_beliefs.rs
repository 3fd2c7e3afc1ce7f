//! Guards the PNF's thin-belief limits (docs/math.md §3.2 and §4.1): as the
//! combined STD `s → 0` the obstacle term must tend continuously to a
//! deterministic barrier that vanishes on the disc `|q − q_i| = R_i` with a
//! finite, repelling gradient (before the floor, `s = 0` gave `β_i = Δ`
//! everywhere outside the disc and a zero gradient, so nothing kept the
//! robot out); the confidence mode's level must stay below 1 and put the
//! Δ-region on the disc; huge STDs must stay finite.
//!
//! References are independent of the field code: central finite
//! differences of `L` (step 1e-6; truncation ~h²|L'''|, round-off
//! ~1e-16·|L|/h, both below 1e-7 relative at the test points), the
//! closed-form limits `r^Δ → R` and `ℓ → 1 − c`, and the planner's path
//! checked against the disc geometry.

use nalgebra::Vector2;
use pnf_core::field::{NavigationField, ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::planner::{PlannerOptions, StopReason, plan};
use pnf_core::threshold::{BARRIER_WIDTH_RATIO, Threshold, level_radius};

/// One obstacle (radius 4 at (0, 0.5)) on the straight path from (−30, 0)
/// to (30, 0); robot radius 3, so R = 7. Robot and obstacle STD `s/√2`
/// each (or all of `s` on one of them).
fn scene(robot_std: f64, obstacle_std: f64, threshold: Threshold) -> Scene<2> {
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: robot_std,
        },
        obstacles: vec![ObstacleBelief {
            mean: Vector2::new(0.0, 0.5),
            radius: 4.0,
            std: obstacle_std,
        }],
        target: Vector2::new(30.0, 0.0),
        threshold,
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    }
}

const MODES: [Threshold; 3] = [
    Threshold::MaxCollisionProbability(0.1),
    Threshold::Confidence(0.1),
    Threshold::Confidence(0.9),
];

fn finite_difference(field: &PnfField<2>, q: Vector2<f64>) -> Vector2<f64> {
    let h = 1e-6;
    let mut g = Vector2::zeros();
    for axis in 0..2 {
        let mut e = Vector2::zeros();
        e[axis] = h;
        let plus = field.sample(&(q + e)).expect("valid").log_ratio;
        let minus = field.sample(&(q - e)).expect("valid").log_ratio;
        g[axis] = (plus - minus) / (2.0 * h);
    }
    g
}

#[test]
fn zero_std_obstacle_repels_with_a_finite_gradient_matching_finite_differences() {
    // Before the floor ∇L had no obstacle part at s = 0 (β_1 ≡ Δ outside
    // the disc). Now, 0.1 outside the disc, the obstacle part of ∇L points
    // away from the obstacle and equals the finite difference to 1e-6.
    for mode in MODES {
        let field = PnfField::new(&scene(0.0, 0.0, mode)).expect("valid");
        let q = Vector2::new(-7.1, 0.5);
        let sample = field.sample(&q).expect("valid");
        assert!(sample.free);
        let analytic = sample.log_ratio_gradient;
        let numeric = finite_difference(&field, q);
        let error = (analytic - numeric).norm() / numeric.norm();
        assert!(error < 1e-6, "{mode:?}: relative error {error:e}");
        // The attraction alone is −k∇γ/γ = +x-direction here; the barrier
        // must dominate it and push towards −x (away from the obstacle).
        assert!(analytic[0] < -1.0, "{mode:?}: ∇L = {analytic}");
        assert!(analytic.iter().all(|g| g.is_finite()));
    }
}

#[test]
fn field_is_continuous_as_std_goes_to_zero() {
    // L and ∇L at s = 1e-12 and 1e-6 agree with s = 0 to O(s/w) (w = κR =
    // 0.35): 1e-9 and 1e-4 relative; the Δ-region radius tends to R = 7.
    for mode in MODES {
        let zero = PnfField::new(&scene(0.0, 0.0, mode)).expect("valid");
        for q in [
            Vector2::new(-7.2, 0.5),
            Vector2::new(-5.0, 5.6),
            Vector2::new(3.0, -7.0),
        ] {
            let reference = zero.sample(&q).expect("valid");
            for (std, tolerance) in [(1e-12, 1e-9), (1e-6, 1e-4)] {
                // All of s on the obstacle, all on the robot, or split.
                for (robot, obstacle) in [
                    (0.0, std),
                    (std, 0.0),
                    (std / 2f64.sqrt(), std / 2f64.sqrt()),
                ] {
                    let field = PnfField::new(&scene(robot, obstacle, mode)).expect("valid");
                    let sample = field.sample(&q).expect("valid");
                    let dl =
                        (sample.log_ratio - reference.log_ratio).abs() / reference.log_ratio.abs();
                    let dg = (sample.log_ratio_gradient - reference.log_ratio_gradient).norm()
                        / reference.log_ratio_gradient.norm();
                    assert!(
                        dl < tolerance && dg < tolerance,
                        "{mode:?} s = {std} at {q}: ΔL {dl:e}, Δ∇L {dg:e}"
                    );
                }
            }
        }
        let level = field_level(mode, 1e-6);
        let r = level_radius(2, 7.0, 1e-12, level)
            .expect("valid")
            .expect("valid");
        assert!((r - 7.0).abs() < 1e-5, "{mode:?}: Δ-region radius {r}");
    }
}

fn field_level(mode: Threshold, std: f64) -> f64 {
    PnfField::new(&scene(0.0, std, mode))
        .expect("valid")
        .obstacle_levels()[0]
}

#[test]
fn confidence_level_is_capped_continuously_for_thin_beliefs() {
    // Before, the level at s = 0 was p_Δ = F(R c^{1/n}; R, 0) = 1 and at
    // s = 1e-6 the quadrature failed. Now ℓ = min(p_Δ, 1 − c(1 − s/w)):
    // exactly 1 − c at s = 0, continuous at s = w (the paper's p_Δ above).
    let width = BARRIER_WIDTH_RATIO * 7.0;
    for c in [0.1, 0.5, 0.9] {
        let mode = Threshold::Confidence(c);
        assert_eq!(field_level(mode, 0.0), 1.0 - c);
        assert_eq!(field_level(mode, 1e-6), 1.0 - c * (1.0 - 1e-6 / width));
        let below = field_level(mode, width * (1.0 - 1e-9));
        let above = field_level(mode, width * (1.0 + 1e-9));
        assert!(
            (below - above).abs() < 1e-7,
            "c = {c}: level {below} below w, {above} above"
        );
        assert!(below < 1.0);
    }
}

#[test]
fn field_is_continuous_at_the_floor() {
    // At s = w the floored barrier is the unfloored term: L and ∇L just
    // below and above agree to 1e-6 relative.
    let width = BARRIER_WIDTH_RATIO * 7.0;
    let q = Vector2::new(-8.0, 1.0);
    for mode in MODES {
        let below = PnfField::new(&scene(0.0, width * (1.0 - 1e-9), mode))
            .expect("valid")
            .sample(&q)
            .expect("valid");
        let above = PnfField::new(&scene(0.0, width * (1.0 + 1e-9), mode))
            .expect("valid")
            .sample(&q)
            .expect("valid");
        let dl = (below.log_ratio - above.log_ratio).abs() / above.log_ratio.abs();
        let dg = (below.log_ratio_gradient - above.log_ratio_gradient).norm()
            / above.log_ratio_gradient.norm();
        assert!(dl < 1e-6 && dg < 1e-6, "{mode:?}: ΔL {dl:e}, Δ∇L {dg:e}");
    }
}

#[test]
fn zero_std_free_set_is_outside_the_disc_and_the_plan_keeps_out() {
    // The free set at s = 0 is exactly |q − q_i| > R (the disc of the known
    // obstacle), and the planned path past it keeps a clearance of at least
    // 0.1 (before: the plan ran into the disc and stopped there).
    for mode in MODES {
        let field = PnfField::new(&scene(0.0, 0.0, mode)).expect("valid");
        let centre = Vector2::new(0.0, 0.5);
        let at = |d: f64| centre + Vector2::new(-d, 0.0);
        assert!(!field.sample(&at(7.0)).expect("valid").free);
        assert!(field.sample(&at(7.0 + 1e-9)).expect("valid").free);
        let path = plan(
            &field,
            &Vector2::new(-30.0, 0.0),
            &PlannerOptions::default(),
        )
        .expect("valid");
        assert_eq!(path.stop, StopReason::Reached, "{mode:?}");
        let clearance = path
            .points
            .iter()
            .map(|p| (p - centre).norm() - 7.0)
            .fold(f64::INFINITY, f64::min);
        assert!(clearance > 0.1, "{mode:?}: clearance {clearance}");
    }
}

#[test]
fn huge_std_is_finite_and_the_obstacle_stops_binding() {
    // s = 1e6 ≫ R: F_n(0; R, s²) ≈ R²/(2s²) = 2.45e-11 < Δ, so the obstacle
    // never binds (β_1 ≈ Δ, the field is the obstacle-free one) and
    // everything is finite; with the robot STD also 1e6 the free world is
    // empty (Q_in(0) ≈ 1 > Δ_0): no point is free, φ = 1, nothing is NaN.
    let mode = Threshold::MaxCollisionProbability(0.1);
    let field = PnfField::new(&scene(0.0, 1e6, mode)).expect("valid");
    let q = Vector2::new(-7.1, 0.5);
    let sample = field.sample(&q).expect("valid");
    assert!(sample.free);
    assert!(sample.log_ratio.is_finite());
    assert!(sample.log_ratio_gradient.iter().all(|g| g.is_finite()));
    let p = sample.collision_probabilities[0];
    assert!((p / 2.45e-11 - 1.0).abs() < 1e-3, "p = {p:e}");
    let betas = field.betas(&q).expect("valid");
    assert!((betas[1] - 0.1).abs() < 1e-10);
    // The obstacle's part of ∇L is negligible: ∇L equals the attraction
    // −k∇γ/γ plus the workspace term's to 1e-9.
    let plain = PnfField::new(&Scene {
        obstacles: vec![],
        ..scene(0.0, 1e6, mode)
    })
    .expect("valid")
    .sample(&q)
    .expect("valid");
    let dg = (sample.log_ratio_gradient - plain.log_ratio_gradient).norm()
        / plain.log_ratio_gradient.norm();
    assert!(dg < 1e-9, "Δ∇L {dg:e}");
    let blind = PnfField::new(&scene(1e6, 1e6, mode)).expect("valid");
    let s = blind.sample(&q).expect("valid");
    assert!(!s.free && s.value == 1.0 && s.exit_probability.is_finite());
    assert!(s.gradient.iter().all(|g| g.is_finite()));
}
