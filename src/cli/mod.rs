//! Argument parsing in two stages (clap's raw structure → validated
//! commands) and dispatch to one module per subcommand.

mod check;
mod frontier;
mod inspect;
mod layout;
pub(crate) mod numbers;
mod observer;
mod plot;
mod probability;
mod regress;
mod risk;
mod run;
mod trials;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// What a successful command reports back to `main`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Everything asked for was done and every expectation held.
    Success,
    /// The command ran but an expectation failed (exit code 1).
    ExpectationFailed,
    /// Stopped by SIGINT after finalising its output (exit code 130).
    Interrupted,
}

impl Status {
    /// The process exit code for this status.
    pub fn exit_code(self) -> ExitCode {
        match self {
            Status::Success => ExitCode::SUCCESS,
            Status::ExpectationFailed => ExitCode::from(1),
            Status::Interrupted => ExitCode::from(130),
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
    /// One closed-loop run of a scenario: prints the outcome and records an
    /// MCAP log (default `logs/<scenario>-<controller>-seed<N>.mcap`).
    Run {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// Trial seed (default: the scenario's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Controller, overriding the scenario's.
        #[arg(long, value_parser = ["pnf", "nf"])]
        controller: Option<String>,
        /// Print the full outcome as JSON.
        #[arg(long)]
        json: bool,
        /// Write the log here instead of the default path.
        #[arg(long, conflicts_with = "no_log")]
        log: Option<std::path::PathBuf>,
        /// Do not write a log.
        #[arg(long)]
        no_log: bool,
        /// Overwrite an existing log file.
        #[arg(long)]
        force: bool,
        /// Serve the run live over the Foxglove WebSocket protocol while it
        /// plays at real time (or `--rate`); waits for a viewer to
        /// subscribe before starting. The log is still written.
        #[arg(long, conflicts_with = "no_log")]
        live: bool,
        /// Port of the live view on 127.0.0.1 (default 8765; 0 picks a free
        /// port, printed on stderr).
        #[arg(long, requires = "live")]
        live_port: Option<u16>,
        /// Simulated seconds per wall second in the live view (default 1).
        #[arg(long, requires = "live")]
        rate: Option<f64>,
        /// Refuse to start a run whose estimated log is larger than this
        /// (bytes, or with a K/M/G suffix; default 4G).
        #[arg(long)]
        max_log_size: Option<String>,
    },
    /// Monte-Carlo trials of a scenario (every controller on the same
    /// seeds), summarised like the paper's Table 1; `pnf trials merge`
    /// joins `--shard` outputs.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Trials {
        #[command(subcommand)]
        action: Option<trials::RawTrialsAction>,
        #[command(flatten)]
        args: trials::RawTrialsArgs,
    },
    /// Collision probabilities for CSV rows `dim,distance,radius,variance` on
    /// stdin; writes `dim,distance,radius,variance,p,q,dp_ddistance` to stdout
    /// (q = 1 − p computed directly, 17 significant digits).
    Probability,
    /// The regression suite: runs every scenario file under PATHS (default
    /// `scenarios/`) once with its seed and checks its `[expect]` table;
    /// exit 0 all pass, 1 a check failed, 2 bad input (a broken scenario
    /// gets a failing `parse` row).
    Regress {
        /// Scenario files or folders (searched recursively for `*.toml`).
        #[arg(default_value = "scenarios")]
        paths: Vec<std::path::PathBuf>,
        /// Also write a JUnit XML report here.
        #[arg(long)]
        junit: Option<std::path::PathBuf>,
        /// Print the rows as JSON instead of the table.
        #[arg(long)]
        json: bool,
        /// Rewrite each scenario's `[expect] digest` with the measured one.
        #[arg(long)]
        update_golden: bool,
    },
    /// The convergence check (the paper's problem statement): admissibility,
    /// the paper's bound N(ε) and a numerical certificate at the scenario's
    /// k, with the smallest certified k; exit 1 if not guaranteed.
    Check {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
    },
    /// The paper's Fig. 3 view of a scenario: φ contours (as L), believed
    /// obstacles with their Δ-boundaries, start, target and the PNF and NF
    /// paths planned on the believed scene; with `--seed`, also the true
    /// obstacles and both controllers' true closed-loop paths.
    Plot {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// Output file; `.svg` or `.png` (chosen by the extension).
        #[arg(short = 'o', long = "output")]
        output: std::path::PathBuf,
        /// Also run both controllers with this trial seed (as `pnf run
        /// --seed N`) and draw the truth and the true robot paths.
        #[arg(long)]
        seed: Option<u64>,
        /// Contour grid cells per axis across the world (4..=2000).
        #[arg(long, default_value_t = 200)]
        resolution: usize,
        /// PNG pixels per SVG unit (ignored for `.svg`).
        #[arg(long, default_value_t = 2.0)]
        scale: f32,
    },
    /// The predicted path-level collision probability of the scenario's plan
    /// (per obstacle and joint), the probability that the start already
    /// overlaps an obstacle, and the largest per-instant probability along
    /// the plan; for `path_risk = ε`, the per-instant level found.
    Risk {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// Controller, overriding the scenario's.
        #[arg(long, value_parser = ["pnf", "nf"])]
        controller: Option<String>,
        /// Print the prediction as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Methods compared at equal realised risk: for each per-instant level
    /// Δ and controller, a study of N trials (failure rate with its
    /// interval, mean path length, predicted path risk); `--plot` draws
    /// each method's risk–length frontier.
    Frontier {
        /// The scenario file (TOML).
        scenario: std::path::PathBuf,
        /// Per-instant levels Δ, comma-separated, each in (0, 1).
        #[arg(long)]
        levels: String,
        /// Trials per level and controller.
        #[arg(long)]
        trials: u64,
        /// Controllers, comma-separated.
        #[arg(long, value_delimiter = ',', default_value = "pnf,nf", value_parser = ["pnf", "nf"])]
        controllers: Vec<String>,
        /// Study seed (default: the scenario's `seed`).
        #[arg(long)]
        seed: Option<u64>,
        /// Worker threads (default: the available cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Print the rows as JSON.
        #[arg(long)]
        json: bool,
        /// Also write the rows as CSV here.
        #[arg(long)]
        csv: Option<std::path::PathBuf>,
        /// Draw the frontier here (`.svg` or `.png`).
        #[arg(long)]
        plot: Option<std::path::PathBuf>,
        /// NF inflation rules to compare, comma-separated (`combined`: z
        /// times the combined robot–obstacle STD, the default; `obstacle`:
        /// the obstacle STD only; `uniform`: one margin for all obstacles);
        /// each beyond the scenario's own adds an NF series.
        #[arg(long, value_delimiter = ',', default_value = "combined")]
        nf_inflation: Vec<String>,
    },
    /// Channels, message counts, duration, metadata and contact episodes of
    /// an MCAP log (also of a truncated one).
    Inspect {
        /// The `.mcap` file.
        file: std::path::PathBuf,
        /// Print the inspection as JSON.
        #[arg(long)]
        json: bool,
    },
    /// A Foxglove/Lichtblick layout for a scenario or a log: one plot per
    /// obstacle of its believed collision probability against its own
    /// level, the 3-D panel framed on the world, contact timeline and log.
    Layout {
        /// A scenario file (`.toml`) or a log (`.mcap`, read through the
        /// scenario it carries).
        input: std::path::PathBuf,
        /// Where to write the layout JSON.
        #[arg(short, long)]
        output: std::path::PathBuf,
    },
}

/// A validated command, ready to run.
#[derive(Debug)]
enum Command {
    Run(run::RunArgs),
    Trials(trials::TrialsCommand),
    Probability,
    Regress(regress::RegressArgs),
    Inspect {
        file: std::path::PathBuf,
        json: bool,
    },
    Layout {
        input: std::path::PathBuf,
        output: std::path::PathBuf,
    },
    Plot(plot::PlotArgs),
    Check {
        scenario: std::path::PathBuf,
        json: bool,
    },
    Risk {
        scenario: std::path::PathBuf,
        controller: Option<pnf_sim::ControllerKind>,
        json: bool,
    },
    Frontier(frontier::FrontierArgs),
}

impl Command {
    fn from_raw(raw: RawArgs) -> Result<Command> {
        Ok(match raw.command {
            RawCommand::Run {
                scenario,
                seed,
                controller,
                json,
                log,
                no_log,
                force,
                live,
                live_port,
                rate,
                max_log_size,
            } => {
                let controller = parse_controller(controller.as_deref())?;
                let live = if live {
                    let rate = rate.unwrap_or(1.0);
                    if !(rate.is_finite() && rate > 0.0) {
                        bail!(
                            "--rate: must be a positive number of simulated seconds per wall second, got {}",
                            numbers::readable(rate)
                        );
                    }
                    Some(pnf_log::LiveOptions {
                        port: live_port.unwrap_or(8765),
                        rate,
                        ..pnf_log::LiveOptions::default()
                    })
                } else {
                    None
                };
                let max_log_size = match max_log_size {
                    Some(text) => run::parse_size(&text)
                        .with_context(|| format!("--max-log-size: {text:?}"))?,
                    None => run::DEFAULT_MAX_LOG_SIZE,
                };
                let log = match (log, no_log) {
                    (_, true) => run::LogTarget::Disabled,
                    (Some(path), false) => run::LogTarget::Path(path),
                    (None, false) => run::LogTarget::Default,
                };
                Command::Run(run::RunArgs {
                    scenario,
                    seed,
                    controller,
                    json,
                    log,
                    force,
                    live,
                    max_log_size,
                })
            }
            RawCommand::Trials { action, args } => {
                Command::Trials(trials::TrialsCommand::from_raw(action, args)?)
            }
            RawCommand::Probability => Command::Probability,
            RawCommand::Regress {
                paths,
                junit,
                json,
                update_golden,
            } => Command::Regress(regress::RegressArgs {
                paths,
                junit,
                json,
                update_golden,
            }),
            RawCommand::Inspect { file, json } => Command::Inspect { file, json },
            RawCommand::Layout { input, output } => Command::Layout { input, output },
            RawCommand::Check { scenario, json } => Command::Check { scenario, json },
            RawCommand::Frontier {
                scenario,
                levels,
                trials,
                controllers,
                seed,
                jobs,
                json,
                csv,
                plot,
                nf_inflation,
            } => {
                if trials == 0 {
                    anyhow::bail!("--trials: must be at least 1, got 0");
                }
                let mut kinds = Vec::new();
                for name in &controllers {
                    let Some(kind) = parse_controller(Some(name))? else {
                        continue;
                    };
                    if kinds.contains(&kind) {
                        anyhow::bail!("--controllers: `{name}` is listed twice");
                    }
                    kinds.push(kind);
                }
                Command::Frontier(frontier::FrontierArgs {
                    scenario,
                    levels: frontier::parse_levels(&levels)?,
                    trials,
                    controllers: kinds,
                    seed,
                    jobs: match jobs {
                        Some(0) => anyhow::bail!("--jobs: must be at least 1, got 0"),
                        Some(j) => j,
                        None => 0,
                    },
                    json,
                    csv,
                    plot,
                    nf_inflations: frontier::parse_inflations(&nf_inflation)?,
                })
            }
            RawCommand::Risk {
                scenario,
                controller,
                json,
            } => Command::Risk {
                scenario,
                controller: parse_controller(controller.as_deref())?,
                json,
            },
            RawCommand::Plot {
                scenario,
                output,
                seed,
                resolution,
                scale,
            } => Command::Plot(plot::PlotArgs {
                scenario,
                output,
                seed,
                resolution,
                scale,
            }),
        })
    }
}

/// `--controller pnf|nf`.
fn parse_controller(word: Option<&str>) -> Result<Option<pnf_sim::ControllerKind>> {
    Ok(match word {
        None => None,
        Some("pnf") => Some(pnf_sim::ControllerKind::Pnf),
        Some("nf") => Some(pnf_sim::ControllerKind::Nf),
        Some(other) => anyhow::bail!("--controller: expected pnf or nf, got `{other}`"),
    })
}

/// The lines an error is reported with: its message, then each cause whose
/// text the cause before it does not already show (`main` prints them as
/// `error: …` and `  caused by: …`; `pnf trials --json` joins them).
pub fn error_lines(error: &anyhow::Error) -> Vec<String> {
    let mut lines = vec![error.to_string()];
    let mut previous = lines[0].clone();
    for cause in error.chain().skip(1) {
        let text = cause.to_string();
        if !previous.contains(&text) {
            lines.push(text.clone());
        }
        previous = text;
    }
    lines
}

/// Parses the process arguments and runs the command.
///
/// Usage errors exit through clap with code 2; every other error is
/// returned (and printed with its chain by `main`, exit code 2).
pub fn run() -> Result<Status> {
    let raw = RawArgs::parse();
    let interrupted = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    {
        // SIGINT sets the flag; long-running commands poll it and finish
        // their output properly (exit 130). A second Ctrl-C exits at once.
        let flag = interrupted.clone();
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, std::sync::atomic::Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }
    match Command::from_raw(raw)? {
        Command::Run(args) => run::run(&args, interrupted),
        Command::Trials(command) => trials::run(&command, interrupted),
        Command::Probability => {
            let stdin = std::io::stdin().lock();
            let stdout = std::io::stdout().lock();
            probability::run(stdin, stdout)?;
            Ok(Status::Success)
        }
        Command::Regress(args) => regress::run(&args, std::io::stdout().lock()),
        Command::Plot(args) => {
            plot::run(&args, std::io::stdout().lock())?;
            Ok(Status::Success)
        }
        Command::Inspect { file, json } => {
            inspect::run(&file, json, std::io::stdout().lock())?;
            Ok(Status::Success)
        }
        Command::Layout { input, output } => {
            layout::run(&input, &output)?;
            Ok(Status::Success)
        }
        Command::Frontier(args) => frontier::run(&args, interrupted),
        Command::Risk {
            scenario,
            controller,
            json,
        } => {
            risk::run(&scenario, controller, json, std::io::stdout().lock())?;
            Ok(Status::Success)
        }
        Command::Check { scenario, json } => {
            let guaranteed = check::run(&scenario, json, std::io::stdout().lock())?;
            Ok(if guaranteed {
                Status::Success
            } else {
                Status::ExpectationFailed
            })
        }
    }
}
