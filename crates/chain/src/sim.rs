//! [`Simulated`]: any [`Kinematics`] model behind the [`Robot`] trait, with limits, optional
//! Gaussian observation noise from a seeded generator, and a movement counter.

use kinedec_lie::{Se3, Vector3, so3};
use kinedec_robot::{Robot, RobotError, check_joints};
use rand::{Rng, RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::{ChainError, Kinematics};

/// Gaussian observation noise on the end-effector pose.
///
/// The observed pose is `(R · exp([σ_o n_o]×), t + σ_p n_p)` with `n_p, n_o ~ N(0, I₃)`:
/// `position_sigma` (metres) per axis of the world frame, `orientation_sigma` (radians) per
/// axis of a small rotation applied in the end-effector frame (right perturbation). Each
/// observation draws the three position components first, then the three rotation ones.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObservationNoise {
    /// Standard deviation of each position coordinate, metres.
    pub position_sigma: f64,
    /// Standard deviation of each rotation-vector component, radians.
    pub orientation_sigma: f64,
}

impl ObservationNoise {
    /// No noise.
    pub const NONE: ObservationNoise = ObservationNoise {
        position_sigma: 0.0,
        orientation_sigma: 0.0,
    };

    /// The seed of the noise stream when one user seed drives both the training inputs and the
    /// noise (`kinedec learn --seed`, the Python package's `learn(seed=…)`): derived from it, so
    /// that the noise does not replay the training-input stream.
    pub fn stream_seed(seed: u64) -> u64 {
        seed ^ 0x9e37_79b9_7f4a_7c15
    }

    fn is_none(&self) -> bool {
        self.position_sigma == 0.0 && self.orientation_sigma == 0.0
    }
}

/// A simulated robot: moves its model within the limits and reports only the end-effector
/// pose. The same wrapper serves every [`Kinematics`] model (a URDF [`crate::SerialChain`],
/// a `kinedec_dh::DhRobot` — `kinedec_dh::SimulatedRobot` is `Simulated<DhRobot>`).
///
/// Each successful [`Robot::move_and_observe`] counts one movement; a rejected one (wrong
/// length, non-finite or out-of-limits joint) moves nothing and counts nothing. With noise,
/// the draws come from a `Xoshiro256PlusPlus` seeded by the caller, so the same seed and the
/// same sequence of movements give the same observations.
///
/// ```
/// use kinedec_chain::{ChainJoint, JointType, SerialChain, Simulated};
/// use kinedec_lie::{Se3, Vector3};
/// use kinedec_robot::Robot;
/// let joint = ChainJoint::new("j", JointType::Revolute, Se3::identity(), Vector3::z())
///     .with_limits(-0.5, 0.5);
/// let chain = SerialChain::new("one", vec![joint], Se3::from_translation(Vector3::x()))?;
/// let mut robot = Simulated::new(chain);
/// assert!(robot.move_and_observe(&[0.2]).is_ok());
/// assert!(robot.move_and_observe(&[0.7]).is_err()); // beyond the limit
/// assert_eq!(robot.movements(), 1);
/// # Ok::<(), kinedec_chain::ChainError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Simulated<M> {
    robot: M,
    limits: Vec<(f64, f64)>,
    noise: ObservationNoise,
    rng: Xoshiro256PlusPlus,
    movements: usize,
}

impl<M: Kinematics> Simulated<M> {
    /// A noise-free simulated robot.
    pub fn new(robot: M) -> Self {
        Simulated {
            limits: robot.limits(),
            robot,
            noise: ObservationNoise::NONE,
            rng: Xoshiro256PlusPlus::seed_from_u64(0),
            movements: 0,
        }
    }

    /// A simulated robot whose observations carry `noise`, drawn from a generator seeded with
    /// `seed`. Negative or non-finite standard deviations are an error.
    pub fn with_noise(robot: M, noise: ObservationNoise, seed: u64) -> Result<Self, ChainError> {
        for (name, value) in [
            ("position_sigma", noise.position_sigma),
            ("orientation_sigma", noise.orientation_sigma),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(ChainError::InvalidParameter {
                    name,
                    value,
                    reason: "a standard deviation must be finite and ≥ 0",
                });
            }
        }
        Ok(Simulated {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            noise,
            ..Simulated::new(robot)
        })
    }

    /// The model being simulated (its true kinematics).
    pub fn robot(&self) -> &M {
        &self.robot
    }

    /// The observation noise.
    pub fn noise(&self) -> ObservationNoise {
        self.noise
    }

    /// A joint vector uniform inside the limits: `lower + (upper − lower)·u`, `u ∈ [0, 1)`,
    /// one draw per joint (the stream of the models' own `random_configuration`). A joint
    /// without finite limits is an error.
    pub fn random_configuration<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
    ) -> Result<Vec<f64>, ChainError> {
        let mut q = Vec::with_capacity(self.limits.len());
        for (joint, &(lo, hi)) in self.limits.iter().enumerate() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(ChainError::Unbounded {
                    joint,
                    name: format!("joint {joint}"),
                });
            }
        }
        for &(lo, hi) in &self.limits {
            q.push(lo + (hi - lo) * rng.random::<f64>());
        }
        Ok(q)
    }

    fn observe(&mut self, pose: Se3) -> Se3 {
        if self.noise.is_none() {
            return pose;
        }
        let mut normal3 = |sigma: f64| {
            let mut v = [0.0; 3];
            for x in &mut v {
                let z: f64 = StandardNormal.sample(&mut self.rng);
                *x = sigma * z;
            }
            Vector3::from(v)
        };
        let dp = normal3(self.noise.position_sigma);
        let dw = normal3(self.noise.orientation_sigma);
        Se3::from_parts_unchecked(pose.rotation() * so3::exp(&dw), pose.translation() + dp)
    }
}

impl<M: Kinematics> Robot for Simulated<M> {
    fn dof(&self) -> usize {
        self.robot.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.limits.clone()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        check_joints(q, &self.limits)?;
        let pose = self.robot.fk_unchecked(q);
        self.movements += 1;
        Ok(self.observe(pose))
    }

    fn movements(&self) -> usize {
        self.movements
    }
}
