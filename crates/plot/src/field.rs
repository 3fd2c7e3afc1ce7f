//! Field figures: contours of a navigation field over the world with the
//! beliefs, their Δ-boundaries, the true obstacles, start, target and
//! labelled paths (the paper's Fig. 3, PNF against NF).
//!
//! **What is contoured.** With world radii of tens of units `φ` is `1` to
//! within `1e-16` almost everywhere (DESIGN.md §2), so contours of `φ`
//! itself would all crowd around the target. The figure contours
//! `L = ln(β/γ^k)` instead ([`FieldSample::log_ratio`]), of which
//! `φ = (1 + e^L)^{−1/k}` is a decreasing function: the level sets are the
//! same curves, only labelled differently. The levels are the
//! `(m + ½)/M` quantiles (`m = 0..M`) of `L` over the grid nodes inside the
//! world, so the bands between them cover equal areas; the legend says so
//! and gives the values of `L` on a colour bar.
//!
//! **Geometry drawn.** The world boundary (`ρ_0`) and the free world of the
//! robot centre (PNF: `Q_in = Δ_0`, from
//! [`complement_level_radius`]; NF: the inflated `ρ_0 − r_r − z σ_r`),
//! every believed obstacle as a translucent disc of its radius at its mean,
//! its Δ-boundary (the circle where the collision probability of the robot
//! centre equals the obstacle's level `ℓ_i`, from [`level_radius`] with the
//! levels of [`PnfField::obstacle_levels`]; absent if the obstacle never
//! binds), optionally the NF baseline's inflated circles `R_i + z s_i`, the
//! true obstacles (solid), the robot disc at the start, the start `S`, the
//! target `T` (⊗) and the paths.
//!
//! **3-D scenes** ([`PlotScene::Spatial`]) are shown in the plane
//! `z = z_target`: the field is sampled at `(x, y, z_target)`, spheres are
//! drawn as their cross-sections with that plane (`√(r² − Δz²)`), a believed
//! obstacle that the plane misses is drawn as its dashed x–y outline, and
//! Δ-boundaries or inflated spheres that the plane misses are left out.
//! Paths and true obstacles are given in the plot's x–y coordinates
//! (project them, e.g. with [`LabelledPath::from_points`]).

use crate::contour::{Grid, marching_squares};
use crate::svg::{SvgWriter, escape, num};
use crate::{PlotError, Rgb, axis, invalid};
use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::field::{FieldSample, NavigationField, NfField, PnfField, Scene};
use pnf_core::threshold::{complement_level_radius, level_radius};

/// The scene of a field figure: planar, or spatial (plotted as the x–y
/// slice through the target, module docs).
#[derive(Debug, Clone, PartialEq)]
pub enum PlotScene {
    /// A 2-D scene (discs).
    Planar(Scene<2>),
    /// A 3-D scene (spheres), shown in the plane `z = target.z`.
    Spatial(Scene<3>),
}

impl From<Scene<2>> for PlotScene {
    fn from(scene: Scene<2>) -> Self {
        PlotScene::Planar(scene)
    }
}

impl From<Scene<3>> for PlotScene {
    fn from(scene: Scene<3>) -> Self {
        PlotScene::Spatial(scene)
    }
}

/// Which field's `L = ln(β/γ^k)` is contoured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum FieldKind {
    /// The Probability Navigation Function ([`PnfField`]).
    #[default]
    Pnf,
    /// The inflated deterministic baseline ([`NfField`]).
    Nf,
}

/// A disc in plot coordinates (e.g. a true obstacle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disc {
    /// Centre `(x, y)`.
    pub center: [f64; 2],
    /// Radius, `> 0`.
    pub radius: f64,
}

/// A polyline with a legend label and a colour.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelledPath {
    /// Legend text.
    pub label: String,
    /// Stroke colour.
    pub color: Rgb,
    /// Drawn dashed (e.g. to tell paths apart in grey-scale print).
    pub dashed: bool,
    /// Points `(x, y)` in scene units; at least one.
    pub points: Vec<[f64; 2]>,
}

impl LabelledPath {
    /// A solid path.
    pub fn new(label: impl Into<String>, color: Rgb, points: Vec<[f64; 2]>) -> Self {
        LabelledPath {
            label: label.into(),
            color,
            dashed: false,
            points,
        }
    }

    /// A solid path through the x–y projection of `points` (for `N = 1`
    /// the `y` coordinate is 0), e.g. `&plan(...)?.points`.
    pub fn from_points<const N: usize>(
        label: impl Into<String>,
        color: Rgb,
        points: &[SVector<f64, N>],
    ) -> Self {
        let projected = points
            .iter()
            .map(|p| {
                [
                    p.get(0).copied().unwrap_or(0.0),
                    p.get(1).copied().unwrap_or(0.0),
                ]
            })
            .collect();
        Self::new(label, color, projected)
    }

