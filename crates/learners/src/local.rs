//! The local PSOM adapter: [`LocalPsomSpec`] / [`LocalPsomModel`], a PSOM grid trained like
//! [`PsomSpec`] (same nodes, same movements) but evaluated on an `m`-per-axis window of the
//! nodes around the point (L-PSOM, docs/THEORY.md §5).
//!
//! Why a learner of its own: at equal samples the full PSOM interpolates through every node of
//! an axis, a polynomial of degree `q − 1`; the local PSOM uses only the `m` nearest, a
//! piecewise polynomial of degree `m − 1` whose cost `m^k · 12` per evaluation no longer grows
//! with `q`. Which is more precise for a given robot is what the studies measure. The window is
//! part of the model, so it travels with it; an even `m` keeps the map continuous (see
//! `kinedec_psom::Psom::eval_local`).

use kinedec_core::{LearnerSpec, PoseModel, RawJacobian, Result, TrainingSize, check_input};
use kinedec_lie::Vec12;
use kinedec_psom::{Psom, Workspace};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::error::psom_err;
use crate::{LearnerError, PsomSpec};

/// Hyper-parameters of a local PSOM block learner: the grid and its training (a [`PsomSpec`])
/// and the window, nodes per axis used at each evaluation.
///
/// ```
/// use kinedec_learners::{LocalPsomSpec, PsomSpec};
/// let spec = LocalPsomSpec::new(PsomSpec::equidistant(8), 4)?;
/// assert_eq!(spec.window, 4);
/// assert!(LocalPsomSpec::new(PsomSpec::equidistant(8), 0).is_err());
/// # Ok::<(), kinedec_core::CoreError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct LocalPsomSpec {
    /// The grid and how it is trained.
    pub grid: PsomSpec,
    /// Nodes per axis of the evaluation window (`m ≥ 1`; even for a continuous map).
    pub window: usize,
}

impl LocalPsomSpec {
    /// A local PSOM on `grid` with an `window`-per-axis window; a zero window is refused.
    pub fn new(grid: PsomSpec, window: usize) -> Result<Self> {
        if window == 0 {
            return Err(LearnerError::InvalidSpec(
                "local PSOM window 0: give at least 1 node per axis (an even count keeps the \
                 map continuous)"
                    .into(),
            )
            .into());
        }
        Ok(Self { grid, window })
    }
}

impl LearnerSpec for LocalPsomSpec {
    type Model = LocalPsomModel;

    /// The grid's own training size: the window changes only the evaluation.
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        Ok(self.grid.training_size(ranges)?.map(|mut t| {
            t.what = format!("local {} (window {})", t.what, self.window);
            t
        }))
    }

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        self.grid.training_inputs(ranges, rng)
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<LocalPsomModel> {
        let fitted = self.grid.fit(ranges, inputs, targets, rng)?;
        LocalPsomModel::new(fitted.psom, self.window)
    }
}

/// A fitted PSOM with 12 outputs evaluated on a window of `window` nodes per axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LocalPsomModel {
    /// The map (all its nodes).
    pub psom: Psom,
    /// Nodes per axis of the evaluation window.
    pub window: usize,
}

impl LocalPsomModel {
    /// Wraps a PSOM with 12 outputs; a zero window is refused.
    pub fn new(psom: Psom, window: usize) -> Result<Self> {
        if psom.outputs() != 12 || window == 0 {
            return Err(LearnerError::InvalidSpec(format!(
                "a local pose PSOM needs 12 outputs and a window of at least 1 (got {} outputs, \
                 window {window})",
                psom.outputs()
            ))
            .into());
        }
        Ok(Self { psom, window })
    }
}

