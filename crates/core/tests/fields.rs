//! Guards the PNF and NF fields (docs/math.md §4 and §5): scene validation
//! messages, φ(q_d) = 0, 0 ≤ φ < 1 in the free set and φ → 1 at its
//! boundary, and the analytic ∇φ against central finite differences of an
//! independent evaluation, in 2-D and 3-D, including the world of radius
//! 45 with k = 5 where the naive formula returns round-off.
//!
//! Finite-difference reference. The test recomputes every β_i itself from
//! `collision_probability`, forms x = β/γ^k as a plain product and quotient
//! (no logarithms, none of the field code) and evaluates
//! 1 − φ = −expm1(−log1p(x)/k), which keeps full relative precision even
//! where 1 − φ ~ 1e-20. Central differences of it with step h give −∇φ with
//! truncation error ~(h|∇L|)²/6 relative (|∇L| ≲ 5 per unit at the test
//! points, so ≤ 5e-8 at h = 1e-4) and round-off ~1e-13/(h|∇L|) ≤ 1e-8
//! (the collision probability is accurate to ~1e-13 relative); 1e-6
//! relative in the gradient norm therefore has a margin of 20 or more.

use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::field::{
    FieldSample, NavigationField, NfField, ObstacleBelief, PnfField, Robot, Scene, SceneError,
};
use pnf_core::probability::collision_probability;
use pnf_core::threshold::Threshold;
use rand::{RngExt, SeedableRng, rngs::StdRng};

fn obstacle<const N: usize>(mean: [f64; N], radius: f64, std: f64) -> ObstacleBelief<N> {
    ObstacleBelief {
        mean: SVector::from(mean),
        radius,
        std,
    }
}

/// The paper's example geometry (world radius 45, obstacle radii 4, 4, 2
/// with STDs 6, 5, 4, robot radius 3 and STD 4, Δ = 0.1, k = 5); the
/// positions are ours (see tests/planner.rs).
fn paper_scene() -> Scene<2> {
    Scene {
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
    }
}

/// The same geometry lifted to 3-D with out-of-plane offsets.
fn paper_scene_3d() -> Scene<3> {
    Scene {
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
    }
}

/// A small world (radius 10) where φ is well away from 1 near the target.
fn small_scene<const N: usize>(threshold: Threshold) -> Scene<N> {
    let at = |x: f64, y: f64| {
        let mut v = SVector::<f64, N>::zeros();
        v[0] = x;
        v[1] = y;
        v
    };
    Scene {
        world_radius: 10.0,
        robot: Robot {
            radius: 0.5,
            std: 0.5,
        },
        obstacles: vec![
            ObstacleBelief {
                mean: at(2.0, 0.0),
                radius: 1.0,
                std: 0.5,
            },
            ObstacleBelief {
                mean: at(-2.0, 4.0),
                radius: 0.7,
                std: 0.3,
            },
        ],
        target: at(-3.0, 0.0),
        threshold,
        obstacle_thresholds: None,
        covariances: None,
        k: 2.0,
    }
}

/// β_0 … β_N and their gradients, recomputed here from `collision_probability`
/// (levels from the field: Δ itself in Δ mode).
fn betas<const N: usize>(
    scene: &Scene<N>,
    levels: &[f64],
    q: &SVector<f64, N>,
) -> (Vec<f64>, Vec<SVector<f64, N>>) {
    let n = N as u32;
    let world = collision_probability(
        n,
        q.norm(),
        scene.world_radius - scene.robot.radius,
        scene.robot.std.powi(2),
    )
    .expect("valid");
    let mut values = vec![scene.threshold.workspace_level() - world.complement];
    let mut gradients = vec![if q.norm() > 0.0 {
        q * (world.derivative / q.norm())
    } else {
        SVector::zeros()
    }];
    for (o, level) in scene.obstacles.iter().zip(levels) {
        let offset = q - o.mean;
        let p = collision_probability(
            n,
            offset.norm(),
            scene.robot.radius + o.radius,
            scene.robot.std.powi(2) + o.std.powi(2),
        )
        .expect("valid");
        values.push(level - p.probability);
        gradients.push(-offset * (p.derivative / offset.norm()));
    }
    (values, gradients)
}

