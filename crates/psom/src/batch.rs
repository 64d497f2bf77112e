//! Batched evaluation as one dense matrix product (faer GEMM) plus a small per-query remainder.
//!
//! With the weights viewed as a matrix `W` of shape `A × R` — `A = Π_{j<k} qⱼ` (the first `k`
//! dimensions), `R = Π_{j≥k} qⱼ · m` — the contraction over the first `k` dimensions for a batch
//! of queries is `T = B·W`, where row `i` of `B` is the Kronecker product of the query's first `k`
//! basis vectors (cheap: `A` multiplies). The remaining `n − k` dimensions are contracted per
//! query on its row of `T` (`≈ R` multiply-adds), in place. `k` is chosen to minimise the
//! non-GEMM work `A + R`, so almost all multiply-adds run inside the GEMM.

use crate::basis;
use crate::contract::{self, Tables};
use crate::grid::{check_finite, check_len};
use crate::{Psom, PsomError};
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use rayon::prelude::*;

/// Scratch memory and tuning for [`Psom::eval_batch_with`].
#[derive(Debug, Clone, Default)]
pub struct BatchWorkspace {
    basis_rows: Vec<f64>,
    partial: Vec<f64>,
    trail_rows: Vec<f64>,
    lead_partial: Vec<f64>,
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

    /// Force the number of queries per GEMM (at least 1); `None` chooses automatically (as many
    /// as fit in about 32 MB of scratch, at most 1024).
    pub fn set_chunk(&mut self, c: Option<usize>) {
        self.chunk = c;
    }

    /// Number of threads for the GEMM and the per-query work (0 = rayon's pool size, the
    /// default; 1 = sequential).
    pub fn set_threads(&mut self, threads: usize) {
        self.threads = threads;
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
    /// `R = Rₜ·m` trailing entries (at [`Psom::jacobian_batch_split`]): `T = W·B` contracts the leading
    /// dimensions with each point's value basis (exactly `eval_batch`'s product), and forward
    /// mode on the point's row of `T` gives the value and the derivatives along the trailing
    /// dimensions; `V_α = W_α·C` (one `m × Rₜ` by `Rₜ × points` product per leading node `α`)
    /// contracts the trailing dimensions instead, and forward mode over the `A·m` entries of
    /// the point's `V` gives the derivatives along the leading ones. Cost ≈ 2 × `eval_batch`.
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
        // About 64 MB of scratch (the V and T blocks dominate).
        let chunk = ws
            .chunk
            .unwrap_or_else(|| ((1usize << 23) / (a * m + r + a + rt)).clamp(16, 1024))
            .clamp(1, nq);
        for (buf, len) in [
            (&mut ws.basis_rows, chunk * a),
            (&mut ws.partial, chunk * r),
            (&mut ws.trail_rows, chunk * rt),
            (&mut ws.lead_partial, chunk * a * m),
        ] {
            if buf.len() < len {
                buf.resize(len, 0.0);
            }
        }
        let seq = ws.threads == 1;
        let par = if seq {
            Par::Seq
        } else {
            Par::rayon(ws.threads)
        };
        let qmax = shape.iter().copied().max().unwrap_or(1);
        let w_mat = MatRef::from_column_major_slice(&self.weights[..], r, a);
        let grid = &self.grid;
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
            l: vec![0.0; qmax],
            tables: vec![0.0; 3 * qmax * n],
            offsets: (0..n).map(|j| 3 * qmax * j).collect(),
            buf_a: vec![0.0; buf_len],
            buf_b: vec![0.0; buf_len],
            gather: vec![0.0; a * m],
            value: vec![0.0; m],
            jac: vec![0.0; m * n],
        };
        for (pts, (vals, jacs)) in points.chunks(chunk * n).zip(
            values_out
                .chunks_mut(chunk * m)
                .zip(jac_out.chunks_mut(chunk * m * n)),
        ) {
            let c = pts.len() / n;
            let lead_rows = &mut ws.basis_rows[..c * a];
            let trail_rows = &mut ws.trail_rows[..c * rt];
            let part = &mut ws.partial[..c * r];
            let v_buf = &mut ws.lead_partial[..c * a * m];
            // Value Kronecker rows of the leading and of the trailing dimensions.
            let fill = |((lr, tr), p): ((&mut [f64], &mut [f64]), &[f64]), sc: &mut JacScratch| {
                kron_row(grid, 0..k, p, lr, &mut sc.l);
                kron_row(grid, k..n, p, tr, &mut sc.l);
            };
            if seq {
                let mut sc = make_scratch();
                lead_rows
                    .chunks_mut(a)
                    .zip(trail_rows.chunks_mut(rt))
                    .zip(pts.chunks(n))
                    .for_each(|x| fill(x, &mut sc));
            } else {
                lead_rows
                    .par_chunks_mut(a)
                    .zip(trail_rows.par_chunks_mut(rt))
                    .zip(pts.par_chunks(n))
                    .with_min_len(8)
                    .for_each_init(make_scratch, |sc, x| fill(x, sc));
            }
            let b_mat = MatRef::from_column_major_slice(&lead_rows[..], a, c);
            let t_mat = MatMut::from_column_major_slice_mut(&mut part[..], r, c);
            matmul(t_mat, Accum::Replace, w_mat, b_mat, 1.0, par);
            // V_α = W_α · C for every leading node α (W_α: m × Rₜ, C: Rₜ × c).
            let c_mat = MatRef::from_column_major_slice(&trail_rows[..], rt, c);
            let weights = &self.weights;
            let per_alpha = |(al, vb): (usize, &mut [f64])| {
                let w_a = MatRef::from_column_major_slice(&weights[al * r..(al + 1) * r], m, rt);
                let v_a = MatMut::from_column_major_slice_mut(vb, m, c);
                matmul(v_a, Accum::Replace, w_a, c_mat, 1.0, Par::Seq);
            };
            if seq {
                v_buf.chunks_mut(m * c).enumerate().for_each(per_alpha);
            } else {
                v_buf.par_chunks_mut(m * c).enumerate().for_each(per_alpha);
            }
            let v_buf = &*v_buf;
            // Per point: forward mode on its row of T (trailing derivatives) and on its V
            // (leading derivatives).
            let finish = |(pi, (t, (p, (v, jo)))): PointTask<'_>, sc: &mut JacScratch| {
                for j in 0..n {
                    let ax = &grid.axes()[j];
                    let q = ax.nodes;
                    let o = sc.offsets[j];
                    let (l, rest) = sc.tables[o..o + 3 * q].split_at_mut(q);
                    let (d1, d2) = rest.split_at_mut(q);
                    basis::jets(ax.kind, grid.coords(j), grid.denoms(j), p[j], l, d1, d2);
                }
                if nr == 0 {
                    v.copy_from_slice(&t[..m]);
                } else {
                    let tables = Tables {
                        data: &sc.tables,
                        offsets: &sc.offsets[k..],
                        shape: &trail_shape,
                    };
                    contract::contract_full(
                        t,
                        m,
                        &tables,
                        contract::Order::Jacobian,
                        &mut sc.buf_a,
                        &mut sc.buf_b,
                        v,
                        &mut sc.jac[..m * nr],
                        &mut [],
                    );
                    for o in 0..m {
                        jo[o * n + k..o * n + n].copy_from_slice(&sc.jac[o * nr..(o + 1) * nr]);
                    }
                }
                for (al, g) in sc.gather.chunks_exact_mut(m).enumerate() {
                    let src = al * m * c + pi * m;
                    g.copy_from_slice(&v_buf[src..src + m]);
                }
                let tables = Tables {
                    data: &sc.tables,
                    offsets: &sc.offsets[..k],
                    shape: &lead_shape,
                };
                contract::contract_full(
                    &sc.gather,
                    m,
                    &tables,
                    contract::Order::Jacobian,
                    &mut sc.buf_a,
                    &mut sc.buf_b,
                    &mut sc.value,
                    &mut sc.jac[..m * k],
                    &mut [],
                );
                for o in 0..m {
                    jo[o * n..o * n + k].copy_from_slice(&sc.jac[o * k..(o + 1) * k]);
                }
            };
            if seq {
                let mut sc = make_scratch();
                part.chunks_mut(r)
                    .zip(
                        pts.chunks(n)
                            .zip(vals.chunks_mut(m).zip(jacs.chunks_mut(m * n))),
                    )
                    .enumerate()
                    .for_each(|x| finish(x, &mut sc));
            } else {
                part.par_chunks_mut(r)
                    .zip(
                        pts.par_chunks(n)
                            .zip(vals.par_chunks_mut(m).zip(jacs.par_chunks_mut(m * n))),
                    )
                    .enumerate()
                    .with_min_len(4)
                    .for_each_init(make_scratch, |sc, x| finish(x, sc));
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
        let chunk = ws
            .chunk
            .unwrap_or_else(|| ((1usize << 22) / (a + r)).clamp(16, 1024))
            .clamp(1, nq);
        if ws.basis_rows.len() < chunk * a {
            ws.basis_rows.resize(chunk * a, 0.0);
        }
        if ws.partial.len() < chunk * r {
            ws.partial.resize(chunk * r, 0.0);
        }
        let seq = ws.threads == 1;
        let par = if seq {
            Par::Seq
        } else {
            Par::rayon(ws.threads)
        };
        let qmax = shape.iter().copied().max().unwrap_or(1);
        let w_mat = MatRef::from_column_major_slice(&self.weights[..], r, a);
        let grid = &self.grid;
        {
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
                let b_mat = MatRef::from_column_major_slice(&rows[..], a, c);
                let t_mat = MatMut::from_column_major_slice_mut(&mut part[..], r, c);
                matmul(t_mat, Accum::Replace, w_mat, b_mat, 1.0, par);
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
        }
        Ok(())
    }
}

