//! The Fourier learner for free observations: [`FourierSpec`] (per joint a periodic basis for
//! revolute and continuous joints, a polynomial for prismatic ones) and [`FourierModel`].
//!
//! Free observations cover the joints' whole ranges, often more than one turn, and come from
//! no plan. A node-based grid needs its nodes inside a range narrower than 2π; a Fourier series
//! in θ has no nodes and no width limit, and is exact for a rigid chain at order 1: a
//! revolute joint's frame `A·Rz(θ)·B` is affine in `(1, cos θ, sin θ)`, a prismatic joint's in
//! `(1, x)`, and a block of several joints in the tensor product. The model is linear in its
//! weights ([`kinedec_core::PoseModel::linear_basis`]), so `kinedec_core::fit_free` fits whole
//! chains of such blocks jointly (docs/THEORY.md §12).

mod basis;
mod model;

pub use basis::{FourierAxis, MAX_BASIS, MAX_ORDER};
pub use model::FourierModel;

use kinedec_core::{
    Blocks, Decomposed, DecomposedParts, DecompositionKind, LearnerSpec, OutputProjection, Result,
    STATIC_TOLERANCE, TrainingSize, middle,
};
use kinedec_lie::Vec12;
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::LearnerError;
use crate::size::mul3;

/// The kind of a joint, as far as the basis is concerned.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FourierJoint {
    /// Revolute or continuous: the periodic basis.
    Revolute,
    /// Prismatic: the polynomial basis on its range.
    Prismatic,
}

/// Hyper-parameters of a Fourier block learner: the harmonic order of revolute joints, the
/// polynomial degree of prismatic ones, and which joints are which (one entry: all joints).
///
/// Joints whose range is a single value (never moved in the data: width at most
/// [`kinedec_core::STATIC_TOLERANCE`]) are held constant ([`FourierAxis::Fixed`]): their basis
/// functions are dropped ([`FourierSpec::held_joints`] reports them).
///
/// ```
/// use kinedec_learners::{FourierAxis, FourierSpec};
/// let spec = FourierSpec::new(1);
/// let axes = spec.axes(&[(-7.0, 7.0), (0.5, 0.5)])?;
/// assert_eq!(axes, vec![FourierAxis::Periodic { order: 1 }, FourierAxis::Fixed { value: 0.5 }]);
/// assert_eq!(FourierSpec::held_joints(&[(-7.0, 7.0), (0.5, 0.5)]), vec![1]);
/// # Ok::<(), kinedec_core::CoreError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct FourierSpec {
    /// The highest harmonic of revolute joints (1..=[`MAX_ORDER`]; 1 is exact for a rigid
    /// chain).
    pub order: usize,
    /// The highest power of prismatic joints (1..=[`MAX_ORDER`]).
    #[serde(default = "one")]
    pub degree: usize,
    /// Joint kinds, one per joint of the block or one for all (default: all revolute).
    #[serde(default = "revolute")]
    pub joints: Vec<FourierJoint>,
}

fn one() -> usize {
    1
}

fn revolute() -> Vec<FourierJoint> {
    vec![FourierJoint::Revolute]
}

impl FourierSpec {
    /// Every joint revolute, harmonics up to `order`; prismatic degree 1.
    pub fn new(order: usize) -> Self {
        Self {
            order,
            degree: 1,
            joints: revolute(),
        }
    }

    /// The same orders with these joint kinds (one per joint of the block, or one for all).
    pub fn with_joints(mut self, joints: Vec<FourierJoint>) -> Self {
        self.joints = joints;
        self
    }

    /// The same with prismatic joints of polynomial degree `degree`.
    pub fn with_degree(mut self, degree: usize) -> Self {
        self.degree = degree;
        self
    }

    /// The joints (numbered from 0) of `ranges` that are held constant: a range of width at
    /// most [`kinedec_core::STATIC_TOLERANCE`].
    pub fn held_joints(ranges: &[(f64, f64)]) -> Vec<usize> {
        ranges
            .iter()
            .enumerate()
            .filter(|(_, (lo, hi))| hi - lo <= STATIC_TOLERANCE)
            .map(|(j, _)| j)
            .collect()
    }

    /// The axes this spec puts on a block with joint `ranges`.
    pub fn axes(&self, ranges: &[(f64, f64)]) -> Result<Vec<FourierAxis>> {
        let k = ranges.len();
        if self.joints.len() != 1 && self.joints.len() != k {
            return Err(LearnerError::InvalidSpec(format!(
                "Fourier joint kinds: {} entries for a block of {k} joints (give 1 or {k})",
                self.joints.len()
            ))
            .into());
        }
        let axes: Vec<FourierAxis> = ranges
            .iter()
            .enumerate()
            .map(|(j, &(lo, hi))| {
                if hi - lo <= STATIC_TOLERANCE {
                    return FourierAxis::Fixed { value: lo };
                }
                match self.joints[if self.joints.len() == 1 { 0 } else { j }] {
                    FourierJoint::Revolute => FourierAxis::Periodic { order: self.order },
                    FourierJoint::Prismatic => FourierAxis::Polynomial {
                        degree: self.degree,
                        lo,
                        hi,
                    },
                }
            })
            .collect();
        basis::basis_len(&axes)?;
        Ok(axes)
    }

