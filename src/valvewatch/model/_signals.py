"""The fitted predictor's signal shapes and prediction: the bodies behind the
input checks of :meth:`NarxPredictor.fit` and ``predict``, and of ``predict`` and ``score``.

The prediction functions take the fitted network (:attr:`NarxPredictor.network_`), not the
estimator."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import ParameterError
from .._validation import Options, check
from ..metrics import fit_percent, predicted
from ._many import FreeRun
from ._prediction import Network, as_batch, extra_batch, initial_state

__all__ = [
    "Mode",
    "fit_signals",
    "free_run_blocks_with",
    "free_runner_with",
    "join_extra",
    "predict_with",
    "score_with",
]

Mode = Literal["free-run", "one-step"]

#: In ``fit``, a 2-D array of shape (n, k) with k at most this and below n is read as k
#: signal columns of one record (k = 1: the signal itself), not as n records of k samples.
_MAX_COLUMNS = 16


def _one_signal(a: Any, name: str, *, columns: bool) -> Any:
    """``a`` with a single column (n, 1), n > 1, as the signal (n,).

    With ``columns`` (``fit``), a tall and narrow array (n, k), 1 < k <= 16, k < n,
    is k signal columns of one record, inputs the predictor does not take yet: refused.
    Otherwise a 2-D array is a batch of records, one per row. Lists of records are
    checked record by record.
    """
    if isinstance(a, list | tuple) and a and all(np.ndim(x) >= 1 for x in a):
        return [_one_signal(x, name, columns=columns) for x in a]
    arr = np.asarray(a)
    if arr.ndim != 2 or arr.shape[0] <= 1:
        return a
    if arr.shape[1] == 1:
        return arr[:, 0]
    if columns and arr.shape[1] <= _MAX_COLUMNS and arr.shape[1] < arr.shape[0]:
        raise ParameterError(
            parameter=name,
            expected="one signal (NarxPredictor takes one input and one output signal): "
            "shape (n_samples,) or (n_samples, 1); several records as rows "
            "(n_records, n_samples) or a list of 1-D arrays",
            given=a,
            shown=f"shape {arr.shape}, {arr.shape[1]} signal columns of one record",
        )
    return a


def join_extra(
    u: Any, y: Any, extra: Any, names: tuple[str, str, str] = ("u", "y", "extra")
) -> tuple[list[NDArray[np.float64]], list[NDArray[np.float64]]]:
    """A multi-input record as the fit takes it: pieces (n, 1 + k) of the input and its
    ``k`` extra inputs, and the output's pieces.

    ``u``, ``y`` as for ``fit`` (one record (n,), records (n_records, n) or a list of
    segments); ``extra`` of shape (n, k) (or (n,) for k = 1), (n_records, n, k) or a list
    of (n_s, k) arrays, one per segment, aligned with ``u``.
    """
    if isinstance(u, list | tuple):
        ups = [np.asarray(a, dtype=np.float64) for a in u]
        yps = [np.asarray(a, dtype=np.float64) for a in y]
    else:
        ua = np.asarray(u, dtype=np.float64)
        ups = [ua] if ua.ndim == 1 else list(ua)
        ya = np.asarray(y, dtype=np.float64)
        yps = [ya] if ya.ndim == 1 else list(ya)
    if isinstance(extra, list | tuple):
        eps = [np.asarray(e, dtype=np.float64) for e in extra]
    else:
        ea = np.asarray(extra, dtype=np.float64)
        eps = [ea] if ea.ndim <= 2 and len(ups) == 1 else list(ea)
    eps = [e[:, None] if e.ndim == 1 else e for e in eps]
    widths = {e.shape[1] if e.ndim == 2 else -1 for e in eps}
    if len(eps) != len(ups) or len(widths) != 1 or -1 in widths or 0 in widths:
        raise ParameterError(
            parameter=names[2],
            expected=f"for each record of '{names[0]}' an array of shape (n_samples, n_extra), "
            "n_extra >= 1 the same for all",
            given=extra,
            shown=f"shapes {[e.shape for e in eps]} for records of {[a.shape for a in ups]}",
        )
    bad = [
        i for i, (a, e) in enumerate(zip(ups, eps, strict=True)) if a.ndim != 1 or len(e) != a.size
    ]
    if bad:
        i = bad[0]
        raise ParameterError(
            parameter=names[2],
            expected=f"arrays with as many samples as '{names[0]}' in every record",
            given=extra,
            shown=f"shape {eps[i].shape} for an input of shape {ups[i].shape}",
        )
    pieces = [np.ascontiguousarray(np.column_stack([a, e])) for a, e in zip(ups, eps, strict=True)]
    return pieces, yps


def fit_signals(
    u: Any, y: Any, u_val: Any, y_val: Any, extra: Any, extra_val: Any
) -> tuple[Any, Any, Any, Any]:
    """The records of :meth:`NarxPredictor.fit` in the forms the fit's steps take.

    Columns (n, 1) become signals; with ``extra``, the records become lists of pieces
    (n, 1 + k) of the input and its extra inputs (:func:`join_extra`).
    """
    u, y = _one_signal(u, "u", columns=True), _one_signal(y, "y", columns=True)
    if u_val is not None:
        u_val = _one_signal(u_val, "u_val", columns=True)
    if y_val is not None:
        y_val = _one_signal(y_val, "y_val", columns=True)
    if extra is not None:
        u, y = join_extra(u, y, extra)
        if u_val is not None or extra_val is not None:
            if u_val is None or extra_val is None or y_val is None:
                raise ParameterError(
                    parameter="extra_val",
                    expected="given with 'u_val' and 'y_val' for a model with extra inputs, "
                    "or none of the three",
                    given=extra_val,
                    shown="None" if extra_val is None else "an array without both of them",
                )
            u_val, y_val = join_extra(u_val, y_val, extra_val, ("u_val", "y_val", "extra_val"))
    elif extra_val is not None:
        raise ParameterError(
            parameter="extra_val",
            expected="None for a model without extra inputs",
            given=extra_val,
            shown="an array given without 'extra'",
        )
    return u, y, u_val, y_val


def predict_with(
    net: Network,
    u: ArrayLike,
    y: ArrayLike | None = None,
    *,
    y_init: ArrayLike | None = None,
    mode: Mode = "free-run",
    extra: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """The output ``net`` predicts for input ``u`` (see :meth:`NarxPredictor.predict`)."""
    check("predict", "mode", mode, Options(("free-run", "one-step")))
    u = _one_signal(u, "u", columns=False)
    y = None if y is None else _one_signal(y, "y", columns=False)
    u2, y2, single = as_batch(u, y)
    v3 = extra_batch(extra, u2, single, net.orders.n_extra)
    if mode == "one-step":
        if y2 is None:
            raise ParameterError(
                parameter="y",
                expected="the measured output, which mode='one-step' needs",
                given=None,
                owner="predict",
            )
        res = net.one_step(u2, y2, v3)
    else:
        y0 = initial_state(u2, y2, y_init, net.orders.max_lag, net.scaling)
        res = net.free_run(u2, y0, v3)
    return res[0] if single else res


def free_run_blocks_with(
    net: Network,
    u: ArrayLike,
    *,
    y_init: ArrayLike,
    stops: Sequence[int],
    extra: ArrayLike | None = None,
) -> Iterator[NDArray[np.float64]]:
    """The free run ``predict_with(net, u, y_init=y_init, extra=extra)`` of one 1-D record
    in pieces ending at ``stops`` (see :meth:`NarxPredictor.free_run_blocks`)."""
    u = _one_signal(u, "u", columns=False)
    u2, _, single = as_batch(u, None)
    if not single:
        raise ParameterError(
            parameter="u", expected="one record, of shape (n,)", given=u,
            owner="free_run_blocks", shown=f"shape {np.shape(u)}",
        )  # fmt: skip
    n = u2.shape[1]
    ends = [int(b) for b in stops]
    if not ends or ends[-1] != n or any(b <= a for a, b in zip([0, *ends], ends, strict=False)):
        raise ParameterError(
            parameter="stops", expected=f"increasing sample indices ending at {n}",
            given=stops, owner="free_run_blocks",
        )  # fmt: skip
    v3 = extra_batch(extra, u2, single, net.orders.n_extra)
    y0 = initial_state(u2, None, y_init, net.orders.max_lag, net.scaling)
    for piece in net.free_run_blocks(u2, y0, v3, ends):
        yield piece[0]


def free_runner_with(net: Network) -> FreeRun:
    """The :class:`FreeRun` of a single-input network: ``run(u, y_init)`` for callers that
    make many short runs (the streaming detector, a few samples at a time), and, with
    :func:`free_run_many`, many valves' runs in one call."""
    if net.orders.n_extra:
        raise ParameterError(
            parameter="net",
            expected="a single-input model",
            given=net,
            owner="free_runner",
            shown="a model with extra inputs",
        )
    return FreeRun(net)


def score_with(
    net: Network,
    u: ArrayLike,
    y: ArrayLike,
    *,
    mode: Mode = "free-run",
    extra: ArrayLike | None = None,
) -> float:
    """Fit % of ``net``'s prediction over the predicted samples (see ``score``)."""
    ya = np.asarray(y, dtype=np.float64)
    yhat = predict_with(net, u, ya, mode=mode, extra=extra)
    lag = net.orders.max_lag
    return fit_percent(predicted(ya, lag), predicted(yhat, lag))
