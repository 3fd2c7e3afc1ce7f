//! Statistics for trial outcomes: the exact (Clopper–Pearson) binomial
//! confidence interval of a failure or success rate, and [`Summary`]
//! statistics (mean, sample standard deviation, min, max) of a sample such
//! as path lengths.
//!
//! **Clopper–Pearson.** For `k` successes in `n` trials and confidence
//! `c = 1 − α` the interval is
//!
//! ```text
//! lower = B⁻¹(α/2;     k,     n − k + 1)   (0 when k = 0),
//! upper = B⁻¹(1 − α/2; k + 1, n − k)       (1 when k = n),
//! ```
//!
//! `B⁻¹(p; a, b)` the quantile of the Beta(a, b) distribution, i.e. the
//! root `x` of `I_x(a, b) = p`. It is *exact* in the sense that its coverage
//! is at least `c` for every true rate (conservative, never below).
//!
//! **Regularized incomplete beta** ([`incomplete_beta`]).
//! `I_x(a, b) = (x^a (1 − x)^b / (a B(a, b))) · CF`, with `CF` the classical
//! continued fraction (DLMF 8.17.22) evaluated by the modified Lentz method.
//! It converges fast for `x < (a + 1)/(a + b + 2)`; above that the symmetry
//! `I_x(a, b) = 1 − I_{1−x}(b, a)` is used. The quantity computed by the
//! fraction is returned as is and the other one as its complement, so both
//! the lower tail `I` and the upper tail `1 − I` keep their relative accuracy
//! where they are small (e.g. `1e-196`). The prefactor is evaluated in
//! Loader's saddle-point form
//!
//! ```text
//! x^a (1 − x)^b / B(a, b) = √(a b / (2π (a + b)))
//!     · exp(δ(a + b) − δ(a) − δ(b) − D(a, (a + b) x) − D(b, (a + b)(1 − x))),
//! ```
//!
//! with `δ(z) = ln Γ(z + 1) − (z + ½) ln z + z − ½ ln 2π` (the error of
//! Stirling's formula: exact at half-integers up to 30, its series for
//! `z ≥ 15`, Lanczos' `ln Γ` below) and the deviance
//! `D(x, m) = x ln(x/m) + m − x` (computed without cancellation) — the same
//! [`stirling_error`] and [`deviance_with_difference`] (from
//! `probability::special`) that the collision probability uses — so that
//! `n` of millions does not cost the digits that the naive
//! `ln Γ(a + b) − ln Γ(a) − ln Γ(b) + a ln x + b ln(1 − x)` loses.
//!
//! **Quantiles** ([`beta_quantile`], [`beta_quantile_upper`]): a bracketed
//! Brent root on `[0, 1]` of `I_x − p` (or `q − (1 − I_x)` for an upper-tail
//! probability `q`), until the root is known to within `2 ε |x|`; the bracket is the
//! whole interval because `I_x` increases from 0 to 1.
//!
//! **Accuracy** (checked against mpmath at 50 digits in `tests/stats.rs`):
//! [`ln_gamma`] to about `1e-15` absolute below 15 and `1e-15` relative above;
//! [`incomplete_beta`] to about `1e-13` relative in either tail for
//! `0.25 ≤ a, b` and `a + b ≤ 10⁴`, and the interval bounds to about `1e-12`
//! relative there. For very unbalanced shapes (`a ≪ b` with `x` small, or
//! the mirror case) the continued fraction itself cancels like `(a + b) ε`:
//! `7e-12` relative is observed for `k = 1, n = 10⁶`. The
//! confidence enters through `α = 1 − c`, so `c` within `1e-10` of 1 keeps
//! only about six digits of `α`.

use crate::probability::special::{
    HALF_LN_TAU, STIRLING_SERIES_FROM, deviance_with_difference, lanczos_ln_gamma, stirling_error,
    stirling_series,
};
use thiserror::Error;

mod summary;

pub use summary::{Summary, maximum, mean, minimum, sample_std};

/// A closed interval `[lower, upper]` of probabilities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// Lower end, in `[0, 1]`.
    pub lower: f64,
    /// Upper end, in `[lower, 1]`.
    pub upper: f64,
}

