//! Law tests of the Lie-group maths: one suite of checks run over curated edge cases
//! (identity, 1e-9 rad, π − 1e-6, π, large translations) and over proptest random cases.
//!
//! Tolerances (all absolute on rotation-matrix entries / radians, and relative to
//! `1 + |t|` on translations and linear twist parts):
//! * algebraic identities (associativity, inverse, adjoint, dual quaternions): 1e-12;
//! * exp∘log and log∘exp round trips: 1e-10 (1e-8 within 1e-3 rad of a half turn);
//! * Jacobians against central differences (step 1e-6): 1e-7;
//! * projections: det = 1 and orthonormality to 1e-12, idempotent to 1e-14.

use std::f64::consts::PI;

use kinedec_lie::{
    DualQuaternion, Matrix3, Matrix4, Matrix6, Projection, Se3, Vector3, Vector6, hat6, so3,
    split_tangent, tangent, vee6,
};
use proptest::prelude::*;

const ALGEBRA_TOL: f64 = 1e-12;
const ROUND_TRIP_TOL: f64 = 1e-10;
const NEAR_PI_ROUND_TRIP_TOL: f64 = 1e-8;
const FD_STEP: f64 = 1e-6;
const FD_TOL: f64 = 1e-7;

// ---------------------------------------------------------------------------------------------
// Comparison helpers.

/// Largest of the rotation error and the translation error relative to `1 + |t|`.
fn pose_gap(a: &Se3, b: &Se3) -> f64 {
    let scale = 1.0 + a.translation().norm().max(b.translation().norm());
    let dr = (a.rotation() - b.rotation()).amax();
    let dt = (a.translation() - b.translation()).amax() / scale;
    dr.max(dt)
}

fn assert_pose_close(a: &Se3, b: &Se3, tol: f64, what: &str) {
    let gap = pose_gap(a, b);
    assert!(
        gap <= tol,
        "{what}: gap {gap:e} > {tol:e}\n{:?}\n{:?}",
        a.to_rows(),
        b.to_rows()
    );
}

/// Twist difference: angular part absolute, linear part relative to `1 + |v|`.
fn twist_gap(a: &Vector6<f64>, b: &Vector6<f64>) -> f64 {
    let (wa, va) = split_tangent(a);
    let (wb, vb) = split_tangent(b);
    let scale = 1.0 + va.norm().max(vb.norm());
    (wa - wb).amax().max((va - vb).amax() / scale)
}

fn near_pi(angle: f64) -> bool {
    PI - angle < 1e-3
}

fn round_trip_tol(angle: f64) -> f64 {
    if near_pi(angle) {
        NEAR_PI_ROUND_TRIP_TOL
    } else {
        ROUND_TRIP_TOL
    }
}

fn unit(i: usize) -> Vector6<f64> {
    let mut e = Vector6::zeros();
    e[i] = 1.0;
    e
}

fn unit3(i: usize) -> Vector3<f64> {
    let mut e = Vector3::zeros();
    e[i] = 1.0;
    e
}

/// Relative gap between two Jacobians, scaled by `1 + max |entry|`.
fn matrix_gap<const N: usize>(
    a: &nalgebra::SMatrix<f64, N, N>,
    b: &nalgebra::SMatrix<f64, N, N>,
) -> f64 {
    (a - b).amax() / (1.0 + a.amax().max(b.amax()))
}

// ---------------------------------------------------------------------------------------------
// The law suite. Each check takes its inputs and panics with a message on failure.

fn check_group_laws(a: &Se3, b: &Se3, c: &Se3) {
    assert_pose_close(&((a * b) * c), &(a * (b * c)), ALGEBRA_TOL, "associativity");
    assert_pose_close(&(a * a.inverse()), &Se3::identity(), ALGEBRA_TOL, "g·g⁻¹");
    assert_pose_close(&(a.inverse() * a), &Se3::identity(), ALGEBRA_TOL, "g⁻¹·g");
    assert_pose_close(&(a * Se3::identity()), a, 0.0, "g·id");
    assert_pose_close(
        &(a * b).inverse(),
        &(b.inverse() * a.inverse()),
        ALGEBRA_TOL,
        "(ab)⁻¹",
    );
    let h = (a * b).to_homogeneous();
    let expect = a.to_homogeneous() * b.to_homogeneous();
    assert!(
        (h - expect).amax() / (1.0 + expect.amax()) < ALGEBRA_TOL,
        "matrix product"
    );
}

