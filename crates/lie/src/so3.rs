//! SO(3): hat/vee, the exponential and logarithm of rotations, and their Jacobians.
//!
//! A rotation vector `ω ∈ R³` (axis times angle, radians) is the tangent of SO(3).
//! [`exp`] is Rodrigues' formula and [`log`] its inverse, returning angles in `[0, π]`.
//! Both are accurate for every input: a Taylor expansion replaces the ratios that become
//! `0/0` at small angles, and near `π` — where the skew part of `R` vanishes and no longer
//! determines the axis — [`log`] reads the axis from the symmetric part `(R + Rᵀ)/2`.
//!
//! The Jacobians relate a change of the rotation vector to a change of the rotation:
//!
//! * right: `exp(ω + δ) ≈ exp(ω) · exp(J_r(ω) δ)`,
//! * left:  `exp(ω + δ) ≈ exp(J_l(ω) δ) · exp(ω)`,
//!
//! with `J_l(ω) = J_r(−ω) = exp(ω) J_r(ω)`. `J_l` is also the matrix `V` that maps the
//! linear velocity to the translation in the SE(3) exponential. The inverses are singular at
//! `|ω| = 2π` (never reached by [`log`], whose angles stay in `[0, π]`).

use nalgebra::{Matrix3, Vector3};

/// Below this angle `sin θ / θ` is replaced by its Taylor series (error below `θ⁴/5040`).
const TAYLOR_ANGLE: f64 = 1e-3;

/// Below this angle the ratios that suffer cancellation (`θ − sin θ`, `1 − (θ/2) cot(θ/2)`)
/// are replaced by their Taylor series, truncated after the `θ⁶` term: truncation error and
/// the closed forms' rounding error (`≈ 6ε/θ²`) are both below `1e-13` relative here.
const SERIES_ANGLE: f64 = 0.15;

/// Above this angle (where `cos θ < −0.7`) [`log`] takes the axis from the symmetric part.
const NEAR_PI_COS: f64 = -0.7;

/// The skew-symmetric matrix `ω^` with `ω^ · x = ω × x`.
///
/// ```
/// use kinedec_lie::{so3, Vector3};
/// let w = Vector3::new(1.0, 2.0, 3.0);
/// let x = Vector3::new(-0.5, 0.25, 4.0);
/// assert!((so3::hat(&w) * x - w.cross(&x)).norm() < 1e-15);
/// assert_eq!(so3::vee(&so3::hat(&w)), w);
/// ```
pub fn hat(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// The vector of a skew-symmetric matrix, the inverse of [`hat`].
///
/// For a matrix that is not exactly skew-symmetric this returns the vector of its skew part,
/// `vee((M − Mᵀ)/2)`.
pub fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

/// `sin θ / θ`, accurate for all `θ ≥ 0`.
pub(crate) fn sinc(theta: f64) -> f64 {
    if theta < TAYLOR_ANGLE {
        let t2 = theta * theta;
        1.0 - t2 / 6.0 * (1.0 - t2 / 20.0)
    } else {
        theta.sin() / theta
    }
}

/// `(1 − cos θ) / θ²`, accurate for all `θ ≥ 0` (computed as `½ sinc²(θ/2)`, no cancellation).
pub(crate) fn one_minus_cos_over_sq(theta: f64) -> f64 {
    let s = sinc(0.5 * theta);
    0.5 * s * s
}

/// `(θ − sin θ) / θ³`, accurate for all `θ ≥ 0`.
pub(crate) fn theta_minus_sin_over_cube(theta: f64) -> f64 {
    let t2 = theta * theta;
    if theta < SERIES_ANGLE {
        1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0 - t2 * t2 * t2 / 362_880.0
    } else {
        (theta - theta.sin()) / (t2 * theta)
    }
}

/// `(1 − (θ/2) cot(θ/2)) / θ²`, the `ω^²` coefficient of the inverse Jacobians; accurate on
/// `[0, 2π)`, equal to `1/π²` at `π`.
fn inverse_jacobian_coefficient(theta: f64) -> f64 {
    let t2 = theta * theta;
    if theta < SERIES_ANGLE {
        1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30_240.0 + t2 * t2 * t2 / 1_209_600.0
    } else {
        let half = 0.5 * theta;
        (1.0 - half * half.cos() / half.sin()) / t2
    }
}

/// The rotation `exp(ω^)` for a rotation vector `ω` (Rodrigues' formula).
///
/// `R = I + (sin θ/θ) ω^ + ((1 − cos θ)/θ²) ω^²` with `θ = |ω|`, Taylor-expanded near 0.
///
/// ```
/// use kinedec_lie::{so3, Vector3};
/// let r = so3::exp(&Vector3::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
/// assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-15);
/// ```
pub fn exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let k = hat(w);
    Matrix3::identity() + k * sinc(theta) + k * k * one_minus_cos_over_sq(theta)
}

