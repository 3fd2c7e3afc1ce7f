//! Guards pnf-plot: the SVG parses (usvg) and holds one element per plotted
//! path and obstacle, PNG output decodes at the SVG's size and is not
//! blank, the contours of an obstacle-free scene are circles around the
//! target, output is byte-for-byte deterministic, and bad specs or paths
//! are errors that name what is wrong.
//!
//! One test binary: shared fixtures and SVG helpers in `common.rs`,
//! then one module per concern (field figures, trials figures, output
//! files).

mod common;
mod field;
mod output;
mod trials;
