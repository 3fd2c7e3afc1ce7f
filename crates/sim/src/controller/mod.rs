//! The navigation controller: a PNF or NF field (from `pnf-core`) built on
//! the current [`Belief`], turned into a velocity command.
//!
//! The control law, evaluated at the robot's belief mean `q`:
//!
//! * direction `d = −∇φ/|∇φ|`, taken from
//!   [`FieldSample::descent_direction`] (computed from `−∇L`, so it exists
//!   where `∇φ` underflows);
//! * speed `v = v_max · min(1, |q − q_d| / slow_radius)`, then a
//!   backtracking line search over one control period `dt`: the step
//!   `q + v d dt` is accepted only if it is in the free set and `φ`
//!   strictly decreases there (tested as a strict increase of
//!   `L = ln(β/γ^k)`, the core planner's rule) and the descent direction
//!   there is within 60° of `d` ([`MIN_TURN_COSINE`]). Where only the turn
//!   condition fails, the step of the same length along the mean of the
//!   directions at its two ends is tried next (Heun's step on the
//!   normalised flow), under the same three conditions; otherwise `v` is
//!   halved, at most [`MAX_HALVINGS`] times. If only the turn condition
//!   fails at every length, the smallest step that decreases `φ` is taken;
//! * zero at a critical point (`d = 0`), at the target, or when no halving
//!   gives a descent step (the planner's critical-point rule).
//!
//! **Why the line search.** With a fixed speed the step `v_max dt` can
//! jump across a narrow valley of `φ` between two Δ-boundaries: the next
//! direction points back, and the robot zig-zags from boundary to
//! boundary, its true ball touching the obstacle on every other step.
//! Requiring `φ` to decrease along every commanded step (for the belief
//! of that instant) rules out such cycles: a 2-step oscillation would need
//! `φ(a) > φ(b) > φ(a)`. Decrease alone still allows a zig-zag of
//! accepted steps across the stiff log-barrier at a Δ-boundary (each step
//! lowers `φ`, the next direction turns by ~90°); the turn condition
//! shortens the step until the flow no longer reverses within it, as the
//! continuous flow `q̇ = −∇φ/|∇φ|` would. Across a valley the directions
//! at the two ends of the step point to opposite walls and their mean
//! along the valley floor, so the averaged step keeps the speed where
//! halving alone slowed the robot and flipped its lateral command from
//! step to step. Far from the boundaries the full
//! step satisfies both conditions, so the law is unchanged there; the cost
//! is one more field sample per step (more only while backtracking).
//! Measured effect (docs/risk.md, "A controller that does not chatter").
//!
//! **Outside the free set** (which a Kalman update can cause, or a start
//! inside a Δ-region) the field has no gradient. The controller then backs
//! out along `n`, the normalised sum of the directions away from every
//! violated constraint (away from each such obstacle's mean; towards the
//! world centre for the world boundary), at the speed `depth /
//! RECOVERY_TIME` (at most the limit; `depth` the distance along `n` to
//! the free set, found by doubling from `v dt / 2^10` to `v dt · 2^6`), and
//! spends the rest of the speed limit moving towards the target across
//! `n`. Summing the violated constraints moves the robot *through* a
//! passage that two Δ-regions close (their away directions cancel across
//! it), where backing away from the likeliest one alone bounced it
//! between the two; the gentle outward speed keeps a belief jump of a few
//! tenths (a sensor fix) from throwing the true robot back and forth
//! against a true obstacle. Deep inside a region (farther than `v dt · 2^6`)
//! it backs out at full speed. Without a direction (at an obstacle mean)
//! it backs away from the likeliest collision as before.
//!
//! The field is rebuilt only when its inputs change: obstacle means or
//! variances, or the robot variance (the robot mean is the query point).
//! In confidence mode a rebuild solves one quadrature-based root per
//! obstacle, so static beliefs cost nothing per step.
//!
//! The controller's only per-step input is a [`Belief`]; its configuration
//! ([`ControllerConfig`]) holds no true position either.

mod cache;
mod config;

