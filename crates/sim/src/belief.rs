//! What the controller knows: Gaussian beliefs about every body.
//!
//! A [`Belief`] holds only means and (co)variances. It is the *only* input
//! of the navigation controller ([`crate::controller::Controller::command`]),
//! so no true position can reach the control law through the API.

use nalgebra::{SMatrix, SVector};
use serde::Serialize;

/// `N(mean, variance · I_N)` for one body's centre, or `N(mean, Σ)` when
/// `covariance` is given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyBelief<const N: usize> {
    /// The mean position.
    pub mean: SVector<f64, N>,
    /// The per-axis variance (`std²`), `>= 0`; with a `covariance` its
    /// largest eigenvalue (the isotropic envelope `λ_max(Σ)`).
    pub variance: f64,
    /// The full covariance `Σ` of an anisotropic belief; `None`: the
    /// isotropic `variance · I` (the paper's beliefs, whose code paths
    /// never look at covariances).
    pub covariance: Option<SMatrix<f64, N, N>>,
}

impl<const N: usize> BodyBelief<N> {
    /// A belief with standard deviation `std`.
    pub fn new(mean: SVector<f64, N>, std: f64) -> Self {
        BodyBelief {
            mean,
            variance: std * std,
            covariance: None,
        }
    }

    /// A belief with the full covariance `covariance` (symmetric positive
    /// semi-definite; `variance` becomes its largest eigenvalue).
    pub fn with_covariance(mean: SVector<f64, N>, covariance: SMatrix<f64, N, N>) -> Self {
        let envelope = pnf_core::field::envelope_std(&covariance);
        BodyBelief {
            mean,
            variance: envelope * envelope,
            covariance: Some(covariance),
        }
    }

    /// The per-axis standard deviation (the envelope `√λ_max` for a full
    /// covariance).
    pub fn std(&self) -> f64 {
        self.variance.sqrt()
    }

    /// `Σ`: the full covariance, or `variance · I`.
    pub fn covariance_matrix(&self) -> SMatrix<f64, N, N> {
        self.covariance
            .unwrap_or_else(|| SMatrix::<f64, N, N>::identity() * self.variance)
    }
}

impl<const N: usize> Serialize for BodyBelief<N> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let fields = if self.covariance.is_some() { 3 } else { 2 };
        let mut state = serializer.serialize_struct("BodyBelief", fields)?;
        state.serialize_field("mean", self.mean.as_slice())?;
        state.serialize_field("variance", &self.variance)?;
        if let Some(covariance) = &self.covariance {
            // Row-major (symmetric, so the same as column-major).
            let rows: Vec<Vec<f64>> = (0..N)
                .map(|i| (0..N).map(|j| covariance[(i, j)]).collect())
                .collect();
            state.serialize_field("covariance", &rows)?;
        }
        state.end()
    }
}

/// The beliefs about the robot and every obstacle (scenario order).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Belief<const N: usize> {
    /// The robot's position belief.
    pub robot: BodyBelief<N>,
    /// Each obstacle's position belief.
    pub obstacles: Vec<BodyBelief<N>>,
}

impl<const N: usize> Belief<N> {
    /// Whether any body has a full covariance.
    pub fn is_anisotropic(&self) -> bool {
        self.robot.covariance.is_some() || self.obstacles.iter().any(|o| o.covariance.is_some())
    }
}
