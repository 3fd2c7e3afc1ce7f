//! Path-level collision probability: the Gaussian measure of the swept tube.
//!
//! # Definitions
//!
//! A static obstacle `i` has its true centre `c_i ~ N(μ_i, σ_i² I_n)`, drawn
//! once per trial. The robot (radius `r_r`) follows the polyline path
//! `q(t)`; its true position is the believed path plus one common offset
//! `e ~ N(0, σ_e² I_n)`. The trial collides with obstacle `i` iff
//! `min_t |q(t) + e − c_i| ≤ R_i = r_r + r_i`, i.e. iff `c_i − e` lies in
//! the tube `T_i = path ⊕ ball(R_i)`, the union over the segments of their
//! capsules (segment ⊕ ball). As `c_i − e ~ N(μ_i, s_i² I_n)` with
//! `s_i² = σ_i² + σ_e²`, the path-level risk of obstacle `i` is
//!
//! ```text
//! P_i = P(Y ∈ T_i),   Y ~ N(μ_i, s_i² I_n).
//! ```
//!
//! [`tube_probability`] computes `P = P(Y ∈ T)` and `1 − P` for one tube
//! (`n = 2, 3`); [`path_risk()`] does it for a list of obstacles and combines
//! them (joint risk `1 − Π(1 − P_i)` for independent obstacles, union bound
//! `min(1, Σ P_i)`); [`start_overlap_probability`] is the probability that
//! the start already overlaps an obstacle. Limits: a one-point path gives
//! the per-instant `F_n(|q − μ|; R, s²)` of
//! [`collision_probability`]
//! (returned directly); a long straight segment far from its ends gives
//! the Gaussian measure of its cross-section (`Φ((R−h)/s) − Φ((−R−h)/s)` in
//! 2-D, `F_2(h; R, s²)` in 3-D, at offset `h`).
//!
//! # Methods
//!
//! Everything runs in standardised coordinates (mean at the origin, unit
//! variance). Two deterministic quadratures, chosen per call
//! ([`TubeMethod::Auto`]):
//!
//! **1. Voronoi pieces** (`pieces`, `piece_mass`), used when the path is a
//! clean strip around itself — no turn above `2π/3`, the two mitre planes of
//! each segment do not cross inside its cylinder, and parts of the path
//! closer than `2R` are either joined by at most `π/2` of turning or
//! separated by one of their mitre or end planes (exact test). Then the
//! nearest-path-point partition of the tube is explicit: each segment's
//! cylinder cut by the mitre planes at its ends, plus at each joint the
//! wedge of its ball on the outer side of the bend (half-balls at the path
//! ends). These are disjoint and cover the tube, so `P` is the sum of their
//! masses — no union and no kinks:
//! * a 2-D piece is `∫_{−R}^{R} φ(y − w_y)[Φ(z_hi(y) − w_z) − Φ(z_lo(y) −
//!   w_z)] dy` (the axial part is exact);
//! * a 3-D piece is the difference of two 1-D integrals, one per end plane:
//!   each end's axial limit depends on the cross-section offset through one
//!   coordinate only, so in that basis the chord is closed form
//!   (`Φ(h − w_v) − Φ(−h − w_v)`); `u = R sin α` makes the chord smooth;
//! * a wedge is the angle (2-D) or angle and axial coordinate (3-D) of a
//!   closed-form radial integral along rays from the ball's centre.
//!
//! Each is adaptive Gauss–Kronrod on analytic integrands (every slope
//! change at a panel end); items whose cheap upper bound is below the
//! tolerance floor are bounded instead of integrated.
//!
//! **2. Rays** (`rays`, `quadrature`, `tube_2d`, `tube_3d`), the general
//! method for any path (hairpins, self-approach, loops). Write `Y = r u`:
//! `r = |Y|` is chi-distributed, independent of the uniform direction `u`.
//! Along the ray `r u` the tube is a union of intervals (ray ∩ ball and ray
//! ∩ finite cylinder in closed form, merged), whose radial mass is closed
//! form (2-D `e^{−a²/2} − e^{−b²/2}`, 3-D via `erfc` and `e^{−x²/2}`); `P`
//! is the integral of that over directions — `θ ∈ [0, 2π)` in 2-D, rings of
//! constant polar angle (axis along the path near the mean) in 3-D. The
//! silhouette of the tube seen from the mean (square-root onsets) is known
//! in closed form — ball tangents in 2-D; small circles (balls) and
//! great-circle arcs (cylinder contact generators) in 3-D, kept where the
//! tangent point is not strictly inside another capsule — and is put at
//! panel ends, where a quadratic change of variables makes the integrand
//! analytic; globally adaptive Gauss–Kronrod (7, 15) bisects the rest,
//! including the kinks at rays through union edges. Each panel tests only
//! the primitives whose cone of directions meets it. The kinks (one per
//! joint on dense paths) make this slow at tight tolerances, so it runs
//! from `1e-4` down to the tolerance asked, a hundredfold at a time, within
//! [`TubeOptions::max_rays`]; the last converged run stands.
//!
//! Both sum `P` and `1 − P` from directly computed small terms where the
//! method allows: the rays sum each ray's outside share; the pieces give
//! `1 − P` as a difference, so when the mean is inside the tube and
//! `1 − P < 1e-8` the rays are used instead.
//!
//! Common to both, and unable to change the result beyond the stated bound:
//! capsules whose half-space bound `Φ̄(D_k/s)` (each capsule lies beyond a
//! plane at its distance `D_k` from the mean) is below `1e-13·min(P, 1−P)`
//! per capsule are culled (a rigorous lower bound — the ball around the
//! path point nearest the mean, and the ball around the mean when it is
//! outside — sets the first threshold; it is lowered and the sum redone when
//! the result shows `1 − P` smaller); segments are clipped to `40 s + R`
//! around the mean (the mass beyond is `< 1e-340`).
//!
//! # Error bound
//!
//! [`TubeProbability::error_estimate`] bounds the absolute error of `P` and
//! of `1 − P`; the quadrature stops once it is at most
//! `relative_tolerance · min(P, 1−P)` ([`TubeOptions`], default `1e-8`).
//! * Pieces: the sum of the panel estimates `|K − G|` (the error of the
//!   lower-order rule; the higher-order value is returned) of analytic
//!   integrands, plus the bounds of skipped items and the culled mass.
//! * Rays: `10 × Σ|K15 − G7|` plus the culled mass — kinks inside panels make
//!   the bare sum an estimate rather than a bound (it was seen to fall short
//!   up to 2×), hence the factor.
//!
//! Measured (tests/path_risk.rs): errors below the estimate on every scene,
//! below `1e-9` against a tolerance-`1e-12` run and an independent strip
//! quadrature (2-D), within the binomial tolerance of independent Monte
//! Carlo, below `1e-10` against the closed-form limits; the two methods agree
//! to their estimates. Bound as documented: `1e-8·min(P, 1 − P)` (pieces,
//! typical), `1e-6` absolute (rays within their budget).
//!
//! # When it fails or degrades
//!
//! * Invalid input (NaN, infinite, negative radius or variance, empty path)
//!   and dimensions other than 2 and 3 are errors ([`RiskError`]) naming the
//!   argument and its value.
//! * [`RiskError::NoConvergence`] when no run converged and the estimate is
//!   above `1e-6`; a converged ray run at a looser rung of the ladder is
//!   returned with its (larger than asked) estimate. Dense 3-D paths that
//!   overlap themselves (coils closer than `2R`) are the slow case: the
//!   budget bounds them at about a second, estimate `~1e-5`.
//! * The rays can miss a pocket of the tube that opens and closes between
//!   two union corners inside one panel without a tangent ray; its mass is
//!   at most its area times the density there.
//! * Inputs far larger than `s` (`|q − μ|/s` or `R/s` above ~`1e6`) lose
//!   the digits the coordinates themselves lack (a coordinate's rounding is
//!   `1e-16·|q|`, i.e. `1e-10 s` there).
//! * `s = 0` gives the indicator (`P = 1` iff the mean is in the closed
//!   tube); radius `0` gives `P = 0`; consecutive points closer than
//!   `1e-12 R` are merged.
//!
//! ```
//! use nalgebra::Vector2;
//! use pnf_core::risk::tube_probability;
//! let path = [Vector2::new(-3.0, 1.0), Vector2::new(3.0, 1.0)];
//! let p = tube_probability(&path, 0.5, &Vector2::zeros(), 0.25).unwrap();
//! assert!(p.probability > 0.0 && p.probability < 0.5);
//! assert!((p.probability + p.complement - 1.0).abs() < 1e-12);
//! ```

