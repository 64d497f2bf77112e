//! Evaluation: seeded uniform test sets and error statistics of a model against the truth.

use kinedec_lie::Se3;
use kinedec_robot::Robot;
use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::blocks::check_ranges;
use crate::learn::uniform_in;
use crate::memory::{describe_count, vecs_bytes};
use crate::model::PoseModel;
use crate::{CoreError, Decomposed, MemoryBudget, Result};

/// `count` joint vectors drawn uniformly inside `ranges` (finite) from `rng`, refused with
/// [`CoreError::TooLarge`] before allocating when they would not fit in the memory the machine
/// has available ([`MemoryBudget::available`]; see [`uniform_configs_within`]).
pub fn uniform_configs(
    ranges: &[(f64, f64)],
    count: usize,
    rng: &mut dyn Rng,
) -> Result<Vec<Vec<f64>>> {
    uniform_configs_within(ranges, count, &MemoryBudget::available(), rng)
}

/// [`uniform_configs`] with an explicit memory budget.
///
/// ```
/// use kinedec_core::{MemoryBudget, seeded_rng, uniform_configs_within};
/// let ranges = [(-1.0, 1.0); 6];
/// let e = uniform_configs_within(&ranges, 100_000_000_000, &MemoryBudget::new(1 << 30),
///     &mut seeded_rng(1)).unwrap_err();
/// assert!(e.to_string().contains("1.0e11 random joint vectors needs 7.2e12 bytes"), "{e}");
/// ```
pub fn uniform_configs_within(
    ranges: &[(f64, f64)],
    count: usize,
    budget: &MemoryBudget,
    rng: &mut dyn Rng,
) -> Result<Vec<Vec<f64>>> {
    check_ranges(ranges)?;
    budget.check(
        &format!("{} random joint vectors", describe_count(count as u128)),
        vecs_bytes(count as u128, ranges.len() as u128),
    )?;
    Ok((0..count).map(|_| uniform_in(ranges, rng)).collect())
}

/// Error statistics of predicted poses against true ones: the one statistics type of the
/// workspace (the command line's `eval`/`adapt` output and the experiment result files).
///
/// The fields are SI (metres, radians). The serde form is for people, in millimetres and
/// degrees: `count`, `position_mean_mm`, `position_std_mm`, `position_q95_mm`,
/// `position_max_mm`, `orientation_mean_deg`, `orientation_q95_deg`, `orientation_max_deg`;
/// reading it back converts to SI again (equal up to rounding of the unit conversion).
///
/// ```
/// use kinedec_core::ErrorStats;
/// let s = ErrorStats::from_errors(&[0.001, 0.003], &[0.0, 0.02]).unwrap();
/// assert!((s.position_mean_mm() - 2.0).abs() < 1e-12);
/// let json = serde_json::to_value(s).unwrap();
/// assert_eq!(json["count"], 2);
/// assert!((json["position_max_mm"].as_f64().unwrap() - 3.0).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(into = "InMmDeg", from = "InMmDeg")]
pub struct ErrorStats {
    /// Number of test configurations.
    pub count: usize,
    /// Mean position error (m) — the paper's "precision".
    pub position_mean: f64,
    /// Standard deviation of the position error (m, population).
    pub position_std: f64,
    /// 95 % quantile of the position error (m, linear interpolation).
    pub position_q95: f64,
    /// Largest position error (m).
    pub position_max: f64,
    /// Mean orientation error (rad, geodesic angle).
    pub orientation_mean: f64,
    /// 95 % quantile of the orientation error (rad).
    pub orientation_q95: f64,
    /// Largest orientation error (rad).
    pub orientation_max: f64,
}

/// The serde form of [`ErrorStats`]: millimetres and degrees.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct InMmDeg {
    count: usize,
    position_mean_mm: f64,
    position_std_mm: f64,
    position_q95_mm: f64,
    position_max_mm: f64,
    orientation_mean_deg: f64,
    orientation_q95_deg: f64,
    orientation_max_deg: f64,
}

