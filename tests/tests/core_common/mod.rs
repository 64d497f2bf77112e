//! Shared helpers of the `core_*` integration tests: random DH robots, the true sub-chain
//! functions of a decomposition (from intermediate link frames, which the core never sees), an
//! exact "learner" built from them, and a robot wrapper that records every request.
#![allow(dead_code)]

use std::sync::{Arc, Mutex};

use kinedec_core::{Blocks, CoreError, LearnerSpec, PoseModel, RawJacobian, Result, check_input};
use kinedec_dh::{Convention, DhRobot, Joint};
use kinedec_lie::{Se3, Vec12, Vector3};
use kinedec_robot::{Robot, RobotError};
use proptest::prelude::*;
use rand::{Rng, RngExt};

/// A pose function of one block's joints.
pub type PoseFn = Arc<dyn Fn(&[f64]) -> Se3 + Send + Sync>;

/// Parameters of one random joint.
#[derive(Debug, Clone)]
pub struct JointParams {
    pub prismatic: bool,
    pub a: f64,
    pub alpha: f64,
    pub d_or_theta: f64,
    pub offset: f64,
    pub lo: f64,
    pub hi: f64,
}

fn joint_strategy() -> impl Strategy<Value = JointParams> {
    (
        prop::bool::weighted(0.25),
        -0.5..0.5f64,
        -3.1..3.1f64,
        -0.4..0.4f64,
        -1.0..1.0f64,
        0.2..2.5f64,
        0.2..2.5f64,
    )
        .prop_map(|(prismatic, a, alpha, dt, offset, l, h)| JointParams {
            prismatic,
            a,
            alpha,
            d_or_theta: dt,
            offset,
            lo: if prismatic { 0.0 } else { -l },
            hi: if prismatic { 0.1 + 0.2 * h } else { h },
        })
}

/// A random rigid motion (ZXZ Euler angles, translation in a 2 m cube).
pub fn pose_strategy() -> impl Strategy<Value = Se3> {
    (
        -3.0..3.0f64,
        -3.0..3.0f64,
        -3.0..3.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
        -1.0..1.0f64,
    )
        .prop_map(|(a, b, c, x, y, z)| {
            Se3::from_rotation_z(a)
                * Se3::from_rotation_x(b)
                * Se3::from_rotation_z(c)
                * Se3::from_translation(Vector3::new(x, y, z))
        })
}

/// A random DH robot with 2..=max_n joints (standard or modified, revolute and prismatic,
/// offsets, limits, base and tool).
pub fn robot_strategy(max_n: usize) -> impl Strategy<Value = DhRobot> {
    (
        prop::collection::vec(joint_strategy(), 2..=max_n),
        prop::bool::ANY,
        pose_strategy(),
        pose_strategy(),
    )
        .prop_map(|(joints, modified, base, tool)| {
            let joints = joints
                .iter()
                .map(|p| {
                    let j = if p.prismatic {
                        Joint::prismatic(p.a, p.alpha, p.d_or_theta)
                    } else {
                        Joint::revolute(p.a, p.alpha, p.d_or_theta)
                    };
                    j.with_offset(p.offset).with_limits(p.lo, p.hi)
                })
                .collect();
            let convention = if modified {
                Convention::Modified
            } else {
                Convention::Standard
            };
            DhRobot::new("random", convention, joints, base, tool).expect("valid random robot")
        })
}

/// A random split of `n` joints into blocks, from `cuts` (one flag per gap).
pub fn split_from_flags(n: usize, cuts: &[bool]) -> Blocks {
    let mut sizes = vec![1usize];
    for i in 1..n {
        if cuts.get(i - 1).copied().unwrap_or(false) {
            sizes.push(1);
        } else if let Some(last) = sizes.last_mut() {
            *last += 1;
        }
    }
    Blocks::from_sizes(&sizes).expect("valid split")
}

/// A point inside the robot's limits from fractions in [0, 1].
pub fn inside(robot: &DhRobot, fractions: &[f64]) -> Vec<f64> {
    robot
        .limits()
        .iter()
        .zip(fractions.iter().cycle())
        .map(|(&(a, b), &f)| a + f * (b - a))
        .collect()
}

