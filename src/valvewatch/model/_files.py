"""Model files for users: :func:`save_model` and :func:`load_model` (layout in :mod:`._io`)."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from .._errors import ModelFileError, ParameterError
from ..training import CVPoint
from ._estimator import NarxPredictor
from ._io import ModelState, document_from_state, read_model_file, state_from_document
from ._result import FitResult

__all__ = ["load_model", "model_from_dict", "model_from_state", "model_to_dict", "save_model"]


def model_from_state(state: ModelState, name: str = "model") -> NarxPredictor:
    """The fitted model a model file describes.

    ``na``, ``nb``, ``nk``, ``n_du`` and ``n_sigmoids`` are those of the
    fitted network; the other constructor parameters are the stored ones.
    """
    o = state.orders
    m = NarxPredictor(na=o.na, nb=o.nb, n_sigmoids=state.n_sigmoids, nk=o.nk, n_du=o.n_du)
    fixed = {"na", "nb", "nk", "n_du", "n_sigmoids"}
    params = m.get_params()
    m.set_params(**{k: v for k, v in state.estimator.items() if k in params and k not in fixed})
    try:
        m._check_params()
    except ParameterError as exc:
        bad = [k for k in getattr(exc, "params", ()) if k in state.estimator] or ["?"]
        raise ModelFileError(f"{name}: field 'estimator.{bad[0]}': {exc}") from None
    m.orders_ = o
    m.scaling_ = state.scaling
    m.n_sigmoids_ = state.n_sigmoids
    m.theta_ = np.ascontiguousarray(state.members[0])
    m.members_ = np.ascontiguousarray(state.members)
    m.analysis_ = state.analysis
    m.cv_curve_ = list(state.cv_curve)
    curve = tuple(CVPoint(*p) for p in state.cv_curve)
    m.fit_result_ = FitResult.from_dict(state.training, curve)
    m.detector_ = state.detector
    m.data_mapping_ = state.data
    m.file_info_ = {
        "format_version": state.format_version,
        "package_version": state.package_version,
    }
    return m


def model_to_dict(model: NarxPredictor) -> dict[str, Any]:
    """The JSON document of a fitted model."""
    return document_from_state(model.to_state())


def model_from_dict(doc: Any, name: str = "model") -> NarxPredictor:
    """Rebuild a fitted model from its JSON document, checking everything."""
    return model_from_state(state_from_document(doc, name), name)


def save_model(model: NarxPredictor, path: str | os.PathLike[str]) -> Path:
    """Write a fitted model to ``path`` (JSON), atomically.

    Raises
    ------
    ParameterError
        If ``detector_`` or the notes of ``fit_result_`` hold something JSON cannot store.
    """
    return model.save(path)


def load_model(path: str | os.PathLike[str]) -> NarxPredictor:
    """Read a model file written by :meth:`NarxPredictor.save`.

    Raises
    ------
    ModelFileError
        If the file is missing, not JSON, of another format or format version,
        or its arrays do not have the shapes its orders imply.
    """
    return model_from_state(read_model_file(path), str(path))
