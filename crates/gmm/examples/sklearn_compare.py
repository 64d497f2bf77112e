"""scikit-learn GaussianMixture on the data and initialisation written by
`cargo run --release -p kinedec-gmm --example paper_arm -- export DIR`.

Usage: python3 sklearn_compare.py DIR
"""
import json
import sys
import time

import numpy as np
from sklearn.mixture import GaussianMixture

d = sys.argv[1] if len(sys.argv) > 1 else "/tmp/kinedec_gmm_bench"
X = np.array(json.load(open(f"{d}/data.json")))
init = json.load(open(f"{d}/init.json"))
print("data", X.shape)
for run in range(1):
    gm = GaussianMixture(
        n_components=64,
        covariance_type="full",
        tol=0.0,
        max_iter=100,
        reg_covar=1e-6,
        init_params="random_from_data",
        weights_init=np.array(init["weights"]),
        means_init=np.array(init["means"]),
        precisions_init=np.array(init["precisions"]),
        random_state=0,
    )
    t, c = time.perf_counter(), time.process_time()
    gm.fit(X)
    secs, cpu = time.perf_counter() - t, time.process_time() - c
    print(f"run {run}: sklearn EM 100 iterations from the shared init: {secs:.3f} s wall, {cpu:.3f} s CPU, "
          f"final mean log-likelihood {gm.score(X):.6f} (lower_bound_ {gm.lower_bound_:.6f}, n_iter {gm.n_iter_})")
gm = GaussianMixture(n_components=64, covariance_type="full", tol=0.0, max_iter=100,
                     reg_covar=1e-6, random_state=0)
t, c = time.perf_counter(), time.process_time()
gm.fit(X)
print(f"sklearn own kmeans init + 100 iterations: {time.perf_counter() - t:.3f} s wall, "
      f"{time.process_time() - c:.3f} s CPU, "
      f"final mean log-likelihood {gm.score(X):.6f}")
