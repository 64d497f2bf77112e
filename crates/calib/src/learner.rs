//! The calibration behind the decomposition core's learner seam: [`CalibSpec`] (a nominal
//! chain and how many random poses to observe) fits a [`CalibModel`] (the calibrated chain).

use kinedec_chain::SerialChain;
use kinedec_core::{
    CoreError, GlobalModel, LearnerSpec, PoseJacobian, PoseModel, RawJacobian, Result,
    TrainingSize, check_input, uniform_in,
};
use kinedec_lie::{Projection, Se3, Vec12, Vector3};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::{CalibError, CalibOptions, CalibReport, PointCalibration, calibrate};

/// Parametric calibration as a learner: observe `samples` joint vectors uniform in the ranges,
/// then identify the nominal chain's geometry ([`calibrate`]).
///
/// It learns the whole chain at once, so it is one block of all joints
/// (`Blocks::single`); a block of fewer joints is an error naming both sizes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibSpec {
    /// The nominal model (what the data sheet, DH table or URDF says).
    pub nominal: SerialChain,
    /// Random poses to observe.
    pub samples: usize,
    /// Levenberg–Marquardt settings.
    #[serde(default)]
    pub options: CalibOptions,
}

impl CalibSpec {
    /// `samples` random poses, default options.
    pub fn new(nominal: SerialChain, samples: usize) -> Self {
        CalibSpec {
            nominal,
            samples,
            options: CalibOptions::default(),
        }
    }

    fn check_block(&self, ranges: &[(f64, f64)]) -> Result<()> {
        if ranges.len() != self.nominal.dof() {
            return Err(CalibError::NotWholeChain {
                block: ranges.len(),
                chain: self.nominal.dof(),
            }
            .into());
        }
        if self.samples == 0 {
            return Err(CalibError::NoObservations.into());
        }
        Ok(())
    }
}

impl LearnerSpec for CalibSpec {
    type Model = CalibModel;

    fn training_inputs(&self, ranges: &[(f64, f64)], rng: &mut dyn Rng) -> Result<Vec<Vec<f64>>> {
        self.check_block(ranges)?;
        Ok((0..self.samples).map(|_| uniform_in(ranges, rng)).collect())
    }

    fn training_size(&self, ranges: &[(f64, f64)]) -> Result<Option<TrainingSize>> {
        self.check_block(ranges)?;
        let p = 6 * (self.nominal.dof() as u128 + 1);
        let rows = 6 * self.samples as u128;
        Ok(Some(TrainingSize {
            what: format!("calibration of {p} parameters from {} poses", self.samples),
            samples: self.samples as u128,
            // The Jacobian (rows × p), its QR copy and the residuals, 8 bytes each.
            learner_bytes: rows
                .saturating_mul(p)
                .saturating_mul(16)
                .saturating_add(rows * 16),
        }))
    }

    fn fit(
        &self,
        ranges: &[(f64, f64)],
        inputs: &[Vec<f64>],
        targets: &[Vec12],
        _rng: &mut dyn Rng,
    ) -> Result<CalibModel> {
        self.check_block(ranges)?;
        let poses = targets
            .iter()
            .map(|t| Se3::from_vec12(t, Projection::GramSchmidt))
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(CoreError::Pose)?;
        let c = calibrate(&self.nominal, inputs, &poses, &self.options)?;
        Ok(CalibModel {
            chain: c.chain,
            report: c.report,
        })
    }
}

/// A calibrated chain as a [`PoseModel`]: the raw 12-vector is the chain's forward
/// kinematics, its Jacobian the chain's geometric Jacobian in the 12-vector layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibModel {
    /// The calibrated chain.
    pub chain: SerialChain,
    /// How the calibration went.
    pub report: CalibReport,
}

fn chain_err(e: kinedec_chain::ChainError) -> CoreError {
    CalibError::Chain(e).into()
}

impl PoseModel for CalibModel {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.dof())?;
        Ok(self.chain.fk(q).map_err(chain_err)?.to_vec12())
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.dof())?;
        let pose = self.chain.fk(q).map_err(chain_err)?;
        let jac = self.chain.jacobian(q).map_err(chain_err)?;
        let n = self.dof();
        let r = pose.rotation();
        // dR/dq_c = [ω_c]× R, dp/dq_c = v_c; row-major 12 × n.
        let mut rows = vec![0.0; 12 * n];
        for c in 0..n {
            let w = kinedec_lie::Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]);
            let dr = kinedec_lie::so3::hat(&w) * r;
            for i in 0..3 {
                for j in 0..3 {
                    rows[(3 * i + j) * n + c] = dr[(i, j)];
                }
                rows[(9 + i) * n + c] = jac[(3 + i, c)];
            }
        }
        RawJacobian::from_row_major(pose.to_vec12(), &rows)
    }
}

