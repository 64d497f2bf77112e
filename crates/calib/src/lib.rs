//! Parametric kinematic calibration: the rival a robotics engineer would reach for instead of
//! learning.
//!
//! Learning the kinematics in pieces (`kinedec-core`) promises to capture whatever the arm
//! does; kinematic calibration promises less and needs less: it assumes the arm *is* its
//! nominal serial chain with slightly wrong numbers, and identifies those numbers by nonlinear
//! least squares from observed end-effector poses. On a rigid arm a few dozen poses pin the
//! geometry down to the noise; on an arm that is not rigid (gravity deflections, coupled
//! joints) no set of numbers fits, and the calibrated model keeps a bias however many poses it
//! sees. This crate is that rival, done properly, so the comparison is honest:
//!
//! - [`calibrate`]: Levenberg–Marquardt over every origin and the tip of a
//!   `kinedec_chain::SerialChain` (lengths, twists, axis directions and joint offsets), with an
//!   analytic Jacobian and the unidentifiable combinations removed by a truncated SVD (its
//!   documentation states the parameterisation);
//! - [`calibrate_points`]: the same from measured **positions** of one or more reflectors in
//!   the frame of a tracker anywhere in the room (a closed-form rigid alignment start, the
//!   probe offsets fitted, optionally a gravity-compliance term on chosen joints and weights
//!   from per-sample standard deviations), or only the tracker and probe frames of the nominal
//!   model ([`PointFit::Frames`]);
//! - [`CalibSpec`] / [`CalibModel`]: the same, as one more learner behind the core's seam
//!   (`LearnerSpec` / `PoseModel`), so `kinedec_core::learn` runs it on any `Robot` and counts
//!   its movements like any learner's;
//! - [`register`]: the `calib` entry of the learner registry of `kinedec-learners`, so front
//!   ends choose it by name (`--learner calib`) and load its model files.
//!
//! # Layering
//!
//! Learners know nothing of robots, but a parametric calibration *is* knowledge of the robot's
//! model: it needs the nominal chain. So it lives in its own crate above `kinedec-chain` and
//! `kinedec-learners` (whose registry it joins), not among the learner adapters; the core
//! still sees it only through its traits.
//!
//! ```
//! use kinedec_calib::{CalibOptions, calibrate};
//! use rand::SeedableRng;
//! let nominal = kinedec_dh::presets::paper_arm(4)?.to_chain()?;
//! let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(1);
//! // The real arm: 2 mm and 0.5° of manufacturing errors.
//! let truth = nominal.perturbed(&mut rng, 0.002, 0.5f64.to_radians())?;
//! let joints: Vec<Vec<f64>> = (0..20).map(|_| nominal.random_configuration(&mut rng)).collect::<Result<_, _>>()?;
//! let poses: Vec<_> = joints.iter().map(|q| truth.fk(q)).collect::<Result<_, _>>()?;
//! let fitted = calibrate(&nominal, &joints, &poses, &CalibOptions::default())?;
//! let q = [0.1, -0.3, 0.2, 0.4];
//! assert!(fitted.chain.fk(&q)?.translation_distance(&truth.fk(&q)?) < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod align;
mod error;
mod gravity;
mod learner;
mod lm;
mod points;
mod pose;
mod register;

pub use align::rigid_alignment;
pub use error::CalibError;
pub use gravity::{GravityCompliance, GravityTerm};
pub use learner::{CalibModel, CalibSpec};
pub use lm::CalibOptions;
pub use points::{
    PointCalibOptions, PointCalibReport, PointCalibration, PointFit, PointObservations,
    calibrate_points,
};
pub use pose::{CalibReport, Calibration, calibrate};
pub use register::{default_poses, register, registration};
