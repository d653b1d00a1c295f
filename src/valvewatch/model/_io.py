"""Model files: one JSON document, arrays inline as lists, no pickle.

Layout (``format_version`` 4)::

    {
      "format": "valvewatch-narx",
      "format_version": 3,
      "package_version": "0.1.0",
      "orders": {"na": 1, "nb": 1, "nk": 1, "n_du": 0, "max_lag": 1,
                 "regressors": ["u[k-1]", "y[k-1]"],
                 "extra_inputs": [{"nb": 1, "nk": 1}, ...]},   (version 4 only)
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
               "input_unit": ., "output_unit": ., "train": {...}, "validation": {...},
               "extra_inputs": [{"column": ., "name": ., "unit": ., "range": [LO, HI],
                                 "range_given": .}, ...]   (version 4 only)}
               or null,
      "physical": {"kind": "physical_fit", "version": 1, "friction": ., ...},
      "routine": {"kind": "routine", "version": 1, "detector": {...}, "report": {...}}
    }

``members`` holds the ensemble members after the best one (``weights``); it is
empty for a single network. ``data`` is the data mapping the model was trained
with (:class:`~valvewatch.model.DataMapping`). A file is written in the oldest
version that holds the model: version 1 (a single network: no ``members``, no
``data``), 2 (an ensemble: ``members`` not empty, no ``data``), or 3 (a model
with a data mapping, as ``valvewatch train`` writes); a reader that knows no
data mapping thus refuses a file that has one instead of reading the valve's
records with its own defaults), or 4 (a multi-input model: ``orders.extra_inputs``
gives each extra measured input's lags, and the data mapping, when there is one,
its column and range; a reader that knows no extra inputs refuses the file).
Every version is read.

``physical`` (optional, in any version) is the healthy valve's physical fit
(friction, stroke time, time constant, input offset, their errors and 95 %
intervals; the fields of ``PhysicalFit`` in :mod:`valvewatch.diagnosis`), written
only when the model has one. It needs no new version: a reader that does not know
it ignores it, and it changes no prediction and no verdict (only the diagnosis
uses it).

``routine`` (optional, in any version) is what judging windows of routine operating
data needs (``PhysicalDetector.to_dict`` of :mod:`valvewatch.diagnosis`: the healthy
fit, the residual's noise model, the operating envelope, the fault targets) and the
training record's excitation report; ``valvewatch train`` writes it beside
``physical``. It needs no new version either: a reader that does not know it ignores
it and gives today's two verdicts; one that knows it gives the five of DESIGN.md.
Here only its kind and version are checked; the parts are checked where they are
read (:mod:`valvewatch.pipeline`).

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
estimator and the state. The field checks are in :mod:`._fields` (header,
orders, scaling, weights) and :mod:`._sections` (the other sections); the
format constants, :data:`LIMITS` and :class:`ModelState` in :mod:`._layout`.
"""

from __future__ import annotations

import json
import os
import stat
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._atomic import atomic_path
from .._errors import ModelFileError, ParameterError
from ._fields import _check_header, _read_members, _read_orders, _read_scaling, _Reader
from ._layout import FORMAT, FORMAT_VERSION, LIMITS, MAX_MODEL_BYTES, ModelState
from ._mapping import DataMapping
from ._sections import (
    _read_analysis,
    _read_curve,
    _read_detector,
    _read_estimator,
    _read_physical,
    _read_routine,
    _read_training,
)

__all__ = [
    "FORMAT",
    "FORMAT_VERSION",
    "LIMITS",
    "MAX_MODEL_BYTES",
    "ModelState",
    "document_from_state",
    "read_file_text",
    "read_model_file",
    "state_from_document",
    "write_model_file",
]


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
    """The parameters JSON can store: numbers, strings, booleans, None, sequences of integers.

    ``progress`` is where the fit's lines went, not part of the model: it is never stored,
    so a model trained with or without a progress callable writes the same file.
    """
    out: dict[str, Any] = {}
    for k, v in params.items():
        if k == "progress":
            continue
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
    than read the valve's records with its own defaults), 4 when it takes extra
    measured inputs.
    """
    o, s, n = state.orders, state.scaling, state.n_sigmoids
    d = o.n_regressors
    rows = np.atleast_2d(state.members)
    members = [_weights(th, d, n) for th in rows[1:]]
    if o.extra:
        version, extra = 4, {"members": members}
    elif state.data is not None:
        version, extra = 3, {"members": members}
    else:
        version, extra = (2, {"members": members}) if members else (1, {})
    extra_orders = {"extra_inputs": [{"nb": b, "nk": k} for b, k in o.extra]} if o.extra else {}
    from .. import __version__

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
            **extra_orders,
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
    if state.data is not None or version >= 3:
        doc["data"] = None if state.data is None else state.data.to_dict()
    if state.physical is not None:
        doc["physical"] = state.physical
    if state.routine is not None:
        doc["routine"] = state.routine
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
            parameter="model",
            expected="a model whose 'detector_' and 'fit_result_.notes' are JSON-serialisable "
            "with finite numbers",
            given=state,
            owner="save_model",
            shown=f"one that cannot be saved ({exc})",
        ) from None
    p = Path(path)
    with atomic_path(p) as tmp, open(tmp, "w", encoding="utf-8") as fh:
        fh.write(text)
        fh.write("\n")
    return p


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
    orders = _read_orders(r, doc, ver)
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
    if data is not None and len(data.extra_inputs) != orders.n_extra:
        raise r.fail(
            f"field 'data.extra_inputs' names {len(data.extra_inputs)} extra inputs, the "
            f"network takes {orders.n_extra}"
        )
    physical = _read_physical(r, doc.get("physical"))
    routine = _read_routine(r, doc.get("routine"))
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
        physical=physical,
        routine=routine,
        package_version=doc.get("package_version"),
        format_version=ver,
    )


def read_file_text(
    path: str | os.PathLike[str],
    name: str,
    *,
    kind: str = "model file",
    limit: int = MAX_MODEL_BYTES,
) -> str:
    """A valvewatch file's text: a regular file of at most ``limit`` bytes, read no further.

    Every problem is a :class:`ModelFileError` naming ``name`` and the ``kind`` of file
    expected (a model file, a bank file).
    """
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise ModelFileError(f"{name}: no such {kind}") from None
    except OSError as exc:
        raise ModelFileError(f"{name}: cannot read the {kind} ({exc.strerror})") from None
    if stat.S_ISDIR(st.st_mode):
        raise ModelFileError(f"{name}: is a folder, not a {kind}")
    if not stat.S_ISREG(st.st_mode):
        raise ModelFileError(
            f"{name}: is not a regular file (a device, FIFO or socket); give a {kind}"
        )
    too_big = (
        f"{name}: is larger than the {limit // 2**20} MiB a {kind} may have; "
        f"not a valvewatch {kind}"
    )
    if st.st_size > limit:
        raise ModelFileError(too_big)
    try:
        with open(path, "rb") as fh:
            raw = fh.read(limit + 1)
    except OSError as exc:
        raise ModelFileError(f"{name}: cannot read the {kind} ({exc.strerror})") from None
    if len(raw) > limit:  # grew since the check
        raise ModelFileError(too_big)
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ModelFileError(f"{name}: not a valvewatch {kind} (not UTF-8 text)") from None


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
    text = read_file_text(path, name)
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
