//! The PSOM adapter: [`PsomSpec`] (grid per block, how it is trained: [`PsomFit`]) and
//! [`PsomModel`] (a fitted map).

use kinedec_core::{LearnerSpec, PoseModel, RawJacobian, Result, TrainingSize, check_input};
use kinedec_lie::Vec12;
use std::cell::RefCell;

use kinedec_psom::{Axis, AxisKind, Grid, LeastSquaresOptions, Psom, Workspace};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

use crate::LearnerError;
use crate::error::psom_err;
use crate::scratch::with_scratch;
use crate::size::{describe_grid, grid_len, mul3, per_joint};

/// Hyper-parameters of a PSOM block learner: node counts and axis kinds, per joint of the block
/// (a single entry applies to every joint).
///
/// ```
/// use kinedec_learners::PsomSpec;
/// use kinedec_core::LearnerSpec;
/// use rand::SeedableRng;
/// let spec = PsomSpec::equidistant(3);
/// let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(0);
/// let nodes = spec.training_inputs(&[(-1.0, 1.0), (0.0, 2.0)], &mut rng)?;
/// assert_eq!(nodes.len(), 9);
/// assert_eq!(nodes[1], vec![-1.0, 1.0]); // last joint varies fastest
/// # Ok::<(), kinedec_core::CoreError>(())
/// ```
///
/// Build with the constructors ([`PsomSpec::equidistant`], [`PsomSpec::per_joint`], …) and
/// [`PsomSpec::with_fit`] / [`PsomSpec::least_squares`]; the struct is `#[non_exhaustive]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct PsomSpec {
    /// Nodes per joint (one entry: the same for all joints).
    pub nodes: Vec<usize>,
    /// Axis kind per joint (one entry: the same for all joints).
    pub kinds: Vec<AxisKind>,
    /// How the weights are trained: one sample per node (the paper's, the default) or least
    /// squares from more samples. Omitted from JSON when it is the default, so files written
    /// before this field existed read back unchanged.
    #[serde(default, skip_serializing_if = "PsomFit::is_interpolate")]
    pub fit: PsomFit,
}

/// Where a least-squares PSOM takes its training samples ([`PsomFit::LeastSquares`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PsomSamples {
    /// This many inputs drawn uniformly in the block's ranges from the learning RNG.
    Random(usize),
    /// Every grid node this many times. Note that [`kinedec_core::learn`]'s observer reuses the
    /// observation of a joint vector it has seen, so through `learn` repeats add no new noisy
    /// observations (use [`PsomSamples::Random`] there); repeats help with a caller that
    /// observes every request anew.
    Repeats(usize),
}

/// How a [`PsomSpec`] trains its weights.
///
/// ```
/// use kinedec_learners::{PsomFit, PsomSamples, PsomSpec};
/// let spec = PsomSpec::equidistant(4).least_squares(PsomSamples::Random(1024));
/// assert!(matches!(spec.fit, PsomFit::LeastSquares { samples: PsomSamples::Random(1024), .. }));
/// let json = serde_json::to_string(&spec)?;
/// assert!(json.contains(r#""fit":{"method":"least_squares","samples":{"random":1024}"#));
/// // The default (interpolation) is not written: old files and new ones look the same.
/// assert_eq!(serde_json::to_string(&PsomSpec::equidistant(4))?,
///            r#"{"nodes":[4],"kinds":["equidistant"]}"#);
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "snake_case")]
pub enum PsomFit {
    /// One sample per grid node, weights = the observed targets (the paper's PSOM).
    #[default]
    Interpolate,
    /// Least squares ([`Psom::fit_least_squares`]) from `samples`, with a relative `ridge`.
    /// Needs at least as many samples as nodes. Averages observation noise out: the model error
    /// from noise falls roughly like `σ·√(nodes/samples)`.
    LeastSquares {
        /// Where the samples come from.
        samples: PsomSamples,
        /// Relative ridge (see [`LeastSquaresOptions::ridge`]).
        #[serde(default = "default_ridge")]
        ridge: f64,
    },
}

/// The learners' default relative ridge: far below any noise, but it keeps the normal equations
/// positive definite when random samples happen to leave a corner node poorly covered.
pub const DEFAULT_RIDGE: f64 = 1e-12;

fn default_ridge() -> f64 {
    DEFAULT_RIDGE
}

impl PsomFit {
    /// Whether this is the default one-sample-per-node interpolation.
    pub fn is_interpolate(&self) -> bool {
        matches!(self, PsomFit::Interpolate)
    }
}

