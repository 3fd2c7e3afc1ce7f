//! The Probability Navigation Function (paper Eq. NF and Eq. beta 1;
//! docs/math.md §4, with the thresholds of §3).
//!
//! Per obstacle `i ≥ 1`: `β_i(q) = ℓ_i − p_i(q)`, `p_i = F_n(|q − q_i|; R_i, s_i²)`,
//! `R_i = r_r + r_i`, `s_i² = σ_r² + σ_i²`, the level `ℓ_i` from the
//! [`Threshold`] (`Δ`, or `p_Δ` in confidence
//! mode) — the obstacle's own one under a risk allocation
//! ([`Scene::obstacle_threshold`]). `∇β_i = −∇p_i = −(∂F/∂d)·(q − q_i)/|q − q_i|` (zero when
//! `q = q_i`), with `∂F/∂d` = [`CollisionProbability::derivative`](crate::probability::CollisionProbability).
//!
//! Workspace: `β_0(q) = Δ_0 − Q_in(q)`, `Q_in` the directly computed
//! complement of `P_in = F_n(|q|; ρ_0 − r_r, σ_r²)`, and
//! `∇β_0 = ∇P_in = (∂P_in/∂d)·q/|q|`. `Δ_0` is
//! [`Threshold::workspace_level`](crate::threshold::Threshold::workspace_level).
//!
//! **Thin beliefs (docs/math.md §4.1).** As `s_i → 0`, `p_i` tends to the
//! indicator of the disc `|q − q_i| ≤ R_i` and `ℓ_i − p_i` to a step: the
//! barrier around the Δ-region gets as thin as `s_i` and vanishes (with
//! its gradient) at `s_i = 0`, so nothing repels the robot before it
//! touches the obstacle. The barrier's *width* is therefore floored at
//! `w_i = κ R_i` ([`BARRIER_WIDTH_RATIO`] `= κ`) while its *position* stays
//! exact: for `s_i < w_i`,
//!
//! ```text
//! β_i(q) = ℓ_i − F_n(|q − q_i| − r_i^Δ + r_i^w; R_i, w_i²),
//! ```
//!
//! `r_i^Δ` the Δ-region radius at the true `s_i²` (`R_i` at `s_i = 0`) and
//! `r_i^w` the one at `w_i²`. `β_i` vanishes exactly on the true
//! Δ-boundary (the free set is unchanged: `β_i > 0 ⇔ p_i < ℓ_i`), equals
//! the unfloored term at `s_i = w_i` and is continuous in `s_i` down to 0,
//! where it vanishes linearly at `|q − q_i| = R_i` with a finite gradient,
//! like the NF's distance term. The workspace term is floored the same way
//! with `w_0 = κ r_r` about the free-world radius. Reported collision
//! probabilities are always the true `p_i`.
//!
//! **Beliefs with covariance (docs/covariance.md).** When the robot or
//! obstacle `i` has a full covariance ([`Scene::covariances`]) the term
//! uses the exact `p_i = P(|X| ≤ R_i)` for `X ~ N(q − q_i, Σ_r + Σ_i)`
//! and its gradient vector `∇β_i = −∂p/∂g`
//! ([`collision_probability_cov2`](crate::probability::collision_probability_cov2)/`3`);
//! the workspace term likewise uses `X ~ N(q, Σ_r)`. Only
//! max-collision-probability levels are defined for such terms (the
//! confidence construction's `R_Δ` is an isotropic quantity). Thin
//! directions are floored by raising every eigenvalue below `w_i²` to
//! `w_i²` (the anisotropic Δ-boundary has no closed-form shift, so the
//! floored term's boundary is that of the raised covariance, not the exact
//! one). Isotropic terms never call the covariance routines: a scene
//! without covariances computes exactly what it did before.
//!
//! The value and gradient are assembled in the stable log form of the
//! [module docs](crate::field). Levels are computed once in
//! [`PnfField::new`] (in confidence mode that is one quadrature-based root
//! per obstacle); [`PnfField::with_k`] reuses them.

use super::scene::floor_eigenvalues;
use super::{
    FieldError, FieldSample, NEGLIGIBLE, NavigationField, Scene, check_query, finish_sample,
    negligible_bound, term_probability,
};
use crate::probability::{
    CollisionProbability, CovarianceProbability, ProbabilityError, collision_probability,
};
use crate::threshold::{BARRIER_WIDTH_RATIO, Threshold, complement_level_radius, level_radius};
use nalgebra::{SMatrix, SVector};

