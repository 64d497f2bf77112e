//! The settled samples of a bag, in two streaming passes.
//!
//! Pass one reads the joint states (the still intervals, [`crate::settle`]), the topics and
//! their types, the stamp range of every tracker candidate and the frame graph of `/tf` and
//! `/tf_static`; it chooses the tracker and checks that its stamps overlap the joints'. Pass
//! two reads the tracker and averages it over each still interval: on SE(3) for poses
//! ([`Se3::mean`]), as a plain mean for positions. An interval is rejected when the tracker
//! lost the marker (too few messages, or a silence longer than the gap limit) or was not
//! steady (the RMS spread of its positions or rotations above the limits).
//!
//! Intervals close in stamp order while the tracker's messages arrive, so only the open
//! interval's poses are held: memory does not grow with the bag.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use kinedec_lie::{Se3, Vector3};

use crate::BagError;
use crate::cdr::{self, CdrError};
use crate::container::{RawMessage, Topics, bag_files, each_message};
use crate::options::{BagOptions, MAX_POSES_PER_SAMPLE, PoseSource};
use crate::settle::{Detector, Still};
use crate::tf::{Frames, Lookup};

/// `sensor_msgs/msg/JointState`.
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
/// `geometry_msgs/msg/PoseStamped`.
pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
/// `geometry_msgs/msg/PointStamped`.
pub const POINT_STAMPED: &str = "geometry_msgs/msg/PointStamped";
/// `tf2_msgs/msg/TFMessage`.
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";

/// What the tracker measured over one sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Measurement {
    /// A full pose (`PoseStamped`, a `/tf` frame pair).
    Pose(Se3),
    /// A position only (`PointStamped`: one reflector).
    Position(Vector3<f64>),
}

/// One settled sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    /// The mean joint vector over the interval, the robot's joint order.
    pub joints: Vec<f64>,
    /// The tracker's mean over the interval.
    pub measurement: Measurement,
    /// First joint stamp of the interval, seconds (the joints' clock).
    pub start: f64,
    /// Last joint stamp.
    pub end: f64,
    /// Joint states averaged.
    pub joint_states: usize,
    /// Tracker messages averaged.
    pub tracker_messages: usize,
    /// RMS distance of the tracker's positions from their mean, metres.
    pub position_spread: f64,
    /// RMS angle of its rotations from their mean, radians (0 for positions only).
    pub rotation_spread: f64,
}

/// Why a still interval gave no sample.
#[derive(Debug, Clone, PartialEq)]
pub enum Rejection {
    /// The joints were still for less than the dwell time.
    TooShort {
        /// Seconds still.
        duration: f64,
    },
    /// The tracker lost the marker: too few messages, or a silence longer than the gap limit.
    TrackerLost {
        /// Tracker messages in the interval.
        messages: usize,
        /// Its longest silence there, seconds (the interval's length without messages).
        longest_gap: f64,
    },
    /// The tracker was not steady.
    NotSteady {
        /// RMS position spread, metres.
        position_spread: f64,
        /// RMS rotation spread, radians.
        rotation_spread: f64,
    },
}

/// A rejected interval.
#[derive(Debug, Clone, PartialEq)]
pub struct Rejected {
    /// First joint stamp, seconds.
    pub start: f64,
    /// Last joint stamp.
    pub end: f64,
    /// Why.
    pub why: Rejection,
}

/// What a read found, for the user to check before learning.
#[derive(Debug, Clone, PartialEq)]
pub struct Report {
    /// The bag's files, in reading order.
    pub files: Vec<PathBuf>,
    /// The bag's topics, types and message counts.
    pub topics: Topics,
    /// The joint-state topic read.
    pub joint_topic: String,
    /// The tracker: a topic, or `parent -> child` for a `/tf` pair.
    pub tracker: String,
    /// Joint states matched to the robot's joints.
    pub joint_states: u64,
    /// Joint states dropped because their stamp did not increase.
    pub joint_states_out_of_order: u64,
    /// Tracker messages read.
    pub tracker_messages: u64,
    /// Tracker messages that arrived after their interval had closed (dropped).
    pub tracker_late: u64,
    /// The joints' stamp range, seconds.
    pub joint_stamps: (f64, f64),
    /// The tracker's stamp range, clock offset applied.
    pub tracker_stamps: (f64, f64),
    /// Rejected intervals in time order.
    pub rejected: Vec<Rejected>,
}

