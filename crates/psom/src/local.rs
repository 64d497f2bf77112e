//! Local PSOM (L-PSOM): evaluation on an `m`-per-axis window of nodes around the point.
//!
//! The window on each axis holds `min(m, q)` consecutive nodes. For even `m` the point lies in
//! the central cell of its window, and the window shifts when the point crosses a node — both
//! windows contain that node and interpolate its value, so the map stays continuous. For odd `m`
//! the window is centred on the nearest node and jumps at mid-cell (discontinuous in general).
//! The window basis is the Lagrange basis on the window's nodes (trigonometric axes keep their
//! trigonometric basis when the window size is odd). Cost: `m^n · outputs`, independent of `q`.

use crate::contract::{self, Order, Tables};
use crate::{AxisKind, Psom, PsomError, Workspace, basis};

impl Psom {
    /// L-PSOM value at `s` using an `m`-per-axis window (docs/THEORY.md §5); `m ≥ 1`, use an even `m` for
    /// a continuous map. With `m ≥ max q` this equals [`Psom::eval`].
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::new(vec![Axis::equidistant(-1.0, 1.0, 9)])?;
    /// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0].exp())?;
    /// let mut out = [0.0];
    /// psom.eval_local(&[0.1], 4, &mut out)?; // cubic through the 4 nearest nodes
    /// assert!((out[0] - 0.1f64.exp()).abs() < 1e-4);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn eval_local(&self, s: &[f64], m: usize, out: &mut [f64]) -> Result<(), PsomError> {
        self.eval_local_with(&mut Workspace::new(), s, m, out)
    }

    /// [`Psom::eval_local`] with reusable scratch.
    pub fn eval_local_with(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        m: usize,
        out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.grid.check_point("s", s)?;
        crate::grid::check_len("out", out, self.outputs)?;
        self.local(ws, s, m, Order::Value, out, &mut [])
    }

    /// L-PSOM value and Jacobian (`outputs × dims` row-major) at `s`.
    pub fn jacobian_local(
        &self,
        s: &[f64],
        m: usize,
        value_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.grid.check_point("s", s)?;
        crate::grid::check_len("value_out", value_out, self.outputs)?;
        crate::grid::check_len("jac_out", jac_out, self.outputs * self.dims())?;
        self.local(
            &mut Workspace::new(),
            s,
            m,
            Order::Jacobian,
            value_out,
            jac_out,
        )
    }

    fn local(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        m: usize,
        order: Order,
        val: &mut [f64],
        jac: &mut [f64],
    ) -> Result<(), PsomError> {
        if m == 0 {
            return Err(PsomError::BadWindow { m });
        }
        let n = self.dims();
        let outs = self.outputs;
        ws.shape.clear();
        ws.offsets.clear();
        ws.starts.clear();
        let mut off = 0;
        for j in 0..n {
            let c = self.grid.coords(j);
            let q = c.len();
            let w = m.min(q);
            let start = if w == q {
                0
            } else if w.is_multiple_of(2) {
                let cell = c[..q - 1].partition_point(|&a| a <= s[j]).saturating_sub(1);
                (cell + 1).saturating_sub(w / 2).min(q - w)
            } else {
                let near = (0..q)
                    .min_by(|&a, &b| (c[a] - s[j]).abs().total_cmp(&(c[b] - s[j]).abs()))
                    .unwrap_or(0);
                near.saturating_sub((w - 1) / 2).min(q - w)
            };
            ws.shape.push(w);
            ws.offsets.push(off);
            ws.starts.push(start);
            off += 3 * w;
        }
        if ws.tables.len() < off {
            ws.tables.resize(off, 0.0);
        }
        for j in 0..n {
            let (w, start, o) = (ws.shape[j], ws.starts[j], ws.offsets[j]);
            let ax = &self.grid.axes()[j];
            let kind = if ax.kind == AxisKind::Trigonometric && w % 2 == 1 {
                AxisKind::Trigonometric
            } else {
                AxisKind::Equidistant
            };
            let sub = &self.grid.coords(j)[start..start + w];
            let den = basis::denominators(kind, sub);
            let t = &mut ws.tables[o..o + 3 * w];
            let (l, rest) = t.split_at_mut(w);
            let (d1, d2) = rest.split_at_mut(w);
            basis::jets(kind, sub, &den, s[j], l, d1, d2);
        }
        // Gather the window's weights into a contiguous tensor.
        let wlen: usize = ws.shape.iter().product::<usize>() * outs;
        if ws.gather.len() < wlen {
            ws.gather.resize(wlen, 0.0);
        }
        let full = self.grid.shape();
        let last = n - 1;
        let run = ws.shape[last] * outs;
        let rows = wlen / run;
        let mut idx = vec![0usize; n];
        for r in 0..rows {
            let mut flat = 0;
            for j in 0..n {
                let a = if j == last {
                    ws.starts[j]
                } else {
                    ws.starts[j] + idx[j]
                };
                flat = flat * full[j] + a;
            }
            let src = &self.weights[flat * outs..flat * outs + run];
            ws.gather[r * run..(r + 1) * run].copy_from_slice(src);
            for j in (0..last).rev() {
                idx[j] += 1;
                if idx[j] < ws.shape[j] {
                    break;
                }
                idx[j] = 0;
            }
        }
        let len = contract::buffer_len(&ws.shape, outs, order);
        if ws.buf_a.len() < len {
            ws.buf_a.resize(len, 0.0);
            ws.buf_b.resize(len, 0.0);
        }
        let tables = Tables {
            data: &ws.tables,
            offsets: &ws.offsets,
            shape: &ws.shape,
        };
        contract::contract_full(
            &ws.gather[..wlen],
            outs,
            &tables,
            order,
            &mut ws.buf_a,
            &mut ws.buf_b,
            val,
            jac,
            &mut [],
        );
        Ok(())
    }
}

