//! # pnf-core: the mathematics of the Probability Navigation Function
//!
//! A robot and its obstacles are balls whose positions are known only as
//! isotropic Gaussian beliefs. This crate computes, with no physics and no
//! I/O:
//!
//! * [`probability`]: the exact collision probability `F_n(d; R, s²)`, its
//!   complement and its derivative, for any dimension;
//! * [`threshold`]: the two threshold modes (max collision probability `Δ`,
//!   or the paper's confidence construction with the safety radius `R_Δ`),
//!   Δ-region radii and the inverse normal CDF;
//! * [`field`]: scene types, the PNF and the inflated Koditschek–Rimon NF
//!   baseline, evaluated in a log-stable form, behind one trait;
//! * [`planner`]: gradient-flow paths with arc-length steps;
//! * [`convergence`]: admissibility, the paper's bound `N(ε)` and a
//!   numerical certificate (critical-point search) with a search for `k`;
//! * [`stats`]: the exact Clopper–Pearson interval of a trial failure rate
//!   (regularized incomplete beta and its quantiles) and sample summaries;
//! * [`hashing`]: SplitMix64 and the FNV-1a streaming hasher, the fixed
//!   mixing and digest functions of the workspace (seeds, fingerprints).
//! * [`risk`]: the path-level collision probability, the Gaussian measure of
//!   the tube swept by the robot along a polyline, by deterministic
//!   quadrature (its Voronoi pieces, or rays from the mean);
//!
//! ```
//! use pnf_core::probability::collision_probability;
//! let p = collision_probability(3, 10.0, 5.0, 9.0).unwrap();
//! assert!(p.probability > 0.0 && p.probability < 0.5);
//! ```

pub mod convergence;
pub mod field;
pub mod hashing;
pub mod planner;
pub mod probability;
pub mod risk;
mod roots;
pub mod stats;
pub mod threshold;
