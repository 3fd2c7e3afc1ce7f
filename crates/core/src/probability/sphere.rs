//! Closed form for `n = 3` (spheres), used where it is well conditioned.
//!
//! With `a = d/s`, `b = R/s`, `φ` and `Φ` the standard normal density and
//! distribution, the radial density of `|X|` is `(r/a)[φ(r−a) − φ(r+a)]`,
//! which integrates to
//!
//! * `1 − F = Φ̄(b−a) + Φ̄(a+b) + φ(a−b)(1 − e^{−2ab})/a` — a sum of positive
//!   terms (`Φ̄ = 1 − Φ` from `erfc`, `1 − e^{−2ab}` from `expm1`), accurate
//!   everywhere;
//! * `F = Φ̄(a−b) − Φ̄(a+b) − [φ(a−b) − φ(a+b)]/a`, which cancels when `F` is
//!   small. `F = 1 − (1 − F)` is used when `1 − F ≤ 0.9`; otherwise the direct
//!   formula, only when its cancellation `κ = (Φ̄(a−b) + φ(a−b)/a)/F` times
//!   `1 + (a−b)²` (the error `erfc` and `exp` make from rounding their
//!   arguments, relative to `eps`) is at most [`MAX_CANCELLATION`];
//! * `∂F/∂a = −(b/a)[φ(a−b) + φ(a+b)] + [φ(a−b) − φ(a+b)]/a²`, which cancels
//!   near `ab = 1`, hence the domain `ab ≥` [`MIN_AB`].
//!
//! Outside that domain (or where any part would lose accuracy) it returns
//! `None` and the caller sums the series. The reference README warns that
//! this closed form "loses all accuracy in parts of the everyday range" when
//! used unguarded; the guards above are what makes it safe, and the
//! reference-table test checks the result on every row.

use super::special::normal_cdf_pair;

/// Smallest `ab` for which the closed form is used (the derivative's
/// bracket then cancels at most by a factor `1/(1 − 1/MIN_AB)`).
pub const MIN_AB: f64 = 8.0;
/// Largest cancellation factor `κ·(1 + (a−b)²)` accepted in the direct
/// formula for `F` (its error is then about `2 eps` times this, `≤ 9e-14`).
pub const MAX_CANCELLATION: f64 = 200.0;
/// Largest `|a − b|` handled: beyond it `φ(a−b)` nears the subnormal range.
const MAX_SEPARATION: f64 = 30.0;

/// `(F, 1 − F, ∂F/∂a)` for `n = 3`, or `None` outside the safe domain.
#[inline]
pub fn sphere_closed_form(a: f64, b: f64) -> Option<(f64, f64, f64)> {
    let separation = a - b;
    // Where the ball is more than one standard deviation beyond reach
    // (a − b > 1) F is mostly small and the direct formula cancels: the
    // series is cheaper than computing the closed form only to reject it.
    if !(a * b >= MIN_AB && (-MAX_SEPARATION..=1.0).contains(&separation)) {
        return None;
    }
    const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7; // 1/√(2π)
    let density_near = INV_SQRT_TAU * (-0.5 * separation * separation).exp(); // φ(a−b)
    let far_ratio = (-2.0 * a * b).exp(); // φ(a+b)/φ(a−b) = e^{−2ab} ≤ e^{−16}
    let one_minus_far = 1.0 - far_ratio; // no cancellation: far_ratio ≤ 1.2e-7
    let (upper_near, lower_near) = normal_cdf_pair(separation); // Φ̄(b−a), Φ̄(a−b)
    let (_, upper_far) = normal_cdf_pair(a + b); // Φ̄(a+b)
    let complement = upper_near + upper_far + density_near * one_minus_far / a;
    let probability = if complement <= 0.9 {
        1.0 - complement
    } else {
        let direct = lower_near - upper_far - density_near * one_minus_far / a;
        let scale = lower_near + density_near / a;
        if !(direct > 0.0 && scale * (1.0 + separation * separation) <= MAX_CANCELLATION * direct) {
            return None;
        }
        direct
    };
    let derivative_a = -density_near * ((b / a) * (1.0 + far_ratio) - one_minus_far / (a * a));
    Some((probability, complement, derivative_a))
}
