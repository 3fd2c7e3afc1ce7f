//! Navigation fields: the PNF ([`PnfField`]) and the deterministic
//! Koditschek–Rimon baseline ([`NfField`]), behind one trait
//! ([`NavigationField`]) so controllers and the planner can use either.
//!
//! Both are `φ = γ / (γ^k + β)^{1/k} = (1 + β/γ^k)^{−1/k}` with
//! `γ = |q − q_d|²` and `β = Π_{i=0..N} β_i` (paper Eq. NF, docs/math.md
//! §4); they differ only in the `β_i`. With world radii of tens of
//! units `β/γ^k` is far below `1e-16`, so `φ` rounds to 1 and the naive
//! gradient is pure round-off. Everything is therefore evaluated through
//!
//! ```text
//! L   = ln(β/γ^k) = Σ_i ln β_i − k ln γ                (FieldSample::log_ratio)
//! φ   = exp(−softplus(L)/k),  softplus(L) = ln(1 + e^L) = L + ln(1 + e^{−L}) for L > 0
//! ∇L  = Σ_i ∇β_i/β_i − k ∇γ/γ                          (FieldSample::log_ratio_gradient)
//! ∇φ  = (φ (1 − φ^k)/k) · (k ∇γ/γ − Σ_i ∇β_i/β_i) = −(φ σ(L)/k) ∇L,
//! ```
//!
//! where `1 − φ^k = σ(L) = 1/(1 + e^{−L})` exactly. The direction of `∇φ`
//! is that of `−∇L`, which never under- or overflows
//! ([`FieldSample::descent_direction`]); `φ` is a decreasing function of
//! `L`, so `L` compares values where `φ` itself rounds to 1. Near the target
//! the attraction term is evaluated as `σ(L)·(φ/γ)·∇γ` with
//! `ln(φ/γ) = −(Σ ln β_i)/k − ln(1 + e^{−L})/k`, whose `γ → 0` limit is the
//! exact `∇φ ≈ β^{−1/k} ∇γ`; at `q = q_d` itself `φ = 0` and `∇φ = 0`.
//!
//! Outside the free set (any `β_i ≤ 0`) a sample has `free = false`,
//! `φ = 1`, `L = −∞` and zero gradients; the collision probabilities are
//! still reported.

mod nf;
mod pnf;
mod scene;

pub use nf::{NfField, NfInflation};
pub use pnf::PnfField;
pub use scene::{ObstacleBelief, Robot, Scene, SceneCovariances, SceneError, envelope_std};

use crate::probability::{
    CovarianceError, CovarianceProbability, ProbabilityError, collision_probability_cov2,
    collision_probability_cov3,
};
use crate::threshold::ThresholdError;
use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};
use thiserror::Error;

/// Everything a controller needs at one query point.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSample<const N: usize> {
    /// `φ(q) ∈ [0, 1]`: 0 at the target, 1 on and outside the free-set boundary.
    pub value: f64,
    /// `L = ln(β/γ^k)`; `φ = (1 + e^L)^{−1/k}` decreases in `L`. `+∞` at the
    /// target, `−∞` outside the free set.
    pub log_ratio: f64,
    /// `∇φ` (zero at the target and outside the free set; may underflow to
    /// tiny values where `φ` rounds to 1, but is never round-off).
    pub gradient: SVector<f64, N>,
    /// `∇L` (zero at the target and outside the free set).
    pub log_ratio_gradient: SVector<f64, N>,
    /// Whether every `β_i > 0` (the point is in the free set).
    pub free: bool,
    /// `p_i(q)` for each obstacle, in scene order: the exact collision
    /// probability under the beliefs (for both fields).
    pub collision_probabilities: Vec<f64>,
    /// The largest entry of `collision_probabilities` (0 without obstacles).
    pub max_collision_probability: f64,
    /// `Q_in(q)`, the probability that the robot is outside the world.
    pub exit_probability: f64,
}

