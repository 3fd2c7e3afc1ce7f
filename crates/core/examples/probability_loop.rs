//! Evaluates the collision probability over the benchmark range in a loop,
//! for profilers and instruction counts (`valgrind --tool=callgrind
//! target/release/examples/probability_loop 100000 2`).
//!
//! Usage: `probability_loop [count] [dimension] [region]`, defaults
//! `2000000 2 all`. Inputs are the criterion benchmark's (d/s uniform in
//! [0, 20], R/s in [0.1, 10], s² = 1), optionally restricted to one region of
//! the method: `expansion` (ab ≥ 18 and σ = (b−a)²/(2ab) ≤ 2, the large-ab
//! expansion's domain), `tail` (ab ≥ 18, σ > 2) or `small` (ab < 18).
use pnf_core::probability::collision_probability;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let count: usize = args
        .get(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2_000_000);
    let dimension: u32 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(2);
    let region = args.get(3).map(String::as_str).unwrap_or("all");
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut inputs = Vec::with_capacity(4096);
    while inputs.len() < 4096 {
        let (a, b) = (20.0 * next(), 0.1 + 9.9 * next());
        let xi = a * b;
        let sigma = (b - a) * (b - a) / (2.0 * xi);
        let in_region = match region {
            "expansion" => xi >= 18.0 && sigma <= 2.0,
            "tail" => xi >= 18.0 && sigma > 2.0,
            "small" => xi < 18.0,
            _ => true,
        };
        if in_region {
            inputs.push((a, b));
        }
    }
    let mut total = 0.0;
    let start = std::time::Instant::now();
    for i in 0..count {
        let (d, r) = inputs[i & 4095];
        total += collision_probability(dimension, std::hint::black_box(d), r, 1.0)
            .map(|p| p.probability)
            .unwrap_or(0.0);
    }
    println!(
        "n={dimension} region={region}: sum {total:.6} {:.1} ns/eval",
        start.elapsed().as_nanos() as f64 / count.max(1) as f64
    );
}
