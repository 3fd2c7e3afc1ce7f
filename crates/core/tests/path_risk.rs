//! Guards `pnf_core::risk`: the path-level collision probability
//! `P = P(Y ∈ path ⊕ ball(R))`, `Y ~ N(μ, s² I)`, and the path risk built
//! on it.
//!
//! Independent references used here (none shares code with the module):
//! * Monte Carlo of the same geometry: `Y` sampled with a seeded `StdRng`
//!   and `rand_distr::StandardNormal`, membership by the exact
//!   point-to-segment distance, the estimate's exact Clopper–Pearson
//!   interval at confidence `1 − 1e-6` (`pnf_core::stats`) must contain `P`;
//! * in 2-D a deterministic strip quadrature: vertical lines ∩ capsules in
//!   closed form, merged, normal-CDF differences, composite Gauss–Legendre
//!   across (breaks at every disc's extremes), accurate to ~1e-9;
//! * closed forms: a one-point path is `collision_probability`; a long
//!   straight segment is its cross-section's Gaussian measure
//!   (`Φ((R−h)/s) − Φ((−R−h)/s)` in 2-D, `F_2(h; R, s²)` in 3-D), and for
//!   the mean on its axis the complement is `2Φ̄(R/s)` (2-D) and
//!   `e^{−R²/2s²}` (3-D).
//!
//! The two methods of the module (Voronoi pieces and rays) are also run
//! against each other and against a tolerance-`1e-12` run of themselves.

use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::probability::collision_probability;
use pnf_core::probability::special::normal_cdf_pair;
use pnf_core::risk::{
    RiskError, RiskObstacle, TubeMethod, TubeOptions, TubeProbability, path_risk,
    start_overlap_probability, tube_probability, tube_probability_with,
};
use pnf_core::stats::clopper_pearson;
use rand::{RngExt, SeedableRng, rngs::StdRng};
use rand_distr::StandardNormal;
use std::f64::consts::TAU;

/// A test scene: name, path, radius, mean, variance.
type Scene<const N: usize> = (
    &'static str,
    Vec<SVector<f64, N>>,
    f64,
    SVector<f64, N>,
    f64,
);

fn rays() -> TubeOptions {
    TubeOptions {
        method: TubeMethod::Rays,
        ..TubeOptions::default()
    }
}

fn tight(method: TubeMethod) -> TubeOptions {
    TubeOptions {
        relative_tolerance: 1e-12,
        max_panels: 200_000,
        max_rays: 50_000_000,
        method,
    }
}

fn segment_distance<const N: usize>(
    p: &SVector<f64, N>,
    a: &SVector<f64, N>,
    b: &SVector<f64, N>,
) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

fn in_tube<const N: usize>(p: &SVector<f64, N>, path: &[SVector<f64, N>], radius: f64) -> bool {
    if path.len() == 1 {
        return (p - path[0]).norm() <= radius;
    }
    path.windows(2)
        .any(|w| segment_distance(p, &w[0], &w[1]) <= radius)
}

/// Hits out of `samples` draws of `N(mean, variance·I)` in the tube.
fn monte_carlo<const N: usize>(
    path: &[SVector<f64, N>],
    radius: f64,
    mean: &SVector<f64, N>,
    variance: f64,
    samples: u64,
    seed: u64,
) -> u64 {
    let mut rng = StdRng::seed_from_u64(seed);
    let s = variance.sqrt();
    let mut hits = 0;
    for _ in 0..samples {
        let y =
            SVector::<f64, N>::from_fn(|i, _| mean[i] + s * rng.sample::<f64, _>(StandardNormal));
        if in_tube(&y, path, radius) {
            hits += 1;
        }
    }
    hits
}

fn assert_in_interval(p: &TubeProbability, hits: u64, samples: u64, what: &str) {
    let ci = clopper_pearson(hits, samples, 1.0 - 1e-6).expect("valid counts");
    assert!(
        ci.contains(p.probability),
        "{what}: P = {} outside the Clopper–Pearson interval [{}, {}] of {hits}/{samples}",
        p.probability,
        ci.lower,
        ci.upper
    );
}

