//! [`LearnRequest`]: one learning run as people ask for it — learner, split, references,
//! variants, noise, seed — with one [`LearnRequest::validate`] that turns it into the core's
//! specs and options. The command line's `kinedec learn` options and the Python package's
//! `learn(...)` keywords are its fields under two spellings ([`Spelling`]); a request is saved
//! as JSON beside the model it produced and can be replayed.

use std::any::Any;

use kinedec_core::{
    Blocks, DecompositionKind, LearnOptions, MemoryBudget, OutputProjection, PrefixMode,
    RefineOptions,
};
use serde::{Deserialize, Serialize};

use crate::{AnySpec, LearnerError, Registration, registry};

/// The largest joint value (rad or m) a request may name: the bound every robot description
/// of kinedec enforces on its numbers (`kinedec_dh::DhRobot::MAX_MAGNITUDE`,
/// `kinedec_chain::SerialChain::MAX_MAGNITUDE`; the command line's tests pin the equality).
pub const MAX_JOINT_VALUE: f64 = 1e9;

/// How a front end spells the request's fields in messages: `--gmm-samples` on the command
/// line, `gmm_samples` in Python (the field name itself).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Spelling {
    /// `--field-name`.
    Cli,
    /// `field_name`.
    Python,
}

impl Spelling {
    /// `field` (a [`LearnRequest::FIELDS`] entry) as this front end spells it.
    ///
    /// ```
    /// use kinedec_learners::Spelling;
    /// assert_eq!(Spelling::Cli.name("per_sample_prefix"), "--per-sample-prefix");
    /// assert_eq!(Spelling::Python.name("per_sample_prefix"), "per_sample_prefix");
    /// ```
    pub fn name(self, field: &str) -> String {
        match self {
            Spelling::Cli => format!("--{}", field.replace('_', "-")),
            Spelling::Python => field.to_owned(),
        }
    }
}

