//! What the controller knows: isotropic Gaussian beliefs about every body.
//!
//! A [`Belief`] holds only means and variances. It is the *only* input of
//! the navigation controller ([`crate::controller::Controller::command`]), so
//! no true position can reach the control law through the API.

use nalgebra::SVector;
use serde::Serialize;

/// `N(mean, variance · I_N)` for one body's centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyBelief<const N: usize> {
    /// The mean position.
    pub mean: SVector<f64, N>,
    /// The per-axis variance (`std²`), `>= 0`.
    pub variance: f64,
}

impl<const N: usize> BodyBelief<N> {
    /// A belief with standard deviation `std`.
    pub fn new(mean: SVector<f64, N>, std: f64) -> Self {
        BodyBelief {
            mean,
            variance: std * std,
        }
    }

    /// The per-axis standard deviation.
    pub fn std(&self) -> f64 {
        self.variance.sqrt()
    }
}

impl<const N: usize> Serialize for BodyBelief<N> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let mut state = serializer.serialize_struct("BodyBelief", 2)?;
        state.serialize_field("mean", self.mean.as_slice())?;
        state.serialize_field("variance", &self.variance)?;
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
