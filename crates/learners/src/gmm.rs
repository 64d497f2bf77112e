//! The GMM adapter: [`GmmSpec`] (mixture hyper-parameters and where to sample) and
//! [`GmmModel`] (a joint density over joints and pose entries, regressed by GMR).

use kinedec_core::{
    LearnerSpec, PoseModel, RawJacobian, Result, TrainingSize, check_input, uniform_in,
};
use kinedec_gmm::{
    Conditional, CovarianceType, Gmm, GmmParams, GmrWorkspace, SelectionCriterion,
    select_components,
};
use kinedec_lie::Vec12;
use kinedec_psom::{Axis, Grid};
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

use crate::LearnerError;
use crate::error::{gmm_err, psom_err};
use crate::scratch::with_scratch;
use crate::size::{describe_grid, grid_len, mul3, per_joint};

/// How many mixture components.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GmmComponents {
    /// A fixed count.
    Fixed(usize),
    /// Chosen among `candidates` by GMR error on a random `validation_fraction` of the samples
    /// (then refitted on all samples with the chosen count).
    Select {
        /// Candidate counts.
        candidates: Vec<usize>,
        /// Fraction of the samples held out for validation, in (0, 1).
        validation_fraction: f64,
    },
}

/// Where the GMM wants its training samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GmmInputs {
    /// Equidistant grid nodes (ends included), nodes per joint (one entry: all joints).
    Grid(Vec<usize>),
    /// `count` uniformly random joint vectors.
    Random(usize),
}

/// Hyper-parameters of a GMM block learner (docs/THEORY.md §6): the mixture is fitted on the joint data
/// `(θ_B, 12 pose entries)` and regression is conditioning on the joints.
///
/// Build with [`GmmSpec::random`] or [`GmmSpec::grid`] and the `with_…` setters (the struct is
/// `#[non_exhaustive]`: fields may be added, and can be read and assigned, not listed):
///
/// ```
/// use kinedec_learners::{CovarianceType, GmmComponents, GmmInputs, GmmSpec};
/// let spec = GmmSpec::random(8, 2000)
///     .with_inputs(GmmInputs::Grid(vec![9, 9]))
///     .with_components(GmmComponents::Select { candidates: vec![4, 8], validation_fraction: 0.25 })
///     .with_covariance(CovarianceType::Diagonal)
///     .with_n_init(3)
///     .with_reg_covar(1e-6);
/// assert_eq!(spec.inputs, GmmInputs::Grid(vec![9, 9]));
/// assert_eq!((spec.n_init, spec.reg_covar), (3, 1e-6));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[non_exhaustive]
pub struct GmmSpec {
    /// Component count, fixed or selected.
    pub components: GmmComponents,
    /// Where to sample.
    pub inputs: GmmInputs,
    /// Covariance shape (default full).
    pub covariance: CovarianceType,
    /// EM restarts.
    pub n_init: usize,
    /// Covariance regularisation.
    pub reg_covar: f64,
}

impl GmmSpec {
    /// `k` components (full covariances, 2 restarts, `reg_covar` 1e-8) on `count` random samples.
    pub fn random(k: usize, count: usize) -> Self {
        Self {
            components: GmmComponents::Fixed(k),
            inputs: GmmInputs::Random(count),
            covariance: CovarianceType::Full,
            n_init: 2,
            reg_covar: 1e-8,
        }
    }

    /// `k` components on a grid of `nodes` nodes per joint.
    pub fn grid(k: usize, nodes: usize) -> Self {
        Self::random(k, 0).with_inputs(GmmInputs::Grid(vec![nodes]))
    }

    /// The same spec with component count `components`.
    pub fn with_components(mut self, components: GmmComponents) -> Self {
        self.components = components;
        self
    }

    /// The same spec sampling at `inputs`.
    pub fn with_inputs(mut self, inputs: GmmInputs) -> Self {
        self.inputs = inputs;
        self
    }

    /// The same spec with covariance shape `covariance`.
    pub fn with_covariance(mut self, covariance: CovarianceType) -> Self {
        self.covariance = covariance;
        self
    }

    /// The same spec with `n_init` EM restarts.
    pub fn with_n_init(mut self, n_init: usize) -> Self {
        self.n_init = n_init;
        self
    }

