//! The paper's confidence construction (docs/math.md §3.2): the safety
//! radius `R_Δ` is the `c`-quantile of `|U + G|`, `U` uniform in the
//! `n`-ball of radius `R`, `G ~ N(0, s² I_n)`.
//!
//! The rule: `C(ρ) = P(|U + G| ≤ ρ) = E_U[F_n(|U|; ρ, s²)]
//! = ∫_0^R (n r^{n−1}/R^n) F_n(r; ρ, s²) dr`, evaluated with its complement
//! `1 − C` (integrated directly from the complements of `F_n`) by adaptive
//! 20-point Gauss–Legendre quadrature ([`confidence_at_radius`]); `R_Δ` is
//! the root of `C(R_Δ) = c`, or of `1 − C(R_Δ) = 1 − c` for `c > 1/2` so
//! that `c` near 1 keeps its relative accuracy, by a bracketed Brent root
//! ([`safety_radius`]).

use super::{ThresholdError, brent, check_shape};
use crate::probability::{CollisionProbability, ProbabilityError, collision_probability};

/// `C(ρ) = P(|U + G| ≤ ρ)` and its complement, `U` uniform in the `n`-ball
/// of radius `radius`, `G ~ N(0, variance·I_n)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Confidence {
    /// `P(|U + G| ≤ ρ)`.
    pub probability: f64,
    /// `P(|U + G| > ρ)`, integrated directly from the complements.
    pub complement: f64,
}

/// `C(ρ) = E_U[F_n(|U|; ρ, s²)]` (and `1 − C` computed directly) by
/// adaptive Gauss–Legendre quadrature over `r = |U|` with density
/// `n r^{n−1}/R^n` on `[0, R]`: 20-point panels, initially
/// `clamp(⌈2R/s⌉, 1, 256)` of them, bisected until two levels agree to an
/// absolute 1e-14 (both integrals lie in `[0, 1]`).
///
/// `variance = 0` gives the closed form `min(1, (ρ/R)^n)`. Fails on invalid
/// arguments (`ρ` must be finite and `>= 0`) or if the quadrature does not
/// converge within 40 bisection levels (not observed).
pub fn confidence_at_radius(
    dimension: u32,
    radius: f64,
    variance: f64,
    safety_radius: f64,
) -> Result<Confidence, ThresholdError> {
    check_shape(dimension, radius, variance)?;
    if !(safety_radius.is_finite() && safety_radius >= 0.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "safety_radius",
            requirement: "finite and >= 0",
            value: safety_radius,
        });
    }
    let n = dimension as f64;
    if variance == 0.0 {
        let probability = (safety_radius / radius).powf(n).min(1.0);
        let complement = if safety_radius >= radius {
            0.0
        } else {
            -(n * (safety_radius / radius).ln()).exp_m1()
        };
        return Ok(Confidence {
            probability,
            complement,
        });
    }
    let scale = n / radius.powf(n);
    let weight = |r: f64| {
        if dimension == 1 {
            scale
        } else {
            scale * r.powi(dimension as i32 - 1)
        }
    };
    let panels = (2.0 * radius / variance.sqrt()).ceil().clamp(1.0, 256.0) as usize;
    let width = radius / panels as f64;
    let mut probability = 0.0;
    let mut complement = 0.0;
    for panel in 0..panels {
        let a = panel as f64 * width;
        let b = if panel + 1 == panels {
            radius
        } else {
            a + width
        };
        let mut integrand = |r: f64| -> Result<[f64; 2], ProbabilityError> {
            let value: CollisionProbability =
                collision_probability(dimension, r, safety_radius, variance)?;
            let w = weight(r);
            Ok([w * value.probability, w * value.complement])
        };
        let [p, q] = adaptive_gauss_legendre(&mut integrand, a, b, 1e-14 / panels as f64)?;
        probability += p;
        complement += q;
    }
    Ok(Confidence {
        probability: probability.clamp(0.0, 1.0),
        complement: complement.clamp(0.0, 1.0),
    })
}

