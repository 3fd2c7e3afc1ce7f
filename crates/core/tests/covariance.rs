//! Guards `collision_probability_cov2/3` (full covariance):
//!
//! * the mpmath table `tests/data/covariance_reference.csv` (2-D rows to 50
//!   digits by `covariance_reference_conditional.py`: conditional
//!   integration in the eigenbasis, self-checked by a swapped conditioning
//!   order; the 3-D rows see tests/data/README.md); every row within
//!   `max(1e-12, 16·eps·cond)` for p, q and, norm-wise, the gradient
//!   (`cond` in the table: the sensitivity of p, or q, to relative
//!   perturbations of g, R and every entry of Σ);
//! * the gradient against central differences of p;
//! * exactly and numerically isotropic Σ against `collision_probability`;
//! * the degenerate limits (λ → 0) against the reduced problems;
//! * Monte Carlo (10⁶ samples, 4σ binomial tolerance) on a few inputs, 2-D
//!   and 3-D;
//! * input validation (errors naming the entry).

use nalgebra::{Matrix2, Matrix3, Rotation3, Vector2, Vector3};
use pnf_core::probability::{
    CovarianceError, collision_probability, collision_probability_cov2, collision_probability_cov3,
};
use rand::{SeedableRng, rngs::StdRng};
use rand_distr::{Distribution, StandardNormal};

struct Row {
    line: usize,
    offset: Vec<f64>,
    covariance: Vec<f64>,
    radius: f64,
    p: f64,
    q: f64,
    gradient: Vec<f64>,
    cond_p: f64,
    cond_q: f64,
    ratio: String,
    regime: String,
}

fn rows(text: &str) -> Vec<Row> {
    let list = |s: &str| -> Vec<f64> { s.split(';').map(|x| x.parse().expect("number")).collect() };
    text.lines()
        .enumerate()
        .skip(1)
        .map(|(index, line)| {
            let c: Vec<&str> = line.split(',').collect();
            assert_eq!(c.len(), 11, "line {}", index + 1);
            Row {
                line: index + 1,
                offset: list(c[1]),
                covariance: list(c[2]),
                radius: c[3].parse().expect("radius"),
                p: c[4].parse().expect("p"),
                q: c[5].parse().expect("q"),
                gradient: list(c[6]),
                cond_p: c[7].parse().expect("cond_p"),
                cond_q: c[8].parse().expect("cond_q"),
                ratio: c[9].to_string(),
                regime: c[10].to_string(),
            }
        })
        .collect()
}

fn try_evaluate(
    offset: &[f64],
    covariance: &[f64],
    radius: f64,
) -> Result<(f64, f64, Vec<f64>), CovarianceError> {
    match offset.len() {
        2 => collision_probability_cov2(
            &Vector2::from_column_slice(offset),
            &Matrix2::from_row_slice(covariance),
            radius,
        )
        .map(|v| (v.probability, v.complement, v.gradient.as_slice().to_vec())),
        3 => collision_probability_cov3(
            &Vector3::from_column_slice(offset),
            &Matrix3::from_row_slice(covariance),
            radius,
        )
        .map(|v| (v.probability, v.complement, v.gradient.as_slice().to_vec())),
        n => panic!("dimension {n}"),
    }
}

fn evaluate(offset: &[f64], covariance: &[f64], radius: f64) -> (f64, f64, Vec<f64>) {
    try_evaluate(offset, covariance, radius).expect("valid input")
}

fn tolerance(cond: f64) -> f64 {
    (16.0 * f64::EPSILON * cond).max(1e-12)
}

fn relative(got: f64, want: f64) -> f64 {
    if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    }
}

/// Euclidean norm by `hypot`, which neither underflows nor overflows: tail
/// rows have gradients down to 1e-300, whose squares would be 0 (and made
/// the gradient check vacuous there).
fn norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |n, x| n.hypot(*x))
}

