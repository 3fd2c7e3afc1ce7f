//! Gaussian position sensors: each observation is the true position plus
//! `N(0, std² I_N)` noise (a per-axis sensor: `N(0, diag(σ_j²))`), taken
//! at a fixed rate.
//!
//! Observation `j` of a sensor with rate `f` is due at time `j / f`; the
//! first is at `t = 0`. A step takes at most one observation per sensor, so
//! rates above `1 / time_step` are effectively capped at the step rate. A
//! rate of 0 switches the sensor off.

use crate::rng::StreamRng;
use nalgebra::{SMatrix, SVector};
use rand_distr::{Distribution, Normal};
use serde::Serialize;

use crate::scenario::SensorSpec;

/// Which body an observation is of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Body {
    /// The robot.
    Robot,
    /// Obstacle `i` (scenario order).
    Obstacle(usize),
}

/// One noisy position measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation<const N: usize> {
    /// The observed body.
    pub body: Body,
    /// Measured position (truth + noise).
    pub position: SVector<f64, N>,
    /// Per-axis noise variance of the measurement (for a per-axis sensor
    /// the largest).
    pub variance: f64,
    /// The noise covariance of a per-axis sensor, `diag(σ_j²)`; `None`:
    /// isotropic `variance · I`.
    pub covariance: Option<SMatrix<f64, N, N>>,
    /// A range–bearing measurement of an obstacle from the robot (2-D:
    /// range and bearing; 3-D: range, azimuth and elevation): the
    /// estimator fuses it by an EKF instead of `position` (which is then
    /// the implied centre at the believed robot position, for logs).
    pub range_bearing: Option<RangeBearing>,
}

/// One range–bearing measurement `z = (|d|, atan2(d_y, d_x)) + noise` of
/// the offset `d` from the robot's true centre to an obstacle's; in 3-D
/// also the elevation `atan2(d_z, |d_xy|) + noise` (the bearing is then the
/// azimuth).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeBearing {
    /// Measured range, metres.
    pub range: f64,
    /// Measured bearing (3-D: azimuth), radians in (−π, π].
    pub bearing: f64,
    /// Measured elevation above the x–y plane, radians in [−π/2, π/2]
    /// (3-D; 0 in 2-D). Its noise variance is `bearing_variance`.
    pub elevation: f64,
    /// Range noise variance.
    pub range_variance: f64,
    /// Bearing noise variance (rad²).
    pub bearing_variance: f64,
}

/// One sensor with its own random stream.
#[derive(Debug)]
pub(crate) struct Sensor {
    noise: Option<Normal<f64>>,
    variance: f64,
    /// Per-axis noise STDs (a per-axis sensor; `noise` is then `N(0, 1)`).
    axes: Option<[f64; 3]>,
    /// `[σ_range, σ_bearing]` of a range–bearing sensor (`noise` `N(0, 1)`).
    range_bearing: Option<[f64; 2]>,
    rate: f64,
    taken: u64,
    rng: StreamRng,
}

impl Sensor {
    /// A sensor following `spec` (already validated: finite, `>= 0`).
    pub(crate) fn new(spec: SensorSpec, rng: StreamRng) -> Sensor {
        // std is finite and >= 0 (validated), for which Normal::new cannot
        // fail; were it to, the sensor would be noiseless rather than panic.
        let noise = Normal::new(0.0, spec.std).ok();
        Sensor {
            noise,
            variance: spec.std * spec.std,
            axes: None,
            range_bearing: None,
            rate: spec.rate,
            taken: 0,
            rng,
        }
    }

    /// A sensor following `spec` whose noise STD is `axes[j]` on axis `j`
    /// when `axes` is given (`spec.std` is then the largest), else
    /// [`Sensor::new`].
    pub(crate) fn with_axes(spec: SensorSpec, axes: Option<[f64; 3]>, rng: StreamRng) -> Sensor {
        let mut sensor = Sensor::new(spec, rng);
        if axes.is_some() {
            sensor.noise = Normal::new(0.0, 1.0).ok();
            sensor.axes = axes;
        }
        sensor
    }

