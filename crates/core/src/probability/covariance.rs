//! Collision probability for a Gaussian with a full covariance matrix.
//!
//! `p = P(|X| ≤ R)` for `X ~ N(g, Σ)` in 2-D and 3-D, with `q = 1 − p`
//! computed directly and the gradient `∂p/∂g` from the same evaluation
//! ([`collision_probability_cov2`], [`collision_probability_cov3`]).
//!
//! # Method
//!
//! The ball is rotation invariant, so in the eigenbasis of `Σ = V Λ Vᵀ`
//! (`λ₁ ≤ λ₂ ≤ λ₃`; 2-D: one exact Jacobi rotation, `symmetric_eigen2`;
//! 3-D: cyclic Jacobi rotations, `symmetric_eigen3`) the coordinates
//! `Y = Vᵀ X` are independent normals with means `m = Vᵀ g` and variances
//! `λ_j`. Conditioning on the coordinate with the **smallest** variance,
//! `y₁`, leaves the others' probability of the slice in closed form (2-D:
//! a chord of half-length `h = √(R² − y₁²)`, `D = Φ((h − m₂)/σ₂) −
//! Φ((−h − m₂)/σ₂)`) or as the 2-D routine itself (3-D: a disc of radius
//! `√(R² − y₁²)`). Conditioning on the smallest variance is the choice that
//! makes the degenerate limit continuous: as `λ₁ → 0` the outer Gaussian
//! becomes a point mass and the integral the point evaluation at `y₁ = m₁`,
//! which is exactly what `λ₁ = 0` (within `64·eps·λ_max`) computes; the
//! outer integrand's narrow feature has a known place (`m₁ ± kσ₁`) to put
//! breakpoints at, while the inner variances are the larger ones.
//!
//! The outer integral is taken in `θ` with `y₁ = R cos θ`, `h = R sin θ`,
//! `θ ∈ [0, π]`: the chord's square-root end singularities disappear and the
//! integrand is analytic, so a globally adaptive Gauss–Kronrod (7, 15) rule
//! converges geometrically. Start panels are cut where the integrand can
//! change on a small scale (`y₁ = m₁ + kσ₁`, `h = |m₂| + kσ₂`, boundary
//! layers at the chord ends of width `min(σ₁, λ₁/(|m₁| − R))` and `σ₂`).
//!
//! * `p = ∫₀^π φ_{σ₁}(R cos θ − m₁) R sin θ D(R sin θ) dθ`;
//! * `q = Q((R − m₁)/σ₁) + Q((R + m₁)/σ₁) + ∫₀^π φ_{σ₁}(…) R sin θ
//!   [Q(u) + Q(−l)] dθ` (`u, l = (±h − m₂)/σ₂`): all terms positive, so
//!   `q` keeps its relative accuracy where `p ≈ 1`;
//! * `∂p/∂m₁ = −∫ φ_{σ₁}(…) D_h R cos θ dθ` (integrated by parts, so no
//!   `(y₁ − m₁)/λ₁` weight cancels when `σ₁` is small), `∂p/∂m₂ = ∫
//!   φ_{σ₁}(…) R sin θ ∂D/∂m₂ dθ`, and `∂p/∂R = ∫ φ_{σ₁}(…) R D_h dθ` (the
//!   3-D outer integral needs it for the slice radius); `∂p/∂g = V ∂p/∂m`.
//!
//! Every factor is formed in log space (`ln Q` from `erfcx`, `ln(Φ(u) −
//! Φ(l))` without cancellation in either tail: for narrow chords, `(u −
//! l)·max(|u|, |l|) ≤ 1`, by 8-point Gauss–Legendre on `φ` with the width
//! `u − l = 2h/σ₂` taken exactly, not as the difference of the rounded
//! `u`, `l`), so `p` and `q` keep their relative accuracy down to about
//! 1e-300. The adaptive rule stops when the summed `|K15 − G7|` estimates
//! are below a tolerance of `p`, of `q`, of `∂p/∂R` and of `∫|∂p/∂m|` (the
//! gradient's error is relative to the integral of its integrand's modulus,
//! the Euclidean norm of the components' moduli formed without squaring
//! them, which equals `|∇p|` except where symmetry cancels it). The
//! tolerance is the attainable accuracy `max(1e-14, 4·eps·R/σ₁ +
//! 16·eps·|ln scale|)`: the rounding of `y₁ = R cos θ` relative to `σ₁`
//! and of exponents of size `|ln scale|` make the samples noisy at that
//! level (the accuracy target `max(1e-12, 16·eps·cond)` of the tests);
//! 3-D adds the slices' own tolerance and noise. Scales below `2.2e-294`
//! count as that (absolute error `2.2e-308`). Of `p` and `q` the larger
//! is returned as one minus the smaller (whose absolute error is the
//! smaller). After 400 panels a result
//! within 100 tolerances is returned (not reached on any tested input),
//! else [`CovarianceError::NoConvergence`].
//!
//! Before these noise terms (and the norm without squares), the tolerance
//! `1e-14` was unreachable in the tails: the gradient scale underflowed to
//! 0 once the moduli fell below 1e-154 (1 % of the benchmark-range inputs
//! in 2-D, the slices of deep-inside 3-D problems), the rounding of the
//! exponents kept estimates near `eps·|ln p|`, and narrow chords lost
//! `eps·u/(u − l)`; `tests/covariance_fast.rs` sweeps ratios 1…1e6,
//! smallest stds 1e-5…10 R and offsets from the centre to 30 largest stds
//! outside and asserts that no input is refused.
//!
//! Exactly isotropic `Σ = s² I` (zero off-diagonal entries, equal diagonal)
//! is routed to [`collision_probability`]; far tails
//! (`|(|g| − R)|/σ_max > √n + 37.2`) return exact 0/1 as there.
//!
//! # Fast path
//!
//! With every eigenvalue positive, fixed-grid rules (`covariance_fast`) are
//! tried first and the adaptive rule above is the fallback wherever they
//! cannot certify their accuracy. Nodes come from one table of
//! `cos, sin (2πj/3072)`; a level of `N` intervals (`2^k` or `3·2^k`) is
//! evaluated together with its half and quarter levels (every second and
//! fourth node), and accepted when the error estimated from those three
//! (see `certified`: Bailey's `exp(d₁²/d₂)` with its rate capped, or the
//! geometric `e₁²/e₂` for the polar rule) is below `1e-15` (polar `1e-14`)
//! of the same scales as the adaptive rule (`p`, `q`, `∂p/∂R`, `∫|∇p|`);
//! else `N` doubles, up to a cap, then the adaptive rule. The start level
//! is `c/w` with `w = 1/√(R(R + |m₁|)/s₁² + R(R + |m₂|)/s₂²)` the narrowest
//! Gaussian width the integrand's exponent can have in `θ`, so no feature
//! hides between the nodes (`c` = 5.4 in 2-D, 6.8 for the slices and 8 for
//! the outer rule of 3-D, and at least 16, 12 and 8 intervals: the values
//! with the fewest instructions on the benchmark inputs, trading
//! first-level failures against larger levels). Factors are formed in
//! linear space, scaled by `e^{−S}` with `S` the largest node exponent (a
//! first pass), so tails keep their relative accuracy without logarithms;
//! nodes whose exponent is `55` below `S` are skipped.
//!
//! * **2-D chord rule** — the θ-integrals above, whose integrands extend to
//!   even `2π`-periodic analytic functions (`D` is odd in `h`), by the
//!   trapezoid rule `(π/N) Σ'`: with `μ = |m₂|`, `u = (h − μ)/s₂`,
//!   `β = (h + μ)/s₂`, `E_u = e^{−a²/2 − u²/2 − S}`, `E_b = e^{−a²/2 − β²/2 −
//!   S}`, `E_a = e^{−a²/2 − S}`: `p = e^S (π/N)/(s₁√(2π)) Σ' h D̃` with
//!   `D̃ = ½(erfcx(−u/√2) E_u − erfcx(β/√2) E_b)` for `u ≤ 0` and
//!   `D̃ = ½(E_a erf(u/√2) + E_a erf(β/√2))` for `u > 0` (`E_a erf(z) =
//!   E_a − erfcx(z)·E` from the node's own exponentials, Cody's rational
//!   `erf` below 0.47); `∂p/∂m₁ = −e^S R (π/N)/(2πs₁s₂) Σ' (E_u + E_b) cos θ`,
//!   `∂p/∂m₂ = sgn(m₂) e^S (π/N)/(2πs₁s₂) Σ' h (E_b − E_u)`, `∂p/∂R = e^S R (π/N)
//!   /(2πs₁s₂) Σ' (E_u + E_b)`. `q = 1 − p` where `q ≥ 1/64` (its relative
//!   error is then at most 64 times `p`'s); below that the polar rule;
//!   `1 − p` again as a last resort down to `q = 1e-3`.
//! * **2-D polar rule** about the mean (`|m| < R`): with `y = m + r (s₁ cos α,
//!   s₂ sin α)`, `r` has density `r e^{−r²/2}` independently of the uniform
//!   `α`, so exactly `q = ⟨e^{−r₊²/2}⟩_α` and `p = ⟨−expm1(−r₊²/2)⟩_α`
//!   (both positive-term), `r₊ = (√(B² − AC) − B)/A` (as `−C/(B + √…)` for
//!   `B ≥ 0`), `A = s₁²cos²α + s₂²sin²α`, `B = m₁s₁cos α + m₂s₂sin α`,
//!   `C = |m|² − R²`; from `∂r₊/∂m = −Y/(Y·Se) = −Y/√(B² − AC)` (`Y` the
//!   exit point), `∂p/∂m = −⟨r₊e^{−r₊²/2} Y/√(B² − AC)⟩` and `∂p/∂R =
//!   ⟨r₊e^{−r₊²/2} R/√(B² − AC)⟩`. The integrands have poles at
//!   `Im α = ±atanh(s₁/s₂)`, so the trapezoid rule starts at `36/atanh(s₁/s₂)`
//!   directions. Used when the chord rule finds `q < 1/64`, and first when
//!   the depth `(R − |m|)/s₂ ≥ √(2 ln 64)` makes that certain.
//! * **3-D, first** — Laplace inversion of the moment generating function of
//!   `Σ λ_j (Z_j + b_j)²` on a Talbot-type contour through the saddle point
//!   (`covariance_contour`, whose module doc has the method and its
//!   certification): a 1-D integral, so its cost does not grow as `σ₁/R`
//!   shrinks; about 37 nodes on the benchmark range. Where it cannot certify
//!   (none of the benchmark inputs; some far outside that range), the
//!   nested rule below.
//! * **3-D** — Fejér's second rule in `y₁ ∈ (−R, R)` (nodes `R cos(kπ/N)`):
//!   `p = ∫ φ₁ P₂(ρ) dy₁`, `q = Q((R − m₁)/s₁) + Q((R + m₁)/s₁) + ∫ φ₁ Q₂(ρ)
//!   dy₁`, `∂p/∂m₁ = −∫ φ₁ y₁ (∂P₂/∂ρ)/ρ dy₁` (by parts), `∂p/∂m₂,₃ = ∫ φ₁
//!   ∂P₂/∂m₂,₃ dy₁`, `ρ = √(R² − y₁²)`; `P₂` is even in `ρ`, so all are
//!   analytic in `y₁` and need no substitution. The slice values `P₂, Q₂,
//!   ∂P₂` come from the 2-D fast rules (their scaled mantissas combined with
//!   the outer exponent, so both tails keep relative accuracy); slices whose
//!   bound `φ₁·(1, 1, R/(s₂s₃) + 1/s₂)` is `e^{−55}` below the largest core
//!   term are skipped. `q` is direct here, never `1 − p`.
//!
//! `tests/covariance_fast.rs` compares the fast path with the adaptive
//! routine (`collision_probability_cov2/3_adaptive`) on 6000 random inputs
//! in and beyond the benchmark range and checks the routing boundaries.
//!
//! Cost (`BENCHMARKS.md`, quiet machine): about 0.93 µs in 2-D and 1.85 µs
//! in 3-D on the benchmark range (the nested 3-D rule alone: ~46 µs); the
//! adaptive fallback, a few hundred integrand samples in 2-D (~100 µs),
//! milliseconds in 3-D (it nests the 2-D routine).

