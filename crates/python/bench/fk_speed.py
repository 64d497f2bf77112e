#!/usr/bin/env python3
"""Batch forward kinematics of 10^6 configurations: kinedec's Python binding (`Robot.fk`)
against the same Rust batch API called from Rust (`SerialChain::fk_batch`, the example
`fk_speed` of crates/python) and roboticstoolbox-python's `fkine` (and its raw `ETS.eval`), on
the very same configurations of the UR5e of robots/ (base_link -> tool0).

    python3 -m venv .bench && .bench/bin/pip install -r crates/python/bench/requirements.txt
    .bench/bin/pip install ./crates/python
    .bench/bin/python crates/python/bench/fk_speed.py --out target/fk_speed.json

Both sides are timed two ways: a new output per call (Python `robot.fk(q)`, Rust
`fk_many`, fresh memory included) and into a kept buffer (Python `robot.fk(q, out=buffer)`, Rust
`fk_batch`). Each timing is the best of --rounds wall-clock runs, Python and Rust interleaved round by
round so that both see the same load (rtb: best of --rtb-rounds). The script checks
that the three give the same poses (to 1e-12 m / 1e-12) before timing, and fails otherwise. It
builds the Rust side with cargo (CARGO_TARGET_DIR is respected) unless --rust names the
binary. Results go to stdout and, with --out, to a JSON file; docs/BENCHMARKS.md ("Python")
quotes such a file.
"""

import argparse
import json
import os
import pathlib
import platform
import re
import subprocess
import sys
import tempfile
import time

import numpy as np
import roboticstoolbox as rtb

import kinedec

REPO = pathlib.Path(__file__).resolve().parents[3]
URDF = REPO / "robots" / "ur5e.urdf"
BASE, TIP = "base_link", "tool0"


def best_of(rounds, run):
    best = float("inf")
    for _ in range(rounds):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best


def rust_binary(args):
    if args.rust:
        return args.rust
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", REPO / "target"))
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--manifest-path",
         str(REPO / "crates" / "python" / "Cargo.toml"), "--example", "fk_speed"],
        check=True, env={**os.environ, "CARGO_TARGET_DIR": str(target)},
    )
    return str(target / "release" / "examples" / "fk_speed")


def rtb_chain():
    """The same URDF for roboticstoolbox, without its meshes (their package:// paths need ROS)."""
    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", URDF.read_text(), flags=re.S)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
    try:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            robot = rtb.Robot.URDF(f.name)
    finally:
        os.unlink(f.name)
    return robot.ets(start=BASE, end=TIP)


def cpu_model():
    try:
        out = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        fields = dict(line.split(":", 1) for line in out.splitlines() if ":" in line)
        return fields.get("Model name", "").strip(), fields.get("CPU(s)", "").strip()
    except (OSError, subprocess.CalledProcessError):
        return platform.processor(), str(os.cpu_count())


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--count", type=int, default=1_000_000)
    parser.add_argument("--rounds", type=int, default=15)
    parser.add_argument("--rtb-rounds", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--rust", help="the fk_speed binary (default: built with cargo)")
    parser.add_argument("--out", help="also write the results to this JSON file")
    args = parser.parse_args()

    robot = kinedec.Robot.from_urdf(URDF, base=BASE, tip=TIP)
    q = np.random.default_rng(args.seed).uniform(-np.pi, np.pi, (args.count, robot.dof))
    ets = rtb_chain()
    binary = rust_binary(args)

    with tempfile.TemporaryDirectory() as tmp:
        configs, poses_file = pathlib.Path(tmp) / "q.f64", pathlib.Path(tmp) / "poses.f64"
        q.astype("<f8").tofile(configs)
        # agreement first: Rust and Python bit for bit, roboticstoolbox to rounding
        ours = robot.fk(q)
        subprocess.run([binary, URDF, BASE, TIP, configs, "1", poses_file], check=True,
                       capture_output=True)
        rust_poses = np.fromfile(poses_file, dtype="<f8").reshape(-1, 4, 4)
        rust_vs_python = float(np.max(np.abs(rust_poses - ours)))
        sample = slice(0, 10_000)
        theirs = ets.eval(q[sample])
        rtb_vs_python = float(np.max(np.abs(theirs - ours[sample])))
        if rust_vs_python != 0.0 or rtb_vs_python > 1e-12:
            sys.exit("poses disagree: Rust %g, roboticstoolbox %g" % (rust_vs_python, rtb_vs_python))
        del ours, rust_poses, theirs

        # interleaved rounds, so that both sides see the same (shared-machine) conditions
        buffer = np.empty((args.count, 4, 4))
        python_s = python_out_s = rust_s = rust_fresh_s = float("inf")
        for _ in range(args.rounds):
            python_s = min(python_s, best_of(1, lambda: robot.fk(q)))
            python_out_s = min(python_out_s, best_of(1, lambda: robot.fk(q, out=buffer)))
            rust = json.loads(subprocess.run(
                [binary, URDF, BASE, TIP, configs, "1"],
                check=True, capture_output=True, text=True).stdout)
            rust_s = min(rust_s, rust["best_seconds"])
            rust_fresh_s = min(rust_fresh_s, rust["fresh_best_seconds"])
    fkine_s = best_of(args.rtb_rounds, lambda: ets.fkine(q))
    eval_s = best_of(args.rtb_rounds, lambda: ets.eval(q))

    model, cpus = cpu_model()
    result = {
        "configs": args.count,
        "robot": "ur5e.urdf base_link -> tool0 (6 joints)",
        "kinedec_python_fk_s": python_s,
        "kinedec_python_fk_out_s": python_out_s,
        "rust_fk_batch_s": rust_s,
        "rust_fk_many_s": rust_fresh_s,
        "rtb_fkine_s": fkine_s,
        "rtb_ets_eval_s": eval_s,
        "python_over_rust": python_s / rust_fresh_s,
        "python_out_over_rust": python_out_s / rust_s,
        "rayon_threads": rust["threads"],
        "rounds": args.rounds,
        "rtb_rounds": args.rtb_rounds,
        "max_abs_difference": {"rust_vs_python": rust_vs_python, "rtb_vs_python": rtb_vs_python},
        "cpu": model,
        "cpus": cpus,
        "load_average": os.getloadavg(),
        "versions": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "roboticstoolbox": rtb.__version__,
            "kinedec": kinedec.__version__,
        },
    }
    text = json.dumps(result, indent=2)
    print(text)
    for name, key in [("kinedec Robot.fk(q) (Python)", "kinedec_python_fk_s"),
                      ("SerialChain::fk_many (Rust)", "rust_fk_many_s"),
                      ("kinedec Robot.fk(q, out=) (Python)", "kinedec_python_fk_out_s"),
                      ("SerialChain::fk_batch (Rust)", "rust_fk_batch_s"),
                      ("roboticstoolbox ETS.fkine", "rtb_fkine_s"),
                      ("roboticstoolbox ETS.eval", "rtb_ets_eval_s")]:
        print("%-36s %8.3f s  %7.2f M configs/s" % (name, result[key], args.count / result[key] / 1e6),
              file=sys.stderr)
    print("Python / Rust time, new output each call: %.3f; into a kept buffer: %.3f (target <= 1.2)"
          % (result["python_over_rust"], result["python_out_over_rust"]), file=sys.stderr)
    if args.out:
        pathlib.Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
