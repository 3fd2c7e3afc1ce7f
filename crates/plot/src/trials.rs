//! Trial figures: per controller, the failure rate with its exact
//! Clopper–Pearson interval ([`pnf_core::stats::clopper_pearson`]) as an
//! error bar (left panel), and the distribution of path lengths as a box
//! plot (right panel), side by side (the paper's Table 1 as a picture).
//!
//! **Box plot convention** ([`BoxStats`]): the box spans the quartiles
//! `Q1`–`Q3` (linear interpolation between order statistics, "type 7"), the
//! thick line is the median, the whiskers reach the most extreme values
//! within `1.5 IQR` of the box (Tukey), values beyond are drawn as open
//! circles, and the diamond is the mean.

use crate::colour::{GRID, INK, INK_NO_DATA, INK_SAMPLE_SIZE, INK_SECONDARY, PAPER};
use crate::svg::{SvgWriter, num};
use crate::{PlotError, Rgb, axis, invalid};
use pnf_core::stats::{Summary, clopper_pearson};

/// The outcome of one controller's trials.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerTrials {
    /// Category label, e.g. `PNF` or `NF`.
    pub label: String,
    /// Colour of its marks ([`colour::PNF`](crate::colour::PNF),
    /// [`colour::NF`](crate::colour::NF) for the two controllers).
    pub color: Rgb,
    /// Number of trials, `≥ 1`.
    pub trials: u64,
    /// Number of failed trials (whatever the caller counts: contacts, not
    /// reached, …), `≤ trials`.
    pub failures: u64,
    /// Path lengths of the runs to summarise (e.g. all, or only the
    /// successful ones); finite; may be empty.
    pub path_lengths: Vec<f64>,
}

impl ControllerTrials {
    /// Bundles one controller's numbers.
    pub fn new(
        label: impl Into<String>,
        color: Rgb,
        trials: u64,
        failures: u64,
        path_lengths: Vec<f64>,
    ) -> Self {
        ControllerTrials {
            label: label.into(),
            color,
            trials,
            failures,
            path_lengths,
        }
    }
}

/// Everything a trials figure shows ([`trials_figure`]).
#[derive(Debug, Clone, PartialEq)]
pub struct TrialsFigure {
    /// Title above the panels (may be empty).
    pub title: String,
    /// Confidence of the intervals, in `(0, 1)`. Default `0.95`.
    pub confidence: f64,
    /// Name of the rate, e.g. `contact rate`. Default `failure rate`.
    pub failure_label: String,
    /// Name of the length axis. Default `path length`.
    pub length_label: String,
    /// One category per controller, drawn left to right; at least one.
    pub controllers: Vec<ControllerTrials>,
}

impl TrialsFigure {
    /// An empty figure with the defaults (95 % intervals).
    pub fn new(title: impl Into<String>) -> Self {
        TrialsFigure {
            title: title.into(),
            confidence: 0.95,
            failure_label: "failure rate".to_owned(),
            length_label: "path length".to_owned(),
            controllers: Vec::new(),
        }
    }
}

/// Box-plot statistics of a sample (module docs for the convention).
#[derive(Debug, Clone, PartialEq)]
pub struct BoxStats {
    /// Number of finite values used.
    pub count: usize,
    /// Mean.
    pub mean: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Third quartile.
    pub q3: f64,
    /// Smallest value `≥ Q1 − 1.5 IQR`.
    pub lower_whisker: f64,
    /// Largest value `≤ Q3 + 1.5 IQR`.
    pub upper_whisker: f64,
    /// Values outside the whiskers, ascending.
    pub outliers: Vec<f64>,
}

impl BoxStats {
    /// Statistics of the finite entries of `values` (non-finite ones are
    /// ignored); `None` if there are none.
    pub fn of(values: &[f64]) -> Option<BoxStats> {
        let mut sorted: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
        sorted.sort_by(f64::total_cmp);
        let summary = Summary::of(&sorted)?;
        let q1 = quantile(&sorted, 0.25)?;
        let median = quantile(&sorted, 0.5)?;
        let q3 = quantile(&sorted, 0.75)?;
        let iqr = q3 - q1;
        let (low_fence, high_fence) = (q1 - 1.5 * iqr, q3 + 1.5 * iqr);
        let inside = || {
            sorted
                .iter()
                .copied()
                .filter(|v| *v >= low_fence && *v <= high_fence)
        };
        let lower_whisker = inside().next().unwrap_or(q1);
        let upper_whisker = inside().next_back().unwrap_or(q3);
        let outliers = sorted
            .iter()
            .copied()
            .filter(|v| *v < low_fence || *v > high_fence)
            .collect();
        Some(BoxStats {
            count: summary.count,
            mean: summary.mean,
            q1,
            median,
            q3,
            lower_whisker,
            upper_whisker,
            outliers,
        })
    }
}

