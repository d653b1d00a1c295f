"""valvewatch's neural predictor against a linear ARX and a polynomial NARX; one JSON object.

Usage: python benchmarks/bench_compare.py [--repeats 3] [--damadics PATH]

Every method is identified on the same training data and scored in free run (the
model feeds back its own predictions, started from the measured outputs) on the
same test data. All methods are scored from sample 3 on (the largest lag any of
them uses), so each metric covers exactly the same samples.

Methods
-------
* ``narx``: :class:`valvewatch.model.NarxPredictor` with its defaults (analysis,
  cross-validated N, three starts); one fit per seed 0..repeats-1, medians reported.
* ``arx``: linear ARX ``y[k] = c + sum_i a_i y[k-i] + sum_j b_j u[k-j]`` fitted by
  least squares (one-step), run free; orders ``na, nb`` in 1..3 chosen by the
  free-run error on the validation data.
* ``sysidentpy``: SysIdentPy's FROLS polynomial NARX (degree 2, least-squares
  parameters, number of terms by AIC), run free (``predict`` with
  ``steps_ahead=None``); ``ylag, xlag`` in 1..3 chosen by the free-run error on the
  validation data. Only when ``sysidentpy`` is importable (extra ``compare``).

Validation data: the separate validation record (valve), or the last 25 % of the
training part, as NarxPredictor holds out itself (DAMADICS); ARX and SysIdentPy are
refitted on the whole training part with the chosen orders. Training time
``fit_s_median`` is the whole procedure (order search included), median of
``--repeats`` runs; ``fit_chosen_orders_s_median`` is one fit with the chosen orders.

Data sets
---------
* ``valve``: the paper's valve (Ts 2 s, Tc 1 s, F 0.05, dt 0.1 s), measurement
  noise std 0.002, band-limited uniform input; 3000-sample training, validation and
  test records from seeds 1, 2, 3 (``valve_record`` of ``bench_train.py``). Metric:
  free-run NRMSE ``rms(y - yhat) / std(y)`` on the test record.
* ``damadics``: the DAMADICS one-hour record, input ``LC74_20CV_pct``, output
  ``LC74_20X_pct`` (both 0..100 %); trained on the first 1800 samples, free-run
  fit % ``100 (1 - ||y - yhat|| / ||y - mean y||)`` on the last 1800.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
import warnings
from collections.abc import Callable
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np
from bench_train import DEFAULT_DAMADICS, valve_record

from valvewatch import metrics
from valvewatch.model import NarxPredictor

SKIP = 3  # samples not scored: the largest lag of any compared model
LAGS = (1, 2, 3)
Arr = np.ndarray


def nrmse(y: Arr, yhat: Arr) -> float:
    """NRMSE over the scored samples (all but the first ``SKIP``)."""
    return metrics.nrmse(metrics.predicted(y, SKIP), metrics.predicted(yhat, SKIP))


def fit_pct(y: Arr, yhat: Arr) -> float:
    """Fit % over the scored samples (all but the first ``SKIP``)."""
    return metrics.fit_percent(metrics.predicted(y, SKIP), metrics.predicted(yhat, SKIP))


def scores(y: Arr, yhat: Arr) -> dict[str, float]:
    if not np.all(np.isfinite(yhat)):
        return {"nrmse": float("inf"), "fit_pct": float("-inf")}
    return {"nrmse": nrmse(y, yhat), "fit_pct": fit_pct(y, yhat)}


# ---------------------------------------------------------------- linear ARX
def arx_fit(u: Arr, y: Arr, na: int, nb: int) -> Arr:
    lag = max(na, nb)
    k = np.arange(lag, y.size)
    cols = [np.ones(k.size)] + [y[k - i] for i in range(1, na + 1)]
    cols += [u[k - j] for j in range(1, nb + 1)]
    return np.linalg.lstsq(np.column_stack(cols), y[k], rcond=None)[0]


def arx_free_run(th: Arr, u: Arr, y: Arr, na: int, nb: int) -> Arr:
    lag = max(na, nb)
    yh = np.empty_like(y)
    yh[:lag] = y[:lag]
    a, b = th[1 : 1 + na], th[1 + na :]
    with np.errstate(over="ignore", invalid="ignore"):
        for k in range(lag, y.size):
            yh[k] = th[0] + a @ yh[k - na : k][::-1] + b @ u[k - nb : k][::-1]
    return yh


def arx_select(u: Arr, y: Arr, uv: Arr, yv: Arr) -> tuple[int, int]:
    best: tuple[float, int, int] | None = None
    for na, nb in product(LAGS, LAGS):
        th = arx_fit(u, y, na, nb)
        e = scores(yv, arx_free_run(th, uv, yv, na, nb))["nrmse"]
        if best is None or e < best[0]:
            best = (e, na, nb)
    assert best is not None
    return best[1], best[2]


# --------------------------------------------------------- SysIdentPy NARX
def _sysidentpy_model(ylag: int, xlag: int) -> Any:
    from sysidentpy.basis_function import Polynomial
    from sysidentpy.model_structure_selection import FROLS
    from sysidentpy.parameter_estimation import LeastSquares

    d = ylag + xlag
    n_candidates = (d + 1) * (d + 2) // 2  # monomials of degree <= 2 in d regressors
    return FROLS(
        ylag=ylag,
        xlag=xlag,
        order_selection=True,
        info_criteria="aic",
        n_info_values=min(15, n_candidates),
        estimator=LeastSquares(),
        basis_function=Polynomial(degree=2),
        model_type="NARMAX",
    )


def sid_fit(u: Arr, y: Arr, ylag: int, xlag: int) -> Any:
    m = _sysidentpy_model(ylag, xlag)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        m.fit(X=u.reshape(-1, 1), y=y.reshape(-1, 1))
    return m


def sid_free_run(m: Any, u: Arr, y: Arr) -> Arr:
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yh = m.predict(X=u.reshape(-1, 1), y=y.reshape(-1, 1), steps_ahead=None)
    return np.asarray(yh, dtype=np.float64).ravel()[: y.size]


def sid_select(u: Arr, y: Arr, uv: Arr, yv: Arr) -> tuple[int, int]:
    best: tuple[float, int, int] | None = None
    for ylag, xlag in product(LAGS, LAGS):
        e = scores(yv, sid_free_run(sid_fit(u, y, ylag, xlag), uv, yv))["nrmse"]
        if best is None or e < best[0]:
            best = (e, ylag, xlag)
    assert best is not None
    return best[1], best[2]


# ---------------------------------------------------------------- harness
Data = tuple[Arr, Arr, Arr, Arr, Arr, Arr]  # train u, y; validation u, y; test u, y


def timed(repeats: int, fn: Callable[[], Any]) -> tuple[Any, list[float]]:
    out, times = None, []
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, times


def run_arx(data: Data, refit: tuple[Arr, Arr] | None, repeats: int) -> dict[str, Any]:
    u, y, uv, yv, ut, yt = data
    fu, fy = refit if refit is not None else (u, y)

    def procedure() -> tuple[Arr, tuple[int, int]]:
        na, nb = arx_select(u, y, uv, yv)
        return arx_fit(fu, fy, na, nb), (na, nb)

    (th, (na, nb)), times = timed(repeats, procedure)
    out: dict[str, Any] = {"orders": {"na": na, "nb": nb}}
    out.update(scores(yt, arx_free_run(th, ut, yt, na, nb)))
    out["arx11"] = scores(yt, arx_free_run(arx_fit(fu, fy, 1, 1), ut, yt, 1, 1))
    out["fit_s_median"] = statistics.median(times)
    out["fit_chosen_orders_s_median"] = statistics.median(
        timed(repeats, lambda: arx_fit(fu, fy, na, nb))[1]
    )
    return out


def run_sysidentpy(data: Data, refit: tuple[Arr, Arr] | None, repeats: int) -> dict[str, Any] | str:
    try:
        import sysidentpy
    except ImportError:
        return "skipped: sysidentpy not installed"
    u, y, uv, yv, ut, yt = data
    fu, fy = refit if refit is not None else (u, y)

    def procedure() -> tuple[Any, tuple[int, int]]:
        ylag, xlag = sid_select(u, y, uv, yv)
        return sid_fit(fu, fy, ylag, xlag), (ylag, xlag)

    (m, (ylag, xlag)), times = timed(repeats, procedure)
    out: dict[str, Any] = {
        "version": getattr(sysidentpy, "__version__", "unknown"),
        "orders": {"ylag": ylag, "xlag": xlag, "degree": 2},
        "n_terms": int(m.n_terms),
    }
    out.update(scores(yt, sid_free_run(m, ut, yt)))
    out["fit_s_median"] = statistics.median(times)
    out["fit_chosen_orders_s_median"] = statistics.median(
        timed(repeats, lambda: sid_fit(fu, fy, ylag, xlag))[1]
    )
    return out


def run_narx(data: Data, given_val: bool, repeats: int, **params: Any) -> dict[str, Any]:
    """NarxPredictor per seed; without ``given_val`` it gets training + validation
    part as one record and holds out the same tail itself."""
    u, y, uv, yv, ut, yt = data
    res, times, ns = [], [], []
    for seed in range(repeats):
        t0 = time.perf_counter()
        m = NarxPredictor(**params, rng=seed)
        if given_val:
            m.fit(u, y, uv, yv)
        else:
            m.fit(np.concatenate([u, uv]), np.concatenate([y, yv]))
        times.append(time.perf_counter() - t0)
        res.append(scores(yt, m.predict(ut, yt)))
        ns.append(m.n_sigmoids_)
    return {
        "orders": {k: params.get(k, d) for k, d in (("na", 1), ("nb", 1), ("nk", 1))},
        "nrmse": statistics.median(r["nrmse"] for r in res),
        "nrmse_max": max(r["nrmse"] for r in res),
        "fit_pct": statistics.median(r["fit_pct"] for r in res),
        "fit_pct_min": min(r["fit_pct"] for r in res),
        "fit_pct_all": [r["fit_pct"] for r in res],
        "n_sigmoids_chosen": ns,
        "fit_s_median": statistics.median(times),
    }


def bench_valve(repeats: int) -> dict[str, Any]:
    (u, y), (uv, yv), (ut, yt) = valve_record(1), valve_record(2), valve_record(3)
    data = (u, y, uv, yv, ut, yt)
    NarxPredictor(n_sigmoids=2, n_starts=1, rng=0).fit(u[:500], y[:500])  # load the kernels
    return {
        "metric": "free-run NRMSE on the test record (seed 3)",
        "narx": run_narx(data, True, repeats),
        "arx": run_arx(data, None, repeats),
        "sysidentpy": run_sysidentpy(data, None, repeats),
    }


def bench_damadics(path: Path, repeats: int) -> dict[str, Any]:
    from valvewatch.data import read_dataset

    ds = read_dataset(
        path, input_col="LC74_20CV_pct", output_col="LC74_20X_pct", time_col="t_s",
        input_range=(0, 100), output_range=(0, 100),
    )  # fmt: skip
    assert ds.y is not None
    u, y = ds.u, ds.y
    n_tr = 1800
    cut = n_tr - round(0.25 * n_tr)  # NarxPredictor's own hold-out: the last 25 %
    data = (u[:cut], y[:cut], u[cut:n_tr], y[cut:n_tr], u[-1800:], y[-1800:])
    refit = (u[:n_tr], y[:n_tr])
    return {
        "metric": "free-run fit % on the last 1800 samples",
        "samples": int(u.size),
        "narx": run_narx(data, False, repeats),
        "narx_na2_nb3_nk0": run_narx(data, False, repeats, na=2, nb=3, nk=0),
        "arx": run_arx(data, refit, repeats),
        "sysidentpy": run_sysidentpy(data, refit, repeats),
        "target_fit_pct": 75.0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--damadics", type=Path, default=DEFAULT_DAMADICS)
    a = ap.parse_args()
    out: dict[str, Any] = {
        "python": platform.python_version(),
        "machine": platform.machine(),
        "cpus": os.cpu_count(),
        "load_average": list(os.getloadavg()),
        "repeats": a.repeats,
        "scored_from_sample": SKIP,
        "valve": bench_valve(a.repeats),
    }
    if a.damadics.exists():
        out["damadics"] = bench_damadics(a.damadics, a.repeats)
    else:
        out["damadics"] = f"skipped: {a.damadics.name} not found"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
