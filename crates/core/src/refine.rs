//! Joint least-squares refinement of a decomposed model over every observed movement
//! (docs/THEORY.md §11): block-wise alternating least squares on `N1·…·Nd`.
//!
//! Algorithms 1–2 fit each block from its own movements only, and a fixed prefix's single
//! reference observation puts its noise into every later block, amplified by the lever arm of
//! the rest of the chain. But every movement the robot made is an observation of the *whole*
//! product: `T_i ≈ N1(θ_B1,i)·…·Nd(θ_Bd,i)`. For sub-models that are linear in their weights
//! (`raw(θ) = Σ_a φ_a(θ)·w_a`, [`PoseModel::linear_basis`]: PSOMs of every basis) the product
//! is linear in the weights of any one block once the others are held fixed,
//! `T = P·Nj·S` with `P = N1⋯N_{j−1}` and `S = N_{j+1}⋯Nd`, so each block is re-fitted in
//! closed form from *all* movements, one block after the other, for a few sweeps. Each step
//! minimises the same weighted cost for its block, so the cost never rises (alternating least
//! squares); the gauge freedom of the product (docs/THEORY.md §2) does not matter because each
//! step is determined (`Nj = P⁻¹·T·S⁻¹`).
//!
//! The cost weighs a rotation-matrix entry against a position coordinate by
//! [`RefineOptions::rotation_weight`] (metres per radian): with independent noise of standard
//! deviations `σ_p` (m) and `σ_r` (rad), `σ_p/σ_r` makes every residual count by its precision
//! (weighted least squares).

use kinedec_lie::{Matrix4, Se3, Vec12, raw_affine};
use nalgebra::{DMatrix, DVector};

use crate::project::{OutputProjection, to_pose};
use crate::{CoreError, Decomposed, PoseModel, Result};

/// The largest weight count (`12 ×` basis functions) of a block [`refine`] re-fits: its normal
/// equations hold `(12p)²` numbers (4096² · 8 bytes = 128 MiB).
pub const MAX_REFINE_WEIGHTS: usize = 4096;

/// Settings of [`refine`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct RefineOptions {
    /// Full sweeps over the blocks (each re-fits every block once), at least 1.
    pub sweeps: usize,
    /// Metres per radian: the factor on rotation-entry residuals against position residuals
    /// (`σ_position / σ_orientation` weighs both by their precision). Finite and `> 0`.
    pub rotation_weight: f64,
    /// Relative ridge on the normal equations (times their mean diagonal), `>= 0`.
    pub ridge: f64,
}

impl RefineOptions {
    /// `sweeps` sweeps with rotation weight `rotation_weight` m/rad and a ridge of `1e-12`.
    pub fn new(sweeps: usize, rotation_weight: f64) -> Self {
        Self {
            sweeps,
            rotation_weight,
            ridge: 1e-12,
        }
    }

    fn check(&self) -> Result<()> {
        if self.sweeps == 0 {
            return Err(CoreError::InvalidParameter(
                "refinement needs at least 1 sweep".into(),
            ));
        }
        if !(self.rotation_weight.is_finite() && self.rotation_weight > 0.0) {
            return Err(CoreError::InvalidParameter(format!(
                "refinement rotation weight {} must be finite and > 0 (metres per radian)",
                self.rotation_weight
            )));
        }
        if !(self.ridge.is_finite() && self.ridge >= 0.0) {
            return Err(CoreError::InvalidParameter(format!(
                "refinement ridge {} must be finite and >= 0",
                self.ridge
            )));
        }
        Ok(())
    }
}

/// What [`refine`] did: the weighted root-mean-square residual per observation (metres; the
/// norm of the 12 weighted residual entries) before and after.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineReport {
    /// Observations used.
    pub observations: usize,
    /// Sweeps made.
    pub sweeps: usize,
    /// RMS weighted residual of the model before refinement.
    pub rms_before: f64,
    /// RMS weighted residual after.
    pub rms_after: f64,
}

