//! Tensor contraction kernels: one dimension at a time, slowest dimension first.
//!
//! A tensor of shape `[q₀, q₁, …, q_{n−1}, m]` (row-major) is contracted over its first
//! (slowest) dimension with a basis vector `b` of length `q₀`:
//! `y[e] = Σᵢ bᵢ · x[i·S + e]` with `S = len/q₀`. Every weight is touched once with one
//! multiply-add, and the streams are processed in cache-sized blocks. Derivatives use forward
//! mode over the contraction: the value tensor and the tensors of each derivative are carried
//! along and several bases are applied to one source in a single pass.
//!
//! The kernels are register-blocked (a block of outputs is summed over every source row in
//! registers, then stored once), written in explicit SIMD vectors and compiled per instruction
//! set with pulp's runtime dispatch (AVX-512, AVX2 + FMA, or the baseline). Every element is
//! `y = b₀·x₀`, then `y = fma(bᵢ, xᵢ, y)` for `i = 1, 2, …` in that order: a fused
//! multiply-add is correctly rounded wherever it runs (one vector instruction with AVX2 or
//! AVX-512, `f64::mul_add` in the baseline and in the tails), so every path and every block
//! width gives the same bits. Against the unfused sum `b₀·x₀ + b₁·x₁ + …` the result differs
//! only by rounding (the fused form rounds once per term instead of twice). On a CPU without
//! FMA instructions (none of pulp's vector paths apply there) `f64::mul_add` is the C library's
//! `fma`: the same bits, at the cost of a call per multiply-add.

use pulp::Simd;

/// Vectors per register block of the one-basis kernel (four accumulators: independent chains
/// that hide the fused multiply-add latency; 32 f64 with AVX-512).
const BLOCK_ONE: usize = 4;
/// Vectors per register block when two or three bases share one source (8 or 12 accumulators).
const BLOCK_MULTI: usize = 4;

/// `y = Σᵢ b[i] · x[i·S..(i+1)·S]` with `S = y.len()`, for several bases at once: for each `r`,
/// the result for `bases[r]` goes to `dst[slots[r]·S..(slots[r]+1)·S]`.
///
/// Register-blocked: a block of output elements is accumulated over all `q` source rows in
/// registers and stored once, so each weight is loaded once and each output written once
/// (the sum runs `b₀·x₀`, then `fma(bᵢ, xᵢ, ·)` for `i = 1, 2, …`, for every element, whatever
/// the block width or instruction set: results are bit-identical across them).
#[inline(always)]
pub(crate) fn contract_multi<S: Simd>(
    simd: S,
    x: &[f64],
    bases: &[&[f64]],
    dst: &mut [f64],
    slots: &[usize],
    s_len: usize,
) {
    debug_assert_eq!(x.len(), bases[0].len() * s_len);
    match (bases, slots) {
        ([b0], [s0]) => multi_kernel::<S, 1, BLOCK_ONE>(simd, x, [b0], dst, [*s0], s_len),
        ([b0, b1], [s0, s1]) => {
            multi_kernel::<S, 2, BLOCK_MULTI>(simd, x, [b0, b1], dst, [*s0, *s1], s_len)
        }
        ([b0, b1, b2], [s0, s1, s2]) => {
            multi_kernel::<S, 3, BLOCK_MULTI>(simd, x, [b0, b1, b2], dst, [*s0, *s1, *s2], s_len)
        }
        _ => {
            for (b, &slot) in bases.iter().zip(slots) {
                multi_kernel::<S, 1, BLOCK_ONE>(simd, x, [b], dst, [slot], s_len);
            }
        }
    }
}

