//! [`calibrate_points`]: calibration from measured **positions** of one or more reflectors on
//! the last link, in the frame of a tracker that may stand metres away from the robot.
//!
//! # Model
//!
//! Reflector `k` of sample `s` is predicted at `y_sk = T · K(q_s′) · p_k`: `T` the tracker ←
//! base transform, `K` the chain (base to tool), `p_k` the reflector's offset in the tool
//! frame, and `q′ = q + c ⊙ τ(q)` the commanded joints deflected by the optional gravity term
//! ([`GravityTerm`], `crate::gravity`). The fitted parameters are
//!
//! - always the tracker transform (left perturbation, `T ← exp(η) · T`, 6) and every reflector's
//!   offset (3 each): with [`PointFit::Frames`] that is all, the nominal model with its frames
//!   placed;
//! - with [`PointFit::Geometry`] also the right perturbation of every joint origin and of the
//!   tip, as [`crate::calibrate`] has them (`6·(n + 1)`);
//! - with a gravity term one compliance per chosen joint.
//!
//! The set is redundant (the first origin against `T`, the tip against the offsets) and the
//! iteration removes what the data cannot determine by its truncated SVD. With a single
//! reflector the rotation of the last link about the reflector is not observable at all: the
//! calibrated chain's tip orientation is **not identified**, only positions are
//! ([`PointCalibReport::orientation_identified`] is `false`). Two reflectors leave the rotation
//! about the line through them; three or more not on a line determine it.
//!
//! # Residual, weights and Jacobian
//!
//! The residual is `(ŷ_sk − y_sk) / σ_sk` per axis with the given standard deviations (1 without
//! them, metres). Its Jacobian is analytic: a left perturbation of `T` moves a point by
//! `[−[ŷ]× | I] η`; a right perturbation of origin `i` by `R_A [−[z]× | I] ξ` with `z = B_i · p`
//! the point in the frame after the origin and `R_A` the rotation before it; an offset by
//! `R_{T·K}`; a compliance `c_j` by `τ_j` times the joint's own motion (a right perturbation of
//! origin `j` along its axis screw).
//!
//! # Start
//!
//! The tracker transform and the offsets start at their closed-form best fit to the nominal
//! model (`crate::align`: Kabsch alternated with the offsets' linear solve), so the tracker's
//! distance and turn do not matter; origins and compliances start at the nominal chain.

use kinedec_chain::SerialChain;
use kinedec_lie::{Se3, Vector3, so3};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix3x6};
use serde::{Deserialize, Serialize};

use crate::CalibError;
use crate::align::align_with_probes;
use crate::gravity::{GravityCompliance, GravityTerm};
use crate::lm::{CalibOptions, Problem, solve};
use crate::pose::{apply, pose_and_suffixes};

/// What a position calibration fits besides the frames.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointFit {
    /// Only the tracker ← base transform and the reflector offsets: the nominal model placed.
    Frames,
    /// The frames and every joint origin and the tip (the geometric calibration).
    Geometry,
}

/// Settings of [`calibrate_points`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointCalibOptions {
    /// What is fitted besides the frames.
    pub fit: PointFit,
    /// An optional gravity-compliance term.
    #[serde(default)]
    pub gravity: Option<GravityTerm>,
    /// The Levenberg–Marquardt settings (`orientation_weight` unused).
    #[serde(default)]
    pub lm: CalibOptions,
    /// Most alternations of the closed-form start.
    #[serde(default = "default_align_iterations")]
    pub align_iterations: usize,
}

fn default_align_iterations() -> usize {
    200
}

impl PointCalibOptions {
    /// A fit of `fit`, no gravity term, default iteration settings.
    pub fn new(fit: PointFit) -> Self {
        PointCalibOptions {
            fit,
            gravity: None,
            lm: CalibOptions::default(),
            align_iterations: default_align_iterations(),
        }
    }
}

/// Measured reflector positions: `points[s][k]` is reflector `k` at joints `joints[s]`, in the
/// tracker frame, metres; optional standard deviations of the same shape, metres per axis.
#[derive(Debug, Clone, Copy)]
pub struct PointObservations<'a> {
    /// Commanded joint vectors.
    pub joints: &'a [Vec<f64>],
    /// Measured positions, the same number of reflectors in every sample.
    pub points: &'a [Vec<Vector3<f64>>],
    /// Standard deviations per axis (weights `1/σ`), or `None` for equal weights.
    pub sigmas: Option<&'a [Vec<Vector3<f64>>]>,
}

