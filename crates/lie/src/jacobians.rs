//! The left and right Jacobians of SE(3) and their inverses, in the `[ω; v]` tangent order.
//!
//! * right: `exp(ξ + δ) ≈ exp(ξ) · exp(J_r(ξ) δ)` — the one a solver with right
//!   perturbations `T · exp(δ)` needs;
//! * left:  `exp(ξ + δ) ≈ exp(J_l(ξ) δ) · exp(ξ)`,
//!
//! with `J_r(ξ) = J_l(−ξ)` and `J_l(ξ) = Ad_{exp(ξ)} J_r(ξ)`. In the `[ω; v]` order both are
//! block lower triangular, `J_l(ξ) = [[J_l(ω), 0], [Q(ω, v), J_l(ω)]]`, so the inverses are
//! closed forms too.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

use crate::so3::{self, hat, theta_minus_sin_over_cube};
use crate::{Se3, split_tangent};

/// `(θ² + 2 cos θ − 2) / (2θ⁴)`, accurate for all `θ ≥ 0` (series below 0.15, error < 1e-13).
fn q_coefficient_2(theta: f64) -> f64 {
    let t2 = theta * theta;
    if theta < 0.15 {
        1.0 / 24.0 - t2 / 720.0 + t2 * t2 / 40_320.0 - t2 * t2 * t2 / 3_628_800.0
    } else {
        (t2 + 2.0 * theta.cos() - 2.0) / (2.0 * t2 * t2)
    }
}

/// `(2θ − 3 sin θ + θ cos θ) / (2θ⁵)`, accurate for all `θ ≥ 0` (series below 0.5, error
/// < 1e-12).
fn q_coefficient_3(theta: f64) -> f64 {
    let t2 = theta * theta;
    if theta < 0.5 {
        let t4 = t2 * t2;
        1.0 / 120.0 - t2 / 2520.0 + t4 / 120_960.0 - t4 * t2 / 9_979_200.0
            + t4 * t4 / 1_245_404_160.0
    } else {
        (2.0 * theta - 3.0 * theta.sin() + theta * theta.cos()) / (2.0 * t2 * t2 * theta)
    }
}

/// The lower-left block `Q(ω, v)` of the SE(3) left Jacobian (Barfoot's `Q(ρ = v, φ = ω)`).
fn q_block(w: &Vector3<f64>, v: &Vector3<f64>) -> Matrix3<f64> {
    let theta = w.norm();
    let p = hat(w);
    let r = hat(v);
    let pr = p * r;
    let rp = r * p;
    let prp = pr * p;
    let pp = p * p;
    r * 0.5
        + (pr + rp + prp) * theta_minus_sin_over_cube(theta)
        + (pp * r + rp * p - prp * 3.0) * q_coefficient_2(theta)
        + (prp * p + p * prp) * q_coefficient_3(theta)
}

/// `[[a, 0], [b, a]]`.
fn lower_block(a: &Matrix3<f64>, b: &Matrix3<f64>) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(a);
    m
}

impl Se3 {
    /// The left Jacobian `J_l(ξ)`: `exp(ξ + δ) ≈ exp(J_l(ξ) δ) · exp(ξ)`.
    pub fn left_jacobian(xi: &Vector6<f64>) -> Matrix6<f64> {
        let (w, v) = split_tangent(xi);
        lower_block(&so3::left_jacobian(&w), &q_block(&w, &v))
    }

    /// The right Jacobian `J_r(ξ) = J_l(−ξ)`: `exp(ξ + δ) ≈ exp(ξ) · exp(J_r(ξ) δ)`.
    ///
    /// ```
    /// use kinedec_lie::{Se3, Vector6};
    /// let xi = Vector6::new(0.5, -0.3, 1.1, 0.2, 1.0, -2.0);
    /// let d = Vector6::new(1e-7, -2e-7, 0.0, 3e-7, 0.0, 1e-7);
    /// let lhs = Se3::exp(&(xi + d));
    /// let rhs = Se3::exp(&xi) * Se3::exp(&(Se3::right_jacobian(&xi) * d));
    /// assert!((lhs.to_homogeneous() - rhs.to_homogeneous()).norm() < 1e-12);
    /// ```
    pub fn right_jacobian(xi: &Vector6<f64>) -> Matrix6<f64> {
        Se3::left_jacobian(&-xi)
    }

    /// The inverse of [`Se3::left_jacobian`], in closed form (finite for `|ω| < 2π`):
    /// `[[A⁻¹, 0], [−A⁻¹ Q A⁻¹, A⁻¹]]` with `A = J_l(ω)`.
    ///
    /// It is the derivative of the logarithm under a left perturbation,
    /// `log(exp(δ) · g) ≈ log(g) + J_l(log g)⁻¹ δ`.
    pub fn left_jacobian_inverse(xi: &Vector6<f64>) -> Matrix6<f64> {
        let (w, v) = split_tangent(xi);
        let a_inv = so3::left_jacobian_inverse(&w);
        let q = q_block(&w, &v);
        lower_block(&a_inv, &(-(a_inv * q * a_inv)))
    }

    /// The inverse of [`Se3::right_jacobian`] (closed form, finite for `|ω| < 2π`).
    ///
    /// It is the derivative of the logarithm under a right perturbation,
    /// `log(g · exp(δ)) ≈ log(g) + J_r(log g)⁻¹ δ`: for a residual `r = log(T_target⁻¹ · T)`,
    /// `∂r/∂δ = J_r(r)⁻¹` when `T ← T · exp(δ)`.
    pub fn right_jacobian_inverse(xi: &Vector6<f64>) -> Matrix6<f64> {
        Se3::left_jacobian_inverse(&-xi)
    }
}