/// The sums of `U` vectors of output elements starting at `e`, for each of `R` bases, over all
/// `q` source rows of `x` (row stride `s_len`): the register block of the kernels. `Q` is `q`
/// when the caller knows it at compile time (the row loop is then unrolled), else 0.
#[inline(always)]
fn block_sums<S: Simd, const R: usize, const U: usize, const Q: usize>(
    simd: S,
    x: &[f64],
    bases: &[&[f64]; R],
    s_len: usize,
    e: usize,
) -> [[S::f64s; U]; R] {
    let w = U * S::F64_LANES;
    let q = if Q > 0 { Q } else { bases[0].len() };
    let x0 = S::as_simd_f64s(&x[e..e + w]).0;
    let mut acc = [[simd.splat_f64s(0.0); U]; R];
    for r in 0..R {
        let b = simd.splat_f64s(bases[r][0]);
        for u in 0..U {
            acc[r][u] = simd.mul_f64s(b, x0[u]);
        }
    }
    for i in 1..q {
        let xi = S::as_simd_f64s(&x[i * s_len + e..i * s_len + e + w]).0;
        for r in 0..R {
            let b = simd.splat_f64s(bases[r][i]);
            for u in 0..U {
                acc[r][u] = simd.mul_add_f64s(b, xi[u], acc[r][u]);
            }
        }
    }
    acc
}

/// One output element of the kernels' tails (same operations as a vector lane).
#[inline(always)]
fn element_sum(x: &[f64], b: &[f64], s_len: usize, e: usize) -> f64 {
    let mut v = b[0] * x[e];
    for (i, &bi) in b.iter().enumerate().skip(1) {
        v = bi.mul_add(x[i * s_len + e], v);
    }
    v
}

/// [`contract_multi`] for `R` bases and blocks of `U` vectors (then single vectors, then
/// single elements), with the row loop unrolled for the node counts up to 7.
#[inline(always)]
fn multi_kernel<S: Simd, const R: usize, const U: usize>(
    simd: S,
    x: &[f64],
    bases: [&[f64]; R],
    dst: &mut [f64],
    slots: [usize; R],
    s_len: usize,
) {
    match bases[0].len() {
        2 => multi_kernel_q::<S, R, U, 2>(simd, x, bases, dst, slots, s_len),
        3 => multi_kernel_q::<S, R, U, 3>(simd, x, bases, dst, slots, s_len),
        4 => multi_kernel_q::<S, R, U, 4>(simd, x, bases, dst, slots, s_len),
        5 => multi_kernel_q::<S, R, U, 5>(simd, x, bases, dst, slots, s_len),
        6 => multi_kernel_q::<S, R, U, 6>(simd, x, bases, dst, slots, s_len),
        7 => multi_kernel_q::<S, R, U, 7>(simd, x, bases, dst, slots, s_len),
        _ => multi_kernel_q::<S, R, U, 0>(simd, x, bases, dst, slots, s_len),
    }
}

/// [`multi_kernel`] for `Q` rows (0: the bases' length, not known at compile time).
#[inline(always)]
fn multi_kernel_q<S: Simd, const R: usize, const U: usize, const Q: usize>(
    simd: S,
    x: &[f64],
    bases: [&[f64]; R],
    dst: &mut [f64],
    slots: [usize; R],
    s_len: usize,
) {
    let lanes = S::F64_LANES;
    let mut e = 0;
    while e + U * lanes <= s_len {
        let acc = block_sums::<S, R, U, Q>(simd, x, &bases, s_len, e);
        for r in 0..R {
            let o = slots[r] * s_len + e;
            S::as_mut_simd_f64s(&mut dst[o..o + U * lanes])
                .0
                .copy_from_slice(&acc[r]);
        }
        e += U * lanes;
    }
    while e + lanes <= s_len {
        let acc = block_sums::<S, R, 1, Q>(simd, x, &bases, s_len, e);
        for r in 0..R {
            let o = slots[r] * s_len + e;
            S::as_mut_simd_f64s(&mut dst[o..o + lanes]).0[0] = acc[r][0];
        }
        e += lanes;
    }
    for e in e..s_len {
        for r in 0..R {
            dst[slots[r] * s_len + e] = element_sum(x, bases[r], s_len, e);
        }
    }
}

