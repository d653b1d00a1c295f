"""Model files: one JSON document, arrays inline as lists, no pickle.

Layout (``format_version`` 3)::

    {
      "format": "valvewatch-narx",
      "format_version": 3,
      "package_version": "0.1.0",
      "orders": {"na": 1, "nb": 1, "nk": 1, "n_du": 0, "max_lag": 1,
                 "regressors": ["u[k-1]", "y[k-1]"]},
      "scaling": {"x_offset": [..d..], "x_scale": [..d..], "y_low": ., "y_high": .},
      "n_sigmoids": N,
      "weights": {"bias": ., "linear": [..d..],
                  "sigmoid_out": [..N..], "sigmoid_bias": [..N..],
                  "sigmoid_in": [[..d..] x N]},
      "members": [{..weights..}, ...],
      "analysis": {...} or null,
      "cv_curve": [[N, train_nrmse, validation_nrmse], ...],
      "training": {...},
      "detector": {...} or null,
      "estimator": {... constructor parameters ...},
      "data": {"read_options": {...}, "input_name": ., "output_name": .,
               "input_unit": ., "output_unit": ., "train": {...}, "validation": {...}}
               or null
    }

``members`` holds the ensemble members after the best one (``weights``); it is
empty for a single network. ``data`` is the data mapping the model was trained
with (:class:`~valvewatch.model.DataMapping`). A file is written in the oldest
version that holds the model: version 1 (a single network: no ``members``, no
``data``), 2 (an ensemble: ``members`` not empty, no ``data``), or 3 (a model
with a data mapping, as ``valvewatch train`` writes); a reader that knows no
data mapping thus refuses a file that has one instead of reading the valve's
records with its own defaults. Every version is read.

``training`` is the fit's summary (:meth:`FitResult.to_dict`); files written
before :class:`FitResult` name three of its fields ``val_nrmse``,
``val_fit_pct`` and ``best_single_val_nrmse`` (now ``validation_nrmse``,
``validation_fit_pct``, ``best_single_validation_nrmse``), and both spellings
are read. ``estimator`` holds every constructor parameter whose value JSON
can store (read from the constructor's signature; a ``progress`` callable or
an ``rng`` Generator are left out).

Floats are written with ``repr`` precision, so a loaded model predicts bit
for bit what the saved one did.

Reading checks, before parsing, that the path is a regular file (not a FIFO
or a device) of at most :data:`MAX_MODEL_BYTES` bytes and reads no more than
that; then every field for its type, shape, finiteness and range (the limits
are in :data:`LIMITS`). Any problem is one :class:`ModelFileError` that names
the file and the field as a JSON path (``detector.threshold``,
``scaling.x_scale[1]``).

This module converts between the JSON document and a :class:`ModelState`
and never imports the estimator: :meth:`NarxPredictor.to_state` and
:func:`valvewatch.model._files.model_from_state` convert between the
estimator and the state.
"""

from __future__ import annotations

import json
import math
import os
import stat
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import __version__
from .._atomic import atomic_path
from .._errors import ModelFileError, ParameterError
from ._analysis import AnalysisResult, FamilyShare
from ._mapping import DataMapping
from ._network import Orders, Scaling, n_params

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "LIMITS",
    "MAX_MODEL_BYTES",
    "ModelState",
    "document_from_state",
    "read_model_file",
    "state_from_document",
    "write_model_file",
]

FORMAT = "valvewatch-narx"
FORMAT_VERSION = 3
_READS = (1, 2, 3)
#: Largest model file read, bytes (64 MiB; a trained model is a few kB to a few MB).
MAX_MODEL_BYTES = 64 * 2**20

#: Bounds of the network's numbers in a model file. A trained network's are far
#: inside them (the regressors are standardised, the signals normalised 0..1); a
#: value outside is a damaged or forged file, and within them every prediction
#: of an input in its range is finite.
LIMITS: dict[str, float] = {
    "weight": 1e8,  # |bias|, |linear|, |sigmoid_*|
    "x_offset": 1e6,  # |scaling.x_offset|
    "x_scale_low": 1e-12,  # scaling.x_scale, from
    "x_scale_high": 1e12,  # ... to
    "y_bound": 1e6,  # |scaling.y_low|, |scaling.y_high|
    "n_sigmoids": 10000,
    "members": 1000,
}


