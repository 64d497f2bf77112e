//! [`AnySpec`] / [`AnyModel`]: one serialisable type over all learners, so the command line can
//! save and load `Decomposed<AnyModel>` without generics.

use kinedec_core::{Gauged, LearnerSpec, PoseModel, RawJacobian, Result, TrainingSize};
use kinedec_lie::Vec12;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{FourierModel, GmmModel, GmmSpec, PsomModel, PsomSpec};

/// Any learner's hyper-parameters, tagged by `kind` in JSON.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum AnySpec {
    /// A PSOM (any axis kinds).
    Psom(PsomSpec),
    /// A GMM with GMR.
    Gmm(GmmSpec),
}

/// Any fitted learner, tagged by `kind` in JSON (`"psom"`, `"gmm"`, `"fourier"` or `"gauged"`).
///
/// `"gauged"` is a sub-model re-expressed by constant poses ([`Gauged`]), what
/// [`kinedec_core::Decomposed::with_reference`] and [`kinedec_core::Decomposed::gauge`] return;
/// converting it back with `map_models(AnyModel::from)` keeps such a model saveable as one
/// `Decomposed<AnyModel>` file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum AnyModel {
    /// A PSOM.
    Psom(PsomModel),
    /// A GMM (boxed: its conditional is large).
    Gmm(Box<GmmModel>),
    /// A Fourier block of a free-observation fit ([`FourierModel`]).
    Fourier(FourierModel),
    /// A sub-model with gauge constants on both sides (a change of reference).
    Gauged(Box<Gauged<AnyModel>>),
}

impl AnyModel {
    /// The learner kind (`"psom"`, `"gmm"`).
    pub fn kind(&self) -> &'static str {
        match self {
            AnyModel::Psom(_) => "psom",
            AnyModel::Gmm(_) => "gmm",
            AnyModel::Fourier(_) => "fourier",
            AnyModel::Gauged(_) => "gauged",
        }
    }
}

impl From<PsomModel> for AnyModel {
    fn from(m: PsomModel) -> Self {
        AnyModel::Psom(m)
    }
}

impl From<GmmModel> for AnyModel {
    fn from(m: GmmModel) -> Self {
        AnyModel::Gmm(Box::new(m))
    }
}

impl From<FourierModel> for AnyModel {
    fn from(m: FourierModel) -> Self {
        AnyModel::Fourier(m)
    }
}

impl From<Gauged<AnyModel>> for AnyModel {
    fn from(m: Gauged<AnyModel>) -> Self {
        AnyModel::Gauged(Box::new(m))
    }
}

impl From<PsomSpec> for AnySpec {
    fn from(s: PsomSpec) -> Self {
        AnySpec::Psom(s)
    }
}

impl From<GmmSpec> for AnySpec {
    fn from(s: GmmSpec) -> Self {
        AnySpec::Gmm(s)
    }
}

impl PoseModel for AnyModel {
    fn dof(&self) -> usize {
        match self {
            AnyModel::Psom(m) => m.dof(),
            AnyModel::Gmm(m) => m.dof(),
            AnyModel::Fourier(m) => m.dof(),
            AnyModel::Gauged(m) => m.dof(),
        }
    }
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        match self {
            AnyModel::Psom(m) => m.predict_raw(q),
            AnyModel::Gmm(m) => m.predict_raw(q),
            AnyModel::Fourier(m) => m.predict_raw(q),
            AnyModel::Gauged(m) => m.predict_raw(q),
        }
    }
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        match self {
            AnyModel::Psom(m) => m.jacobian_raw(q),
            AnyModel::Gmm(m) => m.jacobian_raw(q),
            AnyModel::Fourier(m) => m.jacobian_raw(q),
            AnyModel::Gauged(m) => m.jacobian_raw(q),
        }
    }
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        match self {
            AnyModel::Psom(m) => m.jacobian_raw_into(q, value, jacobian),
            AnyModel::Gmm(m) => m.jacobian_raw_into(q, value, jacobian),
            AnyModel::Fourier(m) => m.jacobian_raw_into(q, value, jacobian),
            AnyModel::Gauged(m) => m.jacobian_raw_into(q, value, jacobian),
        }
    }
    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        match self {
            AnyModel::Psom(m) => m.predict_raw_batch(qs),
            AnyModel::Gmm(m) => m.predict_raw_batch(qs),
            AnyModel::Fourier(m) => m.predict_raw_batch(qs),
            AnyModel::Gauged(m) => m.predict_raw_batch(qs),
        }
    }
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        match self {
            AnyModel::Psom(m) => m.update(q, target, rate),
            AnyModel::Gmm(m) => m.update(q, target, rate),
            AnyModel::Fourier(m) => m.update(q, target, rate),
            AnyModel::Gauged(m) => m.update(q, target, rate),
        }
    }
    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        match self {
            AnyModel::Psom(m) => m.linear_basis(q),
            AnyModel::Gmm(m) => m.linear_basis(q),
            AnyModel::Fourier(m) => m.linear_basis(q),
            AnyModel::Gauged(m) => m.linear_basis(q),
        }
    }
    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        match self {
            AnyModel::Psom(m) => m.set_linear_weights(weights),
            AnyModel::Gmm(m) => m.set_linear_weights(weights),
            AnyModel::Fourier(m) => m.set_linear_weights(weights),
            AnyModel::Gauged(m) => m.set_linear_weights(weights),
        }
    }
}

impl LearnerSpec for AnySpec {
    type Model = AnyModel;

    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        match self {
            AnySpec::Psom(s) => s.training_size(ranges),
            AnySpec::Gmm(s) => s.training_size(ranges),
        }
    }

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        match self {
            AnySpec::Psom(s) => s.training_inputs(ranges, rng),
            AnySpec::Gmm(s) => s.training_inputs(ranges, rng),
        }
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<AnyModel> {
        Ok(match self {
            AnySpec::Psom(s) => s.fit(ranges, inputs, targets, rng)?.into(),
            AnySpec::Gmm(s) => AnyModel::Gmm(Box::new(s.fit(ranges, inputs, targets, rng)?)),
        })
    }
}