impl<const N: usize> FieldSample<N> {
    /// The unit vector along `−∇φ`, computed from `−∇L` so that it exists
    /// even where `∇φ` underflows; zero at the target, outside the free set
    /// or at an exact critical point.
    pub fn descent_direction(&self) -> SVector<f64, N> {
        let norm = self.log_ratio_gradient.norm();
        if norm > 0.0 && norm.is_finite() {
            self.log_ratio_gradient / norm
        } else {
            SVector::zeros()
        }
    }
}

/// A scalar field with a unique intended minimum at its target, sampled with
/// its gradient (implemented by [`PnfField`] and [`NfField`]).
pub trait NavigationField<const N: usize> {
    /// Value, gradients, free flag and collision probabilities at `q`.
    /// Fails if `q` has a non-finite component or a collision probability
    /// cannot be evaluated.
    fn sample(&self, q: &SVector<f64, N>) -> Result<FieldSample<N>, FieldError>;
    /// The target `q_d`.
    fn target(&self) -> &SVector<f64, N>;
    /// The exponent `k`.
    fn k(&self) -> f64;
    /// The scene the field was built from.
    fn scene(&self) -> &Scene<N>;
}

/// Why a field could not be built or sampled.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FieldError {
    /// The scene is invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A threshold level could not be computed.
    #[error(transparent)]
    Threshold(#[from] ThresholdError),
    /// A collision probability could not be evaluated.
    #[error(transparent)]
    Probability(#[from] ProbabilityError),
    /// A full-covariance collision probability could not be evaluated.
    #[error(transparent)]
    Covariance(#[from] CovarianceError),
    /// The scene has a full covariance where this computation only knows
    /// isotropic beliefs (it refuses rather than use isotropic numbers).
    #[error("{0} assumes isotropic beliefs; this scene has a full covariance")]
    Anisotropic(&'static str),
    /// The query point has a non-finite component.
    #[error("query point component {index} must be finite, got {value}")]
    NonFiniteQuery {
        /// Index of the component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A term index beyond the scene's obstacles ([`PnfField::beta`]).
    #[error(
        "term {index} does not exist: the field has {terms} terms (the workspace, then the obstacles)"
    )]
    NoSuchTerm {
        /// The index asked for.
        index: usize,
        /// How many terms there are.
        terms: usize,
    },
    /// The boundary of a Δ-region or of the free world could not be found
    /// along a ray (the bracket did not close; not observed for valid scenes).
    #[error("the boundary of {region} was not found along the direction {direction:?}: {reason}")]
    RegionBoundary {
        /// `obstacles[i]'s Δ-region` or `the free world`.
        region: String,
        /// The ray's direction.
        direction: Vec<f64>,
        /// What failed.
        reason: &'static str,
    },
    /// The NF baseline's inflated world `ρ_0 − r_r − z σ_r` has no interior.
    #[error(
        "the NF free world is empty: world_radius - robot.radius - z*robot.std = {0} must be > 0"
    )]
    EmptyNfWorld(f64),
}

/// `P(|X| ≤ R)`, `1 − P` and `∂P/∂g` for `X ~ N(offset, Σ)` at the
/// scene's dimension (2 or 3; other dimensions have no full-covariance
/// probability and fail with [`FieldError::Anisotropic`]).
pub(crate) fn covariance_probability<const N: usize>(
    offset: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
    radius: f64,
) -> Result<CovarianceProbability<N>, FieldError> {
    let (probability, complement, gradient) = match N {
        2 => {
            let r = collision_probability_cov2(
                &Vector2::from_column_slice(offset.as_slice()),
                &Matrix2::from_column_slice(covariance.as_slice()),
                radius,
            )?;
            (
                r.probability,
                r.complement,
                SVector::from_column_slice(r.gradient.as_slice()),
            )
        }
        3 => {
            let r = collision_probability_cov3(
                &Vector3::from_column_slice(offset.as_slice()),
                &Matrix3::from_column_slice(covariance.as_slice()),
                radius,
            )?;
            (
                r.probability,
                r.complement,
                SVector::from_column_slice(r.gradient.as_slice()),
            )
        }
        _ => return Err(FieldError::Anisotropic("a field outside 2-D and 3-D")),
    };
    Ok(CovarianceProbability {
        probability,
        complement,
        gradient,
    })
}

