//! Guards the fixed-grid fast path of `collision_probability_cov2/3`
//! against the adaptive routine it falls back to
//! (`collision_probability_cov2/3_adaptive`, itself checked against the
//! mpmath table in `covariance.rs`):
//!
//! * thousands of random inputs in the benchmark range (eigenvalue ratio
//!   log-uniform in [1, 100], smallest std in [0.1, 1]·R, offsets up to 5
//!   largest stds) and beyond it (ratio to 1e6, smallest std 0.01–10 R,
//!   offsets inside, on and far outside the boundary, both tails);
//! * continuity across the routing boundaries (polar/chord, fast/adaptive).
//!
//! Tolerances: p and q relative `1e-12` (below `1e-290`, where the
//! results are subnormal or nearly so, absolute `1e-9·max(value, 1e-300)`),
//! the gradient `1e-12` (benchmark range; `1e-11` beyond it, where `Σ` up
//! to 1e6-conditioned makes both routines' gradients less certain) of
//! `max(|∇p|, p/σ_max)` (the second term is the
//! size of `∫|∂p/∂m|`, the scale both routines control their gradient
//! error against, which stays finite where symmetry makes `∇p` vanish);
//! where p is below `1e-290`, absolute `1e-9·max(that scale, 1e-300)`, as
//! for p. Norms are taken by `hypot` (`gradient_norm`): squared tail
//! gradients underflow, which had made the comparison vacuous below
//! ~1e-154.

use nalgebra::{Matrix2, Matrix3, Rotation2, Rotation3, Vector2, Vector3};
use pnf_core::probability::{
    collision_probability, collision_probability_cov2, collision_probability_cov2_adaptive,
    collision_probability_cov3, collision_probability_cov3_adaptive,
};
use rand::{RngExt, SeedableRng, rngs::StdRng};
use rand_distr::StandardNormal;

fn relative(got: f64, want: f64) -> f64 {
    if got == want {
        0.0
    } else {
        ((got - want) / want).abs()
    }
}

/// Euclidean norm by `hypot`, which does not underflow: deep tails have
/// gradients far below 1e-154, whose squares would be 0 (and made the
/// gradient comparison vacuous there).
fn gradient_norm(v: impl Iterator<Item = f64>) -> f64 {
    v.fold(0.0, f64::hypot)
}

/// Whether `got` is within tolerance of `want` (see the file doc).
fn value_ok(got: f64, want: f64) -> bool {
    if want < 1e-290 {
        (got - want).abs() <= 1e-9 * want.max(1e-300)
    } else {
        relative(got, want) <= 1e-12
    }
}

#[derive(Default)]
struct Worst {
    p: f64,
    q: f64,
    g: f64,
    count: usize,
}

fn check(
    worst: &mut Worst,
    failures: &mut Vec<String>,
    label: &str,
    fast: (f64, f64, Vec<f64>),
    exact: (f64, f64, Vec<f64>),
    largest_std: f64,
    gradient_tolerance: f64,
) {
    let ep = relative(fast.0, exact.0);
    let eq = relative(fast.1, exact.1);
    let diff = gradient_norm(fast.2.iter().zip(&exact.2).map(|(a, b)| a - b));
    let norm = gradient_norm(exact.2.iter().copied());
    let scale = norm.max(exact.0 / largest_std);
    let eg = diff / scale.max(f64::MIN_POSITIVE);
    // Where p is subnormal or nearly so, absolute as for p (file doc).
    let gradient_ok = if exact.0 < 1e-290 {
        diff <= 1e-9 * scale.max(1e-300)
    } else {
        eg <= gradient_tolerance
    };
    worst.p = worst.p.max(ep);
    worst.q = worst.q.max(eq);
    worst.g = worst.g.max(eg);
    worst.count += 1;
    if !value_ok(fast.0, exact.0) || !value_ok(fast.1, exact.1) || !gradient_ok {
        failures.push(format!(
            "{label}: p {:e} vs {:e} ({ep:.1e}), q {:e} vs {:e} ({eq:.1e}), grad {eg:.1e}",
            fast.0, exact.0, fast.1, exact.1
        ));
    }
}

