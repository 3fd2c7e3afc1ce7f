//! The tube measure under a **full covariance**: `P(Y ∈ path ⊕ ball(R))`
//! for `Y ~ N(μ, Σ)` (docs/risk.md, docs/covariance.md).
//!
//! The rule. Split `Σ = λ_min I + D` with `D = Σ_j (λ_j − λ_min) v_j v_jᵀ`
//! positive semi-definite of rank at most `N − 1` (`λ_j, v_j` the
//! eigenpairs). Then `Y = μ + W + √λ_min Z` with `W ~ N(0, D)` and `Z ~
//! N(0, I)` independent, so
//!
//! ```text
//! P = E_W[ P_iso(μ + W; λ_min) ] = ∫ φ(w) P_iso(μ + Σ_j a_j w_j v_j; λ_min) dw,
//! a_j = √(λ_j − λ_min),
//! ```
//!
//! an expectation of the isotropic tube measure ([`super::tube_probability_with`],
//! with its own error bound) over one (2-D) or two (3-D) standard normal
//! coordinates. The same holds for `1 − P` with `1 − P_iso`, summed
//! directly. Each coordinate is integrated over `[−W, W]`, `W =`
//! [`HALF_WIDTH`], by the adaptive Gauss–Kronrod (7, 15) driver of the ray
//! quadrature with the inner errors carried along; the outer integrand is
//! analytic in `w` (a Gaussian smoothing of an indicator at scale
//! `√λ_min`), so the rule converges geometrically, at a rate set by the
//! anisotropy `a_j/√λ_min`.
//!
//! Error bound: the outer quadrature's panel estimates plus the weighted
//! inner estimates plus the truncated mass `2Φ̄(W)` per coordinate.
//!
//! When it fails or degrades:
//! * a `Σ` that is not symmetric, has a non-finite entry or a negative
//!   eigenvalue is an [`RiskError::InvalidArgument`] naming the entry;
//! * the smallest eigenvalue must be at least [`SMALLEST_RATIO`] of the
//!   largest (the isotropic part carries the smoothing; below that the
//!   integrand is nearly an indicator in `w` and the cost grows without
//!   bound) — an error naming the ratio, not a slow answer;
//! * the cost is the number of isotropic tube measures: about 30–100 in
//!   2-D, their square in 3-D (measured in BENCHMARKS.md);
//! * an exactly isotropic `Σ = s² I` is the isotropic measure, bit for bit.

use super::quadrature::{Integrand, Sample, Target, integrate, start_panels};
use super::{RiskError, TubeOptions, TubeProbability, invalid, tube_probability_with};
use nalgebra::{SMatrix, SVector};

/// Half-width of each standard normal coordinate's range: the truncated
/// mass is `2Φ̄(10) ≈ 1.5e-23` per coordinate (added to the error).
pub const HALF_WIDTH: f64 = 10.0;

/// The smallest eigenvalue of `Σ` must be at least this fraction of the
/// largest.
pub const SMALLEST_RATIO: f64 = 1e-6;

/// `2Φ̄(HALF_WIDTH)`.
const TRUNCATED: f64 = 1.523_970_604_832_105e-23;

/// `1/√(2π)`.
const INV_SQRT_TAU: f64 = 0.398_942_280_401_432_7;

/// `P(Y ∈ path ⊕ ball(radius))` and its complement for `Y ~ N(mean,
/// covariance)` (module docs), with the accuracy of `options`.
///
/// Fails on an empty or non-finite path, a negative radius, an invalid
/// covariance (named), an eigenvalue ratio beyond `1/`[`SMALLEST_RATIO`],
/// or `N ∉ {2, 3}`.
///
/// ```
/// use nalgebra::{Matrix2, Vector2};
/// use pnf_core::risk::{TubeOptions, tube_probability_cov, tube_probability_with};
/// let path = [Vector2::new(-3.0, 1.0), Vector2::new(3.0, 1.0)];
/// let options = TubeOptions { relative_tolerance: 1e-6, ..TubeOptions::default() };
/// // s²I gives the isotropic measure exactly.
/// let iso = tube_probability_with(&path, 0.5, &Vector2::zeros(), 0.25, &options).unwrap();
/// let full = tube_probability_cov(&path, 0.5, &Vector2::zeros(), &(Matrix2::identity() * 0.25), &options).unwrap();
/// assert_eq!(iso.probability, full.probability);
/// // Uncertainty across the path (y) raises the risk over that along it (x).
/// let across = Matrix2::new(0.05, 0.0, 0.0, 0.6);
/// let along = Matrix2::new(0.6, 0.0, 0.0, 0.05);
/// let p_across = tube_probability_cov(&path, 0.5, &Vector2::zeros(), &across, &options).unwrap();
/// let p_along = tube_probability_cov(&path, 0.5, &Vector2::zeros(), &along, &options).unwrap();
/// assert!(p_across.probability > p_along.probability);
/// ```
pub fn tube_probability_cov<const N: usize>(
    path: &[SVector<f64, N>],
    radius: f64,
    mean: &SVector<f64, N>,
    covariance: &SMatrix<f64, N, N>,
    options: &TubeOptions,
) -> Result<TubeProbability, RiskError> {
    options.validate()?;
    super::check_path(path)?;
    super::check_non_negative("radius", radius)?;
    super::check_vector("mean", mean)?;
    check_covariance("covariance", covariance)?;
    if !(N == 2 || N == 3) {
        return Err(RiskError::UnsupportedDimension(N));
    }
    let isotropic = (0..N).all(|i| {
        (0..N).all(|j| {
            if i == j {
                covariance[(i, j)] == covariance[(0, 0)]
            } else {
                covariance[(i, j)] == 0.0
            }
        })
    });
    if isotropic {
        return tube_probability_with(path, radius, mean, covariance[(0, 0)], options);
    }
    let eigen =
        nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_column_slice(N, N, covariance.as_slice()));
    let mut order: Vec<usize> = (0..N).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[a].total_cmp(&eigen.eigenvalues[b]));
    let smallest = eigen.eigenvalues[order[0]];
    let largest = eigen.eigenvalues[order[N - 1]];
    if smallest < -1e-14 * largest.abs() {
        return Err(invalid(
            "covariance (smallest eigenvalue)",
            "finite and >= 0 (positive semi-definite)",
            smallest,
        ));
    }
    if smallest < SMALLEST_RATIO * largest {
        return Err(invalid(
            "covariance (smallest/largest eigenvalue)",
            ">= 1e-6 for the tube measure",
            smallest.max(0.0) / largest,
        ));
    }
    let directions: Vec<SVector<f64, N>> = order[1..]
        .iter()
        .filter_map(|&j| {
            let excess = eigen.eigenvalues[j] - smallest;
            (excess > 0.0).then(|| {
                SVector::<f64, N>::from_iterator(eigen.eigenvectors.column(j).iter().copied())
                    * excess.sqrt()
            })
        })
        .collect();
    let mut conditional = Conditional {
        path,
        radius,
        variance: smallest,
        directions: &directions,
        options: TubeOptions {
            max_panels: (options.max_panels / 8).max(64),
            ..*options
        },
        rays: 0,
    };
    let result = conditional.integrate(*mean, 0)?;
    Ok(TubeProbability {
        probability: result.inside.clamp(0.0, 1.0),
        complement: result.outside.clamp(0.0, 1.0),
        error_estimate: result.error,
        rays: conditional.rays,
    })
}

