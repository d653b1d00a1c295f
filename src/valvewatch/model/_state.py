"""Between a fitted :class:`NarxPredictor` and the :class:`ModelState` a model file
stores. The estimator class is passed in (never imported at run time), so the
estimator can read files without an import circle."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .._errors import ModelFileError, ParameterError
from ..training import CVPoint
from ._layout import ModelState
from ._result import FitResult

if TYPE_CHECKING:
    from ._estimator import NarxPredictor

__all__ = ["model_from_state", "state_of"]


def state_of(model: NarxPredictor) -> ModelState:
    """Everything a model file stores about the fitted ``model``."""
    model._require_fitted()
    fr = getattr(model, "fit_result_", None)
    return ModelState(
        orders=model.orders_,
        scaling=model.scaling_,
        n_sigmoids=model.n_sigmoids_,
        members=model._members(),
        analysis=model.analysis_,
        cv_curve=[(int(a), float(b), float(c)) for a, b, c in model.cv_curve_],
        training={} if fr is None else fr.to_dict(),
        detector=model.detector_,
        estimator=model.get_params(),
        data=getattr(model, "data_mapping_", None),
        physical=getattr(model, "physical_fit_", None),
    )


def model_from_state(
    cls: type[NarxPredictor], state: ModelState, name: str = "model"
) -> NarxPredictor:
    """The fitted model a model file describes, an instance of ``cls``.

    ``na``, ``nb``, ``nk``, ``n_du`` and ``n_sigmoids`` are those of the
    fitted network; the other constructor parameters are the stored ones.
    """
    o = state.orders
    m = cls(na=o.na, nb=o.nb, n_sigmoids=state.n_sigmoids, nk=o.nk, n_du=o.n_du)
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
    m.physical_fit_ = state.physical
    m.file_info_ = {
        "format_version": state.format_version,
        "package_version": state.package_version,
    }
    return m
