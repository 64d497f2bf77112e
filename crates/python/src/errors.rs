//! Rust errors as Python exceptions: bad input is a `ValueError` carrying the Rust error's
//! message; an exception raised inside a user's robot object is kept and re-raised unchanged.

use std::sync::Mutex;

use pyo3::PyErr;
use pyo3::exceptions::PyValueError;

/// A `ValueError` with the message of any Rust error.
pub fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Where a Python robot object's own exception waits while the Rust call that triggered it
/// unwinds through `Result`s; taken back out once the call returns.
#[derive(Debug, Default)]
pub struct Stash(Mutex<Option<PyErr>>);

impl Stash {
    /// Keeps `e` (the first one wins: learning stops at the first failed movement).
    pub fn put(&self, e: PyErr) {
        if let Ok(mut slot) = self.0.lock()
            && slot.is_none()
        {
            *slot = Some(e);
        }
    }

    /// The kept exception, if any.
    pub fn take(&self) -> Option<PyErr> {
        self.0.lock().ok().and_then(|mut slot| slot.take())
    }

    /// The kept exception when there is one, else `e` as a `ValueError`: the error of a Rust
    /// call that may have moved a Python robot.
    pub fn or_value_error(&self, e: impl std::fmt::Display) -> PyErr {
        self.take().unwrap_or_else(|| value_error(e))
    }
}