fn sine_path(points: usize, amplitude: f64) -> Vec<Vector2<f64>> {
    (0..points)
        .map(|i| {
            let t = i as f64 / (points - 1) as f64;
            Vector2::new(-6.0 + 12.0 * t, amplitude * (TAU * t).sin())
        })
        .collect()
}

fn helix(points: usize, turns: f64, radius: f64, length: f64) -> Vec<Vector3<f64>> {
    (0..points)
        .map(|i| {
            let t = i as f64 / (points - 1) as f64;
            let a = turns * TAU * t;
            Vector3::new(
                -0.5 * length + length * t,
                radius * a.cos(),
                radius * a.sin(),
            )
        })
        .collect()
}

/// Guards the 2-D probability against independent Monte Carlo on scenes
/// with the mean outside, inside and near the tube, a curved path, a
/// corner, a hairpin and a self-crossing path (the last two need the ray
/// method), for both methods. Tolerance: the Clopper–Pearson interval at
/// confidence 1 − 1e-6 of 400 000 draws (half-width ≈ 5 binomial sigmas).
#[test]
fn monte_carlo_2d() {
    let hairpin = vec![
        Vector2::new(-4.0, 0.0),
        Vector2::new(3.0, 0.0),
        Vector2::new(4.0, 1.2),
        Vector2::new(3.0, 2.4),
        Vector2::new(-4.0, 2.4),
    ];
    let figure_eight: Vec<Vector2<f64>> = (0..60)
        .map(|i| {
            let t = TAU * i as f64 / 59.0;
            Vector2::new(3.0 * t.sin(), 1.5 * (2.0 * t).sin())
        })
        .collect();
    let corner = vec![
        Vector2::new(-5.0, 0.0),
        Vector2::new(0.0, 0.0),
        Vector2::new(0.0, 5.0),
    ];
    let scenes: Vec<Scene<2>> = vec![
        (
            "curved, outside",
            sine_path(40, 2.0),
            1.0,
            Vector2::new(-3.0, 0.5),
            0.5,
        ),
        (
            "curved, inside",
            sine_path(40, 2.0),
            1.0,
            Vector2::new(1.5, -1.6),
            1.0,
        ),
        (
            "curved, near",
            sine_path(40, 2.0),
            0.5,
            Vector2::new(0.0, 1.0),
            0.3,
        ),
        ("corner, outside", corner, 0.8, Vector2::new(1.0, -1.0), 0.6),
        (
            "hairpin, between",
            hairpin,
            0.8,
            Vector2::new(0.0, 1.2),
            0.4,
        ),
        (
            "figure eight",
            figure_eight,
            0.4,
            Vector2::new(0.5, 0.2),
            1.5,
        ),
    ];
    let samples = 400_000;
    for (k, (name, path, radius, mean, variance)) in scenes.iter().enumerate() {
        let hits = monte_carlo(path, *radius, mean, *variance, samples, 100 + k as u64);
        for options in [TubeOptions::default(), rays()] {
            let p = tube_probability_with(path, *radius, mean, *variance, &options)
                .expect("valid scene");
            assert_in_interval(&p, hits, samples, &format!("{name} ({:?})", options.method));
            assert!((p.probability + p.complement - 1.0).abs() < 1e-12, "{name}");
        }
    }
}

