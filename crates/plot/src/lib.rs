//! # pnf-plot: figures of the Probability Navigation Function
//!
//! SVG figures written as text by this crate (no plotting dependency), and
//! PNG files rasterised from that SVG with [`resvg`]. The API takes
//! `pnf-core` types and plain vectors of points, so figures can be rebuilt
//! from any source of scenes and paths (scenario files, logs, tests).
//!
//! * [`field_figure`] ([`FieldFigure`]): contours of the PNF or NF over the
//!   world (as `L = ln(β/γ^k)`, since `φ` rounds to 1 almost everywhere in
//!   large worlds; [`field`] module docs), the world boundary, believed
//!   obstacles (translucent), their Δ-boundaries, optionally the true
//!   obstacles and the NF inflation, start and target markers, and any
//!   number of labelled paths with a legend: the paper's Fig. 3. 3-D scenes
//!   are shown as the x–y slice through the target.
//! * [`trials_figure`] ([`TrialsFigure`]): per controller, the failure rate
//!   with its Clopper–Pearson interval and a box plot of the path lengths.
//! * [`field_contours`]: the contour lines of a field figure as data;
//!   [`traced_delta_boundaries`]: the non-circular Δ-boundaries of
//!   anisotropic beliefs as data.
//! * [`colour`]: the colours of every figure, among them the controller
//!   colours for paths and trial categories ([`colour::PNF`],
//!   [`colour::NF`], and [`colour::PNF_TRUE`], [`colour::NF_TRUE`] for
//!   closed-loop true paths), so that a controller looks the same in the
//!   field and the trials figure.
//! * [`save`]: writes SVG text to `.svg`, or rasterises it to `.png`
//!   (chosen by the extension; anything else is an error naming the path);
//!   [`render_png`] returns the PNG bytes at any scale.
//!
//! Output is deterministic: the same spec gives the same bytes (numbers are
//! printed with two decimals, nothing depends on hashing or time).
//!
//! **Fonts in PNG output.** The SVG names `DejaVu Sans, Arial, Helvetica,
//! sans-serif`. Rasterising loads the system fonts once per process
//! (`fontdb`'s `load_system_fonts`: fontconfig directories, `/usr/share/fonts`,
//! …). On a machine without any font the text elements are silently left
//! out of the PNG (shapes, paths and colours are unaffected); the SVG always
//! contains the text.
//!
//! ```
//! use nalgebra::Vector2;
//! use pnf_core::field::{NfField, ObstacleBelief, PnfField, Robot, Scene};
//! use pnf_core::planner::{PlannerOptions, plan};
//! use pnf_core::threshold::Threshold;
//! use pnf_plot::{ContourOptions, FieldFigure, LabelledPath, colour, save};
//!
//! let scene = Scene {
//!     world_radius: 20.0,
//!     robot: Robot { radius: 1.0, std: 0.5 },
//!     obstacles: vec![ObstacleBelief { mean: Vector2::new(0.0, 1.0), radius: 2.0, std: 1.5 }],
//!     target: Vector2::new(12.0, 0.0),
//!     threshold: Threshold::MaxCollisionProbability(0.1),
//!     obstacle_thresholds: None,
//!     covariances: None,
//!     k: 4.0,
//! };
//! let start = Vector2::new(-12.0, 0.5);
//! let options = PlannerOptions { step: 0.5, ..PlannerOptions::default() };
//! let pnf_path = plan(&PnfField::new(&scene)?, &start, &options)?;
//! let nf_path = plan(&NfField::new(&scene)?, &start, &options)?;
//!
//! let mut figure = FieldFigure::new(scene);
//! figure.title = "PNF and NF paths".into();
//! figure.start = Some([start.x, start.y]);
//! figure.paths.push(LabelledPath::from_points("PNF", colour::PNF, &pnf_path.points));
//! figure.paths.push(LabelledPath::from_points("NF", colour::NF, &nf_path.points).dashed());
//! figure.contours = ContourOptions { resolution: 48, ..ContourOptions::default() };
//! let svg = pnf_plot::field_figure(&figure)?;
//! assert!(svg.contains("id=\"trajectory-1\""));
//!
//! let dir = std::env::temp_dir().join(format!("pnf-plot-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir)?;
//! save(&svg, &dir.join("field.svg"))?;
//! save(&svg, &dir.join("field.png"))?;
//! assert!(save(&svg, &dir.join("field.pdf")).is_err());
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod axis;
pub mod colour;
pub mod contour;
pub mod field;
pub mod frontier;
mod raster;
mod svg;
pub mod trials;

pub use colour::{PALETTE, Rgb};
pub use field::{
    ContourLine, ContourOptions, Disc, FieldFigure, FieldKind, LabelledPath, PlotScene,
    field_contours, field_figure, traced_delta_boundaries,
};
pub use frontier::{FrontierFigure, FrontierPoint, FrontierSeries, frontier_figure};
pub use raster::{render_png, save, save_scaled};
pub use trials::{BoxStats, ControllerTrials, TrialsFigure, trials_figure};

/// Re-exported for callers that inspect or rasterise the SVG themselves.
pub use resvg;

use std::path::PathBuf;
use thiserror::Error;

/// Why a figure could not be made or saved.
#[derive(Debug, Error)]
pub enum PlotError {
    /// A spec value is out of range; `field` is its path, e.g.
    /// `paths[1].points[3][0]`.
    #[error("{field}: {message}")]
    InvalidSpec {
        /// Path of the offending field.
        field: String,
        /// What is wrong with it.
        message: String,
    },
    /// The scene is invalid or a field could not be built or sampled.
    #[error(transparent)]
    Field(#[from] pnf_core::field::FieldError),
    /// A Δ-region or free-world radius could not be computed.
    #[error(transparent)]
    Threshold(#[from] pnf_core::threshold::ThresholdError),
    /// A confidence interval could not be computed.
    #[error(transparent)]
    Stats(#[from] pnf_core::stats::StatsError),
    /// The output path has an extension other than `.svg` or `.png`.
    #[error("cannot write {}: the file name must end in .svg or .png", path.display())]
    UnsupportedExtension {
        /// The path given.
        path: PathBuf,
    },
    /// The SVG text could not be parsed for rasterisation.
    #[error("cannot rasterise the SVG: {0}")]
    Svg(String),
    /// The raster could not be allocated or encoded.
    #[error("cannot make the PNG: {0}")]
    Png(String),
    /// Writing the output file failed.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
}

pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> PlotError {
    PlotError::InvalidSpec {
        field: field.into(),
        message: message.into(),
    }
}
