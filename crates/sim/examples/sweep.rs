//! Run one scenario file for seeds `0..count` with both controllers and
//! print one line per run plus a summary (success rate, contact rate, mean
//! path length).
//!
//! `cargo run --release -p pnf-sim --example sweep -- scenarios/paper-table1.toml 50`

use pnf_sim::{ControllerKind, Scenario, resolve_k, run_scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: sweep SCENARIO.toml [COUNT]");
        std::process::exit(2);
    };
    let count: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let mut scenario = match Scenario::from_file(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    // Resolve `k = "auto"` once for all seeds.
    match resolve_k(&scenario).and_then(|k| {
        Ok(scenario
            .clone()
            .with_k(pnf_sim::scenario::KChoice::Value(k))?)
    }) {
        Ok(resolved) => scenario = resolved,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
    for kind in [ControllerKind::Pnf, ControllerKind::Nf] {
        let (mut reached, mut touched, mut length) = (0, 0, 0.0);
        for seed in 0..count {
            match run_scenario(&scenario, seed, Some(kind)) {
                Ok(o) => {
                    println!(
                        "{} seed {seed}: {} t={:.2} length={:.2} contacts={} min_clearance={:?} max_p={:.4} digest={}",
                        kind.as_str(),
                        o.termination,
                        o.time,
                        o.path_length,
                        o.contacts,
                        o.min_clearance.map(|c| (c * 1000.0).round() / 1000.0),
                        o.max_collision_probability,
                        o.digest
                    );
                    reached += u32::from(o.reached);
                    touched += u32::from(o.contacts > 0);
                    length += o.path_length;
                }
                Err(e) => println!("{} seed {seed}: error: {e}", kind.as_str()),
            }
        }
        println!(
            "{}: reached {reached}/{count}, runs with contact {touched}/{count}, mean path length {:.2}",
            kind.as_str(),
            length / count as f64
        );
    }
}