/// Guards the 3-D probability against independent Monte Carlo: a helix
/// around the mean, a helix through it, a curved path with the mean near
/// it and a polyline with a sharp turn (rays). Tolerance as in 2-D with
/// 200 000 draws.
#[test]
fn monte_carlo_3d() {
    let sharp = vec![
        Vector3::new(-4.0, 0.0, 0.0),
        Vector3::new(0.0, 0.0, 0.0),
        Vector3::new(-3.0, 0.6, 0.4),
    ];
    let arc: Vec<Vector3<f64>> = (0..50)
        .map(|i| {
            let t = i as f64 / 49.0;
            Vector3::new(4.0 * (3.0 * t).cos(), 4.0 * (3.0 * t).sin(), 2.0 * t)
        })
        .collect();
    let scenes: Vec<Scene<3>> = vec![
        (
            "helix around the mean",
            helix(80, 2.0, 2.0, 8.0),
            1.0,
            Vector3::zeros(),
            1.0,
        ),
        (
            "helix through the mean",
            helix(80, 2.0, 2.0, 8.0),
            1.0,
            Vector3::new(0.0, 2.0, 0.3),
            0.5,
        ),
        ("arc, near", arc, 0.7, Vector3::new(3.0, 2.5, 0.8), 0.4),
        ("sharp turn", sharp, 0.6, Vector3::new(-1.0, 0.3, 0.1), 0.3),
    ];
    let samples = 200_000;
    for (k, (name, path, radius, mean, variance)) in scenes.iter().enumerate() {
        let hits = monte_carlo(path, *radius, mean, *variance, samples, 200 + k as u64);
        let p = tube_probability(path, *radius, mean, *variance).expect("valid scene");
        assert_in_interval(&p, hits, samples, name);
    }
}

/// Guards the reduction to the per-instant probability: a one-point path
/// (also given as repeated points) is `F_n(|q − μ|; R, s²)` to 1e-9 in
/// probability and complement, including far tails.
#[test]
fn single_point_is_collision_probability() {
    let cases = [
        (2.0, 1.0, 1.0),
        (0.3, 1.0, 0.5),
        (10.0, 1.0, 1.0),
        (0.0, 3.0, 0.1),
        (5.0, 4.0, 20.0),
    ];
    for &(d, r, s2) in &cases {
        let q2 = Vector2::new(d * 0.6, -d * 0.8);
        let q3 = Vector3::new(d * 0.48, -d * 0.6, d * 0.64);
        for path2 in [vec![q2], vec![q2, q2, q2]] {
            let p = tube_probability(&path2, r, &Vector2::zeros(), s2).expect("valid");
            let f = collision_probability(2, d, r, s2).expect("valid");
            assert!(
                (p.probability - f.probability).abs() <= 1e-9 * f.probability.max(1e-300) + 1e-300
            );
            assert!(
                (p.complement - f.complement).abs() <= 1e-9 * f.complement.max(1e-300) + 1e-300
            );
        }
        let p = tube_probability(&[q3, q3], r, &Vector3::zeros(), s2).expect("valid");
        let f = collision_probability(3, d, r, s2).expect("valid");
        assert!((p.probability - f.probability).abs() <= 1e-9 * f.probability.max(1e-300) + 1e-300);
        assert!((p.complement - f.complement).abs() <= 1e-9 * f.complement.max(1e-300) + 1e-300);
    }
}

/// Guards the long-segment limit: a segment of half-length 60 s at offset
/// `h` from the mean has, up to `e^{−1800}`, the cross-section measure
/// `Φ((R−h)/s) − Φ((−R−h)/s)` (2-D) or `F_2(h; R, s²)` (3-D); both methods
/// to 1e-7 (absolute; observed ~1e-12).
#[test]
fn long_segment_cross_section() {
    let (r, s2) = (1.3_f64, 0.7_f64);
    let s = s2.sqrt();
    for h in [0.0, 0.7, 2.0, 4.0] {
        let path2 = [Vector2::new(-60.0 * s, h), Vector2::new(60.0 * s, h)];
        let exact2 = normal_cdf_pair((r - h) / s).0 - normal_cdf_pair((-r - h) / s).0;
        let path3 = [
            Vector3::new(-60.0 * s, 0.0, h),
            Vector3::new(60.0 * s, 0.0, h),
        ];
        let exact3 = collision_probability(2, h, r, s2)
            .expect("valid")
            .probability;
        for options in [TubeOptions::default(), rays()] {
            let p2 =
                tube_probability_with(&path2, r, &Vector2::zeros(), s2, &options).expect("valid");
            assert!(
                (p2.probability - exact2).abs() < 1e-7,
                "2-D h = {h}: {} vs {exact2}",
                p2.probability
            );
            let p3 =
                tube_probability_with(&path3, r, &Vector3::zeros(), s2, &options).expect("valid");
            assert!(
                (p3.probability - exact3).abs() < 1e-7,
                "3-D h = {h}: {} vs {exact3}",
                p3.probability
            );
        }
    }
}

