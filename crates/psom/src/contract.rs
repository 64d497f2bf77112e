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
//! registers, then stored once) and compiled per instruction set with pulp's runtime dispatch;
//! the order of operations per element is the same in every variant, so results are
//! bit-identical across them and to the streamed kernels this replaced.

/// Output elements per register block of the one-basis kernel (16 f64: four 256-bit or two
/// 512-bit accumulators, enough independent chains to hide the add latency).
const LANES_ONE: usize = 16;
/// Output elements per register block when two or three bases share one source.
const LANES_MULTI: usize = 8;

/// `y = Σᵢ b[i] · x[i·S..(i+1)·S]` with `S = y.len()`, for several bases at once: for each `r`,
/// the result for `bases[r]` goes to `dst[slots[r]·S..(slots[r]+1)·S]`.
///
/// Register-blocked: a block of output elements is accumulated over all `q` source rows in
/// registers and stored once, so each weight is loaded once and each output written once
/// (the sum runs `b₀·x₀ + b₁·x₁ + …` in that order for every element, whatever the block
/// width or instruction set: results are bit-identical across them).
#[inline(always)]
pub(crate) fn contract_multi(
    x: &[f64],
    bases: &[&[f64]],
    dst: &mut [f64],
    slots: &[usize],
    s_len: usize,
) {
    debug_assert_eq!(x.len(), bases[0].len() * s_len);
    match (bases, slots) {
        ([b0], [s0]) => multi_kernel::<1, LANES_ONE>(x, [b0], dst, [*s0], s_len),
        ([b0, b1], [s0, s1]) => multi_kernel::<2, LANES_MULTI>(x, [b0, b1], dst, [*s0, *s1], s_len),
        ([b0, b1, b2], [s0, s1, s2]) => {
            multi_kernel::<3, LANES_MULTI>(x, [b0, b1, b2], dst, [*s0, *s1, *s2], s_len)
        }
        _ => {
            for (b, &slot) in bases.iter().zip(slots) {
                multi_kernel::<1, LANES_ONE>(x, [b], dst, [slot], s_len);
            }
        }
    }
}

/// [`contract_multi`] for `R` bases and blocks of `W` output elements.
#[inline(always)]
fn multi_kernel<const R: usize, const W: usize>(
    x: &[f64],
    bases: [&[f64]; R],
    dst: &mut [f64],
    slots: [usize; R],
    s_len: usize,
) {
    let q = bases[0].len();
    let full = s_len - s_len % W;
    let mut e = 0;
    while e < full {
        let mut acc = [[0.0f64; W]; R];
        let x0 = &x[e..e + W];
        for r in 0..R {
            let b = bases[r][0];
            for w in 0..W {
                acc[r][w] = b * x0[w];
            }
        }
        for i in 1..q {
            let xi = &x[i * s_len + e..i * s_len + e + W];
            for r in 0..R {
                let b = bases[r][i];
                for w in 0..W {
                    acc[r][w] += b * xi[w];
                }
            }
        }
        for r in 0..R {
            dst[slots[r] * s_len + e..slots[r] * s_len + e + W].copy_from_slice(&acc[r]);
        }
        e += W;
    }
    for e in full..s_len {
        for r in 0..R {
            let mut v = bases[r][0] * x[e];
            for i in 1..q {
                v += bases[r][i] * x[i * s_len + e];
            }
            dst[slots[r] * s_len + e] = v;
        }
    }
}

