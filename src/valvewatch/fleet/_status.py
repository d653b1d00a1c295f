"""Per-valve summary of window verdicts: persistence rule (NE 107 status), onset, trend.

The NE 107 rule
---------------
A healthy valve's windows are each called faulty with probability ``a``, the
false-alarm rate its threshold was calibrated to. Over any block of ``B``
consecutive scored windows (``block``, default 20) the number of faulty ones is then
at most Binomial(``B``, ``a``). A valve is *Maintenance required* (NE 107 code 4)
when some block holds at least ``c`` faulty windows, ``c`` the smallest count with
``P[Binomial(B, a) >= c] <= p / m``, where ``m`` is the number of blocks of the record
and ``p`` (``flag_probability``, default 0.01) the chance that a healthy valve is
flagged anywhere in its record (a Bonferroni bound over the blocks), and at least
``min_fraction`` of the block (default 0.5: 10 of 20). Otherwise it is *Good* (code 0).

The second condition keeps a healthy valve Good when its threshold's real rate on
fresh data is several times the calibrated one: a model trained on a short record
misses rare input patterns now and then, which gives isolated faulty windows (seen
on the simulated plant at 2 to 7 % with a 1 % threshold), while an incipient fault,
once it is large enough, makes nearly every window faulty. At a true rate of 5 %
the chance of 10 faulty windows in 20 is about 1e-8 per block. The alarm time is the
start of the first faulty window of the first such block: the onset as the detector
sees it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..ne107 import NE107

__all__ = ["alarm_count", "valve_summary"]

DEFAULT_BLOCK = 20
DEFAULT_FLAG_PROBABILITY = 0.01
DEFAULT_MIN_FRACTION = 0.5
SECONDS_PER_DAY = 86400.0


def _binom_sf(c: int, n: int, a: float) -> float:
    """P[Binomial(n, a) >= c]."""
    return float(sum(math.comb(n, j) * a**j * (1 - a) ** (n - j) for j in range(c, n + 1)))


def alarm_count(block: int, rate: float, n_blocks: int, flag_probability: float) -> int:
    """The count ``c`` of faulty windows in a block of ``block`` that flags a valve.

    Examples
    --------
    >>> alarm_count(20, 0.01, 540, 0.01)
    5
    """
    level = flag_probability / max(n_blocks, 1)
    for c in range(1, block + 1):
        if _binom_sf(c, block, rate) <= level:
            return c
    return block + 1  # never reached: no count is rare enough


def valve_summary(
    faulty: NDArray[np.bool_],
    score: NDArray[np.float64],
    threshold: float,
    start_time_s: NDArray[np.float64],
    false_alarm_rate: float,
    *,
    block: int = DEFAULT_BLOCK,
    flag_probability: float = DEFAULT_FLAG_PROBABILITY,
    min_fraction: float = DEFAULT_MIN_FRACTION,
) -> dict[str, Any]:
    """Windows, faulty fraction, first faulty window, alarm, trend and NE 107 status.

    Parameters
    ----------
    faulty, score : ndarray of shape (n_windows,)
        Verdicts and scores of the windows, in time order.
    threshold : float
        The rule's threshold on the score.
    start_time_s : ndarray of shape (n_windows,)
        Start time of each window, s.
    false_alarm_rate : float
        Rate the threshold was calibrated to (per window).
    block, flag_probability, min_fraction
        See the module's NE 107 rule.

    Returns
    -------
    dict
        ``windows``, ``faulty``, ``faulty_fraction``, ``first_fault_time_s``,
        ``alarm_time_s``, ``alarm_count`` (the count that flags a block), ``block``,
        ``score_trend_per_day`` (least-squares slope of the score, per day),
        ``ratio_trend_per_day`` (of score / threshold), ``max_ratio``, ``status`` and
        ``status_code``.
    """
    n = int(faulty.size)
    b = min(block, n) if n else block
    n_blocks = max(n - b + 1, 1)
    c = alarm_count(b, false_alarm_rate, n_blocks, flag_probability) if n else 0
    c = max(c, math.ceil(min_fraction * b))
    alarm = None
    if n and c <= b:
        counts = np.convolve(faulty.astype(np.int64), np.ones(b, dtype=np.int64), "valid")
        hit = np.flatnonzero(counts >= c)
        if hit.size:
            i0 = int(hit[0])
            alarm = float(start_time_s[i0 + int(np.argmax(faulty[i0 : i0 + b]))])
    k = int(np.count_nonzero(faulty))
    trend = ratio_trend = None
    if n >= 2 and np.ptp(start_time_s) > 0:
        days = (start_time_s - start_time_s[0]) / SECONDS_PER_DAY
        trend = float(np.polyfit(days, score, 1)[0])
        ratio_trend = trend / threshold if threshold > 0 else None
    status = NE107.MAINTENANCE_REQUIRED if alarm is not None else NE107.NORMAL
    return {
        "windows": n,
        "faulty": k,
        "faulty_fraction": k / n if n else None,
        "first_fault_time_s": float(start_time_s[np.argmax(faulty)]) if k else None,
        "alarm_time_s": alarm,
        "alarm_count": c,
        "block": b,
        "threshold": float(threshold),
        "false_alarm_rate": float(false_alarm_rate),
        "score_trend_per_day": trend,
        "ratio_trend_per_day": ratio_trend,
        "max_ratio": float(np.max(score) / threshold) if n and threshold > 0 else None,
        "status": status.label,
        "status_code": int(status),
    }
