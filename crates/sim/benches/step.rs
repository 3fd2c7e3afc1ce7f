//! Closed-loop step cost in 2-D and 3-D with 3 and 50 obstacles, and its
//! parts: the controller (PNF field sample on the belief + control law) and
//! the physics (rapier step + parry contact queries).
//!
//! `cargo bench -p pnf-sim --bench step`
//!
//! The scenes use static beliefs and no sensors (the paper's setting), a
//! kinematic robot and `max_collision_probability` thresholds, so no step
//! rebuilds the field. Every measurement follows the same trajectory: the
//! closed loop runs the scene from its start (restarting when a run ends,
//! set-up untimed); the controller is evaluated on the beliefs recorded
//! along that run, and the physics replays its recorded commands.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::SVector;
use pnf_sim::physics::{PhysicsAdapter, PhysicsSetup};
use pnf_sim::scenario::PhysicsKind;
use pnf_sim::{
    Belief, BodyBelief, Controller, ControllerConfig, ControllerKind, Observer, Scenario,
    Simulation, Snapshot,
};

/// Three obstacles beside the straight path, or `count` on a jittered
/// lattice clear of the start and target.
fn obstacles(dimension: usize, count: usize) -> Vec<Vec<f64>> {
    if count == 3 {
        let near = [[-12.0, 3.0, 1.0], [0.0, -3.5, -1.0], [12.0, 3.0, 0.5]];
        return near.iter().map(|p| p[..dimension].to_vec()).collect();
    }
    let mut out = Vec::new();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut jitter = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let spacing = if count <= 3 {
        14.0
    } else if dimension == 2 {
        8.0
    } else {
        7.0
    };
    let reach = if dimension == 2 { 38.0 } else { 26.0 };
    let n = 7i32;
    'outer: for i in -n..=n {
        for j in -n..=n {
            for l in if dimension == 3 { -2..=2 } else { 0..=0 } {
                let mut p = vec![i as f64 * spacing + jitter(), j as f64 * spacing + jitter()];
                if dimension == 3 {
                    p.push(l as f64 * spacing + jitter());
                }
                let norm = p.iter().map(|x| x * x).sum::<f64>().sqrt();
                let clear_of_ends = (p[0].abs() - 30.0).abs() > 6.0 || p[1].abs() > 6.0;
                if norm < reach && clear_of_ends {
                    out.push(p);
                    if out.len() == count {
                        break 'outer;
                    }
                }
            }
        }
    }
    out
}

fn vector(values: &[f64]) -> String {
    let parts: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", parts.join(", "))
}

