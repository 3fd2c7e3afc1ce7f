//! The risk–length frontier: for each method, the realised failure rate
//! (x, with its Clopper–Pearson interval as a horizontal bar) against the
//! mean path length (y), one point per level, joined in level order.
//! Methods are compared where their curves pass the same *realised* risk,
//! never at the same label (docs/table1.md).

use crate::colour::{GRID, INK, INK_SECONDARY, PAPER};
use crate::svg::SvgWriter;
use crate::{PlotError, Rgb, axis, invalid};

/// One measured operating point of a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrontierPoint {
    /// The per-instant level it ran at (printed beside the point).
    pub level: f64,
    /// Realised failure rate in `[0, 1]`.
    pub failure_rate: f64,
    /// Its interval, lower end.
    pub failure_lower: f64,
    /// Its interval, upper end.
    pub failure_upper: f64,
    /// Mean true path length.
    pub mean_length: f64,
}

/// One method's frontier.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierSeries {
    /// Legend label, e.g. `PNF`.
    pub label: String,
    /// Colour of its marks.
    pub color: Rgb,
    /// Its points, in level order.
    pub points: Vec<FrontierPoint>,
}

/// What [`frontier_figure`] draws.
#[derive(Debug, Clone, PartialEq)]
pub struct FrontierFigure {
    /// Title line.
    pub title: String,
    /// The methods.
    pub series: Vec<FrontierSeries>,
}

const WIDTH: f64 = 840.0;
const HEIGHT: f64 = 520.0;
const LEFT: f64 = 80.0;
const TOP: f64 = 56.0;
const PLOT_WIDTH: f64 = 520.0;
const PLOT_HEIGHT: f64 = 390.0;

/// The frontier as SVG text. Fails with [`PlotError::InvalidSpec`] if
/// there is no point, or a rate is outside `[0, 1]` or a length is not
/// finite.
pub fn frontier_figure(spec: &FrontierFigure) -> Result<String, PlotError> {
    let all: Vec<&FrontierPoint> = spec.series.iter().flat_map(|s| &s.points).collect();
    if all.is_empty() {
        return Err(invalid("series", "at least one point is needed, got none"));
    }
    for p in &all {
        let rates = [p.failure_rate, p.failure_lower, p.failure_upper];
        if !rates.iter().all(|r| (0.0..=1.0).contains(r)) {
            return Err(invalid(
                "failure_rate",
                format!("must lie in [0, 1], got {}", p.failure_rate),
            ));
        }
        if !p.mean_length.is_finite() {
            return Err(invalid(
                "mean_length",
                format!("must be finite, got {}", p.mean_length),
            ));
        }
    }
    let x_max = axis::nice_ceiling(
        (all.iter().map(|p| p.failure_upper).fold(0.0, f64::max) * 100.0 * 1.05).max(1.0),
    );
    let (mut lo, mut hi) = all
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.mean_length), b.max(p.mean_length))
        });
    let pad = ((hi - lo) * 0.1).max(0.5);
    lo -= pad;
    hi += pad;
    let x = |rate: f64| LEFT + rate * 100.0 / x_max * PLOT_WIDTH;
    let y = |length: f64| TOP + PLOT_HEIGHT - (length - lo) / (hi - lo) * PLOT_HEIGHT;

    let mut svg = SvgWriter::new(WIDTH, HEIGHT);
    svg.rect(0.0, 0.0, WIDTH, HEIGHT, &format!("fill=\"{PAPER}\""));
    svg.text(
        LEFT,
        30.0,
        &spec.title,
        &format!("font-size=\"16\" font-weight=\"bold\" fill=\"{INK}\""),
    );
    let x_ticks = axis::nice_ticks(0.0, x_max, 6);
    for t in &x_ticks.values {
        let px = LEFT + t / x_max * PLOT_WIDTH;
        svg.line(
            px,
            TOP,
            px,
            TOP + PLOT_HEIGHT,
            &format!("stroke=\"{GRID}\""),
        );
        svg.text(
            px,
            TOP + PLOT_HEIGHT + 18.0,
            &x_ticks.format(*t),
            &format!("font-size=\"11\" text-anchor=\"middle\" fill=\"{INK}\""),
        );
    }
    let y_ticks = axis::nice_ticks(lo, hi, 6);
    for t in &y_ticks.values {
        let py = y(*t);
        svg.line(
            LEFT,
            py,
            LEFT + PLOT_WIDTH,
            py,
            &format!("stroke=\"{GRID}\""),
        );
        svg.text(
            LEFT - 8.0,
            py + 4.0,
            &y_ticks.format(*t),
            &format!("font-size=\"11\" text-anchor=\"end\" fill=\"{INK}\""),
        );
    }
    svg.rect(
        LEFT,
        TOP,
        PLOT_WIDTH,
        PLOT_HEIGHT,
        &format!("fill=\"none\" stroke=\"{INK}\""),
    );
    svg.text(
        LEFT + PLOT_WIDTH / 2.0,
        TOP + PLOT_HEIGHT + 40.0,
        "realised failure rate, % of trials with a real contact (95 % Clopper–Pearson)",
        &format!("font-size=\"12\" text-anchor=\"middle\" fill=\"{INK}\""),
    );
    let (lx, ly) = (LEFT - 55.0, TOP + PLOT_HEIGHT / 2.0);
    svg.text(
        lx,
        ly,
        "mean true path length",
        &format!(
            "font-size=\"12\" text-anchor=\"middle\" fill=\"{INK}\" transform=\"rotate(-90 {lx} {ly})\""
        ),
    );
    for (index, series) in spec.series.iter().enumerate() {
        let color = series.color.hex();
        let line: Vec<(f64, f64)> = series
            .points
            .iter()
            .map(|p| (x(p.failure_rate), y(p.mean_length)))
            .collect();
        svg.path(
            &line,
            false,
            &format!("id=\"frontier-{index}\" fill=\"none\" stroke=\"{color}\" stroke-width=\"2\""),
        );
        for p in &series.points {
            let (px, py) = (x(p.failure_rate), y(p.mean_length));
            svg.line(
                x(p.failure_lower),
                py,
                x(p.failure_upper),
                py,
                &format!("stroke=\"{color}\" stroke-width=\"1.5\" opacity=\"0.6\""),
            );
            svg.circle(
                px,
                py,
                4.0,
                &format!("class=\"frontier-point\" fill=\"{color}\""),
            );
            svg.text(
                px + 6.0,
                py - 6.0,
                &format!("{}", p.level),
                &format!("font-size=\"10\" fill=\"{INK_SECONDARY}\""),
            );
        }
        let legend_y = TOP + 16.0 + 20.0 * index as f64;
        let legend_x = LEFT + PLOT_WIDTH + 20.0;
        svg.line(
            legend_x,
            legend_y - 4.0,
            legend_x + 24.0,
            legend_y - 4.0,
            &format!("stroke=\"{color}\" stroke-width=\"2\""),
        );
        svg.text(
            legend_x + 30.0,
            legend_y,
            &series.label,
            &format!("font-size=\"12\" fill=\"{INK}\""),
        );
    }
    svg.text(
        LEFT + PLOT_WIDTH + 20.0,
        TOP + 16.0 + 20.0 * spec.series.len() as f64 + 10.0,
        "labels: per-instant level",
        &format!("font-size=\"10\" fill=\"{INK_SECONDARY}\""),
    );
    Ok(svg.finish())
}