impl Interval {
    /// Whether `lower ≤ p ≤ upper`.
    pub fn contains(&self, p: f64) -> bool {
        self.lower <= p && p <= self.upper
    }

    /// `upper − lower`.
    pub fn width(&self) -> f64 {
        self.upper - self.lower
    }
}

/// Why a statistic could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum StatsError {
    /// A binomial interval needs at least one trial.
    #[error("trials must be at least 1, got 0")]
    NoTrials,
    /// More successes than trials.
    #[error("successes ({successes}) must not exceed trials ({trials})")]
    SuccessesExceedTrials {
        /// The successes given.
        successes: u64,
        /// The trials given.
        trials: u64,
    },
    /// An argument is out of its domain.
    #[error("{name} must be {requirement}, got {value}")]
    InvalidArgument {
        /// The argument, e.g. `confidence`.
        name: &'static str,
        /// What it must satisfy, e.g. `in (0, 1)`.
        requirement: &'static str,
        /// The value received.
        value: f64,
    },
    /// An iteration did not converge (not observed for valid inputs).
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

/// The exact (Clopper–Pearson) confidence interval for a binomial rate from
/// `successes` out of `trials` at `confidence` (e.g. `0.95`); module docs
/// for the formula. `lower = 0` exactly when `successes = 0` and `upper = 1`
/// exactly when `successes = trials`.
///
/// Fails if `trials = 0`, `successes > trials` or `confidence` is not in
/// `(0, 1)`.
///
/// ```
/// use pnf_core::stats::clopper_pearson;
/// let ci = clopper_pearson(3, 200, 0.95).unwrap();
/// assert!(ci.lower < 3.0 / 200.0 && 3.0 / 200.0 < ci.upper);
/// assert!((ci.upper - 0.0432082819177126).abs() < 1e-12);
/// ```
pub fn clopper_pearson(
    successes: u64,
    trials: u64,
    confidence: f64,
) -> Result<Interval, StatsError> {
    if trials == 0 {
        return Err(StatsError::NoTrials);
    }
    if successes > trials {
        return Err(StatsError::SuccessesExceedTrials { successes, trials });
    }
    if !(confidence.is_finite() && confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::InvalidArgument {
            name: "confidence",
            requirement: "in (0, 1)",
            value: confidence,
        });
    }
    let half_alpha = 0.5 * (1.0 - confidence);
    let k = successes as f64;
    let n = trials as f64;
    let lower = if successes == 0 {
        0.0
    } else {
        beta_quantile(half_alpha, k, n - k + 1.0)?
    };
    let upper = if successes == trials {
        1.0
    } else {
        beta_quantile_upper(half_alpha, k + 1.0, n - k)?
    };
    Ok(Interval { lower, upper })
}

/// Both tails of the Beta distribution function at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BetaCdf {
    /// `I_x(a, b)`, the lower tail.
    pub value: f64,
    /// `1 − I_x(a, b) = I_{1−x}(b, a)`, the upper tail, computed directly
    /// where it is the small one.
    pub complement: f64,
}

/// The regularized incomplete beta function `I_x(a, b)` and its complement
/// (module docs for the method). `x` must be in `[0, 1]`; `a` and `b` must
/// be finite and `> 0`.
///
/// ```
/// use pnf_core::stats::incomplete_beta;
/// // I_x(1, 1) = x (the uniform distribution).
/// let cdf = incomplete_beta(0.25, 1.0, 1.0).unwrap();
/// assert!((cdf.value - 0.25).abs() < 1e-15 && (cdf.complement - 0.75).abs() < 1e-15);
/// ```
pub fn incomplete_beta(x: f64, a: f64, b: f64) -> Result<BetaCdf, StatsError> {
    check_shape(a, b)?;
    if !(0.0..=1.0).contains(&x) {
        return Err(StatsError::InvalidArgument {
            name: "x",
            requirement: "in [0, 1]",
            value: x,
        });
    }
    beta_cdf(x, a, b)
}

