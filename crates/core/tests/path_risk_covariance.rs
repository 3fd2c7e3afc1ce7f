//! Guards the tube measure under a full covariance
//! (`pnf_core::risk::tube_probability_cov`, `path_risk_cov`) against
//! independent references:
//! * `s² I` is the isotropic measure bit for bit;
//! * a one-point path is a ball: `collision_probability_cov2/3`;
//! * a long straight segment, far from its ends, is a strip (2-D: the
//!   normal CDF of the across-path component, variance `nᵀΣn`) or an
//!   infinite cylinder (3-D: the 2-D full-covariance probability of the
//!   cross-section);
//! * a bent path against Monte Carlo (binomial tolerance);
//! * invalid covariances are errors naming the entry.
//!
//! Tolerances: the quadrature runs at relative tolerance 1e-8 of
//! `min(P, 1 − P)`; the references are exact to ~1e-13, so agreement is
//! asserted to 1e-7 relative and the error estimate must cover the actual
//! error.

use nalgebra::{Matrix2, Matrix3, Rotation2, Rotation3, Vector2, Vector3};
use pnf_core::probability::{collision_probability_cov2, collision_probability_cov3};
use pnf_core::risk::{
    RiskError, RiskObstacleCov, TubeOptions, path_risk_cov, tube_probability_cov,
    tube_probability_with,
};

fn options() -> TubeOptions {
    TubeOptions {
        relative_tolerance: 1e-8,
        ..TubeOptions::default()
    }
}

fn tilted(along: f64, across: f64, angle: f64) -> Matrix2<f64> {
    let r = Rotation2::new(angle).into_inner();
    let c = r * Matrix2::new(along * along, 0.0, 0.0, across * across) * r.transpose();
    0.5 * (c + c.transpose())
}

/// Φ(x) to full precision from erfc.
fn normal_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

fn assert_close(label: &str, got: f64, want: f64, estimate: f64) {
    let error = (got - want).abs();
    assert!(
        error <= 1e-7 * want.abs().max(1e-300),
        "{label}: {got} vs {want} (error {error:e})"
    );
    assert!(
        error <= estimate.max(1e-15 * want.abs()) * 2.0,
        "{label}: error {error:e} above twice the estimate {estimate:e}"
    );
}

/// A three-point path and a mean beside it (radius 0.7 and variance 0.3 in
/// the tests that use it).
fn three_point_scene() -> ([Vector2<f64>; 3], Vector2<f64>) {
    (
        [
            Vector2::new(-3.0, 1.0),
            Vector2::new(0.5, 2.0),
            Vector2::new(3.0, 0.0),
        ],
        Vector2::new(0.2, -0.4),
    )
}

/// Marsaglia's xorshift64 from `seed`: 53 random bits per call.
fn xorshift(mut state: u64) -> impl FnMut() -> u64 {
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state >> 11
    }
}

// Guards the isotropic route: Σ = s²I exactly gives the isotropic measure.
#[test]
fn isotropic_covariance_is_the_isotropic_measure() {
    let (path, mean) = three_point_scene();
    let iso = tube_probability_with(&path, 0.7, &mean, 0.3, &options()).expect("iso");
    let full = tube_probability_cov(&path, 0.7, &mean, &(Matrix2::identity() * 0.3), &options())
        .expect("full");
    assert_eq!(iso, full);
}

// Guards one-point paths: the ball's full-covariance probability (p and
// 1 − p) for tilted covariances, inside and outside, 2-D and 3-D.
#[test]
fn one_point_path_is_the_ball_probability() {
    for (offset, angle) in [(0.0, 0.3), (1.2, 1.0), (3.5, 2.0)] {
        let q = Vector2::new(offset, 0.4);
        let sigma = tilted(1.1, 0.35, angle);
        let p = tube_probability_cov(&[q], 1.0, &Vector2::zeros(), &sigma, &options()).expect("p");
        // The tube about q with mean 0 is the ball about 0 with mean −q... by symmetry q.
        let reference = collision_probability_cov2(&q, &sigma, 1.0).expect("ref");
        let (want, want_q) = (reference.probability, reference.complement);
        assert_close("p", p.probability, want, p.error_estimate);
        assert_close("1 - p", p.complement, want_q, p.error_estimate);
    }
    let rotation = Rotation3::from_euler_angles(0.3, 0.7, 1.1).into_inner();
    let sigma =
        rotation * Matrix3::from_diagonal(&Vector3::new(0.2, 0.5, 1.3)) * rotation.transpose();
    let sigma = 0.5 * (sigma + sigma.transpose());
    let q = Vector3::new(1.5, 0.2, -0.3);
    let p = tube_probability_cov(&[q], 1.0, &Vector3::zeros(), &sigma, &options()).expect("p");
    let reference = collision_probability_cov3(&q, &sigma, 1.0).expect("ref");
    let (want, want_q) = (reference.probability, reference.complement);
    assert_close("p 3-D", p.probability, want, p.error_estimate);
    assert_close("1 - p 3-D", p.complement, want_q, p.error_estimate);
}

