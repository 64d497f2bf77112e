//! [`Decomposed`]: the composed model `N(θ) = N1(θ_B1)·…·Nd(θ_Bd)`, its prediction, Jacobian
//! (eq. 12) and file format.

use kinedec_lie::{
    Matrix3, Matrix4, Se3, Vec12, compose_raw, raw_rotation, raw_translation, so3, to_vec12,
};
use nalgebra::Matrix6xX;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::blocks::{check_inside, check_ranges};
use crate::model::{Matrix12xX, PoseModel, RawJacobian};
use crate::project::{OutputProjection, block_matrices, to_pose};
use crate::{Blocks, CoreError, Result};

/// The format tag written into every model file.
pub const MODEL_FORMAT: &str = "kinedec-decomposed";
/// The current model file version.
pub const MODEL_VERSION: u32 = 1;

/// Which of the paper's two decompositions a model was learned with (information only: both
/// compose as `N1·…·Nd`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DecompositionKind {
    /// `K = K1(ζ; µ̃)·K2(µ; µ̃)` (docs/THEORY.md §2, Algorithms 1 and 2): the first block is learned with
    /// the later joints at the reference.
    #[default]
    Forward,
    /// `K = L2(ζ)·L1(µ)` (footnote 2): the last block is learned with the earlier joints at the
    /// reference.
    Alternative,
}

/// The parts of a [`Decomposed`] model, for building one by hand (tests, conversions).
#[derive(Debug, Clone)]
pub struct DecomposedParts<M> {
    /// The split of the joints.
    pub blocks: Blocks,
    /// The joint ranges the model was learned on (finite); IK and test sets stay inside them.
    pub ranges: Vec<(f64, f64)>,
    /// The reference configuration `θ̃` (inside `ranges`).
    pub reference: Vec<f64>,
    /// The fixed prefix `θ̂` (inside `ranges`; for the alternative decomposition the fixed
    /// suffix `µ̂`).
    pub prefix: Vec<f64>,
    /// How block outputs are projected before the product.
    pub projection: OutputProjection,
    /// Which decomposition the sub-models follow.
    pub decomposition: DecompositionKind,
    /// One sub-model per block, `models[j].dof() == blocks.sizes()[j]`.
    pub models: Vec<M>,
    /// Robot movements spent learning the model.
    pub samples: usize,
}

/// A learned forward kinematics made of one sub-model per block:
/// `N(θ) = N1(θ_B1)·N2(θ_B2)·…·Nd(θ_Bd)` (docs/THEORY.md §2–§3).
///
/// Each block's raw 12-vector is projected onto SE(3) ([`OutputProjection`], Gram–Schmidt by
/// default) before the product. Saved as one JSON file holding the format tag and version, the
/// blocks, ranges, references, projection, the sample count and the sub-models (with their
/// learner kinds when `M` is a tagged enum); loading validates all of it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(
    try_from = "DecomposedRepr<M>",
    bound(
        serialize = "M: Serialize",
        deserialize = "M: Deserialize<'de> + PoseModel"
    )
)]
pub struct Decomposed<M> {
    format: String,
    version: u32,
    blocks: Blocks,
    ranges: Vec<(f64, f64)>,
    reference: Vec<f64>,
    prefix: Vec<f64>,
    projection: OutputProjection,
    decomposition: DecompositionKind,
    samples: usize,
    models: Vec<M>,
}

/// The unvalidated file form of [`Decomposed`].
#[derive(Deserialize)]
struct DecomposedRepr<M> {
    format: String,
    version: u32,
    blocks: Blocks,
    ranges: Vec<(f64, f64)>,
    reference: Vec<f64>,
    prefix: Vec<f64>,
    projection: OutputProjection,
    #[serde(default)]
    decomposition: DecompositionKind,
    samples: usize,
    models: Vec<M>,
}

impl<M: PoseModel> TryFrom<DecomposedRepr<M>> for Decomposed<M> {
    type Error = CoreError;
    fn try_from(r: DecomposedRepr<M>) -> Result<Self> {
        if r.format != MODEL_FORMAT {
            return Err(CoreError::InvalidModel(format!(
                "format is {:?}, expected {MODEL_FORMAT:?}",
                r.format
            )));
        }
        if r.version != MODEL_VERSION {
            return Err(CoreError::InvalidModel(format!(
                "version {} is not supported (this build reads version {MODEL_VERSION})",
                r.version
            )));
        }
        Decomposed::from_parts(DecomposedParts {
            blocks: r.blocks,
            ranges: r.ranges,
            reference: r.reference,
            prefix: r.prefix,
            projection: r.projection,
            decomposition: r.decomposition,
            models: r.models,
            samples: r.samples,
        })
    }
}

