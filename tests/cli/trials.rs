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

// Guards the JSON document of a study that fails part-way (exit 2): it is
// still closed, so the rows handed on before the failure parse, with
// `complete: false`, the error as printed on stderr and the logs recorded
// so far, and no summary. The failure is injected by a directory standing
// where the third trial's log is to be written (`--record all`).
#[test]
fn a_study_failing_part_way_closes_its_json() {
    let dir = TempDir::new("trials-abort");
    let file = scenario("paper-table1.toml");
    let args = |record_dir: &'static str| {
        [
            "trials",
            file.as_str(),
            "--trials",
            "4",
            "--controllers",
            "pnf",
            "--jobs",
            "1",
            "--json",
            "--record",
            "all",
            "--record-dir",
            record_dir,
        ]
    };
    let full = json(&pnf(&args("first"), dir.path()));
    let names: Vec<String> = full["recorded"]
        .as_array()
        .expect("recorded")
        .iter()
        .map(|p| {
            let path = Path::new(p.as_str().expect("path"));
            path.file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    assert_eq!(names.len(), 4);
    std::fs::create_dir_all(dir.join("second").join(&names[2])).expect("blocker");
    let failed = pnf(&args("second"), dir.path());
    assert_eq!(failed.status.code(), Some(2), "{}", stderr(&failed));
    let value: serde_json::Value =
        serde_json::from_slice(&failed.stdout).expect("the document is closed and parses");
    assert_eq!(value["complete"], false);
    assert!(value.get("summary").is_none(), "no partial summary");
    let message = value["error"].as_str().expect("error");
    assert!(message.contains(names[2].as_str()), "{message}");
    // As on stderr: each cause once.
    assert_eq!(
        message.matches("os error").count(),
        stderr(&failed).matches("os error").count(),
        "{message}"
    );
    assert!(
        stderr(&failed).contains(names[2].as_str()),
        "{}",
        stderr(&failed)
    );
    // The rows before the failing one, identical to the full study's.
    let rows = value["rows"].as_array().expect("rows");
    assert!(!rows.is_empty() && rows.len() <= 3, "{} rows", rows.len());
    for (row, reference) in rows.iter().zip(full["rows"].as_array().expect("rows")) {
        assert_eq!(row, reference);
    }
    assert_eq!(value["recorded"].as_array().expect("recorded").len(), 2);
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

/// `pnf trials ARGS…` from the repository root, scheduler variables cleared
/// (a test run inside a Slurm job must not see its own array index).
fn pnf_root(args: &[&str], vars: &[(&str, &str)]) -> Output {
    let mut command = crate::harness::pnf_command();
    command
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX");
    for (name, value) in vars {
        command.env(name, value);
    }
    command.args(args).output().expect("the pnf binary runs")
}

/// The text table without its wall time (`, 0.42 s wall`).
fn without_wall(text: &[u8]) -> String {
    let text = String::from_utf8_lossy(text);
    let mut out = String::new();
    for line in text.lines() {
        match line.find(" s wall") {
            Some(end) => {
                let start = line[..end].rfind(", ").expect("`, N s wall`");
                out.push_str(&line[..start]);
                out.push_str(&line[end + " s wall".len()..]);
            }
            None => out.push_str(line),
        }
        out.push('\n');
    }
    out
}

/// Asserts `new` equals `old` value for value, allowing only the sample
/// standard deviations (`std`, Welford now, two-pass before) to differ in
/// the last bits.
fn assert_same_json(new: &serde_json::Value, old: &serde_json::Value, path: &str) {
    use serde_json::Value;
    match (new, old) {
        (Value::Object(a), Value::Object(b)) => {
            let keys = |m: &serde_json::Map<String, Value>| m.keys().cloned().collect::<Vec<_>>();
            assert_eq!(keys(a), keys(b), "keys of {path}");
            for (key, value) in a {
                assert_same_json(value, &b[key], &format!("{path}.{key}"));
            }
        }
        (Value::Array(a), Value::Array(b)) => {
            assert_eq!(a.len(), b.len(), "length of {path}");
            for (i, (x, y)) in a.iter().zip(b).enumerate() {
                assert_same_json(x, y, &format!("{path}[{i}]"));
            }
        }
        (Value::Number(x), Value::Number(y)) if path.ends_with(".std") => {
            let (x, y) = (x.as_f64().expect("f64"), y.as_f64().expect("f64"));
            assert!((x - y).abs() <= 1e-14 * y.abs(), "{path}: {x} vs {y}");
        }
        _ => assert_eq!(new, old, "{path}"),
    }
}

/// Removes the `seed_hex` keys (added beside every seed) after checking them.
fn strip_seed_hex(value: &mut serde_json::Value) {
    if let Some(object) = value.as_object_mut() {
        if let Some(hex) = object.remove("seed_hex") {
            let seed = object["seed"].as_u64().expect("a seed beside seed_hex");
            assert_eq!(hex, format!("0x{seed:016x}"));
        }
        for child in object.values_mut() {
            strip_seed_hex(child);
        }
    } else if let Some(array) = value.as_array_mut() {
        array.iter_mut().for_each(strip_seed_hex);
    }
}

// Guards the streamed outputs against main's: for a small study (Table 1
// scene at c = 0.67, 6 trials, failures included) the CSV and the text
// table are byte-identical to the ones main's binary wrote
// (tests/cli/golden/, wall time removed), the JSON has the same values
// (only `seed_hex` added and `wall_seconds` gone; `std` within 1e-14
// relative: Welford instead of two-pass); and --jobs 1 and --jobs 2 give
// byte-identical CSV, JSON and text.
#[test]
fn streamed_outputs_match_main_and_do_not_depend_on_jobs() {
    let dir = TempDir::new("trials-golden");
    let golden = Path::new(crate::harness::ROOT).join("tests/cli/golden");
    let mut outputs = Vec::new();
    for jobs in ["1", "2"] {
        let csv = dir.join(format!("jobs{jobs}.csv"));
        let csv = csv.to_str().expect("utf-8");
        let base = [
            "trials",
            "scenarios/paper-table1-c067.toml",
            "--trials",
            "6",
            "--seed",
            "3",
            "--jobs",
            jobs,
        ];
        let json = pnf_root(&[&base[..], &["--json", "--csv", csv]].concat(), &[]);
        assert!(json.status.success(), "{}", stderr(&json));
        let text = pnf_root(&base, &[]);
        assert!(text.status.success(), "{}", stderr(&text));
        let csv = std::fs::read_to_string(csv).expect("csv");
        outputs.push((json.stdout, without_wall(&text.stdout), csv));
    }
    assert_eq!(outputs[0], outputs[1], "--jobs 1 and --jobs 2 differ");
    let (json, text, csv) = &outputs[0];
    let read = |name: &str| std::fs::read_to_string(golden.join(name)).expect("golden file");
    assert_eq!(csv, &read("trials-c067.csv"));
    assert_eq!(text, &read("trials-c067.txt"));
    let mut new: serde_json::Value = serde_json::from_slice(json).expect("JSON");
    strip_seed_hex(&mut new);
    let old: serde_json::Value = serde_json::from_str(&read("trials-c067.json")).expect("JSON");
    assert_same_json(&new, &old, "$");
    assert_eq!(new["rows"].as_array().expect("rows").len(), 12);
}

// Guards `--shard env/COUNT`: three shards run as separate processes, the
// index from SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX, merge into a
// JSON and CSV byte-identical to the unsharded study's (so `trials --json`
// and `trials merge --json` have the same keys in the same order); without
// either variable, or with the two disagreeing, `env/3` is refused naming
// both (exit 2).
#[test]
fn env_shards_merge_into_the_unsharded_study() {
    let dir = TempDir::new("trials-env-shards");
    let at = |name: &str| dir.join(name).to_str().expect("utf-8").to_string();
    let base = [
        "trials",
        "scenarios/paper-table1.toml",
        "--trials",
        "5",
        "--seed",
        "11",
        "--json",
        "--quiet",
    ];
    let whole_csv = at("whole.csv");
    let whole = pnf_root(&[&base[..], &["--csv", &whole_csv]].concat(), &[]);
    assert!(whole.status.success(), "{}", stderr(&whole));
    let mut files = Vec::new();
    for (i, variable) in [
        "SLURM_ARRAY_TASK_ID",
        "JOB_COMPLETION_INDEX",
        "SLURM_ARRAY_TASK_ID",
    ]
    .iter()
    .enumerate()
    {
        let index = i.to_string();
        let out = pnf_root(
            &[&base[..], &["--shard", "env/3"]].concat(),
            &[(variable, &index)],
        );
        assert!(out.status.success(), "{}", stderr(&out));
        let part = json_of(&out);
        assert_eq!(part["shard"], serde_json::json!({"index": i, "count": 3}));
        let file = at(&format!("shard{i}.json"));
        std::fs::write(&file, &out.stdout).expect("write");
        files.push(file);
    }
    let merged_csv = at("merged.csv");
    let mut args = vec!["trials", "merge", "--json", "--csv", &merged_csv];
    args.extend([&files[2], &files[0], &files[1]].map(String::as_str));
    let merged = pnf_root(&args, &[]);
    assert!(merged.status.success(), "{}", stderr(&merged));
    assert_eq!(
        String::from_utf8_lossy(&merged.stdout),
        String::from_utf8_lossy(&whole.stdout)
    );
    assert_eq!(
        std::fs::read_to_string(&merged_csv).expect("csv"),
        std::fs::read_to_string(&whole_csv).expect("csv")
    );

    let neither = pnf_root(&[&base[..], &["--shard", "env/3"]].concat(), &[]);
    assert_eq!(neither.status.code(), Some(2));
    let message = stderr(&neither);
    assert!(
        message.contains("SLURM_ARRAY_TASK_ID") && message.contains("JOB_COMPLETION_INDEX"),
        "{message}"
    );
    assert!(neither.stdout.is_empty());
    let differ = pnf_root(
        &[&base[..], &["--shard", "env/3"]].concat(),
        &[("SLURM_ARRAY_TASK_ID", "0"), ("JOB_COMPLETION_INDEX", "1")],
    );
    assert_eq!(differ.status.code(), Some(2));
    assert!(stderr(&differ).contains("disagree"), "{}", stderr(&differ));
}

/// MCAP files begin and end with this magic (a truncated file lacks the end).
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

// Guards Ctrl-C during `--record failures`: failures are recorded as their
// rows come (the first log appears long before a 100000-trial study ends;
// before, logs were written only after the study, and Ctrl-C skipped them
// all); after SIGINT the study stops (exit 130, incomplete) and every log
// written is a complete MCAP file listed in `recorded`.
#[cfg(unix)]
#[test]
fn ctrl_c_keeps_the_failure_logs_recorded_so_far() {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let dir = TempDir::new("trials-sigint");
    let record_dir = dir.join("rec");
    let child = crate::harness::pnf_command()
        .args([
            "trials",
            "scenarios/paper-table1-c067.toml",
            "--trials",
            "100000",
            "--jobs",
            "1",
            "--controllers",
            "pnf",
            "--json",
            "--quiet",
            "--record",
            "failures",
            "--record-dir",
            record_dir.to_str().expect("utf-8"),
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("pnf starts");
    let logs = || -> Vec<std::path::PathBuf> {
        let mut logs: Vec<_> = std::fs::read_dir(&record_dir)
            .map(|entries| entries.flatten().map(|e| e.path()).collect())
            .unwrap_or_default();
        logs.sort();
        logs
    };
    let started = Instant::now();
    while logs().is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no failure log after 120 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill runs");
    assert!(status.success());
    let output = child.wait_with_output().expect("pnf ends");
    assert_eq!(output.status.code(), Some(130), "{}", stderr(&output));
    let value = json_of(&output);
    assert_eq!(value["complete"], false);
    let recorded: Vec<std::path::PathBuf> = value["recorded"]
        .as_array()
        .expect("recorded")
        .iter()
        .map(|p| p.as_str().expect("a path").into())
        .collect();
    assert!(!recorded.is_empty());
    let mut listed = recorded.clone();
    listed.sort();
    assert_eq!(
        listed,
        logs(),
        "every log on disk is listed, and only those"
    );
    for path in &recorded {
        let bytes = std::fs::read(path).expect("log");
        assert!(bytes.starts_with(MCAP_MAGIC), "{}", path.display());
        assert!(
            bytes.ends_with(MCAP_MAGIC),
            "{} is truncated",
            path.display()
        );
    }
    let rows = value["rows"].as_array().expect("rows");
    assert!(rows.len() < 100_000);
    let failed = rows
        .iter()
        .filter(|r| r["contacts"].as_u64() > Some(0))
        .count();
    assert!(failed >= recorded.len());
}

// Guards readable numbers in messages: a level of 1e300 is echoed as
// `1e300` (it was printed with all 301 digits), and a threshold label or
// table cell keeps the exponent form.
#[test]
fn huge_numbers_are_echoed_readably() {
    let out = pnf_root(
        &[
            "frontier",
            "scenarios/empty-world.toml",
            "--trials",
            "2",
            "--levels",
            "1e300",
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(2));
    let message = stderr(&out);
    assert!(
        message.contains("strictly between 0 and 1, got 1e300"),
        "{message}"
    );
    assert!(message.len() < 200, "{message}");
    let out = pnf_root(
        &[
            "trials",
            "scenarios/empty-world.toml",
            "--trials",
            "99999999999999999999999",
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("'99999999999999999999999'"));
}