/// 1 − φ from a plain product (module docs).
fn one_minus_phi<const N: usize>(scene: &Scene<N>, levels: &[f64], q: &SVector<f64, N>) -> f64 {
    let (values, _) = betas(scene, levels, q);
    let beta: f64 = values.iter().product();
    let gamma = (q - scene.target).norm_squared();
    let x = beta / gamma.powf(scene.k);
    -(-x.ln_1p() / scene.k).exp_m1()
}

/// −(central difference of 1 − φ) = ∇φ, step h.
fn reference_gradient<const N: usize>(
    scene: &Scene<N>,
    levels: &[f64],
    q: &SVector<f64, N>,
    h: f64,
) -> SVector<f64, N> {
    let mut g = SVector::<f64, N>::zeros();
    for axis in 0..N {
        let mut e = SVector::<f64, N>::zeros();
        e[axis] = h;
        g[axis] = -(one_minus_phi(scene, levels, &(q + e))
            - one_minus_phi(scene, levels, &(q - e)))
            / (2.0 * h);
    }
    g
}

/// Seeded free points with every β_i ≥ 5% of its level and at least
/// `min_target_distance` from the target (so the FD stencil stays free and
/// well conditioned).
fn free_points<const N: usize>(
    field: &PnfField<N>,
    count: usize,
    seed: u64,
    min_target_distance: f64,
) -> Vec<SVector<f64, N>> {
    let scene = field.scene();
    let levels = field.obstacle_levels();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut out = Vec::new();
    while out.len() < count {
        let q = SVector::<f64, N>::from_fn(|_, _| {
            rng.random_range(-scene.world_radius..scene.world_radius)
        });
        if q.norm() >= scene.world_radius || (q - scene.target).norm() < min_target_distance {
            continue;
        }
        let (values, _) = betas(scene, &levels, &q);
        let mut all_levels = vec![scene.threshold.workspace_level()];
        all_levels.extend(&levels);
        if values.iter().zip(&all_levels).all(|(b, l)| *b >= 0.05 * l) {
            out.push(q);
        }
    }
    out
}

fn assert_gradient_matches<const N: usize>(
    sample: &FieldSample<N>,
    reference: &SVector<f64, N>,
    q: &SVector<f64, N>,
) {
    let error = (sample.gradient - reference).norm();
    assert!(
        error <= 1e-6 * reference.norm(),
        "q = {:?}: analytic {:?} vs FD {:?} (relative error {:e})",
        q.as_slice(),
        sample.gradient.as_slice(),
        reference.as_slice(),
        error / reference.norm()
    );
}

/// Every invalid number is an error naming its field and value (the exact
/// messages are the user interface), and building a field reports it.
#[test]
fn invalid_scenes_are_reported_with_field_and_value() {
    let message = |scene: Scene<2>| match scene.validate() {
        Err(e) => e.to_string(),
        Ok(()) => String::from("accepted"),
    };
    let mut s = paper_scene();
    s.obstacles[2].std = -1.0;
    assert_eq!(message(s.clone()), "obstacles[2].std must be >= 0, got -1");
    assert!(matches!(
        PnfField::new(&s),
        Err(pnf_core::field::FieldError::Scene(
            SceneError::Invalid { .. }
        ))
    ));
    assert!(NfField::new(&s).is_err());
    let mut s = paper_scene();
    s.obstacles[0].radius = 0.0;
    assert_eq!(message(s), "obstacles[0].radius must be > 0, got 0");
    let mut s = paper_scene();
    s.obstacles[1].mean[0] = f64::NAN;
    assert_eq!(message(s), "obstacles[1].mean[0] must be finite, got NaN");
    let mut s = paper_scene();
    s.robot.std = f64::INFINITY;
    assert_eq!(message(s), "robot.std must be finite, got inf");
    let mut s = paper_scene();
    s.robot.radius = -2.0;
    assert_eq!(message(s), "robot.radius must be > 0, got -2");
    let mut s = paper_scene();
    s.world_radius = 3.0;
    assert_eq!(message(s), "world_radius must be > robot.radius (3), got 3");
    let mut s = paper_scene();
    s.target[1] = f64::NEG_INFINITY;
    assert_eq!(message(s), "target[1] must be finite, got -inf");
    let mut s = paper_scene();
    s.threshold = Threshold::MaxCollisionProbability(1.0);
    assert_eq!(
        message(s),
        "threshold.max_collision_probability must be in (0, 1), got 1"
    );
    let mut s = paper_scene();
    s.threshold = Threshold::Confidence(-0.5);
    assert_eq!(
        message(s),
        "threshold.confidence must be in (0, 1), got -0.5"
    );
    let mut s = paper_scene();
    s.k = 0.5;
    assert_eq!(message(s), "k must be >= 1, got 0.5");
    assert_eq!(message(paper_scene()), "accepted");
    let field = PnfField::new(&paper_scene()).expect("valid");
    assert!(
        field.sample(&Vector2::new(f64::NAN, 0.0)).is_err(),
        "a NaN query is an error, not a panic"
    );
    assert!(field.with_k(0.0).is_err());
}

