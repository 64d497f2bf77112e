//! The forward-kinematics kernel of every serial chain in kinedec: a fixed frame, one
//! Denavit–Hartenberg step per joint (each optionally followed by a fixed general product),
//! a fixed frame. The URDF chains of this crate compile into it (`kernel.rs`), and so do the
//! DH robots of `kinedec-dh`: one owner of the step arithmetic, the single-configuration FK,
//! and the vectorised batch FK.
//!
//! # Why one kernel, written once over [`pulp::Simd`]
//!
//! Batch FK evaluates many configurations of one chain: the same operations on different
//! numbers, the textbook case for SIMD. The kernel keeps one configuration per vector lane
//! (structure of arrays: the 12 entries of the running frame are 12 vectors), so a step costs
//! one vectorised `sin_cos` ([`kinedec_lie::trig::sin_cos_simd`], most of the work) and 30
//! operations (24 of them fused multiply-adds) for 8 (AVX-512), 4 (AVX2) or 1 (baseline)
//! configurations at once. The instruction set is chosen at run time ([`SimdPath::selected`]):
//! the build targets baseline x86-64, and the wide paths are compiled as pulp's
//! `#[target_feature]` instantiations of the same generic code, so one binary uses AVX-512
//! where the CPU has it.
//!
//! Every path is bit-identical to every other and to the single-configuration [`StepKernel::fk`]
//! (the same step code on `pulp::Scalar`): each lane performs the same IEEE operations in
//! the same order, whatever the width. A fused multiply-add (`a·b + c`, one rounding) gives the
//! same bits everywhere: a hardware instruction on AVX2 and AVX-512, `f64::mul_add` on one lane
//! — which is why single-configuration FK runs as one-lane code compiled inside the selected
//! path's `#[target_feature]` function (there `f64::mul_add` is one instruction; in plain
//! baseline x86-64 code it is a call to libm's `fma`). The tests run every path the CPU has on
//! thousands of random configurations and compare bits.
//!
//! A task transposes its joint values into a stack scratch ([`CHUNK_CONFIGS`] configurations
//! at a time, one row per joint), so that each joint's lanes are one aligned vector load. With
//! AVX-512 it evaluates two vectors of configurations at once: the frame updates of a step are
//! a dependency chain through the 12 frame vectors, and two independent chains keep the vector
//! units busy through each other's latency (the `sin_cos` of the next joints, which depend on
//! nothing, overlap with both); with the 16 registers of AVX2 and the baseline, one vector at a
//! time (a second frame would spill). Large batches are split across rayon's threads in fixed-size
//! tasks; since every path and every split gives the same bits, the result does not depend on
//! the thread count.

use std::sync::OnceLock;

use kinedec_lie::trig::sin_cos_simd;
use kinedec_lie::{Affine, Se3};
use pulp::{Simd, WithSimd};
use rayon::prelude::*;

/// Batches with at least this many configurations are split across rayon's threads.
const PARALLEL_MIN_CONFIGS: usize = 4096;
/// Configurations per rayon task (a multiple of every lane count).
const CONFIGS_PER_TASK: usize = 1024;
/// Configurations a task transposes into its stack scratch at a time (a multiple of twice
/// every lane count).
pub const CHUNK_CONFIGS: usize = 64;
/// The stack scratch's size in joint values: [`CHUNK_CONFIGS`] configurations of up to 32
/// joints (16 KB). Longer chains transpose fewer configurations at a time.
const SCRATCH_VALUES: usize = CHUNK_CONFIGS * 32;
/// The environment variable that forces a [`SimdPath`] (`baseline`, `avx2` or `avx512`),
/// for benchmarks; read once per process.
pub const SIMD_PATH_VAR: &str = "KINEDEC_FK_SIMD";

/// The order of the four factors of a DH step (the two conventions of DH tables).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepForm {
    /// `Rz(θ)·Tz(d)·Tx(a)·Rx(α)` (standard DH; every compiled URDF chain).
    Standard,
    /// `Rx(α)·Tx(a)·Rz(θ)·Tz(d)` (modified DH, Craig).
    Modified,
}

/// One joint's constants: a DH step whose `θ = q + offset` (rotary, `d` fixed) or
/// `d = q + offset` (prismatic, `θ` fixed), optionally followed by a fixed general product.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhStep {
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
    then: Option<Affine>,
}