/// Checks every row of `text` (a covariance table) against
/// `max(1e-12, 16·eps·cond)`; prints the largest relative errors per
/// dimension and regime and per column; returns one message per failing
/// row (an error from the function counts as a failure).
fn check_table(text: &str) -> (usize, Vec<String>) {
    let rows = rows(text);
    let mut worst: std::collections::BTreeMap<String, [f64; 3]> = Default::default();
    let mut failures = Vec::new();
    for r in &rows {
        let key = format!("n={} {}", r.offset.len(), r.regime);
        let (p, q, gradient) = match try_evaluate(&r.offset, &r.covariance, r.radius) {
            Ok(v) => v,
            Err(e) => {
                failures.push(format!(
                    "line {} (n={}, {}, ratio {}): error {e} (want p {:e}, q {:e})",
                    r.line,
                    r.offset.len(),
                    r.regime,
                    r.ratio,
                    r.p,
                    r.q
                ));
                continue;
            }
        };
        let ep = relative(p, r.p);
        let eq = relative(q, r.q);
        let diff: Vec<f64> = gradient
            .iter()
            .zip(&r.gradient)
            .map(|(a, b)| a - b)
            .collect();
        let eg = norm(&diff) / norm(&r.gradient).max(f64::MIN_POSITIVE);
        for k in [key.clone(), format!("n={} all", r.offset.len())] {
            let w = worst.entry(k).or_insert([0.0; 3]);
            w[0] = w[0].max(ep);
            w[1] = w[1].max(eq);
            w[2] = w[2].max(eg);
        }
        let (tp, tq, tg) = (
            tolerance(r.cond_p),
            tolerance(r.cond_q),
            tolerance(r.cond_p.max(r.cond_q)),
        );
        if ep > tp || eq > tq || eg > tg {
            failures.push(format!(
                "line {} (n={}, {}, ratio {}): p {p:e} vs {:e} ({ep:.1e}, tol {tp:.1e}), \
                 q {q:e} vs {:e} ({eq:.1e}, tol {tq:.1e}), grad {gradient:?} vs {:?} \
                 ({eg:.1e}, tol {tg:.1e})",
                r.line,
                r.offset.len(),
                r.regime,
                r.ratio,
                r.p,
                r.q,
                r.gradient
            ));
        }
    }
    for (key, w) in &worst {
        println!(
            "{key}: largest relative error p {:.1e} q {:.1e} grad {:.1e}",
            w[0], w[1], w[2]
        );
    }
    (rows.len(), failures)
}

