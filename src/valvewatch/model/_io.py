"""Model files: one JSON document, arrays inline as lists, no pickle.

Layout (``format_version`` 1)::

    {
      "format": "valvewatch-narx",
      "format_version": 1,
      "package_version": "0.1.0",
      "orders": {"na": 1, "nb": 1, "nk": 1, "n_du": 0, "max_lag": 1,
                 "regressors": ["u[k-1]", "y[k-1]"]},
      "scaling": {"x_offset": [..d..], "x_scale": [..d..], "y_low": ., "y_high": .},
      "n_sigmoids": N,
      "weights": {"bias": ., "linear": [..d..],
                  "sigmoid_out": [..N..], "sigmoid_bias": [..N..],
                  "sigmoid_in": [[..d..] x N]},
      "members": [{..weights..}, ...],   (format_version 2 only)
      "analysis": {...} or null,
      "cv_curve": [[N, train_nrmse, validation_nrmse], ...],
      "training": {...},
      "detector": {...} or null,
      "estimator": {... constructor parameters ...}
    }

``training`` is the fit's summary (:meth:`FitResult.to_dict`); files written
before :class:`FitResult` name three of its fields ``val_nrmse``,
``val_fit_pct`` and ``best_single_val_nrmse`` (now ``validation_nrmse``,
``validation_fit_pct``, ``best_single_validation_nrmse``), and both spellings
are read. ``estimator`` holds every constructor parameter whose value JSON
can store (read from the constructor's signature; a ``progress`` callable or
an ``rng`` Generator are left out).

A single network is written as ``format_version`` 1. An ensemble
(``NarxPredictor(n_average=...)``) is written as ``format_version`` 2: the
best member in ``weights`` and the others, in the same layout, in
``members``; a reader that knows only version 1 thus refuses it instead of
silently predicting with one member.

Floats are written with ``repr`` precision, so a loaded model predicts bit
for bit what the saved one did.

This module converts between the JSON document and a :class:`ModelState`
and never imports the estimator: :meth:`NarxPredictor.to_state` and
:func:`valvewatch.model._files.model_from_state` convert between the
estimator and the state.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import __version__
from .._atomic import atomic_path
from .._errors import ModelFileError, ParameterError
from ._analysis import AnalysisResult
from ._network import Orders, Scaling, n_params

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "ModelState",
    "document_from_state",
    "read_model_file",
    "state_from_document",
    "write_model_file",
]

FORMAT = "valvewatch-narx"
FORMAT_VERSION = 2
_READS = (1, 2)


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
    """The JSON document of a model (format version 1 for one network, 2 for an ensemble)."""
    o, s, n = state.orders, state.scaling, state.n_sigmoids
    d = o.n_regressors
    rows = np.atleast_2d(state.members)
    extra = {"members": [_weights(th, d, n) for th in rows[1:]]} if rows.shape[0] > 1 else {}
    return {
        "format": FORMAT,
        "format_version": 2 if extra else 1,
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


class _Reader:
    def __init__(self, doc: dict[str, Any], name: str) -> None:
        self.doc = doc
        self.name = name

    def fail(self, what: str) -> ModelFileError:
        return ModelFileError(f"{self.name}: {what}")

    def get(self, obj: dict[str, Any], key: str, where: str = "") -> Any:
        if not isinstance(obj, dict) or key not in obj:
            raise self.fail(f"missing field '{where}{key}'")
        return obj[key]

    def integer(self, obj: dict[str, Any], key: str, where: str = "") -> int:
        v = self.get(obj, key, where)
        if not (isinstance(v, int) and not isinstance(v, bool)):
            raise self.fail(f"field '{where}{key}' must be an integer, got {v!r}")
        return v

    def number(self, obj: dict[str, Any], key: str, where: str = "") -> float:
        v = self.get(obj, key, where)
        if not (isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)):
            raise self.fail(f"field '{where}{key}' must be a finite number, got {v!r}")
        return float(v)

    def array(
        self, obj: dict[str, Any], key: str, shape: tuple[int, ...], where: str = ""
    ) -> np.ndarray:
        v = self.get(obj, key, where)
        try:
            a = np.array(v, dtype=np.float64)
        except (TypeError, ValueError):
            raise self.fail(f"field '{where}{key}' must be a numeric array") from None
        if a.shape != shape:
            raise self.fail(
                f"field '{where}{key}' has shape {a.shape}, expected {shape} for this model's "
                "orders and number of sigmoids"
            )
        if not np.all(np.isfinite(a)):
            raise self.fail(f"field '{where}{key}' contains non-finite values")
        return a


def _read_weights(r: _Reader, wd: Any, d: int, n: int, where: str) -> np.ndarray:
    bias = r.number(wd, "bias", where)
    linear = r.array(wd, "linear", (d,), where)
    v = r.array(wd, "sigmoid_out", (n,), where)
    c = r.array(wd, "sigmoid_bias", (n,), where)
    a = r.array(wd, "sigmoid_in", (n, d), where) if n else np.zeros((0, d))
    units = np.column_stack([v, c, a]) if n else np.zeros((0, 2 + d))
    theta = np.concatenate([[bias], linear, units.ravel()])
    assert theta.size == n_params(d, n)
    return theta


def _check_header(r: _Reader, doc: dict[str, Any]) -> int:
    """The format version, after checking the format name."""
    if doc.get("format") != FORMAT:
        raise r.fail(
            f"not a valvewatch model file (format {doc.get('format')!r}, expected {FORMAT!r})"
        )
    ver = doc.get("format_version")
    if ver not in _READS or isinstance(ver, bool):
        raise r.fail(
            f"model format version {ver!r} is not supported by valvewatch {__version__} "
            f"(it reads versions {', '.join(map(str, _READS))}); retrain the model or use a "
            "matching release"
        )
    return int(ver)


def _read_orders(r: _Reader, doc: dict[str, Any]) -> Orders:
    od = r.get(doc, "orders")
    try:
        return Orders(
            na=r.integer(od, "na", "orders."),
            nb=r.integer(od, "nb", "orders."),
            nk=r.integer(od, "nk", "orders."),
            n_du=r.integer(od, "n_du", "orders."),
        )
    except ParameterError as exc:
        raise r.fail(f"bad regressor orders: {exc}") from None


def _read_scaling(r: _Reader, doc: dict[str, Any], d: int) -> Scaling:
    sd = r.get(doc, "scaling")
    x_off = r.array(sd, "x_offset", (d,), "scaling.")
    x_scale = r.array(sd, "x_scale", (d,), "scaling.")
    if np.any(x_scale <= 0):
        raise r.fail("field 'scaling.x_scale' must be positive")
    y_low = r.number(sd, "y_low", "scaling.")
    y_high = r.number(sd, "y_high", "scaling.")
    if not y_low < y_high:
        raise r.fail("field 'scaling.y_low' must be below 'scaling.y_high'")
    return Scaling(
        x_offset=np.ascontiguousarray(x_off),
        x_scale=np.ascontiguousarray(x_scale),
        y_low=y_low,
        y_high=y_high,
    )


def _read_members(r: _Reader, doc: dict[str, Any], ver: int, d: int, n: int) -> NDArray[np.float64]:
    """Parameter rows: ``weights`` first, then (version 2) every entry of ``members``."""
    rows = [_read_weights(r, r.get(doc, "weights"), d, n, "weights.")]
    if ver == 2:
        md = r.get(doc, "members")
        if not isinstance(md, list) or not md:
            raise r.fail("field 'members' must be a non-empty list of weight objects")
        rows += [_read_weights(r, w, d, n, f"members[{i}].") for i, w in enumerate(md)]
    return np.ascontiguousarray(np.vstack(rows))


def _read_record(
    r: _Reader, doc: dict[str, Any]
) -> tuple[AnalysisResult | None, list[tuple[int, float, float]], dict[str, Any]]:
    """The analysis table, the cross-validation curve and the training summary."""
    an = doc.get("analysis")
    try:
        analysis = None if an is None else AnalysisResult.from_dict(an)
    except (KeyError, TypeError, ValueError, AttributeError):
        raise r.fail("field 'analysis' is malformed") from None
    curve = r.get(doc, "cv_curve")
    try:
        cv_curve = [(int(p[0]), float(p[1]), float(p[2])) for p in curve]
    except (TypeError, ValueError, IndexError, KeyError):
        raise r.fail("field 'cv_curve' must be a list of [N, train_error, val_error]") from None
    tr = doc.get("training") or {}
    if not isinstance(tr, dict):
        raise r.fail("field 'training' must be an object")
    return analysis, cv_curve, tr


def state_from_document(doc: Any, name: str = "model") -> ModelState:
    """The model a JSON document describes, every field checked.

    Raises
    ------
    ModelFileError
        If a field is missing, malformed or inconsistent with the orders.
    """
    if not isinstance(doc, dict):
        raise ModelFileError(f"{name}: not a valvewatch model file (the JSON is not an object)")
    r = _Reader(doc, name)
    ver = _check_header(r, doc)
    orders = _read_orders(r, doc)
    n = r.integer(doc, "n_sigmoids")
    if not 0 <= n <= 10000:
        raise r.fail(f"field 'n_sigmoids' must be 0..10000, got {n}")
    scaling = _read_scaling(r, doc, orders.n_regressors)
    members = _read_members(r, doc, ver, orders.n_regressors, n)
    est = doc.get("estimator") or {}
    est = est if isinstance(est, dict) else {}  # advisory: a malformed one is ignored
    if isinstance(est.get("sigmoid_grid"), list):
        est = {**est, "sigmoid_grid": tuple(est["sigmoid_grid"])}
    analysis, cv_curve, training = _read_record(r, doc)
    det = doc.get("detector")
    if det is not None and not isinstance(det, dict):
        raise r.fail("field 'detector' must be an object or null")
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
    )


def read_model_file(path: str | os.PathLike[str]) -> ModelState:
    """Read and check a model file written by :meth:`NarxPredictor.save`.

    Raises
    ------
    ModelFileError
        If the file is missing, not JSON, of another format or format version,
        or its arrays do not have the shapes its orders imply.
    """
    p = Path(path)
    name = str(path)
    if not p.exists():
        raise ModelFileError(f"{name}: no such model file")
    if p.is_dir():
        raise ModelFileError(f"{name}: is a folder, not a model file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelFileError(f"{name}: cannot read the model file ({type(exc).__name__})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ModelFileError(
            f"{name}: not a valvewatch model file (invalid JSON at line {exc.lineno})"
        ) from None
    return state_from_document(doc, name)
