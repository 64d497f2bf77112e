//! Inverse kinematics on a composed model (docs/THEORY.md §3): damped least squares / Levenberg–Marquardt
//! within the joint ranges, multi-start from a seeded RNG.

use kinedec_lie::Se3;
use nalgebra::{DMatrix, DVector};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::blocks::check_inside;
use crate::learn::uniform_in;
use crate::model::PoseModel;
use crate::{CoreError, Decomposed, Result};

/// What the IK matches.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum IkMode {
    /// Position only (3 equations).
    Position,
    /// Position and orientation (6 equations, weighted).
    #[default]
    Pose,
}

/// Options of [`solve_ik`]. Build with [`IkOptions::new`] and set fields.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct IkOptions {
    /// Position only or full pose.
    pub mode: IkMode,
    /// Weight of the position residual (per metre).
    pub position_weight: f64,
    /// Weight of the orientation residual (per radian).
    pub orientation_weight: f64,
    /// Iterations (Jacobian evaluations) per start.
    pub max_iterations: usize,
    /// Converged when the position residual is at most this (m)…
    pub position_tolerance: f64,
    /// …and (full pose) the orientation residual at most this (rad).
    pub orientation_tolerance: f64,
    /// Number of starts: the first at `initial` (or the middle of the ranges), the others
    /// uniformly random.
    pub starts: usize,
    /// The first start (default: the middle of the model's ranges).
    pub initial: Option<Vec<f64>>,
    /// Initial Levenberg–Marquardt damping.
    pub damping: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            mode: IkMode::Pose,
            position_weight: 1.0,
            orientation_weight: 0.1,
            max_iterations: 200,
            position_tolerance: 1e-7,
            orientation_tolerance: 1e-6,
            starts: 8,
            initial: None,
            damping: 1e-3,
        }
    }
}

impl IkOptions {
    /// The defaults: full pose, orientation weighted 0.1 m/rad, 8 starts.
    pub fn new() -> Self {
        Self::default()
    }
    /// Position-only IK.
    pub fn position_only(mut self) -> Self {
        self.mode = IkMode::Position;
        self
    }
}

/// The result of [`solve_ik`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IkSolution {
    /// The joint vector (inside the model's ranges).
    pub joints: Vec<f64>,
    /// `‖t_model(joints) − t_target‖` (m): the residual on the *model*.
    pub position_residual: f64,
    /// Geodesic angle between model and target orientation (rad).
    pub orientation_residual: f64,
    /// Iterations over all starts.
    pub iterations: usize,
    /// Whether the tolerances were met.
    pub converged: bool,
    /// Starts tried.
    pub starts: usize,
}

struct Residual {
    r: DVector<f64>,
    cost: f64,
    pos: f64,
    rot: f64,
}

fn residual(pose: &Se3, target: &Se3, o: &IkOptions) -> Residual {
    let ep = target.translation() - pose.translation();
    let eo = kinedec_lie::so3::log(&(target.rotation() * pose.rotation().transpose()));
    let r = match o.mode {
        IkMode::Position => DVector::from_column_slice(&[ep.x, ep.y, ep.z]) * o.position_weight,
        IkMode::Pose => DVector::from_column_slice(&[
            eo.x * o.orientation_weight,
            eo.y * o.orientation_weight,
            eo.z * o.orientation_weight,
            ep.x * o.position_weight,
            ep.y * o.position_weight,
            ep.z * o.position_weight,
        ]),
    };
    Residual {
        cost: r.norm_squared(),
        r,
        pos: ep.norm(),
        rot: pose.rotation_angle(target),
    }
}

fn converged(res: &Residual, o: &IkOptions) -> bool {
    res.pos <= o.position_tolerance
        && (o.mode == IkMode::Position || res.rot <= o.orientation_tolerance)
}

fn clamp(q: &mut [f64], ranges: &[(f64, f64)]) {
    for (v, &(a, b)) in q.iter_mut().zip(ranges) {
        *v = v.clamp(a, b);
    }
}