/// A term's full covariance: the exact one and, where an eigenvalue is
/// below the barrier floor `w²`, the floored one the barrier uses.
#[derive(Debug, Clone, Copy, PartialEq)]
struct FullCovariance<const N: usize> {
    exact: SMatrix<f64, N, N>,
    barrier: Option<SMatrix<f64, N, N>>,
}

impl<const N: usize> FullCovariance<N> {
    fn new(exact: SMatrix<f64, N, N>, contact_radius: f64) -> Self {
        let width = BARRIER_WIDTH_RATIO * contact_radius;
        FullCovariance {
            exact,
            barrier: floor_eigenvalues(&exact, width * width),
        }
    }

    /// The exact probability and the barrier's (the same when unfloored),
    /// or both the rigorous bound of [`negligible_bound`] where it is below
    /// `1e-30·level` (the floored covariance's eigenvalues are at least the
    /// exact ones, so its bound bounds both); [`term_probability`] falls
    /// back to the bound where the quadrature does not converge.
    fn evaluate(
        &self,
        offset: &SVector<f64, N>,
        radius: f64,
        level: f64,
    ) -> Result<(CovarianceProbability<N>, CovarianceProbability<N>), FieldError> {
        let widest = self.barrier.as_ref().unwrap_or(&self.exact);
        if let Some(bound) = negligible_bound(offset, widest, radius, NEGLIGIBLE * level)? {
            return Ok((bound, bound));
        }
        let exact = term_probability(offset, &self.exact, radius, level)?;
        let barrier = match &self.barrier {
            None => exact,
            Some(floored) => term_probability(offset, floored, radius, level)?,
        };
        Ok((exact, barrier))
    }

    /// The barrier's largest eigenvalue (for the paper bound's variances).
    fn barrier_variance(&self) -> f64 {
        let envelope = super::envelope_std(self.barrier.as_ref().unwrap_or(&self.exact));
        envelope * envelope
    }
}

/// `ℓ_i` of a term with a full covariance: only `Δ` is defined.
fn anisotropic_level(threshold: Threshold) -> Result<f64, FieldError> {
    match threshold {
        Threshold::MaxCollisionProbability(delta) => Ok(delta),
        Threshold::Confidence(_) => Err(FieldError::Anisotropic(
            "the confidence threshold (the paper's R_Δ)",
        )),
    }
}

/// A floored barrier: the term is evaluated at `variance` (`w²`) and at the
/// distance shifted by `shift` (`r^w − r^Δ`) so that it vanishes on the true
/// boundary.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Barrier {
    variance: f64,
    shift: f64,
}

impl Barrier {
    /// The floored barrier of a term of contact radius `radius` and true
    /// variance `variance`, whose boundary radius at a variance is
    /// `boundary(variance)`; `None` when the true STD is at least the floor
    /// (the term is used as it is) or a boundary does not exist.
    fn of(
        contact_radius: f64,
        variance: f64,
        boundary: impl Fn(f64) -> Result<Option<f64>, FieldError>,
    ) -> Result<Option<Barrier>, FieldError> {
        let width = BARRIER_WIDTH_RATIO * contact_radius;
        if variance.sqrt() >= width {
            return Ok(None);
        }
        let floored = width * width;
        match (boundary(variance)?, boundary(floored)?) {
            (Some(exact), Some(wide)) => Ok(Some(Barrier {
                variance: floored,
                shift: wide - exact,
            })),
            _ => Ok(None),
        }
    }
}

/// `F_n` of a term at distance `d`: the floored barrier's when there is one.
fn barrier_probability(
    dimension: u32,
    d: f64,
    radius: f64,
    variance: f64,
    barrier: Option<Barrier>,
) -> Result<CollisionProbability, ProbabilityError> {
    match barrier {
        None => collision_probability(dimension, d, radius, variance),
        Some(b) => collision_probability(dimension, (d + b.shift).max(0.0), radius, b.variance),
    }
}

/// Precomputed data of one obstacle term.
#[derive(Debug, Clone, PartialEq)]
struct Term<const N: usize> {
    center: SVector<f64, N>,
    radius: f64,
    variance: f64,
    level: f64,
    barrier: Option<Barrier>,
    covariance: Option<FullCovariance<N>>,
}

/// The PNF of a [`Scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct PnfField<const N: usize> {
    scene: Scene<N>,
    terms: Vec<Term<N>>,
    world_inner_radius: f64,
    robot_variance: f64,
    workspace_level: f64,
    workspace_barrier: Option<Barrier>,
    robot_covariance: Option<FullCovariance<N>>,
}

