//! Monte-Carlo studies (`pnf_sim::trials`): seeds depend on (S, index)
//! only, results do not depend on the thread count, the union of shards is
//! the unsharded study, merges refuse parts of different studies, the
//! shared field cache changes nothing, summaries count correctly, and a
//! streamed study buffers at most its window of rows.

use std::path::PathBuf;

use pnf_sim::trials::{
    ControllerSummary, MergeSource, Moments, Shard, Study, StudyEnd, StudyInfo, StudyOptions,
    StudySink, TrialRow, TrialsError, merge_streams, run_study, stream_study, trial_seed,
};
use pnf_sim::{ControllerKind, Scenario, run_scenario};

/// A small, fast scene with sampled truth and large uncertainty, so that
/// some trials touch an obstacle.
fn scene() -> Scenario {
    Scenario::from_toml_str(
        r#"
        dimension = 2
        world_radius = 30.0
        target = [12.0, 0.0]
        [robot]
        radius = 2.0
        mean = [-12.0, 0.0]
        std = 2.0
        speed_limit = 10.0
        [[obstacles]]
        radius = 3.0
        mean = [0.0, 1.0]
        std = 2.0
        [controller]
        k = 4
        max_collision_probability = 0.2
        [simulation]
        time_step = 0.05
        time_limit = 20.0
        "#,
        "inline-trials.toml",
    )
    .expect("valid scenario")
}

fn both() -> Vec<ControllerKind> {
    vec![ControllerKind::Pnf, ControllerKind::Nf]
}

fn study(scenario: &Scenario, jobs: usize, shard: Option<Shard>) -> Study {
    let mut options = StudyOptions::new(12, 42, both());
    options.jobs = jobs;
    options.shard = shard;
    run_study(scenario, &options, &Default::default()).expect("study runs")
}

// Guards the documented seed derivation SplitMix64(S ⊕ i·golden) and the
// row order (trial index, then controller order, same seed per trial).
#[test]
fn seeds_and_row_order() {
    // SplitMix64(0) is the published first output of SplitMix64 seeded 0.
    assert_eq!(trial_seed(0, 0), 0xe220_a839_7b1d_cdaf);
    let study = study(&scene(), 1, None);
    assert_eq!(study.rows.len(), 24);
    assert!(study.complete);
    for (position, row) in study.rows.iter().enumerate() {
        assert_eq!(row.index, position as u64 / 2);
        assert_eq!(row.seed, trial_seed(42, row.index));
        assert_eq!(row.controller, both()[position % 2]);
    }
}

// Guards --jobs determinism: one thread and two threads give identical rows.
#[test]
fn results_do_not_depend_on_jobs() {
    let scenario = scene();
    assert_eq!(study(&scenario, 1, None), study(&scenario, 2, None));
}

// Guards sharding: shards 0/3, 1/3, 2/3 hold the indices ≡ i (mod 3), and
// their merge (in any order) equals the unsharded study.
#[test]
fn shard_union_equals_unsharded() {
    let scenario = scene();
    let whole = study(&scenario, 2, None);
    let mut parts = Vec::new();
    for index in [2, 0, 1] {
        let part = study(&scenario, 1, Some(Shard { index, count: 3 }));
        assert!(part.rows.iter().all(|r| r.index % 3 == index));
        assert_eq!(part.rows.len(), 8);
        parts.push(part);
    }
    let merged = Study::merge(parts.clone()).expect("shards merge");
    assert_eq!(merged, whole);
    assert_eq!(
        merged.summaries().expect("summary"),
        whole.summaries().expect("summary")
    );

    // A missing shard: merged but incomplete.
    let partial = Study::merge(parts[..2].to_vec()).expect("merge");
    assert!(!partial.complete);
    // A repeated shard is refused.
    let twice = Study::merge(vec![parts[0].clone(), parts[0].clone()]);
    assert!(matches!(twice, Err(TrialsError::Duplicate { .. })));
}

// Guards merge validation: parts of different studies are refused with
// the differing field named.
#[test]
fn merge_refuses_different_studies() {
    let scenario = scene();
    let a = study(&scenario, 1, Some(Shard { index: 0, count: 2 }));
    let mut b = study(&scenario, 1, Some(Shard { index: 1, count: 2 }));
    b.seed = 43;
    let error = Study::merge(vec![a.clone(), b]).expect_err("different seed");
    assert!(matches!(error, TrialsError::Mismatch { field: "seed", .. }));
    let mut c = study(&scenario, 1, Some(Shard { index: 1, count: 2 }));
    c.fingerprint = "0x0".to_string();
    let error = Study::merge(vec![a.clone(), c]).expect_err("different scenario");
    assert!(error.to_string().contains("scenario differs"), "{error}");
    let mut d = study(&scenario, 1, Some(Shard { index: 1, count: 2 }));
    d.controllers = vec![ControllerKind::Pnf];
    let error = Study::merge(vec![a, d]).expect_err("different controllers");
    assert!(matches!(
        error,
        TrialsError::Mismatch {
            field: "controllers",
            ..
        }
    ));
}