/// Contract the slowest dimension of `buf` (length `q·S`) in place with `b`; the result is left
/// in `buf[..S]` and `S` is returned. Same order of operations as [`contract_multi`].
#[inline(always)]
pub(crate) fn contract_in_place(buf: &mut [f64], b: &[f64]) -> usize {
    const W: usize = LANES_ONE;
    let q = b.len();
    let s_len = buf.len() / q;
    let full = s_len - s_len % W;
    let mut e = 0;
    while e < full {
        let mut acc = [0.0f64; W];
        let b0 = b[0];
        for w in 0..W {
            acc[w] = b0 * buf[e + w];
        }
        for (i, &bi) in b.iter().enumerate().skip(1) {
            let xi = &buf[i * s_len + e..i * s_len + e + W];
            for w in 0..W {
                acc[w] += bi * xi[w];
            }
        }
        buf[e..e + W].copy_from_slice(&acc);
        e += W;
    }
    for e in full..s_len {
        let mut v = b[0] * buf[e];
        for (i, &bi) in b.iter().enumerate().skip(1) {
            v += bi * buf[i * s_len + e];
        }
        buf[e] = v;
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
/// AVX-512 or AVX2 where present, else the baseline). No fused multiply-adds are formed (Rust
/// never contracts `a * b + c`), so every path gives the same bits.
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
    pulp::Arch::new().dispatch(FullContraction {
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
    fn with_simd<S: pulp::Simd>(self, _simd: S) {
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
        contract_full_inline(x, m, tables, order, buf_a, buf_b, val, jac, hess);
    }
}

/// The body of [`contract_full`], inlined into each instruction-set variant.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn contract_full_inline(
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

    /// The streamed reference: `y[e] = b₀·x[e]`, then `y[e] += bᵢ·x[i·S + e]` for `i = 1, 2, …`,
    /// one element at a time (the order the kernels promise).
    fn reference(x: &[f64], b: &[f64], s_len: usize) -> Vec<f64> {
        (0..s_len)
            .map(|e| {
                let mut v = b[0] * x[e];
                for (i, &bi) in b.iter().enumerate().skip(1) {
                    v += bi * x[i * s_len + e];
                }
                v
            })
            .collect()
    }

    #[test]
    fn kernels_give_the_reference_bits_for_every_basis_count_and_tail_length() {
        for (q, s_len) in [(5, 1500), (4, 37), (1, 16), (3, 5), (7, 8), (2, 33)] {
            let x = values(q * s_len, q as u64 * 1000 + s_len as u64);
            let bases: Vec<Vec<f64>> = (0..4).map(|r| values(q, 77 + r)).collect();
            let want: Vec<Vec<f64>> = bases.iter().map(|b| reference(&x, b, s_len)).collect();
            for count in 1..=4 {
                let refs: Vec<&[f64]> = bases[..count].iter().map(Vec::as_slice).collect();
                // Slots in reverse order, to check that results land where they are asked to.
                let slots: Vec<usize> = (0..count).rev().collect();
                let mut dst = vec![f64::NAN; count * s_len];
                contract_multi(&x, &refs, &mut dst, &slots, s_len);
                for (r, &slot) in slots.iter().enumerate() {
                    let got = &dst[slot * s_len..(slot + 1) * s_len];
                    assert!(
                        got.iter()
                            .zip(&want[r])
                            .all(|(a, b)| a.to_bits() == b.to_bits()),
                        "q {q}, S {s_len}, {count} bases, basis {r}"
                    );
                }
            }
            let mut buf = x.clone();
            assert_eq!(contract_in_place(&mut buf, &bases[0]), s_len);
            assert!(
                buf[..s_len]
                    .iter()
                    .zip(&want[0])
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "in place: q {q}, S {s_len}"
            );
        }
    }

    #[test]
    fn the_dispatched_contraction_gives_the_bits_of_the_baseline_build() {
        // Shape 3 × 5 × 2 with 7 outputs: every stage has a tail shorter than a register block.
        let shape = [3usize, 5, 2];
        let m = 7;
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
            let run = |dispatch: bool| {
                let (mut a, mut b) = (vec![0.0; len], vec![0.0; len]);
                let (mut val, mut jac, mut hess) =
                    (vec![0.0; m], vec![0.0; m * n], vec![0.0; m * n * n]);
                let (jac_s, hess_s): (&mut [f64], &mut [f64]) = match order {
                    Order::Value => (&mut [], &mut []),
                    Order::Jacobian => (&mut jac, &mut []),
                    Order::Hessian => (&mut jac, &mut hess),
                };
                if dispatch {
                    contract_full(
                        &x, m, &tables, order, &mut a, &mut b, &mut val, jac_s, hess_s,
                    );
                } else {
                    contract_full_inline(
                        &x, m, &tables, order, &mut a, &mut b, &mut val, jac_s, hess_s,
                    );
                }
                [val, jac, hess].concat()
            };
            let (fast, base) = (run(true), run(false));
            assert!(
                fast.iter()
                    .zip(&base)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{order:?}"
            );
            // And the value is the plain contraction, dimension by dimension.
            let mut cur = x.clone();
            for j in 0..n {
                let q = shape[j];
                cur = reference(&cur, tables.get(j, 0), cur.len() / q);
            }
            assert!(
                cur.iter()
                    .zip(&fast[..m])
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}
