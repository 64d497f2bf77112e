//! The FK inner loop of a general chain, compiled into the standard Denavit–Hartenberg form.
//!
//! A joint with unit axis `a` moves by `M(x) = Q · Z(x) · Qᵀ`, where `Q` is a fixed rotation
//! with `Q·e_z = a` and `Z(x)` is `Rz(x)` or `Tz(x)`. Folding `Q` and `Qᵀ` into the fixed
//! transforms around it turns `base · O1·M1(x1) ⋯ On·Mn(xn) · tip · tool` into
//! `pre · Z(x1) · P1 ⋯ Z(xn) · Pn` with `pre = base·O1·Q1`, `P_i = Qiᵀ·O(i+1)·Q(i+1)` and
//! `Pn = Qnᵀ·tip·tool`. Each `P_i` between two joint axes has the DH form
//! `Rz(β)·Tz(b)·Tx(a)·Rx(α)·Tz(d)·Rz(γ)` (`x` along the common normal of the axes); its
//! leading `Rz(β)·Tz(b)` and the previous transform's trailing `Tz(d)·Rz(γ)` commute with
//! the joint's own `Z`, so they become the joint's offset and its `d` (rotary) or `θ`
//! (prismatic). Every joint is then one standard DH step `Rz(θ)·Tz(d)·Tx(a)·Rx(α)` — one
//! `sin_cos` and about 30 multiplies, the cost of the DH kernel of `kinedec-dh` — with one
//! general product for `pre` and one for `Pn`. The decomposition is exact up to rounding
//! (tests: 1e-12 against the direct product of the joints' transforms).
//!
//! The compiled chain is a [`StepKernel`] (`batch.rs`), the kernel the DH robots of
//! `kinedec-dh` compile into too: single FK, joint frames and the vectorised batch FK, with
//! every pose of a batch bit-identical to the single call on every instruction set.

use kinedec_lie::{Affine, Matrix3, Se3, Vector3};

use crate::batch::{DhStep, StepForm, StepKernel};
use crate::joint::ChainJoint;

/// A rotation `Q` with `Q · e_z = axis` (`axis` a unit vector): exact signed permutations for
/// the coordinate axes, a Gram–Schmidt frame otherwise.
pub(crate) fn frame_for_axis(axis: &Vector3<f64>) -> Matrix3<f64> {
    let z = *axis;
    let helper = if z.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let x = (helper - z * helper.dot(&z)).normalize();
    let y = z.cross(&x);
    Matrix3::from_columns(&[x, y, z])
}

/// Largest error (metres, or rotation-matrix entries) accepted from the DH factorisation of
/// one fixed transform; rounding gives about 1e-16.
const DH_FORM_TOLERANCE: f64 = 1e-14;

/// `(β, b, a, α, d, γ)` with `p ≈ Rz(β)·Tz(b)·Tx(a)·Rx(α)·Tz(d)·Rz(γ)`: the
/// Denavit–Hartenberg form of a transform between two frames whose z axes are joint axes
/// (`x` along their common normal; for parallel axes `b = 0` and `x` towards the second
/// origin). Any rigid transform has one, but for nearly parallel axes the feet of the common
/// normal run off to infinity and rounding eats the parameters: `None` when the factors do
/// not reproduce `p` to [`DH_FORM_TOLERANCE`] (such a joint keeps a general product).
fn dh_form(p: &Se3) -> Option<[f64; 6]> {
    let z1 = p.rotation().column(2).into_owned();
    let w = *p.translation();
    let n = Vector3::z().cross(&z1);
    let c = z1.z;
    let (x, b, d) = if n.norm() > 1e-12 {
        // Feet of the common normal: b·e_z on axis 0, w + t·z1 on axis 1.
        let t = (c * w.z - w.dot(&z1)) / (1.0 - c * c);
        (n.normalize(), w.z + t * c, -t)
    } else {
        let radial = Vector3::new(w.x, w.y, 0.0);
        let x = if radial.norm() > 1e-12 {
            radial.normalize()
        } else {
            Vector3::x()
        };
        (x, 0.0, w.z * c)
    };
    let a = (w + z1 * (-d) - Vector3::z() * b).dot(&x);
    let beta = x.y.atan2(x.x);
    let alpha = n.dot(&x).atan2(c);
    let f = Se3::from_rotation_z(beta)
        * Se3::from_translation(Vector3::new(a, 0.0, b))
        * Se3::from_rotation_x(alpha)
        * Se3::from_translation(Vector3::new(0.0, 0.0, d));
    let rest = f.inverse() * p;
    let (r, t) = (rest.rotation(), rest.translation());
    let gamma = r[(1, 0)].atan2(r[(0, 0)]);
    // What Rz(γ) cannot hold: the translation and the rotation's z row and column.
    let residual = [t.x, t.y, t.z, r[(0, 2)], r[(1, 2)], r[(2, 0)], r[(2, 1)]]
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let finite = [beta, b, a, alpha, d, gamma].iter().all(|v| v.is_finite());
    (finite && residual <= DH_FORM_TOLERANCE).then_some([beta, b, a, alpha, d, gamma])
}

