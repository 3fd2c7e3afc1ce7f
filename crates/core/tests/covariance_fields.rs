//! Guards the fields on beliefs with a full covariance
//! (docs/covariance.md, "Beliefs with covariance"): the PNF's `∇L` against
//! central finite differences of its own `L` (2-D and 3-D, thin directions
//! floored included), a covariance `s² I` giving the field of `std = s` to
//! rounding, exact reported probabilities (above `1e-30·Δ`, below which
//! the rigorous upper bound is reported), the NF's `√λ_max` inflation,
//! scene validation messages, and the refusal of confidence levels.
//!
//! Finite differences: `L` is a sum of logarithms of terms accurate to
//! ~1e-13 relative (the covariance quadrature's tolerance is 1e-14), so
//! with `h = 1e-4` the round-off in `(L(q + h e) − L(q − h e))/(2h)` is
//! ~1e-13·|L|/h ≈ 1e-8 for `|L| ≲ 100`, and the truncation `h²|L'''|/6`
//! is below 1e-7 at the test points (no point within 0.5 of a boundary);
//! 1e-5 relative in the gradient norm leaves a margin of 100.

use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
use pnf_core::field::{
    FieldError, NavigationField, NfField, ObstacleBelief, PnfField, Robot, Scene, SceneCovariances,
    SceneError, envelope_std,
};
use pnf_core::probability::{collision_probability_cov2, collision_probability_cov3};
use pnf_core::threshold::Threshold;

fn scene_2d(covariances: Option<SceneCovariances<2>>, stds: [f64; 3]) -> Scene<2> {
    Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 1.0,
            std: stds[0],
        },
        obstacles: vec![
            ObstacleBelief {
                mean: Vector2::new(3.0, 0.5),
                radius: 1.5,
                std: stds[1],
            },
            ObstacleBelief {
                mean: Vector2::new(-2.0, 6.0),
                radius: 1.0,
                std: stds[2],
            },
        ],
        target: Vector2::new(9.0, 1.0),
        threshold: Threshold::MaxCollisionProbability(0.05),
        obstacle_thresholds: None,
        covariances,
        k: 3.0,
    }
}

/// An anisotropic scene: robot `diag(0.09, 0.25)`, obstacle 0 tilted
/// `[[1.0, 0.6], [0.6, 0.5]]`, obstacle 1 isotropic (std 0.4); the STDs are
/// the envelopes `√λ_max`.
fn anisotropic_2d() -> Scene<2> {
    let robot = Matrix2::new(0.09, 0.0, 0.0, 0.25);
    let obstacle = Matrix2::new(1.0, 0.6, 0.6, 0.5);
    scene_2d(
        Some(SceneCovariances {
            robot: Some(robot),
            obstacles: vec![Some(obstacle), None],
        }),
        [envelope_std(&robot), envelope_std(&obstacle), 0.4],
    )
}

fn assert_gradient_matches<const N: usize>(field: &PnfField<N>, q: SVector<f64, N>) {
    let sample = field.sample(&q).expect("sample");
    assert!(sample.free, "test point {q:?} must be free");
    let h = 1e-4;
    let mut numeric = SVector::<f64, N>::zeros();
    for j in 0..N {
        let mut step = SVector::<f64, N>::zeros();
        step[j] = h;
        let plus = field.sample(&(q + step)).expect("sample").log_ratio;
        let minus = field.sample(&(q - step)).expect("sample").log_ratio;
        numeric[j] = (plus - minus) / (2.0 * h);
    }
    let error = (sample.log_ratio_gradient - numeric).norm() / numeric.norm();
    assert!(
        error < 1e-5,
        "∇L at {q:?}: analytic {:?}, finite differences {numeric:?}, relative error {error:e}",
        sample.log_ratio_gradient
    );
}

// Guards the anisotropic obstacle and workspace terms' gradient vectors
// (∇β_i = −∂p/∂g, ∇β_0 = ∂P_in/∂g) against finite differences of L at
// points around the tilted belief, near the world boundary and far away.
#[test]
fn anisotropic_gradient_matches_finite_differences_2d() {
    let field = PnfField::new(&anisotropic_2d()).expect("valid");
    for q in [
        Vector2::new(9.0, -3.0),
        Vector2::new(-6.0, -4.0),
        Vector2::new(0.0, -5.0),
        Vector2::new(4.0, 9.0),
        Vector2::new(-14.0, 8.0),
        Vector2::new(17.5, 0.0),
        Vector2::new(0.0, 17.0),
    ] {
        assert_gradient_matches(&field, q);
    }
}

