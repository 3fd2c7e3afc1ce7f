//! `pnf trials` arguments: clap's raw structure and the validated command.

use anyhow::{Context, Result, bail};
use pnf_sim::ControllerKind;
use pnf_sim::trials::Shard;
use std::path::PathBuf;

/// Most worker threads `--jobs` accepts.
pub const MAX_JOBS: usize = 1024;

/// `pnf trials merge`.
#[derive(Debug, clap::Subcommand)]
pub enum RawTrialsAction {
    /// Join the `--json` outputs of `--shard` runs of one study (same
    /// scenario, seed, trial count and controllers) and summarise them.
    Merge {
        /// The shard JSON files.
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Print the merged study (summary and per-trial rows) as JSON.
        #[arg(long)]
        json: bool,
        /// Write one CSV row per trial to FILE.
        #[arg(long, value_name = "FILE")]
        csv: Option<PathBuf>,
        /// Accept a merge that lacks shards or runs (it is summarised and
        /// marked INCOMPLETE; without this flag it exits 1).
        #[arg(long)]
        allow_incomplete: bool,
        /// Add the merge's wall time to --json (under `timings`).
        #[arg(long)]
        timings: bool,
    },
}

/// The flags of `pnf trials SCENARIO`.
#[derive(Debug, clap::Args)]
pub struct RawTrialsArgs {
    /// The scenario file (TOML).
    #[arg(required = true)]
    scenario: Option<PathBuf>,
    /// Number of trials N.
    #[arg(long, required = true)]
    trials: Option<u64>,
    /// Study seed S (default: the scenario's `seed`).
    #[arg(long)]
    seed: Option<u64>,
    /// Controllers compared on every trial, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "pnf,nf", value_parser = ["pnf", "nf"])]
    controllers: Vec<String>,
    /// Worker threads (default: the available cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Print the full summary and per-trial rows as JSON.
    #[arg(long)]
    json: bool,
    /// Write one CSV row per trial to FILE.
    #[arg(long, value_name = "FILE")]
    csv: Option<PathBuf>,
    /// Which trials to record as MCAP logs.
    #[arg(long, default_value = "none", value_parser = ["none", "failures", "all"])]
    record: String,
    /// Directory of the recorded logs.
    #[arg(long, value_name = "DIR", default_value = "logs")]
    record_dir: PathBuf,
    /// Run only the trial indices ≡ I (mod COUNT); `env/COUNT` takes I from
    /// SLURM_ARRAY_TASK_ID (Slurm job array) or JOB_COMPLETION_INDEX
    /// (Kubernetes Indexed Job).
    #[arg(long, value_name = "I/COUNT|env/COUNT")]
    shard: Option<String>,
    /// Draw failure rates and path lengths to FILE (.svg or .png).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Add the wall time to --json (under `timings`; everything else in
    /// the JSON is deterministic).
    #[arg(long)]
    timings: bool,
    /// Build every field afresh (for benchmarking the field cache; the
    /// results are identical).
    #[arg(long, hide = true)]
    no_field_cache: bool,
}

/// Which trials get an MCAP log.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Record {
    /// None.
    None,
    /// Trials with at least one real contact.
    Failures,
    /// Every run.
    All,
}

/// Validated `pnf trials SCENARIO` arguments.
#[derive(Debug, Clone)]
pub struct TrialsArgs {
    pub(super) scenario: PathBuf,
    pub(super) trials: u64,
    pub(super) seed: Option<u64>,
    pub(super) controllers: Vec<ControllerKind>,
    pub(super) jobs: usize,
    pub(super) json: bool,
    pub(super) csv: Option<PathBuf>,
    pub(super) record: Record,
    pub(super) record_dir: PathBuf,
    pub(super) shard: Option<Shard>,
    pub(super) plot: Option<PathBuf>,
    pub(super) quiet: bool,
    pub(super) timings: bool,
    pub(super) field_cache: bool,
}

