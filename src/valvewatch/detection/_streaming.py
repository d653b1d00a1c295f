"""Streaming detection: feed samples as they arrive, get a verdict per completed window.

:class:`StreamingDetector` gives exactly what :func:`valvewatch.detection.detect` gives on
the whole record (with ``restart="segment"``), but sample by sample or chunk by chunk,
keeping only the samples of the windows still open. The predictor's recurrence is carried
across chunks: each chunk is predicted from the last ``n0`` inputs and predictions of the
previous one (``n0 = start_samples(predictor)``, the model's largest lag), which is the
same computation as one free run over the whole segment. Call :meth:`reset` after a gap:
the next sample starts a new segment (the predictor restarts from the measured output,
and no window spans the gap).
"""

from __future__ import annotations

from collections.abc import Callable, Generator
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._errors import DataError, ParameterError
from ._base import DecisionRule, check_rule_fits
from ._energies import DEFAULT_WINDOW, one_window_energies, window_bounds
from ._predictor import Predictor, extra_inputs_of, start_samples

__all__ = ["FreeRunRequest", "StreamingDetector", "WindowVerdict", "run_steps"]

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class FreeRunRequest:
    """A free run a detector step waits for: ``run(u, y_init)``, the predictor's runner.

    :meth:`StreamingDetector.update_steps` yields one and takes the prediction back, so
    that a caller with many detectors can run all their requests at once (the live
    monitor, with :func:`valvewatch.model.free_run_many`); :func:`run_steps` runs them
    one by one.
    """

    run: Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]
    u: NDArray[np.float64]
    y_init: NDArray[np.float64]


def run_steps(steps: Generator[FreeRunRequest, NDArray[np.float64], T]) -> T:
    """Drive ``steps`` to its end, each request run by its own runner; return its value."""
    try:
        req = next(steps)
        while True:
            req = steps.send(req.run(req.u, req.y_init))
    except StopIteration as stop:
        out: T = stop.value
        return out


@dataclass(frozen=True)
class WindowVerdict:
    """The verdict on one completed window (sample indices count from the last reset)."""

    start: int
    end: int
    energy_input: float
    energy_output: float
    energy_residual: float
    score: float
    faulty: bool


