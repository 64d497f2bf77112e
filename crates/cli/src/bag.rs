//! ROS 2 bags on the command line: `--observations BAG` (a `.mcap` file or a rosbag2
//! directory) read through `kinedec-bag` into the same observations a recorded file gives, and
//! `--record-mcap FILE`, a live run's observations written as a rosbag2 MCAP.
//!
//! The robot's joint names (to match the joint states by name) come from a URDF given beside
//! the bag (`--urdf`, chain order) or from `--joint-names`. A bag recorded while stepping
//! through a `kinedec plan` learns like the plan's record: each settled sample within
//! `--plan-tolerance` of a planned movement takes that movement's exact joint values.

use std::path::{Path, PathBuf};
use std::time::{SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail};
use clap::Args;
use kinedec_bag::{
    BagOptions, DEFAULT_JOINT_TOPIC, DEFAULT_MAX_GAP, DEFAULT_MIN_TRACKER_SAMPLES,
    DEFAULT_SETTLE_SPEED, DEFAULT_SETTLE_TIME, DEFAULT_STEADY_POSITION, DEFAULT_STEADY_ROTATION,
    McapRecorder, Measurement, PoseSource, Settled, is_bag, read_settled, snap_to_plan,
};
use kinedec_driver::campaign::{self, CampaignRow, plain_csv_header, plain_csv_row};
use kinedec_driver::{Observation, Observations, record_line};
use kinedec_lie::Se3;
use kinedec_robot::{Robot, RobotError};
use serde_json::json;

use crate::common::print_json;
use crate::source::{Model, ModelArgs, SourceArgs};

/// How settled samples are found in a bag given to `--observations`.
#[derive(Debug, Clone, Args)]
#[group(skip)]
pub struct BagArgs {
    /// Bag only: the robot's joint names in chain order, matched to the joint states by name
    /// (default: the joints of --urdf FILE along its chain).
    #[arg(
        long,
        value_name = "NAME,...",
        value_delimiter = ',',
        help_heading = "ROS 2 bags (--observations BAG)"
    )]
    pub joint_names: Option<Vec<String>>,

    /// Bag only: the sensor_msgs/msg/JointState topic.
    #[arg(long, value_name = "TOPIC", default_value = DEFAULT_JOINT_TOPIC, help_heading = "ROS 2 bags (--observations BAG)")]
    pub joint_topic: String,

    /// Bag only: the tracker's geometry_msgs/msg/PoseStamped (or PointStamped, positions
    /// only) topic (default: the bag's only one).
    #[arg(
        long,
        value_name = "TOPIC",
        conflicts_with = "tf_frames",
        help_heading = "ROS 2 bags (--observations BAG)"
    )]
    pub pose_topic: Option<String>,

    /// Bag only: the tracker as the pose of CHILD in PARENT, looked up in /tf and /tf_static.
    #[arg(
        long,
        value_name = "PARENT,CHILD",
        value_delimiter = ',',
        num_args = 1,
        help_heading = "ROS 2 bags (--observations BAG)"
    )]
    pub tf_frames: Option<Vec<String>>,

    /// Bag only: every joint slower than this counts as still (rad/s, m/s for prismatic
    /// joints; measured over 0.1 s).
    #[arg(long, value_name = "PER_S", default_value_t = DEFAULT_SETTLE_SPEED, help_heading = "ROS 2 bags (--observations BAG)")]
    pub settle_speed: f64,

    /// Bag only: seconds the joints must stay still for a sample.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_SETTLE_TIME, help_heading = "ROS 2 bags (--observations BAG)")]
    pub settle_time: f64,

    /// Bag only: seconds added to the tracker's stamps to put them on the joints' clock.
    #[arg(
        long,
        value_name = "SECONDS",
        default_value_t = 0.0,
        allow_hyphen_values = true,
        help_heading = "ROS 2 bags (--observations BAG)"
    )]
    pub clock_offset: f64,

    /// Bag only: longest silence of the joints or the tracker inside a sample, seconds.
    #[arg(long, value_name = "SECONDS", default_value_t = DEFAULT_MAX_GAP, help_heading = "ROS 2 bags (--observations BAG)")]
    pub max_gap: f64,

    /// Bag only: fewest tracker messages in a sample.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_MIN_TRACKER_SAMPLES, help_heading = "ROS 2 bags (--observations BAG)")]
    pub min_tracker_samples: usize,

    /// Bag only: largest RMS spread of the tracker's positions in a sample, metres.
    #[arg(long, value_name = "M", default_value_t = DEFAULT_STEADY_POSITION, help_heading = "ROS 2 bags (--observations BAG)")]
    pub steady_position: f64,

    /// Bag only: largest RMS spread of the tracker's rotations in a sample, radians.
    #[arg(long, value_name = "RAD", default_value_t = DEFAULT_STEADY_ROTATION, help_heading = "ROS 2 bags (--observations BAG)")]
    pub steady_rotation: f64,

    /// Bag only (learn): a sample within this of a planned movement (largest joint
    /// difference, rad or m) takes the movement's exact joint values.
    #[arg(
        long,
        value_name = "RAD",
        default_value_t = 1e-3,
        help_heading = "ROS 2 bags (--observations BAG)"
    )]
    pub plan_tolerance: f64,
}

