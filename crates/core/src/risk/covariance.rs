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
//! directly. The integrand is analytic in `w` (a Gaussian smoothing of an
//! indicator at scale `√λ_min`), so tensor Gauss–Hermite rules converge
//! geometrically, at a rate set by the anisotropy `a_j/√λ_min`: orders 8,
//! 16, 32, 64 per coordinate are tried, each compared with the previous,
//! and the first within the goal is returned (nodes whose weight is below
//! 1 % of the goal over the node count are bounded by their weight instead
//! of evaluated). Where none is (strong
//! anisotropy, sharp tails), each coordinate is integrated over `[−W, W]`,
//! `W =` [`HALF_WIDTH`], by the adaptive Gauss–Kronrod (7, 15) driver of
//! the ray quadrature with the inner errors carried along.
//!
//! Error bound: Gauss–Hermite: the difference to the previous order plus
//! the weighted inner estimates (an estimate, not a bound: the difference
//! of two orders of a geometrically converging rule bounds the error of
//! the lower one). Adaptive: the outer quadrature's panel estimates plus
//! the weighted inner estimates plus the truncated mass `2Φ̄(W)` per
//! coordinate. Each
//! level runs at a tenth of the tolerance of the level around it (the
//! isotropic tube measures at a hundredth in 3-D), so that the inner
//! errors, which bisection cannot reduce, stay below the outer goal; each
//! coordinate gets at most 64 panels.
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

use super::quadrature::{Integrand, Sample, Target, integrate_both, start_panels};
use super::{RiskError, TubeOptions, TubeProbability, invalid, tube_probability_with};
use nalgebra::{SMatrix, SVector};

/// Half-width of each standard normal coordinate's range: the truncated
/// mass is `2Φ̄(10) ≈ 1.5e-23` per coordinate (added to the error).
pub const HALF_WIDTH: f64 = 10.0;

/// The smallest eigenvalue of `Σ` must be at least this fraction of the
/// largest.
pub const SMALLEST_RATIO: f64 = 1e-6;

/// Panel budget of each coordinate's quadrature (the integrand is
/// analytic: a few dozen panels reach 1e-14 unless the anisotropy is
/// extreme).
const PANELS_PER_LEVEL: usize = 64;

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
    let eigen = nalgebra::SymmetricEigen::new(nalgebra::DMatrix::from_column_slice(
        N,
        N,
        covariance.as_slice(),
    ));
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
        options: *options,
        rays: 0,
    };
    let result = match hermite(&mut conditional, mean)? {
        Some(level) => level,
        None => conditional.integrate(*mean, 0)?,
    };
    Ok(TubeProbability {
        probability: result.inside.clamp(0.0, 1.0),
        complement: result.outside.clamp(0.0, 1.0),
        error_estimate: result.error,
        rays: conditional.rays,
    })
}

/// The Gauss–Hermite orders tried, each against the previous one.
const HERMITE_ORDERS: [usize; 7] = [8, 12, 16, 24, 32, 48, 64];

/// Nodes and weights of the `n`-point Gauss–Hermite rule for the standard
/// normal weight `φ` (Golub–Welsch: the eigenvalues of the Jacobi matrix
/// with off-diagonal `√k` are the nodes, the squared first eigenvector
/// components the weights; they sum to 1).
fn build_hermite_rule(n: usize) -> (Vec<f64>, Vec<f64>) {
    let jacobi = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| {
        if i + 1 == j || j + 1 == i {
            (i.max(j) as f64).sqrt()
        } else {
            0.0
        }
    });
    let eigen = nalgebra::SymmetricEigen::new(jacobi);
    let nodes: Vec<f64> = eigen.eigenvalues.iter().copied().collect();
    let weights: Vec<f64> = (0..n)
        .map(|k| eigen.eigenvectors[(0, k)] * eigen.eigenvectors[(0, k)])
        .collect();
    (nodes, weights)
}

