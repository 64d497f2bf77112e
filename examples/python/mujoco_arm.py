#!/usr/bin/env python3
"""Learn an arm simulated in MuJoCo from Python: kinedec.learn moves a Python robot object
whose move_and_observe steps the physics, with no driver process in between.

The arm is examples/drivers/mujoco_arm.py's (imported from there, not copied): the serial chain
of a URDF file of robots/ as a MuJoCo model with gravity, a 1 kg payload and position servos of
finite stiffness, so it sags a few millimetres below where the URDF's forward kinematics puts
it. The script learns it with the exact trigonometric PSOM (5 nodes per joint, 2 blocks), learns
the URDF's nominal kinematics the same way (3 nodes suffice, no physics), and scores both against
the poses MuJoCo reports for the same random movements: the learned model should capture most
of the sag, the nominal one cannot.

    python3 -m venv .venv && .venv/bin/pip install -r examples/drivers/requirements.txt
    .venv/bin/pip install ./crates/python
    .venv/bin/python examples/python/mujoco_arm.py [--urdf robots/ur5e.urdf --tip tool0]

Needs the mujoco and numpy packages (versions in examples/drivers/requirements.txt); without
mujoco it says so and exits with status 3.
"""

import argparse
import pathlib
import sys
import time

import numpy as np

import kinedec

REPO = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(REPO / "examples" / "drivers"))
try:
    import mujoco_arm  # the driver's model builder; exits 3 itself when mujoco is missing
except SystemExit:
    raise
except ImportError as e:
    sys.exit("mujoco_arm.py: %s (pip install -r examples/drivers/requirements.txt)" % e)

# The joint ranges of the README's MuJoCo walk: the UR5e reaching forward above the table.
UR5E_RANGES = [[-1.5, 1.5], [-2.5, -0.6], [0.6, 2.5], [-2.5, -0.6], [-2.5, -0.6], [-1.5, 1.5]]


class MujocoRobot:
    """A kinedec robot object over mujoco_arm.MujocoArm: dof, limits, move_and_observe."""

    def __init__(self, urdf, base, tip, ranges):
        arm = mujoco_arm.Arm(urdf, base, tip)
        self.sim = mujoco_arm.MujocoArm(
            arm, compliance=0.02, gravity=9.81, payload=1.0, settle_speed=1e-7, max_time=20.0
        )
        self.dof = len(arm.arm_joints)
        self.limits = np.array(ranges, dtype=float)
        self.moves = 0

    def move_and_observe(self, q):
        self.moves += 1
        return np.array(self.sim.move_and_observe(q))


def main(argv):
    parser = argparse.ArgumentParser(description="learn a MuJoCo arm from Python with kinedec")
    parser.add_argument("--urdf", default=str(REPO / "robots" / "ur5e.urdf"))
    parser.add_argument("--base", default=None)
    parser.add_argument("--tip", default="tool0")
    parser.add_argument("--nodes", type=int, default=5)
    parser.add_argument("--test", type=int, default=300)
    args = parser.parse_args(argv[1:])

    robot = MujocoRobot(args.urdf, args.base, args.tip, UR5E_RANGES)
    nominal_arm = kinedec.Robot.from_urdf(args.urdf, base=args.base, tip=args.tip)
    start = time.perf_counter()
    learned = kinedec.learn(
        robot, learner="psom-trig", nodes=args.nodes, ranges=UR5E_RANGES, seed=0
    )
    took = time.perf_counter() - start
    nominal = kinedec.learn(nominal_arm, learner="psom-trig", nodes=3, ranges=UR5E_RANGES)
    print("learned the sagging arm from %d MuJoCo movements in %.1f s (blocks %s)"
          % (learned.samples, took, learned.blocks))
    results = {}
    for name, model in [("nominal (the URDF's FK)", nominal), ("learned in MuJoCo", learned)]:
        stats = kinedec.evaluate(model, robot, n=args.test, seed=7)
        results[name] = stats
        print("%-24s mean %.3f mm, 95 %% %.2f mm, max %.2f mm, mean %.3f deg" % (
            name, stats["position_mean_mm"], stats["position_q95_mm"],
            stats["position_max_mm"], stats["orientation_mean_deg"]))
    nominal_mm = results["nominal (the URDF's FK)"]["position_mean_mm"]
    learned_mm = results["learned in MuJoCo"]["position_mean_mm"]
    print("the learned model removes %.0f %% of the sag's mean position error"
          % (100.0 * (1.0 - learned_mm / nominal_mm)))
    learned.save("ur5e-mujoco-python.json")
    return 0 if learned_mm < nominal_mm else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
