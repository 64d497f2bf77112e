//! Persistence: validated JSON (serde) and a compact little-endian binary form.
//!
//! Binary layout (version 1), all little-endian:
//! `b"KDPSOM\0\0"`, `u32` version, `u32` dims, `u64` outputs, then per axis
//! `u8` kind (0 equidistant, 1 Chebyshev, 2 trigonometric), `u64` nodes, `f64` lo, `f64` hi;
//! then `u64` weight count and the weights as `f64`. Loading re-validates everything (grid
//! rules, shapes, finiteness), exactly as [`Psom::from_values`].

use crate::{Axis, AxisKind, Grid, Psom, PsomError};

const MAGIC: &[u8; 8] = b"KDPSOM\0\0";
const VERSION: u32 = 1;

impl Psom {
    /// Serialise to JSON. Weights are finite and serde_json is built with `float_roundtrip`, so
    /// saving and loading reproduces every bit.
    pub fn to_json(&self) -> Result<String, PsomError> {
        Ok(serde_json::to_string(self)?)
    }

    /// Load from JSON, validating the grid, the shapes and finiteness.
    pub fn from_json(text: &str) -> Result<Psom, PsomError> {
        Ok(serde_json::from_str(text)?)
    }

    /// The compact binary form: 8 bytes per weight plus a header (layout: magic
    /// `b"KDPSOM\0\0"`, `u32` version 1, `u32` dims, `u64` outputs, per axis `u8` kind
    /// (0 equidistant, 1 Chebyshev, 2 trigonometric), `u64` nodes, `f64` lo, `f64` hi, then
    /// `u64` weight count and the `f64` weights; all little-endian).
    ///
    /// ```
    /// use kinedec_psom::{Axis, Grid, Psom};
    /// let grid = Grid::new(vec![Axis::chebyshev(0.0, 1.0, 5)])?;
    /// let psom = Psom::from_fn(grid, 2, |s, o| o.copy_from_slice(&[s[0], -s[0]]))?;
    /// let back = Psom::from_bytes(&psom.to_bytes())?;
    /// assert_eq!(back, psom);
    /// assert_eq!(Psom::from_json(&psom.to_json()?)?, psom);
    /// # Ok::<(), kinedec_psom::PsomError>(())
    /// ```
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(40 + 25 * self.dims() + 8 * self.weights.len());
        b.extend_from_slice(MAGIC);
        b.extend_from_slice(&VERSION.to_le_bytes());
        b.extend_from_slice(&(self.dims() as u32).to_le_bytes());
        b.extend_from_slice(&(self.outputs as u64).to_le_bytes());
        for ax in self.grid.axes() {
            b.push(match ax.kind {
                AxisKind::Equidistant => 0,
                AxisKind::Chebyshev => 1,
                AxisKind::Trigonometric => 2,
            });
            b.extend_from_slice(&(ax.nodes as u64).to_le_bytes());
            b.extend_from_slice(&ax.lo.to_le_bytes());
            b.extend_from_slice(&ax.hi.to_le_bytes());
        }
        b.extend_from_slice(&(self.weights.len() as u64).to_le_bytes());
        for w in &self.weights {
            b.extend_from_slice(&w.to_le_bytes());
        }
        b
    }

    /// Load the binary form, validating header, sizes, grid and weights.
    pub fn from_bytes(bytes: &[u8]) -> Result<Psom, PsomError> {
        let mut r = Reader { b: bytes, pos: 0 };
        if r.take(8, "magic")? != MAGIC {
            return Err(PsomError::Binary("not a kinedec PSOM (bad magic)".into()));
        }
        let version = r.u32("version")?;
        if version != VERSION {
            return Err(PsomError::Binary(format!(
                "unsupported version {version} (this build reads {VERSION})"
            )));
        }
        let dims = r.u32("dims")? as usize;
        let outputs = r.usize("outputs")?;
        if dims.saturating_mul(25) > bytes.len() {
            return Err(PsomError::Binary(format!(
                "dims = {dims} exceeds the data size"
            )));
        }
        let mut axes = Vec::with_capacity(dims);
        for j in 0..dims {
            let kind = match r.take(1, "axis kind")?[0] {
                0 => AxisKind::Equidistant,
                1 => AxisKind::Chebyshev,
                2 => AxisKind::Trigonometric,
                k => {
                    return Err(PsomError::Binary(format!(
                        "axis {j} has unknown kind code {k}"
                    )));
                }
            };
            let nodes = r.usize("axis nodes")?;
            let lo = r.f64("axis lo")?;
            let hi = r.f64("axis hi")?;
            axes.push(Axis {
                lo,
                hi,
                nodes,
                kind,
            });
        }
        // Refuse sizes the data cannot hold before building anything.
        let room = (bytes.len() - r.pos) / 8;
        let mut nodes: usize = 1;
        for ax in &axes {
            nodes = nodes.saturating_mul(ax.nodes);
        }
        if nodes.saturating_mul(outputs) > room {
            return Err(PsomError::Binary(format!(
                "header claims {nodes} nodes × {outputs} outputs but only {room} weights follow"
            )));
        }
        let grid = Grid::new(axes)?;
        let count = r.usize("weight count")?;
        let expected = grid.len().checked_mul(outputs);
        if expected != Some(count) {
            return Err(PsomError::Binary(format!(
                "weight count {count} does not match {} nodes × {outputs} outputs",
                grid.len()
            )));
        }
        let rest = bytes.len() - r.pos;
        if rest != count.saturating_mul(8) {
            return Err(PsomError::Binary(format!(
                "expected {count} weights ({} bytes) after the header, found {rest} bytes",
                count.saturating_mul(8)
            )));
        }
        let weights = bytes[r.pos..]
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]))
            .collect();
        Psom::from_values(grid, outputs, weights)
    }
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], PsomError> {
        if self.b.len() - self.pos < n {
            return Err(PsomError::Binary(format!(
                "truncated at byte {} while reading {what}",
                self.pos
            )));
        }
        let s = &self.b[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, PsomError> {
        let s = self.take(4, what)?;
        Ok(u32::from_le_bytes([s[0], s[1], s[2], s[3]]))
    }
    fn u64(&mut self, what: &str) -> Result<u64, PsomError> {
        let s = self.take(8, what)?;
        Ok(u64::from_le_bytes([
            s[0], s[1], s[2], s[3], s[4], s[5], s[6], s[7],
        ]))
    }
    fn usize(&mut self, what: &str) -> Result<usize, PsomError> {
        let v = self.u64(what)?;
        usize::try_from(v).map_err(|_| PsomError::Binary(format!("{what} = {v} is too large")))
    }
    fn f64(&mut self, what: &str) -> Result<f64, PsomError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
}
