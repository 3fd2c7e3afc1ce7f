//! Guards the fixed-grid fast path of `collision_probability_cov2/3`
//! against the adaptive routine it falls back to
//! (`collision_probability_cov2/3_adaptive`, itself checked against the
//! mpmath table in `covariance.rs`):
//!
//! * thousands of random inputs in the benchmark range (eigenvalue ratio
//!   log-uniform in [1, 100], smallest std in [0.1, 1]·R, offsets up to 5
//!   largest stds) and beyond it (ratio to 1e6, smallest std 0.01–10 R,
//!   offsets inside, on and far outside the boundary, both tails);
//! * continuity across the routing boundaries (polar/chord, fast/adaptive).
//!
//! Tolerances: p and q relative `1e-12` (below `1e-290`, where the
//! results are subnormal or nearly so, absolute `1e-9·max(value, 1e-300)`),
//! the gradient `1e-12` (benchmark range; `1e-11` beyond it, where `Σ` up
//! to 1e6-conditioned makes both routines' gradients less certain) of
//! `max(|∇p|, p/σ_max)` (the second term is the
//! size of `∫|∂p/∂m|`, the scale both routines control their gradient
//! error against, which stays finite where symmetry makes `∇p` vanish).

use nalgebra::{Matrix2, Matrix3, Rotation2, Rotation3, Vector2, Vector3};
use pnf_core::probability::{
    collision_probability_cov2, collision_probability_cov2_adaptive, collision_probability_cov3,
    collision_probability_cov3_adaptive,
};
use rand::{RngExt, SeedableRng, rngs::StdRng};

fn relative(got: f64, want: f64) -> f64 {
    if got == want {
        0.0
    } else {
        ((got - want) / want).abs()
    }
}

/// Whether `got` is within tolerance of `want` (see the file doc).
fn value_ok(got: f64, want: f64) -> bool {
    if want < 1e-290 {
        (got - want).abs() <= 1e-9 * want.max(1e-300)
    } else {
        relative(got, want) <= 1e-12
    }
}

#[derive(Default)]
struct Worst {
    p: f64,
    q: f64,
    g: f64,
    count: usize,
}

fn check(
    worst: &mut Worst,
    failures: &mut Vec<String>,
    label: &str,
    fast: (f64, f64, Vec<f64>),
    exact: (f64, f64, Vec<f64>),
    largest_std: f64,
    gradient_tolerance: f64,
) {
    let ep = relative(fast.0, exact.0);
    let eq = relative(fast.1, exact.1);
    let diff: f64 = fast
        .2
        .iter()
        .zip(&exact.2)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    let norm: f64 = exact.2.iter().map(|a| a * a).sum::<f64>().sqrt();
    let eg = diff / norm.max(exact.0 / largest_std).max(f64::MIN_POSITIVE);
    worst.p = worst.p.max(ep);
    worst.q = worst.q.max(eq);
    worst.g = worst.g.max(eg);
    worst.count += 1;
    if !value_ok(fast.0, exact.0) || !value_ok(fast.1, exact.1) || eg > gradient_tolerance {
        failures.push(format!(
            "{label}: p {:e} vs {:e} ({ep:.1e}), q {:e} vs {:e} ({eq:.1e}), grad {eg:.1e}",
            fast.0, exact.0, fast.1, exact.1
        ));
    }
}

/// A random 2-D case: (offset, Σ, σ_max) with smallest std `s_min`, ratio
/// `ratio` and offset length `d`.
fn case2(rng: &mut StdRng, s_min: f64, ratio: f64, d: f64) -> (Vector2<f64>, Matrix2<f64>, f64) {
    let rot = Rotation2::new(rng.random_range(0.0..6.3)).into_inner();
    let lambda = Matrix2::new(s_min * s_min, 0.0, 0.0, s_min * s_min * ratio);
    let sigma = rot * lambda * rot.transpose();
    let sigma = 0.5 * (sigma + sigma.transpose());
    let angle: f64 = rng.random_range(0.0..6.3);
    (
        Vector2::new(d * angle.cos(), d * angle.sin()),
        sigma,
        s_min * ratio.sqrt(),
    )
}

