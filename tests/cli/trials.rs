//! `pnf trials` and `pnf trials merge` end to end: --jobs does not change
//! results, shard outputs merge into the unsharded study, merge refuses
//! shards of different studies (exit 2), the CSV has one row per run, and
//! `--record failures` writes one MCAP per failed trial that `pnf run
//! --seed <seed> --controller <c>` reproduces exactly.

use crate::harness::{TempDir, json_of, pnf_in, scenario, stderr};
use std::path::Path;
use std::process::Output;

fn pnf(args: &[&str], dir: &Path) -> Output {
    pnf_in(dir, args)
}

fn json(output: &Output) -> serde_json::Value {
    json_allowing(output, &[0])
}

/// Like [`json`], accepting the exit codes in `codes` (`pnf run` exits 1
/// when a seed other than the scenario's misses its `[expect]`).
fn json_allowing(output: &Output, codes: &[i32]) -> serde_json::Value {
    assert!(
        output.status.code().is_some_and(|c| codes.contains(&c)),
        "status {:?}, stderr: {}",
        output.status,
        stderr(output)
    );
    json_of(output)
}

// Guards --jobs determinism and shard/merge equality through the CLI: the
// per-trial rows and summaries of --jobs 1, --jobs 2 and the merge of
// --shard 0/2 and 1/2 are identical.
#[test]
fn jobs_and_shards_give_the_same_study() {
    let dir = TempDir::new("trials-shards");
    let file = scenario("paper-table1.toml");
    let base = ["trials", &file, "--trials", "4", "--seed", "3", "--json"];
    let one = json(&pnf(&[&base[..], &["--jobs", "1"]].concat(), dir.path()));
    let two = json(&pnf(&[&base[..], &["--jobs", "2"]].concat(), dir.path()));
    assert_eq!(one["rows"], two["rows"]);
    assert_eq!(one["summary"], two["summary"]);
    assert_eq!(one["rows"].as_array().expect("rows").len(), 8);

    for i in 0..2 {
        let shard = format!("{i}/2");
        let out = pnf(&[&base[..], &["--shard", &shard]].concat(), dir.path());
        std::fs::write(dir.join(format!("shard{i}.json")), &out.stdout).expect("write");
        assert!(out.status.success());
    }
    let merged = json(&pnf(
        &["trials", "merge", "shard1.json", "shard0.json", "--json"],
        dir.path(),
    ));
    assert_eq!(merged["rows"], one["rows"]);
    assert_eq!(merged["summary"], one["summary"]);
    assert_eq!(merged["complete"], true);

    // A shard of another study (different seed) is refused with exit 2.
    let other = pnf(
        &[
            "trials", &file, "--trials", "4", "--seed", "4", "--json", "--shard", "1/2",
        ],
        dir.path(),
    );
    std::fs::write(dir.join("other.json"), &other.stdout).expect("write");
    let refused = pnf(
        &["trials", "merge", "shard0.json", "other.json"],
        dir.path(),
    );
    assert_eq!(refused.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("seed differs"), "{stderr}");

    // An incomplete shard set is summarised but exits 1 (it exited 0),
    // unless --allow-incomplete.
    let partial = pnf(&["trials", "merge", "shard0.json"], dir.path());
    assert_eq!(partial.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&partial.stderr);
    assert!(stderr.contains("incomplete (4 of 8 runs)"), "{stderr}");
    let accepted = pnf(
        &["trials", "merge", "shard0.json", "--allow-incomplete"],
        dir.path(),
    );
    assert_eq!(accepted.status.code(), Some(0));
}

// Guards option validation before any work: `--jobs` above the limit and a
// `--plot` with an unsupported extension are refused at once (exit 2, no
// study run; the plot used to be refused after the whole study).
#[test]
fn bad_jobs_and_plot_are_refused_before_the_study() {
    let dir = TempDir::new("trials-refuse");
    let file = scenario("paper-table1.toml");
    let jobs = pnf(
        &["trials", &file, "--trials", "100000", "--jobs", "100000"],
        dir.path(),
    );
    assert_eq!(jobs.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&jobs.stderr).contains("--jobs: at most 1024"),
        "{}",
        String::from_utf8_lossy(&jobs.stderr)
    );
    let plot = pnf(
        &["trials", &file, "--trials", "100000", "--plot", "x.jpg"],
        dir.path(),
    );
    assert_eq!(plot.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&plot.stderr).contains("x.jpg"));
    // Nothing ran: no summary table was printed.
    assert!(jobs.stdout.is_empty() && plot.stdout.is_empty());
}

// Guards --csv (header plus one row per run) and --record failures: every
// failed run gets `<scenario>-<controller>-trial<i>-seed<s>.mcap`, and
// `pnf run --seed s --controller c` reproduces its digest and contacts.
#[test]
fn csv_and_recorded_failures_reproduce() {
    let dir = TempDir::new("trials-record");
    let file = scenario("paper-table1-c067.toml");
    let out = json(&pnf(
        &[
            "trials",
            &file,
            "--trials",
            "6",
            "--controllers",
            "pnf",
            "--json",
            "--csv",
            "runs.csv",
            "--record",
            "failures",
            "--record-dir",
            "rec",
        ],
        dir.path(),
    ));
    let csv = std::fs::read_to_string(dir.join("runs.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 7);
    assert!(csv.starts_with("index,seed,controller,"));

    let rows = out["rows"].as_array().expect("rows");
    let failed: Vec<_> = rows
        .iter()
        .filter(|r| r["contacts"].as_u64().expect("contacts") > 0)
        .collect();
    assert!(!failed.is_empty(), "the c = 0.67 scene fails in 6 trials");
    let recorded = out["recorded"].as_array().expect("recorded");
    assert_eq!(recorded.len(), failed.len());
    for row in failed {
        let seed = row["seed"].as_u64().expect("seed").to_string();
        let name = format!(
            "paper-table1-c067-pnf-trial{}-seed{seed}.mcap",
            row["index"].as_u64().expect("index")
        );
        assert!(dir.join("rec").join(&name).is_file(), "{name}");
        let single = json_allowing(
            &pnf(
                &[
                    "run",
                    &file,
                    "--seed",
                    &seed,
                    "--controller",
                    "pnf",
                    "--no-log",
                    "--json",
                ],
                dir.path(),
            ),
            &[0, 1],
        );
        assert_eq!(single["digest"], row["digest"]);
        assert_eq!(single["contacts"], row["contacts"]);
        assert_eq!(single["path_length"], row["path_length"]);
    }
}

// Guards argument validation: --trials 0 and a malformed --shard exit 2.
#[test]
fn bad_arguments_exit_2() {
    let dir = TempDir::new("trials-args");
    let file = scenario("paper-table1.toml");
    let zero = pnf(&["trials", &file, "--trials", "0"], dir.path());
    assert_eq!(zero.status.code(), Some(2));
    let shard = pnf(
        &["trials", &file, "--trials", "2", "--shard", "2/2"],
        dir.path(),
    );
    assert_eq!(shard.status.code(), Some(2));
}
