"""Training one valve's model from its records: what ``valvewatch train`` and
``valvewatch fleet train`` both do, in one place so that they cannot drift apart.

:func:`train_valve_model` takes the training and the held-out validation record (both
normalised :class:`~valvewatch.data.Dataset`) and

1. fits the :class:`~valvewatch.model.NarxPredictor` on the training pieces, choosing
   its size (and the orders left ``'auto'``) on the validation pieces, and fixes the
   chosen orders for later refits; with extra measured inputs
   (``TrainingSettings.extra_input_col``) it is a multi-input predictor, each extra input
   mapped to 0..1 of its given range or of the training record's span;
2. notes the columns, unit maps, sample time and false-alarm rate in the training
   summary (plus the caller's notes: the files, the valve);
3. calibrates the detector that ``detect`` uses on the validation record
   (:func:`~valvewatch.detection.calibrate_for_training`); its reference networks are
   refits from other random starts, each one network ranked among ``starts`` fits of
   its size (no extra selection starts, no average: that pool would multiply their
   cost by about four); a multi-input model gets no reference fits;
4. measures the free-run fit on the validation record (:func:`check_fit`) and notes it;
5. identifies the healthy valve's physical parameters (friction, stroke time, time
   constant, input offset) on the training record (on the blocks of it that the
   network was fitted on, :func:`~._training_data.fit_blocks`, when it is longer than
   ``max_fit_samples``) with :func:`~valvewatch.diagnosis.identify_valve` and stores them in the
   :class:`~valvewatch.model.ValveModel` (``physical_fit``) when the valve model fits
   (:func:`physical_fit_of`);
6. with that fit, makes the routine-data judgement of ``detect`` (the healthy
   residual's noise model, the operating envelope, the fault targets) and the training
   record's excitation report, stored as the model's ``routine`` section
   (:func:`~valvewatch.pipeline._routine.routine_section`).

:class:`TrainingSettings` is the one typed object of a training's options: the
defaults of ``valvewatch train``'s flags and of a fleet manifest's empty cells are its
defaults (``tests/pipeline/test_settings.py`` holds both to it).

What the caller decides stays with it: reading the files, holding out validation,
saving, whether a model without a calibrated rule is kept.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, fields
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .._errors import DataError, ParameterError
from .._words import plural
from ..data import Dataset, ExtraSignals, extra_input_signals
from ..detection import (
    DEFAULT_WINDOW,
    ExcitationReport,
    TrainingCalibration,
    calibrate_for_training,
)
from ..diagnosis import PhysicalFit, identify_valve
from ..model import ORDER_CANDIDATES, NarxPredictor, ValveModel
from ._routine import routine_section
from ._training_data import FitCheck, check_fit, fit_blocks

__all__ = [
    "MIN_PHYSICAL_FIT_PCT",
    "TrainedValve",
    "TrainingSettings",
    "physical_fit_of",
    "train_valve_model",
]

log = logging.getLogger(__name__)

#: The valve model must explain at least this much of the training output (free-run
#: fit %) for its parameters to be stored: below it the record is not the paper's kind
#: of valve (or not a valve's stem position), and its "friction" would mean nothing.
MIN_PHYSICAL_FIT_PCT = 90.0
#: Stretches shorter than this are left out of the identification (as identify_valve does).
_MIN_STRETCH = 20
#: Bounds of identify_valve's search; an estimate on one is not an estimate.
_AT_BOUND = (
    ("friction", None, 0.4999),
    ("stroke time", 0.0201, 199.0),
    ("time constant", 0.00501, 99.9),
)


@dataclass(frozen=True)
class TrainingSettings:
    """The options of one training: ``valvewatch train``'s and a manifest row's.

    The command's flags and the manifest's columns are these fields' names (with
    ``-`` for ``_``); their defaults are these defaults. ``val_fraction`` is the share
    of the record held out for validation and calibration; ``train_start`` /
    ``train_end`` (s after the record's first sample, None: open) bound the span a fleet
    valve trains on.

    ``na``, ``nb``, ``nk``, ``n_du`` and ``sigmoids`` are a number or ``'auto'`` (chosen
    by the fit, as in :class:`~valvewatch.model.NarxPredictor`); ``physical`` False
    skips the physical identification. ``extra_input_col`` names extra measured inputs
    (columns of the records' :attr:`~valvewatch.data.Dataset.extra`, by name or 0-based
    position; empty: the single-input model), ``extra_input_range`` their ranges (one
    ``(lo, hi)`` per column; None: the training record's span) and ``extra_input_lags``
    the lags of each (a count, or ``'same'``: the input's ``nb``).
    """

    na: int | str = "auto"
    nb: int | str = "auto"
    nk: int | str = "auto"
    n_du: int | str = "auto"
    sigmoids: int | str = "auto"
    sigmoid_grid: tuple[int, ...] = (0, 2, 4, 6, 8, 10, 12)
    starts: int = 3
    average: int = 8
    selection: Literal["nrmse", "detection"] = "detection"
    seed: int = 0
    false_alarm_rate: float = 0.01
    calibration: str = "tolerance"
    references: int = 4
    window: int = DEFAULT_WINDOW
    physical: bool = True
    extra_input_col: tuple[str | int, ...] = ()
    extra_input_range: tuple[tuple[float, float], ...] | None = None
    extra_input_lags: int | str = 1
    val_fraction: float = 0.25
    train_start: float | None = None
    train_end: float | None = None

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """The settings' names, in order (the flags and manifest columns say them)."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> TrainingSettings:
        """The settings of ``values`` (name -> value); a name absent or None keeps its
        default, a name that is no setting is ignored. Sequences become tuples."""
        kept = {k: v for k in cls.names() if (v := values.get(k)) is not None}
        for name in ("sigmoid_grid", "extra_input_col"):
            if name in kept:
                kept[name] = tuple(kept[name])
        if "extra_input_range" in kept:
            kept["extra_input_range"] = tuple(tuple(r) for r in kept["extra_input_range"])
        if "false_alarm_rate" in kept:
            kept["false_alarm_rate"] = float(kept["false_alarm_rate"])
        for name in ("references", "window"):
            if name in kept:
                kept[name] = int(kept[name])
        return cls(**kept)

    def largest_orders(self) -> tuple[int, int, int, int]:
        """``(na, nb, nk, n_du)``, each ``'auto'`` replaced by the largest searched."""
        na, nb, nk, n_du = (
            max(ORDER_CANDIDATES[k]) if getattr(self, k) == "auto" else int(getattr(self, k))
            for k in ("na", "nb", "nk", "n_du")
        )
        return na, nb, nk, n_du

    @property
    def extra_nb(self) -> int:
        """Lags of each extra input (for the largest ``nb`` searched when ``'same'``)."""
        lags = self.extra_input_lags
        return self.largest_orders()[1] if lags == "same" else int(lags)

    @property
    def extra_regressors(self) -> int:
        """Regressors of the extra inputs (their lags, summed; 0 for one input)."""
        return len(self.extra_input_col) * self.extra_nb

    @property
    def min_piece(self) -> int:
        """Shortest piece of record the fit can use (for the largest orders searched)."""
        na, nb, nk, n_du = self.largest_orders()
        e_lag = nk + self.extra_nb - 1 if self.extra_input_col else 0
        return max(na, nk + nb - 1, nk + n_du if n_du else 0, e_lag, 1) + 2


@dataclass(frozen=True, eq=False)
class TrainedValve:
    """A trained valve: the valve model (with its rule when calibrated) and the checks.

    Attributes
    ----------
    model : ValveModel
        The fitted predictor (with its training notes), its calibrated rule and the
        physical fit; no data mapping (the caller that read the files adds it).
    calibration : TrainingCalibration
        The detector's calibration (``rule`` None, with ``reason``, when the held-out
        record was too short for the asked rate).
    fit_check : FitCheck
        Free-run fit on the validation record, and its warning.
    physical : PhysicalFit or None
        The healthy valve's physical fit, when stored.
    physical_note : str
        One line: the physical fit in words, or why none is stored.
    extra : (ExtraSignals, ExtraSignals) or None
        The extra measured inputs of the training and the validation record (None for
        a single-input model).
    routine_report : ExcitationReport or None
        What the training record can show (None: no routine section, see
        ``routine_note``).
    routine_note : str
        One line: the routine section stored, or why none is.
    """

    model: ValveModel
    calibration: TrainingCalibration
    fit_check: FitCheck
    physical: PhysicalFit | None
    physical_note: str
    extra: tuple[ExtraSignals, ExtraSignals] | None = None
    routine_report: ExcitationReport | None = None
    routine_note: str = ""

    @property
    def predictor(self) -> NarxPredictor:
        """The fitted predictor."""
        return self.model.network


def _fit_pct(fit: PhysicalFit, ds: Dataset) -> float:
    """Free-run fit % of the identified valve on the stretches it was fitted to."""
    y = ds.require_output()
    ys = [y[a:b] for a, b in ds.segments if b - a >= _MIN_STRETCH]
    yc = np.concatenate(ys)
    spread = float(np.linalg.norm(yc - yc.mean()))
    misfit = fit.residual_rms * math.sqrt(fit.n_samples)
    return 100.0 * (1.0 - misfit / spread) if spread > 0 else -math.inf


def physical_fit_of(ds: Dataset, *, rng: int = 0) -> tuple[PhysicalFit | None, str]:
    """The healthy valve's physical fit on a training record, or None and why not.

    The record's input must be a pressure in kPa (the fit reports its input offset in
    kPa); the valve model must explain at least :data:`MIN_PHYSICAL_FIT_PCT` of the
    output (free-run fit %), and no estimate may sit on a bound of the search. A
    record that fails any of these gets no fit and a one-line reason; that is not an
    error (a real plant may not be the paper's valve).

    Parameters
    ----------
    ds : Dataset
        The normalised training record (with its output and segments).
    rng : int
        Seed of :func:`~valvewatch.diagnosis.identify_valve`'s jittered start.

    Returns
    -------
    (PhysicalFit or None, str)
        The fit and its description, or None and the reason.
    """
    m = ds.input_map
    if m.unit.strip().lower() != "kpa" or not m.low < m.high:
        return None, (
            f"the input is {m.describe()}, not a pressure range in kPa; the valve model "
            "reports its input offset in kPa"
        )
    try:
        fit = identify_valve(
            ds.u,
            ds.require_output(),
            float(ds.dt),
            input_range_kpa=(float(m.low), float(m.high)),
            segments=ds.segments,
            rng=rng,
        )
    except ParameterError as exc:
        return None, f"the valve model cannot be fitted: {exc}"
    for (name, low, high), value in zip(
        _AT_BOUND, (fit.friction, fit.stroke_time_s, fit.time_constant_s), strict=True
    ):
        if (low is not None and value <= low) or value >= high:
            return None, (
                f"the {name} estimate ({value:.4g}) is at the bound of its search; the "
                "valve model does not describe this record"
            )
    pct = _fit_pct(fit, ds)
    if not pct >= MIN_PHYSICAL_FIT_PCT:
        return None, (
            f"the valve model explains only {pct:.1f} % of the training output (free-run "
            f"fit; {MIN_PHYSICAL_FIT_PCT:g} % needed): this is not the paper's kind of valve"
        )
    return fit, f"{fit.describe()}; free-run fit {pct:.2f} %"


def _extra_signals(
    train: Dataset, val: Dataset, s: TrainingSettings, progress: Callable[[str], None] | None
) -> tuple[ExtraSignals, ExtraSignals] | None:
    """The extra inputs of both records (None without); validation mapped as training."""
    if not s.extra_input_col:
        if s.extra_input_range:
            raise ParameterError(
                parameter="extra_input_range", expected="None without extra_input_col",
                given=s.extra_input_range, owner="TrainingSettings",
            )  # fmt: skip
        return None
    tr = extra_input_signals(train, s.extra_input_col, s.extra_input_range)
    va = extra_input_signals(val, s.extra_input_col, tr.ranges, given=tr.given)
    far = [(n, k) for n, k in zip(va.names, va.outside, strict=True) if k]
    if far:
        note = (
            f"note: {val.source}: "
            + "; ".join(
                f"{plural(k, 'sample')} of '{n}' {'lies' if k == 1 else 'lie'} beyond its "
                "training range"
                for n, k in far
            )
            + " (the model extrapolates there)"
        )
        log.info("%s", note)
        if progress is not None:
            progress(note)
    return tr, va


def _fit(
    train: Dataset,
    val: Dataset,
    s: TrainingSettings,
    progress: Callable[[str], None] | None,
    source: str,
    extra: tuple[ExtraSignals, ExtraSignals] | None,
) -> NarxPredictor:
    model = NarxPredictor(
        na=s.na,  # type: ignore[arg-type]  # a count or 'auto', checked by the estimator
        nb=s.nb,  # type: ignore[arg-type]
        n_sigmoids=s.sigmoids,  # type: ignore[arg-type]
        nk=s.nk,  # type: ignore[arg-type]
        n_du=s.n_du,  # type: ignore[arg-type]
        extra_nb=s.extra_input_lags,  # type: ignore[arg-type]  # a count or 'same', checked
        sigmoid_grid=s.sigmoid_grid,
        n_starts=s.starts,
        n_average=s.average,
        selection=s.selection,
        rng=s.seed,
        progress=None if progress is None else (lambda line: progress("  " + line)),
    )
    m = s.min_piece
    us, ys = train.pieces(m)
    uv, yv = val.pieces(m)
    if progress is not None:
        progress(
            "fitting the predictor: orders, analysis of the basis families, sigmoid units "
            "by cross-validation, final fits"
        )
    if extra is None:
        model.fit(us, ys, uv, yv)
    else:
        et, ev = (
            [sig.values[a:b] for a, b in ds.segments if b - a >= m]  # as Dataset.pieces
            for ds, sig in ((train, extra[0]), (val, extra[1]))
        )
        model.fit(us, ys, uv, yv, extra=et, extra_val=ev)
    fr = model.fit_result_
    assert fr is not None  # set by fit
    if not math.isfinite(fr.validation_fit_pct):
        raise DataError(f"{source}: training did not converge (validation fit is NaN)")
    o = model.orders_
    # Later refits (the detector's reference networks) use the orders chosen here.
    model.set_params(na=o.na, nb=o.nb, nk=o.nk, n_du=o.n_du)
    return model


def _calibrate(
    model: NarxPredictor,
    train: Dataset,
    val: Dataset,
    s: TrainingSettings,
    progress: Callable[[str], None] | None,
    extra: NDArray[np.float64] | None,
) -> TrainingCalibration:
    yt = train.require_output()
    keep = [(a, b) for a, b in train.segments if b - a > 2]
    pieces = ([train.u[a:b] for a, b in keep], [yt[a:b] for a, b in keep])
    kept = {k: model.get_params()[k] for k in ("selection_starts", "n_average")}
    model.set_params(selection_starts=0, n_average=1)
    try:
        cal = calibrate_for_training(
            model,
            val.u,
            val.require_output(),
            dt=float(val.dt),
            segments=val.segments,
            false_alarm_rate=float(s.false_alarm_rate),
            window=int(s.window),
            method=s.calibration,
            train=None if extra is not None else pieces,  # no reference fits for extra inputs
            references=int(s.references),
            rng=int(s.seed),
            progress=progress,
            extra=extra,
        )
    finally:
        model.set_params(**kept)
    return cal


def train_valve_model(
    train: Dataset,
    validation: Dataset,
    settings: TrainingSettings,
    *,
    notes: Mapping[str, Any] | None = None,
    source: str = "record",
    progress: Callable[[str], None] | None = None,
) -> TrainedValve:
    """Fit, calibrate, check and physically identify one valve (see the module notes).

    Parameters
    ----------
    train, validation : Dataset
        The normalised training record and the held-out healthy validation record,
        each with its output and contiguous ``segments``.
    settings : TrainingSettings
        Orders, sizes, starts, seed, false-alarm rate, calibration method, ...
    notes : mapping, optional
        More notes for the training summary (the files, the valve's name).
    source : str
        Names the record in errors (``'valve V001'``, a file name).
    progress : callable (str) -> None, optional
        Receives progress lines.

    Returns
    -------
    TrainedValve

    Raises
    ------
    DataError
        If a record is too short for the fit's pieces, or training does not converge.
    """
    extra = _extra_signals(train, validation, settings, progress)
    model = _fit(train, validation, settings, progress, source, extra)
    ev = None if extra is None else extra[1].values
    fr = model.fit_result_
    assert fr is not None
    model.fit_result_ = fr.with_notes(
        **dict(notes or {}),
        input_column=train.input_name,
        output_column=train.output_name,
        input_map=train.input_map.to_dict(),
        output_map=train.output_map.to_dict(),
        dt=float(train.dt),
        false_alarm_rate=float(settings.false_alarm_rate),
    )
    cal = _calibrate(model, train, validation, settings, progress, ev)
    check = check_fit(
        model,
        validation.u,
        validation.require_output(),
        [(a, b) for a, b in validation.segments if b - a > 1],
        extra=ev,
    )
    physical, note = (None, "not identified (switched off)")
    if settings.physical:
        # Identified on the blocks the network was fitted on, for a record longer than
        # the fit takes (the whole record otherwise): its cost stays bounded.
        blocks = fit_blocks(train, int(model.max_fit_samples))
        physical, note = physical_fit_of(blocks, rng=int(settings.seed))
    if physical is None:
        log.info("%s: no physical fit stored: %s", source, note)
    routine, report, routine_note = None, None, "no routine-data judgement: no physical fit"
    if physical is not None:
        routine, report, routine_note = routine_section(
            train, physical, window=settings.window, false_alarm_rate=settings.false_alarm_rate
        )
    assert model.fit_result_ is not None
    model.fit_result_ = model.fit_result_.with_notes(
        data_check={
            "validation_free_run_fit_pct": check.fit_pct,
            "validation_residual_ratio": check.residual_ratio,
            "warning": check.warning,
        },
        **({} if physical is not None else {"physical_fit": f"not stored: {note}"}),
    )
    valve = ValveModel(
        model,
        detector=cal.config,
        physical_fit=None if physical is None else physical.to_dict(),
        routine=routine,
    )
    return TrainedValve(valve, cal, check, physical, note, extra, report, routine_note)
