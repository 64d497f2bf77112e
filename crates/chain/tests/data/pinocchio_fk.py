#!/usr/bin/env python3
"""Reference poses for kinedec-chain's FK cross-check, computed by Pinocchio.

For every case (URDF file, base link, tip link) it draws seeded random joint vectors for the
joints on the chain (inside the limits; continuous joints in [-4, 4] rad, beyond +-pi),
sets every other joint of the model to its neutral value, and writes the pose of the tip
frame in the base frame (row-major 4x4) to pinocchio_fk.json beside this script.

    python3 -m venv /tmp/pin && /tmp/pin/bin/pip install pin
    /tmp/pin/bin/python crates/chain/tests/data/pinocchio_fk.py

Pinocchio is an independent URDF implementation (urdfdom parser, its own joint models and
spatial algebra): no code is shared with kinedec.
"""
import json
import os

import numpy as np
import pinocchio as pin

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", "..", ".."))
SAMPLES = 25
CASES = [
    ("robots/panda.urdf", "panda_link0", "panda_link8"),
    ("robots/panda.urdf", "panda_link0", "panda_hand_tcp"),
    ("robots/panda.urdf", "world", "panda_leftfinger"),
    ("robots/ur5e.urdf", "base_link", "tool0"),
    ("robots/ur5e.urdf", "base_link_inertia", "flange"),
    ("robots/iiwa14.urdf", "iiwa_link_0", "iiwa_link_ee"),
    ("robots/iiwa14.urdf", "iiwa_link_3", "iiwa_link_7"),
    ("robots/gen3.urdf", "base_link", "end_effector_link"),
    ("robots/stanford.urdf", "base", "flange"),
    ("crates/chain/tests/data/hostile.urdf", "arm_base", "tool"),
    ("crates/chain/tests/data/hostile.urdf", "base_footprint", "tool"),
    ("crates/chain/tests/data/hostile.urdf", "link_a", "link_e"),
    ("crates/chain/tests/data/hostile.urdf", "spacer_a", "camera_link"),
    ("crates/chain/tests/data/gantry.urdf", "frame", "nozzle"),
]


def chain_joints(model, base, tip):
    """Joint ids from base to tip (the tip frame's joint and its ancestors below base)."""
    base_joint = model.frames[model.getFrameId(base)].parentJoint
    ids = []
    j = model.frames[model.getFrameId(tip)].parentJoint
    while j != base_joint:
        if j == 0:
            raise ValueError(f"{tip} is not below {base}")
        ids.append(j)
        j = model.parents[j]
    return list(reversed(ids))


def main():
    rng = np.random.default_rng(20261216)
    cases = []
    for path, base, tip in CASES:
        model = pin.buildModelFromUrdf(os.path.join(ROOT, path))
        data = model.createData()
        ids = chain_joints(model, base, tip)
        samples = []
        for _ in range(SAMPLES):
            q = pin.neutral(model)
            values = []
            for jid in ids:
                jm = model.joints[jid]
                if jm.nq == 2:  # continuous: (cos, sin)
                    v = rng.uniform(-4.0, 4.0)
                    q[jm.idx_q], q[jm.idx_q + 1] = np.cos(v), np.sin(v)
                else:
                    lo = model.lowerPositionLimit[jm.idx_q]
                    hi = model.upperPositionLimit[jm.idx_q]
                    v = rng.uniform(lo, hi)
                    q[jm.idx_q] = v
                values.append(float(v))
            pin.forwardKinematics(model, data, q)
            pin.updateFramePlacements(model, data)
            base_t_tip = data.oMf[model.getFrameId(base)].inverse() * data.oMf[model.getFrameId(tip)]
            samples.append({"q": values, "pose": base_t_tip.homogeneous.tolist()})
        cases.append({
            "file": path,
            "base": base,
            "tip": tip,
            "joints": [model.names[j] for j in ids],
            "samples": samples,
        })
    out = {"generator": f"pinocchio {pin.__version__}", "cases": cases}
    with open(os.path.join(HERE, "pinocchio_fk.json"), "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