    /// The exact conversion of a known block function (`θ_B ↦` raw 12-vector, e.g. a nominal
    /// chain's joints of this block) into this spec's basis on `ranges`
    /// ([`FourierModel::from_function`]).
    pub fn convert(
        &self,
        ranges: &[(f64, f64)],
        f: impl FnMut(&[f64]) -> Result<Vec12>,
    ) -> Result<FourierModel> {
        FourierModel::from_function(self.axes(ranges)?, f)
    }

    /// A whole model of Fourier blocks over `blocks` on joint `ranges` (e.g. the spans of free
    /// observations), every block the identity: the template of a fit from the data alone
    /// (`kinedec_core::fit_free_from_data`). `specs`: one for all blocks or one per block.
    pub fn decomposed(
        specs: &[FourierSpec],
        blocks: &Blocks,
        ranges: &[(f64, f64)],
    ) -> Result<Decomposed<FourierModel>> {
        Self::decomposed_from(specs, blocks, ranges, |_, _| {
            Ok(kinedec_lie::Se3::identity().to_vec12())
        })
    }

    /// A whole model whose block `j` is the exact conversion of `f(j, θ_Bj)` (a nominal robot's
    /// blocks): the start of `kinedec_core::fit_free`.
    pub fn decomposed_from(
        specs: &[FourierSpec],
        blocks: &Blocks,
        ranges: &[(f64, f64)],
        mut f: impl FnMut(usize, &[f64]) -> Result<Vec12>,
    ) -> Result<Decomposed<FourierModel>> {
        if specs.len() != 1 && specs.len() != blocks.len() {
            return Err(LearnerError::InvalidSpec(format!(
                "{} Fourier specs for {} blocks (give 1 or {})",
                specs.len(),
                blocks.len(),
                blocks.len()
            ))
            .into());
        }
        if ranges.len() != blocks.dof() {
            return Err(kinedec_core::CoreError::WrongLength {
                what: "joint ranges".into(),
                got: ranges.len(),
                expected: blocks.dof(),
            });
        }
        let models = blocks
            .ranges()
            .iter()
            .enumerate()
            .map(|(j, r)| {
                let spec = &specs[if specs.len() == 1 { 0 } else { j }];
                spec.convert(&ranges[r.clone()], |x| f(j, x))
                    .map_err(|e| e.in_block(j))
            })
            .collect::<Result<Vec<_>>>()?;
        let mid = middle(ranges);
        Decomposed::from_parts(DecomposedParts {
            blocks: blocks.clone(),
            ranges: ranges.to_vec(),
            reference: mid.clone(),
            prefix: mid,
            projection: OutputProjection::None,
            decomposition: DecompositionKind::Forward,
            models,
            samples: 0,
        })
    }
}

impl LearnerSpec for FourierSpec {
    type Model = FourierModel;

    /// The interpolation grid's nodes, its weights and the normal equations.
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        let axes = self.axes(ranges)?;
        let p = basis::basis_len(&axes)? as u128;
        Ok(Some(TrainingSize {
            what: format!("Fourier block of {p} basis functions"),
            samples: p,
            learner_bytes: mul3(p, p + 24, 8),
        }))
    }

    /// The tensor grid of interpolation nodes, inside `ranges`: `2·order + 1` equispaced angles
    /// per revolute joint (over a full turn from the range's start when the range is wider,
    /// else across it), `degree + 1` Chebyshev points per prismatic joint; a held joint's value.
    fn training_inputs(&self, ranges: &[(f64, f64)], _rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        let axes = self.axes(ranges)?;
        let nodes: Vec<Vec<f64>> = axes
            .iter()
            .zip(ranges)
            .map(|(a, &(lo, hi))| match *a {
                FourierAxis::Periodic { order } => {
                    let n = 2 * order + 1;
                    let step = (std::f64::consts::TAU / n as f64).min((hi - lo) / (n - 1) as f64);
                    (0..n).map(|k| lo + step * k as f64).collect()
                }
                _ => model::interpolation_nodes(a),
            })
            .collect();
        let mut out = vec![Vec::new()];
        for axis in &nodes {
            out = out
                .into_iter()
                .flat_map(|prefix| {
                    axis.iter().map(move |&x| {
                        let mut v = prefix.clone();
                        v.push(x);
                        v
                    })
                })
                .collect();
        }
        Ok(out)
    }

    /// Least squares on the basis (exact interpolation on the grid of
    /// [`LearnerSpec::training_inputs`]).
    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> Result<FourierModel> {
        FourierModel::identity(self.axes(ranges)?)?.refit(inputs, targets, 1e-14)
    }
}
