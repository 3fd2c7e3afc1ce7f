//! `pnf regress [PATHS…] [--junit FILE] [--json] [--update-golden]`: the
//! regression suite. Every scenario file (`*.toml`) under the given files or
//! folders (default `scenarios/`, folders searched recursively, files in
//! sorted order so the output is deterministic) is run once with its own
//! seed and compared with its `[expect]` table (and its `[expect.trials]`
//! study, if any) by `pnf_sim::check_expectations`, one row per check
//! (`expect.max_contacts`, `expect.trials.failure_rate_max[pnf]`, …).
//!
//! Exit codes (see `src/main.rs`): 0 when every check passes, 1 when a check
//! fails, 2 on bad input. Bad input is a path that does not exist or holds no
//! scenario (reported as an error, nothing runs), or a scenario file that
//! does not parse or validate, or whose run cannot be set up: that file gets
//! one failing row named `parse` (or `run`) with the error message as the
//! measured value, the other files still run, and the exit code is 2 (bad
//! input outranks a failed expectation).
//!
//! `--junit FILE` writes JUnit XML: one `<testsuite>`, one `<testcase>` per
//! scenario × check (classname = scenario file, name = check), with a
//! `<failure message="expected …, measured …">` on failing rows.
//!
//! `--update-golden` rewrites the `digest = "0x…"` line of each runnable
//! scenario's `[expect]` table with the measured trajectory digest (adding
//! the line, or the table, when absent); the rows then report the digest
//! as passing. The file is edited as a TOML document (`toml_edit`): only
//! the `digest` value changes, comments and layout survive, and any
//! spelling of the header (`[ expect ]`, `expect.digest` dotted keys) is
//! the same table.

use super::Status;
use anyhow::{Context, Result, bail};
use pnf_sim::Scenario;
use pnf_sim::TrajectoryDigest;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Validated arguments of `pnf regress`.
#[derive(Debug, Clone)]
pub struct RegressArgs {
    /// Files or folders (default `scenarios/`).
    pub paths: Vec<PathBuf>,
    /// `--junit FILE`.
    pub junit: Option<PathBuf>,
    /// `--json`: print the rows as JSON instead of the table.
    pub json: bool,
    /// `--update-golden`: rewrite each scenario's `[expect] digest`.
    pub update_golden: bool,
}

/// One scenario × check.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// The scenario file as found.
    pub scenario: String,
    /// The check: `expect.<key>` (or `expect.trials.<key>[<controller>]`),
    /// or `parse` / `run` for bad input.
    pub check: String,
    /// The expectation as written.
    pub expected: String,
    /// What the run produced (the error message for bad input).
    pub measured: String,
    /// Whether the check holds.
    pub passed: bool,
    /// True for `parse` / `run` rows: the file is bad input.
    pub error: bool,
}

/// Every `*.toml` under `paths`, sorted within each argument, duplicates
/// removed. A path that does not exist, or a folder without scenarios, is
/// an error.
pub fn collect_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        let metadata = std::fs::metadata(path)
            .with_context(|| format!("{}: no such scenario file or folder", path.display()))?;
        if metadata.is_dir() {
            let mut found = Vec::new();
            walk(path, &mut found)?;
            found.sort();
            if found.is_empty() {
                bail!(
                    "{}: folder holds no scenario files (*.toml)",
                    path.display()
                );
            }
            files.extend(found);
        } else {
            files.push(path.clone());
        }
    }
    let mut seen = std::collections::HashSet::new();
    files.retain(|file| seen.insert(file.clone()));
    Ok(files)
}

fn walk(folder: &Path, found: &mut Vec<PathBuf>) -> Result<()> {
    let entries =
        std::fs::read_dir(folder).with_context(|| format!("{}: cannot list", folder.display()))?;
    for entry in entries {
        let path = entry
            .with_context(|| format!("{}: cannot list", folder.display()))?
            .path();
        if path.is_dir() {
            walk(&path, found)?;
        } else if path.extension().is_some_and(|ext| ext == "toml") {
            found.push(path);
        }
    }
    Ok(())
}

