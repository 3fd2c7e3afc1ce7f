//! Guards `pnf_core::stats`: the Clopper–Pearson interval, the regularized
//! incomplete beta function and its quantiles, `ln Γ`, and the sample
//! summaries.
//!
//! **Provenance of the reference digits.** Every reference below was
//! computed with Python 3.11 and mpmath 1.3.0 at `mp.dps = 50` (60 for the
//! binomial sums), independently of this crate:
//!
//! * incomplete beta: `mp.betainc(a, b, 0, x, regularized=True)` and
//!   `mp.betainc(a, b, x, 1, regularized=True)` (the tiny upper tail of
//!   `I_{0.9}(3, 200)` as `I_{0.1}(200, 3) = P(Bin(202, 0.1) ≥ 200)`, a
//!   three-term binomial sum, exactly `1.6462e-196`);
//! * Clopper–Pearson bounds: 300 bisection steps on `[0, 1]` of
//!   `betainc(k, n−k+1, 0, x) − α/2` (lower) and
//!   `α/2 − betainc(k+1, n−k, x, 1)` (upper); for `n = 10⁶` (where mpmath's
//!   hypergeometric series gives up) of the exact binomial sums
//!   `P(Bin(n, x) ≥ k) − α/2` and `α/2 − P(Bin(n, x) ≤ k)`; both methods
//!   agree to 20 digits on `k = 3, n = 200`;
//! * `ln Γ`: `mp.log(abs(mp.gamma(x)))`.

// The mpmath digits are kept verbatim, beyond what an f64 holds.
#![allow(clippy::excessive_precision)]

use pnf_core::stats::{
    Interval, StatsError, Summary, beta_quantile, beta_quantile_upper, clopper_pearson,
    incomplete_beta, ln_gamma, maximum, mean, minimum, sample_std,
};

fn assert_rel(actual: f64, expected: f64, tolerance: f64, what: &str) {
    let error = if expected == 0.0 {
        actual.abs()
    } else {
        ((actual - expected) / expected).abs()
    };
    assert!(
        error <= tolerance,
        "{what}: got {actual:e}, expected {expected:e} (relative error {error:e} > {tolerance:e})"
    );
}

/// (successes, trials, confidence, lower, upper), mpmath (module docs).
const CLOPPER_PEARSON: [(u64, u64, f64, f64, f64); 8] = [
    (
        3,
        200,
        0.95,
        0.0031041076215535095609,
        0.043208281917712610265,
    ),
    (0, 200, 0.95, 0.0, 0.018275340355136245102),
    (200, 200, 0.95, 0.9817246596448637549, 1.0),
    (10, 20, 0.99, 0.21774748526125433616, 0.78225251473874566384),
    (
        999,
        1000,
        0.9,
        0.9952650064245002223,
        0.99994870802109098219,
    ),
    (17, 50, 0.5, 0.28759276113329802991, 0.39709169936484861377),
    (
        5,
        1_000_000,
        0.95,
        1.6234883192411698084e-6,
        1.1668293175208818081e-5,
    ),
    (
        1,
        1_000_000,
        0.95,
        2.5317807663794177544e-8,
        5.5716306551722443319e-6,
    ),
];

#[test]
fn clopper_pearson_matches_mpmath() {
    for (k, n, c, lower, upper) in CLOPPER_PEARSON {
        let ci = clopper_pearson(k, n, c).expect("valid input");
        // The continued fraction cancels like n ε for very unbalanced shapes
        // (module docs of pnf_core::stats): 7e-12 is observed at n = 10⁶.
        let tolerance = if n > 10_000 { 5e-11 } else { 1e-12 };
        assert_rel(
            ci.lower,
            lower,
            tolerance,
            &format!("lower k={k} n={n} c={c}"),
        );
        assert_rel(
            ci.upper,
            upper,
            tolerance,
            &format!("upper k={k} n={n} c={c}"),
        );
    }
}

