//! Marching squares: iso-lines of a scalar field sampled on a regular grid.
//!
//! [`marching_squares`] walks every grid cell, places a crossing point on
//! each cell edge whose end values straddle the level (linear
//! interpolation), connects the crossings inside the cell (saddle cells are
//! resolved by the mean of the four corners) and finally chains the
//! segments into polylines through the shared edges. The chaining visits
//! cells and edges in index order, so the output is deterministic.
//!
//! Non-finite samples are allowed: `+∞` counts as above every level, `−∞`
//! and NaN as below; a crossing next to such a sample is put at the middle
//! of the edge (its true position is unknown within the cell).

use std::collections::BTreeMap;

/// A scalar field sampled at the nodes of a regular grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// `x` of the first node column.
    pub x0: f64,
    /// `y` of the first node row.
    pub y0: f64,
    /// Node spacing along `x`, `> 0`.
    pub dx: f64,
    /// Node spacing along `y`, `> 0`.
    pub dy: f64,
    /// Number of node columns, `≥ 2` for any contour.
    pub nx: usize,
    /// Number of node rows, `≥ 2` for any contour.
    pub ny: usize,
    /// Row-major samples: `values[j * nx + i]` is the value at
    /// `(x0 + i dx, y0 + j dy)`; must hold `nx * ny` values.
    pub values: Vec<f64>,
}

impl Grid {
    /// The value at node `(i, j)` (NaN outside the grid).
    pub fn value(&self, i: usize, j: usize) -> f64 {
        if i < self.nx && j < self.ny {
            self.values
                .get(j * self.nx + i)
                .copied()
                .unwrap_or(f64::NAN)
        } else {
            f64::NAN
        }
    }

    /// The position of node `(i, j)`.
    pub fn point(&self, i: usize, j: usize) -> [f64; 2] {
        [self.x0 + i as f64 * self.dx, self.y0 + j as f64 * self.dy]
    }
}

fn above(value: f64, level: f64) -> bool {
    // NaN compares false: below.
    value >= level
}

/// Edge identifiers: horizontal edge (i, j)–(i+1, j) is `2 (j nx + i)`,
/// vertical edge (i, j)–(i, j+1) is `2 (j nx + i) + 1`.
fn horizontal(nx: usize, i: usize, j: usize) -> usize {
    2 * (j * nx + i)
}

fn vertical(nx: usize, i: usize, j: usize) -> usize {
    2 * (j * nx + i) + 1
}

