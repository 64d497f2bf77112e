"""A simulated ROS 2 campaign: an arm stepping through movements, its joint states and a
tracker's poses written as a rosbag2 MCAP bag with `rosbags` (no ROS install needed).

The arm moves between movements with a smooth (minimum-jerk) profile, stands still at each
for a dwell, and publishes sensor_msgs/msg/JointState at `joint_rate` Hz with encoder noise;
the tracker publishes geometry_msgs/msg/PoseStamped (or PointStamped) at `tracker_rate` Hz on
its own clock, with Gaussian noise, dropping a fraction of its messages. The poses come from a
forward-kinematics function: kinedec-sim-driver over the driver protocol (docs/DRIVER.md) in
the end-to-end check, a planar two-link arm for the small fixtures.
"""

import json
import math
import subprocess

import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

TYPESTORE = get_typestore(Stores.ROS2_HUMBLE)
JointState = TYPESTORE.types["sensor_msgs/msg/JointState"]
PoseStamped = TYPESTORE.types["geometry_msgs/msg/PoseStamped"]
PointStamped = TYPESTORE.types["geometry_msgs/msg/PointStamped"]
TFMessage = TYPESTORE.types["tf2_msgs/msg/TFMessage"]
TransformStamped = TYPESTORE.types["geometry_msgs/msg/TransformStamped"]
Transform = TYPESTORE.types["geometry_msgs/msg/Transform"]
Vector3 = TYPESTORE.types["geometry_msgs/msg/Vector3"]
Header = TYPESTORE.types["std_msgs/msg/Header"]
Time = TYPESTORE.types["builtin_interfaces/msg/Time"]
Pose = TYPESTORE.types["geometry_msgs/msg/Pose"]
Point = TYPESTORE.types["geometry_msgs/msg/Point"]
Quaternion = TYPESTORE.types["geometry_msgs/msg/Quaternion"]


