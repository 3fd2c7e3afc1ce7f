//! Criterion benchmarks for the core: one collision-probability evaluation
//! (F, 1 − F and ∂F/∂d together) for n = 2 and 3 over the range
//! (d/s uniform in [0, 20], R/s uniform in [0.1, 10], s² = 1), the same job
//! the scipy peer benchmark times.
use criterion::{Criterion, criterion_group, criterion_main};
use pnf_core::probability::collision_probability;
use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::hint::black_box;

fn probability_inputs() -> Vec<(f64, f64)> {
    let mut rng = StdRng::seed_from_u64(12345);
    (0..4096)
        .map(|_| (rng.random_range(0.0..20.0), rng.random_range(0.1..10.0)))
        .collect()
}

fn bench_probability(c: &mut Criterion) {
    let inputs = probability_inputs();
    for dimension in [2u32, 3] {
        let mut index = 0usize;
        c.bench_function(&format!("collision_probability/n={dimension}"), |b| {
            b.iter(|| {
                let (d, r) = inputs[index & 4095];
                index += 1;
                black_box(collision_probability(
                    dimension,
                    black_box(d),
                    black_box(r),
                    1.0,
                ))
            })
        });
    }
}

criterion_group!(benches, bench_probability);
criterion_main!(benches);