use super::covariance_fast::{self as fast, unscale};
use super::{ProbabilityError, collision_probability};
use nalgebra::{Matrix2, Matrix3, SVector, Vector2, Vector3};
use thiserror::Error;

/// `p`, `q = 1 − p` and `∂p/∂g` at one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CovarianceProbability<const N: usize> {
    /// `p = P(|X| ≤ R)`, in `[0, 1]`.
    pub probability: f64,
    /// `q = 1 − p`, computed directly.
    pub complement: f64,
    /// `∂p/∂g`, the gradient with respect to the mean offset.
    pub gradient: SVector<f64, N>,
}

/// Why a full-covariance collision probability could not be evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum CovarianceError {
    /// The radius must be finite and positive.
    #[error("radius must be finite and > 0, got {0}")]
    InvalidRadius(f64),
    /// An offset component is not finite.
    #[error("offset component {index} must be finite, got {value}")]
    InvalidOffset {
        /// Zero-based component.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A covariance entry is not finite.
    #[error("covariance entry ({row}, {column}) must be finite, got {value}")]
    InvalidCovariance {
        /// Zero-based row.
        row: usize,
        /// Zero-based column.
        column: usize,
        /// Its value.
        value: f64,
    },
    /// `Σ` is not symmetric within `1e-12·max|Σ_ij|`.
    #[error(
        "covariance is not symmetric: entry ({row}, {column}) = {upper} but ({column}, {row}) = {lower}"
    )]
    NotSymmetric {
        /// Zero-based row of the upper entry.
        row: usize,
        /// Zero-based column of the upper entry.
        column: usize,
        /// `Σ[row][column]`.
        upper: f64,
        /// `Σ[column][row]`.
        lower: f64,
    },
    /// An eigenvalue is below `−1e-12·λ_max`.
    #[error(
        "covariance is not positive semi-definite: eigenvalue {eigenvalue} (largest {largest})"
    )]
    NotPositiveSemiDefinite {
        /// The most negative eigenvalue.
        eigenvalue: f64,
        /// The largest eigenvalue.
        largest: f64,
    },
    /// The isotropic routine refused the input (not expected after the
    /// checks above).
    #[error(transparent)]
    Isotropic(#[from] ProbabilityError),
    /// The adaptive quadrature spent its panel budget before reaching its
    /// tolerance (not observed on the reference table nor on the sweep of
    /// `tests/covariance_fast.rs`; reported rather than returning an
    /// unverified number).
    #[error("covariance quadrature did not converge (dimension {dimension}, radius {radius})")]
    NoConvergence {
        /// 2 or 3.
        dimension: usize,
        /// The radius.
        radius: f64,
    },
}

