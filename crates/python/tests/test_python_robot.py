"""Learning through a pure-Python robot object: the same model as through the equivalent
kinedec.Robot with the same seed; its exceptions propagate unchanged; its answers are checked."""

import numpy as np
import pytest

import kinedec
from conftest import RANGES, ObjectRobot


@pytest.mark.parametrize(
    "options",
    [
        dict(learner="psom-trig", ranges=RANGES, chains=2),
        dict(learner="psom", nodes=3, ranges=RANGES, blocks=[2, 4]),
        dict(learner="psom-chebyshev", nodes=[3, 3, 3, 2, 2, 2], ranges=RANGES, chains=3),
        dict(learner="psom", nodes=3, ranges=RANGES, samples=40, per_sample_prefix=True),
        dict(learner="gmm:4", nodes=3, ranges=RANGES, chains=3),
        dict(learner="psom-trig", ranges=RANGES, alternative=True, reference=[0.1] * 6),
    ],
)
def test_object_robot_learns_the_same_model(ur5e, object_robot, options):
    direct = kinedec.learn(ur5e, seed=7, **options)
    through = kinedec.learn(object_robot, seed=7, **options)
    assert through.to_json() == direct.to_json()  # byte-identical model files
    assert through.samples == direct.samples == len(object_robot.moves)
    q = np.random.default_rng(0).uniform(-1, 1, (50, 6))
    np.testing.assert_allclose(through.predict(q), direct.predict(q), rtol=0, atol=1e-12)


def test_object_robot_evaluates_and_adapts_like_the_robot(ur5e, object_robot):
    model = kinedec.learn(ur5e, learner="psom", nodes=3, ranges=RANGES, seed=1)
    by_fk = kinedec.evaluate(model, ur5e, n=200, seed=3)
    by_moving = kinedec.evaluate(model, object_robot, n=200, seed=3)
    assert len(object_robot.moves) == 200
    for key, value in by_fk.items():
        assert by_moving[key] == pytest.approx(value, rel=1e-12, abs=1e-12), key
    a = kinedec.Model.from_json(model.to_json())
    b = kinedec.Model.from_json(model.to_json())
    curve_a = a.adapt(ur5e, 30, seed=4)
    curve_b = b.adapt(ObjectRobot(ur5e), 30, seed=4)
    np.testing.assert_array_equal(curve_a["position_errors_mm"], curve_b["position_errors_mm"])
    assert a.to_json() == b.to_json()


class Boom(Exception):
    pass


class FailingRobot(ObjectRobot):
    def __init__(self, robot, after, error):
        super().__init__(robot)
        self.after, self.error = after, error

    def move_and_observe(self, q):
        if len(self.moves) >= self.after:
            raise self.error
        return super().move_and_observe(q)


@pytest.mark.parametrize("error", [Boom("arm e-stopped"), KeyboardInterrupt(), OSError(5, "link down")])
def test_exceptions_propagate_unchanged(ur5e, error):
    robot = FailingRobot(ur5e, 10, error)
    with pytest.raises(type(error)) as caught:
        kinedec.learn(robot, learner="psom-trig", ranges=RANGES)
    assert caught.value is error  # the very object raised, not a copy or a wrapper
    assert len(robot.moves) == 10
    model = kinedec.learn(ur5e, learner="psom-trig", ranges=RANGES)
    with pytest.raises(type(error)) as caught:
        kinedec.evaluate(model, FailingRobot(ur5e, 3, error), n=10)
    assert caught.value is error
    with pytest.raises(type(error)) as caught:
        model.adapt(FailingRobot(ur5e, 2, error), 10)
    assert caught.value is error


class BadAnswers(ObjectRobot):
    def __init__(self, robot, answer):
        super().__init__(robot)
        self.answer = answer

    def move_and_observe(self, q):
        return self.answer


@pytest.mark.parametrize(
    "answer, error, message",
    [
        (np.eye(3), ValueError, r"shape \[3, 3\]"),
        (np.full((4, 4), np.nan), ValueError, "NaN"),
        (2 * np.eye(4), ValueError, "bottom row"),
        (np.diag([2.0, 1.0, 1.0, 1.0]), ValueError, "rotation"),
        ("pose", ValueError, "not an array of numbers"),
        (None, TypeError, "None"),
    ],
)
def test_bad_observations_are_refused(ur5e, answer, error, message):
    with pytest.raises(error, match=message):
        kinedec.learn(BadAnswers(ur5e, answer), learner="psom-trig", ranges=RANGES)


def test_robot_objects_are_checked(ur5e):
    class NoMove:
        dof = 6
        limits = RANGES

    with pytest.raises(TypeError, match="move_and_observe"):
        kinedec.learn(NoMove())

    class WrongLimits(ObjectRobot):
        pass

    wrong = WrongLimits(ur5e)
    wrong.limits = RANGES[:5]
    with pytest.raises(ValueError, match="robot.limits has 5 rows for a robot of dof 6"):
        kinedec.learn(wrong)
    zero = ObjectRobot(ur5e)
    zero.dof = 0
    with pytest.raises(ValueError, match="dof must be at least 1"):
        kinedec.learn(zero)
    with pytest.raises(ValueError, match="noise is for simulated robots"):
        kinedec.learn(ObjectRobot(ur5e), ranges=RANGES, noise=(0.001, 0.001))


def test_rotary_attribute_chooses_psom_trig_axes(ur5e):
    robot = ObjectRobot(ur5e)
    robot.rotary = [True, True, True, True, True, False]
    model = kinedec.learn(robot, learner="psom-trig", ranges=RANGES, chains=1)
    assert model.samples == 3**5 * 2  # a prismatic-treated joint gets 2 linear nodes
