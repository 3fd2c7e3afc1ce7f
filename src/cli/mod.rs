//! Argument parsing in two stages (clap's raw structure → validated
//! commands) and dispatch to one module per subcommand.

mod probability;

use anyhow::Result;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// What a successful command reports back to `main`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Everything asked for was done and every expectation held.
    Success,
}

impl Status {
    /// The process exit code for this status.
    pub fn exit_code(self) -> ExitCode {
        match self {
            Status::Success => ExitCode::SUCCESS,
        }
    }
}

/// Raw command line, exactly as clap parses it.
#[derive(Debug, Parser)]
#[command(
    name = "pnf",
    version,
    about = "Probability Navigation Function: collision probabilities, planning and physics-in-the-loop trials"
)]
struct RawArgs {
    #[command(subcommand)]
    command: RawCommand,
}

#[derive(Debug, Subcommand)]
enum RawCommand {
    /// Collision probabilities for CSV rows `dim,distance,radius,variance` on
    /// stdin; writes `dim,distance,radius,variance,p,q,dp_ddistance` to stdout
    /// (q = 1 − p computed directly, 17 significant digits).
    Probability,
}

/// A validated command, ready to run.
#[derive(Debug)]
enum Command {
    Probability,
}

impl Command {
    fn from_raw(raw: RawArgs) -> Result<Command> {
        Ok(match raw.command {
            RawCommand::Probability => Command::Probability,
        })
    }
}

/// Parses the process arguments and runs the command.
///
/// Usage errors exit through clap with code 2; every other error is
/// returned (and printed with its chain by `main`, exit code 2).
pub fn run() -> Result<Status> {
    let raw = RawArgs::parse();
    match Command::from_raw(raw)? {
        Command::Probability => {
            let stdin = std::io::stdin().lock();
            let stdout = std::io::stdout().lock();
            probability::run(stdin, stdout)?;
            Ok(Status::Success)
        }
    }
}