// Guards long straight segments: a strip in 2-D (the across component of
// Y is N(h, nᵀΣn)) and an infinite cylinder in 3-D (the cross-section is
// the 2-D ball problem with the projected covariance). The segment runs
// 1000 length units past the mean each way, where the Gaussian mass is
// far below 1e-300.
#[test]
fn long_segments_are_strips_and_cylinders() {
    for (angle, h) in [(0.4, 0.0), (1.2, 1.5), (2.5, -3.0)] {
        let sigma = tilted(1.3, 0.25, angle);
        let path = [Vector2::new(-1000.0, h), Vector2::new(1000.0, h)];
        let p = tube_probability_cov(&path, 0.8, &Vector2::zeros(), &sigma, &options()).expect("p");
        let s = sigma[(1, 1)].sqrt();
        let inside = normal_cdf((0.8 - h) / s) - normal_cdf((-0.8 - h) / s);
        let outside = normal_cdf((-0.8 + h) / s) + normal_cdf((-0.8 - h) / s);
        assert_close("strip p", p.probability, inside, p.error_estimate);
        assert_close("strip 1 - p", p.complement, outside, p.error_estimate);
    }
    let rotation = Rotation3::from_euler_angles(0.5, 0.2, 0.9).into_inner();
    let sigma =
        rotation * Matrix3::from_diagonal(&Vector3::new(0.1, 0.4, 0.9)) * rotation.transpose();
    let sigma = 0.5 * (sigma + sigma.transpose());
    let foot = Vector2::new(0.6, -0.3);
    let path = [
        Vector3::new(foot.x, foot.y, -1000.0),
        Vector3::new(foot.x, foot.y, 1000.0),
    ];
    let p = tube_probability_cov(&path, 1.0, &Vector3::zeros(), &sigma, &options()).expect("p");
    let cross = Matrix2::new(sigma[(0, 0)], sigma[(0, 1)], sigma[(1, 0)], sigma[(1, 1)]);
    let reference = collision_probability_cov2(&foot, &cross, 1.0).expect("ref");
    let (want, want_q) = (reference.probability, reference.complement);
    assert_close("cylinder p", p.probability, want, p.error_estimate);
    assert_close("cylinder 1 - p", p.complement, want_q, p.error_estimate);
}

/// Distance from `y` to the polyline `path`.
fn distance_to_path(path: &[Vector2<f64>], y: &Vector2<f64>) -> f64 {
    path.windows(2)
        .map(|w| {
            let d = w[1] - w[0];
            let t = ((y - w[0]).dot(&d) / d.norm_squared()).clamp(0.0, 1.0);
            (y - (w[0] + d * t)).norm()
        })
        .fold(f64::INFINITY, f64::min)
}