/// One point's work in [`Psom::jacobian_batch_with`]: (index in the chunk, (row of `T`,
/// (point, (value out, Jacobian out)))).
type PointTask<'a> = (
    usize,
    (&'a mut [f64], (&'a [f64], (&'a mut [f64], &'a mut [f64]))),
);

/// Per-thread scratch of [`Psom::jacobian_batch_with`].
struct JacScratch {
    /// One axis's basis values.
    l: Vec<f64>,
    /// `[l, l′, l″]` tables of every axis, `3·qmax` apart.
    tables: Vec<f64>,
    offsets: Vec<usize>,
    buf_a: Vec<f64>,
    buf_b: Vec<f64>,
    /// The point's `V` (`A × m`).
    gather: Vec<f64>,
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
    fn jacobian_batch_matches_single_points_for_every_split_and_thread_count() {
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
            for (threads, chunk) in [(0, None), (1, Some(5))] {
                let mut ws = BatchWorkspace::new();
                ws.set_split(split);
                ws.set_threads(threads);
                ws.set_chunk(chunk);
                let (mut v, mut j) = (vec![0.0; nq * m], vec![0.0; nq * m * n]);
                psom.jacobian_batch_with(&mut ws, &pts, &mut v, &mut j)
                    .unwrap();
                for q in 0..nq {
                    psom.jacobian(&pts[q * n..(q + 1) * n], &mut v1, &mut j1)
                        .unwrap();
                    for o in 0..m {
                        assert!((v[q * m + o] - v1[o]).abs() < 1e-12, "{split:?} value");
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
