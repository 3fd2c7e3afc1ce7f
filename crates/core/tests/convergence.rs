//! Guards the convergence check (docs/math.md §6): the
//! paper's Fig. 3f situation (two close obstacles, k = 2, a spurious
//! minimum) is NotGuaranteed and the k found by the search certifies the
//! same scene; inadmissible scenes are reported with the failed
//! condition; the paper-like scenes are Guaranteed at k = 5 in 2-D and
//! 3-D with a complete (Morse-consistent) list of saddles; the paper bound
//! is Eq. N epsilon; the whole check is deterministic; and `search_k` (the
//! rule for `k = "auto"`) starts at k = 1, finds k = 9 on the Fig. 3f-auto
//! scene, k = 1 where that passes, and no k when none can pass.

use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::convergence::{
    AdmissibilityIssue, CheckOptions, CriticalKind, K_SEARCH_START, Verdict, check_convergence,
    paper_bound, search_k,
};
use pnf_core::field::{ObstacleBelief, PnfField, Robot, Scene};
use pnf_core::planner::{PlannerOptions, StopReason, plan};
use pnf_core::threshold::Threshold;

fn obstacle<const N: usize>(mean: [f64; N], radius: f64, std: f64) -> ObstacleBelief<N> {
    ObstacleBelief {
        mean: SVector::from(mean),
        radius,
        std,
    }
}

/// Small seed grids keep the suite fast; the channel seeds between regions
/// make the search complete on these scenes (checked via the Morse sum).
fn options() -> CheckOptions {
    CheckOptions {
        seeds_per_axis: 10,
        ..CheckOptions::default()
    }
}

/// Fig. 3f: two obstacles (radius 4, STD 5; robot radius 3, STD 4; world
/// 45; Δ = 0.1) at (0, ±13.5). Their Δ-regions (radius 12.83) leave a
/// channel only 1.35 wide between them; start (−25, 0), target (25, 0).
fn close_pair(k: f64) -> Scene<2> {
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([0.0, 13.5], 4.0, 5.0),
            obstacle([0.0, -13.5], 4.0, 5.0),
        ],
        target: Vector2::new(25.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k,
    }
}

/// The scene of tests/planner.rs (positions documented there).
fn paper_scene() -> Scene<2> {
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([10.0, 8.0], 4.0, 6.0),
            obstacle([-2.0, -20.0], 4.0, 5.0),
            obstacle([-14.0, 6.0], 2.0, 4.0),
        ],
        target: Vector2::new(28.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    }
}

/// With k = 2 the close pair has one spurious minimum behind the channel
/// (on the axis y = 0 by symmetry, to 1e-6, at x ≈ −12.9); the check says
/// NotGuaranteed with a complete Morse count (1 − 2 binding obstacles =
/// −1: target + spurious minimum − 3 saddles); the search finds k = 6 with
/// k = 5 failing, and re-checking the scene at k = 6 gives Guaranteed. The
/// planner from the start stops at that minimum (CriticalPoint, within
/// 1e-3) at k = 2 and reaches the target at k = 6.
#[test]
fn close_obstacles_with_small_k_have_a_spurious_minimum() {
    let start = Vector2::new(-25.0, 0.0);
    let report = check_convergence(&close_pair(2.0), &start, &options()).expect("valid scene");
    assert_eq!(report.verdict, Verdict::NotGuaranteed);
    let certificate = report.certificate.as_ref().expect("admissible");
    let minima: Vec<_> = certificate.spurious_minima().collect();
    assert_eq!(minima.len(), 1, "{:?}", certificate.critical_points);
    let minimum = minima[0].position;
    assert!(
        minimum.y.abs() < 1e-6 && minimum.x > -20.0 && minimum.x < -5.0,
        "minimum at {:?}",
        minimum.as_slice()
    );
    assert!(
        certificate.is_complete(),
        "Morse sum {} vs {}",
        certificate.morse_sum,
        certificate.expected_morse_sum
    );
    assert_eq!(certificate.saddles().count(), 3);
    assert_eq!(report.smallest_certified_k, Some(6.0));
    assert!(
        report
            .k_search
            .iter()
            .any(|t| t.k == 5.0 && !t.passes && t.spurious_minima == 1)
    );

    let certified = check_convergence(&close_pair(6.0), &start, &options()).expect("valid scene");
    assert_eq!(certified.verdict, Verdict::Guaranteed);
    let c = certified.certificate.as_ref().expect("admissible");
    assert_eq!(c.spurious_minima().count(), 0);
    assert!(c.is_complete());
    assert!(certified.k_search.is_empty() && certified.smallest_certified_k.is_none());

    let stuck = plan(
        &PnfField::new(&close_pair(2.0)).expect("valid"),
        &start,
        &PlannerOptions::default(),
    )
    .expect("ok");
    assert_eq!(stuck.stop, StopReason::CriticalPoint);
    let end = stuck.points[stuck.points.len() - 1];
    assert!(
        (end - minimum).norm() < 1e-3,
        "stopped at {:?}, minimum at {:?}",
        end.as_slice(),
        minimum.as_slice()
    );
    let solved = plan(
        &PnfField::new(&close_pair(6.0)).expect("valid"),
        &start,
        &PlannerOptions::default(),
    )
    .expect("ok");
    assert_eq!(solved.stop, StopReason::Reached);
}

