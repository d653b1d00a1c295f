"""Isolation and size estimation measured on simulated faults (the headline trial list).

:func:`diagnosis_trials` runs, for every valve and every trial, a fresh healthy record
(identified with :func:`identify_valve`) and then one fresh faulty record per fault case,
diagnosed with :func:`diagnose`. The faults are injected around
:func:`valvewatch.valve.simulate` (changed :class:`~valvewatch.valve.ValveParams`, an
input offset, a position-sensor bias or gain), the measurement noise is added last.
Each faulty record runs ``warmup`` samples with the fault before the ``segment`` samples
that are diagnosed, so the stem is already in its faulty operation (a flagged run after
the onset).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from .._errors import ParameterError
from .._rng import RngLike, as_generator
from ..excitation import band_limited_uniform
from ..valve import ValveParams, simulate
from ._diagnose import Diagnosis, diagnose
from ._identify import PhysicalFit, identify_valve
from ._ramp_trials import ramp_case_specs, ramp_record
from ._trial_values import TrialCase, TrialRow, size_errors

__all__ = [
    "DiagnosisTrials",
    "TrialCase",
    "TrialValve",
    "default_valves",
    "diagnosis_trials",
    "issue_cases",
    "ramp_cases",
]


@dataclass(frozen=True)
class TrialValve:
    """A simulated valve of the trials: its parameters and measurement noise."""

    name: str
    params: ValveParams
    noise_std: float


def default_valves() -> tuple[TrialValve, ...]:
    """The paper's valve and four others (other Ts, Tc, F and noise)."""
    return (
        TrialValve("paper", ValveParams(), 0.002),
        TrialValve("fast", ValveParams(1.0, 0.3, 0.02), 0.001),
        TrialValve("slow-sticky", ValveParams(6.0, 1.5, 0.15), 0.003),
        TrialValve("noisy", ValveParams(4.0, 2.0, 0.10), 0.005),
        TrialValve("low-friction", ValveParams(3.0, 0.5, 0.01), 0.002),
    )


def issue_cases(valve: ValveParams) -> tuple[TrialCase, ...]:
    """The issue's fault list scaled to ``valve``, plus the other hypotheses and no fault.

    Friction doubles and rises by half (the paper's 5 -> 10 % and 5 -> 7.5 %), input
    offsets of -8, -5, -2.5 and +5 kPa, the stroke time rises by half (2 -> 3 s), a
    position-sensor bias of +2 % of stroke; beyond the headline list (``issue=False``):
    the time constant rises by half, a sensor gain of 0.95, and no fault.
    """
    f, ts, tc = valve.friction, valve.stroke_time_s, valve.time_constant_s
    r = replace
    cases = [
        TrialCase(
            f"friction {100 * f:g} -> {200 * f:g} %", "friction", 200 * f, r(valve, friction=2 * f)
        ),
        TrialCase(
            f"friction {100 * f:g} -> {150 * f:g} %",
            "friction",
            150 * f,
            r(valve, friction=1.5 * f),
        ),
    ]
    for kpa in (-8.0, -5.0, -2.5, 5.0):
        cases.append(TrialCase(f"offset {kpa:+g} kPa", "pressure_offset", kpa, valve, kpa))
    cases += [
        TrialCase(
            f"stroke time {ts:g} -> {1.5 * ts:g} s",
            "stroke_time",
            1.5 * ts,
            r(valve, stroke_time_s=1.5 * ts),
        ),
        TrialCase("sensor bias +2 %", "sensor_bias", 2.0, valve, bias=0.02),
        TrialCase(
            f"time constant {tc:g} -> {1.5 * tc:g} s",
            "time_constant",
            1.5 * tc,
            r(valve, time_constant_s=1.5 * tc),
            issue=False,
        ),
        TrialCase("sensor gain 0.95", "sensor_gain", 0.95, valve, gain=0.95, issue=False),
        TrialCase("no fault", "healthy", None, valve, issue=False),
    ]
    return tuple(cases)


def ramp_cases(valve: ValveParams, samples: int, dt: float) -> tuple[TrialCase, ...]:
    """The ramping faults of :func:`~valvewatch.diagnosis._ramp_trials.ramp_case_specs`."""
    return tuple(TrialCase(**spec) for spec in ramp_case_specs(valve, samples, dt))


