"""A model's facts as one JSON-able object: what ``model-info`` prints and the dashboard shows."""

from __future__ import annotations

from typing import Any

import valvewatch

from ._valve_model import ValveModel

__all__ = ["model_facts"]


_FIT_FIELDS = (
    "n_train",
    "n_val",
    "train_segments",
    "validation",
    "seed",
    "train_nrmse",
    "validation_nrmse",
    "validation_fit_pct",
    "n_members",
    "stable",
    "lm_status",
    "lm_iterations",
    "n_starts",
)
_DETECTOR_FIELDS = (
    "rule",
    "statistic",
    "threshold",
    "window",
    "restart",
    "false_alarm_rate",
    "false_alarm_rate_interval",
    "calibration_windows",
    "calibration_samples",
    "dt",
    "method",
    "held_out_samples",
    "references",
)


def model_facts(valve: ValveModel, path: str) -> dict[str, Any]:
    """The facts ``model-info`` prints, as one JSON-able object.

    Parameters
    ----------
    valve : ValveModel
        A valve model (as :meth:`ValveModel.load` returns it; not a bank).
    path : str
        Where it was read from (reported as ``model``).
    """
    model = valve.network
    o = model.orders_
    fr = model.fit_result_
    summary = {} if fr is None else fr.to_dict()
    det = valve.detector
    mapping = valve.data_mapping
    file_info = valve.file_info
    return {
        "model": path,
        "format_version": file_info.get("format_version"),
        "package_version": file_info.get("package_version"),
        "read_by": valvewatch.__version__,  # importlib.metadata: only when asked
        "data_mapping": None if mapping is None else mapping.to_dict(),
        "network": {
            "na": o.na,
            "nb": o.nb,
            "nk": o.nk,
            "n_du": o.n_du,
            "max_lag": o.max_lag,
            "regressors": o.names(),
            "extra_inputs": [{"nb": b, "nk": k} for b, k in o.extra],
            "n_sigmoids": model.n_sigmoids_,
            "members": int(model.members_.shape[0]),
            "parameters": model.n_params_,
        },
        "fit": None if fr is None else {k: summary[k] for k in _FIT_FIELDS if k in summary},
        "fit_seconds": None if fr is None else fr.seconds.total,
        "detector": None if det is None else {k: det.get(k) for k in _DETECTOR_FIELDS if k in det},
        "physical": None if valve.physical_fit is None else dict(valve.physical_fit),
        "physical_note": None if fr is None else fr.notes.get("physical_fit"),
    }
