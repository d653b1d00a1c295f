"""The one window schema: what every judged window carries, in ``detect`` and the fleet.

A window's fields are those of the ``detect --json`` contract (``start``, ``end``,
their wall-clock ``start_time`` / ``end_time``, the three energies, ``residual_rms_pct``,
``score``, ``faulty``) and its ``verdict``, one of :data:`VERDICTS`. ``faulty`` keeps
its boolean for old readers; only ``faulty`` windows count toward alarms. With the
rule alone every window is ``normal`` or ``faulty``; with a model's routine-data
judgement (:mod:`._routine`) a window the detector declines to judge is ``not enough
excitation`` (no fault kind could show in it), ``outside the trained envelope`` or
``signal problem`` (spikes or a frozen reading), and is never ``faulty``.

:data:`WINDOW_FIELDS` are the keys of a ``detect --json`` window (``detect --csv``
writes them with the window's number first); :data:`WINDOW_COLUMNS` are the columns of
a fleet valve's window table (its Parquet schema), which adds the time in seconds
beside the stamps, the rule's threshold and the score's ratio to it.

The monitor's store keeps the same windows as :data:`STORE_COLUMNS`: the valve's window
number ``seq`` instead of the sample range, and after the verdict the valve's NE 107
status and the top hypothesis of its diagnosis. Every column of the three tables is
one field of :data:`WINDOW_TYPES` (its name and its Arrow type), so a field means the
same and has the same type wherever a window is written.

The residual's rms over a window is one definition,
:func:`valvewatch.detection.residual_rms_pct`: ``100 * sqrt(E_r / n)``, % of stroke.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..detection import DetectionResult, residual_rms_pct

__all__ = [
    "NOT_JUDGED",
    "STORE_COLUMNS",
    "VERDICTS",
    "WINDOW_COLUMNS",
    "WINDOW_FIELDS",
    "WINDOW_TYPES",
    "routine_summary",
    "verdicts",
    "window_frame",
    "window_rows",
    "window_schema",
]

#: What a window may be called (DESIGN.md): only ``faulty`` counts toward alarms.
VERDICTS = (
    "normal",
    "faulty",
    "not enough excitation",
    "outside the trained envelope",
    "signal problem",
)

#: Every field a window may carry, in the order the tables write them, and its Arrow
#: type (``timestamp[us, UTC]`` for the wall-clock stamps): the one window schema.
WINDOW_TYPES: dict[str, str] = {
    "window": "int64",
    "seq": "int64",
    "start": "int64",
    "end": "int64",
    "start_time_s": "float64",
    "end_time_s": "float64",
    "start_time": "timestamp[us, UTC]",
    "end_time": "timestamp[us, UTC]",
    "energy_input": "float64",
    "energy_output": "float64",
    "energy_residual": "float64",
    "score": "float64",
    "threshold": "float64",
    "ratio": "float64",
    "residual_rms_pct": "float64",
    "faulty": "bool",
    "verdict": "string",
    "status": "string",
    "status_code": "int8",
    "diagnosis_fault": "string",
    "diagnosis_size": "float64",
    "diagnosis_unit": "string",
    "diagnosis": "string",
}

#: Keys of one ``detect --json`` window, in order.
WINDOW_FIELDS = (
    "start",
    "end",
    "start_time",
    "end_time",
    "energy_input",
    "energy_output",
    "energy_residual",
    "residual_rms_pct",
    "score",
    "faulty",
    "verdict",
)

#: Columns of a fleet valve's window table, in order (the Parquet schema of ``fleet detect``).
WINDOW_COLUMNS = (
    "window",
    "start",
    "end",
    "start_time_s",
    "end_time_s",
    "start_time",
    "end_time",
    "energy_input",
    "energy_output",
    "energy_residual",
    "score",
    "threshold",
    "ratio",
    "residual_rms_pct",
    "faulty",
    "verdict",
)

#: Columns of the monitor's store's window parts, in order (``valve`` comes from the
#: partition path): the window's number, its times, its judgement, the valve's NE 107
#: status after it and its diagnosis. ``verdict`` and the diagnosis came later: null
#: in the parts of older stores, whose ``verdict`` is read from ``faulty``.
STORE_COLUMNS = (
    "seq",
    "start_time",
    "end_time",
    "energy_input",
    "energy_output",
    "energy_residual",
    "score",
    "threshold",
    "residual_rms_pct",
    "faulty",
    "verdict",
    "status",
    "status_code",
    "diagnosis_fault",
    "diagnosis_size",
    "diagnosis_unit",
    "diagnosis",
)


def window_schema(columns: Sequence[str]) -> Any:
    """The Arrow schema (a ``pyarrow.Schema``) of a table of ``columns`` of the window
    schema, with each field's type from :data:`WINDOW_TYPES`."""
    import pyarrow as pa  # only when a table is written

    def arrow(name: str) -> Any:
        return (
            pa.timestamp("us", tz="UTC")
            if name.startswith("timestamp")
            else pa.type_for_alias(name)
        )

    return pa.schema([(c, arrow(WINDOW_TYPES[c])) for c in columns])