// Guards the floored thin direction: an eigenvalue below (κR)² is raised
// to it, and the floored term's gradient is still that of its value.
#[test]
fn floored_thin_direction_gradient_matches_finite_differences() {
    // λ = 1e-4 along (1, 1)/√2, below (0.05 · 2.5)² = 0.015625.
    let thin = Matrix2::new(0.50005, 0.49995, 0.49995, 0.50005);
    let mut scene = scene_2d(
        Some(SceneCovariances {
            robot: None,
            obstacles: vec![Some(thin), None],
        }),
        [0.0, envelope_std(&thin), 0.4],
    );
    scene.robot.std = 0.0;
    let field = PnfField::new(&scene).expect("valid");
    for q in [Vector2::new(7.0, 4.0), Vector2::new(1.0, -4.0)] {
        assert_gradient_matches(&field, q);
    }
    // The reported probability is the exact one (unfloored covariance).
    let q = Vector2::new(7.0, 4.0);
    let exact =
        collision_probability_cov2(&(q - Vector2::new(3.0, 0.5)), &thin, 2.5).expect("valid");
    let sample = field.sample(&q).expect("valid");
    assert_eq!(sample.collision_probabilities[0], exact.probability);
}

// Guards the 3-D term (collision_probability_cov3) the same way, with one
// anisotropic obstacle (the 3-D routine is slow, ~10 ms a call).
#[test]
fn anisotropic_gradient_matches_finite_differences_3d() {
    let obstacle = Matrix3::new(1.0, 0.3, 0.0, 0.3, 0.5, 0.1, 0.0, 0.1, 0.3);
    let scene = Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 1.0,
            std: 0.3,
        },
        obstacles: vec![ObstacleBelief {
            mean: Vector3::new(3.0, 0.5, 0.0),
            radius: 1.5,
            std: envelope_std(&obstacle),
        }],
        target: Vector3::new(9.0, 1.0, 0.5),
        threshold: Threshold::MaxCollisionProbability(0.05),
        obstacle_thresholds: None,
        covariances: Some(SceneCovariances {
            robot: None,
            obstacles: vec![Some(obstacle)],
        }),
        k: 3.0,
    };
    let field = PnfField::new(&scene).expect("valid");
    assert_gradient_matches(&field, Vector3::new(8.0, 3.0, 1.0));
    let q = Vector3::new(-1.0, -3.0, 1.0);
    assert_gradient_matches(&field, q);
    let sigma = obstacle + Matrix3::identity() * 0.09;
    let exact =
        collision_probability_cov3(&(q - Vector3::new(3.0, 0.5, 0.0)), &sigma, 2.5).expect("valid");
    assert_eq!(
        field.sample(&q).expect("valid").collision_probabilities[0],
        exact.probability
    );
}

