"""The shift report as a standalone HTML file (``valvewatch serve STORE --shift-report FILE``).

The same template as the dashboard's ``/report`` page, with the style sheet inside the
file and no script, so it opens, prints and mails as one file; written atomically.
"""

from __future__ import annotations

import datetime as _dt
import time
from pathlib import Path
from typing import Any

from .._atomic import atomic_path
from .._errors import DataError
from ._data import StoreReader
from ._pages import render_report
from ._shift import DEFAULT_SHIFT_S, shift_report

__all__ = ["write_shift_report"]

STATIC = Path(__file__).with_name("static")


def write_shift_report(
    store: str | Path,
    out: str | Path,
    *,
    since: float | None = None,
    until: float | None = None,
    tz: _dt.tzinfo | None = None,
    now: float | None = None,
) -> dict[str, Any]:
    """Write the shift report of ``store`` over ``[since, until)`` to the HTML file ``out``.

    Parameters
    ----------
    store : str or path-like
        A monitor's store (a :class:`DataError` for anything else).
    out : str or path-like
        The file to write (replaced atomically; the caller refuses an existing one).
    since, until : float, optional
        The span, Unix s; default: the 8 hours up to now.
    tz : tzinfo, optional
        The zone the times are shown in beside UTC (default: UTC only).
    now : float, optional
        The time the report says it was made (default: now).

    Returns
    -------
    dict
        The report (:func:`~._shift.shift_report`).
    """
    now = time.time() if now is None else now
    until = now if until is None else until
    since = until - DEFAULT_SHIFT_S if since is None else since
    if not since < until:
        raise DataError(f"the report's start ({since}) must be before its end ({until})")
    reader = StoreReader(store)
    try:
        report = shift_report(reader, since, until, now=now)
    finally:
        reader.close()
    css = (STATIC / "dashboard.css").read_text(encoding="utf-8")
    html = render_report(report, Path(store).name or str(store), tz, css)
    with atomic_path(out) as tmp, open(tmp, "w", encoding="utf-8") as f:
        f.write(html)
    return report