def verdicts(faulty: ArrayLike) -> list[str]:
    """The verdict of each window from its boolean: ``faulty`` or ``normal``."""
    return [VERDICTS[1] if f else VERDICTS[0] for f in np.asarray(faulty, dtype=bool)]


def window_rows(
    result: DetectionResult, judged: Sequence[str] | None = None
) -> list[dict[str, Any]]:
    """One dict per window with the keys of :data:`WINDOW_FIELDS` (``detect --json``).

    ``judged``: the routine-data verdict of each window (default: from ``faulty``).
    """
    rows = result.windows()
    words = verdicts(result.faulty) if judged is None else list(judged)
    for row, verdict in zip(rows, words, strict=True):
        row["verdict"] = verdict
    return rows


#: The verdicts of windows that were not judged, and the summary's key for each.
NOT_JUDGED = {
    "not enough excitation": "not_enough_excitation",
    "outside the trained envelope": "outside_envelope",
    "signal problem": "signal_problem",
}


def routine_summary(s: Mapping[str, Any]) -> dict[str, Any]:
    """The summary's ``routine`` entry from a routine judgement's summary: the count of
    each verdict, the windows not judged (in all and by reason), the judged share, per
    fault kind the share of the record's windows that were judged and could show it
    (``can_show_fraction``), and the signal problems."""
    counts = {str(k): int(v) for k, v in s["verdicts"].items()}
    not_judged = {key: counts.get(word, 0) for word, key in NOT_JUDGED.items()}
    return {
        "verdicts": counts,
        "not_judged": sum(not_judged.values()),
        **not_judged,
        "judged_fraction": float(s["judged_fraction"]),
        "can_show_fraction": {str(k): float(v) for k, v in s["can_show_fraction"].items()},
        "false_alarm_rate": float(s["false_alarm_rate"]),
        "signal_problems": dict(s.get("signal_problems", {})),
    }


def _stamps(t: np.ndarray, dated: bool) -> Any:
    import pandas as pd  # only when a table is made

    if not dated:
        return pd.Series(pd.NaT, index=range(t.size), dtype="datetime64[us, UTC]")
    return pd.Series(pd.to_datetime(np.round(t * 1e6).astype(np.int64), unit="us", utc=True))


def window_frame(
    result: DetectionResult,
    time_s: np.ndarray,
    dated: bool,
    dt: float,
    judged: Sequence[str] | None = None,
) -> Any:
    """The windows as a table of :data:`WINDOW_COLUMNS` (a pandas DataFrame).

    Parameters
    ----------
    result : DetectionResult
        A detection on a record without a time axis (indices count the record's samples).
    time_s : ndarray of shape (n_samples,)
        Each sample's time, s (since the epoch when ``dated``).
    dated : bool
        Whether the record had date-times: then ``start_time`` / ``end_time`` are UTC
        stamps, else missing.
    dt : float
        Sample time, s (a window ends one sample after its last sample's time).
    judged : sequence of str, optional
        The routine-data verdict of each window (default: from ``result.faulty``).
    """
    import pandas as pd  # only when a table is made

    e = result.energies
    start, end = e.start.astype(np.int64), e.end.astype(np.int64)
    t0 = time_s[start] if start.size else np.zeros(0)
    t1 = time_s[end - 1] + dt if start.size else np.zeros(0)
    thr = float(result.threshold)
    return pd.DataFrame(
        {
            "window": np.arange(start.size, dtype=np.int64),
            "start": start,
            "end": end,
            "start_time_s": t0,
            "end_time_s": t1,
            "start_time": _stamps(t0, dated),
            "end_time": _stamps(t1, dated),
            "energy_input": e.input,
            "energy_output": e.output,
            "energy_residual": e.residual,
            "score": result.score,
            "threshold": np.full(start.size, thr),
            "ratio": result.score / thr if thr > 0 else np.full(start.size, np.nan),
            "residual_rms_pct": residual_rms_pct(e.residual, end - start),
            "faulty": result.faulty.astype(bool),
            "verdict": pd.Series(
                verdicts(result.faulty) if judged is None else list(judged), dtype="string"
            ),
        },
        columns=list(WINDOW_COLUMNS),
    )
