//! The fields a controller builds from beliefs, and the [`FieldCache`]
//! that shares them exactly between runs.

use nalgebra::SVector;
use pnf_core::field::{FieldSample, NavigationField, NfField, PnfField};

use super::ControllerConfig;
use crate::belief::Belief;
use crate::error::SimError;

/// Either field behind one type (static dispatch).
#[derive(Debug, Clone)]
pub(super) enum Field<const N: usize> {
    Pnf(PnfField<N>),
    Nf(NfField<N>),
}

impl<const N: usize> Field<N> {
    pub(super) fn sample(&self, q: &SVector<f64, N>) -> Result<FieldSample<N>, SimError> {
        Ok(match self {
            Field::Pnf(field) => field.sample(q)?,
            Field::Nf(field) => field.sample(q)?,
        })
    }

    /// The unit directions away from every constraint `sample` (taken at
    /// `q`) violates: `(q − q_i)/|q − q_i|` for each obstacle outside
    /// whose free boundary `q` lies, `−q/|q|` for the world boundary.
    pub(super) fn away_from_violations(
        &self,
        q: &SVector<f64, N>,
        means: &[SVector<f64, N>],
        sample: &FieldSample<N>,
    ) -> Vec<SVector<f64, N>> {
        let mut away = Vec::new();
        let unit = |v: SVector<f64, N>| {
            let norm = v.norm();
            (norm > 0.0).then(|| v / norm)
        };
        match self {
            Field::Pnf(field) => {
                for ((p, level), mean) in sample
                    .collision_probabilities
                    .iter()
                    .zip(field.obstacle_levels())
                    .zip(means)
                {
                    if *p >= level {
                        away.extend(unit(q - mean));
                    }
                }
                if sample.exit_probability >= field.workspace_level() {
                    away.extend(unit(-q));
                }
            }
            Field::Nf(field) => {
                for (radius, mean) in field.inflated_radii().into_iter().zip(means) {
                    if (q - mean).norm() <= radius {
                        away.extend(unit(q - mean));
                    }
                }
                if q.norm() >= field.inflated_world_radius() {
                    away.extend(unit(-q));
                }
            }
        }
        away
    }
}

/// The field inputs the current field was built from.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct FieldKey<const N: usize> {
    robot_variance: f64,
    obstacles: Vec<(SVector<f64, N>, f64)>,
    /// Every full covariance (robot first), `None` where isotropic.
    covariances: Vec<Option<nalgebra::SMatrix<f64, N, N>>>,
}

impl<const N: usize> FieldKey<N> {
    pub(super) fn of(belief: &Belief<N>) -> Self {
        FieldKey {
            robot_variance: belief.robot.variance,
            obstacles: belief
                .obstacles
                .iter()
                .map(|b| (b.mean, b.variance))
                .collect(),
            covariances: covariances_of(belief),
        }
    }

    /// Whether `belief` has exactly these field inputs (no allocation).
    pub(super) fn matches(&self, belief: &Belief<N>) -> bool {
        self.robot_variance == belief.robot.variance
            && self.obstacles.len() == belief.obstacles.len()
            && self
                .obstacles
                .iter()
                .zip(&belief.obstacles)
                .all(|((m, v), b)| *m == b.mean && *v == b.variance)
            && self.covariances.first().copied().flatten() == belief.robot.covariance
            && self
                .covariances
                .iter()
                .skip(1)
                .zip(&belief.obstacles)
                .all(|(c, b)| *c == b.covariance)
    }
}

fn covariances_of<const N: usize>(belief: &Belief<N>) -> Vec<Option<nalgebra::SMatrix<f64, N, N>>> {
    std::iter::once(belief.robot.covariance)
        .chain(belief.obstacles.iter().map(|o| o.covariance))
        .collect()
}

/// Most fields a [`FieldCache`] keeps; further fields are built but not
/// stored.
pub const FIELD_CACHE_CAPACITY: usize = 4096;