/// A validated `pnf trials` command.
#[derive(Debug, Clone)]
pub enum TrialsCommand {
    /// Run a study.
    Run(TrialsArgs),
    /// Merge shard outputs.
    Merge {
        /// Shard JSON files.
        files: Vec<PathBuf>,
        /// `--json`.
        json: bool,
        /// `--csv`.
        csv: Option<PathBuf>,
        /// `--allow-incomplete`.
        allow_incomplete: bool,
        /// `--timings`.
        timings: bool,
    },
}

impl TrialsCommand {
    /// Validates the raw clap values.
    pub fn from_raw(action: Option<RawTrialsAction>, raw: RawTrialsArgs) -> Result<Self> {
        if let Some(RawTrialsAction::Merge {
            files,
            json,
            csv,
            allow_incomplete,
            timings,
        }) = action
        {
            return Ok(TrialsCommand::Merge {
                files,
                json,
                csv,
                allow_incomplete,
                timings,
            });
        }
        let scenario = raw
            .scenario
            .context("trials: the SCENARIO argument is required")?;
        let trials = raw.trials.context("trials: --trials N is required")?;
        if trials == 0 {
            bail!("--trials: must be at least 1, got 0");
        }
        let mut controllers = Vec::new();
        for name in &raw.controllers {
            let kind = match name.as_str() {
                "pnf" => ControllerKind::Pnf,
                "nf" => ControllerKind::Nf,
                other => bail!("--controllers: expected pnf or nf, got `{other}`"),
            };
            if controllers.contains(&kind) {
                bail!("--controllers: `{name}` is listed twice");
            }
            controllers.push(kind);
        }
        let jobs = match raw.jobs {
            Some(0) => bail!("--jobs: must be at least 1, got 0"),
            Some(j) if j > MAX_JOBS => bail!(
                "--jobs: at most {MAX_JOBS} worker threads, got {j} (runs are independent; more threads than cores only add memory)"
            ),
            Some(j) => j,
            None => 0,
        };
        let record = match raw.record.as_str() {
            "none" => Record::None,
            "failures" => Record::Failures,
            "all" => Record::All,
            other => bail!("--record: expected none, failures or all, got `{other}`"),
        };
        let shard = raw
            .shard
            .as_deref()
            .map(|text| parse_shard(text, |name| std::env::var(name).ok()))
            .transpose()?;
        // Outputs are checked before any trial runs (a `--plot x.jpg` was
        // refused only after the whole study).
        if let Some(plot) = &raw.plot {
            super::super::plot::check_extension(plot)?;
        }
        if let Some(csv) = &raw.csv {
            super::super::plot::check_output_path(csv)?;
        }
        Ok(TrialsCommand::Run(TrialsArgs {
            scenario,
            trials,
            seed: raw.seed,
            controllers,
            jobs,
            json: raw.json,
            csv: raw.csv,
            record,
            record_dir: raw.record_dir,
            shard,
            plot: raw.plot,
            quiet: raw.quiet,
            timings: raw.timings,
            field_cache: !raw.no_field_cache,
        }))
    }
}

/// The scheduler variables `--shard env/COUNT` reads, with their source.
pub const SHARD_INDEX_VARIABLES: [(&str, &str); 2] = [
    ("SLURM_ARRAY_TASK_ID", "Slurm job array"),
    ("JOB_COMPLETION_INDEX", "Kubernetes Indexed Job"),
];

