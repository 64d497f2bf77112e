//! The learner registry: one [`Registration`] per learner, keyed by its `kind` tag, saying how
//! a learning request becomes its per-block specs and how its specs and models are read back
//! from JSON. The built-in learners (PSOM family, GMM, local PSOM, and the `gauged` wrapper of
//! a change of reference) are always registered; a crate above this one adds its own with
//! [`register`] (`kinedec-calib` registers `calib`, which needs a nominal chain and so cannot
//! live here).
//!
//! Why a process-wide registry rather than a value passed around: a model file is read through
//! serde (`Decomposed<AnyModel>: Deserialize`), which has no place for a context argument, so
//! the table an [`crate::AnyModel`] is read with must be reachable from `Deserialize`.
//! Registering is explicit (no link-time magic): a front end calls each crate's `register`
//! once at start, and a kind no one registered is an error naming the kinds that are.

use std::sync::{LazyLock, RwLock};

use serde::Deserializer;
use serde_json::Value;

use crate::{AnyModel, AnySpec, LearnedModel, LearnerError, SpecRequest};

/// How a registration turns a request into per-block specs.
pub type SpecsFn = fn(&SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError>;

/// One learner as the front ends see it: its `kind` tag, the names people choose it by, what
/// its registration does with a request, and how its specs and models are read.
///
/// Built with [`Registration::learner`] (a learner people can choose) or
/// [`Registration::model`] (a kind of model files hold but nobody fits directly, such as
/// `gauged`), then the builder methods.
#[derive(Debug, Clone, Copy)]
#[non_exhaustive]
pub struct Registration {
    /// The `kind` tag of its specs and models in JSON.
    pub kind: &'static str,
    /// The names `--learner` / `learner=` accept for it (none: not choosable). A name may be
    /// followed by `:ARG` when the learner takes one ([`Registration::argument`]).
    pub names: &'static [&'static str],
    /// What `NAME:ARG` means (for help and messages), e.g. `"K mixture components"`; `None`:
    /// the learner takes no argument.
    pub argument: Option<&'static str>,
    /// Whether its models are linear in their weights ([`kinedec_core::PoseModel::linear_basis`]),
    /// which joint refinement (`refine`) needs.
    pub linear: bool,
    /// Whether it learns the whole chain as one block (a calibration): the default split is
    /// then one block, and any other split is refused.
    pub whole_chain: bool,
    /// The per-block specs of a request (`None` for kinds nobody fits directly).
    pub specs: Option<SpecsFn>,
    pub(crate) load_model: fn(Value) -> serde_json::Result<AnyModel>,
    pub(crate) load_spec: Option<fn(Value) -> serde_json::Result<AnySpec>>,
}

fn load_model<M: LearnedModel>(value: Value) -> serde_json::Result<AnyModel> {
    serde_json::from_value::<M>(value).map(AnyModel::new)
}

fn load_spec<S>(value: Value) -> serde_json::Result<AnySpec>
where
    S: kinedec_core::LearnerSpec
        + serde::Serialize
        + serde::de::DeserializeOwned
        + Clone
        + PartialEq
        + std::fmt::Debug
        + 'static,
    S::Model: LearnedModel,
{
    serde_json::from_value::<S>(value).map(AnySpec::new)
}

impl Registration {
    /// A learner people choose by `names`, whose spec type `S` fits models of kind
    /// `S::Model::KIND`, with `specs` turning a request into one `S` (as an [`AnySpec`]) per
    /// block.
    pub fn learner<S>(names: &'static [&'static str], specs: SpecsFn) -> Self
    where
        S: kinedec_core::LearnerSpec
            + serde::Serialize
            + serde::de::DeserializeOwned
            + Clone
            + PartialEq
            + std::fmt::Debug
            + 'static,
        S::Model: LearnedModel,
    {
        Registration {
            kind: <S::Model as LearnedModel>::KIND,
            names,
            argument: None,
            linear: false,
            whole_chain: false,
            specs: Some(specs),
            load_model: load_model::<S::Model>,
            load_spec: Some(load_spec::<S>),
        }
    }

    /// A kind of model that files hold but no request fits directly (e.g. `gauged`).
    pub fn model<M: LearnedModel>() -> Self {
        Registration {
            kind: M::KIND,
            names: &[],
            argument: None,
            linear: false,
            whole_chain: false,
            specs: None,
            load_model: load_model::<M>,
            load_spec: None,
        }
    }

    /// Its names take `:ARG`, meaning `what`.
    pub fn argument(mut self, what: &'static str) -> Self {
        self.argument = Some(what);
        self
    }

    /// Its models are linear in their weights (joint refinement applies).
    pub fn linear(mut self) -> Self {
        self.linear = true;
        self
    }

    /// It learns the whole chain as one block.
    pub fn whole_chain(mut self) -> Self {
        self.whole_chain = true;
        self
    }
}

