//! The [`Psom`] map: construction, single-point evaluation and derivatives, and [`Workspace`].

use crate::basis;
use crate::contract::{self, Order, Tables};
use crate::grid::{check_finite, check_len};
use crate::{Grid, PsomError};
use serde::{Deserialize, Serialize};

/// A Parameterized Self-Organizing Map: a grid and one weight vector of `outputs` numbers per
/// node, interpolated by the tensor-product cardinal basis `w(s) = Σₐ Hₐ(s)·wₐ`.
///
/// Weights are node-major: node `a` (in the [`Grid`] node order, first dimension slowest) owns
/// `weights[a·outputs..(a+1)·outputs]`.
///
/// Serialised (serde/JSON) as `{"grid": {"axes": [{"lo", "hi", "nodes", "kind"}, …]},
/// "outputs": m, "weights": [...]}`, validated on load like [`Psom::from_values`].
///
/// Points outside the grid's ranges are allowed: the map then *extrapolates* its polynomials
/// (or trigonometric polynomials), which grows quickly away from the box — use the grid range
/// for anything that must be trusted.
///
/// ```
/// use kinedec_psom::{Axis, Grid, Psom};
/// let grid = Grid::new(vec![Axis::equidistant(0.0, 1.0, 3); 2])?;
/// // f(x, y) = x² + y, quadratic in x (q = 3 reproduces it exactly).
/// let psom = Psom::from_fn(grid, 1, |s, out| out[0] = s[0] * s[0] + s[1])?;
/// let mut out = [0.0];
/// psom.eval(&[0.3, 0.7], &mut out)?;
/// assert!((out[0] - (0.09 + 0.7)).abs() < 1e-14);
/// # Ok::<(), kinedec_psom::PsomError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "PsomData", into = "PsomData")]
pub struct Psom {
    pub(crate) grid: Grid,
    pub(crate) outputs: usize,
    pub(crate) weights: Vec<f64>,
}

/// Serialised form; validated into a [`Psom`] on load.
#[derive(Serialize, Deserialize)]
pub(crate) struct PsomData {
    grid: Grid,
    outputs: usize,
    weights: Vec<f64>,
}

impl TryFrom<PsomData> for Psom {
    type Error = PsomError;
    fn try_from(d: PsomData) -> Result<Self, PsomError> {
        Psom::from_values(d.grid, d.outputs, d.weights)
    }
}

impl From<Psom> for PsomData {
    fn from(p: Psom) -> Self {
        PsomData {
            grid: p.grid,
            outputs: p.outputs,
            weights: p.weights,
        }
    }
}

/// Reusable scratch memory for evaluation, so that hot loops do not allocate.
///
/// One workspace can serve any number of maps (it grows to the largest); it is not shared
/// between threads — give each thread its own.
#[derive(Debug, Clone, Default)]
pub struct Workspace {
    pub(crate) tables: Vec<f64>,
    pub(crate) offsets: Vec<usize>,
    pub(crate) shape: Vec<usize>,
    pub(crate) buf_a: Vec<f64>,
    pub(crate) buf_b: Vec<f64>,
    pub(crate) starts: Vec<usize>,
    pub(crate) gather: Vec<f64>,
}

impl Workspace {
    /// An empty workspace; it grows on first use (`const`, so it can seed a `thread_local!`).
    pub const fn new() -> Self {
        Self {
            tables: Vec::new(),
            offsets: Vec::new(),
            shape: Vec::new(),
            buf_a: Vec::new(),
            buf_b: Vec::new(),
            starts: Vec::new(),
            gather: Vec::new(),
        }
    }

    /// Fill the basis tables for point `s` on `grid` (derivative orders up to `order`).
    pub(crate) fn fill_tables(&mut self, grid: &Grid, s: &[f64], order: Order) {
        let n = grid.dims();
        self.shape.clear();
        self.offsets.clear();
        let mut off = 0;
        for j in 0..n {
            let q = grid.axes()[j].nodes;
            self.shape.push(q);
            self.offsets.push(off);
            off += 3 * q;
        }
        if self.tables.len() < off {
            self.tables.resize(off, 0.0);
        }
        for j in 0..n {
            let ax = &grid.axes()[j];
            let q = ax.nodes;
            let o = self.offsets[j];
            let t = &mut self.tables[o..o + 3 * q];
            let (l, rest) = t.split_at_mut(q);
            if order == Order::Value {
                basis::values(ax.kind, grid.coords(j), grid.denoms(j), s[j], l);
            } else {
                let (d1, d2) = rest.split_at_mut(q);
                basis::jets(ax.kind, grid.coords(j), grid.denoms(j), s[j], l, d1, d2);
            }
        }
    }