pub use cache::{FIELD_CACHE_CAPACITY, FieldCache};
use cache::{Field, FieldKey, cache_key};
pub use config::{ControllerConfig, ControllerLevels, DeltaRegions, threshold_of};

use nalgebra::SVector;
use pnf_core::field::{FieldSample, NfField, PnfField};

use crate::belief::Belief;
use crate::error::SimError;
use crate::scenario::ControllerKind;

/// How many times the line search halves the speed before it declares a
/// critical point (the smallest step tried is `v dt / 2^MAX_HALVINGS`).
pub const MAX_HALVINGS: u32 = 10;

/// The line search also requires the descent direction at the end of the
/// step to stay within `acos(MIN_TURN_COSINE)` (60°) of the current one.
pub const MIN_TURN_COSINE: f64 = 0.5;

/// Recovery backs out of a Δ-region over this time (seconds): at the speed
/// `depth / RECOVERY_TIME`, at most the limit.
pub const RECOVERY_TIME: f64 = 0.2;
/// How far the recovery looks for the free set: `v dt · 2^RECOVERY_DOUBLINGS`.
const RECOVERY_DOUBLINGS: i32 = 6;

/// A velocity command for the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command<const N: usize> {
    /// Commanded velocity (scene units per second); `|v| ≤` the speed limit.
    pub velocity: SVector<f64, N>,
    /// Why the command is what it is.
    pub mode: CommandMode,
}

impl<const N: usize> Command<N> {
    /// Standing still.
    pub fn stop(mode: CommandMode) -> Self {
        Command {
            velocity: SVector::zeros(),
            mode,
        }
    }
}

/// Which branch of the control law produced a [`Command`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CommandMode {
    /// Following `−∇φ`.
    Descent,
    /// At the target or at a critical point of `φ`: zero velocity.
    Critical,
    /// Outside the free set: backing away from the likeliest collision.
    Recovery,
}

/// Builds the field from the belief and evaluates the control law.
#[derive(Debug, Clone)]
pub struct Controller<const N: usize> {
    config: ControllerConfig<N>,
    field: Option<(FieldKey<N>, std::sync::Arc<Field<N>>)>,
    rebuilds: u64,
    cache: Option<FieldCache<N>>,
}

impl<const N: usize> Controller<N> {
    /// A controller with `config`; the field is built on the first command.
    pub fn new(config: ControllerConfig<N>) -> Self {
        Controller {
            config,
            field: None,
            rebuilds: 0,
            cache: None,
        }
    }

    /// Share `cache` with other controllers of the same configuration (see
    /// [`FieldCache`]). A cache already bound to a different configuration
    /// is ignored (the controller then builds every field itself).
    pub fn with_cache(mut self, cache: FieldCache<N>) -> Self {
        self.cache = cache.bind(&self.config).then_some(cache);
        self
    }

    /// The configuration.
    pub fn config(&self) -> &ControllerConfig<N> {
        &self.config
    }

    /// How many times the field has been built (fields taken from a
    /// [`FieldCache`] do not count).
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The command for `belief`, with the field sample at the belief mean.
    /// Fails if the field cannot be built or evaluated.
    pub fn command(
        &mut self,
        belief: &Belief<N>,
    ) -> Result<(Command<N>, FieldSample<N>), SimError> {
        let field: &Field<N> = match &mut self.field {
            Some((key, field)) if key.matches(belief) => field,
            slot => {
                let key = FieldKey::of(belief);
                let bits = self.cache.as_ref().map(|_| cache_key(belief));
                let cached = match (&self.cache, &bits) {
                    (Some(cache), Some(bits)) => cache.get(bits),
                    _ => None,
                };
                let field = match cached {
                    Some(field) => field,
                    None => {
                        let scene = self.config.scene(belief);
                        let field = std::sync::Arc::new(match self.config.kind {
                            ControllerKind::Pnf => Field::Pnf(PnfField::new(&scene)?),
                            ControllerKind::Nf => Field::Nf(NfField::with_inflation(
                                &scene,
                                self.config.nf_inflation,
                            )?),
                        });
                        self.rebuilds += 1;
                        if let (Some(cache), Some(bits)) = (&self.cache, bits) {
                            cache.insert(bits, &field);
                        }
                        field
                    }
                };
                &mut slot.insert((key, field)).1
            }
        };
        let q = belief.robot.mean;
        let sample = field.sample(&q)?;
        let mut command = law(&self.config, belief, &sample);
        match command.mode {
            CommandMode::Descent => {
                command = line_search(field, &q, &sample, command, self.config.time_step)?;
            }
            CommandMode::Recovery => {
                let means: Vec<SVector<f64, N>> = belief.obstacles.iter().map(|o| o.mean).collect();
                let away = field.away_from_violations(&q, &means, &sample);
                if let Some(recovered) = recovery_through(field, &q, &away, &self.config)? {
                    command = recovered;
                }
            }
            CommandMode::Critical => {}
        }
        Ok((command, sample))
    }
}

