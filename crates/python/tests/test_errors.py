"""Bad input raises ValueError (TypeError for wrong types) with the Rust error's message, and
never crashes the interpreter."""

import numpy as np
import pytest

import kinedec
from conftest import RANGES, UR5E


@pytest.fixture(scope="module")
def model(ur5e):
    return kinedec.learn(ur5e, learner="psom-trig", ranges=RANGES, seed=0)


@pytest.mark.parametrize(
    "q, message",
    [
        (np.zeros(5), r"shape \[5\]; expected \(6,\) or \(N, 6\)"),
        (np.zeros((2, 7)), r"shape \[2, 7\]"),
        (np.zeros((2, 3, 6)), r"shape \[2, 3, 6\]"),
        (np.zeros(0), r"shape \[0\]"),
        (np.float64(1.0), r"shape \[1\]"),
        ([0, 0, np.nan, 0, 0, 0], r"entry \[2\] is NaN"),
        (np.array([[0.0] * 6, [0, 0, 0, 0, np.inf, 0]]), r"entry \[1, 4\] is inf"),
        (["a"] * 6, r"not an array of numbers"),
        ([[0.0] * 6, [0.0] * 5], r"not an array of numbers"),
    ],
)
def test_fk_refuses_bad_joint_arrays(ur5e, q, message):
    with pytest.raises(ValueError, match=message):
        ur5e.fk(q)


def test_wrong_types_raise_type_error(ur5e, model):
    with pytest.raises(TypeError):
        ur5e.fk(None)
    with pytest.raises(TypeError):
        ur5e.fk({"q": 1})
    with pytest.raises(TypeError):
        kinedec.Robot.from_dh(42)
    with pytest.raises(TypeError):
        kinedec.learn(object())
    with pytest.raises(TypeError):
        kinedec.learn(ur5e, nodes="five")
    with pytest.raises(TypeError):
        model.predict(object())


def test_bad_files_and_names(tmp_path):
    with pytest.raises(ValueError, match="nope.urdf"):
        kinedec.Robot.from_urdf(tmp_path / "nope.urdf")
    with pytest.raises(ValueError, match="choose a tip link"):
        kinedec.Robot.from_urdf(UR5E)
    with pytest.raises(ValueError, match="no-such-link"):
        kinedec.Robot.from_urdf(UR5E, tip="no-such-link")
    with pytest.raises(ValueError):
        kinedec.Robot.preset("no-such-robot")
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "x", "convention": "standard", "joints": []}')
    with pytest.raises(ValueError, match="bad.json"):
        kinedec.Robot.from_dh(bad)
    with pytest.raises(ValueError):
        kinedec.Robot.from_dh({"name": "x", "joints": "many"})
    garbage = tmp_path / "model.json"
    garbage.write_text("{not json")
    with pytest.raises(ValueError, match="model.json"):
        kinedec.Model.load(garbage)
    with pytest.raises(ValueError):
        kinedec.Model.load(tmp_path / "missing.json")
    with pytest.raises(ValueError):
        kinedec.Model.from_json('{"format": "kinedec-decomposed", "version": 99}')


def test_learning_options_are_checked(ur5e):
    with pytest.raises(ValueError, match=r'learner: unknown "foo"'):
        kinedec.learn(ur5e, learner="foo", ranges=RANGES)
    with pytest.raises(ValueError, match="only gmm takes a component count"):
        kinedec.learn(ur5e, learner="psom:3", ranges=RANGES)
    with pytest.raises(ValueError, match="nodes: joint 3 has 1 node"):
        kinedec.learn(ur5e, nodes=[3, 3, 1, 3, 3, 3], ranges=RANGES)
    with pytest.raises(ValueError, match="nodes: 2 entries for a robot with 6 joints"):
        kinedec.learn(ur5e, nodes=[3, 3], ranges=RANGES)
    with pytest.raises(ValueError, match="psom-trig needs an odd node count.*joint 1 has 4"):
        kinedec.learn(ur5e, learner="psom-trig", nodes=4, ranges=RANGES)
    with pytest.raises(ValueError, match="gmm_samples is for gmm learners; use samples"):
        kinedec.learn(ur5e, gmm_samples=10, ranges=RANGES)
    with pytest.raises(ValueError, match="samples 10: block 1 has 27 nodes"):
        kinedec.learn(ur5e, learner="psom-trig", samples=10, ranges=RANGES)
    with pytest.raises(ValueError, match="blocks"):
        kinedec.learn(ur5e, blocks=[2, 2], ranges=RANGES)
    with pytest.raises(ValueError, match="cannot split 6 joints into 7 blocks"):
        kinedec.learn(ur5e, chains=7, ranges=RANGES)
    with pytest.raises(ValueError, match="ranges: 2 rows"):
        kinedec.learn(ur5e, ranges=[[-1, 1], [-1, 1]])
    with pytest.raises(ValueError, match="not an interval"):
        kinedec.learn(ur5e, ranges=[[1, -1]] * 6)
    with pytest.raises(ValueError, match="narrower than 2π"):
        kinedec.learn(ur5e, learner="psom-trig")  # the UR5e's own limits are ±2π
    with pytest.raises(ValueError, match="projection"):
        kinedec.learn(ur5e, ranges=RANGES, projection="euler")
    with pytest.raises(ValueError, match="max_memory must be at least 1 byte"):
        kinedec.learn(ur5e, ranges=RANGES, max_memory=0)
    with pytest.raises(ValueError, match="bytes"):
        kinedec.learn(ur5e, ranges=RANGES, nodes=30, chains=1, max_memory=1 << 20)
    with pytest.raises(ValueError, match="reference"):
        kinedec.learn(ur5e, ranges=RANGES, reference=[5.0] * 6)  # outside the ranges
    with pytest.raises(ValueError, match="reference: entry"):
        kinedec.learn(ur5e, ranges=RANGES, reference=[np.nan] * 6)
    with pytest.raises(ValueError):
        kinedec.learn(ur5e, ranges=RANGES, noise=(-1.0, 0.0))
    with pytest.raises(OverflowError):
        kinedec.learn(ur5e, ranges=RANGES, seed=-1)


