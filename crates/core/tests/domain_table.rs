//! Issue 13 item 5: every dimension the API accepts, or a clear error.
//!
//! `tests/data/domain_reference.csv` (made by `tests/data/domain_reference.py`,
//! mpmath, independent of this crate: the Poisson mixture at 80 digits in
//! positive terms, the n = 1 and n = 3 erfc closed forms and a radial
//! quadrature) covers large odd and even n (100 … 10000) around and far from
//! the bulk, the lower tail R < d for n = 16 … 1000, n = 1 with tiny R/s,
//! far-tail gradients with tiny s, and d/s, R/s around and beyond 10⁴.
//!
//! Every row must be within the reference tolerance `max(1e-13, 8·eps·cond)`
//! (as in `reference_table.rs`), or — only where the documented domain ends
//! (n ≥ 4 with d/s or R/s above `LARGE_ARGUMENT` inside the bulk) — be
//! refused with `ProbabilityError::OutOfDomain`.

use pnf_core::probability::{LARGE_ARGUMENT, ProbabilityError, collision_probability};

struct Row {
    line: usize,
    n: u32,
    g: f64,
    r: f64,
    s2: f64,
    f: f64,
    df_dg: f64,
    one_minus_f: f64,
    cond_f: f64,
    cond_1mf: f64,
}

fn rows(text: &str) -> Vec<Row> {
    let mut out = Vec::new();
    for (index, line) in text.lines().enumerate().skip(1) {
        let c: Vec<&str> = line.split(',').collect();
        assert_eq!(c.len(), 9, "line {}", index + 1);
        let num = |i: usize| -> f64 {
            c[i].parse()
                .unwrap_or_else(|_| panic!("line {}: {}", index + 1, c[i]))
        };
        out.push(Row {
            line: index + 1,
            n: c[0].parse().expect("dimension"),
            g: num(1),
            r: num(2),
            s2: num(3),
            f: num(4),
            df_dg: num(5),
            one_minus_f: num(6),
            cond_f: num(7),
            cond_1mf: num(8),
        });
    }
    out
}

fn tolerance(cond: f64) -> f64 {
    (8.0 * f64::EPSILON * cond).max(1e-13)
}

fn relative_error(got: f64, want: f64) -> f64 {
    if want == 0.0 {
        got.abs()
    } else {
        ((got - want) / want).abs()
    }
}

#[test]
fn every_row_of_the_domain_table_is_within_tolerance_or_refused() {
    let rows = rows(include_str!("data/domain_reference.csv"));
    assert!(rows.len() >= 400, "the table has {} rows", rows.len());
    let mut failures = Vec::new();
    let mut refused = 0;
    let mut worst = [0.0f64; 3];
    for row in &rows {
        let s = row.s2.sqrt();
        let beyond = row.g / s > LARGE_ARGUMENT || row.r / s > LARGE_ARGUMENT;
        let value = match collision_probability(row.n, row.g, row.r, row.s2) {
            Ok(value) => value,
            Err(ProbabilityError::OutOfDomain { limit, .. })
                if beyond && row.n > 3 && limit == LARGE_ARGUMENT =>
            {
                refused += 1;
                continue;
            }
            Err(e) => {
                failures.push(format!("line {}: {e}", row.line));
                continue;
            }
        };
        let checks = [
            ("F", value.probability, row.f, row.cond_f),
            ("1-F", value.complement, row.one_minus_f, row.cond_1mf),
            (
                "dF/dg",
                value.derivative,
                row.df_dg,
                row.cond_f.max(row.cond_1mf),
            ),
        ];
        for (k, (name, got, want, cond)) in checks.into_iter().enumerate() {
            if got.is_nan() {
                failures.push(format!("line {} {name}: NaN", row.line));
                continue;
            }
            if want.abs() < 1e-300 {
                if got.abs() > 1e-300 {
                    failures.push(format!(
                        "line {} {name}: got {got:e}, want {want:e}",
                        row.line
                    ));
                }
                continue;
            }
            let err = relative_error(got, want);
            let tol = tolerance(cond);
            worst[k] = worst[k].max(err / tol);
            if err > tol {
                failures.push(format!(
                    "line {} n={} g={} R={} s2={} {name}: got {got:e}, want {want:e}, rel err {err:.2e} > tol {tol:.2e}",
                    row.line, row.n, row.g, row.r, row.s2
                ));
            }
        }
    }
    eprintln!(
        "domain_reference.csv: {} rows, {refused} refused (OutOfDomain); worst error / tolerance: F {:.3}, 1-F {:.3}, dF/dg {:.3}",
        rows.len(),
        worst[0],
        worst[1],
        worst[2]
    );
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
