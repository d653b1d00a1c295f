"""Running a predictor in parallel with a valve record: free-run prediction and residual.

The detector needs one thing from a model: ``predict(u, y_init=..., mode="free-run")``,
a recurrent prediction driven by the input alone and started from measured outputs.
A multi-input model (one with ``n_extra_inputs_ > 0``) also takes its extra measured
inputs, ``predict(u, y_init=..., mode="free-run", extra=v)``; the functions here pass
``extra`` on only when they are given it, so a single-input predictor never sees it.
:class:`Predictor` states that contract, so the detection layer works with the paper's
neural predictor (:class:`valvewatch.model.NarxPredictor`) and with anything else that
honours it (the exact simulator, in the tests, is a "perfect predictor").

How the recurrence is started
-----------------------------
At the start of every record (or every contiguous segment of a record, or every window
with ``restart="window"``) the predictor is given the first measured outputs ``y[0:n0]``,
``n0 = start_samples(predictor)`` (a NARX model's largest lag ``max_lag``, its
``n_init_``; 1 for the paper's valve), and from there it runs on its own: it sees the
measured input and its own past predictions, never the measured output. The residual of
the first ``n0`` samples is therefore zero by construction; they still count as samples
of their window.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Literal, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import DataError, ParameterError

__all__ = [
    "Predictor",
    "extra_inputs_of",
    "free_run",
    "predictor_signature",
    "residual",
    "residual_blocks",
    "same_predictor",
    "start_samples",
]


@runtime_checkable
class Predictor(Protocol):
    """What detection needs from a model of the healthy valve."""

    def predict(
        self,
        u: NDArray[np.float64],
        *,
        y_init: NDArray[np.float64] | None = ...,
        mode: Literal["free-run"] = ...,
    ) -> NDArray[np.float64]:
        """Free-run prediction of the output for input ``u`` (shape ``(n,)`` or ``(b, n)``)."""
        ...


def start_samples(predictor: Predictor) -> int:
    """Number of measured outputs that start the recurrence (the largest lag, >= 1).

    The predictor's ``n_init_`` (a NARX model's ``max_lag``), else ``na_`` or ``na``.
    """
    for name in ("n_init_", "na_", "na"):
        v = getattr(predictor, name, None)
        if isinstance(v, int | np.integer) and not isinstance(v, bool) and v >= 1:
            return int(v)
    return 1


def extra_inputs_of(predictor: Predictor) -> int:
    """Number of extra measured inputs ``predictor`` takes (its ``n_extra_inputs_``, else 0)."""
    v = getattr(predictor, "n_extra_inputs_", 0)
    return int(v) if isinstance(v, int | np.integer) and not isinstance(v, bool) else 0


def _check_extra(
    predictor: Predictor, ua: NDArray[np.float64], extra: ArrayLike | None
) -> NDArray[np.float64] | None:
    """``extra`` checked against the predictor and the input: shape ``(*ua.shape, k)``."""
    k = extra_inputs_of(predictor)
    if extra is None:
        if k:
            raise ParameterError(
                f"The predictor takes {k} extra measured input(s): give 'extra' of shape "
                f"{(*ua.shape, k)}."
            )
        return None
    ea = np.asarray(extra, dtype=np.float64)
    if not k:
        raise ParameterError("The 'extra' argument is given for a predictor without extra inputs.")
    if ea.shape != (*ua.shape, k):
        raise ParameterError(
            f"The 'extra' argument must have shape {(*ua.shape, k)}. Got shape {ea.shape}."
        )
    if not np.all(np.isfinite(ea)):
        raise DataError("the extra inputs contain NaN or infinite values")
    return np.ascontiguousarray(ea)


def _check_pair(u: ArrayLike, y: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    ua = np.asarray(u, dtype=np.float64)
    ya = np.asarray(y, dtype=np.float64)
    if ua.ndim not in (1, 2) or ua.shape[-1] == 0:
        raise ParameterError(
            "The 'u' argument must have shape (n_samples,) or (n_records, n_samples). "
            f"Got shape {ua.shape}."
        )
    if ya.shape != ua.shape:
        raise ParameterError(
            f"The 'y' argument must have the shape of 'u' {ua.shape}. Got shape {ya.shape}."
        )
    if not (np.all(np.isfinite(ua)) and np.all(np.isfinite(ya))):
        raise DataError("the input or the output contains NaN or infinite values")
    return ua, ya


def free_run(
    predictor: Predictor, u: ArrayLike, y: ArrayLike, extra: ArrayLike | None = None
) -> NDArray[np.float64]:
    """Free-run prediction of ``y`` from ``u``, started from the first measured outputs.

    Parameters
    ----------
    predictor : Predictor
        Model of the healthy valve.
    u : array_like of shape (n_samples,) or (n_records, n_samples)
        Valve input, normalised 0..1.
    y : array_like of the shape of ``u``
        Measured stem position, fraction of stroke; only ``y[..., :n0]`` is used
        (see :func:`start_samples`).
    extra : array_like of shape ``u.shape + (k,)``, optional
        The extra measured inputs of a multi-input predictor (required for one).

    Returns
    -------
    ndarray of the shape of ``u``
        Predicted stem position, fraction of stroke.
    """
    ua, ya = _check_pair(u, y)
    ea = _check_extra(predictor, ua, extra)
    n0 = start_samples(predictor)
    if ua.shape[-1] <= n0:
        raise DataError(
            f"a record of {ua.shape[-1]} samples is too short for a predictor that starts "
            f"from {n0} measured outputs"
        )
    y_init = np.ascontiguousarray(ya[..., :n0])
    if ea is None:
        out = predictor.predict(ua, y_init=y_init, mode="free-run")
    else:
        out = predictor.predict(ua, y_init=y_init, mode="free-run", extra=ea)  # type: ignore[call-arg]
    yhat = np.asarray(out, dtype=np.float64)
    if yhat.shape != ua.shape:
        raise ParameterError(
            f"The predictor returned shape {yhat.shape} for an input of shape {ua.shape}."
        )
    return yhat


def residual(
    predictor: Predictor, u: ArrayLike, y: ArrayLike, extra: ArrayLike | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Residual ``r = y - yhat`` of the free-run predictor, and the prediction ``yhat``.

    See :func:`free_run` for the arguments; returns ``(r, yhat)``, both of the shape of ``u``.
    The first ``start_samples(predictor)`` samples of each record have ``r == 0``.
    """
    ua, ya = _check_pair(u, y)
    yhat = free_run(predictor, ua, ya, extra)
    r = ya - yhat
    n0 = start_samples(predictor)
    r[..., :n0] = 0.0
    return r, yhat


