//! The EM kernels: the E-step (log densities and log-sum-exp, fused per block of samples) and
//! the M-step (weighted moments per component).
//!
//! The E-step walks the data in blocks of [`CHUNK`] samples, in parallel; within a block, a
//! tile of 16 samples is scored against every component's precision factor `Pₖ` with the
//! running sums `(xᵀPₖ)ⱼ` kept in registers (the triangular `x·Pₖ` product of scikit-learn's
//! formula, without writing the `n × d` product out), then normalised over the components
//! with one `exp` per entry. The M-step runs the components in parallel; a component's
//! covariance is the blocked product `DᵀD` of its weighted, centred samples, 2 × 4 entries
//! at a time. Both kernels are entered through `pulp`'s runtime dispatch, so their loops are
//! compiled for AVX-512 and for AVX2 + FMA and chosen by what the CPU has; they use only
//! correctly rounded operations (`mul_add`, `+`, `×`) with a lane layout fixed in the code, so
//! every path, the portable one included, gives the same bits (a test pins this).
//!
//! Every sample's arithmetic is the same whatever block, tile or lane it falls in, and every
//! sum over samples or components runs in a fixed order, so the results are bit-identical
//! whatever the number of threads.

use faer::linalg::matmul::matmul;
use faer::{Accum, MatRef, Par};
use rayon::prelude::*;

use crate::linalg::{LN_2PI, Samples, precision_cholesky};
use crate::{CovarianceType, Gmm, GmmError};

/// A component whose total responsibility falls below this (in samples) is empty and is
/// re-seeded at the worst-explained sample.
pub(crate) const EMPTY_RESPONSIBILITY: f64 = 1e-6;

/// scikit-learn's guard against division by zero in `N_k`.
const NK_FLOOR: f64 = 10.0 * f64::EPSILON;

/// Relative weights below `exp(−500) ≈ 7e-218` are taken as exactly 0. Each is at most
/// 1e-200 of the largest term of its row, so no sum changes, and libm's slow paths for
/// `|t| > 512` (subnormal or underflowing results) are never taken.
const EXP_CUTOFF: f64 = -500.0;

/// `exp(t)` for `t ≤ 0`, or 0 below [`EXP_CUTOFF`].
#[inline(always)]
pub(crate) fn exp_or_zero(t: f64) -> f64 {
    if t < EXP_CUTOFF { 0.0 } else { exp_moderate(t) }
}

/// `exp(t)` for `t ∈ [−700, 700]` to within 2 ulp, branch-free so that loops over it
/// vectorise. Measured: glibc's scalar `exp` took over half of every EM iteration on the
/// paper benchmark (262 144 calls per E-step); this is several times faster.
///
/// Cody–Waite reduction `t = k ln 2 + r`, `|r| ≤ ln2/2`, then a degree-13 Taylor polynomial
/// (truncation error below 5e-18 relative) and `2ᵏ` assembled from its exponent bits. `k` is
/// read from the low bits of the rounded `t·log₂e + 1.5·2⁵²` rather than converted from a
/// float, so the whole function vectorises on AVX2, which has no packed `f64 → i64`.
#[inline(always)]
pub(crate) fn exp_moderate(t: f64) -> f64 {
    const LOG2E: f64 = std::f64::consts::LOG2_E;
    const LN2_HI: f64 = 6.931_471_803_691_238e-1;
    const LN2_LO: f64 = 1.908_214_929_270_587_7e-10;
    // Round-to-nearest by the 1.5·2⁵² trick (exact for |k| < 2⁵¹).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let shifted = t * LOG2E + SHIFT;
    let kf = shifted - SHIFT;
    let r = (t - kf * LN2_HI) - kf * LN2_LO;
    // 1/j! for j = 13 down to 2.
    const C: [f64; 12] = [
        1.0 / 6_227_020_800.0,
        1.0 / 479_001_600.0,
        1.0 / 39_916_800.0,
        1.0 / 3_628_800.0,
        1.0 / 362_880.0,
        1.0 / 40_320.0,
        1.0 / 5_040.0,
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
    ];
    // Plain multiply-add: `mul_add` is a libm call on targets built without FMA.
    let mut p = C[0];
    for &c in &C[1..] {
        p = p * r + c;
    }
    let p = (p * r + 1.0) * r + 1.0;
    // `shifted` lies in [2⁵², 2⁵³), so its mantissa bits minus SHIFT's are k (two's complement).
    let k = shifted.to_bits().wrapping_sub(SHIFT.to_bits());
    let scale = f64::from_bits(k.wrapping_add(1023) << 52);
    p * scale
}

/// Points per vector tile of the E-step: one tile's partial products stay in registers while
/// the kernel walks a component's precision factor (measured on AVX-512: 32 samples spill and
/// take twice as long). A sample's arithmetic does not depend on it.
const TILE: usize = 16;

/// Points per parallel task and per block of the [`Responsibilities`] layout (a whole number
/// of tiles, and of [`LANES`]).
pub(crate) const CHUNK: usize = 128;

/// Points per step of the M-step's covariance kernel (one 512-bit vector, two 256-bit ones):
/// the same on every instruction set, so that the sums, and the bits, are too.
const LANES: usize = 8;

