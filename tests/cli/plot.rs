//! `pnf plot`: the real binary on bundled scenarios (low resolution, so
//! the tests stay fast).

use crate::harness::{TempDir, pnf, scenario, stderr, stdout, utf8};

// Guards the SVG output: it parses (usvg), draws both planned paths with
// their labels, and draws no true paths without --seed.
#[test]
fn svg_parses_and_has_both_labelled_paths() {
    let dir = TempDir::new("plot-svg");
    let file = dir.join("fig3a.svg");
    let output = pnf(&[
        "plot",
        &scenario("paper-fig3a.toml"),
        "-o",
        utf8(&file),
        "--resolution",
        "24",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let svg = std::fs::read_to_string(&file).expect("svg written");
    let tree = pnf_plot::resvg::usvg::Tree::from_str(&svg, &Default::default());
    assert!(tree.is_ok(), "the SVG parses: {:?}", tree.err());
    assert!(svg.contains("id=\"trajectory-0\""), "PNF path drawn");
    assert!(svg.contains("id=\"trajectory-1\""), "NF path drawn");
    assert!(
        !svg.contains("id=\"trajectory-2\""),
        "no true paths without --seed"
    );
    assert!(svg.contains("PNF plan (reached)"), "PNF path labelled");
    assert!(svg.contains("NF plan ("), "NF path labelled");
}

// Guards the PNG output and --seed: the file has the PNG signature and the
// summary lists both true paths of that seed.
#[test]
fn png_with_seed_has_the_signature_and_true_paths() {
    let dir = TempDir::new("plot-png");
    let file = dir.join("empty.png");
    let output = pnf(&[
        "plot",
        &scenario("empty-world.toml"),
        "-o",
        utf8(&file),
        "--resolution",
        "16",
        "--seed",
        "3",
        "--scale",
        "0.5",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let bytes = std::fs::read(&file).expect("png written");
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"), "PNG signature");
    let stdout = stdout(&output);
    assert!(stdout.contains("PNF true path (seed 3)"), "{stdout}");
    assert!(stdout.contains("NF true path (seed 3)"), "{stdout}");
}

// Guards an unsupported output extension: exit 2 naming the path, and no
// file written.
#[test]
fn bad_extension_exits_2_naming_the_path() {
    let dir = TempDir::new("plot-ext");
    let file = dir.join("figure.pdf");
    let output = pnf(&[
        "plot",
        &scenario("paper-fig3a.toml"),
        "-o",
        utf8(&file),
        "--resolution",
        "8",
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("figure.pdf"),
        "{}",
        stderr(&output)
    );
    assert!(!file.exists());
}

// Guards a missing scenario file: exit 2 naming the path.
#[test]
fn missing_scenario_exits_2_naming_the_path() {
    let dir = TempDir::new("plot-missing");
    let output = pnf(&[
        "plot",
        "scenarios/no-such-scenario.toml",
        "-o",
        utf8(&dir.join("x.svg")),
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("no-such-scenario.toml"),
        "{}",
        stderr(&output)
    );
}

// Guards 3-D plots: a spatial scene is drawn as a labelled slice, with the
// planned and the true paths of the seed.
#[test]
fn spatial_scenario_with_seed_is_sliced_and_draws_truth() {
    let dir = TempDir::new("plot-spatial");
    let file = dir.join("spheres.svg");
    let output = pnf(&[
        "plot",
        &scenario("sphere-pair.toml"),
        "-o",
        utf8(&file),
        "--resolution",
        "12",
        "--seed",
        "2",
    ]);
    assert!(output.status.success(), "{}", stderr(&output));
    let svg = std::fs::read_to_string(&file).expect("svg written");
    assert!(svg.contains("slice z = "), "3-D is shown as a slice");
    assert!(svg.contains("id=\"trajectory-3\""), "plans and true paths");
    assert!(svg.contains("PNF true, seed 2"));
    assert!(svg.contains("NF true, seed 2"));
}
