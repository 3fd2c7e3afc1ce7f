//! Guards the threshold module (docs/math.md §3): the safety
//! radius `R_Δ` of the confidence mode (its defining equation, an
//! independent closed form, Monte Carlo), the Δ-region radii, the `Δ_0`
//! and NF-inflation choices, the inverse normal CDF, and that bad inputs
//! are errors rather than panics.

use pnf_core::probability::collision_probability;
use pnf_core::threshold::{
    Threshold, complement_level_radius, confidence_at_radius, inverse_normal_cdf, level_radius,
    safety_radius,
};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use rand_distr::StandardNormal;

/// Cases (dimension, combined radius R, variance s², confidence c) spanning
/// the paper's example (R = 7, s² = 52 and 41; R = 5, s² = 32), a sharp
/// case (s ≪ R) and a diffuse one (s ≫ R), with c on both sides of 1/2.
const CASES: [(u32, f64, f64, f64); 10] = [
    (2, 7.0, 52.0, 0.9),
    (2, 7.0, 41.0, 0.67),
    (2, 5.0, 32.0, 0.1),
    (2, 10.0, 0.04, 0.999),
    (2, 0.5, 100.0, 0.5),
    (3, 7.0, 52.0, 0.9),
    (3, 5.0, 32.0, 0.3),
    (3, 10.0, 0.04, 0.99),
    (3, 0.5, 100.0, 0.95),
    (1, 3.0, 2.0, 0.8),
];

/// R_Δ must satisfy its defining equation E_U[F_n(|U|; R_Δ, s²)] = c. The
/// root is solved to 4·eps relative in R_Δ and the quadrature to 1e-14
/// absolute, so 1e-10 leaves a margin of four orders of magnitude; for
/// c > 1/2 the complement must match 1 − c to the same tolerance.
#[test]
fn safety_radius_solves_its_defining_equation() {
    for (n, r, s2, c) in CASES {
        let r_delta = safety_radius(n, r, s2, c).expect("valid input");
        let value = confidence_at_radius(n, r, s2, r_delta).expect("valid input");
        assert!(
            (value.probability - c).abs() <= 1e-10,
            "n={n} R={r} s2={s2} c={c}: C(R_Δ)={}",
            value.probability
        );
        assert!(
            (value.complement - (1.0 - c)).abs() <= 1e-10,
            "n={n} R={r} s2={s2} c={c}: 1-C={}",
            value.complement
        );
        assert!(
            (value.probability + value.complement - 1.0).abs() <= 1e-13,
            "C and 1 - C must add to 1"
        );
    }
}

/// Independent check of the quadrature: in one dimension
/// P(|U + G| ≤ ρ) = (s/2R)[J((ρ−R)/s, (ρ+R)/s) − J((−ρ−R)/s, (R−ρ)/s)]
/// with J(a, b) = [xΦ(x) + φ(x)]_a^b (∫Φ = xΦ + φ). The closed form loses
/// about 1e-15 to cancellation at these sizes; the quadrature promises
/// 1e-14, so 5e-14 absolute is the tolerance.
#[test]
fn confidence_quadrature_matches_the_one_dimensional_closed_form() {
    let phi = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
    let density = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let antiderivative = |x: f64| x * phi(x) + density(x);
    let j = |a: f64, b: f64| antiderivative(b) - antiderivative(a);
    for (r, s2, rho) in [
        (3.0, 2.0f64, 4.0),
        (1.0, 1.0, 0.5),
        (5.0, 0.25, 5.2),
        (0.5, 9.0, 6.0),
    ] {
        let s = s2.sqrt();
        let expected =
            s / (2.0 * r) * (j((rho - r) / s, (rho + r) / s) - j((-rho - r) / s, (r - rho) / s));
        let got = confidence_at_radius(1, r, s2, rho)
            .expect("valid input")
            .probability;
        assert!(
            (got - expected).abs() <= 5e-14,
            "R={r} s2={s2} ρ={rho}: {got} vs {expected}"
        );
    }
}

/// A uniform point in the n-ball of radius `radius`.
fn uniform_in_ball(rng: &mut StdRng, n: usize, radius: f64) -> Vec<f64> {
    let direction: Vec<f64> = (0..n)
        .map(|_| rng.sample::<f64, _>(StandardNormal))
        .collect();
    let norm = direction.iter().map(|x| x * x).sum::<f64>().sqrt();
    let u: f64 = rng.random();
    let length = radius * u.powf(1.0 / n as f64);
    direction.iter().map(|x| x / norm * length).collect()
}