/// Contract the slowest dimension of `buf` (length `q·S`) in place with `b`; the result is left
/// in `buf[..S]` and `S` is returned. Same operations as [`contract_multi`], for the
/// instruction set pulp detects (for callers outside a dispatched kernel).
pub(crate) fn contract_in_place(buf: &mut [f64], b: &[f64]) -> usize {
    struct InPlace<'a> {
        buf: &'a mut [f64],
        b: &'a [f64],
    }
    impl pulp::WithSimd for InPlace<'_> {
        type Output = usize;
        #[inline(always)]
        fn with_simd<S: Simd>(self, simd: S) -> usize {
            contract_in_place_simd(simd, self.buf, self.b)
        }
    }
    pulp::Arch::new().dispatch(InPlace { buf, b })
}

/// [`contract_in_place`] inside a kernel already compiled for `simd`. A block of row 0 is read
/// (into the block's sums) before it is overwritten, and no later block reads it again.
#[inline(always)]
fn contract_in_place_simd<S: Simd>(simd: S, buf: &mut [f64], b: &[f64]) -> usize {
    match b.len() {
        2 => in_place_q::<S, 2>(simd, buf, b),
        3 => in_place_q::<S, 3>(simd, buf, b),
        4 => in_place_q::<S, 4>(simd, buf, b),
        5 => in_place_q::<S, 5>(simd, buf, b),
        6 => in_place_q::<S, 6>(simd, buf, b),
        7 => in_place_q::<S, 7>(simd, buf, b),
        _ => in_place_q::<S, 0>(simd, buf, b),
    }
}

/// [`contract_in_place_simd`] for `Q` rows (0: not known at compile time).
#[inline(always)]
fn in_place_q<S: Simd, const Q: usize>(simd: S, buf: &mut [f64], b: &[f64]) -> usize {
    const U: usize = BLOCK_ONE;
    let lanes = S::F64_LANES;
    let s_len = buf.len() / b.len();
    let mut e = 0;
    while e + U * lanes <= s_len {
        let acc = block_sums::<S, 1, U, Q>(simd, buf, &[b], s_len, e);
        S::as_mut_simd_f64s(&mut buf[e..e + U * lanes])
            .0
            .copy_from_slice(&acc[0]);
        e += U * lanes;
    }
    while e + lanes <= s_len {
        let acc = block_sums::<S, 1, 1, Q>(simd, buf, &[b], s_len, e);
        S::as_mut_simd_f64s(&mut buf[e..e + lanes]).0[0] = acc[0][0];
        e += lanes;
    }
    for e in e..s_len {
        buf[e] = element_sum(buf, b, s_len, e);
    }
    s_len
}

/// How many derivative orders are carried along.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub(crate) enum Order {
    /// Values only.
    Value,
    /// Values and first derivatives.
    Jacobian,
    /// Values, first and second derivatives.
    Hessian,
}

/// Index of `H_ik` (`i ≤ k`) in the packed upper triangle.
#[inline]
fn tri(i: usize, k: usize) -> usize {
    k * (k + 1) / 2 + i
}

/// Number of live tensors after `p` dimensions were contracted.
pub(crate) fn slot_count(order: Order, p: usize) -> usize {
    match order {
        Order::Value => 1,
        Order::Jacobian => 1 + p,
        Order::Hessian => 1 + p + p * (p + 1) / 2,
    }
}

/// Per-dimension basis tables `[l, l′, l″]`, each of length `qⱼ`, laid out back to back.
pub(crate) struct Tables<'a> {
    pub(crate) data: &'a [f64],
    pub(crate) offsets: &'a [usize],
    pub(crate) shape: &'a [usize],
}

impl Tables<'_> {
    #[inline]
    pub(crate) fn get(&self, j: usize, d: usize) -> &[f64] {
        let q = self.shape[j];
        let o = self.offsets[j] + d * q;
        &self.data[o..o + q]
    }
}

