//! The contact monitor: counts true contacts between the robot and each
//! obstacle from the signed distances the physics adapter measures with
//! parry after every physics step.
//!
//! A *contact* is a negative signed distance (penetration). Per obstacle the
//! monitor keeps the number of separate contact episodes (a new episode
//! starts on every transition from apart to touching), the total time in
//! contact (steps in contact × time step), the largest penetration depth,
//! the time of the first contact and the smallest clearance. It also tracks
//! the clearance to the world boundary (`ρ_0 − r_r − |x|`).
//!
//! Each step also yields its [`ContactTransition`]s: an episode *began*
//! (with the depth at that step) or *ended* (with that episode's own largest
//! depth). An episode still open when the run ends is closed by
//! [`ContactMonitor::close_open_episodes`], flagged as such.

use serde::Serialize;

/// The contact record of one obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactStats {
    /// Number of separate touches.
    pub episodes: u64,
    /// Seconds spent touching.
    pub time_in_contact: f64,
    /// Largest penetration depth (0 if never touched).
    pub max_penetration: f64,
    /// Simulation time of the first touch.
    pub first_contact: Option<f64>,
    /// Smallest signed surface distance seen (negative = penetration).
    pub min_clearance: f64,
    /// Whether the robot touches the obstacle after the latest step.
    pub touching: bool,
    /// Largest penetration depth of the current (or last) episode.
    pub episode_max_penetration: f64,
}

/// Whether an episode began or ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactPhase {
    /// Apart → touching.
    Began,
    /// Touching → apart.
    Ended,
    /// Still touching when the run ended: the episode is closed at the last
    /// time.
    EndedAtFinish,
}

/// A change of contact state with one obstacle during one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ContactTransition {
    /// The obstacle, scenario order.
    pub obstacle: usize,
    /// Began or ended.
    pub phase: ContactPhase,
    /// Simulation time of the step at which it was seen.
    pub time: f64,
    /// Began: the depth at that step. Ended: the episode's largest depth.
    pub depth: f64,
    /// The episode's number with this obstacle (1 = the first).
    pub episode: u64,
}

impl Default for ContactStats {
    fn default() -> Self {
        ContactStats {
            episodes: 0,
            time_in_contact: 0.0,
            max_penetration: 0.0,
            first_contact: None,
            min_clearance: f64::INFINITY,
            touching: false,
            episode_max_penetration: 0.0,
        }
    }
}

/// Contact bookkeeping for one run.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactMonitor {
    obstacles: Vec<ContactStats>,
    min_boundary_clearance: f64,
    transitions: Vec<ContactTransition>,
}

impl ContactMonitor {
    /// A monitor for `obstacle_count` obstacles.
    pub fn new(obstacle_count: usize) -> Self {
        ContactMonitor {
            obstacles: vec![ContactStats::default(); obstacle_count],
            min_boundary_clearance: f64::INFINITY,
            transitions: Vec::new(),
        }
    }

    /// Record one step ending at `time` and lasting `dt`: the signed distance
    /// to every obstacle and the clearance to the world boundary.
    pub fn record(&mut self, time: f64, dt: f64, distances: &[f64], boundary_clearance: f64) {
        self.transitions.clear();
        for (index, (stats, &distance)) in self.obstacles.iter_mut().zip(distances).enumerate() {
            stats.min_clearance = stats.min_clearance.min(distance);
            let touching = distance < 0.0;
            if touching {
                if !stats.touching {
                    stats.episodes += 1;
                    stats.first_contact.get_or_insert(time);
                    stats.episode_max_penetration = 0.0;
                    self.transitions.push(ContactTransition {
                        obstacle: index,
                        phase: ContactPhase::Began,
                        time,
                        depth: -distance,
                        episode: stats.episodes,
                    });
                }
                stats.time_in_contact += dt;
                stats.max_penetration = stats.max_penetration.max(-distance);
                stats.episode_max_penetration = stats.episode_max_penetration.max(-distance);
            } else if stats.touching {
                self.transitions.push(ContactTransition {
                    obstacle: index,
                    phase: ContactPhase::Ended,
                    time,
                    depth: stats.episode_max_penetration,
                    episode: stats.episodes,
                });
            }
            stats.touching = touching;
        }
        self.min_boundary_clearance = self.min_boundary_clearance.min(boundary_clearance);
    }

