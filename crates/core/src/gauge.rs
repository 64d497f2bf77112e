//! The gauge freedom of a decomposition and the change of reference (Appendix A, eq. 24;
//! `docs/THEORY.md` §2): [`Gauged`] sub-models, [`Decomposed::gauge`] and
//! [`Decomposed::with_reference`].
//!
//! A composed model `N = N1·N2·…·Nd` is unchanged when constants are slipped between adjacent
//! blocks, `Nj ↦ C_{j−1}⁻¹·Nj·Cj` (`C0 = Cd = I`): the products telescope. Appendix A shows the
//! converse — every decomposition of the same kinematics into functions of the same joint
//! blocks is of that form — and in particular that learning with another reference `θ̃′`
//! gives sub-models related by such constants (eq. 24). What fixes the constants is the
//! normalisation that Algorithms 1–2 produce: with the forward decomposition every block after
//! the first is the identity at its reference, `Nj(θ̃_Bj) = I` for `j ≥ 2` (eq. 20, the first
//! block absorbs the rest); with the alternative one every block before the last is.
//!
//! So a model learned at `θ̃` can be re-expressed for any `θ̃′` without a single robot movement:
//! for the forward decomposition `C_j = N_{j+1}(θ̃′)·…·N_d(θ̃′)` (for two blocks
//! `K1(ζ; µ̃′) = N1(ζ)·N2(µ̃′)`, `K2(µ; µ̃′) = N2(µ̃′)⁻¹·N2(µ)`), for the alternative one
//! `C_j = (N_1(θ̃′)·…·N_j(θ̃′))⁻¹`.
//!
//! The constants are applied *after* each block's projection ([`Gauged`]), so the composed
//! model is unchanged to rounding whatever the learner predicts, even when its raw output is
//! far from a rotation (Gram–Schmidt commutes with a rotation on the left, not on the right).

use kinedec_lie::{Matrix4, Se3, Vec12, raw_affine, to_vec12};
use serde::{Deserialize, Serialize};

use crate::decomposed::{DecomposedParts, DecompositionKind};
use crate::model::{Matrix12xX, PoseModel, RawJacobian};
use crate::project::{OutputProjection, block_matrices, to_pose};
use crate::{CoreError, Decomposed, Result};

/// A sub-model with constant rigid motions on both sides of its (projected) output:
/// `left · P(inner(θ)) · right`, where `P` is the projection of [`Gauged::projection`] (for
/// [`OutputProjection::None`] the raw affine map, unprojected).
///
/// Built by [`Decomposed::gauge`] and [`Decomposed::with_reference`]; its raw output is a rigid
/// pose whenever the projection is not `None`, so the model that holds it projects it again
/// without change.
///
/// ```
/// use kinedec_core::{Gauged, OutputProjection, PoseModel, RawJacobian, Result};
/// use kinedec_lie::{Se3, Vec12, Vector3};
///
/// struct Fixed(Se3);
/// impl PoseModel for Fixed {
///     fn dof(&self) -> usize { 1 }
///     fn predict_raw(&self, _: &[f64]) -> Result<Vec12> { Ok(self.0.to_vec12()) }
///     fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
///         RawJacobian::from_row_major(self.predict_raw(q)?, &[0.0; 12])
///     }
/// }
/// let n = Se3::from_rotation_z(0.3);
/// let c = Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
/// let g = Gauged::new(Fixed(n), c.inverse(), c, OutputProjection::GramSchmidt);
/// let out = Se3::try_from_vec12(&g.predict_raw(&[0.0])?)?;
/// assert!((out.to_homogeneous() - (c.inverse() * n * c).to_homogeneous()).norm() < 1e-15);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Gauged<M> {
    inner: M,
    left: Se3,
    right: Se3,
    projection: OutputProjection,
}

impl<M> Gauged<M> {
    /// `left · P(inner) · right` with `P` from `projection`.
    pub fn new(inner: M, left: Se3, right: Se3, projection: OutputProjection) -> Self {
        Self {
            inner,
            left,
            right,
            projection,
        }
    }
    /// The wrapped sub-model.
    pub fn inner(&self) -> &M {
        &self.inner
    }
    /// The constant on the left, `C_{j−1}⁻¹`.
    pub fn left(&self) -> &Se3 {
        &self.left
    }
    /// The constant on the right, `C_j`.
    pub fn right(&self) -> &Se3 {
        &self.right
    }
    /// How the inner output is projected before the constants are applied.
    pub fn projection(&self) -> OutputProjection {
        self.projection
    }
    /// The wrapped sub-model, unwrapped.
    pub fn into_inner(self) -> M {
        self.inner
    }