/// Contract `x` (shape `shape ++ [m]`) over all dimensions carrying derivatives up to `order`.
/// `buf_a`/`buf_b` must be large enough ([`buffer_len`]). Results: the value into `val`
/// (length m), `∂/∂sⱼ` into `jac[o·n + j]`, `∂²/∂sᵢ∂s_k` into `hess[(o·n + i)·n + k]`.
///
/// Runs compiled for the widest vector instructions this CPU has (pulp's runtime dispatch:
/// AVX-512 or AVX2 + FMA where present, else the baseline). Every multiply-add is fused and so
/// correctly rounded on every path (see the module docs): every path gives the same bits.
#[allow(clippy::too_many_arguments)]
pub(crate) fn contract_full(
    x: &[f64],
    m: usize,
    tables: &Tables<'_>,
    order: Order,
    buf_a: &mut [f64],
    buf_b: &mut [f64],
    val: &mut [f64],
    jac: &mut [f64],
    hess: &mut [f64],
) {
    contract_full_on(
        pulp::Arch::new(),
        x,
        m,
        tables,
        order,
        buf_a,
        buf_b,
        val,
        jac,
        hess,
    )
}

/// [`contract_full`] compiled for the instruction set `arch` (which must be available: pulp's
/// tokens are only made after detection).
#[allow(clippy::too_many_arguments)]
pub(crate) fn contract_full_on(
    arch: pulp::Arch,
    x: &[f64],
    m: usize,
    tables: &Tables<'_>,
    order: Order,
    buf_a: &mut [f64],
    buf_b: &mut [f64],
    val: &mut [f64],
    jac: &mut [f64],
    hess: &mut [f64],
) {
    arch.dispatch(FullContraction {
        x,
        m,
        tables,
        order,
        buf_a,
        buf_b,
        val,
        jac,
        hess,
    })
}

/// The arguments of [`contract_full`] as a pulp operation: its `with_simd` is inlined into the
/// function pulp compiles for the detected instruction set (a closure is not: its body stays a
/// separate baseline function, measured).
struct FullContraction<'a, 't> {
    x: &'a [f64],
    m: usize,
    tables: &'a Tables<'t>,
    order: Order,
    buf_a: &'a mut [f64],
    buf_b: &'a mut [f64],
    val: &'a mut [f64],
    jac: &'a mut [f64],
    hess: &'a mut [f64],
}

impl pulp::WithSimd for FullContraction<'_, '_> {
    type Output = ();
    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, simd: S) {
        let Self {
            x,
            m,
            tables,
            order,
            buf_a,
            buf_b,
            val,
            jac,
            hess,
        } = self;
        contract_full_inline(simd, x, m, tables, order, buf_a, buf_b, val, jac, hess);
    }
}