fn case3(rng: &mut StdRng, s_min: f64, ratio: f64, d: f64) -> (Vector3<f64>, Matrix3<f64>, f64) {
    let mid = 10f64.powf(rng.random_range(0.0..=ratio.log10()));
    let rot = Rotation3::from_euler_angles(
        rng.random_range(0.0..6.3),
        rng.random_range(0.0..6.3),
        rng.random_range(0.0..6.3),
    )
    .into_inner();
    let v = s_min * s_min;
    let lambda = Matrix3::from_diagonal(&Vector3::new(v, v * mid, v * ratio));
    let sigma = rot * lambda * rot.transpose();
    let sigma = 0.5 * (sigma + sigma.transpose());
    let dir = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let dir = if dir.norm() > 1e-3 {
        dir.normalize()
    } else {
        Vector3::x()
    };
    (dir * d, sigma, s_min * ratio.sqrt())
}

/// Fast and adaptive results; `Err(true)` where the public function fails
/// (its fast path fell back to the adaptive routine, which reported
/// `NoConvergence`), `Err(false)` where only the adaptive reference fails.
fn run2(g: &Vector2<f64>, s: &Matrix2<f64>) -> Result<[(f64, f64, Vec<f64>); 2], bool> {
    let a = collision_probability_cov2(g, s, 1.0).map_err(|_| true)?;
    let b = collision_probability_cov2_adaptive(g, s, 1.0).map_err(|_| false)?;
    Ok([
        (a.probability, a.complement, a.gradient.as_slice().to_vec()),
        (b.probability, b.complement, b.gradient.as_slice().to_vec()),
    ])
}

/// Fast and adaptive results; `Err(true)` where the public function fails
/// (its fast path fell back to the adaptive routine, which reported
/// `NoConvergence`), `Err(false)` where only the adaptive reference fails.
fn run3(g: &Vector3<f64>, s: &Matrix3<f64>) -> Result<[(f64, f64, Vec<f64>); 2], bool> {
    let a = collision_probability_cov3(g, s, 1.0).map_err(|_| true)?;
    let b = collision_probability_cov3_adaptive(g, s, 1.0).map_err(|_| false)?;
    Ok([
        (a.probability, a.complement, a.gradient.as_slice().to_vec()),
        (b.probability, b.complement, b.gradient.as_slice().to_vec()),
    ])
}

/// The offset length for family `f`: 0 benchmark (uniform in [0, 5] σ_max),
/// 1 inside the disc, 2 within 1e-3 R of the boundary, 3 outside up to
/// 15 σ_max (deep p-tails), 4 deep inside with small σ (q-tails).
fn offset_length(rng: &mut StdRng, family: usize, largest: f64) -> f64 {
    match family {
        0 => rng.random_range(0.0..5.0) * largest,
        1 => rng.random_range(0.0..1.0),
        2 => 1.0 + rng.random_range(-1e-3..1e-3),
        3 => 1.0 + rng.random_range(0.0..15.0) * largest,
        _ => rng.random_range(0.0..0.5),
    }
}