impl Report {
    /// Rejections by kind: too short, tracker lost, not steady.
    pub fn rejection_counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for r in &self.rejected {
            match r.why {
                Rejection::TooShort { .. } => c.0 += 1,
                Rejection::TrackerLost { .. } => c.1 += 1,
                Rejection::NotSteady { .. } => c.2 += 1,
            }
        }
        c
    }

    /// The rejections as one line.
    pub fn rejections_line(&self) -> String {
        let (short, lost, unsteady) = self.rejection_counts();
        format!(
            "{} interval(s) rejected: {short} too short, {lost} with the tracker lost, {unsteady} with the tracker not steady",
            self.rejected.len()
        )
    }
}

/// The settled samples of a bag and the report of how they were found.
#[derive(Debug, Clone, PartialEq)]
pub struct Settled {
    /// The samples, in time order.
    pub samples: Vec<Sample>,
    /// The report.
    pub report: Report,
}

impl Settled {
    /// Whether the tracker measured positions only.
    pub fn positions_only(&self) -> bool {
        matches!(
            self.samples.first().map(|s| &s.measurement),
            Some(Measurement::Position(_))
        )
    }
}

/// The stamp of a header, or the log time when a publisher left it at zero.
fn stamp_or_log(stamp: f64, log_time: u64) -> f64 {
    if stamp == 0.0 {
        log_time as f64 * 1e-9
    } else {
        stamp
    }
}

/// The tracker as chosen after pass one.
enum Tracker {
    Pose(String),
    Point(String),
    Frames(Box<Lookup>, String),
}

/// Pass one's findings.
struct First {
    topics: Topics,
    detector: Detector,
    joint_states: u64,
    joint_stamps: (f64, f64),
    tracker_stamps: HashMap<String, (f64, f64)>,
    frames: Frames,
    saw_robot_joints: Option<Vec<String>>,
}

/// Reads the bag at `path` (a `.mcap` file or a rosbag2 directory) and finds its settled
/// samples; errors name the file, topic, joint or time at fault.
pub fn read_settled(path: impl AsRef<Path>, options: &BagOptions) -> Result<Settled, BagError> {
    let path = path.as_ref();
    options.check()?;
    let files = bag_files(path)?;
    let first = pass_one(path, &files, options)?;
    let topics = first.topics.clone();
    let listing = topics.to_string();
    let topic_error = |reason: String| BagError::Topic {
        path: path.to_path_buf(),
        reason,
        topics: listing.clone(),
    };
    if first.joint_states == 0 {
        return Err(
            match (topics.kind(&options.joint_topic), &first.saw_robot_joints) {
                (None, _) => topic_error(format!("no joint-state topic {}", options.joint_topic)),
                (Some(k), _) if k != JOINT_STATE => topic_error(format!(
                    "{} is a {k}, not a {JOINT_STATE}",
                    options.joint_topic
                )),
                (Some(_), present) => BagError::MissingJoints {
                    path: path.to_path_buf(),
                    topic: options.joint_topic.clone(),
                    missing: options.joint_names.clone(),
                    present: present.clone().unwrap_or_default(),
                },
            },
        );
    }
    let tracker = choose_tracker(&first, options).map_err(topic_error)?;
    let (tracker_name, range) = match &tracker {
        Tracker::Pose(t) | Tracker::Point(t) => (t.clone(), first.tracker_stamps.get(t).copied()),
        Tracker::Frames(l, name) => (name.clone(), first.frames.moving.get(&l.edge).copied()),
    };
    let Some((a, b)) = range else {
        return Err(topic_error(format!(
            "no message on the tracker {tracker_name}"
        )));
    };
    let (a, b) = (a + options.clock_offset, b + options.clock_offset);
    let (c, d) = first.joint_stamps;
    if b < c || d < a {
        let gap = if b < c { c - b } else { a - d };
        return Err(BagError::NoOverlap {
            path: path.to_path_buf(),
            tracker_start: a,
            tracker_end: b,
            joints_start: c,
            joints_end: d,
            offset: options.clock_offset,
            gap,
        });
    }
    let mut detector = first.detector;
    let mut rejected: Vec<Rejected> = detector
        .too_short
        .drain(..)
        .map(|(start, end)| Rejected {
            start,
            end,
            why: Rejection::TooShort {
                duration: end - start,
            },
        })
        .collect();
    let (samples, tracker_messages, tracker_late, mut lost) =
        pass_two(&files, options, &tracker, &detector.still)?;
    rejected.append(&mut lost);
    rejected.sort_by(|x, y| x.start.total_cmp(&y.start));
    let report = Report {
        files,
        topics,
        joint_topic: options.joint_topic.clone(),
        tracker: tracker_name,
        joint_states: first.joint_states,
        joint_states_out_of_order: detector.out_of_order,
        tracker_messages,
        tracker_late,
        joint_stamps: first.joint_stamps,
        tracker_stamps: (a, b),
        rejected,
    };
    if samples.is_empty() {
        return Err(BagError::NoSamples {
            path: path.to_path_buf(),
            report: format!(
                "{} (settle speed {} per s, settle time {} s)",
                report.rejections_line(),
                options.settle_speed,
                options.settle_time
            ),
        });
    }
    Ok(Settled { samples, report })
}