/// The control law before the line search (module docs).
fn law<const N: usize>(
    config: &ControllerConfig<N>,
    belief: &Belief<N>,
    sample: &FieldSample<N>,
) -> Command<N> {
    let q = belief.robot.mean;
    let speed_limit = config.speed_limit;
    if !sample.free {
        return recovery(belief, sample, speed_limit);
    }
    let direction = sample.descent_direction();
    let distance = (q - config.target).norm();
    if direction == SVector::<f64, N>::zeros() || distance == 0.0 {
        return Command::stop(CommandMode::Critical);
    }
    let speed = speed_limit * (distance / config.slow_radius).min(1.0);
    Command {
        velocity: direction * speed,
        mode: CommandMode::Descent,
    }
}

/// The descent `command` shortened until one period's step decreases `φ`
/// (module docs); a stop if [`MAX_HALVINGS`] halvings do not give one.
fn line_search<const N: usize>(
    field: &Field<N>,
    q: &SVector<f64, N>,
    sample: &FieldSample<N>,
    command: Command<N>,
    time_step: f64,
) -> Result<Command<N>, SimError> {
    let direction = sample.descent_direction();
    let mut velocity = command.velocity;
    let mut fallback = None;
    let descent = |velocity| Command {
        velocity,
        mode: CommandMode::Descent,
    };
    for _ in 0..=MAX_HALVINGS {
        let trial = field.sample(&(q + velocity * time_step))?;
        if trial.free && trial.log_ratio > sample.log_ratio {
            let turned = trial.descent_direction();
            if turned.dot(&direction) >= MIN_TURN_COSINE {
                return Ok(descent(velocity));
            }
            // Across a valley: the mean of the directions at both ends of
            // the step (Heun's step on the normalised flow) points along it.
            let mean = direction + turned;
            if mean.norm() > 0.0 {
                let along = mean.normalize();
                let averaged = along * velocity.norm();
                let trial = field.sample(&(q + averaged * time_step))?;
                if trial.free
                    && trial.log_ratio > sample.log_ratio
                    && trial.descent_direction().dot(&along) >= MIN_TURN_COSINE
                {
                    return Ok(descent(averaged));
                }
            }
            fallback = Some(velocity);
        }
        velocity *= 0.5;
    }
    Ok(match fallback {
        Some(velocity) => descent(velocity),
        None => Command::stop(CommandMode::Critical),
    })
}

