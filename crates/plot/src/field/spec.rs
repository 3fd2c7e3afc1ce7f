//! The public description of a field figure ([`FieldFigure`]): the scene,
//! which field is contoured, the paths, true obstacles and contouring
//! options, and the checks of a spec before anything is computed
//! ([`validate`]).

use crate::{PlotError, Rgb, invalid};
use nalgebra::SVector;
use pnf_core::field::Scene;

/// The scene of a field figure: planar, or spatial (plotted as the x–y
/// slice through the target, [module docs](super)).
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
    /// The Probability Navigation Function ([`PnfField`](pnf_core::field::PnfField)).
    #[default]
    Pnf,
    /// The inflated deterministic baseline ([`NfField`](pnf_core::field::NfField)).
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

/// Everything a field figure shows ([`field_figure`](super::field_figure)).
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

/// `p` has finite coordinates; the error names `field[axis]`.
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

/// The option ranges, finite points, non-empty paths and positive true
/// radii; the error names the offending field (the scene itself is checked
/// when its fields are built).
pub(super) fn validate(spec: &FieldFigure) -> Result<(), PlotError> {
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