mod covariance;
mod geometry;
mod path_risk;
mod piece_mass;
mod pieces;
pub(crate) mod quadrature;
mod rays;
mod smooth;
mod solver;
mod tube_2d;
mod tube_3d;

pub use covariance::{HALF_WIDTH, SMALLEST_RATIO, tube_probability_cov};
pub use path_risk::{
    PathRisk, RiskObstacle, RiskObstacleCov, path_risk, path_risk_cov, path_risk_with,
    start_overlap_probability,
};

use crate::probability::{ProbabilityError, collision_probability};
use geometry::{Capsule, Tube};
use nalgebra::SVector;
use piece_mass::Accuracy;
use pieces::Pieces;
use quadrature::Estimate;
use thiserror::Error;

/// `P`, `1 − P` and the error estimate of one tube.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeProbability {
    /// `P(Y ∈ T)`, in `[0, 1]`.
    pub probability: f64,
    /// `1 − P`, summed directly (accurate where it is the small one).
    pub complement: f64,
    /// Estimated absolute error of either (quadrature plus culled mass).
    pub error_estimate: f64,
    /// Number of rays cast (the unit of work).
    pub rays: usize,
}

/// Which method [`tube_probability_with`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TubeMethod {
    /// The Voronoi pieces where the path allows them, else rays.
    #[default]
    Auto,
    /// Always the ray quadrature (the general method; slower on dense
    /// paths, used to cross-check the pieces).
    Rays,
}

