//! The SE(3) exponential and logarithm, hat/vee on twists, the adjoint, geodesic
//! interpolation and the pose error in the tangent space.
//!
//! Tangent vectors (twists) are [`Vector6`] ordered **`[ω; v]`**: rotation vector first
//! (radians), then the linear part (metres). `exp([ω; v]) = (exp(ω), J_l(ω)·v)`, where
//! [`so3::left_jacobian`] is the SO(3) left Jacobian; it is *not* `(exp(ω), v)` (which is what
//! `nalgebra::Isometry3::new` builds).

use nalgebra::{Matrix3, Matrix4, Matrix6, Vector3, Vector6};

use crate::{LieError, Se3, so3};

/// A twist `[ω; v]` from its rotational part `ω` and its linear part `v`.
///
/// ```
/// use kinedec_lie::{tangent, split_tangent, Vector3};
/// let xi = tangent(&Vector3::new(1.0, 2.0, 3.0), &Vector3::new(4.0, 5.0, 6.0));
/// assert_eq!(xi.as_slice(), &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
/// assert_eq!(split_tangent(&xi).1, Vector3::new(4.0, 5.0, 6.0));
/// ```
pub fn tangent(omega: &Vector3<f64>, v: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(omega.x, omega.y, omega.z, v.x, v.y, v.z)
}

/// The rotational part `ω` and the linear part `v` of a twist `[ω; v]`.
pub fn split_tangent(xi: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
    (
        xi.fixed_rows::<3>(0).into_owned(),
        xi.fixed_rows::<3>(3).into_owned(),
    )
}

/// The 4×4 matrix of a twist, `[[ω^, v], [0, 0]]` (the Lie algebra element).
///
/// ```
/// use kinedec_lie::{hat6, vee6, Vector6};
/// let xi = Vector6::new(0.1, 0.2, 0.3, 1.0, 2.0, 3.0);
/// let m = hat6(&xi);
/// assert_eq!(m[(0, 3)], 1.0);
/// assert_eq!(m[(2, 1)], 0.1);
/// assert_eq!(vee6(&m), xi);
/// ```
pub fn hat6(xi: &Vector6<f64>) -> Matrix4<f64> {
    let (w, v) = split_tangent(xi);
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&so3::hat(&w));
    m.fixed_view_mut::<3, 1>(0, 3).copy_from(&v);
    m
}

/// The twist `[ω; v]` of a 4×4 Lie algebra element, the inverse of [`hat6`] (the last row is
/// ignored; the rotational block is read through [`so3::vee`]).
pub fn vee6(m: &Matrix4<f64>) -> Vector6<f64> {
    let w = so3::vee(&m.fixed_view::<3, 3>(0, 0).into_owned());
    let v: Vector3<f64> = m.fixed_view::<3, 1>(0, 3).into_owned();
    tangent(&w, &v)
}

