//! Alternating least squares over the blocks, with every sample's block values, prefix and
//! suffix products kept between steps, and each block's normal equations formed as one matrix
//! product per chunk of samples (`H = Zᵀ Z` with one row of `Z` per residual row).

use kinedec_lie::{Vec12, compose_raw};
use nalgebra::{DMatrix, DVector};

use super::solve::{Problem, apply, chunked, design, identity};
use crate::{CoreError, Result};

/// The per-sample state of a sweep.
pub(crate) struct Sweeper<'a> {
    pb: &'a Problem,
    /// `vals[i * d + j]`: block `j`'s value at sample `i`.
    vals: Vec<[f64; 12]>,
    /// `suffix[i * d + j]`: what follows block `j` at sample `i` (pose: the product of the later
    /// blocks; points: the points in block `j`'s output frame).
    suffix: Vec<[f64; 12]>,
    /// `prefix[i]`: the product of the blocks before the current one at sample `i`.
    prefix: Vec<Vec12>,
}

impl<'a> Sweeper<'a> {
    pub fn new(pb: &'a Problem, w: &[Vec<f64>]) -> Self {
        let d = pb.d();
        let mut vals = Vec::with_capacity(pb.n * d);
        for i in 0..pb.n {
            for (j, wj) in w.iter().enumerate() {
                vals.push(pb.value(wj, j, i));
            }
        }
        Self {
            pb,
            vals,
            suffix: vec![[0.0; 12]; pb.n * d],
            prefix: vec![identity(); pb.n],
        }
    }

    /// Takes every block's values from `w` (after the weights changed outside a sweep).
    pub fn reset(&mut self, w: &[Vec<f64>]) {
        let d = self.pb.d();
        for i in 0..self.pb.n {
            for (j, wj) in w.iter().enumerate() {
                self.vals[i * d + j] = self.pb.value(wj, j, i);
            }
        }
    }

    /// Suffixes from the current values; prefixes reset to the identity.
    fn begin(&mut self) {
        let (pb, d) = (self.pb, self.pb.d());
        for i in 0..pb.n {
            let v = &self.vals[i * d..(i + 1) * d];
            let s = &mut self.suffix[i * d..(i + 1) * d];
            match pb.reflectors() {
                None => {
                    s[d - 1] = identity();
                    for j in (0..d - 1).rev() {
                        s[j] = compose_raw(&v[j + 1], &s[j + 1]);
                    }
                }
                Some(r) => {
                    s[d - 1] = v[d - 1];
                    if d >= 2 {
                        s[d - 2] = v[d - 1];
                    }
                    for j in (0..d.saturating_sub(2)).rev() {
                        let mut out = [0.0; 12];
                        for k in 0..r {
                            let x = apply(&v[j + 1], &s[j + 1][3 * k..3 * k + 3]);
                            out[3 * k..3 * k + 3].copy_from_slice(&x);
                        }
                        s[j] = out;
                    }
                }
            }
            self.prefix[i] = identity();
        }
    }

