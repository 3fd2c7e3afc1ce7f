//! The deterministic Koditschek–Rimon navigation function used as the
//! baseline (paper Eq. NF with geometric `β_i`, docs/math.md §5): obstacles and
//! world are inflated by `z` standard deviations,
//!
//! ```text
//! β_i = |q − q_i|² − (R_i + z s_i)²,        ∇β_i = 2 (q − q_i),
//! β_0 = (ρ_0 − r_r − z σ_r)² − |q|²,        ∇β_0 = −2 q,
//! z   = Φ^{−1}((1 + c)/2),
//! ```
//!
//! with `c` = [`Threshold::nf_confidence`](crate::threshold::Threshold::nf_confidence)
//! (`1 − Δ` in max-collision-probability mode, so `Δ = 0.1` inflates by
//! 1.645 STD). **STD choice:** `s_i = sqrt(σ_r² + σ_i²)`, the STD of the
//! robot–obstacle offset, i.e. the same combined spread the PNF's `p_i`
//! uses (docs/math.md §1: "the offset is Gaussian with per-axis variance
//! s_i²"); the
//! world is inflated by the robot's own `σ_r`, the spread of `|q|`. The
//! paper also first convolves the geometries ("prior to constructing the NF,
//! we performed a convolution of the robot's geometry with the geometry of
//! the obstacles"), which is `R_i = r_r + r_i`.
//!
//! [`NfInflation`] chooses other STDs for the baseline (obstacle STD only,
//! or one margin for all obstacles) so that the paper's claim can be tested
//! against more than one reading of its NF.
//!
//! With a risk allocation ([`Scene::obstacle_thresholds`]) obstacle `i` is
//! inflated by its own `z_i` from its own threshold; the world keeps the
//! `z` of [`Scene::threshold`].
//!
//! **Beliefs with covariance.** A body with a full covariance `Σ` is
//! inflated by its scene `std`, which [`Scene::validate`] requires to be at
//! least `√λ_max(Σ)` (the simulator passes exactly `√λ_max`): the disc
//! `R_i + z·√(λ_max(Σ_r) + λ_max(Σ_i))` contains the ellipse
//! `R_i ⊕ z·Σ^{1/2}` of the offset, so the inflation is conservative for
//! the NF (it blocks more than the anisotropic belief requires). The
//! reported `p_i` are the exact full-covariance probabilities, or where
//! a rigorous tail bound is below `1e-6·Δ` that bound (they enter no
//! `β_i`; this spares the NF the quadrature in the far tails).
//!
//! Each `β_i` is evaluated as `(d − ρ)(d + ρ)` to avoid cancellation at the
//! boundary. The samples also report the exact collision probabilities
//! `p_i(q)` under the beliefs, so NF and PNF paths can be compared.

use super::{
    FALLBACK, FieldError, FieldSample, NavigationField, Scene, check_query, finish_sample,
    term_probability_below,
};
use crate::probability::collision_probability;
use nalgebra::{SMatrix, SVector};

/// Which standard deviation the NF's inflation `z·s` is measured in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NfInflation {
    /// `s_i = sqrt(σ_r² + σ_i²)`, the combined robot–obstacle STD (the
    /// default); the world is inflated by `z σ_r`.
    #[default]
    Combined,
    /// `s_i = σ_i`, the obstacle's STD only, and no world inflation: an NF
    /// that ignores the robot's uncertainty (the reading of the paper under
    /// which its Table 1 ordering could hold).
    Obstacle,
    /// One margin for every obstacle, `s = sqrt(σ_r² + mean_i σ_i²)`;
    /// the world is inflated by `z σ_r`.
    Uniform,
}

