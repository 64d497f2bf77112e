#!/usr/bin/env python3
"""A kinedec driver (protocol version 1, docs/DRIVER.md) for an arm simulated in MuJoCo.

The arm is the serial chain of a URDF file from --base to --tip (defaults: the root link and
the only leaf below it, as kinedec-sim-driver chooses them). It is built as a MuJoCo model with
gravity and one position servo per joint of finite stiffness, so under its own weight the arm
sags: the pose it reports is not the nominal forward kinematics of the commanded joints, which
is what a learned model can capture and the URDF cannot.

    python3 mujoco_arm.py --urdf robots/ur5e.urdf --tip tool0          # stdin/stdout
    python3 mujoco_arm.py --urdf robots/iiwa14.urdf --listen 127.0.0.1:7000
    python3 mujoco_arm.py --urdf robots/ur5e.urdf --tip tool0 --print-mjcf   # show the model

Every movement: the state is reset to the commanded joint vector at rest, the servos are
commanded to it, and the physics is stepped until the arm has settled (every joint speed below
--settle-speed for 3 checks in a row, checked every 10 steps; a move that does not settle within
--max-time simulated seconds is answered with an error). The answer is the pose of the tip
link in the base link's frame (metres, rotation from MuJoCo's unit quaternions). Each pose is a
pure function of the commanded joints, so the driver is deterministic and the order of the
movements does not matter.

The model (all choices stated, SI units):
- Links: the URDF's <inertial> where a link on the chain has one. A moving link without one gets
  a solid aluminium-like cylinder of radius 0.05 m from its origin to the next joint's origin
  (or the tip), mass 1 kg + 8 kg/m times its length (UR5e: upper arm 4.4 kg, forearm 4.3 kg).
  --payload KG (default 1) is a point mass at the tip. Branches off the chain are left out.
- Servos: a MuJoCo position actuator per joint with kp = effort / --compliance (the URDF's
  <limit effort>; the joint gives --compliance rad, default 0.02, at its rated torque; 1000
  N m/rad where no effort is given) and joint damping 2 sqrt(kp M_jj) at the commanded
  configuration (critical per joint). Armature 0.01 kg m^2 per joint. No joint range is
  enforced by the physics; requests outside the URDF limits are answered with an error.
- Gravity --gravity M_S2 (default 9.81) along -z of the root link; --gravity 0 reproduces the
  URDF's nominal forward kinematics (to 1e-15 m on the arms of robots/), a check of the conversion.
- Timestep 1 ms, implicitfast integrator, no contacts.

Logs go to stderr only; stdout carries nothing but protocol lines. Needs the mujoco and numpy
packages (examples/drivers/requirements.txt).
"""

import argparse
import json
import math
import socket
import sys
import xml.etree.ElementTree as ET

try:
    import mujoco
    import numpy as np
except ImportError as e:  # say what is missing on stderr, exit non-zero: kinedec reports it
    print(
        "mujoco_arm.py: %s (pip install -r examples/drivers/requirements.txt)" % e, file=sys.stderr
    )
    sys.exit(3)

CYLINDER_RADIUS = 0.05  # m, the stand-in link's radius
LINK_BASE_MASS = 1.0  # kg, every stand-in link (motor and housing)
LINK_MASS_PER_METRE = 8.0  # kg/m
ARMATURE = 0.01  # kg m^2, rotor inertia seen at each joint
DEFAULT_KP = 1000.0  # N m/rad (or N/m), joints without <limit effort>
TIMESTEP = 0.001  # s
CHECK_EVERY = 10  # steps between settle checks
CHECKS_IN_A_ROW = 3


class UrdfError(Exception):
    """A URDF the driver cannot turn into a serial arm."""


def numbers(text, count, what):
    """count floats from a whitespace-separated attribute, or a UrdfError naming it."""
    parts = (text or "").split()
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != count or not all(math.isfinite(v) for v in values):
        raise UrdfError("%s: expected %d finite numbers, got %r" % (what, count, text))
    return values


def rpy_matrix(r, p, y):
    """URDF's fixed-axis roll-pitch-yaw: Rz(y) Ry(p) Rx(r)."""
    cr, sr, cp, sp, cy, sy = (
        math.cos(r),
        math.sin(r),
        math.cos(p),
        math.sin(p),
        math.cos(y),
        math.sin(y),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def origin_of(element, what):
    """(position, rotation matrix) of an <origin> child; identity when absent."""
    origin = element.find("origin")
    if origin is None:
        return np.zeros(3), np.eye(3)
    xyz = numbers(origin.get("xyz", "0 0 0"), 3, what + " origin xyz")
    rpy = numbers(origin.get("rpy", "0 0 0"), 3, what + " origin rpy")
    return np.array(xyz), rpy_matrix(*rpy)


def quat_of(rotation):
    """MuJoCo's w x y z unit quaternion of a rotation matrix."""
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rotation).reshape(9))
    return q