/// Responsibilities `r_ik` in blocks of [`CHUNK`] points, so that the E-step can write them
/// block by block in parallel and the M-step can read one component's values as contiguous
/// runs: block `c` starts at `c·K·CHUNK` and holds, for each component `k` in turn, the
/// responsibilities of its `len_c` points (`len_c = CHUNK` except in the last block).
#[derive(Debug, Clone)]
pub(crate) struct Responsibilities {
    n: usize,
    k: usize,
    data: Vec<f64>,
}

impl Responsibilities {
    fn zeros(n: usize, k: usize) -> Self {
        Self {
            n,
            k,
            data: vec![0.0; n * k],
        }
    }

    /// From a column-major `n × K` matrix.
    pub fn from_column_major(n: usize, k: usize, resp: &[f64]) -> Self {
        let mut out = Self::zeros(n, k);
        for (c, block) in out.data.chunks_mut(k * CHUNK).enumerate() {
            let (i0, len) = (c * CHUNK, block.len() / k);
            for (comp, run) in block.chunks_exact_mut(len).enumerate() {
                run.copy_from_slice(&resp[comp * n + i0..comp * n + i0 + len]);
            }
        }
        out
    }

    /// The responsibilities as a row-major `n × K` matrix (row `i` sums to 1).
    pub fn to_row_major(&self) -> Vec<f64> {
        let (n, k) = (self.n, self.k);
        let mut out = vec![0.0; n * k];
        for (c, block) in self.data.chunks(k * CHUNK).enumerate() {
            let len = block.len() / k;
            for (comp, run) in block.chunks_exact(len).enumerate() {
                for (l, &v) in run.iter().enumerate() {
                    out[(c * CHUNK + l) * k + comp] = v;
                }
            }
        }
        out
    }

    /// Component `comp`'s responsibilities, block by block in point order: `(first point, run)`.
    fn component(&self, comp: usize) -> impl Iterator<Item = (usize, &[f64])> + '_ {
        self.data
            .chunks(self.k * CHUNK)
            .enumerate()
            .map(move |(c, block)| {
                let len = block.len() / self.k;
                (c * CHUNK, &block[comp * len..(comp + 1) * len])
            })
    }
}

/// Buffers of the E-step, allocated once per fit.
pub(crate) struct EStepBuffers {
    /// The responsibilities (valid after [`e_step`]).
    pub resp: Responsibilities,
    /// Per-sample `ln p(xᵢ)` (valid after [`e_step`]).
    pub lse: Vec<f64>,
    /// Per task: one tile of samples (`d × TILE`) and of weighted log densities
    /// (`K × TILE`).
    tiles: Vec<f64>,
    /// Per component: `(µₖᵀ Pₖ)_j` for `j < d`, then `ln πₖ + ln|Pₖ| − ½ d ln 2π`.
    consts: Vec<f64>,
}

impl EStepBuffers {
    pub fn new(n: usize, d: usize, k: usize) -> Self {
        Self {
            resp: Responsibilities::zeros(n, k),
            lse: vec![0.0; n],
            tiles: vec![0.0; n.div_ceil(CHUNK) * (d + k) * TILE],
            consts: vec![0.0; k * (d + 1)],
        }
    }
}

/// Squared Mahalanobis distances `‖(x − µ)ᵀ P‖²` of one tile of samples (`x[a][l]`:
/// coordinate `a` of sample `l`) under an upper triangular precision factor `P` (column-major)
/// with `c = µᵀ P`, formed as `Σⱼ ((xᵀ P)ⱼ − cⱼ)²`: scikit-learn's formula, two columns of
/// `P` at a time so that the 2 × 4 running sums of 4 lanes hide the FMA latency.
#[inline(always)]
fn mahalanobis_full<const TILE: usize>(
    x: &[[f64; TILE]],
    p: &[f64],
    c: &[f64],
    d: usize,
) -> [f64; TILE] {
    let mut ss = [0.0; TILE];
    let mut j = 0;
    while j < d {
        let pair = j + 1 < d;
        let (mut y0, mut y1) = ([0.0; TILE], [0.0; TILE]);
        let p0 = &p[j * d..j * d + j + 1];
        if pair {
            let p1 = &p[(j + 1) * d..(j + 1) * d + j + 2];
            for (xa, (&u, &v)) in x.iter().zip(p0.iter().zip(p1)) {
                for l in 0..TILE {
                    y0[l] = xa[l].mul_add(u, y0[l]);
                    y1[l] = xa[l].mul_add(v, y1[l]);
                }
            }
            let (xa, v) = (&x[j + 1], p1[j + 1]);
            for l in 0..TILE {
                y1[l] = xa[l].mul_add(v, y1[l]);
            }
        } else {
            for (xa, &u) in x.iter().zip(p0) {
                for l in 0..TILE {
                    y0[l] = xa[l].mul_add(u, y0[l]);
                }
            }
        }
        for l in 0..TILE {
            let t = y0[l] - c[j];
            ss[l] = t.mul_add(t, ss[l]);
        }
        if pair {
            for l in 0..TILE {
                let t = y1[l] - c[j + 1];
                ss[l] = t.mul_add(t, ss[l]);
            }
        }
        j += if pair { 2 } else { 1 };
    }
    ss
}