    /// The inner output as a 4×4 matrix: projected, or the raw affine map for `None`.
    fn inner_matrix(&self, v: &Vec12) -> Result<Matrix4<f64>> {
        Ok(match self.projection {
            OutputProjection::None => raw_affine(v),
            p => to_pose(v, p.pose_projection())?.to_homogeneous(),
        })
    }

    fn wrap(&self, m: &Matrix4<f64>) -> Vec12 {
        to_vec12(&(self.left.to_homogeneous() * m * self.right.to_homogeneous()))
    }
}

impl<M: PoseModel> PoseModel for Gauged<M> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        let v = self.inner.predict_raw(q)?;
        Ok(self.wrap(&self.inner_matrix(&v)?))
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        let raw = self.inner.jacobian_raw(q)?;
        let k = self.inner.dof();
        let (value, derivs) = block_matrices(self.projection, &raw, k)?;
        let (left, right) = (self.left.to_homogeneous(), self.right.to_homogeneous());
        let mut jacobian = Matrix12xX::zeros(k);
        for (c, dm) in derivs.iter().enumerate() {
            // The constants are affine: their derivative is left · dM · right.
            jacobian
                .column_mut(c)
                .copy_from_slice(&to_vec12(&(left * dm * right)));
        }
        Ok(RawJacobian {
            value: self.wrap(&value),
            jacobian,
        })
    }

    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        self.inner
            .predict_raw_batch(qs)?
            .iter()
            .enumerate()
            .map(|(i, v)| {
                self.inner_matrix(v)
                    .map(|m| self.wrap(&m))
                    .map_err(|e| e.at_sample(i))
            })
            .collect()
    }

    /// Moves the inner model towards `left⁻¹ · target · right⁻¹` (the target seen from inside
    /// the constants). Exact for the raw output; with a projection the inner update is the
    /// learner's own (a raw step, then projected).
    fn update(&mut self, q: &[f64], target: &Vec12, rate: f64) -> Result<()> {
        let inner_target = to_vec12(
            &(self.left.inverse().to_homogeneous()
                * raw_affine(target)
                * self.right.inverse().to_homogeneous()),
        );
        self.inner.update(q, &inner_target, rate)
    }
}