impl<const N: usize> PnfField<N> {
    /// Validates the scene and precomputes every obstacle's level `ℓ_i`.
    /// Fails on an invalid scene or if a level cannot be computed.
    pub fn new(scene: &Scene<N>) -> Result<Self, FieldError> {
        scene.validate()?;
        let dimension = N as u32;
        let robot_variance = scene.robot.std * scene.robot.std;
        let mut terms = Vec::with_capacity(scene.obstacles.len());
        for (index, obstacle) in scene.obstacles.iter().enumerate() {
            let radius = scene.robot.radius + obstacle.radius;
            let variance = robot_variance + obstacle.std * obstacle.std;
            if let Some(covariance) = scene.offset_covariance(index) {
                terms.push(Term {
                    center: obstacle.mean,
                    radius,
                    variance,
                    level: anisotropic_level(scene.obstacle_threshold(index))?,
                    barrier: None,
                    covariance: Some(FullCovariance::new(covariance, radius)),
                });
                continue;
            }
            let level = scene
                .obstacle_threshold(index)
                .obstacle_level(dimension, radius, variance)?;
            let barrier = Barrier::of(radius, variance, |v| {
                Ok(level_radius(dimension, radius, v, level)?)
            })?;
            terms.push(Term {
                center: obstacle.mean,
                radius,
                variance,
                level,
                barrier,
                covariance: None,
            });
        }
        let world_inner_radius = scene.world_radius - scene.robot.radius;
        let workspace_level = scene.threshold.workspace_level();
        // Q_in is evaluated at |q| + (ρ^w − ρ_f), ρ the free-world radii
        // (`Q_in = Δ_0`), so β_0 still vanishes exactly at |q| = ρ_f.
        let robot_covariance = scene
            .robot_full_covariance()
            .map(|c| FullCovariance::new(c, scene.robot.radius));
        let workspace_barrier = match robot_covariance {
            Some(_) => None,
            None => Barrier::of(scene.robot.radius, robot_variance, |v| {
                Ok(complement_level_radius(
                    dimension,
                    world_inner_radius,
                    v,
                    workspace_level,
                )?)
            })?,
        };
        Ok(PnfField {
            scene: scene.clone(),
            terms,
            world_inner_radius,
            robot_variance,
            workspace_level,
            workspace_barrier,
            robot_covariance,
        })
    }

    /// The same field with exponent `k` (levels are reused). Fails if `k`
    /// is not finite or below 1.
    pub fn with_k(&self, k: f64) -> Result<Self, FieldError> {
        let scene = self.scene.with_k(k);
        scene.validate()?;
        Ok(PnfField {
            scene,
            ..self.clone()
        })
    }

    /// `ℓ_i` for each obstacle (`Δ`, or `p_Δ` in confidence mode).
    pub fn obstacle_levels(&self) -> Vec<f64> {
        self.terms.iter().map(|t| t.level).collect()
    }

    /// `Δ_0`, the admitted probability of leaving the world.
    pub fn workspace_level(&self) -> f64 {
        self.workspace_level
    }

    /// The variance each barrier is evaluated at, workspace first: the true
    /// `σ_r²`, `s_i²`, or the floor `w_i²` where the true STD is below
    /// `w_i = κ R_i` (module docs). The paper bound's gradient lemma uses
    /// these.
    pub fn barrier_variances(&self) -> Vec<f64> {
        let floored =
            |variance: f64, barrier: Option<Barrier>, covariance: &Option<FullCovariance<N>>| {
                match covariance {
                    Some(c) => c.barrier_variance(),
                    None => barrier.map_or(variance, |b| b.variance),
                }
            };
        std::iter::once(floored(
            self.robot_variance,
            self.workspace_barrier,
            &self.robot_covariance,
        ))
        .chain(
            self.terms
                .iter()
                .map(|t| floored(t.variance, t.barrier, &t.covariance)),
        )
        .collect()
    }

    /// `β_0, β_1, …, β_N` at `q` (workspace first), for diagnostics and the
    /// convergence check. Fails like [`NavigationField::sample`].
    pub fn betas(&self, q: &SVector<f64, N>) -> Result<Vec<f64>, FieldError> {
        (0..=self.terms.len())
            .map(|term| self.beta(term, q))
            .collect()
    }