/// The body of [`contract_full`], inlined into each instruction-set variant.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contract_full_inline<S: Simd>(
    simd: S,
    x: &[f64],
    m: usize,
    tables: &Tables<'_>,
    order: Order,
    buf_a: &mut [f64],
    buf_b: &mut [f64],
    val: &mut [f64],
    jac: &mut [f64],
    hess: &mut [f64],
) {
    let shape = tables.shape;
    let n = shape.len();
    let mut s_len = x.len();
    if order == Order::Value {
        // First stage streams the weights once, the rest shrinks in place.
        let q0 = shape[0];
        let s1 = s_len / q0;
        contract_multi(simd, x, &[tables.get(0, 0)], buf_a, &[0], s1);
        let mut cur = s1;
        for j in 1..n {
            cur = contract_in_place_simd(simd, &mut buf_a[..cur], tables.get(j, 0));
        }
        val.copy_from_slice(&buf_a[..m]);
        return;
    }
    let mut slots_buf = [0usize; 3];
    let mut bases_buf: [&[f64]; 3] = [&[], &[], &[]];
    for j in 0..n {
        let q = shape[j];
        let out_len = s_len / q;
        let p = j;
        let n_src = if j == 0 { 1 } else { slot_count(order, p) };
        let (l, d1, d2) = (tables.get(j, 0), tables.get(j, 1), tables.get(j, 2));
        let hess_base = 1 + (p + 1);
        // Sources: x for j = 0, else buf_a (odd stages write b, even stages write a).
        let (src, dst): (&[f64], &mut [f64]) = if j == 0 {
            (x, &mut *buf_a)
        } else if j % 2 == 1 {
            (&*buf_a, &mut *buf_b)
        } else {
            (&*buf_b, &mut *buf_a)
        };
        for src_slot in 0..n_src {
            let xs = &src[src_slot * s_len..(src_slot + 1) * s_len];
            let mut c = 0;
            if src_slot == 0 {
                bases_buf[c] = l;
                slots_buf[c] = 0;
                c += 1;
                bases_buf[c] = d1;
                slots_buf[c] = 1 + j;
                c += 1;
                if order == Order::Hessian {
                    bases_buf[c] = d2;
                    slots_buf[c] = hess_base + tri(j, j);
                    c += 1;
                }
            } else if src_slot < 1 + p {
                let i = src_slot - 1;
                bases_buf[c] = l;
                slots_buf[c] = 1 + i;
                c += 1;
                if order == Order::Hessian {
                    bases_buf[c] = d1;
                    slots_buf[c] = hess_base + tri(i, j);
                    c += 1;
                }
            } else {
                // H_ik with packed index src_slot − (1 + p).
                bases_buf[c] = l;
                slots_buf[c] = hess_base + (src_slot - (1 + p));
                c += 1;
            }
            contract_multi(simd, xs, &bases_buf[..c], dst, &slots_buf[..c], out_len);
        }
        s_len = out_len;
    }
    debug_assert_eq!(s_len, m);
    let fin: &[f64] = if n % 2 == 1 { buf_a } else { buf_b };
    val.copy_from_slice(&fin[..m]);
    for i in 0..n {
        let d = &fin[(1 + i) * m..(2 + i) * m];
        for (o, &v) in d.iter().enumerate() {
            jac[o * n + i] = v;
        }
    }
    if order == Order::Hessian {
        let hb = 1 + n;
        for k in 0..n {
            for i in 0..=k {
                let h = &fin[(hb + tri(i, k)) * m..(hb + tri(i, k) + 1) * m];
                for (o, &v) in h.iter().enumerate() {
                    hess[(o * n + i) * n + k] = v;
                    hess[(o * n + k) * n + i] = v;
                }
            }
        }
    }
}

