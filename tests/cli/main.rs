//! The command-line tests: one test binary for the whole `pnf` CLI (as
//! ripgrep does), so it is linked once and its tests share the machine.
//! Every test runs the real binary (`CARGO_BIN_EXE_pnf`) through the shared
//! [`harness`]; nothing is written into the repository.
//!
//! - [`broken`]: every `tests/broken/*.toml` is rejected with the message
//!   in its insta snapshot (`snapshots/`), one generated test per file.
//! - [`regression`]: every `scenarios/*.toml` meets its `[expect]` under
//!   `pnf regress FILE`, one generated test per file.
//! - [`covariance`]: anisotropic scenarios: refusals and ellipses in the log.
//! - [`check`], [`errors`], [`inspect`], [`json`], [`plot`],
//!   [`probability`], [`run`], [`trials`]: the subcommands, their exit
//!   codes, outputs and logs.
//!
//! Run one module with `cargo test --test cli broken::` (the filter is a
//! substring of `module::test`).
//!
//! Adding a test: put a `#[test]` in the module of its subcommand, opening
//! with a `// Guards …` comment that says what it protects (the bug, the
//! message or the guarantee), and run the binary through [`harness`]
//! (`pnf(&[…])`, `pnf_in`, `pnf_with_stdin`; files in a [`harness::TempDir`]
//! named after the test). A new bad-input message needs only a file
//! `tests/broken/NAME.toml` and its snapshot; a new regression case only a
//! file `scenarios/NAME.toml` with an `[expect]` table. A new module is a
//! `mod` line here.

mod harness;

mod broken;
mod check;
mod covariance;
mod docs;
mod errors;
mod inspect;
mod json;
mod plot;
mod probability;
mod regression;
mod risk;
mod run;
mod trials;
mod viewer;
