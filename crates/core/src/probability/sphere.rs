//! Closed form for `n = 3` (spheres), used wherever it is well conditioned.
//!
//! With `a = d/s`, `b = R/s`, `t = a − b`, `φ` the standard normal density,
//! `M(x) = Φ̄(x)/φ(x)` Mills' ratio (from `erfcx`, no cancellation) and
//! `E = e^{−2ab}`, the radial density of `|X|` is `(r/a)[φ(r−a) − φ(r+a)]`
//! (note `φ(a+b) = φ(t)·E`), which integrates to
//!
//! * for `b ≥ a`: `1 − F = φ(t)·[M(b−a) + E·M(a+b) + (1 − E)/a]`, a sum of
//!   positive terms, accurate everywhere (`1 − E` from `expm1`). `F` is then
//!   `1 − (1 − F)`, used only while `1 − F ≤ 0.9` (at most one digit lost);
//! * for `a > b`: `F = φ(t)·[M(t) − E·M(a+b) − (1 − E)/a]`, which cancels
//!   when the ball is small or far (`F` of order `b³`): it is used only while
//!   the cancellation factor `κ = (M(t) + E·M(a+b) + (1 − E)/a)/[…]` is at
//!   most [`MAX_CANCELLATION`] (error `≲ 3·κ·eps ≤ 1.1e-14`), and
//!   `1 − F = 1 − F` (no loss: `F < ½` there);
//! * `∂F/∂a = −(φ(t)/a²)·B(ab)` with `B(ξ) = ξ(1 + e^{−2ξ}) − (1 − e^{−2ξ})
//!   = 2e^{−ξ}(ξ cosh ξ − sinh ξ)`, from its power series
//!   `2e^{−ξ} Σ_{k≥1} 2k ξ^{2k+1}/(2k+1)!` below `ξ = 1` (where the two parts
//!   cancel) and directly above (cancellation at most a factor 4).
//!
//! Where `F` is small and the subtraction would cancel, or the exponent
//! nears the subnormal range, it returns `None` and the caller sums the
//! series. Used unguarded, the closed form loses all accuracy in parts of
//! the everyday range (`tests/data/README.md`); the guards
//! above are what makes it safe, and the reference-table tests check the
//! result on every row.

use super::CollisionProbability;
use super::special::erfcx;

/// Largest cancellation factor `κ` accepted in the direct formula for `F`.
pub const MAX_CANCELLATION: f64 = 16.0;
/// Largest `|a − b|` handled: beyond it `φ(a − b)` nears the subnormal range.
const MAX_SEPARATION: f64 = 37.0;
/// Smallest `a` handled (`1/a²` must stay finite); the series takes `a → 0`.
const MIN_SCALED_DISTANCE: f64 = 1e-100;
/// Below this `ξ = ab` the derivative's bracket is summed as a power series.
const SERIES_BELOW: f64 = 1.0;

/// `M(x) = Φ̄(x)/φ(x)` for `x ≥ 0`: `√(π/2)·erfcx(x/√2)`.
#[inline]
fn mills_ratio(x: f64) -> f64 {
    const SQRT_HALF_PI: f64 = 1.253_314_137_315_500_3; // √(π/2)
    SQRT_HALF_PI * erfcx(x * std::f64::consts::FRAC_1_SQRT_2)
}

/// `B(ξ) = ξ(1 + e^{−2ξ}) − (1 − e^{−2ξ})` without cancellation, given
/// `e^{−2ξ} − 1` (`expm1(−2ξ)`).
#[inline]
fn derivative_bracket(xi: f64, expm1_neg_two_xi: f64) -> f64 {
    if xi >= SERIES_BELOW {
        xi * (2.0 + expm1_neg_two_xi) + expm1_neg_two_xi
    } else {
        // 2e^{−ξ} Σ_{k≥1} 2k ξ^{2k+1}/(2k+1)!; the terms fall by ≥ 10× each
        // from k = 1 for ξ < 1, so 16 terms reach far below one ulp.
        let xi_sq = xi * xi;
        let mut power = xi * xi_sq / 6.0; // ξ³/3!
        let mut sum = 2.0 * power;
        let mut k = 1.0;
        while k < 16.0 {
            k += 1.0;
            power *= xi_sq / ((2.0 * k) * (2.0 * k + 1.0));
            let term = 2.0 * k * power;
            sum += term;
            if term <= 1e-17 * sum {
                break;
            }
        }
        // e^{−ξ} = √(1 + expm1(−2ξ)) to full relative precision.
        2.0 * (1.0 + expm1_neg_two_xi).sqrt() * sum
    }
}

/// `F`, `1 − F` and `∂F/∂a` for `n = 3` at `a = d/s`, `b = R/s`, or `None`
/// outside the safe domain. The result is in units of `s` (as if `s = 1`):
/// its `derivative` is `∂F/∂a`, and `∂F/∂d = (∂F/∂a)/s`.
#[inline]
pub fn sphere_closed_form(a: f64, b: f64) -> Option<CollisionProbability> {
    let separation = a - b;
    if !(a >= MIN_SCALED_DISTANCE && separation.abs() <= MAX_SEPARATION) {
        return None;
    }
    const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7; // 1/√(2π)
    let density = INV_SQRT_TAU * (-0.5 * separation * separation).exp(); // φ(t)
    let xi = a * b;
    let expm1_neg = (-2.0 * xi).exp_m1(); // E − 1
    let far = 1.0 + expm1_neg; // E
    let inv_a = 1.0 / a;
    let wide = -expm1_neg * inv_a; // (1 − E)/a
    let far_term = far * mills_ratio(a + b); // E·M(a+b)
    let (probability, complement) = if separation <= 0.0 {
        let complement = density * (mills_ratio(-separation) + far_term + wide);
        if complement > 0.9 {
            return None;
        }
        (1.0 - complement, complement)
    } else {
        let near = mills_ratio(separation);
        let bracket = near - far_term - wide;
        if !(bracket > 0.0 && near + far_term + wide <= MAX_CANCELLATION * bracket) {
            return None;
        }
        let probability = density * bracket;
        (probability, 1.0 - probability)
    };
    let derivative_a = -density * inv_a * inv_a * derivative_bracket(xi, expm1_neg);
    Some(CollisionProbability {
        probability,
        complement,
        derivative: derivative_a,
    })
}