/// Squared Mahalanobis distances of one tile under a diagonal precision factor.
#[inline(always)]
fn mahalanobis_diagonal<const TILE: usize>(
    x: &[[f64; TILE]],
    p: &[f64],
    mean: &[f64],
    d: usize,
) -> [f64; TILE] {
    let mut ss = [0.0; TILE];
    for (j, xj) in x.iter().enumerate().take(d) {
        let (mj, pj) = (mean[j], p[j * d + j]);
        for l in 0..TILE {
            let t = (xj[l] - mj) * pj;
            ss[l] = t.mul_add(t, ss[l]);
        }
    }
    ss
}

/// The E-step of one block of samples: weighted log densities tile by tile, then log-sum-exp
/// over the components for each sample (one `exp` per entry), written as responsibilities.
struct EStepBlock<'a> {
    gmm: &'a Gmm,
    s: &'a Samples,
    consts: &'a [f64],
    /// First sample of the block.
    i0: usize,
    scratch: &'a mut [f64],
    lse: &'a mut [f64],
    /// The block of [`Responsibilities`]: `K` runs of `lse.len()` values.
    resp: &'a mut [f64],
}

/// An [`EStepBlock`] with its tile width.
struct Tiled<'a, const TILE: usize>(EStepBlock<'a>);

impl<const TILE: usize> pulp::WithSimd for Tiled<'_, TILE> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.0.run::<TILE>();
    }
}

impl EStepBlock<'_> {
    /// Runs on AVX-512, on AVX2 + FMA or lane by lane, whichever the CPU has (same bits).
    fn dispatch(self) {
        pulp::Arch::new().dispatch(Tiled::<TILE>(self));
    }

    #[inline(always)]
    fn run<const TILE: usize>(self) {
        let Self {
            gmm,
            s,
            consts,
            i0,
            scratch,
            lse,
            resp,
        } = self;
        let (d, k, len) = (s.d, gmm.n_components(), lse.len());
        let (xt, wt) = scratch.split_at_mut(d * TILE);
        for l0 in (0..len).step_by(TILE) {
            let tl = TILE.min(len - l0);
            for (a, row) in xt.chunks_exact_mut(TILE).enumerate() {
                row[..tl].copy_from_slice(&s.col(a)[i0 + l0..i0 + l0 + tl]);
                row[tl..].fill(0.0);
            }
            let x = xt.as_chunks::<TILE>().0;
            let w = wt.as_chunks_mut::<TILE>().0;
            for (comp, (wk, ck)) in w.iter_mut().zip(consts.chunks_exact(d + 1)).enumerate() {
                let p = gmm.prec_chol_unchecked(comp);
                let ss = match gmm.covariance_type() {
                    CovarianceType::Full => mahalanobis_full(x, p, &ck[..d], d),
                    CovarianceType::Diagonal => {
                        mahalanobis_diagonal(x, p, gmm.mean_unchecked(comp), d)
                    }
                };
                let c = ck[d];
                for l in 0..TILE {
                    wk[l] = c - 0.5 * ss[l];
                }
            }
            let mut m = [f64::NEG_INFINITY; TILE];
            for wk in w.iter() {
                for l in 0..TILE {
                    m[l] = m[l].max(wk[l]);
                }
            }
            let mut sum = [0.0; TILE];
            for wk in w.iter_mut() {
                for l in 0..TILE {
                    wk[l] = exp_or_zero(wk[l] - m[l]);
                    sum[l] += wk[l];
                }
            }
            let mut inv = [0.0; TILE];
            for l in 0..TILE {
                inv[l] = 1.0 / sum[l];
            }
            for (wk, run) in w.iter().zip(resp.chunks_exact_mut(len)) {
                for ((o, &e), &iv) in run[l0..l0 + tl].iter_mut().zip(wk).zip(&inv) {
                    *o = e * iv;
                }
            }
            for l in 0..tl {
                if m[l] == f64::NEG_INFINITY {
                    // Zero density under every component: no information, share equally.
                    for run in resp.chunks_exact_mut(len) {
                        run[l0 + l] = 1.0 / k as f64;
                    }
                    lse[l0 + l] = f64::NEG_INFINITY;
                } else {
                    lse[l0 + l] = m[l] + sum[l].ln();
                }
            }
        }
    }
}

