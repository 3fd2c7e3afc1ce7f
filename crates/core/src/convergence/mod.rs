//! Convergence check (docs/math.md §6; the paper's problem statement:
//! "determine whether convergence is guaranteed for a given Δ, and if so
//! generate a path").
//!
//! [`check_convergence`] answers for the PNF of a scene at its `k`, in
//! three parts, each in its own file with the full rule in its header:
//!
//! 1. **Admissibility** ([`admissibility()`], [`Admissibility`]). Each
//!    obstacle's Δ-region is the ball `|q − q_i| ≤ r_i^Δ` where `p_i ≥ ℓ_i`,
//!    `r_i^Δ` the root of `F_n(r; R_i, s_i²) = ℓ_i`
//!    ([`level_radius`](crate::threshold::level_radius); empty if
//!    `F_n(0) < ℓ_i`). The free world is `|q| < ρ_f`, `Q_in(ρ_f) = Δ_0`
//!    ([`complement_level_radius`](crate::threshold::complement_level_radius)).
//!    Required: start and target outside every region and inside `ρ_f`;
//!    regions pairwise disjoint (`|q_i − q_j| > r_i^Δ + r_j^Δ`) and away
//!    from the boundary (`|q_i| + r_i^Δ < ρ_f`). In both threshold modes
//!    `p_i` decreases with distance, so these balls are exactly the
//!    complement of the free set. With a full covariance the regions are
//!    no balls: the same conditions are checked on the star-shaped sets
//!    `{β_i ≤ 0}` and `{β_0 > 0}` ([`StarRegion`], `regions.rs`), and
//!    part 2 does not apply (only the certificate decides).
//! 2. **The paper's bound** ([`paper_bound()`], [`PaperBound`], Eq. N
//!    epsilon): `N(ε) = (1/(2ε)) · max√γ_d · Σ_{i=0..N} max‖∇β_i‖` with
//!    `max√γ_d = ρ_0 + |q_d|` (the paper's "R_0 + ‖q_d‖") and the appendix
//!    lemma `max‖∇β_i‖ ≤ e^{−1/2}/(√(2π) s_i²)` (`s_0² = σ_r²`). The lemma is
//!    dimensionally inconsistent (a gradient of a probability scales as
//!    `1/s`, not `1/s²`); it is reported as the paper states it. We evaluate
//!    it at `ε = min(ε_target, ε_sep)` ([`paper_epsilon`]): `ε_target =
//!    min_i β_i(q_d)` (this includes the paper's `ε_1 = β_0(q_d)`), and
//!    `ε_sep` the largest `ε` for which the shells `{0 < β_i < ε}` are
//!    pairwise disjoint and disjoint from the workspace shell (computed
//!    exactly on the segments between centres, where the `β`'s are
//!    monotone). The paper's `ε_0`, `ε'`, `ε''` (Props. d and f, extremal
//!    Hessian terms) are not evaluated; they can only lower `ε` and raise
//!    `N(ε)`. The bound is sufficient and usually astronomically large.
//! 3. **A numerical certificate** ([`certify`], [`Certificate`]). Critical
//!    points of `φ` in the free set are those of `L = ln(β/γ^k)`
//!    (`∇φ = −(φσ(L)/k)∇L`, and the prefactor is positive away from `q_d`);
//!    `L` is well scaled where `φ` rounds to 1. Start points:
//!    * a grid of `seeds_per_axis^N` cell centres over the cube
//!      `[−ρ_f, ρ_f]^N`, each jittered by up to a quarter cell with a
//!      SplitMix64 stream ([`crate::hashing::SplitMix64`]) from
//!      [`CheckOptions::seed`], keeping the free ones;
//!    * *channel seeds*: the midpoint of the gap between every two
//!      Δ-regions and between every region and the free-world boundary
//!      (saddles sit in such gaps, which can be narrower than a grid cell).
//!
//!    From each start: the gradient flow with the planner's step rule
//!    ([`crate::planner`], steps up to `ρ_f/8`, at most
//!    [`CheckOptions::flow_steps`]), which ends at `q_d` or near a local
//!    minimum of `φ`; then damped Newton (Levenberg–Marquardt on `|∇L|²`,
//!    steps at most `ρ_f/4`, staying free) from the start itself, from the
//!    flow's end, and from the flow's slowest point (smallest
//!    `|∇L|·|q − q_d|/(2k)`, where it passed a saddle). The Hessian of `L`
//!    is the symmetrised central difference of the analytic `∇L` (step
//!    `1e-5·ρ_f`). A point is accepted when `|∇L| ≤ 1e-8 · 2k/|q − q_d|`
//!    (relative to the attraction term it balances). At a critical point
//!    `∇²φ = −(φσ(L)/k)∇²L`, so `φ`'s minima are `L`'s maxima:
//!    [`CriticalKind::Minimum`], [`CriticalKind::Saddle`],
//!    [`CriticalKind::Maximum`], or [`CriticalKind::Degenerate`] if an
//!    eigenvalue of `∇²L` is below `1e-6 · 2k/γ` in magnitude. Points closer
//!    than `1e-6·ρ_f` merge.
//!
//!    **Completeness check.** `φ` equals 1 on the boundary of the free set,
//!    which (when admissible) is a ball minus `M` disjoint balls, `M` the
//!    number of binding obstacles; for a Morse `φ` the critical points
//!    satisfy `Σ (−1)^{index} = χ = 1 + M(−1)^{N−1}` (Morse theory). The
//!    certificate records both sums; a mismatch means critical points were
//!    missed.
//!
//! **Verdict.** [`Verdict::Guaranteed`] if admissible and either the scene's
//! `k` meets the paper's sufficient bound `N(ε)` (part 2; the verdict then
//! rests on the bound, [`ConvergenceReport::paper_bound_holds`]) or the
//! certificate [passes](Certificate::passes): no spurious minimum, no
//! degenerate point, and the Morse sum matches. (The k search counts
//! certificates only.) Otherwise [`Verdict::NotGuaranteed`] (the
//! certificate says which) or [`Verdict::Inadmissible`]. The certificate is
//! numerical, not a proof: a spurious minimum together with a saddle (a
//! pair that cancels in the Morse sum) whose basins contain no start can be
//! missed; refine `seeds_per_axis` to gain confidence. Cost grows as
//! `seeds_per_axis^N`.
//!
//! **k search** ([`search_k`], the rule for `k = "auto"`). Certificates are
//! tried from [`K_SEARCH_START`]` = 1`: if it fails, at 2, 4, 8, … up to
//! [`CheckOptions::max_k`] until one passes, then the integers between the
//! last failure and that success are bisected; the result is the smallest
//! integer `k` that passes *assuming* passing is monotone in `k` (the
//! paper's Prop. c: large `k` removes critical points away from the
//! obstacles), returned with the report at that `k`. When the scene's own
//! `k` does not pass, [`check_convergence`] runs the same doubling and
//! bisection from it (doubling from `max(2⌈k⌉, 2)`) and reports
//! [`ConvergenceReport::smallest_certified_k`]; every trial is listed in
//! [`ConvergenceReport::k_search`]. Every step is deterministic.