impl PsomSpec {
    /// The paper's PSOM: `q` equidistant nodes per joint (ends included).
    pub fn equidistant(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Equidistant],
            fit: PsomFit::Interpolate,
        }
    }

    /// C-PSOM: `q` Chebyshev nodes per joint.
    pub fn chebyshev(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Chebyshev],
            fit: PsomFit::Interpolate,
        }
    }

    /// The trigonometric basis with `q` (odd) nodes per joint.
    pub fn trigonometric(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Trigonometric],
            fit: PsomFit::Interpolate,
        }
    }

    /// The exact learner of docs/THEORY.md §8 for a block whose joints are revolute (`true`) or prismatic
    /// (`false`): 3 trigonometric nodes per revolute joint, 2 equidistant (linear) nodes per
    /// prismatic joint. Every forward-kinematics entry is then represented exactly.
    pub fn exact(revolute: &[bool]) -> Self {
        Self {
            nodes: revolute.iter().map(|&r| if r { 3 } else { 2 }).collect(),
            kinds: revolute
                .iter()
                .map(|&r| {
                    if r {
                        AxisKind::Trigonometric
                    } else {
                        AxisKind::Equidistant
                    }
                })
                .collect(),
            fit: PsomFit::Interpolate,
        }
    }

    /// Per-joint node counts and kinds.
    pub fn per_joint(nodes: Vec<usize>, kinds: Vec<AxisKind>) -> Self {
        Self {
            nodes,
            kinds,
            fit: PsomFit::Interpolate,
        }
    }

    /// The same grid, trained by least squares from `samples` with the default ridge
    /// ([`DEFAULT_RIDGE`]).
    pub fn least_squares(self, samples: PsomSamples) -> Self {
        self.with_fit(PsomFit::LeastSquares {
            samples,
            ridge: DEFAULT_RIDGE,
        })
    }

    /// The same grid with training method `fit`.
    pub fn with_fit(mut self, fit: PsomFit) -> Self {
        self.fit = fit;
        self
    }

    /// The grid this spec puts on `ranges`.
    pub fn grid(&self, ranges: &[(f64, f64)]) -> Result<Grid> {
        let k = ranges.len();
        for (len, what) in [
            (self.nodes.len(), "node counts"),
            (self.kinds.len(), "axis kinds"),
        ] {
            if len != 1 && len != k {
                return Err(LearnerError::InvalidSpec(format!(
                    "PSOM {what}: {len} entries for a block of {k} joints (give 1 or {k})"
                ))
                .into());
            }
        }
        let axes = ranges
            .iter()
            .enumerate()
            .map(|(j, &(lo, hi))| Axis {
                lo,
                hi,
                nodes: self.nodes[if self.nodes.len() == 1 { 0 } else { j }],
                kind: self.kinds[if self.kinds.len() == 1 { 0 } else { j }],
            })
            .collect();
        Grid::new(axes).map_err(psom_err)
    }
}

impl LearnerSpec for PsomSpec {
    type Model = PsomModel;

    /// Interpolation: one sample per node, the weights (`nodes · 12 · 8` bytes) and the
    /// targets' copy. Least squares: the samples, the normal equations (`nodes² · 8` bytes),
    /// the weights and the flattened inputs and targets.
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        let k = ranges.len();
        let Some(shape) = per_joint(&self.nodes, k) else {
            return Ok(None);
        };
        let nodes = grid_len(&shape);
        let weights = mul3(nodes, 12, 8);
        let what = format!("PSOM of {}", describe_grid(&shape));
        Ok(Some(match self.fit {
            PsomFit::Interpolate => TrainingSize {
                what,
                samples: nodes,
                learner_bytes: weights.saturating_mul(2),
            },
            PsomFit::LeastSquares { samples, .. } => {
                let samples = match samples {
                    PsomSamples::Random(n) => n as u128,
                    PsomSamples::Repeats(r) => nodes.saturating_mul(r as u128),
                };
                let flat = mul3(samples, k as u128 + 12, 8);
                TrainingSize {
                    what,
                    samples,
                    learner_bytes: mul3(nodes, nodes, 8)
                        .saturating_add(weights.saturating_mul(2))
                        .saturating_add(flat),
                }
            }
        }))
    }

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        let grid = self.grid(ranges)?;
        match self.fit {
            PsomFit::Interpolate => Ok(grid.nodes().collect()),
            PsomFit::LeastSquares { samples, ridge } => {
                check_least_squares(&grid, samples, ridge)?;
                match samples {
                    PsomSamples::Random(n) => Ok((0..n)
                        .map(|_| {
                            ranges
                                .iter()
                                .map(|&(lo, hi)| rng.random_range(lo..=hi))
                                .collect()
                        })
                        .collect()),
                    PsomSamples::Repeats(k) => Ok(grid
                        .nodes()
                        .flat_map(|node| std::iter::repeat_n(node, k))
                        .collect()),
                }
            }
        }
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> Result<PsomModel> {
        let grid = self.grid(ranges)?;
        if let PsomFit::LeastSquares { ridge, .. } = self.fit {
            return fit_least_squares(grid, inputs, targets, ridge);
        }
        if inputs.len() != grid.len() || targets.len() != grid.len() {
            return Err(LearnerError::BadData(format!(
                "PSOM needs one sample per node: {} nodes, {} inputs, {} targets",
                grid.len(),
                inputs.len(),
                targets.len()
            ))
            .into());
        }
        for (i, (x, node)) in inputs.iter().zip(grid.nodes()).enumerate() {
            let off = x
                .iter()
                .zip(&node)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if x.len() != node.len()
                || off > 1e-12 * (1.0 + node.iter().map(|v| v.abs()).fold(0.0, f64::max))
            {
                return Err(LearnerError::BadData(format!(
                    "PSOM input {i} = {x:?} is not grid node {node:?}"
                ))
                .into());
            }
        }
        let values: Vec<f64> = targets.iter().flatten().copied().collect();
        Ok(PsomModel {
            psom: Psom::from_values(grid, 12, values).map_err(psom_err)?,
        })
    }
}

