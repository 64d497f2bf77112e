//! Batched evaluation as one dense matrix product (faer GEMM) plus a small per-query remainder.
//!
//! With the weights viewed as a matrix `W` of shape `A × R` — `A = Π_{j<k} qⱼ` (the first `k`
//! dimensions), `R = Π_{j≥k} qⱼ · m` — the contraction over the first `k` dimensions for a batch
//! of queries is `T = B·W`, where row `i` of `B` is the Kronecker product of the query's first `k`
//! basis vectors (cheap: `A` multiplies). The remaining `n − k` dimensions are contracted per
//! query on its row of `T` (`≈ R` multiply-adds), in place. `k` is chosen to minimise the
//! non-GEMM work `A + R`, so almost all multiply-adds run inside the GEMM.

use crate::basis;
use crate::contract;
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
    /// `jac_out`: `n × outputs × dims`, each point's block as in [`Psom::jacobian`]). Runs the
    /// single-point forward-mode contraction per point in parallel (each streams all weights
    /// once, so for large maps prefer few points or [`Psom::eval_batch`] for values).
    pub fn jacobian_batch(
        &self,
        points: &[f64],
        values_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        let n = self.dims();
        let m = self.outputs;
        if !points.len().is_multiple_of(n) {
            return Err(PsomError::LengthMismatch {
                what: "points (must be a multiple of dims)",
                expected: (points.len() / n + 1) * n,
                got: points.len(),
            });
        }
        let nq = points.len() / n;
        check_len("values_out", values_out, nq * m)?;
        check_len("jac_out", jac_out, nq * m * n)?;
        check_finite("points", points)?;
        points
            .par_chunks(n)
            .zip(values_out.par_chunks_mut(m))
            .zip(jac_out.par_chunks_mut(m * n))
            .for_each_init(crate::Workspace::new, |ws, ((p, v), j)| {
                self.run(ws, p, crate::contract::Order::Jacobian, v, j, &mut []);
            });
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
        if !points.len().is_multiple_of(n) {
            return Err(PsomError::LengthMismatch {
                what: "points (must be a multiple of dims)",
                expected: (points.len() / n + 1) * n,
                got: points.len(),
            });
        }
        let nq = points.len() / n;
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
                    row[0] = 1.0;
                    let mut cur = 1;
                    for j in 0..k {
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
