//! Run one scenario file and print its trajectory as CSV on stdout
//! (`step,time,true_x,true_y[,true_z],belief_x,…,speed,max_p,mode,robot_std,distances`, the true signed
//! distance to each obstacle separated by `;`) and the outcome
//! as JSON on stderr.
//!
//! `cargo run -p pnf-sim --example trace -- scenarios/paper-fig3a.toml [seed] [pnf|nf]`

use std::io::Write;

use pnf_sim::{
    ControllerKind, Observer, Outcome, Scenario, ScenarioVisitor, SimError, Simulation, Snapshot,
    TypedScenario,
};

struct Csv<W: Write>(W);

impl<const N: usize, W: Write> Observer<N> for Csv<W> {
    fn on_step(&mut self, s: &Snapshot<'_, N>) {
        let truth: Vec<String> = s
            .truth
            .robot_position
            .iter()
            .map(|x| format!("{x:.4}"))
            .collect();
        let belief: Vec<String> = s
            .belief
            .robot
            .mean
            .iter()
            .map(|x| format!("{x:.4}"))
            .collect();
        let _ = writeln!(
            self.0,
            "{},{:.3},{},{},{:.4},{:.6},{:?},{:.4},{}",
            s.step,
            s.time,
            truth.join(","),
            belief.join(","),
            s.command.velocity.norm(),
            s.field.max_collision_probability,
            s.command.mode,
            s.belief.robot.std(),
            s.distances
                .iter()
                .map(|d| format!("{d:.3}"))
                .collect::<Vec<_>>()
                .join(";")
        );
    }
}

/// Runs the trace at the scenario's dimension.
struct Trace(u64, Option<ControllerKind>);

impl ScenarioVisitor for Trace {
    type Output = Result<Outcome, SimError>;
    fn visit<const N: usize>(self, scenario: TypedScenario<'_, N>) -> Self::Output {
        let mut csv = Csv(std::io::BufWriter::new(std::io::stdout()));
        Simulation::new(&scenario, self.0, self.1)?.run(&mut csv)
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let Some(path) = args.get(1) else {
        eprintln!("usage: trace SCENARIO.toml [SEED] [pnf|nf]");
        std::process::exit(2);
    };
    let scenario = match Scenario::from_file(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let seed = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(scenario.seed());
    let kind = match args.get(3).map(String::as_str) {
        Some("nf") => Some(ControllerKind::Nf),
        Some("pnf") => Some(ControllerKind::Pnf),
        _ => None,
    };
    let outcome = scenario.visit(Trace(seed, kind));
    match outcome {
        Ok(outcome) => eprintln!(
            "{}",
            serde_json::to_string_pretty(&outcome).unwrap_or_default()
        ),
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1);
        }
    }
}