@dataclass(frozen=True, eq=False)
class ModelState:
    """What a model file stores, as Python objects (the estimator converts to and from it).

    Attributes
    ----------
    orders, scaling, n_sigmoids
        The network's regressor orders, scaling and number of sigmoid units.
    members : ndarray of shape (n_members, n_params)
        Parameter rows, best first.
    analysis : AnalysisResult or None
        The analysis table.
    cv_curve : list of (int, float, float)
        ``(N, train_error, val_error)`` per size tried.
    training : dict
        The training summary (JSON-serialisable).
    detector : dict or None
        The calibrated detector's document.
    estimator : mapping
        Constructor parameters (values JSON cannot store are dropped on writing).
    data : DataMapping or None
        How the training record was read (None: fitted from arrays, or an older file).
    package_version, format_version : str or None, int
        The release that wrote the file and the file's format version (as read;
        writing always records the running release and the version the content needs).
    """

    orders: Orders
    scaling: Scaling
    n_sigmoids: int
    members: NDArray[np.float64]
    analysis: AnalysisResult | None
    cv_curve: list[tuple[int, float, float]]
    training: dict[str, Any]
    detector: dict[str, Any] | None
    estimator: Mapping[str, Any]
    data: DataMapping | None = None
    package_version: str | None = None
    format_version: int = FORMAT_VERSION


def _floats(a: np.ndarray) -> list[Any]:
    out: list[Any] = np.asarray(a, dtype=np.float64).tolist()
    return out


def _weights(th: np.ndarray, d: int, n: int) -> dict[str, Any]:
    units = th[1 + d :].reshape(n, 2 + d) if n else np.zeros((0, 2 + d))
    return {
        "bias": float(th[0]),
        "linear": _floats(th[1 : 1 + d]),
        "sigmoid_out": _floats(units[:, 0]),
        "sigmoid_bias": _floats(units[:, 1]),
        "sigmoid_in": _floats(units[:, 2:]),
    }