/// Quadrature settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TubeOptions {
    /// Target of the error estimate relative to `min(P, 1 − P)`, in
    /// `[1e-14, 1e-2]`.
    pub relative_tolerance: f64,
    /// Panel budget of the (outer) adaptive quadrature, at least 64; the 3-D
    /// outer and inner integrals each get an eighth of it.
    pub max_panels: usize,
    /// Work budget of the ray quadrature (rays cast, at least 1000): past
    /// it the rays return their estimate with its (larger than asked)
    /// error estimate, an error only above `1e-6`.
    pub max_rays: usize,
    /// The method.
    pub method: TubeMethod,
}

impl Default for TubeOptions {
    fn default() -> Self {
        Self {
            relative_tolerance: 1e-8,
            max_panels: 20_000,
            max_rays: 2_000_000,
            method: TubeMethod::Auto,
        }
    }
}

impl TubeOptions {
    /// Checks the ranges documented on the fields.
    pub fn validate(&self) -> Result<(), RiskError> {
        let t = self.relative_tolerance;
        if !(t.is_finite() && (1e-14..=1e-2).contains(&t)) {
            return Err(invalid("options.relative_tolerance", "in [1e-14, 1e-2]", t));
        }
        if self.max_panels < 64 {
            return Err(invalid(
                "options.max_panels",
                ">= 64",
                self.max_panels as f64,
            ));
        }
        if self.max_rays < 1000 {
            return Err(invalid("options.max_rays", ">= 1000", self.max_rays as f64));
        }
        Ok(())
    }
}

/// Why a tube probability could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RiskError {
    /// An argument is out of its domain.
    #[error("{name} must be {requirement}, got {value}")]
    InvalidArgument {
        /// The argument, e.g. `path[3][1]` or `obstacles[2].variance`.
        name: String,
        /// What it must satisfy.
        requirement: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The path has no points.
    #[error("path must have at least one point")]
    EmptyPath,
    /// Only dimensions 2 and 3 are implemented.
    #[error("tube probabilities are implemented for dimensions 2 and 3, got {0}")]
    UnsupportedDimension(usize),
    /// The quadrature spent its panel budget with an error estimate above
    /// `1e-6` (not observed on valid scenes).
    #[error(
        "tube quadrature did not converge: error estimate {error_estimate:e} after {panels} panels (P ≈ {probability})"
    )]
    NoConvergence {
        /// The estimate reached.
        probability: f64,
        /// Its error estimate.
        error_estimate: f64,
        /// Panels used.
        panels: usize,
    },
    /// A per-instant collision probability failed.
    #[error(transparent)]
    Probability(#[from] ProbabilityError),
}

