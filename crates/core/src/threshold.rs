//! Thresholds: where the free set of the PNF ends (DESIGN.md §2 "Thresholds").
//!
//! For obstacle `i` (combined radius `R_i = r_r + r_i`, combined per-axis
//! variance `s_i² = σ_r² + σ_i²`) the PNF uses `β_i(q) = ℓ_i − p_i(q)` with
//! `p_i(q) = F_n(|q − q_i|; R_i, s_i²)` and a *level* `ℓ_i` set by the
//! threshold mode:
//!
//! * [`Threshold::MaxCollisionProbability`]`(Δ)` (the default meaning):
//!   `ℓ_i = Δ`. The free-set boundary is the level set `p_i = Δ`. If even
//!   `p_i(q_i) = F_n(0; R_i, s_i²) < Δ` the obstacle never binds
//!   (`β_i > 0` everywhere); that is correct, not a bug.
//! * [`Threshold::Confidence`]`(c)` (the paper's construction, section
//!   "Minimal permitted collision probability", Eq. find R_delta): the safety
//!   radius `R_Δ` is the `c`-quantile of `|U + G|`, `U` uniform in the
//!   `n`-ball of radius `R`, `G ~ N(0, s² I_n)`, i.e. the root of
//!
//!   ```text
//!   C(R_Δ) = E_U[F_n(|U|; R_Δ, s²)] = ∫_0^R (n r^{n−1} / R^n) F_n(r; R_Δ, s²) dr = c,
//!   ```
//!
//!   and `ℓ_i = p_Δ = F_n(R_Δ; R, s²)`. [`safety_radius`] evaluates `C` by
//!   adaptive Gauss–Legendre quadrature over `r = |U|` (20 nodes per panel,
//!   absolute tolerance 1e-14, see [`confidence_at_radius`]) and solves
//!   `C = c` with a bracketed Brent root. For `c > 1/2` it solves the
//!   complementary equation `E_U[1 − F_n] = 1 − c` instead, so that `c`
//!   close to 1 keeps its relative accuracy.
//!
//! **Workspace.** The world is the ball of radius `ρ_0` at the origin; the
//! robot (radius `r_r`, variance `σ_r²`) is inside it when its centre is
//! within `ρ_0 − r_r`. With `P_in(q) = F_n(|q|; ρ_0 − r_r, σ_r²)` and
//! `Q_in = 1 − P_in` (the probability of leaving the world, taken from the
//! directly computed `complement`, never as `1 − P_in`),
//! `β_0(q) = P_in(q) − (1 − Δ_0) = Δ_0 − Q_in(q)`.
//!
//! **Choice of `Δ_0`** ([`Threshold::workspace_level`]): `Δ_0` is the largest
//! admitted probability of leaving the world.
//! * `MaxCollisionProbability(Δ)`: `Δ_0 = Δ`, the same bound as for the obstacles.
//! * `Confidence(c)`: `Δ_0 = 1 − c` (stay inside with probability at least `c`).
//!
//! The paper instead builds `p_{Δ_0}` "as in Eq. find R_delta replacing Δ
//! with 1 − Δ", i.e. from the `(1 − c)`-quantile of `|U + G|` for the whole
//! world disc. For the paper's own example (`ρ_0 = 45`, `r_r = 3`,
//! `σ_r = 4`, `c = 0.9`) that quantile is about 13 units, which would shrink
//! the free world to a disc of radius about 13 and contradicts the paper's
//! figures (paths of 77 and 84 units); we therefore do not follow it. Both
//! modes agree for `c = 1 − Δ`.
//!
//! The deterministic NF baseline inflates every radius by `z` standard
//! deviations with `z = Φ^{−1}((1 + c)/2)` ([`Threshold::nf_inflation`]);
//! in `MaxCollisionProbability(Δ)` mode `c = 1 − Δ` ([`Threshold::nf_confidence`]),
//! so `Δ = 0.1` gives `z = Φ^{−1}(0.95) = 1.645` (the paper quotes "1.67 STD"
//! for its `Δ = 0.9`, i.e. `c = 0.9`). [`inverse_normal_cdf`] is Acklam's
//! rational approximation refined by one Halley step on `libm::erfc`.
//!
//! [`level_radius`] gives the radius of an obstacle's Δ-region (where
//! `F_n(r; R, s²) ≥ ℓ`), used by the convergence check; in confidence mode it
//! returns `R_Δ` itself.

use crate::probability::{CollisionProbability, ProbabilityError, collision_probability};
use thiserror::Error;