impl DhStep {
    /// A rotary step: `θ = q + offset`, fixed `d`, `a`, `α`.
    pub fn rotary(offset: f64, d: f64, a: f64, alpha: f64) -> Self {
        Self::new(true, offset, d, 0.0, a, alpha)
    }

    /// A prismatic step: `d = q + offset`, fixed `θ`, `a`, `α`.
    pub fn prismatic(offset: f64, theta: f64, a: f64, alpha: f64) -> Self {
        Self::new(false, offset, 0.0, theta, a, alpha)
    }

    fn new(rotary: bool, offset: f64, d: f64, theta: f64, a: f64, alpha: f64) -> Self {
        let (sin_alpha, cos_alpha) = alpha.sin_cos();
        let (sin_theta, cos_theta) = theta.sin_cos();
        DhStep {
            rotary,
            offset,
            d,
            cos_theta,
            sin_theta,
            a,
            cos_alpha,
            sin_alpha,
            then: None,
        }
    }

    /// The same step followed by the fixed product `· then` (for a transform between two
    /// joint axes that has no usable DH form).
    pub fn followed_by(self, then: Affine) -> Self {
        DhStep {
            then: Some(then),
            ..self
        }
    }

    /// Whether the step is followed by a general product.
    pub fn has_general_product(&self) -> bool {
        self.then.is_some()
    }

    /// `t ← t · step(q)` at joint values `q` (one per lane). Each branch makes its own call
    /// of [`Frame::step`] rather than choosing `(sin θ, cos θ, d)` for one call after it
    /// (about 2 % faster on one Zen 3 core, near the noise).
    #[inline(always)]
    fn apply<S: Simd, const GENERAL: bool>(
        &self,
        simd: S,
        form: StepForm,
        t: &mut Frame<S>,
        q: S::f64s,
    ) {
        let x = simd.add_f64s(q, simd.splat_f64s(self.offset));
        if self.rotary {
            let (s, c) = sin_cos_simd(simd, x);
            t.step::<GENERAL>(simd, form, self, [s, c, simd.splat_f64s(self.d)]);
        } else {
            let (s, c) = (
                simd.splat_f64s(self.sin_theta),
                simd.splat_f64s(self.cos_theta),
            );
            t.step::<GENERAL>(simd, form, self, [s, c, x]);
        }
    }
}

/// A rigid frame per lane: `c[column][row]`, `p[row]` (structure of arrays).
#[derive(Clone, Copy)]
struct Frame<S: Simd> {
    c: [[S::f64s; 3]; 3],
    p: [S::f64s; 3],
}

impl<S: Simd> Frame<S> {
    #[inline(always)]
    fn splat(simd: S, t: &Affine) -> Self {
        // Loops, not `array::map`: a closure is compiled as a function of its own, without
        // the instruction set of the `#[target_feature]` function this code is inlined into
        // (unless the optimiser happens to inline it), and so are `map`'s internals.
        let zero = simd.splat_f64s(0.0);
        let mut f = Frame {
            c: [[zero; 3]; 3],
            p: [zero; 3],
        };
        for i in 0..3 {
            for j in 0..3 {
                f.c[j][i] = simd.splat_f64s(t.c[j][i]);
            }
            f.p[i] = simd.splat_f64s(t.p[i]);
        }
        f
    }

