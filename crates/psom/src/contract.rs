//! Tensor contraction kernels: one dimension at a time, slowest dimension first.
//!
//! A tensor of shape `[q₀, q₁, …, q_{n−1}, m]` (row-major) is contracted over its first
//! (slowest) dimension with a basis vector `b` of length `q₀`:
//! `y[e] = Σᵢ bᵢ · x[i·S + e]` with `S = len/q₀`. Every weight is touched once with one
//! multiply-add, and the streams are processed in cache-sized blocks. Derivatives use forward
//! mode over the contraction: the value tensor and the tensors of each derivative are carried
//! along and several bases are applied to one source in a single pass.

/// Block length (in f64) of the streamed contraction; a few blocks stay in L1.
const BLOCK: usize = 256;

/// `y = Σᵢ b[i] · x[i·S..(i+1)·S]` with `S = y.len()`, for several bases at once: for each `r`,
/// the result for `bases[r]` goes to `dst[slots[r]·S..(slots[r]+1)·S]`.
pub(crate) fn contract_multi(
    x: &[f64],
    bases: &[&[f64]],
    dst: &mut [f64],
    slots: &[usize],
    s_len: usize,
) {
    let q = bases[0].len();
    debug_assert_eq!(x.len(), q * s_len);
    let mut c0 = 0;
    while c0 < s_len {
        let c1 = (c0 + BLOCK).min(s_len);
        for (b, &slot) in bases.iter().zip(slots) {
            let d = &mut dst[slot * s_len + c0..slot * s_len + c1];
            let b0 = b[0];
            for (dv, xv) in d.iter_mut().zip(&x[c0..c1]) {
                *dv = b0 * xv;
            }
            for (i, &bi) in b.iter().enumerate().skip(1) {
                let xi = &x[i * s_len + c0..i * s_len + c1];
                for (dv, xv) in d.iter_mut().zip(xi) {
                    *dv += bi * xv;
                }
            }
        }
        c0 = c1;
    }
}

/// Contract the slowest dimension of `buf` (length `q·S`) in place with `b`; the result is left
/// in `buf[..S]` and `S` is returned.
pub(crate) fn contract_in_place(buf: &mut [f64], b: &[f64]) -> usize {
    let q = b.len();
    let s_len = buf.len() / q;
    let (head, tail) = buf[..q * s_len].split_at_mut(s_len);
    let mut c0 = 0;
    while c0 < s_len {
        let c1 = (c0 + BLOCK).min(s_len);
        let d = &mut head[c0..c1];
        let b0 = b[0];
        for dv in d.iter_mut() {
            *dv *= b0;
        }
        for (i, &bi) in b.iter().enumerate().skip(1) {
            let xi = &tail[(i - 1) * s_len + c0..(i - 1) * s_len + c1];
            for (dv, xv) in d.iter_mut().zip(xi) {
                *dv += bi * xv;
            }
        }
        c0 = c1;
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
    let shape = tables.shape;
    let n = shape.len();
    let mut s_len = x.len();
    if order == Order::Value {
        // First stage streams the weights once, the rest shrinks in place.
        let q0 = shape[0];
        let s1 = s_len / q0;
        contract_multi(x, &[tables.get(0, 0)], buf_a, &[0], s1);
        let mut cur = s1;
        for j in 1..n {
            cur = contract_in_place(&mut buf_a[..cur], tables.get(j, 0));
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
            contract_multi(xs, &bases_buf[..c], dst, &slots_buf[..c], out_len);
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
    let mut s_len: usize = shape.iter().product::<usize>() * m;
    let mut best = 0;
    for (j, &q) in shape.iter().enumerate() {
        s_len /= q;
        best = best.max(slot_count(order, j + 1) * s_len);
    }
    best.max(m)
}
