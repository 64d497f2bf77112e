//! Parameterized Self-Organizing Maps (PSOM): fast tensor-product grid interpolators.
//!
//! A PSOM (Ritter, Walter) is the learner of the kinematics-decomposition paper: a rectangular
//! grid of nodes in the input space, one weight vector per node, and a *continuous* map
//! `w(s) = Σₐ Hₐ(s)·wₐ` built from products of one-dimensional cardinal basis functions. Offline
//! training is one sample per node — which is exactly why the number of samples grows like `qⁿ`
//! and why decomposing a robot into shorter chains pays off. This crate knows nothing of robots:
//! inputs are `dims` numbers, outputs are `outputs` numbers (12 for a pose).
//!
//! Why a crate of its own, with this much care for speed: the paper's experiments evaluate maps
//! of up to 5⁸ = 390 625 nodes × 12 outputs at thousands of points. Evaluation therefore contracts
//! one dimension at a time (about one multiply-add per weight per query, never the `Πq` products
//! of `n` factors), and [`Psom::eval_batch`] turns the bulk of that work into a single dense
//! matrix product (faer GEMM) over half of the dimensions.
//!
//! What is here:
//! * [`Grid`] / [`Axis`] / [`AxisKind`]: equidistant nodes (the paper's PSOM), Chebyshev zeros
//!   (C-PSOM), or an exact trigonometric basis (3 nodes represent any `1, cos, sin` function).
//! * [`Psom`]: construction from node values ([`Psom::from_values`], [`Psom::from_fn`]),
//!   evaluation, Jacobians and Hessians exact on grid lines, batched evaluation.
//! * Online learning: [`Psom::update_nlms`] (docs/THEORY.md §5, normalised Widrow–Hoff) and
//!   [`Psom::update_walter`].
//! * Least squares from scattered (noisy) samples, more samples than nodes:
//!   [`Psom::fit_least_squares`] with [`LeastSquaresOptions`] (docs/THEORY.md §8); the design-matrix rows
//!   are [`Grid::basis_row`].
//! * Associative completion: [`Psom::best_match`] (Levenberg–Marquardt from the best node).
//! * Local PSOM: [`Psom::eval_local`] / [`LocalPsom`] on an `m`-per-axis window, cost
//!   independent of the grid size.
//! * Persistence: serde (JSON via [`Psom::to_json`]/[`Psom::from_json`]) and a compact
//!   little-endian binary form ([`Psom::to_bytes`]/[`Psom::from_bytes`]), both validated.
//!
//! Points outside the grid are allowed everywhere: the basis polynomials simply extrapolate.
//!
//! # Jacobian convention
//!
//! A PSOM is a generic vector map `R^dims → R^outputs`, so its derivatives are plain slices,
//! not pose Jacobians: [`Psom::jacobian`] writes `∂w/∂s` as an `outputs × dims` row-major
//! buffer (`jac[o·dims + j] = ∂w_o/∂s_j`), and the batched forms repeat that block per point.
//! The pose meaning (12 entries of a homogeneous matrix, geometric `[ω; v]` Jacobians) is
//! added by `kinedec-learners` and `kinedec-core`.
//!
//! ```
//! use kinedec_psom::{Axis, Grid, Psom};
//! let grid = Grid::new(vec![Axis::trigonometric(-1.0, 1.0, 3); 2])?;
//! let f = |s: &[f64], out: &mut [f64]| out[0] = s[0].cos() * s[1].sin() + 0.5 * s[1].cos();
//! let psom = Psom::from_fn(grid, 1, f)?;
//! let (s, mut got, mut want) = ([0.31, -0.77], [0.0], [0.0]);
//! psom.eval(&s, &mut got)?;
//! f(&s, &mut want);
//! assert!((got[0] - want[0]).abs() < 1e-13); // exact, from 9 samples
//! # Ok::<(), kinedec_psom::PsomError>(())
//! ```
#![deny(missing_docs)]
// Index loops over several parallel per-dimension arrays read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

mod basis;
mod batch;
mod best_match;
mod contract;
mod error;
mod fit;
mod grid;
mod io;
mod local;
mod online;
mod psom;

pub use batch::BatchWorkspace;
pub use best_match::{BestMatch, BestMatchOptions, BestMatchQuery, Component, SearchBounds};
pub use error::PsomError;
pub use fit::{FitSummary, LeastSquaresOptions, MAX_LEAST_SQUARES_NODES};
pub use grid::{Axis, AxisKind, Grid, MAX_NODES_PER_AXIS};
pub use local::LocalPsom;
pub use psom::{Psom, Workspace};
