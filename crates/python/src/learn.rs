//! `kinedec.learn`, `kinedec.plan`, `kinedec.learn_from_observations` and `kinedec.evaluate`:
//! the command line's `learn`, `plan`, `learn --observations` and `eval` with the same options
//! and the same library calls, so a seed gives the same model in both.

use std::path::PathBuf;
use std::sync::Arc;

use kinedec_chain::{ObservationNoise, SerialChain};
use kinedec_core::{
    ErrorStats, MemoryBudget, OutputProjection, evaluate as evaluate_model, evaluate_robot,
    learn as learn_model, seeded_rng, uniform_configs_within,
};
use kinedec_driver::{Observation, ObservationRobot, Observations, PlanRecorder};
use kinedec_learners::{LearnRequest, LearningRun, RobotFacts, Spelling};
use kinedec_robot::Robot;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{Stash, value_error};
use crate::model::PyModel;
use crate::pyrobot::PyObjectRobot;
use crate::robot::{Kinematics, kinematics_of};

/// The robot argument of `learn`, `evaluate` and `Model.adapt`: simulated (a `kinedec.Robot`)
/// or a Python object.
pub enum RobotArg {
    /// A `kinedec.Robot`: its kinematics and a simulated robot moving by them.
    Simulated(Box<Kinematics>, Box<dyn Robot + Send>),
    /// Any Python object with `dof`, `limits` and `move_and_observe`.
    Object(PyObjectRobot),
}

impl RobotArg {
    /// Opens `robot`; `noise` (simulated robots only) seeded by `noise_seed`.
    pub fn open(
        robot: &Bound<'_, PyAny>,
        noise: Option<ObservationNoise>,
        noise_seed: u64,
        stash: Arc<Stash>,
    ) -> PyResult<Self> {
        match kinematics_of(robot) {
            Some(k) => {
                let sim = k
                    .simulate(noise.unwrap_or(ObservationNoise::NONE), noise_seed)
                    .map_err(value_error)?;
                Ok(RobotArg::Simulated(Box::new(k), sim))
            }
            None => {
                if noise.is_some() {
                    return Err(PyValueError::new_err(
                        "noise is for simulated robots (kinedec.Robot); a robot object's \
                         observations are its own",
                    ));
                }
                Ok(RobotArg::Object(PyObjectRobot::new(robot, stash)?))
            }
        }
    }

    /// Whether each joint rotates (for `psom-trig`).
    pub fn rotary(&self) -> Vec<bool> {
        match self {
            RobotArg::Simulated(k, _) => k.rotary(),
            RobotArg::Object(o) => o.rotary().to_vec(),
        }
    }

    /// The nominal chain of a `kinedec.Robot` (what `calib` corrects); none for an object.
    pub fn nominal(&self) -> PyResult<Option<SerialChain>> {
        match self {
            RobotArg::Simulated(k, _) => Ok(Some(k.chain().map_err(value_error)?)),
            RobotArg::Object(_) => Ok(None),
        }
    }

    /// The robot to move.
    pub fn as_robot(&mut self) -> &mut (dyn Robot + Send) {
        match self {
            RobotArg::Simulated(_, r) => r.as_mut(),
            RobotArg::Object(o) => o,
        }
    }
}

/// `max_memory` in bytes (at least 1), or the memory available now.
pub fn memory_budget(max_memory: Option<u64>) -> PyResult<MemoryBudget> {
    match max_memory {
        None => Ok(MemoryBudget::available()),
        Some(0) => Err(PyValueError::new_err("max_memory must be at least 1 byte")),
        Some(b) => Ok(MemoryBudget::new(b)),
    }
}