fn check_so3(w: &Vector3<f64>) {
    // hat/vee.
    assert_eq!(so3::vee(&so3::hat(w)), *w, "so3 vee(hat)");
    let k = so3::hat(w);
    assert_eq!(k + k.transpose(), Matrix3::zeros(), "hat is skew");
    // exp is a rotation.
    let r = so3::exp(w);
    assert!(
        (r.transpose() * r - Matrix3::identity()).amax() < ALGEBRA_TOL,
        "exp orthonormal"
    );
    assert!((r.determinant() - 1.0).abs() < ALGEBRA_TOL, "exp det");
    // log∘exp and exp∘log.
    let theta = w.norm();
    let back = so3::log(&r);
    assert!(back.norm() <= PI + 1e-15, "log angle {} > π", back.norm());
    assert!(
        (so3::exp(&back) - r).amax() < round_trip_tol(theta),
        "exp(log R) = R"
    );
    if theta < PI {
        let gap = (back - w).amax();
        assert!(
            gap < round_trip_tol(theta),
            "log(exp ω) = ω: gap {gap:e}, θ = {theta}"
        );
    }
    // log(R⁻¹) = −log R, up to the sign ambiguity at exactly π.
    let inv = so3::log(&r.transpose());
    if PI - theta > 1e-12 {
        assert!(
            (inv + back).amax() < round_trip_tol(theta),
            "log(R⁻¹) = −log R"
        );
    } else {
        assert!((so3::exp(&inv) - r.transpose()).amax() < round_trip_tol(theta));
    }
    // Jacobians against central differences: exp(ω + h e_i) vs exp(ω)·exp(J_r h e_i).
    let jr = so3::right_jacobian(w);
    let jl = so3::left_jacobian(w);
    let mut jr_fd = Matrix3::zeros();
    let mut jl_fd = Matrix3::zeros();
    for i in 0..3 {
        let plus = so3::exp(&(w + unit3(i) * FD_STEP));
        let minus = so3::exp(&(w - unit3(i) * FD_STEP));
        let right = (so3::log(&(r.transpose() * plus)) - so3::log(&(r.transpose() * minus)))
            / (2.0 * FD_STEP);
        let left = (so3::log(&(plus * r.transpose())) - so3::log(&(minus * r.transpose())))
            / (2.0 * FD_STEP);
        jr_fd.set_column(i, &right);
        jl_fd.set_column(i, &left);
    }
    assert!(matrix_gap(&jr, &jr_fd) < FD_TOL, "so3 J_r vs FD at {w}");
    assert!(matrix_gap(&jl, &jl_fd) < FD_TOL, "so3 J_l vs FD at {w}");
    assert!(
        (jr * so3::right_jacobian_inverse(w) - Matrix3::identity()).amax() < ALGEBRA_TOL,
        "so3 J_r⁻¹"
    );
    assert!(
        (jl * so3::left_jacobian_inverse(w) - Matrix3::identity()).amax() < ALGEBRA_TOL,
        "so3 J_l⁻¹"
    );
    assert!((jl - r * jr).amax() < ALGEBRA_TOL, "J_l = R J_r");
}

