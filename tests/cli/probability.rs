//! `pnf probability` end to end: the real binary, stdin → stdout, checked
//! against the 50-digit reference table, and its error paths (exit code 2,
//! message naming the line).

use crate::harness::{ROOT, pnf_with_stdin, stderr, stdout};
use std::process::Output;

fn run_probability(input: &str) -> Output {
    pnf_with_stdin(&["probability"], input)
}

// Guards the whole pipeline (parsing, evaluation, 17-digit printing) on
// every 7th row of the 50-digit reference table (crates/core/tests/data/):
// p, q and dp/dd must be within the table's tolerance max(1e-13, 8·eps·cond)
// after the round trip through text.
#[test]
fn matches_the_reference_table_through_text() {
    let table = std::fs::read_to_string(
        std::path::Path::new(ROOT)
            .join("crates/core/tests/data/collision_probability_reference.csv"),
    )
    .expect("reference table");
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .step_by(7)
        .map(|l| l.split(',').collect())
        .collect();
    let mut input = String::from("dim,distance,radius,variance\n");
    for r in &rows {
        input.push_str(&format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]));
    }
    let output = run_probability(&input);
    assert!(output.status.success(), "stderr: {}", stderr(&output));
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("dim,distance,radius,variance,p,q,dp_ddistance")
    );
    let mut checked = 0;
    for (r, line) in rows.iter().zip(lines) {
        let out: Vec<&str> = line.split(',').collect();
        assert_eq!(&out[..4], &r[..4], "inputs echoed");
        let parse = |s: &str| -> f64 { s.parse().expect("number") };
        let cond_f = parse(r[7]);
        let cond_q = parse(r[8]);
        for (got, want, cond) in [
            (parse(out[4]), parse(r[4]), cond_f),
            (parse(out[5]), parse(r[6]), cond_q),
            (parse(out[6]), parse(r[5]), cond_f.max(cond_q)),
        ] {
            let tol = (8.0 * f64::EPSILON * cond).max(1e-13);
            if want.abs() < 1e-300 {
                assert!(got.abs() <= 1e-300, "{line}");
            } else {
                assert!(
                    ((got - want) / want).abs() <= tol,
                    "{line}: {got} vs {want}"
                );
            }
        }
        checked += 1;
    }
    assert_eq!(checked, rows.len(), "one output row per input row");
}

// Guards the error path: a malformed row stops the run with exit code 2
// and a message naming the line and the bad field; earlier rows are kept.
#[test]
fn bad_row_names_its_line_and_exits_2() {
    let output = run_probability("dim,distance,radius,variance\n2,1,1,1\n2,1,oops,1\n");
    assert_eq!(output.status.code(), Some(2));
    let stderr = stderr(&output);
    assert!(stderr.contains("stdin line 3"), "{stderr}");
    assert!(
        stderr.contains("radius: expected a number, got `oops`"),
        "{stderr}"
    );
    let stdout = stdout(&output);
    assert_eq!(
        stdout.lines().count(),
        2,
        "header and the good row: {stdout}"
    );
}

// Guards validation of values: a negative radius is rejected (not NaN).
#[test]
fn negative_radius_is_an_error() {
    let output = run_probability("dim,distance,radius,variance\n3,1,-2,1\n");
    assert_eq!(output.status.code(), Some(2));
    let stderr = stderr(&output);
    assert!(stderr.contains("stdin line 2"), "{stderr}");
    assert!(
        stderr.contains("radius must be finite and >= 0, got -2"),
        "{stderr}"
    );
}

// Guards the header check and the dimension check.
#[test]
fn wrong_header_and_zero_dimension_are_errors() {
    let output = run_probability("d,distance,radius,variance\n2,1,1,1\n");
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("stdin line 1: expected the header"));
    let output = run_probability("dim,distance,radius,variance\n0,1,1,1\n");
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("dim: expected a whole number >= 1, got `0`"));
}

