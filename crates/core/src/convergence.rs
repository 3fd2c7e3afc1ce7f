//! Convergence check (DESIGN.md §2 "Convergence check"; the paper's problem
//! statement: "determine whether convergence is guaranteed for a given Δ,
//! and if so generate a path").
//!
//! [`check_convergence`] answers in three parts:
//!
//! 1. **Admissibility** ([`Admissibility`]). Each obstacle's Δ-region is the
//!    ball `|q − q_i| ≤ r_i^Δ` where `p_i ≥ ℓ_i`, `r_i^Δ` the root of
//!    `F_n(r; R_i, s_i²) = ℓ_i` ([`level_radius`]; empty if `F_n(0) < ℓ_i`).
//!    The free world is `|q| < ρ_f`, `Q_in(ρ_f) = Δ_0`
//!    ([`complement_level_radius`]). Required: start and target outside
//!    every region and inside `ρ_f`; regions pairwise disjoint
//!    (`|q_i − q_j| > r_i^Δ + r_j^Δ`) and away from the boundary
//!    (`|q_i| + r_i^Δ < ρ_f`). In both threshold modes `p_i` decreases with
//!    distance, so these balls are exactly the complement of the free set.
//! 2. **The paper's bound** ([`PaperBound`], Eq. N epsilon):
//!    `N(ε) = (1/(2ε)) · max√γ_d · Σ_{i=0..N} max‖∇β_i‖` with
//!    `max√γ_d = ρ_0 + |q_d|` (the paper's "R_0 + ‖q_d‖") and the appendix
//!    lemma `max‖∇β_i‖ ≤ e^{−1/2}/(√(2π) s_i²)` (`s_0² = σ_r²`). The lemma is
//!    dimensionally inconsistent (a gradient of a probability scales as
//!    `1/s`, not `1/s²`); it is reported as the paper states it. We evaluate
//!    it at `ε = min(ε_target, ε_sep)`: `ε_target = min_i β_i(q_d)` (this
//!    includes the paper's `ε_1 = β_0(q_d)`), and `ε_sep` the largest `ε`
//!    for which the shells `{0 < β_i < ε}` are pairwise disjoint and
//!    disjoint from the workspace shell (computed exactly on the segments
//!    between centres, where the `β`'s are monotone). The paper's `ε_0`,
//!    `ε'`, `ε''` (Props. d and f, extremal Hessian terms) are not
//!    evaluated; they can only lower `ε` and raise `N(ε)`. The bound is
//!    sufficient and usually astronomically large.
//! 3. **A numerical certificate** ([`Certificate`]). Critical points of `φ`
//!    in the free set are those of `L = ln(β/γ^k)` (`∇φ = −(φσ(L)/k)∇L`,
//!    and the prefactor is positive away from `q_d`); `L` is well scaled
//!    where `φ` rounds to 1. Start points:
//!    * a grid of `seeds_per_axis^N` cell centres over the cube
//!      `[−ρ_f, ρ_f]^N`, each jittered by up to a quarter cell with a
//!      SplitMix64 stream from [`CheckOptions::seed`], keeping the free ones;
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
//! **Verdict.** [`Verdict::Guaranteed`] if admissible and the certificate
//! [passes](Certificate::passes): no spurious minimum, no degenerate point,
//! and the Morse sum matches. Otherwise [`Verdict::NotGuaranteed`] (the
//! certificate says which) or [`Verdict::Inadmissible`]. The certificate is
//! numerical, not a proof: a spurious minimum together with a saddle (a
//! pair that cancels in the Morse sum) whose basins contain no start can be
//! missed; refine `seeds_per_axis` to gain confidence. Cost grows as
//! `seeds_per_axis^N`.
//!
//! **k search.** When the given `k` does not pass, `k` is doubled from
//! `max(2⌈k⌉, 2)` up to [`CheckOptions::max_k`] until a certificate passes,
//! then the integers between the last failure and that success are
//! bisected; the result ([`ConvergenceReport::smallest_certified_k`]) is the
//! smallest integer `k` that passes *assuming* passing is monotone in `k`
//! (the paper's Prop. c: large `k` removes critical points away from the
//! obstacles); every trial is listed in [`ConvergenceReport::k_search`].
//! Every step is deterministic.