/// Rigorous tail bounds for `X ~ N(g, Σ)` and a ball of radius `R`: with
/// `m = ||g| − R|` and `X − g ~ N(0, Σ)`, `|X − g|² ≤ λ_max |Z|²`, so
///
/// * outside (`|g| > R`): `p = P(|X| ≤ R) ≤ P(|X − g| ≥ m) ≤ 1 − F_n(0; m, λ_max)`;
/// * inside (`|g| < R`): `q = P(|X| > R) ≤ P(|X − g| > m) ≤ 1 − F_n(0; m, λ_max)`.
///
/// When the bound is at most `negligible` this returns `(p, q) = (bound,
/// 1)` or `(1, bound)` with a zero gradient; `None` otherwise (then the
/// exact quadrature is used). The full-covariance terms use it with
/// `negligible = 1e-30·level`: there `β = ℓ − p` rounds to `ℓ` (or is far
/// below 0) and `∇β/β` is far below the other terms' rounding, while the
/// quadrature would spend its panel budget resolving a `p` of 1e-100 to
/// 14 digits. Reported probabilities there are this upper bound.
pub(crate) fn negligible_bound<const N: usize>(
    g: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
    radius: f64,
    negligible: f64,
) -> Result<Option<CovarianceProbability<N>>, FieldError> {
    let distance = g.norm();
    let margin = (distance - radius).abs();
    if margin == 0.0 {
        return Ok(None);
    }
    let envelope = envelope_std(covariance);
    let bound =
        crate::probability::collision_probability(N as u32, 0.0, margin, envelope * envelope)?
            .complement;
    if bound > negligible {
        return Ok(None);
    }
    let (probability, complement) = if distance > radius {
        (bound, 1.0)
    } else {
        (1.0, bound)
    };
    Ok(Some(CovarianceProbability {
        probability,
        complement,
        gradient: SVector::zeros(),
    }))
}

/// Below this fraction of a term's level its probability is negligible:
/// the rigorous bound of [`negligible_bound`] replaces the quadrature.
pub(crate) const NEGLIGIBLE: f64 = 1e-30;

/// The fallback where the covariance quadrature reports
/// [`CovarianceError::NoConvergence`] (observed in far tails, `p ≲ 1e-10`,
/// at eigenvalue ratios ≳ 10): the bound is used when it is below this
/// fraction of the level (β then within 1e-6 relative of `ℓ`); otherwise
/// the error stands.
pub(crate) const FALLBACK: f64 = 1e-6;

/// The term probability of a full-covariance term with level `level`: the
/// rigorous bound where it is below `NEGLIGIBLE·level`, else the exact
/// quadrature, falling back to the bound (below `FALLBACK·level`) where the
/// quadrature does not converge.
pub(crate) fn term_probability<const N: usize>(
    g: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
    radius: f64,
    level: f64,
) -> Result<CovarianceProbability<N>, FieldError> {
    term_probability_below(g, covariance, radius, level, NEGLIGIBLE)
}

/// [`term_probability`] with the bound used below `negligible·level`
/// (the NF's reported probabilities, which enter no `β`, use
/// [`FALLBACK`]: a reported `p` is then exact or an upper bound below
/// `1e-6·Δ`, and the NF does not pay for the quadrature in the tails).
pub(crate) fn term_probability_below<const N: usize>(
    g: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
    radius: f64,
    level: f64,
    negligible: f64,
) -> Result<CovarianceProbability<N>, FieldError> {
    if let Some(bound) = negligible_bound(g, covariance, radius, negligible * level)? {
        return Ok(bound);
    }
    match covariance_probability(g, covariance, radius) {
        Err(FieldError::Covariance(CovarianceError::NoConvergence { .. })) => {
            match negligible_bound(g, covariance, radius, FALLBACK * level)? {
                Some(bound) => Ok(bound),
                None => covariance_probability(g, covariance, radius),
            }
        }
        other => other,
    }
}

