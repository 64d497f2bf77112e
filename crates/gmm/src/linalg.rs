//! Small dense-algebra helpers: validated sample matrices, Cholesky precision factors.

use nalgebra::DMatrix;

use crate::GmmError;

/// `ln(2π)`.
pub(crate) const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// A validated `n × d` sample matrix stored column-major (each dimension contiguous), the
/// layout the EM kernels and faer want.
#[derive(Debug, Clone)]
pub(crate) struct Samples {
    pub n: usize,
    pub d: usize,
    /// Column-major `n × d`.
    pub x: Vec<f64>,
}

impl Samples {
    /// Checks a row-major `n × d` buffer (whole rows, all finite, at least one row) and
    /// transposes it to column-major.
    pub fn from_row_major(data: &[f64], d: usize, what: &'static str) -> Result<Self, GmmError> {
        if d == 0 {
            return Err(GmmError::ZeroDimension);
        }
        if !data.len().is_multiple_of(d) {
            return Err(GmmError::RaggedData {
                len: data.len(),
                dim: d,
            });
        }
        let n = data.len() / d;
        if n == 0 {
            return Err(GmmError::NoSamples);
        }
        check_finite(data, d, what)?;
        let mut x = vec![0.0; n * d];
        for (i, row) in data.chunks_exact(d).enumerate() {
            for (j, &v) in row.iter().enumerate() {
                x[j * n + i] = v;
            }
        }
        Ok(Self { n, d, x })
    }

    /// Column `j` (all samples' coordinate `j`).
    #[inline]
    pub fn col(&self, j: usize) -> &[f64] {
        &self.x[j * self.n..(j + 1) * self.n]
    }

    /// A faer view of the whole matrix.
    pub fn view(&self) -> faer::MatRef<'_, f64> {
        faer::MatRef::from_column_major_slice(&self.x, self.n, self.d)
    }

    /// Row `i` gathered into `out`.
    pub fn row_into(&self, i: usize, out: &mut [f64]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.x[j * self.n + i];
        }
    }
}

/// Rejects NaN and infinities in a row-major buffer with row length `d`.
pub(crate) fn check_finite(data: &[f64], d: usize, what: &'static str) -> Result<(), GmmError> {
    match data.iter().position(|v| !v.is_finite()) {
        Some(p) => Err(GmmError::NonFinite {
            what,
            row: p / d.max(1),
            col: p % d.max(1),
            value: data[p],
        }),
        None => Ok(()),
    }
}

/// The lower Cholesky factor `L` (`Σ = L Lᵀ`) of a symmetric `d × d` matrix given row-major,
/// returned row-major; `None` if it is not (numerically) positive definite.
pub(crate) fn cholesky_lower(cov: &[f64], d: usize) -> Option<DMatrix<f64>> {
    let m = DMatrix::from_row_slice(d, d, cov);
    let chol = nalgebra::Cholesky::new(m)?;
    let l = chol.unpack();
    let ok = (0..d).all(|i| {
        let v = l[(i, i)];
        v.is_finite() && v > 0.0
    }) && l.iter().all(|v| v.is_finite());
    ok.then_some(l)
}

/// The precision Cholesky factor of a covariance, as scikit-learn keeps it: the upper
/// triangular `P = L⁻ᵀ` with `P Pᵀ = Σ⁻¹`, so that the Mahalanobis distance is
/// `‖(x − µ)ᵀ P‖²`, and `ln|P| = −½ ln|Σ|`.
///
/// Returns `P` **column-major** (ready for faer) and `ln|P|`, or `None` if `Σ` is not positive
/// definite.
pub(crate) fn precision_cholesky(cov: &[f64], d: usize) -> Option<(Vec<f64>, f64)> {
    let l = cholesky_lower(cov, d)?;
    let log_det_p = -(0..d).map(|i| l[(i, i)].ln()).sum::<f64>();
    let l_inv = l.solve_lower_triangular(&DMatrix::identity(d, d))?;
    // P = L⁻ᵀ; nalgebra is column-major, so P's column-major data is L⁻¹'s transpose.
    let p = l_inv.transpose();
    if !p.iter().all(|v| v.is_finite()) || !log_det_p.is_finite() {
        return None;
    }
    Some((p.as_slice().to_vec(), log_det_p))
}
