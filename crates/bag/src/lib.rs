//! ROS 2 recordings for kinedec: the settled samples of a campaign recorded as a rosbag2 MCAP
//! bag.
//!
//! In a lab the robot and the tracker publish on ROS 2 and a campaign is a bag (`ros2 bag
//! record /joint_states /tf /vrpn/tool/pose` while the arm steps through poses). Turning it
//! into samples is where campaigns go wrong: a sample taken while the arm still moved, a clock
//! offset, joints in the wrong order. This crate does it in one place:
//!
//! * [`container`] streams the messages of a `.mcap` file or a rosbag2 directory
//!   (`metadata.yaml` + `.mcap` files; chunks uncompressed, zstd or lz4) in bounded memory,
//!   checking chunk CRCs.
//! * [`cdr`] decodes `sensor_msgs/msg/JointState`, `geometry_msgs/msg/PoseStamped`,
//!   `geometry_msgs/msg/PointStamped` and `tf2_msgs/msg/TFMessage` in little- or big-endian
//!   XCDR1, and refuses XCDR2 by name.
//! * [`read_settled`] finds the intervals where every joint stood still for the dwell time,
//!   matches the joints to the robot's by name, averages the tracker over each interval (on
//!   SE(3) for poses) and reports what it rejected and why (too short, the tracker lost the
//!   marker, the tracker not steady). The tracker is a `PoseStamped` or `PointStamped` topic
//!   or a frame pair of `/tf` and `/tf_static`.
//! * [`McapRecorder`] writes kinedec's own runs as a rosbag2 MCAP for the ROS tools.
//!
//! The crate knows nothing of learning or robot models: it depends on `kinedec-lie` (poses)
//! only, and hands back joint vectors and measurements.
//!
//! ```
//! use kinedec_bag::{BagOptions, McapRecorder, read_settled};
//! use kinedec_lie::{Se3, Vector3};
//! # let dir = std::env::temp_dir().join(format!("kinedec-bag-doc-{}", std::process::id()));
//! # std::fs::create_dir_all(&dir)?;
//! # let path = dir.join("run.mcap");
//! let names = vec!["shoulder".to_string(), "elbow".to_string()];
//! let mut bag = McapRecorder::create(&path, names.clone(), "/tracker/pose", "world")?;
//! // One second standing at (0.5, -0.25), joints and tracker at 100 Hz.
//! let pose = Se3::from_translation(Vector3::new(0.3, 0.1, 0.2));
//! for k in 0..100u64 {
//!     bag.write(1_000_000_000 + k * 10_000_000, &[0.5, -0.25], &pose)?;
//! }
//! bag.finish()?;
//! let settled = read_settled(&path, &BagOptions::new(names))?;
//! assert_eq!(settled.samples.len(), 1);
//! assert_eq!(settled.samples[0].joints, vec![0.5, -0.25]);
//! # std::fs::remove_dir_all(&dir)?;
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

pub mod cdr;
pub mod container;
mod error;
mod extract;
mod options;
pub mod settle;
mod snap;
mod tf;
mod write;

pub use container::{Topics, bag_files, is_bag};
pub use error::BagError;
pub use extract::{
    JOINT_STATE, Measurement, POINT_STAMPED, POSE_STAMPED, Rejected, Rejection, Report, Sample,
    Settled, TF_MESSAGE, read_settled,
};
pub use options::{
    BagOptions, DEFAULT_JOINT_TOPIC, DEFAULT_MAX_GAP, DEFAULT_MIN_TRACKER_SAMPLES,
    DEFAULT_SETTLE_SPEED, DEFAULT_SETTLE_TIME, DEFAULT_STEADY_POSITION, DEFAULT_STEADY_ROTATION,
    MAX_POSES_PER_SAMPLE, PoseSource,
};
pub use snap::snap_to_plan;
pub use write::{JOINT_STATE_SCHEMA, McapRecorder, POSE_STAMPED_SCHEMA};