pub(crate) fn check_query<const N: usize>(q: &SVector<f64, N>) -> Result<(), FieldError> {
    for (index, &value) in q.iter().enumerate() {
        if !value.is_finite() {
            return Err(FieldError::NonFiniteQuery { index, value });
        }
    }
    Ok(())
}

/// `ln(1 + e^x)` without overflow or loss of precision.
pub(crate) fn softplus(x: f64) -> f64 {
    if x > 0.0 {
        x + (-x).exp().ln_1p()
    } else {
        x.exp().ln_1p()
    }
}

/// `σ(x) = 1/(1 + e^{−x})` without overflow.
pub(crate) fn logistic(x: f64) -> f64 {
    if x >= 0.0 {
        1.0 / (1.0 + (-x).exp())
    } else {
        let e = x.exp();
        e / (1.0 + e)
    }
}

/// The value part of a sample, assembled in the stable form (module docs)
/// from `q − q_d`, `S = Σ ln β_i` and `∇S = Σ ∇β_i/β_i`.
pub(crate) struct Assembled<const N: usize> {
    pub value: f64,
    pub log_ratio: f64,
    pub gradient: SVector<f64, N>,
    pub log_ratio_gradient: SVector<f64, N>,
}

pub(crate) fn assemble<const N: usize>(
    k: f64,
    offset: &SVector<f64, N>,
    log_beta: f64,
    grad_log_beta: &SVector<f64, N>,
) -> Assembled<N> {
    let gamma = offset.norm_squared();
    if gamma == 0.0 {
        return Assembled {
            value: 0.0,
            log_ratio: f64::INFINITY,
            gradient: SVector::zeros(),
            log_ratio_gradient: SVector::zeros(),
        };
    }
    let grad_gamma = 2.0 * offset;
    let log_gamma = gamma.ln();
    let l = log_beta - k * log_gamma;
    let value = (-softplus(l) / k).exp();
    let sigma = logistic(l);
    // ln(φ/γ): for L > 0 expanded so that γ → 0 stays finite (→ −S/k).
    let log_phi_over_gamma = if l > 0.0 {
        -log_beta / k - (-l).exp().ln_1p() / k
    } else {
        -softplus(l) / k - log_gamma
    };
    let log_ratio_gradient = grad_log_beta - grad_gamma * (k / gamma);
    let gradient = sigma * (grad_gamma * log_phi_over_gamma.exp() - grad_log_beta * (value / k));
    Assembled {
        value,
        log_ratio: l,
        gradient,
        log_ratio_gradient,
    }
}

/// A sample outside the free set.
/// The sample both fields end with: `blocked` outside the free set
/// (`log_terms = None`), else `φ`, `L` and gradients assembled from
/// `Σ ln β_i` and `Σ ∇β_i/β_i`.
pub(crate) fn finish_sample<const N: usize>(
    k: f64,
    offset: &SVector<f64, N>,
    log_terms: Option<(f64, SVector<f64, N>)>,
    probabilities: Vec<f64>,
    exit_probability: f64,
) -> FieldSample<N> {
    let Some((log_beta, grad_log_beta)) = log_terms else {
        return blocked(probabilities, exit_probability);
    };
    let assembled = assemble(k, offset, log_beta, &grad_log_beta);
    let max_collision_probability = probabilities.iter().copied().fold(0.0, f64::max);
    FieldSample {
        value: assembled.value,
        log_ratio: assembled.log_ratio,
        gradient: assembled.gradient,
        log_ratio_gradient: assembled.log_ratio_gradient,
        free: true,
        collision_probabilities: probabilities,
        max_collision_probability,
        exit_probability,
    }
}

pub(crate) fn blocked<const N: usize>(
    probabilities: Vec<f64>,
    exit_probability: f64,
) -> FieldSample<N> {
    let max_collision_probability = probabilities.iter().copied().fold(0.0, f64::max);
    FieldSample {
        value: 1.0,
        log_ratio: f64::NEG_INFINITY,
        gradient: SVector::zeros(),
        log_ratio_gradient: SVector::zeros(),
        free: false,
        collision_probabilities: probabilities,
        max_collision_probability,
        exit_probability,
    }
}
