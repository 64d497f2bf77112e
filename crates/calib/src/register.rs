//! Calibration in the learner registry (`kinedec_learners::register`): the `calib` kind, so
//! `kinedec learn --learner calib` and Python's `learn(learner="calib")` choose it and model
//! files holding a calibrated chain load like any other.
//!
//! It registers from here, not from `kinedec-learners`, because its spec needs the nominal
//! chain — knowledge of the robot that the learner adapters must not have. The front end
//! passes the nominal chain as the request's opaque `RobotFacts::nominal`.

use kinedec_chain::SerialChain;
use kinedec_learners::{AnySpec, LearnedModel, LearnerError, Registration, SpecRequest};

use crate::{CalibModel, CalibSpec};

impl LearnedModel for CalibModel {
    const KIND: &'static str = "calib";
}

/// Random poses observed when the request gives no `samples`: 20 per identified rigid
/// transform (each pose gives 6 equations, a transform has 6 parameters), so the least
/// squares problem is 20 times overdetermined.
pub fn default_poses(dof: usize) -> usize {
    20 * (dof + 1)
}

/// The registration of `calib`: one block of all joints, `samples` random poses (default
/// [`default_poses`]), the nominal chain from the request's robot.
pub fn registration() -> Registration {
    Registration::learner::<CalibSpec>(&["calib"], calib_specs).whole_chain()
}

/// Registers `calib` ([`registration`]); call once before learning or reading models.
pub fn register() -> Result<(), LearnerError> {
    kinedec_learners::register(registration())
}

fn calib_specs(r: &SpecRequest<'_>) -> Result<Vec<AnySpec>, LearnerError> {
    let grids = "psom, psom-chebyshev, psom-trig, local-psom or gmm";
    r.refuse("nodes", r.request.nodes.is_some(), grids)?;
    r.refuse("gmm_samples", r.request.gmm_samples.is_some(), "gmm")?;
    r.refuse("window", r.request.window.is_some(), "local-psom")?;
    let Some(nominal) = r
        .robot
        .nominal
        .and_then(|n| n.downcast_ref::<SerialChain>())
    else {
        return Err(LearnerError::BadRequest(format!(
            "{} calib needs the nominal model of the robot (a robot file, preset or URDF \
             chain): calibration corrects a model, it does not learn one from nothing",
            r.option("learner")
        )));
    };
    if nominal.dof() != r.dof() {
        return Err(LearnerError::BadRequest(format!(
            "the nominal chain has {} joints, the robot {}",
            nominal.dof(),
            r.dof()
        )));
    }
    let samples = r.request.samples.unwrap_or_else(|| default_poses(r.dof()));
    Ok(vec![CalibSpec::new(nominal.clone(), samples).into()])
}
