//! `pnf plot`: the real binary on bundled scenarios (low resolution, so
//! the tests stay fast).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pnf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pnf"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the pnf binary runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pnf-cli-plot-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn scenario(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
        .display()
        .to_string()
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn svg_parses_and_has_both_labelled_paths() {
    let dir = temp_dir("svg");
    let file = dir.join("fig3a.svg");
    let output = pnf(&[
        "plot",
        &scenario("paper-fig3a.toml"),
        "-o",
        &file.display().to_string(),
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
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn png_with_seed_has_the_signature_and_true_paths() {
    let dir = temp_dir("png");
    let file = dir.join("empty.png");
    let output = pnf(&[
        "plot",
        &scenario("empty-world.toml"),
        "-o",
        &file.display().to_string(),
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
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("PNF true path (seed 3)"), "{stdout}");
    assert!(stdout.contains("NF true path (seed 3)"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_extension_exits_2_naming_the_path() {
    let dir = temp_dir("ext");
    let file = dir.join("figure.pdf");
    let output = pnf(&[
        "plot",
        &scenario("paper-fig3a.toml"),
        "-o",
        &file.display().to_string(),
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
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn missing_scenario_exits_2_naming_the_path() {
    let dir = temp_dir("missing");
    let output = pnf(&[
        "plot",
        "scenarios/no-such-scenario.toml",
        "-o",
        &dir.join("x.svg").display().to_string(),
    ]);
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    assert!(
        stderr(&output).contains("no-such-scenario.toml"),
        "{}",
        stderr(&output)
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn spatial_scenario_with_seed_is_sliced_and_draws_truth() {
    let dir = temp_dir("spatial");
    let file = dir.join("spheres.svg");
    let output = pnf(&[
        "plot",
        &scenario("sphere-pair.toml"),
        "-o",
        &file.display().to_string(),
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
    std::fs::remove_dir_all(&dir).ok();
}
