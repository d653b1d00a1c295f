"""An extra input that is a consequence of the position: fit and fault residuals; one JSON object.

Usage: python benchmarks/bench_extra_inputs.py [--seed 0] [--damadics FILE.csv]

The paper's valve (defaults, dt 0.1 s, noise std 0.002) is trained on 3000 samples of
band-limited input (seed 1), once on its input alone and once with a measured "flow"
``1 - position + 0.002 e`` as an extra input: a variable the stem moves, as a flow or
the pressures either side of a valve are. Both models (na = nb = nk = 1, 4 sigmoid units,
one start) run free on 1600 fresh samples (seed 5) of the healthy valve and of faulty
ones (friction 10 %, pressure offsets -2 and -5 kPa), the "flow" computed from each
record's own position. Reported: the rms residual of each (fraction of stroke) and its
ratio to the healthy one. With ``--damadics`` (the real hour's CSV), the correlations
of the increments of P1, P2 and F with those of the stem X, at lags -1, 0, 1
(``corr(dv[k], dX[k+lag])``), and the fit % of a static least-squares fit of X on them.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from valvewatch.excitation import band_limited_uniform
from valvewatch.model import NarxPredictor
from valvewatch.valve import FaultSpec, ValveParams, simulate


def _flow(pos: np.ndarray, g: np.random.Generator) -> np.ndarray:
    return 1.0 - pos + 0.002 * g.standard_normal(pos.size)


def consequence(seed: int) -> dict[str, object]:
    """The residuals with and without an extra input that follows the position."""
    g = np.random.default_rng(seed)
    u = band_limited_uniform(3000, rng=1)
    y = simulate(u, noise_std=0.002, rng=g)
    kw = {"na": 1, "nb": 1, "nk": 1, "n_sigmoids": 4, "n_starts": 1, "selection_starts": 0}
    alone = NarxPredictor(**kw, rng=seed).fit(u, y)  # type: ignore[arg-type]
    withf = NarxPredictor(**kw, rng=seed).fit(u, y, extra=_flow(y, g)[:, None])  # type: ignore[arg-type]
    ut = band_limited_uniform(1600, rng=5)
    cases = {
        "healthy": {},
        "friction 10 %": {"params": ValveParams(friction=0.10)},
        "pressure offset -2 kPa": {"faults": [FaultSpec("pressure_offset", -2.0)]},
        "pressure offset -5 kPa": {"faults": [FaultSpec("pressure_offset", -5.0)]},
    }
    rows = {}
    for name, kwargs in cases.items():
        yt = simulate(ut, noise_std=0.002, rng=g, **kwargs)  # type: ignore[arg-type]
        r1 = yt[1:] - alone.predict(ut, y_init=yt[0])[1:]
        r2 = yt[1:] - withf.predict(ut, y_init=yt[0], extra=_flow(yt, g)[:, None])[1:]
        rows[name] = {
            "rms_input_alone": float(np.sqrt(np.mean(r1**2))),
            "rms_with_flow": float(np.sqrt(np.mean(r2**2))),
        }
    h = rows["healthy"]
    for r in rows.values():
        r["ratio_input_alone"] = r["rms_input_alone"] / h["rms_input_alone"]
        r["ratio_with_flow"] = r["rms_with_flow"] / h["rms_with_flow"]
    return rows


def damadics(path: str) -> dict[str, object]:
    """How the real hour's pressures and flow follow the stem."""
    import pandas as pd

    d = pd.read_csv(path)
    x = d["LC74_20X_pct"].to_numpy(float)
    dx = np.diff(x)
    out: dict[str, object] = {}
    for col in ("P74_00_P1_kPa", "P74_01_P2_kPa", "F74_00_F_t_per_h", "LC74_20CV_pct"):
        v = d[col].to_numpy(float)
        dv = np.diff(v)
        corr = {}
        for lag in (-1, 0, 1):  # corr(dv[k], dx[k + lag])
            a, b = (dv[: dv.size - lag], dx[lag:]) if lag >= 0 else (dv[-lag:], dx[:lag])
            corr[str(lag)] = float(np.corrcoef(a, b)[0, 1])
        a = np.column_stack([np.ones(x.size), v])
        coef, *_ = np.linalg.lstsq(a, x, rcond=None)
        fit = 100 * (1 - np.linalg.norm(x - a @ coef) / np.linalg.norm(x - x.mean()))
        out[col] = {"corr_dv_dx_at_lag": corr, "static_fit_pct": float(fit)}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--damadics", default=None, metavar="FILE.csv")
    args = ap.parse_args()
    doc: dict[str, object] = {"seed": args.seed, "consequence_as_input": consequence(args.seed)}
    if args.damadics:
        doc["damadics"] = damadics(args.damadics)
    print(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
