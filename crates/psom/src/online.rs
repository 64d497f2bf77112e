//! Online learning rules: normalised Widrow–Hoff (NLMS, docs/THEORY.md §5) and Walter's un-normalised rule.

use crate::contract::Order;
use crate::grid::{check_finite, check_len};
use crate::{Psom, PsomError, Workspace};

impl Psom {
    /// One NLMS step towards `target` at `s` (docs/THEORY.md §5, eq. 17):
    /// `e = x − w(s)`, `wₐ ← wₐ + ε·Hₐ(s)·e / Σ_b H_b(s)²`.
    ///
    /// Afterwards the output at `s` is `w(s) + ε·e`: `ε = 1` reproduces `target` exactly,
    /// `0 < ε < 2` shrinks the error at `s` (stable); other rates are rejected. Costs one pass over
    /// the weights.
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::new(vec![Axis::equidistant(0.0, 1.0, 3); 2])?;
    /// let mut psom = Psom::from_values(grid, 1, vec![0.0; 9])?;
    /// psom.update_nlms(&[0.3, 0.8], &[2.0], 1.0)?;
    /// let mut out = [0.0];
    /// psom.eval(&[0.3, 0.8], &mut out)?;
    /// assert!((out[0] - 2.0).abs() < 1e-12);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn update_nlms(&mut self, s: &[f64], target: &[f64], rate: f64) -> Result<(), PsomError> {
        self.update_nlms_with(&mut Workspace::new(), s, target, rate)
    }

    /// [`Psom::update_nlms`] with reusable scratch.
    pub fn update_nlms_with(
        &mut self,
        ws: &mut Workspace,
        s: &[f64],
        target: &[f64],
        rate: f64,
    ) -> Result<(), PsomError> {
        if !(rate.is_finite() && rate > 0.0 && rate < 2.0) {
            return Err(PsomError::BadRate {
                rate,
                stable: "0 < rate < 2 (1 = exact at s)",
            });
        }
        self.update(ws, s, target, rate, true)
    }

    /// One step of Walter's un-normalised rule `Δwₐ = ε·Hₐ(s)·(x − w(s))`.
    ///
    /// The output at `s` moves by `ε·Σ_b H_b(s)²·e`, so the rule is stable for
    /// `0 < ε < 2 / Σ_b H_b(s)²` (inside the grid `Σ H² ≤ 1`, so `0 < ε < 2` is safe there).
    /// The rate must be finite and positive.
    pub fn update_walter(&mut self, s: &[f64], target: &[f64], rate: f64) -> Result<(), PsomError> {
        self.update_walter_with(&mut Workspace::new(), s, target, rate)
    }

    /// [`Psom::update_walter`] with reusable scratch.
    pub fn update_walter_with(
        &mut self,
        ws: &mut Workspace,
        s: &[f64],
        target: &[f64],
        rate: f64,
    ) -> Result<(), PsomError> {
        if !(rate.is_finite() && rate > 0.0) {
            return Err(PsomError::BadRate {
                rate,
                stable: "0 < rate < 2 / Σ H(s)²",
            });
        }
        self.update(ws, s, target, rate, false)
    }

    /// `Σₐ Hₐ(s)²`, the squared norm of the basis vector at `s` (1 at a node).
    pub fn basis_norm_sq(&self, s: &[f64]) -> Result<f64, PsomError> {
        self.grid.check_point("s", s)?;
        let mut ws = Workspace::new();
        ws.fill_tables(&self.grid, s, Order::Value);
        Ok(self.norm_sq(&ws))
    }

    fn norm_sq(&self, ws: &Workspace) -> f64 {
        (0..self.dims())
            .map(|j| {
                let o = ws.offsets[j];
                ws.tables[o..o + ws.shape[j]]
                    .iter()
                    .map(|v| v * v)
                    .sum::<f64>()
            })
            .product()
    }

    fn update(
        &mut self,
        ws: &mut Workspace,
        s: &[f64],
        target: &[f64],
        rate: f64,
        normalise: bool,
    ) -> Result<(), PsomError> {
        self.grid.check_point("s", s)?;
        check_len("target", target, self.outputs)?;
        check_finite("target", target)?;
        let m = self.outputs;
        let mut e = vec![0.0; m];
        self.run(ws, s, Order::Value, &mut e, &mut [], &mut []);
        for (ei, ti) in e.iter_mut().zip(target) {
            *ei = ti - *ei;
        }
        // run() left the value tables of s in ws.
        let scale = if normalise {
            rate / self.norm_sq(ws)
        } else {
            rate
        };
        // H = HA ⊗ HB over the first and second halves of the dimensions.
        let n = self.dims();
        let h = n.div_ceil(2);
        let kron = |dims: std::ops::Range<usize>| {
            let mut v = vec![1.0];
            for j in dims {
                let o = ws.offsets[j];
                let l = &ws.tables[o..o + ws.shape[j]];
                v = v
                    .iter()
                    .flat_map(|&a| l.iter().map(move |&b| a * b))
                    .collect();
            }
            v
        };
        let (ha, hb) = (kron(0..h), kron(h..n));
        let bl = hb.len();
        for (ia, &va) in ha.iter().enumerate() {
            let block = &mut self.weights[ia * bl * m..(ia + 1) * bl * m];
            for (wb, &vb) in block.chunks_exact_mut(m).zip(&hb) {
                let c = scale * va * vb;
                for (w, ei) in wb.iter_mut().zip(&e) {
                    *w += c * ei;
                }
            }
        }
        Ok(())
    }
}
