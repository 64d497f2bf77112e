//! [`AnySpec`] / [`AnyModel`]: any registered learner's spec and fitted model behind one type,
//! so tools save and load `Decomposed<AnyModel>` without generics and without knowing which
//! learners exist. A learner's types enter by implementing [`LearnedModel`] (one constant, its
//! `kind` tag) and being registered ([`crate::register`]); nothing here names a learner.

use std::any::Any;
use std::fmt;

use kinedec_core::{LearnerSpec, PoseModel, RawJacobian, Result, TrainingSize};
use kinedec_lie::Vec12;
use rand::Rng;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::registry;

/// A fitted model that can stand in an [`AnyModel`]: a [`PoseModel`] with serde and the
/// `kind` tag its entries in model files carry (`"psom"`, `"gmm"`, `"local-psom"`, ...).
///
/// The tag is written in front of the model's own fields (`{"kind": "psom", ...}`), so the
/// model's `Serialize` must produce a map or a struct with named fields.
pub trait LearnedModel:
    PoseModel + Serialize + serde::de::DeserializeOwned + Clone + fmt::Debug + 'static
{
    /// The `kind` tag of this model in files, unique among registered learners.
    const KIND: &'static str;
}

/// The object-safe face of a [`LearnedModel`] inside an [`AnyModel`].
trait DynModel: PoseModel + erased_serde::Serialize + fmt::Debug {
    fn kind(&self) -> &'static str;
    fn clone_box(&self) -> Box<dyn DynModel>;
    fn as_any(&self) -> &dyn Any;
}

impl<M: LearnedModel> DynModel for M {
    fn kind(&self) -> &'static str {
        M::KIND
    }
    fn clone_box(&self) -> Box<dyn DynModel> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
}

erased_serde::serialize_trait_object!(DynModel);

/// Any registered learner's fitted model, tagged by `kind` in JSON (`"psom"`, `"gmm"`,
/// `"local-psom"`, `"gauged"`, and whatever crates above register, e.g. `"calib"`).
///
/// `"gauged"` is a sub-model re-expressed by constant poses ([`kinedec_core::Gauged`]), what
/// [`kinedec_core::Decomposed::with_reference`] and [`kinedec_core::Decomposed::gauge`] return;
/// converting it back with `map_models(AnyModel::from)` keeps such a model saveable as one
/// `Decomposed<AnyModel>` file.
///
/// Reading one looks its `kind` up among the registered learners ([`crate::registered`]); an
/// unknown kind is an error naming the known ones.
pub struct AnyModel(Box<dyn DynModel>);

impl AnyModel {
    /// Wraps a fitted model.
    pub fn new<M: LearnedModel>(model: M) -> Self {
        AnyModel(Box::new(model))
    }

    /// The learner kind (`"psom"`, `"gmm"`, `"gauged"`, ...).
    pub fn kind(&self) -> &'static str {
        self.0.kind()
    }

    /// The model as its concrete type, if it is one.
    pub fn downcast_ref<M: LearnedModel>(&self) -> Option<&M> {
        self.0.as_any().downcast_ref()
    }
}

impl Clone for AnyModel {
    fn clone(&self) -> Self {
        AnyModel(self.0.clone_box())
    }
}

impl fmt::Debug for AnyModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<M: LearnedModel> From<M> for AnyModel {
    fn from(m: M) -> Self {
        AnyModel::new(m)
    }
}

/// `{"kind": KIND, ...the value's own fields}`.
#[derive(Serialize)]
struct Tagged<'a, T: ?Sized + Serialize> {
    kind: &'static str,
    #[serde(flatten)]
    value: &'a T,
}