    /// The transitions of the last [`ContactMonitor::record`]ed step.
    pub fn transitions(&self) -> &[ContactTransition] {
        &self.transitions
    }

    /// Closes every episode still open at `time` (the end of the run):
    /// one [`ContactPhase::EndedAtFinish`] transition each, with the
    /// episode's largest depth. The statistics are unchanged.
    pub fn close_open_episodes(&self, time: f64) -> Vec<ContactTransition> {
        self.obstacles
            .iter()
            .enumerate()
            .filter(|(_, stats)| stats.touching)
            .map(|(index, stats)| ContactTransition {
                obstacle: index,
                phase: ContactPhase::EndedAtFinish,
                time,
                depth: stats.episode_max_penetration,
                episode: stats.episodes,
            })
            .collect()
    }

    /// Per-obstacle records, scenario order.
    pub fn obstacles(&self) -> &[ContactStats] {
        &self.obstacles
    }

    /// Contact episodes summed over all obstacles.
    pub fn total_episodes(&self) -> u64 {
        self.obstacles.iter().map(|s| s.episodes).sum()
    }

    /// Smallest clearance to any obstacle (`None` without obstacles).
    pub fn min_clearance(&self) -> Option<f64> {
        self.obstacles
            .iter()
            .map(|s| s.min_clearance)
            .reduce(f64::min)
    }

    /// Smallest clearance to the world boundary.
    pub fn min_boundary_clearance(&self) -> f64 {
        self.min_boundary_clearance
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // Guards episode counting, contact time, depth and first-contact time on
    // a hand-made distance sequence (exact values; dt = 0.5).
    #[test]
    fn counts_episodes() {
        let mut monitor = ContactMonitor::new(2);
        let sequence = [
            [1.0, 3.0],
            [-0.5, 2.0],
            [-1.5, 1.0],
            [0.5, 0.0],
            [-0.2, -0.1],
        ];
        for (step, distances) in sequence.iter().enumerate() {
            monitor.record(0.5 * (step + 1) as f64, 0.5, distances, 10.0 - step as f64);
        }
        let first = monitor.obstacles()[0];
        assert_eq!(first.episodes, 2);
        assert_eq!(first.time_in_contact, 1.5);
        assert_eq!(first.max_penetration, 1.5);
        assert_eq!(first.first_contact, Some(1.0));
        assert_eq!(first.min_clearance, -1.5);
        let second = monitor.obstacles()[1];
        assert_eq!(second.episodes, 1);
        assert_eq!(second.first_contact, Some(2.5));
        assert!(second.touching);
        assert_eq!(monitor.total_episodes(), 3);
        assert_eq!(monitor.min_clearance(), Some(-1.5));
        assert_eq!(monitor.min_boundary_clearance(), 6.0);
        assert_eq!(ContactMonitor::new(0).min_clearance(), None);
    }

    // Guards per-episode depths (issue: an `ended` record carried the
    // run's largest depth): two episodes on one obstacle, the first deep
    // (1.5), the second shallow (0.2) and still open at the end.
    #[test]
    fn transitions_carry_their_own_episode_depth() {
        let mut monitor = ContactMonitor::new(1);
        let mut seen = Vec::new();
        for (step, d) in [1.0, -0.5, -1.5, 0.5, -0.2, -0.1].iter().enumerate() {
            monitor.record(step as f64, 1.0, &[*d], 10.0);
            seen.extend_from_slice(monitor.transitions());
        }
        seen.extend(monitor.close_open_episodes(5.0));
        let summary: Vec<(ContactPhase, f64, u64)> =
            seen.iter().map(|t| (t.phase, t.depth, t.episode)).collect();
        assert_eq!(
            summary,
            vec![
                (ContactPhase::Began, 0.5, 1),
                (ContactPhase::Ended, 1.5, 1),
                (ContactPhase::Began, 0.2, 2),
                (ContactPhase::EndedAtFinish, 0.2, 2),
            ]
        );
        assert_eq!(seen[3].time, 5.0);
        assert_eq!(monitor.obstacles()[0].max_penetration, 1.5);
    }
}