impl NfInflation {
    /// The word used in scenario files.
    pub fn as_str(self) -> &'static str {
        match self {
            NfInflation::Combined => "combined",
            NfInflation::Obstacle => "obstacle",
            NfInflation::Uniform => "uniform",
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
struct Term<const N: usize> {
    center: SVector<f64, N>,
    radius: f64,
    variance: f64,
    inflated_radius: f64,
    covariance: Option<SMatrix<f64, N, N>>,
    /// The obstacle's PNF level (Δ), the scale of a negligible probability.
    level: f64,
}

/// The inflated deterministic NF of a [`Scene`].
#[derive(Debug, Clone, PartialEq)]
pub struct NfField<const N: usize> {
    scene: Scene<N>,
    terms: Vec<Term<N>>,
    z: f64,
    world_inner_radius: f64,
    robot_variance: f64,
    inflated_world_radius: f64,
}

impl<const N: usize> NfField<N> {
    /// Validates the scene and computes the inflation with the combined
    /// STD ([`NfInflation::Combined`]). Fails on an invalid scene, or with
    /// [`FieldError::EmptyNfWorld`] if `ρ_0 − r_r − z σ_r ≤ 0`.
    pub fn new(scene: &Scene<N>) -> Result<Self, FieldError> {
        Self::with_inflation(scene, NfInflation::Combined)
    }

    /// Like [`NfField::new`] with the STD the inflation is measured in
    /// chosen by `inflation` (see [`NfInflation`]).
    pub fn with_inflation(scene: &Scene<N>, inflation: NfInflation) -> Result<Self, FieldError> {
        scene.validate()?;
        let z = scene.threshold.nf_inflation()?;
        let robot_variance = scene.robot.std * scene.robot.std;
        let count = scene.obstacles.len().max(1) as f64;
        let mean_obstacle_variance =
            scene.obstacles.iter().map(|o| o.std * o.std).sum::<f64>() / count;
        let terms = scene
            .obstacles
            .iter()
            .enumerate()
            .map(|(index, o)| {
                let z = match &scene.obstacle_thresholds {
                    Some(_) => scene.obstacle_threshold(index).nf_inflation()?,
                    None => z,
                };
                let radius = scene.robot.radius + o.radius;
                let variance = robot_variance + o.std * o.std;
                let spread = match inflation {
                    NfInflation::Combined => variance.sqrt(),
                    NfInflation::Obstacle => o.std,
                    NfInflation::Uniform => (robot_variance + mean_obstacle_variance).sqrt(),
                };
                Ok(Term {
                    center: o.mean,
                    radius,
                    variance,
                    inflated_radius: radius + z * spread,
                    covariance: scene.offset_covariance(index),
                    level: scene.obstacle_threshold(index).workspace_level(),
                })
            })
            .collect::<Result<Vec<_>, FieldError>>()?;
        let world_spread = match inflation {
            NfInflation::Combined | NfInflation::Uniform => scene.robot.std,
            NfInflation::Obstacle => 0.0,
        };
        let world_inner_radius = scene.world_radius - scene.robot.radius;
        let inflated_world_radius = world_inner_radius - z * world_spread;
        if inflated_world_radius <= 0.0 {
            return Err(FieldError::EmptyNfWorld(inflated_world_radius));
        }
        Ok(NfField {
            scene: scene.clone(),
            terms,
            z,
            world_inner_radius,
            robot_variance,
            inflated_world_radius,
        })
    }

    /// The same field with exponent `k`. Fails if `k` is not finite or below 1.
    pub fn with_k(&self, k: f64) -> Result<Self, FieldError> {
        let scene = self.scene.with_k(k);
        scene.validate()?;
        Ok(NfField {
            scene,
            ..self.clone()
        })
    }

    /// `z`, the inflation in standard deviations of the world boundary (and
    /// of every obstacle without a threshold of its own).
    pub fn inflation(&self) -> f64 {
        self.z
    }

    /// The inflated radii `R_i + z s_i`, in obstacle order.
    pub fn inflated_radii(&self) -> Vec<f64> {
        self.terms.iter().map(|t| t.inflated_radius).collect()
    }

    /// The inflated world radius `ρ_0 − r_r − z σ_r`.
    pub fn inflated_world_radius(&self) -> f64 {
        self.inflated_world_radius
    }
}

impl<const N: usize> NavigationField<N> for NfField<N> {
    fn sample(&self, q: &SVector<f64, N>) -> Result<FieldSample<N>, FieldError> {
        check_query(q)?;
        let dimension = N as u32;
        let mut free = true;
        let mut log_beta = 0.0;
        let mut grad_log_beta = SVector::<f64, N>::zeros();

        let distance = q.norm();
        let exit_probability = match self.scene.robot_full_covariance() {
            Some(covariance) => {
                let level = self.scene.threshold.workspace_level();
                term_probability_below(q, &covariance, self.world_inner_radius, level, FALLBACK)?
                    .complement
            }
            None => {
                collision_probability(
                    dimension,
                    distance,
                    self.world_inner_radius,
                    self.robot_variance,
                )?
                .complement
            }
        };
        let beta0 =
            (self.inflated_world_radius - distance) * (self.inflated_world_radius + distance);
        if beta0 > 0.0 {
            log_beta += beta0.ln();
            grad_log_beta -= q * (2.0 / beta0);
        } else {
            free = false;
        }

        let mut probabilities = Vec::with_capacity(self.terms.len());
        for term in &self.terms {
            let offset = q - term.center;
            let d = offset.norm();
            probabilities.push(match &term.covariance {
                Some(covariance) => {
                    term_probability_below(&offset, covariance, term.radius, term.level, FALLBACK)?
                        .probability
                }
                None => {
                    collision_probability(dimension, d, term.radius, term.variance)?.probability
                }
            });
            let beta = (d - term.inflated_radius) * (d + term.inflated_radius);
            if beta > 0.0 {
                log_beta += beta.ln();
                grad_log_beta += offset * (2.0 / beta);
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
