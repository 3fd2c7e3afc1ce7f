//! Evaluates one collision probability given on the command line
//! (`probe DIM DISTANCE RADIUS VARIANCE`), for checking edge cases by hand.
use pnf_core::probability::collision_probability;
fn main() {
    let args: Vec<f64> = std::env::args()
        .skip(1)
        .map(|a| a.parse().expect("number"))
        .collect();
    let [dimension, distance, radius, variance] = args[..] else {
        eprintln!("usage: probe DIM DISTANCE RADIUS VARIANCE");
        std::process::exit(2);
    };
    let start = std::time::Instant::now();
    let result = collision_probability(dimension as u32, distance, radius, variance);
    println!("{result:?} in {:?}", start.elapsed());
}
