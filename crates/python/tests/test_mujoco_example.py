"""examples/python/mujoco_arm.py learns the UR5e sagging in MuJoCo through a Python robot
object. mujoco is a test requirement (tests/requirements.txt): without it this fails."""

import re
import subprocess
import sys

from conftest import REPO


def test_mujoco_example_learns_the_sag(tmp_path):
    import mujoco  # noqa: F401  (a missing mujoco is a failure here, not a skip)

    done = subprocess.run(
        [sys.executable, str(REPO / "examples" / "python" / "mujoco_arm.py")],
        cwd=tmp_path, capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    means = dict(re.findall(r"^(nominal|learned).*? mean ([0-9.]+) mm", done.stdout, re.M))
    assert float(means["nominal"]) > 1.0, done.stdout  # the arm sags millimetres
    assert float(means["learned"]) < 0.5, done.stdout  # the learned model captures most of it
    assert "from 250 MuJoCo movements" in done.stdout
    assert (tmp_path / "ur5e-mujoco-python.json").exists()