// Guards `pnf probability | head -1`: a reader that closes the pipe early
// ends the command quietly with exit 0 and nothing on stderr (it printed
// an error and exited 2). 200 000 rows make sure the write happens after
// the close.
#[test]
fn closed_stdout_ends_quietly() {
    use std::io::{BufRead, BufReader, Write};
    use std::process::Stdio;
    let mut child = crate::harness::pnf_command()
        .arg("probability")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the pnf binary starts");
    let mut stdin = child.stdin.take().expect("piped stdin");
    let writer = std::thread::spawn(move || {
        let mut rows = String::from("dim,distance,radius,variance\n");
        for i in 0..200_000 {
            rows.push_str(&format!("2,{},3,4\n", 1 + i % 7));
        }
        // The process may stop reading once its stdout is closed.
        let _ = stdin.write_all(rows.as_bytes());
    });
    let mut first = String::new();
    BufReader::new(child.stdout.take().expect("piped stdout"))
        .read_line(&mut first)
        .expect("one line");
    assert!(
        first.starts_with("dim,distance,radius,variance,p,q"),
        "{first}"
    );
    // The reader is dropped here: the pipe is closed after one line.
    let output = child.wait_with_output().expect("pnf finishes");
    let _ = writer.join();
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    assert_eq!(stderr(&output), "");
}

// Guards the header of spreadsheet exports: a UTF-8 byte-order mark before
// `dim` is accepted (it was "expected the header … found `\u{feff}dim…`"),
// and the output is the same as without it.
#[test]
fn byte_order_mark_before_the_header_is_accepted() {
    let plain = run_probability("dim,distance,radius,variance\n2,5,3,4\n");
    let marked = run_probability("\u{feff}dim,distance,radius,variance\n2,5,3,4\n");
    assert_eq!(marked.status.code(), Some(0), "{}", stderr(&marked));
    assert_eq!(marked.stdout, plain.stdout);
}

// Guards the README's `pnf probability` example: the output it shows is the
// tool's output, digit for digit (it had drifted in the last digits).
#[test]
fn readme_example_is_what_the_tool_prints() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).expect("README.md");
    let start = readme
        .find("$ printf 'dim,distance,radius,variance\\n2,5,3,4\\n'")
        .expect("the example in README.md");
    let shown: Vec<&str> = readme[start..].lines().skip(1).take(2).collect();
    let output = run_probability("dim,distance,radius,variance\n2,5,3,4\n");
    let printed = String::from_utf8(output.stdout).expect("utf-8");
    assert_eq!(printed.lines().collect::<Vec<_>>(), shown);
}