def test_model_inputs_are_checked(model, ur5e):
    with pytest.raises(ValueError, match=r"shape \[5\]"):
        model.predict(np.zeros(5))
    with pytest.raises(ValueError, match="NaN"):
        model.jacobian([np.nan] * 6)
    with pytest.raises(ValueError, match=r"expected \(4, 4\)"):
        model.ik(np.eye(3))
    with pytest.raises(ValueError, match="bottom row"):
        model.ik(np.ones((4, 4)))
    with pytest.raises(ValueError, match="rotation"):
        bad = np.eye(4)
        bad[0, 0] = 2.0
        model.ik(bad)
    with pytest.raises(ValueError, match="initial guess"):
        model.ik(np.eye(4), q0=[3.0] * 6)  # outside the model's ranges
    with pytest.raises(ValueError, match="starts must be at least 1"):
        model.ik(np.eye(4), starts=0)
    with pytest.raises(ValueError, match="n must be at least 1"):
        kinedec.evaluate(model, ur5e, n=0)
    with pytest.raises(ValueError, match="bytes"):
        kinedec.evaluate(model, ur5e, n=10**12)
    with pytest.raises(ValueError, match="the model has 6 joints but the robot has 7"):
        kinedec.evaluate(model, kinedec.Robot.preset("panda"))
    with pytest.raises(ValueError, match="block 3 does not exist"):
        model.adapt(ur5e, 5, only=[3])
    with pytest.raises(ValueError, match="rates"):
        model.adapt(ur5e, 5, rates=[0.9, 0.9])


def test_huge_batches_are_refused_before_allocating(ur5e):
    # a broadcast view claims 2^41 rows without holding them; it must be refused, not allocated
    q = np.broadcast_to(np.zeros(6), (1 << 41, 6))
    with pytest.raises((ValueError, MemoryError)):
        ur5e.fk(q)


def test_plan_and_observation_inputs_are_checked():
    with pytest.raises(ValueError, match="dof must be at least 1"):
        kinedec.plan(0, np.zeros((0, 2)))
    with pytest.raises(ValueError, match="ranges: 1 rows for 2 joints"):
        kinedec.plan(2, [[-1, 1]])
    with pytest.raises(ValueError, match="q has 2 rows but poses has 1"):
        kinedec.learn_from_observations(np.zeros((2, 2)), np.eye(4)[None], [[-1, 1]] * 2)
    with pytest.raises(ValueError, match="planned movements have no observation"):
        kinedec.learn_from_observations(
            np.zeros((1, 2)), np.eye(4)[None], [[-1, 1]] * 2, learner="psom-trig"
        )


def test_overflowing_poses_and_joint_values_are_refused(ur5e):
    slide = {"type": "prismatic", "a": 0.0, "alpha": 0.0, "theta": 0.0, "limits": [-1.0, 1.0]}
    two_slides = kinedec.Robot.from_dh({"name": "slides", "convention": "standard", "joints": [slide, slide]})
    np.testing.assert_allclose(two_slides.fk([0.25, 0.5])[2, 3], 0.75)
    q = np.zeros((5000, 2))
    q[4321] = [1.7e308, 1.7e308]  # finite joints whose pose overflows
    with pytest.raises(ValueError, match="the pose of configuration 4321 is not finite"):
        two_slides.fk(q)
    with pytest.raises(ValueError, match="ranges: -1e300 is not a joint value"):
        kinedec.learn(ur5e, ranges=[[-1e300, 1e300]] * 6)
    with pytest.raises(ValueError, match="reference: 2e9 is not a joint value"):
        kinedec.learn(ur5e, ranges=RANGES, reference=[2e9] * 6)