/// How the free-set boundary is placed (DESIGN.md §2 "Thresholds").
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Threshold {
    /// `Δ ∈ (0, 1)`: the free set is where every collision probability is
    /// below `Δ` (`β_i = Δ − p_i`) and the probability of leaving the world
    /// is below `Δ` (`Δ_0 = Δ`).
    MaxCollisionProbability(f64),
    /// `c ∈ (0, 1)`: the paper's construction; the boundary around obstacle
    /// `i` is the sphere of radius `R_Δ` (the `c`-quantile of `|U + G|`),
    /// `β_i = p_Δ − p_i`, and the world term uses `Δ_0 = 1 − c`.
    Confidence(f64),
}

impl Default for Threshold {
    /// `MaxCollisionProbability(0.1)`, the paper's example value of Δ.
    fn default() -> Self {
        Threshold::MaxCollisionProbability(0.1)
    }
}

impl Threshold {
    /// The number carried by the mode (`Δ` or `c`).
    pub fn value(&self) -> f64 {
        match *self {
            Threshold::MaxCollisionProbability(delta) => delta,
            Threshold::Confidence(c) => c,
        }
    }

    /// The field name used in error messages (`threshold.max_collision_probability`
    /// or `threshold.confidence`).
    pub fn field_name(&self) -> &'static str {
        match self {
            Threshold::MaxCollisionProbability(_) => "threshold.max_collision_probability",
            Threshold::Confidence(_) => "threshold.confidence",
        }
    }

    /// Checks that the value is finite and strictly inside `(0, 1)`.
    pub fn validate(&self) -> Result<(), ThresholdError> {
        let value = self.value();
        if value.is_finite() && value > 0.0 && value < 1.0 {
            Ok(())
        } else {
            Err(ThresholdError::InvalidArgument {
                name: self.field_name(),
                requirement: "in (0, 1)",
                value,
            })
        }
    }

    /// `Δ_0`, the largest admitted probability of leaving the world:
    /// `Δ` in `MaxCollisionProbability` mode, `1 − c` in `Confidence` mode
    /// (see the module documentation for why not the paper's recipe).
    pub fn workspace_level(&self) -> f64 {
        match *self {
            Threshold::MaxCollisionProbability(delta) => delta,
            Threshold::Confidence(c) => 1.0 - c,
        }
    }

    /// The confidence `c` used by the NF baseline's inflation: `1 − Δ` in
    /// `MaxCollisionProbability` mode, `c` itself in `Confidence` mode.
    pub fn nf_confidence(&self) -> f64 {
        match *self {
            Threshold::MaxCollisionProbability(delta) => 1.0 - delta,
            Threshold::Confidence(c) => c,
        }
    }

    /// `z = Φ^{−1}((1 + c)/2)` with `c` = [`Threshold::nf_confidence`]: the
    /// number of standard deviations the NF baseline adds to every radius.
    /// Fails if the threshold is invalid.
    pub fn nf_inflation(&self) -> Result<f64, ThresholdError> {
        self.validate()?;
        // (1 + c)/2 is in (1/2, 1); Φ^{-1} of it is finite and positive.
        let c = self.nf_confidence();
        inverse_normal_cdf(0.5 * (1.0 + c)).ok_or(ThresholdError::InvalidArgument {
            name: self.field_name(),
            requirement: "in (0, 1)",
            value: self.value(),
        })
    }

    /// The level `ℓ` of `β = ℓ − p` for an obstacle of combined radius
    /// `radius` and combined variance `variance` in `dimension` dimensions:
    /// `Δ`, or `p_Δ = F_n(R_Δ; R, s²)` in confidence mode (solving for `R_Δ`
    /// with [`safety_radius`]). Fails on invalid arguments or if the root or
    /// quadrature fails (not observed for valid inputs).
    pub fn obstacle_level(
        &self,
        dimension: u32,
        radius: f64,
        variance: f64,
    ) -> Result<f64, ThresholdError> {
        self.validate()?;
        check_shape(dimension, radius, variance)?;
        match *self {
            Threshold::MaxCollisionProbability(delta) => Ok(delta),
            Threshold::Confidence(c) => {
                let r_delta = safety_radius(dimension, radius, variance, c)?;
                Ok(collision_probability(dimension, r_delta, radius, variance)?.probability)
            }
        }
    }
}

/// Why a threshold quantity could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ThresholdError {
    /// An argument is out of its domain.
    #[error("{name} must be {requirement}, got {value}")]
    InvalidArgument {
        /// Which argument (or scene field).
        name: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
        /// The value received.
        value: f64,
    },
    /// The dimension must be at least 1.
    #[error("dimension must be at least 1, got {0}")]
    ZeroDimension(u32),
    /// The collision probability could not be evaluated.
    #[error(transparent)]
    Probability(#[from] ProbabilityError),
    /// A root could not be bracketed or the quadrature did not reach its
    /// tolerance (not observed for valid inputs; reported instead of a wrong number).
    #[error("{0} did not converge")]
    NoConvergence(&'static str),
}

fn check_shape(dimension: u32, radius: f64, variance: f64) -> Result<(), ThresholdError> {
    if dimension == 0 {
        return Err(ThresholdError::ZeroDimension(dimension));
    }
    if !(radius.is_finite() && radius > 0.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "radius",
            requirement: "finite and > 0",
            value: radius,
        });
    }
    if !(variance.is_finite() && variance >= 0.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "variance",
            requirement: "finite and >= 0",
            value: variance,
        });
    }
    Ok(())
}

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

