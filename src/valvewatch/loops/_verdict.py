"""One verdict from the methods' evidence, with a probability and a clear "cannot tell".

The evidence is summed as log-odds:

* the Hammerstein fit: the margin ``m`` by which a sticking valve passes both effect-size
  thresholds, ``m = min(log2(explained / T_E), (R2 - T_R2) / 0.1)`` with ``explained`` the
  share of the fitted signal's variance (the PV; a level's rate of change) it explains
  beyond the best linear valve and ``R2`` the share it explains in all, adds ``2 m`` (at
  most 4 either way, and at most 2 for stiction in a loop that oscillates regularly). A
  valve whose stiction shows in the record explains the PV's slips and flat stretches
  that no linear valve can; ``T_R2`` keeps out records where the OP hardly drives the PV
  at all (a PV that wanders of its own). In a regularly oscillating level loop ``T_E`` is
  scaled by :func:`harmonic_share`, the part of a stick-slip cycle its samples keep. In
  an oscillating loop a deadband also delays the oscillation as a lag would, so there the
  fit's vote is capped and the shape tests made for oscillating loops weigh more;
* the published tests for oscillating loops (Horch's, He's curve fit, Choudhury's
  bicoherence), each ``+w`` for stiction, ``-w`` for none, 0 when it cannot tell, with
  ``w`` 1.5, 1 and 0.25, and only when the loop oscillates regularly, as they assume.

The probability is the logistic function of the sum; stiction when it is above 0.5.
The record cannot tell when its longest stretch in automatic is too short, when the PV
does not move, or when the loop neither oscillates nor moves (the OP no more than its
noise).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .._errors import check_param
from ._hammerstein import HammersteinFit
from ._prepare import MIN_SAMPLES, LoopSignals
from ._result import CANNOT_TELL, NO_STICTION, STICTION, MethodResult

__all__ = ["METHOD_WEIGHTS", "Thresholds", "Verdict", "combine", "gate", "harmonic_share"]

#: Log-odds weight of each published test's verdict, for a regularly oscillating loop.
METHOD_WEIGHTS: dict[str, float] = {"horch": 1.5, "he_curve_fit": 1.0, "bicoherence": 0.25}
_CAP = 4.0
#: The sticking-valve fit's vote for stiction in a regularly oscillating loop, at most.
_CAP_OSCILLATING = 2.0


@dataclass(frozen=True)
class Thresholds:
    """The Hammerstein fit's effect-size thresholds of the combined verdict.

    Parameters
    ----------
    explained : float
        ``T_E``: the share of the PV's variance a sticking valve must explain beyond the
        best linear valve.
    stiction_r2 : float
        ``T_R2``: the share of the PV's variance the stiction model must explain in all.

    The defaults are what :func:`~valvewatch.loops.tune_thresholds` chooses on the 80
    labelled plant records (``benchmarks/bench_loops.py`` scores that choice by leaving
    each loop out of its own tuning).
    """

    explained: float = 0.095
    stiction_r2: float = 0.3625

    def __post_init__(self) -> None:
        for name in ("explained", "stiction_r2"):
            v = getattr(self, name)
            ok = isinstance(v, int | float) and math.isfinite(v) and 0.0 < v < 1.0
            check_param("Thresholds", name, ok, "a number in (0, 1)", v)


@dataclass(frozen=True)
class Verdict:
    """The combined verdict: stiction, no stiction or cannot tell, and why."""

    verdict: str
    probability: float
    log_odds: float
    reason: str


def gate(s: LoopSignals | None, n_auto: int) -> str | None:
    """Why a record cannot tell anything (None when it can be judged)."""
    if s is None:
        return (
            f"no stretch in automatic of {MIN_SAMPLES} samples (the longest has {n_auto}): "
            "too short to judge"
        )
    pv_sd = float(np.std(s.pv))
    if not pv_sd > 1e-9 * float(np.mean(np.abs(s.pv))) or pv_sd == 0.0:
        return "the PV does not move (a constant or dead measurement): nothing to judge"
    still = float(np.ptp(s.op)) <= 10.0 * s.op_noise or float(np.ptp(s.op)) == 0.0
    if still and not s.oscillation.present:
        return (
            "no oscillation, and the OP moves no more than its noise: no movement that "
            "stiction could show in"
        )
    return None


#: Odd harmonics of a square wave summed for :func:`harmonic_share`.
_HARMONICS = np.arange(1.0, 400.0, 2.0)


def harmonic_share(period_samples: float | None, integrating: bool) -> float:
    """The share of a stick-slip cycle's variance beyond its fundamental that a record
    keeps, relative to a finely sampled one (1: all of it).

    A sticking valve's position in a limit cycle is a square wave, whose fundamental a
    linear valve explains as well (the OP oscillates at the same period): what only the
    sticking valve explains is the odd harmonics, ``1 - 8 / pi^2`` of the variance. A
    self-regulating loop's PV is sampled as it is, and its harmonics stay in the samples
    (aliased or not); a level's rate of change is the first difference of the sampled
    level, the valve's mean over a sample interval, which damps harmonic ``k`` of a
    period of ``P`` samples by ``sinc^2(k / P)``: a level that cycles in a few samples
    keeps little of them.
    """
    if not integrating or period_samples is None or not period_samples > 0:
        return 1.0
    k = _HARMONICS
    fine = 1.0 / k**2
    kept = np.sinc(k / period_samples) ** 2 * fine
    return float((kept[1:].sum() / kept.sum()) / (fine[1:].sum() / fine.sum()))


def _hammerstein_log_odds(fit: HammersteinFit | None, t: Thresholds, s: LoopSignals) -> float:
    """``2 m`` (see the module's notes); in a regularly oscillating loop ``T_E`` is scaled by
    :func:`harmonic_share`, the part of the stick-slip the record can show."""
    if fit is None or fit.size_pct <= 0.0 or fit.explained <= 0.0:
        return -_CAP
    oscillating = s.oscillation.present
    te = t.explained
    if oscillating and s.oscillation.period_s:
        te *= harmonic_share(s.oscillation.period_s / s.dt, s.integrating)
    m = min(math.log2(fit.explained / te), (fit.stiction_r2 - t.stiction_r2) / 0.1)
    return float(np.clip(2.0 * m, -_CAP, _CAP_OSCILLATING if oscillating else _CAP))


def combine(
    s: LoopSignals,
    methods: Mapping[str, MethodResult],
    fit: HammersteinFit | None,
    thresholds: Thresholds,
) -> Verdict:
    """The combined verdict of a record that passed :func:`gate`."""
    parts = []
    total = 0.0
    h = _hammerstein_log_odds(fit, thresholds, s)
    total += h
    parts.append(f"sticking-valve fit {h:+.1f}")
    if s.oscillation.present:
        for name, w in METHOD_WEIGHTS.items():
            m = methods.get(name)
            if m is None or m.verdict == CANNOT_TELL:
                continue
            v = w if m.verdict == STICTION else -w
            total += v
            parts.append(f"{name} {v:+.2f}")
    p = 1.0 / (1.0 + math.exp(-total))
    if total == 0.0:
        return Verdict(CANNOT_TELL, 0.5, 0.0, "the evidence is balanced: " + ", ".join(parts))
    verdict = STICTION if total > 0.0 else NO_STICTION
    return Verdict(verdict, p, total, "log-odds " + ", ".join(parts) + f" = {total:+.2f}")