/// Guards the complement where it is tiny: the mean on the axis of a long
/// segment, `R = 8 s`. Exact: `1 − P = 2Φ̄(R/s)` (2-D) and `e^{−R²/2s²}`
/// (3-D), the ends adding `< e^{−1800}`; relative error 1e-6.
#[test]
fn complement_is_computed_directly() {
    let (r, s2) = (8.0, 1.0);
    let p2 = tube_probability(
        &[Vector2::new(-60.0, 0.0), Vector2::new(60.0, 0.0)],
        r,
        &Vector2::zeros(),
        s2,
    )
    .expect("valid");
    let exact2 = 2.0 * normal_cdf_pair(r).1;
    assert!(
        (p2.complement / exact2 - 1.0).abs() < 1e-6,
        "{} vs {exact2}",
        p2.complement
    );
    let p3 = tube_probability(
        &[Vector3::new(0.0, 0.0, -60.0), Vector3::new(0.0, 0.0, 60.0)],
        r,
        &Vector3::zeros(),
        s2,
    )
    .expect("valid");
    let exact3 = (-0.5 * r * r).exp();
    assert!(
        (p3.complement / exact3 - 1.0).abs() < 1e-6,
        "{} vs {exact3}",
        p3.complement
    );
}

/// Guards monotonicity: a longer prefix of a path never has a smaller P,
/// and a larger radius never gives a smaller P (to 1e-12 of slack for the
/// quadrature).
#[test]
fn monotone_in_path_and_radius() {
    let path = sine_path(30, 2.0);
    let mean = Vector2::new(0.5, 0.8);
    let mut previous = 0.0;
    for k in 1..=path.len() {
        let p = tube_probability(&path[..k], 0.8, &mean, 0.6)
            .expect("valid")
            .probability;
        assert!(p >= previous - 1e-12, "prefix {k}: {p} < {previous}");
        previous = p;
    }
    let helix_path = helix(40, 1.5, 2.0, 6.0);
    let mean3 = Vector3::new(0.0, 0.5, 0.5);
    let mut previous = 0.0;
    for k in (1..=helix_path.len()).step_by(3) {
        let p = tube_probability(&helix_path[..k], 0.8, &mean3, 0.6)
            .expect("valid")
            .probability;
        assert!(p >= previous - 1e-12, "3-D prefix {k}: {p} < {previous}");
        previous = p;
    }
    let mut previous = 0.0;
    for radius in [0.1, 0.3, 0.6, 1.0, 1.5, 2.5, 4.0] {
        let p = tube_probability(&path, radius, &mean, 0.6)
            .expect("valid")
            .probability;
        assert!(p >= previous - 1e-12, "radius {radius}: {p} < {previous}");
        previous = p;
    }
}

/// Guards the limits in `s`: `s² = 0` is the indicator of the closed tube;
/// `s = 1e-6` is within 1e-9 of it away from the boundary; a huge `s`
/// (1e4 times the scene) gives `area/(2π s²)` in 2-D, `volume/(2π s²)^{3/2}`
/// in 3-D (relative 1e-6; the capsule's area `2RL + πR²`, volume
/// `πR²L + 4πR³/3`).
#[test]
fn limits_in_the_variance() {
    let path = sine_path(20, 1.5);
    let inside = Vector2::new(-6.0, 0.2);
    let outside = Vector2::new(0.0, 5.0);
    for (mean, expected) in [(inside, 1.0), (outside, 0.0)] {
        let p = tube_probability(&path, 0.5, &mean, 0.0).expect("valid");
        assert_eq!(p.probability, expected);
        assert_eq!(p.complement, 1.0 - expected);
        let p = tube_probability(&path, 0.5, &mean, 1e-12).expect("valid");
        assert!((p.probability - expected).abs() < 1e-9);
    }
    let (r, l, s2) = (0.5, 3.0, 1e8);
    let p = tube_probability(
        &[Vector2::new(0.0, 0.0), Vector2::new(l, 0.0)],
        r,
        &Vector2::new(1.0, 1.0),
        s2,
    )
    .expect("valid");
    let area = 2.0 * r * l + std::f64::consts::PI * r * r;
    let expected = area / (TAU * s2);
    assert!(
        (p.probability / expected - 1.0).abs() < 1e-6,
        "{} vs {expected}",
        p.probability
    );
    let p = tube_probability(
        &[Vector3::new(0.0, 0.0, 0.0), Vector3::new(l, 0.0, 0.0)],
        r,
        &Vector3::new(1.0, 1.0, 0.0),
        s2,
    )
    .expect("valid");
    let volume = std::f64::consts::PI * r * r * l + 4.0 * std::f64::consts::PI * r * r * r / 3.0;
    let expected = volume / (TAU * s2).powf(1.5);
    assert!(
        (p.probability / expected - 1.0).abs() < 1e-6,
        "{} vs {expected}",
        p.probability
    );
}