/// One learning run as asked for. Every field is optional in JSON (the defaults of `kinedec
/// learn`); unknown fields are refused. Field names are the Python keywords; the command
/// line's options are the same names with dashes ([`Spelling`]).
///
/// ```
/// use kinedec_learners::{LearnRequest, RobotFacts, Spelling};
/// let request: LearnRequest =
///     serde_json::from_str(r#"{"learner": "psom-trig", "blocks": [2, 1], "seed": 7}"#)?;
/// let run = request.validate(&RobotFacts::joints(&[true; 3]), Spelling::Python)?;
/// assert_eq!(run.blocks.sizes(), &[2, 1]);
/// assert_eq!((run.specs.len(), run.specs[0].kind(), run.seed), (2, "psom", 7));
/// let bad: LearnRequest = serde_json::from_str(r#"{"learner": "gmm", "refine": 2}"#)?;
/// let e = bad.validate(&RobotFacts::joints(&[true; 3]), Spelling::Cli).unwrap_err();
/// assert!(e.to_string().starts_with("--refine is for"), "{e}");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct LearnRequest {
    /// The learner by name (`psom`, `psom-trig`, `gmm:40`, `local-psom`, `fourier`, `calib`,
    /// ...: [`registry::learner_names`]; `hybrid` fits free observations only).
    pub learner: String,
    /// Nodes per joint: one count for every joint or one per joint.
    pub nodes: Option<Vec<usize>>,
    /// Block sizes in joint order.
    pub blocks: Option<Vec<usize>>,
    /// Number of blocks by the paper's rule (default 2; one block for whole-chain learners).
    pub chains: Option<usize>,
    /// The reference configuration θ̃ (default: the middle of the ranges).
    pub reference: Option<Vec<f64>>,
    /// The fixed prefix θ̂ (default: the reference).
    pub prefix: Option<Vec<f64>>,
    /// Training ranges `(lo, hi)` per joint (default: the robot's limits).
    pub ranges: Option<Vec<(f64, f64)>>,
    /// Projection of block outputs.
    pub projection: OutputProjection,
    /// A random prefix per sample instead of Algorithm 2's fixed one.
    pub per_sample_prefix: bool,
    /// The alternative decomposition `K = L2(ζ)·L1(µ)`.
    pub alternative: bool,
    /// GMM: random samples per block instead of grid data.
    pub gmm_samples: Option<usize>,
    /// PSOM: least squares from this many random movements per block; calibration: the
    /// random poses to observe.
    pub samples: Option<usize>,
    /// Local PSOM: nodes per axis of the evaluation window.
    pub window: Option<usize>,
    /// Observations averaged for each reference movement of the fixed prefix.
    pub reference_observations: Option<usize>,
    /// Joint refinement sweeps after the block-wise fit (linear learners).
    pub refine: Option<usize>,
    /// Weight of rotation residuals in the refinement, metres per radian (default 1).
    pub refine_weight: Option<f64>,
    /// Observation noise of a simulated robot: position sigma (m), orientation sigma (rad).
    pub noise: Option<(f64, f64)>,
    /// Seed of the random generator (training inputs and, derived from it, the noise).
    pub seed: u64,
    /// The most memory the run may need, in bytes (default: the memory available).
    pub max_memory: Option<u64>,
    /// Free observations: use the measured positions only, even where orientations are
    /// measured too.
    pub positions_only: bool,
    /// Fourier learners: the highest harmonic of revolute joints (the polynomial degree of
    /// prismatic ones), 1..=[`crate::MAX_ORDER`]; default 1 (exact for a rigid chain).
    pub order: Option<usize>,
    /// Free fit: the ridge toward the start, relative to each block's normal equations
    /// (default: the core's free-fit ridge; larger for `hybrid`).
    pub ridge: Option<f64>,
    /// Free fit on poses: metres per radian on the rotation residuals (default 1).
    pub rotation_weight: Option<f64>,
    /// Free fit: weight each sample by its stated position standard deviations.
    pub use_sigmas: bool,
    /// Free fit without a nominal robot: the most seeded random starts tried (default 8).
    pub restarts: Option<usize>,
    /// Free observations: how far (mm; the orientation in as many degrees) the same joints
    /// measured twice may disagree before the rows are refused (default 1).
    pub duplicate_tolerance: Option<f64>,
    /// Free fit: the fraction of samples held out (seeded) and reported on.
    pub holdout: Option<f64>,
    /// Free fit: K-fold cross-validation.
    pub folds: Option<usize>,
    /// Free fit: the training sizes of the learning curve.
    pub curve_sizes: Option<Vec<usize>>,
}

impl LearnRequest {
    /// The fields only a fit of free observations reads, each with whether it is given.
    pub fn free_fields(&self) -> [(&'static str, bool); 10] {
        [
            ("positions_only", self.positions_only),
            ("order", self.order.is_some()),
            ("ridge", self.ridge.is_some()),
            ("rotation_weight", self.rotation_weight.is_some()),
            ("use_sigmas", self.use_sigmas),
            ("restarts", self.restarts.is_some()),
            ("duplicate_tolerance", self.duplicate_tolerance.is_some()),
            ("holdout", self.holdout.is_some()),
            ("folds", self.folds.is_some()),
            ("curve_sizes", self.curve_sizes.is_some()),
        ]
    }

    /// The first field given that only a fit of free observations reads.
    pub fn first_free_field(&self) -> Option<&'static str> {
        self.free_fields()
            .into_iter()
            .find_map(|(field, given)| given.then_some(field))
    }
}

impl Default for LearnRequest {
    fn default() -> Self {
        LearnRequest {
            learner: "psom".to_owned(),
            nodes: None,
            blocks: None,
            chains: None,
            reference: None,
            prefix: None,
            ranges: None,
            projection: OutputProjection::GramSchmidt,
            per_sample_prefix: false,
            alternative: false,
            gmm_samples: None,
            samples: None,
            window: None,
            reference_observations: None,
            refine: None,
            refine_weight: None,
            noise: None,
            seed: 0,
            max_memory: None,
            positions_only: false,
            order: None,
            ridge: None,
            rotation_weight: None,
            use_sigmas: false,
            restarts: None,
            duplicate_tolerance: None,
            holdout: None,
            folds: None,
            curve_sizes: None,
        }
    }
}

