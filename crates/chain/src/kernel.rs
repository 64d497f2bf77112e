//! The FK inner loop of a general chain, compiled so that every joint moves about or along
//! the z axis of its own frame.
//!
//! A joint with unit axis `a` moves by `M(x) = Q · Z(x) · Qᵀ`, where `Q` is a fixed rotation
//! with `Q·e_z = a` and `Z(x)` is `Rz(x)` or `Tz(x)`. Folding `Q` and `Qᵀ` into the fixed
//! transforms around it turns `base · O1·M1(x1) ⋯ On·Mn(xn) · tip · tool` into
//! `pre · Z(x1) · post1 ⋯ Z(xn) · postn` with `pre = base·O1·Q1`,
//! `post_i = Qiᵀ·O(i+1)·Q(i+1)` and `post_n = Qnᵀ·tip·tool`. Per joint the loop then does one
//! `sin_cos` and a 2-column rotation (12 multiplies) or a 3-multiply slide, and one general
//! 3×4 product with a constant (36 multiplies): no axis-angle formula at run time.
//!
//! For axes along ±x, ±y, ±z `Q` is a signed permutation, so nothing is lost to rounding in
//! the folding. A lane-parallel variant evaluates [`LANES`] configurations at once in
//! structure-of-arrays form; both variants perform the same floating-point operations in the
//! same order, so a batch gives bit-identical poses to single calls.

use kinedec_lie::trig::{sin_cos, sin_cos_lanes};
use kinedec_lie::{Affine, Matrix3, Se3, Vector3};

use crate::joint::ChainJoint;

/// Configurations evaluated together by [`Kernel::fk_lanes`].
pub(crate) const LANES: usize = 8;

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

/// One joint's constants, ready for the inner loop.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Step {
    rotary: bool,
    offset: f64,
    /// Fixed transform after this joint's motion, up to the next joint's `Z`.
    post: Affine,
}

/// A compiled chain: everything the inner loop needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Kernel {
    pre: Affine,
    steps: Vec<Step>,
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
        let steps = joints
            .iter()
            .enumerate()
            .map(|(i, j)| {
                let post = match joints.get(i + 1) {
                    Some(next) => qs[i].inverse() * next.origin * qs[i + 1],
                    None => qs[i].inverse() * tip * tool,
                };
                Step {
                    rotary: j.kind.is_rotary(),
                    offset: j.offset,
                    post: Affine::from_se3(&post),
                }
            })
            .collect();
        Kernel {
            pre: Affine::from_se3(&pre),
            steps,
        }
    }

    /// `t ← t · Z(q + offset)`.
    #[inline(always)]
    fn apply_motion(step: &Step, t: &mut Affine, q: f64) {
        let x = q + step.offset;
        if step.rotary {
            let (s, c) = sin_cos(x);
            for i in 0..3 {
                let (xi, yi) = (t.c[0][i], t.c[1][i]);
                t.c[0][i] = c * xi + s * yi;
                t.c[1][i] = c * yi - s * xi;
            }
        } else {
            for i in 0..3 {
                t.p[i] += x * t.c[2][i];
            }
        }
    }

    /// The end-effector pose; `q.len()` must equal the number of joints.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        debug_assert_eq!(q.len(), self.steps.len());
        let mut t = self.pre;
        for (step, &qi) in self.steps.iter().zip(q) {
            Self::apply_motion(step, &mut t, qi);
            t = t.mul(&step.post);
        }
        t
    }

    /// The frame right after each joint's motion (its z axis is the joint axis, its origin
    /// lies on it), all in the base frame, then the end effector: `dof + 1` frames.
    pub fn joint_frames(&self, q: &[f64]) -> Vec<Affine> {
        let mut frames = Vec::with_capacity(q.len() + 1);
        let mut t = self.pre;
        for (step, &qi) in self.steps.iter().zip(q) {
            Self::apply_motion(step, &mut t, qi);
            frames.push(t);
            t = t.mul(&step.post);
        }
        frames.push(t);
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
            if step.rotary {
                sin_cos_lanes(&x, &mut s, &mut c);
                for i in 0..3 {
                    for l in 0..LANES {
                        let (xi, yi) = (t.c[0][i][l], t.c[1][i][l]);
                        t.c[0][i][l] = c[l] * xi + s[l] * yi;
                        t.c[1][i][l] = c[l] * yi - s[l] * xi;
                    }
                }
            } else {
                for i in 0..3 {
                    for l in 0..LANES {
                        t.p[i][l] += x[l] * t.c[2][i][l];
                    }
                }
            }
            // t ← t · post, in Affine::mul's order of operations.
            let post = &step.post;
            let [c0, c1, c2] = t.c;
            for i in 0..3 {
                for l in 0..LANES {
                    for k in 0..3 {
                        let v = &post.c[k];
                        t.c[k][i][l] = c0[i][l] * v[0] + c1[i][l] * v[1] + c2[i][l] * v[2];
                    }
                    let v = &post.p;
                    // `p + s` and `s + p` round identically: this is Affine::mul's `s + p`.
                    t.p[i][l] += c0[i][l] * v[0] + c1[i][l] * v[1] + c2[i][l] * v[2];
                }
            }
        }
        for (l, pose) in out.iter_mut().enumerate() {
            let lane = Affine {
                c: std::array::from_fn(|j| std::array::from_fn(|i| t.c[j][i][l])),
                p: std::array::from_fn(|i| t.p[i][l]),
            };
            *pose = lane.to_se3();
        }
    }
}
