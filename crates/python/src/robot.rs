//! `kinedec.Robot`: a robot kinedec simulates (a DH description, a preset or the serial chain
//! of a URDF file), with batch forward kinematics and the geometric Jacobian.

use std::path::PathBuf;

use kinedec_chain::{ObservationNoise, SerialChain, Simulated};
use kinedec_dh::{DhRobot, presets};
use kinedec_lie::Se3;
use kinedec_robot::RobotError;
use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

use crate::arrays;
use crate::errors::value_error;

/// The true kinematics: a DH robot or a URDF chain.
#[derive(Debug, Clone)]
pub enum Kinematics {
    /// A DH robot (file, dict or preset).
    Dh(DhRobot),
    /// The serial chain of a URDF file.
    Chain(SerialChain),
}

impl Kinematics {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        match self {
            Kinematics::Dh(r) => r.dof(),
            Kinematics::Chain(c) => c.dof(),
        }
    }

    /// Joint limits.
    pub fn limits(&self) -> Vec<(f64, f64)> {
        match self {
            Kinematics::Dh(r) => r.limits(),
            Kinematics::Chain(c) => c.limits(),
        }
    }

    /// Whether each joint rotates (for `psom-trig`).
    pub fn rotary(&self) -> Vec<bool> {
        match self {
            Kinematics::Dh(r) => r.joints().iter().map(|j| j.is_revolute()).collect(),
            Kinematics::Chain(c) => c.joints().iter().map(|j| j.kind.is_rotary()).collect(),
        }
    }

    /// The kinematics as a serial chain (the nominal model `calib` corrects).
    pub fn chain(&self) -> Result<SerialChain, kinedec_dh::DhError> {
        match self {
            Kinematics::Dh(r) => r.to_chain(),
            Kinematics::Chain(c) => Ok(c.clone()),
        }
    }

    /// The end-effector pose at `q`.
    pub fn fk(&self, q: &[f64]) -> Result<Se3, RobotError> {
        match self {
            Kinematics::Dh(r) => r.fk(q).map_err(RobotError::from),
            Kinematics::Chain(c) => c.fk(q).map_err(RobotError::from),
        }
    }

    /// Batch FK of row-major `qs` into `out` (parallel inside the kinematics crates).
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), String> {
        match self {
            Kinematics::Dh(r) => r.fk_batch(qs, out).map_err(|e| e.to_string()),
            Kinematics::Chain(c) => c.fk_batch(qs, out).map_err(|e| e.to_string()),
        }
    }

    /// A simulated robot moving by these kinematics with `noise` from `seed`.
    pub fn simulate(
        &self,
        noise: ObservationNoise,
        seed: u64,
    ) -> Result<Box<dyn kinedec_robot::Robot + Send>, String> {
        Ok(match self {
            Kinematics::Dh(r) => {
                Box::new(Simulated::with_noise(r.clone(), noise, seed).map_err(|e| e.to_string())?)
            }
            Kinematics::Chain(c) => {
                Box::new(Simulated::with_noise(c.clone(), noise, seed).map_err(|e| e.to_string())?)
            }
        })
    }
}

/// A robot kinedec simulates: its true forward kinematics, Jacobian and joint limits.
///
/// Build one with :meth:`Robot.from_dh`, :meth:`Robot.from_urdf` or :meth:`Robot.preset`. SI
/// units: metres and radians; poses are 4×4 homogeneous matrices (base frame to end effector).
#[pyclass(module = "kinedec._kinedec", name = "Robot", frozen)]
pub struct PyRobot {
    pub kinematics: Kinematics,
}

/// Configurations per parallel task of batch FK: computed into a per-thread buffer of poses
/// (192 KiB, cache-resident) and converted to rows while still in cache. Below the kinematics
/// crates' own parallel threshold (4096), so their batch driver runs each task serially.
const FK_CHUNK: usize = 2048;

