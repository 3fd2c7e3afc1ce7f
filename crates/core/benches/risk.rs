//! Criterion benchmarks of the path-level collision probability
//! (`pnf_core::risk::path_risk`): one whole scene per iteration.
//!
//! * 2-D: a 500-point smooth path (a sine wave, 40 long, amplitude 6)
//!   past 3 obstacles at clearances of 2–4.5 (combined radius 1.5,
//!   `σ_i² = 0.25`, `σ_e² = 0.09`, so `s ≈ 0.58`): per-obstacle risks from
//!   5e-2 to 0.5;
//! * 3-D: a 500-point helix (3 turns of radius 5 over 30) past 6 spheres,
//!   alternately outside and inside the coil, same radii and variances:
//!   risks from 6e-3 to 0.65;
//! * the same 2-D scene forced through the ray quadrature (the general
//!   method, used where the Voronoi pieces do not apply).
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Vector2, Vector3};
use pnf_core::risk::{RiskObstacle, TubeMethod, TubeOptions, path_risk, path_risk_with};
use std::f64::consts::TAU;
use std::hint::black_box;

fn scene_2d() -> (Vec<Vector2<f64>>, Vec<RiskObstacle<2>>) {
    let path = (0..500)
        .map(|i| {
            let t = i as f64 / 499.0;
            Vector2::new(-20.0 + 40.0 * t, 6.0 * (TAU * t).sin())
        })
        .collect();
    let obstacles = [(-10.0, 3.5), (0.0, -2.0), (10.0, -3.5)]
        .iter()
        .map(|&(x, y)| RiskObstacle {
            mean: Vector2::new(x, y),
            variance: 0.25,
            radius: 1.5,
        })
        .collect();
    (path, obstacles)
}

fn scene_3d() -> (Vec<Vector3<f64>>, Vec<RiskObstacle<3>>) {
    let path = (0..500)
        .map(|i| {
            let t = i as f64 / 499.0;
            let a = 3.0 * TAU * t;
            Vector3::new(-15.0 + 30.0 * t, 5.0 * a.cos(), 5.0 * a.sin())
        })
        .collect();
    let obstacles = (0..6)
        .map(|k| {
            let t = (k as f64 + 0.5) / 6.0;
            let a = 3.0 * TAU * t + 0.4;
            let r = [7.8, 2.5, 4.0, 6.0, 7.5, 3.0][k];
            RiskObstacle {
                mean: Vector3::new(-15.0 + 30.0 * t, r * a.cos(), r * a.sin()),
                variance: 0.25,
                radius: 1.5,
            }
        })
        .collect();
    (path, obstacles)
}

fn bench_risk(c: &mut Criterion) {
    let (path, obstacles) = scene_2d();
    c.bench_function("path_risk/2d_500_points_3_obstacles", |b| {
        b.iter(|| black_box(path_risk(black_box(&path), black_box(&obstacles), 0.09)))
    });
    let rays = TubeOptions {
        method: TubeMethod::Rays,
        ..TubeOptions::default()
    };
    c.bench_function("path_risk/2d_500_points_3_obstacles_rays", |b| {
        b.iter(|| {
            black_box(path_risk_with(
                black_box(&path),
                black_box(&obstacles),
                0.09,
                &rays,
            ))
        })
    });
    let (path, obstacles) = scene_3d();
    c.bench_function("path_risk/3d_500_points_6_spheres", |b| {
        b.iter(|| black_box(path_risk(black_box(&path), black_box(&obstacles), 0.09)))
    });
}

criterion_group!(benches, bench_risk);
criterion_main!(benches);
