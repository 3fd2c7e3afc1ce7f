//! `pnf probability`: a CSV filter over [`collision_probability`].
//!
//! Input: a header line `dim,distance,radius,variance`, then one row per
//! evaluation (blank lines are skipped). Output: the header
//! `dim,distance,radius,variance,p,q,dp_ddistance` and, per row, the four
//! inputs as given followed by `p = F`, `q = 1 − F` (computed directly) and
//! `∂F/∂distance`, each with 17 significant digits (round-trips an f64).
//! A malformed row stops the run with an error naming its line; rows
//! before it have already been written.
//!
//! Full covariance: the header `dim,offset,covariance,radius` (dim 2 or 3;
//! `offset` the n components of g and `covariance` the n² entries of Σ
//! row-major, each list `;`-separated, e.g. `2,5;0,4;1;1;9,3`) evaluates
//! [`collision_probability_cov2`]/[`collision_probability_cov3`] and prints
//! `dim,offset,covariance,radius,p,q,gradient` (the gradient `;`-separated,
//! 17 significant digits). Wrong counts, non-symmetric or non-PSD Σ are
//! errors naming the line.

use anyhow::{Context, Result, bail};
use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};
use pnf_core::probability::{
    collision_probability, collision_probability_cov2, collision_probability_cov3,
};
use std::io::{BufRead, Write};

const INPUT_HEADER: [&str; 4] = ["dim", "distance", "radius", "variance"];
const OUTPUT_HEADER: &str = "dim,distance,radius,variance,p,q,dp_ddistance";
const COV_INPUT_HEADER: [&str; 4] = ["dim", "offset", "covariance", "radius"];
const COV_OUTPUT_HEADER: &str = "dim,offset,covariance,radius,p,q,gradient";

/// Streams `input` to `output`; see the module documentation.
pub fn run(input: impl BufRead, mut output: impl Write) -> Result<()> {
    let mut lines = input.lines().enumerate();
    let header = loop {
        match lines.next() {
            None => bail!(
                "stdin: empty input, expected the header line `{}`",
                INPUT_HEADER.join(",")
            ),
            Some((index, line)) => {
                let line =
                    line.with_context(|| format!("stdin line {}: cannot read", index + 1))?;
                if !line.trim().is_empty() {
                    break (index + 1, line);
                }
            }
        }
    };
    // A UTF-8 byte-order mark (spreadsheet exports write one) is not part
    // of the first field's name.
    let header_text = header.1.strip_prefix('\u{feff}').unwrap_or(&header.1);
    let fields: Vec<&str> = header_text.split(',').map(str::trim).collect();
    if fields == COV_INPUT_HEADER {
        return run_covariance(lines, output);
    }
    if fields != INPUT_HEADER {
        bail!(
            "stdin line {}: expected the header `{}` (or `{}`), found `{}`",
            header.0,
            INPUT_HEADER.join(","),
            COV_INPUT_HEADER.join(","),
            header.1.trim()
        );
    }
    writeln!(output, "{OUTPUT_HEADER}").context("stdout: cannot write")?;
    for (index, line) in lines {
        let number = index + 1;
        let line = line.with_context(|| format!("stdin line {number}: cannot read"))?;
        if line.trim().is_empty() {
            continue;
        }
        let row =
            parse_row(&line).with_context(|| format!("stdin line {number}: `{}`", line.trim()))?;
        let value = collision_probability(row.dimension, row.distance, row.radius, row.variance)
            .with_context(|| format!("stdin line {number}: `{}`", line.trim()))?;
        writeln!(
            output,
            "{},{},{},{},{:.16e},{:.16e},{:.16e}",
            row.fields[0],
            row.fields[1],
            row.fields[2],
            row.fields[3],
            value.probability,
            value.complement,
            value.derivative
        )
        .context("stdout: cannot write")?;
    }
    output.flush().context("stdout: cannot write")?;
    Ok(())
}

/// The full-covariance rows after their header.
fn run_covariance(
    lines: impl Iterator<Item = (usize, std::io::Result<String>)>,
    mut output: impl Write,
) -> Result<()> {
    writeln!(output, "{COV_OUTPUT_HEADER}").context("stdout: cannot write")?;
    for (index, line) in lines {
        let number = index + 1;
        let line = line.with_context(|| format!("stdin line {number}: cannot read"))?;
        if line.trim().is_empty() {
            continue;
        }
        let (p, q, gradient) = covariance_row(&line)
            .with_context(|| format!("stdin line {number}: `{}`", line.trim()))?;
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let gradient: Vec<String> = gradient.iter().map(|x| format!("{x:.16e}")).collect();
        writeln!(
            output,
            "{},{:.16e},{:.16e},{}",
            fields.join(","),
            p,
            q,
            gradient.join(";")
        )
        .context("stdout: cannot write")?;
    }
    output.flush().context("stdout: cannot write")?;
    Ok(())
}

