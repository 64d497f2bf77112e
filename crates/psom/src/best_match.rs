//! Best-match search (associative completion): Levenberg–Marquardt over the map's input space.
//!
//! The PSOM embeds the manifold `z(s) = (s, w(s))`. A query fixes target values for any subset
//! of the `dims + outputs` embedding components with weights; the search minimises
//! `E(s) = Σ_in ωⱼ (sⱼ − tⱼ)² + Σ_out ω_o (w_o(s) − x_o)²`, starting from the best grid node(s)
//! (at a node `w` equals the node's weights, so the scan is exact and cheap), and returns the
//! completed vector. Giving the inputs is the forward map; giving the outputs is inversion.

use crate::contract::Order;
use crate::{Psom, PsomError, Workspace};

/// One embedding component: an input dimension or an output.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// Input dimension `j` (`0..dims`).
    Input(usize),
    /// Output `o` (`0..outputs`).
    Output(usize),
}

/// Target values and weights for a subset of embedding components `(s, w(s))`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BestMatchQuery {
    /// `(component, target value, weight ≥ 0)`; repeated components add up.
    pub components: Vec<(Component, f64, f64)>,
}

impl BestMatchQuery {
    /// An empty query.
    pub fn new() -> Self {
        Self::default()
    }

    /// Constrain input dimension `j` to `value` with `weight`.
    pub fn input(mut self, j: usize, value: f64, weight: f64) -> Self {
        self.components.push((Component::Input(j), value, weight));
        self
    }

    /// Constrain output `o` to `value` with `weight`.
    pub fn output(mut self, o: usize, value: f64, weight: f64) -> Self {
        self.components.push((Component::Output(o), value, weight));
        self
    }

    /// Constrain inputs `0..values.len()` with one weight.
    pub fn inputs(mut self, values: &[f64], weight: f64) -> Self {
        for (j, &v) in values.iter().enumerate() {
            self = self.input(j, v, weight);
        }
        self
    }

    /// Constrain outputs `0..values.len()` with one weight.
    pub fn outputs(mut self, values: &[f64], weight: f64) -> Self {
        for (o, &v) in values.iter().enumerate() {
            self = self.output(o, v, weight);
        }
        self
    }

    /// Plain embedding indices (inputs first, then outputs) for a map with `dims` inputs;
    /// out-of-range components map past the end.
    fn resolve(&self, dims: usize, outputs: usize) -> Vec<(usize, f64, f64)> {
        self.components
            .iter()
            .map(|&(c, v, w)| {
                let idx = match c {
                    Component::Input(j) if j < dims => j,
                    Component::Output(o) if o < outputs => dims + o,
                    Component::Input(j) => dims + outputs + j,
                    Component::Output(o) => dims.saturating_add(o),
                };
                (idx, v, w)
            })
            .collect()
    }
}

/// Box constraints on the search.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum SearchBounds {
    /// No bounds (the map extrapolates outside its grid).
    Unbounded,
    /// Stay inside the grid ranges `[lo, hi]` (default).
    #[default]
    Grid,
    /// Explicit `(lo, hi)` per input dimension.
    Custom(Vec<(f64, f64)>),
}

/// Settings of [`Psom::best_match`]: [`BestMatchOptions::default`] and the `with_…` setters
/// (the struct is `#[non_exhaustive]`).
///
/// ```
/// use kinedec_psom::{BestMatchOptions, SearchBounds};
/// let o = BestMatchOptions::default().with_starts(3).with_bounds(SearchBounds::Grid);
/// assert_eq!((o.starts, o.max_iterations), (3, 100));
/// ```
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct BestMatchOptions {
    /// Iteration cap per start (default 100).
    pub max_iterations: usize,
    /// Stop when the relative decrease of `E` or the relative step is below this (default 1e-12).
    pub tolerance: f64,
    /// Number of starts: the `starts` best grid nodes (default 1).
    pub starts: usize,
    /// Box constraints (default: the grid ranges).
    pub bounds: SearchBounds,
    /// Initial Marquardt damping (default 1e-3).
    pub initial_damping: f64,
}

impl Default for BestMatchOptions {
    fn default() -> Self {
        Self {
            max_iterations: 100,
            tolerance: 1e-12,
            starts: 1,
            bounds: SearchBounds::Grid,
            initial_damping: 1e-3,
        }
    }
}

impl BestMatchOptions {
    /// The same options with iteration cap `max_iterations` per start.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }
    /// The same options with stopping tolerance `tolerance`.
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }
    /// The same options with `starts` starts.
    pub fn with_starts(mut self, starts: usize) -> Self {
        self.starts = starts;
        self
    }
    /// The same options with box constraints `bounds`.
    pub fn with_bounds(mut self, bounds: SearchBounds) -> Self {
        self.bounds = bounds;
        self
    }
    /// The same options with initial Marquardt damping `initial_damping`.
    pub fn with_initial_damping(mut self, initial_damping: f64) -> Self {
        self.initial_damping = initial_damping;
        self
    }
}