/// The tensor Gauss–Hermite rules of [`HERMITE_ORDERS`] over the
/// anisotropic coordinates, each order compared with the previous: the
/// first whose difference (plus the weighted inner errors) is within the
/// goal is returned, its error estimate that difference. `None`: no
/// order converged (the adaptive quadrature takes over).
/// The rules of [`HERMITE_ORDERS`], built once (an eigen-decomposition
/// of up to 64 × 64 each).
fn hermite_rules() -> &'static [(Vec<f64>, Vec<f64>)] {
    static RULES: std::sync::OnceLock<Vec<(Vec<f64>, Vec<f64>)>> = std::sync::OnceLock::new();
    RULES.get_or_init(|| {
        HERMITE_ORDERS
            .iter()
            .map(|&n| build_hermite_rule(n))
            .collect()
    })
}

fn hermite<const N: usize>(
    conditional: &mut Conditional<'_, N>,
    mean: &SVector<f64, N>,
) -> Result<Option<Level>, RiskError> {
    let tube_options = TubeOptions {
        relative_tolerance: (conditional.options.relative_tolerance * 0.1).max(1e-14),
        ..conditional.options
    };
    let mut previous: Option<Level> = None;
    for (n, (nodes, weights)) in HERMITE_ORDERS.iter().copied().zip(hermite_rules()) {
        let dims = conditional.directions.len();
        let total = n.pow(dims as u32);
        // Weights below this are bounded (their sum stays below 1 % of
        // the goal of the previous order's estimate).
        let skip = previous.map_or(0.0, |p| {
            0.01 * conditional.options.relative_tolerance * p.inside.min(p.outside) / total as f64
        });
        let mut level = Level {
            inside: 0.0,
            outside: 0.0,
            error: 0.0,
        };
        for index in 0..total {
            let mut shifted = *mean;
            let mut weight = 1.0;
            let mut rest = index;
            for direction in conditional.directions {
                let k = rest % n;
                rest /= n;
                shifted += direction * nodes[k];
                weight *= weights[k];
            }
            // A node whose weight cannot matter is bounded, not computed:
            // its contribution lies in [0, w] for either integral (the
            // extreme nodes, with means far out, are the costly ones).
            if weight <= skip {
                level.inside += 0.5 * weight;
                level.outside += 0.5 * weight;
                level.error += 0.5 * weight;
                continue;
            }
            let p = tube_probability_with(
                conditional.path,
                conditional.radius,
                &shifted,
                conditional.variance,
                &tube_options,
            )?;
            conditional.rays += p.rays;
            level.inside += weight * p.probability;
            level.outside += weight * p.complement;
            level.error += weight * p.error_estimate;
        }
        if let Some(before) = previous {
            // Each integral to the tolerance relative to itself (the small
            // one carries the digits that matter; the large one's rounding
            // alone may exceed a goal relative to the small one).
            let tolerance = conditional.options.relative_tolerance;
            let change_in = (level.inside - before.inside).abs();
            let change_out = (level.outside - before.outside).abs();
            if change_in + level.error <= tolerance * level.inside
                && change_out + level.error <= tolerance * level.outside
            {
                level.error += change_in.max(change_out);
                return Ok(Some(level));
            }
        }
        previous = Some(level);
    }
    Ok(None)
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
        // Each level asks a tenth of its tolerance from the one inside: the
        // inner errors add up in the outer estimate, which bisection cannot
        // reduce, so they must sit well below its goal.
        let tolerance =
            |depth: usize| (self.options.relative_tolerance * 0.1f64.powi(depth as i32)).max(1e-14);
        if depth == self.directions.len() {
            let options = TubeOptions {
                relative_tolerance: tolerance(depth),
                ..self.options
            };
            let p = tube_probability_with(self.path, self.radius, &mean, self.variance, &options)?;
            self.rays += p.rays;
            return Ok(Level {
                inside: p.probability,
                outside: p.complement,
                error: p.error_estimate,
            });
        }
        let target = Target {
            relative: tolerance(depth),
            floor: 0.0,
            max_panels: PANELS_PER_LEVEL,
        };
        let panels = start_panels(
            -HALF_WIDTH,
            HALF_WIDTH,
            &[0.0],
            false,
            false,
            HALF_WIDTH,
            |_, _| (),
        );
        let mut axis = Axis {
            conditional: self,
            mean,
            depth,
        };
        let estimate = integrate_both(&mut axis, panels, target)?;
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