/// Type-7 quantile of an ascending, non-empty slice.
fn quantile(sorted: &[f64], p: f64) -> Option<f64> {
    let last = sorted.len().checked_sub(1)?;
    let h = last as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(last);
    let (a, b) = (*sorted.get(lo)?, *sorted.get(hi)?);
    Some(a + (h - lo as f64) * (b - a))
}

/// The trials figure as SVG text (module docs). Same input, same bytes.
///
/// Fails with [`PlotError::InvalidSpec`] (naming the field) if there is no
/// controller, the confidence is not in `(0, 1)`, a controller has no
/// trials or more failures than trials, or a path length is not finite.
pub fn trials_figure(spec: &TrialsFigure) -> Result<String, PlotError> {
    validate(spec)?;
    let mut rates = Vec::with_capacity(spec.controllers.len());
    for c in &spec.controllers {
        let interval = clopper_pearson(c.failures, c.trials, spec.confidence)?;
        rates.push((c.failures as f64 / c.trials as f64, interval));
    }
    let boxes: Vec<Option<BoxStats>> = spec
        .controllers
        .iter()
        .map(|c| BoxStats::of(&c.path_lengths))
        .collect();

    let mut svg = SvgWriter::new(WIDTH, HEIGHT);
    if !spec.title.is_empty() {
        svg.text(
            LEFT_PANEL,
            28.0,
            &spec.title,
            &format!("font-size=\"17\" font-weight=\"bold\" fill=\"{INK}\""),
        );
    }
    let percent = spec.confidence * 100.0;
    let percent = if (percent - percent.round()).abs() < 1e-9 {
        format!("{percent:.0}")
    } else {
        format!("{percent}")
    };

    // Left panel: failure rates with error bars.
    let max_upper = rates.iter().map(|(_, i)| i.upper).fold(0.0, f64::max);
    let y_max = axis::nice_ceiling((max_upper * 1.1).max(1e-3)).min(1.0);
    let rate_y = |v: f64| PANEL_BOTTOM - v / y_max * PANEL_HEIGHT;
    let ticks = axis::nice_ticks(0.0, y_max, 5);
    panel_axes(
        &mut svg,
        LEFT_PANEL,
        &ticks,
        &rate_y,
        &format!("{} ({percent} % Clopper–Pearson)", spec.failure_label),
    );
    svg.text(
        LEFT_PANEL + PANEL_WIDTH / 2.0,
        PANEL_TOP - 14.0,
        &capitalise(&spec.failure_label),
        &format!("font-size=\"13\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"{INK}\""),
    );
    let count = spec.controllers.len();
    let slot = PANEL_WIDTH / count as f64;
    for (i, (c, (rate, interval))) in spec.controllers.iter().zip(&rates).enumerate() {
        let x = LEFT_PANEL + (i as f64 + 0.5) * slot;
        let color = c.color.hex();
        let (y_lo, y_hi) = (rate_y(interval.lower), rate_y(interval.upper));
        svg.line(
            x,
            y_lo,
            x,
            y_hi,
            &format!(
                "id=\"failure-ci-{i}\" class=\"failure-ci\" stroke=\"{color}\" stroke-width=\"2\""
            ),
        );
        let cap = (0.12 * slot).min(10.0);
        for y in [y_lo, y_hi] {
            svg.line(
                x - cap,
                y,
                x + cap,
                y,
                &format!("stroke=\"{color}\" stroke-width=\"2\""),
            );
        }
        svg.circle(
            x,
            rate_y(*rate),
            4.5,
            &format!("id=\"failure-rate-{i}\" class=\"failure-rate\" fill=\"{color}\""),
        );
        svg.text(
            x + cap + 4.0,
            rate_y(*rate) + 4.0,
            &format!("{}/{}", c.failures, c.trials),
            &format!("font-size=\"11\" fill=\"{INK_SECONDARY}\""),
        );
        category_label(&mut svg, x, &c.label, None);
    }

    // Right panel: path-length box plots.
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for b in boxes.iter().flatten() {
        lo = lo.min(b.lower_whisker);
        hi = hi.max(b.upper_whisker);
        for o in &b.outliers {
            lo = lo.min(*o);
            hi = hi.max(*o);
        }
    }
    if !(lo.is_finite() && hi.is_finite()) {
        lo = 0.0;
        hi = 1.0;
    }
    let mut span = hi - lo;
    if span <= 0.0 {
        span = (hi.abs() * 0.1).max(1.0);
        lo -= 0.5 * span;
        hi += 0.5 * span;
    }
    let (lo, hi) = (lo - 0.06 * span, hi + 0.06 * span);
    let length_y = |v: f64| PANEL_BOTTOM - (v - lo) / (hi - lo) * PANEL_HEIGHT;
    let ticks = axis::nice_ticks(lo, hi, 5);
    panel_axes(&mut svg, RIGHT_PANEL, &ticks, &length_y, &spec.length_label);
    svg.text(
        RIGHT_PANEL + PANEL_WIDTH / 2.0,
        PANEL_TOP - 14.0,
        &capitalise(&spec.length_label),
        &format!("font-size=\"13\" font-weight=\"bold\" text-anchor=\"middle\" fill=\"{INK}\""),
    );
    for (i, (c, b)) in spec.controllers.iter().zip(&boxes).enumerate() {
        let x = RIGHT_PANEL + (i as f64 + 0.5) * slot;
        let color = c.color.hex();
        let Some(b) = b else {
            svg.text(
                x,
                PANEL_BOTTOM - PANEL_HEIGHT / 2.0,
                "no data",
                &format!("font-size=\"11\" text-anchor=\"middle\" fill=\"{INK_NO_DATA}\""),
            );
            category_label(&mut svg, x, &c.label, Some(0));
            continue;
        };
        let half = (0.2 * slot).min(30.0);
        let stroke = format!("stroke=\"{color}\" stroke-width=\"1.5\"");
        // Whiskers first, under the box.
        svg.line(x, length_y(b.upper_whisker), x, length_y(b.q3), &stroke);
        svg.line(x, length_y(b.q1), x, length_y(b.lower_whisker), &stroke);
        for w in [b.lower_whisker, b.upper_whisker] {
            svg.line(
                x - 0.5 * half,
                length_y(w),
                x + 0.5 * half,
                length_y(w),
                &stroke,
            );
        }
        let top = length_y(b.q3);
        svg.rect(
            x - half,
            top,
            2.0 * half,
            length_y(b.q1) - top,
            &format!(
                "id=\"length-box-{i}\" class=\"length-box\" fill=\"{color}\" fill-opacity=\"0.3\" {stroke}"
            ),
        );
        svg.line(
            x - half,
            length_y(b.median),
            x + half,
            length_y(b.median),
            &format!("stroke=\"{color}\" stroke-width=\"3\""),
        );
        for o in &b.outliers {
            svg.circle(
                x,
                length_y(*o),
                2.5,
                &format!("class=\"length-outlier\" fill=\"none\" stroke=\"{color}\""),
            );
        }
        let (my, d) = (length_y(b.mean), 4.5);
        svg.polygon(
            &[(x, my - d), (x + d, my), (x, my + d), (x - d, my)],
            &format!("class=\"length-mean\" fill=\"{PAPER}\" stroke=\"{INK}\" stroke-width=\"1\""),
        );
        category_label(&mut svg, x, &c.label, Some(b.count));
    }
    svg.text(
        RIGHT_PANEL,
        HEIGHT - 12.0,
        "box: quartiles, line: median, whiskers: 1.5 IQR, ◇: mean, ○: outliers",
        &format!("font-size=\"10.5\" fill=\"{INK_SECONDARY}\""),
    );
    Ok(svg.finish())
}