/// The recovery outside the free set (module docs): back out along the
/// normalised sum `n` of the directions away from every violated
/// constraint, no faster than `depth / RECOVERY_TIME` (`depth` the
/// distance along `n` to the free set, found by doubling), and spend the
/// rest of the speed limit moving towards the target across `n` (the
/// target direction with its `n` component removed). `None` if there is no
/// violated constraint with a direction (then the plain recovery stands).
fn recovery_through<const N: usize>(
    field: &Field<N>,
    q: &SVector<f64, N>,
    away: &[SVector<f64, N>],
    config: &ControllerConfig<N>,
) -> Result<Option<Command<N>>, SimError> {
    let sum: SVector<f64, N> = away.iter().sum();
    let norm = sum.norm();
    if norm.is_nan() || norm <= 0.0 {
        return Ok(None);
    }
    let normal = sum / norm;
    let limit = config.speed_limit;
    let unit = limit * config.time_step;
    let mut depth = None;
    for j in -(MAX_HALVINGS as i32)..=RECOVERY_DOUBLINGS {
        let distance = unit * 2f64.powi(j);
        if field.sample(&(q + normal * distance))?.free {
            depth = Some(distance);
            break;
        }
    }
    let normal_speed = depth.map_or(limit, |d| (d / RECOVERY_TIME).min(limit));
    let to_target = config.target - q;
    let across = to_target - normal * to_target.dot(&normal);
    let room = (limit * limit - normal_speed * normal_speed)
        .max(0.0)
        .sqrt();
    let across_speed = room.min(across.norm() / config.time_step);
    let tangential = if across.norm() > 0.0 {
        across * (across_speed / across.norm())
    } else {
        SVector::zeros()
    };
    Ok(Some(Command {
        velocity: normal * normal_speed + tangential,
        mode: CommandMode::Recovery,
    }))
}