/// A memo of built fields shared by many runs of one scenario and
/// controller (e.g. the trials of a study, across threads).
///
/// In confidence mode every rebuild solves a quadrature root per obstacle.
/// The Kalman robot variance follows the same sequence in every trial of a
/// scenario (it depends on the sensor schedule, not on the measured values)
/// and obstacle beliefs without sensors never change, so the same field
/// inputs recur in every trial. The cache is keyed on the exact bit
/// patterns of every field input (robot variance, obstacle means and
/// variances) and returns a field identical to a fresh build, so results
/// never depend on whether, or in which order, runs share a cache. At most
/// [`FIELD_CACHE_CAPACITY`] fields are kept.
///
/// A cache must only be shared by controllers with equal
/// [`ControllerConfig`]s; [`Controller::with_cache`](super::Controller::with_cache) checks this.
#[derive(Debug, Clone, Default)]
pub struct FieldCache<const N: usize> {
    inner: std::sync::Arc<std::sync::Mutex<CacheInner<N>>>,
}

#[derive(Debug, Default)]
struct CacheInner<const N: usize> {
    config: Option<ControllerConfig<N>>,
    fields: std::collections::HashMap<Vec<u64>, std::sync::Arc<Field<N>>>,
    hits: u64,
    misses: u64,
}

impl<const N: usize> FieldCache<N> {
    /// An empty cache.
    pub fn new() -> Self {
        Self::default()
    }

    /// `(hits, misses)` so far.
    pub fn stats(&self) -> (u64, u64) {
        match self.inner.lock() {
            Ok(inner) => (inner.hits, inner.misses),
            Err(poisoned) => {
                let inner = poisoned.into_inner();
                (inner.hits, inner.misses)
            }
        }
    }

    /// Fields stored.
    pub fn len(&self) -> usize {
        self.inner.lock().map_or(0, |inner| inner.fields.len())
    }

    /// Whether no field is stored.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored field for `key` (shared, not copied).
    pub(super) fn get(&self, key: &[u64]) -> Option<std::sync::Arc<Field<N>>> {
        let mut inner = self.inner.lock().ok()?;
        let found = inner.fields.get(key).cloned();
        if found.is_some() {
            inner.hits += 1;
        } else {
            inner.misses += 1;
        }
        found
    }

    pub(super) fn insert(&self, key: Vec<u64>, field: &std::sync::Arc<Field<N>>) {
        if let Ok(mut inner) = self.inner.lock()
            && inner.fields.len() < FIELD_CACHE_CAPACITY
        {
            inner.fields.insert(key, std::sync::Arc::clone(field));
        }
    }

    /// Binds the cache to `config`; false if it serves another config.
    pub(super) fn bind(&self, config: &ControllerConfig<N>) -> bool {
        match self.inner.lock() {
            Ok(mut inner) => match &inner.config {
                Some(existing) => existing == config,
                None => {
                    inner.config = Some(config.clone());
                    true
                }
            },
            Err(_) => false,
        }
    }
}

/// The exact bit patterns of every field input of `belief`.
pub(super) fn cache_key<const N: usize>(belief: &Belief<N>) -> Vec<u64> {
    let mut key = Vec::with_capacity(1 + belief.obstacles.len() * (N + 1));
    key.push(belief.robot.variance.to_bits());
    for obstacle in &belief.obstacles {
        key.extend(obstacle.mean.iter().map(|x| x.to_bits()));
        key.push(obstacle.variance.to_bits());
    }
    // Full covariances only where present (isotropic keys are as before):
    // a marker per body, then its entries.
    if belief.is_anisotropic() {
        for covariance in std::iter::once(&belief.robot.covariance)
            .chain(belief.obstacles.iter().map(|o| &o.covariance))
        {
            match covariance {
                None => key.push(0),
                Some(c) => {
                    key.push(1);
                    key.extend(c.iter().map(|x| x.to_bits()));
                }
            }
        }
    }
    key
}
