//! Output files: PNG decodes at the SVG's size (and at a scale) and is not
//! blank, SVG files hold the text itself, rasterising is deterministic,
//! and bad paths or SVG text are errors naming what is wrong.

use crate::common::{figure, parse, tmp};
use pnf_plot::resvg::tiny_skia;
use pnf_plot::{PlotError, colour, field_figure, render_png, save, save_scaled};

#[test]
fn png_output_decodes_at_the_svg_size_and_is_not_blank() {
    let svg = field_figure(&figure()).expect("valid input");
    let tree = parse(&svg);
    let (width, height) = (tree.size().width() as u32, tree.size().height() as u32);
    let path = tmp("field.png");
    save(&svg, &path).expect("valid input");
    let bytes = std::fs::read(&path).expect("valid input");
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let pixmap = tiny_skia::Pixmap::decode_png(&bytes).expect("valid input");
    assert_eq!((pixmap.width(), pixmap.height()), (width, height));
    let background = pixmap.pixels()[0];
    assert_eq!(
        (
            background.red(),
            background.green(),
            background.blue(),
            background.alpha()
        ),
        (255, 255, 255, 255)
    );
    let differing = pixmap.pixels().iter().filter(|p| **p != background).count();
    assert!(
        differing > pixmap.pixels().len() / 10,
        "only {differing} non-background pixels"
    );
    // A trajectory pixel: the PNF path colour appears in the raster.
    let [r, g, b] = [colour::PNF.0, colour::PNF.1, colour::PNF.2];
    assert!(
        pixmap
            .pixels()
            .iter()
            .any(|p| p.red() == r && p.green() == g && p.blue() == b)
    );

    // Scaled output and in-memory rendering.
    let scaled = tmp("field-2x.PNG");
    save_scaled(&svg, &scaled, 2.0).expect("valid input");
    let big = tiny_skia::Pixmap::decode_png(&std::fs::read(&scaled).expect("valid input"))
        .expect("valid input");
    assert_eq!((big.width(), big.height()), (2 * width, 2 * height));
    assert_eq!(render_png(&svg, 1.0).expect("valid input"), bytes);
}

#[test]
fn svg_output_is_the_text_itself() {
    let svg = field_figure(&figure()).expect("valid input");
    let path = tmp("field.svg");
    save(&svg, &path).expect("valid input");
    assert_eq!(std::fs::read_to_string(&path).expect("valid input"), svg);
}

#[test]
fn png_output_is_deterministic() {
    let spec = figure();
    let first = field_figure(&spec).expect("valid input");
    let second = field_figure(&spec.clone()).expect("valid input");
    assert_eq!(
        render_png(&first, 0.5).expect("valid input"),
        render_png(&second, 0.5).expect("valid input")
    );
}

#[test]
fn bad_paths_and_svg_are_errors_naming_the_problem() {
    let svg = field_figure(&figure()).expect("valid input");
    let pdf = tmp("field.pdf");
    let error = save(&svg, &pdf).expect_err("must fail");
    assert!(matches!(error, PlotError::UnsupportedExtension { .. }));
    assert!(error.to_string().contains("field.pdf"), "{error}");
    assert!(!pdf.exists());
    assert!(save(&svg, &tmp("no-extension")).is_err());

    let missing_dir = tmp("missing").join("deeper").join("x.svg");
    let error = save(&svg, &missing_dir).expect_err("must fail");
    assert!(matches!(error, PlotError::Io { .. }));
    assert!(error.to_string().contains("x.svg"));

    assert!(matches!(
        render_png("<svg", 1.0).expect_err("must fail"),
        PlotError::Svg(_)
    ));
    assert!(render_png(&svg, 0.0).is_err());
}
