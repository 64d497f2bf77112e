//! `kinedec.Model`: a learned decomposed model (`Decomposed<AnyModel>`): prediction, its
//! Jacobian, inverse kinematics, online adaptation (Algorithm 3) and the model file the command
//! line reads and writes.

use std::path::PathBuf;
use std::sync::Arc;

use kinedec_core::{Decomposed, IkOptions, adapt, seeded_rng, solve_ik};
use kinedec_learners::{AdaptRequest, AnyModel, LearnRequest, Spelling};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::{Stash, value_error};
use crate::learn::RobotArg;

/// A learned model of a robot's forward kinematics, decomposed into blocks of adjacent joints
/// (``N1(θ_B1)·…·Nd(θ_Bd)``).
///
/// Made by :func:`kinedec.learn`, :func:`kinedec.learn_from_observations` or
/// :meth:`Model.load` (the JSON files ``kinedec learn`` writes). Poses are 4×4 homogeneous
/// matrices; metres and radians.
#[pyclass(module = "kinedec._kinedec", name = "Model")]
pub struct PyModel {
    pub model: Decomposed<AnyModel>,
    /// The request that learned the model, when it was learned in this process: saved
    /// beside the model file by :meth:`save`.
    pub request: Option<LearnRequest>,
}

/// The outcome of :meth:`Model.ik`.
#[pyclass(module = "kinedec._kinedec", name = "IkResult", frozen, get_all)]
pub struct IkResult {
    /// Whether the tolerances (0.1 µm, 1 µrad on the model) were met.
    pub converged: bool,
    /// Distance between the model's pose at the solution and the target (m).
    pub position_residual: f64,
    /// Angle between the model's orientation at the solution and the target's (rad).
    pub orientation_residual: f64,
    /// Levenberg–Marquardt iterations over all starts.
    pub iterations: usize,
    /// Starts tried.
    pub starts: usize,
}

#[pymethods]
impl IkResult {
    fn __repr__(&self) -> String {
        format!(
            "IkResult(converged={}, position_residual={:e}, orientation_residual={:e}, \
             iterations={}, starts={})",
            if self.converged { "True" } else { "False" },
            self.position_residual,
            self.orientation_residual,
            self.iterations,
            self.starts
        )
    }
}