mod admissibility;
mod certificate;
mod k_search;
mod paper_bound;
mod regions;
pub use regions::{BoundaryExtreme, StarRegion};

pub use admissibility::{Admissibility, AdmissibilityIssue, admissibility};
pub use certificate::{Certificate, CriticalKind, CriticalPoint, certify};
pub use k_search::{K_SEARCH_START, KSearch, search_k};
pub use paper_bound::{PaperBound, paper_bound, paper_epsilon};

use crate::field::{FieldError, PnfField, Scene};
use nalgebra::SVector;
use thiserror::Error;

/// Why a convergence check could not be completed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CheckError {
    /// The scene is invalid or the field cannot be evaluated.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A check option or argument is out of its domain.
    #[error("{name} must be {requirement}, got {value}")]
    InvalidOption {
        /// The option.
        name: &'static str,
        /// What it must satisfy.
        requirement: &'static str,
        /// The value received.
        value: f64,
    },
}

/// Settings of the numerical certificate and the `k` search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckOptions {
    /// Grid cells per axis (seeds: up to `seeds_per_axis^N`, the free ones).
    /// Cost grows as its `N`-th power.
    pub seeds_per_axis: usize,
    /// Seed of the jitter stream (SplitMix64).
    pub seed: u64,
    /// Largest `k` tried by the search.
    pub max_k: f64,
    /// Newton iterations per start point.
    pub newton_iterations: usize,
    /// Accepted gradient-flow steps per start point before Newton polishing.
    pub flow_steps: usize,
    /// Worker threads for the seeds' searches (0: the available cores).
    /// The result does not depend on it: outcomes are merged in seed order.
    pub threads: usize,
}

impl Default for CheckOptions {
    /// 16 cells per axis, seed 1, `max_k = 1024`, 30 Newton iterations, 400
    /// flow steps, threads on every available core.
    fn default() -> Self {
        CheckOptions {
            seeds_per_axis: 16,
            seed: 1,
            max_k: 1024.0,
            newton_iterations: 30,
            flow_steps: 400,
            threads: 0,
        }
    }
}

/// The answer of [`check_convergence`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Admissible and certified at the scene's `k`.
    Guaranteed,
    /// Admissible, but spurious minima (or degenerate points) exist at this `k`.
    NotGuaranteed,
    /// The scene violates an admissibility condition.
    Inadmissible,
}

/// One tried `k` of the search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KTrial {
    /// The exponent.
    pub k: f64,
    /// Spurious minima found at it.
    pub spurious_minima: usize,
    /// Whether its certificate passed.
    pub passes: bool,
}

impl KTrial {
    /// The summary of one certificate.
    fn of<const N: usize>(certificate: &Certificate<N>) -> Self {
        KTrial {
            k: certificate.k,
            spurious_minima: certificate.spurious_minima().count(),
            passes: certificate.passes(),
        }
    }
}

