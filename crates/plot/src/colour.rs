//! The colours of every figure, in one place: the controllers (PNF, NF)
//! and their paths, the scene (believed and true obstacles, Δ-boundaries,
//! the NF inflation, the robot, blocked grid cells), the contour colour
//! map, and the neutral inks of text, frames and grids.
//!
//! Callers that choose colours themselves (paths of a [`FieldFigure`],
//! categories of a [`TrialsFigure`]) take them from here, so that a
//! controller has the same colour in every figure:
//!
//! * [`PNF`] and [`NF`] ([`controller`]): planned paths and trial
//!   categories;
//! * [`PNF_TRUE`] and [`NF_TRUE`] ([`controller_true`]): the closed-loop
//!   paths of the true robot, drawn next to the plans.
//!
//! The controller and path colours are the Okabe–Ito colour-blind-safe
//! [`PALETTE`]; the scene colours are fixed by the figures.
//!
//! [`FieldFigure`]: crate::FieldFigure
//! [`TrialsFigure`]: crate::TrialsFigure

use crate::field::FieldKind;
use std::fmt;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    /// `#rrggbb`.
    pub fn hex(&self) -> String {
        self.to_string()
    }
}

/// Formats as `#rrggbb` (lower-case), as in SVG attributes.
impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// The Okabe–Ito colour-blind-safe palette (without its yellow, which is
/// hard to see on white): blue, vermillion, bluish green, orange, reddish
/// purple, sky blue, black.
pub const PALETTE: [Rgb; 7] = [
    Rgb(0x00, 0x72, 0xb2),
    Rgb(0xd5, 0x5e, 0x00),
    Rgb(0x00, 0x9e, 0x73),
    Rgb(0xe6, 0x9f, 0x00),
    Rgb(0xcc, 0x79, 0xa7),
    Rgb(0x56, 0xb4, 0xe9),
    Rgb(0x00, 0x00, 0x00),
];

// ---------------------------------------------------------------------------
// Controllers and their paths.

/// The PNF: its planned path and its trial category (blue, `#0072b2`).
pub const PNF: Rgb = PALETTE[0];
/// The NF baseline: its planned path and its trial category (vermillion,
/// `#d55e00`).
pub const NF: Rgb = PALETTE[1];
/// The closed-loop path of the true robot under the PNF (bluish green,
/// `#009e73`).
pub const PNF_TRUE: Rgb = PALETTE[2];
/// The closed-loop path of the true robot under the NF (reddish purple,
/// `#cc79a7`).
pub const NF_TRUE: Rgb = PALETTE[4];

/// The colour of a controller's plan and trial category: [`PNF`] or [`NF`].
pub const fn controller(kind: FieldKind) -> Rgb {
    match kind {
        FieldKind::Pnf => PNF,
        FieldKind::Nf => NF,
    }
}

/// The colour of a controller's closed-loop true path: [`PNF_TRUE`] or
/// [`NF_TRUE`].
pub const fn controller_true(kind: FieldKind) -> Rgb {
    match kind {
        FieldKind::Pnf => PNF_TRUE,
        FieldKind::Nf => NF_TRUE,
    }
}

// ---------------------------------------------------------------------------
// The scene of a field figure.

/// Fill of a believed obstacle (drawn at 40 % opacity).
pub const BELIEF: Rgb = Rgb(0x7f, 0x7f, 0x7f);
/// Outline of a believed obstacle (also the dashed outline of one off the
/// 3-D slice).
pub const BELIEF_OUTLINE: Rgb = Rgb(0x40, 0x40, 0x40);
/// An obstacle's Δ-boundary, where the collision probability equals its
/// level.
pub const DELTA_BOUNDARY: Rgb = Rgb(0xb2, 0x18, 0x2b);
/// The NF baseline's inflated obstacle circles.
pub const NF_INFLATION: Rgb = Rgb(0x21, 0x66, 0xac);
/// Fill of a true obstacle.
pub const TRUTH: Rgb = Rgb(0x25, 0x25, 0x25);
/// The robot disc at the start (fill at 35 % opacity, and outline).
pub const ROBOT: Rgb = Rgb(0x43, 0x93, 0xc3);
/// Grid cells outside the free set (`L = −∞`).
pub const BLOCKED: Rgb = Rgb(0xd9, 0xd9, 0xd9);
/// Contour lines (drawn at 55 % opacity).
pub const CONTOUR: Rgb = INK_SECONDARY;

// ---------------------------------------------------------------------------
// Neutral inks.

/// Text, frames, ticks, the world boundary, start and target markers.
pub const INK: Rgb = Rgb(0x00, 0x00, 0x00);
/// Small text (legend notes, counts, captions) and thin frames.
pub const INK_SECONDARY: Rgb = Rgb(0x30, 0x30, 0x30);
/// Sample sizes under the trial categories.
pub const INK_SAMPLE_SIZE: Rgb = Rgb(0x50, 0x50, 0x50);
/// The "no data" placeholder of an empty box plot.
pub const INK_NO_DATA: Rgb = Rgb(0x60, 0x60, 0x60);
/// Horizontal grid lines of the trial panels.
pub const GRID: Rgb = Rgb(0xe0, 0xe0, 0xe0);
/// The background, and the fill of the target marker and the mean diamond.
pub const PAPER: Rgb = Rgb(0xff, 0xff, 0xff);

// ---------------------------------------------------------------------------
// The contour colour map.

/// Viridis, sampled at nine points and interpolated linearly; `t ∈ [0, 1]`
/// (clamped; not finite gives the `t = 0` end).
pub fn viridis(t: f64) -> Rgb {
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

/// The fill of contour band `band` of `levels + 1` (band `m` lies between
/// levels `m − 1` and `m`): band 0 (lowest `L`, near the free-set boundary)
/// light, the highest band (around the target) dark.
pub fn contour_band(band: usize, levels: usize) -> Rgb {
    if levels == 0 {
        return viridis(0.5);
    }
    viridis(1.0 - band as f64 / levels as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colormap_ends() {
        assert_eq!(viridis(0.0), Rgb(68, 1, 84));
        assert_eq!(viridis(1.0), Rgb(253, 231, 37));
        assert_eq!(viridis(f64::NAN), Rgb(68, 1, 84));
        assert_eq!(contour_band(0, 4), viridis(1.0));
        assert_eq!(contour_band(4, 4), viridis(0.0));
    }

    #[test]
    fn hex_is_lower_case_rrggbb() {
        assert_eq!(Rgb(0xd5, 0x5e, 0x00).hex(), "#d55e00");
        assert_eq!(format!("fill=\"{PAPER}\""), "fill=\"#ffffff\"");
        assert_eq!(controller(FieldKind::Nf), PALETTE[1]);
        assert_eq!(controller_true(FieldKind::Pnf), PALETTE[2]);
    }
}
