//! Fuzz target: scenario parsing, validation and the first simulation steps.
//!
//! Any text must either be rejected with a `ScenarioError` (whose message
//! names the file) or give a scenario that a `Simulation` can be built for
//! and stepped up to 20 times without panicking; set-up and step errors are
//! allowed (they are reported to the user), panics are not. `k = "auto"`
//! is replaced by k = 4 so that one input does not run the convergence
//! search (that is tested separately).

#![no_main]

use libfuzzer_sys::fuzz_target;
use pnf_sim::scenario::KChoice;
use pnf_sim::{PlanarSimulation, Scenario, SpatialSimulation};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let scenario = match Scenario::from_toml_str(text, "fuzz.toml") {
        Ok(scenario) => scenario,
        Err(error) => {
            assert!(error.to_string().starts_with("fuzz.toml"), "{error}");
            return;
        }
    };
    let k = match scenario.controller.k {
        KChoice::Value(k) => k,
        KChoice::Auto => 4.0,
    };
    match scenario.dimension {
        2 => {
            if let Ok(mut simulation) = PlanarSimulation::with_k(&scenario, scenario.seed, None, k)
            {
                for _ in 0..20 {
                    match simulation.step() {
                        Ok(None) => {}
                        Ok(Some(_)) | Err(_) => break,
                    }
                }
                let _ = simulation.outcome();
            }
        }
        3 => {
            if let Ok(mut simulation) = SpatialSimulation::with_k(&scenario, scenario.seed, None, k)
            {
                for _ in 0..20 {
                    match simulation.step() {
                        Ok(None) => {}
                        Ok(Some(_)) | Err(_) => break,
                    }
                }
                let _ = simulation.outcome();
            }
        }
        other => panic!("validated scenario with dimension {other}"),
    }
});