    /// The same path, dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// Sampling and contouring of the field.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContourOptions {
    /// Grid cells per axis across the world's diameter, in `4..=2000`
    /// (the field is sampled at `(resolution + 1)²` nodes, those outside
    /// the world skipped). Default 200.
    pub resolution: usize,
    /// Number of contour levels, in `1..=64`. Default 12.
    pub levels: usize,
    /// Fill the bands between levels (else lines only). Default `true`.
    pub filled: bool,
}

impl Default for ContourOptions {
    fn default() -> Self {
        ContourOptions {
            resolution: 200,
            levels: 12,
            filled: true,
        }
    }
}

/// Everything a field figure shows ([`field_figure`]).
#[derive(Debug, Clone, PartialEq)]
pub struct FieldFigure {
    /// The scene (beliefs, target, threshold, `k`).
    pub scene: PlotScene,
    /// Which field is contoured. Default [`FieldKind::Pnf`].
    pub field: FieldKind,
    /// Title above the plot (may be empty).
    pub title: String,
    /// The start point, marked `S` with the robot disc around it.
    pub start: Option<[f64; 2]>,
    /// Paths, drawn in order, each with a legend entry.
    pub paths: Vec<LabelledPath>,
    /// True obstacle positions (solid discs), in plot coordinates.
    pub true_obstacles: Vec<Disc>,
    /// Draw each obstacle's Δ-boundary. Default `true`.
    pub show_delta_boundaries: bool,
    /// Draw the NF baseline's inflated obstacle circles. Default `false`.
    pub show_nf_inflation: bool,
    /// Grid and levels.
    pub contours: ContourOptions,
}

impl FieldFigure {
    /// A figure of `scene` with the defaults: PNF contours, no title,
    /// start, paths or true obstacles, Δ-boundaries on.
    pub fn new(scene: impl Into<PlotScene>) -> Self {
        FieldFigure {
            scene: scene.into(),
            field: FieldKind::Pnf,
            title: String::new(),
            start: None,
            paths: Vec::new(),
            true_obstacles: Vec::new(),
            show_delta_boundaries: true,
            show_nf_inflation: false,
            contours: ContourOptions::default(),
        }
    }
}

/// One contour polyline of `L = ln(β/γ^k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ContourLine {
    /// The level of `L`.
    pub level: f64,
    /// The corresponding `φ = (1 + e^L)^{−1/k}` (may round to 1).
    pub phi: f64,
    /// Points `(x, y)` in scene units; a closed loop repeats its first point.
    pub points: Vec<[f64; 2]>,
}

/// The contour lines that [`field_figure`] draws, in scene coordinates,
/// ordered by level. Fails like [`field_figure`].
pub fn field_contours(spec: &FieldFigure) -> Result<Vec<ContourLine>, PlotError> {
    validate(spec)?;
    let geometry = geometry(spec)?;
    let sampled = sample(spec, &geometry)?;
    Ok(contour_lines(&sampled, geometry.k))
}

/// The field figure as SVG text (module docs for what is drawn). Same
/// input, same bytes.
///
/// Fails if the scene is invalid, a field cannot be built or sampled
/// ([`PlotError::Field`]), a Δ-region radius cannot be computed, or the
/// spec has an out-of-range option or a non-finite point
/// ([`PlotError::InvalidSpec`], naming the field).
pub fn field_figure(spec: &FieldFigure) -> Result<String, PlotError> {
    validate(spec)?;
    let geometry = geometry(spec)?;
    let sampled = sample(spec, &geometry)?;
    let lines = contour_lines(&sampled, geometry.k);
    Ok(render(spec, &geometry, &sampled, &lines))
}

// ---------------------------------------------------------------------------
// Geometry of the (sliced) scene.

#[derive(Debug, Clone)]
struct ObstacleGeometry {
    center: [f64; 2],
    radius: f64,
    /// Cross-section with the plot plane (the radius itself in 2-D).
    slice_radius: Option<f64>,
    delta_radius: Option<f64>,
    nf_radius: Option<f64>,
}

#[derive(Debug, Clone)]
struct Geometry {
    world_radius: f64,
    free_world_radius: Option<f64>,
    robot_radius: f64,
    target: [f64; 2],
    slice: Option<f64>,
    k: f64,
    obstacles: Vec<ObstacleGeometry>,
}

/// Radius of the cross-section of a ball of `radius` whose centre is `dz`
/// off the plane.
fn cut(radius: f64, dz: f64) -> Option<f64> {
    (dz.abs() < radius).then(|| ((radius - dz.abs()) * (radius + dz.abs())).sqrt())
}

fn geometry(spec: &FieldFigure) -> Result<Geometry, PlotError> {
    match &spec.scene {
        PlotScene::Planar(scene) => geometry_of(scene, spec, [scene.target[0], scene.target[1]]),
        PlotScene::Spatial(scene) => geometry_of(scene, spec, [scene.target[0], scene.target[1]]),
    }
}

