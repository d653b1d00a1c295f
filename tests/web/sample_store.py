"""A sample store for the dashboard's tests, its benchmark and its screenshots.

Test code, not part of the package: ``tests/web/conftest.py`` imports it for the web
tests, ``benchmarks/bench_dashboard.py`` from this folder.

Written through the store's own API (:meth:`Store.transaction`, the alarm state
machine :func:`step`, :func:`device_status`), so its files are what a monitor writes.
The verdicts are synthetic (scores drawn around a healthy level, a faulty stretch at
the end for the alarm valve), but the alarm states and NE 107 statuses follow from
them by the library's own rules.
"""

from __future__ import annotations

import itertools
import os
from dataclasses import replace
from pathlib import Path

import numpy as np

from valvewatch._errors import check_param
from valvewatch._rng import RngLike, as_generator
from valvewatch.live import (
    AlarmStatus,
    Shelve,
    Store,
    TrainingEnvelope,
    Window,
    WindowEvidence,
    WindowRecord,
    device_status,
    status_inputs_to_dict,
    step,
    valve_names,
)

__all__ = ["SAMPLE_ROLES", "build_sample_store"]

#: The valves of a sample store with a status other than Good (when there are >= 5),
#: and why: name -> role.
SAMPLE_ROLES = {
    "V002": "failure",  # a fault alarm raised, then the signals went stale
    "V003": "alarm",  # a confirmed fault: unacknowledged alarm, maintenance required
    "V004": "off_spec",  # input outside the trained range
    "V005": "shelved",  # the alarm shelved: function check
}
_THRESHOLD = 0.35
_DAY = 86400.0


def _role(name: str, n: int, alarm_valve: str) -> str:
    if name == alarm_valve:
        return "alarm"
    if n >= 5 and SAMPLE_ROLES.get(name, "alarm") != "alarm":
        return SAMPLE_ROLES[name]
    return "good"


def _write_valve(
    store: Store,
    name: str,
    role: str,
    times: np.ndarray,
    window_s: float,
    g: np.random.Generator,
) -> None:
    """Write the windows ending at ``times`` (one transaction per UTC day)."""
    n = times.size
    faulty = np.zeros(n, dtype=bool)
    if role in ("alarm", "failure"):
        faulty[-max(3, n // 10) :] = True
    score = _THRESHOLD * np.where(faulty, 2.5, 0.45) * np.exp(0.25 * g.standard_normal(n))
    faulty = score > _THRESHOLD
    # the 'residual' statistic: the score is the residual energy of the window's samples
    # (one a second), whose rms in % of stroke follows from it as the monitor computes it
    samples = max(1, round(window_s))
    rms = 100.0 * np.sqrt(score / samples)
    env = TrainingEnvelope(0.0, 1.0)
    ev = WindowEvidence(0.2, 0.8, 40 if role == "off_spec" else 0, 0.0)
    problem = "stale" if role == "failure" else None
    days = np.floor(times / _DAY)
    cuts = np.flatnonzero(np.r_[True, days[1:] != days[:-1], True])
    for a, b in itertools.pairwise(cuts):
        with store.transaction(name) as tx:
            alarm: AlarmStatus = tx.state.alarm
            recs: list[WindowRecord] = []
            for k in range(a, b):
                t = float(times[k])
                alarm, trans = step(alarm, Window(t, bool(faulty[k])), tx.state.alarm_config)
                if role == "shelved" and k == n - 2:
                    alarm, more = step(alarm, Shelve(t, 8 * 3600.0, by="sample"))
                    trans = trans + more
                tx.add_transitions(trans)
                res = device_status(
                    alarm_state=alarm.state,
                    alarm_active=alarm.active,
                    evidence=ev,
                    envelope=env,
                    signal_problem=problem if k == n - 1 else None,
                )
                recs.append(
                    WindowRecord(
                        tx.next_seq + len(recs), t - window_s, t, 1.0, 1.0, float(score[k]),
                        float(score[k]), _THRESHOLD, float(rms[k]), bool(faulty[k]), res.status,
                    )
                )  # fmt: skip
            tx.add_windows(recs)
            tx.state = replace(
                tx.state,
                alarm=alarm,
                status=res.status,
                reasons=res.reasons,
                status_inputs=status_inputs_to_dict(env, ev, problem),
                # the stale valve's last sample came a window before its last verdict
                last_sample_time=float(times[b - 1] - (window_s if problem else 0.0)),
                updated_at=float(times[b - 1]),
            )


def build_sample_store(
    path: str | os.PathLike[str],
    *,
    valves: int = 12,
    windows: int = 60,
    window_s: float = 160.0,
    end: float = 1_797_336_000.0,
    alarm_valve: str = "V003",
    long_valve: str | None = None,
    long_windows: int = 0,
    rng: RngLike = None,
) -> Path:
    """Write a store of ``valves`` valves (``V001`` ...) with ``windows`` windows each.

    Parameters
    ----------
    path : str or path-like
        The store directory to create (must not hold a store yet).
    valves : int
        Number of valves (>= 1).
    windows : int
        Windows per valve (>= 3), ``window_s`` apart, the last ending at ``end``.
    window_s : float
        Window length, s (160 samples at 1 s: 160).
    end : float
        End time of the last window, Unix s (default 2026-12-15T12:00Z).
    alarm_valve : str
        The valve whose last windows are faulty: its alarm is raised and
        unacknowledged and its NE 107 status is Maintenance required. With at least
        5 valves, :data:`SAMPLE_ROLES` also gives V002 Failure (its signals lost after
        a fault alarm was raised), V004 Out of specification and V005 Function check
        (shelved alarm).
    long_valve : str, optional
        One valve that has ``long_windows`` windows instead (a long history).
    long_windows : int
        See ``long_valve``.
    rng : numpy.random.Generator, int or None
        Randomness of the scores.

    Returns
    -------
    pathlib.Path
        The store directory.
    """
    o = "build_sample_store"
    check_param(o, "valves", valves >= 1, "at least 1", valves)
    check_param(o, "windows", windows >= 3, "at least 3", windows)
    check_param(o, "window_s", window_s > 0, "a positive number of seconds", window_s)
    g = as_generator(rng)
    names = valve_names(valves)
    p = Path(path)
    with Store(p, create=True) as store:
        check_param(o, "path", not store.valves(), "a directory without a store", str(p))
        for name in names:
            n = long_windows if name == long_valve and long_windows >= 3 else windows
            times = end - window_s * np.arange(n - 1, -1, -1, dtype=np.float64)
            _write_valve(store, name, _role(name, valves, alarm_valve), times, window_s, g)
    return p