/// A deterministic 2-D reference independent of the module: `P = ∫ φ_s(x −
/// μ_x) M(x) dx` with `M(x)` the normal measure of the union of the
/// vertical line's intervals in the capsules (closed form, merged), by
/// composite 10-point Gauss–Legendre on panels ≤ `s/200` wide between the
/// discs' extremes (a smoothing substitution at every panel end takes the
/// chords' square roots). Error ~1e-9 (kinks at union corners inside
/// panels).
fn strip_reference(path: &[Vector2<f64>], radius: f64, mean: &Vector2<f64>, variance: f64) -> f64 {
    const X: [f64; 5] = [
        0.148_874_338_981_631_2,
        0.433_395_394_129_247_2,
        0.679_409_568_299_024_4,
        0.865_063_366_688_984_5,
        0.973_906_528_517_171_7,
    ];
    const W: [f64; 5] = [
        0.295_524_224_714_752_9,
        0.269_266_719_309_996_4,
        0.219_086_362_515_982,
        0.149_451_349_150_580_6,
        0.066_671_344_308_688_1,
    ];
    let s = variance.sqrt();
    let intervals = |x: f64| -> Vec<(f64, f64)> {
        let mut spans: Vec<(f64, f64)> = Vec::new();
        for w in path.windows(2) {
            let (a, b) = (w[0], w[1]);
            let mut lo = f64::INFINITY;
            let mut hi = f64::NEG_INFINITY;
            for c in [a, b] {
                let dx = x - c.x;
                if dx.abs() <= radius {
                    let h = (radius * radius - dx * dx).sqrt();
                    lo = lo.min(c.y - h);
                    hi = hi.max(c.y + h);
                }
            }
            // The rectangle 0 ≤ (p − a)·d ≤ L, |(p − a)·n| ≤ R on the line.
            let d = b - a;
            let l = d.norm();
            if l > 0.0 {
                let d = d / l;
                let n = Vector2::new(-d.y, d.x);
                let (mut ylo, mut yhi) = (f64::NEG_INFINITY, f64::INFINITY);
                let mut ok = true;
                for (normal, min, max) in [(d, 0.0, l), (n, -radius, radius)] {
                    // min ≤ (x − a.x) normal.x + (y − a.y) normal.y ≤ max.
                    let base = (x - a.x) * normal.x - a.y * normal.y;
                    if normal.y.abs() < 1e-15 {
                        if base < min || base > max {
                            ok = false;
                        }
                    } else {
                        let (y1, y2) = ((min - base) / normal.y, (max - base) / normal.y);
                        ylo = ylo.max(y1.min(y2));
                        yhi = yhi.min(y1.max(y2));
                    }
                }
                if ok && yhi > ylo {
                    lo = lo.min(ylo);
                    hi = hi.max(yhi);
                }
            }
            if hi > lo {
                spans.push((lo, hi));
            }
        }
        spans.sort_by(|p, q| p.0.total_cmp(&q.0));
        let mut merged: Vec<(f64, f64)> = Vec::new();
        for (lo, hi) in spans {
            match merged.last_mut() {
                Some(last) if lo <= last.1 => last.1 = last.1.max(hi),
                _ => merged.push((lo, hi)),
            }
        }
        merged
    };
    let measure = |x: f64| -> f64 {
        intervals(x)
            .iter()
            .map(|&(lo, hi)| {
                let (a, b) = ((lo - mean.y) / s, (hi - mean.y) / s);
                if a > 0.0 {
                    normal_cdf_pair(a).1 - normal_cdf_pair(b).1
                } else {
                    normal_cdf_pair(b).0 - normal_cdf_pair(a).0
                }
            })
            .sum()
    };
    let mut breaks: Vec<f64> = path
        .iter()
        .flat_map(|c| [c.x - radius, c.x + radius])
        .filter(|&x| (x - mean.x).abs() < 12.0 * s)
        .collect();
    breaks.push(mean.x - 12.0 * s);
    breaks.push(mean.x + 12.0 * s);
    breaks.sort_by(f64::total_cmp);
    breaks.dedup();
    let mut total = 0.0;
    for w in breaks.windows(2) {
        let (a, b) = (w[0], w[1]);
        let panels = ((b - a) / (s / 200.0)).ceil().max(1.0) as usize;
        for k in 0..panels {
            let (pa, pb) = (
                a + (b - a) * k as f64 / panels as f64,
                a + (b - a) * (k + 1) as f64 / panels as f64,
            );
            let h = pb - pa;
            for (x, wt) in X.iter().zip(W.iter()) {
                for t in [0.5 * (1.0 - x), 0.5 * (1.0 + x)] {
                    let u = t * t * (3.0 - 2.0 * t);
                    let jacobian = 6.0 * t * (1.0 - t);
                    let xx = pa + h * u;
                    let z = (xx - mean.x) / s;
                    let density = (-0.5 * z * z).exp() / (TAU.sqrt() * s);
                    total += 0.5 * wt * h * jacobian * density * measure(xx);
                }
            }
        }
    }
    total
}

