//! Error statistics of a model on a test set, in the units people read (mm, degrees).

use serde::{Deserialize, Serialize};

/// Position and orientation error statistics over a test set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// Mean end-effector position error, mm (the paper's "precision").
    pub mean_mm: f64,
    /// Standard deviation of the position error, mm.
    pub std_mm: f64,
    /// 95 % quantile of the position error, mm.
    pub p95_mm: f64,
    /// Largest position error, mm.
    pub max_mm: f64,
    /// Mean orientation error (geodesic angle), degrees.
    pub mean_deg: f64,
    /// 95 % quantile of the orientation error, degrees.
    pub p95_deg: f64,
    /// Largest orientation error, degrees (absent from result files written before it existed).
    #[serde(default)]
    pub max_deg: f64,
}

/// Mean and (population) standard deviation.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    if xs.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    (mean, var.sqrt())
}

impl ErrorStats {
    /// The decomposition core's statistics (SI units) in mm and degrees.
    pub fn from_core(s: &kinedec_core::ErrorStats) -> Self {
        Self {
            mean_mm: s.position_mean * 1e3,
            std_mm: s.position_std * 1e3,
            p95_mm: s.position_q95 * 1e3,
            max_mm: s.position_max * 1e3,
            mean_deg: s.orientation_mean.to_degrees(),
            p95_deg: s.orientation_q95.to_degrees(),
            max_deg: s.orientation_max.to_degrees(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_and_population_std() {
        assert_eq!(mean_std(&[1.0, 3.0]), (2.0, 1.0));
        assert_eq!(mean_std(&[5.0]), (5.0, 0.0));
        let (m, s) = mean_std(&[]);
        assert!(m.is_nan() && s.is_nan());
    }
}