impl Se3 {
    /// The exponential of a twist `ξ = [ω; v]`: `exp(hat6(ξ))`, i.e. rotation `exp(ω)` and
    /// translation `J_l(ω) v`.
    ///
    /// Any finite twist is accepted (angles beyond `π` wrap around); a non-finite one gives a
    /// non-finite pose (see [`Se3::is_finite`]).
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector3, Vector6};
    /// use std::f64::consts::PI;
    /// // Half a turn about z while moving 1 m/rad along z: a screw motion.
    /// let g = Se3::exp(&Vector6::new(0.0, 0.0, PI, 0.0, 0.0, 1.0));
    /// assert!((g.translation() - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
    /// assert!((g.log() - Vector6::new(0.0, 0.0, PI, 0.0, 0.0, 1.0)).norm() < 1e-12);
    /// ```
    pub fn exp(xi: &Vector6<f64>) -> Se3 {
        let (w, v) = split_tangent(xi);
        Se3::from_parts_unchecked(so3::exp(&w), so3::left_jacobian(&w) * v)
    }

    /// The logarithm: the twist `[ω; v]` with `Se3::exp(&ξ) == *self` and `|ω| ∈ [0, π]`
    /// (see [`so3::log`] for the branches; at a rotation angle of exactly `π` the sign of `ω`
    /// is not unique).
    pub fn log(&self) -> Vector6<f64> {
        let w = so3::log(self.rotation());
        let v = so3::left_jacobian_inverse(&w) * self.translation();
        tangent(&w, &v)
    }

    /// The adjoint `Ad_g` in the `[ω; v]` order: `g · exp(ξ) · g⁻¹ = exp(Ad_g ξ)`.
    ///
    /// `Ad_g = [[R, 0], [t^ R, R]]`. It maps twists in the body frame of `g` to the base frame:
    /// `T·exp(δ) = exp(Ad_T δ)·T`, i.e. a right perturbation `δ` equals the left perturbation
    /// `Ad_T δ`.
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector6};
    /// let g = Se3::exp(&Vector6::new(0.3, -0.2, 0.9, 1.0, 2.0, -0.5));
    /// let xi = Vector6::new(0.1, 0.05, -0.2, 0.3, 0.0, 0.1);
    /// let lhs = g * Se3::exp(&xi) * g.inverse();
    /// let rhs = Se3::exp(&(g.adjoint() * xi));
    /// assert!((lhs.to_homogeneous() - rhs.to_homogeneous()).norm() < 1e-14);
    /// ```
    pub fn adjoint(&self) -> Matrix6<f64> {
        let r = self.rotation();
        let tr: Matrix3<f64> = so3::hat(self.translation()) * r;
        let mut ad = Matrix6::zeros();
        ad.fixed_view_mut::<3, 3>(0, 0).copy_from(r);
        ad.fixed_view_mut::<3, 3>(3, 0).copy_from(&tr);
        ad.fixed_view_mut::<3, 3>(3, 3).copy_from(r);
        ad
    }

    /// The point at parameter `t` on the geodesic from `self` (`t = 0`) to `other` (`t = 1`):
    /// `self · exp(t · log(self⁻¹ · other))`.
    ///
    /// This is the constant-twist (screw) motion in the body frame of `self`; `t` outside
    /// `[0, 1]` extrapolates. When the relative rotation is exactly a half turn the geodesic
    /// is not unique and one of the two is returned.
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector3};
    /// let a = Se3::identity();
    /// let b = Se3::from_rotation_z(1.0) * Se3::from_translation(Vector3::new(2.0, 0.0, 0.0));
    /// let mid = a.interpolate(&b, 0.5);
    /// assert!((a.rotation_angle(&mid) - 0.5).abs() < 1e-14);
    /// assert!((a.interpolate(&b, 1.0).to_homogeneous() - b.to_homogeneous()).norm() < 1e-14);
    /// ```
    pub fn interpolate(&self, other: &Se3, t: f64) -> Se3 {
        self * Se3::exp(&(self.error_tangent(other) * t))
    }

    /// The twist that moves `self` onto `target` by a right perturbation:
    /// `e = log(self⁻¹ · target)`, so `self · exp(e) = target`.
    ///
    /// It is expressed in the body frame of `self` (for an end-effector pose: the tool frame).
    /// `|e|` is zero exactly when the poses agree, with `|ω|` the geodesic rotation angle
    /// ([`Se3::rotation_angle`]).
    ///
    /// For an IK solver using right perturbations `T(θ + dθ) ≈ T(θ) · exp(J_b dθ)` (`J_b` the
    /// body Jacobian), the error changes as
    /// `e(θ + dθ) ≈ e(θ) − J_l(e)⁻¹ · J_b · dθ` ([`Se3::left_jacobian_inverse`]); near the
    /// solution `J_l(e)⁻¹ ≈ I` and the Gauss–Newton step solves `J_b dθ = e`.
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector3};
    /// let current = Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
    /// let target = Se3::from_rotation_x(0.4) * Se3::from_translation(Vector3::new(0.0, 1.0, 0.0));
    /// let e = current.error_tangent(&target);
    /// let reached = current * Se3::exp(&e);
    /// assert!((reached.to_homogeneous() - target.to_homogeneous()).norm() < 1e-14);
    /// ```
    pub fn error_tangent(&self, target: &Se3) -> Vector6<f64> {
        (self.inverse() * target).log()
    }

    /// The mean of `poses` on the group (the Karcher mean for right perturbations): the pose
    /// `m` with `Σ log(m⁻¹·p_i) = 0`, found by the fixed-point iteration
    /// `m ← m·exp(mean_i log(m⁻¹·p_i))` from the first pose. Repeated noisy observations of
    /// one pose average to it with the noise divided by `√n`, in rotation as in translation
    /// (an average of the 12 raw entries would leave the rotation group).
    ///
    /// Stops when the step's norm is below `1e-15` or after 100 steps (poses within a quarter
    /// turn of each other converge in a few). Errors: no poses (`WrongLength`), a non-finite
    /// result.
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector3};
    /// let a = Se3::from_rotation_z(0.2) * Se3::from_translation(Vector3::new(1.0, 0.0, 0.0));
    /// let b = Se3::from_rotation_z(0.4) * Se3::from_translation(Vector3::new(1.0, 0.2, 0.0));
    /// let m = Se3::mean(&[a, b])?;
    /// assert!((m.to_homogeneous() - a.interpolate(&b, 0.5).to_homogeneous()).norm() < 1e-12);
    /// # Ok::<(), kinedec_lie::LieError>(())
    /// ```
    pub fn mean(poses: &[Se3]) -> Result<Se3, LieError> {
        let Some(first) = poses.first() else {
            return Err(LieError::WrongLength {
                expected: 1,
                got: 0,
            });
        };
        let n = poses.len() as f64;
        let mut m = *first;
        for _ in 0..100 {
            let step = poses
                .iter()
                .fold(Vector6::zeros(), |acc, p| acc + m.error_tangent(p))
                / n;
            m = m * Se3::exp(&step);
            if step.norm() < 1e-15 {
                break;
            }
        }
        if !m.is_finite() {
            return Err(LieError::NonFinite {
                value: f64::NAN,
                location: "mean of poses".into(),
            });
        }
        Ok(m)
    }
}