impl From<ErrorStats> for InMmDeg {
    fn from(s: ErrorStats) -> Self {
        Self {
            count: s.count,
            position_mean_mm: s.position_mean_mm(),
            position_std_mm: s.position_std_mm(),
            position_q95_mm: s.position_q95_mm(),
            position_max_mm: s.position_max_mm(),
            orientation_mean_deg: s.orientation_mean_deg(),
            orientation_q95_deg: s.orientation_q95_deg(),
            orientation_max_deg: s.orientation_max_deg(),
        }
    }
}

impl From<InMmDeg> for ErrorStats {
    fn from(r: InMmDeg) -> Self {
        Self {
            count: r.count,
            position_mean: r.position_mean_mm / 1e3,
            position_std: r.position_std_mm / 1e3,
            position_q95: r.position_q95_mm / 1e3,
            position_max: r.position_max_mm / 1e3,
            orientation_mean: r.orientation_mean_deg.to_radians(),
            orientation_q95: r.orientation_q95_deg.to_radians(),
            orientation_max: r.orientation_max_deg.to_radians(),
        }
    }
}

/// The `p`-quantile of sorted values with linear interpolation (numpy's default); NaN for no
/// values or a NaN `p`, the nearest end for `p` outside `[0, 1]`.
///
/// ```
/// assert_eq!(kinedec_core::quantile(&[1.0, 2.0, 3.0, 4.0, 10.0], 0.5), 3.0);
/// assert!((kinedec_core::quantile(&[1.0, 2.0, 3.0, 4.0, 10.0], 0.95) - 8.8).abs() < 1e-12);
/// ```
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() || p.is_nan() {
        return f64::NAN;
    }
    // `p` outside [0, 1] is the nearest end (never an index out of bounds).
    let pos = p.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    let w = pos - lo as f64;
    sorted[lo] * (1.0 - w) + sorted[hi] * w
}

impl ErrorStats {
    /// Statistics of per-sample position (m) and orientation (rad) errors.
    pub fn from_errors(position: &[f64], orientation: &[f64]) -> Result<Self> {
        if position.is_empty() || position.len() != orientation.len() {
            return Err(CoreError::InvalidParameter(format!(
                "need the same, non-zero number of position and orientation errors (got {} and {})",
                position.len(),
                orientation.len()
            )));
        }
        let n = position.len() as f64;
        let mean = position.iter().sum::<f64>() / n;
        let var = position.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / n;
        let mut p = position.to_vec();
        p.sort_by(f64::total_cmp);
        let mut o = orientation.to_vec();
        o.sort_by(f64::total_cmp);
        Ok(Self {
            count: position.len(),
            position_mean: mean,
            position_std: var.sqrt(),
            position_q95: quantile(&p, 0.95),
            position_max: p[p.len() - 1],
            orientation_mean: o.iter().sum::<f64>() / n,
            orientation_q95: quantile(&o, 0.95),
            orientation_max: o[o.len() - 1],
        })
    }

    /// Statistics of `predicted[i]` against `truth[i]`.
    pub fn from_poses(predicted: &[Se3], truth: &[Se3]) -> Result<Self> {
        if predicted.len() != truth.len() {
            return Err(CoreError::WrongLength {
                what: "predicted poses".into(),
                got: predicted.len(),
                expected: truth.len(),
            });
        }
        let (p, o): (Vec<f64>, Vec<f64>) = predicted
            .iter()
            .zip(truth)
            .map(|(a, b)| (a.translation_distance(b), a.rotation_angle(b)))
            .unzip();
        Self::from_errors(&p, &o)
    }

    /// Mean position error in millimetres.
    pub fn position_mean_mm(&self) -> f64 {
        self.position_mean * 1e3
    }
    /// Standard deviation of the position error in millimetres.
    pub fn position_std_mm(&self) -> f64 {
        self.position_std * 1e3
    }
    /// 95 % quantile of the position error in millimetres.
    pub fn position_q95_mm(&self) -> f64 {
        self.position_q95 * 1e3
    }
    /// Largest position error in millimetres.
    pub fn position_max_mm(&self) -> f64 {
        self.position_max * 1e3
    }
    /// Mean orientation error in degrees.
    pub fn orientation_mean_deg(&self) -> f64 {
        self.orientation_mean.to_degrees()
    }
    /// 95 % quantile of the orientation error in degrees.
    pub fn orientation_q95_deg(&self) -> f64 {
        self.orientation_q95.to_degrees()
    }
    /// Largest orientation error in degrees.
    pub fn orientation_max_deg(&self) -> f64 {
        self.orientation_max.to_degrees()
    }
}

