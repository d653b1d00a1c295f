"""The dashboard's words and the numbers it says in them (no web framework here).

One vocabulary for every page and the shift report: NE 107 labels as
:class:`~valvewatch.ne107.NE107` spells them ("Maintenance required"), the window verdicts
of the design notes (``normal``, ``faulty``, ``not enough excitation``, ``outside the
trained envelope``, ``signal problem``), units written out, and counted nouns with their
plural ("1 alarm", "2 alarms").

The score of a window is said the way a valve engineer reads it: its residual in % of
stroke against the limit that the rule's threshold sets on the same scale
(:func:`residual_limit_pct`).
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError
from .._words import plural

__all__ = [
    "SIGNAL_WORDS",
    "VERDICTS",
    "plural",
    "reason_words",
    "residual_limit_pct",
    "residual_limits_pct",
    "score_words",
    "signal_words",
    "span_text",
    "time_words",
    "time_zone",
    "verdict_of",
]

#: A window's verdict, as the design notes spell them (the store's ``verdict`` column).
VERDICTS = (
    "normal",
    "faulty",
    "not enough excitation",
    "outside the trained envelope",
    "signal problem",
)
#: What a signal problem of the monitor (:data:`valvewatch.live.SIGNAL_PROBLEMS`) is
#: called on the pages.
SIGNAL_WORDS = {"stale": "signals lost", "missing": "signals missing", "bad": "signals bad"}
#: The rules' statistics whose score is the residual energy over a factor that the window
#: fixes (``residual``: ``E_r``; ``normalised``: ``E_r / (a + b E_uc)``).
_RESIDUAL_STATISTICS = ("residual", "normalised")


def span_text(s: float) -> str:
    """``s`` seconds in the largest unit that divides it: ``7 d``, ``36 h``, ``90 s``."""
    for unit, size in (("d", 86400), ("h", 3600), ("min", 60)):
        if s >= size and s % size == 0:
            return f"{s / size:g} {unit}"
    return f"{s:g} s"


def _finite(*xs: object) -> bool:
    return all(isinstance(x, int | float) and math.isfinite(x) for x in xs)


def residual_limit_pct(
    energy_residual: float | None,
    score: float | None,
    threshold: float | None,
    residual_rms_pct: float | None,
    statistic: str | None = None,
) -> float | None:
    """The residual rms, % of stroke, at which a window's score would reach its threshold.

    A window's residual rms is ``r = 100 * sqrt(E_r / n)`` (% of stroke, over its ``n``
    samples), so the stored window gives its length: ``n = E_r / (r / 100)**2``. When the
    rule's score is the residual energy over a factor ``c`` that the window fixes
    (``score = E_r / c``: the ``residual`` statistic with ``c = 1``, the ``normalised``
    one with ``c = a + b E_uc``), the score reaches the threshold ``T`` at ``E_r = T c``,
    that is at a residual rms of ``100 * sqrt(T c / n) = r * sqrt(T / score)``.

    Parameters
    ----------
    energy_residual, score, threshold, residual_rms_pct : float or None
        The stored window's.
    statistic : str, optional
        The rule's statistic (a model's ``detector.statistic``). Without it the score is
        taken as a residual energy only when it equals ``energy_residual``.

    Returns
    -------
    float or None
        The limit, % of stroke; None when the score is not a residual energy (the
        paper's classifier gives a probability) or a value is missing.

    >>> round(residual_limit_pct(0.016, 0.016, 0.064, 1.0), 6)  # 160 samples
    2.0
    >>> residual_limit_pct(0.016, 0.2, 0.5, 1.0) is None  # a probability, not an energy
    True
    """
    if not _finite(energy_residual, score, threshold, residual_rms_pct):
        return None
    assert energy_residual is not None and score is not None
    assert threshold is not None and residual_rms_pct is not None
    if energy_residual <= 0 or score <= 0 or threshold < 0 or residual_rms_pct <= 0:
        return None
    if statistic is None:
        if not math.isclose(score, energy_residual, rel_tol=1e-9, abs_tol=0.0):
            return None
    elif statistic not in _RESIDUAL_STATISTICS:
        return None
    return residual_rms_pct * math.sqrt(threshold / score)


def residual_limits_pct(
    energy_residual: NDArray[np.float64],
    score: NDArray[np.float64],
    threshold: NDArray[np.float64],
    residual_rms_pct: NDArray[np.float64],
    statistic: str | None = None,
) -> NDArray[np.float64]:
    """:func:`residual_limit_pct` of arrays of windows (NaN where it has none)."""
    er, sc, thr, rms = (np.asarray(a, dtype=np.float64) for a in
                        (energy_residual, score, threshold, residual_rms_pct))  # fmt: skip
    with np.errstate(invalid="ignore", divide="ignore"):
        ok = np.isfinite(er) & np.isfinite(sc) & np.isfinite(thr) & np.isfinite(rms)
        ok &= (er > 0) & (sc > 0) & (thr >= 0) & (rms > 0)
        if statistic is None:
            ok &= np.abs(sc - er) <= 1e-9 * np.maximum(np.abs(sc), np.abs(er))
        elif statistic not in _RESIDUAL_STATISTICS:
            ok[:] = False
        return np.where(ok, rms * np.sqrt(np.where(ok, thr / np.where(ok, sc, 1.0), 0.0)), np.nan)


def score_words(window: Mapping[str, Any] | None) -> str:
    """A window's score in words: ``residual 1.2 % of stroke against a limit of 2.0 %``.

    Uses ``residual_rms_pct`` and ``residual_limit_pct``; without a limit, the score
    against the threshold.

    The number and its ``%`` are joined by a no-break space, so a line never breaks
    between them.

    >>> score_words({"residual_rms_pct": 1.234, "residual_limit_pct": 2.0})
    'residual 1.2\xa0% of stroke against a limit of 2.0\xa0%'
    >>> score_words({"residual_rms_pct": None, "score": 0.7, "threshold": 0.5})
    'score 0.7 against a threshold of 0.5'
    """
    if window is None:
        return "no window judged yet"
    rms, limit = window.get("residual_rms_pct"), window.get("residual_limit_pct")
    if _finite(rms) and _finite(limit):
        return f"residual {_pct(rms)}\u00a0% of stroke against a limit of {_pct(limit)}\u00a0%"
    if _finite(rms):
        return f"residual {_pct(rms)}\u00a0% of stroke"
    score, thr = window.get("score"), window.get("threshold")
    if _finite(score, thr):
        return f"score {score:.3g} against a threshold of {thr:.3g}"
    return "no score"


def _pct(x: Any) -> str:
    """A percentage with one decimal, or two significant digits below 0.1."""
    v = float(x)
    return f"{v:.2g}" if 0 < abs(v) < 0.1 else f"{v:.1f}"


def verdict_of(window: Mapping[str, Any]) -> str:
    """A stored window's verdict: its ``verdict`` when it carries one, else its boolean's."""
    v = window.get("verdict")
    if isinstance(v, str) and v in VERDICTS:
        return v
    return "faulty" if window.get("faulty") else "normal"


def reason_words(reason: str) -> str:
    """A status reason of the monitor in the pages' words (``signals stale``: ``signals lost``).

    >>> reason_words("signals stale"), reason_words("alarm shelved")
    ('signals lost', 'alarm shelved')
    """
    for problem, words in SIGNAL_WORDS.items():
        if reason == f"signals {problem}":
            return words
    return reason


def signal_words(problem: str | None) -> str | None:
    """A signal problem of the monitor in the pages' words (``stale``: ``signals lost``)."""
    if problem is None:
        return None
    return SIGNAL_WORDS.get(problem, f"signals {problem}")


def time_words(t: float | None, tz: _dt.tzinfo | None = None) -> str:
    """A time as the pages print it: ``2026-12-15 13:02 (12:02 UTC)`` in the zone ``tz``,
    or ``2026-12-15 12:02 UTC`` without one.

    >>> import zoneinfo
    >>> time_words(1_797_336_000.0, zoneinfo.ZoneInfo("Europe/Warsaw"))
    '2026-12-15 13:00 CET (12:00 UTC)'
    >>> time_words(1_797_336_000.0)
    '2026-12-15 12:00 UTC'
    """
    if t is None or not math.isfinite(t):
        return "\u2013"
    utc = _dt.datetime.fromtimestamp(t, tz=_dt.UTC)
    if tz is None:
        return utc.strftime("%Y-%m-%d %H:%M UTC")
    local = utc.astimezone(tz)
    if local.utcoffset() == _dt.timedelta(0):
        return utc.strftime("%Y-%m-%d %H:%M UTC")
    return f"{local.strftime('%Y-%m-%d %H:%M %Z')} ({utc.strftime('%H:%M')} UTC)"


def time_zone(name: str | None) -> _dt.tzinfo | None:
    """The IANA time zone ``name`` (None: None), or a :class:`ParameterError` naming it.

    >>> time_zone("Europe/Warsaw").key
    'Europe/Warsaw'
    """
    if name is None:
        return None
    import zoneinfo

    try:
        return zoneinfo.ZoneInfo(name)
    except (zoneinfo.ZoneInfoNotFoundError, ValueError):
        raise ParameterError(
            parameter="timezone", expected="an IANA time zone such as Europe/Warsaw", given=name
        ) from None
