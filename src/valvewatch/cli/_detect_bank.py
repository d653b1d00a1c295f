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

from .._errors import ParameterError
from ..detection import DetectionResult
from ..pipeline import bank_windows, detect_bank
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


def bank_results(args: argparse.Namespace, bank: Any) -> dict[str, DetectionResult]:
    """Each member's detection on DATA (:func:`valvewatch.pipeline.detect_bank`), its
    record read with its data mapping and the data options."""

    def read(member: Any) -> tuple[Any, Any]:
        where = f"{args.model} (residual {member.name})"
        rec = load_record(args, args.data, model=member.model, model_path=where)
        return rec, extra_for_model(args, member.model, rec, where)

    return detect_bank(bank, read, step=args.step, names=(args.model, args.data))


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
    rows = bank_windows(results)
    s = _summary(args, bank, results, rows)
    if args.json:
        print(dumps({"windows": rows, "summary": s}))
    else:
        print(_table(args, bank, rows, s))
    return 1 if args.fail_on_fault and s["faulty"] else 0