// Guards the isotropic special case: covariances s²I for every body give
// the field of std = s to rounding (value, ∇L, probabilities), and a scene
// without covariances is untouched (covariances: None).
#[test]
fn covariance_s_squared_identity_equals_std_s() {
    let stds = [0.5, 1.2, 0.4];
    let plain = scene_2d(None, stds);
    let matrix = |s: f64| Some(SMatrix::<f64, 2, 2>::identity() * (s * s));
    let full = scene_2d(
        Some(SceneCovariances {
            robot: matrix(stds[0]),
            obstacles: vec![matrix(stds[1]), matrix(stds[2])],
        }),
        stds,
    );
    assert!(plain.is_isotropic() && !full.is_isotropic());
    let (plain, full) = (
        PnfField::new(&plain).expect("valid"),
        PnfField::new(&full).expect("valid"),
    );
    for q in [
        Vector2::new(9.0, -3.0),
        Vector2::new(-6.0, -4.0),
        Vector2::new(17.0, 1.0),
    ] {
        let (a, b) = (
            plain.sample(&q).expect("valid"),
            full.sample(&q).expect("valid"),
        );
        assert!((a.log_ratio - b.log_ratio).abs() <= 1e-12 * a.log_ratio.abs().max(1.0));
        let relative =
            (a.log_ratio_gradient - b.log_ratio_gradient).norm() / a.log_ratio_gradient.norm();
        assert!(relative < 1e-12, "∇L differs by {relative:e} at {q:?}");
        // Above 1e-30·Δ the exact value; below it the rigorous upper bound
        // the covariance terms report there (docs/covariance.md).
        let negligible = 1e-30 * 0.05;
        let pairs = a
            .collision_probabilities
            .iter()
            .zip(&b.collision_probabilities)
            .chain(std::iter::once((&a.exit_probability, &b.exit_probability)));
        for (p, r) in pairs {
            if *r > negligible {
                assert!((p - r).abs() <= 1e-13 * p, "{p} vs {r}");
            } else {
                assert!(p <= r, "{p} vs the bound {r}");
            }
        }
    }
}

// Guards the NF baseline: inflation z·√(λ_max(Σ_r) + λ_max(Σ_i)) from the
// envelope STDs (conservative), exact anisotropic reported probabilities.
#[test]
fn nf_inflates_by_the_envelope_and_reports_exact_probabilities() {
    let scene = anisotropic_2d();
    let field = NfField::new(&scene).expect("valid");
    let z = field.inflation();
    let expected = 2.5 + z * (scene.robot.std.powi(2) + scene.obstacles[0].std.powi(2)).sqrt();
    assert!((field.inflated_radii()[0] - expected).abs() < 1e-12);
    let q = Vector2::new(9.0, -3.0);
    let sigma = scene.offset_covariance(0).expect("valid");
    let exact =
        collision_probability_cov2(&(q - scene.obstacles[0].mean), &sigma, 2.5).expect("valid");
    assert_eq!(
        field.sample(&q).expect("valid").collision_probabilities[0],
        exact.probability
    );
}

// Guards scene validation of covariances: each message names the field.
#[test]
fn covariance_validation_names_the_field() {
    let message = |robot: Option<Matrix2<f64>>, obstacle: Option<Matrix2<f64>>, std: f64| {
        let mut scene = scene_2d(
            Some(SceneCovariances {
                robot,
                obstacles: vec![obstacle, None],
            }),
            [std, std, 0.4],
        );
        scene.robot.std = std;
        scene.validate().expect_err("invalid").to_string()
    };
    assert_eq!(
        message(None, Some(Matrix2::new(1.0, 0.5, 0.4, 1.0)), 2.0),
        "covariances.obstacles[0]: must be symmetric: [0][1] = 0.5 but [1][0] = 0.4"
    );
    let m = message(Some(Matrix2::new(1.0, 2.0, 2.0, 1.0)), None, 2.0);
    assert!(
        m.starts_with("covariances.robot: must be positive semi-definite: eigenvalue -1"),
        "{m}"
    );
    assert_eq!(
        message(Some(Matrix2::new(4.0, 0.0, 0.0, 1.0)), None, 1.0),
        "robot.std must be >= sqrt(largest eigenvalue of covariances.robot) = 2, got 1"
    );
    assert_eq!(
        message(None, Some(Matrix2::new(f64::NAN, 0.0, 0.0, 1.0)), 2.0),
        "covariances.obstacles[0]: entry [0][0] must be finite, got NaN"
    );
    let mut short = anisotropic_2d();
    short.covariances.as_mut().expect("valid").obstacles.pop();
    assert!(matches!(short.validate(), Err(SceneError::Invalid { .. })));
}

// Guards the refusal that remains: confidence levels (the paper's R_Δ) are
// an isotropic construction. (Admissibility and the certificate work on
// the star-shaped regions: tests/anisotropic_regions.rs.)
#[test]
fn confidence_levels_refuse_covariances() {
    let scene = anisotropic_2d();
    let confidence = Scene {
        threshold: Threshold::Confidence(0.9),
        ..scene
    };
    assert!(matches!(
        PnfField::new(&confidence),
        Err(FieldError::Anisotropic(_))
    ));
}