def _record(
    case: TrialCase,
    healthy: ValveParams,
    noise: float,
    n: int,
    warmup: int,
    dt: float,
    g: np.random.Generator,
    onset: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """A record of ``warmup + n`` samples, faulty from sample ``warmup + onset`` on; the
    last ``n`` samples are returned. Before the onset the valve is ``healthy``; after it,
    the faulty valve continues from the position reached."""
    u = band_limited_uniform(n + warmup, rng=g)
    k0 = warmup + onset
    off = case.offset_kpa / case.params.input_span_kpa
    y = np.empty(u.size)
    if k0 > 0:
        y[: k0 + 1] = simulate(u[: k0 + 1], healthy, dt=dt)
        y[k0:] = simulate(u[k0:] + off, case.params, dt=dt, y0=y[k0])
    else:
        y[:] = simulate(u + off, case.params, dt=dt)
    y[k0:] = case.gain * y[k0:] + case.bias
    y += g.normal(0.0, noise, size=y.size)
    return u[warmup:], y[warmup:]


def _row(
    valve: str, c: TrialCase, trial: int, d: Diagnosis, sec: float, onset: int | None
) -> TrialRow:
    """One diagnosed trial; ``onset`` is the true onset where one was fitted."""
    h = d.hypothesis(c.kind)
    return TrialRow(
        valve=valve,
        case=c.label,
        kind=c.kind,
        issue=c.issue,
        trial=trial,
        best=d.best.fault,
        group=d.group,
        unknown=d.unknown,
        size_true=c.size,
        size_estimate=h.size,
        interval=h.interval,
        residual_ratio=d.residual_ratio,
        seconds=sec,
        onset_true=onset if c.kind != "healthy" else None,
        onset_estimate=None if c.ramp else h.onset,
        mode=h.mode,
        rate_true=c.rate,
        rate_estimate=h.rate if h.mode == "ramp" else (0.0 if c.ramp else None),
    )


def _quantiles(x: Sequence[float]) -> dict[str, float | None]:
    if not x:
        return {"median": None, "p90": None}
    a = np.asarray(x, dtype=np.float64)
    return {"median": float(np.median(a)), "p90": float(np.quantile(a, 0.9))}


@dataclass(frozen=True, eq=False)
class DiagnosisTrials:
    """All trials of :func:`diagnosis_trials` and the tables computed from them.

    Attributes
    ----------
    rows : tuple of TrialRow
        One per diagnosed record.
    valves : tuple of TrialValve
    settings : dict
        Trials, segment and training lengths, sample time, seed.
    healthy_fits : tuple of dict
        ``{"valve", "trial", "fit"}``: every healthy identification (``PhysicalFit.to_dict``).
    """

    rows: tuple[TrialRow, ...]
    valves: tuple[TrialValve, ...]
    settings: dict[str, Any]
    healthy_fits: tuple[dict[str, Any], ...] = field(repr=False)

    def _select(self, valve: str | None) -> list[TrialRow]:
        return [r for r in self.rows if valve is None or r.valve == valve]

    def confusion(self, valve: str | None = None) -> dict[str, dict[str, int]]:
        """Counts ``{true case: {diagnosed kind or 'unknown': n}}``."""
        out: dict[str, dict[str, int]] = {}
        for r in self._select(valve):
            key = "unknown" if r.unknown else r.best
            out.setdefault(r.case, {})
            out[r.case][key] = out[r.case].get(key, 0) + 1
        return out

    def table(self, valve: str | None = None) -> list[dict[str, Any]]:
        """Per case: isolation rates and the size-estimation error of the true kind.

        ``isolated``: the correct kind ranked first and not "unknown";
        ``isolated_in_group``: the correct kind in the best's group of indistinguishable
        hypotheses (see :attr:`Diagnosis.group`) and not "unknown"; ``error``: median and
        90th percentile of ``|estimate - truth|`` in the fault's unit, from the correct
        kind's hypothesis whatever its rank; ``covered``: fraction of its 95 % intervals
        that hold the truth.
        """
        rows = self._select(valve)
        out = []
        for case in dict.fromkeys(r.case for r in rows):
            rs = [r for r in rows if r.case == case]
            ok = [r.best == r.kind and not r.unknown for r in rs]
            okg = [r.kind in r.group and not r.unknown for r in rs]
            err, cov = size_errors(rs)
            out.append(
                {
                    "valve": valve if valve is not None else "all",
                    "case": case,
                    "kind": rs[0].kind,
                    "issue": rs[0].issue,
                    "trials": len(rs),
                    "isolated": float(np.mean(ok)),
                    "isolated_in_group": float(np.mean(okg)),
                    "unknown": float(np.mean([r.unknown for r in rs])),
                    "error": _quantiles(err),
                    "covered": float(np.mean(cov)) if cov else None,
                    "unit": _UNITS.get(rs[0].kind),
                    "ramp_chosen": float(np.mean([r.mode == "ramp" for r in rs])),
                    "rate_error": _quantiles(
                        [
                            abs(r.rate_estimate - r.rate_true)
                            for r in rs
                            if r.rate_estimate is not None and r.rate_true is not None
                        ]
                    ),
                    "onset_error": _quantiles(
                        [
                            abs(r.onset_estimate - r.onset_true)
                            for r in rs
                            if r.onset_estimate is not None and r.onset_true is not None
                        ]
                    ),
                }
            )
        return out

    def headline(self, valve: str | None = None) -> dict[str, Any]:
        """Rates over the faulty trials of the headline list."""
        rs = [r for r in self._select(valve) if r.issue and r.kind != "healthy"]
        return {
            "faulty_trials": len(rs),
            "isolated": float(np.mean([r.best == r.kind and not r.unknown for r in rs])),
            "isolated_in_group": float(np.mean([r.kind in r.group and not r.unknown for r in rs])),
            "seconds_median": float(np.median([r.seconds for r in rs])),
        }

    def identification(self, valve: str) -> dict[str, Any]:
        """Errors and 95 % interval coverage of the healthy identifications of one valve.

        Friction error in % of stroke, stroke time and time constant errors in % of the
        true value, offset error in kPa (the true offset is 0); median and 90th
        percentile of the absolute error over the trials.
        """
        v = next((x for x in self.valves if x.name == valve), None)
        if v is None:
            raise ParameterError(
                f"The 'valve' parameter must be one of {[x.name for x in self.valves]}. "
                f"Got {valve!r} instead."
            )
        fits = [PhysicalFit.from_dict(f["fit"]) for f in self.healthy_fits if f["valve"] == valve]
        p = v.params
        specs = (
            (
                "friction",
                "% of stroke",
                p.friction,
                lambda f: f.friction,
                lambda f: f.friction_interval,
                100.0,
            ),
            (
                "stroke_time",
                "% of value",
                p.stroke_time_s,
                lambda f: f.stroke_time_s,
                lambda f: f.stroke_time_interval_s,
                100.0 / p.stroke_time_s,
            ),
            (
                "time_constant",
                "% of value",
                p.time_constant_s,
                lambda f: f.time_constant_s,
                lambda f: f.time_constant_interval_s,
                100.0 / p.time_constant_s,
            ),
            ("offset", "kPa", 0.0, lambda f: f.offset_kpa, lambda f: f.offset_interval_kpa, 1.0),
        )
        out: dict[str, Any] = {"fits": len(fits)}
        for name, unit, true, est, itv, scale in specs:
            err = [abs(est(f) - true) * scale for f in fits]
            cov = [itv(f)[0] <= true <= itv(f)[1] for f in fits]
            out[name] = {"unit": unit, **_quantiles(err), "covered": float(np.mean(cov))}
        out["seconds_median"] = self.settings.get("identify_seconds_median", {}).get(valve)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Settings, valves, and per valve the headline, the table and the confusion."""
        per_valve: dict[str, Any] = {}
        for v in self.valves:
            per_valve[v.name] = {
                "valve": dict(asdict(v.params), noise_std=v.noise_std),
                "identification": self.identification(v.name),
                "headline": self.headline(v.name),
                "table": self.table(v.name),
                "confusion": self.confusion(v.name),
            }
        return {"settings": self.settings, "all": self.headline(), "valves": per_valve}


_UNITS = {
    "friction": "% of stroke",
    "pressure_offset": "kPa",
    "stroke_time": "s",
    "time_constant": "s",
    "sensor_bias": "% of stroke",
    "sensor_gain": "ratio",
}


def diagnosis_trials(
    valves: Sequence[TrialValve] | None = None,
    *,
    trials: int = 10,
    segment: int = 800,
    train: int = 3000,
    warmup: int = 100,
    dt: float = 0.1,
    onset: bool = False,
    ramp: bool = False,
    rng: RngLike = 0,
    progress: Callable[[str], None] | None = None,
) -> DiagnosisTrials:
    """Diagnose fresh simulated records of every fault case of every valve.

    Parameters
    ----------
    valves : sequence of TrialValve, optional
        Valves to test (default :func:`default_valves`: the paper's and four others).
    trials : int
        Trials per valve; each identifies the valve on a fresh healthy record and then
        diagnoses one fresh record of every case of :func:`issue_cases`.
    segment : int
        Samples diagnosed per faulty record (800: five 160-sample windows).
    train : int
        Samples of each healthy identification record.
    warmup : int
        Samples of faulty operation dropped before the diagnosed segment.
    dt : float
        Sample time, s.
    onset : bool
        False: the fault acts throughout the warm-up and the diagnosed segment (the
        paper's trials). True: the valve is healthy through the warm-up and the fault
        begins at a random sample of the segment's first 160 (the flagged run starts
        with the window in which the fault begins); diagnosed with
        ``diagnose(..., onset=True)``.
    ramp : bool
        True: the cases are ramping faults (:func:`ramp_cases`), each growing over the
        whole record (warm-up and segment) from the healthy valve to its full size; the
        size is scored at the last sample, the rate per hour too.
    rng : numpy.random.Generator, int or None
        Source of every input, noise sequence and onset (an integer seed is recorded).
    progress : callable (str) -> None, optional
        Receives a line as each valve starts and an indented line per finished trial.

    Returns
    -------
    DiagnosisTrials
    """
    for name, value, low in (
        ("trials", trials, 1),
        ("segment", segment, 20),
        ("train", train, 200),
    ):
        if not (isinstance(value, int) and not isinstance(value, bool) and value >= low):
            raise ParameterError(
                f"The '{name}' parameter must be an integer >= {low}. Got {value!r} instead."
            )
    if not (isinstance(warmup, int) and warmup >= 0):
        raise ParameterError(f"The 'warmup' parameter must be an integer >= 0. Got {warmup!r}.")
    vs = tuple(default_valves() if valves is None else valves)
    g = as_generator(rng)
    rows = []
    fits = []
    id_seconds: dict[str, float] = {}
    say = progress or (lambda _text: None)
    t_start = time.perf_counter()
    for j, v in enumerate(vs, start=1):
        secs = []
        cases = ramp_cases(v.params, segment + warmup, dt) if ramp else issue_cases(v.params)
        say(f"valve {j} of {len(vs)} ({v.name}): {trials} x {len(cases)} faulty records")
        for i in range(trials):
            u = band_limited_uniform(train, rng=g)
            y = simulate(u, v.params, dt=dt, noise_std=v.noise_std, rng=g)
            t0 = time.perf_counter()
            healthy = identify_valve(
                u, y, dt, input_range_kpa=(v.params.input_low_kpa, v.params.input_high_kpa), rng=g
            )
            secs.append(time.perf_counter() - t0)
            fits.append({"valve": v.name, "trial": i, "fit": healthy.to_dict()})
            for c in cases:
                k0 = int(g.integers(0, min(160, segment // 2))) if onset and not ramp else 0
                if ramp:
                    us, ys = ramp_record(c, v.params, v.noise_std, segment, warmup, dt, g)
                else:
                    us, ys = _record(c, v.params, v.noise_std, segment, warmup, dt, g, k0)
                t0 = time.perf_counter()
                d = diagnose(us, ys, dt, healthy, onset=onset)
                sec = time.perf_counter() - t0
                rows.append(_row(v.name, c, i, d, sec, k0 if onset and not ramp else None))
            say(f"  trial {i + 1} of {trials} done ({time.perf_counter() - t_start:.0f} s)")
        id_seconds[v.name] = float(np.median(secs))
    settings = {
        "trials": trials,
        "segment": segment,
        "train": train,
        "warmup": warmup,
        "dt": dt,
        "onset": onset,
        "ramp": ramp,
        "seed": rng if isinstance(rng, int) else None,
        "identify_seconds_median": id_seconds,
    }
    return DiagnosisTrials(tuple(rows), vs, settings, tuple(fits))
