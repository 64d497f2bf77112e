//! Batched evaluation as dense matrix products (faer GEMM, or OpenBLAS with the `openblas`
//! feature) plus a small per-query remainder.
//!
//! With the weights viewed as a matrix `W` of shape `A × R` — `A = Π_{j<k} qⱼ` (the first `k`
//! dimensions), `R = Π_{j≥k} qⱼ · m` — the contraction over the first `k` dimensions for a batch
//! of queries is `T = B·W`, where row `i` of `B` is the Kronecker product of the query's first `k`
//! basis vectors (cheap: `A` multiplies). The remaining `n − k` dimensions are contracted per
//! query on its row of `T` (`≈ R` multiply-adds), in place. `k` is chosen to minimise the
//! non-GEMM work `A + R`, so almost all multiply-adds run inside the GEMM.
//!
//! # Threads
//!
//! The queries of a round are split into one contiguous group per thread, and each group's
//! product runs sequentially (`Par::Seq`) on its own rayon thread: the groups share nothing but
//! the read-only weights. On the 2-core benchmark machine this is markedly faster than one faer
//! product over all queries with `Par::rayon` (docs/BENCHMARKS.md, PSOM section, gives the
//! same-run figures), and each sequential product runs at about the rate of OpenBLAS's kernel.
//! The destination is column-major with one column per query (faer's preferred layout), and
//! the rounds are of equal size so that no thread gets a sliver.
//!
//! # Derivatives: why two products, and why that is the floor
//!
//! [`Psom::jacobian_batch`] needs, per query, the value and all `n` partial derivatives of the
//! multilinear form `f(s) = Σ W[i₁…iₙ] Π ℓⱼ(sⱼ)[iⱼ]`. Consider any algorithm that contracts the
//! weight tensor against per-query basis vectors, one or more dimensions at a time (the GEMMs
//! here, forward mode, every contraction order). Some first operation touches all `N` weights
//! and contracts a non-empty set `S` of dimensions, multiplying each weight by a coefficient
//! built from bases on `S`. With value bases `ℓⱼ` on `S`, its result carries the value and the
//! derivatives along the dimensions it leaves open, but nothing of `ℓⱼ′` for `j ∈ S`: the
//! derivative along `j ∈ S` then needs a second operation over all `N` weights (contracting
//! the other dimensions). The only way around is for the same pass to apply a second
//! coefficient to every weight (forward mode: `ℓ₀` and `ℓ₀′` on the first stage). Either way at
//! least `2·N` multiply-adds per query, against `N` for the value — and `eval_batch` spends
//! almost all of its time in its `N`-per-query product. So within this class an exact Jacobian
//! of a generic map costs at least 2 × `eval_batch` (the 1.5 × that was asked for would need
//! the derivatives from fewer than `2·N` multiply-adds per query, which no contraction order
//! gives). `jacobian_batch` is built to sit at that floor: its two products (`T = B·W` over the
//! leading dimensions, as `eval_batch`, and `V = Wᵗ·C` over the trailing ones, on a copy of the
//! weights with the trailing nodes outermost so that it is one well-shaped GEMM) cost the same
//! as two evaluations; the per-query forward-mode passes on `T`'s and `V`'s rows are small
//! (`≈ 3·R` and `3·A·m` multiply-adds) and the copy is one pass over the weights per call.
//! docs/BENCHMARKS.md gives the measured ratio.

use crate::basis;
use crate::contract::{self, Tables};
use crate::grid::{check_finite, check_len};
use crate::{Psom, PsomError};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

#[cfg(feature = "openblas")]
mod openblas;

/// Scratch budget of one round of queries, in f64 (96 MB): a round holds as many queries as fit.
const SCRATCH_F64: usize = 3 << 22;
/// Most queries per round.
const MAX_ROUND: usize = 2048;