/// A chain calibrated from positions as a [`PoseModel`]: the raw 12-vector is the pose of the
/// tool frame moved to the first reflector, in the tracker frame; its rotation is only a learned
/// quantity when [`crate::PointCalibReport::orientation_identified`], its translation always.
impl PoseModel for PointCalibration {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
        check_input(q, self.chain.dof())?;
        Ok(self.reflector_pose(q)?.to_vec12())
    }

    fn jacobian_raw(&self, q: &[f64]) -> Result<RawJacobian> {
        check_input(q, self.chain.dof())?;
        let qa = self.actual_joints(q)?;
        let k = self.chain.fk(&qa).map_err(chain_err)?;
        let jac = self.chain.jacobian(&qa).map_err(chain_err)?;
        let d = match &self.gravity {
            Some(g) => g.actual_jacobian(q)?,
            None => nalgebra::DMatrix::identity(self.chain.dof(), self.chain.dof()),
        };
        let pose = self.reflector_pose(q)?;
        let rt = self.tracker.rotation();
        let arm = k.rotation() * Vector3::from(self.probes.first().copied().unwrap_or([0.0; 3]));
        let n = self.chain.dof();
        // Columns per actual joint, then chained through ∂q_act/∂q.
        let mut per_actual = vec![[0.0; 12]; n];
        for (c, col) in per_actual.iter_mut().enumerate() {
            let w = Vector3::new(jac[(0, c)], jac[(1, c)], jac[(2, c)]);
            let v = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
            let dr = kinedec_lie::so3::hat(&(rt * w)) * pose.rotation();
            let dp = rt * (v + w.cross(&arm));
            for i in 0..3 {
                for j in 0..3 {
                    col[3 * i + j] = dr[(i, j)];
                }
                col[9 + i] = dp[i];
            }
        }
        let mut rows = vec![0.0; 12 * n];
        for r in 0..12 {
            for c in 0..n {
                rows[r * n + c] = (0..n).map(|a| per_actual[a][r] * d[(a, c)]).sum();
            }
        }
        RawJacobian::from_row_major(pose.to_vec12(), &rows)
    }
}

impl PointCalibration {
    /// The tool frame translated to the first reflector, in the tracker frame.
    fn reflector_pose(&self, q: &[f64]) -> std::result::Result<Se3, CalibError> {
        let tool = self.tool_pose(q)?;
        let p = Vector3::from(self.probes.first().copied().unwrap_or([0.0; 3]));
        Ok(tool * Se3::from_translation(p))
    }
}

/// A position calibration as the global model of a [`kinedec_core::Corrected`] composition:
/// the pose of the first reflector (its orientation only learned with three reflectors) and
/// its geometric Jacobian in the tracker frame.
impl GlobalModel for PointCalibration {
    fn dof(&self) -> usize {
        self.chain.dof()
    }

    fn pose(&self, q: &[f64]) -> Result<Se3> {
        check_input(q, self.chain.dof())?;
        Ok(self.reflector_pose(q)?)
    }

    fn pose_jacobian(&self, q: &[f64]) -> Result<PoseJacobian> {
        let raw = self.jacobian_raw(q)?;
        let pose = self.reflector_pose(q)?;
        let n = raw.dof();
        let r = pose.rotation();
        let mut jac = kinedec_chain::Matrix6xX::zeros(n);
        for c in 0..n {
            // [ω]× = dR/dq · Rᵀ.
            let dr = nalgebra::Matrix3::from_fn(|i, j| raw.get(3 * i + j, c));
            let w = kinedec_lie::so3::vee(&(dr * r.transpose()));
            jac.fixed_view_mut::<3, 1>(0, c).copy_from(&w);
            for i in 0..3 {
                jac[(3 + i, c)] = raw.get(9 + i, c);
            }
        }
        Ok(PoseJacobian {
            pose,
            jacobian: jac,
        })
    }
}