/// How a position calibration went.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointCalibReport {
    /// Samples used.
    pub observations: usize,
    /// Reflectors per sample.
    pub reflectors: usize,
    /// Parameters of the (redundant) model.
    pub parameters: usize,
    /// Identifiable directions: the rank of the last Jacobian.
    pub identifiable: usize,
    /// Jacobian evaluations.
    pub iterations: usize,
    /// Whether the step or the cost stopped changing before the iteration limit.
    pub converged: bool,
    /// Root mean square distance after the closed-form start, metres.
    pub rms_start: f64,
    /// Root mean square distance at the end (unweighted), metres.
    pub rms_position: f64,
    /// Whether the data determine the last link's orientation (three reflectors not on a
    /// line: the orientation of the body they span); with fewer the model's orientation is not
    /// a learned quantity. The tool frame's orientation relative to fitted reflector offsets
    /// is a choice of coordinates, never measured.
    pub orientation_identified: bool,
}

/// A chain calibrated from positions, with its frames and optional gravity term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointCalibration {
    /// The calibrated chain (the nominal one with corrected origins and tip when fitted).
    pub chain: SerialChain,
    /// Tracker ← chain world (base) transform.
    pub tracker: Se3,
    /// Reflector offsets in the chain's tool frame, metres.
    pub probes: Vec<[f64; 3]>,
    /// The fitted gravity-compliance term, if asked for.
    pub gravity: Option<GravityCompliance>,
    /// How it went.
    pub report: PointCalibReport,
}

impl PointCalibration {
    /// The joints the chain moves to for commanded `q` (the gravity deflection added).
    pub fn actual_joints(&self, q: &[f64]) -> Result<Vec<f64>, CalibError> {
        self.chain.check_joint_vector(q)?;
        match &self.gravity {
            Some(g) => g.actual_joints(q),
            None => Ok(q.to_vec()),
        }
    }

    /// The tool frame in the tracker frame at commanded `q` (its orientation is only a learned
    /// quantity when [`PointCalibReport::orientation_identified`]).
    pub fn tool_pose(&self, q: &[f64]) -> Result<Se3, CalibError> {
        let qa = self.actual_joints(q)?;
        Ok(self.tracker * self.chain.fk(&qa)?)
    }

    /// Reflector `reflector`'s predicted position in the tracker frame at commanded `q`.
    pub fn position(&self, q: &[f64], reflector: usize) -> Result<Vector3<f64>, CalibError> {
        let p = self
            .probes
            .get(reflector)
            .ok_or_else(|| CalibError::WrongLength {
                what: format!("reflector index {reflector}"),
                got: reflector,
                expected: self.probes.len(),
            })?;
        Ok(self.tool_pose(q)?.transform_point(&Vector3::from(*p)))
    }
}

/// Checks pairs, shapes and finiteness; returns the number of reflectors.
fn check_data(chain: &SerialChain, data: &PointObservations<'_>) -> Result<usize, CalibError> {
    let joints = data.joints;
    if joints.is_empty() {
        return Err(CalibError::NoObservations);
    }
    let reflectors = data.points[..].first().map_or(0, Vec::len);
    if reflectors == 0 {
        return Err(CalibError::WrongLength {
            what: "points of observation 0".into(),
            got: 0,
            expected: 1,
        });
    }
    let lists = [("points", Some(data.points)), ("sigmas", data.sigmas)];
    for (name, list) in lists {
        let Some(list) = list else { continue };
        if list.len() != joints.len() {
            return Err(CalibError::WrongLength {
                what: name.into(),
                got: list.len(),
                expected: joints.len(),
            });
        }
        for (s, ps) in list.iter().enumerate() {
            if ps.len() != reflectors {
                return Err(CalibError::WrongLength {
                    what: format!("{name} of observation {s}"),
                    got: ps.len(),
                    expected: reflectors,
                });
            }
            for p in ps {
                if let Some(&v) = p.iter().find(|v| !v.is_finite()) {
                    return Err(CalibError::NonFinite {
                        what: format!("{name} of observation {s}"),
                        value: v,
                    });
                }
                if name == "sigmas"
                    && let Some(&v) = p.iter().find(|&&v| v <= 0.0)
                {
                    return Err(CalibError::InvalidOption {
                        name: "sigmas",
                        value: v,
                        reason: "a standard deviation must be > 0",
                    });
                }
            }
        }
    }
    for (s, q) in joints.iter().enumerate() {
        if q.len() != chain.dof() {
            return Err(CalibError::WrongLength {
                what: format!("joint vector of observation {s}"),
                got: q.len(),
                expected: chain.dof(),
            });
        }
        if let Some((j, &v)) = q.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(CalibError::NonFinite {
                what: format!("joint {} of observation {s}", j + 1),
                value: v,
            });
        }
    }
    Ok(reflectors)
}