/// Scratch memory and tuning for [`Psom::eval_batch_with`] and [`Psom::jacobian_batch_with`].
#[derive(Debug, Clone, Default)]
pub struct BatchWorkspace {
    basis_rows: Vec<f64>,
    partial: Vec<f64>,
    trail_rows: Vec<f64>,
    /// The weights with the trailing nodes outermost (the second product of `jacobian_batch`).
    trailing_first: Vec<f64>,
    split: Option<usize>,
    chunk: Option<usize>,
    threads: usize,
}

impl BatchWorkspace {
    /// Empty workspace with automatic split, chunking and all rayon threads.
    pub fn new() -> Self {
        Self::default()
    }

    /// Force the number `k` of leading dimensions contracted by the GEMM (clamped to
    /// `1..=dims`); `None` chooses automatically. For benchmarking and tuning.
    pub fn set_split(&mut self, k: Option<usize>) {
        self.split = k;
    }

    /// Force the most queries per round (at least 1); `None` chooses automatically (as many as
    /// fit in about 96 MB of scratch, at most 2048). A batch is cut into rounds of equal size.
    pub fn set_chunk(&mut self, c: Option<usize>) {
        self.chunk = c;
    }

    /// Number of threads for the GEMMs and the per-query work (0 = rayon's pool size, the
    /// default; 1 = sequential). Each round's queries are split into this many groups.
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads;
    }

    /// The library that computes the batch products: `"openblas"` when the crate is built with
    /// the `openblas` feature (one OpenBLAS call per round, threaded by OpenBLAS itself, its
    /// thread count from `OPENBLAS_NUM_THREADS`; [`BatchWorkspace::set_threads`] then governs
    /// the per-query work only), else `"faer"`.
    pub fn backend() -> &'static str {
        if cfg!(feature = "openblas") {
            "openblas"
        } else {
            "faer"
        }
    }

    /// Query groups per product.
    fn groups(&self) -> usize {
        match self.threads {
            0 => rayon::current_num_threads().max(1),
            t => t,
        }
    }

    /// Queries per round for a batch of `nq` queries needing `per_query` f64 of scratch each:
    /// at most the forced chunk or what fits the budget, in rounds of equal size.
    fn round_len(&self, per_query: usize, nq: usize) -> usize {
        let cap = self
            .chunk
            .unwrap_or_else(|| (SCRATCH_F64 / per_query.max(1)).clamp(16, MAX_ROUND))
            .clamp(1, nq.max(1));
        nq.div_ceil(nq.div_ceil(cap))
    }
}

impl Psom {
    /// The number of leading dimensions [`Psom::eval_batch`] contracts with one GEMM.
    pub fn batch_split(&self) -> usize {
        let shape = self.grid.shape();
        let total = self.grid.len() as f64 * self.outputs as f64;
        let mut a = 1.0;
        let mut best = (f64::INFINITY, 1);
        for (j, &q) in shape.iter().enumerate() {
            a *= q as f64;
            let r = total / a;
            let cost = a + 1.3 * r;
            if cost < best.0 {
                best = (cost, j + 1);
            }
        }
        best.1
    }

    /// The number of leading dimensions [`Psom::jacobian_batch`] contracts with its first
    /// GEMM (the second contracts the rest): it balances the two per-point forward-mode passes,
    /// over the `A·m` entries of `V` and the `R` entries of the row of `T`, minimising
    /// `A·m + R`.
    pub fn jacobian_batch_split(&self) -> usize {
        let shape = self.grid.shape();
        let m = self.outputs as f64;
        let total = self.grid.len() as f64 * m;
        let mut a = 1.0;
        let mut best = (f64::INFINITY, 1);
        for (j, &q) in shape.iter().enumerate() {
            a *= q as f64;
            let cost = a * m + total / a;
            if cost < best.0 {
                best = (cost, j + 1);
            }
        }
        best.1
    }