impl Row {
    fn to_json(&self) -> serde_json::Value {
        serde_json::json!({
            "scenario": self.scenario,
            "check": self.check,
            "expected": self.expected,
            "measured": self.measured,
            "passed": self.passed,
            "error": self.error,
        })
    }
}

/// The rows of one scenario file: [`pnf_sim::check_expectations`] (the
/// single-run `[expect]` entries on a run with the scenario's seed, and
/// `[expect.trials]` on a study), and, for `--update-golden`, the measured
/// trajectory digest. A scenario without expectations is still run once
/// (one passing `run` row), so that a run error shows up.
pub fn check_file(file: &Path, want_digest: bool) -> (Vec<Row>, Option<TrajectoryDigest>) {
    let name = file.display().to_string();
    let row = |check: &str, expected: &str, measured: String, passed: bool, error: bool| Row {
        scenario: name.clone(),
        check: check.to_string(),
        expected: expected.to_string(),
        measured,
        passed,
        error,
    };
    let scenario = match Scenario::from_file(file) {
        Ok(scenario) => scenario,
        Err(error) => {
            let parse = row("parse", "a valid scenario", error.to_string(), false, true);
            return (vec![parse], None);
        }
    };
    let run_error = |error: pnf_sim::SimError| {
        let run = row("run", "a run to completion", error.to_string(), false, true);
        (vec![run], None)
    };
    let checks = match pnf_sim::check_expectations(&scenario) {
        Ok(checks) => checks,
        Err(error) => return run_error(error),
    };
    let mut rows: Vec<Row> = checks
        .into_iter()
        .map(|check| Row {
            scenario: name.clone(),
            check: check.check,
            expected: check.expected,
            measured: check.measured,
            passed: check.passed,
            error: false,
        })
        .collect();
    let measured_digest = rows
        .iter()
        .find(|row| row.check == "expect.digest")
        .and_then(|row| TrajectoryDigest::parse(&row.measured));
    let mut digest = measured_digest;
    if rows.is_empty() || (want_digest && digest.is_none()) {
        match pnf_sim::run_scenario(&scenario, scenario.seed(), None) {
            Ok(outcome) => {
                digest = Some(outcome.digest);
                if rows.is_empty() {
                    let run = row(
                        "run",
                        "no [expect] entries",
                        outcome.termination.to_string(),
                        true,
                        false,
                    );
                    rows.push(run);
                }
            }
            Err(error) => return run_error(error),
        }
    }
    (rows, digest)
}

/// Runs the command; see the module documentation.
pub fn run(args: &RegressArgs, mut output: impl Write) -> Result<Status> {
    if let Some(path) = &args.junit {
        super::plot::check_output_path(path)?;
    }
    let files = collect_files(&args.paths)?;
    let mut rows = Vec::new();
    for file in &files {
        let (mut file_rows, digest) = check_file(file, args.update_golden);
        if let (true, Some(digest)) = (args.update_golden, digest) {
            update_golden(file, digest)?;
            file_rows.retain(|row| row.check != "expect.digest");
            file_rows.push(Row {
                scenario: file.display().to_string(),
                check: "expect.digest".to_string(),
                expected: digest.to_string(),
                measured: digest.to_string(),
                passed: true,
                error: false,
            });
        }
        rows.extend(file_rows);
    }
    if let Some(path) = &args.junit {
        std::fs::write(path, junit_xml(&rows))
            .with_context(|| format!("{}: cannot write the JUnit report", path.display()))?;
    }
    let failed = rows.iter().filter(|row| !row.passed).count();
    let errors = rows.iter().filter(|row| row.error).count();
    if args.json {
        let value = serde_json::json!({
            "scenarios": files.len(),
            "checks": rows.len(),
            "passed": rows.len() - failed,
            "failed": failed,
            "errors": errors,
            "rows": rows.iter().map(Row::to_json).collect::<Vec<_>>(),
        });
        serde_json::to_writer_pretty(&mut output, &value)?;
        writeln!(output)?;
    } else {
        write_table(&rows, &mut output)?;
        writeln!(
            output,
            "{} scenarios, {} checks: {} passed, {} failed ({} bad input)",
            files.len(),
            rows.len(),
            rows.len() - failed,
            failed,
            errors
        )?;
    }
    output.flush()?;
    if errors > 0 {
        // Exit code 2 through `main`, after the table and the report.
        bail!(
            "{errors} of {} scenario files are bad input (see the `parse` / `run` rows)",
            files.len()
        );
    }
    Ok(if failed > 0 {
        Status::ExpectationFailed
    } else {
        Status::Success
    })
}