/// φ(q_d) = 0 with zero gradient and L = +∞, for both fields, 2-D and 3-D.
#[test]
fn field_vanishes_at_the_target() {
    fn check<const N: usize, F: NavigationField<N>>(field: &F) {
        let s = field.sample(field.target()).expect("valid");
        assert!(s.free);
        assert_eq!(s.value, 0.0);
        assert_eq!(s.gradient, SVector::<f64, N>::zeros());
        assert_eq!(s.log_ratio, f64::INFINITY);
    }
    check(&PnfField::new(&paper_scene()).expect("valid"));
    check(
        &NfField::new(&small_scene::<2>(Threshold::MaxCollisionProbability(0.1))).expect("valid"),
    );
    check(&PnfField::new(&paper_scene_3d()).expect("valid"));
    check(
        &NfField::new(&small_scene::<3>(Threshold::MaxCollisionProbability(0.1))).expect("valid"),
    );
}

/// 0 ≤ φ < 1 at seeded random free points (200 per field): 1 − φ > 0,
/// computed from L, and φ itself is below 1 unless 1 − φ is below the
/// rounding unit of 1 (the world of radius 45); outside the free set
/// (inside an obstacle, outside the world) φ = 1, L = −∞, ∇φ = 0, free = false.
#[test]
fn field_is_in_the_unit_interval_on_the_free_set() {
    fn check<const N: usize>(scene: &Scene<N>, seed: u64) {
        let field = PnfField::new(scene).expect("valid");
        for q in free_points(&field, 200, seed, 0.0) {
            let s = field.sample(&q).expect("valid");
            assert!(
                s.free && s.log_ratio.is_finite(),
                "L must be finite in the free set, got {}",
                s.log_ratio
            );
            // 1 − φ = −expm1(−softplus(L)/k) > 0 even where φ itself rounds to 1.
            let one_minus = -(-(s.log_ratio.exp().ln_1p()) / scene.k).exp_m1();
            assert!(one_minus > 0.0, "1 - φ must be positive in the free set");
            assert!(
                s.value >= 0.0 && (s.value < 1.0 || one_minus < 1.2e-16),
                "φ = {}, 1 - φ = {one_minus}",
                s.value
            );
        }
        let inside = field.sample(&scene.obstacles[0].mean).expect("valid");
        assert!(!inside.free && inside.value == 1.0 && inside.log_ratio == f64::NEG_INFINITY);
        assert_eq!(inside.gradient, SVector::<f64, N>::zeros());
        assert!(
            inside.max_collision_probability > 0.1,
            "the obstacle centre is in its Δ-region"
        );
        let mut far = SVector::<f64, N>::zeros();
        far[0] = scene.world_radius;
        let outside = field.sample(&far).expect("valid");
        assert!(!outside.free && outside.value == 1.0 && outside.exit_probability > 0.1);
    }
    check(&paper_scene(), 1);
    check(&paper_scene_3d(), 2);
    check(
        &small_scene::<2>(Threshold::MaxCollisionProbability(0.1)),
        3,
    );
    check(&small_scene::<3>(Threshold::Confidence(0.9)), 4);
}

