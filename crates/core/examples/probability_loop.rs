//! Evaluates the collision probability over the benchmark range in a loop
//! (for profilers: `perf record target/release/examples/probability_loop`).
use pnf_core::probability::collision_probability;
fn main() {
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut total = 0.0;
    let start = std::time::Instant::now();
    let count: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(2_000_000);
    for _ in 0..count {
        let d = 20.0 * next();
        let r = 0.1 + 9.9 * next();
        total += collision_probability(2, d, r, 1.0)
            .map(|p| p.probability)
            .unwrap_or(0.0);
    }
    println!(
        "{total} {:.1} ns/eval",
        start.elapsed().as_nanos() as f64 / count as f64
    );
}
