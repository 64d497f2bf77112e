#!/usr/bin/env python3
"""A complete kinedec driver (protocol version 1) for a simulated planar arm.

Two revolute joints about parallel z axes, links of 0.4 m and 0.3 m. The end-effector
pose is reported in the base frame: rotation Rz(q1 + q2), position (x, y, 0).

    python3 planar_arm.py                        # serve kinedec on stdin/stdout
    python3 planar_arm.py --listen 127.0.0.1:7000  # serve one TCP connection

Only the Python standard library is used. To drive a real arm, replace move_and_observe.
"""

import json
import math
import socket
import sys

LINK_1 = 0.4  # metres
LINK_2 = 0.3
LIMITS = [[-2.0, 2.0], [-2.5, 2.5]]  # radians, per joint


def move_and_observe(q):
    """Moves to joint vector q (radians) and returns the observed 4x4 pose, row-major."""
    q1, q2 = q
    c1, s1 = math.cos(q1), math.sin(q1)
    c12, s12 = math.cos(q1 + q2), math.sin(q1 + q2)
    x = LINK_1 * c1 + LINK_2 * c12
    y = LINK_1 * s1 + LINK_2 * s12
    return [
        [c12, -s12, 0.0, x],
        [s12, c12, 0.0, y],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]


def answer(request):
    """The answer object to one request object."""
    rid = request["id"]
    q = request["move"]
    if len(q) != len(LIMITS) or not all(isinstance(v, (int, float)) for v in q):
        return {"id": rid, "error": "expected %d joint values" % len(LIMITS)}
    for j, (v, (lo, hi)) in enumerate(zip(q, LIMITS)):
        if not lo <= v <= hi:
            return {"id": rid, "error": "joint %d = %r is outside [%r, %r]" % (j, v, lo, hi)}
    try:
        return {"id": rid, "pose": move_and_observe(q)}
    except Exception as e:  # a failed move or observation is an answer, not a crash
        return {"id": rid, "error": str(e)}


def send(writer, message):
    # One line per message; allow_nan=False refuses NaN/Infinity, which JSON cannot carry.
    writer.write(json.dumps(message, allow_nan=False) + "\n")
    writer.flush()


def serve(reader, writer):
    """Speaks the protocol until kinedec closes the connection (end of file)."""
    send(writer, {"kinedec_driver": 1, "name": "planar-arm", "dof": len(LIMITS), "limits": LIMITS})
    while True:
        line = reader.readline()
        if not line:
            return
        if line.strip():
            send(writer, answer(json.loads(line)))


def main(argv):
    if len(argv) == 1:
        serve(sys.stdin, sys.stdout)
        return 0
    if len(argv) == 3 and argv[1] == "--listen":
        host, port = argv[2].rsplit(":", 1)
        with socket.create_server((host, int(port))) as server:
            bound = server.getsockname()
            print("listening on tcp://%s:%d" % (bound[0], bound[1]), file=sys.stderr, flush=True)
            connection, _ = server.accept()
            with connection:
                connection.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
                reader = connection.makefile("r", encoding="utf-8", newline="\n")
                writer = connection.makefile("w", encoding="utf-8", newline="\n")
                serve(reader, writer)
        return 0
    print("usage: planar_arm.py [--listen HOST:PORT]", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
