"""Shared fixtures of the kinedec Python tests: the repository's paths, the `kinedec` command
line (from KINEDEC_CLI; the tests that need it fail, never skip, without it) and a Python robot
object equivalent to a kinedec.Robot."""

import os
import pathlib
import subprocess

import numpy as np
import pytest

import kinedec

REPO = pathlib.Path(__file__).resolve().parents[3]
ROBOTS = REPO / "robots"
UR5E = ROBOTS / "ur5e.urdf"
# The joint ranges of the README's URDF walk: psom-trig needs ranges narrower than 2π.
RANGES = np.array([[-1.0, 1.0]] * 6)


@pytest.fixture(scope="session")
def cli():
    """Runs the `kinedec` binary named by KINEDEC_CLI: cli(*args) -> stdout text."""
    path = os.environ.get("KINEDEC_CLI")
    if not path:
        pytest.fail("KINEDEC_CLI is not set: point it at the kinedec binary (cargo build -p kinedec-cli)")
    if not os.access(path, os.X_OK):
        pytest.fail("KINEDEC_CLI=%s is not an executable file" % path)

    def run(*args, check=True):
        done = subprocess.run(
            [path, *map(str, args)], capture_output=True, text=True, timeout=600
        )
        if check and done.returncode != 0:
            raise AssertionError("kinedec %s failed: %s" % (" ".join(map(str, args)), done.stderr))
        return done

    return run


@pytest.fixture(scope="session")
def ur5e():
    return kinedec.Robot.from_urdf(UR5E, base="base_link", tip="tool0")


class ObjectRobot:
    """A pure-Python robot: the true FK of a kinedec.Robot behind dof, limits and
    move_and_observe, with a movement log."""

    def __init__(self, robot):
        self._robot = robot
        self.dof = robot.dof
        self.limits = robot.limits
        self.moves = []

    def move_and_observe(self, q):
        assert isinstance(q, np.ndarray) and q.shape == (self.dof,) and q.dtype == np.float64
        self.moves.append(q.copy())
        return self._robot.fk(q).tolist()


@pytest.fixture
def object_robot(ur5e):
    return ObjectRobot(ur5e)