// Guards the shared field cache and reproducibility: each study row equals
// a stand-alone `run_scenario` with the row's seed and controller (the
// Table 1 scene: confidence mode, Kalman robot, where the cache is used).
#[test]
fn study_rows_match_single_runs() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper-table1.toml");
    let scenario = Scenario::from_file(path).expect("bundled scenario");
    let options = StudyOptions::new(2, 5, both());
    let study = run_study(&scenario, &options, &Default::default()).expect("study");
    for row in &study.rows {
        let outcome = run_scenario(&scenario, row.seed, Some(row.controller)).expect("run");
        assert_eq!(row.digest, outcome.digest);
        assert_eq!(row.path_length, outcome.path_length);
        assert_eq!(row.contacts, outcome.contacts);
    }
}

// Guards the summary arithmetic: counts, rates, the Clopper–Pearson
// interval around the failure rate and the path-length mean.
#[test]
fn summary_counts() {
    let study = study(&scene(), 2, None);
    let summaries = study.summaries().expect("summary");
    assert_eq!(summaries.len(), 2);
    for summary in &summaries {
        let rows: Vec<_> = study
            .rows
            .iter()
            .filter(|r| r.controller == summary.controller)
            .collect();
        let failures = rows.iter().filter(|r| r.contacts > 0).count() as u64;
        let reached = rows.iter().filter(|r| r.reached).count() as u64;
        assert_eq!(summary.trials, 12);
        assert_eq!(summary.failures, failures);
        assert_eq!(summary.reached, reached);
        assert!((summary.failure_rate - failures as f64 / 12.0).abs() < 1e-15);
        assert!(summary.failure_ci_lower <= summary.failure_rate);
        assert!(summary.failure_rate <= summary.failure_ci_upper);
        let mean = rows.iter().map(|r| r.path_length).sum::<f64>() / 12.0;
        let measured = summary.path_length.expect("lengths").mean;
        assert!((measured - mean).abs() < 1e-9 * mean);
        assert_eq!(summary.terminations.values().sum::<u64>(), 12);
    }
    // Exact interval for 0 of 12: [0, 1 − 0.025^(1/12)]. Twelve rows
    // without contact are made from the first row (the study itself need
    // not have twelve), so this always asserts.
    let clean: Vec<_> = (0..12)
        .map(|index| {
            let mut row = study.rows[0].clone();
            row.index = index;
            row.contacts = 0;
            row
        })
        .collect();
    let zero = ControllerSummary::of(ControllerKind::Pnf, &clean.iter().collect::<Vec<_>>())
        .expect("summary");
    assert_eq!(zero.trials, 12);
    assert_eq!(zero.failures, 0);
    let upper = 1.0 - 0.025f64.powf(1.0 / 12.0);
    assert!((zero.failure_ci_upper - upper).abs() < 1e-9);
    assert_eq!(zero.failure_ci_lower, 0.0);
}

// Guards option validation and shard parsing.
#[test]
fn invalid_options_and_shards() {
    assert_eq!(
        Shard::parse("1/4").expect("valid"),
        Shard { index: 1, count: 4 }
    );
    for bad in ["4/4", "1", "a/2", "0/0", "-1/2"] {
        assert!(Shard::parse(bad).is_err(), "{bad}");
    }
    let scenario = scene();
    let zero = StudyOptions::new(0, 1, both());
    assert!(run_study(&scenario, &zero, &Default::default()).is_err());
    let twice = StudyOptions::new(1, 1, vec![ControllerKind::Nf, ControllerKind::Nf]);
    assert!(run_study(&scenario, &twice, &Default::default()).is_err());
}