/// Checks a covariance: finite entries, symmetric to rounding.
pub(crate) fn check_covariance<const N: usize>(
    name: &str,
    covariance: &SMatrix<f64, N, N>,
) -> Result<(), RiskError> {
    for i in 0..N {
        for j in 0..N {
            let x = covariance[(i, j)];
            if !x.is_finite() {
                return Err(invalid(format!("{name}[{i}][{j}]"), "finite", x));
            }
            let y = covariance[(j, i)];
            if (x - y).abs() > 1e-12 * (x.abs() + y.abs()) {
                return Err(invalid(
                    format!("{name}[{i}][{j}] - {name}[{j}][{i}]"),
                    "0 (symmetric)",
                    x - y,
                ));
            }
        }
    }
    Ok(())
}

/// The integrals of one level: `∫ φ(w)·P`, `∫ φ(w)·(1 − P)`, error.
#[derive(Debug, Clone, Copy)]
struct Level {
    inside: f64,
    outside: f64,
    error: f64,
}

/// The nested expectation over the anisotropic coordinates.
struct Conditional<'a, const N: usize> {
    path: &'a [SVector<f64, N>],
    radius: f64,
    variance: f64,
    directions: &'a [SVector<f64, N>],
    options: TubeOptions,
    rays: usize,
}

impl<const N: usize> Conditional<'_, N> {
    /// The expectation over coordinates `depth..` with the mean shifted to
    /// `mean` by the outer ones.
    fn integrate(&mut self, mean: SVector<f64, N>, depth: usize) -> Result<Level, RiskError> {
        if depth == self.directions.len() {
            let p = tube_probability_with(
                self.path,
                self.radius,
                &mean,
                self.variance,
                &self.options,
            )?;
            self.rays += p.rays;
            return Ok(Level {
                inside: p.probability,
                outside: p.complement,
                error: p.error_estimate,
            });
        }
        let target = Target {
            relative: self.options.relative_tolerance,
            floor: 0.0,
            max_panels: self.options.max_panels,
        };
        let panels = start_panels(-HALF_WIDTH, HALF_WIDTH, &[0.0], false, false, HALF_WIDTH, |_, _| ());
        let mut axis = Axis {
            conditional: self,
            mean,
            depth,
        };
        let estimate = integrate(&mut axis, panels, target)?;
        Ok(Level {
            inside: estimate.inside,
            outside: estimate.outside,
            error: estimate.error + TRUNCATED,
        })
    }
}

/// One coordinate's integrand.
struct Axis<'c, 'a, const N: usize> {
    conditional: &'c mut Conditional<'a, N>,
    mean: SVector<f64, N>,
    depth: usize,
}

impl<const N: usize> Integrand for Axis<'_, '_, N> {
    type Context = ();
    fn restrict(&self, _: &(), _: f64, _: f64) {}
    fn exact(&self, _: &(), _: f64, _: f64) -> Option<(f64, f64)> {
        None
    }
    fn sample(&mut self, w: f64, _: &()) -> Result<Sample, RiskError> {
        let weight = INV_SQRT_TAU * (-0.5 * w * w).exp();
        let shifted = self.mean + self.conditional.directions[self.depth] * w;
        let inner = self.conditional.integrate(shifted, self.depth + 1)?;
        Ok(Sample {
            inside: weight * inner.inside,
            outside: weight * inner.outside,
            error: weight * inner.error,
        })
    }
}