use crate::field::{FieldError, NavigationField, PnfField, Scene};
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
use crate::threshold::{brent, complement_level_radius, level_radius};
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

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
}

impl Default for CheckOptions {
    /// 16 cells per axis, seed 1, `max_k = 1024`, 30 Newton iterations, 400 flow steps.
    fn default() -> Self {
        CheckOptions {
            seeds_per_axis: 16,
            seed: 1,
            max_k: 1024.0,
            newton_iterations: 30,
            flow_steps: 400,
        }
    }
}

/// One failed admissibility condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AdmissibilityIssue {
    /// Even the world centre has `Q_in(0) > Δ_0`: the free set is empty.
    EmptyFreeWorld,
    /// The start is in obstacle `obstacle`'s Δ-region.
    StartInRegion {
        /// Obstacle index.
        obstacle: usize,
    },
    /// The target is in obstacle `obstacle`'s Δ-region.
    TargetInRegion {
        /// Obstacle index.
        obstacle: usize,
    },
    /// The start is not inside the free world `|q| < ρ_f`.
    StartOutsideWorld,
    /// The target is not inside the free world `|q| < ρ_f`.
    TargetOutsideWorld,
    /// Two Δ-regions intersect.
    RegionsOverlap {
        /// First obstacle index.
        first: usize,
        /// Second obstacle index.
        second: usize,
    },
    /// A Δ-region reaches the workspace boundary `|q| = ρ_f`.
    RegionTouchesBoundary {
        /// Obstacle index.
        obstacle: usize,
    },
}

/// Admissibility of a scene (module docs, part 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Admissibility {
    /// `r_i^Δ` per obstacle (`None`: the obstacle never binds).
    pub region_radii: Vec<Option<f64>>,
    /// `ρ_f` (`None`: empty free world).
    pub free_world_radius: Option<f64>,
    /// Every violated condition (empty when admissible).
    pub issues: Vec<AdmissibilityIssue>,
}

impl Admissibility {
    /// Whether no condition is violated.
    pub fn is_admissible(&self) -> bool {
        self.issues.is_empty()
    }
}

/// The paper's sufficient bound `N(ε)` (module docs, part 2).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperBound {
    /// The `ε` used.
    pub epsilon: f64,
    /// `max√γ_d = ρ_0 + |q_d|`.
    pub max_target_distance: f64,
    /// The lemma bounds `e^{−1/2}/(√(2π) s_i²)`, workspace first (`∞` if `s_i = 0`).
    pub gradient_bounds: Vec<f64>,
    /// `N(ε)`.
    pub n_epsilon: f64,
}

/// Type of a critical point of `φ`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CriticalKind {
    /// A local minimum of `φ` other than the target: the flow can stop here.
    Minimum,
    /// A saddle of `φ` with `index` descending directions.
    Saddle {
        /// Number of negative eigenvalues of `∇²φ`.
        index: usize,
    },
    /// A local maximum of `φ`.
    Maximum,
    /// An eigenvalue of the Hessian is numerically zero (not Morse).
    Degenerate,
}

/// A critical point found by the certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct CriticalPoint<const N: usize> {
    /// Position.
    pub position: SVector<f64, N>,
    /// Classification.
    pub kind: CriticalKind,
    /// Eigenvalues of `∇²L` (ascending); `∇²φ`'s are these times `−φσ(L)/k`.
    pub log_ratio_hessian_eigenvalues: Vec<f64>,
    /// `|∇L|` at the accepted point.
    pub residual: f64,
    /// `L` there.
    pub log_ratio: f64,
    /// Largest obstacle collision probability there.
    pub max_collision_probability: f64,
}

/// The numerical certificate at one `k` (module docs, part 3).
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate<const N: usize> {
    /// The exponent checked.
    pub k: f64,
    /// Free seeds used.
    pub seeds: usize,
    /// Seeds whose gradient flow reached the target.
    pub seeds_reaching_target: usize,
    /// Every distinct critical point found other than the target.
    pub critical_points: Vec<CriticalPoint<N>>,
    /// `Σ (−1)^{index}` over the found critical points of `φ`, the target
    /// (a minimum) included.
    pub morse_sum: i64,
    /// The Euler characteristic of the free set, `1 + M (−1)^{N−1}` for `M`
    /// binding obstacles (ball minus `M` disjoint balls). For a Morse `φ`
    /// that equals 1 on the boundary the sums agree when every critical
    /// point was found; a mismatch means some were missed.
    pub expected_morse_sum: i64,
}