/// What validation needs to know of the robot: which joints rotate (`psom-trig` puts 2 linear
/// nodes on prismatic ones) and, for learners that need it, the nominal model.
#[derive(Clone, Copy)]
pub struct RobotFacts<'a> {
    /// One entry per joint: whether it rotates.
    pub rotary: &'a [bool],
    /// The nominal robot description for learners that start from one (calibration takes a
    /// `kinedec_chain::SerialChain`); learners that do not need one never look at it. Opaque
    /// here: this crate knows no robot models.
    pub nominal: Option<&'a (dyn Any + Send + Sync)>,
}

impl<'a> RobotFacts<'a> {
    /// A robot with these joints and no nominal model (one kinedec only observes).
    pub fn joints(rotary: &'a [bool]) -> Self {
        RobotFacts {
            rotary,
            nominal: None,
        }
    }
}

/// A validated request: the split, one spec per block and the core's options.
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct LearningRun {
    /// The split of the joints.
    pub blocks: Blocks,
    /// One spec per block.
    pub specs: Vec<AnySpec>,
    /// The options of [`kinedec_core::learn`].
    pub options: LearnOptions,
    /// Observation noise for a simulated robot: position and orientation sigma (checked).
    pub noise: Option<(f64, f64)>,
    /// The seed of [`kinedec_core::learn`]'s generator.
    pub seed: u64,
    /// The learner's registration.
    pub registration: Registration,
}

/// What a registration's [`registry::SpecsFn`] is given: the request, the learner as named,
/// the split and the robot.
#[derive(Clone, Copy)]
#[non_exhaustive]
pub struct SpecRequest<'a> {
    /// The learner's name as given, without `:ARG`.
    pub name: &'a str,
    /// The text after `NAME:`, if any (only for registrations with an argument).
    pub argument: Option<&'a str>,
    /// The whole request.
    pub request: &'a LearnRequest,
    /// The robot's joints and nominal model.
    pub robot: RobotFacts<'a>,
    /// The split (checked against the robot).
    pub blocks: &'a Blocks,
    /// How messages spell the options.
    pub spelling: Spelling,
}

impl SpecRequest<'_> {
    /// `field` as the caller spells it.
    pub fn option(&self, field: &str) -> String {
        self.spelling.name(field)
    }

    /// The robot's number of joints.
    pub fn dof(&self) -> usize {
        self.robot.rotary.len()
    }

    /// Nodes per joint from `nodes` (one for all, or one per joint; `default` when absent),
    /// each at least 2.
    pub fn nodes(&self, default: usize) -> Result<Vec<usize>, LearnerError> {
        let n = self.dof();
        let nodes = match self.request.nodes.as_deref() {
            None => vec![default; n],
            Some(&[q]) => vec![q; n],
            Some(q) if q.len() == n => q.to_vec(),
            Some(q) => {
                return Err(LearnerError::NodeCount {
                    option: self.option("nodes"),
                    given: q.len(),
                    dof: n,
                });
            }
        };
        if let Some(j) = nodes.iter().position(|&q| q < 2) {
            return Err(LearnerError::TooFewNodes {
                option: self.option("nodes"),
                joint: j + 1,
                nodes: nodes[j],
            });
        }
        Ok(nodes)
    }

    /// Refuses `field` when it is set (`given`): it means nothing to this learner; `instead`
    /// says what to use.
    pub fn refuse(&self, field: &str, given: bool, instead: &str) -> Result<(), LearnerError> {
        if given {
            return Err(LearnerError::OptionNotFor {
                option: self.option(field),
                learner: self.request.learner.clone(),
                instead: instead.to_owned(),
            });
        }
        Ok(())
    }
}