/// Parses and evaluates one `dim,offset,covariance,radius` row.
fn covariance_row(line: &str) -> Result<(f64, f64, Vec<f64>)> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    let [dim, offset, covariance, radius] = fields[..] else {
        bail!(
            "expected 4 comma-separated fields (dim,offset,covariance,radius), found {}",
            fields.len()
        );
    };
    let n: usize = match dim {
        "2" => 2,
        "3" => 3,
        _ => bail!("dim: expected 2 or 3 with a covariance, got `{dim}`"),
    };
    let list = |name: &str, text: &str, count: usize| -> Result<Vec<f64>> {
        let parts: Vec<&str> = text.split(';').map(str::trim).collect();
        if parts.len() != count {
            bail!(
                "{name}: expected {count} `;`-separated numbers for dim {n}, found {}",
                parts.len()
            );
        }
        parts
            .iter()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| anyhow::anyhow!("{name}: expected a number, got `{t}`"))
            })
            .collect()
    };
    let g = list("offset", offset, n)?;
    let sigma = list("covariance", covariance, n * n)?;
    let radius: f64 = radius
        .parse()
        .map_err(|_| anyhow::anyhow!("radius: expected a number, got `{radius}`"))?;
    Ok(if n == 2 {
        let v = collision_probability_cov2(
            &Vector2::from_column_slice(&g),
            &Matrix2::from_row_slice(&sigma),
            radius,
        )?;
        (v.probability, v.complement, v.gradient.as_slice().to_vec())
    } else {
        let v = collision_probability_cov3(
            &Vector3::from_column_slice(&g),
            &Matrix3::from_row_slice(&sigma),
            radius,
        )?;
        (v.probability, v.complement, v.gradient.as_slice().to_vec())
    })
}

/// One parsed input row, with its fields as written.
struct Row<'a> {
    fields: [&'a str; 4],
    dimension: u32,
    distance: f64,
    radius: f64,
    variance: f64,
}

fn parse_row(line: &str) -> Result<Row<'_>> {
    let fields: Vec<&str> = line.split(',').map(str::trim).collect();
    let [dim, distance, radius, variance] = fields[..] else {
        bail!(
            "expected 4 comma-separated fields (dim,distance,radius,variance), found {}",
            fields.len()
        );
    };
    let dimension: u32 = dim
        .parse()
        .ok()
        .filter(|&d| d >= 1)
        .with_context(|| format!("dim: expected a whole number >= 1, got `{dim}`"))?;
    let number = |name: &str, text: &str| -> Result<f64> {
        text.parse::<f64>()
            .map_err(|_| anyhow::anyhow!("{name}: expected a number, got `{text}`"))
    };
    Ok(Row {
        fields: [dim, distance, radius, variance],
        dimension,
        distance: number("distance", distance)?,
        radius: number("radius", radius)?,
        variance: number("variance", variance)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Guards the output format: header, inputs echoed, 17 significant
    /// digits. p for n = 1, d = 0, R = 1, s² = 1 is erf(1/√2) =
    /// 0.682689492137085897… (mpmath): the printed value must parse back to
    /// within one ulp (1.2e-16) of it, and q = 0.317310507862914103….
    #[test]
    fn writes_seventeen_significant_digits() {
        let input = "dim,distance,radius,variance\n1,0,1,1\n";
        let mut out = Vec::new();
        run(input.as_bytes(), &mut out).expect("valid input");
        let text = String::from_utf8(out).expect("utf-8");
        let mut lines = text.lines();
        assert_eq!(lines.next(), Some(OUTPUT_HEADER));
        let row: Vec<&str> = lines.next().expect("one row").split(',').collect();
        assert_eq!(&row[..4], &["1", "0", "1", "1"]);
        let mantissa = row[4].split('e').next().expect("mantissa");
        assert_eq!(mantissa.len(), 18, "17 digits and a point: {}", row[4]);
        let p: f64 = row[4].parse().expect("p");
        assert!((p - 0.682_689_492_137_085_9).abs() <= 1.2e-16, "{p}");
        let q: f64 = row[5].parse().expect("q");
        assert!((q - 0.317_310_507_862_914_1).abs() <= 6e-17, "{q}");
        assert_eq!(row[6], "0.0000000000000000e0");
    }
}
