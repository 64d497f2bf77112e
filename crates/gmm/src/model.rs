//! The fitted mixture [`Gmm`]: parameters, densities, sampling, information criteria, serde.

use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::em;
use crate::linalg::{Samples, check_finite, cholesky_lower, precision_cholesky};
use crate::{CovarianceType, GmmError};

/// A fitted Gaussian mixture `p(z) = Σₖ πₖ N(z; µₖ, Σₖ)` in `d` dimensions.
///
/// Obtained from [`crate::GmmParams::fit`], [`Gmm::from_parts`] or deserialisation (which
/// validates: sizes, finiteness, weights summing to one, symmetric positive definite
/// covariances). Besides the parameters it keeps each component's precision Cholesky factor
/// `Pₖ` (`Pₖ Pₖᵀ = Σₖ⁻¹`) and `ln|Pₖ| = −½ ln|Σₖ|`, so densities need no factorisation.
///
/// Layouts: [`Gmm::means`] is `K × d` row-major; [`Gmm::covariances`] is `K` row-major
/// `d × d` matrices one after the other (a diagonal model stores full matrices with zero
/// off-diagonal entries). Data passed in are `n × d` row-major.
///
/// ```
/// use kinedec_gmm::{CovarianceType, Gmm};
/// // One standard normal in 2-D: log density at the mean is −ln(2π).
/// let g = Gmm::from_parts(CovarianceType::Full, 2, vec![1.0], vec![0.0, 0.0], vec![1.0, 0.0, 0.0, 1.0])?;
/// let l = g.score_samples(&[0.0, 0.0])?;
/// assert!((l[0] + (2.0 * std::f64::consts::PI).ln()).abs() < 1e-12);
/// let back = Gmm::from_json(&g.to_json()?)?;
/// assert_eq!(back, g);
/// # Ok::<(), kinedec_gmm::GmmError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GmmFile", into = "GmmFile")]
pub struct Gmm {
    cov_type: CovarianceType,
    d: usize,
    weights: Vec<f64>,
    means: Vec<f64>,
    covariances: Vec<f64>,
    /// Per component `Pₖ` column-major `d × d` (upper triangular).
    prec_chol: Vec<f64>,
    log_det_prec: Vec<f64>,
}

/// The on-disk form of a [`Gmm`] (precision factors are recomputed on load).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GmmFile {
    format: String,
    version: u32,
    covariance_type: CovarianceType,
    dim: usize,
    n_components: usize,
    weights: Vec<f64>,
    means: Vec<Vec<f64>>,
    covariances: Vec<Vec<Vec<f64>>>,
}

const FORMAT: &str = "kinedec-gmm";

impl From<Gmm> for GmmFile {
    fn from(g: Gmm) -> Self {
        let d = g.d;
        GmmFile {
            format: FORMAT.into(),
            version: 1,
            covariance_type: g.cov_type,
            dim: d,
            n_components: g.n_components(),
            weights: g.weights.clone(),
            means: g.means.chunks_exact(d).map(<[f64]>::to_vec).collect(),
            covariances: g
                .covariances
                .chunks_exact(d * d)
                .map(|c| c.chunks_exact(d).map(<[f64]>::to_vec).collect())
                .collect(),
        }
    }
}

impl TryFrom<GmmFile> for Gmm {
    type Error = GmmError;
    fn try_from(f: GmmFile) -> Result<Self, GmmError> {
        if f.format != FORMAT || f.version != 1 {
            return Err(GmmError::InvalidModel(format!(
                "format {:?} version {} (expected {FORMAT:?} version 1)",
                f.format, f.version
            )));
        }
        let d = f.dim;
        if f.weights.len() != f.n_components
            || f.means.len() != f.n_components
            || f.covariances.len() != f.n_components
        {
            return Err(GmmError::InvalidModel(format!(
                "n_components = {} but {} weights, {} means, {} covariances",
                f.n_components,
                f.weights.len(),
                f.means.len(),
                f.covariances.len()
            )));
        }
        // Every shape is checked against what the file holds before anything is allocated: a
        // claimed `dim` of 10⁹ must not reserve gigabytes for means the file does not have.
        if let Some((k, m)) = f.means.iter().enumerate().find(|(_, m)| m.len() != d) {
            return Err(GmmError::InvalidModel(format!(
                "mean {k} has {} entries, dim = {d}",
                m.len()
            )));
        }
        if let Some(k) = f
            .covariances
            .iter()
            .position(|c| c.len() != d || c.iter().any(|r| r.len() != d))
        {
            return Err(GmmError::InvalidModel(format!(
                "covariance {k} is not {d} × {d}"
            )));
        }
        // Both counts are now sizes of the file's own arrays, so the products cannot overflow.
        let means: Vec<f64> = f.means.concat();
        let covs: Vec<f64> = f.covariances.iter().flatten().flatten().copied().collect();
        Gmm::from_parts(f.covariance_type, d, f.weights, means, covs)
    }
}