class StreamingDetector:
    """Online version of the detector of the paper's Fig. 2.

    Parameters
    ----------
    predictor : Predictor
        Model of the healthy valve.
    rule : DecisionRule
        A fitted decision rule; its ``score`` and ``predict`` give each window's score
        and verdict, as in :func:`~valvewatch.detection.detect`, and a rule calibrated
        for another window length or predictor is refused.
    window : int
        Samples per window (default 160).
    step : int, optional
        Samples between window starts (default ``window``).

    Examples
    --------
    >>> import numpy as np
    >>> from valvewatch.detection import CommonThreshold
    >>> from valvewatch.evaluation import PhysicalPredictor
    >>> from valvewatch.valve import simulate
    >>> u = np.r_[np.full(100, 0.2), np.full(220, 0.7)]
    >>> y = simulate(u)
    >>> det = StreamingDetector(PhysicalPredictor(), CommonThreshold(1e-3))
    >>> [v.faulty for k in range(0, 320, 7) for v in det.update(u[k:k + 7], y[k:k + 7])]
    [False, False]
    """

    def __init__(
        self,
        predictor: Predictor,
        rule: DecisionRule,
        *,
        window: int = DEFAULT_WINDOW,
        step: int | None = None,
    ) -> None:
        window_bounds(0, window, step)  # validates
        if extra_inputs_of(predictor):
            raise ParameterError(
                "The streaming detector takes single-input predictors; this one has "
                f"{extra_inputs_of(predictor)} extra measured input(s) (use detect on records)."
            )
        check_rule_fits(rule, predictor, window)
        self.predictor = predictor
        self.rule = rule
        self.window = int(window)
        self.step = int(window) if step is None else int(step)
        self._lag = start_samples(predictor)
        # a predictor may offer a runner for many short free runs (NarxPredictor does):
        # the same numbers as predict(), without its checks and set-up at every chunk
        runner = getattr(predictor, "free_runner", None)
        self._run = runner() if callable(runner) else None
        # the rule's own verdict when it defines one, else score > threshold (the same)
        self._own_verdict = type(rule).predict is not DecisionRule.predict
        self.reset()

    @property
    def next_window_end(self) -> int:
        """Samples of the segment seen when the next window completes (its end index)."""
        return self._next_start + self.window

    def reset(self) -> None:
        """Start a new segment: the next sample restarts the predictor and the windows."""
        self.n_seen = 0
        self._next_start = 0
        self._offset = 0  # index of the first buffered sample
        self._u = np.zeros(0)
        self._y = np.zeros(0)
        self._r = np.zeros(0)
        self._u_tail = np.zeros(0)
        self._yhat_tail = np.zeros(0)
        #: The predicted position of the samples given to the last :meth:`update` (its
        #: first samples of a segment, which start the recurrence, are the measured ones).
        self.last_prediction: NDArray[np.float64] = np.zeros(0)

    def _predict(
        self, u: NDArray[np.float64], y: NDArray[np.float64]
    ) -> Generator[FreeRunRequest, NDArray[np.float64], NDArray[np.float64]]:
        lag = self._lag
        out = np.empty(u.size)
        i = 0
        if self._yhat_tail.size < lag:  # the first samples of a segment start the recurrence
            k = min(lag - self._yhat_tail.size, u.size)
            out[:k] = y[:k]
            self._u_tail = np.concatenate((self._u_tail, u[:k]))
            self._yhat_tail = np.concatenate((self._yhat_tail, y[:k]))
            i = k
        if i < u.size:
            uu = np.concatenate((self._u_tail, u[i:]))
            if self._run is not None:
                yhat = yield FreeRunRequest(self._run, uu, self._yhat_tail)
            else:
                yhat = np.asarray(
                    self.predictor.predict(uu, y_init=self._yhat_tail.copy(), mode="free-run"),
                    dtype=np.float64,
                )
            out[i:] = yhat[lag:]
            self._u_tail = uu[-lag:]
            self._yhat_tail = yhat[-lag:]
        return out

    def update(self, u: ArrayLike, y: ArrayLike) -> list[WindowVerdict]:
        """Add samples; return the verdicts of the windows completed by them (maybe none).

        Parameters
        ----------
        u, y : array_like of shape (n,) (or scalars)
            New samples of the normalised input and the measured position.
        """
        return run_steps(self.update_steps(u, y))

    def update_steps(
        self, u: ArrayLike, y: ArrayLike
    ) -> Generator[FreeRunRequest, NDArray[np.float64], list[WindowVerdict]]:
        """:meth:`update` as a generator: it yields the free run it needs (at most one,
        a :class:`FreeRunRequest`), takes the prediction sent back, and returns the
        verdicts; the same numbers as :meth:`update` when the prediction is the request's
        own ``run(u, y_init)``."""
        ua = np.atleast_1d(np.asarray(u, dtype=np.float64))
        ya = np.atleast_1d(np.asarray(y, dtype=np.float64))
        if ua.ndim != 1 or ua.shape != ya.shape:
            raise ParameterError(
                f"The 'u' and 'y' arguments must be 1-D of one length. Got {ua.shape} and "
                f"{ya.shape}."
            )
        if not (np.all(np.isfinite(ua)) and np.all(np.isfinite(ya))):
            raise ParameterError(
                "The samples contain NaN or infinite values; call reset() at a gap."
            )
        if ua.size == 0:
            return []
        yhat = yield from self._predict(ua, ya)
        self.last_prediction = yhat
        r = ya - yhat
        r[: max(0, self._lag - self.n_seen)] = 0.0  # the starting samples, as in residual()
        self._u = np.concatenate((self._u, ua))
        self._y = np.concatenate((self._y, ya))
        self._r = np.concatenate((self._r, r))
        self.n_seen += ua.size
        out = []
        while self._next_start + self.window <= self.n_seen:
            a = self._next_start - self._offset
            sl = slice(a, a + self.window)
            e = one_window_energies(self._u[sl], self._y[sl], self._r[sl])
            score = float(self.rule.score(e)[0])
            if self._own_verdict:
                faulty = bool(self.rule.predict(e)[0])
            else:
                faulty = score > self.rule.threshold_
            out.append(
                WindowVerdict(
                    start=self._next_start,
                    end=self._next_start + self.window,
                    energy_input=float(e.input[0]),
                    energy_output=float(e.output[0]),
                    energy_residual=float(e.residual[0]),
                    score=score,
                    faulty=faulty,
                )
            )
            self._next_start += self.step
        keep = max(0, self._next_start - self._offset)
        if keep:
            self._u, self._y, self._r = self._u[keep:], self._y[keep:], self._r[keep:]
            self._offset += keep
        return out

    # --- resumable state (for the live monitor's store) ---------------------------------
    # Kept apart from the detection logic above: state() captures every attribute that
    # reset() initialises, and from_state() restores them, so a detector can be stopped,
    # its state written as JSON, and resumed to give exactly the verdicts it would have
    # given without the stop.

    STATE_VERSION = 1

    def state(self, *, lists: bool = True) -> dict[str, object]:
        """The detector's resumable state as a JSON-able dict.

        It holds the samples of the windows still open and the predictor's recurrence
        (its last inputs and predictions), not the predictor or the rule: give those to
        :meth:`from_state` again. With ``lists=False`` the samples are copies as 1-D
        arrays (to be made lists later, away from a time-critical loop).

        Examples
        --------
        >>> import json, numpy as np
        >>> from valvewatch.detection import CommonThreshold
        >>> from valvewatch.evaluation import PhysicalPredictor
        >>> from valvewatch.valve import simulate
        >>> u = np.r_[np.full(100, 0.2), np.full(220, 0.7)]; y = simulate(u)
        >>> a = StreamingDetector(PhysicalPredictor(), CommonThreshold(1e-3))
        >>> _ = a.update(u[:200], y[:200])
        >>> s = json.loads(json.dumps(a.state()))
        >>> b = StreamingDetector.from_state(PhysicalPredictor(), CommonThreshold(1e-3), s)
        >>> a.update(u[200:], y[200:]) == b.update(u[200:], y[200:])
        True
        """

        def conv(a: NDArray[np.float64]) -> object:
            return a.tolist() if lists else a.copy()

        return {
            "version": self.STATE_VERSION,
            "window": self.window,
            "step": self.step,
            "lag": self._lag,
            "n_seen": self.n_seen,
            "next_start": self._next_start,
            "offset": self._offset,
            "u": conv(self._u),
            "y": conv(self._y),
            "r": conv(self._r),
            "u_tail": conv(self._u_tail),
            "yhat_tail": conv(self._yhat_tail),
        }

    @classmethod
    def from_state(
        cls, predictor: Predictor, rule: DecisionRule, state: dict[str, object]
    ) -> StreamingDetector:
        """A detector resumed from what :meth:`state` returned.

        Raises
        ------
        DataError
            If the state is malformed, of another version, or does not fit the
            predictor (another model order).
        """
        try:
            version = state["version"]
            if version != cls.STATE_VERSION:
                raise DataError(
                    f"streaming detector state has version {version!r}; this valvewatch reads "
                    f"version {cls.STATE_VERSION}"
                )
            det = cls(
                predictor,
                rule,
                window=int(state["window"]),  # type: ignore[call-overload]
                step=int(state["step"]),  # type: ignore[call-overload]
            )
            if int(state["lag"]) != det._lag:  # type: ignore[call-overload]
                raise DataError(
                    f"streaming detector state was made for a model with {state['lag']} output "
                    f"lags; this model has {det._lag}"
                )
            det.n_seen = int(state["n_seen"])  # type: ignore[call-overload]
            det._next_start = int(state["next_start"])  # type: ignore[call-overload]
            det._offset = int(state["offset"])  # type: ignore[call-overload]
            arrays = {}
            for name in ("u", "y", "r", "u_tail", "yhat_tail"):
                a = np.asarray(state[name], dtype=np.float64)
                if a.ndim != 1 or not np.all(np.isfinite(a)):
                    raise DataError(f"streaming detector state field {name!r} is malformed")
                arrays[name] = a
        except (KeyError, TypeError, ValueError) as exc:
            if isinstance(exc, DataError):
                raise
            raise DataError(f"malformed streaming detector state: {exc}") from None
        n_buf = det.n_seen - det._offset
        if not (
            arrays["u"].size == arrays["y"].size == arrays["r"].size == n_buf
            and arrays["u_tail"].size == arrays["yhat_tail"].size <= det._lag
            and 0 <= det._offset <= det._next_start + det.step
        ):
            raise DataError("streaming detector state is inconsistent (buffer sizes)")
        det._u, det._y, det._r = arrays["u"], arrays["y"], arrays["r"]
        det._u_tail, det._yhat_tail = arrays["u_tail"], arrays["yhat_tail"]
        return det
