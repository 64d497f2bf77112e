#!/usr/bin/env python3
"""kinedec against its peers in one run, on identical inputs: forward kinematics against numpy,
roboticstoolbox-python and Pinocchio (per call and batch, the 8-DOF paper arm and the UR5e of
robots/), PSOM evaluation against numpy's grouped GEMM, GMM EM against scikit-learn from the same
start, and the square-GEMM rate of faer and numpy's BLAS against the machine's FMA peak.

    python3 -m venv target/peers-venv && target/peers-venv/bin/pip install -r bench/peers/requirements.txt
    target/peers-venv/bin/pip install ./crates/python   # optional: adds the "kinedec (Python)" column
    target/peers-venv/bin/python bench/peers/side_by_side.py [--quick] [--out FILE]

The data (configurations, PSOM weights and query points, EM samples) is drawn once from --seed
and written to files; kinedec's side is the `peers` binary of crates/benches (built with cargo
unless --peers-bin names it), a command server that reads those files and times one call of
kinedec's public Rust API per command. Every figure is the median of --reps runs, and the runs
are interleaved (kinedec, peer, kinedec, peer, ...) so that drifts in the machine's load hit
both sides alike. Before timing, the script checks that each peer computes the same thing:
poses equal to kinedec's within 1e-9, PSOM values within 1e-9 (and kinedec's Jacobians against
numpy's analytic ones), and it prints both EM log-likelihoods. Output: a Markdown table on
stdout (every ratio is kinedec's speed over the peer's: above 1, kinedec is faster) and a JSON
file of every figure, every repetition and the machine (bench/peers/README.md).
"""

import argparse
import datetime
import json
import math
import os
import pathlib
import platform
import re
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
import xml.etree.ElementTree as ET

import numpy as np

REPO = pathlib.Path(__file__).resolve().parents[2]
PAPER_ARM = "paper-arm-8"
GMM_ARM = "paper-gmm-arm-8"
URDF_ARM = (REPO / "robots" / "ur5e.urdf", "base_link", "tool0")
POSE_TOLERANCE = 1e-9
# The speed targets of issue 15, as bounds on a figure's ratio (speed ratios, except the
# Jacobian's time ratio); the table states for each whether this run meets it.
TARGETS = {
    "fk_batch_numpy": {"at_least": 100.0},
    "psom_eval_numpy": {"at_least": 1.0},
    "psom_jacobian_over_eval": {"at_most": 1.5},
    "em_sklearn": {"at_least": 20.0},
}
PSOM_TOLERANCE = 1e-9

# (full, quick) sizes; the full run takes a few minutes on a 2-core machine.
SIZES = {
    "fk_batch": (100_000, 20_000),  # configurations per batch call (kinedec, numpy)
    # kinedec's batch calls per timed run, back to back: one call of 100k takes about 1 ms,
    # short enough for waking rayon's second thread to show; numpy's one call takes ~90 ms.
    "fk_batch_repeats": (20, 20),
    "fk_calls": (2_000, 300),  # single calls per timed run
    "rtb_batch": (2_000, 300),  # roboticstoolbox batch size (it is slow per configuration)
    "pin_batch": (20_000, 2_000),  # Pinocchio's loop over a batch
    "psom_nodes": (5, 4),
    "psom_dims": (8, 6),
    "psom_points": (1_000, 300),
    "em_samples": (4_096, 1_024),
    "em_components": (64, 16),
    "em_iterations": (100, 20),
    "gemm": (1_536, 768),
    "reps": (5, 3),
    "em_reps": (3, 2),
}


# ---------------------------------------------------------------------------------------------
# Rigid transforms and the chain every FK peer is built from


def rot_x(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_z(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def transform(rotation=None, translation=(0.0, 0.0, 0.0)):
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = translation
    return t


def rpy(r, p, y):
    """URDF's fixed-axis roll-pitch-yaw: Rz(y) Ry(p) Rx(r)."""
    cp, sp = np.cos(p), np.sin(p)
    ry = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rot_z(y) @ ry @ rot_x(r)


def z_to(axis):
    """A rotation taking the z axis to the unit vector `axis` (exact for ±z)."""
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    if np.array_equal(axis, [0.0, 0.0, 1.0]):
        return np.eye(3)
    if np.array_equal(axis, [0.0, 0.0, -1.0]):
        return np.diag([1.0, -1.0, -1.0])
    x = np.cross([0.0, 0.0, 1.0], axis) if abs(axis[2]) < 0.9 else np.cross([1.0, 0.0, 0.0], axis)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(axis, x), axis])