    /// The same spec with covariance regularisation `reg_covar`.
    pub fn with_reg_covar(mut self, reg_covar: f64) -> Self {
        self.reg_covar = reg_covar;
        self
    }

    fn params(&self, k: usize) -> GmmParams {
        GmmParams::new(k)
            .covariance(self.covariance)
            .n_init(self.n_init)
            .reg_covar(self.reg_covar)
    }
}

impl LearnerSpec for GmmSpec {
    type Model = GmmModel;

    /// The samples, the data matrix `samples · (k + 12)` (twice: the train/validation split of
    /// a selection copies it), two `samples × components` arrays (responsibilities and
    /// log-densities) and four `d × d` matrices per component, for the largest candidate count.
    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        let k = ranges.len();
        let (samples, source) = match &self.inputs {
            GmmInputs::Random(count) => (*count as u128, format!("{count} random samples")),
            GmmInputs::Grid(nodes) => {
                let Some(shape) = per_joint(nodes, k) else {
                    return Ok(None);
                };
                (
                    grid_len(&shape),
                    format!("a grid of {}", describe_grid(&shape)),
                )
            }
        };
        let components = match &self.components {
            GmmComponents::Fixed(c) => *c,
            GmmComponents::Select { candidates, .. } => {
                candidates.iter().copied().max().unwrap_or(0)
            }
        } as u128;
        let d = k as u128 + 12;
        let learner_bytes = mul3(samples, d, 16)
            .saturating_add(mul3(samples, components, 16))
            .saturating_add(mul3(components, d.saturating_mul(d), 32));
        Ok(Some(TrainingSize {
            what: format!("GMM of {components} components on {source}"),
            samples,
            learner_bytes,
        }))
    }

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        match &self.inputs {
            GmmInputs::Random(count) => Ok((0..*count).map(|_| uniform_in(ranges, rng)).collect()),
            GmmInputs::Grid(nodes) => {
                let k = ranges.len();
                if nodes.len() != 1 && nodes.len() != k {
                    return Err(LearnerError::InvalidSpec(format!(
                        "GMM grid: {} node counts for a block of {k} joints (give 1 or {k})",
                        nodes.len()
                    ))
                    .into());
                }
                let axes = ranges
                    .iter()
                    .enumerate()
                    .map(|(j, &(lo, hi))| {
                        Axis::equidistant(lo, hi, nodes[if nodes.len() == 1 { 0 } else { j }])
                    })
                    .collect();
                Ok(Grid::new(axes).map_err(psom_err)?.nodes().collect())
            }
        }
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        rng: &mut dyn Rng,
    ) -> Result<GmmModel> {
        let k = ranges.len();
        if inputs.len() != targets.len() || inputs.is_empty() {
            return Err(LearnerError::BadData(format!(
                "GMM: {} inputs and {} targets",
                inputs.len(),
                targets.len()
            ))
            .into());
        }
        let d = k + 12;
        let mut data = Vec::with_capacity(inputs.len() * d);
        for (i, (x, t)) in inputs.iter().zip(targets).enumerate() {
            check_input(x, k).map_err(|e| e.at_sample(i))?;
            data.extend_from_slice(x);
            data.extend_from_slice(t);
        }
        let gmm = match &self.components {
            GmmComponents::Fixed(c) => self.params(*c).fit(&data, d, rng).map_err(gmm_err)?.0,
            GmmComponents::Select {
                candidates,
                validation_fraction,
            } => {
                let f = *validation_fraction;
                if !(f > 0.0 && f < 1.0) {
                    return Err(LearnerError::InvalidSpec(format!(
                        "GMM validation fraction {f} must lie in (0, 1)"
                    ))
                    .into());
                }
                let (mut train, mut valid) = (Vec::new(), Vec::new());
                for row in data.chunks_exact(d) {
                    if rng.random::<f64>() < f {
                        valid.extend_from_slice(row);
                    } else {
                        train.extend_from_slice(row);
                    }
                }
                if valid.is_empty() || train.is_empty() {
                    return Err(LearnerError::BadData(
                        "GMM selection: too few samples to hold some out".into(),
                    )
                    .into());
                }
                let criterion = SelectionCriterion::ValidationRegression {
                    inputs: (0..k).collect(),
                };
                let sel = select_components(
                    &self.params(1),
                    &train,
                    Some(&valid),
                    d,
                    candidates,
                    &criterion,
                    rng,
                )
                .map_err(gmm_err)?;
                self.params(sel.n_components)
                    .fit(&data, d, rng)
                    .map_err(gmm_err)?
                    .0
            }
        };
        GmmModel::new(gmm, k)
    }
}

