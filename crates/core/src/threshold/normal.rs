//! The inverse standard normal CDF `Φ^{−1}`, used for the NF baseline's
//! inflation `z = Φ^{−1}((1 + c)/2)` (docs/math.md §5).
//!
//! The rule: Acklam's rational approximation, then one Halley step on
//! `Φ(x) − p` with `Φ` from `libm::erfc`; the lower tail is refined on its
//! own side (`Φ^{−1}(p) = −Φ^{−1}(1 − p)` for `p > 1/2`).

/// The inverse standard normal CDF `Φ^{−1}(p)` for `p ∈ (0, 1)`; `None`
/// otherwise (including NaN).
///
/// Acklam's rational approximation (relative error 1.15e-9) followed by one
/// Halley step on `Φ(x) − p` with `Φ` from `libm::erfc`; the step is cubic,
/// so the result is accurate to a few units of rounding (tested against
/// reference quantiles to 4e-16 relative). For `p > 1/2` it returns
/// `−Φ^{−1}(1 − p)` (`1 − p` is exact there), so both tails are refined on
/// the small side.
pub fn inverse_normal_cdf(p: f64) -> Option<f64> {
    if !(p > 0.0 && p < 1.0) {
        return None;
    }
    if p > 0.5 {
        return lower_inverse_normal(1.0 - p).map(|x| -x);
    }
    lower_inverse_normal(p)
}

/// `Φ^{−1}(p)` for `p ∈ (0, 1/2]`.
fn lower_inverse_normal(p: f64) -> Option<f64> {
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.38357751867269e+02,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    const P_LOW: f64 = 0.02425;
    let x = if p < P_LOW {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // One Halley step: e = Φ(x) − p, u = e / φ(x).
    let e = 0.5 * libm::erfc(-x * std::f64::consts::FRAC_1_SQRT_2) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    let refined = x - u / (1.0 + 0.5 * x * u);
    refined.is_finite().then_some(refined)
}