/// A pose and its 6 × n geometric Jacobian.
///
/// Row order `[ω; v]` (the tangent order of `kinedec-lie`): rows 0–2 are the angular velocity
/// `ω` of the end effector, rows 3–5 the velocity `ṫ` of its origin, both expressed in the
/// **base frame**, per unit joint velocity: `Ṙ = [ω]× R`, `ṫ = v`. Column `c` is joint `c`.
/// This is the convention of `kinedec_dh::DhRobot::jacobian` too, so a learned Jacobian and
/// the true one compare entry by entry.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseJacobian {
    /// The predicted pose `base_T_ee`.
    pub pose: Se3,
    /// The 6 × n geometric Jacobian (rows `[ω; v]`, base frame; column `c` is joint `c`).
    pub jacobian: Matrix6xX<f64>,
}

impl PoseJacobian {
    /// Number of joints (columns).
    pub fn dof(&self) -> usize {
        self.jacobian.ncols()
    }

    /// Entry `(row, col)`, i.e. `jacobian[(row, col)]` (panics outside 6 × n).
    pub fn get(&self, row: usize, col: usize) -> f64 {
        self.jacobian[(row, col)]
    }
}

impl<M: PoseModel> Decomposed<M> {
    /// Builds a model from its parts, validating them: blocks cover the ranges, ranges finite,
    /// references inside them, one sub-model per block with the block's number of inputs.
    pub fn from_parts(p: DecomposedParts<M>) -> Result<Self> {
        let n = p.blocks.dof();
        if p.ranges.len() != n {
            return Err(CoreError::InvalidModel(format!(
                "blocks {:?} cover {n} joints but {} ranges are given",
                p.blocks.sizes(),
                p.ranges.len()
            )));
        }
        check_ranges(&p.ranges)?;
        check_inside("reference", &p.reference, &p.ranges)?;
        check_inside("prefix", &p.prefix, &p.ranges)?;
        if p.models.len() != p.blocks.len() {
            return Err(CoreError::InvalidModel(format!(
                "{} blocks but {} sub-models",
                p.blocks.len(),
                p.models.len()
            )));
        }
        for (j, (m, &k)) in p.models.iter().zip(p.blocks.sizes()).enumerate() {
            if m.dof() != k {
                return Err(CoreError::InvalidModel(format!(
                    "sub-model {j} has {} inputs, block {j} has {k} joints",
                    m.dof()
                )));
            }
        }
        Ok(Self {
            format: MODEL_FORMAT.into(),
            version: MODEL_VERSION,
            blocks: p.blocks,
            ranges: p.ranges,
            reference: p.reference,
            prefix: p.prefix,
            projection: p.projection,
            decomposition: p.decomposition,
            samples: p.samples,
            models: p.models,
        })
    }

    /// The parts (inverse of [`Decomposed::from_parts`]).
    pub fn into_parts(self) -> DecomposedParts<M> {
        DecomposedParts {
            blocks: self.blocks,
            ranges: self.ranges,
            reference: self.reference,
            prefix: self.prefix,
            projection: self.projection,
            decomposition: self.decomposition,
            models: self.models,
            samples: self.samples,
        }
    }

    /// Converts every sub-model (e.g. into a serialisable enum), re-validating.
    pub fn map_models<N: PoseModel>(self, f: impl FnMut(M) -> N) -> Result<Decomposed<N>> {
        let p = self.into_parts();
        Decomposed::from_parts(DecomposedParts {
            blocks: p.blocks,
            ranges: p.ranges,
            reference: p.reference,
            prefix: p.prefix,
            projection: p.projection,
            decomposition: p.decomposition,
            models: p.models.into_iter().map(f).collect(),
            samples: p.samples,
        })
    }