/// Buffer length (each of the two ping-pong buffers) needed by [`contract_full`].
pub(crate) fn buffer_len(shape: &[usize], m: usize, order: Order) -> usize {
    // After contracting dimensions 0..=j each live tensor has Π_{k>j} q_k · m elements: suffix
    // products from the last dimension, no division (this runs once per single-point query,
    // where the divisions were half of `Psom::run`'s own time).
    let mut s_len = m;
    let mut best = m;
    for j in (0..shape.len()).rev() {
        best = best.max(slot_count(order, j + 1) * s_len);
        s_len *= shape[j];
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic pseudo-random values in (−1, 1) (a fixed LCG: the test needs variety, not
    /// statistics).
    fn values(len: usize, seed: u64) -> Vec<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (0..len)
            .map(|_| {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                ((s >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
            })
            .collect()
    }

    /// The streamed reference: `y[e] = b₀·x[e]`, then `y[e] = fma(bᵢ, x[i·S + e], y[e])` for
    /// `i = 1, 2, …`, one element at a time (the operations the kernels promise).
    fn reference(x: &[f64], b: &[f64], s_len: usize) -> Vec<f64> {
        (0..s_len)
            .map(|e| {
                let mut v = b[0] * x[e];
                for (i, &bi) in b.iter().enumerate().skip(1) {
                    v = bi.mul_add(x[i * s_len + e], v);
                }
                v
            })
            .collect()
    }

    /// Runs `op` once with every instruction set this CPU has (the baseline always).
    fn for_every_path(mut op: impl FnMut(&'static str, pulp::Arch)) {
        op("dispatched", pulp::Arch::new());
        op("baseline", pulp::Arch::Scalar);
        #[cfg(target_arch = "x86_64")]
        {
            if let Some(v3) = pulp::x86::V3::try_new() {
                op("avx2", pulp::Arch::V3(v3));
            }
            if let Some(v4) = pulp::x86::V4::try_new() {
                op("avx512", pulp::Arch::V4(v4));
            }
        }
    }

    /// [`contract_multi`] and [`contract_in_place_simd`] as one pulp operation, so that a test
    /// runs them compiled for a chosen instruction set.
    struct Kernels<'a> {
        x: &'a [f64],
        bases: &'a [&'a [f64]],
        slots: &'a [usize],
        s_len: usize,
        dst: &'a mut [f64],
        in_place: &'a mut [f64],
    }

    impl pulp::WithSimd for Kernels<'_> {
        type Output = usize;
        fn with_simd<S: Simd>(self, simd: S) -> usize {
            contract_multi(simd, self.x, self.bases, self.dst, self.slots, self.s_len);
            contract_in_place_simd(simd, self.in_place, self.bases[0])
        }
    }

    #[test]
    fn kernels_give_the_reference_bits_on_every_path_for_every_basis_count_and_tail_length() {
        for (q, s_len) in [
            (5, 1500),
            (4, 37),
            (1, 16),
            (3, 5),
            (7, 8),
            (2, 33),
            (5, 300),
        ] {
            let x = values(q * s_len, q as u64 * 1000 + s_len as u64);
            let bases: Vec<Vec<f64>> = (0..4).map(|r| values(q, 77 + r)).collect();
            let want: Vec<Vec<f64>> = bases.iter().map(|b| reference(&x, b, s_len)).collect();
            for_every_path(|path, arch| {
                for count in 1..=4 {
                    let refs: Vec<&[f64]> = bases[..count].iter().map(Vec::as_slice).collect();
                    // Slots in reverse order, to check that results land where they are asked to.
                    let slots: Vec<usize> = (0..count).rev().collect();
                    let mut dst = vec![f64::NAN; count * s_len];
                    let mut buf = x.clone();
                    let left = arch.dispatch(Kernels {
                        x: &x,
                        bases: &refs,
                        slots: &slots,
                        s_len,
                        dst: &mut dst,
                        in_place: &mut buf,
                    });
                    for (r, &slot) in slots.iter().enumerate() {
                        let got = &dst[slot * s_len..(slot + 1) * s_len];
                        assert!(
                            got.iter()
                                .zip(&want[r])
                                .all(|(a, b)| a.to_bits() == b.to_bits()),
                            "{path}: q {q}, S {s_len}, {count} bases, basis {r}"
                        );
                    }
                    assert_eq!(left, s_len);
                    assert!(
                        buf[..s_len]
                            .iter()
                            .zip(&want[0])
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{path}: in place: q {q}, S {s_len}"
                    );
                }
            });
            // The dispatching in-place wrapper (the batch path's) too.
            let mut buf = x.clone();
            assert_eq!(contract_in_place(&mut buf, &bases[0]), s_len);
            assert!(
                buf[..s_len]
                    .iter()
                    .zip(&want[0])
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            // And the fused sums are the plain sums up to rounding: |Δ| ≤ 4 q ε Σ|bᵢ·xᵢ|.
            for e in 0..s_len {
                let b = &bases[0];
                let plain: f64 = (0..q).map(|i| b[i] * x[i * s_len + e]).sum();
                let scale: f64 = (0..q).map(|i| (b[i] * x[i * s_len + e]).abs()).sum();
                assert!(
                    (want[0][e] - plain).abs() <= 4.0 * q as f64 * f64::EPSILON * scale,
                    "q {q}, S {s_len}, element {e}"
                );
            }
        }
    }

    /// The plain (unfused) tensor-product sum `Σₐ Πⱼ tables(j, cⱼ)[aⱼ] · x[a·m + o]` over every
    /// node `a`, with `cⱼ` the derivative order taken along dimension `j`, and the sum of the
    /// terms' magnitudes (the scale of its rounding error).
    fn plain_sum(
        x: &[f64],
        m: usize,
        tables: &Tables<'_>,
        orders: &[usize],
        o: usize,
    ) -> (f64, f64) {
        let shape = tables.shape;
        let nodes: usize = shape.iter().product();
        let (mut sum, mut scale) = (0.0, 0.0);
        for a in 0..nodes {
            let (mut rest, mut h) = (a, 1.0);
            for j in (0..shape.len()).rev() {
                h *= tables.get(j, orders[j])[rest % shape[j]];
                rest /= shape[j];
            }
            sum += h * x[a * m + o];
            scale += (h * x[a * m + o]).abs();
        }
        (sum, scale)
    }

    #[test]
    fn the_full_contraction_gives_the_same_bits_on_every_path_and_the_plain_sum_to_1e_14() {
        // 3 × 5 × 2 with 7 outputs: every stage has a tail shorter than a register block; 5⁴ with
        // 12 outputs: the paper's block; one dimension, and 8 or 9 nodes (the row loops not
        // unrolled).
        for (shape, m) in [
            (vec![3usize, 5, 2], 7),
            (vec![5usize; 4], 12),
            (vec![9usize], 3),
            (vec![8usize, 2, 3], 5),
        ] {
            let x = values(shape.iter().product::<usize>() * m, 5);
            let mut data = Vec::new();
            let mut offsets = Vec::new();
            for (j, &q) in shape.iter().enumerate() {
                offsets.push(data.len());
                data.extend(values(3 * q, 100 + j as u64));
            }
            let tables = Tables {
                data: &data,
                offsets: &offsets,
                shape: &shape,
            };
            let n = shape.len();
            for order in [Order::Value, Order::Jacobian, Order::Hessian] {
                let len = buffer_len(&shape, m, order);
                let run = |arch: pulp::Arch| {
                    let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
                    let (mut val, mut jac, mut hess) =
                        (vec![0.0; m], vec![0.0; m * n], vec![0.0; m * n * n]);
                    let (jac_s, hess_s): (&mut [f64], &mut [f64]) = match order {
                        Order::Value => (&mut [], &mut []),
                        Order::Jacobian => (&mut jac, &mut []),
                        Order::Hessian => (&mut jac, &mut hess),
                    };
                    contract_full_on(
                        arch, &x, m, &tables, order, &mut a, &mut b, &mut val, jac_s, hess_s,
                    );
                    [val, jac, hess].concat()
                };
                let base = run(pulp::Arch::Scalar);
                // The value has the bits of the staged contraction, one dimension at a time.
                let mut cur = x.clone();
                for j in 0..n {
                    cur = reference(&cur, tables.get(j, 0), cur.len() / shape[j]);
                }
                assert!(
                    cur.iter()
                        .zip(&base[..m])
                        .all(|(a, b)| a.to_bits() == b.to_bits()),
                    "shape {shape:?}, {order:?}: staged value"
                );
                for_every_path(|path, arch| {
                    assert!(
                        run(arch)
                            .iter()
                            .zip(&base)
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "{path}, shape {shape:?}, {order:?}"
                    );
                });
                // Against the plain sum over every node: value, every first derivative, and
                // (Hessian order) every second derivative, relative to the sum of magnitudes.
                let close = |got: f64, orders: &[usize], o: usize| {
                    let (want, scale) = plain_sum(&x, m, &tables, orders, o);
                    assert!(
                        (got - want).abs() <= 1e-14 * scale,
                        "shape {shape:?}, {order:?}, orders {orders:?}, output {o}: {got} vs {want}"
                    );
                };
                for o in 0..m {
                    close(base[o], &vec![0; n], o);
                    if order == Order::Value {
                        continue;
                    }
                    for j in 0..n {
                        let mut c = vec![0; n];
                        c[j] = 1;
                        close(base[m + o * n + j], &c, o);
                        if order == Order::Hessian {
                            for k in 0..n {
                                let mut c = vec![0; n];
                                c[j] += 1;
                                c[k] += 1;
                                close(base[m + m * n + (o * n + j) * n + k], &c, o);
                            }
                        }
                    }
                }
            }
        }
    }
}