    fn ensure_buffers(&mut self, len: usize) {
        if self.buf_a.len() < len {
            self.buf_a.resize(len, 0.0);
        }
        if self.buf_b.len() < len {
            self.buf_b.resize(len, 0.0);
        }
    }
}

impl Psom {
    /// Build a map from one weight vector per node: `values` is node-major, `len × outputs`, in
    /// the [`Grid`] node order.
    ///
    /// Errors: `outputs == 0`, wrong `values` length, non-finite values.
    pub fn from_values(grid: Grid, outputs: usize, values: Vec<f64>) -> Result<Psom, PsomError> {
        if outputs == 0 {
            return Err(PsomError::ZeroOutputs);
        }
        let expected = grid
            .len()
            .checked_mul(outputs)
            .ok_or(PsomError::GridTooLarge {
                what: "weight count",
            })?;
        check_len("values", &values, expected)?;
        check_finite("values", &values)?;
        Ok(Psom {
            grid,
            outputs,
            weights: values,
        })
    }

    /// Build a map by evaluating `f(node, out)` at every node, in node order (`out` has length
    /// `outputs` and starts zeroed). Errors as [`Psom::from_values`] (e.g. `f` wrote a NaN).
    pub fn from_fn(
        grid: Grid,
        outputs: usize,
        mut f: impl FnMut(&[f64], &mut [f64]),
    ) -> Result<Psom, PsomError> {
        if outputs == 0 {
            return Err(PsomError::ZeroOutputs);
        }
        let total = grid
            .len()
            .checked_mul(outputs)
            .ok_or(PsomError::GridTooLarge {
                what: "weight count",
            })?;
        // A Vec holds at most isize::MAX bytes; past that `vec!` panics ("capacity overflow").
        if total > isize::MAX as usize / std::mem::size_of::<f64>() {
            return Err(PsomError::GridTooLarge {
                what: "weight bytes",
            });
        }
        let mut values = vec![0.0; total];
        let mut node = vec![0.0; grid.dims()];
        for (i, out) in values.chunks_exact_mut(outputs).enumerate() {
            grid.node_into(i, &mut node)?;
            f(&node, out);
        }
        Psom::from_values(grid, outputs, values)
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Number of input dimensions (`grid().dims()`).
    pub fn dims(&self) -> usize {
        self.grid.dims()
    }

    /// Number of outputs `m`.
    pub fn outputs(&self) -> usize {
        self.outputs
    }

    /// The weights, node-major (`len × outputs`).
    pub fn weights(&self) -> &[f64] {
        &self.weights
    }

    /// The weight vector of node `index`.
    pub fn node_weights(&self, index: usize) -> Result<&[f64], PsomError> {
        if index >= self.grid.len() {
            return Err(PsomError::NodeOutOfRange {
                index,
                len: self.grid.len(),
            });
        }
        Ok(&self.weights[index * self.outputs..(index + 1) * self.outputs])
    }

    /// Replace all weights (same shape and finiteness rules as [`Psom::from_values`]).
    pub fn set_weights(&mut self, values: Vec<f64>) -> Result<(), PsomError> {
        check_len("values", &values, self.weights.len())?;
        check_finite("values", &values)?;
        self.weights = values;
        Ok(())
    }

    /// Consume the map, returning its grid and weights.
    pub fn into_parts(self) -> (Grid, usize, Vec<f64>) {
        (self.grid, self.outputs, self.weights)
    }

    fn check_out(&self, what: &'static str, out: &[f64], expected: usize) -> Result<(), PsomError> {
        check_len(what, out, expected)
    }

    /// Evaluate `w(s)` into `out` (length `outputs`). Allocates scratch; use
    /// [`Psom::eval_with`] in loops.
    pub fn eval(&self, s: &[f64], out: &mut [f64]) -> Result<(), PsomError> {
        self.eval_with(&mut Workspace::new(), s, out)
    }

    /// Evaluate `w(s)` into `out`, using `ws` for scratch (no allocation once it has grown).
    pub fn eval_with(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.grid.check_point("s", s)?;
        self.check_out("out", out, self.outputs)?;
        self.run(ws, s, Order::Value, out, &mut [], &mut []);
        Ok(())
    }

    /// Value and Jacobian `∂w/∂s` at `s`: `value_out` has length `outputs`, `jac_out` is
    /// `outputs × dims` row-major (`jac_out[o·dims + j] = ∂w_o/∂s_j`). Correct on grid lines.
    /// Costs about 2× [`Psom::eval`] (the weights are streamed once with two bases).
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::new(vec![Axis::equidistant(0.0, 1.0, 3), Axis::trigonometric(-1.0, 1.0, 3)])?;
    /// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0] * s[0] * s[1].sin())?;
    /// let (mut v, mut j) = ([0.0], [0.0; 2]);
    /// psom.jacobian(&[0.5, 0.0], &mut v, &mut j)?; // exactly on a grid line of axis 1
    /// assert!(j[0].abs() < 1e-14 && (j[1] - 0.25).abs() < 1e-14);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn jacobian(
        &self,
        s: &[f64],
        value_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.jacobian_with(&mut Workspace::new(), s, value_out, jac_out)
    }

