//! Collision probability between a ball and a Gaussian-distributed point.
//!
//! `F_n(d; R, s²) = P(|X| ≤ R)` for `X ~ N(g, s² I_n)` with `|g| = d`: the
//! probability that a robot whose centre offset to an obstacle is Gaussian
//! (mean distance `d`, per-axis variance `s² = σ_r² + σ_i²`) lies within the
//! combined radius `R = r_r + r_i`. It is the noncentral chi-square CDF with
//! `n` degrees of freedom and noncentrality `d²/s²` at `R²/s²`.
//!
//! [`collision_probability`] returns, from one evaluation, `F`, its
//! complement `1 − F` computed *directly* (never as `1 − F` where `F ≈ 1`)
//! and the exact derivative `∂F/∂d = −(d/s²) Σ_j p_j t_j` (docs/math.md
//! §2.3; the paper's Eq. grad_p_tot is not this derivative, §7.1). Accuracy: relative error
//! within `max(1e-13, 8·eps·cond)` of the 50-digit reference table and of a
//! 420-digit table where the methods below meet, tails included (see
//! `tests/reference_table.rs`).
//!
//! Methods, with `a = d/s`, `b = R/s` and each tried only where it is
//! accurate, else the next:
//! 1. n = 3: the closed form from Mills ratios (`sphere`), guarded against
//!    cancellation;
//! 2. n = 2: the Neumann series of the Marcum Q function with Miller's
//!    recurrence (`neumann`) for `ab < 18`, and in the tails up to `ab = 64`;
//! 3. `ab ≥ 18`, `n ≤ 8`: the large-ab expansion (`asymptotic`, Gil, Segura and
//!    Temme 2014), about a dozen terms;
//! 4. otherwise the Poisson-mixture series summed from its peak in positive
//!    terms (`small_peak` for peak index ≤ 16, `series` beyond).
//!
//! Each is checked against the general series where their domains overlap
//! (`cross_checks`), and all against the reference tables.
//!
//! ```
//! use pnf_core::probability::collision_probability;
//! // A robot 5 units from an obstacle centre, combined radius 3, s² = 4 (2-D).
//! let value = collision_probability(2, 5.0, 3.0, 4.0).unwrap();
//! assert!((value.probability + value.complement - 1.0).abs() < 1e-15);
//! assert!(value.derivative < 0.0); // moving away lowers the probability
//! ```

mod asymptotic;
mod covariance;
mod covariance_contour;
mod covariance_fast;
#[cfg(test)]
mod cross_checks;
mod lanes;
mod neumann;
mod series;
mod small_peak;
pub mod special;
mod sphere;

pub use covariance::{
    CovarianceError, CovarianceProbability, collision_probability_cov2,
    collision_probability_cov2_adaptive, collision_probability_cov3,
    collision_probability_cov3_adaptive,
};
use special::normal_cdf_pair;
use thiserror::Error;

/// `F`, `1 − F` and `∂F/∂d` at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollisionProbability {
    /// `F = P(|X| ≤ R)`, in `[0, 1]`.
    pub probability: f64,
    /// `1 − F`, computed directly where it is the smaller of the two.
    pub complement: f64,
    /// `∂F/∂d`, always `≤ 0` (zero at `d = 0`).
    pub derivative: f64,
}

