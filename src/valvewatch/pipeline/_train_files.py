"""Training one valve from its files: read, join, hold out, check, train, store the mapping.

:func:`train_valve_files` is what ``valvewatch train`` does with its DATA files and what
``fleet train`` does with a manifest row's files; :func:`train_residual_bank` is
``train --residual``, one :func:`train_valve_files` per residual. The steps:

1. each file is read with the same :class:`~valvewatch.data.ReadOptions` and the records
   are joined: in the order given (:func:`~valvewatch.data.join_records`, ``train``'s
   recordings) or, with ``in_time_order``, as one valve's historian files that follow each
   other in time (:func:`read_valve_record`, the fleet's); ``settings.train_start`` /
   ``train_end`` bound the span trained on;
2. the validation part is the ``validation`` files, or the last ``settings.val_fraction``
   of the record held out (:func:`split_training_record`), and both are checked before
   any fit (:func:`check_training_data`: too few samples, a constant signal);
3. :func:`train_valve_model` fits, calibrates and identifies the valve, and the model
   stores the data mapping (:func:`data_mapping`) that reads a new record as this one was.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from .._errors import DataError, ParameterError
from .._words import plural
from ..data import Dataset, ReadOptions, join_records, read_dataset
from ..model import BankMember, ResidualBank
from ._mapping import data_mapping, extra_input_mapping
from ._training import TrainedValve, TrainingSettings, train_valve_model
from ._training_data import (
    TrainingMinimum,
    check_training_data,
    split_training_record,
    training_minimum,
)

__all__ = [
    "MIN_TRAIN_SAMPLES",
    "Residual",
    "TrainedBank",
    "TrainedFiles",
    "TrainingRecords",
    "train_residual_bank",
    "train_valve_files",
    "training_minimum_of",
    "training_records",
]

Progress = Callable[[str], None] | None

#: Fewer training samples than this get a warning (the paper trains on 3000).
MIN_TRAIN_SAMPLES = 1000


def training_minimum_of(settings: TrainingSettings) -> TrainingMinimum:
    """What a training with ``settings`` needs, for the largest orders it searches (extra
    inputs add their lags to the regressors)."""
    na, nb, _, n_du = settings.largest_orders()
    return training_minimum(
        na=na,
        nb=nb,
        n_du=n_du,
        n_sigmoids=settings.sigmoids,
        sigmoid_grid=settings.sigmoid_grid,
        window=int(settings.window),
        false_alarm_rate=float(settings.false_alarm_rate),
        calibration=settings.calibration,
        extra_lags=settings.extra_regressors,
    )


@dataclass(frozen=True, eq=False)
class TrainingRecords:
    """The records of one training, as read, joined and split.

    Attributes
    ----------
    train, validation : Dataset
        The normalised training record and the validation record (held out from the
        files, or read from the validation files).
    samples : int
        Samples of the joined record before the validation part was held out (within
        ``train_start`` .. ``train_end``).
    files, validation_files : tuple of str
        The files read (``validation_files`` None: validation held out).
    val_fraction : float
        The share held out when there are no validation files.
    """

    train: Dataset
    validation: Dataset
    samples: int
    files: tuple[str, ...]
    validation_files: tuple[str, ...] | None
    val_fraction: float

    @property
    def source(self) -> str:
        """The training files, for messages."""
        return ", ".join(self.files)

    @property
    def validation_source(self) -> str:
        """The validation files, or where validation was held out."""
        if self.validation_files is None:
            return f"{self.source} (held out)"
        return ", ".join(self.validation_files)

    def describe(self) -> str:
        """One line: how many samples of which files, the validation part."""
        t, v = self.train, self.validation
        how = (
            f"last {100 * self.val_fraction:g} % of {self.source} held out for validation"
            if self.validation_files is None
            else f"validation record {', '.join(self.validation_files)}"
        )
        return (
            f"training on {t.n_samples} samples of {self.source} ({t.dt:g} s, "
            f"{plural(len(t.segments), 'segment')}), {how} ({v.n_samples} samples)"
        )


def _read(files: Sequence[str], read: ReadOptions, in_time_order: bool, name: str) -> Dataset:
    if in_time_order:
        from ._records import read_valve_record  # pandas: only for a fleet's dated files

        return read_valve_record(files, read, valve=name).data
    return join_records([read_dataset(f, read, require_output=True) for f in files])


def _eng(m: Any) -> Callable[[Any], str]:
    unit = f" {m.unit}" if m.unit else ""
    return lambda v: f"{float(m.denormalise(np.asarray(v))):g}{unit}"


def _check(recs: TrainingRecords, minimum: TrainingMinimum, min_len: int) -> None:
    t, v = recs.train, recs.validation
    check_training_data(
        t.u,
        t.require_output(),
        [(a, b) for a, b in t.segments if b - a >= min_len],
        v.u,
        v.require_output(),
        [(a, b) for a, b in v.segments if b - a >= min_len],
        minimum,
        source=recs.source,
        val_source=None if recs.validation_files is None else ", ".join(recs.validation_files),
        val_fraction=recs.val_fraction,
        input_name=t.input_name,
        output_name=t.output_name,
        describe_input=_eng(t.input_map),
        describe_output=_eng(t.output_map),
    )


def training_records(
    files: Sequence[str],
    read: ReadOptions,
    settings: TrainingSettings,
    *,
    validation: Sequence[str] | None = None,
    in_time_order: bool = False,
    name: str = "valve",
) -> TrainingRecords:
    """Read ``files`` (and ``validation``) with ``read``, hold out and check (steps 1-2 of
    the module notes).

    Raises
    ------
    DataError
        A file cannot be read or has no output; the record is too short or constant.
    ParameterError
        The held-out part leaves no usable piece; the records differ in sample time.
    """
    if not files:
        raise ParameterError(parameter="files", expected="at least one file", given=[])
    files = tuple(str(f) for f in files)
    ds = _read(files, read, in_time_order, name)
    if settings.train_start is not None or settings.train_end is not None:
        ds = ds.between(settings.train_start, settings.train_end)
    val = None
    vfiles = None if validation is None else tuple(str(f) for f in validation)
    if vfiles is not None:
        val = _read(vfiles, read, in_time_order, name)
    minimum, min_len = training_minimum_of(settings), settings.min_piece
    train, val = split_training_record(
        ds,
        val,
        val_fraction=settings.val_fraction,
        minimum=minimum,
        min_len=min_len,
        source=", ".join(files),
    )
    recs = TrainingRecords(train, val, ds.n_samples, files, vfiles, settings.val_fraction)
    _check(recs, minimum, min_len)
    return recs


def _one_or_list(files: tuple[str, ...] | None) -> str | list[str] | None:
    if files is None:
        return None
    return files[0] if len(files) == 1 else list(files)


@dataclass(frozen=True, eq=False)
class TrainedFiles:
    """A valve trained from its files: the trained valve (its model with the data mapping)
    and the records it was trained and validated on."""

    trained: TrainedValve
    records: TrainingRecords


def train_valve_files(
    files: Sequence[str],
    read: ReadOptions,
    settings: TrainingSettings,
    *,
    validation: Sequence[str] | None = None,
    in_time_order: bool = False,
    name: str = "valve",
    notes: Mapping[str, Any] | None = None,
    progress: Progress = None,
) -> TrainedFiles:
    """Train one valve from its files (see the module notes); the model is not saved.

    Parameters
    ----------
    files : sequence of str
        The valve's records (CSV, Parquet, MAT, ..., each read with ``read``).
    read : ReadOptions
        How to read them (columns, ranges, units, sample time, gaps, span).
    settings : TrainingSettings
        The training's options.
    validation : sequence of str, optional
        Separate healthy validation records (default: the last ``settings.val_fraction``
        of ``files`` held out).
    in_time_order : bool
        Join the files as one valve's historian exports that follow each other in time
        (:func:`read_valve_record`) instead of in the order given.
    name : str
        The valve's name, for messages of a time-ordered join.
    notes : mapping, optional
        The training summary's notes about the data (default: the files).
    progress : callable (str) -> None, optional
        Receives progress lines.

    Returns
    -------
    TrainedFiles
        ``trained.model`` is ready to save; its rule is None when the held-out part was
        too short to calibrate (``trained.calibration.reason`` says why).
    """
    recs = training_records(
        files, read, settings, validation=validation, in_time_order=in_time_order, name=name
    )
    if progress is not None:
        progress(recs.describe())
        if recs.train.n_samples < MIN_TRAIN_SAMPLES:
            progress(
                f"warning: only {recs.train.n_samples} training samples; a record that moves "
                f"the valve across its range many times (at least {MIN_TRAIN_SAMPLES} samples) "
                "gives a predictor worth trusting"
            )
    default = {
        "data": _one_or_list(recs.files),
        "validation_data": _one_or_list(recs.validation_files),
    }
    trained = train_valve_model(
        recs.train,
        recs.validation,
        settings,
        notes=default if notes is None else notes,
        source=recs.source,
        progress=progress,
    )
    mapping = data_mapping(
        recs.train,
        read,
        recs.source,
        recs.validation,
        recs.validation_source,
        extra=() if trained.extra is None else extra_input_mapping(trained.extra[0]),
    )
    model = trained.model.replace(data_mapping=mapping)
    return TrainedFiles(replace(trained, model=model), recs)


@dataclass(frozen=True)
class Residual:
    """One member of a residual bank: the column it predicts and the columns driving it
    (the input, then the extra measured inputs)."""

    output: str
    inputs: tuple[str, ...]

    def __post_init__(self) -> None:
        if not self.output or not self.inputs or any(not c for c in self.inputs):
            raise ParameterError(
                parameter="residual", expected="a predicted column and at least one input",
                given=f"{self.output}={','.join(self.inputs)}", owner="Residual",
            )  # fmt: skip
        if self.output in self.inputs:
            raise ParameterError(
                f"residual {self.output}: the column {self.output!r} cannot drive itself"
            )
        if len(set(self.inputs)) != len(self.inputs):
            raise ParameterError(f"residual {self.output}: an input is named twice")

    @property
    def columns(self) -> tuple[str, ...]:
        return (self.output, *self.inputs)


@dataclass(frozen=True, eq=False)
class TrainedBank:
    """A residual bank trained from files: the bank and each member's training."""

    bank: ResidualBank
    members: tuple[TrainedFiles, ...]
    residuals: tuple[Residual, ...]

    @property
    def rate_each(self) -> float:
        """Each member's false-alarm rate (the bank's over the members)."""
        return self.bank.rate_each


