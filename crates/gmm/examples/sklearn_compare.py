"""scikit-learn's GaussianMixture against kinedec's EM from the same start, on the same data.

The Rust example `em_bench` (crates/gmm/examples/em_bench.rs) draws the paper arm's samples,
computes kinedec's k-means++ start, writes both (`DIR/data.json`, `DIR/start.json`) and times
kinedec's EM from that start. This script starts scikit-learn from the same weights, means and
precisions (`weights_init`, `means_init`, `precisions_init`, `tol=0`, the same `max_iter` and
`reg_covar`), so both run exactly the same number of E- and M-steps, and compares the final
mean log-likelihoods (relative difference) and the times.

Command line (stdout is one JSON object; progress lines go to stderr):

    python sklearn_compare.py sklearn DIR
        scikit-learn once on DIR/data.json and DIR/start.json.

    python sklearn_compare.py compare EM_BENCH DIR [--rounds R] [--threads T] [-- EM_BENCH_OPTIONS...]
        EM_BENCH is the built example (target/release/examples/em_bench). Writes the problem to
        DIR, then runs kinedec, scikit-learn, kinedec, ... (R scikit-learn runs, R + 1 kinedec
        runs, interleaved so that both see the same machine load) and reports every time, the
        medians, the ratio scikit-learn / kinedec of the medians and the relative difference of
        the final mean log-likelihoods. `--threads T` limits both to T threads (rayon's
        RAYON_NUM_THREADS for kinedec, threadpoolctl for scikit-learn's BLAS); a same-thread
        comparison is the fairer one on a loaded machine. Options after `--` go to em_bench
        (e.g. `--n 1024`).

For a caller such as bench/peers/side_by_side.py: `compare(em_bench, directory, rounds,
em_bench_args, threads)` returns the same dictionary the `compare` command prints, and
`fit_sklearn(x, start)` / `run_kinedec(em_bench, args)` time one run each.

Requirements: numpy and scikit-learn (bench/peers/requirements.txt pins the versions measured
with). scikit-learn uses the BLAS threads numpy was built with; kinedec uses rayon's default
(all cores); the JSON records both.
"""
import json
import os
import statistics
import subprocess
import sys
import time
import warnings


def load_problem(directory):
    """The samples (n x d numpy array) and the start (dict) em_bench wrote to `directory`."""
    import numpy as np

    with open(os.path.join(directory, "data.json")) as f:
        x = np.array(json.load(f), dtype=np.float64)
    with open(os.path.join(directory, "start.json")) as f:
        start = json.load(f)
    return x, start


def fit_sklearn(x, start, threads=None):
    """Fits scikit-learn's GaussianMixture from `start` (with at most `threads` BLAS threads if
    given); returns the wall and CPU seconds of `fit`, the final mean log-likelihood (`score`)
    and the iterations run."""
    import contextlib

    import numpy as np
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.mixture import GaussianMixture

    weights = np.array(start["weights"])
    gm = GaussianMixture(
        n_components=len(weights),
        covariance_type={"full": "full", "diagonal": "diag"}[start["covariance_type"]],
        tol=0.0,
        max_iter=int(start["max_iter"]),
        reg_covar=float(start["reg_covar"]),
        # Ignored for the parameters (all three are given); the cheapest to compute.
        init_params="random_from_data",
        weights_init=weights,
        means_init=np.array(start["means"]),
        precisions_init=_precisions(start),
        random_state=0,
    )
    if threads is None:
        limit = contextlib.nullcontext()
    else:
        from threadpoolctl import threadpool_limits

        limit = threadpool_limits(limits=threads)
    with warnings.catch_warnings(), limit:
        # tol = 0 never converges by design.
        warnings.simplefilter("ignore", ConvergenceWarning)
        wall, cpu = time.perf_counter(), time.process_time()
        gm.fit(x)
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    return {
        "implementation": "scikit-learn",
        "seconds": wall,
        "cpu_seconds": cpu,
        "iterations": int(gm.n_iter_),
        "final_mean_log_likelihood": float(gm.score(x)),
    }