/// Why a collision probability could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ProbabilityError {
    /// The dimension must be at least 1.
    #[error("dimension must be at least 1, got {0}")]
    ZeroDimension(u32),
    /// The distance must be finite and non-negative.
    #[error("distance must be finite and >= 0, got {0}")]
    InvalidDistance(f64),
    /// The radius must be finite and non-negative.
    #[error("radius must be finite and >= 0, got {0}")]
    InvalidRadius(f64),
    /// The variance must be finite and non-negative.
    #[error("variance must be finite and >= 0, got {0}")]
    InvalidVariance(f64),
    /// The series did not converge (not observed for valid inputs; reported
    /// rather than returning a wrong number).
    #[error(
        "collision-probability series did not converge (dimension {dimension}, d/s = {scaled_distance}, R/s = {scaled_radius})"
    )]
    NoConvergence {
        /// Dimension of the evaluation.
        dimension: u32,
        /// `d/s`.
        scaled_distance: f64,
        /// `R/s`.
        scaled_radius: f64,
    },
    /// Outside the accepted domain: for dimensions other than 1, 2 and 3,
    /// `d/s` or `R/s` above the limit (within the distribution's bulk, where
    /// no method here is accurate; see [`collision_probability`]).
    #[error(
        "collision probability outside the accepted domain: dimension {dimension} with d/s = {scaled_distance} or R/s = {scaled_radius} above {limit} (accepted for dimensions 1, 2 and 3, or dimensions up to 8 where the expansion applies)"
    )]
    OutOfDomain {
        /// Dimension of the evaluation.
        dimension: u32,
        /// `d/s`.
        scaled_distance: f64,
        /// `R/s`.
        scaled_radius: f64,
        /// The limit exceeded ([`LARGE_ARGUMENT`]).
        limit: f64,
    },
}

/// Scaled distance or radius above which the large-argument approximation
/// replaces the exact series (the series would need ~10⁵ terms beyond it).
pub const LARGE_ARGUMENT: f64 = 1.0e4;

/// `√(2·ln(1e300))`: a chi variable exceeds its mean (≤ √n) by more than
/// this with probability below 1e-300.
const FAR_TAIL: f64 = 37.2;

/// `F_n(d; R, s²)`, `1 − F_n` and `∂F_n/∂d` for dimension `n ≥ 1`.
///
/// Inputs must be finite and non-negative, else an error (never a panic).
/// Defined results at the edges:
/// * `s² = 0` (no uncertainty): the indicator `F = 1` if `d ≤ R` else `0`,
///   with derivative `0` (the true derivative is a Dirac delta at `d = R`);
/// * `R = 0`: `F = 0`, `1 − F = 1`, derivative `0`;
/// * `d = 0`: the central chi-square CDF, derivative exactly `0`;
/// * `|d − R|/s > √n + 37.2` (and, for `n > 8`, `R/s` more than 37.2 below
///   `√(n + (d/s)² − 1)` or above `√(n + 2 + (d/s)²)`): `F` (or `1 − F`) is
///   below 1e-300 by Gaussian concentration and is returned as exactly 0;
///   the derivative too, unless `d/s²` is large enough to make it
///   representable (tiny `s`): then it is computed in logarithms (for
///   `n ≤ 1000` and `d/s, R/s ≤ 10⁴`; beyond, returned as 0);
/// * `d/s` or `R/s` above [`LARGE_ARGUMENT`]: accepted for `n = 1`, 2, 3
///   (exact closed forms for 1 and 3, the large-ab expansion for 2) and for
///   `n ≤ 8` where the expansion applies or one side is below 1e-300, all
///   within the same tolerance; otherwise (`n ≥ 9` inside the bulk)
///   [`ProbabilityError::OutOfDomain`] naming the limit.
///
/// Every dimension `n ≥ 1` is accepted (tested to 10⁷ against references and
/// 10⁸ for consistency). Results are never NaN or infinite for valid inputs
/// (an error instead); values below about `1e-308` underflow to zero.
pub fn collision_probability(
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
) -> Result<CollisionProbability, ProbabilityError> {
    let value = evaluate(dimension, distance, radius, variance)?;
    if value.probability.is_nan() || value.complement.is_nan() || value.derivative.is_nan() {
        // Not observed on any tested input; an error rather than a NaN.
        let s = variance.sqrt();
        return Err(ProbabilityError::NoConvergence {
            dimension,
            scaled_distance: distance / s,
            scaled_radius: radius / s,
        });
    }
    // Every method forms ∂F/∂d = −(d/s²) G from G, which underflows below
    // ~2e-308 while the product can still exceed 1e-300 when d/s² is huge
    // (a tiny s): redo G with ln(d/s²) folded into its scale.
    if distance > GRADIENT_RESCUE_FACTOR * variance
        && -value.derivative < 2.3e-308 * (distance / variance)
    {
        return Ok(rescue_gradient(
            dimension, distance, radius, variance, value,
        ));
    }
    Ok(value)
}