/// A [`Psom`] bound to an L-PSOM window size: every evaluation uses the `window`-per-axis
/// sub-grid around the point ([`Psom::eval_local`]).
///
/// ```
/// use kinedec_psom::{Axis, Grid, LocalPsom, Psom};
/// let grid = Grid::uniform(2, Axis::equidistant(0.0, 1.0, 20))?;
/// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0] + s[1] * s[1])?;
/// let local = LocalPsom::new(psom, 4)?;
/// let mut out = [0.0];
/// local.eval(&[0.31, 0.47], &mut out)?;
/// assert!((out[0] - (0.31 + 0.47 * 0.47)).abs() < 1e-12);
/// # Ok::<(), kinedec_psom::PsomError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LocalPsom {
    psom: Psom,
    window: usize,
}

impl LocalPsom {
    /// Wrap `psom` with window size `window ≥ 1` (even for continuity).
    pub fn new(psom: Psom, window: usize) -> Result<Self, PsomError> {
        if window == 0 {
            return Err(PsomError::BadWindow { m: window });
        }
        Ok(Self { psom, window })
    }

    /// The wrapped map.
    pub fn psom(&self) -> &Psom {
        &self.psom
    }

    /// The window size per axis.
    pub fn window(&self) -> usize {
        self.window
    }

    /// Unwrap the map.
    pub fn into_inner(self) -> Psom {
        self.psom
    }

    /// Windowed value at `s`.
    pub fn eval(&self, s: &[f64], out: &mut [f64]) -> Result<(), PsomError> {
        self.psom.eval_local(s, self.window, out)
    }

    /// Windowed value at `s` with reusable scratch.
    pub fn eval_with(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.psom.eval_local_with(ws, s, self.window, out)
    }

    /// Windowed value and Jacobian (`outputs × dims` row-major) at `s`.
    pub fn jacobian(
        &self,
        s: &[f64],
        value_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.psom.jacobian_local(s, self.window, value_out, jac_out)
    }
}