/// Parses `--shard I/COUNT`, or `env/COUNT` with I from the scheduler's
/// variable (`env` looks a variable up): exactly one of
/// [`SHARD_INDEX_VARIABLES`] set, or both set to the same value; an
/// integer in `0..COUNT`.
pub fn parse_shard(text: &str, env: impl Fn(&str) -> Option<String>) -> Result<Shard> {
    let Some(count_text) = text.strip_prefix("env/") else {
        return Ok(Shard::parse(text)?);
    };
    let count: u64 = match count_text.trim().parse() {
        Ok(count) if count >= 1 => count,
        _ => bail!("--shard env/COUNT: COUNT must be an integer >= 1, got `{count_text}`"),
    };
    let names =
        "SLURM_ARRAY_TASK_ID (Slurm job array) or JOB_COMPLETION_INDEX (Kubernetes Indexed Job)";
    let set: Vec<(&str, String)> = SHARD_INDEX_VARIABLES
        .iter()
        .filter_map(|(name, _)| env(name).map(|value| (*name, value)))
        .collect();
    let (name, value) = match set.as_slice() {
        [] => bail!("--shard {text}: the shard index comes from {names}, and neither is set"),
        [one] => one.clone(),
        [(a, x), (b, y), ..] => {
            if x.trim() != y.trim() {
                bail!("--shard {text}: {a} = `{x}` and {b} = `{y}` disagree (set one of them)");
            }
            (*a, x.clone())
        }
    };
    match value.trim().parse::<u64>() {
        Ok(index) if index < count => Ok(Shard { index, count }),
        _ => bail!(
            "--shard {text}: {name} = `{value}` is not a shard index: {names} must hold an integer I with 0 <= I < {count}"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::parse_shard;
    use pnf_sim::trials::Shard;

    fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
        move |name| {
            vars.iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v.to_string())
        }
    }

    // Guards `--shard env/COUNT`: the index from either scheduler variable,
    // agreement when both are set, and errors naming both variables.
    #[test]
    fn shard_index_from_the_scheduler() {
        let slurm = [("SLURM_ARRAY_TASK_ID", "2")];
        assert_eq!(
            parse_shard("env/4", env(&slurm)).expect("slurm"),
            Shard { index: 2, count: 4 }
        );
        let k8s = [("JOB_COMPLETION_INDEX", "3")];
        assert_eq!(
            parse_shard("env/4", env(&k8s)).expect("k8s"),
            Shard { index: 3, count: 4 }
        );
        let both = [("SLURM_ARRAY_TASK_ID", "1"), ("JOB_COMPLETION_INDEX", "1")];
        assert_eq!(
            parse_shard("env/2", env(&both)).expect("agree"),
            Shard { index: 1, count: 2 }
        );
        assert_eq!(
            parse_shard("1/3", env(&[])).expect("plain"),
            Shard { index: 1, count: 3 }
        );
        let message = |text: &str, vars: &[(&str, &str)]| {
            format!("{:#}", parse_shard(text, env(vars)).expect_err(text))
        };
        assert_eq!(
            message("env/4", &[]),
            "--shard env/4: the shard index comes from SLURM_ARRAY_TASK_ID (Slurm job array) or JOB_COMPLETION_INDEX (Kubernetes Indexed Job), and neither is set"
        );
        assert_eq!(
            message("env/4", &[("JOB_COMPLETION_INDEX", "4")]),
            "--shard env/4: JOB_COMPLETION_INDEX = `4` is not a shard index: SLURM_ARRAY_TASK_ID (Slurm job array) or JOB_COMPLETION_INDEX (Kubernetes Indexed Job) must hold an integer I with 0 <= I < 4"
        );
        assert!(
            message("env/4", &[("SLURM_ARRAY_TASK_ID", "x")]).contains("`x` is not a shard index")
        );
        assert_eq!(
            message(
                "env/4",
                &[("SLURM_ARRAY_TASK_ID", "1"), ("JOB_COMPLETION_INDEX", "2")]
            ),
            "--shard env/4: SLURM_ARRAY_TASK_ID = `1` and JOB_COMPLETION_INDEX = `2` disagree (set one of them)"
        );
        assert_eq!(
            message("env/0", &[("SLURM_ARRAY_TASK_ID", "0")]),
            "--shard env/COUNT: COUNT must be an integer >= 1, got `0`"
        );
    }
}