static REGISTRY: LazyLock<RwLock<Vec<Registration>>> =
    LazyLock::new(|| RwLock::new(crate::choice::builtin()));

fn read() -> std::sync::RwLockReadGuard<'static, Vec<Registration>> {
    // A registration is plain data written in one step: a panic elsewhere cannot leave it
    // half-written, so a poisoned lock is still consistent.
    REGISTRY.read().unwrap_or_else(|e| e.into_inner())
}

/// Registers a learner, or replaces the registration of the same `kind` (registering twice
/// is harmless). A name already taken by another kind is refused.
///
/// ```
/// use kinedec_learners::{PsomSpec, Registration, register, registered};
/// // Registering an existing learner again replaces it; nothing else changes.
/// let psom = registered().into_iter().find(|r| r.kind == "psom").unwrap();
/// register(psom)?;
/// assert_eq!(registered().iter().filter(|r| r.kind == "psom").count(), 1);
/// # Ok::<(), kinedec_learners::LearnerError>(())
/// ```
pub fn register(registration: Registration) -> Result<(), LearnerError> {
    let mut table = REGISTRY.write().unwrap_or_else(|e| e.into_inner());
    if let Some(other) = table.iter().find(|r| {
        r.kind != registration.kind && r.names.iter().any(|n| registration.names.contains(n))
    }) {
        return Err(LearnerError::InvalidSpec(format!(
            "learner {:?} cannot register names {:?}: {:?} has {:?}",
            registration.kind, registration.names, other.kind, other.names
        )));
    }
    match table.iter_mut().find(|r| r.kind == registration.kind) {
        Some(slot) => *slot = registration,
        None => table.push(registration),
    }
    Ok(())
}

/// Every registration, built-in ones first, then in the order registered.
pub fn registered() -> Vec<Registration> {
    read().clone()
}

/// The registration of `kind`, if any.
pub fn by_kind(kind: &str) -> Option<Registration> {
    read().iter().find(|r| r.kind == kind).copied()
}

/// The registration people choose by `name` (without `:ARG`), if any.
pub fn by_name(name: &str) -> Option<Registration> {
    read().iter().find(|r| r.names.contains(&name)).copied()
}

/// Every choosable name, `NAME` or `NAME[:ARG]`, for help texts: `psom, psom-chebyshev, ...`.
pub fn learner_names() -> String {
    let names: Vec<String> = read()
        .iter()
        .flat_map(|r| {
            r.names.iter().map(move |n| match r.argument {
                Some(_) => format!("{n} or {n}:ARG"),
                None => (*n).to_owned(),
            })
        })
        .collect();
    names.join(", ")
}

/// Reads a `{"kind": ..., ...}` object and finds its registration; returns the object with
/// the tag removed.
pub(crate) fn tagged<'de, D: Deserializer<'de>>(
    deserializer: D,
) -> Result<(Registration, Value), D::Error> {
    use serde::Deserialize;
    use serde::de::Error;
    let mut value = Value::deserialize(deserializer)?;
    let Some(fields) = value.as_object_mut() else {
        return Err(D::Error::custom("expected an object with a \"kind\" field"));
    };
    let kind = match fields.remove("kind") {
        Some(Value::String(kind)) => kind,
        Some(other) => {
            return Err(D::Error::custom(format!(
                "\"kind\" must be a string, not {other}"
            )));
        }
        None => return Err(D::Error::missing_field("kind")),
    };
    match by_kind(&kind) {
        Some(r) => Ok((r, value)),
        None => {
            let known: Vec<String> = read().iter().map(|r| format!("`{}`", r.kind)).collect();
            Err(D::Error::custom(format!(
                "unknown variant `{kind}`, expected one of {} (a learner of another crate \
                 must be registered before its models are read)",
                known.join(", ")
            )))
        }
    }
}