/// Relative tolerance of the adaptive rule on `p`, `q`, `∂p/∂R`, `∫|∇p|`.
const TOLERANCE: f64 = 1e-14;
/// Smallest scale the adaptive tolerance is relative to: below it the
/// error bound is absolute, `TOLERANCE·FLOOR ≈ 2.2e-308` (the smallest
/// normal number).
const FLOOR: f64 = f64::MIN_POSITIVE / TOLERANCE;
/// The error estimates of integrals of size `e^{−x}` cannot fall below
/// about `eps·x` relative (the rounding of the exponents); the adaptive
/// rule accepts `EXPONENT_NOISE·eps·x` (the accuracy target's `16·eps·cond`
/// with `cond = x`, above `1e-14` for `x > 2.8`).
const EXPONENT_NOISE: f64 = 16.0;
/// Panel budget of one adaptive integral.
const MAX_PANELS: usize = 400;
/// Eigenvalues below this fraction of `λ_max` are treated as zero.
const ZERO_EIGENVALUE: f64 = 64.0 * f64::EPSILON;
/// Asymmetry and negative-eigenvalue tolerance, relative.
const INPUT_TOLERANCE: f64 = 1e-12;
/// See `FAR_TAIL` in the parent module.
const FAR_TAIL: f64 = 37.2;
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// `P(|X| ≤ R)`, `1 − P` and `∂P/∂g` for `X ~ N(g, Σ)` in 2-D.
///
/// `Σ` must be finite, symmetric within `1e-12·max|Σ_ij|` (it is then
/// symmetrised) and positive semi-definite within `1e-12·λ_max`; `R` finite
/// and `> 0`; `g` finite. Errors name the offending entry. Singular `Σ`
/// uses the exact degenerate limit (the Gaussian on a line or a point).
/// Fails with [`CovarianceError::NoConvergence`] only if the adaptive rule
/// exhausts its budget (not observed on the sweep of `tests/covariance_fast.rs`).
///
/// ```
/// use nalgebra::{Matrix2, Vector2};
/// use pnf_core::probability::collision_probability_cov2;
/// let sigma = Matrix2::new(4.0, 1.0, 1.0, 9.0);
/// let v = collision_probability_cov2(&Vector2::new(5.0, 0.0), &sigma, 3.0).unwrap();
/// assert!((v.probability + v.complement - 1.0).abs() < 1e-15);
/// assert!(v.gradient[0] < 0.0);
/// ```
pub fn collision_probability_cov2(
    offset: &Vector2<f64>,
    covariance: &Matrix2<f64>,
    radius: f64,
) -> Result<CovarianceProbability<2>, CovarianceError> {
    cov2(offset, covariance, radius, true)
}

/// [`collision_probability_cov2`] without the fixed-grid fast path: always
/// the adaptive Gauss–Kronrod routine (the reference the fast path is tested
/// against; ~100× slower).
pub fn collision_probability_cov2_adaptive(
    offset: &Vector2<f64>,
    covariance: &Matrix2<f64>,
    radius: f64,
) -> Result<CovarianceProbability<2>, CovarianceError> {
    cov2(offset, covariance, radius, false)
}

fn cov2(
    offset: &Vector2<f64>,
    covariance: &Matrix2<f64>,
    radius: f64,
    fast: bool,
) -> Result<CovarianceProbability<2>, CovarianceError> {
    let sigma = validate(offset.as_slice(), covariance.as_slice(), 2, radius)?;
    let sigma = Matrix2::from_column_slice(&sigma[..4]);
    if let Some(result) = isotropic::<2>(offset, &sigma, radius)? {
        return Ok(result);
    }
    let (values, columns) = symmetric_eigen2(&sigma);
    let (order, lambda) = sorted_eigenvalues(&values)?;
    let vectors: [Vector2<f64>; 2] = order.map(|j| columns[j]);
    let m = vectors.map(|v| v.dot(offset));
    let s = lambda.map(f64::sqrt);
    if let Some(result) = far_tail::<2>(offset.norm(), radius, s[1]) {
        return Ok(result);
    }
    if fast && s[0] > 0.0 {
        if let Some(v) = fast::disc(m[0], m[1], s[0], s[1], radius, fast::DISC_START) {
            // The chord rule's p and gradient share one shift: one e^{shift}.
            let mut gradient = fast::Unscaler::new(v.shift_g);
            let d_m = v.d_m.map(|d| gradient.apply(d));
            let probability = if v.shift_p == v.shift_g {
                gradient.apply(v.p)
            } else {
                unscale(v.p, v.shift_p)
            };
            return Ok(CovarianceProbability {
                probability: probability.clamp(0.0, 1.0),
                complement: unscale(v.q, v.shift_q).clamp(0.0, 1.0),
                gradient: vectors[0] * d_m[0] + vectors[1] * d_m[1],
            });
        }
    }
    let disc = disc(m[0], m[1], s[0], s[1], radius)?;
    let gradient = vectors[0] * disc.d_m1 + vectors[1] * disc.d_m2;
    Ok(CovarianceProbability {
        probability: disc.p.clamp(0.0, 1.0),
        complement: disc.q.clamp(0.0, 1.0),
        gradient,
    })
}

/// Eigenvalues and unit eigenvectors of a symmetric 2×2 matrix
/// `[[a, b], [b, c]]` by one exact Jacobi rotation: `τ = (c − a)/(2b)`,
/// `t = sgn(τ)/(|τ| + √(1 + τ²))` (the root of `t² + 2τt − 1 = 0` of
/// modulus ≤ 1, free of cancellation), `cs = 1/√(1 + t²)`, `sn = t·cs`; the
/// eigenvalues are `a − t b` with vector `(cs, −sn)` and `c + t b` with
/// `(sn, cs)` (orthonormal to rounding).
pub(crate) fn symmetric_eigen2(sigma: &Matrix2<f64>) -> ([f64; 2], [Vector2<f64>; 2]) {
    let (a, b, c) = (sigma[(0, 0)], sigma[(0, 1)], sigma[(1, 1)]);
    if b == 0.0 {
        return ([a, c], [Vector2::x(), Vector2::y()]);
    }
    let (t, cs, sn) = jacobi_rotation(a, b, c);
    (
        [a - t * b, c + t * b],
        [Vector2::new(cs, -sn), Vector2::new(sn, cs)],
    )
}

/// The exact Jacobi rotation `(t, cs, sn)` that diagonalises `[[a, b], [b,
/// c]]`, `b ≠ 0` ([`symmetric_eigen2`]).
fn jacobi_rotation(a: f64, b: f64, c: f64) -> (f64, f64, f64) {
    let tau = (c - a) / (2.0 * b);
    if tau.abs() >= TAU_SMALL_ROTATION {
        // A small rotation (the last sweeps of `symmetric_eigen3`): the
        // general formulas below give these values exactly — τ² ≥ 2^54, so
        // 1 + τ² rounds to fl(τ²), whose square root is |τ| exactly; then
        // sum = 2|τ| and sum/(2·root) = 1 — without their two square roots
        // and two divisions (and without τ² overflowing).
        let t = tau.signum() / (tau.abs() + tau.abs());
        return (t, 1.0, t);
    }
    // |τ| < 2^27: τ² does not overflow.
    let root = (1.0 + tau * tau).sqrt();
    let sum = tau.abs() + root;
    let t = tau.signum() / sum;
    // 1 + t² = 2·root/sum exactly, so cs = 1/√(1 + t²) = √(sum/(2·root)),
    // whose division runs beside t's instead of after it.
    let cs = (sum / (2.0 * root)).sqrt();
    (t, cs, t * cs)
}

