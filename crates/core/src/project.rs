//! [`OutputProjection`]: how raw block outputs become poses before they are multiplied, and the
//! derivative of that projection (for the composed Jacobian).

use kinedec_lie::{Matrix3, Matrix4, Projection, Se3, Vec12, Vector3};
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

pub(crate) fn raw_rotation(v: &Vec12) -> Matrix3<f64> {
    Matrix3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
}

/// The 4×4 affine matrix of a raw 12-vector (last row `[0 0 0 1]`).
pub(crate) fn raw_affine(v: &Vec12) -> Matrix4<f64> {
    Matrix4::new(
        v[0], v[1], v[2], v[9], v[3], v[4], v[5], v[10], v[6], v[7], v[8], v[11], 0.0, 0.0, 0.0,
        1.0,
    )
}

/// The 4×4 matrix of a derivative 12-vector (last row zero).
pub(crate) fn raw_derivative(v: &Vec12) -> Matrix4<f64> {
    Matrix4::new(
        v[0], v[1], v[2], v[9], v[3], v[4], v[5], v[10], v[6], v[7], v[8], v[11], 0.0, 0.0, 0.0,
        0.0,
    )
}

/// The 12 top entries of a 4×4 matrix in the [`Vec12`] layout.
pub(crate) fn to_vec12(m: &Matrix4<f64>) -> Vec12 {
    [
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 0)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 0)],
        m[(2, 1)],
        m[(2, 2)],
        m[(0, 3)],
        m[(1, 3)],
        m[(2, 3)],
    ]
}

/// Directional derivative of [`kinedec_lie::gram_schmidt`] at `m` along `dm`.
fn gram_schmidt_derivative(m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Matrix3<f64> {
    let cx: Vector3<f64> = m.column(0).into_owned();
    let cy: Vector3<f64> = m.column(1).into_owned();
    let dcx: Vector3<f64> = dm.column(0).into_owned();
    let dcy: Vector3<f64> = dm.column(1).into_owned();
    let nx = cx.norm();
    if nx < 1e-12 {
        return Matrix3::zeros();
    }
    let x = cx / nx;
    let dx = (dcx - x * x.dot(&dcx)) / nx;
    let s = x.dot(&cy);
    let y_raw = cy - x * s;
    let ny = y_raw.norm();
    if ny < 1e-12 {
        return Matrix3::zeros();
    }
    let dy_raw = dcy - dx * s - x * (dx.dot(&cy) + x.dot(&dcy));
    let y = y_raw / ny;
    let dy = (dy_raw - y * y.dot(&dy_raw)) / ny;
    let dz = dx.cross(&y) + x.cross(&dy);
    Matrix3::from_columns(&[dx, dy, dz])
}

/// Directional derivative of the rotation projection `p` at `m` along `dm`.
pub(crate) fn projection_derivative(
    p: Projection,
    m: &Matrix3<f64>,
    dm: &Matrix3<f64>,
) -> Matrix3<f64> {
    match p {
        Projection::GramSchmidt => gram_schmidt_derivative(m, dm),
        // The polar factor's derivative needs a Sylvester solve; a central difference on the
        // 3×3 block is accurate to ~1e-10 and cheap.
        _ => {
            let scale = dm.norm();
            if scale == 0.0 {
                return Matrix3::zeros();
            }
            let h = 1e-6 * m.norm().max(1.0) / scale;
            (p.apply(&(m + dm * h)) - p.apply(&(m - dm * h))) / (2.0 * h)
        }
    }
}

/// The skew part `vee((W − Wᵀ)/2)` (kinedec-lie's `so3::vee`).
pub(crate) fn vee(w: &Matrix3<f64>) -> Vector3<f64> {
    kinedec_lie::so3::vee(w)
}

/// The rotation vector `log(R)` (kinedec-lie's `so3::log`).
pub(crate) fn so3_log(r: &Matrix3<f64>) -> Vector3<f64> {
    kinedec_lie::so3::log(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gram_schmidt_derivative_matches_finite_differences() {
        let m = Matrix3::new(1.1, 0.2, -0.3, 0.1, 0.9, 0.2, -0.2, 0.3, 1.2);
        let dm = Matrix3::new(0.3, -0.1, 0.2, 0.5, 0.1, -0.4, 0.2, 0.7, 0.1);
        for p in [Projection::GramSchmidt, Projection::Polar] {
            let d = projection_derivative(p, &m, &dm);
            let h = 1e-6;
            let fd = (p.apply(&(m + dm * h)) - p.apply(&(m - dm * h))) / (2.0 * h);
            assert!((d - fd).norm() < 1e-7, "{p:?}: {}", (d - fd).norm());
        }
    }

    #[test]
    fn so3_log_inverts_rotations() {
        for angle in [0.0, 1e-9, 0.4, 2.0, std::f64::consts::PI - 1e-7] {
            let axis = Vector3::new(0.3, -0.5, 0.8).normalize();
            let r =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            let w = so3_log(r.matrix());
            assert!((w - axis * angle).norm() < 1e-6, "angle {angle}: {w}");
        }
    }
}
