//! `pnf plot SCENARIO -o FILE.svg|FILE.png`: the paper's Fig. 3 view of a
//! scenario.
//!
//! The believed scene is the one the simulator's controller builds at the
//! start of a run (same `k` resolution, [`pnf_sim::resolve_k`]; same
//! beliefs, threshold and radii, [`pnf_sim::ControllerConfig::scene`] of
//! the simulation's prior belief). The figure shows the contours of the
//! PNF's `L = ln(β/γ^k)`, the believed obstacles with their Δ-boundaries,
//! start and target, and the PNF and NF paths planned on that scene with
//! [`pnf_core::planner::plan`] from the believed start. With `--seed N` it
//! also shows the true obstacles of that seed and the true closed-loop
//! robot paths of both controllers, run exactly as `pnf run --seed N
//! --controller pnf|nf` runs them. 3-D scenarios are shown as the x–y slice
//! through the target.

use anyhow::{Context, Result, bail};
use pnf_core::field::{NfField, PnfField, Scene};
use pnf_core::planner::{Path as PlannedPath, PlannerOptions, StopReason, plan};
use pnf_plot::{ContourOptions, Disc, FieldFigure, LabelledPath, PlotScene};
use pnf_sim::{
    ControllerKind, Outcome, PriorScene, Scenario, ScenarioVisitor, Simulation, Snapshot,
    TypedScenario,
};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Validated arguments of `pnf plot`.
#[derive(Debug, Clone)]
pub struct PlotArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// The output file, `.svg` or `.png`.
    pub output: PathBuf,
    /// `--seed`: also draw the truth and the true paths of this seed.
    pub seed: Option<u64>,
    /// `--resolution`: contour grid cells per axis.
    pub resolution: usize,
    /// `--scale`: PNG pixels per SVG unit.
    pub scale: f32,
}

/// Runs the command; see the module documentation. Prints one line per
/// path (label, end, length) and the output file.
pub fn run(args: &PlotArgs, mut out: impl Write) -> Result<()> {
    check_extension(&args.output)?;
    if !(4..=2000).contains(&args.resolution) {
        bail!("--resolution: must be in 4..=2000, got {}", args.resolution);
    }
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 16.0) {
        bail!("--scale: must be in (0, 16], got {}", args.scale);
    }
    let scenario = Scenario::from_file(&args.scenario)?;
    let k = pnf_sim::resolve_k(&scenario)
        .with_context(|| format!("{}: controller.k", args.scenario.display()))?;
    let (figure, lines) = match pnf_sim::prior_scene(&scenario, ControllerKind::Pnf, k) {
        PriorScene::Two(scene, start) => build(&scenario, scene, start, &args.scenario, k, args)?,
        PriorScene::Three(scene, start) => build(&scenario, scene, start, &args.scenario, k, args)?,
    };
    let svg = pnf_plot::field_figure(&figure)
        .with_context(|| format!("{}: cannot draw the figure", args.scenario.display()))?;
    pnf_plot::save_scaled(&svg, &args.output, args.scale)?;
    for line in lines {
        writeln!(out, "{line}")?;
    }
    writeln!(out, "wrote {}", args.output.display())?;
    Ok(())
}

pub fn check_extension(path: &Path) -> Result<()> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("svg") | Some("png") => check_output_path(path),
        _ => Err(pnf_plot::PlotError::UnsupportedExtension {
            path: path.to_path_buf(),
        }
        .into()),
    }
}

/// Refuses, before any work, an output file that cannot be written where
/// it is asked for: a directory, or a path whose folder does not exist.
pub fn check_output_path(path: &Path) -> Result<()> {
    if path.is_dir() {
        anyhow::bail!(
            "cannot write {}: it is a directory (give a file name)",
            path.display()
        );
    }
    let folder = match path.parent() {
        Some(folder) if !folder.as_os_str().is_empty() => folder,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        anyhow::bail!(
            "cannot write {}: the folder {} does not exist",
            path.display(),
            folder.display()
        );
    }
    Ok(())
}