    /// A range–bearing sensor with noise STDs `[σ_range, σ_bearing]`.
    pub(crate) fn with_range_bearing(
        spec: SensorSpec,
        range_bearing: [f64; 2],
        rng: StreamRng,
    ) -> Sensor {
        let mut sensor = Sensor::new(spec, rng);
        sensor.noise = Normal::new(0.0, 1.0).ok();
        sensor.range_bearing = Some(range_bearing);
        sensor
    }

    /// Whether this is a range–bearing sensor.
    pub(crate) fn is_range_bearing(&self) -> bool {
        self.range_bearing.is_some()
    }

    /// If a measurement is due at `time`, the range and bearing of
    /// `target − origin` with noise (3-D: range, azimuth and elevation).
    pub(crate) fn poll_range_bearing<const N: usize>(
        &mut self,
        time: f64,
        origin: &SVector<f64, N>,
        target: &SVector<f64, N>,
    ) -> Option<RangeBearing> {
        let [range_std, bearing_std] = self.range_bearing?;
        if !self.due(time) {
            return None;
        }
        let offset = target - origin;
        let (dx, dy) = (offset[0], if N > 1 { offset[1] } else { 0.0 });
        let (n_range, n_bearing) = match &self.noise {
            Some(normal) => (normal.sample(&mut self.rng), normal.sample(&mut self.rng)),
            None => (0.0, 0.0),
        };
        let bearing = dy.atan2(dx) + bearing_std * n_bearing;
        // 3-D: the elevation's noise is drawn after the 2-D pair, so a 2-D
        // sensor's stream is what it always was.
        let (range, elevation) = if N == 3 {
            let n_elevation = match &self.noise {
                Some(normal) => normal.sample(&mut self.rng),
                None => 0.0,
            };
            let planar = dx.hypot(dy);
            (
                planar.hypot(offset[2]),
                (offset[2].atan2(planar) + bearing_std * n_elevation)
                    .clamp(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2),
            )
        } else {
            (dx.hypot(dy), 0.0)
        };
        Some(RangeBearing {
            range: (range + range_std * n_range).max(0.0),
            bearing: wrap_angle(bearing),
            elevation,
            range_variance: range_std * range_std,
            bearing_variance: bearing_std * bearing_std,
        })
    }

    /// Whether an observation is due at `time` (then it counts as taken).
    fn due(&mut self, time: f64) -> bool {
        if self.rate <= 0.0 {
            return false;
        }
        if time * self.rate + 1e-9 < self.taken as f64 {
            return false;
        }
        self.taken += 1;
        true
    }

    /// The noise covariance of a per-axis sensor (`None`: isotropic).
    pub(crate) fn covariance<const N: usize>(&self) -> Option<SMatrix<f64, N, N>> {
        axes_covariance(self.axes)
    }

    /// If an observation is due at `time`, measure `truth`.
    pub(crate) fn poll<const N: usize>(
        &mut self,
        time: f64,
        truth: &SVector<f64, N>,
    ) -> Option<(SVector<f64, N>, f64)> {
        if self.rate <= 0.0 {
            return None;
        }
        // Due when time >= taken / rate (tolerance for the accumulated step times).
        if time * self.rate + 1e-9 < self.taken as f64 {
            return None;
        }
        self.taken += 1;
        let noise = match (&self.noise, &self.axes) {
            (Some(normal), None) => SVector::<f64, N>::from_fn(|_, _| normal.sample(&mut self.rng)),
            (Some(normal), Some(axes)) => {
                SVector::<f64, N>::from_fn(|j, _| axes[j] * normal.sample(&mut self.rng))
            }
            (None, _) => SVector::zeros(),
        };
        Some((truth + noise, self.variance))
    }
}