    /// Evaluate at `n` points: `points` is `n × dims` row-major, `out` is `n × outputs`
    /// row-major. Much faster per point than [`Psom::eval`] for large maps.
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::uniform(3, Axis::equidistant(-1.0, 1.0, 3))?;
    /// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0] * s[1] + s[2])?;
    /// let pts = [0.1, 0.2, 0.3, -0.5, 0.5, 0.0];
    /// let mut out = [0.0; 2];
    /// psom.eval_batch(&pts, &mut out)?;
    /// assert!((out[0] - 0.32).abs() < 1e-14 && (out[1] + 0.25).abs() < 1e-14);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn eval_batch(&self, points: &[f64], out: &mut [f64]) -> Result<(), PsomError> {
        self.eval_batch_with(&mut BatchWorkspace::new(), points, out)
    }

    /// Values and Jacobians at `n` points (`points`: `n × dims`; `values_out`: `n × outputs`;
    /// `jac_out`: `n × outputs × dims`, each point's block as in [`Psom::jacobian`]).
    ///
    /// Two GEMMs do almost all the work. With the weights split into `A` leading and
    /// `R = Rₜ·m` trailing entries (at [`Psom::jacobian_batch_split`]): `T = W·B` contracts the
    /// leading dimensions with each point's value basis (exactly `eval_batch`'s product), and
    /// forward mode on the point's row of `T` gives the value and the derivatives along the
    /// trailing dimensions; `V = Wᵗ·C` (the weights with the trailing nodes outermost, an
    /// `A·m × Rₜ` matrix, times the points' trailing Kronecker rows) contracts the trailing
    /// dimensions instead, and forward mode over the `A·m` entries of the point's column of `V`
    /// gives the derivatives along the leading ones. Cost ≈ 2 × `eval_batch`, which is the floor
    /// for exact derivatives of a generic map (the module documentation gives the argument).
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::uniform(2, Axis::equidistant(-1.0, 1.0, 3))?;
    /// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0] * s[0] * s[1])?;
    /// let (mut v, mut j) = ([0.0; 2], [0.0; 4]);
    /// psom.jacobian_batch(&[0.5, 2.0, -1.0, 0.3], &mut v, &mut j)?;
    /// assert!((v[0] - 0.5).abs() < 1e-14 && (j[0] - 2.0).abs() < 1e-14 && (j[1] - 0.25).abs() < 1e-14);
    /// assert!((j[2] + 0.6).abs() < 1e-14 && (j[3] - 1.0).abs() < 1e-14);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn jacobian_batch(
        &self,
        points: &[f64],
        values_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.jacobian_batch_with(&mut BatchWorkspace::new(), points, values_out, jac_out)
    }

    /// The number of points in a row-major `n_points × dims` batch, or an error when
    /// `points.len()` is not a multiple of the dimension count.
    fn batch_len(&self, points: &[f64]) -> Result<usize, PsomError> {
        let n = self.dims();
        if !points.len().is_multiple_of(n) {
            return Err(PsomError::LengthMismatch {
                what: "points (must be a multiple of dims)",
                expected: (points.len() / n + 1) * n,
                got: points.len(),
            });
        }
        Ok(points.len() / n)
    }

    /// [`Psom::jacobian_batch`] with reusable scratch and tuning (split, chunk, threads as for
    /// [`Psom::eval_batch_with`]).
    pub fn jacobian_batch_with(
        &self,
        ws: &mut BatchWorkspace,
        points: &[f64],
        values_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        let n = self.dims();
        let m = self.outputs;
        let nq = self.batch_len(points)?;
        check_len("values_out", values_out, nq * m)?;
        check_len("jac_out", jac_out, nq * m * n)?;
        check_finite("points", points)?;
        if nq == 0 {
            return Ok(());
        }
        let shape = self.grid.shape();
        let k = ws
            .split
            .unwrap_or_else(|| self.jacobian_batch_split())
            .clamp(1, n);
        let a: usize = shape[..k].iter().product();
        let r = self.weights.len() / a;
        let rt = r / m;
        // T (R per query) and V (A·m per query) share one buffer: the passes on T finish first.
        let tv = r.max(a * m);
        let chunk = ws.round_len(a + rt + tv, nq);
        for (buf, len) in [
            (&mut ws.basis_rows, chunk * a),
            (&mut ws.partial, chunk * tv),
            (&mut ws.trail_rows, chunk * rt),
            (&mut ws.trailing_first, self.weights.len()),
        ] {
            if buf.len() < len {
                buf.resize(len, 0.0);
            }
        }
        let seq = ws.threads == 1;
        let groups = if seq { 1 } else { ws.groups() };
        let qmax = shape.iter().copied().max().unwrap_or(1);
        let grid = &self.grid;
        move_trailing_first(&self.weights, &mut ws.trailing_first, a, rt, m, seq);
        let wt = &ws.trailing_first[..a * r];
        let lead_shape: Vec<usize> = shape[..k].to_vec();
        let trail_shape: Vec<usize> = shape[k..].to_vec();
        let nr = n - k;
        let buf_len =
            contract::buffer_len(&lead_shape, m, contract::Order::Jacobian).max(if nr > 0 {
                contract::buffer_len(&trail_shape, m, contract::Order::Jacobian)
            } else {
                0
            });
        let make_scratch = || JacScratch {
            tables: vec![0.0; 3 * qmax * n],
            offsets: (0..n).map(|j| 3 * qmax * j).collect(),
            buf_a: vec![0.0; buf_len],
            buf_b: vec![0.0; buf_len],
            value: vec![0.0; m],
            jac: vec![0.0; m * n],
        };
        // Forward mode over the dimensions `dims` (shape `sub_shape`) of one point's row `x`
        // (`sub_shape ++ [m]`): the value into `value` (or the scratch) and the derivatives into
        // the point's Jacobian columns `dims`.
        let forward = |x: &[f64],
                       p: &[f64],
                       dims: std::ops::Range<usize>,
                       sub_shape: &[usize],
                       value: Option<&mut [f64]>,
                       jo: &mut [f64],
                       sc: &mut JacScratch| {
            for j in dims.clone() {
                let ax = &grid.axes()[j];
                let q = ax.nodes;
                let o = sc.offsets[j];
                let (l, rest) = sc.tables[o..o + 3 * q].split_at_mut(q);
                let (d1, d2) = rest.split_at_mut(q);
                basis::jets(ax.kind, grid.coords(j), grid.denoms(j), p[j], l, d1, d2);
            }
            let nd = dims.len();
            let tables = Tables {
                data: &sc.tables,
                offsets: &sc.offsets[dims.start..dims.end],
                shape: sub_shape,
            };
            contract::contract_full(
                x,
                m,
                &tables,
                contract::Order::Jacobian,
                &mut sc.buf_a,
                &mut sc.buf_b,
                value.unwrap_or(&mut sc.value),
                &mut sc.jac[..m * nd],
                &mut [],
            );
            for o in 0..m {
                jo[o * n + dims.start..o * n + dims.end]
                    .copy_from_slice(&sc.jac[o * nd..(o + 1) * nd]);
            }
        };
        for (pts, (vals, jacs)) in points.chunks(chunk * n).zip(
            values_out
                .chunks_mut(chunk * m)
                .zip(jac_out.chunks_mut(chunk * m * n)),
        ) {
            let c = pts.len() / n;
            let lead_rows = &mut ws.basis_rows[..c * a];
            let trail_rows = &mut ws.trail_rows[..c * rt];
            // Value Kronecker rows of the leading and of the trailing dimensions.
            let fill = |((lr, tr), p): ((&mut [f64], &mut [f64]), &[f64]), l: &mut Vec<f64>| {
                kron_row(grid, 0..k, p, lr, l);
                kron_row(grid, k..n, p, tr, l);
            };
            if seq {
                let mut l = vec![0.0; qmax];
                lead_rows
                    .chunks_mut(a)
                    .zip(trail_rows.chunks_mut(rt))
                    .zip(pts.chunks(n))
                    .for_each(|x| fill(x, &mut l));
            } else {
                lead_rows
                    .par_chunks_mut(a)
                    .zip(trail_rows.par_chunks_mut(rt))
                    .zip(pts.par_chunks(n))
                    .with_min_len(8)
                    .for_each_init(|| vec![0.0; qmax], |l, x| fill(x, l));
            }
            // T = W·B; per point, the value and the trailing derivatives from its row of T.
            let t_buf = &mut ws.partial[..c * r];
            gemm_by_queries(t_buf, &self.weights, r, lead_rows, c, groups);
            let trailing = |((t, p), (v, jo)): TrailingTask<'_>, sc: &mut JacScratch| {
                if nr == 0 {
                    v.copy_from_slice(&t[..m]);
                } else {
                    forward(t, p, k..n, &trail_shape, Some(v), jo, sc);
                }
            };
            if seq {
                let mut sc = make_scratch();
                t_buf
                    .chunks(r)
                    .zip(pts.chunks(n))
                    .zip(vals.chunks_mut(m).zip(jacs.chunks_mut(m * n)))
                    .for_each(|x| trailing(x, &mut sc));
            } else {
                t_buf
                    .par_chunks(r)
                    .zip(pts.par_chunks(n))
                    .zip(vals.par_chunks_mut(m).zip(jacs.par_chunks_mut(m * n)))
                    .with_min_len(4)
                    .for_each_init(make_scratch, |sc, x| trailing(x, sc));
            }
            // V = Wᵗ·C; per point, the leading derivatives from its column of V.
            let v_buf = &mut ws.partial[..c * a * m];
            gemm_by_queries(v_buf, wt, a * m, trail_rows, c, groups);
            let leading = |((v, p), jo): ((&[f64], &[f64]), &mut [f64]), sc: &mut JacScratch| {
                forward(v, p, 0..k, &lead_shape, None, jo, sc);
            };
            if seq {
                let mut sc = make_scratch();
                v_buf
                    .chunks(a * m)
                    .zip(pts.chunks(n))
                    .zip(jacs.chunks_mut(m * n))
                    .for_each(|x| leading(x, &mut sc));
            } else {
                v_buf
                    .par_chunks(a * m)
                    .zip(pts.par_chunks(n))
                    .zip(jacs.par_chunks_mut(m * n))
                    .with_min_len(4)
                    .for_each_init(make_scratch, |sc, x| leading(x, sc));
            }
        }
        Ok(())
    }

    /// [`Psom::eval_batch`] with reusable scratch and tuning.
    pub fn eval_batch_with(
        &self,
        ws: &mut BatchWorkspace,
        points: &[f64],
        out: &mut [f64],
    ) -> Result<(), PsomError> {
        let n = self.dims();
        let m = self.outputs;
        let nq = self.batch_len(points)?;
        check_len("out", out, nq * m)?;
        check_finite("points", points)?;
        if nq == 0 {
            return Ok(());
        }
        let shape = self.grid.shape();
        let k = ws.split.unwrap_or_else(|| self.batch_split()).clamp(1, n);
        let a: usize = shape[..k].iter().product();
        let r = self.weights.len() / a;
        let chunk = ws.round_len(a + r, nq);
        if ws.basis_rows.len() < chunk * a {
            ws.basis_rows.resize(chunk * a, 0.0);
        }
        if ws.partial.len() < chunk * r {
            ws.partial.resize(chunk * r, 0.0);
        }
        let seq = ws.threads == 1;
        let groups = if seq { 1 } else { ws.groups() };
        let qmax = shape.iter().copied().max().unwrap_or(1);
        let grid = &self.grid;
        for (pts, outs) in points.chunks(chunk * n).zip(out.chunks_mut(chunk * m)) {
            let c = pts.len() / n;
            let rows = &mut ws.basis_rows[..c * a];
            let part = &mut ws.partial[..c * r];
            // Kronecker rows of the leading k bases.
            let fill = |(row, p): (&mut [f64], &[f64]), l: &mut Vec<f64>| {
                kron_row(grid, 0..k, p, row, l);
            };
            if seq {
                let mut l = vec![0.0; qmax];
                rows.chunks_mut(a)
                    .zip(pts.chunks(n))
                    .for_each(|x| fill(x, &mut l));
            } else {
                rows.par_chunks_mut(a)
                    .zip(pts.par_chunks(n))
                    .with_min_len(8)
                    .for_each_init(|| vec![0.0; qmax], |l, x| fill(x, l));
            }
            gemm_by_queries(part, &self.weights, r, rows, c, groups);
            // Remaining dimensions, per query, in place.
            let finish = |((t, p), o): ((&mut [f64], &[f64]), &mut [f64]), l: &mut Vec<f64>| {
                let mut cur = t.len();
                for j in k..n {
                    let ax = &grid.axes()[j];
                    let q = ax.nodes;
                    basis::values(ax.kind, grid.coords(j), grid.denoms(j), p[j], &mut l[..q]);
                    cur = contract::contract_in_place(&mut t[..cur], &l[..q]);
                }
                o.copy_from_slice(&t[..m]);
            };
            if seq {
                let mut l = vec![0.0; qmax];
                part.chunks_mut(r)
                    .zip(pts.chunks(n))
                    .zip(outs.chunks_mut(m))
                    .for_each(|x| finish(x, &mut l));
            } else {
                part.par_chunks_mut(r)
                    .zip(pts.par_chunks(n))
                    .zip(outs.par_chunks_mut(m))
                    .with_min_len(8)
                    .for_each_init(|| vec![0.0; qmax], |l, x| finish(x, l));
            }
        }
        Ok(())
    }
}

