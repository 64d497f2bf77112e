//! Hyper-parameters ([`GmmParams`]) and the EM driver that turns them into a fitted [`Gmm`].

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::em::{self, MStepConfig};
use crate::init::initial_responsibilities;
use crate::linalg::Samples;
use crate::{Gmm, GmmError};

/// Shape of the component covariances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CovarianceType {
    /// A full symmetric positive definite `d × d` matrix per component.
    #[default]
    Full,
    /// A diagonal matrix per component (axis-aligned ellipsoids).
    Diagonal,
}

/// How each EM restart chooses its starting point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum InitMethod {
    /// k-means++ seeding followed by up to 20 Lloyd iterations; the hard k-means clusters
    /// give the initial weights, means and covariances.
    #[default]
    KMeansPlusPlus,
    /// `K` distinct samples drawn uniformly as centres; every sample goes to its nearest
    /// centre, and those hard clusters give the initial parameters.
    RandomFromData,
}

/// What happened in one EM restart.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RestartReport {
    /// EM iterations (E-step + M-step pairs) run.
    pub iterations: usize,
    /// Whether the change of the mean log-likelihood fell below `tol` before `max_iter`.
    pub converged: bool,
    /// Mean log-likelihood per sample of the returned parameters (the EM lower bound at
    /// convergence).
    pub lower_bound: f64,
    /// Mean log-likelihood of the parameters after initialisation and after each iteration
    /// (`iterations + 1` values). Non-decreasing except after a re-seed.
    pub history: Vec<f64>,
    /// How many times an empty component was re-seeded during this restart.
    pub reseeded: usize,
}

/// The reports of all restarts of one [`GmmParams::fit`] and which one was kept.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// One report per restart, in the order they ran.
    pub restarts: Vec<RestartReport>,
    /// Index into `restarts` of the model returned (highest lower bound; the first on ties).
    pub best: usize,
}

impl FitReport {
    /// The report of the restart that was kept.
    ///
    /// # Panics
    ///
    /// If `best` is not an index into `restarts` — never for a report returned by
    /// [`GmmParams::fit`]; only a hand-edited report can be inconsistent.
    pub fn best_restart(&self) -> &RestartReport {
        &self.restarts[self.best]
    }
}

/// Hyper-parameters of a Gaussian mixture fitted by EM; [`GmmParams::fit`] returns the
/// fitted [`Gmm`].
///
/// ```
/// use kinedec_gmm::{CovarianceType, GmmParams};
/// use rand::SeedableRng;
/// use rand_xoshiro::Xoshiro256PlusPlus;
///
/// // Two well separated 1-D clusters.
/// let data: Vec<f64> = (0..200).map(|i| if i % 2 == 0 { -5.0 } else { 5.0 } + 0.01 * (i as f64).sin()).collect();
/// let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
/// let (gmm, report) = GmmParams::new(2)
///     .covariance(CovarianceType::Full)
///     .n_init(2)
///     .fit(&data, 1, &mut rng)?;
/// assert_eq!(report.restarts.len(), 2);
/// let mut means = gmm.means().to_vec();
/// means.sort_by(f64::total_cmp);
/// assert!((means[0] + 5.0).abs() < 0.01 && (means[1] - 5.0).abs() < 0.01);
/// # Ok::<(), kinedec_gmm::GmmError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GmmParams {
    n_components: usize,
    covariance: CovarianceType,
    init: InitMethod,
    n_init: usize,
    reg_covar: f64,
    tol: f64,
    max_iter: usize,
}

impl GmmParams {
    /// Defaults: full covariances, k-means++, 1 restart, `reg_covar = 1e-6`, `tol = 1e-3`
    /// (on the mean log-likelihood per sample), `max_iter = 100`.
    pub fn new(n_components: usize) -> Self {
        Self {
            n_components,
            covariance: CovarianceType::Full,
            init: InitMethod::KMeansPlusPlus,
            n_init: 1,
            reg_covar: 1e-6,
            tol: 1e-3,
            max_iter: 100,
        }
    }
    /// Sets the number of components `K`.
    pub fn n_components(mut self, k: usize) -> Self {
        self.n_components = k;
        self
    }
    /// Sets the covariance shape.
    pub fn covariance(mut self, c: CovarianceType) -> Self {
        self.covariance = c;
        self
    }
    /// Sets the initialisation method.
    pub fn init(mut self, m: InitMethod) -> Self {
        self.init = m;
        self
    }
    /// Sets the number of restarts (each draws a fresh initialisation); the best is kept.
    pub fn n_init(mut self, n: usize) -> Self {
        self.n_init = n;
        self
    }
    /// Sets the value added to every covariance diagonal (≥ 0, in data units squared).
    pub fn reg_covar(mut self, r: f64) -> Self {
        self.reg_covar = r;
        self
    }
    /// Sets the convergence threshold on the change of the mean log-likelihood (≥ 0;
    /// `0` runs exactly `max_iter` iterations).
    pub fn tol(mut self, t: f64) -> Self {
        self.tol = t;
        self
    }
    /// Sets the maximum number of EM iterations per restart (`0` returns the initialisation).
    pub fn max_iter(mut self, m: usize) -> Self {
        self.max_iter = m;
        self
    }

