//! The Probability Navigation Function (paper Eq. NF and Eq. beta 1;
//! docs/math.md §4, with the thresholds of §3).
//!
//! Per obstacle `i ≥ 1`: `β_i(q) = ℓ_i − p_i(q)`, `p_i = F_n(|q − q_i|; R_i, s_i²)`,
//! `R_i = r_r + r_i`, `s_i² = σ_r² + σ_i²`, the level `ℓ_i` from the
//! [`Threshold`](crate::threshold::Threshold) (`Δ`, or `p_Δ` in confidence
//! mode) — the obstacle's own one under a risk allocation
//! ([`Scene::obstacle_threshold`]). `∇β_i = −∇p_i = −(∂F/∂d)·(q − q_i)/|q − q_i|` (zero when
//! `q = q_i`), with `∂F/∂d` = [`CollisionProbability::derivative`](crate::probability::CollisionProbability).
//!
//! Workspace: `β_0(q) = Δ_0 − Q_in(q)`, `Q_in` the directly computed
//! complement of `P_in = F_n(|q|; ρ_0 − r_r, σ_r²)`, and
//! `∇β_0 = ∇P_in = (∂P_in/∂d)·q/|q|`. `Δ_0` is
//! [`Threshold::workspace_level`](crate::threshold::Threshold::workspace_level).
//!
//! The value and gradient are assembled in the stable log form of the
//! [module docs](crate::field). Levels are computed once in
//! [`PnfField::new`] (in confidence mode that is one quadrature-based root
//! per obstacle); [`PnfField::with_k`] reuses them.

use super::{FieldError, FieldSample, NavigationField, Scene, check_query, finish_sample};
use crate::probability::collision_probability;
use nalgebra::SVector;

/// Precomputed data of one obstacle term.
#[derive(Debug, Clone, PartialEq)]
struct Term<const N: usize> {
    center: SVector<f64, N>,
    radius: f64,
    variance: f64,
    level: f64,
}

/// The PNF of a [`Scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct PnfField<const N: usize> {
    scene: Scene<N>,
    terms: Vec<Term<N>>,
    world_inner_radius: f64,
    robot_variance: f64,
    workspace_level: f64,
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
            let level = scene
                .obstacle_threshold(index)
                .obstacle_level(dimension, radius, variance)?;
            terms.push(Term {
                center: obstacle.mean,
                radius,
                variance,
                level,
            });
        }
        Ok(PnfField {
            scene: scene.clone(),
            terms,
            world_inner_radius: scene.world_radius - scene.robot.radius,
            robot_variance,
            workspace_level: scene.threshold.workspace_level(),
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

    /// `β_0, β_1, …, β_N` at `q` (workspace first), for diagnostics and the
    /// convergence check. Fails like [`NavigationField::sample`].
    pub fn betas(&self, q: &SVector<f64, N>) -> Result<Vec<f64>, FieldError> {
        check_query(q)?;
        let dimension = N as u32;
        let mut out = Vec::with_capacity(self.terms.len() + 1);
        let inside = collision_probability(
            dimension,
            q.norm(),
            self.world_inner_radius,
            self.robot_variance,
        )?;
        out.push(self.workspace_level - inside.complement);
        for term in &self.terms {
            let p = collision_probability(
                dimension,
                (q - term.center).norm(),
                term.radius,
                term.variance,
            )?;
            out.push(term.level - p.probability);
        }
        Ok(out)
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
        let inside = collision_probability(
            dimension,
            distance,
            self.world_inner_radius,
            self.robot_variance,
        )?;
        let beta0 = self.workspace_level - inside.complement;
        if beta0 > 0.0 {
            log_beta += beta0.ln();
            if distance > 0.0 {
                grad_log_beta += q * (inside.derivative / (distance * beta0));
            }
        } else {
            free = false;
        }

        let mut probabilities = Vec::with_capacity(self.terms.len());
        for term in &self.terms {
            let offset = q - term.center;
            let d = offset.norm();
            let p = collision_probability(dimension, d, term.radius, term.variance)?;
            probabilities.push(p.probability);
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
            inside.complement,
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