/// Full report of [`check_convergence`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceReport<const N: usize> {
    /// The answer at the scene's `k`.
    pub verdict: Verdict,
    /// Part 1.
    pub admissibility: Admissibility,
    /// Part 2 (`None` if inadmissible, where no `ε > 0` exists).
    pub paper_bound: Option<PaperBound>,
    /// Whether the scene's `k` meets the paper's sufficient bound
    /// (`k ≥ N(ε)`). [`check_convergence`] then answers
    /// [`Verdict::Guaranteed`] on the bound alone, whatever the certificate
    /// (which cannot resolve the critical points at huge `k`: they lie
    /// within about `1/k` of the Δ-boundaries, docs/math.md §6.2).
    pub paper_bound_holds: bool,
    /// Part 3 at the scene's `k` (`None` if inadmissible).
    pub certificate: Option<Certificate<N>>,
    /// Every `k` tried by the search, in order (empty if the scene's `k` passes).
    pub k_search: Vec<KTrial>,
    /// The smallest integer `k` whose certificate passes, when the scene's
    /// `k` does not (`None` if none up to `max_k`, or not searched).
    pub smallest_certified_k: Option<f64>,
}

/// Runs the full check for the PNF of `scene` starting at `start`
/// (module docs). Fails if the scene or the options are invalid, `start` is
/// not finite, or a probability or root cannot be computed (not observed
/// for valid input).
///
/// To choose `k` for a scene (`k = "auto"`), use [`search_k`] instead: it
/// starts at `k = 1` whatever the scene's `k`.
pub fn check_convergence<const N: usize>(
    scene: &Scene<N>,
    start: &SVector<f64, N>,
    options: &CheckOptions,
) -> Result<ConvergenceReport<N>, CheckError> {
    Ok(run_check(scene, start, options, true)?.0)
}

/// [`check_convergence`], also returning the certificate at
/// `smallest_certified_k` when the search found one. With `bound_decides`
/// a `k` that meets the paper bound is guaranteed by it (and not searched
/// from); without (the k search), only certificates count.
fn run_check<const N: usize>(
    scene: &Scene<N>,
    start: &SVector<f64, N>,
    options: &CheckOptions,
    bound_decides: bool,
) -> Result<(ConvergenceReport<N>, Option<Certificate<N>>), CheckError> {
    let field = PnfField::new(scene)?;
    let admissibility = admissibility(&field, start)?;
    if !admissibility.is_admissible() {
        let report = ConvergenceReport {
            verdict: Verdict::Inadmissible,
            admissibility,
            paper_bound: None,
            paper_bound_holds: false,
            certificate: None,
            k_search: Vec::new(),
            smallest_certified_k: None,
        };
        return Ok((report, None));
    }
    // The paper's N(ε) rests on a gradient lemma for isotropic beliefs
    // (docs/math.md §6.2); with a full covariance only the certificate
    // decides.
    let paper_bound = if scene.is_isotropic() {
        let epsilon = paper_epsilon(&field)?;
        (epsilon > 0.0).then(|| paper_bound(&field, epsilon))
    } else {
        None
    };
    let paper_bound_holds = paper_bound
        .as_ref()
        .is_some_and(|bound| scene.k >= bound.n_epsilon);
    let domain = admissibility
        .free_world_radius
        .unwrap_or(scene.world_radius - scene.robot.radius);
    let certificate = certify(&field, domain, options)?;
    let mut k_search = Vec::new();
    let (verdict, found) = if certificate.passes() || (bound_decides && paper_bound_holds) {
        (Verdict::Guaranteed, None)
    } else {
        let found = k_search::search_upward(&field, domain, options, scene.k, &mut k_search)?;
        (Verdict::NotGuaranteed, found)
    };
    let (smallest_certified_k, certified) = match found {
        Some((k, c)) => (Some(k), Some(c)),
        None => (None, None),
    };
    let report = ConvergenceReport {
        verdict,
        admissibility,
        paper_bound,
        paper_bound_holds,
        certificate: Some(certificate),
        k_search,
        smallest_certified_k,
    };
    Ok((report, certified))
}

/// `R_i = r_r + r_i` and `s_i² = σ_r² + σ_i²` of obstacle `i`.
fn radius_and_variance<const N: usize>(scene: &Scene<N>, i: usize) -> (f64, f64) {
    let o = &scene.obstacles[i];
    (
        scene.robot.radius + o.radius,
        scene.robot.std * scene.robot.std + o.std * o.std,
    )
}

/// `q/|q|`, or the first axis at the origin: the outward ray through a
/// centre.
fn outward_direction<const N: usize>(q: &SVector<f64, N>) -> SVector<f64, N> {
    let norm = q.norm();
    if norm > 0.0 {
        q / norm
    } else {
        let mut e = SVector::<f64, N>::zeros();
        e[0] = 1.0;
        e
    }
}