/// The quantile `x` of the Beta(a, b) distribution with lower-tail
/// probability `p`: `I_x(a, b) = p`, `p ∈ [0, 1]` (`p = 0` gives 0, `p = 1`
/// gives 1). Fails on bad arguments or if the root does not converge (not
/// observed).
pub fn beta_quantile(p: f64, a: f64, b: f64) -> Result<f64, StatsError> {
    check_shape(a, b)?;
    check_probability("p", p)?;
    if p == 0.0 {
        return Ok(0.0);
    }
    if p == 1.0 {
        return Ok(1.0);
    }
    solve_increasing(|x| Ok(beta_cdf(x, a, b)?.value - p), -p)
}

/// The quantile `x` of the Beta(a, b) distribution with *upper*-tail
/// probability `q`: `1 − I_x(a, b) = q`, solved on the directly computed
/// complement so that tiny `q` keep their accuracy. `q = 0` gives 1, `q = 1`
/// gives 0. Fails like [`beta_quantile`].
pub fn beta_quantile_upper(q: f64, a: f64, b: f64) -> Result<f64, StatsError> {
    check_shape(a, b)?;
    check_probability("q", q)?;
    if q == 0.0 {
        return Ok(1.0);
    }
    if q == 1.0 {
        return Ok(0.0);
    }
    solve_increasing(|x| Ok(q - beta_cdf(x, a, b)?.complement), q - 1.0)
}

/// `ln |Γ(x)|` for real `x` (`+∞` at the poles `0, −1, −2, …`, NaN for NaN).
///
/// Lanczos (`g = 7`, nine coefficients) for `0.5 ≤ x < 15`, accurate to
/// about `1e-15` absolute; Stirling's series (through `x⁻⁹`) for `x ≥ 15`,
/// accurate to about `1e-15` relative; the reflection formula
/// `ln |Γ(x)| = ln(π / |sin πx|) − ln |Γ(1 − x)|` below `0.5`.
///
/// ```
/// use pnf_core::stats::ln_gamma;
/// assert!((ln_gamma(0.5) - 0.5 * std::f64::consts::PI.ln()).abs() < 1e-15);
/// assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-13);
/// ```
pub fn ln_gamma(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x == f64::INFINITY {
        return f64::INFINITY;
    }
    if x < 0.5 {
        if x == x.floor() {
            return f64::INFINITY;
        }
        // sin(πx) computed on the reduced argument to keep its accuracy.
        let sine = sin_pi(x).abs();
        return (std::f64::consts::PI / sine).ln() - ln_gamma(1.0 - x);
    }
    if x >= STIRLING_SERIES_FROM {
        return (x - 0.5) * x.ln() - x + HALF_LN_TAU + stirling_series(x);
    }
    lanczos_ln_gamma(x)
}

// ---------------------------------------------------------------------------
// Internals.

/// `sin(πx)` with the argument reduced to `[−½, ½]` first.
fn sin_pi(x: f64) -> f64 {
    let nearest = x.round();
    let r = x - nearest; // exact, |r| ≤ ½
    let s = (std::f64::consts::PI * r).sin();
    if nearest.rem_euclid(2.0) == 0.0 {
        s
    } else {
        -s
    }
}

fn check_shape(a: f64, b: f64) -> Result<(), StatsError> {
    for (name, value) in [("a", a), ("b", b)] {
        if !(value.is_finite() && value > 0.0) {
            return Err(StatsError::InvalidArgument {
                name,
                requirement: "finite and > 0",
                value,
            });
        }
    }
    Ok(())
}

fn check_probability(name: &'static str, p: f64) -> Result<(), StatsError> {
    if (0.0..=1.0).contains(&p) {
        Ok(())
    } else {
        Err(StatsError::InvalidArgument {
            name,
            requirement: "in [0, 1]",
            value: p,
        })
    }
}

/// `x^a y^b / (a B(a, b))` with `y = 1 − x`, both `> 0`, and
/// `diff_a = a − (a + b) x` (= `(a + b) y − b`) supplied by the caller from
/// whichever of `x`, `y` is exact, so that a huge `b` does not turn the
/// rounding of `y = 1 − x` into a relative error `b ε` (module docs).
fn beta_prefactor(a: f64, b: f64, x: f64, y: f64, diff_a: f64) -> f64 {
    let n = a + b;
    let exponent = stirling_error(n)
        - stirling_error(a)
        - stirling_error(b)
        - deviance_with_difference(a, n * x, diff_a)
        - deviance_with_difference(b, n * y, -diff_a);
    (a * b / (std::f64::consts::TAU * n)).sqrt() * exponent.exp() / a
}

