//! The rectangular node grid: [`Axis`], [`AxisKind`] and [`Grid`].

use crate::PsomError;
use crate::basis;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Node placement and 1-D basis of one grid dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AxisKind {
    /// The paper's PSOM: nodes `lo + i·(hi − lo)/(q − 1)`, endpoints included (`q = 1`: one node
    /// at the centre); Lagrange polynomial basis of degree `q − 1`.
    Equidistant,
    /// C-PSOM (Walter & Ritter): nodes at the Chebyshev zeros `cos((2i − 1)π/(2q))`, `i = 1..q`,
    /// scaled to `[lo, hi]` and sorted ascending (the ends are *not* nodes); Lagrange basis.
    /// Much better than equidistant nodes for functions like Runge's `1/(1 + 25x²)`.
    Chebyshev,
    /// Exact trigonometric basis (docs/THEORY.md §8): `q = 2p + 1` equidistant nodes over `[lo, hi]`
    /// (endpoints included) with the cardinal basis of trigonometric polynomials of degree `p`
    /// (`1, cos s, sin s, …, cos ps, sin ps`). Reproduces such functions exactly, so a revolute
    /// joint needs only 3 nodes. Requires odd `q` and `hi − lo < 2π`.
    Trigonometric,
}

/// Largest node count allowed on one axis (a 1-D interpolant of higher degree is numerically
/// meaningless, and the check keeps malformed files from allocating absurd amounts).
pub const MAX_NODES_PER_AXIS: usize = 4096;

/// One grid dimension: `nodes` nodes over `[lo, hi]`, placed according to `kind`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Lower end of the range.
    pub lo: f64,
    /// Upper end of the range (`lo < hi`).
    pub hi: f64,
    /// Number of nodes `q ≥ 1`.
    pub nodes: usize,
    /// Node placement and basis.
    pub kind: AxisKind,
}

impl Axis {
    /// An equidistant (paper PSOM) axis.
    pub fn equidistant(lo: f64, hi: f64, nodes: usize) -> Self {
        Self {
            lo,
            hi,
            nodes,
            kind: AxisKind::Equidistant,
        }
    }

    /// A Chebyshev (C-PSOM) axis.
    pub fn chebyshev(lo: f64, hi: f64, nodes: usize) -> Self {
        Self {
            lo,
            hi,
            nodes,
            kind: AxisKind::Chebyshev,
        }
    }

    /// A trigonometric axis (odd `nodes`, `hi − lo < 2π`).
    pub fn trigonometric(lo: f64, hi: f64, nodes: usize) -> Self {
        Self {
            lo,
            hi,
            nodes,
            kind: AxisKind::Trigonometric,
        }
    }

    fn validate(&self, axis: usize) -> Result<(), PsomError> {
        if self.nodes == 0 {
            return Err(PsomError::ZeroNodes { axis });
        }
        if self.nodes > MAX_NODES_PER_AXIS {
            return Err(PsomError::TooManyNodes {
                axis,
                nodes: self.nodes,
                max: MAX_NODES_PER_AXIS,
            });
        }
        if !(self.lo.is_finite() && self.hi.is_finite() && self.lo < self.hi) {
            return Err(PsomError::BadRange {
                axis,
                lo: self.lo,
                hi: self.hi,
            });
        }
        if self.kind == AxisKind::Trigonometric {
            if self.nodes.is_multiple_of(2) {
                return Err(PsomError::TrigEvenNodes {
                    axis,
                    nodes: self.nodes,
                });
            }
            let width = self.hi - self.lo;
            if width >= 2.0 * PI {
                return Err(PsomError::TrigRangeTooWide {
                    axis,
                    lo: self.lo,
                    hi: self.hi,
                    width,
                });
            }
        }
        Ok(())
    }

    /// Node coordinates, ascending.
    fn coordinates(&self) -> Vec<f64> {
        let q = self.nodes;
        let (lo, hi) = (self.lo, self.hi);
        if q == 1 {
            return vec![0.5 * (lo + hi)];
        }
        match self.kind {
            AxisKind::Equidistant | AxisKind::Trigonometric => (0..q)
                .map(|i| {
                    if i == q - 1 {
                        hi
                    } else {
                        lo + (i as f64) * (hi - lo) / ((q - 1) as f64)
                    }
                })
                .collect(),
            AxisKind::Chebyshev => {
                let (c, h) = (0.5 * (lo + hi), 0.5 * (hi - lo));
                (1..=q)
                    .map(|i| c - h * (((2 * i - 1) as f64) * PI / (2 * q) as f64).cos())
                    .collect()
            }
        }
    }
}