/// Inadmissible scenes name the failed condition: a target inside
/// obstacle 0's Δ-region (8.5 from its centre, region radius 12.83);
/// overlapping regions (centres 20 apart < 2·12.83); a region reaching
/// the free-world boundary (|q_i| + 12.83 > 36.67); a start outside the
/// free world. No bound or certificate is produced then.
#[test]
fn inadmissible_scenes_are_reported() {
    let start = Vector2::new(-25.0, 0.0);
    let mut scene = close_pair(5.0);
    scene.target = Vector2::new(0.0, 5.0);
    let report = check_convergence(&scene, &start, &options()).expect("valid scene");
    assert_eq!(report.verdict, Verdict::Inadmissible);
    assert_eq!(
        report.admissibility.issues,
        vec![AdmissibilityIssue::TargetInRegion { obstacle: 0 }]
    );
    assert!(report.paper_bound.is_none() && report.certificate.is_none());
    let radius = report.admissibility.region_radii[0].expect("binds");
    assert!((radius - 12.83).abs() < 0.01, "region radius {radius}");

    let mut scene = close_pair(5.0);
    scene.obstacles[0].mean = Vector2::new(0.0, 10.0);
    scene.obstacles[1].mean = Vector2::new(0.0, -10.0);
    scene.obstacles.push(obstacle([30.0, 0.0], 4.0, 5.0));
    let report =
        check_convergence(&scene, &Vector2::new(-40.0, 0.0), &options()).expect("valid scene");
    assert_eq!(report.verdict, Verdict::Inadmissible);
    let issues = &report.admissibility.issues;
    assert!(
        issues.contains(&AdmissibilityIssue::RegionsOverlap {
            first: 0,
            second: 1
        }),
        "{issues:?}"
    );
    assert!(
        issues.contains(&AdmissibilityIssue::RegionTouchesBoundary { obstacle: 2 }),
        "{issues:?}"
    );
    assert!(
        issues.contains(&AdmissibilityIssue::StartOutsideWorld),
        "{issues:?}"
    );
    assert!(
        issues.contains(&AdmissibilityIssue::TargetInRegion { obstacle: 2 }),
        "{issues:?}"
    );
}

/// The paper-like 2-D scene at k = 5 is Guaranteed: every seed's flow
/// reaches the target and the only other critical points are one saddle
/// per obstacle (Morse sum 1 − 3 = −2). The paper bound is Eq. N epsilon
/// recomputed here from its definition (to 1e-12 relative), with ε no
/// larger than the smallest β_i at the target.
#[test]
fn paper_scene_is_guaranteed_and_the_paper_bound_follows_its_formula() {
    let scene = paper_scene();
    let report =
        check_convergence(&scene, &Vector2::new(-28.0, 0.0), &options()).expect("valid scene");
    assert_eq!(report.verdict, Verdict::Guaranteed);
    let c = report.certificate.as_ref().expect("admissible");
    assert_eq!(c.seeds_reaching_target, c.seeds);
    assert_eq!(c.critical_points.len(), 3);
    assert!(
        c.critical_points
            .iter()
            .all(|p| p.kind == CriticalKind::Saddle { index: 1 })
    );
    assert_eq!((c.morse_sum, c.expected_morse_sum), (-2, -2));

    let bound = report.paper_bound.as_ref().expect("admissible");
    let field = PnfField::new(&scene).expect("valid");
    let betas = field.betas(&scene.target).expect("valid");
    assert!(bound.epsilon > 0.0 && betas.iter().all(|b| bound.epsilon <= *b));
    let lemma = |s2: f64| (-0.5f64).exp() / ((2.0 * std::f64::consts::PI).sqrt() * s2);
    let sum = lemma(16.0) + lemma(16.0 + 36.0) + lemma(16.0 + 25.0) + lemma(16.0 + 16.0);
    let expected = (45.0 + 28.0) * sum / (2.0 * bound.epsilon);
    assert!(
        (bound.n_epsilon - expected).abs() <= 1e-12 * expected,
        "{} vs {expected}",
        bound.n_epsilon
    );
    assert_eq!(paper_bound(&field, bound.epsilon), *bound);
}