// Guards `check_expectations`: single-run rows (digest included) and
// per-controller `[expect.trials]` rows with expected/measured/passed, and
// a failing bound reported as a failed row (not an error).
#[test]
fn check_expectations_covers_runs_and_studies() {
    let base = scene();
    let digest = run_scenario(&base, base.seed(), None)
        .expect("run")
        .digest
        .to_string();
    let text = format!(
        r#"
        dimension = 2
        world_radius = 30.0
        target = [12.0, 0.0]
        [robot]
        radius = 2.0
        mean = [-12.0, 0.0]
        std = 2.0
        speed_limit = 10.0
        [[obstacles]]
        radius = 3.0
        mean = [0.0, 1.0]
        std = 2.0
        [controller]
        k = 4
        max_collision_probability = 0.2
        [simulation]
        time_step = 0.05
        time_limit = 20.0
        [expect]
        max_contacts = 100
        digest = "{digest}"
        [expect.trials]
        trials = 6
        controllers = ["pnf", "nf"]
        failure_rate_max = 1.0
        reached_rate_min = 0.0
        path_length_mean = [1000.0, 2000.0]
        "#
    );
    let scenario = Scenario::from_toml_str(&text, "expect.toml").expect("valid");
    let rows = pnf_sim::check_expectations(&scenario).expect("checks run");
    let names: Vec<&str> = rows.iter().map(|r| r.check.as_str()).collect();
    assert_eq!(
        names,
        [
            "expect.max_contacts",
            "expect.digest",
            "expect.trials.failure_rate_max[pnf]",
            "expect.trials.reached_rate_min[pnf]",
            "expect.trials.path_length_mean[pnf]",
            "expect.trials.failure_rate_max[nf]",
            "expect.trials.reached_rate_min[nf]",
            "expect.trials.path_length_mean[nf]",
        ]
    );
    assert!(rows[1].passed && rows[1].expected == digest && rows[1].measured == digest);
    for row in &rows {
        let should_pass = !row.check.contains("path_length_mean");
        assert_eq!(row.passed, should_pass, "{row:?}");
    }
    assert_eq!(rows[4].expected, "in [1000, 2000]");
    let measured: f64 = rows[4].measured.parse().expect("a number");
    assert!((20.0..40.0).contains(&measured), "{measured}");
}

// Guards `[expect.trials]` validation: errors name file, field and value.
#[test]
fn expect_trials_validation_errors() {
    let base = r#"
        dimension = 2
        world_radius = 30.0
        target = [12.0, 0.0]
        [robot]
        radius = 2.0
        mean = [-12.0, 0.0]
        std = 2.0
        speed_limit = 10.0
        [controller]
        k = 4
        max_collision_probability = 0.2
        [expect.trials]
    "#;
    let cases = [
        (
            "trials = 0",
            "t.toml: expect.trials.trials: must be between 1 and 100000, got 0",
        ),
        (
            "trials = 5\nfailure_rate_max = 1.5",
            "t.toml: expect.trials.failure_rate_max: must lie in [0, 1], got 1.5",
        ),
        (
            "trials = 5\ncontrollers = [\"pnf\", \"rrt\"]",
            "expect.trials.controllers[1]",
        ),
        (
            "trials = 5\npath_length_mean = [5.0, 1.0]",
            "t.toml: expect.trials.path_length_mean: must be [min, max] with 0 <= min <= max, got [5, 1]",
        ),
        (
            "trials = 5\ncontroller = \"nf\"\ncontrollers = [\"nf\"]",
            "expect.trials.controllers",
        ),
    ];
    for (extra, message) in cases {
        let text = format!("{base}{extra}\n");
        let error = Scenario::from_toml_str(&text, "t.toml").expect_err(extra);
        assert!(error.to_string().contains(message), "{error} ∌ {message}");
    }
}

/// A sink that keeps only the (index, controller) order of the rows it was
/// handed.
#[derive(Default)]
struct Order {
    began: bool,
    keys: Vec<(u64, ControllerKind)>,
}

impl StudySink for Order {
    type Error = TrialsError;
    fn begin(&mut self, _: &StudyInfo) -> Result<(), TrialsError> {
        self.began = true;
        Ok(())
    }
    fn row(&mut self, row: &TrialRow) -> Result<(), TrialsError> {
        assert!(self.began, "a row before begin");
        self.keys.push((row.index, row.controller));
        Ok(())
    }
}

fn streamed(trials: u64, jobs: usize, window: usize) -> (StudyEnd, Order) {
    let mut options = StudyOptions::new(trials, 42, both());
    options.jobs = jobs;
    options.window = window;
    let mut sink = Order::default();
    let end = stream_study(&scene(), &options, &Default::default(), &mut sink).expect("study");
    (end, sink)
}

