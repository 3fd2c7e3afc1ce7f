//! The SVG of a field figure: the page layout, the scene → pixel
//! transform of the plot square ([`View`]), the filled contour bands and
//! contour lines, the world and free-world boundaries, believed and true
//! obstacles with their Δ-boundaries and NF inflation, the robot, paths,
//! start and target markers, and the frame with its ticks; the legend is
//! [`legend`](super::legend).

use super::geometry::Geometry;
use super::legend::legend;
use super::sampling::{ContourLine, Sampled};
use super::spec::FieldFigure;
use crate::axis;
use crate::colour::{
    BELIEF, BELIEF_OUTLINE, BLOCKED, CONTOUR, DELTA_BOUNDARY, INK, NF_INFLATION, PAPER, ROBOT,
    TRUTH, contour_band,
};
use crate::svg::{SvgWriter, num};

/// Left edge of the plot square.
pub(super) const PLOT_LEFT: f64 = 56.0;
/// Top edge of the plot square.
pub(super) const PLOT_TOP: f64 = 48.0;
/// Side of the plot square; the legend starts 24 px to its right.
pub(super) const PLOT_SIDE: f64 = 560.0;
const LEGEND_WIDTH: f64 = 250.0;
const HEIGHT: f64 = PLOT_TOP + PLOT_SIDE + 44.0;
const WIDTH: f64 = PLOT_LEFT + PLOT_SIDE + 24.0 + LEGEND_WIDTH;

/// Scene → pixel transform of the plot square.
struct View {
    xmin: f64,
    ymax: f64,
    scale: f64,
}

impl View {
    /// Pixel x of scene `x`.
    fn x(&self, x: f64) -> f64 {
        PLOT_LEFT + (x - self.xmin) * self.scale
    }
    /// Pixel y of scene `y` (upwards in the scene, downwards on the page).
    fn y(&self, y: f64) -> f64 {
        PLOT_TOP + (self.ymax - y) * self.scale
    }
    /// Pixel coordinates of a scene point.
    fn p(&self, p: [f64; 2]) -> (f64, f64) {
        (self.x(p[0]), self.y(p[1]))
    }
    /// Pixel length of a scene length.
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

/// What a grid node is filled with.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Band {
    /// Not sampled (outside the world): nothing.
    Skip,
    /// Outside the free set (`L = −∞`).
    Blocked,
    /// Between contour levels `m − 1` and `m`.
    Level(usize),
}

/// The band of a sampled `value` among the increasing `levels`.
fn band_of(value: f64, levels: &[f64]) -> Band {
    if value.is_nan() {
        Band::Skip
    } else if value == f64::NEG_INFINITY {
        Band::Blocked
    } else {
        Band::Level(levels.partition_point(|&l| l <= value))
    }
}

