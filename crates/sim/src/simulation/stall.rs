//! The stall detector: is the true robot still making progress?
//!
//! Two rules over the true positions, either of which stalls a run:
//!
//! 1. **Displacement** (the original rule, kept bit for bit): the position
//!    one ring length (`window + 1` steps, [`STALL_WINDOW`] seconds) back is
//!    closer than `distance`. It misses an oscillation whose period divides
//!    that lag badly — a robot alternating between two points 0.2 apart
//!    every step (`speed_limit = 10`, `dt = 0.02`) is 0.2 from the position
//!    101 steps back at every step and ran into the time-out.
//! 2. **Extent against travel** (period-robust): over the last
//!    [`OSCILLATION_WINDOWS`] windows, every position of the window lies
//!    within `EXTENT_RATIO` of the path length travelled in it of the
//!    current position, `max_j |x_t − x_j| < ρ·(s_t − s_{t−M})`, while that
//!    travel exceeds `2·distance`. The maximum over *every* position of the
//!    window does not depend on a lag, so an oscillation of any period
//!    `p ≤ 2ρM` (and any jumps within a small ball) is caught; a robot
//!    making real progress, however slowly, has an extent close to its
//!    travel (a straight creep: ratio 1; a ±60° zigzag: 0.5; a half-turn
//!    round an obstacle: 0.64) and is not. Slow creeping stays the business
//!    of rule 1 alone (the travel floor keeps rule 2 out of it).
//!
//! Rule 2 is checked only when the cheap necessary condition
//! `|x_t − x_{t−M}| < ρ·travel` holds, so normal motion costs one distance.

use nalgebra::SVector;

use crate::outcome::STALL_WINDOW;

/// `M = OSCILLATION_WINDOWS · window` steps for rule 2 (8 s at the default
/// [`STALL_WINDOW`] of 2 s).
pub const OSCILLATION_WINDOWS: u64 = 4;

/// `ρ` of rule 2: the largest extent/travel ratio that counts as no
/// progress.
pub const EXTENT_RATIO: f64 = 0.25;

/// The ring of recent true positions and cumulative path lengths.
#[derive(Debug, Clone)]
pub struct StallDetector<const N: usize> {
    /// `(position, cumulative path length)`, `M + 1` slots.
    ring: Vec<(SVector<f64, N>, f64)>,
    window: u64,
    long: u64,
    distance: f64,
}

impl<const N: usize> StallDetector<N> {
    /// A detector for a rule-1 window of `window` steps (its lag is
    /// `window + 1`) and a stall distance `distance`, starting at `start`.
    pub fn new(window: u64, distance: f64, start: SVector<f64, N>) -> Self {
        let window = window.max(1);
        let long = OSCILLATION_WINDOWS * window;
        StallDetector {
            ring: vec![(start, 0.0); long as usize + 1],
            window,
            long,
            distance,
        }
    }

    /// The window of [`STALL_WINDOW`] seconds at time step `dt` (bounded for
    /// a programmatically tiny step).
    pub fn window_steps(dt: f64) -> u64 {
        ((STALL_WINDOW / dt).ceil() as u64).clamp(1, 2_500_000)
    }

    fn slot(&self, step: u64) -> usize {
        (step % (self.long + 1)) as usize
    }

    /// Records the position after step `step` (≥ 1) with the cumulative path
    /// length `travelled`, and says whether the run has stalled.
    pub fn push(&mut self, step: u64, position: SVector<f64, N>, travelled: f64) -> bool {
        // Rule 1: the position `window + 1` steps back (the start until then).
        let lag = self.window + 1;
        let earlier = if step >= lag {
            self.ring[self.slot(step - lag)].0
        } else {
            self.ring[self.slot(0)].0
        };
        let displaced = step >= self.window && (position - earlier).norm() < self.distance;
        // Rule 2 over the last M steps, once that many have passed.
        let oscillating = step >= self.long && {
            let (oldest, start_length) = self.ring[self.slot(step - self.long)];
            let travel = travelled - start_length;
            let limit = EXTENT_RATIO * travel;
            travel > 2.0 * self.distance
                && (position - oldest).norm() < limit
                && (step - self.long..step)
                    .all(|j| (position - self.ring[self.slot(j)].0).norm() < limit)
        };
        let slot = self.slot(step);
        self.ring[slot] = (position, travelled);
        displaced || oscillating
    }
}

#[cfg(test)]
mod tests {
    //! Guards the detector against synthetic position sequences (dt = 0.02,
    //! speed limit 5, so window 100 steps, distance min(0.2, 0.125) = 0.125,
    //! M = 400): oscillations of periods 2, 3, 7, 50, 101 and 150 steps, as
    //! jumps between points and as full-speed back-and-forth motion, must
    //! be flagged within M + one period; steady creeping just faster than
    //! the rule-1 threshold, a zigzag and a circle-arc creep must never be.
    use super::*;
    use nalgebra::Vector2;