impl Gmm {
    /// Internal constructor from already consistent parts.
    pub(crate) fn from_raw(
        cov_type: CovarianceType,
        d: usize,
        weights: Vec<f64>,
        means: Vec<f64>,
        covariances: Vec<f64>,
        prec_chol: Vec<f64>,
        log_det_prec: Vec<f64>,
    ) -> Self {
        Self {
            cov_type,
            d,
            weights,
            means,
            covariances,
            prec_chol,
            log_det_prec,
        }
    }

    /// Builds a mixture from its parameters, validating them: `d ≥ 1`, `K ≥ 1`, sizes
    /// (`weights` K, `means` K·d row-major, `covariances` K row-major d × d), all finite,
    /// weights ≥ 0 summing to 1 within 1e-6 (renormalised when off by more than 1e-12),
    /// covariances symmetric (within 1e-9 relative), positive definite, and for
    /// [`CovarianceType::Diagonal`] with zero off-diagonal entries.
    pub fn from_parts(
        cov_type: CovarianceType,
        d: usize,
        weights: Vec<f64>,
        means: Vec<f64>,
        covariances: Vec<f64>,
    ) -> Result<Self, GmmError> {
        if d == 0 {
            return Err(GmmError::ZeroDimension);
        }
        let k = weights.len();
        if k == 0 {
            return Err(GmmError::InvalidModel("no components".into()));
        }
        // Saturating: a huge `d` is a size mismatch, never an overflow.
        if means.len() != k.saturating_mul(d) {
            return Err(GmmError::SizeMismatch {
                what: "means",
                got: means.len(),
                expected: k.saturating_mul(d),
            });
        }
        if covariances.len() != k.saturating_mul(d).saturating_mul(d) {
            return Err(GmmError::SizeMismatch {
                what: "covariances",
                got: covariances.len(),
                expected: k.saturating_mul(d).saturating_mul(d),
            });
        }
        check_finite(&weights, 1, "weights")?;
        check_finite(&means, d, "means")?;
        check_finite(&covariances, d, "covariances")?;
        if let Some(i) = weights.iter().position(|&w| w < 0.0) {
            return Err(GmmError::InvalidModel(format!(
                "weight {i} = {} is negative",
                weights[i]
            )));
        }
        let sum: f64 = weights.iter().sum();
        if (sum - 1.0).abs() > 1e-6 {
            return Err(GmmError::InvalidModel(format!(
                "weights sum to {sum}, not 1"
            )));
        }
        // Renormalise only what is visibly off, so a save/load round trip is bit-exact.
        let weights: Vec<f64> = if (sum - 1.0).abs() > 1e-12 {
            weights.iter().map(|w| w / sum).collect()
        } else {
            weights
        };
        let mut prec_chol = Vec::with_capacity(k * d * d);
        let mut log_det_prec = Vec::with_capacity(k);
        for (c, cov) in covariances.chunks_exact(d * d).enumerate() {
            let scale = cov.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            for a in 0..d {
                for b in 0..a {
                    let (x, y) = (cov[a * d + b], cov[b * d + a]);
                    if (x - y).abs() > 1e-9 * scale {
                        return Err(GmmError::InvalidModel(format!(
                            "covariance {c} is not symmetric: ({a},{b}) = {x} but ({b},{a}) = {y}"
                        )));
                    }
                    if cov_type == CovarianceType::Diagonal && x != 0.0 {
                        return Err(GmmError::InvalidModel(format!(
                            "diagonal model but covariance {c} has ({a},{b}) = {x}"
                        )));
                    }
                }
            }
            let (p, l) = precision_cholesky(cov, d).ok_or_else(|| {
                GmmError::InvalidModel(format!("covariance {c} is not positive definite"))
            })?;
            prec_chol.extend_from_slice(&p);
            log_det_prec.push(l);
        }
        Ok(Self::from_raw(
            cov_type,
            d,
            weights,
            means,
            covariances,
            prec_chol,
            log_det_prec,
        ))
    }

    /// Serialises to JSON (the format [`Gmm::from_json`] reads).
    pub fn to_json(&self) -> Result<String, GmmError> {
        serde_json::to_string(self).map_err(|e| GmmError::Serde(e.to_string()))
    }

    /// Reads a model written by [`Gmm::to_json`], validating it as [`Gmm::from_parts`] does.
    pub fn from_json(s: &str) -> Result<Self, GmmError> {
        serde_json::from_str(s).map_err(|e| GmmError::Serde(e.to_string()))
    }

    /// The covariance shape.
    pub fn covariance_type(&self) -> CovarianceType {
        self.cov_type
    }
    /// The dimension `d`.
    pub fn dim(&self) -> usize {
        self.d
    }
    /// The number of components `K`.
    pub fn n_components(&self) -> usize {
        self.weights.len()
    }
    /// Mixing weights `πₖ` (sum to 1).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }
    /// Means, `K × d` row-major.
    pub fn means(&self) -> &[f64] {
        &self.means
    }
    /// Covariances, `K` row-major `d × d` matrices.
    pub fn covariances(&self) -> &[f64] {
        &self.covariances
    }
    /// Mean of component `k`, or `None` if `k ≥ K`.
    pub fn mean(&self, k: usize) -> Option<&[f64]> {
        self.means.get(k * self.d..(k + 1) * self.d)
    }
    /// Covariance of component `k` (row-major `d × d`), or `None` if `k ≥ K`.
    pub fn covariance(&self, k: usize) -> Option<&[f64]> {
        let dd = self.d * self.d;
        self.covariances.get(k * dd..(k + 1) * dd)
    }