fn check_se3(xi: &Vector6<f64>) {
    let (w, _) = split_tangent(xi);
    let theta = w.norm();
    let tol = round_trip_tol(theta);
    // hat6/vee6.
    assert_eq!(vee6(&hat6(xi)), *xi, "vee6(hat6)");
    // exp agrees with the matrix exponential series of hat6 (checked where the series is short).
    let g = Se3::exp(xi);
    if xi.norm() < 1.0 {
        let m = hat6(xi);
        let mut term = Matrix4::identity();
        let mut sum = Matrix4::identity();
        for k in 1..30 {
            term = term * m / k as f64;
            sum += term;
        }
        assert!(
            (sum - g.to_homogeneous()).amax() < ALGEBRA_TOL,
            "exp = matrix exponential"
        );
    }
    // log∘exp, exp∘log.
    let back = g.log();
    assert_pose_close(&Se3::exp(&back), &g, tol, "exp(log g) = g");
    if theta < PI {
        let gap = twist_gap(&back, xi);
        assert!(gap < tol, "log(exp ξ) = ξ: gap {gap:e} at {xi}");
    }
    // log(g⁻¹) = −log g (up to the sign ambiguity at π).
    let inv = g.inverse().log();
    if PI - theta > 1e-12 {
        let gap = twist_gap(&inv, &-back);
        assert!(gap < tol, "log(g⁻¹) = −log g: gap {gap:e}");
    } else {
        assert_pose_close(&Se3::exp(&inv), &g.inverse(), tol, "exp(log g⁻¹) = g⁻¹");
    }
    // Right and left Jacobians against central differences of exp.
    let jr = Se3::right_jacobian(xi);
    let jl = Se3::left_jacobian(xi);
    let mut jr_fd = Matrix6::zeros();
    let mut jl_fd = Matrix6::zeros();
    let g_inv = g.inverse();
    for i in 0..6 {
        let plus = Se3::exp(&(xi + unit(i) * FD_STEP));
        let minus = Se3::exp(&(xi - unit(i) * FD_STEP));
        let right = ((g_inv * plus).log() - (g_inv * minus).log()) / (2.0 * FD_STEP);
        let left = ((plus * g_inv).log() - (minus * g_inv).log()) / (2.0 * FD_STEP);
        jr_fd.set_column(i, &right);
        jl_fd.set_column(i, &left);
    }
    assert!(
        matrix_gap(&jr, &jr_fd) < FD_TOL,
        "se3 J_r vs FD at {xi}: {jr} {jr_fd}"
    );
    assert!(
        matrix_gap(&jl, &jl_fd) < FD_TOL,
        "se3 J_l vs FD at {xi}: {jl} {jl_fd}"
    );
    let jr_inv = Se3::right_jacobian_inverse(xi);
    let jl_inv = Se3::left_jacobian_inverse(xi);
    assert!(
        matrix_gap(&(jr * jr_inv), &Matrix6::identity()) < ALGEBRA_TOL,
        "se3 J_r⁻¹"
    );
    assert!(
        matrix_gap(&(jl * jl_inv), &Matrix6::identity()) < ALGEBRA_TOL,
        "se3 J_l⁻¹"
    );
    assert!(
        matrix_gap(&jl, &(g.adjoint() * jr)) < ALGEBRA_TOL,
        "J_l = Ad J_r"
    );
    // J_r⁻¹ is the derivative of log under right perturbations (log is smooth away from π).
    if !near_pi(theta) {
        let mut fd = Matrix6::zeros();
        for i in 0..6 {
            let plus = (g * Se3::exp(&(unit(i) * FD_STEP))).log();
            let minus = (g * Se3::exp(&(unit(i) * -FD_STEP))).log();
            fd.set_column(i, &((plus - minus) / (2.0 * FD_STEP)));
        }
        assert!(
            matrix_gap(&jr_inv, &fd) < FD_TOL,
            "d log(g·exp δ)/dδ = J_r⁻¹"
        );
    }
}

fn check_adjoint(g: &Se3, xi: &Vector6<f64>) {
    let lhs = g * Se3::exp(xi) * g.inverse();
    let rhs = Se3::exp(&(g.adjoint() * xi));
    assert_pose_close(&lhs, &rhs, ALGEBRA_TOL, "g·exp(ξ)·g⁻¹ = exp(Ad_g ξ)");
    // Also on the algebra: g·hat6(ξ)·g⁻¹ = hat6(Ad_g ξ).
    let lhs = g.to_homogeneous() * hat6(xi) * g.inverse().to_homogeneous();
    let rhs = hat6(&(g.adjoint() * xi));
    assert!(
        (lhs - rhs).amax() / (1.0 + rhs.amax()) < ALGEBRA_TOL,
        "adjoint on the algebra"
    );
    // Ad(g⁻¹) = Ad(g)⁻¹.
    let ad_inv = g.inverse().adjoint();
    assert!(matrix_gap(&(g.adjoint() * ad_inv), &Matrix6::identity()) < ALGEBRA_TOL);
}

