//! Part 3 of the convergence check, **the numerical certificate** at one
//! `k` (docs/math.md §6.3): search the free set for critical points of `φ`,
//! classify each by its Hessian, and check the list against the topology of
//! the free set.
//!
//! The rule:
//! * **What is searched.** Critical points of `φ` in the free set are those
//!   of `L = ln(β/γ^k)` (`∇φ = −(φσ(L)/k)∇L`, the prefactor positive away
//!   from `q_d`); `L` is well scaled where `φ` rounds to 1.
//! * **Start points.** A grid of `seeds_per_axis^N` cell centres over
//!   `[−ρ_f, ρ_f]^N`, each jittered by up to a quarter cell with the
//!   [`SplitMix64`] stream of [`CheckOptions::seed`], the free ones kept;
//!   plus *channel seeds*, the midpoint of the gap between every two
//!   Δ-regions and between every region and the free-world boundary.
//! * **From each start.** The gradient flow with the planner's step rule
//!   (steps up to `ρ_f/8`, at most [`CheckOptions::flow_steps`]), then damped
//!   Newton (Levenberg–Marquardt on `|∇L|²`, steps at most `ρ_f/4`, staying
//!   free, at most [`CheckOptions::newton_iterations`]) from the start, from
//!   the flow's end and from its slowest point (smallest
//!   `|∇L|·|q − q_d|/(2k)`). A point is accepted when
//!   `|∇L| ≤ 1e-8 · 2k/|q − q_d|`; points closer than `1e-6·ρ_f` merge.
//! * **Classification.** `∇²L` is the symmetrised central difference of the
//!   analytic `∇L` (step `1e-5·ρ_f`); `φ`'s minima are `L`'s maxima
//!   (`∇²φ = −(φσ(L)/k)∇²L` at a critical point). An eigenvalue of `∇²L`
//!   below `1e-6 · 2k/γ` in magnitude makes the point degenerate.
//! * **Completeness.** For a Morse `φ` equal to 1 on the boundary of a ball
//!   minus `M` disjoint balls (`M` binding obstacles),
//!   `Σ (−1)^{index} = χ = 1 + M(−1)^{N−1}`; the certificate records both
//!   sums.
//! * **Pass.** No spurious minimum, no degenerate point, and the sums agree.
//! * **Threads.** The seeds' searches are independent and run on
//!   [`CheckOptions::threads`] threads; their outcomes are merged in seed
//!   order, so the certificate is the same whatever the thread count
//!   (tested).

use super::regions::StarRegion;
use super::{CheckError, CheckOptions, outward_direction, radius_and_variance};
use crate::field::{FieldError, NavigationField, PnfField};
use crate::hashing::SplitMix64;
use crate::threshold::level_radius;
use nalgebra::{DMatrix, DVector, SMatrix, SVector};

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

/// The numerical certificate at one `k` (part 3 of the check, see
/// [`certify`]).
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

/// Part 3 at the field's `k` over the free world of radius `domain` (the
/// rule in the [module docs](crate::convergence)). Fails if `domain` is not
/// finite and positive, `seeds_per_axis` is 0, or the field cannot be
/// sampled (not observed).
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
    // Each seed's search is independent; they run on the available cores
    // and are merged in seed order, so the result does not depend on the
    // thread count.
    for outcome in search_seeds(field, &seeds_all, domain, options) {
        let Some((reached_target, points)) = outcome? else {
            continue;
        };
        seeds += 1;
        if reached_target {
            reaching += 1;
        }
        for point in points {
            record(point, &mut found);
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
    let morse_sum = 1 + found.iter().map(|c| morse_sign::<N>(c.kind)).sum::<i64>();
    Ok(Certificate {
        k: field.k(),
        seeds,
        seeds_reaching_target: reaching,
        critical_points: found,
        morse_sum,
        expected_morse_sum,
    })
}

/// What one seed's search gives: `None` if the seed is not free, else
/// whether its flow reached the target and the critical points its Newton
/// searches accepted (in the order of their starts).
type SeedOutcome<const N: usize> = Result<Option<(bool, Vec<CriticalPoint<N>>)>, CheckError>;

/// The search from one seed (module docs): flow, then Newton from the
/// seed, the flow's end (if it did not reach the target) and its slowest
/// point.
fn search_seed<const N: usize>(
    field: &PnfField<N>,
    seed: SVector<f64, N>,
    domain: f64,
    options: &CheckOptions,
) -> SeedOutcome<N> {
    if !field.sample(&seed)?.free {
        return Ok(None);
    }
    let end = flow(field, seed, domain, options)?;
    let mut starts = vec![seed];
    if !end.reached {
        starts.push(end.end);
    }
    if let Some(slowest) = end.slowest {
        starts.push(slowest);
    }
    let mut points = Vec::new();
    for start in starts {
        if let Some((q, (g, h))) = newton(field, start, domain, options)? {
            points.push(classify(field, q, g, h)?);
        }
    }
    Ok(Some((end.reached, points)))
}

/// [`search_seed`] for every seed, on [`CheckOptions::threads`] threads
/// (0: the available cores; seeds claimed one at a time from a shared
/// counter); the outcomes are returned in seed order.
fn search_seeds<const N: usize>(
    field: &PnfField<N>,
    seeds: &[SVector<f64, N>],
    domain: f64,
    options: &CheckOptions,
) -> Vec<SeedOutcome<N>> {
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    let threads = match options.threads {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        n => n,
    }
    .min(seeds.len().max(1));
    if threads <= 1 {
        return seeds
            .iter()
            .map(|&seed| search_seed(field, seed, domain, options))
            .collect();
    }
    let next = AtomicUsize::new(0);
    let outcomes: Mutex<Vec<Option<SeedOutcome<N>>>> =
        Mutex::new((0..seeds.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&seed) = seeds.get(index) else {
                        break;
                    };
                    let outcome = search_seed(field, seed, domain, options);
                    if let Ok(mut slots) = outcomes.lock() {
                        slots[index] = Some(outcome);
                    }
                }
            });
        }
    });
    outcomes
        .into_inner()
        .unwrap_or_default()
        .into_iter()
        .map(|outcome| outcome.unwrap_or(Ok(None)))
        .collect()
}

