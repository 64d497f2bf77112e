//! [`Affine`]: a rigid motion as plain arrays (three rotation columns and a translation), the
//! working type of the forward-kinematics inner loops in `kinedec-dh` and `kinedec-chain`.
//!
//! [`Se3`] goes through nalgebra and is the type of every public API; FK kernels update one
//! frame per joint and want the columns as arrays they can hand-specialise and lay out in
//! structure-of-arrays form. `Affine` is that layout, with exact conversions to and from
//! [`Se3`] and the one general product the kernels share. It performs no checks.

use crate::{Matrix3, Se3, Vector3};

/// A rigid motion as three rotation columns and a translation (no checks, no nalgebra).
///
/// `c[j][i]` is row `i` of rotation column `j`; `p` is the translation.
///
/// ```
/// use kinedec_lie::{Affine, Se3, Vector3};
/// let a = Se3::from_rotation_z(0.3) * Se3::from_translation(Vector3::new(1.0, 2.0, 3.0));
/// let b = Se3::from_rotation_x(-1.1);
/// let ab = Affine::from_se3(&a).mul(&Affine::from_se3(&b)).to_se3();
/// assert!((ab.to_homogeneous() - (a * b).to_homogeneous()).norm() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Affine {
    /// Rotation columns x, y, z.
    pub c: [[f64; 3]; 3],
    /// Translation.
    pub p: [f64; 3],
}

impl Affine {
    /// The identity motion.
    pub const IDENTITY: Affine = Affine {
        c: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        p: [0.0; 3],
    };

    /// The same motion as an [`Affine`] (exact: entries are copied).
    pub fn from_se3(t: &Se3) -> Self {
        let r = t.rotation();
        let p = t.translation();
        Affine {
            c: std::array::from_fn(|j| std::array::from_fn(|i| r[(i, j)])),
            p: [p.x, p.y, p.z],
        }
    }

    /// The same motion as an [`Se3`] (exact: entries are copied, nothing is checked).
    pub fn to_se3(self) -> Se3 {
        let [x, y, z] = self.c;
        Se3::from_parts_unchecked(
            Matrix3::new(
                x[0], y[0], z[0], //
                x[1], y[1], z[1], //
                x[2], y[2], z[2],
            ),
            Vector3::new(self.p[0], self.p[1], self.p[2]),
        )
    }

    /// `self · other`.
    #[inline(always)]
    pub fn mul(&self, other: &Affine) -> Affine {
        let apply = |v: &[f64; 3]| -> [f64; 3] {
            std::array::from_fn(|i| self.c[0][i] * v[0] + self.c[1][i] * v[1] + self.c[2][i] * v[2])
        };
        let c = [apply(&other.c[0]), apply(&other.c[1]), apply(&other.c[2])];
        let q = apply(&other.p);
        Affine {
            c,
            p: [q[0] + self.p[0], q[1] + self.p[1], q[2] + self.p[2]],
        }
    }
}
