//! The FK inner loop: 3×4 affine products specialised to the DH structure, one `sin_cos` per
//! revolute joint, twist sines and cosines precomputed; a lane-parallel variant evaluates
//! [`LANES`] configurations at once in structure-of-arrays form so the compiler vectorises it.
//! Both variants perform the same floating-point operations in the same order, so a batch
//! gives bit-identical poses to single calls.

use kinedec_lie::trig::{sin_cos, sin_cos_lanes};
use kinedec_lie::{Affine, Se3};

use crate::joint::{Convention, Joint, JointKind};

pub(crate) use kinedec_chain::batch::LANES;

/// One joint's constants, ready for the inner loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    revolute: bool,
    cos_alpha: f64,
    sin_alpha: f64,
    a: f64,
    offset: f64,
    /// `d` of a revolute joint.
    d: f64,
    /// `cos θ`, `sin θ` of a prismatic joint.
    cos_theta: f64,
    sin_theta: f64,
}

impl Step {
    pub fn new(j: &Joint) -> Self {
        let (sin_alpha, cos_alpha) = j.alpha.sin_cos();
        let (revolute, d, theta) = match j.kind {
            JointKind::Revolute { d } => (true, d, 0.0),
            JointKind::Prismatic { theta } => (false, 0.0, theta),
        };
        let (sin_theta, cos_theta) = theta.sin_cos();
        Step {
            revolute,
            cos_alpha,
            sin_alpha,
            a: j.a,
            offset: j.offset,
            d,
            cos_theta,
            sin_theta,
        }
    }

    /// `(sin θ, cos θ, d)` at joint value `q`.
    #[inline(always)]
    fn sin_cos_d(&self, q: f64) -> (f64, f64, f64) {
        if self.revolute {
            let (s, c) = sin_cos(q + self.offset);
            (s, c, self.d)
        } else {
            (self.sin_theta, self.cos_theta, q + self.offset)
        }
    }

    /// `t ← t · A(q)` in the standard convention, `A = Rz(θ)·Tz(d)·Tx(a)·Rx(α)`.
    #[inline(always)]
    fn apply_standard(&self, t: &mut Affine, q: f64) {
        let (s, c, d) = self.sin_cos_d(q);
        let [x, y, z] = t.c;
        let (ca, sa, a) = (self.cos_alpha, self.sin_alpha, self.a);
        for i in 0..3 {
            let u = c * x[i] + s * y[i];
            let v = c * y[i] - s * x[i];
            t.p[i] += a * u + d * z[i];
            t.c[0][i] = u;
            t.c[1][i] = ca * v + sa * z[i];
            t.c[2][i] = ca * z[i] - sa * v;
        }
    }

    /// `t ← t · A(q)` in the modified convention, `A = Rx(α)·Tx(a)·Rz(θ)·Tz(d)`.
    #[inline(always)]
    fn apply_modified(&self, t: &mut Affine, q: f64) {
        let (s, c, d) = self.sin_cos_d(q);
        let [x, y, z] = t.c;
        let (ca, sa, a) = (self.cos_alpha, self.sin_alpha, self.a);
        for i in 0..3 {
            let w1 = ca * y[i] + sa * z[i];
            let w2 = ca * z[i] - sa * y[i];
            t.p[i] += a * x[i] + d * w2;
            t.c[0][i] = c * x[i] + s * w1;
            t.c[1][i] = c * w1 - s * x[i];
            t.c[2][i] = w2;
        }
    }

    /// `t ← t · A(q)` in `convention`.
    #[inline(always)]
    pub fn apply(&self, convention: Convention, t: &mut Affine, q: f64) {
        match convention {
            Convention::Standard => self.apply_standard(t, q),
            Convention::Modified => self.apply_modified(t, q),
        }
    }
}

/// A compiled chain: everything the inner loop needs.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Chain {
    pub convention: Convention,
    pub steps: Vec<Step>,
    pub base: Affine,
    pub tool: Affine,
    pub tool_is_identity: bool,
}

