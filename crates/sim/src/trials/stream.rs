//! Running a study in bounded memory: `jobs − 1` worker threads and the
//! calling thread claim runs in study order, at most a window ahead of the
//! oldest run not yet handed on; a reorder buffer hands finished runs to a
//! [`StudySink`] in study order (trial index, then controller order) on
//! the calling thread, which runs trials itself while the oldest is not
//! finished, and the summaries are accumulated as rows pass
//! ([`SummaryBuilder`]).
//!
//! Memory: the window's rows (≤ `window` of them) and a few counters per
//! controller, whatever the trial count. Determinism: the sink sees the
//! same rows in the same order for any `jobs` or `window`; a failing run
//! is reported when the hand-on reaches it (the lowest failing position),
//! after every row before it was handed on.

use std::collections::VecDeque;
use std::sync::atomic::Ordering;
use std::sync::{Condvar, Mutex, MutexGuard, PoisonError};

use super::{
    ControllerLevel, ControllerSummary, DEFAULT_WINDOW_PER_JOB, StudyHooks, StudyInfo,
    StudyOptions, SummaryBuilder, TrialRow, TrialsError, scenario_fingerprint, threshold_label,
    trial_seed,
};
use crate::controller::FieldCache;
use crate::scenario::{ControllerKind, Scenario, ScenarioVisitor, TypedScenario};
use crate::simulation::{Prepared, Simulation, resolve_k};

/// Where a streamed study's rows go.
pub trait StudySink {
    /// The sink's error; a study's own errors convert into it.
    type Error: From<TrialsError>;
    /// Called once, before the first row, when the study's parameters
    /// (resolved `k`, levels, predictions) are known.
    fn begin(&mut self, info: &StudyInfo) -> Result<(), Self::Error>;
    /// Called for every finished run, in study order, on the thread that
    /// called [`stream_study`].
    fn row(&mut self, row: &TrialRow) -> Result<(), Self::Error>;
}

/// A sink that keeps nothing (for callers that need only the summaries).
#[derive(Debug, Clone, Copy, Default)]
pub struct SummariesOnly;

impl StudySink for SummariesOnly {
    type Error = TrialsError;
    fn begin(&mut self, _: &StudyInfo) -> Result<(), TrialsError> {
        Ok(())
    }
    fn row(&mut self, _: &TrialRow) -> Result<(), TrialsError> {
        Ok(())
    }
}

/// How a streamed study ended.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyEnd {
    /// The study's parameters (as given to [`StudySink::begin`]).
    pub info: StudyInfo,
    /// Whether every run finished (false after an interruption).
    pub complete: bool,
    /// Runs handed on.
    pub runs: u64,
    /// The per-controller summaries of the rows handed on.
    pub summaries: Vec<ControllerSummary>,
    /// The most finished runs that waited in the reorder buffer at once
    /// (at most the window; it does not grow with the trial count).
    pub peak_buffered: usize,
}

/// Runs the study `options` of `scenario`, handing every finished run to
/// `sink` in study order as it becomes the oldest one; see the module
/// documentation.
pub fn stream_study<S: StudySink>(
    scenario: &Scenario,
    options: &StudyOptions,
    hooks: &StudyHooks<'_>,
    sink: &mut S,
) -> Result<StudyEnd, S::Error> {
    options.validate()?;
    let k = resolve_k(scenario).map_err(|source| TrialsError::Trial {
        index: 0,
        seed: options.seed,
        controller: "k = auto".to_string(),
        source: Box::new(source),
    })?;
    let jobs = if options.jobs == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        options.jobs
    };
    let window = if options.window == 0 {
        DEFAULT_WINDOW_PER_JOB.saturating_mul(jobs)
    } else {
        options.window
    };
    scenario.visit(StreamRuns {
        scenario,
        options,
        k,
        jobs,
        window,
        hooks,
        sink,
    })
}

/// The runs of one study at the scenario's dimension.
struct StreamRuns<'a, S> {
    scenario: &'a Scenario,
    options: &'a StudyOptions,
    k: f64,
    jobs: usize,
    window: usize,
    hooks: &'a StudyHooks<'a>,
    sink: &'a mut S,
}