/// φ → 1 approaching the free-set boundary: along the ray from the target
/// to obstacle 0 the boundary t* is found by bisection on the free flag
/// (to 1e-12); at distance δ before it, 1 − φ must shrink with δ and be
/// linear in δ to leading order (β_1 vanishes linearly), so
/// (1 − φ(1e-5))/(1 − φ(1e-6)) = 10 within 1%, and 1 − φ(1e-6) < 1e-5.
#[test]
fn field_tends_to_one_at_the_boundary() {
    fn check<const N: usize>(scene: &Scene<N>) {
        let field = PnfField::new(scene).expect("valid");
        let from = scene.target;
        let direction = (scene.obstacles[0].mean - from).normalize();
        let free = |t: f64| field.sample(&(from + direction * t)).expect("valid").free;
        let (mut lo, mut hi) = (0.0, (scene.obstacles[0].mean - from).norm());
        assert!(free(lo) && !free(hi));
        while hi - lo > 1e-12 {
            let mid = 0.5 * (lo + hi);
            if free(mid) { lo = mid } else { hi = mid }
        }
        let gap = |delta: f64| {
            let s = field
                .sample(&(from + direction * (lo - delta)))
                .expect("valid");
            assert!(s.free);
            1.0 - s.value
        };
        let values: Vec<f64> = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6]
            .iter()
            .map(|d| gap(*d))
            .collect();
        for pair in values.windows(2) {
            assert!(
                pair[1] < pair[0],
                "1 - φ must decrease towards the boundary: {values:?}"
            );
        }
        assert!(
            values[5] < 1e-5,
            "1 - φ at 1e-6 from the boundary: {}",
            values[5]
        );
        let ratio = values[4] / values[5];
        assert!(
            (ratio - 10.0).abs() < 0.1,
            "1 - φ must be linear in δ: ratio {ratio}"
        );
    }
    check(&small_scene::<2>(Threshold::MaxCollisionProbability(0.1)));
    check(&small_scene::<3>(Threshold::Confidence(0.9)));
}

/// ∇φ against finite differences (module docs, 1e-6 relative) at 40
/// seeded free points per scene: the small worlds (both threshold modes)
/// and, in 2-D and 3-D, the paper's world of radius 45 with k = 5.
#[test]
fn pnf_gradient_matches_finite_differences() {
    fn check<const N: usize>(scene: &Scene<N>, seed: u64) {
        let field = PnfField::new(scene).expect("valid");
        let levels = field.obstacle_levels();
        for q in free_points(&field, 40, seed, 1.0) {
            let s = field.sample(&q).expect("valid");
            assert_gradient_matches(&s, &reference_gradient(scene, &levels, &q, 1e-4), &q);
        }
    }
    check(&paper_scene(), 10);
    check(&paper_scene_3d(), 11);
    check(
        &small_scene::<2>(Threshold::MaxCollisionProbability(0.1)),
        12,
    );
    check(
        &small_scene::<3>(Threshold::MaxCollisionProbability(0.1)),
        13,
    );
    check(&small_scene::<2>(Threshold::Confidence(0.9)), 14);
    check(&small_scene::<3>(Threshold::Confidence(0.67)), 15);
}