/// Monte Carlo: the fraction of 10⁶ samples of |U + G| below R_Δ must match
/// c within 4 standard errors sqrt(c(1 − c)/10⁶) (a false alarm has
/// probability 6e-5 per case). Fixed seeds make the test deterministic.
fn monte_carlo_check(n: usize, r: f64, s2: f64, c: f64, seed: u64) {
    const SAMPLES: usize = 1_000_000;
    let r_delta = safety_radius(n as u32, r, s2, c).expect("valid input");
    let s = s2.sqrt();
    let mut rng = StdRng::seed_from_u64(seed);
    let mut inside = 0usize;
    for _ in 0..SAMPLES {
        let u = uniform_in_ball(&mut rng, n, r);
        let squared: f64 = u
            .iter()
            .map(|x| {
                let v = x + s * rng.sample::<f64, _>(StandardNormal);
                v * v
            })
            .sum();
        if squared <= r_delta * r_delta {
            inside += 1;
        }
    }
    let fraction = inside as f64 / SAMPLES as f64;
    let standard_error = (c * (1.0 - c) / SAMPLES as f64).sqrt();
    assert!(
        (fraction - c).abs() <= 4.0 * standard_error,
        "n={n} R={r} s2={s2} c={c}: R_Δ={r_delta}, fraction {fraction}, 4 SE = {}",
        4.0 * standard_error
    );
}

/// 2-D Monte Carlo at the paper's obstacle-1 numbers (R = 7, s² = 52, c = 0.9).
#[test]
fn safety_radius_is_the_confidence_quantile_in_2d() {
    monte_carlo_check(2, 7.0, 52.0, 0.9, 7);
}

/// 3-D Monte Carlo at R = 5, s² = 32, c = 0.67 (the paper's second Δ).
#[test]
fn safety_radius_is_the_confidence_quantile_in_3d() {
    monte_carlo_check(3, 5.0, 32.0, 0.67, 11);
}

/// In confidence mode the level is p_Δ = F_n(R_Δ; R, s²), and the Δ-region
/// radius of that level must give back R_Δ (F_n decreases strictly in the
/// distance): both roots are solved to ~1e-15 relative, so 1e-10 relative.
#[test]
fn confidence_level_and_region_radius_invert_each_other() {
    for (n, r, s2, c) in CASES {
        let threshold = Threshold::Confidence(c);
        let level = threshold.obstacle_level(n, r, s2).expect("valid input");
        let r_delta = safety_radius(n, r, s2, c).expect("valid input");
        let direct = collision_probability(n, r_delta, r, s2)
            .expect("valid")
            .probability;
        assert_eq!(level, direct, "the level is F at R_Δ");
        let radius = level_radius(n, r, s2, level)
            .expect("valid input")
            .expect("binds: F(0) > F(R_Δ)");
        assert!(
            (radius - r_delta).abs() <= 1e-10 * r_delta,
            "n={n}: {radius} vs {r_delta}"
        );
    }
}

/// Δ-region radii: F_n at the returned radius equals the level to 1e-12
/// relative; an obstacle with F_n(0) < level has no region (None); zero
/// variance gives the geometric radius; the workspace radius where the
/// exit probability reaches Δ_0 = 1e-9 is solved on the complement, so the
/// complement there must match 1e-9 to 1e-12 relative (impossible through
/// 1 − F, which has absolute error ~1e-16 = 1e-7 relative).
#[test]
fn level_radii_hit_their_levels() {
    let radius = level_radius(2, 7.0, 52.0, 0.1)
        .expect("valid")
        .expect("F(0) = 0.376 > 0.1");
    let f = collision_probability(2, radius, 7.0, 52.0)
        .expect("valid")
        .probability;
    assert!(
        (f - 0.1).abs() <= 1e-12 * 0.1,
        "F at the region radius: {f}"
    );
    // F_2(0; 7, 52) = 1 − exp(−49/104) = 0.3757 < 0.5: never binds at Δ = 0.5.
    assert_eq!(level_radius(2, 7.0, 52.0, 0.5).expect("valid"), None);
    assert_eq!(level_radius(3, 4.0, 0.0, 0.3).expect("valid"), Some(4.0));
    let rho = complement_level_radius(2, 42.0, 16.0, 1e-9)
        .expect("valid")
        .expect("Q(0) is ~e^-55");
    let q = collision_probability(2, rho, 42.0, 16.0)
        .expect("valid")
        .complement;
    assert!((q - 1e-9).abs() <= 1e-12 * 1e-9, "exit probability {q}");
    // The paper's world (ρ_0 − r_r = 42, σ_r = 4) at Δ_0 = 0.1: about 36.7
    // units (42 minus roughly 1.3 STD).
    let free = complement_level_radius(2, 42.0, 16.0, 0.1)
        .expect("valid")
        .expect("non-empty");
    let q = collision_probability(2, free, 42.0, 16.0)
        .expect("valid")
        .complement;
    assert!(
        (q - 0.1).abs() <= 1e-12 * 0.1 && (36.0..37.5).contains(&free),
        "free world radius {free}: Q = {q}"
    );
}

