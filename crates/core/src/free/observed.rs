//! [`Observed`]: what the data a model was fitted from determined — full poses, or positions
//! only — saved in the model file so that nothing downstream reports an unobserved rotation as
//! learned.

use kinedec_lie::Vector3;
use serde::{Deserialize, Serialize};

/// What a model's training data observed (a field of every [`crate::Decomposed`] model file;
/// files written before it existed load as [`Observed::Pose`]).
///
/// ```
/// use kinedec_core::Observed;
/// let one = Observed::positions(&[[0.0, 0.0, 0.0]]);
/// assert!(!one.is_pose() && !one.orientation_determined());
/// assert_eq!(one.undetermined(), Some("the orientation of the last link (one reflector gives its position only)"));
/// assert_eq!(serde_json::to_string(&one)?, r#"{"kind":"positions","points":[[0.0,0.0,0.0]]}"#);
/// assert!(Observed::Pose.is_pose() && Observed::Pose.undetermined().is_none());
/// # Ok::<(), serde_json::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Observed {
    /// Full end-effector poses: position and orientation are learned.
    #[default]
    Pose,
    /// Positions of reflectors on the last link only: the model predicts where each reflector
    /// is; the last link's orientation is learned only as far as the reflectors fix it (three
    /// reflectors: fully; fewer: not, see [`Observed::undetermined`]).
    Positions {
        /// Each reflector's offset in the last block's frame (metres). The frame is a gauge
        /// choice of the fit: reflector 1 at its origin, reflector 2 on its x axis, reflector 3
        /// in its xy plane (docs/THEORY.md §12).
        points: Vec<[f64; 3]>,
    },
}

impl Observed {
    /// Positions only, with these reflector offsets in the last block's frame.
    pub fn positions(points: &[[f64; 3]]) -> Self {
        Observed::Positions {
            points: points.to_vec(),
        }
    }

    /// Whether full poses were observed.
    pub fn is_pose(&self) -> bool {
        matches!(self, Observed::Pose)
    }

    /// The reflector offsets (`[0, 0, 0]`, the end-effector origin, for a pose model).
    pub fn points(&self) -> Vec<Vector3<f64>> {
        match self {
            Observed::Pose => vec![Vector3::zeros()],
            Observed::Positions { points } => points
                .iter()
                .map(|p| Vector3::new(p[0], p[1], p[2]))
                .collect(),
        }
    }

    /// Whether the predicted orientation is learned from the data (poses, or three reflectors
    /// whose triangle fixes the last link's frame).
    pub fn orientation_determined(&self) -> bool {
        match self {
            Observed::Pose => true,
            Observed::Positions { points } => points.len() >= 3,
        }
    }

    /// What the data could not determine, in words (`None`: nothing).
    pub fn undetermined(&self) -> Option<&'static str> {
        match self {
            Observed::Pose => None,
            Observed::Positions { points } => match points.len() {
                0 | 1 => {
                    Some("the orientation of the last link (one reflector gives its position only)")
                }
                2 => {
                    Some("the rotation of the last link about the line through its two reflectors")
                }
                _ => None,
            },
        }
    }
}