/// The rotation vector `ω` with `exp(ω) = R` and angle `|ω| ∈ [0, π]`.
///
/// The angle is `atan2(|vee(R)|, (tr R − 1)/2)`, accurate over the whole range. Below
/// `cos θ = −0.7` the axis comes from the skew part, `ω = (θ / sin θ) · vee(R)`; above it (near
/// `π`, where the skew part vanishes) from the largest column of the symmetric part
/// `(R + Rᵀ)/2 − cos θ · I = (1 − cos θ) u uᵀ`, with its sign taken from the skew part. At
/// exactly `π` both `±π u` are logarithms and either may be returned.
///
/// `R` is assumed to be a rotation (e.g. from [`crate::Se3::rotation`]); for slightly
/// non-orthonormal input the result is the log of a nearby rotation.
///
/// ```
/// use kinedec_lie::{so3, Vector3};
/// let w = Vector3::new(0.3, -2.0, 1.9);
/// assert!((so3::log(&so3::exp(&w)) - w).norm() < 1e-13);
/// ```
pub fn log(r: &Matrix3<f64>) -> Vector3<f64> {
    let s = vee(r); // = sin θ · u
    let sin_theta = s.norm();
    let cos_theta = 0.5 * (r.trace() - 1.0);
    let theta = sin_theta.atan2(cos_theta);
    if cos_theta >= NEAR_PI_COS {
        // θ / sin θ = 1 / sinc θ; sinc θ ≥ sinc(acos(−0.7)) > 0.26, so the division is safe.
        return s / sinc(theta);
    }
    // Near π: (R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ.
    let b = 0.5 * (r + r.transpose()) - Matrix3::identity() * cos_theta;
    let d = b.diagonal();
    let k = if d.x >= d.y && d.x >= d.z {
        0
    } else if d.y >= d.z {
        1
    } else {
        2
    };
    let col: Vector3<f64> = b.column(k).into_owned();
    let n = col.norm();
    let mut u = if n > 0.0 && n.is_finite() {
        col / n
    } else {
        // Not reachable for a rotation (the largest diagonal entry is ≥ (1 − cos θ)/3 > 0.5).
        Vector3::x()
    };
    if u.dot(&s) < 0.0 {
        u = -u;
    }
    u * theta
}

/// The right Jacobian `J_r(ω)`: `exp(ω + δ) ≈ exp(ω) · exp(J_r(ω) δ)`.
///
/// `J_r(ω) = I − ((1 − cos θ)/θ²) ω^ + ((θ − sin θ)/θ³) ω^²`.
///
/// ```
/// use kinedec_lie::{so3, Vector3};
/// let w = Vector3::new(0.4, -0.2, 1.0);
/// let d = Vector3::new(1e-7, 0.0, -2e-7);
/// let lhs = so3::exp(&(w + d));
/// let rhs = so3::exp(&w) * so3::exp(&(so3::right_jacobian(&w) * d));
/// assert!((lhs - rhs).norm() < 1e-12);
/// ```
pub fn right_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    left_jacobian(&-w)
}

/// The left Jacobian `J_l(ω)`: `exp(ω + δ) ≈ exp(J_l(ω) δ) · exp(ω)`.
///
/// `J_l(ω) = I + ((1 − cos θ)/θ²) ω^ + ((θ − sin θ)/θ³) ω^²`; this is also the matrix that maps
/// the linear part `v` of an SE(3) tangent to the translation, `t = J_l(ω) v`.
pub fn left_jacobian(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let k = hat(w);
    Matrix3::identity()
        + k * one_minus_cos_over_sq(theta)
        + k * k * theta_minus_sin_over_cube(theta)
}

/// The inverse of the right Jacobian, `J_r(ω)⁻¹ = I + ½ ω^ + ((1 − (θ/2) cot(θ/2))/θ²) ω^²`.
///
/// Closed form, no matrix inversion; finite for `|ω| < 2π`.
pub fn right_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    left_jacobian_inverse(&-w)
}

/// The inverse of the left Jacobian, `J_l(ω)⁻¹ = I − ½ ω^ + ((1 − (θ/2) cot(θ/2))/θ²) ω^²`.
///
/// Closed form, no matrix inversion; finite for `|ω| < 2π`.
pub fn left_jacobian_inverse(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let k = hat(w);
    Matrix3::identity() - k * 0.5 + k * k * inverse_jacobian_coefficient(theta)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn scalar_coefficients_are_continuous_at_the_taylor_switch() {
        for f in [
            sinc,
            theta_minus_sin_over_cube,
            inverse_jacobian_coefficient,
        ] {
            for switch in [TAYLOR_ANGLE, SERIES_ANGLE] {
                let below = f(switch * (1.0 - 1e-12));
                let above = f(switch * (1.0 + 1e-12));
                assert!(
                    (below - above).abs() < 1e-12 * below.abs(),
                    "{below} vs {above}"
                );
            }
        }
        assert!((inverse_jacobian_coefficient(PI) - 1.0 / (PI * PI)).abs() < 1e-15);
    }

    #[test]
    fn log_near_pi_recovers_axis_and_sign() {
        let u = Vector3::new(1.0, -2.0, 0.5).normalize();
        for theta in [PI - 1e-3, PI - 1e-6, PI - 1e-9, 2.5] {
            let w = u * theta;
            let back = log(&exp(&w));
            assert!((back - w).norm() < 1e-12, "θ = {theta}: {back} vs {w}");
        }
        let back = log(&exp(&(u * PI)));
        assert!((back.norm() - PI).abs() < 1e-12);
        assert!((back.normalize().dot(&u).abs() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn jacobian_inverses_are_inverses() {
        for w in [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(1e-9, 0.0, 0.0),
            Vector3::new(0.3, -0.4, 1.2),
            Vector3::new(0.0, PI, 0.0),
        ] {
            let e = (left_jacobian(&w) * left_jacobian_inverse(&w) - Matrix3::identity()).norm();
            assert!(e < 1e-14, "{e}");
            let e = (right_jacobian(&w) * right_jacobian_inverse(&w) - Matrix3::identity()).norm();
            assert!(e < 1e-14, "{e}");
        }
    }
}
