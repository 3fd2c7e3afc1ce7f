//! The legend of a field figure, right of the plot square: one entry per
//! labelled path, the markers, the kinds of obstacle and boundary drawn,
//! and what is contoured (`L`, `φ`, `k`, the slice) with a colour bar of
//! the contour bands and the blocked set.

use super::geometry::Geometry;
use super::render::{PLOT_LEFT, PLOT_SIDE, PLOT_TOP, target_marker};
use super::spec::{FieldFigure, FieldKind};
use crate::colour::{
    BELIEF, BELIEF_OUTLINE, BLOCKED, DELTA_BOUNDARY, INK, INK_SECONDARY, NF_INFLATION, TRUTH,
    contour_band,
};
use crate::svg::{SvgWriter, escape, num};

/// The legend right of the plot: one entry per path, the markers and
/// obstacle kinds present, the boundaries, then the contour description and
/// the colour bar of `levels`.
pub(super) fn legend(svg: &mut SvgWriter, spec: &FieldFigure, geometry: &Geometry, levels: &[f64]) {
    let x = PLOT_LEFT + PLOT_SIDE + 24.0;
    let mut y = PLOT_TOP + 8.0;
    let text = &format!("font-size=\"12\" fill=\"{INK}\"");
    let small = &format!("font-size=\"10.5\" fill=\"{INK_SECONDARY}\"");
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
        svg.circle(x + 15.0, y, 4.5, &format!("fill=\"{INK}\""));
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
            &format!("fill=\"{BELIEF}\" fill-opacity=\"0.4\" stroke=\"{BELIEF_OUTLINE}\""),
        );
        svg.text(x + 38.0, y + 4.0, "believed obstacle (mean)", text);
        y += 20.0;
        if geometry.obstacles.iter().any(|o| o.slice_radius.is_none()) {
            svg.circle(
                x + 15.0,
                y,
                7.0,
                &format!("fill=\"none\" stroke=\"{BELIEF_OUTLINE}\" stroke-dasharray=\"3 3\""),
            );
            svg.text(x + 38.0, y + 4.0, "obstacle off the slice", text);
            y += 20.0;
        }
        if geometry
            .obstacles
            .iter()
            .any(|o| o.delta_radius.is_some() || !o.delta_outline.is_empty())
        {
            svg.circle(
                x + 15.0,
                y,
                7.0,
                &format!(
                    "fill=\"none\" stroke=\"{DELTA_BOUNDARY}\" stroke-width=\"1.4\" stroke-dasharray=\"4 2\""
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
                    "fill=\"none\" stroke=\"{NF_INFLATION}\" stroke-width=\"1.4\" stroke-dasharray=\"2 2\""
                ),
            );
            svg.text(x + 38.0, y + 4.0, "NF inflated radius", text);
            y += 20.0;
        }
    }
    if !spec.true_obstacles.is_empty() {
        svg.circle(x + 15.0, y, 7.0, &format!("fill=\"{TRUTH}\""));
        svg.text(x + 38.0, y + 4.0, "true obstacle", text);
        y += 20.0;
    }
    svg.line(
        x,
        y,
        x + 30.0,
        y,
        &format!("stroke=\"{INK}\" stroke-width=\"1.6\""),
    );
    svg.text(x + 38.0, y + 4.0, "world boundary", text);
    y += 20.0;
    if geometry.free_world_radius.is_some() || !geometry.free_world_outline.is_empty() {
        svg.line(
            x,
            y,
            x + 30.0,
            y,
            &format!("stroke=\"{INK}\" stroke-width=\"1\" stroke-dasharray=\"6 4\""),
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
                    contour_band(b, levels.len()).hex()
                ),
            );
        }
        svg.rect(
            x,
            y,
            18.0,
            band_height * bands as f64,
            &format!("fill=\"none\" stroke=\"{INK_SECONDARY}\" stroke-width=\"0.6\""),
        );
        // Level m separates band m and band m + 1.
        let every = levels.len().div_ceil(8);
        for (m, level) in levels.iter().enumerate() {
            if m % every != 0 && m + 1 != levels.len() {
                continue;
            }
            let boundary = y + (bands - 1 - m) as f64 * band_height;
            svg.line(
                x + 18.0,
                boundary,
                x + 22.0,
                boundary,
                &format!("stroke=\"{INK_SECONDARY}\""),
            );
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
            &format!("fill=\"{BLOCKED}\" stroke=\"{INK_SECONDARY}\" stroke-width=\"0.6\""),
        );
        svg.text(x + 25.0, bottom + 9.0, "outside the free set", small);
    }
    svg.close_group();
}

/// A level of `L` for the colour bar: no decimals from 100 on, else one.
fn format_level(value: f64) -> String {
    if value.abs() >= 100.0 {
        format!("{value:.0}")
    } else {
        format!("{value:.1}")
    }
}
