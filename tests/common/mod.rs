//! Fixtures shared by the CLI test binaries (`mod common;` in each).

use std::path::{Path, PathBuf};

/// A fresh, empty temp folder unique to this test binary (`binary`), test
/// (`label`) and process.
pub fn tempdir(binary: &str, label: &str) -> PathBuf {
    let folder = std::env::temp_dir().join(format!("pnf-{binary}-{label}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&folder);
    std::fs::create_dir_all(&folder).expect("temp dir");
    folder
}

/// A copy of the bundled `scenarios/empty-world.toml` as it was when these
/// tests were written (no digest), so that edits to the bundled file do not
/// change what the tests check.
pub const EMPTY_WORLD: &str = r#"description = "No obstacles: a straight run to the target"
dimension = 2
world_radius = 45.0
target = [25.0, 15.0]
target_tolerance = 0.5
seed = 0

[robot]
radius = 3.0
mean = [-30.0, -10.0]
std = 2.0
speed_limit = 5.0

[controller]
kind = "pnf"
k = 2
max_collision_probability = 0.1

[simulation]
time_step = 0.02
time_limit = 30.0

[truth]
mode = "given"
robot = [-30.0, -10.0]
obstacles = []

[expect]
reached = true
termination = "reached"
max_contacts = 0
path_length = [58.1, 61.8]
max_collision_probability = 0.01
"#;

/// Writes [`EMPTY_WORLD`] as `folder/name` and returns its path.
pub fn empty_world(folder: &Path, name: &str) -> PathBuf {
    let file = folder.join(name);
    std::fs::write(&file, EMPTY_WORLD).expect("writable temp dir");
    file
}
