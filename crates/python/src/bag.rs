//! `observations_from_bag`: the settled samples of a ROS 2 bag (kinedec-bag, as `kinedec
//! learn --observations BAG` reads them) as numpy arrays.

use kinedec_bag::{
    BagOptions, DEFAULT_JOINT_TOPIC, DEFAULT_MAX_GAP, DEFAULT_MIN_TRACKER_SAMPLES,
    DEFAULT_SETTLE_SPEED, DEFAULT_SETTLE_TIME, DEFAULT_STEADY_POSITION, DEFAULT_STEADY_ROTATION,
    Measurement, PoseSource, read_settled, snap_to_plan,
};
use kinedec_lie::Se3;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::arrays;
use crate::errors::value_error;

/// The settled samples of a ROS 2 bag (a ``.mcap`` file or a rosbag2 directory).
///
/// ``joint_names`` are the robot's joints in chain order, matched to the
/// ``sensor_msgs/msg/JointState`` messages by name. The tracker is the bag's only
/// ``PoseStamped``/``PointStamped`` topic, or ``pose_topic``, or ``tf_frames=(parent,
/// child)`` looked up in ``/tf`` and ``/tf_static``. With ``plan`` (an ``(M, n)`` array, as
/// :func:`plan` gives), samples within ``plan_tolerance`` of a planned movement take its exact
/// values, as ``kinedec learn --observations BAG`` does.
///
/// Returns ``(q, measured, report)``: ``q`` ``(S, n)``, ``measured`` ``(S, 4, 4)`` poses (or
/// ``(S, 3)`` positions for a ``PointStamped`` tracker), and a dict with the counts (samples,
/// joint states, tracker messages, intervals rejected as too short, with the tracker lost, with
/// the tracker not steady) and the topics read.
#[pyfunction]
#[pyo3(signature = (path, joint_names, *, joint_topic=DEFAULT_JOINT_TOPIC, pose_topic=None, tf_frames=None, settle_speed=DEFAULT_SETTLE_SPEED, settle_time=DEFAULT_SETTLE_TIME, clock_offset=0.0, max_gap=DEFAULT_MAX_GAP, min_tracker_samples=DEFAULT_MIN_TRACKER_SAMPLES, steady_position=DEFAULT_STEADY_POSITION, steady_rotation=DEFAULT_STEADY_ROTATION, plan=None, plan_tolerance=1e-3))]
#[allow(clippy::too_many_arguments)]
pub fn observations_from_bag<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
    joint_names: Vec<String>,
    joint_topic: &str,
    pose_topic: Option<String>,
    tf_frames: Option<(String, String)>,
    settle_speed: f64,
    settle_time: f64,
    clock_offset: f64,
    max_gap: f64,
    min_tracker_samples: usize,
    steady_position: f64,
    steady_rotation: f64,
    plan: Option<&Bound<'py, PyAny>>,
    plan_tolerance: f64,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyDict>)> {
    let n = joint_names.len();
    let mut options = BagOptions::new(joint_names);
    options.joint_topic = joint_topic.to_owned();
    options.pose = match (pose_topic, tf_frames) {
        (Some(_), Some(_)) => {
            return Err(PyValueError::new_err(
                "give pose_topic or tf_frames, not both",
            ));
        }
        (Some(t), None) => PoseSource::Topic(t),
        (None, Some((parent, child))) => PoseSource::Frames { parent, child },
        (None, None) => PoseSource::Auto,
    };
    options.settle_speed = settle_speed;
    options.settle_time = settle_time;
    options.clock_offset = clock_offset;
    options.max_gap = max_gap;
    options.min_tracker_samples = min_tracker_samples;
    options.steady_position = steady_position;
    options.steady_rotation = steady_rotation;
    let plan = plan.map(|p| arrays::joint_rows(p, n, "plan")).transpose()?;
    let mut settled = py
        .detach(|| read_settled(&path, &options))
        .map_err(value_error)?;
    if let Some(plan) = &plan {
        snap_to_plan(
            settled.samples.iter_mut().map(|s| &mut s.joints),
            plan,
            plan_tolerance,
        );
    }
    let s = settled.samples.len();
    let q = arrays::matrix(
        py,
        s,
        n,
        settled
            .samples
            .iter()
            .flat_map(|s| s.joints.clone())
            .collect(),
    )?
    .into_any();
    let measured = if settled.positions_only() {
        let points = settled
            .samples
            .iter()
            .flat_map(|s| match &s.measurement {
                Measurement::Position(p) => [p.x, p.y, p.z],
                Measurement::Pose(p) => [p.translation().x, p.translation().y, p.translation().z],
            })
            .collect();
        arrays::matrix(py, s, 3, points)?.into_any()
    } else {
        let poses: Vec<Se3> = settled
            .samples
            .iter()
            .map(|s| match &s.measurement {
                Measurement::Pose(p) => *p,
                Measurement::Position(p) => Se3::from_translation(*p),
            })
            .collect();
        arrays::pose_array(py, &poses, true)?
    };
    let r = &settled.report;
    let (short, lost, unsteady) = r.rejection_counts();
    let report = PyDict::new(py);
    report.set_item("samples", s)?;
    report.set_item("joint_states", r.joint_states)?;
    report.set_item("tracker_messages", r.tracker_messages)?;
    report.set_item("rejected_too_short", short)?;
    report.set_item("rejected_tracker_lost", lost)?;
    report.set_item("rejected_not_steady", unsteady)?;
    report.set_item("joint_topic", &r.joint_topic)?;
    report.set_item("tracker", &r.tracker)?;
    report.set_item("positions_only", settled.positions_only())?;
    Ok((q, measured, report))
}