/// The completed embedding vector found by [`Psom::best_match`].
#[derive(Debug, Clone, PartialEq)]
pub struct BestMatch {
    /// The parameter point `s*` (completed inputs).
    pub input: Vec<f64>,
    /// `w(s*)` (completed outputs).
    pub output: Vec<f64>,
    /// `E(s*)`, the weighted sum of squared differences on the constrained components.
    pub residual: f64,
    /// LM iterations of the winning start.
    pub iterations: usize,
    /// Whether the winning start met the tolerance before the iteration cap.
    pub converged: bool,
    /// The grid node the winning start began from.
    pub start_node: usize,
}

impl Psom {
    /// Associative completion: the point `s*` whose embedding `(s*, w(s*))` best matches the
    /// query, by Levenberg–Marquardt (Gauss–Newton model) from the best grid node(s).
    ///
    /// ```
    /// use kinedec_psom::{Axis, BestMatchOptions, BestMatchQuery, Grid, Psom};
    /// let grid = Grid::new(vec![Axis::equidistant(0.0, 2.0, 4)])?;
    /// let psom = Psom::from_fn(grid, 1, |s, o| o[0] = s[0] * s[0])?; // exact (cubic basis)
    /// // Invert: which s gives w = 2?
    /// let q = BestMatchQuery::new().output(0, 2.0, 1.0);
    /// let m = psom.best_match(&q, &BestMatchOptions::default())?;
    /// assert!((m.input[0] - 2f64.sqrt()).abs() < 1e-9);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn best_match(
        &self,
        query: &BestMatchQuery,
        options: &BestMatchOptions,
    ) -> Result<BestMatch, PsomError> {
        let n = self.dims();
        let m = self.outputs;
        let emb = n + m;
        let comps = query.resolve(n, m);
        let mut any = false;
        for &(idx, v, w) in &comps {
            if idx >= emb {
                return Err(PsomError::ComponentOutOfRange {
                    index: idx,
                    len: emb,
                });
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(PsomError::BadWeight {
                    index: idx,
                    weight: w,
                });
            }
            if !v.is_finite() {
                return Err(PsomError::NonFinite {
                    what: "query target",
                    index: idx,
                    value: v,
                });
            }
            any |= w > 0.0;
        }
        if !any {
            return Err(PsomError::EmptyQuery);
        }
        if options.starts == 0 {
            return Err(PsomError::BadOption {
                what: "starts",
                value: 0.0,
                why: "need >= 1",
            });
        }
        if !(options.tolerance.is_finite() && options.tolerance >= 0.0) {
            return Err(PsomError::BadOption {
                what: "tolerance",
                value: options.tolerance,
                why: "need finite >= 0",
            });
        }
        if !(options.initial_damping.is_finite() && options.initial_damping > 0.0) {
            return Err(PsomError::BadOption {
                what: "initial_damping",
                value: options.initial_damping,
                why: "need finite > 0",
            });
        }
        let bounds: Vec<(f64, f64)> = match &options.bounds {
            SearchBounds::Unbounded => vec![(f64::NEG_INFINITY, f64::INFINITY); n],
            SearchBounds::Grid => self.grid.axes().iter().map(|a| (a.lo, a.hi)).collect(),
            SearchBounds::Custom(b) => {
                if b.len() != n {
                    return Err(PsomError::LengthMismatch {
                        what: "search bounds",
                        expected: n,
                        got: b.len(),
                    });
                }
                for (j, &(lo, hi)) in b.iter().enumerate() {
                    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                        return Err(PsomError::BadBounds { axis: j, lo, hi });
                    }
                }
                b.clone()
            }
        };
        let comps: Vec<(usize, f64, f64)> = comps.into_iter().filter(|c| c.2 > 0.0).collect();

        // Scan the nodes: at node a the map's output is exactly its weight vector.
        let mut best: Vec<(f64, usize)> = Vec::with_capacity(options.starts + 1);
        let mut node = vec![0.0; n];
        for a in 0..self.grid.len() {
            self.grid.node_into(a, &mut node)?;
            let wa = &self.weights[a * m..(a + 1) * m];
            let cost: f64 = comps
                .iter()
                .map(|&(i, v, w)| {
                    let z = if i < n { node[i] } else { wa[i - n] };
                    w * (z - v) * (z - v)
                })
                .sum();
            if best.len() < options.starts || cost < best[best.len() - 1].0 {
                let pos = best.partition_point(|b| b.0 <= cost);
                best.insert(pos, (cost, a));
                best.truncate(options.starts);
            }
        }

        let mut ws = Workspace::new();
        let mut result: Option<BestMatch> = None;
        for &(_, a) in &best {
            self.grid.node_into(a, &mut node)?;
            for j in 0..n {
                node[j] = node[j].clamp(bounds[j].0, bounds[j].1);
            }
            let r = self.lm(&mut ws, &comps, &bounds, &node, options);
            let r = BestMatch { start_node: a, ..r };
            if result.as_ref().is_none_or(|b| r.residual < b.residual) {
                result = Some(r);
            }
        }
        result.ok_or(PsomError::EmptyQuery)
    }

    /// Weighted cost, gradient `Jᵀr` and Gauss–Newton matrix `JᵀJ` at `s`.
    #[allow(clippy::too_many_arguments)]
    fn lm_model(
        &self,
        ws: &mut Workspace,
        comps: &[(usize, f64, f64)],
        s: &[f64],
        val: &mut [f64],
        jac: &mut [f64],
        g: &mut [f64],
        h: &mut [f64],
    ) -> f64 {
        let n = self.dims();
        self.run(ws, s, Order::Jacobian, val, jac, &mut []);
        g.fill(0.0);
        h.fill(0.0);
        let mut cost = 0.0;
        for &(i, v, w) in comps {
            if i < n {
                let r = s[i] - v;
                cost += w * r * r;
                g[i] += w * r;
                h[i * n + i] += w;
            } else {
                let o = i - n;
                let r = val[o] - v;
                cost += w * r * r;
                let row = &jac[o * n..(o + 1) * n];
                for p in 0..n {
                    g[p] += w * r * row[p];
                    for q in 0..n {
                        h[p * n + q] += w * row[p] * row[q];
                    }
                }
            }
        }
        cost
    }

    fn cost_at(
        &self,
        ws: &mut Workspace,
        comps: &[(usize, f64, f64)],
        s: &[f64],
        val: &mut [f64],
    ) -> f64 {
        let n = self.dims();
        self.run(ws, s, Order::Value, val, &mut [], &mut []);
        comps
            .iter()
            .map(|&(i, v, w)| {
                let z = if i < n { s[i] } else { val[i - n] };
                w * (z - v) * (z - v)
            })
            .sum()
    }

    fn lm(
        &self,
        ws: &mut Workspace,
        comps: &[(usize, f64, f64)],
        bounds: &[(f64, f64)],
        start: &[f64],
        opt: &BestMatchOptions,
    ) -> BestMatch {
        let n = self.dims();
        let m = self.outputs;
        let mut s = start.to_vec();
        let mut val = vec![0.0; m];
        let mut jac = vec![0.0; m * n];
        let (mut g, mut h) = (vec![0.0; n], vec![0.0; n * n]);
        let (mut a, mut step, mut trial, mut tval) =
            (vec![0.0; n * n], vec![0.0; n], vec![0.0; n], vec![0.0; m]);
        let mut cost = self.lm_model(ws, comps, &s, &mut val, &mut jac, &mut g, &mut h);
        let mut lambda = opt.initial_damping;
        let mut iterations = 0;
        let mut converged = false;
        let tiny = 1e-300;
        while iterations < opt.max_iterations {
            if cost <= tiny {
                converged = true;
                break;
            }
            iterations += 1;
            let dmax = (0..n).map(|i| h[i * n + i]).fold(0.0, f64::max).max(1e-300);
            let mut accepted = false;
            while lambda < 1e16 {
                a.copy_from_slice(&h);
                for i in 0..n {
                    a[i * n + i] += lambda * (h[i * n + i] + 1e-9 * dmax);
                }
                for i in 0..n {
                    step[i] = -g[i];
                }
                if solve_spd(&mut a, n, &mut step) {
                    for i in 0..n {
                        trial[i] = (s[i] + step[i]).clamp(bounds[i].0, bounds[i].1);
                    }
                    let c = self.cost_at(ws, comps, &trial, &mut tval);
                    if c < cost {
                        let dx = trial
                            .iter()
                            .zip(&s)
                            .map(|(t, x)| (t - x).powi(2))
                            .sum::<f64>();
                        let sx = s.iter().map(|x| x * x).sum::<f64>();
                        let small = (cost - c) <= opt.tolerance * cost
                            || dx.sqrt() <= opt.tolerance * (1.0 + sx.sqrt());
                        s.copy_from_slice(&trial);
                        cost = self.lm_model(ws, comps, &s, &mut val, &mut jac, &mut g, &mut h);
                        lambda = (lambda / 3.0).max(1e-15);
                        accepted = true;
                        converged = small;
                        break;
                    }
                }
                lambda *= 4.0;
            }
            if !accepted {
                // No descent at any damping: a (constrained) stationary point.
                converged = true;
                break;
            }
            if converged {
                break;
            }
        }
        BestMatch {
            input: s,
            output: val,
            residual: cost,
            iterations,
            converged,
            start_node: 0,
        }
    }
}

/// Solve `A x = b` for symmetric positive definite `A` (row-major `n × n`, overwritten) by
/// Cholesky; `b` becomes `x`. Returns false if `A` is not numerically positive definite.
fn solve_spd(a: &mut [f64], n: usize, b: &mut [f64]) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut v = a[i * n + j];
            for k in 0..j {
                v -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = v / d;
        }
    }
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= a[i * n + k] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in i + 1..n {
            v -= a[k * n + i] * b[k];
        }
        b[i] = v / a[i * n + i];
    }
    true
}