class Chain:
    """A serial chain as `fixed transform, joint about/along z, fixed transform, ...`: the form
    both a DH table and a URDF chain reduce to. `steps` holds ("fixed", 4×4), ("rz", joint,
    offset) and ("tz", joint, offset), with consecutive fixed transforms multiplied out."""

    def __init__(self, steps, dof, joint_names=None):
        self.joint_names = joint_names or [f"joint{i + 1}" for i in range(dof)]
        merged = []
        for step in steps:
            if step[0] == "fixed" and merged and merged[-1][0] == "fixed":
                merged[-1] = ("fixed", merged[-1][1] @ step[1])
            elif not (step[0] == "fixed" and np.array_equal(step[1], np.eye(4))):
                merged.append(step)
        self.steps, self.dof = merged, dof

    @classmethod
    def from_dh(cls, robot):
        """kinedec's DH JSON (docs/THEORY.md §10), standard or modified convention."""
        steps = [("fixed", np.array(robot["base"], float))]
        modified = robot["convention"] == "modified"
        for i, j in enumerate(robot["joints"]):
            a, alpha, offset = j["a"], j["alpha"], j.get("offset", 0.0)
            revolute = j["type"] == "revolute"
            move = ("rz" if revolute else "tz", i, offset)
            around = transform(None if revolute else rot_z(j.get("theta", 0.0)),
                               (0.0, 0.0, j.get("d", 0.0) if revolute else 0.0))
            link = transform(rot_x(alpha), (a, 0.0, 0.0))
            if modified:  # Rx(α) Tx(a) · Rz(θ) Tz(d)
                steps += [("fixed", link), ("fixed", around), move] if not revolute else \
                    [("fixed", link), move, ("fixed", around)]
            else:  # Rz(θ) Tz(d) · Tx(a) Rx(α)
                steps += [("fixed", around), move, ("fixed", link)] if not revolute else \
                    [move, ("fixed", around), ("fixed", link)]
        steps.append(("fixed", np.array(robot["tool"], float)))
        return cls(steps, len(robot["joints"]))

    @classmethod
    def from_urdf(cls, path, base, tip):
        """The joints from link `base` to link `tip` of a URDF file."""
        joints = {j.find("child").get("link"): j for j in ET.parse(path).getroot().findall("joint")}
        path_joints, link = [], tip
        while link != base:
            if link not in joints:
                sys.exit(f"{path}: no chain from {base} to {tip} (link {link} has no parent joint)")
            path_joints.append(joints[link])
            link = joints[link].find("parent").get("link")
        steps, dof, names = [], 0, []
        for j in reversed(path_joints):
            origin = j.find("origin")
            xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
            angles = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
            steps.append(("fixed", transform(rpy(*angles), xyz)))
            kind = j.get("type")
            if kind == "fixed":
                continue
            if kind not in ("revolute", "continuous", "prismatic"):
                sys.exit(f"{path}: joint {j.get('name')} of type {kind} is not a serial-chain joint")
            axis = j.find("axis")
            frame = transform(z_to([float(v) for v in (axis.get("xyz") if axis is not None else "1 0 0").split()]))
            steps += [("fixed", frame), ("tz" if kind == "prismatic" else "rz", dof, 0.0),
                      ("fixed", frame.T)]
            dof += 1
            names.append(j.get("name"))
        return cls(steps, dof, names)


def combine(terms):
    """Σ wₖ·colₖ over the terms with a non-zero weight (a weight of exactly ±1 costs no
    multiply); 0.0 when every weight is zero."""
    out = 0.0
    for w, col in terms:
        if w == 0.0:
            continue
        part = col if w == 1.0 else (-col if w == -1.0 else w * col)
        out = out + part if isinstance(out, np.ndarray) else part
    return out


def numpy_fk(chain, q):
    """Vectorised batch FK over the batch axis: `q` is (N, dof), the result (N, 4, 4).

    The rotation is kept as three column arrays of shape (3, N) and the translation as one,
    so every step is a few whole-array multiply-adds over the batch (a z rotation mixes two
    columns; a fixed transform multiplies by constants, skipping its zero entries)."""
    n = q.shape[0]
    qt = np.ascontiguousarray(q.T)
    cols = [np.array([[1.0], [0.0], [0.0]]), np.array([[0.0], [1.0], [0.0]]),
            np.array([[0.0], [0.0], [1.0]])]
    t = np.zeros((3, 1))
    for step in chain.steps:
        if step[0] == "fixed":
            f = step[1]
            t = t + combine((f[k, 3], cols[k]) for k in range(3))
            cols = [combine((f[k, j], cols[k]) for k in range(3)) for j in range(3)]
        elif step[0] == "rz":
            angle = qt[step[1]] + step[2] if step[2] else qt[step[1]]
            c, s = np.cos(angle), np.sin(angle)
            x, y = cols[0], cols[1]
            cols = [c * x + s * y, c * y - s * x, cols[2]]
        else:
            d = qt[step[1]] + step[2] if step[2] else qt[step[1]]
            t = t + d * cols[2]
    out = np.zeros((n, 4, 4))
    for j in range(3):
        out[:, :3, j] = np.broadcast_to(cols[j], (3, n)).T
    out[:, :3, 3] = np.broadcast_to(t, (3, n)).T
    out[:, 3, 3] = 1.0
    return out


def numpy_fk_one(chain):
    """Per-call FK in numpy: one 4×4 product per step of the chain (the batch kernel's
    whole-array steps cost more than this for a single configuration)."""
    steps = chain.steps

    def fk(q):
        t = np.eye(4)
        for step in steps:
            if step[0] == "fixed":
                t = t @ step[1]
            elif step[0] == "rz":
                angle = q[step[1]] + step[2]
                c, s = math.cos(angle), math.sin(angle)
                t = t @ np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0],
                                  [0.0, 0.0, 0.0, 1.0]])
            else:
                t = t @ transform(None, (0.0, 0.0, q[step[1]] + step[2]))
        return t
    return fk


# ---------------------------------------------------------------------------------------------
# Peers' models


def rtb_dh(robot):
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = []
    for j in robot["joints"]:
        kw = dict(a=j["a"], alpha=j["alpha"], offset=j.get("offset", 0.0), qlim=j.get("limits"))
        if robot["convention"] == "modified":
            link = rtb.RevoluteMDH(d=j.get("d", 0.0), **kw) if j["type"] == "revolute" else \
                rtb.PrismaticMDH(theta=j.get("theta", 0.0), **kw)
        else:
            link = rtb.RevoluteDH(d=j.get("d", 0.0), **kw) if j["type"] == "revolute" else \
                rtb.PrismaticDH(theta=j.get("theta", 0.0), **kw)
        links.append(link)
    return rtb.DHRobot(links, base=SE3(np.array(robot["base"])), tool=SE3(np.array(robot["tool"])),
                       name=robot["name"])


def rtb_urdf(path, base, tip):
    """The URDF for roboticstoolbox without its meshes (their package:// paths need ROS)."""
    import roboticstoolbox as rtb

    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", pathlib.Path(path).read_text(), flags=re.S)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(text)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            robot = rtb.Robot.URDF(f.name)
    finally:
        os.unlink(f.name)
    return robot.ets(start=base, end=tip)