/// `nodes`: an int for every joint or a sequence of one per joint.
fn nodes_arg(nodes: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<usize>>> {
    let Some(nodes) = nodes.filter(|n| !n.is_none()) else {
        return Ok(None);
    };
    if let Ok(q) = nodes.extract::<usize>() {
        return Ok(Some(vec![q]));
    }
    nodes
        .extract::<Vec<usize>>()
        .map(Some)
        .map_err(|_| PyTypeError::new_err("nodes must be a non-negative int or a sequence of them"))
}

/// The learning keywords every entry point takes: the fields of a
/// [`kinedec_learners::LearnRequest`] (the command line's `learn` options), as given, plus
/// `request`, a saved request file instead of them.
pub struct Options<'a, 'py> {
    pub learner: &'a str,
    pub nodes: Option<&'a Bound<'py, PyAny>>,
    pub blocks: Option<Vec<usize>>,
    pub chains: Option<usize>,
    pub ranges: Option<&'a Bound<'py, PyAny>>,
    pub reference: Option<&'a Bound<'py, PyAny>>,
    pub prefix: Option<&'a Bound<'py, PyAny>>,
    pub projection: &'a str,
    pub per_sample_prefix: bool,
    pub alternative: bool,
    pub gmm_samples: Option<usize>,
    pub samples: Option<usize>,
    pub window: Option<usize>,
    pub reference_observations: Option<usize>,
    pub refine: Option<usize>,
    pub refine_weight: Option<f64>,
    pub noise: Option<(f64, f64)>,
    pub seed: u64,
    pub max_memory: Option<u64>,
    pub request: Option<PathBuf>,
    pub free: FreeKeywords,
}

/// The keywords of a fit of free observations (the request's free-fit fields); `learn` takes
/// them so a request carries them both ways, and the request refuses them where a robot is
/// learned by planned movements (`order` aside: the order of `fourier` blocks).
#[derive(Default)]
pub struct FreeKeywords {
    pub positions_only: bool,
    pub order: Option<usize>,
    pub ridge: Option<f64>,
    pub rotation_weight: Option<f64>,
    pub use_sigmas: bool,
    pub restarts: Option<usize>,
    pub duplicate_tolerance: Option<f64>,
    pub holdout: Option<f64>,
    pub folds: Option<usize>,
    pub curve_sizes: Option<Vec<usize>>,
}

/// A joint vector keyword (`reference`, `prefix`), if given: one finite vector (its length
/// is checked with the request).
fn joint_keyword(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<Vec<f64>>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    match *numpy::PyUntypedArrayMethods::shape(&arrays::float_array(v, what)?) {
        [n] => arrays::joint_vector(v, n, what).map(Some),
        ref shape => Err(PyValueError::new_err(format!(
            "{what}: shape {shape:?}; expected one joint vector"
        ))),
    }
}

impl Options<'_, '_> {
    /// The request of these keywords: the file of `request`, or the keywords field by field
    /// (the request file and other learning keywords are not combined; `max_memory`, when
    /// given, sets the budget).
    pub fn request(&self) -> PyResult<LearnRequest> {
        let mut r = LearnRequest::default();
        r.learner = self.learner.to_owned();
        r.nodes = nodes_arg(self.nodes)?;
        r.blocks = self.blocks.clone();
        r.chains = self.chains;
        r.reference = joint_keyword(self.reference, "reference")?;
        r.prefix = joint_keyword(self.prefix, "prefix")?;
        r.ranges = self
            .ranges
            .filter(|r| !r.is_none())
            .map(|r| arrays::limits(r, "ranges"))
            .transpose()?;
        r.projection = OutputProjection::from_name(self.projection).ok_or_else(|| {
            let names: Vec<&str> = OutputProjection::ALL.iter().map(|p| p.name()).collect();
            PyValueError::new_err(format!(
                "projection: unknown {:?} (use {})",
                self.projection,
                names.join(", ")
            ))
        })?;
        r.per_sample_prefix = self.per_sample_prefix;
        r.alternative = self.alternative;
        r.gmm_samples = self.gmm_samples;
        r.samples = self.samples;
        r.window = self.window;
        r.reference_observations = self.reference_observations;
        r.refine = self.refine;
        r.refine_weight = self.refine_weight;
        r.noise = self.noise;
        r.seed = self.seed;
        let f = &self.free;
        r.positions_only = f.positions_only;
        r.order = f.order;
        r.ridge = f.ridge;
        r.rotation_weight = f.rotation_weight;
        r.use_sigmas = f.use_sigmas;
        r.restarts = f.restarts;
        r.duplicate_tolerance = f.duplicate_tolerance;
        r.holdout = f.holdout;
        r.folds = f.folds;
        r.curve_sizes = f.curve_sizes.clone();
        let mut request = match &self.request {
            None => r,
            Some(path) => {
                if r != LearnRequest::default() {
                    return Err(PyValueError::new_err(
                        "request: give the learning options in the request file or as keywords, \
                         not both",
                    ));
                }
                let text = std::fs::read_to_string(path)
                    .map_err(|e| value_error(format!("cannot read {}: {e}", path.display())))?;
                LearnRequest::from_json(&text)
                    .map_err(|e| value_error(format!("{}: {e}", path.display())))?
            }
        };
        if self.max_memory.is_some() {
            request.max_memory = self.max_memory;
        }
        Ok(request)
    }
}

/// `request` checked for a robot with `rotary` joints and, for `calib`, its nominal chain.
fn validate(
    request: &LearnRequest,
    rotary: &[bool],
    nominal: Option<&SerialChain>,
) -> PyResult<LearningRun> {
    let facts = RobotFacts {
        rotary,
        nominal: nominal.map(|c| c as &(dyn std::any::Any + Send + Sync)),
    };
    request
        .validate(&facts, Spelling::Python)
        .map_err(value_error)
}

/// Learns a decomposed model of ``robot`` from its end-effector poses (Algorithms 1 and 2 of
/// the paper, for any number of blocks); the Python twin of ``kinedec learn``, option for
/// option (the same names with underscores), and with the same ``seed`` the same model.
///
/// ``robot``: a :class:`Robot` (simulated, optionally with ``noise``) or **any object** with
/// ``dof`` (int), ``limits`` (``(n, 2)``) and ``move_and_observe(q) -> (4, 4)`` (and optionally
/// ``rotary``, one bool per joint, for ``psom-trig``; default all revolute). An exception
/// raised by ``move_and_observe`` propagates unchanged.
///
/// ``learner``: ``"psom"``, ``"psom-chebyshev"``, ``"psom-trig"``, ``"gmm"``, ``"gmm:K"``,
/// ``"local-psom"`` (with ``window``) or ``"calib"`` (a :class:`Robot` only: calibration of its
/// nominal chain from ``samples`` random poses). ``nodes``: nodes per joint, one int or one per
/// joint (default 5, 3 for psom-trig). ``blocks``: block sizes in joint order, e.g.
/// ``[3, 3]``; else ``chains`` blocks by the paper's rule (default 2). ``ranges``: ``(n, 2)``
/// training ranges (default: the robot's limits). ``reference``, ``prefix``: ``(n,)`` joint
/// vectors. ``projection``: ``"gram-schmidt"``, ``"polar"`` or ``"none"``.
/// ``per_sample_prefix``, ``alternative``, ``reference_observations``, ``refine``,
/// ``refine_weight``: the variants of ``kinedec learn --help``. ``samples``: PSOM least squares
/// from that many random movements per block; ``gmm_samples``: random GMM samples per block.
/// ``noise``: ``(position_sigma_m, orientation_sigma_rad)`` for a simulated robot.
/// ``max_memory``: bytes. ``request``: a saved request file (``m.request.json``, written by
/// :meth:`Model.save` and ``kinedec learn``) instead of the learning keywords. ``order``:
/// the harmonic order of ``learner="fourier"`` blocks (default 1). ``positions_only``,
/// ``ridge``, ``rotation_weight``, ``use_sigmas``, ``restarts``, ``duplicate_tolerance``,
/// ``holdout``, ``folds``, ``curve_sizes``: the options of a fit of free observations
/// (``kinedec learn --observations``), carried by requests; learning a robot refuses them.
///
/// The GIL is released while learning (taken back only to call a Python robot object).
#[pyfunction]
#[pyo3(signature = (robot, learner="psom", nodes=None, blocks=None, chains=None, ranges=None, reference=None, seed=0, *, prefix=None, projection="gram-schmidt", per_sample_prefix=false, alternative=false, gmm_samples=None, samples=None, window=None, reference_observations=None, refine=None, refine_weight=None, noise=None, max_memory=None, request=None, positions_only=false, order=None, ridge=None, rotation_weight=None, use_sigmas=false, restarts=None, duplicate_tolerance=None, holdout=None, folds=None, curve_sizes=None))]
#[allow(clippy::too_many_arguments)]
pub fn learn(
    py: Python<'_>,
    robot: &Bound<'_, PyAny>,
    learner: &str,
    nodes: Option<&Bound<'_, PyAny>>,
    blocks: Option<Vec<usize>>,
    chains: Option<usize>,
    ranges: Option<&Bound<'_, PyAny>>,
    reference: Option<&Bound<'_, PyAny>>,
    seed: u64,
    prefix: Option<&Bound<'_, PyAny>>,
    projection: &str,
    per_sample_prefix: bool,
    alternative: bool,
    gmm_samples: Option<usize>,
    samples: Option<usize>,
    window: Option<usize>,
    reference_observations: Option<usize>,
    refine: Option<usize>,
    refine_weight: Option<f64>,
    noise: Option<(f64, f64)>,
    max_memory: Option<u64>,
    request: Option<PathBuf>,
    positions_only: bool,
    order: Option<usize>,
    ridge: Option<f64>,
    rotation_weight: Option<f64>,
    use_sigmas: bool,
    restarts: Option<usize>,
    duplicate_tolerance: Option<f64>,
    holdout: Option<f64>,
    folds: Option<usize>,
    curve_sizes: Option<Vec<usize>>,
) -> PyResult<PyModel> {
    let options = Options {
        learner,
        nodes,
        blocks,
        chains,
        ranges,
        reference,
        prefix,
        projection,
        per_sample_prefix,
        alternative,
        gmm_samples,
        samples,
        window,
        reference_observations,
        refine,
        refine_weight,
        noise,
        seed,
        max_memory,
        request,
        free: FreeKeywords {
            positions_only,
            order,
            ridge,
            rotation_weight,
            use_sigmas,
            restarts,
            duplicate_tolerance,
            holdout,
            folds,
            curve_sizes,
        },
    };
    // The request first: the robot is opened with its checked noise.
    let request = options.request()?;
    let noise = request
        .checked_noise(Spelling::Python)
        .map_err(value_error)?
        .map(|(position_sigma, orientation_sigma)| ObservationNoise {
            position_sigma,
            orientation_sigma,
        });
    let stash = Arc::new(Stash::default());
    let mut robot = RobotArg::open(
        robot,
        noise,
        ObservationNoise::stream_seed(request.seed),
        stash.clone(),
    )?;
    let run = validate(&request, &robot.rotary(), robot.nominal()?.as_ref())?;
    let model = py
        .detach(|| {
            learn_model(
                robot.as_robot(),
                &run.specs,
                &run.options,
                &mut seeded_rng(run.seed),
            )
        })
        .map_err(|e| stash.or_value_error(e))?;
    debug_assert_eq!(model.blocks(), &run.blocks);
    Ok(PyModel {
        model,
        request: Some(request),
    })
}

/// The movements :func:`learn` with the same options makes on a robot of ``dof`` joints
/// within ``ranges`` (``(dof, 2)``), in order: an ``(M, dof)`` array to move a robot
/// elsewhere (a real arm, a tracker) and record the poses for
/// :func:`learn_from_observations`. ``rotary`` (one bool per joint) tells ``psom-trig``
/// which joints rotate (default all). The same list as ``kinedec plan``.
#[pyfunction]
#[pyo3(signature = (dof, ranges, learner="psom", nodes=None, blocks=None, chains=None, reference=None, seed=0, *, rotary=None, prefix=None, per_sample_prefix=false, alternative=false, gmm_samples=None, samples=None, window=None, reference_observations=None, max_memory=None))]
#[allow(clippy::too_many_arguments)]
pub fn plan<'py>(
    py: Python<'py>,
    dof: usize,
    ranges: &Bound<'py, PyAny>,
    learner: &str,
    nodes: Option<&Bound<'py, PyAny>>,
    blocks: Option<Vec<usize>>,
    chains: Option<usize>,
    reference: Option<&Bound<'py, PyAny>>,
    seed: u64,
    rotary: Option<Vec<bool>>,
    prefix: Option<&Bound<'py, PyAny>>,
    per_sample_prefix: bool,
    alternative: bool,
    gmm_samples: Option<usize>,
    samples: Option<usize>,
    window: Option<usize>,
    reference_observations: Option<usize>,
    max_memory: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let rotary = rotary_arg(rotary, dof)?;
    let options = Options {
        learner,
        nodes,
        blocks,
        chains,
        ranges: Some(ranges),
        reference,
        prefix,
        projection: "gram-schmidt",
        per_sample_prefix,
        alternative,
        gmm_samples,
        samples,
        window,
        reference_observations,
        refine: None,
        refine_weight: None,
        noise: None,
        seed,
        max_memory,
        request: None,
        free: FreeKeywords::default(),
    };
    let request = options.request()?;
    let movements = plan_movements(py, &rotary, &request)?;
    let m = movements.len();
    Ok(arrays::matrix(py, m, dof, movements.concat())?.into_any())
}

