use pnf_core::probability::collision_probability;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let region: u32 = args[1].parse().unwrap();
    let dim: u32 = args[2].parse().unwrap();
    let count: usize = args[3].parse().unwrap();
    let mut state = 12345u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut inputs = Vec::new();
    while inputs.len() < 4096 {
        let a = 20.0 * next();
        let b = 0.1 + 9.9 * next();
        let xi = a * b;
        let s = (b - a) * (b - a) / (2.0 * xi);
        let r = if xi >= 18.0 && s <= 2.0 {
            0
        } else if xi >= 18.0 {
            1
        } else {
            2
        };
        if region == 9 || r == region {
            inputs.push((a, b));
        }
    }
    let mut total = 0.0;
    let start = std::time::Instant::now();
    for i in 0..count {
        let (d, r) = inputs[i & 4095];
        total += collision_probability(dim, std::hint::black_box(d), r, 1.0)
            .map(|p| p.probability)
            .unwrap_or(0.0);
    }
    println!(
        "region {region} n={dim}: {total:.3} {:.1} ns/eval",
        start.elapsed().as_nanos() as f64 / count as f64
    );
}
