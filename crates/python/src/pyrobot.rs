//! Any Python object with `dof`, `limits` and `move_and_observe(q) -> (4, 4)` as a
//! [`kinedec_robot::Robot`]: a user's real arm, a MuJoCo or Pinocchio model, a ROS client.
//!
//! Learning runs with the GIL released; each movement takes the GIL back only for the call
//! into the object. An exception raised there is kept ([`Stash`]) and the movement fails with
//! a [`RobotError::Link`]; once the Rust call has returned, the caller re-raises the *same*
//! exception object, so user code sees its own exception unchanged.

use std::sync::Arc;

use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError, check_joints};
use numpy::PyArray1;
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::arrays;
use crate::errors::Stash;

/// A Python robot object behind the [`Robot`] trait.
pub struct PyObjectRobot {
    object: Py<PyAny>,
    dof: usize,
    limits: Vec<(f64, f64)>,
    rotary: Vec<bool>,
    movements: usize,
    stash: Arc<Stash>,
}

impl PyObjectRobot {
    /// Reads `dof`, `limits` and (optional) `rotary` from `object` and checks that it has a
    /// callable `move_and_observe`.
    pub fn new(object: &Bound<'_, PyAny>, stash: Arc<Stash>) -> PyResult<Self> {
        let dof: usize = object
            .getattr("dof")
            .map_err(|_| {
                PyTypeError::new_err(
                    "robot: expected a kinedec.Robot or an object with dof, limits and \
                     move_and_observe(q); it has no attribute dof",
                )
            })?
            .extract()
            .map_err(|_| PyTypeError::new_err("robot.dof must be a non-negative int"))?;
        if dof == 0 {
            return Err(PyValueError::new_err("robot.dof must be at least 1"));
        }
        let limits = arrays::limits(&object.getattr("limits")?, "robot.limits")?;
        if limits.len() != dof {
            return Err(PyValueError::new_err(format!(
                "robot.limits has {} rows for a robot of dof {dof}",
                limits.len()
            )));
        }
        let method = object.getattr("move_and_observe").map_err(|_| {
            PyTypeError::new_err("robot: the object has no move_and_observe(q) method")
        })?;
        if !method.is_callable() {
            return Err(PyTypeError::new_err(
                "robot.move_and_observe is not callable",
            ));
        }
        let rotary = match object.getattr_opt("rotary")? {
            Some(r) if !r.is_none() => {
                let r: Vec<bool> = r.extract().map_err(|_| {
                    PyTypeError::new_err("robot.rotary must be a sequence of bools")
                })?;
                if r.len() != dof {
                    return Err(PyValueError::new_err(format!(
                        "robot.rotary has {} entries for a robot of dof {dof}",
                        r.len()
                    )));
                }
                r
            }
            _ => vec![true; dof],
        };
        Ok(Self {
            object: object.clone().unbind(),
            dof,
            limits,
            rotary,
            movements: 0,
            stash,
        })
    }

    /// Whether each joint rotates (the object's `rotary`, else all revolute).
    pub fn rotary(&self) -> &[bool] {
        &self.rotary
    }

    /// One call of `move_and_observe(q)` with the GIL held; the pose validated.
    fn call(&self, py: Python<'_>, q: &[f64]) -> PyResult<Se3> {
        let q = PyArray1::from_slice(py, q);
        let pose = self
            .object
            .bind(py)
            .call_method1("move_and_observe", (q,))?;
        let (poses, batched) = arrays::poses(&pose, "move_and_observe returned")?;
        match (poses.as_slice(), batched) {
            ([pose], false) => Ok(*pose),
            _ => Err(PyValueError::new_err(
                "move_and_observe must return one (4, 4) pose",
            )),
        }
    }
}

impl Robot for PyObjectRobot {
    fn dof(&self) -> usize {
        self.dof
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        check_joints(q, &self.limits)?;
        match Python::attach(|py| self.call(py, q)) {
            Ok(pose) => {
                self.movements += 1;
                Ok(pose)
            }
            Err(e) => {
                let message =
                    Python::attach(|py| format!("robot.move_and_observe raised {}", e.value(py)));
                self.stash.put(e);
                Err(RobotError::Link { message })
            }
        }
    }

    fn movements(&self) -> usize {
        self.movements
    }
}