    /// Number of joints `n`.
    pub fn dof(&self) -> usize {
        self.blocks.dof()
    }
    /// The split of the joints.
    pub fn blocks(&self) -> &Blocks {
        &self.blocks
    }
    /// The joint ranges the model was learned on.
    pub fn ranges(&self) -> &[(f64, f64)] {
        &self.ranges
    }
    /// The reference configuration `θ̃`.
    pub fn reference(&self) -> &[f64] {
        &self.reference
    }
    /// The fixed prefix `θ̂` (suffix for the alternative decomposition).
    pub fn prefix(&self) -> &[f64] {
        &self.prefix
    }
    /// How block outputs are projected before the product.
    pub fn projection(&self) -> OutputProjection {
        self.projection
    }
    /// Changes the projection (e.g. to [`OutputProjection::None`] for the product-grid identity).
    pub fn set_projection(&mut self, projection: OutputProjection) {
        self.projection = projection;
    }
    /// Which decomposition the sub-models follow.
    pub fn decomposition(&self) -> DecompositionKind {
        self.decomposition
    }
    /// Robot movements (samples) spent on this model, reference movements included; online
    /// adaptation adds its samples.
    pub fn samples(&self) -> usize {
        self.samples
    }
    /// Overrides the sample count.
    pub fn set_samples(&mut self, samples: usize) {
        self.samples = samples;
    }
    /// The sub-models, one per block.
    pub fn models(&self) -> &[M] {
        &self.models
    }
    /// Mutable access to the sub-models (their number of inputs must not change).
    pub fn models_mut(&mut self) -> &mut [M] {
        &mut self.models
    }

    fn check_q(&self, q: &[f64]) -> Result<()> {
        let n = self.dof();
        if q.len() != n {
            return Err(CoreError::WrongLength {
                what: "joint vector".into(),
                got: q.len(),
                expected: n,
            });
        }
        for (joint, &value) in q.iter().enumerate() {
            if !value.is_finite() {
                return Err(CoreError::NonFinite {
                    what: format!("joint {joint}"),
                    value,
                });
            }
        }
        Ok(())
    }

    /// Raw outputs of every block at `q` (unprojected).
    pub fn block_outputs_raw(&self, q: &[f64]) -> Result<Vec<Vec12>> {
        self.check_q(q)?;
        self.models
            .iter()
            .zip(self.blocks.ranges())
            .enumerate()
            .map(|(j, (m, r))| m.predict_raw(&q[r]).map_err(|e| e.in_block(j)))
            .collect()
    }

    /// Projected outputs `N1(θ_B1), …, Nd(θ_Bd)` at `q` (with `None`, Gram–Schmidt).
    pub fn block_poses(&self, q: &[f64]) -> Result<Vec<Se3>> {
        let p = self.projection.pose_projection();
        self.block_outputs_raw(q)?
            .iter()
            .enumerate()
            .map(|(j, v)| to_pose(v, p).map_err(|e| e.in_block(j)))
            .collect()
    }

    /// The composed pose `N1·…·Nd` at `q`. With [`OutputProjection::None`] the raw product is
    /// projected with Gram–Schmidt at the end.
    pub fn predict(&self, q: &[f64]) -> Result<Se3> {
        match self.projection {
            OutputProjection::None => Ok(to_pose(
                &self.predict_raw(q)?,
                kinedec_lie::Projection::GramSchmidt,
            )?),
            _ => Ok(self
                .block_poses(q)?
                .iter()
                .fold(Se3::identity(), |acc, n| acc * n)),
        }
    }

