"""The GIL is released while Rust computes: another Python thread keeps running during a large
batch fk, predict and learn. The main thread counts while a worker makes one call; the count
it reached while the call was running is what the worker sees change. With a switch interval
longer than the call, a call that held the GIL would leave the main thread no turn at all
(the count would stay 0; a GIL-holding call, Model.from_json of a 16 MB model, measured 0 here)."""

import sys
import threading

import numpy as np

import kinedec
from conftest import RANGES


def count_during(call):
    interval = sys.getswitchinterval()
    sys.setswitchinterval(2.0)  # longer than any call below: no forced switch during one
    try:
        return _count_during(call)
    finally:
        sys.setswitchinterval(interval)


def _count_during(call):
    counter = [0]
    seen = {}
    started = threading.Event()

    def worker():
        started.set()
        before = counter[0]
        call()
        seen["during"] = counter[0] - before

    thread = threading.Thread(target=worker)
    thread.start()
    started.wait()
    while thread.is_alive():
        counter[0] += 1
    thread.join()
    return seen["during"]


def test_batch_fk_and_predict_release_the_gil(ur5e):
    q = np.random.default_rng(0).uniform(-1, 1, (2_000_000, 6))
    assert count_during(lambda: ur5e.fk(q)) > 10_000
    model = kinedec.learn(ur5e, learner="psom", nodes=3, ranges=RANGES)
    assert count_during(lambda: model.predict(q[:200_000])) > 10_000


def test_learning_releases_the_gil(ur5e):
    assert count_during(lambda: kinedec.learn(ur5e, learner="psom", nodes=5, chains=1, ranges=RANGES)) > 10_000
