//! Criterion benchmarks for the full-covariance collision probability: one
//! evaluation (p, q and ∇p together) for n = 2 and 3 over the issue's
//! realistic range — eigenvalue ratios uniform in log over [1, 100], random
//! rotations, R = 1, the smallest standard deviation uniform in [0.1, 1]·R
//! and offsets uniform in [0, 5] of the largest standard deviation — in a
//! random direction in 2-D, along the smallest-variance axis in 3-D (the
//! middle eigenvalue log-uniform between the other two).
use criterion::{Criterion, criterion_group, criterion_main};
use pnf_core::probability::{collision_probability_cov2, collision_probability_cov3};
use std::hint::black_box;

#[path = "support/covariance_inputs.rs"]
mod covariance_inputs;
use covariance_inputs::{inputs2, inputs3};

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