/// `rotary` checked against `dof` (default: every joint revolute).
fn rotary_arg(rotary: Option<Vec<bool>>, dof: usize) -> PyResult<Vec<bool>> {
    if dof == 0 {
        return Err(PyValueError::new_err("dof must be at least 1"));
    }
    match rotary {
        None => Ok(vec![true; dof]),
        Some(r) if r.len() == dof => Ok(r),
        Some(r) => Err(PyValueError::new_err(format!(
            "rotary: {} entries for {dof} joints",
            r.len()
        ))),
    }
}

/// The movements learning `request` makes within its ranges: learning on a robot that only
/// writes the requests down ([`PlanRecorder`]), as `kinedec plan` does.
fn plan_movements(
    py: Python<'_>,
    rotary: &[bool],
    request: &LearnRequest,
) -> PyResult<Vec<Vec<f64>>> {
    let Some(limits) = request.ranges.clone() else {
        return Err(PyValueError::new_err("ranges are needed to plan movements"));
    };
    if limits.len() != rotary.len() {
        return Err(PyValueError::new_err(format!(
            "ranges: {} rows for {} joints",
            limits.len(),
            rotary.len()
        )));
    }
    let run = validate(request, rotary, None)?;
    let mut planner = PlanRecorder::new(limits).map_err(value_error)?;
    py.detach(|| {
        learn_model(
            &mut planner,
            &run.specs,
            &run.options,
            &mut seeded_rng(run.seed),
        )
    })
    .map_err(value_error)?;
    Ok(planner.into_plan())
}