/// A validated rectangular grid: the tensor product of its [`Axis`] nodes.
///
/// **Node order** (used by [`Grid::node`], [`Grid::nodes`], [`Grid::all_nodes`] and by the weight
/// layout of [`crate::Psom`]): row-major over the multi-index `(a₀, a₁, …, a_{n−1})`, the
/// *first* dimension varying slowest and the *last* fastest:
/// `index = ((a₀·q₁ + a₁)·q₂ + a₂)·… + a_{n−1}`.
///
/// ```
/// use kinedec_psom::{Axis, Grid};
/// let g = Grid::new(vec![Axis::equidistant(0.0, 1.0, 2), Axis::equidistant(-1.0, 1.0, 3)])?;
/// assert_eq!(g.len(), 6);
/// assert_eq!(g.node(1)?, vec![0.0, 0.0]); // a = (0, 1)
/// assert_eq!(g.node(3)?, vec![1.0, -1.0]); // a = (1, 0)
/// # Ok::<(), kinedec_psom::PsomError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "GridData", into = "GridData")]
pub struct Grid {
    axes: Vec<Axis>,
    /// Node coordinates per axis.
    coords: Vec<Vec<f64>>,
    /// Barycentric-style normalisation `1 / Π_{k≠i} g(a_i − a_k)` per axis and node.
    denoms: Vec<Vec<f64>>,
    len: usize,
}

/// Serialised form of a grid: just its axes.
#[derive(Serialize, Deserialize)]
struct GridData {
    axes: Vec<Axis>,
}

impl TryFrom<GridData> for Grid {
    type Error = PsomError;
    fn try_from(d: GridData) -> Result<Self, PsomError> {
        Grid::new(d.axes)
    }
}

impl From<Grid> for GridData {
    fn from(g: Grid) -> Self {
        GridData { axes: g.axes }
    }
}

impl Grid {
    /// Validate the axes and build the grid.
    ///
    /// Errors: no axes, an axis with 0 nodes, a non-finite range or `lo ≥ hi`, a trigonometric
    /// axis with even `q` or `hi − lo ≥ 2π`, or a node count that overflows `usize`.
    pub fn new(axes: Vec<Axis>) -> Result<Grid, PsomError> {
        if axes.is_empty() {
            return Err(PsomError::EmptyGrid);
        }
        let mut len: usize = 1;
        for (j, a) in axes.iter().enumerate() {
            a.validate(j)?;
            len = len
                .checked_mul(a.nodes)
                .ok_or(PsomError::GridTooLarge { what: "node count" })?;
        }
        let coords: Vec<Vec<f64>> = axes.iter().map(Axis::coordinates).collect();
        let denoms = axes
            .iter()
            .zip(&coords)
            .map(|(a, c)| basis::denominators(a.kind, c))
            .collect();
        Ok(Grid {
            axes,
            coords,
            denoms,
            len,
        })
    }

    /// A grid of `dims` identical axes.
    pub fn uniform(dims: usize, axis: Axis) -> Result<Grid, PsomError> {
        Grid::new(vec![axis; dims])
    }

    /// Number of dimensions `n`.
    pub fn dims(&self) -> usize {
        self.axes.len()
    }

    /// Number of nodes `Π qⱼ`.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always false: a valid grid has at least one node.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Axis `j`, or `None` past the last dimension.
    pub fn axis(&self, j: usize) -> Option<&Axis> {
        self.axes.get(j)
    }

    /// All axes.
    pub fn axes(&self) -> &[Axis] {
        &self.axes
    }

    /// Node counts `qⱼ` per dimension.
    pub fn shape(&self) -> Vec<usize> {
        self.axes.iter().map(|a| a.nodes).collect()
    }

    /// Node coordinates of axis `j` (ascending), or `None` past the last dimension.
    pub fn axis_nodes(&self, j: usize) -> Option<&[f64]> {
        self.coords.get(j).map(Vec::as_slice)
    }

    pub(crate) fn coords(&self, j: usize) -> &[f64] {
        &self.coords[j]
    }

    pub(crate) fn denoms(&self, j: usize) -> &[f64] {
        &self.denoms[j]
    }

