"""End-to-end check of kinedec's ROS 2 bag input against the ROS 2 Python tooling (rosbags).

    python crates/bag/ros/campaign.py KINEDEC KINEDEC_SIM_DRIVER OUT_DIR

1. A simulated UR5e (kinedec-sim-driver on robots/ur5e.urdf) steps through the movements of
   `kinedec plan`: minimum-jerk moves of 0.6 s, a 1 s dwell at each movement, joint states at
   250 Hz with 2 µrad encoder noise and a gripper joint, the tracker at 120 Hz on a clock
   0.25 s ahead with 0.05 mm / 0.05 mrad noise and 2 % of its messages dropped. rosbags writes
   it as a rosbag2 directory with zstd chunks.
2. kinedec learns from the bag (`--observations BAG --urdf`, clock offset -0.25 s) and from the
   driver directly, the same plan and options; both models are evaluated against the true arm.
   The bag's model must be as good as the driver's within TOLERANCE_MM (mean position error).
3. `kinedec learn --driver ... --record-mcap FILE` writes the run as MCAP; rosbags reads it back
   and finds every movement's joint state and pose.
4. Bad bags: truncated, a corrupted chunk, a missing topic, joint names that do not match, no
   settled interval, clocks that do not overlap: each exit status 2 with one line on stderr.

Prints the numbers docs/DRIVER.md quotes.
"""

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from rosbags.rosbag2.storage_mcap import McapReader

sys.path.insert(0, str(Path(__file__).parent))
import simbag  # noqa: E402

# The bag's model may be worse than the driver's by at most this (mean position error, mm):
# the tracker's 0.05 mm noise averaged over about 100 messages per sample, propagated through
# the learned blocks, measured at about 0.01 mm (docs/DRIVER.md).
TOLERANCE_MM = 0.05
URDF = "robots/ur5e.urdf"
TIP = "tool0"
RANGES = "-1.5:1.5,-2.5:-0.6,0.6:2.5,-2.5:-0.6,-2.5:-0.6,-1.5:1.5"
LEARN = ["--learner", "psom-trig", "--nodes", "3", "--chains", "2", "--ranges", RANGES]
ROBOT = ["--urdf", URDF, "--tip", TIP]


def run(args, expect=0):
    p = subprocess.run(args, capture_output=True, text=True)
    if p.returncode != expect:
        sys.exit(f"campaign: {args} exited {p.returncode} (expected {expect}):\n{p.stderr}")
    return p