/// A joint mixture over `(θ_B, pose entries)` with its GMR conditional on the joints.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(try_from = "GmmModelRepr")]
pub struct GmmModel {
    gmm: Gmm,
    inputs: usize,
    #[serde(skip)]
    conditional: Option<Conditional>,
}

#[derive(Deserialize)]
struct GmmModelRepr {
    gmm: Gmm,
    inputs: usize,
}

impl TryFrom<GmmModelRepr> for GmmModel {
    type Error = kinedec_core::CoreError;
    fn try_from(r: GmmModelRepr) -> Result<Self> {
        GmmModel::new(r.gmm, r.inputs)
    }
}

impl GmmModel {
    /// A model from a mixture over `inputs + 12` dimensions (joints first).
    pub fn new(gmm: Gmm, inputs: usize) -> Result<Self> {
        if gmm.dim() != inputs + 12 {
            return Err(LearnerError::InvalidSpec(format!(
                "a pose GMM over {inputs} joints needs {} dimensions, this one has {}",
                inputs + 12,
                gmm.dim()
            ))
            .into());
        }
        let given: Vec<usize> = (0..inputs).collect();
        let conditional = gmm.condition(&given).map_err(gmm_err)?;
        Ok(Self {
            gmm,
            inputs,
            conditional: Some(conditional),
        })
    }

    /// The joint mixture.
    pub fn gmm(&self) -> &Gmm {
        &self.gmm
    }

    fn conditional(&self) -> Result<&Conditional> {
        self.conditional
            .as_ref()
            .ok_or_else(|| LearnerError::InvalidSpec("GMM conditional missing".into()).into())
    }
}

thread_local! {
    /// Per-thread GMR scratch, so single-point queries do not allocate.
    static GMR_WORKSPACE: RefCell<GmrWorkspace> = RefCell::new(GmrWorkspace::new());
}

/// Runs `f` with this thread's GMR workspace.
fn with_gmr_workspace<T>(f: impl FnOnce(&mut GmrWorkspace) -> T) -> T {
    with_scratch(&GMR_WORKSPACE, f)
}

fn to12(v: &[f64]) -> Result<Vec12> {
    if v.len() != 12 {
        return Err(LearnerError::BadData(format!("GMR returned {} outputs", v.len())).into());
    }
    Ok(std::array::from_fn(|i| v[i]))
}

impl PoseModel for GmmModel {
    fn dof(&self) -> usize {
        self.inputs
    }

    /// With this thread's GMR workspace: no allocation once it has grown.
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.inputs)?;
        let conditional = self.conditional()?;
        let mut out = [0.0; 12];
        with_gmr_workspace(|ws| conditional.predict_into(ws, q, &mut out)).map_err(gmm_err)?;
        Ok(out)
    }

    /// With this thread's GMR workspace: no allocation once it has grown.
    fn jacobian_raw_into(&self, q: &[f64], value: &mut Vec12, jacobian: &mut [f64]) -> Result<()> {
        check_input(q, self.inputs)?;
        let conditional = self.conditional()?;
        with_gmr_workspace(|ws| conditional.predict_with_jacobian_into(ws, q, value, jacobian))
            .map_err(gmm_err)
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.inputs)?;
        let (v, jacobian) = self
            .conditional()?
            .predict_with_jacobian(q)
            .map_err(gmm_err)?;
        RawJacobian::from_row_major(to12(&v)?, &jacobian)
    }

    fn predict_raw_batch(&self, qs: &[Vec<f64>]) -> Result<Vec<Vec12>> {
        let mut flat = Vec::with_capacity(qs.len() * self.inputs);
        for (i, q) in qs.iter().enumerate() {
            check_input(q, self.inputs).map_err(|e| e.at_sample(i))?;
            flat.extend_from_slice(q);
        }
        let out = self.conditional()?.predict_batch(&flat).map_err(gmm_err)?;
        out.chunks_exact(12).map(to12).collect()
    }
}