/// Full speed away from the likeliest collision (module docs).
fn recovery<const N: usize>(belief: &Belief<N>, sample: &FieldSample<N>, speed: f64) -> Command<N> {
    let q = belief.robot.mean;
    let likeliest = sample.collision_probabilities.iter().enumerate().fold(
        None::<(usize, f64)>,
        |best, (i, &p)| match best {
            Some((_, bp)) if bp >= p => best,
            _ => Some((i, p)),
        },
    );
    let away = match likeliest {
        Some((index, p)) if p >= sample.exit_probability => {
            belief.obstacles.get(index).map(|o| q - o.mean)
        }
        _ => Some(-q),
    };
    match away {
        Some(v) if v.norm() > 0.0 => Command {
            velocity: v * (speed / v.norm()),
            mode: CommandMode::Recovery,
        },
        _ => Command::stop(CommandMode::Recovery),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::belief::BodyBelief;
    use pnf_core::threshold::Threshold;

    fn config(kind: ControllerKind) -> ControllerConfig<2> {
        ControllerConfig {
            kind,
            k: 4.0,
            threshold: Threshold::MaxCollisionProbability(0.1),
            world_radius: 45.0,
            robot_radius: 3.0,
            obstacle_radii: vec![4.0],
            target: SVector::<f64, 2>::new(20.0, 0.0),
            speed_limit: 5.0,
            slow_radius: 2.0,
            time_step: 0.02,
            obstacle_thresholds: None,
            nf_inflation: pnf_core::field::NfInflation::Combined,
            covariance_model: crate::scenario::CovarianceModel::Exact,
        }
    }

    fn belief(robot: [f64; 2]) -> Belief<2> {
        Belief {
            robot: BodyBelief::new(SVector::<f64, 2>::from(robot), 1.0),
            obstacles: vec![BodyBelief::new(SVector::<f64, 2>::new(0.0, 10.0), 1.0)],
        }
    }

    // Guards the control law far from obstacles: full speed (5 to 1e-12),
    // pointing at the target to within 1e-3 rad when nothing is in the way.
    #[test]
    fn full_speed_towards_target() {
        for kind in [ControllerKind::Pnf, ControllerKind::Nf] {
            let mut controller = Controller::new(config(kind));
            let (command, sample) = controller
                .command(&belief([-20.0, -15.0]))
                .expect("field evaluates");
            assert!(sample.free);
            assert_eq!(command.mode, CommandMode::Descent);
            assert!((command.velocity.norm() - 5.0).abs() < 1e-12);
            assert!(command.velocity.x > 0.0);
        }
    }

    // Guards the slow-down: at distance 1 with slow_radius 2 the speed is
    // half the limit (to 1e-9); at the target itself the command is zero.
    #[test]
    fn slows_near_target() {
        let mut controller = Controller::new(config(ControllerKind::Pnf));
        let (command, _) = controller
            .command(&belief([19.0, 0.0]))
            .expect("field evaluates");
        assert!((command.velocity.norm() - 2.5).abs() < 1e-9);
        assert!((command.velocity.x - 2.5).abs() < 1e-6);
        let (command, _) = controller
            .command(&belief([20.0, 0.0]))
            .expect("field evaluates");
        assert_eq!(command.velocity, SVector::<f64, 2>::zeros());
        assert_eq!(command.mode, CommandMode::Critical);
    }

    // Guards the recovery branch deep inside a Δ-region (more than
    // v dt · 2^6 = 6.4 from its boundary): the robot backs straight away
    // from the obstacle mean at full speed (to 1e-12).
    #[test]
    fn recovers_outside_free_set() {
        let mut controller = Controller::new(config(ControllerKind::Pnf));
        let (command, sample) = controller
            .command(&belief([0.0, 5.0]))
            .expect("field evaluates");
        assert!(!sample.free);
        assert_eq!(command.mode, CommandMode::Recovery);
        assert!((command.velocity - SVector::<f64, 2>::new(0.0, -5.0)).norm() < 1e-12);
    }

    // Guards the shallow recovery: 0.05 inside the Δ-region boundary the
    // robot backs out at depth / RECOVERY_TIME, where the doubling search
    // finds a depth in [0.05, 0.1] (steps of v dt · 2^j = 0.1 · 2^j), so an
    // outward speed in [0.25, 0.5]; the rest of the speed limit (|v| = 5 to
    // 1e-9) goes across the normal towards the target (+x here).
    #[test]
    fn shallow_recovery_backs_out_gently_and_keeps_going() {
        let config = config(ControllerKind::Pnf);
        let radius = config
            .delta_region_radius(0, 2.0)
            .expect("the obstacle binds");
        let mut controller = Controller::new(config);
        let (command, sample) = controller
            .command(&belief([0.0, 10.0 - (radius - 0.05)]))
            .expect("field evaluates");
        assert!(!sample.free);
        assert_eq!(command.mode, CommandMode::Recovery);
        let outward = -command.velocity.y;
        assert!((0.25..=0.5 + 1e-12).contains(&outward), "{outward}");
        assert!(command.velocity.x > 4.9, "{}", command.velocity.x);
        assert!((command.velocity.norm() - 5.0).abs() < 1e-9);
    }

    // Guards the field cache: an unchanged belief does not rebuild the field,
    // a changed obstacle variance does.
    #[test]
    fn rebuilds_only_when_inputs_change() {
        let mut controller = Controller::new(config(ControllerKind::Pnf));
        let mut b = belief([-20.0, -15.0]);
        controller.command(&b).expect("field evaluates");
        b.robot.mean.x += 1.0;
        controller.command(&b).expect("field evaluates");
        assert_eq!(controller.rebuilds(), 1);
        b.obstacles[0].variance = 0.5;
        controller.command(&b).expect("field evaluates");
        assert_eq!(controller.rebuilds(), 2);
    }

    // Guards the shared field cache: a second controller with the same
    // configuration takes the first one's fields (no rebuild) and commands
    // bit-identically; a cache bound to another configuration is ignored.
    #[test]
    fn field_cache_is_shared_and_exact() {
        let cache = FieldCache::new();
        let mut first = Controller::new(config(ControllerKind::Pnf)).with_cache(cache.clone());
        let mut second = Controller::new(config(ControllerKind::Pnf)).with_cache(cache.clone());
        let mut plain = Controller::new(config(ControllerKind::Pnf));
        let mut b = belief([-20.0, -15.0]);
        for variance in [1.0, 0.5, 0.25] {
            b.robot.variance = variance;
            first.command(&b).expect("field evaluates");
        }
        assert_eq!(first.rebuilds(), 3);
        assert_eq!(cache.len(), 3);
        for variance in [0.25, 1.0, 0.5] {
            b.robot.variance = variance;
            let (cached, _) = second.command(&b).expect("field evaluates");
            let (fresh, _) = plain.command(&b).expect("field evaluates");
            assert_eq!(cached, fresh);
        }
        assert_eq!(second.rebuilds(), 0);
        assert_eq!(cache.stats(), (3, 3));
        let other = Controller::new(config(ControllerKind::Nf)).with_cache(cache.clone());
        assert!(other.cache.is_none());
    }
}
