"""Trial cases of ramping (incipient) faults and their simulated records.

Each case's fault grows linearly from the healthy valve at the record's first sample (the
start of the warm-up) to its full size at the last sample, so the diagnosed stretch (the
record's last ``segment`` samples) sees a fault that is already present and still
growing. Friction and input offsets ramp through the simulator's own ramped faults
(:class:`~valvewatch.valve.FaultSpec` with ``ramp_samples``); a ramping stroke time is
simulated sample by sample (:func:`~valvewatch.valve.step`), its value changed at every
sample, so the records do not share the diagnosis's chunked forward model; a sensor bias
ramp is added to the simulated position.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..excitation import band_limited_uniform
from ..valve import FaultSpec, ValveParams, simulate, step
from ._trial_values import TrialCase

__all__ = ["ramp_case_specs", "ramp_record"]

_HOUR = 3600.0


def ramp_case_specs(valve: ValveParams, samples: int, dt: float) -> tuple[dict[str, Any], ...]:
    """The ramping faults of the trials, scaled to ``valve``, over a ``samples``-long record:
    the keyword arguments of one :class:`~valvewatch.diagnosis.TrialCase` each.

    Friction rising to twice the valve's own (5 -> 10 %), input offsets ramping to -5 and
    +5 kPa, the stroke time rising by half (2 -> 3 s); beyond that list (``issue=False``)
    a sensor bias ramping to +2 % of stroke. ``size`` is the size at the last sample,
    ``rate`` the true rate in the size's unit per hour.
    """
    hours = samples * dt / _HOUR
    f, ts = valve.friction, valve.stroke_time_s
    common = {"ramp": True, "params": valve}
    return (
        dict(
            common,
            label=f"friction {100 * f:g} -> {200 * f:g} % ramp",
            kind="friction",
            size=200 * f,
            params=replace(valve, friction=2 * f),
            rate=100 * f / hours,
        ),
        dict(
            common,
            label="offset 0 -> -5 kPa ramp",
            kind="pressure_offset",
            size=-5.0,
            offset_kpa=-5.0,
            rate=-5.0 / hours,
        ),
        dict(
            common,
            label="offset 0 -> +5 kPa ramp",
            kind="pressure_offset",
            size=5.0,
            offset_kpa=5.0,
            rate=5.0 / hours,
        ),
        dict(
            common,
            label=f"stroke time {ts:g} -> {1.5 * ts:g} s ramp",
            kind="stroke_time",
            size=1.5 * ts,
            params=replace(valve, stroke_time_s=1.5 * ts),
            rate=0.5 * ts / hours,
        ),
        dict(
            common,
            label="sensor bias 0 -> +2 % ramp",
            kind="sensor_bias",
            size=2.0,
            bias=0.02,
            issue=False,
            rate=2.0 / hours,
        ),
    )


def ramp_record(
    case: TrialCase,
    healthy: ValveParams,
    noise: float,
    n: int,
    warmup: int,
    dt: float,
    g: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """A record of ``warmup + n`` samples whose fault ramps over all of it; the last ``n``
    samples are returned."""
    m = n + warmup
    u = band_limited_uniform(m, rng=g)
    frac = np.arange(1, m + 1) / m  # the simulator's ramp fraction at each sample
    if case.kind == "stroke_time":
        ts0, ts1 = healthy.stroke_time_s, case.params.stroke_time_s
        y = np.empty(m)
        y[0] = u[0]
        for k in range(m - 1):
            p = replace(healthy, stroke_time_s=ts0 + (ts1 - ts0) * frac[k])
            y[k + 1] = step(y[k], u[k], p, dt)
    elif case.kind == "friction":
        y = simulate(u, healthy, dt=dt, faults=[FaultSpec("friction", case.params.friction, 0, m)])
    elif case.kind == "pressure_offset":
        y = simulate(
            u, healthy, dt=dt, faults=[FaultSpec("pressure_offset", case.offset_kpa, 0, m)]
        )
    else:
        y = simulate(u, healthy, dt=dt) + case.bias * frac
    y = y + g.normal(0.0, noise, size=m)
    return u[warmup:], y[warmup:]