/// One Levenberg–Marquardt run from `q0`; returns (q, residual, iterations).
fn solve_from<M: PoseModel>(
    model: &Decomposed<M>,
    target: &Se3,
    o: &IkOptions,
    mut q: Vec<f64>,
) -> Result<(Vec<f64>, Residual, usize)> {
    let n = model.dof();
    let ranges = model.ranges();
    clamp(&mut q, ranges);
    let mut lambda = o.damping;
    let mut jac = model.jacobian(&q)?;
    let mut res = residual(&jac.pose, target, o);
    let mut iterations = 0;
    while iterations < o.max_iterations && !converged(&res, o) {
        iterations += 1;
        let rows = res.r.len();
        let j = DMatrix::from_fn(rows, n, |r, c| {
            let (row, w) = match o.mode {
                IkMode::Position => (3 + r, o.position_weight),
                IkMode::Pose if r < 3 => (r, o.orientation_weight),
                IkMode::Pose => (r, o.position_weight),
            };
            jac.get(row, c) * w
        });
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &res.r;
        let mut improved = false;
        while lambda < 1e10 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += lambda * (jtj[(i, i)] + 1e-9);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 4.0;
                continue;
            };
            let step = chol.solve(&g);
            let mut q_new: Vec<f64> = q.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            clamp(&mut q_new, ranges);
            let pose = model.predict(&q_new)?;
            let r_new = residual(&pose, target, o);
            if r_new.cost < res.cost {
                let moved = q_new
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                q = q_new;
                res = r_new;
                lambda = (lambda / 3.0).max(1e-12);
                improved = moved > 1e-15;
                break;
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
        jac = model.jacobian(&q)?;
    }
    Ok((q, res, iterations))
}

/// Solves `N(θ) = target` on the composed model (docs/THEORY.md §3, eq. 10) by Levenberg–Marquardt with
/// joints clamped to the model's ranges, from up to `options.starts` starting points (the first
/// at `options.initial` or the middle of the ranges, the others random from `rng`), stopping at
/// the first converged start. Returns the best solution found with its *model* residuals.
pub fn solve_ik<M: PoseModel>(
    model: &Decomposed<M>,
    target: &Se3,
    options: &IkOptions,
    rng: &mut dyn Rng,
) -> Result<IkSolution> {
    for (name, v) in [
        ("position_weight", options.position_weight),
        ("orientation_weight", options.orientation_weight),
        ("damping", options.damping),
        ("position_tolerance", options.position_tolerance),
        ("orientation_tolerance", options.orientation_tolerance),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(CoreError::InvalidParameter(format!(
                "IK option {name} = {v} must be finite and ≥ 0"
            )));
        }
    }
    if options.position_weight == 0.0 {
        return Err(CoreError::InvalidParameter(
            "IK option position_weight must be > 0".into(),
        ));
    }
    let starts = options.starts.max(1);
    let first = match &options.initial {
        Some(q) => {
            check_inside("IK initial guess", q, model.ranges())?;
            q.clone()
        }
        None => crate::blocks::middle(model.ranges()),
    };
    let mut best: Option<(Vec<f64>, Residual)> = None;
    let mut iterations = 0;
    let mut tried = 0;
    for s in 0..starts {
        let q0 = if s == 0 {
            first.clone()
        } else {
            uniform_in(model.ranges(), rng)
        };
        let (q, res, it) = solve_from(model, target, options, q0)?;
        iterations += it;
        tried += 1;
        let done = converged(&res, options);
        if best.as_ref().is_none_or(|(_, b)| res.cost < b.cost) {
            best = Some((q, res));
        }
        if done {
            break;
        }
    }
    let Some((joints, res)) = best else {
        return Err(CoreError::InvalidParameter("IK made no start".into()));
    };
    Ok(IkSolution {
        converged: converged(&res, options),
        joints,
        position_residual: res.pos,
        orientation_residual: res.rot,
        iterations,
        starts: tried,
    })
}