/// The whole figure as SVG text.
pub(super) fn render(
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
            &format!("font-size=\"17\" font-weight=\"bold\" fill=\"{INK}\""),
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
                    Band::Blocked => Some(BLOCKED.hex()),
                    Band::Level(b) => Some(contour_band(b, levels.len()).hex()),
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
        &format!("id=\"contours\" clip-path=\"url(#world-clip)\" fill=\"none\" stroke=\"{CONTOUR}\" stroke-opacity=\"0.55\" stroke-width=\"0.8\""),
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
        &format!("id=\"world-boundary\" class=\"world-boundary\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1.6\""),
    );
    for (part, line) in geometry.free_world_outline.iter().enumerate() {
        let closed = line.len() > 2 && line.first() == line.last();
        let pixels: Vec<(f64, f64)> = line.iter().map(|p| view.p(*p)).collect();
        svg.path(
            &pixels,
            closed,
            &format!("id=\"world-free-boundary-{part}\" class=\"world-free-boundary traced\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1\" stroke-dasharray=\"6 4\""),
        );
    }
    if let Some(r) = geometry.free_world_radius {
        svg.circle(
            cx,
            cy,
            view.len(r),
            &format!("id=\"world-free-boundary\" class=\"world-free-boundary\" fill=\"none\" stroke=\"{INK}\" stroke-width=\"1\" stroke-dasharray=\"6 4\""),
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
                    "id=\"obstacle-belief-{i}\" class=\"obstacle-belief\" fill=\"{BELIEF}\" fill-opacity=\"0.4\" stroke=\"{BELIEF_OUTLINE}\" stroke-width=\"1\""
                ),
            ),
            None => svg.circle(
                ox,
                oy,
                view.len(o.radius),
                &format!(
                    "id=\"obstacle-belief-{i}\" class=\"obstacle-belief off-slice\" fill=\"none\" stroke=\"{BELIEF_OUTLINE}\" stroke-width=\"1\" stroke-dasharray=\"3 3\""
                ),
            ),
        }
        if let Some(r) = o.delta_radius {
            svg.circle(
                ox,
                oy,
                view.len(r),
                &format!(
                    "id=\"delta-boundary-{i}\" class=\"delta-boundary\" fill=\"none\" stroke=\"{DELTA_BOUNDARY}\" stroke-width=\"1.4\" stroke-dasharray=\"7 4\""
                ),
            );
        }
        for (part, line) in o.delta_outline.iter().enumerate() {
            let closed = line.len() > 2 && line.first() == line.last();
            let pixels: Vec<(f64, f64)> = line.iter().map(|p| view.p(*p)).collect();
            svg.path(
                &pixels,
                closed,
                &format!(
                    "id=\"delta-boundary-{i}-{part}\" class=\"delta-boundary traced\" fill=\"none\" stroke=\"{DELTA_BOUNDARY}\" stroke-width=\"1.4\" stroke-dasharray=\"7 4\""
                ),
            );
        }
        if let Some(r) = o.nf_radius {
            svg.circle(
                ox,
                oy,
                view.len(r),
                &format!(
                    "id=\"nf-inflated-{i}\" class=\"nf-inflated\" fill=\"none\" stroke=\"{NF_INFLATION}\" stroke-width=\"1.4\" stroke-dasharray=\"2 3\""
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
            &format!("id=\"obstacle-true-{i}\" class=\"obstacle-true\" fill=\"{TRUTH}\""),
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
                "id=\"robot\" class=\"robot\" fill=\"{ROBOT}\" fill-opacity=\"0.35\" stroke=\"{ROBOT}\" stroke-width=\"1\""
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
        svg.circle(
            sx,
            sy,
            4.5,
            &format!("id=\"start\" class=\"start\" fill=\"{INK}\""),
        );
        svg.text(
            sx + 7.0,
            sy - 7.0,
            "S",
            &format!("font-size=\"14\" font-weight=\"bold\" fill=\"{INK}\""),
        );
    }
    let (tx, ty) = view.p(geometry.target);
    target_marker(&mut svg, tx, ty, "id=\"target\" class=\"target\"");
    svg.text(
        tx + 8.0,
        ty - 8.0,
        "T",
        &format!("font-size=\"14\" font-weight=\"bold\" fill=\"{INK}\""),
    );

    frame(&mut svg, &view);
    legend(&mut svg, spec, geometry, levels);
    svg.finish()
}

/// ⊗: a circle with a diagonal cross (lines and a circle, no `<path>`).
pub(super) fn target_marker(svg: &mut SvgWriter, x: f64, y: f64, attrs: &str) {
    svg.circle(
        x,
        y,
        6.0,
        &format!("{attrs} fill=\"{PAPER}\" stroke=\"{INK}\" stroke-width=\"1.5\""),
    );
    let d = 6.0 * std::f64::consts::FRAC_1_SQRT_2;
    let style = &format!("stroke=\"{INK}\" stroke-width=\"1.5\"");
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
        &format!("fill=\"none\" stroke=\"{INK}\" stroke-width=\"1\""),
    );
    let side = PLOT_SIDE / view.scale;
    let (xmin, ymax) = (view.xmin, view.ymax);
    let ticks_x = axis::nice_ticks(xmin, xmin + side, 6);
    let ticks_y = axis::nice_ticks(ymax - side, ymax, 6);
    let label = &format!("font-size=\"11\" fill=\"{INK}\"");
    let bottom = PLOT_TOP + PLOT_SIDE;
    for t in &ticks_x.values {
        let x = view.x(*t);
        svg.line(x, bottom, x, bottom + 5.0, &format!("stroke=\"{INK}\""));
        svg.text(
            x,
            bottom + 18.0,
            &ticks_x.format(*t),
            &format!("{label} text-anchor=\"middle\""),
        );
    }
    for t in &ticks_y.values {
        let y = view.y(*t);
        svg.line(
            PLOT_LEFT - 5.0,
            y,
            PLOT_LEFT,
            y,
            &format!("stroke=\"{INK}\""),
        );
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
        &format!("font-size=\"12\" font-style=\"italic\" text-anchor=\"middle\" fill=\"{INK}\""),
    );
    let mid = PLOT_TOP + PLOT_SIDE / 2.0;
    svg.text(
        16.0,
        mid,
        "y",
        &format!(
            "font-size=\"12\" font-style=\"italic\" text-anchor=\"middle\" fill=\"{INK}\" transform=\"rotate(-90 16 {})\"",
            num(mid)
        ),
    );
}