    /// `self ← self · A` in `form`, with `[sin θ, cos θ, d]` per lane: ten operations per
    /// row, eight of them fused multiply-adds (`a·b ± c` rounded once, the same bits on every
    /// path).
    /// `GENERAL`: whether the chain has general products (`false` compiles their branch out,
    /// which keeps the loop of plain DH chains free of their registers).
    #[inline(always)]
    fn step<const GENERAL: bool>(
        &mut self,
        simd: S,
        form: StepForm,
        step: &DhStep,
        [s, c, d]: [S::f64s; 3],
    ) {
        let mul = |a, b| simd.mul_f64s(a, b);
        // `a·b + c` and `c − a·b`, each rounded once.
        let fma = |a, b, c| simd.mul_add_f64s(a, b, c);
        let fnma = |a, b, c| simd.negate_mul_add_f64s(a, b, c);
        let ca = simd.splat_f64s(step.cos_alpha);
        let sa = simd.splat_f64s(step.sin_alpha);
        let a = simd.splat_f64s(step.a);
        // The terms of `p + a·u + d·w` whose constant is exactly zero (see `moved`).
        let skip_d = step.rotary && step.d == 0.0;
        let skip_a = step.a == 0.0;
        let [x, y, z] = self.c;
        for i in 0..3 {
            match form {
                StepForm::Standard => {
                    let u = fma(c, x[i], mul(s, y[i]));
                    let v = fnma(s, x[i], mul(c, y[i]));
                    self.p[i] = moved(simd, self.p[i], [a, d], [u, z[i]], [skip_a, skip_d]);
                    self.c[0][i] = u;
                    self.c[1][i] = fma(ca, v, mul(sa, z[i]));
                    self.c[2][i] = fnma(sa, v, mul(ca, z[i]));
                }
                StepForm::Modified => {
                    let w1 = fma(ca, y[i], mul(sa, z[i]));
                    let w2 = fnma(sa, y[i], mul(ca, z[i]));
                    self.p[i] = moved(simd, self.p[i], [a, d], [x[i], w2], [skip_a, skip_d]);
                    self.c[0][i] = fma(c, x[i], mul(s, w1));
                    self.c[1][i] = fnma(s, x[i], mul(c, w1));
                    self.c[2][i] = w2;
                }
            }
        }
        if GENERAL && let Some(g) = &step.then {
            *self = self.mul(simd, g);
        }
    }

    /// `self · g`, in [`Affine::mul`]'s order of operations.
    #[inline(always)]
    fn mul(&self, simd: S, g: &Affine) -> Self {
        let mut f = *self;
        for i in 0..3 {
            let row = [self.c[0][i], self.c[1][i], self.c[2][i]];
            f.c[0][i] = dot3(simd, row, &g.c[0]);
            f.c[1][i] = dot3(simd, row, &g.c[1]);
            f.c[2][i] = dot3(simd, row, &g.c[2]);
            f.p[i] = simd.add_f64s(dot3(simd, row, &g.p), self.p[i]);
        }
        f
    }

    /// Lane `l` as an [`Affine`].
    #[inline(always)]
    fn lane(&self, l: usize) -> Affine {
        let at =
            |v: &S::f64s| pulp::bytemuck::cast_slice::<S::f64s, f64>(std::slice::from_ref(v))[l];
        Affine {
            c: self.c.map(|col| col.map(|v| at(&v))),
            p: self.p.map(|v| at(&v)),
        }
    }

    /// Writes lane `l` to `out[l]`, for the first `out.len()` lanes.
    #[inline(always)]
    fn write_lanes(&self, out: &mut [Se3]) {
        let [x, y, z] = self.c;
        let entries = [x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]];
        let flat: [S::f64s; 12] = std::array::from_fn(|e| match e {
            0..9 => entries[e],
            _ => self.p[e - 9],
        });
        let v: &[f64] = pulp::bytemuck::cast_slice(&flat);
        let n = S::F64_LANES;
        for (l, pose) in out.iter_mut().enumerate().take(n) {
            let at = |e: usize| v[e * n + l];
            *pose = Affine {
                c: std::array::from_fn(|j| std::array::from_fn(|i| at(3 * j + i))),
                p: std::array::from_fn(|i| at(9 + i)),
            }
            .to_se3();
        }
    }
}

/// `row · v` (the products summed left to right), for [`Frame::mul`]. A function, not a
/// closure: a closure is compiled as a function of its own, without the instruction set of the
/// `#[target_feature]` function its caller is inlined into, unless the optimiser inlines it.
#[inline(always)]
fn dot3<S: Simd>(simd: S, row: [S::f64s; 3], v: &[f64; 3]) -> S::f64s {
    let t0 = simd.mul_f64s(row[0], simd.splat_f64s(v[0]));
    let t1 = simd.mul_f64s(row[1], simd.splat_f64s(v[1]));
    let t2 = simd.mul_f64s(row[2], simd.splat_f64s(v[2]));
    simd.add_f64s(simd.add_f64s(t0, t1), t2)
}

/// `p + a·u + d·w` as fused multiply-adds (`[a, d]`, `[u, w]`), skipping a term whose constant
/// is exactly zero (`skip = [a == 0, fixed d == 0]`, common in DH tables): it would only add
/// ±0, so skipping it can change nothing but the sign of a zero entry, on every path alike.
#[inline(always)]
fn moved<S: Simd>(
    simd: S,
    p: S::f64s,
    [a, d]: [S::f64s; 2],
    [u, w]: [S::f64s; 2],
    skip: [bool; 2],
) -> S::f64s {
    let p = if skip[1] {
        p
    } else {
        simd.mul_add_f64s(d, w, p)
    };
    if skip[0] {
        p
    } else {
        simd.mul_add_f64s(a, u, p)
    }
}

