//! Guards the convergence check on beliefs with a full covariance, where
//! the Δ-regions are star-shaped sets and not balls
//! (`pnf_core::convergence::StarRegion`, docs/math.md §6.1):
//! * a covariance `s² I` given as a full matrix (so the star-shaped path is
//!   taken) reproduces the isotropic check's closed-form balls and verdicts;
//! * the boundary is the level set `β = 0` and the set is star-shaped
//!   (inside just below the boundary radius, outside just above);
//! * the refined extents agree with a dense brute-force sampling of
//!   directions, and the overlap verdict with an independent
//!   minimisation of `max(β_i, β_j)` over the plane;
//! * the certificate runs on anisotropic fields, its Morse sum is complete
//!   where it passes, and a spurious minimum it reports is a genuine local
//!   minimum of `φ` (checked on a ring of neighbours).

use nalgebra::{Matrix2, Matrix3, Rotation2, SVector, Vector2, Vector3};
use pnf_core::convergence::{
    AdmissibilityIssue, CheckOptions, StarRegion, Verdict, admissibility, check_convergence,
    search_k,
};
use pnf_core::field::{
    NavigationField, ObstacleBelief, PnfField, Robot, Scene, SceneCovariances, envelope_std,
};
use pnf_core::threshold::Threshold;

fn obstacle<const N: usize>(mean: SVector<f64, N>, radius: f64, std: f64) -> ObstacleBelief<N> {
    ObstacleBelief { mean, radius, std }
}

/// Two obstacles in 2-D with the given covariances (robot isotropic, std
/// 0.2, given as a full matrix too).
fn scene_2d(means: [Vector2<f64>; 2], covariances: [Matrix2<f64>; 2], k: f64) -> Scene<2> {
    let robot = Matrix2::identity() * 0.04;
    Scene {
        world_radius: 20.0,
        robot: Robot {
            radius: 0.5,
            std: 0.2,
        },
        obstacles: vec![
            obstacle(means[0], 1.0, envelope_std(&covariances[0])),
            obstacle(means[1], 1.0, envelope_std(&covariances[1])),
        ],
        target: Vector2::new(10.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.05),
        obstacle_thresholds: None,
        covariances: Some(SceneCovariances {
            robot: Some(robot),
            obstacles: vec![Some(covariances[0]), Some(covariances[1])],
        }),
        k,
    }
}

/// A covariance with standard deviations `along` and `across` whose long
/// axis is at `angle` from x.
fn tilted(along: f64, across: f64, angle: f64) -> Matrix2<f64> {
    let r = Rotation2::new(angle).into_inner();
    let c = r * Matrix2::new(along * along, 0.0, 0.0, across * across) * r.transpose();
    0.5 * (c + c.transpose())
}

// Guards: s²I as a full matrix gives the isotropic check's balls (radii to
// 1e-9 relative: both are roots of the same function, by Brent to full
// precision, through two different probability routines agreeing to ~1e-13)
// and the same issues, admissible and inadmissible.
#[test]
fn full_isotropic_covariances_reproduce_the_balls() {
    for (separation, start) in [
        (6.0, Vector2::new(-8.0, 0.0)),
        (2.5, Vector2::new(0.0, 0.0)),
    ] {
        let c = Matrix2::identity() * 0.25;
        let full = scene_2d(
            [Vector2::new(0.0, 2.0), Vector2::new(0.0, 2.0 - separation)],
            [c, c],
            3.0,
        );
        let isotropic = Scene {
            covariances: None,
            ..full.clone()
        };
        let a = admissibility(&PnfField::new(&full).expect("valid"), &start).expect("check");
        let b = admissibility(&PnfField::new(&isotropic).expect("valid"), &start).expect("check");
        assert_eq!(a.issues, b.issues, "separation {separation}");
        for (x, y) in a.region_extents.iter().zip(&b.region_radii) {
            let (lo, hi) = x.expect("region");
            let r = y.expect("region");
            assert!((lo / r - 1.0).abs() < 1e-9 && (hi / r - 1.0).abs() < 1e-9);
        }
        let (lo, hi) = a.free_world_extent.expect("free world");
        let r = b.free_world_radius.expect("free world");
        assert!((lo / r - 1.0).abs() < 1e-9 && (hi / r - 1.0).abs() < 1e-9);
    }
}

