//! Field figures: contours of a navigation field over the world with the
//! beliefs, their Δ-boundaries, the true obstacles, start, target and
//! labelled paths (the paper's Fig. 3, PNF against NF).
//!
//! **What is contoured.** With world radii of tens of units `φ` is `1` to
//! within `1e-16` almost everywhere (`β/γ^k` is far below `1e-16`;
//! [`pnf_core::field`] module docs), so contours of `φ` itself would all
//! crowd around the target. The figure contours `L = ln(β/γ^k)` instead
//! ([`FieldSample::log_ratio`]), of which `φ = (1 + e^L)^{−1/k}` is a
//! decreasing function: the level sets are the same curves, only labelled
//! differently. The levels are the `(m + ½)/M` quantiles (`m = 0..M`) of
//! `L` over the grid nodes inside the world, so the bands between them
//! cover equal areas; the legend says so and gives the values of `L` on a
//! colour bar.
//!
//! **Geometry drawn.** The world boundary (`ρ_0`) and the free world of the
//! robot centre (PNF: `Q_in = Δ_0`, from [`complement_level_radius`]; NF:
//! the inflated `ρ_0 − r_r − z σ_r`), every believed obstacle as a
//! translucent disc of its radius at its mean, its Δ-boundary (the circle
//! where the collision probability of the robot centre equals the
//! obstacle's level `ℓ_i`, from [`level_radius`] with the levels of
//! [`PnfField::obstacle_levels`]; absent if the obstacle never binds),
//! optionally the NF baseline's inflated circles `R_i + z s_i`, the true
//! obstacles (solid), the robot disc at the start, the start `S`, the
//! target `T` (⊗) and the paths. Where a belief carries a full covariance
//! the Δ-boundary (and, for an anisotropic robot belief, the free world's
//! boundary) is no circle: it is traced as the level set `p_i = ℓ_i` of the
//! PNF's probabilities on the contour grid ([`traced_delta_boundaries`]).
//!
//! **3-D scenes** ([`PlotScene::Spatial`]) are shown in the plane
//! `z = z_target`: the field is sampled at `(x, y, z_target)`, spheres are
//! drawn as their cross-sections with that plane (`√(r² − Δz²)`), a believed
//! obstacle that the plane misses is drawn as its dashed x–y outline, and
//! Δ-boundaries or inflated spheres that the plane misses are left out.
//! Paths and true obstacles are given in the plot's x–y coordinates
//! (project them, e.g. with [`LabelledPath::from_points`]).
//!
//! **Parts.** The spec and its checks (`spec`), the scene as drawn
//! (`geometry`: slicing, Δ-boundary, inflated and free-world radii), the
//! grid of `L` values, levels and contour lines (`sampling`), the SVG of
//! the plot (`render`) and its legend (`legend`); the colours are
//! [`crate::colour`]'s.
//!
//! [`FieldSample::log_ratio`]: pnf_core::field::FieldSample::log_ratio
//! [`complement_level_radius`]: pnf_core::threshold::complement_level_radius
//! [`level_radius`]: pnf_core::threshold::level_radius
//! [`PnfField::obstacle_levels`]: pnf_core::field::PnfField::obstacle_levels

mod geometry;
mod legend;
mod render;
mod sampling;
mod spec;

pub use sampling::ContourLine;
pub use spec::{ContourOptions, Disc, FieldFigure, FieldKind, LabelledPath, PlotScene};

use crate::PlotError;

/// The contour lines that [`field_figure`] draws, in scene coordinates,
/// ordered by level. Fails like [`field_figure`].
pub fn field_contours(spec: &FieldFigure) -> Result<Vec<ContourLine>, PlotError> {
    spec::validate(spec)?;
    let geometry = geometry::geometry(spec)?;
    let sampled = sampling::sample(spec, &geometry)?;
    Ok(sampling::contour_lines(&sampled, geometry.k))
}

/// The Δ-boundaries that [`field_figure`] traces, per believed obstacle in
/// scene order: the polylines of `p_i = ℓ_i` (plot-plane coordinates) for
/// an anisotropic term, empty for one whose boundary is drawn as a circle
/// or not at all. Fails like [`field_figure`].
pub fn traced_delta_boundaries(spec: &FieldFigure) -> Result<Vec<Vec<Vec<[f64; 2]>>>, PlotError> {
    spec::validate(spec)?;
    let geometry = geometry::geometry(spec)?;
    Ok(geometry
        .obstacles
        .into_iter()
        .map(|o| o.delta_outline)
        .collect())
}

/// The field figure as SVG text (module docs for what is drawn). Same
/// input, same bytes.
///
/// Fails if the scene is invalid, a field cannot be built or sampled
/// ([`PlotError::Field`]), a Δ-region radius cannot be computed, or the
/// spec has an out-of-range option or a non-finite point
/// ([`PlotError::InvalidSpec`], naming the field).
pub fn field_figure(spec: &FieldFigure) -> Result<String, PlotError> {
    spec::validate(spec)?;
    let geometry = geometry::geometry(spec)?;
    let sampled = sampling::sample(spec, &geometry)?;
    let lines = sampling::contour_lines(&sampled, geometry.k);
    Ok(render::render(spec, &geometry, &sampled, &lines))
}