/// A compiled chain: `pre · step_1(q_1) ⋯ step_n(q_n) · post`.
#[derive(Debug, Clone, PartialEq)]
pub struct StepKernel {
    form: StepForm,
    pre: Affine,
    steps: Vec<DhStep>,
    post: Option<Affine>,
}

impl StepKernel {
    /// The kernel of `pre · step_1 ⋯ step_n · post` (`post: None` skips the product, which
    /// for an identity `post` is the same up to the sign of zero entries).
    pub fn new(form: StepForm, pre: Affine, steps: Vec<DhStep>, post: Option<Affine>) -> Self {
        StepKernel {
            form,
            pre,
            steps,
            post,
        }
    }

    /// The steps, one per joint.
    pub fn steps(&self) -> &[DhStep] {
        &self.steps
    }

    /// The fixed frame after the last step, if any.
    pub fn post(&self) -> Option<&Affine> {
        self.post.as_ref()
    }

    /// The frames along the chain: `pre`, then after each step (with its general product),
    /// without `post` — `q.len() + 1` frames. `q.len()` must equal the number of steps.
    pub fn frames(&self, q: &[f64]) -> Vec<Affine> {
        debug_assert_eq!(q.len(), self.steps.len());
        SimdPath::selected()
            .dispatch(OneLane {
                kernel: self,
                q,
                frames: true,
            })
            .1
    }

    /// The end-effector frame of one configuration; `q.len()` must equal the number of
    /// steps. The same operations as one lane of the batch kernel, so it equals every pose
    /// of [`StepKernel::fk_batch`] bit for bit. Runs as one-lane code compiled for
    /// [`SimdPath::selected`], where the fused multiply-adds are single instructions.
    #[inline]
    pub fn fk(&self, q: &[f64]) -> Affine {
        debug_assert_eq!(q.len(), self.steps.len());
        SimdPath::selected()
            .dispatch(OneLane {
                kernel: self,
                q,
                frames: false,
            })
            .0
    }

    /// [`StepKernel::fk`] (and, if `frames`, every frame before `post`) in whatever
    /// instruction-set context it is inlined into.
    #[inline(always)]
    fn fk_one_lane(&self, q: &[f64], frames: bool) -> (Affine, Vec<Affine>) {
        // The one-lane instance of `eval`'s operations, joint by joint.
        let simd = pulp::Scalar::new();
        let mut t = Frame::<pulp::Scalar>::splat(simd, &self.pre);
        let mut all = Vec::with_capacity(if frames { q.len() + 1 } else { 0 });
        if frames {
            all.push(t.lane(0));
        }
        for (step, &qi) in self.steps.iter().zip(q) {
            step.apply::<_, true>(simd, self.form, &mut t, qi);
            if frames {
                all.push(t.lane(0));
            }
        }
        let end = match &self.post {
            Some(post) => t.mul(simd, post).lane(0),
            None => t.lane(0),
        };
        (end, all)
    }

    /// `pre · Π steps · post` for `G` vectors of `S::F64_LANES` configurations: joint `k`
    /// of vector `g` is `soa[k * stride + first + g * lanes..][..lanes]`. The `G` vectors'
    /// operations are interleaved (independent dependency chains). Every joint vector is
    /// also folded into `finite` (`q · 0 + finite`: NaN from the first non-finite value on).
    #[inline(always)]
    fn eval<S: Simd, const G: usize, const GENERAL: bool>(
        &self,
        simd: S,
        soa: &[f64],
        stride: usize,
        first: usize,
        finite: &mut S::f64s,
    ) -> [Frame<S>; G] {
        let lanes = S::F64_LANES;
        let zero = simd.splat_f64s(0.0);
        let mut t = [Frame::splat(simd, &self.pre); G];
        for (k, step) in self.steps.iter().enumerate() {
            let row = &soa[k * stride + first..k * stride + first + G * lanes];
            for (g, t) in t.iter_mut().enumerate() {
                let q = simd.partial_load_f64s(&row[g * lanes..(g + 1) * lanes]);
                *finite = simd.mul_add_f64s(q, zero, *finite);
                step.apply::<S, GENERAL>(simd, self.form, t, q);
            }
        }
        if let Some(post) = &self.post {
            for t in &mut t {
                *t = t.mul(simd, post);
            }
        }
        t
    }