/// A compiled chain: everything the inner loop needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Kernel {
    steps: StepKernel,
}

impl Kernel {
    /// Compiles `base · Π (origin_i · M_i) · tip · tool`; `joints` must be non-empty with
    /// unit axes.
    pub fn new(base: &Se3, joints: &[ChainJoint], tip: &Se3, tool: &Se3) -> Self {
        let qs: Vec<Se3> = joints
            .iter()
            .map(|j| Se3::from_parts_unchecked(frame_for_axis(&j.axis), Vector3::zeros()))
            .collect();
        let pre = match (joints.first(), qs.first()) {
            (Some(j), Some(q)) => base * j.origin * q,
            _ => base * tip * tool,
        };
        let n = joints.len();
        // Carried from the previous transform: Tz(d)·Rz(γ), which commutes with the joint.
        let (mut carry_theta, mut carry_d) = (0.0, 0.0);
        let mut steps = Vec::with_capacity(n);
        let mut post = Se3::identity();
        for (i, j) in joints.iter().enumerate() {
            let mut general = None;
            let [beta, b, a, alpha, d, gamma] = match joints.get(i + 1) {
                Some(next) => {
                    let p = qs[i].inverse() * next.origin * qs[i + 1];
                    dh_form(&p).unwrap_or_else(|| {
                        general = Some(Affine::from_se3(&p));
                        [0.0; 6]
                    })
                }
                None => {
                    post = qs[i].inverse() * tip * tool;
                    [0.0; 6]
                }
            };
            let (theta, length) = (carry_theta + beta, carry_d + b);
            let step = if j.kind.is_rotary() {
                DhStep::rotary(j.offset + theta, length, a, alpha)
            } else {
                DhStep::prismatic(j.offset + length, theta, a, alpha)
            };
            steps.push(match general {
                Some(g) => step.followed_by(g),
                None => step,
            });
            (carry_theta, carry_d) = (gamma, d);
        }
        Kernel {
            steps: StepKernel::new(
                StepForm::Standard,
                Affine::from_se3(&pre),
                steps,
                Some(Affine::from_se3(&post)),
            ),
        }
    }

