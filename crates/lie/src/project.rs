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

    /// The directional derivative of [`Projection::apply`] at `m` along `dm`,
    /// `d/dh apply(m + h·dm)` at `h = 0` (analytic: [`gram_schmidt_derivative`],
    /// [`polar_derivative`]).
    ///
    /// It is what the chain rule through a projected block output needs (the composed
    /// Jacobian, eq. 12). Where [`Projection::apply`] falls back to a constant (degenerate
    /// input), the derivative is zero.
    ///
    /// ```
    /// use kinedec_lie::{Matrix3, Projection, so3};
    /// let m = Matrix3::new(1.1, 0.2, -0.3, 0.1, 0.9, 0.2, -0.2, 0.3, 1.2);
    /// let dm = Matrix3::new(0.3, -0.1, 0.2, 0.5, 0.1, -0.4, 0.2, 0.7, 0.1);
    /// for p in [Projection::GramSchmidt, Projection::Polar] {
    ///     let (r, dr) = (p.apply(&m), p.derivative(&m, &dm));
    ///     // A rotation's tangent: Rᵀ·dR is skew-symmetric.
    ///     let w = r.transpose() * dr;
    ///     assert!((w + w.transpose()).norm() < 1e-12);
    /// }
    /// ```
    pub fn derivative(self, m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Matrix3<f64> {
        match self {
            Projection::GramSchmidt => gram_schmidt_derivative(m, dm),
            Projection::Polar => polar_derivative(m, dm),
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

/// `(m, dm)` divided by the largest absolute entry of `m` when that is outside
/// `[1e-150, 1e150]` (both projections are scale-invariant, so their derivative at `c·m` along
/// `dm` is the derivative at `m` along `dm / c`); `None` for non-finite input.
fn rescaled_pair(m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Option<(Matrix3<f64>, Matrix3<f64>)> {
    if !m.iter().chain(dm.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let s = m.amax();
    if s > 0.0 && !(1e-150..=1e150).contains(&s) {
        Some((m / s, dm / s))
    } else {
        Some((*m, *dm))
    }
}

/// The directional derivative of [`gram_schmidt`] at `m` along `dm` (analytic).
///
/// With `x = cx/‖cx‖` and `y = ŷ/‖ŷ‖`, `ŷ = cy − x(x·cy)`, the derivative of a normalisation
/// `u/‖u‖` along `du` is `(du − n(n·du))/‖u‖`, and `dz = dx × y + x × dy`. Only the `x` and
/// `y` columns of `dm` matter, as only those of `m` are read. Where [`gram_schmidt`] uses a
/// fallback (an `x` column, or the part of `y` orthogonal to it, of norm ≤ 1e-12 of the largest
/// entry of the two columns), and for non-finite input, the derivative is zero.
///
/// ```
/// use kinedec_lie::{Matrix3, gram_schmidt, gram_schmidt_derivative};
/// let m = Matrix3::new(2.0, 0.5, 0.1, 0.0, 1.0, 0.3, 0.0, 0.2, 0.9);
/// let dm = Matrix3::new(0.1, -0.4, 7.0, 0.3, 0.2, -9.0, -0.2, 0.5, 3.0);
/// let h = 1e-6;
/// let fd = (gram_schmidt(&(m + dm * h)) - gram_schmidt(&(m - dm * h))) / (2.0 * h);
/// assert!((gram_schmidt_derivative(&m, &dm) - fd).norm() < 1e-8);
/// ```
pub fn gram_schmidt_derivative(m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Matrix3<f64> {
    let Some((m, dm)) = rescaled_pair(m, dm) else {
        return Matrix3::zeros();
    };
    let cx: Vector3<f64> = m.column(0).into_owned();
    let cy: Vector3<f64> = m.column(1).into_owned();
    let dcx: Vector3<f64> = dm.column(0).into_owned();
    let dcy: Vector3<f64> = dm.column(1).into_owned();
    let s = cx.amax().max(cy.amax());
    let nx = cx.norm();
    if nx <= TINY * s || s == 0.0 {
        return Matrix3::zeros();
    }
    let x = cx / nx;
    let dx = (dcx - x * x.dot(&dcx)) / nx;
    let xy = x.dot(&cy);
    let y_raw = cy - x * xy;
    let ny = y_raw.norm();
    if ny <= TINY * s {
        return Matrix3::zeros();
    }
    let dy_raw = dcy - dx * xy - x * (dx.dot(&cy) + x.dot(&dcy));
    let y = y_raw / ny;
    let dy = (dy_raw - y * y.dot(&dy_raw)) / ny;
    let dz = dx.cross(&y) + x.cross(&dy);
    Matrix3::from_columns(&[dx, dy, dz])
}

/// The directional derivative of [`polar`] at `m` along `dm` (analytic).
///
/// Write `m = R·S` with `R = polar(m)` and `S` symmetric (`S = V·diag(σ1, σ2, ±σ3)·Vᵀ` from the
/// SVD `m = U·Σ·Vᵀ`, the sign being that of `det(U Vᵀ)`). Differentiating, `Rᵀ·dm = Ω·S + dS`
/// with `Ω = Rᵀ·dR` skew, so the skew part gives the Sylvester equation
/// `Ω·S + S·Ω = Rᵀ·dm − dmᵀ·R`, which is diagonal in the basis `V`:
/// `Ω'ᵢⱼ = A'ᵢⱼ / (sᵢ + sⱼ)`. Then `dR = R·V·Ω'·Vᵀ`. Where `sᵢ + sⱼ` vanishes (rank
/// deficiency: the nearest rotation is not unique there, nor differentiable) that entry is
/// set to zero; non-finite and zero input give zero.
///
/// ```
/// use kinedec_lie::{Matrix3, polar_derivative, so3};
/// // At a rotation R the derivative is R·skew(Rᵀ·dm): the skew part of the perturbation.
/// let r = so3::exp(&kinedec_lie::Vector3::new(0.4, -0.3, 0.8));
/// let dm = Matrix3::new(0.1, -0.4, 0.7, 0.3, 0.2, -0.9, -0.2, 0.5, 0.3);
/// let a = r.transpose() * dm;
/// let expected = r * (a - a.transpose()) / 2.0;
/// assert!((polar_derivative(&r, &dm) - expected).norm() < 1e-12);
/// ```
pub fn polar_derivative(m: &Matrix3<f64>, dm: &Matrix3<f64>) -> Matrix3<f64> {
    let Some((m, dm)) = rescaled_pair(m, dm) else {
        return Matrix3::zeros();
    };
    let scale = m.amax();
    if scale == 0.0 {
        return Matrix3::zeros();
    }
    let svd = m.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Matrix3::zeros();
    };
    let d = (u * v_t).determinant().signum();
    let d = if d == 0.0 { 1.0 } else { d };
    let sigma = svd.singular_values;
    // The same rotation as `polar`: U·diag(1, 1, d)·Vᵀ, the sign on the smallest singular
    // value (`svd` sorts them in decreasing order).
    let flip = Vector3::new(1.0, 1.0, d);
    let s = sigma.component_mul(&flip);
    let r = u * Matrix3::from_diagonal(&flip) * v_t;
    let v = v_t.transpose();
    let a = r.transpose() * dm;
    let a = v_t * (a - a.transpose()) * v;
    let omega = Matrix3::from_fn(|i, j| {
        let denom = s[i] + s[j];
        if i == j || denom.abs() <= TINY * scale {
            0.0
        } else {
            a[(i, j)] / denom
        }
    });
    r * v * omega * v_t
}
