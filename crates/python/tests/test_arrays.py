"""Shapes, dtypes and values of Robot: fk, jacobian, limits, names; the three constructors."""

import json

import numpy as np
import pytest

import kinedec
from conftest import ROBOTS, UR5E


def test_fk_shapes_and_dtypes(ur5e):
    pose = ur5e.fk(np.zeros(6))
    assert pose.shape == (4, 4) and pose.dtype == np.float64
    np.testing.assert_array_equal(pose[3], [0.0, 0.0, 0.0, 1.0])
    batch = ur5e.fk(np.zeros((5, 6)))
    assert batch.shape == (5, 4, 4) and batch.dtype == np.float64
    assert ur5e.fk(np.zeros((0, 6))).shape == (0, 4, 4)
    # lists, integers and strided or Fortran-ordered views are read as float64
    assert ur5e.fk([0, 0, 0, 0, 0, 0]).shape == (4, 4)
    q = np.random.default_rng(3).uniform(-1, 1, (40, 6))
    np.testing.assert_array_equal(ur5e.fk(np.asfortranarray(q)), ur5e.fk(q))
    np.testing.assert_array_equal(ur5e.fk(q[::2]), ur5e.fk(np.ascontiguousarray(q[::2])))


def test_batch_fk_equals_one_by_one(ur5e):
    # more than one parallel chunk (16384) so the chunking is exercised
    q = np.random.default_rng(1).uniform(-2, 2, (40000, 6))
    batch = ur5e.fk(q)
    for i in [0, 1, 16383, 16384, 39999]:
        np.testing.assert_allclose(batch[i], ur5e.fk(q[i]), rtol=0, atol=1e-15)
    rotation = batch[:, :3, :3]
    np.testing.assert_allclose(
        np.einsum("nij,nkj->nik", rotation, rotation), np.broadcast_to(np.eye(3), rotation.shape), atol=1e-12
    )


def test_jacobian_matches_finite_differences(ur5e):
    q = np.array([0.3, -0.7, 1.1, -0.4, 0.9, 0.2])
    jac = ur5e.jacobian(q)
    assert jac.shape == (6, 6) and jac.dtype == np.float64
    h = 1e-6
    for j in range(6):
        dq = np.zeros(6)
        dq[j] = h
        plus, minus = ur5e.fk(q + dq), ur5e.fk(q - dq)
        v = (plus[:3, 3] - minus[:3, 3]) / (2 * h)
        dr = (plus[:3, :3] - minus[:3, :3]) / (2 * h) @ ur5e.fk(q)[:3, :3].T
        omega = np.array([dr[2, 1], dr[0, 2], dr[1, 0]])
        np.testing.assert_allclose(jac[:3, j], omega, atol=1e-8)  # rows [ω; v]
        np.testing.assert_allclose(jac[3:, j], v, atol=1e-8)


def test_robot_properties(ur5e):
    assert ur5e.dof == 6
    assert ur5e.limits.shape == (6, 2)
    np.testing.assert_allclose(ur5e.limits, [[-2 * np.pi, 2 * np.pi]] * 6)
    assert ur5e.joint_names[0] == "shoulder_pan_joint" and len(ur5e.joint_names) == 6
    assert ur5e.rotary == [True] * 6
    assert "ur5e" in repr(ur5e)


def test_from_dh_file_dict_and_preset_agree():
    path = ROBOTS / "ur5e.json"
    from_file = kinedec.Robot.from_dh(path)
    from_str_path = kinedec.Robot.from_dh(str(path))
    from_dict = kinedec.Robot.from_dh(json.loads(path.read_text()))
    q = np.random.default_rng(2).uniform(-1, 1, (7, from_file.dof))
    np.testing.assert_array_equal(from_file.fk(q), from_dict.fk(q))
    np.testing.assert_array_equal(from_file.fk(q), from_str_path.fk(q))
    panda = kinedec.Robot.preset("panda")
    assert panda.dof == 7 and panda.joint_names == ["joint%d" % j for j in range(1, 8)]


def test_dh_and_urdf_of_the_ur5e_agree_where_their_frames_do(ur5e):
    # robots/ur5e.json is the DH form of the same arm; the published DH and URDF frames of the
    # UR5e differ by fixed transforms, so compare the distance the tool moves between poses.
    dh = kinedec.Robot.from_dh(ROBOTS / "ur5e.json")
    q = np.random.default_rng(5).uniform(-1, 1, (20, 6))
    a, b = dh.fk(q), ur5e.fk(q)
    da = np.linalg.norm(a[1:, :3, 3] - a[:-1, :3, 3], axis=1)
    db = np.linalg.norm(b[1:, :3, 3] - b[:-1, :3, 3], axis=1)
    np.testing.assert_allclose(da, db, atol=1e-9)


def test_fk_into_a_kept_buffer(ur5e):
    q = np.random.default_rng(4).uniform(-1, 1, (100, 6))
    out = np.empty((100, 4, 4))
    returned = ur5e.fk(q, out=out)
    assert returned is out
    np.testing.assert_array_equal(out, ur5e.fk(q))
    single = np.empty((4, 4))
    assert ur5e.fk(q[0], out=single) is single
    np.testing.assert_array_equal(single, ur5e.fk(q[0]))
    with pytest.raises(ValueError, match=r"out has shape \[99, 4, 4\]"):
        ur5e.fk(q, out=np.empty((99, 4, 4)))
    with pytest.raises(ValueError, match="C-contiguous"):
        ur5e.fk(q, out=np.empty((100, 4, 4), order="F"))
    with pytest.raises(TypeError, match="float64"):
        ur5e.fk(q, out=np.empty((100, 4, 4), dtype=np.float32))
    frozen = np.empty((100, 4, 4))
    frozen.flags.writeable = False
    with pytest.raises(ValueError, match="not writeable"):
        ur5e.fk(q, out=frozen)
    with pytest.raises(ValueError, match=r"entry \[3, 2\] is NaN"):
        bad = q.copy()
        bad[3, 2] = np.nan
        ur5e.fk(bad, out=out)