    /// The end-effector pose; `q.len()` must equal the number of joints.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        self.steps.fk(q)
    }

    /// The frame before each joint's step (its z axis is the joint axis, its origin lies on
    /// it), all in the base frame, then the end effector: `dof + 1` frames.
    pub fn joint_frames(&self, q: &[f64]) -> Vec<Affine> {
        let mut frames = self.steps.frames(q);
        if let (Some(last), Some(post)) = (frames.pop(), self.steps.post()) {
            frames.push(last.mul(post));
        }
        frames
    }

    /// FK of many configurations (shape checked by the caller); the index of the first
    /// non-finite entry is an error. See [`StepKernel::fk_batch`].
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), usize> {
        self.steps.fk_batch(qs, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SerialChain;
    use crate::joint::JointType;

    fn urdf_kernel(file: &str, base: &str, tip: &str) -> Kernel {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(file);
        let chain = SerialChain::from_urdf_file(path, Some(base), Some(tip)).expect("loads");
        let d = chain.description();
        Kernel::new(&d.base, &d.joints, &d.tip, &d.tool)
    }

    /// The chains of the repository's `robots/*.urdf`.
    const URDF_CHAINS: [(&str, &str, &str); 5] = [
        ("robots/panda.urdf", "panda_link0", "panda_link8"),
        ("robots/iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"),
        ("robots/ur5e.urdf", "base_link", "tool0"),
        ("robots/gen3.urdf", "base_link", "end_effector_link"),
        ("robots/stanford.urdf", "base", "flange"),
    ];

    #[test]
    fn batch_fk_of_every_urdf_chain_is_bit_identical_on_every_available_path() {
        let mut dir: Vec<String> = std::fs::read_dir(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots"),
        )
        .expect("robots/")
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|name| name.ends_with(".urdf"))
        .map(|name| format!("robots/{name}"))
        .collect();
        dir.sort();
        let mut listed: Vec<String> = URDF_CHAINS.iter().map(|c| c.0.to_string()).collect();
        listed.sort();
        assert_eq!(dir, listed, "every robots/*.urdf is tested");
        for (seed, (file, base, tip)) in URDF_CHAINS.into_iter().enumerate() {
            let kernel = urdf_kernel(file, base, tip);
            let dof = kernel.steps.steps().len();
            let qs = crate::batch::tests::random_configurations(dof, 5000, seed as u64);
            crate::batch::tests::assert_every_available_path_matches_fk(&kernel.steps, &qs);
        }
    }

    #[test]
    fn a_general_product_step_is_bit_identical_on_every_available_path() {
        // Axes 1e-9 rad apart: the transform between them keeps a general product.
        let z = Vector3::z();
        let joints = vec![
            ChainJoint::new("a", JointType::Revolute, Se3::identity(), z),
            ChainJoint::new(
                "b",
                JointType::Revolute,
                crate::xyz_rpy([0.3, 0.0, 0.0], [1e-9, 0.0, 0.0]),
                z,
            ),
            ChainJoint::new(
                "c",
                JointType::Prismatic,
                crate::xyz_rpy([0.0, 0.2, 0.1], [0.4, 0.0, 0.0]),
                Vector3::x(),
            ),
        ];
        let tool = crate::xyz_rpy([0.0, 0.0, 0.1], [0.0, 0.3, 0.0]);
        let kernel = Kernel::new(&Se3::identity(), &joints, &Se3::identity(), &tool);
        assert_eq!(
            kernel
                .steps
                .steps()
                .iter()
                .filter(|s| s.has_general_product())
                .count(),
            1
        );
        let qs = crate::batch::tests::random_configurations(3, 4099, 7);
        crate::batch::tests::assert_every_available_path_matches_fk(&kernel.steps, &qs);
    }

    fn general_steps(file: &str, base: &str, tip: &str) -> usize {
        let kernel = urdf_kernel(file, base, tip);
        kernel
            .steps
            .steps()
            .iter()
            .filter(|s| s.has_general_product())
            .count()
    }

    #[test]
    fn published_arms_compile_into_dh_steps_only() {
        assert_eq!(
            general_steps("robots/panda.urdf", "panda_link0", "panda_link8"),
            0
        );
        assert_eq!(
            general_steps("robots/iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"),
            0
        );
        assert_eq!(general_steps("robots/ur5e.urdf", "base_link", "tool0"), 0);
        assert_eq!(
            general_steps("robots/gen3.urdf", "base_link", "end_effector_link"),
            0
        );
        assert_eq!(general_steps("robots/stanford.urdf", "base", "flange"), 0);
    }

    #[test]
    fn dh_form_reproduces_transforms_and_refuses_nearly_parallel_axes() {
        let p = crate::xyz_rpy([0.3, -0.2, 0.5], [0.7, -0.4, 1.1]);
        let [beta, b, a, alpha, d, gamma] = dh_form(&p).expect("skew axes");
        let back = Se3::from_rotation_z(beta)
            * Se3::from_translation(Vector3::new(a, 0.0, b))
            * Se3::from_rotation_x(alpha)
            * Se3::from_translation(Vector3::new(0.0, 0.0, d))
            * Se3::from_rotation_z(gamma);
        assert!((back.to_homogeneous() - p.to_homogeneous()).amax() < 1e-15);
        // Axes 1e-9 rad apart and 0.3 m from each other: the feet are ~3e8 m away.
        let nearly = crate::xyz_rpy([0.3, 0.0, 0.0], [1e-9, 0.0, 0.0]);
        assert!(dh_form(&nearly).is_none());
        // Exactly parallel axes have a DH form with b = 0.
        let parallel = crate::xyz_rpy([0.3, 0.4, 0.1], [0.0, 0.0, 0.5]);
        let form = dh_form(&parallel).expect("parallel");
        assert_eq!((form[1], form[3]), (0.0, 0.0));
    }
}