/// Guards the 2-D value against the independent strip quadrature, for both
/// methods, to 5e-8 absolute (the reference's own accuracy is ~1e-9).
#[test]
fn strip_quadrature_2d() {
    let scenes = [
        (sine_path(25, 2.0), 1.0, Vector2::new(-3.0, 0.5), 0.5),
        (sine_path(25, 2.0), 1.0, Vector2::new(1.5, -1.6), 1.0),
        (
            vec![
                Vector2::new(-4.0, 0.0),
                Vector2::new(3.0, 0.0),
                Vector2::new(4.0, 1.2),
                Vector2::new(3.0, 2.4),
                Vector2::new(-4.0, 2.4),
            ],
            0.8,
            Vector2::new(0.0, 1.2),
            0.4,
        ),
    ];
    for (path, radius, mean, variance) in &scenes {
        let reference = strip_reference(path, *radius, mean, *variance);
        for options in [TubeOptions::default(), rays()] {
            let p = tube_probability_with(path, *radius, mean, *variance, &options).expect("valid");
            assert!(
                (p.probability - reference).abs() < 5e-8,
                "{:?}: {} vs strip {reference}",
                options.method,
                p.probability
            );
        }
    }
}

/// Guards the error estimates and the two methods against each other: on
/// seeded random smooth paths (2-D and 3-D) the default run is within its
/// own estimate and 1e-9 of a tolerance-1e-12 run, and the rays are within
/// their own estimate (at most the documented 1e-6) of it; most scenes
/// must use the pieces.
#[test]
fn methods_agree_and_estimates_hold() {
    let mut rng = StdRng::seed_from_u64(7);
    let mut used_pieces = 0;
    let mut scenes = 0;
    for _ in 0..6 {
        let (c1, c2, c3): (f64, f64, f64) = (
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(0.0..TAU),
        );
        let path: Vec<Vector2<f64>> = (0..40)
            .map(|i| {
                let t = i as f64 / 39.0;
                Vector2::new(
                    8.0 * t + c1 * (3.0 * t + c3).sin(),
                    1.5 * c2 * (4.0 * t).sin(),
                )
            })
            .collect();
        let mean = Vector2::new(rng.random_range(0.0..8.0), rng.random_range(-2.5..2.5));
        let variance = rng.random_range(0.1..2.0);
        let radius = rng.random_range(0.3..1.2);
        let default = tube_probability(&path, radius, &mean, variance).expect("valid");
        let reference =
            tube_probability_with(&path, radius, &mean, variance, &tight(TubeMethod::Auto))
                .expect("valid");
        let by_rays =
            tube_probability_with(&path, radius, &mean, variance, &rays()).expect("valid");
        let error = (default.probability - reference.probability).abs();
        assert!(
            error <= default.error_estimate.max(1e-15) && error < 1e-9,
            "2-D: {error} vs {}",
            default.error_estimate
        );
        let rays_error = (by_rays.probability - reference.probability).abs();
        assert!(
            rays_error <= by_rays.error_estimate && by_rays.error_estimate <= 1e-6,
            "2-D rays {} vs {} (estimate {})",
            by_rays.probability,
            reference.probability,
            by_rays.error_estimate
        );
        used_pieces += usize::from(default.rays == 0);
        scenes += 1;
    }
    for _ in 0..3 {
        let (c1, c2): (f64, f64) = (rng.random_range(1.5..3.0), rng.random_range(0.5..1.5));
        let path: Vec<Vector3<f64>> = (0..24)
            .map(|i| {
                let t = i as f64 / 23.0;
                Vector3::new(c1 * (2.0 * t).cos(), c1 * (2.0 * t).sin(), c2 * 3.0 * t)
            })
            .collect();
        let mean = Vector3::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(0.0..2.0),
            rng.random_range(0.0..3.0),
        );
        let variance = rng.random_range(0.2..1.5);
        let radius = rng.random_range(0.4..1.0);
        let default = tube_probability(&path, radius, &mean, variance).expect("valid");
        let reference =
            tube_probability_with(&path, radius, &mean, variance, &tight(TubeMethod::Auto))
                .expect("valid");
        let by_rays =
            tube_probability_with(&path, radius, &mean, variance, &rays()).expect("valid");
        let error = (default.probability - reference.probability).abs();
        assert!(
            error <= default.error_estimate.max(1e-15) && error < 1e-9,
            "3-D: {error} vs {}",
            default.error_estimate
        );
        let rays_error = (by_rays.probability - reference.probability).abs();
        assert!(
            rays_error <= by_rays.error_estimate && by_rays.error_estimate <= 1e-6,
            "3-D rays {} vs {} (estimate {})",
            by_rays.probability,
            reference.probability,
            by_rays.error_estimate
        );
        used_pieces += usize::from(default.rays == 0);
        scenes += 1;
    }
    assert!(
        used_pieces * 2 > scenes,
        "pieces used on {used_pieces} of {scenes} scenes"
    );
}

