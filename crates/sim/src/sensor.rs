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
}

/// One sensor with its own random stream.
#[derive(Debug)]
pub(crate) struct Sensor {
    noise: Option<Normal<f64>>,
    variance: f64,
    /// Per-axis noise STDs (a per-axis sensor; `noise` is then `N(0, 1)`).
    axes: Option<[f64; 3]>,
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

    /// The noise covariance of a per-axis sensor (`None`: isotropic).
    pub(crate) fn covariance<const N: usize>(&self) -> Option<SMatrix<f64, N, N>> {
        self.axes.map(|axes| {
            SMatrix::<f64, N, N>::from_diagonal(&SVector::<f64, N>::from_fn(|j, _| {
                axes[j] * axes[j]
            }))
        })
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
}