/// `d/s²` above which an underflowed `G` may hide a representable
/// `∂F/∂d` (`2.3e-308 · d/s² > 1e-300`).
const GRADIENT_RESCUE_FACTOR: f64 = 4.4e7;

/// [`collision_probability`]'s `value` with `∂F/∂d` recomputed in
/// logarithms (`F`, `1 − F` kept); unchanged where that is out of reach.
#[cold]
fn rescue_gradient(
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
    value: CollisionProbability,
) -> CollisionProbability {
    let s = variance.sqrt();
    let (a, b) = (distance / s, radius / s);
    let inside = b > a;
    match far_tail_gradient(
        dimension,
        distance,
        variance,
        a,
        b,
        (inside, f64::NEG_INFINITY),
    ) {
        Some(far) => CollisionProbability {
            derivative: far.derivative,
            ..value
        },
        None => value,
    }
}

fn evaluate(
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
) -> Result<CollisionProbability, ProbabilityError> {
    if dimension == 0 {
        return Err(ProbabilityError::ZeroDimension(dimension));
    }
    if !(distance.is_finite() && distance >= 0.0) {
        return Err(ProbabilityError::InvalidDistance(distance));
    }
    if !(radius.is_finite() && radius >= 0.0) {
        return Err(ProbabilityError::InvalidRadius(radius));
    }
    if !(variance.is_finite() && variance >= 0.0) {
        return Err(ProbabilityError::InvalidVariance(variance));
    }
    if radius == 0.0 {
        return Ok(CollisionProbability {
            probability: 0.0,
            complement: 1.0,
            derivative: 0.0,
        });
    }
    if variance == 0.0 {
        return Ok(deterministic(distance, radius));
    }
    let std_dev = variance.sqrt();
    let scaled_distance = distance / std_dev;
    let scaled_radius = radius / std_dev;
    // Rigorous shortcuts far from the boundary: |X − g| is a chi variable
    // with E ≤ √n, and Gaussian concentration gives P(|X − g| ≥ t) ≤
    // e^{−(t−√n)²/2}, below 1e-300 once t − √n > 37.2. Then F (or 1 − F)
    // and ∂F/∂d are below 1e-300 and are returned as 0.
    let reach = match dimension {
        1 => 1.0,
        2 => std::f64::consts::SQRT_2,
        3 => 1.732_050_807_568_877_2,
        _ => (dimension as f64).sqrt(),
    } + FAR_TAIL;
    let gap = (scaled_distance - scaled_radius).abs();
    // (inside, t): F or 1 − F below e^{−t²/2}, and G ≤ e^{−t²/2} as well.
    let far = if gap > reach {
        Some((
            scaled_radius > scaled_distance,
            gap - (dimension as f64 + 2.0).sqrt(),
        ))
    } else if dimension > MAX_EXPANSION_DIMENSION {
        bulk_far_tail(dimension, scaled_distance, scaled_radius)
    } else {
        None
    };
    if let Some((inside, excess)) = far {
        // ∂F/∂d = −(d/s²) G with G ≤ min(F, 1 − F_{n+2}) ≤ e^{−t²/2}: with a
        // tiny s, d/s² can lift it above 1e-300; then it is summed in
        // logarithms (F itself stays below 1e-300).
        if let Some(value) = far_tail_gradient(
            dimension,
            distance,
            variance,
            scaled_distance,
            scaled_radius,
            (inside, excess),
        ) {
            return Ok(value);
        }
        return Ok(CollisionProbability {
            probability: if inside { 1.0 } else { 0.0 },
            complement: if inside { 0.0 } else { 1.0 },
            derivative: 0.0,
        });
    }
    if scaled_distance > LARGE_ARGUMENT || scaled_radius > LARGE_ARGUMENT {
        if !(scaled_distance.is_finite() && scaled_radius.is_finite()) {
            return Ok(deterministic(distance, radius));
        }
        return beyond_large_argument(
            dimension,
            distance,
            radius,
            variance,
            std_dev,
            scaled_distance,
            scaled_radius,
        );
    }
    if dimension == 3 {
        if let Some(unit) = sphere::sphere_closed_form(scaled_distance, scaled_radius) {
            return Ok(CollisionProbability {
                derivative: unit.derivative / std_dev,
                ..unit
            });
        }
    }
    if dimension == 2 {
        if let Some(sums) =
            neumann::neumann_series(distance, radius, variance, scaled_distance, scaled_radius)
        {
            return Ok(sums.into_result(distance / variance));
        }
    }
    if dimension <= MAX_EXPANSION_DIMENSION {
        if let Some(sums) = asymptotic::large_xi_expansion(
            dimension,
            distance,
            radius,
            variance,
            scaled_distance,
            scaled_radius,
        ) {
            return Ok(sums.into_result(distance / variance));
        }
    }
    // μ = d²/(2s²), y = R²/(2s²); from the scaled a, b only where d² or R²
    // would overflow (the unscaled form rounds once less).
    let half_square_over_variance = |length: f64, scaled: f64| {
        if length < 1e150 {
            0.5 * (length * length) / variance
        } else {
            0.5 * scaled * scaled
        }
    };
    let mu = half_square_over_variance(distance, scaled_distance);
    let y = half_square_over_variance(radius, scaled_radius);
    if dimension == 1 && scaled_radius < 1e-100 {
        // F = Φ(b − a) − Φ(−b − a) = 2b φ(a) (1 + O(b²(1 + a²))),
        // ∂F/∂d = (φ(a + b) − φ(a − b))/s = −2ab φ(a)/s (1 + O(b²(1 + a²)));
        // a ≤ 38.2 here, so the O(·) is below 1e-196 (y = b²/2 would be
        // subnormal or zero).
        const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7; // 1/√(2π)
        let probability =
            2.0 * INV_SQRT_TAU * (-0.5 * scaled_distance * scaled_distance).exp() * scaled_radius;
        return Ok(CollisionProbability {
            probability,
            complement: 1.0,
            derivative: -(distance / variance) * probability + 0.0,
        });
    }
    if y == 0.0 {
        // R/s below ~1e-154: F ~ (R/s)^n underflows for n ≥ 2; treat R as 0.
        return Ok(CollisionProbability {
            probability: 0.0,
            complement: 1.0,
            derivative: 0.0,
        });
    }
    let sums =
        series::poisson_mixture(dimension, mu, y).ok_or(ProbabilityError::NoConvergence {
            dimension,
            scaled_distance,
            scaled_radius,
        })?;
    Ok(MixtureSums {
        probability: sums.probability.clamp(0.0, 1.0),
        complement: sums.complement.clamp(0.0, 1.0),
        bessel_sum: sums.bessel_sum,
    }
    .into_result(distance / variance))
}