/// Guards a long dense path: 5 000 points (the cost stays in the culled
/// neighbourhood) against Monte Carlo, 100 000 draws, interval as above.
#[test]
fn thousands_of_points() {
    let path: Vec<Vector2<f64>> = (0..5_000)
        .map(|i| {
            let t = i as f64 / 4_999.0;
            Vector2::new(
                -50.0 + 100.0 * t,
                3.0 * (0.3 * TAU * 100.0 * t / 10.0).sin(),
            )
        })
        .collect();
    let mean = Vector2::new(2.0, 2.5);
    let p = tube_probability(&path, 0.7, &mean, 0.8).expect("valid");
    let hits = monte_carlo(&path, 0.7, &mean, 0.8, 100_000, 5);
    assert_in_interval(&p, hits, 100_000, "5 000 points");
}

/// Guards the path risk: per-obstacle tube probabilities with variance
/// `σ_i² + σ_e²`, joint `1 − Π(1 − P_i)` and its complement, the union
/// bound, and the start-overlap helper (= `collision_probability`), all to
/// 1e-15; an invalid obstacle is named.
#[test]
fn path_risk_combines_obstacles() {
    let path = sine_path(30, 2.0);
    let obstacles = [
        RiskObstacle {
            mean: Vector2::new(-3.0, 2.5),
            variance: 0.3,
            radius: 1.0,
        },
        RiskObstacle {
            mean: Vector2::new(0.0, -1.0),
            variance: 0.2,
            radius: 0.8,
        },
        RiskObstacle {
            mean: Vector2::new(4.0, 4.0),
            variance: 0.1,
            radius: 0.5,
        },
    ];
    let offset = 0.15;
    let risk = path_risk(&path, &obstacles, offset).expect("valid");
    let mut none = 1.0;
    let mut sum = 0.0;
    for (o, p) in obstacles.iter().zip(&risk.obstacles) {
        let alone = tube_probability(&path, o.radius, &o.mean, o.variance + offset).expect("valid");
        assert_eq!(alone.probability, p.probability);
        none *= 1.0 - p.probability;
        sum += p.probability;
    }
    assert!((risk.joint_complement - none).abs() < 1e-15);
    assert!((risk.joint - (1.0 - none)).abs() < 1e-15);
    assert!((risk.union_bound - sum.min(1.0)).abs() < 1e-15);
    assert!(risk.joint <= risk.union_bound);
    let start = start_overlap_probability(&path[0], &obstacles[0], offset).expect("valid");
    let f = collision_probability(2, (path[0] - obstacles[0].mean).norm(), 1.0, 0.3 + offset)
        .expect("valid");
    assert_eq!(start, f);
    let mut bad = obstacles;
    bad[1].variance = -1.0;
    let error = path_risk(&path, &bad, offset).expect_err("negative variance");
    assert_eq!(
        error.to_string(),
        "obstacles[1].variance must be finite and >= 0, got -1"
    );
    let none = path_risk(&path, &[], offset).expect("no obstacles");
    assert_eq!(
        (none.joint, none.joint_complement, none.union_bound),
        (0.0, 1.0, 0.0)
    );
}