/// A claimed run's result.
enum Slot {
    Row(TrialRow),
    /// Not run: the study was interrupted before it started.
    Skipped,
    Failed(TrialsError),
}

/// The shared state of workers and hand-on.
struct Window {
    /// Position (in study order) of the oldest run not yet handed on.
    base: u64,
    /// Next position to claim.
    next: u64,
    /// One entry per claimed position from `base`: `None` while it runs.
    slots: VecDeque<Option<Slot>>,
    /// Finished runs waiting in `slots`, and their most at once.
    filled: usize,
    peak: usize,
    /// Set when the hand-on stops early (error) or a worker panicked.
    stop: bool,
    panicked: bool,
}

fn lock(state: &Mutex<Window>) -> MutexGuard<'_, Window> {
    state.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Marks the window stopped if a worker unwinds, so the hand-on does not
/// wait for a slot that will never be filled.
struct PanicGuard<'a>(&'a Mutex<Window>, &'a Condvar);

impl Drop for PanicGuard<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let mut state = lock(self.0);
            state.stop = true;
            state.panicked = true;
            self.1.notify_all();
        }
    }
}

impl<S: StudySink> ScenarioVisitor for StreamRuns<'_, S> {
    type Output = Result<StudyEnd, S::Error>;

    fn visit<const N: usize>(self, typed: TypedScenario<'_, N>) -> Self::Output {
        let StreamRuns {
            scenario,
            options,
            k,
            jobs,
            window,
            hooks,
            sink,
        } = self;
        // Each controller's per-instant level (a path-risk budget is searched
        // here, once), the predicted path risk at that level, and what its
        // runs share: configuration, admissibility verdict and field cache
        // (none of them depends on the seed).
        let mut levels = Vec::with_capacity(options.controllers.len());
        let mut prepared = Vec::with_capacity(options.controllers.len());
        for &controller in &options.controllers {
            let (resolved, prediction) = crate::risk::levels_and_prediction(&typed, controller, k)
                .map_err(|source| TrialsError::Trial {
                    index: 0,
                    seed: options.seed,
                    controller: controller.as_str().to_string(),
                    source: Box::new(source),
                })?;
            levels.push(ControllerLevel::new(
                controller,
                &resolved,
                prediction.as_ref(),
            ));
            let mut shared = Prepared::new(&typed, controller, k, &resolved);
            if options.field_cache {
                shared = shared.with_field_cache(FieldCache::new());
            }
            prepared.push(shared);
        }
        let info = StudyInfo {
            scenario: scenario.file().to_string(),
            fingerprint: scenario_fingerprint(scenario),
            seed: options.seed,
            trials: options.trials,
            controllers: options.controllers.clone(),
            shard: options.shard,
            k,
            threshold: threshold_label(scenario),
            levels,
        };
        sink.begin(&info)?;

        let controllers = options.controllers.len() as u64;
        let total = info.runs();
        // Position p in study order: the (p / C)-th trial of the shard,
        // controller p mod C (no list of runs is built).
        let run_at = |position: u64| -> (u64, ControllerKind, usize) {
            let ordinal = position / controllers;
            let index = options.shard.map_or(ordinal, |s| s.trial(ordinal));
            let c = (position % controllers) as usize;
            (index, options.controllers[c], c)
        };
        let run_one = |position: u64| -> Slot {
            let (index, controller, c) = run_at(position);
            let seed = trial_seed(options.seed, index);
            let wrap = |source| TrialsError::Trial {
                index,
                seed,
                controller: controller.as_str().to_string(),
                source: Box::new(source),
            };
            let outcome = Simulation::prepared(&typed, seed, &prepared[c])
                .and_then(|mut simulation| simulation.run(&mut crate::NoObserver));
            match outcome {
                Ok(outcome) => {
                    let row = TrialRow::from_outcome(index, &outcome);
                    if let Some(progress) = hooks.progress {
                        progress(&row);
                    }
                    Slot::Row(row)
                }
                Err(error) => Slot::Failed(wrap(error)),
            }
        };

        let state = Mutex::new(Window {
            base: 0,
            next: 0,
            slots: VecDeque::new(),
            filled: 0,
            peak: 0,
            stop: false,
            panicked: false,
        });
        let changed = Condvar::new();
        let window = window.max(1) as u64;
        let interrupted = || {
            hooks
                .interrupted
                .is_some_and(|flag| flag.load(Ordering::SeqCst))
        };
        let run_or_skip = |position: u64| {
            if interrupted() {
                Slot::Skipped
            } else {
                run_one(position)
            }
        };
        // Files a finished run; wakes the hand-on only when it can move.
        let fill = |position: u64, slot: Slot| {
            let mut w = lock(&state);
            let at = (position - w.base) as usize;
            w.slots[at] = Some(slot);
            w.filled += 1;
            w.peak = w.peak.max(w.filled);
            if at == 0 {
                changed.notify_all();
            }
        };
        let worker = || {
            let _guard = PanicGuard(&state, &changed);
            loop {
                let position = {
                    let mut w = lock(&state);
                    loop {
                        // After an interruption nothing more is claimed.
                        if w.stop || w.next >= total || interrupted() {
                            return;
                        }
                        if w.next < w.base + window {
                            let p = w.next;
                            w.next += 1;
                            w.slots.push_back(None);
                            break p;
                        }
                        w = changed.wait(w).unwrap_or_else(PoisonError::into_inner);
                    }
                };
                fill(position, run_or_skip(position));
            }
        };

        let mut summary = SummaryBuilder::new(&options.controllers);
        let mut runs = 0u64;
        let mut complete = true;
        // The calling thread hands rows on and, while the oldest run is not
        // finished, runs the next one itself: `jobs` threads in all (with
        // jobs = 1 no thread is started and runs go straight to the sink).
        let mut hand_on = |sink: &mut S| -> Result<(), S::Error> {
            let mut ready = Vec::new();
            let mut handed = 0u64;
            while handed < total {
                let claimed = {
                    let mut w = lock(&state);
                    loop {
                        if w.panicked {
                            // The scope re-raises the worker's panic.
                            return Ok(());
                        }
                        while matches!(w.slots.front(), Some(Some(_))) {
                            ready.extend(w.slots.pop_front().flatten());
                            w.base += 1;
                            w.filled -= 1;
                        }
                        if !ready.is_empty() {
                            changed.notify_all();
                            break None;
                        }
                        if interrupted() {
                            if w.base == w.next {
                                // Every claimed run is handed on; the rest
                                // are never started.
                                complete = false;
                                return Ok(());
                            }
                        } else if w.next < total && w.next < w.base + window {
                            let p = w.next;
                            w.next += 1;
                            w.slots.push_back(None);
                            break Some(p);
                        }
                        w = changed.wait(w).unwrap_or_else(PoisonError::into_inner);
                    }
                };
                if let Some(position) = claimed {
                    fill(position, run_or_skip(position));
                    continue;
                }
                for slot in ready.drain(..) {
                    handed += 1;
                    match slot {
                        Slot::Row(row) => {
                            summary.add(&row);
                            runs += 1;
                            sink.row(&row)?;
                        }
                        Slot::Skipped => complete = false,
                        Slot::Failed(error) => return Err(error.into()),
                    }
                }
            }
            Ok(())
        };
        let handed = std::thread::scope(|scope| -> Result<(), S::Error> {
            let threads = (jobs as u64).min(total).saturating_sub(1);
            let mut spawned = Ok(());
            for _ in 0..threads {
                if let Err(error) = std::thread::Builder::new()
                    .name("pnf-trial".to_string())
                    .spawn_scoped(scope, worker)
                {
                    spawned = Err(TrialsError::ThreadPool(error.to_string()));
                    break;
                }
            }
            // A panic in the calling thread's own run stops the workers too.
            let _guard = PanicGuard(&state, &changed);
            let result = spawned.map_err(S::Error::from).and_then(|()| hand_on(sink));
            let mut w = lock(&state);
            w.stop = true;
            changed.notify_all();
            result
        });
        handed?;
        let peak_buffered = lock(&state).peak;
        let summaries = summary.finish(&info.levels)?;
        Ok(StudyEnd {
            info,
            complete,
            runs,
            summaries,
            peak_buffered,
        })
    }
}
