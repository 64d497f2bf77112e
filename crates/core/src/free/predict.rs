//! Positions predicted by a model and their errors against measured positions: what a
//! positions-only model ([`Observed::Positions`]) is evaluated by.

use kinedec_lie::{Vector3, raw_rotation, raw_translation};
use serde::{Deserialize, Serialize};

use super::{FreeObservations, Measured, Observed};
use crate::{CoreError, Decomposed, ErrorStats, PoseModel, Result};

impl<M: PoseModel> Decomposed<M> {
    /// Where each reflector of the model ([`Observed::points`]; for a pose model the
    /// end-effector origin) is at `q`: the composed raw product applied to its offset.
    pub fn predict_points(&self, q: &[f64]) -> Result<Vec<Vector3<f64>>> {
        let v = self.predict_raw(q)?;
        let (r, t) = (raw_rotation(&v), raw_translation(&v));
        Ok(self.observed().points().iter().map(|o| r * o + t).collect())
    }

    /// [`Decomposed::predict_position`] for many joint vectors, in parallel over the inputs
    /// with each block evaluated in place (no per-block copies of the inputs): the fast path
    /// for large test sets.
    pub fn predict_positions_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vector3<f64>>> {
        use rayon::prelude::*;
        qs.par_iter()
            .with_min_len(1024)
            .enumerate()
            .map(|(i, q)| self.predict_position(q).map_err(|e| e.at_sample(i)))
            .collect()
    }

    /// Where the first reflector (a pose model: the end-effector origin) is at `q`.
    pub fn predict_position(&self, q: &[f64]) -> Result<Vector3<f64>> {
        let v = self.predict_raw(q)?;
        let o = self.observed().points()[0];
        Ok(raw_rotation(&v) * o + raw_translation(&v))
    }
}

/// Position errors of a model against measured positions (metres inside; the serde form in
/// millimetres: `count`, `position_mean_mm`, `position_q95_mm`, `position_max_mm`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "InMm", from = "InMm")]
pub struct PositionErrors {
    /// Samples.
    pub count: usize,
    /// Mean distance (m).
    pub mean: f64,
    /// 95 % quantile (m, linear interpolation).
    pub q95: f64,
    /// Largest (m).
    pub max: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InMm {
    count: usize,
    position_mean_mm: f64,
    position_q95_mm: f64,
    position_max_mm: f64,
}

impl From<PositionErrors> for InMm {
    fn from(e: PositionErrors) -> Self {
        Self {
            count: e.count,
            position_mean_mm: e.mean * 1e3,
            position_q95_mm: e.q95 * 1e3,
            position_max_mm: e.max * 1e3,
        }
    }
}

impl From<InMm> for PositionErrors {
    fn from(r: InMm) -> Self {
        Self {
            count: r.count,
            mean: r.position_mean_mm / 1e3,
            q95: r.position_q95_mm / 1e3,
            max: r.position_max_mm / 1e3,
        }
    }
}

impl PositionErrors {
    /// Statistics of per-sample distances (m); at least one, all finite (the position half of
    /// [`ErrorStats::from_errors`]).
    pub fn from_errors(errors: &[f64]) -> Result<Self> {
        if let Some(&bad) = errors.iter().find(|e| !e.is_finite()) {
            return Err(CoreError::NonFinite {
                what: "position error".into(),
                value: bad,
            });
        }
        let s = ErrorStats::from_errors(errors, &vec![0.0; errors.len()])?;
        Ok(Self {
            count: s.count,
            mean: s.position_mean,
            q95: s.position_q95,
            max: s.position_max,
        })
    }

    /// Per-sample position errors of `model` on `data` (the mean over reflectors for
    /// positions-only data; pose data: the end-effector origin against the measured
    /// translation), and their statistics. The data's reflector count must match the model's.
    pub fn of<M: PoseModel>(
        model: &Decomposed<M>,
        data: &FreeObservations,
    ) -> Result<(Self, Vec<f64>)> {
        let expected = match model.observed() {
            Observed::Pose => 1,
            Observed::Positions { points } => points.len(),
        };
        let errors: Vec<f64> = match data.measured() {
            Measured::Poses(poses) => {
                data.joints()
                    .iter()
                    .zip(poses)
                    .enumerate()
                    .map(|(i, (q, t))| {
                        Ok((model.predict_position(q).map_err(|e| e.at_sample(i))?
                            - t.translation())
                        .norm())
                    })
                    .collect::<Result<_>>()?
            }
            Measured::Points { reflectors, points } => {
                if *reflectors != expected {
                    return Err(CoreError::InvalidParameter(format!(
                        "the data have {reflectors} reflectors per sample, the model {expected}"
                    )));
                }
                data.joints()
                    .iter()
                    .enumerate()
                    .map(|(i, q)| {
                        let p = model.predict_points(q).map_err(|e| e.at_sample(i))?;
                        let m = &points[i * reflectors..(i + 1) * reflectors];
                        Ok(p.iter().zip(m).map(|(a, b)| (a - b).norm()).sum::<f64>()
                            / *reflectors as f64)
                    })
                    .collect::<Result<_>>()?
            }
        };
        Ok((Self::from_errors(&errors)?, errors))
    }
}

/// Pose errors (position and orientation) of `model` on pose data: refused for
/// positions-only data, and for a model whose orientation the training data did not determine
/// ([`Observed::orientation_determined`]), so that an unlearned rotation is never reported.
pub fn pose_errors<M: PoseModel>(
    model: &Decomposed<M>,
    data: &FreeObservations,
) -> Result<ErrorStats> {
    let Measured::Poses(poses) = data.measured() else {
        return Err(CoreError::InvalidParameter(
            "orientation errors need measured poses; these data are positions only".into(),
        ));
    };
    if let Some(what) = model.observed().undetermined() {
        return Err(CoreError::InvalidParameter(format!(
            "this model was learned from positions only and does not know {what}; evaluate its \
             positions"
        )));
    }
    let predicted = model.predict_batch(data.joints())?;
    ErrorStats::from_poses(&predicted, poses)
}