class Joint:
    """One URDF joint on the chain: its origin in the parent link, axis, type, limit, effort."""

    def __init__(self, element):
        self.name = element.get("name")
        self.kind = element.get("type")
        self.parent = (
            element.find("parent").get("link") if element.find("parent") is not None else None
        )
        self.child = (
            element.find("child").get("link") if element.find("child") is not None else None
        )
        if not self.name or not self.parent or not self.child:
            raise UrdfError("a <joint> needs a name, a <parent link> and a <child link>")
        what = "joint %s" % self.name
        self.pos, self.rot = origin_of(element, what)
        axis = element.find("axis")
        self.axis = (
            np.array(numbers(axis.get("xyz"), 3, what + " axis"))
            if axis is not None
            else np.array([1.0, 0, 0])
        )
        self.limit = None
        self.effort = None
        limit = element.find("limit")
        if limit is not None:
            if limit.get("effort") is not None:
                self.effort = numbers(limit.get("effort"), 1, what + " limit effort")[0]
            if self.kind in ("revolute", "prismatic"):
                lo = numbers(limit.get("lower", "0"), 1, what + " limit lower")[0]
                hi = numbers(limit.get("upper", "0"), 1, what + " limit upper")[0]
                if lo > hi:
                    raise UrdfError("%s: lower limit %r above upper %r" % (what, lo, hi))
                self.limit = [lo, hi]
        if self.kind in ("revolute", "prismatic") and self.limit is None:
            raise UrdfError("%s: a %s joint needs a <limit>" % (what, self.kind))
        if self.kind not in ("revolute", "continuous", "prismatic", "fixed"):
            raise UrdfError("%s: type %r cannot be on a serial arm" % (what, self.kind))
        if self.kind != "fixed":
            norm = float(np.linalg.norm(self.axis))
            if norm == 0.0:
                raise UrdfError("%s: zero axis" % what)
            self.axis = self.axis / norm

    @property
    def moving(self):
        return self.kind != "fixed"


class Arm:
    """The root-to-tip path of a URDF, with the base link somewhere on it."""

    def __init__(self, path, base=None, tip=None):
        try:
            root_element = ET.parse(path).getroot()
        except (OSError, ET.ParseError) as e:
            raise UrdfError("%s: %s" % (path, e))
        self.name = root_element.get("name") or "urdf-arm"
        links = {}
        for link in root_element.findall("link"):
            links[link.get("name")] = link
        joints = [Joint(j) for j in root_element.findall("joint")]
        by_child = {}
        children = {}
        for j in joints:
            for link in (j.parent, j.child):
                if link not in links:
                    raise UrdfError("joint %s names the undeclared link %r" % (j.name, link))
            if j.child in by_child:
                raise UrdfError("link %r has two parents" % j.child)
            by_child[j.child] = j
            children.setdefault(j.parent, []).append(j.child)
        roots = [name for name in links if name not in by_child]
        if len(roots) != 1:
            raise UrdfError("expected one root link, found %s" % roots)
        root = roots[0]
        base = base or root
        if base not in links:
            raise UrdfError("--base %r is not a link of %s" % (base, path))
        if tip is None:
            leaves = sorted(self._leaves(base, children))
            if len(leaves) != 1:
                raise UrdfError(
                    "%r has %d leaves below it (%s): choose one with --tip"
                    % (base, len(leaves), ", ".join(leaves))
                )
            tip = leaves[0]
        if tip not in links:
            raise UrdfError("--tip %r is not a link of %s" % (tip, path))
        # The joints from the root to the tip, in order.
        path_joints = []
        link = tip
        while link in by_child:
            path_joints.append(by_child[link])
            link = by_child[link].parent
        path_joints.reverse()
        chain_links = [root] + [j.child for j in path_joints]
        if base not in chain_links:
            raise UrdfError("tip %r is not below base %r" % (tip, base))
        self.root, self.base, self.tip = root, base, tip
        self.links = {name: links[name] for name in chain_links}
        self.joints = path_joints
        start = chain_links.index(base)
        # Joints above the base are held at zero (welded); the arm's joints are those below it.
        self.arm_joints = [j for j in path_joints[start:] if j.moving]
        for j in path_joints[:start]:
            if j.moving:
                print(
                    "mujoco_arm.py: joint %s above the base is held at 0" % j.name, file=sys.stderr
                )
        if not self.arm_joints:
            raise UrdfError("no moving joint between %r and %r" % (base, tip))

    @staticmethod
    def _leaves(link, children):
        stack, leaves = [link], []
        while stack:
            here = stack.pop()
            below = children.get(here, [])
            if not below:
                leaves.append(here)
            stack.extend(below)
        return leaves

    def limits(self):
        """The hello's limits, or None when a continuous joint has none."""
        if any(j.limit is None for j in self.arm_joints):
            return None
        return [list(j.limit) for j in self.arm_joints]