/// `diag(σ_j²)` of per-axis noise STDs (`None`: an isotropic sensor).
pub(crate) fn axes_covariance<const N: usize>(
    axes: Option<[f64; 3]>,
) -> Option<SMatrix<f64, N, N>> {
    axes.map(|axes| {
        SMatrix::<f64, N, N>::from_diagonal(&SVector::<f64, N>::from_fn(|j, _| axes[j] * axes[j]))
    })
}

/// `angle` wrapped into (−π, π].
pub(crate) fn wrap_angle(angle: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let wrapped = angle - tau * ((angle + std::f64::consts::PI) / tau).floor();
    if wrapped <= -std::f64::consts::PI {
        wrapped + tau
    } else {
        wrapped
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, stream};

    // Guards the sampling schedule (first at t = 0, then every 1/rate s) and
    // the noise level: 20 000 draws of std 2 give a sample std within 2 %.
    #[test]
    fn schedule_and_noise_level() {
        let mut sensor = Sensor::new(
            SensorSpec {
                std: 2.0,
                rate: 10.0,
            },
            stream(1, Stream::RobotSensor),
        );
        let truth = SVector::<f64, 2>::new(1.0, -1.0);
        let dt = 0.01;
        let due: Vec<usize> = (0..35)
            .filter(|&n| sensor.poll(n as f64 * dt, &truth).is_some())
            .collect();
        assert_eq!(due, vec![0, 10, 20, 30]);

        let mut sensor = Sensor::new(
            SensorSpec {
                std: 2.0,
                rate: 1.0e9,
            },
            stream(2, Stream::RobotSensor),
        );
        let mut sum_sq = 0.0;
        let count = 20_000;
        for n in 0..count {
            let (z, variance) = sensor.poll(n as f64, &truth).expect("always due");
            assert_eq!(variance, 4.0);
            sum_sq += (z - truth).norm_squared();
        }
        let std = (sum_sq / (2.0 * count as f64)).sqrt();
        assert!((std - 2.0).abs() < 0.04, "sample std {std}");
    }

    // Guards the off switch: rate 0 never observes.
    #[test]
    fn rate_zero_is_off() {
        let mut sensor = Sensor::new(
            SensorSpec {
                std: 1.0,
                rate: 0.0,
            },
            stream(1, Stream::RobotSensor),
        );
        assert!(sensor.poll(0.0, &SVector::<f64, 3>::zeros()).is_none());
        assert!(sensor.poll(100.0, &SVector::<f64, 3>::zeros()).is_none());
    }

    // Guards the angle wrap of bearings into (−π, π] and the range–bearing
    // schedule and noise: 20 000 draws at range 10, bearing π/2 give
    // sample STDs within 3 % of (0.2, 0.05).
    #[test]
    fn range_bearing_measurements() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-15);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_angle(0.25) - 0.25).abs() < 1e-15);
        let spec = SensorSpec {
            std: 0.2,
            rate: 1.0e9,
        };
        let mut sensor =
            Sensor::with_range_bearing(spec, [0.2, 0.05], stream(3, Stream::RobotSensor));
        assert!(sensor.is_range_bearing());
        let origin = SVector::<f64, 2>::new(1.0, 1.0);
        let target = SVector::<f64, 2>::new(1.0, 11.0);
        let (mut range, mut bearing) = (0.0, 0.0);
        let count = 20_000;
        for n in 0..count {
            let m = sensor
                .poll_range_bearing(n as f64, &origin, &target)
                .expect("always due");
            range += (m.range - 10.0).powi(2);
            bearing += (m.bearing - PI / 2.0).powi(2);
        }
        let (range, bearing) = (
            (range / count as f64).sqrt(),
            (bearing / count as f64).sqrt(),
        );
        assert!((range - 0.2).abs() < 0.006, "range std {range}");
        assert!((bearing - 0.05).abs() < 0.0015, "bearing std {bearing}");
    }
}