/// E-step: fills `buf.resp` with the responsibilities and `buf.lse` with the per-sample
/// log-likelihoods `ln p(xᵢ)`.
///
/// Blocks of [`CHUNK`] samples run in parallel; every sample's arithmetic is the same whatever
/// block or lane it falls in, so the result does not depend on the number of threads.
pub(crate) fn e_step(gmm: &Gmm, s: &Samples, buf: &mut EStepBuffers) {
    let (n, d, k) = (s.n, s.d, gmm.n_components());
    debug_assert_eq!(buf.lse.len(), n);
    let half_d_ln2pi = 0.5 * d as f64 * LN_2PI;
    for (comp, ck) in buf.consts.chunks_exact_mut(d + 1).enumerate() {
        let (mean, p) = (gmm.mean_unchecked(comp), gmm.prec_chol_unchecked(comp));
        for (j, cj) in ck[..d].iter_mut().enumerate() {
            *cj = (0..=j).map(|a| mean[a] * p[j * d + a]).sum();
        }
        ck[d] = gmm.weights()[comp].ln() + gmm.log_det_prec_unchecked(comp) - half_d_ln2pi;
    }
    let consts = &buf.consts;
    buf.tiles
        .par_chunks_mut((d + k) * TILE)
        .zip(buf.lse.par_chunks_mut(CHUNK))
        .zip(buf.resp.data.par_chunks_mut(k * CHUNK))
        .enumerate()
        .for_each(|(c, ((scratch, lse), resp))| {
            EStepBlock {
                gmm,
                s,
                consts,
                i0: c * CHUNK,
                scratch,
                lse,
                resp,
            }
            .dispatch();
        });
}

/// Per-sample log-likelihoods `ln p(xᵢ)`.
pub(crate) fn log_likelihoods(gmm: &Gmm, s: &Samples) -> Vec<f64> {
    let mut buf = EStepBuffers::new(s.n, s.d, gmm.n_components());
    e_step(gmm, s, &mut buf);
    buf.lse
}

/// Mean of a slice, summed in order.
pub(crate) fn mean_in_order(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Running sums of the M-step: 16 of them, fed lane by lane, so that the additions of a long
/// sum are independent; the lane a sample falls in depends only on its place in its block.
type Acc16 = [f64; 16];

/// `acc[q] += r·(x − m)²` over a run.
#[inline(always)]
fn centred_square_acc(acc: &mut Acc16, r: &[f64], x: &[f64], m: f64) {
    let (rc, rt) = r.as_chunks::<16>();
    let (xc, xt) = x[..r.len()].as_chunks::<16>();
    for (a, b) in rc.iter().zip(xc) {
        for q in 0..16 {
            let t = b[q] - m;
            acc[q] = (a[q] * t).mul_add(t, acc[q]);
        }
    }
    for (q, (a, b)) in rt.iter().zip(xt).enumerate() {
        let t = b - m;
        acc[q] = (a * t).mul_add(t, acc[q]);
    }
}

/// The total of 16 running sums, added pairwise in a fixed order.
#[inline(always)]
fn reduce16(mut acc: Acc16) -> f64 {
    let mut w = 16;
    while w > 1 {
        w /= 2;
        for i in 0..w {
            acc[i] += acc[i + w];
        }
    }
    acc[0]
}

/// Rows of the weighted, centred data of one block, padded to a multiple of 4 (zero rows).
fn padded_dim(d: usize) -> usize {
    d.div_ceil(4) * 4
}

/// Buffers of the M-step, allocated once per fit.
pub(crate) struct MStepBuffers {
    /// `n` ones: the column whose weighted sum is `Nₖ`.
    ones: Vec<f64>,
    /// Per component: `Nₖ` (with scikit-learn's floor; the raw sum if empty), the mean (`d`), the row-major covariance (`d × d`).
    moments: Vec<f64>,
    /// Per component: a block of weighted, centred samples (`dₚ × CHUNK`, rows `≥ d` stay 0),
    /// the square roots of its responsibilities (`CHUNK`) and the covariance sums (`dₚ × dₚ`
    /// entries of [`LANES`] lanes, added across lanes once at the end), `dₚ` = [`padded_dim`].
    scratch: Vec<f64>,
}

impl MStepBuffers {
    pub fn new(n: usize, d: usize, k: usize) -> Self {
        let dp = padded_dim(d);
        Self {
            ones: vec![1.0; n],
            moments: vec![0.0; k * (1 + d + d * d)],
            scratch: vec![0.0; k * ((dp + 1) * CHUNK + dp * dp * LANES)],
        }
    }
}

/// One component's M-step: `Nₖ`, the mean, and the covariance `(Rₖ ∘ D)ᵀ D / Nₖ + reg·I` of the
/// centred data `D`, a blocked `DᵀD` over [`CHUNK`] samples at a time with 2 × 4 tiles of
/// 4-lane sums. An empty component gets `Nₖ` only (its mean and covariance are left as they
/// are and replaced by the re-seed).
struct ComponentMStep<'a> {
    s: &'a Samples,
    resp: &'a Responsibilities,
    comp: usize,
    cov_type: CovarianceType,
    reg_covar: f64,
    /// [`MStepBuffers::ones`].
    ones: &'a [f64],
    moments: &'a mut [f64],
    scratch: &'a mut [f64],
}

/// A [`ComponentMStep`] with the [`Fma`] its covariance kernel uses.
struct WithFma<'a, F>(ComponentMStep<'a>, F);

impl<F: Fma> pulp::WithSimd for WithFma<'_, F> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
        self.0.run(self.1);
    }
}