/// `dst = lhs · rhs` for `queries` columns (column-major; `lhs` has `rows` rows, `rhs` and
/// `dst` hold one column per query), the queries split into `groups` contiguous groups whose products run sequentially,
/// each on its own rayon thread. With the `openblas` feature, one OpenBLAS product instead,
/// threaded by OpenBLAS.
fn gemm_by_queries(
    dst: &mut [f64],
    lhs: &[f64],
    rows: usize,
    rhs: &[f64],
    queries: usize,
    groups: usize,
) {
    let depth = lhs.len() / rows;
    let (dst, rhs) = (&mut dst[..rows * queries], &rhs[..depth * queries]);
    #[cfg(feature = "openblas")]
    if openblas::gemm(dst, lhs, rhs, rows, depth, queries) {
        return;
    }
    let lhs = MatRef::from_column_major_slice(lhs, rows, depth);
    let one = |d: &mut [f64], b: &[f64]| {
        let c = b.len() / depth;
        matmul(
            MatMut::from_column_major_slice_mut(d, rows, c),
            Accum::Replace,
            lhs,
            MatRef::from_column_major_slice(b, depth, c),
            1.0,
            Par::Seq,
        );
    };
    let groups = groups.clamp(1, queries);
    if groups == 1 {
        one(dst, rhs);
    } else {
        let per = queries.div_ceil(groups);
        dst.par_chunks_mut(rows * per)
            .zip(rhs.par_chunks(depth * per))
            .for_each(|(d, b)| one(d, b));
    }
}