    /// One term of [`PnfField::betas`]: `β_0` (workspace) for `term = 0`,
    /// obstacle `term − 1`'s `β` otherwise; the free set is where every `β`
    /// is positive. Fails like [`NavigationField::sample`], or if `term` is
    /// beyond the obstacles.
    pub fn beta(&self, term: usize, q: &SVector<f64, N>) -> Result<f64, FieldError> {
        check_query(q)?;
        let dimension = N as u32;
        if term == 0 {
            if let Some(covariance) = &self.robot_covariance {
                let (_, barrier) =
                    covariance.evaluate(q, self.world_inner_radius, self.workspace_level)?;
                return Ok(self.workspace_level - barrier.complement);
            }
            let inside = collision_probability(
                dimension,
                q.norm(),
                self.world_inner_radius,
                self.robot_variance,
            )?;
            let inside = match self.workspace_barrier {
                None => inside,
                barrier => barrier_probability(
                    dimension,
                    q.norm(),
                    self.world_inner_radius,
                    self.robot_variance,
                    barrier,
                )?,
            };
            return Ok(self.workspace_level - inside.complement);
        }
        let Some(term) = self.terms.get(term - 1) else {
            return Err(FieldError::NoSuchTerm {
                index: term,
                terms: self.terms.len() + 1,
            });
        };
        if let Some(covariance) = &term.covariance {
            let (_, barrier) = covariance.evaluate(&(q - term.center), term.radius, term.level)?;
            return Ok(term.level - barrier.probability);
        }
        let p = barrier_probability(
            dimension,
            (q - term.center).norm(),
            term.radius,
            term.variance,
            term.barrier,
        )?;
        Ok(term.level - p.probability)
    }
}

impl<const N: usize> NavigationField<N> for PnfField<N> {
    fn sample(&self, q: &SVector<f64, N>) -> Result<FieldSample<N>, FieldError> {
        check_query(q)?;
        let dimension = N as u32;
        let mut free = true;
        let mut log_beta = 0.0;
        let mut grad_log_beta = SVector::<f64, N>::zeros();

        // Workspace term β_0 = Δ_0 − Q_in.
        let distance = q.norm();
        let exit_probability = if let Some(covariance) = &self.robot_covariance {
            // ∇β_0 = ∇P_in = ∂p/∂g at g = q.
            let (inside, barrier) =
                covariance.evaluate(q, self.world_inner_radius, self.workspace_level)?;
            let beta0 = self.workspace_level - barrier.complement;
            if beta0 > 0.0 {
                log_beta += beta0.ln();
                grad_log_beta += barrier.gradient / beta0;
            } else {
                free = false;
            }
            inside.complement
        } else {
            let inside = collision_probability(
                dimension,
                distance,
                self.world_inner_radius,
                self.robot_variance,
            )?;
            let barrier0 = match self.workspace_barrier {
                None => inside,
                barrier => barrier_probability(
                    dimension,
                    distance,
                    self.world_inner_radius,
                    self.robot_variance,
                    barrier,
                )?,
            };
            let beta0 = self.workspace_level - barrier0.complement;
            if beta0 > 0.0 {
                log_beta += beta0.ln();
                if distance > 0.0 {
                    grad_log_beta += q * (barrier0.derivative / (distance * beta0));
                }
            } else {
                free = false;
            }
            inside.complement
        };

        let mut probabilities = Vec::with_capacity(self.terms.len());
        for term in &self.terms {
            let offset = q - term.center;
            if let Some(covariance) = &term.covariance {
                let (exact, barrier) = covariance.evaluate(&offset, term.radius, term.level)?;
                probabilities.push(exact.probability);
                let beta = term.level - barrier.probability;
                if beta > 0.0 {
                    log_beta += beta.ln();
                    // ∇β_i = −∂p/∂g (g = q − q_i).
                    grad_log_beta -= barrier.gradient / beta;
                } else {
                    free = false;
                }
                continue;
            }
            let d = offset.norm();
            let exact = collision_probability(dimension, d, term.radius, term.variance)?;
            probabilities.push(exact.probability);
            let p = match term.barrier {
                None => exact,
                barrier => barrier_probability(dimension, d, term.radius, term.variance, barrier)?,
            };
            let beta = term.level - p.probability;
            if beta > 0.0 {
                log_beta += beta.ln();
                if d > 0.0 {
                    // ∇β_i = −(∂F/∂d)(q − q_i)/d.
                    grad_log_beta -= offset * (p.derivative / (d * beta));
                }
            } else {
                free = false;
            }
        }
        Ok(finish_sample(
            self.scene.k,
            &(q - self.scene.target),
            free.then_some((log_beta, grad_log_beta)),
            probabilities,
            exit_probability,
        ))
    }

    fn target(&self) -> &SVector<f64, N> {
        &self.scene.target
    }

    fn k(&self) -> f64 {
        self.scene.k
    }

    fn scene(&self) -> &Scene<N> {
        &self.scene
    }
}