// Guards a bent path against Monte Carlo: 400 000 draws of N(μ, Σ), the
// fraction within R of the polyline; tolerance 5 binomial standard
// errors (a false alarm about once in 3.5 million runs).
#[test]
fn bent_path_matches_monte_carlo() {
    let path = [
        Vector2::new(-4.0, -1.0),
        Vector2::new(-0.5, 0.8),
        Vector2::new(1.0, -0.5),
        Vector2::new(4.0, 1.5),
    ];
    let mean = Vector2::new(0.3, 1.4);
    let sigma = tilted(1.6, 0.3, 0.9);
    let radius = 0.5;
    let p = tube_probability_cov(&path, radius, &mean, &sigma, &options()).expect("p");
    let cholesky = sigma.cholesky().expect("SPD").l();
    let mut bits = xorshift(0x2545_F491_4F6C_DD1D);
    // In (0, 1): the logarithm below never sees 0.
    let mut uniform = || (bits() as f64 + 0.5) / (1u64 << 53) as f64;
    let draws = 400_000;
    let mut hits = 0usize;
    for _ in 0..draws / 2 {
        // Box–Muller: two normals per pair of uniforms.
        let (u1, u2) = (uniform(), uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let z = Vector2::new(
            r * (std::f64::consts::TAU * u2).cos(),
            r * (std::f64::consts::TAU * u2).sin(),
        );
        let (u3, u4) = (uniform(), uniform());
        let r2 = (-2.0 * u3.ln()).sqrt();
        let z2 = Vector2::new(
            r2 * (std::f64::consts::TAU * u4).cos(),
            r2 * (std::f64::consts::TAU * u4).sin(),
        );
        for z in [z, z2] {
            let y = mean + cholesky * z;
            if distance_to_path(&path, &y) <= radius {
                hits += 1;
            }
        }
    }
    let fraction = hits as f64 / draws as f64;
    let standard_error = (p.probability * (1.0 - p.probability) / draws as f64).sqrt();
    assert!(
        (fraction - p.probability).abs() < 5.0 * standard_error,
        "Monte Carlo {fraction} vs {} (5σ = {})",
        p.probability,
        5.0 * standard_error
    );
    assert!((p.probability + p.complement - 1.0).abs() < 1e-12);
}

// Guards path_risk_cov: Σ_i + Σ_e per obstacle, combined like path_risk
// (joint ≤ union bound), and an asymmetric covariance named in the error.
#[test]
fn path_risk_cov_combines_and_names_bad_covariances() {
    let path = [Vector2::new(0.0, 0.0), Vector2::new(10.0, 0.0)];
    let obstacles = [
        RiskObstacleCov {
            mean: Vector2::new(3.0, 2.0),
            covariance: tilted(0.9, 0.3, 0.2),
            radius: 1.0,
        },
        RiskObstacleCov {
            mean: Vector2::new(7.0, -2.5),
            covariance: tilted(0.5, 0.4, 1.3),
            radius: 1.0,
        },
    ];
    let offset = Matrix2::new(0.02, 0.0, 0.0, 0.05);
    let risk = path_risk_cov(&path, &obstacles, &offset, &options()).expect("risk");
    for (o, got) in obstacles.iter().zip(&risk.obstacles) {
        let alone = tube_probability_cov(
            &path,
            o.radius,
            &o.mean,
            &(o.covariance + offset),
            &options(),
        )
        .expect("tube");
        assert_eq!(&alone, got);
    }
    let product: f64 = risk.obstacles.iter().map(|p| p.complement).product();
    // The joint uses ln(1 − P_i) from P_i (small), the product the
    // complements: they agree within the quadrature errors.
    assert!((risk.joint_complement - product).abs() <= risk.error_estimate + 1e-15);
    assert!(risk.joint <= risk.union_bound);
    let mut bad = obstacles;
    bad[1].covariance[(0, 1)] += 0.1;
    let error = path_risk_cov(&path, &bad, &offset, &options()).expect_err("asymmetric");
    assert!(
        error.to_string().contains("obstacles[1].covariance[0][1]"),
        "{error}"
    );
    let mut negative = obstacles;
    negative[0].covariance = Matrix2::new(1.0, 0.0, 0.0, -0.2);
    assert!(matches!(
        path_risk_cov(&path, &negative, &Matrix2::zeros(), &options()),
        Err(RiskError::InvalidArgument { .. })
    ));
}

// Guards continuity at isotropy and the absence of NaN: a covariance
// s²I + tiny tilt (eigenvalue ratio 1 + 1e-8) gives the isotropic measure
// to 1e-7 relative, and 60 random 2-D inputs (eigenvalue ratios 1…1e5,
// rotations, 2–6-point paths, means inside and outside the tube) give
// finite p, 1 − p in [0, 1] summing to 1 within their error estimate.
#[test]
fn near_isotropic_is_continuous_and_random_inputs_are_finite() {
    let (path, mean) = three_point_scene();
    let iso = tube_probability_with(&path, 0.7, &mean, 0.3, &options()).expect("iso");
    let near = tube_probability_cov(
        &path,
        0.7,
        &mean,
        &tilted(0.3f64.sqrt() * (1.0 + 5e-9), 0.3f64.sqrt(), 0.4),
        &options(),
    )
    .expect("near");
    assert!(
        (near.probability / iso.probability - 1.0).abs() < 1e-7,
        "{near:?} vs {iso:?}"
    );
    let mut bits = xorshift(0x9E37_79B9_7F4A_7C15);
    let mut uniform = || bits() as f64 / (1u64 << 53) as f64;
    for case in 0..60 {
        let across = 0.05 + 0.5 * uniform();
        let ratio = 10f64.powf(5.0 * uniform());
        let sigma = tilted(
            across * ratio.sqrt(),
            across,
            std::f64::consts::TAU * uniform(),
        );
        let points = 2 + (case % 5);
        let path: Vec<Vector2<f64>> = (0..points)
            .map(|_| Vector2::new(8.0 * uniform() - 4.0, 8.0 * uniform() - 4.0))
            .collect();
        let mean = Vector2::new(10.0 * uniform() - 5.0, 10.0 * uniform() - 5.0);
        let radius = 0.2 + uniform();
        let options = TubeOptions {
            relative_tolerance: 1e-6,
            ..TubeOptions::default()
        };
        let p = tube_probability_cov(&path, radius, &mean, &sigma, &options)
            .unwrap_or_else(|e| panic!("case {case}: {e}"));
        assert!(
            p.probability.is_finite() && p.complement.is_finite(),
            "case {case}: {p:?}"
        );
        assert!((0.0..=1.0).contains(&p.probability) && (0.0..=1.0).contains(&p.complement));
        assert!(
            (p.probability + p.complement - 1.0).abs() <= 2.0 * p.error_estimate + 1e-12,
            "case {case}: {p:?}"
        );
    }
}