/// The weights (`A × Rₜ` blocks of `m`, leading nodes outermost) copied with the trailing
/// nodes outermost: `dst[(β·A + α)·m + o] = w[(α·Rₜ + β)·m + o]`, so that `dst` read
/// column-major as an `A·m × Rₜ` matrix contracts the trailing dimensions in one GEMM.
fn move_trailing_first(w: &[f64], dst: &mut [f64], a: usize, rt: usize, m: usize, seq: bool) {
    // Trailing nodes per task: the task reads `TILE·m` contiguous weights per leading node.
    const TILE: usize = 16;
    let tile = |(ti, d): (usize, &mut [f64])| {
        let b0 = ti * TILE;
        let nb = d.len() / (a * m);
        for al in 0..a {
            let src = &w[(al * rt + b0) * m..(al * rt + b0 + nb) * m];
            for (j, s) in src.chunks_exact(m).enumerate() {
                d[(j * a + al) * m..(j * a + al + 1) * m].copy_from_slice(s);
            }
        }
    };
    let dst = &mut dst[..a * rt * m];
    if seq {
        dst.chunks_mut(TILE * a * m).enumerate().for_each(tile);
    } else {
        dst.par_chunks_mut(TILE * a * m).enumerate().for_each(tile);
    }
}

/// One point's trailing pass in [`Psom::jacobian_batch_with`]: ((row of `T`, point), (value
/// out, Jacobian out)).
type TrailingTask<'a> = ((&'a [f64], &'a [f64]), (&'a mut [f64], &'a mut [f64]));