/// A block's output as a 4×4 matrix under `projection` (the pose, or the raw affine map).
fn block_value(projection: OutputProjection, v: &Vec12) -> Result<Matrix4<f64>> {
    match projection {
        OutputProjection::None => Ok(raw_affine(v)),
        p => Ok(to_pose(v, p.pose_projection())?.to_homogeneous()),
    }
}

/// The model's composed 12-vector from per-block 4×4 values.
fn product(values: &[Matrix4<f64>]) -> Matrix4<f64> {
    values.iter().fold(Matrix4::identity(), |acc, m| acc * m)
}

/// Weighted squared residual of a composed 4×4 against an observation.
fn residual2(m: &Matrix4<f64>, y: &Vec12, w: f64) -> f64 {
    let mut s = 0.0;
    for r in 0..3 {
        for c in 0..3 {
            s += (w * (m[(r, c)] - y[3 * r + c])).powi(2);
        }
        s += (m[(r, 3)] - y[9 + r]).powi(2);
    }
    s
}

/// The linear map `n ↦ vec12(P·raw_affine(n)·S)` as `(A, b)` with `vec12 = A·n + b`
/// ([`Vec12`] layout on both sides).
pub(crate) fn sandwich(p: &Matrix4<f64>, s: &Matrix4<f64>) -> ([[f64; 12]; 12], [f64; 12]) {
    let mut a = [[0.0; 12]; 12];
    let mut b = [0.0; 12];
    for i in 0..3 {
        for l in 0..3 {
            for m in 0..3 {
                for n in 0..3 {
                    a[3 * i + l][3 * m + n] = p[(i, m)] * s[(n, l)];
                }
            }
        }
        for m in 0..3 {
            for n in 0..3 {
                a[9 + i][3 * m + n] = p[(i, m)] * s[(n, 3)];
            }
            a[9 + i][9 + m] = p[(i, m)];
        }
        b[9 + i] = p[(i, 3)];
    }
    (a, b)
}