#[cfg(test)]
mod mean_tests {
    use super::*;

    fn pose(i: usize) -> Se3 {
        let t = i as f64;
        Se3::exp(&Vector6::new(
            0.3 * (t * 1.7).sin(),
            0.2 * (t * 0.9).cos(),
            0.25 * (t * 2.3).sin(),
            0.5 * (t * 0.4).cos(),
            -0.3 * (t * 1.1).sin(),
            0.1 * t.cos(),
        ))
    }

    #[test]
    fn the_mean_zeroes_the_summed_log_and_is_left_invariant() {
        let poses: Vec<Se3> = (0..9).map(pose).collect();
        let m = Se3::mean(&poses).unwrap();
        let residual = poses
            .iter()
            .fold(Vector6::zeros(), |acc, p| acc + m.error_tangent(p));
        assert!(residual.norm() < 1e-12, "{residual}");
        let g = Se3::from_rotation_x(1.1) * Se3::from_translation(Vector3::new(3.0, -2.0, 0.5));
        let moved: Vec<Se3> = poses.iter().map(|p| g * p).collect();
        let gm = Se3::mean(&moved).unwrap();
        assert!(((g * m).to_homogeneous() - gm.to_homogeneous()).norm() < 1e-12);
    }

    #[test]
    fn symmetric_perturbations_average_to_the_centre_and_one_pose_to_itself() {
        let c = pose(4);
        let d = Vector6::new(0.01, -0.02, 0.015, 0.003, 0.001, -0.002);
        let pair = [c * Se3::exp(&d), c * Se3::exp(&-d)];
        let m = Se3::mean(&pair).unwrap();
        assert!((m.to_homogeneous() - c.to_homogeneous()).norm() < 1e-12);
        assert_eq!(Se3::mean(&[c]).unwrap(), c);
        assert!(matches!(
            Se3::mean(&[]),
            Err(LieError::WrongLength {
                expected: 1,
                got: 0
            })
        ));
    }
}