/// Per-thread scratch of [`Psom::jacobian_batch_with`].
struct JacScratch {
    /// `[l, l′, l″]` tables of every axis, `3·qmax` apart.
    tables: Vec<f64>,
    offsets: Vec<usize>,
    buf_a: Vec<f64>,
    buf_b: Vec<f64>,
    /// The value again from `V` (discarded).
    value: Vec<f64>,
    /// Jacobian columns of one group of axes.
    jac: Vec<f64>,
}

/// Kronecker product of the value bases of `dims` at `p` into `row` (last axis fastest).
fn kron_row(
    grid: &crate::Grid,
    dims: std::ops::Range<usize>,
    p: &[f64],
    row: &mut [f64],
    l: &mut [f64],
) {
    row[0] = 1.0;
    let mut cur = 1;
    for j in dims {
        let ax = &grid.axes()[j];
        let q = ax.nodes;
        basis::values(ax.kind, grid.coords(j), grid.denoms(j), p[j], &mut l[..q]);
        for i in (0..cur).rev() {
            let v = row[i];
            for b in (0..q).rev() {
                row[i * q + b] = v * l[b];
            }
        }
        cur *= q;
    }
}

#[cfg(test)]
mod tests {
    use crate::{Axis, BatchWorkspace, Grid, Psom};