/// `|τ|` from which [`jacobi_rotation`]'s general formulas round to the
/// small rotation `t = 1/(2τ)`, `cs = 1` (2^27).
const TAU_SMALL_ROTATION: f64 = 134_217_728.0;

/// Most cyclic sweeps of [`symmetric_eigen3`] (convergence is quadratic:
/// 3–5 sweeps on the tests' matrices, eigenvalue ratios up to 1e12).
const JACOBI_SWEEPS: usize = 16;

/// Eigenvalues (unsorted) and unit eigenvectors (as columns, the `j`-th
/// vector for the `j`-th value) of a symmetric 3×3 matrix by cyclic Jacobi
/// rotations, each the exact 2×2 rotation of [`symmetric_eigen2`] on the
/// pair `(p, q)`. A pair is skipped once `|a_pq| ≤ eps/2·√|a_pp a_qq|`,
/// the criterion under which Jacobi's method gives the eigenvalues of a
/// positive definite matrix to high relative accuracy (Demmel and
/// Veselić, SIAM J. Matrix Anal. Appl. 13, 1992), and the sweeps stop when
/// a sweep skips every pair; [`JACOBI_SWEEPS`] bounds them (the result is
/// then the last iterate, orthonormal to rounding, with off-diagonal
/// residue below its quadratic convergence's reach). It replaces
/// nalgebra's `SymmetricEigen` (tridiagonal QR) here: about 0.23 against
/// 0.5 µs on the 3-D benchmark's matrices, and a backward error of 6 rather
/// than 19 eps on the unit test's matrices.
pub(crate) fn symmetric_eigen3(sigma: &Matrix3<f64>) -> ([f64; 3], [Vector3<f64>; 3]) {
    let mut a = [[0.0; 3]; 3];
    for (row, entries) in a.iter_mut().enumerate() {
        for (column, entry) in entries.iter_mut().enumerate() {
            *entry = sigma[(row, column)];
        }
    }
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..JACOBI_SWEEPS {
        let mut rotated = false;
        for (p, q, r) in [(0, 1, 2), (0, 2, 1), (1, 2, 0)] {
            let apq = a[p][q];
            if apq == 0.0 || apq.abs() <= 0.5 * f64::EPSILON * (a[p][p] * a[q][q]).abs().sqrt() {
                continue;
            }
            rotated = true;
            let (t, cs, sn) = jacobi_rotation(a[p][p], apq, a[q][q]);
            a[p][p] -= t * apq;
            a[q][q] += t * apq;
            a[p][q] = 0.0;
            a[q][p] = 0.0;
            let (g, h) = (a[r][p], a[r][q]);
            a[r][p] = cs * g - sn * h;
            a[p][r] = a[r][p];
            a[r][q] = sn * g + cs * h;
            a[q][r] = a[r][q];
            for row in &mut v {
                let (g, h) = (row[p], row[q]);
                row[p] = cs * g - sn * h;
                row[q] = sn * g + cs * h;
            }
        }
        if !rotated {
            break;
        }
    }
    (
        [a[0][0], a[1][1], a[2][2]],
        std::array::from_fn(|j| Vector3::new(v[0][j], v[1][j], v[2][j])),
    )
}

/// `P(|X| ≤ R)`, `1 − P` and `∂P/∂g` for `X ~ N(g, Σ)` in 3-D; inputs,
/// limits and failures as [`collision_probability_cov2`]. The outer
/// integral over the smallest-variance axis nests the 2-D routine for each
/// slice.
pub fn collision_probability_cov3(
    offset: &Vector3<f64>,
    covariance: &Matrix3<f64>,
    radius: f64,
) -> Result<CovarianceProbability<3>, CovarianceError> {
    cov3(offset, covariance, radius, true)
}

/// [`collision_probability_cov3`] without the fixed-grid fast path: always
/// the nested adaptive routine (the reference the fast path is tested
/// against; milliseconds).
pub fn collision_probability_cov3_adaptive(
    offset: &Vector3<f64>,
    covariance: &Matrix3<f64>,
    radius: f64,
) -> Result<CovarianceProbability<3>, CovarianceError> {
    cov3(offset, covariance, radius, false)
}

fn cov3(
    offset: &Vector3<f64>,
    covariance: &Matrix3<f64>,
    radius: f64,
    fast: bool,
) -> Result<CovarianceProbability<3>, CovarianceError> {
    let sigma = validate(offset.as_slice(), covariance.as_slice(), 3, radius)?;
    let sigma = Matrix3::from_column_slice(&sigma);
    if let Some(result) = isotropic::<3>(offset, &sigma, radius)? {
        return Ok(result);
    }
    let (values, columns) = symmetric_eigen3(&sigma);
    let (order, lambda) = sorted_eigenvalues(&values)?;
    let vectors: [Vector3<f64>; 3] = order.map(|j| columns[j]);
    let m = vectors.map(|v| v.dot(offset));
    let s = lambda.map(f64::sqrt);
    if let Some(result) = far_tail::<3>(offset.norm(), radius, s[2]) {
        return Ok(result);
    }
    if fast && s[0] > 0.0 {
        if let Some(v) = super::covariance_contour::invert(m, lambda, radius) {
            return Ok(CovarianceProbability {
                probability: v.p.clamp(0.0, 1.0),
                complement: v.q.clamp(0.0, 1.0),
                gradient: vectors[0] * v.d_m[0] + vectors[1] * v.d_m[1] + vectors[2] * v.d_m[2],
            });
        }
        if let Some(v) = fast::ball(m, s, radius) {
            return Ok(CovarianceProbability {
                probability: v.p.clamp(0.0, 1.0),
                complement: v.q.clamp(0.0, 1.0),
                gradient: vectors[0] * v.d_m[0] + vectors[1] * v.d_m[1] + vectors[2] * v.d_m[2],
            });
        }
    }
    let ball = ball(m, s, radius)?;
    let gradient = vectors[0] * ball.d_m[0] + vectors[1] * ball.d_m[1] + vectors[2] * ball.d_m[2];
    Ok(CovarianceProbability {
        probability: ball.p.clamp(0.0, 1.0),
        complement: ball.q.clamp(0.0, 1.0),
        gradient,
    })
}

/// Checks the inputs; returns `Σ` (column-major) symmetrised, in the first
/// `n²` entries of a fixed buffer (no allocation).
fn validate(
    offset: &[f64],
    covariance: &[f64],
    n: usize,
    radius: f64,
) -> Result<[f64; 9], CovarianceError> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(CovarianceError::InvalidRadius(radius));
    }
    for (index, &value) in offset.iter().enumerate() {
        if !value.is_finite() {
            return Err(CovarianceError::InvalidOffset { index, value });
        }
    }
    // Column-major: entry (row, column) at column * n + row.
    let at = |row: usize, column: usize| covariance[column * n + row];
    let mut largest = 0.0f64;
    for row in 0..n {
        for column in 0..n {
            let value = at(row, column);
            if !value.is_finite() {
                return Err(CovarianceError::InvalidCovariance { row, column, value });
            }
            largest = largest.max(value.abs());
        }
    }
    let mut out = [0.0; 9];
    out[..n * n].copy_from_slice(covariance);
    for row in 0..n {
        for column in row + 1..n {
            let (upper, lower) = (at(row, column), at(column, row));
            if (upper - lower).abs() > INPUT_TOLERANCE * largest {
                return Err(CovarianceError::NotSymmetric {
                    row,
                    column,
                    upper,
                    lower,
                });
            }
            let mean = 0.5 * (upper + lower);
            out[column * n + row] = mean;
            out[row * n + column] = mean;
        }
    }
    Ok(out)
}

