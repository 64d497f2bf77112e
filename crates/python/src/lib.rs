//! The compiled core of the Python package `kinedec` (`kinedec._kinedec`): PyO3 bindings over
//! kinedec-chain, -dh, -core, -learners and -driver, numpy arrays in and out.
//!
//! Why a separate crate outside the workspace: pyo3 and numpy are large builds that the
//! workspace's tests, clippy and docs need not pay for; `pip install ./crates/python` builds
//! this crate with maturin. It holds no kinematics or learning of its own: every option goes
//! to the same library calls as the command line (`kinedec_learners::LearnRequest::validate`,
//! `AdaptRequest::validate`, `kinedec_core::learn`, `kinedec_core::evaluate`, the model file of
//! `kinedec_core::Decomposed`), so the same options and seed give the same model
//! bytes from Python and from `kinedec learn`.
//!
//! Conventions: bad input raises `ValueError` (wrong types `TypeError`) with the Rust error's
//! message, never a crash; arrays are checked for shape and finiteness first ([`arrays`]); the
//! GIL is released during batch FK, prediction, fitting and evaluation, and re-acquired only
//! to call a Python robot object ([`pyrobot`]), whose exceptions propagate unchanged.

mod arrays;
mod errors;
mod learn;
mod model;
mod pyrobot;
mod robot;

use pyo3::prelude::*;

/// The compiled module; `kinedec/__init__.py` re-exports it.
#[pymodule]
fn _kinedec(m: &Bound<'_, PyModule>) -> PyResult<()> {
    // Calibration is a learner of its own crate (it needs the nominal chain): registered so
    // `learner="calib"` chooses it and its model files load.
    kinedec_calib::register().map_err(errors::value_error)?;
    m.add_class::<robot::PyRobot>()?;
    m.add_class::<model::PyModel>()?;
    m.add_class::<model::IkResult>()?;
    m.add_function(wrap_pyfunction!(learn::learn, m)?)?;
    m.add_function(wrap_pyfunction!(learn::plan, m)?)?;
    m.add_function(wrap_pyfunction!(learn::learn_from_observations, m)?)?;
    m.add_function(wrap_pyfunction!(learn::evaluate, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The fields of a learning request, the names `learn` takes (a test holds both to it).
    m.add(
        "LEARN_REQUEST_FIELDS",
        kinedec_learners::LearnRequest::FIELDS.to_vec(),
    )?;
    Ok(())
}