impl ComponentMStep<'_> {
    /// Runs on AVX-512 or AVX2 + FMA when the CPU has them, lane by lane otherwise (same bits).
    fn dispatch(self) {
        #[cfg(target_arch = "x86_64")]
        if let Some(v4) = pulp::x86::V4::try_new() {
            return pulp::Simd::vectorize(v4, WithFma(self, v4));
        }
        #[cfg(target_arch = "x86_64")]
        if let Some(v3) = pulp::x86::V3::try_new() {
            return pulp::Simd::vectorize(v3, WithFma(self, v3));
        }
        pulp::Simd::vectorize(pulp::Scalar, WithFma(self, PortableFma));
    }

    #[inline(always)]
    fn run(self, fma: impl Fma) {
        let Self {
            s,
            resp,
            comp,
            cov_type,
            reg_covar,
            ones,
            moments,
            scratch,
        } = self;
        let (d, dp) = (s.d, padded_dim(s.d));
        let runs = || resp.component(comp);
        // Σᵢ rᵢ (column 0, of ones) and Σᵢ rᵢ xᵢⱼ (column 1 + j), four columns at a time.
        let col = |j: usize| {
            if (1..=d).contains(&j) {
                s.col(j - 1)
            } else {
                ones
            }
        };
        for g0 in (0..=d).step_by(4) {
            let sums = weighted_sums(
                fma,
                resp,
                comp,
                [col(g0), col(g0 + 1), col(g0 + 2), col(g0 + 3)],
            );
            for (m, v) in moments[g0..(g0 + 4).min(d + 1)].iter_mut().zip(sums) {
                *m = v;
            }
        }
        let nk_raw = moments[0];
        if is_empty(nk_raw) {
            return;
        }
        let nk = nk_raw + NK_FLOOR;
        moments[0] = nk;
        let (mean, cov) = moments[1..].split_at_mut(d);
        for mj in mean.iter_mut() {
            *mj /= nk;
        }
        let (dm, rest) = scratch.split_at_mut(dp * CHUNK);
        let (sq, sums) = rest.split_at_mut(CHUNK);
        let sums = sums.as_chunks_mut::<LANES>().0;
        sums.fill([0.0; LANES]);
        match cov_type {
            CovarianceType::Full => {
                for (i0, r) in runs() {
                    let len = r.len();
                    let steps = len.div_ceil(LANES);
                    for (o, &w) in sq.iter_mut().zip(r) {
                        *o = w.sqrt();
                    }
                    for (j, row) in dm.chunks_exact_mut(CHUNK).take(d).enumerate() {
                        let (xj, mj) = (&s.col(j)[i0..i0 + len], mean[j]);
                        for ((o, &xv), &w) in row.iter_mut().zip(xj).zip(sq.iter()) {
                            *o = w * (xv - mj);
                        }
                        row[len..steps * LANES].fill(0.0);
                    }
                    let rows = dm.as_chunks::<LANES>().0;
                    for a0 in (0..d).step_by(2) {
                        for b0 in (0..=a0 + 1).step_by(4) {
                            let acc = fma.tile_2x4(rows, a0, b0, steps);
                            for (t, v) in acc.iter().enumerate() {
                                let cell = &mut sums[(a0 + t / 4) * dp + b0 + t % 4];
                                *cell = fma.add(*cell, *v);
                            }
                        }
                    }
                }
                let inv = 1.0 / nk;
                for a in 0..d {
                    for b in 0..=a {
                        let v = reduce8(sums[a * dp + b]) * inv;
                        cov[a * d + b] = v;
                        cov[b * d + a] = v;
                    }
                    cov[a * d + a] += reg_covar;
                }
            }
            CovarianceType::Diagonal => {
                cov.fill(0.0);
                for j in 0..d {
                    let (col, mut acc) = (s.col(j), [0.0; 16]);
                    for (i0, r) in runs() {
                        centred_square_acc(&mut acc, r, &col[i0..], mean[j]);
                    }
                    cov[j * d + j] = reduce16(acc) / nk + reg_covar;
                }
            }
        }
    }
}

/// A fused multiply-add `a·b + c` on [`LANES`] lanes, each rounded once: the operation of the
/// covariance kernel, spelled out per instruction set because the compiler does not find the
/// vector form of [`tile_2x4`] on its own (measured: it vectorised across the tile instead of
/// the lanes). Every implementation gives the same bits.
trait Fma: Copy {
    fn fma(self, a: [f64; LANES], b: [f64; LANES], c: [f64; LANES]) -> [f64; LANES];
    /// `a + b` lane by lane.
    fn add(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES];
    /// The covariance tile [`tile_2x4`]; an instruction set may run its lanes in another
    /// order of registers, each lane's sums unchanged.
    #[inline(always)]
    fn tile_2x4(
        self,
        rows: &[[f64; LANES]],
        a0: usize,
        b0: usize,
        steps: usize,
    ) -> [[f64; LANES]; 8] {
        tile_2x4(self, rows, a0, b0, steps)
    }
}

/// [`Fma`] lane by lane (`f64::mul_add`).
#[derive(Clone, Copy)]
struct PortableFma;

impl Fma for PortableFma {
    #[inline(always)]
    fn fma(self, a: [f64; LANES], b: [f64; LANES], c: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|q| a[q].mul_add(b[q], c[q]))
    }
    #[inline(always)]
    fn add(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        std::array::from_fn(|q| a[q] + b[q])
    }
}