fn check_error_tangent_and_interpolation(a: &Se3, b: &Se3) {
    let e = a.error_tangent(b);
    assert_pose_close(&(a * Se3::exp(&e)), b, ROUND_TRIP_TOL, "a·exp(e) = b");
    let (w, _) = split_tangent(&e);
    assert!(
        (w.norm() - a.rotation_angle(b)).abs() < 1e-9,
        "|ω| is the rotation angle"
    );
    assert_pose_close(&a.interpolate(b, 0.0), a, ROUND_TRIP_TOL, "interpolate(0)");
    assert_pose_close(&a.interpolate(b, 1.0), b, ROUND_TRIP_TOL, "interpolate(1)");
    if !near_pi(w.norm()) {
        let mid = a.interpolate(b, 0.3);
        assert!(
            (a.rotation_angle(&mid) - 0.3 * w.norm()).abs() < 1e-9,
            "geodesic angle"
        );
        assert_pose_close(
            &mid,
            &b.interpolate(a, 0.7),
            ROUND_TRIP_TOL,
            "reversed geodesic",
        );
        // de/dδ = −J_l(e)⁻¹ under a ← a·exp(δ): the IK linearisation stated in the docs.
        let expect = -Se3::left_jacobian_inverse(&e);
        let mut fd = Matrix6::zeros();
        for i in 0..6 {
            let plus = (a * Se3::exp(&(unit(i) * FD_STEP))).error_tangent(b);
            let minus = (a * Se3::exp(&(unit(i) * -FD_STEP))).error_tangent(b);
            fd.set_column(i, &((plus - minus) / (2.0 * FD_STEP)));
        }
        assert!(
            matrix_gap(&expect, &fd) < FD_TOL,
            "error tangent derivative"
        );
    }
}

fn check_dual_quaternions(a: &Se3, b: &Se3) {
    let qa = DualQuaternion::from_se3(a);
    let qb = DualQuaternion::from_se3(b);
    assert_pose_close(&qa.to_se3(), a, ALGEBRA_TOL, "Se3 → dq → Se3");
    assert_pose_close(&(qa * qb).to_se3(), &(a * b), ALGEBRA_TOL, "dq composition");
    assert_pose_close(
        &qa.inverse().to_se3(),
        &a.inverse(),
        ALGEBRA_TOL,
        "dq inverse",
    );
    assert_pose_close(
        &qa.conjugate().to_se3(),
        &a.inverse(),
        ALGEBRA_TOL,
        "dq conjugate",
    );
    assert_pose_close(&qa.normalize().to_se3(), a, ALGEBRA_TOL, "dq normalize");
    let raw = qa.to_array().map(|c| 3.5 * c);
    let from_raw = DualQuaternion::from_raw(&raw).expect("scaled unit dq is valid");
    assert_pose_close(&from_raw.to_se3(), a, ALGEBRA_TOL, "dq from_raw");
    let p = Vector3::new(0.3, -1.5, 2.0);
    let scale = 1.0 + a.translation().norm();
    assert!(
        (qa.transform_point(&p) - a.transform_point(&p)).amax() / scale < ALGEBRA_TOL,
        "dq transform_point"
    );
}

fn check_projections_on_rotation(g: &Se3) {
    let r = g.rotation();
    for p in [Projection::GramSchmidt, Projection::Polar] {
        let q = p.apply(r);
        assert!(
            (q - r).amax() < 1e-14,
            "{p:?} idempotent on rotations: {}",
            (q - r).amax()
        );
        let v = Se3::from_vec12(&g.to_vec12(), p).expect("finite");
        assert_pose_close(&v, g, 1e-14, "from_vec12 of a pose");
    }
}

fn check_projection_output(m: &Matrix3<f64>) {
    for p in [Projection::GramSchmidt, Projection::Polar] {
        let r = p.apply(m);
        assert!(r.iter().all(|x| x.is_finite()), "{p:?} NaN on {m}");
        let ortho = (r.transpose() * r - Matrix3::identity()).amax();
        assert!(ortho < ALGEBRA_TOL, "{p:?} orthonormality {ortho:e} on {m}");
        assert!(
            (r.determinant() - 1.0).abs() < ALGEBRA_TOL,
            "{p:?} det on {m}"
        );
        assert!(
            (p.apply(&r) - r).amax() < 1e-14,
            "{p:?} idempotent after projection"
        );
    }
}