    /// [`Psom::jacobian`] with reusable scratch.
    pub fn jacobian_with(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        value_out: &mut [f64],
        jac_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.grid.check_point("s", s)?;
        self.check_out("value_out", value_out, self.outputs)?;
        self.check_out("jac_out", jac_out, self.outputs * self.dims())?;
        self.run(ws, s, Order::Jacobian, value_out, jac_out, &mut []);
        Ok(())
    }

    /// Value, Jacobian and Hessians at `s`: `hess_out` is `outputs × dims × dims` row-major
    /// (`hess_out[(o·dims + i)·dims + k] = ∂²w_o/∂s_i∂s_k`, symmetric). Costs about 3× eval.
    pub fn hessian(
        &self,
        s: &[f64],
        value_out: &mut [f64],
        jac_out: &mut [f64],
        hess_out: &mut [f64],
    ) -> Result<(), PsomError> {
        self.hessian_with(&mut Workspace::new(), s, value_out, jac_out, hess_out)
    }

    /// [`Psom::hessian`] with reusable scratch.
    pub fn hessian_with(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        value_out: &mut [f64],
        jac_out: &mut [f64],
        hess_out: &mut [f64],
    ) -> Result<(), PsomError> {
        let n = self.dims();
        self.grid.check_point("s", s)?;
        self.check_out("value_out", value_out, self.outputs)?;
        self.check_out("jac_out", jac_out, self.outputs * n)?;
        self.check_out("hess_out", hess_out, self.outputs * n * n)?;
        self.run(ws, s, Order::Hessian, value_out, jac_out, hess_out);
        Ok(())
    }