#[test]
fn zero_and_all_successes_have_closed_forms() {
    for n in [1u64, 2, 7, 50, 200, 10_000] {
        for c in [0.5, 0.9, 0.95, 0.999] {
            let half_alpha: f64 = 0.5 * (1.0 - c);
            // k = 0: I_x(1, n) = 1 − (1 − x)^n, so upper = 1 − (α/2)^{1/n}.
            let expected_upper = -(half_alpha.ln() / n as f64).exp_m1();
            let none = clopper_pearson(0, n, c).expect("valid input");
            assert_eq!(none.lower, 0.0);
            assert_rel(
                none.upper,
                expected_upper,
                1e-13,
                &format!("k=0 n={n} c={c}"),
            );
            // k = n: I_x(n, 1) = x^n, so lower = (α/2)^{1/n}.
            let all = clopper_pearson(n, n, c).expect("valid input");
            assert_eq!(all.upper, 1.0);
            let expected_lower = (half_alpha.ln() / n as f64).exp();
            assert_rel(
                all.lower,
                expected_lower,
                1e-13,
                &format!("k=n n={n} c={c}"),
            );
        }
    }
}

#[test]
fn single_success_has_a_closed_form_lower_bound() {
    // I_x(1, n) = 1 − (1 − x)^n = α/2 ⇒ lower = 1 − (1 − α/2)^{1/n}.
    for n in [1u64, 10, 1000] {
        let ci = clopper_pearson(1, n, 0.95).expect("valid input");
        let expected = -((0.975f64).ln() / n as f64).exp_m1();
        assert_rel(ci.lower, expected, 1e-13, &format!("k=1 n={n}"));
    }
}

fn binomial_pmf(k: u64, n: u64, p: f64) -> f64 {
    let (k, n) = (k as f64, n as f64);
    (ln_gamma(n + 1.0) - ln_gamma(k + 1.0) - ln_gamma(n - k + 1.0)
        + k * p.ln()
        + (n - k) * (-p).ln_1p())
    .exp()
}

/// Exact coverage `Σ_k P(K = k) 1[p ∈ CI(k)]`, `K ~ Bin(n, p)`.
fn coverage(n: u64, p: f64, confidence: f64) -> f64 {
    (0..=n)
        .filter(|&k| {
            clopper_pearson(k, n, confidence)
                .expect("valid input")
                .contains(p)
        })
        .map(|k| binomial_pmf(k, n, p))
        .sum()
}

#[test]
fn coverage_is_at_least_the_confidence() {
    let c = coverage(50, 0.1, 0.95);
    assert!(c >= 0.95, "coverage {c} < 0.95");
    assert!(c < 1.0);
    for n in [10u64, 37, 100] {
        for p in [0.01, 0.05, 0.3, 0.5, 0.77, 0.99] {
            for confidence in [0.8, 0.95] {
                let c = coverage(n, p, confidence);
                assert!(c >= confidence - 1e-12, "n={n} p={p}: coverage {c}");
            }
        }
    }
}

#[test]
fn intervals_are_nested_and_ordered() {
    for n in [1u64, 5, 40] {
        for k in 0..=n {
            let narrow = clopper_pearson(k, n, 0.8).expect("valid input");
            let wide = clopper_pearson(k, n, 0.99).expect("valid input");
            let rate = k as f64 / n as f64;
            assert!(0.0 <= wide.lower && wide.lower <= narrow.lower);
            assert!(narrow.lower <= rate && rate <= narrow.upper);
            assert!(narrow.upper <= wide.upper && wide.upper <= 1.0);
            assert!(narrow.width() > 0.0);
            // Symmetry: CI(n − k) = 1 − CI(k).
            let mirror = clopper_pearson(n - k, n, 0.8).expect("valid input");
            assert!((mirror.lower - (1.0 - narrow.upper)).abs() < 1e-14);
            assert!((mirror.upper - (1.0 - narrow.lower)).abs() < 1e-14);
        }
    }
}

#[test]
fn bad_inputs_are_errors() {
    assert_eq!(clopper_pearson(0, 0, 0.95), Err(StatsError::NoTrials));
    assert_eq!(
        clopper_pearson(4, 3, 0.95),
        Err(StatsError::SuccessesExceedTrials {
            successes: 4,
            trials: 3
        })
    );
    for c in [0.0, 1.0, -0.5, 1.5, f64::NAN, f64::INFINITY] {
        let error = clopper_pearson(1, 3, c).expect_err("must fail");
        assert!(
            matches!(
                error,
                StatsError::InvalidArgument {
                    name: "confidence",
                    ..
                }
            ),
            "{c}: {error}"
        );
        assert!(error.to_string().contains("confidence"));
    }
    assert!(incomplete_beta(1.5, 1.0, 1.0).is_err());
    assert!(incomplete_beta(f64::NAN, 1.0, 1.0).is_err());
    assert!(incomplete_beta(0.5, 0.0, 1.0).is_err());
    assert!(incomplete_beta(0.5, 1.0, f64::INFINITY).is_err());
    assert!(beta_quantile(-0.1, 1.0, 1.0).is_err());
    assert!(beta_quantile_upper(0.5, -1.0, 1.0).is_err());
}