/// [`Fma`] as two AVX2 instructions.
#[cfg(target_arch = "x86_64")]
impl Fma for pulp::x86::V3 {
    #[inline(always)]
    fn fma(self, a: [f64; LANES], b: [f64; LANES], c: [f64; LANES]) -> [f64; LANES] {
        let [a0, a1]: [pulp::f64x4; 2] = pulp::cast(a);
        let [b0, b1]: [pulp::f64x4; 2] = pulp::cast(b);
        let [c0, c1]: [pulp::f64x4; 2] = pulp::cast(c);
        pulp::cast([
            self.mul_add_f64x4(a0, b0, c0),
            self.mul_add_f64x4(a1, b1, c1),
        ])
    }
    #[inline(always)]
    fn add(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        let [a0, a1]: [pulp::f64x4; 2] = pulp::cast(a);
        let [b0, b1]: [pulp::f64x4; 2] = pulp::cast(b);
        pulp::cast([self.add_f64x4(a0, b0), self.add_f64x4(a1, b1)])
    }
    /// The tile in two passes, lanes 0–3 and then 4–7: its 8 sums of 8 lanes at once are 16
    /// of AVX2's 16 registers, and their spills had made the M-step twice the E-step's time
    /// (`perf annotate` on a Zen 3 EPYC). One pass holds 8 sums and the 6 inputs.
    #[inline(always)]
    fn tile_2x4(
        self,
        rows: &[[f64; LANES]],
        a0: usize,
        b0: usize,
        steps: usize,
    ) -> [[f64; LANES]; 8] {
        const STRIDE: usize = CHUNK / LANES;
        let half: &[[pulp::f64x4; 2]] = pulp::bytemuck::cast_slice(rows);
        let (xa0, xa1) = (
            &half[a0 * STRIDE..][..steps],
            &half[(a0 + 1) * STRIDE..][..steps],
        );
        let (xb0, xb1) = (
            &half[b0 * STRIDE..][..steps],
            &half[(b0 + 1) * STRIDE..][..steps],
        );
        let (xb2, xb3) = (
            &half[(b0 + 2) * STRIDE..][..steps],
            &half[(b0 + 3) * STRIDE..][..steps],
        );
        let mut out = [[[0.0; 4]; 2]; 8];
        for h in 0..2 {
            let mut acc = [self.splat_f64x4(0.0); 8];
            for t in 0..steps {
                let (a0v, a1v) = (xa0[t][h], xa1[t][h]);
                let (b0v, b1v, b2v, b3v) = (xb0[t][h], xb1[t][h], xb2[t][h], xb3[t][h]);
                acc[0] = self.mul_add_f64x4(a0v, b0v, acc[0]);
                acc[1] = self.mul_add_f64x4(a0v, b1v, acc[1]);
                acc[2] = self.mul_add_f64x4(a0v, b2v, acc[2]);
                acc[3] = self.mul_add_f64x4(a0v, b3v, acc[3]);
                acc[4] = self.mul_add_f64x4(a1v, b0v, acc[4]);
                acc[5] = self.mul_add_f64x4(a1v, b1v, acc[5]);
                acc[6] = self.mul_add_f64x4(a1v, b2v, acc[6]);
                acc[7] = self.mul_add_f64x4(a1v, b3v, acc[7]);
            }
            for (o, v) in out.iter_mut().zip(acc) {
                o[h] = pulp::cast(v);
            }
        }
        pulp::cast(out)
    }
}

/// [`Fma`] as one AVX-512 instruction.
#[cfg(target_arch = "x86_64")]
impl Fma for pulp::x86::V4 {
    #[inline(always)]
    fn fma(self, a: [f64; LANES], b: [f64; LANES], c: [f64; LANES]) -> [f64; LANES] {
        pulp::cast(self.mul_add_f64x8(pulp::cast(a), pulp::cast(b), pulp::cast(c)))
    }
    #[inline(always)]
    fn add(self, a: [f64; LANES], b: [f64; LANES]) -> [f64; LANES] {
        pulp::cast(self.add_f64x8(pulp::cast(a), pulp::cast(b)))
    }
}

/// The 2 × 4 block of `DᵀD` at rows `a0, a0 + 1` and columns `b0 .. b0 + 4` over the first
/// `steps` vectors of one block of `D` (row `r` of `D` is `rows[r·CHUNK/LANES ..]`), as 8
/// running sums of [`LANES`] lanes.
#[inline(always)]
fn tile_2x4(
    f: impl Fma,
    rows: &[[f64; LANES]],
    a0: usize,
    b0: usize,
    steps: usize,
) -> [[f64; LANES]; 8] {
    const STRIDE: usize = CHUNK / LANES;
    let row = |r: usize| &rows[r * STRIDE..r * STRIDE + steps];
    let (xa0, xa1) = (row(a0), row(a0 + 1));
    let (xb0, xb1, xb2, xb3) = (row(b0), row(b0 + 1), row(b0 + 2), row(b0 + 3));
    let mut acc = [[0.0; LANES]; 8];
    for t in 0..steps {
        let (a0v, a1v) = (xa0[t], xa1[t]);
        let (b0v, b1v, b2v, b3v) = (xb0[t], xb1[t], xb2[t], xb3[t]);
        acc[0] = f.fma(a0v, b0v, acc[0]);
        acc[1] = f.fma(a0v, b1v, acc[1]);
        acc[2] = f.fma(a0v, b2v, acc[2]);
        acc[3] = f.fma(a0v, b3v, acc[3]);
        acc[4] = f.fma(a1v, b0v, acc[4]);
        acc[5] = f.fma(a1v, b1v, acc[5]);
        acc[6] = f.fma(a1v, b2v, acc[6]);
        acc[7] = f.fma(a1v, b3v, acc[7]);
    }
    acc
}