def main():
    kinedec, sim, out = sys.argv[1], sys.argv[2], Path(sys.argv[3])
    out.mkdir(parents=True, exist_ok=True)
    start = time.time()
    plan_text = run([kinedec, "plan", *ROBOT, *LEARN]).stdout
    plan = [json.loads(line)["move"] for line in plan_text.splitlines() if line.strip()]
    driver = simbag.SimDriver([sim, *ROBOT])
    names = [
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
        "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
    ]
    times, at, tracker_times, _ = simbag.campaign(
        plan, [0.0, -1.57, 1.57, -1.57, -1.57, 0.0], move_time=0.6, dwell=1.0,
        joint_rate=250, tracker_rate=120,
    )
    bag = out / "ur5e-campaign"
    import shutil
    shutil.rmtree(bag, ignore_errors=True)
    simbag.write_bag(
        bag, joint_names=names, extra_joints=["gripper_finger_joint"], joint_times=times,
        joints_at=at, tracker_times=tracker_times, fk=driver.fk, rng=np.random.default_rng(11),
        encoder_sigma=2e-6, sigma_pos=5e-5, sigma_rot=5e-5, drop=0.02, tracker_clock=0.25,
        zstd=True,
    )
    driver.close()
    size = sum(f.stat().st_size for f in bag.iterdir())
    print(f"campaign: {len(plan)} movements, {len(times)} joint states, {len(tracker_times)} tracker "
          f"times, bag {size / 1e6:.1f} MB, written in {time.time() - start:.1f} s")

    from_bag = run([kinedec, "learn", "--observations", str(bag), *ROBOT, *LEARN,
                    "--clock-offset", "-0.25", "--out", str(out / "bag.json")])
    print("campaign:", from_bag.stderr.strip().splitlines()[-1])
    run([kinedec, "learn", "--driver", f"{sim} --urdf {URDF} --tip {TIP}", *LEARN,
         "--out", str(out / "driver.json"), "--record-mcap", str(out / "driver.mcap")])
    errors = {}
    for name in ["bag", "driver"]:
        e = json.loads(run([kinedec, "eval", "--model", str(out / f"{name}.json"), *ROBOT,
                            "--test", "300", "--seed", "3"]).stdout)["error"]
        errors[name] = e
    bag_mm = errors["bag"]["position_mean_mm"]
    driver_mm = errors["driver"]["position_mean_mm"]
    bag_deg = errors["bag"]["orientation_mean_deg"]
    print(f"campaign: mean position error, learned from the bag {bag_mm:.4f} mm, from the driver "
          f"{driver_mm:.4f} mm (tolerance {TOLERANCE_MM} mm); orientation from the bag {bag_deg:.5f}°")
    if not bag_mm <= driver_mm + TOLERANCE_MM:
        sys.exit("campaign: FAILED: the bag's model is worse than the driver's beyond the tolerance")

    # kinedec's own MCAP, read back by rosbags: every movement a joint state and a pose.
    reader = McapReader(out / "driver.mcap")
    reader.open()
    counts = {}
    for conn, _, data in reader.messages(reader.connections):
        counts[conn.topic] = counts.get(conn.topic, 0) + 1
        if conn.topic == "/kinedec/pose":
            msg = simbag.TYPESTORE.deserialize_cdr(data, conn.msgtype)
            q = msg.pose.orientation
            assert abs(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w - 1) < 1e-9
    reader.close()
    if counts != {"/joint_states": len(plan), "/kinedec/pose": len(plan)}:
        sys.exit(f"campaign: FAILED: --record-mcap holds {counts}, expected {len(plan)} of each")
    print(f"campaign: rosbags read kinedec's --record-mcap file: {counts}")

    bad_bags(kinedec, bag, out)
    print(f"campaign: passed in {time.time() - start:.1f} s")


def bad_bags(kinedec, bag, out):
    (mcap,) = bag.glob("*.mcap")
    data = mcap.read_bytes()
    truncated = out / "truncated.mcap"
    truncated.write_bytes(data[: len(data) // 2])
    corrupted = out / "corrupted.mcap"
    mid = len(data) // 3
    corrupted.write_bytes(data[:mid] + bytes(b ^ 0x5A for b in data[mid : mid + 64]) + data[mid + 64 :])
    cases = [
        ("truncated", [str(truncated)], []),
        ("corrupted chunk", [str(corrupted)], []),
        ("missing topic", [str(bag)], ["--pose-topic", "/vrpn/tool/pose"]),
        ("joint names", [str(bag)], ["--joint-names", "a,b,c,d,e,f"]),
        ("no settled interval", [str(bag)], ["--settle-time", "5"]),
        ("clocks", [str(bag)], ["--clock-offset", "-3600"]),
    ]
    for what, path, extra in cases:
        robot = ["--dof", "6"] if "--joint-names" in extra else ROBOT
        p = run([kinedec, "learn", "--observations", *path, *robot, *LEARN, *extra,
                 "--out", str(out / "bad.json")], expect=2)
        lines = p.stderr.strip().splitlines()
        if len(lines) != 1 or "panicked" in p.stderr:
            sys.exit(f"campaign: FAILED: {what}: expected one line, got {p.stderr!r}")
        print(f"campaign: {what}: {lines[0]}")


if __name__ == "__main__":
    main()