// Guards: the boundary along a ray is the root of β (|β| below 1e-12 of the
// level there) and the region is star-shaped (β < 0 at 0.999 r, > 0 at
// 1.001 r) for an elongated, tilted belief.
#[test]
fn boundary_is_the_level_set_along_each_ray() {
    let scene = scene_2d(
        [Vector2::new(0.0, 3.0), Vector2::new(2.0, -4.0)],
        [tilted(1.5, 0.15, 0.6), tilted(0.5, 0.3, -1.0)],
        3.0,
    );
    let field = PnfField::new(&scene).expect("valid");
    let region = StarRegion::obstacle(&field, 0).expect("ok").expect("binds");
    for k in 0..64 {
        let angle = 0.1 + k as f64 * std::f64::consts::TAU / 64.0;
        let u = Vector2::new(angle.cos(), angle.sin());
        let r = region.radius_along(&u).expect("root");
        let beta = |t: f64| {
            field
                .beta(1, &(region.centre() + u * (t * r)))
                .expect("beta")
        };
        assert!(
            beta(1.0).abs() < 1e-12 * 0.05,
            "β = {} at angle {angle}",
            beta(1.0)
        );
        assert!(beta(0.999) < 0.0 && beta(1.001) > 0.0, "angle {angle}");
    }
}

// Guards: the refined smallest and largest extents against 20 000 sampled
// directions (spacing 3e-4 rad, so the sampled extremes are within ~1e-7
// relative of the true ones). The refined ones must be at least as extreme
// (to 1e-12) and within 1e-6.
#[test]
fn extents_match_dense_sampling() {
    let scene = scene_2d(
        [Vector2::new(0.0, 3.0), Vector2::new(2.0, -4.0)],
        [tilted(2.0, 0.12, 0.6), tilted(0.5, 0.3, -1.0)],
        3.0,
    );
    let field = PnfField::new(&scene).expect("valid");
    for i in 0..2 {
        let region = StarRegion::obstacle(&field, i).expect("ok").expect("binds");
        let (lo, hi) = region.extent().expect("extent");
        let mut dense_lo = f64::INFINITY;
        let mut dense_hi: f64 = 0.0;
        for k in 0..20_000 {
            let angle = k as f64 * std::f64::consts::TAU / 20_000.0;
            let r = region
                .radius_along(&Vector2::new(angle.cos(), angle.sin()))
                .expect("root");
            dense_lo = dense_lo.min(r);
            dense_hi = dense_hi.max(r);
        }
        assert!(lo <= dense_lo * (1.0 + 1e-12) && lo >= dense_lo * (1.0 - 1e-6));
        assert!(hi >= dense_hi * (1.0 - 1e-12) && hi <= dense_hi * (1.0 + 1e-6));
        if i == 0 {
            assert!(hi > 1.5 * lo, "elongated: {lo} .. {hi}");
        }
    }
}

/// `min_q max(β_0(q) − … , β_1(q), β_2(q))`: the overlap depth, by a grid
/// over a box around both means and a pattern search from the best nodes
/// (independent of the boundary search).
fn overlap_depth(field: &PnfField<2>, a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let depth = |q: &Vector2<f64>| {
        field
            .beta(1, q)
            .expect("beta")
            .max(field.beta(2, q).expect("beta"))
    };
    let lo = a.inf(&b) - Vector2::new(4.0, 4.0);
    let hi = a.sup(&b) + Vector2::new(4.0, 4.0);
    let n = 160;
    let mut nodes: Vec<(f64, Vector2<f64>)> = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            let q = Vector2::new(
                lo.x + (hi.x - lo.x) * i as f64 / n as f64,
                lo.y + (hi.y - lo.y) * j as f64 / n as f64,
            );
            nodes.push((depth(&q), q));
        }
    }
    nodes.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut best = f64::INFINITY;
    for &(mut value, mut q) in nodes.iter().take(5) {
        let mut step = (hi.x - lo.x) / n as f64;
        while step > 1e-9 {
            let mut moved = false;
            for d in [
                Vector2::new(step, 0.0),
                Vector2::new(-step, 0.0),
                Vector2::new(0.0, step),
                Vector2::new(0.0, -step),
            ] {
                let v = depth(&(q + d));
                if v < value {
                    value = v;
                    q += d;
                    moved = true;
                }
            }
            if !moved {
                step *= 0.5;
            }
        }
        best = best.min(value);
    }
    best
}