/// Exactly `s² I`: the isotropic routine, gradient `(∂F/∂d) g/|g|`.
fn isotropic<const N: usize>(
    offset: &SVector<f64, N>,
    sigma: &nalgebra::SMatrix<f64, N, N>,
    radius: f64,
) -> Result<Option<CovarianceProbability<N>>, CovarianceError> {
    let s2 = sigma[(0, 0)];
    for row in 0..N {
        for column in 0..N {
            let want = if row == column { s2 } else { 0.0 };
            if sigma[(row, column)] != want {
                return Ok(None);
            }
        }
    }
    if s2 < 0.0 {
        return Err(CovarianceError::NotPositiveSemiDefinite {
            eigenvalue: s2,
            largest: s2,
        });
    }
    let distance = offset.norm();
    let value = collision_probability(N as u32, distance, radius, s2)?;
    let gradient = if distance > 0.0 {
        offset * (value.derivative / distance)
    } else {
        SVector::zeros()
    };
    Ok(Some(CovarianceProbability {
        probability: value.probability,
        complement: value.complement,
        gradient,
    }))
}

/// Eigenvalues ascending with their original indices; negatives within
/// tolerance and those below `ZERO_EIGENVALUE·λ_max` become 0.
fn sorted_eigenvalues<const N: usize>(
    values: &[f64],
) -> Result<([usize; N], [f64; N]), CovarianceError> {
    let mut order: [usize; N] = std::array::from_fn(|j| j);
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let largest = values[order[N - 1]];
    let smallest = values[order[0]];
    if smallest < -INPUT_TOLERANCE * largest.max(0.0) || largest <= 0.0 {
        return Err(CovarianceError::NotPositiveSemiDefinite {
            eigenvalue: smallest,
            largest,
        });
    }
    let lambda = order.map(|j| {
        let v = values[j];
        if v <= ZERO_EIGENVALUE * largest {
            0.0
        } else {
            v
        }
    });
    Ok((order, lambda))
}

/// `p` or `q` below 1e-300 by Gaussian concentration: `|X − g| ≤ σ_max χ_n`.
fn far_tail<const N: usize>(
    distance: f64,
    radius: f64,
    largest_std: f64,
) -> Option<CovarianceProbability<N>> {
    let reach = (N as f64).sqrt() + FAR_TAIL;
    let gap = (distance - radius) / largest_std;
    let (probability, complement) = if gap > reach {
        (0.0, 1.0)
    } else if -gap > reach {
        (1.0, 0.0)
    } else {
        return None;
    };
    Some(CovarianceProbability {
        probability,
        complement,
        gradient: SVector::zeros(),
    })
}

/// `ln Q(x)`, `Q(x) = 1 − Φ(x)`, to relative accuracy in the upper tail.
#[inline]
fn ln_q(x: f64) -> f64 {
    if x >= 0.0 {
        (0.5 * super::special::erfcx(x * std::f64::consts::FRAC_1_SQRT_2)).ln() - 0.5 * x * x
    } else {
        (0.5 * libm::erfc(x * std::f64::consts::FRAC_1_SQRT_2)).ln()
    }
}

/// `ln(e^a + e^b)`.
#[inline]
fn ln_add(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi == f64::NEG_INFINITY {
        return hi;
    }
    hi + (lo - hi).exp().ln_1p()
}

/// Gauss–Legendre, 8 points on `[−1, 1]`: the positive nodes and weights.
const GL8: [(f64, f64); 4] = [
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
];

/// `ln(Q(a) − Q(b))` for `0 ≤ a < b`, with `(b² − a²)/2 = half_diff`
/// (computed by the caller without cancellation).
///
/// Where the interval is narrow, `(b − a)·b ≤ 1`, the difference
/// `1 − Q(b)/Q(a)` would cancel (its logarithm `ln(rb/ra) − half_diff`
/// is then below 1 and loses `eps/|·|` relative, 1e-10 at the chord ends
/// of a wide Gaussian), so `∫ₐᵇ φ` is taken by 8-point Gauss–Legendre on
/// `φ(a)·e^{−(t − a)(t + a)/2}` instead: the exponent varies by at most
/// `(b − a)·b ≤ 1` over the interval, where the rule's error is below
/// 1e-20 relative.
#[inline]
fn ln_q_difference(a: f64, b: f64, half_diff: f64) -> f64 {
    // b − a from the exact (b² − a²)/2, not as the difference of the
    // rounded a and b (which loses eps·b/(b − a) relative: 1e-8 for
    // a chord of 1e-7 standard deviations).
    let width = 2.0 * half_diff / (a + b);
    if width * b <= 1.0 {
        let half = 0.5 * width;
        let mut sum = 0.0;
        for (x, w) in GL8 {
            for t in [half * (1.0 - x), half * (1.0 + x)] {
                // t is the distance from a: e^{−t(t + 2a)/2}.
                sum += w * (-0.5 * t * (t + 2.0 * a)).exp();
            }
        }
        return -0.5 * a * a - LN_SQRT_2PI + (half * sum).ln();
    }
    let ra = super::special::erfcx(a * std::f64::consts::FRAC_1_SQRT_2);
    let rb = super::special::erfcx(b * std::f64::consts::FRAC_1_SQRT_2);
    // ln(Q(b)/Q(a)) = ln(rb/ra) − (b² − a²)/2 < 0.
    let ln_ratio = (rb / ra).ln() - half_diff;
    (0.5 * ra).ln() - 0.5 * a * a + (-ln_ratio.exp_m1()).ln()
}

/// The chord's conditional probabilities for `x₂ ~ N(m₂, σ₂²)`, `|x₂| ≤ h`.
struct Chord {
    /// `ln D`, `D = Φ(u) − Φ(l)`.
    ln_d: f64,
    /// `ln(1 − D) = ln(Q(u) + Q(−l))`.
    ln_dc: f64,
    /// `ln(φ(u) + φ(l))` (so `∂D/∂h = (φ(u) + φ(l))/σ₂`).
    ln_density_sum: f64,
    /// `ln|φ(l) − φ(u)|` and its sign (`∂D/∂m₂ = (φ(l) − φ(u))/σ₂`).
    ln_density_diff: f64,
    /// Sign of `φ(l) − φ(u)`.
    diff_sign: f64,
}

#[inline]
fn chord(h: f64, m2: f64, s2: f64) -> Chord {
    let u = (h - m2) / s2;
    let l = (-h - m2) / s2;
    // (u² − l²)/2 = −2 h m₂/σ₂².
    let kappa = 2.0 * h * m2 / (s2 * s2);
    let ln_d = if l >= 0.0 {
        ln_q_difference(l, u, -kappa)
    } else if u <= 0.0 {
        ln_q_difference(-u, -l, kappa)
    } else {
        let r = std::f64::consts::FRAC_1_SQRT_2;
        (0.5 * (libm::erf(u * r) + libm::erf(-l * r))).ln()
    };
    let ln_dc = ln_add(ln_q(u), ln_q(-l));
    let ln_density_sum = ln_add(-0.5 * u * u, -0.5 * l * l) - LN_SQRT_2PI;
    // φ(u) = φ(l) e^{κ}.
    let (ln_density_diff, diff_sign) = if kappa <= 0.0 {
        (-0.5 * l * l - LN_SQRT_2PI + (-kappa.exp_m1()).ln(), 1.0)
    } else {
        (-0.5 * u * u - LN_SQRT_2PI + (-(-kappa).exp_m1()).ln(), -1.0)
    };
    Chord {
        ln_d,
        ln_dc,
        ln_density_sum,
        ln_density_diff,
        diff_sign,
    }
}

