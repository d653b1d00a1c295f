"""The data mapping a trained model stores: how its record was read, and its span.

:func:`data_mapping` is what ``valvewatch train`` stores in the model file, so that
``detect`` and ``predict`` read a new record as the training record was read (its
columns, ranges in effect, sample time, extra inputs); a model trained from Python
stores the same with ``valve.replace(data_mapping=data_mapping(...))``.
:func:`extra_inputs_for` reads a new record's extra measured inputs as the mapping
says (or as given), and :func:`mapped_read_options` the record itself.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from datetime import datetime, timedelta
from typing import TYPE_CHECKING, Any

from .._errors import DataError, ModelFileError, ParameterError
from .._words import plural
from ..data import Dataset, ExtraSignals, ReadOptions, extra_input_signals
from ..model import MAPPED_OPTIONS, DataMapping, ExtraInput, TrainingRecord

if TYPE_CHECKING:
    from ..model import ValveModel

__all__ = ["data_mapping", "extra_input_mapping", "extra_inputs_for", "mapped_read_options"]

#: The command-line options of :func:`extra_inputs_for`'s columns and ranges.
OPTION, RANGE_OPTION = "extra_input_col", "extra_input_range"


def extra_input_mapping(sig: ExtraSignals) -> tuple[ExtraInput, ...]:
    """The extra measured inputs ``sig`` (a training's) as a data mapping stores them."""
    return tuple(
        ExtraInput(column=c, name=n, unit=u, range=r, range_given=g)
        for c, n, u, r, g in zip(
            sig.columns, sig.names, sig.units, sig.ranges, sig.given, strict=True
        )
    )


def data_mapping(
    ds: Dataset,
    opts: ReadOptions,
    file: str,
    validation: Dataset | None = None,
    validation_file: str | None = None,
    extra: tuple[ExtraInput, ...] = (),
) -> DataMapping:
    """The data mapping to store in a model trained on ``ds`` read with ``opts``.

    The ranges and the sample time are those in effect for ``ds`` (given, or found
    from the units and the time stamps), so that a record read with the mapping is
    normalised and sampled as the training record was.

    Parameters
    ----------
    ds : Dataset
        The training record, as read with ``opts``.
    opts : ReadOptions
        How it was read.
    file : str
        Its file(s), as the model file names them.
    validation, validation_file : Dataset, str or None
        The validation record and its file(s), when there is one.
    extra : tuple of ExtraInput
        The extra measured inputs of a multi-input model (:func:`extra_input_mapping`).
    """
    stored: dict[str, Any] = {k: getattr(opts, k) for k in MAPPED_OPTIONS}
    stored["input_range"] = (float(ds.input_map.low), float(ds.input_map.high))
    stored["output_range"] = (float(ds.output_map.low), float(ds.output_map.high))
    stored["dt"] = float(ds.dt)
    return DataMapping(
        read_options=stored,
        input_name=str(ds.input_name),
        output_name=str(ds.output_name),
        input_unit=str(ds.input_map.unit),
        output_unit=str(ds.output_map.unit),
        train=_record(ds, file),
        validation=None if validation is None else _record(validation, validation_file),
        extra_inputs=tuple(extra),
    )


def _record(ds: Dataset, file: str | None) -> TrainingRecord:
    t = ds.time_s
    start = 0.0 if t is None else float(t[0])
    end = start + ds.n_samples * ds.dt if t is None else float(t[-1]) + float(ds.dt)
    t0 = getattr(ds.report, "time_start", None) if ds.report is not None else None
    start_time = end_time = None
    if isinstance(t0, str):
        try:
            origin = datetime.fromisoformat(t0)
            start_time = (origin + timedelta(seconds=start)).isoformat()
            end_time = (origin + timedelta(seconds=end)).isoformat()
        except ValueError:
            pass
    return TrainingRecord(
        file=None if file is None else str(file),
        samples=int(ds.n_samples),
        start_s=start,
        end_s=end,
        start_time=start_time,
        end_time=end_time,
    )


def extra_inputs_for(
    valve: ValveModel,
    ds: Dataset,
    *,
    columns: Sequence[str | int] | None = None,
    ranges: Sequence[tuple[float, float]] | None = None,
    model_name: str = "MODEL",
    say: Callable[[str], None] | None = None,
) -> ExtraSignals | None:
    """The extra measured inputs of ``ds`` that ``valve`` takes, normalised as in training.

    Parameters
    ----------
    valve : ValveModel
        The trained model; its data mapping names the columns and ranges.
    ds : Dataset
        The record, read with its extra columns (``ds.extra``).
    columns, ranges : sequence or None
        Columns (name or 0-based position) and engineering ranges that override the
        mapping's (``--extra-input-col``, ``--extra-input-range``), one per extra input.
    model_name : str
        The model's file, for messages.
    say : callable or None
        Called with a note when ``columns`` override the mapping's.

    Returns
    -------
    ExtraSignals or None
        None for a single-input model.

    Raises
    ------
    ParameterError
        The model takes extra inputs and neither its mapping nor ``columns`` name them,
        or ``columns`` name some for a model without, or another number of them.
    DataError
        A column is not in the record (said as the model's when the mapping named it).
    """
    k = int(valve.network.n_extra_inputs_)
    mapping = valve.data_mapping
    stored = () if mapping is None else tuple(mapping.extra_inputs)
    if not k:
        if columns or ranges:
            raise ParameterError(
                f"--extra-input-col: {model_name} is a single-input model; it takes no extra inputs"
            )
        return None
    if columns is None and not stored:
        raise ParameterError(
            f"--extra-input-col: {model_name} takes {plural(k, 'extra measured input')} and "
            "does not name their columns; give --extra-input-col and --extra-input-range"
        )
    if columns is not None and len(columns) != k:
        raise ParameterError(
            f"--extra-input-col names {plural(len(columns), 'column')}; {model_name} takes "
            f"{plural(k, 'extra input')}"
        )
    if ranges is None and not stored:
        raise ParameterError(
            f"--extra-input-range: {model_name} stores no ranges for its extra inputs; give "
            "one per column"
        )
    if columns is not None and stored and say is not None:
        say(
            f"note: overriding the extra inputs of {model_name}: --extra-input-col "
            f"{','.join(map(str, columns))} (model: {','.join(str(e.column) for e in stored)})"
        )
    use_cols = list(columns) if columns is not None else [e.column for e in stored]
    use_ranges = list(ranges) if ranges is not None else [e.range for e in stored]
    given = [True] * k if ranges is not None else [e.range_given for e in stored]
    try:
        return extra_input_signals(
            ds, use_cols, use_ranges, given=given, option=OPTION, range_option=RANGE_OPTION
        )
    except DataError as exc:
        if columns is None:  # the stored column is missing: say the model asked for it
            raise DataError(f"{exc} (the extra input of {model_name})", params=exc.params) from None
        raise


def mapped_read_options(
    stored: Mapping[str, Any],
    changes: Mapping[str, Any] | None = None,
    *,
    base: Mapping[str, Any] | None = None,
    model_name: str = "MODEL",
) -> ReadOptions:
    """The :class:`~valvewatch.data.ReadOptions` of a model's data mapping, with changes.

    Parameters
    ----------
    stored : mapping
        The read options the mapping stores (``DataMapping.read_options``).
    changes : mapping or None
        Fields that override the stored ones. A unit changed without its range drops
        the stored range of that signal (the unit's range applies). ``start`` and
        ``end`` are never the mapping's: they are taken from here (default: the whole
        record).
    base : mapping or None
        Values of the fields the mapping does not hold (one it never stored); default:
        :class:`ReadOptions`' defaults.
    model_name : str
        The model's file, for messages.

    Raises
    ------
    ParameterError
        A field of ``changes`` is not accepted.
    ModelFileError
        The stored options, with the changes, do not make a ReadOptions (naming the
        model file and the field).
    """
    changes = dict(changes or {})
    merged = {**dict(base or {}), **stored, **changes}
    for sig in ("input", "output"):
        if f"{sig}_unit" in changes and f"{sig}_range" not in changes:
            merged[f"{sig}_range"] = None
    merged["start"], merged["end"] = changes.get("start"), changes.get("end")
    try:
        return ReadOptions(**merged)
    except ParameterError as exc:
        if set(exc.params) & set(changes):
            raise
        name = exc.params[0] if exc.params else "?"
        raise ModelFileError(f"{model_name}: field 'data.read_options.{name}': {exc}") from None