/// `(−1)^{index}` of a critical point of `φ` in `N` dimensions (a maximum
/// has index `N`; a degenerate point contributes nothing).
fn morse_sign<const N: usize>(kind: CriticalKind) -> i64 {
    let parity = |index: usize| if index % 2 == 0 { 1 } else { -1 };
    match kind {
        CriticalKind::Minimum => 1,
        CriticalKind::Saddle { index } => parity(index),
        CriticalKind::Maximum => parity(N),
        CriticalKind::Degenerate => 0,
    }
}

/// The jittered seed grid over `[−ρ, ρ]^N`, restricted to the ball `|q| < ρ`.
fn seed_points<const N: usize>(domain: f64, options: &CheckOptions) -> Vec<SVector<f64, N>> {
    let m = options.seeds_per_axis;
    let cell = 2.0 * domain / m as f64;
    let mut rng = SplitMix64::new(options.seed);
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
    if !field.scene().is_isotropic() {
        return star_channel_points(field, domain);
    }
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
        let direction = outward_direction(&qa);
        if norm + ra < domain {
            out.push(direction * (norm + ra + 0.5 * (domain - norm - ra)));
        }
    }
    Ok(out)
}

/// [`channel_points`] for star-shaped Δ-regions (a full covariance,
/// [`super::regions`]): the gaps are measured along the same lines, with
/// each region's extent along the line in place of a ball radius, and the
/// free world's extent along the ray through the centre in place of
/// `domain` (where that boundary exists).
fn star_channel_points<const N: usize>(
    field: &PnfField<N>,
    domain: f64,
) -> Result<Vec<SVector<f64, N>>, CheckError> {
    let scene = field.scene();
    let mut regions = Vec::new();
    for i in 0..scene.obstacles.len() {
        if let Some(region) = StarRegion::obstacle(field, i)? {
            regions.push(region);
        }
    }
    let world = StarRegion::free_world(field)?;
    let mut out = Vec::new();
    for (a, region) in regions.iter().enumerate() {
        let qa = region.centre();
        for other in regions.iter().skip(a + 1) {
            let qb = other.centre();
            let d = (qb - qa).norm();
            if d == 0.0 {
                continue;
            }
            let u = (qb - qa) / d;
            let ra = region.radius_along(&u)?;
            let rb = other.radius_along(&(-u))?;
            if d > ra + rb {
                out.push(qa + u * (ra + 0.5 * (d - ra - rb)));
            }
        }
        let norm = qa.norm();
        let direction = outward_direction(&qa);
        let ra = region.radius_along(&direction)?;
        let outer = match &world {
            Some(w) => w.radius_along(&direction)?,
            None => domain,
        };
        if norm + ra < outer {
            out.push(direction * (norm + ra + 0.5 * (outer - norm - ra)));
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

/// The critical point at `q` with gradient `g` and Hessian `h` of `L`,
/// classified by the signs of `h`'s eigenvalues.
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

/// Where a seed's gradient flow ended.
struct FlowEnd<const N: usize> {
    reached: bool,
    end: SVector<f64, N>,
    /// The accepted point (other than the end) with the smallest relative
    /// gradient `|∇L|·|q − q_d|/(2k)`: where the flow passed closest to a
    /// critical point, typically a saddle.
    slowest: Option<SVector<f64, N>>,
}

/// The planner's step rule ([`crate::planner`]) with long steps, tracking
/// the slowest point; no path is stored.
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
