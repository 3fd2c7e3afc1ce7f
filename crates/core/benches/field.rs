//! Criterion benchmark of one PNF sample (φ, ∇φ, free flag and every
//! collision probability) in 2-D with 1, 10, 100 and 1000 obstacles: the
//! cost should be linear in the obstacle count (one collision-probability
//! evaluation per obstacle plus the workspace term).
//!
//! Scene at the paper's scale: world radius 45, robot radius 3 and STD 4,
//! obstacles of radius 1 and STD 2 at seeded uniform positions in the disc
//! of radius 40 (with 100 or 1000 they overlap; a sample evaluates every
//! term whether or not the point is free, so the cost is the same),
//! Δ = 0.1, k = 5; 256 seeded query points in the same disc, cycled.
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;
use pnf_core::field::{NavigationField, ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::threshold::Threshold;
use rand::{RngExt, SeedableRng, rngs::StdRng};
use std::hint::black_box;

fn point_in_disc(rng: &mut StdRng, radius: f64) -> Vector2<f64> {
    loop {
        let p = Vector2::new(
            rng.random_range(-radius..radius),
            rng.random_range(-radius..radius),
        );
        if p.norm() < radius {
            return p;
        }
    }
}

fn scene(obstacles: usize) -> Scene<2> {
    let mut rng = StdRng::seed_from_u64(2024);
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: (0..obstacles)
            .map(|_| ObstacleBelief {
                mean: point_in_disc(&mut rng, 40.0),
                radius: 1.0,
                std: 2.0,
            })
            .collect(),
        target: Vector2::new(0.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    }
}

fn bench_field(c: &mut Criterion) {
    let mut rng = StdRng::seed_from_u64(7);
    let queries: Vec<Vector2<f64>> = (0..256).map(|_| point_in_disc(&mut rng, 40.0)).collect();
    for count in [1usize, 10, 100, 1000] {
        let field = PnfField::new(&scene(count)).expect("valid benchmark scene");
        for q in &queries {
            if let Err(e) = field.sample(q) {
                panic!("benchmark query {:?} does not evaluate: {e}", q.as_slice());
            }
        }
        let mut index = 0usize;
        c.bench_function(&format!("pnf_sample/2d/obstacles={count}"), |b| {
            b.iter(|| {
                let q = &queries[index & 255];
                index += 1;
                black_box(field.sample(black_box(q)))
            })
        });
    }
}

criterion_group!(benches, bench_field);
criterion_main!(benches);