    /// FK of many configurations on [`SimdPath::selected`]: `qs` is row-major, `out.len()`
    /// configurations of `dof` joints each; pose `k` goes to `out[k]`. The caller has checked
    /// that `qs.len() == out.len() * dof`. A non-finite entry is an error carrying the index
    /// of the first one in `qs` (`out` is then unspecified). Batches of at least 4096
    /// configurations run on rayon's pool; no allocation.
    pub fn fk_batch(&self, qs: &[f64], out: &mut [Se3]) -> Result<(), usize> {
        self.fk_batch_on(SimdPath::selected(), qs, out).map(|_| ())
    }

    /// [`StepKernel::fk_batch`] on `path` if this CPU has it, otherwise on the best path it
    /// has below; returns the path used. Every path gives the same bits.
    pub fn fk_batch_on(
        &self,
        path: SimdPath,
        qs: &[f64],
        out: &mut [Se3],
    ) -> Result<SimdPath, usize> {
        let dof = self.steps.len();
        debug_assert_eq!(qs.len(), out.len() * dof);
        let path = path.supported();
        // Each task checks its own joint values while it evaluates them (a separate pass over
        // the whole batch first cost a tenth of the time).
        let task = |start: usize, qs: &[f64], out: &mut [Se3]| {
            path.dispatch(Batch {
                kernel: self,
                qs,
                out,
            })
            .map_err(|k| start + k)
        };
        if out.len() >= PARALLEL_MIN_CONFIGS {
            qs.par_chunks(CONFIGS_PER_TASK * dof)
                .zip(out.par_chunks_mut(CONFIGS_PER_TASK))
                .enumerate()
                .map(|(i, (qs, out))| task(i * CONFIGS_PER_TASK * dof, qs, out))
                .reduce(
                    || Ok(()),
                    |a, b| match (a, b) {
                        (Err(x), Err(y)) => Err(x.min(y)),
                        (Err(x), Ok(())) | (Ok(()), Err(x)) => Err(x),
                        (Ok(()), Ok(())) => Ok(()),
                    },
                )?;
        } else {
            task(0, qs, out)?;
        }
        Ok(path)
    }
}

/// The index of the first non-finite entry of `qs`, if any, written so the compiler
/// vectorises the common all-finite pass (a plain `position` loop exits early and stays
/// scalar). Batch FK folds the check into its kernel and calls this only for the
/// configurations left after the last whole vector and to locate a value it found.
pub fn first_non_finite(qs: &[f64]) -> Option<usize> {
    // `v · 0` is ±0 for a finite `v` and NaN otherwise; eight sums the compiler keeps in
    // vector registers.
    let (chunks, rest) = qs.as_chunks::<8>();
    let mut acc = [0.0f64; 8];
    for chunk in chunks {
        for (a, v) in acc.iter_mut().zip(chunk) {
            *a += v * 0.0;
        }
    }
    let finite = acc.iter().chain(rest).all(|v| v.is_finite());
    if finite {
        None
    } else {
        qs.iter().position(|v| !v.is_finite())
    }
}

/// One batch on one instruction set: chunks of [`CHUNK_CONFIGS`] configurations transposed
/// into a stack scratch, evaluated two vectors at a time (AVX-512) or one (AVX2, baseline),
/// then the rest one vector at a time, then one by one; the
/// error is the index in `qs` of the first non-finite joint value.
struct Batch<'a> {
    kernel: &'a StepKernel,
    qs: &'a [f64],
    out: &'a mut [Se3],
}

impl WithSimd for Batch<'_> {
    type Output = Result<(), usize>;

    #[inline(always)]
    fn with_simd<S: Simd>(self, simd: S) -> Result<(), usize> {
        // Two vectors at once only where the 32 vector registers of AVX-512 hold both frames:
        // with AVX2's 16 the second frame spills, and one vector at a time measured 1.1x
        // faster (Zen 3 EPYC, one core: 20.6 -> 23.0 M configurations/s).
        let general = self.kernel.steps.iter().any(DhStep::has_general_product);
        let wide = S::F64_LANES >= 8;
        match (general, wide) {
            (true, true) => self.run::<S, true, 2>(simd),
            (false, true) => self.run::<S, false, 2>(simd),
            (true, false) => self.run::<S, true, 1>(simd),
            (false, false) => self.run::<S, false, 1>(simd),
        }
    }
}