/// `--record-mcap FILE` of a live run.
#[derive(Debug, Clone, Args)]
#[group(skip)]
pub struct RecordMcapArgs {
    /// Also write every movement and observation of a live run to FILE as a rosbag2 MCAP
    /// (sensor_msgs/msg/JointState on /joint_states, geometry_msgs/msg/PoseStamped on
    /// /kinedec/pose), for the ROS 2 tools.
    #[arg(long, value_name = "FILE", conflicts_with = "observations")]
    pub record_mcap: Option<PathBuf>,
}

impl BagArgs {
    /// The library's options for a robot with `joint_names`.
    pub fn options(&self, joint_names: Vec<String>) -> Result<BagOptions> {
        let mut o = BagOptions::new(joint_names);
        o.joint_topic.clone_from(&self.joint_topic);
        o.pose = match (&self.pose_topic, &self.tf_frames) {
            (Some(t), _) => PoseSource::Topic(t.clone()),
            (None, Some(pair)) => match pair.as_slice() {
                [parent, child] => PoseSource::Frames {
                    parent: parent.clone(),
                    child: child.clone(),
                },
                _ => bail!("--tf-frames takes PARENT,CHILD, got {pair:?}"),
            },
            (None, None) => PoseSource::Auto,
        };
        o.settle_speed = self.settle_speed;
        o.settle_time = self.settle_time;
        o.clock_offset = self.clock_offset;
        o.max_gap = self.max_gap;
        o.min_tracker_samples = self.min_tracker_samples;
        o.steady_position = self.steady_position;
        o.steady_rotation = self.steady_rotation;
        Ok(o)
    }
}

/// The robot's joint names for a bag: `--joint-names`, else the URDF chain's.
fn joint_names(model: &ModelArgs, bag: &BagArgs) -> Result<Vec<String>> {
    if let Some(names) = &bag.joint_names {
        return Ok(names.clone());
    }
    match model.load()? {
        Some(Model::Chain(c)) => Ok(c.joints().iter().map(|j| j.name.clone()).collect()),
        Some(Model::Dh(r)) => bail!(
            "{} has no joint names to match a bag's joint states: give --joint-names NAME,...",
            r.name()
        ),
        None => bail!(
            "a bag's joint states are matched to the robot's joints by name: give --urdf FILE or --joint-names NAME,..."
        ),
    }
}

/// Reads a bag's settled samples with the command's options, saying on stderr what was found.
pub fn read(model: &ModelArgs, bag: &BagArgs, path: &Path) -> Result<Settled> {
    let names = joint_names(model, bag)?;
    let settled = read_settled(path, &bag.options(names)?)?;
    let r = &settled.report;
    eprintln!(
        "kinedec: {}: {} settled samples from {} joint states on {} and {} tracker messages on {}; {}",
        path.display(),
        settled.samples.len(),
        r.joint_states,
        r.joint_topic,
        r.tracker_messages,
        r.tracker,
        r.rejections_line()
    );
    Ok(settled)
}

/// The observations of `--observations FILE`: a bag read into settled samples (full poses
/// only), any other file loaded as JSON lines or CSV by `load_file` (the caller's budgeted
/// loader).
pub fn load_observations(
    source: &SourceArgs,
    path: &Path,
    load_file: impl FnOnce() -> Result<Observations>,
) -> Result<Observations> {
    if !is_bag(path) {
        if source.model.load()?.is_some() {
            bail!(
                "a robot beside --observations supplies a ROS 2 bag's joint names; {} is not a bag (.mcap file or rosbag2 directory)",
                path.display()
            );
        }
        return load_file();
    }
    let settled = read(&source.model, &source.bag, path)?;
    if settled.positions_only() {
        bail!(
            "{}: the tracker {} gives positions only (geometry_msgs/msg/PointStamped); learning from positions is not available in this build (`kinedec observations` extracts them)",
            path.display(),
            settled.report.tracker
        );
    }
    let rows = settled
        .samples
        .into_iter()
        .filter_map(|s| match s.measurement {
            Measurement::Pose(pose) => Some(Observation {
                joints: s.joints,
                pose,
            }),
            Measurement::Position(_) => None,
        })
        .collect();
    Ok(Observations::from_rows(path, rows)?)
}

