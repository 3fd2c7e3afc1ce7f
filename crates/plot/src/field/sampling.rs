//! The grid of `L = ln(β/γ^k)` values behind the contours: the field
//! sampled at every grid node within one cell of the world disc (in the
//! plot plane of a 3-D scene), the contour levels (equal-area quantiles of
//! `L`), and the contour polylines at those levels ([`ContourLine`]).

use super::geometry::Geometry;
use super::spec::{FieldFigure, FieldKind, PlotScene};
use crate::PlotError;
use crate::contour::{Grid, marching_squares};
use nalgebra::{SVector, Vector2, Vector3};
use pnf_core::field::{FieldSample, NavigationField, NfField, PnfField};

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

/// The sampled grid (`NaN` at nodes not sampled, more than a cell outside
/// the world; `−∞` outside the free set) and the contour levels, strictly
/// increasing.
pub(super) struct Sampled {
    /// `L` at the grid nodes.
    pub(super) grid: Grid,
    /// The contour levels of `L`.
    pub(super) levels: Vec<f64>,
}

/// Samples `spec`'s field over the world of `geometry` and picks the levels.
pub(super) fn sample(spec: &FieldFigure, geometry: &Geometry) -> Result<Sampled, PlotError> {
    let resolution = spec.contours.resolution;
    let rho = geometry.world_radius;
    let mut grid = world_grid(rho, resolution, 2.0 * rho / resolution as f64);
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

/// The figure's grid over the world square `[−ρ, ρ]²`: `resolution + 1`
/// nodes per side, spacing `step`, every value `NaN`.
pub(super) fn world_grid(rho: f64, resolution: usize, step: f64) -> Grid {
    let n = resolution + 1;
    Grid {
        x0: -rho,
        y0: -rho,
        dx: step,
        dy: step,
        nx: n,
        ny: n,
        values: vec![f64::NAN; n * n],
    }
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

/// The polylines of every level, ordered by level.
pub(super) fn contour_lines(sampled: &Sampled, k: f64) -> Vec<ContourLine> {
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
}
