"""The one window schema: what every judged window carries, in ``detect`` and the fleet.

A window's fields are those of the ``detect --json`` contract (``start``, ``end``,
their wall-clock ``start_time`` / ``end_time``, the three energies, ``residual_rms_pct``,
``score``, ``faulty``) and its ``verdict``, one of :data:`VERDICTS`. ``faulty`` keeps
its boolean for old readers; only ``faulty`` windows count toward alarms. Every
window is ``normal`` or ``faulty`` today; the other verdicts are the words a window
gets when the detector declines to judge it (too little excitation, an input outside
the trained envelope, a damaged signal), and the schema has their field already.

:data:`WINDOW_FIELDS` are the keys of a ``detect --json`` window (``detect --csv``
writes them with the window's number first); :data:`WINDOW_COLUMNS` are the columns of
a fleet valve's window table (its Parquet schema), which adds the time in seconds
beside the stamps, the rule's threshold and the score's ratio to it.

The residual's rms over a window is one definition,
:func:`valvewatch.detection.residual_rms_pct`: ``100 * sqrt(E_r / n)``, % of stroke.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..detection import DetectionResult, residual_rms_pct

__all__ = [
    "VERDICTS",
    "WINDOW_COLUMNS",
    "WINDOW_FIELDS",
    "verdicts",
    "window_frame",
    "window_rows",
]

#: What a window may be called (DESIGN.md): only ``faulty`` counts toward alarms.
VERDICTS = (
    "normal",
    "faulty",
    "not enough excitation",
    "outside the trained envelope",
    "signal problem",
)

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


def verdicts(faulty: ArrayLike) -> list[str]:
    """The verdict of each window from its boolean: ``faulty`` or ``normal``."""
    return [VERDICTS[1] if f else VERDICTS[0] for f in np.asarray(faulty, dtype=bool)]


def window_rows(result: DetectionResult) -> list[dict[str, Any]]:
    """One dict per window with the keys of :data:`WINDOW_FIELDS` (``detect --json``)."""
    rows = result.windows()
    for row, verdict in zip(rows, verdicts(result.faulty), strict=True):
        row["verdict"] = verdict
    return rows


def _stamps(t: np.ndarray, dated: bool) -> Any:
    import pandas as pd  # only when a table is made

    if not dated:
        return pd.Series(pd.NaT, index=range(t.size), dtype="datetime64[us, UTC]")
    return pd.Series(pd.to_datetime(np.round(t * 1e6).astype(np.int64), unit="us", utc=True))


def window_frame(result: DetectionResult, time_s: np.ndarray, dated: bool, dt: float) -> Any:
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
            "verdict": pd.Series(verdicts(result.faulty), dtype="string"),
        },
        columns=list(WINDOW_COLUMNS),
    )