pub(crate) fn invalid(name: impl Into<String>, requirement: &'static str, value: f64) -> RiskError {
    RiskError::InvalidArgument {
        name: name.into(),
        requirement,
        value,
    }
}

/// Above this estimate an unconverged quadrature is an error.
const FAILURE_ERROR: f64 = 1e-6;

/// The ray quadrature's `Σ|K15 − G7|` was seen to fall short of the actual
/// error by up to 2× where union edges (kinks) sit inside panels: it is
/// reported multiplied by this, and the rays are run to the tolerance
/// divided by it.
const RAY_SAFETY: f64 = 10.0;

/// Culled mass per capsule relative to `min(P, 1 − P)`.
const CULL_RELATIVE: f64 = 1e-13;

/// `P(Y ∈ path ⊕ ball(radius))` for `Y ~ N(mean, variance·I_N)` and its
/// complement, with the default [`TubeOptions`] (module docs for the
/// method and its error bound).
///
/// Fails with [`RiskError`] for an empty path, a non-finite coordinate,
/// a negative or non-finite radius or variance, or `N ∉ {2, 3}`.
///
/// ```
/// use nalgebra::Vector3;
/// use pnf_core::probability::collision_probability;
/// use pnf_core::risk::tube_probability;
/// // A one-point path is a ball: the per-instant probability.
/// let q = Vector3::new(1.0, 2.0, 0.5);
/// let p = tube_probability(&[q], 1.5, &Vector3::zeros(), 2.0).unwrap();
/// let f = collision_probability(3, q.norm(), 1.5, 2.0).unwrap();
/// assert!((p.probability - f.probability).abs() < 1e-9);
/// ```
pub fn tube_probability<const N: usize>(
    path: &[SVector<f64, N>],
    radius: f64,
    mean: &SVector<f64, N>,
    variance: f64,
) -> Result<TubeProbability, RiskError> {
    tube_probability_with(path, radius, mean, variance, &TubeOptions::default())
}

/// [`tube_probability`] with explicit [`TubeOptions`] (which are checked).
pub fn tube_probability_with<const N: usize>(
    path: &[SVector<f64, N>],
    radius: f64,
    mean: &SVector<f64, N>,
    variance: f64,
    options: &TubeOptions,
) -> Result<TubeProbability, RiskError> {
    options.validate()?;
    check_path(path)?;
    check_non_negative("radius", radius)?;
    check_vector("mean", mean)?;
    check_non_negative("variance", variance)?;
    match N {
        2 => solver::solve::<N, 2>(path, radius, mean, variance, options),
        3 => solver::solve::<N, 3>(path, radius, mean, variance, options),
        _ => Err(RiskError::UnsupportedDimension(N)),
    }
}

pub(crate) fn check_path<const N: usize>(path: &[SVector<f64, N>]) -> Result<(), RiskError> {
    if path.is_empty() {
        return Err(RiskError::EmptyPath);
    }
    for (i, point) in path.iter().enumerate() {
        for (j, x) in point.iter().enumerate() {
            if !x.is_finite() {
                return Err(invalid(format!("path[{i}][{j}]"), "finite", *x));
            }
        }
    }
    Ok(())
}

pub(crate) fn check_non_negative(name: &str, value: f64) -> Result<(), RiskError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(invalid(name, "finite and >= 0", value))
    }
}

pub(crate) fn check_vector<const N: usize>(
    name: &str,
    v: &SVector<f64, N>,
) -> Result<(), RiskError> {
    for (j, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(invalid(format!("{name}[{j}]"), "finite", *x));
        }
    }
    Ok(())
}

fn exact(inside: bool) -> TubeProbability {
    TubeProbability {
        probability: if inside { 1.0 } else { 0.0 },
        complement: if inside { 0.0 } else { 1.0 },
        error_estimate: 0.0,
        rays: 0,
    }
}