/// Δ_0 and the NF confidence, as documented in the module: Δ mode uses Δ
/// for both; confidence mode uses 1 − c for the world and c for the NF;
/// Δ = 0.1 and c = 0.9 both inflate by z = Φ^{-1}(0.95) =
/// 1.6448536269514727 (mpmath, 22 digits) to 2 ulps.
#[test]
fn workspace_level_and_nf_inflation_follow_the_documented_choice() {
    let delta = Threshold::MaxCollisionProbability(0.1);
    let confidence = Threshold::Confidence(0.9);
    assert_eq!(delta.workspace_level(), 0.1);
    assert!((confidence.workspace_level() - 0.1).abs() <= 1e-16);
    assert!((delta.nf_confidence() - 0.9).abs() <= 1e-16);
    assert_eq!(confidence.nf_confidence(), 0.9);
    for threshold in [delta, confidence] {
        let z = threshold.nf_inflation().expect("valid threshold");
        assert!((z - 1.644_853_626_951_472_7).abs() <= 4.5e-16, "z = {z}");
    }
    assert_eq!(
        Threshold::MaxCollisionProbability(0.1).obstacle_level(2, 7.0, 52.0),
        Ok(0.1)
    );
}

/// Φ^{-1} against 22-digit mpmath quantiles, both tails and the centre,
/// to 4 ulps relative (Acklam alone is only 1.15e-9; the Halley step must
/// bring it to rounding level); outside (0, 1) it is None.
#[test]
#[allow(clippy::excessive_precision)] // the mpmath digits, copied verbatim
fn inverse_normal_cdf_matches_reference_quantiles() {
    let reference = [
        (0.95, 1.644_853_626_951_472_714_864),
        (0.975, 1.959_963_984_540_054_235_525),
        (0.1, -1.281_551_565_544_600_466_965),
        (1e-10, -6.361_340_902_404_056_204_695),
        (0.999, 3.090_232_306_167_813_541_54),
        (0.02425, -1.972_961_051_311_884_850_27),
        (0.3, -0.524_400_512_708_040_784_038_3),
        (0.7, 0.524_400_512_708_040_784_038_3),
        (1e-300, -37.047_096_299_361_199_237_22),
    ];
    for (p, expected) in reference {
        let got = inverse_normal_cdf(p).expect("p in (0, 1)");
        assert!(
            (got - expected).abs() <= 4.0 * f64::EPSILON * expected.abs(),
            "p={p}: {got} vs {expected}"
        );
    }
    assert_eq!(inverse_normal_cdf(0.5), Some(0.0));
    for bad in [0.0, 1.0, -0.1, 1.5, f64::NAN] {
        assert_eq!(inverse_normal_cdf(bad), None, "p={bad}");
    }
}

/// Bad inputs are errors naming the argument, never panics.
#[test]
fn invalid_threshold_inputs_are_errors() {
    let message = |e: pnf_core::threshold::ThresholdError| e.to_string();
    assert_eq!(
        message(
            Threshold::MaxCollisionProbability(1.5)
                .validate()
                .expect_err("Δ > 1")
        ),
        "threshold.max_collision_probability must be in (0, 1), got 1.5"
    );
    assert_eq!(
        message(Threshold::Confidence(0.0).validate().expect_err("c = 0")),
        "threshold.confidence must be in (0, 1), got 0"
    );
    assert!(Threshold::Confidence(f64::NAN).nf_inflation().is_err());
    assert_eq!(
        message(safety_radius(2, 7.0, 52.0, 1.0).expect_err("c = 1")),
        "confidence must be in (0, 1), got 1"
    );
    assert_eq!(
        message(safety_radius(2, -1.0, 52.0, 0.5).expect_err("R < 0")),
        "radius must be finite and > 0, got -1"
    );
    assert!(safety_radius(0, 1.0, 1.0, 0.5).is_err());
    assert!(confidence_at_radius(2, 1.0, f64::INFINITY, 1.0).is_err());
    assert!(level_radius(2, 1.0, 1.0, 0.0).is_err());
    assert!(complement_level_radius(2, 1.0, 1.0, 1.0).is_err());
}

/// Zero variance: R_Δ = R c^{1/n} exactly (the quantile of |U| alone).
#[test]
fn zero_variance_safety_radius_is_the_uniform_quantile() {
    let r_delta = safety_radius(3, 8.0, 0.0, 0.125).expect("valid");
    assert!((r_delta - 4.0).abs() <= 1e-15 * 4.0, "{r_delta}");
    let value = confidence_at_radius(3, 8.0, 0.0, 4.0).expect("valid");
    assert!(
        (value.probability - 0.125).abs() <= 1e-16 && (value.complement - 0.875).abs() <= 1e-16
    );
}