/// The 3-D scene at k = 5 is Guaranteed with one index-2 saddle per
/// obstacle (free set = ball minus 3 balls, Euler characteristic 1 + 3 = 4).
#[test]
fn paper_scene_is_guaranteed_in_3d() {
    let scene = Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([10.0, 8.0, 0.0], 4.0, 6.0),
            obstacle([-2.0, -20.0, 5.0], 4.0, 5.0),
            obstacle([-14.0, 6.0, -3.0], 2.0, 4.0),
        ],
        target: Vector3::new(28.0, 0.0, 0.0),
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        k: 5.0,
    };
    let options = CheckOptions {
        seeds_per_axis: 6,
        ..CheckOptions::default()
    };
    let report =
        check_convergence(&scene, &Vector3::new(-28.0, 0.0, 0.0), &options).expect("valid scene");
    assert_eq!(report.verdict, Verdict::Guaranteed);
    let c = report.certificate.as_ref().expect("admissible");
    assert_eq!((c.morse_sum, c.expected_morse_sum), (4, 4));
    assert_eq!(
        c.saddles()
            .filter(|p| p.kind == CriticalKind::Saddle { index: 2 })
            .count(),
        3
    );
}

/// Two runs with the same options give identical reports (no hidden
/// randomness or iteration-order dependence); another jitter seed still
/// finds the same spurious minimum (to 1e-6).
#[test]
fn the_check_is_deterministic() {
    let start = Vector2::new(-25.0, 0.0);
    let first = check_convergence(&close_pair(2.0), &start, &options()).expect("valid scene");
    let second = check_convergence(&close_pair(2.0), &start, &options()).expect("valid scene");
    assert_eq!(first, second);
    let other = CheckOptions {
        seed: 99,
        ..options()
    };
    let third = check_convergence(&close_pair(2.0), &start, &other).expect("valid scene");
    let a = first
        .certificate
        .as_ref()
        .expect("admissible")
        .spurious_minima()
        .next()
        .expect("one")
        .position;
    let b = third
        .certificate
        .as_ref()
        .expect("admissible")
        .spurious_minima()
        .next()
        .expect("one")
        .position;
    assert!((a - b).norm() < 1e-6);
}

/// The scene of `scenarios/paper-fig3f-auto.toml` as the simulator builds
/// it from the prior beliefs: obstacles (radius 4, STD 5) at (0, ±10.5),
/// robot radius 3 and STD 4, world 45, target (30, 0), confidence 0.6.
fn fig3f_auto(k: f64) -> Scene<2> {
    Scene {
        world_radius: 45.0,
        robot: Robot {
            radius: 3.0,
            std: 4.0,
        },
        obstacles: vec![
            obstacle([0.0, 10.5], 4.0, 5.0),
            obstacle([0.0, -10.5], 4.0, 5.0),
        ],
        target: Vector2::new(30.0, 0.0),
        threshold: Threshold::Confidence(0.6),
        obstacle_thresholds: None,
        covariances: None,
        k,
    }
}

/// `search_k` on the Fig. 3f-auto scene with the default options (what
/// `k = "auto"` runs) gives k = 9: k = 1, 2, 4, 8 fail with one spurious
/// minimum each, 16 passes, and the bisection tries 12, 10 and 9 (all
/// pass). The scene's own k does not matter; the report is exactly
/// `check_convergence` at k = 9 (Guaranteed, no search), and
/// `check_convergence` at k = 1 proposes the same k.
#[test]
fn search_k_finds_nine_on_the_fig3f_auto_scene() {
    let start = Vector2::new(-30.0, 0.0);
    let options = CheckOptions::default();
    let search = search_k(&fig3f_auto(2.0), &start, &options).expect("valid scene");
    assert_eq!(search.k, Some(9.0));
    let tried: Vec<(f64, bool, usize)> = search
        .trials
        .iter()
        .map(|t| (t.k, t.passes, t.spurious_minima))
        .collect();
    assert_eq!(
        tried,
        vec![
            (1.0, false, 1),
            (2.0, false, 1),
            (4.0, false, 1),
            (8.0, false, 1),
            (16.0, true, 0),
            (12.0, true, 0),
            (10.0, true, 0),
            (9.0, true, 0),
        ]
    );
    assert_eq!(search.report.verdict, Verdict::Guaranteed);
    let at_nine = check_convergence(&fig3f_auto(9.0), &start, &options).expect("valid scene");
    assert_eq!(search.report, at_nine);
    let at_one =
        check_convergence(&fig3f_auto(K_SEARCH_START), &start, &options).expect("valid scene");
    assert_eq!(at_one.verdict, Verdict::NotGuaranteed);
    assert_eq!(at_one.smallest_certified_k, search.k);
    assert_eq!(at_one.k_search[..], search.trials[1..]);
    let other_k = search_k(&fig3f_auto(7.5), &start, &options).expect("valid scene");
    assert_eq!(other_k, search);
}