    /// The normal equations of block `j` at the current prefixes and suffixes:
    /// `H = Σ_i (φ_i φ_iᵀ) ⊗ (A_iᵀ D² A_i)`, `g = Σ_i φ_i ⊗ A_iᵀ D² (y_i − b_i)`, summed per
    /// basis pair `a ≤ b` over the upper triangle of `AᵀD²A` and expanded once at the end.
    fn normal(&self, j: usize) -> (DMatrix<f64>, DVector<f64>) {
        let pb = self.pb;
        let (d, p, q, m) = (pb.d(), pb.p[j], pb.q(j), pb.rows());
        let tri = q * (q + 1) / 2;
        let pairs = p * (p + 1) / 2;
        let parts = chunked(pb.n, |range| {
            let mut hs = vec![0.0; pairs * tri];
            let mut gs = vec![0.0; p * q];
            let mut gm = vec![0.0; tri];
            for i in range {
                let a = design(pb, &self.prefix[i], &self.suffix[i * d + j], j);
                let y = pb.target_row(i);
                let t = [self.prefix[i][9], self.prefix[i][10], self.prefix[i][11]];
                let mut e = [0.0; 12];
                gm.iter_mut().for_each(|v| *v = 0.0);
                for (r, row) in a.iter().enumerate().take(m) {
                    let d2 = (pb.row_weight(r)).powi(2) * pb.sw[i];
                    // b: the prefix's translation, on the position rows.
                    let b = match pb.reflectors() {
                        None if r >= 9 => t[r - 9],
                        None => 0.0,
                        Some(_) => t[r % 3],
                    };
                    let rhs = d2 * (y[r] - b);
                    let mut o = 0;
                    for k in 0..q {
                        let ak = row[k];
                        if ak == 0.0 {
                            o += q - k;
                            continue;
                        }
                        e[k] += ak * rhs;
                        let dk = d2 * ak;
                        for &akk in &row[k..q] {
                            gm[o] += dk * akk;
                            o += 1;
                        }
                    }
                }
                let phi = &pb.phi[j][i * p..(i + 1) * p];
                let mut pair = 0;
                for (x, &fa) in phi.iter().enumerate() {
                    for k in 0..q {
                        gs[x * q + k] += fa * e[k];
                    }
                    for &fb in &phi[x..] {
                        let f = fa * fb;
                        if f != 0.0 {
                            let h = &mut hs[pair * tri..(pair + 1) * tri];
                            for (hv, gv) in h.iter_mut().zip(&gm) {
                                *hv += f * gv;
                            }
                        }
                        pair += 1;
                    }
                }
            }
            (hs, gs)
        });
        let mut hs = vec![0.0; pairs * tri];
        let mut g = DVector::<f64>::zeros(p * q);
        for (ph, pg) in parts {
            hs.iter_mut().zip(&ph).for_each(|(a, b)| *a += b);
            g.iter_mut().zip(&pg).for_each(|(a, b)| *a += b);
        }
        let len = p * q;
        let mut h = DMatrix::<f64>::zeros(len, len);
        let mut pair = 0;
        for x in 0..p {
            for y2 in x..p {
                let block = &hs[pair * tri..(pair + 1) * tri];
                let mut o = 0;
                for k in 0..q {
                    for kk in k..q {
                        let v = block[o];
                        o += 1;
                        // (x,k),(y2,kk) and, G being symmetric, (x,kk),(y2,k).
                        h[(x * q + k, y2 * q + kk)] = v;
                        h[(x * q + kk, y2 * q + k)] = v;
                        h[(y2 * q + kk, x * q + k)] = v;
                        h[(y2 * q + k, x * q + kk)] = v;
                    }
                }
                pair += 1;
            }
        }
        (h, g)
    }

    /// Moves the prefixes past block `j` and refreshes its values from `wj`.
    fn advance(&mut self, j: usize, wj: Option<&[f64]>) {
        let (pb, d) = (self.pb, self.pb.d());
        for i in 0..pb.n {
            if let Some(wj) = wj {
                self.vals[i * d + j] = pb.value(wj, j, i);
            }
            if !pb.is_point_block(j) {
                self.prefix[i] = compose_raw(&self.prefix[i], &self.vals[i * d + j]);
            }
        }
    }

    /// The mean diagonal of every block's normal equations at the current weights (the scale
    /// of its ridge).
    pub fn scales(&mut self) -> Vec<f64> {
        self.begin();
        (0..self.pb.d())
            .map(|j| {
                let (h, _) = self.normal(j);
                self.advance(j, None);
                (0..h.nrows()).map(|r| h[(r, r)]).sum::<f64>() / h.nrows().max(1) as f64
            })
            .collect()
    }

    /// One sweep: every block re-fitted in closed form in turn, with the ridge `lam[j]` toward
    /// `w0[j]`.
    pub fn sweep(&mut self, w: &mut [Vec<f64>], w0: &[Vec<f64>], lam: &[f64]) -> Result<()> {
        self.begin();
        for j in 0..self.pb.d() {
            let (mut h, mut g) = self.normal(j);
            for r in 0..h.nrows() {
                h[(r, r)] += lam[j];
                g[r] += lam[j] * w0[j][r];
            }
            let chol = h.cholesky().ok_or_else(|| {
                CoreError::InvalidModel(format!(
                    "block {}: the free fit's normal equations are singular ({} samples for {} \
                     parameters); give more samples or a larger ridge",
                    j + 1,
                    self.pb.n,
                    self.pb.len(j)
                ))
            })?;
            let x = chol.solve(&g);
            if let Some(bad) = x.iter().find(|v| !v.is_finite()) {
                return Err(CoreError::NonFinite {
                    what: format!("free-fit weight of block {}", j + 1),
                    value: *bad,
                });
            }
            w[j].copy_from_slice(x.as_slice());
            self.advance(j, Some(&w[j]));
        }
        Ok(())
    }
}