def pin_from_chain(chain):
    """A Pinocchio model of `chain`: one z joint per "rz"/"tz" step, placed by the fixed
    transform before it; the last fixed transform places the frame "tip"."""
    import pinocchio as pin

    model, parent, placement = pin.Model(), 0, np.eye(4)
    for step in chain.steps:
        if step[0] == "fixed":
            placement = placement @ step[1]
            continue
        if step[2]:
            placement = placement @ (transform(rot_z(step[2])) if step[0] == "rz"
                                     else transform(None, (0.0, 0.0, step[2])))
        joint = pin.JointModelRZ() if step[0] == "rz" else pin.JointModelPZ()
        parent = model.addJoint(parent, joint, pin.SE3(placement[:3, :3], placement[:3, 3]),
                                f"joint{step[1] + 1}")
        model.addJointFrame(parent)
        placement = np.eye(4)
    frame = model.addFrame(pin.Frame("tip", parent, model.getFrameId(model.names[parent]),
                                     pin.SE3(placement[:3, :3], placement[:3, 3]),
                                     pin.FrameType.OP_FRAME))
    return model, frame


def pin_from_urdf(path, chain, tip):
    """Pinocchio's model of the URDF file, reduced to the chain's joints (the others, such as
    a gripper's, locked at their neutral value) so that it takes the same joint vector."""
    import pinocchio as pin

    model = pin.buildModelFromUrdf(str(path))
    lock = [i for i in range(1, model.njoints) if model.names[i] not in chain.joint_names]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    if list(model.names)[1:] != chain.joint_names or model.nq != chain.dof:
        sys.exit(f"{path}: Pinocchio's joints {list(model.names)[1:]} (nq {model.nq}) are not the "
                 f"chain's {chain.joint_names} (continuous joints have nq 2 in Pinocchio)")
    return model, model.getFrameId(tip)