impl Chain {
    pub fn new(convention: Convention, joints: &[Joint], base: &Se3, tool: &Se3) -> Self {
        Chain {
            convention,
            steps: joints.iter().map(Step::new).collect(),
            base: Affine::from_se3(base),
            tool: Affine::from_se3(tool),
            tool_is_identity: *tool == Se3::identity(),
        }
    }

    /// `base · A1(q1) ⋯ An(qn) · tool`; `q.len()` must equal the number of steps.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        debug_assert_eq!(q.len(), self.steps.len());
        match self.convention {
            Convention::Standard => self.fk_with::<true>(q),
            Convention::Modified => self.fk_with::<false>(q),
        }
    }

    #[inline(always)]
    fn fk_with<const STANDARD: bool>(&self, q: &[f64]) -> Affine {
        let mut t = self.base;
        for (step, &qi) in self.steps.iter().zip(q) {
            if STANDARD {
                step.apply_standard(&mut t, qi);
            } else {
                step.apply_modified(&mut t, qi);
            }
        }
        if self.tool_is_identity {
            t
        } else {
            t.mul(&self.tool)
        }
    }
}

/// [`LANES`] affine frames in structure-of-arrays form: `c[column][row][lane]`.
#[derive(Clone, Copy)]
struct Lanes {
    c: [[[f64; LANES]; 3]; 3],
    p: [[f64; LANES]; 3],
}

impl Chain {
    /// FK of [`LANES`] configurations: `qs` holds them row-major (`LANES × dof`), `out`
    /// receives the poses. Bit-identical to [`Chain::fk`] on each.
    pub fn fk_lanes(&self, qs: &[f64], out: &mut [Se3]) {
        debug_assert_eq!(qs.len(), LANES * self.steps.len());
        debug_assert_eq!(out.len(), LANES);
        let t = match self.convention {
            Convention::Standard => self.lanes_with::<true>(qs),
            Convention::Modified => self.lanes_with::<false>(qs),
        };
        for (l, pose) in out.iter_mut().enumerate() {
            let lane = Affine {
                c: std::array::from_fn(|j| std::array::from_fn(|i| t.c[j][i][l])),
                p: std::array::from_fn(|i| t.p[i][l]),
            };
            *pose = if self.tool_is_identity {
                lane.to_se3()
            } else {
                lane.mul(&self.tool).to_se3()
            };
        }
    }

    #[inline(always)]
    fn lanes_with<const STANDARD: bool>(&self, qs: &[f64]) -> Lanes {
        let dof = self.steps.len();
        let mut t = Lanes {
            c: std::array::from_fn(|j| std::array::from_fn(|i| [self.base.c[j][i]; LANES])),
            p: std::array::from_fn(|i| [self.base.p[i]; LANES]),
        };
        let mut x = [0.0; LANES];
        let mut s = [0.0; LANES];
        let mut c = [0.0; LANES];
        for (j, step) in self.steps.iter().enumerate() {
            for (l, xl) in x.iter_mut().enumerate() {
                *xl = qs[l * dof + j] + step.offset;
            }
            let d = if step.revolute {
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
                    if STANDARD {
                        let u = c[l] * xi[l] + s[l] * yi[l];
                        let v = c[l] * yi[l] - s[l] * xi[l];
                        t.p[i][l] += a * u + d[l] * zi[l];
                        t.c[0][i][l] = u;
                        t.c[1][i][l] = ca * v + sa * zi[l];
                        t.c[2][i][l] = ca * zi[l] - sa * v;
                    } else {
                        let w1 = ca * yi[l] + sa * zi[l];
                        let w2 = ca * zi[l] - sa * yi[l];
                        t.p[i][l] += a * xi[l] + d[l] * w2;
                        t.c[0][i][l] = c[l] * xi[l] + s[l] * w1;
                        t.c[1][i][l] = c[l] * w1 - s[l] * xi[l];
                        t.c[2][i][l] = w2;
                    }
                }
            }
        }
        t
    }
}
