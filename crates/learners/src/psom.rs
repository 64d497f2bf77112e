//! The PSOM adapter: [`PsomSpec`] (grid per block) and [`PsomModel`] (a fitted map).

use kinedec_core::{LearnerSpec, PoseModel, RawJacobian, Result, check_input};
use kinedec_lie::Vec12;
use std::cell::RefCell;

use kinedec_psom::{Axis, AxisKind, Grid, Psom, Workspace};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::LearnerError;
use crate::error::psom_err;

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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PsomSpec {
    /// Nodes per joint (one entry: the same for all joints).
    pub nodes: Vec<usize>,
    /// Axis kind per joint (one entry: the same for all joints).
    pub kinds: Vec<AxisKind>,
}

impl PsomSpec {
    /// The paper's PSOM: `q` equidistant nodes per joint (ends included).
    pub fn equidistant(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Equidistant],
        }
    }

    /// C-PSOM: `q` Chebyshev nodes per joint.
    pub fn chebyshev(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Chebyshev],
        }
    }

    /// The trigonometric basis with `q` (odd) nodes per joint.
    pub fn trigonometric(q: usize) -> Self {
        Self {
            nodes: vec![q],
            kinds: vec![AxisKind::Trigonometric],
        }
    }

    /// The exact learner of SPEC §8 for a block whose joints are revolute (`true`) or prismatic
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
        }
    }

    /// Per-joint node counts and kinds.
    pub fn per_joint(nodes: Vec<usize>, kinds: Vec<AxisKind>) -> Self {
        Self { nodes, kinds }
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

    fn training_inputs(&self, ranges: &[(f64, f64)], _rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        Ok(self.grid(ranges)?.nodes().collect())
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> Result<PsomModel> {
        let grid = self.grid(ranges)?;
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

thread_local! {
    /// Per-thread PSOM scratch, so single-point prediction does not allocate.
    static WORKSPACE: RefCell<Workspace> = RefCell::new(Workspace::new());
}

/// Runs `f` with this thread's PSOM workspace.
fn with_workspace<T>(f: impl FnOnce(&mut Workspace) -> T) -> T {
    WORKSPACE.with(|ws| match ws.try_borrow_mut() {
        Ok(mut ws) => f(&mut ws),
        // Re-entrant use (not expected): fall back to a fresh workspace.
        Err(_) => f(&mut Workspace::new()),
    })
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
        Ok(RawJacobian { value, jacobian })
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
}