/// `Q_j(x) = F_s⁻¹ F_e`: the block's own transform from the link frames at `q` with the block
/// set to `x` (intermediate frames: only the test may look at them).
fn block_transform(robot: &DhRobot, blocks: &Blocks, j: usize, q: &[f64]) -> Se3 {
    let frames = robot.link_frames(q).expect("inside limits");
    let r = blocks.range(j);
    frames[r.start].inverse() * frames[r.end]
}

fn with_block(base: &[f64], blocks: &Blocks, j: usize, x: &[f64]) -> Vec<f64> {
    let mut q = base.to_vec();
    q[blocks.range(j)].copy_from_slice(x);
    q
}

/// The true sub-models of the forward decomposition (docs/THEORY.md §2) from the link frames:
/// `N1(x) = base·Q1(x)·S_>1(θ̃)`, `Nj(x) = S_≥j(θ̃)⁻¹·Qj(x)·S_>j(θ̃)` with
/// `S_>j = Q_{j+1}⋯Q_d·tool`. The prefix θ̂ does not appear (it cancels).
pub fn true_forward_blocks(robot: &DhRobot, blocks: &Blocks, reference: &[f64]) -> Vec<PoseFn> {
    let d = blocks.len();
    let tool = *robot.tool();
    let base = *robot.base();
    let q_ref: Vec<Se3> = (0..d)
        .map(|j| block_transform(robot, blocks, j, reference))
        .collect();
    let suffix = |j: usize| -> Se3 {
        // S_>j = Q_{j+1} ⋯ Q_d · tool
        q_ref[j + 1..].iter().fold(Se3::identity(), |a, b| a * b) * tool
    };
    (0..d)
        .map(|j| {
            let robot = robot.clone();
            let blocks = blocks.clone();
            let reference = reference.to_vec();
            let s_after = suffix(j);
            let left = if j == 0 {
                base
            } else {
                (q_ref[j] * s_after).inverse()
            };
            let f: PoseFn = Arc::new(move |x: &[f64]| {
                let q = with_block(&reference, &blocks, j, x);
                left * block_transform(&robot, &blocks, j, &q) * s_after
            });
            f
        })
        .collect()
}

/// The true sub-models of the alternative decomposition `K = M1·…·Md`:
/// `Md(x) = P_<d(θ̃)·Qd(x)·tool`, `Mj(x) = P_<j(θ̃)·Qj(x)·P_≤j(θ̃)⁻¹`, `P_<j = base·Q1⋯Q_{j−1}`.
pub fn true_alternative_blocks(robot: &DhRobot, blocks: &Blocks, reference: &[f64]) -> Vec<PoseFn> {
    let d = blocks.len();
    let tool = *robot.tool();
    let base = *robot.base();
    let q_ref: Vec<Se3> = (0..d)
        .map(|j| block_transform(robot, blocks, j, reference))
        .collect();
    let prefix = |j: usize| -> Se3 { q_ref[..j].iter().fold(base, |a, b| a * b) };
    (0..d)
        .map(|j| {
            let robot = robot.clone();
            let blocks = blocks.clone();
            let reference = reference.to_vec();
            let left = prefix(j);
            let right = if j + 1 == d {
                tool
            } else {
                prefix(j + 1).inverse()
            };
            let f: PoseFn = Arc::new(move |x: &[f64]| {
                let q = with_block(&reference, &blocks, j, x);
                left * block_transform(&robot, &blocks, j, &q) * right
            });
            f
        })
        .collect()
}

/// A model that predicts a given pose function exactly, plus an optional smooth non-rigid warp
/// of the raw output (so projections matter); Jacobian by central differences.
pub struct FnModel {
    pub f: PoseFn,
    pub k: usize,
    pub warp: f64,
}

impl std::fmt::Debug for FnModel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "FnModel(k = {}, warp = {})", self.k, self.warp)
    }
}

impl FnModel {
    fn raw(&self, q: &[f64]) -> Vec12 {
        let mut v = (self.f)(q).to_vec12();
        if self.warp != 0.0 {
            let s: f64 = q.iter().sum();
            for (i, x) in v.iter_mut().enumerate() {
                *x += self.warp * (s + i as f64).sin();
            }
        }
        v
    }
}