/// A random 2-D case: (offset, Σ, σ_max) with smallest std `s_min`, ratio
/// `ratio` and offset length `d`.
fn case2(rng: &mut StdRng, s_min: f64, ratio: f64, d: f64) -> (Vector2<f64>, Matrix2<f64>, f64) {
    let rot = Rotation2::new(rng.random_range(0.0..6.3)).into_inner();
    let lambda = Matrix2::new(s_min * s_min, 0.0, 0.0, s_min * s_min * ratio);
    let sigma = rot * lambda * rot.transpose();
    let sigma = 0.5 * (sigma + sigma.transpose());
    let angle: f64 = rng.random_range(0.0..6.3);
    (
        Vector2::new(d * angle.cos(), d * angle.sin()),
        sigma,
        s_min * ratio.sqrt(),
    )
}

fn case3(rng: &mut StdRng, s_min: f64, ratio: f64, d: f64) -> (Vector3<f64>, Matrix3<f64>, f64) {
    let mid = 10f64.powf(rng.random_range(0.0..=ratio.log10()));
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
    let dir = Vector3::new(
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
        rng.random_range(-1.0..1.0),
    );
    let dir = if dir.norm() > 1e-3 {
        dir.normalize()
    } else {
        Vector3::x()
    };
    (dir * d, sigma, s_min * ratio.sqrt())
}

/// Fast and adaptive results; `Err(true)` where the public function fails
/// (its fast path fell back to the adaptive routine, which reported
/// `NoConvergence`), `Err(false)` where only the adaptive reference fails.
fn run2(g: &Vector2<f64>, s: &Matrix2<f64>) -> Result<[(f64, f64, Vec<f64>); 2], bool> {
    let a = collision_probability_cov2(g, s, 1.0).map_err(|_| true)?;
    let b = collision_probability_cov2_adaptive(g, s, 1.0).map_err(|_| false)?;
    Ok([
        (a.probability, a.complement, a.gradient.as_slice().to_vec()),
        (b.probability, b.complement, b.gradient.as_slice().to_vec()),
    ])
}

/// Fast and adaptive results; `Err(true)` where the public function fails
/// (its fast path fell back to the adaptive routine, which reported
/// `NoConvergence`), `Err(false)` where only the adaptive reference fails.
fn run3(g: &Vector3<f64>, s: &Matrix3<f64>) -> Result<[(f64, f64, Vec<f64>); 2], bool> {
    let a = collision_probability_cov3(g, s, 1.0).map_err(|_| true)?;
    let b = collision_probability_cov3_adaptive(g, s, 1.0).map_err(|_| false)?;
    Ok([
        (a.probability, a.complement, a.gradient.as_slice().to_vec()),
        (b.probability, b.complement, b.gradient.as_slice().to_vec()),
    ])
}

/// The offset length for family `f`: 0 benchmark (uniform in [0, 5] σ_max),
/// 1 inside the disc, 2 within 1e-3 R of the boundary, 3 outside up to
/// 15 σ_max (deep p-tails), 4 deep inside with small σ (q-tails).
fn offset_length(rng: &mut StdRng, family: usize, largest: f64) -> f64 {
    match family {
        0 => rng.random_range(0.0..5.0) * largest,
        1 => rng.random_range(0.0..1.0),
        2 => 1.0 + rng.random_range(-1e-3..1e-3),
        3 => 1.0 + rng.random_range(0.0..15.0) * largest,
        _ => rng.random_range(0.0..0.5),
    }
}