def _storable(params: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters JSON can store: numbers, strings, booleans, None, sequences of integers."""
    out: dict[str, Any] = {}
    for k, v in params.items():
        if v is None or isinstance(v, bool | str | float):
            out[k] = v
        elif isinstance(v, int | np.integer):
            out[k] = int(v)
        elif isinstance(v, list | tuple) and all(isinstance(x, int | np.integer) for x in v):
            out[k] = [int(x) for x in v]
    return out


def document_from_state(state: ModelState) -> dict[str, Any]:
    """The JSON document of a model, in the oldest format version that holds it.

    Version 1 for a single network, 2 for an ensemble, 3 when the model has a
    data mapping (a reader that knows no mapping then refuses the file rather
    than read the valve's records with its own defaults).
    """
    o, s, n = state.orders, state.scaling, state.n_sigmoids
    d = o.n_regressors
    rows = np.atleast_2d(state.members)
    members = [_weights(th, d, n) for th in rows[1:]]
    if state.data is not None:
        version, extra = 3, {"members": members}
    else:
        version, extra = (2, {"members": members}) if members else (1, {})
    doc = {
        "format": FORMAT,
        "format_version": version,
        "package_version": __version__,
        "orders": {
            "na": o.na,
            "nb": o.nb,
            "nk": o.nk,
            "n_du": o.n_du,
            "max_lag": o.max_lag,
            "regressors": o.names(),
        },
        "scaling": {
            "x_offset": _floats(s.x_offset),
            "x_scale": _floats(s.x_scale),
            "y_low": float(s.y_low),
            "y_high": float(s.y_high),
        },
        "n_sigmoids": n,
        "weights": _weights(rows[0], d, n),
        **extra,
        "analysis": None if state.analysis is None else state.analysis.to_dict(),
        "cv_curve": [[int(a), float(b), float(c)] for a, b, c in state.cv_curve],
        "training": state.training,
        "detector": state.detector,
        "estimator": _storable(state.estimator),
    }
    if state.data is not None:
        doc["data"] = state.data.to_dict()
    return doc


def write_model_file(state: ModelState, path: str | os.PathLike[str]) -> Path:
    """Write a model's JSON document to ``path``, atomically.

    Raises
    ------
    ParameterError
        If the detector or the training summary hold something JSON cannot store.
    """
    doc = document_from_state(state)
    try:
        text = json.dumps(doc, indent=1, allow_nan=False)
    except (TypeError, ValueError) as exc:
        raise ParameterError(
            f"The model cannot be saved: 'detector_' and 'fit_result_.notes' must be "
            f"JSON-serialisable with finite numbers ({exc})."
        ) from None
    p = Path(path)
    with atomic_path(p) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.write("\n")
    return p


def _path(where: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _short(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


class _Reader:
    """Field access that fails with the model file's name and the field's JSON path."""

    def __init__(self, doc: dict[str, Any], name: str) -> None:
        self.doc = doc
        self.name = name

    def fail(self, what: str) -> ModelFileError:
        return ModelFileError(f"{self.name}: {what}")

    def bad(self, path: str, wants: str, got: Any) -> ModelFileError:
        return self.fail(f"field '{path}' must be {wants}, got {_short(got)}")

    def obj(self, v: Any, path: str) -> dict[str, Any]:
        if not isinstance(v, dict):
            raise self.bad(path, "an object", v)
        return v

    def get(self, obj: Any, key: str, where: str = "") -> Any:
        if not isinstance(obj, dict):
            raise self.bad(where or "(top level)", "an object", obj)
        if key not in obj:
            raise self.fail(f"missing field '{_path(where, key)}'")
        return obj[key]

    def integer(self, obj: Any, key: str, where: str = "", lo: int = 0, hi: int = 10**9) -> int:
        v = self.get(obj, key, where)
        if not (_is_int(v) and lo <= v <= hi):
            raise self.bad(_path(where, key), f"an integer {lo}..{hi}", v)
        return int(v)

    def number(self, obj: Any, key: str, where: str = "", bound: float = math.inf) -> float:
        v = self.get(obj, key, where)
        if not (_is_number(v) and abs(float(v)) <= bound):
            wants = "a finite number" + ("" if bound == math.inf else f" of magnitude <= {bound:g}")
            raise self.bad(_path(where, key), wants, v)
        return float(v)

    def array(
        self,
        obj: Any,
        key: str,
        shape: tuple[int, ...],
        where: str = "",
        bound: float = math.inf,
    ) -> np.ndarray:
        path = _path(where, key)
        v = self.get(obj, key, where)
        a = self._numbers(v, shape, path)
        big = np.flatnonzero(~(np.abs(a) <= bound))
        if big.size:
            i = np.unravel_index(int(big[0]), a.shape)
            at = path + "".join(f"[{j}]" for j in i)
            raise self.bad(at, f"a finite number of magnitude <= {bound:g}", a[i].item())
        return a

    def _numbers(self, v: Any, shape: tuple[int, ...], path: str) -> np.ndarray:
        """``v`` as a float array of ``shape``: nested lists of finite numbers only."""
        if len(shape) == 0:
            if not _is_number(v):
                raise self.bad(path, "a finite number", v)
            return np.array(float(v))
        if not isinstance(v, list):
            raise self.bad(path, f"a list of {shape[0]}", v)
        if len(v) != shape[0]:
            raise self.fail(
                f"field '{path}' has the wrong shape: {len(v)} entries, expected {shape[0]} "
                "for this model's orders and number of sigmoids"
            )
        rows = [self._numbers(x, shape[1:], f"{path}[{i}]") for i, x in enumerate(v)]
        return np.array(rows, dtype=np.float64).reshape(shape)


def _read_weights(r: _Reader, wd: Any, d: int, n: int, where: str) -> np.ndarray:
    r.obj(wd, where)
    w = LIMITS["weight"]
    bias = r.number(wd, "bias", where, bound=w)
    linear = r.array(wd, "linear", (d,), where, bound=w)
    v = r.array(wd, "sigmoid_out", (n,), where, bound=w)
    c = r.array(wd, "sigmoid_bias", (n,), where, bound=w)
    a = r.array(wd, "sigmoid_in", (n, d), where, bound=w) if n else np.zeros((0, d))
    units = np.column_stack([v, c, a]) if n else np.zeros((0, 2 + d))
    theta = np.concatenate([[bias], linear, units.ravel()])
    assert theta.size == n_params(d, n)
    return theta


def _check_header(r: _Reader, doc: dict[str, Any]) -> int:
    """The format version, after checking the format name."""
    if doc.get("format") != FORMAT:
        raise r.fail(
            f"not a valvewatch model file (format {_short(doc.get('format'))}, expected {FORMAT!r})"
        )
    ver = doc.get("format_version")
    if ver not in _READS or isinstance(ver, bool) or not _is_int(ver):
        raise r.fail(
            f"model format version {_short(ver)} is not supported by valvewatch {__version__} "
            f"(it reads versions {', '.join(map(str, _READS))}); retrain the model or use a "
            "matching release"
        )
    pv = doc.get("package_version")
    if pv is not None and not (isinstance(pv, str) and len(pv) <= 100):
        raise r.bad("package_version", "a version text", pv)
    return int(ver)


def _read_orders(r: _Reader, doc: dict[str, Any]) -> Orders:
    od = r.obj(r.get(doc, "orders"), "orders")
    try:
        orders = Orders(
            na=r.integer(od, "na", "orders", 1, 50),
            nb=r.integer(od, "nb", "orders", 1, 50),
            nk=r.integer(od, "nk", "orders", 0, 50),
            n_du=r.integer(od, "n_du", "orders", 0, 50),
        )
    except ParameterError as exc:
        raise r.fail(f"bad regressor orders: {exc}") from None
    if "max_lag" in od and od["max_lag"] != orders.max_lag:
        raise r.bad("orders.max_lag", f"{orders.max_lag} for these orders", od["max_lag"])
    return orders


def _read_scaling(r: _Reader, doc: dict[str, Any], d: int) -> Scaling:
    sd = r.obj(r.get(doc, "scaling"), "scaling")
    x_off = r.array(sd, "x_offset", (d,), "scaling", bound=LIMITS["x_offset"])
    x_scale = r.array(sd, "x_scale", (d,), "scaling")
    lo, hi = LIMITS["x_scale_low"], LIMITS["x_scale_high"]
    for i, v in enumerate(x_scale):
        if not lo <= v <= hi:
            raise r.bad(f"scaling.x_scale[{i}]", f"a positive number {lo:g}..{hi:g}", float(v))
    yb = LIMITS["y_bound"]
    y_low = r.number(sd, "y_low", "scaling", bound=yb)
    y_high = r.number(sd, "y_high", "scaling", bound=yb)
    if not y_low < y_high:
        raise r.fail("field 'scaling.y_low' must be below 'scaling.y_high'")
    return Scaling(
        x_offset=np.ascontiguousarray(x_off),
        x_scale=np.ascontiguousarray(x_scale),
        y_low=y_low,
        y_high=y_high,
    )


def _read_members(r: _Reader, doc: dict[str, Any], ver: int, d: int, n: int) -> NDArray[np.float64]:
    """Parameter rows: ``weights`` first, then (versions 2, 3) every entry of ``members``."""
    rows = [_read_weights(r, r.get(doc, "weights"), d, n, "weights")]
    if ver >= 2:
        md = r.get(doc, "members")
        most = int(LIMITS["members"])
        if not isinstance(md, list) or (ver == 2 and not md) or len(md) > most:
            wants = "a non-empty list" if ver == 2 else "a list"
            raise r.bad("members", f"{wants} of at most {most} weight objects", md)
        rows += [_read_weights(r, w, d, n, f"members[{i}]") for i, w in enumerate(md)]
    return np.ascontiguousarray(np.vstack(rows))


def _read_analysis(r: _Reader, an: Any) -> AnalysisResult | None:
    if an is None:
        return None
    r.obj(an, "analysis")
    rows_d = r.get(an, "rows", "analysis")
    if not isinstance(rows_d, list) or len(rows_d) > 100:
        raise r.bad("analysis.rows", "a list of at most 100 family rows", rows_d)
    rows = []
    for i, row in enumerate(rows_d):
        w = f"analysis.rows[{i}]"
        r.obj(row, w)
        fam = r.get(row, "family", w)
        if not (isinstance(fam, str) and len(fam) <= 100):
            raise r.bad(f"{w}.family", "a family name", fam)
        share = r.number(row, "share", w)
        wshare = r.number(row, "weight_share", w)
        for key, v in (("share", share), ("weight_share", wshare)):
            if not 0 <= v <= 1:
                raise r.bad(f"{w}.{key}", "a fraction 0..1", v)
        rows.append(
            FamilyShare(
                family=fam,
                units=r.integer(row, "units", w),
                selected=r.integer(row, "selected", w),
                share=share,
                weight_share=wshare,
            )
        )
    dom = r.get(an, "dominant", "analysis")
    if not (isinstance(dom, list) and all(isinstance(x, str) and len(x) <= 100 for x in dom)):
        raise r.bad("analysis.dominant", "a list of family names", dom)
    measure = an.get("measure", AnalysisResult.measure)
    if not (isinstance(measure, str) and len(measure) <= 200):
        raise r.bad("analysis.measure", "a text", measure)
    return AnalysisResult(
        rows=tuple(rows),
        dominant=tuple(dom),
        explained=r.number(an, "explained", "analysis"),
        threshold=r.number(an, "threshold", "analysis"),
        measure=measure,
    )


def _read_curve(r: _Reader, curve: Any) -> list[tuple[int, float, float]]:
    if not isinstance(curve, list) or len(curve) > 10000:
        raise r.bad("cv_curve", "a list of [N, train_error, val_error]", curve)
    out = []
    for i, p in enumerate(curve):
        w = f"cv_curve[{i}]"
        if not (isinstance(p, list) and len(p) == 3):
            raise r.bad(w, "[N, train_error, val_error]", p)
        if not (_is_int(p[0]) and 0 <= p[0] <= LIMITS["n_sigmoids"]):
            raise r.bad(f"{w}[0]", "a number of sigmoid units", p[0])
        for j in (1, 2):
            if not (_is_number(p[j]) and p[j] >= 0):
                raise r.bad(f"{w}[{j}]", "a finite NRMSE >= 0", p[j])
        out.append((int(p[0]), float(p[1]), float(p[2])))
    return out


#: Types of the training summary's fields (``FitResult``); other keys are notes.
_TRAINING_FIELDS: dict[str, tuple[str, ...]] = {
    "n_train": ("count",),
    "n_train_offered": ("count", "null"),
    "n_val": ("count",),
    "train_segments": ("count",),
    "validation": ("text",),
    "seed": ("count", "null"),
    "train_nrmse": ("error",),
    "validation_nrmse": ("error",),
    "val_nrmse": ("error",),
    "validation_fit_pct": ("number",),
    "val_fit_pct": ("number",),
    "n_members": ("count",),
    "best_single_validation_nrmse": ("error",),
    "best_single_val_nrmse": ("error",),
    "stable": ("bool",),
    "max_abs_output_slope": ("error",),
    "lm_status": ("text",),
    "lm_iterations": ("count",),
    "chosen_start": ("count",),
    "n_starts": ("count",),
    "n_lm_fits": ("count",),
    "cv_tol": ("error",),
}
_KINDS = {
    "count": (lambda v: _is_int(v) and 0 <= v <= 10**12, "an integer >= 0"),
    "text": (lambda v: isinstance(v, str) and len(v) <= 10000, "a text"),
    "null": (lambda v: v is None, "null"),
    "error": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
    "number": (_is_number, "a finite number"),
    "bool": (lambda v: isinstance(v, bool), "true or false"),
}


def _check_kinds(r: _Reader, v: Any, kinds: tuple[str, ...], path: str) -> None:
    if not any(_KINDS[k][0](v) for k in kinds):
        raise r.bad(path, " or ".join(_KINDS[k][1] for k in kinds), v)


def _read_training(r: _Reader, tr: Any) -> dict[str, Any]:
    if tr is None:
        return {}
    r.obj(tr, "training")
    for key, kinds in _TRAINING_FIELDS.items():
        if key in tr:
            _check_kinds(r, tr[key], kinds, f"training.{key}")
    if "seconds" in tr:
        sec = r.obj(tr["seconds"], "training.seconds")
        for key in ("analysis", "sweep", "final", "total"):
            if key in sec:
                _check_kinds(r, sec[key], ("error",), f"training.seconds.{key}")
        fits = sec.get("lm_fits", [])
        if not isinstance(fits, list):
            raise r.bad("training.seconds.lm_fits", "a list of times", fits)
        for i, t in enumerate(fits):
            _check_kinds(r, t, ("error",), f"training.seconds.lm_fits[{i}]")
    _finite(r, tr, "training")
    return tr


#: Fields of a stored detector, when present: check and what it wants.
_DETECTOR_FIELDS: dict[str, tuple[Any, str]] = {
    "rule": (lambda v: isinstance(v, str) and 0 < len(v) <= 100, "a rule name"),
    "threshold": (lambda v: _is_number(v) and 0 < v <= 1e12, "a positive finite number"),
    "false_alarm_rate": (lambda v: _is_number(v) and 0 < v < 1, "a fraction in (0, 1)"),
    "expected_false_alarm_rate": (lambda v: _is_number(v) and 0 <= v <= 1, "a fraction 0..1"),
    "confidence": (lambda v: v is None or (_is_number(v) and 0 < v < 1), "null or a fraction"),
    "calibration_windows": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
    "rank": (lambda v: _is_int(v) and v >= 1, "an integer >= 1"),
    "window": (lambda v: _is_int(v) and 2 <= v <= 10**8, "an integer 2..1e8"),
    "restart": (lambda v: v in ("segment", "window"), "'segment' or 'window'"),
    "calibration_step": (lambda v: v is None or (_is_int(v) and v >= 1), "null or an integer >= 1"),
    "calibration_samples": (lambda v: v is None or (_is_int(v) and v >= 0), "null or a count"),
    "dt": (lambda v: v is None or (_is_number(v) and 1e-9 <= v <= 1e9), "null or seconds > 0"),
    "statistic": (lambda v: isinstance(v, str) and len(v) <= 100, "a statistic name"),
    "n_hidden": (lambda v: _is_int(v) and 0 <= v <= 1000, "an integer 0..1000"),
    "alpha": (lambda v: _is_number(v) and v >= 0, "a finite number >= 0"),
}


def _read_detector(r: _Reader, det: Any) -> dict[str, Any] | None:
    if det is None:
        return None
    r.obj(det, "detector")
    for key, (ok, wants) in _DETECTOR_FIELDS.items():
        if key in det and not ok(det[key]):
            raise r.bad(f"detector.{key}", wants, det[key])
    iv = det.get("false_alarm_rate_interval")
    if iv is not None and not (
        isinstance(iv, list) and len(iv) == 2 and all(_is_number(x) and 0 <= x <= 1 for x in iv)
    ):
        raise r.bad("detector.false_alarm_rate_interval", "two fractions [lo, hi]", iv)
    if det.get("rule") == "one-class":
        sc = det.get("scale", [1.0, 0.0])
        if not (isinstance(sc, list) and len(sc) == 2 and all(_is_number(x) for x in sc)):
            raise r.bad("detector.scale", "two finite numbers [a, b]", sc)
        if not 1e-300 < sc[0] <= 1e300:
            raise r.bad("detector.scale[0]", "a positive normal number", sc[0])
        for key in ("threshold", "false_alarm_rate", "calibration_windows", "rank"):
            if key not in det:
                raise r.fail(f"missing field 'detector.{key}'")
        if det["rank"] > det["calibration_windows"]:
            raise r.bad("detector.rank", "at most 'detector.calibration_windows'", det["rank"])
    sig = det.get("predictor_signature")
    if sig is not None and not (isinstance(sig, list) and len(sig) <= 10**6):
        raise r.bad("detector.predictor_signature", "a list of numbers", sig)
    _finite(r, det, "detector")
    return det


def _finite(r: _Reader, v: Any, path: str) -> None:
    """Every number under ``v`` finite (the free-form parts: notes, a rule's weights)."""
    stack = [(v, path)]
    while stack:
        x, p = stack.pop()
        if isinstance(x, float) and not math.isfinite(x):
            raise r.bad(p, "a finite number", x)
        if isinstance(x, dict):
            stack += [(val, _path(p, str(k))) for k, val in x.items()]
        elif isinstance(x, list):
            stack += [(val, f"{p}[{i}]") for i, val in enumerate(x)]


def _read_estimator(r: _Reader, est: Any) -> dict[str, Any]:
    if est is None:
        return {}
    r.obj(est, "estimator")
    for k, v in est.items():
        ok = v is None or isinstance(v, bool | str) or _is_number(v)
        ok = ok or (isinstance(v, list) and len(v) <= 1000 and all(_is_int(x) for x in v))
        if not ok:
            raise r.bad(f"estimator.{k}", "a number, a text, true/false, null or integers", v)
    if isinstance(est.get("sigmoid_grid"), list):
        est = {**est, "sigmoid_grid": tuple(est["sigmoid_grid"])}
    return est


def state_from_document(doc: Any, name: str = "model") -> ModelState:
    """The model a JSON document describes, every field checked.

    Raises
    ------
    ModelFileError
        If a field is missing, malformed, out of its range or inconsistent with the
        orders; the message names ``name`` and the field's JSON path.
    """
    if not isinstance(doc, dict):
        raise ModelFileError(f"{name}: not a valvewatch model file (the JSON is not an object)")
    r = _Reader(doc, name)
    ver = _check_header(r, doc)
    orders = _read_orders(r, doc)
    n = r.integer(doc, "n_sigmoids", "", 0, int(LIMITS["n_sigmoids"]))
    scaling = _read_scaling(r, doc, orders.n_regressors)
    members = _read_members(r, doc, ver, orders.n_regressors, n)
    est = _read_estimator(r, doc.get("estimator"))
    analysis = _read_analysis(r, doc.get("analysis"))
    cv_curve = _read_curve(r, r.get(doc, "cv_curve"))
    training = _read_training(r, doc.get("training"))
    det = _read_detector(r, doc.get("detector"))
    data = None
    if ver >= 3:
        dd = r.get(doc, "data")
        data = None if dd is None else DataMapping.from_dict(dd, name)
    return ModelState(
        orders=orders,
        scaling=scaling,
        n_sigmoids=n,
        members=members,
        analysis=analysis,
        cv_curve=cv_curve,
        training=training,
        detector=det,
        estimator=est,
        data=data,
        package_version=doc.get("package_version"),
        format_version=ver,
    )


def _read_text(path: str | os.PathLike[str], name: str) -> str:
    """The file's text: a regular file of at most :data:`MAX_MODEL_BYTES`, read no further."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ModelFileError(f"{name}: no such model file") from None
    except OSError as exc:
        raise ModelFileError(f"{name}: cannot read the model file ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ModelFileError(f"{name}: is a folder, not a model file")
    if not stat.S_ISREG(st.st_mode):
        raise ModelFileError(
            f"{name}: is not a regular file (a device, FIFO or socket); give a model file"
        )
    limit = MAX_MODEL_BYTES
    too_big = (
        f"{name}: is larger than the {limit // 2**20} MiB a model file may have; "
        "not a valvewatch model file"
    )
    if st.st_size > limit:
        raise ModelFileError(too_big)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise ModelFileError(f"{name}: cannot read the model file ({exc.strerror})") from None
    if len(raw) > limit:  # grew since the check
        raise ModelFileError(too_big)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ModelFileError(f"{name}: not a valvewatch model file (not UTF-8 text)") from None


def read_model_file(path: str | os.PathLike[str]) -> ModelState:
    """Read and check a model file written by :meth:`NarxPredictor.save`.

    Raises
    ------
    ModelFileError
        If the file is missing, not a regular file, larger than
        :data:`MAX_MODEL_BYTES`, not JSON, of another format or format version,
        or any field is malformed (the message names the file and the field).
    """
    name = str(path)
    text = _read_text(path, name)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(
            f"{name}: not a valvewatch model file (invalid JSON at line {exc.lineno})"
        ) from None
    except RecursionError:
        raise ModelFileError(
            f"{name}: not a valvewatch model file (its JSON is nested too deeply)"
        ) from None
    return state_from_document(doc, name)