    /// The tensor-product basis row `H_a(s)` at `s`, for every node `a` in node order, into
    /// `out` (length [`Grid::len`]): `out[a] = Π_j l_{j,a_j}(s_j)`. `Σ_a out[a]·w_a` is the map's
    /// output at `s`; this is one row of the design matrix of
    /// [`crate::Psom::fit_least_squares`]. Costs about one multiply per node (one axis at a
    /// time, never `n` factors per node).
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid};
    /// let g = Grid::new(vec![Axis::equidistant(0.0, 1.0, 2), Axis::equidistant(0.0, 1.0, 3)])?;
    /// let mut h = [0.0; 6];
    /// g.basis_row(&[1.0, 0.5], &mut h)?; // exactly the node a = (1, 1)
    /// assert_eq!(h, [0.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    /// g.basis_row(&[0.3, 0.8], &mut h)?;
    /// assert!((h.iter().sum::<f64>() - 1.0).abs() < 1e-14); // a partition of unity
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn basis_row(&self, s: &[f64], out: &mut [f64]) -> Result<(), PsomError> {
        self.check_point("s", s)?;
        check_len("out", out, self.len)?;
        let qmax = self.axes.iter().map(|a| a.nodes).max().unwrap_or(1);
        let mut l = vec![0.0; qmax];
        self.basis_row_unchecked(s, out, &mut l);
        Ok(())
    }

    /// [`Grid::basis_row`] for a validated point; `l` is scratch of at least the largest `qⱼ`.
    pub(crate) fn basis_row_unchecked(&self, s: &[f64], out: &mut [f64], l: &mut [f64]) {
        out[0] = 1.0;
        let mut cur = 1;
        for (j, ax) in self.axes.iter().enumerate() {
            let q = ax.nodes;
            basis::values(ax.kind, &self.coords[j], &self.denoms[j], s[j], &mut l[..q]);
            // Expand in place from the back so that the last axis varies fastest.
            for i in (0..cur).rev() {
                let v = out[i];
                for b in (0..q).rev() {
                    out[i * q + b] = v * l[b];
                }
            }
            cur *= q;
        }
    }

    /// The multi-index `(a₀, …, a_{n−1})` of node `index` (see the node order above).
    pub fn multi_index(&self, index: usize) -> Result<Vec<usize>, PsomError> {
        if index >= self.len {
            return Err(PsomError::NodeOutOfRange {
                index,
                len: self.len,
            });
        }
        let mut out = vec![0; self.dims()];
        let mut r = index;
        for j in (0..self.dims()).rev() {
            let q = self.axes[j].nodes;
            out[j] = r % q;
            r /= q;
        }
        Ok(out)
    }

    /// The flat index of a multi-index.
    pub fn flat_index(&self, multi: &[usize]) -> Result<usize, PsomError> {
        if multi.len() != self.dims() {
            return Err(PsomError::LengthMismatch {
                what: "multi-index",
                expected: self.dims(),
                got: multi.len(),
            });
        }
        let mut idx = 0usize;
        for (&a, ax) in multi.iter().zip(&self.axes) {
            if a >= ax.nodes {
                return Err(PsomError::NodeOutOfRange {
                    index: a,
                    len: ax.nodes,
                });
            }
            idx = idx * ax.nodes + a;
        }
        Ok(idx)
    }

    /// Coordinates of node `index`.
    pub fn node(&self, index: usize) -> Result<Vec<f64>, PsomError> {
        let mut out = vec![0.0; self.dims()];
        self.node_into(index, &mut out)?;
        Ok(out)
    }

    /// Write the coordinates of node `index` into `out` (length `dims`).
    pub fn node_into(&self, index: usize, out: &mut [f64]) -> Result<(), PsomError> {
        if index >= self.len {
            return Err(PsomError::NodeOutOfRange {
                index,
                len: self.len,
            });
        }
        if out.len() != self.dims() {
            return Err(PsomError::LengthMismatch {
                what: "node output",
                expected: self.dims(),
                got: out.len(),
            });
        }
        let mut r = index;
        for j in (0..self.dims()).rev() {
            let q = self.axes[j].nodes;
            out[j] = self.coords[j][r % q];
            r /= q;
        }
        Ok(())
    }

    /// Iterator over all node coordinates, in node order.
    pub fn nodes(&self) -> impl ExactSizeIterator<Item = Vec<f64>> + '_ {
        (0..self.len).map(move |i| {
            let mut out = vec![0.0; self.dims()];
            let mut r = i;
            for j in (0..self.dims()).rev() {
                let q = self.axes[j].nodes;
                out[j] = self.coords[j][r % q];
                r /= q;
            }
            out
        })
    }

    /// All node coordinates as one row-major `len × dims` vector, in node order.
    pub fn all_nodes(&self) -> Vec<f64> {
        let n = self.dims();
        let mut out = vec![0.0; self.len * n];
        for (i, row) in out.chunks_exact_mut(n).enumerate() {
            let mut r = i;
            for j in (0..n).rev() {
                let q = self.axes[j].nodes;
                row[j] = self.coords[j][r % q];
                r /= q;
            }
        }
        out
    }

    /// Check a point: right length, finite coordinates.
    pub(crate) fn check_point(&self, what: &'static str, s: &[f64]) -> Result<(), PsomError> {
        if s.len() != self.dims() {
            return Err(PsomError::LengthMismatch {
                what,
                expected: self.dims(),
                got: s.len(),
            });
        }
        check_finite(what, s)
    }
}

/// Error on the first non-finite entry of `v`.
pub(crate) fn check_finite(what: &'static str, v: &[f64]) -> Result<(), PsomError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(PsomError::NonFinite {
            what,
            index,
            value: v[index],
        }),
        None => Ok(()),
    }
}

/// Check a slice length.
pub(crate) fn check_len(what: &'static str, v: &[f64], expected: usize) -> Result<(), PsomError> {
    if v.len() != expected {
        return Err(PsomError::LengthMismatch {
            what,
            expected,
            got: v.len(),
        });
    }
    Ok(())
}