const WIDTH: f64 = 920.0;
const HEIGHT: f64 = 470.0;
const LEFT_PANEL: f64 = 80.0;
const RIGHT_PANEL: f64 = 540.0;
const PANEL_WIDTH: f64 = 350.0;
const PANEL_TOP: f64 = 74.0;
const PANEL_HEIGHT: f64 = 300.0;
const PANEL_BOTTOM: f64 = PANEL_TOP + PANEL_HEIGHT;

fn capitalise(text: &str) -> String {
    let mut chars = text.chars();
    match chars.next() {
        Some(first) => first.to_uppercase().chain(chars).collect(),
        None => String::new(),
    }
}

/// Frame, horizontal grid lines with tick labels, and a rotated y label.
fn panel_axes(
    svg: &mut SvgWriter,
    left: f64,
    ticks: &axis::Ticks,
    to_y: &dyn Fn(f64) -> f64,
    y_label: &str,
) {
    for t in &ticks.values {
        let y = to_y(*t);
        if !(PANEL_TOP - 0.5..=PANEL_BOTTOM + 0.5).contains(&y) {
            continue;
        }
        svg.line(
            left,
            y,
            left + PANEL_WIDTH,
            y,
            &format!("stroke=\"{GRID}\" stroke-width=\"1\""),
        );
        svg.line(left - 5.0, y, left, y, &format!("stroke=\"{INK}\""));
        svg.text(
            left - 8.0,
            y + 4.0,
            &ticks.format(*t),
            &format!("font-size=\"11\" text-anchor=\"end\" fill=\"{INK}\""),
        );
    }
    svg.rect(
        left,
        PANEL_TOP,
        PANEL_WIDTH,
        PANEL_HEIGHT,
        &format!("fill=\"none\" stroke=\"{INK}\" stroke-width=\"1\""),
    );
    let (x, y) = (left - 52.0, PANEL_TOP + PANEL_HEIGHT / 2.0);
    svg.text(
        x,
        y,
        y_label,
        &format!(
            "font-size=\"12\" text-anchor=\"middle\" fill=\"{INK}\" transform=\"rotate(-90 {} {})\"",
            num(x),
            num(y)
        ),
    );
}

