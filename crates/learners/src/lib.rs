//! Adapters that plug the kinedec learners into the decomposition core.
//!
//! `kinedec-core` is generic over a small learner seam ([`kinedec_core::PoseModel`],
//! [`kinedec_core::LearnerSpec`]) and knows no concrete learner; `kinedec-psom` and
//! `kinedec-gmm` know nothing of poses or robots. This crate is the glue, kept thin so that
//! adding a learner means adding one adapter here and touching no core code:
//!
//! - [`PsomSpec`] / [`PsomModel`]: a PSOM grid per block — equidistant (the paper's PSOM),
//!   Chebyshev (C-PSOM) or the exact trigonometric basis ([`PsomSpec::exact`]: 3 nodes per
//!   revolute joint, 2 per prismatic, docs/THEORY.md §8); Jacobians and online NLMS updates included.
//!   Trained by one sample per node (the paper's) or, with [`PsomFit::LeastSquares`], by least
//!   squares from more (random) samples than nodes, which averages observation noise out.
//! - [`LocalPsomSpec`] / [`LocalPsomModel`]: the same grid and movements as a [`PsomSpec`],
//!   evaluated on a window of the `m` nearest nodes per axis (L-PSOM, docs/THEORY.md §5).
//! - [`GmmSpec`] / [`GmmModel`]: a Gaussian mixture over `(joints, pose entries)` regressed by
//!   conditioning on the joints (GMR), from grid or random samples, with a fixed or selected
//!   number of components; offline only.
//! - [`KernelRidgeSpec`] / [`KernelRidgeModel`]: a local residual learner `R^k → R^m` (kernel
//!   ridge regression with a periodic feature map for angles, hyper-parameters by
//!   leave-one-out cross-validation), the residual model of `kinedec_core::Corrected`.
//! - [`FourierSpec`] / [`FourierModel`]: for free observations over the joints' whole ranges
//!   (more than 2π included), a Fourier series per revolute joint and a polynomial per
//!   prismatic one, exact for a rigid chain at order 1, with the exact conversion of a known
//!   block function into the basis; fitted jointly by `kinedec_core::fit_free`.
//! - [`AnySpec`] / [`AnyModel`]: any registered learner, boxed and tagged by `kind` in JSON
//!   (`"psom"`, `"gmm"`, `"local-psom"`, `"gauged"`, and what crates above register, such as
//!   `"calib"`), so tools save and load `Decomposed<AnyModel>` without generics;
//! - the registry ([`Registration`], [`register`]): one entry per learner keyed by its `kind`
//!   — the names people choose it by, how a request becomes its per-block specs, how its
//!   specs and models are read; a learner is one adapter plus one registration;
//! - [`LearnRequest`] / [`AdaptRequest`]: a learning (adaptation) run as people ask for it,
//!   with the one `validate` the command line and the Python package both call (their options
//!   are its fields, spelled `--gmm-samples` or `gmm_samples`: [`Spelling`]).
//!
//! Both adapters return their Jacobians in the core's learner-seam form
//! ([`kinedec_core::RawJacobian`]: `∂(12-vector)/∂θ_B`, a 12 × k nalgebra matrix), built from
//! the learners' own row-major derivative buffers; the geometric 6 × n Jacobian of a composed model
//! (nalgebra, rows `[ω; v]`) is [`kinedec_core::Decomposed::jacobian`].
//!
//! ```
//! use kinedec_core::{Blocks, Decomposed, LearnOptions, learn};
//! use kinedec_learners::{AnyModel, PsomSpec};
//! use kinedec_lie::Se3;
//! use kinedec_robot::{Robot, RobotError};
//! use rand::SeedableRng;
//!
//! /// A planar 2R arm (unit links), observed at the end effector only.
//! struct Planar { moves: usize }
//! impl Robot for Planar {
//!     fn dof(&self) -> usize { 2 }
//!     fn limits(&self) -> Vec<(f64, f64)> { vec![(-1.0, 1.0); 2] }
//!     fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
//!         kinedec_robot::check_joints(q, &self.limits())?;
//!         self.moves += 1;
//!         let x = kinedec_lie::Vector3::new(1.0, 0.0, 0.0);
//!         Ok(Se3::from_rotation_z(q[0]) * Se3::from_translation(x)
//!             * Se3::from_rotation_z(q[1]) * Se3::from_translation(x))
//!     }
//!     fn movements(&self) -> usize { self.moves }
//! }
//! let mut robot = Planar { moves: 0 };
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! let options = LearnOptions::new(Blocks::from_sizes(&[1, 1])?);
//! let model = learn(&mut robot, &[PsomSpec::trigonometric(3)], &options, &mut rng)?;
//! // 3 + 3 nodes, but (0, 0) is block 1's middle node, the reference movement of block 2 and
//! // block 2's middle node: observed once, so 5 movements.
//! assert_eq!(model.samples(), 5);
//! let q = [0.3, -0.7];
//! let truth = robot.move_and_observe(&q)?;
//! assert!(model.predict(&q)?.translation_distance(&truth) < 1e-12);
//! let any: Decomposed<AnyModel> = model.map_models(AnyModel::from)?;
//! let back = Decomposed::<AnyModel>::from_json(&any.to_json()?)?;
//! assert!(back.predict(&q)?.translation_distance(&truth) < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod adapt;
mod any;
mod choice;
mod error;
mod fourier;
mod gmm;
mod kernel;
mod local;
mod psom;
mod registry;
mod request;
mod scratch;
mod size;

pub use adapt::AdaptRequest;
pub use any::{AnyModel, AnySpec, LearnedModel};
pub use error::LearnerError;
pub use fourier::{FourierAxis, FourierJoint, FourierModel, FourierSpec, MAX_BASIS, MAX_ORDER};
pub use gmm::{GmmComponents, GmmInputs, GmmModel, GmmSpec};
pub use kernel::{InputKind, KernelRidgeModel, KernelRidgeSpec};
pub use local::{LocalPsomModel, LocalPsomSpec};
pub use psom::{DEFAULT_RIDGE, PsomFit, PsomModel, PsomSamples, PsomSpec};
pub use registry::{Registration, SpecsFn, by_kind, by_name, learner_names, register, registered};
pub use request::{LearnRequest, LearningRun, MAX_JOINT_VALUE, RobotFacts, SpecRequest, Spelling};

/// Axis kind of a PSOM grid (equidistant, Chebyshev, trigonometric), the type of
/// [`PsomSpec::kinds`]; re-exported so callers need not depend on `kinedec-psom`.
pub use kinedec_psom::AxisKind;

/// Covariance shape of a Gaussian mixture, the type of [`GmmSpec::covariance`]; re-exported so
/// callers need not depend on `kinedec-gmm`.
pub use kinedec_gmm::CovarianceType;
