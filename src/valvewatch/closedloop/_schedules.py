"""What drives the loop from outside: setpoint schedules, load disturbances, manual stretches.

Each is a frozen specification with ``signal(n, dt, rng)`` that draws its signal on the
simulation's time axis (``t_k = k dt``); the same specification and seed give the same
signal.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from .._errors import ParameterError, check_param
from .._rng import RngLike, as_generator

__all__ = ["LoadDisturbance", "ManualStretches", "SetpointSchedule"]

Array = NDArray[np.float64]


def _finite(x: object) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _pair(owner: str, name: str, v: object, positive: bool = False) -> tuple[float, float]:
    try:
        lo, hi = (float(x) for x in v)  # type: ignore[attr-defined]
    except (TypeError, ValueError):
        lo = hi = math.nan
    ok = math.isfinite(lo) and math.isfinite(hi) and lo <= hi and (not positive or lo > 0)
    check_param(owner, name, ok, "a pair (low, high) of finite numbers, low <= high"
                + (", low > 0" if positive else ""), v)  # fmt: skip
    return lo, hi


def _times(owner: str, name: str, v: Sequence[float]) -> tuple[float, ...]:
    out = tuple(float(x) for x in v)
    ok = all(math.isfinite(t) and t >= 0 for t in out) and list(out) == sorted(out)
    check_param(owner, name, ok, "increasing non-negative times in seconds", v)
    return out


@dataclass(frozen=True)
class SetpointSchedule:
    """The setpoint: steps at random or given times, optionally reached by ramps.

    Parameters
    ----------
    start : float
        Setpoint at ``t = 0``, % of the PV range.
    interval_s : (float, float) or None
        Random steps: the time between steps is drawn uniformly from this range, s; each new
        level uniformly from ``low..high``. None: no random steps.
    low, high : float
        Range of the random levels, %.
    times_s, values : sequence of float
        Given steps (instead of random ones): the setpoint becomes ``values[i]`` at
        ``times_s[i]``.
    ramp_s : float
        0: steps. Otherwise each change is a ramp of this duration from the previous level.

    Examples
    --------
    >>> sp = SetpointSchedule(start=40, times_s=(1.0,), values=(60,), interval_s=None)
    >>> sp.signal(4, 0.5, rng=0).tolist()
    [40.0, 40.0, 60.0, 60.0]
    """

    start: float = 50.0
    interval_s: tuple[float, float] | None = (120.0, 300.0)
    low: float = 30.0
    high: float = 70.0
    times_s: tuple[float, ...] = ()
    values: tuple[float, ...] = ()
    ramp_s: float = 0.0

    def __post_init__(self) -> None:
        o = "SetpointSchedule"
        check_param(o, "start", _finite(self.start), "a finite number, %", self.start)
        if self.interval_s is not None:
            object.__setattr__(self, "interval_s", _pair(o, "interval_s", self.interval_s, True))
        check_param(o, "low", _finite(self.low), "a finite number, %", self.low)
        check_param(o, "high", _finite(self.high) and self.high >= self.low,
                    f"a finite number >= low ({self.low})", self.high)  # fmt: skip
        object.__setattr__(self, "times_s", _times(o, "times_s", self.times_s))
        vals = tuple(float(v) for v in self.values)
        check_param(o, "values", len(vals) == len(self.times_s) and all(map(math.isfinite, vals)),
                    f"{len(self.times_s)} finite numbers (one per time)", self.values)  # fmt: skip
        object.__setattr__(self, "values", vals)
        check_param(o, "ramp_s", _finite(self.ramp_s) and self.ramp_s >= 0,
                    "a non-negative number of seconds", self.ramp_s)  # fmt: skip
        if self.times_s and self.interval_s is not None:
            raise ParameterError(
                "SetpointSchedule: give either random steps (interval_s) or given steps "
                "(times_s, values), not both; set interval_s=None with times_s."
            )

    def changes(self, duration_s: float, rng: RngLike = None) -> list[tuple[float, float]]:
        """The ``(time_s, level)`` of each change within ``duration_s``."""
        if self.interval_s is None:
            return [(t, v) for t, v in zip(self.times_s, self.values, strict=True)
                    if t < duration_s]  # fmt: skip
        g = as_generator(rng)
        out = []
        t = float(g.uniform(*self.interval_s))
        while t < duration_s:
            out.append((t, float(g.uniform(self.low, self.high))))
            t += float(g.uniform(*self.interval_s))
        return out

    def signal(self, n: int, dt: float, rng: RngLike = None) -> Array:
        """The setpoint at ``t_k = k dt``, ``k = 0..n-1``, %."""
        t = np.arange(n) * dt
        sp = np.full(n, float(self.start))
        prev = float(self.start)
        for when, level in self.changes(n * dt, rng):
            if self.ramp_s > 0:
                frac = np.clip((t - when) / self.ramp_s, 0.0, 1.0)
                sp = np.where(t >= when, prev + frac * (level - prev), sp)
            else:
                sp[t >= when] = level
            prev = level
        return sp


@numba.njit(cache=True)
def _reflected_walk(steps: Array, x0: float, lo: float, hi: float) -> Array:
    """Cumulative sum of ``steps`` from ``x0``, reflected back into ``lo..hi``."""
    out = np.empty(steps.size)
    x = x0
    for k in range(steps.size):
        out[k] = x
        x += steps[k]
        for _ in range(8):  # a step larger than the band reflects more than once
            if x > hi:
                x = 2.0 * hi - x
            elif x < lo:
                x = 2.0 * lo - x
            else:
                break
        x = min(max(x, lo), hi)
    return out


@dataclass(frozen=True)
class LoadDisturbance:
    """A load disturbance at the process input, in % of the valve's travel.

    The sum of a bounded random walk, steps and an external oscillation.

    Parameters
    ----------
    walk_std : float
        Random walk: standard deviation of its increments, % per square root of a second
        (``walk_std * sqrt(dt)`` per sample); 0 for none.
    walk_bound : (float, float)
        The walk is reflected back into this band, %.
    step_times_s, step_sizes : sequence of float
        Steps: ``step_sizes[i]`` % added from ``step_times_s[i]`` on.
    oscillation_amplitude : float
        Amplitude of an external sinusoidal disturbance, % (0: none).
    oscillation_period_s : float
        Its period, s.

    Examples
    --------
    >>> LoadDisturbance(step_times_s=(1.0,), step_sizes=(5.0,)).signal(3, 0.5, rng=0).tolist()
    [0.0, 0.0, 5.0]
    """

    walk_std: float = 0.0
    walk_bound: tuple[float, float] = (-10.0, 10.0)
    step_times_s: tuple[float, ...] = ()
    step_sizes: tuple[float, ...] = ()
    oscillation_amplitude: float = 0.0
    oscillation_period_s: float = 100.0

    def __post_init__(self) -> None:
        o = "LoadDisturbance"
        check_param(o, "walk_std", _finite(self.walk_std) and self.walk_std >= 0,
                    "a non-negative number, % per sqrt(s)", self.walk_std)  # fmt: skip
        object.__setattr__(self, "walk_bound", _pair(o, "walk_bound", self.walk_bound))
        lo, hi = self.walk_bound
        check_param(o, "walk_bound", lo <= 0 <= hi, "a band that contains 0", self.walk_bound)
        object.__setattr__(self, "step_times_s", _times(o, "step_times_s", self.step_times_s))
        sizes = tuple(float(v) for v in self.step_sizes)
        check_param(o, "step_sizes",
                    len(sizes) == len(self.step_times_s) and all(map(math.isfinite, sizes)),
                    f"{len(self.step_times_s)} finite numbers (one per time)",
                    self.step_sizes)  # fmt: skip
        object.__setattr__(self, "step_sizes", sizes)
        a = self.oscillation_amplitude
        check_param(o, "oscillation_amplitude", _finite(a) and a >= 0, "a non-negative %", a)
        p = self.oscillation_period_s
        check_param(o, "oscillation_period_s", _finite(p) and p > 0, "a positive time, s", p)

    def signal(self, n: int, dt: float, rng: RngLike = None) -> Array:
        """The load at ``t_k = k dt``, %."""
        g = as_generator(rng)
        t = np.arange(n) * dt
        load = np.zeros(n)
        if self.walk_std > 0:
            steps = g.normal(0.0, self.walk_std * math.sqrt(dt), n)
            load += _reflected_walk(steps, 0.0, *self.walk_bound)
        for when, size in zip(self.step_times_s, self.step_sizes, strict=True):
            load[t >= when] += size
        if self.oscillation_amplitude > 0:
            load += self.oscillation_amplitude * np.sin(2 * np.pi * t / self.oscillation_period_s)
        return load


@dataclass(frozen=True)
class ManualStretches:
    """Stretches in which the operator has the loop in manual (the output held or given).

    Parameters
    ----------
    stretches_s : sequence of (start_s, stop_s)
        Given stretches, s.
    per_hour : float
        Random stretches: their expected number per hour (their starts uniform over the
        record, their number ``round(per_hour * hours)``).
    duration_s : (float, float)
        Range of a random stretch's duration, s.
    always : bool
        The whole record in manual: the loop is open, the valve driven by the output given.

    Examples
    --------
    >>> ManualStretches(stretches_s=((1.0, 2.0),)).signal(5, 0.5, rng=0).tolist()
    [False, False, True, True, False]
    """

    stretches_s: tuple[tuple[float, float], ...] = ()
    per_hour: float = 0.0
    duration_s: tuple[float, float] = (60.0, 300.0)
    always: bool = False

    def __post_init__(self) -> None:
        o = "ManualStretches"
        pairs = tuple(_pair(o, "stretches_s", s) for s in self.stretches_s)
        check_param(o, "stretches_s", all(a >= 0 for a, _ in pairs),
                    "(start_s, stop_s) pairs of non-negative times", self.stretches_s)  # fmt: skip
        object.__setattr__(self, "stretches_s", pairs)
        check_param(o, "per_hour", _finite(self.per_hour) and self.per_hour >= 0,
                    "a non-negative number", self.per_hour)  # fmt: skip
        object.__setattr__(self, "duration_s", _pair(o, "duration_s", self.duration_s, True))
        check_param(o, "always", isinstance(self.always, bool), "True or False", self.always)

    def signal(self, n: int, dt: float, rng: RngLike = None) -> NDArray[np.bool_]:
        """Whether the loop is in manual at ``t_k = k dt``."""
        if self.always:
            return np.ones(n, bool)
        t = np.arange(n) * dt
        manual = np.zeros(n, bool)
        stretches = list(self.stretches_s)
        count = round(self.per_hour * n * dt / 3600.0)
        if count:
            g = as_generator(rng)
            for _ in range(count):
                start = float(g.uniform(0.0, n * dt))
                stretches.append((start, start + float(g.uniform(*self.duration_s))))
        for a, b in stretches:
            manual |= (t >= a) & (t < b)
        return manual