/// `Σᵢ rᵢ·cᵢ` for four columns `c` at once over component `comp`'s runs of responsibilities
/// (`cols` indexed by sample), in [`LANES`] lanes per column (a sample's lane is its place in
/// its block modulo [`LANES`]), the lanes added at the end in a fixed order.
#[inline(always)]
fn weighted_sums(f: impl Fma, resp: &Responsibilities, comp: usize, cols: [&[f64]; 4]) -> [f64; 4] {
    let mut acc = [[0.0; LANES]; 4];
    for (i0, r) in resp.component(comp) {
        let (rc, rt) = r.as_chunks::<LANES>();
        let xs: [&[f64]; 4] = std::array::from_fn(|g| &cols[g][i0..i0 + r.len()]);
        let xc: [&[[f64; LANES]]; 4] = std::array::from_fn(|g| xs[g].as_chunks::<LANES>().0);
        for (t, rv) in rc.iter().enumerate() {
            for g in 0..4 {
                acc[g] = f.fma(*rv, xc[g][t], acc[g]);
            }
        }
        for (q, &rv) in rt.iter().enumerate() {
            for g in 0..4 {
                acc[g][q] = rv.mul_add(xs[g][rc.len() * LANES + q], acc[g][q]);
            }
        }
    }
    acc.map(reduce8)
}

/// The total of [`LANES`] lanes, added pairwise in a fixed order.
#[inline(always)]
fn reduce8(v: [f64; LANES]) -> f64 {
    ((v[0] + v[1]) + (v[2] + v[3])) + ((v[4] + v[5]) + (v[6] + v[7]))
}

/// Whether a component with total responsibility `nk` is empty (NaN counts as empty).
fn is_empty(nk: f64) -> bool {
    nk.partial_cmp(&EMPTY_RESPONSIBILITY) != Some(std::cmp::Ordering::Greater)
}

/// Everything the M-step needs besides the data and the responsibilities.
pub(crate) struct MStepConfig<'a> {
    pub cov_type: CovarianceType,
    pub reg_covar: f64,
    /// How badly each sample is explained (higher = worse); empty components are re-seeded
    /// at the worst samples.
    pub badness: &'a [f64],
    /// Row-major `d × d` covariance given to a re-seeded component.
    pub reseed_cov: &'a [f64],
}

/// M-step: new weights, means and (regularised) covariances from responsibilities. Returns
/// the model and how many components were re-seeded.
///
/// Components run in parallel; each one's sums run in a fixed order, so the result does not
/// depend on the number of threads.
pub(crate) fn m_step(
    s: &Samples,
    resp: &Responsibilities,
    cfg: &MStepConfig<'_>,
    buf: &mut MStepBuffers,
) -> Result<(Gmm, usize), GmmError> {
    let (n, d, k) = (s.n, s.d, resp.k);
    let dp = padded_dim(d);
    let per = 1 + d + d * d;
    buf.moments
        .par_chunks_mut(per)
        .zip(
            buf.scratch
                .par_chunks_mut((dp + 1) * CHUNK + dp * dp * LANES),
        )
        .enumerate()
        .for_each(|(comp, (moments, scratch))| {
            ComponentMStep {
                s,
                resp,
                comp,
                cov_type: cfg.cov_type,
                reg_covar: cfg.reg_covar,
                ones: &buf.ones,
                moments,
                scratch,
            }
            .dispatch();
        });

    let empty: Vec<usize> = (0..k).filter(|&c| is_empty(buf.moments[c * per])).collect();
    if !empty.is_empty() {
        // Re-seed empty components, in component order, at the worst-explained samples.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| {
            cfg.badness[b]
                .partial_cmp(&cfg.badness[a])
                .unwrap_or(std::cmp::Ordering::Equal)
                .then(a.cmp(&b))
        });
        for (slot, &c) in empty.iter().enumerate() {
            let m = &mut buf.moments[c * per..(c + 1) * per];
            m[0] = 1.0;
            s.row_into(order[slot % n], &mut m[1..1 + d]);
            m[1 + d..].copy_from_slice(cfg.reseed_cov);
        }
    }
    let nk = |c: usize| buf.moments[c * per];
    let total: f64 = (0..k).map(nk).sum();
    let weights: Vec<f64> = (0..k).map(|c| nk(c) / total).collect();
    let mut means = Vec::with_capacity(k * d);
    let mut covs = Vec::with_capacity(k * d * d);
    for m in buf.moments.chunks_exact(per) {
        means.extend_from_slice(&m[1..1 + d]);
        covs.extend_from_slice(&m[1 + d..]);
    }
    let precs: Vec<Option<(Vec<f64>, f64)>> = covs
        .par_chunks(d * d)
        .map(|c| precision_cholesky(c, d))
        .collect();
    let mut prec_chol = Vec::with_capacity(k * d * d);
    let mut log_det_prec = Vec::with_capacity(k);
    for (c, p) in precs.into_iter().enumerate() {
        match p {
            Some((p, l)) => {
                prec_chol.extend_from_slice(&p);
                log_det_prec.push(l);
            }
            None => {
                return Err(GmmError::SingularCovariance {
                    component: c,
                    reg_covar: cfg.reg_covar,
                });
            }
        }
    }
    Ok((
        Gmm::from_raw(
            cfg.cov_type,
            d,
            weights,
            means,
            covs,
            prec_chol,
            log_det_prec,
        ),
        empty.len(),
    ))
}