/// The 2-D results in the eigenbasis.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Disc {
    p: f64,
    q: f64,
    d_m1: f64,
    d_m2: f64,
    /// `∂p/∂R`.
    d_r: f64,
}

/// `P((y₁, y₂) in the disc of radius R)` with `y_j ~ N(m_j, s_j²)`
/// independent, `0 ≤ s₁ ≤ s₂`, `s₂ > 0`.
pub(crate) fn disc(
    m1: f64,
    m2: f64,
    s1: f64,
    s2: f64,
    radius: f64,
) -> Result<Disc, CovarianceError> {
    if s1 == 0.0 {
        // The Gaussian lives on the line y₁ = m₁.
        if m1.abs() >= radius {
            return Ok(Disc {
                p: 0.0,
                q: 1.0,
                ..Disc::default()
            });
        }
        let h = ((radius - m1) * (radius + m1)).sqrt();
        let c = chord(h, m2, s2);
        let density_sum = c.ln_density_sum.exp() / s2;
        return Ok(Disc {
            p: c.ln_d.exp(),
            q: c.ln_dc.exp(),
            d_m1: -density_sum * m1 / h,
            d_m2: c.diff_sign * c.ln_density_diff.exp() / s2,
            d_r: density_sum * radius / h,
        });
    }
    let ln_norm1 = -s1.ln() - LN_SQRT_2PI;
    let ln_s2 = s2.ln();
    let sample = |theta: f64| -> [f64; 6] {
        let (sin, cos) = theta.sin_cos();
        let y1 = radius * cos;
        let h = radius * sin;
        let a = (y1 - m1) / s1;
        let ln_phi1 = -0.5 * a * a + ln_norm1;
        let c = chord(h, m2, s2);
        let base = ln_phi1 + h.ln();
        let flux = (ln_phi1 + c.ln_density_sum - ln_s2).exp() * radius;
        let g2 = c.diff_sign * (base + c.ln_density_diff - ln_s2).exp();
        [
            (base + c.ln_d).exp(),
            (base + c.ln_dc).exp(),
            -flux * cos,
            g2,
            flux,
            0.0,
        ]
    };
    let breaks = breakpoints(m1, s1, &[(m2.abs(), s2)], radius);
    let outside = (ln_q((radius - m1) / s1)).exp() + (ln_q((radius + m1) / s1)).exp();
    let sums = adaptive(sample, &breaks, outside, 2, disc_noise(s1, radius)).ok_or(
        CovarianceError::NoConvergence {
            dimension: 2,
            radius,
        },
    )?;
    let (p, q) = complementary(sums[0], sums[1] + outside);
    Ok(Disc {
        p,
        q,
        d_m1: sums[2],
        d_m2: sums[3],
        d_r: sums[4],
    })
}

/// The 3-D results in the eigenbasis.
struct Ball {
    p: f64,
    q: f64,
    d_m: [f64; 3],
}

/// `P(|y| ≤ R)`, `y_j ~ N(m_j, s_j²)` independent, `s` ascending, `s₃ > 0`.
fn ball(m: [f64; 3], s: [f64; 3], radius: f64) -> Result<Ball, CovarianceError> {
    let [m1, m2, m3] = m;
    let [s1, s2, s3] = s;
    if s1 == 0.0 {
        if m1.abs() >= radius {
            return Ok(Ball {
                p: 0.0,
                q: 1.0,
                d_m: [0.0; 3],
            });
        }
        let rho = ((radius - m1) * (radius + m1)).sqrt();
        let d = disc(m2, m3, s2, s3, rho)?;
        return Ok(Ball {
            p: d.p,
            q: d.q,
            d_m: [-d.d_r * m1 / rho, d.d_m1, d.d_m2],
        });
    }
    let ln_norm1 = -s1.ln() - LN_SQRT_2PI;
    let mut failed = false;
    let sample = |theta: f64| -> [f64; 6] {
        let (sin, cos) = theta.sin_cos();
        let y1 = radius * cos;
        let rho = radius * sin;
        let a = (y1 - m1) / s1;
        let ln_phi1 = -0.5 * a * a + ln_norm1;
        let Ok(d) = disc(m2, m3, s2, s3, rho) else {
            failed = true;
            return [0.0; 6];
        };
        let w = (ln_phi1 + rho.ln()).exp();
        let phi1 = ln_phi1.exp();
        [
            w * d.p,
            w * d.q,
            -phi1 * d.d_r * radius * cos,
            w * d.d_m1,
            w * d.d_m2,
            0.0,
        ]
    };
    let r23 = m2.hypot(m3);
    let breaks = breakpoints(m1, s1, &[(r23, s2), (r23, s3)], radius);
    let outside = (ln_q((radius - m1) / s1)).exp() + (ln_q((radius + m1) / s1)).exp();
    // The slices' own accepted errors are noise to the outer rule.
    let noise = disc_noise(s1, radius) + disc_noise(s2, radius) + TOLERANCE;
    let sums = adaptive(sample, &breaks, outside, 3, noise);
    let sums = match sums {
        Some(s) if !failed => s,
        _ => {
            return Err(CovarianceError::NoConvergence {
                dimension: 3,
                radius,
            });
        }
    };
    let (p, q) = complementary(sums[0], sums[1] + outside);
    Ok(Ball {
        p,
        q,
        d_m: [sums[2], sums[3], sums[4]],
    })
}

/// `(p, q)` with the larger replaced by one minus the smaller: both are
/// integrated to the same relative tolerance, so the smaller one's absolute
/// error is the smaller, and the larger (≥ ½) inherits it instead of its
/// own (which, at the noise floor `4·eps·R/σ₁`, reached 1e-11 for `p ≈ 1`
/// at `σ₁ = 1e-6 R`); `p + q = 1` to rounding.
fn complementary(p: f64, q: f64) -> (f64, f64) {
    if q < p { (1.0 - q, q) } else { (p, 1.0 - p) }
}

/// Relative rounding noise of the disc integrands' samples: the argument
/// `a = (R cos θ − m₁)/s₁` of the outer Gaussian is rounded by about
/// `eps·2R/s₁`, which changes `e^{−a²/2}` by `|a|·eps·2R/s₁` relative;
/// averaged over the Gaussian, about `eps·4R/s₁` (the chord's argument,
/// scaled by `s₂ ≥ s₁`, adds less). Below `1e-14` only for `s₁ ≳ 0.1 R`.
fn disc_noise(s1: f64, radius: f64) -> f64 {
    4.0 * f64::EPSILON * radius / s1
}