impl<const N: usize> Certificate<N> {
    /// The spurious local minima.
    pub fn spurious_minima(&self) -> impl Iterator<Item = &CriticalPoint<N>> {
        self.critical_points
            .iter()
            .filter(|c| c.kind == CriticalKind::Minimum)
    }

    /// The saddles.
    pub fn saddles(&self) -> impl Iterator<Item = &CriticalPoint<N>> {
        self.critical_points
            .iter()
            .filter(|c| matches!(c.kind, CriticalKind::Saddle { .. }))
    }

    /// The found critical points account for the topology of the free set
    /// (`morse_sum == expected_morse_sum`); otherwise some were missed.
    pub fn is_complete(&self) -> bool {
        self.morse_sum == self.expected_morse_sum
    }

    /// No spurious minimum and no degenerate critical point was found, and
    /// the search is complete in the sense of [`Certificate::is_complete`].
    pub fn passes(&self) -> bool {
        self.is_complete()
            && !self
                .critical_points
                .iter()
                .any(|c| matches!(c.kind, CriticalKind::Minimum | CriticalKind::Degenerate))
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

/// Full report of [`check_convergence`].
#[derive(Debug, Clone, PartialEq)]
pub struct ConvergenceReport<const N: usize> {
    /// The answer at the scene's `k`.
    pub verdict: Verdict,
    /// Part 1.
    pub admissibility: Admissibility,
    /// Part 2 (`None` if inadmissible, where no `ε > 0` exists).
    pub paper_bound: Option<PaperBound>,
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
pub fn check_convergence<const N: usize>(
    scene: &Scene<N>,
    start: &SVector<f64, N>,
    options: &CheckOptions,
) -> Result<ConvergenceReport<N>, CheckError> {
    let field = PnfField::new(scene)?;
    let admissibility = admissibility(&field, start)?;
    if !admissibility.is_admissible() {
        return Ok(ConvergenceReport {
            verdict: Verdict::Inadmissible,
            admissibility,
            paper_bound: None,
            certificate: None,
            k_search: Vec::new(),
            smallest_certified_k: None,
        });
    }
    let epsilon = paper_epsilon(&field)?;
    let paper_bound = (epsilon > 0.0).then(|| paper_bound(&field, epsilon));
    let domain = admissibility
        .free_world_radius
        .unwrap_or(scene.world_radius - scene.robot.radius);
    let certificate = certify(&field, domain, options)?;
    let mut k_search = Vec::new();
    let mut smallest_certified_k = None;
    let verdict = if certificate.passes() {
        Verdict::Guaranteed
    } else {
        Verdict::NotGuaranteed
    };
    if verdict == Verdict::NotGuaranteed {
        let trial = |k: f64, log: &mut Vec<KTrial>| -> Result<bool, CheckError> {
            let c = certify(&field.with_k(k)?, domain, options)?;
            let passes = c.passes();
            log.push(KTrial {
                k,
                spurious_minima: c.spurious_minima().count(),
                passes,
            });
            Ok(passes)
        };
        let mut lo = scene.k;
        let mut hi = (2.0 * scene.k.ceil()).max(2.0);
        let mut found = false;
        while hi <= options.max_k {
            if trial(hi, &mut k_search)? {
                found = true;
                break;
            }
            lo = hi;
            hi *= 2.0;
        }
        if found {
            loop {
                let mid = ((lo + hi) / 2.0).floor();
                if mid <= lo || mid >= hi {
                    break;
                }
                if trial(mid, &mut k_search)? {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            smallest_certified_k = Some(hi);
        }
    }
    Ok(ConvergenceReport {
        verdict,
        admissibility,
        paper_bound,
        certificate: Some(certificate),
        k_search,
        smallest_certified_k,
    })
}

/// Part 1 for a built field and a start point (module docs). Fails if
/// `start` is not finite or a radius cannot be solved (not observed).
pub fn admissibility<const N: usize>(
    field: &PnfField<N>,
    start: &SVector<f64, N>,
) -> Result<Admissibility, FieldError> {
    crate::field::check_query(start)?;
    let scene = field.scene();
    let dimension = N as u32;
    let robot_variance = scene.robot.std * scene.robot.std;
    let mut issues = Vec::new();
    let free_world_radius = complement_level_radius(
        dimension,
        scene.world_radius - scene.robot.radius,
        robot_variance,
        field.workspace_level(),
    )?;
    let levels = field.obstacle_levels();
    let mut region_radii = Vec::with_capacity(levels.len());
    for (i, level) in levels.iter().enumerate() {
        let (radius, variance) = radius_and_variance(scene, i);
        region_radii.push(level_radius(dimension, radius, variance, *level)?);
    }
    match free_world_radius {
        None => issues.push(AdmissibilityIssue::EmptyFreeWorld),
        Some(rho) => {
            if start.norm() >= rho {
                issues.push(AdmissibilityIssue::StartOutsideWorld);
            }
            if scene.target.norm() >= rho {
                issues.push(AdmissibilityIssue::TargetOutsideWorld);
            }
        }
    }
    for (i, radius) in region_radii.iter().enumerate() {
        let Some(r) = radius else { continue };
        let center = scene.obstacles[i].mean;
        if (start - center).norm() <= *r {
            issues.push(AdmissibilityIssue::StartInRegion { obstacle: i });
        }
        if (scene.target - center).norm() <= *r {
            issues.push(AdmissibilityIssue::TargetInRegion { obstacle: i });
        }
        if free_world_radius.is_some_and(|rho| center.norm() + r >= rho) {
            issues.push(AdmissibilityIssue::RegionTouchesBoundary { obstacle: i });
        }
        for (j, other) in region_radii.iter().enumerate().skip(i + 1) {
            let Some(s) = other else { continue };
            if (scene.obstacles[j].mean - center).norm() <= r + s {
                issues.push(AdmissibilityIssue::RegionsOverlap {
                    first: i,
                    second: j,
                });
            }
        }
    }
    Ok(Admissibility {
        region_radii,
        free_world_radius,
        issues,
    })
}

fn radius_and_variance<const N: usize>(scene: &Scene<N>, i: usize) -> (f64, f64) {
    let o = &scene.obstacles[i];
    (
        scene.robot.radius + o.radius,
        scene.robot.std * scene.robot.std + o.std * o.std,
    )
}

/// `N(ε)` of Eq. N epsilon at a given `ε > 0` (module docs, part 2).
pub fn paper_bound<const N: usize>(field: &PnfField<N>, epsilon: f64) -> PaperBound {
    let scene = field.scene();
    let lemma = |variance: f64| {
        if variance > 0.0 {
            (-0.5f64).exp() / ((2.0 * std::f64::consts::PI).sqrt() * variance)
        } else {
            f64::INFINITY
        }
    };
    let mut gradient_bounds = vec![lemma(scene.robot.std * scene.robot.std)];
    gradient_bounds
        .extend((0..scene.obstacles.len()).map(|i| lemma(radius_and_variance(scene, i).1)));
    let max_target_distance = scene.world_radius + scene.target.norm();
    let n_epsilon = max_target_distance * gradient_bounds.iter().sum::<f64>() / (2.0 * epsilon);
    PaperBound {
        epsilon,
        max_target_distance,
        gradient_bounds,
        n_epsilon,
    }
}

/// The `ε = min(ε_target, ε_sep)` of the module docs (part 2); `≤ 0` when
/// the scene is inadmissible. Fails if a root cannot be found (not observed).
pub fn paper_epsilon<const N: usize>(field: &PnfField<N>) -> Result<f64, FieldError> {
    let scene = field.scene();
    let betas = field.betas(&scene.target)?;
    let mut epsilon = betas.iter().copied().fold(f64::INFINITY, f64::min);
    let beta = |q: &SVector<f64, N>, index: usize| -> Result<f64, FieldError> {
        Ok(field.betas(q)?[index])
    };
    // min over t of max(β_a(x(t)), β_b(x(t))) on a segment where β_a rises and β_b falls.
    let crossing = |from: SVector<f64, N>,
                    to: SVector<f64, N>,
                    a: usize,
                    b: usize|
     -> Result<f64, FieldError> {
        let point = |t: f64| from + (to - from) * t;
        let f = |t: f64| -> Result<f64, FieldError> {
            let betas = field.betas(&point(t))?;
            Ok(betas[a] - betas[b])
        };
        let (f0, f1) = (f(0.0)?, f(1.0)?);
        if f0 >= 0.0 {
            return beta(&from, a);
        }
        if f1 <= 0.0 {
            return beta(&to, b);
        }
        let t = brent(f, 0.0, 1.0, f0, f1)?;
        beta(&point(t), a)
    };
    let count = scene.obstacles.len();
    for i in 0..count {
        let qi = scene.obstacles[i].mean;
        for j in i + 1..count {
            let qj = scene.obstacles[j].mean;
            if qi != qj {
                epsilon = epsilon.min(crossing(qi, qj, i + 1, j + 1)?);
            } else {
                epsilon = epsilon.min(beta(&qi, i + 1)?.max(beta(&qi, j + 1)?));
            }
        }
        // Outward ray through q_i up to well outside the world.
        let norm = qi.norm();
        let direction = if norm > 0.0 {
            qi / norm
        } else {
            let mut e = SVector::<f64, N>::zeros();
            e[0] = 1.0;
            e
        };
        let reach = scene.world_radius - scene.robot.radius + 10.0 * scene.robot.std + 1.0;
        epsilon = epsilon.min(crossing(qi, direction * reach.max(norm + 1.0), i + 1, 0)?);
    }
    Ok(epsilon)
}

/// SplitMix64, for the deterministic seed jitter.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The jittered seed grid over `[−ρ, ρ]^N`, restricted to the ball `|q| < ρ`.
fn seed_points<const N: usize>(domain: f64, options: &CheckOptions) -> Vec<SVector<f64, N>> {
    let m = options.seeds_per_axis;
    let cell = 2.0 * domain / m as f64;
    let mut rng = SplitMix64(options.seed);
    let total = m.checked_pow(N as u32).unwrap_or(usize::MAX);
    let mut out = Vec::new();
    for index in 0..total {
        let mut q = SVector::<f64, N>::zeros();
        let mut rest = index;
        for axis in 0..N {
            let j = rest % m;
            rest /= m;
            let jitter = 0.5 * (rng.next_unit() - 0.5);
            q[axis] = -domain + (j as f64 + 0.5 + jitter) * cell;
        }
        if q.norm() < domain {
            out.push(q);
        }
    }
    out
}

/// `(∇L, ∇²L)` at a point.
type Local<const N: usize> = (SVector<f64, N>, SMatrix<f64, N, N>);

/// Channel centres: the midpoint of the gap between every two Δ-regions
/// (on the segment joining the centres) and between every region and the
/// free-world boundary (on the ray through the centre). Saddles sit in
/// such gaps, which may be too narrow for any grid seed.
fn channel_points<const N: usize>(
    field: &PnfField<N>,
    domain: f64,
) -> Result<Vec<SVector<f64, N>>, CheckError> {
    let scene = field.scene();
    let dimension = N as u32;
    let mut regions = Vec::new();
    for (i, level) in field.obstacle_levels().iter().enumerate() {
        let (radius, variance) = radius_and_variance(scene, i);
        if let Some(r) =
            level_radius(dimension, radius, variance, *level).map_err(FieldError::from)?
        {
            regions.push((scene.obstacles[i].mean, r));
        }
    }
    let mut out = Vec::new();
    for (a, &(qa, ra)) in regions.iter().enumerate() {
        for &(qb, rb) in regions.iter().skip(a + 1) {
            let d = (qb - qa).norm();
            if d > ra + rb {
                out.push(qa + (qb - qa) * ((ra + 0.5 * (d - ra - rb)) / d));
            }
        }
        let norm = qa.norm();
        let direction = if norm > 0.0 {
            qa / norm
        } else {
            let mut e = SVector::<f64, N>::zeros();
            e[0] = 1.0;
            e
        };
        if norm + ra < domain {
            out.push(direction * (norm + ra + 0.5 * (domain - norm - ra)));
        }
    }
    Ok(out)
}

/// `∇L` and its symmetrised finite-difference Hessian at `q`; `None` if `q`
/// or a stencil point is not free.
fn gradient_and_hessian<const N: usize>(
    field: &PnfField<N>,
    q: &SVector<f64, N>,
    step: f64,
) -> Result<Option<Local<N>>, FieldError> {
    let centre = field.sample(q)?;
    if !centre.free {
        return Ok(None);
    }
    let mut jacobian = SMatrix::<f64, N, N>::zeros();
    for axis in 0..N {
        let mut e = SVector::<f64, N>::zeros();
        e[axis] = step;
        let plus = field.sample(&(q + e))?;
        let minus = field.sample(&(q - e))?;
        if !(plus.free && minus.free) {
            return Ok(None);
        }
        jacobian.set_column(
            axis,
            &((plus.log_ratio_gradient - minus.log_ratio_gradient) / (2.0 * step)),
        );
    }
    Ok(Some((
        centre.log_ratio_gradient,
        0.5 * (jacobian + jacobian.transpose()),
    )))
}

/// Damped Newton (Levenberg–Marquardt on `|∇L|²`) from `q`; returns the
/// converged point with its gradient and Hessian, or `None`.
fn newton<const N: usize>(
    field: &PnfField<N>,
    start: SVector<f64, N>,
    domain: f64,
    options: &CheckOptions,
) -> Result<Option<(SVector<f64, N>, Local<N>)>, FieldError> {
    let step = 1e-5 * domain;
    let target = *field.target();
    let k = field.k();
    let mut q = start;
    let Some((mut g, mut h)) = gradient_and_hessian(field, &q, step)? else {
        return Ok(None);
    };
    for _ in 0..options.newton_iterations {
        let distance = (q - target).norm();
        if distance == 0.0 {
            return Ok(None);
        }
        let tolerance = 1e-8 * 2.0 * k / distance;
        if g.norm() <= tolerance {
            return Ok(Some((q, (g, h))));
        }
        let hg = h * g;
        let h2 = h * h;
        let scale = h2.trace().abs() / N as f64;
        let mut accepted = false;
        for attempt in 0..10 {
            let mu = if attempt == 0 {
                0.0
            } else {
                scale * 1e-6 * 10f64.powi(attempt)
            };
            let system = h2 + SMatrix::<f64, N, N>::identity() * mu;
            // Dynamic matrices: nalgebra's decompositions need typenum bounds
            // that a generic `const N` cannot name.
            let dynamic = DMatrix::from_iterator(N, N, system.iter().copied());
            let rhs = DVector::from_iterator(N, hg.iter().map(|x| -x));
            let Some(solution) = dynamic.lu().solve(&rhs) else {
                continue;
            };
            let delta = SVector::<f64, N>::from_iterator(solution.iter().copied());
            if !delta.iter().all(|x| x.is_finite()) || delta.norm() > 0.25 * domain {
                continue;
            }
            let candidate = q + delta;
            if let Some((g_new, h_new)) = gradient_and_hessian(field, &candidate, step)? {
                if g_new.norm() < g.norm() {
                    q = candidate;
                    g = g_new;
                    h = h_new;
                    accepted = true;
                    break;
                }
            }
        }
        if !accepted {
            break;
        }
    }
    let distance = (q - target).norm();
    if distance > 0.0 && g.norm() <= 1e-8 * 2.0 * k / distance {
        return Ok(Some((q, (g, h))));
    }
    Ok(None)
}

fn classify<const N: usize>(
    field: &PnfField<N>,
    q: SVector<f64, N>,
    g: SVector<f64, N>,
    h: SMatrix<f64, N, N>,
) -> Result<CriticalPoint<N>, FieldError> {
    let gamma = (q - field.target()).norm_squared();
    let scale = 2.0 * field.k() / gamma;
    let dynamic = DMatrix::from_iterator(N, N, h.iter().copied());
    let mut eigenvalues: Vec<f64> = dynamic.symmetric_eigenvalues().iter().copied().collect();
    eigenvalues.sort_by(f64::total_cmp);
    let kind = if eigenvalues.iter().any(|l| l.abs() <= 1e-6 * scale) {
        CriticalKind::Degenerate
    } else {
        let positive = eigenvalues.iter().filter(|l| **l > 0.0).count();
        match positive {
            0 => CriticalKind::Minimum,
            p if p == N => CriticalKind::Maximum,
            p => CriticalKind::Saddle { index: p },
        }
    };
    let sample = field.sample(&q)?;
    Ok(CriticalPoint {
        position: q,
        kind,
        log_ratio_hessian_eigenvalues: eigenvalues,
        residual: g.norm(),
        log_ratio: sample.log_ratio,
        max_collision_probability: sample.max_collision_probability,
    })
}

/// Part 3 at the field's `k` over the free world of radius `domain`
/// (module docs). Fails if `domain` is not finite and positive,
/// `seeds_per_axis` is 0, or the field cannot be sampled (not observed).
pub fn certify<const N: usize>(
    field: &PnfField<N>,
    domain: f64,
    options: &CheckOptions,
) -> Result<Certificate<N>, CheckError> {
    if !(domain.is_finite() && domain > 0.0) {
        return Err(CheckError::InvalidOption {
            name: "domain",
            requirement: "finite and > 0",
            value: domain,
        });
    }
    if options.seeds_per_axis == 0 {
        return Err(CheckError::InvalidOption {
            name: "seeds_per_axis",
            requirement: ">= 1",
            value: options.seeds_per_axis as f64,
        });
    }
    let merge = 1e-6 * domain;
    let mut found: Vec<CriticalPoint<N>> = Vec::new();
    let mut seeds = 0;
    let mut reaching = 0;
    let record = |point: CriticalPoint<N>, found: &mut Vec<CriticalPoint<N>>| {
        if !found
            .iter()
            .any(|c| (c.position - point.position).norm() <= merge)
        {
            found.push(point);
        }
    };
    let mut seeds_all = seed_points::<N>(domain, options);
    seeds_all.extend(channel_points(field, domain)?);
    for seed in seeds_all {
        if !field.sample(&seed)?.free {
            continue;
        }
        seeds += 1;
        let end = flow(field, seed, domain, options)?;
        let mut starts = vec![seed];
        if end.reached {
            reaching += 1;
        } else {
            starts.push(end.end);
        }
        if let Some(slowest) = end.slowest {
            starts.push(slowest);
        }
        for start in starts {
            if let Some((q, (g, h))) = newton(field, start, domain, options)? {
                record(classify(field, q, g, h)?, &mut found);
            }
        }
    }
    let mut binding = 0i64;
    for (i, obstacle) in field.scene().obstacles.iter().enumerate() {
        if field.betas(&obstacle.mean)?[i + 1] <= 0.0 {
            binding += 1;
        }
    }
    let sign = if N % 2 == 0 { -1 } else { 1 };
    let expected_morse_sum = 1 + sign * binding;
    let morse_sum = 1 + found
        .iter()
        .map(|c| match c.kind {
            CriticalKind::Minimum => 1,
            CriticalKind::Saddle { index } => {
                if index % 2 == 0 {
                    1
                } else {
                    -1
                }
            }
            CriticalKind::Maximum => {
                if N % 2 == 0 {
                    1
                } else {
                    -1
                }
            }
            CriticalKind::Degenerate => 0,
        })
        .sum::<i64>();
    Ok(Certificate {
        k: field.k(),
        seeds,
        seeds_reaching_target: reaching,
        critical_points: found,
        morse_sum,
        expected_morse_sum,
    })
}

/// Where a seed's gradient flow ended.
struct FlowEnd<const N: usize> {
    reached: bool,
    end: SVector<f64, N>,
    /// The accepted point (other than the end) with the smallest relative
    /// gradient `|∇L|·|q − q_d|/(2k)`: where the flow passed closest to a
    /// critical point, typically a saddle.
    slowest: Option<SVector<f64, N>>,
}

/// The planner's step rule (crate::planner) with long steps, tracking the
/// slowest point; no path is stored.
fn flow<const N: usize>(
    field: &PnfField<N>,
    seed: SVector<f64, N>,
    domain: f64,
    options: &CheckOptions,
) -> Result<FlowEnd<N>, CheckError> {
    let max_step = domain / 8.0;
    let min_step = 1e-6 * domain;
    let goal = 1e-6 * domain;
    let target = *field.target();
    let k = field.k();
    let mut q = seed;
    let mut current = field.sample(&q)?;
    let mut h = max_step;
    let mut slowest: Option<(f64, SVector<f64, N>)> = None;
    let mut reached = false;
    'steps: for _ in 0..options.flow_steps {
        let distance = (q - target).norm();
        if distance <= goal {
            reached = true;
            break;
        }
        let relative = current.log_ratio_gradient.norm() * distance / (2.0 * k);
        if slowest.is_none_or(|(r, _)| relative < r) {
            slowest = Some((relative, q));
        }
        let direction = current.descent_direction();
        if direction == SVector::<f64, N>::zeros() {
            break;
        }
        loop {
            let trial_length = h.min(distance);
            let trial = q + direction * trial_length;
            let sample = field.sample(&trial)?;
            if sample.free && sample.log_ratio > current.log_ratio {
                q = trial;
                current = sample;
                h = (2.0 * trial_length).min(max_step);
                break;
            }
            h = 0.5 * trial_length;
            if h < min_step {
                break 'steps;
            }
        }
    }
    let slowest = slowest
        .map(|(_, p)| p)
        .filter(|p| (p - q).norm() > 1e-3 * domain);
    Ok(FlowEnd {
        reached,
        end: q,
        slowest,
    })
}

impl std::fmt::Display for AdmissibilityIssue {
    /// One clause naming the bodies involved (`obstacles[i]`, the start,
    /// the target), without values; [`Admissibility`]'s `Display` adds them.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            AdmissibilityIssue::EmptyFreeWorld => {
                f.write_str("the free world is empty (leaving the world is too likely everywhere)")
            }
            AdmissibilityIssue::StartInRegion { obstacle } => {
                write!(f, "the start is inside obstacles[{obstacle}]'s Δ-region")
            }
            AdmissibilityIssue::TargetInRegion { obstacle } => {
                write!(f, "the target is inside obstacles[{obstacle}]'s Δ-region")
            }
            AdmissibilityIssue::StartOutsideWorld => {
                f.write_str("the start is outside the free world")
            }
            AdmissibilityIssue::TargetOutsideWorld => {
                f.write_str("the target is outside the free world")
            }
            AdmissibilityIssue::RegionsOverlap { first, second } => {
                write!(
                    f,
                    "the Δ-regions of obstacles[{first}] and obstacles[{second}] overlap"
                )
            }
            AdmissibilityIssue::RegionTouchesBoundary { obstacle } => write!(
                f,
                "obstacles[{obstacle}]'s Δ-region reaches the workspace boundary"
            ),
        }
    }
}

impl std::fmt::Display for Admissibility {
    /// Every issue with the radii it involves, `; `-separated (`admissible`
    /// when there is none).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.issues.is_empty() {
            return f.write_str("admissible");
        }
        let region = |i: usize| match self.region_radii.get(i).copied().flatten() {
            Some(r) => format!("Δ-region radius {r:.3}"),
            None => "no Δ-region".to_string(),
        };
        let free = self
            .free_world_radius
            .map_or("empty".to_string(), |r| format!("{r:.3}"));
        for (position, issue) in self.issues.iter().enumerate() {
            if position > 0 {
                f.write_str("; ")?;
            }
            write!(f, "{issue}")?;
            match *issue {
                AdmissibilityIssue::EmptyFreeWorld => Ok(()),
                AdmissibilityIssue::StartInRegion { obstacle }
                | AdmissibilityIssue::TargetInRegion { obstacle } => {
                    write!(f, " ({})", region(obstacle))
                }
                AdmissibilityIssue::StartOutsideWorld | AdmissibilityIssue::TargetOutsideWorld => {
                    write!(f, " (free world radius {free})")
                }
                AdmissibilityIssue::RegionsOverlap { first, second } => {
                    write!(f, " ({} and {})", region(first), region(second))
                }
                AdmissibilityIssue::RegionTouchesBoundary { obstacle } => {
                    write!(f, " ({}, free world radius {free})", region(obstacle))
                }
            }?;
        }
        Ok(())
    }
}
