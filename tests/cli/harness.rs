//! What every CLI test needs: running the real `pnf` binary, temp folders,
//! paths into the repository and the shared scenario fixtures.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// The repository root (the root package's manifest folder).
pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A `pnf` command run from the repository root with stdin closed, so that
/// relative paths such as `scenarios/empty-world.toml` resolve and nothing
/// waits for input.
pub fn pnf_command() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_pnf"));
    command.current_dir(ROOT).stdin(Stdio::null());
    command
}

/// Runs `pnf ARGS…` from the repository root and waits for it.
pub fn pnf(args: &[&str]) -> Output {
    pnf_command()
        .args(args)
        .output()
        .expect("the pnf binary runs")
}

/// Runs `pnf ARGS…` from `dir` (for commands that read or write relative
/// paths) and waits for it.
pub fn pnf_in(dir: &Path, args: &[&str]) -> Output {
    pnf_command()
        .current_dir(dir)
        .args(args)
        .output()
        .expect("the pnf binary runs")
}

/// Runs `pnf ARGS…` with `input` on its stdin and waits for it.
pub fn pnf_with_stdin(args: &[&str], input: &str) -> Output {
    let mut child = pnf_command()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the pnf binary starts");
    child
        .stdin
        .take()
        .expect("a piped stdin")
        .write_all(input.as_bytes())
        .expect("pnf reads its stdin");
    child.wait_with_output().expect("pnf finishes")
}

/// Bytes as text, invalid UTF-8 replaced.
pub fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// The run's stderr as text.
pub fn stderr(output: &Output) -> String {
    text(&output.stderr)
}

/// The run's stdout as text.
pub fn stdout(output: &Output) -> String {
    text(&output.stdout)
}

/// Asserts exit code `code`, that stderr contains `stderr_part`, and no panic.
pub fn assert_exit(output: &Output, code: i32, stderr_part: &str) {
    let stderr = stderr(output);
    assert_eq!(
        output.status.code(),
        Some(code),
        "stdout:\n{}\nstderr:\n{stderr}",
        stdout(output)
    );
    assert!(
        stderr.contains(stderr_part),
        "stderr lacks `{stderr_part}`:\n{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
}

/// The run's stdout parsed as JSON; panics with both streams when it is not.
pub fn json_of(output: &Output) -> serde_json::Value {
    serde_json::from_slice(&output.stdout).unwrap_or_else(|error| {
        panic!(
            "stdout is not JSON ({error}):\n{}\nstderr:\n{}",
            stdout(output),
            stderr(output)
        )
    })
}

/// The absolute path of the bundled `scenarios/NAME`.
pub fn scenario(name: &str) -> String {
    Path::new(ROOT)
        .join("scenarios")
        .join(name)
        .display()
        .to_string()
}

/// A fresh, empty temp folder unique to this process and call, removed when
/// dropped, except when the test is failing (then it is kept to look at).
pub struct TempDir(PathBuf);

impl TempDir {
    /// Creates `pnf-cli-PID-N-LABEL` in the system temp folder.
    pub fn new(label: &str) -> TempDir {
        static COUNT: AtomicUsize = AtomicUsize::new(0);
        let n = COUNT.fetch_add(1, Ordering::Relaxed);
        let folder =
            std::env::temp_dir().join(format!("pnf-cli-{}-{n}-{label}", std::process::id()));
        let _ = std::fs::remove_dir_all(&folder);
        std::fs::create_dir_all(&folder).expect("temp dir");
        TempDir(folder)
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.0
    }

    /// `folder/name`.
    pub fn join(&self, name: impl AsRef<Path>) -> PathBuf {
        self.0.join(name)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A path as `&str` (temp paths are UTF-8 here).
pub fn utf8(path: &Path) -> &str {
    path.to_str().expect("a UTF-8 path")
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

/// The empty world with its path-length expectation made impossible, as
/// `folder/impossible.toml`.
pub fn failing_scenario(folder: &Path) -> PathBuf {
    let broken = EMPTY_WORLD.replace("path_length = [58.1, 61.8]", "path_length = [1.0, 2.0]");
    assert_ne!(broken, EMPTY_WORLD);
    let file = folder.join("impossible.toml");
    std::fs::write(&file, broken).expect("writable temp dir");
    file
}