// Guards the 2-D fast path: 5000 random inputs, five families.
#[test]
fn fast_2d_agrees_with_the_adaptive_routine() {
    let mut rng = StdRng::seed_from_u64(2026);
    let mut failures = Vec::new();
    for family in 0..5 {
        let mut worst = Worst::default();
        let mut skipped = [0usize; 2];
        for i in 0..1000 {
            let (s_min, ratio) = match family {
                0 => (
                    rng.random_range(0.1..1.0),
                    10f64.powf(rng.random_range(0.0..2.0)),
                ),
                4 => (
                    10f64.powf(rng.random_range(-1.3..-0.7)),
                    10f64.powf(rng.random_range(0.0..1.5)),
                ),
                _ => (
                    10f64.powf(rng.random_range(-2.0..1.0)),
                    10f64.powf(rng.random_range(0.0..6.0)),
                ),
            };
            let largest = s_min * ratio.sqrt();
            let d = offset_length(&mut rng, family, largest);
            let (g, s, largest) = case2(&mut rng, s_min, ratio, d);
            let [fast, exact] = match run2(&g, &s) {
                Ok(v) => v,
                Err(public) => {
                    skipped[usize::from(public)] += 1;
                    continue;
                }
            };
            let label = format!("2-D family {family} #{i} g {g:?} Σ {s:?}");
            let gradient_tolerance = if family == 0 { 1e-12 } else { 1e-11 };
            check(
                &mut worst,
                &mut failures,
                &label,
                fast,
                exact,
                largest,
                gradient_tolerance,
            );
        }
        println!(
            "2-D family {family}: {} cases compared, {} skipped (adaptive reference did not converge), {} where the public function failed too; largest relative difference p {:.1e} q {:.1e} grad {:.1e}",
            worst.count, skipped[0], skipped[1], worst.p, worst.q, worst.g
        );
        assert_eq!(
            skipped,
            [0, 0],
            "the adaptive routine converges on every input (family {family})"
        );
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}

// Guards the 3-D fast path: 1000 random inputs (the adaptive reference costs
// ~15 ms each), five families.
#[test]
fn fast_3d_agrees_with_the_adaptive_routine() {
    let mut rng = StdRng::seed_from_u64(3033);
    let mut failures = Vec::new();
    for family in 0..5 {
        let mut worst = Worst::default();
        let mut skipped = [0usize; 2];
        for i in 0..200 {
            let (s_min, ratio) = match family {
                0 => (
                    rng.random_range(0.1..1.0),
                    10f64.powf(rng.random_range(0.0..2.0)),
                ),
                4 => (
                    10f64.powf(rng.random_range(-1.3..-0.7)),
                    10f64.powf(rng.random_range(0.0..1.5)),
                ),
                _ => (
                    10f64.powf(rng.random_range(-1.5..1.0)),
                    10f64.powf(rng.random_range(0.0..4.0)),
                ),
            };
            let largest = s_min * ratio.sqrt();
            let d = offset_length(&mut rng, family, largest);
            let (g, s, largest) = case3(&mut rng, s_min, ratio, d);
            let [fast, exact] = match run3(&g, &s) {
                Ok(v) => v,
                Err(public) => {
                    skipped[usize::from(public)] += 1;
                    continue;
                }
            };
            let label = format!("3-D family {family} #{i} g {g:?} Σ {s:?}");
            let gradient_tolerance = if family == 0 { 1e-12 } else { 1e-11 };
            check(
                &mut worst,
                &mut failures,
                &label,
                fast,
                exact,
                largest,
                gradient_tolerance,
            );
        }
        println!(
            "3-D family {family}: {} cases compared, {} skipped (adaptive reference did not converge), {} where the public function failed too; largest relative difference p {:.1e} q {:.1e} grad {:.1e}",
            worst.count, skipped[0], skipped[1], worst.p, worst.q, worst.g
        );
        assert_eq!(
            skipped,
            [0, 0],
            "the adaptive routine converges on every input (family {family})"
        );
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures[..failures.len().min(20)].join("\n")
    );
}

/// `(p, q, ∇p)` of the public 2-D function at offset `g`, `Σ = diag(a, b)`.
fn public2(g: Vector2<f64>, a: f64, b: f64) -> (f64, f64, Vector2<f64>) {
    let v =
        collision_probability_cov2(&g, &Matrix2::new(a, 0.0, 0.0, b), 1.0).expect("valid input");
    (v.probability, v.complement, v.gradient)
}

/// Asserts that two evaluations `δ` apart differ by no more than twice the
/// first-order change `|∇p| δ` plus `1e-12` relative (the gradient: `1e-12`
/// of its scale plus `100 δ` of it, a curvature allowance): no jump where
/// the route changes between them.
fn assert_continuous(
    label: &str,
    lo: (f64, f64, Vector2<f64>),
    hi: (f64, f64, Vector2<f64>),
    slope: f64,
    delta: f64,
) {
    let allowance = |x: f64| 1e-12 * x + 2.0 * slope * delta;
    assert!(
        (lo.0 - hi.0).abs() <= allowance(lo.0),
        "{label}: p {} vs {}",
        lo.0,
        hi.0
    );
    assert!(
        (lo.1 - hi.1).abs() <= allowance(lo.1),
        "{label}: q {} vs {}",
        lo.1,
        hi.1
    );
    let scale = lo.2.norm().max(lo.0);
    assert!(
        (lo.2 - hi.2).norm() <= 1e-12 * scale + 1e2 * delta * scale,
        "{label}: grad {:?} vs {:?}",
        lo.2,
        hi.2
    );
}

// Guards continuity where the route changes: (i) the polar rule is tried
// first once the mean is 2.884 largest stds inside (q < 1/64 certain); (ii) the chord rule's
// complement gives way to the polar rule at q = 1/64; (iii) the fast path
// gives way to the adaptive routine when its start level would exceed 512
// (smallest std ≈ 0.011 R at the centre). Each boundary is straddled at
// ±1e-10 (the value may change by the slope times the step only), and each
// sweep point also agrees with the adaptive routine to 1e-12.
#[test]
fn routing_boundaries_are_continuous() {
    let (a, b) = (0.04f64, 0.09f64);
    // (i) |g| = R − 2.884 σ_max along the second axis.
    let edge = 1.0 - 2.884 * b.sqrt();
    let delta = 1e-10;
    let lo = public2(Vector2::new(0.0, edge - delta), a, b);
    let hi = public2(Vector2::new(0.0, edge + delta), a, b);
    assert_continuous("polar-first depth", lo, hi, lo.2.norm(), delta);
    // (ii) sweep |g| so that q crosses 1/64 with the mean less than 2.884
    // σ_max deep (σ = 0.1 along the offset, 0.3 across it).
    let (a2, b2) = (0.01f64, 0.09f64);
    let mut previous: Option<f64> = None;
    let mut crossed = false;
    for i in 0..=400 {
        let x = 0.5 + 0.4 * i as f64 / 400.0;
        let v = public2(Vector2::new(x, 0.0), a2, b2);
        let exact = collision_probability_cov2_adaptive(
            &Vector2::new(x, 0.0),
            &Matrix2::new(a2, 0.0, 0.0, b2),
            1.0,
        )
        .expect("valid input");
        assert!(relative(v.0, exact.probability) <= 1e-12, "sweep {x}: p");
        assert!(
            relative(v.1, exact.complement) <= 1e-12,
            "sweep {x}: q {} vs {}",
            v.1,
            exact.complement
        );
        if let Some(before) = previous {
            crossed |= (before - 1.0 / 64.0) * (v.1 - 1.0 / 64.0) <= 0.0;
        }
        previous = Some(v.1);
    }
    assert!(crossed, "the sweep must cross q = 1/64");
    let mut lo_x = 0.5;
    let mut hi_x = 0.9;
    for _ in 0..60 {
        let mid = 0.5 * (lo_x + hi_x);
        if public2(Vector2::new(mid, 0.0), a2, b2).1 < 1.0 / 64.0 {
            lo_x = mid;
        } else {
            hi_x = mid;
        }
    }
    let lo = public2(Vector2::new(lo_x - delta, 0.0), a2, b2);
    let hi = public2(Vector2::new(lo_x + delta, 0.0), a2, b2);
    assert_continuous("q = 1/64", lo, hi, lo.2.norm(), delta);
    // (iii) sweep the smallest std across the fast/adaptive boundary.
    for i in 0..=40 {
        let s1 = 0.009 + 0.004 * i as f64 / 40.0;
        let g = Vector2::new(0.3, 0.2);
        let sigma = Matrix2::new(s1 * s1, 0.0, 0.0, 0.25);
        let v = collision_probability_cov2(&g, &sigma, 1.0).expect("valid input");
        let exact = collision_probability_cov2_adaptive(&g, &sigma, 1.0).expect("valid input");
        assert!(
            relative(v.probability, exact.probability) <= 1e-12,
            "s1 {s1}: p"
        );
        assert!(
            relative(v.complement, exact.complement) <= 1e-12,
            "s1 {s1}: q"
        );
        assert!(
            (v.gradient - exact.gradient).norm() <= 1e-12 * exact.gradient.norm(),
            "s1 {s1}: grad"
        );
    }
    // 3-D: the same smallest-std sweep across the fast/adaptive boundary.
    for i in 0..=8 {
        let s1 = 0.009 + 0.004 * i as f64 / 8.0;
        let g = Vector3::new(0.3, 0.2, -0.1);
        let sigma = Matrix3::from_diagonal(&Vector3::new(s1 * s1, 0.09, 0.25));
        let v = collision_probability_cov3(&g, &sigma, 1.0).expect("valid input");
        let exact = collision_probability_cov3_adaptive(&g, &sigma, 1.0).expect("valid input");
        assert!(
            relative(v.probability, exact.probability) <= 1e-12,
            "3-D s1 {s1}: p"
        );
        assert!(
            relative(v.complement, exact.complement) <= 1e-12,
            "3-D s1 {s1}: q"
        );
        assert!(
            (v.gradient - exact.gradient).norm() <= 1e-12 * exact.gradient.norm(),
            "3-D s1 {s1}: grad"
        );
    }
}

/// The sweep's grid: eigenvalue ratios `λ_max/λ_min` (1 is numerically
/// isotropic: `s²·R Rᵀ` with rounding off the diagonal, not the exact
/// isotropic route), smallest stds (units of R; 1e-5 beyond the brief's
/// 1e-3, where the 3-D adaptive routine takes ~0.1–0.2 s) and offsets (see
/// [`sweep_offset`]).
const SWEEP_RATIOS: [f64; 8] = [1.0, 1.001, 3.0, 10.0, 100.0, 1e3, 1e4, 1e6];
const SWEEP_STDS: [f64; 6] = [1e-5, 1e-3, 1e-2, 0.1, 1.0, 10.0];
const SWEEP_OFFSETS: usize = 10;

/// Offset length `k` of the sweep for smallest std `s` and largest `l`
/// (R = 1): the centre, half-way, `5 s` inside the boundary, `R/σ = 60`
/// (`1 − 60·l` when positive: deep inside, q-tails), `1e-3` inside and
/// outside the boundary, and `1, 5, 15, 30` largest stds outside (p-tails).
fn sweep_offset(k: usize, s: f64, l: f64) -> f64 {
    match k {
        0 => 0.0,
        1 => 0.5,
        2 => (1.0 - 5.0 * s).max(0.0),
        3 => (1.0 - 60.0 * s).max(0.25),
        4 => 1.0 - 1e-3,
        5 => 1.0 + 1e-3,
        6 => 1.0 + l,
        7 => 1.0 + 5.0 * l,
        8 => 1.0 + 15.0 * l,
        _ => 1.0 + 30.0 * l,
    }
}

/// Relative tolerance `max(1e-12, 16·eps·cond)` with `cond` the
/// sensitivity of `v ≈ e^{−x}` to relative perturbations of the inputs in
/// the tails: `x = |ln v|` itself (the rounding of the exponent) plus
/// `√(2x)·(R + |g|)/s_min` (`x`'s derivative with respect to `ln R` and
/// `ln |g|` for a Gaussian of std `s_min`); absolute `1e-9·max(v, 1e-300)`
/// below `1e-290`.
fn sweep_ok(got: f64, want: f64, reach: f64) -> bool {
    if want < 1e-290 {
        return (got - want).abs() <= 1e-9 * want.max(1e-300);
    }
    relative(got, want) <= sweep_tolerance(want, reach)
}

/// `max(1e-12, 16·eps·cond)` of [`sweep_ok`], `reach = (R + |g|)/s_min`.
fn sweep_tolerance(want: f64, reach: f64) -> f64 {
    let x = want.ln().abs();
    let cond = x + (2.0 * x).sqrt() * reach;
    (16.0 * f64::EPSILON * cond).max(1e-12)
}

/// Counts of the sweep: cases, public-function errors, adaptive errors,
/// disagreements; with up to 20 messages.
#[derive(Default, Debug)]
struct SweepCount {
    cases: usize,
    monte_carlo: usize,
    public_errors: usize,
    adaptive_errors: usize,
    disagreements: usize,
    messages: Vec<String>,
}

impl SweepCount {
    fn note(&mut self, message: String) {
        if self.messages.len() < 20 {
            self.messages.push(message);
        }
    }

    /// Compares one case's fast (public) and adaptive results.
    fn compare(
        &mut self,
        label: &str,
        fast: (f64, f64, Vec<f64>),
        exact: (f64, f64, Vec<f64>),
        largest_std: f64,
        reach: f64,
    ) {
        for (name, v) in [("fast", &fast), ("adaptive", &exact)] {
            let sane = (0.0..=1.0).contains(&v.0)
                && (0.0..=1.0).contains(&v.1)
                && (v.0 + v.1 - 1.0).abs() <= 1e-13
                && v.2.iter().all(|x| x.is_finite());
            if !sane {
                self.disagreements += 1;
                self.note(format!("{label}: {name} result not sane {v:?}"));
            }
        }
        let diff = gradient_norm(fast.2.iter().zip(&exact.2).map(|(a, b)| a - b));
        let norm = gradient_norm(exact.2.iter().copied());
        let scale = norm.max(exact.0 / largest_std).max(1e-300);
        // The gradient: 1e-11 (as beyond the benchmark range in the tests
        // above) or the tolerance of p.
        let g_ok = diff <= scale * sweep_tolerance(exact.0.min(0.5), reach).max(1e-11);
        if !(sweep_ok(fast.0, exact.0, reach) && sweep_ok(fast.1, exact.1, reach) && g_ok) {
            self.disagreements += 1;
            self.note(format!(
                "{label}: p {:e} vs {:e}, q {:e} vs {:e}, grad {:e}",
                fast.0,
                exact.0,
                fast.1,
                exact.1,
                diff / scale
            ));
        }
    }
}

/// Runs the 2-D sweep (two random rotations and offset directions per grid
/// point); `isotropic` collects the numerically isotropic cases for the
/// comparison with `collision_probability`.
fn sweep2(count: &mut SweepCount, isotropic: &mut Vec<(f64, f64, f64, f64)>) {
    let mut rng = StdRng::seed_from_u64(4242);
    let mut mc = StdRng::seed_from_u64(42);
    for &ratio in &SWEEP_RATIOS {
        for &s_min in &SWEEP_STDS {
            let largest = s_min * ratio.sqrt();
            for k in 0..SWEEP_OFFSETS {
                for _ in 0..2 {
                    let d = sweep_offset(k, s_min, largest);
                    let (g, s, largest) = case2(&mut rng, s_min, ratio, d);
                    count.cases += 1;
                    let label =
                        format!("2-D ratio {ratio:e} s {s_min:e} offset {k} g {g:?} Σ {s:?}");
                    let fast = collision_probability_cov2(&g, &s, 1.0);
                    let exact = collision_probability_cov2_adaptive(&g, &s, 1.0);
                    match (fast, exact) {
                        (Ok(a), Ok(b)) => {
                            if ratio == 1.0 {
                                isotropic.push((
                                    g.norm(),
                                    s_min * s_min,
                                    a.probability,
                                    a.complement,
                                ));
                            }
                            if a.probability.min(a.complement) > 1e-3 {
                                count.monte_carlo += 1;
                                if let Err(e) =
                                    monte_carlo_ok(&mut mc, &g, &s, a.probability, SWEEP_SAMPLES)
                                {
                                    count.disagreements += 1;
                                    count.note(format!("{label}: {e}"));
                                }
                            }
                            count.compare(
                                &label,
                                (a.probability, a.complement, a.gradient.as_slice().to_vec()),
                                (b.probability, b.complement, b.gradient.as_slice().to_vec()),
                                largest,
                                (1.0 + d) / s_min,
                            );
                        }
                        (a, b) => {
                            count.public_errors += usize::from(a.is_err());
                            count.adaptive_errors += usize::from(b.is_err());
                            count.note(format!("{label}: {:?} / {:?}", a.err(), b.err()));
                        }
                    }
                }
            }
        }
    }
}

/// The 3-D sweep, as [`sweep2`] (one rotation per grid point).
fn sweep3(count: &mut SweepCount, isotropic: &mut Vec<(f64, f64, f64, f64)>) {
    let mut rng = StdRng::seed_from_u64(4343);
    let mut mc = StdRng::seed_from_u64(43);
    for &ratio in &SWEEP_RATIOS {
        for &s_min in &SWEEP_STDS {
            let largest = s_min * ratio.sqrt();
            for k in 0..SWEEP_OFFSETS {
                let d = sweep_offset(k, s_min, largest);
                let (g, s, largest) = case3(&mut rng, s_min, ratio, d);
                count.cases += 1;
                let label = format!("3-D ratio {ratio:e} s {s_min:e} offset {k} g {g:?} Σ {s:?}");
                let fast = collision_probability_cov3(&g, &s, 1.0);
                let exact = collision_probability_cov3_adaptive(&g, &s, 1.0);
                match (fast, exact) {
                    (Ok(a), Ok(b)) => {
                        if ratio == 1.0 {
                            isotropic.push((g.norm(), s_min * s_min, a.probability, a.complement));
                        }
                        if a.probability.min(a.complement) > 1e-3 {
                            count.monte_carlo += 1;
                            if let Err(e) =
                                monte_carlo_ok(&mut mc, &g, &s, a.probability, SWEEP_SAMPLES)
                            {
                                count.disagreements += 1;
                                count.note(format!("{label}: {e}"));
                            }
                        }
                        count.compare(
                            &label,
                            (a.probability, a.complement, a.gradient.as_slice().to_vec()),
                            (b.probability, b.complement, b.gradient.as_slice().to_vec()),
                            largest,
                            (1.0 + d) / s_min,
                        );
                    }
                    (a, b) => {
                        count.public_errors += usize::from(a.is_err());
                        count.adaptive_errors += usize::from(b.is_err());
                        count.note(format!("{label}: {:?} / {:?}", a.err(), b.err()));
                    }
                }
            }
        }
    }
}

/// Monte Carlo `P(|g + L z| ≤ 1)` with `Σ = L Lᵀ` (Cholesky), `n` samples,
/// against `p` within 5 binomial standard errors (plus `1/n`).
fn monte_carlo_ok<const N: usize>(
    rng: &mut StdRng,
    g: &nalgebra::SVector<f64, N>,
    sigma: &nalgebra::SMatrix<f64, N, N>,
    p: f64,
    n: usize,
) -> Result<(), String> {
    let l = sigma.cholesky().ok_or("Σ not positive definite")?.l();
    let hits = (0..n)
        .filter(|_| {
            let z = nalgebra::SVector::<f64, N>::from_fn(|_, _| rng.sample(StandardNormal));
            (g + l * z).norm() <= 1.0
        })
        .count();
    let estimate = hits as f64 / n as f64;
    let se = (p * (1.0 - p) / n as f64).sqrt();
    if (estimate - p).abs() <= 5.0 * se + 1.0 / n as f64 {
        Ok(())
    } else {
        Err(format!("Monte Carlo {estimate} vs p {p} (se {se:.1e})"))
    }
}

/// Monte Carlo samples per sweep case where `min(p, q) > 1e-3`.
const SWEEP_SAMPLES: usize = 20_000;

/// The numerically isotropic sweep cases against `collision_probability`.
fn check_isotropic(count: &mut SweepCount, dimension: u32, cases: &[(f64, f64, f64, f64)]) {
    for &(d, variance, p, q) in cases {
        let want = collision_probability(dimension, d, 1.0, variance).expect("valid input");
        let reach = (1.0 + d) / variance.sqrt();
        if !(sweep_ok(p, want.probability, reach) && sweep_ok(q, want.complement, reach)) {
            count.disagreements += 1;
            count.note(format!(
                "{dimension}-D isotropic d {d} variance {variance}: p {p:e} vs {:e}, q {q:e} vs {:e}",
                want.probability, want.complement
            ));
        }
    }
}

// Guards Part 1 of the convergence fix: no valid input of a systematic
// sweep (ratios 1…1e6, smallest std 1e-5…10 R, offsets from the centre and
// deep inside to 30 largest stds outside, random rotations) is answered
// with an error, by the public function or the adaptive routine, and the
// two agree within max(1e-12, 16·eps·cond); the numerically isotropic
// cases agree with `collision_probability`.
#[test]
fn sweep_2d_converges_everywhere() {
    let mut count = SweepCount::default();
    let mut isotropic = Vec::new();
    sweep2(&mut count, &mut isotropic);
    check_isotropic(&mut count, 2, &isotropic);
    println!("2-D sweep: {count:?}");
    assert_eq!(
        (
            count.public_errors,
            count.adaptive_errors,
            count.disagreements
        ),
        (0, 0, 0),
        "{} cases:\n{}",
        count.cases,
        count.messages.join("\n")
    );
}

// The 3-D counterpart of `sweep_2d_converges_everywhere`.
#[test]
fn sweep_3d_converges_everywhere() {
    let mut count = SweepCount::default();
    let mut isotropic = Vec::new();
    sweep3(&mut count, &mut isotropic);
    check_isotropic(&mut count, 3, &isotropic);
    println!("3-D sweep: {count:?}");
    assert_eq!(
        (
            count.public_errors,
            count.adaptive_errors,
            count.disagreements
        ),
        (0, 0, 0),
        "{} cases:\n{}",
        count.cases,
        count.messages.join("\n")
    );
}

// Guards the case of the issue: deep inside (q ≈ 1e-84, R/σ ≈ 30–50) the
// 3-D adaptive routine reported `NoConvergence`; it must answer, and agree
// with the same problem scaled to R = 1 (p, q invariant, ∇p × 50) and with
// the public function.
#[test]
fn deep_inside_3d_converges_and_is_scale_invariant() {
    let g = Vector3::new(30.0, 0.0, 0.0);
    let sigma = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0));
    let big = collision_probability_cov3_adaptive(&g, &sigma, 50.0).expect("converges");
    let public = collision_probability_cov3(&g, &sigma, 50.0).expect("converges");
    let small = collision_probability_cov3_adaptive(&(g / 50.0), &(sigma / 2500.0), 1.0)
        .expect("converges");
    // q ≈ e^{−191.7}·prefactor: the nearest exit is at y₁ = 45 along the
    // largest-variance axis ((45 − 30)²/2 + (2500 − 45²)/6 = 191.7).
    assert!(big.complement > 1e-86 && big.complement < 1e-82, "{big:?}");
    let tolerance = sweep_tolerance(big.complement, 80.0 / 1.0);
    for (a, b) in [(&big, &small), (&big, &public)] {
        assert!(
            relative(a.complement, b.complement) <= tolerance,
            "{a:?} vs {b:?}"
        );
        assert!(
            relative(a.probability, b.probability) <= 1e-15,
            "{a:?} vs {b:?}"
        );
    }
    let scaled = small.gradient / 50.0;
    assert!(
        (big.gradient - scaled).norm() <= tolerance * big.gradient.norm(),
        "{:?} vs {:?}",
        big.gradient,
        scaled
    );
}