def residual_blocks(
    predictor: Predictor,
    u: ArrayLike,
    y: ArrayLike,
    extra: ArrayLike | None,
    stops: Sequence[int],
) -> Iterator[tuple[NDArray[np.float64], NDArray[np.float64]]]:
    """:func:`residual` of one record piece by piece, ``(r, yhat)`` of each piece that ends
    at ``stops`` (increasing, the last the record's length), with the whole run's numbers.

    A predictor with ``free_run_blocks(u, y_init=..., stops=..., extra=...)`` (the
    recurrence carried from one piece to the next, :meth:`NarxPredictor.free_run_blocks`)
    is run that way, so a long record's prediction is never held at once; any other is run
    whole and its residual cut into the pieces.
    """
    ua, ya = _check_pair(u, y)
    blocks = getattr(predictor, "free_run_blocks", None)
    ends = [int(b) for b in stops]
    if blocks is None or len(ends) <= 1 or ua.ndim != 1:
        r, yhat = residual(predictor, ua, ya, extra)
        for a, b in zip([0, *ends[:-1]], ends, strict=True):
            yield r[a:b], yhat[a:b]
        return
    ea = _check_extra(predictor, ua, extra)
    n0 = start_samples(predictor)
    if ua.size <= n0:
        raise DataError(
            f"a record of {ua.size} samples is too short for a predictor that starts "
            f"from {n0} measured outputs"
        )
    y_init = np.ascontiguousarray(ya[:n0])
    kw = {} if ea is None else {"extra": ea}
    a = 0
    for b, piece in zip(ends, blocks(ua, y_init=y_init, stops=ends, **kw), strict=True):
        yhat = np.asarray(piece, dtype=np.float64)
        if yhat.shape != (b - a,):
            raise ParameterError(
                f"The predictor returned shape {yhat.shape} for the samples {a}..{b}."
            )
        r = ya[a:b] - yhat
        if a == 0:
            r[:n0] = 0.0
        yield r, yhat
        a = b


#: The probe input of :func:`predictor_signature`: eight levels held 8 samples each.
_PROBE = np.repeat([0.5, 0.2, 0.8, 0.35, 0.95, 0.05, 0.6, 0.4], 8)
_PROBE_EVERY = 4


def predictor_signature(predictor: Predictor) -> tuple[float, ...]:
    """What identifies a predictor: its free-run response to a fixed probe input.

    The probe is 64 samples of eight input levels (0.05..0.95, held 8 samples each),
    started from the position 0.5; every 4th predicted position after the starting
    samples is kept. A multi-input predictor's extra inputs are held at 0.5 (mid-range).
    A rule calibrated with one predictor stores this, so that it can
    refuse another (:func:`same_predictor`). Two models that predict the same (to 1e-6
    of stroke) on the probe count as the same; a model saved and loaded is the same.

    Returns
    -------
    tuple of float
        Predicted positions, fraction of stroke.
    """
    n0 = start_samples(predictor)
    k = extra_inputs_of(predictor)
    extra = np.full((_PROBE.size, k), 0.5) if k else None
    yhat = free_run(predictor, _PROBE, np.full(_PROBE.size, 0.5), extra)
    return tuple(float(v) for v in yhat[n0::_PROBE_EVERY])


def same_predictor(predictor: Predictor, signature: tuple[float, ...]) -> bool:
    """Whether ``predictor`` has the :func:`predictor_signature` ``signature`` (to 1e-6)."""
    mine = np.asarray(predictor_signature(predictor))
    theirs = np.asarray(signature, dtype=np.float64)
    return mine.shape == theirs.shape and bool(np.allclose(mine, theirs, rtol=0.0, atol=1e-6))