def _bank_ranges(
    residuals: Sequence[Residual], ranges: Mapping[str, tuple[float, float]]
) -> dict[str, tuple[float, float]]:
    outs = [r.output for r in residuals]
    dup = sorted({o for o in outs if outs.count(o) > 1})
    if dup:
        raise ParameterError(f"residual: the column '{dup[0]}' is predicted twice")
    used = {c for r in residuals for c in r.columns}
    for col in ranges:
        if col not in used:
            raise ParameterError(f"column range: the column '{col}' is in no residual")
    return {str(c): (float(lo), float(hi)) for c, (lo, hi) in ranges.items()}


def _member_options(
    read: ReadOptions,
    settings: TrainingSettings,
    res: Residual,
    ranges: Mapping[str, tuple[float, float]],
    rate: float,
) -> tuple[ReadOptions, TrainingSettings]:
    """The one-output read options and settings of one member (ranges default to 0..1,
    the normalised readings of a DAMADICS record)."""
    unit = (0.0, 1.0)
    opts = read.replace(
        output_col=res.output,
        input_col=res.inputs[0],
        output_range=ranges.get(res.output, unit),
        input_range=ranges.get(res.inputs[0], unit),
        input_unit=None,
        output_unit=None,
    )
    extra = res.inputs[1:]
    s = replace(
        settings,
        extra_input_col=tuple(extra),
        extra_input_range=tuple(ranges.get(c, unit) for c in extra) or None,
        false_alarm_rate=float(rate),
    )
    return opts, s