/// Learns from recorded observations: ``q`` ``(M, n)`` joint vectors and ``poses``
/// ``(M, 4, 4)`` the end-effector poses observed there, in any row order, with the options of
/// :func:`plan` that produced the movements (``ranges`` required: ``(n, 2)``). Every movement
/// of the plan must be among the rows (checked up front). The same model as ``kinedec learn
/// --observations``.
#[pyfunction]
#[pyo3(signature = (q, poses, ranges, learner="psom", nodes=None, blocks=None, chains=None, reference=None, seed=0, *, rotary=None, prefix=None, projection="gram-schmidt", per_sample_prefix=false, alternative=false, gmm_samples=None, samples=None, window=None, reference_observations=None, refine=None, refine_weight=None, max_memory=None))]
#[allow(clippy::too_many_arguments)]
pub fn learn_from_observations(
    py: Python<'_>,
    q: &Bound<'_, PyAny>,
    poses: &Bound<'_, PyAny>,
    ranges: &Bound<'_, PyAny>,
    learner: &str,
    nodes: Option<&Bound<'_, PyAny>>,
    blocks: Option<Vec<usize>>,
    chains: Option<usize>,
    reference: Option<&Bound<'_, PyAny>>,
    seed: u64,
    rotary: Option<Vec<bool>>,
    prefix: Option<&Bound<'_, PyAny>>,
    projection: &str,
    per_sample_prefix: bool,
    alternative: bool,
    gmm_samples: Option<usize>,
    samples: Option<usize>,
    window: Option<usize>,
    reference_observations: Option<usize>,
    refine: Option<usize>,
    refine_weight: Option<f64>,
    max_memory: Option<u64>,
) -> PyResult<PyModel> {
    let q_array = arrays::float_array(q, "q")?;
    let n = match numpy::PyUntypedArrayMethods::shape(&q_array) {
        [_, n] => *n,
        shape => {
            return Err(PyValueError::new_err(format!(
                "q: shape {shape:?}; expected (M, n) joint vectors"
            )));
        }
    };
    let rows = arrays::joint_rows(q, n, "q")?;
    let (observed, _) = arrays::poses(poses, "poses")?;
    if observed.len() != rows.len() {
        return Err(PyValueError::new_err(format!(
            "q has {} rows but poses has {}",
            rows.len(),
            observed.len()
        )));
    }
    let rotary = rotary_arg(rotary, n)?;
    let options = Options {
        learner,
        nodes,
        blocks,
        chains,
        ranges: Some(ranges),
        reference,
        prefix,
        projection,
        per_sample_prefix,
        alternative,
        gmm_samples,
        samples,
        window,
        reference_observations,
        refine,
        refine_weight,
        noise: None,
        seed,
        max_memory,
        request: None,
        free: FreeKeywords::default(),
    };
    let request = options.request()?;
    let plan = plan_movements(py, &rotary, &request)?;
    let limits = request.ranges.clone().unwrap_or_default();
    let observations = Observations::from_rows(
        "<observations>",
        rows.into_iter()
            .zip(observed)
            .map(|(joints, pose)| Observation { joints, pose })
            .collect(),
    )
    .map_err(value_error)?;
    observations.check_plan(&plan).map_err(value_error)?;
    let run = validate(&request, &rotary, None)?;
    let mut robot = ObservationRobot::new(observations, Some(limits)).map_err(value_error)?;
    let model = py
        .detach(|| {
            learn_model(
                &mut robot,
                &run.specs,
                &run.options,
                &mut seeded_rng(run.seed),
            )
        })
        .map_err(value_error)?;
    Ok(PyModel {
        model,
        request: Some(request),
    })
}