// Guards the certification of the 3-D contour rule (`covariance_contour`):
// inputs on which an earlier version certified wrong sums, found by a
// held-out sweep (radii 1e-2…1e2, smallest std 1e-2…10 R, eigenvalue
// ratios to 1e6; seeds 13 and 7 of a generator unlike this file's
// families). The first two: an integrand that blew up alike on every level
// (p = 0 against 0.022 and 0.76; now refused by the Chernoff bound on the
// tail and the Cauchy–Schwarz bound on ∇p). The last two: a finer level
// worse than a coarser one, so that the extrapolated rate lied (q off by
// 7e-12, ∇p by 3e-11; now the two finest levels must agree to 5e-13).
// Each must agree with the adaptive routine to this file's tolerances.
#[test]
fn contour_certification_regressions() {
    let cases: [([f64; 3], [f64; 6], f64); 4] = [
        (
            [
                -0.05915605268471175,
                0.16424952379301658,
                0.05907326234886785,
            ],
            [
                0.15610216430933424,
                -0.36786240045269586,
                0.37924015360671287,
                0.8671122810568108,
                -0.8938991421235184,
                0.9215841773887364,
            ],
            0.16877153903447684,
        ),
        (
            [0.22544308312201694, -1.9846767399754948, 0.974654116508512],
            [
                0.009241668491838299,
                0.00979980908798203,
                0.022752630828966173,
                0.011911908005378202,
                0.027698901318893042,
                0.07533674256931948,
            ],
            2.2759193140009017,
        ),
        (
            [
                0.004462156412432137,
                0.0018937929811180577,
                0.002536993191693063,
            ],
            [
                0.15906992060072825,
                -0.010636700666396787,
                -0.18128528226019905,
                0.0007149244181416112,
                0.012123039254588706,
                0.20663759434286746,
            ],
            0.02757123992185378,
        ),
        (
            [
                0.0025327431959975403,
                0.00570579481762417,
                -0.0037714890042267113,
            ],
            [
                3.929062503569458e-7,
                5.309812562105158e-9,
                -8.514962307949642e-8,
                5.150922484750563e-7,
                2.3301766814124996e-7,
                5.702441304926598e-7,
            ],
            0.0174151932736084,
        ),
    ];
    for (g, s, radius) in cases {
        let g = Vector3::from(g);
        let sigma = Matrix3::new(s[0], s[1], s[2], s[1], s[3], s[4], s[2], s[4], s[5]);
        let fast = collision_probability_cov3(&g, &sigma, radius).expect("valid input");
        let exact = collision_probability_cov3_adaptive(&g, &sigma, radius).expect("valid input");
        let largest_std = sigma.symmetric_eigenvalues().max().sqrt();
        let scale = exact.gradient.norm().max(exact.probability / largest_std);
        assert!(
            value_ok(fast.probability, exact.probability)
                && value_ok(fast.complement, exact.complement)
                && (fast.gradient - exact.gradient).norm() <= 1e-11 * scale,
            "g {g:?} Σ {sigma:?} R {radius}: p {} vs {}, q {} vs {}, ∇p {:?} vs {:?}",
            fast.probability,
            exact.probability,
            fast.complement,
            exact.complement,
            fast.gradient,
            exact.gradient
        );
    }
}
