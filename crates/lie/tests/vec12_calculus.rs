//! Law tests of the 12-vector layout ([`raw_affine`], [`raw_derivative`], [`to_vec12`],
//! [`compose_raw`]) and of the projection derivatives ([`Projection::derivative`]): curated
//! cases plus proptest random ones.
//!
//! Tolerances: layout conversions are exact (`==`); raw products 1e-12 relative to the entry
//! size; analytic derivatives against independent closed forms 1e-12, against central
//! differences (step 1e-6 relative to the input) 1e-7 relative to `‖dm‖/σ_min`-scaled
//! magnitudes (the central difference's own error is ~1e-10 there).

use kinedec_lie::{
    Matrix3, Matrix4, Projection, Se3, Vec12, Vector3, Vector6, compose_raw, gram_schmidt,
    gram_schmidt_derivative, polar, polar_derivative, raw_affine, raw_derivative, raw_rotation,
    raw_translation, so3, to_vec12, vec12_from_parts,
};
use proptest::prelude::*;

const PRODUCT_TOL: f64 = 1e-12;
const CLOSED_FORM_TOL: f64 = 1e-12;
const FD_TOL: f64 = 1e-7;

const PROJECTIONS: [Projection; 2] = [Projection::GramSchmidt, Projection::Polar];

fn seq12() -> Vec12 {
    std::array::from_fn(|i| (i + 1) as f64)
}

/// The central difference of `p.apply` at `m` along `dm`, step `1e-6·max(1, |m|)/|dm|`.
fn central_difference(p: Projection, m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Matrix3<f64> {
    let h = 1e-6 * m.norm().max(1.0) / dm.norm();
    (p.apply(&(m + dm * h)) - p.apply(&(m - dm * h))) / (2.0 * h)
}

/// Checks the analytic derivative against central differences and checks it is a tangent of
/// SO(3) at the projection (`Rᵀ·dR` skew).
fn check_derivative(m: &Matrix3<f64>, dm: &Matrix3<f64>) {
    for p in PROJECTIONS {
        let d = p.derivative(m, dm);
        let fd = central_difference(p, m, dm);
        // Relative to the derivative's natural size |dm|/|m| (both maps are 0-homogeneous).
        let size = dm.norm() / m.norm();
        let gap = (d - fd).norm() / size;
        assert!(gap < FD_TOL, "{p:?} at {m} along {dm}: {gap:e}");
        let w = p.apply(m).transpose() * d;
        assert!(
            (w + w.transpose()).norm() / size < 1e-12,
            "{p:?}: derivative is not tangent at {m}"
        );
    }
}

#[test]
fn the_layout_is_rotation_row_major_then_translation() {
    let v = seq12();
    let m = raw_affine(&v);
    let expected = Matrix4::new(
        1.0, 2.0, 3.0, 10.0, //
        4.0, 5.0, 6.0, 11.0, //
        7.0, 8.0, 9.0, 12.0, //
        0.0, 0.0, 0.0, 1.0,
    );
    assert_eq!(m, expected);
    let mut d = expected;
    d[(3, 3)] = 0.0;
    assert_eq!(raw_derivative(&v), d);
    assert_eq!(
        raw_rotation(&v),
        Matrix3::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0)
    );
    assert_eq!(raw_translation(&v), Vector3::new(10.0, 11.0, 12.0));
    assert_eq!(to_vec12(&m), v);
    assert_eq!(to_vec12(&d), v);
    assert_eq!(vec12_from_parts(&raw_rotation(&v), &raw_translation(&v)), v);
    // The last row of a 4×4 matrix is not read.
    let mut junk = m;
    junk.set_row(3, &nalgebra::RowVector4::new(5.0, 6.0, 7.0, 8.0));
    assert_eq!(to_vec12(&junk), v);
}

#[test]
fn the_layout_agrees_with_se3() {
    for xi in [
        Vector6::zeros(),
        Vector6::new(0.3, -0.2, 0.9, 1.0, -2.0, 0.5),
        Vector6::new(3.1, 0.0, 0.0, 1e3, 0.0, -4e2),
    ] {
        let g = Se3::exp(&xi);
        assert_eq!(raw_affine(&g.to_vec12()), g.to_homogeneous());
        assert_eq!(to_vec12(&g.to_homogeneous()), g.to_vec12());
        assert_eq!(&raw_rotation(&g.to_vec12()), g.rotation());
        assert_eq!(&raw_translation(&g.to_vec12()), g.translation());
    }
}