/// `F`, `1 − F` and the Bessel sum `G = Σ_j p_j t_j` of the Poisson mixture
/// (`p_j`, `t_j` as in `series`), as every method except the `n = 3`
/// closed form returns them; `∂F/∂d = −(d/s²) G`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MixtureSums {
    /// `F = P(|X| ≤ R)`.
    pub probability: f64,
    /// `1 − F`, computed directly when it is the smaller side.
    pub complement: f64,
    /// `G = Σ p_j t_j`, with `∂F/∂d = −(d/s²) G`.
    pub bessel_sum: f64,
}

impl MixtureSums {
    /// The result, given `d/s²`: `∂F/∂d = −(d/s²) G` (`+ 0.0` turns the −0
    /// of an underflowed product into +0).
    #[inline]
    fn into_result(self, distance_over_variance: f64) -> CollisionProbability {
        CollisionProbability {
            probability: self.probability,
            complement: self.complement,
            derivative: -distance_over_variance * self.bessel_sum + 0.0,
        }
    }
}

/// Far from the bulk for large `n` (beyond the `|a − b|` test): `|X|/s` is a
/// 1-Lipschitz function of a standard Gaussian with `E|X|²/s² = n + a²` and
/// variance ≤ 1 (Poincaré), so its mean lies in `[√(n + a² − 1), √(n + a²)]`
/// and Gaussian concentration bounds each tail beyond `t` by `e^{−t²/2}`.
/// `Some((inside, t))` when `b` is more than 37.2 beyond that range (`t` from
/// `√(n + 2 + a²)` on the upper side, which bounds `G ≤ 1 − F_{n+2}` too).
fn bulk_far_tail(dimension: u32, a: f64, b: f64) -> Option<(bool, f64)> {
    let n = dimension as f64;
    let low = libm::hypot(a, (n - 1.0).sqrt()) - b;
    if low > FAR_TAIL {
        return Some((false, low));
    }
    let high = b - libm::hypot(a, (n + 2.0).sqrt());
    if high > FAR_TAIL {
        return Some((true, high));
    }
    None
}

