//! [`Decomposed`]: the composed model `N(θ) = N1(θ_B1)·…·Nd(θ_Bd)`, its prediction, Jacobian
//! (eq. 12) and file format.

use kinedec_lie::{
    Matrix3, Matrix4, Se3, Vec12, compose_raw, raw_rotation, raw_translation, so3, to_vec12,
};
use nalgebra::Matrix6xX;
use rayon::prelude::*;
use serde::{Deserialize, Serialize, Serializer};

use crate::blocks::{check_inside, check_ranges};
use crate::free::Observed;
use crate::model::{Matrix12xX, PoseModel, RawJacobian};
use crate::project::{OutputProjection, block_matrices_into, to_pose};
use crate::{Blocks, CoreError, Result};

/// The format tag written into every model file.
pub const MODEL_FORMAT: &str = "kinedec-decomposed";
/// The model file version this build writes: 2, with a checksum of every block's weights
/// (`checksums`). Version 1 files (no checksums, written by earlier builds) still load; newer
/// versions are refused.
pub const MODEL_VERSION: u32 = 2;
/// The oldest model file version this build reads (1: no checksums).
pub const MODEL_VERSION_OLDEST: u32 = 1;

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
/// blocks, ranges, references, projection, the sample count, one checksum per block and the
/// sub-models (with their learner kinds when `M` is a tagged enum); loading validates all of it.
///
/// **Checksums** (version 2): `checksums[j]` is `"fnv1a64:"` and the 16 hex digits of the
/// FNV-1a 64-bit hash of sub-model `j` serialised as compact JSON (its canonical bytes: every
/// weight written in the shortest form that reads back to the same `f64`). A file whose block
/// does not hash to its checksum was edited by hand or damaged in transit and is refused, naming
/// the block. Version 1 files carry no checksums and load unchecked; a version newer than
/// [`MODEL_VERSION`] is refused with both versions in the message; unknown top-level fields are
/// refused.
#[derive(Debug, Clone, Deserialize)]
#[serde(
    try_from = "DecomposedRepr<M>",
    bound(deserialize = "M: Deserialize<'de> + Serialize + PoseModel")
)]
pub struct Decomposed<M> {
    blocks: Blocks,
    ranges: Vec<(f64, f64)>,
    reference: Vec<f64>,
    prefix: Vec<f64>,
    projection: OutputProjection,
    decomposition: DecompositionKind,
    samples: usize,
    observed: Observed,
    models: Vec<M>,
}

/// The file form of [`Decomposed`] as written: the fields in file order, checksums computed.
#[derive(Serialize)]
struct DecomposedOut<'a, M> {
    format: &'a str,
    version: u32,
    blocks: &'a Blocks,
    ranges: &'a [(f64, f64)],
    reference: &'a [f64],
    prefix: &'a [f64],
    projection: OutputProjection,
    decomposition: DecompositionKind,
    samples: usize,
    #[serde(skip_serializing_if = "Observed::is_pose")]
    observed: &'a Observed,
    checksums: Vec<String>,
    models: &'a [M],
}

impl<M: Serialize> Serialize for Decomposed<M> {
    fn serialize<S: Serializer>(&self, serializer: S) -> std::result::Result<S::Ok, S::Error> {
        let checksums = self
            .models
            .iter()
            .map(block_checksum)
            .collect::<Result<Vec<_>>>()
            .map_err(serde::ser::Error::custom)?;
        DecomposedOut {
            format: MODEL_FORMAT,
            version: MODEL_VERSION,
            blocks: &self.blocks,
            ranges: &self.ranges,
            reference: &self.reference,
            prefix: &self.prefix,
            projection: self.projection,
            decomposition: self.decomposition,
            samples: self.samples,
            observed: &self.observed,
            checksums,
            models: &self.models,
        }
        .serialize(serializer)
    }
}