/// Decodes `message` with `decode`, the error naming it.
fn decode<T>(
    path: &Path,
    message: &RawMessage<'_>,
    index: u64,
    decode: impl FnOnce(&[u8]) -> Result<T, CdrError>,
) -> Result<T, BagError> {
    let bad = |reason: String| BagError::Message {
        path: path.to_path_buf(),
        topic: message.topic.to_owned(),
        index,
        log_time_ns: message.log_time,
        reason,
    };
    if message.encoding != "cdr" {
        return Err(bad(format!(
            "message encoding {:?}, kinedec reads ROS 2's cdr",
            message.encoding
        )));
    }
    decode(message.data).map_err(|e| bad(e.0))
}

fn pass_one(path: &Path, files: &[PathBuf], options: &BagOptions) -> Result<First, BagError> {
    let mut first = First {
        topics: Topics::default(),
        detector: Detector::new(options.settle_speed, options.settle_time, options.max_gap),
        joint_states: 0,
        joint_stamps: (f64::INFINITY, f64::NEG_INFINITY),
        tracker_stamps: HashMap::new(),
        frames: Frames::default(),
        saw_robot_joints: None,
    };
    // Message index per robot joint, recomputed when a message's names change.
    let mut names: Vec<String> = Vec::new();
    let mut index: Option<Vec<usize>> = None;
    let mut q = vec![0.0; options.joint_names.len()];
    // A decoding error is kept until the topics are all counted, so it can list them.
    let mut failure: Option<BagError> = None;
    each_message(files, |file, m| {
        let k = first.topics.count(&m);
        if failure.is_some() {
            return Ok(());
        }
        let result = (|| -> Result<(), BagError> {
            if m.topic == options.joint_topic && m.schema == JOINT_STATE {
                let js = decode(file, &m, k, cdr::joint_state)?;
                if js.name != names {
                    names = js.name.clone();
                    index = match_joints(&options.joint_names, &names).map_err(|missing| {
                        BagError::MissingJoints {
                            path: path.to_path_buf(),
                            topic: options.joint_topic.clone(),
                            missing,
                            present: names.clone(),
                        }
                    })?;
                    first.saw_robot_joints.get_or_insert_with(|| names.clone());
                }
                // A message of other joints only (a gripper's own publisher): not ours.
                let Some(index) = &index else {
                    return Ok(());
                };
                for (v, &i) in q.iter_mut().zip(index) {
                    *v = js.position[i];
                }
                let t = stamp_or_log(js.header.stamp, m.log_time);
                first.joint_states += 1;
                first.joint_stamps.0 = first.joint_stamps.0.min(t);
                first.joint_stamps.1 = first.joint_stamps.1.max(t);
                first.detector.push(t, &q);
            } else if m.schema == POSE_STAMPED || m.schema == POINT_STAMPED {
                let header = decode(file, &m, k, |d| {
                    if m.schema == POSE_STAMPED {
                        cdr::pose_stamped(d).map(|p| p.0)
                    } else {
                        cdr::point_stamped(d).map(|p| p.0)
                    }
                })?;
                let t = stamp_or_log(header.stamp, m.log_time);
                let range = first
                    .tracker_stamps
                    .entry(m.topic.to_owned())
                    .or_insert((t, t));
                range.0 = range.0.min(t);
                range.1 = range.1.max(t);
            } else if m.schema == TF_MESSAGE && matches!(options.pose, PoseSource::Frames { .. }) {
                let transforms = decode(file, &m, k, cdr::tf_message)?;
                let log = m.log_time;
                first.frames.add(&transforms, m.topic == "/tf_static", |s| {
                    stamp_or_log(s, log)
                });
            }
            Ok(())
        })();
        if let Err(e) = result {
            failure = Some(e);
        }
        Ok(())
    })?;
    if let Some(e) = failure {
        return Err(match e {
            BagError::Message {
                path,
                topic,
                index,
                log_time_ns,
                reason,
            } => BagError::Message {
                path,
                topic,
                index,
                log_time_ns,
                reason: format!("{reason} (the bag has {})", first.topics),
            },
            other => other,
        });
    }
    first.detector.close();
    Ok(first)
}