#[pymethods]
impl PyRobot {
    /// A DH robot from a JSON file (path) or the same description as a dict
    /// (docs/THEORY.md §10: standard or modified DH, revolute and prismatic joints, limits,
    /// offsets, base and tool; metres and radians).
    #[staticmethod]
    fn from_dh(py: Python<'_>, path_or_dict: &Bound<'_, PyAny>) -> PyResult<Self> {
        let robot = if path_or_dict.is_instance_of::<PyDict>() {
            let text: String = py
                .import("json")?
                .getattr("dumps")?
                .call1((path_or_dict,))?
                .extract()?;
            DhRobot::from_json_str(&text).map_err(value_error)?
        } else if let Ok(path) = path_or_dict.extract::<PathBuf>() {
            DhRobot::from_json_file(&path)
                .map_err(|e| value_error(format!("{}: {e}", path.display())))?
        } else {
            return Err(PyTypeError::new_err(
                "from_dh: expected a path (str or os.PathLike) or a dict",
            ));
        };
        Ok(Self {
            kinematics: Kinematics::Dh(robot),
        })
    }

    /// The serial chain of a URDF file from link `base` (default: the root link) to link
    /// `tip` (default: the only leaf below the base). Fixed joints are folded in; joints are
    /// ordered from base to tip.
    #[staticmethod]
    #[pyo3(signature = (path, base=None, tip=None))]
    fn from_urdf(path: PathBuf, base: Option<&str>, tip: Option<&str>) -> PyResult<Self> {
        let chain = SerialChain::from_urdf_file(&path, base, tip)
            .map_err(|e| value_error(format!("{}: {e}", path.display())))?;
        Ok(Self {
            kinematics: Kinematics::Chain(chain),
        })
    }

    /// A built-in robot: ``paper-arm-N``, ``paper-gmm-arm-N``, ``puma560``, ``puma560-akb``,
    /// ``ur5``, ``ur10``, ``stanford``, ``panda``, ``kr5``, ``irb140``.
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Self> {
        Ok(Self {
            kinematics: Kinematics::Dh(presets::by_name(name).map_err(value_error)?),
        })
    }

    /// The robot's name.
    #[getter]
    fn name(&self) -> String {
        match &self.kinematics {
            Kinematics::Dh(r) => r.name().to_owned(),
            Kinematics::Chain(c) => c.name().to_owned(),
        }
    }

    /// Number of joints ``n``.
    #[getter]
    fn dof(&self) -> usize {
        self.kinematics.dof()
    }