/// A single obstacle beside the straight path (radius 3, STD 2 at (5, 20),
/// Δ = 0.1) is certified at k = 1, the first trial: the target and one
/// saddle (Morse sum 1 − 1 = 0), and the report is `check_convergence` at
/// k = 1.
#[test]
fn search_k_certifies_k_one_when_it_passes() {
    let scene = Scene {
        obstacles: vec![obstacle([5.0, 20.0], 3.0, 2.0)],
        threshold: Threshold::MaxCollisionProbability(0.1),
        obstacle_thresholds: None,
        covariances: None,
        ..fig3f_auto(6.0)
    };
    let start = Vector2::new(-30.0, 0.0);
    let search = search_k(&scene, &start, &options()).expect("valid scene");
    assert_eq!(search.k, Some(1.0));
    assert_eq!(search.trials.len(), 1);
    assert!(search.trials[0].passes && search.trials[0].k == 1.0);
    let c = search.report.certificate.as_ref().expect("admissible");
    assert_eq!((c.morse_sum, c.expected_morse_sum), (0, 0));
    assert_eq!(c.saddles().count(), 1);
    let at_one = check_convergence(&scene.with_k(1.0), &start, &options()).expect("valid scene");
    assert_eq!(search.report, at_one);
}

/// No k: an inadmissible scene (target inside a Δ-region) gives no trials
/// and the Inadmissible report; a search capped below the needed k
/// (`max_k = 4` on the close pair, which needs 6) gives the NotGuaranteed
/// report at k = 1 with its trials 1, 2, 4.
#[test]
fn search_k_reports_when_no_k_is_certified() {
    let start = Vector2::new(-25.0, 0.0);
    let mut scene = close_pair(5.0);
    scene.target = Vector2::new(0.0, 5.0);
    let search = search_k(&scene, &start, &options()).expect("valid scene");
    assert_eq!(search.k, None);
    assert!(search.trials.is_empty());
    assert_eq!(search.report.verdict, Verdict::Inadmissible);

    let capped = CheckOptions {
        max_k: 4.0,
        ..options()
    };
    let search = search_k(&close_pair(2.0), &start, &capped).expect("valid scene");
    assert_eq!(search.k, None);
    assert_eq!(
        search.trials.iter().map(|t| t.k).collect::<Vec<_>>(),
        vec![1.0, 2.0, 4.0]
    );
    assert!(search.trials.iter().all(|t| !t.passes));
    assert_eq!(search.report.verdict, Verdict::NotGuaranteed);
    assert_eq!(
        search.report,
        check_convergence(&close_pair(1.0), &start, &capped).expect("valid scene")
    );
}

/// Guards the verdict's consistency with the paper bound (docs/math.md
/// §6.2): at k = 10⁶ the paper scene meets N(ε) (≈ 3e3 here) but the
/// certificate cannot resolve the critical points (they sit within about
/// |q − q_d|/(2k) ≈ 3e-5 of the Δ-boundaries) and does not pass. The
/// verdict must be Guaranteed on the bound (before: NotGuaranteed with 0
/// critical points), with `paper_bound_holds`; at the paper's k = 5, below
/// the bound, the certificate alone decides, as before. The k search
/// counts certificates only.
#[test]
fn huge_k_meeting_the_paper_bound_is_guaranteed_by_it() {
    let scene = Scene {
        k: 1e6,
        ..paper_scene()
    };
    let start = Vector2::new(-28.0, 0.0);
    let report = check_convergence(&scene, &start, &options()).expect("valid scene");
    let bound = report.paper_bound.as_ref().expect("admissible");
    assert!(bound.n_epsilon < 1e6, "N(ε) = {}", bound.n_epsilon);
    assert!(report.paper_bound_holds);
    let certificate = report.certificate.as_ref().expect("admissible");
    assert!(!certificate.passes());
    assert_eq!(certificate.spurious_minima().count(), 0);
    assert_eq!(report.verdict, Verdict::Guaranteed);
    assert_eq!(report.smallest_certified_k, None);

    let small = check_convergence(&paper_scene(), &start, &options()).expect("valid scene");
    assert!(!small.paper_bound_holds);
    assert_eq!(small.verdict, Verdict::Guaranteed);
    assert!(small.certificate.as_ref().expect("admissible").passes());
}