/// (x, a, b, I_x(a, b), 1 − I_x(a, b)), mpmath (module docs).
const INCOMPLETE_BETA: [(f64, f64, f64, f64, f64); 7] = [
    (0.3, 2.5, 7.25, 0.6604822735819072483, 0.3395177264180927517),
    (
        0.999,
        0.5,
        0.5,
        0.97986495836662250903,
        0.020135041633377490972,
    ),
    (0.001, 10.0, 10.0, 9.1624945379266265096e-26, 1.0),
    (
        0.5,
        1000.0,
        1005.0,
        0.54446427492246644573,
        0.45553572507753355427,
    ),
    (0.9, 3.0, 200.0, 1.0, 1.6462e-196),
    (
        1e-5,
        0.25,
        4.0,
        0.085668672247205318865,
        0.91433132775279468113,
    ),
    (
        0.51,
        2000.0,
        2000.0,
        0.89705690166477086301,
        0.10294309833522913699,
    ),
];

#[test]
fn incomplete_beta_matches_mpmath_in_both_tails() {
    for (x, a, b, value, complement) in INCOMPLETE_BETA {
        let cdf = incomplete_beta(x, a, b).expect("valid input");
        let what = format!("I_{x}({a}, {b})");
        assert_rel(cdf.value, value, 1e-13, &what);
        // x = 0.9 is 0.9000000000000000222 in binary; 1 − x enters the tail
        // to the power 200, hence the looser bound there.
        assert_rel(cdf.complement, complement, 1e-12, &format!("1 − {what}"));
        // Symmetry I_x(a, b) = 1 − I_{1−x}(b, a), evaluated independently.
        // `1 − x` is rounded (by up to 1.1e-16 absolute, 1e-11 relative to
        // x = 1e-5), which the tails feel in proportion to their exponents.
        let mirror = incomplete_beta(1.0 - x, b, a).expect("valid input");
        assert_rel(
            mirror.complement,
            cdf.value,
            1e-10,
            &format!("mirror {what}"),
        );
    }
}

#[test]
fn incomplete_beta_special_cases() {
    for x in [0.0, 1e-300, 0.1, 0.5, 0.75, 1.0] {
        let uniform = incomplete_beta(x, 1.0, 1.0).expect("valid input");
        // exp of a prefactor exponent near 690 (x = 1e-300) costs ~1e-13.
        assert_rel(uniform.value, x, 2e-13, &format!("uniform at {x}"));
        // I_x(a, 1) = x^a.
        let power = incomplete_beta(x, 3.5, 1.0).expect("valid input");
        assert_rel(power.value, x.powf(3.5), 1e-14, &format!("x^3.5 at {x}"));
    }
    let zero = incomplete_beta(0.0, 2.0, 3.0).expect("valid input");
    assert_eq!((zero.value, zero.complement), (0.0, 1.0));
    let one = incomplete_beta(1.0, 2.0, 3.0).expect("valid input");
    assert_eq!((one.value, one.complement), (1.0, 0.0));
}

