"""The outcome of :meth:`NarxPredictor.fit`: a typed, frozen object (SciPy's ``OptimizeResult``)."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

from ..training import CVPoint

__all__ = ["Clock", "FitResult", "FitTimes", "OrderTrial"]


@dataclass(frozen=True)
class OrderTrial:
    """One candidate of the order search: its orders and its cheap fit's validation NRMSE."""

    na: int
    nb: int
    nk: int
    n_du: int
    validation_nrmse: float
    seconds: float

    @property
    def orders(self) -> tuple[int, int, int, int]:
        """``(na, nb, nk, n_du)``."""
        return (self.na, self.nb, self.nk, self.n_du)


@dataclass(frozen=True)
class FitTimes:
    """Wall-clock time of each step of the fit, s."""

    analysis: float
    sweep: float
    final: float
    lm_fits: tuple[float, ...]
    total: float


#: Earlier names of summary fields in model files (read, never written).
_OLD_NAMES = {
    "val_nrmse": "validation_nrmse",
    "val_fit_pct": "validation_fit_pct",
    "best_single_val_nrmse": "best_single_validation_nrmse",
}


@dataclass(frozen=True)
class FitResult:
    """What :meth:`NarxPredictor.fit` found, and how.

    Errors are free-run NRMSE, ``rms(y - yhat) / std(y)``, and fit %,
    ``100 (1 - NRMSE)`` (see :mod:`valvewatch.metrics`), over the *predicted*
    samples: every sample of each segment except its first ``max_lag``,
    which are the measured initial state.

    Attributes
    ----------
    n_train, n_val : int
        Samples of the training and the validation records.
    train_segments : int
        Segments of the training records (a recurrence never crosses one).
    validation : str
        Where the validation records came from (``"given"`` or the held-out part).
    seed : int or None
        The estimator's ``rng`` when it was an integer.
    train_nrmse, validation_nrmse : float
        Free-run NRMSE of the model (the ensemble's mean prediction) on the
        training and the validation records.
    validation_fit_pct : float
        Free-run fit % on the validation records.
    n_members : int
        Fits averaged in the prediction (1: a single network).
    best_single_validation_nrmse : float
        Validation NRMSE of the best single fit.
    stable : bool
        Whether the chosen fit passed the stability probe.
    max_abs_output_slope : float
        Largest ``sum_i |d f / d y[k-1-i]|`` over the training regressors.
    lm_status : str
        Levenberg-Marquardt status of the chosen fit.
    lm_iterations : int
        Its Levenberg-Marquardt steps.
    chosen_start : int
        Index of the chosen initialisation among ``n_starts``.
    n_starts : int
        Initialisations of the final fit.
    n_lm_fits : int
        Levenberg-Marquardt runs of the sweep and the final fits.
    cv_tol : float
        Tolerance of the cross-validation rule.
    seconds : FitTimes
        Time taken by each step.
    cv_curve : tuple of CVPoint
        The cross-validation curve (one point, the fitted size, without a sweep).
    n_train_offered : int or None
        Training samples given when the record was longer than the fit takes
        (``max_fit_samples``): ``n_train`` of them, in evenly spaced blocks, were
        fitted on. None when every training sample was.
    selection : str
        How the final fits were ranked: ``"nrmse"`` (validation NRMSE) or
        ``"detection"`` (the high quantile of the validation residual's window
        energies; see :class:`NarxPredictor`).
    validation_energy_quantile : float or None
        With ``selection="detection"``: that quantile for the model (the
        ensemble's mean prediction); None otherwise or when no validation
        segment holds a whole window.
    order_search : tuple of OrderTrial
        The candidates of the order search, in the order tried (empty when the
        orders were given).
    notes : mapping
        JSON-serialisable facts a caller adds about the fit (the data file,
        its columns and unit maps, ...), with :func:`dataclasses.replace`;
        written into the model file's training summary beside the fields above.
    """

    n_train: int
    n_val: int
    train_segments: int
    validation: str
    seed: int | None
    train_nrmse: float
    validation_nrmse: float
    validation_fit_pct: float
    n_members: int
    best_single_validation_nrmse: float
    stable: bool
    max_abs_output_slope: float
    lm_status: str
    lm_iterations: int
    chosen_start: int
    n_starts: int
    n_lm_fits: int
    cv_tol: float
    seconds: FitTimes
    cv_curve: tuple[CVPoint, ...] = ()
    n_train_offered: int | None = None
    selection: str = "nrmse"
    validation_energy_quantile: float | None = None
    order_search: tuple[OrderTrial, ...] = ()
    notes: Mapping[str, Any] = field(default_factory=dict)

    def with_notes(self, **notes: Any) -> FitResult:
        """A copy with ``notes`` added (replacing notes of the same names)."""
        return dataclasses.replace(self, notes={**self.notes, **notes})

    def to_dict(self) -> dict[str, Any]:
        """The training summary of the model file (flat; ``cv_curve`` is stored apart)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            if f.name in ("cv_curve", "notes"):
                continue
            v = getattr(self, f.name)
            if f.name == "seconds":
                v = dataclasses.asdict(v)
                v["lm_fits"] = list(v["lm_fits"])
            if f.name == "order_search":
                v = [dataclasses.asdict(t) for t in v]
            out[f.name] = v
        out.update(self.notes)
        return out

    @classmethod
    def from_dict(
        cls, d: Mapping[str, Any], cv_curve: tuple[CVPoint, ...] = ()
    ) -> FitResult | None:
        """Rebuild from a model file's training summary; None if it lacks a field.

        Older field names (``val_nrmse``, ``val_fit_pct``,
        ``best_single_val_nrmse``) are read as the current ones; keys that are
        not fields become :attr:`notes`.
        """
        d = {_OLD_NAMES.get(k, k): v for k, v in d.items()}
        names = {f.name for f in dataclasses.fields(cls)} - {"cv_curve", "notes"}
        optional = {"n_train_offered", "selection", "validation_energy_quantile", "order_search"}
        if not names - optional <= d.keys():
            return None
        try:
            s = dict(d["seconds"])
            times = FitTimes(
                analysis=float(s["analysis"]),
                sweep=float(s["sweep"]),
                final=float(s["final"]),
                lm_fits=tuple(float(t) for t in s["lm_fits"]),
                total=float(s["total"]),
            )
            search = tuple(
                OrderTrial(
                    int(t["na"]),
                    int(t["nb"]),
                    int(t["nk"]),
                    int(t["n_du"]),
                    float(t["validation_nrmse"]),
                    float(t["seconds"]),
                )
                for t in d.get("order_search", ())
            )
        except (KeyError, TypeError, ValueError):
            return None
        kwargs = {k: d[k] for k in names if k in d and k not in ("seconds", "order_search")}
        kwargs["order_search"] = search
        notes = {k: v for k, v in d.items() if k not in names}
        return cls(**kwargs, seconds=times, cv_curve=tuple(cv_curve), notes=notes)


class Clock:
    """Wall-clock time of named steps: ``with clock("sweep"): ...``."""

    def __init__(self) -> None:
        self.start = time.perf_counter()
        self.seconds: dict[str, float] = {}

    @contextmanager
    def __call__(self, name: str) -> Iterator[None]:
        t0 = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = time.perf_counter() - t0

    def times(self, lm_fits: tuple[float, ...]) -> FitTimes:
        s = self.seconds
        total = time.perf_counter() - self.start
        return FitTimes(s["analysis"], s["sweep"], s["final"], lm_fits, total)
