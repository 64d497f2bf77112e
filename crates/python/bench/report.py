#!/usr/bin/env python3
"""Renders docs/BENCHMARKS.md's "Python" section from fk_speed.py's result files, so that every
number and verdict there is computed from a run:

    python3 crates/python/bench/report.py crates/python/bench/results/fk_speed-2-threads.json \\
        crates/python/bench/results/fk_speed-1-thread.json
"""

import json
import sys


def main(two_path, one_path):
    two, one = json.load(open(two_path)), json.load(open(one_path))
    n = two["configs"]

    def cell(d, k):
        return "%.3f s (%.2f M/s)" % (d[k], n / d[k] / 1e6)

    def verdict(two_ratio, one_ratio):
        inside = [r <= 1.2 for r in (two_ratio, one_ratio)]
        if all(inside):
            return "both within the target of at most 20 % over Rust's batch speed"
        return "%s the target of at most 20 %% over Rust's batch speed with 2 threads, %s with 1" % (
            *["within" if i else "outside" for i in inside],)

    rows = [
        ("kinedec `Robot.fk(q)` (Python, new `(N, 4, 4)` array)", "kinedec_python_fk_s"),
        ("Rust `SerialChain::fk_many` (new `Vec<Se3>`)", "rust_fk_many_s"),
        ("kinedec `Robot.fk(q, out=buffer)` (Python, kept array)", "kinedec_python_fk_out_s"),
        ("Rust `SerialChain::fk_batch` (kept `Vec<Se3>`)", "rust_fk_batch_s"),
        ("roboticstoolbox `ETS.fkine(q)` (SE3 objects)", "rtb_fkine_s"),
        ("roboticstoolbox `ETS.eval(q)` (raw `(N, 4, 4)` array)", "rtb_ets_eval_s"),
    ]
    out = ["## Python (`crates/python/bench/fk_speed.py`)", ""]
    out.append(
        "Batch forward kinematics of %s configurations of the UR5e's URDF chain (`robots/ur5e.urdf`,\n"
        "`base_link → tool0`, 6 joints; uniform in ±π, seed 1): kinedec's Python binding, the same\n"
        "Rust batch API called from Rust on the same configurations\n"
        "(`crates/python/examples/fk_speed.rs`, given them as a binary file), and\n"
        "roboticstoolbox-python %s on the same URDF (meshes stripped). The script first checks that\n"
        "the poses agree: Python and Rust bit for bit (largest difference %g), roboticstoolbox to\n"
        "%.1e. Python and Rust are timed in interleaved rounds, best of %d (roboticstoolbox best of\n"
        "%d). Versions: `crates/python/bench/requirements.txt` (Python %s, numpy %s). Machine:\n"
        "`lscpu` says %s, %s CPUs, KVM guest, L2 4 MiB (2 instances); it was shared with other\n"
        "engineers' builds (load average %.1f at the end of the 2-thread run, %.1f of the 1-thread\n"
        "run), so every time is an upper bound and the ratios are the meaningful part. Rendered by\n"
        "`crates/python/bench/report.py` from `crates/python/bench/results/fk_speed-2-threads.json`\n"
        "and `fk_speed-1-thread.json`:"
        % (f"{n:,}".replace(",", " "), two["versions"]["roboticstoolbox"],
           two["max_abs_difference"]["rust_vs_python"], two["max_abs_difference"]["rtb_vs_python"],
           two["rounds"], two["rtb_rounds"], two["versions"]["python"], two["versions"]["numpy"],
           two["cpu"], two["cpus"], two["load_average"][0], one["load_average"][0]))
    out += ["", "| what | 2 threads (rayon) | 1 thread (`RAYON_NUM_THREADS=1`) |", "|---|---|---|"]
    out += ["| %s | %s | %s |" % (name, cell(two, k), cell(one, k)) for name, k in rows]
    out.append("")
    out.append(
        "Python over Rust, new output each call: **%.2f** (2 threads) and **%.2f** (1 thread); into\n"
        "a kept buffer: **%.2f** and **%.2f**, %s. The binding converts each pose into numpy's row-major 4×4 layout (Rust's `Se3` is a\n"
        "rotation and a translation, 96 bytes; a 4×4 row is 128) in parallel tasks of 2048\n"
        "configurations whose `Se3`s stay in cache. A new output array adds its fresh memory on\n"
        "both sides (with 2 threads, %.0f %% more time for the binding and %.0f %% for Rust's\n"
        "`fk_many`), which is what `out=` saves. roboticstoolbox's `fkine` takes %.0f× as long as\n"
        "`Robot.fk` with 2 threads (its `ETS.eval`, which returns raw arrays, %.0f×)."
        % (two["python_over_rust"], one["python_over_rust"], two["python_out_over_rust"],
           one["python_out_over_rust"],
           verdict(two["python_out_over_rust"], one["python_out_over_rust"]),
           100 * (two["kinedec_python_fk_s"] / two["kinedec_python_fk_out_s"] - 1),
           100 * (two["rust_fk_many_s"] / two["rust_fk_batch_s"] - 1),
           two["rtb_fkine_s"] / two["kinedec_python_fk_s"],
           two["rtb_ets_eval_s"] / two["kinedec_python_fk_s"]))
    out.append("")
    out.append(
        "Re-run: `python3 -m venv .bench && .bench/bin/pip install -r\n"
        "crates/python/bench/requirements.txt && .bench/bin/pip install ./crates/python`, then\n"
        "`.bench/bin/python crates/python/bench/fk_speed.py --out fk.json` (with\n"
        "`RAYON_NUM_THREADS=1` for the single-thread column) and this script on the two files.")
    print("\n".join(out))


if __name__ == "__main__":
    main(*sys.argv[1:3])
