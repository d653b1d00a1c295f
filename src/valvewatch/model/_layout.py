"""The model file's format name and versions, the bounds of its numbers, and
:class:`ModelState`, what a file stores as Python objects (layout in :mod:`._io`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._analysis import AnalysisResult
from ._mapping import DataMapping
from ._network import Orders, Scaling

__all__ = ["FORMAT", "FORMAT_VERSION", "LIMITS", "MAX_MODEL_BYTES", "ModelState"]

FORMAT = "valvewatch-narx"
FORMAT_VERSION = 4
_READS = (1, 2, 3, 4)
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
    physical : dict or None
        The healthy valve's physical parameters identified on the training record
        (``PhysicalFit.to_dict`` of :mod:`valvewatch.diagnosis`; None: not identified,
        or an older file).
    routine : dict or None
        What judging routine-data windows needs at detect time and what the training
        record could show (the ``routine`` section; None: an older file, or no physical
        fit).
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
    physical: dict[str, Any] | None = None
    routine: dict[str, Any] | None = None
    package_version: str | None = None
    format_version: int = FORMAT_VERSION
