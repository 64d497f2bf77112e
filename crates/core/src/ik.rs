//! Inverse kinematics on a composed model (docs/THEORY.md §3): damped least squares / Levenberg–Marquardt
//! within the joint ranges, multi-start from a seeded RNG.

use kinedec_lie::Se3;
use nalgebra::{DMatrix, DVector, Matrix6xX};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::blocks::check_inside;
use crate::learn::uniform_in;
use crate::model::PoseModel;
use crate::{CoreError, Decomposed, JacobianWorkspace, PoseJacobian, Result};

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

impl IkMode {
    /// Rows of the residual: 3 (position) or 6 (orientation, then position).
    fn rows(self) -> usize {
        match self {
            IkMode::Position => 3,
            IkMode::Pose => 6,
        }
    }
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
    /// The weighted residual, `rows` entries (3 or 6) used.
    r: [f64; 6],
    rows: usize,
    cost: f64,
    pos: f64,
    rot: f64,
}

fn residual(pose: &Se3, target: &Se3, o: &IkOptions) -> Residual {
    let ep = target.translation() - pose.translation();
    let eo = kinedec_lie::so3::log(&(target.rotation() * pose.rotation().transpose()));
    let r = match o.mode {
        IkMode::Position => {
            let w = o.position_weight;
            [ep.x * w, ep.y * w, ep.z * w, 0.0, 0.0, 0.0]
        }
        IkMode::Pose => [
            eo.x * o.orientation_weight,
            eo.y * o.orientation_weight,
            eo.z * o.orientation_weight,
            ep.x * o.position_weight,
            ep.y * o.position_weight,
            ep.z * o.position_weight,
        ],
    };
    let rows = o.mode.rows();
    Residual {
        cost: r[..rows].iter().map(|v| v * v).sum(),
        r,
        rows,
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

/// The buffers of one IK solve, sized once for `n` joints and `rows` residual rows and reused
/// by every iteration and start: the iterations allocate nothing.
struct Scratch {
    jac_ws: JacobianWorkspace,
    jac: PoseJacobian,
    /// The weighted Jacobian (`rows × n`), its transpose, `JᵀJ`, `Jᵀr`, the residual.
    j: DMatrix<f64>,
    jt: DMatrix<f64>,
    jtj: DMatrix<f64>,
    g: DVector<f64>,
    r: DVector<f64>,
    /// The damped matrix (factored in place), the step, the free joints, the trial point.
    a: DMatrix<f64>,
    step: DVector<f64>,
    free: Vec<bool>,
    q_new: Vec<f64>,
}

impl Scratch {
    fn new(n: usize, rows: usize) -> Self {
        Self {
            jac_ws: JacobianWorkspace::new(),
            jac: PoseJacobian {
                pose: Se3::identity(),
                jacobian: Matrix6xX::zeros(n),
            },
            j: DMatrix::zeros(rows, n),
            jt: DMatrix::zeros(n, rows),
            jtj: DMatrix::zeros(n, n),
            g: DVector::zeros(n),
            r: DVector::zeros(rows),
            a: DMatrix::zeros(n, n),
            step: DVector::zeros(n),
            free: vec![true; n],
            q_new: vec![0.0; n],
        }
    }
}

/// The damped Gauss–Newton step `(JᵀJ + λ·(diag JᵀJ + 10⁻⁹)) δ = Jᵀr` over the joints marked
/// `free` (the others get `δ = 0`) into `step`; `false` when the damped matrix is not positive
/// definite. The held joints' rows and columns are replaced by those of the identity and their
/// right-hand side by 0, which gives the free joints exactly the reduced system's solution
/// (the Cholesky factor's free entries only gain exact zeros) without resizing anything. `a`
/// is scratch of `jtj`'s size.
fn damped_step(
    jtj: &DMatrix<f64>,
    g: &DVector<f64>,
    lambda: f64,
    free: &[bool],
    a: &mut DMatrix<f64>,
    step: &mut DVector<f64>,
) -> bool {
    let n = free.len();
    if a.shape() != (n, n) {
        *a = DMatrix::zeros(n, n);
    }
    for c in 0..n {
        for r in 0..n {
            a[(r, c)] = if free[r] && free[c] {
                jtj[(r, c)]
            } else if r == c {
                1.0
            } else {
                0.0
            };
        }
        if free[c] {
            a[(c, c)] += lambda * (jtj[(c, c)] + 1e-9);
        }
        step[c] = if free[c] { g[c] } else { 0.0 };
    }
    let factored = std::mem::replace(a, DMatrix::zeros(0, 0));
    let Some(chol) = factored.cholesky() else {
        return false;
    };
    chol.solve_mut(step);
    *a = chol.unpack();
    true
}

/// The step at `q` with the joints that sit on a bound and would leave it held there: a
/// joint is held when it is at a bound and the step pushes it outwards, and the step is solved
/// again without it until no free joint at a bound pushes outwards (an active set). Clamping
/// the full step instead would keep the other joints' components computed as if the held
/// joint moved, which is no descent direction and stalls the solve at the limits. The step
/// goes to `step`; `false` when a damped matrix is not positive definite.
#[allow(clippy::too_many_arguments)]
fn bounded_step(
    jtj: &DMatrix<f64>,
    g: &DVector<f64>,
    lambda: f64,
    q: &[f64],
    ranges: &[(f64, f64)],
    free: &mut [bool],
    a: &mut DMatrix<f64>,
    step: &mut DVector<f64>,
) -> bool {
    free.fill(true);
    loop {
        if !damped_step(jtj, g, lambda, free, a, step) {
            return false;
        }
        let mut held = false;
        for (i, &(lo, hi)) in ranges.iter().enumerate() {
            if free[i] && ((q[i] <= lo && step[i] < 0.0) || (q[i] >= hi && step[i] > 0.0)) {
                free[i] = false;
                held = true;
            }
        }
        if !held {
            return true;
        }
        if !free.contains(&true) {
            step.fill(0.0);
            return true;
        }
    }
}

/// One Levenberg–Marquardt run from `q0` inside the ranges (steps by [`bounded_step`], then
/// clamped); returns (q, residual, iterations).
fn solve_from<M: PoseModel>(
    model: &Decomposed<M>,
    target: &Se3,
    o: &IkOptions,
    mut q: Vec<f64>,
    sc: &mut Scratch,
) -> Result<(Vec<f64>, Residual, usize)> {
    let n = model.dof();
    let ranges = model.ranges();
    clamp(&mut q, ranges);
    let mut lambda = o.damping;
    model.jacobian_with(&mut sc.jac_ws, &q, &mut sc.jac)?;
    let mut res = residual(&sc.jac.pose, target, o);
    let mut iterations = 0;
    while iterations < o.max_iterations && !converged(&res, o) {
        iterations += 1;
        let rows = res.rows;
        for c in 0..n {
            for r in 0..rows {
                let (row, w) = match o.mode {
                    IkMode::Position => (3 + r, o.position_weight),
                    IkMode::Pose if r < 3 => (r, o.orientation_weight),
                    IkMode::Pose => (r, o.position_weight),
                };
                sc.j[(r, c)] = sc.jac.get(row, c) * w;
            }
        }
        for (dst, &v) in sc.r.iter_mut().zip(&res.r[..rows]) {
            *dst = v;
        }
        sc.j.transpose_to(&mut sc.jt);
        sc.jtj.gemm(1.0, &sc.jt, &sc.j, 0.0);
        sc.g.gemm(1.0, &sc.jt, &sc.r, 0.0);
        let mut improved = false;
        while lambda < 1e10 {
            if !bounded_step(
                &sc.jtj,
                &sc.g,
                lambda,
                &q,
                ranges,
                &mut sc.free,
                &mut sc.a,
                &mut sc.step,
            ) {
                lambda *= 4.0;
                continue;
            }
            for ((dst, a), b) in sc.q_new.iter_mut().zip(&q).zip(sc.step.iter()) {
                *dst = a + b;
            }
            clamp(&mut sc.q_new, ranges);
            let pose = model.predict(&sc.q_new)?;
            let r_new = residual(&pose, target, o);
            if r_new.cost < res.cost {
                let moved = sc
                    .q_new
                    .iter()
                    .zip(&q)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max);
                q.copy_from_slice(&sc.q_new);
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
        model.jacobian_with(&mut sc.jac_ws, &q, &mut sc.jac)?;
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
    let mut scratch = Scratch::new(model.dof(), options.mode.rows());
    let mut best: Option<(Vec<f64>, Residual)> = None;
    let mut iterations = 0;
    let mut tried = 0;
    for s in 0..starts {
        let q0 = if s == 0 {
            first.clone()
        } else {
            uniform_in(model.ranges(), rng)
        };
        let (q, res, it) = solve_from(model, target, options, q0, &mut scratch)?;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{DecomposedParts, DecompositionKind, OutputProjection, RawJacobian};
    use kinedec_lie::Vec12;
    use nalgebra::{Matrix3, Vector3};
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;
    use std::f64::consts::FRAC_PI_2;

    /// One exact revolute joint: `N(q) = Rz(q)·link`.
    #[derive(Debug, Clone)]
    struct Joint {
        link: Se3,
    }

    impl PoseModel for Joint {
        fn dof(&self) -> usize {
            1
        }
        fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
            Ok((Se3::from_rotation_z(q[0]) * self.link).to_vec12())
        }
        fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
            let (s, c) = q[0].sin_cos();
            let d_rz = Matrix3::new(-s, -c, 0.0, c, -s, 0.0, 0.0, 0.0, 0.0);
            let d = kinedec_lie::vec12_from_parts(
                &(d_rz * self.link.rotation()),
                &(d_rz * self.link.translation()),
            );
            RawJacobian::from_row_major(self.predict_raw(q)?, &d)
        }
    }

    /// A generic 6R arm (links with offsets and twists), each joint within `±limit`.
    fn arm(limit: f64) -> Decomposed<Joint> {
        let links = [
            (0.0, 0.30, FRAC_PI_2),
            (0.40, 0.0, 0.0),
            (0.35, 0.05, FRAC_PI_2),
            (0.0, 0.30, -FRAC_PI_2),
            (0.0, 0.0, FRAC_PI_2),
            (0.05, 0.10, 0.3),
        ];
        let models = links
            .iter()
            .map(|&(x, z, alpha)| Joint {
                link: Se3::from_translation(Vector3::new(x, 0.0, z)) * Se3::from_rotation_x(alpha),
            })
            .collect();
        Decomposed::from_parts(DecomposedParts {
            blocks: crate::Blocks::from_sizes(&[1; 6]).expect("blocks"),
            ranges: vec![(-limit, limit); 6],
            reference: vec![0.0; 6],
            prefix: vec![0.0; 6],
            projection: OutputProjection::GramSchmidt,
            decomposition: DecompositionKind::Forward,
            models,
            samples: 0,
        })
        .expect("model")
    }

    fn rng(seed: u64) -> Xoshiro256PlusPlus {
        Xoshiro256PlusPlus::seed_from_u64(seed)
    }

    /// Solves the pose of `q` and checks convergence, limits and the pose reached.
    fn check_solves(model: &Decomposed<Joint>, q: &[f64], options: &IkOptions, seed: u64) {
        let target = model.predict(q).expect("pose");
        let s = solve_ik(model, &target, options, &mut rng(seed)).expect("solves");
        assert!(s.converged, "target at {q:?}: {s:?}");
        for (v, &(lo, hi)) in s.joints.iter().zip(model.ranges()) {
            assert!((lo..=hi).contains(v), "joint {v} outside [{lo}, {hi}]");
        }
        let reached = model.predict(&s.joints).expect("pose");
        assert!(reached.translation_distance(&target) < 1e-7, "{s:?}");
        assert!(reached.rotation_angle(&target) < 1e-6, "{s:?}");
        assert!(s.iterations <= options.max_iterations * s.starts);
    }

    #[test]
    fn reachable_targets_inside_the_ranges_are_solved_within_tolerance() {
        let model = arm(1.2);
        let mut r = rng(11);
        for i in 0..60 {
            let q: Vec<f64> = (0..6).map(|_| r.random_range(-1.2..=1.2)).collect();
            check_solves(&model, &q, &IkOptions::new(), i);
        }
    }

    #[test]
    fn targets_with_joints_on_their_limits_are_reached_by_holding_them_there() {
        // Every target has two or three joints exactly on a bound: the only nearby solution
        // lies on the box's face, where a clamped full step is no descent direction. (On 200
        // such targets the active set cuts the unsolved ones from 7 to 2 with 8 starts and
        // from 4 to 0 with 16, and the time five-fold.)
        let model = arm(1.0);
        let mut r = rng(5);
        let mut options = IkOptions::new();
        options.starts = 16;
        for i in 0..40 {
            let mut q: Vec<f64> = (0..6).map(|_| r.random_range(-1.0..=1.0)).collect();
            for k in 0..(2 + i % 2) {
                let j = (i + 2 * k) % 6;
                q[j] = if (i + k) % 2 == 0 { 1.0 } else { -1.0 };
            }
            check_solves(&model, &q, &options, i as u64);
        }
    }

    #[test]
    fn position_only_ik_ignores_orientation_and_unreachable_targets_do_not_converge() {
        let model = arm(1.2);
        let target = model
            .predict(&[0.3, -0.2, 0.5, 0.1, -0.4, 0.2])
            .expect("pose");
        let moved = Se3::from_translation(*target.translation());
        let s = solve_ik(
            &model,
            &moved,
            &IkOptions::new().position_only(),
            &mut rng(1),
        )
        .expect("solves");
        assert!(s.converged && s.position_residual < 1e-7, "{s:?}");
        // Two metres away: out of reach, every start is tried and the residual stays large.
        let far = Se3::from_translation(Vector3::new(2.0, 0.0, 0.0));
        let s = solve_ik(&model, &far, &IkOptions::new(), &mut rng(2)).expect("runs");
        assert!(
            !s.converged && s.starts == 8 && s.position_residual > 1.0,
            "{s:?}"
        );
    }

    #[test]
    fn the_bounded_step_holds_only_joints_pushing_out_of_their_range() {
        // J = identity on 3 joints: the step is the residual (damped); joint 1 sits on its
        // upper bound and is pushed up, joint 2 sits on its lower bound and is pulled up.
        let jtj = DMatrix::identity(3, 3);
        let g = DVector::from_column_slice(&[0.5, 0.5, -0.25]);
        let ranges = [(-1.0, 1.0); 3];
        let (mut free, mut a, mut step) = ([true; 3], DMatrix::zeros(3, 3), DVector::zeros(3));
        let mut solve = |q: &[f64], step: &mut DVector<f64>| {
            bounded_step(&jtj, &g, 0.0, q, &ranges, &mut free, &mut a, step)
        };
        assert!(solve(&[1.0, -1.0, 0.0], &mut step));
        assert!((step[0]).abs() < 1e-12, "{step}");
        assert!(
            (step[1] - 0.5).abs() < 1e-6 && (step[2] + 0.25).abs() < 1e-6,
            "{step}"
        );
        // All joints held: no step, not an error.
        assert!(solve(&[1.0, 1.0, -1.0], &mut step));
        assert_eq!(step.norm(), 0.0);
    }

    #[test]
    fn bad_options_are_refused_naming_the_option() {
        let model = arm(1.0);
        let mut o = IkOptions::new();
        o.damping = f64::NAN;
        let err = solve_ik(&model, &Se3::identity(), &o, &mut rng(0)).expect_err("NaN");
        assert!(err.to_string().contains("damping"), "{err}");
        let mut o = IkOptions::new();
        o.initial = Some(vec![2.0; 6]);
        assert!(solve_ik(&model, &Se3::identity(), &o, &mut rng(0)).is_err());
    }
}