impl Batch<'_> {
    /// [`WithSimd::with_simd`] for a chain with (`GENERAL`) or without general products.
    #[inline(always)]
    fn run<S: Simd, const GENERAL: bool, const G: usize>(self, simd: S) -> Result<(), usize> {
        let Batch { kernel, qs, out } = self;
        let lanes = S::F64_LANES;
        let dof = kernel.steps.len();
        // Configurations per chunk: as many as the scratch holds, whole groups of `G` vectors.
        let chunk = (SCRATCH_VALUES / dof.max(1)).min(CHUNK_CONFIGS) / (G * lanes) * (G * lanes);
        let mut finite = simd.splat_f64s(0.0);
        let mut soa = [0.0f64; SCRATCH_VALUES];
        let mut done = 0;
        if chunk > 0 {
            for (rows, poses) in qs
                .chunks_exact(chunk * dof)
                .zip(out.chunks_exact_mut(chunk))
            {
                transpose(rows, dof, &mut soa[..chunk * dof]);
                for (group, poses) in poses.chunks_exact_mut(G * lanes).enumerate() {
                    let frames = kernel.eval::<S, G, GENERAL>(
                        simd,
                        &soa,
                        chunk,
                        group * G * lanes,
                        &mut finite,
                    );
                    for (t, poses) in frames.iter().zip(poses.chunks_exact_mut(lanes)) {
                        t.write_lanes(poses);
                    }
                }
                done += chunk;
            }
            // The rest, fewer than a chunk: whole vectors, then one by one.
            let rest = out.len() - done;
            let vectors = rest / lanes;
            let n = vectors * lanes;
            transpose(&qs[done * dof..(done + n) * dof], dof, &mut soa[..n * dof]);
            for (v, poses) in out[done..done + vectors * lanes]
                .chunks_exact_mut(lanes)
                .enumerate()
            {
                let [t] = kernel.eval::<S, 1, GENERAL>(
                    simd,
                    &soa,
                    vectors * lanes,
                    v * lanes,
                    &mut finite,
                );
                t.write_lanes(poses);
            }
            done += vectors * lanes;
        }
        let single = first_non_finite(&qs[done * dof..]);
        for (q, pose) in qs[done * dof..].chunks_exact(dof).zip(&mut out[done..]) {
            *pose = kernel.fk_one_lane(q, false).0.to_se3();
        }
        let lanes_finite: &[f64] = pulp::bytemuck::cast_slice(std::slice::from_ref(&finite));
        if lanes_finite.iter().all(|v| v.is_finite()) {
            match single {
                None => Ok(()),
                Some(k) => Err(done * dof + k),
            }
        } else {
            // A chunk held a non-finite value: find the first (rare; scalar).
            Err(first_non_finite(qs).unwrap_or(0))
        }
    }
}

/// `rows` (row-major, `dof` values per row) into `soa`, one row of `rows.len() / dof` values
/// per joint.
#[inline(always)]
fn transpose(rows: &[f64], dof: usize, soa: &mut [f64]) {
    let n = rows.len() / dof;
    if n == 0 {
        return;
    }
    for (l, row) in rows.chunks_exact(dof).enumerate() {
        for (k, &v) in row.iter().enumerate() {
            soa[k * n + l] = v;
        }
    }
}

/// One configuration on one instruction set: [`StepKernel::fk`] and [`StepKernel::frames`].
struct OneLane<'a> {
    kernel: &'a StepKernel,
    q: &'a [f64],
    frames: bool,
}

impl WithSimd for OneLane<'_> {
    type Output = (Affine, Vec<Affine>);

    #[inline(always)]
    fn with_simd<S: Simd>(self, _simd: S) -> Self::Output {
        self.kernel.fk_one_lane(self.q, self.frames)
    }
}

/// An instruction set for [`StepKernel::fk_batch_on`]. All give the same bits; they differ
/// in speed only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum SimdPath {
    /// One configuration at a time, baseline instructions (every target).
    Baseline,
    /// Four configurations per vector: x86-64-v3 (AVX2).
    Avx2,
    /// Eight configurations per vector: x86-64-v4 (AVX-512).
    Avx512,
}

impl SimdPath {
    /// Every path, slowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Baseline, SimdPath::Avx2, SimdPath::Avx512];

