//! Part 2 of the convergence check, **the paper's sufficient bound**
//! `k ≥ N(ε)` (paper Eq. N epsilon and its appendix lemmas; docs/math.md
//! §6.2).
//!
//! The rule: `N(ε) = (1/(2ε)) · max√γ_d · Σ_{i=0..N} max‖∇β_i‖` with
//! `max√γ_d = ρ_0 + |q_d|` (the paper's "R_0 + ‖q_d‖") and the appendix
//! lemma `max‖∇β_i‖ ≤ e^{−1/2}/(√(2π) s_i²)` (`s_0² = σ_r²`), reported as
//! the paper states it although it is dimensionally inconsistent (a
//! gradient of a probability scales as `1/s`, not `1/s²`). It is evaluated
//! at `ε = min(ε_target, ε_sep)`: `ε_target = min_i β_i(q_d)` (this includes
//! the paper's `ε_1 = β_0(q_d)`), and `ε_sep` the largest `ε` for which the
//! shells `{0 < β_i < ε}` are pairwise disjoint and disjoint from the
//! workspace shell, computed exactly on the segments between centres (and
//! the outward rays), where the `β`'s are monotone. The paper's `ε_0`, `ε'`,
//! `ε''` (Props. d and f, extremal Hessian terms) are not evaluated; they
//! can only lower `ε` and raise `N(ε)`. The bound is sufficient and usually
//! astronomically large.

use super::radius_and_variance;
use crate::field::{FieldError, NavigationField, PnfField};
use crate::threshold::brent;
use nalgebra::SVector;

/// The paper's sufficient bound `N(ε)` (part 2 of the check, see
/// [`paper_bound`]).
#[derive(Debug, Clone, PartialEq)]
pub struct PaperBound {
    /// The `ε` used.
    pub epsilon: f64,
    /// `max√γ_d = ρ_0 + |q_d|`.
    pub max_target_distance: f64,
    /// The lemma bounds `e^{−1/2}/(√(2π) s_i²)`, workspace first, at the
    /// barriers' variances ([`PnfField::barrier_variances`]: `s_i²`, or the
    /// floor `w_i²` of a thin belief, so never `∞`).
    pub gradient_bounds: Vec<f64>,
    /// `N(ε)`.
    pub n_epsilon: f64,
    /// Which barriers (workspace first) are thin beliefs whose lemma bound
    /// is taken at the floored width `w_i` instead of `s_i`.
    pub floored: Vec<bool>,
}

/// `N(ε)` of Eq. N epsilon at a given `ε > 0` (the formula in the
/// [module docs](crate::convergence)).
pub fn paper_bound<const N: usize>(field: &PnfField<N>, epsilon: f64) -> PaperBound {
    let scene = field.scene();
    let lemma = |variance: f64| {
        if variance > 0.0 {
            (-0.5f64).exp() / ((2.0 * std::f64::consts::PI).sqrt() * variance)
        } else {
            f64::INFINITY
        }
    };
    // The barriers' variances: `s_i²`, or the floor `w_i²` of a thin belief
    // (docs/math.md §4.1), whose barrier is the Gaussian profile of width
    // `w_i` (a `s_i = 0` barrier is not a step, so the lemma stays finite).
    let barrier = field.barrier_variances();
    let gradient_bounds: Vec<f64> = barrier.iter().copied().map(lemma).collect();
    let exact = std::iter::once(scene.robot.std * scene.robot.std)
        .chain((0..scene.obstacles.len()).map(|i| radius_and_variance(scene, i).1));
    let floored = barrier.iter().zip(exact).map(|(b, e)| *b != e).collect();
    let max_target_distance = scene.world_radius + scene.target.norm();
    let n_epsilon = max_target_distance * gradient_bounds.iter().sum::<f64>() / (2.0 * epsilon);
    PaperBound {
        epsilon,
        max_target_distance,
        gradient_bounds,
        n_epsilon,
        floored,
    }
}

/// The `ε = min(ε_target, ε_sep)` at which [`paper_bound`] is evaluated;
/// `≤ 0` when the scene is inadmissible. Fails if a root cannot be found
/// (not observed).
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
        let direction = super::outward_direction(&qi);
        let norm = qi.norm();
        let reach = scene.world_radius - scene.robot.radius + 10.0 * scene.robot.std + 1.0;
        epsilon = epsilon.min(crossing(qi, direction * reach.max(norm + 1.0), i + 1, 0)?);
    }
    Ok(epsilon)
}