/// Close to the target φ is far from 1 and can be differenced directly:
/// at γ down to 1e-6 the gradient (evaluated through ln(φ/γ), whose limit is
/// β^{-1/k}∇γ) must match central differences of φ itself to 1e-6 (φ is
/// nearly quadratic in q − q_d there, so with h = 1e-3·|q − q_d| the
/// truncation error is ~1e-6·h² per unit curvature scale and the round-off
/// ~1e-16·|q − q_d|/h = 1e-13), and at |q − q_d| = 1e-150 the gradient
/// must equal the limit β^{-1/k}∇γ to 1e-12.
#[test]
fn pnf_gradient_is_exact_near_the_target() {
    let scene = small_scene::<2>(Threshold::MaxCollisionProbability(0.1));
    let field = PnfField::new(&scene).expect("valid");
    let levels = field.obstacle_levels();
    for distance in [1e-1, 1e-2, 1e-3] {
        let q = scene.target + Vector2::new(0.6, 0.8) * distance;
        let h = 1e-3 * distance;
        let s = field.sample(&q).expect("valid");
        assert!(
            s.value > 1e-12 && s.value < 0.9,
            "φ = {} should be resolvable here",
            s.value
        );
        let mut fd = Vector2::zeros();
        for axis in 0..2 {
            let mut e = Vector2::zeros();
            e[axis] = h;
            fd[axis] = (field.sample(&(q + e)).expect("valid").value
                - field.sample(&(q - e)).expect("valid").value)
                / (2.0 * h);
        }
        assert_gradient_matches(&s, &fd, &q);
    }
    // An offset of 1e-150 is lost when added to |q_d| = 3, so shift the
    // target and obstacles by +3 in x (the target lands on the origin) and
    // query at the offset itself.
    let offset = Vector2::new(0.6, 0.8) * 1e-150;
    let mut centred = scene.clone();
    centred.target = Vector2::zeros();
    for o in &mut centred.obstacles {
        o.mean.x += 3.0;
    }
    let centred_field = PnfField::new(&centred).expect("valid");
    let s = centred_field.sample(&offset).expect("valid");
    assert!(s.free);
    let (values, _) = betas(&centred, &levels, &offset);
    let beta: f64 = values.iter().product();
    let expected = offset * (2.0 * beta.powf(-1.0 / centred.k));
    assert!(
        (s.gradient - expected).norm() <= 1e-12 * expected.norm(),
        "{:?} vs {:?}",
        s.gradient,
        expected
    );
}

/// In the paper's world (radius 45, k = 5) β/γ^k is 1e-16 or far less: the
/// true 1 − φ is below half an ulp of 1, the naive formula
/// φ = γ/(γ^k + β)^{1/k} is 1 up to the rounding of `powf` (8 ulps), its
/// finite differences are noise, and its analytic gradient
/// [∇γ(γ^k+β) − (γ/k)(kγ^{k−1}∇γ + ∇β)] / (γ^k+β)^{1+1/k} is wrong by more
/// than 50% (the attraction term is lost in the cancellation), while the
/// stable gradient matches the finite-difference reference to 1e-6.
#[test]
fn naive_evaluation_fails_where_the_stable_one_matches() {
    let scene = paper_scene();
    let field = PnfField::new(&scene).expect("valid");
    let levels = field.obstacle_levels();
    let k = scene.k;
    for q in free_points(&field, 20, 21, 10.0) {
        let (values, gradients) = betas(&scene, &levels, &q);
        let beta: f64 = values.iter().product();
        let grad_beta: Vector2<f64> = gradients
            .iter()
            .zip(&values)
            .map(|(g, b)| g * (beta / b))
            .sum();
        let gamma = (q - scene.target).norm_squared();
        let grad_gamma = (q - scene.target) * 2.0;
        let naive_phi = |p: &Vector2<f64>| {
            let (v, _) = betas(&scene, &levels, p);
            let b: f64 = v.iter().product();
            let g = (p - scene.target).norm_squared();
            g / (g.powf(k) + b).powf(1.0 / k)
        };
        let value = naive_phi(&q);
        assert!(
            (value - 1.0).abs() <= 8.0 * f64::EPSILON,
            "naive φ = {value} (β/γ^k = {:e})",
            beta / gamma.powf(k)
        );
        let true_gap = one_minus_phi(&scene, &levels, &q);
        assert!(
            true_gap < 0.5 * f64::EPSILON,
            "1 - φ = {true_gap:e} is below the spacing of doubles at 1"
        );
        let h = 1e-4;
        let mut naive_fd = Vector2::zeros();
        for axis in 0..2 {
            let mut e = Vector2::zeros();
            e[axis] = h;
            naive_fd[axis] = (naive_phi(&(q + e)) - naive_phi(&(q - e))) / (2.0 * h);
        }
        let total = gamma.powf(k) + beta;
        let naive_gradient = (grad_gamma * total
            - (grad_gamma * (k * gamma.powf(k - 1.0)) + grad_beta) * (gamma / k))
            / total.powf(1.0 + 1.0 / k);
        let reference = reference_gradient(&scene, &levels, &q, 1e-4);
        assert!(
            (naive_fd - reference).norm() > 0.5 * reference.norm(),
            "finite differences of the naive φ {:?} unexpectedly close to {:?}",
            naive_fd.as_slice(),
            reference.as_slice()
        );
        assert!(
            (naive_gradient - reference).norm() > 0.5 * reference.norm(),
            "naive gradient {:?} unexpectedly close to {:?}",
            naive_gradient.as_slice(),
            reference.as_slice()
        );
        assert_gradient_matches(&field.sample(&q).expect("valid"), &reference, &q);
    }
}

