"""Training time and accuracy of the neural predictor; prints one JSON object.

Usage: python benchmarks/bench_train.py [--repeats 5] [--damadics PATH] [--skip-cold]

* ``valve``: the paper's valve (Ts 2 s, Tc 1 s, F 0.05, dt 0.1 s), measurement noise
  std 0.002, band-limited uniform input; 3000-sample training, validation and test
  records (seeds 1, 2, 3). The whole ``fit`` (analysis, CV sweep over N, final fit
  with several starts) is timed ``--repeats`` times with seeds 0.. and the medians
  reported, with the free-run NRMSE on the test record of every run; ``lm_fit_s`` is
  the median time of one Levenberg-Marquardt fit of the synthesis network (linear
  neuron + 10 sigmoids, free-run output error, 100 steps, from a fixed start).
* ``compile``: the first fit in fresh processes with an empty numba cache directory
  (``cold``: compiles every kernel) and then with that cache filled (``warm``).
* ``damadics``: trained on the first 30 min of the DAMADICS record, free-run fit % on
  the last 30 min, for every seed, next to a linear ARX(1,1) fitted by least squares
  and run free the same way. Every choice (orders, N, ensemble size) is made on the
  validation part that ``fit`` holds out of the first 30 min (its last quarter,
  ``validation_fit_pct``); the last 30 min are only scored. The last config is the best
  found that way: orders (1, 4, 0) had the best validation fit among na 1..3,
  nb 1..6, nk 0..1 (single fits, N by the CV rule); N = 16 the best among 4, 8, 12,
  16 for an average of up to 16 fits (``n_average``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from valvewatch import metrics
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import simulate

HERE = Path(__file__).resolve()
DEFAULT_DAMADICS = (
    HERE.parents[1] / ".." / "shared" / "data" / "damadics-lublin-onehour"
    / "OneHourTestData_ExampleII.csv"
)  # fmt: skip


def valve_record(seed: int, n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    g = np.random.default_rng(seed)
    u = band_limited_uniform(n, rng=g)
    return u, simulate(u, dt=0.1, noise_std=0.002, rng=g)


def nrmse(y: np.ndarray, yhat: np.ndarray, lag: int) -> float:
    """NRMSE over the predicted samples (without the ``lag`` samples of initial state)."""
    return metrics.nrmse(metrics.predicted(y, lag), metrics.predicted(yhat, lag))


def fit_pct(y: np.ndarray, yhat: np.ndarray, lag: int) -> float:
    """Fit % over the predicted samples (without the ``lag`` samples of initial state)."""
    return metrics.fit_percent(metrics.predicted(y, lag), metrics.predicted(yhat, lag))


def arx11_free_run(u_tr, y_tr, u_te, y_te) -> np.ndarray:
    a = np.column_stack([u_tr[:-1], y_tr[:-1], np.ones(u_tr.size - 1)])
    th = np.linalg.lstsq(a, y_tr[1:], rcond=None)[0]
    yh = np.empty_like(y_te)
    yh[0] = y_te[0]
    for k in range(1, y_te.size):
        yh[k] = th[0] * u_te[k - 1] + th[1] * yh[k - 1] + th[2]
    return yh


def bench_valve(repeats: int) -> dict:
    (u, y), (uv, yv), (ut, yt) = valve_record(1), valve_record(2), valve_record(3)
    NarxPredictor(n_sigmoids=2, n_starts=1, rng=0).fit(u[:500], y[:500])  # load kernels
    times, errs, ns, lm_each = [], [], [], []
    for seed in range(repeats):
        t0 = time.perf_counter()
        m = NarxPredictor(rng=seed).fit(u, y, uv, yv)
        times.append(time.perf_counter() - t0)
        errs.append(nrmse(yt, m.predict(ut, y_init=yt[0]), m.max_lag_))
        ns.append(m.n_sigmoids_)
        lm_each += m.fit_result_.seconds.lm_fits
    # one LM fit of linear + 10 sigmoids from a fixed start (after the one-step pre-fit)
    from valvewatch.model import OutputError, Scaling
    from valvewatch.model._records import as_records, regressor_matrix
    from valvewatch.model._synthesis import arx_init, grow, increment_direction, random_units
    from valvewatch.training import levenberg_marquardt

    o = m.orders_
    rec = as_records(u, y, o)
    x, t = regressor_matrix(rec, o)
    sc = Scaling(x.mean(0), x.std(0), -0.1, 1.1)
    xs = (x - sc.x_offset) / sc.x_scale
    lin = arx_init(xs, t)
    th0 = grow(lin, 2, random_units(xs, increment_direction(lin, o, sc.x_scale), 10,
                                    np.random.default_rng(0)))  # fmt: skip
    th0 = levenberg_marquardt(OutputError(rec, o, sc, 10, free_run=False), th0, max_iter=30).x
    obj = OutputError(rec, o, sc, 10)
    lm_times, lm_iters = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        res = levenberg_marquardt(obj, th0, max_iter=100)
        lm_times.append(time.perf_counter() - t0)
        lm_iters.append(res.n_iter)
    return {
        "train_samples": 3000,
        "fit_s_median": statistics.median(times),
        "fit_s_all": times,
        "test_nrmse_median": statistics.median(errs),
        "test_nrmse_max": max(errs),
        "test_nrmse_all": errs,
        "n_sigmoids_chosen": ns,
        "lm_fit_s_median": statistics.median(lm_times),
        "lm_fit_iterations": lm_iters[0],
        "lm_fit_n_params": int(th0.size),
        "final_lm_fits_in_train_s_median": statistics.median(lm_each),
        "targets": {"test_nrmse_max": 0.015, "fit_s_median": 2.0, "lm_fit_s_median": 0.5},
    }


_COLD = """
import time, numpy as np
t0 = time.perf_counter()
from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import simulate
t1 = time.perf_counter()
g = np.random.default_rng(1); u = band_limited_uniform(3000, rng=g)
y = simulate(u, noise_std=0.002, rng=g)
g = np.random.default_rng(2); uv = band_limited_uniform(3000, rng=g)
yv = simulate(uv, noise_std=0.002, rng=g)
t2 = time.perf_counter()
m = NarxPredictor(rng=0).fit(u, y, uv, yv); m.predict(np.tile(uv[:160], (10, 1)))
t3 = time.perf_counter()
print(t1 - t0, t3 - t2)
"""


def bench_compile() -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("cold", "warm"):
            r = subprocess.run(
                [sys.executable, "-c", _COLD], env=env, capture_output=True, text=True, check=True
            )
            imp, fit = (float(v) for v in r.stdout.split())
            out[label] = {"import_s": imp, "first_fit_s": fit}
    return out


def bench_damadics(path: Path, repeats: int) -> dict:
    from valvewatch.data import read_dataset

    ds = read_dataset(
        path, input_col="LC74_20CV_pct", output_col="LC74_20X_pct", time_col="t_s",
        input_range=(0, 100), output_range=(0, 100),
    )  # fmt: skip
    u, y = ds.u, ds.y
    assert y is not None
    half = u.size // 2
    arx = fit_pct(y[half:], arx11_free_run(u[:half], y[:half], u[half:], y[half:]), 1)
    res: dict = {"samples": int(u.size), "arx11_free_run_fit_pct": arx, "configs": []}
    configs: list[dict] = [
        {"na": 1, "nb": 1, "nk": 1},
        {"na": 2, "nb": 3, "nk": 0},
        {"na": 1, "nb": 4, "nk": 0},
        {"na": 1, "nb": 4, "nk": 0, "n_sigmoids": 16, "n_starts": 16, "n_average": 16},
    ]
    for kw in configs:
        fits, vals, times, ns, members, stable = [], [], [], [], [], []
        for seed in range(repeats):
            t0 = time.perf_counter()
            m = NarxPredictor(**kw, rng=seed).fit(u[:half], y[:half])
            times.append(time.perf_counter() - t0)
            yh = m.predict(u[half:], y[half:])
            fits.append(fit_pct(y[half:], yh, m.max_lag_))
            vals.append(m.fit_result_.validation_fit_pct)
            ns.append(m.n_sigmoids_)
            members.append(m.fit_result_.n_members)
            stable.append(bool(m.fit_result_.stable) and bool(np.all(np.isfinite(yh))))
        res["configs"].append(
            {
                "params": kw,
                "validation_fit_pct_median": statistics.median(vals),
                "test_fit_pct_median": statistics.median(fits),
                "test_fit_pct_min": min(fits),
                "test_fit_pct_all": fits,
                "n_sigmoids_chosen": ns,
                "n_members": members,
                "all_stable": all(stable),
                "fit_s_median": statistics.median(times),
            }
        )
    res["target_fit_pct"] = 75.0
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--damadics", type=Path, default=DEFAULT_DAMADICS)
    ap.add_argument("--skip-cold", action="store_true", help="skip the cold/warm compile runs")
    a = ap.parse_args()
    out: dict = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "repeats": a.repeats,
        "valve": bench_valve(a.repeats),
    }
    if not a.skip_cold:
        out["compile"] = bench_compile()
    if a.damadics.exists():
        out["damadics"] = bench_damadics(a.damadics, a.repeats)
    else:
        out["damadics"] = f"skipped: {a.damadics.name} not found"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