fn category_label(svg: &mut SvgWriter, x: f64, label: &str, count: Option<usize>) {
    svg.text(
        x,
        PANEL_BOTTOM + 18.0,
        label,
        &format!("font-size=\"12\" text-anchor=\"middle\" fill=\"{INK}\""),
    );
    if let Some(n) = count {
        svg.text(
            x,
            PANEL_BOTTOM + 33.0,
            &format!("n = {n}"),
            &format!("font-size=\"10.5\" text-anchor=\"middle\" fill=\"{INK_SAMPLE_SIZE}\""),
        );
    }
}

fn validate(spec: &TrialsFigure) -> Result<(), PlotError> {
    if spec.controllers.is_empty() {
        return Err(invalid("controllers", "must have at least one entry"));
    }
    if !(spec.confidence.is_finite() && spec.confidence > 0.0 && spec.confidence < 1.0) {
        return Err(invalid(
            "confidence",
            format!("must be in (0, 1), got {}", spec.confidence),
        ));
    }
    for (i, c) in spec.controllers.iter().enumerate() {
        if c.trials == 0 {
            return Err(invalid(
                format!("controllers[{i}].trials"),
                "must be >= 1, got 0",
            ));
        }
        if c.failures > c.trials {
            return Err(invalid(
                format!("controllers[{i}].failures"),
                format!("must be <= trials ({}), got {}", c.trials, c.failures),
            ));
        }
        for (j, v) in c.path_lengths.iter().enumerate() {
            if !v.is_finite() {
                return Err(invalid(
                    format!("controllers[{i}].path_lengths[{j}]"),
                    format!("must be finite, got {v}"),
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quartiles_follow_type_7() {
        let b = BoxStats::of(&[1.0, 2.0, 3.0, 4.0, 100.0]).unwrap_or_else(|| unreachable!());
        assert_eq!((b.q1, b.median, b.q3), (2.0, 3.0, 4.0));
        assert_eq!((b.lower_whisker, b.upper_whisker), (1.0, 4.0));
        assert_eq!(b.outliers, vec![100.0]);
        assert_eq!(b.count, 5);
        assert!((b.mean - 22.0).abs() < 1e-12);
        assert!(BoxStats::of(&[]).is_none());
        assert!(BoxStats::of(&[f64::NAN]).is_none());
        let single = BoxStats::of(&[7.0]).unwrap_or_else(|| unreachable!());
        assert_eq!((single.q1, single.median, single.q3), (7.0, 7.0, 7.0));
    }

    #[test]
    fn capitalisation() {
        assert_eq!(capitalise("path length"), "Path length");
        assert_eq!(capitalise(""), "");
    }
}