fn geometry_of<const N: usize>(
    scene: &Scene<N>,
    spec: &FieldFigure,
    target: [f64; 2],
) -> Result<Geometry, PlotError> {
    let pnf = PnfField::new(scene)?;
    let nf = if spec.show_nf_inflation || spec.field == FieldKind::Nf {
        Some(NfField::new(scene)?)
    } else {
        None
    };
    let slice = (N == 3).then(|| scene.target.get(2).copied().unwrap_or(0.0));
    let z_offset = |center: &SVector<f64, N>| -> f64 {
        match slice {
            Some(z) => center.get(2).copied().unwrap_or(0.0) - z,
            None => 0.0,
        }
    };
    let dimension = N as u32;
    let levels = pnf.obstacle_levels();
    let inflated = nf.as_ref().map(NfField::inflated_radii);
    let mut obstacles = Vec::with_capacity(scene.obstacles.len());
    for (i, obstacle) in scene.obstacles.iter().enumerate() {
        let dz = z_offset(&obstacle.mean);
        let combined = scene.robot.radius + obstacle.radius;
        let variance = scene.robot.std * scene.robot.std + obstacle.std * obstacle.std;
        let delta_radius = match levels.get(i) {
            Some(&level) if spec.show_delta_boundaries => {
                level_radius(dimension, combined, variance, level)?.and_then(|r| cut(r, dz))
            }
            _ => None,
        };
        let nf_radius = match (&inflated, spec.show_nf_inflation) {
            (Some(radii), true) => radii.get(i).and_then(|&r| cut(r, dz)),
            _ => None,
        };
        obstacles.push(ObstacleGeometry {
            center: [
                obstacle.mean.get(0).copied().unwrap_or(0.0),
                obstacle.mean.get(1).copied().unwrap_or(0.0),
            ],
            radius: obstacle.radius,
            slice_radius: cut(obstacle.radius, dz),
            delta_radius,
            nf_radius,
        });
    }
    let z_target = slice.unwrap_or(0.0);
    let world_radius = cut(scene.world_radius, z_target).unwrap_or(0.0);
    let free_world_radius = match (&spec.field, &nf) {
        (FieldKind::Nf, Some(nf)) => cut(nf.inflated_world_radius(), z_target),
        _ => complement_level_radius(
            dimension,
            scene.world_radius - scene.robot.radius,
            scene.robot.std * scene.robot.std,
            pnf.workspace_level(),
        )?
        .and_then(|r| cut(r, z_target)),
    };
    Ok(Geometry {
        world_radius,
        free_world_radius,
        robot_radius: scene.robot.radius,
        target,
        slice,
        k: scene.k,
        obstacles,
    })
}

// ---------------------------------------------------------------------------
// Sampling and contouring.

struct Sampled {
    grid: Grid,
    levels: Vec<f64>,
}

fn sample(spec: &FieldFigure, geometry: &Geometry) -> Result<Sampled, PlotError> {
    let resolution = spec.contours.resolution;
    let rho = geometry.world_radius;
    let n = resolution + 1;
    let step = 2.0 * rho / resolution as f64;
    let mut grid = Grid {
        x0: -rho,
        y0: -rho,
        dx: step,
        dy: step,
        nx: n,
        ny: n,
        values: vec![f64::NAN; n * n],
    };
    if rho > 0.0 {
        match &spec.scene {
            PlotScene::Planar(scene) => {
                let lift = |x: f64, y: f64| Vector2::new(x, y);
                match spec.field {
                    FieldKind::Pnf => fill(&PnfField::new(scene)?, &lift, &mut grid, rho)?,
                    FieldKind::Nf => fill(&NfField::new(scene)?, &lift, &mut grid, rho)?,
                }
            }
            PlotScene::Spatial(scene) => {
                let z = geometry.slice.unwrap_or(0.0);
                let lift = |x: f64, y: f64| Vector3::new(x, y, z);
                match spec.field {
                    FieldKind::Pnf => fill(&PnfField::new(scene)?, &lift, &mut grid, rho)?,
                    FieldKind::Nf => fill(&NfField::new(scene)?, &lift, &mut grid, rho)?,
                }
            }
        }
    }
    let levels = choose_levels(&grid.values, spec.contours.levels);
    Ok(Sampled { grid, levels })
}

/// Samples `L` at every node within one cell of the world disc.
fn fill<const N: usize, F: NavigationField<N>>(
    field: &F,
    lift: &dyn Fn(f64, f64) -> SVector<f64, N>,
    grid: &mut Grid,
    rho: f64,
) -> Result<(), PlotError> {
    let reach = rho + grid.dx;
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let [x, y] = grid.point(i, j);
            if x * x + y * y > reach * reach {
                continue;
            }
            let sample: FieldSample<N> = field.sample(&lift(x, y))?;
            if let Some(slot) = grid.values.get_mut(j * grid.nx + i) {
                *slot = sample.log_ratio;
            }
        }
    }
    Ok(())
}