    pub(crate) fn mean_unchecked(&self, k: usize) -> &[f64] {
        &self.means[k * self.d..(k + 1) * self.d]
    }
    pub(crate) fn prec_chol_unchecked(&self, k: usize) -> &[f64] {
        let dd = self.d * self.d;
        &self.prec_chol[k * dd..(k + 1) * dd]
    }
    pub(crate) fn log_det_prec_unchecked(&self, k: usize) -> f64 {
        self.log_det_prec[k]
    }

    fn samples(&self, data: &[f64]) -> Result<Samples, GmmError> {
        Samples::from_row_major(data, self.d, "data")
    }

    /// Log density `ln p(z)` of each row of `data` (`n × d` row-major), normalised in every
    /// dimension: `ln Σₖ πₖ exp(−½(d ln 2π + ln|Σₖ| + (z − µₖ)ᵀ Σₖ⁻¹ (z − µₖ)))`.
    pub fn score_samples(&self, data: &[f64]) -> Result<Vec<f64>, GmmError> {
        let s = self.samples(data)?;
        Ok(em::log_likelihoods(self, &s))
    }

    /// Mean log density per sample of `data`.
    pub fn score(&self, data: &[f64]) -> Result<f64, GmmError> {
        Ok(em::mean_in_order(&self.score_samples(data)?))
    }

    /// Posterior component probabilities (responsibilities), `n × K` row-major.
    pub fn predict_proba(&self, data: &[f64]) -> Result<Vec<f64>, GmmError> {
        let s = self.samples(data)?;
        let k = self.n_components();
        let mut buf = em::EStepBuffers::new(s.n, s.d, k);
        em::e_step(self, &s, &mut buf);
        Ok(buf.resp.to_row_major())
    }

    /// Most probable component of each row (ties to the lower index).
    pub fn predict(&self, data: &[f64]) -> Result<Vec<usize>, GmmError> {
        let k = self.n_components();
        let p = self.predict_proba(data)?;
        Ok(p.chunks_exact(k)
            .map(|r| {
                r.iter()
                    .enumerate()
                    .fold(
                        (0, f64::NEG_INFINITY),
                        |b, (i, &v)| if v > b.1 { (i, v) } else { b },
                    )
                    .0
            })
            .collect())
    }

    /// Draws `n` samples (`n × d` row-major): a component by its weight, then
    /// `µₖ + Lₖ ε` with `Σₖ = Lₖ Lₖᵀ` and `ε` standard normal.
    pub fn sample<R: Rng + ?Sized>(&self, n: usize, rng: &mut R) -> Vec<f64> {
        let (d, k) = (self.d, self.n_components());
        let factors: Vec<nalgebra::DMatrix<f64>> = (0..k)
            .map(|c| {
                let dd = d * d;
                cholesky_lower(&self.covariances[c * dd..(c + 1) * dd], d)
                    .unwrap_or_else(|| nalgebra::DMatrix::zeros(d, d))
            })
            .collect();
        let mut out = Vec::with_capacity(n * d);
        let mut eps = vec![0.0; d];
        for _ in 0..n {
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut c = k - 1;
            for (i, &w) in self.weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    c = i;
                    break;
                }
            }
            for e in eps.iter_mut() {
                *e = StandardNormal.sample(rng);
            }
            let l = &factors[c];
            let m = self.mean_unchecked(c);
            for a in 0..d {
                let v: f64 = (0..=a).map(|b| l[(a, b)] * eps[b]).sum();
                out.push(m[a] + v);
            }
        }
        out
    }

    /// Number of free parameters: means `K·d`, weights `K − 1`, covariances `K·d(d+1)/2`
    /// (full) or `K·d` (diagonal).
    pub fn n_parameters(&self) -> usize {
        let (k, d) = (self.n_components(), self.d);
        let cov = match self.cov_type {
            CovarianceType::Full => k * d * (d + 1) / 2,
            CovarianceType::Diagonal => k * d,
        };
        k * d + k - 1 + cov
    }

    /// Bayesian information criterion on `data`: `−2 ln L + p ln n` (lower is better).
    pub fn bic(&self, data: &[f64]) -> Result<f64, GmmError> {
        let l = self.score_samples(data)?;
        let n = l.len() as f64;
        Ok(-2.0 * l.iter().sum::<f64>() + self.n_parameters() as f64 * n.ln())
    }

    /// Akaike information criterion on `data`: `−2 ln L + 2p` (lower is better).
    pub fn aic(&self, data: &[f64]) -> Result<f64, GmmError> {
        let l = self.score_samples(data)?;
        Ok(-2.0 * l.iter().sum::<f64>() + 2.0 * self.n_parameters() as f64)
    }
}