/// The descent direction is the unit vector along −∇φ (to 1e-12) wherever
/// ∇φ is nonzero, and it exists where ∇φ is ~1e-24 in the world of radius 45.
#[test]
fn descent_direction_is_the_normalised_negative_gradient() {
    let field = PnfField::new(&paper_scene()).expect("valid");
    for q in free_points(&field, 30, 31, 1.0) {
        let s = field.sample(&q).expect("valid");
        let d = s.descent_direction();
        assert!((d.norm() - 1.0).abs() <= 1e-15);
        let expected = -s.gradient / s.gradient.norm();
        assert!(
            (d - expected).norm() <= 1e-12,
            "direction {d:?} vs {expected:?}"
        );
    }
}

/// The NF baseline: free exactly outside the inflated balls R_i + z s_i
/// (z = Φ^{-1}(0.95) = 1.6448536269514727 for Δ = 0.1, s_i the combined
/// STD) and inside ρ_0 − r_r − z σ_r; its gradient matches central
/// differences of an independent evaluation of 1 − φ (module docs, h = 1e-4,
/// 1e-6 relative) in 2-D and 3-D; it reports the same collision
/// probabilities as the PNF.
#[test]
fn nf_baseline_inflates_by_z_combined_stds_and_has_the_right_gradient() {
    fn check<const N: usize>(scene: &Scene<N>, seed: u64) {
        let z = 1.644_853_626_951_472_7;
        let nf = NfField::new(scene).expect("valid");
        let pnf = PnfField::new(scene).expect("valid");
        assert!((nf.inflation() - z).abs() <= 4.5e-16);
        for (o, inflated) in scene.obstacles.iter().zip(nf.inflated_radii()) {
            let s = (scene.robot.std.powi(2) + o.std.powi(2)).sqrt();
            let expected = scene.robot.radius + o.radius + z * s;
            assert!((inflated - expected).abs() <= 1e-14 * expected);
            // Probe just inside and just outside the inflated sphere, in a
            // direction where no other inflated ball or the world boundary interferes.
            let world = scene.world_radius - scene.robot.radius - z * scene.robot.std;
            let mut probed = false;
            for axis in 0..N {
                for sign in [-1.0, 1.0] {
                    let mut e = SVector::<f64, N>::zeros();
                    e[axis] = sign;
                    let outside = o.mean + e * (expected * (1.0 + 1e-9));
                    let clear = outside.norm() < world - 0.1
                        && scene
                            .obstacles
                            .iter()
                            .zip(nf.inflated_radii())
                            .all(|(other, r)| {
                                std::ptr::eq(other, o) || (outside - other.mean).norm() > r + 0.1
                            });
                    if clear {
                        probed = true;
                        assert!(
                            !nf.sample(&(o.mean + e * (expected * (1.0 - 1e-9))))
                                .expect("valid")
                                .free
                        );
                        assert!(nf.sample(&outside).expect("valid").free);
                    }
                }
            }
            assert!(probed, "some axis direction must be clear");
        }
        let world = scene.world_radius - scene.robot.radius - z * scene.robot.std;
        assert!((nf.inflated_world_radius() - world).abs() <= 1e-14 * world);
        let reference = |q: &SVector<f64, N>| -> f64 {
            let mut beta = (world - q.norm()) * (world + q.norm());
            for (o, r) in scene.obstacles.iter().zip(nf.inflated_radii()) {
                let d = (q - o.mean).norm();
                beta *= (d - r) * (d + r);
            }
            let x = beta / (q - scene.target).norm_squared().powf(scene.k);
            -(-x.ln_1p() / scene.k).exp_m1()
        };
        let mut rng = StdRng::seed_from_u64(seed);
        let mut tested = 0;
        while tested < 40 {
            let q = SVector::<f64, N>::from_fn(|_, _| rng.random_range(-world..world));
            let s = nf.sample(&q).expect("valid");
            let margin = scene
                .obstacles
                .iter()
                .zip(nf.inflated_radii())
                .all(|(o, r)| (q - o.mean).norm() > r + 0.5);
            if !s.free || !margin || q.norm() > world - 0.5 || (q - scene.target).norm() < 1.0 {
                continue;
            }
            tested += 1;
            let h = 1e-4;
            let mut fd = SVector::<f64, N>::zeros();
            for axis in 0..N {
                let mut e = SVector::<f64, N>::zeros();
                e[axis] = h;
                fd[axis] = -(reference(&(q + e)) - reference(&(q - e))) / (2.0 * h);
            }
            assert_gradient_matches(&s, &fd, &q);
            let p = pnf.sample(&q).expect("valid");
            assert_eq!(s.collision_probabilities, p.collision_probabilities);
            assert_eq!(s.exit_probability, p.exit_probability);
        }
    }
    check(
        &small_scene::<2>(Threshold::MaxCollisionProbability(0.1)),
        41,
    );
    check(
        &small_scene::<3>(Threshold::MaxCollisionProbability(0.1)),
        42,
    );
    let mut big = paper_scene();
    big.obstacles.truncate(2);
    check(&big, 43);
}