impl Serialize for AnyModel {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        Tagged {
            kind: self.kind(),
            value: &*self.0,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for AnyModel {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let (registration, value) = registry::tagged::<D>(deserializer)?;
        (registration.load_model)(value).map_err(serde::de::Error::custom)
    }
}

impl PoseModel for AnyModel {
    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        self.0.predict_raw(q)
    }
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        self.0.jacobian_raw(q)
    }
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        self.0.jacobian_raw_into(q, value, jacobian)
    }
    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        self.0.predict_raw_batch(qs)
    }
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        self.0.update(q, target, rate)
    }
    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        self.0.linear_basis(q)
    }
    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        self.0.set_linear_weights(weights)
    }
}

/// The object-safe face of a learner spec inside an [`AnySpec`].
trait DynSpec: erased_serde::Serialize + fmt::Debug + Send + Sync {
    fn kind(&self) -> &'static str;
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>>;
    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>>;
    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<AnyModel>;
    fn clone_box(&self) -> Box<dyn DynSpec>;
    fn as_any(&self) -> &dyn Any;
    fn eq_dyn(&self, other: &dyn DynSpec) -> bool;
}

impl<S> DynSpec for S
where
    S: LearnerSpec + Serialize + Clone + PartialEq + fmt::Debug + 'static,
    S::Model: LearnedModel,
{
    fn kind(&self) -> &'static str {
        <S::Model as LearnedModel>::KIND
    }
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        LearnerSpec::training_size(self, ranges)
    }
    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        LearnerSpec::training_inputs(self, ranges, rng)
    }
    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<AnyModel> {
        Ok(AnyModel::new(LearnerSpec::fit(
            self, ranges, inputs, targets, rng,
        )?))
    }
    fn clone_box(&self) -> Box<dyn DynSpec> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn eq_dyn(&self, other: &dyn DynSpec) -> bool {
        other.as_any().downcast_ref::<S>() == Some(self)
    }
}

erased_serde::serialize_trait_object!(DynSpec);

/// Any registered learner's hyper-parameters, tagged by the `kind` of the model they fit
/// (`{"kind": "psom", ...}`); fits an [`AnyModel`].
pub struct AnySpec(Box<dyn DynSpec>);

impl AnySpec {
    /// Wraps a spec whose model is a [`LearnedModel`].
    pub fn new<S>(spec: S) -> Self
    where
        S: LearnerSpec + Serialize + Clone + PartialEq + fmt::Debug + 'static,
        S::Model: LearnedModel,
    {
        AnySpec(Box::new(spec))
    }

    /// The kind of model this spec fits.
    pub fn kind(&self) -> &'static str {
        self.0.kind()
    }

    /// The spec as its concrete type, if it is one.
    pub fn downcast_ref<S: 'static>(&self) -> Option<&S> {
        self.0.as_any().downcast_ref()
    }
}

impl Clone for AnySpec {
    fn clone(&self) -> Self {
        AnySpec(self.0.clone_box())
    }
}

impl fmt::Debug for AnySpec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl PartialEq for AnySpec {
    fn eq(&self, other: &Self) -> bool {
        self.0.eq_dyn(&*other.0)
    }
}

impl<S> From<S> for AnySpec
where
    S: LearnerSpec + Serialize + Clone + PartialEq + fmt::Debug + 'static,
    S::Model: LearnedModel,
{
    fn from(spec: S) -> Self {
        AnySpec::new(spec)
    }
}

impl Serialize for AnySpec {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        Tagged {
            kind: self.kind(),
            value: &*self.0,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for AnySpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> std::result::Result<Self, D::Error> {
        let (registration, value) = registry::tagged::<D>(deserializer)?;
        match registration.load_spec {
            Some(load) => load(value).map_err(serde::de::Error::custom),
            None => Err(serde::de::Error::custom(format!(
                "{:?} is a kind of model, not a learner to fit",
                registration.kind
            ))),
        }
    }
}

impl LearnerSpec for AnySpec {
    type Model = AnyModel;

    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        self.0.training_size(ranges)
    }

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        self.0.training_inputs(ranges, rng)
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<AnyModel> {
        self.0.fit(ranges, inputs, targets, rng)
    }
}
