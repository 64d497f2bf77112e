//! Gaussian mixture models fitted by EM, with Gaussian mixture regression (GMR).
//!
//! This is the paper's second learner (§V-C): a joint density over inputs and outputs,
//! here joint angles and pose entries, from which regression is *conditioning*. Because the
//! model is a density over every dimension, the same fitted mixture answers any query —
//! forward (pose from joints), inverse (joints from pose) or mixed — by conditioning on a
//! different subset ([`Gmm::condition`]). The crate knows nothing about robots: it takes
//! plain `n × d` row-major `f64` buffers.
//!
//! # Why the numerics look like this
//!
//! The fitting follows scikit-learn's and linfa's `GaussianMixture`, because those choices are
//! what keeps EM stable in 20 dimensions with many narrow components:
//!
//! - Each component keeps the Cholesky factor of its *precision*, `Pₖ = Lₖ⁻ᵀ`
//!   (`Σₖ = Lₖ Lₖᵀ`), so a Mahalanobis distance is a matrix product, `‖(x − µ)ᵀ Pₖ‖²`, and
//!   `ln|Σₖ| = −2 Σ ln diag Pₖ` comes for free. The E-step multiplies tiles of samples by
//!   each `Pₖ` with the partial sums held in vector registers.
//! - Responsibilities are formed in log space and normalised with log-sum-exp, so far-away
//!   samples do not underflow to 0/0.
//! - `reg_covar` (default 1e-6) is added to every covariance diagonal. If a covariance still
//!   fails to factor, fitting stops with [`GmmError::SingularCovariance`], which says to
//!   increase `reg_covar` or use fewer components.
//! - **Empty components are re-seeded**, not silently kept: a component whose total
//!   responsibility drops below 1e-6 samples moves to the worst-explained sample, with the
//!   data covariance shrunk by `K^(-2/d)`; [`RestartReport::reseeded`] counts these events
//!   (the lower bound may drop at such an iteration; otherwise it never decreases).
//! - Every one of the `n_init` restarts draws a fresh initialisation.
//!
//! Work is spread with rayon over blocks of samples (E-step) and over components (M-step);
//! each sample's and each component's arithmetic is the same wherever it runs, and all
//! reductions run in a fixed order, so a seed gives bit-identical models on any number of
//! threads and on every instruction set the kernels dispatch to.
//!
//! # Jacobian convention
//!
//! A mixture is a generic density over plain vectors, so regression derivatives are plain
//! buffers, not pose Jacobians: [`Conditional::jacobian`] returns `∂ŷ/∂x` as a `dy × dx`
//! row-major `Vec<f64>` (entry `r·dx + c` is `∂ŷ_r/∂x_c`), responsibility terms included. The
//! pose meaning is added by `kinedec-learners` and `kinedec-core`.
//!
//! # Data arrangement
//!
//! On the paper's 8-joint arm, grid-arranged training data with only two nodes per joint
//! starve components: every such joint takes just its two end values, so a component's
//! covariance along it collapses to `reg_covar` and nothing is learned between the grid
//! planes. Measured (docs/BENCHMARKS.md): 4096 samples on a `4⁴·2⁴` grid give 123–199 mm mean
//! GMR position error, 4096 uniformly random samples 10.7 mm (K = 64). Use random data
//! whenever the experiment allows; the number of components that generalises best grows with
//! the number of samples ([`select_components`], [`candidate_counts`]).
//!
//! # Example
//!
//! ```
//! use kinedec_gmm::{CovarianceType, GmmParams};
//! use rand::SeedableRng;
//! use rand_xoshiro::Xoshiro256PlusPlus;
//!
//! // Learn y = sin(x) on [-3, 3] and regress y from x.
//! let data: Vec<f64> = (0..400)
//!     .flat_map(|i| {
//!         let x = -3.0 + 6.0 * i as f64 / 399.0;
//!         [x, x.sin()]
//!     })
//!     .collect();
//! let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
//! let (gmm, _) = GmmParams::new(12).covariance(CovarianceType::Full).fit(&data, 2, &mut rng)?;
//! let y_given_x = gmm.condition(&[0])?;
//! let y = y_given_x.predict(&[1.0])?;
//! assert!((y[0] - 1.0f64.sin()).abs() < 0.05);
//! # Ok::<(), kinedec_gmm::GmmError>(())
//! ```
#![deny(missing_docs)]

mod em;
mod error;
mod gmr;
mod init;
mod linalg;
mod model;
mod params;
mod select;

pub use error::GmmError;
pub use gmr::{Conditional, ConditionalMixture, GmrWorkspace};
pub use model::Gmm;
pub use params::{CovarianceType, FitReport, GmmParams, InitMethod, RestartReport};
pub use select::{
    CandidateScore, Selection, SelectionCriterion, candidate_counts, select_components,
};