    /// Joint limits as an ``(n, 2)`` array of ``[lower, upper]`` (``±inf`` where unbounded).
    #[getter]
    fn limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(arrays::limits_array(py, &self.kinematics.limits())?.into_any())
    }

    /// Joint names in chain order (URDF names; ``joint1`` … for DH robots).
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        match &self.kinematics {
            Kinematics::Dh(r) => (1..=r.dof()).map(|j| format!("joint{j}")).collect(),
            Kinematics::Chain(c) => c.joints().iter().map(|j| j.name.clone()).collect(),
        }
    }

    /// Whether each joint rotates (revolute or continuous) rather than slides.
    #[getter]
    fn rotary(&self) -> Vec<bool> {
        self.kinematics.rotary()
    }

    /// Forward kinematics: ``q`` of shape ``(n,)`` gives one ``(4, 4)`` pose, ``(N, n)``
    /// gives ``(N, 4, 4)``. Limits are not checked (any finite joint values); NaN or infinite
    /// values raise ``ValueError``. ``out``: a C-contiguous, writeable float64 array of the
    /// result's shape to write the poses into (and return), instead of a new array — for
    /// repeated large batches, whose fresh output memory costs about as much as the FK itself.
    /// The GIL is released while the poses are computed (in parallel).
    #[pyo3(signature = (q, out=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.kinematics.dof();
        let input = arrays::joints_unchecked(q, dof, "fk: q")?;
        let view = input.array.readonly();
        let qs = view.as_slice()?;
        let shape: Vec<usize> = if input.batched {
            vec![input.count, 4, 4]
        } else {
            vec![4, 4]
        };
        let out = match out {
            Some(out) => {
                let array = out
                    .cast::<PyArrayDyn<f64>>()
                    .map_err(|_| PyTypeError::new_err("fk: out must be a float64 numpy array"))?;
                if array.shape() != shape.as_slice() || !array.is_c_contiguous() {
                    return Err(PyValueError::new_err(format!(
                        "fk: out has shape {:?}; expected a C-contiguous array of shape {shape:?}",
                        array.shape()
                    )));
                }
                array.clone()
            }
            None => PyArrayDyn::<f64>::zeros(py, shape.as_slice(), false),
        };
        {
            let mut out_view = out
                .try_readwrite()
                .map_err(|e| PyValueError::new_err(format!("fk: out is not writeable ({e})")))?;
            let data = out_view.as_slice_mut()?;
            let kinematics = &self.kinematics;
            if let Err(e) = py.detach(|| fk_into(kinematics, qs, dof, data)) {
                // the kinematics refused a value: name its entry, as every other input check does
                arrays::check_finite(qs, input.array.shape(), "fk: q")?;
                return Err(value_error(e));
            }
        }
        Ok(out.into_any())
    }

    /// The geometric Jacobian at ``q`` (shape ``(n,)``) as a ``(6, n)`` array, rows
    /// ``[ω; v]`` (angular velocity of the end effector, then the velocity of its origin, both
    /// in the base frame), column ``j`` for joint ``j``.
    fn jacobian<'py>(&self, py: Python<'py>, q: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
        let dof = self.kinematics.dof();
        let q = arrays::joint_vector(q, dof, "jacobian: q")?;
        let j = match &self.kinematics {
            Kinematics::Dh(r) => r.jacobian(&q).map_err(value_error)?,
            Kinematics::Chain(c) => c.jacobian(&q).map_err(value_error)?,
        };
        let data: Vec<f64> = (0..6)
            .flat_map(|r| (0..dof).map(move |c| (r, c)))
            .map(|(r, c)| j[(r, c)])
            .collect();
        Ok(arrays::matrix(py, 6, dof, data)?.into_any())
    }

    fn __repr__(slf: &Bound<'_, Self>) -> PyResult<String> {
        let this = slf.get();
        let name = PyString::new(slf.py(), &this.name()).repr()?;
        Ok(format!("kinedec.Robot({name}, dof={})", this.dof()))
    }
}

/// Batch FK of `qs` (row-major, `dof` per row) into `out` (16 row-major entries per pose),
/// in tasks of [`FK_CHUNK`] configurations on rayon's pool. A pose that is not finite (joint
/// values too large to compute with) is an error naming its configuration.
fn fk_into(kinematics: &Kinematics, qs: &[f64], dof: usize, out: &mut [f64]) -> Result<(), String> {
    use rayon::prelude::*;
    out.par_chunks_mut(16 * FK_CHUNK)
        .zip(qs.par_chunks(dof * FK_CHUNK))
        .enumerate()
        .try_for_each_init(
            || vec![Se3::identity(); FK_CHUNK],
            |poses, (task, (out, qs))| {
                let count = qs.len() / dof;
                kinematics.fk_batch(qs, &mut poses[..count])?;
                for (pose, chunk) in poses[..count].iter().zip(out.chunks_mut(16)) {
                    arrays::write_pose(pose, chunk);
                }
                match out.iter().position(|v| !v.is_finite()) {
                    None => Ok(()),
                    Some(k) => Err(format!(
                        "the pose of configuration {} is not finite (its joint values are too \
                         large to compute with)",
                        task * FK_CHUNK + k / 16
                    )),
                }
            },
        )
}

/// The true kinematics of a robot argument, when it is a `kinedec.Robot`.
pub fn kinematics_of(robot: &Bound<'_, PyAny>) -> Option<Kinematics> {
    robot
        .cast::<PyRobot>()
        .ok()
        .map(|r| r.get().kinematics.clone())
}
