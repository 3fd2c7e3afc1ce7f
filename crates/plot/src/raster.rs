//! Output: SVG text to a file, or rasterised to PNG with `resvg`.

use crate::PlotError;
use resvg::{tiny_skia, usvg};
use std::path::Path;
use std::sync::{Arc, OnceLock};

/// The system fonts, loaded once per process (crate docs: may be empty).
fn fonts() -> Arc<usvg::fontdb::Database> {
    static FONTS: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    FONTS
        .get_or_init(|| {
            let mut database = usvg::fontdb::Database::new();
            database.load_system_fonts();
            Arc::new(database)
        })
        .clone()
}

/// Rasterises `svg` to PNG bytes, `scale` pixels per SVG unit (1 gives the
/// SVG's own width and height, rounded up). Text is drawn with the system
/// fonts, or left out if there are none (crate docs).
///
/// Fails if the SVG does not parse, `scale` is not finite and `> 0`, the
/// raster would be empty or too large, or encoding fails.
pub fn render_png(svg: &str, scale: f32) -> Result<Vec<u8>, PlotError> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(crate::invalid(
            "scale",
            format!("must be finite and > 0, got {scale}"),
        ));
    }
    let options = usvg::Options {
        fontdb: fonts(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &options).map_err(|e| PlotError::Svg(e.to_string()))?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or_else(|| PlotError::Png(format!("cannot scale the image by {scale}")))?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or_else(|| {
        PlotError::Png(format!(
            "cannot allocate a {} x {} raster",
            size.width(),
            size.height()
        ))
    })?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap
        .encode_png()
        .map_err(|e| PlotError::Png(e.to_string()))
}

/// Writes `svg` to `path`: the text itself for `.svg`, a PNG at the SVG's
/// own size for `.png` (case-insensitive). Any other extension is
/// [`PlotError::UnsupportedExtension`] naming the path; write failures are
/// [`PlotError::Io`] naming it too.
pub fn save(svg: &str, path: &Path) -> Result<(), PlotError> {
    save_png_or_svg(svg, path, 1.0)
}

/// Like [`save`], with `scale` pixels per SVG unit when writing a PNG
/// (e.g. 3 for print); `.svg` output ignores it.
pub fn save_scaled(svg: &str, path: &Path, scale: f32) -> Result<(), PlotError> {
    save_png_or_svg(svg, path, scale)
}

fn save_png_or_svg(svg: &str, path: &Path, scale: f32) -> Result<(), PlotError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match extension.as_deref() {
        Some("svg") => svg.as_bytes().to_vec(),
        Some("png") => render_png(svg, scale)?,
        _ => {
            return Err(PlotError::UnsupportedExtension {
                path: path.to_path_buf(),
            });
        }
    };
    std::fs::write(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}
