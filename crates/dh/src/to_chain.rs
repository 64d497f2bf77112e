//! [`DhRobot::to_chain`]: every DH robot as an equal general chain
//! ([`kinedec_chain::SerialChain`]), joint for joint.
//!
//! Each DH joint becomes a chain joint moving about (or along) the z axis of its joint frame;
//! the constant part of its DH matrix is the fixed transform before the next joint (or the
//! chain's tip):
//!
//! | convention, kind | origin (before the joint) | motion | after the joint |
//! |---|---|---|---|
//! | standard, revolute | — | `Rz(q + offset)` | `Tz(d)·Tx(a)·Rx(α)` |
//! | standard, prismatic | — | `Tz(q + offset)` | `Rz(θ)·Tx(a)·Rx(α)` (`Rz`, `Tz` commute) |
//! | modified, revolute | `Rx(α)·Tx(a)` | `Rz(q + offset)` | `Tz(d)` |
//! | modified, prismatic | `Rx(α)·Tx(a)·Rz(θ)` | `Tz(q + offset)` | — |

use kinedec_chain::{ChainDescription, ChainJoint, JointType, SerialChain};
use kinedec_lie::{Se3, Vector3};

use crate::joint::{Convention, JointKind};
use crate::{DhError, DhRobot};

fn tx(a: f64) -> Se3 {
    Se3::from_translation(Vector3::new(a, 0.0, 0.0))
}

fn tz(d: f64) -> Se3 {
    Se3::from_translation(Vector3::new(0.0, 0.0, d))
}

impl DhRobot {
    /// The same robot as a general [`SerialChain`]: equal poses (to rounding) for every
    /// joint vector, the same joint order, limits and offsets, base and tool. Joints are
    /// named `joint1` … `jointN`, the frames `link0` and `linkN`.
    ///
    /// ```
    /// let panda = kinedec_dh::presets::panda();
    /// let chain = panda.to_chain()?;
    /// let q = [0.1, -0.4, 0.3, -2.0, 0.2, 1.5, 0.7];
    /// let d = chain.fk(&q).unwrap().translation_distance(&panda.fk(&q)?);
    /// assert!(d < 1e-12);
    /// # Ok::<(), kinedec_dh::DhError>(())
    /// ```
    pub fn to_chain(&self) -> Result<SerialChain, DhError> {
        let mut joints = Vec::with_capacity(self.dof());
        let mut after = Se3::identity();
        for (i, j) in self.joints().iter().enumerate() {
            let (kind, before, next) = match (self.convention(), j.kind) {
                (Convention::Standard, JointKind::Revolute { d }) => (
                    JointType::Revolute,
                    Se3::identity(),
                    tz(d) * tx(j.a) * Se3::from_rotation_x(j.alpha),
                ),
                (Convention::Standard, JointKind::Prismatic { theta }) => (
                    JointType::Prismatic,
                    Se3::identity(),
                    Se3::from_rotation_z(theta) * tx(j.a) * Se3::from_rotation_x(j.alpha),
                ),
                (Convention::Modified, JointKind::Revolute { d }) => (
                    JointType::Revolute,
                    Se3::from_rotation_x(j.alpha) * tx(j.a),
                    tz(d),
                ),
                (Convention::Modified, JointKind::Prismatic { theta }) => (
                    JointType::Prismatic,
                    Se3::from_rotation_x(j.alpha) * tx(j.a) * Se3::from_rotation_z(theta),
                    Se3::identity(),
                ),
            };
            let mut joint = ChainJoint::new(
                format!("joint{}", i + 1),
                kind,
                after * before,
                Vector3::z(),
            )
            .with_offset(j.offset);
            joint.limits = j.limits;
            joints.push(joint);
            after = next;
        }
        SerialChain::try_from(ChainDescription {
            name: self.name().to_owned(),
            base_link: "link0".into(),
            tip_link: format!("link{}", self.dof()),
            base: *self.base(),
            joints,
            tip: after,
            tool: *self.tool(),
        })
        .map_err(|e| DhError::InvalidRobot {
            field: "to_chain".into(),
            reason: e.to_string(),
        })
    }
}
