//! What to read from a bag and how to find its settled samples.

use crate::BagError;

/// The default joint-state topic.
pub const DEFAULT_JOINT_TOPIC: &str = "/joint_states";
/// Default speed below which every joint counts as still: rad/s (m/s for a prismatic joint).
pub const DEFAULT_SETTLE_SPEED: f64 = 0.005;
/// Default time the joints must stay still for a sample, seconds.
pub const DEFAULT_SETTLE_TIME: f64 = 0.5;
/// Default longest silence of the joint states or the tracker inside a sample, seconds.
pub const DEFAULT_MAX_GAP: f64 = 0.25;
/// Default fewest tracker messages in a sample.
pub const DEFAULT_MIN_TRACKER_SAMPLES: usize = 5;
/// Default largest RMS distance of the tracker's positions from their mean in a sample, metres.
pub const DEFAULT_STEADY_POSITION: f64 = 0.002;
/// Default largest RMS angle of the tracker's rotations from their mean in a sample, radians
/// (1°).
pub const DEFAULT_STEADY_ROTATION: f64 = 0.017_453_292_519_943_295;
/// At most this many tracker messages of one sample are kept and averaged (5.5 minutes at
/// 200 Hz): the bound on the reader's memory whatever the dwell.
pub const MAX_POSES_PER_SAMPLE: usize = 65_536;

/// Where the tracker's measurement comes from.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub enum PoseSource {
    /// The bag's only `geometry_msgs/msg/PoseStamped` or `geometry_msgs/msg/PointStamped`
    /// topic; an error listing the candidates when there are none or several.
    #[default]
    Auto,
    /// This topic (`PoseStamped`, or `PointStamped` for positions only).
    Topic(String),
    /// The pose of frame `child` in frame `parent`, looked up in `/tf` and `/tf_static`.
    Frames {
        /// The reference frame (the tracker's world, or the robot's base).
        parent: String,
        /// The measured frame (the marker or the tool).
        child: String,
    },
}

/// Options of [`crate::read_settled`]; [`BagOptions::new`] gives the documented defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct BagOptions {
    /// The robot's joints in chain order; the joint states are matched to them by name.
    pub joint_names: Vec<String>,
    /// The `sensor_msgs/msg/JointState` topic.
    pub joint_topic: String,
    /// The tracker.
    pub pose: PoseSource,
    /// Every joint slower than this (rad/s or m/s) counts as still.
    pub settle_speed: f64,
    /// A sample needs the joints still for at least this long, seconds.
    pub settle_time: f64,
    /// Seconds added to the tracker's stamps to put them on the joints' clock.
    pub clock_offset: f64,
    /// Longest silence of the joints or the tracker inside a sample, seconds: a longer one
    /// ends the joints' interval, or rejects it as the tracker having lost the marker.
    pub max_gap: f64,
    /// Fewest tracker messages in a sample; fewer rejects it as the marker lost.
    pub min_tracker_samples: usize,
    /// Largest RMS distance of the tracker's positions from their mean over a sample, metres;
    /// more rejects it as the tracker not steady.
    pub steady_position: f64,
    /// Largest RMS angle of the tracker's rotations from their mean, radians.
    pub steady_rotation: f64,
}

impl BagOptions {
    /// The defaults for a robot with these joints.
    pub fn new(joint_names: Vec<String>) -> Self {
        BagOptions {
            joint_names,
            joint_topic: DEFAULT_JOINT_TOPIC.to_owned(),
            pose: PoseSource::Auto,
            settle_speed: DEFAULT_SETTLE_SPEED,
            settle_time: DEFAULT_SETTLE_TIME,
            clock_offset: 0.0,
            max_gap: DEFAULT_MAX_GAP,
            min_tracker_samples: DEFAULT_MIN_TRACKER_SAMPLES,
            steady_position: DEFAULT_STEADY_POSITION,
            steady_rotation: DEFAULT_STEADY_ROTATION,
        }
    }

    /// Checks every option; the error names it and its value.
    pub fn check(&self) -> Result<(), BagError> {
        let bad = |what: &str, v: f64| {
            BagError::Invalid(format!("{what} = {v} must be positive and finite"))
        };
        if self.joint_names.is_empty() {
            return Err(BagError::Invalid(
                "no joint names: the robot's joints are matched to the joint states by name".into(),
            ));
        }
        let mut names = self.joint_names.clone();
        names.sort();
        if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
            return Err(BagError::Invalid(format!(
                "joint name {:?} given twice",
                w[0]
            )));
        }
        for (what, v) in [
            ("settle speed", self.settle_speed),
            ("settle time", self.settle_time),
            ("max gap", self.max_gap),
            ("steady position", self.steady_position),
            ("steady rotation", self.steady_rotation),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(what, v));
            }
        }
        if !self.clock_offset.is_finite() {
            return Err(BagError::Invalid(format!(
                "clock offset = {} must be finite",
                self.clock_offset
            )));
        }
        if self.min_tracker_samples == 0 {
            return Err(BagError::Invalid(
                "min tracker samples must be at least 1".into(),
            ));
        }
        Ok(())
    }
}
