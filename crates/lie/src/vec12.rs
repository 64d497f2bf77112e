//! The 12-vector layout of learner outputs ([`Vec12`]) and its matrix forms: the raw 3×3
//! block, the raw 4×4 affine map, the 4×4 form of a derivative, the way back, and the raw
//! affine product.
//!
//! Learners predict the 12 free entries of a homogeneous matrix, rotation row-major then
//! translation: `[r00 r01 r02 r10 r11 r12 r20 r21 r22 tx ty tz]`. A prediction is in general
//! not a rigid motion, so nothing here projects or checks: these are the plain linear-algebra
//! views that the composition of learned blocks and its Jacobian (eq. 12) work with. A
//! derivative `∂v/∂θ` of a 12-vector uses the same layout; its 4×4 form has a zero last row
//! ([`raw_derivative`]), where a value's has `[0 0 0 1]` ([`raw_affine`]).

use nalgebra::{Matrix3, Matrix4, Vector3};

use crate::Vec12;

/// The raw (unprojected) 3×3 block of a 12-vector: entries 0–8, row-major.
///
/// ```
/// use kinedec_lie::{Matrix3, raw_rotation};
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
/// assert_eq!(raw_rotation(&v), Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0));
/// ```
pub fn raw_rotation(v: &Vec12) -> Matrix3<f64> {
    Matrix3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8])
}

/// The translation part of a 12-vector: entries 9–11.
///
/// ```
/// use kinedec_lie::{Vector3, raw_translation};
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
/// assert_eq!(raw_translation(&v), Vector3::new(10.0, 11.0, 12.0));
/// ```
pub fn raw_translation(v: &Vec12) -> Vector3<f64> {
    Vector3::new(v[9], v[10], v[11])
}

/// The 12-vector of a 3×3 block and a translation (the block row-major, then the translation).
///
/// ```
/// use kinedec_lie::{Matrix3, Vector3, raw_rotation, raw_translation, vec12_from_parts};
/// let (r, t) = (Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0), Vector3::new(0.1, 0.2, 0.3));
/// let v = vec12_from_parts(&r, &t);
/// assert_eq!((raw_rotation(&v), raw_translation(&v)), (r, t));
/// ```
pub fn vec12_from_parts(r: &Matrix3<f64>, t: &Vector3<f64>) -> Vec12 {
    [
        r[(0, 0)],
        r[(0, 1)],
        r[(0, 2)],
        r[(1, 0)],
        r[(1, 1)],
        r[(1, 2)],
        r[(2, 0)],
        r[(2, 1)],
        r[(2, 2)],
        t.x,
        t.y,
        t.z,
    ]
}

/// The 4×4 affine matrix of a raw 12-vector `[A | a; 0 0 0 1]` (no projection: `A` need not be
/// a rotation).
///
/// ```
/// use kinedec_lie::{Se3, Vector3, raw_affine};
/// let pose = Se3::from_rotation_x(0.3) * Se3::from_translation(Vector3::new(1.0, 2.0, 3.0));
/// assert_eq!(raw_affine(&pose.to_vec12()), pose.to_homogeneous());
/// ```
pub fn raw_affine(v: &Vec12) -> Matrix4<f64> {
    let mut m = raw_derivative(v);
    m[(3, 3)] = 1.0;
    m
}

/// The 4×4 matrix of a derivative 12-vector `[dA | da; 0 0 0 0]`: the tangent of
/// [`raw_affine`], whose last row is constant.
///
/// ```
/// use kinedec_lie::{raw_affine, raw_derivative};
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
/// let d = raw_derivative(&v);
/// assert!(d.row(3).iter().all(|&x| x == 0.0));
/// assert_eq!(d.fixed_view::<3, 4>(0, 0), raw_affine(&v).fixed_view::<3, 4>(0, 0));
/// ```
pub fn raw_derivative(v: &Vec12) -> Matrix4<f64> {
    Matrix4::new(
        v[0], v[1], v[2], v[9], v[3], v[4], v[5], v[10], v[6], v[7], v[8], v[11], 0.0, 0.0, 0.0,
        0.0,
    )
}

/// The top three rows of a 4×4 matrix in the [`Vec12`] layout (the last row is not read):
/// the inverse of both [`raw_affine`] and [`raw_derivative`].
///
/// ```
/// use kinedec_lie::{raw_affine, raw_derivative, to_vec12};
/// let v = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0];
/// assert_eq!(to_vec12(&raw_affine(&v)), v);
/// assert_eq!(to_vec12(&raw_derivative(&v)), v);
/// ```
pub fn to_vec12(m: &Matrix4<f64>) -> Vec12 {
    vec12_from_parts(
        &m.fixed_view::<3, 3>(0, 0).into_owned(),
        &m.fixed_view::<3, 1>(0, 3).into_owned(),
    )
}

/// Composes two raw 12-vectors as affine maps `[A|a]·[B|b] = [AB | A b + a]`, with no
/// projection: the product of learned outputs *before* Gram–Schmidt (used by the
/// product-grid identity, `docs/THEORY.md` §9).
///
/// ```
/// use kinedec_lie::{compose_raw, raw_affine};
/// let a = [1.0, 2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 3.0, 1.0, 0.0, 0.0];
/// let b = [0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 2.0, 0.0];
/// assert_eq!(raw_affine(&compose_raw(&a, &b)), raw_affine(&a) * raw_affine(&b));
/// ```
pub fn compose_raw(a: &Vec12, b: &Vec12) -> Vec12 {
    let ra = raw_rotation(a);
    let r = ra * raw_rotation(b);
    let t = ra * raw_translation(b) + raw_translation(a);
    vec12_from_parts(&r, &t)
}