// Guards: the overlap verdict on crossed, elongated regions (the first
// contact is off the line through the means) agrees with the independent
// plane minimisation wherever that is clear of 0 by 1e-4 of the level.
#[test]
fn overlap_verdict_matches_plane_minimisation() {
    let mut disagreements = Vec::new();
    let mut seen = [false, false];
    for step in 0..24 {
        let separation = 2.0 + 0.25 * step as f64;
        let a = Vector2::new(0.0, 2.0);
        let b = Vector2::new(separation, 2.0);
        let scene = scene_2d(
            [a, b],
            [tilted(1.8, 0.15, 1.0), tilted(1.8, 0.15, 2.2)],
            3.0,
        );
        let field = PnfField::new(&scene).expect("valid");
        let report = admissibility(&field, &Vector2::new(-10.0, -6.0)).expect("check");
        let flagged = report.issues.contains(&AdmissibilityIssue::RegionsOverlap {
            first: 0,
            second: 1,
        });
        let depth = overlap_depth(&field, a, b);
        if depth.abs() < 1e-4 * 0.05 {
            continue;
        }
        seen[usize::from(depth <= 0.0)] = true;
        if flagged != (depth <= 0.0) {
            disagreements.push((separation, flagged, depth));
        }
    }
    assert!(disagreements.is_empty(), "{disagreements:?}");
    assert!(seen[0] && seen[1], "both verdicts must occur in the sweep");
}

// Guards: the certificate on an anisotropic field. The k search finds a k;
// at it the certificate passes with a complete Morse sum; every spurious
// minimum a failing trial reports is a genuine local minimum of φ (φ larger
// at 16 points on a ring of radius 1e-3 around it, |∇L| tiny).
#[test]
fn certificate_works_on_star_shaped_regions() {
    let scene = scene_2d(
        [Vector2::new(4.0, 0.3), Vector2::new(-3.0, 5.0)],
        [tilted(1.2, 0.2, 1.4), tilted(0.6, 0.3, 0.3)],
        1.0,
    );
    let start = Vector2::new(-9.0, -1.0);
    let options = CheckOptions::default();
    let search = search_k(&scene, &start, &options).expect("search");
    let k = search.k.expect("a certified k");
    assert_eq!(search.report.verdict, Verdict::Guaranteed);
    let certificate = search.report.certificate.as_ref().expect("certificate");
    assert!(certificate.passes() && certificate.is_complete());
    assert_eq!(
        certificate.expected_morse_sum, -1,
        "1 − M with M = 2 in 2-D"
    );
    assert!(
        search.report.paper_bound.is_none(),
        "N(ε) is isotropic only"
    );
    // The trial below k: a spurious minimum, if reported, is real.
    let below =
        check_convergence(&scene.with_k((k - 1.0).max(1.0)), &start, &options).expect("check");
    if let Some(c) = below.certificate {
        for minimum in c.spurious_minima() {
            let field = PnfField::new(&scene.with_k(c.k)).expect("valid");
            let centre = field.sample(&minimum.position).expect("sample");
            for j in 0..16 {
                let angle = j as f64 * std::f64::consts::TAU / 16.0;
                let q = minimum.position + Vector2::new(angle.cos(), angle.sin()) * 1e-3;
                let around = field.sample(&q).expect("sample");
                // φ's minima are L = ln(β/γ^k)'s maxima (L keeps its digits where φ rounds to 1).
                assert!(
                    around.log_ratio < centre.log_ratio,
                    "not a minimum at {q:?}"
                );
            }
        }
    }
}

