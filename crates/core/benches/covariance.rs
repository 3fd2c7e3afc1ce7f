//! Criterion benchmarks for the full-covariance collision probability: one
//! evaluation (p, q and ∇p together) for n = 2 and 3 over the issue's
//! realistic range — eigenvalue ratios uniform in log over [1, 100], random
//! rotations, R = 1, the smallest standard deviation uniform in [0.1, 1]·R
//! and offsets uniform in [0, 5] of the largest standard deviation — in a
//! random direction in 2-D, along the smallest-variance axis in 3-D (the
//! middle eigenvalue log-uniform between the other two).
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Matrix2, Matrix3, Rotation2, Rotation3, Vector2, Vector3};
use pnf_core::probability::{collision_probability_cov2, collision_probability_cov3};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::hint::black_box;

fn inputs2() -> Vec<(Vector2<f64>, Matrix2<f64>)> {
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

fn inputs3() -> Vec<(Vector3<f64>, Matrix3<f64>)> {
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

fn bench_covariance(c: &mut Criterion) {
    let two = inputs2();
    let mut index = 0usize;
    c.bench_function("collision_probability_cov/n=2", |b| {
        b.iter(|| {
            let (g, s) = &two[index & 255];
            index += 1;
            black_box(collision_probability_cov2(black_box(g), black_box(s), 1.0))
        })
    });
    let three = inputs3();
    let mut index = 0usize;
    c.bench_function("collision_probability_cov/n=3", |b| {
        b.iter(|| {
            let (g, s) = &three[index & 63];
            index += 1;
            black_box(collision_probability_cov3(black_box(g), black_box(s), 1.0))
        })
    });
}

criterion_group!(benches, bench_covariance);
criterion_main!(benches);