/// Start-panel cuts in `θ ∈ (0, π)` where the outer integrand can change
/// on a small scale: `y₁ = m₁ + kσ₁`, the boundary layers at `y₁ = ±R`,
/// and for each `(c, σ)` in `inner` the slice radius `c + kσ` and `kσ`.
fn breakpoints(m1: f64, s1: f64, inner: &[(f64, f64)], radius: f64) -> Vec<f64> {
    let mut cuts = Vec::with_capacity(48);
    const K: [f64; 13] = [
        -38.0, -16.0, -8.0, -4.0, -2.0, -1.0, 0.0, 1.0, 2.0, 4.0, 8.0, 16.0, 38.0,
    ];
    for k in K {
        let y = (m1 + k * s1) / radius;
        if y > -1.0 && y < 1.0 {
            cuts.push(y.acos());
        }
    }
    // Boundary layers: the outer density near y₁ = ±R decays over
    // min(σ₁, λ₁/(±m₁ − R)) from the end; θ = 2 asin(√(δ/(2R))).
    for (sign, end) in [(1.0, 0.0), (-1.0, std::f64::consts::PI)] {
        let beyond = sign * m1 - radius;
        let width = if beyond > s1 { s1 * s1 / beyond } else { s1 };
        for c in [1.0, 4.0, 16.0] {
            let delta = c * width / (2.0 * radius);
            if delta < 1.0 {
                let t = 2.0 * delta.sqrt().asin();
                cuts.push(if sign > 0.0 { t } else { end - t });
            }
        }
    }
    for &(centre, s) in inner {
        for k in K {
            let h = (centre + k * s) / radius;
            if h > 0.0 && h < 1.0 {
                let t = h.asin();
                cuts.push(t);
                cuts.push(std::f64::consts::PI - t);
            }
        }
        for c in [1.0, 4.0, 16.0] {
            let h = c * s / radius;
            if h < 1.0 {
                let t = h.asin();
                cuts.push(t);
                cuts.push(std::f64::consts::PI - t);
            }
        }
    }
    cuts.retain(|t| *t > 1e-12 && *t < std::f64::consts::PI - 1e-12);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|later, earlier| *later - *earlier <= 1e-9);
    cuts
}

/// Kronrod nodes and weights (QUADPACK `qk15`), shared with `risk`.
use crate::risk::quadrature::{WG, WGK, XGK};

/// One panel's integrals (K15) and error estimates `|K15 − G7|`, plus the
/// K15 integral of `|f_k|` for the gradient components.
#[derive(Clone, Copy)]
struct Panel {
    a: f64,
    b: f64,
    value: [f64; 6],
    error: [f64; 6],
    modulus: [f64; 6],
}

fn panel(f: &mut impl FnMut(f64) -> [f64; 6], a: f64, b: f64) -> Panel {
    let centre = 0.5 * (a + b);
    let half = 0.5 * (b - a);
    let mut kronrod = [0.0; 6];
    let mut gauss = [0.0; 6];
    let mut modulus = [0.0; 6];
    let mid = f(centre);
    for k in 0..6 {
        kronrod[k] = WGK[7] * mid[k];
        gauss[k] = WG[3] * mid[k];
        modulus[k] = WGK[7] * mid[k].abs();
    }
    for j in 0..7 {
        let dx = half * XGK[j];
        let left = f(centre - dx);
        let right = f(centre + dx);
        for k in 0..6 {
            let pair = left[k] + right[k];
            kronrod[k] += WGK[j] * pair;
            modulus[k] += WGK[j] * (left[k].abs() + right[k].abs());
            if j % 2 == 1 {
                gauss[k] += WG[j / 2] * pair;
            }
        }
    }
    let mut error = [0.0; 6];
    for k in 0..6 {
        kronrod[k] *= half;
        modulus[k] *= half;
        error[k] = (kronrod[k] - gauss[k] * half).abs();
    }
    Panel {
        a,
        b,
        value: kronrod,
        error,
        modulus,
    }
}

/// Globally adaptive GK15 of the six outer integrands over `[0, π]` cut at
/// `breaks`. Components: 0 = p, 1 = q's integral (plus `outside` closed
/// form), then `gradients` gradient-like components (`2..2+gradients`,
/// judged by their modulus integrals together), then for `gradients = 2`
/// component 4 = `∂p/∂R`. Returns `None` if the budget is spent.
fn adaptive(
    mut f: impl FnMut(f64) -> [f64; 6],
    breaks: &[f64],
    outside: f64,
    dimension: usize,
    noise: f64,
) -> Option<[f64; 6]> {
    let gradients = dimension;
    let mut panels: Vec<Panel> = Vec::with_capacity(64);
    let mut last = 0.0;
    for &t in breaks.iter().chain(std::iter::once(&std::f64::consts::PI)) {
        panels.push(panel(&mut f, last, t));
        last = t;
    }
    loop {
        let mut value = [0.0; 6];
        let mut error = [0.0; 6];
        let mut modulus = [0.0; 6];
        for p in &panels {
            for k in 0..6 {
                value[k] += p.value[k];
                error[k] += p.error[k];
                modulus[k] += p.modulus[k];
            }
        }
        // Scales below `FLOOR` are raised to it, so that the tolerance
        // stays a normal number (an error bound of `1e-14·2e-308` cannot be
        // met by sums of subnormal samples).
        let mut scale = [0.0; 6];
        scale[0] = value[0].max(FLOOR);
        scale[1] = (value[1] + outside).max(FLOOR);
        // The Euclidean norm of the moduli without squaring them (squares
        // underflow below 1e-154, which made the scale 0 and the tolerance
        // unreachable in far tails).
        let grad_scale = (2..2 + gradients)
            .map(|k| modulus[k])
            .fold(0.0, f64::hypot)
            .max(FLOOR);
        for s in scale.iter_mut().skip(2).take(gradients) {
            *s = grad_scale;
        }
        if gradients == 2 {
            scale[4] = value[4].max(FLOOR);
        }
        let used = if gradients == 2 { 5 } else { 2 + gradients };
        // The attainable accuracy: `noise` (the rounding of the samples'
        // arguments) plus `EXPONENT_NOISE·eps·|ln scale|` (the rounding of
        // exponents of that size in the log-space factors, summed over a
        // sample's several factors and amplified in `|K15 − G7|`).
        let tolerance =
            scale.map(|s| TOLERANCE.max(noise + EXPONENT_NOISE * f64::EPSILON * s.ln().abs()));
        let converged = (0..used).all(|k| error[k] <= tolerance[k] * scale[k]);
        if converged {
            return Some(value);
        }
        if panels.len() >= MAX_PANELS {
            // Not reached on any tested input (the noise terms above
            // cover the rounding); a result within 100 tolerances (1e-12
            // where the tolerance is 1e-14) is returned, else none.
            let close = (0..used).all(|k| error[k] <= 1e2 * tolerance[k] * scale[k]);
            return close.then_some(value);
        }
        // Split the panel with the largest normalised error.
        let (worst, _) = panels
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let e: f64 = (0..used)
                    .map(|k| p.error[k] / (tolerance[k] * scale[k]))
                    .sum();
                (i, e)
            })
            .max_by(|x, y| x.1.total_cmp(&y.1))?;
        let p = panels.swap_remove(worst);
        let mid = 0.5 * (p.a + p.b);
        if !(mid > p.a && mid < p.b) {
            return None;
        }
        panels.push(panel(&mut f, p.a, mid));
        panels.push(panel(&mut f, mid, p.b));
    }
}