#[test]
fn raw_derivative_is_the_tangent_of_raw_affine() {
    // raw_affine is affine in v: its increment along dv is raw_derivative(dv) (to rounding).
    let v = seq12();
    let dv: Vec12 = std::array::from_fn(|i| (i as f64 * 0.7).sin());
    let moved: Vec12 = std::array::from_fn(|i| v[i] + dv[i]);
    let gap = (raw_affine(&moved) - raw_affine(&v) - raw_derivative(&dv)).amax();
    assert!(gap < 1e-14, "{gap:e}");
}

#[test]
fn derivatives_match_an_independent_planar_closed_form() {
    // In the plane z = const both projections of [[p, q], [r, s]] (det > 0, third axis 1) are
    // rotations about z, with closed-form angles: Gram–Schmidt keeps the x column,
    // θ = atan2(r, p); the nearest rotation maximises tr(Rᵀ M), θ = atan2(r − q, p + s).
    let (p, q, r, s) = (1.3, -0.4, 0.7, 0.9);
    let (dp, dq, dr, ds) = (0.2, 0.5, -0.3, 0.8);
    let planar = |p: f64, q: f64, r: f64, s: f64| Matrix3::new(p, q, 0.0, r, s, 0.0, 0.0, 0.0, 1.0);
    let m = planar(p, q, r, s);
    let dm = planar(dp, dq, dr, ds) - Matrix3::from_diagonal(&Vector3::new(0.0, 0.0, 1.0));
    let rz_dot = |theta: f64, dtheta: f64| {
        let (sn, cs) = theta.sin_cos();
        Matrix3::new(-sn, -cs, 0.0, cs, -sn, 0.0, 0.0, 0.0, 0.0) * dtheta
    };
    let theta_gs = r.atan2(p);
    let dtheta_gs = (p * dr - r * dp) / (p * p + r * r);
    let expected_gs = rz_dot(theta_gs, dtheta_gs);
    assert!((gram_schmidt(&m) - so3::exp(&(Vector3::z() * theta_gs))).norm() < 1e-15);
    let gap = (gram_schmidt_derivative(&m, &dm) - expected_gs).norm();
    assert!(gap < CLOSED_FORM_TOL, "Gram–Schmidt: {gap:e}");

    let (a, b) = (p + s, r - q);
    let theta_polar = b.atan2(a);
    let dtheta_polar = (a * (dr - dq) - b * (dp + ds)) / (a * a + b * b);
    let expected_polar = rz_dot(theta_polar, dtheta_polar);
    assert!((polar(&m) - so3::exp(&(Vector3::z() * theta_polar))).norm() < 1e-14);
    let gap = (polar_derivative(&m, &dm) - expected_polar).norm();
    assert!(gap < CLOSED_FORM_TOL, "polar: {gap:e}");
}

#[test]
fn polar_derivative_at_a_rotation_is_the_skew_part() {
    // At M = R (S = I) the Sylvester equation gives Ω = skew(Rᵀ dM), dR = R Ω.
    for w in [
        Vector3::zeros(),
        Vector3::new(0.4, -0.3, 0.8),
        Vector3::new(0.0, 3.0, 0.1),
    ] {
        let r = so3::exp(&w);
        let dm = Matrix3::new(0.1, -0.4, 0.7, 0.3, 0.2, -0.9, -0.2, 0.5, 0.3);
        let a = r.transpose() * dm;
        let expected = r * (a - a.transpose()) / 2.0;
        let gap = (polar_derivative(&r, &dm) - expected).norm();
        assert!(gap < CLOSED_FORM_TOL, "at exp({w}): {gap:e}");
    }
}

#[test]
fn derivatives_match_central_differences_on_curated_cases() {
    let r0 = so3::exp(&Vector3::new(0.4, -0.3, 0.8));
    let dm = Matrix3::new(0.3, -0.1, 0.2, 0.5, 0.1, -0.4, 0.2, 0.7, 0.1);
    let cases = [
        Matrix3::new(1.1, 0.2, -0.3, 0.1, 0.9, 0.2, -0.2, 0.3, 1.2),
        r0,
        r0 + Matrix3::new(0.01, -0.02, 0.03, 0.0, 0.015, -0.01, 0.02, 0.0, -0.01),
        // Anisotropic: singular values 3, 1, 0.2.
        r0 * Matrix3::from_diagonal(&Vector3::new(3.0, 1.0, 0.2)) * so3::exp(&Vector3::x()),
        // Closer to a reflection: the polar factor flips the smallest direction.
        r0 * Matrix3::from_diagonal(&Vector3::new(1.0, 0.8, -0.3)),
        // x and y columns at 10° to each other.
        Matrix3::new(1.0, 0.985, 0.0, 0.0, 0.174, 0.0, 0.0, 0.0, 1.0),
    ];
    for m in &cases {
        check_derivative(m, &dm);
        // Scale invariance, including scales that would overflow or underflow the products.
        for c in [1e-200, 1e-3, 1e3, 1e200] {
            for p in PROJECTIONS {
                let scaled = p.derivative(&(m * c), &(dm * c));
                let gap = (scaled - p.derivative(m, &dm)).norm();
                assert!(gap < 1e-12, "{p:?} at scale {c:e}: {gap:e}");
            }
        }
    }
}