    #[test]
    fn batches_match_single_points_for_every_split_thread_count_and_round() {
        let grid = Grid::new(vec![
            Axis::equidistant(-1.0, 1.0, 3),
            Axis::trigonometric(-0.7, 0.9, 5),
            Axis::chebyshev(0.0, 2.0, 4),
            Axis::equidistant(-0.5, 0.5, 1),
            Axis::equidistant(-1.0, 0.0, 2),
        ])
        .unwrap();
        let (n, m) = (5, 3);
        let vals: Vec<f64> = (0..grid.len() * m)
            .map(|i| ((i * 37 % 101) as f64 * 0.017).sin())
            .collect();
        let psom = Psom::from_values(grid, m, vals).unwrap();
        let nq = 37;
        let pts: Vec<f64> = (0..nq * n)
            .map(|i| ((i * 13 % 29) as f64 / 29.0) * 1.6 - 0.8)
            .collect();
        let (mut v1, mut j1) = (vec![0.0; m], vec![0.0; m * n]);
        for split in [None, Some(1), Some(2), Some(3), Some(4), Some(5)] {
            for (threads, chunk) in [(0, None), (1, Some(5)), (3, Some(7)), (4, None)] {
                let mut ws = BatchWorkspace::new();
                ws.set_split(split);
                ws.set_threads(threads);
                ws.set_chunk(chunk);
                let (mut v, mut j) = (vec![0.0; nq * m], vec![0.0; nq * m * n]);
                psom.jacobian_batch_with(&mut ws, &pts, &mut v, &mut j)
                    .unwrap();
                let mut e = vec![0.0; nq * m];
                psom.eval_batch_with(&mut ws, &pts, &mut e).unwrap();
                for q in 0..nq {
                    psom.jacobian(&pts[q * n..(q + 1) * n], &mut v1, &mut j1)
                        .unwrap();
                    for o in 0..m {
                        assert!((v[q * m + o] - v1[o]).abs() < 1e-12, "{split:?} value");
                        assert!((e[q * m + o] - v1[o]).abs() < 1e-12, "{split:?} eval");
                    }
                    for e in 0..m * n {
                        let got = j[q * m * n + e];
                        assert!((got - j1[e]).abs() < 1e-11, "{split:?} {threads} jac {e}");
                    }
                }
            }
        }
    }
}
