//! The robot seam of kinedec.
//!
//! The paper's whole point is that a kinematic chain can be learned in pieces while observing
//! *only the end-effector pose*: no markers on intermediate links. This crate states exactly
//! that capability as a trait, [`Robot`]: move to a joint vector, get back the observed pose of
//! the end effector. The decomposition core (`kinedec-core`) sees robots only through it;
//! simulated Denavit–Hartenberg robots (`kinedec-dh`) implement it, and so can a real arm with
//! a tracker.
#![deny(missing_docs)]

use kinedec_lie::Se3;

/// Why a movement or an observation failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RobotError {
    /// The joint vector had the wrong number of entries.
    #[error("joint vector has {got} entries, the robot has {expected} joints")]
    WrongJointCount {
        /// Entries given.
        got: usize,
        /// Joints of the robot.
        expected: usize,
    },
    /// A joint value was NaN or infinite.
    #[error("joint {joint} is not finite ({value})")]
    NonFinite {
        /// Joint index, from 0.
        joint: usize,
        /// The value given.
        value: f64,
    },
    /// A joint value was outside that joint's limits.
    #[error("joint {joint} = {value} is outside its limits [{min}, {max}]")]
    OutOfLimits {
        /// Joint index, from 0.
        joint: usize,
        /// The value given.
        value: f64,
        /// Lower limit.
        min: f64,
        /// Upper limit.
        max: f64,
    },
    /// The robot (or its tracker) refused the request for another reason.
    #[error("robot refused the movement: {reason}")]
    Refused {
        /// A human-readable reason.
        reason: String,
    },
    /// The link to the robot failed: its driver process or connection broke the protocol,
    /// timed out or died, or a recorded observation could not be used. The message names the
    /// movement and the offending value (it comes from the crate that owns the link, e.g.
    /// `kinedec-driver`).
    #[error("{message}")]
    Link {
        /// A human-readable account of the failure.
        message: String,
    },
}

/// A serial robot that can be moved and whose end-effector pose can be observed.
///
/// One call to [`Robot::move_and_observe`] is one **sample** in the paper's sense: it counts
/// towards [`Robot::movements`], whatever the purpose of the movement (reference movements
/// included).
pub trait Robot {
    /// Number of joints.
    fn dof(&self) -> usize;

    /// Joint limits `(min, max)` per joint, in SI units (radians or metres).
    /// Unbounded joints report infinite limits.
    fn limits(&self) -> Vec<(f64, f64)>;

    /// Moves to joint vector `q` and returns the observed end-effector pose `base_T_ee`.
    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError>;

    /// How many movements have been made so far.
    fn movements(&self) -> usize;
}

/// Checks `q` against a robot's joint count and limits; a helper for implementors.
pub fn check_joints(q: &[f64], limits: &[(f64, f64)]) -> Result<(), RobotError> {
    if q.len() != limits.len() {
        return Err(RobotError::WrongJointCount {
            got: q.len(),
            expected: limits.len(),
        });
    }
    for (joint, (&value, &(min, max))) in q.iter().zip(limits).enumerate() {
        if !value.is_finite() {
            return Err(RobotError::NonFinite { joint, value });
        }
        if value < min || value > max {
            return Err(RobotError::OutOfLimits {
                joint,
                value,
                min,
                max,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn check_joints_names_the_offending_joint() {
        let limits = [(-1.0, 1.0), (0.0, 0.5)];
        assert_eq!(check_joints(&[0.0, 0.2], &limits), Ok(()));
        assert_eq!(
            check_joints(&[0.0], &limits),
            Err(RobotError::WrongJointCount {
                got: 1,
                expected: 2
            })
        );
        let e = check_joints(&[0.0, 0.7], &limits).unwrap_err();
        assert_eq!(
            e.to_string(),
            "joint 1 = 0.7 is outside its limits [0, 0.5]"
        );
        assert!(matches!(
            check_joints(&[f64::NAN, 0.0], &limits),
            Err(RobotError::NonFinite { joint: 0, .. })
        ));
    }
}