    /// The name [`SIMD_PATH_VAR`] accepts: `baseline`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Baseline => "baseline",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => pulp::x86::V3::try_new().is_some(),
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => pulp::x86::V4::try_new().is_some(),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The paths this CPU can run, slowest first (always starts with `Baseline`).
    pub fn available() -> Vec<SimdPath> {
        Self::ALL.into_iter().filter(|p| p.is_available()).collect()
    }

    /// The fastest path this CPU can run.
    pub fn best() -> SimdPath {
        Self::available().pop().unwrap_or(SimdPath::Baseline)
    }

    /// The path batch FK uses: [`SIMD_PATH_VAR`] if set to a path's name (the best available
    /// at or below it), else [`SimdPath::best`]; decided once per process.
    pub fn selected() -> SimdPath {
        static SELECTED: OnceLock<SimdPath> = OnceLock::new();
        *SELECTED.get_or_init(|| {
            let wanted = std::env::var(SIMD_PATH_VAR).ok();
            Self::ALL
                .into_iter()
                .find(|p| wanted.as_deref() == Some(p.name()))
                .map_or_else(Self::best, Self::supported)
        })
    }

    /// This path if available, else the best available one below it.
    fn supported(self) -> SimdPath {
        Self::ALL
            .into_iter()
            .rev()
            .find(|p| *p <= self && p.is_available())
            .unwrap_or(SimdPath::Baseline)
    }

    /// Runs `op` on this path (which must be available; otherwise on the baseline).
    #[inline]
    fn dispatch<Op: WithSimd>(self, op: Op) -> Op::Output {
        #[cfg(target_arch = "x86_64")]
        match self {
            SimdPath::Avx512 => {
                if let Some(simd) = pulp::x86::V4::try_new() {
                    return Simd::vectorize(simd, op);
                }
            }
            SimdPath::Avx2 => {
                if let Some(simd) = pulp::x86::V3::try_new() {
                    return Simd::vectorize(simd, op);
                }
            }
            SimdPath::Baseline => {}
        }
        Simd::vectorize(pulp::Scalar::new(), op)
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_xoshiro::Xoshiro256PlusPlus;

    /// `count` random configurations of `dof` joints, row-major: mostly within ±4 rad, some
    /// within ±40, and a few beyond the `sin_cos` reduction limit (its fallback lanes).
    pub(crate) fn random_configurations(dof: usize, count: usize, seed: u64) -> Vec<f64> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        (0..dof * count)
            .map(|k| {
                let u: f64 = rng.random_range(-1.0..1.0);
                match k % 101 {
                    0 => 3e6 * u,
                    1..=10 => 40.0 * u,
                    _ => 4.0 * u,
                }
            })
            .collect()
    }

    fn bits(t: &Affine) -> [u64; 12] {
        let mut out = [0; 12];
        for (o, v) in out.iter_mut().zip(t.c.iter().flatten().chain(&t.p)) {
            *o = v.to_bits();
        }
        out
    }

    /// Runs batch FK of `qs` on every path this CPU has and asserts that each pose equals
    /// [`StepKernel::fk`] bit for bit; returns the paths compared (at least the baseline and
    /// the best one; on this CPU's x86-64, AVX2 and AVX-512 where present).
    pub(crate) fn assert_every_available_path_matches_fk(
        kernel: &StepKernel,
        qs: &[f64],
    ) -> Vec<SimdPath> {
        let dof = kernel.steps().len();
        let expect: Vec<[u64; 12]> = qs.chunks_exact(dof).map(|q| bits(&kernel.fk(q))).collect();
        let paths = SimdPath::available();
        assert_eq!(paths.first(), Some(&SimdPath::Baseline));
        assert_eq!(paths.last(), Some(&SimdPath::best()));
        for &path in &paths {
            let mut out = vec![Se3::identity(); expect.len()];
            assert_eq!(kernel.fk_batch_on(path, qs, &mut out), Ok(path));
            for (k, (pose, e)) in out.iter().zip(&expect).enumerate() {
                let q = &qs[k * dof..(k + 1) * dof];
                assert_eq!(bits(&Affine::from_se3(pose)), *e, "{path:?}, q = {q:?}");
            }
        }
        paths
    }

