"""The trial tables by fault kind, pooled over valves and sizes (``reproduce diagnosis``).

:meth:`DiagnosisTrials.table` gives one row per case of one valve (the case labels carry
the valve's own sizes); these functions pool the cases of one hypothesis kind over every
valve and size, which is what the confusion matrix and the isolation rate per fault of
``valvewatch reproduce diagnosis`` show.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._hypotheses import hypothesis_kind, hypothesis_kinds
from ._trial_values import size_errors
from ._trials import DiagnosisTrials

__all__ = ["kind_confusion", "kind_table"]


def _kinds(trials: DiagnosisTrials, issue_only: bool) -> list[str]:
    seen = dict.fromkeys(r.kind for r in trials.rows if r.issue or not issue_only)
    order = [k for k in hypothesis_kinds() if k != "healthy"] + ["healthy"]
    return [k for k in order if k in seen]


def kind_confusion(trials: DiagnosisTrials, *, issue_only: bool = False) -> dict[str, Any]:
    """Counts ``{"rows": true kinds, "columns": diagnosed kinds, "counts": [[n, ...], ...]}``.

    A trial is counted under the top-ranked kind, or under ``'unknown'`` when the
    diagnosis was "unknown fault". ``issue_only`` keeps the cases of the headline list.
    """
    rows = [r for r in trials.rows if r.issue or not issue_only]
    true = _kinds(trials, issue_only)
    cols = [*dict.fromkeys([*true, *(r.best for r in rows)])]
    if any(r.unknown for r in rows):
        cols.append("unknown")
    counts = [[0] * len(cols) for _ in true]
    for r in rows:
        counts[true.index(r.kind)][cols.index("unknown" if r.unknown else r.best)] += 1
    return {"rows": true, "columns": cols, "counts": counts}


def _q(x: list[float]) -> tuple[float | None, float | None]:
    if not x:
        return None, None
    a = np.asarray(x, dtype=np.float64)
    return float(np.median(a)), float(np.quantile(a, 0.9))


def kind_table(trials: DiagnosisTrials, *, issue_only: bool = False) -> list[dict[str, Any]]:
    """Per true kind, pooled over valves and sizes: isolation rates and size errors.

    ``isolated``: the correct kind ranked first and not "unknown"; ``isolated_in_group``:
    the correct kind in the best's indistinguishable group and not "unknown";
    ``error_median``/``error_p90``: ``|estimate - truth|`` of the correct kind's
    hypothesis, in its unit; ``covered``: fraction of its 95 % intervals holding the truth.
    """
    out = []
    for kind in _kinds(trials, issue_only):
        rs = [r for r in trials.rows if r.kind == kind and (r.issue or not issue_only)]
        err, cov = size_errors(rs)
        med, p90 = _q(err)
        in_group = [kind in r.group and not r.unknown for r in rs]
        out.append(
            {
                "kind": kind,
                "trials": len(rs),
                "cases": len({(r.valve, r.case) for r in rs}),
                "isolated": float(np.mean([r.best == kind and not r.unknown for r in rs])),
                "isolated_in_group": float(np.mean(in_group)),
                "unknown": float(np.mean([r.unknown for r in rs])),
                "error_median": med,
                "error_p90": p90,
                "covered": float(np.mean(cov)) if cov else None,
                "unit": hypothesis_kind(kind).unit,
            }
        )
    return out
