//! # pnf-core: the mathematics of the Probability Navigation Function
//!
//! A robot and its obstacles are balls whose positions are known only as
//! isotropic Gaussian beliefs. This crate computes, with no physics and no
//! I/O:
//!
//! * [`probability`]: the exact collision probability `F_n(d; R, s²)`, its
//!   complement and its derivative, for any dimension;
//!
//! ```
//! use pnf_core::probability::collision_probability;
//! let p = collision_probability(3, 10.0, 5.0, 9.0).unwrap();
//! assert!(p.probability > 0.0 && p.probability < 0.5);
//! ```

pub mod probability;
