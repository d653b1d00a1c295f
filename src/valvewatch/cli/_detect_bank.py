"""``valvewatch detect BANK DATA``: every residual of a bank beside one record, one verdict.

Each member reads its own columns of DATA (its data mapping), runs free beside the
record and scores each window with its calibrated rule; a window is faulty when any
residual fires (each rule at the bank's rate divided by the number of members, so the
bank's rate holds overall). The table has one residual-energy column per member and the
names of those that fired; ``--json`` has them per window and in the summary.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from .._errors import DataError, ParameterError
from ..detection import DetectionResult
from ..pipeline import detect_record, verdicts
from ..report import dumps
from ._common import load_record
from ._extra_inputs import extra_for_model
from ._output import info

__all__ = ["run_bank"]

#: Options of the one-model path that a bank does not take.
_MODEL_ONLY = (("rule", "--rule"), ("threshold", "--threshold"), ("rule_file", "--rule-file"),
               ("plot", "--plot"), ("csv", "--csv"), ("extra_input_col", "--extra-input-col"),
               ("extra_input_range", "--extra-input-range"), ("restart", "--restart"))  # fmt: skip


def _check_options(args: argparse.Namespace, window: int) -> None:
    given = [flag for k, flag in _MODEL_ONLY if getattr(args, k, None) is not None]
    if given:
        raise ParameterError(
            f"{', '.join(given)}: {args.model} is a residual bank; its members' rules and "
            "columns are stored in it (these options apply to a model file)"
        )
    if args.window is not None and args.window != window:
        raise ParameterError(
            f"--window {args.window}: the bank's rules were calibrated on {window}-sample "
            f"windows and hold only for them; use --window {window}"
        )


def _member_result(args: argparse.Namespace, member: Any) -> DetectionResult:
    where = f"{args.model} (residual {member.name})"
    rec = load_record(args, args.data, model=member.model, model_path=where)
    ev = extra_for_model(args, member.model, rec, where)
    window = member.model.window
    longest = max(b - a for a, b in rec.segments)
    if longest < window:
        raise DataError(
            f"{args.data}: no window of {window} samples fits in the record for the "
            f"residual {member.name} (longest contiguous stretch {longest} samples)"
        )
    found = detect_record(
        member.model, rec, step=args.step, extra=ev, names=(args.model, args.data)
    )
    return found.result


def bank_results(args: argparse.Namespace, bank: Any) -> dict[str, DetectionResult]:
    """Each member's detection on DATA; their windows must be the same."""
    results = {m.name: _member_result(args, m) for m in bank.members}
    first = next(iter(results.values()))
    for name, res in results.items():
        if not (
            np.array_equal(res.energies.start, first.energies.start)
            and np.array_equal(res.energies.end, first.energies.end)
        ):
            raise DataError(
                f"{args.data}: the residual {name} is scored on other windows than "
                f"{bank.names[0]} (its columns have other gaps or segments); every residual "
                "of a bank must see the same samples"
            )
    return results


def _windows(results: dict[str, DetectionResult]) -> list[dict[str, Any]]:
    per = {k: r.windows() for k, r in results.items()}
    first = next(iter(per.values()))
    out = []
    for i, w in enumerate(first):
        fired = [k for k in per if per[k][i]["faulty"]]
        out.append(
            {
                "start": w["start"],
                "end": w["end"],
                "start_time": w["start_time"],
                "end_time": w["end_time"],
                "energy_residual": {k: per[k][i]["energy_residual"] for k in per},
                "score": {k: per[k][i]["score"] for k in per},
                "fired": fired,
                "faulty": bool(fired),
                "verdict": verdicts([bool(fired)])[0],
            }
        )
    return out


def _summary(
    args: argparse.Namespace, bank: Any, results: dict[str, DetectionResult], rows: list[Any]
) -> dict[str, Any]:
    first = next(iter(results.values()))
    faulty = [r for r in rows if r["faulty"]]
    f0 = faulty[0] if faulty else None
    return {
        "windows": len(rows),
        "faulty": len(faulty),
        "first_faulty_start": None if f0 is None else f0["start"],
        "first_faulty_time": None if f0 is None else f0["start_time"],
        "window": first.window,
        "step": first.step,
        "model": args.model,
        "data": args.data,
        "bank": True,
        "false_alarm_rate": bank.false_alarm_rate,
        "false_alarm_rate_each": bank.rate_each,
        "combination": bank.combination,
        "residuals": [
            {
                "name": m.name,
                "inputs": list(m.inputs),
                "threshold": float(results[m.name].threshold),
                "faulty_windows": int(np.sum(results[m.name].faulty)),
            }
            for m in bank.members
        ],
        "residuals_fired": [m.name for m in bank.members if np.any(results[m.name].faulty)],
    }


def _when(v: str | float) -> str:
    return v if isinstance(v, str) else f"{v:.1f}"


def _table(args: argparse.Namespace, bank: Any, rows: list[Any], s: dict[str, Any]) -> str:
    names = bank.names
    clock = bool(rows) and isinstance(rows[0]["start_time"], str)
    wt, unit = (25, "") if clock else (9, " s")
    lines = [
        f"{args.data}: bank {args.model}, {len(names)} residuals",
        f"rule: a window is faulty when any residual fires; each rule at "
        f"{100 * bank.rate_each:g} % false alarms, the bank at most "
        f"{100 * bank.false_alarm_rate:g} % (Bonferroni)",
        *(
            f"  {r['name']} from {', '.join(r['inputs'])}: residual energy above "
            f"{r['threshold']:.4g}"
            for r in s["residuals"]
        ),
        f"windows of {s['window']} samples, step {s['step']}; k: sample index in the whole "
        "record; E_r NAME: residual energy of NAME",
        "",
        f"{'window':>6} {'start k':>8} {'end k':>8} {'start' + unit:>{wt}} {'end' + unit:>{wt}} "
        + " ".join(f"{'E_r ' + n:>10}" for n in names)
        + "  fired",
    ]
    for i, w in enumerate(rows):
        lines.append(
            f"{i + 1:>6} {w['start']:>8} {w['end']:>8} {_when(w['start_time']):>{wt}} "
            f"{_when(w['end_time']):>{wt}} "
            + " ".join(f"{w['energy_residual'][n]:>10.4g}" for n in names)
            + f"  {','.join(w['fired']) or '-'}"
        )
    n, k = s["windows"], s["faulty"]
    first = "" if k == 0 else f"; first faulty window starts at {_when(s['first_faulty_time'])}"
    first += unit if k else ""
    lines += [
        "",
        f"summary: {k} of {n} windows faulty ({100 * k / max(n, 1):.0f} %){first}",
        "residuals: "
        + "; ".join(f"{r['name']} fired in {r['faulty_windows']} of {n}" for r in s["residuals"]),
    ]
    return "\n".join(lines)


def run_bank(args: argparse.Namespace, valve: Any) -> int:
    """``detect`` with a bank file as MODEL (``valve``, the loaded bank's ValveModel)."""
    bank = valve.bank
    _check_options(args, bank.window)
    info(args, f"detecting on {args.data} with the residuals {', '.join(bank.names)}")
    results = bank_results(args, bank)
    rows = _windows(results)
    s = _summary(args, bank, results, rows)
    if args.json:
        print(dumps({"windows": rows, "summary": s}))
    else:
        print(_table(args, bank, rows, s))
    return 1 if args.fail_on_fault and s["faulty"] else 0