/// The sample covariance of the data (row-major `d × d`, divided by `n`).
pub(crate) fn data_covariance(s: &Samples) -> Vec<f64> {
    let (n, d) = (s.n, s.d);
    let mut centred = vec![0.0; n * d];
    for j in 0..d {
        let m = mean_in_order(s.col(j));
        for (o, &v) in centred[j * n..(j + 1) * n].iter_mut().zip(s.col(j)) {
            *o = v - m;
        }
    }
    let cm = MatRef::from_column_major_slice(&centred, n, d);
    let mut out = faer::Mat::<f64>::zeros(d, d);
    matmul(
        out.as_mut(),
        Accum::Replace,
        cm.transpose(),
        cm,
        1.0 / n as f64,
        Par::Seq,
    );
    let mut cov = vec![0.0; d * d];
    for a in 0..d {
        for b in 0..d {
            cov[a * d + b] = 0.5 * (out[(a, b)] + out[(b, a)]);
        }
    }
    cov
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std_to_two_ulp() {
        let mut worst = 0.0f64;
        for i in 0..=2_000_000 {
            let t = -600.0 + 1200.0 * i as f64 / 2_000_000.0;
            let (got, want) = (exp_moderate(t), t.exp());
            worst = worst.max(((got - want) / want).abs());
        }
        assert!(worst < 4.5e-16, "worst relative error {worst:e}");
        assert_eq!(exp_moderate(0.0), 1.0);
        assert_eq!(exp_or_zero(-501.0), 0.0);
    }

    fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        // The covariance tile.
        let steps = CHUNK / LANES;
        let rows: Vec<[f64; LANES]> = (0..6 * steps)
            .map(|i| std::array::from_fn(|q| ((i * LANES + q) as f64 * 0.37).sin()))
            .collect();
        let flat = |t: [[f64; LANES]; 8]| t.concat();
        let portable = flat(tile_2x4(PortableFma, &rows, 0, 2, steps));
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(v3) = pulp::x86::V3::try_new() {
                assert_eq!(
                    bits(&flat(v3.tile_2x4(&rows, 0, 2, steps))),
                    bits(&portable)
                );
            }
            if let Some(v4) = pulp::x86::V4::try_new() {
                assert_eq!(
                    bits(&flat(v4.tile_2x4(&rows, 0, 2, steps))),
                    bits(&portable)
                );
            }
        }
        // The E-step of one block (d = 5: an unpaired precision column; 37 samples: a partial
        // tile), dispatched against the portable path.
        let (d, n, k) = (5, 37, 3);
        let data: Vec<f64> = (0..n * d).map(|i| (i as f64 * 0.61).cos()).collect();
        let s = Samples::from_row_major(&data, d, "data").expect("samples");
        let mut covs = Vec::new();
        for c in 0..k {
            for a in 0..d {
                for b in 0..d {
                    covs.push(if a == b { 0.5 + 0.1 * c as f64 } else { 0.05 });
                }
            }
        }
        let means: Vec<f64> = (0..k * d).map(|i| (i as f64 * 0.3).sin()).collect();
        let gmm = Gmm::from_parts(CovarianceType::Full, d, vec![0.2, 0.3, 0.5], means, covs)
            .expect("model");
        let run = |portable: bool| {
            let mut buf = EStepBuffers::new(n, d, k);
            e_step(&gmm, &s, &mut buf);
            let consts = buf.consts.clone();
            let (mut lse, mut resp) = (vec![0.0; n], vec![0.0; n * k]);
            let blk = EStepBlock {
                gmm: &gmm,
                s: &s,
                consts: &consts,
                i0: 0,
                scratch: &mut buf.tiles,
                lse: &mut lse,
                resp: &mut resp,
            };
            if portable {
                pulp::Simd::vectorize(pulp::Scalar, Tiled::<TILE>(blk));
            } else {
                blk.dispatch();
            }
            assert_eq!(bits(&lse), bits(&buf.lse));
            (lse, resp)
        };
        let (a, b) = (run(true), run(false));
        assert_eq!(bits(&a.0), bits(&b.0));
        assert_eq!(bits(&a.1), bits(&b.1));
    }
}
