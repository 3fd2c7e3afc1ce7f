//! `pnf`: the command-line front end of the Probability Navigation Function
//! crates. `main` only maps the outcome of [`cli::run`] to an exit code:
//! 0 success, 1 an expectation failed, 2 bad input or usage.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    match cli::run() {
        Ok(status) => status.exit_code(),
        Err(error) => {
            // Print the whole chain once: "error: <top>\n  caused by: <cause>…"
            eprintln!("error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}