/// The current estimate.
#[derive(Debug, Clone)]
struct State {
    chain: SerialChain,
    tracker: Se3,
    probes: Vec<Vector3<f64>>,
    compliance: Vec<f64>,
}

struct PointProblem<'a> {
    data: PointObservations<'a>,
    reflectors: usize,
    geometry: bool,
    /// Gravity torques per sample at the chosen joints (evaluated once: they depend on the
    /// commanded joints and the nominal chain only).
    torques: Vec<Vec<f64>>,
    /// The chosen joints of the gravity term.
    gravity_joints: Vec<usize>,
}

impl PointProblem<'_> {
    fn groups(&self, s: &State) -> usize {
        s.chain.dof() + 1
    }

    fn offsets(&self, s: &State) -> (usize, usize, usize) {
        let geometry = if self.geometry { 6 * self.groups(s) } else { 0 };
        let probes = 6 + geometry;
        let gravity = probes + 3 * self.reflectors;
        (6, probes, gravity)
    }

    fn actual(&self, st: &State, s: usize) -> Vec<f64> {
        let mut qa = self.data.joints[s].clone();
        for ((&j, c), t) in self
            .gravity_joints
            .iter()
            .zip(&st.compliance)
            .zip(&self.torques[s])
        {
            qa[j] += c * t;
        }
        qa
    }
}

/// `[−[z]× | I]`: how a point `z` moves under a twist `[ω; v]` applied in its frame.
fn point_twist(z: &Vector3<f64>) -> Matrix3x6<f64> {
    let mut m = Matrix3x6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&(-so3::hat(z)));
    m.fixed_view_mut::<3, 3>(0, 3)
        .copy_from(&Matrix3::identity());
    m
}

impl Problem for PointProblem<'_> {
    type State = State;

    fn parameters(&self) -> usize {
        6 + if self.geometry {
            6 * (self.data.joints[0].len() + 1)
        } else {
            0
        } + 3 * self.reflectors
            + self.gravity_joints.len()
    }

    fn linearise(
        &self,
        st: &State,
        with_jacobian: bool,
    ) -> Result<(DVector<f64>, Option<DMatrix<f64>>), CalibError> {
        let rows = 3 * self.reflectors * self.data.joints.len();
        let p = self.parameters();
        let (_, probe_at, gravity_at) = self.offsets(st);
        let mut r = DVector::zeros(rows);
        let mut jac = with_jacobian.then(|| DMatrix::zeros(rows, p));
        let joints = st.chain.joints();
        for s in 0..self.data.joints.len() {
            let qa = self.actual(st, s);
            let (k, after) = pose_and_suffixes(&st.chain, &qa);
            let world = st.tracker * k;
            for (kr, probe) in st.probes.iter().enumerate() {
                let row = 3 * (s * self.reflectors + kr);
                let y = world.transform_point(probe);
                let w = self.data.sigmas.map_or(Vector3::new(1.0, 1.0, 1.0), |sig| {
                    sig[s][kr].map(|v| 1.0 / v)
                });
                let e = (y - self.data.points[s][kr]).component_mul(&w);
                r.fixed_rows_mut::<3>(row).copy_from(&e);
                let Some(jac) = jac.as_mut() else { continue };
                let weigh = |m: Matrix3x6<f64>| Matrix3x6::from_fn(|i, j| m[(i, j)] * w[i]);
                jac.fixed_view_mut::<3, 6>(row, 0)
                    .copy_from(&weigh(point_twist(&y)));
                // Origin blocks: needed for the geometry and for the gravity columns.
                let origin_block = |g: usize| {
                    let b = &after[g];
                    let z = b.transform_point(probe);
                    let ra = world.rotation() * b.rotation().transpose();
                    ra * point_twist(&z)
                };
                if self.geometry {
                    for g in 0..after.len() {
                        jac.fixed_view_mut::<3, 6>(row, 6 + 6 * g)
                            .copy_from(&weigh(origin_block(g)));
                    }
                }
                let rp = world.rotation();
                let rp = Matrix3::from_fn(|i, j| rp[(i, j)] * w[i]);
                jac.fixed_view_mut::<3, 3>(row, probe_at + 3 * kr)
                    .copy_from(&rp);
                for (m, &j) in self.gravity_joints.iter().enumerate() {
                    let joint = &joints[j];
                    let mut screw = nalgebra::Vector6::zeros();
                    if joint.kind.is_rotary() {
                        screw.fixed_rows_mut::<3>(0).copy_from(&joint.axis);
                    } else {
                        screw.fixed_rows_mut::<3>(3).copy_from(&joint.axis);
                    }
                    let col = weigh(origin_block(j)) * screw * self.torques[s][m];
                    jac.fixed_view_mut::<3, 1>(row, gravity_at + m)
                        .copy_from(&col);
                }
            }
        }
        Ok((r, jac))
    }

    fn apply(&self, st: &State, step: &DVector<f64>) -> Result<State, CalibError> {
        let (_, probe_at, gravity_at) = self.offsets(st);
        let eta = nalgebra::Vector6::from_column_slice(&step.as_slice()[0..6]);
        let chain = if self.geometry {
            apply(&st.chain, &step.as_slice()[6..probe_at])?
        } else {
            st.chain.clone()
        };
        Ok(State {
            chain,
            tracker: Se3::exp(&eta) * st.tracker,
            probes: st
                .probes
                .iter()
                .enumerate()
                .map(|(k, p)| p + step.fixed_rows::<3>(probe_at + 3 * k))
                .collect(),
            compliance: st
                .compliance
                .iter()
                .enumerate()
                .map(|(m, c)| c + step[gravity_at + m])
                .collect(),
        })
    }
}