    /// Validated-input core of the single-point evaluations.
    pub(crate) fn run(
        &self,
        ws: &mut Workspace,
        s: &[f64],
        order: Order,
        val: &mut [f64],
        jac: &mut [f64],
        hess: &mut [f64],
    ) {
        ws.fill_tables(&self.grid, s, order);
        let len = contract::buffer_len(&ws.shape, self.outputs, order);
        ws.ensure_buffers(len);
        let tables = Tables {
            data: &ws.tables,
            offsets: &ws.offsets,
            shape: &ws.shape,
        };
        contract::contract_full(
            &self.weights,
            self.outputs,
            &tables,
            order,
            &mut ws.buf_a,
            &mut ws.buf_b,
            val,
            jac,
            hess,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Axis;
    use rand::{RngExt, SeedableRng};

    /// The plain reference of [`Psom::eval`] and [`Psom::jacobian`]: the unfused sum over every
    /// node of `Πⱼ lⱼ(sⱼ)·w` (one factor replaced by `lⱼ′` for `∂/∂sⱼ`), from the basis
    /// functions themselves, with the sum of the terms' magnitudes (the scale of rounding).
    fn plain(psom: &Psom, s: &[f64]) -> Vec<(f64, f64)> {
        let (grid, m, n) = (psom.grid(), psom.outputs(), psom.dims());
        let (mut l, mut d1) = (Vec::new(), Vec::new());
        for (j, ax) in grid.axes().iter().enumerate() {
            let q = ax.nodes;
            let (mut a, mut b, mut c) = (vec![0.0; q], vec![0.0; q], vec![0.0; q]);
            basis::jets(
                ax.kind,
                grid.coords(j),
                grid.denoms(j),
                s[j],
                &mut a,
                &mut b,
                &mut c,
            );
            l.push(a);
            d1.push(b);
        }
        // Entry `o` is the value, entry `m + o·n + j` the derivative along `j`.
        let mut out = vec![(0.0, 0.0); m + m * n];
        for a in 0..grid.len() {
            let mut idx = vec![0; n];
            let mut rest = a;
            for j in (0..n).rev() {
                idx[j] = rest % grid.axes()[j].nodes;
                rest /= grid.axes()[j].nodes;
            }
            let h: f64 = (0..n).map(|j| l[j][idx[j]]).product();
            let dh: Vec<f64> = (0..n)
                .map(|k| {
                    (0..n)
                        .map(|j| if j == k { d1[j][idx[j]] } else { l[j][idx[j]] })
                        .product()
                })
                .collect();
            for o in 0..m {
                let w = psom.weights()[a * m + o];
                out[o].0 += h * w;
                out[o].1 += (h * w).abs();
                for k in 0..n {
                    let e = &mut out[m + o * n + k];
                    e.0 += dh[k] * w;
                    e.1 += (dh[k] * w).abs();
                }
            }
        }
        out
    }

    #[test]
    fn eval_and_jacobian_match_the_plain_sum_on_random_maps_to_1e_13() {
        let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(15);
        for case in 0..40 {
            let dims = 1 + case % 4;
            let axes: Vec<Axis> = (0..dims)
                .map(|_| {
                    let lo = rng.random_range(-2.0..0.0);
                    let hi = lo + rng.random_range(0.5..3.0);
                    match rng.random_range(0..3) {
                        0 => Axis::equidistant(lo, hi, rng.random_range(2..=8)),
                        1 => Axis::chebyshev(lo, hi, rng.random_range(2..=8)),
                        _ => Axis::trigonometric(lo, hi, [3, 5, 7][rng.random_range(0..3)]),
                    }
                })
                .collect();
            let outputs = rng.random_range(1..=13);
            let grid = Grid::new(axes.clone()).unwrap();
            let psom = Psom::from_fn(grid, outputs, |_, o| {
                o.iter_mut().for_each(|v| *v = rng.random_range(-1.0..1.0))
            })
            .unwrap();
            let mut ws = Workspace::new();
            for _ in 0..5 {
                // Inside the box and up to a tenth of each range beyond it.
                let s: Vec<f64> = axes
                    .iter()
                    .map(|a| {
                        let pad = 0.1 * (a.hi - a.lo);
                        rng.random_range(a.lo - pad..=a.hi + pad)
                    })
                    .collect();
                let want = plain(&psom, &s);
                let mut val = vec![0.0; outputs];
                psom.eval_with(&mut ws, &s, &mut val).unwrap();
                let (mut v2, mut jac) = (vec![0.0; outputs], vec![0.0; outputs * dims]);
                psom.jacobian_with(&mut ws, &s, &mut v2, &mut jac).unwrap();
                let got: Vec<f64> = val.iter().chain(&jac).copied().collect();
                let jac_values = v2.iter().zip(&want);
                for (i, (&g, &(w, scale))) in got.iter().zip(&want).chain(jac_values).enumerate() {
                    assert!(
                        (g - w).abs() <= 1e-13 * scale,
                        "case {case}, entry {i}: {g} vs {w} (scale {scale})"
                    );
                }
            }
        }
    }

    #[test]
    fn weights_past_isize_max_bytes_are_an_error_not_a_panic() {
        // 4096^5 = 2^60 nodes: the count fits usize, its 2^63 bytes do not fit a Vec.
        let grid = Grid::uniform(5, Axis::equidistant(0.0, 1.0, 4096)).unwrap();
        let e = Psom::from_fn(grid, 1, |_, _| {}).unwrap_err();
        assert!(
            e.to_string()
                .contains("weight bytes overflows what this machine"),
            "{e}"
        );
        let grid = Grid::uniform(5, Axis::equidistant(0.0, 1.0, 4096)).unwrap();
        let e = Psom::from_fn(grid, 16, |_, _| {}).unwrap_err();
        assert!(
            e.to_string()
                .contains("weight count overflows what this machine"),
            "{e}"
        );
    }
}