/// In confidence mode the PNF boundary around an isolated obstacle is the
/// sphere of radius R_Δ (the free flag flips between R_Δ(1 ∓ 1e-9)), and
/// the reported level is p_Δ = F_n(R_Δ; R, s²).
#[test]
fn confidence_mode_boundary_is_the_safety_radius() {
    let scene = small_scene::<3>(Threshold::Confidence(0.9));
    let field = PnfField::new(&scene).expect("valid");
    let o = scene.obstacles[1];
    let radius = scene.robot.radius + o.radius;
    let variance = scene.robot.std.powi(2) + o.std.powi(2);
    let r_delta = pnf_core::threshold::safety_radius(3, radius, variance, 0.9).expect("valid");
    let level = collision_probability(3, r_delta, radius, variance)
        .expect("valid")
        .probability;
    assert_eq!(field.obstacle_levels()[1], level);
    let e = Vector3::new(0.0, 1.0, 0.0);
    assert!(
        !field
            .sample(&(o.mean + e * (r_delta * (1.0 - 1e-9))))
            .expect("valid")
            .free
    );
    assert!(
        field
            .sample(&(o.mean + e * (r_delta * (1.0 + 1e-9))))
            .expect("valid")
            .free
    );
}

/// Guards the three NF inflation rules (`NfInflation`): combined STD
/// `R_i + z·sqrt(σ_r² + σ_i²)` with the world shrunk by `z σ_r`; obstacle
/// STD only `R_i + z σ_i` with no world inflation; one uniform margin
/// `z·sqrt(σ_r² + mean σ_i²)` for every obstacle. Exact to 1e-12 against
/// the formulas with z = Φ⁻¹(1 − Δ/2) at Δ = 0.1 (z = 1.6448536269514722).
#[test]
fn nf_inflation_rules() {
    use pnf_core::field::NfInflation;
    let scene = paper_scene();
    let z = 1.644_853_626_951_472_2;
    let sr2 = scene.robot.std * scene.robot.std;
    let combined = NfField::with_inflation(&scene, NfInflation::Combined).expect("valid");
    let obstacle = NfField::with_inflation(&scene, NfInflation::Obstacle).expect("valid");
    let uniform = NfField::with_inflation(&scene, NfInflation::Uniform).expect("valid");
    assert_eq!(combined, NfField::new(&scene).expect("valid"));
    let mean_var =
        scene.obstacles.iter().map(|o| o.std * o.std).sum::<f64>() / scene.obstacles.len() as f64;
    for (i, o) in scene.obstacles.iter().enumerate() {
        let r = scene.robot.radius + o.radius;
        let expect = [
            (
                combined.inflated_radii()[i],
                r + z * (sr2 + o.std * o.std).sqrt(),
            ),
            (obstacle.inflated_radii()[i], r + z * o.std),
            (uniform.inflated_radii()[i], r + z * (sr2 + mean_var).sqrt()),
        ];
        for (got, want) in expect {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
    }
    let inner = scene.world_radius - scene.robot.radius;
    assert!((obstacle.inflated_world_radius() - inner).abs() < 1e-12);
    assert!((combined.inflated_world_radius() - (inner - z * scene.robot.std)).abs() < 1e-12);
    assert_eq!(
        uniform.inflated_world_radius(),
        combined.inflated_world_radius()
    );
}

// Guards per-obstacle thresholds (a risk allocation): giving every
// obstacle the scene's own threshold changes nothing (bit-identical
// samples, PNF and NF); changing one obstacle's Δ changes that obstacle's
// level (PNF) or inflation (NF) only; a list of the wrong length or a
// value outside (0, 1) is refused naming the entry.
#[test]
fn per_obstacle_thresholds() {
    let plain = paper_scene();
    let same = Scene {
        obstacle_thresholds: Some(vec![plain.threshold; 3]),
        ..plain.clone()
    };
    let q = Vector2::new(-20.0, -5.0);
    let a = PnfField::new(&plain).expect("valid");
    let b = PnfField::new(&same).expect("valid");
    assert_eq!(a.sample(&q).expect("sample"), b.sample(&q).expect("sample"));
    let a = NfField::new(&plain).expect("valid");
    let b = NfField::new(&same).expect("valid");
    assert_eq!(a.sample(&q).expect("sample"), b.sample(&q).expect("sample"));

    let mut levels = vec![plain.threshold; 3];
    levels[1] = Threshold::MaxCollisionProbability(0.01);
    let spread = Scene {
        obstacle_thresholds: Some(levels),
        ..plain.clone()
    };
    let pnf = PnfField::new(&spread).expect("valid").obstacle_levels();
    assert_eq!(pnf, vec![0.1, 0.01, 0.1]);
    let base = NfField::new(&plain).expect("valid").inflated_radii();
    let nf = NfField::new(&spread).expect("valid").inflated_radii();
    assert_eq!((nf[0], nf[2]), (base[0], base[2]));
    // z(0.01) = Φ⁻¹(0.995) = 2.5758 against z(0.1) = 1.6449, times the
    // combined STD sqrt(4² + 5²) of obstacle 1 (to 1e-3, the quoted digits).
    let grown = (2.5758 - 1.6449) * (16.0f64 + 25.0).sqrt();
    assert!(
        (nf[1] - base[1] - grown).abs() < 1e-3,
        "{} vs {}",
        nf[1] - base[1],
        grown
    );

    let short = Scene {
        obstacle_thresholds: Some(vec![plain.threshold; 2]),
        ..plain.clone()
    };
    let message = short.validate().expect_err("wrong length").to_string();
    assert!(message.contains("obstacle_thresholds"), "{message}");
    let out_of_range = Scene {
        obstacle_thresholds: Some(vec![
            plain.threshold,
            Threshold::MaxCollisionProbability(1.5),
            plain.threshold,
        ]),
        ..plain
    };
    let message = out_of_range
        .validate()
        .expect_err("out of range")
        .to_string();
    assert!(
        message.contains("obstacle_thresholds[1].max_collision_probability"),
        "{message}"
    );
}
