//! [`OutputProjection`]: how raw block outputs become poses before they are multiplied.
//!
//! The projections themselves, their derivatives and the 12-vector layout belong to
//! `kinedec-lie` ([`kinedec_lie::Projection`], [`kinedec_lie::raw_affine`], …); this module
//! only chooses among them.

use kinedec_lie::{Projection, Se3, Vec12};
use serde::{Deserialize, Serialize};

use crate::Result;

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
    /// where a pose is required. This is what the product-grid identity of SPEC §9 needs.
    None,
}

impl OutputProjection {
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