def pin_fk(model, frame):
    """Pinocchio's per-configuration FK of `frame`: the documented pair of calls."""
    import pinocchio as pin

    data = model.createData()

    def fk(q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        return data.oMf[frame].homogeneous
    return fk


# ---------------------------------------------------------------------------------------------
# PSOM in numpy


def lagrange(nodes, s, derivative=False):
    """Lagrange basis of `nodes` at points `s`: (N, q); or its derivative."""
    q, diff = len(nodes), s[:, None] - nodes[None, :]
    out = np.empty((len(s), q))
    for b in range(q):
        others = [c for c in range(q) if c != b]
        scale = np.prod(nodes[b] - nodes[others])
        if not derivative:
            out[:, b] = np.prod(diff[:, others], axis=1) / scale
        else:
            out[:, b] = sum(np.prod(diff[:, [e for e in others if e != c]], axis=1) for c in others) / scale
    return out


def psom_split(q, dims, outputs):
    """The number k of leading axes the GEMM contracts: the k minimising the work outside it,
    q^k (the Kronecker rows) + q^(dims−k)·outputs (the per-query remainder)."""
    return min(range(1, dims + 1), key=lambda k: q ** k + q ** (dims - k) * outputs)


def numpy_psom(weights, nodes, points, k, bases=None):
    """Grouped-GEMM evaluation: B (N × q^k, Kronecker rows of the first k axes' bases) times
    W (q^k × q^(dims−k)·m), then the remaining axes contracted per query (batched matmul)."""
    n, dims = points.shape
    q = len(nodes)
    bases = bases if bases is not None else [lagrange(nodes, points[:, j]) for j in range(dims)]
    b = bases[0]
    for j in range(1, k):
        b = (b[:, :, None] * bases[j][:, None, :]).reshape(n, -1)
    t = b @ weights.reshape(q ** k, -1)
    for j in range(k, dims):
        t = np.matmul(bases[j][:, None, :], t.reshape(n, q, -1))[:, 0, :]
    return t


# ---------------------------------------------------------------------------------------------
# Timing


class Kinedec:
    """The `peers` command server of crates/benches: one JSON command line in, one JSON line out."""

    def __init__(self, binary):
        self.proc = subprocess.Popen([binary], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     text=True, bufsize=1)

    def __call__(self, *words):
        self.proc.stdin.write(json.dumps([str(w) for w in words]) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            sys.exit(f"the peers binary ended on {' '.join(map(str, words))}")
        answer = json.loads(line)
        if "error" in answer:
            sys.exit(f"kinedec {' '.join(map(str, words))}: {answer['error']}")
        return answer

    def timer(self, *words, per=1):
        return lambda: self(*words)["seconds"] / per

    def close(self):
        self.proc.stdin.close()
        self.proc.wait()


def timer(run, per=1):
    def timed():
        start = time.perf_counter()
        run()
        return (time.perf_counter() - start) / per
    return timed


# Seconds to wait before each timed task. OpenBLAS's worker threads (numpy's, scikit-learn's)
# spin-wait for a while after every call instead of sleeping; on a 2-core machine they would
# take a core from whichever task runs next, in this process or in kinedec's.
SETTLE = 0.5
# rounds of the FMA peak loop per thread (12 vector FMAs each: about 0.1 s at 3 GHz with 4 lanes)
FMA_PEAK_ITERS = 50_000_000


def interleaved(tasks, reps, warm_up=True):
    """Runs every task once (a warm-up, unless told not to), then `reps` rounds of every task
    in turn, each after a pause of SETTLE seconds; returns each task's median and all its
    repetitions."""
    for run in tasks.values() if warm_up else ():
        run()
    runs = {name: [] for name in tasks}
    for _ in range(reps):
        for name, run in tasks.items():
            time.sleep(SETTLE)
            runs[name].append(run())
    return {name: statistics.median(v) for name, v in runs.items()}, runs


def progress(text):
    print(text, file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------
# Machine


def machine():
    info = {"date": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
    cpuinfo = pathlib.Path("/proc/cpuinfo").read_text() if pathlib.Path("/proc/cpuinfo").exists() else ""
    first = dict(re.findall(r"^([^\t:]+)\s*:\s*(.*)$", cpuinfo.split("\n\n")[0], flags=re.M))
    flags = set(first.get("flags", "").split())
    try:
        lscpu = dict(line.split(":", 1) for line in subprocess.run(
            ["lscpu"], capture_output=True, text=True, check=True).stdout.splitlines() if ":" in line)
        cores = int(lscpu["Core(s) per socket"]) * int(lscpu["Socket(s)"])
    except (OSError, subprocess.CalledProcessError, KeyError, ValueError):
        cores = os.cpu_count()
    mhz = float(first.get("cpu MHz", "nan"))
    lanes = 8 if "avx512f" in flags else 4 if "avx2" in flags else 2
    info.update({
        "cpu": first.get("model name", platform.processor()),
        "logical_cpus": os.cpu_count(),
        "cores": cores,
        "mhz": mhz,
        "avx2": "avx2" in flags,
        "avx512f": "avx512f" in flags,
        "fma": "fma" in flags,
        "f64_lanes": lanes,
        # at the reported clock, two FMA units per core assumed; a CPU that boosts runs faster,
        # so the fractions use the measured peak (`fma_peak` below) instead
        "nominal_fma_peak_gfma_s": cores * mhz / 1e3 * lanes * 2,
        "load_average": os.getloadavg(),
        "python": platform.python_version(),
        "numpy": np.__version__,
    })
    try:
        blas = np.show_config(mode="dicts")["Build Dependencies"]["blas"]
        info["numpy_blas"] = f"{blas.get('name')} {blas.get('version')}"
    except Exception:  # numpy's config layout is not a stable API
        info["numpy_blas"] = "unknown"
    try:
        import threadpoolctl
        info["blas_runtime"] = [{k: p.get(k) for k in ("internal_api", "version", "num_threads",
                                                        "architecture")}
                                for p in threadpoolctl.threadpool_info()]
    except ImportError:
        pass
    for name, module in [("roboticstoolbox", "roboticstoolbox"), ("pinocchio", "pinocchio"),
                         ("scikit-learn", "sklearn"), ("scipy", "scipy"), ("kinedec_python", "kinedec")]:
        try:
            info[name] = __import__(module).__version__
        except ImportError:
            info[name] = None
    try:
        import kinedec
        # when the installed package was built: it times the tree it was installed from
        built = pathlib.Path(kinedec._kinedec.__file__).stat().st_mtime
        info["kinedec_python_built"] = datetime.datetime.fromtimestamp(
            built, datetime.timezone.utc).isoformat(timespec="seconds")
    except (ImportError, AttributeError, OSError):
        info["kinedec_python_built"] = None
    for key, cmd in [("rustc", ["rustc", "--version"]), ("commit", ["git", "-C", str(REPO), "rev-parse", "HEAD"])]:
        try:
            info[key] = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout.strip()
        except (OSError, subprocess.CalledProcessError):
            info[key] = None
    try:
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, check=True).stdout.strip()
        info["tree_modified"] = bool(dirty)
    except (OSError, subprocess.CalledProcessError):
        info["tree_modified"] = None
    return info


def peers_binary(args):
    if args.peers_bin:
        return args.peers_bin
    meta = json.loads(subprocess.run(["cargo", "metadata", "--format-version", "1", "--no-deps"],
                                     cwd=REPO, capture_output=True, text=True, check=True).stdout)
    progress("building kinedec's side: cargo build --release -p kinedec-benches --bin peers")
    subprocess.run(["cargo", "build", "--release", "--quiet", "-p", "kinedec-benches", "--bin", "peers"],
                   cwd=REPO, check=True)
    return str(pathlib.Path(meta["target_directory"]) / "release" / "peers")


# ---------------------------------------------------------------------------------------------
# The three comparisons


def write(data_dir, kd, name, array):
    path = data_dir / f"{name}.f64"
    np.ascontiguousarray(array, dtype="<f8").tofile(path)
    kd("load", name, path)
    return path


def fk_comparison(kd, data_dir, size, rng, arm, chain, rtb_model, pin_model, kd_python, figures, agreement):
    """Per call and batch FK of one arm on the same configurations."""
    label, kd_id, limits = arm
    q = rng.uniform(limits[:, 0], limits[:, 1], (size["fk_batch"], chain.dof))
    qname = f"q_{kd_id}"
    write(data_dir, kd, qname, q)
    poses_file = data_dir / f"poses_{kd_id}.f64"
    kd("fk_write", kd_id, qname, poses_file)
    ours = np.fromfile(poses_file, dtype="<f8").reshape(-1, 4, 4)

    pin_call = pin_fk(*pin_model)
    rtb_fkine = rtb_model.fkine

    few, calls = slice(0, size["rtb_batch"]), size["fk_calls"]
    numpy_call = numpy_fk_one(chain)
    diffs = {
        "numpy": float(np.max(np.abs(numpy_fk(chain, q) - ours))),
        "numpy_per_call": float(max(np.max(np.abs(numpy_call(q[i]) - ours[i])) for i in range(size["rtb_batch"]))),
        "roboticstoolbox": float(np.max(np.abs(np.array(rtb_fkine(q[few]).A) - ours[few]))),
        "pinocchio": float(max(np.max(np.abs(pin_call(q[i]) - ours[i])) for i in range(size["rtb_batch"]))),
    }
    if kd_python is not None:
        diffs["kinedec_python"] = float(np.max(np.abs(kd_python.fk(q) - ours)))
    agreement[f"fk {label}"] = diffs
    progress(f"fk {label}: max |peer − kinedec| " + ", ".join(f"{k} {v:.1e}" for k, v in diffs.items()))
    bad = {k: v for k, v in diffs.items() if not v <= POSE_TOLERANCE}
    if bad:
        sys.exit(f"fk {label}: poses differ from kinedec's by more than {POSE_TOLERANCE}: {bad}")

    qs_calls = list(q[:calls])
    qs_pin = list(q[:size["pin_batch"]])
    buffer = np.empty((size["fk_batch"], 4, 4))

    def loop(f, qs):
        return lambda: [f(x) for x in qs]

    per_call = {
        "kinedec": kd.timer("fk_single", kd_id, qname, calls, per=calls),
        "numpy": timer(loop(numpy_call, qs_calls), calls),
        "roboticstoolbox": timer(loop(rtb_fkine, qs_calls), calls),
        "pinocchio": timer(loop(pin_call, qs_calls), calls),
    }
    batch = {
        "kinedec": kd.timer("fk_batch", kd_id, qname, size["fk_batch_repeats"],
                            per=size["fk_batch"] * size["fk_batch_repeats"]),
        "numpy": timer(lambda: numpy_fk(chain, q), size["fk_batch"]),
        "roboticstoolbox": timer(lambda: rtb_fkine(q[few]), size["rtb_batch"]),
        "pinocchio": timer(loop(pin_call, qs_pin), size["pin_batch"]),
    }
    if kd_python is not None:
        per_call["kinedec_python"] = timer(loop(kd_python.fk, qs_calls), calls)
        batch["kinedec_python"] = timer(lambda: kd_python.fk(q, out=buffer), size["fk_batch"])
    sizes = {"numpy": size["fk_batch"], "roboticstoolbox": size["rtb_batch"], "pinocchio": size["pin_batch"]}
    apis = {
        "numpy": ("a 4x4 product per step", "vectorised over the batch axis"),
        "roboticstoolbox": (f"{type(rtb_model).__name__}.fkine(q)", f"{type(rtb_model).__name__}.fkine(Q)"),
        "pinocchio": ("forwardKinematics + updateFramePlacements", "the same, looped over the batch"),
    }
    for mode, tasks in [("per call", per_call), ("batch", batch)]:
        progress(f"timing fk {label} {mode} ...")
        median, runs = interleaved(tasks, size["reps"])
        for peer in ("numpy", "roboticstoolbox", "pinocchio"):
            figures.append({
                "work": f"FK {label}, {mode}",
                "peer": peer,
                "peer_api": apis[peer][mode == "batch"],
                "configurations": (calls if mode == "per call" else sizes[peer]),
                "kinedec_configurations": calls if mode == "per call" else size["fk_batch"],
                "unit": "s per configuration",
                "kinedec": median["kinedec"],
                "kinedec_python": median.get("kinedec_python"),
                "peer_value": median[peer],
                "ratio": median[peer] / median["kinedec"],
                "ratio_python": (median[peer] / median["kinedec_python"]) if "kinedec_python" in median else None,
                "runs": {k: runs[k] for k in ("kinedec", peer, "kinedec_python") if k in runs},
                "target": TARGETS["fk_batch_numpy"] if (mode, peer) == ("batch", "numpy") else None,
            })


def psom_comparison(kd, data_dir, size, rng, peak, figures, agreement, kd_blas=None):
    """PSOM evaluation and Jacobians against numpy's grouped GEMM; with `kd_blas` (a `peers`
    binary built with `--features openblas`) kinedec's OpenBLAS backend too."""
    q, dims, n, m = size["psom_nodes"], size["psom_dims"], size["psom_points"], 12
    lo, hi = -0.8, 0.8
    nodes = np.linspace(lo, hi, q)
    weights = rng.uniform(-1.0, 1.0, (q ** dims, m))
    points = rng.uniform(lo, hi, (n, dims))
    write(data_dir, kd, "psom_weights", weights)
    write(data_dir, kd, "psom_points", points)
    splits = kd("psom", "map", dims, q, lo, hi, m, "psom_weights")
    k = psom_split(q, dims, m)
    if kd_blas:
        write(data_dir, kd_blas, "psom_weights", weights)
        write(data_dir, kd_blas, "psom_points", points)
        kd_blas("psom", "map", dims, q, lo, hi, m, "psom_weights")
        blas_values = data_dir / "psom_values_openblas.f64"
        kd_blas("psom_write", "map", "psom_points", blas_values, data_dir / "psom_jacobians_openblas.f64")
    values_file, jac_file = data_dir / "psom_values.f64", data_dir / "psom_jacobians.f64"
    kd("psom_write", "map", "psom_points", values_file, jac_file)
    ours = np.fromfile(values_file, dtype="<f8").reshape(n, m)
    ours_jac = np.fromfile(jac_file, dtype="<f8").reshape(n, m, dims)
    theirs = numpy_psom(weights, nodes, points, k)
    few = slice(0, min(n, 50))
    bases = [lagrange(nodes, points[few, j]) for j in range(dims)]
    jac = np.stack([numpy_psom(weights, nodes, points[few], k,
                               bases[:j] + [lagrange(nodes, points[few, j], True)] + bases[j + 1:])
                    for j in range(dims)], axis=2)
    scale = float(np.max(np.abs(ours_jac[few])))
    diffs = {"values": float(np.max(np.abs(theirs - ours))),
             "jacobians_first_50_relative": float(np.max(np.abs(jac - ours_jac[few]))) / scale}
    if kd_blas:
        diffs["values_openblas_backend"] = float(np.max(np.abs(
            theirs - np.fromfile(blas_values, dtype="<f8").reshape(n, m))))
    agreement["psom"] = diffs
    progress(f"psom {q}^{dims} x {m} at {n}: max |numpy − kinedec| {diffs['values']:.1e}, "
             f"Jacobian (relative) {diffs['jacobians_first_50_relative']:.1e}")
    if not all(v <= PSOM_TOLERANCE for v in diffs.values()):
        sys.exit(f"psom: numpy and kinedec differ by more than {PSOM_TOLERANCE}: {diffs}")

    # the GEMM alone, on prebuilt Kronecker rows, for numpy's GEMM rate
    full_bases = [lagrange(nodes, points[:, j]) for j in range(dims)]
    kron = full_bases[0]
    for j in range(1, k):
        kron = (kron[:, :, None] * full_bases[j][:, None, :]).reshape(n, -1)
    w_matrix = weights.reshape(q ** k, -1)
    gemm_n = size["gemm"]
    square = np.fromfunction(lambda i, j: ((i * 7 + j * 3) % 11) * 0.1, (gemm_n, gemm_n))
    progress("timing psom and gemm ...")
    tasks = {
        "kinedec eval_batch": kd.timer("psom_eval", "map", "psom_points"),
        "numpy grouped GEMM": timer(lambda: numpy_psom(weights, nodes, points, k)),
        "kinedec jacobian_batch": kd.timer("psom_jacobian", "map", "psom_points"),
        "numpy B@W alone": timer(lambda: kron @ w_matrix),
        "faer square": kd.timer("gemm", gemm_n),
        "numpy square": timer(lambda: square @ square),
    }
    if kd_blas:
        tasks["kinedec (OpenBLAS) eval_batch"] = kd_blas.timer("psom_eval", "map", "psom_points")
        tasks["kinedec (OpenBLAS) jacobian_batch"] = kd_blas.timer("psom_jacobian", "map", "psom_points")
    median, runs = interleaved(tasks, size["reps"])
    fma = weights.size * n
    rate = lambda s: fma / s / 1e9  # noqa: E731
    shape = f"{q}^{dims} x {m} at {n} points"
    figures.append({
        "work": f"PSOM eval, {shape}", "peer": "numpy", "peer_api": f"B({n}x{q**k}) @ W({q**k}x{w_matrix.shape[1]}) + per-query rest",
        "unit": "s", "kinedec": median["kinedec eval_batch"], "peer_value": median["numpy grouped GEMM"],
        "ratio": median["numpy grouped GEMM"] / median["kinedec eval_batch"],
        "kinedec_gfma_s": rate(median["kinedec eval_batch"]), "peer_gfma_s": rate(median["numpy grouped GEMM"]),
        "numpy_gemm_alone_s": median["numpy B@W alone"],
        "kinedec_split": splits["batch_split"], "numpy_split": k, "target": TARGETS["psom_eval_numpy"],
        "kinedec_peak_fraction": rate(median["kinedec eval_batch"]) / peak,
        "peer_peak_fraction": rate(median["numpy grouped GEMM"]) / peak,
        "runs": {key: runs[key] for key in ("kinedec eval_batch", "numpy grouped GEMM", "numpy B@W alone")},
    })
    figures.append({
        "work": f"PSOM jacobian_batch, {shape}", "peer": "kinedec eval_batch", "peer_api": "same map and points",
        "unit": "s", "kinedec": median["kinedec jacobian_batch"], "peer_value": median["kinedec eval_batch"],
        "ratio": median["kinedec jacobian_batch"] / median["kinedec eval_batch"], "ratio_is_time_ratio": True,
        "target": TARGETS["psom_jacobian_over_eval"],
        "kinedec_split": splits["jacobian_batch_split"],
        "runs": {key: runs[key] for key in ("kinedec jacobian_batch", "kinedec eval_batch")},
    })
    if kd_blas:
        figures.append({
            "work": f"PSOM eval, {shape}, kinedec built with `--features openblas`", "peer": "numpy",
            "peer_api": "the same grouped GEMM",
            "unit": "s", "kinedec": median["kinedec (OpenBLAS) eval_batch"], "peer_value": median["numpy grouped GEMM"],
            "ratio": median["numpy grouped GEMM"] / median["kinedec (OpenBLAS) eval_batch"],
            "kinedec_gfma_s": rate(median["kinedec (OpenBLAS) eval_batch"]),
            "peer_gfma_s": rate(median["numpy grouped GEMM"]), "target": TARGETS["psom_eval_numpy"],
            "kinedec_peak_fraction": rate(median["kinedec (OpenBLAS) eval_batch"]) / peak,
            "peer_peak_fraction": rate(median["numpy grouped GEMM"]) / peak,
            "runs": {key: runs[key] for key in ("kinedec (OpenBLAS) eval_batch", "numpy grouped GEMM")},
        })
        figures.append({
            "work": f"PSOM jacobian_batch, {shape}, kinedec built with `--features openblas`",
            "peer": "kinedec (OpenBLAS) eval_batch", "peer_api": "same map and points",
            "unit": "s", "kinedec": median["kinedec (OpenBLAS) jacobian_batch"],
            "peer_value": median["kinedec (OpenBLAS) eval_batch"],
            "ratio": median["kinedec (OpenBLAS) jacobian_batch"] / median["kinedec (OpenBLAS) eval_batch"],
            "ratio_is_time_ratio": True, "target": TARGETS["psom_jacobian_over_eval"],
            "runs": {key: runs[key] for key in ("kinedec (OpenBLAS) jacobian_batch", "kinedec (OpenBLAS) eval_batch")},
        })
    sq = lambda s: gemm_n ** 3 / s / 1e9  # noqa: E731
    figures.append({
        "work": f"square GEMM {gemm_n}^3", "peer": "numpy (BLAS)", "peer_api": "a @ a",
        "unit": "s", "kinedec": median["faer square"], "peer_value": median["numpy square"],
        "ratio": median["numpy square"] / median["faer square"],
        "kinedec_gfma_s": sq(median["faer square"]), "peer_gfma_s": sq(median["numpy square"]),
        "kinedec_peak_fraction": sq(median["faer square"]) / peak, "peer_peak_fraction": sq(median["numpy square"]) / peak,
        "runs": {key: runs[key] for key in ("faer square", "numpy square")},
    })


def sklearn_peer():
    """crates/gmm/examples/sklearn_compare.py, which owns how scikit-learn is started from a
    given start (its `fit_sklearn`)."""
    import importlib.util

    path = REPO / "crates" / "gmm" / "examples" / "sklearn_compare.py"
    spec = importlib.util.spec_from_file_location("sklearn_compare", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def em_comparison(kd, data_dir, size, rng, figures, agreement):
    robot = kd("preset", "gmm_arm", GMM_ARM)["robot"]
    chain = Chain.from_dh(robot)
    limits = np.array([j["limits"] for j in robot["joints"]])
    q = rng.uniform(limits[:, 0], limits[:, 1], (size["em_samples"], chain.dof))
    poses = numpy_fk(chain, q)
    x = np.hstack([q, poses[:, :3, :3].reshape(-1, 9), poses[:, :3, 3]])
    d, k, iters = x.shape[1], size["em_components"], size["em_iterations"]
    write(data_dir, kd, "em_data", x)
    start_files = data_dir / "em_start"
    kd("gmm_init", d, k, 1, "em_data", start_files)
    covariances = np.fromfile(f"{start_files}.covariances", dtype="<f8").reshape(k, d, d)
    precisions = np.linalg.inv(covariances)
    start = {
        "weights": np.fromfile(f"{start_files}.weights", dtype="<f8").tolist(),
        "means": np.fromfile(f"{start_files}.means", dtype="<f8").reshape(k, d).tolist(),
        "precisions": ((precisions + precisions.transpose(0, 2, 1)) / 2).tolist(),
        "covariance_type": "full",
        "max_iter": iters,
        "reg_covar": 1e-6,  # GmmParams' default, which the peers binary fits with
    }
    sklearn = sklearn_peer()
    fitted = {}

    def sklearn_fit():
        fitted["scikit-learn"] = sklearn.fit_sklearn(x, start)
        return fitted["scikit-learn"]["seconds"]

    def kinedec_fit():
        fitted["kinedec"] = kd("em", d, iters, "em_data", start_files)
        return fitted["kinedec"]["seconds"]

    progress(f"timing EM {size['em_samples']} x {d}, K = {k}, {iters} iterations ...")
    # no warm-up: one scikit-learn fit of the full size takes half a minute
    median, runs = interleaved({"kinedec": kinedec_fit, "scikit-learn": sklearn_fit}, size["em_reps"],
                               warm_up=False)
    ll = {"kinedec": fitted["kinedec"]["mean_log_likelihood"],
          "scikit-learn": fitted["scikit-learn"]["final_mean_log_likelihood"]}
    agreement["em_mean_log_likelihood"] = ll
    progress(f"EM mean log-likelihood: kinedec {ll['kinedec']:.9f}, scikit-learn {ll['scikit-learn']:.9f}")
    figures.append({
        "work": f"GMM EM {size['em_samples']} x {d}, K = {k}, {iters} it, same start", "peer": "scikit-learn",
        "peer_api": "GaussianMixture(full, tol=0).fit", "unit": "s",
        "kinedec": median["kinedec"], "peer_value": median["scikit-learn"],
        "ratio": median["scikit-learn"] / median["kinedec"],
        "mean_log_likelihood": ll, "kinedec_iterations": fitted["kinedec"]["iterations"],
        "sklearn_iterations": fitted["scikit-learn"]["iterations"], "target": TARGETS["em_sklearn"],
        "kinedec_reseeded": fitted["kinedec"]["reseeded"], "runs": runs,
    })


# ---------------------------------------------------------------------------------------------
# Report


def human(seconds, unit):
    if unit == "s per configuration":
        per = seconds
        return f"{per * 1e9:.0f} ns" if per < 1e-6 else f"{per * 1e6:.1f} µs"
    return f"{seconds * 1e3:.1f} ms" if seconds < 1 else f"{seconds:.2f} s"


def target_met(figure):
    """Whether the figure meets its target (None when it has none)."""
    target = figure.get("target")
    if not target:
        return None
    return figure["ratio"] >= target["at_least"] if "at_least" in target else figure["ratio"] <= target["at_most"]


def target_text(figure):
    target, met = figure.get("target"), target_met(figure)
    if met is None:
        return "–"
    bound = f"≥ {target['at_least']:g}×" if "at_least" in target else f"≤ {target['at_most']:g}×"
    return f"{bound}: {'met' if met else '**not met**'}"


def markdown(figures, info, quick):
    peak = info["fma_peak_gfma_s"]
    lines = [
        f"Machine: {info['cpu']}, {info['cores']} cores at {info['mhz']:.0f} MHz, "
        f"{'AVX-512' if info['avx512f'] else 'AVX2' if info['avx2'] else 'SSE'} "
        f"(FMA peak {peak:.1f} GFMA/s measured on all cores; nominal "
        f"{info['nominal_fma_peak_gfma_s']:.1f} = {info['cores']} × {info['mhz'] / 1e3:.2f} GHz × "
        f"{info['f64_lanes']} lanes × 2 units); Python {info['python']}, numpy {info['numpy']} "
        f"({info['numpy_blas']}), {info['rustc']}, commit {str(info['commit'])[:10]}"
        f"{' (modified tree)' if info['tree_modified'] else ''}"
        f"{'; kinedec Python package built ' + info['kinedec_python_built'] if info['kinedec_python_built'] else ''}"
        f"; {info['date']}.",
        "",
        *(["Reduced sizes (--quick): the targets are stated for the full sizes.", ""] if quick else []),
        "| work | peer | kinedec | kinedec (Python) | peer time | kinedec / peer speed | target |",
        "|---|---|---|---|---|---|---|",
    ]
    for f in figures:
        python = human(f["kinedec_python"], f["unit"]) if f.get("kinedec_python") else "–"
        ratio = f"{f['ratio']:.2f}× time" if f.get("ratio_is_time_ratio") else f"{f['ratio']:.3g}×"
        if f.get("ratio_python"):
            ratio += f" (Python {f['ratio_python']:.3g}×)"
        peer_time = human(f["peer_value"], f["unit"])
        if "configurations" in f and f["configurations"] != f.get("kinedec_configurations"):
            peer_time += f" ({f['configurations']} configs)"
        kinedec = human(f["kinedec"], f["unit"])
        if "kinedec_gfma_s" in f:
            kinedec += f", {f['kinedec_gfma_s']:.1f} GFMA/s ({100 * f['kinedec_peak_fraction']:.0f} % of peak)"
            peer_time += f", {f['peer_gfma_s']:.1f} GFMA/s ({100 * f['peer_peak_fraction']:.0f} % of peak)"
        lines.append(f"| {f['work']} | {f['peer']}: `{f['peer_api']}` | {kinedec} | {python} | {peer_time} "
                     f"| {ratio} | {target_text(f)} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="reduced sizes, to check the set-up")
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--reps", type=int, help="repetitions per figure (default 5, quick 3)")
    parser.add_argument("--peers-bin", help="kinedec's `peers` binary (default: built with cargo)")
    parser.add_argument("--peers-bin-openblas",
                        help="a `peers` binary built with `--features openblas` (kinedec's optional OpenBLAS "
                             "backend): adds its PSOM rows")
    parser.add_argument("--out", default=str(REPO / "target" / "peers" / "side_by_side.json"),
                        help="the JSON file of every figure (default target/peers/side_by_side.json)")
    parser.add_argument("--urdf", nargs=3, metavar=("FILE", "BASE", "TIP"),
                        default=[str(p) for p in URDF_ARM],
                        help="the URDF arm (default robots/ur5e.urdf base_link tool0); its chain's "
                             "joints must be revolute or prismatic")
    parser.add_argument("--only", nargs="+", choices=("fk", "psom", "em"), default=("fk", "psom", "em"),
                        help="run only these comparisons (default all; psom includes the square GEMM)")
    parser.add_argument("--data", help="keep the data files in this directory (default: a temporary one)")
    args = parser.parse_args()
    size = {key: v[1] if args.quick else v[0] for key, v in SIZES.items()}
    if args.reps:
        size["reps"] = size["em_reps"] = args.reps

    import pinocchio  # noqa: F401 — fail early, before building, when a peer is missing
    import roboticstoolbox  # noqa: F401
    import sklearn  # noqa: F401

    try:
        import kinedec as kd_python_module
    except ImportError:
        kd_python_module = None
        progress("the kinedec Python package is not installed: no \"kinedec (Python)\" column")

    binary = peers_binary(args)
    info = machine()
    kd = Kinedec(binary)
    info["kinedec_threads"] = kd("info")["threads"]
    # the machine's FMA ceiling, measured: register-only FMA chains on every thread at once, the
    # best of 5 runs (the clock a loaded core actually runs at, which /proc/cpuinfo does not give)
    peaks = [kd("fma_peak", FMA_PEAK_ITERS)["gfma_s"] for _ in range(5)]
    info["fma_peak_gfma_s"], info["fma_peak_runs"] = max(peaks), peaks
    kd_blas = None
    if args.peers_bin_openblas:
        kd_blas = Kinedec(args.peers_bin_openblas)
        backend = kd_blas("info").get("psom_backend")
        if backend != "openblas":
            sys.exit(f"--peers-bin-openblas {args.peers_bin_openblas}: its PSOM backend is {backend}, "
                     "not openblas (build it with --features openblas)")
    # one generator per comparison, so that --only leaves the others' data unchanged
    rng = {part: np.random.default_rng([args.seed, i]) for i, part in enumerate(("paper", "urdf", "psom", "em"))}
    figures, agreement = [], {}
    with tempfile.TemporaryDirectory() as tmp:
        data_dir = pathlib.Path(args.data or tmp)
        data_dir.mkdir(parents=True, exist_ok=True)

        if "fk" in args.only:
            paper = kd("preset", "paper", PAPER_ARM)["robot"]
            paper_chain = Chain.from_dh(paper)
            paper_limits = np.array([j["limits"] for j in paper["joints"]])
            fk_comparison(kd, data_dir, size, rng["paper"], (f"{PAPER_ARM} (DH)", "paper", paper_limits), paper_chain,
                          rtb_dh(paper), pin_from_chain(paper_chain),
                          kd_python_module.Robot.preset(PAPER_ARM) if kd_python_module else None, figures, agreement)

            urdf, base, tip = pathlib.Path(args.urdf[0]), args.urdf[1], args.urdf[2]
            kd("urdf", "urdf_arm", urdf, base, tip)
            urdf_chain = Chain.from_urdf(urdf, base, tip)
            limits = {j.get("name"): j.find("limit") for j in ET.parse(urdf).getroot().findall("joint")}
            urdf_limits = np.array([[float(limits[n].get("lower")), float(limits[n].get("upper"))]
                                  for n in urdf_chain.joint_names])
            fk_comparison(kd, data_dir, size, rng["urdf"], (f"{urdf.name} {base} → {tip} (URDF)", "urdf_arm", urdf_limits), urdf_chain,
                          rtb_urdf(urdf, base, tip), pin_from_urdf(urdf, urdf_chain, tip),
                          kd_python_module.Robot.from_urdf(urdf, base=base, tip=tip) if kd_python_module else None,
                          figures, agreement)

        if "psom" in args.only:
            psom_comparison(kd, data_dir, size, rng["psom"], info["fma_peak_gfma_s"], figures, agreement, kd_blas)
        if "em" in args.only:
            em_comparison(kd, data_dir, size, rng["em"], figures, agreement)
    kd.close()
    if kd_blas:
        kd_blas.close()

    for f in figures:
        f["target_met"] = target_met(f)
    table = markdown(figures, info, args.quick)
    print(table)
    result = {"quick": args.quick, "seed": args.seed, "only": list(args.only), "sizes": size, "machine": info,
              "agreement": agreement, "figures": figures, "markdown": table}
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp_out = out.with_suffix(out.suffix + ".tmp")
    tmp_out.write_text(json.dumps(result, indent=2) + "\n")
    tmp_out.replace(out)
    progress(f"wrote {out}")


if __name__ == "__main__":
    main()