def _precisions(start):
    """`precisions_init` in scikit-learn's shape for the covariance type."""
    import numpy as np

    p = np.array(start["precisions"])
    if start["covariance_type"] == "diagonal":
        return np.array([np.diag(m) for m in p])
    return p


def run_kinedec(em_bench, args, threads=None):
    """Runs the em_bench example once with `args` (on `threads` rayon threads if given);
    returns its JSON output."""
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    out = subprocess.run([em_bench, *args], check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout)


def compare(em_bench, directory, rounds=1, em_bench_args=(), threads=None):
    """kinedec, scikit-learn, kinedec, ... interleaved (`rounds` scikit-learn runs) on the problem
    em_bench writes to `directory`; returns times, medians, their ratio and the final
    mean log-likelihoods with their relative difference."""
    args = list(em_bench_args)
    ours = [run_kinedec(em_bench, [*args, "--write", directory], threads)]
    x, start = load_problem(directory)
    theirs = []
    for r in range(rounds):
        print(f"round {r + 1}/{rounds}: scikit-learn", file=sys.stderr, flush=True)
        theirs.append(fit_sklearn(x, start, threads))
        print(f"round {r + 1}/{rounds}: kinedec", file=sys.stderr, flush=True)
        ours.append(run_kinedec(em_bench, args, threads))
    ours_s = [o["seconds"][0] for o in ours]
    theirs_s = [t["seconds"] for t in theirs]
    ll_ours = ours[-1]["final_mean_log_likelihood"]
    ll_theirs = theirs[-1]["final_mean_log_likelihood"]
    return {
        "problem": {k: ours[0][k] for k in ("n", "d", "k", "covariance_type", "iterations")},
        "kinedec_threads": ours[0]["threads"],
        "sklearn_threads": "default" if threads is None else threads,
        "kinedec_seconds": ours_s,
        "sklearn_seconds": theirs_s,
        "sklearn_cpu_seconds": [t["cpu_seconds"] for t in theirs],
        "sklearn_iterations": theirs[-1]["iterations"],
        "kinedec_median_seconds": statistics.median(ours_s),
        "sklearn_median_seconds": statistics.median(theirs_s),
        "ratio_sklearn_over_kinedec": statistics.median(theirs_s) / statistics.median(ours_s),
        "kinedec_final_mean_log_likelihood": ll_ours,
        "sklearn_final_mean_log_likelihood": ll_theirs,
        "log_likelihood_relative_difference": abs(ll_ours - ll_theirs) / abs(ll_theirs),
    }


def main(argv):
    usage = (
        "usage: sklearn_compare.py sklearn DIR\n"
        "       sklearn_compare.py compare EM_BENCH DIR [--rounds R] [--threads T]"
        " [-- EM_BENCH_OPTIONS...]"
    )
    if len(argv) >= 2 and argv[0] == "sklearn":
        x, start = load_problem(argv[1])
        print(json.dumps(fit_sklearn(x, start)))
        return 0
    if len(argv) >= 3 and argv[0] == "compare":
        rest, extra = argv[3:], []
        if "--" in rest:
            i = rest.index("--")
            rest, extra = rest[:i], rest[i + 1:]
        opts = {"--rounds": 1, "--threads": None}
        while rest:
            if len(rest) < 2 or rest[0] not in opts or not rest[1].isdigit() or int(rest[1]) < 1:
                print(f"sklearn_compare.py: bad arguments {rest}\n{usage}", file=sys.stderr)
                return 2
            opts[rest[0]], rest = int(rest[1]), rest[2:]
        result = compare(argv[1], argv[2], opts["--rounds"], extra, opts["--threads"])
        print(json.dumps(result, indent=1))
        return 0
    print(usage, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