/// Checks joint values: finite and within ±[`MAX_JOINT_VALUE`].
fn check_joint_values(
    field: &str,
    values: impl IntoIterator<Item = f64>,
    spelling: Spelling,
) -> Result<(), LearnerError> {
    match values
        .into_iter()
        .find(|v| !v.is_finite() || v.abs() > MAX_JOINT_VALUE)
    {
        None => Ok(()),
        Some(v) => Err(LearnerError::BadValue {
            option: spelling.name(field),
            message: format!(
                "{v:e} is not a joint value (finite, within ±{MAX_JOINT_VALUE:e} rad or m)"
            ),
        }),
    }
}

/// Checks that `value` (when given) lies in `lo..=hi`.
fn check_count(
    field: &str,
    value: Option<usize>,
    lo: usize,
    hi: usize,
    what: &str,
    spelling: Spelling,
) -> Result<(), LearnerError> {
    match value {
        Some(v) if !(lo..=hi).contains(&v) => Err(LearnerError::BadValue {
            option: spelling.name(field),
            message: format!("{v} is not {what} (a whole number from {lo} to {hi})"),
        }),
        _ => Ok(()),
    }
}

impl LearnRequest {
    /// Every field, in declaration order: the names of Python's keywords and, with dashes, of
    /// the command line's options (tests on both sides enumerate against this list).
    pub const FIELDS: &'static [&'static str] = &[
        "learner",
        "nodes",
        "blocks",
        "chains",
        "reference",
        "prefix",
        "ranges",
        "projection",
        "per_sample_prefix",
        "alternative",
        "gmm_samples",
        "samples",
        "window",
        "reference_observations",
        "refine",
        "refine_weight",
        "noise",
        "seed",
        "max_memory",
        "positions_only",
        "order",
        "ridge",
        "rotation_weight",
        "use_sigmas",
        "restarts",
        "duplicate_tolerance",
        "holdout",
        "folds",
        "curve_sizes",
    ];

    /// Where the request of the model file `model` is saved: `m.json` → `m.request.json`
    /// (any other name gets `.request.json` appended).
    ///
    /// ```
    /// use kinedec_learners::LearnRequest;
    /// use std::path::Path;
    /// assert_eq!(LearnRequest::path_beside(Path::new("out/m.json")), Path::new("out/m.request.json"));
    /// assert_eq!(LearnRequest::path_beside(Path::new("m")), Path::new("m.request.json"));
    /// ```
    pub fn path_beside(model: &std::path::Path) -> std::path::PathBuf {
        let stem = match model.extension() {
            Some(e) if e == "json" => model.with_extension(""),
            _ => model.to_path_buf(),
        };
        let mut name = stem.into_os_string();
        name.push(".request.json");
        name.into()
    }

    /// The observation noise `(position sigma, orientation sigma)` asked for, checked (finite,
    /// `>= 0`, at most 1e9 m and π rad): what a front end needs before it opens a simulated
    /// robot, ahead of [`LearnRequest::validate`] (which checks it too).
    pub fn checked_noise(&self, spelling: Spelling) -> Result<Option<(f64, f64)>, LearnerError> {
        let Some((position, orientation)) = self.noise else {
            return Ok(None);
        };
        // Beyond these a pose is meaningless: positions farther than any robot reaches,
        // rotation vectors that wrap around more than half a turn.
        for (value, what, max, max_text) in [
            (position, "position sigma (m)", MAX_JOINT_VALUE, "1e9 m"),
            (
                orientation,
                "orientation sigma (rad)",
                std::f64::consts::PI,
                "π rad",
            ),
        ] {
            let message = if !(value.is_finite() && value >= 0.0) {
                format!("{what} = {} must be finite and >= 0", show(value))
            } else if value > max {
                format!("{what} = {} is larger than {max_text}", show(value))
            } else {
                continue;
            };
            return Err(LearnerError::BadValue {
                option: spelling.name("noise"),
                message,
            });
        }
        Ok(Some((position, orientation)))
    }

    /// The request as pretty JSON (the file `kinedec learn` writes beside a model). A
    /// non-finite number (which [`LearnRequest::validate`] refuses) is an error, not `null`.
    pub fn to_json(&self) -> Result<String, LearnerError> {
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let all_finite = self.reference.as_deref().is_none_or(finite)
            && self.prefix.as_deref().is_none_or(finite)
            && self
                .ranges
                .as_deref()
                .is_none_or(|r| r.iter().all(|(lo, hi)| lo.is_finite() && hi.is_finite()))
            && self.refine_weight.is_none_or(f64::is_finite)
            && self
                .noise
                .is_none_or(|(p, o)| p.is_finite() && o.is_finite());
        if !all_finite {
            return Err(LearnerError::BadRequest(
                "a request with a non-finite number cannot be saved".into(),
            ));
        }
        serde_json::to_string_pretty(self).map_err(|e| LearnerError::BadRequest(e.to_string()))
    }

    /// Reads a request from JSON; errors name the field.
    pub fn from_json(text: &str) -> Result<Self, LearnerError> {
        serde_json::from_str(text).map_err(|e| LearnerError::BadRequest(e.to_string()))
    }

    /// Checks the request for a robot (`robot`) and turns it into the split, the per-block
    /// specs of the chosen learner's registration and the core's options. Messages name the
    /// fields as `spelling` writes them. Everything is checked here — value ranges, lengths,
    /// combinations — so the command line, Python and a replayed file refuse the same
    /// requests with the same words.
    pub fn validate(
        &self,
        robot: &RobotFacts<'_>,
        spelling: Spelling,
    ) -> Result<LearningRun, LearnerError> {
        let n = robot.rotary.len();
        let (name, argument) = match self.learner.split_once(':') {
            Some((name, arg)) => (name, Some(arg)),
            None => (self.learner.as_str(), None),
        };
        let learner_error = |e: LearnerError| LearnerError::BadValue {
            option: spelling.name("learner"),
            message: e.to_string(),
        };
        let unknown = || {
            learner_error(LearnerError::UnknownLearner {
                name: self.learner.clone(),
                hint: registry::learner_names(),
            })
        };
        let registration = registry::by_name(name).ok_or_else(unknown)?;
        if argument.is_some() && registration.argument.is_none() {
            return Err(learner_error(LearnerError::NoArgument {
                takes: registry::registered()
                    .iter()
                    .filter_map(|r| Some(format!("{} takes {}", r.names.first()?, r.argument?)))
                    .collect::<Vec<_>>()
                    .join(", "),
                hint: registry::learner_names(),
            }));
        }
        let Some(specs_of) = registration.specs else {
            return Err(unknown());
        };
        self.check_values(n, spelling)?;
        if let Some(field) = self
            .free_fields()
            .into_iter()
            .find_map(|(field, given)| (given && field != "order").then_some(field))
        {
            return Err(LearnerError::BadRequest(format!(
                "{} is for fitting free observations (a table of measured joints and poses or \
                 positions); planned learning does not read it",
                spelling.name(field)
            )));
        }
        let blocks = if registration.whole_chain {
            let blocks = Blocks::requested(self.blocks.as_deref(), self.chains, n)
                .map_err(LearnerError::Split);
            match (self.blocks.is_some() || self.chains.is_some(), blocks) {
                (false, _) => Blocks::single(n).map_err(LearnerError::Split)?,
                (true, Ok(b)) if b.len() == 1 => b,
                (true, Ok(b)) => {
                    return Err(LearnerError::WholeChain {
                        learner: self.learner.clone(),
                        blocks: b.sizes().to_vec(),
                    });
                }
                (true, Err(e)) => return Err(e),
            }
        } else {
            Blocks::requested(self.blocks.as_deref(), self.chains, n)
                .map_err(LearnerError::Split)?
        };
        let specs = specs_of(&SpecRequest {
            name,
            argument,
            request: self,
            robot: *robot,
            blocks: &blocks,
            spelling,
        })?;
        let mut options = LearnOptions::new(blocks.clone())
            .projection(self.projection)
            .max_memory(
                self.max_memory
                    .map_or_else(MemoryBudget::available, MemoryBudget::new),
            );
        if let Some(r) = &self.reference {
            options = options.reference(r.clone());
        }
        if let Some(p) = &self.prefix {
            options = options.prefix(p.clone());
        }
        if let Some(r) = &self.ranges {
            options = options.ranges(r.clone());
        }
        if self.alternative {
            options = options.decomposition(DecompositionKind::Alternative);
        }
        if self.per_sample_prefix {
            options = options.prefix_mode(PrefixMode::PerSample);
        }
        if let Some(k) = self.reference_observations {
            options = options.reference_observations(k);
        }
        if let Some(sweeps) = self.refine {
            if !registration.linear {
                let linear: Vec<&str> = registry::registered()
                    .iter()
                    .filter(|r| r.linear)
                    .flat_map(|r| r.names.iter().copied())
                    .collect();
                return Err(LearnerError::NotLinear {
                    option: spelling.name("refine"),
                    learner: self.learner.clone(),
                    linear: linear.join(", "),
                });
            }
            options = options.refine(RefineOptions::new(
                sweeps,
                self.refine_weight.unwrap_or(1.0),
            ));
        }
        Ok(LearningRun {
            blocks,
            specs,
            options,
            noise: self.noise,
            seed: self.seed,
            registration,
        })
    }

    /// The checks of single values and combinations that need no learner.
    fn check_values(&self, n: usize, spelling: Spelling) -> Result<(), LearnerError> {
        let bad = |field: &str, message: String| LearnerError::BadValue {
            option: spelling.name(field),
            message,
        };
        for (field, values) in [("reference", &self.reference), ("prefix", &self.prefix)] {
            if let Some(v) = values {
                check_joint_values(field, v.iter().copied(), spelling)?;
                if v.len() != n {
                    return Err(bad(
                        field,
                        format!("{} entries for a robot with {n} joints", v.len()),
                    ));
                }
            }
        }
        if let Some(r) = &self.ranges {
            check_joint_values("ranges", r.iter().flat_map(|&(lo, hi)| [lo, hi]), spelling)?;
            if r.len() != n {
                return Err(bad(
                    "ranges",
                    format!("{} rows for a robot with {n} joints", r.len()),
                ));
            }
        }
        if self.per_sample_prefix && self.prefix.is_some() {
            return Err(bad(
                "per_sample_prefix",
                format!(
                    "draws a prefix per sample; it cannot be combined with {}",
                    spelling.name("prefix")
                ),
            ));
        }
        if self.per_sample_prefix && self.reference_observations.is_some() {
            return Err(bad(
                "reference_observations",
                format!(
                    "averages the fixed prefix's reference movements; {} has none",
                    spelling.name("per_sample_prefix")
                ),
            ));
        }
        if self.blocks.is_some() && self.chains.is_some() {
            return Err(bad(
                "blocks",
                format!(
                    "give the block sizes or {}, not both",
                    spelling.name("chains")
                ),
            ));
        }
        check_count("refine", self.refine, 1, 1000, "a sweep count", spelling)?;
        check_count(
            "reference_observations",
            self.reference_observations,
            1,
            10_000,
            "an observation count",
            spelling,
        )?;
        if self.samples == Some(0) {
            return Err(bad(
                "samples",
                "0 is not a positive whole number of movements".into(),
            ));
        }
        if let Some(w) = self.refine_weight {
            if self.refine.is_none() {
                return Err(bad(
                    "refine_weight",
                    format!(
                        "weighs the residuals of {}; give it too",
                        spelling.name("refine")
                    ),
                ));
            }
            if !(w.is_finite() && w > 0.0 && w <= 1e9) {
                return Err(bad(
                    "refine_weight",
                    format!(
                        "{w:e} is not a weight (a number of metres per radian, > 0 and <= 1e9)"
                    ),
                ));
            }
        }
        self.checked_noise(spelling)?;
        if self.max_memory == Some(0) {
            return Err(LearnerError::BadRequest(format!(
                "{} must be at least 1 byte",
                spelling.name("max_memory")
            )));
        }
        Ok(())
    }
}

/// A number for a message as a person would write it: `0.001`, `-1e300`, `NaN`.
fn show(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-4..1e6).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x:?}")
    }
}