// Guards: 3-D star-shaped regions: extents against 2 000 random
// directions (sampled extremes within ~1e-3 relative of the true ones at
// that density; the refined ones must be at least as extreme to 1e-12 and
// within 1e-2), boundary roots, and an admissible verdict on a clear scene.
#[test]
fn three_dimensional_regions() {
    let c0 = Matrix3::new(1.0, 0.3, 0.0, 0.3, 0.2, 0.05, 0.0, 0.05, 0.09);
    let c1 = Matrix3::from_diagonal(&Vector3::new(0.04, 0.36, 0.09));
    let robot = Matrix3::identity() * 0.01;
    let scene = Scene {
        world_radius: 15.0,
        robot: Robot {
            radius: 0.5,
            std: 0.1,
        },
        obstacles: vec![
            obstacle(Vector3::new(3.0, 0.0, 0.0), 1.0, envelope_std(&c0)),
            obstacle(Vector3::new(-2.0, 4.0, 1.0), 0.8, envelope_std(&c1)),
        ],
        target: Vector3::new(8.0, 1.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.05),
        obstacle_thresholds: None,
        covariances: Some(SceneCovariances {
            robot: Some(robot),
            obstacles: vec![Some(c0), Some(c1)],
        }),
        k: 3.0,
    };
    let field = PnfField::new(&scene).expect("valid");
    let region = StarRegion::obstacle(&field, 0).expect("ok").expect("binds");
    let (lo, hi) = region.extent().expect("extent");
    let mut state = 0x9E37_79B9_7F4A_7C15u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut dense_lo, mut dense_hi) = (f64::INFINITY, 0.0f64);
    for _ in 0..2000 {
        let z = 2.0 * next() - 1.0;
        let angle = std::f64::consts::TAU * next();
        let ring = (1.0 - z * z).sqrt();
        let u = Vector3::new(ring * angle.cos(), ring * angle.sin(), z);
        let r = region.radius_along(&u).expect("root");
        let beta = field.beta(1, &(region.centre() + u * r)).expect("beta");
        assert!(beta.abs() < 1e-12 * 0.05);
        dense_lo = dense_lo.min(r);
        dense_hi = dense_hi.max(r);
    }
    assert!(lo <= dense_lo * (1.0 + 1e-12) && lo >= dense_lo * (1.0 - 1e-2));
    assert!(hi >= dense_hi * (1.0 - 1e-12) && hi <= dense_hi * (1.0 + 1e-2));
    let report = admissibility(&field, &Vector3::new(-8.0, -3.0, 0.0)).expect("check");
    assert!(report.is_admissible(), "{report}");
}

// Guards determinism of the parallel certificate: one thread and three
// threads give the identical certificate (critical points, counts, Morse
// sums), on an anisotropic and an isotropic scene.
#[test]
fn certificate_does_not_depend_on_the_thread_count() {
    let anisotropic = scene_2d(
        [Vector2::new(4.0, 0.3), Vector2::new(-3.0, 5.0)],
        [tilted(1.2, 0.2, 1.4), tilted(0.6, 0.3, 0.3)],
        2.0,
    );
    let isotropic = Scene {
        covariances: None,
        ..anisotropic.clone()
    };
    for scene in [anisotropic, isotropic] {
        let field = PnfField::new(&scene).expect("valid");
        let run = |threads: usize| {
            let options = CheckOptions {
                seeds_per_axis: 8,
                threads,
                ..CheckOptions::default()
            };
            pnf_core::convergence::certify(&field, 19.0, &options).expect("certificate")
        };
        let one = run(1);
        assert!(one.seeds > 0);
        assert_eq!(one, run(3));
    }
}
