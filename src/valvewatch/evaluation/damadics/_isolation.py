"""DAMADICS Step I isolation: the signature classifier's decision on the 44 scenarios.

:func:`isolate_damadics` trains the benchmark's detector exactly as
:func:`~valvewatch.evaluation.benchmark_damadics` does (same seed, same noise streams, so
the detection columns are the benchmark's), trains the signature classifier on simulated
faults with fresh noise (:func:`~valvewatch.evaluation.damadics._signatures.train_signatures`),
and on every scenario makes the isolation decision ID at every sample:

* where DD is low, DGN0 (the fault-free diagnosis);
* where DD is high, the group with the largest mean log posterior over the windows ending
  in the last ``memory`` samples of the current run of high DD (a run restarts the
  memory), each window the :data:`SIGNATURE_WINDOW_S` s ending at that sample.

From ID follow PID, CID and FFID (:func:`isolation_signals`) and the indices of Appendix
II (:func:`isolation_indices`: ``t_it``, ``r_fi``, ``r_ti``, ``r_mi``, ``f_si``), and
``isolated``: a leading edge of PID at or after ``t_from`` and PID high at ``t_hor``.
"isolated as" is the decision at ``t_hor``; the diagnosis accuracy ``dacc`` is ``1 / L``
with ``L`` the faults in it when the isolation is true there (OK counted in DGN0).
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..._errors import ParameterError, check_param
from ...diagnosis import signature_features
from ._benchmark import _trained
from ._checks import check_actuator, check_hold, check_rate, check_seed
from ._detector import DEFAULT_FALSE_ALARM_RATE, DEFAULT_HOLD_S, DEFAULT_WINDOW_S
from ._indices import (
    IsolationIndices,
    detection_indices,
    diagnosis_accuracy,
    isolation_indices,
    isolation_signals,
)
from ._parallel import fired_in_zone
from ._physical import (
    PhysicalRanking,
    PhysicalValidation,
    first_stretch,
    rank_physical,
    validate_physical,
)
from ._results import ScenarioResult
from ._run import ScenarioTrace, run_scenario
from ._scenarios import STEP1_SCENARIOS, DamadicsScenario
from ._signatures import (
    SignatureModel,
    fit_signatures,
    normalised_residuals,
    training_traces,
)

__all__ = [
    "DEFAULT_MEMORY_S",
    "DamadicsIsolationResult",
    "IsolationRow",
    "isolate_damadics",
    "isolation_decision",
]

#: Samples (s) of high DD over which the group posteriors are pooled.
DEFAULT_MEMORY_S = 300

Progress = Callable[[int, int, str], None]


def isolation_decision(
    model: SignatureModel, trace: ScenarioTrace, *, memory: int = DEFAULT_MEMORY_S
) -> NDArray[np.int64]:
    """The isolation decision ID of one scenario: an elementary diagnosis per sample.

    0 (DGN0) where DD is low or no full window exists yet; else the group ``1..N-1`` with
    the largest mean log posterior over the last ``memory`` samples of the current run of
    high DD (see the module docs).
    """
    check_param("isolation_decision", "memory", isinstance(memory, int) and memory >= 1,
                "an int >= 1", memory)  # fmt: skip
    f = signature_features(normalised_residuals(trace, model.rms), trace.record.cv, model.window)
    ok = trace.decision & ~np.isnan(f[:, 0])
    out = np.zeros(ok.size, dtype=np.int64)
    idx = np.flatnonzero(ok)
    if idx.size == 0:
        return out
    logp = np.log(np.maximum(model.group_proba(f[idx]), 1e-300))
    # runs of consecutive usable samples: the memory restarts with each
    starts = np.flatnonzero(np.diff(np.concatenate(([-2], idx))) != 1)
    bounds = [*starts.tolist(), idx.size]
    for a, b in itertools.pairwise(bounds):
        c = np.vstack([np.zeros(logp.shape[1]), np.cumsum(logp[a:b], axis=0)])
        k = np.arange(1, b - a + 1)
        lo = np.maximum(k - memory, 0)
        pooled = (c[k] - c[lo]) / (k - lo)[:, None]
        out[idx[a:b]] = 1 + np.argmax(pooled, axis=1)
    return out


@dataclass(frozen=True)
class IsolationRow:
    """The detection and isolation of one scenario.

    Attributes
    ----------
    detection : ScenarioResult
        The benchmark's row (detection indices, residuals that fired).
    isolation : IsolationIndices
    isolated : bool
        A leading edge of PID at or after ``t_from`` and PID high at ``t_hor``.
    primary : str
        Name of the primary diagnosis (the group holding the fault).
    isolated_as : str
        The decision at ``t_hor`` (a group's name, or DGN0).
    verdict : str
        ``'correct'`` (the fault alone), ``'in group'``, ``'wrong'``, or ``'DGN0'`` when the
        fault is one of DGN0's.
    dacc : float or None
        Diagnosis accuracy ``1 / L`` at ``t_hor`` when the isolation is true there.
    time_share : dict of str to float
        Share of ``[t_from, t_hor]`` that ID spent on each diagnosis it visited.
    physical : PhysicalRanking or None
        The physical ranking of the members of the group decided at ``t_hor``, where the
        physical ranking is measured to split that group (``physical=True``).
    final_as, final_verdict : str
        The isolation with the physical ranking applied where it is (else ``isolated_as``
        and ``verdict``).
    """

    detection: ScenarioResult
    isolation: IsolationIndices
    isolated: bool
    primary: str
    isolated_as: str
    verdict: str
    dacc: float | None
    time_share: dict[str, float]
    physical: PhysicalRanking | None = None
    final_as: str = ""
    final_verdict: str = ""

    def to_dict(self) -> dict[str, Any]:
        """One row of the table: the detection row's fields, then the isolation's."""
        d = self.detection.to_dict()
        d.update(self.isolation.to_dict())
        d.update(
            {
                "isolated": self.isolated,
                "primary": self.primary,
                "isolated_as": self.isolated_as,
                "verdict": self.verdict,
                "dacc": self.dacc,
                "time_share": self.time_share,
                "final_as": self.final_as or self.isolated_as,
                "final_verdict": self.final_verdict or self.verdict,
            }
        )
        p = self.physical
        d["physical"] = None if p is None else [
            {"fault": k, "bic": b, "strength": f}
            for k, b, f in zip(p.kinds, p.bic, p.strength, strict=True)
        ]  # fmt: skip
        return d


def _verdict(primary: int, decided: int, size: int) -> str:
    if primary == 0:
        return "DGN0"
    if decided == primary:
        return "correct" if size == 1 else "in group"
    return "missed" if decided == 0 else "wrong"


def _physical(
    model: SignatureModel, tr: ScenarioTrace, at_end: int, val: PhysicalValidation | None
) -> tuple[PhysicalRanking | None, str, str]:
    """The physical ranking inside the decided group, where it is measured to help."""
    g = model.diagnoses[at_end]
    if val is None or at_end == 0 or model.name(g) not in val.helps:
        return None, "", ""
    ab = first_stretch(tr)
    if ab is None:
        return None, "", ""
    r = rank_physical(tr.record, ab[0], ab[1], g, val.sigma, tr.actuator)
    top = r.kinds[0]
    fault = tr.scenario.fault
    return r, top, ("correct" if top == fault else "wrong")


def _row(
    model: SignatureModel,
    tr: ScenarioTrace,
    memory: int,
    secs: float,
    val: PhysicalValidation | None = None,
) -> IsolationRow:
    sc, t, z = tr.scenario, tr.record.time_s, tr.scenario.zones
    ids = isolation_decision(model, tr, memory=memory)
    diag = model.diagnoses
    primary = model.diagnosis_of(sc.fault)
    pid, cid, _ = isolation_signals(ids, primary, len(diag))
    ix = isolation_indices(pid, t, z, tr.record.strength, cid)
    isolated = detection_indices(pid, t, z).detected
    at_end = int(ids[np.flatnonzero(t <= z.t_hor)[-1]])
    verdict = _verdict(primary, at_end, len(diag[primary]))
    dacc = float(diagnosis_accuracy([len(diag[at_end])])[0][0]) if at_end == primary else None
    zone = (t >= z.t_from) & (t <= z.t_hor)
    counts = np.bincount(ids[zone], minlength=len(diag)) / max(int(zone.sum()), 1)
    share = {model.name(diag[i]): float(counts[i]) for i in np.flatnonzero(counts)}
    det = ScenarioResult(sc, tr.indices, fired_in_zone(tr), secs)
    phys, final_as, final_verdict = _physical(model, tr, at_end, val)
    return IsolationRow(det, ix, isolated, model.name(diag[primary]),
                        model.name(diag[at_end]), verdict, dacc, share, phys,
                        final_as, final_verdict)  # fmt: skip


@dataclass(frozen=True, eq=False)
class DamadicsIsolationResult:
    """The isolation table of a Step I run and the classifier behind it.

    Attributes
    ----------
    actuator : str
    seed : int
    false_alarm_rate : float
    hold : int
    memory : int
    rows : tuple of IsolationRow
    model : SignatureModel
    seconds : float
    physical : PhysicalValidation or None
        The physical ranking's validation on training faults (``physical=True``).
    """

    actuator: str
    seed: int
    false_alarm_rate: float
    hold: int
    memory: int
    rows: tuple[IsolationRow, ...]
    model: SignatureModel
    seconds: float
    physical: PhysicalValidation | None = None

    def per_fault(self) -> dict[str, dict[str, Any]]:
        """Per fault kind: scenarios, isolated (true isolation at t_hor), mean r_ti."""
        out: dict[str, dict[str, Any]] = {}
        for r in self.rows:
            k = r.detection.scenario.fault
            e = out.setdefault(k, {"scenarios": 0, "isolated": 0, "r_ti": [], "group": r.primary})
            e["scenarios"] += 1
            e["isolated"] += int(r.isolated and r.primary != "DGN0")
            e["r_ti"].append(r.isolation.r_ti)
        for e in out.values():
            e["isolation_rate"] = e["isolated"] / e["scenarios"]
            e["r_ti"] = float(np.mean(e["r_ti"]))
        return out

    def confusion(self) -> tuple[tuple[str, ...], NDArray[np.int64]]:
        """Scenarios by primary diagnosis (rows) and the diagnosis at ``t_hor`` (columns)."""
        names = tuple(self.model.name(g) for g in self.model.diagnoses)
        c = np.zeros((len(names), len(names)), dtype=np.int64)
        for r in self.rows:
            c[names.index(r.primary), names.index(r.isolated_as)] += 1
        return names, c

    def counts(self) -> dict[str, int]:
        """Scenarios; detected; isolated (true isolation at t_hor, faults outside DGN0);
        correct, in group, wrong, missed (DGN0 at t_hor); correct with the physical
        ranking; r_fi = 0; in DGN0."""
        rs = self.rows
        return {
            "scenarios": len(rs),
            "detected": sum(r.detection.indices.detected for r in rs),
            "isolated": sum(r.isolated and r.primary != "DGN0" for r in rs),
            "correct": sum(r.verdict == "correct" for r in rs),
            "in_group": sum(r.verdict == "in group" for r in rs),
            "wrong": sum(r.verdict == "wrong" for r in rs),
            "missed": sum(r.verdict == "missed" for r in rs),
            "final_correct": sum((r.final_verdict or r.verdict) == "correct" for r in rs),
            "in_dgn0": sum(r.verdict == "DGN0" for r in rs),
            "r_fi_zero": sum(r.isolation.r_fi == 0.0 for r in rs if r.primary != "DGN0"),
        }

    def to_dict(self) -> dict[str, Any]:
        """``{"scenarios": [...], "per_fault", "confusion", "signatures", ...}``."""
        names, c = self.confusion()
        sizes = [len(g) for g in self.model.diagnoses]
        acc, mean = diagnosis_accuracy(sizes)
        return {
            "actuator": self.actuator,
            "seed": self.seed,
            "false_alarm_rate": self.false_alarm_rate,
            "hold_s": self.hold,
            "memory_s": self.memory,
            "scenarios": [r.to_dict() for r in self.rows],
            "counts": self.counts(),
            "per_fault": self.per_fault(),
            "confusion": {"diagnoses": list(names), "scenarios": c.tolist()},
            "theoretical_accuracy": {"per_diagnosis": acc.tolist(), "dacc_tm": mean},
            "signatures": self.model.to_dict(),
            "physical": None if self.physical is None else self.physical.to_dict(),
            "seconds": self.seconds,
        }


def isolate_damadics(
    actuator: str = "A3",
    seed: int = 0,
    false_alarm_rate: float = DEFAULT_FALSE_ALARM_RATE,
    progress: Progress | None = None,
    *,
    hold: int = DEFAULT_HOLD_S,
    memory: int = DEFAULT_MEMORY_S,
    scenarios: Sequence[DamadicsScenario] | None = None,
    physical: bool = False,
    training: Sequence[DamadicsScenario] | None = None,
) -> DamadicsIsolationResult:
    """Detect and isolate the DAMADICS Step I scenarios (see the module docs).

    Parameters
    ----------
    actuator, seed, false_alarm_rate, hold
        As for :func:`~valvewatch.evaluation.benchmark_damadics` (the detection columns
        are the benchmark's for the same values).
    progress : callable, optional
        ``progress(i, n, label)``: ``'training'``, the training faults, each scenario, ``'done'``.
    memory : int
        Samples of high DD over which the posteriors are pooled.
    scenarios : sequence of DamadicsScenario, optional
        A subset (default: all 44).
    physical : bool
        Also rank the members of each multi-fault group by the physical fit
        (:mod:`~valvewatch.evaluation.damadics._physical`), validated on training faults,
        and split the groups where it isolates at least ``HELPS_LEVEL`` of them.
    training : sequence of DamadicsScenario, optional
        A subset of the training faults (default: all of ``training_scenarios()``).
    """
    owner = "isolate_damadics"
    act = check_actuator(owner, actuator)
    seed_ = check_seed(owner, seed)
    rate = check_rate(owner, false_alarm_rate)
    h = check_hold(owner, hold)
    check_param(owner, "memory", isinstance(memory, int) and memory >= 1, "an int >= 1", memory)
    todo = tuple(STEP1_SCENARIOS if scenarios is None else scenarios)
    if not todo or not all(s in STEP1_SCENARIOS for s in todo):
        raise ParameterError(
            f"The 'scenarios' argument of {owner} must be a non-empty sequence of "
            "Step I scenarios (see STEP1_SCENARIOS)."
        )
    t0 = time.perf_counter()
    if progress is not None:
        progress(0, len(todo), "training")
    det, streams = _trained(act, seed_, rate, DEFAULT_WINDOW_S, h)
    traces = training_traces(det, seed_, progress, training)
    model = fit_signatures(traces, seed_)
    val = None
    if physical:
        if progress is not None:
            progress(0, len(todo), "physical validation")
        val = validate_physical(traces, model.groups, model.name, act)
    del traces
    rows = []
    for i, sc in enumerate(todo):
        if progress is not None:
            progress(i, len(todo), sc.label)
        t1 = time.perf_counter()
        k = STEP1_SCENARIOS.index(sc)
        tr = run_scenario(det, sc, rng=np.random.default_rng(streams[k]))
        rows.append(_row(model, tr, memory, time.perf_counter() - t1, val))
    if progress is not None:
        progress(len(todo), len(todo), "done")
    return DamadicsIsolationResult(
        act, seed_, rate, h, memory, tuple(rows), model, time.perf_counter() - t0, val
    )