/// Rejects least-squares settings that cannot give a determined fit on `grid`.
fn check_least_squares(grid: &Grid, samples: PsomSamples, ridge: f64) -> Result<()> {
    let count = match samples {
        PsomSamples::Random(n) => n,
        PsomSamples::Repeats(k) => k.saturating_mul(grid.len()),
    };
    if count < grid.len() {
        return Err(LearnerError::InvalidSpec(format!(
            "PSOM least squares: {samples:?} gives {count} samples for {} nodes; give at least \
             one sample per node",
            grid.len()
        ))
        .into());
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(LearnerError::InvalidSpec(format!(
            "PSOM least squares: ridge {ridge} must be finite and >= 0"
        ))
        .into());
    }
    Ok(())
}

/// Least-squares fit of a 12-output map from any number of samples.
fn fit_least_squares(
    grid: Grid,
    inputs: &[Vec<f64>],
    targets: &[Vec12],
    ridge: f64,
) -> Result<PsomModel> {
    if inputs.len() != targets.len() {
        return Err(LearnerError::BadData(format!(
            "PSOM least squares: {} inputs but {} targets",
            inputs.len(),
            targets.len()
        ))
        .into());
    }
    let k = grid.dims();
    let mut flat = Vec::with_capacity(inputs.len() * k);
    for (i, x) in inputs.iter().enumerate() {
        check_input(x, k).map_err(|e| e.at_sample(i))?;
        flat.extend_from_slice(x);
    }
    let values: Vec<f64> = targets.iter().flatten().copied().collect();
    let options = LeastSquaresOptions::with_ridge(ridge);
    let (psom, _summary) =
        Psom::fit_least_squares(grid, 12, &flat, &values, &options).map_err(psom_err)?;
    Ok(PsomModel { psom })
}

thread_local! {
    /// Per-thread PSOM scratch, so single-point prediction does not allocate.
    static WORKSPACE: RefCell<Workspace> = const { RefCell::new(Workspace::new()) };
}

/// Runs `f` with this thread's PSOM workspace.
fn with_workspace<T>(f: impl FnOnce(&mut Workspace) -> T) -> T {
    with_scratch(&WORKSPACE, f)
}

/// A fitted PSOM with 12 outputs (the raw pose entries) over one block's joints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct PsomModel {
    /// The map.
    pub psom: Psom,
}

impl PsomModel {
    /// Wraps a PSOM (it must have 12 outputs).
    pub fn new(psom: Psom) -> Result<Self> {
        if psom.outputs() != 12 {
            return Err(LearnerError::InvalidSpec(format!(
                "a pose PSOM needs 12 outputs, this one has {}",
                psom.outputs()
            ))
            .into());
        }
        Ok(Self { psom })
    }
}

impl PoseModel for PsomModel {
    fn dof(&self) -> usize {
        self.psom.dims()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.dof())?;
        let mut out = [0.0; 12];
        with_workspace(|ws| self.psom.eval_with(ws, q, &mut out)).map_err(psom_err)?;
        Ok(out)
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.dof())?;
        let mut value = [0.0; 12];
        let mut jacobian = vec![0.0; 12 * self.dof()];
        with_workspace(|ws| self.psom.jacobian_with(ws, q, &mut value, &mut jacobian))
            .map_err(psom_err)?;
        RawJacobian::from_row_major(value, &jacobian)
    }

    /// In place, with this thread's PSOM workspace: no allocation once it has grown.
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        check_input(q, self.dof())?;
        with_workspace(|ws| self.psom.jacobian_with(ws, q, value, jacobian)).map_err(psom_err)
    }

    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        let k = self.dof();
        let mut points = Vec::with_capacity(qs.len() * k);
        for (i, q) in qs.iter().enumerate() {
            check_input(q, k).map_err(|e| e.at_sample(i))?;
            points.extend_from_slice(q);
        }
        let mut out = vec![0.0; qs.len() * 12];
        self.psom.eval_batch(&points, &mut out).map_err(psom_err)?;
        Ok(out
            .chunks_exact(12)
            .map(|c| std::array::from_fn(|i| c[i]))
            .collect())
    }

    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        check_input(q, self.dof())?;
        with_workspace(|ws| self.psom.update_nlms_with(ws, q, target, rate)).map_err(psom_err)
    }

    /// A PSOM is linear in its node weights: `raw(q) = Σ_a h_a(q)·w_a`, `h` the grid's basis row.
    fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
        check_input(q, self.dof())?;
        let mut row = vec![0.0; self.psom.grid().len()];
        self.psom.grid().basis_row(q, &mut row).map_err(psom_err)?;
        Ok(Some(row))
    }

    fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
        self.psom.set_weights(weights).map_err(psom_err)
    }
}