fn write_table(rows: &[Row], output: &mut impl Write) -> Result<()> {
    let header = ["scenario", "check", "expected", "measured", "result"];
    let cells: Vec<[String; 5]> = rows
        .iter()
        .map(|row| {
            [
                row.scenario.clone(),
                row.check.clone(),
                row.expected.clone(),
                row.measured.clone(),
                if row.passed { "pass" } else { "FAIL" }.to_string(),
            ]
        })
        .collect();
    let mut widths = header.map(str::len);
    for row in &cells {
        // The last column is short; long error messages in `measured` are
        // not padded (they would widen every row).
        for (width, cell) in widths.iter_mut().zip(row).take(3) {
            *width = (*width).max(cell.chars().count());
        }
    }
    widths[3] = widths[3].max(
        cells
            .iter()
            .filter(|row| row[3].chars().count() <= 40)
            .map(|row| row[3].chars().count())
            .max()
            .unwrap_or(0),
    );
    let line = |cells: [&str; 5], output: &mut dyn Write| -> std::io::Result<()> {
        writeln!(
            output,
            "{:<w0$}  {:<w1$}  {:<w2$}  {:<w3$}  {}",
            cells[0],
            cells[1],
            cells[2],
            cells[3],
            cells[4],
            w0 = widths[0],
            w1 = widths[1],
            w2 = widths[2],
            w3 = widths[3],
        )
    };
    line(header, output)?;
    for row in &cells {
        line(
            [&row[0], &row[1], &row[2], &row[3], &row[4]].map(String::as_str),
            output,
        )?;
    }
    Ok(())
}

/// Escapes the five XML special characters (and drops control characters
/// that XML 1.0 forbids).
pub fn xml_escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for character in text.chars() {
        match character {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            '\n' => escaped.push_str("&#10;"),
            '\t' | '\r' => escaped.push(' '),
            c if (c as u32) < 0x20 => {}
            c => escaped.push(c),
        }
    }
    escaped
}

/// The JUnit XML report of `rows`.
pub fn junit_xml(rows: &[Row]) -> String {
    let failures = rows.iter().filter(|row| !row.passed && !row.error).count();
    let errors = rows.iter().filter(|row| row.error).count();
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    xml.push_str(&format!(
        "<testsuite name=\"pnf regress\" tests=\"{}\" failures=\"{failures}\" errors=\"{errors}\">\n",
        rows.len()
    ));
    for row in rows {
        let open = format!(
            "  <testcase classname=\"{}\" name=\"{}\"",
            xml_escape(&row.scenario),
            xml_escape(&row.check)
        );
        if row.passed {
            xml.push_str(&open);
            xml.push_str("/>\n");
        } else {
            let message = format!("expected {}, measured {}", row.expected, row.measured);
            let kind = if row.error { "error" } else { "failure" };
            xml.push_str(&format!(
                "{open}>\n    <{kind} message=\"{}\">{}</{kind}>\n  </testcase>\n",
                xml_escape(&message),
                xml_escape(&format!(
                    "{}: {}\n  expected: {}\n  measured: {}",
                    row.scenario, row.check, row.expected, row.measured
                )),
            ));
        }
    }
    xml.push_str("</testsuite>\n");
    xml
}

