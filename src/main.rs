//! `pnf`: the command-line front end of the Probability Navigation Function
//! crates. `main` only maps the outcome of [`cli::run`] to an exit code:
//! 0 success, 1 an expectation failed (or `pnf check`: not guaranteed),
//! 2 bad input or usage, 130 interrupted by Ctrl-C (after finishing logs
//! and summaries). A closed standard output (`pnf probability | head -1`)
//! ends the command quietly with 0, as ripgrep does.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(status) => status.exit_code(),
        Err(error) if is_broken_pipe(&error) => ExitCode::SUCCESS,
        Err(error) => {
            // Print the whole chain once: "error: <top>\n  caused by: <cause>…",
            // skipping a cause whose text the previous line already shows.
            let lines = cli::error_lines(&error);
            eprintln!("error: {}", lines[0]);
            for cause in &lines[1..] {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}

/// Whether `error` comes from writing to a closed pipe.
fn is_broken_pipe(error: &anyhow::Error) -> bool {
    let broken = Some(std::io::ErrorKind::BrokenPipe);
    error.chain().any(|cause| {
        cause.downcast_ref::<std::io::Error>().map(|io| io.kind()) == broken
            || cause
                .downcast_ref::<serde_json::Error>()
                .and_then(|json| json.io_error_kind())
                == broken
    })
}
