"""observations_from_bag: the settled samples of the ROS 2 bags of crates/bag/tests/fixtures
(written by rosbags, crates/bag/ros/make_fixtures.py): a planar two-link arm standing at three
movements, the tracker's noise 0.05 mm."""

import math
from pathlib import Path

import numpy as np
import pytest

import kinedec

FIXTURES = Path(__file__).resolve().parents[2] / "bag" / "tests" / "fixtures"
MOVEMENTS = np.array([[0.0, 0.0], [0.5, -0.25], [1.0, 0.75]])


def planar_fk(q):
    a, b = q[0], q[0] + q[1]
    return np.array([0.7 * math.cos(a) + 0.5 * math.cos(b), 0.7 * math.sin(a) + 0.5 * math.sin(b), 0.1])


def test_poses_and_joints_of_a_bag():
    q, poses, report = kinedec.observations_from_bag(FIXTURES / "planar-zstd", ["shoulder", "elbow"])
    assert q.shape == (3, 2) and poses.shape == (3, 4, 4)
    np.testing.assert_array_equal(q, MOVEMENTS)
    for pose, m in zip(poses, MOVEMENTS):
        # 5 sigma of a mean of at least 10 messages of 0.05 mm noise.
        assert np.linalg.norm(pose[:3, 3] - planar_fk(m)) < 8e-5
    assert report["samples"] == 3 and report["tracker"] == "/tracker/pose"
    assert report["rejected_too_short"] == 0


def test_positions_only_and_plan_snapping():
    plan = MOVEMENTS + 4e-4
    q, points, report = kinedec.observations_from_bag(
        FIXTURES / "planar-point", ["shoulder", "elbow"], plan=plan
    )
    assert report["positions_only"] and points.shape == (3, 3)
    np.testing.assert_array_equal(q, plan)


def test_bad_bags_raise_value_error():
    with pytest.raises(ValueError, match=r"lack the robot's joint\(s\) \[\"wrist\"\]"):
        kinedec.observations_from_bag(FIXTURES / "planar-zstd", ["shoulder", "wrist"])
    with pytest.raises(ValueError, match="do not overlap"):
        kinedec.observations_from_bag(FIXTURES / "planar-offset", ["shoulder", "elbow"])