fn check_all(a: &Vector6<f64>, b: &Vector6<f64>, c: &Vector6<f64>) {
    let (ga, gb, gc) = (Se3::exp(a), Se3::exp(b), Se3::exp(c));
    check_group_laws(&ga, &gb, &gc);
    for xi in [a, b, c] {
        check_so3(&split_tangent(xi).0);
        check_se3(xi);
    }
    check_adjoint(&ga, b);
    check_adjoint(&gb, c);
    check_error_tangent_and_interpolation(&ga, &gb);
    check_error_tangent_and_interpolation(&gb, &gc);
    check_dual_quaternions(&ga, &gb);
    check_projections_on_rotation(&ga);
}

// ---------------------------------------------------------------------------------------------
// Curated edge cases.

fn curated_twists() -> Vec<Vector6<f64>> {
    let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
    let v = Vector3::new(0.3, 0.1, -0.7);
    let big = Vector3::new(1e3, -7e2, 4e2);
    vec![
        Vector6::zeros(),
        tangent(&(axis * 1e-9), &v),
        tangent(&(axis * 1e-9), &Vector3::zeros()),
        tangent(&(Vector3::z() * 1e-9), &big),
        tangent(&(axis * 1e-4), &v),
        tangent(&(axis * 0.15), &v), // at the series switch
        tangent(&(axis * 0.5), &v),
        tangent(&(axis * 1.0), &v),
        tangent(&(axis * (PI - 1e-6)), &v),
        tangent(&(Vector3::x() * (PI - 1e-6)), &big),
        tangent(&(axis * PI), &v),
        tangent(&(Vector3::y() * PI), &Vector3::zeros()),
        tangent(&(axis * 2.0), &big),
        tangent(&Vector3::zeros(), &big),
    ]
}

#[test]
fn laws_hold_on_curated_edge_cases() {
    let twists = curated_twists();
    for (i, a) in twists.iter().enumerate() {
        for b in &twists {
            let c = &twists[(i + 3) % twists.len()];
            check_all(a, b, c);
        }
    }
}

#[test]
fn log_of_exact_half_turns_has_angle_pi() {
    for axis in [Vector3::x(), Vector3::y(), Vector3::z()] {
        let g = Se3::exp(&tangent(&(axis * PI), &Vector3::new(1.0, 2.0, 3.0)));
        let (w, _) = split_tangent(&g.log());
        assert!((w.norm() - PI).abs() < 1e-15, "{w}");
        assert!((w.normalize().dot(&axis).abs() - 1.0).abs() < 1e-15);
    }
    // Diagonal matrices diag(1, −1, −1) etc. built exactly.
    for (d, axis) in [
        (Vector3::new(1.0, -1.0, -1.0), Vector3::x()),
        (Vector3::new(-1.0, 1.0, -1.0), Vector3::y()),
        (Vector3::new(-1.0, -1.0, 1.0), Vector3::z()),
    ] {
        let w = so3::log(&Matrix3::from_diagonal(&d));
        assert!((w.abs() - axis * PI).norm() < 1e-15, "{w}");
    }
}

