//! Estimators: how the belief evolves from the commanded motion and the
//! observations.
//!
//! * [`EstimatorKind::Static`]: the paper's fixed beliefs. Observations are
//!   ignored; the robot mean is dead-reckoned from the commanded velocity
//!   (`q ← q + v·dt`) and every variance stays at its scenario value.
//! * [`EstimatorKind::Kalman`]: one isotropic Kalman filter per body. The
//!   robot mean is predicted every step, `q ← q + v·dt`; its variance grows
//!   by `w²·Δt` (`w` = process noise per √s) in discrete time, at the
//!   covariance clock [`COVARIANCE_PERIOD`] and just before every robot
//!   observation (this keeps field rebuilds to a few per second; the
//!   posterior at each observation is exactly that of a continuous
//!   prediction). Obstacles are static (no prediction). An observation `z`
//!   with noise variance `R` updates `K = P/(P + R)`, `q ← q + K(z − q)`,
//!   `P ← (1 − K)·P`, so the variance shrinks as evidence accumulates.

use nalgebra::SVector;

use crate::belief::{Belief, BodyBelief};
use crate::scenario::EstimatorKind;
use crate::sensor::{Body, Observation};

/// Seconds between two time updates of the robot variance (Kalman).
pub const COVARIANCE_PERIOD: f64 = 0.1;

/// The belief and the rule that updates it.
#[derive(Debug, Clone)]
pub(crate) struct Estimator<const N: usize> {
    kind: EstimatorKind,
    process_variance_rate: f64,
    /// Time since the robot variance was last propagated.
    pending: f64,
    belief: Belief<N>,
}

impl<const N: usize> Estimator<N> {
    /// Start from the prior `belief`.
    pub(crate) fn new(kind: EstimatorKind, process_noise: f64, belief: Belief<N>) -> Self {
        Estimator {
            kind,
            process_variance_rate: process_noise * process_noise,
            pending: 0.0,
            belief,
        }
    }

    /// The current belief.
    pub(crate) fn belief(&self) -> &Belief<N> {
        &self.belief
    }

    /// Fuse one observation (ignored by the static estimator).
    pub(crate) fn observe(&mut self, observation: &Observation<N>) {
        if self.kind == EstimatorKind::Static {
            return;
        }
        let target = match observation.body {
            Body::Robot => {
                self.propagate_variance();
                &mut self.belief.robot
            }
            Body::Obstacle(index) => match self.belief.obstacles.get_mut(index) {
                Some(belief) => belief,
                None => return,
            },
        };
        kalman_update(target, &observation.position, observation.variance);
    }

    /// Propagate the robot belief by the commanded velocity over `dt`.
    pub(crate) fn predict(&mut self, velocity: &SVector<f64, N>, dt: f64) {
        self.belief.robot.mean += velocity * dt;
        if self.kind == EstimatorKind::Kalman {
            self.pending += dt;
            // Tolerance for the accumulated step times.
            if self.pending >= COVARIANCE_PERIOD * (1.0 - 1e-9) {
                self.propagate_variance();
            }
        }
    }

    /// Apply the pending variance growth `w²·Δt`.
    fn propagate_variance(&mut self) {
        self.belief.robot.variance += self.process_variance_rate * self.pending;
        self.pending = 0.0;
    }
}

/// Isotropic Kalman update of `belief` with measurement `z` of variance `r`.
fn kalman_update<const N: usize>(belief: &mut BodyBelief<N>, z: &SVector<f64, N>, r: f64) {
    let p = belief.variance;
    let total = p + r;
    if total <= 0.0 {
        // Both exact: the measurement equals the truth.
        belief.mean = *z;
        belief.variance = 0.0;
        return;
    }
    let gain = p / total;
    belief.mean += (z - belief.mean) * gain;
    belief.variance = p * r / total;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn prior() -> Belief<2> {
        Belief {
            robot: BodyBelief::new(SVector::<f64, 2>::new(0.0, 0.0), 2.0),
            obstacles: vec![BodyBelief::new(SVector::<f64, 2>::new(10.0, 0.0), 3.0)],
        }
    }

    // Guards the static estimator: observations change nothing, the robot
    // mean follows the command, variances stay fixed (exact values).
    #[test]
    fn static_ignores_observations() {
        let mut estimator = Estimator::new(EstimatorKind::Static, 1.0, prior());
        estimator.observe(&Observation {
            body: Body::Robot,
            position: SVector::<f64, 2>::new(5.0, 5.0),
            variance: 0.1,
        });
        estimator.observe(&Observation {
            body: Body::Obstacle(0),
            position: SVector::<f64, 2>::new(0.0, 0.0),
            variance: 0.1,
        });
        estimator.predict(&SVector::<f64, 2>::new(1.0, -2.0), 0.5);
        let belief = estimator.belief();
        assert_eq!(belief.robot.mean, SVector::<f64, 2>::new(0.5, -1.0));
        assert_eq!(belief.robot.variance, 4.0);
        assert_eq!(belief.obstacles[0], prior().obstacles[0]);
    }

    // Guards the Kalman arithmetic: prior variance 9, measurement variance 9
    // → gain 1/2, variance 4.5; after n equal measurements P = 9/(n+1)
    // (to 1e-12); process noise 0.5/√s over 2 s adds 0.5 to the robot
    // variance, applied on the covariance clock (none after 0.05 s).
    #[test]
    fn kalman_shrinks_variance() {
        let mut estimator = Estimator::new(EstimatorKind::Kalman, 0.5, prior());
        let z = SVector::<f64, 2>::new(12.0, 0.0);
        estimator.observe(&Observation {
            body: Body::Obstacle(0),
            position: z,
            variance: 9.0,
        });
        let obstacle = estimator.belief().obstacles[0];
        assert!((obstacle.variance - 4.5).abs() < 1e-12);
        assert!((obstacle.mean.x - 11.0).abs() < 1e-12);
        for _ in 1..9 {
            estimator.observe(&Observation {
                body: Body::Obstacle(0),
                position: z,
                variance: 9.0,
            });
        }
        assert!((estimator.belief().obstacles[0].variance - 0.9).abs() < 1e-12);

        estimator.predict(&SVector::<f64, 2>::zeros(), 0.05);
        assert_eq!(estimator.belief().robot.variance, 4.0);
        estimator.predict(&SVector::<f64, 2>::zeros(), 1.95);
        assert!((estimator.belief().robot.variance - 4.5).abs() < 1e-12);
        // An exact robot measurement pins the mean.
        estimator.observe(&Observation {
            body: Body::Robot,
            position: z,
            variance: 0.0,
        });
        assert_eq!(estimator.belief().robot.mean, z);
        assert_eq!(estimator.belief().robot.variance, 0.0);
    }
}
