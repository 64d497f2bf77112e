//! Projections of raw 3×3 blocks onto SO(3): Gram–Schmidt (the paper's) and polar (SVD).

use nalgebra::{Matrix3, Vector3};

/// How a raw, learner-predicted 3×3 block is turned into a rotation.
///
/// Both methods always return a proper rotation (orthonormal, determinant +1), leave a rotation
/// unchanged (to rounding: they are idempotent) and are invariant to a positive scale of the
/// input. Degenerate input never produces NaN; the documented fallbacks are:
///
/// * [`Projection::GramSchmidt`] ([`gram_schmidt`]): a zero `x` column (relative to the
///   largest entry of the `x` and `y` columns) becomes the unit x axis; a `y` column parallel
///   to `x` becomes a fixed unit vector orthogonal to `x`; the raw `z` column is not read
///   (`z = x × y`).
/// * [`Projection::Polar`] ([`polar`]): a reflection-like input gets its smallest singular
///   direction flipped (`U diag(1, 1, −1) Vᵀ`); a rank-deficient input yields one of the (then
///   non-unique) nearest rotations; the zero matrix and non-finite input yield the identity.
///
/// ```
/// use kinedec_lie::{Matrix3, Projection};
/// let raw = Matrix3::new(1.0, 1e-13, 0.0, 0.0, 1e-13, 0.0, 0.0, 0.0, 0.0); // rank one
/// for p in [Projection::GramSchmidt, Projection::Polar] {
///     let r = p.apply(&raw);
///     assert!((r.determinant() - 1.0).abs() < 1e-12);
///     assert!((p.apply(&r) - r).norm() < 1e-14);
/// }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Projection {
    /// Gram–Schmidt on the columns x, y, z in that order (the paper's choice, the default).
    #[default]
    GramSchmidt,
    /// The nearest rotation in the Frobenius norm, from the SVD (polar decomposition).
    Polar,
}

impl Projection {
    /// Projects `m` onto SO(3) with this method.
    pub fn apply(self, m: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            Projection::GramSchmidt => gram_schmidt(m),
            Projection::Polar => polar(m),
        }
    }
}

const TINY: f64 = 1e-12;

/// `m` divided by its largest absolute entry (when that is positive and finite), so that huge
/// or tiny inputs neither overflow nor underflow; both projections are scale-invariant.
fn rescaled(m: &Matrix3<f64>) -> Matrix3<f64> {
    let s = m.amax();
    if s > 0.0 && s.is_finite() { m / s } else { *m }
}

/// Any unit vector orthogonal to the unit vector `x`.
fn any_orthogonal(x: &Vector3<f64>) -> Vector3<f64> {
    // Cross with the basis axis least aligned with x.
    let axis = if x.x.abs() <= x.y.abs() && x.x.abs() <= x.z.abs() {
        Vector3::x()
    } else if x.y.abs() <= x.z.abs() {
        Vector3::y()
    } else {
        Vector3::z()
    };
    x.cross(&axis).normalize()
}

/// Gram–Schmidt orthonormalisation of the columns x, y, z, in that order.
///
/// `x` is normalised; `y` loses its component along `x` (twice, for accuracy) and is
/// normalised; `z` is then the
/// unique unit vector completing a right-handed frame, `x × y`. For any input whose third column
/// has a positive component along `x × y` this is exactly classical Gram–Schmidt; it always
/// returns a rotation (determinant +1), so a learner's sign error on `z` cannot produce a
/// reflection.
///
/// The third column is not read. Degenerate input never gives NaN: with `s` the largest
/// absolute entry of the `x` and `y` columns, an `x` column of norm ≤ 1e-12·s (or a
/// non-finite one) is replaced by the unit x axis, and a `y` column whose part orthogonal to
/// `x` has norm ≤ 1e-12·s by a fixed unit vector orthogonal to `x`. Inputs of huge or tiny
/// magnitude are rescaled first, so they neither overflow nor underflow.
///
/// ```
/// use kinedec_lie::{gram_schmidt, Matrix3};
/// let r = gram_schmidt(&Matrix3::new(2.0, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 3.0));
/// assert!((r.determinant() - 1.0).abs() < 1e-12);
/// assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
/// ```
pub fn gram_schmidt(m: &Matrix3<f64>) -> Matrix3<f64> {
    let mut cx: Vector3<f64> = m.column(0).into_owned();
    let mut cy: Vector3<f64> = m.column(1).into_owned();
    // The magnitude of the input; rescale only when it could overflow or underflow.
    let mut s = cx.amax().max(cy.amax());
    if s.is_finite() && s > 0.0 && !(1e-150..=1e150).contains(&s) {
        let k = 1.0 / s;
        cx *= k;
        cy *= k;
        s = 1.0;
    }
    let nx = cx.norm();
    let x = if nx > TINY * s && nx.is_finite() {
        cx * (1.0 / nx)
    } else {
        Vector3::x()
    };
    let y_raw = cy - x * x.dot(&cy);
    let ny = y_raw.norm();
    let y = if ny > TINY * s && ny.is_finite() {
        // One re-orthogonalisation ("twice is enough"): when `y` is nearly parallel to `x`,
        // the first pass leaves an error of order ε·|cy|/|y_raw| along `x`; the second brings
        // it to rounding level, so the output is orthonormal to machine precision and the
        // projection is idempotent.
        let y1 = y_raw * (1.0 / ny);
        let y2 = y1 - x * x.dot(&y1);
        y2 * (1.0 / y2.norm())
    } else {
        any_orthogonal(&x)
    };
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

/// The rotation nearest to `m` in the Frobenius norm (polar decomposition via SVD).
///
/// `R = U · diag(1, 1, det(U Vᵀ)) · Vᵀ`, so the result is a proper rotation even when `m` is
/// closer to a reflection. Non-finite input yields the identity; a rank-deficient `m` yields
/// one of the (then non-unique) nearest rotations.
pub fn polar(m: &Matrix3<f64>) -> Matrix3<f64> {
    if !m.iter().all(|v| v.is_finite()) {
        return Matrix3::identity();
    }
    let m = &rescaled(m);
    if m.iter().all(|&v| v == 0.0) {
        return Matrix3::identity();
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return gram_schmidt(m);
    };
    let d = (u * v_t).determinant().signum();
    let d = if d == 0.0 { 1.0 } else { d };
    let r = u * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * v_t;
    if r.iter().all(|v| v.is_finite()) {
        r
    } else {
        gram_schmidt(m)
    }
}
