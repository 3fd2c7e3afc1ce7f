//! Guards the documented edge behaviour of `collision_probability`: the
//! degenerate inputs (s² = 0, R = 0, d = 0), arguments far beyond the
//! reference table, invalid inputs (errors, never panics or NaN), and that
//! no finite non-negative input yields NaN or infinity.

use pnf_core::probability::{ProbabilityError, collision_probability};

/// Reference values beyond the table (d/s and R/s in the hundreds), from
/// mpmath at 40 digits: n = 2 by the Marcum-Q Bessel series
/// `Q₁(a,b) = e^{−(a−b)²/2} Σ_k (a/b)^k I_k(ab) e^{−ab}`, n = 3 by its closed
/// form `Φ̄(b−a) + Φ̄(a+b) + φ(b−a)(1 − e^{−2ab})/a`. The condition number
/// there is ≈ (a + b)(b − a) ≈ 1.3e4 and 3.1e4, so 8·eps·cond ≈ 2.3e-11 and
/// 5.5e-11; 1e-10 is asserted.
#[test]
fn large_arguments_match_independent_references() {
    let cases = [
        (2, 200.0, 230.0, 5.262_259_201_273_69e-198),
        (3, 500.0, 520.0, 2.864_043_085_849_429e-89),
    ];
    for (n, d, r, complement) in cases {
        let value = collision_probability(n, d, r, 1.0).expect("valid");
        let error = ((value.complement - complement) / complement).abs();
        assert!(
            error <= 1e-10,
            "n={n} d={d} R={r}: {} vs {complement} ({error:e})",
            value.complement
        );
        assert_eq!(value.probability, 1.0);
        assert!(value.derivative < 0.0 && value.derivative.is_finite());
    }
}

/// Zero variance is the deterministic indicator of d ≤ R; R = 0 is never a
/// collision; d = 0 has zero derivative and the central chi-square value
/// (n = 2: F = 1 − e^{−R²/(2s²)}, here 1 − e^{−2}).
#[test]
fn degenerate_inputs_have_their_documented_values() {
    let inside = collision_probability(2, 1.0, 2.0, 0.0).expect("valid");
    assert_eq!(
        (inside.probability, inside.complement, inside.derivative),
        (1.0, 0.0, 0.0)
    );
    let outside = collision_probability(3, 3.0, 2.0, 0.0).expect("valid");
    assert_eq!(
        (outside.probability, outside.complement, outside.derivative),
        (0.0, 1.0, 0.0)
    );
    let on_boundary = collision_probability(2, 2.0, 2.0, 0.0).expect("valid");
    assert_eq!(
        on_boundary.probability, 1.0,
        "|x| ≤ R includes the boundary"
    );
    let no_radius = collision_probability(2, 1.0, 0.0, 1.0).expect("valid");
    assert_eq!((no_radius.probability, no_radius.complement), (0.0, 1.0));
    let centred = collision_probability(2, 0.0, 2.0, 1.0).expect("valid");
    let expected = -(-2.0f64).exp_m1();
    assert!((centred.probability - expected).abs() <= 2.0 * f64::EPSILON * expected);
    assert_eq!(centred.derivative, 0.0);
}

/// Far beyond reach (|d − R|/s > √n + 37.2) the result is exactly 0 or 1
/// (the true value is below 1e-300 by Gaussian concentration) and fast.
#[test]
fn far_tails_are_exact_zeros_and_ones() {
    let near = collision_probability(2, 1000.0, 1999.0, 1.0).expect("valid");
    assert_eq!(
        (near.probability, near.complement, near.derivative),
        (1.0, 0.0, 0.0)
    );
    let far = collision_probability(3, 1e6, 1.0, 1.0).expect("valid");
    assert_eq!(
        (far.probability, far.complement, far.derivative),
        (0.0, 1.0, 0.0)
    );
}

/// Invalid inputs are errors naming the bad value, not panics or NaN.
#[test]
fn invalid_inputs_are_errors() {
    assert_eq!(
        collision_probability(0, 1.0, 1.0, 1.0),
        Err(ProbabilityError::ZeroDimension(0))
    );
    assert!(
        matches!(collision_probability(2, -1.0, 1.0, 1.0), Err(ProbabilityError::InvalidDistance(d)) if d == -1.0)
    );
    assert!(matches!(
        collision_probability(2, 1.0, f64::NAN, 1.0),
        Err(ProbabilityError::InvalidRadius(_))
    ));
    assert!(matches!(
        collision_probability(2, 1.0, 1.0, f64::INFINITY),
        Err(ProbabilityError::InvalidVariance(_))
    ));
    let message = collision_probability(2, 1.0, -3.0, 1.0)
        .expect_err("negative radius")
        .to_string();
    assert_eq!(message, "radius must be finite and >= 0, got -3");
}

/// No finite non-negative input produces NaN or infinity, and F + (1 − F)
/// = 1 to rounding, over a sweep of magnitudes from 1e-300 to 1e300 in
/// every argument and dimensions 1 to 7.
#[test]
fn results_are_always_finite_and_consistent() {
    let magnitudes = [
        0.0, 1e-300, 1e-150, 1e-20, 1e-3, 0.5, 1.0, 3.0, 40.0, 1e3, 1e5, 1e20, 1e150, 1e300,
    ];
    for n in 1..=7 {
        for &d in &magnitudes {
            for &r in &magnitudes {
                for &s2 in &magnitudes {
                    let v = collision_probability(n, d, r, s2).expect("valid input");
                    assert!(
                        v.probability.is_finite()
                            && v.complement.is_finite()
                            && v.derivative.is_finite(),
                        "n={n} d={d} R={r} s2={s2}: {v:?}"
                    );
                    assert!(
                        (0.0..=1.0).contains(&v.probability) && (0.0..=1.0).contains(&v.complement)
                    );
                    assert!(
                        (v.probability + v.complement - 1.0).abs() <= 4.0 * f64::EPSILON,
                        "n={n} d={d} R={r} s2={s2}: {v:?}"
                    );
                    assert!(v.derivative <= 0.0);
                }
            }
        }
    }
}

/// Huge but finite scales where intermediate products (d·R, (R − d)²) would
/// overflow if formed unscaled: d = R = 1e158 with s² = 1e308 (a = b = 1e4
/// standard deviations) and neighbours must still give finite, consistent
/// results, and the symmetric point F at d = R must be near ½ for n = 1
/// (large-argument form: F ≈ Φ(0) = ½ to O(1/a²)).
#[test]
fn huge_scales_do_not_overflow_intermediates() {
    for n in 1..=7 {
        for &(d, r, s2) in &[
            (1e158, 1e158, 1e308),
            (1e157, 1.2e157, 1e308),
            (3e156, 2.5e156, 1.7e308),
            (1e-140, 1.1e-140, 1e-300),
        ] {
            let v = collision_probability(n, d, r, s2).expect("valid input");
            assert!(
                v.probability.is_finite() && v.complement.is_finite() && v.derivative.is_finite(),
                "n={n} d={d} R={r} s2={s2}: {v:?}"
            );
            assert!(
                (v.probability + v.complement - 1.0).abs() <= 4.0 * f64::EPSILON,
                "n={n} d={d} R={r} s2={s2}: {v:?}"
            );
        }
    }
    let v = collision_probability(1, 1e158, 1e158, 1e308).expect("valid input");
    assert!((v.probability - 0.5).abs() < 1e-6, "{v:?}");
}