/// The crossing of `level` on the edge from `a` (value `va`) to `b` (`vb`).
fn crossing(a: [f64; 2], b: [f64; 2], va: f64, vb: f64, level: f64) -> [f64; 2] {
    let t = if va.is_finite() && vb.is_finite() && va != vb {
        ((level - va) / (vb - va)).clamp(0.0, 1.0)
    } else {
        0.5
    };
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// The iso-lines `value = level` of `grid` as polylines in grid
/// coordinates. A closed loop repeats its first point at the end. Returns
/// nothing for a grid with fewer than two rows or columns, a non-finite
/// level, or a `values` vector of the wrong length.
pub fn marching_squares(grid: &Grid, level: f64) -> Vec<Vec<[f64; 2]>> {
    let (nx, ny) = (grid.nx, grid.ny);
    if nx < 2 || ny < 2 || !level.is_finite() || grid.values.len() != nx * ny {
        return Vec::new();
    }
    let mut points: BTreeMap<usize, [f64; 2]> = BTreeMap::new();
    let mut segments: Vec<(usize, usize)> = Vec::new();
    let mut edge_point = |id: usize, a: (usize, usize), b: (usize, usize)| {
        points.entry(id).or_insert_with(|| {
            crossing(
                grid.point(a.0, a.1),
                grid.point(b.0, b.1),
                grid.value(a.0, a.1),
                grid.value(b.0, b.1),
                level,
            )
        });
        id
    };
    for j in 0..ny - 1 {
        for i in 0..nx - 1 {
            let v = [
                grid.value(i, j),
                grid.value(i + 1, j),
                grid.value(i + 1, j + 1),
                grid.value(i, j + 1),
            ];
            let up = v.map(|value| above(value, level));
            let case = usize::from(up[0])
                | usize::from(up[1]) << 1
                | usize::from(up[2]) << 2
                | usize::from(up[3]) << 3;
            if case == 0 || case == 15 {
                continue;
            }
            // Cell edges in the order bottom, right, top, left.
            let bottom = (0usize, up[0] != up[1]);
            let right = (1usize, up[1] != up[2]);
            let top = (2usize, up[3] != up[2]);
            let left = (3usize, up[0] != up[3]);
            let mut id = |edge: usize| match edge {
                0 => edge_point(horizontal(nx, i, j), (i, j), (i + 1, j)),
                1 => edge_point(vertical(nx, i + 1, j), (i + 1, j), (i + 1, j + 1)),
                2 => edge_point(horizontal(nx, i, j + 1), (i, j + 1), (i + 1, j + 1)),
                _ => edge_point(vertical(nx, i, j), (i, j), (i, j + 1)),
            };
            if case == 5 || case == 10 {
                let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
                let centre_up = if finite.len() == 4 {
                    above(finite.iter().sum::<f64>() / 4.0, level)
                } else {
                    // With an infinite corner, the infinite side dominates.
                    v.contains(&f64::INFINITY)
                };
                // Which corners are cut off alone: the ones of the minority
                // state at the centre.
                let pairs = match (case, centre_up) {
                    // c0, c2 above and joined: isolate c1 (bottom, right), c3 (top, left).
                    (5, true) | (10, false) => [(0, 1), (2, 3)],
                    // Otherwise isolate c0 (bottom, left) and c2 (right, top).
                    _ => [(0, 3), (1, 2)],
                };
                for (a, b) in pairs {
                    let (ia, ib) = (id(a), id(b));
                    segments.push((ia, ib));
                }
            } else {
                let crossed: Vec<usize> = [bottom, right, top, left]
                    .iter()
                    .filter(|(_, c)| *c)
                    .map(|(e, _)| *e)
                    .collect();
                if let [a, b] = crossed[..] {
                    let (ia, ib) = (id(a), id(b));
                    segments.push((ia, ib));
                }
            }
        }
    }
    chain(&segments, &points)
}

/// Chains segments that share edge points into polylines.
fn chain(segments: &[(usize, usize)], points: &BTreeMap<usize, [f64; 2]>) -> Vec<Vec<[f64; 2]>> {
    let mut incident: BTreeMap<usize, Vec<usize>> = BTreeMap::new();
    for (s, (a, b)) in segments.iter().enumerate() {
        incident.entry(*a).or_default().push(s);
        incident.entry(*b).or_default().push(s);
    }
    let mut used = vec![false; segments.len()];
    let mut lines = Vec::new();
    let walk = |start_edge: usize, used: &mut [bool]| -> Option<Vec<[f64; 2]>> {
        let mut ids = vec![start_edge];
        let mut current = start_edge;
        loop {
            let next_segment = incident
                .get(&current)
                .and_then(|list| list.iter().copied().find(|s| !used[*s]));
            let Some(s) = next_segment else { break };
            used[s] = true;
            let (a, b) = segments[s];
            current = if a == current { b } else { a };
            ids.push(current);
        }
        if ids.len() < 2 {
            return None;
        }
        Some(
            ids.iter()
                .filter_map(|id| points.get(id).copied())
                .collect(),
        )
    };
    // Open chains start at edge points with a single segment (the grid border).
    let ends: Vec<usize> = incident
        .iter()
        .filter(|(_, list)| list.len() == 1)
        .map(|(id, _)| *id)
        .collect();
    for id in ends {
        if let Some(line) = walk(id, &mut used) {
            lines.push(line);
        }
    }
    // What is left are closed loops.
    for s in 0..segments.len() {
        if !used[s] {
            if let Some(line) = walk(segments[s].0, &mut used) {
                lines.push(line);
            }
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    fn radial_grid(n: usize) -> Grid {
        let (x0, dx) = (-1.0, 2.0 / (n as f64 - 1.0));
        let mut values = Vec::with_capacity(n * n);
        for j in 0..n {
            for i in 0..n {
                let (x, y) = (x0 + i as f64 * dx, x0 + j as f64 * dx);
                values.push((x * x + y * y).sqrt());
            }
        }
        Grid {
            x0,
            y0: x0,
            dx,
            dy: dx,
            nx: n,
            ny: n,
            values,
        }
    }

    #[test]
    fn a_cone_gives_one_closed_circle() {
        let grid = radial_grid(41);
        let lines = marching_squares(&grid, 0.5);
        assert_eq!(lines.len(), 1);
        let line = &lines[0];
        assert_eq!(line.first(), line.last(), "closed");
        for p in line {
            let r = (p[0] * p[0] + p[1] * p[1]).sqrt();
            assert!((r - 0.5).abs() < 0.01, "r = {r}");
        }
    }

    #[test]
    fn a_circle_cut_by_the_border_is_open() {
        let grid = radial_grid(21);
        let lines = marching_squares(&grid, 1.2);
        assert_eq!(lines.len(), 4, "four arcs in the corners");
        for line in &lines {
            assert_ne!(line.first(), line.last());
        }
    }

    #[test]
    fn degenerate_inputs_give_nothing() {
        let mut grid = radial_grid(5);
        assert!(marching_squares(&grid, f64::NAN).is_empty());
        assert!(marching_squares(&grid, 10.0).is_empty());
        grid.values.pop();
        assert!(marching_squares(&grid, 0.5).is_empty());
    }

    #[test]
    fn infinite_samples_are_handled() {
        let mut grid = radial_grid(21);
        // The centre node becomes −∞, the corners +∞.
        let centre = 10 * 21 + 10;
        grid.values[centre] = f64::NEG_INFINITY;
        grid.values[0] = f64::INFINITY;
        let lines = marching_squares(&grid, 0.05);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].iter().all(|p| p.iter().all(|c| c.is_finite())));
    }
}