#[cfg(test)]
mod tests {
    use super::symmetric_eigen3;
    use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};
    use rand::{RngExt, SeedableRng, rngs::StdRng};

    /// `Σ = R diag(λ) Rᵀ`, symmetrised, for a random rotation.
    fn rotated(rng: &mut StdRng, lambda: [f64; 3]) -> Matrix3<f64> {
        let rot = Rotation3::from_euler_angles(
            rng.random_range(0.0..6.3),
            rng.random_range(0.0..6.3),
            rng.random_range(0.0..6.3),
        )
        .into_inner();
        let sigma = rot * Matrix3::from_diagonal(&Vector3::from(lambda)) * rot.transpose();
        0.5 * (sigma + sigma.transpose())
    }

    // Guards the shortcut of `jacobi_rotation` for small rotations (|τ| ≥
    // 2^27): it must return exactly what the general formulas return, bit
    // for bit, so that the shortcut changes speed only. 10⁵ random τ
    // log-uniform in [2^27, 1e160] of either sign, and the boundary 2^27
    // itself, against the formulas written out; and at τ = 2^24, a factor 8
    // below the boundary, the general formulas do give cs < 1, so the
    // threshold is not far above where the rounding argument holds.
    #[test]
    fn small_jacobi_rotations_are_the_general_formulas() {
        let general = |a: f64, b: f64, c: f64| {
            let tau: f64 = (c - a) / (2.0 * b);
            // (|τ| ≥ 1e150: √(1 + τ²) is |τ| to rounding, and τ² would
            // overflow.)
            let root = if tau.abs() < 1e150 {
                (1.0 + tau * tau).sqrt()
            } else {
                tau.abs()
            };
            let sum = tau.abs() + root;
            let t = tau.signum() / sum;
            let cs = (sum / (2.0 * root)).sqrt();
            (t, cs, t * cs)
        };
        let bits = |(t, cs, sn): (f64, f64, f64)| [t.to_bits(), cs.to_bits(), sn.to_bits()];
        let mut rng = StdRng::seed_from_u64(27);
        let mut cases: Vec<(f64, f64, f64)> = (0..100_000)
            .map(|_| {
                let tau = 10f64.powf(rng.random_range(27.0 * 2f64.log10()..160.0))
                    * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
                let b = 10f64.powf(rng.random_range(-5.0..5.0));
                let a = rng.random_range(0.0..1.0);
                (a, b, a + 2.0 * b * tau)
            })
            .collect();
        cases.push((0.0, 0.5, super::TAU_SMALL_ROTATION));
        cases.push((0.0, -0.5, super::TAU_SMALL_ROTATION));
        let mut taken = 0;
        for (a, b, c) in cases {
            if ((c - a) / (2.0 * b)).abs() >= super::TAU_SMALL_ROTATION {
                taken += 1;
            }
            assert_eq!(
                bits(super::jacobi_rotation(a, b, c)),
                bits(general(a, b, c)),
                "a {a:e} b {b:e} c {c:e}"
            );
        }
        assert!(taken > 99_000, "only {taken} small rotations");
        let below = general(0.0, 0.5, 2f64.powi(24));
        assert!(below.1 < 1.0, "cs {} at τ = 2^24", below.1);
    }

    // Guards the 3×3 Jacobi eigen-solver that replaced nalgebra's in the
    // 3-D collision probability, on 20 000 random matrices with eigenvalue
    // ratios log-uniform up to 1e12 (a third with two eigenvalues equal to
    // 1e-9 relative, a third with a zero eigenvalue): backward error `max
    // |Σ − V Λ Vᵀ| ≤ 16 eps |Σ|_max` and orthonormality `max |VᵀV − I| ≤
    // 16 eps` (about one eps per rotation; measured 6.2 and 5.5 eps, where
    // nalgebra's `SymmetricEigen` has 18.6 and 9.0), and the sorted
    // eigenvalues as close to nalgebra's as two backward-stable results
    // can be (Weyl's bound, below).
    #[test]
    fn jacobi_eigen_decomposes_symmetric_matrices() {
        let mut rng = StdRng::seed_from_u64(33);
        let (mut backward, mut orthogonal, mut versus) = (0.0f64, 0.0f64, 0.0f64);
        let (mut backward_theirs, mut orthogonal_theirs) = (0.0f64, 0.0f64);
        for i in 0..20_000 {
            let top = 10f64.powf(rng.random_range(-3.0..3.0));
            let ratio = 10f64.powf(rng.random_range(0.0..12.0));
            let middle = 10f64.powf(rng.random_range(0.0..=ratio.log10()));
            let lambda = match i % 3 {
                0 => [top / ratio, top / middle, top],
                1 => [top / ratio, top * (1.0 + 1e-9), top],
                _ => [0.0, top / middle, top],
            };
            let sigma = rotated(&mut rng, lambda);
            let scale = sigma.abs().max();
            let (values, columns) = symmetric_eigen3(&sigma);
            let v = Matrix3::from_columns(&columns);
            let rebuilt = v * Matrix3::from_diagonal(&Vector3::from(values)) * v.transpose();
            backward = backward.max((rebuilt - sigma).abs().max() / scale);
            orthogonal = orthogonal.max((v.transpose() * v - Matrix3::identity()).abs().max());
            let mut ours = values;
            ours.sort_by(f64::total_cmp);
            let eigen = SymmetricEigen::new(sigma);
            let rebuilt_theirs = eigen.eigenvectors
                * Matrix3::from_diagonal(&eigen.eigenvalues)
                * eigen.eigenvectors.transpose();
            backward_theirs = backward_theirs.max((rebuilt_theirs - sigma).abs().max() / scale);
            orthogonal_theirs = orthogonal_theirs.max(
                (eigen.eigenvectors.transpose() * eigen.eigenvectors - Matrix3::identity())
                    .abs()
                    .max(),
            );
            let theirs = eigen.eigenvalues;
            let mut theirs = [theirs[0], theirs[1], theirs[2]];
            theirs.sort_by(f64::total_cmp);
            for j in 0..3 {
                versus = versus.max((ours[j] - theirs[j]).abs() / scale);
            }
        }
        let eps = f64::EPSILON;
        println!(
            "ours: backward {:.1} eps, orthogonality {:.1} eps; nalgebra: {:.1}, {:.1}; apart {:.1} eps",
            backward / eps,
            orthogonal / eps,
            backward_theirs / eps,
            orthogonal_theirs / eps,
            versus / eps
        );
        // Weyl: the eigenvalues of two perturbations of Σ differ by at most
        // the sum of the perturbations' 2-norms, ≤ 3 times their largest
        // entries for a 3×3 matrix.
        assert!(
            backward <= 16.0 * eps
                && orthogonal <= 16.0 * eps
                && versus <= 3.0 * (backward + backward_theirs),
            "backward {:.1} eps, orthogonality {:.1} eps, against nalgebra {:.1} eps",
            backward / eps,
            orthogonal / eps,
            versus / eps
        );
    }

    // Guards the exact cases: a diagonal matrix is returned as it is (no
    // rotation), with the identity's columns; a 2×2 block rotates exactly
    // as `symmetric_eigen2` does.
    #[test]
    fn jacobi_eigen_is_exact_on_diagonal_and_block_matrices() {
        let (values, columns) =
            symmetric_eigen3(&Matrix3::from_diagonal(&Vector3::new(3.0, 1e-300, 7.0)));
        assert_eq!(values, [3.0, 1e-300, 7.0]);
        assert_eq!(columns, [Vector3::x(), Vector3::y(), Vector3::z()]);
        let block = Matrix3::new(2.0, 0.5, 0.0, 0.5, 1.0, 0.0, 0.0, 0.0, 4.0);
        let (values, columns) = symmetric_eigen3(&block);
        let (two, vectors) = super::symmetric_eigen2(&nalgebra::Matrix2::new(2.0, 0.5, 0.5, 1.0));
        assert_eq!(values, [two[0], two[1], 4.0]);
        assert_eq!(columns[0], Vector3::new(vectors[0][0], vectors[0][1], 0.0));
        assert_eq!(columns[1], Vector3::new(vectors[1][0], vectors[1][1], 0.0));
    }
}
