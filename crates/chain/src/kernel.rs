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
//! A lane-parallel variant evaluates [`LANES`] configurations at once in structure-of-arrays
//! form; both variants perform the same floating-point operations in the same order, so a
//! batch gives bit-identical poses to single calls.

use kinedec_lie::trig::{sin_cos, sin_cos_lanes};
use kinedec_lie::{Affine, Matrix3, Se3, Vector3};

use crate::joint::ChainJoint;

pub(crate) use crate::batch::LANES;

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

/// One joint's constants, ready for the inner loop: the step is the standard DH matrix
/// `Rz(θ)·Tz(d)·Tx(a)·Rx(α)` with `θ = q + offset` (rotary, `d` fixed) or
/// `d = q + offset` (prismatic, `θ` fixed).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    rotary: bool,
    offset: f64,
    /// `d` of a rotary joint.
    d: f64,
    /// `cos θ`, `sin θ` of a prismatic joint.
    cos_theta: f64,
    sin_theta: f64,
    a: f64,
    cos_alpha: f64,
    sin_alpha: f64,
    /// For a transform without a usable DH form: the step is `Z(q + offset)` (the DH fields
    /// are identity) followed by this general product.
    general: Option<Affine>,
}

/// A compiled chain: everything the inner loop needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Kernel {
    pre: Affine,
    steps: Vec<Step>,
    post: Affine,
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
            let (sin_alpha, cos_alpha) = alpha.sin_cos();
            let rotary = j.kind.is_rotary();
            let (sin_theta, cos_theta) = theta.sin_cos();
            steps.push(Step {
                rotary,
                offset: j.offset + if rotary { theta } else { length },
                d: length,
                cos_theta,
                sin_theta,
                a,
                cos_alpha,
                sin_alpha,
                general,
            });
            (carry_theta, carry_d) = (gamma, d);
        }
        Kernel {
            pre: Affine::from_se3(&pre),
            steps,
            post: Affine::from_se3(&post),
        }
    }

    /// `(sin θ, cos θ, d)` of a step at joint value `q`.
    #[inline(always)]
    fn sin_cos_d(step: &Step, q: f64) -> (f64, f64, f64) {
        let x = q + step.offset;
        if step.rotary {
            let (s, c) = sin_cos(x);
            (s, c, step.d)
        } else {
            (step.sin_theta, step.cos_theta, x)
        }
    }

    /// `t ← t · Rz(θ)·Tz(d)·Tx(a)·Rx(α)`.
    #[inline(always)]
    fn apply(step: &Step, t: &mut Affine, q: f64) {
        let (s, c, d) = Self::sin_cos_d(step, q);
        let [x, y, z] = t.c;
        let (ca, sa, a) = (step.cos_alpha, step.sin_alpha, step.a);
        for i in 0..3 {
            let u = c * x[i] + s * y[i];
            let v = c * y[i] - s * x[i];
            t.p[i] += a * u + d * z[i];
            t.c[0][i] = u;
            t.c[1][i] = ca * v + sa * z[i];
            t.c[2][i] = ca * z[i] - sa * v;
        }
        if let Some(g) = &step.general {
            *t = t.mul(g);
        }
    }

    /// The end-effector pose; `q.len()` must equal the number of joints.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        debug_assert_eq!(q.len(), self.steps.len());
        let mut t = self.pre;
        for (step, &qi) in self.steps.iter().zip(q) {
            Self::apply(step, &mut t, qi);
        }
        t.mul(&self.post)
    }

    /// The frame before each joint's step (its z axis is the joint axis, its origin lies on
    /// it), all in the base frame, then the end effector: `dof + 1` frames.
    pub fn joint_frames(&self, q: &[f64]) -> Vec<Affine> {
        let mut frames = Vec::with_capacity(q.len() + 1);
        let mut t = self.pre;
        for (step, &qi) in self.steps.iter().zip(q) {
            frames.push(t);
            Self::apply(step, &mut t, qi);
        }
        frames.push(t.mul(&self.post));
        frames
    }
}

/// [`LANES`] affine frames in structure-of-arrays form: `c[column][row][lane]`.
#[derive(Clone, Copy)]
struct Lanes {
    c: [[[f64; LANES]; 3]; 3],
    p: [[f64; LANES]; 3],
}

impl Kernel {
    /// FK of [`LANES`] configurations: `qs` holds them row-major (`LANES × dof`), `out`
    /// receives the poses. Bit-identical to [`Kernel::fk`] on each.
    // Lane loops index several structure-of-arrays buffers at once.
    #[allow(clippy::needless_range_loop)]
    pub fn fk_lanes(&self, qs: &[f64], out: &mut [Se3]) {
        let dof = self.steps.len();
        debug_assert_eq!(qs.len(), LANES * dof);
        debug_assert_eq!(out.len(), LANES);
        let mut t = Lanes {
            c: std::array::from_fn(|j| std::array::from_fn(|i| [self.pre.c[j][i]; LANES])),
            p: std::array::from_fn(|i| [self.pre.p[i]; LANES]),
        };
        let mut x = [0.0; LANES];
        let mut s = [0.0; LANES];
        let mut c = [0.0; LANES];
        for (j, step) in self.steps.iter().enumerate() {
            for (l, xl) in x.iter_mut().enumerate() {
                *xl = qs[l * dof + j] + step.offset;
            }
            let d = if step.rotary {
                sin_cos_lanes(&x, &mut s, &mut c);
                [step.d; LANES]
            } else {
                s = [step.sin_theta; LANES];
                c = [step.cos_theta; LANES];
                x
            };
            let (ca, sa, a) = (step.cos_alpha, step.sin_alpha, step.a);
            let [cx, cy, cz] = t.c;
            for i in 0..3 {
                let (xi, yi, zi) = (&cx[i], &cy[i], &cz[i]);
                for l in 0..LANES {
                    let u = c[l] * xi[l] + s[l] * yi[l];
                    let v = c[l] * yi[l] - s[l] * xi[l];
                    t.p[i][l] += a * u + d[l] * zi[l];
                    t.c[0][i][l] = u;
                    t.c[1][i][l] = ca * v + sa * zi[l];
                    t.c[2][i][l] = ca * zi[l] - sa * v;
                }
            }
            if let Some(g) = &step.general {
                // t ← t · g, in Affine::mul's order of operations.
                let [c0, c1, c2] = t.c;
                for i in 0..3 {
                    for l in 0..LANES {
                        for k in 0..3 {
                            let v = &g.c[k];
                            t.c[k][i][l] = c0[i][l] * v[0] + c1[i][l] * v[1] + c2[i][l] * v[2];
                        }
                        let v = &g.p;
                        // `p + s` and `s + p` round identically: this is Affine::mul's `s + p`.
                        t.p[i][l] += c0[i][l] * v[0] + c1[i][l] * v[1] + c2[i][l] * v[2];
                    }
                }
            }
        }
        for (l, pose) in out.iter_mut().enumerate() {
            let lane = Affine {
                c: std::array::from_fn(|j| std::array::from_fn(|i| t.c[j][i][l])),
                p: std::array::from_fn(|i| t.p[i][l]),
            };
            *pose = lane.mul(&self.post).to_se3();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::SerialChain;

    fn general_steps(file: &str, base: &str, tip: &str) -> usize {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(file);
        let chain = SerialChain::from_urdf_file(path, Some(base), Some(tip)).expect("loads");
        let d = chain.description();
        let kernel = Kernel::new(&d.base, &d.joints, &d.tip, &d.tool);
        kernel.steps.iter().filter(|s| s.general.is_some()).count()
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