impl PoseModel for LocalPsomModel {
    fn dof(&self) -> usize {
        self.psom.dims()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.dof())?;
        let mut out = [0.0; 12];
        self.psom
            .eval_local_with(&mut Workspace::new(), q, self.window, &mut out)
            .map_err(psom_err)?;
        Ok(out)
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.dof())?;
        let mut value = [0.0; 12];
        let mut jacobian = vec![0.0; 12 * self.dof()];
        self.psom
            .jacobian_local(q, self.window, &mut value, &mut jacobian)
            .map_err(psom_err)?;
        RawJacobian::from_row_major(value, &jacobian)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use kinedec_lie::{Se3, Vector3};
    use rand::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// A smooth two-joint pose: `Rz(a)·Tx(0.3)·Rx(b)·Tz(0.2)`.
    fn truth(q: &[f64]) -> Vec12 {
        (Se3::from_rotation_z(q[0])
            * Se3::from_translation(Vector3::new(0.3, 0.0, 0.0))
            * Se3::from_rotation_x(q[1])
            * Se3::from_translation(Vector3::new(0.0, 0.0, 0.2)))
        .to_vec12()
    }

    const RANGES: [(f64, f64); 2] = [(-0.8, 0.8), (-0.8, 0.8)];

    fn fitted(q: usize, window: usize) -> LocalPsomModel {
        let spec = LocalPsomSpec::new(PsomSpec::equidistant(q), window).expect("spec");
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let inputs = spec.training_inputs(&RANGES, &mut rng).expect("inputs");
        assert_eq!(inputs.len(), q * q, "the full grid's movements");
        let targets: Vec<Vec12> = inputs.iter().map(|x| truth(x)).collect();
        spec.fit(&RANGES, &inputs, &targets, &mut rng).expect("fit")
    }

    fn max_error(m: &LocalPsomModel, q: &[f64]) -> f64 {
        let (p, t) = (m.predict_raw(q).expect("predict"), truth(q));
        p.iter()
            .zip(&t)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    }

    #[test]
    fn a_window_covering_the_grid_is_the_full_psom() {
        let local = fitted(5, 6);
        let full = crate::PsomModel::new(local.psom.clone()).expect("full");
        for q in [[0.1, -0.3], [-0.8, 0.8], [0.55, 0.05]] {
            let (a, b) = (
                local.predict_raw(&q).unwrap(),
                full.predict_raw(&q).unwrap(),
            );
            assert!(a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-12));
        }
    }

    #[test]
    fn a_small_window_interpolates_the_nodes_and_is_close_between_them() {
        let m = fitted(9, 4);
        // At a node: the observation itself.
        assert!(max_error(&m, &[0.0, 0.2]) < 1e-12);
        // Between nodes (spacing 0.2): a cubic through the 4 nearest, error of order h⁴.
        let worst = [[0.05, -0.33], [0.71, 0.13], [-0.52, 0.77]]
            .iter()
            .map(|q| max_error(&m, q))
            .fold(0.0, f64::max);
        assert!(worst < 2e-4, "{worst}");
        // A window of 2 is bilinear: coarser than the cubic window, yet a fair interpolant.
        let linear = max_error(&fitted(9, 2), &[0.05, -0.33]);
        assert!(
            linear > max_error(&m, &[0.05, -0.33]) && linear < 2e-2,
            "{linear}"
        );
    }

    #[test]
    fn the_jacobian_is_the_derivative_of_the_prediction() {
        let m = fitted(9, 4);
        let q = [0.13, -0.41];
        let j = m.jacobian_raw(&q).expect("jacobian");
        let h = 1e-6;
        for c in 0..2 {
            let (mut up, mut down) = (q, q);
            up[c] += h;
            down[c] -= h;
            let (a, b) = (m.predict_raw(&up).unwrap(), m.predict_raw(&down).unwrap());
            for r in 0..12 {
                let fd = (a[r] - b[r]) / (2.0 * h);
                assert!((fd - j.get(r, c)).abs() < 1e-6, "({r}, {c}): {fd}");
            }
        }
    }

    #[test]
    fn bad_windows_and_inputs_are_errors() {
        let m = fitted(3, 2);
        assert!(LocalPsomModel::new(m.psom.clone(), 0).is_err());
        assert!(m.predict_raw(&[0.0]).is_err());
        assert!(m.predict_raw(&[f64::NAN, 0.0]).is_err());
    }
}
