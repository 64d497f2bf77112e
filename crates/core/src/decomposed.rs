//! [`Decomposed`]: the composed model `N(θ) = N1(θ_B1)·…·Nd(θ_Bd)`, its prediction, Jacobian
//! (eq. 12) and file format.

use kinedec_lie::{
    Matrix3, Matrix4, Se3, Vec12, compose_raw, raw_rotation, raw_translation, so3, to_vec12,
};
use nalgebra::Matrix6xX;
use rayon::prelude::*;
use serde::{Deserialize, Serialize, Serializer};

use crate::blocks::{check_inside, check_ranges};
use crate::model::{Matrix12xX, PoseModel, RawJacobian};
use crate::project::{OutputProjection, block_matrices, to_pose};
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
