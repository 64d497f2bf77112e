//! One DH joint: its kind (revolute or prismatic), its constant parameters, offset and limits.

use serde::{Deserialize, Serialize};

/// Which Denavit–Hartenberg convention a chain's parameters follow.
///
/// * [`Convention::Standard`] (Denavit–Hartenberg 1955, Paul, Spong, Corke's `DHRobot`):
///   `A = Rz(θ)·Tz(d)·Tx(a)·Rx(α)`; joint `i` moves about/along the z axis of frame `i−1`.
/// * [`Convention::Modified`] (Craig's "modified" or proximal DH, Corke's `MDH`):
///   `A = Rx(α)·Tx(a)·Rz(θ)·Tz(d)`; each joint holds the `a`, `α` of the link *before* it
///   (Craig's `a_{i−1}`, `α_{i−1}`) and moves about/along the z axis of its own frame `i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Convention {
    /// `A = Rz(θ)·Tz(d)·Tx(a)·Rx(α)`.
    Standard,
    /// `A = Rx(α)·Tx(a)·Rz(θ)·Tz(d)` (Craig).
    Modified,
}

impl Convention {
    /// The JSON spelling: `"standard"` or `"modified"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Convention::Standard => "standard",
            Convention::Modified => "modified",
        }
    }
}

/// What the joint variable `q` drives, with the DH parameter that stays fixed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JointKind {
    /// A rotary joint: `θ = q + offset`, with the fixed link offset `d` (metres).
    Revolute {
        /// The constant `d` (metres).
        d: f64,
    },
    /// A sliding joint: `d = q + offset`, with the fixed joint angle `θ` (radians).
    Prismatic {
        /// The constant `θ` (radians).
        theta: f64,
    },
}

/// One joint of a DH chain with its link's constant parameters.
///
/// Lengths are in metres, angles in radians. `offset` is added to the joint variable
/// (`θ = q + offset` or `d = q + offset`), so it has the unit of the joint (radians for
/// revolute, metres for prismatic joints). `limits`, when present, bound the *commanded*
/// `q` (not `q + offset`).
///
/// ```
/// use kinedec_dh::{Joint, JointKind};
/// let j = Joint::revolute(0.2, std::f64::consts::FRAC_PI_2, 0.0).with_limits(-0.5, 0.5);
/// assert_eq!(j.kind, JointKind::Revolute { d: 0.0 });
/// assert_eq!(j.limits, Some((-0.5, 0.5)));
/// ```
///
/// Its serde form is one entry of a robot file's `joints` (docs/THEORY.md §10), e.g.
/// `{"type": "revolute", "a": 0.2, "alpha": 0.0, "d": 0.1, "offset": 0.0, "limits": [-1, 1]}`,
/// validated on deserialisation like a robot file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "crate::json::RawJoint", into = "crate::json::RawJoint")]
pub struct Joint {
    /// Revolute (`d` fixed) or prismatic (`θ` fixed).
    pub kind: JointKind,
    /// Link length `a` (metres).
    pub a: f64,
    /// Link twist `α` (radians).
    pub alpha: f64,
    /// Added to the joint variable: `θ = q + offset` (revolute) or `d = q + offset` (prismatic).
    pub offset: f64,
    /// Bounds `(lower, upper)` on the commanded `q`; `None` means unbounded.
    pub limits: Option<(f64, f64)>,
}

impl Joint {
    /// A revolute joint with link length `a`, twist `alpha` and fixed offset `d`; no joint
    /// offset, no limits.
    pub fn revolute(a: f64, alpha: f64, d: f64) -> Self {
        Joint {
            kind: JointKind::Revolute { d },
            a,
            alpha,
            offset: 0.0,
            limits: None,
        }
    }

    /// A prismatic joint with link length `a`, twist `alpha` and fixed angle `theta`; no joint
    /// offset, no limits.
    pub fn prismatic(a: f64, alpha: f64, theta: f64) -> Self {
        Joint {
            kind: JointKind::Prismatic { theta },
            a,
            alpha,
            offset: 0.0,
            limits: None,
        }
    }

    /// The same joint with `offset` (radians or metres, see [`Joint::offset`]).
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    /// The same joint with limits `[lower, upper]` on the commanded value.
    pub fn with_limits(mut self, lower: f64, upper: f64) -> Self {
        self.limits = Some((lower, upper));
        self
    }

    /// Whether the joint is revolute.
    pub fn is_revolute(&self) -> bool {
        matches!(self.kind, JointKind::Revolute { .. })
    }

    /// The limits as a pair, `(−∞, ∞)` when absent.
    pub fn limits_or_unbounded(&self) -> (f64, f64) {
        self.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
    }

    /// The DH pair `(θ, d)` of this joint at joint value `q`.
    pub fn theta_d(&self, q: f64) -> (f64, f64) {
        match self.kind {
            JointKind::Revolute { d } => (q + self.offset, d),
            JointKind::Prismatic { theta } => (theta, q + self.offset),
        }
    }
}