/// Whether three of the offsets span a plane (the orientation is then observable).
fn spans_plane(probes: &[Vector3<f64>]) -> bool {
    let Some(first) = probes.first() else {
        return false;
    };
    let mut h = Matrix3::zeros();
    for p in probes {
        h += (p - first) * (p - first).transpose();
    }
    let sv = h.singular_values();
    let mut sorted = [sv[0], sv[1], sv[2]];
    sorted.sort_by(|a, b| b.total_cmp(a));
    sorted[1] > 1e-12 * sorted[0].max(f64::MIN_POSITIVE) && sorted[1] > 1e-10
}

/// Calibrates `nominal` from measured reflector positions (module documentation): the closed-
/// form start of the frames, then Levenberg–Marquardt over what `options.fit` and
/// `options.gravity` name. Returns the calibrated chain, frames, gravity term and a report.
///
/// Errors: no observations, unpaired or wrongly shaped data, non-finite values or
/// non-positive standard deviations, a degenerate alignment (points on a line), an invalid
/// gravity term or options, a diverged step.
pub fn calibrate_points(
    nominal: &SerialChain,
    data: &PointObservations<'_>,
    options: &PointCalibOptions,
) -> Result<PointCalibration, CalibError> {
    options.lm.validate()?;
    let reflectors = check_data(nominal, data)?;
    let mut gravity = options
        .gravity
        .as_ref()
        .map(|t| GravityCompliance::new(nominal, t))
        .transpose()?;
    let torques = match &gravity {
        Some(g) => data
            .joints
            .iter()
            .map(|q| g.torques(q))
            .collect::<Result<Vec<_>, _>>()?,
        None => vec![vec![]; data.joints.len()],
    };
    let flange = data
        .joints
        .iter()
        .map(|q| nominal.fk(q))
        .collect::<Result<Vec<_>, _>>()?;
    let (tracker, probes, rms_start) =
        align_with_probes(&flange, data.points, options.align_iterations)?;
    let gravity_joints = gravity.as_ref().map_or(vec![], |g| g.joints().to_vec());
    let problem = PointProblem {
        data: *data,
        reflectors,
        geometry: options.fit == PointFit::Geometry,
        torques,
        gravity_joints: gravity_joints.clone(),
    };
    let start = State {
        chain: nominal.clone(),
        tracker,
        probes,
        compliance: vec![0.0; gravity_joints.len()],
    };
    let solution = solve(&problem, start, &options.lm)?;
    let st = solution.state;
    if let Some(g) = gravity.as_mut() {
        g.set_compliance(st.compliance.clone());
    }
    let mut ss = 0.0;
    for s in 0..data.joints.len() {
        let qa = problem.actual(&st, s);
        let world = st.tracker * st.chain.fk(&qa)?;
        for (p, y) in st.probes.iter().zip(&data.points[s]) {
            ss += (world.transform_point(p) - y).norm_squared();
        }
    }
    let count = (data.joints.len() * reflectors) as f64;
    Ok(PointCalibration {
        report: PointCalibReport {
            observations: data.joints.len(),
            reflectors,
            parameters: problem.parameters(),
            identifiable: solution.rank,
            iterations: solution.iterations,
            converged: solution.converged,
            rms_start,
            rms_position: (ss / count).sqrt(),
            orientation_identified: reflectors >= 3 && spans_plane(&st.probes),
        },
        chain: st.chain,
        tracker: st.tracker,
        probes: st.probes.iter().map(|p| [p.x, p.y, p.z]).collect(),
        gravity,
    })
}
