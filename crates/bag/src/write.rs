//! kinedec's own runs as a rosbag2 MCAP: every observation a `sensor_msgs/msg/JointState` on
//! `/joint_states` and a `geometry_msgs/msg/PoseStamped` on the pose topic, both stamped with
//! the time the observation arrived, with the `ros2msg` schemas and channel metadata
//! `ros2 bag play` and the ROS tools expect. Chunks are zstd-compressed.
//!
//! The file is written beside its final name and renamed into place by [`McapRecorder::finish`]:
//! an MCAP is complete only with its summary, so a killed run leaves no half file under the
//! name (the `--record` JSON lines, flushed per line, are the record that survives a kill).

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use kinedec_lie::Se3;
use mcap::{WriteOptions, Writer};

use crate::BagError;
use crate::cdr::{encode_joint_state, encode_pose_stamped};
use crate::extract::{JOINT_STATE, POSE_STAMPED};

/// The `ros2msg` definition of `sensor_msgs/msg/JointState` with its dependencies, as the
/// rosbag2 MCAP storage plugin writes it.
pub const JOINT_STATE_SCHEMA: &str = "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";

/// The `ros2msg` definition of `geometry_msgs/msg/PoseStamped` with its dependencies.
pub const POSE_STAMPED_SCHEMA: &str = "std_msgs/Header header\ngeometry_msgs/Pose pose\n\n================================================================================\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\n================================================================================\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n\n================================================================================\nMSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n\n================================================================================\nMSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n\n================================================================================\nMSG: geometry_msgs/Quaternion\nfloat64 x 0\nfloat64 y 0\nfloat64 z 0\nfloat64 w 1\n";

/// The QoS rosbag2 records a reliable, volatile publisher with (its `offered_qos_profiles`
/// channel metadata).
const QOS: &str = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n  lifespan:\n    sec: 9223372036\n    nsec: 854775807\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 9223372036\n    nsec: 854775807\n  avoid_ros_namespace_conventions: false";

/// Writes observations as a rosbag2 MCAP.
pub struct McapRecorder {
    writer: Writer<BufWriter<File>>,
    path: PathBuf,
    part: PathBuf,
    joint_names: Vec<String>,
    frame_id: String,
    joints: u16,
    pose: u16,
    sequence: u32,
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .field("sequence", &self.sequence)
            .finish_non_exhaustive()
    }
}

impl McapRecorder {
    /// Starts `path`: joint states named `joint_names` on `/joint_states`, poses in frame
    /// `frame_id` on `pose_topic`.
    pub fn create(
        path: impl AsRef<Path>,
        joint_names: Vec<String>,
        pose_topic: &str,
        frame_id: &str,
    ) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let mut part = path.clone().into_os_string();
        part.push(".part");
        let part = PathBuf::from(part);
        let file = File::create(&part).map_err(|error| BagError::File {
            path: part.clone(),
            what: "cannot create the MCAP file",
            error,
        })?;
        let failed = |error| BagError::Write {
            path: path.clone(),
            error,
        };
        let mut writer = WriteOptions::new()
            .profile("ros2")
            .library(concat!("kinedec-bag ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .create(BufWriter::new(file))
            .map_err(failed)?;
        let metadata = BTreeMap::from([("offered_qos_profiles".to_owned(), QOS.to_owned())]);
        let js = writer
            .add_schema(JOINT_STATE, "ros2msg", JOINT_STATE_SCHEMA.as_bytes())
            .map_err(failed)?;
        let ps = writer
            .add_schema(POSE_STAMPED, "ros2msg", POSE_STAMPED_SCHEMA.as_bytes())
            .map_err(failed)?;
        let joints = writer
            .add_channel(js, "/joint_states", "cdr", &metadata)
            .map_err(failed)?;
        let pose = writer
            .add_channel(ps, pose_topic, "cdr", &metadata)
            .map_err(failed)?;
        Ok(McapRecorder {
            writer,
            path,
            part,
            joint_names,
            frame_id: frame_id.to_owned(),
            joints,
            pose,
            sequence: 0,
        })
    }

    /// Writes one observation: the joints and the pose, both stamped `stamp_ns` (nanoseconds
    /// since the epoch).
    pub fn write(&mut self, stamp_ns: u64, joints: &[f64], pose: &Se3) -> Result<(), BagError> {
        if joints.len() != self.joint_names.len() {
            return Err(BagError::Invalid(format!(
                "{} joints for the {} joint names of {}",
                joints.len(),
                self.joint_names.len(),
                self.path.display()
            )));
        }
        let failed = |error| BagError::Write {
            path: self.path.clone(),
            error,
        };
        let js = encode_joint_state(stamp_ns, &self.joint_names, joints);
        let ps = encode_pose_stamped(stamp_ns, &self.frame_id, pose);
        let header = |channel_id, sequence| mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: stamp_ns,
            publish_time: stamp_ns,
        };
        self.writer
            .write_to_known_channel(&header(self.joints, self.sequence), &js)
            .map_err(failed)?;
        self.writer
            .write_to_known_channel(&header(self.pose, self.sequence), &ps)
            .map_err(failed)?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }

    /// Observations written so far.
    pub fn written(&self) -> u32 {
        self.sequence
    }

    /// Writes the summary and moves the file to its name.
    pub fn finish(mut self) -> Result<PathBuf, BagError> {
        self.writer.finish().map_err(|error| BagError::Write {
            path: self.path.clone(),
            error,
        })?;
        std::fs::rename(&self.part, &self.path).map_err(|error| BagError::File {
            path: self.path.clone(),
            what: "cannot move the finished MCAP file into place",
            error,
        })?;
        Ok(self.path)
    }
}
