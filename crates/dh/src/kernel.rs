//! A DH table compiled into the FK kernel every chain in kinedec shares
//! ([`kinedec_chain::batch::StepKernel`]): one step per joint in the table's own convention
//! (standard `Rz(θ)·Tz(d)·Tx(a)·Rx(α)` or modified `Rx(α)·Tx(a)·Rz(θ)·Tz(d)`), twist sines
//! and cosines precomputed, the base before and the tool after. The kernel owns the step
//! arithmetic, the vectorised `sin_cos` and the runtime-dispatched batch FK (AVX-512, AVX2,
//! baseline), with every pose of a batch bit-identical to the single call.

use kinedec_chain::batch::{DhStep, StepForm, StepKernel};
use kinedec_lie::{Affine, Se3};

use crate::joint::{Convention, Joint, JointKind};

/// A compiled DH robot: everything the inner loop needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chain {
    pub tool: Affine,
    pub tool_is_identity: bool,
    kernel: StepKernel,
}

impl Chain {
    pub fn new(convention: Convention, joints: &[Joint], base: &Se3, tool: &Se3) -> Self {
        let form = match convention {
            Convention::Standard => StepForm::Standard,
            Convention::Modified => StepForm::Modified,
        };
        let steps = joints
            .iter()
            .map(|j| match j.kind {
                JointKind::Revolute { d } => DhStep::rotary(j.offset, d, j.a, j.alpha),
                JointKind::Prismatic { theta } => DhStep::prismatic(j.offset, theta, j.a, j.alpha),
            })
            .collect();
        let tool_is_identity = *tool == Se3::identity();
        let tool = Affine::from_se3(tool);
        Chain {
            tool,
            tool_is_identity,
            kernel: StepKernel::new(
                form,
                Affine::from_se3(base),
                steps,
                (!tool_is_identity).then_some(tool),
            ),
        }
    }

    /// `base · A1(q1) ⋯ An(qn) · tool`; `q.len()` must equal the number of joints.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        self.kernel.fk(q)
    }

    /// `[base, base·A1, …, base·A1⋯An]`, `dof + 1` frames (no tool).
    pub fn frames(&self, q: &[f64]) -> Vec<Affine> {
        self.kernel.frames(q)
    }

    /// FK of many configurations (shape checked by the caller); the index of the first
    /// non-finite entry is an error. See [`StepKernel::fk_batch`].
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), usize> {
        self.kernel.fk_batch(qs, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets;
    use kinedec_chain::batch::SimdPath;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    fn bits(t: &Affine) -> Vec<u64> {
        t.c.iter()
            .flatten()
            .chain(&t.p)
            .map(|v| v.to_bits())
            .collect()
    }

    /// Batch FK of 4096 + 5 random configurations (rayon tasks and a remainder; a few joint
    /// values beyond the `sin_cos` reduction limit) on every path this CPU has, against
    /// [`Chain::fk`] bit for bit.
    fn assert_every_available_path_matches_fk(chain: &Chain, dof: usize, seed: u64) {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let qs: Vec<f64> = (0..dof * 4101)
            .map(|k| rng.random_range(-1.0..1.0) * if k % 211 == 0 { 5e6 } else { 4.0 })
            .collect();
        let paths = SimdPath::available();
        assert!(paths.len() >= 2 || SimdPath::best() == SimdPath::Baseline);
        for path in paths {
            let mut out = vec![Se3::identity(); 4101];
            assert_eq!(chain.kernel.fk_batch_on(path, &qs, &mut out), Ok(path));
            for (q, pose) in qs.chunks_exact(dof).zip(&out) {
                assert_eq!(
                    bits(&Affine::from_se3(pose)),
                    bits(&chain.fk(q)),
                    "{path:?} {q:?}"
                );
            }
        }
    }

    #[test]
    fn standard_and_modified_dh_batches_are_bit_identical_on_every_available_path() {
        let mut robots = vec![presets::paper_arm(8).expect("paper arm")];
        robots.extend(
            presets::NAMES
                .iter()
                .map(|n| presets::by_name(n).expect("preset")),
        );
        assert!(
            robots
                .iter()
                .any(|r| r.convention() == Convention::Modified)
        );
        assert!(
            robots
                .iter()
                .any(|r| r.convention() == Convention::Standard)
        );
        assert!(
            robots
                .iter()
                .any(|r| r.joints().iter().any(|j| !j.is_revolute()))
        );
        for (seed, robot) in robots.iter().enumerate() {
            let chain = Chain::new(
                robot.convention(),
                robot.joints(),
                robot.base(),
                robot.tool(),
            );
            assert_every_available_path_matches_fk(&chain, robot.dof(), seed as u64);
            // The same table with a base and a tool that are not the identity.
            let base = Se3::from_rotation_x(0.4) * Se3::from_translation([0.1, -0.2, 0.3].into());
            let tool = Se3::from_rotation_z(-1.1) * Se3::from_translation([0.0, 0.05, 0.2].into());
            let chain = Chain::new(robot.convention(), robot.joints(), &base, &tool);
            assert!(!chain.tool_is_identity);
            assert_every_available_path_matches_fk(&chain, robot.dof(), 100 + seed as u64);
        }
    }
}
