//! One moving joint of a chain: its type, the fixed transform before it, its axis, offset and
//! limits; and the URDF origin convention (`xyz` + `rpy`).

use kinedec_lie::{Matrix3, Se3, Vector3};
use serde::{Deserialize, Serialize};

/// What a joint variable `q` drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum JointType {
    /// Rotation by `q + offset` radians about the axis, within limits.
    Revolute,
    /// Rotation about the axis without limits: the angle wraps (`q` and `q + 2π` give the
    /// same pose).
    Continuous,
    /// Translation by `q + offset` metres along the axis.
    Prismatic,
}

impl JointType {
    /// The URDF spelling: `"revolute"`, `"continuous"` or `"prismatic"`.
    pub fn as_str(self) -> &'static str {
        match self {
            JointType::Revolute => "revolute",
            JointType::Continuous => "continuous",
            JointType::Prismatic => "prismatic",
        }
    }

    /// Whether the joint rotates (revolute or continuous).
    pub fn is_rotary(self) -> bool {
        !matches!(self, JointType::Prismatic)
    }
}

/// One moving joint of a [`crate::SerialChain`].
///
/// `origin` is the fixed transform from the frame before the joint (the previous joint's
/// moving frame, or the chain's base link) to the joint frame at `q = 0` — in URDF terms the
/// joint's `<origin>`, with every fixed joint in between folded in. The joint then moves its
/// child frame by `Rot(axis, q + offset)` or `Trans(axis · (q + offset))`, with `axis` a unit
/// vector in the joint frame. `limits`, when present, bound the *commanded* `q`.
///
/// ```
/// use kinedec_chain::{ChainJoint, JointType};
/// use kinedec_lie::{Se3, Vector3};
/// let j = ChainJoint::new("elbow", JointType::Revolute, Se3::identity(), Vector3::new(0.0, 0.0, 2.0))
///     .with_limits(-1.0, 1.0);
/// assert_eq!(j.limits, Some((-1.0, 1.0)));
/// assert_eq!(j.axis, Vector3::new(0.0, 0.0, 2.0)); // normalised when the chain is built
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ChainJoint {
    /// Joint name (the URDF joint name).
    pub name: String,
    /// Revolute, continuous or prismatic.
    #[serde(rename = "type")]
    pub kind: JointType,
    /// Fixed transform `previous_T_joint` at `q = 0`.
    #[serde(with = "rows")]
    pub origin: Se3,
    /// Axis of rotation or translation in the joint frame (normalised by the chain).
    pub axis: Vector3<f64>,
    /// Added to the joint variable (radians or metres); encoder offsets land here.
    #[serde(default)]
    pub offset: f64,
    /// Bounds `(lower, upper)` on the commanded `q`; `None` means unbounded (always for
    /// continuous joints).
    #[serde(default)]
    pub limits: Option<(f64, f64)>,
}

impl ChainJoint {
    /// A joint without offset or limits.
    pub fn new(name: impl Into<String>, kind: JointType, origin: Se3, axis: Vector3<f64>) -> Self {
        ChainJoint {
            name: name.into(),
            kind,
            origin,
            axis,
            offset: 0.0,
            limits: None,
        }
    }

    /// The same joint with limits `[lower, upper]` on the commanded value.
    pub fn with_limits(mut self, lower: f64, upper: f64) -> Self {
        self.limits = Some((lower, upper));
        self
    }

    /// The same joint with `offset` added to its variable.
    pub fn with_offset(mut self, offset: f64) -> Self {
        self.offset = offset;
        self
    }

    /// The limits as a pair, `(−∞, ∞)` when absent.
    pub fn limits_or_unbounded(&self) -> (f64, f64) {
        self.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY))
    }

    /// The joint's motion `joint_T_child` at joint value `q` (offset included).
    pub fn motion(&self, q: f64) -> Se3 {
        let x = q + self.offset;
        match self.kind {
            JointType::Prismatic => Se3::from_translation(self.axis * x),
            JointType::Revolute | JointType::Continuous => {
                Se3::from_parts_unchecked(kinedec_lie::so3::exp(&(self.axis * x)), Vector3::zeros())
            }
        }
    }
}

/// The URDF origin `(xyz, rpy)` as a pose: translation `xyz`, rotation
/// `R = Rz(yaw) · Ry(pitch) · Rx(roll)` (fixed axes x, y, z, in that order).
///
/// ```
/// use kinedec_chain::xyz_rpy;
/// use kinedec_lie::Vector3;
/// let t = xyz_rpy([1.0, 2.0, 3.0], [0.0, 0.0, std::f64::consts::FRAC_PI_2]);
/// let p = t.transform_point(&Vector3::new(1.0, 0.0, 0.0));
/// assert!((p - Vector3::new(1.0, 3.0, 3.0)).norm() < 1e-15);
/// ```
pub fn xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Se3 {
    let (sr, cr) = rpy[0].sin_cos();
    let (sp, cp) = rpy[1].sin_cos();
    let (sy, cy) = rpy[2].sin_cos();
    let r = Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    );
    Se3::from_parts_unchecked(r, Vector3::from(xyz))
}

/// Serde of a pose as a row-major 4×4 array (the DH JSON's `base`/`tool` form), validated on
/// the way in.
pub(crate) mod rows {
    use kinedec_lie::Se3;
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    pub fn serialize<S: Serializer>(t: &Se3, s: S) -> Result<S::Ok, S::Error> {
        t.to_rows().serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Se3, D::Error> {
        let rows = <[[f64; 4]; 4]>::deserialize(d)?;
        Se3::from_rows(&rows).map_err(serde::de::Error::custom)
    }
}