/// For a bag given to `--observations`: every sample within `--plan-tolerance` of a movement
/// of `plan` takes its exact joint values, so the plan's check and the learner find them.
/// Other observation files are matched as recorded.
pub fn fit_plan(
    source: &SourceArgs,
    observations: Observations,
    plan: &[Vec<f64>],
) -> Result<Observations> {
    if !is_bag(observations.path()) {
        return Ok(observations);
    }
    let mut rows = observations.rows().to_vec();
    snap_to_plan(
        rows.iter_mut().map(|o| &mut o.joints),
        plan,
        source.bag.plan_tolerance,
    );
    Ok(Observations::from_rows(observations.path(), rows)?)
}

/// `kinedec observations BAG --out FILE`: the settled samples of a bag written as record lines
/// (`.jsonl`, poses only) or in the plain CSV form (`.csv`, positions-only samples as `x, y, z`),
/// atomically; prints the report as JSON.
pub fn extract(model: &ModelArgs, bag: &BagArgs, path: &Path, out: &Path, csv: bool) -> Result<()> {
    let settled = read(model, bag, path)?;
    let rows: Vec<CampaignRow> = settled
        .samples
        .iter()
        .enumerate()
        .map(|(k, s)| CampaignRow {
            line: k + 1,
            joints: s.joints.clone(),
            measurement: match s.measurement {
                Measurement::Pose(p) => campaign::Measurement::Pose(p),
                Measurement::Position(p) => campaign::Measurement::Points(vec![p]),
            },
            sigmas: None,
        })
        .collect();
    let mut text = String::new();
    if csv {
        text += &plain_csv_header(&rows).context("the samples differ in shape")?;
        text.push('\n');
        for row in &rows {
            text += &plain_csv_row(row);
            text.push('\n');
        }
    } else {
        for row in &rows {
            let campaign::Measurement::Pose(pose) = &row.measurement else {
                bail!(
                    "{}: positions only, and record lines carry poses: write --out FILE.csv",
                    path.display()
                );
            };
            text += &record_line(&row.joints, pose);
            text.push('\n');
        }
    }
    kinedec_core::atomic::write_atomic(out, text.as_bytes())
        .with_context(|| format!("cannot write {}", out.display()))?;
    let r = &settled.report;
    let (short, lost, unsteady) = r.rejection_counts();
    print_json(&json!({
        "input": path.display().to_string(),
        "out": out.display().to_string(),
        "form": if csv { "csv" } else { "jsonl" },
        "samples": rows.len(),
        "dof": rows.first().map_or(0, |r| r.joints.len()),
        "positions_only": settled.positions_only(),
        "joint_topic": r.joint_topic,
        "tracker": r.tracker,
        "joint_states": r.joint_states,
        "tracker_messages": r.tracker_messages,
        "rejected": {"too_short": short, "tracker_lost": lost, "not_steady": unsteady},
        "intervals": settled.samples.iter().map(|s| json!({
            "start_s": s.start,
            "end_s": s.end,
            "joint_states": s.joint_states,
            "tracker_messages": s.tracker_messages,
            "position_spread_mm": s.position_spread * 1e3,
            "rotation_spread_deg": s.rotation_spread.to_degrees(),
        })).collect::<Vec<_>>(),
    }))
}

/// A live robot whose every observation is also written to a rosbag2 MCAP.
pub struct McapRecorded<R> {
    inner: R,
    recorder: McapRecorder,
}

impl<R: Robot> McapRecorded<R> {
    /// Records `inner`'s observations to `path`; joints named `names` (or `joint1`, … when
    /// the robot has none).
    pub fn new(inner: R, path: &Path, names: Option<Vec<String>>) -> Result<Self> {
        let names =
            names.unwrap_or_else(|| (1..=inner.dof()).map(|i| format!("joint{i}")).collect());
        let recorder = McapRecorder::create(path, names, "/kinedec/pose", "tracker")?;
        Ok(McapRecorded { inner, recorder })
    }

    /// Finishes the MCAP file and gives the robot back.
    pub fn finish(self) -> Result<R> {
        let path = self.recorder.finish()?;
        eprintln!(
            "kinedec: wrote the run as a rosbag2 MCAP to {}",
            path.display()
        );
        Ok(self.inner)
    }
}

impl<R: Robot> Robot for McapRecorded<R> {
    fn dof(&self) -> usize {
        self.inner.dof()
    }

    fn limits(&self) -> Vec<(f64, f64)> {
        self.inner.limits()
    }

    fn move_and_observe(&mut self, q: &[f64]) -> Result<Se3, RobotError> {
        let pose = self.inner.move_and_observe(q)?;
        let stamp = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as u64);
        self.recorder
            .write(stamp, q, &pose)
            .map_err(|e| RobotError::Link {
                message: e.to_string(),
            })?;
        Ok(pose)
    }

    fn movements(&self) -> usize {
        self.inner.movements()
    }
}

/// The joint names a `--record-mcap` file gives a robot: its URDF chain's, when it has one.
pub fn model_joint_names(model: Option<&Model>) -> Option<Vec<String>> {
    match model {
        Some(Model::Chain(c)) => Some(c.joints().iter().map(|j| j.name.clone()).collect()),
        _ => None,
    }
}
