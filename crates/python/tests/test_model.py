"""Model: prediction, Jacobian, IK, online adaptation, files; plan and learning from
observations."""

import json

import numpy as np
import pytest

import kinedec
from conftest import RANGES, ROBOTS


@pytest.fixture(scope="module")
def exact(ur5e):
    return kinedec.learn(ur5e, learner="psom-trig", ranges=RANGES, chains=3, seed=0)


def test_exact_model_predicts_the_robot(ur5e, exact):
    assert exact.blocks == [2, 2, 2] and exact.dof == 6
    assert exact.samples == 25  # the README's "samples": 25 for --chains 3
    np.testing.assert_array_equal(exact.ranges, RANGES)
    q = np.random.default_rng(8).uniform(-1, 1, (300, 6))
    predicted = exact.predict(q)
    assert predicted.shape == (300, 4, 4) and predicted.dtype == np.float64
    np.testing.assert_allclose(predicted, ur5e.fk(q), rtol=0, atol=1e-11)
    assert exact.predict(q[0]).shape == (4, 4)
    stats = kinedec.evaluate(exact, ur5e)
    assert stats["count"] == 1000
    assert stats["position_max_mm"] < 1e-8 and stats["orientation_max_deg"] < 1e-8
    assert set(stats) == {
        "count", "position_mean_mm", "position_std_mm", "position_q95_mm", "position_max_mm",
        "orientation_mean_deg", "orientation_q95_deg", "orientation_max_deg",
    }


def test_model_jacobian_is_the_robots(ur5e, exact):
    q = np.array([0.2, -0.5, 0.8, 0.1, -0.3, 0.6])
    jac = exact.jacobian(q)
    assert jac.shape == (6, 6)
    np.testing.assert_allclose(jac, ur5e.jacobian(q), atol=1e-9)


def test_ik_reaches_a_target(ur5e, exact):
    goal = np.array([0.4, -0.6, 0.9, -0.2, 0.5, 0.3])
    target = ur5e.fk(goal)
    q, result = exact.ik(target)
    assert q.shape == (6,) and result.converged
    assert result.position_residual < 1e-6 and result.orientation_residual < 1e-5
    assert result.iterations >= 1 and result.starts >= 1
    reached = ur5e.fk(q)
    assert np.linalg.norm(reached[:3, 3] - target[:3, 3]) < 1e-6
    q2, r2 = exact.ik(target, q0=goal + 0.01, position_only=True, starts=1)
    assert r2.converged and np.linalg.norm(ur5e.fk(q2)[:3, 3] - target[:3, 3]) < 1e-6
    assert "IkResult(converged=True" in repr(result)


def test_adapt_learns_a_longer_tool():
    arm = json.loads((ROBOTS / "ur5e.json").read_text())
    robot = kinedec.Robot.from_dh(arm)
    arm["tool"] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.1], [0, 0, 0, 1]]
    longer = kinedec.Robot.from_dh(arm)
    limits = np.clip(robot.limits, -1, 1)
    model = kinedec.learn(robot, learner="psom-trig", ranges=limits, seed=0)
    before = kinedec.evaluate(model, longer, n=300)["position_mean_mm"]
    samples_before = model.samples
    curve = model.adapt(longer, 300, only=[2], rates=[0.5], seed=2)
    after = kinedec.evaluate(model, longer, n=300)["position_mean_mm"]
    assert curve["samples"] == 300 and curve["position_errors_mm"].shape == (300,)
    assert curve["orientation_errors_deg"].shape == (300,) and curve["skipped"] == []
    assert model.samples == samples_before + 300
    assert before > 50.0 and after < 0.1 * before
    assert curve["position_errors_mm"][-30:].mean() < 0.2 * curve["position_errors_mm"][:30].mean()


def test_save_and_load_round_trip(tmp_path, exact):
    path = tmp_path / "model.json"
    exact.save(path)
    back = kinedec.Model.load(path)
    assert back.to_json() == exact.to_json() == path.read_text()
    assert back.samples == exact.samples and back.blocks == exact.blocks
    exact.save(str(path))  # str paths too, replacing the file atomically
    assert kinedec.Model.load(str(path)).to_json() == exact.to_json()
    with pytest.raises(ValueError, match="cannot write the model"):
        exact.save(tmp_path / "no-dir" / "model.json")


def test_plan_then_learn_from_observations_equals_learning(ur5e):
    options = dict(learner="psom", nodes=3, chains=2, seed=5)
    movements = kinedec.plan(6, RANGES, **options)
    assert movements.shape[1] == 6 and movements.dtype == np.float64
    direct = kinedec.learn(ur5e, ranges=RANGES, **options)
    assert movements.shape[0] == direct.samples
    poses = ur5e.fk(movements)
    order = np.random.default_rng(0).permutation(len(movements))  # any row order
    learned = kinedec.learn_from_observations(movements[order], poses[order], RANGES, **options)
    assert learned.to_json() == direct.to_json()


def test_plan_marks_prismatic_joints():
    plan = kinedec.plan(2, [[-1, 1], [0, 0.1]], learner="psom-trig", chains=1, rotary=[True, False])
    assert plan.shape == (3 * 2, 2)