/// The checksum of one sub-model: FNV-1a 64 of its compact JSON, as `fnv1a64:<16 hex digits>`.
fn block_checksum<M: Serialize>(model: &M) -> Result<String> {
    use std::hash::Hasher;
    let bytes = serde_json::to_vec(model)
        .map_err(|e| CoreError::InvalidModel(format!("cannot serialise a sub-model: {e}")))?;
    let mut hasher = fnv::FnvHasher::default();
    hasher.write(&bytes);
    Ok(format!("fnv1a64:{:016x}", hasher.finish()))
}

/// The unvalidated file form of [`Decomposed`].
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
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
    #[serde(default)]
    observed: Observed,
    #[serde(default)]
    checksums: Option<Vec<String>>,
    models: Vec<M>,
}

/// The format tag and version of a model file, read before the rest so that a newer file is
/// refused for its version (not for a field this build does not know).
#[derive(Deserialize)]
struct FormatProbe {
    format: Option<String>,
    version: Option<u32>,
}

fn check_format(format: &str, version: u32) -> Result<()> {
    if format != MODEL_FORMAT {
        return Err(CoreError::InvalidModel(format!(
            "format is {format:?}, expected {MODEL_FORMAT:?}"
        )));
    }
    if version > MODEL_VERSION {
        return Err(CoreError::InvalidModel(format!(
            "written by a newer kinedec: format version {version}, this build reads ≤ {MODEL_VERSION}"
        )));
    }
    if version < MODEL_VERSION_OLDEST {
        return Err(CoreError::InvalidModel(format!(
            "format version {version} is not supported (this build reads {MODEL_VERSION_OLDEST} to {MODEL_VERSION})"
        )));
    }
    Ok(())
}