    fn random_step(rng: &mut Xoshiro256PlusPlus, general: bool) -> DhStep {
        let mut u = || rng.random_range(-1.0..1.0);
        // A length of exactly 0 a third of the time (the kernel skips its term).
        let mut length = || {
            let v: f64 = u();
            if v.abs() < 1.0 / 3.0 { 0.0 } else { 0.5 * v }
        };
        let (d, a) = (length(), length());
        let step = if u() > -0.6 {
            DhStep::rotary(u(), d, a, 3.0 * u())
        } else {
            DhStep::prismatic(0.2 * u(), 3.0 * u(), a, 3.0 * u())
        };
        if general {
            let g = Se3::from_rotation_x(u()) * Se3::from_translation([u(), u(), u()].into());
            step.followed_by(Affine::from_se3(&(Se3::from_rotation_z(u()) * g)))
        } else {
            step
        }
    }

    #[test]
    fn every_available_path_equals_single_fk_bit_for_bit_on_random_kernels() {
        // Both forms, 1 to 130 joints (33 and 130: chains longer than the stack scratch's
        // 32 joints, transposed in smaller chunks or, at 130 on AVX-512, one by one),
        // prismatic steps, general products, with and without `post`; 4096 + 13
        // configurations each (rayon tasks, chunks, and a remainder shorter than a vector).
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(15);
        for (case, dof) in [1, 2, 7, 8, 9, 19, 33, 130].into_iter().enumerate() {
            for form in [StepForm::Standard, StepForm::Modified] {
                let steps = (0..dof)
                    .map(|j| random_step(&mut rng, case % 2 == 1 && j % 3 == 1))
                    .collect();
                let frame = |rng: &mut Xoshiro256PlusPlus| {
                    let mut u = || rng.random_range(-1.0..1.0);
                    let t =
                        Se3::from_rotation_y(u()) * Se3::from_translation([u(), u(), u()].into());
                    Affine::from_se3(&(Se3::from_rotation_z(u()) * t))
                };
                let pre = frame(&mut rng);
                let post = (case % 3 != 0).then(|| frame(&mut rng));
                let kernel = StepKernel::new(form, pre, steps, post);
                let qs = random_configurations(dof, 4096 + 13, case as u64);
                let paths = assert_every_available_path_matches_fk(&kernel, &qs);
                assert!(paths.len() >= 2 || SimdPath::best() == SimdPath::Baseline);
            }
        }
    }

    #[test]
    fn the_first_non_finite_value_is_reported_whichever_task_holds_it() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let steps: Vec<DhStep> = (0..3).map(|_| random_step(&mut rng, false)).collect();
        let kernel = StepKernel::new(StepForm::Modified, Affine::IDENTITY, steps, None);
        let configs = 3 * CONFIGS_PER_TASK + 17;
        let mut out = vec![Se3::identity(); configs];
        for bad in [
            [7, 3 * 2000 + 1],
            [3 * 1500, 3 * 3000 + 2],
            [3 * configs - 1, 3 * configs - 2],
        ] {
            let mut qs = random_configurations(3, configs, 5);
            qs[bad[0]] = f64::NAN;
            qs[bad[1]] = f64::NEG_INFINITY;
            for path in SimdPath::available() {
                assert_eq!(
                    kernel.fk_batch_on(path, &qs, &mut out),
                    Err(bad[0].min(bad[1]))
                );
            }
            assert_eq!(first_non_finite(&qs), Some(bad[0].min(bad[1])));
        }
        assert_eq!(first_non_finite(&random_configurations(3, 999, 5)), None);
        assert_eq!(first_non_finite(&[1.0, 2.0, f64::INFINITY]), Some(2));
    }

    #[test]
    fn frames_end_where_fk_ends_and_paths_fall_back_to_what_the_cpu_has() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let steps: Vec<DhStep> = (0..6).map(|_| random_step(&mut rng, false)).collect();
        let kernel = StepKernel::new(StepForm::Standard, Affine::IDENTITY, steps, None);
        let q = random_configurations(6, 1, 9);
        let frames = kernel.frames(&q);
        assert_eq!(frames.len(), 7);
        assert_eq!(frames[0], Affine::IDENTITY);
        assert_eq!(bits(&frames[6]), bits(&kernel.fk(&q)));
        for path in SimdPath::ALL {
            let mut out = [Se3::identity()];
            let used = kernel.fk_batch_on(path, &q, &mut out).expect("finite");
            assert!(
                used <= path && used.is_available(),
                "{path:?} ran as {used:?}"
            );
            assert_eq!(path.is_available(), used == path);
        }
        assert!(SimdPath::selected().is_available());
    }
}