def fullinertia(rot, principal):
    """MJCF fullinertia (ixx iyy izz ixy ixz iyz) of a diagonal inertia turned by rot."""
    i = rot @ np.diag(principal) @ rot.T
    return [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def stand_in_inertial(segment):
    """(mass, centre, fullinertia) of the cylinder from the link origin to segment."""
    length = float(np.linalg.norm(segment))
    mass = LINK_BASE_MASS + LINK_MASS_PER_METRE * length
    r = CYLINDER_RADIUS
    axial, across = mass * r * r / 2.0, mass * (3.0 * r * r + length * length) / 12.0
    if length > 0.0:
        z = segment / length
        helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
        x = np.cross(helper, z)
        x /= np.linalg.norm(x)
        rot = np.column_stack([x, np.cross(z, x), z])
    else:
        rot = np.eye(3)
    return mass, segment / 2.0, fullinertia(rot, [across, across, axial])


def urdf_inertial(link, what):
    """(mass, centre, fullinertia) of a link's <inertial>, or None."""
    inertial = link.find("inertial")
    if inertial is None:
        return None
    mass_el = inertial.find("mass")
    mass = numbers(mass_el.get("value") if mass_el is not None else None, 1, what + " mass")[0]
    pos, rot = origin_of(inertial, what + " inertial")
    el = inertial.find("inertia")
    get = lambda k: numbers(el.get(k, "0") if el is not None else "0", 1, what + " " + k)[0]
    ixx, ixy, ixz, iyy, iyz, izz = (get(k) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
    i = rot @ np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]) @ rot.T
    if mass <= 0.0:
        return None
    return mass, pos, [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


def fmt(values):
    return " ".join(repr(float(v)) for v in values)


def build_mjcf(arm, compliance, gravity, payload):
    """The MJCF text of the arm, and the kp of each arm joint."""
    joints = arm.joints
    arm_names = {j.name for j in arm.arm_joints}
    # For each moving link, the segment to the next moving joint's origin (or the tip).
    segment = {}
    for k, j in enumerate(joints):
        if not j.moving:
            continue
        offset_pos, offset_rot = np.zeros(3), np.eye(3)
        for later in joints[k + 1 :]:
            offset_pos = offset_pos + offset_rot @ later.pos
            offset_rot = offset_rot @ later.rot
            if later.moving:
                break
        segment[j.child] = offset_pos
    kps = []
    lines = []
    actuators = []
    indent = "    "
    depth = 2
    for k, j in enumerate(joints):
        body = '%s<body name="%s" pos="%s" quat="%s">' % (
            indent * depth,
            j.child,
            fmt(j.pos),
            fmt(quat_of(j.rot)),
        )
        lines.append(body)
        depth += 1
        pad = indent * depth
        inertial = urdf_inertial(arm.links[j.child], "link %s" % j.child)
        if inertial is None and j.moving:
            inertial = stand_in_inertial(segment[j.child])
        if j.child == arm.tip and payload > 0.0:
            r = 0.03
            pay = (payload, np.zeros(3), [0.4 * payload * r * r] * 3 + [0.0, 0.0, 0.0])
            inertial = pay if inertial is None else combine(inertial, pay)
        if inertial is not None:
            mass, centre, full = inertial
            lines.append(
                '%s<inertial mass="%r" pos="%s" fullinertia="%s"/>'
                % (pad, mass, fmt(centre), fmt(full))
            )
        if j.moving and j.name in arm_names:
            kind = "slide" if j.kind == "prismatic" else "hinge"
            lines.append(
                '%s<joint name="%s" type="%s" axis="%s" armature="%r"/>'
                % (pad, j.name, kind, fmt(j.axis), ARMATURE)
            )
            kp = (j.effort / compliance) if j.effort else DEFAULT_KP
            kps.append(kp)
            actuators.append('    <position name="%s" joint="%s" kp="%r"/>' % (j.name, j.name, kp))
    for _ in joints:
        depth -= 1
        lines.append("%s</body>" % (indent * depth))
    xml = "\n".join(
        [
            '<mujoco model="%s">' % arm.name,
            '  <compiler angle="radian" autolimits="true"/>',
            '  <option timestep="%r" gravity="0 0 %r" integrator="implicitfast">'
            % (TIMESTEP, -gravity),
            '    <flag contact="disable"/>',
            "  </option>",
            "  <worldbody>",
        ]
        + lines
        + ["  </worldbody>", "  <actuator>"]
        + actuators
        + ["  </actuator>", "</mujoco>", ""]
    )
    return xml, kps


def combine(a, b):
    """Two (mass, centre, fullinertia) about their own centres, as one about the joint centre."""
    ma, ca, ia = a
    mb, cb, ib = b
    m = ma + mb
    c = (ma * np.asarray(ca) + mb * np.asarray(cb)) / m

    def about(mass, centre, full):
        ixx, iyy, izz, ixy, ixz, iyz = full
        i = np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
        d = np.asarray(centre) - c
        return i + mass * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

    i = about(ma, ca, ia) + about(mb, cb, ib)
    return m, c, [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]


class MujocoArm:
    """The simulated arm: move to a joint vector, settle, observe base_T_tip."""

    def __init__(self, arm, compliance, gravity, payload, settle_speed, max_time):
        self.arm = arm
        self.mjcf, self.kp = build_mjcf(arm, compliance, gravity, payload)
        self.model = mujoco.MjModel.from_xml_string(self.mjcf)
        self.data = mujoco.MjData(self.model)
        self.settle_speed = settle_speed
        self.max_steps = int(math.ceil(max_time / TIMESTEP))
        self.tip = self.model.body(arm.tip).id
        self.base = self.model.body(arm.base).id if arm.base != arm.root else 0

    def move_and_observe(self, q):
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = q
        d.ctrl[:] = q
        mujoco.mj_forward(m, d)
        # The diagonal of the joint-space inertia matrix (mj_mulM: the same call in MuJoCo 3 and 4).
        diagonal = np.zeros(m.nv)
        unit, column = np.zeros(m.nv), np.zeros(m.nv)
        for k in range(m.nv):
            unit[:] = 0.0
            unit[k] = 1.0
            mujoco.mj_mulM(m, d, column, unit)
            diagonal[k] = column[k]
        m.dof_damping[:] = 2.0 * np.sqrt(np.asarray(self.kp) * diagonal)
        calm, steps = 0, 0
        while calm < CHECKS_IN_A_ROW:
            if steps >= self.max_steps:
                raise RuntimeError(
                    "did not settle within %g s (joint speed %.3g > %g rad/s)"
                    % (steps * TIMESTEP, float(np.max(np.abs(d.qvel))), self.settle_speed)
                )
            mujoco.mj_step(m, d, nstep=CHECK_EVERY)
            steps += CHECK_EVERY
            if not np.all(np.isfinite(d.qpos)):
                raise RuntimeError("the simulation diverged")
            calm = calm + 1 if float(np.max(np.abs(d.qvel))) < self.settle_speed else 0
        mujoco.mj_kinematics(m, d)
        world_r_tip = d.xmat[self.tip].reshape(3, 3)
        world_r_base = d.xmat[self.base].reshape(3, 3)
        rot = world_r_base.T @ world_r_tip
        pos = world_r_base.T @ (d.xpos[self.tip] - d.xpos[self.base])
        pose = [
            [float(rot[i, 0]), float(rot[i, 1]), float(rot[i, 2]), float(pos[i])] for i in range(3)
        ]
        return pose + [[0.0, 0.0, 0.0, 1.0]]


def answer(robot, limits, request):
    """The answer object to one request object."""
    rid = request.get("id") if isinstance(request, dict) else None
    q = request.get("move") if isinstance(request, dict) else None
    n = len(robot.arm.arm_joints)
    if (
        not isinstance(q, list)
        or len(q) != n
        or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in q)
    ):
        return {"id": rid, "error": "expected %d finite joint values" % n}
    if limits is not None:
        for j, (v, (lo, hi)) in enumerate(zip(q, limits)):
            if not lo <= v <= hi:
                return {"id": rid, "error": "joint %d = %r is outside [%r, %r]" % (j, v, lo, hi)}
    try:
        return {"id": rid, "pose": robot.move_and_observe(q)}
    except Exception as e:  # a failed move is an answer, not a crash
        return {"id": rid, "error": str(e)}