/// Refines every block of `model` by alternating weighted least squares over `observations`
/// (joint vector, observed end-effector pose), `options.sweeps` times over the blocks in
/// order (module notes, docs/THEORY.md §11).
///
/// Every sub-model must be linear in its weights ([`PoseModel::linear_basis`]); the learner's
/// basis and grid stay as they are, only the weights change. Errors: no observations, a joint
/// vector of the wrong length or non-finite, a block that is not linear or has more than
/// [`MAX_REFINE_WEIGHTS`] weights, singular normal equations, non-finite results.
pub fn refine<M: PoseModel>(
    model: &mut Decomposed<M>,
    observations: &[(Vec<f64>, Se3)],
    options: &RefineOptions,
) -> Result<RefineReport> {
    options.check()?;
    if observations.is_empty() {
        return Err(CoreError::InvalidParameter(
            "refinement needs at least one observation".into(),
        ));
    }
    let projection = model.projection();
    let ranges = model.blocks().ranges();
    let d = ranges.len();
    let w = options.rotation_weight;
    let ys: Vec<Vec12> = observations.iter().map(|(_, t)| t.to_vec12()).collect();
    // Per block and observation: the basis row (fixed) and the block's current 4×4 value.
    let mut bases: Vec<Vec<Vec<f64>>> = Vec::with_capacity(d);
    let mut values: Vec<Vec<Matrix4<f64>>> = vec![Vec::with_capacity(observations.len()); d];
    for (j, r) in ranges.iter().enumerate() {
        let m = &model.models()[j];
        let mut rows = Vec::with_capacity(observations.len());
        for (i, (q, _)) in observations.iter().enumerate() {
            if q.len() != model.dof() {
                return Err(CoreError::WrongLength {
                    what: format!("observation {i}'s joint vector"),
                    got: q.len(),
                    expected: model.dof(),
                });
            }
            let x = &q[r.clone()];
            let Some(phi) = m.linear_basis(x).map_err(|e| e.at_sample(i).in_block(j))? else {
                return Err(CoreError::InvalidModel(format!(
                    "block {} is not linear in its weights; refinement needs a PSOM",
                    j + 1
                )));
            };
            if phi.len().saturating_mul(12) > MAX_REFINE_WEIGHTS {
                return Err(CoreError::InvalidParameter(format!(
                    "block {} has {} weights; refinement re-fits at most {MAX_REFINE_WEIGHTS}",
                    j + 1,
                    phi.len().saturating_mul(12)
                )));
            }
            values[j].push(block_value(projection, &m.predict_raw(x)?).map_err(|e| e.in_block(j))?);
            rows.push(phi);
        }
        bases.push(rows);
    }
    let rms = |values: &[Vec<Matrix4<f64>>]| {
        let total: f64 = (0..observations.len())
            .map(|i| {
                let per: Vec<Matrix4<f64>> = (0..d).map(|j| values[j][i]).collect();
                residual2(&product(&per), &ys[i], w)
            })
            .sum();
        (total / observations.len() as f64).sqrt()
    };
    let rms_before = rms(&values);
    for _ in 0..options.sweeps {
        for j in 0..d {
            let p_len = bases[j][0].len();
            let n = 12 * p_len;
            let mut h = DMatrix::<f64>::zeros(n, n);
            let mut g = DVector::<f64>::zeros(n);
            for (i, phi) in bases[j].iter().enumerate() {
                if phi.len() != p_len {
                    return Err(CoreError::InvalidModel(format!(
                        "block {} gave basis rows of {} and {} entries",
                        j + 1,
                        p_len,
                        phi.len()
                    )));
                }
                let before = product(&(0..j).map(|b| values[b][i]).collect::<Vec<_>>());
                let after = product(&(j + 1..d).map(|b| values[b][i]).collect::<Vec<_>>());
                let (a, b) = sandwich(&before, &after);
                // G = Aᵀ D² A, e = Aᵀ D² (y − b), D = diag(w ×9, 1 ×3).
                let mut gm = [[0.0; 12]; 12];
                let mut e = [0.0; 12];
                for (r, row) in a.iter().enumerate() {
                    let d2 = if r < 9 { w * w } else { 1.0 };
                    let rhs = d2 * (ys[i][r] - b[r]);
                    for k in 0..12 {
                        let ak = d2 * row[k];
                        if ak == 0.0 && rhs == 0.0 {
                            continue;
                        }
                        e[k] += row[k] * rhs;
                        for (kk, &v) in row.iter().enumerate() {
                            gm[k][kk] += ak * v;
                        }
                    }
                }
                for (ai, &fa) in phi.iter().enumerate() {
                    if fa == 0.0 {
                        continue;
                    }
                    for k in 0..12 {
                        g[ai * 12 + k] += fa * e[k];
                    }
                    for (bi, &fb) in phi.iter().enumerate().skip(ai) {
                        let f = fa * fb;
                        if f == 0.0 {
                            continue;
                        }
                        for k in 0..12 {
                            for kk in 0..12 {
                                h[(ai * 12 + k, bi * 12 + kk)] += f * gm[k][kk];
                            }
                        }
                    }
                }
            }
            // Mirror the upper block triangle and add the ridge.
            for r in 0..n {
                for c in 0..r {
                    h[(r, c)] = h[(c, r)];
                }
            }
            let mean_diag = (0..n).map(|r| h[(r, r)]).sum::<f64>() / n as f64;
            for r in 0..n {
                h[(r, r)] += options.ridge * mean_diag;
            }
            let chol = h.cholesky().ok_or_else(|| {
                CoreError::InvalidModel(format!(
                    "block {}: the refinement's normal equations are singular ({} observations \
                     for {} weights; give more movements or fewer nodes)",
                    j + 1,
                    observations.len(),
                    n
                ))
            })?;
            let x = chol.solve(&g);
            if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite {
                    what: format!("refined weight of block {}", j + 1),
                    value: *bad,
                });
            }
            let m = &mut model.models_mut()[j];
            m.set_linear_weights(x.as_slice().to_vec())
                .map_err(|e| e.in_block(j))?;
            let r = ranges[j].clone();
            for (i, (q, _)) in observations.iter().enumerate() {
                values[j][i] = block_value(projection, &m.predict_raw(&q[r.clone()])?)
                    .map_err(|e| e.in_block(j))?;
            }
        }
    }
    let rms_after = rms(&values);
    if !rms_after.is_finite() {
        return Err(CoreError::NonFinite {
            what: "refined residual".into(),
            value: rms_after,
        });
    }
    Ok(RefineReport {
        observations: observations.len(),
        sweeps: options.sweeps,
        rms_before,
        rms_after,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Blocks, DecomposedParts, DecompositionKind};
    use kinedec_lie::Vector3;

    /// One revolute joint about z learned on the basis `[1, cos q, sin q]`: exact for
    /// `A·Rz(q)·B` with constant `A`, `B`.
    #[derive(Debug, Clone)]
    struct Trig1 {
        w: Vec<f64>,
    }

    impl Trig1 {
        fn phi(q: f64) -> [f64; 3] {
            [1.0, q.cos(), q.sin()]
        }
        /// Weights reproducing `a·Rz(q)·b` exactly (from three angles).
        fn exact(a: Se3, b: Se3) -> Self {
            let f = |q: f64| (a * Se3::from_rotation_z(q) * b).to_vec12();
            // raw(q) = w0 + w1 cos q + w2 sin q: q = 0, π/2, π give w0 + w1, w0 + w2, w0 − w1.
            let (p0, p1, p2) = (
                f(0.0),
                f(std::f64::consts::FRAC_PI_2),
                f(std::f64::consts::PI),
            );
            let mut w = vec![0.0; 36];
            for k in 0..12 {
                let w0 = 0.5 * (p0[k] + p2[k]);
                w[k] = w0;
                w[12 + k] = p0[k] - w0;
                w[24 + k] = p1[k] - w0;
            }
            Self { w }
        }
    }

    impl PoseModel for Trig1 {
        fn dof(&self) -> usize {
            1
        }
        fn predict_raw(&self, q: &[f64]) -> Result<Vec12> {
            let phi = Self::phi(q[0]);
            Ok(std::array::from_fn(|k| {
                (0..3).map(|a| phi[a] * self.w[a * 12 + k]).sum()
            }))
        }
        fn jacobian_raw(&self, q: &[f64]) -> Result<crate::RawJacobian> {
            let d = [0.0, -q[0].sin(), q[0].cos()];
            let col: Vec<f64> = (0..12)
                .map(|k| (0..3).map(|a| d[a] * self.w[a * 12 + k]).sum())
                .collect();
            crate::RawJacobian::from_row_major(self.predict_raw(q)?, &col)
        }
        fn linear_basis(&self, q: &[f64]) -> Result<Option<Vec<f64>>> {
            Ok(Some(Self::phi(q[0]).to_vec()))
        }
        fn set_linear_weights(&mut self, weights: Vec<f64>) -> Result<()> {
            self.w = weights;
            Ok(())
        }
    }

    fn link(x: f64, z: f64) -> Se3 {
        Se3::from_translation(Vector3::new(x, 0.0, z)) * Se3::from_rotation_x(0.7)
    }

    /// The three-joint arm `Rz(q1)·L1·Rz(q2)·L2·Rz(q3)·L3`.
    fn truth(q: &[f64]) -> Se3 {
        Se3::from_rotation_z(q[0])
            * link(0.4, 0.1)
            * Se3::from_rotation_z(q[1])
            * link(0.3, -0.2)
            * Se3::from_rotation_z(q[2])
            * link(0.2, 0.05)
    }

    fn model(perturb: f64) -> Decomposed<Trig1> {
        let id = Se3::identity();
        let mut models = vec![
            Trig1::exact(id, link(0.4, 0.1)),
            Trig1::exact(id, link(0.3, -0.2)),
            Trig1::exact(id, link(0.2, 0.05)),
        ];
        for (j, m) in models.iter_mut().enumerate() {
            for (i, w) in m.w.iter_mut().enumerate() {
                *w += perturb * (((i * 7 + j * 13) % 11) as f64 / 11.0 - 0.5);
            }
        }
        Decomposed::from_parts(DecomposedParts {
            blocks: Blocks::from_sizes(&[1, 1, 1]).unwrap(),
            ranges: vec![(-2.0, 2.0); 3],
            reference: vec![0.0; 3],
            prefix: vec![0.0; 3],
            projection: OutputProjection::GramSchmidt,
            decomposition: DecompositionKind::Forward,
            models,
            samples: 0,
        })
        .unwrap()
    }

    fn observations(count: usize) -> Vec<(Vec<f64>, Se3)> {
        (0..count)
            .map(|i| {
                let t = i as f64;
                let q = vec![
                    2.0 * (t * 0.37).sin(),
                    2.0 * (t * 0.71 + 1.0).sin(),
                    2.0 * (t * 1.13 + 2.0).sin(),
                ];
                let pose = truth(&q);
                (q, pose)
            })
            .collect()
    }

    fn max_error(m: &Decomposed<Trig1>, obs: &[(Vec<f64>, Se3)]) -> f64 {
        obs.iter()
            .map(|(q, t)| (m.predict(q).unwrap().translation() - t.translation()).norm())
            .fold(0.0, f64::max)
    }

    #[test]
    fn exact_model_stays_exact() {
        let obs = observations(60);
        let mut m = model(0.0);
        assert!(max_error(&m, &obs) < 1e-12);
        let r = refine(&mut m, &obs, &RefineOptions::new(2, 1.0)).unwrap();
        assert!(r.rms_before < 1e-12 && r.rms_after < 1e-10, "{r:?}");
        assert!(max_error(&m, &obs) < 1e-10);
    }

    #[test]
    fn perturbed_weights_converge_to_the_truth_and_the_cost_never_rises() {
        let obs = observations(80);
        let mut m = model(0.02);
        let e0 = max_error(&m, &obs);
        assert!(e0 > 1e-3, "the perturbation moves the model: {e0}");
        let mut last = f64::INFINITY;
        for _ in 0..30 {
            let r = refine(&mut m, &obs, &RefineOptions::new(1, 0.5)).unwrap();
            assert!(r.rms_after <= r.rms_before * (1.0 + 1e-9) + 1e-15, "{r:?}");
            assert!(r.rms_after <= last * (1.0 + 1e-9) + 1e-15);
            last = r.rms_after;
        }
        // Alternating least squares on a noise-free exact product converges to it.
        assert!(max_error(&m, &obs) < 1e-6, "{}", max_error(&m, &obs));
    }

    #[test]
    fn bad_inputs_are_errors() {
        let obs = observations(10);
        let mut m = model(0.0);
        assert!(refine(&mut m, &[], &RefineOptions::new(1, 1.0)).is_err());
        assert!(refine(&mut m, &obs, &RefineOptions::new(0, 1.0)).is_err());
        assert!(refine(&mut m, &obs, &RefineOptions::new(1, 0.0)).is_err());
        assert!(refine(&mut m, &obs, &RefineOptions::new(1, f64::NAN)).is_err());
        let short = vec![(vec![0.0, 0.0], truth(&[0.0, 0.0, 0.0]))];
        assert!(matches!(
            refine(&mut m, &short, &RefineOptions::new(1, 1.0)),
            Err(CoreError::WrongLength {
                got: 2,
                expected: 3,
                ..
            })
        ));
        // Two observations cannot determine 36 weights per block.
        assert!(
            refine(
                &mut m,
                &obs[..2],
                &RefineOptions {
                    ridge: 0.0,
                    ..RefineOptions::new(1, 1.0)
                }
            )
            .is_err()
        );
    }
}