/// The `(m + ½)/count` quantiles of the finite values, strictly increasing.
fn choose_levels(values: &[f64], count: usize) -> Vec<f64> {
    let mut finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    if finite.is_empty() || count == 0 {
        return Vec::new();
    }
    finite.sort_by(f64::total_cmp);
    let last = (finite.len() - 1) as f64;
    let mut levels: Vec<f64> = Vec::with_capacity(count);
    for m in 0..count {
        let position = ((m as f64 + 0.5) / count as f64 * last).round() as usize;
        let value = finite[position.min(finite.len() - 1)];
        if levels.last().is_none_or(|&previous| value > previous) {
            levels.push(value);
        }
    }
    levels
}

/// `φ = exp(−softplus(L)/k)`.
fn phi_of(level: f64, k: f64) -> f64 {
    let softplus = if level > 0.0 {
        level + (-level).exp().ln_1p()
    } else {
        level.exp().ln_1p()
    };
    (-softplus / k).exp()
}

fn contour_lines(sampled: &Sampled, k: f64) -> Vec<ContourLine> {
    let mut lines = Vec::new();
    for &level in &sampled.levels {
        for points in marching_squares(&sampled.grid, level) {
            lines.push(ContourLine {
                level,
                phi: phi_of(level, k),
                points,
            });
        }
    }
    lines
}

// ---------------------------------------------------------------------------
// Validation.

fn finite_point(field: &str, p: [f64; 2]) -> Result<(), PlotError> {
    for (axis, value) in p.iter().enumerate() {
        if !value.is_finite() {
            return Err(invalid(
                format!("{field}[{axis}]"),
                format!("must be finite, got {value}"),
            ));
        }
    }
    Ok(())
}