/// Where each robot joint is in a message's names: `Ok(None)` when the message names none of
/// them, an error listing the missing ones when it names some but not all.
fn match_joints(robot: &[String], names: &[String]) -> Result<Option<Vec<usize>>, Vec<String>> {
    let found: Vec<Option<usize>> = robot
        .iter()
        .map(|r| names.iter().position(|n| n == r))
        .collect();
    if found.iter().all(Option::is_none) {
        return Ok(None);
    }
    let missing: Vec<String> = robot
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .map(|(r, _)| r.clone())
        .collect();
    if !missing.is_empty() {
        return Err(missing);
    }
    Ok(Some(found.into_iter().flatten().collect()))
}

fn choose_tracker(first: &First, options: &BagOptions) -> Result<Tracker, String> {
    let topics = &first.topics;
    match &options.pose {
        PoseSource::Topic(t) => match topics.kind(t) {
            Some(POSE_STAMPED) => Ok(Tracker::Pose(t.clone())),
            Some(POINT_STAMPED) => Ok(Tracker::Point(t.clone())),
            Some(k) => Err(format!(
                "the tracker topic {t} is a {k}; kinedec reads {POSE_STAMPED} or {POINT_STAMPED}"
            )),
            None => Err(format!("no tracker topic {t}")),
        },
        PoseSource::Frames { parent, child } => {
            if topics.kind("/tf").is_none() {
                return Err(format!(
                    "--tf-frames {parent},{child} needs /tf, and there is none"
                ));
            }
            let lookup = first.frames.lookup(parent, child)?;
            Ok(Tracker::Frames(
                Box::new(lookup),
                format!("{parent} -> {child} (/tf)"),
            ))
        }
        PoseSource::Auto => {
            let mut candidates = topics.of_kind(POSE_STAMPED);
            candidates.extend(topics.of_kind(POINT_STAMPED));
            match candidates.as_slice() {
                [one] => Ok(if topics.kind(one) == Some(POSE_STAMPED) {
                    Tracker::Pose((*one).to_owned())
                } else {
                    Tracker::Point((*one).to_owned())
                }),
                [] => Err(format!(
                    "no {POSE_STAMPED} or {POINT_STAMPED} topic for the tracker (a /tf frame pair: --tf-frames PARENT,CHILD)"
                )),
                many => Err(format!(
                    "{} tracker candidates {many:?}: choose one with --pose-topic",
                    many.len()
                )),
            }
        }
    }
}

/// The tracker's messages of one open interval.
#[derive(Default)]
struct Bucket {
    stamps: Vec<f64>,
    poses: Vec<Se3>,
    points: Vec<Vector3<f64>>,
    messages: usize,
}

type PassTwo = (Vec<Sample>, u64, u64, Vec<Rejected>);