impl PoseModel for FnModel {
    fn dof(&self) -> usize {
        self.k
    }
    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.k)?;
        Ok(self.raw(q))
    }
    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.k)?;
        let h = 1e-5;
        let mut jacobian = vec![0.0; 12 * self.k];
        for c in 0..self.k {
            let mut a = q.to_vec();
            let mut b = q.to_vec();
            a[c] += h;
            b[c] -= h;
            let (va, vb) = (self.raw(&a), self.raw(&b));
            for r in 0..12 {
                jacobian[r * self.k + c] = (va[r] - vb[r]) / (2.0 * h);
            }
        }
        RawJacobian::from_row_major(self.raw(q), &jacobian)
    }
}

/// What a spying learner received in `fit`.
#[derive(Debug, Default, Clone)]
pub struct FitLog {
    /// Per fit call: (number of inputs, input length, max |target − truth|, max rotation
    /// orthonormality error of the targets).
    pub calls: Vec<(usize, usize, f64, f64)>,
}

/// The "exact learner": asks for `count` random inputs, checks in `fit` that every target
/// equals the true sub-model (to `tol`) and is a rigid pose, and returns a model predicting the
/// true sub-model. It is handed one pose function per block (by block index in `blocks`).
pub struct ExactSpec {
    pub truths: Vec<PoseFn>,
    pub block_sizes: Vec<usize>,
    pub count: usize,
    pub tol: f64,
    pub log: Arc<Mutex<FitLog>>,
    /// Which block the next `fit` call is for (the spec is shared by all blocks, so it
    /// recognises the block by its input length and the order of calls).
    pub order: Vec<usize>,
    pub next: Mutex<usize>,
}

impl ExactSpec {
    pub fn new(truths: Vec<PoseFn>, blocks: &Blocks, order: Vec<usize>) -> Self {
        Self {
            truths,
            block_sizes: blocks.sizes().to_vec(),
            count: 6,
            tol: 1e-9,
            log: Arc::default(),
            order,
            next: Mutex::new(0),
        }
    }
}

impl LearnerSpec for ExactSpec {
    type Model = FnModel;

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        Ok((0..self.count)
            .map(|_| {
                ranges
                    .iter()
                    .map(|&(a, b)| rng.random_range(a..=b))
                    .collect()
            })
            .collect())
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> Result<FnModel> {
        let mut next = self.next.lock().expect("lock");
        let j = self.order[*next];
        *next += 1;
        assert_eq!(ranges.len(), self.block_sizes[j]);
        let f = self.truths[j].clone();
        let mut worst = 0.0f64;
        let mut ortho = 0.0f64;
        for (x, t) in inputs.iter().zip(targets) {
            assert_eq!(
                x.len(),
                self.block_sizes[j],
                "inputs are the block's joints only"
            );
            let truth = f(x).to_vec12();
            for (a, b) in truth.iter().zip(t) {
                worst = worst.max((a - b).abs());
            }
            let pose = Se3::try_from_vec12(t);
            ortho = ortho.max(if pose.is_ok() { 0.0 } else { 1.0 });
        }
        self.log
            .lock()
            .expect("lock")
            .calls
            .push((inputs.len(), ranges.len(), worst, ortho));
        if worst > self.tol {
            return Err(CoreError::InvalidParameter(format!(
                "block {j}: a target differs from the true sub-model by {worst:e}"
            )));
        }
        Ok(FnModel {
            f,
            k: ranges.len(),
            warp: 0.0,
        })
    }
}

/// A robot wrapper that records every request and refuses movements outside the limits it
/// reports (so the core can only ever move and observe the end effector, within limits).
pub struct StrictRobot<R> {
    pub inner: R,
    pub moves: Vec<Vec<f64>>,
    pub refused: usize,
}

impl<R: Robot> StrictRobot<R> {
    pub fn new(inner: R) -> Self {
        Self {
            inner,
            moves: Vec::new(),
            refused: 0,
        }
    }
}

impl<R: Robot> Robot for StrictRobot<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }
    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }
    fn move_and_observe(&mut self, q: &[f64]) -> std::result::Result<Se3, RobotError> {
        if let Err(e) = kinedec_robot::check_joints(q, &self.inner.limits()) {
            self.refused += 1;
            return Err(e);
        }
        self.moves.push(q.to_vec());
        self.inner.move_and_observe(q)
    }
    fn movements(&self) -> usize {
        self.inner.movements()
    }
}

/// Max entry-wise difference of two 12-vectors.
pub fn max_diff(a: &Vec12, b: &Vec12) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}