    /// The number of components.
    pub fn get_n_components(&self) -> usize {
        self.n_components
    }
    /// The covariance shape.
    pub fn get_covariance(&self) -> CovarianceType {
        self.covariance
    }
    /// The initialisation method.
    pub fn get_init(&self) -> InitMethod {
        self.init
    }
    /// The number of restarts.
    pub fn get_n_init(&self) -> usize {
        self.n_init
    }
    /// The covariance regularisation.
    pub fn get_reg_covar(&self) -> f64 {
        self.reg_covar
    }
    /// The convergence threshold.
    pub fn get_tol(&self) -> f64 {
        self.tol
    }
    /// The iteration cap.
    pub fn get_max_iter(&self) -> usize {
        self.max_iter
    }

    /// Checks the hyper-parameters on their own.
    pub fn validate(&self) -> Result<(), GmmError> {
        if self.n_components == 0 {
            return Err(GmmError::InvalidParameter {
                name: "n_components",
                value: "0".into(),
                reason: "need at least one component",
            });
        }
        if self.n_init == 0 {
            return Err(GmmError::InvalidParameter {
                name: "n_init",
                value: "0".into(),
                reason: "need at least one restart",
            });
        }
        if !(self.reg_covar.is_finite() && self.reg_covar >= 0.0) {
            return Err(GmmError::InvalidParameter {
                name: "reg_covar",
                value: self.reg_covar.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            return Err(GmmError::InvalidParameter {
                name: "tol",
                value: self.tol.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        Ok(())
    }

    fn checked_samples(&self, data: &[f64], d: usize) -> Result<Samples, GmmError> {
        self.validate()?;
        let s = Samples::from_row_major(data, d, "data")?;
        if s.n < self.n_components {
            return Err(GmmError::TooFewSamples {
                n_samples: s.n,
                n_components: self.n_components,
            });
        }
        Ok(s)
    }

    /// Fits the mixture to `data` (`n × d`, row-major) by EM with `n_init` restarts, each
    /// from its own initialisation drawn from `rng`; returns the restart with the highest
    /// final mean log-likelihood and the reports of all restarts.
    ///
    /// Empty components (total responsibility below 1e-6 samples) are **re-seeded**: the
    /// component is moved to the sample the model explains worst, with the data covariance
    /// shrunk by `K^(-2/d)`, and the event is counted in [`RestartReport::reseeded`].
    ///
    /// Errors: invalid hyper-parameters, `d = 0`, ragged or non-finite data, fewer samples than
    /// components, or a covariance that is not positive definite even after adding
    /// `reg_covar` ([`GmmError::SingularCovariance`]: increase `reg_covar` or use fewer
    /// components).
    pub fn fit<R: Rng + ?Sized>(
        &self,
        data: &[f64],
        d: usize,
        rng: &mut R,
    ) -> Result<(Gmm, FitReport), GmmError> {
        let s = self.checked_samples(data, d)?;
        let ctx = FitContext::new(self, &s);
        let mut best: Option<(Gmm, usize, f64)> = None;
        let mut restarts = Vec::with_capacity(self.n_init);
        for r in 0..self.n_init {
            let (init, reseeded) = ctx.initialize(rng)?;
            let (gmm, mut report) = ctx.run(init)?;
            report.reseeded += reseeded;
            let lb = report.lower_bound;
            restarts.push(report);
            if best.as_ref().is_none_or(|(_, _, b)| lb > *b) {
                best = Some((gmm, r, lb));
            }
        }
        let (gmm, best, _) = best.ok_or(GmmError::InvalidParameter {
            name: "n_init",
            value: "0".into(),
            reason: "need at least one restart",
        })?;
        Ok((gmm, FitReport { restarts, best }))
    }

    /// The starting point one restart of [`GmmParams::fit`] would use (useful to start another
    /// implementation from the same parameters, or to inspect the initialisation).
    pub fn initialize<R: Rng + ?Sized>(
        &self,
        data: &[f64],
        d: usize,
        rng: &mut R,
    ) -> Result<Gmm, GmmError> {
        let s = self.checked_samples(data, d)?;
        Ok(FitContext::new(self, &s).initialize(rng)?.0)
    }

    /// Runs EM from a given model (warm start) instead of drawing an initialisation. The
    /// model's number of components and dimension are used; its covariance type must match.
    pub fn fit_from(&self, data: &[f64], init: &Gmm) -> Result<(Gmm, RestartReport), GmmError> {
        let params = self.clone().n_components(init.n_components());
        let s = params.checked_samples(data, init.dim())?;
        if init.covariance_type() != self.covariance {
            return Err(GmmError::InvalidModel(format!(
                "initial model has {:?} covariances, the parameters ask for {:?}",
                init.covariance_type(),
                self.covariance
            )));
        }
        FitContext::new(&params, &s).run(init.clone())
    }
}

/// Per-fit constants shared by the restarts.
struct FitContext<'a> {
    params: &'a GmmParams,
    s: &'a Samples,
    reseed_cov: Vec<f64>,
}

impl<'a> FitContext<'a> {
    fn new(params: &'a GmmParams, s: &'a Samples) -> Self {
        let d = s.d;
        let mut reseed_cov = em::data_covariance(s);
        let shrink = (params.n_components as f64).powf(-2.0 / d as f64);
        for a in 0..d {
            for b in 0..d {
                let v = &mut reseed_cov[a * d + b];
                *v = if params.covariance == crate::CovarianceType::Diagonal && a != b {
                    0.0
                } else {
                    *v * shrink
                };
            }
            reseed_cov[a * d + a] += params.reg_covar;
        }
        Self {
            params,
            s,
            reseed_cov,
        }
    }

    fn config<'b>(&'b self, badness: &'b [f64]) -> MStepConfig<'b> {
        MStepConfig {
            cov_type: self.params.covariance,
            reg_covar: self.params.reg_covar,
            badness,
            reseed_cov: &self.reseed_cov,
        }
    }

    fn initialize<R: Rng + ?Sized>(&self, rng: &mut R) -> Result<(Gmm, usize), GmmError> {
        let k = self.params.n_components;
        let (resp, dist) = initial_responsibilities(self.s, k, self.params.init, rng);
        let resp = em::Responsibilities::from_column_major(self.s.n, k, &resp);
        let mut buf = em::MStepBuffers::new(self.s.n, self.s.d, k);
        em::m_step(self.s, &resp, &self.config(&dist), &mut buf)
    }

    fn run(&self, mut gmm: Gmm) -> Result<(Gmm, RestartReport), GmmError> {
        let (n, d, k) = (self.s.n, self.s.d, gmm.n_components());
        let mut buf = em::EStepBuffers::new(n, d, k);
        let mut m_buf = em::MStepBuffers::new(n, d, k);
        let mut badness = vec![0.0; n];
        let mut history = Vec::with_capacity(self.params.max_iter + 1);
        let mut converged = false;
        let mut reseeded = 0;
        let mut iterations = 0;
        em::e_step(&gmm, self.s, &mut buf);
        history.push(em::mean_in_order(&buf.lse));
        while iterations < self.params.max_iter {
            for (b, &l) in badness.iter_mut().zip(&buf.lse) {
                *b = -l;
            }
            let (next, re) = em::m_step(self.s, &buf.resp, &self.config(&badness), &mut m_buf)?;
            gmm = next;
            reseeded += re;
            iterations += 1;
            em::e_step(&gmm, self.s, &mut buf);
            let lb = em::mean_in_order(&buf.lse);
            let prev = history[history.len() - 1];
            history.push(lb);
            if !lb.is_finite() {
                return Err(GmmError::NonFiniteLikelihood {
                    iteration: iterations,
                    reg_covar: self.params.reg_covar,
                });
            }
            if (lb - prev).abs() < self.params.tol {
                converged = true;
                break;
            }
        }
        let lower_bound = history[history.len() - 1];
        Ok((
            gmm,
            RestartReport {
                iterations,
                converged,
                lower_bound,
                history,
                reseeded,
            },
        ))
    }
}