    const DT: f64 = 0.02;
    const SPEED: f64 = 5.0;
    const DISTANCE: f64 = 0.125;

    /// The first step at which `path(step)` is flagged, if any within
    /// `steps`.
    fn first_stall(path: impl Fn(u64) -> Vector2<f64>, steps: u64) -> Option<u64> {
        let window = StallDetector::<2>::window_steps(DT);
        assert_eq!(window, 100);
        let mut detector = StallDetector::new(window, DISTANCE, path(0));
        let mut travelled = 0.0;
        let mut previous = path(0);
        (1..=steps).find(|&step| {
            let position = path(step);
            travelled += (position - previous).norm();
            previous = position;
            detector.push(step, position, travelled)
        })
    }

    /// Approach at 0.2 per step (the issue's speed 10) for 200 steps, then
    /// the oscillation.
    fn after_approach(oscillation: impl Fn(u64) -> Vector2<f64>) -> impl Fn(u64) -> Vector2<f64> {
        move |step| {
            let approach = 200;
            if step <= approach {
                Vector2::new(-50.0 + 0.2 * step as f64, 0.0)
            } else {
                Vector2::new(-50.0 + 0.2 * approach as f64, 0.0) + oscillation(step - approach)
            }
        }
    }

    #[test]
    fn oscillations_of_any_period_are_flagged() {
        for period in [2u64, 3, 7, 50, 101, 150] {
            // Jumps round a p-cycle of points on a circle of radius 0.2
            // (the issue's x = −14.0/−13.8 alternation is period 2 with
            // jumps of 0.2; all but neighbours are more than D apart).
            let jumps = after_approach(move |t| {
                let angle = std::f64::consts::TAU * (t % period) as f64 / period as f64;
                Vector2::new(angle.cos(), angle.sin()) * 0.2
            });
            // Back and forth at full speed (a triangle wave).
            let sweep = after_approach(move |t| {
                let phase = t % period;
                let half = period / 2;
                let steps = if phase <= half { phase } else { period - phase };
                Vector2::new(0.0, SPEED * DT * steps as f64)
            });
            for (name, stall) in [
                ("jumps", first_stall(jumps, 3000)),
                ("sweep", first_stall(sweep, 3000)),
            ] {
                let step = stall.unwrap_or_else(|| panic!("period {period} {name}: not flagged"));
                assert!(
                    step <= 200 + 400 + period + 1,
                    "period {period} {name}: flagged at step {step}"
                );
                assert!(
                    step > 200,
                    "period {period} {name}: flagged during the approach"
                );
            }
        }
    }

    #[test]
    fn period_two_at_the_issue_s_amplitude_was_missed_by_rule_one() {
        // The issue's case: after an approach, alternation 0.2 apart every
        // step. Rule 1's lag is 101 (odd), so the lagged displacement is 0.2
        // ≥ 0.125 at every step and rule 1 alone never fired (the run went
        // to the time-out); rule 2 flags it once the window is mostly
        // oscillation, within M = 400 steps of its start.
        let path = after_approach(|t| Vector2::new(0.2 * (t % 2) as f64, 0.0));
        for step in 200 + 102..3000u64 {
            assert!((path(step) - path(step - 101)).norm() >= DISTANCE);
        }
        let step = first_stall(path, 3000).expect("flagged");
        assert!(200 < step && step <= 600, "flagged at step {step}");
    }

    #[test]
    fn slow_but_real_progress_is_never_flagged() {
        // Rule 1 flags below 0.125 per 101 steps (0.0012 per step); creep at
        // 0.0015 per step (1.5 % of full speed) in a straight line, as a ±60°
        // zigzag with a forward component of that speed, and along an arc of
        // radius 8: none may be flagged in 20 000 steps (400 s).
        let creep = 0.0015;
        let straight = move |step: u64| Vector2::new(creep * step as f64, 0.0);
        let zigzag = move |step: u64| {
            // Forward `creep` per step, sideways ±√3·creep alternating every
            // 10 steps (60° off the direction of progress).
            let lateral = 3f64.sqrt() * creep;
            let cycle = step % 20;
            let offset = if cycle <= 10 { cycle } else { 20 - cycle } as f64;
            Vector2::new(creep * step as f64, lateral * offset)
        };
        let arc = move |step: u64| {
            let angle = creep * step as f64 / 8.0;
            Vector2::new(8.0 * angle.sin(), 8.0 * (1.0 - angle.cos()))
        };
        assert_eq!(first_stall(straight, 20_000), None, "straight");
        assert_eq!(first_stall(zigzag, 20_000), None, "zigzag");
        assert_eq!(first_stall(arc, 20_000), None, "arc");
    }

    #[test]
    fn standing_still_is_flagged_by_rule_one_at_the_window() {
        // A robot that never moves: flagged at step `window` = 100, as before.
        assert_eq!(first_stall(|_| Vector2::new(1.0, 2.0), 1000), Some(100));
    }
}
