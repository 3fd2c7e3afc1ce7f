//! Thresholds: where the free set of the PNF ends (docs/math.md §3).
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
//!   and `ℓ_i = p_Δ = F_n(R_Δ; R, s²)`. For thin beliefs, `s < w = κR`
//!   ([`BARRIER_WIDTH_RATIO`]), `ℓ_i = min(p_Δ, 1 − c·(1 − s/w))`: as
//!   `s → 0`, `R_Δ → R c^{1/n} < R` and `p_Δ → 1`, which would admit the
//!   robot into a known obstacle; the cap is the paper's own promise
//!   ("collision probability of at most 1 − c") at `s = 0`, lifted linearly
//!   by `s = w`, so the level is continuous in `s` and the Δ-region tends to
//!   the disc of radius `R`. [`safety_radius`] evaluates `C` by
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

mod confidence;
mod normal;

pub use confidence::{Confidence, confidence_at_radius, safety_radius};
pub use normal::inverse_normal_cdf;

use crate::probability::{ProbabilityError, collision_probability};
use thiserror::Error;

/// `κ`: beliefs thinner than `κ` times their contact radius (`s < w = κR`)
/// are *thin*. The PNF floors its barriers' width at `w`
/// ([`crate::field::PnfField`], docs/math.md §4.1) and the confidence mode
/// caps its level there ([`Threshold::obstacle_level`]). Every bundled
/// scenario's beliefs are thicker, so their fields are unchanged.
pub const BARRIER_WIDTH_RATIO: f64 = 0.05;

/// How the free-set boundary is placed (docs/math.md §3.1 and §3.2).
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
    /// `Δ`, or in confidence mode `p_Δ = F_n(R_Δ; R, s²)` (solving for
    /// `R_Δ` with [`safety_radius`]), capped by `1 − c·(1 − s/w)` for thin
    /// beliefs `s < w = κR` (module docs). Fails on invalid arguments or if the root or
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
                // Thin beliefs (s < w = κR): as s → 0, R_Δ → R c^{1/n} < R
                // and p_Δ → 1, so the paper's level would let the robot
                // into the obstacle (and stop binding once p_Δ rounds to 1).
                // The level is capped by λ(s) = 1 − c·(1 − s/w), which
                // enforces the paper's own promise "collision probability at
                // most 1 − c" at s = 0 (Δ-region → the disc of radius R)
                // and lifts it continuously by s = w (docs/math.md §3.2).
                let width = BARRIER_WIDTH_RATIO * radius;
                let s = variance.sqrt();
                if s >= width {
                    let r_delta = safety_radius(dimension, radius, variance, c)?;
                    return Ok(
                        collision_probability(dimension, r_delta, radius, variance)?.probability
                    );
                }
                let cap = 1.0 - c * (1.0 - s / width);
                // Thin enough that no quadrature is needed (it cannot resolve
                // a step of F_n of width s ≪ R): |G| > 40s has probability
                // below 1e-300, so C(ρ) lies between min(1, ((ρ ∓ 40s)/R)^n)
                // and R_Δ ≤ R c^{1/n} + 40s; if that is at most R − 40s,
                // p_Δ ≥ F_n(R − 40s; R, s²) = 1 to double precision ≥ cap.
                if radius * c.powf(1.0 / dimension as f64) + 80.0 * s <= radius {
                    return Ok(cap);
                }
                let r_delta = safety_radius(dimension, radius, variance, c)?;
                let p_delta = collision_probability(dimension, r_delta, radius, variance)?;
                Ok(p_delta.probability.min(cap))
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
