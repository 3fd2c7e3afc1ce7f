//! The README against the binary: every flag a subcommand's `--help`
//! lists is documented in the README's command table.

use crate::harness::{ROOT, pnf, stdout};

/// The long flags (`--name`) in a `--help` text's option list.
fn help_flags(help: &str) -> Vec<String> {
    help.lines()
        .map(str::trim_start)
        .filter_map(|line| {
            let line = line.strip_prefix("-o, ").unwrap_or(line);
            let flag = line.strip_prefix("--")?;
            let name: String = flag
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '-')
                .collect();
            (name != "help" && name != "version").then(|| format!("--{name}"))
        })
        .collect()
}

// Guards the README's command table: a flag added to a subcommand without a
// word in the README fails here (regress --json, frontier --nf-inflation,
// plot --resolution/--scale were missing). The row of `pnf trials merge` is
// the `pnf trials` row.
#[test]
fn every_help_flag_is_in_the_readme_table() {
    let readme = std::fs::read_to_string(format!("{ROOT}/README.md")).expect("README.md");
    let mut missing = Vec::new();
    for command in [
        vec!["run"],
        vec!["trials"],
        vec!["trials", "merge"],
        vec!["regress"],
        vec!["layout"],
        vec!["check"],
        vec!["risk"],
        vec!["frontier"],
        vec!["plot"],
        vec!["inspect"],
        vec!["probability"],
    ] {
        let mut args = command.clone();
        args.push("--help");
        let output = pnf(&args);
        assert!(output.status.success(), "{command:?} --help");
        let key = format!("| `pnf {}", command[0]);
        let rows: Vec<&str> = readme.lines().filter(|l| l.starts_with(&key)).collect();
        assert!(!rows.is_empty(), "no README row for pnf {}", command[0]);
        for flag in help_flags(&stdout(&output)) {
            let documented = rows.iter().any(|row| {
                row.match_indices(&flag).any(|(at, _)| {
                    // A whole flag, not the prefix of a longer one.
                    !row[at + flag.len()..]
                        .starts_with(|c: char| c.is_ascii_alphanumeric() || c == '-')
                })
            });
            if !documented {
                missing.push(format!("pnf {} {flag}", command.join(" ")));
            }
        }
    }
    assert!(missing.is_empty(), "not in README's table: {missing:?}");
}