fn validate(spec: &FieldFigure) -> Result<(), PlotError> {
    let options = &spec.contours;
    if !(4..=2000).contains(&options.resolution) {
        return Err(invalid(
            "contours.resolution",
            format!("must be in 4..=2000, got {}", options.resolution),
        ));
    }
    if !(1..=64).contains(&options.levels) {
        return Err(invalid(
            "contours.levels",
            format!("must be in 1..=64, got {}", options.levels),
        ));
    }
    if let Some(start) = spec.start {
        finite_point("start", start)?;
    }
    for (i, path) in spec.paths.iter().enumerate() {
        if path.points.is_empty() {
            return Err(invalid(
                format!("paths[{i}].points"),
                "must have at least one point",
            ));
        }
        for (j, p) in path.points.iter().enumerate() {
            finite_point(&format!("paths[{i}].points[{j}]"), *p)?;
        }
    }
    for (i, disc) in spec.true_obstacles.iter().enumerate() {
        finite_point(&format!("true_obstacles[{i}].center"), disc.center)?;
        if !(disc.radius.is_finite() && disc.radius > 0.0) {
            return Err(invalid(
                format!("true_obstacles[{i}].radius"),
                format!("must be finite and > 0, got {}", disc.radius),
            ));
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------
// Rendering.

const PLOT_LEFT: f64 = 56.0;
const PLOT_TOP: f64 = 48.0;
const PLOT_SIDE: f64 = 560.0;
const LEGEND_WIDTH: f64 = 250.0;
const HEIGHT: f64 = PLOT_TOP + PLOT_SIDE + 44.0;
const WIDTH: f64 = PLOT_LEFT + PLOT_SIDE + 24.0 + LEGEND_WIDTH;

const BELIEF_FILL: &str = "#7f7f7f";
const DELTA_STROKE: &str = "#b2182b";
const NF_STROKE: &str = "#2166ac";
const TRUE_FILL: &str = "#252525";
const ROBOT_FILL: &str = "#4393c3";
const BLOCKED_FILL: &str = "#d9d9d9";

/// Scene → pixel transform of the plot square.
struct View {
    xmin: f64,
    ymax: f64,
    scale: f64,
}

impl View {
    fn x(&self, x: f64) -> f64 {
        PLOT_LEFT + (x - self.xmin) * self.scale
    }
    fn y(&self, y: f64) -> f64 {
        PLOT_TOP + (self.ymax - y) * self.scale
    }
    fn p(&self, p: [f64; 2]) -> (f64, f64) {
        (self.x(p[0]), self.y(p[1]))
    }
    fn len(&self, l: f64) -> f64 {
        l * self.scale
    }
}

/// The square shown: the world (4 % margin) and everything drawn.
fn view(spec: &FieldFigure, geometry: &Geometry) -> View {
    let rho = geometry.world_radius.max(1e-9);
    let (mut xmin, mut xmax, mut ymin, mut ymax) = (-rho, rho, -rho, rho);
    let mut include = |p: [f64; 2], r: f64| {
        xmin = xmin.min(p[0] - r);
        xmax = xmax.max(p[0] + r);
        ymin = ymin.min(p[1] - r);
        ymax = ymax.max(p[1] + r);
    };
    include(geometry.target, 0.0);
    if let Some(start) = spec.start {
        include(start, geometry.robot_radius);
    }
    for path in &spec.paths {
        for p in &path.points {
            include(*p, 0.0);
        }
    }
    for disc in &spec.true_obstacles {
        include(disc.center, disc.radius);
    }
    for o in &geometry.obstacles {
        include(o.center, o.radius);
    }
    let side = (xmax - xmin).max(ymax - ymin) * 1.04;
    let (cx, cy) = (0.5 * (xmin + xmax), 0.5 * (ymin + ymax));
    View {
        xmin: cx - 0.5 * side,
        ymax: cy + 0.5 * side,
        scale: PLOT_SIDE / side,
    }
}

/// Viridis, sampled at nine points and interpolated linearly; `t ∈ [0, 1]`.
fn viridis(t: f64) -> Rgb {
    const STOPS: [(u8, u8, u8); 9] = [
        (68, 1, 84),
        (72, 40, 120),
        (62, 73, 137),
        (49, 104, 142),
        (38, 130, 142),
        (31, 158, 137),
        (53, 183, 121),
        (110, 206, 88),
        (253, 231, 37),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let position = t * (STOPS.len() - 1) as f64;
    let index = (position.floor() as usize).min(STOPS.len() - 2);
    let f = position - index as f64;
    let (a, b) = (STOPS[index], STOPS[index + 1]);
    let mix = |u: u8, v: u8| (f64::from(u) + f * (f64::from(v) - f64::from(u))).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Band colour: band 0 (lowest `L`, near the free-set boundary) light,
/// the highest band (around the target) dark.
fn band_color(band: usize, levels: usize) -> Rgb {
    if levels == 0 {
        return viridis(0.5);
    }
    viridis(1.0 - band as f64 / levels as f64)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Band {
    Skip,
    Blocked,
    Level(usize),
}

fn band_of(value: f64, levels: &[f64]) -> Band {
    if value.is_nan() {
        Band::Skip
    } else if value == f64::NEG_INFINITY {
        Band::Blocked
    } else {
        Band::Level(levels.partition_point(|&l| l <= value))
    }
}

fn format_level(value: f64) -> String {
    if value.abs() >= 100.0 {
        format!("{value:.0}")
    } else {
        format!("{value:.1}")
    }
}

fn render(
    spec: &FieldFigure,
    geometry: &Geometry,
    sampled: &Sampled,
    lines: &[ContourLine],
) -> String {
    let view = view(spec, geometry);
    let mut svg = SvgWriter::new(WIDTH, HEIGHT);
    if !spec.title.is_empty() {
        svg.text(
            PLOT_LEFT,
            28.0,
            &spec.title,
            "font-size=\"17\" font-weight=\"bold\" fill=\"#000000\"",
        );
    }
    let (cx, cy) = view.p([0.0, 0.0]);
    let world_px = view.len(geometry.world_radius);
    svg.raw(&format!(
        "<defs><clipPath id=\"world-clip\"><circle cx=\"{}\" cy=\"{}\" r=\"{}\"/></clipPath></defs>\n",
        num(cx),
        num(cy),
        num(world_px)
    ));

    // Filled bands: one rectangle per run of equal band along a grid row.
    let grid = &sampled.grid;
    let levels = &sampled.levels;
    if spec.contours.filled && !levels.is_empty() {
        svg.open_group(
            "id=\"contour-fill\" clip-path=\"url(#world-clip)\" shape-rendering=\"crispEdges\" fill-opacity=\"0.6\" stroke=\"none\"",
        );
        let half = 0.5 * grid.dx;
        for j in 0..grid.ny {
            let y = grid.y0 + j as f64 * grid.dy;
            let mut i = 0;
            while i < grid.nx {
                let band = band_of(grid.value(i, j), levels);
                let mut end = i + 1;
                while end < grid.nx && band_of(grid.value(end, j), levels) == band {
                    end += 1;
                }
                let fill = match band {
                    Band::Skip => None,
                    Band::Blocked => Some(BLOCKED_FILL.to_owned()),
                    Band::Level(b) => Some(band_color(b, levels.len()).hex()),
                };
                if let Some(fill) = fill {
                    let x_left = grid.x0 + i as f64 * grid.dx - half;
                    let x_right = grid.x0 + (end - 1) as f64 * grid.dx + half;
                    svg.rect(
                        view.x(x_left),
                        view.y(y + half),
                        view.len(x_right - x_left),
                        view.len(grid.dy),
                        &format!("fill=\"{fill}\""),
                    );
                }
                i = end;
            }
        }
        svg.close_group();
    }

    // Contour lines.
    svg.open_group(
        "id=\"contours\" clip-path=\"url(#world-clip)\" fill=\"none\" stroke=\"#303030\" stroke-opacity=\"0.55\" stroke-width=\"0.8\"",
    );
    for line in lines {
        let closed = line.points.len() > 2 && line.points.first() == line.points.last();
        let pixels: Vec<(f64, f64)> = line.points.iter().map(|p| view.p(*p)).collect();
        svg.path(&pixels, closed, "class=\"contour\"");
    }
    svg.close_group();

    // World.
    svg.circle(
        cx,
        cy,
        world_px,
        "id=\"world-boundary\" class=\"world-boundary\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1.6\"",
    );
    if let Some(r) = geometry.free_world_radius {
        svg.circle(
            cx,
            cy,
            view.len(r),
            "id=\"world-free-boundary\" class=\"world-free-boundary\" fill=\"none\" stroke=\"#000000\" stroke-width=\"1\" stroke-dasharray=\"6 4\"",
        );
    }

    // Obstacles.
    for (i, o) in geometry.obstacles.iter().enumerate() {
        let (ox, oy) = view.p(o.center);
        match o.slice_radius {
            Some(r) => svg.circle(
                ox,
                oy,
                view.len(r),
                &format!(
                    "id=\"obstacle-belief-{i}\" class=\"obstacle-belief\" fill=\"{BELIEF_FILL}\" fill-opacity=\"0.4\" stroke=\"#404040\" stroke-width=\"1\""
                ),
            ),
            None => svg.circle(
                ox,
                oy,
                view.len(o.radius),
                &format!(
                    "id=\"obstacle-belief-{i}\" class=\"obstacle-belief off-slice\" fill=\"none\" stroke=\"#404040\" stroke-width=\"1\" stroke-dasharray=\"3 3\""
                ),
            ),
        }
        if let Some(r) = o.delta_radius {
            svg.circle(
                ox,
                oy,
                view.len(r),
                &format!(
                    "id=\"delta-boundary-{i}\" class=\"delta-boundary\" fill=\"none\" stroke=\"{DELTA_STROKE}\" stroke-width=\"1.4\" stroke-dasharray=\"7 4\""
                ),
            );
        }
        if let Some(r) = o.nf_radius {
            svg.circle(
                ox,
                oy,
                view.len(r),
                &format!(
                    "id=\"nf-inflated-{i}\" class=\"nf-inflated\" fill=\"none\" stroke=\"{NF_STROKE}\" stroke-width=\"1.4\" stroke-dasharray=\"2 3\""
                ),
            );
        }
    }
    for (i, disc) in spec.true_obstacles.iter().enumerate() {
        let (ox, oy) = view.p(disc.center);
        svg.circle(
            ox,
            oy,
            view.len(disc.radius),
            &format!("id=\"obstacle-true-{i}\" class=\"obstacle-true\" fill=\"{TRUE_FILL}\""),
        );
    }

    // Robot at the start.
    if let Some(start) = spec.start {
        let (sx, sy) = view.p(start);
        svg.circle(
            sx,
            sy,
            view.len(geometry.robot_radius),
            &format!(
                "id=\"robot\" class=\"robot\" fill=\"{ROBOT_FILL}\" fill-opacity=\"0.35\" stroke=\"{ROBOT_FILL}\" stroke-width=\"1\""
            ),
        );
    }

    // Paths.
    for (i, path) in spec.paths.iter().enumerate() {
        let pixels: Vec<(f64, f64)> = path.points.iter().map(|p| view.p(*p)).collect();
        let dash = if path.dashed {
            " stroke-dasharray=\"9 5\""
        } else {
            ""
        };
        svg.path(
            &pixels,
            false,
            &format!(
                "id=\"trajectory-{i}\" class=\"trajectory\" fill=\"none\" stroke=\"{}\" stroke-width=\"2.2\" stroke-linecap=\"round\" stroke-linejoin=\"round\"{dash}",
                path.color.hex()
            ),
        );
    }

    // Start and target markers.
    if let Some(start) = spec.start {
        let (sx, sy) = view.p(start);
        svg.circle(sx, sy, 4.5, "id=\"start\" class=\"start\" fill=\"#000000\"");
        svg.text(
            sx + 7.0,
            sy - 7.0,
            "S",
            "font-size=\"14\" font-weight=\"bold\" fill=\"#000000\"",
        );
    }
    let (tx, ty) = view.p(geometry.target);
    target_marker(&mut svg, tx, ty, "id=\"target\" class=\"target\"");
    svg.text(
        tx + 8.0,
        ty - 8.0,
        "T",
        "font-size=\"14\" font-weight=\"bold\" fill=\"#000000\"",
    );

    frame(&mut svg, &view);
    legend(&mut svg, spec, geometry, levels);
    svg.finish()
}

/// ⊗: a circle with a diagonal cross (lines and a circle, no `<path>`).
fn target_marker(svg: &mut SvgWriter, x: f64, y: f64, attrs: &str) {
    svg.circle(
        x,
        y,
        6.0,
        &format!("{attrs} fill=\"#ffffff\" stroke=\"#000000\" stroke-width=\"1.5\""),
    );
    let d = 6.0 * std::f64::consts::FRAC_1_SQRT_2;
    let style = "stroke=\"#000000\" stroke-width=\"1.5\"";
    svg.line(x - d, y - d, x + d, y + d, style);
    svg.line(x - d, y + d, x + d, y - d, style);
}

/// Plot frame with ticks on the bottom and left.
fn frame(svg: &mut SvgWriter, view: &View) {
    svg.rect(
        PLOT_LEFT,
        PLOT_TOP,
        PLOT_SIDE,
        PLOT_SIDE,
        "fill=\"none\" stroke=\"#000000\" stroke-width=\"1\"",
    );
    let side = PLOT_SIDE / view.scale;
    let (xmin, ymax) = (view.xmin, view.ymax);
    let ticks_x = axis::nice_ticks(xmin, xmin + side, 6);
    let ticks_y = axis::nice_ticks(ymax - side, ymax, 6);
    let label = "font-size=\"11\" fill=\"#000000\"";
    let bottom = PLOT_TOP + PLOT_SIDE;
    for t in &ticks_x.values {
        let x = view.x(*t);
        svg.line(x, bottom, x, bottom + 5.0, "stroke=\"#000000\"");
        svg.text(
            x,
            bottom + 18.0,
            &ticks_x.format(*t),
            &format!("{label} text-anchor=\"middle\""),
        );
    }
    for t in &ticks_y.values {
        let y = view.y(*t);
        svg.line(PLOT_LEFT - 5.0, y, PLOT_LEFT, y, "stroke=\"#000000\"");
        svg.text(
            PLOT_LEFT - 8.0,
            y + 4.0,
            &ticks_y.format(*t),
            &format!("{label} text-anchor=\"end\""),
        );
    }
    svg.text(
        PLOT_LEFT + PLOT_SIDE / 2.0,
        bottom + 36.0,
        "x",
        "font-size=\"12\" font-style=\"italic\" text-anchor=\"middle\" fill=\"#000000\"",
    );
    let mid = PLOT_TOP + PLOT_SIDE / 2.0;
    svg.text(
        16.0,
        mid,
        "y",
        &format!(
            "font-size=\"12\" font-style=\"italic\" text-anchor=\"middle\" fill=\"#000000\" transform=\"rotate(-90 16 {})\"",
            num(mid)
        ),
    );
}

fn legend(svg: &mut SvgWriter, spec: &FieldFigure, geometry: &Geometry, levels: &[f64]) {
    let x = PLOT_LEFT + PLOT_SIDE + 24.0;
    let mut y = PLOT_TOP + 8.0;
    let text = "font-size=\"12\" fill=\"#000000\"";
    let small = "font-size=\"10.5\" fill=\"#303030\"";
    svg.open_group("id=\"legend\"");
    for path in &spec.paths {
        let dash = if path.dashed {
            " stroke-dasharray=\"9 5\""
        } else {
            ""
        };
        svg.line(
            x,
            y,
            x + 30.0,
            y,
            &format!(
                "stroke=\"{}\" stroke-width=\"2.2\" stroke-linecap=\"round\"{dash}",
                path.color.hex()
            ),
        );
        svg.text(x + 38.0, y + 4.0, &path.label, text);
        y += 20.0;
    }
    if spec.start.is_some() {
        svg.circle(x + 15.0, y, 4.5, "fill=\"#000000\"");
        svg.text(x + 38.0, y + 4.0, "S: start (robot disc)", text);
        y += 20.0;
    }
    target_marker(svg, x + 15.0, y, "");
    svg.text(x + 38.0, y + 4.0, "T: target", text);
    y += 20.0;
    if !geometry.obstacles.is_empty() {
        svg.circle(
            x + 15.0,
            y,
            7.0,
            &format!("fill=\"{BELIEF_FILL}\" fill-opacity=\"0.4\" stroke=\"#404040\""),
        );
        svg.text(x + 38.0, y + 4.0, "believed obstacle (mean)", text);
        y += 20.0;
        if geometry.obstacles.iter().any(|o| o.slice_radius.is_none()) {
            svg.circle(
                x + 15.0,
                y,
                7.0,
                "fill=\"none\" stroke=\"#404040\" stroke-dasharray=\"3 3\"",
            );
            svg.text(x + 38.0, y + 4.0, "obstacle off the slice", text);
            y += 20.0;
        }
        if geometry.obstacles.iter().any(|o| o.delta_radius.is_some()) {
            svg.circle(
                x + 15.0,
                y,
                7.0,
                &format!(
                    "fill=\"none\" stroke=\"{DELTA_STROKE}\" stroke-width=\"1.4\" stroke-dasharray=\"4 2\""
                ),
            );
            svg.text(x + 38.0, y + 4.0, "Δ-boundary (p = level)", text);
            y += 20.0;
        }
        if geometry.obstacles.iter().any(|o| o.nf_radius.is_some()) {
            svg.circle(
                x + 15.0,
                y,
                7.0,
                &format!(
                    "fill=\"none\" stroke=\"{NF_STROKE}\" stroke-width=\"1.4\" stroke-dasharray=\"2 2\""
                ),
            );
            svg.text(x + 38.0, y + 4.0, "NF inflated radius", text);
            y += 20.0;
        }
    }
    if !spec.true_obstacles.is_empty() {
        svg.circle(x + 15.0, y, 7.0, &format!("fill=\"{TRUE_FILL}\""));
        svg.text(x + 38.0, y + 4.0, "true obstacle", text);
        y += 20.0;
    }
    svg.line(x, y, x + 30.0, y, "stroke=\"#000000\" stroke-width=\"1.6\"");
    svg.text(x + 38.0, y + 4.0, "world boundary", text);
    y += 20.0;
    if geometry.free_world_radius.is_some() {
        svg.line(
            x,
            y,
            x + 30.0,
            y,
            "stroke=\"#000000\" stroke-width=\"1\" stroke-dasharray=\"6 4\"",
        );
        svg.text(x + 38.0, y + 4.0, "free world (robot centre)", text);
        y += 20.0;
    }

    // Contour description and colour bar.
    y += 8.0;
    let field_name = match spec.field {
        FieldKind::Pnf => "PNF",
        FieldKind::Nf => "NF",
    };
    svg.raw(&format!(
        "<text x=\"{}\" y=\"{}\" {text}>{} contours of L = ln(β/γ<tspan baseline-shift=\"super\" font-size=\"8\">k</tspan>)</text>\n",
        num(x),
        num(y),
        field_name
    ));
    y += 16.0;
    svg.text(
        x,
        y,
        &format!(
            "φ = (1 + e^L)^(−1/k), k = {}",
            escape(&format!("{}", geometry.k))
        ),
        small,
    );
    y += 14.0;
    svg.text(x, y, "levels: equal-area quantiles of L", small);
    y += 14.0;
    if let Some(z) = geometry.slice {
        svg.text(x, y, &format!("slice z = {}", num(z)), small);
        y += 14.0;
    }
    if levels.is_empty() {
        svg.text(x, y + 4.0, "(no free grid nodes)", small);
    } else {
        y += 6.0;
        let bands = levels.len() + 1;
        let band_height = (200.0 / bands as f64).clamp(8.0, 16.0);
        // Highest L (near the target) on top.
        for b in (0..bands).rev() {
            let top = y + (bands - 1 - b) as f64 * band_height;
            svg.rect(
                x,
                top,
                18.0,
                band_height,
                &format!(
                    "fill=\"{}\" fill-opacity=\"0.6\" stroke=\"none\"",
                    band_color(b, levels.len()).hex()
                ),
            );
        }
        svg.rect(
            x,
            y,
            18.0,
            band_height * bands as f64,
            "fill=\"none\" stroke=\"#303030\" stroke-width=\"0.6\"",
        );
        // Level m separates band m and band m + 1.
        let every = levels.len().div_ceil(8);
        for (m, level) in levels.iter().enumerate() {
            if m % every != 0 && m + 1 != levels.len() {
                continue;
            }
            let boundary = y + (bands - 1 - m) as f64 * band_height;
            svg.line(x + 18.0, boundary, x + 22.0, boundary, "stroke=\"#303030\"");
            svg.text(
                x + 25.0,
                boundary + 3.5,
                &format!("L = {}", format_level(*level)),
                small,
            );
        }
        let bottom = y + band_height * bands as f64 + 12.0;
        svg.rect(
            x,
            bottom,
            18.0,
            10.0,
            &format!("fill=\"{BLOCKED_FILL}\" stroke=\"#303030\" stroke-width=\"0.6\""),
        );
        svg.text(x + 25.0, bottom + 9.0, "outside the free set", small);
    }
    svg.close_group();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_increasing_quantiles() {
        let values: Vec<f64> = (0..101).map(f64::from).collect();
        assert_eq!(choose_levels(&values, 4), vec![13.0, 38.0, 63.0, 88.0]);
        let constant = vec![1.0; 10];
        assert_eq!(choose_levels(&constant, 5), vec![1.0]);
        assert!(choose_levels(&[f64::NAN, f64::NEG_INFINITY], 3).is_empty());
    }

    #[test]
    fn phi_matches_the_direct_formula() {
        for (l, k) in [(-3.0, 2.0), (0.0, 1.0), (5.0, 4.0)] {
            let direct = (1.0 + f64::exp(l)).powf(-1.0 / k);
            assert!((phi_of(l, k) - direct).abs() < 1e-15);
        }
    }

    #[test]
    fn cross_sections() {
        assert_eq!(cut(2.0, 0.0), Some(2.0));
        assert_eq!(cut(2.0, 2.0), None);
        assert!((cut(5.0, 3.0).unwrap_or(0.0) - 4.0).abs() < 1e-15);
    }

    #[test]
    fn colormap_ends() {
        assert_eq!(viridis(0.0), Rgb(68, 1, 84));
        assert_eq!(viridis(1.0), Rgb(253, 231, 37));
        assert_eq!(viridis(f64::NAN), Rgb(68, 1, 84));
    }
}