#[test]
fn derivatives_are_zero_where_the_projection_falls_back() {
    let dm = Matrix3::new(0.3, -0.1, 0.2, 0.5, 0.1, -0.4, 0.2, 0.7, 0.1);
    let mut nan = Matrix3::identity();
    nan[(1, 2)] = f64::NAN;
    let zero_x = Matrix3::new(0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0);
    let parallel = Matrix3::new(1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0);
    for (m, which) in [
        (Matrix3::zeros(), PROJECTIONS.as_slice()),
        (nan, PROJECTIONS.as_slice()),
        (zero_x, &[Projection::GramSchmidt]),
        (parallel, &[Projection::GramSchmidt]),
    ] {
        for p in which {
            assert_eq!(p.derivative(&m, &dm), Matrix3::zeros(), "{p:?} at {m}");
        }
    }
    // A non-finite direction gives zero too, never NaN.
    let mut bad = dm;
    bad[(0, 0)] = f64::INFINITY;
    for p in PROJECTIONS {
        assert_eq!(p.derivative(&Matrix3::identity(), &bad), Matrix3::zeros());
    }
}

#[test]
fn gram_schmidt_derivative_ignores_the_z_column() {
    let m = Matrix3::new(2.0, 0.5, 0.1, 0.0, 1.0, 0.3, 0.0, 0.2, 0.9);
    let dm = Matrix3::new(0.1, -0.4, 0.0, 0.3, 0.2, 0.0, -0.2, 0.5, 0.0);
    let mut dz = dm;
    dz.set_column(2, &Vector3::new(1e6, -3.0, 8.0));
    let mut mz = m;
    mz.set_column(2, &Vector3::new(-4.0, 1e5, 0.0));
    assert_eq!(
        gram_schmidt_derivative(&mz, &dz),
        gram_schmidt_derivative(&m, &dm)
    );
}

/// A raw 3×3 matrix well away from rank deficiency: a rotation times singular values in
/// [0.2, 3] times a rotation, or a reflection-like one whose negative singular value is half
/// the smallest other, so that the polar factor's Sylvester equation stays well conditioned
/// (`sᵢ + sⱼ ≥ 0.1`).
fn well_conditioned() -> impl Strategy<Value = Matrix3<f64>> {
    (
        prop::array::uniform3(-3.0..3.0f64),
        prop::array::uniform3(0.2..3.0f64),
        prop::array::uniform3(-3.0..3.0f64),
        prop::bool::ANY,
    )
        .prop_map(|(a, s, b, flip)| {
            let mut d = Vector3::from(s);
            if flip {
                d.z = -0.5 * d.x.min(d.y);
            }
            so3::exp(&Vector3::from(a)) * Matrix3::from_diagonal(&d) * so3::exp(&Vector3::from(b))
        })
}

fn raw12() -> impl Strategy<Value = Vec12> {
    prop::array::uniform12(-10.0..10.0f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn compose_raw_is_the_affine_product(a in raw12(), b in raw12()) {
        let product = raw_affine(&a) * raw_affine(&b);
        let composed = raw_affine(&compose_raw(&a, &b));
        let size = 1.0 + product.amax();
        prop_assert!((composed - product).amax() / size < PRODUCT_TOL);
    }

    #[test]
    fn derivatives_match_central_differences_on_random_input(
        m in well_conditioned(),
        dm in prop::array::uniform9(-1.0..1.0f64),
    ) {
        let dm = Matrix3::from_row_slice(&dm);
        prop_assume!(dm.norm() > 1e-3);
        // Gram–Schmidt also needs the x and y columns away from parallel.
        let x: Vector3<f64> = m.column(0).into_owned();
        let y: Vector3<f64> = m.column(1).into_owned();
        prop_assume!(x.cross(&y).norm() > 0.1 * x.norm() * y.norm());
        check_derivative(&m, &dm);
    }
}