fn pass_two(
    files: &[PathBuf],
    options: &BagOptions,
    tracker: &Tracker,
    still: &[Still],
) -> Result<PassTwo, BagError> {
    let topic = match tracker {
        Tracker::Pose(t) | Tracker::Point(t) => t.as_str(),
        Tracker::Frames(..) => "/tf",
    };
    let positions_only = matches!(tracker, Tracker::Point(_));
    let mut open: HashMap<usize, Bucket> = HashMap::new();
    let mut closed = vec![false; still.len()];
    let mut samples: Vec<(usize, Sample)> = Vec::new();
    let mut rejected = Vec::new();
    let (mut messages, mut late, mut k) = (0u64, 0u64, 0u64);
    // The interval containing stamp t, if any (intervals are disjoint and in order).
    let find = |t: f64| {
        let i = still.partition_point(|s| s.end < t);
        (i < still.len() && still[i].start <= t).then_some(i)
    };
    let mut finish =
        |i: usize, bucket: Bucket, samples: &mut Vec<(usize, Sample)>| match settle_sample(
            &still[i],
            bucket,
            options,
            positions_only,
        ) {
            Ok(s) => samples.push((i, s)),
            Err(r) => rejected.push(r),
        };
    each_message(files, |file, m| {
        if m.topic != topic {
            return Ok(());
        }
        let index = k;
        k += 1;
        let mut observed: Vec<(f64, Option<Se3>, Option<Vector3<f64>>)> = Vec::new();
        match tracker {
            Tracker::Pose(_) => {
                let (h, p) = decode(file, &m, index, cdr::pose_stamped)?;
                observed.push((stamp_or_log(h.stamp, m.log_time), Some(p), None));
            }
            Tracker::Point(_) => {
                let (h, p) = decode(file, &m, index, cdr::point_stamped)?;
                observed.push((stamp_or_log(h.stamp, m.log_time), None, Some(p)));
            }
            Tracker::Frames(l, _) => {
                for tf in decode(file, &m, index, cdr::tf_message)? {
                    if tf.header.frame_id == l.edge.0 && tf.child == l.edge.1 {
                        let t = stamp_or_log(tf.header.stamp, m.log_time);
                        observed.push((t, Some(l.pose(&tf.pose)), None));
                    }
                }
            }
        }
        for (t, pose, point) in observed {
            messages += 1;
            let t = t + options.clock_offset;
            // Close the intervals that ended more than a gap before this stamp.
            let done: Vec<usize> = open
                .keys()
                .copied()
                .filter(|&i| still[i].end + options.max_gap < t)
                .collect();
            for i in done {
                let bucket = open.remove(&i).expect("open");
                closed[i] = true;
                finish(i, bucket, &mut samples);
            }
            let Some(i) = find(t) else { continue };
            if closed[i] {
                late += 1;
                continue;
            }
            let bucket = open.entry(i).or_default();
            bucket.messages += 1;
            if bucket.stamps.len() < MAX_POSES_PER_SAMPLE {
                bucket.stamps.push(t);
                bucket.poses.extend(pose);
                bucket.points.extend(point);
            }
        }
        Ok(())
    })?;
    let mut rest: Vec<(usize, Bucket)> = open.into_iter().collect();
    rest.sort_by_key(|(i, _)| *i);
    for (i, bucket) in rest {
        closed[i] = true;
        finish(i, bucket, &mut samples);
    }
    // Intervals the tracker never reached.
    for (i, s) in still.iter().enumerate() {
        if !closed[i] {
            rejected.push(Rejected {
                start: s.start,
                end: s.end,
                why: Rejection::TrackerLost {
                    messages: 0,
                    longest_gap: s.end - s.start,
                },
            });
        }
    }
    samples.sort_by_key(|(i, _)| *i);
    Ok((
        samples.into_iter().map(|(_, s)| s).collect(),
        messages,
        late,
        rejected,
    ))
}

/// One interval's sample from the tracker's messages there, or why it has none.
fn settle_sample(
    still: &Still,
    mut bucket: Bucket,
    options: &BagOptions,
    positions_only: bool,
) -> Result<Sample, Rejected> {
    let reject = |why| Rejected {
        start: still.start,
        end: still.end,
        why,
    };
    let mut stamps = bucket.stamps.clone();
    stamps.sort_by(f64::total_cmp);
    let mut longest = stamps
        .first()
        .map_or(still.end - still.start, |&f| f - still.start);
    for w in stamps.windows(2) {
        longest = longest.max(w[1] - w[0]);
    }
    if let Some(&last) = stamps.last() {
        longest = longest.max(still.end - last);
    }
    if bucket.messages < options.min_tracker_samples || longest > options.max_gap {
        return Err(reject(Rejection::TrackerLost {
            messages: bucket.messages,
            longest_gap: longest,
        }));
    }
    let (measurement, position_spread, rotation_spread) = if positions_only {
        let n = bucket.points.len() as f64;
        let mean = bucket.points.iter().fold(Vector3::zeros(), |a, p| a + p) / n;
        let spread = (bucket
            .points
            .iter()
            .map(|p| (p - mean).norm_squared())
            .sum::<f64>()
            / n)
            .sqrt();
        (Measurement::Position(mean), spread, 0.0)
    } else {
        let poses = std::mem::take(&mut bucket.poses);
        let n = poses.len() as f64;
        let mean = Se3::mean(&poses).map_err(|_| {
            reject(Rejection::NotSteady {
                position_spread: f64::INFINITY,
                rotation_spread: f64::INFINITY,
            })
        })?;
        let (mut sp, mut sr) = (0.0, 0.0);
        for p in &poses {
            sp += (p.translation() - mean.translation()).norm_squared();
            sr += mean.rotation_angle(p).powi(2);
        }
        (Measurement::Pose(mean), (sp / n).sqrt(), (sr / n).sqrt())
    };
    if position_spread > options.steady_position || rotation_spread > options.steady_rotation {
        return Err(reject(Rejection::NotSteady {
            position_spread,
            rotation_spread,
        }));
    }
    Ok(Sample {
        joints: still.joints.clone(),
        measurement,
        start: still.start,
        end: still.end,
        joint_states: still.states,
        tracker_messages: bucket.messages,
        position_spread,
        rotation_spread,
    })
}