/// Radius of the level set `F_n(r; R, s²) = level` (the Δ-region of an
/// obstacle: `p ≥ level` exactly inside it, since `F_n` decreases in `r`).
///
/// Returns `Ok(None)` when the region is empty (`F_n(0) < level`: the
/// obstacle never binds); `level` must be in `(0, 1]`. With `variance = 0`
/// the region is the ball of radius `R`. Root by Brent's method on a
/// doubling bracket, to a relative 4·eps. Fails on invalid arguments or if
/// no bracket is found (not observed).
pub fn level_radius(
    dimension: u32,
    radius: f64,
    variance: f64,
    level: f64,
) -> Result<Option<f64>, ThresholdError> {
    check_shape(dimension, radius, variance)?;
    if !(level.is_finite() && level > 0.0 && level <= 1.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "level",
            requirement: "in (0, 1]",
            value: level,
        });
    }
    if variance == 0.0 {
        return Ok(Some(radius));
    }
    // Decreasing in r: h(r) = F(r) − level (or, above 1/2, (1 − level) − Q(r)).
    let upper = level > 0.5;
    let h = |r: f64| -> Result<f64, ThresholdError> {
        let value = collision_probability(dimension, r, radius, variance)?;
        Ok(if upper {
            (1.0 - level) - value.complement
        } else {
            value.probability - level
        })
    };
    solve_decreasing(h, radius + variance.sqrt() * (dimension as f64).sqrt())
}

/// Radius where the complement reaches `complement_level`:
/// `1 − F_n(r; R, s²) = complement_level`, computed from the directly
/// evaluated complement (so tiny levels keep their accuracy). Used for the
/// workspace: the free world is `|q| < r` with `Q_in(r) = Δ_0`.
///
/// Returns `Ok(None)` when `1 − F_n(0) > complement_level` (no point
/// qualifies); `complement_level` must be in `(0, 1)`. With `variance = 0`
/// the answer is `R`. Fails on invalid arguments or if no bracket is found
/// (not observed).
pub fn complement_level_radius(
    dimension: u32,
    radius: f64,
    variance: f64,
    complement_level: f64,
) -> Result<Option<f64>, ThresholdError> {
    check_shape(dimension, radius, variance)?;
    if !(complement_level.is_finite() && complement_level > 0.0 && complement_level < 1.0) {
        return Err(ThresholdError::InvalidArgument {
            name: "complement_level",
            requirement: "in (0, 1)",
            value: complement_level,
        });
    }
    if variance == 0.0 {
        return Ok(Some(radius));
    }
    let h = |r: f64| -> Result<f64, ThresholdError> {
        let value = collision_probability(dimension, r, radius, variance)?;
        Ok(complement_level - value.complement)
    };
    solve_decreasing(h, radius + variance.sqrt() * (dimension as f64).sqrt())
}

/// Root of a decreasing `h` on `[0, ∞)`; `None` if `h(0) < 0`.
fn solve_decreasing(
    h: impl Fn(f64) -> Result<f64, ThresholdError>,
    first_guess: f64,
) -> Result<Option<f64>, ThresholdError> {
    let h0 = h(0.0)?;
    if h0 < 0.0 {
        return Ok(None);
    }
    if h0 == 0.0 {
        return Ok(Some(0.0));
    }
    let mut hi = first_guess.max(f64::MIN_POSITIVE);
    let mut h_hi = h(hi)?;
    let mut doublings = 0;
    while h_hi > 0.0 {
        doublings += 1;
        if doublings > 60 {
            return Err(ThresholdError::NoConvergence("level-radius bracket"));
        }
        hi *= 2.0;
        h_hi = h(hi)?;
    }
    brent(h, 0.0, hi, h0, h_hi).map(Some)
}

/// [`crate::roots::brent`] with the threshold module's errors.
pub(crate) fn brent<E: From<ThresholdError>>(
    f: impl Fn(f64) -> Result<f64, E>,
    a: f64,
    b: f64,
    fa: f64,
    fb: f64,
) -> Result<f64, E> {
    crate::roots::brent(f, a, b, fa, fb, |failure| {
        ThresholdError::NoConvergence(match failure {
            crate::roots::RootFailure::NoSignChange => "root bracket",
            crate::roots::RootFailure::NoConvergence => "root iteration",
        })
        .into()
    })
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