// Guards the 2-D fast path: 5000 random inputs, five families.
#[test]
fn fast_2d_agrees_with_the_adaptive_routine() {
    let mut rng = StdRng::seed_from_u64(2026);
    let mut failures = Vec::new();
    for family in 0..5 {
        let mut worst = Worst::default();
        let mut skipped = [0usize; 2];
        for i in 0..1000 {
            let (s_min, ratio) = match family {
                0 => (
                    rng.random_range(0.1..1.0),
                    10f64.powf(rng.random_range(0.0..2.0)),
                ),
                4 => (
                    10f64.powf(rng.random_range(-1.3..-0.7)),
                    10f64.powf(rng.random_range(0.0..1.5)),
                ),
                _ => (
                    10f64.powf(rng.random_range(-2.0..1.0)),
                    10f64.powf(rng.random_range(0.0..6.0)),
                ),
            };
            let largest = s_min * ratio.sqrt();
            let d = offset_length(&mut rng, family, largest);
            let (g, s, largest) = case2(&mut rng, s_min, ratio, d);
            let [fast, exact] = match run2(&g, &s) {
                Ok(v) => v,
                Err(public) => {
                    skipped[usize::from(public)] += 1;
                    continue;
                }
            };
            let label = format!("2-D family {family} #{i} g {g:?} Σ {s:?}");
            let gradient_tolerance = if family == 0 { 1e-12 } else { 1e-11 };
            check(
                &mut worst,
                &mut failures,
                &label,
                fast,
                exact,
                largest,
                gradient_tolerance,
            );
        }
        println!(
            "2-D family {family}: {} cases compared, {} skipped (adaptive reference did not converge), {} where the public function failed too; largest relative difference p {:.1e} q {:.1e} grad {:.1e}",
            worst.count, skipped[0], skipped[1], worst.p, worst.q, worst.g
        );
        if family == 0 {
            assert_eq!(
                skipped[1], 0,
                "the fast path must cover the benchmark range"
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}

// Guards the 3-D fast path: 1000 random inputs (the adaptive reference costs
// ~15 ms each), five families.
#[test]
fn fast_3d_agrees_with_the_adaptive_routine() {
    let mut rng = StdRng::seed_from_u64(3033);
    let mut failures = Vec::new();
    for family in 0..5 {
        let mut worst = Worst::default();
        let mut skipped = [0usize; 2];
        for i in 0..200 {
            let (s_min, ratio) = match family {
                0 => (
                    rng.random_range(0.1..1.0),
                    10f64.powf(rng.random_range(0.0..2.0)),
                ),
                4 => (
                    10f64.powf(rng.random_range(-1.3..-0.7)),
                    10f64.powf(rng.random_range(0.0..1.5)),
                ),
                _ => (
                    10f64.powf(rng.random_range(-1.5..1.0)),
                    10f64.powf(rng.random_range(0.0..4.0)),
                ),
            };
            let largest = s_min * ratio.sqrt();
            let d = offset_length(&mut rng, family, largest);
            let (g, s, largest) = case3(&mut rng, s_min, ratio, d);
            let [fast, exact] = match run3(&g, &s) {
                Ok(v) => v,
                Err(public) => {
                    skipped[usize::from(public)] += 1;
                    continue;
                }
            };
            let label = format!("3-D family {family} #{i} g {g:?} Σ {s:?}");
            let gradient_tolerance = if family == 0 { 1e-12 } else { 1e-11 };
            check(
                &mut worst,
                &mut failures,
                &label,
                fast,
                exact,
                largest,
                gradient_tolerance,
            );
        }
        println!(
            "3-D family {family}: {} cases compared, {} skipped (adaptive reference did not converge), {} where the public function failed too; largest relative difference p {:.1e} q {:.1e} grad {:.1e}",
            worst.count, skipped[0], skipped[1], worst.p, worst.q, worst.g
        );
        if family == 0 {
            assert_eq!(
                skipped[1], 0,
                "the fast path must cover the benchmark range"
            );
        }
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}

/// `(p, q, ∇p)` of the public 2-D function at offset `g`, `Σ = diag(a, b)`.
fn public2(g: Vector2<f64>, a: f64, b: f64) -> (f64, f64, Vector2<f64>) {
    let v =
        collision_probability_cov2(&g, &Matrix2::new(a, 0.0, 0.0, b), 1.0).expect("valid input");
    (v.probability, v.complement, v.gradient)
}

/// Asserts that two evaluations `δ` apart differ by no more than twice the
/// first-order change `|∇p| δ` plus `1e-12` relative (the gradient: `1e-12`
/// of its scale plus `100 δ` of it, a curvature allowance): no jump where
/// the route changes between them.
fn assert_continuous(
    label: &str,
    lo: (f64, f64, Vector2<f64>),
    hi: (f64, f64, Vector2<f64>),
    slope: f64,
    delta: f64,
) {
    let allowance = |x: f64| 1e-12 * x + 2.0 * slope * delta;
    assert!(
        (lo.0 - hi.0).abs() <= allowance(lo.0),
        "{label}: p {} vs {}",
        lo.0,
        hi.0
    );
    assert!(
        (lo.1 - hi.1).abs() <= allowance(lo.1),
        "{label}: q {} vs {}",
        lo.1,
        hi.1
    );
    let scale = lo.2.norm().max(lo.0);
    assert!(
        (lo.2 - hi.2).norm() <= 1e-12 * scale + 1e2 * delta * scale,
        "{label}: grad {:?} vs {:?}",
        lo.2,
        hi.2
    );
}

// Guards continuity where the route changes: (i) the polar rule is tried
// first once the mean is 2.884 largest stds inside (q < 1/64 certain); (ii) the chord rule's
// complement gives way to the polar rule at q = 1/64; (iii) the fast path
// gives way to the adaptive routine when its start level would exceed 512
// (smallest std ≈ 0.011 R at the centre). Each boundary is straddled at
// ±1e-10 (the value may change by the slope times the step only), and each
// sweep point also agrees with the adaptive routine to 1e-12.
#[test]
fn routing_boundaries_are_continuous() {
    let (a, b) = (0.04f64, 0.09f64);
    // (i) |g| = R − 2.884 σ_max along the second axis.
    let edge = 1.0 - 2.884 * b.sqrt();
    let delta = 1e-10;
    let lo = public2(Vector2::new(0.0, edge - delta), a, b);
    let hi = public2(Vector2::new(0.0, edge + delta), a, b);
    assert_continuous("polar-first depth", lo, hi, lo.2.norm(), delta);
    // (ii) sweep |g| so that q crosses 1/64 with the mean less than 2.884
    // σ_max deep (σ = 0.1 along the offset, 0.3 across it).
    let (a2, b2) = (0.01f64, 0.09f64);
    let mut previous: Option<f64> = None;
    let mut crossed = false;
    for i in 0..=400 {
        let x = 0.5 + 0.4 * i as f64 / 400.0;
        let v = public2(Vector2::new(x, 0.0), a2, b2);
        let exact = collision_probability_cov2_adaptive(
            &Vector2::new(x, 0.0),
            &Matrix2::new(a2, 0.0, 0.0, b2),
            1.0,
        )
        .expect("valid input");
        assert!(relative(v.0, exact.probability) <= 1e-12, "sweep {x}: p");
        assert!(
            relative(v.1, exact.complement) <= 1e-12,
            "sweep {x}: q {} vs {}",
            v.1,
            exact.complement
        );
        if let Some(before) = previous {
            crossed |= (before - 1.0 / 64.0) * (v.1 - 1.0 / 64.0) <= 0.0;
        }
        previous = Some(v.1);
    }
    assert!(crossed, "the sweep must cross q = 1/64");
    let mut lo_x = 0.5;
    let mut hi_x = 0.9;
    for _ in 0..60 {
        let mid = 0.5 * (lo_x + hi_x);
        if public2(Vector2::new(mid, 0.0), a2, b2).1 < 1.0 / 64.0 {
            lo_x = mid;
        } else {
            hi_x = mid;
        }
    }
    let lo = public2(Vector2::new(lo_x - delta, 0.0), a2, b2);
    let hi = public2(Vector2::new(lo_x + delta, 0.0), a2, b2);
    assert_continuous("q = 1/64", lo, hi, lo.2.norm(), delta);
    // (iii) sweep the smallest std across the fast/adaptive boundary.
    for i in 0..=40 {
        let s1 = 0.009 + 0.004 * i as f64 / 40.0;
        let g = Vector2::new(0.3, 0.2);
        let sigma = Matrix2::new(s1 * s1, 0.0, 0.0, 0.25);
        let v = collision_probability_cov2(&g, &sigma, 1.0).expect("valid input");
        let exact = collision_probability_cov2_adaptive(&g, &sigma, 1.0).expect("valid input");
        assert!(
            relative(v.probability, exact.probability) <= 1e-12,
            "s1 {s1}: p"
        );
        assert!(
            relative(v.complement, exact.complement) <= 1e-12,
            "s1 {s1}: q"
        );
        assert!(
            (v.gradient - exact.gradient).norm() <= 1e-12 * exact.gradient.norm(),
            "s1 {s1}: grad"
        );
    }
    // 3-D: the same smallest-std sweep across the fast/adaptive boundary.
    for i in 0..=8 {
        let s1 = 0.009 + 0.004 * i as f64 / 8.0;
        let g = Vector3::new(0.3, 0.2, -0.1);
        let sigma = Matrix3::from_diagonal(&Vector3::new(s1 * s1, 0.09, 0.25));
        let v = collision_probability_cov3(&g, &sigma, 1.0).expect("valid input");
        let exact = collision_probability_cov3_adaptive(&g, &sigma, 1.0).expect("valid input");
        assert!(
            relative(v.probability, exact.probability) <= 1e-12,
            "3-D s1 {s1}: p"
        );
        assert!(
            relative(v.complement, exact.complement) <= 1e-12,
            "3-D s1 {s1}: q"
        );
        assert!(
            (v.gradient - exact.gradient).norm() <= 1e-12 * exact.gradient.norm(),
            "3-D s1 {s1}: grad"
        );
    }
}
