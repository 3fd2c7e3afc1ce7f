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
//!
//!   **Full covariance.** When the body's belief has a full covariance
//!   (`cov`, or `std` per axis) or the observation does (a per-axis
//!   sensor), the same filter runs on matrices: `K = P (P + R)⁻¹`,
//!   `q ← q + K(z − q)`, `P ← (I − K) P (I − K)ᵀ + K R Kᵀ` (Joseph form,
//!   symmetrised), and the robot's time update adds `w²·Δt·I`. The
//!   isotropic filter above is its special case and keeps its own scalar
//!   code path (bit-for-bit as before): a scalar belief with a scalar
//!   measurement never becomes a matrix.
//!
//!   **Range–bearing (2-D obstacles).** A measurement `(r, θ)` of an
//!   obstacle from the robot is fused by an EKF linearised at the
//!   obstacle's mean about the robot's believed position, with the robot's
//!   covariance added to the measurement noise (per-body filters, no cross
//!   covariance); the belief becomes anisotropic — tight across the line
//!   of sight when the bearing is precise, along it when the range is.

use nalgebra::{SMatrix, SVector};

use crate::belief::{Belief, BodyBelief};
use crate::scenario::EstimatorKind;
use crate::sensor::{Body, Observation, RangeBearing, wrap_angle};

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
        if let (Some(measured), Body::Obstacle(index)) =
            (&observation.range_bearing, observation.body)
        {
            let robot = self.belief.robot;
            if let Some(belief) = self.belief.obstacles.get_mut(index) {
                ekf_range_bearing(belief, &robot, measured);
            }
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

        if target.covariance.is_some() || observation.covariance.is_some() {
            let r = observation
                .covariance
                .unwrap_or_else(|| SMatrix::<f64, N, N>::identity() * observation.variance);
            kalman_update_full(target, &observation.position, &r);
        } else {
            kalman_update(target, &observation.position, observation.variance);
        }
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
        let growth = self.process_variance_rate * self.pending;
        match self.belief.robot.covariance {
            Some(covariance) => {
                let grown = covariance + SMatrix::<f64, N, N>::identity() * growth;
                self.belief.robot = BodyBelief::with_covariance(self.belief.robot.mean, grown);
            }
            None => self.belief.robot.variance += growth,
        }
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

/// Full-covariance Kalman update of `belief` with measurement `z` of noise
/// covariance `r` (module docs). The belief keeps its full covariance.
fn kalman_update_full<const N: usize>(
    belief: &mut BodyBelief<N>,
    z: &SVector<f64, N>,
    r: &SMatrix<f64, N, N>,
) {
    let p = belief.covariance_matrix();
    let total = p + r;
    let Some(inverse) = total.try_inverse() else {
        // Singular P + R: exact along some axis. Fall back to the
        // pseudo-inverse (exact components pinned, others fused).
        let dynamic = nalgebra::DMatrix::from_column_slice(N, N, total.as_slice());
        let pseudo = dynamic
            .pseudo_inverse(1e-300)
            .map(|m| SMatrix::<f64, N, N>::from_column_slice(m.as_slice()))
            .unwrap_or_else(|_| SMatrix::zeros());
        apply_gain(belief, z, &p, r, &(p * pseudo));
        return;
    };
    apply_gain(belief, z, &p, r, &(p * inverse));
}

/// EKF update of an obstacle `belief` with a range–bearing measurement
/// taken from the robot, whose belief is `robot` (module docs): `h(x) =
/// (|x − q̂|, atan2(x − q̂))` (3-D: range, azimuth, elevation,
/// [`range_bearing_3d`]) linearised at the obstacle mean,
/// `S = H (P + P_r) Hᵀ + R` (the robot's uncertainty enters as extra
/// measurement noise; the filters are per body, without cross
/// covariance), `K = P Hᵀ S⁻¹`, Joseph-form update with `R + H P_r Hᵀ`;
/// the angles share the bearing variance. Where the measurement model is
/// undefined (within 1e-9 of the robot mean; in 3-D of the vertical axis
/// through it) the measurement is skipped.
fn ekf_range_bearing<const N: usize>(
    belief: &mut BodyBelief<N>,
    robot: &BodyBelief<N>,
    measured: &RangeBearing,
) {
    let p = belief.covariance_matrix();
    let p_robot = robot.covariance_matrix();
    let Some((predicted, h)) = range_bearing_model(&(belief.mean - robot.mean)) else {
        return;
    };
    let noise = SMatrix::<f64, N, N>::from_diagonal(&SVector::<f64, N>::from_fn(|j, _| {
        if j == 0 {
            measured.range_variance
        } else {
            measured.bearing_variance
        }
    })) + h * p_robot * h.transpose();
    let s = h * p * h.transpose() + noise;
    let Some(inverse) = s.try_inverse() else {
        return;
    };
    let gain = p * h.transpose() * inverse;
    let innovation = SVector::<f64, N>::from_fn(|j, _| match j {
        0 => measured.range - predicted[0],
        1 => wrap_angle(measured.bearing - predicted[1]),
        _ => measured.elevation - predicted[2],
    });
    let step = gain * innovation;
    let keep = SMatrix::<f64, N, N>::identity() - gain * h;
    let posterior = keep * p * keep.transpose() + gain * noise * gain.transpose();
    let posterior = (posterior + posterior.transpose()) * 0.5;
    *belief = BodyBelief::with_covariance(belief.mean + step, posterior);
}

/// The measurement `h(d)` of the offset `d` and its Jacobian in `N`
/// dimensions: 2-D `(|d|, atan2(d_y, d_x))`, 3-D [`range_bearing_3d`];
/// `None` where it is undefined (and for other dimensions).
fn range_bearing_model<const N: usize>(
    d: &SVector<f64, N>,
) -> Option<(SVector<f64, N>, SMatrix<f64, N, N>)> {
    match N {
        2 => {
            let (dx, dy) = (d[0], d[1]);
            let rho2 = dx * dx + dy * dy;
            let rho = rho2.sqrt();
            if rho < 1e-9 {
                return None;
            }
            let h = [rho, dy.atan2(dx)];
            // Row-major rows (∂ρ/∂d, ∂θ/∂d).
            let jacobian = [dx / rho, dy / rho, -dy / rho2, dx / rho2];
            Some((
                SVector::<f64, N>::from_fn(|i, _| h[i]),
                SMatrix::<f64, N, N>::from_fn(|i, j| jacobian[2 * i + j]),
            ))
        }
        3 => {
            let (h, jacobian) = range_bearing_3d(&nalgebra::Vector3::new(d[0], d[1], d[2]))?;
            Some((
                SVector::<f64, N>::from_fn(|i, _| h[i]),
                SMatrix::<f64, N, N>::from_fn(|i, j| jacobian[(i, j)]),
            ))
        }
        _ => None,
    }
}

/// `h(d) = (|d|, atan2(d_y, d_x), atan2(d_z, |d_xy|))` and its Jacobian
/// `∂h/∂d` for the 3-D range–azimuth–elevation sensor; `None` within
/// 1e-9 of the vertical axis through the robot, where the azimuth is
/// undefined.
pub(crate) fn range_bearing_3d(
    d: &nalgebra::Vector3<f64>,
) -> Option<(nalgebra::Vector3<f64>, nalgebra::Matrix3<f64>)> {
    let planar2 = d.x * d.x + d.y * d.y;
    let planar = planar2.sqrt();
    if planar < 1e-9 {
        return None;
    }
    let rho2 = planar2 + d.z * d.z;
    let rho = rho2.sqrt();
    let h = nalgebra::Vector3::new(rho, d.y.atan2(d.x), d.z.atan2(planar));
    let jacobian = nalgebra::Matrix3::new(
        d.x / rho,
        d.y / rho,
        d.z / rho,
        -d.y / planar2,
        d.x / planar2,
        0.0,
        -d.x * d.z / (rho2 * planar),
        -d.y * d.z / (rho2 * planar),
        planar / rho2,
    );
    Some((h, jacobian))
}

fn apply_gain<const N: usize>(
    belief: &mut BodyBelief<N>,
    z: &SVector<f64, N>,
    p: &SMatrix<f64, N, N>,
    r: &SMatrix<f64, N, N>,
    gain: &SMatrix<f64, N, N>,
) {
    let mean = belief.mean + gain * (z - belief.mean);
    let keep = SMatrix::<f64, N, N>::identity() - gain;
    let posterior = keep * p * keep.transpose() + gain * r * gain.transpose();
    let symmetric = (posterior + posterior.transpose()) * 0.5;
    *belief = BodyBelief::with_covariance(mean, symmetric);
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
            covariance: None,
            range_bearing: None,
        });
        estimator.observe(&Observation {
            body: Body::Obstacle(0),
            position: SVector::<f64, 2>::new(0.0, 0.0),
            variance: 0.1,
            covariance: None,
            range_bearing: None,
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
            covariance: None,
            range_bearing: None,
        });
        let obstacle = estimator.belief().obstacles[0];
        assert!((obstacle.variance - 4.5).abs() < 1e-12);
        assert!((obstacle.mean.x - 11.0).abs() < 1e-12);
        for _ in 1..9 {
            estimator.observe(&Observation {
                body: Body::Obstacle(0),
                position: z,
                variance: 9.0,
                covariance: None,
                range_bearing: None,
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
            covariance: None,
            range_bearing: None,
        });
        assert_eq!(estimator.belief().robot.mean, z);
        assert_eq!(estimator.belief().robot.variance, 0.0);
    }

    // Guards the full-covariance filter: a per-axis measurement R =
    // diag(1, 100) of an isotropic prior 4·I gives P = diag(4/5, 400/104)
    // and gains 4/5, 4/104 (to 1e-12); a tilted prior stays symmetric and
    // shrinks in every direction; process noise adds w²Δt·I.
    #[test]
    fn full_covariance_kalman() {
        let mut estimator = Estimator::new(EstimatorKind::Kalman, 0.5, prior());
        let r = SMatrix::<f64, 2, 2>::from_diagonal(&SVector::<f64, 2>::new(1.0, 100.0));
        estimator.observe(&Observation {
            body: Body::Robot,
            position: SVector::<f64, 2>::new(1.0, 1.0),
            variance: 100.0,
            covariance: Some(r),
            range_bearing: None,
        });
        let robot = estimator.belief().robot;
        let p = robot.covariance.expect("now anisotropic");
        assert!((p[(0, 0)] - 0.8).abs() < 1e-12);
        assert!((p[(1, 1)] - 400.0 / 104.0).abs() < 1e-12);
        assert!(p[(0, 1)].abs() < 1e-15 && p[(1, 0)].abs() < 1e-15);
        assert!((robot.mean.x - 0.8).abs() < 1e-12);
        assert!((robot.mean.y - 4.0 / 104.0).abs() < 1e-12);
        assert!((robot.variance - 400.0 / 104.0).abs() < 1e-12);

        let tilted = SMatrix::<f64, 2, 2>::new(4.0, 1.5, 1.5, 1.0);
        let mut belief = prior();
        belief.obstacles[0] = BodyBelief::with_covariance(belief.obstacles[0].mean, tilted);
        let mut estimator = Estimator::new(EstimatorKind::Kalman, 0.5, belief);
        estimator.observe(&Observation {
            body: Body::Obstacle(0),
            position: SVector::<f64, 2>::new(10.0, 0.0),
            variance: 1.0,
            covariance: None,
            range_bearing: None,
        });
        let posterior = estimator.belief().obstacles[0]
            .covariance
            .expect("stays full");
        assert_eq!(posterior[(0, 1)], posterior[(1, 0)]);
        // P⁻¹ grows by R⁻¹ = I: P_post = (P⁻¹ + I)⁻¹.
        let expected = (tilted.try_inverse().expect("regular") + SMatrix::<f64, 2, 2>::identity())
            .try_inverse()
            .expect("regular");
        assert!(
            (posterior - expected).norm() < 1e-12,
            "{posterior} vs {expected}"
        );

        // Process noise on a full robot covariance: + 0.25 · 2 s on the diagonal.
        let mut estimator = Estimator::new(EstimatorKind::Kalman, 0.5, prior());
        estimator.belief.robot = BodyBelief::with_covariance(SVector::zeros(), tilted);
        estimator.predict(&SVector::<f64, 2>::zeros(), 2.0);
        let grown = estimator.belief().robot.covariance.expect("full");
        assert!((grown - (tilted + SMatrix::<f64, 2, 2>::identity() * 0.5)).norm() < 1e-12);
    }

    // Guards the 3-D range–azimuth–elevation Jacobian against central
    // differences (step 1e-6 at distances ~5: truncation ~1e-12, rounding
    // ~1e-10; asserted to 1e-7), and the singular vertical axis.
    #[test]
    fn range_bearing_3d_jacobian() {
        use nalgebra::Vector3;
        for d in [
            Vector3::new(3.0, 4.0, 1.0),
            Vector3::new(-2.0, 0.5, -3.0),
            Vector3::new(0.3, -4.0, 2.5),
        ] {
            let (_, jacobian) = range_bearing_3d(&d).expect("defined");
            for axis in 0..3 {
                let mut step = Vector3::zeros();
                step[axis] = 1e-6;
                let (plus, _) = range_bearing_3d(&(d + step)).expect("defined");
                let (minus, _) = range_bearing_3d(&(d - step)).expect("defined");
                let numeric = (plus - minus) / 2e-6;
                for row in 0..3 {
                    assert!(
                        (numeric[row] - jacobian[(row, axis)]).abs() < 1e-7,
                        "d = {d:?}, ∂h{row}/∂d{axis}: {} vs {}",
                        numeric[row],
                        jacobian[(row, axis)]
                    );
                }
            }
        }
        assert!(range_bearing_3d(&Vector3::new(0.0, 0.0, 4.0)).is_none());
    }

    // Guards the 3-D EKF: noiseless measurements of a static obstacle from
    // a robot that moves (so the line of sight turns) pull a wrong prior
    // mean (off by 1.73) to the truth (within 5e-3 after 200 fixes: the
    // linearisation at the early, wrong means leaves a bias that the later
    // fixes, weighted by the shrunken covariance, remove slowly; measured
    // 1.6e-3) and the posterior
    // covariance is tight along the first line of sight (range noise 0.05)
    // and wider across it (bearing noise 0.02 rad at range ~10: 0.2).
    #[test]
    fn range_bearing_3d_ekf() {
        use nalgebra::{Matrix3, Vector3};
        let truth = Vector3::new(6.0, 7.0, 3.0);
        let mut obstacle = BodyBelief::<3>::new(Vector3::new(5.0, 8.0, 2.0), 2.0);
        let robot_at = |t: f64| BodyBelief::<3>::new(Vector3::new(-2.0 + 0.02 * t, 0.0, 0.0), 0.0);
        // One fix first: the covariance along and across the line of sight.
        let robot = robot_at(0.0);
        let measure = |robot: &BodyBelief<3>| {
            let (h, _) = range_bearing_3d(&(truth - robot.mean)).expect("defined");
            RangeBearing {
                range: h[0],
                bearing: h[1],
                elevation: h[2],
                range_variance: 0.05 * 0.05,
                bearing_variance: 0.02 * 0.02,
            }
        };
        ekf_range_bearing(&mut obstacle, &robot, &measure(&robot));
        let p = Matrix3::from_column_slice(obstacle.covariance.expect("full").as_slice());
        let sight = (truth - robot.mean).normalize();
        let along = (sight.transpose() * p * sight)[0].sqrt();
        let across_direction = sight.cross(&Vector3::z()).normalize();
        let across = (across_direction.transpose() * p * across_direction)[0].sqrt();
        assert!(
            along < 0.06 && across > 0.1 && across < 0.3,
            "along {along}, across {across}"
        );
        for step in 1..200 {
            let robot = robot_at(step as f64);
            ekf_range_bearing(&mut obstacle, &robot, &measure(&robot));
        }
        assert!((obstacle.mean - truth).norm() < 5e-3, "{:?}", obstacle.mean);
    }
}