def train_residual_bank(
    files: Sequence[str],
    read: ReadOptions,
    settings: TrainingSettings,
    residuals: Sequence[Residual],
    *,
    column_ranges: Mapping[str, tuple[float, float]] | None = None,
    validation: Sequence[str] | None = None,
    progress: Progress = None,
) -> TrainedBank:
    """Train one predictor per residual on the same files and combine them into a bank.

    Each member is :func:`train_valve_files` with its own columns and ranges (``read``'s
    columns, ranges and units and ``settings``' extra inputs are replaced), its rule
    calibrated at ``settings.false_alarm_rate / len(residuals)``, so that the bank's
    decision (any residual fires) holds the rate overall (Bonferroni).

    Parameters
    ----------
    column_ranges : mapping of column -> (lo, hi), optional
        Engineering values of a column mapped to 0 and 1 (default for every column:
        0, 1).

    Raises
    ------
    ParameterError
        No residual, an output predicted twice, a range for a column in no residual.
    DataError
        A member's rule could not be calibrated (the held-out part is too short).
    """
    res = tuple(residuals)
    if not res:
        raise ParameterError(parameter="residuals", expected="at least one residual", given=[])
    ranges = _bank_ranges(res, column_ranges or {})
    rate = float(settings.false_alarm_rate)
    each = rate / len(res)
    trained: list[TrainedFiles] = []
    for r in res:
        if progress is not None:
            progress(f"residual {r.output} from {', '.join(r.inputs)}:")
        opts, s = _member_options(read, settings, r, ranges, each)
        t = train_valve_files(files, opts, s, validation=validation, progress=progress)
        cal = t.trained.calibration
        if cal.rule is None:
            raise DataError(
                f"{t.records.source}: the residual {r.output} could not be calibrated: {cal.reason}"
            )
        trained.append(t)
    members = tuple(
        BankMember(r.output, t.trained.model) for r, t in zip(res, trained, strict=True)
    )
    window = members[0].model.window
    assert window is not None  # every member is calibrated
    notes = {"data": [str(f) for f in files], "seed": int(settings.seed)}
    return TrainedBank(ResidualBank(members, rate, window, notes=notes), tuple(trained), res)