/// Sets the `digest` of `file`'s `[expect]` table to `digest`.
pub fn update_golden(file: &Path, digest: TrajectoryDigest) -> Result<()> {
    let text = pnf_sim::scenario::read_scenario_text(file)?;
    let updated = set_digest(&text, digest)
        .with_context(|| format!("{}: cannot update [expect] digest", file.display()))?;
    if updated != text {
        std::fs::write(file, updated)
            .with_context(|| format!("{}: cannot write", file.display()))?;
    }
    Ok(())
}

/// The document edit behind [`update_golden`]: sets `expect.digest` (in
/// place, keeping its comments), adding the key or the `[expect]` table
/// when absent. Fails if the text is not TOML or `expect` is not a table.
pub fn set_digest(text: &str, digest: TrajectoryDigest) -> Result<String> {
    let mut document: toml_edit::DocumentMut = text.parse().context("not a TOML document")?;
    let expect = document
        .entry("expect")
        .or_insert_with(|| toml_edit::Item::Table(toml_edit::Table::new()));
    let Some(table) = expect.as_table_like_mut() else {
        bail!("`expect` is not a table");
    };
    let value = digest.to_string();
    match table.get_mut("digest").and_then(|item| item.as_value_mut()) {
        Some(existing) => {
            let decor = existing.decor().clone();
            *existing = toml_edit::Value::from(value);
            *existing.decor_mut() = decor;
        }
        None => {
            table.insert("digest", toml_edit::value(value));
        }
    }
    Ok(document.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards the JUnit escaping: quotes, ampersands and angle brackets in a
    // message must not break the XML attribute or element.
    #[test]
    fn junit_escapes_messages() {
        let rows = vec![Row {
            scenario: "a&b.toml".into(),
            check: "parse".into(),
            expected: "a valid scenario".into(),
            measured: "x: \"<bad>\" & 'worse'".into(),
            passed: false,
            error: true,
        }];
        let xml = junit_xml(&rows);
        assert!(xml.contains("classname=\"a&amp;b.toml\""), "{xml}");
        assert!(
            xml.contains(
                "message=\"expected a valid scenario, measured x: &quot;&lt;bad&gt;&quot; &amp; &apos;worse&apos;\""
            ),
            "{xml}"
        );
        assert!(
            xml.contains("tests=\"1\" failures=\"0\" errors=\"1\""),
            "{xml}"
        );
    }

    // Guards `--update-golden`'s document edit: replace in place (keeping
    // a comment), add the key to an existing table however its header is
    // spelt (`[ expect ]` was once not recognised and a second `[expect]`
    // appended, which is invalid TOML), or append a table; other tables'
    // `digest` keys are left alone. Every result must parse as TOML.
    #[test]
    fn digest_is_replaced_inserted_or_appended() {
        let digest = TrajectoryDigest::from_value(0xab);
        let text = "[other]\ndigest = 1\n[expect]\nreached = true\ndigest = \"0x1\" # golden\n";
        assert_eq!(
            set_digest(text, digest).expect("valid TOML"),
            "[other]\ndigest = 1\n[expect]\nreached = true\ndigest = \"0x00000000000000ab\" # golden\n"
        );
        let spaced = set_digest("a = 1\n[ expect ]\nreached = true\n", digest).expect("valid TOML");
        assert_eq!(spaced.matches("expect").count(), 1, "{spaced}");
        assert!(
            spaced.contains("digest = \"0x00000000000000ab\""),
            "{spaced}"
        );
        let appended = set_digest("a = 1\n", digest).expect("valid TOML");
        assert!(
            appended.contains("[expect]\ndigest = \"0x00000000000000ab\""),
            "{appended}"
        );
        for out in [spaced, appended] {
            let parsed: toml_edit::DocumentMut = out.parse().expect("result parses");
            assert_eq!(
                parsed["expect"]["digest"].as_str(),
                Some("0x00000000000000ab")
            );
        }
        assert!(set_digest("expect = 3\n", digest).is_err());
    }
}
