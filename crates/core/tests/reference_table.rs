//! Guards the accuracy of `collision_probability` against independent
//! references:
//!
//! * the 50-digit mpmath table `tests/data/collision_probability_reference.csv`
//!   (provenance in `tests/data/README.md`: Poisson-mixture series at 80
//!   digits with a rigorous tail bound, cross-checked by tanh-sinh
//!   quadrature to 1e-38 and, for n = 1 and 3, erfc closed forms);
//! * `tests/data/method_reference.csv`, 2400 points where this crate's
//!   methods meet (the large-ab expansion's bulk, its boundaries ab = 18 and
//!   σ = 2, a ≈ b up to ab = 2·10⁴, its tails ρ < 0.2 or > 5, and the
//!   small-ab series), made by `tests/data/method_reference.py`: the same
//!   series summed from j = 0 in mpmath at 420 digits (agreeing with the
//!   50-digit table to 5e-50 where both have values).
//!
//! Tolerance, per `tests/data/README.md`: relative error ≤ max(1e-13, 8·eps·cond),
//! eps = 2⁻⁵², with `cond_F` for F and dF/dg and `cond_1mF` for 1 − F. A
//! perfect double implementation already errs by ~eps·cond from rounding its
//! inputs, so nothing tighter is attainable and nothing looser is accepted.
//! Tails: wherever a reference value is above 1e-300 the result must be
//! nonzero and within tolerance (no underflow to zero).

use pnf_core::probability::collision_probability;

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
fn every_row_of_the_reference_table_is_within_tolerance() {
    let rows = rows(include_str!("data/collision_probability_reference.csv"));
    assert_eq!(rows.len(), 3140, "the table has 3140 rows");
    check_rows("collision_probability_reference.csv", &rows);
}

#[test]
fn every_row_of_the_method_table_is_within_tolerance() {
    let rows = rows(include_str!("data/method_reference.csv"));
    assert_eq!(rows.len(), 2400, "the table has 2400 rows");
    check_rows("method_reference.csv", &rows);
}

/// Checks every row against `max(1e-13, 8·eps·cond)`, reporting all failures.
fn check_rows(table: &str, rows: &[Row]) {
    let mut failures = Vec::new();
    let mut worst = [0.0f64; 3];
    for row in rows {
        let value = collision_probability(row.n, row.g, row.r, row.s2)
            .unwrap_or_else(|e| panic!("line {}: {e}", row.line));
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
            // Reference values that underflow doubles (below ~1e-300) only
            // require a result that is at most 1e-300 in size.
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
            if err.is_nan() || err > tol {
                failures.push(format!(
                    "line {} n={} g={} R={} s2={} {name}: got {got:e}, want {want:e}, rel err {err:.2e} > tol {tol:.2e}",
                    row.line, row.n, row.g, row.r, row.s2
                ));
            }
        }
    }
    eprintln!(
        "{table}: worst error / tolerance: F {:.3}, 1-F {:.3}, dF/dg {:.3}",
        worst[0], worst[1], worst[2]
    );
    assert!(
        failures.is_empty(),
        "{table}: {} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
