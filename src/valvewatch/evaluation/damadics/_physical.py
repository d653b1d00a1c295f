"""Physical ranking of DAMADICS faults: each candidate's strength fitted with the simulator.

For a flagged stretch of a DGen record, every candidate fault kind is simulated at a grid
of strengths (:data:`STRENGTH_GRID`, the benchmark's direction) in one batched call of
:func:`~valvewatch.valve.damadics.simulate_actuator`, driven by the record's CV and its
*measured* pressures P1', P2' (T1 at DGen's constant 43 degC), noise off. The fault acts
from the start of the simulation, ``warmup`` s before the stretch, so that the simulated
actuator has settled into its faulty behaviour; the onset is not fitted. The simulated X'
and F' are compared with the measured ones over the stretch, each divided by its healthy
noise level ``sigma`` (the rms of measured minus simulated on healthy data, measured by
:func:`healthy_sigma`), and the candidates are ranked by BIC,

    ``BIC = n ln(RSS / n) + k ln n``,

with ``n`` the number of compared values (two per sample), ``RSS`` the smallest sum of
squares over the kind's grid and ``k = 1`` for a fault (its strength), 0 for the healthy
actuator. The grid point with the smallest RSS is the strength estimate.

It is used to split a group of the signature classifier (see
:mod:`valvewatch.evaluation.damadics._isolation`), where it is measured to help.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ...valve.damadics import ActuatorFault, get_actuator, simulate_actuator
from ._record import DgenRecord
from ._run import ScenarioTrace
from ._scenarios import DGEN_T1_DEGC

__all__ = [
    "HELPS_LEVEL",
    "STRENGTH_GRID",
    "PhysicalRanking",
    "PhysicalValidation",
    "first_stretch",
    "healthy_sigma",
    "rank_physical",
    "validate_physical",
]

#: Strengths at which each candidate is simulated.
STRENGTH_GRID: tuple[float, ...] = (0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 1.0)
#: Samples (s) simulated with the fault before the compared stretch.
WARMUP_S = 60
#: Seconds the simulator settles on the first inputs before that (no fault, at rest).
SETTLE_S = 60.0
#: Offsets of the refining grid around the best grid strength of the two best kinds.
REFINE: tuple[float, ...] = (-0.1, -0.05, 0.05, 0.1)


@dataclass(frozen=True)
class PhysicalRanking:
    """Candidates ranked by BIC on one stretch.

    Attributes
    ----------
    kinds : tuple of str
        Best first (``'OK'`` for the healthy actuator).
    bic : tuple of float
    strength : tuple of float
        Fitted strength of each (0 for OK).
    stretch : tuple of int
        First and last sample compared.
    """

    kinds: tuple[str, ...]
    bic: tuple[float, ...]
    strength: tuple[float, ...]
    stretch: tuple[int, int]


def _simulate(
    rec: DgenRecord, a: int, b: int, faults: Sequence[Sequence[ActuatorFault]], actuator: str
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    s = max(0, a - WARMUP_S)
    rng_p = get_actuator(actuator).pressure_range_pa
    n = len(faults)
    sl = slice(s, b + 1)
    cv = np.broadcast_to(rec.cv[sl], (n, b + 1 - s))
    r = simulate_actuator(
        np.ascontiguousarray(cv), rec.p1[sl] * rng_p, rec.p2[sl] * rng_p, DGEN_T1_DEGC,
        actuator=actuator, faults=[list(f) for f in faults], dt=1.0, noise=False,
        interpolation="linear", settle_s=SETTLE_S,
    )  # fmt: skip
    k = a - s
    return np.atleast_2d(r.x_meas)[:, k:], np.atleast_2d(r.flow_meas)[:, k:]


def healthy_sigma(rec: DgenRecord, a: int, b: int, actuator: str) -> tuple[float, float]:
    """rms of measured minus simulated healthy X' and F' over samples ``a..b`` of ``rec``."""
    x, f = _simulate(rec, a, b, [[]], actuator)
    return (
        float(np.sqrt(np.mean((rec.x[a : b + 1] - x[0]) ** 2))),
        float(np.sqrt(np.mean((rec.flow[a : b + 1] - f[0]) ** 2))),
    )


def _rss(
    rec: DgenRecord, a: int, b: int, faults: list[list[ActuatorFault]],
    sigma: tuple[float, float], actuator: str,
) -> NDArray[np.float64]:  # fmt: skip
    x, f = _simulate(rec, a, b, faults, actuator)
    mx, mf = rec.x[a : b + 1], rec.flow[a : b + 1]
    return np.sum(((x - mx) / sigma[0]) ** 2 + ((f - mf) / sigma[1]) ** 2, axis=1)


def rank_physical(
    rec: DgenRecord,
    a: int,
    b: int,
    candidates: Sequence[str],
    sigma: tuple[float, float],
    actuator: str = "A3",
) -> PhysicalRanking:
    """Fit every candidate's strength on samples ``a..b`` of ``rec`` and rank by BIC.

    The strengths of :data:`STRENGTH_GRID` for every candidate and the healthy actuator
    in one batch; then, for the two best candidates, the strengths :data:`REFINE` away
    from their best grid point in a second batch.
    """
    faults: list[list[ActuatorFault]] = [[]]
    for k in candidates:
        faults += [[ActuatorFault(k, s, start_s=0.0)] for s in STRENGTH_GRID]
    rss = _rss(rec, a, b, faults, sigma, actuator)
    g = len(STRENGTH_GRID)
    best = {"OK": (float(rss[0]), 0.0)}
    for i, k in enumerate(candidates):
        j = int(np.argmin(rss[1 + i * g : 1 + (i + 1) * g]))
        best[k] = (float(rss[1 + i * g + j]), STRENGTH_GRID[j])
    top = sorted(candidates, key=lambda k: best[k][0])[:2]
    extra = [(k, s) for k in top for d in REFINE if 0 < (s := round(best[k][1] + d, 4)) <= 1]
    if extra:
        more = _rss(rec, a, b, [[ActuatorFault(k, s, start_s=0.0)] for k, s in extra],
                    sigma, actuator)  # fmt: skip
        for (k, s), r in zip(extra, more, strict=True):
            if r < best[k][0]:
                best[k] = (float(r), s)
    n = 2 * (b + 1 - a)
    kinds = ["OK", *candidates]
    bic = [n * np.log(best[k][0] / n) + (0.0 if k == "OK" else np.log(n)) for k in kinds]
    order = np.argsort(bic, kind="stable")
    return PhysicalRanking(
        tuple(kinds[i] for i in order),
        tuple(float(bic[i]) for i in order),
        tuple(best[kinds[i]][1] for i in order),
        (a, b),
    )


#: Share of a group's validation records the physical ranking must isolate to split it.
HELPS_LEVEL = 0.8
#: Samples (s) of the stretch fitted after the first leading edge of DD.
STRETCH_S = 150
#: Training faults the physical ranking is validated on (abrupt strengths, and the ramp).
VALIDATION_STRENGTHS: tuple[float, ...] = (0.4, 0.8)


def first_stretch(trace: ScenarioTrace) -> tuple[int, int] | None:
    """Samples from the first leading edge of DD at or after ``t_from``, ``STRETCH_S`` long."""
    t, z, dd = trace.record.time_s, trace.scenario.zones, trace.decision
    prev = np.concatenate(([False], dd[:-1]))
    edges = np.flatnonzero(dd & ~prev & (t >= z.t_from) & (t <= z.t_hor))
    if edges.size == 0:
        return None
    a = int(edges[0])
    b = min(a + STRETCH_S - 1, int(np.flatnonzero(t <= z.t_hor)[-1]))
    return (a, b) if b - a >= 20 else None


@dataclass(frozen=True)
class PhysicalValidation:
    """How well the physical ranking tells apart the members of each signature group.

    Attributes
    ----------
    sigma : tuple of float
        Healthy noise levels of X' and F' (measured minus simulated).
    per_group : dict of str to tuple of (int, int)
        Group name -> (records whose true kind was ranked first, records fitted).
    helps : tuple of str
        Names of the groups the physical ranking splits (share >= :data:`HELPS_LEVEL`).
    seconds_per_fit : float
        Median wall time of one fit.
    """

    sigma: tuple[float, float]
    per_group: dict[str, tuple[int, int]]
    helps: tuple[str, ...]
    seconds_per_fit: float

    def to_dict(self) -> dict[str, object]:
        """JSON-able."""
        return {
            "sigma": list(self.sigma),
            "per_group": {k: {"correct": c, "records": n} for k, (c, n) in self.per_group.items()},
            "helps": list(self.helps),
            "helps_level": HELPS_LEVEL,
            "stretch_s": STRETCH_S,
            "strength_grid": list(STRENGTH_GRID),
            "validation_strengths": list(VALIDATION_STRENGTHS),
            "seconds_per_fit": self.seconds_per_fit,
        }


def validate_physical(
    traces: Sequence[ScenarioTrace],
    groups: Sequence[tuple[str, ...]],
    name: Callable[[tuple[str, ...]], str],
    actuator: str,
) -> PhysicalValidation:
    """Rank each multi-fault group's members on training records of those faults.

    The records: the training faults at :data:`VALIDATION_STRENGTHS` and ramped, each
    fitted on its :func:`first_stretch` with the group's members as candidates.
    """
    first = traces[0]
    zt = first.scenario.zones
    t = first.record.time_s
    k0, k1 = int(np.searchsorted(t, zt.t_on)), int(np.searchsorted(t, zt.t_from)) - 1
    sigma = healthy_sigma(first.record, k0, k1, actuator)
    per: dict[str, tuple[int, int]] = {}
    secs = []
    for g in groups:
        if len(g) < 2:
            continue
        ok = n = 0
        for tr in traces:
            sc = tr.scenario
            if sc.fault not in g or (
                sc.mode == "abrupt" and sc.strength not in VALIDATION_STRENGTHS
            ):
                continue
            ab = first_stretch(tr)
            if ab is None:
                continue
            t0 = time.perf_counter()
            r = rank_physical(tr.record, ab[0], ab[1], g, sigma, actuator)
            secs.append(time.perf_counter() - t0)
            n += 1
            ok += int(r.kinds[0] == sc.fault)
        per[name(g)] = (ok, n)
    helps = tuple(k for k, (c, n) in per.items() if n and c / n >= HELPS_LEVEL)
    return PhysicalValidation(sigma, per, helps, float(np.median(secs)) if secs else 0.0)