impl<M: PoseModel> Decomposed<M> {
    /// The same composed model with gauge constants between adjacent blocks: block `j`
    /// (0-based) becomes `C_{j−1}⁻¹ · Nj · C_j` with `C_{−1} = C_{d−1} = I`, so `constants`
    /// holds the `d − 1` constants between blocks `0|1`, `1|2`, …. Predictions and Jacobians
    /// are unchanged (to rounding): the constants are applied after each block's projection
    /// ([`Gauged`]).
    ///
    /// ```
    /// use kinedec_core::{Blocks, Decomposed, DecomposedParts, DecompositionKind,
    ///     OutputProjection, PoseModel, RawJacobian, Result};
    /// use kinedec_lie::{Se3, Vec12, Vector3};
    ///
    /// struct Rz;
    /// impl PoseModel for Rz {
    ///     fn dof(&self) -> usize { 1 }
    ///     fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
    ///         Ok((Se3::from_rotation_z(q[0])
    ///             * Se3::from_translation(Vector3::new(1.0, 0.0, 0.0))).to_vec12())
    ///     }
    ///     fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
    ///         let (s, c) = q[0].sin_cos();
    ///         let mut jacobian = vec![0.0; 12];
    ///         (jacobian[0], jacobian[1], jacobian[3], jacobian[4]) = (-s, -c, c, -s);
    ///         (jacobian[9], jacobian[10]) = (-s, c);
    ///         RawJacobian::from_row_major(self.predict_raw(q)?, &jacobian)
    ///     }
    /// }
    /// let model = Decomposed::from_parts(DecomposedParts {
    ///     blocks: Blocks::from_sizes(&[1, 1])?,
    ///     ranges: vec![(-1.0, 1.0); 2],
    ///     reference: vec![0.0; 2],
    ///     prefix: vec![0.0; 2],
    ///     projection: OutputProjection::GramSchmidt,
    ///     decomposition: DecompositionKind::Forward,
    ///     models: vec![Rz, Rz],
    ///     samples: 0,
    /// })?;
    /// let q = [0.3, -0.6];
    /// let (before, first_block) = (model.predict(&q)?, model.block_poses(&q)?[0]);
    /// let c = Se3::from_rotation_x(1.2) * Se3::from_translation(Vector3::new(0.0, 2.0, 0.0));
    /// let gauged = model.gauge(&[c])?;
    /// assert!(gauged.predict(&q)?.translation_distance(&before) < 1e-14);
    /// // The blocks differ: the first is now N1·C, 2 m further.
    /// let moved = gauged.block_poses(&q)?[0].translation_distance(&first_block);
    /// assert!((moved - 2.0).abs() < 1e-14);
    /// # Ok::<(), kinedec_core::CoreError>(())
    /// ```
    pub fn gauge(self, constants: &[Se3]) -> Result<Decomposed<Gauged<M>>> {
        let d = self.blocks().len();
        if constants.len() + 1 != d {
            return Err(CoreError::WrongLength {
                what: "gauge constants".into(),
                got: constants.len(),
                expected: d - 1,
            });
        }
        let p = self.into_parts();
        let projection = p.projection;
        let models = p
            .models
            .into_iter()
            .enumerate()
            .map(|(j, m)| {
                let left = if j == 0 {
                    Se3::identity()
                } else {
                    constants[j - 1].inverse()
                };
                let right = constants.get(j).copied().unwrap_or_else(Se3::identity);
                Gauged::new(m, left, right, projection)
            })
            .collect();
        Decomposed::from_parts(DecomposedParts {
            blocks: p.blocks,
            ranges: p.ranges,
            reference: p.reference,
            prefix: p.prefix,
            projection,
            decomposition: p.decomposition,
            models,
            samples: p.samples,
        })
    }

    /// The `d − 1` gauge constants (see [`Decomposed::gauge`]) that re-express this model for
    /// the reference `new_reference` (eq. 24), from the block poses at `new_reference`:
    /// forward decomposition `C_j = N_{j+1}(θ̃′)·…·N_d(θ̃′)` (1-based), alternative
    /// `C_j = (N_1(θ̃′)·…·N_j(θ̃′))⁻¹`. The reference must lie inside the model's ranges.
    pub fn reference_gauge(&self, new_reference: &[f64]) -> Result<Vec<Se3>> {
        crate::blocks::check_inside("new reference", new_reference, self.ranges())?;
        let poses = self.block_poses(new_reference)?;
        let d = poses.len();
        Ok(match self.decomposition() {
            DecompositionKind::Forward => {
                // C_j (between 0-based blocks j and j+1) = N_{j+1}·…·N_{d−1} at θ̃′.
                let mut constants = vec![Se3::identity(); d - 1];
                let mut acc = Se3::identity();
                for j in (0..d - 1).rev() {
                    acc = poses[j + 1] * acc;
                    constants[j] = acc;
                }
                constants
            }
            DecompositionKind::Alternative => {
                let mut acc = Se3::identity();
                (0..d - 1)
                    .map(|j| {
                        acc = acc * poses[j];
                        acc.inverse()
                    })
                    .collect()
            }
        })
    }

    /// The model re-expressed for another reference `θ̃′` (Appendix A, eq. 24), with no robot
    /// movement: the same composed kinematics, with sub-models that are (for an exact model)
    /// the ones Algorithms 1–2 would learn at `θ̃′`. For the forward decomposition every block
    /// after the first is then the identity at `θ̃′`, for the alternative one every block
    /// before the last. The model's reference becomes `new_reference`; the prefix is kept (it
    /// does not enter the sub-models).
    ///
    /// For two blocks this is `N1′(ζ) = N1(ζ)·N2(µ̃′)`, `N2′(µ) = N2(µ̃′)⁻¹·N2(µ)`.
    pub fn with_reference(self, new_reference: &[f64]) -> Result<Decomposed<Gauged<M>>> {
        let constants = self.reference_gauge(new_reference)?;
        let mut p = self.gauge(&constants)?.into_parts();
        p.reference = new_reference.to_vec();
        Decomposed::from_parts(p)
    }
}