/// The figure and one summary line per path.
fn build<const N: usize>(
    scenario: &Scenario,
    scene: Scene<N>,
    start: nalgebra::SVector<f64, N>,
    file: &Path,
    k: f64,
    args: &PlotArgs,
) -> Result<(FieldFigure, Vec<String>)>
where
    Scene<N>: Into<PlotScene>,
{
    // The prior scene exactly as a run's controller starts from it (the
    // belief does not depend on the seed).
    let step = (scene.world_radius / 500.0).min(0.1 * scene.robot.radius.max(1e-3));
    let options = PlannerOptions {
        step,
        goal_tolerance: step.min(scenario.target_tolerance()),
        max_steps: 200_000,
        ..PlannerOptions::default()
    };
    let pnf = plan(&PnfField::new(&scene)?, &start, &options).context("planning with the PNF")?;
    let nf = plan(&NfField::new(&scene)?, &start, &options).context("planning with the NF")?;
    let mut lines = vec![
        summary("PNF plan", &pnf),
        summary("NF plan (inflated)", &nf),
    ];

    let stem = super::run::scenario_stem(file);
    let mut figure = FieldFigure::new(scene.clone());
    figure.title = format!("{stem}: PNF contours, k = {}", num(k));
    figure.start = Some([start[0], start[1]]);
    figure.contours = ContourOptions {
        resolution: args.resolution,
        ..ContourOptions::default()
    };
    figure.paths.push(LabelledPath::from_points(
        format!("PNF plan ({})", reason(pnf.stop)),
        pnf_plot::colour::PNF,
        &pnf.points,
    ));
    figure.paths.push(
        LabelledPath::from_points(
            format!("NF plan ({})", reason(nf.stop)),
            pnf_plot::colour::NF,
            &nf.points,
        )
        .dashed(),
    );

    if let Some(seed) = args.seed {
        figure.title = format!("{stem}: PNF contours, k = {}, truth of seed {seed}", num(k));
        let runs = scenario.visit(TrueRuns { seed, k })?;
        figure.true_obstacles = runs
            .obstacles
            .iter()
            .zip(scenario.obstacles())
            .filter_map(|(center, o)| slice_disc(center, o.radius, &scene))
            .collect();
        for (kind, color, points, outcome) in runs.paths {
            let name = kind.as_str().to_ascii_uppercase();
            lines.push(format!(
                "{name} true path (seed {seed}): {}, length {:.3}, contacts {}",
                outcome.termination.as_str(),
                outcome.path_length,
                outcome.contacts
            ));
            let mut path = LabelledPath::from_points(
                format!(
                    "{name} true, seed {seed} ({})",
                    outcome.termination.as_str()
                ),
                color,
                &points,
            );
            if kind == ControllerKind::Nf {
                path = path.dashed();
            }
            figure.paths.push(path);
        }
    }
    Ok((figure, lines))
}

/// The true closed-loop runs of both controllers with one seed.
struct TrueRuns {
    seed: u64,
    k: f64,
}

/// The true obstacle centres and, per controller, its colour, the true
/// robot positions (x, y) and the outcome.
struct TrueRunsResult {
    obstacles: Vec<Vec<f64>>,
    paths: Vec<(
        ControllerKind,
        pnf_plot::Rgb,
        Vec<nalgebra::SVector<f64, 2>>,
        Outcome,
    )>,
}

impl ScenarioVisitor for TrueRuns {
    type Output = Result<TrueRunsResult>;
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let TrueRuns { seed, k } = self;
        let mut result = TrueRunsResult {
            obstacles: Vec::new(),
            paths: Vec::new(),
        };
        for (kind, color) in [
            (ControllerKind::Pnf, pnf_plot::colour::PNF_TRUE),
            (ControllerKind::Nf, pnf_plot::colour::NF_TRUE),
        ] {
            let mut simulation = Simulation::with_k(&scenario, seed, Some(kind), k)?;
            result.obstacles = simulation
                .true_obstacles()
                .iter()
                .map(|c| c.as_slice().to_vec())
                .collect();
            let xy = |p: &nalgebra::SVector<f64, N>| nalgebra::SVector::<f64, 2>::new(p[0], p[1]);
            let mut points = vec![xy(&simulation.physics().robot_position())];
            let outcome = simulation
                .run(&mut |snapshot: &Snapshot<'_, N>| {
                    points.push(xy(&snapshot.truth.robot_position))
                })
                .with_context(|| format!("running {} with seed {seed}", kind.as_str()))?;
            result.paths.push((kind, color, points, outcome));
        }
        Ok(result)
    }
}

/// The disc a true obstacle cuts from the plotted plane (`None` for a
/// sphere that misses the slice through the target).
fn slice_disc<const N: usize>(center: &[f64], radius: f64, scene: &Scene<N>) -> Option<Disc> {
    let dz = if N == 3 {
        center.get(2).copied().unwrap_or(0.0) - scene.target.get(2).copied().unwrap_or(0.0)
    } else {
        0.0
    };
    let r2 = radius * radius - dz * dz;
    (r2 > 0.0).then(|| Disc {
        center: [center[0], center.get(1).copied().unwrap_or(0.0)],
        radius: r2.sqrt(),
    })
}

fn reason(stop: StopReason) -> &'static str {
    match stop {
        StopReason::Reached => "reached",
        StopReason::CriticalPoint => "critical point",
        StopReason::LeftFreeSet => "left the free set",
        StopReason::StepLimit => "step limit",
    }
}

fn summary<const N: usize>(name: &str, path: &PlannedPath<N>) -> String {
    format!(
        "{name}: {}, {} points, length {:.3}",
        reason(path.stop),
        path.points.len(),
        path.length
    )
}

fn num(x: f64) -> String {
    if x == x.round() && x.abs() < 1e9 {
        format!("{x:.0}")
    } else {
        format!("{x}")
    }
}
