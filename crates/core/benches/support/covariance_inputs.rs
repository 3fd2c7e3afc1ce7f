//! The inputs of the covariance benchmark (`benches/covariance.rs`), in one
//! place for it and for the unit tests that guard its premises
//! (`src/probability/covariance_fast.rs` includes this file as a test
//! module; `covariance_contour.rs`'s tests use it from there), so that both
//! always see the same inputs: the
//! issue's realistic range — eigenvalue ratios uniform in log over [1,
//! 100], random rotations, R = 1, the smallest standard deviation uniform
//! in [0.1, 1]·R and offsets uniform in [0, 5] of the largest standard
//! deviation.
use nalgebra::{Matrix2, Matrix3, Rotation2, Rotation3, Vector2, Vector3};
use rand::{RngExt, SeedableRng, rngs::StdRng};

/// The 256 2-D inputs `(offset, Σ)`, seed 12345: the offset in a random
/// direction.
pub fn inputs2() -> Vec<(Vector2<f64>, Matrix2<f64>)> {
    let mut rng = StdRng::seed_from_u64(12345);
    (0..256)
        .map(|_| {
            let s_min: f64 = rng.random_range(0.1..1.0);
            let ratio = 10f64.powf(rng.random_range(0.0..2.0));
            let rot = Rotation2::new(rng.random_range(0.0..6.3)).into_inner();
            let lambda = Matrix2::new(s_min * s_min, 0.0, 0.0, s_min * s_min * ratio);
            let sigma = rot * lambda * rot.transpose();
            let sigma = 0.5 * (sigma + sigma.transpose());
            let d = rng.random_range(0.0..5.0) * s_min * ratio.sqrt();
            let angle: f64 = rng.random_range(0.0..6.3);
            (Vector2::new(d * angle.cos(), d * angle.sin()), sigma)
        })
        .collect()
}

/// The 64 3-D inputs `(offset, Σ)`, seed 54321: the offset along the
/// smallest-variance axis, the middle eigenvalue log-uniform between the
/// other two.
pub fn inputs3() -> Vec<(Vector3<f64>, Matrix3<f64>)> {
    let mut rng = StdRng::seed_from_u64(54321);
    (0..64)
        .map(|_| {
            let s_min: f64 = rng.random_range(0.1..1.0);
            let ratio = 10f64.powf(rng.random_range(0.0..2.0));
            let mid = 10f64.powf(rng.random_range(0.0..ratio.log10()));
            let rot = Rotation3::from_euler_angles(
                rng.random_range(0.0..6.3),
                rng.random_range(0.0..6.3),
                rng.random_range(0.0..6.3),
            )
            .into_inner();
            let v = s_min * s_min;
            let lambda = Matrix3::from_diagonal(&Vector3::new(v, v * mid, v * ratio));
            let sigma = rot * lambda * rot.transpose();
            let sigma = 0.5 * (sigma + sigma.transpose());
            let d = rng.random_range(0.0..5.0) * s_min * ratio.sqrt();
            (rot * Vector3::new(d, 0.0, 0.0), sigma)
        })
        .collect()
}