/// Guards the error cases: each invalid argument is an error naming it and
/// its value; dimensions other than 2 and 3 are refused.
#[test]
fn invalid_input_is_an_error() {
    let path = [Vector2::new(0.0, 0.0), Vector2::new(1.0, 0.0)];
    let zero = Vector2::zeros();
    assert_eq!(
        tube_probability::<2>(&[], 1.0, &zero, 1.0),
        Err(RiskError::EmptyPath)
    );
    let message = |e: RiskError| e.to_string();
    let nan_path = [Vector2::new(0.0, 0.0), Vector2::new(f64::NAN, 0.0)];
    assert_eq!(
        message(tube_probability(&nan_path, 1.0, &zero, 1.0).expect_err("NaN")),
        "path[1][0] must be finite, got NaN"
    );
    assert_eq!(
        message(tube_probability(&path, -1.0, &zero, 1.0).expect_err("radius")),
        "radius must be finite and >= 0, got -1"
    );
    assert_eq!(
        message(
            tube_probability(&path, 1.0, &Vector2::new(0.0, f64::INFINITY), 1.0).expect_err("mean")
        ),
        "mean[1] must be finite, got inf"
    );
    assert_eq!(
        message(tube_probability(&path, 1.0, &zero, -0.5).expect_err("variance")),
        "variance must be finite and >= 0, got -0.5"
    );
    assert_eq!(
        message(tube_probability(&path, 1.0, &zero, f64::NAN).expect_err("variance")),
        "variance must be finite and >= 0, got NaN"
    );
    let bad = TubeOptions {
        relative_tolerance: 0.5,
        ..TubeOptions::default()
    };
    assert_eq!(
        message(tube_probability_with(&path, 1.0, &zero, 1.0, &bad).expect_err("options")),
        "options.relative_tolerance must be in [1e-14, 1e-2], got 0.5"
    );
    let four = [SVector::<f64, 4>::zeros()];
    assert_eq!(
        tube_probability(&four, 1.0, &SVector::<f64, 4>::zeros(), 1.0),
        Err(RiskError::UnsupportedDimension(4))
    );
    // Radius 0: no mass.
    let p = tube_probability(&path, 0.0, &zero, 1.0).expect("valid");
    assert_eq!((p.probability, p.complement), (0.0, 1.0));
}