#[pymethods]
impl PyModel {
    /// Loads a model file written by ``kinedec learn``, ``kinedec adapt`` or :meth:`save`
    /// (validated: format, version, block checksums).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let model = py
            .detach(|| Decomposed::<AnyModel>::load(&path))
            .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
        Ok(Self {
            model,
            request: None,
        })
    }

    /// A model from the text of a model file.
    #[staticmethod]
    fn from_json(text: &str) -> PyResult<Self> {
        Ok(Self {
            model: Decomposed::<AnyModel>::from_json(text).map_err(value_error)?,
            request: None,
        })
    }

    /// The model file's text (the format ``kinedec`` reads).
    fn to_json(&self) -> PyResult<String> {
        self.model.to_json().map_err(value_error)
    }

    /// Saves the model to ``path`` atomically: a failed or interrupted save leaves the previous
    /// file as it was. The file is the one ``kinedec eval --model``, ``ik`` and ``adapt`` read.
    /// A model learned in this process also writes its request beside it, as ``kinedec
    /// learn`` does (``m.json`` → ``m.request.json``; :func:`learn` replays it with
    /// ``request=``).
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let model = &self.model;
        py.detach(|| model.save(&path)).map_err(|e| {
            value_error(format!("cannot write the model to {}: {e}", path.display()))
        })?;
        if let Some(request) = &self.request {
            let beside = LearnRequest::path_beside(&path);
            let text = request.to_json().map_err(value_error)?;
            kinedec_core::atomic::write_atomic(&beside, text.as_bytes()).map_err(|e| {
                value_error(format!(
                    "cannot write the request to {}: {e}",
                    beside.display()
                ))
            })?;
        }
        Ok(())
    }

    /// The request that learned this model (JSON text, the file :meth:`save` writes beside
    /// it), or ``None`` for a model read from a file.
    #[getter]
    fn request(&self) -> PyResult<Option<String>> {
        self.request
            .as_ref()
            .map(|r| r.to_json().map_err(value_error))
            .transpose()
    }

    /// Number of joints ``n``.
    #[getter]
    fn dof(&self) -> usize {
        self.model.dof()
    }

    /// Robot movements made to learn (and adapt) the model, reference movements included.
    #[getter]
    fn samples(&self) -> usize {
        self.model.samples()
    }

    /// Block sizes in joint order, e.g. ``[3, 3]``.
    #[getter]
    fn blocks(&self) -> Vec<usize> {
        self.model.blocks().sizes().to_vec()
    }

    /// The joint ranges learned, an ``(n, 2)`` array.
    #[getter]
    fn ranges<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::limits_array(py, self.model.ranges())?.into_any())
    }

    /// The reference joint vector (the other blocks' joints while one block is learned).
    #[getter]
    fn reference(&self) -> Vec<f64> {
        self.model.reference().to_vec()
    }

    /// The predicted pose: ``q`` of shape ``(n,)`` gives ``(4, 4)``, ``(N, n)`` gives
    /// ``(N, 4, 4)``. The GIL is released during the (parallel) batch prediction.
    fn predict<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.model.dof();
        let batched = arrays::joints(q, dof, "predict: q")?.batched;
        let rows = arrays::joint_rows(q, dof, "predict: q")?;
        let model = &self.model;
        let poses = py
            .detach(|| model.predict_batch(&rows))
            .map_err(value_error)?;
        arrays::pose_array(py, &poses, batched)
    }

    /// The model's geometric Jacobian at ``q`` (shape ``(n,)``): ``(6, n)``, rows ``[ω; v]``
    /// in the base frame, as :meth:`Robot.jacobian` (eq. 12 of the paper).
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.model.dof();
        let q = arrays::joint_vector(q, dof, "jacobian: q")?;
        let j = self.model.jacobian(&q).map_err(value_error)?;
        let data: Vec<f64> = (0..6)
            .flat_map(|r| (0..dof).map(move |c| (r, c)))
            .map(|(r, c)| j.get(r, c))
            .collect();
        Ok(arrays::matrix(py, 6, dof, data)?.into_any())
    }

    /// Inverse kinematics on the model: joints inside the model's ranges whose predicted pose
    /// is ``target`` (a ``(4, 4)`` pose), by damped least squares from ``q0`` (default: the
    /// middle of the ranges) and then up to ``starts - 1`` random starts drawn from ``seed``.
    /// ``position_only`` matches the position alone; ``orientation_weight`` (m/rad) weighs the
    /// orientation residual against the position one.
    ///
    /// Returns ``(q, result)``: the joint vector ``(n,)`` and an :class:`IkResult`.
    #[pyo3(signature = (target, q0=None, *, position_only=false, orientation_weight=0.1, starts=8, max_iterations=200, seed=0))]
    #[allow(clippy::too_many_arguments)]
    fn ik<'py>(
        &self,
        py: Python<'py>,
        target: &Bound<'py, PyAny>,
        q0: Option<&Bound<'py, PyAny>>,
        position_only: bool,
        orientation_weight: f64,
        starts: usize,
        max_iterations: usize,
        seed: u64,
    ) -> PyResult<(Bound<'py, PyAny>, IkResult)> {
        let (targets, batched) = arrays::poses(target, "ik: target")?;
        let (Some(target), false) = (targets.first(), batched) else {
            return Err(PyValueError::new_err("ik: target must be one (4, 4) pose"));
        };
        let mut options = IkOptions::new();
        if position_only {
            options = options.position_only();
        }
        if starts == 0 {
            return Err(PyValueError::new_err("ik: starts must be at least 1"));
        }
        if max_iterations == 0 {
            return Err(PyValueError::new_err(
                "ik: max_iterations must be at least 1",
            ));
        }
        options.orientation_weight = orientation_weight;
        options.starts = starts;
        options.max_iterations = max_iterations;
        options.initial = q0
            .map(|q| arrays::joint_vector(q, self.model.dof(), "ik: q0"))
            .transpose()?;
        let model = &self.model;
        let solution = py
            .detach(|| solve_ik(model, target, &options, &mut seeded_rng(seed)))
            .map_err(value_error)?;
        let q = numpy::PyArray1::from_vec(py, solution.joints).into_any();
        Ok((
            q,
            IkResult {
                converged: solution.converged,
                position_residual: solution.position_residual,
                orientation_residual: solution.orientation_residual,
                iterations: solution.iterations,
                starts: solution.starts,
            },
        ))
    }

    /// Online adaptation (Algorithm 3): moves ``robot`` to ``samples`` random joint vectors
    /// inside the model's ranges (drawn from ``seed``) and after each one updates the blocks
    /// towards the observed pose. ``rates``: one learning rate per block (default ``1/d``;
    /// each in (0, 1], summing to at most 1) or one per block of ``only``; ``only``: the blocks
    /// to update, numbered from 1 (e.g. ``[2]`` for a new tool). ``outlier_threshold``
    /// ``(metres, radians)`` skips observations that far from the prediction.
    ///
    /// ``robot`` is a :class:`Robot` (simulated) or any object with ``dof``, ``limits`` and
    /// ``move_and_observe``. Returns the error curve: a dict with ``samples`` and, per
    /// sample, the error of the prediction before its update, ``position_errors_mm`` and
    /// ``orientation_errors_deg`` (numpy arrays), and ``skipped`` (indices of skipped
    /// samples).
    #[pyo3(signature = (robot, samples, *, rates=None, only=None, seed=0, outlier_threshold=None, max_memory=None))]
    #[allow(clippy::too_many_arguments)]
    fn adapt<'py>(
        &mut self,
        py: Python<'py>,
        robot: &Bound<'py, PyAny>,
        samples: usize,
        rates: Option<Vec<f64>>,
        only: Option<Vec<usize>>,
        seed: u64,
        outlier_threshold: Option<(f64, f64)>,
        max_memory: Option<u64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let stash = Arc::new(Stash::default());
        let mut robot = RobotArg::open(robot, None, 0, stash.clone())?;
        let mut request = AdaptRequest::default();
        request.samples = samples;
        request.rates = rates;
        request.only = only;
        request.outlier_threshold = outlier_threshold;
        request.seed = seed;
        request.max_memory = max_memory;
        let options = request
            .validate(self.model.blocks().len(), Spelling::Python)
            .map_err(|e| value_error(format!("adapt: {e}")))?;
        let model = &mut self.model;
        let report = py
            .detach(|| {
                adapt(
                    model,
                    robot.as_robot(),
                    samples,
                    &options,
                    &mut seeded_rng(seed),
                    |_| Ok(()),
                )
            })
            .map_err(|e| stash.or_value_error(e))?;
        let out = PyDict::new(py);
        out.set_item("samples", report.samples)?;
        let mm: Vec<f64> = report.position_errors.iter().map(|e| e * 1e3).collect();
        let deg: Vec<f64> = report
            .orientation_errors
            .iter()
            .map(|e| e.to_degrees())
            .collect();
        out.set_item("position_errors_mm", numpy::PyArray1::from_vec(py, mm))?;
        out.set_item("orientation_errors_deg", numpy::PyArray1::from_vec(py, deg))?;
        out.set_item("skipped", report.skipped)?;
        Ok(out)
    }

    fn __repr__(&self) -> String {
        format!(
            "kinedec.Model(dof={}, blocks={:?}, samples={})",
            self.model.dof(),
            self.model.blocks().sizes(),
            self.model.samples()
        )
    }
}