fn scenario(dimension: usize, count: usize) -> Scenario {
    let pad = |x: f64, y: f64| {
        if dimension == 3 {
            vec![x, y, 0.0]
        } else {
            vec![x, y]
        }
    };
    let mut text = format!(
        "dimension = {dimension}\nworld_radius = 45.0\ntarget = {}\n[robot]\nradius = 1.0\nmean = {}\nstd = 0.5\nspeed_limit = 5.0\n",
        vector(&pad(30.0, 0.0)),
        vector(&pad(-30.0, 0.0))
    );
    let centres = obstacles(dimension, count);
    for p in &centres {
        text += &format!(
            "[[obstacles]]\nradius = 1.0\nmean = {}\nstd = 0.3\n",
            vector(p)
        );
    }
    text += "[controller]\nk = 12\nmax_collision_probability = 0.01\nadmissibility = \"ignore\"\n[simulation]\ntime_step = 0.01\ntime_limit = 60.0\n";
    // Truth at the belief means, so that the static belief's arrival is the robot's.
    let listed: Vec<String> = centres.iter().map(|p| vector(p)).collect();
    text += &format!(
        "[truth]\nmode = \"given\"\nrobot = {}\nobstacles = [{}]\n",
        vector(&pad(-30.0, 0.0)),
        listed.join(", ")
    );
    match Scenario::from_toml_str(&text, "bench.toml") {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

fn mean(scenario: &Scenario, index: usize) -> &[f64] {
    match scenario.obstacle_mean_components(index) {
        Some(mean) => mean,
        None => panic!("obstacle {index}"),
    }
}

fn belief<const N: usize>(scenario: &Scenario) -> Belief<N> {
    let v = |x: &[f64]| SVector::<f64, N>::from_column_slice(x);
    Belief {
        robot: BodyBelief::new(v(scenario.robot_mean_components()), scenario.robot().std),
        obstacles: scenario
            .obstacles()
            .iter()
            .enumerate()
            .map(|(i, o)| BodyBelief::new(v(mean(scenario, i)), o.std))
            .collect(),
    }
}

fn setup<const N: usize>(scenario: &Scenario) -> PhysicsSetup<N> {
    let v = |x: &[f64]| SVector::<f64, N>::from_column_slice(x);
    PhysicsSetup {
        kind: PhysicsKind::Kinematic,
        time_step: scenario.simulation().time_step,
        robot_radius: scenario.robot().radius,
        robot_start: v(scenario.robot_mean_components()),
        obstacles: scenario
            .obstacles()
            .iter()
            .enumerate()
            .map(|(i, o)| (v(mean(scenario, i)), o.radius))
            .collect(),
    }
}

/// The beliefs and commands of one run of `scenario`.
struct Trace<const N: usize> {
    beliefs: Vec<Belief<N>>,
    commands: Vec<SVector<f64, N>>,
}

impl<const N: usize> Observer<N> for Trace<N> {
    fn on_step(&mut self, snapshot: &Snapshot<'_, N>) {
        self.beliefs.push(snapshot.belief.clone());
        self.commands.push(snapshot.command.velocity);
    }
}

fn trace<const N: usize>(scenario: &Scenario) -> Trace<N> {
    let mut trace = Trace {
        beliefs: vec![belief::<N>(scenario)],
        commands: Vec::new(),
    };
    let mut simulation = build::<N>(scenario);
    match simulation.run(&mut trace) {
        Ok(outcome) => eprintln!(
            "bench scene {}-D, {} obstacles: {} after {} steps, path {:.1}, final distance {:.3}",
            N,
            scenario.obstacles().len(),
            outcome.termination,
            outcome.steps,
            outcome.path_length,
            outcome.final_distance
        ),
        Err(e) => panic!("{e}"),
    }
    trace
}

fn build<const N: usize>(scenario: &Scenario) -> Simulation<N> {
    match Simulation::<N>::from_scenario(scenario, 0, None) {
        Ok(s) => s,
        Err(e) => panic!("{e}"),
    }
}

/// Time `iters` closed-loop steps, restarting the run whenever it ends.
fn closed_loop<const N: usize>(scenario: &Scenario, iters: u64) -> Duration {
    let mut total = Duration::ZERO;
    let mut remaining = iters;
    while remaining > 0 {
        let mut simulation = build::<N>(scenario);
        let start = Instant::now();
        while remaining > 0 {
            remaining -= 1;
            match simulation.step() {
                Ok(None) => {}
                Ok(Some(_)) => break,
                Err(e) => panic!("{e}"),
            }
        }
        total += start.elapsed();
    }
    total
}

/// Time `iters` physics steps (command, rapier step and, if `contacts`, the
/// parry queries), replaying `commands` on a fresh world at each pass.
fn physics<const N: usize, P: PhysicsAdapter<N>>(
    contacts: bool,
    scenario: &Scenario,
    commands: &[SVector<f64, N>],
    iters: u64,
) -> Duration {
    let mut total = Duration::ZERO;
    let mut remaining = iters;
    let mut distances = vec![0.0; scenario.obstacles().len()];
    while remaining > 0 {
        let mut world = P::new(&setup::<N>(scenario));
        let start = Instant::now();
        for command in commands.iter().take(remaining as usize) {
            world.set_velocity(command);
            world.step();
            if contacts {
                world.signed_distances(&mut distances);
                black_box(&distances);
            }
        }
        remaining = remaining.saturating_sub(commands.len() as u64);
        total += start.elapsed();
    }
    total
}

fn bench_dimension<const N: usize, P: PhysicsAdapter<N>>(c: &mut Criterion, label: &str) {
    for count in [3, 50] {
        let scenario = scenario(N, count);
        let trace = trace::<N>(&scenario);
        c.benchmark_group("closed_loop_step").bench_with_input(
            BenchmarkId::new(label, count),
            &count,
            |b, _| b.iter_custom(|iters| closed_loop::<N>(&scenario, iters)),
        );
        let mut controller = Controller::new(config::<N>(&scenario));
        let mut index = 0;
        c.benchmark_group("controller_pnf").bench_with_input(
            BenchmarkId::new(label, count),
            &count,
            |b, _| {
                b.iter(|| {
                    index = (index + 1) % trace.beliefs.len();
                    black_box(controller.command(black_box(&trace.beliefs[index])))
                })
            },
        );
        c.benchmark_group("physics_and_contacts").bench_with_input(
            BenchmarkId::new(label, count),
            &count,
            |b, _| b.iter_custom(|iters| physics::<N, P>(true, &scenario, &trace.commands, iters)),
        );
        c.benchmark_group("rapier_step").bench_with_input(
            BenchmarkId::new(label, count),
            &count,
            |b, _| b.iter_custom(|iters| physics::<N, P>(false, &scenario, &trace.commands, iters)),
        );
    }
}

fn bench_planar(c: &mut Criterion) {
    bench_dimension::<2, pnf_sim::physics::planar::Planar>(c, "2d");
}

fn bench_spatial(c: &mut Criterion) {
    bench_dimension::<3, pnf_sim::physics::spatial::Spatial>(c, "3d");
}

fn config<const N: usize>(scenario: &Scenario) -> ControllerConfig<N> {
    match Simulation::<N>::from_scenario(scenario, 0, Some(ControllerKind::Pnf)) {
        Ok(simulation) => ControllerConfig {
            k: 8.0,
            ..simulation.controller_config().clone()
        },
        Err(e) => panic!("{e}"),
    }
}

fn configure() -> Criterion {
    Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3))
        .sample_size(50)
}

criterion_group! {
    name = benches;
    config = configure();
    targets = bench_planar, bench_spatial
}
criterion_main!(benches);