#[test]
fn tangent_order_and_perturbation_side_are_pinned() {
    // [ω; v]: the first three entries rotate, the last three translate.
    let rot = Se3::exp(&Vector6::new(0.0, 0.0, 0.5, 0.0, 0.0, 0.0));
    assert_pose_close(&rot, &Se3::from_rotation_z(0.5), 1e-15, "ω first");
    let tr = Se3::exp(&Vector6::new(0.0, 0.0, 0.0, 1.0, 2.0, 3.0));
    assert_eq!(*tr.translation(), Vector3::new(1.0, 2.0, 3.0), "v last");
    // Not Isometry3::new: with rotation the translation is J_l(ω) v, not v.
    let screw = Se3::exp(&Vector6::new(0.0, 0.0, PI / 2.0, 1.0, 0.0, 0.0));
    let expect = Vector3::new(2.0 / PI, 2.0 / PI, 0.0);
    assert!((screw.translation() - expect).norm() < 1e-15);
    // Right perturbation: T·exp(δ) moves along the body axes; Ad maps it to the left side.
    let t = Se3::from_rotation_z(PI / 2.0) * Se3::from_translation(Vector3::new(5.0, 0.0, 0.0));
    let delta = Vector6::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    let moved = t * Se3::exp(&delta);
    assert!((moved.translation() - Vector3::new(0.0, 6.0, 0.0)).norm() < 1e-14);
    assert_pose_close(
        &moved,
        &(Se3::exp(&(t.adjoint() * delta)) * t),
        1e-14,
        "Ad side",
    );
    // Ad of a pure translation is [[I, 0], [t^, I]].
    let ad = Se3::from_translation(Vector3::new(1.0, 2.0, 3.0)).adjoint();
    assert_eq!(ad[(4, 0)], 3.0); // (t^)[1][0] = t_z
    assert_eq!(ad[(0, 3)], 0.0);
    assert_eq!(ad[(3, 3)], 1.0);
    // The axis rotations agree with exp.
    for (axis, pose) in [
        (Vector3::x(), Se3::from_rotation_x(0.7)),
        (Vector3::y(), Se3::from_rotation_y(0.7)),
        (Vector3::z(), Se3::from_rotation_z(0.7)),
    ] {
        assert_pose_close(
            &Se3::exp(&tangent(&(axis * 0.7), &Vector3::zeros())),
            &pose,
            1e-15,
            "axis",
        );
    }
    assert!(!Se3::exp(&Vector6::repeat(f64::NAN)).is_finite());
    assert!(Se3::exp(&Vector6::repeat(1e3)).is_finite());
    // hat6 layout.
    let m = hat6(&Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0));
    assert_eq!(
        m.row(0).iter().copied().collect::<Vec<_>>(),
        [0.0, -3.0, 2.0, 4.0]
    );
    assert_eq!(m.row(3).iter().copied().collect::<Vec<_>>(), [0.0; 4]);
}

#[test]
fn projections_return_rotations_on_degenerate_input() {
    let cases = [
        Matrix3::zeros(),
        Matrix3::identity() * 1e-300,
        Matrix3::identity() * 1e300,
        Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0)), // a reflection
        Matrix3::from_diagonal(&Vector3::new(-1.0, -1.0, -1.0)),
        Matrix3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0), // rank one
        Matrix3::new(1.0, 1.0 + 1e-14, 0.0, 0.0, 1e-14, 0.0, 0.0, 0.0, 1.0), // x ∥ y
        Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0), // zero x column
        Matrix3::new(1e-13, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), // tiny x column
        Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0), // rank two
        so3::exp(&Vector3::new(0.2, 0.4, -1.0))
            * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 1e-15)),
    ];
    for m in &cases {
        check_projection_output(m);
    }
    // Non-finite input: `apply` still returns a rotation; `from_vec12` reports it.
    let mut nan = Matrix3::identity();
    nan[(1, 2)] = f64::NAN;
    check_projection_output(&nan);
    let mut v = Se3::identity().to_vec12();
    v[4] = f64::INFINITY;
    assert!(Se3::from_vec12(&v, Projection::Polar).is_err());
}

#[test]
fn gram_schmidt_keeps_the_x_column_direction_and_the_xy_plane() {
    let m = Matrix3::new(2.0, 0.5, 0.1, 0.0, 1.0, 0.3, 0.0, 0.2, 0.9);
    let r = Projection::GramSchmidt.apply(&m);
    let x: Vector3<f64> = m.column(0).into_owned();
    assert!((r.column(0) - x.normalize()).norm() < 1e-15);
    // The y column stays in the span of the raw x and y columns.
    let normal = x.cross(&m.column(1).into_owned()).normalize();
    assert!(r.column(1).dot(&normal).abs() < 1e-15);
    // The raw z column is not read, whatever its size.
    let mut huge_z = m;
    huge_z.set_column(2, &Vector3::new(1e12, -3e11, 5e13));
    assert_eq!(Projection::GramSchmidt.apply(&huge_z), r);
}