    /// The composed 12-vector at `q`: the product of projected block outputs, or with
    /// [`OutputProjection::None`] the raw affine product ([`kinedec_lie::compose_raw`]).
    pub fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        match self.projection {
            OutputProjection::None => {
                let raw = self.block_outputs_raw(q)?;
                let mut acc = Se3::identity().to_vec12();
                for v in &raw {
                    acc = compose_raw(&acc, v);
                }
                Ok(acc)
            }
            _ => Ok(self.predict(q)?.to_vec12()),
        }
    }

    /// [`Decomposed::predict`] for many joint vectors: each block evaluates all its inputs with
    /// [`PoseModel::predict_raw_batch`] (a GEMM for PSOMs), then the products are formed in
    /// parallel.
    pub fn predict_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Se3>> {
        for (i, q) in qs.iter().enumerate() {
            self.check_q(q).map_err(|e| e.at_sample(i))?;
        }
        let mut per_block: Vec<Vec<Vec12>> = Vec::with_capacity(self.models.len());
        for (j, (m, r)) in self.models.iter().zip(self.blocks.ranges()).enumerate() {
            let inputs: Vec<Vec<f64>> = qs.iter().map(|q| q[r.clone()].to_vec()).collect();
            let out = m.predict_raw_batch(&inputs).map_err(|e| e.in_block(j))?;
            if out.len() != qs.len() {
                return Err(CoreError::InvalidModel(format!(
                    "block {j}: batch prediction returned {} outputs for {} inputs",
                    out.len(),
                    qs.len()
                )));
            }
            per_block.push(out);
        }
        let projection = self.projection;
        (0..qs.len())
            .into_par_iter()
            .map(|i| {
                let result = match projection {
                    OutputProjection::None => {
                        let mut acc = Se3::identity().to_vec12();
                        for b in &per_block {
                            acc = compose_raw(&acc, &b[i]);
                        }
                        to_pose(&acc, kinedec_lie::Projection::GramSchmidt)
                    }
                    _ => {
                        let p = projection.pose_projection();
                        let mut acc = Se3::identity();
                        for (j, b) in per_block.iter().enumerate() {
                            acc = acc * to_pose(&b[i], p).map_err(|e| e.in_block(j))?;
                        }
                        Ok(acc)
                    }
                };
                result.map_err(|e| e.at_sample(i))
            })
            .collect()
    }

    /// The 12 × n Jacobian of [`Decomposed::predict_raw`] (rows in the [`Vec12`] layout,
    /// column `i` for joint `i`) by eq. 12:
    /// `∂N/∂θ_i = N1·…·∂Nj/∂θ_i·…·Nd` for joint `i` in block `j`, differentiating through the
    /// projection of each block output.
    pub fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        self.check_q(q)?;
        let n = self.dof();
        let d = self.blocks.len();
        let proj = self.projection;
        // Per block: value matrix (4×4) and derivative matrices per joint.
        let mut values: Vec<Matrix4<f64>> = Vec::with_capacity(d);
        let mut derivs: Vec<Vec<Matrix4<f64>>> = Vec::with_capacity(d);
        for (j, (m, r)) in self.models.iter().zip(self.blocks.ranges()).enumerate() {
            let rj = m.jacobian_raw(&q[r.clone()]).map_err(|e| e.in_block(j))?;
            let (value, dj) = block_matrices(proj, &rj, r.len()).map_err(|e| e.in_block(j))?;
            values.push(value);
            derivs.push(dj);
        }
        // Prefix and suffix products.
        let mut prefix = vec![Matrix4::identity(); d + 1];
        for j in 0..d {
            prefix[j + 1] = prefix[j] * values[j];
        }
        let mut suffix = vec![Matrix4::identity(); d + 1];
        for j in (0..d).rev() {
            suffix[j] = values[j] * suffix[j + 1];
        }
        let mut jac = Matrix12xX::zeros(n);
        let mut col = 0;
        for j in 0..d {
            for dm in &derivs[j] {
                let full = to_vec12(&(prefix[j] * dm * suffix[j + 1]));
                jac.column_mut(col).copy_from_slice(&full);
                col += 1;
            }
        }
        Ok(RawJacobian {
            value: to_vec12(&prefix[d]),
            jacobian: jac,
        })
    }

    /// The pose and its 6 × n geometric Jacobian (rows `[ω; v]`, base frame; see
    /// [`PoseJacobian`]), from [`Decomposed::jacobian_raw`].
    pub fn jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        let raw = self.jacobian_raw(q)?;
        let n = self.dof();
        let pose = to_pose(&raw.value, self.projection.pose_projection())?;
        let rt = pose.rotation().transpose();
        let mut jac = Matrix6xX::zeros(n);
        for c in 0..n {
            let col = raw.column(c);
            let dr: Matrix3<f64> = raw_rotation(&col);
            let w = so3::vee(&(dr * rt));
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&w);
            jac.fixed_view_mut::<3, 1>(3, c)
                .copy_from(&raw_translation(&col));
        }
        Ok(PoseJacobian {
            pose,
            jacobian: jac,
        })
    }
}

impl<M: PoseModel + Serialize + serde::de::DeserializeOwned> Decomposed<M> {
    /// The model as pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| CoreError::InvalidModel(format!("cannot serialise: {e}")))
    }

    /// Reads and validates a model from JSON.
    pub fn from_json(s: &str) -> Result<Self> {
        serde_json::from_str(s).map_err(|e| CoreError::InvalidModel(e.to_string()))
    }

    /// Writes the model to `path` as JSON.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        let path = path.as_ref();
        std::fs::write(path, self.to_json()?).map_err(|e| CoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }

    /// Reads and validates a model file.
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self> {
        let path = path.as_ref();
        let s = std::fs::read_to_string(path).map_err(|e| CoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        Self::from_json(&s).map_err(|e| CoreError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    }
}