/// The continued fraction of `I_x(a, b)` relative to [`beta_prefactor`]
/// (Numerical Recipes' `betacf`, modified Lentz).
fn beta_fraction(a: f64, b: f64, x: f64) -> Result<f64, StatsError> {
    const TINY: f64 = 1e-300;
    let clamp = |v: f64| if v.abs() < TINY { TINY } else { v };
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 / clamp(1.0 - qab * x / qap);
    let mut h = d;
    // O(√max(a, b)) steps are needed in the worst case.
    let limit = 1_000.0 + 20.0 * a.max(b).sqrt();
    let limit = if limit < 1e8 {
        limit as u64
    } else {
        100_000_000
    };
    for m in 1..=limit {
        let m = m as f64;
        let m2 = 2.0 * m;
        let even = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / clamp(1.0 + even * d);
        c = clamp(1.0 + even / c);
        h *= d * c;
        let odd = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / clamp(1.0 + odd * d);
        c = clamp(1.0 + odd / c);
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() <= 1e-16 {
            return Ok(h);
        }
    }
    Err(StatsError::NoConvergence(
        "incomplete beta continued fraction",
    ))
}

/// [`incomplete_beta`] without argument checks.
fn beta_cdf(x: f64, a: f64, b: f64) -> Result<BetaCdf, StatsError> {
    if x <= 0.0 {
        return Ok(BetaCdf {
            value: 0.0,
            complement: 1.0,
        });
    }
    if x >= 1.0 {
        return Ok(BetaCdf {
            value: 1.0,
            complement: 0.0,
        });
    }
    let y = 1.0 - x;
    let n = a + b;
    // y = 1 − x is exact for x ≥ ½ (Sterbenz); below, x is the exact one.
    let diff_a = if x <= 0.5 { a - n * x } else { n * y - b };
    if x < (a + 1.0) / (n + 2.0) {
        let value = (beta_prefactor(a, b, x, y, diff_a) * beta_fraction(a, b, x)?).min(1.0);
        Ok(BetaCdf {
            value,
            complement: 1.0 - value,
        })
    } else {
        let complement = (beta_prefactor(b, a, y, x, -diff_a) * beta_fraction(b, a, y)?).min(1.0);
        Ok(BetaCdf {
            value: 1.0 - complement,
            complement,
        })
    }
}

/// Root in `(0, 1)` of an increasing `f` with `f(0) = f0 < 0 < f(1)` (Brent).
fn solve_increasing(
    f: impl Fn(f64) -> Result<f64, StatsError>,
    f0: f64,
) -> Result<f64, StatsError> {
    let f1 = f(1.0)?;
    crate::roots::brent(f, 0.0, 1.0, f0, f1, |failure| match failure {
        crate::roots::RootFailure::NoSignChange => {
            StatsError::NoConvergence("beta quantile bracket")
        }
        crate::roots::RootFailure::NoConvergence => StatsError::NoConvergence("beta quantile root"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const STIRLING_FROM: f64 = STIRLING_SERIES_FROM;

    #[test]
    fn stirling_error_is_continuous_at_the_switch() {
        let below = lanczos_ln_gamma(STIRLING_FROM + 1.0)
            - (STIRLING_FROM + 0.5) * STIRLING_FROM.ln()
            + STIRLING_FROM
            - HALF_LN_TAU;
        assert!((below - stirling_series(STIRLING_FROM)).abs() < 1e-14);
    }

    #[test]
    fn lanczos_and_stirling_agree_at_the_switch() {
        let x = STIRLING_FROM;
        let stirling = (x - 0.5) * x.ln() - x + HALF_LN_TAU + stirling_series(x);
        assert!((lanczos_ln_gamma(x) - stirling).abs() < 1e-13 * stirling);
    }

    #[test]
    fn sin_pi_is_exact_at_half_integers() {
        assert_eq!(sin_pi(0.5), 1.0);
        assert_eq!(sin_pi(-0.5), -1.0);
        assert_eq!(sin_pi(1.5), -1.0);
        assert_eq!(sin_pi(2.0), 0.0);
    }
}