#[test]
fn polar_is_the_nearest_rotation() {
    // For a small perturbation of a rotation the polar factor is closer than Gram–Schmidt.
    let r0 = so3::exp(&Vector3::new(0.4, -0.3, 0.8));
    let m = r0 + Matrix3::new(0.01, -0.02, 0.03, 0.0, 0.015, -0.01, 0.02, 0.0, -0.01);
    let p = Projection::Polar.apply(&m);
    let g = Projection::GramSchmidt.apply(&m);
    assert!((p - m).norm() <= (g - m).norm());
    // No nearby rotation is closer to m.
    for i in 0..20 {
        let f = i as f64;
        let w = Vector3::new(f.sin(), (f * 1.7).cos(), (f * 0.3).sin());
        let q = p * so3::exp(&(w * 1e-3));
        assert!((q - m).norm() >= (p - m).norm());
    }
}

#[test]
fn dual_quaternion_edge_cases() {
    // A long chain of products stays a rigid motion after `normalize`.
    let step = DualQuaternion::from_se3(&Se3::exp(&Vector6::new(0.3, 0.1, -0.2, 0.5, 0.0, 1.0)));
    let mut acc = DualQuaternion::identity();
    let mut pose = Se3::identity();
    for _ in 0..1000 {
        acc = acc * step;
        pose = pose * step.to_se3();
    }
    assert_pose_close(&acc.normalize().to_se3(), &pose, 1e-10, "long chain");
    let mut bad = [0.0; 8];
    bad[5] = 1.0;
    assert!(DualQuaternion::from_raw(&bad).is_err());
    bad[0] = f64::NAN;
    let err = DualQuaternion::from_raw(&bad).unwrap_err();
    assert!(err.to_string().contains("coefficient 0"), "{err}");
    // Layout: identity is [1 0 0 0 | 0 0 0 0]; a translation t has dual part (0, t/2).
    assert_eq!(
        DualQuaternion::identity().to_array(),
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    );
    let t = DualQuaternion::from_se3(&Se3::from_translation(Vector3::new(2.0, 4.0, 6.0)));
    assert_eq!(t.to_array(), [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0]);
}

// ---------------------------------------------------------------------------------------------
// Random cases.

/// A twist with rotation angle in `[0, π)` (uniform direction) and translation of magnitude up
/// to `10^scale` metres.
fn twist() -> impl Strategy<Value = Vector6<f64>> {
    (
        prop::array::uniform3(-1.0..1.0f64),
        0.0..PI,
        prop::array::uniform3(-1.0..1.0f64),
        -3.0..3.0f64,
    )
        .prop_filter("direction must not vanish", |(d, ..)| {
            Vector3::from(*d).norm() > 1e-3
        })
        .prop_map(|(d, angle, v, scale)| {
            let w = Vector3::from(d).normalize() * angle;
            tangent(&w, &(Vector3::from(v) * 10f64.powf(scale)))
        })
}

fn raw_matrix() -> impl Strategy<Value = Matrix3<f64>> {
    (prop::array::uniform9(-2.0..2.0f64), -6.0..6.0f64)
        .prop_map(|(m, scale)| Matrix3::from_row_slice(&m) * 10f64.powf(scale))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn laws_hold_on_random_cases(a in twist(), b in twist(), c in twist()) {
        check_all(&a, &b, &c);
    }

    #[test]
    fn projections_return_rotations_on_random_input(m in raw_matrix()) {
        check_projection_output(&m);
    }

    #[test]
    fn projections_return_rotations_near_rank_deficiency(
        m in raw_matrix(),
        w in prop::array::uniform3(-3.0..3.0f64),
        k in 0usize..3,
        eps in -16.0..-6.0f64,
    ) {
        // A rotation with one column (nearly) collapsed, plus noise.
        let r = so3::exp(&Vector3::from(w));
        let mut d = Vector3::new(1.0, 1.0, 1.0);
        d[k] = 10f64.powf(eps);
        let near = r * Matrix3::from_diagonal(&d) + m * 1e-9;
        check_projection_output(&near);
    }
}