// Guards the memory bound of a streamed study: the rows waiting in the
// reorder buffer never exceed the window, for 10 or 60 trials alike (the
// buffer does not grow with the trial count), rows reach the sink in study
// order, and the summaries equal the collected study's bit for bit for any
// jobs and window.
#[test]
fn streamed_study_is_bounded_and_ordered() {
    let whole = study(&scene(), 2, None);
    let expected = whole.summaries().expect("summary");
    for (trials, jobs, window) in [(10, 2, 3), (60, 2, 3), (60, 1, 1), (12, 2, 0)] {
        let (end, sink) = streamed(trials, jobs, window);
        assert!(end.complete);
        assert_eq!(end.runs, 2 * trials);
        let limit = if window == 0 { 64 } else { window };
        assert!(
            end.peak_buffered <= limit,
            "{} rows buffered with a window of {limit}",
            end.peak_buffered
        );
        let order: Vec<_> = (0..trials)
            .flat_map(|i| both().into_iter().map(move |c| (i, c)))
            .collect();
        assert_eq!(sink.keys, order);
        if trials == 12 {
            assert_eq!(end.summaries, expected);
        }
    }
    // The bound is on the window, not on the trials: 60 trials buffered
    // no more than 10 did.
    assert!(streamed(60, 2, 3).0.peak_buffered <= 3);
}

// Guards the streaming moments: the mean is bit-identical to the two-pass
// summary's compensated mean, min and max identical, and Welford's
// standard deviation within 1e-14 of the two-pass value.
#[test]
fn moments_match_the_two_pass_summary() {
    let values: Vec<f64> = (0..1000)
        .map(|i| 40.0 + ((i * 7919) % 1000) as f64 * 1e-3 + 1e-9 * i as f64)
        .collect();
    let mut moments = Moments::default();
    values.iter().for_each(|&x| moments.add(x));
    let streamed = moments.stats().expect("values");
    let two_pass = pnf_core::stats::Summary::of(&values).expect("values");
    assert_eq!(streamed.count, 1000);
    assert_eq!(streamed.mean.to_bits(), two_pass.mean.to_bits());
    assert_eq!((streamed.min, streamed.max), (two_pass.min, two_pass.max));
    let (a, b) = (streamed.std.expect("std"), two_pass.std.expect("std"));
    assert!((a - b).abs() <= 1e-14 * b, "{a} vs {b}");
    assert!(Moments::default().stats().is_none());
}

// Guards the streaming merge: parts whose rows are out of study order are
// refused (naming the part), and a merge's summaries equal the unsharded
// study's bit for bit (the k-way merge feeds them the same sequence).
#[test]
fn streaming_merge_checks_order() {
    let scenario = scene();
    let whole = study(&scenario, 2, None);
    let parts: Vec<Study> = (0..2)
        .map(|index| study(&scenario, 1, Some(Shard { index, count: 2 })))
        .collect();
    let sources = |parts: &[Study]| -> Vec<MergeSource<_>> {
        parts
            .iter()
            .map(|p| MergeSource {
                info: p.info(),
                complete: p.complete,
                rows: p.rows.clone().into_iter().map(Ok),
            })
            .collect()
    };
    let mut sink = Order::default();
    let end = merge_streams(sources(&parts), &mut sink).expect("merge");
    assert!(end.complete);
    assert_eq!(end.summaries, whole.summaries().expect("summary"));
    assert_eq!(sink.keys.len(), 24);
    let mut shuffled = parts.clone();
    shuffled[1].rows.swap(0, 2);
    let error = merge_streams(sources(&shuffled), &mut Order::default()).expect_err("unordered");
    assert!(
        matches!(error, TrialsError::Unordered { part: 1, .. }),
        "{error}"
    );
}

// Guards the library's cancellation path: a flag raised (here by the
// progress hook after the 5th run) stops claiming runs at once — the study
// ends incomplete after at most the runs already claimed (5 + the window),
// not after walking the remaining 1995 positions — and what was handed on
// is in study order from trial 0.
#[test]
fn interruption_stops_claiming_runs() {
    use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
    let flag = AtomicBool::new(false);
    let done = AtomicU64::new(0);
    let progress = |_: &TrialRow| {
        if done.fetch_add(1, Ordering::SeqCst) + 1 == 5 {
            flag.store(true, Ordering::SeqCst);
        }
    };
    let hooks = pnf_sim::trials::StudyHooks {
        progress: Some(&progress),
        interrupted: Some(&flag),
    };
    let mut options = StudyOptions::new(1000, 42, both());
    options.jobs = 2;
    options.window = 4;
    let mut sink = Order::default();
    let end = stream_study(&scene(), &options, &hooks, &mut sink).expect("study");
    assert!(!end.complete);
    assert!((5..=5 + 4).contains(&end.runs), "{} runs", end.runs);
    assert_eq!(sink.keys.len() as u64, end.runs);
    assert_eq!(sink.keys[0], (0, ControllerKind::Pnf));
    assert_eq!(
        end.summaries.iter().map(|s| s.trials).sum::<u64>(),
        end.runs
    );
    // Raised before the study: nothing runs.
    let end = stream_study(&scene(), &options, &hooks, &mut Order::default()).expect("study");
    assert_eq!((end.runs, end.complete), (0, false));
}
