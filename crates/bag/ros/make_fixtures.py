"""Writes the small bags of crates/bag/tests/fixtures/ with rosbags (and one with the mcap
package, for lz4 chunks): a planar two-link arm standing at three poses.

    python crates/bag/ros/make_fixtures.py   (in a venv with crates/bag/ros/requirements.txt)

Each fixture: joint states and tracker at 25 Hz, a 0.7 s dwell at the start pose (0, 0) and at
each of two movements, 0.3 s moves between them (minimum jerk), the joint states naming the
robot's joints "shoulder", "elbow" in reverse order plus a gripper joint. The tracker's noise is
0.05 mm and 0.05 mrad; the joints are noise-free so the fixtures compress to a few KB.
"""

import shutil
import sys
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer as McapWriter

sys.path.insert(0, str(Path(__file__).parent))
import simbag  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "tests" / "fixtures"
MOVEMENTS = [[0.5, -0.25], [1.0, 0.75]]
NAMES = ["shoulder", "elbow"]


def fixture(name, **kwargs):
    path = OUT / name
    shutil.rmtree(path, ignore_errors=True)
    times, at, tracker_times, _ = simbag.campaign(
        MOVEMENTS, [0.0, 0.0], move_time=0.3, dwell=0.7, joint_rate=25, tracker_rate=25
    )
    simbag.write_bag(
        path,
        joint_names=NAMES,
        extra_joints=["gripper"],
        joint_times=times,
        joints_at=at,
        tracker_times=tracker_times,
        fk=simbag.planar_fk,
        rng=np.random.default_rng(7),
        encoder_sigma=0.0,
        drop=0.0,
        **kwargs,
    )
    return path


def single_file(bag_dir, name):
    """The bag's one .mcap file moved to fixtures/NAME, its directory removed."""
    (mcap,) = bag_dir.glob("*.mcap")
    target = OUT / name
    shutil.move(mcap, target)
    shutil.rmtree(bag_dir)
    return target


def relz4(source, target):
    """Copies an MCAP with the mcap package, its chunks lz4-compressed."""
    with open(source, "rb") as f, open(target, "wb") as out:
        reader = make_reader(f)
        writer = McapWriter(out, compression=CompressionType.LZ4)
        writer.start(profile="ros2", library="make_fixtures.py")
        schemas, channels = {}, {}
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding, schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[schema.id], channel.metadata
                )
            writer.add_message(
                channels[channel.id], message.log_time, message.data, message.publish_time, message.sequence
            )
        writer.finish()


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    fixture("planar-zstd", zstd=True)
    be = single_file(fixture("planar-be", little_endian=False), "planar-be.mcap")
    relz4(be, OUT / "planar-lz4.mcap")
    fixture("planar-point", point=True, zstd=True)
    fixture("planar-tf", tf_frames=("world", "tool"), zstd=True)
    fixture("planar-offset", tracker_clock=1000.0, zstd=True)
    # The marker unseen from 0.2 s into the first movement's dwell to its end.
    fixture("planar-lost", blackout=(101.2, 101.7), zstd=True)
    for p in sorted(OUT.rglob("*")):
        if p.is_file():
            print(f"{p.relative_to(OUT)}: {p.stat().st_size} bytes")


if __name__ == "__main__":
    main()