class SimDriver:
    """kinedec-sim-driver as a forward-kinematics function (one movement per call)."""

    def __init__(self, argv):
        self.proc = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        self.hello = json.loads(self.proc.stdout.readline())
        self.next_id = 0

    def fk(self, q):
        self.proc.stdin.write(json.dumps({"id": self.next_id, "move": list(map(float, q))}) + "\n")
        self.proc.stdin.flush()
        answer = json.loads(self.proc.stdout.readline())
        self.next_id += 1
        if "pose" not in answer:
            raise RuntimeError(f"sim driver: {answer}")
        return np.array(answer["pose"])

    def close(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def planar_fk(q, l1=0.7, l2=0.5):
    """A planar two-link arm in the x-y plane, its tool 0.1 m above the plane."""
    a, b = q[0], q[0] + q[1]
    pose = np.eye(4)
    pose[:2, :2] = [[math.cos(b), -math.sin(b)], [math.sin(b), math.cos(b)]]
    pose[:3, 3] = [l1 * math.cos(a) + l2 * math.cos(b), l1 * math.sin(a) + l2 * math.sin(b), 0.1]
    return pose


def min_jerk(s):
    return s * s * s * (10 - 15 * s + 6 * s * s)


def campaign(movements, start, *, move_time, dwell, joint_rate, tracker_rate, t0=100.0):
    """The joint trajectory through `movements`: (joint times, joint values) and the tracker
    times, both on the joints' clock, plus the dwell intervals [(start, end, movement)]."""
    q = np.asarray(start, dtype=float)
    segments = []
    t = t0
    # A first dwell at the start pose, then a move and a dwell per movement.
    segments.append((t, t + dwell, q, q))
    t += dwell
    for target in movements:
        target = np.asarray(target, dtype=float)
        segments.append((t, t + move_time, q, target))
        t += move_time
        segments.append((t, t + dwell, target, target))
        t += dwell
        q = target
    end = t

    def at(time):
        for a, b, q0, q1 in segments:
            if time <= b:
                s = min(max((time - a) / (b - a), 0.0), 1.0)
                return q0 + (q1 - q0) * min_jerk(s)
        return segments[-1][3]

    joint_times = np.arange(t0, end, 1.0 / joint_rate)
    tracker_times = np.arange(t0 + 0.5 / tracker_rate, end, 1.0 / tracker_rate)
    return joint_times, at, tracker_times, end


def stamp(t):
    sec = int(math.floor(t))
    return Time(sec=sec, nanosec=int(round((t - sec) * 1e9)) % 1_000_000_000)


def rotation_quaternion(r):
    """(x, y, z, w) of a rotation matrix."""
    w = math.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return x, y, z, w


def noisy(pose, rng, sigma_pos, sigma_rot):
    """The pose with Gaussian position noise and a random small rotation."""
    w = rng.normal(0.0, sigma_rot, 3)
    angle = np.linalg.norm(w)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    if angle > 0:
        r = np.eye(3) + math.sin(angle) / angle * k + (1 - math.cos(angle)) / angle**2 * k @ k
    else:
        r = np.eye(3)
    out = pose.copy()
    out[:3, :3] = pose[:3, :3] @ r
    out[:3, 3] = pose[:3, 3] + rng.normal(0.0, sigma_pos, 3)
    return out


def write_bag(
    path,
    *,
    joint_names,
    extra_joints,
    joint_times,
    joints_at,
    tracker_times,
    fk,
    rng,
    pose_topic="/tracker/pose",
    point=False,
    tf_frames=None,
    encoder_sigma=1e-6,
    sigma_pos=5e-5,
    sigma_rot=5e-5,
    drop=0.02,
    tracker_clock=0.0,
    zstd=False,
    little_endian=True,
    blackout=None,
):
    """Writes the campaign to the rosbag2 directory `path`. Joint states name the robot's
    joints in reverse order plus `extra_joints` (a gripper, held at 0); the tracker's stamps
    are on its own clock, `tracker_clock` seconds ahead of the joints'; the tracker sees no
    marker during `blackout` (a time interval) if given."""
    names = list(reversed(joint_names)) + list(extra_joints)
    writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
    if zstd:
        writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
    writer.open()
    serialize = lambda msg, kind: TYPESTORE.serialize_cdr(msg, kind, little_endian=little_endian)
    js = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=TYPESTORE)
    if tf_frames:
        tracker = writer.add_connection("/tf", TFMessage.__msgtype__, typestore=TYPESTORE)
        static = writer.add_connection("/tf_static", TFMessage.__msgtype__, typestore=TYPESTORE)
    elif point:
        tracker = writer.add_connection(pose_topic, PointStamped.__msgtype__, typestore=TYPESTORE)
    else:
        tracker = writer.add_connection(pose_topic, PoseStamped.__msgtype__, typestore=TYPESTORE)
    events = [(t, 0) for t in joint_times] + [(t, 1) for t in tracker_times]
    events.sort()
    if tf_frames:
        # The tracker's world in the robot's base frame: a fixed offset on /tf_static.
        world, body = tf_frames
        ident = Transform(translation=Vector3(x=0.0, y=0.0, z=0.0), rotation=Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))
        msg = TFMessage(transforms=[TransformStamped(header=Header(stamp=stamp(events[0][0]), frame_id="base"), child_frame_id=world, transform=ident)])
        writer.write(static, int(events[0][0] * 1e9), serialize(msg, TFMessage.__msgtype__))
    for t, kind in events:
        log = int(round(t * 1e9))
        if kind == 0:
            q = joints_at(t) + rng.normal(0.0, encoder_sigma, len(joint_names))
            position = list(reversed(q.tolist())) + [0.0] * len(extra_joints)
            msg = JointState(
                header=Header(stamp=stamp(t), frame_id=""),
                name=names,
                position=np.array(position),
                velocity=np.array([], dtype=float),
                effort=np.array([], dtype=float),
            )
            writer.write(js, log, serialize(msg, JointState.__msgtype__))
            continue
        if rng.random() < drop or (blackout and blackout[0] <= t <= blackout[1]):
            continue
        pose = noisy(fk(joints_at(t)), rng, sigma_pos, sigma_rot)
        header = Header(stamp=stamp(t + tracker_clock), frame_id="world")
        p = Point(x=pose[0, 3], y=pose[1, 3], z=pose[2, 3])
        if point:
            msg = PointStamped(header=header, point=p)
            writer.write(tracker, log, serialize(msg, PointStamped.__msgtype__))
            continue
        x, y, z, w = rotation_quaternion(pose[:3, :3])
        quat = Quaternion(x=x, y=y, z=z, w=w)
        if tf_frames:
            world, body = tf_frames
            tf = TransformStamped(
                header=Header(stamp=stamp(t + tracker_clock), frame_id=world),
                child_frame_id=body,
                transform=Transform(translation=Vector3(x=p.x, y=p.y, z=p.z), rotation=quat),
            )
            writer.write(tracker, log, serialize(TFMessage(transforms=[tf]), TFMessage.__msgtype__))
        else:
            msg = PoseStamped(header=header, pose=Pose(position=p, orientation=quat))
            writer.write(tracker, log, serialize(msg, PoseStamped.__msgtype__))
    writer.close()
