"""Candidate position predictors of the DAMADICS detector, compared on healthy data only.

Usage: python benchmarks/damadics_position_models.py [--seed 0] [--fresh-seed 99]

Fits each candidate predictor of X' on the benchmark detector's training hour (DGen's
signals, A3, the training seed that ``train_damadics_detector(rng=seed)`` uses) and
prints, as JSON, the rms of its free-run residual on a fresh healthy hour (noise seed
``--fresh-seed``) and the 99.95 % quantile of its 60 s window energy. No fault scenario
is used: this is how the detector's position predictor was chosen.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from valvewatch.evaluation.damadics._detector import pressure_features
from valvewatch.evaluation.damadics._record import DgenRecord, dgen_record
from valvewatch.model import NarxPredictor

#: name: (constructor arguments, pressures as extra inputs, linear pressure term)
CANDIDATES = {
    "CV, 2/2/nk1, 4 sigmoids, linear pressure term (before)": (
        {"na": 2, "nb": 2, "n_sigmoids": 4}, False, True),
    "CV, 2/2/nk0, 4 sigmoids, linear pressure term": (
        {"na": 2, "nb": 2, "nk": 0, "n_sigmoids": 4}, False, True),
    "CV + P1', P2' (2 lags), 2/2/nk1, 4 sigmoids": (
        {"na": 2, "nb": 2, "n_sigmoids": 4, "extra_nb": 2}, True, False),
    "CV + P1', P2' (2 lags), 2/2/nk1, 4 sigmoids, linear term": (
        {"na": 2, "nb": 2, "n_sigmoids": 4, "extra_nb": 2}, True, True),
    "CV + P1', P2' (2 lags), 2/2/nk0, 2 sigmoids": (
        {"na": 2, "nb": 2, "nk": 0, "n_sigmoids": 2, "extra_nb": 2}, True, False),
    "CV + P1', P2' (2 lags), 2/2/nk0, 4 sigmoids": (
        {"na": 2, "nb": 2, "nk": 0, "n_sigmoids": 4, "extra_nb": 2}, True, False),
    "CV + P1', P2' (2 lags), 2/2/nk0, 4 sigmoids, linear term (chosen)": (
        {"na": 2, "nb": 2, "nk": 0, "n_sigmoids": 4, "extra_nb": 2}, True, True),
    "CV + P1', P2' (2 lags), 2/3/nk0, 8 sigmoids": (
        {"na": 2, "nb": 3, "nk": 0, "n_sigmoids": 8, "extra_nb": 2}, True, False),
}  # fmt: skip


def _extra(r: DgenRecord) -> np.ndarray:
    return np.ascontiguousarray(np.column_stack([r.p1, r.p2]))


def _evaluate(kw: dict, use_p: bool, term: bool, tr: DgenRecord, va: DgenRecord, seed) -> dict:
    t0 = time.process_time()
    m = NarxPredictor(**kw, n_starts=2, analysis=False, rng=np.random.default_rng(seed))
    m.fit(tr.cv, tr.x, extra=_extra(tr) if use_p else None)
    lag = m.max_lag_

    def pred(r: DgenRecord) -> np.ndarray:
        return m.predict(r.cv, y_init=r.x[:lag], extra=_extra(r) if use_p else None)

    coef = None
    if term:
        e = tr.x - pred(tr)
        coef, *_ = np.linalg.lstsq(pressure_features(tr.p1, tr.p2)[lag:], e[lag:], rcond=None)
    p = pred(va) + (0.0 if coef is None else pressure_features(va.p1, va.p2) @ coef)
    res = (va.x - p)[lag:]
    c = np.concatenate(([0.0], np.cumsum(res**2)))
    energy = c[60:] - c[:-60]
    return {
        "healthy_rms": float(np.sqrt(np.mean(res**2))),
        "energy_q9995": float(np.quantile(energy, 0.9995)),
        "cpu_s": time.process_time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--fresh-seed", type=int, default=99)
    a = ap.parse_args()
    s_train, _, s_narx = np.random.SeedSequence(a.seed).spawn(3)  # as the detector's training
    tr = dgen_record(3600, rng=np.random.default_rng(s_train))
    va = dgen_record(3600, rng=np.random.default_rng(a.fresh_seed))
    out = {
        name: _evaluate(kw, use_p, term, tr, va, s_narx)
        for name, (kw, use_p, term) in CANDIDATES.items()
    }
    print(json.dumps({"seed": a.seed, "fresh_seed": a.fresh_seed, "candidates": out}, indent=1))


if __name__ == "__main__":
    main()