/// Error statistics of ``model`` on ``n`` joint vectors drawn uniformly inside its ranges from
/// ``seed`` (the test set of ``kinedec eval --test n --seed seed``; its default seed is 1):
/// against the true forward kinematics of a :class:`Robot`, or against the poses a robot
/// object reports after moving to each.
///
/// Returns a dict: ``count``, ``position_mean_mm``, ``position_std_mm``,
/// ``position_q95_mm``, ``position_max_mm``, ``orientation_mean_deg``,
/// ``orientation_q95_deg``, ``orientation_max_deg`` (the ``error`` of ``kinedec eval``).
#[pyfunction]
#[pyo3(signature = (model, robot, n=1000, seed=1, *, max_memory=None))]
pub fn evaluate<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    robot: &Bound<'py, PyAny>,
    n: usize,
    seed: u64,
    max_memory: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    if n == 0 {
        return Err(PyValueError::new_err("evaluate: n must be at least 1"));
    }
    let model = model.borrow();
    let model = &model.model;
    let stash = Arc::new(Stash::default());
    let mut robot = RobotArg::open(robot, None, 0, stash.clone())?;
    if robot.as_robot().dof() != model.dof() {
        return Err(PyValueError::new_err(format!(
            "the model has {} joints but the robot has {}",
            model.dof(),
            robot.as_robot().dof()
        )));
    }
    let budget = memory_budget(max_memory)?;
    let stats: ErrorStats = py
        .detach(|| {
            let tests = uniform_configs_within(model.ranges(), n, &budget, &mut seeded_rng(seed))?;
            match &mut robot {
                RobotArg::Simulated(k, _) => evaluate_model(model, |q| Ok(k.fk(q)?), &tests),
                RobotArg::Object(o) => evaluate_robot(model, o, &tests),
            }
        })
        .map_err(|e| stash.or_value_error(e))?;
    let out = PyDict::new(py);
    out.set_item("count", stats.count)?;
    out.set_item("position_mean_mm", stats.position_mean_mm())?;
    out.set_item("position_std_mm", stats.position_std_mm())?;
    out.set_item("position_q95_mm", stats.position_q95_mm())?;
    out.set_item("position_max_mm", stats.position_max_mm())?;
    out.set_item("orientation_mean_deg", stats.orientation_mean_deg())?;
    out.set_item("orientation_q95_deg", stats.orientation_q95_deg())?;
    out.set_item("orientation_max_deg", stats.orientation_max_deg())?;
    Ok(out)
}
