//! The kinematics decomposition of Ulbrich, Ruiz de Angulo, Asfour and Torras: learning a
//! serial robot's forward kinematics in pieces while observing only the end-effector pose.
//!
//! A single learner of `K(θ)` over `n` joints needs about `qⁿ` samples. Splitting the chain
//! into `d` blocks of adjacent joints and learning one sub-model per block needs about
//! `d·q^(n/d)`: the trick of the paper is that the sub-models can be learned *without markers
//! on intermediate links*, by freezing the other joints at a reference and pre-multiplying by
//! the inverse of one reference observation (docs/THEORY.md §2). This crate holds that algorithm and
//! everything built on the composed model, generic over the learner:
//!
//! - the learner seam: [`PoseModel`] (a fitted map joints → raw pose 12-vector, with
//!   derivatives and optional online updates) and [`LearnerSpec`] (hyper-parameters that
//!   choose their training inputs and fit a model). PSOM and GMM adapters live in
//!   `kinedec-learners`; this crate knows no concrete learner;
//! - [`Blocks`]: any split, or the paper's recursive rule;
//! - offline learning ([`learn`]: Algorithms 1 and 2 for `d` blocks, the per-sample-prefix
//!   variant and the alternative decomposition), seeing robots only through
//!   [`kinedec_robot::Robot`] and counting every movement ([`Observer`]);
//! - the composed model [`Decomposed`]: prediction, batch prediction, the Jacobian of eq. 12
//!   (12 × n raw and 6 × n geometric) and a validated one-file JSON format;
//! - online learning ([`adapt`]: Algorithm 3 for `d` blocks, per-block rates, single-block
//!   modes);
//! - inverse kinematics on the model ([`solve_ik`]) and error statistics ([`evaluate`]).
//!
//! Block outputs are projected onto SE(3) (Gram–Schmidt by default, [`OutputProjection`])
//! before any product or inverse. Models learned at one reference can be re-expressed for
//! another without a movement ([`Decomposed::with_reference`], Appendix A / eq. 24; the gauge
//! freedom behind it is [`Decomposed::gauge`]).
//!
//! # Jacobian convention
//!
//! - [`Decomposed::jacobian`] returns a [`PoseJacobian`]: the pose and its **6 × n geometric
//!   Jacobian** as a nalgebra `Matrix6xX`, rows `[ω; v]` (angular velocity of the end
//!   effector, then velocity of its origin, both in the base frame), column `c` for joint `c`
//!   — the same convention as `kinedec_dh::DhRobot::jacobian`, so the two compare entry by
//!   entry.
//! - [`Decomposed::jacobian_raw`] and the learner seam ([`PoseModel::jacobian_raw`]) return a
//!   [`RawJacobian`]: the derivative of the raw 12-vector ([`kinedec_lie::Vec12`] layout) as a
//!   12 × k nalgebra matrix ([`Matrix12xX`], row `r` for entry `r`, column `c` for input `c`);
//!   learners that compute a row-major buffer wrap it with [`RawJacobian::from_row_major`].
//!   Eq. 12 composes these.
//!
//! ```
//! use kinedec_core::{Blocks, Decomposed, DecomposedParts, OutputProjection, DecompositionKind,
//!     PoseModel, RawJacobian, Result};
//! use kinedec_lie::{Se3, Vec12};
//!
//! /// A "learned" rotation about z by the first input (exact, for the example).
//! struct Rz;
//! impl PoseModel for Rz {
//!     fn dof(&self) -> usize { 1 }
//!     fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
//!         Ok(Se3::from_rotation_z(q[0]).to_vec12())
//!     }
//!     fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
//!         let (s, c) = q[0].sin_cos();
//!         let mut jacobian = vec![0.0; 12];
//!         jacobian[0] = -s; jacobian[1] = -c; jacobian[3] = c; jacobian[4] = -s;
//!         RawJacobian::from_row_major(self.predict_raw(q)?, &jacobian)
//!     }
//! }
//! let model = Decomposed::from_parts(DecomposedParts {
//!     blocks: Blocks::from_sizes(&[1, 1])?,
//!     ranges: vec![(-1.0, 1.0); 2],
//!     reference: vec![0.0; 2],
//!     prefix: vec![0.0; 2],
//!     projection: OutputProjection::GramSchmidt,
//!     decomposition: DecompositionKind::Forward,
//!     models: vec![Rz, Rz],
//!     samples: 0,
//! })?;
//! let pose = model.predict(&[0.25, 0.5])?;
//! assert!((pose.rotation_angle(&Se3::from_rotation_z(0.75))).abs() < 1e-12);
//! let j = model.jacobian(&[0.25, 0.5])?;
//! assert!((j.get(2, 0) - 1.0).abs() < 1e-12 && (j.get(2, 1) - 1.0).abs() < 1e-12); // ω_z
//! # Ok::<(), kinedec_core::CoreError>(())
//! ```
#![deny(missing_docs)]

pub mod atomic;
mod blocks;
mod decomposed;
mod error;
mod eval;
mod free;
mod gauge;
mod ik;
mod learn;
mod memory;
mod model;
mod online;
mod project;
mod refine;
mod residual;

pub use blocks::{Blocks, check_inside, check_ranges, middle};
pub use decomposed::{
    Decomposed, DecomposedParts, DecompositionKind, JacobianWorkspace, MODEL_FORMAT, MODEL_VERSION,
    MODEL_VERSION_OLDEST, PoseJacobian,
};
pub use error::{CoreError, Result};
pub use eval::{
    ErrorStats, evaluate, evaluate_robot, quantile, uniform_configs, uniform_configs_within,
};
pub use free::{
    DEFAULT_FREE_RIDGE, FreeFitOptions, FreeObservations, FreeReport, MAX_REFLECTORS, Measured,
    Observed, PositionErrors, STATIC_TOLERANCE, StartOutcome, fit_free, fit_free_from_data,
    parameter_count, pose_errors,
};
pub use gauge::Gauged;
pub use ik::{IkMode, IkOptions, IkSolution, solve_ik};
pub use learn::{LearnOptions, Observer, PrefixMode, learn, learn_with, uniform_in};
pub use memory::{FALLBACK_BYTES, MemoryBudget};
pub use model::{LearnerSpec, Matrix12xX, PoseModel, RawJacobian, TrainingSize, check_input};
pub use online::{OnlineOptions, OnlineReport, OnlineStep, Rates, adapt, adapt_on};
pub use project::OutputProjection;
pub use refine::{MAX_REFINE_WEIGHTS, RefineOptions, RefineReport, refine};
pub use residual::{Corrected, Correction, GlobalModel, ResidualModel, position_residuals};

/// The project's portable random generator (`Xoshiro256PlusPlus`): same seed, same numbers on
/// every platform.
pub type ProjectRng = rand_xoshiro::Xoshiro256PlusPlus;

/// A [`ProjectRng`] seeded from `seed` (for tools that take `--seed`).
pub fn seeded_rng(seed: u64) -> ProjectRng {
    rand::SeedableRng::seed_from_u64(seed)
}
