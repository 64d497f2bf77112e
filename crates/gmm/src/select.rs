//! Choosing the number of components: BIC or held-out data, over candidate counts.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{Gmm, GmmError, GmmParams};

/// How [`select_components`] scores a candidate count. Every score is "lower is better".
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub enum SelectionCriterion {
    /// BIC on the training data (no validation data needed).
    Bic,
    /// Minus the mean log density of the validation data.
    ValidationLogLikelihood,
    /// Mean squared error (summed over outputs, averaged over rows) of the GMR prediction
    /// of the other dimensions from `inputs` on the validation data.
    ValidationRegression {
        /// The conditioning dimensions (see [`Gmm::condition`]).
        inputs: Vec<usize>,
    },
}

/// The score of one candidate count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CandidateScore {
    /// The number of components tried.
    pub n_components: usize,
    /// The criterion's value (lower is better).
    pub score: f64,
    /// The training mean log-likelihood reached.
    pub train_lower_bound: f64,
}

/// The result of [`select_components`].
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    /// The chosen count (lowest score; the smaller count on ties).
    pub n_components: usize,
    /// All candidates, in the order given.
    pub scores: Vec<CandidateScore>,
    /// The model fitted with the chosen count.
    pub model: Gmm,
}

/// Fits `params` (its `n_components` is overridden) once per candidate count on `train`
/// (`n × d` row-major) and keeps the best by `criterion`.
///
/// The paper (§V-C) found the best count grows in proportion to the number of samples, so
/// candidates are best given as fractions of the training size (e.g. `n/64 … n/8`); held-out
/// criteria guard against the over-fitting that many small components bring.
///
/// ```
/// use kinedec_gmm::{GmmParams, SelectionCriterion, select_components};
/// use rand::SeedableRng;
/// use rand_xoshiro::Xoshiro256PlusPlus;
/// let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
/// let truth = kinedec_gmm::Gmm::from_parts(
///     kinedec_gmm::CovarianceType::Full, 1, vec![0.5, 0.5], vec![-4.0, 4.0], vec![1.0, 1.0])?;
/// let train = truth.sample(400, &mut rng);
/// let sel = select_components(&GmmParams::new(1), &train, None, 1, &[1, 2, 3], &SelectionCriterion::Bic, &mut rng)?;
/// assert_eq!(sel.n_components, 2);
/// # Ok::<(), kinedec_gmm::GmmError>(())
/// ```
pub fn select_components<R: Rng + ?Sized>(
    params: &GmmParams,
    train: &[f64],
    validation: Option<&[f64]>,
    d: usize,
    candidates: &[usize],
    criterion: &SelectionCriterion,
    rng: &mut R,
) -> Result<Selection, GmmError> {
    if candidates.is_empty() {
        return Err(GmmError::InvalidParameter {
            name: "candidates",
            value: "[]".into(),
            reason: "need at least one candidate count",
        });
    }
    let needs_validation = !matches!(criterion, SelectionCriterion::Bic);
    let validation = match (needs_validation, validation) {
        (true, None) => {
            return Err(GmmError::InvalidParameter {
                name: "validation",
                value: "None".into(),
                reason: "this criterion needs validation data",
            });
        }
        (_, v) => v,
    };
    let mut best: Option<(f64, Gmm, usize)> = None;
    let mut scores = Vec::with_capacity(candidates.len());
    for &k in candidates {
        let (gmm, report) = params.clone().n_components(k).fit(train, d, rng)?;
        let score = match criterion {
            SelectionCriterion::Bic => gmm.bic(train)?,
            SelectionCriterion::ValidationLogLikelihood => {
                -gmm.score(validation.unwrap_or_default())?
            }
            SelectionCriterion::ValidationRegression { inputs } => {
                regression_mse(&gmm, inputs, validation.unwrap_or_default())?
            }
        };
        scores.push(CandidateScore {
            n_components: k,
            score,
            train_lower_bound: report.best_restart().lower_bound,
        });
        let better = match &best {
            None => true,
            Some((s, _, bk)) => score < *s || (score == *s && k < *bk),
        };
        if better {
            best = Some((score, gmm, k));
        }
    }
    let (_, model, n_components) = best.ok_or(GmmError::NoSamples)?;
    Ok(Selection {
        n_components,
        scores,
        model,
    })
}

/// Mean over rows of the squared GMR error of the outputs given `inputs`.
fn regression_mse(gmm: &Gmm, inputs: &[usize], data: &[f64]) -> Result<f64, GmmError> {
    let d = gmm.dim();
    let c = gmm.condition(inputs)?;
    if data.is_empty() || !data.len().is_multiple_of(d) {
        return Err(GmmError::RaggedData {
            len: data.len(),
            dim: d,
        });
    }
    let n = data.len() / d;
    let xs: Vec<f64> = data
        .chunks_exact(d)
        .flat_map(|r| inputs.iter().map(move |&i| r[i]))
        .collect();
    let pred = c.predict_batch(&xs)?;
    let dy = c.output_dim();
    let mut sse = 0.0;
    for (row, p) in data.chunks_exact(d).zip(pred.chunks_exact(dy)) {
        for (&o, &pv) in c.outputs().iter().zip(p) {
            sse += (row[o] - pv).powi(2);
        }
    }
    Ok(sse / n as f64)
}

/// Candidate component counts for `n_samples` training samples: `n/128, n/64, n/32, n/16,
/// n/8` (clamped to `1..=n`, duplicates removed, increasing) — a grid around the paper's
/// observation that the best count grows in proportion to the data. On the paper's GMM arm
/// with 4096 random samples, `n/64 = 64` reached the reference precision.
///
/// ```
/// assert_eq!(kinedec_gmm::candidate_counts(4096), vec![32, 64, 128, 256, 512]);
/// assert_eq!(kinedec_gmm::candidate_counts(20), vec![1, 2]);
/// ```
pub fn candidate_counts(n_samples: usize) -> Vec<usize> {
    let mut v: Vec<usize> = [128, 64, 32, 16, 8]
        .iter()
        .map(|&f| (n_samples / f).clamp(1, n_samples.max(1)))
        .collect();
    v.dedup();
    v
}