/// Errors of `model` against any ground truth function on `configs` (evaluated in parallel).
pub fn evaluate<M, F>(model: &Decomposed<M>, truth: F, configs: &[Vec<f64>]) -> Result<ErrorStats>
where
    M: PoseModel,
    F: Fn(&[f64]) -> Result<Se3> + Sync,
{
    let predicted = model.predict_batch(configs)?;
    let truth: Vec<Se3> = configs
        .par_iter()
        .enumerate()
        .map(|(i, q)| truth(q).map_err(|e| e.at_sample(i)))
        .collect::<Result<_>>()?;
    ErrorStats::from_poses(&predicted, &truth)
}

/// Errors of `model` against a robot's observed poses on `configs` (the test movements count on
/// the robot's movement counter but not as training samples).
pub fn evaluate_robot<M: PoseModel, R: Robot + ?Sized>(
    model: &Decomposed<M>,
    robot: &mut R,
    configs: &[Vec<f64>],
) -> Result<ErrorStats> {
    let truth: Vec<Se3> = configs
        .iter()
        .enumerate()
        .map(|(i, q)| {
            robot
                .move_and_observe(q)
                .map_err(|e| CoreError::from(e).at_sample(i))
        })
        .collect::<Result<_>>()?;
    let predicted = model.predict_batch(configs)?;
    ErrorStats::from_poses(&predicted, &truth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_match_hand_computed_values() {
        let s = ErrorStats::from_errors(&[0.001, 0.002, 0.003, 0.004, 0.010], &[0.0; 5]).unwrap();
        assert!((s.position_mean - 0.004).abs() < 1e-15);
        let var: f64 = [9.0, 4.0, 1.0, 0.0, 36.0].iter().sum::<f64>() / 5.0 * 1e-6;
        assert!((s.position_std - var.sqrt()).abs() < 1e-15);
        // numpy.quantile([1,2,3,4,10], 0.95) = 8.8
        assert!((s.position_q95_mm() - 8.8).abs() < 1e-12);
        assert!((s.position_max_mm() - 10.0).abs() < 1e-12);
        assert!(ErrorStats::from_errors(&[], &[]).is_err());
    }

    #[test]
    fn serialises_in_millimetres_and_degrees_and_reads_back() {
        let s = ErrorStats::from_errors(&[0.001, 0.002, 0.004], &[0.01, 0.02, 0.03]).unwrap();
        let json = serde_json::to_value(s).unwrap();
        let mut keys: Vec<&str> = json
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        keys.sort_unstable();
        assert_eq!(
            keys,
            [
                "count",
                "orientation_max_deg",
                "orientation_mean_deg",
                "orientation_q95_deg",
                "position_max_mm",
                "position_mean_mm",
                "position_q95_mm",
                "position_std_mm"
            ]
        );
        assert_eq!(json["position_max_mm"].as_f64(), Some(s.position_max * 1e3));
        assert_eq!(
            json["orientation_mean_deg"].as_f64(),
            Some(s.orientation_mean.to_degrees())
        );
        let back: ErrorStats = serde_json::from_value(json).unwrap();
        assert_eq!(back.count, 3);
        for (a, b) in [
            (back.position_mean, s.position_mean),
            (back.position_std, s.position_std),
            (back.position_q95, s.position_q95),
            (back.orientation_max, s.orientation_max),
        ] {
            assert!((a - b).abs() <= 1e-15 * b.abs(), "{a} against {b}");
        }
        let typo = r#"{"count": 1, "position_mean": 0.1}"#;
        assert!(serde_json::from_str::<ErrorStats>(typo).is_err());
    }
}
