//! [`OutputProjection`]: how raw block outputs become poses before they are multiplied, and
//! a block's value and derivative matrices under it (the pieces of eq. 12).
//!
//! The projections themselves, their derivatives and the 12-vector layout belong to
//! `kinedec-lie` ([`kinedec_lie::Projection`], [`kinedec_lie::raw_affine`], …); this module
//! only chooses among them and assembles them.

use kinedec_lie::{
    Matrix4, Projection, Se3, Vec12, raw_affine, raw_derivative, raw_rotation, raw_translation,
};
use serde::{Deserialize, Serialize};

use crate::model::RawJacobian;
use crate::{CoreError, Result};

/// How each block's raw 12-vector is turned into a pose before the product `N1·…·Nd`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OutputProjection {
    /// Gram–Schmidt on the columns x, y, z (the paper's choice, the default).
    #[default]
    GramSchmidt,
    /// The nearest rotation (polar decomposition).
    Polar,
    /// No projection: raw affine composition of the block outputs (see
    /// [`kinedec_lie::compose_raw`]); the final product is projected with Gram–Schmidt only
    /// where a pose is required. This is what the product-grid identity of docs/THEORY.md §9 needs.
    None,
}

impl OutputProjection {
    /// Every projection, in the order of help texts.
    pub const ALL: [OutputProjection; 3] = [
        OutputProjection::GramSchmidt,
        OutputProjection::Polar,
        OutputProjection::None,
    ];

    /// The name model files, requests and the front ends use: `gram-schmidt`, `polar`, `none`.
    pub fn name(self) -> &'static str {
        match self {
            OutputProjection::GramSchmidt => "gram-schmidt",
            OutputProjection::Polar => "polar",
            OutputProjection::None => "none",
        }
    }

    /// The projection called `name` ([`OutputProjection::name`]), if any.
    ///
    /// ```
    /// use kinedec_core::OutputProjection;
    /// for p in OutputProjection::ALL {
    ///     assert_eq!(OutputProjection::from_name(p.name()), Some(p));
    ///     assert_eq!(serde_json::to_string(&p)?, format!("\"{}\"", p.name()));
    /// }
    /// assert_eq!(OutputProjection::from_name("svd"), None);
    /// # Ok::<(), serde_json::Error>(())
    /// ```
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The projection used where a rigid pose is required (`None` falls back to Gram–Schmidt).
    pub fn pose_projection(self) -> Projection {
        match self {
            OutputProjection::Polar => Projection::Polar,
            _ => Projection::GramSchmidt,
        }
    }
}

/// Projects a raw 12-vector to a pose with `p` (errors on non-finite entries).
pub(crate) fn to_pose(v: &Vec12, p: Projection) -> Result<Se3> {
    Ok(Se3::from_vec12(v, p)?)
}

/// A block output as a 4×4 matrix under `projection` (projected pose, or the raw affine map for
/// `None`) and its derivative matrices, one per input, with the projection's derivative chained
/// in: the pieces of eq. 12. Checks that the Jacobian has `k` columns.
pub(crate) fn block_matrices(
    projection: OutputProjection,
    rj: &RawJacobian,
    k: usize,
) -> Result<(Matrix4<f64>, Vec<Matrix4<f64>>)> {
    if rj.dof() != k {
        return Err(CoreError::InvalidModel(format!(
            "Jacobian has {} columns, expected {k}",
            rj.dof()
        )));
    }
    let mut derivs = vec![Matrix4::zeros(); k];
    let value = block_matrices_into(projection, &rj.value, |c| rj.column(c), &mut derivs)?;
    Ok((value, derivs))
}

/// [`block_matrices`] without allocating: `column(c)` gives `∂value/∂q_c`, the derivative
/// matrices go to `derivs` (one per input), the value matrix is returned.
pub(crate) fn block_matrices_into(
    projection: OutputProjection,
    value: &Vec12,
    column: impl Fn(usize) -> Vec12,
    derivs: &mut [Matrix4<f64>],
) -> Result<Matrix4<f64>> {
    match projection {
        OutputProjection::None => {
            for (c, dm) in derivs.iter_mut().enumerate() {
                *dm = raw_derivative(&column(c));
            }
            Ok(raw_affine(value))
        }
        _ => {
            let p = projection.pose_projection();
            let pose = to_pose(value, p)?.to_homogeneous();
            let m3 = raw_rotation(value);
            for (c, dm) in derivs.iter_mut().enumerate() {
                let col = column(c);
                *dm = Matrix4::zeros();
                dm.fixed_view_mut::<3, 3>(0, 0)
                    .copy_from(&p.derivative(&m3, &raw_rotation(&col)));
                dm.fixed_view_mut::<3, 1>(0, 3)
                    .copy_from(&raw_translation(&col));
            }
            Ok(pose)
        }
    }
}
