"""Training time and peak memory of ``NarxPredictor.fit`` against record length; one JSON object.

Usage: python benchmarks/bench_train_scaling.py [--sizes 3000 10000 30000 100000 300000]
       [--timeout 600] [--seed 0]

Each size is trained in a fresh process (so that its peak resident memory is its
own) on the paper's valve (Ts 2 s, Tc 1 s, F 0.05, dt 0.1 s, measurement noise std
0.002, band-limited uniform input from seed 1), with the estimator's defaults
(analysis, cross-validated N, three starts; the last 25 % held out for
validation). Reported per size: the whole ``fit`` time and the time of each of its
steps (``FitResult.seconds``), the peak resident set size of the process (MiB,
``ru_maxrss``, which includes the interpreter, numpy and the compiled kernels), the
samples the fit trained on (``n_train``) and, when the record was longer than
``max_fit_samples``, the training samples given (``n_train_offered``), and the
validation NRMSE (on the whole held-out quarter). A size that does not finish
within ``--timeout`` s is reported as ``"timeout"``. ``per_sample_us`` is the fit
time over the record length: flat means linear growth.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")


def _one(n: int, seed: int) -> dict[str, object]:
    import numpy as np

    from valvewatch.excitation import band_limited_uniform
    from valvewatch.model import NarxPredictor
    from valvewatch.valve import simulate

    g = np.random.default_rng(1)
    u = band_limited_uniform(n, rng=g)
    y = simulate(u, dt=0.1, noise_std=0.002, rng=g)
    # compile the kernels on a small record first: the time measured is the fit's
    NarxPredictor(n_sigmoids=2, n_starts=1, rng=seed).fit(u[:600], y[:600])
    t0 = time.perf_counter()
    m = NarxPredictor(rng=seed).fit(u, y)
    seconds = time.perf_counter() - t0
    fr = m.fit_result_
    assert fr is not None
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        "samples": n,
        "fit_s": round(seconds, 3),
        "per_sample_us": round(1e6 * seconds / n, 2),
        "peak_rss_mib": round(peak_mib, 1),
        "steps_s": {
            "analysis": round(fr.seconds.analysis, 3),
            "sweep": round(fr.seconds.sweep, 3),
            "final": round(fr.seconds.final, 3),
        },
        "n_train": fr.n_train,
        "n_train_offered": getattr(fr, "n_train_offered", None),
        "n_sigmoids": m.n_sigmoids_,
        "validation_nrmse": round(fr.validation_nrmse, 5),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[3000, 10000, 30000, 100000, 300000])
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--one", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.one is not None:
        print(json.dumps(_one(a.one, a.seed)))
        return
    rows: list[object] = []
    for n in a.sizes:
        cmd = [sys.executable, __file__, "--one", str(n), "--seed", str(a.seed)]
        try:
            out = subprocess.run(cmd, capture_output=True, text=True, timeout=a.timeout, check=True)
            rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
        except subprocess.TimeoutExpired:
            rows.append({"samples": n, "fit_s": "timeout", "timeout_s": a.timeout})
        except subprocess.CalledProcessError as exc:
            rows.append({"samples": n, "error": exc.stderr.strip().splitlines()[-1:]})
        print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
    print(
        json.dumps(
            {
                "benchmark": "train_scaling",
                "python": platform.python_version(),
                "machine": platform.machine(),
                "cpus": os.cpu_count(),
                "seed": a.seed,
                "results": rows,
            },
            indent=1,
        )
    )


if __name__ == "__main__":
    main()