impl<M: PoseModel + Serialize> TryFrom<DecomposedRepr<M>> for Decomposed<M> {
    type Error = CoreError;
    fn try_from(r: DecomposedRepr<M>) -> Result<Self> {
        check_format(&r.format, r.version)?;
        match (r.version, &r.checksums) {
            (1, None) => {}
            (1, Some(_)) => {
                return Err(CoreError::InvalidModel(
                    "a version 1 file has no checksums; this one has (edited by hand?)".into(),
                ));
            }
            (_, None) => {
                return Err(CoreError::InvalidModel(format!(
                    "version {} needs a checksum per block and the file has none: it was edited by hand or damaged in transit",
                    r.version
                )));
            }
            (_, Some(sums)) => {
                if sums.len() != r.models.len() {
                    return Err(CoreError::InvalidModel(format!(
                        "{} checksums for {} sub-models: the file was edited by hand or damaged in transit",
                        sums.len(),
                        r.models.len()
                    )));
                }
                for (j, (m, stored)) in r.models.iter().zip(sums).enumerate() {
                    let computed = block_checksum(m)?;
                    if &computed != stored {
                        return Err(CoreError::InvalidModel(format!(
                            "block {}: its weights hash to {computed}, the file says {stored}: the file was edited by hand or damaged in transit",
                            j + 1
                        )));
                    }
                }
            }
        }
        let mut model = Decomposed::from_parts(DecomposedParts {
            blocks: r.blocks,
            ranges: r.ranges,
            reference: r.reference,
            prefix: r.prefix,
            projection: r.projection,
            decomposition: r.decomposition,
            models: r.models,
            samples: r.samples,
        })?;
        model.set_observed(r.observed)?;
        Ok(model)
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
                    "sub-model {} has {} inputs, its block has {k} joints",
                    j + 1,
                    m.dof()
                )));
            }
        }
        Ok(Self {
            blocks: p.blocks,
            ranges: p.ranges,
            reference: p.reference,
            prefix: p.prefix,
            projection: p.projection,
            decomposition: p.decomposition,
            samples: p.samples,
            observed: Observed::Pose,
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

    /// Converts every sub-model (e.g. into a serialisable enum), re-validating; what was
    /// observed ([`Decomposed::observed`]) is kept.
    pub fn map_models<N: PoseModel>(self, f: impl FnMut(M) -> N) -> Result<Decomposed<N>> {
        let observed = self.observed.clone();
        let p = self.into_parts();
        let mut model = Decomposed::from_parts(DecomposedParts {
            blocks: p.blocks,
            ranges: p.ranges,
            reference: p.reference,
            prefix: p.prefix,
            projection: p.projection,
            decomposition: p.decomposition,
            models: p.models.into_iter().map(f).collect(),
            samples: p.samples,
        })?;
        model.observed = observed;
        Ok(model)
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
    /// What the training data observed: full poses (the default, and what every model file
    /// written before this field existed holds) or positions only (docs/THEORY.md §12).
    pub fn observed(&self) -> &Observed {
        &self.observed
    }
    /// Records what the training data observed. Positions-only models need the raw affine
    /// product ([`OutputProjection::None`]), which this sets; at most
    /// [`crate::MAX_REFLECTORS`] finite reflector offsets.
    pub fn set_observed(&mut self, observed: Observed) -> Result<()> {
        if let Observed::Positions { points } = &observed {
            if points.is_empty() || points.len() > crate::MAX_REFLECTORS {
                return Err(CoreError::InvalidModel(format!(
                    "a positions-only model has 1 to {} reflectors, not {}",
                    crate::MAX_REFLECTORS,
                    points.len()
                )));
            }
            if let Some(v) = points.iter().flatten().find(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite {
                    what: "reflector offset".into(),
                    value: *v,
                });
            }
            self.projection = OutputProjection::None;
        }
        self.observed = observed;
        Ok(())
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
                    what: format!("joint {}", joint + 1),
                    value,
                });
            }
        }
        Ok(())
    }

    /// Raw outputs of every block at `q` (unprojected).
    pub fn block_outputs_raw(&self, q: &[f64]) -> Result<Vec<Vec12>> {
        self.check_q(q)?;
        self.raw_outputs(q).collect()
    }

    /// Each block's raw output at `q` in turn, without collecting them (`q` checked by the
    /// caller; an error names its block).
    fn raw_outputs<'a>(&'a self, q: &'a [f64]) -> impl Iterator<Item = Result<Vec12>> + 'a {
        self.models
            .iter()
            .zip(self.blocks.ranges_iter())
            .enumerate()
            .map(move |(j, (m, r))| m.predict_raw(&q[r]).map_err(|e| e.in_block(j)))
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
    /// projected with Gram–Schmidt at the end. Allocates nothing (a learner's own scratch aside).
    pub fn predict(&self, q: &[f64]) -> Result<Se3> {
        match self.projection {
            OutputProjection::None => Ok(to_pose(
                &self.predict_raw(q)?,
                kinedec_lie::Projection::GramSchmidt,
            )?),
            _ => {
                self.check_q(q)?;
                let p = self.projection.pose_projection();
                let mut acc = Se3::identity();
                for (j, v) in self.raw_outputs(q).enumerate() {
                    acc = acc * to_pose(&v?, p).map_err(|e| e.in_block(j))?;
                }
                Ok(acc)
            }
        }
    }

    /// The composed 12-vector at `q`: the product of projected block outputs, or with
    /// [`OutputProjection::None`] the raw affine product ([`kinedec_lie::compose_raw`]).
    pub fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        match self.projection {
            OutputProjection::None => {
                self.check_q(q)?;
                let mut acc = Se3::identity().to_vec12();
                for v in self.raw_outputs(q) {
                    acc = compose_raw(&acc, &v?);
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
                    "block {}: batch prediction returned {} outputs for {} inputs",
                    j + 1,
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
        let mut ws = JacobianWorkspace::new();
        let value = self.raw_columns(&mut ws, q)?;
        Ok(RawJacobian {
            value,
            jacobian: Matrix12xX::from_column_slice(&ws.columns),
        })
    }

    /// Eq. 12 into `ws.columns` (12 × n, column-major); returns the composed raw value.
    fn raw_columns(&self, ws: &mut JacobianWorkspace, q: &[f64]) -> Result<Vec12> {
        self.check_q(q)?;
        let n = self.dof();
        let d = self.blocks.len();
        let proj = self.projection;
        ws.prepare(n, d, self.blocks.sizes().iter().copied().max().unwrap_or(0));
        // Per block: value matrix (4×4) and derivative matrices per joint.
        for (j, (m, r)) in self
            .models
            .iter()
            .zip(self.blocks.ranges_iter())
            .enumerate()
        {
            let k = r.len();
            let mut value = [0.0; 12];
            let raw = &mut ws.raw[..12 * k];
            m.jacobian_raw_into(&q[r.clone()], &mut value, raw)
                .map_err(|e| e.in_block(j))?;
            let raw = &ws.raw[..12 * k];
            let column = |c: usize| -> Vec12 { std::array::from_fn(|row| raw[row * k + c]) };
            ws.values[j] = block_matrices_into(proj, &value, column, &mut ws.derivs[r.clone()])
                .map_err(|e| e.in_block(j))?;
        }
        // Prefix and suffix products; the identity at either end is never multiplied (nor is
        // `suffix[0]`, the whole product, formed: only `suffix[1..=d]` is used).
        ws.prefix[0] = Matrix4::identity();
        for j in 0..d {
            ws.prefix[j + 1] = if j == 0 {
                ws.values[0]
            } else {
                ws.prefix[j] * ws.values[j]
            };
        }
        ws.suffix[d] = Matrix4::identity();
        for j in (1..d).rev() {
            ws.suffix[j] = if j + 1 == d {
                ws.values[j]
            } else {
                ws.values[j] * ws.suffix[j + 1]
            };
        }
        for (j, r) in self.blocks.ranges_iter().enumerate() {
            for col in r {
                let mut m = ws.derivs[col];
                if j > 0 {
                    m = ws.prefix[j] * m;
                }
                if j + 1 < d {
                    m *= ws.suffix[j + 1];
                }
                ws.columns[12 * col..12 * (col + 1)].copy_from_slice(&to_vec12(&m));
            }
        }
        Ok(to_vec12(&ws.prefix[d]))
    }

    /// The pose and its 6 × n geometric Jacobian (rows `[ω; v]`, base frame; see
    /// [`PoseJacobian`]), from [`Decomposed::jacobian_raw`].
    pub fn jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        let mut out = PoseJacobian {
            pose: Se3::identity(),
            jacobian: Matrix6xX::zeros(self.dof()),
        };
        self.jacobian_with(&mut JacobianWorkspace::new(), q, &mut out)?;
        Ok(out)
    }

    /// [`Decomposed::jacobian`] into `out`, with scratch from `ws`: once `ws` has grown and
    /// `out` has `n` columns, nothing is allocated (for control loops and IK; with learners that
    /// override [`PoseModel::jacobian_raw_into`], as the PSOM adapter does). The same values as
    /// [`Decomposed::jacobian`], bit for bit.
    pub fn jacobian_with(
        &self,
        ws: &mut JacobianWorkspace,
        q: &[f64],
        out: &mut PoseJacobian,
    ) -> Result<()> {
        let value = self.raw_columns(ws, q)?;
        let n = self.dof();
        let pose = to_pose(&value, self.projection.pose_projection())?;
        let rt = pose.rotation().transpose();
        if out.jacobian.ncols() != n {
            out.jacobian = Matrix6xX::zeros(n);
        }
        for c in 0..n {
            let col: Vec12 = std::array::from_fn(|r| ws.columns[12 * c + r]);
            let dr: Matrix3<f64> = raw_rotation(&col);
            let w = so3::vee(&(dr * rt));
            out.jacobian.fixed_view_mut::<3, 1>(0, c).copy_from(&w);
            out.jacobian
                .fixed_view_mut::<3, 1>(3, c)
                .copy_from(&raw_translation(&col));
        }
        out.pose = pose;
        Ok(())
    }
}

/// Scratch of [`Decomposed::jacobian_with`]: block value and derivative matrices, their prefix
/// and suffix products and the composed raw Jacobian. It grows to the largest model it has
/// served and is then reused without allocating; not shared between threads.
#[derive(Debug, Clone, Default)]
pub struct JacobianWorkspace {
    /// One block's raw 12 × k Jacobian, row-major.
    raw: Vec<f64>,
    /// Block value matrices, one per block.
    values: Vec<Matrix4<f64>>,
    /// Block derivative matrices, one per joint.
    derivs: Vec<Matrix4<f64>>,
    /// `prefix[j] = N1·…·Nj` (`prefix[0] = I`).
    prefix: Vec<Matrix4<f64>>,
    /// `suffix[j] = Nj+1·…·Nd` (`suffix[d] = I`).
    suffix: Vec<Matrix4<f64>>,
    /// The composed raw Jacobian, 12 × n column-major.
    columns: Vec<f64>,
}

impl JacobianWorkspace {
    /// An empty workspace; it grows on first use.
    pub fn new() -> Self {
        Self::default()
    }

    /// Sizes every buffer for `n` joints in `d` blocks of at most `k_max` joints (growing only).
    fn prepare(&mut self, n: usize, d: usize, k_max: usize) {
        fn at_least<T: Clone>(v: &mut Vec<T>, len: usize, fill: T) {
            if v.len() < len {
                v.resize(len, fill);
            }
        }
        at_least(&mut self.raw, 12 * k_max, 0.0);
        at_least(&mut self.values, d, Matrix4::zeros());
        at_least(&mut self.derivs, n, Matrix4::zeros());
        at_least(&mut self.prefix, d + 1, Matrix4::zeros());
        at_least(&mut self.suffix, d + 1, Matrix4::zeros());
        self.columns.resize(12 * n, 0.0);
    }
}

impl<M: PoseModel + Serialize + serde::de::DeserializeOwned> Decomposed<M> {
    /// The model as pretty JSON.
    pub fn to_json(&self) -> Result<String> {
        serde_json::to_string_pretty(self)
            .map_err(|e| CoreError::InvalidModel(format!("cannot serialise: {e}")))
    }

    /// Reads and validates a model from JSON (see [`Decomposed`] for versions and checksums).
    pub fn from_json(s: &str) -> Result<Self> {
        let invalid = |e: serde_json::Error| {
            let text = e.to_string();
            // Errors of our own validation arrive through serde already prefixed.
            CoreError::InvalidModel(
                text.strip_prefix("invalid model: ")
                    .unwrap_or(&text)
                    .to_string(),
            )
        };
        if let Ok(FormatProbe {
            format: Some(format),
            version: Some(version),
        }) = serde_json::from_str::<FormatProbe>(s)
        {
            check_format(&format, version)?;
        }
        serde_json::from_str(s).map_err(invalid)
    }

    /// Writes the model to `path` as JSON, atomically ([`crate::atomic::write_atomic`]): a
    /// failed or interrupted save leaves the previous file as it was, so a model file is
    /// never half-written even when the model being saved was read from it.
    pub fn save(&self, path: impl AsRef<std::path::Path>) -> Result<()> {
        let path = path.as_ref();
        crate::atomic::write_atomic(path, self.to_json()?.as_bytes()).map_err(|e| CoreError::Io {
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checksums_are_fnv1a_64_of_the_compact_json() {
        // Published FNV-1a 64 test vectors: "" and "a" (the JSON string "a" is `"a"`).
        assert_eq!(block_checksum(&()).unwrap(), "fnv1a64:5b9bc4ba528108e4"); // `null`, computed independently
        let mut h = fnv::FnvHasher::default();
        std::hash::Hasher::write(&mut h, b"a");
        assert_eq!(std::hash::Hasher::finish(&h), 0xaf63dc4c8601ec8c);
        assert_eq!(
            std::hash::Hasher::finish(&fnv::FnvHasher::default()),
            0xcbf29ce484222325
        );
    }
}