// Guards the full-covariance form end to end: every row of the
// mpmath covariance table (crates/core/tests/data/covariance_reference.csv)
// through text, p, q and the gradient within max(1e-12, 16·eps·cond), plus
// a 3-D row with isotropic Σ equal to the isotropic form's output.
#[test]
fn covariance_rows_match_the_reference_table_through_text() {
    let table = std::fs::read_to_string(
        std::path::Path::new(ROOT).join("crates/core/tests/data/covariance_reference.csv"),
    )
    .expect("covariance table");
    let rows: Vec<Vec<&str>> = table
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    let mut input = String::from("dim,offset,covariance,radius\n");
    for r in &rows {
        input.push_str(&format!("{},{},{},{}\n", r[0], r[1], r[2], r[3]));
    }
    let output = run_probability(&input);
    assert!(output.status.success(), "stderr: {}", stderr(&output));
    let text = String::from_utf8(output.stdout).expect("utf-8");
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("dim,offset,covariance,radius,p,q,gradient")
    );
    let parse = |s: &str| -> f64 { s.parse().expect("number") };
    let mut checked = 0;
    for (r, line) in rows.iter().zip(lines) {
        let out: Vec<&str> = line.split(',').collect();
        assert_eq!(&out[..4], &r[..4], "inputs echoed");
        let tol = |cond: f64| (16.0 * f64::EPSILON * cond).max(1e-12);
        // relative error; a truth below the double range (tails to 1e-28437
        // in the table) parses as 0 and then the output must be 0 too
        let relative = |got: f64, want: f64| {
            if want == 0.0 {
                got.abs()
            } else {
                ((got - want) / want).abs()
            }
        };
        let (cond_p, cond_q) = (parse(r[7]), parse(r[8]));
        assert!(
            relative(parse(out[4]), parse(r[4])) <= tol(cond_p),
            "{line}"
        );
        assert!(
            relative(parse(out[5]), parse(r[5])) <= tol(cond_q),
            "{line}"
        );
        let got: Vec<f64> = out[6].split(';').map(parse).collect();
        let want: Vec<f64> = r[6].split(';').map(parse).collect();
        assert_eq!(got.len(), want.len());
        // Norms by `hypot`: tail rows have gradients down to 1e-300, whose
        // squares would underflow to 0 (and make this check vacuous there).
        let norm = |v: &[f64]| v.iter().fold(0.0, |n: f64, x| n.hypot(*x));
        let diff: Vec<f64> = got.iter().zip(&want).map(|(a, b)| a - b).collect();
        assert!(
            norm(&diff) <= tol(cond_p.max(cond_q)) * norm(&want),
            "{line}"
        );
        let mantissa = out[4].split('e').next().expect("mantissa");
        assert_eq!(
            mantissa.trim_start_matches('-').len(),
            18,
            "17 digits: {}",
            out[4]
        );
        checked += 1;
    }
    assert_eq!(checked, rows.len());
    let iso = run_probability("dim,distance,radius,variance\n3,2,1.5,0.5\n");
    let cov =
        run_probability("dim,offset,covariance,radius\n3,2;0;0,0.5;0;0;0;0.5;0;0;0;0.5,1.5\n");
    let iso = stdout(&iso);
    let cov = stdout(&cov);
    let iso: Vec<&str> = iso.lines().nth(1).expect("row").split(',').collect();
    let cov: Vec<&str> = cov.lines().nth(1).expect("row").split(',').collect();
    assert_eq!(iso[4..6], cov[4..6], "p and q");
    assert_eq!(cov[6].split(';').next(), Some(iso[6]), "gradient along g");
}

// Guards the full-covariance error paths: wrong counts, non-symmetric and
// non-PSD Σ, and dimension 1 are errors naming the line (exit 2), after the
// good rows before them.
#[test]
fn bad_covariance_rows_name_their_line_and_exit_2() {
    for (row, message) in [
        (
            "2,1;0;0,1;0;0;1,1",
            "offset: expected 2 `;`-separated numbers for dim 2, found 3",
        ),
        (
            "2,1;0,1;0;0,1",
            "covariance: expected 4 `;`-separated numbers for dim 2, found 3",
        ),
        (
            "2,1;0,1;0.5;0.4;1,1",
            "covariance is not symmetric: entry (0, 1) = 0.5 but (1, 0) = 0.4",
        ),
        (
            "2,1;0,1;2;2;1,1",
            "covariance is not positive semi-definite",
        ),
        ("1,1,1,1", "dim: expected 2 or 3 with a covariance, got `1`"),
        (
            "2,1;0,1;0;0;1",
            "expected 4 comma-separated fields (dim,offset,covariance,radius), found 3",
        ),
        (
            "3,1;0;0,1;0;0;0;1;0;0;0;1,0",
            "radius must be finite and > 0, got 0",
        ),
    ] {
        let output = run_probability(&format!(
            "dim,offset,covariance,radius\n2,5;0,4;1;1;9,3\n{row}\n"
        ));
        assert_eq!(output.status.code(), Some(2), "{row}");
        let err = stderr(&output);
        assert!(err.contains("stdin line 3"), "{row}: {err}");
        assert!(err.contains(message), "{row}: {err}");
        assert_eq!(
            stdout(&output).lines().count(),
            2,
            "{row}: header and the good row"
        );
    }
}