// Guards accuracy against the independent mpmath table, per regime.
#[test]
fn every_row_of_the_covariance_table_is_within_tolerance() {
    let (count, failures) = check_table(include_str!("data/covariance_reference.csv"));
    assert!(count >= 150, "{count} rows");
    assert!(
        failures.is_empty(),
        "{} failing rows:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

// Guards the gradient: central differences of p with step 1e-5·σ_max
// (truncation ~1e-10 relative, rounding ~eps/1e-5) agree to 1e-7 of |∇p|.
#[test]
fn gradient_matches_central_differences_of_p() {
    let cases: Vec<(Vec<f64>, Vec<f64>, f64)> = vec![
        (vec![1.5, -0.4], vec![0.3, 0.1, 0.1, 0.05], 1.0),
        (vec![0.2, 0.9], vec![4.0, -1.0, -1.0, 0.5], 2.0),
        (vec![3.0, 0.0], vec![1e-4, 0.0, 0.0, 1.0], 1.0),
        (
            vec![0.5, 0.5, 0.5],
            vec![0.2, 0.05, 0.0, 0.05, 0.1, 0.02, 0.0, 0.02, 0.3],
            1.0,
        ),
        (
            vec![1.2, -0.3, 0.8],
            vec![1.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.1],
            1.0,
        ),
    ];
    for (g, s, r) in cases {
        let (_, _, gradient) = evaluate(&g, &s, r);
        let largest = s.iter().cloned().fold(0.0f64, f64::max).sqrt();
        let h = 1e-5 * largest;
        let mut fd = vec![0.0; g.len()];
        for i in 0..g.len() {
            let mut up = g.clone();
            let mut down = g.clone();
            up[i] += h;
            down[i] -= h;
            fd[i] = (evaluate(&up, &s, r).0 - evaluate(&down, &s, r).0) / (2.0 * h);
        }
        let diff: Vec<f64> = gradient.iter().zip(&fd).map(|(a, b)| a - b).collect();
        assert!(
            norm(&diff) <= 1e-7 * norm(&gradient),
            "{g:?} {s:?}: {gradient:?} vs {fd:?}"
        );
    }
}

// Guards the isotropic route and the quadrature on rotated isotropic Σ
// (off-diagonal rounding, so not routed): equal to the isotropic function
// to 1e-14 relative (p, q; 1e-13 where the value is below 1e-10, a tail
// whose condition number is ~10²) and 1e-13 of max(|∇p|, p/R) (gradient;
// p/R is the scale where ∇p = 0 by symmetry).
#[test]
fn isotropic_covariance_equals_the_isotropic_function() {
    for &(d, r, s2) in &[
        (5.0, 3.0, 4.0),
        (0.3, 1.0, 0.2),
        (2.0, 1.0, 0.01),
        (0.0, 1.0, 1.0),
        (1.0, 1.0, 0.5),
    ] {
        let iso2 = collision_probability(2, d, r, s2).expect("valid input");
        let iso3 = collision_probability(3, d, r, s2).expect("valid input");
        let exact =
            collision_probability_cov2(&Vector2::new(d, 0.0), &Matrix2::identity().scale(s2), r)
                .expect("valid input");
        assert_eq!(exact.probability, iso2.probability);
        assert_eq!(exact.complement, iso2.complement);
        let t: f64 = 0.7;
        let rot = Matrix2::new(t.cos(), -t.sin(), t.sin(), t.cos());
        let sigma = rot * Matrix2::identity().scale(s2) * rot.transpose();
        let sigma = 0.5 * (sigma + sigma.transpose());
        let g = rot * Vector2::new(d, 0.0);
        let v = collision_probability_cov2(&g, &sigma, r).expect("valid input");
        let tol = |x: f64| if x < 1e-10 { 1e-13 } else { 1e-14 };
        assert!(
            relative(v.probability, iso2.probability) <= tol(iso2.probability),
            "2-D p {d} {r} {s2}: {} vs {}",
            v.probability,
            iso2.probability
        );
        assert!(
            relative(v.complement, iso2.complement) <= tol(iso2.complement),
            "2-D q {d} {r} {s2}"
        );
        let want = g * (iso2.derivative / d.max(f64::MIN_POSITIVE));
        assert!(
            (v.gradient - want).norm() <= 1e-13 * want.norm().max(iso2.probability / r),
            "2-D grad {d} {r} {s2}: {:?} vs {want:?}",
            v.gradient
        );
        let rot3 = Rotation3::from_euler_angles(0.3, -0.5, 1.1).into_inner();
        let sigma3 = rot3 * Matrix3::identity().scale(s2) * rot3.transpose();
        let sigma3 = 0.5 * (sigma3 + sigma3.transpose());
        let g3 = rot3 * Vector3::new(d, 0.0, 0.0);
        let v3 = collision_probability_cov3(&g3, &sigma3, r).expect("valid input");
        // 3-D: the same tolerances as in 2-D (the contour rule's crossing
        // left of the pole near moderate p gives p directly; an earlier
        // principal value through the pole, absolute ~1e-15, needed 5e-14).
        let tol = |x: f64| if x < 1e-10 { 1e-13 } else { 1e-14 };
        assert!(
            relative(v3.probability, iso3.probability) <= tol(iso3.probability),
            "3-D p {d} {r} {s2}: {} vs {}",
            v3.probability,
            iso3.probability
        );
        assert!(
            relative(v3.complement, iso3.complement) <= tol(iso3.complement),
            "3-D q {d} {r} {s2}"
        );
        let want3 = g3 * (iso3.derivative / d.max(f64::MIN_POSITIVE));
        assert!(
            (v3.gradient - want3).norm() <= 1e-13 * want3.norm().max(iso3.probability / r),
            "3-D grad {d} {r} {s2}"
        );
    }
}

// Guards the degenerate limit: λ₁ = 1e-30·λ₂ (treated as 0) and λ₁ = 1e-12·λ₂
// (integrated) agree with the closed-form line limit to 1e-10.
#[test]
fn vanishing_eigenvalue_tends_to_the_line_limit() {
    let (m1, m2, s2, r) = (0.4f64, 0.3f64, 0.25f64, 1.0f64);
    let h = (r * r - m1 * m1).sqrt();
    let phi = |x: f64| 0.5 * libm::erfc(-x / std::f64::consts::SQRT_2);
    let want = phi((h - m2) / s2.sqrt()) - phi((-h - m2) / s2.sqrt());
    for tiny in [0.0, 1e-30, 1e-12] {
        let v =
            collision_probability_cov2(&Vector2::new(m1, m2), &Matrix2::new(tiny, 0.0, 0.0, s2), r)
                .expect("valid input");
        assert!(
            relative(v.probability, want) <= 1e-10,
            "{tiny}: {} vs {want}",
            v.probability
        );
        assert!(relative(v.complement, 1.0 - want) <= 1e-10, "{tiny}");
    }
    // 3-D with λ₁ = 0: the 2-D problem on the slice of radius √(R² − m₁²).
    let slice = collision_probability_cov2(
        &Vector2::new(m2, -0.2),
        &Matrix2::new(0.1, 0.02, 0.02, 0.3),
        h,
    )
    .expect("valid input");
    let v = collision_probability_cov3(
        &Vector3::new(m1, m2, -0.2),
        &Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.1, 0.02, 0.0, 0.02, 0.3),
        r,
    )
    .expect("valid input");
    assert!(relative(v.probability, slice.probability) <= 1e-14);
    assert!(relative(v.gradient[1], slice.gradient[0]) <= 1e-14);
}

// Guards against a systematic error the tables could share with the code:
// 10⁶ samples, |p̂ − p| ≤ 4·√(p(1−p)/10⁶).
#[test]
fn monte_carlo_agrees() {
    let mut rng = StdRng::seed_from_u64(13);
    let samples = 1_000_000;
    let cases2 = [
        (
            Vector2::new(1.0, 0.5),
            Matrix2::new(0.5, 0.2, 0.2, 0.3),
            1.0,
        ),
        (
            Vector2::new(2.0, -1.0),
            Matrix2::new(2.0, -0.9, -0.9, 0.5),
            1.5,
        ),
    ];
    for (g, s, r) in cases2 {
        let p = collision_probability_cov2(&g, &s, r)
            .expect("valid input")
            .probability;
        let l = s.cholesky().expect("valid input").l();
        let mut hits = 0usize;
        for _ in 0..samples {
            let z = Vector2::new(
                StandardNormal.sample(&mut rng),
                StandardNormal.sample(&mut rng),
            );
            if (g + l * z).norm() <= r {
                hits += 1;
            }
        }
        let est = hits as f64 / samples as f64;
        let sd = (p * (1.0 - p) / samples as f64).sqrt();
        assert!((est - p).abs() <= 4.0 * sd, "2-D {g:?}: {est} vs {p}");
    }
    let g = Vector3::new(0.8, -0.3, 0.5);
    let s = Matrix3::new(0.4, 0.1, 0.0, 0.1, 0.2, 0.05, 0.0, 0.05, 0.9);
    let p = collision_probability_cov3(&g, &s, 1.0)
        .expect("valid input")
        .probability;
    let l = s.cholesky().expect("valid input").l();
    let mut hits = 0usize;
    for _ in 0..samples {
        let z = Vector3::new(
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
            StandardNormal.sample(&mut rng),
        );
        if (g + l * z).norm() <= 1.0 {
            hits += 1;
        }
    }
    let est = hits as f64 / samples as f64;
    let sd = (p * (1.0 - p) / samples as f64).sqrt();
    assert!((est - p).abs() <= 4.0 * sd, "3-D: {est} vs {p}");
}

// Guards input validation: each error names what is wrong.
#[test]
fn bad_inputs_are_errors_naming_the_entry() {
    let g = Vector2::new(1.0, 0.0);
    let e = collision_probability_cov2(&g, &Matrix2::new(1.0, 0.5, 0.4, 1.0), 1.0)
        .expect_err("invalid input");
    assert!(
        matches!(
            e,
            CovarianceError::NotSymmetric {
                row: 0,
                column: 1,
                ..
            }
        ),
        "{e}"
    );
    assert_eq!(
        e.to_string(),
        "covariance is not symmetric: entry (0, 1) = 0.5 but (1, 0) = 0.4"
    );
    let e = collision_probability_cov2(&g, &Matrix2::new(1.0, 2.0, 2.0, 1.0), 1.0)
        .expect_err("invalid input");
    assert!(
        matches!(e, CovarianceError::NotPositiveSemiDefinite { .. }),
        "{e}"
    );
    let e = collision_probability_cov2(&g, &Matrix2::new(1.0, f64::NAN, f64::NAN, 1.0), 1.0)
        .expect_err("invalid input");
    assert!(
        matches!(e, CovarianceError::InvalidCovariance { .. }),
        "{e}"
    );
    let e = collision_probability_cov2(&g, &Matrix2::identity(), 0.0).expect_err("invalid input");
    assert_eq!(e, CovarianceError::InvalidRadius(0.0));
    let e =
        collision_probability_cov2(&Vector2::new(1.0, f64::INFINITY), &Matrix2::identity(), 1.0)
            .expect_err("invalid input");
    assert!(
        matches!(e, CovarianceError::InvalidOffset { index: 1, .. }),
        "{e}"
    );
    let e = collision_probability_cov3(
        &Vector3::zeros(),
        &Matrix3::from_diagonal(&Vector3::new(1.0, -1e-3, 1.0)),
        1.0,
    )
    .expect_err("invalid input");
    assert!(
        matches!(e, CovarianceError::NotPositiveSemiDefinite { .. }),
        "{e}"
    );
    // Negative within 1e-12·λ_max: accepted as 0.
    assert!(collision_probability_cov2(&g, &Matrix2::new(1.0, 0.0, 0.0, -1e-14), 1.0).is_ok());
}