/// The far tail (`F` or `1 − F` below `e^{−t²/2}` < 1e-300) where
/// `∂F/∂d = −(d/s²) G` may still exceed 1e-300 because `d/s²` is large:
/// `G` by the series with `ln(d/s²)` folded into its scale. `None` where the
/// bound `(d/s²) e^{−t²/2}` on it is below 1e-300 (the derivative is
/// then returned as 0), or `d/s`, `R/s` are above [`LARGE_ARGUMENT`] (the
/// series would be too long; documented limitation).
#[cold]
fn far_tail_gradient(
    dimension: u32,
    distance: f64,
    variance: f64,
    a: f64,
    b: f64,
    (inside, excess): (bool, f64),
) -> Option<CollisionProbability> {
    const LOG_TINY: f64 = 690.8; // −ln(1e-300)
    let log_factor = (distance / variance).ln();
    if !(log_factor > 0.0 && log_factor.is_finite())
        || a > LARGE_ARGUMENT
        || b > LARGE_ARGUMENT
        || dimension > FAR_TAIL_GRADIENT_DIMENSION
    {
        return None;
    }
    if excess > 0.0 && 0.5 * excess * excess > LOG_TINY + log_factor {
        return None;
    }
    if dimension == 1 {
        // Exact: ∂F/∂d = (φ(a + b) − φ(a − b))/s = −2 φ(0) e^{−(a²+b²)/2} sinh(ab)/s.
        const LN_SQRT_TAU: f64 = 0.918_938_533_204_672_8; // ln √(2π)
        let x = a * b;
        let ln_sinh = if x > 20.0 {
            x - std::f64::consts::LN_2
        } else {
            x.sinh().ln()
        };
        let ln =
            std::f64::consts::LN_2 - LN_SQRT_TAU - 0.5 * (a * a + b * b) + ln_sinh + log_factor
                - a.ln();
        let inside = b > a;
        return Some(CollisionProbability {
            probability: if inside { 1.0 } else { 0.0 },
            complement: if inside { 0.0 } else { 1.0 },
            derivative: -ln.exp() + 0.0,
        });
    }
    let sums = series::far_tail_mixture(dimension, 0.5 * a * a, 0.5 * b * b, log_factor)?;
    if !(sums.bessel_sum.is_finite() && sums.probability.is_finite() && sums.complement.is_finite())
    {
        // Far beyond the series' scaling (huge n with a tiny s): keep the
        // bound's zero rather than return a non-number.
        return None;
    }
    Some(CollisionProbability {
        probability: if inside {
            1.0
        } else {
            sums.probability.clamp(0.0, 1.0)
        },
        complement: if inside {
            sums.complement.clamp(0.0, 1.0)
        } else {
            1.0
        },
        derivative: -sums.bessel_sum + 0.0,
    })
}

/// Largest dimension for which [`far_tail_gradient`] sums the series (far
/// from the bulk of larger ones it is slow to converge); beyond, the
/// derivative there is returned as 0.
const FAR_TAIL_GRADIENT_DIMENSION: u32 = 1000;

/// Largest dimension for which the large-ab expansion is used: its Hankel
/// terms shrink like `n²/(8ξ)`, so for larger `n` it needs `ξ ≫ n²` and
/// loses digits in the lower tail (and `ρ^h` leaves the double range); the
/// Poisson-mixture series, all positive terms, takes those.
const MAX_EXPANSION_DIMENSION: u32 = 8;