/// `R_Δ`, the `confidence`-quantile of `|U + G|` (module documentation):
/// the root of `C(R_Δ) = c` found by Brent's method on a bracket
/// `[0, R + s(√n + 8)·2^j]` (expanded by doubling), to a relative 4·eps in
/// `R_Δ`. With `variance = 0`, `R_Δ = R c^{1/n}`.
///
/// Fails if an argument is invalid (`confidence` must be in `(0, 1)`) or if
/// no bracket is found after 60 doublings or the quadrature fails (neither
/// observed for valid inputs).
pub fn safety_radius(
    dimension: u32,
    radius: f64,
    variance: f64,
    confidence: f64,
) -> Result<f64, ThresholdError> {
    check_shape(dimension, radius, variance)?;
    if !(confidence.is_finite() && confidence > 0.0 && confidence < 1.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "confidence",
            requirement: "in (0, 1)",
            value: confidence,
        });
    }
    let n = dimension as f64;
    if variance == 0.0 {
        return Ok(radius * confidence.powf(1.0 / n));
    }
    // g(ρ) is increasing in ρ; for c > 1/2 use the complement form
    // (1 − c) − (1 − C(ρ)) to keep relative accuracy near c = 1.
    let upper = confidence > 0.5;
    let target_complement = 1.0 - confidence;
    let g = |rho: f64| -> Result<f64, ThresholdError> {
        let value = confidence_at_radius(dimension, radius, variance, rho)?;
        Ok(if upper {
            target_complement - value.complement
        } else {
            value.probability - confidence
        })
    };
    let lo = 0.0;
    let g_lo = g(lo)?;
    let mut hi = radius + variance.sqrt() * (n.sqrt() + 8.0);
    let mut g_hi = g(hi)?;
    let mut doublings = 0;
    while g_hi < 0.0 {
        doublings += 1;
        if doublings > 60 {
            return Err(ThresholdError::NoConvergence("safety-radius bracket"));
        }
        hi *= 2.0;
        g_hi = g(hi)?;
    }
    brent(g, lo, hi, g_lo, g_hi)
}

/// 20-point Gauss–Legendre nodes and weights on `[-1, 1]` (positive half;
/// the rule is symmetric), computed once by Newton's method on `P_20`.
fn gauss_legendre_20() -> &'static [(f64, f64); 10] {
    static NODES: std::sync::OnceLock<[(f64, f64); 10]> = std::sync::OnceLock::new();
    NODES.get_or_init(|| {
        const M: usize = 20;
        let mut out = [(0.0, 0.0); 10];
        for (i, slot) in out.iter_mut().enumerate() {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (M as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                // Legendre recurrence: P_{j+1} = ((2j+1) x P_j − j P_{j−1}) / (j+1).
                let (mut p0, mut p1) = (1.0, x);
                for j in 1..M {
                    let jf = j as f64;
                    let p2 = ((2.0 * jf + 1.0) * x * p1 - jf * p0) / (jf + 1.0);
                    p0 = p1;
                    p1 = p2;
                }
                derivative = M as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / derivative;
                x -= step;
                if step.abs() < 1e-17 {
                    break;
                }
            }
            *slot = (x, 2.0 / ((1.0 - x * x) * derivative * derivative));
        }
        out
    })
}

/// One 20-point Gauss–Legendre estimate of a pair of integrals on `[a, b]`.
fn gauss_legendre_pair<E>(
    f: &mut impl FnMut(f64) -> Result<[f64; 2], E>,
    a: f64,
    b: f64,
) -> Result<[f64; 2], E> {
    let half = 0.5 * (b - a);
    let mid = 0.5 * (a + b);
    let mut sum = [0.0, 0.0];
    for &(x, w) in gauss_legendre_20() {
        let left = f(mid - half * x)?;
        let right = f(mid + half * x)?;
        sum[0] += w * (left[0] + right[0]);
        sum[1] += w * (left[1] + right[1]);
    }
    Ok([half * sum[0], half * sum[1]])
}

/// Adaptive bisection with 20-point Gauss–Legendre panels until a panel's
/// estimate and the sum of its two halves agree within `tol` (split between
/// halves), for both integrals of the pair. At most 40 levels deep.
fn adaptive_gauss_legendre(
    f: &mut impl FnMut(f64) -> Result<[f64; 2], ProbabilityError>,
    a: f64,
    b: f64,
    tol: f64,
) -> Result<[f64; 2], ThresholdError> {
    let whole = gauss_legendre_pair(f, a, b)?;
    refine(f, a, b, whole, tol, 0)
}

fn refine(
    f: &mut impl FnMut(f64) -> Result<[f64; 2], ProbabilityError>,
    a: f64,
    b: f64,
    whole: [f64; 2],
    tol: f64,
    depth: u32,
) -> Result<[f64; 2], ThresholdError> {
    let mid = 0.5 * (a + b);
    let left = gauss_legendre_pair(f, a, mid)?;
    let right = gauss_legendre_pair(f, mid, b)?;
    let sum = [left[0] + right[0], left[1] + right[1]];
    // Never ask for more than rounding allows.
    let floor = |s: f64| 8.0 * f64::EPSILON * s.abs();
    let err = (sum[0] - whole[0]).abs().max((sum[1] - whole[1]).abs());
    if err <= tol.max(floor(sum[0]).max(floor(sum[1]))) {
        return Ok(sum);
    }
    if depth >= 40 {
        return Err(ThresholdError::NoConvergence("confidence quadrature"));
    }
    let l = refine(f, a, mid, left, 0.5 * tol, depth + 1)?;
    let r = refine(f, mid, b, right, 0.5 * tol, depth + 1)?;
    Ok([l[0] + r[0], l[1] + r[1]])
}