def send(writer, message):
    writer.write(json.dumps(message, allow_nan=False) + "\n")
    writer.flush()


def serve(robot, reader, writer):
    """Speaks the protocol until the connection ends; returns the number of movements."""
    limits = robot.arm.limits()
    hello = {
        "kinedec_driver": 1,
        "name": "mujoco-" + robot.arm.name,
        "dof": len(robot.arm.arm_joints),
    }
    if limits is not None:
        hello["limits"] = limits
    send(writer, hello)
    moves = 0
    while True:
        line = reader.readline()
        if not line:
            return moves
        if not line.strip():
            continue
        try:
            request = json.loads(line)
        except ValueError as e:
            send(writer, {"id": None, "error": "not JSON: %s" % e})
            continue
        send(writer, answer(robot, limits, request))
        moves += 1


def main(argv):
    parser = argparse.ArgumentParser(
        prog="mujoco_arm.py",
        description="kinedec driver: a URDF arm sagging under gravity in MuJoCo",
    )
    parser.add_argument("--urdf", required=True, help="the arm's URDF file")
    parser.add_argument("--base", help="base link (default: the root link)")
    parser.add_argument("--tip", help="end-effector link (default: the only leaf below the base)")
    parser.add_argument(
        "--compliance",
        type=float,
        default=0.02,
        help="servo deflection at rated effort, rad (default 0.02)",
    )
    parser.add_argument(
        "--gravity", type=float, default=9.81, help="m/s^2 along -z of the root link (default 9.81)"
    )
    parser.add_argument(
        "--payload", type=float, default=1.0, help="point mass at the tip, kg (default 1)"
    )
    parser.add_argument(
        "--settle-speed", type=float, default=1e-7, help="settled below this joint speed, rad/s"
    )
    parser.add_argument(
        "--max-time", type=float, default=20.0, help="simulated seconds a move may take to settle"
    )
    parser.add_argument(
        "--listen", metavar="HOST:PORT", help="serve TCP connections instead of stdin/stdout"
    )
    parser.add_argument(
        "--once", action="store_true", help="with --listen: exit after the first connection"
    )
    parser.add_argument(
        "--print-mjcf", action="store_true", help="print the generated MJCF to stdout and exit"
    )
    args = parser.parse_args(argv[1:])
    for name in ("compliance", "settle_speed", "max_time"):
        value = getattr(args, name)
        if not (math.isfinite(value) and value > 0.0):
            parser.error("--%s must be a positive number, got %r" % (name.replace("_", "-"), value))
    if not (math.isfinite(args.gravity) and math.isfinite(args.payload) and args.payload >= 0.0):
        parser.error("--gravity must be finite and --payload finite and >= 0")
    try:
        arm = Arm(args.urdf, args.base, args.tip)
        robot = MujocoArm(
            arm, args.compliance, args.gravity, args.payload, args.settle_speed, args.max_time
        )
    except (UrdfError, ValueError) as e:
        print("mujoco_arm.py: %s" % e, file=sys.stderr)
        return 2
    if args.print_mjcf:
        sys.stdout.write(robot.mjcf)
        return 0
    print(
        "mujoco_arm.py: %s, %d joints %s, tip %s in %s, mujoco %s"
        % (
            arm.name,
            len(arm.arm_joints),
            [j.name for j in arm.arm_joints],
            arm.tip,
            arm.base,
            mujoco.__version__,
        ),
        file=sys.stderr,
        flush=True,
    )
    if args.listen is None:
        moves = serve(robot, sys.stdin, sys.stdout)
        print("mujoco_arm.py: end of input after %d movements" % moves, file=sys.stderr)
        return 0
    host, _, port = args.listen.rpartition(":")
    try:
        server = socket.create_server((host, int(port)))
    except (OSError, ValueError) as e:
        print("mujoco_arm.py: cannot listen on %s: %s" % (args.listen, e), file=sys.stderr)
        return 2
    with server:
        bound = server.getsockname()
        print("listening on tcp://%s:%d" % (bound[0], bound[1]), file=sys.stderr, flush=True)
        while True:
            connection, peer = server.accept()
            with connection:
                connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                reader = connection.makefile("r", encoding="utf-8", newline="\n")
                writer = connection.makefile("w", encoding="utf-8", newline="\n")
                try:
                    moves = serve(robot, reader, writer)
                    print(
                        "mujoco_arm.py: %s closed after %d movements" % (peer[0], moves),
                        file=sys.stderr,
                    )
                except OSError as e:
                    print("mujoco_arm.py: connection from %s: %s" % (peer[0], e), file=sys.stderr)
            if args.once:
                return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