#[test]
fn beta_quantiles_match_mpmath_and_invert_the_cdf() {
    // (p, a, b, x) with I_x(a, b) = p, mpmath bisection.
    let cases = [
        (0.025, 2.5, 7.25, 0.050814205495634480156),
        (1e-10, 3.0, 4.0, 0.00017101953023986428571),
        (0.5, 0.5, 0.5, 0.5),
    ];
    for (p, a, b, x) in cases {
        assert_rel(
            beta_quantile(p, a, b).expect("valid input"),
            x,
            1e-12,
            &format!("q({p}; {a}, {b})"),
        );
        assert_rel(
            beta_quantile_upper(p, b, a).expect("valid input"),
            1.0 - x,
            1e-12,
            &format!("upper q({p}; {b}, {a})"),
        );
    }
    for (p, a, b) in [(0.3, 7.0, 2.0), (1e-30, 2.0, 50.0), (0.999, 0.7, 3.0)] {
        let x = beta_quantile(p, a, b).expect("valid input");
        assert_rel(
            incomplete_beta(x, a, b).expect("valid input").value,
            p,
            1e-12,
            "round trip",
        );
        let y = beta_quantile_upper(p, a, b).expect("valid input");
        assert_rel(
            incomplete_beta(y, a, b).expect("valid input").complement,
            p,
            1e-12,
            "upper round trip",
        );
    }
    assert_eq!(beta_quantile(0.0, 2.0, 2.0).expect("valid input"), 0.0);
    assert_eq!(beta_quantile(1.0, 2.0, 2.0).expect("valid input"), 1.0);
    assert_eq!(
        beta_quantile_upper(0.0, 2.0, 2.0).expect("valid input"),
        1.0
    );
    assert_eq!(
        beta_quantile_upper(1.0, 2.0, 2.0).expect("valid input"),
        0.0
    );
}

#[test]
fn ln_gamma_matches_mpmath() {
    // (x, ln |Γ(x)|), mpmath; absolute tolerance where the value is near 0.
    let cases = [
        (0.5, 0.57236494292470008707),
        (1e-8, 18.420680738180208905),
        (3.7, 1.4280723266653879219),
        (100.25, 360.28455963776423497),
        (1_000_000.5, 12815511.476902765642),
        (0.1, 2.2527126517342059599),
        (-2.5, -0.056243716497674050673),
    ];
    for (x, expected) in cases {
        let got = ln_gamma(x);
        let error = (got - expected).abs() / expected.abs().max(1.0);
        assert!(error < 2e-15, "ln_gamma({x}) = {got}, expected {expected}");
    }
    assert!(ln_gamma(1.0).abs().max(ln_gamma(2.0).abs()) < 1e-15);
    for n in 1..=30u32 {
        let factorial: f64 = (1..n).map(f64::from).product();
        let expected = factorial.ln();
        assert!(
            (ln_gamma(f64::from(n)) - expected).abs() <= 4e-15 * expected.max(1.0),
            "ln Γ({n})"
        );
    }
    assert_eq!(ln_gamma(0.0), f64::INFINITY);
    assert_eq!(ln_gamma(-3.0), f64::INFINITY);
    assert!(ln_gamma(f64::NAN).is_nan());
}

#[test]
fn summaries() {
    assert_eq!(Summary::of(&[]), None);
    assert_eq!(
        (mean(&[]), sample_std(&[]), minimum(&[]), maximum(&[])),
        (None, None, None, None)
    );
    let one = Summary::of(&[4.5]).expect("valid input");
    assert_eq!(
        (one.count, one.mean, one.std, one.min, one.max),
        (1, 4.5, None, 4.5, 4.5)
    );

    let values = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
    let s = Summary::of(&values).expect("valid input");
    assert_eq!((s.count, s.mean, s.min, s.max), (8, 5.0, 2.0, 9.0));
    // Σ (x − 5)² = 32, divided by n − 1 = 7.
    assert!((s.std.expect("valid input") - (32.0f64 / 7.0).sqrt()).abs() < 1e-15);

    // A large common offset does not cost the deviation its digits.
    let shifted: Vec<f64> = values.iter().map(|v| v + 1e9).collect();
    let t = Summary::of(&shifted).expect("valid input");
    assert!((t.mean - (5.0 + 1e9)).abs() < 1e-6);
    assert!((t.std.expect("valid input") - (32.0f64 / 7.0).sqrt()).abs() < 1e-6);

    let with_nan = [1.0, f64::NAN, 3.0];
    let n = Summary::of(&with_nan).expect("valid input");
    assert!(
        n.mean.is_nan() && n.std.expect("valid input").is_nan() && n.min.is_nan() && n.max.is_nan()
    );
    assert!(minimum(&[f64::NAN, 1.0]).expect("valid input").is_nan());
    assert!(maximum(&[1.0, f64::NAN]).expect("valid input").is_nan());
}

#[test]
fn interval_helpers() {
    let i = Interval {
        lower: 0.25,
        upper: 0.5,
    };
    assert!(i.contains(0.25) && i.contains(0.5) && !i.contains(0.51));
    assert_eq!(i.width(), 0.25);
}
