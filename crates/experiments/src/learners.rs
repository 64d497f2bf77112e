//! The learners the harness plugs into the core: grid learners (PSOM, C-PSOM, trigonometric)
//! and Gaussian mixtures.
//!
//! A private adapter of `kinedec-psom` to the core's learner seam, written while
//! `kinedec-learners` was still empty.

use kinedec_core::{CoreError, LearnerSpec, PoseModel, RawJacobian, check_input};
use kinedec_lie::Vec12;
use kinedec_psom::{Axis, Grid as PsomGrid, Psom};
use rand::Rng;

use crate::Error;
use crate::config::{EmSettings, GridBasis};
use crate::gmm_study::{GmmMaker, Inputs};
use crate::grid::Grid;
use crate::offline::SpecMaker;

fn core_err(e: impl std::fmt::Display) -> CoreError {
    CoreError::InvalidParameter(e.to_string())
}

/// A grid learner's hyper-parameters: basis and node counts per input.
#[derive(Debug, Clone, PartialEq)]
pub struct GridLearner {
    basis: GridBasis,
    nodes: Vec<usize>,
}

impl GridLearner {
    fn grid(&self, ranges: &[(f64, f64)]) -> Result<PsomGrid, CoreError> {
        if ranges.len() != self.nodes.len() {
            return Err(CoreError::WrongLength {
                what: "grid learner ranges".into(),
                got: ranges.len(),
                expected: self.nodes.len(),
            });
        }
        let axes = ranges
            .iter()
            .zip(&self.nodes)
            .map(|(&(lo, hi), &q)| match self.basis {
                GridBasis::Equidistant => Axis::equidistant(lo, hi, q),
                GridBasis::Chebyshev => Axis::chebyshev(lo, hi, q),
                GridBasis::Trigonometric => Axis::trigonometric(lo, hi, q),
            })
            .collect();
        PsomGrid::new(axes).map_err(core_err)
    }
}

/// A fitted grid learner: a PSOM with 12 outputs.
#[derive(Debug, Clone)]
pub struct GridModel(Psom);

impl LearnerSpec for GridLearner {
    type Model = GridModel;

    fn training_inputs(
        &self,
        ranges: &[(f64, f64)],
        _rng: &mut dyn Rng,
    ) -> kinedec_core::Result<Vec<Vec<f64>>> {
        Ok(self.grid(ranges)?.nodes().collect())
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> kinedec_core::Result<GridModel> {
        let grid = self.grid(ranges)?;
        if inputs.len() != grid.len() || targets.len() != grid.len() {
            return Err(CoreError::WrongLength {
                what: "grid learner targets".into(),
                got: targets.len(),
                expected: grid.len(),
            });
        }
        let values: Vec<f64> = targets.iter().flatten().copied().collect();
        Psom::from_values(grid, 12, values)
            .map(GridModel)
            .map_err(core_err)
    }
}

impl PoseModel for GridModel {
    fn dof(&self) -> usize {
        self.0.dims()
    }

    fn predict_raw(&self, q: &[f64]) -> kinedec_core::Result<Vec12> {
        check_input(q, self.dof())?;
        let mut out = [0.0; 12];
        self.0.eval(q, &mut out).map_err(core_err)?;
        Ok(out)
    }

    fn jacobian_raw(&self, q: &[f64]) -> kinedec_core::Result<RawJacobian> {
        check_input(q, self.dof())?;
        let mut value = [0.0; 12];
        let mut jacobian = vec![0.0; 12 * self.dof()];
        self.0
            .jacobian(q, &mut value, &mut jacobian)
            .map_err(core_err)?;
        Ok(RawJacobian { value, jacobian })
    }

    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> kinedec_core::Result<Vec<Vec12>> {
        for q in qs {
            check_input(q, self.dof())?;
        }
        let flat: Vec<f64> = qs.iter().flatten().copied().collect();
        let mut out = vec![0.0; 12 * qs.len()];
        self.0.eval_batch(&flat, &mut out).map_err(core_err)?;
        Ok(out
            .chunks_exact(12)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> kinedec_core::Result<()> {
        check_input(q, self.dof())?;
        self.0.update_nlms(q, target, rate).map_err(core_err)
    }
}

/// Makes grid learners for the harness.
#[derive(Debug, Clone, Copy, Default)]
pub struct GridSpecs;

impl SpecMaker for GridSpecs {
    type Spec = GridLearner;
    fn grid(&self, _id: &str, basis: GridBasis, grid: &Grid) -> Result<GridLearner, Error> {
        Ok(GridLearner {
            basis,
            nodes: grid.nodes().to_vec(),
        })
    }
}

/// Makes Gaussian-mixture learners for the harness.
#[derive(Debug, Clone, Copy, Default)]
pub struct GmmSpecs;

impl GmmMaker for GmmSpecs {
    type Spec = GridLearner;
    fn gmm(
        &self,
        id: &str,
        _inputs: &Inputs,
        _components: usize,
        _em: &EmSettings,
    ) -> Result<GridLearner, Error> {
        Err(Error::Learning {
            id: id.to_owned(),
            reason: "GMM learners are not wired in yet".into(),
        })
    }
}