/// `d/s` or `R/s` above [`LARGE_ARGUMENT`] (both finite): the exact `n = 1`
/// and `n = 3` closed forms, the large-ab expansion for `n ≤ 8`, and where
/// that does not apply only when one side is below about `1e-300` (then
/// the large-argument form, exact to that level); otherwise
/// [`ProbabilityError::OutOfDomain`].
fn beyond_large_argument(
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
    std_dev: f64,
    a: f64,
    b: f64,
) -> Result<CollisionProbability, ProbabilityError> {
    if dimension == 1 {
        // F = Φ(b − a) − Φ(−b − a); a + b > 10⁴, so Φ(−b − a) = 0 and
        // φ(a + b) = 0 in doubles. R − d is exact for R, d within a factor 2.
        let z = (radius - distance) / std_dev;
        let (probability, complement) = normal_cdf_pair(z);
        const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7; // 1/√(2π)
        return Ok(CollisionProbability {
            probability,
            complement,
            derivative: -INV_SQRT_TAU * (-0.5 * z * z).exp() / std_dev + 0.0,
        });
    }
    // Beyond 1e150 (ab overflows) the large-argument form's O(n/a) relative
    // error is far below rounding.
    if a.max(b) > 1e150 && dimension <= MAX_EXPANSION_DIMENSION {
        return Ok(large_argument(dimension, a, b, std_dev));
    }
    if dimension == 3 {
        if let Some(unit) = sphere::sphere_closed_form(a, b) {
            return Ok(CollisionProbability {
                derivative: unit.derivative / std_dev,
                ..unit
            });
        }
    }
    if dimension <= MAX_EXPANSION_DIMENSION {
        // Its tail exponent needs (R − d)²/s² formed from representable
        // squares; for extreme s² the scaled a, b stand in (one rounding more).
        let sums = asymptotic::large_xi_expansion(dimension, distance, radius, variance, a, b)
            .or_else(|| asymptotic::large_xi_expansion(dimension, a, b, 1.0, a, b));
        if let Some(sums) = sums {
            return Ok(sums.into_result(distance / variance));
        }
    }
    // Deep tails, where F or 1 − F is below e^{−690}·(√(2π)·37)^{−1} < 1e-301:
    // the large-argument form is then within 1e-300 absolutely.
    let gap = (radius - distance).abs() / std_dev;
    if gap > DEEP_TAIL_GAP && dimension <= MAX_EXPANSION_DIMENSION {
        return Ok(large_argument(dimension, a, b, std_dev));
    }
    Err(ProbabilityError::OutOfDomain {
        dimension,
        scaled_distance: a,
        scaled_radius: b,
        limit: LARGE_ARGUMENT,
    })
}

/// `|R − d|/s` beyond which `z = (R − d)²/(2s²) > 690` (the large-ab
/// expansion's limit) with margin.
const DEEP_TAIL_GAP: f64 = 37.2;

/// The zero-variance limit: an indicator of `d ≤ R`.
fn deterministic(distance: f64, radius: f64) -> CollisionProbability {
    let inside = distance <= radius;
    CollisionProbability {
        probability: if inside { 1.0 } else { 0.0 },
        complement: if inside { 0.0 } else { 1.0 },
        derivative: 0.0,
    }
}

/// Large-argument approximation, see [`collision_probability`].
fn large_argument(dimension: u32, a: f64, b: f64, std_dev: f64) -> CollisionProbability {
    let shift = if a > 0.0 {
        (dimension as f64 - 1.0) / (2.0 * a)
    } else {
        0.0
    };
    let z = if a > 0.0 {
        b - a - shift
    } else {
        // Central case with huge R/s: |X| ≈ s·sqrt(n) ≪ R.
        b - (dimension as f64).sqrt()
    };
    let (probability, complement) = normal_cdf_pair(z);
    let density = (-0.5 * z * z).exp()
        * (0.5 * std::f64::consts::FRAC_2_SQRT_PI * std::f64::consts::FRAC_1_SQRT_2);
    CollisionProbability {
        probability,
        complement,
        derivative: -density / std_dev,
    }
}
